//! The time step (eq. 32–35):
//!
//! ```text
//! δt = min( δt_forces, δt_CFL, δt_visc )
//! δt_CFL    = C_CFL h / c0                      (C_CFL = 0.4)
//! δt_forces = C_f min_a sqrt( h / |f_a| )       (C_f = 0.25)
//! δt_visc   = C_ν h² / ν_max                    (C_ν = 0.125)
//! ```
//! Turbulence closures add the diffusion limits of k and ε as further `δt_visc`-type bounds
//! (their diffusivities `ν_T/σ_k`, `ν_T/σ_ε`).

/// The coefficients of eq. 33–35.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepLimits {
    /// C_CFL of eq. 33.
    pub cfl: f64,
    /// C_f of eq. 34.
    pub force: f64,
    /// C_ν of eq. 35.
    pub viscous: f64,
}

/// Which bound set the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Limiter {
    /// eq. 33
    Cfl,
    /// eq. 34
    Forces,
    /// eq. 35
    Viscous,
    /// eq. 35 with the diffusivity of k or ε (`ν_T/σ_k`, `ν_T/σ_ε`)
    Diffusion,
    /// fixed by the case
    Fixed,
}

impl StepLimits {
    /// The adaptive step (s) for smoothing length `h` (m), sound speed `c0` (m/s), the largest
    /// acceleration magnitude `f_max` (m/s²) and the largest diffusivity `nu_max` (m²/s).
    pub fn step(&self, h: f64, c0: f64, f_max: f64, nu_max: f64) -> (f64, Limiter) {
        let mut dt = self.cfl * h / c0;
        let mut lim = Limiter::Cfl;
        if f_max > 0.0 {
            let t = self.force * (h / f_max).sqrt();
            if t < dt {
                dt = t;
                lim = Limiter::Forces;
            }
        }
        if nu_max > 0.0 {
            let t = self.viscous * h * h / nu_max;
            if t < dt {
                dt = t;
                lim = Limiter::Viscous;
            }
        }
        (dt, lim)
    }

    /// [`StepLimits::step`] with a further diffusion bound `C_ν h² / diff_max` for the k and ε
    /// equations (`diff_max`: their largest diffusivity, m²/s; 0 for none).
    pub fn step_with_diffusion(&self, h: f64, c0: f64, f_max: f64, nu_max: f64, diff_max: f64) -> (f64, Limiter) {
        let (mut dt, mut lim) = self.step(h, c0, f_max, nu_max);
        if diff_max > 0.0 {
            let t = self.viscous * h * h / diff_max;
            if t < dt {
                dt = t;
                lim = Limiter::Diffusion;
            }
        }
        (dt, lim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn each_bound_can_limit() {
        let l = StepLimits {
            cfl: 0.4,
            force: 0.25,
            viscous: 0.125,
        };
        let (dt, lim) = l.step(0.013, 35.0, 0.0, 0.0);
        assert_eq!(lim, Limiter::Cfl);
        assert!((dt - 0.4 * 0.013 / 35.0).abs() < 1e-15);
        let (dt, lim) = l.step(0.013, 35.0, 1e6, 0.0);
        assert_eq!(lim, Limiter::Forces);
        assert!((dt - 0.25 * (0.013f64 / 1e6).sqrt()).abs() < 1e-15);
        let (dt, lim) = l.step(0.013, 35.0, 0.0, 1.0);
        assert_eq!(lim, Limiter::Viscous);
        assert!((dt - 0.125 * 0.013 * 0.013).abs() < 1e-15);
        // k diffusion with σ_k < 1 is more restrictive than the momentum viscosity.
        let (dt, lim) = l.step_with_diffusion(0.013, 35.0, 0.0, 1.0, 1.0 / 0.7);
        assert_eq!(lim, Limiter::Diffusion);
        assert!((dt - 0.125 * 0.013 * 0.013 * 0.7).abs() < 1e-15);
        let (_, lim) = l.step_with_diffusion(0.013, 35.0, 0.0, 1.0, 0.5);
        assert_eq!(lim, Limiter::Viscous);
    }
}

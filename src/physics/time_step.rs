//! The time step (eq. 32–35):
//!
//! ```text
//! δt = min( δt_forces, δt_CFL, δt_visc )
//! δt_CFL    = C_CFL h / c0                      (C_CFL = 0.4)
//! δt_forces = C_f min_a sqrt( h / |f_a| )       (C_f = 0.25)
//! δt_visc   = C_ν h² / ν_max                    (C_ν = 0.125)
//! ```
//! with, beyond the paper, `δt_visc ≤ 0.75 · 2 / (ν_max ρ)`, ρ the viscous operator's
//! spectral radius on the particle lattice (`physics::viscous_lattice`): eq. 35's `C_ν` is
//! a stable step for the paper's kernel and operator, not for every kernel with eq. 23.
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
    /// The spectral radius ρ (1/m²) per unit viscosity of the viscous operator that carries
    /// the molecular and eddy viscosity (`physics::viscous_lattice::spectral_radius`); 0: no
    /// bound beyond eq. 35.
    pub viscous_radius: f64,
    /// The same for eq. 23's form, which carries the artificial viscosity ν_α under Morris'
    /// operators (1/m²; 0: none).
    pub artificial_radius: f64,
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

    /// The operators' stability bound `0.75 · 2 / (ρ ν_max + ρ_α ν_α)` (s) for the largest
    /// viscosity `nu_max` (m²/s), of which `nu_alpha` (m²/s) is the artificial viscosity that
    /// eq. 23's form carries under Morris' operators; infinite where no radius is set.
    pub fn operator_bound(&self, nu_max: f64, nu_alpha: f64) -> f64 {
        let stiffness = self.viscous_radius * (nu_max - nu_alpha) + self.artificial_radius * nu_alpha;
        if stiffness > 0.0 {
            2.0 * crate::physics::viscous_lattice::VISCOUS_STABILITY_FRACTION / stiffness
        } else {
            f64::INFINITY
        }
    }

    /// [`StepLimits::step`] with the operators' stability bound
    /// ([`StepLimits::operator_bound`]) and a further diffusion bound `C_ν h² / diff_max` for
    /// the k and ε equations (`diff_max`: their largest diffusivity, m²/s; 0 for none).
    pub fn step_with_diffusion(
        &self,
        h: f64,
        c0: f64,
        f_max: f64,
        nu_max: f64,
        nu_alpha: f64,
        diff_max: f64,
    ) -> (f64, Limiter) {
        let (mut dt, mut lim) = self.step(h, c0, f_max, nu_max);
        let t = self.operator_bound(nu_max, nu_alpha);
        if t < dt {
            dt = t;
            lim = Limiter::Viscous;
        }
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
            viscous_radius: 0.0,
            artificial_radius: 0.0,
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
        let (dt, lim) = l.step_with_diffusion(0.013, 35.0, 0.0, 1.0, 0.0, 1.0 / 0.7);
        assert_eq!(lim, Limiter::Diffusion);
        assert!((dt - 0.125 * 0.013 * 0.013 * 0.7).abs() < 1e-15);
        let (_, lim) = l.step_with_diffusion(0.013, 35.0, 0.0, 1.0, 0.0, 0.5);
        assert_eq!(lim, Limiter::Viscous);
    }

    /// The operators' bound limits where eq. 35 does not: a radius ρ with `0.125 h² ρ > 1.5`
    /// (the cubic spline with eq. 23) takes the step down to `1.5/(ν ρ)`; ν_α counts with
    /// its own radius.
    #[test]
    fn the_operator_bound_limits_a_stiff_operator() {
        let h: f64 = 0.013;
        let mut l = StepLimits {
            cfl: 0.4,
            force: 0.25,
            viscous: 0.125,
            viscous_radius: 15.8 / (h * h),
            artificial_radius: 15.8 / (h * h),
        };
        let (dt, lim) = l.step_with_diffusion(h, 35.0, 0.0, 1.0, 0.0, 0.0);
        assert_eq!(lim, Limiter::Viscous);
        assert!((dt - 1.5 / (15.8 / (h * h))).abs() < 1e-15 * dt.max(1.0));
        assert!(dt < 0.125 * h * h);
        // A radius inside the margin leaves eq. 35's step.
        l.viscous_radius = 4.5 / (h * h);
        l.artificial_radius = 4.5 / (h * h);
        let (dt, _) = l.step_with_diffusion(h, 35.0, 0.0, 1.0, 0.0, 0.0);
        assert_eq!(dt, 0.125 * h * h);
        // Under Morris' operator the artificial viscosity goes with eq. 23's radius.
        l.artificial_radius = 15.8 / (h * h);
        let mixed = l.operator_bound(1.0, 0.5);
        assert!((mixed - 1.5 / (0.5 * 4.5 / (h * h) + 0.5 * 15.8 / (h * h))).abs() < 1e-12 * mixed);
    }
}

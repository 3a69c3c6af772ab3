//! Tait equation of state (eq. 24): `p = (ρ0 c0² / γ) [ (ρ/ρ0)^γ − 1 ]`.

use crate::particles::Real;

/// Tait's law with its constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tait {
    /// Reference density ρ0 (kg/m³).
    pub rho0: f64,
    /// Numerical speed of sound c0 (m/s).
    pub c0: f64,
    /// Exponent γ (7 for water).
    pub gamma: f64,
    /// `B = ρ0 c0² / γ` (Pa).
    pub b: f64,
}

impl Tait {
    /// Builds the law.
    pub fn new(rho0: f64, c0: f64, gamma: f64) -> Self {
        Tait {
            rho0,
            c0,
            gamma,
            b: rho0 * c0 * c0 / gamma,
        }
    }

    /// Pressure (Pa) at density `rho` (kg/m³).
    #[inline(always)]
    pub fn pressure(&self, rho: Real) -> Real {
        let x = rho as f64 / self.rho0;
        let xg = if self.gamma == 7.0 {
            let x2 = x * x;
            x2 * x2 * x2 * x
        } else {
            x.powf(self.gamma)
        };
        (self.b * (xg - 1.0)) as Real
    }

    /// Density (kg/m³) at pressure `p` (Pa): the inverse law.
    pub fn density(&self, p: f64) -> f64 {
        self.rho0 * (1.0 + p / self.b).max(0.0).powf(1.0 / self.gamma)
    }

    /// Compression energy per unit mass (J/kg) at density `rho` (kg/m³): the work
    /// $e(\rho) = \int_{\rho_0}^{\rho} p(\rho')/\rho'^2 \, d\rho'$ stored by compressing
    /// the fluid from ρ0, so that $de/dt = (p/\rho^2)\, d\rho/dt$ (the energy equation of
    /// SPH's continuity and pressure terms). For Tait's law
    /// $e = B \left[ \frac{(\rho/\rho_0)^{\gamma-1} - 1}{(\gamma-1)\rho_0} + \frac{1}{\rho} - \frac{1}{\rho_0} \right] \ge 0$,
    /// zero at ρ0.
    pub fn compression_energy(&self, rho: f64) -> f64 {
        let x = rho / self.rho0;
        let g1 = self.gamma - 1.0;
        self.b * ((x.powf(g1) - 1.0) / (g1 * self.rho0) + 1.0 / rho - 1.0 / self.rho0)
    }

    /// Local speed of sound `c = c0 (ρ/ρ0)^((γ−1)/2)` (m/s).
    pub fn sound_speed(&self, rho: f64) -> f64 {
        self.c0 * (rho / self.rho0).powf(0.5 * (self.gamma - 1.0))
    }
}

/// Applies eq. 24 to every particle: `p[i] = Tait(rho[i])`.
pub fn equation_of_state(eos: &Tait, rho: &[Real], p: &mut [Real]) {
    use rayon::prelude::*;
    p.par_iter_mut()
        .zip(rho.par_iter())
        .for_each(|(p, &r)| *p = eos.pressure(r));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tait_values() {
        let e = Tait::new(1000.0, 35.0, 7.0);
        assert_eq!(e.pressure(1000.0), 0.0);
        // 1 % compression: B ((1.01)^7 - 1) with B = 1000·35²/7 = 175000 Pa.
        let p = e.pressure(1010.0);
        assert!((p - 175000.0 * (1.01f64.powi(7) - 1.0)).abs() < 1e-6);
        assert!(e.pressure(990.0) < 0.0);
        // Inverse.
        for p in [-1000.0, 0.0, 4905.0, 1e5] {
            assert!((e.pressure(e.density(p)) - p).abs() < 1e-6 * (1.0 + p.abs()));
        }
        // Small-compression limit: dp/dρ = c0².
        let d = 1e-4;
        assert!(((e.pressure(1000.0 + d) - e.pressure(1000.0 - d)) / (2.0 * d) - 35.0 * 35.0).abs() < 1e-3);
        let e5 = Tait::new(1000.0, 10.0, 5.0);
        assert!((e5.pressure(1010.0) - 20000.0 * (1.01f64.powf(5.0) - 1.0)).abs() < 1e-6);
    }

    #[test]
    fn compression_energy_is_the_integral_of_p_over_rho_squared() {
        let e = Tait::new(1000.0, 35.0, 7.0);
        assert_eq!(e.compression_energy(1000.0), 0.0);
        for rho in [950.0, 990.0, 1000.5, 1010.0, 1080.0] {
            // de/dρ = p/ρ² (central difference).
            let d = 1e-3;
            let de = (e.compression_energy(rho + d) - e.compression_energy(rho - d)) / (2.0 * d);
            let want = e.pressure(rho) / (rho * rho);
            assert!((de - want).abs() < 1e-6 * (1.0 + want.abs()), "ρ {rho}: {de} vs {want}");
            // Energy stored either way of ρ0.
            assert!(e.compression_energy(rho) > 0.0);
        }
        // Small compressions: e ≈ c0² (δρ/ρ0)² / 2.
        let s = 1e-4;
        let small = e.compression_energy(1000.0 * (1.0 + s));
        assert!((small / (0.5 * 35.0 * 35.0 * s * s) - 1.0).abs() < 1e-3, "{small}");
        let e5 = Tait::new(1000.0, 10.0, 5.0);
        let de5 = (e5.compression_energy(1010.001) - e5.compression_energy(1009.999)) / 0.002;
        assert!(
            (de5 - e5.pressure(1010.0) / (1010.0 * 1010.0)).abs() < 1e-6,
            "γ = 5: {de5}"
        );
    }
}

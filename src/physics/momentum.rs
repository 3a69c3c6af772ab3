//! Momentum (eq. 21–23):
//!
//! ```text
//! du_a/dt = − Σ_b m_b ( p_a/ρ_a² + p_b/ρ_b² + Π_ab ) ∇_a w_ab + g
//! Π_ab    = − 2(d+2) (ν_a + ν_b)/(ρ_a + ρ_b) · (u_ab · r_ab)/(r² + η²),   η = 0.1 h
//! ```
//! where `ν = ν_T + ν_molecular` (+ the artificial `ν_α` of [`artificial_viscosity`] when
//! `numerics.artificial_viscosity` > 0). The bracket is symmetric in `a, b` and `∇_a w_ab` is
//! antisymmetric, so the pair forces `m_a m_b (…) ∇_a w_ab` cancel in pairs: total momentum is
//! conserved to round-off (tested in `simulation`).

use crate::particles::Real;

/// `p_a / ρ_a²` (m⁵/(kg s²)), precomputed once per particle.
#[inline(always)]
pub fn pressure_over_rho2(p: Real, rho: Real) -> Real {
    p / (rho * rho)
}

/// The viscous term Π_ab of eq. 23 (m⁵/(kg s²) like `p/ρ²`).
///
/// `dim` is the number of space dimensions `d`; `nu_sum = ν_a + ν_b` (m²/s);
/// `rho_sum = ρ_a + ρ_b`; `u_dot_r = u_ab · r_ab` (m²/s); `r2 = |r_ab|²`; `eta2 = η²` (m²).
#[inline(always)]
pub fn viscous_pi(dim: usize, nu_sum: Real, rho_sum: Real, u_dot_r: Real, r2: Real, eta2: Real) -> Real {
    -2.0 * (dim as Real + 2.0) * nu_sum / rho_sum * u_dot_r / (r2 + eta2)
}

/// The kinematic viscosity (m²/s) that stands for an artificial viscosity of coefficient
/// `alpha` = α (dimensionless) in the viscous term Π_ab of eq. 23:
///
/// ```text
/// ν_α = α h c0 / (2(d + 2))
/// ```
///
/// With `ν_a + ν_b = 2 ν_α` and `ρ_a + ρ_b = 2 ρ̄`, Π_ab becomes Monaghan's (1992)
/// `−α c0 h (u_ab · r_ab)/(ρ̄ (r² + η²))`, the artificial viscosity of DualSPHysics
/// (`Visco`, α = 0.01 by default there) and of δ-SPH (Antuono et al. 2010, which applies it to
/// approaching and receding pairs alike, as here). `h` (m), `c0` (m/s), `dim` = d.
#[inline]
pub fn artificial_viscosity(alpha: f64, h: f64, c0: f64, dim: usize) -> f64 {
    alpha * h * c0 / (2.0 * (dim as f64 + 2.0))
}

/// The pair bracket of eq. 21 multiplied by `m_b` and `F(r)`: the acceleration of `a` due to
/// `b` is `−momentum_coefficient · r_ab`.
#[inline(always)]
pub fn momentum_coefficient(m_b: Real, pa_rho2: Real, pb_rho2: Real, pi_ab: Real, grad_factor: Real) -> Real {
    m_b * (pa_rho2 + pb_rho2 + pi_ab) * grad_factor
}

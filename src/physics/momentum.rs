//! Momentum (eq. 21–23), with Monaghan's viscous term (`numerics.viscous_operator =
//! "monaghan"`, the paper's):
//!
//! ```text
//! du_a/dt = − Σ_b m_b ( p_a/ρ_a² + p_b/ρ_b² + Π_ab ) ∇_a w_ab + g
//! Π_ab    = − 2(d+2) (ν_a + ν_b)/(ρ_a + ρ_b) · (u_ab · r_ab)/(r² + η²),   η = 0.1 h
//! ```
//! where `ν = ν_T + ν_molecular` (+ the artificial `ν_α` of [`artificial_viscosity`] when
//! `numerics.artificial_viscosity` > 0). The bracket is symmetric in `a, b` and `∇_a w_ab` is
//! antisymmetric, so the pair forces `m_a m_b (…) ∇_a w_ab` cancel in pairs: total momentum is
//! conserved to round-off (tested in `simulation`).
//!
//! Morris, Fox & Zhu's (1997) viscous term (`numerics.viscous_operator = "morris"`) replaces
//! Π_ab by a force along the relative velocity:
//!
//! ```text
//! du_a/dt = − Σ_b m_b ( p_a/ρ_a² + p_b/ρ_b² ) ∇_a w_ab
//!           + Σ_b m_b 2 (ν_a + ν_b)/(ρ_a + ρ_b) · (r_ab · ∇_a w_ab)/(r² + η²) · u_ab + g
//! ```
//!
//! For a shear `u(y)` Monaghan's term goes through the fourth moment
//! `4ν Σ_b V_b x² y² F/(r² + η²)` of the kernel on the particle lattice, which at h = 1.3 dx is
//! 0.91 (square lattice) of its continuum value; Morris' goes through the isotropic second
//! moment `Σ_b V_b r² F/(r² + η²)`, within about 1 % of −d on any lattice with full support
//! (docs/validation.md, "Viscous operator"). Its scalar is symmetric in `a, b` and `u_ab`
//! antisymmetric, so its pair forces cancel too (linear momentum conserved; angular momentum
//! is not, as for Morris' form in general). With ρ_a = ρ_b = ρ and one ν it is Morris'
//! `(μ_a + μ_b)/(ρ_a ρ_b)`; the sum `ν_a + ν_b` (not a harmonic mean) keeps the eddy
//! viscosity of the closures entering as in eq. 23, so that the two operators differ only
//! in the direction of the force.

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

/// The scalar of Morris et al.'s (1997) viscous term: the acceleration of `a` due to `b` is
/// `morris_coefficient · u_ab` (`u_ab = u_a − u_b`), with
/// `m_b 2 (ν_a + ν_b)/(ρ_a + ρ_b) · F r²/(r² + η²)`, `F = w'(r)/r` (`grad_factor`, < 0).
/// Arguments as in [`viscous_pi`] and [`momentum_coefficient`] (m³/(kg s), i.e. 1/s per
/// kg/m³ of `m_b`).
#[inline(always)]
pub fn morris_coefficient(m_b: Real, nu_sum: Real, rho_sum: Real, r2: Real, eta2: Real, grad_factor: Real) -> Real {
    2.0 * m_b * nu_sum / rho_sum * grad_factor * r2 / (r2 + eta2)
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

//! Continuity (eq. 20): `dρ_a/dt = Σ_b m_b u_ab · ∇_a w_ab`.
//!
//! Summed over every neighbour for fluid particles; for wall particles over fluid neighbours
//! only (model.md section 5: wall density follows the fluid's flux through the wall).

use crate::particles::Real;

/// The pair contribution `m_b u_ab · ∇_a w_ab`, with `∇_a w_ab = F(r) r_ab` and
/// `u_dot_r = u_ab · r_ab` (kg/m³/s).
#[inline(always)]
pub fn continuity_term(m_b: Real, u_dot_r: Real, grad_factor: Real) -> Real {
    m_b * u_dot_r * grad_factor
}

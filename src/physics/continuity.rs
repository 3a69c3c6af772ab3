//! Continuity (eq. 20): `dρ_a/dt = Σ_b m_b u_ab · ∇_a w_ab`.
//!
//! Summed over every neighbour for fluid particles; for wall particles over fluid neighbours
//! only (model.md section 5: wall density follows the fluid's flux through the wall).
//!
//! With the kernel-corrected pressure term (`numerics.pressure_gradient = "corrected"`) the
//! fluid pairs take `∇_a w_ab → B_a ∇_a w_ab` here too ([`corrected_velocity_dot`]): the
//! continuity equation is then the dual of the pressure term, so that the work of the pressure
//! forces is the change of the compression energy (the energy budget closes, `tests/energy.rs`),
//! and the velocity divergence is exact for a linear velocity field on any arrangement.

use crate::particles::Real;

/// The pair contribution `m_b u_ab · ∇_a w_ab`, with `∇_a w_ab = F(r) r_ab` and
/// `u_dot_r = u_ab · r_ab` (kg/m³/s).
#[inline(always)]
pub fn continuity_term(m_b: Real, u_dot_r: Real, grad_factor: Real) -> Real {
    m_b * u_dot_r * grad_factor
}

/// `u_ab · B_a r_ab` (m²/s), the velocity factor of the corrected continuity term
/// `m_b u_ab · B_a ∇_a w_ab = continuity_term(m_b, u_ab · B_a r_ab, F)` between fluid particles
/// with the kernel-corrected pressure term:
///
/// ```text
/// dρ_a/dt = Σ_b m_b u_ab · B_a ∇_a w_ab        (b fluid)
///         + Σ_w m_w u_aw · ∇_a w_aw            (w wall: the symmetric form, as in momentum)
/// ```
///
/// `b_a_r` = `B_a r_ab` (m), with `B_a` from `physics::momentum::kernel_correction`
/// (dimensionless) and `r_ab = x_a − x_b`, the vector the pressure term's pair also reads;
/// `u_a` the particle's velocity (m/s), `vel` every particle's, `b` the neighbour. The pressure term `−Σ_b m_b (p_a/ρ_a² B_a + p_b/ρ_b² B_b) ∇_a w_ab` does
/// work `−Σ_a m_a p_a/ρ_a² Σ_b m_b u_ab · B_a ∇_a w_ab` on the fluid (summing each pair's two
/// halves), which is minus the rate of the compression energy `Σ_a m_a e(ρ_a)`, `de/dρ =
/// p/ρ²`, exactly when continuity carries the same `B_a`. With the uncorrected continuity the
/// two differ by `Σ_b m_b u_ab · (B_a − I) ∇_a w_ab` per particle, and a collapsing column
/// gains energy (6 % of the potential energy it releases, `tests/energy.rs`).
#[inline(always)]
pub fn corrected_velocity_dot<const D: usize>(
    u_a: &[Real; D],
    vel: &[Vec<Real>; D],
    b: usize,
    b_a_r: &[f64; D],
) -> Real {
    let mut s: Real = 0.0;
    for d in 0..D {
        s += (u_a[d] - vel[d][b]) * b_a_r[d] as Real;
    }
    s
}

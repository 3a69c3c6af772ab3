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
//! (`physics::viscous_lattice::monaghan_shear_factor`; docs/validation.md, "poiseuille"). Its scalar is symmetric in `a, b` and `u_ab`
//! antisymmetric, so its pair forces cancel too (linear momentum conserved; angular momentum
//! is not, as for Morris' form in general). With ρ_a = ρ_b = ρ and one ν it is Morris'
//! `(μ_a + μ_b)/(ρ_a ρ_b)`; the sum `ν_a + ν_b` (not a harmonic mean) keeps the eddy
//! viscosity of the closures entering as in eq. 23, so that the two operators differ only
//! in the direction of the force.

use crate::kernel::{Kernel, SphKernel};
use crate::neighbours::{CellGrid, NeighbourList};
use crate::particles::{Kind, Particles, Real};
use crate::physics::small_matrix::{identity, invert};
use rayon::prelude::*;

/// `η² = (0.1 h)²` of eq. 23 (m²) for the smoothing length `h` (m): keeps `1/(r² + η²)`
/// finite as `r → 0`.
pub fn eta2(h: f64) -> f64 {
    (0.1 * h).powi(2)
}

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

/// A particle's kernel sum `Σ_b V_b w_ab` (itself included) below which its support is not
/// full (a free surface): [`morris_normalisation`] leaves it at 1 there.
pub const FULL_SUPPORT_SUM: f64 = 0.9;

/// The bound of [`morris_normalisation`]: `c_a` within `[1/(1 + this), 1 + this]`. The
/// lattice factors it corrects are within 4 % (Wendland C2 at h = 1.3 dx); the bound keeps a
/// particle with a support only just full from gaining much.
pub const NORMALISATION_BOUND: f64 = 0.1;

/// The renormalisation of Morris et al.'s viscous term per particle
/// (`numerics.viscous_operator = "morris_renormalised"`), into `out` (one per particle):
///
/// ```text
/// c_a = d / (− Σ_b V_b F_ab r_ab⁴/(r_ab² + η²)),   V_b = m_b/ρ_b,   F = w'(r)/r
/// ```
///
/// over every neighbour, fluid and wall. The sum is the second moment through which Morris'
/// term acts (−d in the continuum without η: `∫ r² F dV = ∫ r w' dV = −d`), so the pair term
/// scaled by `(c_a + c_b)/2` (fluid pairs: symmetric, the pair forces stay antisymmetric) or
/// `c_a` (pairs with a wall particle, which feels no force) gives `ν ∇²u` exactly for a
/// quadratic `u` on any lattice with the square or hexagonal symmetry, instead of 0.96–1.0 of
/// it at h = 1.3 dx. It is the scalar first-moment renormalisation of the Laplacian
/// (`c_a = d / (−Σ_b V_b r_ab · ∇_a w_ab)`, cf. Fatehi & Manzari 2011, Schwaiger 2008's
/// scalar variant) with the η² of the operator in the moment. Only particles with full
/// support are renormalised: where `Σ_b V_b w_ab` (with `a` itself) is below
/// [`FULL_SUPPORT_SUM`] `c_a = 1`, and `c_a` is bounded by [`NORMALISATION_BOUND`]. Wall
/// particles get 1 (not read).
pub fn morris_normalisation<K: SphKernel, const D: usize>(
    kern: &Kernel<K>,
    grid: &CellGrid<D>,
    p: &Particles<D>,
    eta2: f64,
    out: &mut Vec<Real>,
) {
    let n = p.len();
    out.resize(n, 1.0);
    let (pos, rho, mass, kind, cell) = (&p.pos, &p.rho, &p.mass, &p.kind, &p.cell);
    let (support2, w0) = (kern.support2, kern.w(0.0));
    let any_periodic = grid.periodic.iter().any(Option::is_some);
    // V_b = m_b/ρ_b per pair: the same bits as once per particle, and no buffer
    let vol = |b: usize| mass[b] as f64 / rho[b] as f64;
    // Per particle: the neighbours listed first (`CellGrid::gather_neighbours`, branch-free),
    // then summed in cell order.
    out.par_iter_mut()
        .with_min_len(512)
        .enumerate()
        .for_each_init(NeighbourList::<D>::default, |list, (a, c)| {
            *c = 1.0;
            if kind[a] != Kind::Fluid {
                return;
            }
            let xa: [f64; D] = std::array::from_fn(|d| pos[d][a]);
            let (mut moment, mut sum) = (0.0f64, vol(a) * w0);
            grid.gather_neighbours(pos, xa, cell[a] as usize, support2, a, list);
            for &b in &list.idx[..list.len] {
                let b = b as usize;
                let (_, r2) = grid.separation(pos, xa, b, any_periodic);
                let r = r2.sqrt();
                let v_b = vol(b);
                moment -= v_b * kern.grad_factor(r) * r2 * r2 / (r2 + eta2);
                sum += v_b * kern.w(r);
            }
            if sum >= FULL_SUPPORT_SUM && moment > 0.0 {
                let b = NORMALISATION_BOUND;
                *c = (D as f64 / moment).clamp(1.0 / (1.0 + b), 1.0 + b) as Real;
            }
        });
}

/// The truncation `h |Σ_b V_b ∇_a w_ab|` (dimensionless: the kernel's first moment, zero in a
/// full support) at and above which [`kernel_correction`] leaves `B_a` the identity. In the
/// hydrostatic tank at h = 1.5 dx it is 0.3–0.56 on the surface, 0.12–0.24 one row below, at
/// most 0.04 two rows below and under 0.01 deeper; in the sheared channel's bulk under 0.01.
pub const CORRECTION_TRUNCATED: f64 = 0.1;

/// The truncation at and below which [`kernel_correction`] applies the full `A_a⁻¹`; between
/// this and [`CORRECTION_TRUNCATED`], `B_a` goes linearly from `A_a⁻¹` to the identity, so that
/// no particle's force jumps as the surface comes near.
pub const CORRECTION_FULL: f64 = 0.05;

/// The kernel-gradient correction matrix of each particle (`numerics.pressure_gradient =
/// "corrected"`), into `out` (one per particle, row-major `D × D`, dimensionless):
///
/// ```text
/// A_a = Σ_b V_b ∇_a w_ab ⊗ (x_b − x_a) = − Σ_b V_b F_ab r_ab ⊗ r_ab
/// g_a = h |Σ_b V_b ∇_a w_ab|
/// B_a = I + s_a (A_a⁻¹ − I),   s_a = clamp((g_t − g_a)/(g_t − g_f), 0, 1)
/// ```
///
/// over every neighbour, fluid and wall (`V_b = m_b/ρ_b`, `F = w'(r)/r`, `r_ab = x_a − x_b`,
/// `g_t` = [`CORRECTION_TRUNCATED`], `g_f` = [`CORRECTION_FULL`]). `A_a⁻¹ ∇_a w_ab`
/// differentiates every linear field exactly (Bonet & Lok 1999, Comput. Methods Appl. Mech.
/// Engrg. 180, 97–115). `A_a` is symmetric and the identity in the continuum. The correction
/// is meant for the anisotropy of a full support (a sheared or stretched arrangement, where
/// `A_a ≠ I` but `g_a ≈ 0`), not for a truncated one (the free surface, where the symmetric
/// form already does right: its pressure vanishes there). Wall particles get `I` (not read).
///
/// In the pressure term `−Σ_b m_b (p_a/ρ_a² B_a + p_b/ρ_b² B_b) ∇_a w_ab` between fluid
/// particles (the conservative form of the kernel correction of Zhang, Adams & Hu in
/// SPHinXsys) the pair force stays antisymmetric. Its virial in a uniform pressure,
/// `Σ_b V_b (B_a F_ab r_ab) ⊗ r_ab = −B_a A_a = −I` where `s_a = 1`, has no off-diagonal part
/// whatever the arrangement: the pressure carries no shear stress through a sheared lattice,
/// which the symmetric form does (docs/schemes.md, the channel).
///
/// Continuity's fluid pairs carry the same `B_a` (`continuity::corrected_velocity_dot`), the
/// dual of this term, so that the pressure forces' work is the compression energy's change.
///
/// The pairs with a wall particle keep the symmetric form `−m_w (p_a/ρ_a² + p_w/ρ_w²) ∇_a w_aw`:
/// the wall's reaction is of order `p/h` per pair and points along the wall's normal, and
/// `B_a` on it would turn it by `B_a`'s off-diagonal part (1e-3 in a sheared layer over a
/// bed), a shear stress on the bed of order `B_xy ρ g h` that no flow made (tested in
/// `physics_operators`).
pub fn kernel_correction<K: SphKernel, const D: usize>(
    kern: &Kernel<K>,
    grid: &CellGrid<D>,
    p: &Particles<D>,
    out: &mut Vec<[[f64; D]; D]>,
) {
    let n = p.len();
    out.resize(n, identity());
    let (pos, rho, mass, kind, cell) = (&p.pos, &p.rho, &p.mass, &p.kind, &p.cell);
    let (support2, h) = (kern.support2, kern.h);
    let any_periodic = grid.periodic.iter().any(Option::is_some);
    out.par_iter_mut()
        .with_min_len(512)
        .enumerate()
        .for_each_init(NeighbourList::<D>::default, |list, (a, b_a)| {
            *b_a = identity();
            if kind[a] != Kind::Fluid {
                return;
            }
            let xa: [f64; D] = std::array::from_fn(|d| pos[d][a]);
            let mut m = [[0.0f64; D]; D];
            let mut grad_c = [0.0f64; D];
            grid.gather_neighbours(pos, xa, cell[a] as usize, support2, a, list);
            for &b in &list.idx[..list.len] {
                let b = b as usize;
                let (r, r2) = grid.separation(pos, xa, b, any_periodic);
                let f = mass[b] as f64 / rho[b] as f64 * kern.grad_factor(r2.sqrt());
                for i in 0..D {
                    grad_c[i] += f * r[i];
                    for j in 0..D {
                        m[i][j] -= f * r[i] * r[j];
                    }
                }
            }
            let g = h * grad_c.iter().map(|x| x * x).sum::<f64>().sqrt();
            let s = ((CORRECTION_TRUNCATED - g) / (CORRECTION_TRUNCATED - CORRECTION_FULL)).clamp(0.0, 1.0);
            if s > 0.0 {
                if let Some(inv) = invert(&m) {
                    *b_a = std::array::from_fn(|i| {
                        std::array::from_fn(|j| {
                            let id = if i == j { 1.0 } else { 0.0 };
                            id + s * (inv[i][j] - id)
                        })
                    });
                }
            }
        });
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

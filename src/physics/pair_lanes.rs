//! Fluid–fluid pairs of continuity (eq. 20) and momentum (eq. 21–23), eight pairs at a time
//! in single precision (`numerics.pair_precision = "single"`, the default).
//!
//! The pair loop of `Simulation::interactions` is bound by its square root and divisions. For
//! the pairs of two fluid particles (the great majority) this module evaluates
//!
//! ```text
//! dρ_a/dt  += m_b (u_ab · r_ab) F_ab                                             (eq. 20)
//! du_a/dt  −= m_b (p_a/ρ_a² + p_b/ρ_b² + Π_ab) F_ab r_ab                         (eq. 21)
//! Π_ab      = −2 (d + 2) (ν_a + ν_b) (u_ab · r_ab) / ((ρ_a + ρ_b)(r_ab² + η²))   (eq. 23)
//! ```
//!
//! with `F_ab = w'(r)/r`, on eight lanes of `f32`, the neighbours taken eight at a time in
//! list order (the last batch padded with particle `a` itself, whose terms are exactly zero:
//! `r_aa = 0`). Π takes one division instead of the double path's two.
//!
//! Precision: `r_ab = x_a − x_b` and `u_ab` are formed in `f64` and rounded once, so single
//! precision costs no resolution far from the origin; each lane sums its few pairs in `f32`
//! and the eight lanes are added in `f64`, in index order, so the result does not depend on
//! the thread count. Only correctly rounded IEEE operations are used (no fused
//! multiply-add, no approximate reciprocal or square root): `wide::f32x8` compiles to SSE on
//! any x86-64 and to plain `f32` elsewhere, with the same bits.
//!
//! The velocity-gradient pass of the closures (eq. 26, `Simulation::strain_pass`) uses the
//! same lanes ([`gradient_pairs`]), and so does the pass that evaluates each pair once for
//! both particles (`Simulation::fluid_pairs_once`, [`fluid_pairs_both`]: the same pair
//! values, handed to the neighbour with `m_a` for `m_b` and the force turned).
//!
//! The diffusion of k and ε (eq. 28) between fluid particles rides in the same lanes:
//! `(m_b/ρ_b) (ν_T,a + ν_T,b)/σ φ_ab F r²/(r² + η²)`, one division shared by k and ε. So does
//! the density diffusion of Molteni & Colagrossi and of Fourtakas et al.
//! (`physics::density_diffusion`, fluid pairs only): `δ h c0 ψ̂_ab F m_b/ρ_b` with
//! `ψ̂_ab = 2 (ρ_a − ρ_b)` or `2 [(ρ_a − ρ_b) − (ρ0 g·r_ab/c0²)(2ρ0/(ρ_a + ρ_b))^{γ−2}]`
//! ([`LaneDiffusion`]), `ρ_a − ρ_b` formed in `f64` and rounded once; for `b` the same `ψ̂_ab F`
//! with `−m_a/ρ_a` (`ψ̂_ba = −ψ̂_ab`). Pairs with a wall particle and Antuono's term (which
//! needs a renormalised gradient pass) stay on the double-precision path
//! (`Simulation::interactions` decides).

use crate::case::schema::DiffusionKind;
use crate::kernel::SphKernel;
use crate::neighbours::CellGrid;
use crate::particles::{Kind, PressureReal, Real, TurbReal};
use wide::f32x8;

/// Pairs per batch.
pub const LANES: usize = 8;

/// The per-particle arrays the pair terms read.
#[derive(Clone, Copy)]
pub struct PairFields<'a, const D: usize> {
    /// Positions (m).
    pub pos: &'a [Vec<f64>; D],
    /// Velocities (m/s).
    pub vel: &'a [Vec<Real>; D],
    /// Masses (kg; kg/m in 2D).
    pub mass: &'a [Real],
    /// Densities (kg/m³).
    pub rho: &'a [Real],
    /// `p/ρ²` (m⁵/(kg s²) in 3D units; see `Simulation::interactions`).
    pub pr2: &'a [PressureReal],
    /// Eddy viscosities ν_T (m²/s).
    pub nu_t: &'a [TurbReal],
    /// k (m²/s²): read when [`PairConstants::transport`] is not [`Transport::None`].
    pub k: &'a [TurbReal],
    /// ε (m²/s³): read for [`Transport::KEpsilon`].
    pub eps: &'a [TurbReal],
    /// `c_b` of Morris' renormalised viscous term (`momentum::morris_normalisation`): read
    /// when [`PairConstants::norm_a`] is not zero (may be empty otherwise).
    pub visc_norm: &'a [Real],
}

impl<const D: usize> PairFields<'_, D> {
    /// Panics unless every array the pairs read has the particle count (`pr2` only when
    /// `pressure`): the lanes' loads rely on it.
    fn assert_lengths(&self, pressure: bool, renormalised: bool) {
        let n = self.mass.len();
        assert!(
            self.rho.len() == n && self.nu_t.len() == n && (!pressure || self.pr2.len() == n),
            "pair_lanes: the per-particle arrays differ in length"
        );
        assert!(
            (!renormalised && self.visc_norm.is_empty()) || self.visc_norm.len() == n,
            "pair_lanes: the per-particle arrays differ in length"
        );
        for d in 0..D {
            assert!(
                self.pos[d].len() == n && self.vel[d].len() == n,
                "pair_lanes: the per-particle arrays differ in length"
            );
        }
    }
}

/// Which turbulence quantities the pairs diffuse (eq. 28).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    /// None (no transported closure).
    None,
    /// k (the one-equation model).
    K,
    /// k and ε.
    KEpsilon,
}

/// The density diffusion the lanes add to continuity between fluid particles
/// (`physics::density_diffusion::DensityDiffusion::lane_terms`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneDiffusion<const D: usize> {
    /// `None`, `MolteniColagrossi` or `Fourtakas` (Antuono's term is not in the lanes).
    pub kind: DiffusionKind,
    /// `2 δ h c0` (m²/s).
    pub coefficient2: f32,
    /// `ρ0 g / c0²` (kg/m⁴ per component), Fourtakas' hydrostatic density gradient at `ρ0`.
    pub hydrostatic_gradient: [f32; D],
    /// `2 ρ0` (kg/m³).
    pub two_rho0: f32,
    /// `γ − 2` of Fourtakas' `(ρ0/ρ̄)^{γ−2}` (an integer: the lanes raise to it by
    /// multiplication).
    pub power: u32,
}

impl<const D: usize> LaneDiffusion<D> {
    /// No density diffusion in the lanes.
    pub const OFF: LaneDiffusion<D> = LaneDiffusion {
        kind: DiffusionKind::None,
        coefficient2: 0.0,
        hydrostatic_gradient: [0.0; D],
        two_rho0: 0.0,
        power: 0,
    };

    /// True unless the kind is `None`.
    #[inline(always)]
    pub fn is_on(&self) -> bool {
        self.kind != DiffusionKind::None
    }
}

/// The constants of particle `a` and of the scheme.
#[derive(Clone, Copy, Debug)]
pub struct PairConstants<const D: usize> {
    /// Index of particle `a` (pads the last batch).
    pub a: u32,
    /// `x_a` (m).
    pub xa: [f64; D],
    /// `u_a` (m/s).
    pub ua: [f64; D],
    /// `ρ_a` (kg/m³).
    pub rho_a: f64,
    /// `p_a / ρ_a²`.
    pub pa_rho2: f32,
    /// `ν_T,a + 2 ν` (m²/s): `ν_a + ν_b = this + ν_T,b`.
    pub nu_a: f32,
    /// `1/h` (1/m).
    pub inv_h: f32,
    /// `σ_d / h^(d+2)` (1/m^(d+2)).
    pub grad_norm: f32,
    /// `η² = 0.01 h²` (m²).
    pub eta2: f32,
    /// The transported quantities.
    pub transport: Transport,
    /// `ν_T,a` (m²/s), for the diffusion of k and ε.
    pub nu_t_a: f32,
    /// `k_a` (m²/s²).
    pub k_a: f32,
    /// `ε_a` (m²/s³).
    pub eps_a: f32,
    /// `1/σ_k`.
    pub inv_sigma_k: f32,
    /// `1/σ_ε`.
    pub inv_sigma_eps: f32,
    /// Morris et al.'s (1997) viscous term (`numerics.viscous_operator = "morris"`,
    /// `physics::momentum::morris_coefficient`) instead of Π_ab (eq. 23).
    pub morris: bool,
    /// With [`PairConstants::morris`]: `2 ν_α` (m²/s), the artificial viscosity, kept in
    /// Π_ab (eq. 23); zero without it. (With Monaghan's Π it is in [`PairConstants::nu_a`].)
    pub nu_art2: f32,
    /// With [`PairConstants::morris`]: `c_a` of the renormalised term
    /// (`viscous_operator = "morris_renormalised"`), each pair scaled by `(c_a + c_b)/2`; zero:
    /// not renormalised.
    pub norm_a: f32,
    /// Density diffusion between fluid particles ([`LaneDiffusion::OFF`] for a wall
    /// particle `a`, whose continuity has none).
    pub diffusion: LaneDiffusion<D>,
    /// `m_a / ρ_a` (m³; m² in 2D): the volume [`fluid_pairs_both`] hands the neighbours'
    /// density diffusion (read only with [`PairConstants::diffusion`] on).
    pub vol_a: f32,
}

impl<const D: usize> PairConstants<D> {
    /// The constants of particle `a` at `xa` with velocity `ua` for the kernel's
    /// `(1/h, σ_d/h^(d+2))` (`Kernel::lane_constants`); the momentum and transport constants
    /// zero (what [`gradient_pairs`] and a continuity-only pass read).
    pub fn at(a: usize, xa: [f64; D], ua: [f64; D], (inv_h, grad_norm): (f32, f32)) -> Self {
        PairConstants {
            a: a as u32,
            xa,
            ua,
            rho_a: 0.0,
            pa_rho2: 0.0,
            nu_a: 0.0,
            inv_h,
            grad_norm,
            eta2: 0.0,
            transport: Transport::None,
            nu_t_a: 0.0,
            k_a: 0.0,
            eps_a: 0.0,
            inv_sigma_k: 0.0,
            inv_sigma_eps: 0.0,
            morris: false,
            nu_art2: 0.0,
            norm_a: 0.0,
            diffusion: LaneDiffusion::OFF,
            vol_a: 0.0,
        }
    }
}

/// One batch of pairs, lane by lane.
#[derive(Clone, Copy, Debug)]
struct Lanes<const D: usize> {
    r: [[f32; LANES]; D],
    u: [[f32; LANES]; D],
    m: [f32; LANES],
    pr2: [f32; LANES],
    nu: [f32; LANES],
    rho_sum: [f32; LANES],
    rho: [f32; LANES],
    nu_t: [f32; LANES],
    k: [f32; LANES],
    eps: [f32; LANES],
    norm: [f32; LANES],
    drho: [f32; LANES],
}

impl<const D: usize> Default for Lanes<D> {
    fn default() -> Self {
        Lanes {
            r: [[0.0; LANES]; D],
            u: [[0.0; LANES]; D],
            m: [0.0; LANES],
            pr2: [0.0; LANES],
            nu: [0.0; LANES],
            rho_sum: [0.0; LANES],
            rho: [0.0; LANES],
            nu_t: [0.0; LANES],
            k: [0.0; LANES],
            eps: [0.0; LANES],
            norm: [0.0; LANES],
            drho: [0.0; LANES],
        }
    }
}

/// The batches' sums, lane by lane (each lane sums a few pairs in `f32`; the lanes are added
/// in `f64`, in index order, at the end).
#[derive(Clone, Copy, Debug)]
struct LaneSums<const D: usize> {
    drho: f32x8,
    acc: [f32x8; D],
    dk: f32x8,
    deps: f32x8,
}

/// The sums of [`fluid_pairs`] over the fluid neighbours of one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairSums<const D: usize> {
    /// `Σ_b` of the continuity terms (kg/(m³ s)).
    pub drho: f64,
    /// `Σ_b` of the momentum terms (m/s²).
    pub acc: [f64; D],
    /// `Σ_b` of the diffusion terms of k (m²/s³).
    pub dk: f64,
    /// `Σ_b` of the diffusion terms of ε (m²/s⁴).
    pub deps: f64,
}

impl<const D: usize> LaneSums<D> {
    fn new() -> Self {
        LaneSums {
            drho: f32x8::ZERO,
            acc: [f32x8::ZERO; D],
            dk: f32x8::ZERO,
            deps: f32x8::ZERO,
        }
    }

    /// The lanes added in index order, in `f64`.
    #[inline(always)]
    fn total(&self) -> PairSums<D> {
        let sum = |v: f32x8| v.to_array().iter().fold(0.0f64, |s, &x| s + x as f64);
        PairSums {
            drho: sum(self.drho),
            acc: std::array::from_fn(|d| sum(self.acc[d])),
            dk: sum(self.dk),
            deps: sum(self.deps),
        }
    }
}

/// `(r_ab, r², u_ab · r_ab, F = w'(r)/r, u_ab)` of one batch, shared by [`terms`] and
/// [`terms_both`].
#[inline(always)]
#[allow(clippy::type_complexity)]
fn geometry<K: SphKernel, const D: usize>(
    l: &Lanes<D>,
    c: &PairConstants<D>,
) -> ([f32x8; D], f32x8, f32x8, f32x8, [f32x8; D]) {
    let r: [f32x8; D] = std::array::from_fn(|d| f32x8::from(l.r[d]));
    let u: [f32x8; D] = std::array::from_fn(|d| f32x8::from(l.u[d]));
    let mut r2 = f32x8::ZERO;
    let mut u_dot_r = f32x8::ZERO;
    for d in 0..D {
        r2 += r[d] * r[d];
        u_dot_r += u[d] * r[d];
    }
    let fw = K::shape_deriv_over_q_x8(r2.sqrt() * f32x8::splat(c.inv_h)) * f32x8::splat(c.grad_norm);
    (r, r2, u_dot_r, fw, u)
}

/// Π_ab of eq. 23 with `ν_a + ν_b = c.nu_art2` (the artificial viscosity beside Morris'
/// term), one division; zero lanes without it.
#[inline(always)]
fn artificial_pi<const D: usize>(l: &Lanes<D>, c: &PairConstants<D>, r2: f32x8, u_dot_r: f32x8) -> f32x8 {
    if c.nu_art2 == 0.0 {
        return f32x8::ZERO;
    }
    let visc = f32x8::splat(-2.0 * (D as f32 + 2.0) * c.nu_art2);
    visc * u_dot_r / (f32x8::from(l.rho_sum) * (r2 + f32x8::splat(c.eta2)))
}

/// Morris et al.'s viscous scalar of one batch without `m_b`:
/// `2 (ν_a + ν_b)/(ρ_a + ρ_b) · F r²/(r² + η²)` (`physics::momentum::morris_coefficient`),
/// one division.
#[inline(always)]
fn morris_lanes<const D: usize>(l: &Lanes<D>, c: &PairConstants<D>, r2: f32x8, fw: f32x8) -> f32x8 {
    let v = f32x8::splat(2.0) * f32x8::from(l.nu) * fw * r2 / (f32x8::from(l.rho_sum) * (r2 + f32x8::splat(c.eta2)));
    if c.norm_a != 0.0 {
        // renormalised: (c_a + c_b)/2
        v * (f32x8::splat(0.5) * (f32x8::splat(c.norm_a) + f32x8::from(l.norm)))
    } else {
        v
    }
}

/// The density diffusion of one batch without the volume: `δ h c0 ψ̂_ab F` (module doc;
/// `physics::density_diffusion::DensityDiffusion::term` divided by `m_b/ρ_b`), one division
/// for Fourtakas' term, none for Molteni–Colagrossi's.
#[inline(always)]
fn diffusion_lanes<const D: usize>(l: &Lanes<D>, c: &PairConstants<D>, r: &[f32x8; D], fw: f32x8) -> f32x8 {
    let t = &c.diffusion;
    let d_rho = f32x8::from(l.drho);
    let psi = if t.kind == DiffusionKind::Fourtakas {
        let mut rho_h = f32x8::ZERO;
        for d in 0..D {
            rho_h += f32x8::splat(t.hydrostatic_gradient[d]) * r[d];
        }
        // (ρ0/ρ̄)^{γ−2}
        let x = f32x8::splat(t.two_rho0) / f32x8::from(l.rho_sum);
        let stiff = if t.power == 5 {
            let x2 = x * x;
            x2 * x2 * x
        } else {
            (0..t.power).fold(f32x8::splat(1.0), |s, _| s * x)
        };
        d_rho - rho_h * stiff
    } else {
        d_rho
    };
    f32x8::splat(t.coefficient2) * psi * fw
}

/// The pair terms of one batch, added to `s` (`wide::f32x8`: SSE on any x86-64).
#[inline(always)]
fn terms<K: SphKernel, const D: usize, const MOMENTUM: bool, const CONTINUITY: bool>(
    l: &Lanes<D>,
    c: &PairConstants<D>,
    s: &mut LaneSums<D>,
) {
    let (r, r2, u_dot_r, fw, u) = geometry::<K, D>(l, c);
    let m = f32x8::from(l.m);
    if CONTINUITY {
        // continuity (eq. 20)
        s.drho += m * u_dot_r * fw;
        if c.diffusion.is_on() {
            // density diffusion, V_b = m_b/ρ_b
            s.drho += diffusion_lanes(l, c, &r, fw) * m / f32x8::from(l.rho);
        }
    }
    if MOMENTUM {
        if c.morris {
            // momentum, Morris et al.'s viscous term along u_ab
            let visc = m * morris_lanes(l, c, r2, fw);
            let pi = artificial_pi(l, c, r2, u_dot_r);
            let coef = m * (f32x8::splat(c.pa_rho2) + f32x8::from(l.pr2) + pi) * fw;
            for d in 0..D {
                s.acc[d] += visc * u[d] - coef * r[d];
            }
        } else {
            // momentum (eq. 21-23), Π_ab with one division
            let visc = f32x8::splat(-2.0 * (D as f32 + 2.0));
            let pi = visc * f32x8::from(l.nu) * u_dot_r / (f32x8::from(l.rho_sum) * (r2 + f32x8::splat(c.eta2)));
            let coef = m * (f32x8::splat(c.pa_rho2) + f32x8::from(l.pr2) + pi) * fw;
            for d in 0..D {
                s.acc[d] -= coef * r[d];
            }
        }
        if c.transport != Transport::None {
            // transport of k and ε (eq. 28): (m_b/ρ_b) (ν_T,a + ν_T,b)/σ φ_ab F r²/(r² + η²)
            let w = m * fw * r2 / (f32x8::from(l.rho) * (r2 + f32x8::splat(c.eta2)));
            let w = w * (f32x8::splat(c.nu_t_a) + f32x8::from(l.nu_t));
            s.dk += w * f32x8::splat(c.inv_sigma_k) * (f32x8::splat(c.k_a) - f32x8::from(l.k));
            if c.transport == Transport::KEpsilon {
                s.deps += w * f32x8::splat(c.inv_sigma_eps) * (f32x8::splat(c.eps_a) - f32x8::from(l.eps));
            }
        }
    }
}

/// Loads one batch (periodic minimum image through `grid`); `p/ρ²` and ν only for the
/// momentum equation (`pr2` is not sized otherwise), ρ for it and for density diffusion. The values are first copied, then
/// differenced and rounded lane by lane (vectorised).
#[inline(always)]
fn load<const D: usize, const MOMENTUM: bool>(
    f: &PairFields<D>,
    c: &PairConstants<D>,
    grid: &CellGrid<D>,
    periodic: bool,
    idx: &[u32; LANES],
) -> Lanes<D> {
    let n = f.mass.len();
    let diffuses = c.diffusion.is_on();
    let mut x = [[0.0f64; LANES]; D];
    let mut v = [[0.0f64; LANES]; D];
    let (mut m, mut rho) = ([0.0f64; LANES], [0.0f64; LANES]);
    let (mut pr2, mut nu) = ([0.0f32; LANES], [0.0f32; LANES]);
    let mut l = Lanes::<D>::default();
    for j in 0..LANES {
        let b = idx[j] as usize;
        assert!(b < n, "pair_lanes: neighbour {b} of {n} particles");
        // SAFETY: `b < n`, and every array of `f` has length `n` (checked by `fluid_pairs`).
        unsafe {
            for d in 0..D {
                x[d][j] = *f.pos[d].get_unchecked(b);
                v[d][j] = *f.vel[d].get_unchecked(b) as f64;
            }
            m[j] = *f.mass.get_unchecked(b) as f64;
            if MOMENTUM || diffuses {
                rho[j] = *f.rho.get_unchecked(b) as f64;
            }
            if MOMENTUM {
                pr2[j] = *f.pr2.get_unchecked(b) as f32;
                nu[j] = *f.nu_t.get_unchecked(b) as f32;
                if c.norm_a != 0.0 {
                    l.norm[j] = *f.visc_norm.get_unchecked(b) as f32;
                }
                if c.transport != Transport::None {
                    l.k[j] = *f.k.get_unchecked(b) as f32;
                    if c.transport == Transport::KEpsilon {
                        l.eps[j] = *f.eps.get_unchecked(b) as f32;
                    }
                }
            }
        }
    }
    for d in 0..D {
        offset_round::<true>(c.xa[d], &x[d], &mut l.r[d]);
        offset_round::<true>(c.ua[d], &v[d], &mut l.u[d]);
    }
    if periodic {
        for j in 0..LANES {
            let r = grid.relative(c.xa, std::array::from_fn(|d| x[d][j]));
            for d in 0..D {
                l.r[d][j] = r[d] as f32;
            }
        }
    }
    offset_round::<false>(0.0, &m, &mut l.m);
    if MOMENTUM || c.diffusion.kind == DiffusionKind::Fourtakas {
        offset_round::<false>(c.rho_a, &rho, &mut l.rho_sum);
    }
    if diffuses || (MOMENTUM && c.transport != Transport::None) {
        offset_round::<false>(0.0, &rho, &mut l.rho);
    }
    if diffuses {
        offset_round::<true>(c.rho_a, &rho, &mut l.drho);
    }
    if MOMENTUM {
        l.pr2 = pr2;
        l.nu = (f32x8::splat(c.nu_a) + f32x8::from(nu)).to_array();
        if c.transport != Transport::None {
            l.nu_t = nu;
        }
    }
    l
}

/// `out = (base − v) as f32` (`SUB`) or `(base + v) as f32` lane by lane (SSE2 on x86-64:
/// the same rounding as `as f32`).
#[inline(always)]
fn offset_round<const SUB: bool>(base: f64, v: &[f64; LANES], out: &mut [f32; LANES]) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of every x86-64 CPU; the loads and stores stay inside the arrays.
    unsafe {
        use std::arch::x86_64::*;
        let b = _mm_set1_pd(base);
        let op = |x| if SUB { _mm_sub_pd(b, x) } else { _mm_add_pd(b, x) };
        for k in 0..LANES / 4 {
            let lo = op(_mm_loadu_pd(v.as_ptr().add(4 * k)));
            let hi = op(_mm_loadu_pd(v.as_ptr().add(4 * k + 2)));
            _mm_storeu_ps(
                out.as_mut_ptr().add(4 * k),
                _mm_movelh_ps(_mm_cvtpd_ps(lo), _mm_cvtpd_ps(hi)),
            );
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    for j in 0..LANES {
        out[j] = (if SUB { base - v[j] } else { base + v[j] }) as f32;
    }
}

/// The sums of the pair terms over the fluid neighbours `fluid` of particle `c.a` (every
/// index < the arrays' length), single precision (module doc). `MOMENTUM` and `CONTINUITY`
/// select the equations, as in `Simulation::interactions`; the transport of k and ε (eq. 28)
/// goes with the momentum equation.
#[inline(always)]
pub fn fluid_pairs<K: SphKernel, const D: usize, const MOMENTUM: bool, const CONTINUITY: bool>(
    f: &PairFields<D>,
    c: &PairConstants<D>,
    grid: &CellGrid<D>,
    fluid: &[u32],
) -> PairSums<D> {
    let periodic = grid.periodic.iter().any(Option::is_some);
    f.assert_lengths(MOMENTUM, MOMENTUM && c.norm_a != 0.0);
    let mut s = LaneSums::<D>::new();
    let mut chunks = fluid.chunks_exact(LANES);
    for chunk in &mut chunks {
        let idx: &[u32; LANES] = chunk.try_into().expect("a chunk of LANES");
        let l = load::<D, MOMENTUM>(f, c, grid, periodic, idx);
        terms::<K, D, MOMENTUM, CONTINUITY>(&l, c, &mut s);
    }
    let rest = chunks.remainder();
    if !rest.is_empty() {
        // The last batch padded with `a` itself: `r_aa = u_aa = 0`, terms exactly zero.
        let idx: [u32; LANES] = std::array::from_fn(|j| rest.get(j).copied().unwrap_or(c.a));
        let l = load::<D, MOMENTUM>(f, c, grid, periodic, &idx);
        terms::<K, D, MOMENTUM, CONTINUITY>(&l, c, &mut s);
    }
    s.total()
}

/// The terms of one batch of pairs evaluated once for both particles (no transport): adds
/// particle `a`'s terms to `s` like [`terms`], and returns the terms of the lanes' particles
/// `b`, `(m_a (u_ab · r_ab) F − δ h c0 ψ̂_ab F m_a/ρ_a, m_a (p_a/ρ_a² + p_b/ρ_b² + Π_ab) F r_ab)`:
/// the same pair values, with `m_a` for `m_b` and the force's sign turned (`r_ba = −r_ab`, Π
/// and `u·r` symmetric, the density diffusion `ψ̂_ba = −ψ̂_ab`).
#[inline(always)]
fn terms_both<K: SphKernel, const D: usize>(
    l: &Lanes<D>,
    c: &PairConstants<D>,
    m_a: f32x8,
    s: &mut LaneSums<D>,
) -> (f32x8, [f32x8; D]) {
    let (r, r2, u_dot_r, fw, u) = geometry::<K, D>(l, c);
    let m = f32x8::from(l.m);
    // continuity (eq. 20)
    let cont = u_dot_r * fw;
    s.drho += m * cont;
    let mut cont_b = m_a * cont;
    if c.diffusion.is_on() {
        // density diffusion: V_b for a, −V_a for b (ψ̂_ba = −ψ̂_ab)
        let dpsi = diffusion_lanes(l, c, &r, fw);
        s.drho += dpsi * m / f32x8::from(l.rho);
        cont_b -= dpsi * f32x8::splat(c.vol_a);
    }
    if c.morris {
        // momentum, Morris et al.'s viscous term along u_ab (u_ba = −u_ab for b)
        let visc = morris_lanes(l, c, r2, fw);
        let pi = artificial_pi(l, c, r2, u_dot_r);
        let coef = (f32x8::splat(c.pa_rho2) + f32x8::from(l.pr2) + pi) * fw;
        let (ca, cb) = (m * coef, m_a * coef);
        let (va, vb) = (m * visc, m_a * visc);
        for d in 0..D {
            s.acc[d] += va * u[d] - ca * r[d];
        }
        return (cont_b, std::array::from_fn(|d| cb * r[d] - vb * u[d]));
    }
    // momentum (eq. 21-23), Π_ab with one division
    let visc = f32x8::splat(-2.0 * (D as f32 + 2.0));
    let pi = visc * f32x8::from(l.nu) * u_dot_r / (f32x8::from(l.rho_sum) * (r2 + f32x8::splat(c.eta2)));
    let coef = (f32x8::splat(c.pa_rho2) + f32x8::from(l.pr2) + pi) * fw;
    let (ca, cb) = (m * coef, m_a * coef);
    for d in 0..D {
        s.acc[d] -= ca * r[d];
    }
    (cont_b, std::array::from_fn(|d| cb * r[d]))
}

/// The fluid pairs of particle `c.a` with its forward fluid neighbours `fluid`
/// (`CellGrid::gather_forward`), each pair evaluated once (continuity with its density
/// diffusion and momentum, no transport of k and ε; single precision as in [`fluid_pairs`]):
/// returns `a`'s sums and
/// hands each neighbour's terms `(b, dρ_b/dt, du_b/dt)` to `to_b`, in list order.
#[inline(always)]
pub fn fluid_pairs_both<K: SphKernel, const D: usize>(
    f: &PairFields<D>,
    c: &PairConstants<D>,
    grid: &CellGrid<D>,
    m_a: f32,
    fluid: &[u32],
    mut to_b: impl FnMut(usize, f32, [f32; D]),
) -> PairSums<D> {
    let periodic = grid.periodic.iter().any(Option::is_some);
    f.assert_lengths(true, c.norm_a != 0.0);
    let mut s = LaneSums::<D>::new();
    let m_a = f32x8::splat(m_a);
    for chunk in fluid.chunks(LANES) {
        // The last batch padded with `a` itself (terms exactly zero, not handed out).
        let idx: [u32; LANES] = std::array::from_fn(|j| chunk.get(j).copied().unwrap_or(c.a));
        let l = load::<D, true>(f, c, grid, periodic, &idx);
        let (db, ab) = terms_both::<K, D>(&l, c, m_a, &mut s);
        let (db, ab) = (db.to_array(), ab.map(|v| v.to_array()));
        for (j, &b) in chunk.iter().enumerate() {
            to_b(b as usize, db[j], std::array::from_fn(|d| ab[d][j]));
        }
    }
    s.total()
}

/// The sums of the velocity-gradient pass (eq. 26, `Simulation::strain_pass`) over the
/// neighbours of one fluid particle `a`, with `F = w'(r)/r`:
/// `g_ij = Σ_b m_b (u_a − u_b)_i F r_j` and `m_ij = Σ_b m_b r_i F r_j` over the neighbours in
/// the gradient, `m_all_ij` the same over every neighbour (only with `fluid_only`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradientSums<const D: usize> {
    /// `Σ_b m_b u_ab,i F r_j` (kg/s in 2D units of the solver).
    pub g: [[f64; D]; D],
    /// `Σ_b m_b r_i F r_j` over the neighbours in the gradient.
    pub m: [[f64; D]; D],
    /// `Σ_b m_b r_i F r_j` over every neighbour (zero unless `fluid_only`).
    pub m_all: [[f64; D]; D],
}

/// [`GradientSums`] of particle `c.a` over `list` (every index < the arrays' length), eight
/// neighbours at a time in single precision like [`fluid_pairs`]; with `fluid_only` the wall
/// neighbours enter `m_all` only (`wall_functions.log_law_strain`). `c`'s `a`, `xa`, `ua`,
/// `inv_h` and `grad_norm` are read.
#[inline(always)]
pub fn gradient_pairs<K: SphKernel, const D: usize>(
    f: &PairFields<D>,
    kind: &[Kind],
    c: &PairConstants<D>,
    grid: &CellGrid<D>,
    list: &[u32],
    fluid_only: bool,
) -> GradientSums<D> {
    let periodic = grid.periodic.iter().any(Option::is_some);
    let n = f.mass.len();
    assert!(kind.len() == n, "pair_lanes: the per-particle arrays differ in length");
    for d in 0..D {
        assert!(
            f.pos[d].len() == n && f.vel[d].len() == n,
            "pair_lanes: the per-particle arrays differ in length"
        );
    }
    let mut g = [[f32x8::ZERO; D]; D];
    let mut m = [[f32x8::ZERO; D]; D];
    let mut m_all = [[f32x8::ZERO; D]; D];
    let mut batch = |idx: &[u32; LANES]| {
        let l = load::<D, false>(f, c, grid, periodic, idx);
        let mut in_gradient = [1.0f32; LANES];
        if fluid_only {
            for j in 0..LANES {
                in_gradient[j] = if kind[idx[j] as usize] == Kind::Fluid { 1.0 } else { 0.0 };
            }
        }
        let r: [f32x8; D] = std::array::from_fn(|d| f32x8::from(l.r[d]));
        let u: [f32x8; D] = std::array::from_fn(|d| f32x8::from(l.u[d]));
        let mut r2 = f32x8::ZERO;
        for d in 0..D {
            r2 += r[d] * r[d];
        }
        let fw = K::shape_deriv_over_q_x8(r2.sqrt() * f32x8::splat(c.inv_h)) * f32x8::splat(c.grad_norm);
        let mb = f32x8::from(l.m);
        let mg = mb * f32x8::from(in_gradient);
        for j in 0..D {
            let t = fw * r[j];
            for i in 0..D {
                g[i][j] += mg * u[i] * t;
                m[i][j] += mg * r[i] * t;
                if fluid_only {
                    m_all[i][j] += mb * r[i] * t;
                }
            }
        }
    };
    let mut chunks = list.chunks_exact(LANES);
    for chunk in &mut chunks {
        batch(chunk.try_into().expect("a chunk of LANES"));
    }
    let rest = chunks.remainder();
    if !rest.is_empty() {
        // Padded with `a` itself: `r_aa = u_aa = 0`, terms exactly zero.
        batch(&std::array::from_fn(|j| rest.get(j).copied().unwrap_or(c.a)));
    }
    let sum = |v: f32x8| v.to_array().iter().fold(0.0f64, |s, &x| s + x as f64);
    GradientSums {
        g: std::array::from_fn(|i| std::array::from_fn(|j| sum(g[i][j]))),
        m: std::array::from_fn(|i| std::array::from_fn(|j| sum(m[i][j]))),
        m_all: std::array::from_fn(|i| std::array::from_fn(|j| sum(m_all[i][j]))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, Kernel, QuarticSpline, QuinticSpline, WendlandC2};
    use crate::physics::continuity::continuity_term;
    use crate::physics::momentum::{momentum_coefficient, viscous_pi};
    use crate::physics::turbulence::diffusion_pair;

    /// A deterministic stream in [0, 1).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Particle 0 at a far-from-origin point and `n` neighbours inside the support.
    struct Cloud {
        pos: [Vec<f64>; 2],
        vel: [Vec<f64>; 2],
        mass: Vec<f64>,
        rho: Vec<f64>,
        pr2: Vec<f32>,
        nu_t: Vec<f32>,
        k: Vec<f32>,
        eps: Vec<f32>,
        norm: Vec<f64>,
    }

    fn cloud(n: usize, support: f64, seed: u64) -> Cloud {
        let mut s = seed;
        let mut c = Cloud {
            pos: [vec![12.5], vec![0.75]],
            vel: [vec![0.3], vec![-0.2]],
            mass: vec![0.1],
            rho: vec![1003.0],
            pr2: vec![0.011],
            nu_t: vec![2e-4],
            k: vec![3e-3],
            eps: vec![2e-3],
            norm: vec![1.03],
        };
        for _ in 0..n {
            let rr = support * lcg(&mut s);
            let th = std::f64::consts::TAU * lcg(&mut s);
            c.pos[0].push(12.5 + rr * th.cos());
            c.pos[1].push(0.75 + rr * th.sin());
            c.vel[0].push(lcg(&mut s) - 0.5);
            c.vel[1].push(lcg(&mut s) - 0.5);
            c.mass.push(0.1 * (0.5 + lcg(&mut s)));
            c.rho.push(995.0 + 10.0 * lcg(&mut s));
            c.pr2.push((0.02 * lcg(&mut s)) as f32);
            c.nu_t.push((1e-3 * lcg(&mut s)) as f32);
            c.k.push((5e-3 * lcg(&mut s)) as f32);
            c.eps.push((4e-3 * lcg(&mut s)) as f32);
            c.norm.push(0.92 + 0.16 * lcg(&mut s));
        }
        c
    }

    fn fields(c: &Cloud) -> PairFields<'_, 2> {
        PairFields {
            pos: &c.pos,
            vel: &c.vel,
            mass: &c.mass,
            rho: &c.rho,
            pr2: &c.pr2,
            nu_t: &c.nu_t,
            k: &c.k,
            eps: &c.eps,
            visc_norm: &c.norm,
        }
    }

    fn constants<K: SphKernel>(c: &Cloud, kern: &Kernel<K>, nu_mol: f64) -> PairConstants<2> {
        let base = PairConstants::at(
            0,
            [c.pos[0][0], c.pos[1][0]],
            [c.vel[0][0], c.vel[1][0]],
            kern.lane_constants(),
        );
        PairConstants {
            rho_a: c.rho[0],
            pa_rho2: c.pr2[0],
            nu_a: (c.nu_t[0] as f64 + 2.0 * nu_mol) as f32,
            eta2: (0.01 * kern.h * kern.h) as f32,
            transport: Transport::KEpsilon,
            nu_t_a: c.nu_t[0],
            k_a: c.k[0],
            eps_a: c.eps[0],
            inv_sigma_k: 1.0,
            inv_sigma_eps: (1.0 / 1.3f64) as f32,
            ..base
        }
    }

    /// The lanes agree with the double-precision pair terms of `continuity_term`,
    /// `viscous_pi` and `momentum_coefficient` to single-precision round-off, for every
    /// kernel and partial batches; a sign, factor or index slip fails by far more.
    fn check_against_double<K: SphKernel>() {
        let (h, nu_mol) = (0.0141, 1e-6);
        let kern = Kernel::<K>::new(h, 2);
        let grid = CellGrid::<2>::new(kern.support * 1.1, [None, None]);
        for n in [1usize, 5, 8, 13, 21, 40] {
            let c = cloud(n, kern.support, 7 + n as u64);
            let k = constants(&c, &kern, nu_mol);
            let list: Vec<u32> = (1..=n as u32).collect();
            let got = fluid_pairs::<K, 2, true, true>(&fields(&c), &k, &grid, &list);
            let (d32, a32) = (got.drho, got.acc);
            let (mut drho, mut acc, mut scale) = (0.0f64, [0.0f64; 2], (0.0f64, 0.0f64));
            let (mut dk, mut deps, mut kscale) = (0.0f64, 0.0f64, (0.0f64, 0.0f64));
            for b in 1..=n {
                let r = [c.pos[0][0] - c.pos[0][b], c.pos[1][0] - c.pos[1][b]];
                let u = [c.vel[0][0] - c.vel[0][b], c.vel[1][0] - c.vel[1][b]];
                let r2 = r[0] * r[0] + r[1] * r[1];
                let fw = kern.grad_factor(r2.sqrt());
                let udr = u[0] * r[0] + u[1] * r[1];
                let ct = continuity_term(c.mass[b], udr, fw);
                drho += ct;
                let nu_sum = c.nu_t[0] as f64 + c.nu_t[b] as f64 + 2.0 * nu_mol;
                let pi = viscous_pi(2, nu_sum, c.rho[0] + c.rho[b], udr, r2, 0.01 * h * h);
                let coef = momentum_coefficient(c.mass[b], c.pr2[0] as f64, c.pr2[b] as f64, pi, fw);
                for d in 0..2 {
                    acc[d] -= coef * r[d];
                }
                let eta2 = 0.01 * h * h;
                let nu_t = c.nu_t[0] as f64 + c.nu_t[b] as f64;
                let tk = diffusion_pair(c.mass[b], c.rho[b], nu_t, (c.k[0] - c.k[b]) as f64, r2, fw, eta2);
                let te = diffusion_pair(
                    c.mass[b],
                    c.rho[b],
                    nu_t / 1.3,
                    (c.eps[0] - c.eps[b]) as f64,
                    r2,
                    fw,
                    eta2,
                );
                dk += tk;
                deps += te;
                kscale.0 += tk.abs();
                kscale.1 += te.abs();
                scale.0 += ct.abs();
                scale.1 += (coef * r2.sqrt()).abs();
            }
            assert!((d32 - drho).abs() <= 2e-6 * scale.0, "n={n}: dρ/dt {d32} vs {drho}");
            for d in 0..2 {
                assert!(
                    (a32[d] - acc[d]).abs() <= 2e-6 * scale.1,
                    "n={n}: du/dt[{d}] {} vs {}",
                    a32[d],
                    acc[d]
                );
            }
            assert!(
                (got.dk - dk).abs() <= 2e-6 * kscale.0,
                "n={n}: dk/dt {} vs {dk}",
                got.dk
            );
            assert!(
                (got.deps - deps).abs() <= 2e-6 * kscale.1,
                "n={n}: dε/dt {} vs {deps}",
                got.deps
            );
            // Continuity alone gives the same dρ/dt, no acceleration and no transport.
            let cont = fluid_pairs::<K, 2, false, true>(&fields(&c), &k, &grid, &list);
            assert_eq!(
                (cont.drho.to_bits(), cont.acc, cont.dk),
                (d32.to_bits(), [0.0, 0.0], 0.0)
            );
            // The k model diffuses k only.
            let k1 = PairConstants {
                transport: Transport::K,
                ..k
            };
            let one = fluid_pairs::<K, 2, true, true>(&fields(&c), &k1, &grid, &list);
            assert_eq!((one.dk.to_bits(), one.deps), (got.dk.to_bits(), 0.0));
        }
    }

    #[test]
    fn lanes_match_the_double_pair_terms_for_every_kernel() {
        check_against_double::<CubicSpline>();
        check_against_double::<QuarticSpline>();
        check_against_double::<QuinticSpline>();
        check_against_double::<WendlandC2>();
    }

    /// Morris et al.'s viscous term in the lanes (`PairConstants::morris`) against the double
    /// pair terms (`morris_coefficient` times u_ab, the pressure bracket without Π), and the
    /// pair-once lanes: `a`'s sums the same, each neighbour's share the pair's force on `a`
    /// turned with `m_a` for `m_b` (antisymmetric pair forces); plain and renormalised
    /// (`(c_a + c_b)/2`).
    fn check_morris_against_double<K: SphKernel>() {
        use crate::physics::momentum::morris_coefficient;
        let (h, nu_mol) = (0.0141, 1e-6);
        let kern = Kernel::<K>::new(h, 2);
        let grid = CellGrid::<2>::new(kern.support * 1.1, [None, None]);
        for (n, renormalised) in [(1usize, false), (8, true), (13, false), (40, false), (40, true)] {
            let mut c = cloud(n, kern.support, 11 + n as u64);
            // ν_T up to 0.1 m²/s: the viscous force of the order of the pressure force
            c.nu_t.iter_mut().for_each(|v| *v *= 100.0);
            let k = PairConstants {
                morris: true,
                norm_a: if renormalised { c.norm[0] as f32 } else { 0.0 },
                transport: Transport::None,
                ..constants(&c, &kern, nu_mol)
            };
            let list: Vec<u32> = (1..=n as u32).collect();
            let got = fluid_pairs::<K, 2, true, true>(&fields(&c), &k, &grid, &list);
            let mut shares = Vec::new();
            let m_a = c.mass[0] as f32;
            let both = fluid_pairs_both::<K, 2>(&fields(&c), &k, &grid, m_a, &list, |b, _, ab| shares.push((b, ab)));
            let (mut acc, mut scale, mut visc_scale) = ([0.0f64; 2], 0.0f64, 0.0f64);
            let (mut expected, mut share_scale) = (Vec::new(), 0.0f64);
            for b in 1..=n {
                let r = [c.pos[0][0] - c.pos[0][b], c.pos[1][0] - c.pos[1][b]];
                let u = [c.vel[0][0] - c.vel[0][b], c.vel[1][0] - c.vel[1][b]];
                let r2 = r[0] * r[0] + r[1] * r[1];
                let fw = kern.grad_factor(r2.sqrt());
                let nu_sum = c.nu_t[0] as f64 + c.nu_t[b] as f64 + 2.0 * nu_mol;
                let eta2 = 0.01 * h * h;
                let coef = momentum_coefficient(c.mass[b], c.pr2[0] as f64, c.pr2[b] as f64, 0.0, fw);
                let mut visc = morris_coefficient(c.mass[b], nu_sum, c.rho[0] + c.rho[b], r2, eta2, fw);
                if renormalised {
                    visc *= 0.5 * (c.norm[0] + c.norm[b]);
                }
                let mut pair = [0.0; 2];
                for d in 0..2 {
                    pair[d] = visc * u[d] - coef * r[d];
                    acc[d] += pair[d];
                }
                scale += (coef * r2.sqrt()).abs() + (visc * u[0].hypot(u[1])).abs();
                visc_scale += (visc * u[0].hypot(u[1])).abs();
                // b's share: −(m_a/m_b) × a's pair force
                let (sb, ab) = shares[b - 1];
                assert_eq!(sb, b);
                let ratio = c.mass[0] / c.mass[b];
                share_scale = share_scale.max(((coef * r2.sqrt()).abs() + (visc * u[0].hypot(u[1])).abs()) * ratio);
                expected.push((b, ab, [-pair[0] * ratio, -pair[1] * ratio]));
            }
            // Each share against the largest (one pair's f32 round-off: F near the edge of the
            // support is small, and its relative round-off large).
            for (b, ab, expect) in expected {
                for d in 0..2 {
                    assert!(
                        (ab[d] as f64 - expect[d]).abs() <= 2e-6 * share_scale,
                        "n={n} b={b}: share[{d}] {} vs {}",
                        ab[d],
                        expect[d]
                    );
                }
            }
            assert!(visc_scale > 0.02 * scale, "n={n}: the viscous term must count");
            for d in 0..2 {
                assert!(
                    (got.acc[d] - acc[d]).abs() <= 2e-6 * scale,
                    "n={n}: du/dt[{d}] {} vs {}",
                    got.acc[d],
                    acc[d]
                );
                assert!(
                    (both.acc[d] - acc[d]).abs() <= 2e-6 * scale,
                    "n={n}: pair once du/dt[{d}]"
                );
            }
        }
    }

    #[test]
    fn morris_lanes_match_the_double_pair_terms_for_every_kernel() {
        check_morris_against_double::<CubicSpline>();
        check_morris_against_double::<QuarticSpline>();
        check_morris_against_double::<QuinticSpline>();
        check_morris_against_double::<WendlandC2>();
    }

    #[test]
    fn kernel_lanes_match_the_double_derivative() {
        fn check<K: SphKernel>() {
            for i in 0..=400 {
                let q = (i as f64 * K::SUPPORT * 1.05 / 400.0) as f32;
                let lane = K::shape_deriv_over_q_x8(f32x8::splat(q)).to_array()[5] as f64;
                let exact = K::shape_deriv_over_q(q as f64);
                assert!(
                    (lane - exact).abs() <= 2e-6 * (1.0 + exact.abs()),
                    "q = {q}: lane {lane} vs {exact}"
                );
            }
        }
        check::<CubicSpline>();
        check::<QuarticSpline>();
        check::<QuinticSpline>();
        check::<WendlandC2>();
    }

    #[test]
    fn a_periodic_image_gives_the_terms_of_the_shifted_neighbours() {
        // The same cloud seen across a periodic boundary at x = 0 (period 3 m) and, without
        // periodicity, with the neighbours shifted by hand: the same terms to round-off of
        // the shift.
        let kern = Kernel::<QuarticSpline>::new(0.0125, 2);
        let len = 3.0;
        let periodic = CellGrid::<2>::new(kern.support * 1.1, [Some((0.0, len)), None]);
        let plain = CellGrid::<2>::new(kern.support * 1.1, [None, None]);
        let mut c = cloud(19, kern.support, 5);
        let x0 = c.pos[0][0];
        for x in c.pos[0].iter_mut() {
            *x -= x0; // particle a at x = 0, neighbours on both sides
        }
        let shifted = Cloud {
            pos: [c.pos[0].clone(), c.pos[1].clone()],
            vel: [c.vel[0].clone(), c.vel[1].clone()],
            mass: c.mass.clone(),
            rho: c.rho.clone(),
            pr2: c.pr2.clone(),
            nu_t: c.nu_t.clone(),
            k: c.k.clone(),
            eps: c.eps.clone(),
            norm: c.norm.clone(),
        };
        for x in c.pos[0].iter_mut().skip(1) {
            if *x < 0.0 {
                *x += len; // the images inside [0, len)
            }
        }
        let list: Vec<u32> = (1..=19).collect();
        let wrapped =
            fluid_pairs::<QuarticSpline, 2, true, true>(&fields(&c), &constants(&c, &kern, 1e-6), &periodic, &list);
        let direct = fluid_pairs::<QuarticSpline, 2, true, true>(
            &fields(&shifted),
            &constants(&shifted, &kern, 1e-6),
            &plain,
            &list,
        );
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-4 * b.abs().max(1e-3);
        assert!(
            close(wrapped.drho, direct.drho),
            "dρ/dt {} vs {}",
            wrapped.drho,
            direct.drho
        );
        for d in 0..2 {
            assert!(
                close(wrapped.acc[d], direct.acc[d]),
                "du/dt[{d}] {} vs {}",
                wrapped.acc[d],
                direct.acc[d]
            );
        }
        assert!(close(wrapped.dk, direct.dk), "dk/dt {} vs {}", wrapped.dk, direct.dk);
        assert!(direct.acc[0].abs() > 0.0 && direct.drho.abs() > 0.0 && direct.dk.abs() > 0.0);
    }

    /// The velocity-gradient sums agree with the double-precision loop of
    /// `Simulation::strain_pass` (`g_ij = Σ m_b u_ab,i F r_j`, not its transpose), with
    /// and without `fluid_only` (every third neighbour a wall particle).
    #[test]
    fn gradient_lanes_match_the_double_sums() {
        let kern = Kernel::<QuarticSpline>::new(0.0125, 2);
        let grid = CellGrid::<2>::new(kern.support * 1.1, [None, None]);
        for n in [4usize, 8, 11, 30] {
            let c = cloud(n, kern.support, 31 + n as u64);
            let kind: Vec<Kind> = (0..=n)
                .map(|b| if b % 3 == 2 { Kind::Edge } else { Kind::Fluid })
                .collect();
            let list: Vec<u32> = (1..=n as u32).collect();
            for fluid_only in [false, true] {
                let got = gradient_pairs::<QuarticSpline, 2>(
                    &fields(&c),
                    &kind,
                    &constants(&c, &kern, 0.0),
                    &grid,
                    &list,
                    fluid_only,
                );
                let (mut g, mut m, mut m_all) = ([[0.0f64; 2]; 2], [[0.0f64; 2]; 2], [[0.0f64; 2]; 2]);
                let mut scale = [[0.0f64; 2]; 2];
                for b in 1..=n {
                    let r = [c.pos[0][0] - c.pos[0][b], c.pos[1][0] - c.pos[1][b]];
                    let fw = kern.grad_factor((r[0] * r[0] + r[1] * r[1]).sqrt());
                    let in_gradient = !fluid_only || kind[b] == Kind::Fluid;
                    for i in 0..2 {
                        let du = c.vel[i][0] - c.vel[i][b];
                        for j in 0..2 {
                            let mr = c.mass[b] * r[i] * fw * r[j];
                            if fluid_only {
                                m_all[i][j] += mr;
                            }
                            if in_gradient {
                                g[i][j] += c.mass[b] * du * fw * r[j];
                                m[i][j] += mr;
                            }
                            scale[i][j] += (c.mass[b] * du * fw * r[j]).abs() + mr.abs();
                        }
                    }
                }
                for i in 0..2 {
                    for j in 0..2 {
                        let tol = 2e-6 * scale[i][j];
                        assert!(
                            (got.g[i][j] - g[i][j]).abs() <= tol,
                            "n={n} g[{i}][{j}] {} vs {}",
                            got.g[i][j],
                            g[i][j]
                        );
                        assert!((got.m[i][j] - m[i][j]).abs() <= tol, "n={n} m[{i}][{j}]");
                        assert!((got.m_all[i][j] - m_all[i][j]).abs() <= tol, "n={n} m_all[{i}][{j}]");
                    }
                }
                assert!(
                    (g[0][1] - g[1][0]).abs() > 1e-3 * scale[0][1],
                    "the test field must tell g from its transpose"
                );
            }
        }
    }

    #[test]
    fn a_null_batch_adds_exactly_zero() {
        // No neighbours but `a` itself: the padding lanes are r = 0 pairs.
        let kern = Kernel::<CubicSpline>::new(0.01, 2);
        let grid = CellGrid::<2>::new(kern.support * 1.1, [None, None]);
        let c = cloud(0, kern.support, 1);
        let k = constants(&c, &kern, 1e-6);
        let got = fluid_pairs::<CubicSpline, 2, true, true>(&fields(&c), &k, &grid, &[0]);
        assert_eq!((got.drho, got.acc, got.dk, got.deps), (0.0, [0.0, 0.0], 0.0, 0.0));
    }
}

//! Particle shifting (Fickian, Lind et al. 2012) with a free-surface correction, applied to
//! the fluid positions after each integrator step.
//!
//! **Lind, Xu, Stansby & Rogers (2012)**, *Incompressible smoothed particle hydrodynamics for
//! free-surface flows: a generalised diffusion-based algorithm for stability and validations
//! for impulsive flows and propagating waves*, J. Comput. Phys. 231, 1499–1523: particles are
//! moved down the gradient of their concentration `C`, like a Fickian diffusion,
//! `δr_a = −D_a ∇C_a`, with the diffusion coefficient in the form of **Skillen, Lind, Stansby &
//! Rogers (2013)** (Comput. Methods Appl. Mech. Engrg. 265, 163–173), as in DualSPHysics:
//! `D_a = A h |u_a| δt` (m², A the dimensionless coefficient `numerics.shifting.coefficient`,
//! default 2). So `δr` is a fraction of the distance a particle travels in a step: a fluid at
//! rest is not shifted, and the shift scales with the time step, not with the step count.
//!
//! ```text
//! ∇C_a   = Σ_b V_b ∇_a w_ab                     (1/m; all neighbours, fluid and wall)
//! ∇·r_a  = −Σ_b V_b r_ab · ∇_a w_ab             (dimensionless; = D in a full support)
//! n_a    = −∇C_a / |∇C_a|                       (outward normal, the same neighbours)
//! ```
//! The wall particles (edge + dummy) complete the support of the concentration: a particle
//! near a wall sees a full kernel and is not pushed into or away from the wall by the
//! truncation. The free-surface normal is taken from the same gradient, so it points to where
//! neither fluid nor wall is: into the air. (A normal from the fluid neighbours alone points
//! into the wall where the surface meets a wall; the part of ∇C it does not remove then pushes
//! the corner particles along the wall at every step, and a still tank with δ⁺ shifting
//! reached 0.29 m/s at its two top corners within 2 s: `shifting_keeps_a_still_tank_still`
//! in tests/clean_pressure.rs.)
//!
//! **δ⁺-SPH** (`kind = "delta_plus"`), after **Sun, Colagrossi, Marrone & Zhang (2017)**,
//! *The δplus-SPH model: simple procedures for a further improvement of the SPH scheme*,
//! Comput. Methods Appl. Mech. Engrg. 315, 25–49: the same shift with two changes,
//!
//! ```text
//! D      = A h U_max δt                                    (U_max: largest fluid speed)
//! ∇C̃_a   = Σ_b V_b [1 + R (w_ab / w(Δx))⁴] ∇_a w_ab          (R = numerics.shifting.anti_clumping)
//! ```
//! One diffusion coefficient for all particles, so that the particles near stagnation points,
//! where `|u_a|` vanishes and the flow stretches the lattice fastest, are shifted too; and the
//! anti-clumping weight, which pushes apart pairs closer than the initial spacing Δx (the
//! weight is `1 + R` at `r = Δx` and grows as the pair closes), so that a lattice squeezed in
//! one direction and stretched in the other (which leaves `C` uniform and `∇C` zero) is
//! restored. With the CFL time step `δt = CFL h / c0`, `D = A · CFL · Ma · h²` (Ma = U_max/c0), so
//! Sun et al.'s `CFL · Ma · (2h)²` corresponds to `A = 4`, the default. Both changes are needed on
//! the Taylor–Green vortex at Re = 100 and N = 50 (`cargo run --release --example taylor_green`):
//! with both (and the Taylor correction below) the decay rate over [0.2, 1] s is within 0.7 % of
//! the exact one, with `lind` 2.4 × too fast, without shifting 3.2 ×; positions-only shifting
//! (`taylor_correction = false`) gave 1.3 % with both, 2.1–2.3 × with either alone, 2.7 × with
//! `lind`. `anti_clumping` may also be set with `lind`.
//!
//! **Free surface.** A fluid particle is a *free-surface particle* when `∇·r_a` is below
//! `numerics.shifting.surface_threshold` (default 1.5, for `D = 2` in the interior; Lind et
//! al. 2012 and DualSPHysics use the same test). It is *near the surface* when it is a
//! free-surface particle or one of its fluid neighbours within the support is. Near the
//! surface, the shift normal to the surface is removed (Lind et al. 2012, eq. 29):
//! `δr_a = −D_a (I − n_a ⊗ n_a) ∇C_a`. Since `n_a` is each particle's own `−∇C_a/|∇C_a|`,
//! this removes the whole of `∇C_a` (to round-off): particles near the surface, i.e. within
//! one support of a free-surface particle, are not shifted at all, so the surface is neither
//! smeared nor thickened, and the shifting acts only in the interior. (Lind et al. use the
//! normal of the surface itself, which leaves a tangential shift below it; a normal per
//! particle from a smoothed surface field would be needed for that, not done.) Far from the
//! surface the full `δr_a = −D_a ∇C_a` applies.
//!
//! **The shifted particle's fields** (`numerics.shifting.taylor_correction`, default on).
//! A shift moves a particle, not the flow: Lind et al. (2012, eq. 30) correct its
//! hydrodynamic variables to first order in the shift, `φ_a ← φ_a + δr_a · ∇φ_a`. Here φ is
//! the velocity and the density, with gradients over the fluid neighbours renormalised by
//! `M_jk = Σ_b V_b (x_b − x_a)_j ∂_k w_ab` (exact for a linear field in any arrangement):
//!
//! ```text
//! ∇φ_a = [Σ_b V_b (φ_b − φ_a) ∇_a w_ab] M_a⁻¹          (fluid neighbours b)
//! ```
//! Without it, a particle moved across a sheared flow keeps the velocity of the layer it left,
//! a diffusion of momentum across the flow that no viscous term accounts for, and one
//! moved up a hydrostatic column keeps the density of the depth it left. k and ε are
//! carried uncorrected.
//!
//! One gather pass (concentration/divergence/normal) written to each particle's slot in
//! fixed neighbour order; the free-surface particles then mark their neighbours as near the
//! surface (an OR, order-free); then the shift per particle and the positions are moved:
//! deterministic whatever the thread count, no allocation once the buffers have the
//! particle count.

// `Real` may become `f32`: the casts to f64 are deliberate; loops over dimensions index several
// arrays at once.
#![allow(clippy::unnecessary_cast, clippy::needless_range_loop)]

use crate::case::schema::ShiftingKind;
use crate::kernel::{Kernel, SphKernel};
use crate::neighbours::{CellGrid, NeighbourList};
use crate::particles::{Kind, Particles, Real};
use crate::physics::small_matrix;
use rayon::prelude::*;

/// The shifting of a run and its work buffers.
#[derive(Clone, Debug, Default)]
pub struct Shifting<const D: usize> {
    /// Lind (on) or none.
    pub on: bool,
    /// Coefficient A of `D = A h U δt` (dimensionless).
    pub coefficient: f64,
    /// `U` is the largest fluid speed (δ⁺-SPH) instead of the particle's own `|u_a|` (Lind).
    pub global_speed: bool,
    /// Anti-clumping weight R of `1 + R (w_ab / w(Δx))⁴` (dimensionless; 0: off).
    pub anti_clumping: f64,
    /// Initial particle spacing Δx (m), where the anti-clumping weight is `1 + R`.
    pub spacing: f64,
    /// Threshold on `∇·r` below which a particle is a free-surface particle (dimensionless).
    pub surface_threshold: f64,
    /// Per particle: `∇C` over all neighbours (1/m).
    grad_c: Vec<[f64; D]>,
    /// Per particle: outward normal `n` (unit, zero where undefined).
    normal: Vec<[f64; D]>,
    /// Per particle: `∇·r`.
    divergence: Vec<f64>,
    /// Per particle: the shift `δr` of the last application (m).
    shift: Vec<[f64; D]>,
    /// Per particle: a free-surface particle or one of its neighbours is (the shift normal
    /// to the surface is removed).
    near: Vec<bool>,
    /// The free-surface particles of the last application (reused buffer).
    surface: Vec<u32>,
    /// Correct the shifted particles' velocity and density to first order (Lind et al. 2012,
    /// eq. 30): `φ_a ← φ_a + δr_a · ∇φ_a`.
    pub taylor: bool,
    /// Per particle: the renormalised gradients of u_0 … u_{D−1} and ρ, `D + 1` vectors of `D`
    /// components (1/s and kg/m⁴), flat; one unused slot per particle when `taylor` is off.
    grad: Vec<f64>,
}

impl<const D: usize> Shifting<D> {
    /// Bytes of heap memory held by the per-particle buffers (from the `Vec` capacities).
    pub fn heap_bytes(&self) -> usize {
        let v = std::mem::size_of::<[f64; D]>();
        (self.grad_c.capacity() + self.normal.capacity() + self.shift.capacity()) * v
            + self.divergence.capacity() * 8
            + self.near.capacity()
            + self.surface.capacity() * 4
            + self.grad.capacity() * 8
    }

    /// The shifting `kind` with coefficient `A`, free-surface threshold on `∇·r`,
    /// anti-clumping weight `R`, the initial particle spacing `dx` (m) and whether the shifted
    /// particles' velocity and density are corrected by `δr · ∇φ` (`taylor`).
    pub fn new(
        kind: ShiftingKind,
        coefficient: f64,
        surface_threshold: f64,
        anti_clumping: f64,
        dx: f64,
        taylor: bool,
    ) -> Self {
        Shifting {
            on: kind != ShiftingKind::None,
            taylor,
            coefficient,
            global_speed: kind == ShiftingKind::DeltaPlus,
            anti_clumping,
            spacing: dx,
            surface_threshold,
            ..Default::default()
        }
    }

    /// `∇·r` of each particle at the last application (walls: 0).
    pub fn divergence(&self) -> &[f64] {
        &self.divergence
    }

    /// The outward unit normal `n` of each particle at the last application (zero for walls).
    pub fn normal(&self) -> &[[f64; D]] {
        &self.normal
    }

    /// The shift `δr` (m) of each particle at the last application.
    pub fn last_shift(&self) -> &[[f64; D]] {
        &self.shift
    }

    /// True if particle `i` was a free-surface particle at the last application.
    pub fn is_surface(&self, i: usize) -> bool {
        self.divergence[i] < self.surface_threshold
    }

    /// Shifts the fluid particles of `p` (step `dt`, s; smoothing length in `kern`). The cell
    /// list `grid` must be valid for the current positions (it is, within its margin, after an
    /// integrator step). Does nothing when off.
    pub fn apply<K: SphKernel>(&mut self, kern: &Kernel<K>, grid: &CellGrid<D>, p: &mut Particles<D>, dt: f64) {
        if !self.on {
            return;
        }
        let n = p.len();
        if self.grad_c.len() != n {
            self.grad_c.resize(n, [0.0; D]);
            self.normal.resize(n, [0.0; D]);
            self.divergence.resize(n, 0.0);
            self.shift.resize(n, [0.0; D]);
            self.near.resize(n, false);
        }
        // The gradients of u_0 … u_{D−1} and ρ, one D-vector each, per particle (without the
        // correction, one unused slot per particle, so that the pass has one shape).
        let stride = if self.taylor { (D + 1) * D } else { 0 };
        self.grad.resize(n * stride.max(1), 0.0);
        let support2 = kern.support2;
        let (anti, w_dx) = (self.anti_clumping, kern.w(self.spacing));
        let (pos, rho, mass, kind, cell, vel) = (&p.pos, &p.rho, &p.mass, &p.kind, &p.cell, &p.vel);
        let any_periodic = grid.periodic.iter().any(Option::is_some);
        // Pass 1: concentration gradient, position divergence, normal (the neighbours listed
        // by the vectorised candidate scan of the interactions pass, in cell order), and for
        // the correction the fields' gradients over the fluid neighbours, renormalised
        // (exact for a linear field, also where the support is truncated).
        self.grad_c
            .par_iter_mut()
            .zip(self.normal.par_iter_mut())
            .zip(self.divergence.par_iter_mut())
            .zip(self.grad.par_chunks_mut(stride.max(1)))
            .with_min_len(512)
            .enumerate()
            .for_each_init(NeighbourList::<D>::default, |list, (a, (((gc, nrm), div), grad))| {
                *gc = [0.0; D];
                *nrm = [0.0; D];
                *div = 0.0;
                grad.fill(0.0);
                if kind[a] != Kind::Fluid {
                    return;
                }
                let xa: [f64; D] = std::array::from_fn(|d| pos[d][a]);
                grid.gather_neighbours(pos, xa, cell[a] as usize, support2, a, list);
                // M_jk = Σ_b V_b (x_b − x_a)_j ∂_k w_ab and G_fk = Σ_b V_b (φ_b − φ_a)_f ∂_k w_ab
                // over the fluid neighbours: G = J M with J_fj = ∂_j φ_f.
                let mut m = [[0.0f64; D]; D];
                for &b in &list.idx[..list.len] {
                    let b = b as usize;
                    let (r, r2) = grid.separation(pos, xa, b, any_periodic);
                    let r_ab = r2.sqrt();
                    let vf0 = mass[b] as f64 / rho[b] as f64 * kern.grad_factor(r_ab);
                    if stride > 0 && kind[b] == Kind::Fluid {
                        for j in 0..D {
                            for k in 0..D {
                                m[j][k] -= vf0 * r[j] * r[k];
                            }
                        }
                        for f in 0..=D {
                            let dphi = if f < D {
                                vel[f][b] as f64 - vel[f][a] as f64
                            } else {
                                rho[b] as f64 - rho[a] as f64
                            };
                            for k in 0..D {
                                grad[f * D + k] += vf0 * dphi * r[k];
                            }
                        }
                    }
                    let mut vf = vf0;
                    if anti > 0.0 {
                        vf *= 1.0 + anti * (kern.w(r_ab) / w_dx).powi(4);
                    }
                    for d in 0..D {
                        gc[d] += vf * r[d];
                    }
                    *div -= vf * r2;
                }
                let norm = gc.iter().map(|x| x * x).sum::<f64>().sqrt();
                if norm > 0.0 {
                    *nrm = std::array::from_fn(|d| -gc[d] / norm);
                }
                if stride > 0 {
                    // J = G M⁻¹; without enough fluid neighbours to invert M, the particle is
                    // at the surface and is not shifted: leave its gradients at zero.
                    match small_matrix::invert(&m) {
                        Some(mi) => {
                            for f in 0..=D {
                                let g: [f64; D] = std::array::from_fn(|k| grad[f * D + k]);
                                for j in 0..D {
                                    grad[f * D + j] = (0..D).map(|k| g[k] * mi[k][j]).sum();
                                }
                            }
                        }
                        None => grad.fill(0.0),
                    }
                }
            });
        let threshold = self.surface_threshold;
        // Near the surface: the free-surface particles mark themselves and every neighbour
        // (the neighbour relation is symmetric: r_ba = −r_ab exactly), so the shift pass
        // needs no second neighbour search. The marks are an OR: the same in any order.
        {
            let (divergence, near, surface) = (&self.divergence, &mut self.near, &mut self.surface);
            near.par_iter_mut().for_each(|v| *v = false);
            surface.clear();
            surface.extend(
                (0..n as u32).filter(|&a| kind[a as usize] == Kind::Fluid && divergence[a as usize] < threshold),
            );
            for &a in surface.iter() {
                let a = a as usize;
                near[a] = true;
                let xa: [f64; D] = std::array::from_fn(|d| pos[d][a]);
                grid.for_each_neighbour(pos, xa, cell[a] as usize, support2, |b, _, _| near[b] = true);
            }
        }
        // Pass 2: the shift, with the normal part removed near the surface.
        let (grad_c, normal, near) = (&self.grad_c, &self.normal, &self.near);
        let (a_coef, h, global) = (self.coefficient, kern.h, self.global_speed);
        // δ⁺-SPH: one speed scale, the largest fluid speed (a max: the same whatever the
        // thread count).
        let u_max = if self.global_speed {
            (0..n)
                .into_par_iter()
                .with_min_len(512)
                .filter(|&a| kind[a] == Kind::Fluid)
                .map(|a| (0..D).map(|d| (vel[d][a] as f64).powi(2)).sum::<f64>().sqrt())
                .reduce(|| 0.0, f64::max)
        } else {
            0.0
        };
        self.shift
            .par_iter_mut()
            .with_min_len(512)
            .enumerate()
            .for_each(|(a, s)| {
                *s = [0.0; D];
                if kind[a] != Kind::Fluid {
                    return;
                }
                let speed = if global {
                    u_max
                } else {
                    (0..D).map(|d| (vel[d][a] as f64).powi(2)).sum::<f64>().sqrt()
                };
                let diff = a_coef * h * speed * dt;
                let mut g = grad_c[a];
                if near[a] {
                    let nrm = normal[a];
                    let gn: f64 = (0..D).map(|d| g[d] * nrm[d]).sum();
                    for d in 0..D {
                        g[d] -= gn * nrm[d];
                    }
                }
                *s = std::array::from_fn(|d| -diff * g[d]);
            });
        for (d, x) in p.pos.iter_mut().enumerate() {
            x.par_iter_mut()
                .zip(self.shift.par_iter())
                .for_each(|(x, s)| *x += s[d]);
        }
        if stride > 0 {
            self.correct_fields(p, stride);
        }
    }

    /// The first-order correction of the shifted particles' velocity and density (Lind et al.
    /// 2012, eq. 30): `φ_a ← φ_a + δr_a · ∇φ_a`, with the gradients of the state before the
    /// shift. A particle moved across a sheared flow takes the velocity of where it lands;
    /// without this the shift carries momentum across the flow, a diffusion that the viscous
    /// term does not know of. The `verlet` integrator's level n−1 gets the same increment.
    fn correct_fields(&self, p: &mut Particles<D>, stride: usize) {
        let (shift, grad) = (&self.shift, &self.grad);
        let inc = |a: usize, f: usize| -> f64 { (0..D).map(|j| shift[a][j] * grad[a * stride + f * D + j]).sum() };
        let verlet = p.rho_prev.len() == p.len();
        for f in 0..=D {
            let (field, prev) = if f < D {
                (&mut p.vel[f], &mut p.vel_prev[f])
            } else {
                (&mut p.rho, &mut p.rho_prev)
            };
            if verlet {
                // both levels in one pass, the increment computed once
                field
                    .par_iter_mut()
                    .zip(prev.par_iter_mut())
                    .enumerate()
                    .for_each(|(a, (v, vp))| {
                        let d = inc(a, f) as Real;
                        *v += d;
                        *vp += d;
                    });
            } else {
                field
                    .par_iter_mut()
                    .enumerate()
                    .for_each(|(a, v)| *v += inc(a, f) as Real);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::QuarticSpline;

    /// A 30 × 30 block of fluid (dx = 0.01 m) with its particles displaced by up to ±0.2 dx (a
    /// fixed pseudo-random pattern), carrying the linear fields `u`, `ρ` of `field`.
    fn block(field: impl Fn([f64; 2]) -> ([f64; 2], f64)) -> Particles<2> {
        let (n, dx) = (30, 0.01);
        let mut p = Particles::<2>::new();
        let mut seed: u64 = 12345;
        let mut jitter = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.4 * dx
        };
        for i in 0..n {
            for j in 0..n {
                let x = [(i as f64 + 0.5) * dx + jitter(), (j as f64 + 0.5) * dx + jitter()];
                let (u, rho) = field(x);
                p.push(x, u, rho, rho * dx * dx, Kind::Fluid, (i * n + j) as u32);
            }
        }
        p
    }

    fn linear(x: [f64; 2]) -> ([f64; 2], f64) {
        (
            [0.3 + 2.0 * x[0] - 5.0 * x[1], -0.1 + 4.0 * x[0] + 1.5 * x[1]],
            1000.0 + 30.0 * x[1] - 10.0 * x[0],
        )
    }

    /// Shifts `p` once with δ⁺ shifting (A = 4, R = 0.2, h = 1.5 dx) and returns, over the
    /// shifted particles, the largest shift (m) and the largest distance of (u, ρ) from the
    /// linear fields at the particles' new positions (m/s, kg/m³).
    fn shift_once(p: &mut Particles<2>, taylor: bool) -> (f64, f64, f64) {
        let (dx, h) = (0.01, 0.015);
        let kern = Kernel::<QuarticSpline>::new(h, 2);
        let mut grid = CellGrid::<2>::new((kern.support2).sqrt(), [None, None]);
        grid.rebuild(p);
        let mut s = Shifting::<2>::new(ShiftingKind::DeltaPlus, 4.0, 1.5, 0.2, dx, taylor);
        s.apply(&kern, &grid, p, 2e-3);
        let (mut moved, mut du, mut drho) = (0.0f64, 0.0f64, 0.0f64);
        for a in 0..p.len() {
            let sh = s.last_shift()[a];
            let len = (sh[0] * sh[0] + sh[1] * sh[1]).sqrt();
            if len == 0.0 {
                continue;
            }
            moved = moved.max(len);
            let (u, rho) = linear(p.position(a));
            du = du.max((0..2).map(|d| (p.vel[d][a] - u[d]).abs()).fold(0.0, f64::max));
            drho = drho.max((p.rho[a] - rho).abs());
        }
        println!("taylor {taylor}: largest shift {moved:.3e} m, u off by {du:.3e} m/s, ρ by {drho:.3e} kg/m³");
        (moved, du, drho)
    }

    #[test]
    fn the_taylor_correction_gives_a_shifted_particle_the_linear_field_where_it_lands() {
        let mut p = block(linear);
        let (moved, du, drho) = shift_once(&mut p, true);
        // The interior particles move by a visible fraction of dx ...
        assert!(moved > 5e-4, "largest shift {moved} m");
        // ... and take u and ρ of where they land, to round-off: the renormalised gradient is
        // exact for a linear field, also in the irregular arrangement.
        assert!(du < 1e-12, "u off the linear field by {du} m/s");
        assert!(drho < 1e-9, "ρ off the linear field by {drho} kg/m³");
    }

    #[test]
    fn without_the_correction_a_shifted_particle_keeps_the_field_of_where_it_was() {
        let mut p = block(linear);
        let (moved, du, drho) = shift_once(&mut p, false);
        // |∇u| ≈ 5 /s, |∇ρ| ≈ 30 kg/m⁴: the error is the shift times the gradient.
        assert!(
            du > 0.5 * moved && du < 6.0 * moved,
            "u off by {du} m/s for a shift of {moved} m"
        );
        assert!(drho > 5.0 * moved, "ρ off by {drho} kg/m³ for a shift of {moved} m");
    }

    #[test]
    fn the_taylor_correction_moves_the_verlet_level_n_minus_1_with_the_particle() {
        // The `verlet` integrator keeps u and ρ of step n−1. A shifted particle is the same
        // particle at a new place: both levels take the increment δr · ∇φ of the current
        // state, so the difference φ^n − φ^{n−1} that the leapfrog steps is kept.
        let mut p = block(linear);
        let (du_prev, drho_prev) = ([0.02, -0.01], 0.7);
        for d in 0..2 {
            p.vel_prev[d] = p.vel[d].iter().map(|&v| v - du_prev[d] as Real).collect();
        }
        p.rho_prev = p.rho.iter().map(|&r| r - drho_prev as Real).collect();
        let ux_before: Vec<f64> = p.vel[0].iter().map(|&v| v as f64).collect();
        let (moved, du, _) = shift_once(&mut p, true);
        assert!(moved > 5e-4 && du < 1e-12, "shift {moved} m, u off by {du} m/s");
        let (mut changed, mut off) = (0.0f64, 0.0f64);
        for a in 0..p.len() {
            changed = changed.max((p.vel[0][a] as f64 - ux_before[a]).abs());
            for d in 0..2 {
                off = off.max((p.vel[d][a] as f64 - p.vel_prev[d][a] as f64 - du_prev[d]).abs());
            }
            // ρ's part relative to its 1000 kg/m³
            off = off.max((p.rho[a] as f64 - p.rho_prev[a] as f64 - drho_prev).abs() * 1e-3);
        }
        // The current level did move (the check below could not pass by doing nothing) ...
        assert!(changed > 1e-3, "the largest change of u was {changed} m/s");
        // ... and the level n−1 moved by as much.
        assert!(off < 1e-12, "φ^n − φ^(n−1) changed by {off}");
    }
}

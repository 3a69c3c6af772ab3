//! The wall particles' pressure taken from the fluid (Adami, Hu & Adams 2012, eq. 27), the
//! alternative to the paper's wall density by continuity (`numerics.wall_pressure`).
//!
//! For a wall particle `w` and its fluid neighbours `f`,
//!
//! ```text
//! p_w = [ Σ_f p_f W_wf + (g − a_w) · Σ_f ρ_f r_wf W_wf ] / Σ_f W_wf,    r_wf = r_w − r_f,
//! ```
//!
//! the Shepard average of the fluid's pressure carried to the wall particle by the
//! hydrostatic (and, for a moving wall, inertial) gradient: `a_w` is the wall's prescribed
//! acceleration. The wall particle then takes the density of that pressure through Tait's law
//! (eq. 24), `ρ_w = ρ0 (1 + p_w/B)^{1/γ}`, so that the pair terms of continuity and momentum
//! read it as they read any density. A wall particle without fluid neighbours keeps ρ0.
//! With the wall density floor (`numerics.wall_density_floor`) `p_w` is kept ≥ 0.
//!
//! [`mdbc`] is the modified dynamic boundary condition of English et al. (2021,
//! `numerics.wall_pressure = "mdbc"`): each wall particle `w` has a ghost node
//! `g = r_w + 2 δ_w n_w` mirrored into the fluid across the wall line (`δ_w` the particle's
//! depth behind the line, `n_w` the wall's normal into the fluid). At `g` the density and its
//! gradient come from the fluid by the first-order consistent interpolation of Liu & Liu
//! (2006), with `ξ_f = r_f − r_g`, `V_f = m_f/ρ_f` and `∇W = ∇_g W(r_g − r_f)`:
//!
//! ```text
//! ⎡ Σ V_f W        Σ V_f ξ_fᵀ W      ⎤ ⎡ ρ_g  ⎤   ⎡ Σ m_f W  ⎤
//! ⎣ Σ V_f ∇W       Σ V_f ∇W ⊗ ξ_f   ⎦ ⎣ ∇ρ_g ⎦ = ⎣ Σ m_f ∇W ⎦
//! ```
//!
//! and the wall particle takes `ρ_w = ρ_g + (r_w − r_g) · ∇ρ_g`, a density field exact to
//! first order across the wall (the hydrostatic and the piston's inertial gradient included,
//! without naming them). Where the system is ill-conditioned (its determinant below
//! [`MDBC_DETERMINANT_LIMIT`]: too little fluid around the ghost node) the ghost node takes
//! the Shepard average `Σ m_f W / Σ V_f W` and the wall particle that density; a ghost node
//! that no fluid reaches leaves ρ0. With the wall density floor `ρ_w` is kept ≥ ρ0.

use rayon::prelude::*;

use crate::kernel::{Kernel, SphKernel};
use crate::neighbours::CellGrid;
use crate::particles::{Kind, Particles, Real, WallTable};
use crate::physics::equation_of_state::Tait;
use crate::physics::small_matrix::solve_leading;

/// The wall density of eq. 27 for every wall particle (fluid particles are left as they
/// are). `gravity` in m/s²; `wall_acceleration(id)` the prescribed acceleration (m/s²) of the
/// wall that the wall particle of persistent id `id` belongs to; `floor`: keep the wall
/// pressure ≥ 0; `scratch` a work buffer (any content; it keeps its length between calls).
#[allow(clippy::too_many_arguments)]
pub fn from_fluid<K: SphKernel, const D: usize, A: Fn(u32) -> [f64; D] + Sync>(
    kern: &Kernel<K>,
    grid: &CellGrid<D>,
    p: &mut Particles<D>,
    eos: &Tait,
    gravity: [f64; D],
    wall_acceleration: A,
    floor: bool,
    scratch: &mut Vec<Real>,
) {
    let (pos, kind, cell, id) = (&p.pos, &p.kind, &p.cell, &p.id);
    let rho_in = &p.rho;
    let support2 = kern.support2;
    each_wall(kind, scratch, |w| {
        let xw: [f64; D] = std::array::from_fn(|d| pos[d][w]);
        let a = wall_acceleration(id[w]);
        let body: [f64; D] = std::array::from_fn(|d| gravity[d] - a[d]);
        let (mut sw, mut swp) = (0.0f64, 0.0f64);
        grid.for_each_neighbour(pos, xw, cell[w] as usize, support2, |f, r, r2| {
            if kind[f] != Kind::Fluid {
                return;
            }
            let wgt = kern.w(r2.sqrt());
            let rho_f = rho_in[f] as f64;
            let mut hydro = 0.0;
            for d in 0..D {
                hydro += body[d] * r[d];
            }
            sw += wgt;
            swp += (eos.pressure(rho_in[f]) as f64 + rho_f * hydro) * wgt;
        });
        if sw <= 0.0 {
            return eos.rho0 as Real;
        }
        let mut pw = swp / sw;
        if floor {
            pw = pw.max(0.0);
        }
        eos.density(pw) as Real
    });
    write_walls(&p.kind, scratch, &mut p.rho);
}

/// `density(w)` for every wall particle `w`, in parallel, into `out[w]` (`out` takes the
/// particle count; fluid slots are left as they were): the new wall densities of a pass,
/// written back with [`write_walls`] once its reads of `ρ` are done. Allocates nothing once
/// `out` has the particle count.
fn each_wall(kind: &[Kind], out: &mut Vec<Real>, density: impl Fn(usize) -> Real + Sync) {
    out.resize(kind.len(), 0.0);
    out.par_iter_mut()
        .with_min_len(256)
        .enumerate()
        .filter(|(w, _)| kind[*w] != Kind::Fluid)
        .for_each(|(w, r)| *r = density(w));
}

/// Copies the wall particles' slots of `new` into `rho` (in parallel).
fn write_walls(kind: &[Kind], new: &[Real], rho: &mut [Real]) {
    rho.par_iter_mut()
        .with_min_len(4096)
        .zip(new.par_iter().zip(kind.par_iter()))
        .filter(|(_, (_, &k))| k != Kind::Fluid)
        .for_each(|(r, (&n, _))| *r = n);
}

/// The ghost node of a wall particle at `x_w` (m), `depth` (m) behind its wall line along the
/// wall's unit normal `normal` into the fluid: its mirror image across the line,
/// `x_w + 2 depth normal`.
pub fn ghost_node<const D: usize>(x_w: [f64; D], normal: [f64; D], depth: f64) -> [f64; D] {
    std::array::from_fn(|d| x_w[d] + 2.0 * depth * normal[d])
}

/// The determinant of mDBC's first-order system below which a ghost node falls back to the
/// Shepard average (the system is dimensionless, 1 for a full support;
/// DualSPHysics' mDBC uses 10⁻³ too).
pub const MDBC_DETERMINANT_LIMIT: f64 = 1e-3;

/// mDBC (English et al. 2021): the density of every wall particle extrapolated to first
/// order from the fluid around its ghost node (module docs). `walls` holds each wall
/// particle's normal and depth by persistent id; `floor`: keep `ρ_w ≥ ρ0`; `scratch` a work
/// buffer (any content). Fluid particles are left as they are.
pub fn mdbc<K: SphKernel, const D: usize>(
    kern: &Kernel<K>,
    grid: &CellGrid<D>,
    p: &mut Particles<D>,
    walls: &WallTable<D>,
    rho0: f64,
    floor: bool,
    scratch: &mut Vec<Real>,
) {
    let (pos, kind, id, mass) = (&p.pos, &p.kind, &p.id, &p.mass);
    let rho_in = &p.rho;
    let support2 = kern.support2;
    let n = D + 1;
    each_wall(kind, scratch, |w| {
        let wid = id[w] as usize;
        let (normal, depth) = (walls.normal[wid], walls.depth[wid]);
        let xw: [f64; D] = std::array::from_fn(|d| pos[d][w]);
        let ghost = ghost_node(xw, normal, depth);
        let xg: [f64; D] = std::array::from_fn(|d| grid.wrap(d, ghost[d]));
        // r_w − r_g = −2 δ n
        let back: [f64; D] = std::array::from_fn(|d| -2.0 * depth * normal[d]);
        let mut a = [[0.0f64; 4]; 4];
        let mut b = [0.0f64; 4];
        grid.for_each_neighbour(pos, xg, grid.cell_of(xg), support2, |f, r, r2| {
            if kind[f] != Kind::Fluid {
                return;
            }
            let rr = r2.sqrt();
            let (wgt, fg) = (kern.w(rr), kern.grad_factor(rr));
            let m = mass[f] as f64;
            let v = m / rho_in[f] as f64;
            // row 0: W; rows 1..=D: ∇W = F r, r = r_g − r_f = −ξ
            let mut phi = [0.0f64; 4];
            phi[0] = wgt;
            for d in 0..D {
                phi[d + 1] = fg * r[d];
            }
            for i in 0..n {
                a[i][0] += v * phi[i];
                for d in 0..D {
                    a[i][d + 1] -= v * phi[i] * r[d];
                }
                b[i] += m * phi[i];
            }
        });
        if a[0][0] <= 0.0 {
            return rho0 as Real;
        }
        let (x, det) = solve_leading(&a, &b, n);
        let mut rho = if det.abs() >= MDBC_DETERMINANT_LIMIT {
            let mut rho = x[0];
            for d in 0..D {
                rho += back[d] * x[d + 1];
            }
            rho
        } else {
            b[0] / a[0][0]
        };
        if floor {
            rho = rho.max(rho0);
        }
        rho as Real
    });
    write_walls(&p.kind, scratch, &mut p.rho);
}

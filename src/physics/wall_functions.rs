//! Turbulent wall functions at the wall particles (model.md section 6, eq. 37–42), for every
//! wall, fixed or moving.
//!
//! For a wall particle `w` with unit normal `n` (into the fluid) and the wall's own velocity
//! `V` (its prescribed motion; 0 for fixed walls):
//!
//! 1. `M = x_w + (Δ + depth_w − dx/2) n`: the point at distance `Δ` along the normal from the
//!    edge particle in front of `w` (`depth_w` is `w`'s distance behind the wall line, `dx/2`
//!    for edge particles, so edge and dummy particles of one normal share one `M`).
//! 2. `u_M = Σ_b V_b u_b w(r_Mb) / Σ_b V_b w(r_Mb)` over fluid particles `b` (eq. 37, Shepard
//!    normalised: `M` sits within a kernel support of the wall, where the plain sum of eq. 37
//!    is short of fluid by up to a half and would bias `u_M` low). Its tangential part
//!    relative to the wall, `u_t = (u_M − V) − ((u_M − V)·n) n`, gives the direction `e`.
//!    If `Σ V_b w < 0.1` (dry) there is no shear: `u* = 0`.
//! 3. `u*` from the log law at `y_M = Δ − dx/2`, the distance of `M` from the **wall line**
//!    (in plunge the edge particles lie `dx/2` behind the wall line, `COMMON.md`): smooth
//!    walls eq. 38 (iterated by [`LogLaw::friction_velocity_smooth`], which switches to the
//!    viscous sublayer `u⁺ = y⁺` below the crossover and returns 0 for `u_M → 0`), rough walls
//!    eq. 39 with the wall's `roughness` ξ (direct, [`LogLaw::friction_velocity_rough`]).
//!    With `wall_functions.sampling = "kernel"` on a rough wall, `u*` is instead the rough
//!    law fitted to the same kernel-weighted sample, `u* = |u_t| / ū⁺` with
//!    `ū⁺ = Σ_b V_b w(r_Mb) u⁺(y_b) / Σ_b V_b w(r_Mb)`, `y_b = y_M − n·(x_M − x_b)` each
//!    sampled particle's own distance from the wall line: exact for a log profile, where the
//!    point law underestimates `u*` because the Shepard average of the concave profile is
//!    below its value at `y_M` (0.9755 in the channel of `tests/validation_turbulence.rs`).
//! 4. The wall particle's velocity is `V + u_δ e`, `u_δ` the log law at `y = δ`
//!    (`wall_functions.edge_offset`, default dx/10; eq. 40 smooth, eq. 41 rough). The normal
//!    component stays the wall's own (no penetration). **Rough walls with `δ < 0.0462 ξ`**
//!    (the paper's flume: δ = 0.25 mm, ξ = 1 cm, δ/ξ = 0.025): eq. 41 gives a negative `u⁺`
//!    ((1/κ) ln 0.025 + 8.5 = −0.50); `log_law.rs` floors it at
//!    [`ROUGH_U_PLUS_FLOOR`](crate::physics::log_law::ROUGH_U_PLUS_FLOOR) = 1, so the wall
//!    particles slide at `u_δ = u*` in the direction of the flow.
//! 5. `k_w = u*²/√C_μ` (eq. 42); for k-ε `ε_w = u*³/(κ y₁)` and the wall particles' eddy
//!    viscosity `ν_T,w = C_μ k_w²/ε_w = κ u* y₁`, all at `y₁ = dx/2`, the first fluid layer's
//!    distance from the wall line: these values enter only the pairs of wall particles with the
//!    first fluid layers, for which they are the log-layer equilibrium. (The `constant`
//!    closure keeps its ν_T on walls.)
//!
//! 6. **The wall shear.** The wall holds the fluid back with the log law's stress `ρ0 u*²`
//!    along `−e`, per unit of wall: edge particle `e`, which stands for the length
//!    `Δs_e = m_e/(ρ0 dx)` of wall, takes the force `ρ0 u*² Δs_e` from its fluid neighbours
//!    `a` in the shares `V_a w_ae / Σ_b V_b w_be` (so the shares sum to the whole force and
//!    momentum is conserved to round-off); in the momentum equation fluid particle `a` gets
//!    `−ρ0 Δs_e u*² e w_ae / (ρ_a Σ_b V_b w_be)` (`TurbulenceState::wall_shear`), and the viscous
//!    term Π_aw (eq. 23) is left out for wall particles. Why: with the wall particles sliding at
//!    `u_δ` and carrying `ν_T,w`, eq. 23 is the only path of the wall shear, and what it transmits
//!    depends on the lattice, δ and the first rows' ν_T, not on the law: in the rough open channel
//!    of `tests/validation_turbulence.rs` at the exact log profile it gives 0.32 ρghS for ρ0 u*² =
//!    0.95 ρghS. The slip velocity, `k_w`, `ε_w` and `ν_T,w` still enter the velocity gradient (S)
//!    and the k and ε diffusion.
//!
//! `u*` is stored per wall particle id in `TurbulenceState::u_star` and written to the frames.
//! Edge and dummy particles are treated alike (a dummy would otherwise stand still under a
//! slipping edge particle, halving the slip the fluid sees).
use crate::case::schema::WallSampling;
use crate::kernel::{Kernel, SphKernel};
use crate::particles::{Kind, Real, TurbReal};
use crate::physics::log_law::{wall_epsilon, wall_k, LogLaw};
use crate::simulation::{Simulation, TurbulenceModel};
use crate::with_kernel;
use rayon::prelude::*;

/// No-slip walls (wall functions off): the factor β by which the velocity difference
/// `u_a − u_w` of a fluid particle `a` and a wall particle `w` is multiplied in the viscous
/// term Π_aw (eq. 23), `β = 1 + d_w / max(d_a, d_min)`, after Morris, Fox & Zhu (1997). It
/// gives the wall particle the velocity `u_w − (d_w/d_a)(u_a − u_w)` extrapolated linearly
/// through the wall line, where the flow's velocity equals the wall's: `d_w` is the wall
/// particle's depth behind the wall line, `d_a = n_w · r_aw − d_w` the fluid particle's
/// distance in front of it along the wall particle's normal. A linear shear flow over the wall
/// then has zero viscous acceleration at every fluid particle (the wall particles continue the
/// field), and Poiseuille flow with 40 particles across is 2.1 % fast at the centre at steady
/// state, the lattice Laplacian's share (docs/validation.md, case `poiseuille`).
///
/// `d_min` (m) is the half spacing `dx/2`, the distance of the first fluid row from the wall
/// line (setup drops fluid closer than that): a particle that comes closer, or a particle
/// beside the end of a wall line (`d_a ≤ 0`), gets the first row's factor instead of an
/// unbounded one. Morris et al. bound β by `β_max = 1.5` instead; on a lattice that bound
/// is reached by every pair of the first fluid row (β = 2 with the edge particles, more with
/// the dummy layers), and the walls then transmit a fraction of the shear: the same
/// Poiseuille flow ran 4.6 % fast (L2 4.1 % of the peak; a 1D model of the lattice operator
/// gives 4.11 % and 1.55 % for the bound and the floor). `r_aw = x_a − x_w` (m).
#[inline(always)]
pub fn no_slip_factor<const D: usize>(
    walls: &crate::particles::WallTable<D>,
    wall_id: usize,
    r_aw: &[f64; D],
    d_min: f64,
) -> f64 {
    let n = walls.normal[wall_id];
    let d_w = walls.depth[wall_id];
    let mut d_a = -d_w;
    for d in 0..D {
        d_a += n[d] * r_aw[d];
    }
    1.0 + d_w / d_a.max(d_min)
}

/// Fluid kernel sum at `M` below which the sampling point is dry (no wall shear).
pub const DRY_SUM: f64 = 0.1;

/// Resolved wall-function parameters (SI units).
#[derive(Clone, Debug)]
pub struct WallFunctionParams {
    /// Δ: distance from an edge particle to its sampling point M along the normal (m).
    pub distance: f64,
    /// δ: distance from the wall line at which the wall particles' velocity is evaluated (m).
    pub edge_offset: f64,
    /// Distance of the edge particles behind the wall line (m), dx/2.
    pub edge_depth: f64,
    /// Log-law constants κ, B, D.
    pub law: LogLaw,
    /// Roughness ξ (m) per `[[wall]]`, `None` for a smooth wall.
    pub roughness: Vec<Option<f64>>,
    /// Molecular viscosity ν (m²/s), for the smooth law.
    pub viscosity: f64,
    /// C_μ (-) for the Dirichlet k.
    pub c_mu: f64,
    /// Strain rate of the fluid particles with `y < y_M` from the log law, `S = u*/(κ y)`
    /// (`wall_functions.log_law_strain`; mixing-length and k closures, `physics::turbulence`).
    pub log_law_strain: bool,
    /// How u* is read from the fluid (`wall_functions.sampling`).
    pub sampling: WallSampling,
}

impl WallFunctionParams {
    /// `y_M = Δ − dx/2`: the distance (m) of `M` from the wall line.
    pub fn y_m(&self) -> f64 {
        self.distance - self.edge_depth
    }

    /// The friction velocity `u*` (m/s) for a tangential speed `u_m` at `y_M` on wall `wall`.
    pub fn friction_velocity(&self, wall: usize, u_m: f64) -> f64 {
        match self.roughness.get(wall).copied().flatten() {
            Some(xi) => self.law.friction_velocity_rough(u_m, self.y_m(), xi),
            None => self.law.friction_velocity_smooth(u_m, self.y_m(), self.viscosity),
        }
    }

    /// The wall particles' tangential slip speed (m/s) at `y = δ` for a friction velocity
    /// `u_star` (eq. 40 smooth, eq. 41 rough).
    pub fn edge_velocity(&self, wall: usize, u_star: f64) -> f64 {
        match self.roughness.get(wall).copied().flatten() {
            Some(xi) => self.law.edge_velocity_rough(u_star, self.edge_offset, xi),
            None => self.law.edge_velocity_smooth(u_star, self.edge_offset, self.viscosity),
        }
    }
}

/// What the wall function gives one wall particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallValues<const D: usize> {
    /// u* (m/s).
    pub u_star: f64,
    /// Velocity of the wall particle (m/s): wall motion plus tangential slip.
    pub velocity: [f64; D],
    /// Dirichlet k (m²/s²), eq. 42.
    pub k: f64,
    /// Dirichlet ε (m²/s³) at y₁ = dx/2.
    pub eps: f64,
    /// Eddy viscosity of the wall particle κ u* y₁ (m²/s).
    pub nu_t: f64,
    /// Kinematic wall shear stress `u*² e` (m²/s²), `e` the direction of the fluid's
    /// tangential velocity relative to the wall at M: the wall pulls the fluid with the
    /// stress `−ρ u*² e`.
    pub shear: [f64; D],
}

/// Steps 2–5 for one wall particle of wall `wall`: from the interpolated fluid velocity at M
/// (`u_m`, with `dry` true when M has no fluid), the wall normal `n` and the wall's velocity
/// `v_wall`.
pub fn wall_values<const D: usize>(
    wf: &WallFunctionParams,
    wall: usize,
    u_m: [f64; D],
    dry: bool,
    n: [f64; D],
    v_wall: [f64; D],
) -> WallValues<D> {
    wall_values_sampled(wf, wall, u_m, dry, n, v_wall, None)
}

/// [`wall_values`] with, for `sampling = "kernel"`, the kernel-weighted mean of the rough
/// law's `u⁺(y_b)` over the fluid particles sampled at M (`u_plus_m`): then
/// `u* = |u_t| / u_plus_m` instead of the log law at `y_M` (`None`: the point law).
pub fn wall_values_sampled<const D: usize>(
    wf: &WallFunctionParams,
    wall: usize,
    u_m: [f64; D],
    dry: bool,
    n: [f64; D],
    v_wall: [f64; D],
    u_plus_m: Option<f64>,
) -> WallValues<D> {
    let y1 = wf.edge_depth;
    let mut rel = [0.0; D];
    let mut un = 0.0;
    for d in 0..D {
        rel[d] = u_m[d] - v_wall[d];
        un += rel[d] * n[d];
    }
    let mut ut2 = 0.0;
    for d in 0..D {
        rel[d] -= un * n[d];
        ut2 += rel[d] * rel[d];
    }
    let ut = ut2.sqrt();
    if dry || ut == 0.0 || !ut.is_finite() {
        return WallValues {
            u_star: 0.0,
            velocity: v_wall,
            k: 0.0,
            eps: 0.0,
            nu_t: 0.0,
            shear: [0.0; D],
        };
    }
    let u_star = match u_plus_m {
        Some(up) if up > 0.0 => ut / up,
        _ => wf.friction_velocity(wall, ut),
    };
    let slip = wf.edge_velocity(wall, u_star);
    let velocity = std::array::from_fn(|d| v_wall[d] + slip * rel[d] / ut);
    WallValues {
        u_star,
        velocity,
        k: wall_k(u_star, wf.c_mu),
        eps: wall_epsilon(u_star, wf.law.kappa, y1),
        nu_t: wf.law.kappa * u_star * y1,
        shear: std::array::from_fn(|d| u_star * u_star * rel[d] / ut),
    }
}

impl<const D: usize> Simulation<D> {
    /// Step 5 (run before the closure so that the velocity gradient sees this evaluation's
    /// wall velocities): the wall functions at every wall particle. No-op when off.
    pub(crate) fn apply_wall_functions(&mut self) {
        if self.params.turbulence.wall_functions.is_none() {
            return;
        }
        with_kernel!(self.params.kernel, K => self.wall_function_pass::<K>());
    }

    fn wall_function_pass<K: SphKernel>(&mut self) {
        let Some(wf) = self.params.turbulence.wall_functions.clone() else {
            return;
        };
        let kern = Kernel::<K>::new(self.params.h, D);
        let model = self.params.turbulence.model;
        let n_wall = self.n_wall;
        let t = self.wall_time;
        let st = &mut self.turb;
        st.wall_speed.clear();
        st.wall_speed.extend(self.motions.iter().map(|m| m.velocity(t)));
        st.u_star.resize(n_wall, 0.0);
        let v_walls = &st.wall_speed;
        let p = &mut self.particles;
        let grid = &self.grid;
        let walls = &self.walls;
        let (pos, vel, rho, mass, kind, id) = (&p.pos, &p.vel, &p.rho, &p.mass, &p.kind, &p.id);
        let support2 = kern.support2;
        let dx = self.params.dx;
        // One gather per wall particle, written to its own slot.
        st.wall_values.clear();
        let iter = (0..p.len())
            .into_par_iter()
            .with_min_len(256)
            .filter(|&i| kind[i] != Kind::Fluid)
            .map(|i| {
                let wid = id[i] as usize;
                let nrm = walls.normal[wid];
                let iw = walls.wall[wid] as usize;
                let reach = wf.distance + walls.depth[wid] - wf.edge_depth;
                let xm: [f64; D] = std::array::from_fn(|d| grid.wrap(d, pos[d][i] + reach * nrm[d]));
                // `sampling = "kernel"` on a rough wall: also Σ V_b w_Mb u⁺(y_b), with
                // y_b = y_M − n·(x_M − x_b) the particle's distance from the wall line.
                let xi = match wf.sampling {
                    WallSampling::Kernel => wf.roughness.get(iw).copied().flatten(),
                    WallSampling::Point => None,
                };
                let y_m = wf.y_m();
                let mut s = 0.0;
                let mut su = [0.0; D];
                let mut s_plus = 0.0;
                grid.for_each_neighbour(pos, xm, grid.cell_of(xm), support2, |b, r, r2| {
                    if kind[b] != Kind::Fluid {
                        return;
                    }
                    let v = mass[b] as f64 / rho[b] as f64 * kern.w(r2.sqrt());
                    s += v;
                    for d in 0..D {
                        su[d] += v * vel[d][b] as f64;
                    }
                    if let Some(xi) = xi {
                        let mut y_b = y_m;
                        for d in 0..D {
                            y_b -= nrm[d] * r[d];
                        }
                        s_plus += v * wf.law.rough_u_plus(y_b, xi);
                    }
                });
                let dry = s < DRY_SUM;
                let u_m: [f64; D] = std::array::from_fn(|d| if dry { 0.0 } else { su[d] / s });
                let mut v_wall = [0.0; D];
                v_wall[0] = v_walls[iw];
                let u_plus_m = xi.map(|_| s_plus / s);
                let v = wall_values_sampled(&wf, iw, u_m, dry, nrm, v_wall, u_plus_m);
                // The wall shear of an edge particle, spread over its fluid neighbours.
                let mut coef = [0.0; D];
                if kind[i] == Kind::Edge && v.u_star > 0.0 {
                    let xe: [f64; D] = std::array::from_fn(|d| pos[d][i]);
                    let mut se = 0.0;
                    grid.for_each_neighbour(pos, xe, grid.cell_of(xe), support2, |b, _r, r2| {
                        if kind[b] == Kind::Fluid {
                            se += mass[b] as f64 / rho[b] as f64 * kern.w(r2.sqrt());
                        }
                    });
                    if se > 0.0 {
                        // ρ0 Δs = m_e / dx: the edge particle's share of the wall, times ρ0.
                        let rho_ds = mass[i] as f64 / dx;
                        coef = std::array::from_fn(|d| rho_ds * v.shear[d] / se);
                    }
                }
                crate::physics::turbulence::WallUpdate {
                    index: i as u32,
                    k_eps_nu: [v.k as TurbReal, v.eps as TurbReal, v.nu_t as TurbReal],
                    u_star: v.u_star as Real,
                    velocity: std::array::from_fn(|d| v.velocity[d] as Real),
                    shear: coef,
                }
            });
        st.wall_values.par_extend(iter);
        let keeps_constant = model == TurbulenceModel::Constant;
        st.wall_shear.clear();
        st.wall_shear.resize(n_wall, [0.0; D]);
        for w in &st.wall_values {
            let i = w.index as usize;
            st.wall_shear[id[i] as usize] = w.shear;
            for d in 0..D {
                p.vel[d][i] = w.velocity[d];
            }
            p.k[i] = w.k_eps_nu[0];
            p.eps[i] = w.k_eps_nu[1];
            if !keeps_constant {
                p.nu_t[i] = w.k_eps_nu[2];
            }
            st.u_star[id[i] as usize] = w.u_star;
        }
    }
}

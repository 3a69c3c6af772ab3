//! Eddy-viscosity turbulence closures (model.md section 3, eq. 25–31, and the k-ε extension).
//!
//! ```text
//! (∂u_i/∂x_j)_a = −(1/ρ_a) Σ_b m_b (u_ab)_i (∇_a w_ab)_j                       (26)
//! s_ij = ½ (∂u_i/∂x_j + ∂u_j/∂x_i),   S = sqrt(2 s_ij s_ij)
//! constant:       ν_T given
//! mixing length:  ν_T = L_m² S                                                   (25)
//! k:              ν_T = C_μ k²/ε (27),  ε = C_μ^{3/4} k^{3/2} / L_m (31)
//!                 dk/dt = Σ_b (m_b/ρ_b) (ν_T,a+ν_T,b)/σ_k k_ab (r_ab·∇_a w_ab)/(r²+η²) + P − ε  (28)
//!                 P = ν_T S² (29, standard),  P = min(ν_T S², √C_μ k S) (30, limited)
//! k-ε:            ν_T = C_μ k²/ε, the same k equation and
//!                 dε/dt = Σ_b (m_b/ρ_b) (ν_T,a+ν_T,b)/σ_ε ε_ab (r_ab·∇_a w_ab)/(r²+η²) + (ε/k)(C_ε1 P − C_ε2 ε)
//! ```
//!
//! **Velocity gradient.** Eq. 26 is evaluated for fluid particles over every neighbour, fluid
//! and wall (wall particles carry their prescribed velocity, or the wall-function slip velocity
//! of `wall_functions`), and then *renormalised* by the inverse of the same sum applied to the
//! position, `M_a = −(1/ρ_a) Σ_b m_b r_ab ⊗ ∇_a w_ab` (Bonet & Lok 1999): the gradient used is
//! `G_a M_a⁻¹`. In a full kernel `M_a ≈ I` and this is eq. 26; where the kernel is truncated
//! (free surface) eq. 26 alone underestimates the gradient by up to a half, which would put a
//! spurious jump of S, P and ν_T at the surface. The renormalised gradient is exact for any
//! linear velocity field, at any particle whose neighbours span the space. When `det M_a` is
//! below [`MIN_RENORMALISATION_DET`] (a particle with too few neighbours, a droplet) the raw
//! eq. 26 is used. Wall particles get `S = 0`: they carry no closure of their own.
//!
//! **Strain of the mean flow** (`turbulence.strain_filter`). The closures are RANS models: their S
//! is the strain rate of the mean flow. The particles' velocity carries numerical noise (the
//! lattice shearing and disordering, acoustic waves) that is not turbulence, and through `S =
//! sqrt(2 s:s)` it only adds: in the rough open channel of `tests/validation_turbulence.rs` the
//! particles' S grew within seconds to 1.25–2.6 × d⟨u⟩/dy of the mean profile, and ν_T = L_m² S
//! flattened the profile. With `"shepard"` the closures take S of
//! `Ḡ_a = Σ_b V_b w_ab G_b / Σ_b V_b w_ab` (fluid `b`, `a` included, `G` the renormalised
//! gradient below): exact wherever `G` is (any linear field), and a kernel-scale average of
//! the noise. `"none"` is eq. 26 at each particle, the paper's. The filtered S is also the
//! S written to the frames.
//!
//! **Near walls** (`wall_functions.log_law_strain`): below the sampling point M the log law
//! gives S = u*/(κ y), and the gradient is taken over fluid neighbours only (see
//! `log_law_strain`).
//!
//! **Free surface.** The trace of `M_a` is the SPH divergence of position `∇·r`, `d` in the
//! bulk (fluid and wall neighbours both count, so walls are not a free surface). A fluid
//! particle is a free-surface particle when `∇·r < surface_divergence · d`, default 0.75 (1.5
//! in 2D, the threshold of `numerics.shifting.surface_threshold`).
//!
//! **Wall distance.** `y_a`, the distance of a fluid particle to the nearest wall line, is
//! computed every evaluation from the edge particles' positions: the nearest edge particle
//! `e` (Euclidean distance, minimum image across a periodic boundary) gives
//! `y_a = n_e · (x_a − x_e) − depth_e`, `n_e` its normal into the fluid, `depth_e = dx/2`
//! the edge particle's distance behind the wall line (exact for straight walls). The search
//! runs over a bucket grid of edge particles ([`EdgeGrid`]).
//!
//! **Channel mixing length.** `L_m = κ y √(1 − y/h)` with `h = y + (z_top + dx/2 − z)` the
//! local water depth above the particle's wall foot, `z_top` the highest fluid particle in
//! the particle's vertical column (width dx, with the columns either side).
//!
//! **Positivity.** k and ε are integrated explicitly like ρ; after every update
//! (predictor and corrector) they are clipped from below at [`K_FLOOR`] and [`EPS_FLOOR`].
//! The k model's ε and the k-ε model's ν_T are computed from the clipped values, so ν_T ≥ 0
//! and finite always.
//!
//! **Wall particles.** They do not evolve k or ε. Without wall functions they take no part in
//! the k and ε diffusion (zero flux through the wall) and have ν_T = 0 (the closures apply to
//! the fluid; molecular viscosity still acts at the wall). With wall functions on, they carry
//! the Dirichlet k (and ε) and the eddy viscosity set by `wall_functions`, and enter the
//! diffusion sums. The `constant` closure gives every particle, wall or fluid, the same ν_T.
use crate::case::schema::{MixingLength, Production, StrainFilter, Turbulence, TurbulenceModel};
use crate::kernel::{Kernel, SphKernel};
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, Particles, Real, TurbReal, WallTable};
use crate::physics::pair_lanes::{gradient_pairs, PairConstants, PairFields};
use crate::physics::small_matrix::{determinant, invert};
use crate::physics::wall_functions::WallFunctionParams;
use crate::simulation::{PairPrecision, Simulation};
use crate::with_kernel;
use rayon::prelude::*;

/// Floor of the turbulent kinetic energy k (m²/s²): k is clipped to it after every update.
pub const K_FLOOR: TurbReal = 1e-12;
/// Floor of the dissipation rate ε (m²/s³): ε is clipped to it after every update.
pub const EPS_FLOOR: TurbReal = 1e-16;
/// Smallest `det M_a` (dimensionless, `d`-th power of the bulk value 1) for which the
/// velocity gradient is renormalised; below it the raw eq. 26 is used.
pub const MIN_RENORMALISATION_DET: f64 = 0.05;

/// Resolved turbulence parameters of a run (SI units).
#[derive(Clone, Debug)]
pub struct TurbulenceParams {
    /// The closure.
    pub model: TurbulenceModel,
    /// ν_T of the `constant` closure (m²/s).
    pub eddy_viscosity: f64,
    /// The mixing length of the mixing-length and k closures.
    pub mixing_length: MixingLength,
    /// Production form of the k equation.
    pub production: Production,
    /// Impose k = [`K_FLOOR`] (i.e. 0) on free-surface particles.
    pub free_surface_k_zero: bool,
    /// C_μ (-).
    pub c_mu: f64,
    /// σ_k (-).
    pub sigma_k: f64,
    /// C_ε1 (-).
    pub c_eps1: f64,
    /// C_ε2 (-).
    pub c_eps2: f64,
    /// σ_ε (-).
    pub sigma_eps: f64,
    /// von Kármán constant κ (-).
    pub kappa: f64,
    /// Free-surface threshold on `∇·r / d` (-), default 0.75.
    pub surface_divergence: f64,
    /// Where S comes from: each particle's gradient, or its Shepard average.
    pub strain_filter: StrainFilter,
    /// Wall functions (section 6), `None` when off.
    pub wall_functions: Option<WallFunctionParams>,
}

impl TurbulenceParams {
    /// No closure at all (laminar runs, operator tests).
    pub fn none() -> Self {
        TurbulenceParams {
            model: TurbulenceModel::None,
            eddy_viscosity: 0.0,
            mixing_length: MixingLength::WallDistance { max: f64::INFINITY },
            production: Production::Standard,
            free_surface_k_zero: false,
            c_mu: 0.09,
            sigma_k: 1.0,
            c_eps1: 1.44,
            c_eps2: 1.92,
            sigma_eps: 1.3,
            kappa: 0.41,
            surface_divergence: 0.75,
            strain_filter: StrainFilter::None,
            wall_functions: None,
        }
    }

    /// From the case's `[turbulence]` table; `wall_functions` resolved by the caller.
    pub fn from_case(t: &Turbulence, wall_functions: Option<WallFunctionParams>) -> Self {
        TurbulenceParams {
            model: t.model,
            eddy_viscosity: t.eddy_viscosity,
            mixing_length: t.mixing_length,
            production: t.production,
            free_surface_k_zero: t.free_surface_k_zero,
            c_mu: t.c_mu,
            sigma_k: t.sigma_k,
            c_eps1: t.c_eps1,
            c_eps2: t.c_eps2,
            sigma_eps: t.sigma_eps,
            kappa: t.kappa,
            surface_divergence: 0.75,
            strain_filter: t.strain_filter,
            wall_functions,
        }
    }

    /// True for the closures that transport k (k, k-ε).
    pub fn transports_k(&self) -> bool {
        matches!(self.model, TurbulenceModel::K | TurbulenceModel::KEpsilon)
    }

    /// True for the k-ε closure.
    pub fn transports_eps(&self) -> bool {
        self.model == TurbulenceModel::KEpsilon
    }

    /// True when the closure needs the mixing length L_m (mixing length, k).
    pub fn needs_mixing_length(&self) -> bool {
        matches!(self.model, TurbulenceModel::MixingLength | TurbulenceModel::K)
    }

    /// `wall_functions.log_law_strain` in effect: on, with wall functions and a closure with
    /// a mixing length.
    pub fn log_law_strain(&self) -> bool {
        self.needs_mixing_length() && self.wall_functions.as_ref().is_some_and(|w| w.log_law_strain)
    }

    /// The largest diffusivity (m²/s) of the k and ε equations for a largest ν_T `nu_t_max`:
    /// `ν_T/σ_k` (and `ν_T/σ_ε` for k-ε); 0 for closures without transport.
    pub fn diffusivity_max(&self, nu_t_max: f64) -> f64 {
        let mut d = 0.0;
        if self.transports_k() {
            d = nu_t_max / self.sigma_k;
        }
        if self.transports_eps() {
            d = f64::max(d, nu_t_max / self.sigma_eps);
        }
        d
    }
}

// ---------------------------------------------------------------- per-particle formulas

/// Strain rate `S = sqrt(2 s_ij s_ij)` (1/s) of a velocity gradient `g[i][j] = ∂u_i/∂x_j`.
#[inline]
pub fn strain_rate<const D: usize>(g: &[[f64; D]; D]) -> f64 {
    let mut s2 = 0.0;
    for i in 0..D {
        for j in 0..D {
            let s = 0.5 * (g[i][j] + g[j][i]);
            s2 += s * s;
        }
    }
    (2.0 * s2).sqrt()
}

/// Production of k (m²/s³): eq. 29 (`standard`, `ν_T S²`) or eq. 30 (`limited`,
/// `min(ν_T S², √C_μ k S)`).
#[inline]
pub fn production(form: Production, nu_t: f64, s: f64, k: f64, c_mu: f64) -> f64 {
    let p = nu_t * s * s;
    match form {
        Production::Standard => p,
        Production::Limited => p.min(c_mu.sqrt() * k * s),
    }
}

/// The k model's dissipation, eq. 31: `ε = C_μ^{3/4} k^{3/2} / L_m` (m²/s³).
#[inline]
pub fn k_model_dissipation(k: f64, l_m: f64, c_mu: f64) -> f64 {
    if l_m <= 0.0 {
        return 0.0;
    }
    c_mu.powf(0.75) * k.max(0.0).powf(1.5) / l_m
}

/// The k model's eddy viscosity, eq. 27 with eq. 31: `ν_T = C_μ k²/ε = C_μ^{1/4} √k L_m` (m²/s).
#[inline]
pub fn k_model_eddy_viscosity(k: f64, l_m: f64, c_mu: f64) -> f64 {
    c_mu.powf(0.25) * k.max(0.0).sqrt() * l_m.max(0.0)
}

/// The k-ε eddy viscosity, eq. 27: `ν_T = C_μ k²/ε` (m²/s), with ε floored at [`EPS_FLOOR`].
#[inline]
pub fn k_epsilon_eddy_viscosity(k: f64, eps: f64, c_mu: f64) -> f64 {
    c_mu * k * k / eps.max(EPS_FLOOR as f64)
}

/// Source of the k equation, `P − ε` (m²/s³).
#[inline]
pub fn k_source(p: f64, eps: f64) -> f64 {
    p - eps
}

/// Source of the ε equation, `(ε/k)(C_ε1 P − C_ε2 ε)` (m²/s⁴), with k floored at [`K_FLOOR`].
#[inline]
pub fn eps_source(p: f64, k: f64, eps: f64, c_eps1: f64, c_eps2: f64) -> f64 {
    eps / k.max(K_FLOOR as f64) * (c_eps1 * p - c_eps2 * eps)
}

/// Mixing length `min(κ y, L_max)` (m).
#[inline]
pub fn wall_mixing_length(y: f64, kappa: f64, l_max: f64) -> f64 {
    (kappa * y.max(0.0)).min(l_max)
}

/// The channel mixing length `κ y √(1 − y/h)` (m), 0 at and above the surface `y ≥ h`.
#[inline]
pub fn channel_mixing_length(y: f64, h: f64, kappa: f64) -> f64 {
    let y = y.max(0.0);
    if h <= 0.0 {
        return 0.0;
    }
    kappa * y * (1.0 - y / h).max(0.0).sqrt()
}

/// The diffusion pair term of eq. 28 for a quantity `φ` (k or ε):
/// `(m_b/ρ_b) (ν_T,a + ν_T,b)/σ φ_ab (r_ab · ∇_a w_ab)/(r² + η²)`, with
/// `r_ab · ∇_a w_ab = F(r) r²` (`grad_factor = F`). Units of `φ` per second.
#[inline(always)]
pub fn diffusion_pair(
    m_b: Real,
    rho_b: Real,
    nu_sum_over_sigma: Real,
    phi_ab: Real,
    r2: Real,
    grad_factor: Real,
    eta2: Real,
) -> Real {
    m_b / rho_b * nu_sum_over_sigma * phi_ab * grad_factor * r2 / (r2 + eta2)
}

/// The particle fields the k and ε transport reads, borrowed apart from the rates it writes.
#[derive(Clone, Copy)]
pub struct TransportView<'a> {
    /// k per particle (m²/s²).
    pub k: &'a [TurbReal],
    /// ε per particle (m²/s³).
    pub eps: &'a [TurbReal],
    /// ν_T per particle (m²/s).
    pub nu_t: &'a [TurbReal],
    /// Mass per particle (kg).
    pub mass: &'a [Real],
    /// Density per particle (kg/m³).
    pub rho: &'a [Real],
    /// Kind per particle.
    pub kind: &'a [Kind],
}

/// Transport terms of k (eq. 28) and ε between fluid particle `a` and neighbour `b` (see
/// [`diffusion_pair`]), added to `acc = (dk/dt, dε/dt)`. `b` takes part if it is fluid, or a
/// wall particle when wall functions are on (Dirichlet values); otherwise the wall is a
/// zero-flux boundary.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn k_eps_transport(
    tp: &TurbulenceParams,
    v: &TransportView<'_>,
    a: usize,
    b: usize,
    r2: f64,
    grad_factor: Real,
    eta2: Real,
    acc: &mut (Real, Real),
) {
    if v.kind[b] != Kind::Fluid && tp.wall_functions.is_none() {
        return;
    }
    let nu = v.nu_t[a] as Real + v.nu_t[b] as Real;
    let (m_b, rho_b, r2) = (v.mass[b], v.rho[b], r2 as Real);
    acc.0 += diffusion_pair(
        m_b,
        rho_b,
        nu / tp.sigma_k as Real,
        v.k[a] as Real - v.k[b] as Real,
        r2,
        grad_factor,
        eta2,
    );
    if tp.transports_eps() {
        acc.1 += diffusion_pair(
            m_b,
            rho_b,
            nu / tp.sigma_eps as Real,
            v.eps[a] as Real - v.eps[b] as Real,
            r2,
            grad_factor,
            eta2,
        );
    }
}

// ---------------------------------------------------------------- wall distance

/// Edge particles bucketed on a uniform grid, for the distance to the nearest wall.
#[derive(Clone, Debug)]
pub struct EdgeGrid<const D: usize> {
    cell: f64,
    lo: [f64; D],
    dims: [usize; D],
    start: Vec<u32>,
    items: Vec<u32>,
    scratch: Vec<u32>,
    fill: Vec<u32>,
    /// The search radius in cells of [`EdgeGrid::distance`] for the `y_cap` given to the
    /// last rebuild (`None`: no cap, `near` unused).
    ring_cap: Option<i64>,
    /// Per cell: whether an edge particle lies in a cell within `ring_cap` cells (Chebyshev).
    /// Where it does not, the search would visit only empty cells.
    near: Vec<bool>,
    /// Scratch of the dilation (reused: no allocation in the time loop).
    dilation: [Vec<u32>; 2],
}

impl<const D: usize> Default for EdgeGrid<D> {
    fn default() -> Self {
        EdgeGrid {
            cell: 1.0,
            lo: [0.0; D],
            dims: [0; D],
            start: Vec::new(),
            items: Vec::new(),
            scratch: Vec::new(),
            fill: Vec::new(),
            ring_cap: None,
            near: Vec::new(),
            dilation: [Vec::new(), Vec::new()],
        }
    }
}

impl<const D: usize> EdgeGrid<D> {
    /// Buckets the edge particles of `p` in cells of size `cell` (m), for searches out to
    /// `y_cap` (m, the `y_cap` later given to [`EdgeGrid::distance`]; infinite: no cap).
    pub fn rebuild(&mut self, p: &Particles<D>, cell: f64, y_cap: f64) {
        self.cell = cell;
        self.ring_cap = None;
        let mut lo = [f64::INFINITY; D];
        let mut hi = [f64::NEG_INFINITY; D];
        self.scratch.clear();
        for i in 0..p.len() {
            if p.kind[i] == Kind::Edge {
                self.scratch.push(i as u32);
                for d in 0..D {
                    lo[d] = lo[d].min(p.pos[d][i]);
                    hi[d] = hi[d].max(p.pos[d][i]);
                }
            }
        }
        if self.scratch.is_empty() {
            self.dims = [0; D];
            self.start.clear();
            self.items.clear();
            return;
        }
        self.lo = lo;
        let mut n = 1;
        for d in 0..D {
            self.dims[d] = ((hi[d] - lo[d]) / cell).floor() as usize + 1;
            n *= self.dims[d];
        }
        self.start.clear();
        self.start.resize(n + 1, 0);
        for &i in &self.scratch {
            let c = self.cell_index(p.position(i as usize));
            self.start[c + 1] += 1;
        }
        for c in 0..n {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(self.scratch.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..n]);
        for j in 0..self.scratch.len() {
            let i = self.scratch[j];
            let c = self.cell_index(p.position(i as usize));
            self.items[self.fill[c] as usize] = i;
            self.fill[c] += 1;
        }
        if y_cap.is_finite() {
            let cap = Self::ring_cap(y_cap, cell);
            self.ring_cap = Some(cap);
            self.dilate(n, cap);
        }
    }

    /// The largest ring [`EdgeGrid::distance`] visits for `y_cap` (m) and cells of `cell` (m).
    fn ring_cap(y_cap: f64, cell: f64) -> i64 {
        ((y_cap / cell).ceil() + 2.0) as i64
    }

    /// `near[c]`: some non-empty cell within Chebyshev distance `r` of cell `c` (of `n`):
    /// the occupancy dilated by a window of `2r + 1` cells along each dimension in turn,
    /// each by a running count along the lines of that dimension.
    fn dilate(&mut self, n: usize, r: i64) {
        let [mut occ, mut out] = std::mem::take(&mut self.dilation);
        occ.clear();
        occ.extend((0..n).map(|c| u32::from(self.start[c + 1] > self.start[c])));
        out.clear();
        out.resize(n, 0);
        let mut stride = 1usize;
        for d in 0..D {
            let len = self.dims[d];
            let r = (r.max(0) as usize).min(len);
            for base in 0..n {
                // `base` is the first cell of a line along `d` when its coordinate `d` is 0.
                if (base / stride) % len != 0 {
                    continue;
                }
                let at = |i: usize| base + i * stride;
                let mut run = 0u32;
                for i in 0..r.min(len) {
                    run += occ[at(i)];
                }
                for i in 0..len {
                    if i + r < len {
                        run += occ[at(i + r)];
                    }
                    out[at(i)] = run;
                    if i >= r {
                        run -= occ[at(i - r)];
                    }
                }
            }
            std::mem::swap(&mut occ, &mut out);
            stride *= len;
        }
        self.near.clear();
        self.near.extend(occ.iter().map(|&c| c > 0));
        self.dilation = [occ, out];
    }

    fn coords(&self, x: [f64; D]) -> [i64; D] {
        std::array::from_fn(|d| ((x[d] - self.lo[d]) / self.cell).floor() as i64)
    }

    fn cell_index(&self, x: [f64; D]) -> usize {
        let c = self.coords(x);
        let mut idx = 0;
        for d in (0..D).rev() {
            idx = idx * self.dims[d] + (c[d].clamp(0, self.dims[d] as i64 - 1) as usize);
        }
        idx
    }

    /// The distance (m) from `x` to the wall line of the nearest edge particle:
    /// `n_e · (x − x_e) − depth_e` (≥ 0), with `relative(x, x_e)` the minimum-image separation.
    /// Searches out to `y_cap` (m) and returns `f64::INFINITY` if no edge particle is closer.
    pub fn distance(
        &self,
        p: &Particles<D>,
        walls: &WallTable<D>,
        relative: impl Fn([f64; D], [f64; D]) -> [f64; D],
        x: [f64; D],
        y_cap: f64,
    ) -> f64 {
        self.nearest(p, walls, relative, x, y_cap).0
    }

    /// [`EdgeGrid::distance`] and the index of the nearest edge particle (`usize::MAX` with
    /// the distance `f64::INFINITY` when none lies within `y_cap`).
    pub fn nearest(
        &self,
        p: &Particles<D>,
        walls: &WallTable<D>,
        relative: impl Fn([f64; D], [f64; D]) -> [f64; D],
        x: [f64; D],
        y_cap: f64,
    ) -> (f64, usize) {
        const NONE: (f64, usize) = (f64::INFINITY, usize::MAX);
        if self.items.is_empty() {
            return NONE;
        }
        let c = self.coords(x);
        if let Some(cap) = self.ring_cap {
            debug_assert_eq!(cap, Self::ring_cap(y_cap, self.cell));
            let inside = (0..D).all(|d| c[d] >= 0 && c[d] < self.dims[d] as i64);
            if inside && !self.near[self.cell_index(x)] {
                // Every cell the search below would visit is empty.
                return NONE;
            }
        }
        // Largest ring that still meets the grid.
        let mut r_max = 0i64;
        for d in 0..D {
            r_max = r_max.max(c[d].abs()).max((c[d] - self.dims[d] as i64 + 1).abs());
        }
        let r_cap = (y_cap / self.cell).ceil() + 2.0;
        if r_cap < r_max as f64 {
            r_max = r_cap as i64;
        }
        let mut best2 = f64::INFINITY;
        let mut best_e = usize::MAX;
        for r in 0..=r_max {
            // Cells with Chebyshev distance exactly r from c: the offsets of the first D − 1
            // dimensions, and along the last one all of −r..=r where those are on the shell,
            // else only ±r. (The nearest edge, ties to the lower index, does not depend on
            // the order of the cells.)
            let side = (2 * r + 1) as usize;
            let total = side.pow(D as u32 - 1);
            for code in 0..total {
                let mut rem = code;
                let mut off = [0i64; D];
                let mut prefix_on_shell = false;
                for o in off.iter_mut().take(D - 1) {
                    *o = (rem % side) as i64 - r;
                    rem /= side;
                    prefix_on_shell |= o.abs() == r;
                }
                let step = if prefix_on_shell || r == 0 { 1 } else { 2 * r as usize };
                for last in (-r..=r).step_by(step) {
                    off[D - 1] = last;
                    let mut idx = 0usize;
                    let mut inside = true;
                    for d in (0..D).rev() {
                        let q = c[d] + off[d];
                        if q < 0 || q >= self.dims[d] as i64 {
                            inside = false;
                            break;
                        }
                        idx = idx * self.dims[d] + q as usize;
                    }
                    if !inside {
                        continue;
                    }
                    for &e in &self.items[self.start[idx] as usize..self.start[idx + 1] as usize] {
                        let e = e as usize;
                        let rel = relative(x, p.position(e));
                        let d2: f64 = rel.iter().map(|v| v * v).sum();
                        if d2 < best2 || (d2 == best2 && e < best_e) {
                            best2 = d2;
                            best_e = e;
                        }
                    }
                }
            }
            // Every cell of ring r+1 lies at least r cells away.
            if best2.sqrt() <= r as f64 * self.cell {
                break;
            }
        }
        if best_e == usize::MAX || best2.sqrt() > y_cap + self.cell {
            return NONE;
        }
        let id = p.id[best_e] as usize;
        let rel = relative(x, p.position(best_e));
        let n = walls.normal[id];
        let mut y = -walls.depth[id];
        for d in 0..D {
            y += n[d] * rel[d];
        }
        (y.max(0.0), best_e)
    }
}

/// What the wall-function pass writes to one wall particle, in the stored precisions (the
/// pass's scratch: 56 bytes per wall particle in 2D).
#[derive(Clone, Copy, Debug)]
pub struct WallUpdate<const D: usize> {
    /// Particle index.
    pub index: u32,
    /// Dirichlet k (m²/s²), ε (m²/s³) and the wall particle's ν_T (m²/s).
    pub k_eps_nu: [TurbReal; 3],
    /// Friction velocity u* (m/s).
    pub u_star: Real,
    /// Velocity of the wall particle (m/s): wall motion plus tangential slip.
    pub velocity: [Real; D],
    /// Wall shear coefficient of an edge particle (see `wall_shear`; zero otherwise).
    pub shear: [f64; D],
}

/// Scratch and per-particle turbulence data that are not particle fields of the restart
/// state. Indexed by particle index (valid between an evaluation and the integration that
/// follows it) except `u_star` and `wall_shear`, indexed by wall particle id.
#[derive(Clone, Debug, Default)]
pub struct TurbulenceState<const D: usize> {
    /// Store the per-particle intermediates `mixing_length`, `wall_distance` and `div_r`
    /// (tests, diagnosis). Off in runs (memory): they are then computed and used
    /// per particle without being kept, and the three arrays are empty (except
    /// `wall_distance`, kept with `nearest_edge` when `wall_functions.log_law_strain` is on).
    pub diagnostics: bool,
    /// Mixing length L_m (m) per particle (0 for walls and closures without it); only with
    /// `diagnostics`.
    pub mixing_length: Vec<Real>,
    /// Distance to the nearest wall line y (m) per fluid particle (∞ when not computed);
    /// only with `diagnostics` or `wall_functions.log_law_strain`.
    pub wall_distance: Vec<f64>,
    /// Index of the nearest edge particle per fluid particle (`u32::MAX`: none), kept with
    /// `wall_distance` when `wall_functions.log_law_strain` is on.
    pub nearest_edge: Vec<u32>,
    /// Renormalised velocity gradient per particle (1/s), `grad[a][i][j] = ∂u_i/∂x_j`, kept
    /// for the Shepard strain filter only.
    pub grad: Vec<[[f64; D]; D]>,
    /// Free-surface flag per particle (fluid only); only with `diagnostics` or
    /// `turbulence.free_surface_k_zero`.
    pub free_surface: Vec<bool>,
    /// Divergence of position ∇·r per particle (-); only with `diagnostics`.
    pub div_r: Vec<Real>,
    /// The particles' S is older than their state (the constant closure skips the strain
    /// pass; `Simulation::refresh_strain` computes it for output).
    pub strain_stale: bool,
    /// Friction velocity u* (m/s) per wall particle id, from the wall functions.
    pub u_star: Vec<Real>,
    /// Edge particles bucketed for the wall distance.
    pub edges: EdgeGrid<D>,
    /// Column tops for the channel mixing length: highest fluid z per column of width dx.
    pub column_top: Vec<f64>,
    /// Abscissa (m) where the first column of `column_top` starts.
    pub column_lo: f64,
    /// Scratch of the wall-function pass: what it writes to each wall particle.
    pub wall_values: Vec<WallUpdate<D>>,
    /// Wall shear of the wall functions per wall particle id (valid for one evaluation): for
    /// an edge particle `e`, `ρ0 Δs_e u*² e_e / Σ_b V_b w_eb` (kg/s² per m of depth), so that
    /// fluid particle `a` receives `−coef · w_ae / ρ_a` (m/s²); zero for other wall particles.
    pub wall_shear: Vec<[f64; D]>,
    /// Scratch of the wall-function pass: each wall's velocity (m/s).
    pub wall_speed: Vec<f64>,
}

impl<const D: usize> TurbulenceState<D> {
    /// Bytes of heap memory held by the per-particle arrays and scratch (from the `Vec`
    /// capacities).
    pub fn heap_bytes(&self) -> usize {
        self.heap_parts().iter().map(|(_, b)| b).sum()
    }

    /// [`TurbulenceState::heap_bytes`] by part: (name, bytes).
    pub fn heap_parts(&self) -> Vec<(&'static str, usize)> {
        use std::mem::size_of;
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * size_of::<T>()
        }
        let e = &self.edges;
        vec![
            ("turbulence: free-surface flags", b(&self.free_surface)),
            (
                "turbulence: L_m, ∇·r (diagnostics only)",
                b(&self.mixing_length) + b(&self.div_r),
            ),
            (
                "turbulence: y, nearest edge (diagnostics; log_law_strain)",
                b(&self.wall_distance) + b(&self.nearest_edge),
            ),
            (
                "turbulence: velocity gradients (strain_filter = shepard)",
                b(&self.grad),
            ),
            (
                "turbulence: wall functions (u*, shear, values, wall speeds)",
                b(&self.u_star) + b(&self.wall_shear) + b(&self.wall_values) + b(&self.wall_speed),
            ),
            (
                "turbulence: edge grid and column tops",
                b(&e.start)
                    + b(&e.items)
                    + b(&e.scratch)
                    + b(&e.fill)
                    + b(&e.dilation[0])
                    + b(&e.dilation[1])
                    + b(&e.near)
                    + b(&self.column_top),
            ),
        ]
    }
}

/// Raw pointer for disjoint parallel writes into a slice: every index is written by one task.
#[derive(Clone, Copy)]
struct Slot<T>(*mut T);
unsafe impl<T> Send for Slot<T> {}
unsafe impl<T> Sync for Slot<T> {}
impl<T> Slot<T> {
    /// A pointer to the start of `v`, or `None` for an empty `v` (nothing to write).
    fn of(v: &mut [T]) -> Option<Self> {
        (!v.is_empty()).then_some(Slot(v.as_mut_ptr()))
    }
    /// # Safety
    /// `i` is in bounds of the slice and no other task writes index `i` concurrently.
    #[inline(always)]
    unsafe fn set(self, i: usize, v: T) {
        *self.0.add(i) = v;
    }
}

/// Refills the diagnostic array `v` with `n` times `fill` when `keep`, else releases it.
fn diagnostic<T: Clone>(v: &mut Vec<T>, keep: bool, n: usize, fill: T) {
    if keep {
        v.clear();
        v.resize(n, fill);
    } else if v.capacity() > 0 {
        *v = Vec::new();
    }
}

impl<const D: usize> Simulation<D> {
    /// Step 4: the velocity gradient, strain rate and free-surface flags (one neighbour pass),
    /// then the eddy viscosity of the chosen closure for every particle.
    pub(crate) fn turbulence_closure(&mut self) {
        let n = self.particles.len();
        let tp = &self.params.turbulence;
        if tp.model == TurbulenceModel::None {
            self.particles.nu_t.iter_mut().for_each(|v| *v = 0.0);
            self.particles.strain.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        let t0 = std::time::Instant::now();
        // A constant ν_T reads no strain rate: S is then an output field, computed when a
        // frame or a line probe asks for it (`refresh_strain`), not every evaluation (unless
        // the diagnostics are kept).
        let t1 = if tp.model == TurbulenceModel::Constant && !self.turb.diagnostics {
            self.turb.strain_stale = true;
            t0
        } else {
            self.strain_and_flags();
            self.phases.add_part(crate::phases::TurbulencePart::Strain, t0)
        };
        let tp = self.params.turbulence.clone();
        let log_law = tp.log_law_strain();
        if tp.model == TurbulenceModel::Constant {
            let nu = tp.eddy_viscosity as TurbReal;
            self.particles.nu_t.iter_mut().for_each(|v| *v = nu);
            self.phases.add_part(crate::phases::TurbulencePart::Closure, t1);
            return;
        }
        if tp.free_surface_k_zero && tp.transports_k() {
            let p = &mut self.particles;
            for i in 0..n {
                if self.turb.free_surface[i] {
                    p.k[i] = K_FLOOR;
                }
            }
        }
        if tp.needs_mixing_length() {
            self.prepare_mixing_lengths();
            if log_law {
                self.wall_distances();
                self.log_law_strain();
            }
        }
        // ν_T and ε are written while the particles are read (positions, k, S): taken out
        // for the loop, like the diagnostic arrays.
        let mut nu_t = std::mem::take(&mut self.particles.nu_t);
        let mut eps = std::mem::take(&mut self.particles.eps);
        // With the log-law strain y is already stored (and read from there).
        let mut y_diag = if log_law {
            Vec::new()
        } else {
            std::mem::take(&mut self.turb.wall_distance)
        };
        let mut l_diag = std::mem::take(&mut self.turb.mixing_length);
        let ctx = MixingContext::new(self);
        let p = &self.particles;
        let c_mu = tp.c_mu;
        let (kind, k, strain) = (&p.kind, &p.k, &p.strain);
        let (y_out, l_out) = (Slot::of(&mut y_diag), Slot::of(&mut l_diag));
        // L_m of fluid particle i (and y), stored only for the diagnostics.
        let l_m = |i: usize| -> f64 {
            let (y, l) = ctx.mixing_length(i);
            // SAFETY: index `i` is written only by the task handling particle `i`.
            unsafe {
                if let Some(o) = y_out {
                    o.set(i, y);
                }
                if let Some(o) = l_out {
                    o.set(i, l);
                }
            }
            l as f64
        };
        match tp.model {
            TurbulenceModel::MixingLength => {
                nu_t.par_iter_mut().enumerate().with_min_len(256).for_each(|(i, nu)| {
                    *nu = if kind[i] == Kind::Fluid {
                        let l = l_m(i);
                        (l * l * strain[i] as f64) as TurbReal
                    } else {
                        0.0
                    };
                });
            }
            TurbulenceModel::K => {
                // ν_T of eq. 27/31 and ε of eq. 31 (diagnostic field, and the sink of the k
                // equation) from the same L_m.
                nu_t.par_iter_mut()
                    .zip(eps.par_iter_mut())
                    .enumerate()
                    .with_min_len(256)
                    .for_each(|(i, (nu, e))| {
                        if kind[i] == Kind::Fluid {
                            let l = l_m(i);
                            *nu = k_model_eddy_viscosity(k[i] as f64, l, c_mu) as TurbReal;
                            *e = k_model_dissipation(k[i] as f64, l, c_mu) as TurbReal;
                        } else {
                            *nu = 0.0;
                        }
                    });
            }
            TurbulenceModel::KEpsilon => {
                let eps_keps = &eps;
                nu_t.par_iter_mut().enumerate().for_each(|(i, nu)| {
                    *nu = if kind[i] == Kind::Fluid {
                        k_epsilon_eddy_viscosity(k[i] as f64, eps_keps[i] as f64, c_mu) as TurbReal
                    } else {
                        0.0
                    };
                });
            }
            TurbulenceModel::None | TurbulenceModel::Constant => {}
        }
        self.particles.nu_t = nu_t;
        self.particles.eps = eps;
        if !log_law {
            self.turb.wall_distance = y_diag;
        }
        self.turb.mixing_length = l_diag;
        self.phases.add_part(crate::phases::TurbulencePart::Closure, t1);
    }

    /// The strain rate S (eq. 26) and the free-surface flags of every particle for the
    /// current positions and velocities (one neighbour pass; sizes the per-particle
    /// turbulence arrays the closure keeps).
    fn strain_and_flags(&mut self) {
        let n = self.particles.len();
        let tp = &self.params.turbulence;
        // Per-particle arrays only for the closures that use them (memory).
        let st = &mut self.turb;
        st.strain_stale = false;
        let keep = st.diagnostics;
        let ml_keep = keep && tp.needs_mixing_length();
        // `wall_functions.log_law_strain` reads y and the nearest edge after the wall
        // functions: then they are stored, diagnostics or not.
        let log_law = tp.log_law_strain();
        diagnostic(&mut st.mixing_length, ml_keep, n, 0.0);
        diagnostic(&mut st.wall_distance, ml_keep || log_law, n, f64::INFINITY);
        diagnostic(&mut st.nearest_edge, log_law, n, u32::MAX);
        diagnostic(&mut st.div_r, keep, n, 0.0);
        // The free-surface flags are read only by `free_surface_k_zero` (and the tests).
        diagnostic(&mut st.free_surface, keep || tp.free_surface_k_zero, n, false);
        with_kernel!(self.params.kernel, K => self.strain_pass::<K>());
    }

    /// Brings the strain rate S of the particles up to date for output (frames, line probes):
    /// a no-op when the closure computed it in the last evaluation; with a constant ν_T,
    /// which reads no S, it is computed here from the current state.
    pub fn refresh_strain(&mut self) {
        if self.turb.strain_stale && self.params.turbulence.model != TurbulenceModel::None {
            self.strain_and_flags();
        }
    }

    /// The neighbour pass of eq. 26: renormalised velocity gradient → S, and ∇·r → the
    /// free-surface flag, for every fluid particle (walls get S = 0). With the Shepard strain
    /// filter the gradients are kept and a second pass averages them before S is taken.
    fn strain_pass<K: SphKernel>(&mut self) {
        let kern = Kernel::<K>::new(self.params.h, D);
        let threshold = self.params.turbulence.surface_divergence * D as f64;
        let filter = self.params.turbulence.strain_filter;
        let p = &mut self.particles;
        let grid = &self.grid;
        let (pos, vel, rho, mass, kind, cell) = (&p.pos, &p.vel, &p.rho, &p.mass, &p.kind, &p.cell);
        let support2 = kern.support2;
        let st = &mut self.turb;
        let div_out = Slot::of(&mut st.div_r);
        let any_periodic = grid.periodic.iter().any(Option::is_some);
        let keep = filter == StrainFilter::Shepard;
        // `wall_functions.log_law_strain`: the gradient of the fluid alone (see
        // `log_law_strain`).
        let fluid_only = self.params.turbulence.log_law_strain();
        let single = self.pair_precision == PairPrecision::Single;
        let lane_h = kern.lane_constants();
        let fields = PairFields {
            pos,
            vel,
            mass,
            rho,
            pr2: &[],
            nu_t: &p.nu_t,
            k: &[],
            eps: &[],
            visc_norm: &[],
        };
        if keep {
            st.grad.resize(p.len(), [[0.0; D]; D]);
        } else {
            st.grad.clear();
        }
        let mut grads = std::mem::take(&mut st.grad);
        // The renormalised gradient and ∇·r of fluid particle `a` (`None` for walls).
        let gradient = |list: &mut NeighbourList<D>, a: usize| -> Option<([[f64; D]; D], f64)> {
            if kind[a] != Kind::Fluid {
                return None;
            }
            let xa: [f64; D] = std::array::from_fn(|d| pos[d][a]);
            let ua: [Real; D] = std::array::from_fn(|d| vel[d][a]);
            let mut g = [[0.0f64; D]; D];
            // `m`: the renormalisation of `g` (over the same neighbours); `m_all`: over all
            // neighbours, for ∇·r (walls are not a free surface), summed only with
            // `fluid_only` (else `m` is it).
            let mut m = [[0.0f64; D]; D];
            let mut m_all = [[0.0f64; D]; D];
            // The neighbours b ≠ a inside the support, in cell order (the vectorised
            // candidate scan of the interactions pass), then the sums in that order.
            grid.gather_neighbours(pos, xa, cell[a] as usize, support2, a, list);
            if single {
                // Eight neighbours at a time in single precision (`physics::pair_lanes`).
                let c = PairConstants::at(a, xa, std::array::from_fn(|d| ua[d] as f64), lane_h);
                let sums = gradient_pairs::<K, D>(&fields, kind, &c, grid, &list.idx[..list.len], fluid_only);
                (g, m, m_all) = (sums.g, sums.m, sums.m_all);
            } else {
                for &b in &list.idx[..list.len] {
                    let b = b as usize;
                    let (r, r2) = grid.separation(pos, xa, b, any_periodic);
                    let fw = kern.grad_factor(r2.sqrt());
                    let mb = mass[b] as f64;
                    let in_gradient = !fluid_only || kind[b] == Kind::Fluid;
                    for i in 0..D {
                        let du = (ua[i] - vel[i][b]) as f64;
                        for j in 0..D {
                            let mr = mb * r[i] * fw * r[j];
                            if fluid_only {
                                m_all[i][j] += mr;
                            }
                            if in_gradient {
                                g[i][j] += mb * du * fw * r[j];
                                m[i][j] += mr;
                            }
                        }
                    }
                }
            }
            let inv_rho = -1.0 / rho[a] as f64;
            let mut trace = 0.0;
            for i in 0..D {
                for j in 0..D {
                    g[i][j] *= inv_rho;
                    m[i][j] *= inv_rho;
                }
                // Without `fluid_only`, `m` (scaled above) is over all neighbours.
                trace += if fluid_only { m_all[i][i] * inv_rho } else { m[i][i] };
            }
            let grad = match invert(&m) {
                Some(mi) if determinant(&m) >= MIN_RENORMALISATION_DET => {
                    let mut out = [[0.0; D]; D];
                    for i in 0..D {
                        for j in 0..D {
                            for k in 0..D {
                                out[i][j] += g[i][k] * mi[k][j];
                            }
                        }
                    }
                    out
                }
                _ => g,
            };
            Some((grad, trace))
        };
        // S, ∇·r (kept only with the diagnostics) and the free-surface flag of particle `a`.
        let fs_out = Slot::of(&mut st.free_surface);
        let write = |r: Option<([[f64; D]; D], f64)>, a: usize, s_out: &mut TurbReal| {
            let (s, div, fs) = match r {
                Some((grad, trace)) => (strain_rate(&grad) as TurbReal, trace as Real, trace < threshold),
                None => (0.0, 0.0, false),
            };
            *s_out = s;
            // SAFETY: index `a` is written only by the task handling particle `a`.
            unsafe {
                if let Some(o) = div_out {
                    o.set(a, div);
                }
                if let Some(o) = fs_out {
                    o.set(a, fs);
                }
            }
        };
        let outputs = p.strain.par_iter_mut().enumerate().with_min_len(512);
        if keep {
            outputs.zip(grads.par_iter_mut()).for_each_init(
                NeighbourList::<D>::default,
                |list, ((a, s_out), g_out)| {
                    let r = gradient(list, a);
                    *g_out = r.map_or([[0.0; D]; D], |(g, _)| g);
                    write(r, a, s_out);
                },
            );
        } else {
            outputs.for_each_init(NeighbourList::<D>::default, |list, (a, s_out)| {
                write(gradient(list, a), a, s_out)
            });
        }
        if keep {
            // The Shepard average of the gradient over the fluid particles of the support,
            // `a` itself included: Σ_b V_b w_ab G_b / Σ_b V_b w_ab.
            let w0 = kern.w(0.0);
            let grads = &grads;
            p.strain.par_iter_mut().enumerate().with_min_len(512).for_each_init(
                NeighbourList::<D>::default,
                |list, (a, s_out)| {
                    if kind[a] != Kind::Fluid {
                        return;
                    }
                    let xa: [f64; D] = std::array::from_fn(|d| pos[d][a]);
                    let va = mass[a] as f64 / rho[a] as f64 * w0;
                    let mut sum = va;
                    let mut g = grads[a];
                    for row in g.iter_mut() {
                        for v in row.iter_mut() {
                            *v *= va;
                        }
                    }
                    grid.gather_neighbours(pos, xa, cell[a] as usize, support2, a, list);
                    for &b in &list.idx[..list.len] {
                        let b = b as usize;
                        if kind[b] != Kind::Fluid {
                            continue;
                        }
                        let (_, r2) = grid.separation(pos, xa, b, any_periodic);
                        let vb = mass[b] as f64 / rho[b] as f64 * kern.w(r2.sqrt());
                        sum += vb;
                        for i in 0..D {
                            for j in 0..D {
                                g[i][j] += vb * grads[b][i][j];
                            }
                        }
                    }
                    for row in g.iter_mut() {
                        for v in row.iter_mut() {
                            *v /= sum;
                        }
                    }
                    *s_out = strain_rate(&g) as TurbReal;
                },
            );
        }
        self.turb.grad = grads;
    }

    /// `wall_functions.log_law_strain`: the strain rate of a fluid particle closer to the wall
    /// line than the sampling point M (`y < y_M`) is the log law's, `S = u*/(κ y)`, `u*` that
    /// of its nearest edge particle (this evaluation's wall functions) and `y` floored at δ
    /// (`wall_functions.edge_offset`, where the log law gives the wall particles' slip). Not
    /// where that `u*` is 0 (dry M). The floor is not the first row's dx/2: with L_m = κ y (…)
    /// of the particle's own y, the k equation's equilibrium L_m² S²/√C_μ = u*²(1 − y/h)/√C_μ
    /// holds at any y only if S uses the same y (a floor at dx/2 gave a particle below it the
    /// fraction (y/(dx/2))² of that k). With the option on, the
    /// velocity gradient of every fluid particle (eq. 26, renormalised) is also taken over its
    /// fluid neighbours only (`strain_pass`): the wall particles carry the
    /// log law's slip at δ, a boundary value, not a sample of the velocity field, and on the
    /// rows above M the jump to it made S 1.07–1.26 du/dy at the exact log profile.
    /// Reads `wall_distance` and `nearest_edge` ([`Simulation::wall_distances`]).
    fn log_law_strain(&mut self) {
        let Some(wf) = self.params.turbulence.wall_functions.as_ref() else {
            return;
        };
        if !self.params.turbulence.log_law_strain() {
            return;
        }
        let (y_m, y_min, kappa) = (wf.y_m(), wf.edge_offset, wf.law.kappa);
        let p = &mut self.particles;
        let st = &self.turb;
        for a in 0..p.len() {
            if p.kind[a] != Kind::Fluid {
                continue;
            }
            let (y, e) = (st.wall_distance[a], st.nearest_edge[a]);
            if y >= y_m || e == u32::MAX {
                continue;
            }
            let us = st.u_star.get(p.id[e as usize] as usize).copied().unwrap_or(0.0) as f64;
            if us > 0.0 {
                p.strain[a] = (us / (kappa * y.max(y_min))) as TurbReal;
            }
        }
    }

    /// The wall distance y and the nearest edge particle of every fluid particle, stored in
    /// `wall_distance` and `nearest_edge` (∞ and `u32::MAX` for the others, and for all with
    /// a constant L_m): only with `wall_functions.log_law_strain`, which reads them after the
    /// wall functions; otherwise y is computed per particle where L_m is (`MixingContext`).
    fn wall_distances(&mut self) {
        let tp = &self.params.turbulence;
        let ml = tp.mixing_length;
        if let MixingLength::Constant { .. } = ml {
            return;
        }
        let y_cap = wall_distance_cap(ml, tp.kappa);
        let p = &self.particles;
        let st = &mut self.turb;
        let grid = &self.grid;
        let walls = &self.walls;
        let edges = &st.edges;
        st.wall_distance
            .par_iter_mut()
            .zip(st.nearest_edge.par_iter_mut())
            .enumerate()
            .with_min_len(256)
            .for_each(|(i, (y, e))| {
                (*y, *e) = if p.kind[i] == Kind::Fluid {
                    let (y, e) = edges.nearest(p, walls, |a, b| grid.relative(a, b), p.position(i), y_cap);
                    (y, if e == usize::MAX { u32::MAX } else { e as u32 })
                } else {
                    (f64::INFINITY, u32::MAX)
                };
            });
    }

    /// The per-evaluation preparation of the mixing length: the edge-particle grid of the
    /// wall distance, and the column tops of the channel form.
    fn prepare_mixing_lengths(&mut self) {
        let tp = &self.params.turbulence;
        let ml = tp.mixing_length;
        let p = &self.particles;
        let n = p.len();
        let st = &mut self.turb;
        if let MixingLength::Constant { .. } = ml {
            return;
        }
        let support = self.params.support();
        st.edges.rebuild(p, 2.0 * support, wall_distance_cap(ml, tp.kappa));
        if let MixingLength::Channel = ml {
            let dx = self.params.dx;
            let vz = D - 1;
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for i in 0..n {
                if p.kind[i] == Kind::Fluid {
                    lo = lo.min(p.pos[0][i]);
                    hi = hi.max(p.pos[0][i]);
                }
            }
            st.column_top.clear();
            if !lo.is_finite() {
                return;
            }
            let nc = ((hi - lo) / dx).floor() as usize + 1;
            st.column_top.resize(nc, f64::NEG_INFINITY);
            st.column_lo = lo;
            for i in 0..n {
                if p.kind[i] == Kind::Fluid {
                    let c = column(p.pos[0][i], lo, dx, nc);
                    st.column_top[c] = st.column_top[c].max(p.pos[vz][i]);
                }
            }
        }
    }
}

/// The search radius (m) of the wall distance for a mixing length: `L_max / κ` for the
/// wall-distance form with a finite cap, else no cap.
fn wall_distance_cap(ml: MixingLength, kappa: f64) -> f64 {
    match ml {
        MixingLength::WallDistance { max } if max.is_finite() => max / kappa,
        _ => f64::INFINITY,
    }
}

/// The column of width `dx` of abscissa `x`, for columns from `lo`, `nc` of them.
#[inline]
fn column(x: f64, lo: f64, dx: f64, nc: usize) -> usize {
    (((x - lo) / dx).floor() as usize).min(nc - 1)
}

/// What the mixing length of one fluid particle reads, borrowed for one evaluation.
struct MixingContext<'a, const D: usize> {
    ml: MixingLength,
    kappa: f64,
    y_cap: f64,
    dx: f64,
    p: &'a Particles<D>,
    walls: &'a WallTable<D>,
    grid: &'a crate::neighbours::CellGrid<D>,
    edges: &'a EdgeGrid<D>,
    column_top: &'a [f64],
    column_lo: f64,
    /// The stored wall distances, when computed before (`wall_functions.log_law_strain`).
    y_stored: Option<&'a [f64]>,
}

impl<'a, const D: usize> MixingContext<'a, D> {
    fn new(s: &'a Simulation<D>) -> Self {
        let tp = &s.params.turbulence;
        MixingContext {
            ml: tp.mixing_length,
            kappa: tp.kappa,
            y_cap: wall_distance_cap(tp.mixing_length, tp.kappa),
            dx: s.params.dx,
            p: &s.particles,
            walls: &s.walls,
            grid: &s.grid,
            edges: &s.turb.edges,
            column_top: &s.turb.column_top,
            column_lo: s.turb.column_lo,
            y_stored: tp.log_law_strain().then_some(s.turb.wall_distance.as_slice()),
        }
    }

    /// `(y, L_m)` of fluid particle `i`: the distance to the nearest wall line (m; ∞ when
    /// not needed or beyond the search radius) and the mixing length (m).
    #[inline]
    fn mixing_length(&self, i: usize) -> (f64, Real) {
        let p = self.p;
        let distance = || {
            if let Some(y) = self.y_stored {
                return y[i];
            }
            let grid = self.grid;
            self.edges
                .distance(p, self.walls, |a, b| grid.relative(a, b), p.position(i), self.y_cap)
        };
        match self.ml {
            MixingLength::Constant { value } => (f64::INFINITY, value as Real),
            MixingLength::WallDistance { max } => {
                let y = distance();
                (y, wall_mixing_length(y, self.kappa, max) as Real)
            }
            MixingLength::Channel => {
                let y = distance();
                let nc = self.column_top.len();
                if nc == 0 {
                    return (y, 0.0);
                }
                let (dx, vz) = (self.dx, D - 1);
                let c = column(p.pos[0][i], self.column_lo, dx, nc);
                let top = self.column_top[c.saturating_sub(1)..=(c + 1).min(nc - 1)]
                    .iter()
                    .cloned()
                    .fold(f64::NEG_INFINITY, f64::max);
                let h = y + (top + 0.5 * dx - p.pos[vz][i]).max(0.0);
                (y, channel_mixing_length(y, h, self.kappa) as Real)
            }
        }
    }
}

/// Integrates k (and ε for k-ε) of fluid particles over `dt` (s) with the rates of the last
/// evaluation: `φ = φ_base + dt (transport + source)`, `φ_base` the current value
/// (`base = None`: Euler step, symplectic predictor) or the saved state of the step's start
/// (symplectic corrector); then clipped at the floors. Wall particles keep their values.
pub fn integrate_k_eps<const D: usize>(
    tp: &TurbulenceParams,
    p: &mut Particles<D>,
    base: Option<(&[TurbReal], &[TurbReal])>,
    dt: f64,
) {
    if !tp.transports_k() {
        return;
    }
    let keps = tp.transports_eps();
    let (c_mu, c1, c2, form) = (tp.c_mu, tp.c_eps1, tp.c_eps2, tp.production);
    let Particles {
        kind,
        nu_t,
        strain,
        dk,
        deps,
        k,
        eps,
        ..
    } = p;
    let (kind, nu_t, strain, dk, deps) = (&*kind, &*nu_t, &*strain, &*dk, &*deps);
    k.par_iter_mut()
        .zip(eps.par_iter_mut())
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, (kv, ev))| {
            if kind[i] != Kind::Fluid {
                return;
            }
            // Both rates from the evaluated state (k, ε, ν_T, S of the last evaluation).
            let (ki, ei) = (*kv as f64, *ev as f64);
            let prod = production(form, nu_t[i] as f64, strain[i] as f64, ki, c_mu);
            let rk = dk[i] as f64 + k_source(prod, ei);
            let kb = base.map_or(*kv, |(kb, _)| kb[i]) as f64;
            *kv = (kb + dt * rk).max(K_FLOOR as f64) as TurbReal;
            if keps {
                let re = deps[i] as f64 + eps_source(prod, ki, ei, c1, c2);
                let eb = base.map_or(*ev, |(_, eb)| eb[i]) as f64;
                *ev = (eb + dt * re).max(EPS_FLOOR as f64) as TurbReal;
            }
        });
}

//! Turbulence closures and wall functions (model.md sections 3 and 6): each test fails if a
//! sign, a factor or an index is wrong.

use plunge::case;
use plunge::case::schema::{Integrator, KernelKind, MixingLength, Production, TimeStep, TurbulenceModel};
use plunge::particles::{Kind, Particles, TurbReal, WallTable};
use plunge::physics::equation_of_state::Tait;
use plunge::physics::log_law::LogLaw;
use plunge::physics::time_step::StepLimits;
use plunge::physics::turbulence::{self as turb, TurbulenceParams};
use plunge::physics::wall_functions::{wall_values, WallFunctionParams};
use plunge::setup;
use plunge::simulation::{Params, Simulation};
use std::path::Path;

const DX: f64 = 0.01;

fn params(kernel: KernelKind, tp: TurbulenceParams) -> Params<2> {
    Params {
        dx: DX,
        h: 1.3 * DX,
        kernel,
        eos: Tait::new(1000.0, 20.0, 7.0),
        gravity: [0.0, 0.0],
        viscosity: 0.0,
        artificial_viscosity: 0.0,
        turbulence: tp,
        integrator: Integrator::Euler,
        time_step: TimeStep::Adaptive,
        limits: StepLimits {
            cfl: 0.2,
            force: 0.25,
            viscous: 0.125,
            viscous_radius: 0.0,
            artificial_radius: 0.0,
        },
        min_time_step: 1e-12,
        periodic: [None, None],
    }
}

fn lattice(n: usize, vel: impl Fn(f64, f64) -> [f64; 2], k: impl Fn(f64, f64) -> f64) -> Particles<2> {
    let mut p = Particles::<2>::new();
    let mut id = 0;
    for j in 0..n {
        for i in 0..n {
            let (x, z) = (i as f64 * DX, j as f64 * DX);
            p.push([x, z], vel(x, z), 1000.0, 1000.0 * DX * DX, Kind::Fluid, id);
            p.k[id as usize] = k(x, z) as TurbReal;
            id += 1;
        }
    }
    p
}

fn evaluated(p: Particles<2>, params: Params<2>) -> Simulation<2> {
    let mut s = Simulation::new(params, p, WallTable::default(), Vec::new());
    // Keep ∇·r, y and L_m per particle (not stored in runs).
    s.turb.diagnostics = true;
    s.rebuild_neighbours();
    s.evaluate();
    s
}

fn model(m: TurbulenceModel) -> TurbulenceParams {
    TurbulenceParams {
        model: m,
        eddy_viscosity: 1e-3,
        mixing_length: MixingLength::Constant { value: 0.02 },
        ..TurbulenceParams::none()
    }
}

/// eq. 26: a linear field u = A x has ∂u_i/∂x_j = A_ij, so S = sqrt(2 s:s) with s the
/// symmetric part of A, exactly (to the round-off of the single-precision S) at every particle whose neighbours span the plane
/// (the gradient is renormalised), interior and edges of the block alike; S = 0 for a
/// rotation. Without the renormalisation the interior value would be off by the lattice
/// moment (~1 %), the edges by up to 50 %.
#[test]
fn strain_rate_of_a_linear_field_is_exact() {
    // Symmetric part s = [[0.3, 0.25], [0.25, -0.1]]: S = √(2 s:s).
    let a = [[0.3, 0.7], [-0.2, -0.1]];
    let s_exact = (2.0f64 * (0.09 + 2.0 * 0.0625 + 0.01)).sqrt();
    for kernel in [KernelKind::Quartic, KernelKind::Cubic, KernelKind::Wendland2] {
        let s = evaluated(
            lattice(
                15,
                |x, z| [a[0][0] * x + a[0][1] * z, a[1][0] * x + a[1][1] * z],
                |_, _| 0.0,
            ),
            params(kernel, model(TurbulenceModel::MixingLength)),
        );
        let p = &s.particles;
        let mut n_interior = 0;
        for i in 0..p.len() {
            // S is stored in single precision: round-off 2^-24 relative.
            let rel = (p.strain[i] as f64 - s_exact).abs() / s_exact;
            assert!(
                rel < f32::EPSILON as f64,
                "{kernel:?}: S = {} vs {s_exact} at {:?}",
                p.strain[i],
                p.position(i)
            );
            let (x, z) = (p.pos[0][i], p.pos[1][i]);
            if x > 0.04 && x < 0.10 && z > 0.04 && z < 0.10 {
                n_interior += 1;
                assert!(!s.turb.free_surface[i], "interior particle flagged free surface");
                // The lattice moment: 1.948 for the quartic kernel at h = 1.3 dx.
                assert!((s.turb.div_r[i] - 2.0).abs() < 0.1, "∇·r = {}", s.turb.div_r[i]);
            }
        }
        assert!(n_interior > 20);
        // Block corners and sides are free surface (∇·r < 1.5).
        let corner = (0..p.len())
            .find(|&i| p.pos[0][i] == 0.0 && p.pos[1][i] == 0.0)
            .unwrap();
        assert!(s.turb.free_surface[corner]);
        // Mixing length: ν_T = L_m² S with the constant L_m = 0.02 m (S as stored).
        assert_eq!(p.nu_t[corner], (0.02 * 0.02 * p.strain[corner] as f64) as TurbReal);
    }
    // A rigid rotation has no strain.
    let s = evaluated(
        lattice(12, |x, z| [-0.5 * z, 0.5 * x], |_, _| 0.0),
        params(KernelKind::Quartic, model(TurbulenceModel::MixingLength)),
    );
    assert!(s.particles.strain.iter().all(|&v| v.abs() < 1e-12));
}

/// The constant closure reads no S: its evaluations skip the strain pass (the flume's default
/// closure spent half its step there) and leave S stale; `refresh_strain`, called before a
/// frame or a line probe is written, then gives the exact S of eq. 26 for the current state,
/// and the dynamics do not depend on whether S was computed (bit-identical steps).
#[test]
fn constant_closure_computes_the_strain_rate_only_for_output() {
    let a = [[0.3, 0.7], [-0.2, -0.1]];
    let s_exact = (2.0f64 * (0.09 + 2.0 * 0.0625 + 0.01)).sqrt();
    let field = |x: f64, z: f64| [a[0][0] * x + a[0][1] * z, a[1][0] * x + a[1][1] * z];
    let build = |diagnostics: bool| {
        let mut s = Simulation::new(
            params(KernelKind::Quartic, model(TurbulenceModel::Constant)),
            lattice(15, field, |_, _| 0.0),
            WallTable::default(),
            Vec::new(),
        );
        s.turb.diagnostics = diagnostics;
        s
    };
    let mut lazy = build(false);
    lazy.rebuild_neighbours();
    lazy.evaluate();
    assert!(
        lazy.turb.strain_stale,
        "the constant closure computed S in an evaluation"
    );
    assert!(lazy.particles.strain.iter().all(|&v| v == 0.0));
    assert!(lazy.particles.nu_t.iter().all(|&v| v == 1e-3 as TurbReal));
    lazy.refresh_strain();
    assert!(!lazy.turb.strain_stale);
    for i in 0..lazy.particles.len() {
        let v = lazy.particles.strain[i] as f64;
        assert!(
            (v - s_exact).abs() < f32::EPSILON as f64 * s_exact,
            "S = {v} vs {s_exact}"
        );
    }
    // A second refresh of an up-to-date S changes nothing.
    let before = lazy.particles.strain.clone();
    lazy.refresh_strain();
    assert_eq!(before, lazy.particles.strain);
    // The steps are the same whether S is computed every evaluation or not.
    let (mut on, mut off) = (build(true), build(false));
    for _ in 0..5 {
        on.advance().unwrap();
        off.advance().unwrap();
    }
    assert_eq!(on.particles.pos, off.particles.pos);
    assert_eq!(on.particles.vel, off.particles.vel);
    assert_eq!(on.particles.rho, off.particles.rho);
}

/// The Shepard strain filter (`turbulence.strain_filter = "shepard"`): S is taken from
/// `Ḡ_a = Σ_b V_b w_ab G_b / Σ_b V_b w_ab` over the fluid particles of the support, `a`
/// included, `G` the renormalised eq. 26.
/// - A linear field: `G` is exact at every particle, so `Ḡ` and S are exact to round-off at
///   every particle, interior and block edges alike (a filter that forgot to normalise, or
///   left `a` out of one of the two sums, would be off by the lattice sum, ~1e-3, or more).
/// - A disordered field (a shear plus per-particle noise): S equals the brute-force average
///   of the kept gradients, recomputed here over all pairs with the kernel (index, weights,
///   self term), and the filter off gives `S = sqrt(2 s:s)` of the particle's own `G`
///   (eq. 26 unchanged).
/// - Noise: with velocity noise uniform in ±γ dx/2 per component on a shear γ, the raw S
///   scatters and is biased high (the noise enters `sqrt(2 s:s)`); the filtered S scatters
///   less (measured: rms 0.105 → 0.056, mean +0.013 → +0.003 of γ).
#[test]
fn shepard_strain_filter_is_exact_for_linear_fields_and_averages_the_gradient() {
    use plunge::case::schema::StrainFilter;
    use plunge::kernel::{Kernel, QuarticSpline};
    let a = [[0.3, 0.7], [-0.2, -0.1]];
    let s_exact = (2.0f64 * (0.09 + 2.0 * 0.0625 + 0.01)).sqrt();
    let filtered = |m: TurbulenceModel| TurbulenceParams {
        strain_filter: StrainFilter::Shepard,
        ..model(m)
    };
    for kernel in [KernelKind::Quartic, KernelKind::Cubic, KernelKind::Wendland2] {
        let s = evaluated(
            lattice(
                15,
                |x, z| [a[0][0] * x + a[0][1] * z, a[1][0] * x + a[1][1] * z],
                |_, _| 0.0,
            ),
            params(kernel, filtered(TurbulenceModel::MixingLength)),
        );
        for (i, &v) in s.particles.strain.iter().enumerate() {
            assert!(
                // S is stored in single precision: round-off 2^-24 relative.
                (v as f64 - s_exact).abs() < f32::EPSILON as f64 * s_exact,
                "{kernel:?}: filtered S = {v} vs {s_exact} at {:?}",
                s.particles.position(i)
            );
        }
    }
    // A shear u = γ z with noise of 0.1 γ dx per particle (a fixed hash), quartic kernel.
    let gamma = 2.0;
    // splitmix64 of the lattice indices: uniform in [−1, 1).
    let noise = |x: f64, z: f64| {
        let mut v = ((x / DX).round() as u64) << 32 | (z / DX).round() as u64;
        v = v.wrapping_add(0x9e37_79b9_7f4a_7c15);
        v = (v ^ (v >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        v = (v ^ (v >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        v ^= v >> 31;
        (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    let amp = 0.5 * gamma * DX;
    let field = |x: f64, z: f64| [gamma * z + amp * noise(x, z), amp * noise(z + 0.5 * DX, x)];
    let on = evaluated(
        lattice(30, field, |_, _| 0.0),
        params(KernelKind::Quartic, filtered(TurbulenceModel::MixingLength)),
    );
    let off = evaluated(
        lattice(30, field, |_, _| 0.0),
        params(KernelKind::Quartic, model(TurbulenceModel::MixingLength)),
    );
    let (p, g) = (&on.particles, &on.turb.grad);
    assert_eq!(g.len(), p.len());
    assert!(off.turb.grad.is_empty(), "the filter off keeps no gradients");
    let kern = Kernel::<QuarticSpline>::new(1.3 * DX, 2);
    let (mut err_raw, mut err_filtered, mut n) = ([0.0; 2], [0.0; 2], 0);
    for i in 0..p.len() {
        // Filter off: S of the particle's own gradient (same order of particles: same setup).
        let raw = turb::strain_rate(&g[i]);
        assert!(
            (off.particles.strain[i] as f64 - raw).abs() < f32::EPSILON as f64 * raw.max(1.0),
            "raw S at {i}"
        );
        let (mut sum, mut avg) = (0.0, [[0.0; 2]; 2]);
        for b in 0..p.len() {
            let r = ((p.pos[0][i] - p.pos[0][b]).powi(2) + (p.pos[1][i] - p.pos[1][b]).powi(2)).sqrt();
            let v = p.mass[b] / p.rho[b] * kern.w(r);
            sum += v;
            for (row, gb) in avg.iter_mut().zip(&g[b]) {
                for (x, y) in row.iter_mut().zip(gb) {
                    *x += v * y;
                }
            }
        }
        for row in avg.iter_mut() {
            for x in row.iter_mut() {
                *x /= sum;
            }
        }
        let want = turb::strain_rate(&avg);
        assert!(
            // S in single precision (2^-24 relative) on top of the summation order.
            (p.strain[i] as f64 - want).abs() < f32::EPSILON as f64 * want,
            "filtered S {} vs brute force {want} at {i}",
            p.strain[i]
        );
        let (x, z) = (p.pos[0][i], p.pos[1][i]);
        if x > 0.05 && x < 0.24 && z > 0.05 && z < 0.24 {
            for (e, s) in [(&mut err_raw, raw), (&mut err_filtered, p.strain[i] as f64)] {
                e[0] += s / gamma - 1.0;
                e[1] += (s / gamma - 1.0).powi(2);
            }
            n += 1;
        }
    }
    let stats = |e: [f64; 2]| (e[0] / n as f64, (e[1] / n as f64).sqrt());
    let (raw, filtered) = (stats(err_raw), stats(err_filtered));
    println!(
        "noisy shear, interior S/γ − 1 (mean, rms): raw {:+.4}, {:.4}; filtered {:+.4}, {:.4} ({n} particles)",
        raw.0, raw.1, filtered.0, filtered.1
    );
    assert!(n > 300);
    assert!(filtered.1 < 0.7 * raw.1, "rms: raw {}, filtered {}", raw.1, filtered.1);
    assert!(
        filtered.0.abs() < 0.5 * raw.0.abs(),
        "bias: raw {}, filtered {}",
        raw.0,
        filtered.0
    );
}

/// The k-equation diffusion (eq. 28) conserves Σ (m/ρ) k without sources: the pair term is
/// antisymmetric. It lowers a peak, raises its neighbours, and approximates ∇·(ν_T/σ_k ∇k):
/// for k = x² with constant ν_T, dk/dt = 2 ν_T/σ_k in the interior (to the lattice Laplacian,
/// 0.91 of the continuum for the quartic kernel at h = 1.3 dx).
#[test]
fn k_diffusion_conserves_total_and_has_the_right_sign_and_size() {
    let mut tp = model(TurbulenceModel::K);
    tp.sigma_k = 0.8;
    // Random-ish k, ν_T from the k model (varying in space).
    let kf = |x: f64, z: f64| 0.01 + 0.005 * ((37.0 * x).sin() * (53.0 * z).cos()).abs() + 0.002 * x;
    let s = evaluated(
        lattice(14, |_, _| [0.0, 0.0], kf),
        params(KernelKind::Quartic, tp.clone()),
    );
    let p = &s.particles;
    let (mut total, mut size) = (0.0, 0.0);
    for i in 0..p.len() {
        let v = p.mass[i] / p.rho[i] * p.dk[i] as f64;
        total += v;
        size += v.abs();
    }
    assert!(size > 1e-12, "no diffusion at all");
    // dk/dt is stored in single precision: each term is off by at most 2^-24 of itself.
    assert!(
        total.abs() < f32::EPSILON as f64 * size,
        "Σ V dk/dt = {total:e} (Σ|.| = {size:e})"
    );

    // A peak spreads.
    let s = evaluated(
        lattice(
            11,
            |_, _| [0.0, 0.0],
            |x, z| if x == 0.05 && z == 0.05 { 0.1 } else { 0.01 },
        ),
        params(KernelKind::Quartic, tp.clone()),
    );
    let p = &s.particles;
    let c = (0..p.len())
        .find(|&i| p.pos[0][i] == 0.05 && p.pos[1][i] == 0.05)
        .unwrap();
    let nb = (0..p.len())
        .find(|&i| p.pos[0][i] == 0.06 && p.pos[1][i] == 0.05)
        .unwrap();
    assert!(p.dk[c] < 0.0 && p.dk[nb] > 0.0);

    // Size: constant L_m and uniform k would give uniform ν_T; use the constant closure's ν
    // through a k field x² whose ν_T variation we remove by a huge floor of k: instead take
    // k = k0 + α x², small α, so ν_T ≈ C_μ^¼ √k0 L_m.
    let (k0, alpha) = (0.04, 0.05);
    let s = evaluated(
        lattice(15, |_, _| [0.0, 0.0], |x, _| k0 + alpha * (x - 0.07).powi(2)),
        params(KernelKind::Quartic, tp.clone()),
    );
    let p = &s.particles;
    let nu = turb::k_model_eddy_viscosity(k0, 0.02, 0.09);
    let c = (0..p.len())
        .find(|&i| p.pos[0][i] == 0.07 && p.pos[1][i] == 0.07)
        .unwrap();
    let expect = nu / 0.8 * 2.0 * alpha;
    let ratio = p.dk[c] as f64 / expect;
    assert!(
        (0.85..1.0).contains(&ratio),
        "dk/dt = {} vs {expect} (ratio {ratio})",
        p.dk[c]
    );
}

/// Production (eq. 29, 30), the k model's ε and ν_T (eq. 31, 27) and the k-ε sources
/// against hand values.
#[test]
fn production_and_sources_against_hand_values() {
    // ν_T = 0.01, S = 2, k = 0.05, C_μ = 0.09.
    assert!((turb::production(Production::Standard, 0.01, 2.0, 0.05, 0.09) - 0.04).abs() < 1e-15);
    // limited: min(0.04, 0.3 · 0.05 · 2 = 0.03)
    assert!((turb::production(Production::Limited, 0.01, 2.0, 0.05, 0.09) - 0.03).abs() < 1e-15);
    assert!((turb::production(Production::Limited, 0.001, 2.0, 0.05, 0.09) - 0.004).abs() < 1e-15);
    // eq. 31: ε = 0.09^¾ 0.04^{3/2}/0.1 = 0.164316767 · 0.008 / 0.1
    let e = turb::k_model_dissipation(0.04, 0.1, 0.09);
    assert!((e - 0.164_316_767_251_549_8 * 0.08).abs() < 1e-12, "{e}");
    // eq. 27 with 31: ν_T = C_μ k²/ε
    let nu = turb::k_model_eddy_viscosity(0.04, 0.1, 0.09);
    assert!((nu - 0.09 * 0.04 * 0.04 / e).abs() < 1e-15);
    assert!((nu - 0.547_722_557_505_166 * 0.2 * 0.1).abs() < 1e-12);
    // k-ε: ν_T = C_μ k²/ε
    assert!((turb::k_epsilon_eddy_viscosity(0.05, 0.02, 0.09) - 0.09 * 0.0025 / 0.02).abs() < 1e-15);
    // sources: P = 0.04, k = 0.05, ε = 0.02
    assert!((turb::k_source(0.04, 0.02) - 0.02).abs() < 1e-15);
    let se = turb::eps_source(0.04, 0.05, 0.02, 1.44, 1.92);
    assert!((se - 0.4 * (1.44 * 0.04 - 1.92 * 0.02)).abs() < 1e-15);
    assert!((se - 0.00768).abs() < 1e-12);
    // Mixing lengths.
    assert!((turb::wall_mixing_length(0.1, 0.41, 0.02) - 0.02).abs() < 1e-15);
    assert!((turb::wall_mixing_length(0.01, 0.41, 0.02) - 0.0041).abs() < 1e-15);
    assert!((turb::channel_mixing_length(0.25, 1.0, 0.41) - 0.41 * 0.25 * 0.75f64.sqrt()).abs() < 1e-15);
    assert_eq!(turb::channel_mixing_length(1.2, 1.0, 0.41), 0.0);
}

/// The integration of k and ε: one fluid particle, hand-set rates; Euler step
/// `k ← k + δt (dk_transport + P − ε)`, `ε ← ε + δt (dε_transport + (ε/k)(C1 P − C2 ε))`;
/// floors when a step would make them negative.
#[test]
fn k_epsilon_integration_uses_sources_and_keeps_positivity() {
    let tp = model(TurbulenceModel::KEpsilon);
    let mut p = Particles::<2>::new();
    p.push([0.0, 0.0], [0.0, 0.0], 1000.0, 0.1, Kind::Fluid, 0);
    p.push([1.0, 0.0], [0.0, 0.0], 1000.0, 0.1, Kind::Edge, 1);
    p.k[0] = 0.05;
    p.eps[0] = 0.02;
    p.nu_t[0] = 0.01;
    p.strain[0] = 2.0;
    p.dk[0] = 0.001;
    p.deps[0] = -0.002;
    p.k[1] = 7.0;
    let dt = 0.01;
    turb::integrate_k_eps(&tp, &mut p, None, dt);
    // k and ε are stored in single precision (relative round-off 6e-8 of inputs and result).
    let close = |got: TurbReal, want: f64| (got as f64 - want).abs() < 1e-6 * want;
    assert!(close(p.k[0], 0.05 + dt * (0.001 + 0.04 - 0.02)), "k = {}", p.k[0]);
    assert!(close(p.eps[0], 0.02 + dt * (-0.002 + 0.00768)), "ε = {}", p.eps[0]);
    assert_eq!(p.k[1], 7.0, "wall particles keep their k");
    // From a saved base (symplectic corrector).
    let (kb, eb): (Vec<TurbReal>, Vec<TurbReal>) = (vec![0.1, 0.0], vec![0.03, 0.0]);
    p.k[0] = 0.05;
    p.eps[0] = 0.02;
    turb::integrate_k_eps(&tp, &mut p, Some((&kb, &eb)), dt);
    assert!(close(p.k[0], 0.1 + dt * 0.021), "k = {}", p.k[0]);
    // Positivity.
    p.k[0] = 1e-6;
    p.eps[0] = 1e-3;
    p.dk[0] = -1.0;
    p.deps[0] = -10.0;
    p.strain[0] = 0.0;
    turb::integrate_k_eps(&tp, &mut p, None, dt);
    assert_eq!(p.k[0], turb::K_FLOOR);
    assert_eq!(p.eps[0], turb::EPS_FLOOR);
}

fn build(text: &str) -> Simulation<2> {
    let c = case::parse(text, Path::new("test.toml")).expect("case parses");
    let mut s = setup::build(&c).expect("case builds").0;
    // Keep ∇·r, y and L_m per particle (not stored in runs).
    s.turb.diagnostics = true;
    s
}

/// The wall distance computed from the edge particles equals the analytic distance to the
/// wall lines of a tank with a flat bottom and a 1:2 sloping side; the channel mixing length
/// uses the local depth.
#[test]
fn wall_distance_field_matches_analytic_distances() {
    let text = r#"
[case]
name = "dist"
end_time = 0.1
[numerics]
dx = 0.01
[physics]
viscosity = 1e-6
[turbulence]
model = "mixing_length"
mixing_length = { kind = "wall_distance" }
[[fluid]]
polygon = [[0.0, 0.0], [0.6, 0.0], [0.6, 0.3], [0.0, 0.3]]
[[wall]]
polyline = [[-0.2, 0.5], [0.0, 0.0], [0.6, 0.0], [0.6, 0.5]]
"#;
    let mut s = build(text);
    s.rebuild_neighbours();
    s.evaluate();
    let p = &s.particles;
    // Distances to the three segments.
    let slope = |x: f64, z: f64| {
        // line through (0,0) and (-0.2,0.5): normal into the fluid.
        let (tx, tz) = (-0.2f64, 0.5f64);
        let l = (tx * tx + tz * tz).sqrt();
        (x * tz - z * tx).abs() / l
    };
    let mut checked = 0;
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        let (x, z) = (p.pos[0][i], p.pos[1][i]);
        let d = [z, 0.6 - x, slope(x, z)];
        let exact = d.iter().cloned().fold(f64::INFINITY, f64::min);
        // Away from the corners (where two walls are equally near).
        let mut sorted = d;
        sorted.sort_by(f64::total_cmp);
        if sorted[1] - sorted[0] < 0.03 {
            continue;
        }
        let y = s.turb.wall_distance[i];
        // Straight walls: exact for the flat ones, within the edge spacing along the slope.
        let tol = if exact == d[2] { 0.1 * DX } else { 1e-9 };
        assert!((y - exact).abs() < tol, "y = {y} vs {exact} at ({x}, {z})");
        assert!((s.turb.mixing_length[i] - 0.41 * y).abs() < 1e-12);
        checked += 1;
    }
    assert!(checked > 500, "{checked}");

    // Channel form: flat bed, depth H = 0.2 m.
    let text = r#"
[case]
name = "chan"
end_time = 0.1
[domain]
periodic_x = [0.0, 0.2]
[numerics]
dx = 0.01
[physics]
viscosity = 1e-6
[turbulence]
model = "mixing_length"
mixing_length = { kind = "channel" }
[[fluid]]
box = { min = [0.0, 0.0], max = [0.2, 0.2] }
[[wall]]
polyline = [[-0.1, 0.0], [0.3, 0.0]]
fluid_side = "left"
"#;
    let mut s = build(text);
    s.rebuild_neighbours();
    s.evaluate();
    let p = &s.particles;
    let mut n = 0;
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            let z = p.pos[1][i];
            assert!(
                (s.turb.wall_distance[i] - z).abs() < 1e-9,
                "y = {} at z = {z}",
                s.turb.wall_distance[i]
            );
            let lm = 0.41 * z * (1.0 - z / 0.2).sqrt();
            assert!(
                (s.turb.mixing_length[i] - lm).abs() < 1e-9,
                "L_m = {} vs {lm}",
                s.turb.mixing_length[i]
            );
            n += 1;
        }
    }
    assert_eq!(n, 400);
}

fn wf_params(roughness: Option<f64>) -> WallFunctionParams {
    WallFunctionParams {
        distance: 2.0 * DX,
        edge_offset: DX / 10.0,
        edge_depth: DX / 2.0,
        law: LogLaw::default(),
        roughness: vec![roughness],
        viscosity: 1e-6,
        c_mu: 0.09,
        log_law_strain: false,
        sampling: plunge::case::schema::WallSampling::Point,
    }
}

/// Wall functions against hand values: rough wall ξ = 1 mm, u_M = 1 m/s at y_M = Δ − dx/2 =
/// 0.015 m: u⁺ = ln(15)/0.41 + 8.5 = 15.10499, u* = 0.0662034 m/s; at δ = 1 mm
/// (= ξ, u⁺ = 8.5) the slip is 8.5 u*; k = u*²/0.3. Smooth wall: u* from an independent
/// fixed-point iteration of eq. 38. Then the same through the solver path: a uniform stream
/// over a rough bed, read back at the edge particles.
#[test]
fn wall_function_friction_velocity_and_edge_velocity() {
    let mut wf = wf_params(Some(0.001));
    wf.edge_offset = 0.001;
    let v = wall_values::<2>(&wf, 0, [1.0, 0.3], false, [0.0, 1.0], [0.0, 0.0]);
    let u_plus = 15.0f64.ln() / 0.41 + 8.5;
    let us = 1.0 / u_plus;
    assert!((v.u_star - us).abs() < 1e-12, "{} vs {us}", v.u_star);
    assert!((us - 0.066_203_3).abs() < 2e-7, "{us}");
    assert!((v.velocity[0] - 8.5 * us).abs() < 1e-12 && v.velocity[1] == 0.0);
    assert!((v.k - us * us / 0.3).abs() < 1e-14);
    // Flow the other way and a moving wall: slip relative to the wall, same direction as u_M − V.
    let v2 = wall_values::<2>(&wf, 0, [-0.5, 0.0], false, [0.0, 1.0], [0.5, 0.0]);
    assert!((v2.u_star - us).abs() < 1e-12);
    assert!((v2.velocity[0] - (0.5 - 8.5 * us)).abs() < 1e-12);
    // Paper-like δ/ξ = 0.025: u⁺ floored at 1, slip = u*.
    let mut wfp = wf_params(Some(0.01));
    wfp.edge_offset = 0.00025;
    let v3 = wall_values::<2>(&wfp, 0, [1.0, 0.0], false, [0.0, 1.0], [0.0, 0.0]);
    assert!((v3.velocity[0] - v3.u_star).abs() < 1e-15);
    // Dry point: no shear.
    let v4 = wall_values::<2>(&wf, 0, [1.0, 0.0], true, [0.0, 1.0], [0.0, 0.0]);
    assert_eq!(v4.u_star, 0.0);

    // Smooth: u_M = 0.5 m/s at 0.015 m, ν = 1e-6: fixed point u* = u_M / (ln(y u*/ν)/κ + B).
    let wfs = wf_params(None);
    let mut u: f64 = 0.02;
    for _ in 0..200 {
        u = 0.5 / ((0.015 * u / 1e-6).ln() / 0.41 + 5.2);
    }
    let vs = wall_values::<2>(&wfs, 0, [0.5, 0.0], false, [0.0, 1.0], [0.0, 0.0]);
    assert!((vs.u_star - u).abs() < 1e-12 * u, "{} vs {u}", vs.u_star);
    let yplus = 0.001 * u / 1e-6;
    let expect = if yplus < 11.0623 {
        u * yplus
    } else {
        u * (yplus.ln() / 0.41 + 5.2)
    };
    assert!(
        (vs.velocity[0] - expect).abs() < 1e-12,
        "{} vs {expect}",
        vs.velocity[0]
    );

    // Through the solver: uniform u = 0.4 m/s over a rough bed (ξ = 1 mm), periodic.
    let text = r#"
[case]
name = "wf"
end_time = 0.1
[domain]
periodic_x = [0.0, 0.2]
[numerics]
dx = 0.01
[turbulence]
model = "k"
[wall_functions]
edge_offset = 0.001
[[fluid]]
box = { min = [0.0, 0.0], max = [0.2, 0.2] }
velocity = [0.4, 0.0]
[[wall]]
polyline = [[-0.1, 0.0], [0.3, 0.0]]
fluid_side = "left"
roughness = 0.001
"#;
    let mut s = build(text);
    s.rebuild_neighbours();
    s.evaluate();
    let p = &s.particles;
    let mut n = 0;
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            let ustar = s.turb.u_star[p.id[i] as usize];
            assert!((ustar - 0.4 * us).abs() < 1e-9, "u* = {ustar} vs {}", 0.4 * us);
            assert!((p.vel[0][i] - 8.5 * 0.4 * us).abs() < 1e-9);
            let k_wall = (0.4 * us).powi(2) / 0.3;
            assert!(
                (p.k[i] as f64 - k_wall).abs() < 1e-6 * k_wall,
                "k = {} vs {k_wall}",
                p.k[i]
            );
            n += 1;
        }
    }
    assert_eq!(n, 80, "20 wall particles per layer, edge + 3 dummy layers");
}

/// A small dam break (8 × 6 fluid particles) run for 0.03 s at a fixed step with a closure and
/// an integrator: (mean fluid k, mean fluid ε, mean fluid height z̄), k and ε initially
/// `K0`, `EPS0`.
fn closure_run(model: &str, integrator: &str) -> (f64, f64, f64) {
    let text = format!(
        r#"
[case]
name = "closures"
end_time = 0.03
[numerics]
dx = 0.025
integrator = "{integrator}"
time_step = 2e-4
[physics]
viscosity = 1e-6
[turbulence]
model = "{model}"
eddy_viscosity = 1e-4
initial_k = {K0:e}
initial_epsilon = {EPS0:e}
[[fluid]]
box = {{ min = [0.0, 0.0], max = [0.2, 0.15] }}
[[wall]]
polyline = [[0.0, 0.4], [0.0, 0.0], [0.5, 0.0], [0.5, 0.4]]
"#
    );
    let mut s = build(&text);
    for _ in 0..150 {
        s.advance().expect("the dam break stays stable");
    }
    let p = &s.particles;
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect();
    let mean = |f: &dyn Fn(usize) -> f64| fluid.iter().map(|&i| f(i)).sum::<f64>() / fluid.len() as f64;
    (
        mean(&|i| p.k[i] as f64),
        mean(&|i| p.eps[i] as f64),
        mean(&|i| p.pos[1][i]),
    )
}

const K0: f64 = 1e-4;
const EPS0: f64 = 1e-3;

/// Every closure under every integrator: k (k, k-ε) and ε (k-ε) evolve away from their initial
/// values where the closure transports them, stay there under the closures without k
/// (constant, mixing length), and the three
/// integrators agree over the same 150 fixed steps: mean k and ε within 20 % of their change
/// under `euler`, the mean fluid height within 1 mm. An integrator that leaves k or ε alone
/// differs from the others by their whole change.
#[test]
fn verlet_integrates_k_and_epsilon() {
    for model in ["constant", "mixing_length", "k", "k_epsilon"] {
        let runs: Vec<(&str, (f64, f64, f64))> = ["euler", "symplectic", "verlet"]
            .into_iter()
            .map(|integrator| (integrator, closure_run(model, integrator)))
            .collect();
        let (k_ref, eps_ref, z_ref) = runs[0].1;
        let transports_k = matches!(model, "k" | "k_epsilon");
        let transports_eps = model == "k_epsilon";
        for &(integrator, (k, eps, z)) in &runs {
            eprintln!("{model} {integrator}: k {k:e} ε {eps:e} z̄ {z}");
            assert!(
                (z - z_ref).abs() < 1e-3,
                "{model}, {integrator}: z̄ {z} vs euler {z_ref}"
            );
            for (name, got, reference, initial, transported) in [
                ("k", k, k_ref, K0, transports_k),
                ("ε", eps, eps_ref, EPS0, transports_eps),
            ] {
                if transported {
                    let change = (reference - initial).abs();
                    assert!(
                        change > 0.1 * initial,
                        "{model}: {name} barely moves under euler ({reference:e})"
                    );
                    assert!(
                        (got - reference).abs() < 0.2 * change,
                        "{model}, {integrator}: mean {name} {got:e}, euler {reference:e}, initial {initial:e}"
                    );
                } else if !transports_k {
                    // The closures without k touch neither (the k model derives ε from k).
                    assert!(
                        (got - initial).abs() < 1e-6 * initial,
                        "{model}, {integrator}: {name} moved ({got:e}) though the closure does not transport it"
                    );
                }
            }
        }
    }
}

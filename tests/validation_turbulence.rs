//! Quick validation of the viscous and turbulent closures (the long runs are `--ignored`).

use plunge::case;
use plunge::particles::Kind;
use plunge::setup;
use plunge::simulation::{PairPrecision, Simulation};
use std::path::Path;

fn build(text: &str) -> Simulation<2> {
    let c = case::parse(text, Path::new("test.toml")).expect("case parses");
    setup::build(&c).expect("case builds").0
}

/// Morris, Fox & Zhu (1997) Poiseuille flow: plates L = 1 mm apart, ν = 1e-6 m²/s, body force
/// F = 1e-4 m/s², from rest (references.md §3):
/// `u(z, t) = F z (L − z)/(2ν) − Σ_n 4 F L²/(ν π³ (2n+1)³) sin((2n+1) π z/L) e^{−(2n+1)² π² ν t/L²}`.
fn poiseuille_exact(z: f64, t: f64) -> f64 {
    let (l, nu, f) = (1e-3, 1e-6, 1e-4);
    let pi = std::f64::consts::PI;
    let mut u = f * z * (l - z) / (2.0 * nu);
    for n in 0..200 {
        let m = (2 * n + 1) as f64;
        u -= 4.0 * f * l * l / (nu * pi.powi(3) * m.powi(3))
            * (m * pi * z / l).sin()
            * (-m * m * pi * pi * nu * t / (l * l)).exp();
    }
    u
}

fn support(kernel: &str) -> f64 {
    match kernel {
        "quartic" => 2.5,
        "quintic" => 3.0,
        _ => 2.0,
    }
}

fn poiseuille_case(kernel: &str, h: f64, layers: usize, across: usize) -> String {
    poiseuille_case_with(kernel, h, layers, across, None)
}

/// [`poiseuille_case`] with `numerics.viscous_operator = op` (the default without).
fn poiseuille_case_with(kernel: &str, h: f64, layers: usize, across: usize, op: Option<&str>) -> String {
    let op_line = op.map_or(String::new(), |o| format!("viscous_operator = \"{o}\""));
    let dx = 1e-3 / across as f64;
    let len = (3.3 * 1.1 * h * support(kernel)).ceil() * dx;
    format!(
        r#"
[case]
name = "poiseuille"
end_time = 1.0
[domain]
periodic_x = [0.0, {len}]
[physics]
gravity = [1e-4, 0.0]
viscosity = 1e-6
[numerics]
dx = {dx}
h = {h}
kernel = "{kernel}"
{op_line}
[turbulence]
model = "none"
[[fluid]]
box = {{ min = [0.0, 0.0], max = [{len}, 1e-3] }}
[[wall]]
polyline = [[-1e-3, 0.0], [{wl}, 0.0]]
fluid_side = "left"
layers = {layers}
[[wall]]
polyline = [[-1e-3, 1e-3], [{wl}, 1e-3]]
fluid_side = "right"
layers = {layers}
"#,
        wl = len + 1e-3
    )
}

/// L2 error of the fluid particles' u against the series solution, over the steady peak.
fn poiseuille_l2(sim: &Simulation<2>) -> f64 {
    let p = &sim.particles;
    let (mut e2, mut n) = (0.0, 0);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            e2 += (p.vel[0][i] - poiseuille_exact(p.pos[1][i], sim.time)).powi(2);
            n += 1;
        }
    }
    (e2 / n as f64).sqrt() / 1.25e-5
}

/// Runs the Poiseuille case to the sampling times; returns (t, L2/peak, centre u / exact).
fn run_poiseuille(kernel: &str, h: f64, layers: usize, across: usize, times: &[f64]) -> Vec<(f64, f64, f64)> {
    run_poiseuille_with(kernel, h, layers, across, None, times)
}

/// [`run_poiseuille`] with `numerics.viscous_operator = op`.
fn run_poiseuille_with(
    kernel: &str,
    h: f64,
    layers: usize,
    across: usize,
    op: Option<&str>,
    times: &[f64],
) -> Vec<(f64, f64, f64)> {
    let mut sim = build(&poiseuille_case_with(kernel, h, layers, across, op));
    let mut out = Vec::new();
    for &t in times {
        while sim.time < t {
            sim.advance().expect("stable");
        }
        out.push((sim.time, poiseuille_l2(&sim), centre_ratio(&sim, across)));
    }
    out
}

/// The centre velocity (mean over the particles nearest the centre line) over the series
/// solution's.
fn centre_ratio(sim: &Simulation<2>, across: usize) -> f64 {
    let p = &sim.particles;
    let dz = 0.5e-3 / across as f64 * 1.01;
    let (mut uc, mut nc) = (0.0, 0);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid && (p.pos[1][i] - 0.5e-3).abs() < dz {
            uc += p.vel[0][i];
            nc += 1;
        }
    }
    uc / nc as f64 / poiseuille_exact(0.5e-3, sim.time)
}

/// Morris et al. (1997) Poiseuille flow with 40 particles across, quintic kernel, h = 2 dx
/// (5 dummy layers to fill its support), no-slip walls by Morris's extrapolated wall
/// velocity: L2 error ≤ 3 % of the steady peak at t = 0.0225, 0.045, 0.1125 s. The series
/// solution gives 0.660 of the steady centre velocity 1.25e-5 m/s at 0.1125 s. The steady
/// state (t = 1 s, 2 % target) is the long test `poiseuille_steady_state`.
#[test]
fn poiseuille_flow_follows_morris_series_solution() {
    crate::on_one_thread(|| {
        assert!((poiseuille_exact(0.5e-3, 1e3) - 1.25e-5).abs() < 1e-12);
        let r = poiseuille_exact(0.5e-3, 0.1125) / 1.25e-5;
        assert!((r - 0.660).abs() < 0.0015, "series: {r}");
        let res = run_poiseuille("quintic", 2.0, 5, 40, &[0.0225, 0.045, 0.1125]);
        for &(t, l2, c) in &res {
            println!("t = {t:.4} s: L2/peak = {:.2} %, centre/exact = {c:.4}", 100.0 * l2);
            assert!(l2 <= 0.03, "t = {t}: L2 = {:.2} % of the peak (limit 3 %)", 100.0 * l2);
        }
    })
}

/// No-slip walls (Morris et al.'s extrapolated wall velocity, `wall_functions::no_slip_factor`)
/// on the Poiseuille lattice, one evaluation, no time stepping:
/// - a linear shear `u = γ z` between the plates (the top wall moving at γ L) has zero viscous
///   acceleration at every fluid particle: the extrapolated wall particles continue the
///   linear field through both wall lines (the old bound β ≤ 1.5 left the first rows with
///   an acceleration of the order ν γ / dx);
/// - the exact steady parabola: the walls transmit the momentum balance's shear F L/2 each
///   within 5 %: mean du/dt = 0.041 F (1.85 % of it is the lattice Laplacian, which every
///   row has, the centre rows included; the rest is the linear extrapolation dropping part of
///   the parabola's curvature at the first rows). A 1D model of the same lattice operator
///   gives 0.041 F; with Morris's bound β ≤ 1.5 it gives 0.32 F (the walls transmit 68 %).
#[test]
fn no_slip_walls_continue_the_linear_field() {
    let across = 40;
    let dx = 1e-3 / across as f64;
    let gamma = 1.0;
    let mut sim =
        build(&poiseuille_case("quintic", 2.0, 5, across).replace("gravity = [1e-4, 0.0]", "gravity = [0.0, 0.0]"));
    let set = |sim: &mut Simulation<2>, f: &dyn Fn(f64) -> f64| {
        let p = &mut sim.particles;
        for i in 0..p.len() {
            let z = p.pos[1][i];
            p.vel[0][i] = match p.kind[i] {
                Kind::Fluid => f(z),
                _ if z > 0.5e-3 => f(1e-3),
                _ => 0.0,
            };
            p.vel[1][i] = 0.0;
        }
        sim.rebuild_neighbours();
        sim.evaluate();
    };
    // Double precision: zero to round-off; the single-precision lanes: f32 round-off of the
    // viscous terms (8e-8 of ν γ/dx measured).
    for (prec, tol) in [(PairPrecision::Single, 1e-6), (PairPrecision::Double, 1e-9)] {
        sim.pair_precision = prec;
        set(&mut sim, &|z| gamma * z);
        let scale = 1e-6 * gamma / dx;
        let p = &sim.particles;
        let worst = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.acc[0][i].abs().max(p.acc[1][i].abs()))
            .fold(0.0f64, f64::max);
        assert!(
            worst < tol * scale,
            "{prec:?} linear shear: |du/dt| up to {worst:e} m/s² (ν γ/dx = {scale:e})"
        );
    }

    // The exact steady parabola, with the body force F: mean du/dt over F and the centre row.
    let f = 1e-4;
    sim.params.gravity = [f, 0.0];
    set(&mut sim, &|z| poiseuille_exact(z, 1e3));
    let p = &sim.particles;
    let (mut mean, mut n, mut centre, mut nc) = (0.0, 0, 0.0, 0);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            mean += p.acc[0][i];
            n += 1;
            if (p.pos[1][i] - 0.5e-3).abs() < dx {
                centre += p.acc[0][i];
                nc += 1;
            }
        }
    }
    let (mean, centre) = (mean / n as f64 / f, centre / nc as f64 / f);
    println!("exact parabola: mean du/dt = {mean:.4} F, centre rows {centre:.4} F");
    assert!(
        mean.abs() < 0.05,
        "exact parabola: mean du/dt = {mean:.4} F (wall shear off by that)"
    );
    assert!(centre.abs() < 0.025, "exact parabola: centre du/dt = {centre:.4} F");
}

/// The steady state of the Poiseuille flow (t = 1 s): L2 error against the 2 % target.
/// Long: `cargo test --release --test suite validation_turbulence::poiseuille_steady -- --ignored --nocapture`.
#[test]
#[ignore]
fn poiseuille_steady_state() {
    let res = run_poiseuille("quintic", 2.0, 5, 40, &[1.0]);
    let (t, l2, c) = res[0];
    println!("t = {t:.4} s: L2/peak = {:.2} %, centre/exact = {c:.4}", 100.0 * l2);
    assert!(l2 <= 0.02, "steady L2 = {:.2} % of the peak (limit 2 %)", 100.0 * l2);
}

/// The kernel and h sweep of the Poiseuille flow (run with `--ignored --nocapture`; the report's
/// version is docs/validation.md, case `poiseuille`).
#[test]
#[ignore]
fn poiseuille_kernel_sweep() {
    for (kernel, h, layers) in [
        ("quartic", 1.3, 3),
        ("cubic", 1.3, 3),
        ("quintic", 1.3, 3),
        ("wendland2", 1.3, 3),
        ("quartic", 2.0, 5),
        ("quintic", 1.5, 4),
        ("quintic", 2.0, 5),
    ] {
        let res = run_poiseuille(kernel, h, layers, 40, &[0.0225, 0.045, 0.1125, 1.0]);
        let s: Vec<String> = res
            .iter()
            .map(|(t, l2, c)| format!("t={t:.4}: L2 {:.2} %, centre {:.4}", 100.0 * l2, c))
            .collect();
        println!("{kernel} h={h}: {}", s.join(" | "));
    }
}

/// Morris' viscous term (`numerics.viscous_operator = "morris"` and `"morris_renormalised"`)
/// with the paper's quartic kernel at h = 1.3 dx: the steady Poiseuille flow (t = 1 s from
/// rest) within 2 % of the peak at 20 particles across (eq. 23 is 7 % off at 40 across: its
/// lattice factor 0.91). The sweep over kernels and h at 40 across is
/// `poiseuille_operator_sweep`.
#[test]
fn poiseuille_steady_with_morris_viscous_term() {
    crate::on_one_thread(|| {
        for op in ["morris", "morris_renormalised"] {
            let res = run_poiseuille_with("quartic", 1.3, 3, 20, Some(op), &[1.0]);
            let (t, l2, c) = res[0];
            println!(
                "{op} quartic h = 1.3 dx, 20 across, t = {t:.4} s: L2/peak = {:.2} %, centre/exact = {c:.4}",
                100.0 * l2
            );
            assert!(
                l2 <= 0.02,
                "{op}: steady L2 = {:.2} % of the peak (limit 2 %)",
                100.0 * l2
            );
        }
    })
}

/// The steady Poiseuille error (t = 1 s) of the viscous operators for the four kernels at
/// h = 1.3 and 1.5 dx, each with `min_wall_layers` dummy layers, as a table (L2 / steady
/// peak, centre / series); asserts the renormalised Morris term within 2 % of the peak
/// (docs/validation.md, "Viscous operator"). `PLUNGE_POISEUILLE_OPERATORS` (comma-separated,
/// default `monaghan,morris,morris_renormalised`) picks the operators. Long (24 runs, about
/// 12 min): `cargo test --release --test suite validation_turbulence::poiseuille_operator_sweep
/// -- --ignored --nocapture`.
#[test]
#[ignore]
fn poiseuille_operator_sweep() {
    use plunge::case::schema::KernelKind;
    let ops =
        std::env::var("PLUNGE_POISEUILLE_OPERATORS").unwrap_or_else(|_| "monaghan,morris,morris_renormalised".into());
    let ops: Vec<&str> = ops.split(',').map(str::trim).collect();
    let mut worst: f64 = 0.0;
    let head: String = ops.iter().map(|o| format!(" {o} L2 | {o} centre |")).collect();
    println!("| kernel | h/dx | layers |{head}");
    println!("|---|---|---|{}", "---|---|".repeat(ops.len()));
    for (kernel, kind) in [
        ("cubic", KernelKind::Cubic),
        ("quartic", KernelKind::Quartic),
        ("quintic", KernelKind::Quintic),
        ("wendland2", KernelKind::Wendland2),
    ] {
        for h in [1.3, 1.5] {
            let layers = case::min_wall_layers(kind, h);
            let cells: Vec<String> = ops
                .iter()
                .map(|&op| {
                    let mut sim = build(&poiseuille_case_with(kernel, h, layers, 40, Some(op)));
                    while sim.time < 1.0 {
                        if let Err(e) = sim.advance() {
                            if op == "morris_renormalised" {
                                worst = f64::INFINITY;
                            }
                            let what = e.to_string();
                            return format!("unstable | {}", &what[..what.find(':').unwrap_or(what.len())]);
                        }
                    }
                    let l2 = poiseuille_l2(&sim);
                    if op == "morris_renormalised" {
                        worst = worst.max(l2);
                    }
                    format!("{:.2} % | {:.4}", 100.0 * l2, centre_ratio(&sim, 40))
                })
                .collect();
            println!("| {kernel} | {h} | {layers} | {} |", cells.join(" | "));
        }
    }
    assert!(
        worst <= 0.02,
        "Morris' renormalised operator: worst steady L2 {:.2} %",
        100.0 * worst
    );
}

// ------------------------------------------------------------------ open-channel flow

/// Uniform open-channel flow, periodic in x, depth `H`, driven by the body force g S along a
/// rough bed (ξ), the free surface open. Returns the case text; the fluid starts from `u0(y)`
/// in layers of one spacing.
fn channel_case(model_lines: &str, kernel: &str, h_over_dx: f64, layers: usize, u0: &dyn Fn(f64) -> f64) -> String {
    let (depth, n) = (CH_DEPTH, ch_layers());
    let dx = depth / n as f64;
    // 16 dx, twice that for the wide quintic support (h = 2 dx).
    let len = if h_over_dx > 1.6 { 32.0 * dx } else { 16.0 * dx };
    let mut fluid = String::new();
    for j in 0..n {
        let (z0, z1) = (j as f64 * dx, (j + 1) as f64 * dx);
        fluid += &format!(
            "[[fluid]]\nbox = {{ min = [0.0, {z0}], max = [{len}, {z1}] }}\nvelocity = [{}, 0.0]\n",
            u0(0.5 * (z0 + z1))
        );
    }
    format!(
        r#"
[case]
name = "channel"
end_time = 100.0
[domain]
periodic_x = [0.0, {len}]
[physics]
gravity = [{gx}, -9.81]
viscosity = 1e-6
sound_speed = {c0}
[numerics]
dx = {dx}
h = {h_over_dx}
kernel = "{kernel}"
{model_lines}
{fluid}
[[wall]]
polyline = [[-0.1, 0.0], [{wl}, 0.0]]
fluid_side = "left"
layers = {layers}
roughness = {xi}
"#,
        gx = 9.81 * ch_slope(),
        c0 = ch_c0(),
        xi = CH_XI,
        wl = len + 0.1
    )
}

const CH_DEPTH: f64 = 0.05;
/// Fluid particles across the depth: `PLUNGE_CHANNEL_LAYERS`, default 16 (dx = 3.125 mm).
/// The periodic length stays 16 dx (32 dx for the quintic kernel), so doubling the layers
/// doubles the particles and halves the time step.
fn ch_layers() -> usize {
    match std::env::var("PLUNGE_CHANNEL_LAYERS") {
        Ok(v) => match v.parse::<usize>() {
            Ok(n) if n >= 8 => n,
            _ => panic!("PLUNGE_CHANNEL_LAYERS = {v:?}: expected a whole number of at least 8"),
        },
        Err(_) => 16,
    }
}
const CH_XI: f64 = 1e-3;

/// The bed slope S: `PLUNGE_CHANNEL_SLOPE`, default 3e-3. At S = 1e-3 the stress
/// ρgS(h − y) is a thousandth of the pressure, and the runs are not steady after 30 s; from
/// S = 3e-3 they are, and the momentum balance holds.
fn ch_slope() -> f64 {
    env_f64("PLUNGE_CHANNEL_SLOPE", 3e-3)
}

/// The sound speed (m/s): `PLUNGE_CHANNEL_C0`, default 7 (about 10 × the mean speed at
/// S = 3e-3; scale it with √S for another slope, e.g. 4 at 1e-3).
fn ch_c0() -> f64 {
    env_f64("PLUNGE_CHANNEL_C0", 7.0)
}

/// A positive number from the environment variable `key`, or `default` when it is unset.
fn env_f64(key: &str, default: f64) -> f64 {
    match std::env::var(key) {
        Ok(v) => match v.parse::<f64>() {
            Ok(x) if x > 0.0 && x.is_finite() => x,
            _ => panic!("{key} = {v:?}: expected a positive number"),
        },
        Err(_) => default,
    }
}
const KAPPA: f64 = 0.41;

/// The closures' strain and wall options of the turbulent channel cases, lines for
/// `[turbulence]` and `[wall_functions]`: `PLUNGE_CHANNEL_STRAIN_FILTER` (`none` | `shepard`,
/// default shepard), `PLUNGE_CHANNEL_LOG_LAW_STRAIN` (`true` | `false`, default true) and
/// `PLUNGE_CHANNEL_SAMPLING` (`point` | `kernel`, default kernel). All three at `none`,
/// `false`, `point` give the paper's scheme. `PLUNGE_CHANNEL_NUMERICS` adds `[numerics]`
/// lines (see `turbulent_lines`).
fn strain_options() -> (String, String) {
    let var = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.into());
    let filter = var("PLUNGE_CHANNEL_STRAIN_FILTER", "shepard");
    let law = var("PLUNGE_CHANNEL_LOG_LAW_STRAIN", "true");
    let sampling = var("PLUNGE_CHANNEL_SAMPLING", "kernel");
    println!("strain_filter = {filter}, log_law_strain = {law}, sampling = {sampling}");
    (
        format!("strain_filter = \"{filter}\""),
        format!("[wall_functions]\nlog_law_strain = {law}\nsampling = \"{sampling}\""),
    )
}

/// `[turbulence]` and `[wall_functions]` lines of a turbulent channel case: `model_lines` (the
/// `[turbulence]` keys) with the strain options of [`strain_options`].
fn turbulent_lines(model_lines: &str) -> String {
    let (filter, law) = strain_options();
    format!("{}\n[turbulence]\n{model_lines}\n{filter}\n{law}", extra_numerics())
}

/// The density diffusion of the long channel runs, a `[numerics]` line:
/// `PLUNGE_CHANNEL_DIFFUSION` (`none` | `molteni_colagrossi` | `antuono` | `fourtakas`), default
/// `fourtakas`. Without it (the paper's scheme) the pressure term carries 40–70 % of the
/// shear stress and the profile is 9–14 % below the log law.
fn channel_diffusion() -> String {
    let kind = std::env::var("PLUNGE_CHANNEL_DIFFUSION").unwrap_or_else(|_| "fourtakas".into());
    println!("density diffusion: {kind}");
    if kind == "none" {
        String::new()
    } else {
        format!("density_diffusion = {{ kind = \"{kind}\" }}")
    }
}

/// `PLUNGE_CHANNEL_NUMERICS`: extra `[numerics]` lines of every channel case (e.g. shifting),
/// none by default.
fn extra_numerics() -> String {
    let numerics = std::env::var("PLUNGE_CHANNEL_NUMERICS").unwrap_or_default();
    if !numerics.is_empty() {
        println!("[numerics] {numerics}");
    }
    numerics
}

/// The kernel of the turbulent channel runs as `(kernel, h/dx, wall layers)`: the paper's
/// quartic at h = 1.5 dx (3 dummy layers; the case files' default h) by default, or
/// `PLUNGE_CHANNEL_KERNEL=quintic` for the quintic at h = 2 dx (6 layers: its support is
/// 3 h). With density diffusion the mixing length meets the log law within 3.5 % at
/// h = 1.3 dx and 1.5 % at h = 1.5 dx (`PLUNGE_CHANNEL_H=1.3` for the former).
/// `PLUNGE_CHANNEL_H` sets another h/dx for the chosen kernel (with the dummy layers its
/// support needs, `plunge::case::min_wall_layers`, and at least 3).
fn turbulent_kernel() -> (&'static str, f64, usize) {
    let (kernel, h) = match std::env::var("PLUNGE_CHANNEL_KERNEL").as_deref() {
        Err(_) | Ok("quartic") => ("quartic", 1.5),
        Ok("quintic") => ("quintic", 2.0),
        Ok(other) => panic!("PLUNGE_CHANNEL_KERNEL = {other:?}: expected quartic or quintic"),
    };
    let h_set = std::env::var("PLUNGE_CHANNEL_H").is_ok();
    let h = env_f64("PLUNGE_CHANNEL_H", h);
    let layers = if h_set {
        let kind = if kernel == "quintic" {
            plunge::case::KernelKind::Quintic
        } else {
            plunge::case::KernelKind::Quartic
        };
        plunge::case::min_wall_layers(kind, h).max(3)
    } else if kernel == "quintic" {
        6
    } else {
        3
    };
    (kernel, h, layers)
}

fn u_star_exact() -> f64 {
    (9.81 * CH_DEPTH * ch_slope()).sqrt()
}

/// Time-averaged measurements of a channel run.
#[derive(Debug, Default)]
struct ChannelStats {
    /// Bed shear from the momentum balance (Pa): −(Σ m du/dt − Σ m g_x)/L.
    tau: f64,
    /// Mean u per layer of one spacing (m/s), layer j = the particles with j dx ≤ y < (j+1) dx.
    u: Vec<f64>,
    /// Mean height y of the particles of each layer (m): the exact profile is compared at
    /// it, not at the layer's centre (rows that drift off the centres, e.g. the compression
    /// of the column, would otherwise show as alternating errors of ± du/dy dx/2).
    y: Vec<f64>,
    /// Mean k per layer (m²/s²).
    k: Vec<f64>,
    /// Mean strain rate S per layer (1/s).
    s: Vec<f64>,
    /// Mean ν_T per layer (m²/s).
    nu_t: Vec<f64>,
    /// Mean u* of the edge particles (m/s).
    u_star: f64,
    /// Mean w per layer (m/s).
    w: Vec<f64>,
    /// Mean u w per layer (m²/s²): with `u` and `w`, the particles' Reynolds stress
    /// −(⟨u w⟩ − ⟨u⟩⟨w⟩), the momentum their fluctuating motion carries across the layer.
    uw: Vec<f64>,
    /// Shear stress (Pa) across the plane y = j dx carried by the pressure part of the pair
    /// forces of eq. 21 (fluid–fluid and fluid–wall pairs), mean of the snapshots.
    tau_pressure: Vec<f64>,
    /// The same for the viscous part Π_ab (eq. 23).
    tau_viscous: Vec<f64>,
}

/// The shear stress (Pa) across each plane y = j dx (j = 1..n) carried by the pair forces of
/// eq. 21–23 between a fluid particle above and any particle below: −(1/L) Σ f_ab,x, split
/// into the pressure part and the viscous part. Brute force over all pairs (small channel),
/// quartic kernel only. At steady state their sum with the particles' Reynolds stress is the
/// momentum balance ρ g S (h − y) (the wall shear acts on the first rows only).
fn pair_stress(sim: &Simulation<2>, n: usize) -> (Vec<f64>, Vec<f64>) {
    use plunge::kernel::{Kernel, QuarticSpline};
    let p = &sim.particles;
    let (h, dx) = (sim.params.h, sim.params.dx);
    let len = sim.params.periodic[0].unwrap().1;
    let kern = Kernel::<QuarticSpline>::new(h, 2);
    let (support, eta2) = (2.5 * h, (0.1 * h) * (0.1 * h));
    let nu_mol = sim.params.viscosity;
    let (mut tp, mut tv) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    for a in 0..p.len() {
        if p.kind[a] != Kind::Fluid {
            continue;
        }
        for b in 0..p.len() {
            if b == a || p.pos[1][b] >= p.pos[1][a] {
                continue;
            }
            let mut rx = p.pos[0][a] - p.pos[0][b];
            rx -= len * (rx / len).round();
            let rz = p.pos[1][a] - p.pos[1][b];
            let r2 = rx * rx + rz * rz;
            if r2 >= support * support {
                continue;
            }
            let f = kern.grad_factor(r2.sqrt());
            let pres = sim.pressure(a) / (p.rho[a] * p.rho[a]) + sim.pressure(b) / (p.rho[b] * p.rho[b]);
            let pi = if p.kind[b] == Kind::Fluid {
                let udr = (p.vel[0][a] - p.vel[0][b]) * rx + (p.vel[1][a] - p.vel[1][b]) * rz;
                -8.0 * (p.nu_t[a] as f64 + p.nu_t[b] as f64 + 2.0 * nu_mol) / (p.rho[a] + p.rho[b]) * udr / (r2 + eta2)
            } else {
                0.0
            };
            // Force on a from b: −m_a m_b (bracket) F r_ab; planes y = j dx between them.
            let (fp, fv) = (
                -p.mass[a] * p.mass[b] * pres * f * rx,
                -p.mass[a] * p.mass[b] * pi * f * rx,
            );
            let lo = ((p.pos[1][b] / dx).floor() + 1.0).max(1.0) as usize;
            let hi = ((p.pos[1][a] / dx).floor() as usize).min(n);
            for j in lo..=hi {
                tp[j] -= fp / len;
                tv[j] -= fv / len;
            }
        }
    }
    (tp, tv)
}

fn run_channel(text: &str, spin_up: f64, average: f64) -> ChannelStats {
    let env = |k: &str, v: f64| std::env::var(k).ok().and_then(|s| s.parse().ok()).unwrap_or(v);
    let (spin_up, average) = (
        env("PLUNGE_CHANNEL_SPIN_UP", spin_up),
        env("PLUNGE_CHANNEL_AVERAGE", average),
    );
    println!("spin-up {spin_up} s, average {average} s");
    let mut sim = build(text);
    let dx = sim.params.dx;
    let len = sim.params.periodic[0].unwrap().1;
    let n = ch_layers();
    let mut st = ChannelStats {
        u: vec![0.0; n + 2],
        y: vec![0.0; n + 2],
        k: vec![0.0; n + 2],
        s: vec![0.0; n + 2],
        nu_t: vec![0.0; n + 2],
        w: vec![0.0; n + 2],
        uw: vec![0.0; n + 2],
        tau_pressure: vec![0.0; n + 1],
        tau_viscous: vec![0.0; n + 1],
        ..Default::default()
    };
    let quartic = sim.params.kernel == plunge::case::schema::KernelKind::Quartic;
    let mut snapshots = 0usize;
    let mut counts = vec![0usize; n + 2];
    let mut samples = 0usize;
    let gx = sim.params.gravity[0];
    // Progress every second of flow time: mean du/dt / (g S) over that second (the bed
    // shear's deficit) and the mean u of the fluid, to see the flow settle before averaging.
    let (mut next, mut acc_sum, mut acc_n) = (1.0, 0.0, 0usize);
    let clock = std::time::Instant::now();
    while sim.time < spin_up + average {
        sim.advance().expect("stable");
        let p = &sim.particles;
        let (mut ma, mut mt) = (0.0, 0.0);
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid {
                ma += p.mass[i] * p.acc[0][i];
                mt += p.mass[i];
            }
        }
        acc_sum += ma / mt / gx;
        acc_n += 1;
        if sim.time >= next {
            let (mut um, mut nf) = (0.0, 0);
            for i in 0..p.len() {
                if p.kind[i] == Kind::Fluid {
                    um += p.vel[0][i];
                    nf += 1;
                }
            }
            println!(
                "  t = {:.2} s: mean du/dt = {:+.4} g S over the last second, mean u = {:.5} m/s ({:.0} s wall)",
                sim.time,
                acc_sum / acc_n as f64,
                um / nf as f64,
                clock.elapsed().as_secs_f64()
            );
            next += 1.0;
            acc_sum = 0.0;
            acc_n = 0;
        }
        if sim.time < spin_up {
            continue;
        }
        let p = &sim.particles;
        let (mut ma, mut mg) = (0.0, 0.0);
        let (mut us, mut ne) = (0.0, 0);
        for i in 0..p.len() {
            match p.kind[i] {
                Kind::Fluid => {
                    ma += p.mass[i] * p.acc[0][i];
                    mg += p.mass[i] * gx;
                    let j = ((p.pos[1][i] / dx).floor().max(0.0) as usize).min(n + 1);
                    st.u[j] += p.vel[0][i];
                    st.y[j] += p.pos[1][i];
                    st.k[j] += p.k[i] as f64;
                    st.s[j] += p.strain[i] as f64;
                    st.nu_t[j] += p.nu_t[i] as f64;
                    st.w[j] += p.vel[1][i];
                    st.uw[j] += p.vel[0][i] * p.vel[1][i];
                    counts[j] += 1;
                }
                Kind::Edge => {
                    us += sim.turb.u_star.get(p.id[i] as usize).copied().unwrap_or(0.0);
                    ne += 1;
                }
                Kind::Dummy => {}
            }
        }
        st.tau += -(ma - mg) / len;
        st.u_star += if ne > 0 { us / ne as f64 } else { 0.0 };
        if quartic && samples % 200 == 0 {
            let (tp, tv) = pair_stress(&sim, n);
            for j in 0..=n {
                st.tau_pressure[j] += tp[j];
                st.tau_viscous[j] += tv[j];
            }
            snapshots += 1;
        }
        samples += 1;
    }
    st.tau /= samples as f64;
    st.u_star /= samples as f64;
    for j in 0..=n {
        st.tau_pressure[j] /= snapshots.max(1) as f64;
        st.tau_viscous[j] /= snapshots.max(1) as f64;
    }
    println!("{snapshots} snapshots of the pair stresses");
    for j in 0..n + 2 {
        if counts[j] > 0 {
            st.u[j] /= counts[j] as f64;
            st.y[j] /= counts[j] as f64;
            st.k[j] /= counts[j] as f64;
            st.s[j] /= counts[j] as f64;
            st.nu_t[j] /= counts[j] as f64;
            st.w[j] /= counts[j] as f64;
            st.uw[j] /= counts[j] as f64;
        }
    }
    st
}

/// Largest |u/u_exact − 1| over the layers with a < y/h < b.
/// Height (m) at which layer `j` is compared: the mean height of its particles, or its centre
/// when it had none (and in the t = 0 balance, which does not fill `y`).
fn layer_y(st: &ChannelStats, j: usize) -> f64 {
    let centre = (j as f64 + 0.5) * CH_DEPTH / ch_layers() as f64;
    match st.y.get(j) {
        Some(&y) if y > 0.0 => y,
        _ => centre,
    }
}

fn profile_error(st: &ChannelStats, exact: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let mut e: f64 = 0.0;
    for j in 0..ch_layers() {
        let y = layer_y(st, j);
        // A layer that no particle visited (rows can settle off the layer bins) has no mean.
        if st.y.get(j).is_some_and(|&y| y > 0.0) && y / CH_DEPTH > a && y / CH_DEPTH < b {
            e = e.max((st.u[j] / exact(y) - 1.0).abs());
        }
    }
    e
}

fn print_profile(st: &ChannelStats, exact: &dyn Fn(f64) -> f64) {
    let dx = CH_DEPTH / ch_layers() as f64;
    for j in 0..ch_layers() {
        let y = layer_y(st, j);
        // du/dy of the mean profile (central differences, one-sided at the ends)
        let (a, b) = (j.saturating_sub(1), (j + 1).min(ch_layers() - 1));
        let dudy = (st.u[b] - st.u[a]) / (layer_y(st, b) - layer_y(st, a));
        // Shear stress per ρ: the closure's ν_T d⟨u⟩/dy and the particles' Reynolds stress
        // −⟨u'w'⟩, against the momentum balance g S (h − y) (steady state).
        let tau = 9.81 * ch_slope() * (CH_DEPTH - y);
        let rs = -(st.uw[j] - st.u[j] * st.w[j]);
        println!(
            "  y/h = {:.3} (mean of the layer): u = {:.4} m/s, exact {:.4} ({:+.1} %), k = {:.3e}, S = {:.2} 1/s ({:.2} d<u>/dy), ν_T = {:.3e}; ν_T d<u>/dy = {:.2}, −<u'w'> = {:.2} of gS(h − y)",
            y / CH_DEPTH,
            st.u[j],
            exact(y),
            100.0 * (st.u[j] / exact(y) - 1.0),
            st.k[j],
            st.s[j],
            st.s[j] / dudy,
            st.nu_t[j],
            st.nu_t[j] * dudy / tau,
            rs / tau
        );
    }
    for j in 1..ch_layers() {
        let tau = 1000.0 * 9.81 * ch_slope() * (CH_DEPTH - j as f64 * dx);
        if let (Some(tp), Some(tv)) = (st.tau_pressure.get(j), st.tau_viscous.get(j)) {
            println!(
                "  plane y/h = {:.3}: pair stress, pressure {:.3}, viscous {:.3}, sum {:.3} of ρgS(h − y)",
                j as f64 * dx / CH_DEPTH,
                tp / tau,
                tv / tau,
                (tp + tv) / tau
            );
        }
    }
}

/// A channel case: kernel name, h/dx, case text.
type ChannelCase = (&'static str, f64, String);

/// The constant-ν_T channel, ν_T = (κ/6) u* h, no wall functions: ν_T, its exact parabola
/// u = (u*²/ν_T)(y − y²/2h), and the case text per kernel as `(kernel, h/dx, text)`: quartic
/// h = 1.3 dx by default, or the one of [`turbulent_kernel`] when `PLUNGE_CHANNEL_KERNEL` or
/// `PLUNGE_CHANNEL_H` is set. At h = 1.5 dx the parabola is 4.2 % off (eq. 23's lattice
/// factor); the quintic at h = 2 dx is +4.4 % and still rising at 12 s.
fn constant_channel_cases() -> (f64, impl Fn(f64) -> f64 + Copy, Vec<ChannelCase>) {
    let us = u_star_exact();
    let nu_t = KAPPA / 6.0 * us * CH_DEPTH;
    let exact = move |y: f64| us * us / nu_t * (y - y * y / (2.0 * CH_DEPTH));
    let kernels = if std::env::var("PLUNGE_CHANNEL_KERNEL").is_ok() || std::env::var("PLUNGE_CHANNEL_H").is_ok() {
        vec![turbulent_kernel()]
    } else {
        vec![("quartic", 1.3, 3)]
    };
    let cases = kernels
        .into_iter()
        .map(|(kernel, hr, layers)| {
            let text = channel_case(
                &format!(
                    "{}\n{}\n[turbulence]\nmodel = \"constant\"\neddy_viscosity = {nu_t}\n[wall_functions]\nenabled = false",
                    channel_diffusion(),
                    extra_numerics()
                ),
                kernel,
                hr,
                layers,
                &exact,
            );
            (kernel, hr, text)
        })
        .collect();
    (nu_t, exact, cases)
}

/// Constant ν_T = (κ/6) u* h: the exact profile is the parabola u = (u*²/ν_T)(y − y²/2h),
/// no slip at the bed (wall functions off). 20 s of spin-up and 5 s of average (about 400 s
/// of wall on one thread); asserts the bed shear (2 %) and the parabola (3 %, 0.1 < y/h <
/// 0.8). Long: `cargo test --release --test suite validation_turbulence::channel_constant --
/// --ignored --nocapture`.
#[test]
#[ignore]
fn channel_constant_eddy_viscosity() {
    let (_, exact, cases) = constant_channel_cases();
    for (kernel, hr, text) in cases {
        let st = run_channel(&text, 20.0, 5.0);
        let tau0 = 1000.0 * 9.81 * CH_DEPTH * ch_slope();
        println!(
            "constant {kernel} h = {hr} dx: bed shear {:.4} Pa vs ρghS = {tau0:.4} ({:+.2} %), profile max error (0.1 < y/h < 0.8) {:.2} %, (0 < y/h < 1) {:.2} %",
            st.tau,
            100.0 * (st.tau / tau0 - 1.0),
            100.0 * profile_error(&st, &exact, 0.1, 0.8),
            100.0 * profile_error(&st, &exact, 0.0, 1.0)
        );
        print_profile(&st, &exact);
        assert!(
            (st.tau / tau0 - 1.0).abs() < 0.02,
            "constant {kernel} h = {hr} dx: bed shear {} Pa against ρghS = {tau0} Pa",
            st.tau
        );
        let parabola = profile_error(&st, &exact, 0.1, 0.8);
        assert!(
            parabola <= 0.03,
            "constant {kernel} h = {hr} dx: the profile is {:.2} % off the parabola for 0.1 < y/h < 0.8 (target 3 %)",
            100.0 * parabola
        );
    }
}

/// Mixing length κ y √(1 − y/h) with rough-wall functions: the log law
/// u/u* = (1/κ) ln(y/ξ) + 8.5 for 0.1 < y/h < 0.8, u* from the wall function against √(ghS).
/// 20 s of spin-up and 5 s of average by default (about 1 400 s of wall on one thread, the
/// other core busy); asserts the bed shear, the log law and u* ([`Asserted`]).
#[test]
#[ignore]
fn channel_mixing_length_log_law() {
    run_turbulent_channel(
        "mixing length",
        "model = \"mixing_length\"\nmixing_length = { kind = \"channel\" }",
        Asserted {
            bed_shear: true,
            log_law: true,
            k_first_layer: false,
        },
    );
}

/// k model (standard production, channel mixing length): k at the first fluid layer against
/// u*²(1 − y/h)/√C_μ, the log law and u*. 20 + 5 s by default (about 1 900 s of wall on one
/// thread, the other core busy); asserts the bed shear, the log law, u* and the first
/// layer's k ([`Asserted`]).
#[test]
#[ignore]
fn channel_k_model() {
    let us = u_star_exact();
    let k0 = 0.5 * us * us / 0.3;
    run_turbulent_channel(
        "k",
        &format!("model = \"k\"\nmixing_length = {{ kind = \"channel\" }}\ninitial_k = {k0}"),
        Asserted {
            bed_shear: true,
            log_law: true,
            k_first_layer: true,
        },
    );
}

/// A turbulent channel run from the log-law profile with the `[turbulence]` keys
/// `model_lines`, the kernel of [`turbulent_kernel`], 20 + 5 s by default: reported and
/// asserted by [`report_turbulent`].
fn run_turbulent_channel(name: &str, model_lines: &str, asserted: Asserted) {
    let us = u_star_exact();
    let exact = move |y: f64| us * ((y / CH_XI).ln() / KAPPA + 8.5);
    let (kernel, hr, layers) = turbulent_kernel();
    let lines = format!("{}\n{}", channel_diffusion(), turbulent_lines(model_lines));
    let text = channel_case(&lines, kernel, hr, layers, &exact);
    let st = run_channel(&text, 20.0, 5.0);
    report_turbulent(name, &st, &exact, asserted);
}

/// Which targets of a turbulent channel run are asserted: those the closure meets at the defaults
/// (S = 3e-3, quartic h = 1.5 dx, Fourtakas' density diffusion) after 20 + 5 s
/// (`channel_mixing_length`: bed shear +0.22 %, log law 1.54 %, u* +0.11 %). The wall function's u*
/// (5 %) always; the bed shear (2 %), the log law (3 %, 0.1 < y/h < 0.8) and the first layer's k
/// (15 %) where set.
#[derive(Clone, Copy)]
struct Asserted {
    bed_shear: bool,
    log_law: bool,
    k_first_layer: bool,
}

/// Prints the targets of a turbulent channel run and asserts those of `asserted`.
fn report_turbulent(name: &str, st: &ChannelStats, exact: &dyn Fn(f64) -> f64, asserted: Asserted) {
    let us = u_star_exact();
    let tau0 = 1000.0 * 9.81 * CH_DEPTH * ch_slope();
    let dx = CH_DEPTH / ch_layers() as f64;
    let y1 = 0.5 * dx;
    let k1 = us * us * (1.0 - y1 / CH_DEPTH) / 0.09f64.sqrt();
    println!(
        "{name}: bed shear {:.4} Pa vs ρghS = {tau0:.4} ({:+.2} %); u* (wall function) {:.5} vs √(ghS) = {us:.5} ({:+.2} %); \
         log-law max error (0.1 < y/h < 0.8) {:.2} %; k(first layer) {:.4e} vs u*²(1−y/h)/√Cμ = {k1:.4e} ({:+.1} %)",
        st.tau,
        100.0 * (st.tau / tau0 - 1.0),
        st.u_star,
        100.0 * (st.u_star / us - 1.0),
        100.0 * profile_error(st, exact, 0.1, 0.8),
        st.k[0],
        100.0 * (st.k[0] / k1 - 1.0)
    );
    print_profile(st, exact);
    assert!(
        !asserted.bed_shear || (st.tau / tau0 - 1.0).abs() < 0.02,
        "{name}: bed shear {} Pa against ρghS = {tau0} Pa",
        st.tau
    );
    let log_law = profile_error(st, exact, 0.1, 0.8);
    assert!(
        !asserted.log_law || log_law <= 0.03,
        "{name}: the profile is {:.2} % off the log law for 0.1 < y/h < 0.8 (target 3 %)",
        100.0 * log_law
    );
    assert!(
        !asserted.k_first_layer || (st.k[0] / k1 - 1.0).abs() < 0.15,
        "{name}: k of the first layer {} m²/s² against {k1} m²/s²",
        st.k[0]
    );
    assert!(
        (st.u_star / us - 1.0).abs() < 0.05,
        "{name}: u* {} m/s against √(ghS) = {us} m/s",
        st.u_star
    );
}

/// Diagnosis of a channel closure at t = 0+: the fluid set to the exact target profile (and
/// k to u*²(1 − y/h)/√C_μ for the k model), one evaluation. Prints per layer du/dt / (g S),
/// the shear stress τ(y) = Σ_{layers above y} m (g S − du/dt)/L against ρ g S (h − y), ν_T
/// against the exact ν_T, S against du/dy of the target, and returns the mean du/dt / (g S).
fn channel_balance(
    name: &str,
    text: &str,
    exact: &dyn Fn(f64) -> f64,
    nu_exact: &dyn Fn(f64) -> f64,
    k_exact: Option<&dyn Fn(f64) -> f64>,
) -> f64 {
    let mut sim = build(text);
    let dx = sim.params.dx;
    let len = sim.params.periodic[0].unwrap().1;
    let gs = sim.params.gravity[0];
    if let Some(kf) = k_exact {
        let p = &mut sim.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid {
                p.k[i] = kf(p.pos[1][i]) as plunge::particles::TurbReal;
            }
        }
    }
    sim.rebuild_neighbours();
    sim.evaluate();
    let p = &sim.particles;
    let n = ch_layers();
    let (mut acc, mut mass, mut nu, mut s, mut cnt) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0usize; n]);
    let (mut wall_u, mut wall_us) = (0.0, 0.0);
    let mut nw = 0;
    for i in 0..p.len() {
        if p.kind[i] == Kind::Edge {
            wall_u += p.vel[0][i];
            wall_us += sim.turb.u_star.get(p.id[i] as usize).copied().unwrap_or(0.0);
            nw += 1;
        }
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        let j = ((p.pos[1][i] / dx).floor() as usize).min(n - 1);
        acc[j] += p.mass[i] * p.acc[0][i];
        mass[j] += p.mass[i];
        nu[j] += p.nu_t[i] as f64;
        s[j] += p.strain[i] as f64;
        cnt[j] += 1;
    }
    let rho_ghs = 1000.0 * gs * CH_DEPTH;
    println!(
        "{name}: edge particles' u = {:.4} m/s, u* = {:.5} ({:.4} √(ghS))",
        wall_u / nw.max(1) as f64,
        wall_us / nw.max(1) as f64,
        wall_us / nw.max(1) as f64 / u_star_exact()
    );
    let mut tau_above = 0.0;
    let mut rows = Vec::new();
    for j in (0..n).rev() {
        tau_above += (mass[j] * gs - acc[j]) / len;
        rows.push(j);
        let y = (j as f64 + 0.5) * dx;
        let c = cnt[j] as f64;
        let dudy = (exact(y + 1e-6) - exact(y - 1e-6)) / 2e-6;
        println!(
            "  y/h = {:.3}: du/dt = {:+.3} gS, τ(y − dx/2) = {:.4} ρgS(h − y) , ν_T = {:.3e} ({:.3} exact), S = {:.3} du/dy",
            y / CH_DEPTH,
            acc[j] / mass[j] / gs,
            tau_above / (rho_ghs * (1.0 - j as f64 * dx / CH_DEPTH)),
            nu[j] / c,
            nu[j] / c / nu_exact(y),
            s[j] / c / dudy
        );
    }
    let mean = acc.iter().sum::<f64>() / mass.iter().sum::<f64>() / gs;
    println!(
        "{name}: mean du/dt = {mean:+.4} g S, bed shear {:.4} ρghS",
        tau_above / rho_ghs
    );
    mean
}

/// `cargo test --release --test suite validation_turbulence::channel_initial -- --ignored --nocapture`.
#[test]
#[ignore]
fn channel_initial_balance() {
    let us = u_star_exact();
    let (nu_t, parabola, cases) = constant_channel_cases();
    for (kernel, hr, text) in cases {
        channel_balance(
            &format!("constant {kernel} h = {hr} dx"),
            &text,
            &parabola,
            &|_| nu_t,
            None,
        );
    }
    let log = move |y: f64| us * ((y / CH_XI).ln() / KAPPA + 8.5);
    let nu_log = move |y: f64| KAPPA * us * y * (1.0 - y / CH_DEPTH);
    let text = channel_case(
        &turbulent_lines("model = \"mixing_length\"\nmixing_length = { kind = \"channel\" }"),
        "quartic",
        1.3,
        3,
        &log,
    );
    channel_balance("mixing length", &text, &log, &nu_log, None);
    let k_ex = move |y: f64| us * us * (1.0 - y / CH_DEPTH).max(0.0) / 0.09f64.sqrt();
    let text = channel_case(
        &turbulent_lines(&format!(
            "model = \"k\"\nmixing_length = {{ kind = \"channel\" }}\ninitial_k = {}",
            k_ex(0.0)
        )),
        "quartic",
        1.3,
        3,
        &log,
    );
    channel_balance("k", &text, &log, &nu_log, Some(&k_ex));
}

/// Wall functions: the bed takes from the fluid exactly the log law's shear ρ0 u*² per unit
/// of wall, spread over the edge particles' fluid neighbours (`wall_functions`, the
/// `wall_shear` of the edge particles). One evaluation of the rough channel at the exact log
/// profile: the momentum balance −Σ m (du/dt − g S)/L equals ρ0 ⟨u*²⟩ of the edge particles
/// to round-off (the fluid pairs cancel, the wall pressure is symmetric in x). The edge
/// particles' slip velocity in the viscous term (the scheme before) gave 0.32 ρghS here for
/// ρ0 u*² = 0.95 ρghS: the wall held the flow with a third of its law's stress.
#[test]
fn wall_function_shear_enters_the_fluid_as_rho_u_star_squared() {
    let us = u_star_exact();
    let log = move |y: f64| us * ((y / CH_XI).ln() / KAPPA + 8.5);
    let text = channel_case(
        "[turbulence]\nmodel = \"mixing_length\"\nmixing_length = { kind = \"channel\" }",
        "quartic",
        1.3,
        3,
        &log,
    );
    // Double precision: to round-off; the single-precision lanes: the fluid pairs cancel to
    // f32 round-off (2.8e-5 of the shear measured).
    for (prec, tol) in [(PairPrecision::Single, 1e-4), (PairPrecision::Double, 1e-9)] {
        let mut sim = build(&text);
        sim.pair_precision = prec;
        sim.rebuild_neighbours();
        sim.evaluate();
        let len = sim.params.periodic[0].unwrap().1;
        let gs = sim.params.gravity[0];
        let p = &sim.particles;
        let (mut force, mut us2, mut ne) = (0.0, 0.0, 0);
        for i in 0..p.len() {
            match p.kind[i] {
                Kind::Fluid => force += p.mass[i] * (gs - p.acc[0][i]),
                Kind::Edge => {
                    us2 += (sim.turb.u_star[p.id[i] as usize] as f64).powi(2);
                    ne += 1;
                }
                Kind::Dummy => {}
            }
        }
        let (tau, tau_law) = (force / len, 1000.0 * us2 / ne as f64);
        println!(
            "bed shear {tau:.6} Pa, ρ0 <u*²> = {tau_law:.6} Pa, ρghS = {:.6} Pa",
            1000.0 * gs * CH_DEPTH
        );
        assert!(
            tau_law > 0.9 * 1000.0 * gs * CH_DEPTH,
            "u* = {}",
            (us2 / ne as f64).sqrt()
        );
        assert!(
            (tau / tau_law - 1.0).abs() < tol,
            "{prec:?}: bed shear {tau} Pa vs ρ0 u*² = {tau_law} Pa"
        );
    }
}

/// `wall_functions.log_law_strain`, one evaluation of the rough channel:
/// - at the exact log profile, every fluid particle closer to the bed's wall line than M
///   (y < y_M = 1.5 dx) has the log law's S = u*/(κ y), u* of the edge particles (all equal:
///   a uniform periodic bed), y = z its height above the wall line (≥ δ = dx/10); the SPH S there
///   is below 0.8 of it (0.6 on the first row: the log profile's curvature over the support);
///   particles more than a support above the wall line keep their S bit for bit;
/// - for a linear shear u = γ z, where the wall particles' slip (the log law at δ) does not
///   continue the field, S = γ to round-off (of the single-precision S) at every particle with y ≥ y_M: the gradient is
///   the fluid's alone. Without the option the rows above M see the jump to the slip.
#[test]
fn log_law_strain_below_the_sampling_point() {
    let us = u_star_exact();
    let log = move |y: f64| us * ((y / CH_XI).ln() / KAPPA + 8.5);
    let lines = |law: bool| {
        format!(
            "[turbulence]\nmodel = \"mixing_length\"\nmixing_length = {{ kind = \"channel\" }}\n[wall_functions]\nlog_law_strain = {law}"
        )
    };
    let eval = |law: bool, u0: &dyn Fn(f64) -> f64| {
        let mut sim = build(&channel_case(&lines(law), "quartic", 1.3, 3, u0));
        sim.rebuild_neighbours();
        sim.evaluate();
        sim
    };
    let (on, off) = (eval(true, &log), eval(false, &log));
    let dx = on.params.dx;
    let (y_m, support) = (1.5 * dx, 2.5 * 1.3 * dx);
    let p = &on.particles;
    let edge_u_star: Vec<f64> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Edge)
        .map(|i| on.turb.u_star[p.id[i] as usize])
        .collect();
    let u_star = edge_u_star[0];
    assert!(u_star > 0.9 * us);
    assert!(edge_u_star.iter().all(|&u| (u / u_star - 1.0).abs() < 1e-12));
    let (mut near, mut far) = (0, 0);
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        let z = p.pos[1][i];
        let j = (0..off.particles.len())
            .find(|&j| off.particles.id[j] == p.id[i])
            .unwrap();
        // S is stored in single precision (2^-24 relative).
        let (s_on, s_off) = (p.strain[i] as f64, off.particles.strain[j] as f64);
        let want = u_star / (KAPPA * z.max(0.1 * dx));
        if z < y_m - 1e-9 * dx {
            assert!(
                (s_on / want - 1.0).abs() < f32::EPSILON as f64,
                "z = {z}: S = {s_on} vs u*/(κ y) = {want}"
            );
            assert!(s_off < 0.8 * want, "z = {z}: SPH S {s_off} vs {want}");
            near += 1;
        } else if z > support {
            assert_eq!(s_on, s_off, "z = {z}: S changed more than a support above the wall");
            far += 1;
        }
    }
    assert!(near >= 16 && far > near, "{near} near, {far} far");
    // A linear shear: the fluid's own gradient above M.
    let gamma = 5.0;
    let (on, off) = (eval(true, &|z| gamma * z), eval(false, &|z| gamma * z));
    let worst = |sim: &Simulation<2>| {
        let p = &sim.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid && p.pos[1][i] > y_m - 1e-9 * dx)
            .map(|i| (p.strain[i] as f64 / gamma - 1.0).abs())
            .fold(0.0f64, f64::max)
    };
    let (w_on, w_off) = (worst(&on), worst(&off));
    println!("linear shear above M: max |S/γ − 1| {w_on:.2e} (fluid gradient), {w_off:.3} (with the walls)");
    assert!(w_on < f32::EPSILON as f64, "S/γ − 1 up to {w_on}");
    assert!(w_off > 0.01, "the walls' slip should show without the option: {w_off}");
}

/// `wall_functions.sampling = "kernel"`: u* from the rough law fitted to the kernel-weighted
/// sample at M, `u* = Σ V_b w_Mb u_t,b / Σ V_b w_Mb u⁺(y_b)`. At the exact log profile of the
/// rough channel (each layer at its centre's log-law speed) it returns √(ghS) to round-off at
/// every edge particle, where the point law at y_M (the paper's) returns 0.9755 √(ghS): the
/// Shepard average of the concave log profile is below its value at y_M.
#[test]
fn kernel_sampling_reads_the_exact_u_star_from_a_log_profile() {
    let us = u_star_exact();
    let log = move |y: f64| us * ((y / CH_XI).ln() / KAPPA + 8.5);
    let eval = |sampling: &str| {
        let text = channel_case(
            &format!(
                "[turbulence]\nmodel = \"mixing_length\"\nmixing_length = {{ kind = \"channel\" }}\n[wall_functions]\nsampling = \"{sampling}\""
            ),
            "quartic",
            1.3,
            3,
            &log,
        );
        let mut sim = build(&text);
        sim.rebuild_neighbours();
        sim.evaluate();
        let p = &sim.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] != Kind::Fluid)
            .map(|i| sim.turb.u_star[p.id[i] as usize] / us)
            .collect::<Vec<f64>>()
    };
    let (kernel, point) = (eval("kernel"), eval("point"));
    assert!(kernel.len() > 30);
    for (&k, &p) in kernel.iter().zip(&point) {
        assert!((k - 1.0).abs() < 1e-12, "kernel sampling: u* = {k} √(ghS)");
        assert!((p - 0.9755).abs() < 5e-4, "point law: u* = {p} √(ghS)");
    }
}

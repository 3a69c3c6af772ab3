//! Quick validation cases (the long ones are commands in docs/validation.md).

use plunge::case;
use plunge::particles::Kind;
use plunge::probes;
use plunge::setup;
use std::path::Path;

fn build(text: &str) -> plunge::simulation::Simulation<2> {
    let c = case::parse(text, Path::new("test.toml")).expect("case parses");
    setup::build(&c).expect("case builds").0
}

/// Hydrostatic tank, water 0.5 m deep in a 1 m wide tank, dx = 0.02 m (25 particles deep),
/// the paper's quartic kernel at h = 1.5 dx, the plain continuity equation (no density
/// diffusion) and a constant eddy viscosity ν_T = 1e-3 m²/s. Bottom pressure within 1 % of
/// ρ g H = 4905 Pa (time-averaged over the last 1.5 s), no particle through a wall, surface
/// drift below 0.5 dx, and still water: max |u| after the start-up below 0.01 √(g d) and not
/// growing.
///
/// Regression: at h = 1.3 dx (the quartic kernel's former default) the near-wall fluid of this
/// tank is linearly unstable: a mode at the bottom corners grows with an e-folding time of
/// about 0.07 s from t ≈ 0.3 s and sets the whole tank in motion at 0.05–0.07 m/s, whatever
/// the time step (CFL 0.1 and 0.2 give the same history) or the integrator; h ≥ 1.5 dx is
/// stable (docs/validation.md §2). Measured at h = 1.5 dx: bottom pressure +0.91 %, late
/// max |u| 1e-4 m/s, surface 0.50001 m.
#[test]
fn hydrostatic_tank_and_still_water() {
    let text = r#"
[case]
name = "hydrostatic"
end_time = 4.5
[numerics]
dx = 0.02
h = 1.5
kernel = "quartic"
[turbulence]
model = "constant"
eddy_viscosity = 1e-3
[[fluid]]
box = { min = [0.0, 0.0], max = [1.0, 0.5] }
[[wall]]
polyline = [[0.0, 0.8], [0.0, 0.0], [1.0, 0.0], [1.0, 0.8]]
"#;
    let mut sim = build(text);
    let (g, d): (f64, f64) = (9.81, 0.5);
    let limit = 0.01 * (g * d).sqrt();
    let mut p_sum = 0.0;
    let mut n_sum = 0;
    let mut early_max: f64 = 0.0;
    let mut late_max: f64 = 0.0;
    let t_startup = 5.0 * (d / g).sqrt();
    while sim.time < 4.5 {
        let info = sim.advance().unwrap();
        if sim.time > t_startup && sim.time < 3.0 {
            early_max = early_max.max(info.max_speed);
        }
        if sim.time >= 3.0 {
            late_max = late_max.max(info.max_speed);
            p_sum += probes::pressure(&sim, [0.5, 0.0]);
            n_sum += 1;
        }
    }
    let p_mean = p_sum / n_sum as f64;
    let expect = 1000.0 * g * d;
    assert!(
        (p_mean - expect).abs() < 0.01 * expect,
        "bottom pressure {p_mean:.1} Pa vs {expect:.1} Pa"
    );
    let p = &sim.particles;
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            assert!(
                p.pos[0][i] > 0.0 && p.pos[0][i] < 1.0 && p.pos[1][i] > 0.0,
                "particle {} through a wall",
                p.id[i]
            );
        }
    }
    let eta = probes::elevation(&sim, 0.5);
    assert!((eta - d).abs() < 0.5 * 0.02, "surface at {eta} m, expected {d} m");
    assert!(
        early_max < limit && late_max < limit,
        "max |u| {early_max:.4} then {late_max:.4} m/s (limit {limit:.4})"
    );
    assert!(
        late_max <= 1.5 * early_max.max(0.1 * limit),
        "velocity grows: {early_max:.4} → {late_max:.4}"
    );
}

/// Martin & Moyce (1952) dam break, column a = 0.05715 m, height 2a, dx = a/20: the surge
/// front Z = x/a against T = t √(2g/a) within ±10 % of their table for T ≤ 3, and never
/// faster than Ritter's Z = 1 + 2T.
///
/// The experiment's time origin is uncertain by 0.1–0.2 in T (the gate; references.md §5b),
/// and SPH without a gate leads it. The comparison therefore fits the time offset ΔT ∈ [0, 0.2]
/// that minimises the largest relative error (a measured quantity, printed, bounded by the
/// published uncertainty — the test fails if more would be needed); the unshifted errors are
/// printed too and reported in docs/validation.md.
#[test]
fn dam_break_front_follows_martin_moyce() {
    let a: f64 = 0.05715;
    let text = format!(
        r#"
[case]
name = "mm"
end_time = 0.19
[numerics]
dx = {dx}
[turbulence]
model = "constant"
eddy_viscosity = 1e-6
[[fluid]]
box = {{ min = [0.0, 0.0], max = [{a}, {h}] }}
[[wall]]
polyline = [[0.0, {top}], [0.0, 0.0], [{len}, 0.0], [{len}, {top}]]
"#,
        dx = a / 20.0,
        h = 2.0 * a,
        top = 3.0 * a,
        len = 8.0 * a
    );
    let mut sim = build(&text);
    let t_mm = [
        0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98,
    ];
    let z_mm = [
        1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67,
    ];
    let scale = (2.0 * 9.81 / a).sqrt();
    let mut series: Vec<(f64, f64)> = Vec::new();
    while sim.time * scale < 3.3 {
        sim.advance().unwrap();
        let t_star = sim.time * scale;
        let z = probes::front(&sim) / a;
        assert!(
            z <= 1.0 + 2.0 * t_star,
            "faster than Ritter at T = {t_star:.2}: Z = {z:.3}"
        );
        series.push((t_star, z));
    }
    let z_at = |t: f64| -> f64 {
        let i = series.partition_point(|p| p.0 < t).clamp(1, series.len() - 1);
        let (p0, p1) = (series[i - 1], series[i]);
        p0.1 + (p1.1 - p0.1) * (t - p0.0) / (p1.0 - p0.0)
    };
    let worst = |shift: f64| -> f64 {
        t_mm.iter()
            .zip(z_mm)
            .map(|(&t, z)| ((z_at(t + shift) - z) / z).abs())
            .fold(0.0, f64::max)
    };
    let unshifted: Vec<String> = t_mm
        .iter()
        .zip(z_mm)
        .map(|(&t, z)| format!("{t}:{:+.1}%", 100.0 * (z_at(t) - z) / z))
        .collect();
    println!("unshifted errors: {}", unshifted.join(" "));
    let (shift, err) = (0..=40)
        .map(|k| -0.005 * k as f64)
        .map(|s| (s, worst(s)))
        .fold((0.0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
    println!(
        "SPH leads the experiment by ΔT = {:.3}; largest error then {:.1} %",
        -shift,
        100.0 * err
    );
    assert!(
        err <= 0.10,
        "no offset within the experiment's uncertainty brings Z within 10 %: best ΔT = {shift}, error {err}"
    );
}

/// Regression: the pressure probe at a wetted corner read dry. In the dam break at
/// dx = 0.02 m the wall probe at (1.6, 0.02) m, in the bottom corner, read 0 in 35 % of the
/// samples after the impact (1 cm higher or further in: never), because the walls fill most of
/// the kernel there and the fluid keeps a gap from their particles, so the fluid kernel sum fell
/// below the fixed dry threshold 0.1. The threshold now applies to the part of the kernel the
/// walls leave free. Here a tank at rest has its water moved 1 dx away from the right wall
/// (the gap of the dam break's corner): the corner probe must read the hydrostatic pressure,
/// while a point in the air above the water next to the wall still reads dry.
#[test]
fn corner_pressure_probe_is_not_dry() {
    let dx = 0.02;
    let mut sim = build(
        r#"
[case]
name = "corner"
end_time = 1.0
[numerics]
dx = 0.02
h = 1.3
[turbulence]
model = "none"
[[fluid]]
box = { min = [0.0, 0.0], max = [0.6, 0.3] }
[[wall]]
polyline = [[0.0, 0.6], [0.0, 0.0], [0.6, 0.0], [0.6, 0.6]]
"#,
    );
    sim.advance().expect("one step at rest"); // fills the particle pressures
    let n = sim.particles.len();
    for i in 0..n {
        if sim.particles.kind[i] == Kind::Fluid {
            sim.particles.pos[0][i] -= dx;
        }
    }
    sim.grid.rebuild(&mut sim.particles);
    let corner = [0.6, dx];
    let fraction = probes::fluid_fraction(&sim, corner);
    let p = probes::pressure(&sim, corner);
    let expect = 1000.0 * 9.81 * (0.3 - dx);
    let air = probes::pressure(&sim, [0.6, 0.3 + 2.0 * dx]);
    println!("corner: fluid kernel sum {fraction:.4}, p = {p:.1} Pa (hydrostatic {expect:.1}); air: {air}");
    assert!(fraction < 0.1, "the set-up should be dry by the old rule: {fraction}");
    assert!((p - expect).abs() < 0.05 * expect, "corner probe {p} Pa vs {expect} Pa");
    assert_eq!(air, 0.0, "a point in the air next to the wall must read dry");
}

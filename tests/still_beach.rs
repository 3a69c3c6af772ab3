//! Regression: still water over a 1:15 beach must stay still. With the square lattice cut at
//! the slope (the terrain-following columns of src/geometry.rs disabled), every place where a
//! lattice row ends against the slope drives a plume, and the water over the paper's beach
//! moves at 0.4 m/s within a second (docs/validation.md, case `still_beach`).

use plunge::particles::Kind;
use std::path::Path;

/// The small beach with the paper's scheme and `numerics.artificial_viscosity = alpha`, run
/// to `t_end`: the largest fluid speed over the last second (m/s).
fn small_beach_last_second(alpha: f64, t_end: f64) -> f64 {
    let text = SMALL_BEACH
        .replace("end_time = 0.6", &format!("end_time = {t_end}"))
        .replace(
            "dx = 0.05",
            &format!("dx = 0.05\nscheme = \"paper\"\nartificial_viscosity = {alpha}"),
        );
    let c = plunge::case::parse(&text, Path::new("small_beach.toml")).unwrap();
    let mut sim = plunge::setup::build(&c).unwrap().0;
    let mut worst = 0.0f64;
    while sim.time < t_end {
        sim.advance().unwrap();
        if sim.time < t_end - 1.0 {
            continue;
        }
        let p = &sim.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid {
                worst = worst.max(p.vel[0][i].hypot(p.vel[1][i]));
            }
        }
    }
    worst
}

/// Regression: the paper's scheme leaves the particle noise of still water undamped (ν_T =
/// 1e-4 m²/s), and its free surface goes unstable after ≈ 10 s (over the paper's beach:
/// 1.8 m/s by 30 s). Monaghan's artificial viscosity, α = 0.01, damps it. Measured on this
/// small beach:
/// over 3–4 s, 0.0024 m/s with α = 0.01 and 0.0261 m/s without; by 20 s 0.0003 and 0.17 m/s.
/// (The robust scheme, the default, without α: 0.0201 m/s over 3–4 s.)
#[test]
fn still_beach_noise_is_damped_by_the_artificial_viscosity() {
    crate::on_one_thread(|| {
        let limit = 0.01 * (9.81f64 * 0.3).sqrt();
        let with = small_beach_last_second(0.01, 4.0);
        let without = small_beach_last_second(0.0, 4.0);
        println!(
            "largest fluid speed over 3–4 s: {with:.4} m/s with α = 0.01, {without:.4} without (limit {limit:.4})"
        );
        assert!(with < 0.35 * limit, "with α = 0.01 the still water moves at {with} m/s");
        assert!(
            without > 0.8 * limit,
            "without α: {without} m/s (the undamped noise, 0.026, expected)"
        );
    })
}

const SMALL_BEACH: &str = r#"
[case]
name = "small_beach"
end_time = 0.6
output_every = 0
probe_every = 0.1
checkpoint_every = 0
[numerics]
dx = 0.05
[turbulence]
model = "constant"
eddy_viscosity = 1e-4
[[fluid]]
polygon = [[0.0, 0.0], [1.0, 0.0], [5.5, 0.3], [0.0, 0.3]]
[[wall]]
polyline = [[0.0, 0.6], [0.0, 0.0], [1.0, 0.0], [7.0, 0.4]]
"#;

#[test]
fn still_water_over_a_gentle_slope_has_no_lattice_step_fountains() {
    crate::on_one_thread(|| {
        let c = plunge::case::parse(SMALL_BEACH, Path::new("small_beach.toml")).unwrap();
        let mut sim = plunge::setup::build(&c).unwrap().0;
        let mut worst = 0.0f64;
        while sim.time < 0.6 {
            sim.advance().unwrap();
            let p = &sim.particles;
            for i in 0..p.len() {
                if p.kind[i] == Kind::Fluid {
                    worst = worst.max(p.vel[0][i].hypot(p.vel[1][i]));
                }
            }
        }
        // Measured over the first 0.6 s, start-up included: 0.030 m/s with the terrain-following
        // columns, 0.339 m/s with the old lattice fill (the same test with the columns disabled).
        // The still-water criterion 0.01 √(g d) = 0.017 m/s (d = 0.3 m) applies after the
        // start-up and over 30 s: docs/validation.md, case `still_beach`.
        println!("largest fluid speed over 0.6 s: {worst:.4} m/s");
        assert!(worst < 0.05, "still water over the slope moves at {worst} m/s");
    })
}

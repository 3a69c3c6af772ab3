//! Regression: still water over a 1:15 beach must stay still. With the square lattice cut at
//! the slope (before the terrain-following columns of src/geometry.rs), every place where a
//! lattice row ended against the slope drove a plume, and the water over the paper's beach
//! moved at 0.4 m/s within a second (docs/validation.md, "Still water over the 1:15 beach").

use plunge::particles::Kind;
use std::path::Path;

#[test]
fn still_water_over_a_gentle_slope_has_no_lattice_step_fountains() {
    let text = r#"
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
    let c = plunge::case::parse(text, Path::new("small_beach.toml")).unwrap();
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
    // The issue's still-water criterion 0.01 √(g d) = 0.017 m/s (d = 0.3 m) applies after the
    // start-up and over 30 s: the long runs of docs/validation.md.
    println!("largest fluid speed over 0.6 s: {worst:.4} m/s");
    assert!(worst < 0.05, "still water over the slope moves at {worst} m/s");
}

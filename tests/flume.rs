//! The wave flume: moving walls (Goring's piston through its particles, a piston pushing a
//! still tank without leaks), the beach geometry and the flume probes.

use plunge::case;
use plunge::particles::Kind;
use plunge::physics::motion::WallMotion;
use plunge::piston_record::{wall_state, PistonRecord};
use plunge::probes;
use plunge::setup;
use std::path::Path;

fn build(text: &str) -> (plunge::simulation::Simulation<2>, setup::SetupReport) {
    let c = case::parse(text, Path::new("test.toml")).expect("case parses");
    setup::build(&c).expect("case builds")
}

fn paper_case(dx: f64) -> (plunge::simulation::Simulation<2>, setup::SetupReport) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/cases/issa_violeau_2008.toml")).unwrap();
    let text = case::apply_override(&text, &format!("numerics.dx={dx}")).unwrap();
    build(&text)
}

/// Goring's law for H = 0.2 m, d = 0.5 m, read back from the piston's particles: the table of
/// references.md section 7 (travel from X(−∞), t from mid-stroke), the stroke and the peak
/// speed; the motion is rigid and the other wall stays put.
#[test]
fn goring_piston_through_the_wall_particles() {
    let (mut sim, _) = paper_case(0.05);
    let WallMotion::Solitary(law) = sim.motions[0].clone() else {
        panic!("wall 0 is the solitary piston")
    };
    assert!((law.stroke() - 0.7303).abs() < 5e-5, "stroke {}", law.stroke());
    let t_mid = law.mid_stroke_time();
    let skipped = law.tolerance() * law.stroke(); // X(τ₀) − X(−∞)
    let table = [
        (-1.0, 0.0051, 0.0289),
        (-0.5, 0.0711, 0.3231),
        (-0.25, 0.1893, 0.6159),
        (0.0, 0.3651, 0.7487),
        (0.25, 0.5410, 0.6159),
        (0.5, 0.6592, 0.3231),
        (1.0, 0.7252, 0.0289),
    ];
    for (tau, travel, speed) in table {
        sim.move_walls(t_mid + tau);
        let s = wall_state(&sim, 0).unwrap();
        assert!(s.spread < 1e-12, "piston not rigid: spread {} m", s.spread);
        assert!(
            (s.x + skipped - travel).abs() < 6e-5,
            "τ = {tau}: travel {} m, table {travel} m",
            s.x + skipped
        );
        assert!(
            (s.u - speed).abs() < 6e-5,
            "τ = {tau}: speed {} m/s, table {speed}",
            s.u
        );
        let b = wall_state(&sim, 1).unwrap();
        assert!(b.x.abs() < 1e-12 && b.u == 0.0 && b.spread < 1e-12, "the bottom moved");
    }
    sim.move_walls(t_mid);
    assert!((wall_state(&sim, 0).unwrap().u - 0.7487).abs() < 5e-5);
    sim.move_walls(t_mid + 40.0);
    let end = wall_state(&sim, 0).unwrap().x;
    assert!((end + skipped - 0.7303).abs() < 5e-5, "full stroke {end}");
    let rec = PistonRecord::new(&sim);
    assert_eq!(rec.header(), vec!["t", "wall0.x", "wall0.u"]);
}

/// A piston (Goring, H = 0.06 m on d = 0.2 m, stroke 0.253 m) pushes the water of a 1.2 m
/// tank whose bottom extends 0.2 m behind the piston, the piston reaching 5 dx below the
/// bottom line: no fluid particle gets through a wall (every one stays in front of the moving
/// piston's edge layer, dx/2 behind its wall line, above the bottom's and inside the far
/// wall's), and the fluid's volume is conserved within 1 %.
/// (With the piston ending on the bottom line, a corner particle creeps under it: it was
/// 0.0099 m = dx/2 behind the piston line, at the piston's edge layer, after 2.5 s.)
/// Measured closest approach to the piston's wall line, at mid-stroke: +0.0037 m at h = 1.3 dx,
/// −0.0033 m (0.17 dx past the line, 0.33 dx in front of the edge layer) at the default
/// h = 1.5 dx: wall particles whose density follows continuity let a fast-approached particle
/// touch the wall line; the edge layer is what must not be crossed.
#[test]
fn piston_pushing_a_still_tank_loses_no_particle() {
    crate::on_one_thread(|| {
        let text = r#"
[case]
name = "piston_tank"
end_time = 2.5
[numerics]
dx = 0.02
cfl = 0.2
[turbulence]
model = "constant"
eddy_viscosity = 1e-4
[[fluid]]
box = { min = [0.0, 0.0], max = [1.2, 0.2] }
[[wall]]
polyline = [[0.0, -0.1], [0.0, 0.4]]
motion = { kind = "solitary_piston", height = 0.06, depth = 0.2 }
[[wall]]
polyline = [[-0.2, 0.0], [1.2, 0.0], [1.2, 0.4]]
"#;
        let (mut sim, rep) = build(text);
        assert_eq!(rep.fluid, 60 * 10);
        let v0 = sim.fluid_volume();
        let stroke = match &sim.motions[0] {
            WallMotion::Solitary(m) => m.stroke(),
            _ => unreachable!(),
        };
        let mut max_travel: f64 = 0.0;
        let (mut gap_x, mut gap_z) = (f64::INFINITY, f64::INFINITY);
        while sim.time < 2.5 {
            sim.advance().expect("stable");
            let face = wall_state(&sim, 0).unwrap().x; // the piston's wall line is at x = X(t)
            max_travel = max_travel.max(face);
            let p = &sim.particles;
            let n_fluid = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).count();
            assert_eq!(n_fluid, 600);
            for i in 0..p.len() {
                if p.kind[i] != Kind::Fluid {
                    continue;
                }
                let (x, z) = (p.pos[0][i], p.pos[1][i]);
                gap_x = gap_x.min(x - face);
                gap_z = gap_z.min(z);
                let edge = 0.5 * 0.02; // the edge layer, dx/2 behind each wall line
                assert!(
                    x > face - edge && x < 1.2 + edge && z > -edge,
                    "t = {:.3} s: fluid particle {} at ({x:.4}, {z:.4}) through the piston (line {face:.4}) or a wall",
                    sim.time,
                    p.id[i]
                );
            }
        }
        println!("closest approach: {gap_x:.5} m to the piston line, {gap_z:.5} m to the bottom line");
        assert!(
            max_travel > 0.95 * stroke,
            "the piston travelled {max_travel} of {stroke} m"
        );
        let dv = (sim.fluid_volume() - v0) / v0;
        assert!(dv.abs() < 0.01, "volume change {dv}");
    })
}

/// A piston written from the bed up, `polyline = [[0, 0], [0, 0.25]]`, over a bed that starts
/// behind it: setup extends the piston through the bed by the kernel support (rounded up to a
/// whole dx), `plunge check`'s report names the join, and the piston's particles reach below
/// the corner as deep as the kernel sees from it. Without the extension the fluid particle in
/// the corner had no piston particle below it and was squeezed through the bed (+10 % density
/// at z = −0.6 mm, t = 0.67 s, at dx = 5 mm).
#[test]
fn piston_standing_on_the_bed_is_extended_through_it() {
    crate::on_one_thread(|| {
        let text = r#"
[case]
name = "piston_on_bed"
end_time = 0.75
[numerics]
dx = 0.005
h = 1.3
[turbulence]
model = "constant"
eddy_viscosity = 1e-6
[[fluid]]
box = { min = [0.0, 0.0], max = [0.3, 0.1] }
[[wall]]
polyline = [[0.0, 0.0], [0.0, 0.25]]
motion = { kind = "solitary_piston", height = 0.03, depth = 0.1 }
[[wall]]
polyline = [[-0.03, 0.0], [0.3, 0.0], [0.3, 0.25]]
"#;
        let (mut sim, rep) = build(text);
        let dx = 0.005;
        let support = sim.params.support();
        assert_eq!(rep.wall_joins.len(), 1, "one join: {:?}", rep.wall_joins);
        let j = &rep.wall_joins[0];
        assert_eq!((j.moving, j.fixed, j.at), (0, 1, [0.0, 0.0]));
        assert!(
            j.length >= support && j.length < support + dx,
            "extension {} m, support {support} m",
            j.length
        );
        assert!(j.to_string().contains("wall[0] (moving) ends on wall[1]"), "{j}");
        // The fixed bed keeps its particles; the piston's edge layer reaches below the corner.
        let p = &sim.particles;
        let piston_low = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Edge && sim.walls.wall[p.id[i] as usize] == 0)
            .map(|i| p.pos[1][i])
            .fold(f64::INFINITY, f64::min);
        assert!(
            piston_low < 0.5 * dx - support,
            "the piston's lowest edge particle is at z = {piston_low} m"
        );
        // Through the corner (most of the stroke is done by 0.75 s): no fluid particle is pushed
        // below the bed.
        let mut lowest = f64::INFINITY;
        while sim.time < 0.75 {
            sim.advance().expect("the corner stays stable");
            let p = &sim.particles;
            for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
                lowest = lowest.min(p.pos[1][i]);
            }
            assert!(
                lowest > 0.0,
                "t = {:.3} s: a fluid particle at z = {lowest} m, below the bed",
                sim.time
            );
        }
        println!("lowest fluid particle over the stroke: z = {lowest:.5} m");
    })
}

/// The beach of the paper's case at dx = 0.05 m: the fluid follows the 1:15 slope, no fluid
/// particle lies closer than dx/2 to the beach line or below it, the wall layers lie along the
/// slope's normal (no staircase), and the particle count is the polygon's area over dx².
#[test]
fn beach_geometry_of_the_paper_case() {
    let dx = 0.05;
    let (sim, rep) = paper_case(dx);
    // The polygon's area: over the beach the terrain-following columns run from the slope to
    // the surface (regression: the lattice alone, cut at dx/2 from the line, left a strip
    // dx/2 wide empty along the slope on average).
    let area = 0.5 * 5.0 + 0.5 * 0.5 * 7.5;
    let expect = area / (dx * dx);
    assert!(
        (rep.fluid as f64 - expect).abs() < 0.01 * expect,
        "{} fluid particles, expected {expect}",
        rep.fluid
    );
    let volume: f64 = (0..sim.particles.len())
        .filter(|&i| sim.particles.kind[i] == Kind::Fluid)
        .map(|i| sim.particles.mass[i] / 1000.0)
        .sum();
    println!("fluid volume {volume} m² (mass / ρ0), polygon {area} m²");
    // Less the tip of the wedge where the water is thinner than dx (x > 11.75 m at dx = 0.05:
    // no lattice point is dx/2 clear of both the slope and the surface), ½ · 0.75 · dx m².
    let tip = 0.5 * 0.75 * dx;
    assert!(
        (volume / (area - tip) - 1.0).abs() < 1e-3,
        "fluid volume {volume} vs {area} − {tip}"
    );
    let (sa, ca) = ((1.0f64 / 15.0).atan().sin(), (1.0f64 / 15.0).atan().cos());
    let p = &sim.particles;
    for i in 0..p.len() {
        let (x, z) = (p.pos[0][i], p.pos[1][i]);
        // signed distance above the beach line z = (x − 5)/15
        let d = (z - (x - 5.0) / 15.0) * ca;
        if p.kind[i] == Kind::Fluid && x > 5.0 {
            // At least half its own cell height Δz = m / (ρ0 dx) above the slope (the bottom
            // particle of a terrain-following column is exactly there), and Δz near dx.
            let height = p.mass[i] / (1000.0 * dx);
            assert!(
                z - (x - 5.0) / 15.0 >= 0.5 * height - 1e-9 && height > 0.5 * dx && height < 1.5 * dx,
                "fluid at ({x}, {z}) is {d} m from the beach, cell height {height}"
            );
        }
        if p.kind[i] != Kind::Fluid && x > 5.0 + 4.0 * dx && sim.walls.wall[p.id[i] as usize] == 1 {
            let layer = (-d / dx - 0.5).round();
            assert!(
                (d + (layer + 0.5) * dx).abs() < 1e-9,
                "beach particle at ({x}, {z}): {d} m from the line, not on a layer"
            );
        }
    }
    let _ = sa;
    // Still water: gauges on the flat part and on the beach read the still-water level.
    let mut sim = sim;
    sim.rebuild_neighbours();
    sim.evaluate();
    for x in [2.5, 8.0, 11.0] {
        let eta = probes::elevation(&sim, x);
        assert!((eta - 0.5).abs() < 0.25 * dx, "η({x}) = {eta}");
    }
    let r = probes::runup(&sim);
    assert!((r - 0.5).abs() < 1.5 * dx, "runup of still water {r}");
}

/// A short run of a piston tank writes `piston.csv` (read back from the particles, equal to
/// the motion law), the pictures at the listed times and the gauge figure.
#[test]
fn a_flume_run_writes_piston_record_pictures_and_profiles() {
    crate::on_one_thread(|| {
        let text = r#"
[case]
name = "flume_outputs"
end_time = 0.3
output_every = 0
probe_every = 0.05
pictures = { times = [0.0, 0.2], field = "velocity" }
[numerics]
dx = 0.05
cfl = 0.2
[turbulence]
model = "constant"
eddy_viscosity = 1e-4
[[fluid]]
box = { min = [0.0, 0.0], max = [2.0, 0.3] }
[[wall]]
polyline = [[0.0, -0.25], [0.0, 0.6]]
motion = { kind = "sine", amplitude = 0.05, period = 1.0 }
[[wall]]
polyline = [[-0.5, 0.0], [2.0, 0.0], [2.0, 0.6]]
[[probe]]
name = "eta_mid"
kind = "elevation"
x = 1.0
[[probe]]
name = "runup"
kind = "runup"
[[probe]]
name = "crest"
kind = "crest"
[[probe]]
name = "surface"
kind = "profile"
times = [0.1]
"#;
        let c = case::parse(text, Path::new("test.toml")).unwrap();
        let out = std::env::temp_dir().join(format!("plunge_flume_outputs_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        plunge::run::run(&c, Path::new("test.toml"), &out, &mut plunge::run::Silent).expect("run completes");
        let piston = std::fs::read_to_string(out.join("piston.csv")).unwrap();
        let mut lines = piston.lines();
        assert_eq!(lines.next(), Some("t,wall0.x,wall0.u"));
        let law = match setup::wall_motion(&c.walls[0].motion, 9.81, "wall[0]").unwrap() {
            m @ WallMotion::Sine(_) => m,
            _ => unreachable!(),
        };
        let mut rows = 0;
        for l in lines {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            assert!((v[1] - law.displacement(v[0])).abs() < 1e-12, "x at t = {}", v[0]);
            assert!((v[2] - law.velocity(v[0])).abs() < 1e-12, "u at t = {}", v[0]);
            rows += 1;
        }
        assert!(rows >= 6, "{rows} rows");
        for f in [
            "pictures/velocity_0.0000.png",
            "pictures/velocity_0.2000.png",
            "pictures/probes.png",
        ] {
            let bytes = std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
            assert_eq!(&bytes[1..4], b"PNG", "{f}");
        }
        let prof = std::fs::read_to_string(out.join("profiles/surface_0.1000.csv")).unwrap();
        assert!(prof.starts_with("x,z\n") && prof.lines().count() > 30);
        let probes_csv = std::fs::read_to_string(out.join("probes.csv")).unwrap();
        assert!(probes_csv.starts_with("t,eta_mid,runup,crest.x,crest.z\n"));
        let _ = std::fs::remove_dir_all(&out);
    })
}

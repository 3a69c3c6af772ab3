//! The neighbour list kept between steps (`Simulation::advance`, `CellGrid::excess`): it is
//! rebuilt only when a particle could leave its cell by more than half the margin, so a kept
//! list must still hold every pair within the kernel support, in walled and periodic
//! domains, and the results must equal those of a list rebuilt at every step to round-off.

use plunge::case;
use plunge::particles::Kind;
use plunge::setup;
use plunge::simulation::Simulation;
use std::path::Path;

fn build(text: &str) -> Simulation<2> {
    let c = case::parse(text, Path::new("test.toml")).expect("case parses");
    setup::build(&c).expect("case builds").0
}

/// A dam break in a closed tank (the golden case of `clean_pressure`, adaptive step).
const DAM_BREAK: &str = r#"
[case]
name = "reuse"
end_time = 1.0
[physics]
sound_speed = 25.0
[numerics]
dx = 0.025
h = 1.3
kernel = "quartic"
[[fluid]]
box = { min = [0.0, 0.0], max = [0.3, 0.6] }
[[wall]]
polyline = [[0.0, 0.9], [0.0, 0.0], [0.8, 0.0], [0.8, 0.9]]
"#;

/// Two layers of fluid sliding past each other at ±1.5 m/s (and rising at 0.5 m/s) through a
/// box periodic in x and z, no walls, no gravity: the particles cross the periodic
/// boundaries, where a kept list must find its neighbours through stale cells, and the shear
/// changes who is whose neighbour (a uniform translation would not: it keeps every cell
/// pair adjacent).
const PERIODIC: &str = r#"
[case]
name = "stream"
end_time = 1.0
[domain]
periodic_x = [0.0, 0.4]
periodic_z = [0.0, 0.3]
[physics]
gravity = [0.0, 0.0]
sound_speed = 20.0
[numerics]
dx = 0.02
h = 1.3
kernel = "wendland2"
shifting = { kind = "delta_plus" }
[[fluid]]
box = { min = [0.0, 0.0], max = [0.4, 0.16] }
velocity = [1.5, 0.5]
[[fluid]]
box = { min = [0.0, 0.16], max = [0.4, 0.3] }
velocity = [-1.5, 0.5]
"#;

/// Every particle's neighbours through the grid against a brute-force search over all
/// particles (the same minimum-image separation, `r² < support²`): equal sets.
fn assert_complete(sim: &Simulation<2>, when: &str) {
    let p = &sim.particles;
    let s2 = sim.params.support().powi(2);
    let n = p.len();
    for a in 0..n {
        let xa = [p.pos[0][a], p.pos[1][a]];
        let mut found = Vec::new();
        sim.grid
            .for_each_neighbour(&p.pos, xa, p.cell[a] as usize, s2, |b, _, _| found.push(b));
        found.sort_unstable();
        let mut brute: Vec<usize> = (0..n)
            .filter(|&b| {
                let r = sim.grid.relative(xa, [p.pos[0][b], p.pos[1][b]]);
                r[0] * r[0] + r[1] * r[1] < s2
            })
            .collect();
        brute.sort_unstable();
        assert_eq!(
            found, brute,
            "{when}: particle {a} ({:?}) at ({:.4}, {:.4}): the kept list lost or invented neighbours",
            p.kind[a], xa[0], xa[1]
        );
    }
}

/// The kept list is complete after every step (dam break: walls, free surface, splash) and
/// is in fact kept: fewer rebuilds than steps.
#[test]
fn kept_list_finds_every_pair_in_the_dam_break() {
    crate::on_one_thread(|| {
        let mut sim = build(DAM_BREAK);
        let steps = 400;
        for s in 0..steps {
            sim.advance().unwrap();
            assert_complete(&sim, &format!("dam break step {s}"));
        }
        let (rebuilds, repairs) = sim.rebuild_count;
        println!("dam break: {rebuilds} rebuilds ({repairs} after a step) in {steps} steps");
        assert!(
            rebuilds < steps as u64 / 2,
            "{rebuilds} rebuilds in {steps} steps: the list is not kept"
        );
        assert!(
            rebuilds > 1,
            "{rebuilds} rebuilds: the particles moved, the list must be renewed"
        );
    })
}

/// The same across periodic boundaries in both directions, with δ⁺ shifting (which moves
/// the particles after the integration, on the kept list).
#[test]
fn kept_list_finds_every_pair_across_periodic_boundaries() {
    crate::on_one_thread(|| {
        let mut sim = build(PERIODIC);
        let steps = 300;
        let x0: Vec<f64> = {
            let mut v: Vec<(u32, f64)> = (0..sim.particles.len())
                .map(|i| (sim.particles.id[i], sim.particles.pos[0][i]))
                .collect();
            v.sort_by_key(|e| e.0);
            v.into_iter().map(|e| e.1).collect()
        };
        for s in 0..steps {
            sim.advance().unwrap();
            assert_complete(&sim, &format!("periodic step {s}"));
        }
        // The layers crossed the boundary: some particles wrapped (x jumped by over half the
        // period, 0.4 m, from where it began).
        let p = &sim.particles;
        let wrapped = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid && (p.pos[0][i] - x0[p.id[i] as usize]).abs() > 0.2)
            .count();
        assert!(
            wrapped > 10,
            "{wrapped} particles wrapped: the test must cross the boundary"
        );
        let (rebuilds, _) = sim.rebuild_count;
        assert!(rebuilds < steps as u64 / 2, "{rebuilds} rebuilds in {steps} steps");
    })
}

/// Positions, velocities and densities by particle id.
fn state(sim: &Simulation<2>) -> Vec<[f64; 5]> {
    let p = &sim.particles;
    let mut v: Vec<(u32, [f64; 5])> = (0..p.len())
        .map(|i| {
            (
                p.id[i],
                [
                    p.pos[0][i],
                    p.pos[1][i],
                    p.vel[0][i] as f64,
                    p.vel[1][i] as f64,
                    p.rho[i] as f64,
                ],
            )
        })
        .collect();
    v.sort_by_key(|e| e.0);
    v.into_iter().map(|e| e.1).collect()
}

/// Keeping the list changes only the order of the neighbour sums: after 300 steps of the
/// dam break the state equals that of a list rebuilt at every step
/// (`numerics.rebuild_every_step = true`) to f64 round-off, pairs in double precision
/// (measured: 1.4e-16 m, 1.2e-14 m/s, 2.7e-12 kg/m³; bounds 1e-12 m, 1e-10 m/s, 1e-9 kg/m³,
/// i.e. 1e-12 of the density, where one pair lost for one step gives ~1e-6), and the key is
/// read.
#[test]
fn kept_list_gives_the_every_step_results_to_round_off() {
    let run = |text: &str| {
        let mut sim = build(text);
        for _ in 0..300 {
            sim.advance().unwrap();
        }
        sim
    };
    // Double-precision pairs, so that round-off means f64's.
    let double = DAM_BREAK.replace(
        "kernel = \"quartic\"",
        "kernel = \"quartic\"\npair_precision = \"double\"",
    );
    let kept = run(&double);
    let every = run(&double.replace(
        "kernel = \"quartic\"",
        "kernel = \"quartic\"\nrebuild_every_step = true",
    ));
    assert!(every.rebuild_every_step && !kept.rebuild_every_step);
    assert_eq!(every.rebuild_count.0, 300, "every step rebuilds");
    assert!(kept.rebuild_count.0 < 150);
    let (a, b) = (state(&kept), state(&every));
    let mut worst = [0.0f64; 3];
    for (x, y) in a.iter().zip(&b) {
        worst[0] = worst[0].max((x[0] - y[0]).abs().max((x[1] - y[1]).abs()));
        worst[1] = worst[1].max((x[2] - y[2]).abs().max((x[3] - y[3]).abs()));
        worst[2] = worst[2].max((x[4] - y[4]).abs());
    }
    println!(
        "kept vs every step after 300 steps: |Δx| {:.2e} m, |Δu| {:.2e} m/s, |Δρ| {:.2e} kg/m³",
        worst[0], worst[1], worst[2]
    );
    assert!(worst[0] < 1e-12 && worst[1] < 1e-10 && worst[2] < 1e-9, "{worst:?}");
    // Not trivially equal: the order of the sums did change.
    assert!(
        worst.iter().any(|&w| w > 0.0),
        "bit-identical: was the list kept at all?"
    );
}

/// The list rebuilt after a step (`repair_neighbours`): an acceleration that the start-of-step
/// bound did not foresee (the gravity raised to 7 280 m/s² between two steps) carries the
/// particles, already displaced by 0.3 of the margin within their cells, past half the margin
/// in one step. The list is then rebuilt before the probes use it, and is complete again.
#[test]
fn list_is_rebuilt_after_a_step_that_outran_the_bound() {
    let text = r#"
[case]
name = "jolt"
end_time = 1.0
[physics]
gravity = [0.0, 0.0]
sound_speed = 20.0
[numerics]
dx = 0.02
h = 1.3
kernel = "wendland2"
integrator = "euler"
time_step = 5e-4
[[fluid]]
box = { min = [0.0, 0.0], max = [0.4, 0.3] }
"#;
    let mut sim = build(text);
    sim.advance().unwrap();
    assert_eq!(sim.rebuild_count, (1, 0), "the first step rebuilds");
    let margin = sim.grid_margin();
    for x in sim.particles.pos[0].iter_mut() {
        *x += 0.3 * margin;
    }
    let dt = 5e-4;
    sim.params.gravity = [0.35 * margin / (dt * dt), 0.0];
    sim.advance().unwrap();
    assert_eq!(sim.rebuild_count, (2, 1), "one rebuild, after the step");
    assert_complete(&sim, "after the jolt");
}

//! `numerics.wall_pressure = "fluid"` (Adami, Hu & Adams 2012, eq. 27): the wall particles
//! take the fluid's pressure carried to them by the hydrostatic and wall-acceleration head,
//! keep ρ0 where no fluid reaches them, and respect the wall density floor.
//! `numerics.wall_pressure = "mdbc"` (English et al. 2021): the wall particles take the
//! fluid's density extrapolated to first order from their ghost nodes, exact for a linear
//! field, ρ0 where no fluid reaches the ghost node, and the floor.

use plunge::case;
use plunge::kernel::{Kernel, QuarticSpline};
use plunge::particles::Kind;
use plunge::physics::wall_pressure;
use plunge::setup;
use plunge::simulation::Simulation;
use std::path::Path;

use super::watch::TANK;

const DEPTH: f64 = 0.2;

/// The tank of `watch` with `wall_pressure = "fluid"` and `extra_numerics`, its fluid set to
/// the hydrostatic density of `gravity` (m/s², downwards), its first evaluation done.
fn tank(extra_numerics: &str, gravity: f64) -> Simulation<2> {
    tank_with("fluid", extra_numerics, gravity)
}

/// [`tank`] with the wall pressure `source` (`"fluid"` or `"mdbc"`).
fn tank_with(source: &str, extra_numerics: &str, gravity: f64) -> Simulation<2> {
    let text = TANK.replace(
        "[numerics]\n",
        &format!("[numerics]\nwall_pressure = \"{source}\"\n{extra_numerics}\n"),
    );
    let c = case::parse(&text, Path::new("still.toml")).unwrap();
    let (mut sim, _) = setup::build(&c).unwrap();
    sim.params.gravity = [0.0, -gravity];
    let eos = sim.params.eos;
    let p = &mut sim.particles;
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            p.rho[i] = eos.density(eos.rho0 * gravity * (DEPTH - p.pos[1][i])) as _;
        }
    }
    sim.rebuild_neighbours();
    sim.evaluate();
    sim
}

/// Indices of the wall particles with x in `xs` and z in `zs` (m) that some fluid particle
/// reaches (within the kernel's support).
fn walls_in(sim: &Simulation<2>, xs: (f64, f64), zs: (f64, f64)) -> Vec<usize> {
    walls_where(sim, xs, zs, true)
}

/// [`walls_in`], with `reached` choosing the wall particles within reach of the fluid or
/// those beyond it.
fn walls_where(sim: &Simulation<2>, xs: (f64, f64), zs: (f64, f64), reached: bool) -> Vec<usize> {
    let p = &sim.particles;
    let s2 = sim.params.support().powi(2);
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect();
    let near = |i: usize| {
        fluid
            .iter()
            .any(|&f| (p.pos[0][i] - p.pos[0][f]).powi(2) + (p.pos[1][i] - p.pos[1][f]).powi(2) < s2)
    };
    (0..p.len())
        .filter(|&i| p.kind[i] != Kind::Fluid)
        .filter(|&i| (xs.0..=xs.1).contains(&p.pos[0][i]) && (zs.0..=zs.1).contains(&p.pos[1][i]))
        .filter(|&i| near(i) == reached)
        .collect()
}

#[test]
fn fluid_walls_carry_the_hydrostatic_pressure_to_every_layer() {
    let sim = tank("", 9.81);
    let rho0 = sim.params.eos.rho0;
    // the bottom's edge and dummy layers under the middle of the tank
    let bottom = walls_in(&sim, (0.1, 0.3), (-0.1, 0.001));
    assert!(bottom.len() >= 3 * 10, "{} bottom particles", bottom.len());
    for &i in &bottom {
        let z = sim.particles.pos[1][i];
        let want = rho0 * 9.81 * (DEPTH - z);
        let got = sim.pressure(i) as f64;
        assert!(
            (got - want).abs() < 0.005 * want,
            "wall particle at z = {z:.3} m: p = {got:.1} Pa, hydrostatic {want:.1} Pa"
        );
    }
    // the wall particles no fluid reaches (above the water, the deepest layer) keep ρ0
    let dry = walls_where(&sim, (-0.1, 0.5), (-0.1, 0.5), false);
    assert!(dry.len() > 20, "{} dry wall particles", dry.len());
    for &i in &dry {
        assert_eq!(sim.particles.rho[i] as f64, rho0, "dry wall particle {i}");
    }
}

#[test]
fn a_wall_accelerating_into_the_fluid_raises_its_pressure() {
    let mut sim = tank("", 9.81);
    let h = sim.params.h;
    let support = sim.params.support();
    let left = walls_in(&sim, (-0.1, 0.0), (0.05, 0.15));
    assert!(!left.is_empty());
    let rho_at = |sim: &mut Simulation<2>, a: f64| -> Vec<f64> {
        let g = sim.params.gravity;
        let eos = sim.params.eos;
        wall_pressure::from_fluid(
            &Kernel::<QuarticSpline>::new(h, 2),
            &sim.grid,
            &mut sim.particles,
            &eos,
            g,
            |_| [a, 0.0],
            false,
            &mut Vec::new(),
        );
        left.iter().map(|&i| sim.pressure(i) as f64).collect()
    };
    let still = rho_at(&mut sim, 0.0);
    let pushed = rho_at(&mut sim, 5.0);
    let pulled = rho_at(&mut sim, -5.0);
    let rho0 = sim.params.eos.rho0;
    for k in 0..left.len() {
        // the head ρ a (x_f − x_w) over fluid between the wall particle and the support's end
        let up = pushed[k] - still[k];
        assert!(up > 0.0 && up < rho0 * 5.0 * (support + 0.1), "pushed: +{up} Pa");
        let down = still[k] - pulled[k];
        assert!((up - down).abs() < 0.02 * up, "pushed +{up} Pa, pulled −{down} Pa");
    }
}

#[test]
fn the_wall_density_floor_keeps_fluid_walls_from_pulling() {
    // fluid in tension (ρ < ρ0) without gravity: its walls would pull, the floor stops that
    for (floor, expect_tension) in [
        ("wall_density_floor = false", true),
        ("wall_density_floor = true", false),
    ] {
        let mut sim = tank(floor, 0.0);
        let p = &mut sim.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid {
                p.rho[i] = (0.995 * sim.params.eos.rho0) as _;
            }
        }
        sim.evaluate();
        let bottom = walls_in(&sim, (0.1, 0.3), (-0.1, 0.001));
        for &i in &bottom {
            let p = sim.pressure(i);
            if expect_tension {
                assert!(p < 0.0, "{floor:?}: wall particle {i} at {p} Pa");
            } else {
                assert!(p >= 0.0, "{floor:?}: wall particle {i} at {p} Pa");
            }
        }
    }
}

/// The tank with mDBC walls and its fluid set to the linear density `rho(x, z)`, evaluated.
fn mdbc_tank(extra_numerics: &str, rho: impl Fn(f64, f64) -> f64) -> Simulation<2> {
    let mut sim = tank_with("mdbc", extra_numerics, 0.0);
    let p = &mut sim.particles;
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            p.rho[i] = rho(p.pos[0][i], p.pos[1][i]) as _;
        }
    }
    sim.evaluate();
    sim
}

#[test]
fn mdbc_walls_extrapolate_a_linear_density_field_exactly() {
    let rho0 = 1000.0;
    // 3.5 % of ρ0 from the bottom's ghost nodes to its deepest layer, and a slope along x
    let field = |x: f64, z: f64| rho0 * (1.0 + 0.05 * x - 0.25 * z);
    let sim = mdbc_tank("wall_density_floor = false", field);
    // the bottom's edge and dummy layers under the middle of the tank, and the left wall's
    // under water, the deepest (that no fluid particle reaches) included
    let every = |xs, zs| [walls_where(&sim, xs, zs, true), walls_where(&sim, xs, zs, false)].concat();
    let bottom = every((0.1, 0.3), (-0.1, 0.001));
    let left = every((-0.1, 0.0), (0.08, 0.12));
    assert!(
        bottom.len() >= 4 * 10 && left.len() >= 4 * 2,
        "{} + {}",
        bottom.len(),
        left.len()
    );
    for &i in bottom.iter().chain(&left) {
        let (x, z) = (sim.particles.pos[0][i], sim.particles.pos[1][i]);
        let got = sim.particles.rho[i] as f64;
        // ρ is stored in single precision: the field is linear to ~1e-7 ρ0
        assert!(
            (got - field(x, z)).abs() < 2e-5 * rho0,
            "wall particle at ({x:.3}, {z:.3}) m: ρ = {got:.4}, the field {:.4} kg/m³",
            field(x, z)
        );
    }
}

#[test]
fn mdbc_walls_that_no_fluid_reaches_keep_rho0_and_the_floor_holds() {
    let rho0 = 1000.0;
    for (floor, tension) in [
        ("wall_density_floor = false", true),
        ("wall_density_floor = true", false),
    ] {
        // fluid in tension: its walls would pull, the floor stops that
        let sim = mdbc_tank(floor, |_, _| 0.995 * rho0);
        for &i in &walls_in(&sim, (0.1, 0.3), (-0.1, 0.001)) {
            let r = sim.particles.rho[i] as f64;
            if tension {
                assert!((r - 0.995 * rho0).abs() < 1e-3, "{floor:?}: wall particle {i} at {r}");
            } else {
                assert_eq!(r, rho0, "{floor:?}: wall particle {i}");
            }
        }
        // the side walls above the water: their ghost nodes see no fluid
        let p = &sim.particles;
        let s = sim.params.support();
        let dry: Vec<usize> = (0..p.len())
            .filter(|&i| p.kind[i] != Kind::Fluid && p.pos[1][i] > DEPTH + s + 0.01)
            .collect();
        assert!(dry.len() >= 20, "{} dry wall particles", dry.len());
        for &i in &dry {
            assert_eq!(p.rho[i] as f64, rho0, "dry wall particle {i}");
        }
    }
}

#[test]
fn mdbc_ghost_nodes_mirror_the_wall_particles_across_the_wall_line() {
    let sim = tank_with("mdbc", "", 9.81);
    let p = &sim.particles;
    let (mut bottom, mut left) = (0, 0);
    for i in (0..p.len()).filter(|&i| p.kind[i] != Kind::Fluid) {
        let id = p.id[i] as usize;
        let (x, z) = (p.pos[0][i], p.pos[1][i]);
        let g = wall_pressure::ghost_node([x, z], sim.walls.normal[id], sim.walls.depth[id]);
        // the bottom (z = 0) away from the corners, and the left wall (x = 0) under the top
        if z < 0.0 && (0.02..0.38).contains(&x) {
            assert!(
                (g[0] - x).abs() < 1e-12 && (g[1] + z).abs() < 1e-12,
                "bottom ({x}, {z}) → {g:?}"
            );
            bottom += 1;
        } else if x < 0.0 && (0.02..0.38).contains(&z) {
            assert!(
                (g[0] + x).abs() < 1e-12 && (g[1] - z).abs() < 1e-12,
                "left ({x}, {z}) → {g:?}"
            );
            left += 1;
        }
    }
    assert!(
        bottom >= 4 * 18 && left >= 4 * 18,
        "{bottom} bottom, {left} left wall particles"
    );
}

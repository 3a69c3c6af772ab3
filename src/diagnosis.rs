//! What went wrong when a run became unstable: which check of the watch fired
//! (`crate::watch`), which particles (ids, positions, velocities, densities), where and when,
//! and the likely cause, judged from what the run measured: fluid behind a wall line (it
//! crossed a wall), fluid that left the walls (a splash over an open tank's wall, falling freely
//! ever faster), a time step too large, a measured flow speed too high for the sound speed, or
//! the resolution. A sound speed the setup's own speed estimate finds low is a setup warning,
//! not a cause. Written to the terminal and to `diagnosis.json` in the output folder
//! (fields in `docs/reliability.md`); the run then exits with status 3.

use crate::io;
use crate::particles::Kind;
use crate::setup::SetupReport;
use crate::simulation::{SimError, Simulation, TimeStep};
use crate::watch::Check;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One particle involved in the instability, at the state where it was detected.
#[derive(Clone, Debug, Serialize)]
pub struct ParticleReport {
    /// Persistent id.
    pub id: u32,
    /// `fluid`, `edge` or `dummy`.
    pub kind: &'static str,
    /// Position `[x, z]` (m); non-finite values are written as `null`.
    pub position: [f64; 2],
    /// Velocity `[u, w]` (m/s).
    pub velocity: [f64; 2],
    /// Density ρ (kg/m³).
    pub density: f64,
    /// (ρ − ρ0)/ρ0 (dimensionless).
    pub density_deviation: f64,
}

/// The box around the particles listed (m).
#[derive(Clone, Debug, Serialize)]
pub struct Region {
    /// Lower corner `[x, z]` (m).
    pub min: [f64; 2],
    /// Upper corner `[x, z]` (m).
    pub max: [f64; 2],
}

/// The numbers the causes are judged by.
#[derive(Clone, Debug, Serialize)]
pub struct FlowNumbers {
    /// Largest fluid speed over the healthy steps of the run, before the one that failed (m/s).
    pub max_speed: f64,
    /// Largest finite fluid speed at detection (m/s): the blow-up itself, not a cause.
    pub speed_now: f64,
    /// The largest speed the case can reach, as setup estimates it (free fall over the fluid
    /// height, initial velocities, wall motions; m/s). The default sound speed is 10 × this.
    pub speed_scale: f64,
    /// Sound speed c0 (m/s).
    pub sound_speed: f64,
    /// c0 / 10 (m/s): weak compressibility needs |u| below it (density varies by ~(u/c0)²).
    pub sound_speed_over_10: f64,
    /// The time step that failed (s): the step just taken, or the collapsed one.
    pub dt: f64,
    /// `"fixed"` or `"adaptive"`.
    pub time_step: &'static str,
    /// The CFL bound cfl·h/c0 of eq. 33 with the case's coefficient (s).
    pub cfl_step: f64,
    /// dt · c0 / h: the acoustic Courant number of the last step (dimensionless).
    pub courant: f64,
    /// Particle spacing dx (m).
    pub dx: f64,
    /// Smoothing length h (m).
    pub h: f64,
    /// Height of the fluid at the start divided by dx: particles across the depth.
    pub particles_over_depth: f64,
}

/// A fluid particle behind a wall line: it crossed the wall.
#[derive(Clone, Debug, Serialize)]
pub struct BehindWall {
    /// Persistent id of the fluid particle.
    pub id: u32,
    /// The wall, as the case names it: `wall[i]`, the i-th `[[wall]]` table (from 0).
    pub wall: String,
    /// Position `[x, z]` of the particle (m).
    pub position: [f64; 2],
    /// How far behind the wall line it is, along the wall's normal (m, > 0).
    pub distance: f64,
}

/// A likely cause.
#[derive(Clone, Debug, Serialize)]
pub struct Cause {
    /// `crossed_a_wall`, `left_the_walls`, `time_step_too_large`, `sound_speed_too_low` or
    /// `resolution`.
    pub cause: &'static str,
    /// The numbers behind it and what to change.
    pub explanation: String,
}

/// The content of `diagnosis.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Diagnosis {
    /// Which check fired ([`Check::name`]).
    pub check: &'static str,
    /// The check's message.
    pub message: String,
    /// Simulated time at detection (s).
    pub time: f64,
    /// Step at detection.
    pub step: u64,
    /// The particles involved (at most [`crate::watch::MAX_REPORTED`], the worst first).
    pub particles: Vec<ParticleReport>,
    /// Where: the box around the listed particles with finite positions.
    pub region: Option<Region>,
    /// The numbers the causes are judged by.
    pub flow: FlowNumbers,
    /// Likely causes, most likely first (at least one).
    pub likely_causes: Vec<Cause>,
    /// Fluid particles found behind a wall line at detection (at most
    /// [`crate::watch::MAX_REPORTED`], the farthest behind first; all fluid particles are
    /// searched).
    pub behind_walls: Vec<BehindWall>,
    /// Problems of the setup that may matter but were not measured to cause this (e.g. a
    /// sound speed below 10 × the case's speed scale while the flow stayed slow).
    pub setup_warnings: Vec<String>,
    /// The newest checkpoint on disk, if any (it holds the last good state).
    pub last_checkpoint: Option<String>,
}

/// Builds the diagnosis of `err` for `sim` (the state where it was detected). `max_speed` is
/// the largest fluid speed over the healthy steps (m/s).
pub fn diagnose(
    sim: &Simulation<2>,
    err: &SimError,
    report: &SetupReport,
    max_speed: f64,
    last_checkpoint: Option<String>,
) -> Diagnosis {
    let SimError::Unstable {
        time,
        step,
        what,
        particles: ids,
        dt,
        check,
    } = err;
    let p = &sim.particles;
    let rho0 = sim.params.eos.rho0;
    let mut particles = Vec::new();
    for &id in ids {
        if let Some(i) = p.id.iter().position(|&x| x == id) {
            particles.push(ParticleReport {
                id,
                kind: match p.kind[i] {
                    Kind::Fluid => "fluid",
                    Kind::Edge => "edge",
                    Kind::Dummy => "dummy",
                },
                position: [p.pos[0][i], p.pos[1][i]],
                velocity: [p.vel[0][i] as f64, p.vel[1][i] as f64],
                density: p.rho[i] as f64,
                density_deviation: (p.rho[i] as f64 - rho0) / rho0,
            });
        }
    }
    let mut region: Option<Region> = None;
    for q in particles.iter().filter(|r| r.position.iter().all(|x| x.is_finite())) {
        let r = region.get_or_insert(Region {
            min: q.position,
            max: q.position,
        });
        for d in 0..2 {
            r.min[d] = r.min[d].min(q.position[d]);
            r.max[d] = r.max[d].max(q.position[d]);
        }
    }
    let flow = flow_numbers(sim, report, max_speed, *dt);
    let mut likely_causes = Vec::new();
    let behind_walls = behind_walls(sim);
    let setup_warnings = setup_warnings(&flow);
    if let Some(c) = crossed_a_wall(sim, &behind_walls) {
        likely_causes.push(c);
    }
    if let Some(c) = left_the_walls(sim, &particles) {
        likely_causes.push(c);
    }
    likely_causes.extend(causes(sim, *check, &flow));
    Diagnosis {
        check: check.name(),
        message: what.clone(),
        time: *time,
        step: *step,
        particles,
        region,
        flow,
        likely_causes,
        behind_walls,
        setup_warnings,
        last_checkpoint,
    }
}

/// The setup's speed scale says the sound speed is low (c0 < 10 × speed scale, which only a
/// `physics.sound_speed` given by the user can be), while the measured flow stayed below
/// c0/10: a warning about the setup, not a cause of this instability.
fn setup_warnings(f: &FlowNumbers) -> Vec<String> {
    let mut v = Vec::new();
    // (A relative 1e-9 so that the default c0 = 10 × speed_scale never trips it by rounding.)
    if f.speed_scale > f.sound_speed_over_10 * (1.0 + 1e-9) && f.max_speed <= f.sound_speed_over_10 {
        v.push(format!(
            "physics.sound_speed = {:.3} m/s is below 10 × the case's speed scale {:.3} m/s (free fall over the \
             fluid height, initial velocities, wall motions): if the flow gets that fast it will no longer be weakly \
             compressible; the run measured at most {:.3} m/s, below c0/10 = {:.3} m/s",
            f.sound_speed, f.speed_scale, f.max_speed, f.sound_speed_over_10
        ));
    }
    v
}

/// The fluid particles behind a wall line, the farthest behind first (at most
/// [`crate::watch::MAX_REPORTED`]). A fluid particle is behind wall `w` when, for the edge
/// particle of `w` nearest to it (within one support plus the wall's thickness), its distance
/// in front of the wall line along that particle's normal (the line lies `depth` = dx/2 in
/// front of the edge particle) is below −dx/2, and it lies within the extent of the wall there
/// (its offset along the wall from that edge particle is at most 0.75 dx, so a particle beside
/// a wall's open end is not taken for one behind it). Searched over every fluid particle with
/// a finite position, through a hash of the edge particles by cell: run once, at diagnosis.
fn behind_walls(sim: &Simulation<2>) -> Vec<BehindWall> {
    use std::collections::HashMap;
    let p = &sim.particles;
    let w = &sim.walls;
    let dx = sim.params.dx;
    let thickness = w.depth.iter().copied().fold(0.0, f64::max) + 0.5 * dx;
    let reach = sim.params.support() + thickness;
    let cell = |x: [f64; 2]| ((x[0] / reach).floor() as i64, (x[1] / reach).floor() as i64);
    let mut edges: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for i in 0..p.len() {
        let id = p.id[i] as usize;
        if p.kind[i] == Kind::Edge && id < w.len() && p.pos[0][i].is_finite() && p.pos[1][i].is_finite() {
            edges.entry(cell([p.pos[0][i], p.pos[1][i]])).or_default().push(i);
        }
    }
    let mut found: Vec<BehindWall> = Vec::new();
    for a in (0..p.len()).filter(|&a| p.kind[a] == Kind::Fluid) {
        let x = [p.pos[0][a], p.pos[1][a]];
        if !(x[0].is_finite() && x[1].is_finite()) {
            continue;
        }
        let (cx, cz) = cell(x);
        // The nearest edge particle of each wall: (wall, squared distance, particle index).
        let mut nearest: Vec<(u16, f64, usize)> = Vec::new();
        for (i, j) in (-1..=1).flat_map(|i| (-1..=1).map(move |j| (i, j))) {
            for &e in edges.get(&(cx + i, cz + j)).map_or(&[][..], |v| v.as_slice()) {
                let r2 = (x[0] - p.pos[0][e]).powi(2) + (x[1] - p.pos[1][e]).powi(2);
                let wall = w.wall[p.id[e] as usize];
                match nearest.iter_mut().find(|n| n.0 == wall) {
                    Some(n) if r2 < n.1 || (r2 == n.1 && p.id[e] < p.id[n.2]) => *n = (wall, r2, e),
                    Some(_) => {}
                    None => nearest.push((wall, r2, e)),
                }
            }
        }
        for &(wall, r2, e) in &nearest {
            if r2 > reach * reach {
                continue;
            }
            let id = p.id[e] as usize;
            let n = w.normal[id];
            let r = [x[0] - p.pos[0][e], x[1] - p.pos[1][e]];
            let in_front = r[0] * n[0] + r[1] * n[1] - w.depth[id];
            let along = (-r[0] * n[1] + r[1] * n[0]).abs();
            if in_front < -0.5 * dx && along <= 0.75 * dx {
                found.push(BehindWall {
                    id: p.id[a],
                    wall: format!("wall[{wall}]"),
                    position: x,
                    distance: -in_front,
                });
            }
        }
    }
    found.sort_by(|a, b| b.distance.total_cmp(&a.distance).then(a.id.cmp(&b.id)));
    found.truncate(crate::watch::MAX_REPORTED);
    found
}

/// Fluid behind a wall line has crossed the wall: leaked through it, or been pushed through
/// (by a moving wall in the corner where it meets another, say). There it sits among the
/// wall's dummy particles, whose pressure throws it about: the run fails there, whatever check
/// fires. Named first when found.
fn crossed_a_wall(sim: &Simulation<2>, behind: &[BehindWall]) -> Option<Cause> {
    let first = behind.first()?;
    let mut walls: Vec<&str> = behind.iter().map(|b| b.wall.as_str()).collect();
    walls.sort_unstable();
    walls.dedup();
    let moving = walls.iter().any(|name| {
        name.trim_start_matches("wall[")
            .trim_end_matches(']')
            .parse::<usize>()
            .ok()
            .and_then(|i| sim.motions.get(i))
            .is_some_and(|m| !m.is_fixed())
    });
    let list: Vec<String> = behind
        .iter()
        .map(|b| {
            format!(
                "particle {} at [{:.4}, {:.4}] m, {:.4} m behind {}",
                b.id, b.position[0], b.position[1], b.distance, b.wall
            )
        })
        .collect();
    Some(Cause {
        cause: "crossed_a_wall",
        explanation: format!(
            "{} fluid particle(s) found behind the wall line of {} ({}; the farthest {:.2} dx): fluid crossed the \
             wall (dx = {} m), {}; refine dx there, add wall layers, or check the wall's geometry and motion",
            behind.len(),
            walls.join(", "),
            list.join("; "),
            first.distance / sim.params.dx,
            sim.params.dx,
            if moving {
                "pushed through by a moving wall, e.g. in the corner where a piston meets the bed"
            } else {
                "leaked through it or went round its end"
            }
        ),
    })
}

fn flow_numbers(sim: &Simulation<2>, report: &SetupReport, max_speed: f64, dt: f64) -> FlowNumbers {
    let pr = &sim.params;
    let c0 = pr.eos.c0;
    let p = &sim.particles;
    let speed_now = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| ((p.vel[0][i] as f64).powi(2) + (p.vel[1][i] as f64).powi(2)).sqrt())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    FlowNumbers {
        max_speed,
        speed_now,
        speed_scale: report.speed_scale,
        sound_speed: c0,
        sound_speed_over_10: c0 / 10.0,
        dt,
        time_step: match pr.time_step {
            TimeStep::Fixed(_) => "fixed",
            TimeStep::Adaptive => "adaptive",
        },
        cfl_step: pr.limits.cfl * pr.h / c0,
        courant: dt * c0 / pr.h,
        dx: pr.dx,
        h: pr.h,
        particles_over_depth: report.fluid_height / pr.dx,
    }
}

/// The box around every wall particle (edge and dummy) at the current state, `None` without
/// walls: `([x_min, z_min], [x_max, z_max])` (m).
fn wall_extent(sim: &Simulation<2>) -> Option<([f64; 2], [f64; 2])> {
    let p = &sim.particles;
    let mut ext: Option<([f64; 2], [f64; 2])> = None;
    for i in (0..p.len()).filter(|&i| p.kind[i] != Kind::Fluid) {
        let x = [p.pos[0][i], p.pos[1][i]];
        let e = ext.get_or_insert((x, x));
        for d in 0..2 {
            e.0[d] = e.0[d].min(x[d]);
            e.1[d] = e.1[d].max(x[d]);
        }
    }
    ext
}

/// A fluid particle among those reported that is more than one kernel support beside or below
/// the box of the walls (in a direction that is not periodic; above an open tank is a splash
/// that comes back) has left the region the walls bound: thrown over an open tank's wall, say.
/// Nothing holds it up, so it falls freely and gains speed until the step cannot follow it
/// (the neighbour margin) — which is where the run stops, not where it went wrong. The remedy
/// is to remove such fluid (`[domain] bounds` with `remove_outside = true`) or to extend the
/// walls; the suggested bounds are the walls' box grown by one support at the sides and the
/// bottom and by the walls' height at the top (room for splashes that fall back in).
fn left_the_walls(sim: &Simulation<2>, reported: &[ParticleReport]) -> Option<Cause> {
    let (lo, hi) = wall_extent(sim)?;
    let s = sim.params.support();
    let outside = |x: &[f64; 2]| {
        let beside = sim.params.periodic[0].is_none() && (x[0] < lo[0] - s || x[0] > hi[0] + s);
        let below = sim.params.periodic[1].is_none() && x[1] < lo[1] - s;
        beside || below
    };
    let out: Vec<&ParticleReport> = reported
        .iter()
        .filter(|r| r.kind == "fluid" && r.position.iter().all(|x| x.is_finite()) && outside(&r.position))
        .collect();
    let first = out.first()?;
    let (bmin, bmax) = ([lo[0] - s, lo[1] - s], [hi[0] + s, 2.0 * hi[1] - lo[1]]);
    Some(Cause {
        cause: "left_the_walls",
        explanation: format!(
            "{} of the particles listed (particle {} at [{:.3}, {:.3}] m, {:.3} m/s) {} beside or below the \
             walls' extent [{:.3}, {:.3}] × [{:.3}, {:.3}] m by more than one support ({:.4} m): fluid that \
             left over a wall (a splash or overtopping) falls freely, ever faster, until the step cannot \
             follow it; remove such fluid with `[domain] bounds = {{ min = [{:.3}, {:.3}], max = [{:.3}, \
             {:.3}] }}` and `remove_outside = true` (docs/case-format.md), or extend the walls",
            out.len(),
            first.id,
            first.position[0],
            first.position[1],
            first.velocity[0].hypot(first.velocity[1]),
            if out.len() == 1 { "is" } else { "are" },
            lo[0],
            hi[0],
            lo[1],
            hi[1],
            s,
            bmin[0],
            bmin[1],
            bmax[0],
            bmax[1]
        ),
    })
}

/// The likely causes, most likely first: a fixed step above the CFL bound; a measured flow
/// faster than c0/10; an adaptive step that let a particle outrun
/// the neighbour margin; else (or with fewer than 10 particles over the depth) resolution.
fn causes(sim: &Simulation<2>, check: Check, f: &FlowNumbers) -> Vec<Cause> {
    let mut v = Vec::new();
    let fixed = matches!(sim.params.time_step, TimeStep::Fixed(_));
    if fixed && f.dt > f.cfl_step {
        v.push(Cause {
            cause: "time_step_too_large",
            explanation: format!(
                "the fixed time step {:.3e} s is {:.1} × the CFL bound cfl·h/c0 = {:.3e} s (eq. 33, cfl = {}; \
                 acoustic Courant number dt·c0/h = {:.2}): use numerics.time_step = \"adaptive\" or a step ≤ {:.3e} s",
                f.dt,
                f.dt / f.cfl_step,
                f.cfl_step,
                sim.params.limits.cfl,
                f.courant,
                f.cfl_step
            ),
        });
    }
    // Judged on the measured speed only: the setup's speed scale is an estimate of what the
    // flow might reach, and a slow flow is weakly compressible whatever it says (a low scale
    // with slow flow is a setup warning, [`setup_warnings`]).
    if f.max_speed > f.sound_speed_over_10 {
        v.push(Cause {
            cause: "sound_speed_too_low",
            explanation: format!(
                "the flow reached {:.3} m/s (largest fluid |u| over the healthy steps), more than c0/10 = {:.3} m/s \
                 for c0 = {:.3} m/s: the fluid is no longer weakly compressible (density varies by ~(u/c0)²); set \
                 physics.sound_speed ≥ {:.1} m/s{}",
                f.max_speed,
                f.sound_speed_over_10,
                f.sound_speed,
                10.0 * f.max_speed,
                if f.speed_scale >= f.max_speed {
                    format!(
                        " or leave it out (default 10 × the case's speed scale {:.3} m/s)",
                        f.speed_scale
                    )
                } else {
                    format!(
                        " (the default, 10 × the case's speed scale {:.3} m/s, would be too low for this flow too)",
                        f.speed_scale
                    )
                }
            ),
        });
    }
    if check == Check::NeighbourMargin && !fixed && v.is_empty() {
        v.push(Cause {
            cause: "time_step_too_large",
            explanation: format!(
                "the adaptive step {:.3e} s let a particle move more than the neighbour-list margin: lower numerics.cfl \
                 (now {})",
                f.dt, sim.params.limits.cfl
            ),
        });
    }
    if v.is_empty() || f.particles_over_depth < 10.0 {
        v.push(Cause {
            cause: "resolution",
            explanation: format!(
                "{}dx = {} m, h = {:.4} m, {:.1} particles over the fluid's height: refine dx near the particles \
                 listed, and check that the walls there have enough layers (support {:.4} m)",
                if v.is_empty() {
                    "neither the time step nor the sound speed explains it; "
                } else {
                    ""
                },
                f.dx,
                f.h,
                f.particles_over_depth,
                sim.params.support()
            ),
        });
    }
    v
}

/// The diagnosis as terminal text.
pub fn render(d: &Diagnosis) -> String {
    let mut s = format!(
        "instability ({}) at t = {:.6} s, step {}: {}\n",
        d.check, d.time, d.step, d.message
    );
    for p in &d.particles {
        s.push_str(&format!(
            "  particle {} ({}): x = [{:.4}, {:.4}] m, u = [{:.3}, {:.3}] m/s, rho = {:.2} kg/m³ ({:+.2} %)\n",
            p.id,
            p.kind,
            p.position[0],
            p.position[1],
            p.velocity[0],
            p.velocity[1],
            p.density,
            100.0 * p.density_deviation
        ));
    }
    if let Some(r) = &d.region {
        s.push_str(&format!(
            "  where: [{:.4}, {:.4}] × [{:.4}, {:.4}] m\n",
            r.min[0], r.max[0], r.min[1], r.max[1]
        ));
    }
    s.push_str("likely cause:\n");
    for c in &d.likely_causes {
        s.push_str(&format!("  {}: {}\n", c.cause, c.explanation));
    }
    for w in &d.setup_warnings {
        s.push_str(&format!("setup warning: {w}\n"));
    }
    if let Some(c) = &d.last_checkpoint {
        s.push_str(&format!("last good checkpoint: {c}\n"));
    }
    s
}

/// Diagnoses `err`, writes `out/diagnosis.json` and returns the terminal text. The newest
/// checkpoint in `checkpoints` is named as the last good state.
pub fn write(
    sim: &Simulation<2>,
    err: &SimError,
    report: &SetupReport,
    max_speed: f64,
    out: &Path,
    checkpoints: &Path,
) -> std::io::Result<(PathBuf, String)> {
    let last = crate::checkpoint::list(checkpoints)
        .first()
        .map(|c| c.1.display().to_string());
    let d = diagnose(sim, err, report, max_speed, last);
    let path = out.join("diagnosis.json");
    io::json::write_json(&path, &d)?;
    Ok((path, render(&d)))
}

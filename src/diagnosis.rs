//! What went wrong when a run became unstable: which check of the watch fired
//! (`crate::watch`), which particles (ids, positions, velocities, densities), where and when,
//! and the likely cause: fluid that left the walls (a splash over an open tank's wall, falling
//! freely ever faster), a time step too large, a sound speed too low for the flow speed, or the
//! resolution. Written to the terminal and to `diagnosis.json` in the output folder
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

/// A likely cause.
#[derive(Clone, Debug, Serialize)]
pub struct Cause {
    /// `left_the_walls`, `time_step_too_large`, `sound_speed_too_low` or `resolution`.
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
        last_checkpoint,
    }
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

/// The likely causes, most likely first: a fixed step above the CFL bound; a flow faster
/// than c0/10 (measured, or as setup expects it); an adaptive step that let a particle outrun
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
    let speed = f.max_speed.max(f.speed_scale);
    // (A relative 1e-9 so that the default c0 = 10 × speed_scale never trips it by rounding.)
    if speed > f.sound_speed_over_10 * (1.0 + 1e-9) {
        v.push(Cause {
            cause: "sound_speed_too_low",
            explanation: format!(
                "the flow reaches {:.3} m/s (largest |u| so far {:.3} m/s, speed scale of the case {:.3} m/s), more \
                 than c0/10 = {:.3} m/s for c0 = {:.3} m/s: the fluid is no longer weakly compressible (density \
                 varies by ~(u/c0)²); set physics.sound_speed ≥ {:.1} m/s or leave it out (default 10 × the speed scale)",
                speed,
                f.max_speed,
                f.speed_scale,
                f.sound_speed_over_10,
                f.sound_speed,
                10.0 * speed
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

//! `plunge bench`: standard problems run without output, timed per phase.
//!
//! Each problem is a case text (the files in `cases/bench/`, compiled in so the binary runs
//! from any folder) with optional `--set`-style overrides (the 10⁵ and 10⁶ particle dam breaks
//! are the 2·10⁴ one at a smaller `dx`). A problem is built, given one untimed warm-up step,
//! then advanced `steps` steps; the probes of the case are sampled at its `probe_every`
//! (in memory, nothing written) and timed as their own phase.
//!
//! Reported per problem: particles (fluid + wall: every particle is updated each step, as
//! DualSPHysics counts them), steps, wall seconds, particle-steps per second, neighbour pairs
//! per second (ordered pairs `a ≠ b` within the kernel support, counted once per force
//! evaluation), heap bytes per particle (from the `Vec` capacities of the solver state, see
//! [`Simulation::heap_bytes`]) and the share of time of each [`Phase`].

use crate::case;
use crate::phases::{Phase, PhaseTimes, TurbulencePart};
use crate::run::sample_probes;
use crate::setup;
use crate::simulation::Simulation;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The benchmark dam break case text (`cases/bench/dam_break.toml`).
pub const DAM_BREAK: &str = include_str!("../cases/bench/dam_break.toml");
/// The paper's flume at the paper's resolution with the paper's one-equation k closure and
/// wall functions (`cases/issa_violeau_2008_k.toml`).
pub const FLUME: &str = include_str!("../cases/issa_violeau_2008_k.toml");

/// A standard problem.
#[derive(Clone, Debug)]
pub struct Problem {
    /// Short name (`--only` selects by it).
    pub name: &'static str,
    /// Case file it comes from (for reports).
    pub source: &'static str,
    /// Case text.
    pub text: &'static str,
    /// `KEY=VALUE` overrides applied to the text.
    pub overrides: Vec<String>,
    /// Default number of timed steps.
    pub steps: u64,
    /// Whether `plunge bench` runs it when no `--only` is given.
    pub default: bool,
}

/// The standard problems, in reporting order.
pub fn problems() -> Vec<Problem> {
    vec![
        Problem {
            name: "dam_break",
            source: "cases/bench/dam_break.toml",
            text: DAM_BREAK,
            overrides: Vec::new(),
            steps: 500,
            default: true,
        },
        Problem {
            name: "dam_break_1e5",
            source: "cases/bench/dam_break.toml",
            text: DAM_BREAK,
            // 20 000 × (0.01 / 0.00447)² ≈ 10⁵ fluid particles.
            overrides: vec!["numerics.dx=0.00447".to_string()],
            steps: 100,
            default: true,
        },
        Problem {
            name: "dam_break_1e6",
            source: "cases/bench/dam_break.toml",
            text: DAM_BREAK,
            // 20 000 × (0.01 / 0.001414)² ≈ 10⁶ fluid particles.
            overrides: vec!["numerics.dx=0.001414".to_string()],
            steps: 10,
            default: true,
        },
        Problem {
            // The paper's case with the k model (symplectic, adaptive step, eq. 27-31, wall
            // functions): the paper's flume with the paper's k model.
            name: "flume",
            source: "cases/issa_violeau_2008_k.toml",
            text: FLUME,
            overrides: Vec::new(),
            steps: 5,
            default: true,
        },
    ]
}

/// The result of one problem.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Problem name.
    pub name: String,
    /// Threads of the pool it ran on.
    pub threads: usize,
    /// All particles (fluid + wall).
    pub particles: usize,
    /// Fluid particles.
    pub fluid: usize,
    /// Wall particles (edge + dummy).
    pub wall: usize,
    /// Timed steps.
    pub steps: u64,
    /// Right-hand-side evaluations in the timed steps.
    pub evaluations: u64,
    /// Wall-clock seconds of the timed steps (probes included).
    pub wall_seconds: f64,
    /// Seconds per step.
    pub seconds_per_step: f64,
    /// particles × steps / wall seconds.
    pub particle_steps_per_second: f64,
    /// Ordered neighbour pairs within the support, at the end of the run.
    pub neighbour_pairs: u64,
    /// neighbour pairs × evaluations / wall seconds.
    pub neighbour_pairs_per_second: f64,
    /// Heap bytes of the solver state per particle.
    pub bytes_per_particle: f64,
    /// Simulated time step at the end (s).
    pub dt: f64,
    /// The case's end time (s).
    pub end_time: f64,
    /// Projected wall seconds of the whole case: `end_time / dt × seconds_per_step`.
    pub projected_wall_seconds: f64,
    /// Neighbour-list rebuilds in the timed steps (the list is kept between steps while
    /// every particle stays within its cell's margin, `Simulation::advance`).
    pub neighbour_rebuilds: u64,
    /// Share of the wall time of each phase (fractions; `other` is the untimed rest).
    pub phase_share: Vec<(String, f64)>,
    /// Share of the wall time of each part of the turbulence phase (fractions of the whole
    /// wall time, like `phase_share`).
    pub turbulence_share: Vec<(String, f64)>,
    /// Heap bytes per particle of each part of the solver state
    /// ([`Simulation::heap_parts`]; zero parts left out), summing to `bytes_per_particle`.
    pub memory_per_particle: Vec<(String, f64)>,
}

/// Builds the simulation and case of a problem.
pub fn build(p: &Problem) -> Result<(case::schema::Case, Simulation<2>), String> {
    let mut text = p.text.to_string();
    for o in &p.overrides {
        text = case::apply_override(&text, o).map_err(|e| format!("{}: {e}", p.source))?;
    }
    let c = case::parse(&text, Path::new(p.source)).map_err(|e| format!("{e}"))?;
    let (sim, _) = setup::build(&c).map_err(|e| format!("{}: {e}", p.source))?;
    Ok((c, sim))
}

/// Ordered pairs `a ≠ b` closer than the kernel support (uses the current cell list).
pub fn count_pairs(sim: &Simulation<2>) -> u64 {
    use rayon::prelude::*;
    let p = &sim.particles;
    let s2 = sim.params.support().powi(2);
    (0..p.len())
        .into_par_iter()
        .map(|a| {
            let mut n = 0u64;
            sim.grid
                .for_each_neighbour(&p.pos, p.position(a), p.cell[a] as usize, s2, |b, _, _| {
                    n += u64::from(b != a);
                });
            n
        })
        .sum()
}

/// Runs one problem for `steps` timed steps (the problem's default when `None`).
pub fn run_problem(p: &Problem, steps: Option<u64>) -> Result<BenchResult, String> {
    let (c, mut sim) = build(p)?;
    let steps = steps.unwrap_or(p.steps).max(1);
    sim.rebuild_neighbours();
    sim.evaluate();
    sim.advance().map_err(|e| format!("{}: warm-up step: {e}", p.name))?;
    sim.phases.reset();
    let rebuilds0 = sim.rebuild_count.0;
    let mut next_probe = sim.time;
    let mut probe_sink = 0.0;
    let start = Instant::now();
    for _ in 0..steps {
        sim.advance().map_err(|e| format!("{}: {e}", p.name))?;
        if c.probe_every > 0.0 && sim.time >= next_probe {
            let t0 = Instant::now();
            probe_sink += sample_probes(&c, &sim).iter().filter(|v| v.is_finite()).sum::<f64>();
            sim.phases.add(Phase::Probes, t0);
            while next_probe <= sim.time {
                next_probe += c.probe_every;
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    std::hint::black_box(probe_sink);
    let phases: PhaseTimes = sim.phases;
    let n = sim.particles.len();
    let (fluid, _, _) = sim.particles.count_kinds();
    let pairs = count_pairs(&sim);
    let mut share: Vec<(String, f64)> = Phase::ALL
        .iter()
        .map(|&ph| (ph.name().to_string(), phases.get(ph) / wall))
        .collect();
    share.push(("other".to_string(), ((wall - phases.total()) / wall).max(0.0)));
    let turbulence_share = TurbulencePart::ALL
        .iter()
        .map(|&t| (t.name().to_string(), phases.turbulence_parts[t as usize] / wall))
        .collect();
    let memory_per_particle = sim
        .heap_parts()
        .into_iter()
        .filter(|&(_, b)| b > 0)
        .map(|(k, b)| (k.to_string(), b as f64 / n as f64))
        .collect();
    Ok(BenchResult {
        name: p.name.to_string(),
        threads: rayon::current_num_threads(),
        particles: n,
        fluid,
        wall: n - fluid,
        steps,
        evaluations: phases.evaluations,
        wall_seconds: wall,
        seconds_per_step: wall / steps as f64,
        particle_steps_per_second: n as f64 * steps as f64 / wall,
        neighbour_pairs: pairs,
        neighbour_pairs_per_second: pairs as f64 * phases.evaluations as f64 / wall,
        bytes_per_particle: sim.heap_bytes() as f64 / n as f64,
        dt: sim.last.dt,
        end_time: c.end_time,
        projected_wall_seconds: c.end_time / sim.last.dt * wall / steps as f64,
        neighbour_rebuilds: sim.rebuild_count.0 - rebuilds0,
        phase_share: share,
        turbulence_share,
        memory_per_particle,
    })
}

/// The JSON object of a result.
pub fn to_json(r: &BenchResult) -> serde_json::Value {
    let mut v = serde_json::to_value(r).unwrap_or(serde_json::Value::Null);
    if let Some(o) = v.as_object_mut() {
        let phases: serde_json::Map<String, serde_json::Value> = r
            .phase_share
            .iter()
            .map(|(k, s)| (k.clone(), serde_json::json!(s)))
            .collect();
        o.insert("phase_share".to_string(), serde_json::Value::Object(phases));
        for (key, list) in [
            ("turbulence_share", &r.turbulence_share),
            ("memory_per_particle", &r.memory_per_particle),
        ] {
            let m: serde_json::Map<String, serde_json::Value> =
                list.iter().map(|(k, s)| (k.clone(), serde_json::json!(s))).collect();
            o.insert(key.to_string(), serde_json::Value::Object(m));
        }
    }
    v
}

/// One human-readable report line block.
pub fn to_text(r: &BenchResult) -> String {
    let shares: Vec<String> = r
        .phase_share
        .iter()
        .map(|(k, s)| format!("{k} {:.1} %", 100.0 * s))
        .collect();
    format!(
        "{name}: {n} particles ({f} fluid + {w} wall), {steps} steps ({ev} evaluations) in {secs:.3} s on {th} thread(s)\n  \
         {rate:.3e} particle-steps/s, {sps:.3e} s/step, {pairs:.3e} neighbour pairs/s ({ppp:.1} per particle), \
         {bpp:.1} bytes/particle, dt {dt:.3e} s, {rb} neighbour rebuilds\n  projected wall time to t = {end} s: {proj:.0} s ({hours:.2} h)\n  \
         time: {shares}\n{turb}  memory (bytes/particle): {mem}\n",
        turb = if r.turbulence_share.iter().any(|(_, s)| *s > 0.0) {
            let t: Vec<String> = r
                .turbulence_share
                .iter()
                .map(|(k, s)| format!("{k} {:.1} %", 100.0 * s))
                .collect();
            format!("  turbulence: {}\n", t.join(", "))
        } else {
            String::new()
        },
        mem = r
            .memory_per_particle
            .iter()
            .map(|(k, b)| format!("{k} {b:.1}"))
            .collect::<Vec<_>>()
            .join(", "),
        name = r.name,
        n = r.particles,
        f = r.fluid,
        w = r.wall,
        steps = r.steps,
        ev = r.evaluations,
        secs = r.wall_seconds,
        th = r.threads,
        rate = r.particle_steps_per_second,
        sps = r.seconds_per_step,
        pairs = r.neighbour_pairs_per_second,
        ppp = r.neighbour_pairs as f64 / r.particles as f64,
        bpp = r.bytes_per_particle,
        rb = r.neighbour_rebuilds,
        dt = r.dt,
        end = r.end_time,
        proj = r.projected_wall_seconds,
        hours = r.projected_wall_seconds / 3600.0,
        shares = shares.join(", "),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_problem_parses_and_the_dam_break_has_the_stated_size() {
        let c = case::parse(DAM_BREAK, Path::new("dam_break.toml")).unwrap();
        assert_eq!(c.numerics.dx, 0.01);
        assert_eq!(c.physics.sound_speed, Some(88.0));
        for p in problems() {
            let mut text = p.text.to_string();
            for o in &p.overrides {
                text = case::apply_override(&text, o).unwrap();
            }
            case::parse(&text, Path::new(p.source)).unwrap_or_else(|e| panic!("{}: {e}", p.name));
        }
    }

    #[test]
    fn a_short_run_reports_consistent_numbers() {
        // The dam break at a coarse spacing: a few steps, every reported number consistent.
        let p = Problem {
            name: "tiny",
            source: "cases/bench/dam_break.toml",
            text: DAM_BREAK,
            overrides: vec!["numerics.dx=0.05".to_string()],
            steps: 3,
            default: false,
        };
        let r = run_problem(&p, None).unwrap();
        assert_eq!(r.steps, 3);
        assert_eq!(r.evaluations, 3, "verlet: one evaluation per step");
        assert_eq!(r.particles, r.fluid + r.wall);
        assert_eq!(r.fluid, 20 * 40);
        let expect = r.particles as f64 * 3.0 / r.wall_seconds;
        assert!((r.particle_steps_per_second - expect).abs() <= 1e-9 * expect);
        assert!(r.bytes_per_particle > 50.0 && r.bytes_per_particle < 1000.0);
        let total: f64 = r.phase_share.iter().map(|(_, s)| s).sum();
        assert!((total - 1.0).abs() < 0.05, "shares sum to {total}");
        assert!(r.neighbour_pairs > 0);
        let j = to_json(&r);
        for key in [
            "name",
            "particles",
            "steps",
            "wall_seconds",
            "particle_steps_per_second",
            "bytes_per_particle",
        ] {
            assert!(j.get(key).is_some(), "{key} missing");
        }
    }
}

//! The paper's case: a solitary wave H/d = 0.4 shoaling and plunging on a 1:15 beach.

use crate::io::plot::{Series, SeriesStyle};
use crate::particles::Kind;
use crate::probes;
use crate::simulation::Simulation;
use crate::validation::data::peak;
use crate::validation::{Ctx, Measured, ValidationError};

/// The x of the leftmost column of the first overhang in `[from, to]`: a run of at least three
/// adjacent columns `dx` wide in which fluid (three particles or more) lies above an air gap
/// wider than 2.5 dx over fluid.
pub fn overhang(sim: &Simulation<2>, from: f64, to: f64) -> Option<f64> {
    let dx = sim.params.dx;
    let n = ((to - from) / dx).ceil().max(1.0) as usize;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); n];
    let p = &sim.particles;
    for i in 0..p.len() {
        let x = p.pos[0][i];
        if p.kind[i] == Kind::Fluid && x >= from && x < to {
            cols[((x - from) / dx) as usize].push(p.pos[1][i]);
        }
    }
    let mut run = 0;
    for (j, c) in cols.iter_mut().enumerate() {
        c.sort_by(f64::total_cmp);
        let gap = c
            .windows(2)
            .enumerate()
            .any(|(k, w)| w[1] - w[0] > 2.5 * dx && c.len() - (k + 1) >= 3);
        run = if gap { run + 1 } else { 0 };
        if run >= 3 {
            return Some(from + (j + 1 - run) as f64 * dx);
        }
    }
    None
}

/// Steps the case, sampling gauges, crest, runup and overturning every 0.01 s.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let (c, mut sim) = ctx.build("case.toml", &[])?;
    let mut m = Measured::default();
    let d = 0.5;
    sim.rebuild_neighbours();
    sim.evaluate();
    let (mut gauge, mut runup) = (Vec::new(), Vec::new());
    let mut breaking: Option<(f64, f64, f64)> = None; // (t, crest x, overhang x)
    let mut next = 0.0;
    let mut steps = 0u64;
    let mut stopped = None;
    let mut last_report = std::time::Instant::now();
    while sim.time < c.end_time - 1e-9 {
        if let Err(e) = sim.advance() {
            stopped = Some(format!("unstable at t = {:.3} s: {e}", sim.time));
            break;
        }
        steps += 1;
        if sim.time >= next - 1e-12 {
            next += 0.01;
            gauge.push((sim.time, probes::elevation(&sim, 2.5) - d));
            runup.push((sim.time, probes::runup(&sim) - d));
            if breaking.is_none() {
                let crest = probes::crest(&sim);
                if crest[0] > 5.0 && crest[0] < 12.5 {
                    if let Some(x) = overhang(&sim, crest[0], crest[0] + 2.0) {
                        breaking = Some((sim.time, crest[0], x));
                    }
                }
            }
        }
        if last_report.elapsed().as_secs_f64() > 30.0 {
            last_report = std::time::Instant::now();
            ctx.progress(&format!("  issa_violeau_2008: t = {:.3} / {} s", sim.time, c.end_time));
        }
    }
    ctx.add_work(steps as f64 * sim.particles.len() as f64);
    m.num("completed", (sim.time / c.end_time).min(1.0));
    match &stopped {
        Some(why) => m.note(format!(
            "flume: STOPPED at t = {:.3} s of {} s: {why}",
            sim.time, c.end_time
        )),
        None => m.note(format!(
            "flume: ran to t = {:.3} s, {} particles, {steps} steps",
            sim.time,
            sim.particles.len()
        )),
    }
    match peak(&gauge, 0.0, f64::INFINITY) {
        Some((_, h)) if gauge.last().is_some_and(|g| g.0 > 3.0) => m.num("height_5d", h / 0.2),
        _ => m.missing("height_5d", stopped.as_deref().unwrap_or("no record")),
    }
    match breaking {
        Some((t, xc, xo)) => {
            m.text("breaker", "plunging");
            m.num("breaking_x", xc);
            m.note(format!(
                "the front face overturns at t = {t:.2} s with the crest at x = {xc:.2} m (local depth {:.3} m), the overhang from x = {xo:.2} m",
                d - (xc - 5.0) / 15.0
            ));
        }
        None => {
            let why = match &stopped {
                Some(w) => w.clone(),
                None => "no overhang before the crest reached the shoreline".to_string(),
            };
            if stopped.is_none() {
                m.text("breaker", "none");
            } else {
                m.missing("breaker", &why);
            }
            m.missing("breaking_x", &why);
        }
    }
    let r = runup.iter().map(|p| p.1).fold(f64::NAN, f64::max);
    if r.is_finite() {
        m.note(format!("maximum runup R = {r:.3} m, R/d = {:.3}", r / d));
    }
    ctx.plot(
        &mut m,
        "runup",
        "Issa & Violeau (2008): gauge at 5 d and runup",
        "t (s)",
        "η/d and R/d",
        &[
            Series {
                name: "η/d at x = 2.5 m".into(),
                points: gauge.iter().map(|&(t, e)| (t, e / d)).collect(),
                style: SeriesStyle::Line,
            },
            Series {
                name: "runup R/d".into(),
                points: runup.iter().map(|&(t, e)| (t, e / d)).collect(),
                style: SeriesStyle::Line,
            },
        ],
        "The generated wave at 5 d and the runup on the beach",
    )?;
    Ok(m)
}

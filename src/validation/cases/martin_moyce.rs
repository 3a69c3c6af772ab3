//! Martin & Moyce (1952) dam break: the surge front and the residual column, with a fitted
//! clock offset.

use super::record;
use crate::io::plot::{Series, SeriesStyle};
use crate::validation::data::interp;
use crate::validation::{Ctx, Measured, ValidationError};

/// RMS of `f(t + off)` against the data points, over data with t ≤ `t_max`.
fn rms_rel(sim: &[(f64, f64)], data: &[(f64, f64)], off: f64, t_max: f64, relative: bool) -> Option<f64> {
    let mut s = 0.0;
    let mut n = 0;
    for &(t, z) in data.iter().filter(|p| p.0 <= t_max) {
        let v = interp(sim, t - off)?;
        let e = if relative { v / z - 1.0 } else { v - z };
        s += e * e;
        n += 1;
    }
    (n > 0).then(|| (s / n as f64).sqrt())
}

/// Runs the collapse and compares the front and the column with the data.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let front_data = ctx.entry.table("front.csv")?.pairs("t_star", "z");
    let column_data = ctx.entry.table("column_height.csv")?.pairs("tau", "h_star");
    let out = ctx.run("case.toml", &[], "collapse")?;
    let mut m = Measured::default();
    m.note(out.ending("collapse"));
    let a: f64 = 0.05715;
    let g: f64 = 9.81;
    let ts = (2.0 * g / a).sqrt();
    // Front in (T, Z); the probe reads the largest x of the fluid (x from the back wall).
    let front: Vec<(f64, f64)> = record(&out.probes, "front")
        .iter()
        .map(|&(t, x)| (t * ts, x / a))
        .collect();
    let column: Vec<(f64, f64)> = record(&out.probes, "h_wall")
        .iter()
        .map(|&(t, h)| (t * (g / a).sqrt(), h / (2.0 * a)))
        .collect();
    let t_max = 3.0;
    let reached = front.last().map_or(0.0, |p| p.0);
    if reached < 3.3 {
        let why = format!("the run reached T = {reached:.2} only");
        for k in ["clock_offset", "front_rms", "front_t3", "column_rms"] {
            m.missing(k, &why);
        }
    } else {
        // Offset search: 0.005 steps in [−0.5, 0.5].
        let mut best = (f64::INFINITY, 0.0);
        for i in -100..=100 {
            let off = i as f64 * 0.005;
            if let Some(r) = rms_rel(&front, &front_data, off, t_max, true) {
                if r < best.0 {
                    best = (r, off);
                }
            }
        }
        let off = best.1;
        m.num("clock_offset", off);
        m.num_or(
            "front_rms",
            best.0.is_finite().then_some(best.0),
            "no overlap with the data",
        );
        m.num_or("front_t3", interp(&front, 2.98 - off), "front not recorded at T = 2.98");
        let tau_off = off / 2f64.sqrt();
        m.num_or(
            "column_rms",
            rms_rel(&column, &column_data, tau_off, 2.5, false),
            "column not recorded over τ ≤ 2.5",
        );
        m.note(format!(
            "fitted clock offset ΔT = {off:+.3}: the simulated front is compared at T − ΔT"
        ));
        let shifted: Vec<(f64, f64)> = front
            .iter()
            .map(|&(t, z)| (t + off, z))
            .filter(|p| p.0 <= 3.5)
            .collect();
        let ritter: Vec<(f64, f64)> = (0..=35).map(|i| (0.1 * i as f64, 1.0 + 0.2 * i as f64)).collect();
        ctx.plot(
            &mut m,
            "front",
            "Dam break: surge front",
            "T = t √(2g/a)",
            "Z = x/a",
            &[
                Series {
                    name: format!("plunge, shifted by ΔT = {off:+.3}"),
                    points: shifted,
                    style: SeriesStyle::Line,
                },
                Series {
                    name: "Martin & Moyce (1952)".into(),
                    points: front_data.clone(),
                    style: SeriesStyle::Markers,
                },
                Series {
                    name: "Ritter: Z = 1 + 2T".into(),
                    points: ritter,
                    style: SeriesStyle::Line,
                },
            ],
            "Surge front against Martin & Moyce's data and Ritter's bound",
        )?;
    }
    let excess = front
        .iter()
        .filter(|p| p.0 <= 3.3)
        .map(|&(t, z)| z - (1.0 + 2.0 * t))
        .fold(f64::NEG_INFINITY, f64::max);
    m.num_or(
        "ritter_excess",
        excess.is_finite().then_some(excess),
        "no front recorded",
    );
    Ok(m)
}

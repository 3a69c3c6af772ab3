//! Still water over the 1:15 beach: spurious speed and level.

use super::record;
use crate::io::plot::{Series, SeriesStyle};
use crate::validation::data::mean_over;
use crate::validation::{Ctx, Measured, ValidationError};

fn max_over(pts: &[(f64, f64)], from: f64, to: f64) -> Option<f64> {
    let v = pts
        .iter()
        .filter(|p| p.0 >= from && p.0 <= to)
        .map(|p| p.1)
        .fold(f64::NAN, f64::max);
    v.is_finite().then_some(v)
}

/// Runs the still flume and measures the spurious speed and levels.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let out = ctx.run("case.toml", &[], "flume")?;
    let mut m = Measured::default();
    m.note(out.ending("flume"));
    let (d, g): (f64, f64) = (0.5, 9.81);
    let dx = out.case.numerics.dx;
    let end = out.case.end_time;
    let why = out.missing_at(end);
    let ok = why.is_none();
    let why = why.unwrap_or_default();
    let u = record(&out.probes, "u_max");
    let t0 = 5.0 * (d / g).sqrt();
    m.num_or("u_max", max_over(&u, t0, end).filter(|_| ok), &why);
    let early = max_over(&u, 0.2 * end, 0.4 * end);
    let late = max_over(&u, 0.8 * end, end);
    m.num_or("growth", early.zip(late).filter(|_| ok).map(|(a, b)| b / a), &why);
    for (key, col) in [("level_flat", "eta_2_5"), ("level_beach", "eta_10")] {
        let eta = mean_over(&record(&out.probes, col), end - 1.0, end);
        m.num_or(key, eta.filter(|_| ok).map(|z| (z - d).abs() / dx), &why);
    }
    ctx.plot(
        &mut m,
        "speed",
        "Still water over a 1:15 beach",
        "t (s)",
        "largest fluid speed (m/s)",
        &[
            Series {
                name: "plunge".into(),
                points: u,
                style: SeriesStyle::Line,
            },
            Series {
                name: "limit 0.01 √(g d)".into(),
                points: vec![(0.0, 0.01 * (g * d).sqrt()), (end, 0.01 * (g * d).sqrt())],
                style: SeriesStyle::Line,
            },
        ],
        "Largest fluid speed of water at rest over the beach",
    )?;
    Ok(m)
}

//! Regular waves from a sinusoidal piston in a flat flume against linear wavemaker theory
//! (Biésel's H/S), with the mean water level and the wave period.

use super::record;
use crate::case::schema::Motion;
use crate::io::plot::{Series, SeriesStyle};
use crate::validation::{Ctx, Measured, ValidationError};

/// Still-water depth d (m) of `validation/regular_waves/case.toml`.
const D: f64 = 0.5;
/// Length of its flume, piston at rest to the far wall (m).
const FLUME: f64 = 7.0;
/// The gauges: probe column, measured key suffix and distance from the piston (m).
const GAUGES: [(&str, &str, f64); 3] = [("eta_3d", "3d", 1.5), ("eta_4d", "4d", 2.0), ("eta_5d", "5d", 2.5)];
/// Periods of the piston's start-up ramp.
const RAMP_PERIODS: f64 = 2.0;

/// The wavenumber k of ω² = g k tanh(k d), by Newton from the deep-water value.
fn wavenumber(omega: f64, g: f64, d: f64) -> f64 {
    let mut k = omega * omega / g;
    for _ in 0..50 {
        let t = (k * d).tanh();
        let f = g * k * t - omega * omega;
        let df = g * t + g * k * d * (1.0 - t * t);
        k -= f / df;
    }
    k
}

/// The zero up-crossing waves of `pts` that lie wholly in `[from, to]`: (height, period) each,
/// and the mean of the record over them.
fn up_crossing_waves(pts: &[(f64, f64)], from: f64, to: f64) -> (Vec<(f64, f64)>, Option<f64>) {
    let inside: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.0 >= from && p.0 <= to).collect();
    let mut ups = Vec::new();
    for (i, w) in inside.windows(2).enumerate() {
        if w[0].1 < 0.0 && w[1].1 >= 0.0 {
            let f = -w[0].1 / (w[1].1 - w[0].1);
            ups.push((w[0].0 + f * (w[1].0 - w[0].0), i + 1));
        }
    }
    let mut waves = Vec::new();
    for u in ups.windows(2) {
        let seg = &inside[u[0].1..u[1].1];
        let hi = seg.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let lo = seg.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        waves.push((hi - lo, u[1].0 - u[0].0));
    }
    let mean = match (ups.first(), ups.last()) {
        (Some(a), Some(b)) if b.1 > a.1 => {
            let seg = &inside[a.1..b.1];
            Some(seg.iter().map(|p| p.1).sum::<f64>() / seg.len() as f64)
        }
        _ => None,
    };
    (waves, mean)
}

/// Runs `validation/regular_waves/case.toml` and measures the wave height, period and mean
/// level at the gauges.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let out = ctx.run("case.toml", &[], "flume")?;
    let mut m = Measured::default();
    m.note(out.ending("flume"));
    let c = &out.case;
    let g = c.physics.gravity[1].abs();
    let Some((amplitude, period)) = c.walls.iter().find_map(|w| match w.motion {
        Motion::Sine { amplitude, period, .. } => Some((amplitude, period)),
        _ => None,
    }) else {
        return Err(ValidationError::Case(
            "validation/regular_waves/case.toml: no sine piston".into(),
        ));
    };
    let stroke = 2.0 * amplitude.abs();
    let omega = 2.0 * std::f64::consts::PI / period;
    let k = wavenumber(omega, g, D);
    let kd = k * D;
    let cg = 0.5 * (1.0 + 2.0 * kd / (2.0 * kd).sinh()) * omega / k;
    let biesel = 2.0 * ((2.0 * kd).cosh() - 1.0) / ((2.0 * kd).sinh() + 2.0 * kd);
    m.note(format!(
        "Linear theory: kd = {kd:.4}, L = {:.4} m, c_g = {cg:.4} m/s, H/S = {biesel:.4}.",
        2.0 * std::f64::consts::PI / k
    ));
    let mut series = Vec::new();
    for (col, key, x) in GAUGES {
        let raw = record(&out.probes, col);
        let still = raw.first().map(|p| p.1).unwrap_or(f64::NAN);
        let eta: Vec<(f64, f64)> = raw.iter().map(|&(t, z)| (t, z - still)).collect();
        let from = RAMP_PERIODS * period + x / cg;
        let to = ((2.0 * FLUME - x) / cg).min(c.end_time);
        let why = out.missing_at(to).unwrap_or_default();
        let (waves, mean) = up_crossing_waves(&eta, from, to);
        let ok = why.is_empty() && waves.len() >= 2;
        let why = if why.is_empty() && !ok {
            format!("fewer than 2 whole waves in {from:.2}–{to:.2} s")
        } else {
            why
        };
        let n = waves.len() as f64;
        let h = waves.iter().map(|w| w.0).sum::<f64>() / n;
        let t = waves.iter().map(|w| w.1).sum::<f64>() / n;
        m.num_or(&format!("hs_{key}"), Some(h / stroke).filter(|_| ok), &why);
        if key == "3d" {
            m.num_or("mean_level_3d", mean.map(|v| 1000.0 * v).filter(|_| ok), &why);
            m.num_or("period_3d", Some(t).filter(|_| ok), &why);
        }
        if ok {
            m.note(format!(
                "{col}: {} waves in {from:.2}–{to:.2} s, H = {:.2} mm, T = {t:.4} s",
                waves.len(),
                1000.0 * h
            ));
        }
        series.push(Series {
            name: format!("η at x = {x} m, plunge"),
            points: eta.iter().map(|&(t, e)| (t, e / stroke)).collect(),
            style: SeriesStyle::Line,
        });
        if key == "3d" {
            series.push(Series {
                name: "linear theory crest/trough ±H/2S".into(),
                points: vec![
                    (from, 0.5 * biesel),
                    (to, 0.5 * biesel),
                    (f64::NAN, f64::NAN),
                    (from, -0.5 * biesel),
                    (to, -0.5 * biesel),
                ],
                style: SeriesStyle::Line,
            });
        }
    }
    ctx.plot(&mut m, "gauges", "Regular waves from a piston", "t (s)", "η / S", &series, "Free-surface records at 3 d, 4 d and 5 d from the piston over the stroke, and linear wavemaker theory's ±H/2S over the 3 d gauge's measuring window.")?;
    Ok(m)
}

//! Lobovsky et al. (2014) dam break: water levels, fronts and wall pressure.

use super::record;
use crate::io::plot::{Series, SeriesStyle};
use crate::validation::data::{first_crossing, interp, median_over};
use crate::validation::{Ctx, Measured, ValidationError};

/// Runs the dam break and compares it with the experiment.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let levels = ctx.entry.table("levels.csv")?;
    let pressure = ctx.entry.table("pressure.csv")?;
    let ensemble = ctx.entry.table("sensor2_ensemble.csv")?;
    let out = ctx.run("case.toml", &[], "tank")?;
    let mut m = Measured::default();
    m.note(out.ending("tank"));
    let (g, h): (f64, f64) = (9.81, 0.3);
    let ts = (g / h).sqrt();
    let rho_g_h = out.case.physics.density * g * h;
    let scaled = |col: &str, s: f64| -> Vec<(f64, f64)> {
        record(&out.probes, col).iter().map(|&(t, v)| (t * ts, v / s)).collect()
    };
    let t_reached = out.time * ts;
    let stopped = |t_star: f64| -> String {
        out.missing_at(t_star / ts)
            .unwrap_or_else(|| format!("the run ends at t* = {t_reached:.2}, before t* = {t_star}"))
    };
    let mut level_curves = Vec::new();
    for (i, (arrival_ref, key)) in [(None, "h1"), (Some(1.04), "h2"), (Some(1.68), "h3"), (Some(2.18), "h4")]
        .iter()
        .enumerate()
    {
        let sim = scaled(key, h);
        let data = levels.pairs("t_star", key);
        if arrival_ref.is_some() {
            let a = first_crossing(&sim, 0.02, 0.0);
            m.num_or(
                &format!("arrival_{key}"),
                a,
                &stopped(arrival_ref.unwrap_or(0.0) + 0.15),
            );
        }
        let t_max = 6.0f64.min(t_reached);
        let errs: Vec<f64> = data
            .iter()
            .filter(|p| p.0 <= t_max)
            .filter_map(|&(t, v)| interp(&sim, t).map(|s| (s - v).powi(2)))
            .collect();
        // A gauge is judged only once the front has reached it in the data.
        let reached = data.iter().any(|p| p.0 <= t_max && p.1 > 0.02);
        if errs.is_empty() || !reached {
            m.missing(&format!("level_{key}"), &stopped(6.0));
        } else {
            m.num(
                &format!("level_{key}"),
                (errs.iter().sum::<f64>() / errs.len() as f64).sqrt(),
            );
        }
        let off = i as f64 * 0.0;
        level_curves.push(Series {
            name: format!("plunge {}", key.to_uppercase()),
            points: sim.iter().step_by(10).map(|&(t, v)| (t, v + off)).collect(),
            style: SeriesStyle::Line,
        });
        level_curves.push(Series {
            name: format!("data {}", key.to_uppercase()),
            points: data,
            style: SeriesStyle::Markers,
        });
    }
    ctx.plot(
        &mut m,
        "levels",
        "Lobovsky et al. (2014): water levels",
        "t* = t √(g/H)",
        "h* = h/H",
        &level_curves,
        "Water levels at H1–H4 against the experiment",
    )?;
    let p1 = scaled("p1", rho_g_h);
    let p2 = scaled("p2", rho_g_h);
    if t_reached >= 2.6 {
        m.num_or(
            "onset_p1",
            first_crossing(&p1, 0.1, 1.5),
            "sensor 1 never reads p* > 0.1",
        );
    } else {
        m.missing("onset_p1", &stopped(2.6));
    }
    let peak = |p: &[(f64, f64)]| {
        p.iter()
            .filter(|q| q.0 >= 2.0 && q.0 <= 3.5)
            .map(|q| q.1)
            .fold(f64::NAN, f64::max)
    };
    if t_reached >= 3.5 {
        m.num("peak_p1", peak(&p1));
        m.num("peak_p2", peak(&p2));
    } else {
        m.missing("peak_p1", &stopped(3.5));
        m.missing("peak_p2", &stopped(3.5));
    }
    let data_p2 = pressure.pairs("t_star", "p2");
    if t_reached >= 5.5 {
        let ratio = median_over(&p2, 3.5, 5.5)
            .zip(median_over(&data_p2, 3.5, 5.5))
            .map(|(a, b)| a / b);
        m.num_or("plateau_p2", ratio, "no samples over t* 3.5–5.5");
    } else {
        m.missing("plateau_p2", &stopped(5.5));
    }
    ctx.plot(
        &mut m,
        "pressure",
        "Lobovsky et al. (2014): wall pressure at sensor 2 (15 mm)",
        "t* = t √(g/H)",
        "p* = p/(ρ g H)",
        &[
            Series {
                name: "plunge".into(),
                points: p2.iter().copied().filter(|p| p.0 >= 1.5).collect(),
                style: SeriesStyle::Line,
            },
            Series {
                name: "one run (peak event 5)".into(),
                points: data_p2.into_iter().filter(|p| p.0 >= 1.5).collect(),
                style: SeriesStyle::Line,
            },
            Series {
                name: "ensemble median".into(),
                points: ensemble
                    .pairs("t_star", "p50")
                    .into_iter()
                    .filter(|p| p.0 >= 1.5)
                    .step_by(3)
                    .collect(),
                style: SeriesStyle::Markers,
            },
        ],
        "Pressure at sensor 2 against one experimental run and the ensemble median",
    )?;
    Ok(m)
}

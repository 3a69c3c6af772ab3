//! Grilli et al. (1994): a solitary wave H/h0 = 0.2 shoaling on a 1:34.7 beach, crest height
//! and arrival time at five gauges on the slope against the laboratory records.

use super::record;
use crate::io::plot::{Series, SeriesStyle};
use crate::validation::data::peak;
use crate::validation::{Ctx, Measured, ValidationError};

/// Still-water depth h0 (m) of `validation/grilli_1994/case.toml`.
const H0: f64 = 0.44;
/// t* of the crest at gauge 0 in the records' clock (ptha's alignment).
const T_STAR_G0: f64 = 13.75;
/// The gauges on the slope: probe column and gauge number in `gauges.csv`.
const GAUGES: [(&str, f64); 5] = [("g1", 1.0), ("g3", 3.0), ("g5", 5.0), ("g7", 7.0), ("g9", 9.0)];
/// The t* window in which each gauge's crest is sought.
const WINDOW: (f64, f64) = (30.0, 48.0);

/// Runs `validation/grilli_1994/case.toml`, aligns its clock on the crest at gauge 0 and
/// compares the crests at g1 … g9 with `gauges.csv`.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let out = ctx.run("case.toml", &[], "flume")?;
    let mut m = Measured::default();
    m.note(out.ending("flume"));
    let g = out.case.physics.gravity[1].abs();
    let t_unit = (H0 / g).sqrt();
    let eta = |col: &str| -> Vec<(f64, f64)> {
        record(&out.probes, col)
            .into_iter()
            .map(|(t, z)| (t, (z - H0) / H0))
            .collect()
    };
    let g0 = eta("g0");
    // The crest at gauge 0 passes within the first 6 s (about 3.5 s at h0/dx = 20).
    let crest0 = peak(&g0, 0.0, 6.0).filter(|p| p.0 < 5.9);
    let why0 = out
        .missing_at(6.0)
        .unwrap_or_else(|| "no crest at gauge 0 before t = 6 s".into());
    m.num_or("peak_g0", crest0.map(|p| p.1), &why0);
    let Some((t0, _)) = crest0 else {
        for (name, _) in GAUGES {
            m.missing(&format!("peak_{name}"), &why0);
            m.missing(&format!("arrival_{name}"), &why0);
        }
        return Ok(m);
    };
    m.note(format!(
        "Clock: the crest passes gauge 0 at t = {t0:.3} s, taken as t* = {T_STAR_G0}."
    ));
    let star = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
        pts.iter().map(|&(t, e)| ((t - t0) / t_unit + T_STAR_G0, e)).collect()
    };
    let reference = ctx.entry.table("gauges.csv")?;
    let gauge0 = ctx.entry.table("gauge0.csv")?;
    let mut series = vec![
        Series {
            name: "gauge 0, Grilli et al. (1994)".into(),
            points: gauge0.pairs("t_star", "eta_over_h0"),
            style: SeriesStyle::Markers,
        },
        Series {
            name: "gauge 0, plunge".into(),
            points: star(&g0),
            style: SeriesStyle::Line,
        },
    ];
    // The record must reach the window's end in the aligned clock.
    let t_end = t0 + (WINDOW.1 - T_STAR_G0) * t_unit;
    let why = out.missing_at(t_end).unwrap_or_default();
    for (name, number) in GAUGES {
        let rec = star(&eta(name));
        let crest = peak(&rec, WINDOW.0, WINDOW.1).filter(|_| why.is_empty());
        m.num_or(&format!("peak_{name}"), crest.map(|p| p.1), &why);
        m.num_or(&format!("arrival_{name}"), crest.map(|p| p.0), &why);
        series.push(Series {
            name: format!("{name}, data"),
            points: reference.filter_eq("gauge", number).pairs("t_star", "eta_over_h0"),
            style: SeriesStyle::Markers,
        });
        series.push(Series {
            name: format!("{name}, plunge"),
            points: rec
                .into_iter()
                .filter(|p| p.0 >= WINDOW.0 - 4.0 && p.0 <= WINDOW.1)
                .collect(),
            style: SeriesStyle::Line,
        });
    }
    ctx.plot(&mut m, "gauges", "Grilli et al. (1994), H/h0 = 0.2, slope 1:34.7", "t* = t / √(h0/g)", "η / h0", &series, "Free-surface records at gauge 0 (clock alignment) and gauges g1, g3, g5, g7, g9 on the slope: laboratory (markers) and plunge (lines).")?;
    Ok(m)
}

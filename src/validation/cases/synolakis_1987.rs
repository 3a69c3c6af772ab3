//! Synolakis (1987): the maximum runup of a breaking solitary wave H/d = 0.3 on a 1:19.85
//! beach against the Caltech laboratory runup.

use super::record;
use crate::io::plot::{Series, SeriesStyle};
use crate::validation::data::peak;
use crate::validation::{Ctx, Measured, ValidationError, Value};

/// Still-water depth d (m) of `validation/synolakis_1987/case.toml`.
const D: f64 = 0.2;

/// Runs `validation/synolakis_1987/case.toml` and measures the generated height and the
/// maximum runup.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let out = ctx.run("case.toml", &[], "beach")?;
    let mut m = Measured::default();
    m.note(out.ending("beach"));
    let g = out.case.physics.gravity[1].abs();
    let t_unit = (D / g).sqrt();
    // The crest passes 5 d within the first 3 s (about 1.8 s at d/dx = 20).
    let inc = record(&out.probes, "eta_5d");
    let crest = peak(&inc, 0.0, 3.0).filter(|p| p.0 < 2.95);
    let why_inc = out
        .missing_at(3.0)
        .unwrap_or_else(|| "no crest at 5 d before t = 3 s".into());
    m.num_or("incident_height", crest.map(|p| (p.1 - D) / D), &why_inc);
    let runup: Vec<(f64, f64)> = record(&out.probes, "runup")
        .into_iter()
        .map(|(t, z)| (t / t_unit, (z - D) / D))
        .collect();
    // The maximum must come at least 2 time units before the end of the run: a record still
    // rising at its end (or a stopped run) has not reached it.
    let why = out.missing_at(out.case.end_time).unwrap_or_default();
    let max = runup.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1));
    let last = runup.last().map(|p| p.0).unwrap_or(0.0);
    let r = max.filter(|p| why.is_empty() && p.0 < last - 2.0);
    let why = if why.is_empty() && r.is_none() {
        "the runup was still rising at the end of the run".to_string()
    } else {
        why
    };
    m.num_or("runup_lab", r.map(|p| p.1), &why);
    m.num_or("runup_fit", r.map(|p| p.1), &why);
    if let Some(&(_, z0)) = runup.first() {
        m.note(format!(
            "At rest the runup probe reads (z − d)/d = {z0:.4}: the highest particle centre on the beach lies below the still-water line by about half a spacing."
        ));
    }
    if let Some((t, v)) = r {
        m.note(format!("Maximum runup R/d = {v:.4} at t = {:.3} s.", t * t_unit));
    }
    let lab = ctx
        .spec
        .rows
        .iter()
        .find(|r| r.key == "runup_lab")
        .and_then(|r| match r.reference {
            Value::Num(v) => Some(v),
            Value::Text(_) => None,
        })
        .unwrap_or(f64::NAN);
    let (t_lo, t_hi) = (runup.first().map(|p| p.0).unwrap_or(0.0), last);
    let series = [
        Series {
            name: "runup (R − d)/d, plunge".into(),
            points: runup.clone(),
            style: SeriesStyle::Line,
        },
        Series {
            name: format!("laboratory maximum, R/d = {lab}"),
            points: vec![(t_lo, lab), (t_hi, lab)],
            style: SeriesStyle::Line,
        },
    ];
    ctx.plot(&mut m, "runup", "Synolakis (1987), H/d = 0.3, slope 1:19.85", "t / √(d/g)", "(z_runup − d) / d", &series, "Highest z of the fluid on the beach above the still-water level against time, and the laboratory maximum runup.")?;
    Ok(m)
}

//! Hydrostatic tank: the pressure profile, the surface's drift and the spurious speed.

use super::record;
use crate::validation::data::mean_over;
use crate::validation::{Ctx, Measured, ValidationError};

/// Runs `validation/hydrostatic/case.toml` and compares its pressure probes with
/// ρ0 g (H − z).
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let out = ctx.run("case.toml", &[], "tank")?;
    let mut m = Measured::default();
    m.note(out.ending("tank"));
    let c = &out.case;
    let (g, rho0, depth): (f64, f64, f64) = (9.81, c.physics.density, 0.5);
    let t_end = out.time;
    let window = 5.0 * (depth / g).sqrt();
    let why = out.missing_at(c.end_time).unwrap_or_default();
    for (key, col, z) in [
        ("p_bottom", "p_0", 0.0),
        ("p_quarter", "p_1", 0.125),
        ("p_half", "p_2", 0.25),
        ("p_three_quarters", "p_3", 0.375),
        ("p_wall", "p_wall", 0.125),
    ] {
        let mean = mean_over(&record(&out.probes, col), t_end - window, t_end);
        let v = if why.is_empty() {
            mean.map(|p| p / (rho0 * g * (depth - z)))
        } else {
            None
        };
        m.num_or(key, v, &why);
    }
    let eta = record(&out.probes, "surface").last().map(|p| p.1);
    m.num_or(
        "surface_drift",
        eta.filter(|_| why.is_empty())
            .map(|e| (e - depth).abs() / c.numerics.dx),
        &why,
    );
    let late = record(&out.probes, "u_max")
        .into_iter()
        .filter(|p| p.0 >= window)
        .map(|p| p.1)
        .fold(f64::NAN, f64::max);
    m.num_or("u_max", Some(late).filter(|_| why.is_empty()), &why);
    Ok(m)
}

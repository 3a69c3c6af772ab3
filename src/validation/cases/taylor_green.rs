//! Taylor–Green vortex at Re = 100: the decay rate against −8π²/Re.

use crate::analytic::{fit_decay_rate, TaylorGreen, TAYLOR_GREEN_RE100};
use crate::io::plot::{Series, SeriesStyle};
use crate::validation::{Ctx, Measured, Size, ValidationError};

/// The vortex of `case.toml`: U = 1 m/s, L = 1 m, ν = 0.01 m²/s.
const TG: TaylorGreen = TAYLOR_GREEN_RE100;

/// The amplitude record `(t, a)` and why the run stopped, if it did.
type Record = (Vec<(f64, f64)>, Option<String>);

/// Steps the vortex with `extra` overrides; returns the amplitude record.
fn decay(ctx: &mut Ctx, extra: &[String]) -> Result<Record, ValidationError> {
    let (c, mut sim) = ctx.build("case.toml", extra)?;
    TG.initialise(&mut sim, c.numerics.dx);
    sim.rebuild_neighbours();
    let mut samples = vec![(0.0, TG.amplitude(&sim))];
    let mut steps = 0u64;
    let mut stopped = None;
    while sim.time < c.end_time - 1e-12 {
        if let Err(e) = sim.advance() {
            stopped = Some(format!("unstable at t = {:.3} s: {e}", sim.time));
            break;
        }
        steps += 1;
        samples.push((sim.time, TG.amplitude(&sim)));
    }
    ctx.add_work(steps as f64 * sim.particles.len() as f64);
    Ok((samples, stopped))
}

/// Runs the vortex with δ⁺ shifting and (full size) with the default scheme.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let mut m = Measured::default();
    let b = TG.decay_rate();
    let mut variants = vec![("shifting", vec![r#"numerics.shifting={kind="delta_plus"}"#.to_string()])];
    if ctx.size == Size::Full {
        variants.push(("default", Vec::new()));
    }
    let mut curves = Vec::new();
    for (name, extra) in variants {
        ctx.progress(&format!("  taylor_green: {name}"));
        let (samples, stopped) = decay(ctx, &extra)?;
        let &(t_end, a_end) = samples.last().unwrap_or(&(0.0, f64::NAN));
        match stopped {
            Some(why) => {
                m.missing(&format!("rate_{name}"), &why);
                m.missing(&format!("amp_{name}"), &why);
            }
            None => {
                m.num(&format!("rate_{name}"), fit_decay_rate(&samples, 0.2 * t_end) / b);
                m.num(&format!("amp_{name}"), a_end / (b * t_end).exp());
            }
        }
        let stride = (samples.len() / 400).max(1);
        curves.push(Series {
            name: format!("plunge, {name}"),
            points: samples.iter().step_by(stride).copied().collect(),
            style: SeriesStyle::Line,
        });
    }
    let t_end = ctx.case("case.toml", &[])?.end_time;
    curves.push(Series {
        name: "e^{bt}".into(),
        points: (0..=40)
            .map(|i| {
                let t = t_end * i as f64 / 40.0;
                (t, (b * t).exp())
            })
            .collect(),
        style: SeriesStyle::Markers,
    });
    ctx.plot(
        &mut m,
        "decay",
        "Taylor–Green vortex, Re = 100",
        "t (s)",
        "amplitude (m/s)",
        &curves,
        "Vortex amplitude against the exact decay e^{bt}",
    )?;
    Ok(m)
}

//! Poiseuille and Couette flows (Morris, Fox & Zhu 1997) against their series solutions, for
//! every kernel at h = 1.3 dx and 1.5 dx.

use crate::case::schema::ViscousOperator;
use crate::io::plot::{Series, SeriesStyle};
use crate::kernel::Kernel;
use crate::particles::Kind;
use crate::physics::viscous_lattice;
use crate::simulation::Simulation;
use crate::validation::{fmt_num, Ctx, Measured, ValidationError};
use std::f64::consts::PI;

/// Plate spacing L (m), kinematic viscosity ν (m²/s), body force F (m/s²), plate speed V0 (m/s).
const L: f64 = 1e-3;
const NU: f64 = 1e-6;
const F: f64 = 1e-4;
const V0: f64 = 1.25e-5;

/// Poiseuille flow from rest: `u(z, t) = F z (L − z)/(2ν) − Σ_n 4 F L²/(ν π³ (2n+1)³)
/// sin((2n+1) π z/L) exp(−(2n+1)² π² ν t/L²)`.
pub fn poiseuille(z: f64, t: f64) -> f64 {
    poiseuille_with(z, t, NU)
}

/// [`poiseuille`] for the viscosity `nu` (m²/s).
pub fn poiseuille_with(z: f64, t: f64, nu: f64) -> f64 {
    let mut u = F * z * (L - z) / (2.0 * nu);
    for n in 0..200 {
        let m = (2 * n + 1) as f64;
        u -= 4.0 * F * L * L / (nu * PI.powi(3) * m.powi(3))
            * (m * PI * z / L).sin()
            * (-m * m * PI * PI * nu * t / (L * L)).exp();
    }
    u
}

/// Couette flow from rest, the upper plate at V0 from t = 0: `u(z, t) = V0 z/L + Σ_{n≥1}
/// 2 V0/(n π) (−1)ⁿ sin(n π z/L) exp(−n² π² ν t/L²)`, for the viscosity `nu` (m²/s).
pub fn couette(z: f64, t: f64, nu: f64) -> f64 {
    let mut u = V0 * z / L;
    for n in 1..400 {
        let k = n as f64;
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        u += 2.0 * V0 / (k * PI) * sign * (k * PI * z / L).sin() * (-k * k * PI * PI * nu * t / (L * L)).exp();
    }
    u
}

/// L2 error of the fluid's u against `exact(z, t)`, over `scale`.
fn l2(sim: &Simulation<2>, exact: &dyn Fn(f64, f64) -> f64, scale: f64) -> f64 {
    let p = &sim.particles;
    let (mut e2, mut n) = (0.0, 0usize);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            e2 += (p.vel[0][i] as f64 - exact(p.pos[1][i], sim.time)).powi(2);
            n += 1;
        }
    }
    (e2 / n.max(1) as f64).sqrt() / scale
}

/// The fluid's u against z, averaged per particle row.
fn profile(sim: &Simulation<2>, dx: f64) -> Vec<(f64, f64)> {
    let p = &sim.particles;
    let rows = (L / dx).round() as usize;
    let mut sum = vec![(0.0, 0usize); rows];
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            let j = ((p.pos[1][i] / dx).floor().max(0.0) as usize).min(rows - 1);
            sum[j].0 += p.vel[0][i] as f64;
            sum[j].1 += 1;
        }
    }
    sum.iter()
        .enumerate()
        .filter(|(_, s)| s.1 > 0)
        .map(|(j, s)| ((j as f64 + 0.5) * dx / L, s.0 / s.1 as f64))
        .collect()
}

/// What a run gives: at each sampling time the L2 error against the solution of its
/// lattice's viscosity and against the series solution itself (or why the run stopped),
/// eq. 23's shear factor λ (1 for the other operators), and the final profile.
struct Sampled {
    lattice: Vec<Result<f64, String>>,
    series: Vec<Result<f64, String>>,
    lambda: f64,
    profile: Vec<(f64, f64)>,
}

/// Steps `file` with `extra` overrides, sampling the L2 error at `times` against
/// `exact(z, t, ν)` at the molecular ν and, with eq. 23, at its lattice viscosity λν
/// (`physics::viscous_lattice::monaghan_shear_factor`).
fn run_flow(
    ctx: &mut Ctx,
    file: &str,
    extra: &[String],
    exact: fn(f64, f64, f64) -> f64,
    scale: f64,
    times: &[f64],
) -> Result<Sampled, ValidationError> {
    let (c, mut sim) = ctx.build(file, extra)?;
    let lambda = if c.numerics.viscous_operator == ViscousOperator::Monaghan {
        let dx = c.numerics.dx;
        crate::with_kernel!(c.numerics.kernel, K => {
            viscous_lattice::monaghan_shear_factor::<K, 2>(&Kernel::<K>::new(c.numerics.h * dx, 2), dx)
        })
    } else {
        1.0
    };
    sim.rebuild_neighbours();
    let (mut lattice, mut series) = (Vec::new(), Vec::new());
    let mut steps = 0u64;
    'outer: for &t in times {
        while sim.time < t - 1e-12 {
            if let Err(e) = sim.advance() {
                let why = format!("unstable at t = {:.4} s: {e}", sim.time);
                while lattice.len() < times.len() {
                    lattice.push(Err(why.clone()));
                    series.push(Err(why.clone()));
                }
                break 'outer;
            }
            steps += 1;
        }
        lattice.push(Ok(l2(&sim, &|z, t| exact(z, t, NU * lambda), scale)));
        series.push(Ok(l2(&sim, &|z, t| exact(z, t, NU), scale)));
    }
    ctx.add_work(steps as f64 * sim.particles.len() as f64);
    Ok(Sampled {
        lattice,
        series,
        lambda,
        profile: profile(&sim, c.numerics.dx),
    })
}

fn record(m: &mut Measured, key: &str, r: &Result<f64, String>) {
    match r {
        Ok(v) => m.num(key, *v),
        Err(why) => m.missing(key, why),
    }
}

/// Runs Poiseuille for each kernel and h, and Couette with the default kernel.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let mut m = Measured::default();
    let mut curves = Vec::new();
    // The quick size runs the default kernel's start-up only; the full size every kernel to
    // the steady state.
    let quick = ctx.size == crate::validation::Size::Quick;
    let transient: &[f64] = if quick {
        &[0.0225, 0.045, 0.1125]
    } else {
        &[0.0225, 0.045, 0.1125, 1.0]
    };
    let kernels: &[&str] = if quick {
        &["quartic"]
    } else {
        &["cubic", "quartic", "quintic", "wendland2"]
    };
    let hs: &[&str] = if quick { &["1.5"] } else { &["1.3", "1.5"] };
    // The paper's operator (eq. 23) for every kernel and h, then Morris' renormalised form (the
    // default).
    for (op, prefix) in [("monaghan", ""), ("morris_renormalised", "morris_")] {
        for &kernel in kernels {
            for &h in hs {
                let extra = vec![
                    format!("numerics.kernel={kernel}"),
                    format!("numerics.h={h}"),
                    format!("numerics.viscous_operator={op}"),
                ];
                let label = format!("{op}, {kernel}, h = {h} dx");
                ctx.progress(&format!("  poiseuille: {label}"));
                let run = run_flow(
                    ctx,
                    "case.toml",
                    &extra,
                    poiseuille_with,
                    F * L * L / (8.0 * NU),
                    transient,
                )?;
                if let Some(e) = run.lattice.get(3) {
                    record(&mut m, &format!("{prefix}steady_{kernel}_{h}"), e);
                }
                if kernel == "quartic" && h == "1.5" {
                    for (k, e) in ["t0225", "t045", "t1125"].iter().zip(&run.lattice) {
                        record(&mut m, &format!("{prefix}transient_{k}"), e);
                    }
                }
                if op == "monaghan" {
                    let off = |e: Option<&Result<f64, String>>| match e {
                        Some(Ok(v)) => fmt_num(*v),
                        _ => "—".to_string(),
                    };
                    m.note(format!(
                        "eq. 23, {kernel}, h = {h} dx: λ = {:.4}; L2 / u_max against the series solution itself {} at t = 1 s \
                         ((1/λ − 1) √(8/15) = {:.4} predicted), against that of λν {}",
                        run.lambda,
                        off(run.series.get(3)),
                        (1.0 / run.lambda - 1.0) * (8.0f64 / 15.0).sqrt(),
                        off(run.lattice.get(3)),
                    ));
                }
                let prof = run.profile;
                curves.push(Series {
                    name: label,
                    points: prof.iter().map(|&(z, u)| (z, u / (F * L * L / (8.0 * NU)))).collect(),
                    style: SeriesStyle::Line,
                });
            }
        }
    }
    let t_prof = transient[transient.len() - 1];
    let exact: Vec<(f64, f64)> = (0..=40)
        .map(|i| {
            let z = i as f64 / 40.0;
            (z, poiseuille(z * L, t_prof) / (F * L * L / (8.0 * NU)))
        })
        .collect();
    curves.push(Series {
        name: "series solution".into(),
        points: exact,
        style: SeriesStyle::Markers,
    });
    ctx.plot(
        &mut m,
        "steady",
        &format!("Poiseuille flow at t = {t_prof} s"),
        "z / L",
        "u / u_max",
        &curves,
        &format!(
            "Poiseuille profiles at t = {t_prof} s (per-row means of the fluid particles) against the series solution"
        ),
    )?;
    ctx.progress("  couette");
    let run = run_flow(ctx, "couette.toml", &[], couette, V0, transient)?;
    record(&mut m, "couette_t1125", &run.series[2]);
    if let Some(e) = run.series.get(3) {
        record(&mut m, "couette_steady", e);
    }
    let prof = run.profile;
    let exact: Vec<(f64, f64)> = (0..=40)
        .map(|i| {
            let z = i as f64 / 40.0;
            (z, couette(z * L, t_prof, NU) / V0)
        })
        .collect();
    ctx.plot(
        &mut m,
        "couette",
        &format!("Couette flow at t = {t_prof} s"),
        "z / L",
        "u / V0",
        &[
            Series {
                name: "plunge".into(),
                points: prof.iter().map(|&(z, u)| (z, u / V0)).collect(),
                style: SeriesStyle::Line,
            },
            Series {
                name: "series solution".into(),
                points: exact,
                style: SeriesStyle::Markers,
            },
        ],
        &format!("Couette profile at t = {t_prof} s against the series solution"),
    )?;
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series reproduce the published values (references §3): Poiseuille v(L/2) =
    /// 2.233e-6 and 8.250e-6 m/s at t = 0.0225 and 0.1125 s; Couette v(L/2) = 3.628e-6 and
    /// v(L/4) = 1.318e-6 m/s at 0.1125 s.
    #[test]
    fn series_solutions_match_the_published_values() {
        assert!((poiseuille(0.5e-3, 0.0225) / 2.233e-6 - 1.0).abs() < 2e-3);
        assert!((poiseuille(0.5e-3, 0.1125) / 8.250e-6 - 1.0).abs() < 2e-3);
        assert!((poiseuille(0.5e-3, 1e3) - 1.25e-5).abs() < 1e-12);
        assert!((couette(0.5e-3, 0.1125, NU) / 3.628e-6 - 1.0).abs() < 2e-3);
        assert!((couette(0.25e-3, 0.1125, NU) / 1.318e-6 - 1.0).abs() < 2e-3);
    }
}

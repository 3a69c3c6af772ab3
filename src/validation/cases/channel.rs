//! Turbulent uniform open-channel flow on a rough bed (references §13), one run a closure:
//! constant ν_T against its parabola, the mixing length and the k model against the rough log
//! law, the bed shear from the momentum balance, the wall function's u* and the bed's k.

use crate::io::plot::{Series, SeriesStyle};
use crate::particles::Kind;
use crate::validation::{Ctx, Measured, Size, ValidationError};

/// Depth h (m), fluid layers across it, bed roughness ξ (m), slope S, von Kármán's κ, g (m/s²),
/// ρ0 (kg/m³).
const DEPTH: f64 = 0.05;
const LAYERS: usize = 16;
const XI: f64 = 1e-3;
const SLOPE: f64 = 3e-3;
const KAPPA: f64 = 0.41;
const G: f64 = 9.81;
const RHO: f64 = 1000.0;

/// The shear velocity √(g h S) (m/s).
fn u_star() -> f64 {
    (G * DEPTH * SLOPE).sqrt()
}

/// The parabola of a constant viscosity `nu` (m²/s): u = (u*²/ν)(y − y²/2h). The case's ν is
/// its ν_T = (κ/6) u* h plus the molecular ν, which the momentum equation adds to it.
fn parabola(y: f64, nu: f64) -> f64 {
    let us = u_star();
    us * us / nu * (y - y * y / (2.0 * DEPTH))
}

/// The rough log law u/u* = (1/κ) ln(y/ξ) + 8.5.
fn log_law(y: f64) -> f64 {
    u_star() * ((y / XI).ln() / KAPPA + 8.5)
}

/// Time-averaged measurements of a channel run.
struct Stats {
    /// Bed shear from the momentum balance (Pa): −(Σ m du/dt − Σ m g_x)/L.
    tau: f64,
    /// Mean u per layer of one spacing (m/s), layer j = the particles with j dx ≤ y < (j+1) dx.
    u: Vec<f64>,
    /// Mean height of the particles of each layer (m), 0 where none visited it: the exact
    /// profile is compared there, not at the layer's centre.
    y: Vec<f64>,
    /// Mean k per layer (m²/s²).
    k: Vec<f64>,
    /// Mean u* of the edge particles (m/s).
    u_star: f64,
}

/// Runs `file` for `case.end_time`, averaging over its last `average` seconds; `Err` with the
/// reason if it went unstable.
fn run_channel(ctx: &mut Ctx, file: &str, average: f64) -> Result<Result<Stats, String>, ValidationError> {
    let (c, mut sim) = ctx.build(file, &[])?;
    let spin_up = c.end_time - average;
    let dx = sim.params.dx;
    let len = sim.params.periodic[0].map_or(1.0, |p| p.1 - p.0);
    let gx = sim.params.gravity[0];
    let n = LAYERS;
    let mut st = Stats {
        tau: 0.0,
        u: vec![0.0; n + 2],
        y: vec![0.0; n + 2],
        k: vec![0.0; n + 2],
        u_star: 0.0,
    };
    let mut counts = vec![0usize; n + 2];
    let (mut samples, mut steps) = (0usize, 0u64);
    while sim.time < c.end_time {
        if let Err(e) = sim.advance() {
            ctx.add_work(steps as f64 * sim.particles.len() as f64);
            return Ok(Err(format!("unstable at t = {:.3} s: {e}", sim.time)));
        }
        steps += 1;
        if sim.time < spin_up {
            continue;
        }
        let p = &sim.particles;
        let (mut ma, mut mg) = (0.0, 0.0);
        let (mut us, mut ne) = (0.0, 0);
        for i in 0..p.len() {
            match p.kind[i] {
                Kind::Fluid => {
                    ma += p.mass[i] * p.acc[0][i];
                    mg += p.mass[i] * gx;
                    let j = ((p.pos[1][i] / dx).floor().max(0.0) as usize).min(n + 1);
                    st.u[j] += p.vel[0][i];
                    st.y[j] += p.pos[1][i];
                    st.k[j] += p.k[i] as f64;
                    counts[j] += 1;
                }
                Kind::Edge => {
                    us += sim.turb.u_star.get(p.id[i] as usize).copied().unwrap_or(0.0);
                    ne += 1;
                }
                Kind::Dummy => {}
            }
        }
        st.tau += -(ma - mg) / len;
        st.u_star += if ne > 0 { us / ne as f64 } else { 0.0 };
        samples += 1;
    }
    ctx.add_work(steps as f64 * sim.particles.len() as f64);
    st.tau /= samples.max(1) as f64;
    st.u_star /= samples.max(1) as f64;
    for j in 0..n + 2 {
        if counts[j] > 0 {
            st.u[j] /= counts[j] as f64;
            st.y[j] /= counts[j] as f64;
            st.k[j] /= counts[j] as f64;
        }
    }
    Ok(Ok(st))
}

/// Largest |u/u_exact − 1| over the visited layers whose mean height has a < y/h < b.
fn profile_error(st: &Stats, exact: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let mut e: f64 = 0.0;
    for j in 0..LAYERS {
        let y = st.y[j];
        if y > 0.0 && y / DEPTH > a && y / DEPTH < b {
            e = e.max((st.u[j] / exact(y) - 1.0).abs());
        }
    }
    e
}

/// The mean profile as `(y/h, u/u*)` over the visited layers.
fn profile(st: &Stats) -> Vec<(f64, f64)> {
    (0..LAYERS)
        .filter(|&j| st.y[j] > 0.0)
        .map(|j| (st.y[j] / DEPTH, st.u[j] / u_star()))
        .collect()
}

/// A closure's key prefix, case file and label.
type Closure = (&'static str, &'static str, &'static str);

/// Runs the three closures and measures their rows.
pub fn run(ctx: &mut Ctx) -> Result<Measured, ValidationError> {
    let mut m = Measured::default();
    // The full size averages the last 5 s of 25 s; the quick one the last 0.25 s of its
    // shorter run (`case.end_time` of the size).
    let average = if ctx.size == Size::Quick { 0.25 } else { 5.0 };
    let us = u_star();
    let tau0 = RHO * G * DEPTH * SLOPE;
    // k of the first layer against u*²(1 − y/h)/√C_μ at its centre.
    let y1 = 0.5 * DEPTH / LAYERS as f64;
    let k1 = us * us * (1.0 - y1 / DEPTH) / 0.09f64.sqrt();
    let mut curves = Vec::new();
    let closures: [Closure; 3] = [
        ("constant", "constant.toml", "constant ν_T"),
        ("mixing_length", "mixing_length.toml", "mixing length"),
        ("k", "k.toml", "k model"),
    ];
    // The constant closure's ν (m²/s): its eddy viscosity plus the molecular ν.
    let nu_constant = {
        let c = ctx.case("constant.toml", &[])?;
        c.turbulence.eddy_viscosity + c.physics.viscosity
    };
    let parabola_of_case = |y: f64| parabola(y, nu_constant);
    for (prefix, file, label) in closures {
        ctx.progress(&format!("  channel: {label}"));
        let st = match run_channel(ctx, file, average)? {
            Ok(st) => st,
            Err(why) => {
                for key in ["bed_shear", "profile", "u_star", "k_first_layer"] {
                    m.missing(&format!("{prefix}_{key}"), &why);
                }
                m.note(format!("{label}: {why}"));
                continue;
            }
        };
        let exact: &dyn Fn(f64) -> f64 = if prefix == "constant" {
            &parabola_of_case
        } else {
            &log_law
        };
        m.num(&format!("{prefix}_bed_shear"), st.tau / tau0);
        m.num(&format!("{prefix}_profile"), profile_error(&st, exact, 0.1, 0.8));
        if prefix != "constant" {
            m.num(&format!("{prefix}_u_star"), st.u_star / us);
        }
        if prefix == "k" {
            m.num("k_first_layer", st.k[0] / k1);
        }
        let mut note = format!(
            "{label}: bed shear {:.4} Pa against ρ g h S = {tau0:.4} Pa, profile max error (0.1 < y/h < 0.8) {:.2} %, (0 < y/h < 1) {:.2} %",
            st.tau,
            100.0 * profile_error(&st, exact, 0.1, 0.8),
            100.0 * profile_error(&st, exact, 0.0, 1.0),
        );
        if prefix != "constant" {
            note += &format!(", u* {:.5} m/s against {us:.5} m/s", st.u_star);
        }
        if prefix == "k" {
            note += &format!(", first layer k {:.4e} m²/s² against {k1:.4e} m²/s²", st.k[0]);
        }
        m.note(note);
        curves.push(Series {
            name: format!("plunge, {label}"),
            points: profile(&st),
            style: SeriesStyle::Markers,
        });
    }
    let line = |name: &str, f: &dyn Fn(f64) -> f64, from: f64| Series {
        name: name.into(),
        points: (0..=100)
            .map(|i| from + (1.0 - from) * i as f64 / 100.0)
            .map(|eta| (eta, f(eta * DEPTH) / us))
            .collect(),
        style: SeriesStyle::Line,
    };
    curves.push(line("parabola of constant ν_T", &parabola_of_case, 0.0));
    curves.push(line("rough log law", &log_law, XI / DEPTH));
    // The figure's axes are u/u* across and y/h up: swap.
    let curves: Vec<Series> = curves
        .into_iter()
        .map(|s| Series {
            points: s.points.into_iter().map(|(a, b)| (b, a)).collect(),
            ..s
        })
        .collect();
    ctx.plot(
        &mut m,
        "profiles",
        "Open-channel flow on a rough bed: time-averaged velocity",
        "u / u*",
        "y / h",
        &curves,
        &format!(
            "Mean u per layer (markers, averaged over the last {average} s) of each closure against its exact profile: the parabola of constant ν_T = 0.0683 u* h (plus the molecular ν) and the rough log law u/u* = (1/κ) ln(y/ξ) + 8.5"
        ),
    )?;
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parabola solves the uniform-flow balance ν u'' = −g S (the body force per unit
    /// mass, u*²/h) with no slip at the bed and no stress at the surface, for the ν it is given.
    #[test]
    fn parabola_solves_the_uniform_flow_balance() {
        let nu = 1.3206e-4;
        let e = 1e-5;
        let u = |y: f64| parabola(y, nu);
        for y in [0.1 * DEPTH, 0.5 * DEPTH, 0.9 * DEPTH] {
            let u2 = (u(y + e) - 2.0 * u(y) + u(y - e)) / (e * e);
            assert!((nu * u2 + G * SLOPE).abs() < 1e-6 * G * SLOPE, "ν u'' = {}", nu * u2);
        }
        assert_eq!(u(0.0), 0.0);
        let slope_at_surface = (u(DEPTH + e) - u(DEPTH - e)) / (2.0 * e);
        assert!(slope_at_surface.abs() < 1e-9, "u'(h) = {slope_at_surface}");
        // Twice the viscosity, half the speed.
        assert!((parabola(0.5 * DEPTH, 2.0 * nu) / u(0.5 * DEPTH) - 0.5).abs() < 1e-12);
    }
}

//! Validation of the density diffusion and particle shifting options on the hydrostatic tank,
//! the dam break and the still beach (docs/validation.md, the validation report).
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo run --release --example pressure_validation -- tank1 0.2 0
//! RAYON_NUM_THREADS=1 cargo run --release --example pressure_validation -- dambreak 0.01 2
//! RAYON_NUM_THREADS=1 cargo run --release --example pressure_validation -- beach 0.05 30
//! OPTS=none,fourtakas cargo run --release --example pressure_validation -- beach 0.025 30
//! SET=numerics.wall_density_floor=true cargo run --release --example pressure_validation -- dambreak 0.02 8
//! ```
//! `SET=key=value,...` overrides keys of the base case before the options are applied;
//! `TAG=name` adds `_name` to the figure's file name (the beach and the dam break).
//! Each prints a markdown table and writes its figures under docs/figures/. The options are
//! the plain scheme, the three density diffusion terms, δ⁺ shifting, and Fourtakas + δ⁺.

use plunge::case;
use plunge::io::plot::{series_png, Series, SeriesStyle};
use plunge::particles::Kind;
use plunge::probes;
use plunge::setup;
use plunge::simulation::Simulation;
use std::path::Path;

fn build(text: &str) -> Simulation<2> {
    let c = case::parse(text, Path::new("validation.toml")).unwrap_or_else(|e| panic!("{e}\n{text}"));
    setup::build(&c).expect("case builds").0
}

/// The options compared: (label, numerics lines). `OPTS=none,fourtakas,...` picks a subset.
fn options() -> Vec<(&'static str, String)> {
    let dd = |k: &str| format!("density_diffusion = {{ kind = \"{k}\", delta = 0.1 }}");
    let sh = "shifting = { kind = \"delta_plus\" }".to_string();
    let all = vec![
        ("none", String::new()),
        ("molteni_colagrossi", dd("molteni_colagrossi")),
        ("antuono", dd("antuono")),
        ("fourtakas", dd("fourtakas")),
        ("delta_plus", sh.clone()),
        ("fourtakas+delta_plus", format!("{}\n{sh}", dd("fourtakas"))),
    ];
    match std::env::var("OPTS") {
        Ok(list) => {
            let want: Vec<&str> = list.split(',').collect();
            all.into_iter().filter(|(l, _)| want.contains(l)).collect()
        }
        Err(_) => all,
    }
}

/// The base case with the `SET=key=value,...` overrides of the environment.
fn with_set(base: String) -> String {
    match std::env::var("SET") {
        Ok(list) => list.split(',').fold(base, |text, kv| {
            case::apply_override(&text, kv).unwrap_or_else(|e| panic!("SET {kv}: {e}"))
        }),
        Err(_) => base,
    }
}

/// Applies the option's numerics lines to a case text as `numerics.key=value` overrides.
fn with_option(base: &str, extra: &str) -> String {
    let mut text = base.to_string();
    for l in extra.lines() {
        let (k, v) = l.split_once(" = ").unwrap();
        text = case::apply_override(&text, &format!("numerics.{k}={v}")).unwrap();
    }
    text
}

fn line(name: &str, points: Vec<(f64, f64)>) -> Series {
    Series {
        name: name.to_string(),
        points,
        style: SeriesStyle::Line,
    }
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt();
    (m, s)
}

/// Hydrostatic tank: 1 m wide, d = 0.5 m, dx = 0.02 m, 4 s. Bottom pressure std after the
/// start-up (t > 1 s), the time-averaged (3–4 s) profile p(z) against ρ g (d − z), max |u|.
fn tank(cfl: f64, viscosity: f64) {
    let (g, d, dx, t_end): (f64, f64, f64, f64) = (9.81, 0.5, 0.02, 4.0);
    println!("\n### Hydrostatic tank, cfl = {cfl}, ν = {viscosity} m²/s, dx = {dx} m, {t_end} s\n");
    println!("| option | bottom p mean (Pa) | bottom p std (Pa) | max \\|p−ρg(d−z)\\|/ρgd | max rel. err. z ≤ d−3dx | max \\|u\\| t>1 s (m/s) | surface − d (dx) | result |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut series = Vec::new();
    for (label, extra) in options() {
        let text = format!(
            r#"
[case]
name = "tank"
end_time = {t_end}
[physics]
viscosity = {viscosity}
[numerics]
dx = {dx}
cfl = {cfl}
{extra}
[turbulence]
model = "none"
[[fluid]]
box = {{ min = [0.0, 0.0], max = [1.0, {d}] }}
[[wall]]
polyline = [[0.0, 0.8], [0.0, 0.0], [1.0, 0.0], [1.0, 0.8]]
"#
        );
        let mut sim = build(&text);
        let depths: Vec<f64> = (0..25).map(|j| (j as f64 + 0.5) * dx).collect();
        let mut prof = vec![0.0; depths.len()];
        let mut nprof = 0;
        let mut bottom = Vec::new();
        let mut sig = Vec::new();
        let mut umax: f64 = 0.0;
        let mut next = 0.0;
        let mut status = "ok".to_string();
        while sim.time < t_end {
            match sim.advance() {
                Ok(info) => {
                    if sim.time > 1.0 {
                        umax = umax.max(info.max_speed);
                    }
                }
                Err(e) => {
                    status = format!("unstable at t = {:.2} s", sim.time);
                    let _ = e;
                    break;
                }
            }
            if sim.time >= next {
                next += 0.01;
                let pb = probes::pressure(&sim, [0.5, 0.0]);
                sig.push((sim.time, pb));
                if sim.time > 1.0 {
                    bottom.push(pb);
                }
                if sim.time > 3.0 {
                    for (k, z) in depths.iter().enumerate() {
                        prof[k] += probes::pressure(&sim, [0.5, *z]);
                    }
                    nprof += 1;
                }
            }
        }
        series.push(line(label, sig));
        if status != "ok" || nprof == 0 {
            println!("| {label} | | | | | | | {status} |");
            continue;
        }
        let rgd = 1000.0 * g * d;
        let (mut e_abs, mut e_rel): (f64, f64) = (0.0, 0.0);
        for (k, z) in depths.iter().enumerate() {
            let p = prof[k] / nprof as f64;
            let exact = 1000.0 * g * (d - z);
            e_abs = e_abs.max((p - exact).abs() / rgd);
            if *z <= d - 3.0 * dx {
                e_rel = e_rel.max((p - exact).abs() / exact);
            }
        }
        let (m, s) = mean_std(&bottom);
        let eta = probes::elevation(&sim, 0.5);
        println!(
            "| {label} | {m:.1} | {s:.1} | {:.2} % | {:.2} % | {umax:.4} | {:+.2} | {status} |",
            100.0 * e_abs,
            100.0 * e_rel,
            (eta - d) / dx
        );
    }
    let name = format!("docs/figures/pressure_tank_cfl{cfl}_nu{viscosity:e}.png");
    series_png(
        Path::new(&name),
        &format!("Hydrostatic tank: bottom pressure (cfl {cfl}, ν {viscosity:e} m²/s)"),
        "t (s)",
        "p (Pa)",
        &series,
    )
    .expect("plot");
    println!("\n![]({})", name.trim_start_matches("docs/"));
}

/// Centred moving average over `2k+1` samples (shorter at the ends).
fn smooth(v: &[f64], k: usize) -> Vec<f64> {
    (0..v.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(k), (i + k + 1).min(v.len()));
            v[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect()
}

/// Dam break (cases/dam_break.toml at dx = `dx`): pressure at the downstream wall near the
/// bottom, (1.6, 0.02) m, every 2 ms, to `t_end` s. Impact time (first sample above 0.1 ρ g H),
/// the late level (mean over the second half of the run, against the hydrostatic level at
/// rest), the same less the hydrostatic pressure of the water column at the wall
/// `ρ g (η − z)` (η the surface one spacing from the wall, so the slosh's phase drops out), the
/// share of dry samples (the probe reads 0) after the impact, and the noise: rms of the signal
/// minus its 21-sample (42 ms) centred moving average after the impact.
fn dambreak(dx: f64, t_end: f64) {
    let base = std::fs::read_to_string("cases/dam_break.toml").expect("cases/dam_break.toml");
    let base = with_set(case::apply_override(&base, &format!("numerics.dx={dx}")).unwrap());
    println!("\n### Dam break, dx = {dx} m, {t_end} s, probe at (1.6, 0.02) m\n");
    println!(
        "| option | impact time (s) | mean p over the second half of the run (Pa) | mean p − ρ g (η − z), second half (Pa) | the same, wet samples only (Pa) | dry samples (%) | noise rms after impact (Pa) | max p (Pa) | result |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    // At rest the 0.6 m × 1.2 m column spreads over the 1.6 m tank: depth 0.45 m.
    println!(
        "(hydrostatic level at rest: ρ g (0.45 − 0.02) = {:.0} Pa)\n",
        1000.0 * 9.81 * (0.45 - 0.02)
    );
    let mut series = Vec::new();
    for (label, extra) in options() {
        let text = with_option(&base, &extra);
        let mut sim = build(&text);
        let (mut t, mut p, mut hyd) = (Vec::new(), Vec::new(), Vec::new());
        let mut next = 0.0;
        let mut status = "ok".to_string();
        let fluid0 = sim.particles.kind.iter().filter(|&&k| k == Kind::Fluid).count();
        let mut removed = 0;
        while sim.time < t_end {
            match sim.advance() {
                Ok(info) => removed += info.removed,
                Err(e) => {
                    status = format!("{e}");
                    break;
                }
            }
            if sim.time >= next {
                next += 0.002;
                t.push(sim.time);
                p.push(probes::pressure(&sim, [1.6, 0.02]));
                // The hydrostatic pressure of the water column at the wall (its surface η one
                // spacing from the wall): what the probe reads when the tank is quasi-static.
                let eta = probes::elevation(&sim, 1.6 - dx);
                hyd.push(1000.0 * 9.81 * (eta - 0.02).max(0.0));
            }
        }
        series.push(line(label, t.iter().cloned().zip(p.iter().cloned()).collect()));
        let thr = 0.1 * 1000.0 * 9.81 * 1.2;
        let Some(k0) = p.iter().position(|&v| v > thr) else {
            println!("| {label} | no impact | | | | | | | {status} |");
            continue;
        };
        let sm = smooth(&p, 10);
        let after: Vec<f64> = (k0..p.len()).map(|i| p[i] - sm[i]).collect();
        let noise = (after.iter().map(|x| x * x).sum::<f64>() / after.len() as f64).sqrt();
        // Late means (second half of the run; NaN if the run stopped before it): the level,
        // the level against the water column above the probe (the slosh's phase drops out),
        // and the same over the samples where the probe is wet (a dry probe reads exactly 0).
        let late_mean = |keep: &dyn Fn(usize) -> bool, value: &dyn Fn(usize) -> f64| {
            let v: Vec<f64> = (0..p.len())
                .filter(|&i| t[i] >= 0.5 * t_end && keep(i))
                .map(value)
                .collect();
            if v.is_empty() {
                f64::NAN
            } else {
                mean_std(&v).0
            }
        };
        let m = late_mean(&|_| true, &|i| p[i]);
        let m_ex = late_mean(&|_| true, &|i| p[i] - hyd[i]);
        let m_wet = late_mean(&|i| p[i] != 0.0, &|i| p[i] - hyd[i]);
        let pmax = p.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let dry = 100.0 * p[k0..].iter().filter(|&&v| v == 0.0).count() as f64 / (p.len() - k0) as f64;
        // The level at rest of the water left in the tank (splashes thrown over a wall are
        // removed: `[domain] remove_outside`).
        let left = 1.0 - removed as f64 / fluid0 as f64;
        let rest = 1000.0 * 9.81 * (0.45 * left - 0.02);
        println!(
            "| {label} | {:.3} | {m:.0} (rest {rest:.0}) | {m_ex:+.0} | {m_wet:+.0} | {dry:.1} | {noise:.0} | {pmax:.0} | {status}, {removed} particles removed |",
            t[k0]
        );
    }
    let tag = std::env::var("TAG").map(|t| format!("_{t}")).unwrap_or_default();
    let name = format!("docs/figures/pressure_dambreak_dx{dx}_t{t_end}{tag}.png");
    series_png(
        Path::new(&name),
        &format!("Dam break: wall pressure at (1.6, 0.02) m, dx = {dx} m"),
        "t (s)",
        "p (Pa)",
        &series,
    )
    .expect("plot");
    println!("\n![]({})", name.trim_start_matches("docs/"));
}

/// Still water over the paper's 1:15 beach (`validation/still_beach/case.toml`: the flume of
/// `cases/issa_violeau_2008.toml` with the piston held still, constant ν_T = 1e-4 m²/s) at `dx`
/// for `t_end` s. Max |u| per 5 s window and over the run against 0.01 √(g d), the free surface
/// at six stations against d (in dx), and near the slope the smallest fluid–fluid spacing
/// (clumping: ≪ dx) and the largest distance from a fluid particle to its nearest edge particle
/// (a void along the slope: ≫ dx).
fn beach(dx: f64, t_end: f64) {
    let (g, d): (f64, f64) = (9.81, 0.5);
    let limit = 0.01 * (g * d).sqrt();
    let base = std::fs::read_to_string("validation/still_beach/case.toml").expect("validation/still_beach/case.toml");
    let base = case::apply_override(&base, &format!("numerics.dx={dx}")).unwrap();
    let base = with_set(case::apply_override(&base, &format!("case.end_time={t_end}")).unwrap());
    println!("\n### Still water over the 1:15 beach (still_beach.toml), dx = {dx} m, {t_end} s\n");
    println!("limit 0.01 √(g d) = {limit:.4} m/s\n");
    println!("| option | max \\|u\\| over the run (m/s) | max \\|u\\| per 5 s (m/s) | surface − d at x = 2.5, 5, 8, 10, 11, 12 m (dx) | near the slope: min fluid spacing / dx, max distance to the bed / dx | result |");
    println!("|---|---|---|---|---|---|");
    let mut series = Vec::new();
    for (label, extra) in options() {
        let text = with_option(&base, &extra);
        let mut sim = build(&text);
        let mut umax: f64 = 0.0;
        let mut windows = vec![0.0f64; (t_end / 5.0).ceil() as usize];
        let mut sig = Vec::new();
        let mut next = 0.0;
        let mut status = "ok".to_string();
        while sim.time < t_end {
            match sim.advance() {
                Ok(info) => {
                    umax = umax.max(info.max_speed);
                    let w = ((sim.time / 5.0) as usize).min(windows.len() - 1);
                    windows[w] = windows[w].max(info.max_speed);
                    if sim.time >= next {
                        next += 0.1;
                        sig.push((sim.time, info.max_speed / limit));
                    }
                }
                Err(e) => {
                    status = format!("{e}");
                    break;
                }
            }
        }
        series.push(line(label, sig));
        let eta: Vec<String> = [2.5, 5.0, 8.0, 10.0, 11.0, 12.0]
            .iter()
            .map(|&x| format!("{:+.2}", (probes::elevation(&sim, x) - d) / dx))
            .collect();
        // Near the slope (x in 5.5..11.5 m, within 2 dx of the bed, below the surface).
        let p = &sim.particles;
        let (mut lo, mut hi): (f64, f64) = (f64::INFINITY, 0.0);
        let s2 = sim.params.support().powi(2);
        for i in 0..p.len() {
            if p.kind[i] != Kind::Fluid {
                continue;
            }
            let (x, z) = (p.pos[0][i], p.pos[1][i]);
            let bed = (x - 5.0) / 15.0;
            if x > 5.5 && x < 11.5 && z - bed < 2.0 * dx && z < d - 3.0 * dx {
                let mut edge: f64 = f64::INFINITY;
                sim.grid
                    .for_each_neighbour(&p.pos, [x, z], p.cell[i] as usize, s2, |b, _, r2| {
                        if b != i && p.kind[b] == Kind::Fluid {
                            lo = lo.min(r2.sqrt());
                        } else if p.kind[b] == Kind::Edge {
                            edge = edge.min(r2.sqrt());
                        }
                    });
                hi = hi.max(edge);
            }
        }
        let (lo, hi) = (lo / dx, hi / dx);
        let w: Vec<String> = windows.iter().map(|v| format!("{v:.4}")).collect();
        println!(
            "| {label} | {umax:.4} | {} | {} | {lo:.3} / {hi:.3} | {status} |",
            w.join(", "),
            eta.join(", ")
        );
    }
    // `TAG=...` names the figure of a variant (e.g. with `SET` overrides) beside the default's.
    let tag = std::env::var("TAG").map(|t| format!("_{t}")).unwrap_or_default();
    let name = format!("docs/figures/pressure_beach_dx{dx}_t{t_end}{tag}.png");
    series_png(
        Path::new(&name),
        &format!("Still water over the 1:15 beach: max |u| / (0.01 √(gd)), dx = {dx} m"),
        "t (s)",
        "max |u| / (0.01 √(gd))",
        &series,
    )
    .expect("plot");
    println!("\n![]({})", name.trim_start_matches("docs/"));
}

fn main() {
    // Drive the time loop from inside the pool: from the main thread every parallel loop of a
    // step is a hand-over to the workers, about 12 × slower on a loaded machine
    // (docs/performance.md).
    rayon::ThreadPoolBuilder::new()
        .build()
        .expect("thread pool")
        .install(run);
}

fn run() {
    let what = std::env::args().nth(1).unwrap_or_default();
    std::fs::create_dir_all("docs/figures").ok();
    match what.as_str() {
        "tank" => {
            for (cfl, nu) in [(0.4, 0.0), (0.2, 1e-4), (0.2, 0.0)] {
                tank(cfl, nu);
            }
        }
        "dambreak" => {
            let a: Vec<f64> = std::env::args().skip(2).map(|s| s.parse().unwrap()).collect();
            dambreak(a.first().copied().unwrap_or(0.02), a.get(1).copied().unwrap_or(1.0));
        }
        "beach" => {
            let a: Vec<f64> = std::env::args().skip(2).map(|s| s.parse().unwrap()).collect();
            beach(a.first().copied().unwrap_or(0.05), a.get(1).copied().unwrap_or(30.0));
        }
        "tank1" => {
            let a: Vec<f64> = std::env::args().skip(2).map(|s| s.parse().unwrap()).collect();
            tank(a[0], a[1]);
        }
        _ => eprintln!("usage: pressure_validation tank | tank1 CFL NU | dambreak [DX T] | beach [DX T]   (OPTS=none,fourtakas,... picks options)"),
    }
    let _ = Kind::Fluid;
}

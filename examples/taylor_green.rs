//! Taylor–Green vortex at Re = 100 (docs/validation.md, case `taylor_green`): a doubly periodic 1 m
//! box, U = 1 m/s, ν = 0.01 m²/s, no gravity, no walls (`plunge::analytic::TaylorGreen`). Runs to
//! `T` and prints, ten times, the vortex amplitude (the least-squares projection of the particle
//! velocities on the analytic shape) against U e^{bt}, then the decay rate fitted to ln amplitude
//! over [T/5, T] against b = −8π²/Re = −0.7896 1/s.
//!
//! ```text
//! cargo run --release --example taylor_green -- [N] [T] [key=value ...]
//! ```
//!
//! N particles per side (default 50), T in s (default 1.0); extra arguments are `--set`
//! overrides of the case (`TaylorGreen::case_text`), e.g.
//! `numerics.shifting={kind="delta_plus"}` or `physics.viscosity=0.0`. With `PM=p` (Pa) the
//! box starts at the mean pressure p (a background pressure). With `WORST=1` it prints, at
//! the end, the 20 particles farthest from the analytic velocity.
use plunge::analytic::{fit_decay_rate, TaylorGreen};
use plunge::case;
use std::path::Path;

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map(|s| s.parse().expect("N")).unwrap_or(50);
    let end: f64 = args.next().map(|s| s.parse().expect("T")).unwrap_or(1.0);
    let tg = TaylorGreen {
        u0: 1.0,
        length: 1.0,
        nu: 0.01,
        rho0: 1000.0,
        mean_pressure: std::env::var("PM")
            .ok()
            .map(|v| v.parse().expect("PM in Pa"))
            .unwrap_or(0.0),
    };
    let mut text = tg.case_text(n, end);
    for s in args {
        text = case::apply_override(&text, &s).expect("override");
    }
    let c = case::parse(&text, Path::new("taylor_green.toml")).expect("case");
    let mut sim = plunge::setup::build(&c).expect("setup").0;
    tg.initialise(&mut sim, c.numerics.dx);
    let b = tg.decay_rate();
    let mut samples = vec![(0.0, tg.amplitude(&sim))];
    let mut next = 0.1 * end;
    println!("N = {n}, {} particles, b = {b:.5} 1/s", sim.particles.len());
    println!("{:>6} {:>10} {:>10} {:>8}", "t (s)", "amplitude", "U e^bt", "error");
    while sim.time < end - 1e-12 {
        if let Err(e) = sim.advance() {
            println!("stopped: {e}");
            break;
        }
        let a = tg.amplitude(&sim);
        samples.push((sim.time, a));
        if sim.time >= next - 1e-12 {
            let exact = (b * sim.time).exp();
            println!(
                "{:6.3} {a:10.5} {exact:10.5} {:+7.2}%",
                sim.time,
                100.0 * (a / exact - 1.0)
            );
            next += 0.1 * end;
        }
    }
    if std::env::var("WORST").is_ok() {
        let p = &sim.particles;
        let a = tg.amplitude(&sim);
        let mut e: Vec<(f64, usize)> = (0..p.len())
            .map(|i| {
                let s = tg.shape([p.pos[0][i], p.pos[1][i]]);
                ((p.vel[0][i] as f64 - a * s[0]).hypot(p.vel[1][i] as f64 - a * s[1]), i)
            })
            .collect();
        e.sort_by(|x, y| y.0.total_cmp(&x.0));
        for &(err, i) in e.iter().take(20) {
            println!(
                "({:.3},{:.3}) |u - a s| = {err:.3} rho = {:.1}",
                p.pos[0][i], p.pos[1][i], p.rho[i]
            );
        }
    }
    let fit = fit_decay_rate(&samples, 0.2 * end);
    println!(
        "fitted decay rate over [{:.2}, {end}] s: {fit:.5} 1/s ({:+.2} % of b)",
        0.2 * end,
        100.0 * (fit / b - 1.0)
    );
}

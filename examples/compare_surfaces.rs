//! The free surfaces of several runs of the same case at the same instants, on one figure
//! (e.g. the paper's case with each density diffusion / shifting option).
//!
//! ```text
//! cargo run --release --example compare_surfaces -- OUT.png T1,T2,... LABEL=RUN_DIR [LABEL=RUN_DIR ...]
//! ```
//! Reads `RUN_DIR/profiles/surface_<t>.csv` (the `profile` probe named `surface`, columns
//! `x,z`) for each time. One colour per run; the instants are stacked from the bottom up, each
//! shifted up by `OFFSET` metres (environment, default 0.4) so that they do not overlap; `XMIN`
//! and `XMAX` (environment) crop the flume. A profile missing from a run (the run stopped
//! earlier) is reported and left out.

use plunge::io::plot::{series_png_sized, Series, SeriesStyle};
use std::path::Path;

fn env_f64(name: &str) -> Option<f64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

fn read_profile(path: &Path) -> Option<Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut pts = Vec::new();
    for l in text.lines().skip(1) {
        let mut it = l.split(',').map(|v| v.trim().parse::<f64>());
        if let (Some(Ok(x)), Some(Ok(z))) = (it.next(), it.next()) {
            pts.push((x, z));
        }
    }
    Some(pts)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: compare_surfaces OUT.png T1,T2,... LABEL=RUN_DIR [LABEL=RUN_DIR ...]");
        std::process::exit(2);
    }
    let out = Path::new(&args[0]);
    let times: Vec<f64> = args[1]
        .split(',')
        .map(|t| t.parse().expect("times: comma-separated numbers"))
        .collect();
    let offset = env_f64("OFFSET").unwrap_or(0.4);
    let (xmin, xmax) = (
        env_f64("XMIN").unwrap_or(f64::NEG_INFINITY),
        env_f64("XMAX").unwrap_or(f64::INFINITY),
    );
    let mut series = Vec::new();
    for run in &args[2..] {
        let (label, dir) = run.split_once('=').expect("runs as LABEL=RUN_DIR");
        let mut points = Vec::new();
        for (k, t) in times.iter().enumerate() {
            let path = Path::new(dir).join("profiles").join(format!("surface_{t:.4}.csv"));
            match read_profile(&path) {
                Some(p) => {
                    points.extend(
                        p.into_iter()
                            .filter(|(x, _)| *x >= xmin && *x <= xmax)
                            .map(|(x, z)| (x, z + offset * k as f64)),
                    );
                    points.push((f64::NAN, f64::NAN));
                }
                None => eprintln!("{label}: no profile at t = {t} s ({})", path.display()),
            }
        }
        series.push(Series {
            name: label.to_string(),
            points,
            style: SeriesStyle::Line,
        });
    }
    let list: Vec<String> = times.iter().map(|t| format!("{t}")).collect();
    let title = format!(
        "Free surface at t = {} s (bottom to top, each shifted up by {offset} m)",
        list.join(", ")
    );
    series_png_sized(out, &title, "x (m)", "z (m), shifted", &series, (1600, 1000)).expect("plot");
    println!("wrote {}", out.display());
}

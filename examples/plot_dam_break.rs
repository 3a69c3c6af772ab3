//! Plots the dam-break surge front of a run against Martin & Moyce (1952) and Ritter:
//! `cargo run --release --example plot_dam_break -- OUT_DIR FIGURE.png [a]`
//! (`a` = column width in m, default 0.05715). Reads `OUT_DIR/probes.csv` (column `front`).

use plunge::io::plot::{series_png, Series, SeriesStyle};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: plot_dam_break OUT_DIR FIGURE.png [a]");
        std::process::exit(2);
    }
    let a: f64 = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(0.05715);
    let text = std::fs::read_to_string(format!("{}/probes.csv", args[1]))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("empty probes.csv")?.split(',').collect();
    let col = header.iter().position(|h| *h == "front").ok_or("no `front` column")?;
    let scale = (2.0 * 9.81 / a).sqrt();
    let sph: Vec<(f64, f64)> = lines
        .filter_map(|l| {
            let v: Vec<f64> = l.split(',').filter_map(|x| x.parse().ok()).collect();
            (v.len() > col).then(|| (v[0] * scale, v[col] / a))
        })
        .filter(|p| p.0 <= 3.5)
        .collect();
    let t = [
        0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33,
    ];
    let z = [
        1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11,
    ];
    let mm: Vec<(f64, f64)> = t.iter().zip(z).map(|(&t, z)| (t, z)).collect();
    let ritter: Vec<(f64, f64)> = (0..=35).map(|i| (0.1 * i as f64, 1.0 + 0.2 * i as f64)).collect();
    series_png(
        std::path::Path::new(&args[2]),
        "Dam break: surge front",
        "T = t sqrt(2g/a)",
        "Z = x/a",
        &[
            Series {
                name: "plunge (SPH)".into(),
                points: sph,
                style: SeriesStyle::Line,
            },
            Series {
                name: "Martin & Moyce (1952)".into(),
                points: mm,
                style: SeriesStyle::Markers,
            },
            Series {
                name: "Ritter Z = 1 + 2T".into(),
                points: ritter,
                style: SeriesStyle::Line,
            },
        ],
    )?;
    println!("wrote {}", args[2]);
    Ok(())
}

//! Summarises a run of `cases/issa_violeau_2008.toml` (solitary wave on a 1:15 beach):
//! `cargo run --release --example flume_breaking -- OUT_DIR` prints
//! - the generated wave height at the gauge `eta_2_5` (5 d from the piston);
//! - Grilli et al.'s (1997) slope parameter S0 = 1.521 s/√(H/d) and the breaker type it predicts;
//! - the highest crest of the run before the wave reaches the still-water shoreline (the crest
//!   probe, while its x is seaward of the shoreline): its height, where and when. Breaking is
//!   taken where the crest is highest (the wave then overturns; check the pictures); the local
//!   still-water depth there is compared with Grilli's h_b/d = 0.149/(S0/ε)^0.523;
//! - the runup: the largest `runup` reading above its reading at t = 0 (still water).
//!
//! The geometry is the case's: toe at x = 5 m, slope 1:15, d = 0.5 m, H = 0.2 m.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 2 {
        eprintln!("usage: flume_breaking OUT_DIR");
        std::process::exit(2);
    }
    let (d, h, toe, slope) = (0.5, 0.2, 5.0, 1.0 / 15.0);
    let shore = toe + d / slope;
    let text = std::fs::read_to_string(format!("{}/probes.csv", args[1]))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("empty probes.csv")?.split(',').collect();
    let col = |n: &str| header.iter().position(|c| *c == n).ok_or(format!("no column {n}"));
    let (cg, cx, cz, cr) = (col("eta_2_5")?, col("crest.x")?, col("crest.z")?, col("runup")?);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    let gen = rows
        .iter()
        .map(|r| r[cg] - d)
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let eps = h / d;
    let s0 = 1.521 * slope / eps.sqrt();
    let kind = if s0 < 0.025 {
        "spilling"
    } else if s0 < 0.30 {
        "plunging"
    } else if s0 < 0.37 {
        "surging"
    } else {
        "no breaking"
    };
    let hb_pred = d * 0.149 / (s0 / eps).powf(0.523);
    let xb_pred = toe + (d - hb_pred) / slope;
    println!(
        "generated height at 5 d: {gen:.4} m ({:+.1} % of H = {h} m)",
        100.0 * (gen / h - 1.0)
    );
    println!("S0 = {s0:.3}: {kind} (Grilli et al. 1997)");
    println!(
        "predicted breaking depth h_b = {hb_pred:.3} m at x = {xb_pred:.2} m, {:.2} m seaward of the shoreline x = {shore} m",
        shore - xb_pred
    );
    let mut best = (f64::NEG_INFINITY, f64::NAN, f64::NAN);
    for r in &rows {
        if r[cx].is_finite() && r[cx] > toe && r[cx] < shore && r[cz] > best.0 {
            best = (r[cz], r[cx], r[0]);
        }
    }
    let (zb, xb, tb) = best;
    let hb_local = d - (xb - toe) * slope;
    println!(
        "highest crest: z = {zb:.4} m (η = {:.4} m) at x = {xb:.3} m, t = {tb:.3} s; local depth {hb_local:.3} m, {:.2} m seaward of the shoreline",
        zb - d,
        shore - xb
    );
    // The probe reads particle centres: at rest its reading is the top particle at the
    // shoreline, about dx/2 below the still-water level; the runup is taken from that reading.
    let ru0 = rows.first().map_or(f64::NAN, |r| r[cr]);
    let (mut ru, mut tru) = (f64::NEG_INFINITY, f64::NAN);
    for r in &rows {
        if r[cr].is_finite() && r[cr] > ru {
            ru = r[cr];
            tru = r[0];
        }
    }
    println!(
        "runup: {:.4} m above the still-water reading {ru0:.4} m (highest z = {ru:.4} m, x = {:.2} m on the beach) at t = {tru:.3} s; R/d = {:.3}",
        ru - ru0,
        toe + ru / slope,
        (ru - ru0) / d
    );
    Ok(())
}

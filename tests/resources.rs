//! Resource checks: the estimate follows the case, and a run that does not fit the machine is
//! refused before anything is allocated (exit status 2), unless `--force`.

use plunge::resources;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_plunge");

const CASE: &str = r#"
[case]
name = "res"
end_time = 0.01
output_every = 0.005
[numerics]
dx = 0.02
[[fluid]]
box = { min = [0.0, 0.0], max = [0.4, 0.6] }
[[wall]]
polyline = [[0.0, 0.8], [0.0, 0.0], [1.0, 0.0], [1.0, 0.8]]
"#;

#[test]
fn estimate_counts_the_particles_setup_makes() {
    let c = plunge::case::parse(CASE, Path::new("res.toml")).unwrap();
    let e = resources::estimate(&c, 0.0);
    let (sim, _) = plunge::setup::build(&c).unwrap();
    let n = sim.particles.len() as f64;
    assert!((e.particles - n).abs() < 0.1 * n, "estimate {} vs {n}", e.particles);
    assert_eq!(e.frames, 3.0);
    assert!(e.memory > n * resources::BYTES_PER_PARTICLE as f64);
    // From half-way, fewer frames are left to write.
    assert!(resources::estimate(&c, 0.006).frames < e.frames);
}

#[test]
fn verdict_refuses_what_does_not_fit_and_names_it() {
    let c = plunge::case::parse(CASE, Path::new("res.toml")).unwrap();
    let e = resources::estimate(&c, 0.0);
    let out = Path::new("out/res");
    assert!(resources::verdict(&e, Some(1e12), Some(1e12), out).is_ok());
    let m = resources::verdict(&e, Some(1e3), Some(1e12), out).unwrap_err();
    assert!(
        m.contains("memory") && m.contains("--force") && !m.contains("disk:"),
        "{m}"
    );
    let d = resources::verdict(&e, Some(1e12), Some(1e3), out).unwrap_err();
    assert!(d.contains("disk") && d.contains("out/res"), "{d}");
    assert!(resources::verdict(&e, None, None, out).is_ok());
    assert_eq!(
        resources::parse_meminfo("MemTotal:  100 kB\nMemAvailable:    2048 kB\n"),
        Some(2048.0 * 1024.0)
    );
    assert_eq!(resources::parse_meminfo("MemTotal: 1 kB\n"), None);
}

fn run(text: &str, name: &str, force: bool) -> (i32, String) {
    let tmp = tempfile::Builder::new().prefix(name).tempdir().unwrap();
    let d = tmp.path();
    let f = d.join("case.toml");
    std::fs::write(&f, text).unwrap();
    let mut c = Command::new(BIN);
    c.arg("run")
        .arg(&f)
        .arg("--out")
        .arg(d.join("out"))
        .args(["--threads", "1", "--quiet"]);
    if force {
        c.arg("--force");
    }
    let o = c.output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn runs_too_big_for_the_machine_are_refused_before_setup() {
    // 0.4 × 0.6 m at dx = 10 µm: 2.4e9 particles, hundreds of GB.
    let (code, err) = run(&CASE.replace("dx = 0.02", "dx = 1e-5"), "mem", false);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("memory") && err.contains("--force"), "{err}");
    // 1e9 frames of ~1000 particles: more than any disk.
    let many = CASE.replace(
        "end_time = 0.01\noutput_every = 0.005",
        "end_time = 1000.0\noutput_every = 1e-6",
    );
    let (code, err) = run(&many, "disk", false);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("disk") && err.contains("output_every"), "{err}");
    // A case that fits runs.
    let (code, err) = run(CASE, "fits", false);
    assert_eq!(code, 0, "{err}");
    // `--force` (in-process: the forced run itself would take days) skips the refusal.
    let huge = plunge::case::parse(&CASE.replace("dx = 0.02", "dx = 1e-5"), Path::new("res.toml")).unwrap();
    let out = Path::new(".");
    assert!(resources::check(&huge, 0.0, out, false).is_err());
    assert!(resources::check(&huge, 0.0, out, true).is_ok());
}

//! The instability watch end to end (spawns the binary): cases made unstable on purpose stop
//! within a few steps with exit status 3 and a `diagnosis.json` naming the check, the
//! particles and the cause, and the outputs and the checkpoint written before survive;
//! `[domain] bounds` stops a run or removes the particles that leave.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_plunge");

/// A 0.3 × 0.6 m water column in a 1 m tank (a dam break).
const BASE: &str = r#"
[case]
name = "unstable"
end_time = 0.3
output_every = 0.1
probe_every = 0.01
checkpoint_every = 0
[numerics]
dx = 0.05
[[fluid]]
box = { min = [0.0, 0.0], max = [0.3, 0.6] }
[[wall]]
polyline = [[0.0, 0.8], [0.0, 0.0], [1.0, 0.0], [1.0, 0.8]]
[[probe]]
name = "p"
kind = "pressure"
at = [1.0, 0.02]
"#;

/// Runs `text` with the binary in a fresh temporary folder (kept alive by the returned guard).
fn run(name: &str, text: &str) -> (i32, String, PathBuf, tempfile::TempDir) {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let f = d.join("case.toml");
    std::fs::write(&f, text).unwrap();
    let out = d.join("out");
    let o = Command::new(BIN)
        .arg("run")
        .arg(&f)
        .arg("--out")
        .arg(&out)
        .args(["--threads", "1", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{name}: panic: {err}");
    (o.status.code().unwrap_or(-1), err, out, tmp)
}

fn diagnosis(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("diagnosis.json")).expect("diagnosis.json")).unwrap()
}

/// The base case with extra `[numerics]` and `[physics]` keys, and a checkpoint before every
/// step (wall-clock period 1 ns).
fn with(extra_numerics: &str, extra_physics: &str) -> String {
    BASE.replace("checkpoint_every = 0", "checkpoint_every = 1e-9").replace(
        "[numerics]\n",
        &format!("[physics]\n{extra_physics}\n[numerics]\n{extra_numerics}\n"),
    )
}

/// The outputs before the blow-up survive: `probes.csv` with finite rows only, the summary
/// with the instability as status, and the checkpoint of the step before the one that failed
/// (no checkpoint of the broken state), readable and named by the diagnosis.
fn outputs_survive(out: &Path, d: &serde_json::Value) {
    let probes = std::fs::read_to_string(out.join("probes.csv")).unwrap();
    let rows: Vec<&str> = probes.lines().skip(1).collect();
    assert!(!rows.is_empty(), "no probe row: {probes}");
    for r in &rows {
        for v in r.split(',') {
            let x: f64 = v.trim().parse().unwrap_or(f64::NAN);
            assert!(x.is_finite(), "non-finite value in probes.csv: {probes}");
        }
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["status"].as_str().unwrap().contains("instability"), "{s}");
    let cps = plunge::checkpoint::list(&out.join("checkpoints"));
    assert!(!cps.is_empty(), "no checkpoint");
    let ck = plunge::checkpoint::read::<2>(&cps[0].1).expect("the last checkpoint reads");
    assert_eq!(ck.step + 1, d["step"].as_u64().unwrap(), "{d}");
    assert_eq!(d["last_checkpoint"], cps[0].1.display().to_string(), "{d}");
}

/// c0 = 3 m/s for a 0.6 m column: the hydrostatic compression alone is ~28 % (far outside the
/// ±10 % band, inside the hard limit of 30 %) and the free-fall speed sqrt(2 g H) ≈ 3.6 m/s is
/// 12 × c0/10. With the default window the watch tolerates the compression while the column
/// collapses, and the run stops once the measured flow speed has passed c0/10 many times over
/// (here on the neighbour margin): the diagnosis names the sound speed from that speed.
#[test]
fn sound_speed_far_too_low_is_named_from_the_measured_speed() {
    let (code, err, out, _tmp) = run("c0", &with("", "sound_speed = 3.0"));
    assert_eq!(code, 3, "{err}");
    let d = diagnosis(&out);
    assert_eq!(d["likely_causes"][0]["cause"], "sound_speed_too_low", "{d}");
    assert_eq!(d["flow"]["sound_speed"], 3.0, "{d}");
    assert!(d["flow"]["max_speed"].as_f64().unwrap() > 0.3, "{d}");
    assert!(d["step"].as_u64().unwrap() <= 100, "stopped late: {d}");
    assert!(
        err.contains("sound_speed_too_low") && err.contains("physics.sound_speed") && err.contains("diagnosis.json"),
        "{err}"
    );
    outputs_survive(&out, &d);
}

/// The same case with `numerics.density_band_window = 0` (stop at the first step outside the
/// band) stops at once on the density band, the densest particles at the bottom. No speed was
/// measured yet, so the sound speed is not named as the cause: the setup warning says that c0
/// is below 10 × the case's speed scale.
#[test]
fn sound_speed_far_too_low_with_window_zero_stops_at_once_with_a_setup_warning() {
    let (code, err, out, _tmp) = run("c0_window0", &with("density_band_window = 0", "sound_speed = 3.0"));
    assert_eq!(code, 3, "{err}");
    let d = diagnosis(&out);
    assert_eq!(d["check"], "density_band", "{d}");
    assert!(d["step"].as_u64().unwrap() <= 3, "stopped late: {d}");
    assert_eq!(d["flow"]["sound_speed"], 3.0, "{d}");
    let causes = d["likely_causes"].as_array().unwrap();
    assert!(causes.iter().all(|c| c["cause"] != "sound_speed_too_low"), "{d}");
    let warning = d["setup_warnings"][0].as_str().unwrap();
    assert!(warning.contains("physics.sound_speed"), "{d}");
    let p = &d["particles"][0];
    assert!(p["id"].is_u64() && p["kind"] == "fluid", "{d}");
    assert!(p["density"].as_f64().unwrap() > 1100.0, "{d}");
    assert!(
        p["position"][1].as_f64().unwrap() < 0.1,
        "the densest particle is not at the bottom: {d}"
    );
    assert!(d["region"]["min"][0].is_f64(), "{d}");
    assert!(err.contains("setup warning") && err.contains("diagnosis.json"), "{err}");
    outputs_survive(&out, &d);
}

#[test]
fn fixed_time_step_far_too_large_stops_within_a_few_steps_naming_the_step() {
    // CFL bound 0.2 h / c0 ≈ 0.2 × 0.065 / 36 ≈ 3.6e-4 s; 2e-2 s is ~55 × larger.
    let (code, err, out, _tmp) = run("dt", &with("time_step = 2e-2", ""));
    assert_eq!(code, 3, "{err}");
    let d = diagnosis(&out);
    assert!(d["step"].as_u64().unwrap() <= 5, "stopped late: {d}");
    assert_eq!(d["likely_causes"][0]["cause"], "time_step_too_large", "{d}");
    assert_eq!(d["flow"]["time_step"], "fixed", "{d}");
    assert!(d["flow"]["courant"].as_f64().unwrap() > 5.0, "{d}");
    assert!(
        d["likely_causes"][0]["explanation"]
            .as_str()
            .unwrap()
            .contains("numerics.time_step"),
        "{d}"
    );
    assert!(err.contains("time_step_too_large"), "{err}");
    outputs_survive(&out, &d);
}

#[test]
fn a_healthy_run_writes_no_diagnosis() {
    let (code, err, out, _tmp) = run("ok", &BASE.replace("end_time = 0.3", "end_time = 0.02"));
    assert_eq!(code, 0, "{err}");
    assert!(!out.join("diagnosis.json").exists());
}

#[test]
fn leaving_the_bounds_stops_the_run_or_removes_the_particles() {
    let bounded = BASE.replace(
        "[[fluid]]",
        "[domain]\nbounds = { min = [-0.5, -0.5], max = [0.5, 2.0] }\n\n[[fluid]]",
    );
    let (code, err, out, _tmp) = run("bounds", &bounded);
    assert_eq!(code, 3, "{err}");
    let d = diagnosis(&out);
    assert_eq!(d["check"], "out_of_bounds", "{d}");
    assert!(d["particles"][0]["position"][0].as_f64().unwrap() > 0.5, "{d}");

    let removing = bounded.replace("[domain]\n", "[domain]\nremove_outside = true\n");
    let (code, err, out, _tmp) = run("remove", &removing);
    assert_eq!(code, 0, "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let removed = s["removed_particles"].as_u64().unwrap();
    assert!(removed > 0, "{s}");
    // The mass that left is the removed particles' mass (all fluid particles weigh ρ0 dx²).
    let fluid = s["particles"]["fluid"].as_f64().unwrap();
    let expected = -(removed as f64) / fluid;
    assert!((s["mass_error"].as_f64().unwrap() - expected).abs() < 1e-9, "{s}");

    // Bounds that do not hold the fluid at the start: a case error.
    let bad = BASE.replace(
        "[[fluid]]",
        "[domain]\nbounds = { min = [0.1, -0.5], max = [2.0, 2.0] }\n\n[[fluid]]",
    );
    let (code, err, _, _tmp) = run("bad_bounds", &bad);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("domain.bounds"), "{err}");
}

/// Regression: the dam break of `cases/dam_break.toml` at dx = 0.02 m with Fourtakas'
/// diffusion stopped at 3.05 s on the neighbour margin with "sound speed too low" as the only
/// cause; the particles named were at x = −4.5 m, z = −16 m, falling at 22 m/s: they had been
/// thrown over the 1.8 m wall by the run-up jet. The diagnosis now says so first and names the
/// remedy (`[domain] bounds`, `remove_outside`). Here a small block of water near the top of
/// the tank is thrown over its right wall and falls freely until it outruns the neighbour
/// margin.
#[test]
fn fluid_falling_outside_the_walls_is_diagnosed_as_having_left_them() {
    let outside = BASE
        .replace(
            "box = { min = [0.0, 0.0], max = [0.3, 0.6] }",
            "box = { min = [0.8, 0.7], max = [0.9, 0.8] }\nvelocity = [2.0, 3.0]",
        )
        .replace("end_time = 0.3", "end_time = 5.0");
    let (code, err, out, _tmp) = run("outside", &outside);
    assert_eq!(code, 3, "{err}");
    let d = diagnosis(&out);
    assert_eq!(d["check"], "neighbour_margin", "{d}");
    assert_eq!(d["likely_causes"][0]["cause"], "left_the_walls", "{d}");
    let why = d["likely_causes"][0]["explanation"].as_str().unwrap();
    assert!(
        why.contains("remove_outside = true") && why.contains("[domain] bounds"),
        "{why}"
    );
    assert!(err.contains("left_the_walls"), "{err}");
    // The particle named is below the walls' bottom (it fell past the tank), not merely above
    // an open tank's top (a splash that comes back).
    let z = d["particles"][0]["position"][1].as_f64().unwrap();
    assert!(z < -0.2, "{d}");
}

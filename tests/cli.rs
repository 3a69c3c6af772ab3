//! The command line end to end: bad input exits with status 2 and a message naming the file
//! and the key; a run writes every output of the README.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_plunge");

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("plunge-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn example() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break.toml")).unwrap()
}

fn check(text: &str, name: &str) -> (i32, String) {
    let d = dir(name);
    let f = d.join("case.toml");
    std::fs::write(&f, text).unwrap();
    let out = Command::new(BIN).arg("check").arg(&f).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_inputs_exit_2_with_the_key_named() {
    let ex = example();
    let cases: Vec<(&str, String, &str)> = vec![
        ("syntax", "[case\nname = \"x\"".to_string(), "invalid TOML"),
        ("unknown_key", ex.replace("dx = 0.01 ", "dxx = 0.01 "), "numerics.dxx"),
        (
            "negative_dx",
            ex.replace("dx = 0.01 ", "dx = -0.01 "),
            "numerics.dx = -0.01",
        ),
        (
            "outside",
            ex.replace(
                "box = { min = [0.0, 0.0], max = [0.6, 1.2] }",
                "box = { min = [5.0, 0.0], max = [5.6, 1.2] }",
            ),
            "fluid[0]",
        ),
        ("no_position", ex.replace("at = [1.6, 0.02]", ""), "probe[1].at"),
        (
            "bad_kernel",
            ex.replace("kernel = \"quartic\"", "kernel = \"gauss\""),
            "cubic",
        ),
    ];
    for (name, text, needle) in cases {
        let (code, err) = check(&text, name);
        assert_eq!(code, 2, "{name}: exit status {code}, stderr: {err}");
        assert!(err.contains(needle), "{name}: message does not name `{needle}`: {err}");
        assert!(
            err.contains("case.toml"),
            "{name}: message does not name the file: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: panic: {err}");
    }
    let out = Command::new(BIN)
        .args(["check", "/definitely/not/here.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/definitely/not/here.toml"));
}

/// A TOML syntax error: exit status 2, the file named, the offending line shown with a caret
/// under the column.
#[test]
fn toml_syntax_error_shows_the_line_and_a_caret() {
    let (code, err) = check("[case]\nname = \"x\"\n[numerics\ndx = 0.01\n", "syntax_snippet");
    assert_eq!(code, 2, "exit status {code}, stderr: {err}");
    assert!(err.contains("case.toml:3:"), "the file and line are not named: {err}");
    assert!(err.contains("invalid TOML"), "{err}");
    let line = err.lines().position(|l| l == "3 | [numerics").unwrap_or_else(|| panic!("no source line: {err}"));
    let caret = err.lines().nth(line + 1).unwrap_or("");
    assert!(caret.starts_with("  | ") && caret.trim_end().ends_with('^'), "no caret: {err}");
}

#[test]
fn a_run_writes_every_output() {
    let d = dir("run");
    let f = d.join("tiny.toml");
    let text = example()
        .replace("end_time = 1.0 ", "end_time = 0.02 ")
        .replace("output_every = 0.05", "output_every = 0.01")
        .replace("dx = 0.01 ", "dx = 0.05 ");
    std::fs::write(&f, text).unwrap();
    let out_dir = d.join("out");
    let out = Command::new(BIN)
        .arg("run")
        .arg(&f)
        .arg("--out")
        .arg(&out_dir)
        .args(["--threads", "2"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let probes = std::fs::read_to_string(out_dir.join("probes.csv")).unwrap();
    assert_eq!(probes.lines().next().unwrap(), "t,front,p_wall,h_dam");
    assert!(probes.lines().count() > 5);
    let pvd = std::fs::read_to_string(out_dir.join("frames.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 3, "{pvd}");
    assert!(out_dir.join("frames/frame_00002.vtu").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    assert!(summary["particles"]["fluid"].as_u64().unwrap() > 0);
    assert!(summary["steps"].as_u64().unwrap() > 0);
    // The case as run parses and has every default filled in.
    let as_run = std::fs::read_to_string(out_dir.join("case.toml")).unwrap();
    assert!(as_run.contains("cfl"));
    plunge::case::parse(&as_run, Path::new("case.toml")).unwrap();
}

/// `plunge validate`: `--list` names every case with its cost, an unknown `--only` exits 2
/// naming the valid cases, and a quick run writes report.md and report.json whose rows carry
/// case, quantity, reference, result, band and pass, exiting 0 when every row passes.
#[test]
fn validate_lists_refuses_and_reports() {
    let list = Command::new(BIN).args(["validate", "--list"]).output().unwrap();
    assert_eq!(list.status.code(), Some(0));
    let text = String::from_utf8_lossy(&list.stdout);
    for e in plunge::validation::library() {
        assert!(
            text.contains(&format!("{}:", e.name)),
            "--list misses {}:\n{text}",
            e.name
        );
    }
    assert!(text.contains("particles ×") && text.contains("CPU-s"), "{text}");
    let bad = Command::new(BIN).args(["validate", "--only", "nope"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("nope") && err.contains("martin_moyce"), "{err}");
    let d = dir("validate");
    let out = Command::new(BIN)
        .args([
            "validate",
            "--quick",
            "--only",
            "martin_moyce",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("[1/1] martin_moyce"), "no progress line: {err}");
    let md = std::fs::read_to_string(d.join("report.md")).unwrap();
    assert!(md.contains("## martin_moyce") && md.contains("| quantity | reference | result | band | verdict |"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap();
    let rows = json["rows"].as_array().unwrap();
    assert!(!rows.is_empty());
    for r in rows {
        for k in ["case", "quantity", "reference", "result", "band", "pass"] {
            assert!(r.get(k).is_some(), "row without `{k}`: {r}");
        }
        assert_eq!(r["pass"], serde_json::Value::Bool(true));
    }
}

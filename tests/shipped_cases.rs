//! Every case file shipped in `cases/` and `validation/` parses and builds (regression: a still-beach case that
//! held its still piston as a second fixed wall on top of the bottom was refused by the
//! coincident-wall check). The validation library's case files are checked by
//! `plunge::validation`'s own tests.

use std::path::{Path, PathBuf};

fn case_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            case_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "toml") && !path.ends_with("reference.toml") {
            out.push(path);
        }
    }
}

#[test]
fn every_shipped_case_parses_and_builds() {
    crate::on_one_thread(|| {
        let mut files = Vec::new();
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        case_files(&root.join("cases"), &mut files);
        case_files(&root.join("validation"), &mut files);
        files.sort();
        assert!(files.len() >= 20, "found only {} case files", files.len());
        let mut failures = Vec::new();
        for f in &files {
            match plunge::case::load(f) {
                Err(e) => failures.push(format!("{}: {e}", f.display())),
                Ok(c) => {
                    if let Err(e) = plunge::setup::build(&c) {
                        failures.push(format!("{}: {e:?}", f.display()));
                    }
                }
            }
        }
        assert!(failures.is_empty(), "cases that do not build:\n{}", failures.join("\n"));
    })
}

//! The validation library at its quick size (`plunge validate --quick`): every case of
//! `validation/` runs, and every row judged at the quick size passes. One test a case, so a
//! failure names the case; the full size is `plunge validate` (docs/validation.md).

use plunge::validation::{self, Reporter, Size};

struct Quiet;
impl Reporter for Quiet {
    fn line(&mut self, _: &str) {}
}

/// Runs one case at its quick size on one thread (`crate::on_one_thread`).
fn quick(name: &str) {
    let entry = validation::select(&[name.to_string()]).expect("the case exists")[0];
    let dir = tempfile::tempdir().unwrap();
    let report = crate::on_one_thread(|| validation::run_case(entry, Size::Quick, &[], dir.path(), &mut Quiet))
        .expect("the case runs");
    assert!(!report.rows.is_empty(), "{name}: no row is judged at the quick size");
    let failed: Vec<String> = report
        .rows
        .iter()
        .filter(|r| !r.pass)
        .map(|r| {
            format!(
                "{}: {} not in {} {}",
                r.quantity,
                r.result.as_ref().map_or("—".to_string(), |v| v.to_string()),
                r.band,
                r.note
            )
        })
        .collect();
    assert!(failed.is_empty(), "{name}: failing quick rows:\n{}", failed.join("\n"));
    for f in &report.figures {
        assert!(
            dir.path().join(&f.path).exists(),
            "{name}: figure {} not written",
            f.path
        );
    }
}

/// Every case of the library has a test here.
#[test]
fn every_case_is_tested() {
    let tested = [
        "hydrostatic",
        "martin_moyce",
        "lobovsky_2014",
        "poiseuille",
        "taylor_green",
        "solitary_flat",
        "still_beach",
        "regular_waves",
        "grilli_1994",
        "synolakis_1987",
        "channel",
        "issa_violeau_2008",
    ];
    for e in validation::library() {
        assert!(tested.contains(&e.name), "case {} has no quick test", e.name);
        // Its reference parses and every row has a band.
        let spec = e.spec().unwrap();
        assert!(!spec.rows.is_empty(), "{}: no rows", e.name);
    }
}

#[test]
fn hydrostatic() {
    quick("hydrostatic");
}

#[test]
fn martin_moyce() {
    quick("martin_moyce");
}

#[test]
fn lobovsky_2014() {
    quick("lobovsky_2014");
}

#[test]
fn poiseuille() {
    quick("poiseuille");
}

#[test]
fn taylor_green() {
    quick("taylor_green");
}

#[test]
fn solitary_flat() {
    quick("solitary_flat");
}

#[test]
fn still_beach() {
    quick("still_beach");
}

#[test]
fn issa_violeau_2008() {
    quick("issa_violeau_2008");
}

#[test]
fn regular_waves() {
    quick("regular_waves");
}

#[test]
fn grilli_1994() {
    quick("grilli_1994");
}

#[test]
fn synolakis_1987() {
    quick("synolakis_1987");
}

#[test]
fn channel() {
    quick("channel");
}

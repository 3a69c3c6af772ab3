//! The cases of the library, one module a case, and the registry [`LIBRARY`].

use super::data::Table;
use super::Entry;

mod hydrostatic;
mod issa_violeau;
mod lobovsky;
mod martin_moyce;
mod poiseuille;
mod solitary_flat;
mod still_beach;
mod taylor_green;

/// The files of `validation/<case>/`, compiled in.
macro_rules! files {
    ($case:literal: $($file:literal),* $(,)?) => {
        &[$(($file, include_str!(concat!("../../../validation/", $case, "/", $file)))),*]
    };
}

/// Every case, in report order.
pub static LIBRARY: &[Entry] = &[
    Entry {
        name: "hydrostatic",
        files: files!("hydrostatic": "case.toml", "reference.toml"),
        run: hydrostatic::run,
    },
    Entry {
        name: "martin_moyce",
        files: files!("martin_moyce": "case.toml", "reference.toml", "front.csv", "column_height.csv"),
        run: martin_moyce::run,
    },
    Entry {
        name: "lobovsky_2014",
        files: files!(
            "lobovsky_2014": "case.toml",
            "reference.toml",
            "levels.csv",
            "pressure.csv",
            "sensor2_ensemble.csv"
        ),
        run: lobovsky::run,
    },
    Entry {
        name: "poiseuille",
        files: files!("poiseuille": "case.toml", "couette.toml", "couette_plate.csv", "reference.toml"),
        run: poiseuille::run,
    },
    Entry {
        name: "taylor_green",
        files: files!("taylor_green": "case.toml", "reference.toml"),
        run: taylor_green::run,
    },
    Entry {
        name: "solitary_flat",
        files: files!("solitary_flat": "case.toml", "reference.toml"),
        run: solitary_flat::run,
    },
    Entry {
        name: "still_beach",
        files: files!("still_beach": "case.toml", "reference.toml"),
        run: still_beach::run,
    },
    Entry {
        name: "issa_violeau_2008",
        files: files!("issa_violeau_2008": "case.toml", "reference.toml"),
        run: issa_violeau::run,
    },
];

/// `(t, value)` of probe column `name`.
pub(crate) fn record(probes: &Table, name: &str) -> Vec<(f64, f64)> {
    probes.pairs("t", name)
}

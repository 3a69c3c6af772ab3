//! The cases of the library, one module a case, and the registry [`LIBRARY`].

use super::data::Table;
use super::Entry;

mod grilli_1994;
mod hydrostatic;
mod regular_waves;
mod synolakis_1987;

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
        name: "regular_waves",
        files: files!("regular_waves": "case.toml", "reference.toml"),
        run: regular_waves::run,
    },
    Entry {
        name: "grilli_1994",
        files: files!("grilli_1994": "case.toml", "reference.toml", "gauges.csv", "gauge0.csv"),
        run: grilli_1994::run,
    },
    Entry {
        name: "synolakis_1987",
        files: files!("synolakis_1987": "case.toml", "reference.toml"),
        run: synolakis_1987::run,
    },
];

/// `(t, value)` of probe column `name`.
pub(crate) fn record(probes: &Table, name: &str) -> Vec<(f64, f64)> {
    probes.pairs("t", name)
}

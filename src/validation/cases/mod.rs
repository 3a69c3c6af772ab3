//! The cases of the library, one module a case, and the registry [`LIBRARY`].

use super::data::Table;
use super::Entry;

mod channel;
mod grilli_1994;
mod hydrostatic;
mod issa_violeau;
mod lobovsky;
mod martin_moyce;
mod poiseuille;
mod regular_waves;
mod solitary_flat;
mod still_beach;
mod synolakis_1987;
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
        name: "still_beach",
        files: files!("still_beach": "case.toml", "reference.toml"),
        run: still_beach::run,
    },
    Entry {
        name: "solitary_flat",
        files: files!("solitary_flat": "case.toml", "reference.toml"),
        run: solitary_flat::run,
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
    Entry {
        name: "channel",
        files: files!("channel": "constant.toml", "mixing_length.toml", "k.toml", "reference.toml"),
        run: channel::run,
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

#[cfg(test)]
mod tests {
    use super::LIBRARY;
    use crate::validation::Size;

    /// Every case's `reference.toml` parses, its rows have distinct keys, and its case files
    /// parse and build at both sizes.
    #[test]
    fn library_files_parse_and_build() {
        for e in LIBRARY {
            let spec = e.spec().unwrap_or_else(|err| panic!("{}: {err}", e.name));
            let mut keys: Vec<&str> = spec.rows.iter().map(|r| r.key.as_str()).collect();
            keys.sort_unstable();
            let n = keys.len();
            keys.dedup();
            assert_eq!(keys.len(), n, "{}: repeated row key", e.name);
            for (file, _) in e.files.iter().filter(|(f, _)| f.ends_with(".csv")) {
                e.table(file).unwrap_or_else(|err| panic!("{}: {err}", e.name));
            }
            for size in [Size::Quick, Size::Full] {
                let runs = crate::validation::estimate(e, size).unwrap_or_else(|err| panic!("{}: {err}", e.name));
                assert!(!runs.is_empty(), "{}: no case file", e.name);
            }
        }
    }
}

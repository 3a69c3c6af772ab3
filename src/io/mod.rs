//! Output layer: pure writers for simulation results.
//!
//! Everything here takes plain slices and numbers and knows nothing of the
//! solver's types, so it can be used (and tested) on its own:
//!
//! - [`atomic`]: crash-safe file replacement used by every writer below;
//! - [`vtk`]: ParaView `.vtu` particle snapshots and `.pvd` time collections
//!   (see there for the `(x, z)` to VTK coordinate mapping);
//! - [`csv`]: streamed probe records and one-shot tables;
//! - [`json`]: pretty JSON metadata;
//! - [`plot`]: PNG figures of particle fields and of x–y series, with an
//!   embedded font.
//!
//! All files are written atomically: a run that is killed never leaves a
//! truncated output file behind (a streamed [`CsvWriter`] may end with one
//! incomplete line, which [`CsvWriter::open_append`] repairs on resume).

pub mod atomic;
pub mod csv;
pub mod json;
pub mod plot;
pub mod vtk;

pub use atomic::{write_atomic, write_atomic_with};
pub use csv::{write_table, CsvWriter};
pub use json::write_json;
pub use plot::{particles_png, series_png, series_png_sized, viridis, ParticlePlot, PlotError, Series, SeriesStyle};
pub use vtk::{pad_vec2, points_xz, write_vtu, Field, FieldValues, Pvd, PvdEntry};

/// Formats a number as the shortest decimal string that parses back to the
/// same `f64` (`0.1`, `1.0`, `1e-12`, `6.02e23`), or `nan`, `inf`, `-inf`.
///
/// Used for CSV cells and `.pvd` time stamps; both Rust's `str::parse::<f64>`
/// and common CSV readers (numpy, pandas) read every form back.
pub fn format_f64(v: f64) -> String {
    if v.is_nan() {
        "nan".to_owned()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else {
        // `Debug` is the shortest round-trip representation and switches to
        // exponent notation for very small or large magnitudes.
        format!("{v:?}")
    }
}

#[cfg(test)]
mod tests {
    use super::format_f64;

    #[test]
    fn format_f64_round_trips() {
        for v in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            -2.5e-12,
            6.02214076e23,
            f64::MIN_POSITIVE,
            f64::MAX,
            5e-324,
        ] {
            let s = format_f64(v);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v} -> {s}");
        }
        assert_eq!(format_f64(f64::NAN), "nan");
        assert_eq!(format_f64(f64::INFINITY), "inf");
        assert_eq!(format_f64(f64::NEG_INFINITY), "-inf");
        assert_eq!(format_f64(1e-12), "1e-12");
        assert!("nan".parse::<f64>().unwrap().is_nan());
    }
}

//! JSON output (run metadata, summaries, validation metrics).

use std::io;
use std::path::Path;

use serde::Serialize;

use super::atomic::write_atomic_with;

/// Serialises `value` as pretty-printed JSON (two-space indent, trailing
/// newline) and writes it atomically to `path`, creating parent directories.
///
/// Note that JSON has no NaN or infinity: serde_json writes non-finite floats
/// as `null`.
///
/// # Errors
/// Serialisation errors (reported as `InvalidData`) and I/O errors.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> io::Result<()> {
    write_atomic_with(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(io::Error::from)?;
        w.write_all(b"\n")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Meta<'a> {
        name: &'a str,
        dx: f64,
        steps: u64,
    }

    #[test]
    fn pretty_json_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out/meta.json");
        let m = Meta {
            name: "dam \"break\"",
            dx: 0.005,
            steps: 12,
        };
        write_json(&p, &m).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.ends_with("}\n"));
        assert!(text.contains("\n  \"dx\": 0.005"));
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["name"], "dam \"break\"");
        assert_eq!(v["steps"], 12);
    }
}

//! Comma-separated tables of numbers: probes streamed during a run
//! ([`CsvWriter`]) and one-shot tables such as profiles ([`write_table`]).
//!
//! Format: one header line of column names, then one line per row, values
//! separated by `,` and formatted with [`format_f64`] (shortest string that
//! parses back to the same `f64`; `nan`, `inf`, `-inf` for non-finite
//! values), `\n` line endings. Column names may not contain `,`, `"` or line
//! breaks, so no quoting is ever needed.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use super::atomic::write_atomic_with;
use super::format_f64;

fn invalid_input(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

fn invalid_data(path: &Path, msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, format!("{}: {msg}", path.display()))
}

/// Joins and validates column names into a header line (without newline).
fn header_line<S: AsRef<str>>(header: &[S]) -> io::Result<String> {
    if header.is_empty() {
        return Err(invalid_input("CSV header has no columns".into()));
    }
    let mut line = String::new();
    for (i, h) in header.iter().enumerate() {
        let h = h.as_ref();
        if h.contains([',', '"', '\n', '\r']) {
            return Err(invalid_input(format!(
                "CSV column name {h:?} contains ',', '\"' or a line break"
            )));
        }
        if i > 0 {
            line.push(',');
        }
        line.push_str(h);
    }
    Ok(line)
}

fn write_row_to(w: &mut dyn Write, row: &[f64]) -> io::Result<()> {
    let mut line = String::with_capacity(row.len() * 24);
    for (i, &v) in row.iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        line.push_str(&format_f64(v));
    }
    line.push('\n');
    w.write_all(line.as_bytes())
}

/// Parses the first field of a data line as `f64` (accepting `nan`/`inf`).
fn first_value(line: &str) -> Option<f64> {
    line.split(',').next()?.trim().parse().ok()
}

/// Streams rows of numbers to a CSV file while a simulation runs (gauge and
/// probe records).
///
/// Rows are buffered; call [`flush`](CsvWriter::flush) at checkpoints (and
/// the writer flushes when dropped). A run killed mid-row leaves at most one
/// incomplete last line, which [`open_append`](CsvWriter::open_append)
/// removes when the run resumes.
#[derive(Debug)]
pub struct CsvWriter {
    path: PathBuf,
    columns: usize,
    out: BufWriter<File>,
}

impl CsvWriter {
    /// Creates (or truncates) the file at `path`, creating parent
    /// directories, and writes the header line.
    ///
    /// # Errors
    /// `InvalidInput` for an empty header or a column name containing `,`,
    /// `"` or a line break; otherwise any I/O error.
    pub fn create<S: AsRef<str>>(path: &Path, header: &[S]) -> io::Result<Self> {
        let line = header_line(header)?;
        write_atomic_with(path, |w| writeln!(w, "{line}"))?;
        Self::append_to(path, header.len())
    }

    /// Opens an existing record to continue it after a restart, or creates it
    /// if it does not exist.
    ///
    /// The existing header must equal `header`. Rows whose first column
    /// (time) is greater than `keep_until` are dropped (with `None` every
    /// complete row is kept), as is a last line without its newline (a row cut
    /// short when the previous run was killed). If anything was dropped, the
    /// file is rewritten atomically before appending resumes.
    ///
    /// # Errors
    /// `InvalidData` when the header differs or a complete line has the wrong
    /// number of columns or an unparsable time; otherwise as
    /// [`create`](CsvWriter::create).
    pub fn open_append<S: AsRef<str>>(path: &Path, header: &[S], keep_until: Option<f64>) -> io::Result<Self> {
        let line = header_line(header)?;
        let text = match fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Self::create(path, header),
            Err(e) => return Err(e),
        };
        if text.is_empty() {
            return Self::create(path, header);
        }
        // Only newline-terminated lines are complete.
        let complete = match text.rfind('\n') {
            Some(i) => &text[..=i],
            None => "",
        };
        let mut lines = complete.lines();
        let found = lines.next().unwrap_or("");
        if found.trim_end_matches('\r') != line {
            return Err(invalid_data(
                path,
                format!("CSV header mismatch: found {found:?}, expected {line:?}"),
            ));
        }
        let mut kept = Vec::new();
        let mut dropped = complete.len() != text.len();
        for (no, l) in lines.enumerate() {
            let l = l.trim_end_matches('\r');
            if l.is_empty() {
                dropped = true;
                continue;
            }
            if l.split(',').count() != header.len() {
                return Err(invalid_data(
                    path,
                    format!("line {} has the wrong number of columns", no + 2),
                ));
            }
            let t = first_value(l).ok_or_else(|| invalid_data(path, format!("line {}: bad time value", no + 2)))?;
            match keep_until {
                Some(limit) if t > limit || t.is_nan() => dropped = true,
                _ => kept.push(l),
            }
        }
        if dropped {
            write_atomic_with(path, |w| {
                writeln!(w, "{line}")?;
                for l in &kept {
                    writeln!(w, "{l}")?;
                }
                Ok(())
            })?;
        }
        Self::append_to(path, header.len())
    }

    fn append_to(path: &Path, columns: usize) -> io::Result<Self> {
        let file = OpenOptions::new().append(true).open(path)?;
        Ok(CsvWriter {
            path: path.to_owned(),
            columns,
            out: BufWriter::new(file),
        })
    }

    /// Location of the file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of columns of the header.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Appends one row (buffered).
    ///
    /// # Errors
    /// `InvalidInput` when `row` does not have one value per column.
    pub fn write_row(&mut self, row: &[f64]) -> io::Result<()> {
        if row.len() != self.columns {
            return Err(invalid_input(format!(
                "CSV row has {} values, header has {} columns",
                row.len(),
                self.columns
            )));
        }
        write_row_to(&mut self.out, row)
    }

    /// Hands buffered rows to the operating system.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// Flushes and fsyncs, so the rows written so far survive a power loss
    /// (use at checkpoints).
    pub fn sync(&mut self) -> io::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_data()
    }
}

/// Writes a complete table (header plus rows) atomically, e.g. a velocity
/// profile or a free-surface line.
///
/// # Errors
/// `InvalidInput` for a bad header or a row whose length differs from the
/// header's; otherwise any I/O error.
pub fn write_table<S: AsRef<str>>(path: &Path, header: &[S], rows: &[Vec<f64>]) -> io::Result<()> {
    let line = header_line(header)?;
    if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != header.len()) {
        return Err(invalid_input(format!(
            "table row {i} has {} values, header has {} columns",
            r.len(),
            header.len()
        )));
    }
    write_atomic_with(path, |w| {
        writeln!(w, "{line}")?;
        for r in rows {
            write_row_to(w, r)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_validation() {
        assert!(header_line(&["t", "eta"]).is_ok());
        assert!(header_line::<&str>(&[]).is_err());
        assert!(header_line(&["a,b"]).is_err());
        assert!(header_line(&["a\"b"]).is_err());
    }

    #[test]
    fn first_value_parses_non_finite() {
        assert_eq!(first_value("1.5,2"), Some(1.5));
        assert!(first_value("nan,2").unwrap().is_nan());
        assert_eq!(first_value("x,2"), None);
    }
}

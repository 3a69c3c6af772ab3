//! Motion tables: two-column `(t, x)` text files for `motion = { kind = "table", file = ... }`.
//!
//! Format: one row per line, `t` then `x`, separated by a comma, a semicolon, or whitespace.
//! Blank lines and lines starting with `#` are skipped. The first remaining line may be a
//! header (any line whose fields are not both numbers). At least two rows; t strictly
//! increasing; every value finite.

use std::path::{Path, PathBuf};

/// Reads the table named `written` (relative to the folder of `source`). Returns the absolute
/// path and the rows, or a message for the error (the caller adds key and location).
pub(crate) fn read(written: &Path, source: &Path) -> Result<(PathBuf, Vec<[f64; 2]>), String> {
    let path = super::validate::resolve(written, source);
    let text =
        std::fs::read_to_string(&path).map_err(|e| format!("cannot read the motion table {}: {e}", path.display()))?;
    let absolute = std::fs::canonicalize(&path).unwrap_or_else(|_| {
        std::env::current_dir()
            .map(|d| d.join(&path))
            .unwrap_or_else(|_| path.clone())
    });
    let rows = parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((absolute, rows))
}

/// Parses the text of a motion table.
pub(crate) fn parse(text: &str) -> Result<Vec<[f64; 2]>, String> {
    let mut rows: Vec<[f64; 2]> = Vec::new();
    let mut prev_line = 0;
    let mut header_allowed = true;
    for (i, line) in text.lines().enumerate() {
        let lineno = i + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let numbers: Vec<Option<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        let all_numbers = numbers.iter().all(Option::is_some);
        if header_allowed && !all_numbers {
            header_allowed = false;
            continue;
        }
        header_allowed = false;
        let shown = super::raw::truncate(line, 40);
        if fields.len() != 2 || !all_numbers {
            return Err(format!(
                "line {lineno}: expected two numbers `t, x` (s, m) separated by a comma or spaces, found `{shown}`"
            ));
        }
        let (t, x) = (numbers[0].unwrap_or_default(), numbers[1].unwrap_or_default());
        if !t.is_finite() || !x.is_finite() {
            return Err(format!("line {lineno}: `{shown}`: nan and inf are not allowed"));
        }
        if let Some(prev) = rows.last() {
            if t <= prev[0] {
                return Err(format!(
                    "line {lineno}: t = {t} s is not greater than t = {} s on line {prev_line}; t must increase strictly",
                    prev[0]
                ));
            }
        }
        rows.push([t, x]);
        prev_line = lineno;
    }
    if rows.len() < 2 {
        return Err(format!(
            "the table has {} data row{}; a motion table needs at least 2 rows `t, x`",
            rows.len(),
            if rows.len() == 1 { "" } else { "s" }
        ));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::parse;

    #[test]
    fn header_comments_and_separators() {
        let rows = parse("# paddle\nt,x\n0, 0\n0.5 0.01\n\n1.0;0.02\n").unwrap();
        assert_eq!(rows, vec![[0.0, 0.0], [0.5, 0.01], [1.0, 0.02]]);
        assert_eq!(parse("0\t1\n1\t2").unwrap(), vec![[0.0, 1.0], [1.0, 2.0]]);
    }

    #[test]
    fn errors_name_the_line() {
        assert!(parse("t,x\n0,0\n0,1\n").unwrap_err().contains("line 3"));
        assert!(parse("0,0\n1,x\n").unwrap_err().contains("line 2"));
        assert!(parse("0,0,0\n1,1,1\n").unwrap_err().contains("line 1"));
        assert!(parse("t,x\n0,0\n").unwrap_err().contains("1 data row"));
        assert!(parse("").unwrap_err().contains("0 data rows"));
        assert!(parse("0,nan\n1,1\n").unwrap_err().contains("nan"));
    }
}

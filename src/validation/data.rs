//! Tables of numbers (the runs' `probes.csv`, the reference CSVs) and the few operations the
//! comparisons need on records: interpolation, peaks, windows.

/// A CSV table of numbers: `#` comment lines, one header row, numeric rows.
#[derive(Clone, Debug, Default)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows (a cell that is not a number reads as NaN).
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Parses CSV text; lines starting with `#` and blank lines are skipped.
    pub fn parse(text: &str) -> Result<Table, String> {
        let mut lines = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'));
        let Some(h) = lines.next() else {
            return Ok(Table::default());
        };
        let header: Vec<String> = h.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (i, l) in lines.enumerate() {
            let row: Vec<f64> = l.split(',').map(|v| v.trim().parse().unwrap_or(f64::NAN)).collect();
            if row.len() != header.len() {
                return Err(format!(
                    "data row {} has {} cells, the header {}",
                    i + 1,
                    row.len(),
                    header.len()
                ));
            }
            rows.push(row);
        }
        Ok(Table { header, rows })
    }

    /// The index of column `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Column `name` (empty if absent).
    pub fn col(&self, name: &str) -> Vec<f64> {
        match self.index(name) {
            Some(j) => self.rows.iter().map(|r| r[j]).collect(),
            None => Vec::new(),
        }
    }

    /// The rows whose column `key` equals `value` (e.g. one gauge of a long-format file).
    pub fn filter_eq(&self, key: &str, value: f64) -> Table {
        let Some(j) = self.index(key) else {
            return Table {
                header: self.header.clone(),
                rows: Vec::new(),
            };
        };
        Table {
            header: self.header.clone(),
            rows: self.rows.iter().filter(|r| r[j] == value).cloned().collect(),
        }
    }

    /// `(x, y)` pairs of two columns, non-finite ones dropped.
    pub fn pairs(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        self.col(x)
            .into_iter()
            .zip(self.col(y))
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .collect()
    }
}

/// Linear interpolation of `(x, y)` points sorted by x; `None` outside their range.
pub fn interp(pts: &[(f64, f64)], x: f64) -> Option<f64> {
    if pts.is_empty() || x < pts[0].0 || x > pts[pts.len() - 1].0 {
        return None;
    }
    let i = pts.partition_point(|p| p.0 < x);
    if i == 0 {
        return Some(pts[0].1);
    }
    let (a, b) = (pts[i - 1], pts[i]);
    if b.0 == a.0 {
        return Some(b.1);
    }
    Some(a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
}

/// The largest y of the points with x in `[from, to]` and its x, refined by a parabola
/// through the three samples around it.
pub fn peak(pts: &[(f64, f64)], from: f64, to: f64) -> Option<(f64, f64)> {
    let idx: Vec<usize> = (0..pts.len()).filter(|&i| pts[i].0 >= from && pts[i].0 <= to).collect();
    let &i = idx.iter().max_by(|&&a, &&b| pts[a].1.total_cmp(&pts[b].1))?;
    if i == 0 || i + 1 >= pts.len() {
        return Some(pts[i]);
    }
    let (a, b, c) = (pts[i - 1].1, pts[i].1, pts[i + 1].1);
    let den = a - 2.0 * b + c;
    let dt = 0.5 * (pts[i + 1].0 - pts[i - 1].0);
    if den >= 0.0 || dt <= 0.0 {
        return Some(pts[i]);
    }
    let s = (0.5 * (a - c) / den).clamp(-1.0, 1.0);
    Some((pts[i].0 + s * dt, b - 0.25 * (a - c) * s))
}

/// Mean of the y of the points with x in `[from, to]`.
pub fn mean_over(pts: &[(f64, f64)], from: f64, to: f64) -> Option<f64> {
    let v: Vec<f64> = pts.iter().filter(|p| p.0 >= from && p.0 <= to).map(|p| p.1).collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Median of the y of the points with x in `[from, to]`.
pub fn median_over(pts: &[(f64, f64)], from: f64, to: f64) -> Option<f64> {
    let mut v: Vec<f64> = pts.iter().filter(|p| p.0 >= from && p.0 <= to).map(|p| p.1).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The first x at which y rises to `level` or above, interpolated between samples.
pub fn first_crossing(pts: &[(f64, f64)], level: f64, from: f64) -> Option<f64> {
    for w in pts.windows(2) {
        if w[1].0 < from {
            continue;
        }
        if w[0].1 < level && w[1].1 >= level {
            let f = (level - w[0].1) / (w[1].1 - w[0].1);
            return Some(w[0].0 + f * (w[1].0 - w[0].0));
        }
    }
    None
}

/// Least-squares slope and intercept of y against x.
pub fn linear_fit(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for p in pts {
        sxx += (p.0 - mx).powi(2);
        sxy += (p.0 - mx) * (p.1 - my);
    }
    (sxx > 0.0).then(|| (sxy / sxx, my - sxy / sxx * mx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_skips_comments_and_checks_widths() {
        let t = Table::parse("# source\n# more\nt,a\n0,1\n1,3\n").unwrap();
        assert_eq!(t.header, ["t", "a"]);
        assert_eq!(t.col("a"), [1.0, 3.0]);
        assert!(Table::parse("t,a\n0\n").is_err());
    }

    #[test]
    fn interpolation_peak_and_fit() {
        let pts = [(0.0, 0.0), (1.0, 2.0), (2.0, 4.0)];
        assert_eq!(interp(&pts, 1.5), Some(3.0));
        assert_eq!(interp(&pts, 2.5), None);
        // a parabola sampled off its vertex: the refined peak is the vertex
        let par: Vec<(f64, f64)> = (0..20)
            .map(|i| (i as f64 * 0.1, -(i as f64 * 0.1 - 1.03).powi(2)))
            .collect();
        let (x, y) = peak(&par, 0.0, 2.0).unwrap();
        assert!((x - 1.03).abs() < 1e-9 && y.abs() < 1e-9, "{x} {y}");
        let (s, b) = linear_fit(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]).unwrap();
        assert!((s - 2.0).abs() < 1e-12 && (b - 1.0).abs() < 1e-12);
        assert_eq!(first_crossing(&[(0.0, 0.0), (1.0, 1.0)], 0.5, 0.0), Some(0.5));
        assert_eq!(median_over(&[(0.0, 3.0), (1.0, 1.0), (2.0, 2.0)], 0.0, 2.0), Some(2.0));
    }
}

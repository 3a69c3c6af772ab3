//! ParaView output: VTK XML unstructured grids (`.vtu`) and time collections
//! (`.pvd`).
//!
//! # Coordinate mapping
//!
//! plunge is two-dimensional in the vertical plane `(x, z)`, with `z` pointing
//! up. VTK files are always 3D, and ParaView's default 2D camera looks down
//! the VTK `-Z` axis with VTK `+Y` up the screen. The writers here therefore
//! expect callers to map
//!
//! ```text
//! plunge (x, z)  ->  VTK (X, Y, Z) = (x, z, 0)
//! ```
//!
//! for points *and* vectors, so that a flume opens upright in ParaView without
//! touching the camera. [`points_xz`] and [`pad_vec2`] perform that mapping;
//! in ParaView the vertical component of a vector is therefore `Y` (e.g.
//! `velocity_Y`).
//!
//! # File layout
//!
//! [`write_vtu`] writes one `VTK_VERTEX` cell per particle and stores every
//! array as raw binary in a single `<AppendedData encoding="raw">` block:
//! each array is a little-endian `UInt64` byte count followed by the
//! little-endian values, and each `DataArray`'s `offset` counts bytes from the
//! first byte after the `_` marker. Points are `Float64`, connectivity and
//! offsets `Int64`, cell types `UInt8`. Files are written atomically
//! ([`crate::io::write_atomic_with`]).

use std::fmt::Write as _;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use super::atomic::write_atomic_with;
use super::format_f64;

/// VTK cell type id of a single point.
const VTK_VERTEX: u8 = 1;

/// One named per-point array of a `.vtu` file.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    /// Array name as ParaView shows it (escaped for XML on output).
    pub name: &'a str,
    /// Values, `components` per point, interleaved point by point.
    pub values: FieldValues<'a>,
}

impl<'a> Field<'a> {
    /// Scalar `f64` field.
    pub fn scalar(name: &'a str, data: &'a [f64]) -> Self {
        Field {
            name,
            values: FieldValues::F64 { data, components: 1 },
        }
    }

    /// Three-component `f64` vector field, `data = [x0, y0, z0, x1, ...]`
    /// (see [`pad_vec2`] for plunge's 2D vectors).
    pub fn vector(name: &'a str, data: &'a [f64]) -> Self {
        Field {
            name,
            values: FieldValues::F64 { data, components: 3 },
        }
    }
}

/// Typed storage of a [`Field`].
///
/// `components` is the number of values per point: 1 for scalars, 3 for
/// vectors (2D vectors must be padded, see [`pad_vec2`]); other counts are
/// accepted and written as generic multi-component arrays.
#[derive(Debug, Clone, Copy)]
pub enum FieldValues<'a> {
    /// Double precision values.
    F64 {
        /// `n_points * components` values.
        data: &'a [f64],
        /// Values per point.
        components: usize,
    },
    /// Single precision values (halves the file size of large outputs).
    F32 {
        /// `n_points * components` values.
        data: &'a [f32],
        /// Values per point.
        components: usize,
    },
    /// One byte per point, e.g. particle kind.
    U8(&'a [u8]),
    /// One unsigned 32-bit integer per point, e.g. particle id.
    U32(&'a [u32]),
}

impl FieldValues<'_> {
    fn vtk_type(&self) -> &'static str {
        match self {
            FieldValues::F64 { .. } => "Float64",
            FieldValues::F32 { .. } => "Float32",
            FieldValues::U8(_) => "UInt8",
            FieldValues::U32(_) => "UInt32",
        }
    }

    fn components(&self) -> usize {
        match *self {
            FieldValues::F64 { components, .. } | FieldValues::F32 { components, .. } => components,
            FieldValues::U8(_) | FieldValues::U32(_) => 1,
        }
    }

    fn len(&self) -> usize {
        match self {
            FieldValues::F64 { data, .. } => data.len(),
            FieldValues::F32 { data, .. } => data.len(),
            FieldValues::U8(d) => d.len(),
            FieldValues::U32(d) => d.len(),
        }
    }

    fn byte_len(&self) -> usize {
        let width = match self {
            FieldValues::F64 { .. } => 8,
            FieldValues::F32 { .. } | FieldValues::U32(_) => 4,
            FieldValues::U8(_) => 1,
        };
        self.len() * width
    }

    fn write_le(&self, w: &mut dyn Write) -> io::Result<()> {
        match self {
            FieldValues::F64 { data, .. } => write_le_iter(w, data.iter().map(|v| v.to_le_bytes())),
            FieldValues::F32 { data, .. } => write_le_iter(w, data.iter().map(|v| v.to_le_bytes())),
            FieldValues::U8(d) => w.write_all(d),
            FieldValues::U32(d) => write_le_iter(w, d.iter().map(|v| v.to_le_bytes())),
        }
    }
}

fn write_le_iter<const N: usize>(w: &mut dyn Write, it: impl Iterator<Item = [u8; N]>) -> io::Result<()> {
    for b in it {
        w.write_all(&b)?;
    }
    Ok(())
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Maps plunge's `(x, z)` positions to VTK points `(x, z, 0)` (see the
/// [module documentation](self)).
///
/// # Panics
/// If `x` and `z` differ in length.
pub fn points_xz(x: &[f64], z: &[f64]) -> Vec<[f64; 3]> {
    assert_eq!(x.len(), z.len(), "points_xz: x and z lengths differ");
    x.iter().zip(z).map(|(&x, &z)| [x, z, 0.0]).collect()
}

/// Interleaves a 2D vector field `(x, z)` into the 3-component layout
/// `[x0, z0, 0, x1, z1, 0, ...]` that matches [`points_xz`].
///
/// # Panics
/// If `x` and `z` differ in length.
pub fn pad_vec2(x: &[f64], z: &[f64]) -> Vec<f64> {
    assert_eq!(x.len(), z.len(), "pad_vec2: x and z lengths differ");
    let mut out = Vec::with_capacity(3 * x.len());
    for (&a, &b) in x.iter().zip(z) {
        out.extend_from_slice(&[a, b, 0.0]);
    }
    out
}

/// Escapes the five XML special characters for use in an attribute value.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Inverse of [`xml_escape`] (plus numeric character references).
fn xml_unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        rest = &rest[i..];
        let Some(end) = rest.find(';') else {
            break;
        };
        let ent = &rest[1..end];
        let decoded = match ent {
            "amp" => Some('&'),
            "lt" => Some('<'),
            "gt" => Some('>'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ => ent
                .strip_prefix("#x")
                .and_then(|h| u32::from_str_radix(h, 16).ok())
                .or_else(|| ent.strip_prefix('#').and_then(|d| d.parse().ok()))
                .and_then(char::from_u32),
        };
        match decoded {
            Some(c) => {
                out.push(c);
                rest = &rest[end + 1..];
            }
            None => {
                out.push('&');
                rest = &rest[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// Writes a VTK XML UnstructuredGrid (`.vtu`) with one vertex cell per point
/// and the given per-point fields, atomically.
///
/// `points` are VTK coordinates; use [`points_xz`] for plunge's `(x, z)`
/// positions. Each field must hold `points.len() * components` values.
/// Values are written verbatim (NaN included), so a NaN in the file is a NaN
/// in the simulation.
///
/// # Errors
/// `InvalidInput` when a field's length does not match, a field has zero
/// components, or two fields share a name; otherwise any I/O error.
pub fn write_vtu(path: &Path, points: &[[f64; 3]], fields: &[Field<'_>]) -> io::Result<()> {
    let n = points.len();
    for (i, f) in fields.iter().enumerate() {
        let c = f.values.components();
        if c == 0 {
            return Err(invalid(format!("field '{}' has zero components", f.name)));
        }
        if f.values.len() != n * c {
            return Err(invalid(format!(
                "field '{}' has {} values, expected {} points x {} components",
                f.name,
                f.values.len(),
                n,
                c
            )));
        }
        if fields[..i].iter().any(|g| g.name == f.name) {
            return Err(invalid(format!("duplicate field name '{}'", f.name)));
        }
    }

    // Header with offsets into the appended block.
    let mut offset: u64 = 0;
    let mut next = |bytes: usize| {
        let o = offset;
        offset += 8 + bytes as u64;
        o
    };
    let mut xml = String::new();
    let _ = writeln!(xml, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        xml,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    );
    let _ = writeln!(xml, "  <UnstructuredGrid>");
    let _ = writeln!(xml, "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    if fields.is_empty() {
        let _ = writeln!(xml, "      <PointData/>");
    } else {
        let _ = writeln!(xml, "      <PointData>");
        for f in fields {
            let _ = writeln!(
                xml,
                "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>",
                f.values.vtk_type(),
                xml_escape(f.name),
                f.values.components(),
                next(f.values.byte_len())
            );
        }
        let _ = writeln!(xml, "      </PointData>");
    }
    let _ = writeln!(xml, "      <Points>");
    let _ = writeln!(
        xml,
        "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\"/>",
        next(24 * n)
    );
    let _ = writeln!(xml, "      </Points>");
    let _ = writeln!(xml, "      <Cells>");
    let _ = writeln!(
        xml,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/>",
        next(8 * n)
    );
    let _ = writeln!(
        xml,
        "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/>",
        next(8 * n)
    );
    let _ = writeln!(
        xml,
        "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{}\"/>",
        next(n)
    );
    let _ = writeln!(xml, "      </Cells>");
    let _ = writeln!(xml, "    </Piece>");
    let _ = writeln!(xml, "  </UnstructuredGrid>");
    let _ = write!(xml, "  <AppendedData encoding=\"raw\">\n   _");

    write_atomic_with(path, |w| {
        w.write_all(xml.as_bytes())?;
        for f in fields {
            w.write_all(&(f.values.byte_len() as u64).to_le_bytes())?;
            f.values.write_le(w)?;
        }
        w.write_all(&(24 * n as u64).to_le_bytes())?;
        for p in points {
            for c in p {
                w.write_all(&c.to_le_bytes())?;
            }
        }
        w.write_all(&(8 * n as u64).to_le_bytes())?;
        write_le_iter(w, (0..n as i64).map(i64::to_le_bytes))?;
        w.write_all(&(8 * n as u64).to_le_bytes())?;
        write_le_iter(w, (1..=n as i64).map(i64::to_le_bytes))?;
        w.write_all(&(n as u64).to_le_bytes())?;
        for _ in 0..n {
            w.write_all(&[VTK_VERTEX])?;
        }
        w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    })
}

/// One time step of a [`Pvd`] collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Simulation time (s).
    pub time: f64,
    /// Data file, relative to the directory of the `.pvd` file.
    pub file: String,
}

/// A ParaView time collection (`.pvd`) listing one `.vtu` file per output
/// time.
///
/// The collection is kept in memory and [`write`](Pvd::write) rewrites the
/// whole file atomically, so it can be called after every [`push`](Pvd::push)
/// and a killed run always leaves a valid collection. To resume a run, use
/// [`load_or_new`](Pvd::load_or_new) then [`truncate_after`](Pvd::truncate_after)
/// with the restart time.
#[derive(Debug, Clone)]
pub struct Pvd {
    path: PathBuf,
    entries: Vec<PvdEntry>,
}

impl Pvd {
    /// Empty collection to be written at `path`.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Pvd {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// Reads the collection at `path` if the file exists, otherwise returns an
    /// empty one.
    ///
    /// # Errors
    /// I/O errors other than "not found", and `InvalidData` when a
    /// `<DataSet>` entry lacks a parsable `timestep` or a `file`.
    pub fn load_or_new(path: impl Into<PathBuf>) -> io::Result<Self> {
        let path = path.into();
        let text = match fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Pvd::new(path)),
            Err(e) => return Err(e),
        };
        let mut entries = Vec::new();
        let mut rest = text.as_str();
        while let Some(i) = rest.find("<DataSet") {
            rest = &rest[i + "<DataSet".len()..];
            let end = rest.find('>').ok_or_else(|| bad_pvd(&path, "unterminated DataSet"))?;
            let tag = &rest[..end];
            let time = attr(tag, "timestep")
                .and_then(|t| t.trim().parse::<f64>().ok())
                .ok_or_else(|| bad_pvd(&path, "DataSet without a valid timestep"))?;
            let file = attr(tag, "file").ok_or_else(|| bad_pvd(&path, "DataSet without file"))?;
            entries.push(PvdEntry { time, file });
            rest = &rest[end..];
        }
        Ok(Pvd { path, entries })
    }

    /// Location of the `.pvd` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Entries in file order.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// Records that `file` (relative to the `.pvd`'s directory) holds the
    /// state at `time`. An existing entry for the same file is replaced, so a
    /// resumed run that rewrites a frame does not list it twice. Call
    /// [`write`](Pvd::write) to update the file on disk.
    pub fn push(&mut self, time: f64, file: &str) {
        self.entries.retain(|e| e.file != file);
        self.entries.push(PvdEntry {
            time,
            file: file.to_owned(),
        });
    }

    /// Drops every entry later than `time` (for resuming from a checkpoint at
    /// `time`). The data files themselves are left alone. Call
    /// [`write`](Pvd::write) to update the file on disk.
    pub fn truncate_after(&mut self, time: f64) {
        self.entries.retain(|e| e.time <= time);
    }

    /// Rewrites the `.pvd` file atomically.
    pub fn write(&self) -> io::Result<()> {
        let mut xml = String::new();
        xml.push_str("<?xml version=\"1.0\"?>\n");
        xml.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
        xml.push_str("  <Collection>\n");
        for e in &self.entries {
            let _ = writeln!(
                xml,
                "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
                format_f64(e.time),
                xml_escape(&e.file)
            );
        }
        xml.push_str("  </Collection>\n</VTKFile>\n");
        super::write_atomic(&self.path, xml.as_bytes())
    }
}

fn bad_pvd(path: &Path, what: &str) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, format!("{}: {what}", path.display()))
}

/// Value of attribute `name` in the inside of an XML start tag.
fn attr(tag: &str, name: &str) -> Option<String> {
    let mut rest = tag;
    loop {
        let i = rest.find(name)?;
        let before_ok = i == 0 || rest.as_bytes()[i - 1].is_ascii_whitespace();
        let after = rest[i + name.len()..].trim_start();
        if before_ok {
            if let Some(v) = after.strip_prefix('=') {
                let v = v.trim_start();
                let q = v.chars().next()?;
                if q == '"' || q == '\'' {
                    let body = &v[1..];
                    let end = body.find(q)?;
                    return Some(xml_unescape(&body[..end]));
                }
            }
        }
        rest = &rest[i + name.len()..];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_round_trip() {
        let s = "a<b>&\"c'd/é";
        assert_eq!(xml_unescape(&xml_escape(s)), s);
        assert_eq!(xml_unescape("&#65;&#x42;&bogus;"), "AB&bogus;");
    }

    #[test]
    fn attr_parsing() {
        let tag = r#" timestep="0.5" group="" part='0' file="a&amp;b.vtu"/"#;
        assert_eq!(attr(tag, "timestep").as_deref(), Some("0.5"));
        assert_eq!(attr(tag, "file").as_deref(), Some("a&b.vtu"));
        assert_eq!(attr(tag, "part").as_deref(), Some("0"));
        assert_eq!(attr(tag, "missing"), None);
        // "step" must not match inside "timestep".
        assert_eq!(attr(tag, "step"), None);
    }

    #[test]
    fn mapping_helpers() {
        assert_eq!(
            points_xz(&[1.0, 2.0], &[3.0, 4.0]),
            vec![[1.0, 3.0, 0.0], [2.0, 4.0, 0.0]]
        );
        assert_eq!(pad_vec2(&[1.0, 2.0], &[3.0, 4.0]), vec![1.0, 3.0, 0.0, 2.0, 4.0, 0.0]);
    }

    #[test]
    fn rejects_bad_fields() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.vtu");
        let pts = [[0.0; 3]; 2];
        let short = [1.0];
        let err = write_vtu(&p, &pts, &[Field::scalar("rho", &short)]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        let ok = [1.0, 2.0];
        let err = write_vtu(&p, &pts, &[Field::scalar("a", &ok), Field::scalar("a", &ok)]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert!(!p.exists());
    }
}

//! Integration tests of the file writers of `plunge::io` (VTK, PVD, CSV,
//! JSON), reading the files back with independent minimal parsers.

use std::collections::HashMap;
use std::fs;
use std::path::Path;

use plunge::io::{pad_vec2, points_xz, write_json, write_table, write_vtu, CsvWriter, Field, FieldValues, Pvd};

/// One `<DataArray>` of a parsed `.vtu` file.
#[derive(Debug)]
struct Array {
    ty: String,
    components: usize,
    offset: usize,
    bytes: Vec<u8>,
}

impl Array {
    fn f64s(&self) -> Vec<f64> {
        assert_eq!(self.ty, "Float64");
        self.bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
    fn f32s(&self) -> Vec<f32> {
        assert_eq!(self.ty, "Float32");
        self.bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
    fn i64s(&self) -> Vec<i64> {
        assert_eq!(self.ty, "Int64");
        self.bytes
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
    fn u32s(&self) -> Vec<u32> {
        assert_eq!(self.ty, "UInt32");
        self.bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let end = tag[i..].find('"')?;
    Some(&tag[i..i + end])
}

fn width(ty: &str) -> usize {
    match ty {
        "Float64" | "Int64" | "UInt64" => 8,
        "Float32" | "Int32" | "UInt32" => 4,
        "UInt8" | "Int8" => 1,
        other => panic!("unexpected type {other}"),
    }
}

/// Minimal reader of the appended-raw `.vtu` layout written by `write_vtu`:
/// returns the number of points and the arrays by name, after checking that
/// every size and offset is consistent and the blocks tile the appended
/// section exactly.
fn read_vtu(path: &Path) -> (usize, HashMap<String, Array>) {
    let bytes = fs::read(path).unwrap();
    let marker = b"<AppendedData encoding=\"raw\">";
    let tag_at = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("AppendedData present");
    let header = std::str::from_utf8(&bytes[..tag_at]).expect("XML header is UTF-8");
    assert!(header.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""));
    assert!(header.contains("byte_order=\"LittleEndian\""));
    assert!(header.contains("header_type=\"UInt64\""));
    let underscore = tag_at + marker.len() + bytes[tag_at + marker.len()..].iter().position(|&b| b == b'_').unwrap();
    let data = underscore + 1;
    let tail = b"\n  </AppendedData>\n</VTKFile>\n";
    assert!(bytes.ends_with(tail), "file ends with the closing tags");
    let data_end = bytes.len() - tail.len();

    let piece = &header[header.find("<Piece").unwrap()..];
    let n: usize = attr(piece, "NumberOfPoints").unwrap().parse().unwrap();
    let cells: usize = attr(piece, "NumberOfCells").unwrap().parse().unwrap();
    assert_eq!(n, cells);

    let mut arrays = HashMap::new();
    let mut rest = header;
    while let Some(i) = rest.find("<DataArray") {
        let end = rest[i..].find("/>").unwrap() + i;
        let tag = &rest[i..end];
        rest = &rest[end..];
        assert_eq!(attr(tag, "format"), Some("appended"));
        let ty = attr(tag, "type").unwrap().to_owned();
        let name = attr(tag, "Name").unwrap().to_owned();
        let components = attr(tag, "NumberOfComponents").map_or(1, |c| c.parse().unwrap());
        let offset: usize = attr(tag, "offset").unwrap().parse().unwrap();
        let at = data + offset;
        let len = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
        assert_eq!(len, n * components * width(&ty), "byte count of {name}");
        assert!(at + 8 + len <= data_end, "{name} inside the appended block");
        let arr = Array {
            ty,
            components,
            offset,
            bytes: bytes[at + 8..at + 8 + len].to_vec(),
        };
        assert!(arrays.insert(name, arr).is_none(), "unique names");
    }
    // Blocks are contiguous, in order, and fill the appended section.
    let mut blocks: Vec<(usize, usize)> = arrays.values().map(|a| (a.offset, a.bytes.len())).collect();
    blocks.sort();
    let mut expect = 0;
    for (off, len) in blocks {
        assert_eq!(off, expect, "contiguous blocks");
        expect = off + 8 + len;
    }
    assert_eq!(data + expect, data_end, "no gap before </AppendedData>");
    (n, arrays)
}

#[test]
fn io_vtu_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("frames/frame_000001.vtu");
    let x = [0.0, 0.1, 0.2, 12.95];
    let z = [0.0, 0.05, 0.6, 1.0];
    let ux = [1.0, -2.0, 0.5, 0.0];
    let uz = [0.0, 0.25, -1.0, 3.0];
    let p = [101325.0, 0.0, -12.5, 7.0];
    let rho32 = [1000.0f32, 999.5, 1001.25, 1000.0];
    let kind = [0u8, 0, 1, 2];
    let id = [7u32, 8, 9, 4_000_000_000];
    let points = points_xz(&x, &z);
    let vel = pad_vec2(&ux, &uz);
    write_vtu(
        &path,
        &points,
        &[
            Field::vector("velocity", &vel),
            Field::scalar("pressure <Pa>", &p),
            Field {
                name: "rho",
                values: FieldValues::F32 {
                    data: &rho32,
                    components: 1,
                },
            },
            Field {
                name: "kind",
                values: FieldValues::U8(&kind),
            },
            Field {
                name: "id",
                values: FieldValues::U32(&id),
            },
        ],
    )
    .unwrap();

    let text = String::from_utf8_lossy(&fs::read(&path).unwrap()).into_owned();
    assert!(text.contains("Name=\"pressure &lt;Pa&gt;\""), "names are XML-escaped");

    let (n, a) = read_vtu(&path);
    assert_eq!(n, 4);
    let pts = a["Points"].f64s();
    assert_eq!(a["Points"].components, 3);
    assert!(pts.iter().all(|v| v.is_finite()), "NaN-free points");
    for i in 0..n {
        // (x, z) -> VTK (x, z, 0): vertical is VTK Y.
        assert_eq!(&pts[3 * i..3 * i + 3], &[x[i], z[i], 0.0]);
    }
    let v = a["velocity"].f64s();
    assert_eq!(a["velocity"].components, 3);
    assert_eq!(v, vec![1.0, 0.0, 0.0, -2.0, 0.25, 0.0, 0.5, -1.0, 0.0, 0.0, 3.0, 0.0]);
    assert!(v.iter().all(|v| v.is_finite()));
    assert_eq!(a["pressure &lt;Pa&gt;"].f64s(), p.to_vec());
    assert_eq!(a["rho"].f32s(), rho32.to_vec());
    assert_eq!(a["kind"].ty, "UInt8");
    assert_eq!(a["kind"].bytes, kind.to_vec());
    assert_eq!(a["id"].u32s(), id.to_vec());
    assert_eq!(a["connectivity"].i64s(), vec![0, 1, 2, 3]);
    assert_eq!(a["offsets"].i64s(), vec![1, 2, 3, 4]);
    assert_eq!(a["types"].ty, "UInt8");
    assert_eq!(a["types"].bytes, vec![1u8; 4], "VTK_VERTEX cells");
}

#[test]
fn io_vtu_empty_and_large() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.vtu");
    write_vtu(&empty, &[], &[]).unwrap();
    let (n, a) = read_vtu(&empty);
    assert_eq!(n, 0);
    assert_eq!(a.len(), 4); // Points, connectivity, offsets, types

    let n = 20_000;
    let x: Vec<f64> = (0..n).map(|i| (i % 200) as f64 * 0.01).collect();
    let z: Vec<f64> = (0..n).map(|i| (i / 200) as f64 * 0.01).collect();
    let rho: Vec<f64> = (0..n).map(|i| 1000.0 + i as f64 * 1e-3).collect();
    let big = dir.path().join("big.vtu");
    write_vtu(&big, &points_xz(&x, &z), &[Field::scalar("rho", &rho)]).unwrap();
    let (m, a) = read_vtu(&big);
    assert_eq!(m, n);
    assert_eq!(a["rho"].f64s(), rho);
    assert_eq!(a["offsets"].i64s().last(), Some(&(n as i64)));
}

#[test]
fn io_pvd_append_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run/particles.pvd");
    let mut pvd = Pvd::new(&path);
    for (k, t) in [0.0, 0.05, 0.1, 0.15].into_iter().enumerate() {
        pvd.push(t, &format!("frames/frame_{k:06}.vtu"));
        pvd.write().unwrap();
    }
    let text = fs::read_to_string(&path).unwrap();
    assert!(text.contains("<VTKFile type=\"Collection\""));
    assert!(text.contains("timestep=\"0.05\""));
    assert_eq!(text.matches("<DataSet").count(), 4);

    // Resume from a checkpoint at t = 0.1.
    let mut resumed = Pvd::load_or_new(&path).unwrap();
    assert_eq!(resumed.entries().len(), 4);
    assert_eq!(resumed.entries()[1].time, 0.05);
    assert_eq!(resumed.entries()[1].file, "frames/frame_000001.vtu");
    resumed.truncate_after(0.1);
    assert_eq!(resumed.entries().len(), 3);
    // Re-writing frame 2 after resume replaces, not duplicates, its entry.
    resumed.push(0.1, "frames/frame_000002.vtu");
    resumed.push(0.15, "frames/frame_000003.vtu");
    resumed.write().unwrap();
    let again = Pvd::load_or_new(&path).unwrap();
    let times: Vec<f64> = again.entries().iter().map(|e| e.time).collect();
    assert_eq!(times, vec![0.0, 0.05, 0.1, 0.15]);

    // Missing file: empty collection.
    let fresh = Pvd::load_or_new(dir.path().join("none.pvd")).unwrap();
    assert!(fresh.entries().is_empty());
}

#[test]
fn io_csv_stream_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("probes/gauges.csv");
    let header: Vec<String> = ["t", "eta_1", "eta_2"].iter().map(|s| s.to_string()).collect();
    {
        let mut w = CsvWriter::create(&path, &header).unwrap();
        w.write_row(&[0.0, 0.1, f64::NAN]).unwrap();
        w.write_row(&[0.01, 1.0 / 3.0, -2.5e-12]).unwrap();
        w.write_row(&[0.02, 6.02e23, f64::INFINITY]).unwrap();
        w.write_row(&[0.03, 0.0, 0.0]).unwrap();
        assert!(w.write_row(&[1.0]).is_err(), "wrong row length");
        w.flush().unwrap();
    }
    let text = fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,eta_1,eta_2");
    assert_eq!(lines[1], "0.0,0.1,nan");
    // Full precision: values parse back bit for bit.
    let back: Vec<f64> = lines[2].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(back, vec![0.01, 1.0 / 3.0, -2.5e-12]);
    assert_eq!(lines[3], "0.02,6.02e23,inf");

    // Simulate a kill in the middle of a row.
    fs::write(&path, format!("{text}0.04,0.12")).unwrap();
    {
        let mut w = CsvWriter::open_append(&path, &header, Some(0.015)).unwrap();
        w.write_row(&[0.02, 9.0, 9.0]).unwrap();
    } // dropped: flushed
    let text = fs::read_to_string(&path).unwrap();
    assert_eq!(
        text,
        "t,eta_1,eta_2\n0.0,0.1,nan\n0.01,0.3333333333333333,-2.5e-12\n0.02,9.0,9.0\n"
    );

    // No limit: keep all complete rows, only drop the cut-off line.
    fs::write(&path, format!("{text}0.03,1")).unwrap();
    drop(CsvWriter::open_append(&path, &header, None).unwrap());
    assert_eq!(fs::read_to_string(&path).unwrap(), text);

    // A different header is refused and the file left alone.
    let other = ["t", "u"];
    let err = CsvWriter::open_append(&path, &other, None).unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidData);
    assert_eq!(fs::read_to_string(&path).unwrap(), text);

    // A missing file is created.
    let new = dir.path().join("new.csv");
    let mut w = CsvWriter::open_append(&new, &["t", "u"], Some(1.0)).unwrap();
    w.write_row(&[0.5, 1.5]).unwrap();
    w.sync().unwrap();
    assert_eq!(fs::read_to_string(&new).unwrap(), "t,u\n0.5,1.5\n");
}

#[test]
fn io_table_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("profile.csv");
    write_table(&path, &["z", "u"], &[vec![0.0, 0.0], vec![0.01, 0.25]]).unwrap();
    assert_eq!(fs::read_to_string(&path).unwrap(), "z,u\n0.0,0.0\n0.01,0.25\n");
    assert!(write_table(&path, &["z", "u"], &[vec![1.0]]).is_err());
    assert!(write_table(&path, &["z,u"], &[]).is_err());

    let json = dir.path().join("meta/summary.json");
    let mut m = HashMap::new();
    m.insert("dx", 0.01);
    write_json(&json, &m).unwrap();
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["dx"], 0.01);
}

#[test]
fn io_csv_header_from_vec_of_strings() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.csv");
    let mut header = vec!["t".to_string()];
    header.push("u".to_string());
    let mut w = CsvWriter::create(&path, &header).unwrap();
    assert_eq!(w.columns(), 2);
    w.write_row(&[0.0, 1.0]).unwrap();
    drop(w);
    let w = CsvWriter::open_append(&path, &header, Some(0.0)).unwrap();
    assert_eq!(w.path(), path.as_path());
}

/// Stops a run once it has gone on for `after` wall-clock seconds, reading `probes.csv` then.
struct ReadProbesAfter {
    after: f64,
    path: std::path::PathBuf,
    lines: Option<usize>,
}

impl plunge::run::Observer for ReadProbesAfter {
    fn progress(&mut self, p: &plunge::run::Progress) {
        if self.lines.is_none() && p.elapsed >= self.after {
            self.lines = Some(fs::read_to_string(&self.path).map(|t| t.lines().count()).unwrap_or(0));
        }
    }
    fn message(&mut self, _: &str) {}
    fn stop_requested(&mut self) -> Option<i32> {
        self.lines.map(|_| 15)
    }
}

#[test]
fn probes_reach_the_file_while_the_run_goes_on() {
    // no frames and no checkpoint within the run: only the periodic flush writes the rows
    let text = super::watch::TANK.replace(
        "end_time = 1.0\n",
        "end_time = 100.0\nprobe_every = 0.001\noutput_every = 0.0\ncheckpoint_every = 600.0\n",
    ) + "[[probe]]\nname = \"h\"\nkind = \"elevation\"\nx = 0.2\n";
    assert!(text.contains("end_time = 100.0"));
    let c = plunge::case::parse(&text, Path::new("streamed.toml")).unwrap();
    let out = std::env::temp_dir().join(format!("plunge-streamed-{}", std::process::id()));
    let _ = fs::remove_dir_all(&out);
    let after = 1.5 * plunge::run::PROBE_FLUSH_SECONDS;
    let mut obs = ReadProbesAfter {
        after,
        path: out.join("probes.csv"),
        lines: None,
    };
    let r = plunge::run::run(&c, Path::new("streamed.toml"), &out, &mut obs);
    assert!(r.is_err(), "the run stops when asked, before its end");
    let lines = obs.lines.expect("the observer read probes.csv");
    // the header and at least one row per flush interval (rows come every simulated ms)
    assert!(lines >= 2, "probes.csv held {lines} line(s) after {after} s of running");
    let _ = fs::remove_dir_all(&out);
}

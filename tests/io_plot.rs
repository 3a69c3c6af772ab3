//! Integration tests of the PNG figures of `plunge::io::plot`: the files
//! decode, have the expected size and actually show the data.

use std::path::Path;

use plunge::io::{particles_png, series_png, viridis, ParticlePlot, PlotError, Series, SeriesStyle};

/// A toy flume: still water of depth 0.6 m over a 13 m tank, with a wave
/// crest near x = 8 m, a bottom of two wall layers (edge + dummy) and a
/// free-surface line.
/// Particle arrays `(x, z, value, kind)` and a free-surface line.
type Snapshot = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<u8>, Vec<[f64; 2]>);

fn flume(dx: f64) -> Snapshot {
    let (mut x, mut z, mut v, mut k) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let eta = |x: f64| 0.6 + 0.15 * (-(x - 8.0f64).powi(2) / 0.5).exp();
    let nx = (13.0 / dx) as usize;
    for i in 0..nx {
        let xi = (i as f64 + 0.5) * dx;
        let mut zj = 0.5 * dx;
        while zj < eta(xi) {
            x.push(xi);
            z.push(zj);
            v.push((eta(xi) - 0.6) * 10.0 * zj / eta(xi));
            k.push(0);
            zj += dx;
        }
        for layer in 0..3 {
            x.push(xi);
            z.push(-(layer as f64 + 0.5) * dx);
            v.push(0.0);
            k.push(if layer == 0 { 1 } else { 2 });
        }
    }
    let surface = (0..=260).map(|i| i as f64 * 0.05).map(|x| [x, eta(x)]).collect();
    (x, z, v, k, surface)
}

fn decode(path: &Path) -> image::RgbImage {
    image::open(path).expect("PNG decodes").to_rgb8()
}

/// Number of pixels close to some colour of the viridis map but not grey.
fn colour_map_pixels(img: &image::RgbImage) -> usize {
    let lut: Vec<[u8; 3]> = (0..=64).map(|i| viridis(i as f64 / 64.0)).collect();
    img.pixels()
        .filter(|p| {
            let [r, g, b] = p.0;
            let grey = r.abs_diff(g) < 8 && g.abs_diff(b) < 8;
            !grey
                && lut
                    .iter()
                    .any(|c| c[0].abs_diff(r) as u32 + c[1].abs_diff(g) as u32 + c[2].abs_diff(b) as u32 <= 12)
        })
        .count()
}

#[test]
fn io_particles_png_wide_flume() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("figs/flume.png");
    let (x, z, v, k, surface) = flume(0.02);
    let opts = ParticlePlot {
        title: "Plunging breaker, t = 12.30 s".into(),
        field_label: "|u| (m/s)".into(),
        range: Some((0.0, 1.5)),
        view: Some(([0.0, 13.0], [-0.1, 1.0])),
        width_px: 2000,
        surface: Some(surface),
        dot_px: None,
    };
    particles_png(&path, &x, &z, &v, &k, &opts).unwrap();
    let img = decode(&path);
    assert_eq!(img.width(), 2000);
    // Equal aspect: 13 m x 1.1 m into ~1876 px -> plot ~160 px, plus frame.
    assert!(img.height() > 250 && img.height() < 600, "height {}", img.height());
    assert!(colour_map_pixels(&img) > 20_000, "fluid is coloured");
    let grey = img
        .pixels()
        .filter(|p| p.0 == [105, 105, 105] || p.0 == [175, 175, 175])
        .count();
    assert!(grey > 1000, "walls are grey ({grey})");
    // No temporary file left behind.
    assert_eq!(std::fs::read_dir(path.parent().unwrap()).unwrap().count(), 1);
}

#[test]
fn io_particles_png_auto_view_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dam.png");
    // Dam-break column 0.6 m x 1.2 m in a 1.6 m tank.
    let dx = 0.02;
    let (mut x, mut z, mut v, mut k) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for i in 0..30 {
        for j in 0..60 {
            x.push((i as f64 + 0.5) * dx);
            z.push((j as f64 + 0.5) * dx);
            v.push(1000.0 * 9.81 * (1.2 - z.last().unwrap()));
            k.push(0);
        }
    }
    for i in 0..80 {
        x.push((i as f64 + 0.5) * dx);
        z.push(-0.5 * dx);
        v.push(0.0);
        k.push(1);
    }
    v[5] = f64::NAN; // drawn in a warning colour, not fatal
    let opts = ParticlePlot {
        field_label: "p (Pa)".into(),
        width_px: 900,
        ..ParticlePlot::default()
    };
    particles_png(&path, &x, &z, &v, &k, &opts).unwrap();
    let img = decode(&path);
    assert_eq!(img.width(), 900);
    assert!(img.height() > 700, "tall view gives a tall image");
    assert!(colour_map_pixels(&img) > 10_000);
}

#[test]
fn io_particles_png_rejects_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.png");
    let opts = ParticlePlot::default();
    let err = particles_png(&path, &[0.0], &[0.0, 1.0], &[0.0], &[0], &opts).unwrap_err();
    assert!(matches!(err, PlotError::Input(_)));
    let opts = ParticlePlot {
        view: Some(([1.0, 1.0], [0.0, 1.0])),
        ..ParticlePlot::default()
    };
    let err = particles_png(&path, &[0.0], &[0.0], &[0.0], &[0], &opts).unwrap_err();
    assert!(matches!(err, PlotError::Input(_)));
    assert!(!path.exists());
}

#[test]
fn io_series_png_with_legend() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dam_front.png");
    // Surge front Z = x/a against T = t sqrt(2g/a), model line and "data".
    let model: Vec<(f64, f64)> = (0..=60)
        .map(|i| {
            let t = i as f64 * 0.05;
            (t, 1.0 + 0.4 * t * t / (1.0 + 0.2 * t))
        })
        .collect();
    let data: Vec<(f64, f64)> = [
        (0.41, 1.11),
        (0.84, 1.22),
        (1.19, 1.44),
        (1.43, 1.67),
        (1.63, 1.89),
        (1.83, 2.11),
        (1.98, 2.33),
        (2.20, 2.56),
        (2.32, 2.78),
        (2.51, 3.0),
    ]
    .to_vec();
    let series = [
        Series {
            name: "plunge, dx = H/50".into(),
            points: model,
            style: SeriesStyle::Line,
        },
        Series {
            name: "Martin & Moyce (1952)".into(),
            points: data,
            style: SeriesStyle::Markers,
        },
        Series {
            name: String::new(),
            points: vec![(0.0, f64::NAN), (1.0, 2.0)],
            style: SeriesStyle::Line,
        },
    ];
    series_png(&path, "Dam-break surge front", "T = t (2g/a)^0.5", "Z = x/a", &series).unwrap();
    let img = decode(&path);
    assert_eq!((img.width(), img.height()), (1200, 800));
    let blue = img.pixels().filter(|p| p.0 == [31, 119, 180]).count();
    let orange = img.pixels().filter(|p| p.0 == [255, 127, 14]).count();
    assert!(blue > 500 && orange > 100, "blue {blue}, orange {orange}");
    let dark = img.pixels().filter(|p| p.0.iter().all(|&c| c < 60)).count();
    assert!(dark > 2000, "text and axes drawn ({dark})");
}

#[test]
fn io_series_png_empty_series() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.png");
    series_png(&path, "", "t (s)", "eta (m)", &[]).unwrap();
    let img = decode(&path);
    assert_eq!((img.width(), img.height()), (1200, 800));
}

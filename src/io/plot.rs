//! PNG figures drawn with [`plotters`]: particle snapshots coloured by a
//! field ([`particles_png`]) and x–y series such as gauge records or
//! validation curves ([`series_png`]).
//!
//! Text uses DejaVu Sans embedded in the binary (`assets/DejaVuSans.ttf`), so
//! figures look the same on every machine whatever fonts are installed.
//! Files are written atomically, like every writer of [`crate::io`].
//!
//! Coordinates are plunge's `(x, z)`, in metres, with `z` up; particle plots
//! use an equal aspect ratio, so a 13 m × 1 m flume gives a wide, flat
//! figure.

use std::fmt::Display;
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use super::atomic::{commit, temp_beside};

/// DejaVu Sans, see `assets/README.md` for its licence.
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Family name under which the embedded font is registered.
const FONT: &str = "sans-serif";

/// Errors of the plotting functions.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The arguments cannot be plotted (mismatched lengths, empty ranges...).
    #[error("invalid plot input: {0}")]
    Input(String),
    /// The embedded font could not be loaded.
    #[error("the embedded font could not be registered")]
    Font,
    /// plotters failed while drawing or encoding the image.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// Creating or renaming the output file failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

fn draw_err<E: Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

type Root<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Renders into a temporary PNG next to `path` and renames it over `path`.
fn render_png<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), PlotError>
where
    F: FnOnce(&Root<'_>) -> Result<(), PlotError>,
{
    ensure_font()?;
    let tmp = temp_beside(path, ".png")?;
    {
        let root = BitMapBackend::new(tmp.path(), size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    commit(tmp, path)?;
    Ok(())
}

/// Viridis, sampled at 33 evenly spaced points from matplotlib's table
/// (which is CC0); linear interpolation in between stays within 3/255 of the
/// full table.
const VIRIDIS: [[u8; 3]; 33] = [
    [68, 1, 84],
    [71, 13, 96],
    [72, 24, 106],
    [72, 35, 116],
    [71, 45, 123],
    [69, 55, 129],
    [66, 64, 134],
    [62, 73, 137],
    [59, 82, 139],
    [55, 91, 141],
    [51, 99, 141],
    [47, 107, 142],
    [44, 114, 142],
    [41, 122, 142],
    [38, 130, 142],
    [35, 137, 142],
    [33, 145, 140],
    [31, 152, 139],
    [31, 160, 136],
    [34, 167, 133],
    [40, 174, 128],
    [50, 182, 122],
    [63, 188, 115],
    [78, 195, 107],
    [94, 201, 98],
    [112, 207, 87],
    [132, 212, 75],
    [152, 216, 62],
    [173, 220, 48],
    [194, 223, 35],
    [216, 226, 25],
    [236, 229, 27],
    [253, 231, 37],
];

/// The viridis colour map (perceptually uniform, colour-blind safe):
/// `t` in `[0, 1]` (clamped; NaN maps to 0) to sRGB.
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |k: usize| (a[k] as f64 + f * (b[k] as f64 - a[k] as f64)).round() as u8;
    [mix(0), mix(1), mix(2)]
}

fn viridis_rgb(t: f64) -> RGBColor {
    let [r, g, b] = viridis(t);
    RGBColor(r, g, b)
}

/// Colour of edge-wall particles (kind 1).
const EDGE_WALL: RGBColor = RGBColor(105, 105, 105);
/// Colour of dummy-wall particles (kind 2 and any other non-fluid kind).
const DUMMY_WALL: RGBColor = RGBColor(175, 175, 175);
/// Colour of fluid particles whose value is NaN, so that they stand out.
const NAN_COLOUR: RGBColor = RGBColor(255, 0, 255);

/// Options of [`particles_png`].
#[derive(Debug, Clone, PartialEq)]
pub struct ParticlePlot {
    /// Title above the figure (may be empty).
    pub title: String,
    /// Label of the colour bar, with units, e.g. `"|u| (m/s)"`.
    pub field_label: String,
    /// Colour range; `None` uses the min/max of the finite fluid values.
    pub range: Option<(f64, f64)>,
    /// Window `([x_min, x_max], [z_min, z_max])` in metres; `None` fits all
    /// particles. The window may be enlarged along one axis to keep the plot
    /// between 5 tick-label heights and twice its width tall.
    pub view: Option<([f64; 2], [f64; 2])>,
    /// Width of the image in pixels (its height follows from the view, as
    /// the axes have an equal aspect ratio).
    pub width_px: u32,
    /// Free-surface polyline `[x, z]` drawn as a black line; non-finite
    /// points break the line.
    pub surface: Option<Vec<[f64; 2]>>,
    /// Particle dot diameter in pixels; `None` derives it from the particle
    /// spacing so that the fluid looks continuous.
    pub dot_px: Option<u32>,
}

impl Default for ParticlePlot {
    fn default() -> Self {
        ParticlePlot {
            title: String::new(),
            field_label: String::new(),
            range: None,
            view: None,
            width_px: 1600,
            surface: None,
            dot_px: None,
        }
    }
}

/// Pixel sizes of fonts and margins, scaled with the image width.
#[derive(Debug, Clone, Copy)]
struct Scale(f64);

impl Scale {
    fn for_width(w: u32) -> Self {
        Scale((w as f64 / 1200.0).clamp(0.6, 2.5))
    }
    fn px(self, v: f64) -> u32 {
        ((v * self.0).round() as u32).max(1)
    }
    fn title(self) -> u32 {
        self.px(26.0)
    }
    fn label(self) -> u32 {
        self.px(20.0)
    }
    fn tick(self) -> u32 {
        self.px(17.0)
    }
}

fn font(size: u32) -> TextStyle<'static> {
    (FONT, size as f64).into_font().color(&BLACK)
}

/// Finite min/max of an iterator, if any value is finite.
fn finite_bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Widens a degenerate interval.
fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let d = if lo == 0.0 { 0.5 } else { 0.05 * lo.abs() };
        (lo - d, hi + d)
    }
}

/// Grows `r` symmetrically to length `len` (no-op if already longer).
fn grow(r: [f64; 2], len: f64) -> [f64; 2] {
    let extra = len - (r[1] - r[0]);
    if extra > 0.0 {
        [r[0] - 0.5 * extra, r[1] + 0.5 * extra]
    } else {
        r
    }
}

/// Typical particle spacing (m): median nearest-neighbour distance of up to
/// 2000 sample particles, found on a uniform grid.
fn estimate_spacing(x: &[f64], z: &[f64]) -> Option<f64> {
    let idx: Vec<usize> = (0..x.len()).filter(|&i| x[i].is_finite() && z[i].is_finite()).collect();
    let n = idx.len();
    if n < 2 {
        return None;
    }
    let (x0, x1) = finite_bounds(idx.iter().map(|&i| x[i]))?;
    let (z0, z1) = finite_bounds(idx.iter().map(|&i| z[i]))?;
    let (sx, sz) = (x1 - x0, z1 - z0);
    let span = sx.max(sz);
    if span <= 0.0 {
        return None;
    }
    // Cell size: average spacing if the bounding box were uniformly filled
    // (at least the local spacing wherever particles are denser), or for a
    // row of particles the mean gap.
    let floor = span * 1e-6;
    let cell = if sx.min(sz) <= floor {
        span / (n - 1) as f64
    } else {
        (sx * sz / n as f64).sqrt()
    }
    .max(floor);
    let nx = ((sx / cell) as usize + 1).min(1 << 20);
    let nz = ((sz / cell) as usize + 1).min(1 << 20);
    if nx.saturating_mul(nz) > 16 * n + 16 {
        return None;
    }
    let cell_of = |i: usize| {
        let cx = (((x[i] - x0) / cell) as usize).min(nx - 1);
        let cz = (((z[i] - z0) / cell) as usize).min(nz - 1);
        (cx, cz)
    };
    // Counting sort of the particles by cell.
    let mut start = vec![0usize; nx * nz + 1];
    for &i in &idx {
        let (cx, cz) = cell_of(i);
        start[cz * nx + cx + 1] += 1;
    }
    for c in 0..nx * nz {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut sorted = vec![0usize; n];
    for &i in &idx {
        let (cx, cz) = cell_of(i);
        let c = cz * nx + cx;
        sorted[fill[c]] = i;
        fill[c] += 1;
    }
    let step = (n / 2000).max(1);
    let mut nearest: Vec<f64> = Vec::new();
    for &i in idx.iter().step_by(step) {
        let (cx, cz) = cell_of(i);
        let mut best = f64::INFINITY;
        for gz in cz.saturating_sub(1)..(cz + 2).min(nz) {
            for gx in cx.saturating_sub(1)..(cx + 2).min(nx) {
                let c = gz * nx + gx;
                for &j in &sorted[start[c]..start[c + 1]] {
                    let d2 = (x[j] - x[i]).powi(2) + (z[j] - z[i]).powi(2);
                    if d2 > 0.0 && d2 < best {
                        best = d2;
                    }
                }
            }
        }
        if best.is_finite() {
            nearest.push(best.sqrt());
        }
    }
    if nearest.is_empty() {
        return Some(cell);
    }
    let mid = nearest.len() / 2;
    let (_, m, _) = nearest.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// Largest dot diameter drawn as a square: small squares tile the plane
/// without the gaps that pixel-rounded small disks leave.
const MAX_SQUARE_DOT: u32 = 5;

/// Dot diameter (px) for a particle spacing of `spacing_px` pixels: squares
/// slightly larger than the spacing, or disks large enough to close the gaps
/// of a square lattice despite pixel rounding of the centres.
fn auto_dot(spacing_px: f64) -> u32 {
    let square = (spacing_px * 1.2).ceil();
    let d = if square <= MAX_SQUARE_DOT as f64 {
        square
    } else {
        2.0 * (0.72 * spacing_px + 0.5).ceil()
    };
    d.clamp(1.0, 40.0) as u32
}

/// Draws one particle dot of diameter `d` pixels centred on pixel `c`.
fn dot(root: &Root<'_>, c: (i32, i32), d: u32, colour: RGBColor) -> Result<(), PlotError> {
    let style = colour.filled();
    if d <= MAX_SQUARE_DOT {
        let d = d as i32;
        let x0 = c.0 - (d - 1) / 2;
        let y0 = c.1 - (d - 1) / 2;
        // Filled rectangles cover [x0, x1) x [y0, y1).
        root.draw(&Rectangle::new([(x0, y0), (x0 + d, y0 + d)], style))
    } else {
        root.draw(&Circle::new(c, d.div_ceil(2), style))
    }
    .map_err(draw_err)
}

/// Whites out everything of `area` outside the rectangle `keep` (pixels),
/// so that dots or lines spilling past the axes are clipped.
fn mask_outside(root: &Root<'_>, keep: (Range<i32>, Range<i32>), size: (u32, u32)) -> Result<(), PlotError> {
    let (w, h) = (size.0 as i32, size.1 as i32);
    let (xr, yr) = keep;
    let white = WHITE.filled();
    // Filled rectangles cover [x0, x1) x [y0, y1).
    let rects = [
        [(0, 0), (w, yr.start)],
        [(0, yr.end), (w, h)],
        [(0, 0), (xr.start, h)],
        [(xr.end, 0), (w, h)],
    ];
    for r in rects {
        if r[1].0 > r[0].0 && r[1].1 > r[0].1 {
            root.draw(&Rectangle::new(r, white)).map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Draws a black frame just around the pixel rectangle `area`.
fn frame(root: &Root<'_>, area: &(Range<i32>, Range<i32>), width: u32) -> Result<(), PlotError> {
    let (xr, yr) = area;
    let style = BLACK.stroke_width(width);
    root.draw(&Rectangle::new([(xr.start - 1, yr.start - 1), (xr.end, yr.end)], style))
        .map_err(draw_err)
}

/// Draws `text` centred at pixel `at`.
fn centred_text(root: &Root<'_>, text: &str, at: (i32, i32), size: u32) -> Result<(), PlotError> {
    let style = font(size).pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(text.to_owned(), at, style)).map_err(draw_err)
}

/// Splits a polyline at non-finite points into drawable runs.
fn finite_runs(points: impl Iterator<Item = (f64, f64)>) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for (a, b) in points {
        if a.is_finite() && b.is_finite() {
            runs.last_mut().expect("never empty").push((a, b));
        } else if !runs.last().expect("never empty").is_empty() {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// Draws a particle snapshot to a PNG file: fluid particles (kind 0)
/// coloured by `value` with the viridis map, wall particles grey (edge walls,
/// kind 1, darker than dummy walls, kind 2), NaN values magenta, with axes in
/// metres at equal aspect ratio, a horizontal colour bar below the plot and an
/// optional free-surface line.
///
/// The image is `opts.width_px` wide; its height follows from the view.
///
/// # Errors
/// [`PlotError::Input`] when the slices differ in length, the width is
/// outside 300..=16000 px, or the view or range is empty or not finite;
/// otherwise drawing and I/O errors.
pub fn particles_png(
    path: &Path,
    x: &[f64],
    z: &[f64],
    value: &[f64],
    kind: &[u8],
    opts: &ParticlePlot,
) -> Result<(), PlotError> {
    let n = x.len();
    if z.len() != n || value.len() != n || kind.len() != n {
        return Err(PlotError::Input(format!(
            "lengths differ: x {}, z {}, value {}, kind {}",
            n,
            z.len(),
            value.len(),
            kind.len()
        )));
    }
    let w = opts.width_px;
    if !(300..=16000).contains(&w) {
        return Err(PlotError::Input(format!("width {w} px outside 300..=16000")));
    }

    // Colour range.
    let fluid_values = (0..n).filter(|&i| kind[i] == 0).map(|i| value[i]);
    let (vmin, vmax) = match opts.range {
        Some((lo, hi)) => {
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(PlotError::Input(format!("bad colour range ({lo}, {hi})")));
            }
            (lo, hi)
        }
        None => {
            let (lo, hi) = finite_bounds(fluid_values).unwrap_or((0.0, 1.0));
            widen(lo, hi)
        }
    };

    // View window.
    let (mut xv, mut zv) = match opts.view {
        Some((xv, zv)) => {
            let ok = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[1] > r[0];
            if !ok(xv) || !ok(zv) {
                return Err(PlotError::Input(format!("bad view {xv:?} x {zv:?}")));
            }
            (xv, zv)
        }
        None => {
            let (x0, x1) = finite_bounds(x.iter().copied()).unwrap_or((0.0, 1.0));
            let (z0, z1) = finite_bounds(z.iter().copied()).unwrap_or((0.0, 1.0));
            let (x0, x1) = widen(x0, x1);
            let (z0, z1) = widen(z0, z1);
            let pad = 0.02 * (x1 - x0).max(z1 - z0);
            ([x0 - pad, x1 + pad], [z0 - pad, z1 + pad])
        }
    };

    // Layout (pixels).
    let s = Scale::for_width(w);
    let title_h = if opts.title.is_empty() { s.px(10.0) } else { s.px(46.0) };
    let gap_top = s.px(10.0);
    let left = s.px(14.0);
    let y_area = s.px(80.0);
    let right = s.px(30.0);
    let x_area = s.px(54.0);
    let cbar_h = s.px(76.0);
    let plot_w = w.saturating_sub(left + y_area + right);
    if plot_w < 100 {
        return Err(PlotError::Input(format!("width {w} px leaves no room to plot")));
    }

    // Equal aspect ratio, within sensible height limits.
    let min_h = 5.0 * s.tick() as f64;
    let max_h = 2.0 * plot_w as f64;
    let mut ppm = plot_w as f64 / (xv[1] - xv[0]);
    let natural_h = (zv[1] - zv[0]) * ppm;
    if natural_h < min_h {
        zv = grow(zv, min_h / ppm);
    } else if natural_h > max_h {
        ppm = max_h / (zv[1] - zv[0]);
        xv = grow(xv, plot_w as f64 / ppm);
    }
    let plot_h = ((zv[1] - zv[0]) * ppm).round() as u32;
    let chart_h = gap_top + plot_h + x_area;
    let h = title_h + chart_h + cbar_h;

    let d = match opts.dot_px {
        Some(d) => d.max(1),
        None => estimate_spacing(x, z).map(|sp| auto_dot(sp * ppm)).unwrap_or(2),
    };

    render_png(path, (w, h), |root| {
        let chart_area = root.clone().shrink((0, title_h), (w, chart_h));
        let mut chart = ChartBuilder::on(&chart_area)
            .margin_top(gap_top)
            .margin_left(left)
            .margin_right(right)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(xv[0]..xv[1], zv[0]..zv[1])
            .map_err(draw_err)?;
        let plot_px = chart.plotting_area().get_pixel_range();

        // Particles: walls first, then fluid on top.
        let r = d as f64 / (2.0 * ppm);
        let visible = |i: usize| x[i] >= xv[0] - r && x[i] <= xv[1] + r && z[i] >= zv[0] - r && z[i] <= zv[1] + r;
        for pass_fluid in [false, true] {
            for i in (0..n).filter(|&i| (kind[i] == 0) == pass_fluid && visible(i)) {
                let colour = match kind[i] {
                    0 if value[i].is_nan() => NAN_COLOUR,
                    0 => viridis_rgb((value[i] - vmin) / (vmax - vmin)),
                    1 => EDGE_WALL,
                    _ => DUMMY_WALL,
                };
                dot(root, chart.backend_coord(&(x[i], z[i])), d, colour)?;
            }
        }
        if let Some(surface) = &opts.surface {
            let style = BLACK.stroke_width(s.px(2.0));
            for run in finite_runs(surface.iter().map(|p| (p[0], p[1]))) {
                chart
                    .draw_series(std::iter::once(PathElement::new(run, style)))
                    .map_err(draw_err)?;
            }
        }
        mask_outside(root, plot_px.clone(), (w, h))?;

        // Axes.
        let fmt_x = |v: &f64| tick_label(*v, xv[1] - xv[0]);
        let fmt_z = |v: &f64| tick_label(*v, zv[1] - zv[0]);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(((plot_w / s.px(90.0)) as usize).max(3))
            .y_labels(((plot_h / s.px(45.0)) as usize).max(3))
            .x_label_formatter(&fmt_x)
            .y_label_formatter(&fmt_z)
            .x_desc("x (m)")
            .y_desc("z (m)")
            .label_style(font(s.tick()))
            .axis_desc_style(font(s.label()))
            .set_all_tick_mark_size(s.px(6.0))
            .draw()
            .map_err(draw_err)?;
        frame(root, &plot_px, 1)?;

        if !opts.title.is_empty() {
            centred_text(
                root,
                &opts.title,
                (
                    (plot_px.0.start + plot_px.0.end) / 2,
                    (title_h / 2) as i32 + s.px(4.0) as i32,
                ),
                s.title(),
            )?;
        }

        // Colour bar, centred under the plot, with its label on its left.
        let label_font = font(s.label());
        let label_w = if opts.field_label.is_empty() {
            0
        } else {
            root.estimate_text_size(&opts.field_label, &label_font)
                .map_err(draw_err)?
                .0
        };
        let gap = if label_w > 0 { s.px(16.0) } else { 0 };
        let side = s.px(40.0); // room for the end tick labels
        let bar_w = ((plot_w as f64 * 0.4).max(s.px(300.0) as f64) as u32)
            .min(plot_w.saturating_sub(label_w + gap + 2 * side))
            .max(60);
        let group_x = plot_px.0.start + ((plot_w as i32 - (label_w + gap + bar_w) as i32) / 2).max(0);
        let bar_x = group_x + (label_w + gap) as i32;
        let bar_area = root.clone().shrink(
            ((bar_x - side as i32).max(0), (title_h + chart_h) as i32),
            (bar_w + 2 * side, cbar_h),
        );
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_top(s.px(10.0))
            .margin_left(side)
            .margin_right(side)
            .margin_bottom(s.px(10.0))
            .x_label_area_size(s.px(32.0))
            .build_cartesian_2d(vmin..vmax, 0.0..1.0)
            .map_err(draw_err)?;
        let strips = bar_w.max(1);
        let dv = (vmax - vmin) / strips as f64;
        bar.draw_series((0..strips).map(|k| {
            let v0 = vmin + k as f64 * dv;
            Rectangle::new(
                [(v0, 0.0), (v0 + dv, 1.0)],
                viridis_rgb((k as f64 + 0.5) / strips as f64).filled(),
            )
        }))
        .map_err(draw_err)?;
        let fmt_v = |v: &f64| tick_label(*v, vmax - vmin);
        bar.configure_mesh()
            .disable_mesh()
            .disable_y_axis()
            .x_labels(((bar_w / s.px(80.0)) as usize).clamp(3, 8))
            .x_label_formatter(&fmt_v)
            .label_style(font(s.tick()))
            .set_all_tick_mark_size(s.px(5.0))
            .draw()
            .map_err(draw_err)?;
        let bar_px = bar.plotting_area().get_pixel_range();
        frame(root, &bar_px, 1)?;
        if label_w > 0 {
            let at = (group_x + label_w as i32, (bar_px.1.start + bar_px.1.end) / 2);
            let style = label_font.pos(Pos::new(HPos::Right, VPos::Center));
            root.draw(&Text::new(opts.field_label.clone(), at, style))
                .map_err(draw_err)?;
        }
        Ok(())
    })
}

/// Tick label with as many decimals as the axis span calls for (so that
/// "0.1 + 0.2" prints as `0.3`, not `0.30000000000000004`).
fn tick_label(v: f64, span: f64) -> String {
    let span = span.abs();
    let decimals = if span > 0.0 && span.is_finite() {
        (2.0 - span.log10().floor()).clamp(0.0, 10.0) as usize
    } else {
        2
    };
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A continuous line through the points (non-finite points break it).
    Line,
    /// One open circle per point, e.g. experimental data.
    Markers,
}

/// One named data series of [`series_png`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry (series with an empty name are left out of the legend).
    pub name: String,
    /// `(x, y)` points; non-finite ones are skipped.
    pub points: Vec<(f64, f64)>,
    /// Line or markers.
    pub style: SeriesStyle,
}

/// Categorical colours (matplotlib's "tab10").
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Draws x–y series (gauge records, validation curves against measured
/// points...) to a 1200 × 800 PNG, with a legend. See [`series_png_sized`].
pub fn series_png(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<(), PlotError> {
    series_png_sized(path, title, x_label, y_label, series, (1200, 800))
}

/// Picks the legend corner that covers the fewest data points.
fn legend_corner(series: &[Series], xr: (f64, f64), yr: (f64, f64)) -> SeriesLabelPosition {
    let mut counts = [0usize; 4]; // UR, UL, LR, LL
    let mut count = |x: f64, y: f64| {
        let u = (x - xr.0) / (xr.1 - xr.0);
        let v = (y - yr.0) / (yr.1 - yr.0);
        let (right, left) = (u > 0.6, u < 0.4);
        let (top, bottom) = (v > 0.7, v < 0.3);
        for (k, hit) in [right && top, left && top, right && bottom, left && bottom]
            .into_iter()
            .enumerate()
        {
            counts[k] += hit as usize;
        }
    };
    for s in series {
        let pts: Vec<_> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        for p in &pts {
            count(p.0, p.1);
        }
        // Lines also cover the space between sparse points.
        if s.style == SeriesStyle::Line && pts.len() < 2000 {
            for w in pts.windows(2) {
                for k in 1..16 {
                    let f = k as f64 / 16.0;
                    count(w[0].0 + f * (w[1].0 - w[0].0), w[0].1 + f * (w[1].1 - w[0].1));
                }
            }
        }
    }
    let order = [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ];
    let best = (0..4).min_by_key(|&k| counts[k]).unwrap_or(0);
    order.into_iter().nth(best).unwrap_or(SeriesLabelPosition::UpperRight)
}

/// Like [`series_png`] with the image size `(width, height)` in pixels.
///
/// Axis ranges fit all finite points (with a 5 % margin in y); each series
/// gets the next colour of a categorical palette, and the legend goes into
/// the corner that hides the fewest points.
///
/// # Errors
/// [`PlotError::Input`] for a size outside 200..=16000 px; otherwise drawing
/// and I/O errors.
pub fn series_png_sized(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    size: (u32, u32),
) -> Result<(), PlotError> {
    let (w, h) = size;
    if !(200..=16000).contains(&w) || !(200..=16000).contains(&h) {
        return Err(PlotError::Input(format!("size {w} x {h} px outside 200..=16000")));
    }
    let all = || series.iter().flat_map(|s| s.points.iter().copied());
    let finite = || all().filter(|p| p.0.is_finite() && p.1.is_finite());
    let (x0, x1) = finite_bounds(finite().map(|p| p.0)).unwrap_or((0.0, 1.0));
    let (y0, y1) = finite_bounds(finite().map(|p| p.1)).unwrap_or((0.0, 1.0));
    let (x0, x1) = widen(x0, x1);
    let (y0, y1) = widen(y0, y1);
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);

    let s = Scale::for_width(w.min(h * 3 / 2));
    let title_h = if title.is_empty() { s.px(12.0) } else { s.px(48.0) };
    render_png(path, size, |root| {
        let area = root.clone().shrink((0, title_h), (w, h - title_h));
        let mut chart = ChartBuilder::on(&area)
            .margin_left(s.px(16.0))
            .margin_right(s.px(36.0))
            .margin_top(s.px(8.0))
            .margin_bottom(s.px(10.0))
            .x_label_area_size(s.px(56.0))
            .y_label_area_size(s.px(84.0))
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err)?;
        let fmt_x = |v: &f64| tick_label(*v, x1 - x0);
        let fmt_y = |v: &f64| tick_label(*v, y1 - y0);
        chart
            .configure_mesh()
            .x_labels(10)
            .y_labels(8)
            .max_light_lines(4)
            .bold_line_style(RGBColor(200, 200, 200).stroke_width(1))
            .light_line_style(RGBColor(236, 236, 236).stroke_width(1))
            .x_label_formatter(&fmt_x)
            .y_label_formatter(&fmt_y)
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(font(s.tick()))
            .axis_desc_style(font(s.label()))
            .set_all_tick_mark_size(s.px(6.0))
            .draw()
            .map_err(draw_err)?;
        let plot_px = chart.plotting_area().get_pixel_range();

        let line_w = s.px(2.0);
        let marker_r = s.px(4.5);
        let mut any_label = false;
        for (k, ser) in series.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let style = colour.stroke_width(line_w);
            let runs = finite_runs(ser.points.iter().copied());
            let mut first = true;
            for run in runs {
                let anno = match ser.style {
                    SeriesStyle::Line => chart.draw_series(LineSeries::new(run, style)).map_err(draw_err)?,
                    SeriesStyle::Markers => chart
                        .draw_series(run.into_iter().map(|p| Circle::new(p, marker_r, style)))
                        .map_err(draw_err)?,
                };
                if first && !ser.name.is_empty() {
                    any_label = true;
                    let ls = s.px(26.0) as i32;
                    match ser.style {
                        SeriesStyle::Line => anno
                            .label(ser.name.clone())
                            .legend(move |(x, y)| PathElement::new([(x, y), (x + ls, y)], style)),
                        SeriesStyle::Markers => anno
                            .label(ser.name.clone())
                            .legend(move |(x, y)| Circle::new((x + ls / 2, y), marker_r, style)),
                    };
                }
                first = false;
            }
        }
        mask_outside(root, plot_px.clone(), size)?;
        // The mask also whited out the axes: draw them again, without grid.
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(10)
            .y_labels(8)
            .x_label_formatter(&fmt_x)
            .y_label_formatter(&fmt_y)
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(font(s.tick()))
            .axis_desc_style(font(s.label()))
            .set_all_tick_mark_size(s.px(6.0))
            .draw()
            .map_err(draw_err)?;
        if !title.is_empty() {
            centred_text(
                root,
                title,
                ((w / 2) as i32, (title_h / 2) as i32 + s.px(4.0) as i32),
                s.title(),
            )?;
        }
        frame(root, &plot_px, 1)?;
        if any_label {
            chart
                .configure_series_labels()
                .position(legend_corner(series, (x0, x1), (y0, y1)))
                .margin(s.px(12.0))
                .legend_area_size(s.px(34.0))
                .label_font(font(s.tick()))
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(160, 160, 160))
                .draw()
                .map_err(draw_err)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_clamping() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(7.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        assert_eq!(viridis(0.5), [33, 145, 140]);
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.1 + 0.2, 1.0), "0.3");
        assert_eq!(tick_label(13.0, 13.0), "13");
        assert_eq!(tick_label(-0.0, 1.0), "0");
        assert_eq!(tick_label(0.0025, 0.01), "0.0025");
    }

    #[test]
    fn spacing_of_a_lattice() {
        let dx = 0.01;
        let (mut x, mut z) = (Vec::new(), Vec::new());
        for i in 0..100 {
            for j in 0..30 {
                x.push(i as f64 * dx);
                z.push(j as f64 * dx);
            }
        }
        let sp = estimate_spacing(&x, &z).unwrap();
        assert!((sp - dx).abs() < 1e-9, "{sp}");
        // A single row.
        let sp = estimate_spacing(&[0.0, 0.5, 1.0], &[2.0, 2.0, 2.0]).unwrap();
        assert!((sp - 0.5).abs() < 1e-12);
        assert_eq!(estimate_spacing(&[1.0], &[1.0]), None);
    }

    #[test]
    fn runs_split_at_nan() {
        let runs = finite_runs([(0.0, 0.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)].into_iter());
        assert_eq!(runs, vec![vec![(0.0, 0.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }

    #[test]
    fn legend_avoids_data() {
        // Rising curve from lower left to upper right: upper left is free.
        let s = Series {
            name: "a".into(),
            points: vec![(0.0, 0.0), (1.0, 1.0)],
            style: SeriesStyle::Line,
        };
        let pos = legend_corner(&[s], (0.0, 1.0), (0.0, 1.0));
        assert!(matches!(
            pos,
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerRight
        ));
    }
}

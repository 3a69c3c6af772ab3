//! Pictures of a run (`[case] pictures`): particle snapshots coloured by a field with the
//! free-surface line, `pictures/<field>_<t>.png`, like the paper's figures 9 to 14, and at
//! the end of the run the gauge records, `pictures/probes.png`. Drawing is done by
//! [`crate::io::plot`] (plotters); this module chooses what is drawn.
//!
//! **Window of a snapshot.** The vertical range is the fluid's (from 4 dx below its lowest
//! particle, so the bottom wall shows, to 4 dx above its highest). A long flume would be a thin
//! strip at full length, so when the fluid is more than [`MAX_ASPECT`] times wider than that
//! range, the picture shows a window [`MAX_ASPECT`] times the range wide, centred on the crest
//! (the highest point of the free surface, where the breaking happens), kept inside the fluid's
//! extent. The free-surface line is the profile of [`crate::probes::profile`] (the upper
//! envelope of the fluid, see docs/case-format.md, "Free-surface detection").

use crate::case::schema::{Case, PictureField, ProbeKind};
use crate::io::plot::{self, ParticlePlot, PlotError, Series, SeriesStyle};
use crate::particles::Kind;
use crate::probes;
use crate::simulation::Simulation;
use std::path::Path;

/// Widest window of a snapshot, as a multiple of its height.
pub const MAX_ASPECT: f64 = 6.0;

/// Width of the snapshot images (px).
pub const WIDTH_PX: u32 = 2000;

/// File stem of a field: `velocity`, `pressure`, `density`, `nu_t`, `k`.
pub fn field_name(field: PictureField) -> &'static str {
    match field {
        PictureField::Velocity => "velocity",
        PictureField::Pressure => "pressure",
        PictureField::Density => "density",
        PictureField::NuT => "nu_t",
        PictureField::K => "k",
    }
}

/// Colour-bar label of a field, with its unit.
pub fn field_label(field: PictureField) -> &'static str {
    match field {
        PictureField::Velocity => "|u| (m/s)",
        PictureField::Pressure => "p (Pa)",
        PictureField::Density => "ρ (kg/m³)",
        PictureField::NuT => "ν_T (m²/s)",
        PictureField::K => "k (m²/s²)",
    }
}

/// The value of `field` for every particle, in the particles' order (SI units).
pub fn field_values(sim: &Simulation<2>, field: PictureField) -> Vec<f64> {
    let p = &sim.particles;
    (0..p.len())
        .map(|i| match field {
            PictureField::Velocity => p.vel[0][i].hypot(p.vel[1][i]),
            PictureField::Pressure => sim.pressure(i),
            PictureField::Density => p.rho[i],
            PictureField::NuT => p.nu_t[i] as f64,
            PictureField::K => p.k[i] as f64,
        })
        .collect()
}

/// The window `([x0, x1], [z0, z1])` (m) of a snapshot (see the module documentation), given
/// the free surface `surface`. `None` when there is no fluid.
pub fn snapshot_view(sim: &Simulation<2>, surface: &[[f64; 2]]) -> Option<([f64; 2], [f64; 2])> {
    let p = &sim.particles;
    let dx = sim.params.dx;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            for d in 0..2 {
                lo[d] = lo[d].min(p.pos[d][i]);
                hi[d] = hi[d].max(p.pos[d][i]);
            }
        }
    }
    if !lo[0].is_finite() {
        return None;
    }
    let (x0, x1) = (lo[0] - 4.0 * dx, hi[0] + 4.0 * dx);
    let (z0, z1) = (lo[1] - 4.0 * dx, hi[1] + 4.0 * dx);
    let width = MAX_ASPECT * (z1 - z0);
    if x1 - x0 <= width {
        return Some(([x0, x1], [z0, z1]));
    }
    let crest = surface
        .iter()
        .fold([f64::NAN, f64::NEG_INFINITY], |b, q| if q[1] > b[1] { *q } else { b });
    let centre = if crest[0].is_finite() {
        crest[0]
    } else {
        0.5 * (x0 + x1)
    };
    let a = (centre - 0.5 * width).clamp(x0, x1 - width);
    Some(([a, a + width], [z0, z1]))
}

/// Renders the snapshot of `sim` coloured by `field` to `path`.
pub fn render_snapshot(
    path: &Path,
    sim: &Simulation<2>,
    case_name: &str,
    field: PictureField,
) -> Result<(), PlotError> {
    let p = &sim.particles;
    let surface = probes::profile(sim);
    let kind: Vec<u8> = p
        .kind
        .iter()
        .map(|k| match k {
            Kind::Fluid => 0,
            Kind::Edge => 1,
            Kind::Dummy => 2,
        })
        .collect();
    let opts = ParticlePlot {
        title: format!("{case_name}, t = {:.3} s", sim.time),
        field_label: field_label(field).to_string(),
        range: None,
        view: snapshot_view(sim, &surface),
        width_px: WIDTH_PX,
        surface: Some(surface),
        dot_px: None,
    };
    plot::particles_png(path, &p.pos[0], &p.pos[1], &field_values(sim, field), &kind, &opts)
}

/// The time series of a run, kept in memory for `pictures/probes.png`.
#[derive(Clone, Debug, Default)]
pub struct ProbeHistory {
    /// Column names after `t` (see `run::probe_columns`).
    pub columns: Vec<String>,
    /// Rows `[t, values...]`.
    pub rows: Vec<Vec<f64>>,
}

impl ProbeHistory {
    /// Columns drawn in `probes.png`: every `elevation` gauge and every `runup` probe (all
    /// absolute z in metres, one axis). Indices into a row (0 is `t`).
    pub fn gauge_columns(&self, case: &Case) -> Vec<(usize, String)> {
        let mut out = Vec::new();
        for pr in &case.probes {
            if matches!(pr.kind, ProbeKind::Elevation { .. } | ProbeKind::Runup) {
                if let Some(j) = self.columns.iter().position(|c| *c == pr.name) {
                    out.push((j + 1, pr.name.clone()));
                }
            }
        }
        out
    }

    /// Renders the gauge records to `path`. Returns `Ok(false)` (nothing written) when the case
    /// has no elevation or runup probe or no row was recorded.
    pub fn render(&self, path: &Path, case: &Case) -> Result<bool, PlotError> {
        let cols = self.gauge_columns(case);
        if cols.is_empty() || self.rows.is_empty() {
            return Ok(false);
        }
        let series: Vec<Series> = cols
            .into_iter()
            .map(|(j, name)| Series {
                name,
                points: self.rows.iter().map(|r| (r[0], r[j])).collect(),
                style: SeriesStyle::Line,
            })
            .collect();
        plot::series_png(
            path,
            &format!("{}: free-surface gauges and runup", case.name),
            "t (s)",
            "z (m)",
            &series,
        )?;
        Ok(true)
    }
}

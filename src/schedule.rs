//! Where a run stands in its output schedules, and the statistics it accumulates: the part of
//! a run's state that is not physics but must survive a checkpoint, so that a resumed run
//! writes every probe row, frame and profile exactly once (see `docs/reliability.md`).
//!
//! Adding a schedule (a new kind of output written at given times): add its cursor here,
//! initialise it in [`OutputCursors::new`], and encode/decode it in
//! `checkpoint::encode_cursors` / `decode_cursors` (bump `checkpoint::FORMAT_VERSION`).

use crate::case::schema::{Case, ProbeKind};
use crate::watch::DensityExcursion;

/// Progress of each output schedule (times in simulated seconds).
#[derive(Clone, Debug, PartialEq)]
pub struct OutputCursors {
    /// Time of the next probe row (s).
    pub next_probe: f64,
    /// Time of the next particle frame (s).
    pub next_frame: f64,
    /// Number of the next frame file (`frames/frame_<no>.vtu`).
    pub frame_no: u64,
    /// Per `[[probe]]` (in case order), per entry of its `times`: already written? Empty for
    /// probes without `times`.
    pub profiles_done: Vec<Vec<bool>>,
    /// Per entry of `case.pictures.times`: already rendered?
    pub pictures_done: Vec<bool>,
}

impl OutputCursors {
    /// The cursors at the start of a run: everything due at t = 0 is still to be written.
    pub fn new(case: &Case) -> Self {
        OutputCursors {
            next_probe: 0.0,
            next_frame: 0.0,
            frame_no: 0,
            profiles_done: case
                .probes
                .iter()
                .map(|p| match &p.kind {
                    ProbeKind::Profile { times } | ProbeKind::Line { times, .. } => vec![false; times.len()],
                    _ => Vec::new(),
                })
                .collect(),
            pictures_done: vec![false; case.pictures.times.len()],
        }
    }

    /// True if the cursors have the shape the case's schedules need (same probes, same
    /// number of times each): a checkpoint's cursors must fit the case it is resumed with.
    pub fn fits(&self, case: &Case) -> bool {
        let fresh = OutputCursors::new(case);
        self.profiles_done.len() == fresh.profiles_done.len()
            && self
                .profiles_done
                .iter()
                .zip(&fresh.profiles_done)
                .all(|(a, b)| a.len() == b.len())
            && self.pictures_done.len() == fresh.pictures_done.len()
            && self.next_probe.is_finite()
            && self.next_frame.is_finite()
    }
}

/// Statistics accumulated over the whole run (across resumes) for `summary.json`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunStats {
    /// Fluid mass Σ m at the start of the run (kg per unit width).
    pub initial_mass: f64,
    /// Fluid volume Σ m/ρ at the start of the run (m² in 2D).
    pub initial_volume: f64,
    /// Largest |ρ − ρ0|/ρ0 of the fluid so far.
    pub max_density_deviation: f64,
    /// Smallest time step so far (s); +∞ before the first step.
    pub dt_min: f64,
    /// Largest time step so far (s).
    pub dt_max: f64,
    /// Largest fluid speed over the steps so far (m/s).
    pub max_speed: f64,
    /// Fluid particles removed for leaving `[domain] bounds` so far.
    pub removed: u64,
    /// Wall-clock seconds spent in the earlier processes of this run (before the last resume).
    pub wall_seconds_before: f64,
    /// Density excursions outside the watch's band that ended inside its window (tolerated)
    /// so far.
    pub density_excursions: u64,
    /// The tolerated excursion with the largest |ρ − ρ0|/ρ0 so far (the first on a tie).
    pub worst_excursion: Option<DensityExcursion>,
}

impl RunStats {
    /// Statistics at the start of a run with fluid mass `m0` and volume `v0`.
    pub fn new(m0: f64, v0: f64) -> Self {
        RunStats {
            initial_mass: m0,
            initial_volume: v0,
            max_density_deviation: 0.0,
            dt_min: f64::INFINITY,
            dt_max: 0.0,
            max_speed: 0.0,
            removed: 0,
            wall_seconds_before: 0.0,
            density_excursions: 0,
            worst_excursion: None,
        }
    }

    /// Counts a tolerated density excursion `e` and keeps it if it is the worst so far.
    pub fn add_excursion(&mut self, e: &DensityExcursion) {
        self.density_excursions += 1;
        if self.worst_excursion.is_none_or(|w| e.worst.abs() > w.worst.abs()) {
            self.worst_excursion = Some(*e);
        }
    }
}

/// Everything of a run beyond the simulation itself that a checkpoint carries.
#[derive(Clone, Debug, PartialEq)]
pub struct RunState {
    /// Output schedules.
    pub cursors: OutputCursors,
    /// Accumulated statistics.
    pub stats: RunStats,
}

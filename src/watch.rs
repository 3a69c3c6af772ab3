//! The instability watch: after every step, one fused parallel pass over the particles
//! (maxima and a count, no allocation) that stops a run going bad long before it prints NaNs:
//!
//! | check | condition |
//! |---|---|
//! | [`Check::NonFinite`] | a position, velocity or density is NaN or infinite |
//! | [`Check::DensityBand`] | a fluid density outside ρ0 (1 ± `numerics.max_density_deviation`) |
//! | [`Check::NeighbourMargin`] | a particle moved more than half the neighbour-list margin in one step |
//! | [`Check::OutOfBounds`] | a fluid particle outside `[domain] bounds` (unless `remove_outside`) |
//! | [`Check::TimeStepCollapse`] | the adaptive step below `numerics.min_time_step` (in `advance`) |
//!
//! With `[domain] remove_outside = true` the fluid particles outside the bounds are removed and
//! counted instead. What the run does on detection (diagnosis, exit status 3) is in
//! `crate::diagnosis` and `docs/reliability.md`.

use crate::case::schema::Case;
use crate::particles::{Kind, Real};
use crate::physics::time_step::Limiter;
use crate::setup::SetupError;
use crate::simulation::{SimError, Simulation, StepInfo};
use rayon::prelude::*;

/// Which check of the instability watch fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Check {
    /// A position, velocity or density is NaN or infinite.
    NonFinite,
    /// A fluid density left the band `ρ0 (1 ± max_density_deviation)`.
    DensityBand,
    /// A particle moved more than half the neighbour-list margin in one step.
    NeighbourMargin,
    /// The adaptive time step fell below `numerics.min_time_step`.
    TimeStepCollapse,
    /// A fluid particle left `[domain] bounds` (with `remove_outside = false`).
    OutOfBounds,
}

impl Check {
    /// The check's name in `diagnosis.json`.
    pub fn name(self) -> &'static str {
        match self {
            Check::NonFinite => "non_finite",
            Check::DensityBand => "density_band",
            Check::NeighbourMargin => "neighbour_margin",
            Check::TimeStepCollapse => "time_step_collapse",
            Check::OutOfBounds => "out_of_bounds",
        }
    }
}

/// Most particles an instability report lists.
pub const MAX_REPORTED: usize = 5;

/// Limits of the watch beyond non-finite values, the neighbour margin and the time-step floor.
#[derive(Clone, Debug)]
pub struct WatchLimits<const D: usize> {
    /// Largest acceptable |ρ − ρ0|/ρ0 of a fluid particle (`numerics.max_density_deviation`,
    /// default 0.1). Weakly compressible flow keeps it near 1 % (c0 ≥ 10 |u|); 10 % means the
    /// pressure field has lost its meaning.
    pub max_density_deviation: f64,
    /// Box `(lower, upper)` corners (m) fluid particles must stay in (`[domain] bounds`).
    pub bounds: Option<([f64; D], [f64; D])>,
    /// Remove fluid particles that leave `bounds` instead of stopping (`remove_outside`).
    pub remove_outside: bool,
}

impl<const D: usize> Default for WatchLimits<D> {
    fn default() -> Self {
        WatchLimits {
            max_density_deviation: 0.1,
            bounds: None,
            remove_outside: false,
        }
    }
}

impl WatchLimits<2> {
    /// Sets the watch limits of `sim` from the case, and refuses `[domain] bounds` that do not
    /// hold every fluid particle at the start (key `domain.bounds`).
    pub fn install(case: &Case, sim: &mut Simulation<2>) -> Result<(), SetupError> {
        sim.watch_limits = WatchLimits {
            max_density_deviation: case.numerics.max_density_deviation,
            bounds: case.domain.bounds.map(|b| (b.min, b.max)),
            remove_outside: case.domain.remove_outside,
        };
        let outside = (0..sim.particles.len()).filter(|&i| sim.outside(i)).count();
        if outside > 0 {
            let (lo, hi) = sim.watch_limits.bounds.expect("particles are outside only with bounds");
            return Err(SetupError {
                key: "domain.bounds".into(),
                message: format!(
                    "{outside} of the {} fluid particles start outside the box {lo:?} .. {hi:?} m: make the bounds \
                     enclose every [[fluid]] block",
                    sim.particles.count_kinds().0
                ),
            });
        }
        Ok(())
    }
}

/// The neighbour list as the last step left it, measured by the watch's pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ListState {
    /// Largest distance (m) of a particle outside the box of the cell it was sorted into
    /// (`CellGrid::excess`; ≤ 0 when every particle is inside its cell).
    pub excess: f64,
    /// Largest speed (m/s) of any particle, walls included.
    pub speed: f64,
}

impl<const D: usize> Simulation<D> {
    /// True if particle `i` is a fluid particle outside `[domain] bounds`.
    #[inline(always)]
    fn outside(&self, i: usize) -> bool {
        match &self.watch_limits.bounds {
            Some((lo, hi)) => {
                self.particles.kind[i] == Kind::Fluid
                    && (0..D).any(|d| !(self.particles.pos[d][i] >= lo[d] && self.particles.pos[d][i] <= hi[d]))
            }
            None => false,
        }
    }

    /// The per-step watch, one fused pass: non-finite values, fluid densities outside the band,
    /// particles outrunning the neighbour-list margin, fluid outside the bounds. With
    /// `remove_outside`, the particles outside are counted in `removed` (the caller removes
    /// them with [`Simulation::remove_outside`]) instead of stopping the run.
    ///
    /// The same pass measures the neighbour list for the next step ([`ListState`]): the
    /// largest excess of a particle outside its cell and the largest speed of any particle.
    pub(crate) fn watch(&self, dt: f64, limiter: Limiter) -> Result<(StepInfo, ListState), SimError> {
        let p = &self.particles;
        let grid = &self.grid;
        let rho0 = self.params.eos.rho0 as Real;
        let one = |i: usize| {
            let mut v2: f64 = 0.0;
            let mut ok = p.rho[i].is_finite();
            for d in 0..D {
                ok &= p.pos[d][i].is_finite() && p.vel[d][i].is_finite();
                v2 += (p.vel[d][i] as f64).powi(2);
            }
            let fluid = p.kind[i] == Kind::Fluid;
            let dev = if fluid {
                ((p.rho[i] - rho0) / rho0).abs() as f64
            } else {
                0.0
            };
            let v = if fluid { v2.sqrt() } else { 0.0 };
            let e = grid.excess(std::array::from_fn(|d| p.pos[d][i]), p.cell[i] as usize);
            (!ok as usize, v, dev, self.outside(i) as usize, e, v2)
        };
        type Tally = (usize, f64, f64, usize, f64, f64);
        let merge = |a: Tally, b: Tally| -> Tally {
            (
                a.0 + b.0,
                a.1.max(b.1),
                a.2.max(b.2),
                a.3 + b.3,
                a.4.max(b.4),
                a.5.max(b.5),
            )
        };
        let zero: Tally = (0, 0.0, 0.0, 0, 0.0, 0.0);
        // Each thread on its own particles (`crate::partition`): counts and maxima, the same
        // whatever the thread count.
        let part = self.partition();
        let (bad, vmax, dmax, outside, excess, v2_all) = if part.covers(p.len()) {
            part.fold_chunks(zero, |r, _| r.map(one).fold(zero, merge), merge)
        } else {
            (0..p.len())
                .into_par_iter()
                .with_min_len(1024)
                .map(one)
                .reduce(|| zero, merge)
        };
        let list = ListState {
            excess,
            speed: v2_all.sqrt(),
        };
        if bad > 0 || !vmax.is_finite() || !dmax.is_finite() {
            return Err(self.unstable(
                Check::NonFinite,
                dt,
                format!("{bad} particle(s) with a non-finite position, velocity or density"),
            ));
        }
        let tol = self.watch_limits.max_density_deviation;
        if dmax > tol {
            return Err(self.unstable(
                Check::DensityBand,
                dt,
                format!(
                    "a fluid density is {:.1} % away from ρ0 = {} kg/m³, outside the ±{:.1} % band \
                     (numerics.max_density_deviation = {tol})",
                    100.0 * dmax,
                    self.params.eos.rho0,
                    100.0 * tol
                ),
            ));
        }
        let margin = 0.5 * self.grid_margin();
        if vmax * dt > margin {
            return Err(self.unstable(
                Check::NeighbourMargin,
                dt,
                format!(
                    "a particle moved {:.3e} m in one step (speed {vmax:.3} m/s, step {dt:.3e} s), more than the \
                     neighbour-list margin allows ({margin:.3e} m): the time step is too large for the flow speed",
                    vmax * dt,
                ),
            ));
        }
        if outside > 0 && !self.watch_limits.remove_outside {
            let (lo, hi) = self
                .watch_limits
                .bounds
                .expect("particles are outside only with bounds");
            return Err(self.unstable(
                Check::OutOfBounds,
                dt,
                format!("{outside} fluid particle(s) left the domain bounds {lo:?} .. {hi:?} m (domain.bounds)"),
            ));
        }
        Ok((
            StepInfo {
                dt,
                limiter: Some(limiter),
                max_speed: vmax,
                max_density_deviation: dmax,
                removed: outside,
            },
            list,
        ))
    }

    /// Removes the fluid particles outside `[domain] bounds` (outflow) and rebuilds the
    /// neighbour list, so that the probes sampled after the step see a consistent one. Returns
    /// how many were removed. Allocates (a keep mask), but only in a step that removes.
    pub(crate) fn remove_outside(&mut self) -> usize {
        let keep: Vec<bool> = (0..self.particles.len()).map(|i| !self.outside(i)).collect();
        let removed = keep.iter().filter(|&&k| !k).count();
        self.particles.retain(&keep);
        self.rebuild_between_steps();
        removed
    }

    /// The particles a failed check is about (at most [`MAX_REPORTED`], the worst first: the
    /// first non-finite or outside ones in array order, the largest density deviations, the
    /// fastest, the largest accelerations). Only called once a check has fired, so it may sort.
    fn offenders(&self, check: Check) -> Vec<u32> {
        let p = &self.particles;
        let rho0 = self.params.eos.rho0 as Real;
        let fluid = |i: &usize| p.kind[*i] == Kind::Fluid;
        let mut idx: Vec<usize> = match check {
            Check::NonFinite => (0..p.len())
                .filter(|&i| {
                    !(p.rho[i].is_finite() && (0..D).all(|d| p.pos[d][i].is_finite() && p.vel[d][i].is_finite()))
                })
                .collect(),
            Check::OutOfBounds => (0..p.len()).filter(|&i| self.outside(i)).collect(),
            Check::DensityBand => {
                let mut v: Vec<usize> = (0..p.len()).filter(fluid).collect();
                v.sort_by(|&a, &b| (p.rho[b] - rho0).abs().total_cmp(&(p.rho[a] - rho0).abs()));
                v
            }
            Check::NeighbourMargin | Check::TimeStepCollapse => {
                let field = if check == Check::NeighbourMargin {
                    &p.vel
                } else {
                    &p.acc
                };
                let mag = |i: usize| (0..D).map(|d| (field[d][i] as f64).powi(2)).sum::<f64>();
                let mut v: Vec<usize> = (0..p.len()).filter(fluid).collect();
                v.sort_by(|&a, &b| mag(b).total_cmp(&mag(a)));
                v
            }
        };
        idx.truncate(MAX_REPORTED);
        idx.into_iter().map(|i| p.id[i]).collect()
    }

    /// The error of a fired check at the current state, after a step of `dt` (s).
    pub(crate) fn unstable(&self, check: Check, dt: f64, what: String) -> SimError {
        SimError::Unstable {
            time: self.time,
            step: self.step,
            what,
            dt,
            particles: self.offenders(check),
            check,
        }
    }
}

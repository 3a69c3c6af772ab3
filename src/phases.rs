//! Wall-clock time spent per phase of the time step, for `plunge bench` and the run summary.
//!
//! Always on: a few `Instant::now()` calls per step (tens of nanoseconds each), negligible
//! against a step of ~10⁴ particles. The counters only accumulate seconds; nothing here
//! touches the physics or does I/O.

use std::time::Instant;

/// A phase of the time step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Wall motion, cell list rebuild and the reorder of the particle arrays by cell.
    Neighbours = 0,
    /// Equation of state and the fused neighbour pass (dρ/dt and du/dt).
    Interactions = 1,
    /// Eddy viscosity and turbulence closures (step 4 of `Simulation::advance`).
    Turbulence = 2,
    /// Time step choice, integrator updates, periodic wrap and the instability watch.
    Integration = 3,
    /// Probes sampled by the driver (`plunge run`, `plunge bench`).
    Probes = 4,
}

impl Phase {
    /// Every phase, in reporting order.
    pub const ALL: [Phase; 5] = [
        Phase::Neighbours,
        Phase::Interactions,
        Phase::Turbulence,
        Phase::Integration,
        Phase::Probes,
    ];

    /// Short name used in reports and JSON keys.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Neighbours => "neighbours",
            Phase::Interactions => "interactions",
            Phase::Turbulence => "turbulence",
            Phase::Integration => "integration",
            Phase::Probes => "probes",
        }
    }
}

/// The parts of [`Phase::Turbulence`], timed apart for the reports (their sum is the
/// phase's time up to the gaps between them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TurbulencePart {
    /// The wall functions (section 6): one gather per wall particle.
    WallFunctions = 0,
    /// The strain-rate pass (eq. 26): one neighbour pass over the fluid.
    Strain = 1,
    /// Mixing length (wall distance) and eddy viscosity per particle.
    Closure = 2,
}

impl TurbulencePart {
    /// Every part, in reporting order.
    pub const ALL: [TurbulencePart; 3] = [
        TurbulencePart::WallFunctions,
        TurbulencePart::Strain,
        TurbulencePart::Closure,
    ];

    /// Short name used in reports and JSON keys.
    pub fn name(self) -> &'static str {
        match self {
            TurbulencePart::WallFunctions => "wall_functions",
            TurbulencePart::Strain => "strain",
            TurbulencePart::Closure => "closure",
        }
    }
}

/// Accumulated seconds per [`Phase`], plus the number of force evaluations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// Seconds per phase, indexed by `Phase as usize`.
    pub seconds: [f64; 5],
    /// Seconds per [`TurbulencePart`] (included in `seconds[Phase::Turbulence]`, not added
    /// to [`PhaseTimes::total`]).
    pub turbulence_parts: [f64; 3],
    /// Number of right-hand-side evaluations (`Simulation::evaluate` calls).
    pub evaluations: u64,
}

impl PhaseTimes {
    /// Adds the time elapsed since `since` to `phase` and returns the current instant, so
    /// that consecutive phases can be chained without a gap.
    #[inline]
    pub fn add(&mut self, phase: Phase, since: Instant) -> Instant {
        let now = Instant::now();
        self.seconds[phase as usize] += (now - since).as_secs_f64();
        now
    }

    /// Adds the time elapsed since `since` to the turbulence part `part` and returns the
    /// current instant.
    #[inline]
    pub fn add_part(&mut self, part: TurbulencePart, since: Instant) -> Instant {
        let now = Instant::now();
        self.turbulence_parts[part as usize] += (now - since).as_secs_f64();
        now
    }

    /// Seconds spent in `phase`.
    pub fn get(&self, phase: Phase) -> f64 {
        self.seconds[phase as usize]
    }

    /// Total seconds over every phase.
    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// Zeroes every counter.
    pub fn reset(&mut self) {
        *self = PhaseTimes::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn add_accumulates_into_the_named_phase_only() {
        let mut t = PhaseTimes::default();
        let start = Instant::now();
        std::thread::sleep(std::time::Duration::from_millis(2));
        let next = t.add(Phase::Turbulence, start);
        assert!(t.get(Phase::Turbulence) >= 0.002);
        for p in Phase::ALL {
            if p != Phase::Turbulence {
                assert_eq!(t.get(p), 0.0, "{}", p.name());
            }
        }
        assert!(next >= start);
        assert_eq!(t.total(), t.get(Phase::Turbulence));
        t.reset();
        assert_eq!(t.total(), 0.0);
    }
}

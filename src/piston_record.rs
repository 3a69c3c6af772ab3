//! The record of the moving walls, `piston.csv`: for every `[[wall]]` with a motion, its
//! displacement and velocity as carried by its particles.
//!
//! The values are read back from the wall particles themselves (not from the motion law), so
//! the record shows what the fluid saw: `wall<i>.x` is the displacement (m) of the wall's
//! particles from their positions in the case file, positive towards +x, and `wall<i>.u` their
//! velocity along x (m/s). The wall is moved rigidly (`Simulation::move_walls`), so every
//! particle of one wall carries the same values; [`wall_state`] also returns the spread of the
//! displacement over the wall's particles, which is 0 for a rigid motion.

use crate::particles::Kind;
use crate::simulation::Simulation;

/// Displacement (m) and velocity (m/s) of one wall, from its particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallState {
    /// Displacement along x of the wall's particle with the smallest id (m).
    pub x: f64,
    /// Its velocity along x (m/s).
    pub u: f64,
    /// Largest minus smallest displacement over all the wall's particles (m): 0 when rigid.
    pub spread: f64,
    /// Number of particles of the wall.
    pub particles: usize,
}

/// The state of wall `w` (index into the case's `[[wall]]` list), read from its particles.
/// `None` if the wall has no particle.
pub fn wall_state(sim: &Simulation<2>, w: usize) -> Option<WallState> {
    let p = &sim.particles;
    let mut best: Option<(u32, f64, f64)> = None;
    let (mut lo, mut hi, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            continue;
        }
        let id = p.id[i];
        if sim.walls.wall[id as usize] as usize != w {
            continue;
        }
        let x = p.pos[0][i] - sim.walls.anchor[id as usize][0];
        lo = lo.min(x);
        hi = hi.max(x);
        n += 1;
        if best.is_none_or(|(b, _, _)| id < b) {
            best = Some((id, x, p.vel[0][i]));
        }
    }
    best.map(|(_, x, u)| WallState {
        x,
        u,
        spread: hi - lo,
        particles: n,
    })
}

/// The moving walls of a simulation and their `piston.csv` columns.
#[derive(Clone, Debug)]
pub struct PistonRecord {
    /// Indices of the moving walls.
    pub walls: Vec<usize>,
}

impl PistonRecord {
    /// The moving walls of `sim` (empty if every wall is fixed).
    pub fn new(sim: &Simulation<2>) -> Self {
        PistonRecord {
            walls: (0..sim.motions.len()).filter(|&w| !sim.motions[w].is_fixed()).collect(),
        }
    }

    /// True when no wall moves (no `piston.csv` is written).
    pub fn is_empty(&self) -> bool {
        self.walls.is_empty()
    }

    /// Header of `piston.csv`: `t`, then `wall<i>.x`, `wall<i>.u` for each moving wall.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["t".to_string()];
        for w in &self.walls {
            h.push(format!("wall{w}.x"));
            h.push(format!("wall{w}.u"));
        }
        h
    }

    /// One row: the time (s), then displacement (m) and velocity (m/s) of each moving wall.
    pub fn row(&self, sim: &Simulation<2>) -> Vec<f64> {
        let mut r = vec![sim.time];
        for &w in &self.walls {
            let s = wall_state(sim, w);
            r.push(s.map_or(f64::NAN, |s| s.x));
            r.push(s.map_or(f64::NAN, |s| s.u));
        }
        r
    }
}

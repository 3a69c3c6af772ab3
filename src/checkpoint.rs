//! Checkpoints: the whole state of a run in one versioned binary file, from which
//! `plunge resume` continues bit for bit as if the run had never stopped.
//!
//! Format (all numbers little-endian; `docs/reliability.md` has the table):
//!
//! ```text
//! magic "PLUNGECK" | format version u32 | file length u64 | dimension u32 | size of Real u32
//! case hash u64 | step u64 | time f64 | last dt f64, max |u| f64, max density deviation f64,
//! limiter u8 | n particles u64 | n wall particles u64
//! particles (current order): pos[d] f64×n per d, vel[d] Real×n per d, rho, mass, k, eps Real×n,
//!                            kind u8×n, id u32×n
//! integrator state:          verlet steps since its Euler step u64, n−1 flag u8,
//!                            if 1: vel_prev[d] Real×n per d, rho_prev Real×n
//! watch state:               density excursion in progress (see `put_excursion`)
//! wall table (by id):        anchor f64×D×nw, normal f64×D×nw, wall u16×nw, depth f64×nw
//! output cursors, run statistics (see `encode_state`)
//! CRC32 (IEEE) u32 of every byte before it
//! ```
//!
//! The particle order is the run's memory order, and `plunge run` takes a checkpoint only
//! before a step that rebuilds the neighbour list (`Simulation::next_step_rebuilds`): that
//! rebuild is a stable sort of this order, which the resumed run, rebuilding first, repeats,
//! so every neighbour sum keeps its order, hence bit-identity.
//! Derived fields (pressure, rates, ν_T, cell indices) are not stored: every step recomputes
//! them before use.
//!
//! Reading never panics and never trusts a length before checking it against the bytes that
//! are there: a damaged, truncated or foreign file gives a [`CheckpointError`] naming the file
//! and what is wrong with it (`tests/checkpoint_fuzz.rs` fuzzes the reader).

use crate::case::schema::Case;
use crate::particles::{Kind, Particles, Real, WallTable};
use crate::physics::time_step::Limiter;
use crate::schedule::{OutputCursors, RunState, RunStats};
use crate::simulation::{Simulation, StepInfo, VERLET_EULER_EVERY};
use crate::watch::DensityExcursion;
use std::path::{Path, PathBuf};

/// First eight bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"PLUNGECK";

/// Version of the layout; a file of another version is refused. Version 2 added the `verlet`
/// integrator's state and the largest fluid speed of the run statistics; version 3 the watch's
/// density excursion in progress and the tolerated excursions of the run statistics.
pub const FORMAT_VERSION: u32 = 3;

/// How many checkpoints are kept in `checkpoints/` (the newest ones).
pub const KEEP: usize = 2;

/// Bytes before the particle arrays.
const HEADER_LEN: usize = 8 + 4 + 8 + 4 + 4 + 8 + 8 + 8 + 3 * 8 + 1 + 8 + 8;

/// Why a checkpoint cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// OS error.
        source: std::io::Error,
    },
    /// The file does not start with the checkpoint magic.
    #[error("{}: not a plunge checkpoint (it does not start with \"PLUNGECK\")", path.display())]
    NotACheckpoint {
        /// File.
        path: PathBuf,
    },
    /// Written by a plunge with another checkpoint layout.
    #[error(
        "{}: checkpoint format version {found}, this plunge reads version {expected} only: \
         resume with the plunge that wrote it, or start the run again",
        path.display()
    )]
    Version {
        /// File.
        path: PathBuf,
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        expected: u32,
    },
    /// Shorter or longer than its header says (a write cut short).
    #[error("{}: truncated or padded: {actual} bytes, the header says {declared}", path.display())]
    Truncated {
        /// File.
        path: PathBuf,
        /// Bytes present.
        actual: u64,
        /// Bytes the header declares.
        declared: u64,
    },
    /// The checksum does not match: some bytes changed after writing.
    #[error("{}: damaged: CRC32 {found:08x} stored, {computed:08x} computed", path.display())]
    Corrupt {
        /// File.
        path: PathBuf,
        /// Stored checksum.
        found: u32,
        /// Checksum of the content.
        computed: u32,
    },
    /// The content is inconsistent (impossible values or counts).
    #[error("{}: invalid content: {what}", path.display())]
    Invalid {
        /// File.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// Written for another case (or after `case.toml` was edited).
    #[error(
        "{}: written for another case (case hash {found:016x}, this case.toml gives {expected:016x}): \
         only end_time, checkpoint_every, checkpoint_times and the watch's numerics.max_density_deviation, \
         density_band_window and density_hard_limit may change between a run and its resume",
        path.display()
    )]
    ForeignCase {
        /// File.
        path: PathBuf,
        /// Hash in the file.
        found: u64,
        /// Hash of the case being resumed.
        expected: u64,
    },
}

/// A decoded checkpoint.
#[derive(Clone, Debug)]
pub struct Checkpoint<const D: usize> {
    /// Hash of the case it was written for ([`case_hash`]).
    pub case_hash: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Statistics of the last step.
    pub last: StepInfo,
    /// Particles, persistent fields only (derived fields zero), in the order of the run.
    pub particles: Particles<D>,
    /// Wall particles' fixed data, by id.
    pub walls: WallTable<D>,
    /// Output cursors and run statistics.
    pub state: RunState,
    /// Steps the `verlet` integrator took since its last Euler step (its n−1 state is in
    /// `particles.vel_prev` and `particles.rho_prev`, empty when none is kept).
    pub verlet_count: u64,
    /// The watch's density excursion in progress (`None`: the last step ended inside the band).
    pub excursion: Option<DensityExcursion>,
}

/// 64-bit FNV-1a hash of the case as run, ignoring the keys that may change between a run and
/// its resume (`end_time`, `checkpoint_every`, `checkpoint_times`, and the watch's
/// `numerics.max_density_deviation`, `density_band_window` and `density_hard_limit`, which
/// change when a run stops, not its state).
pub fn case_hash(case: &Case) -> u64 {
    let mut c = case.clone();
    c.end_time = 1.0;
    c.checkpoint_every = 0.0;
    c.checkpoint_times.clear();
    // The watch's density band decides when a run stops, not what it computes: a run
    // stopped by it may go on from its last checkpoint with a wider band.
    c.numerics.max_density_deviation = 0.1;
    c.numerics.density_band_window = crate::watch::DEFAULT_DENSITY_BAND_WINDOW;
    c.numerics.density_hard_limit = None;
    let text = crate::case::to_toml(&c);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Little-endian encoding of the array element types.
trait Le: Sized + Copy {
    const SIZE: usize;
    fn put(self, out: &mut Vec<u8>);
    fn get(b: &[u8]) -> Self;
}

macro_rules! le {
    ($($t:ty),*) => {$(
        impl Le for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline(always)]
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            #[inline(always)]
            fn get(b: &[u8]) -> Self {
                let mut a = [0u8; std::mem::size_of::<$t>()];
                a.copy_from_slice(&b[..std::mem::size_of::<$t>()]);
                <$t>::from_le_bytes(a)
            }
        }
    )*};
}
le!(u8, u16, u32, u64, f32, f64);

fn put_slice<T: Le>(out: &mut Vec<u8>, v: &[T]) {
    out.reserve(v.len() * T::SIZE);
    for &x in v {
        x.put(out);
    }
}

fn limiter_code(l: Option<Limiter>) -> u8 {
    match l {
        None => 0,
        Some(Limiter::Cfl) => 1,
        Some(Limiter::Forces) => 2,
        Some(Limiter::Viscous) => 3,
        Some(Limiter::Fixed) => 4,
        Some(Limiter::Diffusion) => 5,
    }
}

/// Encodes the state of `sim` and the run state into checkpoint bytes.
pub fn encode<const D: usize>(sim: &Simulation<D>, state: &RunState, case_hash: u64) -> Vec<u8> {
    let p = &sim.particles;
    let w = &sim.walls;
    let n = p.len();
    let nw = w.len();
    let mut out = Vec::with_capacity(HEADER_LEN + n * (8 * D + 8 * D + 32 + 5) + nw * (16 * D + 10) + 256);
    out.extend_from_slice(&MAGIC);
    FORMAT_VERSION.put(&mut out);
    0u64.put(&mut out); // file length, patched below
    (D as u32).put(&mut out);
    (std::mem::size_of::<Real>() as u32).put(&mut out);
    case_hash.put(&mut out);
    sim.step.put(&mut out);
    sim.time.put(&mut out);
    sim.last.dt.put(&mut out);
    sim.last.max_speed.put(&mut out);
    sim.last.max_density_deviation.put(&mut out);
    limiter_code(sim.last.limiter).put(&mut out);
    (n as u64).put(&mut out);
    (nw as u64).put(&mut out);
    debug_assert_eq!(out.len(), HEADER_LEN);
    for d in 0..D {
        put_slice(&mut out, &p.pos[d]);
    }
    for d in 0..D {
        put_slice(&mut out, &p.vel[d]);
    }
    put_slice(&mut out, &p.rho);
    put_slice(&mut out, &p.mass);
    // k and ε are stored in single precision (`TurbReal`) and written as `f64` (exactly).
    let wide = |v: &[crate::particles::TurbReal]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
    put_slice(&mut out, &wide(&p.k));
    put_slice(&mut out, &wide(&p.eps));
    out.extend(p.kind.iter().map(|&k| k as u8));
    put_slice(&mut out, &p.id);
    // Integrator state: the `verlet` scheme's step count and n−1 velocities and densities.
    sim.verlet_count.put(&mut out);
    let has_prev = !p.rho_prev.is_empty();
    (has_prev as u8).put(&mut out);
    if has_prev {
        for d in 0..D {
            put_slice(&mut out, &p.vel_prev[d]);
        }
        put_slice(&mut out, &p.rho_prev);
    }
    // Watch state: the density excursion in progress decides when the run stops.
    put_excursion(&mut out, sim.excursion.as_ref());
    for a in &w.anchor {
        put_slice(&mut out, a);
    }
    for a in &w.normal {
        put_slice(&mut out, a);
    }
    put_slice(&mut out, &w.wall);
    put_slice(&mut out, &w.depth);
    encode_state(&mut out, state);
    let len = (out.len() + 4) as u64;
    out[12..20].copy_from_slice(&len.to_le_bytes());
    let crc = crc32fast::hash(&out);
    crc.put(&mut out);
    out
}

fn encode_state(out: &mut Vec<u8>, s: &RunState) {
    let c = &s.cursors;
    c.next_probe.put(out);
    c.next_frame.put(out);
    c.frame_no.put(out);
    (c.profiles_done.len() as u64).put(out);
    for v in &c.profiles_done {
        (v.len() as u64).put(out);
        out.extend(v.iter().map(|&b| b as u8));
    }
    (c.pictures_done.len() as u64).put(out);
    out.extend(c.pictures_done.iter().map(|&b| b as u8));
    let t = &s.stats;
    for x in [
        t.initial_mass,
        t.initial_volume,
        t.max_density_deviation,
        t.dt_min,
        t.dt_max,
        t.max_speed,
    ] {
        x.put(out);
    }
    t.removed.put(out);
    t.wall_seconds_before.put(out);
    t.density_excursions.put(out);
    put_excursion(out, t.worst_excursion.as_ref());
}

/// A density excursion: flag u8 (0 none, 1 present), then since f64, until f64, steps u64,
/// worst deviation f64, its time f64, its particle id u32.
fn put_excursion(out: &mut Vec<u8>, e: Option<&DensityExcursion>) {
    (e.is_some() as u8).put(out);
    if let Some(e) = e {
        e.since.put(out);
        e.until.put(out);
        e.steps.put(out);
        e.worst.put(out);
        e.worst_time.put(out);
        e.worst_id.put(out);
    }
}

fn get_excursion(r: &mut Dec, what: &str) -> DecResult<Option<DensityExcursion>> {
    match r.get::<u8>(&format!("{what} flag"))? {
        0 => Ok(None),
        1 => {
            let e = DensityExcursion {
                since: r.get(&format!("{what} start"))?,
                until: r.get(&format!("{what} end"))?,
                steps: r.get(&format!("{what} steps"))?,
                worst: r.get(&format!("{what} worst deviation"))?,
                worst_time: r.get(&format!("{what} worst time"))?,
                worst_id: r.get(&format!("{what} worst particle"))?,
            };
            let finite = e.since.is_finite() && e.until.is_finite() && e.worst.is_finite() && e.worst_time.is_finite();
            if !(finite && e.since <= e.until && e.steps >= 1) {
                return Err(format!(
                    "{what}: start {} s, end {} s, {} steps, worst {} is not a finite excursion of at least one step",
                    e.since, e.until, e.steps, e.worst
                ));
            }
            Ok(Some(e))
        }
        x => Err(format!("{what} flag {x} is neither 0 nor 1")),
    }
}

/// A bounds-checked reader over the bytes of a checkpoint.
struct Dec<'a> {
    b: &'a [u8],
    at: usize,
}

/// Why decoding stopped (turned into a [`CheckpointError::Invalid`]).
type DecResult<T> = Result<T, String>;

impl<'a> Dec<'a> {
    fn take(&mut self, n: usize, what: &str) -> DecResult<&'a [u8]> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len());
        match end {
            Some(e) => {
                let s = &self.b[self.at..e];
                self.at = e;
                Ok(s)
            }
            None => Err(format!(
                "{what} needs {n} bytes at offset {}, only {} are left",
                self.at,
                self.b.len() - self.at
            )),
        }
    }
    fn get<T: Le>(&mut self, what: &str) -> DecResult<T> {
        Ok(T::get(self.take(T::SIZE, what)?))
    }
    fn count(&mut self, what: &str, elem: usize) -> DecResult<usize> {
        let n: u64 = self.get(what)?;
        let left = (self.b.len() - self.at) as u64;
        if n.checked_mul(elem.max(1) as u64).is_none_or(|bytes| bytes > left) {
            return Err(format!("{what} = {n} does not fit in the {left} bytes left"));
        }
        Ok(n as usize)
    }
    fn vec<T: Le>(&mut self, n: usize, what: &str) -> DecResult<Vec<T>> {
        let bytes = n
            .checked_mul(T::SIZE)
            .ok_or_else(|| format!("{what}: {n} elements overflow"))?;
        let raw = self.take(bytes, what)?;
        Ok(raw.chunks_exact(T::SIZE).map(T::get).collect())
    }
}

/// Decodes checkpoint bytes read from `path` (used in messages). Checks, in order: magic,
/// version, length, checksum, then the content.
pub fn decode<const D: usize>(bytes: &[u8], path: &Path) -> Result<Checkpoint<D>, CheckpointError> {
    let invalid = |what: String| CheckpointError::Invalid {
        path: path.to_path_buf(),
        what,
    };
    if bytes.len() < 8 || bytes[..8] != MAGIC {
        return Err(CheckpointError::NotACheckpoint {
            path: path.to_path_buf(),
        });
    }
    if bytes.len() < 20 {
        return Err(CheckpointError::Truncated {
            path: path.to_path_buf(),
            actual: bytes.len() as u64,
            declared: HEADER_LEN as u64 + 4,
        });
    }
    let version = u32::get(&bytes[8..12]);
    if version != FORMAT_VERSION {
        return Err(CheckpointError::Version {
            path: path.to_path_buf(),
            found: version,
            expected: FORMAT_VERSION,
        });
    }
    let declared = u64::get(&bytes[12..20]);
    if declared != bytes.len() as u64 {
        return Err(CheckpointError::Truncated {
            path: path.to_path_buf(),
            actual: bytes.len() as u64,
            declared,
        });
    }
    if bytes.len() < HEADER_LEN + 4 {
        return Err(invalid(format!(
            "{} bytes, shorter than the {} of the header",
            bytes.len(),
            HEADER_LEN + 4
        )));
    }
    let (body, tail) = bytes.split_at(bytes.len() - 4);
    let found = u32::get(tail);
    let computed = crc32fast::hash(body);
    if found != computed {
        return Err(CheckpointError::Corrupt {
            path: path.to_path_buf(),
            found,
            computed,
        });
    }
    decode_body(body).map_err(invalid)
}

/// Decodes the checksummed part (after the checks of [`decode`]); also the fuzz target.
fn decode_body<const D: usize>(body: &[u8]) -> DecResult<Checkpoint<D>> {
    let mut r = Dec { b: body, at: 20 };
    let dim: u32 = r.get("dimension")?;
    if dim as usize != D {
        return Err(format!("written for {dim} dimensions, this run has {D}"));
    }
    let real: u32 = r.get("size of Real")?;
    if real as usize != std::mem::size_of::<Real>() {
        return Err(format!(
            "fields stored with {real}-byte floats, this plunge uses {}-byte floats",
            std::mem::size_of::<Real>()
        ));
    }
    let case_hash: u64 = r.get("case hash")?;
    let step: u64 = r.get("step")?;
    let time: f64 = r.get("time")?;
    if !(time.is_finite() && time >= 0.0) {
        return Err(format!("time {time} is not a finite time ≥ 0"));
    }
    let dt: f64 = r.get("last dt")?;
    let max_speed: f64 = r.get("last max speed")?;
    let max_density_deviation: f64 = r.get("last density deviation")?;
    let limiter = match r.get::<u8>("limiter")? {
        0 => None,
        1 => Some(Limiter::Cfl),
        2 => Some(Limiter::Forces),
        3 => Some(Limiter::Viscous),
        4 => Some(Limiter::Fixed),
        5 => Some(Limiter::Diffusion),
        x => return Err(format!("unknown time-step limiter code {x}")),
    };
    let per_particle = 8 * D + Real_SIZE * (D + 4) + 1 + 4;
    let n = r.count("particle count", per_particle)?;
    let nw = r.count("wall particle count", 16 * D + 10)?;
    if nw > n {
        return Err(format!("{nw} wall particles but only {n} particles"));
    }
    let mut pos: [Vec<f64>; D] = std::array::from_fn(|_| Vec::new());
    for (d, v) in pos.iter_mut().enumerate() {
        *v = r.vec(n, &format!("position component {d}"))?;
    }
    let mut vel: [Vec<Real>; D] = std::array::from_fn(|_| Vec::new());
    for (d, v) in vel.iter_mut().enumerate() {
        *v = r.vec(n, &format!("velocity component {d}"))?;
    }
    let rho: Vec<Real> = r.vec(n, "density")?;
    let mass: Vec<Real> = r.vec(n, "mass")?;
    let k: Vec<Real> = r.vec(n, "k")?;
    let eps: Vec<Real> = r.vec(n, "epsilon")?;
    let kind_raw: Vec<u8> = r.vec(n, "kind")?;
    let id: Vec<u32> = r.vec(n, "id")?;
    let verlet_count: u64 = r.get("verlet step count")?;
    if verlet_count >= VERLET_EULER_EVERY {
        return Err(format!(
            "verlet step count {verlet_count}, the scheme takes an Euler step every {VERLET_EULER_EVERY}"
        ));
    }
    let mut vel_prev: [Vec<Real>; D] = std::array::from_fn(|_| Vec::new());
    let mut rho_prev: Vec<Real> = Vec::new();
    match r.get::<u8>("n-1 state flag")? {
        0 => {}
        1 => {
            for (d, v) in vel_prev.iter_mut().enumerate() {
                *v = r.vec(n, &format!("n-1 velocity component {d}"))?;
            }
            rho_prev = r.vec(n, "n-1 density")?;
        }
        x => return Err(format!("n-1 state flag {x} is neither 0 nor 1")),
    }
    let excursion = get_excursion(&mut r, "density excursion")?;
    let mut walls = WallTable::<D>::default();
    let flat: Vec<f64> = r.vec(nw * D, "wall anchors")?;
    walls.anchor = flat.chunks_exact(D).map(|c| std::array::from_fn(|d| c[d])).collect();
    let flat: Vec<f64> = r.vec(nw * D, "wall normals")?;
    walls.normal = flat.chunks_exact(D).map(|c| std::array::from_fn(|d| c[d])).collect();
    walls.wall = r.vec(nw, "wall indices")?;
    walls.depth = r.vec(nw, "wall depths")?;
    let state = decode_state(&mut r)?;
    if r.at != body.len() {
        return Err(format!("{} unexpected bytes after the run state", body.len() - r.at));
    }

    // Content checks: what the time step relies on.
    let mut kinds = Vec::with_capacity(n);
    let mut seen_wall = vec![false; nw];
    let mut fluid_ids = Vec::new();
    for i in 0..n {
        let kind = match kind_raw[i] {
            0 => Kind::Fluid,
            1 => Kind::Edge,
            2 => Kind::Dummy,
            x => return Err(format!("particle {i}: unknown kind {x}")),
        };
        let idx = id[i] as usize;
        if kind.is_wall() {
            if idx >= nw {
                return Err(format!("wall particle {i} has id {idx}, beyond the {nw} wall ids"));
            }
            if std::mem::replace(&mut seen_wall[idx], true) {
                return Err(format!("wall id {idx} appears twice"));
            }
        } else {
            if idx < nw {
                return Err(format!("fluid particle {i} has wall id {idx}"));
            }
            fluid_ids.push(id[i]);
        }
        let finite = (0..D).all(|d| pos[d][i].is_finite() && vel[d][i].is_finite());
        let positive = |x: Real| x > 0.0 && x.is_finite();
        if !(finite && positive(rho[i]) && positive(mass[i])) {
            return Err(format!(
                "particle {i} (id {idx}) has a non-finite position or velocity, or a density or mass that is not > 0"
            ));
        }
        if !(k[i].is_finite() && eps[i].is_finite()) {
            return Err(format!("particle {i} (id {idx}) has a non-finite k or epsilon"));
        }
        let prev_ok = rho_prev.is_empty() || ((0..D).all(|d| vel_prev[d][i].is_finite()) && positive(rho_prev[i]));
        if !prev_ok {
            return Err(format!(
                "particle {i} (id {idx}) has a non-finite n-1 velocity or an n-1 density that is not > 0"
            ));
        }
        kinds.push(kind);
    }
    if let Some(missing) = seen_wall.iter().position(|&s| !s) {
        return Err(format!("wall id {missing} has no particle"));
    }
    fluid_ids.sort_unstable();
    if let Some(w) = fluid_ids.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!("fluid id {} appears twice", w[0]));
    }
    for j in 0..nw {
        let ok = (0..D).all(|d| walls.anchor[j][d].is_finite() && walls.normal[j][d].is_finite())
            && walls.depth[j].is_finite();
        if !ok {
            return Err(format!("wall table entry {j} is not finite"));
        }
    }
    let mut particles = Particles::<D>::new();
    for i in 0..n {
        particles.push(
            std::array::from_fn(|d| pos[d][i]),
            std::array::from_fn(|d| vel[d][i]),
            rho[i],
            mass[i],
            kinds[i],
            id[i],
        );
    }
    particles.k = k.iter().map(|&x| x as crate::particles::TurbReal).collect();
    particles.eps = eps.iter().map(|&x| x as crate::particles::TurbReal).collect();
    particles.vel_prev = vel_prev;
    particles.rho_prev = rho_prev;
    Ok(Checkpoint {
        case_hash,
        time,
        step,
        last: StepInfo {
            dt,
            limiter,
            max_speed,
            max_density_deviation,
            removed: 0,
            excursion_ended: None,
        },
        particles,
        walls,
        state,
        verlet_count,
        excursion,
    })
}

#[allow(non_upper_case_globals)]
const Real_SIZE: usize = std::mem::size_of::<Real>();

fn decode_state(r: &mut Dec) -> DecResult<RunState> {
    let next_probe: f64 = r.get("next probe time")?;
    let next_frame: f64 = r.get("next frame time")?;
    let frame_no: u64 = r.get("frame number")?;
    let np = r.count("profile schedule count", 8)?;
    let mut profiles_done = Vec::with_capacity(np);
    for i in 0..np {
        let m = r.count(&format!("profile schedule {i} length"), 1)?;
        profiles_done.push(bools(r.vec::<u8>(m, "profile flags")?)?);
    }
    let m = r.count("picture schedule length", 1)?;
    let pictures_done = bools(r.vec::<u8>(m, "picture flags")?)?;
    let mut f = [0.0; 6];
    for (x, what) in f.iter_mut().zip([
        "initial mass",
        "initial volume",
        "max density deviation",
        "dt min",
        "dt max",
        "max speed",
    ]) {
        *x = r.get(what)?;
    }
    let removed: u64 = r.get("removed count")?;
    let wall_seconds_before: f64 = r.get("wall seconds")?;
    let density_excursions: u64 = r.get("density excursion count")?;
    let worst_excursion = get_excursion(r, "worst density excursion")?;
    Ok(RunState {
        cursors: OutputCursors {
            next_probe,
            next_frame,
            frame_no,
            profiles_done,
            pictures_done,
        },
        stats: RunStats {
            initial_mass: f[0],
            initial_volume: f[1],
            max_density_deviation: f[2],
            dt_min: f[3],
            dt_max: f[4],
            max_speed: f[5],
            removed,
            wall_seconds_before,
            density_excursions,
            worst_excursion,
        },
    })
}

fn bools(v: Vec<u8>) -> DecResult<Vec<bool>> {
    v.into_iter()
        .map(|b| match b {
            0 => Ok(false),
            1 => Ok(true),
            x => Err(format!("flag byte {x} is neither 0 nor 1")),
        })
        .collect()
}

/// Reads and decodes the checkpoint at `path`.
pub fn read<const D: usize>(path: &Path) -> Result<Checkpoint<D>, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode(&bytes, path)
}

/// Reads the checkpoint at `path` and checks that it belongs to the case of hash `expected`.
pub fn read_for_case<const D: usize>(path: &Path, expected: u64) -> Result<Checkpoint<D>, CheckpointError> {
    let ck = read::<D>(path)?;
    if ck.case_hash != expected {
        return Err(CheckpointError::ForeignCase {
            path: path.to_path_buf(),
            found: ck.case_hash,
            expected,
        });
    }
    Ok(ck)
}

/// File name of the checkpoint of step `step`.
pub fn file_name(step: u64) -> String {
    format!("ckpt_{step:010}.bin")
}

/// The checkpoints in `dir` (`ckpt_<step>.bin`), newest (highest step) first. A missing folder
/// has none.
pub fn list(dir: &Path) -> Vec<(u64, PathBuf)> {
    let mut v: Vec<(u64, PathBuf)> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                let name = e.file_name().into_string().ok()?;
                let step = name.strip_prefix("ckpt_")?.strip_suffix(".bin")?;
                if step.is_empty() || !step.bytes().all(|b| b.is_ascii_digit()) {
                    return None;
                }
                Some((step.parse().ok()?, e.path()))
            })
            .collect(),
        Err(_) => Vec::new(),
    };
    v.sort_by_key(|c| std::cmp::Reverse(c.0));
    v
}

/// Writes a checkpoint of `sim` into `dir` atomically and removes all but the [`KEEP`] newest.
/// Returns the path written.
pub fn save<const D: usize>(
    dir: &Path,
    sim: &Simulation<D>,
    state: &RunState,
    case_hash: u64,
) -> std::io::Result<PathBuf> {
    let path = dir.join(file_name(sim.step));
    crate::io::atomic::write_atomic(&path, &encode(sim, state, case_hash))?;
    for (_, old) in list(dir).into_iter().skip(KEEP) {
        std::fs::remove_file(&old)?;
    }
    Ok(path)
}

/// The newest usable checkpoint in `dir` for the case of hash `expected`, trying older ones
/// when the newest is damaged. Returns the checkpoint and its path, and every checkpoint that
/// was refused with why. `Ok(None, refused)` when none is usable.
pub fn load_latest<const D: usize>(
    dir: &Path,
    expected: u64,
) -> (Option<(PathBuf, Checkpoint<D>)>, Vec<CheckpointError>) {
    let mut refused = Vec::new();
    for (_, path) in list(dir) {
        match read_for_case::<D>(&path, expected) {
            Ok(ck) => return (Some((path, ck)), refused),
            Err(e) => refused.push(e),
        }
    }
    (None, refused)
}

/// Puts the checkpoint's state into `sim`, a simulation freshly built from the same case.
/// Checks that the wall table fits the case's walls.
pub fn restore<const D: usize>(
    sim: &mut Simulation<D>,
    ck: Checkpoint<D>,
    path: &Path,
) -> Result<RunState, CheckpointError> {
    let invalid = |what: String| CheckpointError::Invalid {
        path: path.to_path_buf(),
        what,
    };
    if ck.walls.len() != sim.walls.len() {
        return Err(invalid(format!(
            "{} wall particles, the case has {}",
            ck.walls.len(),
            sim.walls.len()
        )));
    }
    if let Some(&w) = ck.walls.wall.iter().find(|&&w| w as usize >= sim.motions.len()) {
        return Err(invalid(format!(
            "wall index {w}, the case has {} walls",
            sim.motions.len()
        )));
    }
    sim.particles = ck.particles;
    sim.walls = ck.walls;
    sim.n_wall = sim.walls.len();
    sim.time = ck.time;
    sim.step = ck.step;
    sim.last = ck.last;
    sim.verlet_count = ck.verlet_count;
    sim.excursion = ck.excursion;
    Ok(ck.state)
}

/// For the fuzz tests: decodes `body` (the bytes before the checksum, header included) with no
/// magic, length or checksum check, so that random content reaches the content checks.
#[doc(hidden)]
pub fn decode_unchecked_for_fuzz(body: &[u8]) -> Result<(), String> {
    if body.len() < 20 {
        return Err("short".into());
    }
    decode_body::<2>(body).map(|_| ())
}

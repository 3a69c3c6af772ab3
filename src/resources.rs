//! Resource checks before a run starts: the memory the run will take and the disk space its
//! outputs will fill, estimated from the case alone (before any particle is allocated), against
//! what the machine has (`MemAvailable` of `/proc/meminfo`, free space of the output folder's
//! file system). A run that would swap or fill the disk is refused with a clear message
//! (`--force` overrides); see `docs/reliability.md`.

use crate::case::schema::{Case, ProbeKind, Shape};
use crate::checkpoint::KEEP;
use crate::particles::Real;
use std::path::Path;

const R: usize = std::mem::size_of::<Real>();
const F: usize = std::mem::size_of::<f64>();

/// Bytes of memory per particle while running, in 2D, an upper bound: the particle arrays
/// counted with every field at 8 B (x, u, du/dt, ρ, m, k, ε, p, dρ/dt, ν_T, strain rate,
/// dk/dt, dε/dt, kind, id, cell: 137 B; now k, ε, ν_T, S, dk/dt, dε/dt are `f32`
/// and there is no pressure array, so the bound is loose by about 44 B), the symplectic
/// backup (u, ρ: 24 B; x^n is not kept) or the `verlet` n−1 state (u, ρ: 24 B), the
/// reorder scratch and permutation (25 B), the turbulence scratch (mixing length, wall
/// distance, ∇·r, free-surface flag: 25 B), the shifting and δ-SPH buffers (∇C, n, ∇·r, δr,
/// ∇ρ: 72 B) and the largest transient, the arrays gathered to write a frame (97 B). An upper
/// bound: `Simulation::heap_bytes` measures 151 B per particle (the benchmark dam break) to
/// 156 B (the k flume at the paper's dx) without the scratch of the options and the frame
/// (docs/performance.md).
pub const BYTES_PER_PARTICLE: usize = {
    let arrays = 2 * F + 2 * R + 2 * R + 10 * R + 1 + 4 + 4;
    let backup = 2 * R + R;
    let reorder = F + R + 4 + 1 + 4;
    let turbulence = R + F + R + 1;
    let options = 2 * F + 2 * F + F + 2 * F + 2 * R;
    let frame = 3 * F + 3 * F + 6 * F + 1;
    arrays + backup + reorder + turbulence + options + frame
};

/// Bytes of one frame file per particle: points and velocity (3 × f64 each), seven scalar f64
/// fields, kind (u8), id (u32), and the VTK cell arrays (connectivity, offsets: i64; type: u8).
pub const FRAME_BYTES_PER_PARTICLE: usize = 3 * F + 3 * F + 7 * F + 1 + 4 + 8 + 8 + 1;

/// Bytes of a checkpoint per particle (positions, velocities, ρ, m, k, ε, kind, id) and per wall
/// particle (wall table).
pub const CHECKPOINT_BYTES_PER_PARTICLE: usize = 2 * F + 2 * R + 4 * R + 1 + 4 + 3 * R;

/// What a run will need.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// Particles (fluid from the blocks' areas, walls from the polylines' lengths and layers).
    pub particles: f64,
    /// Memory while running (bytes).
    pub memory: f64,
    /// Frames still to write.
    pub frames: f64,
    /// Outputs still to write (bytes): frames, probe rows, checkpoints.
    pub output: f64,
}

/// Shoelace area of a polygon (m²).
fn area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    let mut a = 0.0;
    for i in 0..n {
        let (x0, z0) = (p[i][0], p[i][1]);
        let (x1, z1) = (p[(i + 1) % n][0], p[(i + 1) % n][1]);
        a += x0 * z1 - x1 * z0;
    }
    0.5 * a.abs()
}

/// Estimates the resources of `case` from simulated time `from` (s) to its end.
pub fn estimate(case: &Case, from: f64) -> Estimate {
    let dx = case.numerics.dx;
    let mut fluid = 0.0;
    for f in &case.fluids {
        fluid += match &f.shape {
            Shape::Box { min, max } => ((max[0] - min[0]) * (max[1] - min[1])).abs(),
            Shape::Polygon(p) => area(p),
        } / (dx * dx);
    }
    let mut wall = 0.0;
    for w in &case.walls {
        let len: f64 = w
            .polyline
            .windows(2)
            .map(|s| ((s[1][0] - s[0][0]).powi(2) + (s[1][1] - s[0][1]).powi(2)).sqrt())
            .sum();
        wall += (len / dx + 1.0) * (w.layers as f64 + 1.0);
    }
    let n = fluid + wall;
    let left = (case.end_time - from).max(0.0);
    let frames = if case.output_every > 0.0 {
        (left / case.output_every).floor() + 1.0
    } else {
        0.0
    };
    let columns = 1 + case
        .probes
        .iter()
        .filter(|p| !matches!(p.kind, ProbeKind::Profile { .. } | ProbeKind::Line { .. }))
        .count()
        * 2;
    let probe_rows = if case.probe_every > 0.0 {
        left / case.probe_every + 1.0
    } else {
        0.0
    };
    let checkpoints = (KEEP + 1) as f64 * (n * CHECKPOINT_BYTES_PER_PARTICLE as f64 + wall * 42.0);
    Estimate {
        particles: n,
        memory: n * BYTES_PER_PARTICLE as f64 + 16.0e6,
        frames,
        output: frames * (n * FRAME_BYTES_PER_PARTICLE as f64 + 4096.0)
            + probe_rows * columns as f64 * 25.0
            + checkpoints,
    }
}

/// `MemAvailable` of `/proc/meminfo` (bytes), if readable.
pub fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse_meminfo(&text)
}

/// `MemAvailable` (bytes) from the text of `/proc/meminfo`.
pub fn parse_meminfo(text: &str) -> Option<f64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Free space (bytes) of the file system that holds `dir` (or its nearest existing ancestor).
pub fn available_disk(dir: &Path) -> Option<f64> {
    let mut d = dir;
    loop {
        if d.exists() {
            return fs4::available_space(d).ok().map(|b| b as f64);
        }
        d = match d.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        if d == Path::new(".") && !d.exists() {
            return None;
        }
    }
}

fn mb(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.1} MB", b / 1e6)
    }
}

/// Compares the estimate with what the machine has. `Err` with the reason when it does not
/// fit; the caller refuses the run unless forced.
pub fn verdict(e: &Estimate, memory: Option<f64>, disk: Option<f64>, out: &Path) -> Result<(), String> {
    let mut why = Vec::new();
    if let Some(m) = memory {
        if e.memory > m {
            why.push(format!(
                "memory: the run needs about {} ({:.3e} particles × {} bytes), the machine has {} available \
                 (MemAvailable): coarsen numerics.dx or shrink the fluid and walls",
                mb(e.memory),
                e.particles,
                BYTES_PER_PARTICLE,
                mb(m)
            ));
        }
    }
    if let Some(d) = disk {
        if e.output > d {
            why.push(format!(
                "disk: the outputs need about {} ({:.0} frames of {:.3e} particles, probes, {} checkpoints), \
                 {} has {} free: raise case.output_every or free space",
                mb(e.output),
                e.frames,
                e.particles,
                KEEP + 1,
                out.display(),
                mb(d)
            ));
        }
    }
    if why.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "the run does not fit this machine:\n  {}\n(pass --force to run anyway)",
            why.join("\n  ")
        ))
    }
}

/// The resource check of `plunge run`/`resume`: `Err(message)` when the run does not fit and
/// `force` is false.
pub fn check(case: &Case, from: f64, out: &Path, force: bool) -> Result<Estimate, String> {
    let e = estimate(case, from);
    match verdict(&e, available_memory(), available_disk(out), out) {
        Err(msg) if !force => Err(msg),
        _ => Ok(e),
    }
}

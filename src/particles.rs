//! Particle storage: structure of arrays, one flat `Vec` per field.
//!
//! Fluid and wall particles share the arrays (walls are not special in the pair loops except
//! where model.md says so), tagged by [`Kind`]. Positions are `f64` (a 13 m flume at 2.5 mm
//! spacing needs ~1e-7 relative resolution after 1e5 steps); every other field is [`Real`].
//!
//! Particles are reordered by neighbour cell at every rebuild of the cell list, so that
//! neighbours are close in memory; `id` keeps each particle's identity across reorders
//! (walls have ids `0..n_wall`, fluid `n_wall..n`, see [`WallTable`]).

/// Floating-point type of the non-position fields (velocity, density, acceleration).
pub type Real = f64;

/// Floating-point type of the stored turbulence fields k, ε, S, ν_T, dk/dt and dε/dt (and the
/// symplectic backup of k and ε): single precision, to halve their memory. Every
/// operation on them is done in `f64`; only the stored values are rounded.
pub type TurbReal = f32;

/// Floating-point type of `p/ρ²`, stored per particle between the equation of state and the
/// momentum pass. Single precision (4 bytes per particle): the pair sum is done in
/// `f64`, only the stored value is rounded (relative 6e-8, far below the scheme's truncation
/// error), and the same rounded value enters both particles of a pair, so the pair force
/// stays exactly antisymmetric.
pub type PressureReal = f32;

/// What a particle is.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Kind {
    /// A fluid particle: moves with the flow.
    Fluid = 0,
    /// A wall particle on the wall line (edge layer).
    Edge = 1,
    /// A wall particle behind the wall line (dummy layers).
    Dummy = 2,
}

impl Kind {
    /// True for edge and dummy particles.
    #[inline(always)]
    pub fn is_wall(self) -> bool {
        self != Kind::Fluid
    }
}

/// The per-particle state of a simulation in `D` dimensions (SoA).
#[derive(Clone, Debug)]
pub struct Particles<const D: usize> {
    /// Position components (m).
    pub pos: [Vec<f64>; D],
    /// Velocity components (m/s).
    pub vel: [Vec<Real>; D],
    /// Density ρ (kg/m³), evolved by continuity (eq. 20) for fluid and walls.
    pub rho: Vec<Real>,
    /// Mass (kg per unit width in 2D).
    pub mass: Vec<Real>,
    /// Fluid, edge or dummy.
    pub kind: Vec<Kind>,
    /// Persistent identity (walls `0..n_wall`, fluid after).
    pub id: Vec<u32>,
    /// Turbulent kinetic energy k (m²/s²), transported by the k and k-ε models.
    pub k: Vec<TurbReal>,
    /// Dissipation rate ε (m²/s³), transported by the k-ε model.
    pub eps: Vec<TurbReal>,
    // ---- derived each evaluation (not part of the restart state) ----
    // (No pressure array: p is a function of ρ, computed where it is read:
    // `Simulation::pressure`, and `p/ρ²` once per evaluation for the momentum pass.)
    /// Density rate dρ/dt (kg/m³/s), eq. 20.
    pub drho: Vec<Real>,
    /// Acceleration du/dt (m/s²), eq. 21.
    pub acc: [Vec<Real>; D],
    /// Eddy viscosity ν_T (m²/s), stored in single precision (`TurbReal`).
    pub nu_t: Vec<TurbReal>,
    /// Strain rate S = sqrt(2 s_ij s_ij) (1/s), eq. 26.
    pub strain: Vec<TurbReal>,
    /// dk/dt (m²/s³), eq. 28.
    pub dk: Vec<TurbReal>,
    /// dε/dt (m²/s⁴), k-ε only: emptied by `Simulation::new` for the other closures.
    pub deps: Vec<TurbReal>,
    /// Cell index of each particle at the last rebuild (see `neighbours`).
    pub cell: Vec<u32>,
    /// Velocity at step n−1 (m/s), kept by the `verlet` integrator only (empty otherwise).
    pub vel_prev: [Vec<Real>; D],
    /// Density at step n−1 (kg/m³), kept by the `verlet` integrator only (empty otherwise).
    pub rho_prev: Vec<Real>,
}

impl<const D: usize> Default for Particles<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize> Particles<D> {
    /// An empty set.
    pub fn new() -> Self {
        Particles {
            pos: std::array::from_fn(|_| Vec::new()),
            vel: std::array::from_fn(|_| Vec::new()),
            rho: Vec::new(),
            mass: Vec::new(),
            kind: Vec::new(),
            id: Vec::new(),
            k: Vec::new(),
            eps: Vec::new(),
            drho: Vec::new(),
            acc: std::array::from_fn(|_| Vec::new()),
            nu_t: Vec::new(),
            strain: Vec::new(),
            dk: Vec::new(),
            deps: Vec::new(),
            cell: Vec::new(),
            vel_prev: std::array::from_fn(|_| Vec::new()),
            rho_prev: Vec::new(),
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.rho.len()
    }

    /// True if there are no particles.
    pub fn is_empty(&self) -> bool {
        self.rho.is_empty()
    }

    /// Appends a particle at rest-state values; derived fields are zeroed.
    pub fn push(&mut self, pos: [f64; D], vel: [Real; D], rho: Real, mass: Real, kind: Kind, id: u32) {
        for d in 0..D {
            self.pos[d].push(pos[d]);
            self.vel[d].push(vel[d]);
            self.acc[d].push(0.0);
        }
        self.rho.push(rho);
        self.mass.push(mass);
        self.kind.push(kind);
        self.id.push(id);
        self.k.push(0.0);
        self.eps.push(0.0);
        self.drho.push(0.0);
        self.nu_t.push(0.0);
        self.strain.push(0.0);
        self.dk.push(0.0);
        self.deps.push(0.0);
        self.cell.push(0);
    }

    /// Position of particle `i`.
    #[inline(always)]
    pub fn position(&self, i: usize) -> [f64; D] {
        std::array::from_fn(|d| self.pos[d][i])
    }

    /// Velocity of particle `i`.
    #[inline(always)]
    pub fn velocity(&self, i: usize) -> [Real; D] {
        std::array::from_fn(|d| self.vel[d][i])
    }

    /// Reorders the persistent fields so that new index `i` holds old index `perm[i]`. The
    /// cell keys are not permuted: the caller rewrites them from the sorted cell list
    /// ([`crate::neighbours::CellGrid::rebuild`]). Derived fields are left as they are (they
    /// are recomputed before use), except `drho`, which is left with unspecified values.
    ///
    /// No scratch buffer of its own: the memory of `drho` (a rate, recomputed by every
    /// continuity pass before it is read) serves every field. The narrower ones (`id`,
    /// `kind`) are gathered into it and copied back, then each `f64` array is gathered into
    /// it and the two swapped (no copy); the array last swapped out becomes `drho`.
    pub fn permute(&mut self, perm: &[u32]) {
        debug_assert_eq!(perm.len(), self.len());
        let mut buf = std::mem::take(&mut self.drho);
        // The narrower arrays first: `gather_copy` leaves `buf` empty, the swaps refill it.
        gather_copy(&mut self.id, perm, &mut buf);
        gather_copy(&mut self.kind, perm, &mut buf);
        gather_copy(&mut self.k, perm, &mut buf);
        gather_copy(&mut self.eps, perm, &mut buf);
        // `Real` fields go through the `f64` swap: if `Real` becomes `f32`, give them
        // `gather_copy` (this stops compiling first).
        for d in 0..D {
            gather_swap(&mut self.pos[d], perm, &mut buf);
            gather_swap(&mut self.vel[d], perm, &mut buf);
            if !self.vel_prev[d].is_empty() {
                gather_swap(&mut self.vel_prev[d], perm, &mut buf);
            }
        }
        if !self.rho_prev.is_empty() {
            gather_swap(&mut self.rho_prev, perm, &mut buf);
        }
        gather_swap(&mut self.rho, perm, &mut buf);
        gather_swap(&mut self.mass, perm, &mut buf);
        debug_assert_eq!(buf.len(), perm.len());
        self.drho = buf;
    }

    /// Applies `perm` to the closures' output fields ν_T and S as well (between steps, so that
    /// the probes and frames of a step whose list was rebuilt after the integration read them
    /// in the new order; [`Particles::permute`] leaves them, the next evaluation rewrites them).
    pub fn permute_outputs(&mut self, perm: &[u32]) {
        let mut buf = std::mem::take(&mut self.drho);
        gather_copy(&mut self.nu_t, perm, &mut buf);
        gather_copy(&mut self.strain, perm, &mut buf);
        buf.resize(self.len(), 0.0);
        self.drho = buf;
    }

    /// Releases the spare capacity of every array (after setup: `push` grows them by
    /// doubling, and the time loop never grows them again).
    pub fn shrink_to_fit(&mut self) {
        for d in 0..D {
            self.pos[d].shrink_to_fit();
            self.vel[d].shrink_to_fit();
            self.acc[d].shrink_to_fit();
        }
        for v in [&mut self.rho, &mut self.mass, &mut self.drho] {
            v.shrink_to_fit();
        }
        for v in [
            &mut self.k,
            &mut self.eps,
            &mut self.strain,
            &mut self.nu_t,
            &mut self.dk,
            &mut self.deps,
        ] {
            v.shrink_to_fit();
        }
        self.kind.shrink_to_fit();
        self.id.shrink_to_fit();
        self.cell.shrink_to_fit();
    }

    /// Bytes of heap memory held by the particle arrays (from the `Vec` capacities).
    pub fn heap_bytes(&self) -> usize {
        self.heap_parts().iter().map(|(_, b)| b).sum()
    }

    /// [`Particles::heap_bytes`] field by field: (name, bytes).
    pub fn heap_parts(&self) -> Vec<(&'static str, usize)> {
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        fn bd<T, const D: usize>(v: &[Vec<T>; D]) -> usize {
            v.iter().map(b).sum()
        }
        vec![
            ("particles: x", bd(&self.pos)),
            ("particles: u", bd(&self.vel)),
            ("particles: du/dt", bd(&self.acc)),
            ("particles: ρ", b(&self.rho)),
            ("particles: dρ/dt", b(&self.drho)),
            ("particles: m", b(&self.mass)),
            ("particles: kind, id, cell", b(&self.kind) + b(&self.id) + b(&self.cell)),
            ("particles: k", b(&self.k)),
            ("particles: ε", b(&self.eps)),
            ("particles: ν_T", b(&self.nu_t)),
            ("particles: S", b(&self.strain)),
            ("particles: dk/dt", b(&self.dk)),
            ("particles: dε/dt", b(&self.deps)),
            ("verlet: u, ρ at n−1", bd(&self.vel_prev) + b(&self.rho_prev)),
        ]
    }

    /// Number of particles of each kind: (fluid, edge, dummy).
    pub fn count_kinds(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for k in &self.kind {
            match k {
                Kind::Fluid => c.0 += 1,
                Kind::Edge => c.1 += 1,
                Kind::Dummy => c.2 += 1,
            }
        }
        c
    }

    /// Removes the particles for which `remove[i]` is true (used for outflow), keeping order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn filt<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut j = 0;
            for i in 0..v.len() {
                if keep[i] {
                    v[j] = v[i];
                    j += 1;
                }
            }
            v.truncate(j);
        }
        for d in 0..D {
            filt(&mut self.pos[d], keep);
            filt(&mut self.vel[d], keep);
            filt(&mut self.acc[d], keep);
            filt(&mut self.vel_prev[d], keep);
        }
        filt(&mut self.rho_prev, keep);
        filt(&mut self.rho, keep);
        filt(&mut self.mass, keep);
        filt(&mut self.kind, keep);
        filt(&mut self.id, keep);
        filt(&mut self.k, keep);
        filt(&mut self.eps, keep);
        filt(&mut self.drho, keep);
        filt(&mut self.nu_t, keep);
        filt(&mut self.strain, keep);
        filt(&mut self.dk, keep);
        filt(&mut self.deps, keep);
        filt(&mut self.cell, keep);
    }
}

/// `v[i] = v[perm[i]]` for an `f64` array: gathered into `scratch`, then the two swapped.
fn gather_swap(v: &mut Vec<f64>, perm: &[u32], scratch: &mut Vec<f64>) {
    use rayon::prelude::*;
    scratch.clear();
    scratch.reserve(v.len());
    let src = &*v;
    scratch.par_extend(perm.par_iter().map(|&p| src[p as usize]));
    std::mem::swap(v, scratch);
}

/// `v[i] = v[perm[i]]` for an array of a type at most as large and as aligned as `f64`:
/// gathered into the memory of `scratch`, then copied back.
fn gather_copy<T: Copy + Send + Sync>(v: &mut [T], perm: &[u32], scratch: &mut Vec<f64>) {
    use rayon::prelude::*;
    use std::mem::{align_of, size_of, MaybeUninit};
    const { assert!(size_of::<T>() <= size_of::<f64>() && align_of::<T>() <= align_of::<f64>()) };
    let n = v.len();
    scratch.clear();
    scratch.reserve(n);
    // SAFETY: the allocation holds at least `n` `f64`, so `n` `T` (no larger, no more
    // aligned); `MaybeUninit` needs no initialisation; the slice ends before `scratch` is
    // touched again.
    let out: &mut [MaybeUninit<T>] = unsafe { std::slice::from_raw_parts_mut(scratch.as_mut_ptr().cast(), n) };
    let src = &*v;
    out.par_iter_mut()
        .zip(perm.par_iter())
        .with_min_len(4096)
        .for_each(|(o, &p)| {
            o.write(src[p as usize]);
        });
    // SAFETY: every one of the `n` slots was written just above.
    let done: &[T] = unsafe { std::slice::from_raw_parts(out.as_ptr().cast(), n) };
    v.copy_from_slice(done);
}

/// Per-wall-particle data that does not move with the reorder: indexed by particle `id`
/// (walls have ids `0..n_wall`).
#[derive(Clone, Debug, Default)]
pub struct WallTable<const D: usize> {
    /// Initial position (m): moving walls are placed at `anchor + displacement(t)`.
    pub anchor: Vec<[f64; D]>,
    /// Unit normal of the wall at this particle, pointing into the fluid.
    pub normal: Vec<[f64; D]>,
    /// Index of the `[[wall]]` this particle belongs to.
    pub wall: Vec<u16>,
    /// Distance (m) behind the wall line: `dx/2` for edge particles, `(j + ½)·dx` for dummy layer `j`.
    pub depth: Vec<f64>,
}

impl<const D: usize> WallTable<D> {
    /// Number of wall particles.
    pub fn len(&self) -> usize {
        self.anchor.len()
    }
    /// True if there are no wall particles.
    pub fn is_empty(&self) -> bool {
        self.anchor.is_empty()
    }
    /// Bytes of heap memory held by the table.
    pub fn heap_bytes(&self) -> usize {
        self.anchor.capacity() * std::mem::size_of::<[f64; D]>()
            + self.normal.capacity() * std::mem::size_of::<[f64; D]>()
            + self.wall.capacity() * 2
            + self.depth.capacity() * 8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_keeps_identity_with_fields() {
        let mut p = Particles::<2>::new();
        for i in 0..10u32 {
            p.push(
                [i as f64, 2.0 * i as f64],
                [0.5 * i as f64, 0.0],
                1000.0 + i as f64,
                1.0,
                Kind::Fluid,
                i,
            );
        }
        let perm: Vec<u32> = (0..10).rev().collect();
        p.permute(&perm);
        assert_eq!(p.drho.len(), 10);
        for i in 0..10 {
            let id = p.id[i] as f64;
            assert_eq!(p.pos[0][i], id);
            assert_eq!(p.pos[1][i], 2.0 * id);
            assert_eq!(p.vel[0][i], 0.5 * id);
            assert_eq!(p.rho[i], 1000.0 + id);
        }
        assert_eq!(p.id[0], 9);
    }

    /// `permute_outputs` moves ν_T and S with the same permutation as `permute` (the list
    /// rebuilt after a step), and leaves `drho` its length.
    #[test]
    fn permute_outputs_follows_the_persistent_fields() {
        let mut p = Particles::<2>::new();
        for i in 0..10u32 {
            p.push([i as f64, 0.0], [0.0, 0.0], 1000.0, 1.0, Kind::Fluid, i);
        }
        p.nu_t = (0..10).map(|i| 1e-6 * i as TurbReal).collect();
        p.strain = (0..10).map(|i| 3.0 * i as TurbReal).collect();
        let perm: Vec<u32> = vec![3, 7, 0, 9, 1, 8, 2, 6, 4, 5];
        p.permute(&perm);
        p.permute_outputs(&perm);
        assert_eq!(p.drho.len(), 10);
        for i in 0..10 {
            let id = p.id[i] as TurbReal;
            assert_eq!(p.id[i], perm[i]);
            assert_eq!(p.nu_t[i], 1e-6 * id);
            assert_eq!(p.strain[i], 3.0 * id);
        }
    }
}

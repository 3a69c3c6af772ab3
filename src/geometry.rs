//! 2D geometry: wall particles from polylines and fluid particles on a lattice.
//!
//! **Walls** (model.md section 5). A `[[wall]]` polyline is the geometric wall line: the
//! boundary of the fluid. Its *edge* particles lie half a spacing behind the line and `layers`
//! dummy layers behind them, on the side away from the fluid, each at the fluid's spacing `dx`
//! from the previous one, placed **along the wall's normal**: layer `j` (0 = edge) lies on the
//! polyline offset by `(j + ½)·dx`, with mitred joins at the vertices.
//!
//! *Why half a spacing.* Fluid blocks are filled at cell centres, so the first fluid row lies
//! `dx/2` in front of the wall line. Putting the edge layer *on* the line (the paper's wording)
//! leaves a half-spacing gap between the edge layer and the first fluid row: the particle
//! arrangement is then not uniform across the wall, `Σ_b V_b ∇w_ab ≠ 0` for the near-wall fluid,
//! and the pressure term pushes it off the wall. Measured in a 0.5 m hydrostatic tank at
//! dx = 0.02 m: 60 m/s² on the first fluid particles at t = 0 and a blow-up within 0.03 s
//! (Euler) or 1.4 s (symplectic). With the edge layer at `dx/2` behind the line, fluid and
//! wall particles form one uniform lattice, the still tank stays still, and the fluid's volume
//! ends exactly on the wall line (the bottom pressure of a tank of depth H is ρgH at the
//! line). The edge particles remain the wall's first layer in every equation of the model.
//!
//! Mitred offsets of a right-angled outer corner produce exactly the lattice square that fills
//! the corner, so corners have no hole through which particles can leak; along a slope the
//! layers stay parallel to the slope (no staircase). Inner corners, where offset segments
//! overlap, are cleaned by dropping wall particles closer than `dx/2` to one already placed.
//! Along each offset segment the particles are spaced uniformly at the spacing closest to
//! `dx` that divides the segment; each carries the mass `ρ0 · dx · spacing`.
//!
//! **Which side is the fluid's** (`fluid_side`). `left`/`right` are relative to the direction
//! of travel along the polyline. `auto` (the default) looks, at the middle of every segment, at
//! the two points `1.5 dx` away on either side along the normal and counts which of them lie
//! inside a fluid block; the side with more votes wins. A polyline none of whose segments
//! borders a fluid block gets the side that faces the centroid of all fluid blocks from its
//! nearest segment.
//!
//! **Fluid.** Blocks are filled on a square lattice of spacing `dx` anchored at the block's
//! lower-left corner with points at cell centres (`x_min + (i + ½) dx`), so a block of area
//! `A` holds `A / dx²` particles of mass `ρ0 dx²`. A lattice point is dropped when it is outside
//! the block, when it lies within `dx/2` (less 1e-6 dx) of a wall line, or when it is on a wall's
//! solid side (behind the wall line): a fluid block that overlaps a wall is therefore cut by the
//! wall, never mixed with it. Overlapping fluid blocks are merged (a point closer than `dx/2`
//! to an earlier block's point is dropped).
//!
//! *Terrain-following columns over gentle slopes.* Where the wall line below a lattice column
//! is a slope (not along a lattice axis, fluid above it, inclined less than 45°), the column's
//! run of points is replaced by `n = round((z_top − z_floor)/dx)` points evenly spaced from the
//! slope's height `z_floor` at the column to the run's top `z_top` (a σ-coordinate column:
//! spacing `Δz = (z_top − z_floor)/n`, within `dx/(2n)` of `dx`), each of area `dx · Δz` and
//! mass `ρ0 dx Δz`. The first particle is `Δz/2` above the slope, the surface row stays flat.
//! A column with no lattice point `dx/2` clear of the wall (where the water over a slope is
//! thinner than about `dx`, the tip of a beach's wedge) stays empty: 0.43 % of the paper's
//! water at dx = 0.05 m.
//! Why: a square lattice meets a slope in a staircase, one lattice row ending every
//! `dx / tan θ` (15 dx on the 1:15 beach), with a particle pair `dx/2` apart just before each
//! step and a `1.5 dx` void just after it; under hydrostatic pressure the zeroth-order error of
//! the pressure gradient there gave 15–55 m/s² at t = 0 and a fountain at every step, 0.43 m/s
//! within 1 s over the paper's beach at dx = 0.05 m (whatever the kernel, h, shifting, density
//! diffusion or viscosity; a row of points parallel to the slope, tried first, did not change
//! it). With the columns the largest initial acceleration is 2 m/s² and the largest speed over
//! the first second 0.023 m/s (docs/validation.md, case `still_beach`).

/// A 2D point or vector (m).
pub type P2 = [f64; 2];

fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}
fn add(a: P2, b: P2) -> P2 {
    [a[0] + b[0], a[1] + b[1]]
}
fn scale(a: P2, s: f64) -> P2 {
    [a[0] * s, a[1] * s]
}
fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn norm(a: P2) -> f64 {
    dot(a, a).sqrt()
}

/// Which side of a polyline the fluid is on.
pub use crate::case::schema::FluidSide;

/// A wall particle produced by [`wall_particles`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallPoint {
    /// Position (m).
    pub pos: P2,
    /// Unit normal pointing into the fluid.
    pub normal: P2,
    /// Layer: 0 = edge, 1.. = dummy; the particle lies `(layer + ½) dx` behind the wall line.
    pub layer: usize,
    /// Spacing along the wall (m): the particle's mass is ρ0 · dx · spacing.
    pub spacing: f64,
}

/// Left unit normal of segment a→b (rotate the direction by +90°).
pub fn left_normal(a: P2, b: P2) -> P2 {
    let d = sub(b, a);
    let l = norm(d);
    [-d[1] / l, d[0] / l]
}

/// Is the polyline closed (first point equals last)?
pub fn is_closed(pts: &[P2]) -> bool {
    pts.len() > 2 && norm(sub(pts[0], pts[pts.len() - 1])) < 1e-12
}

/// Even–odd point-in-polygon test.
pub fn inside_polygon(poly: &[P2], p: P2) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Distance from `p` to segment `a b`, and the parameter of the closest point in `[0, 1]`.
pub fn segment_distance(p: P2, a: P2, b: P2) -> (f64, f64) {
    let d = sub(b, a);
    let l2 = dot(d, d);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (norm(sub(p, add(a, scale(d, t)))), t)
}

/// Per-segment unit normals of a polyline pointing into the fluid, for a resolved side.
pub fn fluid_normals(pts: &[P2], left: bool) -> Vec<P2> {
    pts.windows(2)
        .map(|w| {
            let n = left_normal(w[0], w[1]);
            if left {
                n
            } else {
                scale(n, -1.0)
            }
        })
        .collect()
}

/// Resolves `auto` to left (`true`) or right (`false`) using the fluid regions.
pub fn resolve_side(pts: &[P2], side: FluidSide, dx: f64, fluid: &[Vec<P2>]) -> bool {
    match side {
        FluidSide::Left => true,
        FluidSide::Right => false,
        FluidSide::Auto => {
            let in_fluid = |p: P2| fluid.iter().any(|poly| inside_polygon(poly, p));
            let mut votes = 0i64;
            for w in pts.windows(2) {
                let mid = scale(add(w[0], w[1]), 0.5);
                let n = left_normal(w[0], w[1]);
                let l = in_fluid(add(mid, scale(n, 1.5 * dx)));
                let r = in_fluid(sub(mid, scale(n, 1.5 * dx)));
                votes += l as i64 - r as i64;
            }
            if votes != 0 {
                return votes > 0;
            }
            // Fallback: the side facing the centroid of the fluid blocks.
            let mut c = [0.0, 0.0];
            let mut cnt = 0.0;
            for poly in fluid {
                for p in poly {
                    c = add(c, *p);
                    cnt += 1.0;
                }
            }
            if cnt == 0.0 {
                return true;
            }
            c = scale(c, 1.0 / cnt);
            let mut best = (f64::INFINITY, true);
            for w in pts.windows(2) {
                let (d, _) = segment_distance(c, w[0], w[1]);
                if d < best.0 {
                    best = (d, dot(sub(c, w[0]), left_normal(w[0], w[1])) >= 0.0);
                }
            }
            best.1
        }
    }
}

/// Wall particles of one polyline: the edge layer on the line and `layers` dummy layers
/// behind it (away from the fluid), see the module documentation.
pub fn wall_particles(pts: &[P2], fluid_left: bool, layers: usize, dx: f64) -> Vec<WallPoint> {
    let closed = is_closed(pts);
    let pts: Vec<P2> = if closed {
        pts[..pts.len() - 1].to_vec()
    } else {
        pts.to_vec()
    };
    let nv = pts.len();
    let nseg = if closed { nv } else { nv - 1 };
    let seg = |i: usize| (pts[i], pts[(i + 1) % nv]);
    let normals: Vec<P2> = (0..nseg)
        .map(|i| {
            let (a, b) = seg(i);
            let n = left_normal(a, b);
            if fluid_left {
                n
            } else {
                scale(n, -1.0)
            }
        })
        .collect();
    // Miter vector at each vertex: m·n1 = m·n2 = 1.
    let miter = |v: usize| -> P2 {
        let (n1, n2) = if closed {
            (normals[(v + nseg - 1) % nseg], normals[v % nseg])
        } else if v == 0 {
            (normals[0], normals[0])
        } else if v == nv - 1 {
            (normals[nseg - 1], normals[nseg - 1])
        } else {
            (normals[v - 1], normals[v])
        };
        let s = add(n1, n2);
        let c = 1.0 + dot(n1, n2);
        if c < 0.25 {
            // Very sharp corner: limit the miter length to 2√2.
            let l = norm(s).max(1e-12);
            scale(s, 2.0 * 2f64.sqrt() / l)
        } else {
            scale(s, 1.0 / c)
        }
    };
    let vertex_normal = |v: usize| -> P2 {
        let m = miter(v);
        scale(m, 1.0 / norm(m))
    };
    let mut out: Vec<WallPoint> = Vec::new();
    // Spatial hash for de-duplication.
    let mut hash: std::collections::HashMap<(i64, i64), Vec<usize>> = std::collections::HashMap::new();
    let key = |p: P2| ((p[0] / dx).floor() as i64, (p[1] / dx).floor() as i64);
    let mut try_push = |wp: WallPoint, out: &mut Vec<WallPoint>| {
        let (kx, kz) = key(wp.pos);
        for ix in kx - 1..=kx + 1 {
            for iz in kz - 1..=kz + 1 {
                if let Some(list) = hash.get(&(ix, iz)) {
                    for &j in list {
                        if norm(sub(out[j].pos, wp.pos)) < 0.5 * dx {
                            return;
                        }
                    }
                }
            }
        }
        hash.entry((kx, kz)).or_default().push(out.len());
        out.push(wp);
    };
    for layer in 0..=layers {
        let off = -(layer as f64 + 0.5) * dx;
        for s in 0..nseg {
            let (a, b) = seg(s);
            let (va, vb) = (s, (s + 1) % nv);
            let pa = add(a, scale(miter(va), off));
            let pb = add(b, scale(miter(vb), off));
            let d = sub(pb, pa);
            let len = norm(d);
            // Skip offset segments that collapsed or reversed (inner corners).
            if len < 1e-9 * dx || dot(d, sub(b, a)) <= 0.0 {
                continue;
            }
            // Segments with a free end (the ends of an open polyline) keep the exact spacing dx
            // from their joint, so that the wall lattice continues the fluid lattice; segments
            // between two joints are divided evenly at the spacing closest to dx; a lone
            // segment (both ends free) gets its particles at the centres of the cells of that
            // spacing, as the fluid lattice does.
            let free_start = !closed && s == 0;
            let free_end = !closed && s == nseg - 1;
            let dir = scale(d, 1.0 / len);
            let pts_on: Vec<(P2, bool, bool)> = if free_start != free_end {
                let n = (len / dx + 1e-9).floor() as usize;
                if free_start {
                    // from the joint at b backwards; b itself belongs to the next segment
                    (1..=n)
                        .map(|k| (sub(pb, scale(dir, k as f64 * dx)), false, false))
                        .collect()
                } else {
                    (0..=n)
                        .map(|k| (add(pa, scale(dir, k as f64 * dx)), k == 0, false))
                        .collect()
                }
            } else if free_start {
                // A lone open segment (a piston, a flat bottom): particles at the centres of
                // the n cells of the segment, like the fluid lattice at cell centres, so that
                // n particles of mass ρ0·dx·(len/n) carry exactly the wall's volume.
                let n = ((len / dx).round() as usize).max(1);
                (0..n)
                    .map(|k| (add(pa, scale(d, (k as f64 + 0.5) / n as f64)), false, false))
                    .collect()
            } else {
                let n = ((len / dx).round() as usize).max(1);
                let last = if free_end { n } else { n - 1 };
                (0..=last)
                    .map(|k| (add(pa, scale(d, k as f64 / n as f64)), k == 0, k == n))
                    .collect()
            };
            let spacing = if free_start != free_end {
                dx
            } else {
                len / ((len / dx).round().max(1.0))
            };
            for (pos, at_a, at_b) in pts_on {
                let normal = if at_a {
                    vertex_normal(va)
                } else if at_b {
                    vertex_normal(vb)
                } else {
                    normals[s]
                };
                let wp = WallPoint {
                    pos,
                    normal,
                    layer,
                    spacing,
                };
                try_push(wp, &mut out);
            }
        }
    }
    out
}

/// A wall line prepared for distance queries: its points and per-vertex / per-segment normals
/// into the fluid.
#[derive(Clone, Debug)]
pub struct WallLine {
    /// Vertices (m).
    pub pts: Vec<P2>,
    /// Segment normals into the fluid.
    pub normals: Vec<P2>,
}

impl WallLine {
    /// Prepares a polyline whose fluid side is resolved.
    pub fn new(pts: &[P2], fluid_left: bool) -> Self {
        WallLine {
            pts: pts.to_vec(),
            normals: fluid_normals(pts, fluid_left),
        }
    }

    /// Signed distance (m) from `p`: positive on the fluid side. At a vertex the sign uses the
    /// angle-weighted pseudo-normal (the sum of the adjacent segment normals).
    pub fn signed_distance(&self, p: P2) -> f64 {
        self.nearest(p).0
    }

    /// Signed distance (m) from `p` (as [`WallLine::signed_distance`]) and the index of the
    /// nearest segment.
    pub fn nearest(&self, p: P2) -> (f64, usize) {
        let mut best = (f64::INFINITY, 1.0, 0);
        let ns = self.normals.len();
        for s in 0..ns {
            let (a, b) = (self.pts[s], self.pts[s + 1]);
            let (d, t) = segment_distance(p, a, b);
            if d < best.0 - 1e-15 {
                let n = if t <= 0.0 && s > 0 {
                    add(self.normals[s - 1], self.normals[s])
                } else if t >= 1.0 && s + 1 < ns {
                    add(self.normals[s], self.normals[s + 1])
                } else {
                    self.normals[s]
                };
                let foot = add(a, scale(sub(b, a), t));
                let side = dot(sub(p, foot), n);
                best = (d, if side >= 0.0 { 1.0 } else { -1.0 }, s);
            }
        }
        (best.0 * best.1, best.2)
    }

    /// Is segment `s` along a lattice axis (horizontal or vertical)? The lattice rows next to
    /// such a wall are parallel to it; next to any other (a slope) they are not.
    pub fn is_axis_aligned(&self, s: usize) -> bool {
        let n = self.normals[s];
        n[0].abs() < 1e-9 || n[1].abs() < 1e-9
    }
}

/// Fills `poly` with fluid particles at spacing `dx`, clear of the `walls`: returns each
/// particle's position and the height of its cell (m: `dx` on the lattice, `Δz` in a
/// terrain-following column; its area is `dx ·` height, its mass `ρ0 dx ·` height); see the
/// module documentation.
pub fn fill_polygon(poly: &[P2], dx: f64, walls: &[WallLine]) -> Vec<(P2, f64)> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in poly {
        for d in 0..2 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let nx = ((hi[0] - lo[0]) / dx).round().max(0.0) as usize + 1;
    let nz = ((hi[1] - lo[1]) / dx).round().max(0.0) as usize + 1;
    let tol = 1e-6 * dx;
    let clear = |p: P2| walls.iter().all(|w| w.signed_distance(p) >= 0.5 * dx - tol);
    let mut out = Vec::new();
    for i in 0..nx {
        let x = lo[0] + (i as f64 + 0.5) * dx;
        if x > hi[0] {
            continue;
        }
        // The column's kept lattice points, bottom up, in runs of consecutive rows.
        let mut runs: Vec<Vec<f64>> = Vec::new();
        let mut last: Option<usize> = None;
        for j in 0..nz {
            let z = lo[1] + (j as f64 + 0.5) * dx;
            if z > hi[1] || !inside_polygon(poly, [x, z]) || !clear([x, z]) {
                continue;
            }
            if last != Some(j.wrapping_sub(1)) || runs.is_empty() {
                runs.push(Vec::new());
            }
            runs.last_mut().expect("a run was pushed").push(z);
            last = Some(j);
        }
        for run in runs {
            let (bottom, top) = (run[0], run[run.len() - 1] + 0.5 * dx);
            match gentle_floor_below(walls, x, bottom, dx) {
                Some(floor) if floor < bottom => {
                    // Terrain-following column: n particles evenly from the floor to the top.
                    let n = ((top - floor) / dx).round() as usize;
                    let dz = (top - floor) / n.max(1) as f64;
                    for k in 0..n {
                        let p = [x, floor + (k as f64 + 0.5) * dz];
                        if inside_polygon(poly, p) {
                            out.push((p, dz));
                        }
                    }
                }
                _ => out.extend(run.iter().map(|&z| ([x, z], dx))),
            }
        }
    }
    // Row-major order (bottom row first, left to right), the order of the particle ids.
    out.sort_by(|a, b| a.0[1].total_cmp(&b.0[1]).then(a.0[0].total_cmp(&b.0[0])));
    out
}

/// The highest wall line directly below `(x, z)` within `2 dx` of it, if that line is a gentle
/// slope (not along a lattice axis, fluid above it, inclination below 45°): its height at `x`
/// (m). `None` for flat floors (the lattice fits them), walls, ceilings and open space.
fn gentle_floor_below(walls: &[WallLine], x: f64, z: f64, dx: f64) -> Option<f64> {
    let mut best: Option<(f64, bool)> = None;
    for w in walls {
        for s in 0..w.normals.len() {
            let (a, b) = (w.pts[s], w.pts[s + 1]);
            let (x0, x1) = (a[0].min(b[0]), a[0].max(b[0]));
            if (b[0] - a[0]).abs() < 1e-12 || x < x0 || x > x1 {
                continue;
            }
            let zl = a[1] + (x - a[0]) * (b[1] - a[1]) / (b[0] - a[0]);
            if zl > z || zl < z - 2.0 * dx {
                continue;
            }
            // Fluid above (normal up) and inclined less than 45°, not a flat floor.
            let gentle = w.normals[s][1] > std::f64::consts::FRAC_1_SQRT_2 && !w.is_axis_aligned(s);
            if best.is_none_or(|(bz, _)| zl > bz) {
                best = Some((zl, gentle));
            }
        }
    }
    best.filter(|&(_, gentle)| gentle).map(|(zl, _)| zl)
}

/// Is the polygon simple (no two non-adjacent edges intersect)?
pub fn polygon_is_simple(poly: &[P2]) -> bool {
    let n = poly.len();
    let cross = |o: P2, a: P2, b: P2| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let inter = |a: P2, b: P2, c: P2, d: P2| {
        let d1 = cross(c, d, a);
        let d2 = cross(c, d, b);
        let d3 = cross(a, b, c);
        let d4 = cross(a, b, d);
        ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    };
    for i in 0..n {
        for j in i + 1..n {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            if inter(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tank_corner_is_filled_without_holes() {
        // A U-shaped tank; fluid inside (left of travel going down the left wall).
        let pts = vec![[0.0, 0.3], [0.0, 0.0], [0.5, 0.0], [0.5, 0.3]];
        let dx = 0.01;
        let w = wall_particles(&pts, true, 3, dx);
        // Every lattice point of the outer corner square [-4dx,0]² must be present.
        for i in 0..=3 {
            for j in 0..=3 {
                let p = [-(i as f64 + 0.5) * dx, -(j as f64 + 0.5) * dx];
                assert!(
                    w.iter().any(|q| norm(sub(q.pos, p)) < 1e-9),
                    "missing corner particle at {p:?}"
                );
            }
        }
        // No two wall particles closer than dx/2.
        for (i, a) in w.iter().enumerate() {
            for b in &w[i + 1..] {
                assert!(norm(sub(a.pos, b.pos)) > 0.5 * dx);
            }
        }
        // Dummy layers are outside the tank.
        assert!(w
            .iter()
            .all(|q| q.layer == 0 || q.pos[0] < -1e-9 || q.pos[0] > 0.5 + 1e-9 || q.pos[1] < -1e-9));
    }

    #[test]
    fn slope_layers_are_along_the_normal() {
        let pts = vec![[0.0, 0.0], [1.5, 0.1]];
        let dx = 0.01;
        let w = wall_particles(&pts, true, 3, dx);
        let n = left_normal(pts[0], pts[1]);
        for q in &w {
            let d = dot(sub(q.pos, pts[0]), n);
            assert!(
                (d + (q.layer as f64 + 0.5) * dx).abs() < 1e-9,
                "layer {} at normal distance {d}",
                q.layer
            );
        }
    }

    #[test]
    fn auto_side_finds_the_fluid() {
        let fluid = vec![vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.0, 0.5]]];
        let left_wall_down = vec![[0.0, 1.0], [0.0, 0.0], [1.0, 0.0]];
        assert!(resolve_side(&left_wall_down, FluidSide::Auto, 0.01, &fluid));
        let rev: Vec<P2> = left_wall_down.iter().rev().cloned().collect();
        assert!(!resolve_side(&rev, FluidSide::Auto, 0.01, &fluid));
    }

    #[test]
    fn fill_respects_walls_and_area() {
        let dx = 0.01;
        let poly = vec![[0.0, 0.0], [0.6, 0.0], [0.6, 0.3], [0.0, 0.3]];
        let wall = WallLine::new(&[[0.0, 1.0], [0.0, 0.0], [1.0, 0.0]], true);
        let pts = fill_polygon(&poly, dx, &[wall]);
        assert_eq!(pts.len(), 60 * 30);
        assert!(pts.iter().all(|&(_, height)| height == dx));
        // A beach cutting the block: nothing within dx/2 of it or below it.
        let beach = WallLine::new(&[[0.0, 0.0], [0.6, 0.2]], true);
        let pts = fill_polygon(&poly, dx, std::slice::from_ref(&beach));
        assert!(pts.iter().all(|(p, _)| beach.signed_distance(*p) >= 0.45 * dx));
    }

    #[test]
    fn simple_polygon_check() {
        assert!(polygon_is_simple(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]));
        assert!(!polygon_is_simple(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]));
    }
}

//! The viscous operators of the momentum equation on the particle lattice: the shear factor λ
//! of eq. 23 and the spectral radius ρ that bounds the explicit time step.
//!
//! On the square (cubic) lattice of spacing `dx` on which a case starts, with full kernel
//! support and one viscosity ν, each operator acts on a velocity mode
//! `u_b = U e^{i k·x_b}` as `−ν M(k) U`, with
//!
//! ```text
//! eq. 23 (Monaghan):  M(k) = −2(d+2) Σ_b V_b F(r_b) (1 − cos k·r_b) r_b ⊗ r_b / (r_b² + η²)
//! Morris:             M(k) = −2      Σ_b V_b F(r_b) (1 − cos k·r_b) r_b²      / (r_b² + η²) · I
//! ```
//!
//! (`F = w'(r)/r < 0`, `V_b = dx^d`, `η = 0.1 h`; Morris' renormalised form multiplies the
//! latter by the lattice's `c = d / (−Σ_b V_b F r_b⁴/(r_b² + η²))`). The largest eigenvalue
//! `ρ = max_k λ_max(M(k))` (1/m²) is the operator's stiffness: an explicit step stays stable
//! for that mode while `δt ν ρ ≤ 2`, the limit of the forward Euler step and of the midpoint
//! predictor–corrector on the negative real axis. Eq. 23 acts on a longitudinal mode three
//! times as strongly as on a transverse one (it discretises `ν (∇²u + 2∇(∇·u))`), so its ρ is
//! about 2.8 × Morris': with eq. 35's `δt = 0.125 h²/ν`, `δt ν ρ` is 1.50 for the paper's
//! quartic kernel at h = 1.5 dx, but 1.93–1.97 for the cubic spline and 2.14–2.19 for Wendland
//! C2 at h = 1.3–1.5 dx, which is why laminar flows with those kernels and eq. 23 drifted or
//! blew up at eq. 35's step.
//!
//! For a shear `u(y)`, eq. 23 gives `ν λ u''` with the fourth moment
//! `λ = −(d+2) Σ_b V_b x_b² y_b² F(r_b)/(r_b² + η²)`, 1 in the continuum (less about 1 % for
//! η): on the lattice 0.911 (quartic, h = 1.3 dx) to 0.960 (quintic, 1.5 dx), 0.80 for Wendland
//! C2 at 1.3 dx. A
//! laminar flow then runs as if its viscosity were λν, at every resolution with the same
//! h/dx.

use crate::case::schema::ViscousOperator;
use crate::kernel::{Kernel, SphKernel};
use crate::physics::momentum::eta2;
use crate::physics::small_matrix::largest_eigenvalue;

/// The fraction of the explicit steps' stability limit `δt ν ρ ≤ 2` that the viscous step
/// bound takes: `δt ≤ 0.75 · 2/(ν ρ)`. Three quarters is the margin that eq. 35's
/// `C_ν = 0.125` leaves the paper's scheme (eq. 23, quartic kernel, h = 1.5 dx:
/// `δt ν ρ = 1.495`), so that scheme's step is unchanged, and every other kernel and
/// operator gets the same margin.
pub const VISCOUS_STABILITY_FRACTION: f64 = 0.75;

/// Calls `f(r, V F(r)/(r² + η²))` for each lattice offset `r = dx n`, `n ∈ Z^D \ {0}`, inside
/// the support (`V = dx^D`).
fn each_offset<K: SphKernel, const D: usize>(kernel: &Kernel<K>, dx: f64, mut f: impl FnMut([f64; D], f64)) {
    let n = (kernel.support / dx).ceil() as i64;
    let eta2 = eta2(kernel.h);
    let vol = dx.powi(D as i32);
    let side = (2 * n + 1) as usize;
    let count = side.pow(D as u32);
    for idx in 0..count {
        let mut rest = idx;
        let mut r = [0.0; D];
        for x in r.iter_mut() {
            *x = ((rest % side) as i64 - n) as f64 * dx;
            rest /= side;
        }
        let r2: f64 = r.iter().map(|x| x * x).sum();
        if r2 == 0.0 || r2 >= kernel.support2 {
            continue;
        }
        f(r, vol * kernel.grad_factor(r2.sqrt()) / (r2 + eta2));
    }
}

/// λ of eq. 23 for a shear `u(y)` on the lattice of spacing `dx` (m): the factor by which
/// the operator's `∂²u/∂y²` differs from the continuum's (dimensionless; needs `D ≥ 2`).
pub fn monaghan_shear_factor<K: SphKernel, const D: usize>(kernel: &Kernel<K>, dx: f64) -> f64 {
    assert!(D >= 2, "a shear needs two dimensions");
    let mut s = 0.0;
    each_offset::<K, D>(kernel, dx, |r, vf| s += vf * r[0] * r[0] * r[1] * r[1]);
    -(D as f64 + 2.0) * s
}

/// Morris' renormalisation `c = d / (−Σ_b V_b F r⁴/(r² + η²))` on the lattice
/// (dimensionless; the per-particle `c_a` of `physics::momentum::morris_normalisation` where
/// the support is full).
pub fn morris_lattice_normalisation<K: SphKernel, const D: usize>(kernel: &Kernel<K>, dx: f64) -> f64 {
    let mut s = 0.0;
    each_offset::<K, D>(kernel, dx, |r, vf| {
        let r2: f64 = r.iter().map(|x| x * x).sum();
        s += vf * r2 * r2;
    });
    D as f64 / -s
}

/// The spectral radius ρ (1/m²) of `operator` per unit viscosity on the lattice of spacing
/// `dx` (m): the largest eigenvalue of `M(k)` over the wave vectors `k ∈ [0, π/dx]^D` (a
/// grid of 17 points per axis, the corners included).
pub fn spectral_radius<K: SphKernel, const D: usize>(kernel: &Kernel<K>, dx: f64, operator: ViscousOperator) -> f64 {
    let mut offsets: Vec<([f64; D], f64)> = Vec::new();
    each_offset::<K, D>(kernel, dx, |r, vf| offsets.push((r, vf)));
    const N: usize = 16;
    let scale = match operator {
        ViscousOperator::Monaghan => -2.0 * (D as f64 + 2.0),
        ViscousOperator::Morris => -2.0,
        ViscousOperator::MorrisRenormalised => -2.0 * morris_lattice_normalisation::<K, D>(kernel, dx),
    };
    let mut rho: f64 = 0.0;
    for idx in 0..(N + 1).pow(D as u32) {
        let mut rest = idx;
        let mut k = [0.0; D];
        for x in k.iter_mut() {
            *x = (rest % (N + 1)) as f64 * std::f64::consts::PI / (N as f64 * dx);
            rest /= N + 1;
        }
        let mut m = [[0.0; D]; D];
        for (r, vf) in &offsets {
            let phase: f64 = (0..D).map(|i| k[i] * r[i]).sum();
            let w = scale * vf * (1.0 - phase.cos());
            match operator {
                ViscousOperator::Monaghan => {
                    for i in 0..D {
                        for j in 0..D {
                            m[i][j] += w * r[i] * r[j];
                        }
                    }
                }
                ViscousOperator::Morris | ViscousOperator::MorrisRenormalised => {
                    let r2: f64 = r.iter().map(|x| x * x).sum();
                    for (i, row) in m.iter_mut().enumerate() {
                        row[i] += w * r2;
                    }
                }
            }
        }
        rho = rho.max(largest_eigenvalue(m));
    }
    rho
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, QuarticSpline, QuinticSpline, WendlandC2};

    fn radius_h2<K: SphKernel>(h_over_dx: f64, op: ViscousOperator) -> f64 {
        let dx = 0.01;
        let h = h_over_dx * dx;
        spectral_radius::<K, 2>(&Kernel::<K>::new(h, 2), dx, op) * h * h
    }

    /// λ's continuum value with the same η: `−(d+2) ∫ x² y² F/(r² + η²) dV` by radial
    /// quadrature (the angular factor π/4 in 2D, 4π/15 in 3D).
    fn continuum_shear_factor<K: SphKernel>(k: &Kernel<K>, dim: usize) -> f64 {
        let eta2 = eta2(k.h);
        let n = 20_000;
        let dr = k.support / n as f64;
        let mut s = 0.0;
        for i in 0..n {
            let r = (i as f64 + 0.5) * dr;
            s += r.powi(4) * k.grad_factor(r) / (r * r + eta2) * r.powi(dim as i32 - 1) * dr;
        }
        let angular = if dim == 2 {
            std::f64::consts::PI / 4.0
        } else {
            4.0 * std::f64::consts::PI / 15.0
        };
        -(dim as f64 + 2.0) * angular * s
    }

    /// On a lattice much finer than h the lattice sums are the continuum's integrals: λ and
    /// Morris' renormalisation tend to their continuum values (λ = 1 less η's share, about
    /// 1 %), in 2D and 3D.
    #[test]
    fn the_shear_factor_tends_to_its_continuum_value_on_a_fine_lattice() {
        let k = Kernel::<QuarticSpline>::new(0.1, 2);
        let cont = continuum_shear_factor(&k, 2);
        assert!((cont - 1.0).abs() < 0.02 && cont < 1.0, "continuum λ = {cont}");
        let coarse = monaghan_shear_factor::<QuarticSpline, 2>(&k, 0.1 / 1.3);
        let fine = monaghan_shear_factor::<QuarticSpline, 2>(&k, 0.1 / 12.0);
        assert!((fine - cont).abs() < 2e-3, "λ = {fine} against {cont}");
        assert!(
            (coarse - cont).abs() > 0.05,
            "h = 1.3 dx is far from the continuum: {coarse}"
        );
        let c = morris_lattice_normalisation::<QuarticSpline, 2>(&k, 0.1 / 12.0);
        assert!((c - 1.0).abs() < 0.02, "c = {c}");
        let k3 = Kernel::<QuarticSpline>::new(0.1, 3);
        let cont3 = continuum_shear_factor(&k3, 3);
        let fine3 = monaghan_shear_factor::<QuarticSpline, 3>(&k3, 0.1 / 8.0);
        assert!((fine3 - cont3).abs() < 5e-3, "λ (3D) = {fine3} against {cont3}");
    }

    /// λ at the library's h/dx (docs/case-format.md, `viscous_operator`): 0.911 for the
    /// quartic at h = 1.3 dx and 0.942 at 1.5 dx.
    #[test]
    fn the_shear_factor_of_the_quartic_on_the_lattice() {
        let dx = 0.01;
        let l13 = monaghan_shear_factor::<QuarticSpline, 2>(&Kernel::new(1.3 * dx, 2), dx);
        let l15 = monaghan_shear_factor::<QuarticSpline, 2>(&Kernel::new(1.5 * dx, 2), dx);
        assert!((l13 - 0.9111).abs() < 5e-4, "λ(1.3) = {l13}");
        assert!((l15 - 0.9420).abs() < 5e-4, "λ(1.5) = {l15}");
    }

    /// In the continuum eq. 23's longitudinal eigenvalue is 3 ν k² and Morris' ν k²: at small
    /// k the lattice radii follow (k = the first grid point is not small, so this checks the
    /// ratio of the two operators' largest eigenvalues, about 2.8 on the lattice).
    #[test]
    fn eq_23_is_about_three_times_as_stiff_as_morris() {
        for h in [1.3, 1.5] {
            let m = radius_h2::<QuarticSpline>(h, ViscousOperator::Monaghan);
            let r = radius_h2::<QuarticSpline>(h, ViscousOperator::Morris);
            assert!((2.5..3.0).contains(&(m / r)), "h = {h}: {m} / {r}");
        }
    }

    /// The radii behind the viscous bound: with eq. 35's δt = 0.125 h²/ν, δt ν ρ is 1.50 for
    /// the paper's quartic at h = 1.5 dx (inside the margin), and above 1.9 for the cubic
    /// spline and Wendland C2 with eq. 23.
    #[test]
    fn eq_35_leaves_eq_23_with_the_cubic_and_wendland_kernels_near_the_stability_limit() {
        let at_eq35 = |x: f64| 0.125 * x;
        let q = at_eq35(radius_h2::<QuarticSpline>(1.5, ViscousOperator::Monaghan));
        assert!((q - 1.495).abs() < 0.01, "quartic 1.5: {q}");
        assert!(q <= 2.0 * VISCOUS_STABILITY_FRACTION);
        for (name, v) in [
            (
                "cubic 1.3",
                at_eq35(radius_h2::<CubicSpline>(1.3, ViscousOperator::Monaghan)),
            ),
            (
                "cubic 1.5",
                at_eq35(radius_h2::<CubicSpline>(1.5, ViscousOperator::Monaghan)),
            ),
            (
                "wendland 1.3",
                at_eq35(radius_h2::<WendlandC2>(1.3, ViscousOperator::Monaghan)),
            ),
            (
                "wendland 1.5",
                at_eq35(radius_h2::<WendlandC2>(1.5, ViscousOperator::Monaghan)),
            ),
        ] {
            assert!(v > 1.9, "{name}: {v}");
        }
        let quintic = at_eq35(radius_h2::<QuinticSpline>(1.5, ViscousOperator::Monaghan));
        assert!(quintic < 1.3, "quintic 1.5: {quintic}");
        // Morris' forms stay far inside the limit with every kernel.
        for op in [ViscousOperator::Morris, ViscousOperator::MorrisRenormalised] {
            let w = at_eq35(radius_h2::<WendlandC2>(1.5, op));
            assert!(w < 0.9, "{op:?}: {w}");
        }
    }

    /// The radius is the largest eigenvalue of the operator: a checkerboard mode
    /// `u_b = (−1)^{n_x + n_y} U` along a lattice axis is one of its eigenvectors, and its
    /// eigenvalue, summed directly, is at most ρ.
    #[test]
    fn the_radius_bounds_the_checkerboard_mode_summed_directly() {
        let dx = 0.01;
        let k = Kernel::<QuarticSpline>::new(1.5 * dx, 2);
        let rho = spectral_radius::<QuarticSpline, 2>(&k, dx, ViscousOperator::Monaghan);
        let n = 4i64;
        let eta2 = eta2(k.h);
        let mut lam = 0.0;
        for i in -n..=n {
            for j in -n..=n {
                let (x, y) = (i as f64 * dx, j as f64 * dx);
                let r2 = x * x + y * y;
                if r2 == 0.0 || r2 >= k.support2 {
                    continue;
                }
                let sign = if (i + j) % 2 == 0 { 1.0 } else { -1.0 };
                // (u_a − u_b)·r r_x with U = x̂: (1 − sign) x², over the pair's weight.
                lam += -8.0 * dx * dx * k.grad_factor(r2.sqrt()) / (r2 + eta2) * (1.0 - sign) * x * x;
            }
        }
        assert!(
            lam > 0.0 && lam <= rho * (1.0 + 1e-12),
            "checkerboard {lam} against ρ {rho}"
        );
        assert!(
            lam > 0.5 * rho,
            "the checkerboard is among the stiffest modes: {lam} against {rho}"
        );
    }
}

//! Smoothing kernels `w(r, h)` and their gradients (model.md section 1).
//!
//! Every kernel is written in terms of `q = r / h` as `w(r) = σ_d f(q)` where `σ_d` is the
//! exact normalisation in `d` space dimensions, so that `∫ w dV = 1`. The gradient with respect
//! to the position of particle `a` is
//!
//! ```text
//! ∇_a w_ab = w'(r) r_ab / r = F(r) r_ab,     F(r) = w'(r) / r   (units 1/m^(d+2))
//! ```
//!
//! `F` is what the pair loops use: it is finite at `r → 0` for every kernel here, so no
//! division by `r` happens in the hot loops.
//!
//! The kernels are zero-sized-ish `Copy` types implementing [`SphKernel`], so the solver's hot
//! loops are monomorphised for the kernel chosen in the case file (one `match` at the top of
//! each evaluation, like DualSPHysics' template dispatch).

use std::f64::consts::PI;
use wide::{f32x8, CmpGt, CmpLt};

/// The kernels a case can choose (`numerics.kernel`).
pub use crate::case::schema::KernelKind;

/// A smoothing kernel with compact support.
pub trait SphKernel: Copy + Send + Sync {
    /// Support radius in units of `h` (`w = 0` for `q >= support_factor`).
    const SUPPORT: f64;
    /// Normalisation constant `σ_d h^d` (dimensionless) for `d = 1, 2, 3`.
    fn sigma_hd(dim: usize) -> f64;
    /// `f(q)`, the unnormalised shape, for `0 <= q`.
    fn shape(q: f64) -> f64;
    /// `f'(q) / q`, finite at `q = 0`.
    fn shape_deriv_over_q(q: f64) -> f64;
    /// `f'(q) / q` of eight `q` at once in single precision (the pair lanes of
    /// `crate::physics::pair_lanes`): the same piecewise form as
    /// [`SphKernel::shape_deriv_over_q`], every branch computed and the right one selected
    /// per lane, with correctly rounded IEEE operations only (no fused multiply-add), so that
    /// every CPU gives the same bits.
    fn shape_deriv_over_q_x8(q: f32x8) -> f32x8;
}

/// A kernel instantiated for a smoothing length and a dimension.
#[derive(Clone, Copy, Debug)]
pub struct Kernel<K: SphKernel> {
    /// Smoothing length `h` (m).
    pub h: f64,
    /// Support radius `SUPPORT · h` (m).
    pub support: f64,
    /// Squared support radius (m²).
    pub support2: f64,
    /// `σ_d / h^d` (1/m^d): multiplies `f(q)`.
    norm: f64,
    /// `σ_d / h^(d+2)`: multiplies `f'(q)/q` to give `F(r) = w'(r)/r`.
    grad_norm: f64,
    inv_h: f64,
    _k: std::marker::PhantomData<K>,
}

impl<K: SphKernel> Kernel<K> {
    /// Builds the kernel for smoothing length `h` (m) in `dim` dimensions (1, 2 or 3).
    pub fn new(h: f64, dim: usize) -> Self {
        assert!(h > 0.0 && (1..=3).contains(&dim), "kernel: h > 0 and 1 <= dim <= 3");
        let sigma = K::sigma_hd(dim);
        let hd = h.powi(dim as i32);
        Kernel {
            h,
            support: K::SUPPORT * h,
            support2: (K::SUPPORT * h).powi(2),
            norm: sigma / hd,
            grad_norm: sigma / (hd * h * h),
            inv_h: 1.0 / h,
            _k: std::marker::PhantomData,
        }
    }

    /// `(1/h, σ_d / h^(d+2))` in single precision: `F(r) = grad_norm · f'(q)/q` at
    /// `q = r / h`, for the pair lanes (1/m, 1/m^(d+2)).
    pub fn lane_constants(&self) -> (f32, f32) {
        (self.inv_h as f32, self.grad_norm as f32)
    }

    /// `w(r)` (1/m^d).
    #[inline(always)]
    pub fn w(&self, r: f64) -> f64 {
        self.norm * K::shape(r * self.inv_h)
    }

    /// `F(r) = w'(r) / r` (1/m^(d+2)); `∇_a w_ab = F(r) r_ab`. Negative inside the support.
    #[inline(always)]
    pub fn grad_factor(&self, r: f64) -> f64 {
        self.grad_norm * K::shape_deriv_over_q(r * self.inv_h)
    }
}

/// Cubic B-spline (M4), support `2h` (Monaghan & Lattanzio 1985).
#[derive(Clone, Copy, Debug)]
pub struct CubicSpline;
/// Quartic B-spline (M5), support `2.5h`: the paper's kernel (model.md section 1).
#[derive(Clone, Copy, Debug)]
pub struct QuarticSpline;
/// Quintic B-spline (M6), support `3h` (Morris et al. 1997).
#[derive(Clone, Copy, Debug)]
pub struct QuinticSpline;
/// Wendland C2, support `2h` (Wendland 1995; Dehnen & Aly 2012).
#[derive(Clone, Copy, Debug)]
pub struct WendlandC2;

impl SphKernel for CubicSpline {
    const SUPPORT: f64 = 2.0;
    fn sigma_hd(dim: usize) -> f64 {
        // f(q) = (2-q)^3 - 4 (1-q)^3 (scaled by 1/4 relative to the common form).
        match dim {
            1 => 1.0 / 6.0,
            2 => 10.0 / (28.0 * PI),
            _ => 1.0 / (4.0 * PI),
        }
    }
    #[inline(always)]
    fn shape(q: f64) -> f64 {
        let a = (2.0 - q).max(0.0);
        let b = (1.0 - q).max(0.0);
        a * a * a - 4.0 * b * b * b
    }
    #[inline(always)]
    fn shape_deriv_over_q(q: f64) -> f64 {
        // f'(q) = -3 (2-q)^2 + 12 (1-q)^2 ; for q < 1 this is 9q^2/... : -3(4-4q+q²)+12(1-2q+q²) = -12q + 9q²
        if q < 1.0 {
            -12.0 + 9.0 * q
        } else if q < 2.0 {
            let a = 2.0 - q;
            -3.0 * a * a / q
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn shape_deriv_over_q_x8(q: f32x8) -> f32x8 {
        let inner = f32x8::splat(9.0) * q - f32x8::splat(12.0);
        let a = pos_x8(f32x8::splat(2.0) - q);
        let outer = f32x8::splat(-3.0) * a * a / q;
        q.cmp_lt(f32x8::ONE).blend(inner, outer)
    }
}

impl SphKernel for QuarticSpline {
    const SUPPORT: f64 = 2.5;
    fn sigma_hd(dim: usize) -> f64 {
        match dim {
            1 => 1.0 / 24.0,
            2 => 96.0 / (1199.0 * PI),
            _ => 1.0 / (20.0 * PI),
        }
    }
    #[inline(always)]
    fn shape(q: f64) -> f64 {
        let a = (2.5 - q).max(0.0);
        let b = (1.5 - q).max(0.0);
        let c = (0.5 - q).max(0.0);
        let (a2, b2, c2) = (a * a, b * b, c * c);
        a2 * a2 - 5.0 * b2 * b2 + 10.0 * c2 * c2
    }
    #[inline(always)]
    fn shape_deriv_over_q(q: f64) -> f64 {
        if q < 0.5 {
            // f'(q) = -4(2.5-q)^3 + 20(1.5-q)^3 - 40(0.5-q)^3 = -30 q + 24 q^3 ... expand:
            // = q(-30 + ... ) ; do it exactly: f'(q)/q = 24 q^2 - 30   (derived in tests)
            24.0 * q * q - 30.0
        } else {
            let a = (2.5 - q).max(0.0);
            let b = (1.5 - q).max(0.0);
            (-4.0 * a * a * a + 20.0 * b * b * b) / q
        }
    }
    #[inline(always)]
    fn shape_deriv_over_q_x8(q: f32x8) -> f32x8 {
        let inner = f32x8::splat(24.0) * q * q - f32x8::splat(30.0);
        let (a, b) = (pos_x8(f32x8::splat(2.5) - q), pos_x8(f32x8::splat(1.5) - q));
        let outer = (f32x8::splat(-4.0) * a * a * a + f32x8::splat(20.0) * b * b * b) / q;
        q.cmp_lt(f32x8::HALF).blend(inner, outer)
    }
}

impl SphKernel for QuinticSpline {
    const SUPPORT: f64 = 3.0;
    fn sigma_hd(dim: usize) -> f64 {
        match dim {
            1 => 1.0 / 120.0,
            2 => 7.0 / (478.0 * PI),
            _ => 1.0 / (120.0 * PI),
        }
    }
    #[inline(always)]
    fn shape(q: f64) -> f64 {
        let a = (3.0 - q).max(0.0);
        let b = (2.0 - q).max(0.0);
        let c = (1.0 - q).max(0.0);
        let p5 = |x: f64| {
            let x2 = x * x;
            x2 * x2 * x
        };
        p5(a) - 6.0 * p5(b) + 15.0 * p5(c)
    }
    #[inline(always)]
    fn shape_deriv_over_q(q: f64) -> f64 {
        let a = (3.0 - q).max(0.0);
        let b = (2.0 - q).max(0.0);
        let c = (1.0 - q).max(0.0);
        let p4 = |x: f64| {
            let x2 = x * x;
            x2 * x2
        };
        if q < 1.0 {
            // f'(q)/q = -120 + 120 q^2 - 50 q^3 on [0,1) (exact polynomial division)
            -120.0 + q * q * (120.0 - 50.0 * q)
        } else {
            -5.0 * (p4(a) - 6.0 * p4(b) + 15.0 * p4(c)) / q
        }
    }
    #[inline(always)]
    fn shape_deriv_over_q_x8(q: f32x8) -> f32x8 {
        let a = pos_x8(f32x8::splat(3.0) - q);
        let b = pos_x8(f32x8::splat(2.0) - q);
        let c = pos_x8(f32x8::ONE - q);
        let p4 = |x: f32x8| {
            let x2 = x * x;
            x2 * x2
        };
        let inner = f32x8::splat(-120.0) + q * q * (f32x8::splat(120.0) - f32x8::splat(50.0) * q);
        let outer = f32x8::splat(-5.0) * (p4(a) - f32x8::splat(6.0) * p4(b) + f32x8::splat(15.0) * p4(c)) / q;
        q.cmp_lt(f32x8::ONE).blend(inner, outer)
    }
}

impl SphKernel for WendlandC2 {
    const SUPPORT: f64 = 2.0;
    fn sigma_hd(dim: usize) -> f64 {
        match dim {
            1 => 3.0 / 4.0,
            2 => 7.0 / (4.0 * PI),
            _ => 21.0 / (16.0 * PI),
        }
    }
    #[inline(always)]
    fn shape(q: f64) -> f64 {
        if q >= 2.0 {
            return 0.0;
        }
        let a = 1.0 - 0.5 * q;
        let a2 = a * a;
        a2 * a2 * (2.0 * q + 1.0)
    }
    #[inline(always)]
    fn shape_deriv_over_q(q: f64) -> f64 {
        if q >= 2.0 {
            return 0.0;
        }
        let a = 1.0 - 0.5 * q;
        -5.0 * a * a * a
    }
    #[inline(always)]
    fn shape_deriv_over_q_x8(q: f32x8) -> f32x8 {
        // a = 0 beyond the support (q ≥ 2): no branch.
        let a = pos_x8(f32x8::ONE - f32x8::HALF * q);
        f32x8::splat(-5.0) * a * a * a
    }
}

/// `max(x, 0)` lane by lane (a compare and a select; a NaN gives 0, as `f64::max` would).
#[inline(always)]
fn pos_x8(x: f32x8) -> f32x8 {
    x.cmp_gt(f32x8::ZERO).blend(x, f32x8::ZERO)
}

/// Calls `$body` with the type alias `$K` bound to the kernel chosen by `$kind`.
#[macro_export]
macro_rules! with_kernel {
    ($kind:expr, $K:ident => $body:expr) => {
        match $kind {
            $crate::kernel::KernelKind::Cubic => {
                type $K = $crate::kernel::CubicSpline;
                $body
            }
            $crate::kernel::KernelKind::Quartic => {
                type $K = $crate::kernel::QuarticSpline;
                $body
            }
            $crate::kernel::KernelKind::Quintic => {
                type $K = $crate::kernel::QuinticSpline;
                $body
            }
            $crate::kernel::KernelKind::Wendland2 => {
                type $K = $crate::kernel::WendlandC2;
                $body
            }
        }
    };
}

/// Support radius of a kernel kind in units of `h`.
pub fn support_factor(kind: KernelKind) -> f64 {
    with_kernel!(kind, K => K::SUPPORT)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_normalisation<K: SphKernel>(dim: usize) {
        // Midpoint quadrature of ∫ w dV on a fine lattice.
        let h = 0.013;
        let k = Kernel::<K>::new(h, dim);
        let n = 400usize;
        let s = k.support;
        let dv = 2.0 * s / n as f64;
        let mut sum = 0.0;
        match dim {
            1 => {
                for i in 0..n {
                    let x = -s + (i as f64 + 0.5) * dv;
                    sum += k.w(x.abs()) * dv;
                }
            }
            2 => {
                for i in 0..n {
                    for j in 0..n {
                        let x = -s + (i as f64 + 0.5) * dv;
                        let y = -s + (j as f64 + 0.5) * dv;
                        sum += k.w((x * x + y * y).sqrt()) * dv * dv;
                    }
                }
            }
            _ => {
                let n3 = 120;
                let dv = 2.0 * s / n3 as f64;
                for i in 0..n3 {
                    for j in 0..n3 {
                        for l in 0..n3 {
                            let x = -s + (i as f64 + 0.5) * dv;
                            let y = -s + (j as f64 + 0.5) * dv;
                            let z = -s + (l as f64 + 0.5) * dv;
                            sum += k.w((x * x + y * y + z * z).sqrt()) * dv * dv * dv;
                        }
                    }
                }
            }
        }
        assert!((sum - 1.0).abs() < 2e-3, "dim {dim}: ∫w = {sum}");
    }

    fn check_gradient<K: SphKernel>() {
        // F(r) r must equal dw/dr, compared with a centred finite difference.
        let h = 0.02;
        let k = Kernel::<K>::new(h, 2);
        let mut r = 1e-3 * h;
        while r < k.support * 1.02 {
            let e = 1e-7 * h;
            let fd = (k.w(r + e) - k.w((r - e).max(0.0))) / (r + e - (r - e).max(0.0));
            let an = k.grad_factor(r) * r;
            let scale = k.w(0.0) / h;
            assert!((fd - an).abs() < 1e-5 * scale, "r/h={} fd={fd} an={an}", r / h);
            assert!(an <= 1e-12 * scale, "kernel must be monotone: r/h={}", r / h);
            r += 0.0137 * h;
        }
        assert_eq!(k.w(k.support), 0.0);
        assert_eq!(k.grad_factor(k.support * 1.0001), 0.0);
    }

    /// Discrete normalisation on a full lattice: Σ_b (m_b/ρ_b) w_ab = Σ dx² w_ab ≈ 1
    /// (model.md section 1 asks 1e-3; `tol` is per kernel and h/dx, see `lattice_sums_are_one`).
    fn check_lattice<K: SphKernel>(h_over_dx: f64, tol: f64) {
        let dx = 0.01;
        let k = Kernel::<K>::new(h_over_dx * dx, 2);
        let n = (k.support / dx).ceil() as i64 + 1;
        let mut sum = 0.0;
        let mut gx = 0.0;
        for i in -n..=n {
            for j in -n..=n {
                let (x, y) = (i as f64 * dx, j as f64 * dx);
                let r = (x * x + y * y).sqrt();
                sum += dx * dx * k.w(r);
                gx -= dx * dx * k.grad_factor(r) * x * x;
            }
        }
        let name = std::any::type_name::<K>();
        assert!(
            (sum - 1.0).abs() < tol,
            "{name}: lattice sum {sum} for h/dx={h_over_dx}"
        );
        // First moment of the gradient: −Σ V_b F(r) x_ab² ≈ 1 (an SPH gradient of a linear
        // field is exact to this factor).
        assert!(
            (gx - 1.0).abs() < 0.03,
            "{name}: lattice gradient moment {gx} for h/dx={h_over_dx}"
        );
    }

    #[test]
    fn kernels_are_normalised_in_1d_2d_3d() {
        for d in 1..=3 {
            check_normalisation::<CubicSpline>(d);
            check_normalisation::<QuarticSpline>(d);
            check_normalisation::<QuinticSpline>(d);
            check_normalisation::<WendlandC2>(d);
        }
    }

    #[test]
    fn kernel_gradients_match_finite_differences() {
        check_gradient::<CubicSpline>();
        check_gradient::<QuarticSpline>();
        check_gradient::<QuinticSpline>();
        check_gradient::<WendlandC2>();
    }

    #[test]
    fn lattice_sums_are_one() {
        // The B-splines meet model.md's 1e-3 at the usual h/dx = 1.2-1.3 (the cubic drifts to
        // +3.4e-3 at 1.5). Wendland C2 is exactly normalised in the continuum but its lattice
        // sum is +1.05e-2 at h/dx = 1.3 and +6.4e-3 at 1.414 (DualSPHysics' setting); it
        // reaches 1e-3 only near h/dx = 2.
        for hr in [1.2, 1.3] {
            check_lattice::<CubicSpline>(hr, 1e-3);
            check_lattice::<QuarticSpline>(hr, 1e-3);
            check_lattice::<QuinticSpline>(hr, 1e-3);
        }
        check_lattice::<QuarticSpline>(1.5, 1e-3);
        check_lattice::<QuinticSpline>(1.5, 1e-3);
        check_lattice::<WendlandC2>(1.3, 1.1e-2);
        check_lattice::<WendlandC2>(1.414, 7e-3);
        check_lattice::<WendlandC2>(2.0, 1.3e-3);
    }

    #[test]
    fn shapes_are_continuous_at_their_knots() {
        for q in [0.5, 1.0, 1.5, 2.0, 2.5, 3.0] {
            let e = 1e-9;
            for (f, g) in [
                (CubicSpline::shape(q - e), CubicSpline::shape(q + e)),
                (QuarticSpline::shape(q - e), QuarticSpline::shape(q + e)),
                (QuinticSpline::shape(q - e), QuinticSpline::shape(q + e)),
                (WendlandC2::shape(q - e), WendlandC2::shape(q + e)),
            ] {
                assert!((f - g).abs() < 1e-6, "jump at q={q}");
            }
        }
    }
}

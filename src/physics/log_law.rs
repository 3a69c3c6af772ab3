//! Turbulent wall functions: the log law at the edge particles (model.md section 6, eq. 38–42).
//!
//! For an edge particle `a` at distance `δ` from the geometric wall, the solver samples the
//! tangential fluid velocity `u_M` at the point `M` a further `Δ` into the fluid (eq. 37),
//! inverts the log law at `y = δ + Δ` for the friction velocity `u*` (eq. 38 smooth, eq. 39
//! rough), sets the edge particle's tangential velocity from the log law at `y = δ`
//! (eq. 40, 41) and its turbulent kinetic energy to `u*²/√C_μ` (eq. 42).
//!
//! ```text
//! smooth:  u = u* [ (1/κ) ln(y u*/ν) + B ]        (38) at y = δ+Δ, (40) at y = δ
//! rough:   u = u* [ (1/κ) ln(y/ξ) + D ]            (39) at y = δ+Δ, (41) at y = δ
//! wall:    k = u*² / √C_μ                          (42),   ε = u*³ / (κ y)
//! ```
//!
//! with `κ = 0.41`, `B = 5.2`, `D = 8.5` ([`LogLaw::default`]).
//!
//! Two guards make the law usable at every particle and every step:
//!
//! * **Viscous sublayer (smooth walls).** Below the crossover `y⁺_c ≈ 11.06` (the root of
//!   `y⁺ = (1/κ) ln y⁺ + B`, [`LogLaw::sublayer_crossover`]) the log law lies below the linear
//!   law `u⁺ = y⁺` and is wrong (it even goes negative for `y⁺ < e^{−κB} ≈ 0.12`). There the
//!   linear law is used: `u = u*² y/ν`, i.e. `u* = √(ν u_M / y)`. The switch is made where
//!   the two laws meet, so `u⁺(y⁺)` is continuous (with a kink) and the inversion is
//!   continuous and monotone in `u_M`.
//! * **Inside the roughness (rough walls).** `(1/κ) ln(y/ξ) + D` vanishes at
//!   `y = ξ e^{−κD} ≈ ξ/32.6` (Nikuradse's roughness length) and is negative below. The rough
//!   `u⁺` is floored at [`ROUGH_U_PLUS_FLOOR`] = 1, i.e. the log's argument is clamped to
//!   `y/ξ ≥ e^{κ(1 − D)}` (`y ≥ 0.0462 ξ` for the default constants): the denominator of
//!   eq. 39, `ln(y/ξ) + κD`, stays ≥ κ, and `u* ≤ |u_M|` always. Note that the paper's case
//!   (ξ = 1 cm, δ = dx/10 = 0.25 mm, `δ/ξ = 0.025`) is inside the clamp for eq. 41.
//!
//! Signs: the functions work with magnitudes. The friction velocities are `≥ 0` for any sign
//! of `u_M` (the caller applies the direction of the tangential velocity); the edge velocities
//! carry the sign of the `u*` they are given.
//!
//! Domain: lengths (`y`, `δ`, `ξ`) and `ν` must be positive. A non-positive length or
//! viscosity is outside the law's domain and the functions return 0 (no wall shear / no slip)
//! rather than NaN, except that the rough law treats `y ≤ 0` as lying inside the clamp. For
//! finite arguments the friction and edge velocities are always finite (saturated at
//! `±f64::MAX` in the absurd cases where the true value overflows); NaN arguments give NaN.

/// Lower bound on the rough-wall `u⁺ = (1/κ) ln(y/ξ) + D` (dimensionless): the log's argument
/// is clamped so that `u⁺ ≥ 1`, i.e. `ln(y/ξ) + κD ≥ κ` (denominator of eq. 39) and the
/// friction velocity never exceeds the sampled velocity, `u* ≤ |u_M|`.
pub const ROUGH_U_PLUS_FLOOR: f64 = 1.0;

/// y⁺_c for κ = 0.41, B = 5.2: the root of y = ln(y)/0.41 + 5.2 above 1/κ.
const DEFAULT_CROSSOVER: f64 = 11.062_299_784_340_414;

/// Newton iteration caps (the iterations are monotone and quadratic; they stop in ≤ 6).
const MAX_NEWTON: u32 = 60;

/// Log-law constants (dimensionless): `u⁺ = (1/κ) ln y⁺ + B` on smooth walls,
/// `u⁺ = (1/κ) ln(y/ξ) + D` on rough walls (eq. 38–41).
///
/// `κ` must be finite and > 0; the defaults are the paper's `κ = 0.41`, `B = 5.2`, `D = 8.5`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogLaw {
    /// Von Kármán constant κ (-).
    pub kappa: f64,
    /// Smooth-wall additive constant B (-), eq. 38, 40.
    pub b_smooth: f64,
    /// Rough-wall additive constant D (-), eq. 39, 41.
    pub d_rough: f64,
}

impl Default for LogLaw {
    /// The paper's constants: κ = 0.41, B = 5.2, D = 8.5 (model.md section 6).
    fn default() -> Self {
        LogLaw {
            kappa: 0.41,
            b_smooth: 5.2,
            d_rough: 8.5,
        }
    }
}

/// ln(a b / c) for positive a, b, c, without overflow or underflow in the product.
fn ln_prod_ratio(a: f64, b: f64, c: f64) -> f64 {
    let r = a * b / c;
    if r.is_normal() {
        r.ln()
    } else {
        a.ln() + b.ln() - c.ln()
    }
}

/// Clamps to the finite range (NaN passes through).
fn saturate(x: f64) -> f64 {
    x.clamp(-f64::MAX, f64::MAX)
}

impl LogLaw {
    /// The sublayer crossover `y⁺_c` (-): the larger root of `y⁺ = (1/κ) ln y⁺ + B`, where
    /// the linear law `u⁺ = y⁺` and the smooth log law meet (≈ 11.06 for the defaults).
    ///
    /// Found by Newton on the convex `h(y) = y − ln(y)/κ − B` from the right of the root
    /// (monotone convergence). If the constants are such that the laws never cross
    /// (`B < (1 + ln κ)/κ`), returns `1/κ`, where they come closest.
    pub fn sublayer_crossover(&self) -> f64 {
        // Fast path for the paper's constants (checked against the iteration in the tests).
        if self.kappa == 0.41 && self.b_smooth == 5.2 {
            return DEFAULT_CROSSOVER;
        }
        self.sublayer_crossover_iterated()
    }

    /// The Newton iteration behind [`sublayer_crossover`](Self::sublayer_crossover).
    fn sublayer_crossover_iterated(&self) -> f64 {
        let (k, b) = (self.kappa, self.b_smooth);
        let h = |y: f64| y - y.ln() / k - b;
        // h is minimal at y = 1/κ.
        let mut y = 1.0 / k;
        if h(y) >= 0.0 {
            return y;
        }
        // Bracket from the right: h grows like y.
        while h(y) < 0.0 && y < f64::MAX / 2.0 {
            y *= 2.0;
        }
        for _ in 0..MAX_NEWTON {
            let step = h(y) / (1.0 - 1.0 / (k * y));
            y -= step;
            if step.abs() <= 4.0 * f64::EPSILON * y {
                break;
            }
        }
        y
    }

    /// Smooth-wall dimensionless velocity `u⁺(y⁺)` (-): the linear law `y⁺` up to
    /// [`sublayer_crossover`](Self::sublayer_crossover), the log law `(1/κ) ln y⁺ + B`
    /// (eq. 38, 40) above. `y⁺ ≤ 0` gives 0.
    pub fn smooth_u_plus(&self, y_plus: f64) -> f64 {
        if y_plus.is_nan() {
            return f64::NAN;
        }
        if y_plus <= 0.0 {
            return 0.0;
        }
        self.smooth_u_plus_ln(y_plus.ln(), self.sublayer_crossover().ln())
    }

    /// u⁺ from ln y⁺ and ln y⁺_c.
    fn smooth_u_plus_ln(&self, ln_yp: f64, ln_yc: f64) -> f64 {
        if ln_yp <= ln_yc {
            ln_yp.exp()
        } else {
            ln_yp / self.kappa + self.b_smooth
        }
    }

    /// Rough-wall dimensionless velocity `u⁺ = max((1/κ) ln(y/ξ) + D, 1)` (-) at distance
    /// `y` (m) from a wall of roughness `ξ` (m) (eq. 39, 41, with the clamp
    /// [`ROUGH_U_PLUS_FLOOR`]). `y ≤ 0` gives the floor; `ξ ≤ 0` (no roughness) gives +∞.
    pub fn rough_u_plus(&self, y: f64, xi: f64) -> f64 {
        if y.is_nan() || xi.is_nan() {
            return f64::NAN;
        }
        if xi <= 0.0 {
            return f64::INFINITY;
        }
        if y <= 0.0 {
            return ROUGH_U_PLUS_FLOOR;
        }
        let u_plus = ln_prod_ratio(y, 1.0, xi) / self.kappa + self.d_rough;
        u_plus.max(ROUGH_U_PLUS_FLOOR)
    }

    /// Friction velocity `u* ≥ 0` (m/s) on a smooth wall from the tangential velocity
    /// `u_m` = u_M (m/s) sampled at distance `y_m` = δ + Δ (m) from the wall, with kinematic
    /// viscosity `nu` = ν (m²/s): the root of eq. 38, `u_M = u* [(1/κ) ln(y u*/ν) + B]`.
    ///
    /// With the known Reynolds number `Re = |u_M| y/ν = u⁺ y⁺`, the unknown `s = ln y⁺` solves
    /// `F(s) = s + ln((1/κ) s + B) − ln Re = 0`, which is increasing and concave: Newton from
    /// a point left of the root (one fixed-point step from `s = ln Re`, or `ln y⁺_c`) converges
    /// monotonically and quadratically, to round-off in ≤ 6 iterations, for Re from the
    /// crossover up to the largest finite numbers. Then `u* = |u_M| / u⁺`.
    ///
    /// Viscous sublayer: if `Re ≤ y⁺_c²` (the log law would give `y⁺ ≤ y⁺_c`), the linear law
    /// `u⁺ = y⁺` is used instead: `u* = √(ν |u_M| / y)` (continuous at the switch).
    ///
    /// `u_M = 0` gives 0; a negative `u_M` gives the `u*` of `|u_M|`; `y_m ≤ 0` or `nu ≤ 0`
    /// gives 0 (outside the domain). Finite input never gives NaN or ∞.
    pub fn friction_velocity_smooth(&self, u_m: f64, y_m: f64, nu: f64) -> f64 {
        if u_m.is_nan() || y_m.is_nan() || nu.is_nan() {
            return f64::NAN;
        }
        let u = u_m.abs();
        if u == 0.0 || y_m <= 0.0 || nu <= 0.0 {
            return 0.0;
        }
        let ln_re = ln_prod_ratio(u, y_m, nu);
        let ln_yc = self.sublayer_crossover().ln();
        if ln_re <= 2.0 * ln_yc {
            // Linear law: u⁺ = y⁺ = √Re.
            let re = u * y_m / nu;
            let u_plus = if re.is_normal() { re.sqrt() } else { (0.5 * ln_re).exp() };
            let u_star = u / u_plus;
            return if u_star.is_finite() && u_star > 0.0 {
                u_star
            } else {
                // |u_M|/u⁺ over- or underflowed: ln u* = ½ (ln|u_M| + ln ν − ln y).
                saturate((0.5 * (u.ln() + nu.ln() - y_m.ln())).exp())
            };
        }
        let (k, b) = (self.kappa, self.b_smooth);
        let u_plus_of = |s: f64| s / k + b;
        // Start left of the root: s₁ = ln Re − ln u⁺(ln Re) ≤ root (u⁺ increasing), ≥ ln y⁺_c.
        let mut s = (ln_re - u_plus_of(ln_re).ln()).max(ln_yc);
        for _ in 0..MAX_NEWTON {
            let up = u_plus_of(s);
            let f = s + up.ln() - ln_re;
            let df = 1.0 + 1.0 / (k * up);
            let step = -f / df;
            s += step;
            if step.abs() <= 4.0 * f64::EPSILON * s.abs().max(1.0) {
                break;
            }
        }
        saturate(u / u_plus_of(s))
    }

    /// Friction velocity `u* ≥ 0` (m/s) on a rough wall of roughness `xi` = ξ (m) from the
    /// tangential velocity `u_m` = u_M (m/s) at distance `y_m` = δ + Δ (m), eq. 39 solved
    /// directly: `u* = κ |u_M| / (ln(y/ξ) + κD)`.
    ///
    /// Clamp: the denominator is kept ≥ κ·[`ROUGH_U_PLUS_FLOOR`] (the log's argument is
    /// clamped to `y/ξ ≥ e^{κ(1 − D)}`), so `u* ≤ |u_M|`; this covers `y ≤ ξ e^{−κD}`, where
    /// the denominator would be ≤ 0, and `y_m ≤ 0`. `xi ≤ 0` gives 0 (no roughness: use the
    /// smooth law). Finite input never gives NaN or ∞.
    pub fn friction_velocity_rough(&self, u_m: f64, y_m: f64, xi: f64) -> f64 {
        if u_m.is_nan() || y_m.is_nan() || xi.is_nan() {
            return f64::NAN;
        }
        let u = u_m.abs();
        if u == 0.0 || xi <= 0.0 {
            return 0.0;
        }
        // κ|u_M|/(ln(y/ξ) + κD) = |u_M|/u⁺, with u⁺ ≥ 1.
        u / self.rough_u_plus(y_m, xi)
    }

    /// Tangential velocity (m/s) of an edge particle at distance `delta` = δ (m) from a smooth
    /// wall, from the friction velocity `u_star` = u* (m/s) and viscosity `nu` = ν (m²/s):
    /// eq. 40, `u* [(1/κ) ln(δ u*/ν) + B]`, with the same sublayer switch as
    /// [`friction_velocity_smooth`](Self::friction_velocity_smooth) (linear law `u*² δ/ν`
    /// for `y⁺ = δ|u*|/ν ≤ y⁺_c`). Odd in `u_star`; `delta ≤ 0` or `nu ≤ 0` gives 0.
    ///
    /// Evaluated at `y = δ + Δ` it is the forward law, the exact inverse of
    /// `friction_velocity_smooth`.
    pub fn edge_velocity_smooth(&self, u_star: f64, delta: f64, nu: f64) -> f64 {
        if u_star.is_nan() || delta.is_nan() || nu.is_nan() {
            return f64::NAN;
        }
        let us = u_star.abs();
        if us == 0.0 || delta <= 0.0 || nu <= 0.0 {
            return 0.0;
        }
        let ln_yp = ln_prod_ratio(delta, us, nu);
        let u_plus = self.smooth_u_plus_ln(ln_yp, self.sublayer_crossover().ln());
        saturate(u_star * u_plus)
    }

    /// Tangential velocity (m/s) of an edge particle at distance `delta` = δ (m) from a rough
    /// wall of roughness `xi` = ξ (m), from the friction velocity `u_star` = u* (m/s): eq. 41,
    /// `u* [(1/κ) ln(δ/ξ) + D]`, with `u⁺` clamped to ≥ [`ROUGH_U_PLUS_FLOOR`] as in
    /// [`friction_velocity_rough`](Self::friction_velocity_rough) (so `δ ≤ 0.0462 ξ` gives
    /// `u*`). Odd in `u_star`; `xi ≤ 0` gives 0.
    pub fn edge_velocity_rough(&self, u_star: f64, delta: f64, xi: f64) -> f64 {
        if u_star.is_nan() || delta.is_nan() || xi.is_nan() {
            return f64::NAN;
        }
        if u_star == 0.0 || xi <= 0.0 {
            return 0.0;
        }
        saturate(u_star * self.rough_u_plus(delta, xi))
    }
}

/// Dirichlet turbulent kinetic energy at the wall, `k = u*² / √C_μ` (m²/s²), eq. 42;
/// `u_star` in m/s, `c_mu` = C_μ (-, > 0; 0.09 for the standard k–ε model).
pub fn wall_k(u_star: f64, c_mu: f64) -> f64 {
    u_star * u_star / c_mu.sqrt()
}

/// Equilibrium dissipation rate at distance `y` (m, > 0) from the wall,
/// `ε = |u*|³ / (κ y)` (m²/s³), with `u_star` in m/s and `kappa` = κ (-) (the log-layer
/// balance of production and dissipation that accompanies eq. 42).
pub fn wall_epsilon(u_star: f64, kappa: f64, y: f64) -> f64 {
    let u = u_star.abs();
    u * u * u / (kappa * y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small deterministic PRNG (SplitMix64) for randomised tests.
    struct Rng(u64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            lo + (hi - lo) * u
        }
        /// 10^U(lo, hi).
        fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
            10f64.powf(self.uniform(lo, hi))
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn crossover_of_default_constants() {
        let law = LogLaw::default();
        let yc = law.sublayer_crossover();
        // Hand check: at 11: ln 11/0.41 + 5.2 = 2.3979/0.41 + 5.2 = 11.048 > 11;
        // at 11.1: 2.4069/0.41 + 5.2 = 11.070 < 11.1, so 11 < y⁺_c < 11.1.
        assert!(yc > 11.0 && yc < 11.1, "{yc}");
        assert!((yc - (yc.ln() / 0.41 + 5.2)).abs() < 1e-13);
        assert!((yc - law.sublayer_crossover_iterated()).abs() < 1e-14);
        // The laws meet there.
        assert!((law.smooth_u_plus(yc) - yc).abs() < 1e-13);
        // Odd constants: no crossing → 1/κ.
        let odd = LogLaw {
            kappa: 0.41,
            b_smooth: -10.0,
            d_rough: 8.5,
        };
        assert!((odd.sublayer_crossover() - 1.0 / 0.41).abs() < 1e-15);
    }

    #[test]
    fn smooth_hand_computed() {
        let law = LogLaw::default();
        // u* = 0.05 m/s, y = 0.01 m, ν = 1e-6 m²/s: y⁺ = 0.01·0.05/1e-6 = 500 (> 11: log law).
        // ln 500 = 6.214608098422191; /0.41 = 15.157580727859003; + 5.2 = 20.357580727859006;
        // u_M = 0.05 · 20.357580727859006 = 1.0178790363929504 m/s.
        let u_m = 1.017_879_036_392_950_4;
        assert!(rel(law.edge_velocity_smooth(0.05, 0.01, 1e-6), u_m) < 1e-15);
        assert!(rel(law.friction_velocity_smooth(u_m, 0.01, 1e-6), 0.05) < 1e-12);
        assert!(rel(law.friction_velocity_smooth(-u_m, 0.01, 1e-6), 0.05) < 1e-12);
        // Viscous sublayer: u_M = 1e-3 m/s, y = 1e-3 m, ν = 1e-6: Re = 1 ≤ y⁺_c² = 122;
        // linear law: u* = √(1e-6 · 1e-3 / 1e-3) = 1e-3 m/s (y⁺ = 1, u⁺ = 1).
        assert!(rel(law.friction_velocity_smooth(1e-3, 1e-3, 1e-6), 1e-3) < 1e-15);
        // Edge in the sublayer: u* = 0.05, δ = 1e-5, ν = 1e-6: y⁺ = 0.5 → u = 0.05·0.5 = 0.025.
        assert!(rel(law.edge_velocity_smooth(0.05, 1e-5, 1e-6), 0.025) < 1e-15);
        assert!(rel(law.edge_velocity_smooth(-0.05, 1e-5, 1e-6), -0.025) < 1e-15);
        // Edge in the log layer: u* = 0.05, δ = 1e-3: y⁺ = 50, ln 50 = 3.912023005428146,
        // /0.41 = 9.541519525434502, + 5.2 → u = 0.05 · 14.741519525434503 = 0.7370759762717.
        assert!(rel(law.edge_velocity_smooth(0.05, 1e-3, 1e-6), 0.737_075_976_271_725_2) < 1e-14);
    }

    #[test]
    fn smooth_zero_and_domain() {
        let law = LogLaw::default();
        assert_eq!(law.friction_velocity_smooth(0.0, 0.01, 1e-6), 0.0);
        assert_eq!(law.friction_velocity_smooth(-0.0, 0.01, 1e-6), 0.0);
        assert_eq!(law.friction_velocity_smooth(1.0, 0.0, 1e-6), 0.0);
        assert_eq!(law.friction_velocity_smooth(1.0, -1.0, 1e-6), 0.0);
        assert_eq!(law.friction_velocity_smooth(1.0, 0.01, 0.0), 0.0);
        assert_eq!(law.edge_velocity_smooth(0.0, 0.01, 1e-6), 0.0);
        assert_eq!(law.edge_velocity_smooth(0.1, 0.0, 1e-6), 0.0);
        assert_eq!(law.smooth_u_plus(0.0), 0.0);
        assert!(law.friction_velocity_smooth(f64::NAN, 0.01, 1e-6).is_nan());
        assert!(law.edge_velocity_smooth(0.1, f64::NAN, 1e-6).is_nan());
    }

    #[test]
    fn smooth_round_trip_over_u_star() {
        let law = LogLaw::default();
        let (y, nu) = (5e-3, 1e-6);
        for i in 0..=400 {
            // u* from 1e-8 to 1e4 m/s: y⁺ from 5e-5 to 5e7, both branches.
            let u_star = 10f64.powf(-8.0 + 12.0 * i as f64 / 400.0);
            let u_m = law.edge_velocity_smooth(u_star, y, nu);
            let back = law.friction_velocity_smooth(u_m, y, nu);
            assert!(rel(back, u_star) < 1e-12, "u* = {u_star:e}: {back:e}");
        }
    }

    #[test]
    fn smooth_continuous_at_the_switch() {
        let law = LogLaw::default();
        let yc = law.sublayer_crossover();
        let (y, nu) = (1e-3, 1e-6);
        // Re = u_M y/ν = y⁺_c² exactly at the switch.
        let u_switch = yc * yc * nu / y;
        let u_star_c = yc * nu / y; // y⁺ = y⁺_c
        for f in [1.0 - 1e-9, 1.0, 1.0 + 1e-9] {
            let us = law.friction_velocity_smooth(u_switch * f, y, nu);
            assert!(rel(us, u_star_c) < 1e-8, "{f}: {us:e}");
        }
        let u_edge_c = law.edge_velocity_smooth(u_star_c, y, nu);
        assert!(rel(u_edge_c, u_switch) < 1e-13);
    }

    #[test]
    fn smooth_random_inputs_finite_and_inverse() {
        let law = LogLaw::default();
        let mut rng = Rng(11);
        for _ in 0..200_000 {
            // 12 orders of magnitude each.
            let u_m = rng.uniform(-1.0, 1.0).signum() * rng.log_uniform(-6.0, 6.0);
            let y = rng.log_uniform(-7.0, 5.0);
            let nu = rng.log_uniform(-9.0, 3.0);
            let us = law.friction_velocity_smooth(u_m, y, nu);
            assert!(us.is_finite() && us > 0.0, "{u_m:e} {y:e} {nu:e}: {us:e}");
            assert!(us <= u_m.abs() || y * us / nu < 1.0);
            // Forward law at y gives back |u_M|.
            let fwd = law.edge_velocity_smooth(us, y, nu);
            assert!(rel(fwd, u_m.abs()) < 1e-12, "{u_m:e} {y:e} {nu:e}: {fwd:e}");
        }
    }

    #[test]
    fn smooth_is_monotone_in_u_m() {
        let law = LogLaw::default();
        let mut last = 0.0;
        for i in 0..=5_000 {
            let u_m = 10f64.powf(-8.0 + 10.0 * i as f64 / 5_000.0);
            let us = law.friction_velocity_smooth(u_m, 2e-3, 1e-6);
            assert!(us > last, "{u_m:e}");
            last = us;
        }
    }

    #[test]
    fn extreme_inputs_never_nan_or_inf() {
        let law = LogLaw::default();
        let vals = [
            f64::MIN_POSITIVE,
            5e-324, // smallest subnormal
            1e-300,
            1e-30,
            1e-6,
            1.0,
            1e6,
            1e30,
            1e300,
            f64::MAX,
        ];
        for &u in &vals {
            for &y in &vals {
                for &nu in &vals {
                    for sign in [1.0, -1.0] {
                        let us = law.friction_velocity_smooth(sign * u, y, nu);
                        assert!(us.is_finite() && us >= 0.0, "{u:e} {y:e} {nu:e}: {us:e}");
                        let ur = law.friction_velocity_rough(sign * u, y, nu);
                        assert!(ur.is_finite() && ur >= 0.0, "{u:e} {y:e} {nu:e}: {ur:e}");
                        assert!(ur <= u);
                        let e = law.edge_velocity_smooth(sign * u, y, nu);
                        assert!(e.is_finite(), "{u:e} {y:e} {nu:e}: {e:e}");
                        let e = law.edge_velocity_rough(sign * u, y, nu);
                        assert!(e.is_finite(), "{u:e} {y:e} {nu:e}: {e:e}");
                    }
                }
            }
        }
    }

    #[test]
    fn rough_hand_computed() {
        let law = LogLaw::default();
        // ξ = 0.01 m, y = 0.05 m: ln(5) = 1.6094379124341003, κD = 0.41·8.5 = 3.485,
        // denominator 5.0944379124341003; u_M = 1 m/s → u* = 0.41/5.0944379124341 =
        // 0.08047992870799436 m/s.
        let us = law.friction_velocity_rough(1.0, 0.05, 0.01);
        assert!(rel(us, 0.080_479_928_707_994_36) < 1e-15, "{us}");
        assert_eq!(law.friction_velocity_rough(-1.0, 0.05, 0.01), us);
        // Forward: u* (ln 5/0.41 + 8.5) = u* · 12.425458323009... = 1.
        assert!(rel(law.edge_velocity_rough(us, 0.05, 0.01), 1.0) < 1e-15);
        // y = ξ: u⁺ = D = 8.5, u* = u_M/8.5.
        assert!(rel(law.friction_velocity_rough(0.85, 0.01, 0.01), 0.1) < 1e-15);
        // Edge at δ = 0.005 m: ln 0.5 = −0.6931471805599453, /0.41 = −1.690602879414501,
        // + 8.5 = 6.809397120585499 → u = 0.1 · 6.8094 = 0.6809397120585499 m/s.
        assert!(rel(law.edge_velocity_rough(0.1, 0.005, 0.01), 0.680_939_712_058_55) < 1e-14);
    }

    #[test]
    fn rough_clamp() {
        let law = LogLaw::default();
        let xi = 0.01;
        // The floor u⁺ = 1 is reached at y = ξ e^{κ(1 − D)} = 0.01 · e^{−3.075} = 4.62e-4 m.
        let y_clamp = xi * (0.41f64 * (1.0 - 8.5)).exp();
        assert!((y_clamp / xi - 0.0462).abs() < 1e-3, "{}", y_clamp / xi);
        assert!((law.rough_u_plus(y_clamp, xi) - 1.0).abs() < 1e-14);
        // Below it, and where the raw denominator is ≤ 0 (y ≤ ξ e^{−κD} = 0.0307 ξ),
        // u* = |u_M|.
        for y in [
            y_clamp,
            0.9 * y_clamp,
            xi * (-0.41f64 * 8.5).exp(),
            1e-5 * xi,
            0.0,
            -1.0,
        ] {
            assert_eq!(law.rough_u_plus(y, xi), 1.0, "{y}");
            assert_eq!(law.friction_velocity_rough(0.3, y, xi), 0.3, "{y}");
            assert_eq!(law.edge_velocity_rough(0.02, y, xi), 0.02, "{y}");
        }
        // Continuous through the clamp.
        let a = law.friction_velocity_rough(0.3, y_clamp * (1.0 + 1e-9), xi);
        assert!((a - 0.3).abs() < 1e-9);
        // The paper's edge particles: δ = 0.25 mm, ξ = 1 cm: raw u⁺ = ln(0.025)/0.41 + 8.5
        // = −3.6889/0.41 + 8.5 = −0.497 < 0 → clamped to 1.
        assert_eq!(law.edge_velocity_rough(0.05, 2.5e-4, 0.01), 0.05);
        // No roughness → 0.
        assert_eq!(law.friction_velocity_rough(1.0, 0.05, 0.0), 0.0);
        assert_eq!(law.edge_velocity_rough(1.0, 0.05, -1.0), 0.0);
        assert_eq!(law.friction_velocity_rough(0.0, 0.05, 0.01), 0.0);
    }

    #[test]
    fn rough_round_trip_and_random() {
        let law = LogLaw::default();
        let mut rng = Rng(12);
        for _ in 0..100_000 {
            let xi = rng.log_uniform(-5.0, 0.0);
            let y = xi * rng.log_uniform(-1.0, 4.0);
            let u_star = rng.log_uniform(-6.0, 2.0);
            let u_m = law.edge_velocity_rough(u_star, y, xi);
            let back = law.friction_velocity_rough(u_m, y, xi);
            assert!(rel(back, u_star) < 1e-14, "{u_star:e} {y:e} {xi:e}");
            // Direct formula of eq. 39 where unclamped.
            let denom = (y / xi).ln() + 0.41 * 8.5;
            if denom > 0.41 {
                assert!(rel(back, 0.41 * u_m / denom) < 1e-13);
            }
        }
    }

    #[test]
    fn wall_k_and_epsilon_hand_computed() {
        // k = 0.05²/√0.09 = 0.0025/0.3 = 0.008333... m²/s².
        assert!(rel(wall_k(0.05, 0.09), 0.0025 / 0.3) < 1e-15);
        assert_eq!(wall_k(0.0, 0.09), 0.0);
        assert_eq!(wall_k(-0.05, 0.09), wall_k(0.05, 0.09));
        // ε = 0.05³/(0.41·0.01) = 1.25e-4/4.1e-3 = 0.030487804878... m²/s³.
        assert!(rel(wall_epsilon(0.05, 0.41, 0.01), 0.030_487_804_878_048_78) < 1e-14);
        assert_eq!(wall_epsilon(-0.05, 0.41, 0.01), wall_epsilon(0.05, 0.41, 0.01));
    }

    #[test]
    fn other_constants_round_trip() {
        let law = LogLaw {
            kappa: 0.4,
            b_smooth: 5.5,
            d_rough: 8.0,
        };
        let yc = law.sublayer_crossover();
        assert!((yc - (yc.ln() / 0.4 + 5.5)).abs() < 1e-12);
        for i in 0..100 {
            let u_star = 10f64.powf(-5.0 + 6.0 * i as f64 / 100.0);
            let u_m = law.edge_velocity_smooth(u_star, 3e-3, 1.5e-6);
            assert!(rel(law.friction_velocity_smooth(u_m, 3e-3, 1.5e-6), u_star) < 1e-12);
        }
    }
}

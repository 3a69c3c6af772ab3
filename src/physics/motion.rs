//! Prescribed wall motions: the wave maker (model.md section 7).
//!
//! A moving wall (edge + dummy particles, model.md section 5) does not feel the fluid's forces:
//! it translates rigidly along `x` by a prescribed displacement `x_w(t)`. This module gives that
//! displacement, its exact time derivative (the wall velocity that enters the continuity and
//! momentum sums) and its second derivative (for diagnostics, e.g. the inertial force on the
//! paddle), for
//!
//! * [`WallMotion::Fixed`]: no motion;
//! * [`WallMotion::Solitary`]: Goring's (1978) piston law for a first-order solitary wave,
//!   the paper's wave maker (eq. 43–48), see [`SolitaryPiston`];
//! * [`WallMotion::Table`]: a measured or externally computed trajectory `(t, x)`, interpolated
//!   by a monotone C¹ cubic (PCHIP), see [`TableMotion`];
//! * [`WallMotion::Sine`]: a regular-wave piston `x = R(t) a sin ω(t − t_s)` with a smooth
//!   start-up ramp, see [`SinePiston`].
//!
//! Conventions shared by every motion: `t` is the simulation clock (s); displacements are
//! measured from the wall's initial position (m), positive towards `+x`; before the motion
//! starts the wall is at rest at displacement 0. Everything here is pure arithmetic: no I/O,
//! no allocation after construction, and all methods take `&self`, so a motion can be shared
//! between threads.

use std::f64::consts::PI;
use std::fmt;

/// Why a wall motion could not be built.
///
/// Every message names the offending parameter and the range it must lie in.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionError {
    /// A scalar parameter is outside its valid range.
    InvalidParameter {
        /// Name of the parameter, as in the constructor's documentation.
        name: &'static str,
        /// The value that was given.
        value: f64,
        /// The valid range, in words (with units).
        valid: &'static str,
    },
    /// A motion table has fewer than two rows.
    TooFewSamples {
        /// Number of rows given.
        count: usize,
    },
    /// A motion table row holds a NaN or an infinity.
    NonFiniteSample {
        /// Zero-based row index.
        index: usize,
        /// The row's time (s).
        t: f64,
        /// The row's position (m).
        x: f64,
    },
    /// A motion table's times are not strictly increasing.
    TimesNotIncreasing {
        /// Zero-based index of the first row whose time is not after the previous row's.
        index: usize,
        /// Time of row `index − 1` (s).
        previous: f64,
        /// Time of row `index` (s).
        current: f64,
    },
    /// Two consecutive table rows are so close in time that the slope between them overflows.
    SlopeOverflow {
        /// Zero-based index of the second row of the pair.
        index: usize,
    },
}

impl fmt::Display for MotionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MotionError::InvalidParameter { name, value, valid } => write!(
                f,
                "invalid wall-motion parameter `{name}` = {value}: it must be {valid}"
            ),
            MotionError::TooFewSamples { count } => write!(
                f,
                "wall-motion table has {count} row(s): at least 2 rows (t, x) are needed"
            ),
            MotionError::NonFiniteSample { index, t, x } => write!(
                f,
                "wall-motion table row {index} (t = {t} s, x = {x} m) is not finite: every \
                 time and position must be a finite number"
            ),
            MotionError::TimesNotIncreasing {
                index,
                previous,
                current,
            } => write!(
                f,
                "wall-motion table times must be strictly increasing: row {index} has \
                 t = {current} s, which is not after row {} (t = {previous} s)",
                index - 1
            ),
            MotionError::SlopeOverflow { index } => write!(
                f,
                "wall-motion table rows {} and {index} are too close in time: the slope \
                 (x_{{k+1}} − x_k)/(t_{{k+1}} − t_k) overflows; it must be a finite number",
                index - 1
            ),
        }
    }
}

impl std::error::Error for MotionError {}

/// Checks that `value` is finite and `lo < value < hi` (bounds exclusive, `None` = unbounded).
fn check_open(
    name: &'static str,
    value: f64,
    lo: Option<f64>,
    hi: Option<f64>,
    valid: &'static str,
) -> Result<f64, MotionError> {
    let ok = value.is_finite() && lo.is_none_or(|l| value > l) && hi.is_none_or(|h| value < h);
    if ok {
        Ok(value)
    } else {
        Err(MotionError::InvalidParameter { name, value, valid })
    }
}

/// A prescribed rigid translation of a wall along x (piston), known in closed form or by table.
///
/// The solver moves every particle of the wall by the same [`displacement`](Self::displacement)
/// and gives them the same [`velocity`](Self::velocity).
#[derive(Debug, Clone, PartialEq)]
pub enum WallMotion {
    /// The wall does not move: displacement, velocity and acceleration are 0 at all times.
    Fixed,
    /// Goring's solitary-wave piston (eq. 43–48).
    Solitary(SolitaryPiston),
    /// A tabulated trajectory, interpolated by a monotone C¹ cubic.
    Table(TableMotion),
    /// A regular-wave (sinusoidal) piston with a smooth start-up ramp.
    Sine(SinePiston),
}

impl WallMotion {
    /// Horizontal displacement from the initial position (m) at simulated time t (s); 0 before
    /// the motion starts.
    pub fn displacement(&self, t: f64) -> f64 {
        match self {
            WallMotion::Fixed => 0.0,
            WallMotion::Solitary(p) => p.displacement(t),
            WallMotion::Table(m) => m.displacement(t),
            WallMotion::Sine(p) => p.displacement(t),
        }
    }

    /// Velocity (m/s) at time t, consistent with displacement (exact derivative, not a finite
    /// difference, where a closed form exists).
    pub fn velocity(&self, t: f64) -> f64 {
        match self {
            WallMotion::Fixed => 0.0,
            WallMotion::Solitary(p) => p.velocity(t),
            WallMotion::Table(m) => m.velocity(t),
            WallMotion::Sine(p) => p.velocity(t),
        }
    }

    /// Acceleration (m/s²) at t (useful for diagnostics).
    pub fn acceleration(&self, t: f64) -> f64 {
        match self {
            WallMotion::Fixed => 0.0,
            WallMotion::Solitary(p) => p.acceleration(t),
            WallMotion::Table(m) => m.acceleration(t),
            WallMotion::Sine(p) => p.acceleration(t),
        }
    }

    /// `true` for [`WallMotion::Fixed`] (the solver may skip moving such a wall).
    pub fn is_fixed(&self) -> bool {
        matches!(self, WallMotion::Fixed)
    }
}

impl From<SolitaryPiston> for WallMotion {
    fn from(p: SolitaryPiston) -> Self {
        WallMotion::Solitary(p)
    }
}

impl From<TableMotion> for WallMotion {
    fn from(m: TableMotion) -> Self {
        WallMotion::Table(m)
    }
}

impl From<SinePiston> for WallMotion {
    fn from(p: SinePiston) -> Self {
        WallMotion::Sine(p)
    }
}

// ---------------------------------------------------------------------------------------------
// Goring's solitary-wave piston
// ---------------------------------------------------------------------------------------------

/// Largest `H/d` accepted by [`SolitaryPiston::new`] (exclusive). The highest solitary wave has
/// `H/d ≈ 0.83`, and the first-order (Boussinesq) wave that Goring's law targets is poor long
/// before that; the implicit law itself is well posed (and its Newton solve globally
/// convergent) for every `H/d < 1`.
pub const MAX_RELATIVE_HEIGHT: f64 = 0.8;

/// Newton iterations allowed when solving the implicit law; the iteration contracts by a
/// factor ≤ H/d per step even far from the root and is quadratic near it, so 4–6 suffice.
const MAX_NEWTON: u32 = 60;

/// The solitary wave whose depth-averaged velocity Goring's piston follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolitaryTheory {
    /// The first-order (Boussinesq, KdV) wave `η = H sech²(K ξ)`, `K = sqrt(3H/(4d³))`,
    /// `C = sqrt(g (d + H))`: Goring's law as the paper uses it (eq. 43–48).
    #[default]
    FirstOrder,
    /// Grimshaw's (1971) third-order wave (as written by Fenton 1972), with `ε = H/d`,
    /// `s = sech(α ξ)`, `q = tanh(α ξ)`:
    ///
    /// ```text
    /// η/d = ε s² − ¾ ε² s² q² + ε³ (⅝ s² q² − 101/80 s⁴ q²)
    /// α d = sqrt(3ε/4) (1 − ⅝ ε + 71/128 ε²)
    /// C²  = g d (1 + ε − ε²/20 − 3ε³/70)
    /// ```
    ///
    /// At H/d = 0.4 it is broader than the first-order wave of the same height (α/K = 0.839)
    /// and holds 8.1 % more water: the first-order piston's stroke is 0.7303 m for H = 0.2 m,
    /// d = 0.5 m, this one's 0.7892 m.
    ThirdOrder,
}

/// Grimshaw's decay rate α (1/m) of the third-order solitary wave of height `height` (m) in
/// still water `depth` (m): α d = sqrt(3ε/4) (1 − 5ε/8 + 71ε²/128), ε = H/d (Fenton 1972);
/// η ≈ H sech²(α ξ) to first order in ε.
pub fn grimshaw_rate(height: f64, depth: f64) -> f64 {
    let e = height / depth;
    (0.75 * e).sqrt() * (1.0 - 0.625 * e + 71.0 / 128.0 * e * e) / depth
}

/// Goring's (1978) piston law for a solitary wave of height `H` in depth `d`
/// (model.md eq. 43–48; references.md section 7), for the first-order wave (the paper's) or
/// Grimshaw's third-order wave ([`SolitaryTheory`]).
///
/// The paddle follows the wave's depth-averaged velocity, `dX/dτ = c η/(d + η)`, which for the
/// first-order wave `η = H sech²(K(x − Cτ))` integrates exactly to the implicit law
///
/// ```text
/// X(τ)  = (H / (K d)) tanh[ K (C τ − X(τ)) ]                  (43)
/// K     = sqrt( 3H / (4 d³) )                                 (44)   [1/m]
/// C     = sqrt( g (d + H) )                                   (45)   [m/s]
/// dX/dτ = C (H/d) A / (1 + (H/d) A),  A = sech²[K (C τ − X)]  (46, 47) [m/s]
/// S     = X(+∞) − X(−∞) = 2H/(K d) = sqrt(16 H d / 3)          (48)   [m]
/// ```
///
/// `X` is centred on mid-stroke (`X(0) = 0`, `X(±∞) = ±S/2`), and `τ = 0` is when the crest
/// leaves the paddle (maximum speed `C (H/d)/(1 + H/d)`).
///
/// **Solving the law.** With the phase `θ = K (C τ − X)` the law becomes
/// `θ + (H/d) tanh θ = K C τ`, `X = (S/2) tanh θ`. Its left side is increasing with slope
/// between 1 and `1 + H/d`, so Newton's method contracts (by at least `H/d < 1` per step)
/// from any start and converges quadratically to round-off in a handful of iterations; it is
/// further safeguarded by the bracket `θ ∈ [K C τ − H/d, K C τ + H/d]`.
///
/// **Clock.** The law runs over `−∞ < τ < ∞`; the piston starts at simulation time `t_s` at
/// `X(τ₀) = −S/2 + tol·S`, i.e. a fraction `tol` of the stroke is skipped. From the law,
/// `τ₀ = (X₀ + atanh(X₀ K d / H)/K)/C`, and `τ = t − t_s + τ₀`. The displacement is
/// `X(τ) − X(τ₀)` (0 at `t_s`, tending to `S (1 − tol)` as `t → ∞`). Before `t_s` the piston
/// is at rest.
///
/// **Start-up jump.** Skipping the fraction `tol` of the stroke means the piston starts with
/// the residual velocity `v₀ = C (H/d) A₀/(1 + (H/d) A₀)`, `A₀ = 4 tol (1 − tol)`, i.e.
/// `v₀ ≈ 4 tol (1 + H/d)` times the peak speed: a velocity jump at `t_s` (an acceleration
/// impulse). In a weakly compressible fluid it sends an acoustic pressure pulse of about
/// `ρ c₀ v₀` from the paddle. For the paper's wave (`H = 0.2 m`, `d = 0.5 m`) and
/// `tol = 10⁻³`, `v₀ = 4.2 mm/s` (0.56 % of the 0.749 m/s peak); with `c₀ ≈ 26 m/s` that is a
/// pulse of about 110 Pa against a hydrostatic 4.9 kPa at the bottom. A smaller `tol` shrinks
/// the jump linearly but lengthens the start-up (the lead time `−τ₀` grows like
/// `ln(1/tol)/(2KC)`). `tol ≈ 5.0·10⁻⁴` starts the paddle half of Goring's nominal duration
/// ([`duration`](Self::duration)) before mid-stroke.
///
/// **Reference trajectory** (`H = 0.2 m`, `d = 0.5 m`, `g = 9.81 m/s²`; computed by this
/// implementation, matching references.md section 7 to all four decimals; `τ` = time from
/// mid-stroke):
///
/// | τ (s)          | −1.5   | −1.0   | −0.75  | −0.5   | −0.25  | 0      | 0.25   | 0.5    | 0.75   | 1.0    | 1.5    |
/// |----------------|--------|--------|--------|--------|--------|--------|--------|--------|--------|--------|--------|
/// | X − X(−∞) (m)  | 0.0003 | 0.0051 | 0.0204 | 0.0711 | 0.1893 | 0.3651 | 0.5410 | 0.6592 | 0.7099 | 0.7252 | 0.7300 |
/// | dX/dt (m/s)    | 0.0017 | 0.0289 | 0.1090 | 0.3231 | 0.6159 | 0.7487 | 0.6159 | 0.3231 | 0.1090 | 0.0289 | 0.0017 |
///
/// Stroke `S = 0.73030 m`, `K = 1.09545 1/m`, `C = 2.62050 m/s`, nominal duration 2.926 s,
/// displaced volume `S d = 2H/K = 0.36515 m²` per unit width.
///
/// **Any profile.** For a wave of permanent form `η(ξ)`, ξ = x − C τ the distance ahead of the
/// crest, the same law `dX/dτ = C η/(d + η)` integrates exactly by quadrature: with the
/// crest's distance from the paddle ξ = C τ − X, `dξ/dτ = C d/(d + η)`, so
///
/// ```text
/// X(ξ) = M(ξ)/d,   τ(ξ) = (ξ + M(ξ)/d)/C,   M(ξ) = ∫₀^ξ η dξ'
/// d²X/dτ² = C² d² η'(ξ)/(d + η)³
/// ```
///
/// For η/d = a₁ s² + a₂ s⁴ + a₃ s⁶ (s = sech θ, θ = α ξ, q = tanh θ) the mass is
/// `α M/d = P(q) = a₁ q + a₂ (q − q³/3) + a₃ (q − ⅔ q³ + q⁵/5)`, and the law is
/// `θ + P(tanh θ) = α C τ`, `X = P(tanh θ)/α`, stroke `S = 2 P(1)/α`; the first-order wave
/// (a₁ = ε, a₂ = a₃ = 0) gives back eq. 43 and 48. Grimshaw's wave has a₁ = ε − ¾ε² + ⅝ε³,
/// a₂ = ¾ε² − 151/80 ε³, a₃ = 101/80 ε³; for the wave above (H = 0.2 m, d = 0.5 m) its stroke
/// is 0.78920 m, α = 0.91880 1/m and C = 2.61042 m/s.
#[derive(Debug, Clone, PartialEq)]
pub struct SolitaryPiston {
    height: f64,
    depth: f64,
    gravity: f64,
    start: f64,
    tolerance: f64,
    /// K, eq. 44 (1/m).
    k: f64,
    /// C, eq. 45 (m/s).
    c: f64,
    /// H/d (-).
    eps: f64,
    /// S/2 = H/(K d) (m).
    half_stroke: f64,
    /// τ₀ (s): law time at the start.
    tau0: f64,
    /// 1 + tanh θ(τ₀) ≈ 2 tol, as computed by the solver (so displacement(t_s) = 0 exactly).
    p0: f64,
    /// The wave the paddle follows.
    theory: SolitaryTheory,
    /// η/d = a₁ s² + a₂ s⁴ + a₃ s⁶ (third order; unused for the first order).
    a: [f64; 3],
    /// X(τ₀) − X(−∞) (m), third order: the travel skipped at the start.
    travel0: f64,
}

impl SolitaryPiston {
    /// Builds Goring's piston for a solitary wave of height `height` = H (m) in still-water
    /// depth `depth` = d (m) under gravity `gravity` = g (m/s²), starting at simulation time
    /// `start` = t_s (s) with a fraction `tolerance` = tol of the stroke already done
    /// (see the type's documentation for the start-up jump that `tol` implies).
    ///
    /// Valid ranges: `H > 0`, `d > 0`, `0 < H/d < 0.8` ([`MAX_RELATIVE_HEIGHT`]), `g > 0`,
    /// `t_s` finite, `0 < tol < 0.5`; all finite.
    ///
    /// # Errors
    /// [`MotionError::InvalidParameter`] naming the first parameter out of its range.
    pub fn new(height: f64, depth: f64, gravity: f64, start: f64, tolerance: f64) -> Result<Self, MotionError> {
        Self::with_theory(SolitaryTheory::FirstOrder, height, depth, gravity, start, tolerance)
    }

    /// [`SolitaryPiston::new`] for the wave of `theory`. For
    /// [`SolitaryTheory::ThirdOrder`], K is Grimshaw's α and C his celerity, and the stroke is
    /// 2 P(1)/α (see the type's documentation).
    ///
    /// # Errors
    /// As [`SolitaryPiston::new`].
    pub fn with_theory(
        theory: SolitaryTheory,
        height: f64,
        depth: f64,
        gravity: f64,
        start: f64,
        tolerance: f64,
    ) -> Result<Self, MotionError> {
        check_open("height", height, Some(0.0), None, "finite and > 0 (m)")?;
        check_open("depth", depth, Some(0.0), None, "finite and > 0 (m)")?;
        check_open(
            "height/depth",
            height / depth,
            Some(0.0),
            Some(MAX_RELATIVE_HEIGHT),
            "in (0, 0.8): H/d beyond 0.8 exceeds the highest solitary wave",
        )?;
        check_open("gravity", gravity, Some(0.0), None, "finite and > 0 (m/s²)")?;
        check_open("start", start, None, None, "a finite time (s)")?;
        check_open(
            "tolerance",
            tolerance,
            Some(0.0),
            Some(0.5),
            "in (0, 0.5): the fraction of the stroke skipped at the start",
        )?;
        let eps = height / depth;
        let k = (3.0 * height / (4.0 * depth * depth * depth)).sqrt(); // eq. 44
        let c = (gravity * (depth + height)).sqrt(); // eq. 45
        let half_stroke = height / (k * depth); // S/2, eq. 48
                                                // tanh θ₀ = X₀/(S/2) = −(1 − 2 tol), so θ₀ = −atanh(1 − 2 tol) = −½ ln((1 − tol)/tol),
                                                // written without the cancellation in 1 − 2 tol.
        let theta0 = -0.5 * ((1.0 - tolerance) / tolerance).ln();
        // τ₀ = (X₀ + atanh(X₀ K d/H)/K)/C = (θ₀ + (H/d) tanh θ₀)/(K C).
        let tau0 = (theta0 + eps * theta0.tanh()) / (k * c);
        let mut piston = SolitaryPiston {
            height,
            depth,
            gravity,
            start,
            tolerance,
            k,
            c,
            eps,
            half_stroke,
            tau0,
            p0: 0.0,
            theory: SolitaryTheory::FirstOrder,
            a: [eps, 0.0, 0.0],
            travel0: 0.0,
        };
        if theory == SolitaryTheory::ThirdOrder {
            let (e2, e3) = (eps * eps, eps * eps * eps);
            piston.theory = theory;
            piston.a = [
                eps - 0.75 * e2 + 0.625 * e3,
                0.75 * e2 - 151.0 / 80.0 * e3,
                101.0 / 80.0 * e3,
            ];
            piston.k = grimshaw_rate(height, depth);
            piston.c = (gravity * depth * (1.0 + eps - 0.05 * e2 - 3.0 / 70.0 * e3)).sqrt();
            piston.half_stroke = piston.mass(1.0) / piston.k;
            // The start: X(τ₀) − X(−∞) = tol·S, i.e. (1 + q₀) R(q₀) = 2 tol P(1), solved by
            // fixed point from the tail's 1 + q₀ ≈ 2 tol P(1)/a₁ (R varies by O(1 + q₀)).
            let want = 2.0 * tolerance * piston.mass(1.0);
            let mut y = want / piston.a[0];
            for _ in 0..MAX_NEWTON {
                let next = want / piston.tail_factor(y - 1.0);
                let done = (next - y).abs() <= 4.0 * f64::EPSILON * y;
                y = next;
                if done {
                    break;
                }
            }
            // θ₀ = atanh(q₀) with 1 + q₀ = y, written without the cancellation in q₀.
            let theta0 = -0.5 * ((2.0 - y) / y).ln();
            piston.tau0 = (theta0 + piston.mass(theta0.tanh())) / (piston.k * piston.c);
            piston.travel0 = piston.travel_at(piston.phase(piston.tau0));
            return Ok(piston);
        }
        piston.p0 = one_plus_tanh(piston.phase(tau0));
        Ok(piston)
    }

    /// The wave the paddle follows.
    pub fn theory(&self) -> SolitaryTheory {
        self.theory
    }

    /// Third order: P(q) = α M/d = b₁ q + b₃ q³ + b₅ q⁵ (-), the wave's mass ahead of its crest
    /// up to phase atanh q, scaled.
    fn mass(&self, q: f64) -> f64 {
        let [a1, a2, a3] = self.a;
        let q2 = q * q;
        q * ((a1 + a2 + a3) - q2 * ((a2 + 2.0 * a3) / 3.0 - q2 * a3 / 5.0))
    }

    /// Third order: R(q) = (P(q) + P(1))/(1 + q), the mass behind phase atanh q over 1 + q,
    /// so that travel is computed without cancellation in the tail (q → −1, R → a₁).
    fn tail_factor(&self, q: f64) -> f64 {
        let [a1, a2, a3] = self.a;
        let (b1, b3, b5) = (a1 + a2 + a3, -(a2 + 2.0 * a3) / 3.0, a3 / 5.0);
        let q2 = q * q;
        b1 + b3 * (q2 - q + 1.0) + b5 * (q2 * q2 - q2 * q + q2 - q + 1.0)
    }

    /// Third order: X − X(−∞) = (1 + q) R(q)/α (m) at phase θ.
    fn travel_at(&self, theta: f64) -> f64 {
        let y = one_plus_tanh(theta);
        y * self.tail_factor(y - 1.0) / self.k
    }

    /// η/d at phase θ (-): a₁ s² + a₂ s⁴ + a₃ s⁶ (third order), ε sech²θ (first).
    fn relative_elevation(&self, theta: f64) -> f64 {
        let s2 = sech2(theta);
        match self.theory {
            SolitaryTheory::FirstOrder => self.eps * s2,
            SolitaryTheory::ThirdOrder => {
                let [a1, a2, a3] = self.a;
                s2 * (a1 + s2 * (a2 + s2 * a3))
            }
        }
    }

    /// Wave height H (m).
    pub fn height(&self) -> f64 {
        self.height
    }

    /// Still-water depth d (m).
    pub fn depth(&self) -> f64 {
        self.depth
    }

    /// Gravity g (m/s²).
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// Simulation time t_s (s) at which the piston starts moving.
    pub fn start(&self) -> f64 {
        self.start
    }

    /// Fraction of the stroke skipped at the start, tol (-).
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// Stroke S = X(+∞) − X(−∞) = 2H/(K d) = sqrt(16 H d / 3) (m), eq. 48.
    pub fn stroke(&self) -> f64 {
        2.0 * self.half_stroke
    }

    /// Wave celerity C = sqrt(g (d + H)) (m/s), eq. 45.
    pub fn celerity(&self) -> f64 {
        self.c
    }

    /// Wave number K = sqrt(3H / (4 d³)) (1/m), eq. 44.
    pub fn wavenumber(&self) -> f64 {
        self.k
    }

    /// Goring's nominal duration of the paddle motion, T = 2 (3.8 + H/d) / (K C) (s).
    ///
    /// This is a conventional length (the piston is then within about 0.05 % of the stroke of
    /// either end); the law itself never stops.
    pub fn duration(&self) -> f64 {
        2.0 * (3.8 + self.eps) / (self.k * self.c)
    }

    /// The simulation time (s) at which τ = 0: mid-stroke, peak paddle speed, the moment the
    /// crest leaves the piston. Equal to `t_s − τ₀ > t_s`.
    pub fn mid_stroke_time(&self) -> f64 {
        self.start - self.tau0
    }

    /// Law time τ₀ < 0 (s) at the start, `τ₀ = (X₀ + atanh(X₀ K d/H)/K)/C` with
    /// `X₀ = −S/2 + tol·S`.
    pub fn start_law_time(&self) -> f64 {
        self.tau0
    }

    /// Peak paddle speed C (H/d)/(1 + H/d) (m/s), reached at mid-stroke (eq. 46 with A = 1).
    pub fn peak_velocity(&self) -> f64 {
        self.c * self.eps / (1.0 + self.eps)
    }

    /// The residual velocity (m/s) at the start, `v₀ = C (H/d) A₀/(1 + (H/d) A₀)` with
    /// `A₀ = 4 tol (1 − tol)` (eq. 46–47 at τ₀): the velocity jumps from 0 to `v₀` at `t_s`
    /// (see the type's documentation for its size and effect). Equal to `velocity(t_s)`.
    pub fn start_velocity(&self) -> f64 {
        self.velocity(self.start)
    }

    /// The limit of [`displacement`](Self::displacement) as t → ∞: `S (1 − tol)` (m).
    pub fn final_displacement(&self) -> f64 {
        match self.theory {
            SolitaryTheory::FirstOrder => self.half_stroke * (2.0 - self.p0),
            SolitaryTheory::ThirdOrder => 2.0 * self.half_stroke - self.travel0,
        }
    }

    /// Law time τ (s) for simulation time t (s): `τ = t − t_s + τ₀` (meaningful for t ≥ t_s).
    pub fn law_time(&self, t: f64) -> f64 {
        (t - self.start) + self.tau0
    }

    /// Phase θ(τ) = K (C τ − X(τ)) (-), the root of `θ + (H/d) tanh θ = K C τ` (eq. 43
    /// rewritten), solved to round-off by safeguarded Newton.
    pub fn phase(&self, tau: f64) -> f64 {
        match self.theory {
            SolitaryTheory::FirstOrder => solve_phase(self.k * self.c * tau, self.eps).0,
            SolitaryTheory::ThirdOrder => self.solve_phase_third_order(self.k * self.c * tau).0,
        }
    }

    /// Third order: solves `θ + P(tanh θ) = rhs` (the law rewritten, see the type's
    /// documentation) by safeguarded Newton. Returns (θ, iterations).
    ///
    /// g' = 1 + η/d ∈ [1, 1 + H/d], so Newton contracts from anywhere as for the first
    /// order; the root lies in [rhs − P(1), rhs + P(1)], kept as a bracket.
    fn solve_phase_third_order(&self, rhs: f64) -> (f64, u32) {
        if !rhs.is_finite() {
            return (rhs, 0);
        }
        let p1 = self.mass(1.0);
        let guess = rhs - p1 * (rhs / (1.0 + self.eps)).tanh();
        bracketed_newton(rhs, guess, (rhs - p1, rhs + p1), |theta| {
            let g = theta + self.mass(theta.tanh()) - rhs;
            (g, 1.0 + self.relative_elevation(theta))
        })
    }

    /// Goring's X(τ) (m), centred on mid-stroke: `X = (S/2) tanh θ`, from −S/2 to S/2 (eq. 43).
    pub fn law_position(&self, tau: f64) -> f64 {
        match self.theory {
            SolitaryTheory::FirstOrder => self.half_stroke * self.phase(tau).tanh(),
            SolitaryTheory::ThirdOrder => self.mass(self.phase(tau).tanh()) / self.k,
        }
    }

    /// X(τ) − X(−∞) = (S/2)(1 + tanh θ) (m), the travel from the law's rest position, computed
    /// without cancellation (accurate to round-off relative to itself even far in the tail).
    pub fn law_travel(&self, tau: f64) -> f64 {
        match self.theory {
            SolitaryTheory::FirstOrder => self.half_stroke * one_plus_tanh(self.phase(tau)),
            SolitaryTheory::ThirdOrder => self.travel_at(self.phase(tau)),
        }
    }

    /// dX/dτ = C (H/d) A / (1 + (H/d) A), A = sech²θ (m/s), eq. 46–47.
    pub fn law_velocity(&self, tau: f64) -> f64 {
        if self.theory == SolitaryTheory::ThirdOrder {
            let e = self.relative_elevation(self.phase(tau));
            return self.c * e / (1.0 + e);
        }
        let a = sech2(self.phase(tau));
        self.c * self.eps * a / (1.0 + self.eps * a)
    }

    /// d²X/dτ² = −2 K C² (H/d) A tanh θ / (1 + (H/d) A)³ (m/s²), the exact derivative of
    /// eq. 46 (using dθ/dτ = K C / (1 + (H/d) A)).
    pub fn law_acceleration(&self, tau: f64) -> f64 {
        let theta = self.phase(tau);
        if self.theory == SolitaryTheory::ThirdOrder {
            // C² d² η'/(d + η)³ with η'/d = −2 α q (a₁ s² + 2 a₂ s⁴ + 3 a₃ s⁶).
            let [a1, a2, a3] = self.a;
            let s2 = sech2(theta);
            let slope = -2.0 * self.k * theta.tanh() * s2 * (a1 + s2 * (2.0 * a2 + s2 * 3.0 * a3));
            let q = 1.0 + self.relative_elevation(theta);
            return self.c * self.c * slope / (q * q * q);
        }
        let a = sech2(theta);
        let q = 1.0 + self.eps * a;
        -2.0 * self.k * self.c * self.c * self.eps * a * theta.tanh() / (q * q * q)
    }

    /// Displacement (m) from the initial position at simulation time t (s):
    /// `X(τ) − X(τ₀)` for t ≥ t_s, 0 before (eq. 43).
    pub fn displacement(&self, t: f64) -> f64 {
        if t < self.start {
            return 0.0;
        }
        match self.theory {
            SolitaryTheory::FirstOrder => self.half_stroke * (one_plus_tanh(self.phase(self.law_time(t))) - self.p0),
            SolitaryTheory::ThirdOrder => self.travel_at(self.phase(self.law_time(t))) - self.travel0,
        }
    }

    /// Velocity (m/s) at simulation time t (s): eq. 46 at τ(t) for t ≥ t_s, 0 before. The
    /// exact derivative of [`displacement`](Self::displacement) for t ≠ t_s; at t_s it jumps
    /// from 0 to [`start_velocity`](Self::start_velocity).
    pub fn velocity(&self, t: f64) -> f64 {
        if t < self.start {
            return 0.0;
        }
        self.law_velocity(self.law_time(t))
    }

    /// Acceleration (m/s²) at simulation time t (s): d²X/dτ² at τ(t) for t ≥ t_s, 0 before
    /// (the start-up jump is an impulse not represented here).
    pub fn acceleration(&self, t: f64) -> f64 {
        if t < self.start {
            return 0.0;
        }
        self.law_acceleration(self.law_time(t))
    }
}

/// 1 + tanh θ = 2 / (1 + e^{−2θ}), accurate for θ → −∞ (where it is ≈ 2 e^{2θ}).
fn one_plus_tanh(theta: f64) -> f64 {
    if theta >= 0.0 {
        1.0 + theta.tanh()
    } else {
        let e = (2.0 * theta).exp();
        2.0 * e / (1.0 + e)
    }
}

/// sech²θ = 4 e^{−2|θ|} / (1 + e^{−2|θ|})², free of overflow for large |θ|.
fn sech2(theta: f64) -> f64 {
    let e = (-2.0 * theta.abs()).exp();
    4.0 * e / ((1.0 + e) * (1.0 + e))
}

/// Solves `θ + eps tanh θ = rhs` for θ (0 ≤ eps < 1). Returns (θ, Newton iterations used).
///
/// g(θ) = θ + eps tanh θ − rhs has 1 ≤ g' ≤ 1 + eps, so a Newton step reduces the error by a
/// factor ≤ eps from anywhere; the root lies in [rhs − eps, rhs + eps], which is kept as a
/// bracket (a step leaving it is replaced by bisection) as a guard against round-off.
fn solve_phase(rhs: f64, eps: f64) -> (f64, u32) {
    if !rhs.is_finite() {
        // ±∞ → ±∞ (tanh → ±1, sech² → 0), NaN → NaN.
        return (rhs, 0);
    }
    // Initial guess: exact to first order both near 0 (rhs/(1+eps)) and for |rhs| ≫ 1
    // (rhs ∓ eps).
    let guess = rhs - eps * (rhs / (1.0 + eps)).tanh();
    bracketed_newton(rhs, guess, (rhs - eps, rhs + eps), |theta| {
        let th = theta.tanh();
        (theta + eps * th - rhs, 1.0 + eps * (1.0 - th * th))
    })
}

/// Newton's method for an increasing g from `guess`, with g and g' from `g_dg`, kept in the
/// bracket `(lo, hi)` around the root (a step leaving it is replaced by bisection, and each
/// iterate narrows it by the sign of g). Stops when g = 0 or a step is below
/// 8 ε_machine max(|rhs|, 1). Returns (θ, iterations used).
fn bracketed_newton(
    rhs: f64,
    guess: f64,
    (mut lo, mut hi): (f64, f64),
    g_dg: impl Fn(f64) -> (f64, f64),
) -> (f64, u32) {
    let mut theta = guess;
    let tol = 8.0 * f64::EPSILON * rhs.abs().max(1.0);
    for it in 1..=MAX_NEWTON {
        let (g, dg) = g_dg(theta);
        if g == 0.0 {
            return (theta, it);
        }
        if g > 0.0 {
            hi = hi.min(theta);
        } else {
            lo = lo.max(theta);
        }
        let mut next = theta - g / dg;
        if next < lo || next > hi {
            next = 0.5 * (lo + hi);
        }
        let step = next - theta;
        theta = next;
        if step.abs() <= tol {
            return (theta, it);
        }
    }
    (theta, MAX_NEWTON)
}

// ---------------------------------------------------------------------------------------------
// Tabulated motion
// ---------------------------------------------------------------------------------------------

/// A tabulated wall trajectory `(t_i, x_i)`, interpolated by a monotone piecewise-cubic Hermite
/// interpolant (PCHIP: Fritsch & Carlson 1980, with the Fritsch–Butland weighted-harmonic-mean
/// slopes and the shape-preserving three-point end slopes, as in SciPy's `PchipInterpolator`).
///
/// The interpolant is C¹, so the wall velocity (its exact derivative) is continuous; it does
/// not overshoot monotone data (no spurious back-and-forth of the paddle) and reproduces
/// linear data exactly. Its second derivative (the acceleration) is piecewise linear and may
/// jump at the samples.
///
/// Conventions: `displacement(t) = x(t) − x(t_first)` (so it is 0 at the first sample, and the
/// table's `x` may be given in any fixed frame), held at 0 before the first sample and at
/// `x_last − x_first` after the last, with velocity and acceleration 0 there. If the table's
/// end slopes are not zero the velocity jumps at the ends: tabulate a trajectory that starts
/// and ends at rest. The times are simulation times (s), the positions metres.
#[derive(Debug, Clone, PartialEq)]
pub struct TableMotion {
    /// Sample times (s), strictly increasing.
    t: Vec<f64>,
    /// Sample positions relative to the first one (m).
    x: Vec<f64>,
    /// Interpolant slopes at the samples (m/s).
    m: Vec<f64>,
}

impl TableMotion {
    /// Builds the interpolant from rows `[t (s), x (m)]`.
    ///
    /// Requires at least 2 rows, every value finite, times strictly increasing, and slopes
    /// between consecutive rows representable (finite).
    ///
    /// # Errors
    /// [`MotionError::TooFewSamples`], [`MotionError::NonFiniteSample`],
    /// [`MotionError::TimesNotIncreasing`] or [`MotionError::SlopeOverflow`], naming the
    /// offending row.
    pub fn new(samples: Vec<[f64; 2]>) -> Result<Self, MotionError> {
        let n = samples.len();
        if n < 2 {
            return Err(MotionError::TooFewSamples { count: n });
        }
        for (index, &[t, x]) in samples.iter().enumerate() {
            if !(t.is_finite() && x.is_finite()) {
                return Err(MotionError::NonFiniteSample { index, t, x });
            }
            if index > 0 {
                let previous = samples[index - 1][0];
                if t <= previous {
                    return Err(MotionError::TimesNotIncreasing {
                        index,
                        previous,
                        current: t,
                    });
                }
            }
        }
        let x_first = samples[0][1];
        let t: Vec<f64> = samples.iter().map(|s| s[0]).collect();
        let x: Vec<f64> = samples.iter().map(|s| s[1] - x_first).collect();
        let mut h = Vec::with_capacity(n - 1);
        let mut delta = Vec::with_capacity(n - 1);
        for k in 0..n - 1 {
            let hk = t[k + 1] - t[k];
            let dk = (x[k + 1] - x[k]) / hk;
            if !(hk.is_finite() && hk > 0.0 && dk.is_finite()) {
                return Err(MotionError::SlopeOverflow { index: k + 1 });
            }
            h.push(hk);
            delta.push(dk);
        }
        let m = pchip_slopes(&h, &delta);
        Ok(TableMotion { t, x, m })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Always `false` (a table has at least 2 samples); present for API symmetry with `len`.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Time of the first sample (s): the motion starts here.
    pub fn start(&self) -> f64 {
        self.t[0]
    }

    /// Time of the last sample (s): the wall stays put after it.
    pub fn end(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// Locates t in the table: Some((k, s, h)) with t_k ≤ t ≤ t_{k+1}, s = (t − t_k)/h ∈ [0, 1],
    /// h = t_{k+1} − t_k; None outside [t_first, t_last] (or for NaN).
    fn locate(&self, t: f64) -> Option<(usize, f64, f64)> {
        let n = self.t.len();
        if !(t >= self.t[0] && t <= self.t[n - 1]) {
            return None;
        }
        let k = (self.t.partition_point(|&tk| tk <= t) - 1).min(n - 2);
        let h = self.t[k + 1] - self.t[k];
        Some((k, ((t - self.t[k]) / h).clamp(0.0, 1.0), h))
    }

    /// Displacement `x(t) − x(t_first)` (m) from the cubic Hermite interpolant
    /// `x = x_k + Δ_k h01(s) + h (m_k h10(s) + m_{k+1} h11(s))` with `s = (t − t_k)/h`,
    /// `h01 = s²(3 − 2s)`, `h10 = s(1 − s)²`, `h11 = s²(s − 1)`; 0 before the first sample,
    /// `x_last − x_first` after the last.
    pub fn displacement(&self, t: f64) -> f64 {
        match self.locate(t) {
            Some((k, s, h)) => {
                let dx = self.x[k + 1] - self.x[k];
                let h01 = s * s * (3.0 - 2.0 * s);
                let h10 = s * (1.0 - s) * (1.0 - s);
                let h11 = s * s * (s - 1.0);
                self.x[k] + dx * h01 + h * (self.m[k] * h10 + self.m[k + 1] * h11)
            }
            None if t > self.t[0] => self.x[self.x.len() - 1],
            None if t <= self.t[0] => 0.0,
            None => f64::NAN,
        }
    }

    /// Velocity (m/s): the exact derivative of the interpolant,
    /// `Δ_k/h · 6s(1 − s) + m_k (1 − s)(1 − 3s) + m_{k+1} s(3s − 2)`; 0 outside the table.
    pub fn velocity(&self, t: f64) -> f64 {
        match self.locate(t) {
            Some((k, s, h)) => {
                let slope = (self.x[k + 1] - self.x[k]) / h;
                slope * 6.0 * s * (1.0 - s)
                    + self.m[k] * (1.0 - s) * (1.0 - 3.0 * s)
                    + self.m[k + 1] * s * (3.0 * s - 2.0)
            }
            None if t.is_nan() => f64::NAN,
            None => 0.0,
        }
    }

    /// Acceleration (m/s²): the interpolant's second derivative,
    /// `[Δ_k/h (6 − 12s) + m_k (6s − 4) + m_{k+1} (6s − 2)]/h`, piecewise linear and possibly
    /// discontinuous at the samples (the right-hand value is returned at a sample); 0 outside.
    pub fn acceleration(&self, t: f64) -> f64 {
        match self.locate(t) {
            Some((k, s, h)) => {
                let slope = (self.x[k + 1] - self.x[k]) / h;
                (slope * (6.0 - 12.0 * s) + self.m[k] * (6.0 * s - 4.0) + self.m[k + 1] * (6.0 * s - 2.0)) / h
            }
            None if t.is_nan() => f64::NAN,
            None => 0.0,
        }
    }
}

/// PCHIP slopes at the n = len(h) + 1 samples from interval widths h and secant slopes delta.
fn pchip_slopes(h: &[f64], delta: &[f64]) -> Vec<f64> {
    let n = h.len() + 1;
    if n == 2 {
        return vec![delta[0], delta[0]];
    }
    let mut m = vec![0.0; n];
    for k in 1..n - 1 {
        let (d0, d1) = (delta[k - 1], delta[k]);
        // Opposite signs or a flat side: a local extremum of the data, slope 0 (monotonicity).
        if d0 == 0.0 || d1 == 0.0 || (d0 > 0.0) != (d1 > 0.0) {
            m[k] = 0.0;
        } else {
            // Fritsch–Butland weighted harmonic mean.
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            m[k] = (w1 + w2) / (w1 / d0 + w2 / d1);
        }
    }
    m[0] = pchip_end_slope(h[0], h[1], delta[0], delta[1]);
    m[n - 1] = pchip_end_slope(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    m
}

/// Shape-preserving three-point end slope (Fritsch & Carlson; Moler, *Numerical Computing with
/// MATLAB*, `pchip`): h0, d0 are the end interval's width and secant, h1, d1 the next one's.
fn pchip_end_slope(h0: f64, h1: f64, d0: f64, d1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if d.signum() != d0.signum() || d0 == 0.0 {
        0.0
    } else if d0.signum() != d1.signum() && d.abs() > 3.0 * d0.abs() {
        3.0 * d0
    } else {
        d
    }
}

// ---------------------------------------------------------------------------------------------
// Regular-wave piston
// ---------------------------------------------------------------------------------------------

/// Default length of the start-up ramp of a [`SinePiston`], in wave periods.
pub const DEFAULT_RAMP_PERIODS: f64 = 2.0;

/// A regular-wave piston: sinusoidal oscillation of amplitude a (stroke 2a) and period T about
/// the initial position, started smoothly (not in the paper; the usual flume practice).
///
/// ```text
/// x(t) = R(s) a sin(ω s),  s = t − t_s ≥ 0,  ω = 2π/T
/// R(s) = ½ (1 − cos(π s / T_r))  for s < T_r,   1 for s ≥ T_r,   T_r = n_r T
/// ẋ(t) = R'(s) a sin(ω s) + R(s) a ω cos(ω s),   R'(s) = (π / 2T_r) sin(π s / T_r)
/// ẍ(t) = R'' a sin ωs + 2 R' a ω cos ωs − R a ω² sin ωs,   R''(s) = (π² / 2T_r²) cos(π s/T_r)
/// ```
///
/// The piston oscillates between −a and +a about where it stood (the mean position does not
/// drift, unlike `a (1 − cos ωs)`), and the cosine ramp over `n_r` periods (default
/// [`DEFAULT_RAMP_PERIODS`] = 2) makes it start at rest with zero acceleration: displacement,
/// velocity and acceleration are all continuous at t_s. With an integer `n_r` the
/// acceleration is also continuous at the end of the ramp (there sin ωT_r = 0). `n_r = 0`
/// gives the bare sine, whose velocity jumps from 0 to aω at t_s.
///
/// Linear wave-maker theory (Biésel; Dean & Dalrymple §6.3) relates the stroke 2a to the
/// far-field wave height; that transfer function is the caller's business.
#[derive(Debug, Clone, PartialEq)]
pub struct SinePiston {
    amplitude: f64,
    period: f64,
    start: f64,
    ramp_periods: f64,
}

impl SinePiston {
    /// A piston of amplitude `amplitude` = a (m; half the stroke; any finite value, negative
    /// starts the motion towards −x), period `period` = T (s, finite, > 0), starting at
    /// simulation time `start` = t_s (s, finite), with the default ramp of 2 periods.
    ///
    /// # Errors
    /// [`MotionError::InvalidParameter`] naming the first parameter out of its range.
    pub fn new(amplitude: f64, period: f64, start: f64) -> Result<Self, MotionError> {
        check_open("amplitude", amplitude, None, None, "a finite length (m)")?;
        check_open("period", period, Some(0.0), None, "finite and > 0 (s)")?;
        check_open("start", start, None, None, "a finite time (s)")?;
        Ok(SinePiston {
            amplitude,
            period,
            start,
            ramp_periods: DEFAULT_RAMP_PERIODS,
        })
    }

    /// The same piston with a start-up ramp of `ramp_periods` = n_r periods (finite, ≥ 0;
    /// 0 = no ramp, velocity jump aω at t_s).
    ///
    /// # Errors
    /// [`MotionError::InvalidParameter`] for `ramp_periods` if it is negative or not finite.
    pub fn with_ramp(mut self, ramp_periods: f64) -> Result<Self, MotionError> {
        if !(ramp_periods.is_finite() && ramp_periods >= 0.0) {
            return Err(MotionError::InvalidParameter {
                name: "ramp_periods",
                value: ramp_periods,
                valid: "finite and ≥ 0 (wave periods; 0 = no ramp)",
            });
        }
        self.ramp_periods = ramp_periods;
        Ok(self)
    }

    /// Amplitude a (m); the stroke is 2|a|.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// Period T (s).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Angular frequency ω = 2π/T (rad/s).
    pub fn angular_frequency(&self) -> f64 {
        2.0 * PI / self.period
    }

    /// Start time t_s (s).
    pub fn start(&self) -> f64 {
        self.start
    }

    /// Ramp length in periods n_r (-).
    pub fn ramp_periods(&self) -> f64 {
        self.ramp_periods
    }

    /// Ramp duration T_r = n_r T (s).
    pub fn ramp_duration(&self) -> f64 {
        self.ramp_periods * self.period
    }

    /// The ramp R(s) and its first two derivatives (1/s, 1/s²) at s = t − t_s ≥ 0.
    fn ramp(&self, s: f64) -> (f64, f64, f64) {
        let tr = self.ramp_duration();
        if s >= tr {
            (1.0, 0.0, 0.0)
        } else {
            let w = PI / tr;
            let (sn, cs) = (w * s).sin_cos();
            (0.5 * (1.0 - cs), 0.5 * w * sn, 0.5 * w * w * cs)
        }
    }

    /// Displacement x = R(s) a sin(ω s) (m), s = t − t_s; 0 before t_s.
    pub fn displacement(&self, t: f64) -> f64 {
        let s = t - self.start;
        if s < 0.0 {
            return 0.0;
        }
        let (r, _, _) = self.ramp(s);
        r * self.amplitude * (self.angular_frequency() * s).sin()
    }

    /// Velocity ẋ = R' a sin ωs + R a ω cos ωs (m/s), the exact derivative; 0 before t_s.
    pub fn velocity(&self, t: f64) -> f64 {
        let s = t - self.start;
        if s < 0.0 {
            return 0.0;
        }
        let w = self.angular_frequency();
        let (r, r1, _) = self.ramp(s);
        let (sn, cs) = (w * s).sin_cos();
        self.amplitude * (r1 * sn + r * w * cs)
    }

    /// Acceleration ẍ = R'' a sin ωs + 2R' a ω cos ωs − R a ω² sin ωs (m/s²); 0 before t_s.
    pub fn acceleration(&self, t: f64) -> f64 {
        let s = t - self.start;
        if s < 0.0 {
            return 0.0;
        }
        let w = self.angular_frequency();
        let (r, r1, r2) = self.ramp(s);
        let (sn, cs) = (w * s).sin_cos();
        self.amplitude * (r2 * sn + 2.0 * r1 * w * cs - r * w * w * sn)
    }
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
        /// Uniform in [lo, hi).
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            lo + (hi - lo) * u
        }
    }

    fn paper_piston(t_s: f64, tol: f64) -> SolitaryPiston {
        SolitaryPiston::new(0.2, 0.5, 9.81, t_s, tol).unwrap()
    }

    /// Grimshaw's third-order η (m) at distance ξ (m) from the crest, written as Fenton
    /// writes it (in s and q, not in the piston's powers of s²).
    fn grimshaw_elevation(h: f64, d: f64, xi: f64) -> f64 {
        let e = h / d;
        let alpha = (0.75 * e).sqrt() * (1.0 - 0.625 * e + 71.0 / 128.0 * e * e) / d;
        let (s, q) = (1.0 / (alpha * xi).cosh(), (alpha * xi).tanh());
        let (s2, q2) = (s * s, q * q);
        d * (e * s2 - 0.75 * e * e * s2 * q2 + e * e * e * (0.625 * s2 * q2 - 101.0 / 80.0 * s2 * s2 * q2))
    }

    #[test]
    fn third_order_piston_follows_grimshaws_wave() {
        let (h, d, g) = (0.2, 0.5, 9.81);
        let p = SolitaryPiston::with_theory(SolitaryTheory::ThirdOrder, h, d, g, 0.3, 1e-4).unwrap();
        assert_eq!(p.theory(), SolitaryTheory::ThirdOrder);
        // Grimshaw's celerity and α (Fenton 1972).
        let e: f64 = 0.4;
        assert!((p.celerity() - (g * d * (1.0 + e - e * e / 20.0 - 3.0 * e.powi(3) / 70.0)).sqrt()).abs() < 1e-12);
        assert!((p.wavenumber() - 0.918_804_590).abs() < 1e-8, "α {}", p.wavenumber());
        // The stroke is the wave's volume over d, by quadrature of η (Simpson, ξ in ±40/α).
        let n = 20_000;
        let (a, b) = (-40.0 / p.wavenumber(), 40.0 / p.wavenumber());
        let step = (b - a) / n as f64;
        let volume: f64 = (0..=n)
            .map(|i| {
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * grimshaw_elevation(h, d, a + i as f64 * step)
            })
            .sum::<f64>()
            * step
            / 3.0;
        assert!(
            (p.stroke() - volume / d).abs() < 1e-9,
            "stroke {} vs {}",
            p.stroke(),
            volume / d
        );
        assert!((p.stroke() - 0.789_199_366).abs() < 1e-8);
        // At every time the paddle moves at C η/(d + η), η taken at the crest's distance
        // ξ = C τ − X(τ) from it, and its acceleration is the derivative of that velocity.
        let c = p.celerity();
        for t in [0.35, 0.8, 1.2, 1.5, 1.8, 2.1, 2.5, 3.0, 4.0] {
            let tau = p.law_time(t);
            let xi = c * tau - p.law_position(tau);
            let eta = grimshaw_elevation(h, d, xi);
            let want = c * eta / (d + eta);
            assert!(
                (p.velocity(t) - want).abs() < 1e-12,
                "t {t}: {} vs {want}",
                p.velocity(t)
            );
            let dt = 1e-5;
            let fd = (p.displacement(t + dt) - p.displacement(t - dt)) / (2.0 * dt);
            assert!(
                (fd - p.velocity(t)).abs() < 1e-8,
                "t {t}: dX/dt {fd} vs {}",
                p.velocity(t)
            );
            let fa = (p.velocity(t + dt) - p.velocity(t - dt)) / (2.0 * dt);
            assert!(
                (fa - p.acceleration(t)).abs() < 1e-6,
                "t {t}: {fa} vs {}",
                p.acceleration(t)
            );
        }
        // It starts at rest, tol·S along the stroke, and ends S(1 − tol) away.
        assert_eq!(p.displacement(0.3), 0.0);
        assert!((p.law_travel(p.start_law_time()) - 1e-4 * p.stroke()).abs() < 1e-12 * p.stroke());
        assert!((p.displacement(60.0) - p.final_displacement()).abs() < 1e-9);
        assert!((p.final_displacement() - p.stroke() * (1.0 - 1e-4)).abs() < 1e-12);
        // The peak speed is at mid-stroke, C ε/(1 + ε) as for the first order (η(0) = H).
        let tm = p.mid_stroke_time();
        assert!((p.velocity(tm) - p.peak_velocity()).abs() < 1e-12);
        assert!((p.law_position(0.0)).abs() < 1e-12);
    }

    #[test]
    fn third_order_piston_tends_to_goring_for_small_waves() {
        // Grimshaw's corrections vanish with ε: the strokes differ by O(ε) relative.
        let (d, g) = (0.5, 9.81);
        for e in [0.01, 0.05] {
            let first = SolitaryPiston::new(e * d, d, g, 0.0, 1e-4).unwrap();
            let third = SolitaryPiston::with_theory(SolitaryTheory::ThirdOrder, e * d, d, g, 0.0, 1e-4).unwrap();
            let rel = third.stroke() / first.stroke() - 1.0;
            // S₃/S₁ = P(1) K/(ε α) = (1 − ε/4)/(1 − 5ε/8) + O(ε²) = 1 + 3ε/8 + O(ε²).
            assert!((rel - 3.0 * e / 8.0).abs() < e * e, "ε {e}: S₃/S₁ − 1 = {rel}");
        }
    }

    /// Composite Simpson's rule of f over [a, b] with n (even) intervals.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let mut sum = f(a) + f(b);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            sum += w * f(a + i as f64 * h);
        }
        sum * h / 3.0
    }

    // ---- Goring: constants --------------------------------------------------------------

    #[test]
    fn goring_constants_match_reference() {
        let p = paper_piston(0.0, 1e-3);
        // K = sqrt(3·0.2/(4·0.125)) = sqrt(1.2) = 1.095445; C = sqrt(9.81·0.7) = 2.620496.
        assert!((p.wavenumber() - 1.2f64.sqrt()).abs() < 1e-15);
        assert!((p.celerity() - (9.81f64 * 0.7).sqrt()).abs() < 1e-15);
        // S = sqrt(16·0.2·0.5/3) = 0.730297 = 2H/(Kd).
        assert!((p.stroke() - (16.0f64 * 0.2 * 0.5 / 3.0).sqrt()).abs() < 1e-15);
        assert!((p.stroke() - 0.7303).abs() < 0.5e-4);
        // Peak speed C ε/(1+ε) = 2.620496·0.4/1.4 = 0.748713.
        assert!((p.peak_velocity() - 0.7487).abs() < 0.5e-4);
        assert!((p.velocity(p.mid_stroke_time()) - p.peak_velocity()).abs() < 1e-15);
        // Nominal duration 2·4.2/(K C) = 2.926 s.
        assert!((p.duration() - 2.926).abs() < 0.5e-3);
    }

    #[test]
    fn goring_reference_table() {
        // tol = 1e-5 starts the piston 2.15 s before mid-stroke, before the table's first τ.
        let p = paper_piston(0.3, 1e-5);
        assert!(p.start_law_time() < -1.5);
        let tau = [-1.5, -1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0, 1.5];
        let x_ref = [
            0.0003, 0.0051, 0.0204, 0.0711, 0.1893, 0.3651, 0.5410, 0.6592, 0.7099, 0.7252, 0.7300,
        ];
        let v_ref = [
            0.0017, 0.0289, 0.1090, 0.3231, 0.6159, 0.7487, 0.6159, 0.3231, 0.1090, 0.0289, 0.0017,
        ];
        let tol_s = p.tolerance() * p.stroke(); // X(τ₀) − X(−∞)
        for i in 0..tau.len() {
            // In the law frame...
            let x = p.law_travel(tau[i]);
            let v = p.law_velocity(tau[i]);
            // ±1 in the 4th decimal (the table is rounded: allow 0.5e-4 + 1e-4).
            assert!((x - x_ref[i]).abs() <= 1.5e-4, "τ = {}: X = {x}", tau[i]);
            assert!((v - v_ref[i]).abs() <= 1.5e-4, "τ = {}: V = {v}", tau[i]);
            // Rounded to 4 decimals it is the table (in fact exact, not only ±1).
            assert_eq!((x * 1e4).round(), (x_ref[i] * 1e4).round(), "τ = {}", tau[i]);
            assert_eq!((v * 1e4).round(), (v_ref[i] * 1e4).round(), "τ = {}", tau[i]);
            // ...and through the simulation clock.
            let t = p.mid_stroke_time() + tau[i];
            assert!((p.displacement(t) + tol_s - x).abs() < 1e-13, "τ = {}", tau[i]);
            assert!((p.velocity(t) - v).abs() < 1e-13);
            // Centred position.
            assert!((p.law_position(tau[i]) + 0.5 * p.stroke() - x).abs() < 1e-15);
        }
    }

    #[test]
    fn goring_implicit_residual_is_round_off() {
        let mut rng = Rng(1);
        for &(h, d) in &[(0.2, 0.5), (0.01, 1.0), (0.39, 0.5), (1.0, 10.0), (0.047, 0.06)] {
            let p = SolitaryPiston::new(h, d, 9.81, 0.0, 1e-4).unwrap();
            let (k, c, a) = (p.wavenumber(), p.celerity(), 0.5 * p.stroke());
            for _ in 0..20_000 {
                let tau = rng.uniform(-3.0, 3.0) * p.duration();
                let x = p.law_position(tau);
                // eq. 43: X = (H/(K d)) tanh(K (C τ − X))
                let r = x - (h / (k * d)) * (k * (c * tau - x)).tanh();
                assert!(r.abs() <= 1e-13 * p.stroke(), "H={h} d={d} τ={tau}: r={r:e}");
                assert!(x.abs() <= a);
            }
        }
    }

    #[test]
    fn goring_newton_converges_fast_everywhere() {
        let mut rng = Rng(2);
        let mut worst = 0;
        for _ in 0..100_000 {
            let eps = rng.uniform(1e-6, MAX_RELATIVE_HEIGHT);
            let rhs = rng.uniform(-1.0, 1.0) * 10f64.powf(rng.uniform(-8.0, 12.0));
            let (theta, it) = solve_phase(rhs, eps);
            worst = worst.max(it);
            let g = theta + eps * theta.tanh() - rhs;
            assert!(g.abs() <= 4.0 * f64::EPSILON * rhs.abs().max(1.0), "{rhs} {eps} {g:e}");
        }
        assert!(worst <= 6, "worst Newton count {worst}");
        assert_eq!(solve_phase(f64::INFINITY, 0.4).0, f64::INFINITY);
        assert_eq!(solve_phase(f64::NEG_INFINITY, 0.4).0, f64::NEG_INFINITY);
        assert!(solve_phase(f64::NAN, 0.4).0.is_nan());
    }

    #[test]
    fn goring_velocity_is_derivative_of_displacement() {
        let p = paper_piston(0.5, 1e-3);
        let h = 1e-5;
        let mut rng = Rng(3);
        let t_end = p.mid_stroke_time() + p.duration();
        for _ in 0..5_000 {
            let t = rng.uniform(p.start() + 2.0 * h, t_end);
            let fd = (p.displacement(t + h) - p.displacement(t - h)) / (2.0 * h);
            assert!((p.velocity(t) - fd).abs() < 1e-7, "t = {t}");
            let fa = (p.velocity(t + h) - p.velocity(t - h)) / (2.0 * h);
            assert!((p.acceleration(t) - fa).abs() < 1e-6, "t = {t}");
        }
    }

    #[test]
    fn goring_start_and_rest() {
        let tol = 1e-3;
        let p = paper_piston(0.7, tol);
        // At rest before the start.
        for &t in &[-1e9, -1.0, 0.0, 0.7 - 1e-12] {
            assert_eq!(p.displacement(t), 0.0);
            assert_eq!(p.velocity(t), 0.0);
            assert_eq!(p.acceleration(t), 0.0);
        }
        assert_eq!(p.displacement(f64::NEG_INFINITY), 0.0);
        // Starts at 0, a fraction tol of the stroke from X(−∞).
        assert_eq!(p.displacement(0.7), 0.0);
        let tau0 = p.start_law_time();
        assert!(tau0 < 0.0);
        assert!((p.law_travel(tau0) - tol * p.stroke()).abs() < 1e-15);
        // τ₀ from the analytic formula in the brief: (X₀ + atanh(X₀ K d/H)/K)/C.
        let x0 = -0.5 * p.stroke() + tol * p.stroke();
        let (k, c) = (p.wavenumber(), p.celerity());
        let tau0_brief = (x0 + (x0 * k * 0.5 / 0.2).atanh() / k) / c;
        assert!((tau0 - tau0_brief).abs() < 1e-12);
        assert!((p.mid_stroke_time() - (0.7 - tau0)).abs() < 1e-15);
        // Residual velocity: C ε A₀/(1 + ε A₀), A₀ = 4 tol (1 − tol).
        let a0 = 4.0 * tol * (1.0 - tol);
        let v0 = c * 0.4 * a0 / (1.0 + 0.4 * a0);
        assert!((p.start_velocity() - v0).abs() < 1e-15);
        // ≈ 4.2 mm/s, 0.56 % of the peak, as documented.
        assert!((p.start_velocity() - 4.2e-3).abs() < 0.05e-3);
        assert!((p.start_velocity() / p.peak_velocity() - 0.0056).abs() < 0.0001);
        // Tends to S (1 − tol).
        let fin = p.final_displacement();
        assert!((fin - p.stroke() * (1.0 - tol)).abs() < 1e-15);
        assert!((p.displacement(1e6) - fin).abs() < 1e-15);
        assert_eq!(p.displacement(f64::INFINITY), fin);
        assert_eq!(p.velocity(f64::INFINITY), 0.0);
        // Monotone.
        let mut last = 0.0;
        for i in 0..10_000 {
            let x = p.displacement(0.7 + i as f64 * 1e-3);
            assert!(x >= last);
            last = x;
        }
    }

    #[test]
    fn goring_nominal_tolerance() {
        // tol ≈ 5.0e-4 starts the paddle half the nominal duration before mid-stroke.
        let p = paper_piston(0.0, 5.0e-4);
        let lead = p.mid_stroke_time() - p.start();
        assert!((lead / (0.5 * p.duration()) - 1.0).abs() < 2e-3, "{lead}");
    }

    #[test]
    fn goring_displaced_volume() {
        let p = paper_piston(0.0, 1e-3);
        let d = p.depth();
        // Whole law: ∫ d Ẋ dτ over (−∞, ∞) = S d = 2H/K = 0.3651 m².
        let vol = simpson(|tau| d * p.law_velocity(tau), -20.0, 20.0, 40_000);
        assert!((vol - p.stroke() * d).abs() < 1e-12, "{vol}");
        assert!((vol - 2.0 * 0.2 / p.wavenumber()).abs() < 1e-12);
        assert!((vol - 0.3651).abs() < 0.5e-4);
        // Simulated part: ∫_{t_s}^{∞} Ẋ dt = S (1 − tol).
        let trav = simpson(|t| p.velocity(t), 0.0, 40.0, 80_000);
        assert!((trav - p.final_displacement()).abs() < 1e-12, "{trav}");
    }

    #[test]
    fn goring_symmetry() {
        let p = paper_piston(0.0, 1e-3);
        for i in 0..200 {
            let tau = i as f64 * 0.01;
            assert!((p.law_position(tau) + p.law_position(-tau)).abs() < 1e-15);
            assert!((p.law_velocity(tau) - p.law_velocity(-tau)).abs() < 1e-15);
            assert!((p.law_acceleration(tau) + p.law_acceleration(-tau)).abs() < 1e-14);
        }
        assert!(p.law_acceleration(-0.3) > 0.0 && p.law_acceleration(0.3) < 0.0);
    }

    #[test]
    fn goring_rejects_bad_parameters() {
        let bad = [
            (0.0, 0.5, 9.81, 0.0, 1e-3, "height"),
            (-0.1, 0.5, 9.81, 0.0, 1e-3, "height"),
            (f64::NAN, 0.5, 9.81, 0.0, 1e-3, "height"),
            (0.2, 0.0, 9.81, 0.0, 1e-3, "depth"),
            (0.2, f64::INFINITY, 9.81, 0.0, 1e-3, "depth"),
            (0.4, 0.5, 9.81, 0.0, 1e-3, "height/depth"),
            (0.2, 0.5, 0.0, 0.0, 1e-3, "gravity"),
            (0.2, 0.5, 9.81, f64::NAN, 1e-3, "start"),
            (0.2, 0.5, 9.81, 0.0, 0.0, "tolerance"),
            (0.2, 0.5, 9.81, 0.0, 0.5, "tolerance"),
            (0.2, 0.5, 9.81, 0.0, -1e-3, "tolerance"),
        ];
        for &(h, d, g, ts, tol, name) in &bad {
            match SolitaryPiston::new(h, d, g, ts, tol) {
                Err(e @ MotionError::InvalidParameter { name: n, .. }) => {
                    assert_eq!(n, name);
                    let msg = e.to_string();
                    assert!(msg.contains(name) && msg.contains("must be"), "{msg}");
                }
                other => panic!("{name}: expected an error, got {other:?}"),
            }
        }
        assert!(SolitaryPiston::new(0.39, 0.5, 9.81, 0.0, 0.49).is_ok());
    }

    // ---- Table --------------------------------------------------------------------------

    #[test]
    fn table_linear_data_exact() {
        let rows: Vec<[f64; 2]> = (0..20)
            .map(|i| {
                let t = 1.0 + 0.1 * i as f64 + 0.03 * (i % 3) as f64; // non-uniform
                [t, 2.0 + 0.37 * t]
            })
            .collect();
        let m = TableMotion::new(rows.clone()).unwrap();
        let x0 = rows[0][1];
        let mut rng = Rng(4);
        for _ in 0..2_000 {
            let t = rng.uniform(rows[0][0], rows[19][0]);
            assert!((m.displacement(t) - (2.0 + 0.37 * t - x0)).abs() < 1e-14, "{t}");
            assert!((m.velocity(t) - 0.37).abs() < 1e-13, "{t}");
            assert!(m.acceleration(t).abs() < 1e-11, "{t}");
        }
        // Two rows: a straight line.
        let two = TableMotion::new(vec![[0.0, 1.0], [2.0, 2.0]]).unwrap();
        assert!((two.displacement(0.5) - 0.25).abs() < 1e-15);
        assert!((two.velocity(1.7) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn table_reproduces_smooth_function() {
        /// Max errors of position and velocity of a table of f sampled every dt on [0, 5],
        /// measured on [0.5, 4.5] (away from the one-sided end slopes).
        fn errs(f: &dyn Fn(f64) -> f64, df: &dyn Fn(f64) -> f64, dt: f64) -> (f64, f64) {
            let n = (5.0 / dt).round() as usize;
            let rows: Vec<[f64; 2]> = (0..=n).map(|i| [i as f64 * dt, f(i as f64 * dt)]).collect();
            let m = TableMotion::new(rows).unwrap();
            let (mut ex, mut ev) = (0.0f64, 0.0f64);
            for j in 0..=10_000 {
                let t = 0.5 + 4.0 * j as f64 / 10_000.0;
                ex = ex.max((m.displacement(t) - (f(t) - f(0.0))).abs());
                ev = ev.max((m.velocity(t) - df(t)).abs());
            }
            (ex, ev)
        }
        // Monotone data, x = t + 0.3 sin t: the Fritsch–Butland slopes are 2nd-order accurate,
        // so the position converges at 3rd order and the velocity at 2nd.
        let f = |t: f64| t + 0.3 * t.sin();
        let df = |t: f64| 1.0 + 0.3 * t.cos();
        let (ex1, ev1) = errs(&f, &df, 0.02);
        let (ex2, ev2) = errs(&f, &df, 0.01);
        assert!(ex1 < 1e-6 && ev1 < 1e-4, "{ex1:e} {ev1:e}");
        assert!(ex2 < ex1 / 6.0, "{ex1:e} {ex2:e}");
        assert!(ev2 < ev1 / 3.5, "{ev1:e} {ev2:e}");
        // Data with extrema, x = 0.1 sin 2t + 0.05 t²: at a sampled extremum PCHIP sets the
        // slope to 0 (that is what keeps it from overshooting), so there the velocity error is
        // O(h) (~ |ẍ| h) and the position error O(h²).
        let f = |t: f64| 0.1 * (2.0 * t).sin() + 0.05 * t * t;
        let df = |t: f64| 0.2 * (2.0 * t).cos() + 0.1 * t;
        let (ex, ev) = errs(&f, &df, 0.01);
        assert!(ex < 5e-6 && ev < 2e-3, "{ex:e} {ev:e}");
        let (ex, ev) = errs(&f, &df, 0.001);
        assert!(ex < 5e-8 && ev < 2e-4, "{ex:e} {ev:e}");
        // The velocity is the interpolant's own derivative.
        let rows: Vec<[f64; 2]> = (0..=500).map(|i| [i as f64 * 0.01, f(i as f64 * 0.01)]).collect();
        let m = TableMotion::new(rows).unwrap();
        let h = 1e-6;
        for j in 1..4_000 {
            let t = 0.001 + j as f64 * 0.00123;
            let fd = (m.displacement(t + h) - m.displacement(t - h)) / (2.0 * h);
            assert!((m.velocity(t) - fd).abs() < 1e-7, "{t}");
        }
    }

    #[test]
    fn table_of_goring_trajectory() {
        // A Goring trajectory tabulated every 10 ms (as from a paddle controller) is
        // reproduced to < 0.1 mm and < 1 mm/s by the table motion.
        let p = paper_piston(0.0, 1e-4);
        let t_end = p.mid_stroke_time() + 3.0;
        let n = (t_end / 0.01).ceil() as usize;
        let rows: Vec<[f64; 2]> = (0..=n)
            .map(|i| {
                let t = i as f64 * 0.01;
                [t, p.displacement(t)]
            })
            .collect();
        let m = TableMotion::new(rows).unwrap();
        let (mut ex, mut ev) = (0.0f64, 0.0f64);
        for j in 0..20_000 {
            let t = 0.005 + j as f64 * (n as f64 * 0.01 - 0.01) / 20_000.0;
            ex = ex.max((m.displacement(t) - p.displacement(t)).abs());
            ev = ev.max((m.velocity(t) - p.velocity(t)).abs());
        }
        assert!(ex < 1e-6 && ev < 1e-4, "{ex:e} {ev:e}");
    }

    #[test]
    fn table_velocity_is_continuous_and_monotone() {
        // A step-like monotone table: PCHIP must not overshoot.
        let rows = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.1, 0.5],
            [1.2, 1.0],
            [2.0, 1.0],
            [3.0, 1.05],
            [3.5, 2.0],
        ];
        let m = TableMotion::new(rows.clone()).unwrap();
        let mut last = m.displacement(0.0);
        for i in 0..=35_000 {
            let t = i as f64 * 1e-4;
            let x = m.displacement(t);
            assert!(x >= last - 1e-15 && (0.0..=2.0).contains(&x), "{t} {x}");
            assert!(m.velocity(t) >= -1e-15);
            last = x;
        }
        // C¹ at the interior samples.
        for r in &rows[1..rows.len() - 1] {
            let t = r[0];
            let (vl, vr) = (m.velocity(t - 1e-10), m.velocity(t + 1e-10));
            assert!((vl - vr).abs() < 1e-7, "{t}: {vl} {vr}");
            assert!((m.displacement(t) - r[1]).abs() < 1e-15);
        }
    }

    #[test]
    fn table_outside_range_and_offset() {
        let m = TableMotion::new(vec![[1.0, 3.0], [2.0, 3.5], [3.0, 5.0]]).unwrap();
        assert_eq!(m.len(), 3);
        assert!(!m.is_empty());
        assert_eq!((m.start(), m.end()), (1.0, 3.0));
        // Relative to the first sample, held outside.
        assert_eq!(m.displacement(1.0), 0.0);
        assert_eq!(m.displacement(0.0), 0.0);
        assert_eq!(m.displacement(f64::NEG_INFINITY), 0.0);
        assert!((m.displacement(3.0) - 2.0).abs() < 1e-15);
        assert_eq!(m.displacement(10.0), 2.0);
        assert_eq!(m.velocity(0.5), 0.0);
        assert_eq!(m.velocity(3.5), 0.0);
        assert_eq!(m.acceleration(3.5), 0.0);
        assert!(m.displacement(f64::NAN).is_nan());
        assert!(m.velocity(f64::NAN).is_nan());
    }

    #[test]
    fn table_rejects_bad_input() {
        assert_eq!(
            TableMotion::new(vec![[0.0, 0.0]]),
            Err(MotionError::TooFewSamples { count: 1 })
        );
        assert_eq!(TableMotion::new(vec![]), Err(MotionError::TooFewSamples { count: 0 }));
        assert!(matches!(
            TableMotion::new(vec![[0.0, 0.0], [1.0, f64::NAN]]),
            Err(MotionError::NonFiniteSample { index: 1, .. })
        ));
        assert!(matches!(
            TableMotion::new(vec![[f64::INFINITY, 0.0], [1.0, 0.0]]),
            Err(MotionError::NonFiniteSample { index: 0, .. })
        ));
        let e = TableMotion::new(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]).unwrap_err();
        assert_eq!(
            e,
            MotionError::TimesNotIncreasing {
                index: 2,
                previous: 1.0,
                current: 1.0
            }
        );
        assert!(e.to_string().contains("strictly increasing"));
        assert!(matches!(
            TableMotion::new(vec![[0.0, -1e300], [1e-300, 1e300]]),
            Err(MotionError::SlopeOverflow { index: 1 })
        ));
    }

    // ---- Sine ---------------------------------------------------------------------------

    #[test]
    fn sine_smooth_start_and_steady_state() {
        let (a, period, ts) = (0.05, 1.5, 0.2);
        let p = SinePiston::new(a, period, ts).unwrap();
        assert_eq!(p.ramp_periods(), 2.0);
        let w = 2.0 * PI / period;
        assert!((p.angular_frequency() - w).abs() < 1e-15);
        // At rest before and at the start (continuous up to acceleration).
        assert_eq!(p.displacement(0.1), 0.0);
        assert_eq!(p.velocity(0.1), 0.0);
        assert_eq!(p.displacement(ts), 0.0);
        assert_eq!(p.velocity(ts), 0.0);
        assert_eq!(p.acceleration(ts), 0.0);
        assert!(p.velocity(ts + 1e-3).abs() < 1e-6);
        // After the ramp: the pure sine, stroke 2a about the initial position.
        for i in 0..1000 {
            let t = ts + 3.0 + i as f64 * 0.0123;
            let s = t - ts;
            assert!((p.displacement(t) - a * (w * s).sin()).abs() < 1e-15);
            assert!((p.velocity(t) - a * w * (w * s).cos()).abs() < 1e-14);
            assert!((p.acceleration(t) + a * w * w * (w * s).sin()).abs() < 1e-13);
        }
        // Acceleration continuous at the end of an integer ramp.
        let te = ts + p.ramp_duration();
        assert!((p.acceleration(te - 1e-9) - p.acceleration(te + 1e-9)).abs() < 1e-6);
    }

    #[test]
    fn sine_derivatives_are_exact() {
        let h = 1e-5;
        for ramp in [0.0, 0.5, 1.3, 2.0] {
            let p = SinePiston::new(-0.1, 2.0, 1.0).unwrap().with_ramp(ramp).unwrap();
            for i in 1..2_000 {
                let t = 1.0 + 2.0 * h + i as f64 * 0.004;
                let fd = (p.displacement(t + h) - p.displacement(t - h)) / (2.0 * h);
                assert!((p.velocity(t) - fd).abs() < 1e-8, "ramp {ramp}, t {t}");
                if (t - 1.0 - p.ramp_duration()).abs() > 2.0 * h {
                    let fa = (p.velocity(t + h) - p.velocity(t - h)) / (2.0 * h);
                    assert!((p.acceleration(t) - fa).abs() < 1e-7, "ramp {ramp}, t {t}");
                }
            }
        }
        // No ramp: the velocity jumps to aω at the start.
        let p = SinePiston::new(0.1, 2.0, 0.0).unwrap().with_ramp(0.0).unwrap();
        assert!((p.velocity(0.0) - 0.1 * PI).abs() < 1e-15);
    }

    #[test]
    fn sine_rejects_bad_parameters() {
        assert!(matches!(
            SinePiston::new(0.1, 0.0, 0.0),
            Err(MotionError::InvalidParameter { name: "period", .. })
        ));
        assert!(matches!(
            SinePiston::new(f64::NAN, 1.0, 0.0),
            Err(MotionError::InvalidParameter { name: "amplitude", .. })
        ));
        assert!(matches!(
            SinePiston::new(0.1, 1.0, f64::INFINITY),
            Err(MotionError::InvalidParameter { name: "start", .. })
        ));
        let e = SinePiston::new(0.1, 1.0, 0.0).unwrap().with_ramp(-1.0).unwrap_err();
        assert!(e.to_string().contains("ramp_periods"));
    }

    // ---- Enum ---------------------------------------------------------------------------

    #[test]
    fn wall_motion_dispatch() {
        let fixed = WallMotion::Fixed;
        assert!(fixed.is_fixed());
        assert_eq!(
            (fixed.displacement(1.0), fixed.velocity(1.0), fixed.acceleration(1.0)),
            (0.0, 0.0, 0.0)
        );
        let p = paper_piston(0.1, 1e-3);
        let m: WallMotion = p.clone().into();
        assert!(!m.is_fixed());
        for t in [0.0, 0.5, 1.0, 2.0] {
            assert_eq!(m.displacement(t), p.displacement(t));
            assert_eq!(m.velocity(t), p.velocity(t));
            assert_eq!(m.acceleration(t), p.acceleration(t));
        }
        let s = SinePiston::new(0.1, 1.0, 0.0).unwrap();
        let ms: WallMotion = s.clone().into();
        assert_eq!(ms.velocity(2.3), s.velocity(2.3));
        let tb = TableMotion::new(vec![[0.0, 0.0], [1.0, 1.0], [2.0, 1.5]]).unwrap();
        let mt: WallMotion = tb.clone().into();
        assert_eq!(mt.displacement(1.4), tb.displacement(1.4));
        assert_eq!(mt.acceleration(1.4), tb.acceleration(1.4));
    }

    #[test]
    fn motions_are_send_sync() {
        fn check<T: Send + Sync>() {}
        check::<WallMotion>();
        check::<MotionError>();
    }
}

//! Equation tests: each fails if a sign, a factor or an index of eq. 20–24 is wrong.

use plunge::case::schema::{Integrator, KernelKind, TimeStep};
use plunge::particles::{Kind, Particles, WallTable};
use plunge::physics::equation_of_state::Tait;
use plunge::physics::time_step::StepLimits;
use plunge::physics::turbulence::TurbulenceParams;
use plunge::simulation::{PairPrecision, Params, PressureGradient, Simulation, ViscousOperator};

fn params(kernel: KernelKind, nu: f64, gravity: [f64; 2]) -> Params<2> {
    let dx = 0.01;
    Params {
        dx,
        h: 1.3 * dx,
        kernel,
        eos: Tait::new(1000.0, 20.0, 7.0),
        gravity,
        viscosity: nu,
        artificial_viscosity: 0.0,
        turbulence: TurbulenceParams::none(),
        integrator: Integrator::Euler,
        time_step: TimeStep::Adaptive,
        limits: StepLimits {
            cfl: 0.4,
            force: 0.25,
            viscous: 0.125,
            viscous_radius: 0.0,
            artificial_radius: 0.0,
        },
        min_time_step: 1e-12,
        periodic: [None, None],
    }
}

/// A square lattice of `n × n` fluid particles at spacing 0.01 m with fields from closures.
fn lattice(n: usize, vel: impl Fn(f64, f64) -> [f64; 2], rho: impl Fn(f64, f64) -> f64) -> Particles<2> {
    let dx = 0.01;
    let mut p = Particles::<2>::new();
    let mut id = 0;
    for j in 0..n {
        for i in 0..n {
            let (x, z) = (i as f64 * dx, j as f64 * dx);
            p.push([x, z], vel(x, z), rho(x, z), 1000.0 * dx * dx, Kind::Fluid, id);
            id += 1;
        }
    }
    p
}

fn sim(p: Particles<2>, params: Params<2>) -> Simulation<2> {
    sim_with(p, params, PairPrecision::Double)
}

/// [`sim`] with the fluid pairs' arithmetic chosen (`numerics.pair_precision`).
fn sim_with(p: Particles<2>, params: Params<2>, precision: PairPrecision) -> Simulation<2> {
    let mut s = Simulation::new(params, p, WallTable::default(), Vec::new());
    s.pair_precision = precision;
    s.rebuild_neighbours();
    s.evaluate();
    s
}

/// Both arithmetics with their round-off tolerance (relative): the double path to 1e-9 or
/// better, the single-precision lanes (`physics::pair_lanes`) to f32 round-off of terms that
/// cancel (measured below each bound, in the test's message on failure).
const PRECISIONS: [(PairPrecision, f64); 2] = [(PairPrecision::Double, 1.0), (PairPrecision::Single, 1e4)];

/// Index of the particle nearest the lattice centre.
fn centre(s: &Simulation<2>, x: f64, z: f64) -> usize {
    let p = &s.particles;
    (0..p.len())
        .min_by(|&a, &b| {
            let da = (p.pos[0][a] - x).powi(2) + (p.pos[1][a] - z).powi(2);
            let db = (p.pos[0][b] - x).powi(2) + (p.pos[1][b] - z).powi(2);
            da.total_cmp(&db)
        })
        .unwrap()
}

const KERNELS: [KernelKind; 4] = [
    KernelKind::Cubic,
    KernelKind::Quartic,
    KernelKind::Quintic,
    KernelKind::Wendland2,
];

/// Discrete lattice moments of the kernel gradient at spacing 0.01 m, h = 1.3 dx:
/// `m2 = −Σ V_b F(r) ζ²` (1 in the continuum: it is the factor by which an SPH gradient of a
/// linear field deviates on this lattice) and `lap = −8 Σ V_b F(r) ξ² ζ² / (r² + η²)`
/// (2 in the continuum: ∇²(z²)). Written independently of the solver's pair loop.
fn moments(kind: KernelKind) -> (f64, f64) {
    use plunge::kernel::*;
    fn m<K: SphKernel>() -> (f64, f64) {
        let dx = 0.01;
        let k = Kernel::<K>::new(1.3 * dx, 2);
        let eta2 = (0.1 * 1.3 * dx) * (0.1 * 1.3 * dx);
        let (mut m2, mut lap) = (0.0, 0.0);
        for i in -5i32..=5 {
            for j in -5i32..=5 {
                let (x, z) = (i as f64 * dx, j as f64 * dx);
                let r2 = x * x + z * z;
                if r2 == 0.0 {
                    continue;
                }
                let f = k.grad_factor(r2.sqrt());
                m2 -= dx * dx * f * z * z;
                lap -= 8.0 * dx * dx * f * x * x * z * z / (r2 + eta2);
            }
        }
        (m2, lap)
    }
    plunge::with_kernel!(kind, K => m::<K>())
}

#[test]
fn lattice_moments_are_close_to_the_continuum() {
    for k in KERNELS {
        let (m2, lap) = moments(k);
        assert!((m2 - 1.0).abs() < 0.03, "{k:?}: m2 = {m2}");
        // At h = 1.3 dx the lattice Laplacian is low: cubic 0.86, quartic 0.91, quintic 0.93,
        // Wendland C2 0.80 of the continuum value.
        assert!((lap - 2.0).abs() < 0.45, "{k:?}: lap = {lap}");
        println!("{k:?}: m2 = {m2:.4}, lap/2 = {:.4}", lap / 2.0);
    }
}

#[test]
fn continuity_gives_minus_rho_div_u() {
    // u = (α x, β z): dρ/dt = −ρ (α + β).
    // Single precision: 1.3e-7 relative measured (cubic).
    for (prec, loose) in PRECISIONS {
        for k in KERNELS {
            let (a, b) = (0.3, -0.1);
            let s = sim_with(
                lattice(21, |x, z| [a * x, b * z], |_, _| 1000.0),
                params(k, 0.0, [0.0, 0.0]),
                prec,
            );
            let i = centre(&s, 0.1, 0.1);
            let expect = -1000.0 * (a + b) * moments(k).0;
            let got = s.particles.drho[i];
            assert!(
                (got - expect).abs() < 1e-9 * loose * expect.abs(),
                "{prec:?} {k:?}: dρ/dt = {got}, expected {expect}"
            );
        }
    }
}

#[test]
fn pressure_gradient_accelerates_down_the_gradient() {
    // ρ increasing with z gives p increasing with z: du/dt = −(1/ρ) dp/dz < 0.
    for k in KERNELS {
        let eos = Tait::new(1000.0, 20.0, 7.0);
        let grad = 5000.0; // Pa/m
        let s = sim(
            lattice(21, |_, _| [0.0, 0.0], |_, z| eos.density(grad * (z - 0.1))),
            params(k, 0.0, [0.0, 0.0]),
        );
        let i = centre(&s, 0.1, 0.1);
        let rho = s.particles.rho[i];
        let expect = -grad / rho * moments(k).0;
        let got = s.particles.acc[1][i];
        // The residual is the non-linearity of ρ(p) across the kernel (p = 0 at the probe point).
        assert!(
            (got - expect).abs() < 1e-3 * expect.abs(),
            "{k:?}: a_z = {got}, expected {expect}"
        );
        assert!(s.particles.acc[0][i].abs() < 1e-6 * expect.abs());
    }
}

#[test]
fn corrected_pressure_gradient_is_exact_for_a_linear_pressure() {
    // The symmetric form gives −(1/ρ) dp/dz times the lattice moment m2 (0.97–1.03 of 1); the
    // corrected form (`numerics.pressure_gradient = "corrected"`) gives −(1/ρ) dp/dz itself.
    for k in KERNELS {
        let eos = Tait::new(1000.0, 20.0, 7.0);
        let grad = 5000.0; // Pa/m
        let mut s = Simulation::new(
            params(k, 0.0, [0.0, 0.0]),
            lattice(21, |_, _| [0.0, 0.0], |_, z| eos.density(grad * (z - 0.1))),
            WallTable::default(),
            Vec::new(),
        );
        s.pair_precision = PairPrecision::Double;
        s.pressure_gradient = PressureGradient::Corrected;
        s.rebuild_neighbours();
        s.evaluate();
        let i = centre(&s, 0.1, 0.1);
        let expect = -grad / s.particles.rho[i];
        let got = s.particles.acc[1][i];
        let m2 = moments(k).0;
        // 1.3–1.8e-8 off measured (the non-linearity of ρ(p) enters only at second order);
        // the symmetric form is off by |m2 − 1| = 6e-4 (quintic) to 2.6e-2 (Wendland C2).
        assert!((m2 - 1.0).abs() > 1e-4, "{k:?}: m2 = {m2}");
        assert!(
            (got - expect).abs() < 1e-6 * expect.abs(),
            "{k:?}: a_z = {got}, expected {expect} (symmetric: {})",
            expect * m2
        );
        assert!(s.particles.acc[0][i].abs() < 1e-6 * expect.abs());
    }
}

/// A free block of the quartic kernel's particles `p` and the kernel correction's matrix B of
/// each particle (`physics::momentum::kernel_correction`).
fn corrected_block(p: Particles<2>) -> (Simulation<2>, Vec<[[f64; 2]; 2]>) {
    use plunge::kernel::{Kernel, QuarticSpline};
    let mut s = Simulation::new(
        params(KernelKind::Quartic, 0.0, [0.0, 0.0]),
        p,
        WallTable::default(),
        Vec::new(),
    );
    s.rebuild_neighbours();
    let kern = Kernel::<QuarticSpline>::new(s.params.h, 2);
    let mut b = Vec::new();
    plunge::physics::momentum::kernel_correction(&kern, &s.grid, &s.particles, &mut b);
    (s, b)
}

/// The moment `A = −Σ_b V_b F r ⊗ r` and the kernel gradient sum `∇C = Σ_b V_b F r` of
/// particle `c` (quartic kernel), summed over every other particle, independently of the
/// solver's neighbour search.
fn moment_and_gradient(s: &Simulation<2>, c: usize) -> ([[f64; 2]; 2], [f64; 2]) {
    use plunge::kernel::{Kernel, QuarticSpline};
    let kern = Kernel::<QuarticSpline>::new(s.params.h, 2);
    let pp = &s.particles;
    let (xa, za) = (pp.pos[0][c], pp.pos[1][c]);
    let mut a = [[0.0f64; 2]; 2];
    let mut grad_c = [0.0f64; 2];
    for j in 0..pp.len() {
        let r = [xa - pp.pos[0][j], za - pp.pos[1][j]];
        let r2 = r[0] * r[0] + r[1] * r[1];
        if j == c || r2 >= kern.support2 {
            continue;
        }
        let f = pp.mass[j] / pp.rho[j] * kern.grad_factor(r2.sqrt());
        for u in 0..2 {
            grad_c[u] += f * r[u];
            for v in 0..2 {
                a[u][v] -= f * r[u] * r[v];
            }
        }
    }
    (a, grad_c)
}

#[test]
fn kernel_correction_is_the_identity_at_a_free_surface_and_the_inverse_moment_inside() {
    // A free block: the top row (a truncated support, h|∇C| ≈ 0.5) keeps B = I; the centre,
    // on a lattice stretched by 8 % along x (full support, ∇C = 0, A ≠ I), gets B = A⁻¹,
    // which makes B A = I.
    let mut p = lattice(21, |_, _| [0.0, 0.0], |_, _| 1000.0);
    for i in 0..p.len() {
        p.pos[0][i] *= 1.08;
    }
    let (s, b) = corrected_block(p);
    let top = centre(&s, 0.108, 0.2);
    assert_eq!(b[top], [[1.0, 0.0], [0.0, 1.0]], "top row: {:?}", b[top]);
    let c = centre(&s, 0.108, 0.1);
    let (a, _) = moment_and_gradient(&s, c);
    assert!((a[0][0] - 1.0).abs() > 0.05, "the stretched lattice's A = {a:?}");
    for u in 0..2 {
        for v in 0..2 {
            let ba: f64 = (0..2).map(|k| b[c][u][k] * a[k][v]).sum();
            let id = if u == v { 1.0 } else { 0.0 };
            assert!((ba - id).abs() < 1e-12, "B A = {ba} at ({u}, {v}); B = {:?}", b[c]);
        }
    }
}

/// One evaluation of the quartic kernel's particles `p` (a lattice of 25 × 25 sheared by
/// x → x + 0.3 z) with the pressure term `pg`, in double precision, and the particle nearest
/// the sheared lattice's centre.
fn sheared_centre(p: Particles<2>, pg: PressureGradient) -> (Simulation<2>, usize) {
    let mut s = Simulation::new(
        params(KernelKind::Quartic, 0.0, [0.0, 0.0]),
        p,
        WallTable::default(),
        Vec::new(),
    );
    s.pair_precision = PairPrecision::Double;
    s.pressure_gradient = pg;
    s.rebuild_neighbours();
    s.evaluate();
    let i = centre(&s, 0.12 + 0.3 * 0.12, 0.12);
    (s, i)
}

#[test]
fn corrected_pressure_carries_no_shear_through_a_sheared_lattice() {
    // A lattice sheared by x → x + 0.3 z under a vertical pressure gradient: the symmetric
    // form pushes the particles along x (its pair forces carry a shear stress through the
    // arrangement, −(1/ρ) dp/dz Σ V F x z ≠ 0); the corrected form does not.
    let eos = Tait::new(1000.0, 20.0, 7.0);
    let grad = 5000.0;
    let mut p = lattice(25, |_, _| [0.0, 0.0], |_, z| eos.density(grad * (z - 0.12)));
    for i in 0..p.len() {
        p.pos[0][i] += 0.3 * p.pos[1][i];
    }
    let run = |pg: PressureGradient| {
        let (s, i) = sheared_centre(p.clone(), pg);
        (s.particles.acc[0][i], s.particles.acc[1][i], grad / s.particles.rho[i])
    };
    let (ax_sym, _, g) = run(PressureGradient::Symmetric);
    let (ax, az, _) = run(PressureGradient::Corrected);
    // Measured: a_x/g = −2.5e-3 symmetric, 1e-11 corrected; a_z/g + 1 = 1.5e-8.
    assert!(
        ax_sym.abs() > 1e-3 * g,
        "symmetric: a_x = {ax_sym} (the test needs a sheared lattice)"
    );
    assert!(ax.abs() < 1e-8 * g, "corrected: a_x = {ax}, symmetric {ax_sym}");
    assert!((az + g).abs() < 1e-6 * g, "corrected: a_z = {az}, expected {}", -g);
}

#[test]
fn corrected_continuity_gives_minus_rho_div_u_on_a_sheared_lattice() {
    // u = (α x, β z) on a lattice sheared by x → x + 0.3 z: with the corrected pressure term,
    // continuity's fluid pairs carry B_a too (its dual), and dρ/dt = −ρ (α + β) exactly; the
    // symmetric form gives −ρ tr(A G), A the arrangement's moment.
    let (a, b) = (0.3, -0.1);
    let mut p = lattice(25, |x, z| [a * x, b * z], |_, _| 1000.0);
    for i in 0..p.len() {
        p.pos[0][i] += 0.3 * p.pos[1][i];
        // the velocity of the sheared particle's place
        p.vel[0][i] = a * p.pos[0][i];
    }
    let run = |pg: PressureGradient| {
        let (s, i) = sheared_centre(p.clone(), pg);
        s.particles.drho[i]
    };
    let expect = -1000.0 * (a + b);
    let (sym, cor) = (run(PressureGradient::Symmetric), run(PressureGradient::Corrected));
    // Measured: symmetric −199.40 kg/m³/s (3.0e-3 off), corrected −200 to 2e-16.
    assert!(
        (sym - expect).abs() > 1e-3 * expect.abs(),
        "symmetric: dρ/dt = {sym} (the test needs an arrangement with A ≠ I)"
    );
    assert!(
        (cor - expect).abs() < 1e-9 * expect.abs(),
        "corrected: dρ/dt = {cor}, expected {expect} (symmetric {sym})"
    );
}

#[test]
fn viscous_term_gives_nu_laplacian() {
    // u = (z², 0): ν ∇²u = (2ν, 0); the factor 2(d+2) of eq. 23 makes the SPH operator consistent.
    // Single precision: 3.4e-6 relative measured (cubic): the Laplacian is a difference of
    // terms each ~ 1/(dx² · 1e-2) larger than the result.
    for (prec, loose) in PRECISIONS {
        for k in KERNELS {
            let nu = 1e-3;
            let s = sim_with(
                lattice(31, |_, z| [z * z, 0.0], |_, _| 1000.0),
                params(k, nu, [0.0, 0.0]),
                prec,
            );
            let i = centre(&s, 0.15, 0.15);
            let got = s.particles.acc[0][i];
            let expect = nu * moments(k).1;
            assert!(
                (got - expect).abs() < 2e-9 * loose * expect,
                "{prec:?} {k:?}: a_x = {got}, expected {expect}"
            );
        }
    }
}

/// Morris et al.'s (1997) second moment on the lattice at h = 1.3 dx: `−Σ V_b F ζ² r²/(r² + η²)`
/// (1 in the continuum without η), the factor of its ∇² of a quadratic field. Written
/// independently of the solver's pair loop.
fn morris_moment(kind: KernelKind) -> f64 {
    use plunge::kernel::*;
    fn m<K: SphKernel>() -> f64 {
        let dx = 0.01;
        let k = Kernel::<K>::new(1.3 * dx, 2);
        let eta2 = (0.1 * 1.3 * dx) * (0.1 * 1.3 * dx);
        let mut m = 0.0;
        for i in -5i32..=5 {
            for j in -5i32..=5 {
                let (x, z) = (i as f64 * dx, j as f64 * dx);
                let r2 = x * x + z * z;
                if r2 > 0.0 {
                    m -= dx * dx * k.grad_factor(r2.sqrt()) * z * z * r2 / (r2 + eta2);
                }
            }
        }
        m
    }
    plunge::with_kernel!(kind, K => m::<K>())
}

/// Morris' viscous term (`numerics.viscous_operator = "morris"`): u = (z², x²) gets
/// ν ∇²u = (2ν, 2ν) within 1.5 % (4 % for Wendland C2) for every kernel at h = 1.3 dx on the
/// square lattice, where eq. 23 is 7 to 20 % low; exactly (to round-off) the lattice sum `2ν m` of
/// [`morris_moment`], each component from its own field (a swapped index or a force along
/// r_ab would mix them), in both arithmetics. A linear field has no viscous force. The
/// renormalised term (`"morris_renormalised"`) gives 2ν to round-off.
#[test]
fn morris_viscous_term_gives_nu_laplacian() {
    for (prec, loose) in PRECISIONS {
        for k in KERNELS {
            let nu = 1e-3;
            let m = morris_moment(k);
            let tol = if k == KernelKind::Wendland2 { 0.04 } else { 0.015 };
            assert!((m - 1.0).abs() < tol, "{k:?}: lattice factor {m}");
            let run = |vel: &dyn Fn(f64, f64) -> [f64; 2], op: ViscousOperator| {
                let mut s = Simulation::new(
                    params(k, nu, [0.0, 0.0]),
                    lattice(31, vel, |_, _| 1000.0),
                    WallTable::default(),
                    Vec::new(),
                );
                s.pair_precision = prec;
                s.viscous_operator = op;
                s.rebuild_neighbours();
                s.evaluate();
                let i = centre(&s, 0.15, 0.15);
                [s.particles.acc[0][i], s.particles.acc[1][i]]
            };
            let got = run(&|x, z| [z * z, x * x], ViscousOperator::Morris);
            let expect = 2.0 * nu * m;
            for d in 0..2 {
                assert!(
                    (got[d] - expect).abs() < 2e-9 * loose * expect,
                    "{prec:?} {k:?}: a[{d}] = {}, expected {expect}",
                    got[d]
                );
            }
            let got = run(&|_, z| [z * z, 0.0], ViscousOperator::Morris);
            assert!(
                (got[0] - expect).abs() < 2e-9 * loose * expect,
                "{prec:?} {k:?}: {got:?}"
            );
            assert!(got[1].abs() < 2e-9 * loose * expect, "{prec:?} {k:?}: {got:?}");
            let lin = run(&|x, z| [0.3 * x - 0.2 * z, 0.1 * z + 0.4 * x], ViscousOperator::Morris);
            assert!(
                lin[0].abs() < 1e-6 * loose * expect && lin[1].abs() < 1e-6 * loose * expect,
                "{prec:?} {k:?}: linear field {lin:?}"
            );
            println!(
                "{prec:?} {k:?}: Morris lattice factor {m:.4}, eq. 23 {:.4}",
                moments(k).1 / 2.0
            );
            // Renormalised: exactly 2ν (c_a = 1/m on the lattice, to round-off).
            let ren = run(&|x, z| [z * z, x * x], ViscousOperator::MorrisRenormalised);
            for d in 0..2 {
                assert!(
                    (ren[d] - 2.0 * nu).abs() < 2e-9 * loose * 2.0 * nu,
                    "{prec:?} {k:?}: renormalised a[{d}] = {}, expected {}",
                    ren[d],
                    2.0 * nu
                );
            }
            // The artificial viscosity stays Monaghan's Π_ab under Morris' operator: α alone
            // gives the acceleration it gives under eq. 23.
            let alpha_only = |op: ViscousOperator| {
                let mut prm = params(k, 0.0, [0.0, 0.0]);
                prm.artificial_viscosity = 0.05;
                let mut s = Simulation::new(
                    prm,
                    lattice(31, |x, z| [z * z, x * z], |_, _| 1000.0),
                    WallTable::default(),
                    Vec::new(),
                );
                s.pair_precision = prec;
                s.viscous_operator = op;
                s.rebuild_neighbours();
                s.evaluate();
                let i = centre(&s, 0.15, 0.15);
                [s.particles.acc[0][i], s.particles.acc[1][i]]
            };
            let (a_mon, a_mor) = (
                alpha_only(ViscousOperator::Monaghan),
                alpha_only(ViscousOperator::Morris),
            );
            let scale = a_mon[0].abs().max(a_mon[1].abs());
            assert!(scale > 0.0, "{k:?}: {a_mon:?}");
            for d in 0..2 {
                assert!(
                    (a_mor[d] - a_mon[d]).abs() <= 1e-12 * loose * scale,
                    "{prec:?} {k:?}: α under Morris {a_mor:?}, under eq. 23 {a_mon:?}"
                );
            }
        }
    }
}

/// Monaghan's artificial viscosity through eq. 23: with ν_a + ν_b = 2 ν_α, ν_α = α h c0/(2(d+2)),
/// Π_ab is −α c0 h (u_ab·r_ab)/(ρ̄ (r² + η²)) exactly, in 2D and 3D; and the option acts on the
/// momentum equation as a molecular viscosity ν_α would: u = (z², 0) gets ν_α ∇²u.
#[test]
fn artificial_viscosity_is_monaghans_pi_and_adds_nu_alpha_to_the_momentum() {
    use plunge::physics::momentum::{artificial_viscosity, viscous_pi};
    let (alpha, h, c0) = (0.02, 0.013, 20.0);
    for dim in [2usize, 3] {
        let nu = artificial_viscosity(alpha, h, c0, dim);
        for (udr, r2, ra, rb) in [(-3e-4, 1.2e-4, 1000.0, 1003.0), (2e-4, 0.7e-4, 998.0, 1001.0)] {
            let eta2 = (0.1 * h) * (0.1 * h);
            let got = viscous_pi(dim, 2.0 * nu, ra + rb, udr, r2, eta2);
            let monaghan = -alpha * c0 * h * udr / (0.5 * (ra + rb) * (r2 + eta2));
            assert!((got / monaghan - 1.0).abs() < 1e-14, "d = {dim}: {got} vs {monaghan}");
        }
    }
    assert_eq!(artificial_viscosity(0.01, 0.075, 36.56, 2), 0.01 * 0.075 * 36.56 / 8.0);
    // In the solver: α alone gives the acceleration of ν = ν_α alone (the same sums to
    // round-off), and 0 without either.
    for k in [KernelKind::Quartic, KernelKind::Wendland2] {
        let run = |nu: f64, alpha: f64| {
            let mut p = params(k, nu, [0.0, 0.0]);
            p.artificial_viscosity = alpha;
            let s = sim(lattice(31, |_, z| [z * z, 0.0], |_, _| 1000.0), p);
            let i = centre(&s, 0.15, 0.15);
            (s.particles.acc[0][i], s.params.momentum_viscosity())
        };
        let alpha = 0.05;
        let nu_alpha = artificial_viscosity(alpha, 1.3 * 0.01, 20.0, 2);
        let (a_alpha, nu_m) = run(0.0, alpha);
        let (a_nu, _) = run(nu_alpha, 0.0);
        let (a_none, _) = run(0.0, 0.0);
        assert_eq!(nu_m, nu_alpha);
        assert!((a_alpha / a_nu - 1.0).abs() < 1e-12, "{k:?}: {a_alpha} vs {a_nu}");
        assert!(
            (a_alpha / (nu_alpha * moments(k).1) - 1.0).abs() < 1e-8,
            "{k:?}: {a_alpha}"
        );
        assert!(a_none.abs() < 1e-9 * a_alpha.abs(), "{k:?}: {a_none} without viscosity");
    }
}

#[test]
fn gravity_alone_accelerates_at_g() {
    let s = sim(
        lattice(11, |_, _| [0.0, 0.0], |_, _| 1000.0),
        params(KernelKind::Quartic, 0.0, [0.0, -9.81]),
    );
    let i = centre(&s, 0.05, 0.05);
    assert!((s.particles.acc[1][i] + 9.81).abs() < 1e-9);
}

#[test]
fn pair_forces_conserve_momentum_to_round_off() {
    // Irregular particles, random velocities and densities, no walls, no gravity:
    // Σ m_a du_a/dt = 0 and, after many steps, the total momentum is unchanged.
    let mut seed = 12345u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % 1_000_000) as f64 / 1_000_000.0
    };
    let mut p = Particles::<2>::new();
    for j in 0..20 {
        for i in 0..20 {
            let x = i as f64 * 0.01 + 0.003 * (rnd() - 0.5);
            let z = j as f64 * 0.01 + 0.003 * (rnd() - 0.5);
            p.push(
                [x, z],
                [rnd() - 0.5, rnd() - 0.5],
                1000.0 + 5.0 * (rnd() - 0.5),
                0.1 * (1.0 + 0.2 * rnd()),
                Kind::Fluid,
                (j * 20 + i) as u32,
            );
        }
    }
    // Single precision: the a–b and b–a terms are rounded separately, so Σ m du/dt is f32
    // round-off of the forces' magnitude (1.2e-9 of it measured), not exactly zero.
    // Every viscous operator (Morris': a scalar symmetric in a, b times u_ab; renormalised,
    // (c_a + c_b)/2 of it, with c = 1 near the block's edges and ≠ 1 inside).
    // The corrected pressure term (p_a/ρ_a² B_a + p_b/ρ_b² B_b, double precision only) with
    // B ≠ I inside the block and B = I at its edges.
    let cases = PRECISIONS
        .iter()
        .flat_map(|&(p, l)| {
            [
                ViscousOperator::Monaghan,
                ViscousOperator::Morris,
                ViscousOperator::MorrisRenormalised,
            ]
            .map(|o| (p, l, o, PressureGradient::Symmetric))
        })
        .chain([(
            PairPrecision::Double,
            1.0,
            ViscousOperator::MorrisRenormalised,
            PressureGradient::Corrected,
        )]);
    for (prec, loose, op, pg) in cases {
        for integ in [Integrator::Euler, Integrator::Symplectic, Integrator::Verlet] {
            let mut prm = params(KernelKind::Quartic, 1e-2, [0.0, 0.0]);
            prm.integrator = integ;
            let mut s = Simulation::new(prm, p.clone(), WallTable::default(), Vec::new());
            s.pair_precision = prec;
            s.viscous_operator = op;
            s.pressure_gradient = pg;
            s.rebuild_neighbours();
            s.evaluate();
            let (mut fx, mut fz, mut scale) = (0.0, 0.0, 0.0);
            for i in 0..s.particles.len() {
                let m = s.particles.mass[i];
                fx += m * s.particles.acc[0][i];
                fz += m * s.particles.acc[1][i];
                scale += m * (s.particles.acc[0][i].abs() + s.particles.acc[1][i].abs());
            }
            let tol = 1e-12 * loose;
            assert!(
                fx.abs() < tol * scale && fz.abs() < tol * scale,
                "{prec:?} {op:?} {pg:?}: net force {fx} {fz} vs {scale}"
            );
            // The momentum changes by ∫ Σ m du/dt dt: at most Σ_n δt_n · tol · Σ m |du/dt|.
            let m0 = s.momentum();
            let mut bound = 0.0;
            for _ in 0..50 {
                let info = s.advance().unwrap();
                let p = &s.particles;
                let force: f64 = (0..p.len())
                    .map(|i| p.mass[i] * (p.acc[0][i].abs() + p.acc[1][i].abs()))
                    .sum();
                bound += info.dt * tol * force;
            }
            let m1 = s.momentum();
            let mag: f64 = (0..s.particles.len())
                .map(|i| s.particles.mass[i] * s.particles.vel[0][i].abs())
                .sum();
            let bound = bound.max(1e-12 * mag);
            assert!(
                (m1[0] - m0[0]).abs() < bound && (m1[1] - m0[1]).abs() < bound,
                "{prec:?} {op:?} {pg:?} {integ:?}: {m0:?} → {m1:?}"
            );
        }
    }
}

#[test]
fn wall_particles_do_not_move_and_follow_continuity_from_fluid_only() {
    // One wall particle amid fluid moving towards it: its density rises; wall-wall pairs
    // contribute nothing.
    let mut p = lattice(11, |_, _| [0.0, -0.1], |_, _| 1000.0);
    let c = 60; // (5, 5)
    p.kind[c] = Kind::Edge;
    p.vel[1][c] = 0.0;
    let mut walls = WallTable::default();
    // ids: the wall particle needs a table entry at its id; rebuild ids so the wall is id 0.
    let wid = p.id[c];
    for id in p.id.iter_mut() {
        if *id < wid {
            *id += 1;
        }
    }
    p.id[c] = 0;
    walls.anchor.push([0.05, 0.05]);
    walls.normal.push([0.0, 1.0]);
    walls.wall.push(0);
    walls.depth.push(0.0);
    for (prec, loose) in PRECISIONS {
        let mut s = Simulation::new(
            params(KernelKind::Quartic, 0.0, [0.0, -9.81]),
            p.clone(),
            walls.clone(),
            vec![plunge::physics::motion::WallMotion::Fixed],
        );
        s.pair_precision = prec;
        s.rebuild_neighbours();
        s.evaluate();
        let i = (0..s.particles.len())
            .find(|&i| s.particles.kind[i] == Kind::Edge)
            .unwrap();
        // uniform flow: no compression anywhere except at the wall particle, which sees u_ab = (0, 0.1) (fluid moving down = towards... )
        // u_ab = u_wall − u_fluid = (0, +0.1); Σ m_b u_ab·∇w_ab: symmetric lattice → 0 for a full
        // neighbourhood (single precision: f32 round-off of terms ~ m |u| |r| F ≈ 10³ kg/m³/s).
        let drho = s.particles.drho[i];
        assert!(drho.abs() < 1e-6 * loose, "{prec:?}: dρ/dt = {drho}");
        assert_eq!(s.particles.acc[0][i], 0.0);
        for _ in 0..5 {
            s.advance().unwrap();
        }
        let i = (0..s.particles.len())
            .find(|&i| s.particles.kind[i] == Kind::Edge)
            .unwrap();
        assert_eq!(s.particles.pos[0][i], 0.05);
        assert_eq!(s.particles.pos[1][i], 0.05);
    }
}

/// `numerics.wall_density_floor`: fluid receding from a wall row (uniform upward flow, no
/// gravity) expands the wall particles by continuity (dρ/dt = Σ m_b u_ab·∇W < 0): without
/// the floor their density falls below ρ0 (tension that would pull the fluid back), with it
/// every wall particle stays at ρ0 exactly, with each integrator (the symplectic mid-step
/// included); fluid densities are not floored.
#[test]
fn wall_density_floor_keeps_a_receding_wall_at_rho0() {
    for integrator in [Integrator::Euler, Integrator::Symplectic, Integrator::Verlet] {
        let run = |floor: bool| {
            let n = 11;
            let mut p = lattice(n, |_, z| [0.0, if z > 0.0 { 0.2 } else { 0.0 }], |_, _| 1000.0);
            let mut walls = WallTable::default();
            for i in 0..n {
                // The bottom row (ids 0..n) is the wall.
                p.kind[i] = Kind::Edge;
                walls.anchor.push([p.pos[0][i], 0.0]);
                walls.normal.push([0.0, 1.0]);
                walls.wall.push(0);
                walls.depth.push(0.005);
            }
            let mut prm = params(KernelKind::Quartic, 0.0, [0.0, 0.0]);
            prm.integrator = integrator;
            let mut s = Simulation::new(prm, p, walls, vec![plunge::physics::motion::WallMotion::Fixed]);
            s.wall_density_floor = floor;
            for _ in 0..20 {
                s.advance().unwrap();
            }
            let p = &s.particles;
            let wall_min = (0..p.len())
                .filter(|&i| p.kind[i] != Kind::Fluid)
                .map(|i| p.rho[i])
                .fold(f64::INFINITY, f64::min);
            let fluid_min = (0..p.len())
                .filter(|&i| p.kind[i] == Kind::Fluid)
                .map(|i| p.rho[i])
                .fold(f64::INFINITY, f64::min);
            (wall_min, fluid_min)
        };
        let (wall_free, _) = run(false);
        let (wall_floored, fluid_floored) = run(true);
        assert!(
            wall_free < 999.0,
            "{integrator:?}: the receding wall did not expand ({wall_free})"
        );
        assert_eq!(
            wall_floored, 1000.0,
            "{integrator:?}: floored wall density {wall_floored}"
        );
        // The fluid still expands (the floor is for walls only).
        assert!(fluid_floored < 1000.0, "{integrator:?}: fluid {fluid_floored}");
    }
}

/// The symplectic predictor–corrector (with the corrector's position from the mid-step,
/// `x^{n+1} = x^{n+½} + (δt/2) u^{n+1}`) is exact for a constant acceleration: an isolated
/// particle falling under gravity has x = ½ g t² and u = g t to round-off after any number of
/// fixed steps. A wrong half step (δt instead of δt/2, or the old velocity in the corrector)
/// is off by O(g t δt).
#[test]
fn symplectic_is_exact_for_free_fall() {
    let g = [1.5, -9.81];
    let mut prm = params(KernelKind::Quartic, 0.0, g);
    prm.integrator = Integrator::Symplectic;
    let dt = 1e-3;
    prm.time_step = TimeStep::Fixed(dt);
    let mut p = Particles::<2>::new();
    p.push([0.0, 0.0], [0.0, 0.0], 1000.0, 0.1, Kind::Fluid, 0);
    let mut s = Simulation::new(prm, p, WallTable::default(), Vec::new());
    let steps = 137;
    for _ in 0..steps {
        s.advance().unwrap();
    }
    let t = steps as f64 * dt;
    for d in 0..2 {
        let x = 0.5 * g[d] * t * t;
        let u = g[d] * t;
        assert!(
            (s.particles.pos[d][0] - x).abs() < 1e-12,
            "x[{d}] {} vs {x}",
            s.particles.pos[d][0]
        );
        assert!(
            (s.particles.vel[d][0] - u).abs() < 1e-12,
            "u[{d}] {} vs {u}",
            s.particles.vel[d][0]
        );
    }
}

#[test]
fn kernel_correction_blends_linearly_to_the_identity_between_the_two_truncations() {
    // Every particle of a free block whose lattice is stretched along x and compressed along
    // z: B must be I + s (A⁻¹ − I), s = (g_t − g)/(g_t − g_f) clamped to [0, 1], g = h|∇C|,
    // with A and ∇C summed here independently of the solver. The rows near the surface give
    // particles inside the ramp (0 < s < 1), so a ramp of the wrong slope, offset or sense
    // fails.
    use plunge::physics::momentum::{CORRECTION_FULL, CORRECTION_TRUNCATED};
    let mut p = lattice(21, |_, _| [0.0, 0.0], |_, _| 1000.0);
    for i in 0..p.len() {
        p.pos[0][i] *= 1.08;
        p.pos[1][i] *= 0.97 + 0.001 * (p.pos[0][i] * 300.0).sin();
    }
    let (s, b) = corrected_block(p);
    let mut in_ramp = 0;
    for c in 0..s.particles.len() {
        let (a, grad_c) = moment_and_gradient(&s, c);
        let g = s.params.h * (grad_c[0].powi(2) + grad_c[1].powi(2)).sqrt();
        let ramp = ((CORRECTION_TRUNCATED - g) / (CORRECTION_TRUNCATED - CORRECTION_FULL)).clamp(0.0, 1.0);
        if ramp > 0.01 && ramp < 0.99 {
            in_ramp += 1;
        }
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let inv = [[a[1][1] / det, -a[0][1] / det], [-a[1][0] / det, a[0][0] / det]];
        for u in 0..2 {
            for v in 0..2 {
                let id = if u == v { 1.0 } else { 0.0 };
                let want = id + ramp * (inv[u][v] - id);
                assert!(
                    (b[c][u][v] - want).abs() < 1e-10,
                    "particle {c} (g = {g:.4}, s = {ramp:.3}): B[{u}][{v}] = {}, want {want}",
                    b[c][u][v]
                );
            }
        }
    }
    assert!(
        in_ramp >= 4,
        "only {in_ramp} particles inside the ramp: the test needs more"
    );
    println!("{in_ramp} particles inside the blend");
}

/// A periodic layer of still water 0.1 m deep on a flat bed (dx = 0.01 m, quartic kernel at
/// h = 1.5 dx, edge + three dummy layers), its fluid lattice sheared by x → x + 0.3 z, each
/// particle, fluid and wall, at the hydrostatic density of its height, one evaluation done
/// with the pressure term `pg`. Returns the walls' total force on the fluid per unit mass of
/// fluid, `[Σ_f m (a − g)] / Σ_f m` (m/s²): the fluid pairs cancel in pairs, so this is what
/// the fluid–wall pairs alone give.
fn walls_push_on_a_sheared_layer(pg: PressureGradient) -> [f64; 2] {
    use plunge::{case, setup};
    const DEPTH: f64 = 0.1;
    let text = format!(
        r#"
[case]
name = "sheared"
end_time = 1.0
[domain]
periodic_x = [0.0, 0.2]
[numerics]
dx = 0.01
pair_precision = "double"
pressure_gradient = "{}"
[turbulence]
model = "none"
[[fluid]]
box = {{ min = [0.0, 0.0], max = [0.2, {DEPTH}] }}
[[wall]]
polyline = [[-0.1, 0.0], [0.3, 0.0]]
fluid_side = "left"
"#,
        match pg {
            PressureGradient::Symmetric => "symmetric",
            PressureGradient::Corrected => "corrected",
        }
    );
    let c = case::parse(&text, std::path::Path::new("sheared.toml")).unwrap();
    let (mut s, _) = setup::build(&c).unwrap();
    let (eos, g) = (s.params.eos, s.params.gravity);
    let p = &mut s.particles;
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            p.pos[0][i] = (p.pos[0][i] + 0.3 * p.pos[1][i]).rem_euclid(0.2);
        }
        p.rho[i] = eos.density(eos.rho0 * -g[1] * (DEPTH - p.pos[1][i])) as _;
    }
    s.rebuild_neighbours();
    s.evaluate();
    let p = &s.particles;
    let (mut f, mut m) = ([0.0f64; 2], 0.0f64);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let mi = p.mass[i] as f64;
        m += mi;
        for d in 0..2 {
            f[d] += mi * (p.acc[d][i] as f64 - g[d]);
        }
    }
    [f[0] / m, f[1] / m]
}

#[test]
fn corrected_pressure_leaves_the_walls_reaction_along_their_pairs() {
    // With the corrected term the fluid pairs carry no shear through the sheared lattice, and
    // the wall pairs keep the symmetric form: the walls push the fluid exactly as they do
    // with the symmetric term. Applying the fluid particle's B_a to its wall pairs as well
    // turns the bed's reaction (the layer's weight) by B_a's shear part: a shear stress on
    // the bed of order B_xy ρ g h that no flow over the bed produced.
    let sym = walls_push_on_a_sheared_layer(PressureGradient::Symmetric);
    let cor = walls_push_on_a_sheared_layer(PressureGradient::Corrected);
    // The bed holds the layer up: its reaction is about g.
    assert!((sym[1] - 9.81).abs() < 0.5, "symmetric: the walls' push {sym:?}");
    for d in 0..2 {
        assert!(
            (cor[d] - sym[d]).abs() < 1e-9 * sym[1],
            "axis {d}: the walls push {cor:?} with the corrected term, {sym:?} with the symmetric"
        );
    }
}

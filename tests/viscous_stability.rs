//! Eq. 23's viscous term with every kernel in a laminar flow: the step's operator bound
//! (`physics::viscous_lattice`, `StepLimits::operator_bound`) keeps it stable where eq. 35's
//! `δt = 0.125 h²/ν` alone does not, and the steady profile is then the series solution of
//! the lattice viscosity λν (`viscous_lattice::monaghan_shear_factor`).

use plunge::case;
use plunge::kernel::{CubicSpline, Kernel, QuarticSpline, SphKernel, WendlandC2};
use plunge::particles::Kind;
use plunge::physics::viscous_lattice::monaghan_shear_factor;
use plunge::setup;
use std::path::Path;

/// Poiseuille flow between plates L = 1 mm apart, 20 particles across (dx = 0.05 mm),
/// ν = 1e-6 m²/s, F = 1e-4 m/s², periodic in x, eq. 23; `KERNEL` and `H` replaced.
const POISEUILLE: &str = r#"
[case]
name = "poiseuille_eq23"
end_time = 1.0
output_every = 0
[domain]
periodic_x = [0.0, 0.0006]
[physics]
gravity = [1e-4, 0.0]
viscosity = 1e-6
[numerics]
dx = 5e-5
kernel = "KERNEL"
h = H
viscous_operator = "monaghan"
[turbulence]
model = "none"
[[fluid]]
box = { min = [0.0, 0.0], max = [0.0006, 1e-3] }
[[wall]]
polyline = [[-1e-3, 0.0], [2.2e-3, 0.0]]
fluid_side = "left"
[[wall]]
polyline = [[-1e-3, 1e-3], [2.2e-3, 1e-3]]
fluid_side = "right"
"#;

const L: f64 = 1e-3;
const NU: f64 = 1e-6;
const F: f64 = 1e-4;

/// Runs the flow to t = 1 s (about 10 L²/(π² ν): the start-up has decayed to e^{−10}) and
/// returns the L2 of the fluid's u against `F z (L − z) / (2 ν λ)`, over the peak
/// `F L² / (8ν)`, with λ the kernel's shear factor on the lattice, and λ.
fn steady_l2<K: SphKernel>(kernel: &str, h: f64) -> (f64, f64) {
    let text = POISEUILLE.replace("KERNEL", kernel).replace("H", &h.to_string());
    let c = case::parse(&text, Path::new("poiseuille_eq23.toml")).expect("case parses");
    let (mut sim, _) = setup::build(&c).expect("case builds");
    let dx = c.numerics.dx;
    let lambda = monaghan_shear_factor::<K, 2>(&Kernel::<K>::new(h * dx, 2), dx);
    while sim.time < 1.0 - 1e-12 {
        sim.advance().unwrap_or_else(|e| panic!("{kernel} h = {h}: {e}"));
    }
    let p = &sim.particles;
    let (mut e2, mut n) = (0.0, 0);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            let z = p.pos[1][i];
            let exact = F * z * (L - z) / (2.0 * NU * lambda);
            e2 += (p.vel[0][i] as f64 - exact).powi(2);
            n += 1;
        }
    }
    ((e2 / n as f64).sqrt() / (F * L * L / (8.0 * NU)), lambda)
}

/// Regression: with eq. 35's step alone eq. 23 with Wendland C2 (δt ν ρ = 2.19 > 2) blew up
/// and with the cubic spline (1.93) drifted to 21 % of the peak off its solution; each kernel
/// now lands within 1 % of the peak on the solution of λν.
#[test]
fn eq_23_poiseuille_is_stable_and_follows_its_lattice_viscosity_with_every_kernel() {
    let runs = [
        ("cubic", 1.5, steady_l2::<CubicSpline>("cubic", 1.5)),
        ("wendland2", 1.5, steady_l2::<WendlandC2>("wendland2", 1.5)),
        ("quartic", 1.3, steady_l2::<QuarticSpline>("quartic", 1.3)),
    ];
    for (name, h, (l2, lambda)) in runs {
        assert!(
            l2 < 0.01,
            "{name} h = {h} dx: L2 {l2} against the solution of λν, λ = {lambda}"
        );
        // The series solution itself is (1/λ − 1) √(8/15) away: the lattice's λ is what the
        // profile follows, not the continuum's 1.
        assert!(lambda < 0.95, "{name} h = {h} dx: λ = {lambda}");
    }
}

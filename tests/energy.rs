//! The energy budget of the scheme (`probes::energy`, the `energy` probe): eq. 20 (continuity)
//! and eq. 21 (momentum) conserve kinetic + potential + compression energy without viscosity
//! (the walls fixed), up to the time integrator's error, which shrinks with the step; the
//! viscous term (eq. 23) only dissipates.

use plunge::case;
use plunge::probes::{self, Energy};
use plunge::setup;
use std::path::Path;
use std::sync::OnceLock;

/// A 0.2 m × 0.2 m column collapsing in a 0.6 m tank, dx = 0.01 m, the paper's scheme:
/// `NU` is replaced by the eddy viscosity, `CFL` by the step's coefficient.
const COLLAPSE: &str = r#"
[case]
name = "collapse"
end_time = 0.3
[numerics]
scheme = "paper"
dx = 0.01
cfl = CFL
[turbulence]
model = "constant"
eddy_viscosity = NU
[[fluid]]
box = { min = [0.0, 0.0], max = [0.2, 0.2] }
[[wall]]
polyline = [[0.0, 0.5], [0.0, 0.0], [0.6, 0.0], [0.6, 0.5]]
"#;

/// The energies at the start and at t = 0.3 s (the front has hit the far wall), and the
/// largest |E(t) − E(0)| on the way (J/m).
fn collapse(nu: f64, cfl: f64) -> (Energy, Energy, f64) {
    collapse_with(nu, cfl, "")
}

/// [`collapse`] with `numerics` lines added to the case.
fn collapse_with(nu: f64, cfl: f64, numerics: &str) -> (Energy, Energy, f64) {
    let text = COLLAPSE
        .replace("NU", &nu.to_string())
        .replace("CFL", &format!("{cfl}\n{numerics}"));
    let c = case::parse(&text, Path::new("collapse.toml")).expect("case parses");
    let (mut sim, _) = setup::build(&c).expect("case builds");
    let start = probes::energy(&sim);
    let mut worst: f64 = 0.0;
    while sim.time < 0.3 {
        sim.advance().expect("the collapse runs");
        worst = worst.max((probes::energy(&sim).total() - start.total()).abs());
    }
    (start, probes::energy(&sim), worst)
}

/// The inviscid collapse at cfl 0.1, run once for the tests that compare with it.
fn inviscid_fine() -> &'static (Energy, Energy, f64) {
    static RUN: OnceLock<(Energy, Energy, f64)> = OnceLock::new();
    RUN.get_or_init(|| collapse(0.0, 0.1))
}

#[test]
fn the_probe_sums_the_columns_energies_at_rest() {
    let text = COLLAPSE.replace("NU", "0.0").replace("CFL", "0.2");
    let c = case::parse(&text, Path::new("collapse.toml")).expect("case parses");
    let start = probes::energy(&setup::build(&c).expect("case builds").0);
    assert_eq!(start.kinetic, 0.0);
    // ρ0 dx² per particle, centred at z = 0.1 m: ρ0 A g z̄ = 1000 · 0.04 · 9.81 · 0.1.
    assert!((start.potential - 39.24).abs() < 1e-9 * 39.24, "{}", start.potential);
    // Hydrostatic start: Σ m c0² (δρ/ρ0)² / 2 over the column, positive and small.
    assert!(start.compression > 0.0 && start.compression < 0.01 * start.potential);
}

#[test]
fn without_viscosity_the_energy_is_conserved_to_the_integrators_error() {
    crate::on_one_thread(|| {
        let (start, end, worst_coarse) = collapse(0.0, 0.2);
        let released = start.potential - end.potential;
        assert!(released > 10.0, "the column falls: {released} J/m released");
        assert!(end.kinetic > 0.3 * released, "into motion: {} J/m", end.kinetic);
        let (_, _, worst_fine) = *inviscid_fine();
        // Second order or better: halving the step divides the error by at least 3.
        assert!(
            worst_fine < worst_coarse / 3.0,
            "drift {worst_coarse} J/m at cfl 0.2, {worst_fine} J/m at cfl 0.1"
        );
        assert!(
            worst_fine < 2e-3 * released,
            "drift {worst_fine} J/m of {released} released"
        );
    })
}

#[test]
fn viscosity_only_dissipates() {
    crate::on_one_thread(|| {
        let (start, end, _) = collapse(1e-2, 0.1);
        let (_, inviscid, _) = *inviscid_fine();
        let lost = start.total() - end.total();
        let drift = (start.total() - inviscid.total()).abs();
        assert!(lost > 20.0 * drift, "dissipated {lost} J/m, inviscid drift {drift} J/m");
        assert!(
            end.kinetic < inviscid.kinetic,
            "{} vs {}",
            end.kinetic,
            inviscid.kinetic
        );
    })
}

#[test]
fn the_corrected_pressure_term_conserves_energy_with_its_dual_continuity() {
    // `pressure_gradient = "corrected"` takes B_a into continuity's fluid pairs as well
    // (`continuity::corrected_velocity_dot`), so the pressure's work is the compression
    // energy's change. Measured at cfl 0.1: drift 0.016 J/m of 20.6 J/m released (the
    // symmetric form's 0.0125); with the uncorrected continuity the column gains 1.29 J/m.
    crate::on_one_thread(|| {
        let (start, end, worst) = collapse_with(
            0.0,
            0.1,
            "pressure_gradient = \"corrected\"\npair_precision = \"double\"",
        );
        let released = start.potential - end.potential;
        assert!(released > 10.0, "the column falls: {released} J/m released");
        assert!(end.kinetic > 0.3 * released, "into motion: {} J/m", end.kinetic);
        assert!(worst < 2e-3 * released, "drift {worst} J/m of {released} released");
    })
}

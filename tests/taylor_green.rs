//! Taylor–Green vortex: the analytic initial state and the periodic-z keys. The decay rate
//! against b = −8π²/Re is the validation case `validation/taylor_green` (run at its quick size
//! by `tests/validation_library.rs`); other resolutions and options: `cargo run --release
//! --example taylor_green`.

use plunge::analytic::{TaylorGreen, TAYLOR_GREEN_RE100};
use std::path::Path;

const TG: TaylorGreen = TAYLOR_GREEN_RE100;

/// The initial state is the analytic one: the SPH acceleration of the vortex at t = 0
/// equals −∇p/ρ0 + ν∇²u, ∇p written out by hand here (regression: the pressure's sign was
/// once wrong in `TaylorGreen::pressure`, and a check against the same function could not
/// see it), within the discretisation error.
#[test]
fn taylor_green_initial_acceleration_matches_navier_stokes() {
    let mut errors = Vec::new();
    for n in [50, 100] {
        let c = plunge::case::parse(&TG.case_text(n, 0.1), Path::new("taylor_green.toml")).unwrap();
        let mut sim = plunge::setup::build(&c).unwrap().0;
        TG.initialise(&mut sim, c.numerics.dx);
        sim.rebuild_neighbours();
        sim.evaluate();
        let (k, p) = (TG.wavenumber(), &sim.particles);
        let (mut e2, mut r2) = (0.0, 0.0);
        for i in 0..p.len() {
            let x = [p.pos[0][i], p.pos[1][i]];
            let s = TG.shape(x);
            let grad_p = [
                0.5 * TG.rho0 * k * (2.0 * k * x[0]).sin(),
                0.5 * TG.rho0 * k * (2.0 * k * x[1]).sin(),
            ];
            for d in 0..2 {
                let a = -grad_p[d] / TG.rho0 - 2.0 * TG.nu * k * k * s[d];
                e2 += (p.acc[d][i] - a).powi(2);
                r2 += a * a;
            }
        }
        errors.push((e2 / r2).sqrt());
    }
    println!("relative L2 error of the initial acceleration: {errors:?}");
    assert!(errors[0] < 0.04 && errors[1] < 0.015, "{errors:?}");
    assert!(errors[1] < 0.5 * errors[0], "no convergence: {errors:?}");
}

#[test]
fn periodic_z_errors_name_the_key() {
    let text = TG
        .case_text(50, 0.1)
        .replace("periodic_z = [0.0, 1]", "periodic_z = [1.0, 0.0]");
    assert!(text.contains("periodic_z = [1.0, 0.0]"), "{text}");
    let e = plunge::case::parse(&text, Path::new("tg.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("domain.periodic_z") && e.contains("z_min < z_max"), "{e}");
    let short = TG
        .case_text(50, 0.1)
        .replace("periodic_z = [0.0, 1]", "periodic_z = [0.0, 0.1]");
    let c = plunge::case::parse(&short, Path::new("tg.toml")).unwrap();
    let e = format!("{:?}", plunge::setup::build(&c).unwrap_err());
    assert!(e.contains("domain.periodic_z") && e.contains("periodic length"), "{e}");
}

#[test]
fn delta_plus_defaults_are_sun_et_al() {
    let text =
        plunge::case::apply_override(&TG.case_text(50, 0.1), r#"numerics.shifting={kind="delta_plus"}"#).unwrap();
    let c = plunge::case::parse(&text, Path::new("tg.toml")).unwrap();
    assert_eq!(c.numerics.shifting.coefficient, 4.0);
    assert_eq!(c.numerics.shifting.anti_clumping, 0.2);
    let text = plunge::case::apply_override(&TG.case_text(50, 0.1), r#"numerics.shifting={kind="lind"}"#).unwrap();
    let c = plunge::case::parse(&text, Path::new("tg.toml")).unwrap();
    assert_eq!(c.numerics.shifting.coefficient, 2.0);
    assert_eq!(c.numerics.shifting.anti_clumping, 0.0);
}

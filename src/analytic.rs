//! Analytic reference flows for the validation library (docs/validation.md, case `taylor_green`).
//!
//! [`TaylorGreen`]: the decaying Taylor–Green vortex of a doubly periodic square box of side
//! `L`, an exact solution of the incompressible Navier–Stokes equations,
//!
//! $$ u = -U e^{bt} \cos kx \, \sin kz, \quad w = U e^{bt} \sin kx \, \cos kz, \quad
//!    p = -\tfrac14 \rho_0 U^2 e^{2bt} (\cos 2kx + \cos 2kz), $$
//!
//! with $k = 2\pi/L$ and the decay rate $b = -2\nu k^2$ ($= -8\pi^2/\mathrm{Re}$ for
//! $U = L = 1$, $\mathrm{Re} = UL/\nu$).

use crate::particles::{Kind, Real};
use crate::simulation::Simulation;
use std::f64::consts::PI;

/// The vortex of the validation case `validation/taylor_green`: U = 1 m/s, L = 1 m,
/// ν = 0.01 m²/s (Re = 100), ρ0 = 1000 kg/m³.
pub const TAYLOR_GREEN_RE100: TaylorGreen = TaylorGreen {
    u0: 1.0,
    length: 1.0,
    nu: 0.01,
    rho0: 1000.0,
    mean_pressure: 0.0,
};

/// The Taylor–Green vortex in a periodic box `[0, L)²`.
#[derive(Clone, Copy, Debug)]
pub struct TaylorGreen {
    /// Initial velocity amplitude U, m/s.
    pub u0: f64,
    /// Box side L, m.
    pub length: f64,
    /// Kinematic viscosity ν, m²/s.
    pub nu: f64,
    /// Reference density ρ0, kg/m³.
    pub rho0: f64,
    /// Mean pressure level p_m, Pa, added to the analytic pressure when the particles are
    /// initialised. Incompressible flow leaves the pressure level free; in a closed periodic
    /// box a weakly compressible fluid keeps the mean density it starts with (its volume
    /// Σ m/ρ is the box's), so this is the box's background pressure: p_m above the largest
    /// tension ρ0 U²/2 keeps the pressure positive everywhere (no tensile instability).
    pub mean_pressure: f64,
}

impl TaylorGreen {
    /// Wavenumber k = 2π / L, 1/m.
    pub fn wavenumber(&self) -> f64 {
        2.0 * PI / self.length
    }

    /// Decay rate of the velocity, b = −2 ν k², 1/s.
    pub fn decay_rate(&self) -> f64 {
        -2.0 * self.nu * self.wavenumber().powi(2)
    }

    /// The velocity shape at unit amplitude at `x` (m): (−cos kx sin kz, sin kx cos kz).
    pub fn shape(&self, x: [f64; 2]) -> [f64; 2] {
        let k = self.wavenumber();
        let (sx, cx) = (k * x[0]).sin_cos();
        let (sz, cz) = (k * x[1]).sin_cos();
        [-cx * sz, sx * cz]
    }

    /// Velocity (m/s) at `x` (m) and time `t` (s).
    pub fn velocity(&self, x: [f64; 2], t: f64) -> [f64; 2] {
        let a = self.u0 * (self.decay_rate() * t).exp();
        self.shape(x).map(|s| a * s)
    }

    /// Pressure (Pa) at `x` (m) and time `t` (s).
    pub fn pressure(&self, x: [f64; 2], t: f64) -> f64 {
        let k = self.wavenumber();
        let a = self.u0 * (self.decay_rate() * t).exp();
        -0.25 * self.rho0 * a * a * ((2.0 * k * x[0]).cos() + (2.0 * k * x[1]).cos())
    }

    /// The case of the Taylor–Green validation (docs/validation.md, case `taylor_green`), as
    /// case-file text: the box `[0, L)²` periodic in x and z filled at `n` particles per side, ν =
    /// `nu` as the molecular viscosity, no turbulence model, no gravity, c0 = 10 U, the default
    /// kernel, h and integrator, run to `end_time` (s) without output. Build it with `case::parse`
    /// and `setup::build`, then [`TaylorGreen::initialise`].
    pub fn case_text(&self, n: usize, end_time: f64) -> String {
        format!(
            r#"[case]
name = "taylor_green"
end_time = {end_time}
output_every = 0
probe_every = {probe}
checkpoint_every = 0

[physics]
density = {rho0}
gravity = [0.0, 0.0]
sound_speed = {c0}
viscosity = {nu}

[numerics]
dx = {dx}

[turbulence]
model = "none"

[domain]
periodic_x = [0.0, {l}]
periodic_z = [0.0, {l}]

[[fluid]]
box = {{ min = [0.0, 0.0], max = [{l}, {l}] }}
"#,
            probe = end_time / 10.0,
            rho0 = self.rho0,
            c0 = 10.0 * self.u0,
            nu = self.nu,
            dx = self.length / n as f64,
            l = self.length,
        )
    }

    /// Puts the fluid particles of `sim` on the vortex at t = 0: velocity, and the density of
    /// the analytic pressure plus `mean_pressure` by the inverse equation of state, the mass kept at ρ·V with V the
    /// lattice volume `dx²` (m), so that the particle volume m/ρ stays `dx²`. The integrator's
    /// previous-step state (verlet) is set to the same values.
    pub fn initialise(&self, sim: &mut Simulation<2>, dx: f64) {
        let eos = sim.params.eos;
        let p = &mut sim.particles;
        for i in 0..p.len() {
            if p.kind[i] != Kind::Fluid {
                continue;
            }
            let x = [p.pos[0][i], p.pos[1][i]];
            let u = self.velocity(x, 0.0);
            let rho = eos.density(self.pressure(x, 0.0) + self.mean_pressure);
            for d in 0..2 {
                p.vel[d][i] = u[d] as Real;
                if !p.vel_prev[d].is_empty() {
                    p.vel_prev[d][i] = u[d] as Real;
                }
            }
            p.rho[i] = rho as Real;
            if !p.rho_prev.is_empty() {
                p.rho_prev[i] = rho as Real;
            }
            p.mass[i] = (rho * dx * dx) as Real;
        }
    }

    /// The vortex amplitude carried by the particles (m/s): the mass-weighted least-squares
    /// projection of their velocity on the shape at their current positions,
    /// `Σ m u·ŝ / Σ m ŝ·ŝ`. Equals U e^{bt} for the exact solution.
    pub fn amplitude(&self, sim: &Simulation<2>) -> f64 {
        let p = &sim.particles;
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..p.len() {
            if p.kind[i] != Kind::Fluid {
                continue;
            }
            let s = self.shape([p.pos[0][i], p.pos[1][i]]);
            let m = p.mass[i] as f64;
            num += m * (p.vel[0][i] as f64 * s[0] + p.vel[1][i] as f64 * s[1]);
            den += m * (s[0] * s[0] + s[1] * s[1]);
        }
        num / den
    }
}

/// The exponential rate (1/s) of `samples` `(t, a)` with `t ≥ from`: the least-squares slope
/// of ln a against t. `NaN` with fewer than two such samples or a non-positive amplitude.
pub fn fit_decay_rate(samples: &[(f64, f64)], from: f64) -> f64 {
    let pts: Vec<(f64, f64)> = samples
        .iter()
        .filter(|s| s.0 >= from)
        .map(|&(t, a)| (t, a.ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 || pts.iter().any(|p| !p.1.is_finite()) {
        return f64::NAN;
    }
    let (mt, ml) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - ml)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The field satisfies the incompressible Navier–Stokes equations: ∇·u = 0, and
    /// ∂u/∂t + (u·∇)u = −∇p/ρ0 + ν∇²u, checked by central differences at a few points.
    #[test]
    fn fitted_decay_rate_of_an_exponential_is_exact() {
        let s: Vec<(f64, f64)> = (0..50)
            .map(|i| (0.02 * i as f64, 3.0 * (-0.79 * 0.02 * i as f64).exp()))
            .collect();
        assert!((fit_decay_rate(&s, 0.2) + 0.79).abs() < 1e-12);
        assert!(fit_decay_rate(&s, 5.0).is_nan());
    }

    #[test]
    fn taylor_green_solves_navier_stokes() {
        let tg = TaylorGreen {
            u0: 1.0,
            length: 1.0,
            nu: 0.01,
            rho0: 1000.0,
            mean_pressure: 0.0,
        };
        assert!((tg.decay_rate() + 8.0 * PI * PI / 100.0).abs() < 1e-12);
        let e = 1e-4;
        for &(x, z, t) in &[(0.13, 0.71, 0.0), (0.4, 0.05, 0.3), (0.9, 0.55, 1.1)] {
            let u = |x: f64, z: f64, t: f64| tg.velocity([x, z], t);
            let p = |x: f64, z: f64| tg.pressure([x, z], t);
            let ddx = |f: &dyn Fn(f64, f64) -> f64| (f(x + e, z) - f(x - e, z)) / (2.0 * e);
            let ddz = |f: &dyn Fn(f64, f64) -> f64| (f(x, z + e) - f(x, z - e)) / (2.0 * e);
            let lap = |f: &dyn Fn(f64, f64) -> f64| {
                (f(x + e, z) + f(x - e, z) + f(x, z + e) + f(x, z - e) - 4.0 * f(x, z)) / (e * e)
            };
            let div = ddx(&|x, z| u(x, z, t)[0]) + ddz(&|x, z| u(x, z, t)[1]);
            assert!(div.abs() < 1e-6, "div u = {div}");
            let v = u(x, z, t);
            for d in 0..2 {
                let c = |x: f64, z: f64| u(x, z, t)[d];
                let dudt = (u(x, z, t + e)[d] - u(x, z, t - e)[d]) / (2.0 * e);
                let adv = v[0] * ddx(&c) + v[1] * ddz(&c);
                let grad_p = if d == 0 { ddx(&p) } else { ddz(&p) };
                let res = dudt + adv + grad_p / tg.rho0 - tg.nu * lap(&c);
                assert!(res.abs() < 1e-4, "momentum residual {res} in component {d}");
            }
        }
    }
}

//! The command line: `plunge run | check`. Parses arguments (clap), loads the case, drives
//! [`crate::run`], shows progress (indicatif on a terminal, log lines otherwise) and maps
//! errors to exit statuses: 0 success, 1 I/O failure, 2 bad input, 3 instability.

use crate::case;
use crate::run::{self, Observer, Progress, RunError};
use clap::{Parser, Subcommand};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// plunge: weakly compressible SPH for breaking waves.
#[derive(Parser, Debug)]
#[command(name = "plunge", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a case.
    Run {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder (default: out/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a key of the case, e.g. --set numerics.dx=0.02 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Number of threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Plain log lines instead of a progress bar, even on a terminal.
        #[arg(long)]
        quiet: bool,
    },
    /// Validate a case and print particle counts, time step, memory and run-time estimates.
    Check {
        /// The case file (TOML).
        case: PathBuf,
        /// Override a key of the case (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

/// Loads a case file with `--set` overrides applied.
pub fn load_case(path: &Path, sets: &[String]) -> Result<case::schema::Case, case::CaseError> {
    if sets.is_empty() {
        return case::load(path);
    }
    let text = std::fs::read_to_string(path).map_err(|e| case::CaseError::io(path, &e))?;
    let mut text = text;
    for s in sets {
        text = case::apply_override(&text, s).map_err(|e| e.in_file(path))?;
    }
    case::parse(&text, path)
}

struct Terminal {
    bar: Option<indicatif::ProgressBar>,
    last_log: Instant,
    every: f64,
}

impl Terminal {
    fn new(end_time: f64, fancy: bool) -> Self {
        let bar = fancy.then(|| {
            let b = indicatif::ProgressBar::new(1_000_000);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:40.cyan/blue} t = {msg} (eta {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        let _ = end_time;
        Terminal {
            bar,
            last_log: Instant::now(),
            every: 10.0,
        }
    }
}

impl Observer for Terminal {
    fn progress(&mut self, p: &Progress) {
        let frac = (p.time / p.end_time).clamp(0.0, 1.0);
        if let Some(b) = &self.bar {
            b.set_position((frac * 1e6) as u64);
            b.set_message(format!(
                "{:.4} / {:.4} s, step {}, dt {:.2e} s, {:.0} steps/s",
                p.time, p.end_time, p.step, p.dt, p.steps_per_second
            ));
        } else if self.last_log.elapsed().as_secs_f64() >= self.every {
            self.last_log = Instant::now();
            let left = if frac > 0.0 {
                p.elapsed * (1.0 - frac) / frac
            } else {
                f64::NAN
            };
            eprintln!(
                "t = {:.4} / {:.4} s ({:.1} %), step {}, dt {:.2e} s, {:.0} steps/s, {:.0} s left",
                p.time,
                p.end_time,
                100.0 * frac,
                p.step,
                p.dt,
                p.steps_per_second,
                left
            );
        }
    }
    fn message(&mut self, msg: &str) {
        match &self.bar {
            Some(b) => b.println(msg),
            None => eprintln!("{msg}"),
        }
    }
}

/// Runs the command line; returns the process exit status.
pub fn main_with(cli: Cli) -> ExitCode {
    match cli.command {
        Command::Run {
            case: path,
            out,
            set,
            threads,
            quiet,
        } => {
            if let Some(n) = threads {
                if n == 0 {
                    eprintln!("error: --threads 0: the thread count must be at least 1");
                    return ExitCode::from(2);
                }
                if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
                    eprintln!("error: could not set up {n} threads: {e}");
                    return ExitCode::from(1);
                }
            }
            let c = match load_case(&path, &set) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("{e}");
                    return ExitCode::from(2);
                }
            };
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&c.name));
            let fancy = !quiet && std::io::stderr().is_terminal();
            let mut term = Terminal::new(c.end_time, fancy);
            eprintln!("plunge: running {} into {}", path.display(), out.display());
            let r = run::run(&c, &path, &out, &mut term);
            if let Some(b) = &term.bar {
                b.finish_and_clear();
            }
            match r {
                Ok(s) => {
                    eprintln!(
                        "done: {} particles ({} fluid, {} edge, {} dummy), {} steps to t = {:.4} s in {:.1} s ({:.3e} particle-steps/s); outputs in {}",
                        s.particles.total,
                        s.particles.fluid,
                        s.particles.edge,
                        s.particles.dummy,
                        s.steps,
                        s.simulated_time,
                        s.wall_seconds,
                        s.particle_steps_per_second,
                        out.display()
                    );
                    ExitCode::SUCCESS
                }
                Err(e @ RunError::Setup { .. }) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
                Err(RunError::Unstable(e, _)) => {
                    eprintln!(
                        "error: the run became unstable and was stopped: {e}\noutputs up to that point are in {}",
                        out.display()
                    );
                    ExitCode::from(3)
                }
                Err(e @ RunError::Io { .. }) => {
                    eprintln!("error: {e}");
                    ExitCode::from(1)
                }
            }
        }
        Command::Check { case: path, set } => {
            let c = match load_case(&path, &set) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("{e}");
                    return ExitCode::from(2);
                }
            };
            match crate::setup::build(&c) {
                Ok((sim, rep)) => {
                    print!("{}", check_report(&c, &sim, &rep));
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {}: {e}", path.display());
                    ExitCode::from(2)
                }
            }
        }
    }
}

/// Bytes of memory per particle of the solver's arrays (2D, f64 fields, with the grid).
pub const BYTES_PER_PARTICLE: usize = 2 * 8 // position
    + 2 * 8 * 3 // velocity, acceleration, symplectic backup velocity
    + 2 * 8 // backup position
    + 8 * 12 // rho, mass, k, eps, p, drho, nu_t, strain, dk, deps, backup rho, permute scratch
    + 1 + 4 + 4 + 4; // kind, id, cell, permutation

/// The text `plunge check` prints.
pub fn check_report(
    c: &case::schema::Case,
    sim: &crate::simulation::Simulation<2>,
    rep: &crate::setup::SetupReport,
) -> String {
    let n = sim.particles.len();
    let p = &sim.params;
    let gmag = (p.gravity[0].powi(2) + p.gravity[1].powi(2)).sqrt();
    let nu = p.viscosity
        + if matches!(p.turbulence.model, case::schema::TurbulenceModel::Constant) {
            p.turbulence.eddy_viscosity
        } else {
            0.0
        };
    let (dt, lim) = match p.time_step {
        case::schema::TimeStep::Fixed(dt) => (dt, "fixed".to_string()),
        case::schema::TimeStep::Adaptive => {
            let (dt, l) = p.limits.step(p.h, p.eos.c0, gmag, nu);
            (dt, format!("adaptive, initially limited by {l:?}"))
        }
    };
    let evals = if matches!(p.integrator, case::schema::Integrator::Symplectic) {
        2.0
    } else {
        1.0
    };
    let steps = (c.end_time / dt).ceil();
    // Measured throughput on the 2-core reference machine is in docs/performance.md; use a
    // conservative single-evaluation rate for the estimate.
    let rate = 2.0e6 / evals;
    let secs = n as f64 * steps / rate;
    let mem = n * BYTES_PER_PARTICLE;
    let frames = if c.output_every > 0.0 {
        (c.end_time / c.output_every).floor() as usize + 1
    } else {
        0
    };
    let frame_bytes = n * (3 * 8 + 3 * 8 + 6 * 8 + 5) + 2000;
    format!(
        "case {name}: ok\n\
         particles: {n} ({f} fluid, {e} edge, {d} dummy); {dropped} fluid lattice points dropped at walls\n\
         walls: fluid side {sides}\n\
         dx = {dx} m, h = {h:.5} m, kernel {kernel:?}, support {sup:.5} m\n\
         sound speed: {c0:.3} m/s{cdef}\n\
         time step: {dt:.3e} s ({lim}); about {steps} steps to t = {end} s, integrator {integ:?}\n\
         memory: about {mem_mb:.1} MB ({bpp} bytes per particle)\n\
         output: {frames} frames, about {out_mb:.1} MB\n\
         estimated run time: {secs:.0} s at {rate:.1e} particle-steps/s\n",
        name = c.name,
        f = rep.fluid,
        e = rep.edge,
        d = rep.dummy,
        dropped = rep.dropped_near_walls,
        sides = rep.wall_sides.join(", "),
        dx = p.dx,
        h = p.h,
        kernel = p.kernel,
        sup = p.support(),
        c0 = p.eos.c0,
        cdef = if rep.sound_speed_default {
            " (default: 10 × the largest speed of the case)"
        } else {
            ""
        },
        end = c.end_time,
        integ = p.integrator,
        mem_mb = mem as f64 / 1e6,
        bpp = BYTES_PER_PARTICLE,
        out_mb = (frames * frame_bytes) as f64 / 1e6,
    )
}

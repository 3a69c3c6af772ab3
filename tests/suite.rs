//! The integration tests, one module per file of `tests/` (one test binary: see
//! `autotests = false` in Cargo.toml). Run one file with `cargo test --test suite <file>::`,
//! e.g. `cargo test --release --test suite clean_pressure::`.

#[path = "case_errors.rs"]
mod case_errors;
#[path = "checkpoint.rs"]
mod checkpoint;
#[path = "clean_pressure.rs"]
mod clean_pressure;
#[path = "cli.rs"]
mod cli;
#[path = "determinism.rs"]
mod determinism;
#[path = "energy.rs"]
mod energy;
#[path = "flume.rs"]
mod flume;
#[path = "hostile_geometry.rs"]
mod hostile_geometry;
#[path = "instability.rs"]
mod instability;
#[path = "io_plot.rs"]
mod io_plot;
#[path = "io_writers.rs"]
mod io_writers;
#[path = "neighbour_reuse.rs"]
mod neighbour_reuse;
#[path = "pair_once.rs"]
mod pair_once;
#[path = "physics_operators.rs"]
mod physics_operators;
#[path = "resources.rs"]
mod resources;
#[path = "resume_kill.rs"]
mod resume_kill;
#[path = "shipped_cases.rs"]
mod shipped_cases;
#[path = "still_beach.rs"]
mod still_beach;
#[path = "taylor_green.rs"]
mod taylor_green;
#[path = "turbulence.rs"]
mod turbulence;
#[path = "validation_library.rs"]
mod validation_library;
#[path = "validation_quick.rs"]
mod validation_quick;
#[path = "validation_turbulence.rs"]
mod validation_turbulence;
#[path = "viscous_stability.rs"]
mod viscous_stability;
#[path = "wall_pressure.rs"]
mod wall_pressure;
#[path = "watch.rs"]
mod watch;

/// Runs `f` on a pool of one thread. The harness runs tests side by side, one per core; a
/// solver run on the global pool would spread every test over all the cores, and the tests
/// would wait on each other's threads. Results do not depend on the thread count
/// (`determinism`); the tests that check several thread counts build their own pools.
pub fn on_one_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool of one thread")
        .install(f)
}

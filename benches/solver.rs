//! Criterion benches of the hot parts, on the benchmark dam break (`cases/bench/dam_break.toml`,
//! about 23 000 particles): neighbour search build (cell list + reorder) and query (a pass
//! over every particle's neighbours), the fused density + force pass (`evaluate`), and a
//! whole step (`advance`). Run with `cargo bench --bench solver`; `PLUNGE_BENCH_DX=0.02` uses
//! a coarser spacing.

use criterion::{criterion_group, criterion_main, Criterion};
use plunge::bench::{self, Problem};
use std::hint::black_box;
use std::time::Duration;

fn problem() -> Problem {
    let mut p = bench::problems()
        .into_iter()
        .find(|p| p.name == "dam_break")
        .expect("dam_break problem");
    if let Ok(dx) = std::env::var("PLUNGE_BENCH_DX") {
        p.overrides = vec![format!("numerics.dx={dx}")];
    }
    p
}

fn solver(c: &mut Criterion) {
    let p = problem();
    let (_, mut sim) = bench::build(&p).expect("benchmark case builds");
    // A few steps so that the state is not the lattice start.
    for _ in 0..5 {
        sim.advance().expect("warm-up steps");
    }
    let mut g = c.benchmark_group("dam_break");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("neighbours_build", |b| b.iter(|| sim.rebuild_neighbours()));
    g.bench_function("neighbours_query", |b| b.iter(|| black_box(bench::count_pairs(&sim))));
    g.bench_function("density_force_pass", |b| b.iter(|| black_box(sim.evaluate())));
    g.bench_function("step", |b| b.iter(|| black_box(sim.advance().expect("step"))));
    g.finish();
}

criterion_group!(benches, solver);
criterion_main!(benches);

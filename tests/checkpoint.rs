//! Checkpoints: round trip, restart bit-identity in-process, refusal of damaged, truncated and
//! foreign files with a clear message, and a fuzzed reader that never panics.

use plunge::case;
use plunge::checkpoint::{self, CheckpointError};
use plunge::schedule::{OutputCursors, RunState, RunStats};
use plunge::setup;
use plunge::simulation::Simulation;
use proptest::prelude::*;
use std::path::Path;

const CASE: &str = r#"
[case]
name = "ckpt"
end_time = 0.05
[numerics]
dx = 0.04
integrator = "symplectic"
[turbulence]
model = "constant"
eddy_viscosity = 1e-4
[[fluid]]
box = { min = [0.0, 0.0], max = [0.4, 0.6] }
[[wall]]
polyline = [[0.0, 0.8], [0.0, 0.0], [1.0, 0.0], [1.0, 0.8]]
[[probe]]
name = "p"
kind = "pressure"
at = [1.0, 0.02]
[[probe]]
name = "surface"
kind = "profile"
times = [0.01, 0.02]
"#;

fn case() -> case::Case {
    case::parse(CASE, Path::new("ckpt.toml")).unwrap()
}

fn state(c: &case::Case, sim: &Simulation<2>) -> RunState {
    let mut cursors = OutputCursors::new(c);
    cursors.next_probe = 0.0123;
    cursors.frame_no = 7;
    cursors.profiles_done[1][0] = true;
    RunState {
        cursors,
        stats: RunStats::new(sim.fluid_mass(), sim.fluid_volume()),
    }
}

/// Every persistent bit of the state, for comparisons.
fn bits(sim: &Simulation<2>) -> Vec<u64> {
    let p = &sim.particles;
    let mut v = vec![sim.time.to_bits(), sim.step, p.len() as u64];
    for i in 0..p.len() {
        v.extend([
            p.id[i] as u64,
            p.kind[i] as u64,
            p.pos[0][i].to_bits(),
            p.pos[1][i].to_bits(),
            p.vel[0][i].to_bits(),
            p.vel[1][i].to_bits(),
            p.rho[i].to_bits(),
            p.mass[i].to_bits(),
            p.k[i].to_bits() as u64,
            p.eps[i].to_bits() as u64,
        ]);
    }
    v
}

fn advanced(steps: usize) -> (case::Case, Simulation<2>) {
    advanced_case(case(), steps)
}

/// `c` built, evaluated and advanced by `steps` steps.
fn advanced_case(c: case::Case, steps: usize) -> (case::Case, Simulation<2>) {
    let (mut sim, _) = setup::build(&c).unwrap();
    sim.rebuild_neighbours();
    sim.evaluate();
    for _ in 0..steps {
        sim.advance().unwrap();
    }
    (c, sim)
}

#[test]
fn round_trip_keeps_every_persistent_field_and_the_run_state() {
    let (c, sim) = advanced(20);
    let st = state(&c, &sim);
    let bytes = checkpoint::encode(&sim, &st, checkpoint::case_hash(&c));
    let ck = checkpoint::decode::<2>(&bytes, Path::new("x.bin")).unwrap();
    assert_eq!(ck.state, st);
    assert_eq!(ck.step, 20);
    assert_eq!(ck.time.to_bits(), sim.time.to_bits());
    assert_eq!(ck.last.dt.to_bits(), sim.last.dt.to_bits());
    assert_eq!(ck.walls.anchor, sim.walls.anchor);
    assert_eq!(ck.walls.wall, sim.walls.wall);
    let (mut fresh, _) = setup::build(&c).unwrap();
    checkpoint::restore(&mut fresh, ck, Path::new("x.bin")).unwrap();
    assert_eq!(bits(&fresh), bits(&sim));
}

/// Restart at the first step from 30 on that rebuilds the neighbour list (where `plunge run`
/// takes its checkpoints), run 30 more == 30 more without stopping, bit for bit.
#[test]
fn restart_continues_bit_identically() {
    restart_at_a_rebuild(case());
}

/// The same with the walls' density taken from the fluid (Adami et al.'s pressure, mDBC's
/// extrapolation), which a resumed run recomputes from the checkpointed fluid.
#[test]
fn walls_from_the_fluid_restart_bit_identically() {
    for source in ["fluid", "mdbc"] {
        let text = CASE.replace(
            "integrator = \"symplectic\"",
            &format!("integrator = \"symplectic\"\nwall_pressure = \"{source}\""),
        );
        assert!(text.contains(source));
        restart_at_a_rebuild(case::parse(&text, Path::new("walls.toml")).unwrap());
        // and under `verlet`, whose n−1 state holds the walls' density too
        let verlet = text.replace(
            "integrator = \"symplectic\"",
            "integrator = \"verlet\"\nrebuild_every_step = true",
        );
        verlet_restart(case::parse(&verlet, Path::new("walls_verlet.toml")).unwrap());
    }
}

/// Advances `c` 30 steps and on to the next step that rebuilds, checkpoints there, and checks
/// that 30 steps from the checkpoint == 30 more without stopping, bit for bit.
fn restart_at_a_rebuild(c: case::Case) {
    let (c, mut sim) = advanced_case(c, 30);
    let mut waited = 0;
    while !sim.next_step_rebuilds() {
        sim.advance().unwrap();
        waited += 1;
    }
    assert!(waited as u64 <= plunge::simulation::MAX_STEPS_BETWEEN_REBUILDS);
    let bytes = checkpoint::encode(&sim, &state(&c, &sim), checkpoint::case_hash(&c));
    for _ in 0..30 {
        sim.advance().unwrap();
    }
    let (mut resumed, _) = setup::build(&c).unwrap();
    let ck = checkpoint::decode::<2>(&bytes, Path::new("x.bin")).unwrap();
    checkpoint::restore(&mut resumed, ck, Path::new("x.bin")).unwrap();
    resumed.rebuild_neighbours();
    resumed.evaluate();
    for _ in 0..30 {
        resumed.advance().unwrap();
    }
    assert_eq!(bits(&resumed), bits(&sim), "restart changed the result");
}

/// `bits` plus the `verlet` integrator's n−1 state.
fn bits_with_prev(sim: &Simulation<2>) -> Vec<u64> {
    let p = &sim.particles;
    let mut v = bits(sim);
    v.push(p.rho_prev.len() as u64);
    for i in 0..p.rho_prev.len() {
        v.extend([
            p.vel_prev[0][i].to_bits(),
            p.vel_prev[1][i].to_bits(),
            p.rho_prev[i].to_bits(),
        ]);
    }
    v
}

fn verlet_case() -> case::Case {
    case::parse(
        &CASE.replace(
            "integrator = \"symplectic\"",
            "integrator = \"verlet\"\nrebuild_every_step = true",
        ),
        Path::new("verlet.toml"),
    )
    .unwrap()
}

/// The `verlet` integrator keeps state between steps (u and ρ at n−1, the steps since its
/// periodic Euler step): format 2 stores it, so a restart at step 37 (three steps before the
/// Euler step of step 40) then 53 steps == 90 steps without stopping, bit for bit. (The
/// neighbour list is rebuilt at every step here, so that step 37 may be the checkpoint's.)
#[test]
fn verlet_restart_continues_bit_identically() {
    verlet_restart(verlet_case());
}

/// The same with the k-ε closure, whose k and ε the `verlet` integrator advances at every
/// step from the checkpointed k and ε at n (no n−1 copies): bit-identical too, and k has
/// left its initial value by then.
#[test]
fn verlet_k_epsilon_restart_continues_bit_identically() {
    let text = CASE
        .replace(
            "integrator = \"symplectic\"",
            "integrator = \"verlet\"\nrebuild_every_step = true",
        )
        .replace(
            "model = \"constant\"\neddy_viscosity = 1e-4",
            "model = \"k_epsilon\"\ninitial_k = 1e-4\ninitial_epsilon = 1e-3\n[physics]\nviscosity = 1e-6",
        );
    let c = case::parse(&text, Path::new("verlet_keps.toml")).unwrap();
    let sim = verlet_restart(c);
    let p = &sim.particles;
    let moved =
        (0..p.len()).any(|i| p.kind[i] == plunge::particles::Kind::Fluid && (p.k[i] as f64 - 1e-4).abs() > 1e-6);
    assert!(moved, "k did not evolve under verlet");
}

/// Restart at step 37, then 53 steps == 90 steps without stopping, bit for bit; returns the
/// run that did not stop.
fn verlet_restart(c: case::Case) -> Simulation<2> {
    let (mut sim, _) = setup::build(&c).unwrap();
    sim.rebuild_neighbours();
    sim.evaluate();
    for _ in 0..37 {
        sim.advance().unwrap();
    }
    assert_eq!(
        sim.particles.rho_prev.len(),
        sim.particles.len(),
        "verlet keeps an n-1 state"
    );
    let bytes = checkpoint::encode(&sim, &state(&c, &sim), checkpoint::case_hash(&c));
    for _ in 0..53 {
        sim.advance().unwrap();
    }
    let (mut resumed, _) = setup::build(&c).unwrap();
    let ck = checkpoint::decode::<2>(&bytes, Path::new("x.bin")).unwrap();
    assert_eq!(ck.verlet_count, 37);
    checkpoint::restore(&mut resumed, ck, Path::new("x.bin")).unwrap();
    resumed.rebuild_neighbours();
    resumed.evaluate();
    for _ in 0..53 {
        resumed.advance().unwrap();
    }
    assert_eq!(
        bits_with_prev(&resumed),
        bits_with_prev(&sim),
        "verlet restart changed the result"
    );
    sim
}

fn encoded() -> (case::Case, Vec<u8>) {
    let (c, sim) = advanced(3);
    let st = state(&c, &sim);
    let b = checkpoint::encode(&sim, &st, checkpoint::case_hash(&c));
    (c, b)
}

#[test]
fn damaged_truncated_and_foreign_files_are_refused_clearly() {
    let (c, good) = encoded();
    let p = Path::new("run/checkpoints/ckpt_0000000003.bin");
    // Truncated.
    let e = checkpoint::decode::<2>(&good[..good.len() - 100], p).unwrap_err();
    assert!(matches!(e, CheckpointError::Truncated { .. }), "{e}");
    assert!(e.to_string().contains("ckpt_0000000003.bin") && e.to_string().contains("truncated"));
    // One flipped bit in the particle data.
    let mut bad = good.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x10;
    let e = checkpoint::decode::<2>(&bad, p).unwrap_err();
    assert!(matches!(e, CheckpointError::Corrupt { .. }), "{e}");
    assert!(e.to_string().contains("damaged"));
    // Not a checkpoint at all.
    let e = checkpoint::decode::<2>(b"[case]\nname = \"x\"\n", p).unwrap_err();
    assert!(matches!(e, CheckpointError::NotACheckpoint { .. }), "{e}");
    // Another format version, format 1 (without the verlet state) and format 2 (without the
    // watch's density excursion).
    let mut v2 = good.clone();
    v2[8] = 99;
    let e = checkpoint::decode::<2>(&v2, p).unwrap_err();
    assert!(matches!(e, CheckpointError::Version { found: 99, .. }), "{e}");
    for old in [1u8, 2] {
        v2[8] = old;
        let e = checkpoint::decode::<2>(&v2, p).unwrap_err();
        assert!(
            matches!(e, CheckpointError::Version { found, expected: 3, .. } if found == old as u32),
            "{e}"
        );
        assert!(
            e.to_string().contains(&format!("version {old}")) && e.to_string().contains("version 3"),
            "{e}"
        );
    }
    // Another case.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("ckpt_0000000003.bin");
    std::fs::write(&f, &good).unwrap();
    let mut other = c.clone();
    other.numerics.dx = 0.05;
    let e = checkpoint::read_for_case::<2>(&f, checkpoint::case_hash(&other)).unwrap_err();
    assert!(matches!(e, CheckpointError::ForeignCase { .. }), "{e}");
    // end_time may change, and the watch's density band (a stopped run goes on with a wider one).
    let mut longer = c.clone();
    longer.end_time = 5.0;
    longer.checkpoint_every = 30.0;
    longer.numerics.max_density_deviation = 0.3;
    longer.numerics.density_band_window = 0.0;
    longer.numerics.density_hard_limit = Some(0.6);
    assert!(checkpoint::read_for_case::<2>(&f, checkpoint::case_hash(&longer)).is_ok());
    // The band is not ignored otherwise: a physics key still makes it foreign.
    let mut viscous = longer.clone();
    viscous.physics.viscosity = 1e-3;
    let e = checkpoint::read_for_case::<2>(&f, checkpoint::case_hash(&viscous)).unwrap_err();
    assert!(matches!(e, CheckpointError::ForeignCase { .. }), "{e}");
}

#[test]
fn save_keeps_the_two_newest_and_load_falls_back_past_a_damaged_one() {
    let (c, mut sim) = advanced(1);
    let st = state(&c, &sim);
    let h = checkpoint::case_hash(&c);
    let dir = tempfile::tempdir().unwrap();
    let mut written = Vec::new();
    for _ in 0..4 {
        sim.advance().unwrap();
        written.push(checkpoint::save(dir.path(), &sim, &st, h).unwrap());
    }
    let kept = checkpoint::list(dir.path());
    assert_eq!(kept.len(), 2);
    assert_eq!(kept[0].1, written[3]);
    assert_eq!(kept[1].1, written[2]);
    // Damage the newest: the previous one is used, the newest is reported.
    let mut b = std::fs::read(&written[3]).unwrap();
    let n = b.len();
    b.truncate(n - 7);
    std::fs::write(&written[3], &b).unwrap();
    let (found, refused) = checkpoint::load_latest::<2>(dir.path(), h);
    let (path, ck) = found.unwrap();
    assert_eq!(path, written[2]);
    assert_eq!(ck.step, 4);
    assert_eq!(refused.len(), 1);
    assert!(matches!(refused[0], CheckpointError::Truncated { .. }));
}

/// A header whose particle count is huge (2⁶⁴ − 1) is refused before any allocation (the count
/// times the element size must not overflow either).
#[test]
fn huge_particle_count_is_refused_without_allocating() {
    let (_, good) = encoded();
    let mut body = good[..good.len() - 4].to_vec();
    // n particles is the u64 after the header's 1-byte limiter code.
    let at = 8 + 4 + 8 + 4 + 4 + 8 + 8 + 8 + 3 * 8 + 1;
    body[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
    let e = checkpoint::decode_unchecked_for_fuzz(&body).unwrap_err();
    assert!(e.contains("particle count"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    /// Arbitrary bytes: refused, never a panic.
    #[test]
    fn reader_never_panics_on_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = checkpoint::decode::<2>(&bytes, Path::new("f.bin"));
        let _ = checkpoint::decode_unchecked_for_fuzz(&bytes);
    }

    /// A valid checkpoint (symplectic, or verlet with its n−1 state) with bytes overwritten and
    /// the checksum recomputed (so the damage reaches the content checks), or cut anywhere:
    /// refused or accepted, never a panic.
    #[test]
    fn reader_never_panics_on_mutated_checkpoints(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
        verlet in any::<bool>(),
    ) {
        let (_, good) = if verlet { encoded_verlet_cached() } else { encoded_cached() };
        let mut body = good[..good.len() - 4].to_vec();
        for (i, v) in &edits {
            let i = i.index(body.len());
            body[i] = *v;
        }
        let _ = checkpoint::decode_unchecked_for_fuzz(&body);
        let mut whole = body.clone();
        whole.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
        let _ = checkpoint::decode::<2>(&whole, Path::new("f.bin"));
        let _ = checkpoint::decode::<2>(&good[..cut.index(good.len())], Path::new("f.bin"));
        let _ = checkpoint::decode_unchecked_for_fuzz(&body[..cut.index(body.len())]);
    }
}

fn encoded_cached() -> &'static (case::Case, Vec<u8>) {
    static E: std::sync::OnceLock<(case::Case, Vec<u8>)> = std::sync::OnceLock::new();
    E.get_or_init(encoded)
}

fn encoded_verlet_cached() -> &'static (case::Case, Vec<u8>) {
    static E: std::sync::OnceLock<(case::Case, Vec<u8>)> = std::sync::OnceLock::new();
    E.get_or_init(|| {
        let c = verlet_case();
        let (mut sim, _) = setup::build(&c).unwrap();
        sim.rebuild_neighbours();
        sim.evaluate();
        for _ in 0..3 {
            sim.advance().unwrap();
        }
        let b = checkpoint::encode(&sim, &state(&c, &sim), checkpoint::case_hash(&c));
        (c, b)
    })
}

/// The watch's density excursion in progress is part of the state: a run checkpointed in the
/// middle of one and resumed stops at the very step the uninterrupted run stops at (a resume
/// that forgot it would start the window again and stop later).
#[test]
fn a_density_excursion_in_progress_survives_a_checkpoint() {
    let text = CASE.replace(
        "[numerics]\n",
        "[numerics]\ndensity_band_window = 4\nrebuild_every_step = true\n",
    );
    let c = case::parse(&text, Path::new("ckpt.toml")).unwrap();
    let (mut sim, _) = setup::build(&c).unwrap();
    sim.rebuild_neighbours();
    sim.evaluate();
    let p = &sim.particles;
    let id = (0..p.len())
        .filter(|&i| !p.kind[i].is_wall())
        .map(|i| (((p.pos[0][i] - 0.2).powi(2) + (p.pos[1][i] - 0.3).powi(2)), p.id[i]))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
        .1;
    // Holds the particle at +12 % before each step, until the watch stops the run.
    let force = |sim: &mut Simulation<2>| -> Result<(), plunge::simulation::SimError> {
        let i = sim.particles.id.iter().position(|&x| x == id).unwrap();
        sim.particles.rho[i] = 1.12 * sim.params.eos.rho0;
        sim.advance().map(|_| ())
    };
    for _ in 0..5 {
        force(&mut sim).unwrap();
    }
    let during = sim.density_excursion().expect("an excursion in progress");
    assert_eq!(during.steps, 5);
    let mut st = state(&c, &sim);
    st.stats.density_excursions = 2;
    let bytes = checkpoint::encode(&sim, &st, checkpoint::case_hash(&c));
    let stop = |sim: &mut Simulation<2>| loop {
        if let Err(e) = force(sim) {
            return (sim.step, e.to_string());
        }
        assert!(sim.step < 10_000, "never stopped");
    };
    let straight = stop(&mut sim);
    let (mut resumed, _) = setup::build(&c).unwrap();
    let ck = checkpoint::decode::<2>(&bytes, Path::new("x.bin")).unwrap();
    assert_eq!(ck.state, st);
    checkpoint::restore(&mut resumed, ck, Path::new("x.bin")).unwrap();
    assert_eq!(resumed.density_excursion(), Some(during));
    resumed.rebuild_neighbours();
    resumed.evaluate();
    assert_eq!(stop(&mut resumed), straight);
}

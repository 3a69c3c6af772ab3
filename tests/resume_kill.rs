//! A run killed with SIGKILL at random moments (several times) and resumed each time, plus
//! one stop by SIGTERM, gives byte-identical probes, frames and final state to a run that was
//! never stopped. Spawns the built binary.
//!
//! The kill moments come from a seed printed on failure; set `PLUNGE_KILL_SEED` to replay.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CASE: &str = r#"
[case]
name = "killed"
end_time = 0.2
output_every = 0.02
probe_every = 0.002
checkpoint_every = 0.05
[numerics]
dx = 0.025
[turbulence]
model = "constant"
eddy_viscosity = 1e-4
[[fluid]]
box = { min = [0.0, 0.0], max = [0.3, 0.6] }
[[wall]]
polyline = [[0.0, 0.8], [0.0, 0.0], [0.9, 0.0], [0.9, 0.8]]
[[probe]]
name = "front"
kind = "front"
[[probe]]
name = "p"
kind = "pressure"
at = [0.9, 0.02]
[[probe]]
name = "h"
kind = "elevation"
x = 0.1
[[probe]]
name = "surface"
kind = "profile"
times = [0.03, 0.15]
"#;

const BIN: &str = env!("CARGO_BIN_EXE_plunge");

fn plunge(args: &[&str]) -> Command {
    let mut c = Command::new(BIN);
    c.args(args).args(["--threads", "1", "--quiet"]);
    c.stdout(Stdio::null()).stderr(Stdio::piped());
    c
}

/// xorshift64*: the kill delays.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn millis(&mut self, lo: u64, hi: u64) -> Duration {
        Duration::from_millis(lo + self.next() % (hi - lo))
    }
}

fn newest_checkpoint(dir: &Path) -> Option<u64> {
    plunge::checkpoint::list(&dir.join("checkpoints")).first().map(|c| c.0)
}

/// Starts `cmd` on the run in `dir`, waits until it has written a new checkpoint, then `extra`,
/// then sends `signal` (if still running): the signal lands mid-run, anywhere between two
/// checkpoints or during one. Returns the exit code (`None` when killed) and stderr.
fn interrupt(mut cmd: Command, dir: &Path, extra: Duration, signal: &str) -> (Option<i32>, String) {
    let before = newest_checkpoint(dir);
    let mut child = cmd.spawn().expect("spawn plunge");
    let t = Instant::now();
    while newest_checkpoint(dir) == before && t.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(extra);
    if child.try_wait().unwrap().is_none() {
        if signal == "KILL" {
            child.kill().unwrap();
        } else {
            Command::new("kill")
                .args([format!("-{signal}"), child.id().to_string()])
                .status()
                .unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn final_state(dir: &Path) -> Vec<u64> {
    let (_, path) = plunge::checkpoint::list(&dir.join("checkpoints"))
        .into_iter()
        .next()
        .expect("a final checkpoint");
    let ck = plunge::checkpoint::read::<2>(&path).unwrap();
    let p = &ck.particles;
    let mut v = vec![ck.time.to_bits(), ck.step];
    for i in 0..p.len() {
        v.extend([
            p.id[i] as u64,
            p.pos[0][i].to_bits(),
            p.pos[1][i].to_bits(),
            p.vel[0][i].to_bits(),
            p.vel[1][i].to_bits(),
            p.rho[i].to_bits(),
        ]);
    }
    // The `verlet` integrator's n−1 state and step count (empty for the others).
    v.push(ck.verlet_count);
    for i in 0..p.rho_prev.len() {
        v.extend([
            p.vel_prev[0][i].to_bits(),
            p.vel_prev[1][i].to_bits(),
            p.rho_prev[i].to_bits(),
        ]);
    }
    v
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = Vec::new();
    for sub in ["probes.csv", "frames.pvd"] {
        v.push((sub.to_string(), std::fs::read(dir.join(sub)).unwrap()));
    }
    for sub in ["frames", "profiles"] {
        let mut names: Vec<_> = std::fs::read_dir(dir.join(sub))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| !n.starts_with('.'))
            .collect();
        names.sort();
        for n in names {
            let b = std::fs::read(dir.join(sub).join(&n)).unwrap();
            v.push((format!("{sub}/{n}"), b));
        }
    }
    v
}

#[test]
fn sigkill_at_random_moments_and_resume_gives_identical_outputs() {
    kill_resume_compare(CASE, 4, 3);
}

/// The same with the `verlet` integrator, whose n−1 state lives in the checkpoint (format 2).
/// At dx = 0.0175 m: one evaluation per step and the pair-once pass made the run at
/// dx = 0.025 m last 0.34 s of wall clock in a release build, too short for the
/// interruptions to land in it ("only 1 interruptions landed mid-run"). (A longer
/// run does not do: this coarse dam break leaves the density band at the far wall at 0.36 s.)
#[test]
fn verlet_run_killed_and_resumed_gives_identical_outputs() {
    let case = CASE
        .replace("[numerics]\n", "[numerics]\nintegrator = \"verlet\"\n")
        .replace("dx = 0.025\n", "dx = 0.0175\n");
    assert!(case.contains("verlet") && case.contains("dx = 0.0175"));
    kill_resume_compare(&case, 2, 2);
}

/// Runs `case` once uninterrupted, and once interrupted by a SIGKILL, a SIGTERM and `kills`
/// more SIGKILLs at random moments, resumed each time; at least `min_landed` interruptions
/// must land mid-run. Outputs and final state must be identical, byte for byte.
fn kill_resume_compare(case_text: &str, kills: usize, min_landed: usize) {
    let seed = std::env::var("PLUNGE_KILL_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_nanos() as u64
                | 1
        });
    eprintln!("PLUNGE_KILL_SEED={seed}");
    let mut rng = Rng(seed);
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("case.toml");
    std::fs::write(&case, case_text).unwrap();
    let case = case.to_str().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));

    let st = plunge(&["run", case, "--out", a.to_str().unwrap()]).status().unwrap();
    assert!(st.success());

    // Each interruption waits for a new checkpoint, then a random 0-120 ms (checkpoints come
    // every 50 ms of wall clock), so it lands mid-run, sometimes during a checkpoint write.
    let mut landed = 0;
    let (code, err) = interrupt(
        plunge(&["run", case, "--out", b.to_str().unwrap()]),
        &b,
        rng.millis(0, 120),
        "KILL",
    );
    match code {
        None => landed += 1,
        Some(0) => {}
        _ => panic!("seed {seed}: run ended with {code:?}: {err}"),
    }
    // A polite stop: the step is finished, a checkpoint written, exit status 128 + 15.
    let (code, err) = interrupt(plunge(&["resume", b.to_str().unwrap()]), &b, rng.millis(0, 120), "TERM");
    match code {
        Some(143) => {
            assert!(err.contains("plunge resume"), "SIGTERM message: {err}");
            landed += 1;
        }
        Some(0) => {}
        _ => panic!("seed {seed}: SIGTERM gave {code:?}: {err}"),
    }
    for round in 0..kills {
        let (code, err) = interrupt(plunge(&["resume", b.to_str().unwrap()]), &b, rng.millis(0, 120), "KILL");
        match code {
            None => landed += 1,
            Some(0) => {}
            _ => panic!("seed {seed}, round {round}: resume ended with {code:?}: {err}"),
        }
    }
    eprintln!("{landed} of {} interruptions landed mid-run", kills + 2);
    assert!(
        landed >= min_landed,
        "seed {seed}: only {landed} interruptions landed mid-run"
    );
    // Last: let it finish.
    let out = plunge(&["resume", b.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    let (fa, fb) = (files(&a), files(&b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "seed {seed}: different output files");
    for ((n, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(
            x == y,
            "seed {seed}: {n} differs between the uninterrupted and the killed run"
        );
    }
    assert!(final_state(&a) == final_state(&b), "seed {seed}: final state differs");
}

//! The run driver: advances a simulation to its end time and writes what the case asks for
//! (probes while running, ParaView frames, profiles, pictures, the summary). This is the
//! boundary between the physics and the file system; the terminal is the CLI's business,
//! reached through the [`Observer`] callbacks.

use crate::case::schema::{Case, ProbeKind};
use crate::io;
use crate::particles::Kind;
use crate::pictures::{self, ProbeHistory};
use crate::piston_record::PistonRecord;
use crate::probes;
use crate::setup::{self, SetupReport};
use crate::simulation::{SimError, Simulation};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Progress of a run, passed to the observer after every step.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Simulated time (s).
    pub time: f64,
    /// End time (s).
    pub end_time: f64,
    /// Steps taken.
    pub step: u64,
    /// Last time step (s).
    pub dt: f64,
    /// Wall-clock seconds since the start.
    pub elapsed: f64,
    /// Steps per wall-clock second (average).
    pub steps_per_second: f64,
}

/// Receives progress reports (the CLI turns them into a bar or log lines).
pub trait Observer {
    /// Called after each step.
    fn progress(&mut self, p: &Progress);
    /// Called with a one-line message (outputs written, warnings).
    fn message(&mut self, msg: &str);
}

/// An observer that ignores everything (tests).
pub struct Silent;
impl Observer for Silent {
    fn progress(&mut self, _: &Progress) {}
    fn message(&mut self, _: &str) {}
}

/// What `summary.json` holds.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Case name.
    pub name: String,
    /// Particle counts by kind.
    pub particles: Counts,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached (s).
    pub simulated_time: f64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Particles × steps / wall seconds.
    pub particle_steps_per_second: f64,
    /// Largest |ρ − ρ0|/ρ0 of the fluid over the run.
    pub max_density_deviation: f64,
    /// Relative change of the fluid mass Σ m (non-zero only if particles were removed).
    pub mass_error: f64,
    /// Relative change of the fluid volume Σ m/ρ since the start.
    pub volume_change: f64,
    /// Sound speed used (m/s).
    pub sound_speed: f64,
    /// Smallest and largest time step (s).
    pub dt_min: f64,
    /// Largest time step (s).
    pub dt_max: f64,
    /// How the run ended: "completed" or the instability message.
    pub status: String,
}

/// Particle counts.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Counts {
    /// Fluid.
    pub fluid: usize,
    /// Edge wall.
    pub edge: usize,
    /// Dummy wall.
    pub dummy: usize,
    /// All.
    pub total: usize,
}

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad geometry in the case (exit status 2).
    #[error("{file}: {source}")]
    Setup {
        /// Case file.
        file: PathBuf,
        /// The problem.
        source: setup::SetupError,
    },
    /// The physics blew up (exit status 3); outputs so far are kept.
    #[error("{0}")]
    Unstable(SimError, Box<Summary>),
    /// Output could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// OS error.
        source: std::io::Error,
    },
}

fn plot_err(path: &Path) -> impl FnOnce(io::plot::PlotError) -> RunError + '_ {
    move |e| RunError::Io {
        path: path.to_path_buf(),
        source: match e {
            io::plot::PlotError::Io(e) => e,
            other => std::io::Error::other(other.to_string()),
        },
    }
}

fn ioe(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The probe columns of a case (after `t`).
pub fn probe_columns(case: &Case) -> Vec<String> {
    let mut cols = Vec::new();
    for p in &case.probes {
        match &p.kind {
            ProbeKind::Front | ProbeKind::Pressure { .. } | ProbeKind::Elevation { .. } | ProbeKind::Runup => {
                cols.push(p.name.clone())
            }
            ProbeKind::Crest | ProbeKind::Velocity { .. } => {
                cols.push(format!("{}.x", p.name));
                cols.push(format!("{}.z", p.name));
            }
            ProbeKind::Profile { .. } | ProbeKind::Line { .. } => {}
        }
    }
    cols
}

/// Samples the time-series probes, in the order of [`probe_columns`].
pub fn sample_probes(case: &Case, sim: &Simulation<2>) -> Vec<f64> {
    let mut row = Vec::new();
    for p in &case.probes {
        match &p.kind {
            ProbeKind::Front => row.push(probes::front(sim)),
            ProbeKind::Pressure { at } => row.push(probes::pressure(sim, *at)),
            ProbeKind::Elevation { x } => row.push(probes::elevation(sim, *x)),
            ProbeKind::Velocity { at } => {
                let v = probes::velocity(sim, *at);
                row.extend_from_slice(&v);
            }
            ProbeKind::Runup => row.push(probes::runup(sim)),
            ProbeKind::Crest => {
                let c = probes::crest(sim);
                row.extend_from_slice(&c);
            }
            ProbeKind::Profile { .. } | ProbeKind::Line { .. } => {}
        }
    }
    row
}

/// Writes one ParaView frame of the particles.
pub fn write_frame(sim: &Simulation<2>, path: &Path) -> std::io::Result<()> {
    let p = &sim.particles;
    let n = p.len();
    let points: Vec<[f64; 3]> = (0..n).map(|i| [p.pos[0][i], p.pos[1][i], 0.0]).collect();
    let vel: Vec<f64> = (0..n).flat_map(|i| [p.vel[0][i], p.vel[1][i], 0.0]).collect();
    let kind: Vec<u8> = p.kind.iter().map(|&k| k as u8).collect();
    let f64s = |v: &[crate::particles::Real]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
    let (rho, pres, nu_t, k, eps, s) = (
        f64s(&p.rho),
        f64s(&p.p),
        f64s(&p.nu_t),
        f64s(&p.k),
        f64s(&p.eps),
        f64s(&p.strain),
    );
    // Friction velocity u* of the wall functions (wall particles; 0 for fluid and without them).
    let u_star: Vec<f64> = (0..n)
        .map(|i| match p.kind[i] {
            Kind::Fluid => 0.0,
            _ => sim.turb.u_star.get(p.id[i] as usize).map_or(0.0, |&u| u as f64),
        })
        .collect();
    use io::vtk::{Field, FieldValues};
    let fields = [
        Field {
            name: "velocity",
            values: FieldValues::F64 {
                data: &vel,
                components: 3,
            },
        },
        Field {
            name: "density",
            values: FieldValues::F64 {
                data: &rho,
                components: 1,
            },
        },
        Field {
            name: "pressure",
            values: FieldValues::F64 {
                data: &pres,
                components: 1,
            },
        },
        Field {
            name: "nu_t",
            values: FieldValues::F64 {
                data: &nu_t,
                components: 1,
            },
        },
        Field {
            name: "k",
            values: FieldValues::F64 {
                data: &k,
                components: 1,
            },
        },
        Field {
            name: "epsilon",
            values: FieldValues::F64 {
                data: &eps,
                components: 1,
            },
        },
        Field {
            name: "strain_rate",
            values: FieldValues::F64 {
                data: &s,
                components: 1,
            },
        },
        Field {
            name: "u_star",
            values: FieldValues::F64 {
                data: &u_star,
                components: 1,
            },
        },
        Field {
            name: "kind",
            values: FieldValues::U8(&kind),
        },
        Field {
            name: "id",
            values: FieldValues::U32(&p.id),
        },
    ];
    io::vtk::write_vtu(path, &points, &fields)
}

/// Runs a case into `out`, writing `case.toml` (the case as run), `probes.csv`,
/// `piston.csv` (moving walls), `frames/*.vtu` + `frames.pvd`, profiles, pictures and
/// `summary.json`.
pub fn run(case: &Case, case_source: &Path, out: &Path, obs: &mut dyn Observer) -> Result<Summary, RunError> {
    let (mut sim, report) = setup::build(case).map_err(|source| RunError::Setup {
        file: case_source.to_path_buf(),
        source,
    })?;
    std::fs::create_dir_all(out).map_err(ioe(out))?;
    let case_toml = out.join("case.toml");
    io::atomic::write_atomic(&case_toml, crate::case::to_toml(case).as_bytes()).map_err(ioe(&case_toml))?;
    run_simulation(case, &mut sim, &report, out, obs)
}

/// The time loop for a built simulation.
pub fn run_simulation(
    case: &Case,
    sim: &mut Simulation<2>,
    report: &SetupReport,
    out: &Path,
    obs: &mut dyn Observer,
) -> Result<Summary, RunError> {
    let start = Instant::now();
    let probes_path = out.join("probes.csv");
    let mut header = vec!["t".to_string()];
    header.extend(probe_columns(case));
    let mut csv = io::csv::CsvWriter::create(&probes_path, &header).map_err(ioe(&probes_path))?;
    // Moving walls: their record, streamed like probes.csv.
    let pistons = PistonRecord::new(sim);
    let piston_path = out.join("piston.csv");
    let mut piston_csv = if pistons.is_empty() {
        None
    } else {
        Some(io::csv::CsvWriter::create(&piston_path, &pistons.header()).map_err(ioe(&piston_path))?)
    };
    let mut history = ProbeHistory {
        columns: header[1..].to_vec(),
        rows: Vec::new(),
    };
    let mut pictures_done = vec![false; case.pictures.times.len()];
    let frames_dir = out.join("frames");
    let pvd_path = out.join("frames.pvd");
    let mut pvd = io::vtk::Pvd::new(&pvd_path);
    let mut frame_no = 0usize;
    let mut next_frame = 0.0;
    let mut next_probe = 0.0;
    let mut profile_done: Vec<Vec<bool>> = case
        .probes
        .iter()
        .map(|p| match &p.kind {
            ProbeKind::Profile { times } | ProbeKind::Line { times, .. } => vec![false; times.len()],
            _ => Vec::new(),
        })
        .collect();
    let m0 = sim.fluid_mass();
    let v0 = sim.fluid_volume();
    let mut max_dev: f64 = 0.0;
    let (mut dt_min, mut dt_max) = (f64::INFINITY, 0.0f64);
    // Initial neighbour lists and pressures so that t = 0 probes see the state.
    sim.rebuild_neighbours();
    sim.evaluate();
    let mut status = "completed".to_string();
    let mut failure = None;
    loop {
        // Outputs due at the current time.
        if case.probe_every > 0.0 && sim.time >= next_probe - 1e-12 {
            let mut row = vec![sim.time];
            row.extend(sample_probes(case, sim));
            csv.write_row(&row).map_err(ioe(&probes_path))?;
            history.rows.push(row);
            if let Some(w) = piston_csv.as_mut() {
                w.write_row(&pistons.row(sim)).map_err(ioe(&piston_path))?;
            }
            while next_probe <= sim.time + 1e-12 {
                next_probe += case.probe_every;
            }
        }
        if case.output_every > 0.0 && sim.time >= next_frame - 1e-12 {
            let name = format!("frame_{frame_no:05}.vtu");
            let path = frames_dir.join(&name);
            write_frame(sim, &path).map_err(ioe(&path))?;
            pvd.push(sim.time, &format!("frames/{name}"));
            pvd.write().map_err(ioe(&pvd_path))?;
            frame_no += 1;
            while next_frame <= sim.time + 1e-12 {
                next_frame += case.output_every;
            }
            csv.flush().map_err(ioe(&probes_path))?;
            if let Some(w) = piston_csv.as_mut() {
                w.flush().map_err(ioe(&piston_path))?;
            }
        }
        for (it, &t) in case.pictures.times.iter().enumerate() {
            if !pictures_done[it] && sim.time >= t - 1e-12 {
                let name = format!("{}_{}.png", pictures::field_name(case.pictures.field), fmt_time(t));
                let path = out.join("pictures").join(name);
                pictures::render_snapshot(&path, sim, &case.name, case.pictures.field).map_err(plot_err(&path))?;
                obs.message(&format!("picture {}", path.display()));
                pictures_done[it] = true;
            }
        }
        for (ip, p) in case.probes.iter().enumerate() {
            if let ProbeKind::Profile { times } = &p.kind {
                for (it, &t) in times.iter().enumerate() {
                    if !profile_done[ip][it] && sim.time >= t - 1e-12 {
                        let path = out.join("profiles").join(format!("{}_{}.csv", p.name, fmt_time(t)));
                        let rows: Vec<Vec<f64>> = probes::profile(sim).into_iter().map(|[x, z]| vec![x, z]).collect();
                        io::csv::write_table(&path, &["x".to_string(), "z".to_string()], &rows).map_err(ioe(&path))?;
                        profile_done[ip][it] = true;
                    }
                }
            }
            if let ProbeKind::Line {
                from,
                to,
                points,
                fields,
                times,
            } = &p.kind
            {
                for (it, &t) in times.iter().enumerate() {
                    if !profile_done[ip][it] && sim.time >= t - 1e-12 {
                        let path = out.join("lines").join(format!("{}_{}.csv", p.name, fmt_time(t)));
                        let mut header = vec!["x".to_string(), "z".to_string()];
                        header.extend(fields.iter().map(|f| f.as_str().to_string()));
                        let rows = probes::line(sim, *from, *to, *points, fields);
                        io::csv::write_table(&path, &header, &rows).map_err(ioe(&path))?;
                        profile_done[ip][it] = true;
                    }
                }
            }
        }
        if sim.time >= case.end_time - 1e-12 {
            break;
        }
        match sim.advance() {
            Ok(info) => {
                max_dev = max_dev.max(info.max_density_deviation);
                dt_min = dt_min.min(info.dt);
                dt_max = dt_max.max(info.dt);
            }
            Err(e) => {
                status = e.to_string();
                failure = Some(e);
                break;
            }
        }
        let elapsed = start.elapsed().as_secs_f64();
        obs.progress(&Progress {
            time: sim.time,
            end_time: case.end_time,
            step: sim.step,
            dt: sim.last.dt,
            elapsed,
            steps_per_second: sim.step as f64 / elapsed.max(1e-9),
        });
    }
    csv.flush().map_err(ioe(&probes_path))?;
    if let Some(w) = piston_csv.as_mut() {
        w.flush().map_err(ioe(&piston_path))?;
    }
    let gauges_png = out.join("pictures").join("probes.png");
    history.render(&gauges_png, case).map_err(plot_err(&gauges_png))?;
    let wall = start.elapsed().as_secs_f64();
    let n = sim.particles.len();
    let summary = Summary {
        name: case.name.clone(),
        particles: Counts {
            fluid: report.fluid,
            edge: report.edge,
            dummy: report.dummy,
            total: n,
        },
        steps: sim.step,
        simulated_time: sim.time,
        wall_seconds: wall,
        particle_steps_per_second: n as f64 * sim.step as f64 / wall.max(1e-9),
        max_density_deviation: max_dev,
        mass_error: (sim.fluid_mass() - m0) / m0,
        volume_change: (sim.fluid_volume() - v0) / v0,
        sound_speed: sim.params.eos.c0,
        dt_min: if dt_min.is_finite() { dt_min } else { 0.0 },
        dt_max,
        status,
    };
    let spath = out.join("summary.json");
    io::json::write_json(&spath, &summary).map_err(ioe(&spath))?;
    if let Some(e) = failure {
        return Err(RunError::Unstable(e, Box::new(summary)));
    }
    Ok(summary)
}

/// Formats a time for file names: `1.5` → `1.5000`.
pub fn fmt_time(t: f64) -> String {
    format!("{t:.4}")
}

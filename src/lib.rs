//! plunge: weakly compressible SPH (WCSPH) for free-surface flows, built for breaking waves
//! on beaches, after Issa & Violeau (2008). See `ARCHITECTURE.md` for where each equation of
//! `docs/model.md` lives.
//!
//! Units are SI throughout (m, s, kg, Pa); 2D quantities are per unit width.

pub mod analytic;
pub mod bench;
pub mod case;
pub mod checkpoint;
pub mod cli;
pub mod diagnosis;
pub mod geometry;
pub mod geometry_checks;
pub mod io;
pub mod kernel;
pub mod neighbours;
pub mod particles;
pub mod partition;
pub mod phases;
pub mod physics;
pub mod pictures;
pub mod piston_record;
pub mod probes;
pub mod resources;
pub mod run;
pub mod schedule;
pub mod setup;
pub mod simulation;
pub mod validation;
pub mod watch;

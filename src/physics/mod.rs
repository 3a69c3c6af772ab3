//! The equations of model.md, one module per equation, named as the physics names them.
//!
//! Each module holds the pairwise or per-particle term of one equation as a small `#[inline]`
//! function; [`crate::simulation`] sequences them into a time step and runs the neighbour
//! loops. Nothing here knows about files, terminals or threads.

pub mod continuity;
pub mod density_diffusion;
pub mod equation_of_state;
pub mod log_law;
pub mod momentum;
pub mod motion;
pub mod pair_lanes;
pub mod shifting;
pub mod small_matrix;
pub mod time_step;
pub mod turbulence;
pub mod viscous_lattice;
pub mod wall_functions;
pub mod wall_pressure;

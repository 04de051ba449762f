//! Run outputs (SPEC §5): ParaView frames, time series, summaries, slabs — written atomically.
//!
//! Every writer takes plain slices (no engine types), validates their lengths, and writes
//! through [`write_atomic`]: a run killed at any moment leaves each file either as it was or
//! complete. Numbers in text files use Rust's shortest round-trip `f64` formatting, so the same
//! run gives byte-identical files.

pub mod atomic;
mod error;
pub mod frames;
pub mod pvd;
pub mod slab;
pub mod summary;
pub mod timeseries;
pub mod vtk;

pub use atomic::{write_atomic, write_atomic_bytes};
pub use error::OutputError;
pub use frames::FrameSet;
pub use pvd::{Collection, PvdEntry};
pub use slab::{write_slab, SlabBox, SLAB_HEADER};
pub use summary::{
    flatten_parameters, particle_steps_per_s, ResponseRecord, Responses, RunProfile, Summary,
    TILTH_VERSION,
};
pub use timeseries::{read_time_series, standard_columns, Table, TimeSeries};
pub use vtk::{write_mesh_vtp, write_particles_vtp, MeshFrame, ParticleFrame};

//! The slab export (the paper's "Geometry Bin", SPEC §5): the particles whose centres lie in an
//! axis-aligned box, written as CSV at chosen times —
//! `id,x_m,y_m,z_m,radius_m,vx,vy,vz,zone,adhered` (velocities in m/s, `adhered` 0/1, numbers
//! in shortest round-trip form).

use std::io::Write;
use std::path::Path;

use super::atomic::write_atomic;
use super::{OutputError, ParticleFrame};

/// The CSV header of a slab file.
pub const SLAB_HEADER: &str = "id,x_m,y_m,z_m,radius_m,vx,vy,vz,zone,adhered";

/// An axis-aligned box, m; a centre `p` is inside when `min ≤ p < max` on every axis (half-open,
/// as the zones are).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabBox {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl SlabBox {
    /// Checks that the box is finite with `min < max` on every axis.
    pub fn validate(&self) -> Result<(), OutputError> {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let (lo, hi) = (self.min[k], self.max[k]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(OutputError::invalid(
                    "slab",
                    format!("box {axis} range"),
                    format!("[{lo}, {hi}] m"),
                    "finite bounds with min < max",
                ));
            }
        }
        Ok(())
    }

    #[inline]
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] < self.max[k])
    }
}

/// Writes the particles of `frame` whose centres lie in `slab` to `path` (atomically) and
/// returns how many were written.
pub fn write_slab(
    path: &Path,
    slab: &SlabBox,
    frame: &ParticleFrame,
) -> Result<usize, OutputError> {
    slab.validate()?;
    frame.validate()?;
    let mut count = 0;
    write_atomic(path, |w| {
        writeln!(w, "{SLAB_HEADER}")?;
        for i in (0..frame.len()).filter(|&i| slab.contains(frame.positions[i])) {
            let ([x, y, z], [vx, vy, vz]) = (frame.positions[i], frame.velocities[i]);
            writeln!(
                w,
                "{},{x},{y},{z},{},{vx},{vy},{vz},{},{}",
                frame.ids[i], frame.radii[i], frame.zone[i], frame.adhered[i] as u8
            )?;
            count += 1;
        }
        Ok(())
    })?;
    Ok(count)
}

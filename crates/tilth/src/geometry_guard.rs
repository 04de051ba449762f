//! The size guard of `tilth geometry export`: a fine `--max-edge` (or `max_edge` in `--params`)
//! multiplies the tiller's triangles as 1/max_edge²; what cannot fit in memory is refused with
//! the numbers before anything is built, and an output file that cannot be written is refused
//! before the work.

use std::path::Path;

use tilth_geom::RotaryTillerParams;
use tilth_study::preflight::{memory, tiller_triangles, too_big, BYTES_PER_TRIANGLE};

use crate::error::input;

/// Bytes per triangle of an export: the mesh, its posed copy, and 50 bytes of binary STL.
const EXPORT_BYTES_PER_TRIANGLE: f64 = 2.0 * BYTES_PER_TRIANGLE + 50.0;

pub fn check(params: &RotaryTillerParams, out: &Path) -> anyhow::Result<()> {
    let tri = tiller_triangles(params).map_err(|e| input(format!("--max-edge: {e}")))?;
    if let Some(why) = too_big(tri * EXPORT_BYTES_PER_TRIANGLE, memory().0) {
        return Err(input(format!(
            "--max-edge = {} m: the tiller would have ≈ {tri:.3e} triangles, which need {why}; \
             allowed: a max edge whose mesh fits (the default is 0.008 m)",
            params.max_edge
        )));
    }
    tilth_study::rundir::check_writable_file(out).map_err(input)
}

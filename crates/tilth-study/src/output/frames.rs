//! The frame directory of a run:
//!
//! ```text
//! DIR/particles.pvd                  time collection of the particle frames
//! DIR/<mesh>.pvd                     one per mesh name (e.g. DIR/tool.pvd)
//! DIR/frames/particles_000123.vtp    frame 123 of the particles
//! DIR/frames/<mesh>_000123.vtp       frame 123 of the mesh
//! DIR/slabs/slab_t0001.200000s.csv   slab exports, by time
//! ```
//!
//! Frame indices start at 0 and are zero-padded to 6 digits. A frame's `.vtp` files are complete
//! before the `.pvd`s list them, so a killed run leaves collections of complete frames only.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::pvd::Collection;
use super::vtk::{write_mesh_vtp, write_particles_vtp, MeshFrame, ParticleFrame};
use super::OutputError;

/// Name of the particle series (reserved: no mesh may use it).
pub const PARTICLES: &str = "particles";

/// An output directory of ParaView frames.
#[derive(Debug)]
pub struct FrameSet {
    dir: PathBuf,
    next_index: u64,
    series: BTreeMap<String, Collection>,
}

impl FrameSet {
    /// Starts a fresh frame set in `dir` (created if missing). Collections and frame files of an
    /// earlier run in the same directory (`DIR/*.pvd`, `DIR/frames/<name>_<digits>.vtp`) are
    /// removed so that nothing stale is listed.
    pub fn create(dir: impl Into<PathBuf>) -> Result<FrameSet, OutputError> {
        let dir = dir.into();
        let frames = dir.join("frames");
        std::fs::create_dir_all(&frames).map_err(OutputError::io(&frames))?;
        for pvd in list(&dir, |name| name.ends_with(".pvd"))? {
            std::fs::remove_file(&pvd).map_err(OutputError::io(&pvd))?;
        }
        for vtp in list(&frames, |name| frame_index(name).is_some())? {
            std::fs::remove_file(&vtp).map_err(OutputError::io(&vtp))?;
        }
        Ok(FrameSet {
            dir,
            next_index: 0,
            series: BTreeMap::new(),
        })
    }

    /// Reopens the frame set in `dir` to continue from a checkpoint at `checkpoint_time_s`:
    /// every `DIR/*.pvd` is read back, its datasets later than the checkpoint are dropped
    /// (their `.vtp` files deleted, the `.pvd` rewritten atomically), and frame numbering
    /// continues after the highest index kept.
    pub fn resume(
        dir: impl Into<PathBuf>,
        checkpoint_time_s: f64,
    ) -> Result<FrameSet, OutputError> {
        let dir = dir.into();
        let frames = dir.join("frames");
        std::fs::create_dir_all(&frames).map_err(OutputError::io(&frames))?;
        let mut series = BTreeMap::new();
        let mut next_index = 0;
        for pvd in list(&dir, |name| name.ends_with(".pvd"))? {
            let name = pvd
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut c = Collection::load(&pvd)?;
            for dropped in c.drop_after(checkpoint_time_s) {
                let f = dir.join(&dropped.file);
                match std::fs::remove_file(&f) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                        return Err(OutputError::io(&f)(e))
                    }
                    _ => {}
                }
            }
            c.save()?;
            for e in c.entries() {
                let index = Path::new(&e.file)
                    .file_name()
                    .and_then(|f| frame_index(&f.to_string_lossy()))
                    .ok_or_else(|| OutputError::Parse {
                        path: pvd.clone(),
                        line: 0,
                        message: format!("file {:?} is not a frame NAME_INDEX.vtp", e.file),
                    })?;
                next_index = next_index.max(index + 1);
            }
            series.insert(name, c);
        }
        Ok(FrameSet {
            dir,
            next_index,
            series,
        })
    }

    /// Writes frame `next_index()` at `time_s` (s; later than every earlier frame): the
    /// particles and each mesh, then adds them to their collections. Returns the frame index.
    pub fn write_frame(
        &mut self,
        time_s: f64,
        particles: &ParticleFrame,
        meshes: &[MeshFrame],
    ) -> Result<u64, OutputError> {
        particles.validate()?;
        for (k, m) in meshes.iter().enumerate() {
            m.validate()?;
            if m.name == PARTICLES || meshes[..k].iter().any(|o| o.name == m.name) {
                return Err(OutputError::invalid(
                    "frame set",
                    format!("meshes[{k}].name"),
                    format!("{:?}", m.name),
                    "a mesh name other than \"particles\" and the other meshes' names",
                ));
            }
        }
        for name in std::iter::once(PARTICLES).chain(meshes.iter().map(|m| m.name)) {
            if let Some(c) = self.series.get(name) {
                c.check_next_time(time_s)?;
            }
        }
        let index = self.next_index;
        let mut written = Vec::with_capacity(1 + meshes.len());
        let file = self.frame_file(PARTICLES, index);
        write_particles_vtp(&self.dir.join(&file), particles)?;
        written.push((PARTICLES, file));
        for m in meshes {
            let file = self.frame_file(m.name, index);
            write_mesh_vtp(&self.dir.join(&file), m)?;
            written.push((m.name, file));
        }
        for (name, file) in written {
            let dir = &self.dir;
            self.series
                .entry(name.to_string())
                .or_insert_with(|| Collection::new(dir.join(format!("{name}.pvd"))))
                .push(time_s, file)?;
        }
        self.next_index += 1;
        Ok(index)
    }

    /// The `.vtp` of series `name` at frame `index`, relative to the directory.
    pub fn frame_file(&self, name: &str, index: u64) -> String {
        format!("frames/{name}_{index:06}.vtp")
    }

    /// Index the next frame will get.
    pub fn next_index(&self) -> u64 {
        self.next_index
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The collection of a series (`"particles"` or a mesh name), once it has a frame.
    pub fn collection(&self, name: &str) -> Option<&Collection> {
        self.series.get(name)
    }

    /// Where the slab export at `time_s` goes (`DIR/slabs/slab_t0001.200000s.csv`, time to the
    /// microsecond); the `slabs` directory is created.
    pub fn slab_path(&self, time_s: f64) -> Result<PathBuf, OutputError> {
        let slabs = self.dir.join("slabs");
        std::fs::create_dir_all(&slabs).map_err(OutputError::io(&slabs))?;
        Ok(slabs.join(format!("slab_t{time_s:011.6}s.csv")))
    }
}

/// The index of a frame file `NAME_DIGITS.vtp`.
fn frame_index(file_name: &str) -> Option<u64> {
    let stem = file_name.strip_suffix(".vtp")?;
    let (name, digits) = stem.rsplit_once('_')?;
    if name.is_empty() || digits.len() < 6 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// Files of `dir` whose names pass `keep`, sorted.
fn list(dir: &Path, keep: impl Fn(&str) -> bool) -> Result<Vec<PathBuf>, OutputError> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(OutputError::io(dir))? {
        let entry = entry.map_err(OutputError::io(dir))?;
        let name = entry.file_name();
        if entry.file_type().map_err(OutputError::io(dir))?.is_file()
            && keep(&name.to_string_lossy())
        {
            out.push(entry.path());
        }
    }
    out.sort();
    Ok(out)
}

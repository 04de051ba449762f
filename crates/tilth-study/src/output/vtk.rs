//! VTK XML PolyData (`.vtp`) files for ParaView: particles as points with vertex cells, tool
//! meshes in their current pose as triangles.
//!
//! Format: "VTK File Formats" (Kitware, VTK documentation, XML file formats), version 1.0
//! with `header_type="UInt64"`, little-endian, every `DataArray` `format="binary"`: the
//! base64 encoding (RFC 4648, standard alphabet, padded) of one stream made of an 8-byte
//! little-endian byte count followed by the values' little-endian bytes — header and data
//! encoded together, as VTK's own `vtkXMLWriter` does for uncompressed data. The file is valid
//! XML, readable by ParaView, `vtkXMLPolyDataReader` and any XML parser. Float arrays are
//! `Float64`, so coordinates round-trip bit for bit. Size: 91 bytes per particle before base64
//! (positions, velocity 24 B each; id, radius, speed, connectivity, offsets 8 B; zone 2 B;
//! adhered 1 B), so about 34 MB per frame at 280,000 particles (measured: 34.0 MB, 0.12 s).
//! A run's frames add three vectors as extra arrays (`angular_velocity` rad/s,
//! `contact_force` N, `contact_torque` N m; 72 B): 163 B per particle, about 61 MB per frame.

use std::io::{self, Write};
use std::path::Path;

use base64::engine::general_purpose::STANDARD;
use base64::write::EncoderWriter;

use super::atomic::write_atomic;
use super::error::{check_len, check_name};
use super::OutputError;

/// The particles of one saved time, as plain slices (one entry per particle, all the same
/// length as `positions`).
///
/// `Default` gives empty slices, so `ParticleFrame { ids, positions, .., ..Default::default() }`
/// leaves out the extra arrays.
#[derive(Clone, Copy, Debug, Default)]
pub struct ParticleFrame<'a> {
    /// Stable particle ids.
    pub ids: &'a [u64],
    /// Centres, m.
    pub positions: &'a [[f64; 3]],
    /// Velocities, m/s.
    pub velocities: &'a [[f64; 3]],
    /// Radii, m.
    pub radii: &'a [f64],
    /// Zone-of-origin tags: 0 no zone, k + 1 for zone box k (see `zones::Zones::tag_of`).
    pub zone: &'a [u16],
    /// Whether the particle counts as adhered soil at this time.
    pub adhered: &'a [bool],
    /// Further per-particle scalar arrays by name (units in the name, e.g. `omega_rad_s`).
    pub extra_scalars: &'a [(&'a str, &'a [f64])],
    /// Further per-particle vector arrays by name (e.g. `angular_velocity`, rad/s).
    pub extra_vectors: &'a [(&'a str, &'a [[f64; 3]])],
}

/// Array names written for every particle frame; extra arrays may not reuse them.
pub const PARTICLE_ARRAYS: [&str; 6] = ["id", "radius", "velocity", "speed", "zone", "adhered"];

impl ParticleFrame<'_> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Checks that every array has one entry per particle and that the extra arrays have
    /// distinct names that are not those of [`PARTICLE_ARRAYS`].
    pub fn validate(&self) -> Result<(), OutputError> {
        const WHAT: &str = "particle frame";
        let n = self.positions.len();
        check_len(WHAT, "positions", n, "ids", self.ids.len())?;
        check_len(WHAT, "positions", n, "velocities", self.velocities.len())?;
        check_len(WHAT, "positions", n, "radii", self.radii.len())?;
        check_len(WHAT, "positions", n, "zone", self.zone.len())?;
        check_len(WHAT, "positions", n, "adhered", self.adhered.len())?;
        let mut names: Vec<&str> = PARTICLE_ARRAYS.to_vec();
        let extra = self
            .extra_scalars
            .iter()
            .map(|(name, a)| (*name, a.len()))
            .chain(self.extra_vectors.iter().map(|(name, a)| (*name, a.len())));
        for (name, len) in extra {
            check_name(WHAT, "extra array name", name)?;
            if names.contains(&name) {
                return Err(OutputError::invalid(
                    WHAT,
                    "extra array name",
                    format!("{name:?}"),
                    format!("a name not already used ({})", names.join(", ")),
                ));
            }
            names.push(name);
            check_len(WHAT, "positions", n, name, len)?;
        }
        Ok(())
    }
}

/// One triangle mesh in its current pose (world coordinates).
#[derive(Clone, Copy, Debug, Default)]
pub struct MeshFrame<'a> {
    /// Name of the geometry or tool (used in file names: ASCII letters, digits, `_`, `-`, `.`).
    pub name: &'a str,
    /// Vertices in the current pose, m.
    pub vertices: &'a [[f64; 3]],
    /// Triangles as indices into `vertices`.
    pub triangles: &'a [[u32; 3]],
    /// Region tag of each triangle (e.g. blade `lengthwise` / `sidelong`), if known.
    pub region: Option<&'a [u16]>,
    /// Force on each triangle at this time, N, if known.
    pub force: Option<&'a [[f64; 3]]>,
}

impl MeshFrame<'_> {
    /// Checks the name, that per-triangle arrays have one entry per triangle and that every
    /// vertex index is in range.
    pub fn validate(&self) -> Result<(), OutputError> {
        const WHAT: &str = "mesh frame";
        check_name(WHAT, "name", self.name)?;
        let m = self.triangles.len();
        if let Some(region) = self.region {
            check_len(WHAT, "triangles", m, "region", region.len())?;
        }
        if let Some(force) = self.force {
            check_len(WHAT, "triangles", m, "force", force.len())?;
        }
        let nv = self.vertices.len();
        for (t, tri) in self.triangles.iter().enumerate() {
            if let Some(&bad) = tri.iter().find(|&&v| v as usize >= nv) {
                return Err(OutputError::invalid(
                    WHAT,
                    format!("{}: triangles[{t}]", self.name),
                    bad,
                    format!("a vertex index in 0..{nv}"),
                ));
            }
        }
        Ok(())
    }
}

/// Writes the particles of one time as a PolyData `.vtp` (points + one vertex cell per
/// particle; point data `id`, `radius` (m), `velocity` (m/s, vector), `speed` (m/s), `zone`,
/// `adhered` (0/1), then the extra arrays), atomically.
pub fn write_particles_vtp(path: &Path, frame: &ParticleFrame) -> Result<(), OutputError> {
    frame.validate()?;
    let n = frame.len();
    write_atomic(path, |w| {
        header(w, n, n, 0)?;
        w.write_all(b"      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n")?;
        data_array(w, "id", 1, n, frame.ids.iter().copied())?;
        data_array(w, "radius", 1, n, frame.radii.iter().copied())?;
        data_array(w, "velocity", 3, 3 * n, flat(frame.velocities))?;
        let speed = frame.velocities.iter().map(|v| norm(*v));
        data_array(w, "speed", 1, n, speed)?;
        data_array(w, "zone", 1, n, frame.zone.iter().copied())?;
        data_array(w, "adhered", 1, n, frame.adhered.iter().map(|&a| a as u8))?;
        for (name, a) in frame.extra_scalars {
            data_array(w, name, 1, n, a.iter().copied())?;
        }
        for (name, a) in frame.extra_vectors {
            data_array(w, name, 3, 3 * n, flat(a))?;
        }
        w.write_all(b"      </PointData>\n      <Points>\n")?;
        data_array(w, "Points", 3, 3 * n, flat(frame.positions))?;
        w.write_all(b"      </Points>\n      <Verts>\n")?;
        data_array(w, "connectivity", 1, n, 0..n as i64)?;
        data_array(w, "offsets", 1, n, 1..=n as i64)?;
        w.write_all(b"      </Verts>\n")?;
        footer(w)
    })
}

/// Writes a mesh in its current pose as a PolyData `.vtp` of triangles (cell data `region`
/// and `force` (N, vector) with `force_magnitude` (N) where given), atomically.
pub fn write_mesh_vtp(path: &Path, mesh: &MeshFrame) -> Result<(), OutputError> {
    mesh.validate()?;
    let (nv, m) = (mesh.vertices.len(), mesh.triangles.len());
    write_atomic(path, |w| {
        header(w, nv, 0, m)?;
        if mesh.region.is_some() || mesh.force.is_some() {
            w.write_all(b"      <CellData")?;
            if mesh.region.is_some() {
                w.write_all(b" Scalars=\"region\"")?;
            }
            if mesh.force.is_some() {
                w.write_all(b" Vectors=\"force\"")?;
            }
            w.write_all(b">\n")?;
            if let Some(region) = mesh.region {
                data_array(w, "region", 1, m, region.iter().copied())?;
            }
            if let Some(force) = mesh.force {
                data_array(w, "force", 3, 3 * m, flat(force))?;
                data_array(w, "force_magnitude", 1, m, force.iter().map(|f| norm(*f)))?;
            }
            w.write_all(b"      </CellData>\n")?;
        }
        w.write_all(b"      <Points>\n")?;
        data_array(w, "Points", 3, 3 * nv, flat(mesh.vertices))?;
        w.write_all(b"      </Points>\n      <Polys>\n")?;
        let conn = mesh.triangles.iter().flat_map(|t| t.map(i64::from));
        data_array(w, "connectivity", 1, 3 * m, conn)?;
        data_array(w, "offsets", 1, m, (1..=m as i64).map(|i| 3 * i))?;
        w.write_all(b"      </Polys>\n")?;
        footer(w)
    })
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn flat(a: &[[f64; 3]]) -> impl Iterator<Item = f64> + '_ {
    a.iter().flat_map(|v| v.iter().copied())
}

fn header<W: Write>(w: &mut W, points: usize, verts: usize, polys: usize) -> io::Result<()> {
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(w, "  <PolyData>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{points}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"0\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"{polys}\">"
    )
}

fn footer<W: Write>(w: &mut W) -> io::Result<()> {
    w.write_all(b"    </Piece>\n  </PolyData>\n</VTKFile>\n")
}

/// A value type of a VTK `DataArray`, written little-endian.
trait VtkScalar: Copy {
    /// The VTK type name.
    const TYPE: &'static str;
    const SIZE: usize;
    fn put(self, out: &mut [u8]);
}

macro_rules! vtk_scalar {
    ($t:ty, $name:literal) => {
        impl VtkScalar for $t {
            const TYPE: &'static str = $name;
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline]
            fn put(self, out: &mut [u8]) {
                out.copy_from_slice(&self.to_le_bytes());
            }
        }
    };
}
vtk_scalar!(f64, "Float64");
vtk_scalar!(u64, "UInt64");
vtk_scalar!(i64, "Int64");
vtk_scalar!(u16, "UInt16");
vtk_scalar!(u8, "UInt8");

/// Writes one `<DataArray format="binary">` of `count` values (components × tuples), streaming
/// the base64 encoding through a fixed buffer (no allocation proportional to the array).
fn data_array<W: Write, T: VtkScalar>(
    w: &mut W,
    name: &str,
    components: usize,
    count: usize,
    values: impl Iterator<Item = T>,
) -> io::Result<()> {
    write!(w, "        <DataArray type=\"{}\" Name=\"{name}\"", T::TYPE)?;
    if components > 1 {
        write!(w, " NumberOfComponents=\"{components}\"")?;
    }
    w.write_all(b" format=\"binary\">")?;
    let written = {
        let mut enc = EncoderWriter::new(&mut *w, &STANDARD);
        enc.write_all(&((count * T::SIZE) as u64).to_le_bytes())?;
        let mut buf = [0u8; 8192];
        let (mut fill, mut written) = (0, 0);
        for v in values {
            v.put(&mut buf[fill..fill + T::SIZE]);
            fill += T::SIZE;
            written += 1;
            if fill == buf.len() {
                enc.write_all(&buf)?;
                fill = 0;
            }
        }
        enc.write_all(&buf[..fill])?;
        enc.finish()?;
        written
    };
    if written != count {
        // An internal invariant: the byte count in the header must describe the data.
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("array {name}: {written} values written, {count} announced"),
        ));
    }
    w.write_all(b"</DataArray>\n")
}

//! STL input (ASCII and binary, via `stl_io`) with vertex welding, and binary STL output
//! written atomically (temporary file in the same directory, then rename).

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::error::GeomError;
use crate::mesh::Mesh;

/// Default welding tolerance (m): vertices closer than this become one. STL stores f32, whose
/// rounding at 1 m is 6e-8 m.
pub const DEFAULT_WELD_TOLERANCE: f64 = 1e-7;

/// Reads an STL file (ASCII or binary). Vertices within `weld_tolerance` (m) of each other are
/// merged (grid hashing, first come first kept); triangles that collapse or have zero area
/// after welding are dropped. The mesh is named after the file stem.
pub fn read_stl(path: impl AsRef<Path>, weld_tolerance: f64) -> Result<Mesh, GeomError> {
    let path = path.as_ref();
    let stl_err = |message: String| GeomError::Stl {
        path: path.to_path_buf(),
        message,
    };
    if !(weld_tolerance.is_finite() && weld_tolerance >= 0.0) {
        return Err(GeomError::param(
            "weld_tolerance",
            weld_tolerance,
            "a finite value ≥ 0 m",
        ));
    }
    let file = File::open(path).map_err(|source| GeomError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut reader = BufReader::new(file);
    let iter = stl_io::create_stl_reader(&mut reader)
        .map_err(|e| stl_err(format!("not a readable STL file: {e}")))?;
    let mut welder = Welder::new(weld_tolerance);
    let mut tris = Vec::new();
    for (i, t) in iter.enumerate() {
        let t = t.map_err(|e| stl_err(format!("triangle {i}: {e}")))?;
        let mut idx = [0u32; 3];
        for (k, v) in t.vertices.iter().enumerate() {
            let p = DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64);
            if !p.is_finite() {
                return Err(stl_err(format!(
                    "triangle {i} has a non-finite vertex {p:?}"
                )));
            }
            idx[k] = welder.insert(p);
        }
        if idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2] {
            continue;
        }
        let c = idx.map(|k| welder.points[k as usize]);
        let cr = (c[1] - c[0]).cross(c[2] - c[0]).length();
        let scale = (c[1] - c[0])
            .length_squared()
            .max((c[2] - c[0]).length_squared());
        if cr.is_nan() || cr <= 1e-14 * scale {
            continue;
        }
        tris.push(idx);
    }
    if tris.is_empty() {
        return Err(stl_err("holds no triangle of non-zero area".into()));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "stl".into());
    Mesh::new(name, welder.points, tris)
}

/// Vertex welding by hashing onto a grid of cell size = tolerance and searching the 27 cells.
struct Welder {
    tol: f64,
    points: Vec<DVec3>,
    cells: HashMap<[i64; 3], Vec<u32>>,
}

impl Welder {
    fn new(tol: f64) -> Welder {
        Welder {
            tol,
            points: Vec::new(),
            cells: HashMap::new(),
        }
    }

    fn key(&self, p: DVec3) -> [i64; 3] {
        if self.tol == 0.0 {
            return [
                p.x.to_bits() as i64,
                p.y.to_bits() as i64,
                p.z.to_bits() as i64,
            ];
        }
        (p / self.tol).floor().to_array().map(|c| c as i64)
    }

    fn insert(&mut self, p: DVec3) -> u32 {
        let k = self.key(p);
        if self.tol == 0.0 {
            if let Some(&i) = self.cells.get(&k).and_then(|v| v.first()) {
                return i;
            }
        } else {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(list) = self.cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                            if let Some(&i) = list
                                .iter()
                                .find(|&&i| (self.points[i as usize] - p).length() <= self.tol)
                            {
                                return i;
                            }
                        }
                    }
                }
            }
        }
        let i = self.points.len() as u32;
        self.points.push(p);
        self.cells.entry(k).or_default().push(i);
        i
    }
}

/// Writes the triangles of `meshes` into one binary STL file (f32), atomically: the data go
/// to a temporary file next to `path`, which is then renamed onto it.
pub fn write_stl(path: impl AsRef<Path>, meshes: &[&Mesh]) -> Result<(), GeomError> {
    let path = path.as_ref();
    let io = |source: std::io::Error| GeomError::Io {
        path: path.to_path_buf(),
        source,
    };
    let tmp = temp_path(path);
    let result = (|| -> std::io::Result<()> {
        let mut w = BufWriter::new(File::create(&tmp)?);
        let tris: Vec<stl_io::Triangle> = meshes
            .iter()
            .flat_map(|m| {
                (0..m.triangle_count()).map(move |t| {
                    let c = m.triangle_corners(t);
                    let f = |v: DVec3| stl_io::Vertex::new(v.as_vec3().to_array());
                    stl_io::Triangle {
                        normal: f(m.normal(t)),
                        vertices: [f(c[0]), f(c[1]), f(c[2])],
                    }
                })
            })
            .collect();
        stl_io::write_stl(&mut w, tris.iter())?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    fn tmpdir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tilth-geom-stl-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn binary_round_trip_welds_back_to_a_closed_mesh() {
        let b = shapes::cuboid(
            "b",
            DVec3::new(0.3, 0.1, 0.05),
            DVec3::new(0.05, 0.02, 0.012),
            0.008,
        )
        .unwrap();
        let d = tmpdir("bin");
        let f = d.join("box.stl");
        write_stl(&f, &[&b]).unwrap();
        assert!(std::fs::read_dir(&d).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains(".tmp-")));
        let r = read_stl(&f, DEFAULT_WELD_TOLERANCE).unwrap();
        assert_eq!(r.name(), "box");
        assert_eq!(r.triangle_count(), b.triangle_count());
        assert_eq!(r.vertices().len(), b.vertices().len());
        assert!(r.is_watertight());
        // f32 storage: area and volume agree to single precision
        assert!((r.area() / b.area() - 1.0).abs() < 1e-6);
        assert!((r.signed_volume() / b.signed_volume() - 1.0).abs() < 1e-5);
        // without welding every triangle keeps its own corners only where bits differ: exact
        // bit-equal corners still coincide
        let r0 = read_stl(&f, 0.0).unwrap();
        assert!(r0.is_watertight());
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn ascii_file_with_nearly_equal_vertices_is_welded() {
        let d = tmpdir("ascii");
        let f = d.join("tet.stl");
        // a tetrahedron whose shared corners differ by 1e-9 m between facets
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let mut s = String::from("solid tet\n");
        for (i, fc) in faces.iter().enumerate() {
            s += "facet normal 0 0 0\nouter loop\n";
            for &k in fc {
                let e = 1e-9 * i as f64;
                s += &format!("vertex {} {} {}\n", p[k][0] + e, p[k][1], p[k][2] - e);
            }
            s += "endloop\nendfacet\n";
        }
        s += "endsolid tet\n";
        std::fs::write(&f, s).unwrap();
        let m = read_stl(&f, 1e-7).unwrap();
        assert_eq!(m.vertices().len(), 4);
        assert!(m.is_watertight());
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-7);
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn errors_name_the_file() {
        let e = read_stl("/nonexistent/dir/x.stl", 1e-7).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/dir/x.stl:"), "{e}");
        let d = tmpdir("bad");
        let f = d.join("bad.stl");
        std::fs::write(&f, b"solid x\nfacet normal 0 0 0\nouter loop\nvertex 1 2\n").unwrap();
        let e = read_stl(&f, 1e-7).unwrap_err();
        assert!(e.to_string().contains("bad.stl"), "{e}");
        std::fs::remove_dir_all(d).unwrap();
    }
}

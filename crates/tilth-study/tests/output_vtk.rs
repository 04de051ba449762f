//! VTK XML frames, `.pvd` collections and the frame directory: written files are parsed back
//! with an XML parser, base64 arrays decoded here (header = u64 byte count), and compared with
//! the input bit for bit.

use std::path::{Path, PathBuf};

use base64::Engine;
use tilth_study::output::{
    write_mesh_vtp, write_particles_vtp, Collection, FrameSet, MeshFrame, OutputError,
    ParticleFrame,
};

fn fresh_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("output_vtk")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A decoded `DataArray`: type, components, raw little-endian bytes.
struct Array {
    ty: String,
    components: usize,
    bytes: Vec<u8>,
}

impl Array {
    fn f64s(&self) -> Vec<f64> {
        assert_eq!(self.ty, "Float64");
        self.bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
    fn u64s(&self) -> Vec<u64> {
        assert!(self.ty == "UInt64" || self.ty == "Int64", "{}", self.ty);
        self.bytes
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
    fn u16s(&self) -> Vec<u16> {
        assert_eq!(self.ty, "UInt16");
        self.bytes
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
}

struct Vtp {
    text: String,
}

impl Vtp {
    fn read(path: &Path) -> Vtp {
        Vtp {
            text: std::fs::read_to_string(path).unwrap(),
        }
    }

    fn doc(&self) -> roxmltree::Document<'_> {
        roxmltree::Document::parse(&self.text).expect("valid XML")
    }

    fn piece_attr(&self, name: &str) -> usize {
        let doc = self.doc();
        let root = doc.root_element();
        assert_eq!(root.attribute("type"), Some("PolyData"));
        assert_eq!(root.attribute("header_type"), Some("UInt64"));
        assert_eq!(root.attribute("byte_order"), Some("LittleEndian"));
        let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
        piece.attribute(name).unwrap().parse().unwrap()
    }

    /// The array `name` inside the element `section` (PointData, Points, Verts, Polys, CellData).
    fn array(&self, section: &str, name: &str) -> Array {
        let doc = self.doc();
        let sec = doc
            .descendants()
            .find(|n| n.has_tag_name(section))
            .unwrap_or_else(|| panic!("no <{section}>"));
        let da = sec
            .children()
            .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
            .unwrap_or_else(|| panic!("no array {name} in {section}"));
        assert_eq!(da.attribute("format"), Some("binary"));
        let raw = base64::engine::general_purpose::STANDARD
            .decode(da.text().unwrap_or("").trim())
            .expect("valid base64");
        let count = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
        assert_eq!(count, raw.len() - 8, "header byte count of {name}");
        Array {
            ty: da.attribute("type").unwrap().to_string(),
            components: da
                .attribute("NumberOfComponents")
                .map_or(1, |c| c.parse().unwrap()),
            bytes: raw[8..].to_vec(),
        }
    }

    fn array_names(&self, section: &str) -> Vec<String> {
        let doc = self.doc();
        let sec = doc.descendants().find(|n| n.has_tag_name(section)).unwrap();
        sec.children()
            .filter(|n| n.has_tag_name("DataArray"))
            .map(|n| n.attribute("Name").unwrap().to_string())
            .collect()
    }
}

/// Velocities whose norms are exact integers (Pythagorean quadruples) scaled by powers of two,
/// so the expected speed is known exactly.
const QUADRUPLES: [([f64; 3], f64); 5] = [
    ([1.0, 2.0, 2.0], 3.0),
    ([2.0, 3.0, 6.0], 7.0),
    ([1.0, 4.0, 8.0], 9.0),
    ([4.0, 4.0, 7.0], 9.0),
    ([2.0, 6.0, 9.0], 11.0),
];

struct Particles {
    ids: Vec<u64>,
    pos: Vec<[f64; 3]>,
    vel: Vec<[f64; 3]>,
    radii: Vec<f64>,
    zone: Vec<u16>,
    adhered: Vec<bool>,
    omega: Vec<[f64; 3]>,
    height: Vec<f64>,
}

fn particles(n: usize) -> Particles {
    // Coordinates that are not short decimals, subnormal, negative zero, huge: bit-exactness.
    let awkward = [
        0.1 + 0.2,
        5e-324,
        -0.0,
        1.0 / 3.0,
        f64::MAX,
        -std::f64::consts::PI,
    ];
    let mut p = Particles {
        ids: Vec::new(),
        pos: Vec::new(),
        vel: Vec::new(),
        radii: Vec::new(),
        zone: Vec::new(),
        adhered: Vec::new(),
        omega: Vec::new(),
        height: Vec::new(),
    };
    for i in 0..n {
        let a = |k: usize| awkward[(i + k) % awkward.len()] * (1.0 + i as f64 * 1e-3);
        p.ids.push(if i == 0 {
            u64::MAX
        } else {
            1000 + 7 * i as u64
        });
        p.pos.push([a(0), a(1), a(2)]);
        let (v, _) = QUADRUPLES[i % 5];
        let s = 2f64.powi(i as i32 % 7 - 3);
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        p.vel.push([sign * v[0] * s, v[1] * s, -v[2] * s]);
        p.radii.push(0.004 * (1.0 + 0.01 * i as f64));
        p.zone
            .push((i % 10) as u16 + if i == 3 { 65000 } else { 0 });
        p.adhered.push(i % 3 == 1);
        p.omega.push([i as f64, -(i as f64) / 7.0, 1e-9]);
        p.height.push(a(2) * 0.5);
    }
    p
}

fn frame<'a>(
    p: &'a Particles,
    scalars: &'a [(&'a str, &'a [f64])],
    vectors: &'a [(&'a str, &'a [[f64; 3]])],
) -> ParticleFrame<'a> {
    ParticleFrame {
        ids: &p.ids,
        positions: &p.pos,
        velocities: &p.vel,
        radii: &p.radii,
        zone: &p.zone,
        adhered: &p.adhered,
        extra_scalars: scalars,
        extra_vectors: vectors,
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn particle_frame_round_trips_bit_for_bit() {
    let dir = fresh_dir("particles");
    let n = 57;
    let p = particles(n);
    let scalars = [("height_m", p.height.as_slice())];
    let vectors = [("angular_velocity", p.omega.as_slice())];
    let path = dir.join("p.vtp");
    write_particles_vtp(&path, &frame(&p, &scalars, &vectors)).unwrap();
    assert_eq!(entries(&dir), ["p.vtp"], "no temporary file left");

    let f = Vtp::read(&path);
    assert_eq!(f.piece_attr("NumberOfPoints"), n);
    assert_eq!(f.piece_attr("NumberOfVerts"), n);
    assert_eq!(f.piece_attr("NumberOfPolys"), 0);
    assert_eq!(
        f.array_names("PointData"),
        [
            "id",
            "radius",
            "velocity",
            "speed",
            "zone",
            "adhered",
            "height_m",
            "angular_velocity"
        ]
    );

    let pts = f.array("Points", "Points");
    assert_eq!(pts.components, 3);
    let flat: Vec<f64> = p.pos.iter().flatten().copied().collect();
    assert_eq!(bits(&pts.f64s()), bits(&flat));

    assert_eq!(f.array("PointData", "id").u64s(), p.ids);
    assert_eq!(bits(&f.array("PointData", "radius").f64s()), bits(&p.radii));
    let vel = f.array("PointData", "velocity");
    assert_eq!(vel.components, 3);
    let flat: Vec<f64> = p.vel.iter().flatten().copied().collect();
    assert_eq!(bits(&vel.f64s()), bits(&flat));
    // speed = |v|, exact for Pythagorean quadruples scaled by powers of two.
    let speed = f.array("PointData", "speed").f64s();
    for i in 0..n {
        let expected = QUADRUPLES[i % 5].1 * 2f64.powi(i as i32 % 7 - 3);
        assert_eq!(speed[i], expected, "speed of particle {i}");
    }
    assert_eq!(f.array("PointData", "zone").u16s(), p.zone);
    let adhered = f.array("PointData", "adhered");
    assert_eq!(adhered.ty, "UInt8");
    let flags: Vec<bool> = p.adhered.clone();
    assert_eq!(
        adhered.bytes,
        flags.iter().map(|&b| b as u8).collect::<Vec<_>>()
    );
    assert_eq!(
        bits(&f.array("PointData", "height_m").f64s()),
        bits(&p.height)
    );
    let flat: Vec<f64> = p.omega.iter().flatten().copied().collect();
    assert_eq!(
        bits(&f.array("PointData", "angular_velocity").f64s()),
        bits(&flat)
    );

    // One vertex cell per particle.
    let conn = f.array("Verts", "connectivity");
    assert_eq!(conn.ty, "Int64");
    assert_eq!(conn.u64s(), (0..n as u64).collect::<Vec<_>>());
    assert_eq!(
        f.array("Verts", "offsets").u64s(),
        (1..=n as u64).collect::<Vec<_>>()
    );
}

#[test]
fn empty_particle_frame_is_a_valid_file() {
    let dir = fresh_dir("empty");
    let p = particles(0);
    let path = dir.join("e.vtp");
    write_particles_vtp(&path, &frame(&p, &[], &[])).unwrap();
    let f = Vtp::read(&path);
    assert_eq!(f.piece_attr("NumberOfPoints"), 0);
    assert!(f.array("Points", "Points").bytes.is_empty());
    assert!(f.array("Verts", "offsets").bytes.is_empty());
}

#[test]
fn particle_frame_refuses_mismatched_arrays_and_names() {
    let dir = fresh_dir("bad_particles");
    let mut p = particles(4);
    p.radii.pop();
    let path = dir.join("bad.vtp");
    let e = write_particles_vtp(&path, &frame(&p, &[], &[])).unwrap_err();
    match &e {
        OutputError::Length {
            array,
            expected,
            found,
            ..
        } => {
            assert_eq!((array.as_str(), *expected, *found), ("radii", 4, 3))
        }
        other => panic!("{other}"),
    }
    assert!(
        e.to_string().contains("radii") && e.to_string().contains("positions"),
        "{e}"
    );

    let p = particles(4);
    let short = [1.0, 2.0];
    let e = write_particles_vtp(&path, &frame(&p, &[("temp_K", &short)], &[])).unwrap_err();
    assert!(
        e.to_string().contains("temp_K") && e.to_string().contains('2'),
        "{e}"
    );
    let speed = [0.0; 4];
    let e = write_particles_vtp(&path, &frame(&p, &[("speed", &speed)], &[])).unwrap_err();
    assert!(e.to_string().contains("\"speed\""), "{e}");
    let e = write_particles_vtp(&path, &frame(&p, &[("a b", &speed)], &[])).unwrap_err();
    assert!(e.to_string().contains("\"a b\""), "{e}");
    assert!(
        entries(&dir).is_empty(),
        "nothing written: {:?}",
        entries(&dir)
    );
}

/// A unit cube [0, 1]³ as 12 outward triangles, translated by `t`.
fn cube(t: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let v: Vec<[f64; 3]> = (0..8)
        .map(|i| {
            let c = [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64];
            [c[0] + t[0], c[1] + t[1], c[2] + t[2]]
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let tris = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    (v, tris)
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[test]
fn mesh_frame_round_trips_with_cell_data() {
    let dir = fresh_dir("mesh");
    let (v, t) = cube([0.25, -1.5, 0.125]);
    let region: Vec<u16> = (0..12).map(|k| (k / 4) as u16).collect();
    let force: Vec<[f64; 3]> = (0..12)
        .map(|k| [0.0, 3.0 * k as f64, 4.0 * k as f64])
        .collect();
    let mesh = MeshFrame {
        name: "tool",
        vertices: &v,
        triangles: &t,
        region: Some(&region),
        force: Some(&force),
    };
    let path = dir.join("tool.vtp");
    write_mesh_vtp(&path, &mesh).unwrap();
    let f = Vtp::read(&path);
    assert_eq!(f.piece_attr("NumberOfPoints"), 8);
    assert_eq!(f.piece_attr("NumberOfPolys"), 12);
    assert_eq!(f.piece_attr("NumberOfVerts"), 0);
    let pts = f.array("Points", "Points").f64s();
    assert_eq!(
        bits(&pts),
        bits(&v.iter().flatten().copied().collect::<Vec<_>>())
    );
    let conn = f.array("Polys", "connectivity").u64s();
    assert_eq!(
        conn,
        t.iter().flatten().map(|&i| i as u64).collect::<Vec<_>>()
    );
    assert_eq!(
        f.array("Polys", "offsets").u64s(),
        (1..=12).map(|k| 3 * k).collect::<Vec<_>>()
    );
    // Decoded geometry is the closed unit cube: total area 6, enclosed volume 1 (divergence
    // theorem, V = Σ (p0 · (p1 × p2)) / 6 over outward triangles).
    let p = |i: u64| -> [f64; 3] {
        let k = 3 * i as usize;
        [pts[k], pts[k + 1], pts[k + 2]]
    };
    let (mut area, mut volume) = (0.0, 0.0);
    for tri in conn.chunks_exact(3) {
        let (a, b, c) = (p(tri[0]), p(tri[1]), p(tri[2]));
        let n = cross(sub(b, a), sub(c, a));
        area += 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let bc = cross(b, c);
        volume += (a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2]) / 6.0;
    }
    assert!((area - 6.0).abs() < 1e-12, "area {area}");
    assert!((volume - 1.0).abs() < 1e-12, "volume {volume}");

    assert_eq!(f.array("CellData", "region").u16s(), region);
    let fl = f.array("CellData", "force");
    assert_eq!(fl.components, 3);
    assert_eq!(
        bits(&fl.f64s()),
        bits(&force.iter().flatten().copied().collect::<Vec<_>>())
    );
    // |(0, 3k, 4k)| = 5k exactly.
    let mag = f.array("CellData", "force_magnitude").f64s();
    assert_eq!(mag, (0..12).map(|k| 5.0 * k as f64).collect::<Vec<_>>());

    // Without the optional arrays there is no CellData at all.
    let bare = MeshFrame {
        region: None,
        force: None,
        ..mesh
    };
    write_mesh_vtp(&path, &bare).unwrap();
    assert!(!Vtp::read(&path).text.contains("CellData"));
}

#[test]
fn mesh_frame_refuses_bad_indices_and_lengths() {
    let dir = fresh_dir("bad_mesh");
    let (v, mut t) = cube([0.0; 3]);
    t[5][1] = 8;
    let mesh = MeshFrame {
        name: "tool",
        vertices: &v,
        triangles: &t,
        region: None,
        force: None,
    };
    let e = write_mesh_vtp(&dir.join("m.vtp"), &mesh).unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("triangles[5]") && s.contains("= 8") && s.contains("0..8"),
        "{s}"
    );
    let (v, t) = cube([0.0; 3]);
    let region = [0u16; 11];
    let mesh = MeshFrame {
        name: "tool",
        vertices: &v,
        triangles: &t,
        region: Some(&region),
        force: None,
    };
    let e = write_mesh_vtp(&dir.join("m.vtp"), &mesh).unwrap_err();
    assert!(
        matches!(
            e,
            OutputError::Length {
                expected: 12,
                found: 11,
                ..
            }
        ),
        "{e}"
    );
    let mesh = MeshFrame {
        name: "../x",
        vertices: &v,
        triangles: &t,
        region: None,
        force: None,
    };
    assert!(write_mesh_vtp(&dir.join("m.vtp"), &mesh)
        .unwrap_err()
        .to_string()
        .contains("../x"));
    assert!(entries(&dir).is_empty());
}

#[test]
fn pvd_lists_frames_with_exact_times_and_refuses_going_back() {
    let dir = fresh_dir("pvd");
    let path = dir.join("c.pvd");
    let mut c = Collection::new(&path);
    let times = [0.0, 0.05, 0.1 + 0.2, 1.0 / 3.0];
    for (k, &t) in times.iter().enumerate() {
        c.push(t, format!("frames/a&b_{k:06}.vtp")).unwrap();
        // After every push the file on disk is a complete collection of the frames so far.
        let back = Collection::load(&path).unwrap();
        assert_eq!(back.entries().len(), k + 1);
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert_eq!(doc.root_element().attribute("type"), Some("Collection"));
    let ds: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .collect();
    assert_eq!(ds.len(), 4);
    for (k, d) in ds.iter().enumerate() {
        assert_eq!(
            d.attribute("timestep")
                .unwrap()
                .parse::<f64>()
                .unwrap()
                .to_bits(),
            times[k].to_bits()
        );
        assert_eq!(d.attribute("part"), Some("0"));
        assert_eq!(
            d.attribute("file"),
            Some(format!("frames/a&b_{k:06}.vtp").as_str())
        );
    }
    assert_eq!(Collection::load(&path).unwrap(), c);

    let e = c.push(0.3, "late.vtp").unwrap_err();
    assert!(
        e.to_string().contains("0.3") && e.to_string().contains("later"),
        "{e}"
    );
    assert!(c.push(f64::NAN, "nan.vtp").is_err());
    assert_eq!(
        Collection::load(&path).unwrap().entries().len(),
        4,
        "file unchanged"
    );

    // A torn or foreign file is reported with its path and line.
    let bad = dir.join("bad.pvd");
    std::fs::write(
        &bad,
        "<VTKFile type=\"Collection\">\n<Collection>\n<DataSet file=\"a\"/>",
    )
    .unwrap();
    let e = Collection::load(&bad).unwrap_err();
    assert!(
        matches!(e, OutputError::Parse { .. }) && e.to_string().contains("bad.pvd"),
        "{e}"
    );
    let text = "<VTKFile type=\"Collection\">\n<Collection>\n<DataSet timestep=\"x\" file=\"a\"/>\n</Collection></VTKFile>";
    std::fs::write(&bad, text).unwrap();
    let e = Collection::load(&bad).unwrap_err();
    assert!(
        e.to_string().contains("bad.pvd:3") && e.to_string().contains("\"x\""),
        "{e}"
    );
}

fn tool(shift: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    cube([shift, 0.0, 0.0])
}

#[test]
fn frame_set_writes_layout_and_resumes_after_a_checkpoint() {
    let dir = fresh_dir("frames");
    let p = particles(10);
    let times = [0.0, 0.05, 0.1, 0.15000000000000002, 0.2];
    let mut fs = FrameSet::create(&dir).unwrap();
    for (k, &t) in times.iter().enumerate() {
        let (v, tri) = tool(k as f64);
        let mesh = MeshFrame {
            name: "tool",
            vertices: &v,
            triangles: &tri,
            region: None,
            force: None,
        };
        assert_eq!(
            fs.write_frame(t, &frame(&p, &[], &[]), &[mesh]).unwrap(),
            k as u64
        );
    }
    assert_eq!(entries(&dir), ["frames", "particles.pvd", "tool.pvd"]);
    let expected: Vec<String> = (0..5)
        .flat_map(|k| [format!("particles_{k:06}.vtp"), format!("tool_{k:06}.vtp")])
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    assert_eq!(entries(&dir.join("frames")), expected);
    for series in ["particles", "tool"] {
        let c = Collection::load(dir.join(format!("{series}.pvd"))).unwrap();
        let got: Vec<(f64, String)> = c
            .entries()
            .iter()
            .map(|e| (e.time_s, e.file.clone()))
            .collect();
        let want: Vec<(f64, String)> = times
            .iter()
            .enumerate()
            .map(|(k, &t)| (t, format!("frames/{series}_{k:06}.vtp")))
            .collect();
        assert_eq!(got, want);
    }
    // The mesh's frame 3 is the cube moved by 3 m along x.
    let f = Vtp::read(&dir.join("frames/tool_000003.vtp"));
    assert_eq!(f.array("Points", "Points").f64s()[0], 3.0);

    // A run killed after frame 4's particle file but before its .pvd entries: resume at the
    // checkpoint t = 0.1 s keeps frames 0..=2, deletes the later files, numbers on from 3.
    std::fs::write(dir.join("frames/particles_000005.vtp"), "torn").unwrap();
    drop(fs);
    let mut fs = FrameSet::resume(&dir, 0.1).unwrap();
    assert_eq!(fs.next_index(), 3);
    for series in ["particles", "tool"] {
        let c = Collection::load(dir.join(format!("{series}.pvd"))).unwrap();
        assert_eq!(
            c.entries().iter().map(|e| e.time_s).collect::<Vec<_>>(),
            [0.0, 0.05, 0.1]
        );
    }
    assert!(!dir.join("frames/particles_000003.vtp").exists());
    assert!(!dir.join("frames/tool_000004.vtp").exists());
    let (v, tri) = tool(30.0);
    let mesh = MeshFrame {
        name: "tool",
        vertices: &v,
        triangles: &tri,
        region: None,
        force: None,
    };
    // Going back in time is refused, and nothing is written.
    assert!(fs.write_frame(0.1, &frame(&p, &[], &[]), &[mesh]).is_err());
    assert!(!dir.join("frames/tool_000003.vtp").exists());
    assert_eq!(
        fs.write_frame(0.15, &frame(&p, &[], &[]), &[mesh]).unwrap(),
        3
    );
    let c = fs.collection("tool").unwrap();
    assert_eq!(c.entries().last().unwrap().file, "frames/tool_000003.vtp");
    assert_eq!(
        Vtp::read(&dir.join("frames/tool_000003.vtp"))
            .array("Points", "Points")
            .f64s()[0],
        30.0
    );

    // Two meshes of one name, or a mesh called "particles", are refused.
    let e = fs
        .write_frame(0.2, &frame(&p, &[], &[]), &[mesh, mesh])
        .unwrap_err();
    assert!(e.to_string().contains("meshes[1].name"), "{e}");

    // A fresh run in the same directory starts from nothing.
    let fs = FrameSet::create(&dir).unwrap();
    assert_eq!(fs.next_index(), 0);
    assert_eq!(entries(&dir), ["frames"]);
    assert!(entries(&dir.join("frames")).is_empty());
    assert!(fs
        .slab_path(1.2)
        .unwrap()
        .ends_with("slabs/slab_t0001.200000s.csv"));
}

/// A run's particle frames carry each particle's angular velocity, contact force and contact
/// torque: at the end of the run they are the state the final checkpoint holds.
#[test]
fn run_frames_carry_angular_velocity_force_and_torque() {
    use tilth_study::run::{run, Observer, Progress, RunOptions};
    struct Quiet;
    impl Observer for Quiet {
        fn message(&mut self, _: &str) {}
        fn progress(&mut self, _: &Progress) {}
    }
    let text = tilth_study::shipped::shipped("tiny")
        .unwrap()
        .replace("vtk = false", "vtk = true");
    let s = tilth_study::Scenario::from_toml_str(&text, "tiny").unwrap();
    assert!(s.output.vtk);
    let d = fresh_dir("run-dynamics");
    let opts = RunOptions {
        out_dir: d.clone(),
        ..Default::default()
    };
    let summary = run(&s, &opts, &mut Quiet).unwrap();
    let frames = Collection::load(d.join("particles.pvd")).unwrap();
    let last = frames.entries().last().unwrap();
    assert!((last.time_s - summary.simulated_time_s).abs() < 1e-12);
    let vtp = Vtp::read(&d.join(&last.file));
    let names = vtp.array_names("PointData");
    for n in ["angular_velocity", "contact_force", "contact_torque"] {
        assert!(names.iter().any(|m| m == n), "{n} not in {names:?}");
    }
    let cp: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("checkpoint.json")).unwrap()).unwrap();
    let particles = &cp["world"]["particles"];
    let n = summary.particles as usize;
    let mut moving = 0;
    for (array, field) in [
        ("angular_velocity", "omega"),
        ("contact_force", "force"),
        ("contact_torque", "torque"),
    ] {
        let a = vtp.array("PointData", array);
        assert_eq!(a.components, 3);
        let got = a.f64s();
        let want: Vec<f64> = particles[field]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|v| v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect();
        assert_eq!(got.len(), 3 * n, "{array}");
        assert_eq!(got, want, "{array} against the checkpoint's {field}");
        moving += got.iter().filter(|v| **v != 0.0).count();
    }
    // The soil on the shaken plate spins and presses: the arrays are not all zero.
    assert!(moving > n, "{moving} non-zero components");
}

//! Triangle meshes: vertices (m), triangles, region tags, and the data precomputed for fast
//! sphere queries (normals, edge adjacency and convexity, vertex → triangles, smooth patches,
//! a [`Bvh`]). A `Mesh` is immutable once built; [`Mesh::transformed`] builds a new one.

use glam::DVec3;

use crate::bvh::{Aabb, Bvh};
use crate::error::GeomError;
use crate::motion::Pose;

/// Sentinel: no neighbour across an edge (boundary or non-manifold edge).
pub const NO_NEIGHBOUR: u32 = u32::MAX;

/// Default largest dihedral angle (rad) between two triangles of one smooth surface patch: 30°.
/// A tessellated cylinder of ≥ 12 segments is one patch; the faces of a box are six.
pub const DEFAULT_SMOOTH_ANGLE: f64 = std::f64::consts::PI / 6.0;

/// Dihedral angles below this (rad) count as flat.
pub const FLAT_ANGLE: f64 = 1e-6;

/// How the surface turns across an edge, seen from outside (the side the normals point to).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EdgeKind {
    /// Coplanar neighbours (dihedral angle below [`FLAT_ANGLE`]).
    Flat,
    /// A ridge: the neighbour bends away from the outside (box edge).
    Convex,
    /// A valley: the neighbour bends towards the outside (floor meets wall).
    Concave,
    /// No single, consistently oriented neighbour (open boundary, non-manifold or flipped).
    Boundary,
}

/// Edge statistics that decide watertightness.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Topology {
    /// Edges used by exactly one triangle.
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Edges shared by two triangles that traverse it in the same direction.
    pub misoriented_edges: usize,
}

impl Topology {
    /// Every edge is shared by exactly two triangles with opposite orientation.
    pub fn is_watertight(&self) -> bool {
        self.boundary_edges == 0 && self.non_manifold_edges == 0 && self.misoriented_edges == 0
    }
}

/// A triangle mesh with precomputed query data. Lengths in m.
#[derive(Clone)]
pub struct Mesh {
    name: String,
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    regions: Vec<u16>,
    region_names: Vec<String>,
    smooth_angle: f64,
    // --- derived ---
    pub(crate) corners: Vec<[DVec3; 3]>,
    pub(crate) normals: Vec<DVec3>,
    neighbours: Vec<[u32; 3]>,
    edge_kinds: Vec<[EdgeKind; 3]>,
    vertex_offsets: Vec<u32>,
    vertex_tris: Vec<u32>,
    patches: Vec<u32>,
    patch_count: u32,
    topology: Topology,
    pub(crate) bvh: Bvh,
}

impl std::fmt::Debug for Mesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mesh")
            .field("name", &self.name)
            .field("vertices", &self.vertices.len())
            .field("triangles", &self.triangles.len())
            .field("regions", &self.region_names)
            .field("patches", &self.patch_count)
            .field("topology", &self.topology)
            .finish()
    }
}

impl Mesh {
    /// A mesh with one region named `"surface"`.
    pub fn new(
        name: impl Into<String>,
        vertices: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Mesh, GeomError> {
        let n = triangles.len();
        Mesh::with_regions(
            name,
            vertices,
            triangles,
            vec!["surface".into()],
            vec![0; n],
        )
    }

    /// A mesh whose triangle `i` belongs to region `region_names[regions[i]]`.
    pub fn with_regions(
        name: impl Into<String>,
        vertices: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
        region_names: Vec<String>,
        regions: Vec<u16>,
    ) -> Result<Mesh, GeomError> {
        let name = name.into();
        let bad = |message: String| GeomError::InvalidMesh {
            mesh: name.clone(),
            message,
        };
        if triangles.is_empty() {
            return Err(bad("has no triangles".into()));
        }
        if regions.len() != triangles.len() {
            return Err(bad(format!(
                "{} region tags for {} triangles",
                regions.len(),
                triangles.len()
            )));
        }
        if let Some((i, v)) = vertices.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(bad(format!("vertex {i} is not finite: {v:?}")));
        }
        let nv = vertices.len() as u32;
        let mut corners = Vec::with_capacity(triangles.len());
        let mut normals = Vec::with_capacity(triangles.len());
        for (i, t) in triangles.iter().enumerate() {
            if let Some(&k) = t.iter().find(|&&k| k >= nv) {
                return Err(bad(format!(
                    "triangle {i} uses vertex {k}, but there are {nv} vertices"
                )));
            }
            let c = t.map(|k| vertices[k as usize]);
            let cr = (c[1] - c[0]).cross(c[2] - c[0]);
            let scale = (c[1] - c[0])
                .length_squared()
                .max((c[2] - c[0]).length_squared());
            if cr.length().is_nan() || cr.length() <= 1e-14 * scale {
                return Err(bad(format!("triangle {i} has zero area (vertices {t:?})")));
            }
            corners.push(c);
            normals.push(cr.normalize());
        }
        if let Some((i, r)) = regions
            .iter()
            .enumerate()
            .find(|(_, &r)| r as usize >= region_names.len())
        {
            return Err(bad(format!(
                "triangle {i} has region {r}, but there are {} region names",
                region_names.len()
            )));
        }
        let bvh = Bvh::build(
            &corners
                .iter()
                .map(|c| Aabb::from_points(c.iter().copied()))
                .collect::<Vec<_>>(),
        );
        let mut m = Mesh {
            name,
            vertices,
            triangles,
            regions,
            region_names,
            smooth_angle: DEFAULT_SMOOTH_ANGLE,
            corners,
            normals,
            neighbours: Vec::new(),
            edge_kinds: Vec::new(),
            vertex_offsets: Vec::new(),
            vertex_tris: Vec::new(),
            patches: Vec::new(),
            patch_count: 0,
            topology: Topology::default(),
            bvh,
        };
        m.build_adjacency();
        m.build_patches();
        Ok(m)
    }

    /// The same mesh with another smooth-patch angle (rad, in [0, π)).
    pub fn with_smooth_angle(mut self, angle: f64) -> Result<Mesh, GeomError> {
        if !(0.0..std::f64::consts::PI).contains(&angle) {
            return Err(GeomError::param("smooth_angle", angle, "0 ≤ angle < π rad"));
        }
        self.smooth_angle = angle;
        self.build_patches();
        Ok(self)
    }

    fn build_adjacency(&mut self) {
        let nt = self.triangles.len();
        // (min vertex, max vertex, triangle, edge index) for all 3n directed edges
        let mut edges: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(3 * nt);
        for (i, t) in self.triangles.iter().enumerate() {
            for k in 0..3u8 {
                let (a, b) = (t[k as usize], t[(k as usize + 1) % 3]);
                edges.push((a.min(b), a.max(b), i as u32, k));
            }
        }
        edges.sort_unstable();
        self.neighbours = vec![[NO_NEIGHBOUR; 3]; nt];
        self.edge_kinds = vec![[EdgeKind::Boundary; 3]; nt];
        let mut topo = Topology::default();
        let mut g = 0;
        while g < edges.len() {
            let mut h = g + 1;
            while h < edges.len() && edges[h].0 == edges[g].0 && edges[h].1 == edges[g].1 {
                h += 1;
            }
            match h - g {
                1 => topo.boundary_edges += 1,
                2 => {
                    let (t1, k1) = (edges[g].2, edges[g].3);
                    let (t2, k2) = (edges[g + 1].2, edges[g + 1].3);
                    let dir1 = self.triangles[t1 as usize][k1 as usize];
                    let dir2 = self.triangles[t2 as usize][k2 as usize];
                    if dir1 == dir2 {
                        topo.misoriented_edges += 1;
                    } else {
                        self.neighbours[t1 as usize][k1 as usize] = t2;
                        self.neighbours[t2 as usize][k2 as usize] = t1;
                        let kind = self.classify(t1 as usize, t2 as usize, k2 as usize);
                        self.edge_kinds[t1 as usize][k1 as usize] = kind;
                        self.edge_kinds[t2 as usize][k2 as usize] = kind;
                    }
                }
                _ => topo.non_manifold_edges += 1,
            }
            g = h;
        }
        self.topology = topo;
        // vertex → triangles (CSR)
        let nv = self.vertices.len();
        let mut counts = vec![0u32; nv + 1];
        for t in &self.triangles {
            for &k in t {
                counts[k as usize + 1] += 1;
            }
        }
        for i in 0..nv {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut list = vec![0u32; 3 * nt];
        for (i, t) in self.triangles.iter().enumerate() {
            for &k in t {
                list[fill[k as usize] as usize] = i as u32;
                fill[k as usize] += 1;
            }
        }
        self.vertex_offsets = counts;
        self.vertex_tris = list;
    }

    /// Convexity of the edge shared by t1 and t2 (`k2`: the edge's index in t2).
    fn classify(&self, t1: usize, t2: usize, k2: usize) -> EdgeKind {
        let (n1, n2) = (self.normals[t1], self.normals[t2]);
        let angle = n1.cross(n2).length().atan2(n1.dot(n2));
        if angle < FLAT_ANGLE {
            return EdgeKind::Flat;
        }
        let opposite = self.corners[t2][(k2 + 2) % 3];
        if (opposite - self.corners[t1][0]).dot(n1) < 0.0 {
            EdgeKind::Convex
        } else {
            EdgeKind::Concave
        }
    }

    fn build_patches(&mut self) {
        let nt = self.triangles.len();
        let mut parent: Vec<u32> = (0..nt as u32).collect();
        fn find(p: &mut [u32], mut i: u32) -> u32 {
            while p[i as usize] != i {
                p[i as usize] = p[p[i as usize] as usize];
                i = p[i as usize];
            }
            i
        }
        let cos_max = self.smooth_angle.cos();
        for t in 0..nt {
            for k in 0..3 {
                let o = self.neighbours[t][k];
                if o == NO_NEIGHBOUR || (o as usize) < t {
                    continue;
                }
                if self.normals[t].dot(self.normals[o as usize]) >= cos_max {
                    let (a, b) = (find(&mut parent, t as u32), find(&mut parent, o));
                    if a != b {
                        parent[a.max(b) as usize] = a.min(b);
                    }
                }
            }
        }
        let mut label = vec![u32::MAX; nt];
        let mut patches = vec![0u32; nt];
        let mut count = 0;
        for (t, patch) in patches.iter_mut().enumerate() {
            let r = find(&mut parent, t as u32) as usize;
            if label[r] == u32::MAX {
                label[r] = count;
                count += 1;
            }
            *patch = label[r];
        }
        self.patches = patches;
        self.patch_count = count;
    }

    /// The mesh's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Vertex positions (m).
    pub fn vertices(&self) -> &[DVec3] {
        &self.vertices
    }

    /// Triangles (vertex indices, counter-clockwise seen from the side the normal points to).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Region tag of each triangle (index into [`Mesh::region_names`]).
    pub fn regions(&self) -> &[u16] {
        &self.regions
    }

    /// Region names.
    pub fn region_names(&self) -> &[String] {
        &self.region_names
    }

    /// Index of the region called `name`.
    pub fn region_index(&self, name: &str) -> Option<u16> {
        self.region_names
            .iter()
            .position(|r| r == name)
            .map(|i| i as u16)
    }

    /// The three corners of triangle `t` (m).
    pub fn triangle_corners(&self, t: usize) -> [DVec3; 3] {
        self.corners[t]
    }

    /// Unit normal of triangle `t` (right-hand rule over its vertex order).
    pub fn normal(&self, t: usize) -> DVec3 {
        self.normals[t]
    }

    /// Neighbour across edge `k` of triangle `t`, or [`NO_NEIGHBOUR`].
    pub fn neighbour(&self, t: usize, k: usize) -> u32 {
        self.neighbours[t][k]
    }

    /// Convexity of edge `k` of triangle `t`.
    pub fn edge_kind(&self, t: usize, k: usize) -> EdgeKind {
        self.edge_kinds[t][k]
    }

    /// Triangles that use vertex `v`.
    pub fn vertex_triangles(&self, v: u32) -> &[u32] {
        let (a, b) = (
            self.vertex_offsets[v as usize],
            self.vertex_offsets[v as usize + 1],
        );
        &self.vertex_tris[a as usize..b as usize]
    }

    /// Smooth-surface patch of triangle `t` (triangles joined across edges whose dihedral
    /// angle is at most the smooth angle, [`DEFAULT_SMOOTH_ANGLE`] unless changed).
    pub fn patch(&self, t: usize) -> u32 {
        self.patches[t]
    }

    /// Number of patches.
    pub fn patch_count(&self) -> u32 {
        self.patch_count
    }

    /// Edge statistics; see [`Topology::is_watertight`].
    pub fn topology(&self) -> Topology {
        self.topology
    }

    /// Every edge shared by exactly two triangles with opposite orientation.
    pub fn is_watertight(&self) -> bool {
        self.topology.is_watertight()
    }

    /// Area of triangle `t` (m²).
    pub fn triangle_area(&self, t: usize) -> f64 {
        let c = &self.corners[t];
        0.5 * (c[1] - c[0]).cross(c[2] - c[0]).length()
    }

    /// Total area (m²).
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| self.triangle_area(t))
            .sum()
    }

    /// Area of the triangles tagged with region `region` (m²).
    pub fn region_area(&self, region: u16) -> f64 {
        (0..self.triangles.len())
            .filter(|&t| self.regions[t] == region)
            .map(|t| self.triangle_area(t))
            .sum()
    }

    /// Enclosed volume by the divergence theorem, Σ a·(b×c)/6 (m³); positive for a closed
    /// mesh with outward normals.
    pub fn signed_volume(&self) -> f64 {
        self.corners
            .iter()
            .map(|c| c[0].dot(c[1].cross(c[2])))
            .sum::<f64>()
            / 6.0
    }

    /// Bounding box of the vertices (m).
    pub fn bounding_box(&self) -> Aabb {
        Aabb::from_points(self.vertices.iter().copied())
    }

    /// Longest triangle edge (m).
    pub fn max_edge_length(&self) -> f64 {
        self.corners
            .iter()
            .flat_map(|c| {
                [
                    (c[1] - c[0]).length(),
                    (c[2] - c[1]).length(),
                    (c[0] - c[2]).length(),
                ]
            })
            .fold(0.0, f64::max)
    }

    /// Triangles whose bounding box touches the ball (`center`, `radius`), m. Appends to `out`.
    pub fn triangles_near(&self, center: DVec3, radius: f64, out: &mut Vec<u32>) {
        self.bvh.query_sphere(center, radius, |t| out.push(t));
    }

    /// The mesh moved rigidly by `pose` (all derived data rebuilt).
    pub fn transformed(&self, pose: &Pose) -> Mesh {
        let vertices = self
            .vertices
            .iter()
            .map(|&v| pose.transform_point(v))
            .collect();
        let mut m = Mesh::with_regions(
            self.name.clone(),
            vertices,
            self.triangles.clone(),
            self.region_names.clone(),
            self.regions.clone(),
        )
        .expect("a rigid motion keeps a valid mesh valid");
        if m.smooth_angle != self.smooth_angle {
            m.smooth_angle = self.smooth_angle;
            m.build_patches();
        }
        m
    }

    /// The same geometry with another name.
    pub fn renamed(mut self, name: impl Into<String>) -> Mesh {
        self.name = name.into();
        self
    }

    /// One mesh made of `parts` (vertices not welded across parts; region names united by name).
    pub fn merge(name: impl Into<String>, parts: &[Mesh]) -> Result<Mesh, GeomError> {
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        let mut region_names: Vec<String> = Vec::new();
        let mut regions = Vec::new();
        for p in parts {
            let off = vertices.len() as u32;
            vertices.extend_from_slice(&p.vertices);
            triangles.extend(p.triangles.iter().map(|t| t.map(|k| k + off)));
            let map: Vec<u16> = p
                .region_names
                .iter()
                .map(|r| match region_names.iter().position(|q| q == r) {
                    Some(i) => i as u16,
                    None => {
                        region_names.push(r.clone());
                        (region_names.len() - 1) as u16
                    }
                })
                .collect();
            regions.extend(p.regions.iter().map(|&r| map[r as usize]));
        }
        Mesh::with_regions(name, vertices, triangles, region_names, regions)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit cube from 12 triangles, outward normals.
    pub(crate) fn cube() -> Mesh {
        let v: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        Mesh::new("cube", v, t).unwrap()
    }

    #[test]
    fn cube_topology_area_volume_patches() {
        let c = cube();
        assert!(c.is_watertight(), "{:?}", c.topology());
        assert!((c.area() - 6.0).abs() < 1e-15);
        assert!((c.signed_volume() - 1.0).abs() < 1e-15);
        assert_eq!(c.patch_count(), 6);
        for t in 0..12 {
            for k in 0..3 {
                let kind = c.edge_kind(t, k);
                assert!(
                    kind == EdgeKind::Convex || kind == EdgeKind::Flat,
                    "{kind:?}"
                );
            }
        }
        assert_eq!(c.vertex_triangles(0).len(), 6);
        let b = c.bounding_box();
        assert_eq!((b.min, b.max), (DVec3::ZERO, DVec3::ONE));
    }

    #[test]
    fn open_flipped_and_bad_meshes_are_detected() {
        let c = cube();
        // drop one triangle: 3 boundary edges
        let mut t = c.triangles().to_vec();
        t.pop();
        let open = Mesh::new("open", c.vertices().to_vec(), t.clone()).unwrap();
        assert_eq!(open.topology().boundary_edges, 3);
        assert!(!open.is_watertight());
        // flip one triangle: its 3 edges are misoriented
        let mut t = c.triangles().to_vec();
        t[0].swap(1, 2);
        let flipped = Mesh::new("flipped", c.vertices().to_vec(), t).unwrap();
        assert_eq!(flipped.topology().misoriented_edges, 3);
        let e = Mesh::new("bad", vec![DVec3::ZERO; 3], vec![[0, 1, 5]]).unwrap_err();
        assert!(
            e.to_string()
                .contains("mesh `bad`: triangle 0 uses vertex 5"),
            "{e}"
        );
        let e = Mesh::new(
            "flat",
            vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0],
            vec![[0, 1, 2]],
        )
        .unwrap_err();
        assert!(e.to_string().contains("zero area"), "{e}");
    }

    #[test]
    fn concave_edge_is_classified() {
        // an L: floor z=0 (x in 0..1) and wall x=0 (z in 0..1), normals +z and +x (inside the L)
        let v = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ];
        let t = vec![[0, 1, 2], [0, 2, 3], [0, 3, 5], [0, 5, 4]];
        let m = Mesh::new("L", v, t).unwrap();
        assert_eq!(m.normal(0), DVec3::Z);
        assert_eq!(m.normal(2), DVec3::X);
        // edge 0-3 is shared by triangle 1 (edge 2: 3→0) and triangle 2 (edge 0: 0→3)
        assert_eq!(m.edge_kind(1, 2), EdgeKind::Concave);
        assert_eq!(m.edge_kind(0, 2), EdgeKind::Flat);
        assert_eq!(m.patch_count(), 2);
    }
}

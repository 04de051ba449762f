//! Mesh generators: flat plate (open), slab and cuboid (closed), tube and capped cylinder
//! (closed, about the y axis), part-cylinder shell (closed). Every generator takes a largest
//! triangle edge `max_edge` (m): quads are cut so that their sides are at most max_edge/√2,
//! hence their diagonals at most max_edge (for 4 mm particles, 8 mm suits).
//!
//! Closed shapes come from two builders: [`SheetGrid`] + [`thicken`] (a structured mid-surface
//! grid offset by ± half the thickness along its normals, with side walls; used also for the
//! tiller's blades) and [`revolve`] (a profile turned about the y axis).

use glam::DVec3;

use crate::error::{positive, GeomError};
use crate::mesh::Mesh;

/// Number of intervals of at most `h` on a length `len` (≥ 1).
pub(crate) fn intervals(len: f64, h: f64) -> usize {
    ((len / h) * (1.0 - 1e-12)).ceil().max(1.0) as usize
}

/// Spacing for quads whose diagonals stay below `max_edge`.
pub(crate) fn quad_side(max_edge: f64) -> f64 {
    max_edge / std::f64::consts::SQRT_2
}

/// A structured grid of mid-surface nodes (m) and unit normals: `nk + 1` (or `nk` when periodic
/// in k) columns along k, `nj + 1` rows along j; node (k, j) at `k * (nj + 1) + j`.
#[derive(Clone, Debug)]
pub struct SheetGrid {
    /// Intervals along k.
    pub nk: usize,
    /// Intervals along j.
    pub nj: usize,
    /// Whether column `nk` is column 0 (a closed ring).
    pub periodic_k: bool,
    /// Node positions (m).
    pub points: Vec<DVec3>,
    /// Unit normals at the nodes (the thickness direction).
    pub normals: Vec<DVec3>,
}

impl SheetGrid {
    /// Grid from a function of the column `k` and row `j` returning (point, normal).
    pub fn from_fn(
        nk: usize,
        nj: usize,
        periodic_k: bool,
        mut f: impl FnMut(usize, usize) -> (DVec3, DVec3),
    ) -> SheetGrid {
        let cols = if periodic_k { nk } else { nk + 1 };
        let mut points = Vec::with_capacity(cols * (nj + 1));
        let mut normals = Vec::with_capacity(cols * (nj + 1));
        for k in 0..cols {
            for j in 0..=nj {
                let (p, n) = f(k, j);
                points.push(p);
                normals.push(n);
            }
        }
        SheetGrid {
            nk,
            nj,
            periodic_k,
            points,
            normals,
        }
    }

    fn cols(&self) -> usize {
        if self.periodic_k {
            self.nk
        } else {
            self.nk + 1
        }
    }

    fn node(&self, k: usize, j: usize) -> usize {
        (k % self.cols()) * (self.nj + 1) + j
    }

    /// Cells as (k, [n00, n10, n11, n01]).
    fn cells(&self) -> impl Iterator<Item = (usize, [usize; 4])> + '_ {
        (0..self.nk).flat_map(move |k| {
            (0..self.nj).map(move |j| {
                (
                    k,
                    [
                        self.node(k, j),
                        self.node(k + 1, j),
                        self.node(k + 1, j + 1),
                        self.node(k, j + 1),
                    ],
                )
            })
        })
    }
}

/// Triangles of a quad (n00, n10, n11, n01): normal along ∂k × ∂j.
fn quad(q: [u32; 4]) -> [[u32; 3]; 2] {
    [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
}

/// Flips every triangle when the signed volume is negative, so closed meshes face outwards.
fn outward(
    name: &str,
    vertices: Vec<DVec3>,
    mut tris: Vec<[u32; 3]>,
    region_names: Vec<String>,
    regions: Vec<u16>,
) -> Result<Mesh, GeomError> {
    let vol: f64 = tris
        .iter()
        .map(|t| {
            vertices[t[0] as usize].dot(vertices[t[1] as usize].cross(vertices[t[2] as usize]))
        })
        .sum();
    if vol < 0.0 {
        for t in &mut tris {
            t.swap(1, 2);
        }
    }
    Mesh::with_regions(name, vertices, tris, region_names, regions)
}

/// The closed solid swept by the grid's mid-surface offset by ± `thickness`/2 along its
/// normals, cut into `layers` across the thickness on the side walls. `cell_region(k)` tags
/// the cells of column k (and the walls next to them). Outward normals.
pub fn thicken(
    name: &str,
    grid: &SheetGrid,
    thickness: f64,
    layers: usize,
    region_names: Vec<String>,
    cell_region: impl Fn(usize) -> u16,
) -> Result<Mesh, GeomError> {
    positive(&format!("{name}.thickness"), thickness)?;
    let layers = layers.max(1);
    let nn = grid.points.len();
    let h = thickness / 2.0;
    let mut v: Vec<DVec3> = Vec::with_capacity(2 * nn);
    v.extend(
        grid.points
            .iter()
            .zip(&grid.normals)
            .map(|(p, n)| *p + *n * h),
    );
    v.extend(
        grid.points
            .iter()
            .zip(&grid.normals)
            .map(|(p, n)| *p - *n * h),
    );
    let mut tris = Vec::new();
    let mut regions = Vec::new();
    for (k, c) in grid.cells() {
        let top = c.map(|i| i as u32);
        let bot = c.map(|i| (i + nn) as u32);
        for t in quad(top) {
            tris.push(t);
            regions.push(cell_region(k));
        }
        for t in quad(bot) {
            tris.push([t[0], t[2], t[1]]);
            regions.push(cell_region(k));
        }
    }
    // top-face boundary, as directed in the top triangles, with the column of its cell
    let mut boundary: Vec<(usize, usize, usize)> = Vec::new();
    for k in 0..grid.nk {
        boundary.push((grid.node(k, 0), grid.node(k + 1, 0), k));
        boundary.push((grid.node(k + 1, grid.nj), grid.node(k, grid.nj), k));
    }
    if !grid.periodic_k {
        for j in 0..grid.nj {
            boundary.push((
                grid.node(grid.nk, j),
                grid.node(grid.nk, j + 1),
                grid.nk - 1,
            ));
            boundary.push((grid.node(0, j + 1), grid.node(0, j), 0));
        }
    }
    // wall vertices: layer L of node i (L = layers: top, 0: bottom)
    let mut inner = std::collections::HashMap::new();
    let mut at = |i: usize, l: usize, v: &mut Vec<DVec3>| -> u32 {
        if l == layers {
            return i as u32;
        }
        if l == 0 {
            return (i + nn) as u32;
        }
        *inner.entry((i, l)).or_insert_with(|| {
            let z = -h + thickness * l as f64 / layers as f64;
            v.push(grid.points[i] + grid.normals[i] * z);
            (v.len() - 1) as u32
        })
    };
    for (u, w, k) in boundary {
        for l in (1..=layers).rev() {
            let a = at(u, l, &mut v);
            let b = at(w, l, &mut v);
            let c = at(w, l - 1, &mut v);
            let d = at(u, l - 1, &mut v);
            tris.push([b, a, d]);
            tris.push([b, d, c]);
            regions.push(cell_region(k));
            regions.push(cell_region(k));
        }
    }
    outward(name, v, tris, region_names, regions)
}

/// Closed surface of revolution about the y axis: `profile` is a list of (ρ, y) points (m);
/// `closed` joins the last point to the first; points with ρ = 0 are poles. `segments` around.
pub fn revolve(
    name: &str,
    profile: &[(f64, f64)],
    closed: bool,
    segments: usize,
) -> Result<Mesh, GeomError> {
    let n = segments.max(3);
    let mut v = Vec::new();
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for &(rho, y) in profile {
        if rho == 0.0 {
            v.push(DVec3::new(0.0, y, 0.0));
            rings.push(vec![(v.len() - 1) as u32; n]);
        } else {
            let start = v.len() as u32;
            v.extend((0..n).map(|a| {
                let t = std::f64::consts::TAU * a as f64 / n as f64;
                DVec3::new(rho * t.cos(), y, rho * t.sin())
            }));
            rings.push((start..start + n as u32).collect());
        }
    }
    let m = profile.len();
    let spans = if closed { m } else { m - 1 };
    let mut tris = Vec::new();
    for i in 0..spans {
        let (r0, r1) = (&rings[i], &rings[(i + 1) % m]);
        for a in 0..n {
            let b = (a + 1) % n;
            for t in [[r0[a], r1[a], r1[b]], [r0[a], r1[b], r0[b]]] {
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    tris.push(t);
                }
            }
        }
    }
    let k = tris.len();
    outward(name, v, tris, vec!["surface".into()], vec![0; k])
}

/// Open flat rectangle `origin + a·u + b·v`, a ∈ [0, len_u], b ∈ [0, len_v] (m; u, v unit and
/// orthogonal); normal u × v.
pub fn plate(
    name: &str,
    origin: DVec3,
    u: DVec3,
    v: DVec3,
    len_u: f64,
    len_v: f64,
    max_edge: f64,
) -> Result<Mesh, GeomError> {
    positive(&format!("{name}.length"), len_u)?;
    positive(&format!("{name}.width"), len_v)?;
    positive(&format!("{name}.max_edge"), max_edge)?;
    let h = quad_side(max_edge);
    let (nu, nv) = (intervals(len_u, h), intervals(len_v, h));
    let g = SheetGrid::from_fn(nu, nv, false, |k, j| {
        (
            origin + u * (len_u * k as f64 / nu as f64) + v * (len_v * j as f64 / nv as f64),
            u.cross(v),
        )
    });
    let tris: Vec<[u32; 3]> = g
        .cells()
        .flat_map(|(_, c)| quad(c.map(|i| i as u32)))
        .collect();
    Mesh::new(name, g.points, tris)
}

/// Closed slab: the rectangle `origin + a·u + b·v` (a ∈ [0, len_u], b ∈ [0, len_v]) as
/// mid-surface, thickness along u × v (m).
#[allow(clippy::too_many_arguments)]
pub fn slab(
    name: &str,
    origin: DVec3,
    u: DVec3,
    v: DVec3,
    len_u: f64,
    len_v: f64,
    thickness: f64,
    max_edge: f64,
) -> Result<Mesh, GeomError> {
    positive(&format!("{name}.length"), len_u)?;
    positive(&format!("{name}.width"), len_v)?;
    positive(&format!("{name}.max_edge"), max_edge)?;
    let h = quad_side(max_edge);
    let (nu, nv) = (intervals(len_u, h), intervals(len_v, h));
    let n = u.cross(v);
    let g = SheetGrid::from_fn(nu, nv, false, |k, j| {
        (
            origin + u * (len_u * k as f64 / nu as f64) + v * (len_v * j as f64 / nv as f64),
            n,
        )
    });
    thicken(
        name,
        &g,
        thickness,
        intervals(thickness, h),
        vec!["surface".into()],
        |_| 0,
    )
}

/// Closed axis-aligned box with centre and half extents (m).
pub fn cuboid(name: &str, center: DVec3, half: DVec3, max_edge: f64) -> Result<Mesh, GeomError> {
    slab(
        name,
        center - half + DVec3::new(0.0, 0.0, half.z),
        DVec3::X,
        DVec3::Y,
        2.0 * half.x,
        2.0 * half.y,
        2.0 * half.z,
        max_edge,
    )
}

/// Closed tube about the y axis, centred at the origin: radii `r_in` < `r_out`, length along y (m).
pub fn tube(
    name: &str,
    r_in: f64,
    r_out: f64,
    length: f64,
    max_edge: f64,
) -> Result<Mesh, GeomError> {
    positive(&format!("{name}.inner_radius"), r_in)?;
    positive(&format!("{name}.length"), length)?;
    positive(&format!("{name}.max_edge"), max_edge)?;
    if r_out.is_nan() || r_out <= r_in {
        return Err(GeomError::param(
            format!("{name}.outer_radius"),
            r_out,
            format!("> inner radius {r_in} m"),
        ));
    }
    let h = quad_side(max_edge);
    let mut prof = Vec::new();
    let (nr, nl) = (intervals(r_out - r_in, h), intervals(length, h));
    let y0 = length / 2.0;
    prof.extend((0..nr).map(|i| (r_in + (r_out - r_in) * i as f64 / nr as f64, y0)));
    prof.extend((0..nl).map(|i| (r_out, y0 - length * i as f64 / nl as f64)));
    prof.extend((0..nr).map(|i| (r_out - (r_out - r_in) * i as f64 / nr as f64, -y0)));
    prof.extend((0..nl).map(|i| (r_in, -y0 + length * i as f64 / nl as f64)));
    revolve(
        name,
        &prof,
        true,
        intervals(std::f64::consts::TAU * r_out, h),
    )
}

/// Closed solid cylinder about the y axis, centred at the origin (m), capped with polar grids.
pub fn cylinder(name: &str, radius: f64, length: f64, max_edge: f64) -> Result<Mesh, GeomError> {
    positive(&format!("{name}.radius"), radius)?;
    positive(&format!("{name}.length"), length)?;
    positive(&format!("{name}.max_edge"), max_edge)?;
    let h = quad_side(max_edge);
    let (nr, nl) = (intervals(radius, h), intervals(length, h));
    let y0 = length / 2.0;
    let mut prof = Vec::new();
    prof.extend((0..nr).map(|i| (radius * i as f64 / nr as f64, y0)));
    prof.extend((0..nl).map(|i| (radius, y0 - length * i as f64 / nl as f64)));
    prof.extend((0..=nr).map(|i| (radius - radius * i as f64 / nr as f64, -y0)));
    revolve(
        name,
        &prof,
        false,
        intervals(std::f64::consts::TAU * radius, h),
    )
}

/// Closed part-cylinder shell coaxial with the y axis: inner radius `r_in`, wall `thickness`,
/// from elevation angle `a0` to `a1` (rad, measured from +x towards +z), width along y centred
/// on y = 0 (m).
pub fn part_cylinder_shell(
    name: &str,
    r_in: f64,
    thickness: f64,
    a0: f64,
    a1: f64,
    width: f64,
    max_edge: f64,
) -> Result<Mesh, GeomError> {
    positive(&format!("{name}.radius"), r_in)?;
    positive(&format!("{name}.width"), width)?;
    positive(&format!("{name}.max_edge"), max_edge)?;
    if !(a1 > a0 && a1 - a0 < std::f64::consts::TAU) {
        return Err(GeomError::param(
            format!("{name}.end_angle"),
            a1,
            format!("in ({a0}, {a0} + 2π) rad"),
        ));
    }
    let h = quad_side(max_edge);
    let rm = r_in + thickness / 2.0;
    let na = intervals((a1 - a0) * (r_in + thickness), h);
    let nw = intervals(width, h);
    let g = SheetGrid::from_fn(na, nw, false, |k, j| {
        let a = a0 + (a1 - a0) * k as f64 / na as f64;
        let e = DVec3::new(a.cos(), 0.0, a.sin());
        (
            e * rm + DVec3::Y * (-width / 2.0 + width * j as f64 / nw as f64),
            e,
        )
    });
    thicken(
        name,
        &g,
        thickness,
        intervals(thickness, h),
        vec!["surface".into()],
        |_| 0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn check_closed(m: &Mesh, max_edge: f64) {
        assert!(m.is_watertight(), "{}: {:?}", m.name(), m.topology());
        assert!(m.signed_volume() > 0.0, "{} faces inwards", m.name());
        assert!(
            m.max_edge_length() <= max_edge * (1.0 + 1e-12),
            "{}: {}",
            m.name(),
            m.max_edge_length()
        );
    }

    #[test]
    fn cuboid_is_closed_with_exact_area_and_volume() {
        let b = cuboid(
            "b",
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(0.05, 0.02, 0.012),
            0.008,
        )
        .unwrap();
        check_closed(&b, 0.008);
        let (x, y, z) = (0.1, 0.04, 0.024);
        assert!((b.area() - 2.0 * (x * y + y * z + z * x)).abs() < 1e-15);
        assert!((b.signed_volume() - x * y * z).abs() < 1e-17);
        let bb = b.bounding_box();
        assert!((bb.min - DVec3::new(0.05, 0.18, 0.288)).length() < 1e-15);
        assert_eq!(b.patch_count(), 6);
    }

    #[test]
    fn tube_and_cylinder_volumes_approach_the_analytic_values() {
        let (ri, ro, l) = (0.0385, 0.0445, 0.68);
        let t = tube("t", ri, ro, l, 0.008).unwrap();
        check_closed(&t, 0.008);
        // inscribed polygon of n sides: area (n/2) r² sin(2π/n)
        let n = intervals(2.0 * PI * ro, quad_side(0.008)) as f64;
        let poly = |r: f64| 0.5 * n * r * r * (2.0 * PI / n).sin();
        assert!((t.signed_volume() - (poly(ro) - poly(ri)) * l).abs() < 1e-12);
        let c = cylinder("c", 0.0445, 0.1, 0.008).unwrap();
        check_closed(&c, 0.008);
        assert!((c.signed_volume() - poly(0.0445) * 0.1).abs() < 1e-12);
        assert!((c.signed_volume() / (PI * 0.0445f64.powi(2) * 0.1) - 1.0).abs() < 0.01);
        // the curved side is one smooth patch, the caps two more
        assert_eq!(c.patch_count(), 3);
    }

    #[test]
    fn part_cylinder_shell_spans_its_angles() {
        let s = part_cylinder_shell("shield", 0.275, 0.003, PI / 6.0, PI, 0.48, 0.008).unwrap();
        check_closed(&s, 0.008);
        let rmin = s
            .vertices()
            .iter()
            .map(|v| (v.x * v.x + v.z * v.z).sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!((rmin - 0.275).abs() < 1e-12);
        // volume of a sector ring: ½ Δa (ro² − ri²) w, tessellation below by < 0.1 %
        let exact = 0.5 * (PI - PI / 6.0) * (0.278f64.powi(2) - 0.275f64.powi(2)) * 0.48;
        assert!(
            (s.signed_volume() / exact - 1.0).abs() < 1e-3,
            "{}",
            s.signed_volume() / exact
        );
        let bb = s.bounding_box();
        assert!((bb.max.z - 0.278).abs() < 1e-3 && (bb.min.x + 0.278).abs() < 1e-12);
    }

    #[test]
    fn plate_is_open_with_exact_area() {
        let p = plate("p", DVec3::ZERO, DVec3::X, DVec3::Y, 0.2, 0.1, 0.008).unwrap();
        assert!(!p.is_watertight());
        assert!((p.area() - 0.02).abs() < 1e-15);
        assert!(p.max_edge_length() <= 0.008);
        assert!((0..p.triangle_count()).all(|t| p.normal(t) == DVec3::Z));
        let e = plate("p", DVec3::ZERO, DVec3::X, DVec3::Y, -1.0, 0.1, 0.008).unwrap_err();
        assert!(e.to_string().contains("p.length = -1"), "{e}");
    }
}

//! Static boundaries (SPEC §4 "static geometry"): analytic planes now; triangle-mesh bodies
//! (from `tilth-geom`) plug in later as another [`Boundary`] variant next to them, sharing the
//! contact list and the force accumulation below.
//!
//! A particle–wall contact uses the (particle material, wall material) law with R* = Rᵢ and
//! m* = mᵢ (SPEC §3, "against geometry: R₂ = ∞, m₂ = ∞"). Its tangential history is kept per
//! (particle, wall) pair and survives neighbour rebuilds and sorting.

use crate::error::{positive, DemError};
use glam::DVec3;

/// The finite rectangle of a plane: centred on the plane's point, spanned by `u` and
/// `v = normal × u`, half-lengths `half_u`, `half_v` (m). A particle interacts only while the
/// projection of its centre lies inside.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlaneExtent {
    /// Unit in-plane axis.
    pub u: DVec3,
    /// Half-length along `u` (m).
    pub half_u: f64,
    /// Half-length along `normal × u` (m).
    pub half_v: f64,
}

/// A plane through `point` with unit `normal` pointing into the particles' side.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plane {
    /// A point of the plane (m).
    pub point: DVec3,
    /// Unit inward normal.
    pub normal: DVec3,
    /// `None`: infinite plane.
    pub extent: Option<PlaneExtent>,
}

impl Plane {
    /// An infinite plane; `normal` need not be unit length (it is normalised) but must not be zero.
    pub fn new(point: DVec3, normal: DVec3) -> Result<Self, DemError> {
        let len = normal.length();
        if !(len.is_finite() && len > 0.0 && point.is_finite()) {
            return Err(DemError::Invalid(format!(
                "plane: point {point} and normal {normal} must be finite and the normal non-zero"
            )));
        }
        Ok(Plane {
            point,
            normal: normal / len,
            extent: None,
        })
    }

    /// A finite rectangle centred on `point`, spanned by `u` (made perpendicular to `normal`)
    /// and `normal × u`, with half-lengths (m).
    pub fn rectangle(
        point: DVec3,
        normal: DVec3,
        u: DVec3,
        half_u: f64,
        half_v: f64,
    ) -> Result<Self, DemError> {
        let mut p = Plane::new(point, normal)?;
        positive("plane.half_u", half_u)?;
        positive("plane.half_v", half_v)?;
        let u = u - p.normal * u.dot(p.normal);
        let ul = u.length();
        if !(ul.is_finite() && ul > 0.0) {
            return Err(DemError::Invalid(format!(
                "plane: in-plane axis {u} is parallel to the normal"
            )));
        }
        p.extent = Some(PlaneExtent {
            u: u / ul,
            half_u,
            half_v,
        });
        Ok(p)
    }

    /// Signed distance (m) of `x` from the plane, positive on the inward side; `None` when the
    /// projection of `x` falls outside a finite extent.
    #[inline]
    pub fn signed_distance(&self, x: DVec3) -> Option<f64> {
        let r = x - self.point;
        if let Some(e) = &self.extent {
            let v = self.normal.cross(e.u);
            if r.dot(e.u).abs() > e.half_u || r.dot(v).abs() > e.half_v {
                return None;
            }
        }
        Some(r.dot(self.normal))
    }
}

/// The shape of a boundary. Meshes (rigid bodies of `tilth-geom` triangles) are added here later.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Boundary {
    /// An analytic plane.
    Plane(Plane),
}

/// A static boundary with a material and the load it felt at the last force evaluation.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wall {
    /// Name for reports, e.g. `floor`.
    pub name: String,
    /// Its shape.
    pub boundary: Boundary,
    /// Index into the material table.
    pub material: u16,
    /// Total force (N) the particles exerted on the wall at the last force evaluation.
    pub force: DVec3,
    /// Total torque (N m) about the wall's reference point (a plane's `point`) from those forces
    /// (rolling-resistance torques excluded, as EDEM does).
    pub torque: DVec3,
}

impl Wall {
    /// A wall from a plane.
    pub fn plane(name: impl Into<String>, plane: Plane, material: u16) -> Self {
        Wall {
            name: name.into(),
            boundary: Boundary::Plane(plane),
            material,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
        }
    }

    /// The soil bin: a floor at `lo.z` and four side walls at `lo.x`, `hi.x`, `lo.y`, `hi.y`,
    /// all infinite planes with inward normals, named `floor`, `wall_x_lo`, `wall_x_hi`,
    /// `wall_y_lo`, `wall_y_hi`. With `lid`, a ceiling `lid` at `hi.z` is added.
    pub fn bin(lo: DVec3, hi: DVec3, material: u16, lid: bool) -> Result<Vec<Wall>, DemError> {
        let mut w = vec![
            Wall::plane("floor", Plane::new(lo, DVec3::Z)?, material),
            Wall::plane("wall_x_lo", Plane::new(lo, DVec3::X)?, material),
            Wall::plane("wall_x_hi", Plane::new(hi, -DVec3::X)?, material),
            Wall::plane("wall_y_lo", Plane::new(lo, DVec3::Y)?, material),
            Wall::plane("wall_y_hi", Plane::new(hi, -DVec3::Y)?, material),
        ];
        if lid {
            w.push(Wall::plane("lid", Plane::new(hi, -DVec3::Z)?, material));
        }
        Ok(w)
    }

    /// Reference point for the wall torque (m).
    pub fn reference_point(&self) -> DVec3 {
        match &self.boundary {
            Boundary::Plane(p) => p.point,
        }
    }

    /// Contact of a sphere centred at `x`: the signed gap distance `d` from the centre to the
    /// surface (m) and the unit normal from the wall to the sphere, or `None` when the sphere
    /// cannot touch (outside a finite extent).
    #[inline]
    pub(crate) fn probe(&self, x: DVec3) -> Option<(f64, DVec3)> {
        match &self.boundary {
            Boundary::Plane(p) => p.signed_distance(x).map(|d| (d, p.normal)),
        }
    }
}

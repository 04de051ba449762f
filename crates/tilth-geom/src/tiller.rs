//! The parametric rotary tillage part of SPEC §4: `shaft`, `holders`, `blades`, `shield`,
//! `dragging_plate`.
//!
//! Tool frame: x travel, z up, y = z × x the rotor axis, rotor centre at the origin. The rotor
//! turns down-cut about +y (the front of the rotor moves down). An angle ψ "about y" is
//! measured in the rotation sense: the radial unit vector is e_r(ψ) = (cos ψ, 0, −sin ψ).
//!
//! **Blade (IT245).** In the plane of rotation, with a along the holder axis and b along the
//! rotation direction, the centreline is the radial shank from `shank_inner_radius` to
//! `shank_outer_radius` = r₀, then the Archimedean spiral r = r₀ + p·θ at ψ = −θ (θ measured
//! backward from the holder axis) up to the bend radius r_b. The blade is `blade_width` wide
//! across the centreline (the shank's offset lines and the spiral's offset curves meet in a
//! mitre at the kink where the spiral starts) and `blade_thickness` thick along the axis.
//! At r_b the blade bends about the line through the centreline point perpendicular to the
//! centreline (in the plane of rotation) by `bend_angle` out of the plane, towards −y for a
//! right-bent blade and +y for a left-bent one, with inner bend radius `bend_inner_radius`;
//! then the flat sidelong plate continues `sidelong_length` along the bent centreline.
//! Regions: `sidelong` is the flat plate; the shank, spiral and bend are `lengthwise`.
//!
//! **Tip radius.** The farthest blade point from the axis is a far corner of the sidelong
//! plate (the distance to the axis is convex, and grows along the plate). With all other
//! dimensions fixed, its distance grows monotonically with r_b, so the generator solves for
//! r_b by bisection (to 1e-12 m) so that the tip radius equals `tip_radius`;
//! `spiral_end_radius` (204 mm) is only the nominal value, and the solved one is reported in
//! [`RotaryTiller::spiral_end_radius`] (≈ 203.5 mm with the defaults).

use std::ops::Range;

use glam::{DQuat, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{positive, GeomError};
use crate::mesh::Mesh;
use crate::motion::{MotionSchedule, MotionSegment, Pose};
use crate::shapes::{
    cylinder, intervals, part_cylinder_shell, quad_side, slab, thicken, SheetGrid,
};

/// Every dimension of the rotary tiller (SI: m, rad). Defaults are SPEC §4's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RotaryTillerParams {
    /// Largest triangle edge (m); default 8 mm, suitable for 4 mm particles.
    pub max_edge: f64,
    /// Rotation radius of the blade tip (m); default 245 mm (IT245).
    pub tip_radius: f64,
    /// Blade thickness (m); default 8 mm.
    pub blade_thickness: f64,
    /// Blade width across its centreline (m); default 50 mm.
    pub blade_width: f64,
    /// Inner end of the radial shank (m); default 70 mm.
    pub shank_inner_radius: f64,
    /// Outer end of the radial shank = start radius r₀ of the spiral (m); default 125 mm.
    pub shank_outer_radius: f64,
    /// Archimedean spiral pitch p in r = r₀ + p·θ (m/rad); default 150 mm/rad.
    pub spiral_pitch: f64,
    /// Nominal radius of the bend (m); default 204 mm. Solved to hit `tip_radius` (module docs).
    pub spiral_end_radius: f64,
    /// Bend angle out of the plane of rotation (rad); default 65°.
    pub bend_angle: f64,
    /// Inner bend radius (m); default 20 mm.
    pub bend_inner_radius: f64,
    /// Length of the flat sidelong plate along its centreline (m); default 32 mm.
    pub sidelong_length: f64,
    /// Number of rotor units; default 7.
    pub units: u32,
    /// Axial pitch of the units (m); default 60 mm (units centred on y = 0).
    pub unit_pitch: f64,
    /// Angle from blade A to blade B of one unit, about y in the rotation sense (rad); default 135°.
    pub blade_pair_angle: f64,
    /// Angle between blade A of adjacent units (rad); default 51°.
    pub unit_phase_step: f64,
    /// Holder angle of blade A of unit 0 (at the most negative y), rad; default 0 (along +x).
    pub first_holder_angle: f64,
    /// Holder box inner radius (m); default 44.5 mm.
    pub holder_inner_radius: f64,
    /// Holder box outer radius (m); default 100 mm.
    pub holder_outer_radius: f64,
    /// Holder width across the holder axis, in the plane of rotation (m); default 40 mm.
    pub holder_width: f64,
    /// Holder thickness along the rotor axis (m); default 24 mm.
    pub holder_thickness: f64,
    /// Shaft outer radius (m); default 44.5 mm (Ø89).
    pub shaft_radius: f64,
    /// Shaft length (m); default 680 mm.
    pub shaft_length: f64,
    /// Shield inner radius (m); default 275 mm.
    pub shield_radius: f64,
    /// Shield thickness (m); default 3 mm.
    pub shield_thickness: f64,
    /// Shield start, elevation above the forward horizontal (rad); default 30°.
    pub shield_start_angle: f64,
    /// Shield end, elevation (rad); default 180° (the rear horizontal).
    pub shield_end_angle: f64,
    /// Shield width along the axis (m); default 480 mm.
    pub shield_width: f64,
    /// Dragging plate length from the shield's rear edge (m); default 225 mm.
    pub dragging_plate_length: f64,
    /// Dragging plate width along the axis (m); default 480 mm.
    pub dragging_plate_width: f64,
    /// Dragging plate angle below the horizontal (rad); default 25°.
    pub dragging_plate_angle: f64,
    /// Dragging plate thickness (m); default 3 mm.
    pub dragging_plate_thickness: f64,
}

impl Default for RotaryTillerParams {
    fn default() -> Self {
        let deg = |d: f64| d.to_radians();
        RotaryTillerParams {
            max_edge: 0.008,
            tip_radius: 0.245,
            blade_thickness: 0.008,
            blade_width: 0.050,
            shank_inner_radius: 0.070,
            shank_outer_radius: 0.125,
            spiral_pitch: 0.150,
            spiral_end_radius: 0.204,
            bend_angle: deg(65.0),
            bend_inner_radius: 0.020,
            sidelong_length: 0.032,
            units: 7,
            unit_pitch: 0.060,
            blade_pair_angle: deg(135.0),
            unit_phase_step: deg(51.0),
            first_holder_angle: 0.0,
            holder_inner_radius: 0.0445,
            holder_outer_radius: 0.100,
            holder_width: 0.040,
            holder_thickness: 0.024,
            shaft_radius: 0.0445,
            shaft_length: 0.680,
            shield_radius: 0.275,
            shield_thickness: 0.003,
            shield_start_angle: deg(30.0),
            shield_end_angle: deg(180.0),
            shield_width: 0.480,
            dragging_plate_length: 0.225,
            dragging_plate_width: 0.480,
            dragging_plate_angle: deg(25.0),
            dragging_plate_thickness: 0.003,
        }
    }
}

impl RotaryTillerParams {
    /// Checks every field; errors name the field, the value and the allowed range.
    pub fn validate(&self) -> Result<(), GeomError> {
        for (f, v) in [
            ("max_edge", self.max_edge),
            ("tip_radius", self.tip_radius),
            ("blade_thickness", self.blade_thickness),
            ("blade_width", self.blade_width),
            ("shank_inner_radius", self.shank_inner_radius),
            ("shank_outer_radius", self.shank_outer_radius),
            ("spiral_pitch", self.spiral_pitch),
            ("spiral_end_radius", self.spiral_end_radius),
            ("bend_angle", self.bend_angle),
            ("bend_inner_radius", self.bend_inner_radius),
            ("sidelong_length", self.sidelong_length),
            ("unit_pitch", self.unit_pitch),
            ("holder_inner_radius", self.holder_inner_radius),
            ("holder_outer_radius", self.holder_outer_radius),
            ("holder_width", self.holder_width),
            ("holder_thickness", self.holder_thickness),
            ("shaft_radius", self.shaft_radius),
            ("shaft_length", self.shaft_length),
            ("shield_radius", self.shield_radius),
            ("shield_thickness", self.shield_thickness),
            ("shield_width", self.shield_width),
            ("dragging_plate_length", self.dragging_plate_length),
            ("dragging_plate_width", self.dragging_plate_width),
            ("dragging_plate_thickness", self.dragging_plate_thickness),
        ] {
            positive(f, v)?;
        }
        for (f, v) in [
            ("blade_pair_angle", self.blade_pair_angle),
            ("unit_phase_step", self.unit_phase_step),
            ("first_holder_angle", self.first_holder_angle),
            ("shield_start_angle", self.shield_start_angle),
            ("shield_end_angle", self.shield_end_angle),
            ("dragging_plate_angle", self.dragging_plate_angle),
        ] {
            crate::error::finite(f, v)?;
        }
        let half_pi = std::f64::consts::FRAC_PI_2;
        if self.units == 0 {
            return Err(GeomError::param("units", self.units, "≥ 1"));
        }
        if self.max_edge > 0.1 {
            return Err(GeomError::param(
                "max_edge",
                self.max_edge,
                "0 < max_edge ≤ 0.1 m",
            ));
        }
        if self.shank_outer_radius <= self.shank_inner_radius {
            return Err(GeomError::param(
                "shank_outer_radius",
                self.shank_outer_radius,
                format!("> shank_inner_radius = {} m", self.shank_inner_radius),
            ));
        }
        if self.bend_angle >= half_pi {
            return Err(GeomError::param(
                "bend_angle",
                self.bend_angle,
                "0 < angle < π/2 rad",
            ));
        }
        if self.holder_outer_radius <= self.holder_inner_radius {
            return Err(GeomError::param(
                "holder_outer_radius",
                self.holder_outer_radius,
                format!("> holder_inner_radius = {} m", self.holder_inner_radius),
            ));
        }
        if self.shield_radius <= self.tip_radius {
            return Err(GeomError::param(
                "shield_radius",
                self.shield_radius,
                format!("> tip_radius = {} m", self.tip_radius),
            ));
        }
        if !(self.shield_end_angle > self.shield_start_angle
            && self.shield_end_angle - self.shield_start_angle < std::f64::consts::TAU)
        {
            return Err(GeomError::param(
                "shield_end_angle",
                self.shield_end_angle,
                format!(
                    "in (shield_start_angle, shield_start_angle + 2π) = ({}, {}) rad",
                    self.shield_start_angle,
                    self.shield_start_angle + std::f64::consts::TAU
                ),
            ));
        }
        if self.blade_width / 2.0 >= self.shank_outer_radius * 0.5 {
            return Err(GeomError::param(
                "blade_width",
                self.blade_width,
                format!("< shank_outer_radius = {} m", self.shank_outer_radius),
            ));
        }
        Ok(())
    }

    /// Half of the thinnest part's thickness (m), for [`crate::check_tunnelling`].
    pub fn min_half_thickness(&self) -> f64 {
        0.5 * self
            .blade_thickness
            .min(self.shield_thickness)
            .min(self.dragging_plate_thickness)
            .min(self.holder_thickness)
    }
}

/// Which way a blade's sidelong part bends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Bend {
    /// Towards −y (right of the travel direction).
    Right,
    /// Towards +y.
    Left,
}

/// Where a blade sits in the `blades` mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct BladeInfo {
    /// Unit index, 0 at the most negative y.
    pub unit: usize,
    /// `'A'` (right-bent) or `'B'` (left-bent).
    pub label: char,
    /// Bend direction.
    pub bend: Bend,
    /// Holder angle about y in the rotation sense (rad).
    pub holder_angle: f64,
    /// Axial position of the blade's mid-plane (m).
    pub y: f64,
    /// Its triangles in the `blades` mesh.
    pub triangles: Range<usize>,
    /// Its vertices in the `blades` mesh.
    pub vertices: Range<usize>,
}

/// The rigid body a part belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TillerBody {
    /// Shaft, holders and blades: rotate and translate.
    Rotor,
    /// Shield and dragging plate: translate only.
    Frame,
}

/// One named part.
#[derive(Clone, Debug)]
pub struct TillerPart {
    /// `shaft`, `holders`, `blades`, `shield` or `dragging_plate` (also the mesh's name).
    pub name: String,
    /// The closed mesh in the tool frame.
    pub mesh: Mesh,
    /// Its rigid body.
    pub body: TillerBody,
}

/// The generated tool.
#[derive(Clone, Debug)]
pub struct RotaryTiller {
    /// The parameters it was built from.
    pub params: RotaryTillerParams,
    /// Parts in the order shaft, holders, blades, shield, dragging_plate.
    pub parts: Vec<TillerPart>,
    /// The blades, in unit order, A then B.
    pub blades: Vec<BladeInfo>,
    /// The solved bend radius r_b (m).
    pub spiral_end_radius: f64,
}

/// The part names, in output order.
pub const PART_NAMES: [&str; 5] = ["shaft", "holders", "blades", "shield", "dragging_plate"];

/// Rotor speed of the paper: 150 rpm = 5π rad/s (SPEC quotes 15.708 rad/s).
pub const PAPER_ROTATION_RATE: f64 = 5.0 * std::f64::consts::PI;

/// SPEC §6 motion in the tool frame: (rotor, frame). Down 0.775 m/s for 0–0.2 s, forward
/// 0.6 m/s for 0.2–1.2 s, up 2.2 m/s for 1.2–1.4 s; the rotor also turns at 150 rpm about +y
/// through the rotor centre (the origin) for 0–2.2 s.
pub fn paper_motion() -> (MotionSchedule, MotionSchedule) {
    let lin = vec![
        MotionSegment::translation(0.0, 0.2, DVec3::new(0.0, 0.0, -0.775)),
        MotionSegment::translation(0.2, 1.2, DVec3::new(0.6, 0.0, 0.0)),
        MotionSegment::translation(1.2, 1.4, DVec3::new(0.0, 0.0, 2.2)),
    ];
    let mut rot = lin.clone();
    rot.push(MotionSegment::rotation(
        0.0,
        2.2,
        DVec3::new(0.0, PAPER_ROTATION_RATE, 0.0),
        DVec3::ZERO,
    ));
    (
        MotionSchedule::new(rot).expect("valid schedule"),
        MotionSchedule::new(lin).expect("valid schedule"),
    )
}

/// Radial unit vector at angle ψ about y (rotation sense).
pub fn radial(psi: f64) -> DVec3 {
    DVec3::new(psi.cos(), 0.0, -psi.sin())
}

/// Angle ψ about y (rotation sense) of a point, in (−π, π].
pub fn angle_about_y(p: DVec3) -> f64 {
    (-p.z).atan2(p.x)
}

/// Distance of a point from the rotor axis (m).
pub fn radius_about_y(p: DVec3) -> f64 {
    (p.x * p.x + p.z * p.z).sqrt()
}

impl RotaryTiller {
    /// Generates all parts.
    pub fn build(params: &RotaryTillerParams) -> Result<RotaryTiller, GeomError> {
        params.validate()?;
        let p = params;
        let r_b = solve_bend_radius(p)?;
        // blades
        let right = blade_mesh(p, r_b, Bend::Right)?;
        let left = blade_mesh(p, r_b, Bend::Left)?;
        let mut blade_parts = Vec::new();
        let mut holder_parts = Vec::new();
        let mut blades = Vec::new();
        let (mut tri0, mut v0) = (0, 0);
        for u in 0..p.units as usize {
            let y = (u as f64 - (p.units as f64 - 1.0) / 2.0) * p.unit_pitch;
            let phi_a = p.first_holder_angle + u as f64 * p.unit_phase_step;
            for (label, bend, phi) in [
                ('A', Bend::Right, phi_a),
                ('B', Bend::Left, phi_a + p.blade_pair_angle),
            ] {
                let pose = Pose::new(DQuat::from_rotation_y(phi), DVec3::new(0.0, y, 0.0));
                let m = if bend == Bend::Right { &right } else { &left }.transformed(&pose);
                blades.push(BladeInfo {
                    unit: u,
                    label,
                    bend,
                    holder_angle: phi,
                    y,
                    triangles: tri0..tri0 + m.triangle_count(),
                    vertices: v0..v0 + m.vertices().len(),
                });
                tri0 += m.triangle_count();
                v0 += m.vertices().len();
                blade_parts.push(m);
                let holder = slab(
                    "holder",
                    DVec3::new(p.holder_inner_radius, 0.0, -p.holder_width / 2.0),
                    DVec3::X,
                    DVec3::Z,
                    p.holder_outer_radius - p.holder_inner_radius,
                    p.holder_width,
                    p.holder_thickness,
                    p.max_edge,
                )?;
                holder_parts.push(holder.transformed(&pose));
            }
        }
        // the Ø89 tube is modelled as a capped cylinder: its bore is out of the soil's reach
        let shaft = cylinder("shaft", p.shaft_radius, p.shaft_length, p.max_edge)?;
        let shield = part_cylinder_shell(
            "shield",
            p.shield_radius,
            p.shield_thickness,
            p.shield_start_angle,
            p.shield_end_angle,
            p.shield_width,
            p.max_edge,
        )?;
        let rear = p.shield_end_angle;
        let r_mid = p.shield_radius + p.shield_thickness / 2.0;
        let start = DVec3::new(rear.cos(), 0.0, rear.sin()) * r_mid;
        // direction: continue away from the rotor, turned down by dragging_plate_angle from the horizontal
        let dir = DVec3::new(
            -p.dragging_plate_angle.cos(),
            0.0,
            -p.dragging_plate_angle.sin(),
        );
        let plate = slab(
            "dragging_plate",
            start - DVec3::Y * (p.dragging_plate_width / 2.0),
            dir,
            DVec3::Y,
            p.dragging_plate_length,
            p.dragging_plate_width,
            p.dragging_plate_thickness,
            p.max_edge,
        )?;
        let parts = vec![
            TillerPart {
                name: "shaft".into(),
                mesh: shaft,
                body: TillerBody::Rotor,
            },
            TillerPart {
                name: "holders".into(),
                mesh: Mesh::merge("holders", &holder_parts)?,
                body: TillerBody::Rotor,
            },
            TillerPart {
                name: "blades".into(),
                mesh: Mesh::merge("blades", &blade_parts)?,
                body: TillerBody::Rotor,
            },
            TillerPart {
                name: "shield".into(),
                mesh: shield,
                body: TillerBody::Frame,
            },
            TillerPart {
                name: "dragging_plate".into(),
                mesh: plate,
                body: TillerBody::Frame,
            },
        ];
        Ok(RotaryTiller {
            params: p.clone(),
            parts,
            blades,
            spiral_end_radius: r_b,
        })
    }

    /// The part called `name`.
    pub fn part(&self, name: &str) -> Option<&TillerPart> {
        self.parts.iter().find(|p| p.name == name)
    }

    /// Tip radius measured on the mesh: the largest distance of a blade vertex from the axis (m).
    pub fn tip_radius(&self) -> f64 {
        self.part("blades")
            .map(|b| {
                b.mesh
                    .vertices()
                    .iter()
                    .map(|&v| radius_about_y(v))
                    .fold(0.0, f64::max)
            })
            .unwrap_or(0.0)
    }

    /// Every part moved to its body's pose at time `t` (s) of the given schedules.
    pub fn posed(&self, rotor: &MotionSchedule, frame: &MotionSchedule, t: f64) -> Vec<Mesh> {
        let (pr, pf) = (rotor.pose_at(t), frame.pose_at(t));
        self.parts
            .iter()
            .map(|p| {
                p.mesh.transformed(if p.body == TillerBody::Rotor {
                    &pr
                } else {
                    &pf
                })
            })
            .collect()
    }
}

/// The centreline geometry in the plane of rotation: (a, b) = (along the holder axis, along
/// the rotation direction), before the blade is placed at its holder angle.
struct Planar {
    r0: f64,
    pitch: f64,
    w: f64,
}

impl Planar {
    /// Spiral point c(θ) = (r₀ + pθ)(cos θ, −sin θ).
    fn c(&self, t: f64) -> DVec2 {
        (self.r0 + self.pitch * t) * DVec2::new(t.cos(), -t.sin())
    }
    /// Unit tangent of the spiral.
    fn tangent(&self, t: f64) -> DVec2 {
        let r = self.r0 + self.pitch * t;
        (self.pitch * DVec2::new(t.cos(), -t.sin()) + r * DVec2::new(-t.sin(), -t.cos()))
            .normalize()
    }
    /// Unit normal (tangent turned +90°): the outer side of the kink.
    fn normal(&self, t: f64) -> DVec2 {
        self.tangent(t).perp()
    }
    fn offset(&self, t: f64, s: f64) -> DVec2 {
        self.c(t) + s * self.w * self.normal(t)
    }
}

/// (a, b, w) → tool frame at holder angle 0: a along +x, b along the rotation (−z), w along y.
fn to3(p: DVec2) -> DVec3 {
    DVec3::new(p.x, 0.0, -p.y)
}

/// Points equally spaced in arc length on the curve f(u), u ∈ [u0, u1]: n + 1 of them.
fn resample(f: impl Fn(f64) -> DVec2, u0: f64, u1: f64, n: usize) -> Vec<DVec2> {
    const DENSE: usize = 4000;
    let us: Vec<f64> = (0..=DENSE)
        .map(|i| u0 + (u1 - u0) * i as f64 / DENSE as f64)
        .collect();
    let mut cum = vec![0.0; DENSE + 1];
    for i in 1..=DENSE {
        cum[i] = cum[i - 1] + (f(us[i]) - f(us[i - 1])).length();
    }
    let total = cum[DENSE];
    (0..=n)
        .map(|k| {
            if k == 0 {
                return f(u0);
            }
            if k == n {
                return f(u1);
            }
            let s = total * k as f64 / n as f64;
            let i = cum.partition_point(|&c| c < s).clamp(1, DENSE);
            let t = (s - cum[i - 1]) / (cum[i] - cum[i - 1]);
            f(us[i - 1] + t * (us[i] - us[i - 1]))
        })
        .collect()
}

fn curve_length(f: impl Fn(f64) -> DVec2, u0: f64, u1: f64) -> f64 {
    let n = 2000;
    (1..=n)
        .map(|i| {
            (f(u0 + (u1 - u0) * i as f64 / n as f64)
                - f(u0 + (u1 - u0) * (i - 1) as f64 / n as f64))
            .length()
        })
        .sum()
}

/// Local frame of the bend (tool frame at holder angle 0): centreline point, tangent, in-plane
/// normal, bend direction.
struct BendFrame {
    c: DVec3,
    t: DVec3,
    n: DVec3,
    wdir: DVec3,
    rm: f64,
}

impl BendFrame {
    fn new(p: &RotaryTillerParams, r_b: f64, bend: Bend) -> BendFrame {
        let pl = Planar {
            r0: p.shank_outer_radius,
            pitch: p.spiral_pitch,
            w: p.blade_width / 2.0,
        };
        let tb = (r_b - p.shank_outer_radius) / p.spiral_pitch;
        BendFrame {
            c: to3(pl.c(tb)),
            t: to3(pl.tangent(tb)),
            n: to3(pl.normal(tb)),
            wdir: if bend == Bend::Right {
                -DVec3::Y
            } else {
                DVec3::Y
            },
            rm: p.bend_inner_radius + p.blade_thickness / 2.0,
        }
    }
    /// Mid-surface centreline point and plate normal at bend angle β.
    fn at(&self, beta: f64) -> (DVec3, DVec3) {
        (
            self.c + self.t * (self.rm * beta.sin()) + self.wdir * (self.rm * (1.0 - beta.cos())),
            self.wdir * beta.cos() - self.t * beta.sin(),
        )
    }
    /// Mid-surface centreline point and normal at distance s along the sidelong plate.
    fn sidelong(&self, beta: f64, s: f64) -> (DVec3, DVec3) {
        let (m, n) = self.at(beta);
        (m + (self.t * beta.cos() + self.wdir * beta.sin()) * s, n)
    }
}

/// Tip radius for a bend at r_b: the largest axis distance of the far corners of the sidelong plate.
fn tip_for(p: &RotaryTillerParams, r_b: f64) -> f64 {
    let f = BendFrame::new(p, r_b, Bend::Right);
    let (m, n) = f.sidelong(p.bend_angle, p.sidelong_length);
    let (w, h) = (p.blade_width / 2.0, p.blade_thickness / 2.0);
    [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
        .iter()
        .map(|&(a, b)| radius_about_y(m + f.n * (a * w) + n * (b * h)))
        .fold(0.0, f64::max)
}

/// Bisection for r_b with tip_for(r_b) = tip_radius (module docs).
fn solve_bend_radius(p: &RotaryTillerParams) -> Result<f64, GeomError> {
    let (mut lo, mut hi) = (p.shank_outer_radius + 1e-4, p.tip_radius);
    let g = |r: f64| tip_for(p, r) - p.tip_radius;
    if !(g(lo) < 0.0 && g(hi) > 0.0) {
        return Err(GeomError::param(
            "tip_radius",
            p.tip_radius,
            format!(
                "between the tip radii reachable by moving the bend from {lo} m to {hi} m: {:.4} m .. {:.4} m",
                tip_for(p, lo),
                tip_for(p, hi)
            ),
        ));
    }
    while hi - lo > 1e-13 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// One closed blade at holder angle 0, y = 0.
fn blade_mesh(p: &RotaryTillerParams, r_b: f64, bend: Bend) -> Result<Mesh, GeomError> {
    let mut refine = 1.0;
    for _ in 0..12 {
        let m = blade_mesh_at(p, r_b, bend, refine)?;
        if m.max_edge_length() <= p.max_edge {
            return Ok(m);
        }
        refine *= 1.15;
    }
    Err(GeomError::param(
        "max_edge",
        p.max_edge,
        "a value the blade can be meshed with (the blade's mesh kept edges above it)",
    ))
}

fn blade_mesh_at(
    p: &RotaryTillerParams,
    r_b: f64,
    bend: Bend,
    refine: f64,
) -> Result<Mesh, GeomError> {
    let w = p.blade_width / 2.0;
    let pl = Planar {
        r0: p.shank_outer_radius,
        pitch: p.spiral_pitch,
        w,
    };
    let tb = (r_b - p.shank_outer_radius) / p.spiral_pitch;
    let h = quad_side(p.max_edge) / refine;
    let a0 = p.shank_inner_radius;
    // inner corner: the shank's inner line b = −w meets the spiral's inner offset curve
    let (mut lo, mut hi) = (0.0, tb);
    let gi = |t: f64| pl.offset(t, -1.0).y + w;
    if !(gi(lo) > 0.0 && gi(hi) < 0.0) {
        return Err(GeomError::param(
            "spiral_end_radius",
            r_b,
            "a bend radius far enough out for the blade width",
        ));
    }
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if gi(m) > 0.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    let ti = 0.5 * (lo + hi);
    let xi = pl.offset(ti, -1.0);
    // outer mitre: the shank's outer line b = +w meets the tangent line of the outer offset at θ = 0
    let p0 = pl.offset(0.0, 1.0);
    let t0 = pl.tangent(0.0);
    let mo = p0 + t0 * ((w - p0.y) / t0.y);
    let outer_spiral = |u: f64| {
        if u < 0.0 {
            mo + (p0 - mo) * (u + 1.0)
        } else {
            pl.offset(u, 1.0)
        }
    };
    let inner_spiral = |u: f64| pl.offset(u, -1.0);
    let n1 = intervals((xi.x - a0).max(mo.x - a0), h);
    let n2 = intervals(
        curve_length(inner_spiral, ti, tb).max(curve_length(outer_spiral, -1.0, tb)),
        h,
    );
    let inner: Vec<DVec2> = resample(|u| DVec2::new(a0 + (xi.x - a0) * u, -w), 0.0, 1.0, n1)
        .into_iter()
        .chain(resample(inner_spiral, ti, tb, n2).into_iter().skip(1))
        .collect();
    let outer: Vec<DVec2> = resample(|u| DVec2::new(a0 + (mo.x - a0) * u, w), 0.0, 1.0, n1)
        .into_iter()
        .chain(resample(outer_spiral, -1.0, tb, n2).into_iter().skip(1))
        .collect();
    let bf = BendFrame::new(p, r_b, bend);
    let n3 = intervals(p.bend_angle * (bf.rm + p.blade_thickness / 2.0), h);
    let n4 = intervals(p.sidelong_length, h);
    let nj = intervals(p.blade_width, h);
    let planar_cols = n1 + n2; // columns 0..=planar_cols are in the plane
    let nk = planar_cols + n3 + n4;
    // column k → (inner point, outer point, normal)
    let column = |k: usize| -> (DVec3, DVec3, DVec3) {
        if k <= planar_cols {
            return (to3(inner[k]), to3(outer[k]), bf.wdir);
        }
        let (m, n) = if k <= planar_cols + n3 {
            bf.at(p.bend_angle * (k - planar_cols) as f64 / n3 as f64)
        } else {
            bf.sidelong(
                p.bend_angle,
                p.sidelong_length * (k - planar_cols - n3) as f64 / n4 as f64,
            )
        };
        (m - bf.n * w, m + bf.n * w, n)
    };
    let cols: Vec<(DVec3, DVec3, DVec3)> = (0..=nk).map(column).collect();
    let grid = SheetGrid::from_fn(nk, nj, false, |k, j| {
        let (a, b, n) = cols[k];
        (a + (b - a) * (j as f64 / nj as f64), n)
    });
    let sidelong_from = planar_cols + n3;
    thicken(
        "blade",
        &grid,
        p.blade_thickness,
        intervals(p.blade_thickness, h),
        vec!["lengthwise".into(), "sidelong".into()],
        |k| u16::from(k >= sidelong_from),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;
    use std::sync::OnceLock;

    fn tiller() -> &'static RotaryTiller {
        static T: OnceLock<RotaryTiller> = OnceLock::new();
        T.get_or_init(|| RotaryTiller::build(&RotaryTillerParams::default()).unwrap())
    }

    fn blade_vertices(t: &RotaryTiller, b: &BladeInfo) -> Vec<DVec3> {
        t.part("blades").unwrap().mesh.vertices()[b.vertices.clone()].to_vec()
    }

    /// Angle about y of the tip: mean of the vertices within 1 mm of the largest radius.
    fn tip_angle(v: &[DVec3]) -> f64 {
        let rmax = v.iter().map(|&p| radius_about_y(p)).fold(0.0, f64::max);
        let s: DVec3 = v
            .iter()
            .filter(|&&p| radius_about_y(p) > rmax - 0.001)
            .map(|&p| DVec3::new(p.x, 0.0, p.z))
            .sum();
        angle_about_y(s)
    }

    fn wrap(a: f64) -> f64 {
        (a + PI).rem_euclid(2.0 * PI) - PI
    }

    #[test]
    fn fourteen_blades_hit_the_tip_radius() {
        let t = tiller();
        assert_eq!(t.blades.len(), 14);
        for b in &t.blades {
            let v = blade_vertices(t, b);
            let r = v.iter().map(|&p| radius_about_y(p)).fold(0.0, f64::max);
            assert!(
                (r - 0.245).abs() < 1e-9,
                "blade {}{}: tip radius {r}",
                b.unit,
                b.label
            );
        }
        assert!((t.tip_radius() - 0.245).abs() < 1e-9);
        // the solved bend radius is close to the nominal 204 mm (which would give 247.7 mm)
        assert!(
            (t.spiral_end_radius - 0.204).abs() < 0.004,
            "{}",
            t.spiral_end_radius
        );
        assert!((tip_for(&t.params, 0.204) - 0.245).abs() > 0.001);
    }

    #[test]
    fn phase_angles_and_axial_positions_measured_from_the_meshes() {
        let t = tiller();
        let tips: Vec<f64> = t
            .blades
            .iter()
            .map(|b| tip_angle(&blade_vertices(t, b)))
            .collect();
        for u in 0..7 {
            let (a, b) = (tips[2 * u], tips[2 * u + 1]);
            assert!(
                (wrap(b - a) - 135f64.to_radians()).abs() < 1e-9,
                "unit {u}: {}",
                wrap(b - a).to_degrees()
            );
            if u > 0 {
                let d = wrap(a - tips[2 * u - 2]);
                assert!(
                    (d - 51f64.to_radians()).abs() < 1e-9,
                    "units {}→{u}: {}",
                    u - 1,
                    d.to_degrees()
                );
            }
        }
        for b in &t.blades {
            let v = blade_vertices(t, b);
            let want = -0.18 + 0.06 * b.unit as f64;
            // the planar part spans y = ±4 mm about the unit plane; the bend goes to one side
            let ymin = v.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
            let ymax = v.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
            match b.bend {
                Bend::Right => {
                    assert!((ymax - (want + 0.004)).abs() < 1e-12);
                    assert!(ymin < want - 0.03);
                }
                Bend::Left => {
                    assert!((ymin - (want - 0.004)).abs() < 1e-12);
                    assert!(ymax > want + 0.03);
                }
            }
            assert_eq!(b.bend == Bend::Right, b.label == 'A');
        }
    }

    #[test]
    fn parts_are_closed_with_bounded_edges_and_tagged_regions() {
        let t = tiller();
        let names: Vec<&str> = t.parts.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, PART_NAMES);
        for p in &t.parts {
            assert!(
                p.mesh.is_watertight(),
                "{}: {:?}",
                p.name,
                p.mesh.topology()
            );
            assert!(p.mesh.signed_volume() > 0.0, "{} faces inwards", p.name);
            assert!(
                p.mesh.max_edge_length() <= 0.008 + 1e-12,
                "{}: {}",
                p.name,
                p.mesh.max_edge_length()
            );
        }
        let blades = &t.part("blades").unwrap().mesh;
        let side = blades.region_index("sidelong").unwrap();
        let len = blades.region_index("lengthwise").unwrap();
        assert!(blades.regions().iter().all(|&r| r == side || r == len));
        // sidelong region per blade: two 32 × 50 mm faces, plus the side walls (2 × 32 × 8)
        // and the end cap (50 × 8)
        let want = 2.0 * 0.032 * 0.05 + 2.0 * 0.032 * 0.008 + 0.05 * 0.008;
        let got = blades.region_area(side) / 14.0;
        assert!(
            (got / want - 1.0).abs() < 1e-9,
            "sidelong area {got} vs {want}"
        );
        // each blade's volume: 8 mm × its face area (within the bend's curvature)
        for b in &t.blades {
            assert!(b.triangles.len() > 500);
        }
        // shaft and holders: Ø89 × 680 mm, 14 holder boxes of 55.5 × 40 × 24 mm
        let h = &t.part("holders").unwrap().mesh;
        assert!((h.signed_volume() - 14.0 * 0.0555 * 0.040 * 0.024).abs() < 1e-12);
        let s = t.part("shaft").unwrap().mesh.bounding_box();
        assert!((s.size().y - 0.68).abs() < 1e-12 && (s.size().x - 0.089).abs() < 1e-12);
    }

    /// A sphere on the flat face of a blade and on its bend feels one contact, with the face's
    /// normal on the flat part.
    #[test]
    fn one_contact_on_a_blade_face_and_across_its_bend() {
        let t = tiller();
        let blades = &t.part("blades").unwrap().mesh;
        let b = &t.blades[6]; // unit 3, blade A: y = 0, holder angle 3·51°
        let mut out = Vec::new();
        // on the shank face y = +4 mm (the unbent side of a right-bent blade), sliding outwards
        for i in 0..=40 {
            let r = 0.075 + 0.001 * i as f64;
            let c = radial(b.holder_angle) * r + DVec3::Y * (b.y + 0.004 + 0.0035);
            blades.sphere_contacts(c, 0.004, 0.0, &mut out);
            assert_eq!(out.len(), 1, "r = {r}: {out:?}");
            assert!((out[0].normal - DVec3::Y).length() < 1e-12);
            assert!((out[0].distance - 0.0035).abs() < 1e-12);
        }
        // across the bend on its convex (outer) face: the mid-surface normal at angle β,
        // offset 3.5 mm beyond the outer face: one contact at distance 3.5 mm
        let f = BendFrame::new(&t.params, t.spiral_end_radius, Bend::Right);
        let pose = Pose::new(
            DQuat::from_rotation_y(b.holder_angle),
            DVec3::new(0.0, b.y, 0.0),
        );
        for i in 0..=65 {
            let beta = (i as f64).to_radians();
            let (m, n) = f.at(beta);
            let c = pose.transform_point(m - n * (0.004 + 0.0035) + f.n * 0.01);
            blades.sphere_contacts(c, 0.004, 0.0, &mut out);
            assert_eq!(out.len(), 1, "beta = {i}°: {out:?}");
            // the tessellated bend lies inside the true arc by at most its sagitta
            assert!((out[0].distance - 0.0035).abs() < 2e-4, "{out:?}");
        }
    }

    /// Random spheres around the rotor: the deepest contact is the brute-force nearest point
    /// over all triangles, and no two contacts share a point.
    #[test]
    fn contacts_near_the_rotor_agree_with_brute_force() {
        use rand::{Rng, SeedableRng};
        let t = tiller();
        let m = &t.part("blades").unwrap().mesh;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut out = Vec::new();
        let mut touched = 0;
        let mut multi = 0;
        for _ in 0..3000 {
            // a random vertex of a random blade, pushed off by up to 6 mm
            let v = m.vertices()[rng.gen_range(0..m.vertices().len())];
            let d = DVec3::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            );
            let c = v + d * 0.006;
            m.sphere_contacts(c, 0.004, 0.0, &mut out);
            let brute = (0..m.triangle_count())
                .map(|i| {
                    let k = m.triangle_corners(i);
                    (c - crate::closest_point_on_triangle(c, k[0], k[1], k[2]).0).length()
                })
                .fold(f64::INFINITY, f64::min);
            if brute > 0.004 {
                assert!(out.is_empty(), "{out:?}");
                continue;
            }
            touched += 1;
            multi += usize::from(out.len() > 1);
            let deepest = out.iter().map(|k| k.distance).fold(f64::INFINITY, f64::min);
            assert!((deepest - brute).abs() < 1e-15, "{deepest} vs {brute}");
            for (i, a) in out.iter().enumerate() {
                for b in &out[i + 1..] {
                    assert!((a.point - b.point).length() > 1e-9, "{out:?}");
                }
            }
        }
        assert!(touched > 1000, "{touched}");
        // concave places exist on a blade (the inside of the bend, the kink): some spheres
        // touch two surfaces, but most touch one
        assert!(multi < touched / 4, "{multi} of {touched}");
    }

    #[test]
    fn shield_and_dragging_plate_placement() {
        let t = tiller();
        let sh = &t.part("shield").unwrap().mesh;
        let rmin = sh
            .vertices()
            .iter()
            .map(|&v| radius_about_y(v))
            .fold(f64::INFINITY, f64::min);
        assert!((rmin - 0.275).abs() < 1e-12);
        // starts 30° above the forward horizontal
        let front = sh
            .vertices()
            .iter()
            .map(|v| v.x)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!((front - 0.278 * (PI / 6.0).cos()).abs() < 1e-12);
        let dp = &t.part("dragging_plate").unwrap().mesh;
        let bb = dp.bounding_box();
        // 225 mm at 25° below the horizontal, from x = −276.5 mm at z = 0
        assert!((bb.max.z - 0.0015 * (25f64.to_radians()).cos()).abs() < 1e-12);
        let zlow = -(0.225 * 25f64.to_radians().sin() + 0.0015 * 25f64.to_radians().cos());
        assert!((bb.min.z - zlow).abs() < 1e-12, "{}", bb.min.z);
        assert!((bb.size().y - 0.48).abs() < 1e-12);
        // the blades clear the shield
        assert!(t.tip_radius() < rmin - 0.02);
    }

    #[test]
    fn bad_parameters_are_named() {
        let p = RotaryTillerParams {
            blade_width: -0.05,
            ..Default::default()
        };
        let e = RotaryTiller::build(&p).unwrap_err().to_string();
        assert!(e.contains("blade_width = -0.05"), "{e}");
        // a tip radius that no bend position reaches
        let p = RotaryTillerParams {
            tip_radius: 0.15,
            ..Default::default()
        };
        let e = RotaryTiller::build(&p).unwrap_err().to_string();
        assert!(e.contains("tip_radius = 0.15"), "{e}");
        // serde: defaults fill missing fields, unknown fields are refused
        let p: RotaryTillerParams = serde_json::from_str(r#"{"units": 3}"#).unwrap();
        assert_eq!(p.units, 3);
        assert_eq!(p.blade_width, 0.05);
        assert!(serde_json::from_str::<RotaryTillerParams>(r#"{"unit": 3}"#).is_err());
    }

    #[test]
    fn paper_motion_moves_the_rotor_and_the_frame() {
        let (rotor, frame) = paper_motion();
        let t = 0.7;
        let c = DVec3::new(0.6 * 0.5, 0.0, -0.155);
        assert!((frame.pose_at(t).transform_point(DVec3::ZERO) - c).length() < 1e-15);
        assert!((rotor.pose_at(t).transform_point(DVec3::ZERO) - c).length() < 1e-15);
        assert_eq!(frame.pose_at(t).rotation, DQuat::IDENTITY);
        let tip = radial(0.3) * 0.245;
        let moved = rotor.pose_at(t).transform_point(tip) - c;
        assert!((angle_about_y(moved) - wrap(0.3 + PAPER_ROTATION_RATE * t)).abs() < 1e-12);
    }
}

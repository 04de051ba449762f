//! Tools of a scenario → engine bodies (SPEC §4).
//!
//! The built-in rotary tiller becomes two bodies: the rotor (`shaft`, `holders`, `blades`),
//! which follows every segment of the motion, and the frame (`shield`, `dragging_plate`), which
//! follows the translations only (and any rotation whose `parts` name frame parts). An STL,
//! plate or box tool is one body with one part. Parts are reported by name; blade triangles
//! carry the regions `lengthwise` and `sidelong`.

use tilth_dem::bodies::{Body, BodyPart};
use tilth_dem::DVec3;
use tilth_geom::shapes::{cuboid, plate};
use tilth_geom::{
    read_stl, GeomError, MotionSchedule, MotionSegment, RotaryTiller, RotaryTillerParams,
    TillerBody, DEFAULT_WELD_TOLERANCE,
};

use crate::build::material_index;
use crate::scenario::{MotionSegmentSpec, Scenario, ToolShape, ToolSpec};

/// Parts the rotary tiller's rotations apply to when a segment names none.
pub const ROTOR_PARTS: [&str; 3] = ["shaft", "holders", "blades"];

/// Why a tool could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ToolError {
    #[error("tools[{index}] ({name}): {message}")]
    Invalid {
        index: usize,
        name: String,
        message: String,
    },
}

/// The bodies of all tools, and for reports the names of all parts (in body order) and the
/// thinnest half-thickness (m) for the tunnelling rule.
pub struct Tools {
    pub bodies: Vec<Body>,
    pub part_names: Vec<String>,
    pub region_names: Vec<String>,
    pub min_half_thickness: f64,
}

fn segment(s: &MotionSegmentSpec, rotate: bool) -> MotionSegment {
    let axis = DVec3::from_array(s.axis).normalize();
    MotionSegment {
        start: s.start,
        end: s.end,
        velocity: DVec3::from_array(s.velocity),
        angular_velocity: if rotate {
            axis * s.angular_velocity
        } else {
            DVec3::ZERO
        },
        axis_point: DVec3::from_array(s.axis_point),
    }
}

/// The schedule for a body whose parts are `parts`: every translation, and the rotations
/// whose `parts` include one of them (`default_rotating` when a segment names no parts).
fn schedule(
    tool: &ToolSpec,
    parts: &[&str],
    default_rotating: bool,
) -> Result<MotionSchedule, GeomError> {
    let segs = tool
        .motion
        .iter()
        .map(|s| {
            let rotate = match &s.parts {
                Some(names) => names.iter().any(|n| parts.contains(&n.as_str())),
                None => default_rotating,
            };
            segment(s, rotate)
        })
        .collect();
    MotionSchedule::new(segs)
}

/// Build every tool of the scenario.
pub fn build(s: &Scenario) -> Result<Tools, ToolError> {
    let mut out = Tools {
        bodies: Vec::new(),
        part_names: Vec::new(),
        region_names: Vec::new(),
        min_half_thickness: f64::INFINITY,
    };
    for (index, tool) in s.tools.iter().enumerate() {
        let err = |message: String| ToolError::Invalid {
            index,
            name: tool.name.clone(),
            message,
        };
        let material = material_index(s, &tool.material) as u16;
        let placement = DVec3::from_array(tool.position);
        for seg in &tool.motion {
            if let Some(parts) = &seg.parts {
                let known: Vec<&str> = match &tool.shape {
                    ToolShape::RotaryTiller { .. } => tilth_geom::PART_NAMES.to_vec(),
                    _ => vec![tool.name.as_str()],
                };
                if let Some(bad) = parts.iter().find(|p| !known.contains(&p.as_str())) {
                    return Err(err(format!(
                        "motion parts: {bad:?} is not one of {known:?}"
                    )));
                }
            }
        }
        match &tool.shape {
            ToolShape::RotaryTiller { params } => {
                let p: RotaryTillerParams = toml::Value::Table(params.clone())
                    .try_into()
                    .map_err(|e| err(format!("params: {e}")))?;
                let tiller = RotaryTiller::build(&p).map_err(|e| err(e.to_string()))?;
                out.min_half_thickness = out.min_half_thickness.min(p.min_half_thickness());
                for (which, body_name) in
                    [(TillerBody::Rotor, "rotor"), (TillerBody::Frame, "frame")]
                {
                    let parts: Vec<&tilth_geom::TillerPart> =
                        tiller.parts.iter().filter(|t| t.body == which).collect();
                    let names: Vec<&str> = parts.iter().map(|t| t.name.as_str()).collect();
                    let sched = schedule(tool, &names, which == TillerBody::Rotor)
                        .map_err(|e| err(e.to_string()))?;
                    for t in &parts {
                        for r in t.mesh.region_names() {
                            if r != "surface" && !out.region_names.contains(r) {
                                out.region_names.push(r.clone());
                            }
                        }
                    }
                    out.part_names.extend(names.iter().map(|n| n.to_string()));
                    let body_parts = parts
                        .iter()
                        .map(|t| BodyPart::new(t.name.clone(), t.mesh.clone(), material))
                        .collect();
                    out.bodies.push(Body::new(
                        format!("{}.{body_name}", tool.name),
                        body_parts,
                        sched,
                        placement,
                    ));
                }
            }
            shape => {
                let mesh = match shape {
                    ToolShape::Stl { file, scale } => {
                        let m = read_stl(file, DEFAULT_WELD_TOLERANCE)
                            .map_err(|e| err(e.to_string()))?;
                        let scaled: Vec<DVec3> = m.vertices().iter().map(|v| *v * *scale).collect();
                        tilth_geom::Mesh::new(tool.name.clone(), scaled, m.triangles().to_vec())
                            .map_err(|e| err(e.to_string()))?
                    }
                    ToolShape::Plate { length, width } => plate(
                        &tool.name,
                        DVec3::new(-0.5 * length, -0.5 * width, 0.0),
                        DVec3::X,
                        DVec3::Y,
                        *length,
                        *width,
                        0.008f64.min(0.25 * length.min(*width)),
                    )
                    .map_err(|e| err(e.to_string()))?,
                    // Triangles of at most 8 mm, and at least 4 across a face's shorter side:
                    // the middle of the three sizes (the thickness of a thin box plays no part —
                    // contacts are exact per triangle — and a fine mesh there would only multiply
                    // the triangles every contact query visits).
                    ToolShape::Box { size } => cuboid(
                        &tool.name,
                        DVec3::ZERO,
                        0.5 * DVec3::from_array(*size),
                        0.008f64.min(0.25 * middle(*size)),
                    )
                    .map_err(|e| err(e.to_string()))?,
                    ToolShape::RotaryTiller { .. } => unreachable!(),
                };
                let sched =
                    schedule(tool, &[tool.name.as_str()], true).map_err(|e| err(e.to_string()))?;
                out.part_names.push(tool.name.clone());
                out.bodies.push(Body::new(
                    tool.name.clone(),
                    vec![BodyPart::new(tool.name.clone(), mesh, material)],
                    sched,
                    placement,
                ));
            }
        }
    }
    Ok(out)
}

/// The middle of three values.
fn middle(v: [f64; 3]) -> f64 {
    let mut v = v;
    v.sort_by(f64::total_cmp);
    v[1]
}

/// The box (lo, hi) (m) the body's vertices span in the world at time `t` (s): exact for the
/// posed mesh, not the box of a rotated box.
pub fn extent_at(body: &Body, t: f64) -> (DVec3, DVec3) {
    let pose = body.pose_at(t);
    body.parts
        .iter()
        .flat_map(|p| p.mesh.vertices())
        .map(|v| pose.transform_point(*v))
        .fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), w| (lo.min(w), hi.max(w)),
        )
}

/// When the last of the tools' motions ends (s): the tools are at rest from then on (0 for a
/// scenario whose tools never move).
pub fn motion_end_s(s: &Scenario) -> f64 {
    s.tools
        .iter()
        .flat_map(|t| t.motion.iter().map(|m| m.end))
        .fold(0.0, f64::max)
}

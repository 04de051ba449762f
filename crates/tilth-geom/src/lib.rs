//! tilth-geom — pure geometry for tilth (SPEC §4): triangle meshes with region tags, STL
//! input/output, closest point on a triangle (Ericson §5.1.5), sphere–mesh contacts reduced to
//! one contact per smooth surface, a BVH, rigid motion schedules, mesh generators (plate, box,
//! tube, cylinder, part-cylinder shell) and the parametric rotary tiller.
//!
//! It knows nothing of particle dynamics or contact laws. Lengths in m, angles in rad, times
//! in s.
//!
//! How an engine uses it: build each tool's meshes once in the tool's body frame (a rigid tool
//! is never re-binned: the BVH lives in the body frame); each step, take the body's
//! [`Pose`] from its [`MotionSchedule`], move a particle centre into the body frame with
//! [`Pose::inverse_transform_point`], call [`Mesh::sphere_contacts`] (one contact per touched
//! smooth surface, with a patch key for tangential history), and bring the contacts back with
//! [`MeshContact::transformed`]; the contact point's velocity is
//! [`MotionSchedule::point_velocity`]. [`check_tunnelling`] states the time-step / skin rule for
//! thin parts.

pub mod bvh;
pub mod closest;
pub mod contact;
pub mod error;
pub mod mesh;
pub mod motion;
pub mod shapes;
pub mod stl;
pub mod tiller;
pub mod tunnelling;

pub use bvh::{Aabb, Bvh};
pub use closest::{closest_point_on_triangle, Feature};
pub use contact::MeshContact;
pub use error::GeomError;
pub use mesh::{EdgeKind, Mesh, Topology, DEFAULT_SMOOTH_ANGLE, NO_NEIGHBOUR};
pub use motion::{MotionSchedule, MotionSegment, Pose, VelocityField};
pub use stl::{read_stl, write_stl, DEFAULT_WELD_TOLERANCE};
pub use tiller::{
    paper_motion, Bend, BladeInfo, RotaryTiller, RotaryTillerParams, TillerBody, TillerPart,
    PART_NAMES,
};
pub use tunnelling::{check_tunnelling, TunnellingReport};

pub use glam::{DQuat, DVec3};

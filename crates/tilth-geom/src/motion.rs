//! Rigid motion: a [`Pose`] and a prescribed [`MotionSchedule`] of superposed segments.
//!
//! A body's frame is its pose at t = 0 (the "initial frame"). Each [`MotionSegment`] is
//! active on [start, end) with a linear velocity V (m/s) and an angular velocity ω (rad/s)
//! about an axis through a point c given in the initial frame. As in LIGGGHTS'
//! stacked `fix move/mesh`, the axis point travels with the accumulated translation
//! T(t) = ∫ ΣV dt, and the axis direction is fixed in the world. The velocity field is
//!
//! v(x, t) = ΣV + Σ ω_i × (x − c_i − T(t)) = V − C + Ω × (x − T(t)),
//!
//! with Ω = Σω_i and C = Σ ω_i × c_i, constant between two segment boundaries. The pose is
//! integrated exactly, interval by interval: with y = x − T, ẏ = Ω × y − C, whose solution is
//! y(τ) = y* + exp(Ωτ)(y(0) − y*) − C∥ τ, where C∥ is the part of C along Ω and
//! Ω × y* = C − C∥ (so y* = −Ω × C / |Ω|²). No time stepping: the pose at any t is closed form.

use glam::{DQuat, DVec3};

use crate::error::{finite, GeomError};

/// A rigid transformation x = R X + t (rotation as a unit quaternion, translation in m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Rotation (unit quaternion).
    pub rotation: DQuat,
    /// Translation (m).
    pub translation: DVec3,
}

impl Default for Pose {
    fn default() -> Self {
        Pose::IDENTITY
    }
}

impl Pose {
    /// The identity.
    pub const IDENTITY: Pose = Pose {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// A pose from its parts.
    pub fn new(rotation: DQuat, translation: DVec3) -> Pose {
        Pose {
            rotation,
            translation,
        }
    }

    /// A pure translation (m).
    pub fn from_translation(t: DVec3) -> Pose {
        Pose {
            rotation: DQuat::IDENTITY,
            translation: t,
        }
    }

    /// Body point → world point.
    #[inline]
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    /// Body vector → world vector (rotation only).
    #[inline]
    pub fn transform_vector(&self, v: DVec3) -> DVec3 {
        self.rotation * v
    }

    /// World point → body point.
    #[inline]
    pub fn inverse_transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation.inverse() * (p - self.translation)
    }

    /// World vector → body vector.
    #[inline]
    pub fn inverse_transform_vector(&self, v: DVec3) -> DVec3 {
        self.rotation.inverse() * v
    }

    /// `self ∘ other`: first `other`, then `self`.
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            rotation: (self.rotation * other.rotation).normalize(),
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// The inverse transformation.
    pub fn inverse(&self) -> Pose {
        let r = self.rotation.inverse();
        Pose {
            rotation: r,
            translation: -(r * self.translation),
        }
    }
}

/// One segment of prescribed motion, active for `start <= t < end` (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionSegment {
    /// Start time (s), ≥ 0.
    pub start: f64,
    /// End time (s), > start.
    pub end: f64,
    /// Linear velocity (m/s), world frame.
    pub velocity: DVec3,
    /// Angular velocity (rad/s): direction = axis (world frame, right-hand rule), length = rate.
    pub angular_velocity: DVec3,
    /// A point on the rotation axis, in the body's initial frame (m); it moves with the
    /// accumulated translation of the schedule.
    pub axis_point: DVec3,
}

impl MotionSegment {
    /// A pure translation on [start, end).
    pub fn translation(start: f64, end: f64, velocity: DVec3) -> Self {
        MotionSegment {
            start,
            end,
            velocity,
            angular_velocity: DVec3::ZERO,
            axis_point: DVec3::ZERO,
        }
    }

    /// A pure rotation on [start, end) with angular velocity `omega` about the axis through `axis_point`.
    pub fn rotation(start: f64, end: f64, omega: DVec3, axis_point: DVec3) -> Self {
        MotionSegment {
            start,
            end,
            velocity: DVec3::ZERO,
            angular_velocity: omega,
            axis_point,
        }
    }
}

/// Sum of the segments active on one elementary interval.
#[derive(Clone, Copy, Debug, Default)]
struct Rates {
    v: DVec3,
    omega: DVec3,
    /// C = Σ ω_i × c_i (m/s).
    c: DVec3,
}

/// The velocity field of a rigid body at one instant (module docs):
/// v(x) = (V − C) + Ω × (x − T) (m/s) for the world point x (m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VelocityField {
    /// V − C: summed linear velocities less Σ ω_i × c_i (m/s).
    pub linear: DVec3,
    /// Ω, the summed angular velocity (rad/s).
    pub omega: DVec3,
    /// T, the travel of the rotation centres so far (m).
    pub travel: DVec3,
}

impl VelocityField {
    /// Velocity (m/s) of the body point at world position `x` (m).
    #[inline]
    pub fn at(&self, x: DVec3) -> DVec3 {
        self.linear + self.omega.cross(x - self.travel)
    }
}

/// A superposition of [`MotionSegment`]s. Pose(0) is the identity.
#[derive(Clone, Debug, Default)]
pub struct MotionSchedule {
    segments: Vec<MotionSegment>,
    /// Sorted, distinct segment boundaries, starting with 0.
    breaks: Vec<f64>,
}

/// Pose and accumulated translation at a time.
#[derive(Clone, Copy, Debug)]
struct State {
    pose: Pose,
    /// T(t) = ∫ ΣV dt (m): where the axis points have travelled.
    travel: DVec3,
}

impl MotionSchedule {
    /// A schedule from segments. Errors name the segment, the field and the allowed range.
    pub fn new(segments: Vec<MotionSegment>) -> Result<MotionSchedule, GeomError> {
        for (i, s) in segments.iter().enumerate() {
            let f = |name: &str| format!("motion.segments[{i}].{name}");
            finite(&f("start"), s.start)?;
            finite(&f("end"), s.end)?;
            if s.start < 0.0 {
                return Err(GeomError::param(f("start"), s.start, "≥ 0 s"));
            }
            if s.end <= s.start {
                return Err(GeomError::param(
                    f("end"),
                    s.end,
                    format!("> start = {} s", s.start),
                ));
            }
            for (name, v) in [
                ("velocity", s.velocity),
                ("angular_velocity", s.angular_velocity),
                ("axis_point", s.axis_point),
            ] {
                if !v.is_finite() {
                    return Err(GeomError::param(
                        f(name),
                        format!("{v:?}"),
                        "finite components",
                    ));
                }
            }
        }
        let mut breaks: Vec<f64> = std::iter::once(0.0)
            .chain(segments.iter().flat_map(|s| [s.start, s.end]))
            .collect();
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        Ok(MotionSchedule { segments, breaks })
    }

    /// A body that never moves.
    pub fn stationary() -> MotionSchedule {
        MotionSchedule {
            segments: Vec::new(),
            breaks: vec![0.0],
        }
    }

    /// The segments.
    pub fn segments(&self) -> &[MotionSegment] {
        &self.segments
    }

    /// Time after which nothing moves (s).
    pub fn end_time(&self) -> f64 {
        *self.breaks.last().unwrap_or(&0.0)
    }

    /// Rates on the elementary interval starting at `t0` (segments cover whole intervals).
    fn rates(&self, t0: f64) -> Rates {
        let mut r = Rates::default();
        for s in &self.segments {
            if s.start <= t0 && t0 < s.end {
                r.v += s.velocity;
                r.omega += s.angular_velocity;
                r.c += s.angular_velocity.cross(s.axis_point);
            }
        }
        r
    }

    fn state_at(&self, t: f64) -> State {
        let mut st = State {
            pose: Pose::IDENTITY,
            travel: DVec3::ZERO,
        };
        for w in self.breaks.windows(2) {
            let (t0, t1) = (w[0], w[1]);
            if t <= t0 {
                break;
            }
            let tau = t.min(t1) - t0;
            let r = self.rates(t0);
            st = advance(st, r, tau);
        }
        st
    }

    /// Pose at time `t` (s): body (initial-frame) point → world point. Exact (closed form).
    pub fn pose_at(&self, t: f64) -> Pose {
        self.state_at(t).pose
    }

    /// Sum of the active linear velocities at `t` (m/s): the velocity of the rotation centres.
    pub fn linear_velocity(&self, t: f64) -> DVec3 {
        self.active_rates(t).v
    }

    /// Sum of the active angular velocities at `t` (rad/s).
    pub fn angular_velocity(&self, t: f64) -> DVec3 {
        self.active_rates(t).omega
    }

    /// Velocity of the body point that is at world position `x` at time `t` (m/s):
    /// v = V − C + Ω × (x − T(t)) (module docs). Segments are right-continuous at their ends.
    pub fn point_velocity(&self, t: f64, x: DVec3) -> DVec3 {
        self.velocity_field(t).at(x)
    }

    /// The rigid velocity field at time `t`, for evaluating many points of one instant
    /// without going through the schedule for each.
    pub fn velocity_field(&self, t: f64) -> VelocityField {
        let r = self.active_rates(t);
        VelocityField {
            linear: r.v - r.c,
            omega: r.omega,
            travel: self.state_at(t).travel,
        }
    }

    /// Upper bound of the speed of any body point within `radius` (m) of every active rotation
    /// axis, over all time: max over intervals of |ΣV| + Σ|ω_i|·radius (m/s). The tool speed
    /// for [`crate::check_tunnelling`] (radius = the tool's largest distance from its axis).
    pub fn max_point_speed(&self, radius: f64) -> f64 {
        self.breaks
            .iter()
            .map(|&t0| {
                let (mut v, mut w) = (DVec3::ZERO, 0.0);
                for s in self.segments.iter().filter(|s| s.start <= t0 && t0 < s.end) {
                    v += s.velocity;
                    w += s.angular_velocity.length();
                }
                v.length() + w * radius
            })
            .fold(0.0, f64::max)
    }

    fn active_rates(&self, t: f64) -> Rates {
        let mut r = Rates::default();
        for s in &self.segments {
            if s.start <= t && t < s.end {
                r.v += s.velocity;
                r.omega += s.angular_velocity;
                r.c += s.angular_velocity.cross(s.axis_point);
            }
        }
        r
    }
}

/// Exact advance of the state over `tau` seconds at constant rates (module docs).
fn advance(st: State, r: Rates, tau: f64) -> State {
    let w2 = r.omega.length_squared();
    let (rot, y_star, c_par) = if w2 > 0.0 {
        let wl = w2.sqrt();
        let axis = r.omega / wl;
        let c_par = axis * axis.dot(r.c);
        (
            DQuat::from_axis_angle(axis, wl * tau),
            -r.omega.cross(r.c) / w2,
            c_par,
        )
    } else {
        (DQuat::IDENTITY, DVec3::ZERO, r.c)
    };
    // x_new = T0 + V τ − C∥ τ + y* + R_Δ (x_old − T0 − y*)
    let base = st.travel + r.v * tau - c_par * tau + y_star;
    let pose = Pose {
        rotation: (rot * st.pose.rotation).normalize(),
        translation: base + rot * (st.pose.translation - st.travel - y_star),
    };
    State {
        pose,
        travel: st.travel + r.v * tau,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SPEC §6 schedule with the brief's 15.708 rad/s.
    fn paper(omega: f64) -> MotionSchedule {
        MotionSchedule::new(vec![
            MotionSegment::translation(0.0, 0.2, DVec3::new(0.0, 0.0, -0.775)),
            MotionSegment::translation(0.2, 1.2, DVec3::new(0.6, 0.0, 0.0)),
            MotionSegment::translation(1.2, 1.4, DVec3::new(0.0, 0.0, 2.2)),
            MotionSegment::rotation(0.0, 2.2, DVec3::new(0.0, omega, 0.0), DVec3::ZERO),
        ])
        .unwrap()
    }

    /// Centre path of SPEC §6, written out by hand.
    fn centre(t: f64) -> (f64, f64) {
        let x = 0.6 * (t.clamp(0.2, 1.2) - 0.2);
        let z = -0.775 * t.min(0.2) + 2.2 * (t.clamp(1.2, 1.4) - 1.2);
        (x, z)
    }

    #[test]
    fn blade_tip_follows_the_analytic_trochoid() {
        let omega = 15.708;
        let s = paper(omega);
        // a blade tip at 245 mm, phase 40° about +y, y = 0.1 m
        let (r, phi, y) = (0.245_f64, 40f64.to_radians(), 0.1);
        let tip = DVec3::new(r * phi.cos(), y, -r * phi.sin());
        let mut max_err: f64 = 0.0;
        let mut max_verr: f64 = 0.0;
        for i in 0..=3500 {
            let t = i as f64 * 1e-3 + 0.37e-4;
            let (cx, cz) = centre(t);
            let a = phi + omega * t.min(2.2); // rotation about +y: angle grows in the rotation sense
            let want = DVec3::new(cx + r * a.cos(), y, cz - r * a.sin());
            let got = s.pose_at(t).transform_point(tip);
            max_err = max_err.max((got - want).length());
            // velocity: derivative of the trochoid
            let (vx, vz) = match t {
                t if t < 0.2 => (0.0, -0.775),
                t if t < 1.2 => (0.6, 0.0),
                t if t < 1.4 => (0.0, 2.2),
                _ => (0.0, 0.0),
            };
            let w = if t < 2.2 { omega } else { 0.0 };
            let vwant = DVec3::new(vx - r * w * a.sin(), 0.0, vz - r * w * a.cos());
            max_verr = max_verr.max((s.point_velocity(t, got) - vwant).length());
        }
        assert!(max_err < 1e-13, "position error {max_err:e} m");
        assert!(max_verr < 1e-12, "velocity error {max_verr:e} m/s");
        // the fastest tip speed is during the 2.2 m/s lift: 2.2 + ω r bounds every sample
        let bound = s.max_point_speed(r);
        assert!((bound - (2.2 + omega * r)).abs() < 1e-12);
        let fastest = (0..=3500)
            .map(|i| {
                s.point_velocity(
                    i as f64 * 1e-3,
                    s.pose_at(i as f64 * 1e-3).transform_point(tip),
                )
                .length()
            })
            .fold(0.0, f64::max);
        assert!(
            fastest <= bound + 1e-12 && fastest > 0.9 * bound,
            "{fastest} vs {bound}"
        );
        // at the end the centre is back at (0.6, 0, 0) - 0.15 + 0.44 ... : x = 0.6 m, z = 0.29 m
        let end = s.pose_at(3.5).transform_point(DVec3::ZERO);
        assert!((end - DVec3::new(0.6, 0.0, -0.155 + 0.44)).length() < 1e-14);
    }

    /// RK4 integration of the velocity field agrees with the closed-form pose, also for
    /// superposed non-parallel rotations with different axis points (screw motion).
    #[test]
    fn closed_form_matches_ode_integration_for_superposed_rotations() {
        let s = MotionSchedule::new(vec![
            MotionSegment::rotation(
                0.0,
                1.0,
                DVec3::new(0.0, 2.0, 0.0),
                DVec3::new(0.1, 0.0, 0.0),
            ),
            MotionSegment::rotation(
                0.3,
                0.8,
                DVec3::new(1.0, 0.0, 0.5),
                DVec3::new(0.0, 0.2, -0.1),
            ),
            MotionSegment::translation(0.5, 1.5, DVec3::new(0.3, -0.2, 0.1)),
        ])
        .unwrap();
        let x0 = DVec3::new(0.2, -0.1, 0.3);
        let mut x = x0;
        // RK4 inside each interval between segment boundaries (the field jumps there); stage
        // times are kept inside [a, b) so each stage sees that interval's rates
        let cuts = [0.0, 0.3, 0.5, 0.8, 1.0, 1.5];
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let n = 4000;
            let h = (b - a) / n as f64;
            let v = |t: f64, x: DVec3| s.point_velocity(t.min(b - 1e-12), x);
            for i in 0..n {
                let t = a + i as f64 * h;
                let k1 = v(t, x);
                let k2 = v(t + h / 2.0, x + k1 * (h / 2.0));
                let k3 = v(t + h / 2.0, x + k2 * (h / 2.0));
                let k4 = v(t + h, x + k3 * h);
                x += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0);
            }
        }
        let want = s.pose_at(1.5).transform_point(x0);
        assert!((x - want).length() < 1e-10, "{:e}", (x - want).length());
    }

    #[test]
    fn pose_algebra_and_validation() {
        let p = Pose::new(
            DQuat::from_rotation_z(0.3) * DQuat::from_rotation_x(1.1),
            DVec3::new(1.0, 2.0, 3.0),
        );
        let x = DVec3::new(0.3, -0.7, 0.2);
        assert!((p.inverse_transform_point(p.transform_point(x)) - x).length() < 1e-15);
        assert!((p.compose(&p.inverse()).transform_point(x) - x).length() < 1e-14);
        let e =
            MotionSchedule::new(vec![MotionSegment::translation(1.0, 0.5, DVec3::X)]).unwrap_err();
        assert!(e.to_string().contains("motion.segments[0].end"), "{e}");
        // pure translation: exact
        let s = MotionSchedule::new(vec![MotionSegment::translation(
            0.0,
            2.0,
            DVec3::new(0.5, 0.0, 0.0),
        )])
        .unwrap();
        assert_eq!(s.pose_at(1.0).translation, DVec3::new(0.5, 0.0, 0.0));
        assert_eq!(s.pose_at(5.0).translation, DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(s.linear_velocity(2.0), DVec3::ZERO);
    }
}

//! A tiny two-body integrator for single-contact tests: velocity Verlet (kick-drift-kick, the
//! engine's scheme, SPEC §3) for translation and rotation, spheres with I = 2/5 m R², and an
//! analytic floor z = 0.
#![allow(dead_code)]

use glam::DVec3;
use tilth_contact::{
    ContactForces, ContactGeometry, ContactHistory, Interaction, Material, NormalModel, PairLaw,
    RollingModel,
};

pub const SOIL: Material = Material::SOIL;
pub const STEEL: Material = Material::STEEL;
/// Particle radius of the paper (m).
pub const R: f64 = 0.004;

/// Hertz-Mindlin interaction with restitution e, friction μs, rolling friction μr (CDT).
pub fn hertz(e: f64, mu_s: f64, mu_r: f64) -> Interaction {
    Interaction {
        restitution: e,
        static_friction: mu_s,
        rolling_friction: mu_r,
        normal: NormalModel::Hertz,
        cohesion: None,
        rolling: RollingModel::Cdt,
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    pub x: DVec3,
    pub v: DVec3,
    pub w: DVec3,
    pub r: f64,
    pub m: f64,
    pub inertia: f64,
}

impl Sphere {
    pub fn new(mat: &Material, r: f64, x: DVec3, v: DVec3) -> Self {
        let m = mat.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        Sphere {
            x,
            v,
            w: DVec3::ZERO,
            r,
            m,
            inertia: 0.4 * m * r * r,
        }
    }
}

/// Hertz contact time t = 2.87 (m*²/(R* E*² v))^{1/5} (Johnson 1985 §11.4, the constant
/// 2.94·(15/16)^{2/5} = 2.868 rounded as usually printed).
pub fn hertz_contact_time(m_star: f64, r_star: f64, e_star: f64, v: f64) -> f64 {
    2.87 * (m_star * m_star / (r_star * e_star * e_star * v)).powf(0.2)
}

/// Contact geometry of sphere a (i) against sphere b (j); contact point at mid-overlap.
pub fn geometry_pp(a: &Sphere, b: &Sphere, dt: f64) -> ContactGeometry {
    let d = a.x - b.x;
    let dist = d.length();
    let n = d / dist;
    let delta = a.r + b.r - dist;
    let arm_i = a.r - 0.5 * delta;
    let arm_j = b.r - 0.5 * delta;
    let vc_a = a.v + a.w.cross(-arm_i * n);
    let vc_b = b.v + b.w.cross(arm_j * n);
    ContactGeometry {
        delta,
        normal: n,
        r_star: a.r * b.r / (a.r + b.r),
        m_star: a.m * b.m / (a.m + b.m),
        rel_vel: vc_a - vc_b,
        arm_i,
        arm_j,
        omega_i: a.w,
        omega_j: b.w,
        inertia_i: a.inertia,
        inertia_j: b.inertia,
        dt,
    }
}

/// Contact geometry of sphere a against the static floor z = 0 (normal +z).
pub fn geometry_floor(a: &Sphere, dt: f64) -> ContactGeometry {
    let n = DVec3::Z;
    let delta = a.r - a.x.z;
    let arm = a.x.z;
    ContactGeometry {
        delta,
        normal: n,
        r_star: a.r,
        m_star: a.m,
        rel_vel: a.v + a.w.cross(-arm * n),
        arm_i: arm,
        arm_j: 0.0,
        omega_i: a.w,
        omega_j: DVec3::ZERO,
        inertia_i: a.inertia,
        inertia_j: f64::INFINITY,
        dt,
    }
}

/// Forces and torques on one sphere.
#[derive(Clone, Copy, Debug, Default)]
pub struct Load {
    pub f: DVec3,
    pub t: DVec3,
}

fn kick(s: &mut Sphere, l: &Load, h: f64) {
    s.v += l.f / s.m * h;
    s.w += l.t / s.inertia * h;
}

/// Load on i and j from one contact result.
pub fn loads(c: &ContactForces) -> (Load, Load) {
    (
        Load {
            f: c.force,
            t: c.torque_i + c.rolling_i,
        },
        Load {
            f: -c.force,
            t: c.torque_j + c.rolling_j,
        },
    )
}

/// Which velocity the contact law sees in a kick-drift-kick step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Velocity {
    /// The half-step velocity v(t+½dt) (plain KDK, what most DEM engines pass): the damping
    /// force then lags by half a step, a first-order error in the restitution.
    HalfStep,
    /// The predicted full-step velocity v(t+½dt) + ½ a(t) dt: second order.
    Predicted,
}

/// Two spheres a (i) and b (j) with one contact: state and history.
pub struct Pair {
    pub a: Sphere,
    pub b: Sphere,
    pub hist: ContactHistory,
    pub last: Option<ContactForces>,
    pub velocity: Velocity,
    la: Load,
    lb: Load,
}

impl Pair {
    pub fn new(law: &PairLaw, a: Sphere, b: Sphere, dt: f64) -> Self {
        let mut p = Pair {
            a,
            b,
            hist: ContactHistory::default(),
            last: None,
            velocity: Velocity::Predicted,
            la: Load::default(),
            lb: Load::default(),
        };
        p.forces(law, dt);
        p
    }

    fn forces(&mut self, law: &PairLaw, dt: f64) {
        let (mut a, mut b) = (self.a, self.b);
        if self.velocity == Velocity::Predicted {
            kick(&mut a, &self.la, 0.5 * dt);
            kick(&mut b, &self.lb, 0.5 * dt);
        }
        let g = geometry_pp(&a, &b, dt);
        self.last = law.compute(&g, &mut self.hist);
        (self.la, self.lb) = self.last.as_ref().map(loads).unwrap_or_default();
    }

    /// One kick-drift-kick step; forces use the half-step velocities.
    pub fn step(&mut self, law: &PairLaw, dt: f64) {
        kick(&mut self.a, &self.la, 0.5 * dt);
        kick(&mut self.b, &self.lb, 0.5 * dt);
        self.a.x += self.a.v * dt;
        self.b.x += self.b.v * dt;
        self.forces(law, dt);
        kick(&mut self.a, &self.la, 0.5 * dt);
        kick(&mut self.b, &self.lb, 0.5 * dt);
    }

    pub fn delta(&self) -> f64 {
        self.a.r + self.b.r - (self.a.x - self.b.x).length()
    }
}

/// One sphere on the floor z = 0 with gravity g (m/s², along −z).
pub struct OnFloor {
    pub s: Sphere,
    pub hist: ContactHistory,
    pub last: Option<ContactForces>,
    pub gravity: f64,
    pub velocity: Velocity,
    l: Load,
}

impl OnFloor {
    pub fn new(law: &PairLaw, s: Sphere, gravity: f64, dt: f64) -> Self {
        let mut p = OnFloor {
            s,
            hist: ContactHistory::default(),
            last: None,
            gravity,
            velocity: Velocity::Predicted,
            l: Load::default(),
        };
        p.forces(law, dt);
        p
    }

    fn forces(&mut self, law: &PairLaw, dt: f64) {
        let mut s = self.s;
        if self.velocity == Velocity::Predicted {
            kick(&mut s, &self.l, 0.5 * dt);
        }
        let g = geometry_floor(&s, dt);
        self.last = law.compute(&g, &mut self.hist);
        self.l = self.last.as_ref().map(|c| loads(c).0).unwrap_or_default();
        self.l.f.z -= self.s.m * self.gravity;
    }

    pub fn step(&mut self, law: &PairLaw, dt: f64) {
        kick(&mut self.s, &self.l, 0.5 * dt);
        self.s.x += self.s.v * dt;
        self.forces(law, dt);
        kick(&mut self.s, &self.l, 0.5 * dt);
    }
}

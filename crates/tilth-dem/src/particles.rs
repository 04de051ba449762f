//! Struct-of-arrays storage of spheres (SPEC §2). Index `i` is the particle's current slot,
//! which changes when the world sorts particles spatially; `id[i]` is its stable identity.

use glam::DVec3;

/// Moment of inertia of a solid sphere, I = (2/5) m R² (kg m²).
#[inline]
pub fn sphere_inertia(mass: f64, radius: f64) -> f64 {
    0.4 * mass * radius * radius
}

/// All particles, one flat array per quantity (SI units).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Particles {
    /// Centre positions (m).
    pub pos: Vec<DVec3>,
    /// Velocities (m/s).
    pub vel: Vec<DVec3>,
    /// Angular velocities ω (rad/s).
    pub omega: Vec<DVec3>,
    /// Force of the last evaluation (N), contacts only (gravity is applied in the kick).
    pub force: Vec<DVec3>,
    /// Torque of the last evaluation (N m), about the centre.
    pub torque: Vec<DVec3>,
    /// Radius R (m).
    pub radius: Vec<f64>,
    /// Mass m (kg).
    pub mass: Vec<f64>,
    /// 1/m (1/kg).
    pub inv_mass: Vec<f64>,
    /// Moment of inertia I = 2/5 m R² (kg m²).
    pub inertia: Vec<f64>,
    /// 1/I (1/(kg m²)).
    pub inv_inertia: Vec<f64>,
    /// Index into the material table.
    pub material: Vec<u16>,
    /// Stable id (survives sorting and removal of other particles).
    pub id: Vec<u32>,
    /// Free tag for the user (e.g. zone of origin).
    pub zone: Vec<u16>,
    /// Elastic energy (J) of the contacts owned by this particle at the last force evaluation.
    pub(crate) elastic: Vec<f64>,
    /// Sum of the rolling-resistance torques of the last force evaluation before the
    /// per-particle no-reversal clamp (N m); see `forces::clamp_rolling`.
    #[serde(skip)]
    pub(crate) rolling: Vec<DVec3>,
    /// Predicted full-step velocity v(t+dt) ≈ v(t+½dt) + ½dt·a(t) used by the velocity-dependent
    /// contact forces (m/s); see `integrate`.
    #[serde(skip)]
    pub(crate) vel_pred: Vec<DVec3>,
    /// Sleeping particles (`WorldConfig::sleep`): 1 while asleep (not integrated; pairs of two
    /// sleepers not evaluated), else 0.
    #[serde(default)]
    pub(crate) asleep: Vec<u8>,
    /// Consecutive steps the particle has been quiet (slower than the sleep speed).
    #[serde(default)]
    pub(crate) quiet: Vec<u32>,
    /// 1 when the particle fell asleep or woke at the end of the last step, else 0: its
    /// sleeping neighbours then take a new reference force (see `WorldConfig::sleep`).
    #[serde(default)]
    pub(crate) sleep_changed: Vec<u8>,
    /// A sleeper's reference contact force (N): the force from its awake partners when it fell
    /// asleep, moved along when the set of its awake partners changes (see `WorldConfig::sleep`).
    #[serde(default)]
    pub(crate) sleep_ref: Vec<DVec3>,
    /// A sleeper's imbalance at the last step (N): its force minus its reference.
    #[serde(default)]
    pub(crate) sleep_imbalance: Vec<DVec3>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Appends one sphere at rest with mass from `density` (kg/m³).
    pub(crate) fn push(&mut self, pos: DVec3, radius: f64, density: f64, material: u16, id: u32) {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let inertia = sphere_inertia(mass, radius);
        self.pos.push(pos);
        self.vel.push(DVec3::ZERO);
        self.omega.push(DVec3::ZERO);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.radius.push(radius);
        self.mass.push(mass);
        self.inv_mass.push(1.0 / mass);
        self.inertia.push(inertia);
        self.inv_inertia.push(1.0 / inertia);
        self.material.push(material);
        self.id.push(id);
        self.zone.push(0);
        self.elastic.push(0.0);
        self.vel_pred.push(DVec3::ZERO);
        self.rolling.push(DVec3::ZERO);
        self.asleep.push(0);
        self.quiet.push(0);
        self.sleep_changed.push(0);
        self.sleep_ref.push(DVec3::ZERO);
        self.sleep_imbalance.push(DVec3::ZERO);
    }

    /// Whether the particle in `slot` is asleep (see `WorldConfig::sleep`).
    pub fn is_asleep(&self, slot: usize) -> bool {
        self.asleep.get(slot).is_some_and(|&a| a != 0)
    }

    /// Number of sleeping particles.
    pub fn asleep_count(&self) -> usize {
        self.asleep.iter().filter(|&&a| a != 0).count()
    }

    /// Fills the sleep arrays of a state saved without them (all awake).
    pub(crate) fn ensure_sleep_arrays(&mut self) {
        let n = self.pos.len();
        if self.asleep.len() != n || self.quiet.len() != n {
            self.asleep = vec![0; n];
            self.quiet = vec![0; n];
        }
        if self.sleep_changed.len() != n
            || self.sleep_ref.len() != n
            || self.sleep_imbalance.len() != n
        {
            // a state saved before the force rule: every sleeper takes its reference anew
            self.sleep_changed = self.asleep.clone();
            self.sleep_ref = vec![DVec3::ZERO; n];
            self.sleep_imbalance = vec![DVec3::ZERO; n];
        }
    }

    /// Index of the particle with stable id `id` (linear search; for tests and tools, not hot loops).
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.id.iter().position(|&x| x == id)
    }

    /// Reorders every array so that new slot `k` holds old slot `order[k]`. `order` must be a
    /// permutation (or, for removal, a strictly increasing selection) of old slots. The scratch
    /// buffers are reused, so this allocates only when they must grow.
    pub(crate) fn gather(&mut self, order: &[u32], s: &mut Scratch) {
        fn g<T: Copy>(v: &mut Vec<T>, order: &[u32], tmp: &mut Vec<T>) {
            tmp.clear();
            tmp.extend(order.iter().map(|&k| v[k as usize]));
            std::mem::swap(v, tmp);
        }
        g(&mut self.pos, order, &mut s.v3);
        g(&mut self.vel, order, &mut s.v3);
        g(&mut self.omega, order, &mut s.v3);
        g(&mut self.force, order, &mut s.v3);
        g(&mut self.torque, order, &mut s.v3);
        g(&mut self.vel_pred, order, &mut s.v3);
        g(&mut self.rolling, order, &mut s.v3);
        g(&mut self.radius, order, &mut s.f);
        g(&mut self.mass, order, &mut s.f);
        g(&mut self.inv_mass, order, &mut s.f);
        g(&mut self.inertia, order, &mut s.f);
        g(&mut self.inv_inertia, order, &mut s.f);
        g(&mut self.elastic, order, &mut s.f);
        g(&mut self.asleep, order, &mut s.u8);
        g(&mut self.quiet, order, &mut s.u32);
        g(&mut self.sleep_changed, order, &mut s.u8);
        g(&mut self.sleep_ref, order, &mut s.v3);
        g(&mut self.sleep_imbalance, order, &mut s.v3);
        g(&mut self.material, order, &mut s.u16);
        g(&mut self.zone, order, &mut s.u16);
        g(&mut self.id, order, &mut s.u32);
    }
}

/// Reusable buffers for [`Particles::gather`].
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    pub v3: Vec<DVec3>,
    pub f: Vec<f64>,
    pub u8: Vec<u8>,
    pub u16: Vec<u16>,
    pub u32: Vec<u32>,
}

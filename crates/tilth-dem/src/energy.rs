//! Energy bookkeeping for diagnostics (SPEC §8): kinetic (translational + rotational),
//! gravitational potential, elastic energy stored in contacts, and the work dissipated by
//! damping, friction and rolling resistance as the remainder.

use glam::DVec3;

/// Energies of the system (J).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Energy {
    /// Σ ½ m v².
    pub kinetic_translational: f64,
    /// Σ ½ I ω².
    pub kinetic_rotational: f64,
    /// −Σ m g·x, zero at the origin.
    pub gravitational: f64,
    /// Elastic energy of all contacts at the last force evaluation (normal potential,
    /// cohesion potential and tangential springs, as reported by the contact law).
    pub elastic: f64,
    /// Initial mechanical energy minus the current one: what damping, friction, rolling
    /// resistance and breaking JKR bonds took out. (No work is put in by static walls.)
    pub dissipated: f64,
}

impl Energy {
    /// Kinetic energy, translational + rotational (J).
    pub fn kinetic(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational
    }

    /// Kinetic + gravitational + elastic (J).
    pub fn mechanical(&self) -> f64 {
        self.kinetic() + self.gravitational + self.elastic
    }
}

/// Sums the energies in slot order (deterministic), with `dissipated` left at zero.
pub(crate) fn measure(
    vel: &[DVec3],
    omega: &[DVec3],
    pos: &[DVec3],
    mass: &[f64],
    inertia: &[f64],
    elastic: &[f64],
    gravity: DVec3,
) -> Energy {
    let mut e = Energy::default();
    for i in 0..vel.len() {
        e.kinetic_translational += 0.5 * mass[i] * vel[i].length_squared();
        e.kinetic_rotational += 0.5 * inertia[i] * omega[i].length_squared();
        e.gravitational -= mass[i] * gravity.dot(pos[i]);
        e.elastic += elastic[i];
    }
    e
}

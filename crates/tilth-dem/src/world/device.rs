//! The world's state as an accelerator backend reads and writes it (issue 15, `tilth-dem-gpu`).
//!
//! A device backend keeps a [`World`] as its host mirror: the mirror makes the first force
//! evaluation, builds every neighbour list (with its history carried over, exactly as the CPU
//! step does) and produces every diagnosis, while the device advances the state between builds.
//! [`World::device_view`] is what the device uploads after a build; [`World::device_state_mut`]
//! is where it writes its state back (at a build, a save or a stop) without marking the world
//! changed, so that the lists, the histories and the energy reference stay valid.

use super::World;
use crate::diagnostics::Diagnosis;
use crate::neighbours::image_shifts;
use crate::particles::Particles;
use crate::walls::Wall;
use glam::DVec3;
use tilth_contact::{ContactHistory, PairLaw};

/// Read-only views of the state after a neighbour build (slots as the lists have them).
pub struct DeviceView<'a> {
    /// The particles.
    pub particles: &'a Particles,
    /// Pair-force and torque accumulators of the last evaluation are in `particles`; the
    /// predicted velocities the laws read (m/s) are here.
    pub vel_pred: &'a [DVec3],
    /// Elastic energy per particle of the last force evaluation (J).
    pub elastic: &'a [f64],
    /// The half Verlet list (pairs i < j) as CSR: row offsets (n + 1), partner slots, periodic
    /// image codes (index into `shifts`), contact histories.
    pub pair_offsets: &'a [u32],
    pub pair_js: &'a [u32],
    pub pair_image: &'a [u8],
    pub pair_history: &'a [ContactHistory],
    /// Particle–wall candidates, sorted by particle slot: slot, wall index, history.
    pub wall_particle: &'a [u32],
    pub wall_index: &'a [u16],
    pub wall_history: &'a [ContactHistory],
    /// The walls.
    pub walls: &'a [Wall],
    /// The nm × nm pair laws, row-major: law of materials (a, b) at `a · nm + b`.
    pub laws: &'a [PairLaw],
    /// Number of materials nm.
    pub materials: usize,
    /// nm × nm interaction range beyond touching (m), as the CPU pair kernel's quick reject.
    pub reach: &'a [f64],
    /// Image shifts (m) of the 27 periodic image codes.
    pub shifts: [DVec3; 27],
    /// Positions at the last build (m).
    pub at_build: &'a [DVec3],
    /// Half the Verlet skin (m): a particle that moved farther since the build triggers the next.
    pub half_skin: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity: DVec3,
    /// Allowed overlap as a fraction of the smaller radius (particle–particle, particle–wall).
    pub overlap_limit: f64,
}

/// Mutable views of the state a device advances (see the module notes).
pub struct DeviceState<'a> {
    pub pos: &'a mut [DVec3],
    pub vel: &'a mut [DVec3],
    pub omega: &'a mut [DVec3],
    pub vel_pred: &'a mut [DVec3],
    pub force: &'a mut [DVec3],
    pub torque: &'a mut [DVec3],
    pub elastic: &'a mut [f64],
    pub pair_history: &'a mut [ContactHistory],
    pub wall_history: &'a mut [ContactHistory],
    /// The walls, for their loads (force N, torque N m about their reference point).
    pub walls: &'a mut [Wall],
}

impl World {
    /// Whether a device backend can run this world today, or what it lacks.
    pub fn device_unsupported(&self) -> Option<String> {
        if !self.bodies.is_empty() {
            return Some(format!(
                "{} moving bodies (tools): the device backend runs spheres and walls only (issue 15, milestone 3 adds tools)",
                self.bodies.len()
            ));
        }
        if self.config.sleep.is_some() {
            return Some(
                "sleeping particles ([performance] sleep) are not on the device backend".into(),
            );
        }
        None
    }

    /// The state as a device uploads it. Valid after [`World::prepare`] or
    /// [`World::device_rebuild`].
    pub fn device_view(&self) -> DeviceView<'_> {
        let p = &self.particles;
        DeviceView {
            particles: p,
            vel_pred: &p.vel_pred,
            elastic: &p.elastic,
            pair_offsets: &self.neighbours.offsets,
            pair_js: &self.neighbours.js,
            pair_image: &self.neighbours.image,
            pair_history: &self.neighbours.history,
            wall_particle: &self.wall_contacts.particle,
            wall_index: &self.wall_contacts.wall,
            wall_history: &self.wall_contacts.history,
            walls: &self.walls,
            laws: self.materials.laws(),
            materials: self.materials.len(),
            reach: &self.reach,
            shifts: image_shifts(&self.config.domain),
            at_build: &self.at_build,
            half_skin: 0.5 * self.skin,
            gravity: self.config.gravity,
            overlap_limit: self.config.max_overlap_fraction,
        }
    }

    /// Where a device writes its state back. Unlike [`World::particles_mut`] this does not
    /// mark the world changed: the lists, histories and energy reference stay valid.
    pub fn device_state_mut(&mut self) -> DeviceState<'_> {
        let p = &mut self.particles;
        DeviceState {
            pos: &mut p.pos,
            vel: &mut p.vel,
            omega: &mut p.omega,
            vel_pred: &mut p.vel_pred,
            force: &mut p.force,
            torque: &mut p.torque,
            elastic: &mut p.elastic,
            pair_history: &mut self.neighbours.history,
            wall_history: &mut self.wall_contacts.history,
            walls: &mut self.walls,
        }
    }

    /// The neighbour build of a step, after the device's drift was written back: positions
    /// checked and wrapped, particles sorted when due, lists rebuilt with their histories.
    /// A particle that is not finite or left the domain is the same diagnosis as on the CPU.
    pub fn device_rebuild(&mut self) -> Result<(), Diagnosis> {
        let mut lap = crate::profile::Lap::start();
        self.rebuild(None)?;
        self.profile.neighbour_build_s += lap.lap();
        self.profile.neighbour_builds += 1;
        Ok(())
    }

    /// The force evaluation of a step on the host, for its diagnosis: a device that saw an
    /// overlap beyond the limit writes back the drifted state and calls this, which returns
    /// the CPU's diagnosis of it.
    pub fn device_forces(&mut self, dt: f64) -> Result<(), Diagnosis> {
        self.compute_forces(dt, self.time + dt)
    }

    /// Counts one step of `dt` (s) that the device made.
    pub fn device_step_done(&mut self, dt: f64) {
        self.time += dt;
        self.steps += 1;
        self.profile.steps += 1;
    }

    /// Whether the energy-growth check (`energy_check_interval`) is due at the end of the next
    /// step: then the device writes the particles back after it, before it drifts on, and
    /// calls [`World::device_check_energy`].
    pub fn device_energy_check_due(&self) -> bool {
        let every = self.config.energy_check_interval;
        every > 0 && (self.steps + 1).is_multiple_of(every)
    }

    /// The CPU step's energy-growth check, on the state the device wrote back (the same
    /// diagnosis as on the CPU).
    pub fn device_check_energy(&mut self) -> Result<(), Diagnosis> {
        let mut lap = crate::profile::Lap::start();
        let r = self.check_energy();
        self.profile.diagnostics_s += lap.lap();
        r
    }
}

//! The world's state as an accelerator backend reads and writes it (issue 15, `tilth-dem-gpu`).
//!
//! A device backend keeps a [`World`] as its host mirror: the mirror makes the first force
//! evaluation, builds every neighbour list (with its history carried over, exactly as the CPU
//! step does) and produces every diagnosis, while the device advances the state between builds.
//! [`World::device_view`] is what the device uploads after a build; [`World::device_state_mut`]
//! is where it writes its state back (at a build, a save or a stop) without marking the world
//! changed, so that the lists, the histories and the energy reference stay valid.
//!
//! A backend that builds the neighbour lists itself (milestone 2) asks
//! [`World::device_build_on_device`] whether the next build may skip the host (no spatial sort
//! due, slots unchanged), lays the cell grid of [`World::device_grid`] over the occupied box,
//! counts the build with [`World::device_built`], and writes its lists back through
//! [`World::device_lists_mut`] (then [`World::device_lists_written`]).

use super::World;
use crate::bodies::{Body, SavedBodies};
use crate::diagnostics::Diagnosis;
use crate::domain::Domain;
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
    /// nm × nm neighbour-list gap (m): a pair of materials (a, b) is listed when its surface
    /// gap is below `list_gap[a · nm + b]` (the interaction range plus the skin).
    pub list_gap: &'a [f64],
    /// nm × nm particle–wall list gap (m), particle material × wall material.
    pub wall_gap: &'a [f64],
    /// The domain (its box and periodic axes).
    pub domain: Domain,
}

/// The cell grid of a neighbour build over the occupied box ([`World::device_grid`]): the
/// `CellGrid` the CPU's build would bin the same positions into, value for value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceGrid {
    /// Cells along each axis.
    pub n: [usize; 3],
    /// Cells along each axis of the grid over the whole domain (an upper bound of `n`).
    pub full_n: [usize; 3],
    /// Lower corner of cell (0, 0, 0) (m).
    pub origin: DVec3,
    /// Cells per metre along each axis (1/m).
    pub inv_size: DVec3,
}

impl DeviceGrid {
    /// The cell index of a position, as `CellGrid::coords` and `CellGrid::index` compute it.
    pub fn cell(&self, x: DVec3) -> usize {
        let u = (x - self.origin) * self.inv_size;
        let mut c = [0usize; 3];
        for a in 0..3 {
            c[a] = if u[a] >= 0.0 {
                (u[a] as usize).min(self.n[a] - 1)
            } else {
                0
            };
        }
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }
}

/// The lists of a [`World`] as a device that built them writes them back (CSR as in
/// [`DeviceView`]): resize each to the device's counts and fill it.
pub struct DeviceLists<'a> {
    pub pair_offsets: &'a mut Vec<u32>,
    pub pair_js: &'a mut Vec<u32>,
    pub pair_image: &'a mut Vec<u8>,
    pub pair_history: &'a mut Vec<ContactHistory>,
    pub wall_particle: &'a mut Vec<u32>,
    pub wall_index: &'a mut Vec<u16>,
    pub wall_history: &'a mut Vec<ContactHistory>,
    /// Positions at the last build (m).
    pub at_build: &'a mut [DVec3],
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
    /// Whether a device backend can run this world today, or what it lacks. Per-triangle tool
    /// forces (`record_triangle_forces`) are on the device: it keeps each candidate's contact
    /// forces with their triangles and fills [`crate::bodies::BodyPart::triangle_force`] from
    /// them in the CPU's order when its mirror is read.
    pub fn device_unsupported(&self) -> Option<String> {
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
            list_gap: &self.list_gap,
            wall_gap: &self.wall_gap,
            domain: self.config.domain,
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

    /// Whether the next neighbour build may be made by the device without the host: no
    /// spatial sort is due at it (sorting stays a host operation, at the second build and
    /// every `sort_every` builds), the slots and the radius tables are as the last build left
    /// them, and there are particles. Otherwise the device calls [`World::device_rebuild`].
    pub fn device_build_on_device(&self) -> bool {
        let (every, k) = (self.config.sort_every as u64, self.rebuilds);
        // `rebuild`'s schedule
        let sorts = every > 0 && k > 0 && (k == 1 || k.is_multiple_of(every));
        !sorts
            && k > 0
            && !self.slots_changed
            && !self.stale_tables
            && !self.stale_list
            && !self.particles.is_empty()
            && self.prev_index.len() == self.particles.len()
    }

    /// The cell grid the CPU's neighbour build lays over positions whose lowest and highest
    /// coordinates are `lo` and `hi` (m): `CellGrid::configure` for the domain, the neighbour
    /// cut-off and the particle count, then `CellGrid::fit` to the occupied box, the same
    /// arithmetic step by step (see `cells.rs`; [`World::device_grid_agrees`] checks it against
    /// the CPU's binning).
    pub fn device_grid(&self, lo: DVec3, hi: DVec3) -> DeviceGrid {
        let domain = &self.config.domain;
        let len = domain.lengths();
        // configure
        let cap = (8 * self.particles.len()).max(64) as f64;
        let mut size = self.cell_size;
        let full_n = loop {
            let mut n = [1usize; 3];
            for a in 0..3 {
                let k = (len[a] / size).floor().clamp(1.0, 4096.0) as usize;
                n[a] = if domain.periodic[a] { k.max(3) } else { k };
            }
            if (n[0] * n[1] * n[2]) as f64 <= cap
                || n.iter()
                    .zip(domain.periodic)
                    .all(|(&k, p)| k <= if p { 3 } else { 1 })
            {
                break n;
            }
            size *= 1.25;
        };
        let inv_size = DVec3::new(
            full_n[0] as f64 / len.x,
            full_n[1] as f64 / len.y,
            full_n[2] as f64 / len.z,
        );
        // fit
        let size = DVec3::ONE / inv_size;
        let mut n = full_n;
        let mut origin = domain.lo;
        for a in 0..3 {
            if domain.periodic[a] || !(lo[a].is_finite() && hi[a].is_finite()) {
                continue;
            }
            let cell = |x: f64| {
                let u = (x - domain.lo[a]) / size[a];
                if u >= 0.0 {
                    (u as usize).min(full_n[a] - 1)
                } else {
                    0
                }
            };
            let (c0, c1) = (cell(lo[a]), cell(hi[a]));
            origin[a] = domain.lo[a] + c0 as f64 * size[a];
            n[a] = c1 - c0 + 1;
        }
        DeviceGrid {
            n,
            full_n,
            origin,
            inv_size,
        }
    }

    /// Checks [`World::device_grid`] against the CPU's own grid: valid right after a host
    /// build (the cells binned from the present positions). `Err` names the first difference.
    pub fn device_grid_agrees(&self) -> Result<(), String> {
        let pos = &self.particles.pos;
        let lo = pos.iter().fold(DVec3::INFINITY, |a, &x| a.min(x));
        let hi = pos.iter().fold(DVec3::NEG_INFINITY, |a, &x| a.max(x));
        let g = self.device_grid(lo, hi);
        if g.n != self.cells.n {
            return Err(format!(
                "cells {:?} against the CPU's {:?}",
                g.n, self.cells.n
            ));
        }
        for (i, &x) in pos.iter().enumerate() {
            let c = g.cell(x) as u32;
            if self.cells.cell_of.get(i) != Some(&c) {
                return Err(format!(
                    "particle slot {i} in cell {c}, the CPU's {:?}",
                    self.cells.cell_of.get(i)
                ));
            }
        }
        Ok(())
    }

    /// Counts a neighbour build the device made in `seconds` (s) of wall time, as
    /// [`World::device_rebuild`] counts its own. The slots are unchanged (`prev_index` stays
    /// the identity); the lists and the positions at the build reach the mirror later through
    /// [`World::device_lists_mut`].
    pub fn device_built(&mut self, seconds: f64) {
        self.rebuilds += 1;
        self.profile.neighbour_builds += 1;
        self.profile.neighbour_build_s += seconds;
        self.stale_list = false;
        self.slots_changed = false;
    }

    /// Where a device that built the lists writes them back (with the positions at the build).
    /// Call [`World::device_lists_written`] after.
    pub fn device_lists_mut(&mut self) -> DeviceLists<'_> {
        let nb = &mut self.neighbours;
        let wc = &mut self.wall_contacts;
        DeviceLists {
            pair_offsets: &mut nb.offsets,
            pair_js: &mut nb.js,
            pair_image: &mut nb.image,
            pair_history: &mut nb.history,
            wall_particle: &mut wc.particle,
            wall_index: &mut wc.wall,
            wall_history: &mut wc.history,
            at_build: &mut self.at_build,
        }
    }

    /// After [`World::device_lists_mut`]: the force pass's reduction blocks are chosen for the
    /// written list, as a CPU build chooses them.
    pub fn device_lists_written(&mut self) {
        self.neighbours.choose_blocks();
    }

    /// The tool-contact histories of the last force evaluation and the parts' work, as a
    /// checkpoint keeps them ([`SavedBodies`]: the candidates with a touched patch, in the
    /// order body, slot, part). A device backend reads them when it uploads (through their
    /// serde form, whose fields are those of `bodies.rs` `Candidate`). After a restore, or once
    /// bodies were added, the mirror's candidate lists are built first (at the present
    /// positions, carrying the restored histories over), as its next step would.
    pub fn device_saved_bodies(&mut self) -> SavedBodies {
        if !self.bodies.is_empty() {
            self.device_body_lists();
        }
        self.body_contacts.save(&self.bodies)
    }

    /// Gives the mirror the tool-contact histories a device evaluated (in the form and order
    /// of [`World::device_saved_bodies`]; the work in `saved` is not applied, the bodies'
    /// own is kept): its candidate lists are rebuilt at the present positions carrying them
    /// over, so that a checkpoint keeps them and the next CPU step continues from them.
    pub fn device_load_saved_bodies(&mut self, saved: SavedBodies) {
        if self.bodies.is_empty() {
            return;
        }
        self.body_contacts.load(saved);
        self.device_body_lists();
    }

    /// Builds the mirror's tool candidate lists when they are due or were invalidated (the
    /// CPU's `BodyContacts::update` at the present time and positions).
    fn device_body_lists(&mut self) {
        if self.body_contacts.skin == 0.0 {
            self.body_contacts.skin = self.body_skin();
        }
        let mut bc = std::mem::take(&mut self.body_contacts);
        self.device_body_update(&mut bc, self.time);
        self.body_contacts = bc;
    }

    /// The tool candidate lists the CPU's build makes for the force evaluation at time `t`
    /// (s) from the present positions, every body rebuilt, carrying the histories the mirror
    /// holds (its own lists are left as they are): for a device backend that builds the lists
    /// itself to check its build against the CPU's, candidate for candidate.
    pub fn device_body_candidates(&self, t: f64) -> Vec<crate::bodies::ListedCandidate> {
        let mut bc = self.body_contacts.clone();
        bc.skin = self.body_skin();
        bc.needs_build = true;
        self.device_body_update(&mut bc, t);
        bc.listed()
    }

    /// `BodyContacts::update` of `bc` at time `t` (s) from the present positions.
    fn device_body_update(&self, bc: &mut crate::bodies::BodyContacts, t: f64) {
        let shifts = image_shifts(&self.config.domain);
        let p = &self.particles;
        let k = crate::forces::Kernel {
            pos: &p.pos,
            vel: &p.vel_pred,
            omega: &p.omega,
            radius: &p.radius,
            mass: &p.mass,
            inertia: &p.inertia,
            material: &p.material,
            laws: self.materials.laws(),
            reach: &self.reach,
            bond_needed: &self.bond_needed,
            nm: self.materials.len(),
            shifts: &shifts,
            dt: 0.0,
            overlap_limit: self.config.max_overlap_fraction,
            geometry_overlap_limit: self.config.max_geometry_overlap_fraction,
            sleep: None,
        };
        let par = self.config.threads > 1;
        bc.update(&k, &p.id, &self.bodies, t, 0.5 * self.skin, par);
    }

    /// The moving bodies, for a device to write their loads back (`force`, `torque`, `power`,
    /// `work` of each part), without marking the world changed.
    pub fn device_bodies_mut(&mut self) -> &mut [Body] {
        &mut self.bodies
    }

    /// The skin of the particle–body candidate lists (m): `body_skin`, by default 2.5 × the
    /// particle skin, as the CPU's candidate build uses it.
    pub fn device_body_skin(&self) -> f64 {
        self.body_skin()
    }

    /// Allowed particle–body overlap as a fraction of the radius
    /// (`max_geometry_overlap_fraction`).
    pub fn device_geometry_overlap_limit(&self) -> f64 {
        self.config.max_geometry_overlap_fraction
    }
}

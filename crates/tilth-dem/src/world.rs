//! The [`World`]: particles, materials, walls, neighbour structures and the step.

use crate::bodies::{Body, BodyContact, BodyContacts};
use crate::cells::CellGrid;
use crate::diagnostics::{Diagnosis, ADVICE_DT, ADVICE_OVERLAP};
use crate::domain::Domain;
use crate::energy::{self, Energy};
use crate::error::{positive, DemError};
use crate::forces::{self, FarPair, Kernel, Violation};
use crate::integrate::{self, KickIn};
use crate::materials::MaterialTable;
use crate::neighbours::{image_shifts, NeighbourList, WallContacts, NO_SLOT};
use crate::particles::{Particles, Scratch};
use crate::profile::{Lap, StageProfile};
use crate::timestep::TimeStep;
use crate::walls::Wall;
mod device;
pub use device::{DeviceState, DeviceView};

use glam::DVec3;
use tilth_contact::{rayleigh_time_step, ContactHistory, JkrVariant, NormalModel};

/// Engine settings. `WorldConfig::new(domain)` gives the defaults listed per field.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorldConfig {
    /// The box and its periodic axes.
    pub domain: Domain,
    /// Gravitational acceleration (m/s²). Default (0, 0, −9.81).
    pub gravity: DVec3,
    /// Verlet skin (m). `None` (default): 0.1 × the largest particle diameter.
    pub skin: Option<f64>,
    /// Worker threads of the world's own rayon pool; 1 (default) runs the serial path.
    /// Results are bit-identical for every thread count.
    pub threads: usize,
    /// Sort particles spatially (tiled cell order, `CellGrid::tiled_order`) at the second
    /// neighbour build and then every this many builds; 0 = never. Default 20.
    pub sort_every: u32,
    /// Largest allowed particle–particle and particle–wall overlap as a fraction of the
    /// smaller radius, in (0, 2); beyond it `step` stops with a diagnosis. Default 0.3.
    pub max_overlap_fraction: f64,
    /// Largest allowed particle–body (tool mesh) overlap as a fraction of the particle radius,
    /// in (0, 1]: at 1 the centre reaches the surface, past which a thin part pushes the
    /// particle through rather than back (walls are half-spaces and use
    /// `max_overlap_fraction`). Default 0.3.
    #[serde(default = "default_geometry_overlap")]
    pub max_geometry_overlap_fraction: f64,
    /// Check that the mechanical energy does not grow every this many steps; 0 = never.
    /// Default 100.
    pub energy_check_interval: u64,
    /// Allowed growth of the mechanical energy above its running minimum, as a multiple of
    /// the energy scale max(largest kinetic energy seen before, Σ m |g| · domain height).
    /// Default 0.5.
    pub energy_growth_tolerance: f64,
    /// Skin of the particle–body candidate list (m). `None` (default): 2.5 × the particle skin.
    #[serde(default)]
    pub body_skin: Option<f64>,
    /// Let quiescent particles sleep (an approximation, off by default; see [`Sleep`]).
    #[serde(default)]
    pub sleep: Option<Sleep>,
}

/// Sleeping particles: a particle slower than `speed` (m/s, both |v| and |ω|R) for `steps`
/// consecutive steps, and not listed near a moving body, falls asleep: its velocity and spin are
/// set to zero, it is no longer integrated, and a pair of two sleepers is not evaluated (its
/// history is kept; neither moves, so its force is frozen). A sleeper wakes when
/// - a listed neighbour that is awake moves faster than `speed`,
/// - it is listed near a moving body, or
/// - its contact force from its awake partners departs from its reference (taken when it or a
///   neighbour last changed state) by more than `force_change` × its weight: a bond loaded
///   slowly, as when a clod is torn from the bed, wakes the sleeper that anchors it.
///
/// Results stay deterministic and independent of the thread count; they differ from the exact
/// engine by what the sleepers would have done below these thresholds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sleep {
    /// Speed below which a particle is quiet (m/s), > 0.
    pub speed: f64,
    /// Quiet steps before a particle falls asleep, ≥ 1.
    pub steps: u32,
    /// Change of a sleeper's contact force that wakes it, in units of its weight m|g|, > 0.
    #[serde(default = "default_force_change")]
    pub force_change: f64,
    /// Simulated time (s, ≥ 0) from which particles may fall asleep. Before it the engine
    /// steps exactly as without sleep (the same bits), so a run can confine the approximation
    /// to a phase, e.g. after the tools have stopped.
    #[serde(default)]
    pub start_s: f64,
    /// Net force (contacts and weight), in units of the particle's weight m|g|, below which a
    /// slow particle counts as quiet, in (0, 1]: a particle is not frozen in mid-oscillation
    /// (a block frozen on speed alone loads the plate under it 10 % above its weight, measured
    /// in `tests/sleep.rs`).
    #[serde(default = "default_balance")]
    pub balance: f64,
}

/// Default [`Sleep::balance`]: 5 % of the particle's weight.
pub fn default_balance() -> f64 {
    0.05
}

/// Default [`Sleep::force_change`]: half the particle's weight.
pub fn default_force_change() -> f64 {
    0.5
}

fn default_geometry_overlap() -> f64 {
    0.3
}

impl WorldConfig {
    /// Defaults for `domain` (see the field docs).
    pub fn new(domain: Domain) -> Self {
        WorldConfig {
            domain,
            gravity: DVec3::new(0.0, 0.0, -9.81),
            skin: None,
            threads: 1,
            sort_every: 20,
            max_overlap_fraction: 0.3,
            max_geometry_overlap_fraction: 0.3,
            energy_check_interval: 100,
            energy_growth_tolerance: 0.5,
            body_skin: None,
            sleep: None,
        }
    }

    fn validate(&self) -> Result<(), DemError> {
        Domain::new(self.domain.lo, self.domain.hi, self.domain.periodic)?;
        if !self.gravity.is_finite() {
            return Err(DemError::Invalid(format!(
                "config.gravity = {} must be finite",
                self.gravity
            )));
        }
        if let Some(s) = self.skin {
            positive("config.skin", s)?;
        }
        if self.threads == 0 || self.threads > 1024 {
            return Err(DemError::out_of_range(
                "config.threads",
                self.threads as f64,
                "[1, 1024]",
            ));
        }
        if !(self.max_overlap_fraction > 0.0 && self.max_overlap_fraction < 2.0) {
            return Err(DemError::out_of_range(
                "config.max_overlap_fraction",
                self.max_overlap_fraction,
                "(0, 2)",
            ));
        }
        if !(self.max_geometry_overlap_fraction > 0.0 && self.max_geometry_overlap_fraction <= 1.0)
        {
            return Err(DemError::out_of_range(
                "config.max_geometry_overlap_fraction",
                self.max_geometry_overlap_fraction,
                "(0, 1]",
            ));
        }
        positive(
            "config.energy_growth_tolerance",
            self.energy_growth_tolerance,
        )?;
        if let Some(sl) = self.sleep {
            positive("config.sleep.speed", sl.speed)?;
            positive("config.sleep.force_change", sl.force_change)?;
            if !(sl.balance > 0.0 && sl.balance <= 1.0) {
                return Err(DemError::out_of_range(
                    "config.sleep.balance",
                    sl.balance,
                    "(0, 1]",
                ));
            }
            if !(sl.start_s >= 0.0 && sl.start_s.is_finite()) {
                return Err(DemError::out_of_range(
                    "config.sleep.start_s",
                    sl.start_s,
                    "[0, ∞) s",
                ));
            }
            if sl.steps == 0 {
                return Err(DemError::out_of_range(
                    "config.sleep.steps",
                    0.0,
                    "[1, 4294967295]",
                ));
            }
        }
        Ok(())
    }
}

/// One particle–particle or particle–wall contact, evaluated on demand for sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactInfo {
    /// Slot and stable id of particle i.
    pub slot_i: usize,
    pub id_i: u32,
    /// Particle j (`Other::Particle`) or a wall index.
    pub other: Other,
    /// Force on i (N).
    pub force: DVec3,
    /// Signed normal force (N), repulsive positive.
    pub normal_force: f64,
    /// Overlap δ (m), negative for JKR contacts held apart.
    pub overlap: f64,
}

/// The partner of a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Other {
    /// Slot and stable id of particle j.
    Particle { slot: usize, id: u32 },
    /// Index of a wall.
    Wall(usize),
}

/// Running state of the energy-growth check.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
struct EnergyWatch {
    reference: Option<f64>,
    min_mechanical: f64,
    max_kinetic: f64,
}

/// Spheres, materials and walls, advanced by [`World::step`].
pub struct World {
    config: WorldConfig,
    materials: MaterialTable,
    particles: Particles,
    walls: Vec<Wall>,
    /// Moving triangle-mesh bodies (tools) and their contact candidates.
    bodies: Vec<Body>,
    body_contacts: BodyContacts,
    neighbours: NeighbourList,
    wall_contacts: WallContacts,
    cells: CellGrid,
    cell_size: f64,
    skin: f64,
    /// Positions at the last neighbour build (m).
    at_build: Vec<DVec3>,
    /// For each slot, its slot in the previous neighbour list (or NO_SLOT).
    prev_index: Vec<u32>,
    order: Vec<u32>,
    order_tmp: Vec<u32>,
    scratch: Scratch,
    /// Wake flags of sleeping particles, set during the force pass (see [`Sleep`]).
    wake: Vec<std::sync::atomic::AtomicU8>,
    /// Per reduction block, the pair contributions to particles beyond the next block.
    far_pairs: Vec<Vec<FarPair>>,
    pool: Option<rayon::ThreadPool>,
    /// nm×nm interaction range beyond touching, upper bound for the radii present (m).
    reach: Vec<f64>,
    /// nm×nm: the law is hysteretic JKR (a separated pair attracts only once bonded).
    bond_needed: Vec<bool>,
    /// Largest radius added so far (m).
    r_max_added: f64,
    /// nm×nm neighbour-list gap: `reach` + skin (m).
    list_gap: Vec<f64>,
    /// nm×nm particle–wall list gap (m).
    wall_gap: Vec<f64>,
    time: f64,
    steps: u64,
    rebuilds: u64,
    next_id: u32,
    /// The list must be rebuilt before the next force evaluation.
    stale_list: bool,
    /// Particles were reordered or removed since the last build: the lists' slots are invalid.
    slots_changed: bool,
    /// Forces do not belong to the current state (first step, or the user changed particles).
    stale_forces: bool,
    /// Radius-dependent tables must be recomputed (particles added).
    stale_tables: bool,
    rayleigh: Option<(f64, u32)>,
    watch: EnergyWatch,
    /// Wall seconds per stage since the world was made (or the profile was reset).
    profile: StageProfile,
}

impl World {
    /// An empty world.
    pub fn new(config: WorldConfig, materials: MaterialTable) -> Result<World, DemError> {
        config.validate()?;
        let pool = if config.threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(config.threads)
                    .build()
                    .map_err(|e| {
                        DemError::Invalid(format!("cannot start {} threads: {e}", config.threads))
                    })?,
            )
        } else {
            None
        };
        Ok(World {
            config,
            materials,
            particles: Particles::default(),
            walls: Vec::new(),
            bodies: Vec::new(),
            body_contacts: BodyContacts::default(),
            neighbours: NeighbourList::default(),
            wall_contacts: WallContacts::default(),
            cells: CellGrid::default(),
            cell_size: 0.0,
            skin: 0.0,
            at_build: Vec::new(),
            prev_index: Vec::new(),
            order: Vec::new(),
            order_tmp: Vec::new(),
            scratch: Scratch::default(),
            far_pairs: Vec::new(),
            wake: Vec::new(),
            pool,
            reach: Vec::new(),
            bond_needed: Vec::new(),
            r_max_added: 0.0,
            list_gap: Vec::new(),
            wall_gap: Vec::new(),
            time: 0.0,
            steps: 0,
            rebuilds: 0,
            next_id: 0,
            stale_list: true,
            slots_changed: false,
            stale_forces: true,
            stale_tables: true,
            rayleigh: None,
            watch: EnergyWatch::default(),
            profile: StageProfile::default(),
        })
    }

    /// Adds a sphere at rest at `pos` (m) with radius (m) and material index; returns its id.
    pub fn add_particle(
        &mut self,
        pos: DVec3,
        radius: f64,
        material: usize,
    ) -> Result<u32, DemError> {
        positive("particle.radius", radius)?;
        if material >= self.materials.len() {
            return Err(DemError::out_of_range(
                "particle.material",
                material as f64,
                format!("[0, {}]", self.materials.len() - 1),
            ));
        }
        if !pos.is_finite() || !self.config.domain.contains(pos) {
            return Err(DemError::Invalid(format!(
                "particle position {pos} is outside the domain {} … {}",
                self.config.domain.lo, self.config.domain.hi
            )));
        }
        self.check_cell_fit(radius)?;
        let id = self.next_id;
        self.next_id = self
            .next_id
            .checked_add(1)
            .ok_or_else(|| DemError::Invalid("too many particles".into()))?;
        let density = self.materials.material(material).density;
        self.particles.push(
            self.config.domain.wrap(pos),
            radius,
            density,
            material as u16,
            id,
        );
        self.prev_index.push(NO_SLOT);
        self.at_build.push(pos);
        self.mark_changed();
        self.stale_tables = true;
        self.rayleigh = None;
        Ok(id)
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, wall: Wall) -> Result<usize, DemError> {
        if wall.material as usize >= self.materials.len() {
            return Err(DemError::out_of_range(
                format!("wall '{}'.material", wall.name),
                wall.material as f64,
                format!("[0, {}]", self.materials.len() - 1),
            ));
        }
        if self.walls.len() >= u16::MAX as usize {
            return Err(DemError::Invalid("too many walls".into()));
        }
        self.walls.push(wall);
        self.mark_changed();
        Ok(self.walls.len() - 1)
    }

    /// Adds a moving triangle-mesh body (a tool); returns its index. Its parts' materials must
    /// be in the table. Contact histories of a restored checkpoint are kept for bodies added
    /// in the same order as before.
    pub fn add_body(&mut self, body: Body) -> Result<usize, DemError> {
        for part in &body.parts {
            if part.material as usize >= self.materials.len() {
                return Err(DemError::out_of_range(
                    format!("body '{}' part '{}'.material", body.name, part.name),
                    part.material as f64,
                    format!("[0, {}]", self.materials.len() - 1),
                ));
            }
        }
        if self.bodies.len() >= u16::MAX as usize || body.parts.len() >= u16::MAX as usize {
            return Err(DemError::Invalid("too many bodies or parts".into()));
        }
        let mut body = body;
        self.body_contacts
            .restore_work(self.bodies.len(), &mut body);
        self.bodies.push(body);
        self.body_contacts.needs_build = true;
        Ok(self.bodies.len() - 1)
    }

    /// Work done on the particles by all moving bodies since the start (J).
    pub fn body_work(&self) -> f64 {
        self.bodies
            .iter()
            .flat_map(|b| b.parts.iter())
            .map(|p| p.work)
            .sum()
    }

    /// The moving bodies, with the loads of the last force evaluation.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// Particles in contact with a body at the last force evaluation.
    pub fn body_contacts(&self) -> impl Iterator<Item = BodyContact> + '_ {
        self.body_contacts.touching()
    }

    /// Removes every particle for which `remove(slot, particles)` is true. Contact histories
    /// of the remaining particles are kept.
    pub fn remove_particles(&mut self, mut remove: impl FnMut(usize, &Particles) -> bool) {
        self.order.clear();
        for i in 0..self.particles.len() {
            if !remove(i, &self.particles) {
                self.order.push(i as u32);
            }
        }
        if self.order.len() == self.particles.len() {
            return;
        }
        self.apply_order();
        self.mark_changed();
        self.stale_tables = true;
        self.rayleigh = None;
    }

    /// The particles (read-only).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The particles, for setting velocities, positions or tags. The neighbour list is rebuilt
    /// and the forces re-evaluated before the next step, and the energy reference is reset
    /// (what you change counts as input). Do not change radii, masses or lengths here.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.mark_changed();
        &mut self.particles
    }

    /// Wakes the particle in `slot` if it sleeps and restarts its quiet count (see
    /// [`WorldConfig::sleep`]): a caller that drives a particle, e.g. by setting its velocity
    /// before every step, keeps it awake this way. Without sleep it does nothing.
    pub fn wake(&mut self, slot: usize) {
        let p = &mut self.particles;
        if self.config.sleep.is_none() || slot >= p.asleep.len() {
            return;
        }
        if p.asleep[slot] != 0 {
            p.asleep[slot] = 0;
            p.sleep_changed[slot] = 1;
        }
        p.quiet[slot] = 0;
    }

    /// The walls, with the load each felt at the last force evaluation.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// The material table.
    pub fn materials(&self) -> &MaterialTable {
        &self.materials
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Completed steps.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Neighbour-list builds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// The Verlet skin in use (m) (set at the first build).
    pub fn skin(&self) -> f64 {
        self.skin_value()
    }

    /// The neighbour list (slots refer to the current particle order).
    pub fn neighbour_list(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// Surface gap (m) below which particles of materials a and b are listed as neighbours:
    /// the pair's interaction range (JKR δc at the largest R*) plus the skin.
    pub fn neighbour_gap(&mut self, a: usize, b: usize) -> f64 {
        self.refresh_tables();
        self.list_gap[a * self.materials.len() + b]
    }

    /// Requests a neighbour-list rebuild before the next force evaluation (history survives).
    pub fn request_rebuild(&mut self) {
        self.stale_list = true;
    }

    /// The smallest Rayleigh step over the particles (s) and the id of that particle
    /// (SPEC §3); `None` without particles.
    pub fn rayleigh_time_step(&mut self) -> Option<(f64, u32)> {
        if self.rayleigh.is_none() {
            let p = &self.particles;
            let mut best: Option<(f64, u32)> = None;
            for i in 0..p.len() {
                let t = rayleigh_time_step(
                    self.materials.material(p.material[i] as usize),
                    p.radius[i],
                );
                if best.is_none_or(|(b, _)| t < b) {
                    best = Some((t, p.id[i]));
                }
            }
            self.rayleigh = best;
        }
        self.rayleigh
    }

    /// A time step of `fraction` × the smallest Rayleigh step (refused outside (0, 1]).
    pub fn time_step(&mut self, fraction: f64) -> Result<TimeStep, DemError> {
        let (r, _) = self.rayleigh_time_step().ok_or_else(|| {
            DemError::Invalid("no particles: the Rayleigh time step is undefined".into())
        })?;
        TimeStep::from_fraction(fraction, r)
    }

    /// Energies (J), summed in slot order (deterministic). Elastic energy is that of the last
    /// force evaluation.
    pub fn energy(&self) -> Energy {
        let p = &self.particles;
        let mut e = energy::measure(
            &p.vel,
            &p.omega,
            &p.pos,
            &p.mass,
            &p.inertia,
            &p.elastic,
            self.config.gravity,
        );
        if let Some(r) = self.watch.reference {
            e.dissipated = r + self.body_work() - e.mechanical();
        }
        e
    }

    /// Advances `n` steps of `dt` (s).
    pub fn run(&mut self, dt: f64, n: u64) -> Result<(), Diagnosis> {
        for _ in 0..n {
            self.step(dt)?;
        }
        Ok(())
    }

    /// One velocity-Verlet step of `dt` (s):
    /// kick ½ → drift → (rebuild neighbours if any particle moved more than half the skin)
    /// → forces (pairs, walls) → kick ½ → diagnostics.
    pub fn step(&mut self, dt: f64) -> Result<(), Diagnosis> {
        let pool = self.pool.take();
        let result = match &pool {
            Some(pool) => pool.install(|| self.step_inner(dt)),
            None => self.step_inner(dt),
        };
        self.pool = pool;
        result
    }

    /// Brings the forces up to date with the present state, as the next step would do first
    /// after particles, walls or bodies were added or changed: then what is read before the
    /// first step (the tools' loads at t = 0, the contacts) is measured, not zero. The steps
    /// that follow are the same, bit for bit, whether it was called or not.
    pub fn prepare(&mut self, dt: f64) -> Result<(), Diagnosis> {
        self.check_time_step(dt)?;
        if self.stale_forces {
            let p = &mut self.particles;
            p.vel_pred.copy_from_slice(&p.vel);
            self.rebuild(None)?;
            self.compute_forces(dt, self.time)?;
            self.stale_forces = false;
        }
        Ok(())
    }

    fn step_inner(&mut self, dt: f64) -> Result<(), Diagnosis> {
        self.prepare(dt)?;
        let mut lap = Lap::start();
        self.kick(0.5 * dt, true);
        let moved2 = self.drift(dt)?;
        self.profile.integrate_s += lap.lap();
        let half_skin = 0.5 * self.skin;
        if self.stale_list || moved2 > half_skin * half_skin {
            self.rebuild(Some(moved2.sqrt()))?;
            self.profile.neighbour_build_s += lap.lap();
            self.profile.neighbour_builds += 1;
        }
        self.compute_forces(dt, self.time + dt)?;
        lap.lap();
        self.kick(0.5 * dt, false);
        self.settle_sleepers();
        self.profile.integrate_s += lap.lap();
        crate::bodies::integrate_work(&mut self.bodies, dt);
        self.time += dt;
        self.steps += 1;
        let r = self.check_energy();
        self.profile.diagnostics_s += lap.lap();
        self.profile.steps += 1;
        r
    }

    /// Runs `f` on the world's threads (its own rayon pool, or the caller's thread for one
    /// thread): for a caller's parallel pass over the world's state, e.g. a sensor.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(pool) => pool.install(f),
            None => f(),
        }
    }

    /// Wall seconds spent per stage of the step since the world was made or
    /// [`World::reset_profile`] was called.
    pub fn profile(&self) -> &StageProfile {
        &self.profile
    }

    /// Starts the stage profile afresh.
    pub fn reset_profile(&mut self) {
        self.profile = StageProfile::default();
    }

    // ---- step stages -------------------------------------------------------------------

    fn parallel(&self) -> bool {
        self.config.threads > 1
    }

    /// The skin of the particle–body candidate lists (m): `body_skin`, by default 2.5 × the
    /// particle skin.
    fn body_skin(&self) -> f64 {
        self.config.body_skin.unwrap_or(2.5 * self.skin)
    }

    /// The sleep rule in force during the step that starts now: none before
    /// [`Sleep::start_s`], so that until then the step is the exact engine's.
    fn sleep_now(&self) -> Option<Sleep> {
        self.config.sleep.filter(|sl| self.time >= sl.start_s)
    }

    /// The kicks, the drift, the rolling clamp and the sleep step are memory-bound streams;
    /// splitting one costs a fork–join (≈ 10 µs), which pays off above ≈ 16,000 particles
    /// (a pass over them moves ≈ 1 MB). Element-wise: the same bits either way.
    fn parallel_stream(&self) -> bool {
        self.parallel() && self.particles.len() >= 16_384
    }

    /// Half kick v += ½a·dt, ω += ½α·dt; with `predict`, also the full-step velocity
    /// prediction the force laws use for damping and friction.
    fn kick(&mut self, half_dt: f64, predict: bool) {
        let par = self.parallel_stream();
        let sleep = self.sleep_now();
        let p = &mut self.particles;
        let k = KickIn {
            force: &p.force,
            torque: &p.torque,
            inv_mass: &p.inv_mass,
            inv_inertia: &p.inv_inertia,
            gravity: self.config.gravity,
            half_dt,
            asleep: sleep.map(|_| &p.asleep[..]),
        };
        if predict {
            integrate::kick_predict(&k, &mut p.vel, &mut p.omega, &mut p.vel_pred, par);
        } else {
            integrate::kick(&k, &mut p.vel, &mut p.omega, par);
        }
    }

    /// The sleep state machine after the second kick (see [`Sleep`]).
    fn settle_sleepers(&mut self) {
        let Some(sl) = self.sleep_now() else {
            return;
        };
        let par = self.parallel_stream();
        let p = &mut self.particles;
        let step = integrate::SleepStep {
            speed: sl.speed,
            steps: sl.steps,
            force_change: sl.force_change,
            balance: sl.balance,
            radius: &p.radius,
            mass: &p.mass,
            gravity: self.config.gravity,
            wake: &self.wake,
        };
        step.run(
            integrate::SleepState {
                vel: &mut p.vel,
                omega: &mut p.omega,
                vel_pred: &mut p.vel_pred,
                force: &mut p.force,
                torque: &mut p.torque,
                asleep: &mut p.asleep,
                quiet: &mut p.quiet,
                changed: &mut p.sleep_changed,
                reference: &mut p.sleep_ref,
                imbalance: &mut p.sleep_imbalance,
            },
            par,
        );
    }

    fn drift(&mut self, dt: f64) -> Result<f64, Diagnosis> {
        let par = self.parallel_stream();
        let p = &mut self.particles;
        let m = integrate::drift(&mut p.pos, &p.vel, &self.at_build, dt, par);
        if m == f64::INFINITY {
            return Err(self.non_finite_diagnosis());
        }
        Ok(m)
    }

    /// Forces of the state at time `t` (s) (the bodies' poses and velocities are taken there).
    fn compute_forces(&mut self, dt: f64, t: f64) -> Result<(), Diagnosis> {
        let par = self.parallel();
        let shifts = image_shifts(&self.config.domain);
        let sleep = self.sleep_now();
        let body_skin = self.body_skin();
        let p = &mut self.particles;
        let k = Kernel {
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
            dt,
            overlap_limit: self.config.max_overlap_fraction,
            geometry_overlap_limit: self.config.max_geometry_overlap_fraction,
            sleep: sleep.map(|sl| forces::SleepView {
                asleep: &p.asleep,
                changed: &p.sleep_changed,
                wake: &self.wake,
                speed2: sl.speed * sl.speed,
                // the step whose end checks the energy sees every contact's energy
                evaluate_all: self.config.energy_check_interval == 0
                    || (self.steps + 1).is_multiple_of(self.config.energy_check_interval),
            }),
        };
        let mut lap = Lap::start();
        let acc = forces::Accumulators {
            force: &mut p.force,
            torque: &mut p.torque,
            rolling: &mut p.rolling,
            elastic: &mut p.elastic,
        };
        let v = forces::pairs(&k, &mut self.neighbours, &mut self.far_pairs, acc, par);
        let acc = forces::Accumulators {
            force: &mut p.force,
            torque: &mut p.torque,
            rolling: &mut p.rolling,
            elastic: &mut p.elastic,
        };
        let prof = &mut self.profile;
        prof.pair_forces_s += lap.lap();
        let mut v = forces::walls(&k, &mut self.wall_contacts, &mut self.walls, acc, v);
        prof.walls_s += lap.lap();
        if !self.bodies.is_empty() {
            if self.body_contacts.skin == 0.0 {
                self.body_contacts.skin = body_skin;
            }
            let moving = 0.5 * self.skin;
            let built = self
                .body_contacts
                .update(&k, &p.id, &self.bodies, t, moving, par);
            if built > 0 {
                prof.body_candidates_s += lap.lap();
                prof.body_candidate_builds += built as u64;
            }
            let acc = forces::Accumulators {
                force: &mut p.force,
                torque: &mut p.torque,
                rolling: &mut p.rolling,
                elastic: &mut p.elastic,
            };
            v = crate::bodies::body_forces(
                &k,
                &mut self.bodies,
                &mut self.body_contacts,
                t,
                acc,
                v,
                par,
            );
            prof.body_forces_s += lap.lap();
        }
        let par_stream = par && p.len() >= 16_384;
        forces::clamp_rolling(
            &mut p.torque,
            &p.rolling,
            &p.omega,
            &p.inertia,
            dt,
            par_stream,
        );
        prof.integrate_s += lap.lap();
        if v.ratio > 0.0 {
            return Err(self.overlap_diagnosis(v));
        }
        Ok(())
    }

    /// Wraps positions, sorts particles spatially when due, bins them and rebuilds the
    /// particle and wall lists (histories carried over).
    /// `moved`: the largest displacement of a particle since the last rebuild (m), when known.
    fn rebuild(&mut self, moved: Option<f64>) -> Result<(), Diagnosis> {
        use rayon::prelude::*;
        self.refresh_tables();
        self.size_sleep_arrays();
        let domain = self.config.domain;
        let par = self.parallel();
        // The first particle (in slot order) that is not finite or outside the domain.
        let bad = |x: &DVec3| !x.is_finite() || !domain.contains(*x);
        let pos = &mut self.particles.pos;
        let first_bad = if par {
            pos.par_iter().with_min_len(4096).position_first(bad)
        } else {
            pos.iter().position(bad)
        };
        if let Some(i) = first_bad {
            // As a serial check-and-wrap pass would have left them.
            for x in &mut pos[..i] {
                *x = domain.wrap(*x);
            }
            let x = pos[i];
            if !x.is_finite() {
                return Err(self.non_finite_diagnosis());
            }
            return Err(self.diagnosis(
                Some(self.particles.id[i]),
                format!("particle left the domain at {x} (domain {} … {})", domain.lo, domain.hi),
                "enlarge the domain, close it with walls, or reduce the time step fraction if it was shot out by an overlap",
            ));
        }
        if domain.periodic.contains(&true) {
            if par {
                pos.par_iter_mut()
                    .with_min_len(4096)
                    .for_each(|x| *x = domain.wrap(*x));
            } else {
                pos.iter_mut().for_each(|x| *x = domain.wrap(*x));
            }
        }
        // Sorted at the second build (the particles as added, or as loaded from a saved bed,
        // need not be in any spatial order) and then every `sort_every` builds.
        let (every, k) = (self.config.sort_every as u64, self.rebuilds);
        let sorted = every > 0 && k > 0 && (k == 1 || k % every == 0);
        self.cells
            .fit(&self.particles.pos, self.config.domain.periodic, par);
        if sorted {
            self.cells.bin_with(&self.particles.pos, par);
            self.cells.tiled_order(&mut self.order);
            self.apply_order();
        }
        // Tool candidates refer to slots: rebuilt when the slots changed, else kept with the
        // distance particles may have moved since they were listed.
        match moved {
            Some(m) if !self.slots_changed => self.body_contacts.particles_rebuilt(m),
            _ => self.body_contacts.needs_build = true,
        }
        self.cells.bin_with(&self.particles.pos, par);
        let nm = self.materials.len();
        self.neighbours.build_with(
            &self.particles,
            &self.prev_index,
            &self.cells,
            &domain,
            &self.list_gap,
            nm,
            par,
        );
        self.wall_contacts.build_with(
            &self.particles,
            &self.prev_index,
            &self.walls,
            &self.wall_gap,
            nm,
            par,
        );
        self.at_build.clear();
        self.at_build.extend_from_slice(&self.particles.pos);
        for (k, s) in self.prev_index.iter_mut().enumerate() {
            *s = k as u32;
        }
        self.rebuilds += 1;
        self.stale_list = false;
        self.slots_changed = false;
        Ok(())
    }

    /// Reorders particles so that new slot k holds old slot `order[k]`, keeping `prev_index`
    /// pointing into the last neighbour list and `at_build` with its particle.
    fn apply_order(&mut self) {
        self.particles.gather(&self.order, &mut self.scratch);
        self.order_tmp.clear();
        self.order_tmp
            .extend(self.order.iter().map(|&k| self.prev_index[k as usize]));
        std::mem::swap(&mut self.prev_index, &mut self.order_tmp);
        self.scratch.v3.clear();
        self.scratch
            .v3
            .extend(self.order.iter().map(|&k| self.at_build[k as usize]));
        std::mem::swap(&mut self.at_build, &mut self.scratch.v3);
        self.stale_list = true;
        self.slots_changed = true;
    }

    fn mark_changed(&mut self) {
        self.stale_list = true;
        self.stale_forces = true;
        self.watch = EnergyWatch::default();
    }

    fn skin_value(&self) -> f64 {
        match self.config.skin {
            Some(s) => s,
            None => {
                let rmax = self.particles.radius.iter().copied().fold(0.0, f64::max);
                0.1 * 2.0 * rmax
            }
        }
    }

    /// Sizes the sleep state and the wake flags to the particles (allocates only when the
    /// particle count changed).
    fn size_sleep_arrays(&mut self) {
        let n = self.particles.len();
        self.particles.ensure_sleep_arrays();
        if self.wake.len() != n {
            self.wake = (0..n)
                .map(|_| std::sync::atomic::AtomicU8::new(0))
                .collect();
        }
    }

    /// Recomputes the radius-dependent tables and the cell grid after particles changed.
    fn refresh_tables(&mut self) {
        if !self.stale_tables {
            return;
        }
        let nm = self.materials.len();
        let rmax = self.particles.radius.iter().copied().fold(0.0, f64::max);
        self.skin = self.skin_value();
        self.reach.clear();
        self.bond_needed.clear();
        self.list_gap.clear();
        self.wall_gap.clear();
        let mut max_reach = 0.0f64;
        for a in 0..nm {
            for b in 0..nm {
                let law = self.materials.law(a, b);
                let r = law.range(0.5 * rmax);
                max_reach = max_reach.max(r);
                self.reach.push(r);
                self.bond_needed.push(matches!(
                    law.interaction().normal,
                    NormalModel::Jkr {
                        variant: JkrVariant::Hysteretic,
                        ..
                    }
                ));
                self.list_gap.push(r + self.skin);
                self.wall_gap.push(law.range(rmax) + self.skin);
            }
        }
        let size = 2.0 * rmax + max_reach + self.skin;
        // Cannot fail: `add_particle` refused radii that make a periodic axis too short.
        if size > 0.0
            && self
                .cells
                .configure(&self.config.domain, size, self.particles.len())
                .is_ok()
        {
            self.cell_size = size;
        }
        self.stale_tables = false;
    }
}

// ---- checks and diagnoses --------------------------------------------------------------------
impl World {
    /// Refuses a radius that would make a periodic axis shorter than 3 neighbour cells.
    fn check_cell_fit(&mut self, radius: f64) -> Result<(), DemError> {
        if radius <= self.r_max_added {
            return Ok(());
        }
        let rmax = radius;
        let skin = self.config.skin.unwrap_or(0.2 * rmax);
        let nm = self.materials.len();
        let mut reach = 0.0f64;
        for a in 0..nm {
            for b in 0..nm {
                reach = reach.max(self.materials.law(a, b).range(0.5 * rmax));
            }
        }
        let size = 2.0 * rmax + reach + skin;
        let len = self.config.domain.lengths();
        for a in 0..3 {
            if self.config.domain.periodic[a] && len[a] < 3.0 * size {
                return Err(DemError::out_of_range(
                    format!(
                        "particle.radius (periodic domain length along {} is {} m)",
                        ["x", "y", "z"][a],
                        len[a]
                    ),
                    radius,
                    format!("radii with 3 × (2 R_max + JKR range + skin) ≤ {} m", len[a]),
                ));
            }
        }
        self.r_max_added = radius;
        Ok(())
    }

    fn diagnosis(&self, particle_id: Option<u32>, cause: String, advice: &str) -> Diagnosis {
        Diagnosis {
            time: self.time,
            step: self.steps,
            particle_id,
            cause,
            advice: advice.to_string(),
        }
    }

    fn non_finite_diagnosis(&self) -> Diagnosis {
        let p = &self.particles;
        for i in 0..p.len() {
            let what = if !p.pos[i].is_finite() {
                "position"
            } else if !p.vel[i].is_finite() {
                "velocity"
            } else if !p.omega[i].is_finite() {
                "angular velocity"
            } else {
                continue;
            };
            return self.diagnosis(
                Some(p.id[i]),
                format!("{what} became NaN or infinite"),
                ADVICE_DT,
            );
        }
        self.diagnosis(None, "a position became NaN or infinite".into(), ADVICE_DT)
    }

    fn overlap_diagnosis(&self, v: Violation) -> Diagnosis {
        let with = match (v.wall, v.body) {
            (Some(w), _) => format!(" with wall '{}'", self.walls[w].name),
            (None, Some((b, q))) => format!(
                " with body '{}' part '{}'",
                self.bodies[b].name, self.bodies[b].parts[q].name
            ),
            (None, None) => " between particles".to_string(),
        };
        let limit = if v.body.is_some() {
            self.config.max_geometry_overlap_fraction
        } else {
            self.config.max_overlap_fraction
        };
        self.diagnosis(
            Some(self.particles.id[v.slot]),
            format!(
                "overlap{with} reached {:.3} of the radius, above the limit {}",
                v.ratio, limit
            ),
            ADVICE_OVERLAP,
        )
    }

    fn check_time_step(&mut self, dt: f64) -> Result<(), Diagnosis> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(self.diagnosis(
                None,
                format!("time step dt = {dt} s is not a positive number"),
                ADVICE_DT,
            ));
        }
        if let Some((r, id)) = self.rayleigh_time_step() {
            if dt > r {
                return Err(self.diagnosis(
                    Some(id),
                    format!("time step dt = {dt:.3e} s exceeds the Rayleigh time step {r:.3e} s of this (the smallest) particle"),
                    "reduce the time step fraction to at most 1 (5 % of the Rayleigh step is usual)",
                ));
            }
        }
        Ok(())
    }

    /// Without input of work the mechanical energy can only fall (damping, friction) up to the
    /// integration error; a growth beyond the tolerance is a blow-up (SPEC §8).
    fn check_energy(&mut self) -> Result<(), Diagnosis> {
        let every = self.config.energy_check_interval;
        if every == 0 || !self.steps.is_multiple_of(every) {
            return Ok(());
        }
        let e = self.energy();
        // Work the moving bodies did on the particles is input, not growth.
        let mech = e.mechanical() - self.body_work();
        if !mech.is_finite() {
            return Err(self.non_finite_diagnosis());
        }
        let p = &self.particles;
        let height = self.config.domain.lengths().z;
        let gscale = p.mass.iter().sum::<f64>() * self.config.gravity.length() * height;
        let w = &mut self.watch;
        match w.reference {
            None => {
                w.reference = Some(mech);
                w.min_mechanical = mech;
                w.max_kinetic = e.kinetic();
            }
            Some(_) => {
                let scale = w.max_kinetic.max(gscale).max(f64::MIN_POSITIVE);
                let growth = mech - w.min_mechanical;
                if growth > self.config.energy_growth_tolerance * scale {
                    // Name the fastest particle.
                    let (mut best, mut vmax) = (0usize, -1.0);
                    for i in 0..p.len() {
                        let v2 = p.vel[i].length_squared();
                        if v2 > vmax {
                            vmax = v2;
                            best = i;
                        }
                    }
                    let id = (!p.is_empty()).then(|| p.id[best]);
                    return Err(self.diagnosis(
                        id,
                        format!(
                            "mechanical energy grew by {growth:.3e} J without input (energy scale {scale:.3e} J); the fastest particle moves at {:.3e} m/s",
                            vmax.max(0.0).sqrt()
                        ),
                        ADVICE_DT,
                    ));
                }
                w.min_mechanical = w.min_mechanical.min(mech);
                w.max_kinetic = w.max_kinetic.max(e.kinetic());
            }
        }
        Ok(())
    }
}

// ---- sensors ---------------------------------------------------------------------------------
impl World {
    /// Every interacting contact (particle–particle, then particle–wall), evaluated from the
    /// current state on copies of the histories (the world is not changed). For sensors at save
    /// times, not for every step. Empty before the first step and right after particles were
    /// removed (until the next step rebuilds the lists).
    pub fn contacts(&self) -> Vec<ContactInfo> {
        if self.slots_changed || self.neighbours.offsets.len() != self.particles.len() + 1 {
            return Vec::new();
        }
        let shifts = image_shifts(&self.config.domain);
        let p = &self.particles;
        let k = Kernel {
            pos: &p.pos,
            vel: &p.vel,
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
            overlap_limit: f64::INFINITY,
            geometry_overlap_limit: f64::INFINITY,
            sleep: None,
        };
        let mut v = Violation::default();
        let l = &self.neighbours;
        if l.offsets.len() != p.len() + 1 {
            return Vec::new();
        }
        // rows in chunks, in parallel on the world's threads, concatenated in row order
        let rows = |r: std::ops::Range<usize>| {
            let mut out = Vec::new();
            let mut v = Violation::default();
            for i in r {
                for idx in l.offsets[i] as usize..l.offsets[i + 1] as usize {
                    let (j, img) = (l.js[idx] as usize, l.image[idx]);
                    let mut h: ContactHistory = l.history[idx];
                    if let Some(c) = k.pair(i, j, img, &mut h, &mut v) {
                        let d = p.pos[i] - p.pos[j] - shifts[img as usize];
                        out.push(ContactInfo {
                            slot_i: i,
                            id_i: p.id[i],
                            other: Other::Particle {
                                slot: j,
                                id: p.id[j],
                            },
                            force: c.force,
                            normal_force: c.normal_force,
                            overlap: p.radius[i] + p.radius[j] - d.length(),
                        });
                    }
                }
            }
            out
        };
        let n = p.len();
        let mut out = match &self.pool {
            Some(pool) if n >= 16_384 => pool.install(|| {
                use rayon::prelude::*;
                let chunk = 2048;
                (0..n.div_ceil(chunk))
                    .into_par_iter()
                    .map(|c| rows(c * chunk..((c + 1) * chunk).min(n)))
                    .collect::<Vec<_>>()
                    .concat()
            }),
            _ => rows(0..n),
        };
        let wc = &self.wall_contacts;
        for c in 0..wc.len() {
            let i = wc.particle[c] as usize;
            let w = wc.wall[c] as usize;
            let mut h = wc.history[c];
            if let Some((f, _)) = k.wall(i, w, &self.walls[w], &mut h, &mut v) {
                let gap = self.walls[w].probe(p.pos[i]).map_or(0.0, |(g, _)| g);
                out.push(ContactInfo {
                    slot_i: i,
                    id_i: p.id[i],
                    other: Other::Wall(w),
                    force: f.force,
                    normal_force: f.normal_force,
                    overlap: p.radius[i] - gap,
                });
            }
        }
        out
    }

    /// Largest overlap over the contacts as a fraction of the smaller radius (0 without contacts).
    pub fn max_overlap_ratio(&self) -> f64 {
        self.max_overlap_ratio_of(&self.contacts())
    }

    /// As [`World::max_overlap_ratio`], over `contacts` already taken from [`World::contacts`].
    pub fn max_overlap_ratio_of(&self, contacts: &[ContactInfo]) -> f64 {
        let p = &self.particles;
        contacts
            .iter()
            .map(|c| {
                let r = match c.other {
                    Other::Particle { slot, .. } => p.radius[c.slot_i].min(p.radius[slot]),
                    Other::Wall(_) => p.radius[c.slot_i],
                };
                c.overlap / r
            })
            .fold(0.0, f64::max)
    }

    /// Listed neighbour pairs as sorted (smaller id, larger id), for checks against brute force
    /// (empty while the lists are invalid, as for [`World::contacts`]).
    pub fn listed_pairs(&self) -> Vec<(u32, u32)> {
        if self.slots_changed || self.neighbours.offsets.len() != self.particles.len() + 1 {
            return Vec::new();
        }
        let p = &self.particles;
        let mut v: Vec<(u32, u32)> = self
            .neighbours
            .pairs()
            .map(|(i, j, _)| {
                let (a, b) = (p.id[i], p.id[j]);
                (a.min(b), a.max(b))
            })
            .collect();
        v.sort_unstable();
        v
    }

    /// Builds the neighbour structures now (normally done by the first step).
    pub fn build_neighbours(&mut self) -> Result<(), Diagnosis> {
        self.rebuild(None)
    }
}

/// The complete state of a [`World`] (SPEC §5 "checkpoints"): particles, walls, neighbour
/// lists with every contact history, time, step counters and the energy watch. Restoring it
/// and stepping on gives bit-identical results to an uninterrupted run (same thread count or
/// not: results do not depend on it). Serialise it with any serde format that round-trips f64
/// exactly (JSON via `serde_json`, bincode, …).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Checkpoint {
    pub config: WorldConfig,
    pub materials: Vec<tilth_contact::Material>,
    /// n×n interactions, row-major.
    pub interactions: Vec<tilth_contact::Interaction>,
    pub particles: Particles,
    pub walls: Vec<Wall>,
    neighbours: NeighbourList,
    wall_contacts: WallContacts,
    at_build: Vec<DVec3>,
    prev_index: Vec<u32>,
    pub time: f64,
    pub steps: u64,
    rebuilds: u64,
    next_id: u32,
    stale_list: bool,
    slots_changed: bool,
    stale_forces: bool,
    r_max_added: f64,
    watch: EnergyWatch,
    /// Body contact histories and work; the bodies themselves are added again after restore.
    #[serde(default)]
    bodies: crate::bodies::SavedBodies,
}

impl World {
    /// A copy of the complete state.
    pub fn checkpoint(&self) -> Checkpoint {
        let nm = self.materials.len();
        Checkpoint {
            config: self.config.clone(),
            materials: (0..nm).map(|k| *self.materials.material(k)).collect(),
            interactions: (0..nm * nm)
                .map(|k| *self.materials.interaction(k / nm, k % nm))
                .collect(),
            particles: self.particles.clone(),
            walls: self.walls.clone(),
            neighbours: self.neighbours.clone(),
            wall_contacts: self.wall_contacts.clone(),
            at_build: self.at_build.clone(),
            prev_index: self.prev_index.clone(),
            time: self.time,
            steps: self.steps,
            rebuilds: self.rebuilds,
            next_id: self.next_id,
            stale_list: self.stale_list,
            slots_changed: self.slots_changed,
            stale_forces: self.stale_forces,
            r_max_added: self.r_max_added,
            watch: self.watch,
            bodies: self.body_contacts.save(&self.bodies),
        }
    }

    /// Rebuilds a world from a checkpoint. `threads` may differ from the checkpoint's.
    pub fn restore(c: Checkpoint, threads: usize) -> Result<World, DemError> {
        let nm = c.materials.len();
        if c.interactions.len() != nm * nm {
            return Err(DemError::Invalid(format!(
                "checkpoint: {} interactions for {nm} materials (expected {})",
                c.interactions.len(),
                nm * nm
            )));
        }
        let mut pairs = Vec::new();
        for a in 0..nm {
            for b in a..nm {
                pairs.push(((a, b), c.interactions[a * nm + b]));
            }
        }
        let table = MaterialTable::new(&c.materials, &pairs)?;
        let mut config = c.config;
        config.threads = threads;
        let mut w = World::new(config, table)?;
        let n = c.particles.len();
        let mut particles = c.particles;
        particles.vel_pred = particles.vel.clone();
        particles.rolling = vec![DVec3::ZERO; particles.vel.len()];
        if particles.elastic.len() != n || c.at_build.len() != n || c.prev_index.len() != n {
            return Err(DemError::Invalid(
                "checkpoint: particle arrays of different lengths".into(),
            ));
        }
        w.particles = particles;
        w.walls = c.walls;
        w.neighbours = c.neighbours;
        w.wall_contacts = c.wall_contacts;
        w.at_build = c.at_build;
        w.prev_index = c.prev_index;
        w.time = c.time;
        w.steps = c.steps;
        w.rebuilds = c.rebuilds;
        w.next_id = c.next_id;
        w.stale_list = c.stale_list;
        w.slots_changed = c.slots_changed;
        w.stale_forces = c.stale_forces;
        w.r_max_added = c.r_max_added;
        w.watch = c.watch;
        w.body_contacts.load(c.bodies);
        w.stale_tables = true;
        w.refresh_tables();
        w.size_sleep_arrays();
        Ok(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tilth_contact::{Interaction, Material, NormalModel, RollingModel};

    #[test]
    fn energy_growth_without_input_is_diagnosed() {
        let m = Material {
            density: 2500.0,
            poisson: 0.25,
            shear_modulus: 1e8,
        };
        let inter = Interaction {
            restitution: 0.5,
            static_friction: 0.3,
            rolling_friction: 0.0,
            normal: NormalModel::Hertz,
            cohesion: None,
            rolling: RollingModel::None,
        };
        let d = Domain::new(DVec3::splat(-1.0), DVec3::splat(1.0), [false; 3]).unwrap();
        let mut c = WorldConfig::new(d);
        c.energy_check_interval = 10;
        let mut w = World::new(c, MaterialTable::single(m, inter).unwrap()).unwrap();
        for k in 0..5 {
            w.add_particle(DVec3::new(0.01 * k as f64, 0.0, 0.0), 0.002, 0)
                .unwrap();
        }
        let dt = w.time_step(0.1).unwrap().dt;
        w.run(dt, 50).unwrap(); // falling freely: kinetic energy grows, mechanical energy does not
                                // Energy put in behind the world's back (not through `particles_mut`, which counts as input).
                                // ½ m v² = 0.1 J against an energy scale Σ m g H = 8e-3 J (tolerance 0.5 of it).
        w.particles.vel[3] = DVec3::new(0.0, 50.0, 0.0);
        let e = w.run(dt, 20).unwrap_err();
        assert_eq!(e.particle_id, Some(3), "{e}");
        assert!(e.cause.contains("mechanical energy grew"), "{e}");
    }
}

//! The run loop (SPEC §1 item 1, §5, §8): scenario → world (bed made or loaded, zones tagged) →
//! loop { step; at each save time: sensors → time-series row, frame files } → summary.json.
//! Checkpoints (the world plus the loop's own state) are written atomically at an interval and at
//! the end; a resumed run continues bit-identically.
//!
//! Output directory layout:
//! - `scenario.toml` — the scenario as run; `bed.json` — the bed the run started from;
//! - `timeseries.csv` — one row per save time (SPEC §5 columns);
//! - `particles.pvd` + `frames/particles_NNNNNN.vtp` — ParaView frames;
//! - `pictures/` — side views at the picture times, time-series plots, the zone bar chart, and
//!   (`[output] animation`) `side_view.gif` from `animation/side_NNNNNN.png`, one per save;
//! - `checkpoint.json` — full state at the last checkpoint (`--resume` continues from it);
//!   `stopped_checkpoint.json` — the state a diagnosis stopped the run in; `summary.json` —
//!   responses, facts and provenance; `run.lock` while it runs.
//!
//! Before anything is written, [`crate::preflight`] checks everything the run will need (files,
//! sizes, costs), and [`crate::rundir::claim`] takes the directory: one run per directory.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use tilth_dem::bodies::BodyContact;
use tilth_dem::engine::LoadSum;
use tilth_dem::world::{Checkpoint, Other};
use tilth_dem::{DVec3, DemError, Diagnosis, EngineError, World};

use crate::bed::{self, Bed, BedError};
use crate::build;
use crate::output::{self, FrameSet, MeshFrame, OutputError, ParticleFrame, Summary, TimeSeries};
use crate::scenario::{ResponseRule, Scenario};
use crate::sensors::adhesion::{
    marked_mass, ClusterFinder, TOUCHES_FLOOR, TOUCHES_TOOL, TOUCHES_WALL,
};
use crate::zones::Zones;

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory (created).
    pub out_dir: PathBuf,
    /// Continue from `out_dir/checkpoint.json`.
    pub resume: bool,
    /// Stop after this many steps in this invocation (a checkpoint is written), for tests of
    /// interruption and for batch systems with wall-time limits.
    pub max_steps: Option<u64>,
    /// Replace the run already in `out_dir` (its files are removed first); without it (and
    /// without `resume`) a directory that is not empty is refused.
    pub overwrite: bool,
    /// Start even when the estimated run time is above [`crate::preflight::RUN_TIME_LIMIT_S`].
    pub yes: bool,
    /// The scenario file this run reads, if any (never removed from `out_dir`).
    pub scenario_file: Option<PathBuf>,
    /// The command line recorded in `summary.json` (empty: this process's arguments).
    pub command_line: Vec<String>,
    /// The git commit tilth was built from, when known, recorded in `summary.json`.
    pub git_commit: Option<String>,
}

/// Progress reported to the caller at every save time.
#[derive(Clone, Debug)]
pub struct Progress {
    pub time_s: f64,
    pub end_time_s: f64,
    pub steps: u64,
    pub total_steps: u64,
    pub adhered_mass_kg: f64,
    pub wall_s: f64,
}

/// Messages for the user (time step, bed report, warnings).
pub trait Observer {
    fn message(&mut self, text: &str);
    fn progress(&mut self, p: &Progress);
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Engine(#[from] DemError),
    #[error("{0}")]
    Bed(#[from] BedError),
    #[error("{0}")]
    Output(#[from] OutputError),
    /// The simulation blew up; a checkpoint of the last good save time was kept.
    #[error("{0}")]
    Stopped(Diagnosis),
    #[error("{0}")]
    Invalid(String),
}

/// A backend that failed (not a diagnosis of the simulation: that stops the run with its
/// checkpoint), as the run's error.
fn engine_failed(e: EngineError) -> RunError {
    match e {
        EngineError::Diagnosis(d) => RunError::Stopped(d),
        other => RunError::Invalid(other.to_string()),
    }
}

/// The loop's own state, saved with the world in a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct LoopState {
    /// Index of the next save (save k happens after k · save_every steps).
    next_save: u64,
    /// Wall time spent before this invocation (s).
    wall_before_s: f64,
    /// Where that wall time went, per stage (absent in checkpoints written before it was kept:
    /// the profile then covers the invocations since).
    #[serde(default)]
    profile_before: Option<output::RunProfile>,
    total_steps: u64,
    save_every: u64,
    /// Steps between sensor readings (`sensors.interval`); 0 in checkpoints written before it
    /// existed: the save interval.
    #[serde(default)]
    sample_every: u64,
    /// Index of the next reading (reading k happens after k · sample_every steps).
    #[serde(default)]
    next_sample: u64,
    /// Since when (s) the tools have stopped and the loose soil has been slower than the rest
    /// speed (see `ResponseRule::AtRest`).
    #[serde(default)]
    rest_since_s: Option<f64>,
    /// The last reading of the run has been written (at the end, or once at rest).
    #[serde(default)]
    final_done: bool,
    /// Start of the run's first invocation, seconds since the Unix epoch.
    #[serde(default)]
    started_unix_s: u64,
    /// The tools' total load (N) summed over the steps since the last reading, and their
    /// count: the next reading's mean load (a run stopped between readings resumes the sum).
    #[serde(default)]
    load_sum_n: [f64; 3],
    #[serde(default)]
    load_steps: u64,
}

/// The stage profile of the whole run: the earlier invocations' (`profile_before`) and this
/// one's so far (the study's stages in `now`, the engine's in the world).
fn whole_profile(
    state: &LoopState,
    now: &output::RunProfile,
    world: &tilth_dem::World,
) -> output::RunProfile {
    let mut p = state.profile_before.clone().unwrap_or_default();
    let mut this = now.clone();
    this.engine = *world.profile();
    p.add(&this);
    p
}

impl LoopState {
    fn sample_every(&self) -> u64 {
        if self.sample_every == 0 {
            self.save_every
        } else {
            self.sample_every
        }
    }
}

#[derive(Serialize, Deserialize)]
struct CheckpointFile {
    version: u32,
    scenario_name: String,
    /// The canonical scenario and its inputs' hashes (absent in checkpoints of older tilths).
    #[serde(default)]
    scenario: Option<crate::rundir::ScenarioRecord>,
    state: LoopState,
    world: Checkpoint,
}

/// What one invocation keeps for the whole run: the scenario's record (checkpoints carry it),
/// when it started, and the claim on the run directory (its lock, released at the end).
pub(crate) struct RunCtx {
    record: crate::rundir::ScenarioRecord,
    invocation_unix_s: u64,
    _claim: crate::rundir::Claim,
}

/// Everything fixed for the run.
struct Plan {
    dt: f64,
    rayleigh: f64,
    fraction: f64,
    zones: Zones,
    zone_names: Vec<String>,
    /// Global part index of (body, part), and the part and region names.
    part_index: Vec<Vec<usize>>,
    part_names: Vec<String>,
    region_names: Vec<String>,
    /// Steel surface area of each region over all parts and bodies (m², both faces of a plate).
    region_area: Vec<f64>,
    /// Per wall of the world, the flag a particle touching it gets: the bin's floor
    /// (`Wall::bin` names it `floor`) carries the bed; every other static surface is a wall.
    wall_flags: Vec<u8>,
    /// Body whose torque about its rotation axis is reported (the rotor), and that axis.
    rotor: Option<(usize, DVec3)>,
    shell_distance: f64,
    /// When the last tool motion ends (s): the tools are still from then on.
    motion_end_s: f64,
    /// Picture times still to draw (s) and the region shown.
    pictures: Vec<f64>,
    view: ((f64, f64), (f64, f64)),
    /// Heights (m) coloured purple and red in every side view: the bottom and the top of the
    /// view, so that the colour bar is the picture's height axis, the same in every picture of
    /// the run, and soil lifted or thrown above the bed is not painted in one end colour.
    height_scale: (f64, f64),
}

fn plan(s: &Scenario, world: &mut World) -> Result<Plan, RunError> {
    let ts = world.time_step(s.time.step_fraction)?;
    let mut part_index = Vec::new();
    let mut part_names: Vec<String> = Vec::new();
    let mut region_names: Vec<String> = Vec::new();
    let mut region_area: Vec<f64> = Vec::new();
    let mut rotor = None;
    for (b, body) in world.bodies().iter().enumerate() {
        let mut idx = Vec::new();
        for part in &body.parts {
            let k = match part_names.iter().position(|n| *n == part.name) {
                Some(k) => k,
                None => {
                    part_names.push(part.name.clone());
                    part_names.len() - 1
                }
            };
            idx.push(k);
            for (k, r) in part.mesh.region_names().iter().enumerate() {
                if r == "surface" {
                    continue;
                }
                let area = part.mesh.region_area(k as u16);
                match region_names.iter().position(|n| n == r) {
                    Some(j) => region_area[j] += area,
                    None => {
                        region_names.push(r.clone());
                        region_area.push(area);
                    }
                }
            }
        }
        part_index.push(idx);
        if rotor.is_none() {
            if let Some(seg) = body
                .schedule
                .segments()
                .iter()
                .find(|g| g.angular_velocity != DVec3::ZERO)
            {
                rotor = Some((b, seg.angular_velocity.normalize()));
            }
        }
    }
    let domain_top = world.config().domain.hi.z;
    // the highest a tool reaches over the run (m), sampled along its schedule: a tool lifted
    // clear of the bed stays in the pictures with the soil on it
    let tool_top = (0..=64)
        .map(|k| s.time.duration * k as f64 / 64.0)
        .flat_map(|t| {
            world
                .bodies()
                .iter()
                .map(move |b| crate::tools::extent_at(b, t).1.z)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let view = (
        (0.0, s.bin.size[0]),
        // tall enough for a tiller lifted out of the bed with the soil on it
        (
            0.0,
            domain_top
                .min((s.bin.size[2] * 5.0).max(tool_top + 0.02))
                .max(s.bin.size[2]),
        ),
    );
    let zones = match s.zones.layout.as_str() {
        "paper" => {
            let h = s.bed.as_ref().map_or(s.bin.size[2], |b| b.height);
            Zones::paper_grid(s.bin.size, h, 0.5 * h)
        }
        _ => Zones::default(),
    };
    let mut zones = zones;
    for b in &s.zones.boxes {
        zones.boxes.push(crate::zones::ZoneBox {
            name: b.name.clone(),
            min: b.min,
            max: b.max,
        });
    }
    let zone_names = zones.boxes.iter().map(|b| b.name.clone()).collect();
    let mut pictures = s.output.pictures.clone();
    pictures.sort_by(f64::total_cmp);
    let wall_flags = world
        .walls()
        .iter()
        .map(|w| {
            if w.name == "floor" {
                TOUCHES_FLOOR
            } else {
                TOUCHES_WALL
            }
        })
        .collect();
    Ok(Plan {
        wall_flags,
        dt: ts.dt,
        rayleigh: ts.rayleigh,
        fraction: ts.fraction,
        zones,
        zone_names,
        part_index,
        part_names,
        region_names,
        region_area,
        rotor,
        shell_distance: s.sensors.shell_distance,
        motion_end_s: crate::tools::motion_end_s(s),
        pictures,
        view,
        height_scale: view.1,
    })
}

/// Sensors at one save time.
struct Reading {
    adhered_mass: f64,
    contact_mass: f64,
    shell_mass: f64,
    /// Soil on the tool left out of `adhered_mass` because it also touches a wall, kg.
    wall_bridged_mass: f64,
    /// The tools' load along gravity over g, kg, from their load averaged over every step since
    /// the last reading (a balance's reading: a contact chattering from step to step, sampled
    /// every even number of steps, would otherwise always be caught in one phase).
    weighed_mass: f64,
    adhered_by_part: Vec<u64>,
    adhered_by_region: Vec<u64>,
    force: DVec3,
    torque_axis: f64,
    power: f64,
    adhered_by_zone: Vec<u64>,
    occupancy: Vec<u64>,
    kinetic: f64,
    contacts: usize,
    max_overlap_ratio: f64,
    /// Particles asleep (`[performance] sleep`; 0 without).
    asleep: usize,
    /// RMS speed of the adhered and airborne soil, m/s (0 when there is none): the soil whose
    /// motion can still change the response (see `ResponseRule::AtRest`).
    loose_speed: f64,
    adhered: Vec<bool>,
}

/// The sensors now. `tool_contacts`: the particles touching a tool at the last force
/// evaluation ([`tilth_dem::Engine::body_contacts`]); `mean_load`: the tools' total load (N)
/// averaged over the steps since the last reading, `None` before the first step (then the
/// present load is used).
fn read_sensors(
    world: &World,
    tool_contacts: &[BodyContact],
    plan: &Plan,
    finder: &mut ClusterFinder,
    mean_load: Option<DVec3>,
) -> Reading {
    let p = world.particles();
    let n = p.len();
    let mut flags = vec![0u8; n];
    let contacts = world.contacts();
    let mut edges = Vec::new();
    for c in &contacts {
        if c.normal_force == 0.0 {
            continue;
        }
        match c.other {
            Other::Particle { slot, .. } => edges.push((c.slot_i as u32, slot as u32)),
            Other::Wall(w) => flags[c.slot_i] |= plan.wall_flags[w],
        }
    }
    for c in tool_contacts {
        if c.normal_force != 0.0 {
            flags[c.slot] |= TOUCHES_TOOL;
        }
    }
    let mut adhered = Vec::new();
    finder.adhered(&flags, edges.iter().copied(), &mut adhered);
    let mut loose = Vec::new();
    finder.airborne(&mut loose);
    let mut bridged = Vec::new();
    finder.wall_bridged(&mut bridged);
    let (mut m_loose, mut mv2) = (0.0, 0.0);
    for i in 0..n {
        if adhered[i] || loose[i] {
            m_loose += p.mass[i];
            mv2 += p.mass[i] * p.vel[i].length_squared();
        }
    }
    let loose_speed = if m_loose > 0.0 {
        (mv2 / m_loose).sqrt()
    } else {
        0.0
    };
    let touching: Vec<bool> = flags.iter().map(|f| f & TOUCHES_TOOL != 0).collect();
    let mut adhered_by_zone = vec![0u64; plan.zones.boxes.len()];
    for (&z, _) in p.zone.iter().zip(&adhered).filter(|(_, &a)| a) {
        let z = z as usize;
        if z > 0 && z <= adhered_by_zone.len() {
            adhered_by_zone[z - 1] += 1;
        }
    }
    // Attribution to the nearest part and region, and the shell (surface within d of a tool).
    let t = world.time();
    let poses: Vec<_> = world.bodies().iter().map(|b| b.pose_at(t)).collect();
    // Each part's box once per reading (a pass over its vertices), not once per particle.
    let boxes: Vec<Vec<_>> = world
        .bodies()
        .iter()
        .map(|b| b.parts.iter().map(|q| q.mesh.bounding_box()).collect())
        .collect();
    let mut adhered_by_part = vec![0u64; plan.part_names.len()];
    let mut adhered_by_region = vec![0u64; plan.region_names.len()];
    let mut in_shell = vec![false; n];
    // the nearest part of each particle, in parallel on the world's threads (independent per
    // particle; counted below in slot order)
    let nearest_part = |i: usize| {
        let r = p.radius[i];
        // adhered particles can sit several layers away from the surface they stick to
        let reach = if adhered[i] {
            r + 20.0 * r
        } else {
            r + plan.shell_distance
        };
        let mut best: Option<(f64, usize, usize, u32)> = None;
        for (b, body) in world.bodies().iter().enumerate() {
            let x = poses[b].inverse_transform_point(p.pos[i]);
            for (q, part) in body.parts.iter().enumerate() {
                let bb = boxes[b][q];
                if x.cmplt(bb.min - DVec3::splat(reach)).any()
                    || x.cmpgt(bb.max + DVec3::splat(reach)).any()
                {
                    continue;
                }
                if let Some(c) = part.mesh.nearest(x, reach) {
                    if best.is_none_or(|(d, ..)| c.distance < d) {
                        best = Some((c.distance, b, q, c.triangle));
                    }
                }
            }
        }
        best
    };
    let nearest: Vec<Option<(f64, usize, usize, u32)>> = world.install(|| {
        use rayon::prelude::*;
        (0..n)
            .into_par_iter()
            .with_min_len(1024)
            .map(nearest_part)
            .collect()
    });
    for (i, best) in nearest.into_iter().enumerate() {
        let r = p.radius[i];
        if let Some((d, b, q, tri)) = best {
            in_shell[i] = d - r <= plan.shell_distance;
            if adhered[i] {
                adhered_by_part[plan.part_index[b][q]] += 1;
                let mesh = &world.bodies()[b].parts[q].mesh;
                let region = &mesh.region_names()[mesh.regions()[tri as usize] as usize];
                if let Some(k) = plan.region_names.iter().position(|n| n == region) {
                    adhered_by_region[k] += 1;
                }
            }
        }
    }
    let mut occupancy = Vec::new();
    plan.zones
        .occupancy(p.pos.iter().map(|x| x.to_array()), &mut occupancy);
    let force: DVec3 = world.bodies().iter().map(|b| b.force()).sum();
    let g = world.config().gravity;
    let weighed_mass = if g.length_squared() > 0.0 {
        mean_load.unwrap_or(force).dot(g) / g.length_squared()
    } else {
        0.0
    };
    let torque_axis = plan
        .rotor
        .map_or(0.0, |(b, axis)| world.bodies()[b].torque().dot(axis));
    let power = world.bodies().iter().map(|b| b.power()).sum();
    Reading {
        adhered_mass: marked_mass(&p.mass, &adhered),
        contact_mass: marked_mass(&p.mass, &touching),
        shell_mass: marked_mass(&p.mass, &in_shell),
        wall_bridged_mass: marked_mass(&p.mass, &bridged),
        weighed_mass,
        adhered_by_part,
        adhered_by_region,
        force,
        torque_axis,
        power,
        adhered_by_zone,
        occupancy,
        kinetic: world.energy().kinetic(),
        contacts: contacts.iter().filter(|c| c.normal_force != 0.0).count(),
        max_overlap_ratio: world.max_overlap_ratio_of(&contacts),
        asleep: p.asleep_count(),
        loose_speed,
        adhered,
    }
}

fn columns(plan: &Plan) -> Vec<String> {
    fn names(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }
    output::standard_columns(
        &names(&plan.part_names),
        &names(&plan.region_names),
        &names(&plan.zone_names),
    )
}

fn row(world: &World, r: &Reading) -> Vec<f64> {
    let mut v = vec![world.time(), r.adhered_mass, r.contact_mass, r.shell_mass];
    v.extend(r.adhered_by_part.iter().map(|&c| c as f64));
    v.extend(r.adhered_by_region.iter().map(|&c| c as f64));
    v.extend(r.adhered_by_zone.iter().map(|&c| c as f64));
    v.extend(r.occupancy.iter().map(|&c| c as f64));
    v.extend([r.force.x, r.force.y, r.force.z, r.torque_axis, r.power]);
    v.extend([
        r.kinetic,
        r.contacts as f64,
        r.max_overlap_ratio,
        r.asleep as f64,
        r.loose_speed,
        r.wall_bridged_mass,
        r.weighed_mass,
    ]);
    v
}

/// The particle arrays in the form the writers take (ids widened, vectors as arrays).
struct ParticleArrays {
    ids: Vec<u64>,
    pos: Vec<[f64; 3]>,
    vel: Vec<[f64; 3]>,
    /// Angular velocity (rad/s), contact force (N, gravity excluded) and contact torque about
    /// the centre (N m) of the last force evaluation.
    dynamics: [Vec<[f64; 3]>; 3],
}

/// Names of [`ParticleArrays::dynamics`] in the VTK frames.
const DYNAMICS_ARRAYS: [&str; 3] = ["angular_velocity", "contact_force", "contact_torque"];

impl ParticleArrays {
    fn of(world: &World) -> Self {
        let p = world.particles();
        let arr = |v: &[DVec3]| v.iter().map(|x| x.to_array()).collect::<Vec<_>>();
        ParticleArrays {
            ids: p.id.iter().map(|&i| i as u64).collect(),
            pos: arr(&p.pos),
            vel: arr(&p.vel),
            dynamics: [arr(&p.omega), arr(&p.force), arr(&p.torque)],
        }
    }

    /// The frame of these arrays (without the dynamics), with the world's radii and zones and
    /// the adhered flags of `r`.
    fn frame<'a>(&'a self, world: &'a World, r: &'a Reading) -> ParticleFrame<'a> {
        let p = world.particles();
        ParticleFrame {
            ids: &self.ids,
            positions: &self.pos,
            velocities: &self.vel,
            radii: &p.radius,
            zone: &p.zone,
            adhered: &r.adhered,
            ..Default::default()
        }
    }
}

/// The slab export (SPEC §5, the paper's Geometry Bin) of the particles in box `b`.
fn slab(
    world: &World,
    r: &Reading,
    b: &crate::scenario::ZoneBoxSpec,
    path: &Path,
) -> Result<usize, OutputError> {
    let bx = output::SlabBox {
        min: b.min,
        max: b.max,
    };
    output::write_slab(path, &bx, &ParticleArrays::of(world).frame(world, r))
}

fn frame(world: &World, r: &Reading, frames: &mut FrameSet) -> Result<(), OutputError> {
    let arrays = ParticleArrays::of(world);
    let vectors: Vec<(&str, &[[f64; 3]])> = DYNAMICS_ARRAYS
        .iter()
        .zip(&arrays.dynamics)
        .map(|(n, a)| (*n, a.as_slice()))
        .collect();
    let f = ParticleFrame {
        extra_vectors: &vectors,
        ..arrays.frame(world, r)
    };
    let t = world.time();
    let mut posed = Vec::new();
    for b in world.bodies() {
        let pose = b.pose_at(t);
        for part in &b.parts {
            let v: Vec<[f64; 3]> = part
                .mesh
                .vertices()
                .iter()
                .map(|x| pose.transform_point(*x).to_array())
                .collect();
            let f: Vec<[f64; 3]> = part.triangle_force.iter().map(|x| x.to_array()).collect();
            posed.push((part.name.clone(), v, f, part));
        }
    }
    let meshes: Vec<MeshFrame> = posed
        .iter()
        .map(|(name, v, f, part)| MeshFrame {
            name,
            vertices: v,
            triangles: part.mesh.triangles(),
            region: Some(part.mesh.regions()),
            force: (f.len() == part.mesh.triangle_count()).then_some(f.as_slice()),
        })
        .collect();
    frames.write_frame(t, &f, &meshes)?;
    Ok(())
}

fn write_checkpoint(
    dir: &Path,
    s: &Scenario,
    record: &crate::rundir::ScenarioRecord,
    world: &World,
    state: &LoopState,
) -> Result<(), RunError> {
    write_checkpoint_as(dir, "checkpoint.json", s, record, world, state)
}

/// A checkpoint under another name (`stopped_checkpoint.json`: the state a diagnosis stopped
/// in, for inspection; `--resume` uses `checkpoint.json`, the last good one).
fn write_checkpoint_as(
    dir: &Path,
    name: &str,
    s: &Scenario,
    record: &crate::rundir::ScenarioRecord,
    world: &World,
    state: &LoopState,
) -> Result<(), RunError> {
    let file = CheckpointFile {
        version: 1,
        scenario_name: s.name.clone(),
        scenario: Some(record.clone()),
        state: state.clone(),
        world: world.checkpoint(),
    };
    let path = dir.join(name);
    output::write_atomic(&path, |w| {
        serde_json::to_writer(&mut *w, &file).map_err(std::io::Error::other)
    })?;
    Ok(())
}

/// Add the scenario's tools to the world as moving bodies.
fn add_tools(s: &Scenario, world: &mut World) -> Result<(), RunError> {
    let tools = crate::tools::build(s).map_err(|e| RunError::Invalid(e.to_string()))?;
    for mut b in tools.bodies {
        // per-triangle forces go into the ParaView frames of the tool
        b.record_triangle_forces = s.output.vtk;
        world.add_body(b)?;
    }
    Ok(())
}

/// Build the starting world of a fresh run: bed (loaded or made and saved), explicit
/// particles, zone-of-origin tags.
fn fresh_world(s: &Scenario, dir: &Path, obs: &mut dyn Observer) -> Result<World, RunError> {
    let mut world = build::world(s)?;
    if let Some(spec) = &s.bed {
        let bed = match &spec.file {
            Some(f) => {
                let b = Bed::load(Path::new(f))?;
                b.check_fits(s)?;
                b
            }
            None => {
                obs.message("making the soil bed (insert, settle, consolidate, trim) …");
                bed::make(s, bed::SettleFriction::Auto)?
            }
        };
        let r = &bed.report;
        obs.message(&format!(
            "bed: {} particles, {}, coordination number {:.2}, {}",
            r.particles,
            r.density_text(),
            r.coordination_number,
            r.packing_text()
        ));
        for w in &r.warnings {
            obs.message(&format!("warning: {w}"));
        }
        bed.save(&dir.join("bed.json"))?;
        let bed = crate::relax::relax(s, &bed, obs)?;
        bed.add_to(&mut world, build::material_index(s, &spec.material))?;
    }
    add_tools(s, &mut world)?;
    Ok(world)
}

/// Run a scenario into `opts.out_dir`; returns the summary (also written as `summary.json`).
pub fn run(s: &Scenario, opts: &RunOptions, obs: &mut dyn Observer) -> Result<Summary, RunError> {
    let dir = &opts.out_dir;
    // Everything the run needs is checked before anything is written.
    let record = crate::preflight::before_run(s, opts, obs)?;
    let claim = crate::rundir::claim(
        dir,
        crate::preflight::dir_mode(opts)?,
        opts.scenario_file.as_deref(),
        "tilth run",
    )
    .map_err(RunError::Invalid)?;
    for m in &claim.messages {
        obs.message(m);
    }
    let ctx = RunCtx {
        record,
        invocation_unix_s: crate::rundir::now_unix_s(),
        _claim: claim,
    };
    let mut started = Instant::now();
    let (mut world, mut state, mut series, mut frames);
    if opts.resume {
        let path = dir.join("checkpoint.json");
        let text = std::fs::read(&path).map_err(|e| {
            RunError::Invalid(format!("--resume: cannot read {}: {e}", path.display()))
        })?;
        let file: CheckpointFile = serde_json::from_slice(&text).map_err(|e| {
            RunError::Invalid(format!(
                "--resume: {} is not a checkpoint: {e}",
                path.display()
            ))
        })?;
        if file.scenario_name != s.name {
            return Err(RunError::Invalid(format!(
                "--resume: the checkpoint is of scenario {:?}, not {:?}",
                file.scenario_name, s.name
            )));
        }
        crate::preflight::check_resume(file.scenario.as_ref(), &ctx.record, &path, obs)?;
        world = World::restore(file.world, s.threads)?;
        add_tools(s, &mut world)?;
        state = file.state;
        let t = world.time();
        let mut p = plan(s, &mut world)?;
        // the pictures of the saves up to t are drawn (each at the save nearest its time)
        let half_save = 0.5 * state.save_every as f64 * p.dt;
        p.pictures.retain(|&tp| tp > t + half_save);
        series = TimeSeries::resume(dir.join("timeseries.csv"), &columns(&p), t)?;
        frames = if s.output.vtk {
            Some(FrameSet::resume(dir, t)?)
        } else {
            None
        };
        return run_loop(
            s,
            opts,
            &ctx,
            obs,
            world,
            &mut state,
            p,
            &mut series,
            frames.as_mut(),
            started,
        );
    }
    let text = toml::to_string(s).map_err(|e| RunError::Invalid(e.to_string()))?;
    output::write_atomic_bytes(&dir.join("scenario.toml"), text.as_bytes())?;
    world = fresh_world(s, dir, obs)?;
    // wall time and particle-steps/s measure the simulation, not the making of the bed
    obs.message(&format!(
        "set-up (bed, tools) took {:.1} s",
        started.elapsed().as_secs_f64()
    ));
    started = Instant::now();
    let p = plan(s, &mut world)?;
    obs.message(&format!(
        "time step {:.4e} s = {:.3} × Rayleigh step {:.4e} s",
        p.dt, p.fraction, p.rayleigh
    ));
    if p.fraction > 0.4 {
        obs.message("warning: a time step above 0.4 of the Rayleigh step may be unstable");
    }
    if let Some(w) = crate::stability::jkr_step_warning(s, &world, p.dt, p.rayleigh) {
        obs.message(&w);
    }
    // zone of origin at the start of tillage
    {
        let parts = world.particles_mut();
        for i in 0..parts.pos.len() {
            parts.zone[i] = p.zones.tag_of(parts.pos[i].to_array());
        }
    }
    // frames at the multiple of the reading interval nearest to the save interval, so that
    // both lie on one grid of steps
    let sample_every =
        ((s.sensors.interval.unwrap_or(s.time.save_interval) / p.dt).round() as u64).max(1);
    let save_every = sample_every
        * ((s.time.save_interval / (sample_every as f64 * p.dt)).round() as u64).max(1);
    let total_steps = (s.time.duration / p.dt).ceil() as u64;
    state = LoopState {
        next_save: 0,
        wall_before_s: 0.0,
        profile_before: None,
        total_steps,
        save_every,
        sample_every,
        next_sample: 0,
        rest_since_s: None,
        final_done: false,
        started_unix_s: ctx.invocation_unix_s,
        load_sum_n: [0.0; 3],
        load_steps: 0,
    };
    series = TimeSeries::create(dir.join("timeseries.csv"), &columns(&p))?;
    frames = if s.output.vtk {
        Some(FrameSet::create(dir)?)
    } else {
        None
    };
    run_loop(
        s,
        opts,
        &ctx,
        obs,
        world,
        &mut state,
        p,
        &mut series,
        frames.as_mut(),
        started,
    )
}

/// The frame and the pictures due at a save (`last`: the run's final save, which also draws the
/// pictures asked for later than the run went).
#[allow(clippy::too_many_arguments)]
fn save_outputs(
    world: &World,
    r: &Reading,
    plan: &mut Plan,
    s: &Scenario,
    dir: &Path,
    frames: Option<&mut FrameSet>,
    save_index: u64,
    last: bool,
) -> Result<(), RunError> {
    if let Some(f) = frames {
        frame(world, r, f)?;
    }
    let pics = dir.join("pictures");
    if s.output.animation {
        crate::pictures::animation_frame(&pics, save_index, world, plan.view, plan.height_scale)
            .map_err(|e| RunError::Invalid(e.to_string()))?;
    }
    // pictures at the save time nearest to each requested time
    let now = world.time();
    let half_save = 0.5 * (s.time.save_interval).max(plan.dt);
    let mut draw = false;
    while plan
        .pictures
        .first()
        .is_some_and(|&tp| last || tp <= now + half_save)
    {
        plan.pictures.remove(0);
        draw = true;
    }
    if draw {
        std::fs::create_dir_all(&pics)
            .map_err(|e| RunError::Invalid(format!("{}: {e}", pics.display())))?;
        let f = pics.join(format!("side_t{now:.3}s.png"));
        crate::pictures::side_view(&f, world, plan.view, plan.height_scale)
            .map_err(|e| RunError::Invalid(e.to_string()))?;
        if let Some(b) = &s.output.slab {
            slab(world, r, b, &dir.join(format!("slab_t{now:.3}s.csv")))?;
        }
    }
    Ok(())
}

/// The response by the scenario's rule (`[sensors.response]`) and how it was read: the
/// record and the (adhered, contact, shell, weighed) masses in kg. The breakdowns stay those of
/// the last reading `r` at time `t` (s).
///
/// The weighed mass is what a balance holding the tools reads: the soil's force on the tools
/// along gravity over g, m = F·ĝ / |g|, each reading's load averaged over the steps since the
/// one before, and the readings averaged over the final window whatever the rule (a force rings
/// with the contacts' vibration). At rest it is the
/// mass the tools carry — the whole of a clod hanging from them, the share of one that also
/// leans on a wall or on the bed — so, unlike the cluster rule, it does not drop a clod that
/// touches static geometry. It means that only once the tools are out of the bed and the soil
/// is at rest; 0 without gravity.
fn read_response(
    s: &Scenario,
    state: &LoopState,
    t: f64,
    r: &Reading,
    series: &Path,
) -> Result<(output::ResponseRecord, [f64; 4]), RunError> {
    let spec = s.sensors.response;
    let last = [r.adhered_mass, r.contact_mass, r.shell_mass];
    let table = output::read_time_series(series)?;
    let col = |name: &str| {
        table
            .column(name)
            .ok_or_else(|| RunError::Invalid(format!("{}: no column {name}", series.display())))
    };
    let (ct, cols) = (
        col("time_s")?,
        [
            col("adhered_mass_kg")?,
            col("contact_mass_kg")?,
            col("shell_mass_kg")?,
        ],
    );
    // the readings of the final window (up to t: a resumed series holds nothing later)
    let window: Vec<&Vec<f64>> = table
        .rows
        .iter()
        .filter(|row| row[ct] >= t - spec.window - 1e-9 && row[ct] <= t + 1e-9)
        .collect();
    let drift = match (window.first(), window.last()) {
        (Some(a), Some(b)) => b[cols[0]] - a[cols[0]],
        _ => 0.0,
    };
    let mean = |c: usize| window.iter().map(|row| row[c]).sum::<f64>() / window.len() as f64;
    // (a series written before the column existed: the last reading's)
    let weighed = match table.column("weighed_mass_kg") {
        Some(c) if !window.is_empty() => mean(c),
        _ => r.weighed_mass,
    };
    let (masses, readings) = match spec.rule {
        ResponseRule::FinalMean if !window.is_empty() => (
            [mean(cols[0]), mean(cols[1]), mean(cols[2]), weighed],
            window.len() as u64,
        ),
        _ => ([last[0], last[1], last[2], weighed], 1),
    };
    let at_rest = state
        .rest_since_s
        .is_some_and(|t0| t - t0 >= spec.rest_time - 1e-9);
    let rule = match spec.rule {
        ResponseRule::End => "end",
        ResponseRule::FinalMean => "final_mean",
        ResponseRule::AtRest => "at_rest",
    };
    let record = output::ResponseRecord {
        rule: rule.into(),
        read_at_s: t,
        window_s: spec.window,
        readings,
        at_rest,
        rest_since_s: state.rest_since_s,
        rest_speed_m_s: spec.rest_speed,
        rest_time_s: spec.rest_time,
        loose_speed_m_s: r.loose_speed,
        adhered_mass_drift_kg: drift,
    };
    Ok((record, masses))
}

/// The tillage loop: the world on its engine (`[performance] backend`, [`crate::backend`]:
/// the CPU [`World`] itself, or the GPU backend's), advanced in chunks up to the next reading
/// or save with the tools' load summed step by step on the engine
/// ([`tilth_dem::Engine::run_summing_loads`]); the state is read from the engine
/// ([`tilth_dem::Engine::world`], a transfer on a device) only at readings, saves,
/// checkpoints and the end.
#[allow(clippy::too_many_arguments)]
fn run_loop(
    s: &Scenario,
    opts: &RunOptions,
    ctx: &RunCtx,
    obs: &mut dyn Observer,
    mut world: World,
    state: &mut LoopState,
    mut plan: Plan,
    series: &mut TimeSeries,
    mut frames: Option<&mut FrameSet>,
    started: Instant,
) -> Result<Summary, RunError> {
    let dir = &opts.out_dir;
    let mut finder = ClusterFinder::default();
    let checkpoint_every = s
        .time
        .checkpoint_interval
        .map(|c| ((c / plan.dt).round() as u64).max(1))
        .unwrap_or(u64::MAX);
    let steps_at_start = world.steps();
    let mut end = state.total_steps;
    let mut last_reading = None;
    let mut stopped = None;
    let mut last_checkpoint = world.steps();
    world.reset_profile();
    let mut profile = output::RunProfile::default();
    let rule = s.sensors.response;
    let sample_every = state.sample_every();
    // the forces of the state at the start, so that the first reading measures the loads
    if let Err(d) = world.prepare(plan.dt) {
        stopped = Some(d);
    }
    // the engine of the tillage (a world that did not prepare is diagnosed on the CPU)
    let backend = if stopped.is_some() {
        crate::backend::Backend::Cpu
    } else {
        s.performance.backend
    };
    let (mut engine, note) =
        crate::backend::engine_noted(world, backend, "tillage").map_err(engine_failed)?;
    obs.message(&note);
    // the steps made so far, kept here so that the loop needs no transfer to know them
    let mut steps = steps_at_start;
    loop {
        if stopped.is_some() {
            break;
        }
        // Resumed from the checkpoint written at the end (killed before the summary): the last
        // reading is in the time series already; read the sensors for the summary only.
        let final_saved = state.final_done
            || (state.next_save > 0 && (state.next_save - 1) * state.save_every >= end);
        if final_saved && steps >= end {
            let tool_contacts = engine.body_contacts().map_err(engine_failed)?;
            let world = engine.world().map_err(engine_failed)?;
            last_reading = Some(read_sensors(
                world,
                &tool_contacts,
                &plan,
                &mut finder,
                None,
            ));
            break;
        }
        // Save k (frames) happens after k · save_every steps, reading k after k · sample_every;
        // every save reads the sensors too, and the last of both is at the end of the run.
        let now = steps;
        let save_step = (state.next_save * state.save_every).min(end);
        let sample_step = (state.next_sample * sample_every).min(end);
        if now == save_step || now == sample_step {
            let t0 = Instant::now();
            let mean_load = (state.load_steps > 0)
                .then(|| DVec3::from_array(state.load_sum_n) / state.load_steps as f64);
            (state.load_sum_n, state.load_steps) = ([0.0; 3], 0);
            let tool_contacts = engine.body_contacts().map_err(engine_failed)?;
            let world = engine.world().map_err(engine_failed)?;
            let r = read_sensors(world, &tool_contacts, &plan, &mut finder, mean_load);
            let t1 = Instant::now();
            profile.sensors_s += (t1 - t0).as_secs_f64();
            series.append(&row(world, &r))?;
            while state.next_sample * sample_every <= now {
                state.next_sample += 1;
            }
            // the soil on and around the tools at rest, once they have stopped
            let t = world.time();
            if t >= plan.motion_end_s - 0.5 * plan.dt && r.loose_speed < rule.rest_speed {
                state.rest_since_s.get_or_insert(t);
            } else {
                state.rest_since_s = None;
            }
            let rested = rule.rule == ResponseRule::AtRest
                && state
                    .rest_since_s
                    .is_some_and(|t0| t - t0 >= rule.rest_time - 0.5 * plan.dt);
            if rested && now < end {
                // the response is read: the run ends here
                end = now;
                state.total_steps = now;
                obs.message(&format!(
                    "the soil on the tools has been at rest since t = {:.4} s: the response is read at t = {t:.4} s",
                    state.rest_since_s.unwrap_or(t)
                ));
            }
            if now == save_step || now >= end {
                save_outputs(
                    world,
                    &r,
                    &mut plan,
                    s,
                    dir,
                    frames.as_deref_mut(),
                    state.next_save,
                    now >= end,
                )?;
                obs.progress(&Progress {
                    time_s: world.time(),
                    end_time_s: end as f64 * plan.dt,
                    steps: world.steps(),
                    total_steps: end,
                    adhered_mass_kg: r.adhered_mass,
                    wall_s: state.wall_before_s + started.elapsed().as_secs_f64(),
                });
                // the final reading is a save too (frame, animation), also when the soil came
                // to rest between two save times
                state.next_save += 1;
            }
            last_reading = Some(r);
            if now >= end {
                state.final_done = true;
                profile.output_s += t1.elapsed().as_secs_f64();
                break;
            }
            // Checkpoints only right after a reading, so that a resumed run never repeats a row.
            if world.steps() - last_checkpoint >= checkpoint_every {
                let mut st = state.clone();
                st.wall_before_s += started.elapsed().as_secs_f64();
                st.profile_before = Some(whole_profile(state, &profile, world));
                write_checkpoint(dir, s, &ctx.record, world, &st)?;
                last_checkpoint = world.steps();
            }
            profile.output_s += t1.elapsed().as_secs_f64();
        }
        let next = (state.next_save * state.save_every)
            .min(state.next_sample * sample_every)
            .min(end);
        let mut chunk = next - steps;
        if let Some(m) = opts.max_steps {
            let done = steps - steps_at_start;
            if done >= m {
                break;
            }
            chunk = chunk.min(m - done);
        }
        // the chunk on the engine, the tools' load summed step by step for the next reading
        let mut loads = LoadSum {
            force: DVec3::from_array(state.load_sum_n),
            steps: state.load_steps,
        };
        let ran = engine.run_summing_loads(plan.dt, chunk, &mut loads);
        state.load_sum_n = loads.force.to_array();
        state.load_steps = loads.steps;
        match ran {
            Ok(()) => steps += chunk,
            Err(EngineError::Diagnosis(d)) => stopped = Some(d),
            Err(e) => return Err(engine_failed(e)),
        }
    }
    let world = engine.world().map_err(engine_failed)?;
    let wall = state.wall_before_s + started.elapsed().as_secs_f64();
    let finished = world.steps() >= end && stopped.is_none();
    let whole = whole_profile(state, &profile, world);
    let mut st = state.clone();
    st.wall_before_s = wall;
    st.profile_before = Some(whole.clone());
    if stopped.is_none() {
        write_checkpoint(dir, s, &ctx.record, world, &st)?;
    } else {
        write_checkpoint_as(dir, "stopped_checkpoint.json", s, &ctx.record, world, &st)?;
    }
    let mut summary = Summary::new();
    summary.seed = s.seed;
    summary.dt_s = plan.dt;
    summary.dt_fraction_of_rayleigh = plan.fraction;
    summary.rayleigh_dt_s = plan.rayleigh;
    summary.steps = world.steps();
    summary.simulated_time_s = world.time();
    summary.particles = world.particles().len() as u64;
    summary.wall_time_s = wall;
    summary.particle_steps_per_s =
        output::particle_steps_per_s(summary.particles, summary.steps, wall);
    summary.finished = finished;
    summary.stopped_by = stopped.as_ref().map(|d| d.to_string());
    summary.parameters = crate::preflight::summary_parameters(s)?;
    summary.provenance = crate::preflight::provenance(
        s,
        opts,
        &ctx.record,
        state.started_unix_s,
        ctx.invocation_unix_s,
    );
    summary.profile = whole;
    if let Some(r) = &last_reading {
        let (record, masses) =
            read_response(s, state, world.time(), r, &dir.join("timeseries.csv"))?;
        summary.response = record;
        summary.responses.adhered_mass_kg = masses[0];
        summary.responses.contact_mass_kg = masses[1];
        summary.responses.shell_mass_kg = masses[2];
        summary.responses.weighed_mass_kg = masses[3];
        // the last reading's (the response's under the at-rest and end rules)
        summary.responses.wall_bridged_mass_kg = r.wall_bridged_mass;
        for (name, &c) in plan.part_names.iter().zip(&r.adhered_by_part) {
            summary.responses.adhered_by_part.insert(name.clone(), c);
        }
        for ((name, &c), &a) in plan
            .region_names
            .iter()
            .zip(&r.adhered_by_region)
            .zip(&plan.region_area)
        {
            summary.responses.adhered_by_region.insert(name.clone(), c);
            summary.responses.region_area_m2.insert(name.clone(), a);
            if a > 0.0 {
                summary
                    .responses
                    .adhered_per_m2_by_region
                    .insert(name.clone(), c as f64 / a);
            }
        }
        summary.responses.adhered_count = r.adhered.iter().filter(|&&a| a).count() as u64;
        for (name, &c) in plan.zone_names.iter().zip(&r.adhered_by_zone) {
            summary.responses.adhered_by_zone.insert(name.clone(), c);
        }
    }
    summary.write(&dir.join("summary.json"))?;
    if finished {
        let pics = dir.join("pictures");
        std::fs::create_dir_all(&pics)
            .map_err(|e| RunError::Invalid(format!("{}: {e}", pics.display())))?;
        let table = output::read_time_series(&dir.join("timeseries.csv"))?;
        crate::pictures::series_plots(&pics, &table)
            .map_err(|e| RunError::Invalid(e.to_string()))?;
        if s.output.animation {
            if let Some((f, n, bytes)) = crate::pictures::write_animation(&pics, state.next_save)
                .map_err(|e| RunError::Invalid(e.to_string()))?
            {
                obs.message(&format!(
                    "wrote {} ({} frames, {:.2} MB)",
                    f.display(),
                    n,
                    bytes as f64 / 1e6
                ));
            }
        }
        if !plan.zone_names.is_empty() {
            let zones: Vec<(String, u64)> = summary
                .responses
                .adhered_by_zone
                .iter()
                .map(|(k, v)| (k.clone(), *v))
                .collect();
            crate::pictures::zone_bars(&pics.join("adhered_by_zone.png"), &zones)
                .map_err(|e| RunError::Invalid(e.to_string()))?;
        }
    }
    match stopped {
        Some(d) => Err(RunError::Stopped(d)),
        None => Ok(summary),
    }
}

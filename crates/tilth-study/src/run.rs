//! The run loop (SPEC §1 item 1, §5, §8): scenario → world (bed made or loaded, zones tagged) →
//! loop { step; at each save time: sensors → time-series row, frame files } → summary.json.
//! Checkpoints (the world plus the loop's own state) are written atomically at an interval and at
//! the end; a resumed run continues bit-identically.
//!
//! Output directory layout:
//! - `scenario.toml` — the scenario as run; `bed.json` — the bed the run started from;
//! - `timeseries.csv` — one row per save time (SPEC §5 columns);
//! - `particles.pvd` + `frames/particles_NNNNNN.vtp` — ParaView frames;
//! - `checkpoint.json` — full state at the last checkpoint; `summary.json` — responses and facts.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use tilth_dem::world::{Checkpoint, Other};
use tilth_dem::{DemError, Diagnosis, World};

use crate::bed::{self, Bed, BedError};
use crate::build;
use crate::output::{self, FrameSet, OutputError, ParticleFrame, Summary, TimeSeries};
use crate::scenario::Scenario;
use crate::sensors::adhesion::{marked_mass, ClusterFinder, TOUCHES_STATIC, TOUCHES_TOOL};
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

/// The loop's own state, saved with the world in a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct LoopState {
    /// Index of the next save (save k happens after k · save_every steps).
    next_save: u64,
    /// Wall time spent before this invocation (s).
    wall_before_s: f64,
    total_steps: u64,
    save_every: u64,
}

#[derive(Serialize, Deserialize)]
struct CheckpointFile {
    version: u32,
    scenario_name: String,
    state: LoopState,
    world: Checkpoint,
}

/// Everything fixed for the run.
struct Plan {
    dt: f64,
    rayleigh: f64,
    fraction: f64,
    zones: Zones,
    zone_names: Vec<String>,
}

fn plan(s: &Scenario, world: &mut World) -> Result<Plan, RunError> {
    let ts = world.time_step(s.time.step_fraction)?;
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
    Ok(Plan {
        dt: ts.dt,
        rayleigh: ts.rayleigh,
        fraction: ts.fraction,
        zones,
        zone_names,
    })
}

/// Sensors at one save time.
struct Reading {
    adhered_mass: f64,
    contact_mass: f64,
    adhered_by_zone: Vec<u64>,
    occupancy: Vec<u64>,
    kinetic: f64,
    contacts: usize,
    max_overlap_ratio: f64,
    adhered: Vec<bool>,
}

fn read_sensors(world: &World, plan: &Plan, finder: &mut ClusterFinder) -> Reading {
    let p = world.particles();
    let n = p.len();
    let mut flags = vec![0u8; n];
    let contacts = world.contacts();
    let mut edges = Vec::new();
    let n_walls = world.walls().len();
    for c in &contacts {
        if c.normal_force == 0.0 {
            continue;
        }
        match c.other {
            Other::Particle { slot, .. } => edges.push((c.slot_i as u32, slot as u32)),
            Other::Wall(w) if w < n_walls => flags[c.slot_i] |= TOUCHES_STATIC,
            Other::Wall(_) => flags[c.slot_i] |= TOUCHES_TOOL,
        }
    }
    let mut adhered = Vec::new();
    finder.adhered(&flags, edges.iter().copied(), &mut adhered);
    let touching: Vec<bool> = flags.iter().map(|f| f & TOUCHES_TOOL != 0).collect();
    let mut adhered_by_zone = vec![0u64; plan.zones.boxes.len()];
    for i in 0..n {
        let z = p.zone[i] as usize;
        if adhered[i] && z > 0 && z <= adhered_by_zone.len() {
            adhered_by_zone[z - 1] += 1;
        }
    }
    let mut occupancy = Vec::new();
    plan.zones
        .occupancy(p.pos.iter().map(|x| x.to_array()), &mut occupancy);
    Reading {
        adhered_mass: marked_mass(&p.mass, &adhered),
        contact_mass: marked_mass(&p.mass, &touching),
        adhered_by_zone,
        occupancy,
        kinetic: world.energy().kinetic(),
        contacts: contacts.iter().filter(|c| c.normal_force != 0.0).count(),
        max_overlap_ratio: world.max_overlap_ratio(),
        adhered,
    }
}

fn columns(plan: &Plan) -> Vec<String> {
    let zones: Vec<&str> = plan.zone_names.iter().map(String::as_str).collect();
    output::standard_columns(&[], &[], &zones)
}

fn row(world: &World, r: &Reading) -> Vec<f64> {
    let mut v = vec![world.time(), r.adhered_mass, r.contact_mass, 0.0];
    v.extend(r.adhered_by_zone.iter().map(|&c| c as f64));
    v.extend(r.occupancy.iter().map(|&c| c as f64));
    // tool loads: no tool bodies yet
    v.extend([0.0, 0.0, 0.0, 0.0, 0.0]);
    v.extend([r.kinetic, r.contacts as f64, r.max_overlap_ratio]);
    v
}

fn frame(world: &World, r: &Reading, frames: &mut FrameSet) -> Result<(), OutputError> {
    let p = world.particles();
    let ids: Vec<u64> = p.id.iter().map(|&i| i as u64).collect();
    let pos: Vec<[f64; 3]> = p.pos.iter().map(|x| x.to_array()).collect();
    let vel: Vec<[f64; 3]> = p.vel.iter().map(|x| x.to_array()).collect();
    let f = ParticleFrame {
        ids: &ids,
        positions: &pos,
        velocities: &vel,
        radii: &p.radius,
        zone: &p.zone,
        adhered: &r.adhered,
        ..Default::default()
    };
    frames.write_frame(world.time(), &f, &[])?;
    Ok(())
}

fn write_checkpoint(
    dir: &Path,
    s: &Scenario,
    world: &World,
    state: &LoopState,
) -> Result<(), RunError> {
    let file = CheckpointFile {
        version: 1,
        scenario_name: s.name.clone(),
        state: state.clone(),
        world: world.checkpoint(),
    };
    let path = dir.join("checkpoint.json");
    output::write_atomic(&path, |w| {
        serde_json::to_writer(&mut *w, &file).map_err(std::io::Error::other)
    })?;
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
                obs.message("making the soil bed (insert, settle, trim) …");
                bed::make(s, bed::DEFAULT_SETTLE_FRICTION)?
            }
        };
        let r = &bed.report;
        obs.message(&format!(
            "bed: {} particles, bulk density {:.1} kg/m³ (target {:.1}), solid fraction {:.3}, \
             coordination number {:.2}",
            r.particles,
            r.bulk_density,
            r.target_bulk_density,
            r.solid_fraction,
            r.coordination_number
        ));
        bed.save(&dir.join("bed.json"))?;
        bed.add_to(&mut world, build::material_index(s, &spec.material))?;
    }
    Ok(world)
}

/// Run a scenario into `opts.out_dir`; returns the summary (also written as `summary.json`).
pub fn run(s: &Scenario, opts: &RunOptions, obs: &mut dyn Observer) -> Result<Summary, RunError> {
    if !s.tools.is_empty() {
        return Err(RunError::Invalid(
            "tools: moving tool geometry is not simulated yet in this version; remove [[tools]]"
                .into(),
        ));
    }
    let dir = &opts.out_dir;
    std::fs::create_dir_all(dir).map_err(|e| {
        RunError::Invalid(format!(
            "cannot create output directory {}: {e}",
            dir.display()
        ))
    })?;
    let started = Instant::now();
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
        world = World::restore(file.world, s.threads)?;
        state = file.state;
        let t = world.time();
        let p = plan(s, &mut world)?;
        series = TimeSeries::resume(dir.join("timeseries.csv"), &columns(&p), t)?;
        frames = if s.output.vtk {
            Some(FrameSet::resume(dir, t)?)
        } else {
            None
        };
        return run_loop(
            s,
            opts,
            obs,
            &mut world,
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
    let p = plan(s, &mut world)?;
    obs.message(&format!(
        "time step {:.4e} s = {:.3} × Rayleigh step {:.4e} s",
        p.dt, p.fraction, p.rayleigh
    ));
    if p.fraction > 0.4 {
        obs.message("warning: a time step above 0.4 of the Rayleigh step may be unstable");
    }
    // zone of origin at the start of tillage
    {
        let parts = world.particles_mut();
        for i in 0..parts.pos.len() {
            parts.zone[i] = p.zones.tag_of(parts.pos[i].to_array());
        }
    }
    let save_every = ((s.time.save_interval / p.dt).round() as u64).max(1);
    let total_steps = (s.time.duration / p.dt).ceil() as u64;
    state = LoopState {
        next_save: 0,
        wall_before_s: 0.0,
        total_steps,
        save_every,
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
        obs,
        &mut world,
        &mut state,
        p,
        &mut series,
        frames.as_mut(),
        started,
    )
}

#[allow(clippy::too_many_arguments)]
fn run_loop(
    s: &Scenario,
    opts: &RunOptions,
    obs: &mut dyn Observer,
    world: &mut World,
    state: &mut LoopState,
    plan: Plan,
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
    let end = state.total_steps;
    let mut last_reading = None;
    let mut stopped = None;
    let mut last_checkpoint = world.steps();
    loop {
        // Save k happens after k · save_every steps; the last save is at the end of the run.
        let save_step = (state.next_save * state.save_every).min(end);
        if world.steps() == save_step {
            let r = read_sensors(world, &plan, &mut finder);
            series.append(&row(world, &r))?;
            if let Some(f) = frames.as_deref_mut() {
                frame(world, &r, f)?;
            }
            obs.progress(&Progress {
                time_s: world.time(),
                end_time_s: end as f64 * plan.dt,
                steps: world.steps(),
                total_steps: end,
                adhered_mass_kg: r.adhered_mass,
                wall_s: state.wall_before_s + started.elapsed().as_secs_f64(),
            });
            last_reading = Some(r);
            state.next_save += 1;
            if world.steps() >= end {
                break;
            }
            // Checkpoints only right after a save, so that a resumed run never repeats a row.
            if world.steps() - last_checkpoint >= checkpoint_every {
                let mut st = state.clone();
                st.wall_before_s += started.elapsed().as_secs_f64();
                write_checkpoint(dir, s, world, &st)?;
                last_checkpoint = world.steps();
            }
        }
        let mut chunk = (state.next_save * state.save_every).min(end) - world.steps();
        if let Some(m) = opts.max_steps {
            let done = world.steps() - steps_at_start;
            if done >= m {
                break;
            }
            chunk = chunk.min(m - done);
        }
        if let Err(d) = world.run(plan.dt, chunk) {
            stopped = Some(d);
            break;
        }
    }
    let wall = state.wall_before_s + started.elapsed().as_secs_f64();
    let finished = world.steps() >= end && stopped.is_none();
    if stopped.is_none() {
        let mut st = state.clone();
        st.wall_before_s = wall;
        write_checkpoint(dir, s, world, &st)?;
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
    summary.parameters = output::flatten_parameters(s)?;
    if let Some(r) = &last_reading {
        summary.responses.adhered_mass_kg = r.adhered_mass;
        summary.responses.contact_mass_kg = r.contact_mass;
        summary.responses.adhered_count = r.adhered.iter().filter(|&&a| a).count() as u64;
        for (name, &c) in plan.zone_names.iter().zip(&r.adhered_by_zone) {
            summary.responses.adhered_by_zone.insert(name.clone(), c);
        }
    }
    summary.write(&dir.join("summary.json"))?;
    match stopped {
        Some(d) => Err(RunError::Stopped(d)),
        None => Ok(summary),
    }
}

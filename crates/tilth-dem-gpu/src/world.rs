//! [`GpuWorld`]: a [`World`] stepped on the device (issue 15, milestones 1–3: spheres, walls,
//! periodic axes and every contact law; the neighbour lists built on the device; moving mesh
//! tools, `world/bodies.rs`).
//!
//! The device holds the whole state between neighbour builds and advances it with the kernels
//! of `shaders/step.wgsl`. A host [`World`] is kept as the mirror: it makes the first force
//! evaluation and every diagnosis, and the builds that sort the particles spatially (the
//! second and every `sort_every`-th: the sort stays a host operation at that lower
//! frequency). Every other build is made by the device (`lists.rs`, `shaders/lists.wgsl`):
//! the particle–particle list and the particle–wall candidates with their histories carried
//! over, the CPU's lists pair for pair, with no transfer of the particle state. With
//! [`GpuWorld::set_device_lists`] off, the host makes every build (milestone 1's path, kept
//! for comparisons). The mirror is brought up to date only at a host build, a stop, or when
//! [`GpuWorld::world`] is asked for.
//!
//! One step on the device (the CPU's `World::step`, kernel by kernel):
//! `kick_drift` (½ kick, velocity prediction, drift, rebuild test) → [device build, or host
//! build and upload; the tool candidates rebuilt when due (on the device, `world/tool_lists.rs`,
//! or at an upload on the host), the tools' frames of the step uploaded] →
//! `pair_forces` → `wall_forces` → `body_forces` → `gather_kick` (each particle sums its
//! contacts in a fixed order, the rolling clamp, ½ kick) → `load_block_sums`, `part_load_sums`,
//! `load_totals` (the tools' loads and work: the CPU's blocked sum over blocks of
//! [`tilth_dem::bodies::LOAD_CHUNK`] slots, the blocks in parallel). The forces of one step and
//! the next step's `kick_drift` go in one submission with one read of the flag word (an
//! overlap beyond the limit stops the step before its second kick; the mirror then gives the
//! diagnosis).
//!
//! Determinism: there are no atomics on values, only a flag word (and, in the device build,
//! integer counters whose placements are then sorted); each particle's sum runs in an order
//! fixed by the lists, which are the same whether the device or the host built them. The
//! same device, driver and binary give the same bits
//! run to run and for any workgroup scheduling. Against the CPU engine the state differs by
//! the summation order of each particle's forces (≈ 1e-16 relative per step).
//!
//! The energy-growth check (`energy_check_interval`) runs on the mirror: the particles are
//! written back when it is due. Not on the device yet: sleeping particles and the spatial sort.
//! The mirror's [`World::body_contacts`] is not kept by the device: [`GpuWorld::body_contacts`]
//! (and [`Engine::body_contacts`]) gives them.
//!
//! The study's two per-step quantities stay on the device between reads:
//! - the tools' total load summed over the steps ([`GpuWorld::run_summing_loads`], the run
//!   loop's mean load of a reading): `load_totals` adds it after the loads of each step, in the
//!   CPU's order ([`LoadSum::add_step`]); it is seeded at the start of a call and read back
//!   (six f64) at its end;
//! - per-triangle tool forces (`record_triangle_forces`, the ParaView frames): `body_forces`
//!   keeps each candidate's first contacts with their triangles, and [`GpuWorld::world`] sums
//!   them per triangle into the mirror's `BodyPart::triangle_force` in the CPU's order, so the
//!   frames are the CPU's bit for bit wherever the contact forces are.

use glam::DVec3;
use tilth_dem::engine::LoadSum;
use tilth_dem::{ContactHistory, DeviceView, Engine, EngineError, World};
use wgpu::util::DeviceExt;

use crate::contact::{entry, jkr_curve_table, map_read, read_back, PairTable};
use crate::device::GpuContext;
use crate::error::GpuError;

mod bodies;
mod lists;
mod tool_lists;
use bodies::BodyLists;
pub use lists::ListBuilds;
use lists::{grow, ListBuild, RW};
pub use tool_lists::CandidateBuilds;

/// f64 slots per particle in the state buffer (see `shaders/step.wgsl`).
const ST: usize = 24;
/// f64 slots per particle in the constants buffer.
const KN: usize = 8;
/// f64 slots per pair: its force and what its torques are made of.
const PX: usize = 11;
/// f64 slots per pair: its history ξ and R*^{1/3}.
const PH: usize = 4;
/// f64 slots per wall candidate.
const WX: usize = 16;
/// f64 slots per wall.
const WALL_F: usize = 16;
/// Offsets in the globals buffer.
const G_SHIFTS: usize = 8;
const G_REACH: usize = 89;
/// Flag bits.
const FLAG_REBUILD: u32 = 1;
const FLAG_OVERLAP: u32 = 2;
const FLAG_BODY_OVERFLOW: u32 = 16;
/// Storage buffers the step kernels bind.
pub const STEP_STORAGE_BUFFERS: u32 = 15;
/// Storage buffers the tool kernels bind (`shaders/bodies.wgsl`).
pub const BODY_STORAGE_BUFFERS: u32 = 15;
/// Storage buffers the neighbour-build kernels bind (`shaders/lists.wgsl`).
pub const LIST_STORAGE_BUFFERS: u32 = 15;

const STEP_WGSL: &str = concat!(
    include_str!("shaders/law.wgsl"),
    include_str!("shaders/step.wgsl")
);

const BODIES_WGSL: &str = concat!(
    include_str!("shaders/law.wgsl"),
    include_str!("shaders/pose.wgsl"),
    include_str!("shaders/bodies.wgsl")
);

const KERNELS: [&str; 4] = ["kick_drift", "pair_forces", "wall_forces", "gather_kick"];
/// The tool kernels, by index after [`KERNELS`] (4 …) in [`GpuWorld::dispatch`].
const BODY_KERNELS: [&str; 4] = [
    "body_forces",
    "load_block_sums",
    "part_load_sums",
    "load_totals",
];
const K_BODY_FORCES: usize = 4;
const K_LOAD_BLOCKS: usize = 5;
const K_PART_LOADS: usize = 6;
const K_LOAD_TOTALS: usize = 7;
/// One step's forces and second half kick (and with the next drift: [`GpuWorld::run`]).
const FORCES: [usize; 7] = [
    1,
    2,
    K_BODY_FORCES,
    3,
    K_LOAD_BLOCKS,
    K_PART_LOADS,
    K_LOAD_TOTALS,
];
const FORCES_AHEAD: [usize; 8] = [
    1,
    2,
    K_BODY_FORCES,
    3,
    K_LOAD_BLOCKS,
    K_PART_LOADS,
    K_LOAD_TOTALS,
    0,
];

/// Threads per workgroup of the step kernels unless [`GpuWorld::with_workgroup`] says otherwise.
pub const DEFAULT_WORKGROUP: u32 = 64;
/// The most workgroups along one dispatch axis.
const MAX_GROUPS_X: u32 = 65_535;

fn grid(count: usize, workgroup: u32) -> (u32, u32) {
    let groups = (count as u32).div_ceil(workgroup);
    if groups <= MAX_GROUPS_X {
        (groups, 1)
    } else {
        (MAX_GROUPS_X, groups.div_ceil(MAX_GROUPS_X))
    }
}

/// Kernel `pipeline` with one thread per entry of `count` (none when 0), in workgroups of
/// `workgroup` threads.
fn per_thread(
    pass: &mut wgpu::ComputePass,
    pipeline: &wgpu::ComputePipeline,
    count: usize,
    workgroup: u32,
) {
    if count == 0 {
        return;
    }
    let (gx, gy) = grid(count, workgroup);
    pass.set_pipeline(pipeline);
    pass.dispatch_workgroups(gx, gy, 1);
}

/// The step's device buffers, grown (never shrunk) as the lists grow.
#[derive(Default)]
struct Buffers {
    globals: Option<wgpu::Buffer>,
    state: Option<wgpu::Buffer>,
    konst: Option<wgpu::Buffer>,
    pairs_u: Option<wgpu::Buffer>,
    pairs_x: Option<wgpu::Buffer>,
    pairs_h: Option<wgpu::Buffer>,
    index_u: Option<wgpu::Buffer>,
    wcon_u: Option<wgpu::Buffer>,
    wcon_x: Option<wgpu::Buffer>,
    /// Tools: each particle's candidates, and the candidates' rows, histories and outputs.
    body_idx: Option<wgpu::Buffer>,
    cand_u: Option<wgpu::Buffer>,
    cand_hu: Option<wgpu::Buffer>,
    cand_h: Option<wgpu::Buffer>,
    cand_x: Option<wgpu::Buffer>,
}

/// The tool kernels' pipelines, layout and their fixed buffers (`shaders/bodies.wgsl`).
struct BodyKernels {
    pipelines: Vec<wgpu::ComputePipeline>,
    layout: wgpu::BindGroupLayout,
    mesh_f: wgpu::Buffer,
    mesh_u: wgpu::Buffer,
    frames: wgpu::Buffer,
    loads: wgpu::Buffer,
    params: wgpu::Buffer,
    bind: Option<wgpu::BindGroup>,
    lists: BodyLists,
}

/// Sizes of the uploaded lists.
#[derive(Clone, Copy, Default)]
struct Counts {
    n: usize,
    pairs: usize,
    walls: usize,
}

/// A [`World`] stepped on the device (see the module notes).
pub struct GpuWorld {
    ctx: GpuContext,
    host: World,
    pipelines: Vec<wgpu::ComputePipeline>,
    layout: wgpu::BindGroupLayout,
    pair_f: wgpu::Buffer,
    pair_u: wgpu::Buffer,
    curve: wgpu::Buffer,
    params: wgpu::Buffer,
    flags: wgpu::Buffer,
    flags_staging: wgpu::Buffer,
    bufs: Buffers,
    bind: Option<wgpu::BindGroup>,
    counts: Counts,
    /// The time step the device's globals hold (s), once uploaded.
    dt: Option<f64>,
    /// The device is ahead of the host mirror.
    host_stale: bool,
    /// Threads per workgroup of the step kernels.
    workgroup: u32,
    /// The step's parameters as last written (`StepParams`).
    step_params: [u32; 8],
    /// The device's neighbour build.
    lists: ListBuild,
    /// The moving bodies' kernels and candidate lists.
    bodies: BodyKernels,
    /// The candidates' outputs on the device are those of the present lists (a force
    /// evaluation ran since the last upload); before, the mirror's own contacts hold.
    cand_x_valid: bool,
    /// The mirror's per-triangle tool forces are those of the last device evaluation.
    triangles_fresh: bool,
    /// The last call stopped at the energy check after its step's load was summed.
    energy_stopped: bool,
    /// The device's tool candidate build.
    cands: tool_lists::CandidateBuild,
}

fn to_gpu(e: GpuError) -> EngineError {
    EngineError::Backend {
        backend: "gpu".into(),
        reason: e.to_string(),
    }
}

impl GpuWorld {
    /// Moves `world` onto the device of `ctx`. Refused, with the reason, for what the device
    /// backend does not run yet (sleeping particles) and for an adapter with too few
    /// storage-buffer bindings.
    pub fn new(ctx: GpuContext, world: World) -> Result<Self, GpuError> {
        Self::with_workgroup(ctx, world, DEFAULT_WORKGROUP)
    }

    /// As [`GpuWorld::new`], with `workgroup` threads per workgroup (1 … the device's limit);
    /// the results are the same bits for any size.
    pub fn with_workgroup(ctx: GpuContext, world: World, workgroup: u32) -> Result<Self, GpuError> {
        let max = ctx
            .device
            .limits()
            .max_compute_invocations_per_workgroup
            .min(ctx.device.limits().max_compute_workgroup_size_x);
        if !(1..=max).contains(&workgroup) {
            return Err(GpuError::Input(format!(
                "workgroup = {workgroup} threads is outside the device's range [1, {max}]"
            )));
        }
        if let Some(why) = world.device_unsupported() {
            return Err(GpuError::Input(why));
        }
        let have = ctx.device.limits().max_storage_buffers_per_shader_stage;
        if have
            < STEP_STORAGE_BUFFERS
                .max(LIST_STORAGE_BUFFERS)
                .max(BODY_STORAGE_BUFFERS)
                .max(tool_lists::TOOL_LIST_STORAGE_BUFFERS)
        {
            return Err(GpuError::Input(format!(
                "the device allows {have} storage buffers per shader stage; the step kernels bind {STEP_STORAGE_BUFFERS}, the neighbour build {LIST_STORAGE_BUFFERS}, the tool kernels {BODY_STORAGE_BUFFERS}"
            )));
        }
        let dev = &ctx.device;
        let storage = |binding: u32, read_only: bool| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let mut entries: Vec<wgpu::BindGroupLayoutEntry> = [
            (0, true),
            (1, true),
            (2, true),
            (3, true),
            (4, false),
            (5, true),
            (6, false),
            (7, false),
            (8, true),
            (9, false),
            (10, false),
            (11, false),
            (13, false),
            (14, true),
            (15, true),
        ]
        .iter()
        .map(|&(b, r)| storage(b, r))
        .collect();
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 12,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        });
        let scope = dev.push_error_scope(wgpu::ErrorFilter::Validation);
        let (layout, pipelines) =
            compute_kernels(dev, "step", &entries, STEP_WGSL, &KERNELS, workgroup);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Kernel {
                kernel: "step",
                reason: e.to_string(),
            });
        }
        let lists = ListBuild::new(dev, workgroup)?;
        let bodies = BodyKernels::new(dev, &world, workgroup, storage)?;
        let cands = tool_lists::CandidateBuild::new(dev, &world, workgroup)?;
        let table = PairTable::new(world.device_view().laws);
        let init = |label: &str, bytes: &[u8], usage: wgpu::BufferUsages| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage,
            })
        };
        let storage_u = wgpu::BufferUsages::STORAGE;
        let pair_f = init("pair f64", bytemuck::cast_slice(table.f()), storage_u);
        let pair_u = init("pair u32", bytemuck::cast_slice(table.u()), storage_u);
        let curve = init(
            "jkr curve",
            bytemuck::cast_slice(&jkr_curve_table()),
            storage_u,
        );
        let params = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("step params"),
            size: 32,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let flags = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("flags"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let flags_staging = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("flags read back"),
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(GpuWorld {
            ctx,
            host: world,
            pipelines,
            layout,
            pair_f,
            pair_u,
            curve,
            params,
            flags,
            flags_staging,
            bufs: Buffers::default(),
            bind: None,
            counts: Counts::default(),
            dt: None,
            host_stale: false,
            workgroup,
            step_params: [0; 8],
            lists,
            bodies,
            cand_x_valid: false,
            triangles_fresh: true,
            energy_stopped: false,
            cands,
        })
    }

    /// The adapter this world runs on.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// The host mirror brought up to date (a transfer from the device when it is ahead; with
    /// the per-triangle tool forces of the last evaluation when a body records them).
    pub fn world(&mut self) -> Result<&World, GpuError> {
        self.download()?;
        self.download_triangle_forces()?;
        Ok(&self.host)
    }

    /// The world, brought back from the device.
    pub fn into_world(mut self) -> Result<World, GpuError> {
        self.download()?;
        self.download_triangle_forces()?;
        Ok(self.host)
    }

    /// The mirror's per-triangle tool forces from the device's candidate outputs of the last
    /// evaluation (`BodyLists::triangle_forces`), when a body records them and the device
    /// evaluated forces since they were last filled.
    fn download_triangle_forces(&mut self) -> Result<(), GpuError> {
        self.candidate_rows()?;
        let bl = &self.bodies.lists;
        if self.triangles_fresh || !self.cand_x_valid || !bl.records_triangles(&self.host) {
            return Ok(());
        }
        let cx = if bl.ncand == 0 {
            Vec::new()
        } else {
            read_back::<f64>(&self.ctx, buf(&self.bufs.cand_x), bl.ncand * bodies::CX)?
        };
        bl.triangle_forces(&mut self.host, &cx);
        self.triangles_fresh = true;
        Ok(())
    }

    /// As [`GpuWorld::run`], with the tools' total load of each step added to `loads` on the
    /// device ([`LoadSum::add_step`]'s order, in `load_totals`): the sum is written to the device
    /// at the start and read back at the end of the call (six f64), not every step. On an
    /// error `loads` holds the sum over the steps made without one.
    pub fn run_summing_loads(
        &mut self,
        dt: f64,
        n: u64,
        loads: &mut LoadSum,
    ) -> Result<(), EngineError> {
        if n == 0 {
            return Ok(());
        }
        let at = self.bodies.lists.load_sum_at();
        let f = loads.force;
        let seed = [f.x, f.y, f.z, f.x, f.y, f.z];
        self.ctx.queue.write_buffer(
            &self.bodies.loads,
            (at * 8) as u64,
            bytemuck::cast_slice(&seed),
        );
        let steps0 = self.host.steps();
        self.energy_stopped = false;
        let r = self.run(dt, n);
        let made = self.host.steps() - steps0;
        let sum = match read_back::<f64>(&self.ctx, &self.bodies.loads, at + bodies::LOAD_SUM) {
            Ok(v) => v,
            Err(e) => return r.and(Err(to_gpu(e))),
        };
        // a step the energy check stopped was summed on the device; the CPU does not sum it
        let (k, made) = if self.energy_stopped {
            (at + 3, made.saturating_sub(1))
        } else {
            (at, made)
        };
        loads.force = DVec3::new(sum[k], sum[k + 1], sum[k + 2]);
        loads.steps += made;
        r
    }

    /// Advances `n` steps of `dt` (s) on the device.
    ///
    /// One round trip to the host per step: the forces, the second half kick and the next
    /// step's first half kick and drift go in one submission, whose flag word says both
    /// whether this step saw an overlap beyond the limit (then neither kick ran, and the mirror
    /// diagnoses the drifted state) and whether the next step needs a neighbour build. The
    /// last step of a call does not drift ahead, so that the state between calls is that at
    /// the end of a step.
    pub fn run(&mut self, dt: f64, n: u64) -> Result<(), EngineError> {
        if n == 0 {
            return Ok(());
        }
        if self.dt != Some(dt) {
            self.download().map_err(to_gpu)?;
            self.host.prepare(dt)?;
            self.upload(dt).map_err(to_gpu)?;
        }
        // the first step's half kick and drift
        let flags = self.dispatch(&[0]).map_err(to_gpu)?;
        self.host_stale = true;
        self.rebuild_if(flags, dt)?;
        for s in 0..n {
            let last = s + 1 == n;
            // the state at the end of this step is read on the host (the energy check, or the
            // end of the call): the next step's drift waits for it
            let check = self.host.device_energy_check_due();
            let ahead = !last && !check;
            let kernels: &[usize] = if ahead { &FORCES_AHEAD } else { &FORCES };
            self.bodies_before_forces(dt).map_err(to_gpu)?;
            let flags = self.dispatch(kernels).map_err(to_gpu)?;
            self.cand_x_valid = true;
            self.triangles_fresh = false;
            if flags & FLAG_BODY_OVERFLOW != 0 {
                return Err(to_gpu(GpuError::Input(format!(
                    "a particle is within reach of more than {} triangles of one tool part: coarsen the mesh or run this world on the CPU",
                    bodies::MAX_NEAR
                ))));
            }
            if flags & FLAG_OVERLAP != 0 {
                // neither kick was made: the mirror diagnoses the drifted state
                self.download().map_err(to_gpu)?;
                self.host.device_forces(dt)?;
                return Err(EngineError::Backend {
                    backend: "gpu".into(),
                    reason: "the device saw an overlap beyond the limit that the host did not"
                        .into(),
                });
            }
            self.host.device_step_done(dt);
            if check {
                // the energy-growth check, on the mirror: the particles written back
                self.download_particles().map_err(to_gpu)?;
                if let Err(d) = self.host.device_check_energy() {
                    self.energy_stopped = true;
                    return Err(d.into());
                }
            }
            if ahead {
                self.rebuild_if(flags, dt)?;
            } else if !last {
                let flags = self.dispatch(&[0]).map_err(to_gpu)?;
                self.rebuild_if(flags, dt)?;
            }
        }
        Ok(())
    }

    /// With `on` (the default), the neighbour builds that sort nothing are made by the device;
    /// without, every build is made by the host mirror and uploaded (milestone 1's path). The
    /// lists, and so the results, are the same bits either way.
    pub fn set_device_lists(&mut self, on: bool) {
        self.lists.on_device = on;
    }

    /// The neighbour builds made so far by the device and by the host.
    pub fn list_builds(&self) -> ListBuilds {
        self.lists.builds
    }

    /// The neighbour build of the step whose drift set `flags`: on the device when no sort is
    /// due and the device finds every particle where it can bin it, else on the host mirror.
    fn rebuild_if(&mut self, flags: u32, dt: f64) -> Result<(), EngineError> {
        if flags & FLAG_REBUILD == 0 {
            return Ok(());
        }
        // tool candidates refer to slots and were listed within a particle skin
        self.bodies.lists.stale = true;
        let start = std::time::Instant::now();
        if self.lists.on_device
            && self.host.device_build_on_device()
            && self.device_build().map_err(to_gpu)?
        {
            self.host.device_built(start.elapsed().as_secs_f64());
            self.lists.builds.device += 1;
            return Ok(());
        }
        self.lists.builds.host += 1;
        self.download().map_err(to_gpu)?;
        self.host.device_rebuild()?;
        self.upload(dt).map_err(to_gpu)
    }

    /// Runs kernels `which` (indices into [`KERNELS`]) in order and returns the flag word.
    fn dispatch(&mut self, which: &[usize]) -> Result<u32, GpuError> {
        let bind = self.bind.as_ref().expect("uploaded before stepping");
        let q = &self.ctx.queue;
        q.write_buffer(&self.flags, 0, bytemuck::cast_slice(&[0u32; 4]));
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("step"),
                timestamp_writes: None,
            });
            let body_bind = self.bodies.bind.as_ref();
            for &k in which {
                let count = match k {
                    1 => self.counts.pairs,
                    2 => self.counts.walls,
                    K_BODY_FORCES => self.bodies.lists.ncand,
                    K_LOAD_BLOCKS => {
                        bodies::load_block_sums(self.counts.n, self.bodies.lists.nparts)
                    }
                    K_PART_LOADS => self.bodies.lists.nparts,
                    K_LOAD_TOTALS => self.bodies.lists.nparts.min(1),
                    _ => self.counts.n,
                };
                if count == 0 {
                    continue;
                }
                if k >= K_BODY_FORCES {
                    let Some(b) = body_bind else { continue };
                    pass.set_bind_group(0, b, &[]);
                    pass.set_pipeline(&self.bodies.pipelines[k - K_BODY_FORCES]);
                    if k == K_LOAD_TOTALS {
                        pass.dispatch_workgroups(1, 1, 1);
                    } else {
                        let (gx, gy) = grid(count, self.workgroup);
                        pass.dispatch_workgroups(gx, gy, 1);
                    }
                    continue;
                }
                let (gx, gy) = grid(count, self.workgroup);
                pass.set_bind_group(0, bind, &[]);
                pass.set_pipeline(&self.pipelines[k]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
        }
        enc.copy_buffer_to_buffer(&self.flags, 0, &self.flags_staging, 0, 16);
        q.submit([enc.finish()]);
        let word = {
            let view = map_read(&self.ctx, self.flags_staging.slice(..), "step flags")?;
            bytemuck::pod_read_unaligned::<u32>(&view[..4])
        };
        self.flags_staging.unmap();
        Ok(word)
    }

    /// Uploads the mirror's state, lists and histories (after a build) for steps of `dt`.
    fn upload(&mut self, dt: f64) -> Result<(), GpuError> {
        let v = self.host.device_view();
        let up = Upload::new(&v, dt);
        // the tool candidates, built from the mirror's positions for the next force evaluation
        let t = self.host.time() + dt;
        self.candidate_rows()?;
        self.bodies.lists.build(&mut self.host, t);
        if self.bodies.lists.on {
            self.cands.builds.host += 1;
        }
        let dev = &self.ctx.device;
        let q = &self.ctx.queue;
        let mut grown = self.bind.is_none();
        // `bytes` None: room for `len` bytes the kernels write before they read them
        let mut put = |slot: &mut Option<wgpu::Buffer>,
                       label: &str,
                       len: usize,
                       bytes: Option<&[u8]>|
         -> Result<(), GpuError> {
            grown |= grow(dev, slot, label, len, RW)?;
            if let Some(bytes) = bytes.filter(|b| !b.is_empty()) {
                q.write_buffer(slot.as_ref().expect("just made"), 0, bytes);
            }
            Ok(())
        };
        let mut put_data = |slot: &mut Option<wgpu::Buffer>, label: &str, bytes: &[u8]| {
            put(slot, label, bytes.len(), Some(bytes))
        };
        let b = &mut self.bufs;
        let cast = bytemuck::cast_slice::<f64, u8>;
        put_data(&mut b.globals, "globals", cast(&up.globals))?;
        put_data(&mut b.state, "state", cast(&up.state))?;
        put_data(&mut b.konst, "konst", cast(&up.konst))?;
        put_data(
            &mut b.pairs_u,
            "pairs u32",
            bytemuck::cast_slice(&up.pairs_u),
        )?;
        put_data(&mut b.pairs_h, "pair histories", cast(&up.pairs_h))?;
        put_data(&mut b.index_u, "index", bytemuck::cast_slice(&up.index_u))?;
        put_data(&mut b.wcon_u, "walls u32", bytemuck::cast_slice(&up.wcon_u))?;
        put_data(&mut b.wcon_x, "walls f64", cast(&up.wcon_x))?;
        let bl = &self.bodies.lists;
        put_data(
            &mut b.body_idx,
            "tool candidates by particle",
            bytemuck::cast_slice(&bl.body_idx),
        )?;
        put_data(
            &mut b.cand_u,
            "tool candidates",
            bytemuck::cast_slice(&bl.cand_u),
        )?;
        put_data(
            &mut b.cand_hu,
            "tool histories u32",
            bytemuck::cast_slice(&bl.cand_hu),
        )?;
        put_data(&mut b.cand_h, "tool histories f64", cast(&bl.cand_h))?;
        // every pair's outputs are written by `pair_forces` before `gather_kick` reads them
        put(&mut b.pairs_x, "pairs f64", up.counts.pairs * PX * 8, None)?;
        // every candidate's outputs are written by `body_forces` before they are read, the
        // part-load block sums after them by `load_block_sums`
        put(
            &mut b.cand_x,
            "tool outputs",
            bodies::outputs_len(bl.ncand, up.counts.n, bl.nparts) * 8,
            None,
        )?;
        q.write_buffer(&self.params, 0, bytemuck::cast_slice(&up.params));
        let bk = &self.bodies;
        q.write_buffer(
            &bk.loads,
            0,
            bytemuck::cast_slice(&bk.lists.loads_of(&self.host)),
        );
        let bparams: [u32; 12] = [
            bk.lists.ncand as u32,
            up.counts_nm,
            bk.lists.near_base,
            bk.lists.vt_off_base,
            bk.lists.vt_list_base,
            bk.lists.part_base,
            bk.lists.nparts as u32,
            bk.lists.ntri,
            up.counts.n as u32,
            0,
            0,
            0,
        ];
        q.write_buffer(&bk.params, 0, bytemuck::cast_slice(&bparams));
        if grown {
            self.step_bind();
            self.lists.bind = None;
        }
        self.body_bind();
        self.step_params = up.params;
        self.lists.bases = up.bases;
        self.counts = up.counts;
        self.dt = Some(dt);
        self.host_stale = true;
        // the candidate lists were built afresh: their outputs come with the next evaluation
        self.cand_x_valid = false;
        Ok(())
    }

    /// Before the forces of a step: the tool candidates rebuilt when due (by the device; with
    /// its build off, the state written back to the mirror, the lists built there and
    /// everything uploaded again), and the bodies' frames of the step's force time.
    fn bodies_before_forces(&mut self, dt: f64) -> Result<(), GpuError> {
        if !self.bodies.lists.on {
            return Ok(());
        }
        let t = self.host.time() + dt;
        if self.bodies.lists.due(&self.host, t) && !self.device_candidates(t)? {
            self.download()?;
            self.upload(dt)?;
        }
        let bl = &mut self.bodies.lists;
        bl.write_frames(&self.host, t, dt);
        self.ctx
            .queue
            .write_buffer(&self.bodies.frames, 0, bytemuck::cast_slice(&bl.frames));
        Ok(())
    }

    /// Makes the tool kernels' bind group over the present buffers.
    fn body_bind(&mut self) {
        let b = &self.bufs;
        let k = &self.bodies;
        self.bodies.bind = Some(
            self.ctx
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("tools"),
                    layout: &k.layout,
                    entries: &[
                        entry(0, &self.pair_f),
                        entry(1, &self.pair_u),
                        entry(2, &self.curve),
                        entry(3, buf(&b.globals)),
                        entry(4, buf(&b.state)),
                        entry(5, buf(&b.konst)),
                        entry(6, &k.mesh_f),
                        entry(7, &k.mesh_u),
                        entry(8, &k.frames),
                        entry(9, buf(&b.cand_u)),
                        entry(10, buf(&b.cand_hu)),
                        entry(11, buf(&b.cand_h)),
                        entry(12, buf(&b.cand_x)),
                        entry(13, &self.flags),
                        entry(14, &k.loads),
                        entry(15, &k.params),
                    ],
                }),
        );
    }

    /// The particles in contact with a tool at the last force evaluation (as
    /// [`World::body_contacts`] gives them on the CPU; the mirror's own list is not kept up
    /// to date by the device: before the device's first evaluation, the mirror's).
    pub fn body_contacts(&mut self) -> Result<Vec<tilth_dem::bodies::BodyContact>, GpuError> {
        self.candidate_rows()?;
        let bl = &self.bodies.lists;
        if !self.cand_x_valid {
            return Ok(self.host.body_contacts().collect());
        }
        if bl.ncand == 0 {
            return Ok(Vec::new());
        }
        let cx = read_back::<f64>(&self.ctx, buf(&self.bufs.cand_x), bl.ncand * bodies::CX)?;
        Ok(bl.touching(&cx))
    }

    /// The tool candidate builds made so far (each at a neighbour build or when a tool moved
    /// too far since the last; module notes of `world/bodies.rs`).
    pub fn body_candidate_builds(&self) -> u64 {
        self.bodies.lists.builds
    }

    /// Makes the step's bind group over the present buffers.
    fn step_bind(&mut self) {
        let b = &self.bufs;
        self.bind = Some(
            self.ctx
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("step"),
                    layout: &self.layout,
                    entries: &[
                        entry(0, &self.pair_f),
                        entry(1, &self.pair_u),
                        entry(2, &self.curve),
                        entry(3, buf(&b.globals)),
                        entry(4, buf(&b.state)),
                        entry(5, buf(&b.konst)),
                        entry(6, buf(&b.pairs_u)),
                        entry(7, buf(&b.pairs_x)),
                        entry(8, buf(&b.index_u)),
                        entry(9, buf(&b.wcon_u)),
                        entry(10, buf(&b.wcon_x)),
                        entry(11, &self.flags),
                        entry(12, &self.params),
                        entry(13, buf(&b.pairs_h)),
                        entry(14, buf(&b.body_idx)),
                        entry(15, buf(&b.cand_x)),
                    ],
                }),
        );
    }

    /// Writes the device's particle state and the tools' part loads (not the histories or the
    /// wall loads) into the mirror: what its energy check reads (the work the tools did is
    /// input, `World::check_energy`).
    fn download_particles(&mut self) -> Result<(), GpuError> {
        let state = read_back::<f64>(&self.ctx, buf(&self.bufs.state), self.counts.n * ST)?;
        self.write_particles(&state);
        let bl = &self.bodies.lists;
        if bl.on {
            let loads = read_back::<f64>(&self.ctx, &self.bodies.loads, bl.nparts * bodies::LD)?;
            bl.write_loads(&mut self.host, &loads);
        }
        Ok(())
    }

    fn write_particles(&mut self, state: &[f64]) {
        let s = self.host.device_state_mut();
        let v3 = |a: &[f64], k: usize| DVec3::new(a[k], a[k + 1], a[k + 2]);
        for i in 0..self.counts.n {
            let o = i * ST;
            s.pos[i] = v3(state, o);
            s.vel[i] = v3(state, o + 3);
            s.omega[i] = v3(state, o + 6);
            s.vel_pred[i] = v3(state, o + 9);
            s.force[i] = v3(state, o + 12);
            s.torque[i] = v3(state, o + 15);
            s.elastic[i] = state[o + 21];
        }
    }

    /// Writes the device's state, histories and wall loads into the mirror.
    fn download(&mut self) -> Result<(), GpuError> {
        if !self.host_stale {
            return Ok(());
        }
        let c = self.counts;
        let b = &self.bufs;
        let state = read_back::<f64>(&self.ctx, buf(&b.state), c.n * ST)?;
        let pairs_u = read_back::<u32>(&self.ctx, buf(&b.pairs_u), c.pairs * 4)?;
        let pairs_h = read_back::<f64>(&self.ctx, buf(&b.pairs_h), c.pairs * PH)?;
        let wcon_u = read_back::<u32>(&self.ctx, buf(&b.wcon_u), c.walls * 4)?;
        let wcon_x = read_back::<f64>(&self.ctx, buf(&b.wcon_x), c.walls * WX)?;
        let index = read_back::<u32>(&self.ctx, buf(&b.index_u), 3 * (c.n + 1))?;
        self.write_particles(&state);
        // the lists as the device has them (built there, or as uploaded), with the positions
        // at their build
        let l = self.host.device_lists_mut();
        l.pair_offsets.clear();
        l.pair_offsets.extend_from_slice(&index[..c.n + 1]);
        l.pair_js.clear();
        l.pair_js.extend(pairs_u.chunks_exact(4).map(|u| u[1]));
        l.pair_image.clear();
        l.pair_image
            .extend(pairs_u.chunks_exact(4).map(|u| (u[2] & 255) as u8));
        l.pair_history.clear();
        l.pair_history
            .extend(pairs_u.chunks_exact(4).enumerate().map(|(k, u)| {
                let o = k * PH;
                ContactHistory {
                    shear: [pairs_h[o], pairs_h[o + 1], pairs_h[o + 2]],
                    bonded: u[3] != 0,
                }
            }));
        l.wall_particle.clear();
        l.wall_particle.extend(wcon_u.chunks_exact(4).map(|u| u[0]));
        l.wall_index.clear();
        l.wall_index
            .extend(wcon_u.chunks_exact(4).map(|u| u[1] as u16));
        l.wall_history.clear();
        l.wall_history
            .extend(wcon_u.chunks_exact(4).enumerate().map(|(k, u)| {
                let o = k * WX;
                ContactHistory {
                    shear: [wcon_x[o + 13], wcon_x[o + 14], wcon_x[o + 15]],
                    bonded: u[2] != 0,
                }
            }));
        for (i, x) in l.at_build.iter_mut().enumerate() {
            let o = i * ST + 18;
            *x = DVec3::new(state[o], state[o + 1], state[o + 2]);
        }
        self.host.device_lists_written();
        self.candidate_rows()?;
        let bl = &self.bodies.lists;
        if bl.on {
            let b = &self.bufs;
            let loads = read_back::<f64>(&self.ctx, &self.bodies.loads, bl.nparts * bodies::LD)?;
            let hu = read_back::<u32>(&self.ctx, buf(&b.cand_hu), bl.ncand * bodies::CHU)?;
            let hf = read_back::<f64>(&self.ctx, buf(&b.cand_h), bl.ncand * bodies::CHF)?;
            bl.write_back(&mut self.host, &loads, &hu, &hf);
        }
        let s = self.host.device_state_mut();
        let v3 = |a: &[f64], k: usize| DVec3::new(a[k], a[k + 1], a[k + 2]);
        for w in s.walls.iter_mut() {
            w.force = DVec3::ZERO;
            w.torque = DVec3::ZERO;
        }
        for k in 0..c.walls {
            let o = k * WX;
            if wcon_u[k * 4 + 3] != 0 {
                // forces.rs `walls`: the wall feels −F at the contact point
                let wall = &mut s.walls[wcon_u[k * 4 + 1] as usize];
                let f = v3(&wcon_x, o);
                let point = v3(&wcon_x, o + 10);
                wall.force -= f;
                wall.torque += (point - wall.reference_point()).cross(-f);
            }
        }
        self.host_stale = false;
        Ok(())
    }
}

impl BodyKernels {
    /// The tool kernels and the static tables of `world`'s bodies.
    fn new(
        dev: &wgpu::Device,
        world: &World,
        workgroup: u32,
        storage: impl Fn(u32, bool) -> wgpu::BindGroupLayoutEntry,
    ) -> Result<BodyKernels, GpuError> {
        let lists = BodyLists::new(world)?;
        let read_only = [0u32, 1, 2, 3, 4, 5, 6, 7, 8, 9];
        let mut entries: Vec<wgpu::BindGroupLayoutEntry> = (0..15u32)
            .map(|b| storage(b, read_only.contains(&b)))
            .collect();
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 15,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        });
        let scope = dev.push_error_scope(wgpu::ErrorFilter::Validation);
        let (layout, pipelines) = compute_kernels(
            dev,
            "tools",
            &entries,
            BODIES_WGSL,
            &BODY_KERNELS,
            workgroup,
        );
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Kernel {
                kernel: "tools",
                reason: e.to_string(),
            });
        }
        let init = |label: &str, bytes: &[u8], usage: wgpu::BufferUsages| {
            // a binding may not be empty
            let bytes = if bytes.is_empty() {
                &[0u8; 32][..]
            } else {
                bytes
            };
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage,
            })
        };
        let u = wgpu::BufferUsages::STORAGE;
        let mesh_f = init("tool meshes f64", bytemuck::cast_slice(&lists.mesh_f), u);
        let mesh_u = init("tool meshes u32", bytemuck::cast_slice(&lists.mesh_u), u);
        let frames = init(
            "tool frames",
            bytemuck::cast_slice(&lists.frames),
            u | wgpu::BufferUsages::COPY_DST,
        );
        let loads = init(
            "tool loads",
            bytemuck::cast_slice(&vec![0.0f64; lists.load_sum_at() + bodies::LOAD_SUM]),
            RW,
        );
        let params = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tool params"),
            size: 48,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(BodyKernels {
            pipelines,
            layout,
            mesh_f,
            mesh_u,
            frames,
            loads,
            params,
            bind: None,
            lists,
        })
    }
}

/// A buffer that [`GpuWorld::upload`] has made.
fn buf(o: &Option<wgpu::Buffer>) -> &wgpu::Buffer {
    o.as_ref().expect("made by the first upload")
}

/// The host-side arrays of one upload (see the layouts in `shaders/step.wgsl`).
struct Upload {
    globals: Vec<f64>,
    state: Vec<f64>,
    konst: Vec<f64>,
    pairs_u: Vec<u32>,
    pairs_h: Vec<f64>,
    index_u: Vec<u32>,
    wcon_u: Vec<u32>,
    wcon_x: Vec<f64>,
    params: [u32; 8],
    counts: Counts,
    /// Number of materials.
    counts_nm: u32,
    bases: lists::GlobalBases,
}

impl Upload {
    fn new(v: &DeviceView, dt: f64) -> Self {
        let p = v.particles;
        let n = p.len();
        let nm = v.materials;
        let npairs = v.pair_js.len();
        let nwc = v.wall_particle.len();
        let mut globals = vec![0.0; G_REACH + nm * nm];
        globals[..3].copy_from_slice(&v.gravity.to_array());
        globals[3] = dt;
        globals[4] = 0.5 * dt;
        globals[5] = v.half_skin * v.half_skin;
        globals[6] = v.overlap_limit;
        for (k, s) in v.shifts.iter().enumerate() {
            globals[G_SHIFTS + 3 * k..G_SHIFTS + 3 * k + 3].copy_from_slice(&s.to_array());
        }
        globals[G_REACH..G_REACH + nm * nm].copy_from_slice(&v.reach[..nm * nm]);
        let walls_base = globals.len();
        for w in v.walls {
            let tilth_dem::Boundary::Plane(pl) = &w.boundary;
            let mut e = [0.0; WALL_F];
            e[..3].copy_from_slice(&pl.point.to_array());
            e[3..6].copy_from_slice(&pl.normal.to_array());
            if let Some(x) = &pl.extent {
                // walls.rs `signed_distance`: v = n × u
                e[6..9].copy_from_slice(&x.u.to_array());
                e[9..12].copy_from_slice(&pl.normal.cross(x.u).to_array());
                e[12] = x.half_u;
                e[13] = x.half_v;
                e[14] = 1.0;
            }
            e[15] = w.material as f64;
            globals.extend_from_slice(&e);
        }
        // what the device's neighbour build reads (lists.wgsl)
        let bases = lists::GlobalBases {
            list_gap: globals.len() as u32,
            wall_gap: (globals.len() + nm * nm) as u32,
            domain: (globals.len() + 2 * nm * nm) as u32,
        };
        globals.extend_from_slice(&v.list_gap[..nm * nm]);
        globals.extend_from_slice(&v.wall_gap[..nm * nm]);
        for x in [v.domain.lo, v.domain.hi, v.domain.lengths()] {
            globals.extend_from_slice(&x.to_array());
        }
        let mut state = vec![0.0; n * ST];
        let mut konst = vec![0.0; n * KN];
        for i in 0..n {
            let s = &mut state[i * ST..(i + 1) * ST];
            for (k, x) in [
                p.pos[i],
                p.vel[i],
                p.omega[i],
                v.vel_pred[i],
                p.force[i],
                p.torque[i],
                v.at_build[i],
            ]
            .iter()
            .enumerate()
            {
                s[3 * k..3 * k + 3].copy_from_slice(&x.to_array());
            }
            s[21] = v.elastic[i];
            let k = &mut konst[i * KN..(i + 1) * KN];
            k[0] = p.radius[i];
            k[1] = p.mass[i];
            k[2] = p.inv_mass[i];
            k[3] = p.inertia[i];
            k[4] = p.inv_inertia[i];
            k[5] = p.radius[i].cbrt();
            k[6] = p.material[i] as f64;
        }
        // pairs in list order, with R*^{1/3} as the CPU's RadiusCache has it
        let mut pairs_u = Vec::with_capacity(npairs * 4);
        let mut pairs_h = vec![0.0; npairs * PH];
        let mut jcount = vec![0u32; n + 1];
        for i in 0..n {
            for k in v.pair_offsets[i] as usize..v.pair_offsets[i + 1] as usize {
                let j = v.pair_js[k] as usize;
                let law = p.material[i] as u32 * nm as u32 + p.material[j] as u32;
                let h = &v.pair_history[k];
                pairs_u.extend_from_slice(&[
                    i as u32,
                    j as u32,
                    v.pair_image[k] as u32 | (law << 8),
                    h.bonded as u32,
                ]);
                let x = &mut pairs_h[k * PH..(k + 1) * PH];
                x[..3].copy_from_slice(&h.shear);
                let (ri, rj) = (p.radius[i], p.radius[j]);
                x[3] = (ri * rj / (ri + rj)).cbrt();
                jcount[j + 1] += 1;
            }
        }
        // index: row offsets | j-role offsets | wall offsets | j-role pair indices
        let mut index_u = Vec::with_capacity(3 * (n + 1) + npairs);
        index_u.extend_from_slice(&v.pair_offsets[..n + 1]);
        for j in 0..n {
            jcount[j + 1] += jcount[j];
        }
        index_u.extend_from_slice(&jcount);
        let mut wall_off = vec![0u32; n + 1];
        for &i in v.wall_particle {
            wall_off[i as usize + 1] += 1;
        }
        for i in 0..n {
            wall_off[i + 1] += wall_off[i];
        }
        index_u.extend_from_slice(&wall_off);
        let incid_base = index_u.len();
        index_u.resize(incid_base + npairs, 0);
        let mut fill = jcount.clone();
        for k in 0..npairs {
            let j = v.pair_js[k] as usize;
            index_u[incid_base + fill[j] as usize] = k as u32;
            fill[j] += 1;
        }
        let mut wcon_u = Vec::with_capacity(nwc * 4);
        let mut wcon_x = vec![0.0; nwc * WX];
        for c in 0..nwc {
            let h = &v.wall_history[c];
            wcon_u.extend_from_slice(&[
                v.wall_particle[c],
                v.wall_index[c] as u32,
                h.bonded as u32,
                0,
            ]);
            wcon_x[c * WX + 13..c * WX + 16].copy_from_slice(&h.shear);
        }
        let params = [
            n as u32,
            npairs as u32,
            nwc as u32,
            nm as u32,
            walls_base as u32,
            (n + 1) as u32,
            2 * (n + 1) as u32,
            incid_base as u32,
        ];
        Upload {
            globals,
            state,
            konst,
            pairs_u,
            pairs_h,
            index_u,
            wcon_u,
            wcon_x,
            params,
            bases,
            counts_nm: nm as u32,
            counts: Counts {
                n,
                pairs: npairs,
                walls: nwc,
            },
        }
    }
}

impl Engine for GpuWorld {
    fn backend(&self) -> &str {
        "gpu"
    }

    fn run(&mut self, dt: f64, n: u64) -> Result<(), EngineError> {
        GpuWorld::run(self, dt, n)
    }

    fn run_summing_loads(
        &mut self,
        dt: f64,
        n: u64,
        loads: &mut LoadSum,
    ) -> Result<(), EngineError> {
        GpuWorld::run_summing_loads(self, dt, n, loads)
    }

    fn body_contacts(&mut self) -> Result<Vec<tilth_dem::bodies::BodyContact>, EngineError> {
        GpuWorld::body_contacts(self).map_err(to_gpu)
    }

    fn world(&mut self) -> Result<&World, EngineError> {
        GpuWorld::world(self).map_err(to_gpu)
    }

    fn into_world(self: Box<Self>) -> Result<World, EngineError> {
        GpuWorld::into_world(*self).map_err(to_gpu)
    }
}

/// The record layouts and flag bits the kernels share with the host, as WGSL constants that
/// [`compute_kernels`] puts in front of every kernel source: the host's constants are the one
/// definition, so a layout changed here changes on the device too.
fn layout_wgsl() -> String {
    [
        ("ST", ST),
        ("KN", KN),
        ("WX", WX),
        ("WALL_F", WALL_F),
        ("G_SHIFTS", G_SHIFTS),
        ("CU", bodies::CU),
        ("CHU", bodies::CHU),
        ("CHF", bodies::CHF),
        ("CX", bodies::CX),
        ("LP", bodies::LP),
        ("LOAD_CHUNK", tilth_dem::bodies::LOAD_CHUNK),
        ("FLAG_OVERLAP", FLAG_OVERLAP as usize),
        ("FLAG_BODY_OVERFLOW", FLAG_BODY_OVERFLOW as usize),
    ]
    .iter()
    .map(|(name, v)| format!("const {name}: u32 = {v}u;\n"))
    .collect()
}

/// A bind group layout of `entries` and one compute pipeline per entry point in `names` of the
/// WGSL `source`, with the pipeline-overridable `WORKGROUP` size (call inside a validation
/// error scope: wgpu reports a bad kernel there).
pub(crate) fn compute_kernels(
    dev: &wgpu::Device,
    label: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
    source: &str,
    names: &[&str],
    workgroup: u32,
) -> (wgpu::BindGroupLayout, Vec<wgpu::ComputePipeline>) {
    let layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries,
    });
    let pipeline_layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(format!("{}{source}", layout_wgsl()).into()),
    });
    let pipelines = names
        .iter()
        .map(|name| {
            dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(name),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(name),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[("WORKGROUP", workgroup as f64)],
                    ..Default::default()
                },
                cache: None,
            })
        })
        .collect();
    (layout, pipelines)
}

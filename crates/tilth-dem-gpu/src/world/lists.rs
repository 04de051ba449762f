//! The neighbour build on the device (issue 15, milestone 2; kernels in `shaders/lists.wgsl`).
//!
//! A build that needs no spatial sort (all but the second and every `sort_every`-th) is made
//! without moving the particle state: the device checks and wraps the positions and finds the
//! occupied box; the host reads 64 bytes (the flags and the box) and lays the CPU's cell grid
//! over it ([`tilth_dem::World::device_grid`]); the device bins the particles (counting sort by
//! integer atomics, each cell then sorted), counts and scans the rows, the wall candidates and
//! each particle's pairs as j; the host reads the three totals and grows the lists' buffers;
//! the device fills the rows in the CPU's order with their histories carried over, and lists
//! the pairs that are new. The host reads those (3 × 4 bytes a new pair), computes their
//! R*^{1/3} with `f64::cbrt` as the CPU's law does (f64 cube roots are not reliable on
//! Vulkan drivers; a carried pair keeps its value), and the device puts them in place.
//!
//! Both the particle–particle list and the particle–wall candidate list are built here. The
//! lists are the CPU's, pair for pair and in the same order, with the same histories, so the
//! forces stay the CPU's bit for bit. A particle that is not finite, left the domain, or is
//! more than a period outside a periodic axis hands the build to the host (which gives the
//! CPU's diagnosis, or wraps it). The spatial sort stays a host build at its own frequency.

use glam::DVec3;

use super::{buf, per_thread, GpuWorld, PH, PX, WX};
use crate::error::GpuError;

/// Threads per workgroup and entries per block of the scans and the box reduction (fixed:
/// integer sums and min/max are exact, so they need not follow the step's workgroup size).
pub(super) const SCAN_BLOCK: usize = 1024;
/// Flag bits of the build (besides the step's).
const FLAG_BAD: u32 = 4;
const FLAG_FAR: u32 = 8;
/// Bytes per slot of the build's parameter buffer (the uniform-offset alignment).
const SLOT: u64 = 256;
/// Parameter slots: the build's, then one per scan.
const SLOTS: usize = 6;
const SLOT_CELLS: usize = 1;
const SLOT_ROWS: usize = 2;
const SLOT_NEW: usize = 3;
const SLOT_WALLS: usize = 4;
const SLOT_JROLE: usize = 5;
/// f64 slots of `build_f` before the box partials.
const BF_PARTIALS: usize = 16;

/// The kernels of `shaders/lists.wgsl`, by index.
pub(super) const LIST_KERNELS: [&str; 15] = [
    "build_check",
    "build_wrap",
    "bounds_partial",
    "bounds_final",
    "bin_count",
    "scan_blocks",
    "scan_sums",
    "scan_add",
    "bin_fill",
    "cell_sort",
    "row_count",
    "row_fill",
    "jrole_fill",
    "jrole_sort",
    "scatter_rstar",
];
const K_CHECK: usize = 0;
const K_WRAP: usize = 1;
const K_BOUNDS: usize = 2;
const K_BOUNDS_FINAL: usize = 3;
const K_BIN_COUNT: usize = 4;
const K_SCAN_BLOCKS: usize = 5;
const K_SCAN_SUMS: usize = 6;
const K_SCAN_ADD: usize = 7;
const K_BIN_FILL: usize = 8;
const K_CELL_SORT: usize = 9;
const K_ROW_COUNT: usize = 10;
const K_ROW_FILL: usize = 11;
const K_JROLE_FILL: usize = 12;
const K_JROLE_SORT: usize = 13;
const K_SCATTER: usize = 14;

/// Indices of the fields of `BuildParams` (lists.wgsl).
mod bp {
    pub const N: usize = 0;
    pub const NM: usize = 1;
    pub const NWALLS: usize = 2;
    pub const WALLS_BASE: usize = 3;
    pub const NCELL: usize = 4;
    pub const GRID: usize = 5;
    pub const PERIODIC: usize = 8;
    pub const LIST_GAP_BASE: usize = 9;
    pub const WALL_GAP_BASE: usize = 10;
    pub const DOM_BASE: usize = 11;
    pub const W_CELL: usize = 12;
    pub const W_CURSOR: usize = 13;
    pub const W_ITEMS: usize = 14;
    pub const W_CELLOF: usize = 15;
    pub const W_ROW: usize = 16;
    pub const W_NEW: usize = 17;
    pub const W_WALL: usize = 18;
    pub const W_JROLE: usize = 19;
    pub const W_JCUR: usize = 20;
    pub const W_SUMS: usize = 21;
    pub const O_ROW: usize = 22;
    pub const O_WALL: usize = 23;
    pub const O_PAIRS_U: usize = 24;
    pub const O_WCON_U: usize = 25;
    pub const OF_PAIRS_H: usize = 26;
    pub const OF_WCON_X: usize = 27;
    pub const JROLE_BASE: usize = 28;
    pub const WALL_OFF_BASE: usize = 29;
    pub const INCID_BASE: usize = 30;
    pub const NPAIRS: usize = 31;
    pub const NNEW: usize = 32;
    pub const SCAN_BASE: usize = 33;
    pub const SCAN_LEN: usize = 34;
    pub const VALS_BASE: usize = 35;
    pub const NPARTS: usize = 36;
}

/// Where the build's tables lie in the step's globals buffer (set by each upload).
#[derive(Clone, Copy, Default)]
pub(super) struct GlobalBases {
    pub list_gap: u32,
    pub wall_gap: u32,
    pub domain: u32,
}

/// How many neighbour builds a [`GpuWorld`] made on the device and on the host.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ListBuilds {
    /// Builds made by the device's kernels (no spatial sort due).
    pub device: u64,
    /// Builds made by the host mirror (the first, those with a spatial sort, those handed
    /// back by the device, or all of them with [`GpuWorld::set_device_lists`] off).
    pub host: u64,
}

/// The device build's pipelines, buffers and host scratch.
pub(super) struct ListBuild {
    pipelines: Vec<wgpu::ComputePipeline>,
    layout: wgpu::BindGroupLayout,
    /// `SLOTS` parameter slots of `SLOT` bytes (bound with a dynamic offset).
    uniform: wgpu::Buffer,
    /// u32 scratch of the build (cells, counts, scans), accessed atomically.
    work: Option<wgpu::Buffer>,
    /// The previous lists' u32 parts (row and wall offsets, pairs_u, wcon_u) and f64 parts
    /// (pairs_h, wcon_x), copied there before the new lists are written.
    old_u: Option<wgpu::Buffer>,
    old_f: Option<wgpu::Buffer>,
    /// f64 scratch: grid, box, box partials, new pairs' R*^{1/3}.
    build_f: Option<wgpu::Buffer>,
    /// The new pairs: (pair index, i, j).
    newl: Option<wgpu::Buffer>,
    /// The binned cells the searches read (starts, then members).
    cells: Option<wgpu::Buffer>,
    /// Read-back staging.
    staging: Option<wgpu::Buffer>,
    /// Made on first use and after any of its buffers was reallocated.
    pub bind: Option<wgpu::BindGroup>,
    slots: [[u32; 64]; SLOTS],
    bytes: Vec<u8>,
    vals: Vec<f64>,
    pub bases: GlobalBases,
    pub builds: ListBuilds,
    /// Build the lists on the device when no sort is due.
    pub on_device: bool,
}

const LISTS_WGSL: &str = concat!(
    include_str!("../shaders/lists.wgsl"),
    include_str!("../shaders/scan.wgsl")
);

impl ListBuild {
    /// Compiles the build's kernels with `workgroup` threads for the per-particle, per-cell
    /// and per-pair ones.
    pub fn new(dev: &wgpu::Device, workgroup: u32) -> Result<Self, GpuError> {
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
        let read_only = [0u32, 2, 10, 11];
        let mut entries: Vec<wgpu::BindGroupLayoutEntry> = (0..14u32)
            .chain([15])
            .map(|b| storage(b, read_only.contains(&b)))
            .collect();
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 14,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: true,
                min_binding_size: std::num::NonZeroU64::new(SLOT),
            },
            count: None,
        });
        let scope = dev.push_error_scope(wgpu::ErrorFilter::Validation);
        let (layout, pipelines) =
            super::compute_kernels(dev, "lists", &entries, LISTS_WGSL, &LIST_KERNELS, workgroup);
        let uniform = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("list build params"),
            size: SLOT * SLOTS as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Kernel {
                kernel: "lists",
                reason: e.to_string(),
            });
        }
        Ok(ListBuild {
            pipelines,
            layout,
            uniform,
            work: None,
            old_u: None,
            old_f: None,
            build_f: None,
            newl: None,
            cells: None,
            staging: None,
            bind: None,
            slots: [[0; 64]; SLOTS],
            bytes: Vec::new(),
            vals: Vec::new(),
            bases: GlobalBases::default(),
            builds: ListBuilds::default(),
            on_device: true,
        })
    }
}

/// Makes `slot` hold at least `len` bytes (a new, empty buffer with a quarter to spare when it
/// does not); true when it was reallocated.
pub(super) fn grow(
    dev: &wgpu::Device,
    slot: &mut Option<wgpu::Buffer>,
    label: &str,
    len: usize,
    usage: wgpu::BufferUsages,
) -> Result<bool, GpuError> {
    let limit = dev
        .limits()
        .max_storage_buffer_binding_size
        .min(dev.limits().max_buffer_size);
    let size = (len as u64).max(32).next_multiple_of(256);
    if size > limit {
        return Err(GpuError::Input(format!(
            "the {label} buffer needs {:.1} MB, beyond the {:.1} MB this device binds per buffer: run fewer particles on it",
            size as f64 / 1e6,
            limit as f64 / 1e6
        )));
    }
    if slot.as_ref().is_some_and(|b| b.size() >= size) {
        return Ok(false);
    }
    let capacity = (size + size / 4).next_multiple_of(256).min(limit);
    *slot = Some(dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: capacity,
        usage,
        mapped_at_creation: false,
    }));
    Ok(true)
}

/// Storage usage of the build's and the step's buffers.
pub(super) const RW: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_DST)
    .union(wgpu::BufferUsages::COPY_SRC);

/// Workgroups of a fixed-size (SCAN_BLOCK entries) kernel over `len` entries of a `build`
/// (e.g. "neighbour build", "tool candidate build"), whose entries are `what`.
pub(super) fn scan_blocks(len: usize, build: &str, what: &str) -> Result<u32, GpuError> {
    let nb = len.div_ceil(SCAN_BLOCK);
    if nb > 65_535 {
        return Err(GpuError::Input(format!(
            "a {build} over {len} entries ({what}) is beyond the device build's range [0, {}]",
            65_535 * SCAN_BLOCK
        )));
    }
    Ok(nb as u32)
}

fn blocks(len: usize) -> Result<u32, GpuError> {
    scan_blocks(len, "neighbour build", "cells or particles")
}

impl GpuWorld {
    /// The neighbour build of the step whose drift asked for it, on the device (see the
    /// module notes). `Ok(false)`: the host must make it (a particle not finite, outside the
    /// domain, or beyond a period of a periodic axis); the device state is then unchanged.
    pub(super) fn device_build(&mut self) -> Result<bool, GpuError> {
        let dev = self.ctx.device.clone();
        let q = self.ctx.queue.clone();
        let c = self.counts;
        let n = c.n;
        let (nm, nwalls, periodic) = {
            let v = self.host.device_view();
            let p = v.domain.periodic;
            (
                v.materials,
                v.walls.len(),
                p[0] as u32 | (p[1] as u32) << 1 | (p[2] as u32) << 2,
            )
        };
        let nparts = blocks(n)? as usize;
        // scratch that holds its contents over the build only
        let mut grown = false;
        let lb = &mut self.lists;
        grown |= grow(
            &dev,
            &mut lb.old_u,
            "previous lists (u32)",
            (2 * (n + 1) + 4 * c.pairs + 4 * c.walls) * 4,
            RW,
        )?;
        grown |= grow(
            &dev,
            &mut lb.old_f,
            "previous lists (f64)",
            (PH * c.pairs + WX * c.walls) * 8,
            RW,
        )?;
        grown |= grow(
            &dev,
            &mut lb.build_f,
            "list build f64",
            (BF_PARTIALS + 6 * nparts) * 8,
            RW,
        )?;
        grown |= grow(&dev, &mut lb.newl, "new pairs", 12, RW)?;
        let staging_usage = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        grow(&dev, &mut lb.staging, "list read back", 64, staging_usage)?;

        // A: check, wrap, box
        let s0 = &mut lb.slots[0];
        s0.fill(0);
        s0[bp::N] = n as u32;
        s0[bp::NM] = nm as u32;
        s0[bp::NWALLS] = nwalls as u32;
        s0[bp::WALLS_BASE] = self.step_params[4];
        s0[bp::PERIODIC] = periodic;
        s0[bp::LIST_GAP_BASE] = lb.bases.list_gap;
        s0[bp::WALL_GAP_BASE] = lb.bases.wall_gap;
        s0[bp::DOM_BASE] = lb.bases.domain;
        s0[bp::NPARTS] = nparts as u32;
        let s0 = *s0;
        q.write_buffer(&lb.uniform, 0, bytemuck::cast_slice(&s0));
        q.write_buffer(&self.flags, 0, bytemuck::cast_slice(&[0u32; 4]));
        // the work and cells buffers are sized at B; placeholders keep the bind group complete
        grown |= grow(&dev, &mut self.lists.work, "list build u32", 4 * 64, RW)?;
        grown |= grow(&dev, &mut self.lists.cells, "cells", 4 * 64, RW)?;
        if grown {
            self.lists.bind = None;
        }
        self.list_bind();
        let mut enc = dev.create_command_encoder(&Default::default());
        {
            let lb = &self.lists;
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_bind_group(0, lb.bind.as_ref(), &[0]);
            per_thread(&mut pass, &self.lists.pipelines[K_CHECK], n, self.workgroup);
            per_thread(&mut pass, &self.lists.pipelines[K_WRAP], n, self.workgroup);
            pass.set_pipeline(&lb.pipelines[K_BOUNDS]);
            pass.dispatch_workgroups(nparts as u32, 1, 1);
            pass.set_pipeline(&lb.pipelines[K_BOUNDS_FINAL]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        let lb = &self.lists;
        let staging = lb.staging.as_ref().expect("made above");
        enc.copy_buffer_to_buffer(&self.flags, 0, staging, 0, 16);
        enc.copy_buffer_to_buffer(buf(&lb.build_f), 48, staging, 16, 48);
        q.submit([enc.finish()]);
        self.read_staging(64)?;
        let b = &self.lists.bytes;
        let flags = bytemuck::pod_read_unaligned::<u32>(&b[..4]);
        if flags & (FLAG_BAD | FLAG_FAR) != 0 {
            return Ok(false);
        }
        let f = |k: usize| bytemuck::pod_read_unaligned::<f64>(&b[16 + 8 * k..24 + 8 * k]);
        let lo = DVec3::new(f(0), f(1), f(2));
        let hi = DVec3::new(f(3), f(4), f(5));

        // B: bin, count, scan
        let g = self.host.device_grid(lo, hi);
        let ncell = g.n[0] * g.n[1] * g.n[2];
        let full = g.full_n[0] * g.full_n[1] * g.full_n[2];
        blocks(full + 1)?;
        let w_cell = 0;
        let w_cursor = w_cell + full + 1;
        let w_items = w_cursor + full;
        let w_cellof = w_items + n;
        let w_row = w_cellof + n;
        let w_new = w_row + n + 1;
        let w_wall = w_new + n + 1;
        let w_jrole = w_wall + n + 1;
        let w_jcur = w_jrole + n + 1;
        let w_sums = w_jcur + n;
        let w_len = w_sums + (full.max(n) + 1).div_ceil(SCAN_BLOCK) + 1;
        let cells_len = (full + 1 + n) * 4;
        if grow(&dev, &mut self.lists.work, "list build u32", w_len * 4, RW)?
            | grow(&dev, &mut self.lists.cells, "cells", cells_len, RW)?
        {
            self.lists.bind = None;
            self.list_bind();
        }
        let lb = &mut self.lists;
        let o_wall = n + 1;
        let o_pairs_u = 2 * (n + 1);
        let o_wcon_u = o_pairs_u + 4 * c.pairs;
        let s = &mut lb.slots[0];
        s[bp::NCELL] = ncell as u32;
        for a in 0..3 {
            s[bp::GRID + a] = g.n[a] as u32;
        }
        for (k, v) in [
            (bp::W_CELL, w_cell),
            (bp::W_CURSOR, w_cursor),
            (bp::W_ITEMS, w_items),
            (bp::W_CELLOF, w_cellof),
            (bp::W_ROW, w_row),
            (bp::W_NEW, w_new),
            (bp::W_WALL, w_wall),
            (bp::W_JROLE, w_jrole),
            (bp::W_JCUR, w_jcur),
            (bp::W_SUMS, w_sums),
            (bp::O_ROW, 0),
            (bp::O_WALL, o_wall),
            (bp::O_PAIRS_U, o_pairs_u),
            (bp::O_WCON_U, o_wcon_u),
            (bp::OF_PAIRS_H, 0),
            (bp::OF_WCON_X, PH * c.pairs),
            (bp::JROLE_BASE, n + 1),
            (bp::WALL_OFF_BASE, 2 * (n + 1)),
            (bp::INCID_BASE, 3 * (n + 1)),
        ] {
            s[k] = v as u32;
        }
        let base = *s;
        for (slot, at, len) in [
            (SLOT_CELLS, w_cell, ncell),
            (SLOT_ROWS, w_row, n),
            (SLOT_NEW, w_new, n),
            (SLOT_WALLS, w_wall, n),
            (SLOT_JROLE, w_jrole, n),
        ] {
            let s = &mut lb.slots[slot];
            *s = base;
            s[bp::SCAN_BASE] = at as u32;
            s[bp::SCAN_LEN] = len as u32;
        }
        q.write_buffer(&lb.uniform, 0, bytemuck::cast_slice(&lb.slots));
        let mut grid_f = [0.0f64; 6];
        grid_f[..3].copy_from_slice(&g.origin.to_array());
        grid_f[3..].copy_from_slice(&g.inv_size.to_array());
        q.write_buffer(buf(&lb.build_f), 0, bytemuck::cast_slice(&grid_f));
        let mut enc = dev.create_command_encoder(&Default::default());
        {
            // the previous lists, read while the new ones are written
            let (bu, bf) = (buf(&lb.old_u), buf(&lb.old_f));
            let b = &self.bufs;
            let mut copy = |src: &wgpu::Buffer, from: usize, dst: &wgpu::Buffer, to: usize, len| {
                if len > 0 {
                    enc.copy_buffer_to_buffer(src, from as u64, dst, to as u64, len as u64);
                }
            };
            copy(buf(&b.index_u), 0, bu, 0, (n + 1) * 4);
            copy(
                buf(&b.index_u),
                2 * (n + 1) * 4,
                bu,
                o_wall * 4,
                (n + 1) * 4,
            );
            copy(buf(&b.pairs_u), 0, bu, o_pairs_u * 4, c.pairs * 16);
            copy(buf(&b.wcon_u), 0, bu, o_wcon_u * 4, c.walls * 16);
            copy(buf(&b.pairs_h), 0, bf, 0, c.pairs * PH * 8);
            copy(buf(&b.wcon_x), 0, bf, PH * c.pairs * 8, c.walls * WX * 8);
        }
        let work = buf(&lb.work);
        let clear = |enc: &mut wgpu::CommandEncoder, at: usize, len: usize| {
            if len > 0 {
                enc.clear_buffer(work, at as u64 * 4, Some(len as u64 * 4));
            }
        };
        clear(&mut enc, w_cell, ncell + 1);
        clear(&mut enc, w_cursor, ncell);
        clear(&mut enc, w_jrole, n + 1);
        clear(&mut enc, w_jcur, n);
        {
            let lb = &self.lists;
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_bind_group(0, lb.bind.as_ref(), &[0]);
            per_thread(
                &mut pass,
                &self.lists.pipelines[K_BIN_COUNT],
                n,
                self.workgroup,
            );
            self.scan(&mut pass, SLOT_CELLS, ncell)?;
            pass.set_bind_group(0, lb.bind.as_ref(), &[0]);
            per_thread(
                &mut pass,
                &self.lists.pipelines[K_BIN_FILL],
                n,
                self.workgroup,
            );
            per_thread(
                &mut pass,
                &self.lists.pipelines[K_CELL_SORT],
                ncell,
                self.workgroup,
            );
            per_thread(
                &mut pass,
                &self.lists.pipelines[K_ROW_COUNT],
                n,
                self.workgroup,
            );
            for slot in [SLOT_ROWS, SLOT_NEW, SLOT_WALLS, SLOT_JROLE] {
                self.scan(&mut pass, slot, n)?;
            }
        }
        let lb = &self.lists;
        let staging = lb.staging.as_ref().expect("made above");
        let work = buf(&lb.work);
        for (k, at) in [w_row, w_new, w_wall].iter().enumerate() {
            enc.copy_buffer_to_buffer(work, (at + n) as u64 * 4, staging, 4 * k as u64, 4);
        }
        q.submit([enc.finish()]);
        self.read_staging(12)?;
        let b = &self.lists.bytes;
        let total = |k: usize| bytemuck::pod_read_unaligned::<u32>(&b[4 * k..4 * k + 4]) as usize;
        let (np, nnew, nw) = (total(0), total(1), total(2));

        // C: fill
        let mut grown = false;
        {
            let b = &mut self.bufs;
            grown |= grow(&dev, &mut b.pairs_u, "pairs u32", np * 16, RW)?;
            grown |= grow(&dev, &mut b.pairs_h, "pair histories", np * PH * 8, RW)?;
            grown |= grow(&dev, &mut b.pairs_x, "pairs f64", np * PX * 8, RW)?;
            grown |= grow(&dev, &mut b.index_u, "index", (3 * (n + 1) + np) * 4, RW)?;
            grown |= grow(&dev, &mut b.wcon_u, "walls u32", nw * 16, RW)?;
            grown |= grow(&dev, &mut b.wcon_x, "walls f64", nw * WX * 8, RW)?;
        }
        let vals_base = BF_PARTIALS + 6 * nparts;
        let lb = &mut self.lists;
        let lists_grown = grow(&dev, &mut lb.newl, "new pairs", nnew * 12, RW)?
            | grow(
                &dev,
                &mut lb.build_f,
                "list build f64",
                (vals_base + nnew) * 8,
                RW,
            )?
            | grow(
                &dev,
                &mut lb.staging,
                "list read back",
                (nnew * 12).max(64),
                staging_usage,
            )?;
        if grown {
            self.step_bind();
        }
        if grown || lists_grown {
            self.lists.bind = None;
            self.list_bind();
        }
        let lb = &mut self.lists;
        let s = &mut lb.slots[0];
        s[bp::NPAIRS] = np as u32;
        s[bp::NNEW] = nnew as u32;
        s[bp::VALS_BASE] = vals_base as u32;
        q.write_buffer(&lb.uniform, 0, bytemuck::cast_slice(&lb.slots[0]));
        let mut enc = dev.create_command_encoder(&Default::default());
        {
            let lb = &self.lists;
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_bind_group(0, lb.bind.as_ref(), &[0]);
            per_thread(
                &mut pass,
                &self.lists.pipelines[K_ROW_FILL],
                n,
                self.workgroup,
            );
            per_thread(
                &mut pass,
                &self.lists.pipelines[K_JROLE_FILL],
                np,
                self.workgroup,
            );
            per_thread(
                &mut pass,
                &self.lists.pipelines[K_JROLE_SORT],
                n,
                self.workgroup,
            );
        }
        let lb = &self.lists;
        if nnew > 0 {
            let staging = lb.staging.as_ref().expect("made above");
            enc.copy_buffer_to_buffer(buf(&lb.newl), 0, staging, 0, nnew as u64 * 12);
        }
        q.submit([enc.finish()]);
        if nnew > 0 {
            // D: the new pairs' R*^{1/3}, as Upload::new computes them
            self.read_staging(nnew * 12)?;
            let lb = &mut self.lists;
            let radius = &self.host.device_view().particles.radius;
            lb.vals.clear();
            for t in lb.bytes.chunks_exact(12) {
                let i = bytemuck::pod_read_unaligned::<u32>(&t[4..8]) as usize;
                let j = bytemuck::pod_read_unaligned::<u32>(&t[8..12]) as usize;
                let (ri, rj) = (radius[i], radius[j]);
                lb.vals.push((ri * rj / (ri + rj)).cbrt());
            }
            q.write_buffer(
                buf(&lb.build_f),
                vals_base as u64 * 8,
                bytemuck::cast_slice(&lb.vals),
            );
            let mut enc = dev.create_command_encoder(&Default::default());
            {
                let lb = &self.lists;
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_bind_group(0, lb.bind.as_ref(), &[0]);
                per_thread(
                    &mut pass,
                    &self.lists.pipelines[K_SCATTER],
                    nnew,
                    self.workgroup,
                );
            }
            q.submit([enc.finish()]);
        }
        self.counts.pairs = np;
        self.counts.walls = nw;
        self.step_params[1] = np as u32;
        self.step_params[2] = nw as u32;
        q.write_buffer(&self.params, 0, bytemuck::cast_slice(&self.step_params));
        self.host_stale = true;
        Ok(true)
    }

    /// The exclusive scan of the section of parameter slot `slot` (`len` entries; the total
    /// after them), in three kernels. Leaves that slot's parameters bound.
    fn scan(&self, pass: &mut wgpu::ComputePass, slot: usize, len: usize) -> Result<(), GpuError> {
        let lb = &self.lists;
        let nb = blocks(len)?;
        pass.set_bind_group(0, lb.bind.as_ref(), &[(slot as u64 * SLOT) as u32]);
        if nb > 0 {
            pass.set_pipeline(&lb.pipelines[K_SCAN_BLOCKS]);
            pass.dispatch_workgroups(nb, 1, 1);
        }
        pass.set_pipeline(&lb.pipelines[K_SCAN_SUMS]);
        pass.dispatch_workgroups(1, 1, 1);
        if nb > 0 {
            pass.set_pipeline(&lb.pipelines[K_SCAN_ADD]);
            pass.dispatch_workgroups(nb, 1, 1);
        }
        Ok(())
    }

    /// Waits for the last submission and copies the first `len` bytes of the staging buffer
    /// into `lists.bytes`.
    fn read_staging(&mut self, len: usize) -> Result<(), GpuError> {
        let lb = &mut self.lists;
        let staging = lb.staging.as_ref().expect("made by the build");
        {
            let view = crate::contact::map_read(
                &self.ctx,
                staging.slice(..len as u64),
                "list build read back",
            )?;
            lb.bytes.clear();
            lb.bytes.extend_from_slice(&view);
        }
        staging.unmap();
        Ok(())
    }

    /// Makes the build's bind group when it has none.
    fn list_bind(&mut self) {
        if self.lists.bind.is_some() {
            return;
        }
        use crate::contact::entry;
        let b = &self.bufs;
        let lb = &self.lists;
        lb.work.as_ref().expect("grown before");
        self.lists.bind = Some(
            self.ctx
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("lists"),
                    layout: &lb.layout,
                    entries: &[
                        entry(0, buf(&b.globals)),
                        entry(1, buf(&b.state)),
                        entry(2, buf(&b.konst)),
                        entry(3, buf(&b.index_u)),
                        entry(4, buf(&b.pairs_u)),
                        entry(5, buf(&b.pairs_h)),
                        entry(6, buf(&b.wcon_u)),
                        entry(7, buf(&b.wcon_x)),
                        entry(8, &self.flags),
                        entry(9, buf(&lb.work)),
                        entry(10, buf(&lb.old_u)),
                        entry(11, buf(&lb.old_f)),
                        entry(12, buf(&lb.build_f)),
                        entry(13, buf(&lb.newl)),
                        entry(15, buf(&lb.cells)),
                        wgpu::BindGroupEntry {
                            binding: 14,
                            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                buffer: &lb.uniform,
                                offset: 0,
                                size: std::num::NonZeroU64::new(SLOT),
                            }),
                        },
                    ],
                }),
        );
    }
}

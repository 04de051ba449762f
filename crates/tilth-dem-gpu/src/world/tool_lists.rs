//! The tools' candidate lists built on the device (issue 15; kernels in
//! `shaders/tool_lists.wgsl`, whose notes give what each computes).
//!
//! When the host's rebuild decision (`BodyLists::due`, unchanged: after a neighbour build, or
//! when a body moved so far since its build that a triangle within reach could be missing)
//! asks for a build while the state is on the device, the device builds the lists of
//! `BodyLists::build` (the CPU's `BodyContacts::build_body`): the same candidates in the same
//! order (body, slot, part), the same near-triangle lists in the BVH's order, the per-patch
//! histories carried over from the old list by (slot, body, part) — the slots do not change
//! between host uploads, so that is the host's (particle id, body, part) — only where the old
//! candidate touched a patch. One small read per build (the two totals, to size the lists);
//! the rows are read back only when the host needs them (a download, the contacts, the
//! per-triangle forces).
//!
//! The meshes are rigid: each part's triangles are uploaded once as a tree in the body frame
//! ([`ToolTree`]), and each build uploads only the bodies' poses and the parts' world boxes.
//! A part whose BVH order cannot be read (never for a valid mesh) turns the device build off:
//! every build is then the host's, counted in [`CandidateBuilds::host`].

use tilth_dem::World;
use tilth_geom::Aabb;

use super::bodies::{CHF, CHU, CU};
use super::lists::{grow, RW};
use super::{buf, compute_kernels, per_thread, GpuWorld};
use crate::contact::{entry, map_read, read_back};
use crate::error::GpuError;

const TOOL_LISTS_WGSL: &str = concat!(
    include_str!("../shaders/pose.wgsl"),
    include_str!("../shaders/tool_lists.wgsl"),
    include_str!("../shaders/scan.wgsl")
);
const KERNELS: [&str; 7] = [
    "tl_count",
    "tl_totals",
    "tl_scan_blocks",
    "tl_scan_sums",
    "tl_scan_add",
    "tl_fill",
    "tl_index",
];
const K_COUNT: usize = 0;
const K_TOTALS: usize = 1;
const K_SCAN_BLOCKS: usize = 2;
const K_SCAN_SUMS: usize = 3;
const K_SCAN_ADD: usize = 4;
const K_FILL: usize = 5;
const K_INDEX: usize = 6;
/// The scanned sections of the build's counts: candidates C, near triangles T, per particle P.
const SCAN_SECTIONS: u32 = 3;
/// Storage buffers the build binds.
pub(super) const TOOL_LIST_STORAGE_BUFFERS: u32 = 13;
/// Items per leaf of the device's tree.
const LEAF: usize = 4;

/// How many tool candidate builds a [`GpuWorld`] made on the device and on the host.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CandidateBuilds {
    /// Builds made by the device's kernels.
    pub device: u64,
    /// Builds made on the host: at every upload (the first, after a host neighbour build, a
    /// new time step), and every due build when the device build is off.
    pub host: u64,
    /// Device builds checked against the host's build of the same state
    /// ([`GpuWorld::set_verify_candidates`]).
    pub verified: u64,
}

/// Each part's triangles as the device's candidate build reads them (layouts in
/// `shaders/tool_lists.wgsl`): a balanced tree over the part's BVH items in their order.
#[derive(Default)]
pub(super) struct ToolTree {
    pub tree_u: Vec<u32>,
    pub tree_f: Vec<f64>,
    pub part_tab: u32,
    pub node_tab: u32,
    pub item_tab: u32,
    pub nodef: u32,
    pub itemf: u32,
    /// Every part's BVH order was read (a permutation of its triangles).
    pub ok: bool,
}

impl ToolTree {
    /// The tree of `world`'s bodies. A part's BVH order is what `Mesh::triangles_near` returns
    /// for a ball that touches every box (radius f64::MAX: r² = ∞).
    pub fn new(world: &World) -> ToolTree {
        let bodies = world.bodies();
        let nb = bodies.len();
        let nparts: usize = bodies.iter().map(|b| b.parts.len()).sum();
        let mut t = ToolTree {
            ok: true,
            ..ToolTree::default()
        };
        let (mut nodes_u, mut nodes_f) = (Vec::new(), Vec::new());
        let (mut items_u, mut items_f) = (Vec::new(), Vec::new());
        let mut parts = Vec::with_capacity(4 * nparts);
        let mut part_boxes = Vec::with_capacity(6 * nparts);
        let (mut gp, mut tri0) = (0u32, 0u32);
        let mut order = Vec::new();
        for (b, body) in bodies.iter().enumerate() {
            t.tree_u.extend_from_slice(&[gp, body.parts.len() as u32]);
            for part in &body.parts {
                let m = &part.mesh;
                let bb = m.bounding_box();
                part_boxes.extend_from_slice(&bb.min.to_array());
                part_boxes.extend_from_slice(&bb.max.to_array());
                order.clear();
                m.triangles_near(bb.center(), f64::MAX, &mut order);
                let mut seen = vec![false; m.triangle_count()];
                for &k in &order {
                    if let Some(s) = seen.get_mut(k as usize) {
                        *s = true;
                    }
                }
                if order.len() != m.triangle_count() || seen.iter().any(|s| !s) {
                    t.ok = false;
                }
                let first_item = items_u.len() as u32;
                let boxes: Vec<Aabb> = order
                    .iter()
                    .map(|&k| Aabb::from_points(m.triangle_corners(k as usize)))
                    .collect();
                for (&k, bx) in order.iter().zip(&boxes) {
                    items_u.push(k);
                    items_f.extend_from_slice(&bx.min.to_array());
                    items_f.extend_from_slice(&bx.max.to_array());
                }
                parts.extend_from_slice(&[(nodes_u.len() / 2) as u32, tri0, b as u32, 0]);
                tree_node(
                    &mut nodes_u,
                    &mut nodes_f,
                    &boxes,
                    first_item,
                    0,
                    boxes.len(),
                );
                gp += 1;
                tri0 += m.triangle_count() as u32;
            }
        }
        t.part_tab = (2 * nb) as u32;
        t.tree_u.extend_from_slice(&parts);
        t.node_tab = t.tree_u.len() as u32;
        t.tree_u.extend_from_slice(&nodes_u);
        t.item_tab = t.tree_u.len() as u32;
        t.tree_u.extend_from_slice(&items_u);
        t.tree_f = part_boxes;
        t.nodef = t.tree_f.len() as u32;
        t.tree_f.extend_from_slice(&nodes_f);
        t.itemf = t.tree_f.len() as u32;
        t.tree_f.extend_from_slice(&items_f);
        t
    }
}

/// Appends the node over items `lo..hi` (of `boxes`; global items from `first`) and its
/// subtree, depth first with the left child after its parent: a leaf (first item, count) of
/// at most [`LEAF`] items, else (right child, 0). An empty part gets one empty-box leaf, which
/// no ball touches.
fn tree_node(
    nodes_u: &mut Vec<u32>,
    nodes_f: &mut Vec<f64>,
    boxes: &[Aabb],
    first: u32,
    lo: usize,
    hi: usize,
) {
    let bounds = boxes[lo..hi].iter().fold(Aabb::EMPTY, |a, b| a.union(*b));
    let me = nodes_u.len();
    nodes_f.extend_from_slice(&bounds.min.to_array());
    nodes_f.extend_from_slice(&bounds.max.to_array());
    if hi - lo <= LEAF {
        nodes_u.extend_from_slice(&[first + lo as u32, (hi - lo) as u32]);
        return;
    }
    nodes_u.extend_from_slice(&[0, 0]);
    let mid = lo + (hi - lo) / 2;
    tree_node(nodes_u, nodes_f, boxes, first, lo, mid);
    nodes_u[me] = (nodes_u.len() / 2) as u32;
    tree_node(nodes_u, nodes_f, boxes, first, mid, hi);
}

/// The device build's pipelines and buffers.
pub(super) struct CandidateBuild {
    pipelines: Vec<wgpu::ComputePipeline>,
    layout: wgpu::BindGroupLayout,
    tree_u: wgpu::Buffer,
    tree_f: wgpu::Buffer,
    params: wgpu::Buffer,
    build_f: Option<wgpu::Buffer>,
    old_u: Option<wgpu::Buffer>,
    old_hu: Option<wgpu::Buffer>,
    old_h: Option<wgpu::Buffer>,
    work: Option<wgpu::Buffer>,
    staging: Option<wgpu::Buffer>,
    tree: ToolTree,
    /// Per-build inputs (reused).
    frame: Vec<f64>,
    pub builds: CandidateBuilds,
    /// Build the candidates on the device when due (the default).
    pub on_device: bool,
    /// Check every device build against the host's ([`GpuWorld::set_verify_candidates`]).
    pub verify: bool,
}

impl CandidateBuild {
    /// Compiles the build's kernels (only for a world with bodies) and uploads the tree.
    pub fn new(dev: &wgpu::Device, world: &World, workgroup: u32) -> Result<Self, GpuError> {
        use wgpu::util::DeviceExt;
        let tree = if world.bodies().is_empty() {
            ToolTree::default()
        } else {
            ToolTree::new(world)
        };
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
        let mut entries: Vec<_> = (0..TOOL_LIST_STORAGE_BUFFERS)
            .map(|b| storage(b, b <= 7))
            .collect();
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 13,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        });
        let (layout, pipelines) = if tree.ok {
            let scope = dev.push_error_scope(wgpu::ErrorFilter::Validation);
            let made = compute_kernels(
                dev,
                "tool lists",
                &entries,
                TOOL_LISTS_WGSL,
                &KERNELS,
                workgroup,
            );
            if let Some(e) = pollster::block_on(scope.pop()) {
                return Err(GpuError::Kernel {
                    kernel: "tool lists",
                    reason: e.to_string(),
                });
            }
            made
        } else {
            let layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("tool lists"),
                entries: &entries,
            });
            (layout, Vec::new())
        };
        let init = |label: &str, bytes: &[u8]| {
            let bytes = if bytes.is_empty() {
                &[0u8; 32][..]
            } else {
                bytes
            };
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        Ok(CandidateBuild {
            tree_u: init("tool tree u32", bytemuck::cast_slice(&tree.tree_u)),
            tree_f: init("tool tree f64", bytemuck::cast_slice(&tree.tree_f)),
            params: dev.create_buffer(&wgpu::BufferDescriptor {
                label: Some("tool list params"),
                size: 48,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            pipelines,
            layout,
            build_f: None,
            old_u: None,
            old_hu: None,
            old_h: None,
            work: None,
            staging: None,
            on_device: tree.ok,
            tree,
            frame: Vec::new(),
            builds: CandidateBuilds::default(),
            verify: false,
        })
    }
}

impl GpuWorld {
    /// With `on` (the default), the due tool candidate builds are made by the device; without,
    /// by the host from the mirror (the state downloaded and uploaded again). The lists, and so
    /// the results, are the same bits either way.
    pub fn set_device_candidates(&mut self, on: bool) {
        self.cands.on_device = on && self.cands.tree.ok;
    }

    /// With `on`, every device candidate build is checked against the host's build of the same
    /// state (rows, near triangles, histories, each particle's candidates); a difference is an
    /// error. For tests: each check downloads the state.
    pub fn set_verify_candidates(&mut self, on: bool) {
        self.cands.verify = on;
    }

    /// The tool candidate builds made so far by the device and by the host.
    pub fn candidate_builds(&self) -> CandidateBuilds {
        self.cands.builds
    }

    /// The due candidate build of the force evaluation at time `t` (s), on the device. `Ok(false)`
    /// when the device build is off (the host then makes it).
    pub(super) fn device_candidates(&mut self, t: f64) -> Result<bool, GpuError> {
        if !self.cands.on_device || !self.bodies.lists.on {
            return Ok(false);
        }
        // the old list's size on the device (before a checked build's host build)
        let old_ncand = self.bodies.lists.ncand;
        let reference = if self.cands.verify {
            Some(self.host_candidates(t)?)
        } else {
            None
        };
        let dev = self.ctx.device.clone();
        let q = self.ctx.queue.clone();
        let n = self.counts.n;
        let nb = self.host.bodies().len();
        let cb = &mut self.cands;
        self.bodies
            .lists
            .device_build_frame(&self.host, t, &mut cb.frame);
        let tr = &cb.tree;
        let old_rows = (n + 1 + old_ncand) as u32;
        // the scans: C, T (nb n entries each) and P (n) in blocks of SCAN_BLOCK, each block's
        // total after the three sections
        let scan = nb * n + 1;
        let scan_blocks =
            super::lists::scan_blocks(nb * n, "tool candidate build", "particle, body")?.max(1)
                as usize;
        let scan_sums = 2 * scan + n + 1;
        let mut params = [
            n as u32,
            nb as u32,
            tr.part_tab,
            tr.node_tab,
            tr.item_tab,
            tr.nodef,
            tr.itemf,
            old_rows,
            0,
            scan_sums as u32,
            scan_blocks as u32,
            0,
        ];
        grow(
            &dev,
            &mut cb.build_f,
            "tool build f64",
            cb.frame.len() * 8,
            RW,
        )?;
        let old_len = (old_rows as usize + old_ncand * CU) * 4;
        grow(&dev, &mut cb.old_u, "old tool candidates", old_len, RW)?;
        grow(
            &dev,
            &mut cb.old_hu,
            "old tool histories u32",
            old_ncand * CHU * 4,
            RW,
        )?;
        grow(
            &dev,
            &mut cb.old_h,
            "old tool histories f64",
            old_ncand * CHF * 8,
            RW,
        )?;
        grow(
            &dev,
            &mut cb.work,
            "tool build counts",
            (scan_sums + SCAN_SECTIONS as usize * scan_blocks) * 4,
            RW,
        )?;
        let staging_usage = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        grow(
            &dev,
            &mut cb.staging,
            "tool build read back",
            8,
            staging_usage,
        )?;
        q.write_buffer(buf(&cb.build_f), 0, bytemuck::cast_slice(&cb.frame));
        q.write_buffer(&cb.params, 0, bytemuck::cast_slice(&params));
        // A: the old lists kept aside; counts, totals, scans; the two totals read
        let b = &self.bufs;
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        let copy = |enc: &mut wgpu::CommandEncoder,
                    from: &wgpu::Buffer,
                    to: &wgpu::Buffer,
                    at: usize,
                    len: usize| {
            if len > 0 {
                enc.copy_buffer_to_buffer(from, 0, to, at as u64, len as u64);
            }
        };
        copy(
            &mut enc,
            buf(&b.body_idx),
            buf(&cb.old_u),
            0,
            old_rows as usize * 4,
        );
        copy(
            &mut enc,
            buf(&b.cand_u),
            buf(&cb.old_u),
            old_rows as usize * 4,
            old_ncand * CU * 4,
        );
        copy(
            &mut enc,
            buf(&b.cand_hu),
            buf(&cb.old_hu),
            0,
            old_ncand * CHU * 4,
        );
        copy(
            &mut enc,
            buf(&b.cand_h),
            buf(&cb.old_h),
            0,
            old_ncand * CHF * 8,
        );
        let bind = self.tool_list_bind();
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("tool lists: count"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &bind, &[]);
            per_thread(
                &mut pass,
                &self.cands.pipelines[K_COUNT],
                nb * n,
                self.workgroup,
            );
            per_thread(
                &mut pass,
                &self.cands.pipelines[K_TOTALS],
                n,
                self.workgroup,
            );
            let p = &self.cands.pipelines;
            pass.set_pipeline(&p[K_SCAN_BLOCKS]);
            pass.dispatch_workgroups(scan_blocks as u32, SCAN_SECTIONS, 1);
            pass.set_pipeline(&p[K_SCAN_SUMS]);
            pass.dispatch_workgroups(1, SCAN_SECTIONS, 1);
            pass.set_pipeline(&p[K_SCAN_ADD]);
            pass.dispatch_workgroups(scan_blocks as u32, SCAN_SECTIONS, 1);
        }
        let (work, staging) = (buf(&self.cands.work), buf(&self.cands.staging));
        enc.copy_buffer_to_buffer(work, (nb * n * 4) as u64, staging, 0, 4);
        enc.copy_buffer_to_buffer(work, ((2 * scan - 1) * 4) as u64, staging, 4, 4);
        q.submit([enc.finish()]);
        let (ncand, nnear) = {
            let view = map_read(&self.ctx, staging.slice(..8), "tool build totals")?;
            let v: [u32; 2] = bytemuck::pod_read_unaligned(&view[..8]);
            (v[0] as usize, v[1] as usize)
        };
        staging.unmap();
        // B: the lists' buffers grown; rows, near triangles, histories, each particle's list
        let b = &mut self.bufs;
        let mut grown = false;
        grown |= grow(
            &dev,
            &mut b.cand_u,
            "tool candidates",
            (ncand * CU + nnear) * 4,
            RW,
        )?;
        grown |= grow(
            &dev,
            &mut b.cand_hu,
            "tool histories u32",
            ncand * CHU * 4,
            RW,
        )?;
        grown |= grow(
            &dev,
            &mut b.cand_h,
            "tool histories f64",
            ncand * CHF * 8,
            RW,
        )?;
        grown |= grow(
            &dev,
            &mut b.body_idx,
            "tool candidates by particle",
            (n + 1 + ncand) * 4,
            RW,
        )?;
        grown |= grow(
            &dev,
            &mut b.cand_x,
            "tool outputs",
            super::bodies::outputs_len(ncand, n, self.bodies.lists.nparts) * 8,
            RW,
        )?;
        params[8] = (ncand * CU) as u32;
        q.write_buffer(&self.cands.params, 0, bytemuck::cast_slice(&params));
        let bind = if grown { self.tool_list_bind() } else { bind };
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("tool lists: fill"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &bind, &[]);
            per_thread(
                &mut pass,
                &self.cands.pipelines[K_FILL],
                nb * n,
                self.workgroup,
            );
            per_thread(
                &mut pass,
                &self.cands.pipelines[K_INDEX],
                n + 1,
                self.workgroup,
            );
        }
        q.submit([enc.finish()]);
        self.bodies.lists.device_built(ncand);
        // the tool kernels' parameters: the candidate count and where the near triangles start
        let bl = &self.bodies.lists;
        q.write_buffer(
            &self.bodies.params,
            0,
            bytemuck::cast_slice(&[bl.ncand as u32]),
        );
        q.write_buffer(
            &self.bodies.params,
            8,
            bytemuck::cast_slice(&[bl.near_base]),
        );
        if grown {
            self.step_bind();
            self.lists.bind = None;
        }
        self.body_bind();
        self.cand_x_valid = false;
        self.cands.builds.device += 1;
        if let Some(want) = reference {
            self.check_candidates(&want, nnear)?;
            self.cands.builds.verified += 1;
        }
        Ok(true)
    }

    /// The build's bind group over the present buffers.
    fn tool_list_bind(&self) -> wgpu::BindGroup {
        let b = &self.bufs;
        let c = &self.cands;
        self.ctx
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("tool lists"),
                layout: &c.layout,
                entries: &[
                    entry(0, buf(&b.state)),
                    entry(1, buf(&b.konst)),
                    entry(2, &c.tree_u),
                    entry(3, &c.tree_f),
                    entry(4, buf(&c.build_f)),
                    entry(5, buf(&c.old_u)),
                    entry(6, buf(&c.old_hu)),
                    entry(7, buf(&c.old_h)),
                    entry(8, buf(&b.cand_u)),
                    entry(9, buf(&b.cand_hu)),
                    entry(10, buf(&b.cand_h)),
                    entry(11, buf(&b.body_idx)),
                    entry(12, buf(&c.work)),
                    entry(13, &c.params),
                ],
            })
    }

    /// The host's rows and keys of a device build, read back when the host needs them.
    pub(super) fn candidate_rows(&mut self) -> Result<(), GpuError> {
        let bl = &self.bodies.lists;
        if !bl.rows_stale {
            return Ok(());
        }
        let rows = read_back::<u32>(&self.ctx, buf(&self.bufs.cand_u), bl.ncand * CU)?;
        self.bodies.lists.set_rows(&self.host, &rows);
        Ok(())
    }

    /// For a checked build: the host's build of the present device state (downloaded), its
    /// lists (rows with near triangles, histories u32 and f64, each particle's candidates).
    fn host_candidates(&mut self, t: f64) -> Result<HostLists, GpuError> {
        self.download()?;
        let bl = &mut self.bodies.lists;
        let builds = bl.builds;
        bl.build(&mut self.host, t);
        bl.builds = builds;
        let cpu = self.host.device_body_candidates(t);
        // the device state is the mirror's again, and runs on ahead of it
        self.host_stale = true;
        Ok(HostLists {
            ncand: bl.ncand,
            cand_u: bl.cand_u.clone(),
            cand_hu: bl.cand_hu.clone(),
            cand_h: bl.cand_h.clone(),
            body_idx: bl.body_idx.clone(),
            cpu,
        })
    }

    /// Compares the device's lists with the host's build `want` (`nnear` near triangles).
    fn check_candidates(&mut self, want: &HostLists, nnear: usize) -> Result<(), GpuError> {
        let nc = self.bodies.lists.ncand;
        let n = self.counts.n;
        let b = &self.bufs;
        let got_u = read_back::<u32>(&self.ctx, buf(&b.cand_u), nc * CU + nnear)?;
        let got_hu = read_back::<u32>(&self.ctx, buf(&b.cand_hu), nc * CHU)?;
        let got_h = read_back::<f64>(&self.ctx, buf(&b.cand_h), nc * CHF)?;
        let got_idx = read_back::<u32>(&self.ctx, buf(&b.body_idx), n + 1 + nc)?;
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let differs = if nc != want.ncand {
            Some(format!("{nc} candidates, the host's {}", want.ncand))
        } else if got_u != want.cand_u {
            Some("rows or near triangles".to_string())
        } else if got_hu != want.cand_hu {
            let k = (0..got_hu.len())
                .find(|&k| got_hu[k] != want.cand_hu[k])
                .unwrap_or(0);
            let c = k / CHU;
            Some(format!(
                "histories (u32) of candidate {c} (slot {}): {:?}, the host's {:?}",
                got_u[c * CU],
                &got_hu[c * CHU..(c + 1) * CHU],
                &want.cand_hu[c * CHU..(c + 1) * CHU]
            ))
        } else if bits(&got_h) != bits(&want.cand_h) {
            Some("histories (f64)".to_string())
        } else if got_idx != want.body_idx {
            Some("each particle's candidates".to_string())
        } else {
            self.differs_from_cpu(&want.cpu, &got_u, &got_hu, &got_h)
        };
        match differs {
            Some(what) => Err(GpuError::Input(format!(
                "the device's tool candidate build differs from the host's: {what}"
            ))),
            None => Ok(()),
        }
    }
}

impl GpuWorld {
    /// Where the device's lists (`u`: rows and near triangles, `hu`, `h`: histories) differ
    /// from the CPU engine's build `cpu` of the same state, if they do.
    fn differs_from_cpu(
        &self,
        cpu: &[tilth_dem::bodies::ListedCandidate],
        u: &[u32],
        hu: &[u32],
        h: &[f64],
    ) -> Option<String> {
        let nc = self.bodies.lists.ncand;
        if cpu.len() != nc {
            return Some(format!("{nc} candidates, the CPU engine's {}", cpu.len()));
        }
        let id = &self.host.particles().id;
        let part_start = &self.bodies.lists.part_start;
        for (c, want) in cpu.iter().enumerate() {
            let r = &u[c * CU..(c + 1) * CU];
            let gp = part_start[want.body as usize] + want.part as u32;
            let tri0 = self.bodies.lists.tri_base(gp);
            let near: Vec<u32> = u[nc * CU + r[2] as usize..nc * CU + r[3] as usize]
                .iter()
                .map(|&k| k - tri0)
                .collect();
            let mut got = tilth_dem::bodies::ListedCandidate {
                slot: r[0],
                id: id[r[0] as usize],
                body: want.body,
                part: want.part,
                patches: hu[c * CHU] as u8,
                patch: [0; tilth_dem::bodies::MAX_PATCHES],
                history: Default::default(),
                near,
            };
            for s in 0..tilth_dem::bodies::MAX_PATCHES {
                got.patch[s] = hu[c * CHU + 1 + s];
                got.history[s] = tilth_dem::ContactHistory {
                    shear: [
                        h[c * CHF + 3 * s],
                        h[c * CHF + 3 * s + 1],
                        h[c * CHF + 3 * s + 2],
                    ],
                    bonded: hu[c * CHU + 5 + s] != 0,
                };
            }
            let same_history = got.history.iter().zip(&want.history).all(|(a, b)| {
                a.bonded == b.bonded
                    && a.shear
                        .iter()
                        .zip(&b.shear)
                        .all(|(x, y)| x.to_bits() == y.to_bits())
            });
            if r[1] != gp
                || got.slot != want.slot
                || got.id != want.id
                || got.patches != want.patches
                || got.patch != want.patch
                || !same_history
                || got.near != want.near
            {
                return Some(format!(
                    "candidate {c}: {got:?} (part {}), the CPU engine's {want:?}",
                    r[1]
                ));
            }
        }
        None
    }
}

/// A host build's lists, for a checked device build.
struct HostLists {
    ncand: usize,
    cand_u: Vec<u32>,
    cand_hu: Vec<u32>,
    cand_h: Vec<f64>,
    body_idx: Vec<u32>,
    /// The CPU engine's build of the same state (`World::device_body_candidates`).
    cpu: Vec<tilth_dem::bodies::ListedCandidate>,
}

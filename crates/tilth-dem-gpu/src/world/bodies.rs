//! Moving mesh tools on the device (issue 15, milestone 3; kernels in `shaders/bodies.wgsl`).
//!
//! Host and device split. The meshes (corners, normals, edge neighbours, vertex → triangle
//! lists, smooth patches) are uploaded once, in the body frame. The candidate lists —
//! (particle, body, part) with the part's triangles within the body skin, in body, slot, part
//! order, as `tilth_dem::bodies` builds them — are built at an upload here on the host from
//! the mirror's positions (`Mesh::triangles_near`, the BVH in the body frame; the CPU's two box
//! tests first), with the per-patch histories carried over by (particle id, body, part), and
//! uploaded; a build that falls due while the state is on the device is made by the device
//! (`tool_lists.rs`, the same lists). They are rebuilt at every neighbour build (a particle
//! then has moved at most one particle skin since the candidate build) and whenever a body's motion
//! since its build, |ΔT| + θ·ρ, plus that skin reaches the body skin. Each step the host
//! computes every body's pose, reference point and velocity field from its schedule at the
//! step's force time and uploads them (`frames`, 24 f64 a body). The device evaluates every
//! candidate's contacts (the CPU's closest points and reduction to one contact per touched
//! patch, the particle–geometry law with the tool's surface velocity, the history carried per
//! patch), each particle adds its candidates' sums in list order after its walls, and the part
//! loads are the CPU's blocked sum ([`tilth_dem::bodies::LOAD_CHUNK`]), bit for bit: a thread
//! per (block of slots, part) sums the part's touching candidates of the block in list order
//! (found by a binary search of the rows), then a thread per part sums its block sums in block
//! order and integrates the work. The blocks are of particle slots, not of list positions: the
//! CPU engine rebuilds its lists at other times, so its lists hold other untouched
//! candidates, but the touching ones, and so every block's sum, are the same. The blocked
//! order changed the loads by round-off only against the one serial sum of before; the tools are
//! kinematic, nothing feeds back from their loads.
//!
//! Which candidates are listed, and when the lists are rebuilt, does not change any result: a
//! list holds every triangle within reach at each step in between, and the contacts do not
//! depend on the order of the listed triangles (`Mesh::sphere_contacts_among`). The histories
//! travel to and from the mirror in the checkpoint's form ([`tilth_dem::World::device_saved_bodies`]).

use glam::{DQuat, DVec3};
use tilth_dem::bodies::SavedBodies;
use tilth_dem::{ContactHistory, World};
use tilth_geom::Pose;

use crate::error::GpuError;

/// The most smooth patches one candidate keeps a history for (`tilth_dem::bodies::MAX_PATCHES`).
pub(super) const MAX_PATCHES: usize = tilth_dem::bodies::MAX_PATCHES;
/// The most triangles of one part within reach of one particle (`MAX_NEAR` in bodies.wgsl).
pub(super) const MAX_NEAR: usize = 32;
/// u32 per triangle, f64 per triangle, u32 per part (see `shaders/bodies.wgsl`).
const TU: usize = 8;
const TF: usize = 12;
const PU: usize = 4;
/// f64 per body frame, and the frames' first body.
const FR: usize = 24;
const F_BODIES: usize = 8;
/// Per candidate: u32 row, u32 history, f64 history, f64 outputs.
pub(super) const CU: usize = 4;
pub(super) const CHU: usize = 12;
pub(super) const CHF: usize = 12;
pub(super) const CX: usize = 40;
/// First per-contact slot of a candidate's outputs (part-local triangle, force on the tool).
const CX_CONTACTS: usize = 24;
/// f64 per part load.
pub(super) const LD: usize = 8;
/// f64 per block sum of a part load (force, torque, power, 0), after the candidates' outputs.
pub(super) const LP: usize = 8;
/// f64 of the tools' running load sum after the part loads (sum, sum before the last step).
pub(super) const LOAD_SUM: usize = 8;
const NO_NEIGHBOUR: u32 = u32::MAX;

/// f64 of the candidates' outputs buffer: `ncand` candidates' (CX each), then the part-load
/// block sums of `n` particle slots and `nparts` parts (LP each, `shaders/bodies.wgsl`).
pub(super) fn outputs_len(ncand: usize, n: usize, nparts: usize) -> usize {
    ncand * CX + load_block_sums(n, nparts) * LP
}

/// Part-load block sums of `n` particle slots and `nparts` parts (one thread of
/// `load_block_sums` each).
pub(super) fn load_block_sums(n: usize, nparts: usize) -> usize {
    n.div_ceil(tilth_dem::bodies::LOAD_CHUNK) * nparts
}

/// One candidate's history in the serde form of `tilth_dem::bodies` `Candidate` (what
/// [`SavedBodies`] holds, field for field).
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
struct SavedCandidate {
    slot: u32,
    id: u32,
    body: u16,
    part: u16,
    patches: u8,
    patch: [u32; MAX_PATCHES],
    history: [ContactHistory; MAX_PATCHES],
}

/// [`SavedBodies`] in its serde form.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
struct Saved {
    candidates: Vec<SavedCandidate>,
    work: Vec<Vec<f64>>,
}

fn key(id: u32, body: u16, part: u16) -> u64 {
    ((id as u64) << 32) | ((body as u64) << 16) | part as u64
}

/// The bodies' static tables and the candidate lists of the last build (host side).
#[derive(Default)]
pub(super) struct BodyLists {
    /// The world has bodies.
    pub on: bool,
    /// Static mesh tables (uploaded once).
    pub mesh_f: Vec<f64>,
    pub mesh_u: Vec<u32>,
    pub vt_off_base: u32,
    pub vt_list_base: u32,
    pub part_base: u32,
    pub ntri: u32,
    /// Global part index of (body, part): `part_start[body] + part`.
    pub part_start: Vec<u32>,
    pub nparts: usize,
    /// Largest distance of a vertex from the body origin, per body (m).
    rho: Vec<f64>,
    /// Skin of the candidate lists (m) and the most a particle moves between neighbour builds.
    skin: f64,
    moving: f64,
    /// Pose of each body at the last build.
    built_at: Vec<Pose>,
    /// A neighbour build happened since the candidate build (slots may have changed).
    pub stale: bool,
    /// Candidate builds so far (host and device).
    pub builds: u64,
    /// The last build was the device's: the host's rows and keys (`cand_u`, `ids`) are not
    /// read back yet ([`BodyLists::set_rows`]; `cand_hu`, `cand_h`, `body_idx` and the near
    /// triangles stay on the device).
    pub rows_stale: bool,
    /// The last build's lists, as uploaded.
    pub cand_u: Vec<u32>,
    pub cand_hu: Vec<u32>,
    pub cand_h: Vec<f64>,
    pub body_idx: Vec<u32>,
    pub ncand: usize,
    pub near_base: u32,
    /// (particle id, body, part) of each candidate.
    ids: Vec<(u32, u16, u16)>,
    /// Per-step body frames (reused).
    pub frames: Vec<f64>,
    /// Histories by key for a build, and the BVH query's scratch.
    old: Vec<(u64, SavedCandidate)>,
    query: Vec<u32>,
    near: Vec<u32>,
}

impl BodyLists {
    /// The static tables of `world`'s bodies (meshes in the body frame).
    pub fn new(world: &World) -> Result<BodyLists, GpuError> {
        let bodies = world.bodies();
        let mut l = BodyLists {
            on: !bodies.is_empty(),
            ..BodyLists::default()
        };
        let (mut tris, mut verts, mut vt_len) = (0usize, 0usize, 0usize);
        for b in bodies {
            l.part_start.push(l.nparts as u32);
            l.nparts += b.parts.len();
            let rho = b
                .parts
                .iter()
                .flat_map(|p| p.mesh.vertices().iter())
                .map(|v| v.length())
                .fold(0.0, f64::max);
            l.rho.push(rho);
            for p in &b.parts {
                tris += p.mesh.triangle_count();
                verts += p.mesh.vertices().len();
                vt_len += (0..p.mesh.vertices().len())
                    .map(|v| p.mesh.vertex_triangles(v as u32).len())
                    .sum::<usize>();
            }
        }
        if tris >= u32::MAX as usize / TU.max(TF) {
            return Err(GpuError::Input(format!(
                "the bodies have {tris} triangles; the device backend takes fewer than {}",
                u32::MAX as usize / TU.max(TF)
            )));
        }
        l.ntri = tris as u32;
        l.mesh_f.reserve(tris * TF);
        l.mesh_u.resize(tris * TU, 0);
        let mut vt_off = Vec::with_capacity(verts + 1);
        let mut vt_list = Vec::with_capacity(vt_len);
        let mut parts = Vec::with_capacity(l.nparts * PU);
        vt_off.push(0u32);
        let (mut t0, mut v0) = (0u32, 0u32);
        for (bi, b) in bodies.iter().enumerate() {
            for (q, p) in b.parts.iter().enumerate() {
                let m = &p.mesh;
                let gp = l.part_start[bi] as usize + q;
                for t in 0..m.triangle_count() {
                    for c in m.triangle_corners(t) {
                        l.mesh_f.extend_from_slice(&c.to_array());
                    }
                    l.mesh_f.extend_from_slice(&m.normal(t).to_array());
                    let u = &mut l.mesh_u[(t0 as usize + t) * TU..(t0 as usize + t + 1) * TU];
                    let tri = m.triangles()[t];
                    for k in 0..3 {
                        u[k] = v0 + tri[k];
                        let o = m.neighbour(t, k);
                        u[3 + k] = if o == NO_NEIGHBOUR {
                            NO_NEIGHBOUR
                        } else {
                            t0 + o
                        };
                    }
                    u[6] = m.patch(t);
                    u[7] = gp as u32;
                }
                for v in 0..m.vertices().len() {
                    vt_list.extend(m.vertex_triangles(v as u32).iter().map(|&o| t0 + o));
                    vt_off.push(vt_list.len() as u32);
                }
                parts.extend_from_slice(&[
                    bi as u32,
                    p.material as u32,
                    b.include_rolling_in_loads as u32 | (b.record_triangle_forces as u32) << 1,
                    t0,
                ]);
                t0 += m.triangle_count() as u32;
                v0 += m.vertices().len() as u32;
            }
        }
        l.vt_off_base = l.mesh_u.len() as u32;
        l.mesh_u.extend_from_slice(&vt_off);
        l.vt_list_base = l.mesh_u.len() as u32;
        l.mesh_u.extend_from_slice(&vt_list);
        l.part_base = l.mesh_u.len() as u32;
        l.mesh_u.extend_from_slice(&parts);
        l.frames = vec![0.0; F_BODIES + FR * bodies.len()];
        l.built_at = vec![Pose::IDENTITY; bodies.len()];
        Ok(l)
    }

    /// Whether the candidate lists must be rebuilt before the force evaluation at time `t`
    /// (s): after a neighbour build, or when a body moved so far since its build that a
    /// triangle within reach could be missing from a list (module notes).
    pub fn due(&self, world: &World, t: f64) -> bool {
        if !self.on {
            return false;
        }
        self.stale
            || world.bodies().iter().enumerate().any(|(b, body)| {
                displacement_bound(&self.built_at[b], &body.pose_at(t), self.rho[b]) + self.moving
                    >= self.skin
            })
    }

    /// Builds the candidate lists from the mirror's positions, for the force evaluation at time
    /// `t` (s), with the histories the mirror holds (its last evaluation's, or the device's
    /// written back to it).
    pub fn build(&mut self, world: &mut World, t: f64) {
        self.stale = false;
        self.rows_stale = false;
        if !self.on {
            self.ncand = 0;
            self.body_idx.clear();
            self.body_idx.resize(world.particles().len() + 1, 0);
            return;
        }
        let saved = serde_json::to_value(world.device_saved_bodies())
            .and_then(serde_json::from_value::<Saved>)
            .expect("SavedBodies has the serde form of bodies.rs Candidate");
        self.old.clear();
        self.old.extend(
            saved
                .candidates
                .iter()
                .filter(|c| c.patches > 0)
                .map(|c| (key(c.id, c.body, c.part), *c)),
        );
        self.old.sort_unstable_by_key(|e| e.0);
        self.builds += 1;
        self.skin = world.device_body_skin();
        // a particle moves at most half the particle skin from its position at the last
        // neighbour build, which the candidate build's position also was within
        self.moving = world.skin();
        let p = world.particles();
        let n = p.len();
        self.cand_u.clear();
        self.cand_hu.clear();
        self.cand_h.clear();
        self.ids.clear();
        self.near.clear();
        for (b, body) in world.bodies().iter().enumerate() {
            let pose = body.pose_at(t);
            self.built_at[b] = pose;
            for i in 0..n {
                let reach = p.radius[i] + self.skin;
                let xw = p.pos[i];
                let xb = pose.inverse_transform_point(xw);
                let r3 = DVec3::splat(reach);
                for (q, part) in body.parts.iter().enumerate() {
                    // the CPU's two box tests: the part's box in the world, then in the body
                    let (lo, hi) = tilth_dem::bodies::part_world_box(&pose, &part.mesh);
                    if xw.cmplt(lo - r3).any() || xw.cmpgt(hi + r3).any() {
                        continue;
                    }
                    let bb = part.mesh.bounding_box();
                    if xb.cmplt(bb.min - r3).any() || xb.cmpgt(bb.max + r3).any() {
                        continue;
                    }
                    self.query.clear();
                    part.mesh.triangles_near(xb, reach, &mut self.query);
                    if self.query.is_empty() {
                        continue;
                    }
                    let gp = self.part_start[b] + q as u32;
                    let t0 = self.tri_base(gp);
                    let start = self.near.len() as u32;
                    self.near.extend(self.query.iter().map(|&k| t0 + k));
                    self.cand_u
                        .extend_from_slice(&[i as u32, gp, start, self.near.len() as u32]);
                    let (id, bq) = (p.id[i], (b as u16, q as u16));
                    self.ids.push((id, bq.0, bq.1));
                    let old = self
                        .old
                        .binary_search_by_key(&key(id, bq.0, bq.1), |e| e.0)
                        .map(|at| self.old[at].1)
                        .unwrap_or_default();
                    let mut hu = [0u32; CHU];
                    hu[0] = old.patches as u32;
                    let mut hf = [0.0; CHF];
                    for s in 0..MAX_PATCHES {
                        hu[1 + s] = old.patch[s];
                        hu[5 + s] = old.history[s].bonded as u32;
                        hf[3 * s..3 * s + 3].copy_from_slice(&old.history[s].shear);
                    }
                    self.cand_hu.extend_from_slice(&hu);
                    self.cand_h.extend_from_slice(&hf);
                }
            }
        }
        self.ncand = self.ids.len();
        self.near_base = self.cand_u.len() as u32;
        self.cand_u.extend_from_slice(&self.near);
        // each particle's candidates in list order: offsets (n + 1) | candidate indices
        self.body_idx.clear();
        self.body_idx.resize(n + 1 + self.ncand, 0);
        for c in 0..self.ncand {
            self.body_idx[self.cand_u[c * CU] as usize + 1] += 1;
        }
        for i in 0..n {
            self.body_idx[i + 1] += self.body_idx[i];
        }
        let mut fill: Vec<u32> = self.body_idx[..n].to_vec();
        for c in 0..self.ncand {
            let i = self.cand_u[c * CU] as usize;
            self.body_idx[n + 1 + fill[i] as usize] = c as u32;
            fill[i] += 1;
        }
    }

    /// The state a device build at time `t` (s) starts from, as [`BodyLists::build`] sets it,
    /// and its per-build inputs into `out` (`build_f` of `shaders/tool_lists.wgsl`: skin, 1,
    /// each body's pose at `t`, each part's world box at it).
    pub fn device_build_frame(&mut self, world: &World, t: f64, out: &mut Vec<f64>) {
        self.stale = false;
        self.builds += 1;
        self.skin = world.device_body_skin();
        self.moving = world.skin();
        out.clear();
        out.extend_from_slice(&[self.skin, 1.0, 0.0, 0.0]);
        for (b, body) in world.bodies().iter().enumerate() {
            let pose = body.pose_at(t);
            self.built_at[b] = pose;
            let q = pose.rotation;
            out.extend_from_slice(&[q.x, q.y, q.z, q.w]);
            out.extend_from_slice(&pose.translation.to_array());
            out.push(0.0);
        }
        for body in world.bodies() {
            let pose = body.pose_at(t);
            for part in &body.parts {
                let (lo, hi) = tilth_dem::bodies::part_world_box(&pose, &part.mesh);
                out.extend_from_slice(&lo.to_array());
                out.extend_from_slice(&hi.to_array());
            }
        }
    }

    /// After a device build of `ncand` candidates: the host's rows are stale until
    /// [`BodyLists::set_rows`].
    pub fn device_built(&mut self, ncand: usize) {
        self.ncand = ncand;
        self.near_base = (ncand * CU) as u32;
        self.rows_stale = true;
    }

    /// The rows of a device build read back (`ncand` × CU: slot, global part, near range):
    /// the host's rows and (particle id, body, part) keys, as a host build leaves them.
    pub fn set_rows(&mut self, world: &World, rows: &[u32]) {
        let id = &world.particles().id;
        self.cand_u.clear();
        self.cand_u.extend_from_slice(&rows[..self.ncand * CU]);
        self.ids.clear();
        for r in self.cand_u.chunks_exact(CU) {
            let gp = r[1];
            let b = self.part_start.partition_point(|&s| s <= gp) - 1;
            self.ids.push((
                id[r[0] as usize],
                b as u16,
                (gp - self.part_start[b]) as u16,
            ));
        }
        self.rows_stale = false;
    }

    /// First global triangle of global part `gp`.
    pub fn tri_base(&self, gp: u32) -> u32 {
        self.mesh_u[self.part_base as usize + gp as usize * PU + 3]
    }

    /// The frames of the force evaluation at time `t` (s) with steps of `dt` (s) into
    /// `self.frames`.
    pub fn write_frames(&mut self, world: &World, t: f64, dt: f64) {
        self.frames[0] = world.device_geometry_overlap_limit();
        self.frames[1] = dt;
        self.frames[2] = 1.0;
        for (b, body) in world.bodies().iter().enumerate() {
            let pose = body.pose_at(t);
            let v = body.schedule.velocity_field(t);
            let f = &mut self.frames[F_BODIES + b * FR..F_BODIES + (b + 1) * FR];
            let q: DQuat = pose.rotation;
            f[..4].copy_from_slice(&[q.x, q.y, q.z, q.w]);
            f[4..7].copy_from_slice(&pose.translation.to_array());
            f[7..10].copy_from_slice(&pose.transform_point(DVec3::ZERO).to_array());
            f[10..13].copy_from_slice(&v.linear.to_array());
            f[13..16].copy_from_slice(&v.omega.to_array());
            f[16..19].copy_from_slice(&v.travel.to_array());
            f[19..22].copy_from_slice(&body.placement.to_array());
        }
    }

    /// The loads of the parts as the mirror's bodies hold them (force, torque, power, work).
    pub fn loads_of(&self, world: &World) -> Vec<f64> {
        let mut l = vec![0.0; self.nparts.max(1) * LD];
        let mut k = 0;
        for b in world.bodies() {
            for p in &b.parts {
                let o = k * LD;
                l[o..o + 3].copy_from_slice(&p.force.to_array());
                l[o + 3..o + 6].copy_from_slice(&p.torque.to_array());
                l[o + 6] = p.power;
                l[o + 7] = p.work;
                k += 1;
            }
        }
        l
    }

    /// Writes the device's loads (`loads`) and candidate histories (`hu`, `hf`) back into
    /// the mirror.
    pub fn write_back(&self, world: &mut World, loads: &[f64], hu: &[u32], hf: &[f64]) {
        if !self.on {
            return;
        }
        self.write_loads(world, loads);
        self.write_histories(world, hu, hf);
    }

    /// Writes the device's part loads (`loads`: force, torque, power, work of each part) into
    /// the mirror's bodies.
    pub fn write_loads(&self, world: &mut World, loads: &[f64]) {
        let mut k = 0;
        for b in world.device_bodies_mut() {
            for p in &mut b.parts {
                let o = k * LD;
                let v3 = |a: usize| DVec3::new(loads[a], loads[a + 1], loads[a + 2]);
                p.force = v3(o);
                p.torque = v3(o + 3);
                p.power = loads[o + 6];
                p.work = loads[o + 7];
                k += 1;
            }
        }
    }

    /// Writes the device's candidate histories (`hu`, `hf`) into the mirror.
    fn write_histories(&self, world: &mut World, hu: &[u32], hf: &[f64]) {
        let mut saved = Saved::default();
        for c in 0..self.ncand {
            let u = &hu[c * CHU..(c + 1) * CHU];
            if u[0] == 0 {
                continue;
            }
            let (id, body, part) = self.ids[c];
            let mut s = SavedCandidate {
                slot: self.cand_u[c * CU],
                id,
                body,
                part,
                patches: u[0] as u8,
                ..SavedCandidate::default()
            };
            for q in 0..MAX_PATCHES {
                s.patch[q] = u[1 + q];
                s.history[q] = ContactHistory {
                    shear: [
                        hf[c * CHF + 3 * q],
                        hf[c * CHF + 3 * q + 1],
                        hf[c * CHF + 3 * q + 2],
                    ],
                    bonded: u[5 + q] != 0,
                };
            }
            saved.candidates.push(s);
        }
        let saved: SavedBodies = serde_json::to_value(&saved)
            .and_then(serde_json::from_value)
            .expect("the serde form of bodies.rs SavedBodies");
        world.device_load_saved_bodies(saved);
    }

    /// Offset (f64) of the running load sum in the loads buffer (after the part loads).
    pub fn load_sum_at(&self) -> usize {
        self.nparts.max(1) * LD
    }

    /// Whether a body records per-triangle forces (`record_triangle_forces`).
    pub fn records_triangles(&self, world: &World) -> bool {
        self.on && world.bodies().iter().any(|b| b.record_triangle_forces)
    }

    /// Fills the per-triangle forces of the bodies that record them
    /// (`BodyPart::triangle_force`) from the device's outputs `cx` of the last evaluation, as
    /// `tilth_dem::bodies::body_forces` fills them: zeroed, then each touching candidate's
    /// first contacts added, candidates in list order (body, slot, part: the CPU's order of its
    /// touching candidates, so the sums are the CPU's bit for bit).
    pub fn triangle_forces(&self, world: &mut World, cx: &[f64]) {
        let bodies = world.device_bodies_mut();
        for b in bodies.iter_mut().filter(|b| b.record_triangle_forces) {
            for p in &mut b.parts {
                p.triangle_force.clear();
                p.triangle_force
                    .resize(p.mesh.triangle_count(), DVec3::ZERO);
            }
        }
        for c in 0..self.ncand {
            let o = c * CX;
            if cx[o + 19] == 0.0 {
                continue;
            }
            let (_, body, part) = self.ids[c];
            let p = &mut bodies[body as usize].parts[part as usize];
            if p.triangle_force.is_empty() {
                continue;
            }
            for k in 0..cx[o + 21] as usize {
                let e = o + CX_CONTACTS + 4 * k;
                p.triangle_force[cx[e] as usize] += DVec3::new(cx[e + 1], cx[e + 2], cx[e + 3]);
            }
        }
    }

    /// The contacts of the last evaluation from the device's outputs `cx` (as
    /// `World::body_contacts` gives them on the CPU).
    pub fn touching(&self, cx: &[f64]) -> Vec<tilth_dem::bodies::BodyContact> {
        (0..self.ncand)
            .filter(|&c| cx[c * CX + 19] != 0.0)
            .map(|c| {
                let (id, body, part) = self.ids[c];
                tilth_dem::bodies::BodyContact {
                    slot: self.cand_u[c * CU] as usize,
                    id,
                    body: body as usize,
                    part: part as usize,
                    triangle: cx[c * CX + 20] as u32,
                    normal_force: cx[c * CX + 17],
                    overlap: cx[c * CX + 18],
                }
            })
            .collect()
    }
}

/// `Body::displacement_bound`: an upper bound of the displacement of any body point between
/// poses `a` and `b` (m), |ΔT| + θ·ρ.
fn displacement_bound(a: &Pose, b: &Pose, rho: f64) -> f64 {
    let dt = (b.translation - a.translation).length();
    let rel = b.rotation * a.rotation.inverse();
    let theta = 2.0 * rel.w.abs().min(1.0).acos();
    dt + theta * rho
}

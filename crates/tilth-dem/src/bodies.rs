//! Moving rigid bodies made of triangle meshes — the tools (SPEC §4).
//!
//! A [`Body`] is a set of [`BodyPart`]s (one mesh each, in the body frame, with a material) that
//! move together along a [`MotionSchedule`]; the world pose at time t is
//! `translate(placement) ∘ schedule.pose_at(t)`. A rigid tool is never re-binned: its meshes and
//! their BVHs stay in the body frame, and particles are transformed into it.
//!
//! Contacts. Candidate (particle, body, part) triples are listed when the particle's surface is
//! within `skin` of the part (BVH query in the body frame), each with the part's triangles that
//! query found. Each body's list is rebuilt on its own, only when a candidate could be missed
//! or a listed triangle list could be short: a bound on the displacement of any body point
//! since the build, |ΔT| + θ·ρ (ΔT the translation of the body origin, θ the rotation angle, ρ
//! the largest distance of a vertex from the body origin), plus the most a particle can have
//! moved since (the displacements at the particle rebuilds in between, and half the particle
//! skin since the last), must stay below the body skin; a particle sort (new slots) rebuilds
//! all. The build runs in parallel over chunks of particles and passes over most of them with
//! a test against each part's box in the world. Every step each candidate asks its listed
//! triangles for the contacts of the sphere (one per touched smooth surface patch,
//! `tilth_geom::Mesh::sphere_contacts_among`, the same as a BVH query) and runs the
//! particle–geometry law of its materials with the body's velocity at the contact point
//! (v + ω × r). Tangential history is kept per (particle id, body, part, surface patch), so it
//! carries across the triangles of one smooth surface and survives rebuilds and particle
//! sorting.
//!
//! Loads (SPEC §4): per part, the force the particles exert (N), the torque about the body's
//! reference point (the current position of the tool-frame origin, e.g. the rotor centre)
//! (N m), and the power F·v at the contact points (W), integrated in time (J). Rolling
//! resistance torque is excluded from the loads unless `include_rolling_in_loads` is set
//! (EDEM does the same). The loads are summed over the candidates in a fixed blocked order
//! ([`LOAD_CHUNK`] slots a block) that the GPU backend sums in parallel bit for bit; the tools
//! are kinematic, so the loads are sensors: their summation order changes them by round-off
//! and nothing else.

use glam::DVec3;
use rayon::prelude::*;
use tilth_contact::{ContactForces, ContactGeometry, ContactHistory};
use tilth_geom::{Mesh, MeshContact, MotionSchedule, Pose, VelocityField};

use crate::forces::{Accumulators, Kernel, Violation};

/// Most smooth-surface patches one particle can touch on one part at a time (a concave corner
/// of three faces needs 3).
pub const MAX_PATCHES: usize = 4;

/// Particle slots per block of the part-load sums (`body_forces`): each part's load is summed
/// per block of `LOAD_CHUNK` consecutive slots (its candidates in list order, from zero), then
/// over the blocks in order (from zero). A fixed constant, independent of the thread count,
/// shared with the GPU backend (which sums the blocks in parallel) so that its loads are these
/// bit for bit.
pub const LOAD_CHUNK: usize = 64;

/// One mesh of a body, with its material and the loads it felt at the last force evaluation.
#[derive(Clone, Debug)]
pub struct BodyPart {
    /// Name for reports (e.g. `blades`).
    pub name: String,
    /// The mesh in the body frame (m).
    pub mesh: Mesh,
    /// Index into the material table.
    pub material: u16,
    /// Force the particles exert on the part (N), world frame.
    pub force: DVec3,
    /// Torque of those forces about the body's reference point (N m).
    pub torque: DVec3,
    /// Power delivered to the particles by the part, Σ −F·v_contact (W).
    pub power: f64,
    /// Work done on the particles since the start (J): ∫ power dt.
    pub work: f64,
    /// Force the particles exert on each triangle (N), filled when the body's
    /// `record_triangle_forces` is set (empty otherwise).
    pub triangle_force: Vec<DVec3>,
}

impl BodyPart {
    pub fn new(name: impl Into<String>, mesh: Mesh, material: u16) -> BodyPart {
        BodyPart {
            name: name.into(),
            mesh,
            material,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
            power: 0.0,
            work: 0.0,
            triangle_force: Vec::new(),
        }
    }
}

/// A rigid body following a prescribed schedule.
#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    pub parts: Vec<BodyPart>,
    /// Motion in the tool frame (pose(0) = identity).
    pub schedule: MotionSchedule,
    /// World position of the tool-frame origin at t = 0 (m).
    pub placement: DVec3,
    /// Add rolling-resistance torque to the part torques (default false, as EDEM).
    pub include_rolling_in_loads: bool,
    /// Keep the force on every triangle of every part (`BodyPart::triangle_force`), e.g. for
    /// pressure maps in ParaView (default false: it costs a pass over all triangles per step).
    pub record_triangle_forces: bool,
    /// Largest distance of a vertex from the body origin, body frame (m).
    rho: f64,
}

impl Body {
    pub fn new(
        name: impl Into<String>,
        parts: Vec<BodyPart>,
        schedule: MotionSchedule,
        placement: DVec3,
    ) -> Body {
        let rho = parts
            .iter()
            .flat_map(|p| p.mesh.vertices().iter())
            .map(|v| v.length())
            .fold(0.0, f64::max);
        Body {
            name: name.into(),
            parts,
            schedule,
            placement,
            include_rolling_in_loads: false,
            record_triangle_forces: false,
            rho,
        }
    }

    /// World pose at time `t` (s).
    pub fn pose_at(&self, t: f64) -> Pose {
        Pose::from_translation(self.placement).compose(&self.schedule.pose_at(t))
    }

    /// Velocity (m/s) of the body point at world position `x` at time `t`.
    pub fn velocity_at(&self, t: f64, x: DVec3) -> DVec3 {
        self.schedule.point_velocity(t, x - self.placement)
    }

    /// Angular velocity (rad/s) at time `t`.
    pub fn angular_velocity(&self, t: f64) -> DVec3 {
        self.schedule.angular_velocity(t)
    }

    /// The body's reference point at `t`: the world position of the tool-frame origin (m).
    pub fn reference_point(&self, t: f64) -> DVec3 {
        self.pose_at(t).transform_point(DVec3::ZERO)
    }

    /// Total force on the body (N).
    pub fn force(&self) -> DVec3 {
        self.parts.iter().map(|p| p.force).sum()
    }

    /// Total torque about the reference point (N m).
    pub fn torque(&self) -> DVec3 {
        self.parts.iter().map(|p| p.torque).sum()
    }

    /// Total power delivered to the particles (W).
    pub fn power(&self) -> f64 {
        self.parts.iter().map(|p| p.power).sum()
    }

    /// Upper bound of the displacement of any body point between poses `a` and `b` (m):
    /// |ΔT| + θ·ρ.
    fn displacement_bound(&self, a: &Pose, b: &Pose) -> f64 {
        let dt = (b.translation - a.translation).length();
        let rel = b.rotation * a.rotation.inverse();
        let theta = 2.0 * rel.w.abs().min(1.0).acos();
        dt + theta * self.rho
    }
}

/// One (particle, body, part) candidate with its per-patch histories.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
struct Candidate {
    slot: u32,
    id: u32,
    body: u16,
    part: u16,
    patches: u8,
    patch: [u32; MAX_PATCHES],
    history: [ContactHistory; MAX_PATCHES],
}

/// A body's state at the time of a force evaluation, computed once per step, not per contact.
#[derive(Clone, Copy, Debug)]
struct BodyFrame {
    pose: Pose,
    /// Reference point for torques (m).
    reference: DVec3,
    /// The body's velocity field, in the schedule's frame (points relative to the placement).
    velocity: VelocityField,
}

/// What one candidate contributed in the last force evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct CandidateOut {
    force: DVec3,
    torque: DVec3,
    rolling: DVec3,
    elastic: f64,
    /// Load on the part: force (N), torque about the reference point (N m), power (W).
    load_force: DVec3,
    load_torque: DVec3,
    power: f64,
    /// Summed signed normal force (N) and the triangle of the deepest contact.
    normal_force: f64,
    triangle: u32,
    touching: bool,
    overlap: f64,
    violation: f64,
    /// Load on the part per contact: (triangle, force) of the first `contacts` entries.
    contacts: u8,
    per_contact: [(u32, DVec3); MAX_PATCHES],
    /// Evaluated since the candidate was listed (false in a fresh list's entries).
    evaluated: bool,
}

/// A particle in contact with a body part at the last force evaluation (for sensors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyContact {
    pub slot: usize,
    pub id: u32,
    pub body: usize,
    pub part: usize,
    /// Triangle of the deepest contact (index into the part's mesh).
    pub triangle: u32,
    /// Signed normal force summed over the contacts (N), repulsive positive.
    pub normal_force: f64,
    /// Largest overlap (m).
    pub overlap: f64,
}

/// One candidate of a built list, as a device backend that builds the lists itself compares
/// its own with the CPU's ([`crate::World::device_body_candidates`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ListedCandidate {
    pub slot: u32,
    pub id: u32,
    pub body: u16,
    pub part: u16,
    /// Touched patches carried (`patches` of `patch` and `history` are in use).
    pub patches: u8,
    pub patch: [u32; MAX_PATCHES],
    pub history: [ContactHistory; MAX_PATCHES],
    /// The part's triangles near the particle at the build (part-local, the BVH's order).
    pub near: Vec<u32>,
}

/// What a checkpoint keeps of the bodies: contact histories and the work done per part.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct SavedBodies {
    candidates: Vec<Candidate>,
    work: Vec<Vec<f64>>,
}

/// One body's candidates: (particle, part) pairs in slot order, each with the triangles of
/// its part that were within the body skin at the build, and the build's state.
#[derive(Clone, Debug, Default)]
struct BodySet {
    cand: Vec<Candidate>,
    out: Vec<CandidateOut>,
    /// Triangles near candidate c: `near_tris[near_start[c]..near_start[c + 1]]`.
    near_start: Vec<u32>,
    near_tris: Vec<u32>,
    /// Pose of the body at the build.
    built_at: Option<Pose>,
    /// Most a particle can have moved since the build, over the particle rebuilds since (m).
    carried: f64,
}

/// Candidates of one chunk of particles found by a (parallel) build.
#[derive(Clone, Debug, Default)]
struct BuildChunk {
    cand: Vec<Candidate>,
    near_len: Vec<u32>,
    near_tris: Vec<u32>,
    query: Vec<u32>,
}

/// Particles per chunk of a candidate build (the result does not depend on it).
const BUILD_CHUNK: usize = 2048;

/// Candidate lists, one per body, and their rebuild state.
#[derive(Clone, Debug, Default)]
pub(crate) struct BodyContacts {
    sets: Vec<BodySet>,
    old: Vec<(u64, Candidate)>,
    chunks: Vec<BuildChunk>,
    /// Per part of the body being built: its box in the world (min, max) and in the body frame.
    boxes: Vec<(DVec3, DVec3, tilth_geom::Aabb)>,
    pub skin: f64,
    /// Every body's list must be rebuilt (slots changed, or a checkpoint was loaded).
    pub needs_build: bool,
    /// Work per part of a restored checkpoint, applied as the bodies are added again.
    saved_work: Vec<Vec<f64>>,
    /// Histories of a restored checkpoint, carried over at the first build.
    saved: Vec<Candidate>,
    /// Per-body frames of the current evaluation and the serial path's contact scratch
    /// (reused: no allocation in the step loop).
    frames: Vec<BodyFrame>,
    scratch: Vec<MeshContact>,
    /// Per part of one body: the load summed over the present block of slots ([`LOAD_CHUNK`];
    /// reused: no allocation in the step loop).
    block_loads: Vec<PartLoad>,
}

/// A part's load summed over some candidates: force (N), torque (N m), power (W).
#[derive(Clone, Copy, Debug, Default)]
struct PartLoad {
    force: DVec3,
    torque: DVec3,
    power: f64,
}

/// Adds the block sums `block` to `body`'s part loads and clears them.
fn add_block_loads(body: &mut Body, block: &mut [PartLoad]) {
    for (p, s) in body.parts.iter_mut().zip(block.iter_mut()) {
        p.force += s.force;
        p.torque += s.torque;
        p.power += s.power;
        *s = PartLoad::default();
    }
}

fn key(id: u32, body: u16, part: u16) -> u64 {
    ((id as u64) << 32) | ((body as u64) << 16) | part as u64
}

impl BodyContacts {
    /// A particle rebuild that kept the slots happened, after particles moved at most
    /// `moved` (m) since the previous one: the candidate lists stay valid while that, summed,
    /// and the bodies' own motion stay below the body skin.
    pub fn particles_rebuilt(&mut self, moved: f64) {
        for s in &mut self.sets {
            s.carried += moved;
        }
    }

    /// The bodies whose candidates must be rebuilt before evaluating forces at time `t`, given
    /// that particles moved at most `moving` (m) since the last particle rebuild (half the
    /// particle skin): a bound on the displacement of any body point since its build,
    /// |ΔT| + θ·ρ, plus what particles can have moved, must stay below the body skin.
    fn due(&self, b: usize, body: &Body, t: f64, moving: f64) -> bool {
        let Some(set) = self.sets.get(b) else {
            return true;
        };
        let Some(p0) = &set.built_at else {
            return true;
        };
        self.needs_build
            || body.displacement_bound(p0, &body.pose_at(t)) + set.carried + moving >= self.skin
    }

    /// Rebuilds the candidates of every body that is due at time `t` (see `due`), carrying
    /// histories over by (particle id, body, part). Returns the number of bodies rebuilt.
    pub fn update(
        &mut self,
        k: &Kernel,
        ids: &[u32],
        bodies: &[Body],
        t: f64,
        moving: f64,
        parallel: bool,
    ) -> usize {
        if self.sets.len() != bodies.len() {
            self.sets.resize_with(bodies.len(), BodySet::default);
        }
        let mut built = 0;
        for (b, body) in bodies.iter().enumerate() {
            if self.due(b, body, t, moving) {
                self.build_body(k, ids, b, body, t, parallel);
                built += 1;
            }
        }
        self.needs_build = false;
        self.saved.clear();
        built
    }

    fn build_body(
        &mut self,
        k: &Kernel,
        ids: &[u32],
        b: usize,
        body: &Body,
        t: f64,
        parallel: bool,
    ) {
        let set = &mut self.sets[b];
        self.old.clear();
        for c in set.cand.iter().chain(&self.saved) {
            if c.patches > 0 && c.body as usize == b {
                self.old.push((key(c.id, c.body, c.part), *c));
            }
        }
        self.old.sort_unstable_by_key(|e| e.0);
        let pose = body.pose_at(t);
        // Each part's box in the world (the body-frame box's corners moved), so that most
        // particles are passed over without a transform.
        self.boxes.clear();
        self.boxes.extend(body.parts.iter().map(|part| {
            let (lo, hi) = part_world_box(&pose, &part.mesh);
            (lo, hi, part.mesh.bounding_box())
        }));
        let boxes = &self.boxes;
        let n = k.pos.len().min(ids.len());
        let nchunks = n.div_ceil(BUILD_CHUNK);
        if self.chunks.len() < nchunks {
            self.chunks.resize_with(nchunks, BuildChunk::default);
        }
        let skin = self.skin;
        let old = &self.old;
        let fill = |(ci, ch): (usize, &mut BuildChunk)| {
            ch.cand.clear();
            ch.near_len.clear();
            ch.near_tris.clear();
            let (lo, hi) = (ci * BUILD_CHUNK, ((ci + 1) * BUILD_CHUNK).min(n));
            let chunk = k.pos[lo..hi]
                .iter()
                .zip(&k.radius[lo..hi])
                .zip(&ids[lo..hi]);
            for (off, ((&xw, &radius), &id)) in chunk.enumerate() {
                let i = lo + off;
                let reach = radius + skin;
                let mut x = None;
                for (q, (part, (lo, hi, bb))) in body.parts.iter().zip(boxes).enumerate() {
                    let r3 = DVec3::splat(reach);
                    if xw.cmplt(*lo - r3).any() || xw.cmpgt(*hi + r3).any() {
                        continue;
                    }
                    let xb = *x.get_or_insert_with(|| pose.inverse_transform_point(xw));
                    if xb.cmplt(bb.min - r3).any() || xb.cmpgt(bb.max + r3).any() {
                        continue;
                    }
                    ch.query.clear();
                    part.mesh.triangles_near(xb, reach, &mut ch.query);
                    if ch.query.is_empty() {
                        continue;
                    }
                    let kk = key(id, b as u16, q as u16);
                    let mut c = match old.binary_search_by_key(&kk, |e| e.0) {
                        Ok(at) => old[at].1,
                        Err(_) => Candidate::default(),
                    };
                    c.slot = i as u32;
                    c.id = id;
                    c.body = b as u16;
                    c.part = q as u16;
                    ch.cand.push(c);
                    ch.near_len.push(ch.query.len() as u32);
                    ch.near_tris.extend_from_slice(&ch.query);
                }
            }
        };
        let chunks = &mut self.chunks[..nchunks];
        if parallel {
            chunks.par_iter_mut().enumerate().for_each(fill);
        } else {
            chunks.iter_mut().enumerate().for_each(fill);
        }
        // slot order, then part: the chunks in order
        set.cand.clear();
        set.near_start.clear();
        set.near_tris.clear();
        set.near_start.push(0);
        for ch in chunks.iter() {
            set.cand.extend_from_slice(&ch.cand);
            set.near_tris.extend_from_slice(&ch.near_tris);
            let mut at = *set.near_start.last().expect("starts with 0");
            for &l in &ch.near_len {
                at += l;
                set.near_start.push(at);
            }
        }
        set.out.clear();
        set.out.resize(set.cand.len(), CandidateOut::default());
        set.built_at = Some(pose);
        set.carried = 0.0;
    }

    /// Every body's candidates in list order (body, slot, part) with their near triangles
    /// (read only).
    pub(crate) fn listed(&self) -> Vec<ListedCandidate> {
        self.sets
            .iter()
            .flat_map(|s| {
                s.cand.iter().enumerate().map(|(ci, c)| ListedCandidate {
                    slot: c.slot,
                    id: c.id,
                    body: c.body,
                    part: c.part,
                    patches: c.patches,
                    patch: c.patch,
                    history: c.history,
                    near: s.near_tris[s.near_start[ci] as usize..s.near_start[ci + 1] as usize]
                        .to_vec(),
                })
            })
            .collect()
    }

    /// The state a checkpoint keeps.
    pub fn save(&self, bodies: &[Body]) -> SavedBodies {
        SavedBodies {
            candidates: self
                .sets
                .iter()
                .flat_map(|s| s.cand.iter())
                .filter(|c| c.patches > 0)
                .copied()
                .collect(),
            work: bodies
                .iter()
                .map(|b| b.parts.iter().map(|p| p.work).collect())
                .collect(),
        }
    }

    /// Takes the histories of a checkpoint; they are carried over at the next build (by
    /// particle id, body and part), once the bodies have been added again.
    pub fn load(&mut self, saved: SavedBodies) {
        self.sets.clear();
        self.saved = saved.candidates;
        self.saved_work = saved.work;
        self.needs_build = true;
    }

    /// Gives body number `index` the work of a restored checkpoint.
    pub fn restore_work(&mut self, index: usize, body: &mut Body) {
        if let Some(w) = self.saved_work.get(index) {
            for (p, &w) in body.parts.iter_mut().zip(w) {
                p.work = w;
            }
        }
    }

    /// Particles touching a body at the last force evaluation.
    pub fn touching(&self) -> impl Iterator<Item = BodyContact> + '_ {
        self.sets
            .iter()
            .flat_map(|s| s.cand.iter().zip(&s.out))
            .filter(|(_, o)| o.touching)
            .map(|(c, o)| BodyContact {
                slot: c.slot as usize,
                id: c.id,
                body: c.body as usize,
                part: c.part as usize,
                triangle: o.triangle,
                normal_force: o.normal_force,
                overlap: o.overlap,
            })
    }
}

/// Contact of one candidate with its part, the body's pose and velocities given by `frame`.
fn candidate_forces(
    k: &Kernel,
    body: &Body,
    frame: &BodyFrame,
    c: &mut Candidate,
    near: &[u32],
    scratch: &mut Vec<MeshContact>,
) -> CandidateOut {
    let pose = &frame.pose;
    let i = c.slot as usize;
    let part = &body.parts[c.part as usize];
    let r = k.radius[i];
    let x_body = pose.inverse_transform_point(k.pos[i]);
    // the triangles within the body skin at the build include all within reach now
    part.mesh
        .sphere_contacts_among(x_body, r, 0.0, near, scratch);
    let law = &k.laws[k.material[i] as usize * k.nm + part.material as usize];
    let (reference, omega_b) = (frame.reference, frame.velocity.omega);
    let wi = k.omega[i];
    let mut out = CandidateOut {
        evaluated: true,
        ..CandidateOut::default()
    };
    let mut new_patch = [0u32; MAX_PATCHES];
    let mut new_hist = [ContactHistory::default(); MAX_PATCHES];
    let mut kept = 0usize;
    let mut deepest = f64::NEG_INFINITY;
    for mc in scratch.iter() {
        let delta = r - mc.distance;
        let n = pose.transform_vector(mc.normal);
        let xc = pose.transform_point(mc.point);
        let arm = mc.distance;
        let v_tool = frame.velocity.at(xc - body.placement);
        let geometry = ContactGeometry {
            delta,
            normal: n,
            r_star: r,
            m_star: k.mass[i],
            rel_vel: k.vel[i] - (arm * wi).cross(n) - v_tool,
            arm_i: arm,
            arm_j: 0.0,
            omega_i: wi,
            omega_j: omega_b,
            inertia_i: k.inertia[i],
            inertia_j: f64::INFINITY,
            dt: k.dt,
        };
        let at = (0..c.patches as usize).find(|&s| c.patch[s] == mc.patch);
        let mut h = at.map_or(ContactHistory::default(), |s| c.history[s]);
        let Some(f): Option<ContactForces> = law.compute(&geometry, &mut h) else {
            continue;
        };
        if kept < MAX_PATCHES {
            new_patch[kept] = mc.patch;
            new_hist[kept] = h;
            kept += 1;
        }
        if delta > k.geometry_overlap_limit * r {
            out.violation = out.violation.max(delta / r);
        }
        out.force += f.force;
        out.torque += f.torque_i;
        out.rolling += f.rolling_i;
        out.elastic += f.elastic_energy;
        out.load_force -= f.force;
        if (out.contacts as usize) < MAX_PATCHES {
            out.per_contact[out.contacts as usize] = (mc.triangle, -f.force);
            out.contacts += 1;
        }
        out.load_torque += (xc - reference).cross(-f.force);
        if body.include_rolling_in_loads {
            out.load_torque -= f.rolling_i;
        }
        out.power += f.force.dot(v_tool);
        out.normal_force += f.normal_force;
        out.touching = true;
        if delta > deepest {
            deepest = delta;
            out.triangle = mc.triangle;
            out.overlap = delta;
        }
    }
    c.patches = kept as u8;
    c.patch = new_patch;
    c.history = new_hist;
    out
}

/// A part's box in the world at `pose` (m): the box of its body-frame bounding box's eight
/// corners moved, which holds every triangle of the part (the candidate build's prefilter).
pub fn part_world_box(pose: &Pose, mesh: &Mesh) -> (DVec3, DVec3) {
    let bb = mesh.bounding_box();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for c in 0..8 {
        let corner = DVec3::new(
            if c & 1 == 0 { bb.min.x } else { bb.max.x },
            if c & 2 == 0 { bb.min.y } else { bb.max.y },
            if c & 4 == 0 { bb.min.z } else { bb.max.z },
        );
        let w = pose.transform_point(corner);
        lo = lo.min(w);
        hi = hi.max(w);
    }
    (lo, hi)
}

/// Body forces at time `t`: adds to the particle accumulators, fills the part loads.
/// Candidates are evaluated in parallel into per-candidate buffers and summed in candidate
/// order, so the result is the same for any thread count. Each part's load is a blocked sum
/// ([`LOAD_CHUNK`]): per block of slots, its touching candidates in list order from zero, then
/// the blocks in slot order from zero — the order the GPU backend sums in parallel. It differs
/// from one serial sum over the candidates by round-off only, and nothing feeds back: the
/// tools are kinematic, their loads are sensors.
pub(crate) fn body_forces(
    k: &Kernel,
    bodies: &mut [Body],
    bc: &mut BodyContacts,
    t: f64,
    acc: Accumulators,
    mut v: Violation,
    parallel: bool,
) -> Violation {
    let BodyContacts {
        sets,
        frames,
        scratch,
        block_loads,
        ..
    } = bc;
    frames.clear();
    frames.extend(bodies.iter().map(|b| {
        let pose = b.pose_at(t);
        BodyFrame {
            pose,
            reference: pose.transform_point(DVec3::ZERO),
            velocity: b.schedule.velocity_field(t),
        }
    }));
    let (bodies_ro, frames): (&[Body], &[BodyFrame]) = (bodies, frames);
    for set in sets.iter_mut() {
        let BodySet {
            cand,
            out,
            near_start,
            near_tris,
            ..
        } = set;
        let (near_start, near_tris) = (&near_start[..], &near_tris[..]);
        let eval = |(ci, (c, o)): (usize, (&mut Candidate, &mut CandidateOut)),
                    scratch: &mut Vec<MeshContact>| {
            let b = c.body as usize;
            if let Some(sl) = k.sleep {
                let v = &frames[b].velocity;
                if v.linear != DVec3::ZERO || v.omega != DVec3::ZERO {
                    // particles listed near a moving body stay (or wake) up
                    sl.wake(c.slot as usize);
                } else if o.evaluated && !sl.evaluate_all && sl.asleep[c.slot as usize] != 0 {
                    // A sleeper against a body at rest: neither moves, so the contact is
                    // frozen like a pair of two sleepers. Its last evaluation stands (forces,
                    // loads, history), without the mesh query.
                    return;
                }
            }
            let near = &near_tris[near_start[ci] as usize..near_start[ci + 1] as usize];
            *o = candidate_forces(k, &bodies_ro[b], &frames[b], c, near, scratch);
        };
        if parallel {
            cand.par_iter_mut()
                .zip(out.par_iter_mut())
                .enumerate()
                .with_min_len(256)
                .for_each_init(|| Vec::with_capacity(8), |s, pair| eval(pair, s));
        } else {
            for pair in cand.iter_mut().zip(out.iter_mut()).enumerate() {
                eval(pair, scratch);
            }
        }
    }
    for b in bodies.iter_mut() {
        let record = b.record_triangle_forces;
        for p in &mut b.parts {
            p.force = DVec3::ZERO;
            p.torque = DVec3::ZERO;
            p.power = 0.0;
            if record {
                p.triangle_force.clear();
                p.triangle_force
                    .resize(p.mesh.triangle_count(), DVec3::ZERO);
            }
        }
    }
    let Accumulators {
        force,
        torque,
        rolling,
        elastic,
    } = acc;
    // The part loads by blocks of LOAD_CHUNK slots: a body's candidates are in slot order, so
    // each (body, block) is one run of the list; a run's sums are added to its body's parts
    // when it ends. A block without touching candidates would add +0.0 to every part, which
    // leaves the sum's bits as they are (a sum from +0.0 is never −0.0): skipping it is the
    // GPU's sum over every block.
    let most_parts = bodies.iter().map(|b| b.parts.len()).max().unwrap_or(0);
    block_loads.clear();
    block_loads.resize(most_parts, PartLoad::default());
    let mut block: Option<(usize, usize)> = None;
    for (c, o) in sets.iter().flat_map(|s| s.cand.iter().zip(&s.out)) {
        if !o.touching {
            continue;
        }
        let i = c.slot as usize;
        force[i] += o.force;
        torque[i] += o.torque;
        rolling[i] += o.rolling;
        elastic[i] += o.elastic;
        let here = (c.body as usize, i / LOAD_CHUNK);
        if block != Some(here) {
            if let Some((b, _)) = block {
                add_block_loads(&mut bodies[b], block_loads);
            }
            block = Some(here);
        }
        let s = &mut block_loads[c.part as usize];
        s.force += o.load_force;
        s.torque += o.load_torque;
        s.power += o.power;
        let p = &mut bodies[c.body as usize].parts[c.part as usize];
        if !p.triangle_force.is_empty() {
            for &(t, f) in &o.per_contact[..o.contacts as usize] {
                p.triangle_force[t as usize] += f;
            }
        }
        if o.violation > 0.0 {
            v.record_body(o.violation, i, c.body as usize, c.part as usize);
        }
    }
    if let Some((b, _)) = block {
        add_block_loads(&mut bodies[b], block_loads);
    }
    v
}

/// Adds power × dt to every part's work (J).
pub(crate) fn integrate_work(bodies: &mut [Body], dt: f64) {
    for b in bodies {
        for p in &mut b.parts {
            p.work += p.power * dt;
        }
    }
}

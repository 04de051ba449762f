//! The force stage of the step (ARCHITECTURE "forces"): every listed pair through its
//! material pair's [`PairLaw`], then every particle–wall candidate.
//!
//! Pairs: the force of pair (i, j) is added to i and subtracted from j at once, as in a serial
//! loop over the CSR rows. To run that on several threads without a per-pair buffer, the rows
//! are cut into fixed blocks of S consecutive slots (chosen by the neighbour build from the
//! list alone, so that almost every j lies within S slots of its i). Block b then writes only
//! rows of blocks b and b + 1: the even blocks run in parallel, then the odd ones, and the few
//! pairs reaching further are kept aside per block and added last. Every particle receives its
//! additions in an order fixed by the list, not by the threads: results are bit-identical for
//! any thread count (tested for 1, 2, 3), and the memory traffic is that of the serial loop.
//!
//! Rolling-resistance torques are summed apart and clamped per particle (`clamp_rolling`)
//! after all contacts, so their sum cannot reverse ω within a step.

use crate::neighbours::NeighbourList;
use crate::walls::Wall;
use glam::DVec3;
use tilth_contact::{ContactForces, ContactGeometry, ContactHistory, PairLaw, RadiusCache, LANES};

/// The per-particle sums a force pass fills: contact force (N), tangential torque (N m),
/// rolling torque before the clamp (N m), elastic energy (J).
pub(crate) struct Accumulators<'a> {
    pub force: &'a mut [DVec3],
    pub torque: &'a mut [DVec3],
    pub rolling: &'a mut [DVec3],
    pub elastic: &'a mut [f64],
}

/// The largest overlap beyond the allowed fraction of the smaller radius seen in one force pass.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Violation {
    /// δ / min(Rᵢ, Rⱼ) (Rᵢ for walls).
    pub ratio: f64,
    /// Slot of the particle concerned (the smaller one of a pair).
    pub slot: usize,
    /// Wall index when against a wall.
    pub wall: Option<usize>,
    /// (body, part) when against a moving body.
    pub body: Option<(usize, usize)>,
}

impl Violation {
    #[inline]
    pub(crate) fn record(&mut self, ratio: f64, slot: usize, wall: Option<usize>) {
        // Max with a deterministic tie-break (lower slot), so any reduction order agrees.
        if ratio > self.ratio || (ratio == self.ratio && ratio > 0.0 && slot < self.slot) {
            *self = Violation {
                ratio,
                slot,
                wall,
                body: None,
            };
        }
    }

    /// As [`Violation::record`], against part `part` of body `body`.
    pub(crate) fn record_body(&mut self, ratio: f64, slot: usize, body: usize, part: usize) {
        if ratio > self.ratio || (ratio == self.ratio && ratio > 0.0 && slot < self.slot) {
            *self = Violation {
                ratio,
                slot,
                wall: None,
                body: Some((body, part)),
            };
        }
    }

    fn merge(a: Violation, b: Violation) -> Violation {
        let mut m = a;
        if b.ratio > 0.0 {
            match b.body {
                Some((body, part)) => m.record_body(b.ratio, b.slot, body, part),
                None => m.record(b.ratio, b.slot, b.wall),
            }
        }
        m
    }
}

/// The sleep state the force pass reads (see `WorldConfig::sleep`). Flags are set by any
/// thread with an atomic OR: the same result in any order.
#[derive(Clone, Copy)]
pub(crate) struct SleepView<'a> {
    pub asleep: &'a [u8],
    /// 1 where the particle changed state at the end of the last step.
    pub changed: &'a [u8],
    pub wake: &'a [std::sync::atomic::AtomicU8],
    /// Sleep speed squared (m²/s²).
    pub speed2: f64,
    /// Evaluate the pairs and wall contacts of sleepers too, for their elastic energy only (the
    /// energy check needs it whole); their forces are not added, so a sleeper's force stays the
    /// sum over its awake partners. A sleeping pair's evaluation leaves its history as it was:
    /// nothing moves relative to the other.
    pub evaluate_all: bool,
}

/// Wake flag bits (see [`SleepView`]): wake up; take a new reference force.
pub(crate) const WAKE: u8 = 1;
pub(crate) const REBASE: u8 = 2;

/// What the pair pass does with one listed pair when sleep is on.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum PairMode {
    /// Evaluate and add the forces.
    Full,
    /// Evaluate for the elastic energy only (two sleepers on an energy-check step).
    Energy,
    /// Not evaluated (two sleepers).
    Skip,
}

impl SleepView<'_> {
    /// What to do with the pair (i, j). A sleeper is flagged to wake when its awake partner is
    /// faster than the sleep speed, and to take a new reference force when the pair has just
    /// joined or left the set of pairs that act on it (the partner changed state).
    #[inline(always)]
    pub fn pair_mode(&self, i: usize, j: usize, vel: &[DVec3]) -> PairMode {
        let (ai, aj) = (self.asleep[i], self.asleep[j]);
        if ai | aj == 0 {
            return PairMode::Full;
        }
        if ai & aj != 0 {
            if self.changed[i] != 0 {
                self.flag(j, REBASE);
            }
            if self.changed[j] != 0 {
                self.flag(i, REBASE);
            }
            return if self.evaluate_all {
                PairMode::Energy
            } else {
                PairMode::Skip
            };
        }
        let (awake, sleeper) = if ai != 0 { (j, i) } else { (i, j) };
        if vel[awake].length_squared() > self.speed2 {
            self.flag(sleeper, WAKE);
        } else if self.changed[awake] != 0 {
            self.flag(sleeper, REBASE);
        }
        PairMode::Full
    }

    /// What to do with the wall contacts of slot i: a sleeper's are not part of its force.
    #[inline(always)]
    pub fn wall_mode(&self, i: usize) -> PairMode {
        if self.asleep[i] == 0 {
            PairMode::Full
        } else if self.evaluate_all {
            PairMode::Energy
        } else {
            PairMode::Skip
        }
    }

    /// Flags slot i to wake (or, if awake, to restart its quiet count).
    #[inline(always)]
    pub fn wake(&self, i: usize) {
        self.flag(i, WAKE);
    }

    #[inline(always)]
    fn flag(&self, i: usize, bit: u8) {
        use std::sync::atomic::Ordering::Relaxed;
        let w = &self.wake[i];
        if w.load(Relaxed) & bit == 0 {
            w.fetch_or(bit, Relaxed);
        }
    }
}

/// Read-only view of everything the pair kernel needs.
pub(crate) struct Kernel<'a> {
    pub pos: &'a [DVec3],
    pub vel: &'a [DVec3],
    pub omega: &'a [DVec3],
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    pub inertia: &'a [f64],
    pub material: &'a [u16],
    pub laws: &'a [PairLaw],
    /// nm×nm: the pair's interaction range beyond touching, upper bound over the radii present (m).
    pub reach: &'a [f64],
    /// nm×nm: hysteretic JKR, where a separated pair interacts only while bonded.
    pub bond_needed: &'a [bool],
    pub nm: usize,
    pub shifts: &'a [DVec3; 27],
    pub dt: f64,
    /// Allowed particle–particle and particle–wall overlap as a fraction of the smaller radius.
    pub overlap_limit: f64,
    /// Allowed particle–body (mesh) overlap as a fraction of the radius; walls (half-spaces)
    /// use `overlap_limit`.
    pub geometry_overlap_limit: f64,
    /// Sleeping particles, when sleep is on.
    pub sleep: Option<SleepView<'a>>,
}

impl Kernel<'_> {
    /// Contact of slots i < j (j seen through periodic image `image`), or `None` when apart
    /// (geometry: [`Kernel::pair_geometry`]).
    #[inline(always)]
    pub fn pair(
        &self,
        i: usize,
        j: usize,
        image: u8,
        h: &mut ContactHistory,
        v: &mut Violation,
    ) -> Option<ContactForces> {
        self.pair_cached(i, j, image, h, v, &mut RadiusCache::default())
    }

    /// As [`Kernel::pair`], with the caller's [`RadiusCache`] (the same result for any cache
    /// state; the force loops keep one per thread).
    #[inline(always)]
    pub fn pair_cached(
        &self,
        i: usize,
        j: usize,
        image: u8,
        h: &mut ContactHistory,
        v: &mut Violation,
        cache: &mut RadiusCache,
    ) -> Option<ContactForces> {
        let (c, li) = self.pair_geometry(i, j, image, h, v)?;
        self.laws[li].compute_cached(&c, h, cache)
    }

    /// The geometry of the contact of slots i < j and the index of its law in `laws`, or `None`
    /// when the pair does not reach the law (out of range, which also clears its history, or
    /// a hysteretic JKR pair apart and unbonded). [`Kernel::pair_cached`] is this and the law.
    ///
    /// Geometry (SPEC §3): n = (xᵢ − xⱼ)/|xᵢ − xⱼ| points from j to i, δ = Rᵢ + Rⱼ − |xᵢ − xⱼ|,
    /// contact point at the middle of the overlap (armᵢ = Rᵢ − δ/2, armⱼ = Rⱼ − δ/2), relative
    /// velocity of i's surface w.r.t. j's there: vᵢ − vⱼ − (armᵢ ωᵢ + armⱼ ωⱼ) × n.
    #[inline(always)]
    pub fn pair_geometry(
        &self,
        i: usize,
        j: usize,
        image: u8,
        h: &mut ContactHistory,
        v: &mut Violation,
    ) -> Option<(ContactGeometry, usize)> {
        let d = self.pos[i] - (self.pos[j] + self.shifts[image as usize]);
        let (ri, rj) = (self.radius[i], self.radius[j]);
        let rsum = ri + rj;
        let li = self.material[i] as usize * self.nm + self.material[j] as usize;
        let reach = rsum + self.reach[li];
        let dist2 = d.length_squared();
        if dist2 >= reach * reach {
            // Quick reject without a square root; a pair that is out of range has no history.
            if *h != ContactHistory::default() {
                *h = ContactHistory::default();
            }
            return None;
        }
        if dist2 > rsum * rsum && !h.bonded && self.bond_needed[li] {
            // Hysteretic JKR: apart and never touched (or broken) → no force (SPEC §3); this
            // skips the law's call for the many separated pairs inside the JKR range.
            return None;
        }
        let dist = dist2.sqrt();
        let n = d * (1.0 / dist);
        let delta = rsum - dist;
        let rmin = ri.min(rj);
        if delta > self.overlap_limit * rmin {
            v.record(delta / rmin, if ri <= rj { i } else { j }, None);
        }
        let (arm_i, arm_j) = (ri - 0.5 * delta, rj - 0.5 * delta);
        let (wi, wj) = (self.omega[i], self.omega[j]);
        let (mi, mj) = (self.mass[i], self.mass[j]);
        let c = ContactGeometry {
            delta,
            normal: n,
            r_star: ri * rj / rsum,
            m_star: mi * mj / (mi + mj),
            rel_vel: self.vel[i] - self.vel[j] - (arm_i * wi + arm_j * wj).cross(n),
            arm_i,
            arm_j,
            omega_i: wi,
            omega_j: wj,
            inertia_i: self.inertia[i],
            inertia_j: self.inertia[j],
            dt: self.dt,
        };
        Some((c, li))
    }

    /// Contact of slot i with `wall` (static), or `None`. R* = Rᵢ, m* = mᵢ, armⱼ = 0, Iⱼ = ∞;
    /// the contact point is on the wall surface (armᵢ = Rᵢ − δ).
    #[inline]
    pub fn wall(
        &self,
        i: usize,
        w: usize,
        wall: &Wall,
        h: &mut ContactHistory,
        v: &mut Violation,
    ) -> Option<(ContactForces, DVec3)> {
        let Some((gap, n)) = wall.probe(self.pos[i]) else {
            *h = ContactHistory::default();
            return None;
        };
        let r = self.radius[i];
        let delta = r - gap;
        // a wall is a half-space: an overlap beyond R cannot push the particle through it
        if delta > self.overlap_limit * r {
            v.record(delta / r, i, Some(w));
        }
        let arm = r - delta;
        let wi = self.omega[i];
        let c = ContactGeometry {
            delta,
            normal: n,
            r_star: r,
            m_star: self.mass[i],
            rel_vel: self.vel[i] - (arm * wi).cross(n),
            arm_i: arm,
            arm_j: 0.0,
            omega_i: wi,
            omega_j: DVec3::ZERO,
            inertia_i: self.inertia[i],
            inertia_j: f64::INFINITY,
            dt: self.dt,
        };
        let li = self.material[i] as usize * self.nm + wall.material as usize;
        self.laws[li]
            .compute(&c, h)
            .map(|f| (f, self.pos[i] - arm * n))
    }
}

/// What particle j receives from a "far" pair (j beyond the next block), kept aside and added
/// after the pass: j's slot, the force on i (N; j receives −force), j's torques (N m).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct FarPair {
    j: u32,
    force: DVec3,
    torque_j: DVec3,
    rolling_j: DVec3,
}

/// Pair forces: zeroes and fills `force`, `torque` (tangential), `rolling` (before the
/// clamp) and `elastic`; the same bits for any thread count (see the module docs).
///
/// The rows are cut into blocks of S = `list.block_rows` consecutive slots. A block adds each
/// pair's force to i and, while j lies in the same or the next block, straight to j; so blocks
/// of one parity (0, 2, 4, … then 1, 3, 5, …) write disjoint windows of two blocks and run
/// in parallel. The rare pairs whose j lies further on are stored per block in `far` and added
/// after both passes, block by block. Every addition happens in an order fixed by the list
/// alone: the result does not depend on the threads, and no per-pair buffer is written.
pub(crate) fn pairs(
    k: &Kernel,
    list: &mut NeighbourList,
    far: &mut Vec<Vec<FarPair>>,
    acc: Accumulators,
    parallel: bool,
) -> Violation {
    let n = acc.force.len();
    if list.block_rows == 0 {
        list.choose_blocks();
    }
    let rows = (list.block_rows as usize).max(1);
    let blocks = n.div_ceil(rows).max(1);
    if far.len() < blocks {
        far.resize_with(blocks, Vec::new);
    }
    let NeighbourList {
        offsets,
        js,
        image,
        history,
        ..
    } = list;
    let Accumulators {
        force,
        torque,
        rolling,
        elastic,
    } = acc;
    let mut v = Violation::default();
    for colour in 0..2 {
        if colour * rows >= n {
            break;
        }
        let r0 = colour * rows;
        let p0 = offsets[r0] as usize;
        let pass = Pass {
            block0: colour,
            rows,
            n,
            offsets,
            js,
            image,
            parallel,
        };
        let w = Window {
            block: colour,
            history: &mut history[p0..],
            force: &mut force[r0..],
            torque: &mut torque[r0..],
            rolling: &mut rolling[r0..],
            elastic: &mut elastic[r0..],
            far: &mut far[colour..blocks],
        };
        // blocks colour, colour + 2, … below `blocks`
        let count = (blocks - colour).div_ceil(2);
        v = Violation::merge(v, pass.run(k, w, count));
    }
    for f in far[..blocks].iter() {
        for o in f {
            let j = o.j as usize;
            force[j] -= o.force;
            torque[j] += o.torque_j;
            rolling[j] += o.rolling_j;
        }
    }
    v
}

/// One colour of the pair pass: blocks `block0`, `block0 + 2`, … of `rows` rows each.
struct Pass<'a> {
    block0: usize,
    rows: usize,
    n: usize,
    offsets: &'a [u32],
    js: &'a [u32],
    image: &'a [u8],
    parallel: bool,
}

/// The arrays from the first row (and pair) of block `block` on, and the far buffers of
/// blocks `block`, `block + 1`, ….
struct Window<'a> {
    block: usize,
    history: &'a mut [ContactHistory],
    force: &'a mut [DVec3],
    torque: &'a mut [DVec3],
    rolling: &'a mut [DVec3],
    elastic: &'a mut [f64],
    far: &'a mut [Vec<FarPair>],
}

impl Pass<'_> {
    /// Runs `count` blocks of this colour starting at `w.block`, halving (with `rayon::join`
    /// when parallel).
    fn run(&self, k: &Kernel, w: Window, count: usize) -> Violation {
        if count == 0 {
            return Violation::default();
        }
        if count == 1 {
            let mut w = w;
            return self.block(k, &mut w);
        }
        let left = count / 2;
        let b = w.block;
        let split_row = ((b + 2 * left) * self.rows).min(self.n);
        let adv_rows = split_row - b * self.rows;
        let adv_pairs = (self.offsets[split_row] - self.offsets[b * self.rows]) as usize;
        let (h0, h1) = w.history.split_at_mut(adv_pairs);
        let (f0, f1) = w.force.split_at_mut(adv_rows);
        let (t0, t1) = w.torque.split_at_mut(adv_rows);
        let (r0, r1) = w.rolling.split_at_mut(adv_rows);
        let (e0, e1) = w.elastic.split_at_mut(adv_rows);
        let (x0, x1) = w.far.split_at_mut((2 * left).min(w.far.len()));
        let a = Window {
            block: b,
            history: h0,
            force: f0,
            torque: t0,
            rolling: r0,
            elastic: e0,
            far: x0,
        };
        let c = Window {
            block: b + 2 * left,
            history: h1,
            force: f1,
            torque: t1,
            rolling: r1,
            elastic: e1,
            far: x1,
        };
        // halves in order, in parallel or not: the same additions either way
        let (va, vc) = if self.parallel {
            rayon::join(|| self.run(k, a, left), || self.run(k, c, count - left))
        } else {
            (self.run(k, a, left), self.run(k, c, count - left))
        };
        Violation::merge(va, vc)
    }

    /// The rows of block `w.block`: forces to i and to j within the window of this block and
    /// the next, the rest to the block's far buffer. Blocks of colour 0 first zero their window.
    fn block(&self, k: &Kernel, w: &mut Window) -> Violation {
        let b = w.block;
        let row0 = b * self.rows;
        let row1 = ((b + 1) * self.rows).min(self.n);
        let win_end = ((b + 2) * self.rows).min(self.n);
        let wn = win_end - row0;
        if self.block0 == 0 {
            w.force[..wn].fill(DVec3::ZERO);
            w.torque[..wn].fill(DVec3::ZERO);
            w.rolling[..wn].fill(DVec3::ZERO);
        }
        let far = &mut w.far[0];
        far.clear();
        let mut v = Violation::default();
        let mut cache = RadiusCache::default();
        let p0 = self.offsets[row0] as usize;
        let mut out = Out {
            row0,
            win_end,
            row: Row::new(row0),
            force: &mut *w.force,
            torque: &mut *w.torque,
            rolling: &mut *w.rolling,
            elastic: &mut *w.elastic,
            far,
        };
        let mut lanes = Lanes::new();
        for i in row0..row1 {
            let (s, e) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
            for p in s..e {
                let j = self.js[p] as usize;
                let mode = match k.sleep {
                    Some(sl) => sl.pair_mode(i, j, k.vel),
                    None => PairMode::Full,
                };
                if mode == PairMode::Skip {
                    continue;
                }
                let h = &mut w.history[p - p0];
                let Some((c, li)) = k.pair_geometry(i, j, self.image[p], h, &mut v) else {
                    continue;
                };
                let h = *h;
                if lanes.len > 0 && lanes.law != li {
                    lanes.flush(k, w.history, p0, &mut cache, &mut out);
                }
                lanes.push(c, h, li, Queued { i, j, p, mode });
                if lanes.len == LANES {
                    lanes.flush(k, w.history, p0, &mut cache, &mut out);
                }
            }
        }
        lanes.flush(k, w.history, p0, &mut cache, &mut out);
        out.finish_rows_before(row1);
        v
    }
}

/// A listed pair whose law is pending in [`Lanes`]: its slots, its pair index, its mode.
#[derive(Clone, Copy)]
struct Queued {
    i: usize,
    j: usize,
    p: usize,
    mode: PairMode,
}

/// Up to [`LANES`] contacts of one law, evaluated together by [`PairLaw::compute_lanes`] (the
/// scalar law's bits, lane by lane) and then added in the order they were listed, so that the
/// sums are those of the one-at-a-time loop.
struct Lanes {
    geometry: [ContactGeometry; LANES],
    history: [ContactHistory; LANES],
    queued: [Queued; LANES],
    len: usize,
    law: usize,
}

impl Lanes {
    fn new() -> Self {
        let c = ContactGeometry {
            delta: 0.0,
            normal: DVec3::Z,
            r_star: 1.0,
            m_star: 1.0,
            rel_vel: DVec3::ZERO,
            arm_i: 1.0,
            arm_j: 1.0,
            omega_i: DVec3::ZERO,
            omega_j: DVec3::ZERO,
            inertia_i: 1.0,
            inertia_j: 1.0,
            dt: 1.0,
        };
        Lanes {
            geometry: [c; LANES],
            history: [ContactHistory::default(); LANES],
            queued: [Queued {
                i: 0,
                j: 0,
                p: 0,
                mode: PairMode::Full,
            }; LANES],
            len: 0,
            law: 0,
        }
    }

    #[inline(always)]
    fn push(&mut self, c: ContactGeometry, h: ContactHistory, law: usize, q: Queued) {
        let l = self.len;
        self.geometry[l] = c;
        self.history[l] = h;
        self.queued[l] = q;
        self.law = law;
        self.len += 1;
    }

    /// Evaluates the pending contacts, stores their histories back (`history` holds the pairs
    /// from pair index `p0` on) and adds their forces in listed order.
    #[inline]
    fn flush(
        &mut self,
        k: &Kernel,
        history: &mut [ContactHistory],
        p0: usize,
        cache: &mut RadiusCache,
        out: &mut Out,
    ) {
        let n = self.len;
        if n == 0 {
            return;
        }
        self.len = 0;
        let law = &k.laws[self.law];
        if n == 1 {
            let q = self.queued[0];
            let h = &mut history[q.p - p0];
            if let Some(c) = law.compute_cached(&self.geometry[0], h, cache) {
                out.add(q, &c);
            }
            return;
        }
        // spare lanes repeat lane 0; their results are not used
        for l in n..LANES {
            self.geometry[l] = self.geometry[0];
            self.history[l] = self.history[0];
        }
        let forces = law.compute_lanes(&self.geometry, &mut self.history, cache);
        for ((q, h), f) in self.queued.iter().zip(&self.history).zip(&forces).take(n) {
            history[q.p - p0] = *h;
            if let Some(c) = f {
                out.add(*q, c);
            }
        }
    }
}

/// The sums of the row being filled.
struct Row {
    i: usize,
    force: DVec3,
    torque: DVec3,
    rolling: DVec3,
    elastic: f64,
}

impl Row {
    fn new(i: usize) -> Self {
        Row {
            i,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
            rolling: DVec3::ZERO,
            elastic: 0.0,
        }
    }
}

/// Where a block's contacts go: the window of this block and the next (from `row0`), the far
/// buffer beyond it, and the open row. Contacts arrive in listed order; a row's sums are added
/// to its slot when the first contact of a later row arrives (or at the block's end), which is
/// when the one-at-a-time loop added them.
struct Out<'a> {
    row0: usize,
    win_end: usize,
    row: Row,
    force: &'a mut [DVec3],
    torque: &'a mut [DVec3],
    rolling: &'a mut [DVec3],
    elastic: &'a mut [f64],
    far: &'a mut Vec<FarPair>,
}

impl Out<'_> {
    /// Closes every row before `i` (rows without contacts add zero and store zero energy).
    #[inline]
    fn finish_rows_before(&mut self, i: usize) {
        while self.row.i < i {
            let l = self.row.i - self.row0;
            self.force[l] += self.row.force;
            self.torque[l] += self.row.torque;
            self.rolling[l] += self.row.rolling;
            self.elastic[l] = self.row.elastic;
            self.row = Row::new(self.row.i + 1);
        }
    }

    #[inline(always)]
    fn add(&mut self, q: Queued, c: &ContactForces) {
        if q.i != self.row.i {
            self.finish_rows_before(q.i);
        }
        self.row.elastic += c.elastic_energy;
        if q.mode == PairMode::Energy {
            return;
        }
        self.row.force += c.force;
        self.row.torque += c.torque_i;
        self.row.rolling += c.rolling_i;
        if q.j < self.win_end {
            let l = q.j - self.row0;
            self.force[l] -= c.force;
            self.torque[l] += c.torque_j;
            self.rolling[l] += c.rolling_j;
        } else {
            self.far.push(FarPair {
                j: q.j as u32,
                force: c.force,
                torque_j: c.torque_j,
                rolling_j: c.rolling_j,
            });
        }
    }
}

/// Wall forces (serial, in the fixed order of the wall-contact list), added to the particles;
/// each wall's force and torque are overwritten with what it felt.
pub(crate) fn walls(
    k: &Kernel,
    contacts: &mut crate::neighbours::WallContacts,
    walls: &mut [Wall],
    out: Accumulators,
    mut v: Violation,
) -> Violation {
    let Accumulators {
        force: p_force,
        torque: p_torque,
        rolling: p_rolling,
        elastic,
    } = out;
    for w in walls.iter_mut() {
        w.force = DVec3::ZERO;
        w.torque = DVec3::ZERO;
    }
    for c in 0..contacts.particle.len() {
        let i = contacts.particle[c] as usize;
        let w = contacts.wall[c] as usize;
        let mode = match k.sleep {
            Some(sl) => sl.wall_mode(i),
            None => PairMode::Full,
        };
        if mode == PairMode::Skip {
            continue;
        }
        if let Some((f, point)) = k.wall(i, w, &walls[w], &mut contacts.history[c], &mut v) {
            if mode == PairMode::Energy {
                elastic[i] += f.elastic_energy;
                continue;
            }
            p_force[i] += f.force;
            p_torque[i] += f.torque_i;
            p_rolling[i] += f.rolling_i;
            elastic[i] += f.elastic_energy;
            let wall = &mut walls[w];
            wall.force -= f.force;
            wall.torque += (point - wall.reference_point()).cross(-f.force);
        }
    }
    v
}

/// Adds the rolling-resistance torques to the torques, clamped per particle so that their sum
/// cannot reverse ω within one step: |τ_roll| ≤ I |ω| / dt (SPEC §3 "the torque must never
/// reverse ω within one step"). The contact law clamps each contact; with several contacts the
/// sum of the per-contact clamps can still overshoot and makes ω flip sign every step (a
/// period-2 chatter seen in dense JKR packs). `omega` is the angular velocity the law saw.
pub(crate) fn clamp_rolling(
    torque: &mut [DVec3],
    rolling: &[DVec3],
    omega: &[DVec3],
    inertia: &[f64],
    dt: f64,
    parallel: bool,
) {
    #[inline(always)]
    fn one(t: &mut DVec3, r: DVec3, w: DVec3, inertia: f64, dt: f64) {
        let r2 = r.length_squared();
        if r2 > 0.0 {
            let limit = inertia * w.length() / dt;
            *t += if r2 > limit * limit {
                r * (limit / r2.sqrt())
            } else {
                r
            };
        }
    }
    if parallel {
        use rayon::prelude::*;
        torque
            .par_iter_mut()
            .zip(rolling.par_iter())
            .zip(omega.par_iter())
            .zip(inertia.par_iter())
            .with_min_len(2048)
            .for_each(|(((t, &r), &w), &i)| one(t, r, w, i, dt));
    } else {
        for (((t, &r), &w), &i) in torque.iter_mut().zip(rolling).zip(omega).zip(inertia) {
            one(t, r, w, i, dt);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::CellGrid;
    use crate::domain::Domain;
    use crate::materials::MaterialTable;
    use crate::neighbours::{image_shifts, MIN_BLOCK_ROWS, NO_SLOT};
    use crate::particles::Particles;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use tilth_contact::{Interaction, JkrVariant, Material, NormalModel, RollingModel};

    const R: f64 = 0.004;

    /// 24³ soil spheres (R = 4 mm) on a jittered cubic lattice of spacing 1.98 R (every face
    /// neighbour overlaps by about 0.02 R), periodic in x and y, EDEM JKR γ = 75 J/m², random
    /// velocities, spins and shear histories: a list of ≈ 41,000 pairs (the parallel pass
    /// splits it into ≥ 8 blocks).
    struct Pack {
        p: Particles,
        list: NeighbourList,
        table: MaterialTable,
        shifts: [DVec3; 27],
        reach: Vec<f64>,
    }

    fn pack() -> Pack {
        let soil = Material {
            density: 1850.0,
            poisson: 0.38,
            shear_modulus: 1.0e6,
        };
        let jkr = Interaction {
            restitution: 0.45,
            static_friction: 0.5,
            rolling_friction: 0.21,
            normal: NormalModel::Jkr {
                surface_energy: 75.0,
                variant: JkrVariant::Edem,
            },
            cohesion: None,
            rolling: RollingModel::Cdt,
        };
        let table = MaterialTable::new(&[soil], &[((0, 0), jkr)]).unwrap();
        let m = 24;
        let a = 1.98 * R;
        let domain = Domain::new(
            DVec3::ZERO,
            DVec3::new(m as f64 * a, m as f64 * a, (m + 2) as f64 * a),
            [true, true, false],
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut p = Particles::default();
        let mut v3 = |s: f64| {
            DVec3::new(
                rng.gen_range(-s..s),
                rng.gen_range(-s..s),
                rng.gen_range(-s..s),
            )
        };
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    let x = DVec3::new(
                        (i as f64 + 0.5) * a,
                        (j as f64 + 0.5) * a,
                        (k as f64 + 1.5) * a,
                    );
                    p.push(x + v3(0.01 * R), R, soil.density, 0, p.len() as u32);
                }
            }
        }
        for i in 0..p.len() {
            p.vel[i] = v3(0.05);
            p.omega[i] = v3(20.0);
        }
        let reach = vec![table.law(0, 0).range(0.5 * R)];
        let extra = [reach[0] + 0.2 * R];
        let mut cells = CellGrid::default();
        cells
            .configure(&domain, 2.0 * R + extra[0], p.len())
            .unwrap();
        cells.bin(&p.pos);
        let mut list = NeighbourList::default();
        list.build(&p, &vec![NO_SLOT; p.len()], &cells, &domain, &extra, 1);
        for h in &mut list.history {
            h.shear = v3(1e-6).to_array();
        }
        Pack {
            p,
            list,
            table,
            shifts: image_shifts(&domain),
            reach,
        }
    }

    struct Sums {
        force: Vec<DVec3>,
        torque: Vec<DVec3>,
        rolling: Vec<DVec3>,
        elastic: Vec<f64>,
        history: Vec<ContactHistory>,
    }

    /// The kernel over a test pack (one material, no bonds, no overlap limit).
    fn kernel(pk: &Pack) -> Kernel<'_> {
        let p = &pk.p;
        Kernel {
            pos: &p.pos,
            vel: &p.vel,
            omega: &p.omega,
            radius: &p.radius,
            mass: &p.mass,
            inertia: &p.inertia,
            material: &p.material,
            laws: pk.table.laws(),
            reach: &pk.reach,
            bond_needed: &[false],
            nm: 1,
            shifts: &pk.shifts,
            dt: 1e-6,
            overlap_limit: f64::INFINITY,
            geometry_overlap_limit: f64::INFINITY,
            sleep: None,
        }
    }

    /// The pair pass on `threads` threads with reduction blocks of `rows` rows; also returns
    /// the number of blocks and of far pairs.
    fn run(pk: &Pack, threads: usize, rows: u32) -> (Sums, usize, usize) {
        let p = &pk.p;
        let k = kernel(pk);
        let n = p.len();
        let mut list = pk.list.clone();
        list.block_rows = rows;
        let (mut force, mut torque) = (vec![DVec3::NAN; n], vec![DVec3::NAN; n]);
        let (mut rolling, mut elastic) = (vec![DVec3::NAN; n], vec![f64::NAN; n]);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut far = Vec::new();
        pool.install(|| {
            let acc = Accumulators {
                force: &mut force,
                torque: &mut torque,
                rolling: &mut rolling,
                elastic: &mut elastic,
            };
            pairs(&k, &mut list, &mut far, acc, threads > 1)
        });
        let blocks = n.div_ceil(rows as usize);
        let far_pairs = far[..blocks].iter().map(Vec::len).sum();
        let sums = Sums {
            force,
            torque,
            rolling,
            elastic,
            history: list.history,
        };
        (sums, blocks, far_pairs)
    }

    #[test]
    fn pair_pass_is_bit_identical_for_any_thread_count_and_sums_every_pair() {
        let pk = pack();
        let n = pk.p.len();
        // The blocks the list chose (no far pairs expected), and the smallest blocks, where
        // many pairs reach beyond the next block and go through the far buffers.
        let chosen = pk.list.block_rows;
        let mut runs = Vec::new();
        for rows in [chosen, MIN_BLOCK_ROWS as u32] {
            let (s1, blocks, far1) = run(&pk, 1, rows);
            assert!(blocks >= 4, "{blocks} blocks of {rows} rows");
            for t in [2, 3] {
                let (st, _, fart) = run(&pk, t, rows);
                let bits = |v: &[DVec3]| {
                    v.iter()
                        .map(|x| x.to_array().map(f64::to_bits))
                        .collect::<Vec<_>>()
                };
                assert_eq!(fart, far1);
                assert_eq!(bits(&s1.force), bits(&st.force), "force, {t} threads");
                assert_eq!(bits(&s1.torque), bits(&st.torque), "torque, {t} threads");
                assert_eq!(bits(&s1.rolling), bits(&st.rolling), "rolling, {t} threads");
                let e = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(e(&s1.elastic), e(&st.elastic), "elastic, {t} threads");
                assert!(s1.history == st.history, "history, {t} threads");
            }
            runs.push((rows, blocks, far1, s1));
        }
        assert!(
            runs[1].2 > 1000,
            "{} far pairs at the smallest blocks",
            runs[1].2
        );
        // Reference: every listed pair evaluated on its own (fresh copy of its history) and
        // added to both particles, in list order. Equal to round-off: no pair lost or doubled
        // across blocks. Newton's third law: the forces sum to zero (no walls).
        let k = kernel(&pk);
        let (mut f, mut t) = (vec![DVec3::ZERO; n], vec![DVec3::ZERO; n]);
        let mut scale = vec![0.0; n];
        let mut v = Violation::default();
        let mut contacts = 0;
        for (idx, (i, j, img)) in pk.list.pairs().enumerate() {
            let mut h = pk.list.history[idx];
            if let Some(c) = k.pair(i, j, img, &mut h, &mut v) {
                contacts += 1;
                f[i] += c.force;
                f[j] -= c.force;
                t[i] += c.torque_i;
                t[j] += c.torque_j;
                scale[i] += c.force.length();
                scale[j] += c.force.length();
            }
        }
        assert!(contacts > 30_000, "{contacts} contacts");
        for (rows, blocks, far_pairs, s1) in &runs {
            let mut worst: f64 = 0.0;
            for i in 0..n {
                let e = (s1.force[i] - f[i])
                    .length()
                    .max((s1.torque[i] - t[i]).length() / R);
                worst = worst.max(e / scale[i]);
            }
            assert!(
                worst < 1e-13,
                "sums differ from the pairwise reference by {worst:.2e} ({rows} rows a block)"
            );
            let total: DVec3 = s1.force.iter().sum();
            let magnitude: f64 = scale.iter().sum();
            assert!(total.length() < 1e-13 * magnitude, "Σ F = {total}");
            println!(
                "{n} particles, {} pairs, {contacts} contacts, {blocks} blocks of {rows} rows, \
                 {far_pairs} far pairs: 1/2/3 threads bit-identical; vs pairwise sums \
                 {worst:.1e}; |ΣF|/Σ|F| = {:.1e}",
                pk.list.pair_count(),
                total.length() / magnitude
            );
        }
    }
}

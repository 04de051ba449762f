//! The force stage of the step (ARCHITECTURE "forces"): every listed pair through its
//! material pair's [`PairLaw`], then every particle–wall candidate.
//!
//! Serial path: one pass over the CSR rows; the force of pair (i, j) is added to i and
//! subtracted from j at once. Parallel path: pass 1 splits the rows into blocks (rayon::join),
//! sums each row's own contributions and stores in a per-pair buffer only what j receives
//! (pairs are independent, so any split of the work gives the same numbers); pass 2 adds, per
//! particle, its contributions as j (in increasing i, via the transpose) to its own sum —
//! exactly the additions of the serial loop in the same order, so the result is bit-identical
//! for any number of threads (tested for 1, 2, 3).
//!
//! Rolling-resistance torques are summed apart and clamped per particle (`clamp_rolling`)
//! after all contacts, so their sum cannot reverse ω within a step.

use crate::neighbours::NeighbourList;
use crate::walls::Wall;
use glam::DVec3;
use rayon::prelude::*;
use tilth_contact::{ContactForces, ContactGeometry, ContactHistory, PairLaw, RadiusCache};

/// The per-particle sums a force pass fills: contact force (N), tangential torque (N m),
/// rolling torque before the clamp (N m), elastic energy (J).
pub(crate) struct Accumulators<'a> {
    pub force: &'a mut [DVec3],
    pub torque: &'a mut [DVec3],
    pub rolling: &'a mut [DVec3],
    pub elastic: &'a mut [f64],
}

/// What particle j receives from one pair in the parallel path (N, N m).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PairOut {
    /// Force on i (N); j receives −force.
    force: DVec3,
    torque_j: DVec3,
    rolling_j: DVec3,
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
}

impl Kernel<'_> {
    /// Contact of slots i < j (j seen through periodic image `image`), or `None` when apart.
    ///
    /// Geometry (SPEC §3): n = (xᵢ − xⱼ)/|xᵢ − xⱼ| points from j to i, δ = Rᵢ + Rⱼ − |xᵢ − xⱼ|,
    /// contact point at the middle of the overlap (armᵢ = Rᵢ − δ/2, armⱼ = Rⱼ − δ/2), relative
    /// velocity of i's surface w.r.t. j's there: vᵢ − vⱼ − (armᵢ ωᵢ + armⱼ ωⱼ) × n.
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
        self.laws[li].compute_cached(&c, h, cache)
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

/// Serial pair forces: zeroes and fills `force`, `torque` (tangential), `rolling` (before the
/// clamp) and `elastic`.
pub(crate) fn pairs_serial(
    k: &Kernel,
    list: &mut NeighbourList,
    force: &mut [DVec3],
    torque: &mut [DVec3],
    rolling: &mut [DVec3],
    elastic: &mut [f64],
) -> Violation {
    let mut v = Violation::default();
    let mut cache = RadiusCache::default();
    force.fill(DVec3::ZERO);
    torque.fill(DVec3::ZERO);
    rolling.fill(DVec3::ZERO);
    let n = force.len();
    let NeighbourList {
        offsets,
        js,
        image,
        history,
        ..
    } = list;
    for i in 0..n {
        let row = offsets[i] as usize..offsets[i + 1] as usize;
        let (mut fi, mut ti, mut ri, mut ei) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, 0.0);
        for ((&j, &img), h) in js[row.clone()]
            .iter()
            .zip(&image[row.clone()])
            .zip(&mut history[row])
        {
            let j = j as usize;
            if let Some(c) = k.pair_cached(i, j, img, h, &mut v, &mut cache) {
                fi += c.force;
                ti += c.torque_i;
                ri += c.rolling_i;
                ei += c.elastic_energy;
                force[j] -= c.force;
                torque[j] += c.torque_j;
                rolling[j] += c.rolling_j;
            }
        }
        force[i] += fi;
        torque[i] += ti;
        rolling[i] += ri;
        elastic[i] = ei;
    }
    v
}

/// Parallel pair forces, bit-identical to [`pairs_serial`] (see the module docs).
///
/// Pass 1 splits the CSR rows into contiguous blocks of about equal pair counts (recursive
/// `rayon::join`, no allocation); each block computes its pairs, sums each row's own part
/// into the particle arrays and stores only what the partner j receives in `out`. Pass 2 adds,
/// per particle, its contributions as j (in increasing i, via the transpose) in front of its
/// own sum: the same additions in the same order as the serial loop.
pub(crate) fn pairs_parallel(
    k: &Kernel,
    list: &mut NeighbourList,
    out: &mut Vec<PairOut>,
    acc: Accumulators,
) -> Violation {
    let np = list.js.len();
    if out.len() < np {
        out.resize(np, PairOut::default());
    }
    let NeighbourList {
        offsets,
        js,
        image,
        history,
        t_offsets,
        t_pairs,
        ..
    } = list;
    let n = acc.force.len();
    let Accumulators {
        force,
        torque,
        rolling,
        elastic,
    } = acc;
    let block = Block {
        row0: 0,
        offsets,
        js,
        image,
        history: &mut history[..],
        out: &mut out[..np],
        force: &mut force[..],
        torque: &mut torque[..],
        rolling: &mut rolling[..],
        elastic: &mut elastic[..],
    };
    let v = block.run(k, n);
    let out = &out[..np];
    let (t_offsets, t_pairs) = (&*t_offsets, &*t_pairs);
    force
        .par_iter_mut()
        .zip(torque.par_iter_mut())
        .zip(rolling.par_iter_mut())
        .enumerate()
        .with_min_len(2048)
        .for_each(|(i, ((f, t), r))| {
            let (mut fs, mut ts, mut rs) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
            for &p in &t_pairs[t_offsets[i] as usize..t_offsets[i + 1] as usize] {
                let o = &out[p as usize];
                fs -= o.force;
                ts += o.torque_j;
                rs += o.rolling_j;
            }
            *f = fs + *f;
            *t = ts + *t;
            *r = rs + *r;
        });
    v
}

/// A contiguous block of CSR rows with the matching slices of every array.
struct Block<'a> {
    /// First row (particle slot) of the block.
    row0: usize,
    offsets: &'a [u32],
    js: &'a [u32],
    image: &'a [u8],
    /// Pairs `offsets[row0]..offsets[row0 + rows]`.
    history: &'a mut [ContactHistory],
    out: &'a mut [PairOut],
    /// Rows `row0..row0 + rows`.
    force: &'a mut [DVec3],
    torque: &'a mut [DVec3],
    rolling: &'a mut [DVec3],
    elastic: &'a mut [f64],
}

impl Block<'_> {
    fn run(self, k: &Kernel, rows: usize) -> Violation {
        let p0 = self.offsets[self.row0] as usize;
        let p1 = self.offsets[self.row0 + rows] as usize;
        if p1 - p0 <= 4096 || rows < 64 {
            return self.serial(k, rows);
        }
        // Split at the row where half of the pairs are done.
        let half = (p0 + p1) / 2;
        let rows_left = self.offsets[self.row0..self.row0 + rows]
            .partition_point(|&o| (o as usize) < half)
            .max(1);
        let pairs_left = self.offsets[self.row0 + rows_left] as usize - p0;
        let (h0, h1) = self.history.split_at_mut(pairs_left);
        let (o0, o1) = self.out.split_at_mut(pairs_left);
        let (f0, f1) = self.force.split_at_mut(rows_left);
        let (t0, t1) = self.torque.split_at_mut(rows_left);
        let (r0, r1) = self.rolling.split_at_mut(rows_left);
        let (e0, e1) = self.elastic.split_at_mut(rows_left);
        let (base, offsets, js, image) = (self.row0, self.offsets, self.js, self.image);
        let left = Block {
            row0: base,
            offsets,
            js,
            image,
            history: h0,
            out: o0,
            force: f0,
            torque: t0,
            rolling: r0,
            elastic: e0,
        };
        let right = Block {
            row0: base + rows_left,
            offsets,
            js,
            image,
            history: h1,
            out: o1,
            force: f1,
            torque: t1,
            rolling: r1,
            elastic: e1,
        };
        let (a, b) = rayon::join(|| left.run(k, rows_left), || right.run(k, rows - rows_left));
        Violation::merge(a, b)
    }

    fn serial(self, k: &Kernel, rows: usize) -> Violation {
        let mut v = Violation::default();
        let mut cache = RadiusCache::default();
        let p0 = self.offsets[self.row0] as usize;
        for r in 0..rows {
            let i = self.row0 + r;
            let (s, e) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
            let (mut fi, mut ti, mut ri, mut ei) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, 0.0);
            for p in s..e {
                let o = &mut self.out[p - p0];
                match k.pair_cached(
                    i,
                    self.js[p] as usize,
                    self.image[p],
                    &mut self.history[p - p0],
                    &mut v,
                    &mut cache,
                ) {
                    Some(c) => {
                        fi += c.force;
                        ti += c.torque_i;
                        ri += c.rolling_i;
                        ei += c.elastic_energy;
                        *o = PairOut {
                            force: c.force,
                            torque_j: c.torque_j,
                            rolling_j: c.rolling_j,
                        };
                    }
                    None => *o = PairOut::default(),
                }
            }
            self.force[r] = fi;
            self.torque[r] = ti;
            self.rolling[r] = ri;
            self.elastic[r] = ei;
        }
        v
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
        if let Some((f, point)) = k.wall(i, w, &walls[w], &mut contacts.history[c], &mut v) {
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
) {
    for i in 0..torque.len() {
        let r = rolling[i];
        let r2 = r.length_squared();
        if r2 > 0.0 {
            let limit = inertia[i] * omega[i].length() / dt;
            torque[i] += if r2 > limit * limit {
                r * (limit / r2.sqrt())
            } else {
                r
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::CellGrid;
    use crate::domain::Domain;
    use crate::materials::MaterialTable;
    use crate::neighbours::{image_shifts, NO_SLOT};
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
        }
    }

    fn run(pk: &Pack, threads: usize) -> Sums {
        let p = &pk.p;
        let k = kernel(pk);
        let n = p.len();
        let mut list = pk.list.clone();
        let (mut force, mut torque) = (vec![DVec3::NAN; n], vec![DVec3::NAN; n]);
        let (mut rolling, mut elastic) = (vec![DVec3::NAN; n], vec![f64::NAN; n]);
        if threads == 1 {
            pairs_serial(
                &k,
                &mut list,
                &mut force,
                &mut torque,
                &mut rolling,
                &mut elastic,
            );
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out = Vec::new();
            pool.install(|| {
                let acc = Accumulators {
                    force: &mut force,
                    torque: &mut torque,
                    rolling: &mut rolling,
                    elastic: &mut elastic,
                };
                pairs_parallel(&k, &mut list, &mut out, acc)
            });
        }
        Sums {
            force,
            torque,
            rolling,
            elastic,
            history: list.history,
        }
    }

    #[test]
    fn pair_pass_is_bit_identical_for_any_thread_count_and_sums_every_pair() {
        let pk = pack();
        let n = pk.p.len();
        // The parallel pass splits into blocks of ≤ 4096 pairs: make sure there are several.
        assert!(
            pk.list.pair_count() > 8 * 4096,
            "{} pairs",
            pk.list.pair_count()
        );
        let s1 = run(&pk, 1);
        for t in [2, 3] {
            let st = run(&pk, t);
            let bits = |v: &[DVec3]| {
                v.iter()
                    .map(|x| x.to_array().map(f64::to_bits))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&s1.force), bits(&st.force), "force, {t} threads");
            assert_eq!(bits(&s1.torque), bits(&st.torque), "torque, {t} threads");
            assert_eq!(bits(&s1.rolling), bits(&st.rolling), "rolling, {t} threads");
            let e = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(e(&s1.elastic), e(&st.elastic), "elastic, {t} threads");
            assert!(s1.history == st.history, "history, {t} threads");
        }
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
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let e = (s1.force[i] - f[i])
                .length()
                .max((s1.torque[i] - t[i]).length() / R);
            worst = worst.max(e / scale[i]);
        }
        assert!(
            worst < 1e-13,
            "sums differ from the pairwise reference by {worst:.2e}"
        );
        let total: DVec3 = s1.force.iter().sum();
        let magnitude: f64 = scale.iter().sum();
        assert!(total.length() < 1e-13 * magnitude, "Σ F = {total}");
        println!(
            "{n} particles, {} pairs, {contacts} contacts: 1/2/3 threads bit-identical; \
             vs pairwise sums {worst:.1e}; |ΣF|/Σ|F| = {:.1e}",
            pk.list.pair_count(),
            total.length() / magnitude
        );
    }
}

//! Velocity Verlet (kick–drift–kick) for translation and rotation (SPEC §3 "integration";
//! Allen & Tildesley, Computer Simulation of Liquids, §3.2):
//! v ← v + ½ dt (F/m + g), ω ← ω + ½ dt τ/I; x ← x + dt v.
//! Spheres have an isotropic inertia I = 2/5 m R², so ω needs no frame rotation.
//!
//! Velocity-dependent contact forces (damping, tangential spring increment) are evaluated
//! with the predicted full-step translational velocity v(t+dt) ≈ v(t+½dt) + ½dt·a(t), which the
//! first kick writes alongside: with the plain half-step velocity the damping lags by half a
//! step and the restitution has an O(dt) error (−1.2 % at e = 0.1 with 100 steps per contact);
//! with the prediction the error is O(dt²). The angular velocity is NOT predicted: the CDT
//! rolling torque (clamped to stop ω within one step) and the friction torques act on ω like a
//! damper with a rate of order 1/dt, for which the explicit prediction overshoots; in dense JKR
//! packs that made ω and the tangential forces flip sign every step (period-2 chatter, found
//! while testing). Rotation therefore uses the plain half-step ω(t+½dt).

use glam::DVec3;
use rayon::prelude::*;

/// Inputs of a kick.
pub(crate) struct KickIn<'a> {
    pub force: &'a [DVec3],
    pub torque: &'a [DVec3],
    pub inv_mass: &'a [f64],
    pub inv_inertia: &'a [f64],
    pub gravity: DVec3,
    pub half_dt: f64,
    /// Sleeping particles (1 = asleep: not kicked), when sleep is on.
    pub asleep: Option<&'a [u8]>,
}

impl KickIn<'_> {
    #[inline(always)]
    fn sleeping(&self, i: usize) -> bool {
        self.asleep.is_some_and(|a| a[i] != 0)
    }
}

#[inline(always)]
fn kick_one(k: &KickIn, i: usize, v: &mut DVec3, w: &mut DVec3) {
    if k.sleeping(i) {
        return;
    }
    *v += k.half_dt * (k.force[i] * k.inv_mass[i] + k.gravity);
    *w += k.half_dt * k.inv_inertia[i] * k.torque[i];
}

#[inline(always)]
fn kick_predict_one(k: &KickIn, i: usize, v: &mut DVec3, w: &mut DVec3, vp: &mut DVec3) {
    if k.sleeping(i) {
        return;
    }
    let a = k.force[i] * k.inv_mass[i] + k.gravity;
    *v += k.half_dt * a;
    *w += k.half_dt * k.inv_inertia[i] * k.torque[i];
    *vp = *v + k.half_dt * a;
}

/// The first kick: v += ½dt (F/m + g), ω += ½dt τ/I, and the prediction
/// v_pred = v + ½dt (F/m + g) for the force evaluation.
pub(crate) fn kick_predict(
    k: &KickIn,
    vel: &mut [DVec3],
    omega: &mut [DVec3],
    vel_pred: &mut [DVec3],
    parallel: bool,
) {
    if parallel {
        vel.par_iter_mut()
            .zip(omega.par_iter_mut())
            .zip(vel_pred.par_iter_mut())
            .enumerate()
            .with_min_len(2048)
            .for_each(|(i, ((v, w), vp))| kick_predict_one(k, i, v, w, vp));
    } else {
        for (i, ((v, w), vp)) in vel
            .iter_mut()
            .zip(omega.iter_mut())
            .zip(vel_pred.iter_mut())
            .enumerate()
        {
            kick_predict_one(k, i, v, w, vp);
        }
    }
}

/// The second kick: v += ½dt (F/m + g), ω += ½dt τ/I for every particle.
pub(crate) fn kick(k: &KickIn, vel: &mut [DVec3], omega: &mut [DVec3], parallel: bool) {
    if parallel {
        vel.par_iter_mut()
            .zip(omega.par_iter_mut())
            .enumerate()
            .with_min_len(2048)
            .for_each(|(i, (v, w))| kick_one(k, i, v, w));
    } else {
        for (i, (v, w)) in vel.iter_mut().zip(omega.iter_mut()).enumerate() {
            kick_one(k, i, v, w);
        }
    }
}

/// x += dt v. Returns the largest squared displacement since the last neighbour build (m²),
/// or +∞ when a position became NaN or infinite (NaN never compares greater, so it is mapped).
pub(crate) fn drift(
    pos: &mut [DVec3],
    vel: &[DVec3],
    at_build: &[DVec3],
    dt: f64,
    parallel: bool,
) -> f64 {
    #[inline(always)]
    fn one(x: &mut DVec3, v: DVec3, x0: DVec3, dt: f64) -> f64 {
        *x += dt * v;
        let d2 = (*x - x0).length_squared();
        if d2 < f64::INFINITY {
            d2
        } else {
            f64::INFINITY
        }
    }
    if parallel {
        pos.par_iter_mut()
            .zip(vel.par_iter())
            .zip(at_build.par_iter())
            .with_min_len(2048)
            .map(|((x, &v), &x0)| one(x, v, x0, dt))
            .reduce(|| 0.0, f64::max)
    } else {
        let mut m = 0.0f64;
        for ((x, &v), &x0) in pos.iter_mut().zip(vel).zip(at_build) {
            m = m.max(one(x, v, x0, dt));
        }
        m
    }
}

/// The sleep state machine of `WorldConfig::sleep`, run after the second kick. Deterministic:
/// each particle reads only its own state and flags.
/// - An awake particle slower than `speed` (m/s, |v| and |ω|R) whose contacts carry its weight
///   (net force |F + m g| below `balance` × m|g|) counts a quiet step; after `steps` of them it
///   falls asleep with v = ω = 0.
/// - A sleeper's contact force F is the sum over its awake partners (pairs of two sleepers are
///   frozen: neither moves). It takes F as its reference F_ref on the step after it fell
///   asleep, and wakes when its imbalance D = F − F_ref exceeds `force_change` × its weight
///   m|g|: a bond being loaded, however slowly.
/// - When a neighbour falls asleep or wakes, a pair leaves or joins the sum F. On that step the
///   reference moves with it, F_ref = F − D (D of the step before), so that the load built up so
///   far is kept; only that one step's own change goes unseen.
/// - It also wakes when flagged (a fast awake partner, a moving tool nearby). A woken particle
///   starts at rest with the force −m g + (F − F_ref): at sleep time it was in balance under
///   its frozen pairs, its reference and its weight.
pub(crate) struct SleepStep<'a> {
    pub speed: f64,
    pub steps: u32,
    pub force_change: f64,
    /// Net force, in weights, below which a slow particle counts as quiet.
    pub balance: f64,
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    pub gravity: DVec3,
    pub wake: &'a [std::sync::atomic::AtomicU8],
}

/// Mutable per-particle state the sleep step changes (slices of the same slots).
pub(crate) struct SleepState<'a> {
    pub vel: &'a mut [DVec3],
    pub omega: &'a mut [DVec3],
    pub vel_pred: &'a mut [DVec3],
    pub force: &'a mut [DVec3],
    pub torque: &'a mut [DVec3],
    pub asleep: &'a mut [u8],
    pub quiet: &'a mut [u32],
    pub changed: &'a mut [u8],
    pub reference: &'a mut [DVec3],
    pub imbalance: &'a mut [DVec3],
}

impl<'a> SleepState<'a> {
    fn len(&self) -> usize {
        self.vel.len()
    }

    fn split_at(self, mid: usize) -> (SleepState<'a>, SleepState<'a>) {
        let (v0, v1) = self.vel.split_at_mut(mid);
        let (w0, w1) = self.omega.split_at_mut(mid);
        let (p0, p1) = self.vel_pred.split_at_mut(mid);
        let (f0, f1) = self.force.split_at_mut(mid);
        let (t0, t1) = self.torque.split_at_mut(mid);
        let (a0, a1) = self.asleep.split_at_mut(mid);
        let (q0, q1) = self.quiet.split_at_mut(mid);
        let (c0, c1) = self.changed.split_at_mut(mid);
        let (r0, r1) = self.reference.split_at_mut(mid);
        let (d0, d1) = self.imbalance.split_at_mut(mid);
        (
            SleepState {
                vel: v0,
                omega: w0,
                vel_pred: p0,
                force: f0,
                torque: t0,
                asleep: a0,
                quiet: q0,
                changed: c0,
                reference: r0,
                imbalance: d0,
            },
            SleepState {
                vel: v1,
                omega: w1,
                vel_pred: p1,
                force: f1,
                torque: t1,
                asleep: a1,
                quiet: q1,
                changed: c1,
                reference: r1,
                imbalance: d1,
            },
        )
    }
}

impl SleepStep<'_> {
    /// Slot `base + l` of the whole arrays is `l` of `st`.
    fn one(&self, st: &mut SleepState, l: usize, base: usize) {
        use crate::forces::{REBASE, WAKE};
        use std::sync::atomic::Ordering::Relaxed;
        let i = base + l;
        let flags = self.wake[i].load(Relaxed);
        if flags != 0 {
            self.wake[i].store(0, Relaxed);
        }
        let changed = std::mem::replace(&mut st.changed[l], 0) != 0;
        if st.asleep[l] != 0 {
            let f = st.force[l];
            if changed {
                st.reference[l] = f;
                st.imbalance[l] = DVec3::ZERO;
            } else if flags & REBASE != 0 {
                st.reference[l] = f - st.imbalance[l];
            } else {
                st.imbalance[l] = f - st.reference[l];
            }
            let weight = self.mass[i] * self.gravity.length();
            if flags & WAKE != 0
                || st.imbalance[l].length_squared() > (self.force_change * weight).powi(2)
            {
                st.asleep[l] = 0;
                st.changed[l] = 1;
                st.quiet[l] = 0;
                st.force[l] = -self.mass[i] * self.gravity + st.imbalance[l];
                st.torque[l] = DVec3::ZERO;
            }
            return;
        }
        if flags & WAKE != 0 {
            st.quiet[l] = 0;
            return;
        }
        let s2 = self.speed * self.speed;
        let r = self.radius[i];
        // quiet: slow, and its contacts carry its weight (net force below `balance` weights),
        // so that it is not frozen in mid-oscillation
        let weight = self.mass[i] * self.gravity.length();
        let net = st.force[l] + self.mass[i] * self.gravity;
        if st.vel[l].length_squared() < s2
            && st.omega[l].length_squared() * r * r < s2
            && net.length_squared() < (self.balance * weight).powi(2)
        {
            st.quiet[l] = st.quiet[l].saturating_add(1);
            if st.quiet[l] >= self.steps {
                st.asleep[l] = 1;
                st.changed[l] = 1;
                st.vel[l] = DVec3::ZERO;
                st.omega[l] = DVec3::ZERO;
                st.vel_pred[l] = DVec3::ZERO;
            }
        } else {
            st.quiet[l] = 0;
        }
    }

    fn run_from(&self, mut st: SleepState, base: usize, parallel: bool) {
        let n = st.len();
        if parallel && n > 4096 {
            let mid = n / 2;
            let (a, b) = st.split_at(mid);
            rayon::join(
                || self.run_from(a, base, true),
                || self.run_from(b, base + mid, true),
            );
            return;
        }
        for l in 0..n {
            self.one(&mut st, l, base);
        }
    }

    pub fn run(&self, st: SleepState, parallel: bool) {
        self.run_from(st, 0, parallel);
    }
}

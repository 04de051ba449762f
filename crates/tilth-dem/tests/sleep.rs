//! Sleeping particles (`WorldConfig::sleep`, ISSUE 13): a pack at rest falls asleep, stays where
//! the exact engine puts it, wakes where something hits it, and stays deterministic.

mod common;
use common::*;
use tilth_dem::{DVec3, JkrVariant, Sleep, World};

const R: f64 = 0.004;
const SLEEP: Sleep = Sleep {
    speed: 2e-3,
    steps: 200,
    force_change: 0.5,
    start_s: 0.0,
    balance: 0.05,
};

/// 6 × 6 × 6 soil spheres (R = 4 mm) on a jittered lattice of spacing 2.02 R, periodic in x and
/// y, on a floor, EDEM JKR γ = 61.55 J/m² between particles (the paper's soil).
fn pack(threads: usize, sleep: Option<Sleep>) -> (World, f64) {
    let a = 2.02 * R;
    jkr_pack(
        [6, 6, 6],
        R,
        a,
        0.02 * R,
        3,
        (61.55, JkrVariant::Edem, 0.09),
        30.0 * a,
        |c| {
            c.threads = threads;
            c.sleep = sleep;
        },
    )
}

/// Positions by id (m).
fn positions(w: &World) -> Vec<DVec3> {
    let p = w.particles();
    let mut v: Vec<(u32, DVec3)> = (0..p.len()).map(|i| (p.id[i], p.pos[i])).collect();
    v.sort_by_key(|e| e.0);
    v.into_iter().map(|e| e.1).collect()
}

fn bits(w: &World) -> Vec<(u32, [u64; 6], bool)> {
    let p = w.particles();
    let mut v: Vec<_> = (0..p.len())
        .map(|i| {
            let (x, u) = (p.pos[i], p.vel[i]);
            (
                p.id[i],
                [x.x, x.y, x.z, u.x, u.y, u.z].map(f64::to_bits),
                p.is_asleep(i),
            )
        })
        .collect();
    v.sort_by_key(|e| e.0);
    v
}

#[test]
fn a_pack_at_rest_sleeps_where_the_exact_engine_rests_and_wakes_where_it_is_hit() {
    // The pack settles (its speeds fall below 2e-3 m/s after ≈ 0.25 s, to the CDT creep of
    // ≈ 4e-5 m/s by 0.4 s) and then sleeps.
    let steps = 16000;
    let (mut exact, dt) = pack(1, None);
    exact.run(dt, steps).unwrap();
    let (mut sleepy, _) = pack(1, Some(SLEEP));
    sleepy.run(dt, steps).unwrap();
    let n = sleepy.particles().len();
    let asleep = sleepy.particles().asleep_count();
    assert!(
        asleep * 10 >= 9 * n,
        "{asleep} of {n} asleep after {:.3} s",
        steps as f64 * dt
    );
    assert_eq!(exact.particles().asleep_count(), 0);
    // Where they sleep: within what the exact pack still creeps below the sleep speed.
    let (a, b) = (positions(&exact), positions(&sleepy));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (*x - *y).length())
        .fold(0.0, f64::max);
    eprintln!(
        "{asleep}/{n} asleep; largest position difference to the exact engine {:.3e} m = {:.4} R",
        worst,
        worst / R
    );
    assert!(
        worst < 0.05 * R,
        "sleeping pack {worst:.3e} m from the exact one"
    );

    // A sphere thrown down onto the middle of the pack wakes the spheres it hits, and the
    // pack takes it: it comes to rest on top, not inside.
    let top = b.iter().map(|x| x.z).fold(0.0, f64::max);
    let mid = DVec3::new(3.0 * 2.02 * R, 3.0 * 2.02 * R, top + 3.0 * R);
    let id = sleepy.add_particle(mid, R, 0).unwrap();
    let slot = sleepy.particles().index_of(id).unwrap();
    sleepy.particles_mut().vel[slot] = DVec3::new(0.0, 0.0, -0.5);
    let before = positions(&sleepy);
    let mut woke = 0;
    for _ in 0..50 {
        sleepy.run(dt, 10).unwrap();
        let p = sleepy.particles();
        woke = woke.max(n + 1 - p.asleep_count());
    }
    let after = positions(&sleepy);
    let moved = before
        .iter()
        .zip(&after)
        .take(n)
        .filter(|(x, y)| (**x - **y).length() > 1e-6)
        .count();
    let p = sleepy.particles();
    let z = p.pos[p.index_of(id).unwrap()].z;
    eprintln!("impact: up to {woke} awake, {moved} moved by > 1 µm, the sphere rests at z = {z:.4} m (top {top:.4})");
    assert!(woke > 5, "only {woke} particles woke");
    assert!(moved > 3, "only {moved} particles moved");
    assert!(
        z > top,
        "the dropped sphere sank into the pack: z = {z}, top {top}"
    );
}

#[test]
fn sleeping_is_bit_identical_for_any_thread_count_and_through_a_checkpoint() {
    let steps = 12000;
    let (mut one, dt) = pack(1, Some(SLEEP));
    one.run(dt, steps).unwrap();
    let want = bits(&one);
    assert!(one.particles().asleep_count() > 0, "nothing fell asleep");
    let (mut two, _) = pack(2, Some(SLEEP));
    two.run(dt, steps).unwrap();
    assert!(want == bits(&two), "1 and 2 threads differ");
    let (mut first, _) = pack(1, Some(SLEEP));
    first.run(dt, steps / 2 + 137).unwrap();
    let json = serde_json::to_string(&first.checkpoint()).unwrap();
    let mut resumed = World::restore(serde_json::from_str(&json).unwrap(), 3).unwrap();
    resumed.run(dt, steps / 2 - 137).unwrap();
    assert!(want == bits(&resumed), "resumed run differs");
}

/// Pulls the particle `id` upward at `speed` (m/s) for `steps` steps, kinematically (its
/// velocity is set before every step, and it is kept awake), as a clod lifted by a slow tool
/// pulls on its bonds.
fn pull(w: &mut World, id: u32, speed: f64, steps: u64, dt: f64) {
    for _ in 0..steps {
        let slot = w.particles().index_of(id).unwrap();
        w.wake(slot);
        let p = w.particles_mut();
        p.vel[slot] = DVec3::new(0.0, 0.0, speed);
        p.omega[slot] = DVec3::ZERO;
        w.run(dt, 1).unwrap();
    }
}

/// The neighbours' mean rise (m) when the top particle nearest the middle of a settled pack is
/// pulled up at `pull_speed` (m/s) for 2000 steps, and the pull's own rise (m).
fn neighbours_follow(sleep: Option<Sleep>, pull_speed: f64) -> (f64, f64) {
    let (mut w, dt) = pack(1, sleep);
    w.run(dt, 16000).unwrap();
    if sleep.is_some() {
        let n = w.particles().len();
        assert!(
            w.particles().asleep_count() * 10 >= 9 * n,
            "the pack did not fall asleep"
        );
    }
    let s0 = positions(&w);
    // positions() is by id, and ids are the slots at creation
    let (cx, cy) = (3.0 * 2.02 * R, 3.0 * 2.02 * R);
    let score = |k: usize| s0[k].z - 0.3 * ((s0[k].x - cx).abs() + (s0[k].y - cy).abs());
    let top = (0..s0.len())
        .max_by(|&a, &b| score(a).total_cmp(&score(b)))
        .unwrap();
    let touching: Vec<usize> = (0..s0.len())
        .filter(|&k| k != top && (s0[k] - s0[top]).length() < 2.1 * R)
        .collect();
    assert!(
        touching.len() >= 3,
        "{} particles touch the pulled one",
        touching.len()
    );
    pull(&mut w, top as u32, pull_speed, 2000, dt);
    let s1 = positions(&w);
    let rise = touching.iter().map(|&k| s1[k].z - s0[k].z).sum::<f64>() / touching.len() as f64;
    (rise, s1[top].z - s0[top].z)
}

#[test]
fn a_bond_loaded_slower_than_the_sleep_speed_wakes_the_sleeper_it_pulls() {
    // A top particle of a pack at rest is lifted at half the sleep speed: no neighbour is ever
    // fast, but its bonds to the particles below are loaded (to ≈ 70 of their weights before
    // the pull stalls). In the exact engine they follow it part of the way. Held by a speed rule
    // alone (force_change = 10⁹ weights) the sleepers do not move at all; the force rule wakes
    // them and they follow, within what the 0.5-weight threshold lets lag.
    let sleep = Sleep {
        speed: 0.02,
        ..SLEEP
    };
    let (exact, lifted) = neighbours_follow(None, 0.01);
    let (sleepy, _) = neighbours_follow(Some(sleep), 0.01);
    let (speed_only, _) = neighbours_follow(
        Some(Sleep {
            force_change: 1e9,
            ..sleep
        }),
        0.01,
    );
    eprintln!(
        "pulled {lifted:.3e} m; the neighbours rose {exact:.3e} m (exact), {sleepy:.3e} m (sleep), {speed_only:.3e} m (speed rule only)"
    );
    assert!(
        exact > 0.2 * lifted,
        "the exact neighbours did not follow: {exact:.3e} of {lifted:.3e} m"
    );
    assert!(
        (sleepy - exact).abs() < 0.2 * exact,
        "with sleep the neighbours rose {sleepy:.3e} m, the exact engine's {exact:.3e} m"
    );
    assert!(
        speed_only < 0.5 * exact,
        "the speed rule alone let them follow: {speed_only:.3e} m"
    );
}

/// `Sleep::start_s`: until the start time the step is the exact engine's, bit for bit (no
/// particle sleeps, none is skipped); from then on the pack falls asleep as with sleep from
/// t = 0.
#[test]
fn sleep_from_a_start_time_is_the_exact_engine_until_then() {
    let before = 4000;
    let (mut exact, dt) = pack(2, None);
    // sleep begins with the step that starts at step `before` (time = Σ dt, so half a step of
    // margin)
    let late = Sleep {
        start_s: (before as f64 - 0.5) * dt,
        ..SLEEP
    };
    let (mut sleepy, _) = pack(2, Some(late));
    exact.run(dt, before).unwrap();
    sleepy.run(dt, before).unwrap();
    assert_eq!(bits(&exact), bits(&sleepy), "differs before the start time");
    assert_eq!(sleepy.particles().asleep_count(), 0);
    // settled by ≈ 0.4 s (see the test above): then the pack sleeps
    sleepy.run(dt, 12000).unwrap();
    let (n, asleep) = (sleepy.particles().len(), sleepy.particles().asleep_count());
    assert!(
        asleep * 10 >= 9 * n,
        "{asleep} of {n} asleep after the start"
    );
}

const STEEL: tilth_dem::Material = tilth_dem::Material {
    density: 7865.0,
    poisson: 0.3,
    shear_modulus: 7.9e10,
};

/// A 4 × 4 × 3 block of the paper's soil spheres (JKR γ = 61.55 J/m², CDT rolling) on a
/// stationary triangulated steel plate (a tool at rest), no walls. `energy_every`: the
/// engine's energy-check interval (every such step evaluates every contact afresh).
fn block_on_a_plate(sleep: Option<Sleep>, energy_every: u64) -> (World, f64) {
    use tilth_dem::bodies::{Body, BodyPart};
    use tilth_dem::{Domain, Interaction, MaterialTable, NormalModel, WorldConfig};
    let jkr = Interaction {
        normal: NormalModel::Jkr {
            surface_energy: 61.55,
            variant: JkrVariant::Edem,
        },
        ..hertz(0.45, 0.5, 0.09)
    };
    let table = MaterialTable::new(
        &[SOIL, STEEL],
        &[
            ((0, 0), jkr),
            ((0, 1), hertz(0.375, 0.81, 0.25)),
            ((1, 1), hertz(0.5, 0.3, 0.01)),
        ],
    )
    .unwrap();
    let d = Domain::new(
        DVec3::new(-0.06, -0.06, -0.01),
        DVec3::new(0.06, 0.06, 0.1),
        [false; 3],
    )
    .unwrap();
    let mut c = WorldConfig::new(d);
    c.sleep = sleep;
    c.energy_check_interval = energy_every;
    let mut w = World::new(c, table).unwrap();
    let m = tilth_geom::shapes::plate(
        "plate",
        DVec3::new(-0.05, -0.05, 0.0),
        DVec3::X,
        DVec3::Y,
        0.1,
        0.1,
        0.01,
    )
    .unwrap();
    w.add_body(Body::new(
        "plate",
        vec![BodyPart::new("plate", m, 1)],
        tilth_geom::MotionSchedule::stationary(),
        DVec3::ZERO,
    ))
    .unwrap();
    let a = 2.02 * R;
    for k in 0..3 {
        for j in 0..4 {
            for i in 0..4 {
                let x = DVec3::new(
                    (i as f64 - 1.5) * a,
                    (j as f64 - 1.5) * a,
                    (k as f64 + 0.5) * a,
                );
                w.add_particle(x, R, 0).unwrap();
            }
        }
    }
    let dt = w.time_step(0.05).unwrap().dt;
    (w, dt)
}

/// Sleepers resting on a body at rest keep their frozen contacts with it (not evaluated, like
/// a pair of two sleepers): the plate still carries the block's weight, as in the exact
/// engine, and the block rests where it does when every contact is evaluated every step.
#[test]
fn sleepers_on_a_tool_at_rest_keep_loading_it_with_their_weight() {
    let steps = 16000;
    let (mut exact, dt) = block_on_a_plate(None, 100);
    let (mut frozen, _) = block_on_a_plate(Some(SLEEP), 100);
    let (mut fresh, _) = block_on_a_plate(Some(SLEEP), 1);
    for w in [&mut exact, &mut frozen, &mut fresh] {
        w.run(dt, steps).unwrap();
    }
    let n = frozen.particles().len();
    let weight: f64 = frozen.particles().mass.iter().sum::<f64>() * 9.81;
    assert!(frozen.particles().asleep_count() * 10 >= 9 * n);
    let load = |w: &World| w.bodies()[0].force();
    for (name, w) in [("exact", &exact), ("fresh", &fresh), ("frozen", &frozen)] {
        let f = load(w);
        eprintln!(
            "{name}: plate load {:.7e} N against the weight {weight:.7e} N, {} of {n} asleep",
            -f.z,
            w.particles().asleep_count()
        );
        assert!(f.x.abs() + f.y.abs() < 1e-3 * weight, "{name}: {f}");
    }
    // the exact engine: the plate carries the block
    let f = load(&exact);
    assert!((-f.z - weight).abs() < 1e-4 * weight, "exact: {f}");
    // asleep: the block is frozen where it was quiet and balanced, each particle's net force
    // under 5 % of its weight; so is the sum the plate carries (on speed alone: 10 % over)
    let f = load(&frozen);
    assert!((-f.z - weight).abs() < 0.05 * weight, "frozen: {f}");
    // the frozen contacts are what evaluating them again gives
    let (a, b) = (load(&fresh), load(&frozen));
    assert!(
        (a - b).length() < 1e-9 * weight,
        "frozen {b} against evaluated {a}"
    );
    let (a, b) = (positions(&fresh), positions(&frozen));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (*x - *y).length())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-3 * R,
        "frozen contacts moved the block {worst:.3e} m"
    );
}

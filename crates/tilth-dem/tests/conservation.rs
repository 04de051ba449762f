//! Conservation laws through the full World (SPEC §3, §8).

mod common;
use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashSet;
use tilth_dem::world::Other;
use tilth_dem::{DVec3, Material, Wall, World};

const SOFT: Material = Material {
    density: 2500.0,
    poisson: 0.25,
    shear_modulus: 1.0e7,
};

/// `n` spheres of radius `r` on a jittered lattice filling [-half, half]³ (no overlaps) with
/// random velocities of scale `v` (m/s).
fn fill(w: &mut World, n_side: usize, r: f64, half: f64, v: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a = 2.0 * half / n_side as f64;
    for i in 0..n_side {
        for j in 0..n_side {
            for k in 0..n_side {
                let c = DVec3::new(
                    -half + (i as f64 + 0.5) * a,
                    -half + (j as f64 + 0.5) * a,
                    -half + (k as f64 + 0.5) * a,
                );
                let jit = 0.5
                    * (a - 2.0 * r)
                    * DVec3::new(
                        rng.gen_range(-0.9..0.9),
                        rng.gen_range(-0.9..0.9),
                        rng.gen_range(-0.9..0.9),
                    );
                w.add_particle(c + jit, r, 0).unwrap();
            }
        }
    }
    let p = w.particles_mut();
    for i in 0..p.len() {
        p.vel[i] = v * DVec3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        );
    }
}

#[test]
fn elastic_frictionless_gas_in_a_closed_box_conserves_energy() {
    let (r, half) = (0.001, 0.006);
    let mut w = world(SOFT, hertz(1.0, 0.0, 0.0), half, [false; 3]);
    for wall in Wall::bin(
        tilth_dem::DVec3::splat(-half),
        tilth_dem::DVec3::splat(half),
        0,
        true,
    )
    .unwrap()
    {
        w.add_wall(wall).unwrap();
    }
    fill(&mut w, 6, r, half, 1.0, 11); // 216 particles, solid fraction 0.22
    let dt = w.time_step(0.05).unwrap().dt;
    w.step(dt).unwrap();
    let e0 = w.energy().mechanical();
    let mut in_contact: HashSet<(u32, Option<u32>)> = HashSet::new();
    let mut collisions = 0usize;
    let mut worst = 0.0f64;
    let steps = 40_000;
    for s in 0..steps {
        w.step(dt).unwrap();
        if s % 4 == 0 {
            let now: HashSet<(u32, Option<u32>)> = w
                .contacts()
                .iter()
                .map(|c| match c.other {
                    Other::Particle { id, .. } => (c.id_i.min(id), Some(c.id_i.max(id))),
                    Other::Wall(k) => (c.id_i, Some(u32::MAX - k as u32)),
                })
                .collect();
            collisions += now.difference(&in_contact).count();
            in_contact = now;
            worst = worst.max((w.energy().mechanical() - e0).abs() / e0);
        }
    }
    let drift = (w.energy().mechanical() - e0) / e0;
    eprintln!("{collisions} collisions in {steps} steps: energy drift {drift:.3e}, worst excursion {worst:.3e}");
    assert!(collisions > 3000, "only {collisions} collisions");
    assert!(
        drift.abs() < 3e-4 && worst < 1e-3,
        "drift {drift}, worst {worst}"
    );
}

#[test]
fn periodic_box_conserves_momentum_to_round_off() {
    let (r, half) = (0.001, 0.006);
    let mut w = world(SOFT, hertz(0.5, 0.5, 0.2), half, [true; 3]);
    fill(&mut w, 6, r, half, 1.0, 5);
    let momentum = |w: &World| {
        let p = w.particles();
        let (mut m, mut scale) = (DVec3::ZERO, 0.0);
        for i in 0..p.len() {
            m += p.mass[i] * p.vel[i];
            scale += p.mass[i] * p.vel[i].length();
        }
        (m, scale)
    };
    let (p0, scale) = momentum(&w);
    let dt = w.time_step(0.1).unwrap().dt;
    let mut contacts = 0;
    for s in 0..20_000 {
        w.step(dt).unwrap();
        if s % 1000 == 0 {
            contacts += w.contacts().len();
        }
    }
    let (p1, _) = momentum(&w);
    let err = (p1 - p0).length() / scale;
    let ke = w.energy().kinetic();
    eprintln!("momentum error {err:.3e} of Σm|v|; {contacts} contacts sampled; kinetic energy now {ke:.3e} J");
    assert!(contacts > 100);
    assert!(err < 1e-12);
}

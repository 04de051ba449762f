//! The Verlet list equals brute force (SPEC §3 "neighbour search").

mod common;
use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_dem::{
    DVec3, Domain, Interaction, JkrVariant, MaterialTable, NormalModel, SizeDistribution, World,
    WorldConfig,
};

/// 1500 random polydisperse spheres (R 0.5–1.5 mm, two materials, one pair JKR) in a 40 mm box;
/// with `dilute`, 400 of them placed without overlaps.
fn polydisperse(periodic: [bool; 3], seed: u64, sort_every: u32, dilute: bool) -> World {
    let jkr = Interaction {
        normal: NormalModel::Jkr {
            surface_energy: 2.0,
            variant: JkrVariant::Edem,
        },
        ..hertz(0.5, 0.5, 0.1)
    };
    let firm = tilth_dem::Material {
        shear_modulus: 1.0e8,
        ..SOIL
    };
    let table = MaterialTable::new(
        &[firm, STIFF],
        &[
            ((0, 0), jkr),
            ((0, 1), hertz(0.5, 0.5, 0.1)),
            ((1, 1), hertz(0.5, 0.5, 0.1)),
        ],
    )
    .unwrap();
    let half = 0.02;
    let d = Domain::new(DVec3::splat(-half), DVec3::splat(half), periodic).unwrap();
    let mut c = WorldConfig::new(d);
    c.sort_every = sort_every;
    c.skin = Some(0.0004);
    c.gravity = DVec3::ZERO;
    let mut w = World::new(c, table).unwrap();
    let n = if dilute { 400 } else { 1500 };
    let radii = SizeDistribution::Uniform {
        min: 0.0005,
        max: 0.0015,
    }
    .sample(n, seed)
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut placed: Vec<(DVec3, f64)> = Vec::new();
    for (k, r) in radii.into_iter().enumerate() {
        let x = loop {
            let x = DVec3::new(
                rng.gen_range(-half..half),
                rng.gen_range(-half..half),
                rng.gen_range(-half..half),
            );
            let clear = placed
                .iter()
                .all(|&(y, ry)| d.minimum_image(x - y).length() > r + ry + 1e-4);
            let inside = (0..3).all(|a| periodic[a] || (x[a].abs() < half - r));
            if !dilute || (clear && inside) {
                break x;
            }
        };
        placed.push((x, r));
        w.add_particle(x, r, k % 2).unwrap();
    }
    w
}

fn brute_force(w: &mut World) -> Vec<(u32, u32)> {
    let d = w.config().domain;
    let gaps = [
        [w.neighbour_gap(0, 0), w.neighbour_gap(0, 1)],
        [w.neighbour_gap(1, 0), w.neighbour_gap(1, 1)],
    ];
    let p = w.particles();
    let mut v = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let s = d.minimum_image(p.pos[j] - p.pos[i]).length() - p.radius[i] - p.radius[j];
            if s < gaps[p.material[i] as usize][p.material[j] as usize] {
                let (a, b) = (p.id[i], p.id[j]);
                v.push((a.min(b), a.max(b)));
            }
        }
    }
    v.sort_unstable();
    v
}

#[test]
fn verlet_list_equals_brute_force_with_and_without_periodic_axes() {
    for (k, periodic) in [
        [false; 3],
        [true, true, false],
        [true; 3],
        [false, true, false],
    ]
    .into_iter()
    .enumerate()
    {
        let mut w = polydisperse(periodic, 100 + k as u64, 20, false);
        w.build_neighbours().unwrap();
        let listed = w.listed_pairs();
        let truth = brute_force(&mut w);
        eprintln!(
            "periodic {periodic:?}: {} pairs listed, brute force {}",
            listed.len(),
            truth.len()
        );
        assert!(truth.len() > 1000);
        assert_eq!(listed, truth, "periodic {periodic:?}");
    }
}

#[test]
fn list_still_equals_brute_force_after_motion_and_sorting() {
    let mut w = polydisperse([true, true, true], 7, 1, true);
    // A dilute gas drifting across the periodic seams, sorted at every rebuild.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let p = w.particles_mut();
    for v in p.vel.iter_mut() {
        *v = DVec3::new(0.3, -0.2, 0.1)
            + 0.05
                * DVec3::new(
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                );
    }
    w.build_neighbours().unwrap();
    let cfg_dt = w.time_step(0.1).unwrap().dt;
    let mut rebuilds = w.rebuilds();
    let mut checked = 0;
    let first_ids: Vec<u32> = w.particles().id.clone();
    for _ in 0..20_000 {
        w.step(cfg_dt).unwrap();
        if w.rebuilds() != rebuilds {
            rebuilds = w.rebuilds();
            assert_eq!(w.listed_pairs(), brute_force(&mut w));
            checked += 1;
            if checked == 5 {
                break;
            }
        }
    }
    assert_eq!(checked, 5, "too few rebuilds");
    assert_ne!(
        w.particles().id,
        first_ids,
        "sorting never reordered the particles"
    );
}

/// ISSUE 13: the cells cover only the occupied part of a tall domain (re-fitted at every
/// rebuild). A pack at the bottom of a 1 m-tall domain and a cloud 0.3 m above it flying
/// apart: the list equals brute force at every 25th rebuild as the occupied box grows.
#[test]
fn list_equals_brute_force_when_the_particles_occupy_a_small_part_of_a_tall_domain() {
    let table = MaterialTable::new(&[SOIL], &[((0, 0), hertz(0.5, 0.5, 0.1))]).unwrap();
    let d = Domain::new(
        DVec3::new(-0.02, -0.02, -0.02),
        DVec3::new(0.02, 0.02, 1.0),
        [true, true, false],
    )
    .unwrap();
    let mut c = WorldConfig::new(d);
    c.skin = Some(0.0004);
    c.sort_every = 3;
    c.gravity = DVec3::ZERO;
    let mut w = World::new(c, table).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut placed: Vec<DVec3> = Vec::new();
    let r = 0.001;
    while placed.len() < 600 {
        let high = placed.len() >= 500;
        let z = if high {
            rng.gen_range(0.3..0.32)
        } else {
            rng.gen_range(-0.019..0.019)
        };
        let x = DVec3::new(rng.gen_range(-0.02..0.02), rng.gen_range(-0.019..0.019), z);
        if placed
            .iter()
            .all(|&y| d.minimum_image(x - y).length() > 2.0 * r + 1e-4)
        {
            placed.push(x);
            w.add_particle(x, r, 0).unwrap();
        }
    }
    // the cloud flies apart, up and down (the occupied box grows), the pack stays
    let p = w.particles_mut();
    for k in 0..p.len() {
        if p.pos[k].z > 0.1 {
            p.vel[k] = DVec3::new(rng.gen_range(-1.0..1.0), 0.0, rng.gen_range(-0.5..0.5));
        }
    }
    w.build_neighbours().unwrap();
    assert_eq!(w.listed_pairs(), brute_force_pairs(&mut w));
    let dt = w.time_step(0.1).unwrap().dt;
    let mut rebuilds = w.rebuilds();
    let mut checked = 0;
    for _ in 0..200_000 {
        w.step(dt).unwrap();
        if w.rebuilds() != rebuilds {
            rebuilds = w.rebuilds();
            checked += 1;
            if checked % 25 == 0 {
                let (listed, truth) = (w.listed_pairs(), brute_force_pairs(&mut w));
                assert!(!truth.is_empty());
                assert_eq!(listed, truth, "after {checked} rebuilds");
            }
            if checked == 200 {
                break;
            }
        }
    }
    assert_eq!(checked, 200, "too few rebuilds");
}

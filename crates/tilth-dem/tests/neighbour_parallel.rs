//! The parallel neighbour rebuild gives the serial lists and states bit for bit, and the list
//! is exactly the brute-force set of pairs (SPEC §3 "neighbour search", §9).

mod common;
use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_dem::{
    DVec3, Domain, Interaction, JkrVariant, MaterialTable, NormalModel, Plane, Wall, World,
    WorldConfig,
};

const R: f64 = 0.002;

/// 5,200 jittered polydisperse spheres (R 0.85–1 × 2 mm) on a 20 × 20 × 13 lattice of spacing
/// 2.05 R (dense: most neighbours within the list gap), periodic along x, a floor and two side
/// walls along y; JKR soil with random velocities up to 0.4 m/s, so the list is rebuilt
/// often, and a spatial sort every 3 rebuilds.
fn dense_pack(threads: usize) -> World {
    let jkr = Interaction {
        normal: NormalModel::Jkr {
            surface_energy: 75.0,
            variant: JkrVariant::Hysteretic,
        },
        ..hertz(0.45, 0.5, 0.2)
    };
    let table = MaterialTable::new(
        &[SOIL, STIFF],
        &[
            ((0, 0), jkr),
            ((0, 1), hertz(0.5, 0.5, 0.1)),
            ((1, 1), hertz(0.5, 0.5, 0.1)),
        ],
    )
    .unwrap();
    let a = 2.05 * R;
    let [nx, ny, nz] = [20usize, 20, 13];
    let hi = DVec3::new(nx as f64 * a, ny as f64 * a, 2.0 * nz as f64 * a);
    let mut c = WorldConfig::new(Domain::new(DVec3::ZERO, hi, [true, false, false]).unwrap());
    c.threads = threads;
    c.sort_every = 3;
    c.skin = Some(0.1 * R);
    let mut w = World::new(c, table).unwrap();
    w.add_wall(Wall::plane(
        "floor",
        Plane::new(DVec3::ZERO, DVec3::Z).unwrap(),
        1,
    ))
    .unwrap();
    w.add_wall(Wall::plane(
        "y0",
        Plane::new(DVec3::ZERO, DVec3::Y).unwrap(),
        1,
    ))
    .unwrap();
    w.add_wall(Wall::plane("y1", Plane::new(hi, -DVec3::Y).unwrap(), 1))
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * a;
                let jit = 0.02 * R * DVec3::new(rng.gen(), rng.gen(), rng.gen());
                let r = R * rng.gen_range(0.85..1.0);
                w.add_particle(x + jit, r, 0).unwrap();
            }
        }
    }
    let p = w.particles_mut();
    for v in p.vel.iter_mut() {
        *v = 0.4 * DVec3::new(rng.gen(), rng.gen(), rng.gen()) - DVec3::splat(0.2);
    }
    w
}

/// Everything a rebuild produces or feeds, for exact comparison.
fn snapshot(w: &World) -> (Vec<(usize, usize, u8)>, usize, String) {
    let l = w.neighbour_list();
    // The checkpoint holds the particles bit for bit (JSON round-trips f64) and every contact
    // history of the particle and wall lists.
    let mut c = w.checkpoint();
    c.config.threads = 1;
    let state = serde_json::to_string(&c).unwrap();
    (l.pairs().collect(), l.pair_count(), state)
}

#[test]
fn rebuilds_with_one_two_and_three_threads_are_identical_and_exact() {
    let mut worlds: Vec<World> = [1, 2, 3].into_iter().map(dense_pack).collect();
    let dt = worlds[0].time_step(0.05).unwrap().dt;
    for w in &mut worlds {
        w.build_neighbours().unwrap();
    }
    let start = worlds[0].rebuilds();
    for round in 0..4 {
        for w in &mut worlds {
            for s in 0..15 {
                if s % 2 == 0 {
                    w.request_rebuild(); // and a spatial sort every third rebuild
                }
                w.step(dt).unwrap();
            }
        }
        let reference = snapshot(&worlds[0]);
        for (t, w) in worlds.iter().enumerate().skip(1) {
            assert_eq!(w.rebuilds(), worlds[0].rebuilds());
            let s = snapshot(w);
            assert_eq!(
                s.1,
                reference.1,
                "pair count, {} threads, round {round}",
                t + 1
            );
            assert!(
                s.0 == reference.0,
                "pairs, {} threads, round {round}",
                t + 1
            );
            assert!(
                s.2 == reference.2,
                "state, {} threads, round {round}",
                t + 1
            );
        }
    }
    let w = &mut worlds[2];
    assert!(
        w.rebuilds() - start >= 30,
        "{} rebuilds",
        w.rebuilds() - start
    );
    let n = w.particles().len();
    let listed = w.listed_pairs();
    assert!(
        listed.len() > 2 * n,
        "dense: {} pairs for {n} particles",
        listed.len()
    );
    let seams = w
        .neighbour_list()
        .pairs()
        .filter(|&(_, _, c)| c != 13)
        .count();
    assert!(seams > 100, "{seams} pairs across the periodic seam");
    let walls = w
        .contacts()
        .iter()
        .filter(|c| matches!(c.other, tilth_dem::Other::Wall(_)))
        .count();
    assert!(walls > 20, "{walls} wall contacts");
    assert_eq!(listed, brute_force_pairs(w));
}

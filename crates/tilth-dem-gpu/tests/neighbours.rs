//! The neighbour build on the device (issue 15, milestone 2) against the host's: a busy bed
//! (two periodic axes in a domain whose corner is not the origin, so that the wrap's rounding
//! matters; particles crossing them; a floor and a finite plate; EDEM and hysteretic JKR, Hertz
//! with cohesion, CDT rolling; frequent rebuilds) stepped twice on the device, once with the
//! lists built there and once with every list built by the host mirror. At every check the two
//! have the same lists (pairs, images, histories, wall candidates, positions at the build) and
//! the same state bit for bit, and both equal the 1-thread CPU engine. The device's cell grid
//! is the CPU's (`World::device_grid` against `CellGrid`), and a particle that leaves the domain
//! is the CPU's diagnosis. On a machine without an adapter the device tests say why and skip,
//! except under `CI=true`, where they fail (`tilth_dem_gpu::context_or_skip`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_dem::{
    CohesionArea, DVec3, Domain, Engine, Interaction, JkrVariant, LinearCohesion, Material,
    MaterialTable, NormalModel, Plane, RollingModel, Wall, World, WorldConfig,
};
use tilth_dem_gpu::{context_or_skip, GpuContext, GpuWorld};

const SOIL: Material = Material {
    density: 1850.0,
    poisson: 0.38,
    shear_modulus: 1.0e7,
};
const STEEL: Material = Material {
    density: 7850.0,
    poisson: 0.3,
    shear_modulus: 7.0e10,
};

fn interaction(normal: NormalModel, cohesion: Option<LinearCohesion>) -> Interaction {
    Interaction {
        restitution: 0.35,
        static_friction: 0.45,
        rolling_friction: 0.2,
        normal,
        cohesion,
        rolling: RollingModel::Cdt,
    }
}

/// Lower corner of the domain: not the origin, so that `lo + (x − lo)` rounds.
const LO: DVec3 = DVec3::new(-0.0123, 0.0047, -0.001);

/// `n` (7 × 5 × 5 for [`bed`]) soil spheres (R = 2 mm × 0.9 … 1, two soils) on a jittered lattice of spacing
/// 1.97 R̄ whose first column sits 0.02 R from the periodic x boundary and moves out through it
/// (−0.4 m/s), the others with random velocities up to 0.15 m/s and spins up to 30 rad/s;
/// periodic in x and y, a floor and a finite steel plate; a 50 µm skin, sorted every 4 builds.
fn bed() -> (World, f64) {
    bed_of([7, 5, 5])
}

fn bed_of(n: [usize; 3]) -> (World, f64) {
    let jkr = |variant| NormalModel::Jkr {
        surface_energy: 61.55,
        variant,
    };
    let cohesion = Some(LinearCohesion {
        energy_density: 5.0e5,
        area: CohesionArea::V2,
    });
    let table = MaterialTable::new(
        &[SOIL, SOIL, STEEL],
        &[
            ((0, 0), interaction(jkr(JkrVariant::Edem), None)),
            ((1, 1), interaction(jkr(JkrVariant::Edem), None)),
            ((0, 1), interaction(jkr(JkrVariant::Hysteretic), None)),
            ((0, 2), interaction(NormalModel::Hertz, cohesion)),
            ((1, 2), interaction(NormalModel::Hertz, cohesion)),
            ((2, 2), interaction(NormalModel::Hertz, None)),
        ],
    )
    .unwrap();
    let r = 0.002;
    let a = 1.97 * r;
    let len = DVec3::new(n[0] as f64 * a, n[1] as f64 * a, 0.05);
    let d = Domain::new(LO, LO + len, [true, true, false]).unwrap();
    let mut c = WorldConfig::new(d);
    c.skin = Some(50e-6);
    c.sort_every = 4;
    let mut w = World::new(c, table).unwrap();
    for wall in Wall::bin(LO, LO + len, 2, false).unwrap() {
        if wall.name == "floor" {
            w.add_wall(wall).unwrap();
        }
    }
    let plate = Plane::rectangle(
        LO + DVec3::new(0.4 * len.x, 0.5 * len.y, 0.0001),
        DVec3::Z,
        DVec3::X,
        0.2 * len.x,
        0.3 * len.y,
    )
    .unwrap();
    w.add_wall(Wall::plane("plate", plate, 2)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut k = 0;
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                let p =
                    LO + DVec3::new(
                        (x as f64 + 0.01) * a,
                        (y as f64 + 0.5) * a,
                        (z as f64 + 0.5) * a,
                    ) + 0.02 * r * DVec3::new(rng.gen(), rng.gen(), rng.gen());
                w.add_particle(p, r * rng.gen_range(0.9..1.0), k % 2)
                    .unwrap();
                k += 1;
            }
        }
    }
    let p = w.particles_mut();
    for i in 0..p.len() {
        let u = |rng: &mut ChaCha8Rng| DVec3::new(rng.gen(), rng.gen(), rng.gen()) - 0.5;
        p.vel[i] = 0.3 * u(&mut rng);
        p.omega[i] = 60.0 * u(&mut rng);
        if (p.pos[i].x - LO.x) < 0.1 * a {
            p.vel[i].x = -0.4;
        }
    }
    let dt = w.time_step(0.05).unwrap().dt;
    (w, dt)
}

/// Per particle, by id: position, velocity, ω, force, torque, as bits.
fn bits(w: &World) -> Vec<(u32, [u64; 15])> {
    let p = w.particles();
    let mut v: Vec<(u32, [u64; 15])> = (0..p.len())
        .map(|i| {
            let mut b = [0u64; 15];
            for (q, x) in [p.pos[i], p.vel[i], p.omega[i], p.force[i], p.torque[i]]
                .iter()
                .enumerate()
            {
                for (a, c) in x.to_array().iter().enumerate() {
                    b[3 * q + a] = c.to_bits();
                }
            }
            (p.id[i], b)
        })
        .collect();
    v.sort_by_key(|e| e.0);
    v
}

/// The lists of two mirrors are the same, entry for entry (`what` names the check).
fn same_lists(a: &World, b: &World, what: &str) {
    let (va, vb) = (a.device_view(), b.device_view());
    assert_eq!(va.pair_offsets, vb.pair_offsets, "{what}: row offsets");
    assert_eq!(va.pair_js, vb.pair_js, "{what}: partners");
    assert_eq!(va.pair_image, vb.pair_image, "{what}: image codes");
    assert_eq!(va.pair_history, vb.pair_history, "{what}: pair histories");
    assert_eq!(va.wall_particle, vb.wall_particle, "{what}: wall particles");
    assert_eq!(va.wall_index, vb.wall_index, "{what}: walls");
    assert_eq!(va.wall_history, vb.wall_history, "{what}: wall histories");
    assert_eq!(va.at_build, vb.at_build, "{what}: positions at the build");
}

#[test]
fn device_built_lists_are_the_host_built_lists() {
    let Some(ctx) = context_or_skip("device_built_lists_are_the_host_built_lists") else {
        return;
    };
    let (w, dt) = bed();
    let mut cpu = bed().0;
    let mut dev = GpuWorld::new(ctx, w).unwrap();
    let mut host = GpuWorld::new(GpuContext::new().unwrap(), bed().0).unwrap();
    host.set_device_lists(false);
    let (chunk, chunks) = (10, 24);
    let mut carried = (0usize, 0usize, 0usize);
    for k in 0..chunks {
        dev.run(dt, chunk).unwrap();
        host.run(dt, chunk).unwrap();
        Engine::run(&mut cpu, dt, chunk).unwrap();
        let (d, h) = (dev.world().unwrap(), host.world().unwrap());
        let what = format!("after {} steps", (k + 1) * chunk);
        same_lists(d, h, &what);
        assert_eq!(bits(d), bits(h), "{what}: state");
        // the mirror of the host-built run is the CPU engine's world, bit for bit
        same_lists(h, &cpu, &what);
        assert_eq!(bits(h), bits(&cpu), "{what}: state against the CPU engine");
        let v = d.device_view();
        let shear = v.pair_history.iter().filter(|h| h.shear != [0.0; 3]);
        carried.0 = carried.0.max(shear.count());
        carried.1 = carried
            .1
            .max(v.pair_history.iter().filter(|h| h.bonded).count());
        let wall_shear = v.wall_history.iter().filter(|h| h.shear != [0.0; 3]);
        carried.2 = carried.2.max(wall_shear.count());
    }
    let (d, h) = (dev.list_builds(), host.list_builds());
    let g = dev.world().unwrap();
    // the first column (ids 0, 7, 14, …; 25 particles) started at lo.x moving out through it
    let p = g.particles();
    let mid = 0.5 * (g.config().domain.hi.x - LO.x);
    let wrapped = (0..p.len())
        .filter(|&i| p.id[i].is_multiple_of(7) && p.pos[i].x - LO.x > mid)
        .count();
    eprintln!(
        "{} steps: device builds {}, host builds {} (host-only run: {} / {}), {} rebuilds; \
         at most {} pairs with shear history, {} bonded, {} wall candidates with shear; \
         {} of the first column's 25 wrapped to the top of x; {} pairs listed",
        chunk * chunks,
        d.device,
        d.host,
        h.device,
        h.host,
        g.rebuilds(),
        carried.0,
        carried.1,
        carried.2,
        wrapped,
        g.device_view().pair_js.len()
    );
    assert!(d.device >= 8, "{d:?}: too few device builds");
    assert!(d.host >= 3, "{d:?}: the sorted builds are the host's");
    assert_eq!(h.device, 0);
    assert_eq!(d.device + d.host, h.host);
    assert_eq!(g.rebuilds(), cpu.rebuilds());
    assert!(
        carried.0 >= 50 && carried.1 >= 10 && carried.2 >= 5,
        "{carried:?}"
    );
    // the first column crossed the periodic boundary at lo and was wrapped to the top
    assert!(wrapped >= 20, "{wrapped} particles wrapped");
}

/// 4 × 4 × 4 Hertz soil spheres 0.1 mm apart (none listed), no walls, no gravity, moving
/// towards their centre at 75 /s × their distance from it: the list grows from nothing to
/// every neighbour (its buffers outgrow what the first upload made), the first contacts form.
fn converging() -> (World, f64) {
    let table = MaterialTable::single(SOIL, interaction(NormalModel::Hertz, None)).unwrap();
    let d = Domain::new(DVec3::splat(-0.02), DVec3::splat(0.02), [false; 3]).unwrap();
    let mut c = WorldConfig::new(d);
    c.gravity = DVec3::ZERO;
    c.skin = Some(40e-6);
    c.sort_every = 5;
    let mut w = World::new(c, table).unwrap();
    let (r, a) = (0.002, 0.0041);
    for z in 0..4 {
        for y in 0..4 {
            for x in 0..4 {
                let p = (DVec3::new(x as f64, y as f64, z as f64) - 1.5) * a;
                w.add_particle(p, r, 0).unwrap();
            }
        }
    }
    let p = w.particles_mut();
    for i in 0..p.len() {
        p.vel[i] = -75.0 * p.pos[i];
    }
    let dt = w.time_step(0.05).unwrap().dt;
    (w, dt)
}

#[test]
fn lists_that_grow_from_nothing_are_the_host_built_lists() {
    let Some(ctx) = context_or_skip("lists_that_grow_from_nothing_are_the_host_built_lists") else {
        return;
    };
    let (w, dt) = converging();
    assert_eq!(w.neighbour_list().pair_count(), 0);
    let mut dev = GpuWorld::new(ctx, w).unwrap();
    let mut host = GpuWorld::new(GpuContext::new().unwrap(), converging().0).unwrap();
    host.set_device_lists(false);
    for k in 0..8 {
        dev.run(dt, 20).unwrap();
        host.run(dt, 20).unwrap();
        let (d, h) = (dev.world().unwrap(), host.world().unwrap());
        let what = format!("after {} steps", (k + 1) * 20);
        same_lists(d, h, &what);
        assert_eq!(bits(d), bits(h), "{what}: state");
    }
    let builds = dev.list_builds();
    let g = dev.world().unwrap();
    let (pairs, contacts) = (g.neighbour_list().pair_count(), g.contacts().len());
    eprintln!("converging: {builds:?}, {pairs} pairs listed, {contacts} contacts");
    assert!(builds.device >= 3, "{builds:?}");
    // 144 face neighbours of the 4 × 4 × 4 lattice, listed from none
    assert!(pairs >= 144, "{pairs} pairs");
    assert!(contacts >= 20, "{contacts} contacts");
}

/// 2048 particles (16 × 16 × 8): the scans of the rows and of the cells span several blocks of
/// 1024 entries, and the box reduction several workgroups.
#[test]
fn a_bed_of_2048_builds_its_lists_across_scan_blocks() {
    let Some(ctx) = context_or_skip("a_bed_of_2048_builds_its_lists_across_scan_blocks") else {
        return;
    };
    let (w, dt) = bed_of([16, 16, 8]);
    let mut dev = GpuWorld::new(ctx, w).unwrap();
    let mut host = GpuWorld::new(GpuContext::new().unwrap(), bed_of([16, 16, 8]).0).unwrap();
    host.set_device_lists(false);
    for k in 0..3 {
        dev.run(dt, 15).unwrap();
        host.run(dt, 15).unwrap();
        let (d, h) = (dev.world().unwrap(), host.world().unwrap());
        let what = format!("after {} steps", (k + 1) * 15);
        same_lists(d, h, &what);
        assert_eq!(bits(d), bits(h), "{what}: state");
    }
    let builds = dev.list_builds();
    let g = dev.world().unwrap();
    eprintln!(
        "2048 particles: {builds:?}, {} pairs listed",
        g.neighbour_list().pair_count()
    );
    assert!(builds.device >= 2, "{builds:?}");
    assert!(g.particles().len() > 1024);
}

#[test]
fn device_lists_are_the_same_bits_for_any_workgroup() {
    let Some(ctx) = context_or_skip("device_lists_are_the_same_bits_for_any_workgroup") else {
        return;
    };
    let (w, dt) = bed();
    let mut first = GpuWorld::with_workgroup(ctx, w, 64).unwrap();
    first.run(dt, 120).unwrap();
    assert!(first.list_builds().device >= 4, "{:?}", first.list_builds());
    let reference = first.into_world().unwrap();
    for wg in [1, 7, 256] {
        let ctx = GpuContext::new().unwrap();
        let mut other = GpuWorld::with_workgroup(ctx, bed().0, wg).unwrap();
        other.run(dt, 120).unwrap();
        let o = other.world().unwrap();
        same_lists(o, &reference, &format!("workgroup {wg}"));
        assert_eq!(bits(o), bits(&reference), "workgroup {wg}");
    }
}

/// The grid of `World::device_grid` bins every particle where the CPU's `CellGrid` does: in
/// the bed after some steps, and in a sparse box whose cells the CPU widens.
#[test]
fn the_device_grid_is_the_cpus() {
    let (mut w, dt) = bed();
    w.run(dt, 30).unwrap();
    w.build_neighbours().unwrap();
    w.device_grid_agrees().unwrap();
    let table = MaterialTable::single(SOIL, interaction(NormalModel::Hertz, None)).unwrap();
    let d = Domain::new(
        DVec3::new(-1.0, -0.5, 0.0),
        DVec3::new(1.0, 0.5, 2.0),
        [false, true, false],
    )
    .unwrap();
    let mut sparse = World::new(WorldConfig::new(d), table).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..40 {
        let x = DVec3::new(
            rng.gen_range(-0.9..0.9),
            rng.gen_range(-0.5..0.5),
            rng.gen_range(0.1..0.3),
        );
        sparse.add_particle(x, 0.003, 0).unwrap();
    }
    sparse.build_neighbours().unwrap();
    sparse.device_grid_agrees().unwrap();
}

#[test]
fn a_particle_that_leaves_the_domain_is_the_cpus_diagnosis() {
    let Some(ctx) = context_or_skip("a_particle_that_leaves_the_domain_is_the_cpus_diagnosis")
    else {
        return;
    };
    let make = || {
        let (mut w, dt) = bed();
        // shot up through the open top of the box
        let p = w.particles_mut();
        let last = p.len() - 1;
        p.vel[last] = DVec3::new(0.0, 0.0, 40.0);
        (w, dt)
    };
    let (w, dt) = make();
    let mut gpu = GpuWorld::new(ctx, w).unwrap();
    let e = gpu.run(dt, 400).unwrap_err().to_string();
    let (mut cpu, _) = make();
    let c = Engine::run(&mut cpu, dt, 400).unwrap_err().to_string();
    assert!(e.contains("left the domain"), "{e}");
    assert_eq!(e, c);
}

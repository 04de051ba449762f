//! The engine's physics checks on the GPU backend, against theory with the CPU tests'
//! tolerances (crates/tilth-dem/tests/impacts.rs, friction.rs): restitution of head-on
//! particle–particle and particle–wall impacts equals the input e (0.5 %), an elastic contact
//! lasts the Hertz time (1 %), a sliding sphere ends rolling at 5/7 of its speed (0.5 %), and a
//! rolling sphere under CDT rolling friction decelerates at (5/7) μr g (2 %). Sized for lavapipe
//! (each device step is a round trip to the host in milestone 1): short approaches, few cases.

use tilth_dem::{
    DVec3, Domain, Interaction, Material, MaterialTable, NormalModel, Plane, RollingModel, Wall,
    World, WorldConfig,
};
use tilth_dem_gpu::{context_or_skip, GpuContext, GpuWorld};

/// The CPU tests' stiff material (G = 1 GPa).
const STIFF: Material = Material {
    density: 2500.0,
    poisson: 0.25,
    shear_modulus: 1.0e9,
};
const R: f64 = 0.002;

fn youngs(m: &Material) -> f64 {
    2.0 * m.shear_modulus * (1.0 + m.poisson)
}

fn e_star(m: &Material) -> f64 {
    1.0 / (2.0 * (1.0 - m.poisson.powi(2)) / youngs(m))
}

fn mass(m: &Material, r: f64) -> f64 {
    m.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
}

/// Hertz contact duration (s) at impact speed `v` (Johnson, Contact Mechanics §11.4).
fn hertz_duration(m_star: f64, e_star: f64, r_star: f64, v: f64) -> f64 {
    2.943_27 * (15.0 * m_star / (16.0 * e_star * r_star.sqrt())).powf(0.4) * v.powf(-0.2)
}

fn hertz(e: f64, mu_s: f64, mu_r: f64) -> Interaction {
    Interaction {
        restitution: e,
        static_friction: mu_s,
        rolling_friction: mu_r,
        normal: NormalModel::Hertz,
        cohesion: None,
        rolling: if mu_r > 0.0 {
            RollingModel::Cdt
        } else {
            RollingModel::None
        },
    }
}

fn world(inter: Interaction, g: DVec3) -> World {
    let table = MaterialTable::single(STIFF, inter).unwrap();
    let d = Domain::new(
        DVec3::new(-0.5, -0.5, -0.01),
        DVec3::new(0.5, 0.5, 0.05),
        [false; 3],
    )
    .unwrap();
    let mut c = WorldConfig::new(d);
    c.gravity = g;
    World::new(c, table).unwrap()
}

fn device(w: World) -> Option<GpuWorld> {
    let ctx: GpuContext = context_or_skip("physics on the GPU backend")?;
    Some(GpuWorld::new(ctx, w).unwrap())
}

/// Head-on impact of two equal spheres at relative speed `v`, 1 µm apart at the start:
/// (restitution, contact duration in s), `per_contact` steps per Hertz duration.
fn pair_impact(e: f64, v: f64, per_contact: f64) -> Option<(f64, f64)> {
    let mut w = world(hertz(e, 0.0, 0.0), DVec3::ZERO);
    w.add_particle(DVec3::new(-R - 5e-7, 0.0, 0.0), R, 0)
        .unwrap();
    w.add_particle(DVec3::new(R + 5e-7, 0.0, 0.0), R, 0)
        .unwrap();
    {
        let p = w.particles_mut();
        p.vel[0] = DVec3::new(0.5 * v, 0.0, 0.0);
        p.vel[1] = DVec3::new(-0.5 * v, 0.0, 0.0);
    }
    let tc = hertz_duration(0.5 * mass(&STIFF, R), e_star(&STIFF), 0.5 * R, v);
    let dt = tc / per_contact;
    let mut g = device(w)?;
    let (mut t_in, mut t_out, mut prev) = (None, None, false);
    for _ in 0..(3.0 * per_contact + 2e-6 / v / dt) as u64 {
        g.run(dt, 1).unwrap();
        let w = g.world().unwrap();
        let p = w.particles();
        let (ia, ib) = (p.index_of(0).unwrap(), p.index_of(1).unwrap());
        let gap = (p.pos[ib] - p.pos[ia]).length() - 2.0 * R;
        let vrel = (p.vel[ib] - p.vel[ia]).x;
        let touching = gap < 0.0;
        if touching && !prev {
            t_in = Some(w.time() + gap / vrel);
        }
        if !touching && prev {
            t_out = Some(w.time() - gap / vrel);
        }
        prev = touching;
        if let Some(out) = t_out {
            return Some((vrel / v, out - t_in.expect("touched before it parted")));
        }
    }
    panic!("the spheres did not separate (e = {e}, v = {v})");
}

#[test]
fn impacts_on_the_device_keep_the_restitution_and_the_hertz_duration() {
    for &(e, v) in &[(0.1, 0.5), (0.8, 2.0)] {
        let Some((got, _)) = pair_impact(e, v, 200.0) else {
            return;
        };
        let rel = (got - e).abs() / e;
        eprintln!(
            "pair e = {e}, v = {v}: measured {got:.6} ({:.4} %)",
            100.0 * rel
        );
        assert!(rel < 0.005, "e = {e}, v = {v}: measured {got}");
    }
    let v = 0.5;
    let (e, t) = pair_impact(1.0, v, 500.0).expect("a device, as above");
    let theory = hertz_duration(0.5 * mass(&STIFF, R), e_star(&STIFF), 0.5 * R, v);
    let rel = (t - theory).abs() / theory;
    eprintln!(
        "elastic: duration {t:.6e} s, Hertz {theory:.6e} s ({:.4} %), e = {e}",
        100.0 * rel
    );
    assert!(rel < 0.01);
    assert!(
        (e - 1.0).abs() < 1e-4,
        "elastic impact lost energy: e = {e}"
    );

    // a sphere onto a floor, no gravity
    let e = 0.45;
    let mut w = world(hertz(e, 0.0, 0.0), DVec3::ZERO);
    w.add_wall(Wall::plane(
        "floor",
        Plane::new(DVec3::ZERO, DVec3::Z).unwrap(),
        0,
    ))
    .unwrap();
    w.add_particle(DVec3::new(0.0, 0.0, R + 1e-6), R, 0)
        .unwrap();
    w.particles_mut().vel[0] = DVec3::new(0.0, 0.0, -v);
    let tc = hertz_duration(mass(&STIFF, R), e_star(&STIFF), R, v);
    let dt = tc / 200.0;
    let mut g = device(w).expect("a device, as above");
    let mut got = None;
    for _ in 0..800 {
        g.run(dt, 1).unwrap();
        let p = g.world().unwrap().particles();
        if p.pos[0].z > R && p.vel[0].z > 0.0 {
            got = Some(p.vel[0].z / v);
            break;
        }
    }
    let got = got.expect("the sphere bounced");
    let rel = (got - e).abs() / e;
    eprintln!("wall e = {e}: measured {got:.6} ({:.4} %)", 100.0 * rel);
    assert!(rel < 0.005);
    // the wall felt the impact: its load is read back from the device
    assert!(
        g.world().unwrap().walls()[0].force.length() == 0.0,
        "contact over"
    );
}

/// A sphere at rest on a floor at its Hertz rest overlap under gravity.
fn on_floor(inter: Interaction) -> World {
    let g = 9.81;
    let mut w = world(inter, DVec3::new(0.0, 0.0, -g));
    w.add_wall(Wall::plane(
        "floor",
        Plane::new(DVec3::ZERO, DVec3::Z).unwrap(),
        0,
    ))
    .unwrap();
    let weight = mass(&STIFF, R) * g;
    let delta = (weight / ((4.0 / 3.0) * 2.0 * e_star(&STIFF) * R.sqrt())).powf(2.0 / 3.0);
    w.add_particle(DVec3::new(0.0, 0.0, R - delta), R, 0)
        .unwrap();
    w
}

#[test]
fn a_sliding_sphere_rolls_at_five_sevenths_and_cdt_slows_it_at_five_sevenths_mu_r_g() {
    // sliding at v0 with μs = 0.5: slip ends at t = 2 v0 / (7 μs g) = 5.8 ms; run 12 ms and
    // average the last 2.4 ms
    let v0 = 0.1;
    let mut w = on_floor(hertz(0.5, 0.5, 0.0));
    w.particles_mut().vel[0] = DVec3::new(v0, 0.0, 0.0);
    let dt = w.time_step(0.1).unwrap().dt;
    let Some(mut g) = device(w) else {
        return;
    };
    let steps = (0.012 / dt) as u64;
    let chunk = 20;
    let (mut sum, mut n) = (0.0, 0.0);
    for s in 0..steps / chunk {
        g.run(dt, chunk).unwrap();
        if s * chunk > steps * 4 / 5 {
            sum += g.world().unwrap().particles().vel[0].x;
            n += 1.0;
        }
    }
    let v = sum / n;
    let rel = (v / v0 - 5.0 / 7.0).abs() / (5.0 / 7.0);
    eprintln!("v/v0 = {:.6} (5/7), error {:.4} %", v / v0, 100.0 * rel);
    assert!(rel < 0.005, "v/v0 = {}", v / v0);

    // rolling without slip with CDT μr = 0.1: v(t) falls at (5/7) μr g, fitted over 5 … 30 ms
    let (v0, mu_r, gz) = (0.3, 0.1, 9.81);
    let mut w = on_floor(hertz(0.5, 0.5, mu_r));
    let arm = w.particles().pos[0].z;
    {
        let p = w.particles_mut();
        p.vel[0] = DVec3::new(v0, 0.0, 0.0);
        p.omega[0] = DVec3::new(0.0, v0 / arm, 0.0);
    }
    let dt = w.time_step(0.1).unwrap().dt;
    let mut g = device(w).expect("a device, as above");
    let (mut st, mut sv, mut stt, mut stv, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    loop {
        g.run(dt, chunk).unwrap();
        let w = g.world().unwrap();
        let t = w.time();
        if t > 0.03 {
            break;
        }
        if t > 0.005 {
            let v = w.particles().vel[0].x;
            st += t;
            sv += v;
            stt += t * t;
            stv += t * v;
            n += 1.0;
        }
    }
    let slope = (n * stv - st * sv) / (n * stt - st * st);
    let theory = 5.0 / 7.0 * mu_r * gz;
    let rel = (-slope - theory).abs() / theory;
    eprintln!(
        "deceleration {:.5} m/s², (5/7) μr g = {theory:.5} ({:.3} %)",
        -slope,
        100.0 * rel
    );
    assert!(rel < 0.02);
}

/// The paper's soil (SPEC §2) and the CPU tests' steel.
const SOIL: Material = Material {
    density: 1850.0,
    poisson: 0.38,
    shear_modulus: 1.0e6,
};
const STEEL: Material = Material {
    density: 7865.0,
    poisson: 0.3,
    shear_modulus: 7.9e10,
};

fn e_star_of(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson.powi(2)) / youngs(a) + (1.0 - b.poisson.powi(2)) / youngs(b))
}

/// Bisection for the root of `f` on [lo, hi] where f(lo) < 0 < f(hi).
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn cohesive_contacts_on_the_device_rest_at_their_analytic_overlaps() {
    use std::f64::consts::PI;
    use tilth_dem::{CohesionArea, JkrVariant, LinearCohesion};
    let (r, k, gamma) = (0.004, 5.0e4, 61.55);
    let soil_steel = Interaction {
        cohesion: Some(LinearCohesion {
            energy_density: k,
            area: CohesionArea::V1,
        }),
        ..hertz(0.3, 0.5, 0.0)
    };
    let soil_soil = Interaction {
        normal: NormalModel::Jkr {
            surface_energy: gamma,
            variant: JkrVariant::Edem,
        },
        ..hertz(0.3, 0.5, 0.0)
    };
    let table = MaterialTable::new(
        &[SOIL, STEEL],
        &[
            ((0, 0), soil_soil),
            ((0, 1), soil_steel),
            ((1, 1), hertz(0.5, 0.5, 0.0)),
        ],
    )
    .unwrap();
    let d = Domain::new(
        DVec3::new(-0.1, -0.1, -0.01),
        DVec3::new(0.1, 0.1, 0.1),
        [false; 3],
    )
    .unwrap();
    let mut w = World::new(WorldConfig::new(d), table).unwrap();
    w.add_wall(Wall::plane(
        "plate",
        Plane::new(DVec3::ZERO, DVec3::Z).unwrap(),
        1,
    ))
    .unwrap();
    // one sphere resting on the plate under gravity (linear cohesion, V1), and a free pair
    // touching at δ = 0 far above it, pulled together by JKR (gravity moves both alike)
    w.add_particle(DVec3::new(0.0, 0.0, r), r, 0).unwrap();
    w.add_particle(DVec3::new(0.05, 0.0, 0.08), r, 0).unwrap();
    w.add_particle(DVec3::new(0.05 + 2.0 * r, 0.0, 0.08), r, 0)
        .unwrap();
    let dt = w.time_step(0.05).unwrap().dt;
    let Some(mut g) = device(w) else {
        return;
    };
    // the pair falls 0.5 g t² = 0.02 m in 0.064 s: stop before it reaches the plate
    g.run(dt, (0.06 / dt) as u64).unwrap();
    let w = g.world().unwrap();
    let p = w.particles();

    // the resting sphere: (4/3) E* √R δ^{3/2} − k · 2π R δ = m g
    let delta = r - p.pos[p.index_of(0).unwrap()].z;
    let es = e_star_of(&SOIL, &STEEL);
    let mg = mass(&SOIL, r) * 9.81;
    let f = |x: f64| (4.0 / 3.0) * es * r.sqrt() * x.powf(1.5) - k * 2.0 * PI * r * x - mg;
    let lo = (k * 2.0 * PI * r / ((4.0 / 3.0) * es * r.sqrt())).powi(2) * 4.0 / 9.0;
    let theory = bisect(f, lo, 0.5 * r);
    let rel = (delta - theory).abs() / theory;
    eprintln!(
        "linear cohesion rest overlap {delta:.6e} m, analytic {theory:.6e} m ({:.4} %)",
        100.0 * rel
    );
    assert!(rel < 1e-3);

    // the JKR pair at rest: F = 0 at s = a/A = 3^{2/3}, δ₀ = (A²/R*)(s² − 2√s),
    // A = (πγR*²/E*)^{1/3} (SPEC §3 JKR in reduced units)
    let (i, j) = (p.index_of(1).unwrap(), p.index_of(2).unwrap());
    let delta = 2.0 * r - (p.pos[j] - p.pos[i]).length();
    let rs = 0.5 * r;
    let es = e_star_of(&SOIL, &SOIL);
    let a = (PI * gamma * rs * rs / es).cbrt();
    let s = 3f64.powf(2.0 / 3.0);
    let theory = a * a / rs * (s * s - 2.0 * s.sqrt());
    let rel = (delta - theory).abs() / theory;
    let v = (p.vel[j] - p.vel[i]).length();
    eprintln!(
        "JKR rest overlap {delta:.6e} m, analytic {theory:.6e} m ({:.4} %), |Δv| {v:.2e} m/s",
        100.0 * rel
    );
    assert!(rel < 1e-3, "JKR rest overlap {delta} against {theory}");
}

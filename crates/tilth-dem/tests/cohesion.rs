//! Cohesive contacts through the full World: linear cohesion against a wall (EDEM "Linear
//! Cohesion", SPEC §3) and JKR between particles (paper Eqs. 1–2; Johnson, Kendall & Roberts 1971).

mod common;
use common::*;
use std::f64::consts::PI;
use tilth_dem::world::Other;
use tilth_dem::{
    CohesionArea, DVec3, Domain, Interaction, JkrVariant, LinearCohesion, Material, MaterialTable,
    NormalModel, Plane, RollingModel, Wall, World, WorldConfig,
};

const STEEL: Material = Material {
    density: 7865.0,
    poisson: 0.3,
    shear_modulus: 7.9e10,
};

#[test]
fn cohesive_sphere_rests_at_the_analytic_overlap_on_a_wall() {
    let (r, k) = (0.004, 5.0e4);
    let soil_steel = Interaction {
        cohesion: Some(LinearCohesion {
            energy_density: k,
            area: CohesionArea::V1,
        }),
        ..hertz(0.3, 0.5, 0.0)
    };
    let table = MaterialTable::new(
        &[SOIL, STEEL],
        &[
            ((0, 0), hertz(0.3, 0.5, 0.0)),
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
    w.add_particle(DVec3::new(0.0, 0.0, r), r, 0).unwrap();
    let dt = w.time_step(0.05).unwrap().dt;
    w.run(dt, (0.2 / dt) as u64).unwrap();
    let delta = r - w.particles().pos[0].z;
    // Equilibrium (4/3) E* √R δ^{3/2} − k · 2π R δ = m g (SPEC §3, V1 against geometry):
    // solve on the stable branch (where the net force grows with δ) by bisection.
    let es = e_star(&SOIL, &STEEL);
    let mg = mass(&SOIL, r) * 9.81;
    let f = |x: f64| (4.0 / 3.0) * es * r.sqrt() * x.powf(1.5) - k * 2.0 * PI * r * x - mg;
    let (mut lo, mut hi) = (
        (k * 2.0 * PI * r / ((4.0 / 3.0) * es * r.sqrt())).powi(2) * 4.0 / 9.0,
        0.5 * r,
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    let theory = 0.5 * (lo + hi);
    let rel = (delta - theory).abs() / theory;
    eprintln!(
        "rest overlap {delta:.6e} m, analytic {theory:.6e} m (Hertz alone {:.3e}), error {:.4} %",
        (mg / ((4.0 / 3.0) * es * r.sqrt())).powf(2.0 / 3.0),
        100.0 * rel
    );
    assert!(rel < 1e-3);
}

/// JKR in reduced units (SPEC §3): with A = (πγR*²/E*)^{1/3}, s = a/A:
/// δ = (A²/R*)(s² − 2√s), F = πγR* ((4/3)s³ − 4 s^{3/2}). Stable (largest) root by bisection.
fn jkr_force_theory(delta: f64, gamma: f64, es: f64, rs: f64) -> f64 {
    let a_scale = (PI * gamma * rs * rs / es).cbrt();
    let target = delta / (a_scale * a_scale / rs);
    // s² − 2√s is increasing for s > 0.25^{1/3}·… (minimum at s³ = 0.25); bisect right of it.
    let (mut lo, mut hi) = (0.25f64.cbrt(), 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid * mid - 2.0 * mid.sqrt() > target {
            hi = mid
        } else {
            lo = mid
        }
    }
    let s = 0.5 * (lo + hi);
    PI * gamma * rs * ((4.0 / 3.0) * s.powi(3) - 4.0 * s.powf(1.5))
}

/// δc (m) from the spec: a_c = [(9πγR*²/(2E*))(3/4 − 1/√2)]^{1/3}, δc = −(a_c²/R* − √(4πγa_c/E*)).
fn jkr_delta_c(gamma: f64, es: f64, rs: f64) -> f64 {
    let ac = ((9.0 * PI * gamma * rs * rs / (2.0 * es)) * (0.75 - 1.0 / 2f64.sqrt())).cbrt();
    -(ac * ac / rs - (4.0 * PI * gamma * ac / es).sqrt())
}

/// Two very heavy JKR spheres (e = 1, so no damping force) driven at constant relative speed:
/// approach from a gap, push in to `depth`, reverse and pull apart. Returns (δ, F) samples
/// (F = 0 when the pair does not interact), approach first then retreat, and the index of the turn.
fn jkr_cycle(variant: JkrVariant, gamma: f64, depth: f64) -> (Vec<(f64, f64)>, usize) {
    let r = 0.004;
    let heavy = Material {
        density: 1.0e12,
        ..SOIL
    };
    let inter = Interaction {
        restitution: 1.0,
        static_friction: 0.0,
        rolling_friction: 0.0,
        normal: NormalModel::Jkr {
            surface_energy: gamma,
            variant,
        },
        cohesion: None,
        rolling: RollingModel::None,
    };
    let mut w = world(heavy, inter, 0.05, [false; 3]);
    let dc = jkr_delta_c(gamma, e_star(&heavy, &heavy), 0.5 * r);
    let gap = 0.5 * dc;
    w.add_particle(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r, 0)
        .unwrap();
    w.add_particle(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r, 0)
        .unwrap();
    let v = 1e-4;
    w.particles_mut().vel[0].x = v;
    w.particles_mut().vel[1].x = -v;
    let dt = 1e-4;
    let mut samples = Vec::new();
    let mut turn = 0;
    let mut approaching = true;
    loop {
        w.step(dt).unwrap();
        let p = w.particles();
        let delta = 2.0 * r - (p.pos[1] - p.pos[0]).length();
        let f = w
            .contacts()
            .iter()
            .find(|c| matches!(c.other, Other::Particle { .. }))
            .map_or(0.0, |c| c.normal_force);
        samples.push((delta, f));
        if approaching && delta >= depth {
            approaching = false;
            turn = samples.len();
            let p = w.particles_mut();
            p.vel[0].x = -v;
            p.vel[1].x = v;
        }
        if !approaching && delta < -1.2 * dc {
            break;
        }
    }
    (samples, turn)
}

#[test]
fn hysteretic_jkr_pair_follows_the_jkr_curve_and_breaks_at_minus_delta_c() {
    let (gamma, r) = (75.0, 0.004);
    let heavy = Material {
        density: 1.0e12,
        ..SOIL
    };
    let (es, rs) = (e_star(&heavy, &heavy), 0.5 * r);
    let dc = jkr_delta_c(gamma, es, rs);
    let (s, turn) = jkr_cycle(JkrVariant::Hysteretic, gamma, 0.5 * dc);
    // Approach: no force until touching (δ ≥ 0), then on the JKR curve.
    let mut worst = 0.0f64;
    for &(d, f) in &s[..turn] {
        if d < 0.0 {
            assert_eq!(f, 0.0, "hysteretic JKR attracted on approach at δ = {d}");
        } else {
            let th = jkr_force_theory(d, gamma, es, rs);
            worst = worst.max((f - th).abs() / (PI * gamma * rs));
        }
    }
    // Retreat: attached down to −δc, force on the curve, then nothing.
    let mut last_attached = f64::INFINITY;
    for &(d, f) in &s[turn..] {
        if d >= -dc {
            assert!(f != 0.0, "bond broke early at δ = {d} (δc = {dc})");
            let th = jkr_force_theory(d, gamma, es, rs);
            worst = worst.max((f - th).abs() / (PI * gamma * rs));
            last_attached = last_attached.min(d);
        } else {
            assert_eq!(f, 0.0, "still attached at δ = {d} below −δc = {}", -dc);
        }
    }
    // Tensile force at δ = 0 on the way out: −(8/3)πγR* (SPEC §3 table of known values).
    let (i0, _) = s[turn..]
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .0.abs().total_cmp(&b.1 .0.abs()))
        .unwrap();
    let (d0, f0) = s[turn + i0];
    eprintln!(
        "δc = {dc:.4e} m; last attached at δ = {last_attached:.4e}; F(δ≈{d0:.1e}) = {f0:.5} N vs −(8/3)πγR* = {:.5} N; worst |F − F_JKR|/(πγR*) = {worst:.2e}",
        -(8.0 / 3.0) * PI * gamma * rs
    );
    assert!(worst < 1e-6);
    assert!(
        (last_attached + dc).abs() < 2.0 * 2e-4 * 1e-4,
        "broke at {last_attached}, −δc = {}",
        -dc
    );
    assert!((f0 + (8.0 / 3.0) * PI * gamma * rs).abs() < 1e-3 * PI * gamma * rs);
}

#[test]
fn edem_jkr_attracts_on_approach_from_minus_delta_c() {
    let (gamma, r) = (75.0, 0.004);
    let heavy = Material {
        density: 1.0e12,
        ..SOIL
    };
    let (es, rs) = (e_star(&heavy, &heavy), 0.5 * r);
    let dc = jkr_delta_c(gamma, es, rs);
    let (s, turn) = jkr_cycle(JkrVariant::Edem, gamma, 0.2 * dc);
    // gap starts at −0.5 δc: already inside the range, so the very first sample attracts.
    let mut worst = 0.0f64;
    for &(d, f) in &s {
        if d >= -dc {
            let th = jkr_force_theory(d, gamma, es, rs);
            worst = worst.max((f - th).abs() / (PI * gamma * rs));
        } else {
            assert_eq!(f, 0.0);
        }
    }
    assert!(
        s[0].1 < 0.0 && s[0].0 < 0.0,
        "no attraction on approach at δ = {}",
        s[0].0
    );
    assert!(turn > 0);
    eprintln!("EDEM JKR: worst |F − F_JKR|/(πγR*) = {worst:.2e} over approach and retreat");
    assert!(worst < 1e-6);
}

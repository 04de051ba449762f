//! Conservation: the law's force acts equal and opposite; its torques are r × F about each
//! centre for the shared contact point, so linear and angular momentum of the pair are conserved.

mod common;

use common::*;
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_contact::{
    CohesionArea, ContactHistory, Interaction, JkrVariant, LinearCohesion, NormalModel, PairLaw,
    RollingModel,
};

fn v3(rng: &mut ChaCha8Rng, s: f64) -> DVec3 {
    DVec3::new(
        rng.gen_range(-s..s),
        rng.gen_range(-s..s),
        rng.gen_range(-s..s),
    )
}

#[test]
fn torques_are_r_cross_f_and_angular_momentum_is_conserved() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let laws = [
        PairLaw::new(&SOIL, &SOIL, &hertz(0.3, 0.7, 0.0)).unwrap(),
        PairLaw::new(
            &SOIL,
            &SOIL,
            &Interaction {
                normal: NormalModel::Jkr {
                    surface_energy: 61.55,
                    variant: JkrVariant::Edem,
                },
                cohesion: Some(LinearCohesion {
                    energy_density: 5e5,
                    area: CohesionArea::V2,
                }),
                rolling: RollingModel::None,
                ..hertz(0.45, 0.505, 0.0)
            },
        )
        .unwrap(),
    ];
    for law in &laws {
        for _ in 0..500 {
            let ra = rng.gen_range(0.002..0.006);
            let rb = rng.gen_range(0.002..0.006);
            let mut a = Sphere::new(&SOIL, ra, v3(&mut rng, 0.01), v3(&mut rng, 1.0));
            let mut b = Sphere::new(&SOIL, rb, DVec3::ZERO, v3(&mut rng, 1.0));
            a.w = v3(&mut rng, 50.0);
            b.w = v3(&mut rng, 50.0);
            let dir = v3(&mut rng, 1.0).normalize();
            let overlap = rng.gen_range(-1e-5..2e-4);
            b.x = a.x - dir * (ra + rb - overlap);
            let c = geometry_pp(&a, &b, 1e-6);
            let mut h = ContactHistory {
                shear: v3(&mut rng, 1e-6).to_array(),
                bonded: true,
            };
            let Some(f) = law.compute(&c, &mut h) else {
                continue;
            };
            // The shared contact point.
            let p = a.x - c.arm_i * c.normal;
            assert!((p - (b.x + c.arm_j * c.normal)).length() < 1e-15);
            let tau_i = (p - a.x).cross(f.force);
            let tau_j = (p - b.x).cross(-f.force);
            let scale = f.force.length() * (ra + rb);
            assert!((f.torque_i - tau_i).length() <= 1e-12 * scale);
            assert!((f.torque_j - tau_j).length() <= 1e-12 * scale);
            // Total angular momentum change rate about the origin: xᵢ×F + τᵢ + xⱼ×(−F) + τⱼ = 0.
            let l_dot = a.x.cross(f.force) + f.torque_i + b.x.cross(-f.force) + f.torque_j;
            assert!(l_dot.length() <= 1e-12 * scale.max(1e-300), "{l_dot}");
        }
    }
}

#[test]
fn frictional_oblique_impact_conserves_momentum() {
    // Two spheres of different size and material colliding off-centre with spin: the integrated
    // linear and angular momentum of the pair are conserved through the whole contact.
    let law = PairLaw::new(&SOIL, &STEEL, &hertz(0.4, 0.6, 0.0)).unwrap();
    let mut a = Sphere::new(
        &SOIL,
        0.004,
        DVec3::new(0.0065, 0.003, 0.0),
        DVec3::new(-0.8, -0.1, 0.2),
    );
    let mut b = Sphere::new(&STEEL, 0.003, DVec3::ZERO, DVec3::new(0.2, 0.1, 0.0));
    a.w = DVec3::new(10.0, -30.0, 5.0);
    b.w = DVec3::new(0.0, 40.0, -20.0);
    let dt = 2e-7;
    let mut p = Pair::new(&law, a, b, dt);
    let mom = |p: &Pair| p.a.m * p.a.v + p.b.m * p.b.v;
    let ang = |p: &Pair| {
        p.a.x.cross(p.a.m * p.a.v)
            + p.a.inertia * p.a.w
            + p.b.x.cross(p.b.m * p.b.v)
            + p.b.inertia * p.b.w
    };
    let (p0, l0) = (mom(&p), ang(&p));
    let mut touched = 0;
    for _ in 0..20_000 {
        p.step(&law, dt);
        touched += p.last.is_some() as usize;
    }
    assert!(touched > 100);
    let (p1, l1) = (mom(&p), ang(&p));
    assert!((p1 - p0).length() < 1e-14, "{p0} → {p1}");
    assert!((l1 - l0).length() < 1e-9 * l0.length(), "{l0} → {l1}");
}

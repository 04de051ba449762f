//! Micro-timing of `PairLaw::compute` (not a test, not a benchmark harness; the engine's
//! `tilth bench` is the real measurement). Run with
//! `cargo run --release -p tilth-contact --example timing`.

use std::hint::black_box;
use std::time::Instant;

use glam::DVec3;
use tilth_contact::{
    CohesionArea, ContactGeometry, ContactHistory, Interaction, JkrVariant, LinearCohesion,
    Material, NormalModel, PairLaw, RollingModel,
};

fn main() {
    let base = Interaction {
        restitution: 0.45,
        static_friction: 0.505,
        rolling_friction: 0.21,
        normal: NormalModel::Hertz,
        cohesion: None,
        rolling: RollingModel::Cdt,
    };
    let cases = [
        ("hertz", base),
        (
            "jkr (edem)",
            Interaction {
                normal: NormalModel::Jkr {
                    surface_energy: 75.0,
                    variant: JkrVariant::Edem,
                },
                ..base
            },
        ),
        (
            "hertz + linear cohesion",
            Interaction {
                cohesion: Some(LinearCohesion {
                    energy_density: 5e5,
                    area: CohesionArea::V1,
                }),
                ..base
            },
        ),
    ];
    let n = 20_000_000u64;
    for (name, inter) in cases {
        let law = PairLaw::new(&Material::SOIL, &Material::SOIL, &inter).unwrap();
        let dc = law.range(0.002);
        let mut h = ContactHistory::default();
        let mut acc = 0.0;
        let t0 = Instant::now();
        for k in 0..n {
            // Overlaps sweep −δc … 1e-4 m, so both attractive and repulsive states are timed.
            let frac = (k % 1000) as f64 / 1000.0;
            let c = ContactGeometry {
                delta: -dc + (dc + 1e-4) * frac,
                normal: DVec3::new(0.6, 0.0, 0.8),
                r_star: 0.002,
                m_star: 2.5e-4,
                rel_vel: DVec3::new(0.01, -0.02, 0.003 * frac),
                arm_i: 0.004,
                arm_j: 0.004,
                omega_i: DVec3::new(1.0, 2.0, 3.0),
                omega_j: DVec3::new(-1.0, 0.5, 0.0),
                inertia_i: 3e-9,
                inertia_j: 3e-9,
                dt: 2.9e-5,
            };
            if let Some(f) = law.compute(black_box(&c), &mut h) {
                acc += f.force.x;
            }
        }
        let dt = t0.elapsed().as_secs_f64();
        black_box(acc);
        println!(
            "{name:>24}: {:6.1} ns per compute ({:.1e} calls/s)",
            dt / n as f64 * 1e9,
            n as f64 / dt
        );
    }
}

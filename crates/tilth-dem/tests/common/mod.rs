//! Shared set-ups of the engine's physics tests.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_dem::{
    DVec3, Domain, Interaction, JkrVariant, Material, MaterialTable, NormalModel, Plane,
    RollingModel, Wall, World, WorldConfig,
};

/// A stiff test material (G = 1 GPa) so that overlaps stay small at 2 m/s.
pub const STIFF: Material = Material {
    density: 2500.0,
    poisson: 0.25,
    shear_modulus: 1.0e9,
};
/// The paper's soil (SPEC §2).
pub const SOIL: Material = Material {
    density: 1850.0,
    poisson: 0.38,
    shear_modulus: 1.0e6,
};

/// Young's modulus E = 2G(1+ν) (Pa).
pub fn youngs(m: &Material) -> f64 {
    2.0 * m.shear_modulus * (1.0 + m.poisson)
}

/// E* of a pair (Pa), SPEC §3. Pass the same material twice for like pairs.
pub fn e_star(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson.powi(2)) / youngs(a) + (1.0 - b.poisson.powi(2)) / youngs(b))
}

/// Sphere mass (kg).
pub fn mass(m: &Material, r: f64) -> f64 {
    m.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
}

pub fn hertz(e: f64, mu_s: f64, mu_r: f64) -> Interaction {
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

/// A world of one material in a closed or open box `[-l, l]³` without gravity.
pub fn world(m: Material, inter: Interaction, half: f64, periodic: [bool; 3]) -> World {
    let table = MaterialTable::single(m, inter).unwrap();
    let d = Domain::new(DVec3::splat(-half), DVec3::splat(half), periodic).unwrap();
    let mut c = WorldConfig::new(d);
    c.gravity = DVec3::ZERO;
    World::new(c, table).unwrap()
}

/// Hertz contact duration of an elastic impact (Johnson 1985, Contact Mechanics, Eq. 11.24):
/// t = 2.9432 (15 m*/(16 E* √R*))^{2/5} v^{-1/5} (s), v the approach speed (m/s).
/// The constant is 2·∫₀¹ dx/√(1 − x^{5/2}) = 2.94327.
pub fn hertz_duration(m_star: f64, e_star: f64, r_star: f64, v: f64) -> f64 {
    2.943_27 * (15.0 * m_star / (16.0 * e_star * r_star.sqrt())).powf(0.4) * v.powf(-0.2)
}

/// A settling pack of soil spheres (R = `r`): `n` = (nx, ny, nz) on a lattice of spacing `a`
/// (m), each coordinate jittered uniformly by ±`jitter` (m, ChaCha8 `seed`), periodic in x and
/// y (box nx·a × ny·a × `height`), a floor at z = 0; JKR (`variant`, γ in J/m²) between
/// particles over Hertz-Mindlin e = 0.45, μs = 0.5, μr = `mu_r`, the same without adhesion
/// against the floor. `config` adjusts the engine settings. Returns the world and 5 % Δt_R.
#[allow(clippy::too_many_arguments)]
pub fn jkr_pack(
    n: [usize; 3],
    r: f64,
    a: f64,
    jitter: f64,
    seed: u64,
    (gamma, variant, mu_r): (f64, JkrVariant, f64),
    height: f64,
    config: impl FnOnce(&mut WorldConfig),
) -> (World, f64) {
    let jkr = Interaction {
        normal: NormalModel::Jkr {
            surface_energy: gamma,
            variant,
        },
        ..hertz(0.45, 0.5, mu_r)
    };
    let table = MaterialTable::new(
        &[SOIL, SOIL],
        &[
            ((0, 0), jkr),
            ((0, 1), hertz(0.45, 0.5, mu_r)),
            ((1, 1), hertz(0.45, 0.5, mu_r)),
        ],
    )
    .unwrap();
    let d = Domain::new(
        DVec3::ZERO,
        DVec3::new(n[0] as f64 * a, n[1] as f64 * a, height),
        [true, true, false],
    )
    .unwrap();
    let mut c = WorldConfig::new(d);
    config(&mut c);
    let mut w = World::new(c, table).unwrap();
    w.add_wall(Wall::plane(
        "floor",
        Plane::new(DVec3::ZERO, DVec3::Z).unwrap(),
        1,
    ))
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let x = DVec3::new(
                    (i as f64 + 0.5) * a,
                    (j as f64 + 0.5) * a,
                    (k as f64 + 0.5) * a,
                );
                let jit = jitter
                    * DVec3::new(
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-1.0..1.0),
                    );
                w.add_particle(x + jit, r, 0).unwrap();
            }
        }
    }
    let dt = w.time_step(0.05).unwrap().dt;
    (w, dt)
}

/// The pairs a neighbour list must hold in a world of one material, by brute force: surface
/// gap (minimum image) below the list gap, as sorted (smaller id, larger id).
pub fn brute_force_pairs(w: &mut tilth_dem::World) -> Vec<(u32, u32)> {
    let gap = w.neighbour_gap(0, 0);
    let d = w.config().domain;
    let p = w.particles();
    let mut v = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let s = d.minimum_image(p.pos[j] - p.pos[i]).length() - p.radius[i] - p.radius[j];
            if s < gap {
                v.push((p.id[i].min(p.id[j]), p.id[i].max(p.id[j])));
            }
        }
    }
    v.sort_unstable();
    v
}

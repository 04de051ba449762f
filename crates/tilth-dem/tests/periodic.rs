//! A pair straddling a periodic seam interacts exactly like the same pair in the interior.

mod common;
use common::*;
use tilth_dem::{DVec3, World};

/// An oblique, spinning, frictional collision of two spheres centred near `centre` (m);
/// returns the relative position, velocities and spins over time.
fn collide(centre: DVec3) -> Vec<[DVec3; 5]> {
    let r = 0.002;
    let mut w: World = world(STIFF, hertz(0.6, 0.4, 0.1), 0.01, [true, true, false]);
    w.add_particle(
        w.config()
            .domain
            .wrap(centre + DVec3::new(-r - 2e-5, -0.3 * r, 0.0)),
        r,
        0,
    )
    .unwrap();
    w.add_particle(
        w.config()
            .domain
            .wrap(centre + DVec3::new(r + 2e-5, 0.3 * r, 0.0)),
        r,
        0,
    )
    .unwrap();
    {
        let p = w.particles_mut();
        p.vel[0] = DVec3::new(0.5, 0.1, 0.05);
        p.vel[1] = DVec3::new(-0.5, 0.0, -0.05);
        p.omega[0] = DVec3::new(0.0, 0.0, 30.0);
    }
    let dt = w.time_step(0.05).unwrap().dt;
    let d = w.config().domain;
    let mut out = Vec::new();
    for _ in 0..3000 {
        w.step(dt).unwrap();
        let p = w.particles();
        let (a, b) = (p.index_of(0).unwrap(), p.index_of(1).unwrap());
        out.push([
            d.minimum_image(p.pos[b] - p.pos[a]),
            p.vel[a],
            p.vel[b],
            p.omega[a],
            p.omega[b],
        ]);
    }
    assert!(w.contacts().is_empty(), "the pair should have separated");
    out
}

#[test]
fn pair_across_the_seam_equals_pair_in_the_interior() {
    // Interior centre at coordinates of the same magnitude as the seam (same absolute round-off).
    let interior = collide(DVec3::new(-0.005, 0.005, 0.0));
    // Straddling the x = ±10 mm seam, and the corner where x and y seams meet.
    for centre in [DVec3::new(0.01, 0.0, 0.0), DVec3::new(0.01, 0.01, 0.0)] {
        let seam = collide(centre);
        let mut worst = 0.0f64;
        for (a, b) in interior.iter().zip(&seam) {
            for k in 0..5 {
                let scale = a[k].length().max(1e-3 * if k == 0 { 0.004 } else { 1.0 });
                worst = worst.max((a[k] - b[k]).length() / scale);
            }
        }
        // Angular velocity change proves the tangential force acted.
        let spin_change = (interior.last().unwrap()[4]).length();
        eprintln!("centre {centre}: worst relative difference {worst:.2e}; ω of the struck sphere after {spin_change:.3} rad/s");
        assert!(spin_change > 1.0);
        // Positions near the seam and in the interior round differently (ulp of 0.01 m vs
        // 0.005 m); over 3000 steps of a frictional, spinning contact that stays below 1e-7.
        assert!(worst < 1e-7, "seam differs by {worst}");
    }
}

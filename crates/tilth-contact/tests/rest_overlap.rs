//! The overlap at rest of a cohesive pair (`PairLaw::rest_overlap`): the zero of the law's own
//! normal force, evaluated through `PairLaw::compute` at rest, against the closed forms.

mod common;

use common::*;
use glam::DVec3;
use std::f64::consts::PI;
use tilth_contact::equivalent::effective_youngs_modulus;
use tilth_contact::{
    CohesionArea, ContactGeometry, ContactHistory, Interaction, JkrVariant, LinearCohesion,
    NormalModel, PairLaw,
};

/// Normal force (N) of `law` through its hot-loop entry point, for a pair at rest at overlap δ
/// with equivalent radius `r_star` (against geometry when `geometry`).
fn force_at_rest(law: &PairLaw, delta: f64, r_star: f64, geometry: bool) -> f64 {
    let c = ContactGeometry {
        delta,
        normal: DVec3::Z,
        r_star,
        m_star: 2.5e-4,
        rel_vel: DVec3::ZERO,
        arm_i: r_star,
        arm_j: r_star,
        omega_i: DVec3::ZERO,
        omega_j: DVec3::ZERO,
        inertia_i: 1e-9,
        inertia_j: if geometry { f64::INFINITY } else { 1e-9 },
        dt: 1e-6,
    };
    law.compute(&c, &mut ContactHistory::default())
        .map_or(0.0, |f| f.normal_force)
}

fn jkr(gamma: f64, cohesion: Option<LinearCohesion>) -> Interaction {
    Interaction {
        normal: NormalModel::Jkr {
            surface_energy: gamma,
            variant: JkrVariant::Edem,
        },
        cohesion,
        ..hertz(0.45, 0.5, 0.1)
    }
}

/// The force changes sign from attraction to repulsion across δ₀ (within ±10⁻⁶ δ₀).
fn assert_rest(law: &PairLaw, d0: f64, r_star: f64, geometry: bool) {
    let below = force_at_rest(law, d0 * (1.0 - 1e-6), r_star, geometry);
    let above = force_at_rest(law, d0 * (1.0 + 1e-6), r_star, geometry);
    assert!(
        below < 0.0 && above > 0.0,
        "F({d0}−) = {below}, F({d0}+) = {above}"
    );
}

#[test]
fn jkr_pair_rests_at_a0_squared_over_3_r_star() {
    // the paper's soil: γ = 61.55 J/m², R = 4 mm (R* = 2 mm)
    let law = PairLaw::new(&SOIL, &SOIL, &jkr(61.55, None)).unwrap();
    let r_star = 0.5 * R;
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let a0 = (9.0 * PI * 61.55 * r_star * r_star / e_star).cbrt();
    let d0 = law.rest_overlap(r_star, false);
    assert!((d0 - a0 * a0 / (3.0 * r_star)).abs() <= 1e-14 * r_star);
    assert_rest(&law, d0, r_star, false);
    // of the order the bed module quotes: ≈ 0.12 R
    assert!((0.08 * R..0.16 * R).contains(&d0), "δ₀ = {d0}");
}

#[test]
fn hertz_with_linear_cohesion_rests_at_the_closed_form() {
    let k = 5.0e5;
    for (area, geometry) in [
        (CohesionArea::V1, true),
        (CohesionArea::V1, false),
        (CohesionArea::V2, true),
    ] {
        let i = Interaction {
            cohesion: Some(LinearCohesion {
                energy_density: k,
                area,
            }),
            ..hertz(0.375, 0.81, 0.25)
        };
        let law = PairLaw::new(&SOIL, &STEEL, &i).unwrap();
        let r_star = R;
        let c = k * area.factor(geometry);
        let e_star = effective_youngs_modulus(&SOIL, &STEEL);
        let d0 = law.rest_overlap(r_star, geometry);
        let closed = (3.0 * c * r_star.sqrt() / (4.0 * e_star)).powi(2);
        assert!((d0 - closed).abs() <= 1e-12 * closed, "{d0} vs {closed}");
        assert_rest(&law, d0, r_star, geometry);
    }
}

#[test]
fn jkr_with_linear_cohesion_rests_deeper_than_jkr_alone() {
    let coh = LinearCohesion {
        energy_density: 2.0e5,
        area: CohesionArea::V2,
    };
    let plain = PairLaw::new(&SOIL, &SOIL, &jkr(61.55, None)).unwrap();
    let both = PairLaw::new(&SOIL, &SOIL, &jkr(61.55, Some(coh))).unwrap();
    let r_star = 0.5 * R;
    let d_plain = plain.rest_overlap(r_star, false);
    let d_both = both.rest_overlap(r_star, false);
    assert!(d_both > d_plain, "{d_both} vs {d_plain}");
    assert_rest(&both, d_both, r_star, false);
}

#[test]
fn a_law_without_attraction_rests_at_contact() {
    let law = PairLaw::new(&SOIL, &SOIL, &hertz(0.45, 0.5, 0.1)).unwrap();
    assert_eq!(law.rest_overlap(0.002, false), 0.0);
    let law = PairLaw::new(&SOIL, &SOIL, &jkr(0.0, None)).unwrap();
    assert_eq!(law.rest_overlap(0.002, false), 0.0);
}

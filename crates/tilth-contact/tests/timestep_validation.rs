//! Rayleigh time step (SPEC §3, §6) and input validation (SPEC §8).

use tilth_contact::{
    check_step_fraction, rayleigh_time_step, CohesionArea, ContactError, Interaction, JkrVariant,
    LinearCohesion, Material, NormalModel, PairLaw, RollingModel,
};

fn base() -> Interaction {
    Interaction {
        restitution: 0.45,
        static_friction: 0.505,
        rolling_friction: 0.21,
        normal: NormalModel::Jkr {
            surface_energy: 75.0,
            variant: JkrVariant::Edem,
        },
        cohesion: Some(LinearCohesion {
            energy_density: 5e5,
            area: CohesionArea::V1,
        }),
        rolling: RollingModel::Cdt,
    }
}

#[test]
fn rayleigh_step_of_the_paper_soil() {
    // By hand: π · 0.004 · √(1850 / 1e6) / (0.1631 · 0.38 + 0.8766).
    let by_hand =
        std::f64::consts::PI * 0.004 * (1850.0f64 / 1.0e6).sqrt() / (0.1631 * 0.38 + 0.8766);
    let dt_r = rayleigh_time_step(&Material::SOIL, 0.004);
    assert!((dt_r / by_hand - 1.0).abs() < 1e-14);
    // 5.7588e-4 s; the paper's 5 % step ≈ 2.9e-5 s (SPEC §6), to two digits.
    assert!((dt_r - 5.7588e-4).abs() < 1e-8, "{dt_r}");
    let five_percent = 0.05 * dt_r;
    assert_eq!((five_percent * 1e6).round(), 29.0, "{five_percent}");
    // Linear in R.
    let half = rayleigh_time_step(&Material::SOIL, 0.002);
    assert!((2.0 * half / dt_r - 1.0).abs() < 1e-14);
}

#[test]
fn step_fraction_is_refused_outside_0_1_and_warned_above_0_4() {
    assert!(!check_step_fraction(0.05).unwrap().warn);
    assert!(!check_step_fraction(0.4).unwrap().warn);
    assert!(check_step_fraction(0.41).unwrap().warn);
    assert!(check_step_fraction(1.0).unwrap().warn);
    for bad in [0.0, -0.1, 1.0001, f64::NAN] {
        let e = check_step_fraction(bad).unwrap_err().to_string();
        assert!(
            e.contains("time_step_fraction") && e.contains("(0, 1]"),
            "{e}"
        );
    }
}

fn field_of(r: Result<PairLaw, ContactError>) -> (&'static str, f64) {
    match r {
        Err(ContactError::OutOfRange { field, value, .. }) => (field, value),
        Ok(_) => panic!("accepted bad input"),
    }
}

#[test]
fn bad_materials_are_named() {
    let s = Material::SOIL;
    let cases = [
        (Material { density: 0.0, ..s }, "density", 0.0),
        (Material { density: -1.0, ..s }, "density", -1.0),
        (Material { poisson: 0.5, ..s }, "poisson", 0.5),
        (Material { poisson: -1.0, ..s }, "poisson", -1.0),
        (
            Material {
                shear_modulus: 0.0,
                ..s
            },
            "shear_modulus",
            0.0,
        ),
        (
            Material {
                shear_modulus: f64::INFINITY,
                ..s
            },
            "shear_modulus",
            f64::INFINITY,
        ),
    ];
    for (m, field, value) in cases {
        assert_eq!(field_of(PairLaw::new(&m, &s, &base())), (field, value));
        assert_eq!(field_of(PairLaw::new(&s, &m, &base())), (field, value));
    }
    assert!(PairLaw::new(
        &Material {
            poisson: -0.99,
            ..s
        },
        &s,
        &base()
    )
    .is_ok());
}

#[test]
fn bad_interactions_are_named() {
    let s = Material::SOIL;
    let b = base();
    let jkr = |g: f64| NormalModel::Jkr {
        surface_energy: g,
        variant: JkrVariant::Hysteretic,
    };
    let coh = |k: f64| {
        Some(LinearCohesion {
            energy_density: k,
            area: CohesionArea::V2,
        })
    };
    let cases = [
        (
            Interaction {
                restitution: 0.0,
                ..b
            },
            "restitution",
            0.0,
        ),
        (
            Interaction {
                restitution: 1.01,
                ..b
            },
            "restitution",
            1.01,
        ),
        (
            Interaction {
                static_friction: -0.1,
                ..b
            },
            "static_friction",
            -0.1,
        ),
        (
            Interaction {
                rolling_friction: -0.1,
                ..b
            },
            "rolling_friction",
            -0.1,
        ),
        (
            Interaction {
                normal: jkr(-1.0),
                ..b
            },
            "surface_energy",
            -1.0,
        ),
        (
            Interaction {
                cohesion: coh(-5.0),
                ..b
            },
            "cohesion.energy_density",
            -5.0,
        ),
    ];
    for (i, field, value) in cases {
        assert_eq!(field_of(PairLaw::new(&s, &s, &i)), (field, value));
    }
    let msg = PairLaw::new(
        &s,
        &s,
        &Interaction {
            restitution: 1.5,
            ..b
        },
    )
    .unwrap_err()
    .to_string();
    assert_eq!(msg, "restitution = 1.5 is outside the allowed range (0, 1]");
    // The edges that are allowed.
    let ok = Interaction {
        restitution: 1.0,
        static_friction: 0.0,
        rolling_friction: 0.0,
        normal: jkr(0.0),
        cohesion: coh(0.0),
        ..b
    };
    assert!(PairLaw::new(&s, &s, &ok).is_ok());
}

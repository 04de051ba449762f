//! Contact-law conformance (issue 15): the device kernel against `tilth_contact::PairLaw` on
//! the CPU for ≥ 10⁵ random contacts, including the branch edges — δ = 0 (±0), δ = −δc (the
//! last overlap that still interacts) and the next f64 below it, Coulomb slip and stick, JKR
//! bonded and unbonded (hysteretic), γ = 0 (Newton path), geometry contacts with linear
//! cohesion `v1`/`v2`, ξ ⟂ n and ξ ∥ n, ω = 0 and clamped CDT rolling.
//!
//! Asserted: no branch flips (interacts / bonded / slip identical on every contact), and a
//! relative error ≤ 1e-12 on every output. The relative error of a vector output is
//! |Δ| / |v_cpu|; of the normal force and the force it is |Δ| over the sum of the magnitudes of
//! the terms (elastic parts, cohesion, damping, and |F| itself), and of the energy over the sum
//! of the magnitudes of its terms: these outputs are differences of terms (JKR repulsion −
//! adhesion, U(a) − U(a_c), elastic − damping) whose rounding, ≈ 1e-16 of the terms, is the
//! only difference two correct evaluations can show. An output that is zero on the CPU must be
//! exactly zero on the device.
//!
//! Contacts whose Coulomb ratio |trial Fₜ|²/(μs Fₙ,rep)² lies within 1e-9 of 1 are redrawn:
//! there, rounding alone may decide the branch on either side.

use std::collections::BTreeMap;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_contact::tangential::rotate_into_plane;
use tilth_contact::{
    CohesionArea, ContactForces, ContactGeometry, ContactHistory, Interaction, JkrVariant,
    LinearCohesion, Material, NormalModel, PairLaw, RollingModel,
};
use tilth_dem_gpu::contact::{ST_BONDED, ST_INTERACTS, ST_SLIP};
use tilth_dem_gpu::{context_or_skip, ContactBatch, ContactKernel, PairTable};

const TOL: f64 = 1e-12;
const RANDOM_CONTACTS: usize = 120_000;

struct LawCase {
    name: &'static str,
    law: PairLaw,
    /// Probability that a contact of this law is against geometry.
    geometry: f64,
}

fn interaction(e: f64, mu_s: f64, mu_r: f64, normal: NormalModel) -> Interaction {
    Interaction {
        restitution: e,
        static_friction: mu_s,
        rolling_friction: mu_r,
        normal,
        cohesion: None,
        rolling: RollingModel::Cdt,
    }
}

fn jkr(g: f64, variant: JkrVariant) -> NormalModel {
    NormalModel::Jkr {
        surface_energy: g,
        variant,
    }
}

fn cohesion(k: f64, area: CohesionArea) -> Option<LinearCohesion> {
    Some(LinearCohesion {
        energy_density: k,
        area,
    })
}

fn laws() -> Vec<LawCase> {
    let soil = Material::SOIL;
    let steel = Material::STEEL;
    let clay = Material {
        density: 2100.0,
        poisson: 0.3,
        shear_modulus: 5.0e6,
    };
    let mk = |name, m1: &Material, m2: &Material, i: Interaction, geometry| LawCase {
        name,
        law: PairLaw::new(m1, m2, &i).unwrap(),
        geometry,
    };
    vec![
        mk(
            "hertz soil-soil",
            &soil,
            &soil,
            interaction(0.45, 0.505, 0.21, NormalModel::Hertz),
            0.1,
        ),
        mk(
            "jkr-edem soil-soil",
            &soil,
            &soil,
            interaction(0.45, 0.505, 0.09, jkr(61.55, JkrVariant::Edem)),
            0.1,
        ),
        mk(
            "jkr-hysteretic soil-soil",
            &soil,
            &soil,
            interaction(0.1, 1.0, 0.41, jkr(100.0, JkrVariant::Hysteretic)),
            0.1,
        ),
        mk(
            "hertz+cohesion-v1 soil-steel",
            &soil,
            &steel,
            Interaction {
                cohesion: cohesion(5e5, CohesionArea::V1),
                ..interaction(0.375, 0.81, 0.25, NormalModel::Hertz)
            },
            0.8,
        ),
        mk(
            "hertz+cohesion-v2 soil-steel",
            &soil,
            &steel,
            Interaction {
                cohesion: cohesion(6e5, CohesionArea::V2),
                ..interaction(0.7, 1.1, 0.45, NormalModel::Hertz)
            },
            0.8,
        ),
        mk(
            "jkr-edem+cohesion-v1 soil-soil",
            &soil,
            &soil,
            Interaction {
                cohesion: cohesion(4e5, CohesionArea::V1),
                rolling: RollingModel::None,
                ..interaction(0.8, 0.01, 0.3, jkr(75.0, JkrVariant::Edem))
            },
            0.3,
        ),
        mk(
            "jkr γ=0 e=1 clay-clay",
            &clay,
            &clay,
            interaction(1.0, 0.3, 0.05, jkr(0.0, JkrVariant::Edem)),
            0.2,
        ),
        mk(
            "jkr-hysteretic+cohesion-v2 soil-steel",
            &soil,
            &steel,
            Interaction {
                cohesion: cohesion(4e5, CohesionArea::V2),
                ..interaction(0.05, 0.1, 0.05, jkr(50.0, JkrVariant::Hysteretic))
            },
            0.7,
        ),
        mk(
            "hertz μs=0 clay-steel",
            &clay,
            &steel,
            interaction(0.1, 0.0, 0.0, NormalModel::Hertz),
            0.5,
        ),
    ]
}

/// Overlap classes the generator draws from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum DeltaClass {
    Positive,
    Tiny,
    Zero,
    Attractive,
    CutoffEdge,
    PastEdge,
    Far,
}

fn random_unit(rng: &mut ChaCha8Rng) -> DVec3 {
    loop {
        let v = DVec3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        );
        let l = v.length();
        if l > 0.1 && l <= 1.0 {
            return v / l;
        }
    }
}

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    10f64.powf(rng.gen_range(lo.log10()..hi.log10()))
}

/// The CPU's repulsive normal force Fₙ,rep (N) and the magnitudes of the terms of Fₙ and of the
/// energy, from the public pieces of `tilth-contact` (the iterated JKR root, not the curve).
struct Terms {
    f_rep: f64,
    normal: f64,
    energy: f64,
}

fn terms(law: &PairLaw, c: &ContactGeometry) -> Terms {
    let d = c.delta;
    let r = c.r_star;
    let sq = (r * d.max(0.0)).sqrt();
    let (f_rep, f_el_terms, u_terms) = match law.jkr() {
        None => {
            let f = (4.0 / 3.0) * law.e_star() * sq * d.max(0.0);
            (f, f, 0.4 * f * d.max(0.0))
        }
        Some(j) => {
            let a = j.contact_radius(d, r);
            let f_rep = j.repulsive_force(a, r);
            let adh = j.adhesion(a);
            let ac = j.critical_contact_radius(r);
            let u = (8.0 / 15.0) * law.e_star() * a.powi(5) / (r * r)
                + (2.0 / 3.0) * adh * a * a / r
                + 2.0 * std::f64::consts::PI * j.surface_energy * a * a
                + j.work(ac, r).abs();
            (f_rep, f_rep + adh, u)
        }
    };
    let i = law.interaction();
    let f_coh = match i.cohesion {
        Some(coh) if d > 0.0 => coh.force(r, d, c.is_geometry()),
        _ => 0.0,
    };
    let damping = tilth_contact::damping::damping_factor(i.restitution);
    let c_n = damping * (2.0 * law.e_star() * sq * c.m_star).sqrt();
    let f_damp = c_n * c.rel_vel.dot(c.normal).abs();
    Terms {
        f_rep,
        normal: f_el_terms + f_coh + f_damp,
        energy: u_terms + 0.5 * f_coh * d.max(0.0),
    }
}

/// |trial Fₜ|² / limit² of the CPU's Coulomb test (∞ for a zero limit and a non-zero trial).
fn coulomb_ratio(law: &PairLaw, c: &ContactGeometry, h: &ContactHistory, f_rep: f64) -> f64 {
    let d = c.delta;
    let sq = (c.r_star * d).sqrt();
    let st = 8.0 * law.g_star() * sq;
    let damping = tilth_contact::damping::damping_factor(law.interaction().restitution);
    let c_n = damping * (2.0 * law.e_star() * sq * c.m_star).sqrt();
    let ct = c_n * (4.0 * law.g_star() / law.e_star()).sqrt();
    let n = c.normal;
    let vt = c.rel_vel - c.rel_vel.dot(n) * n;
    let xi = rotate_into_plane(DVec3::from_array(h.shear), n) + vt * c.dt;
    let trial = -st * xi - ct * vt;
    let limit = law.interaction().static_friction * f_rep;
    let t2 = trial.length_squared();
    if limit == 0.0 {
        return if t2 > 0.0 { f64::INFINITY } else { 0.0 };
    }
    t2 / (limit * limit)
}

struct Case {
    law: usize,
    class: DeltaClass,
    geometry: bool,
    c: ContactGeometry,
    h: ContactHistory,
    /// The CPU's slip decision (None when δ ≤ 0 or the pair does not interact).
    slip: Option<bool>,
    clamped: bool,
    terms: Terms,
}

fn draw(rng: &mut ChaCha8Rng, cases: &[LawCase], law: usize, class: DeltaClass) -> Case {
    let lc = &cases[law];
    loop {
        let geometry = rng.gen_bool(lc.geometry);
        let density = 1850.0;
        let r1: f64 = rng.gen_range(1.5e-3..6e-3);
        let m1 = density * 4.0 / 3.0 * std::f64::consts::PI * r1.powi(3);
        let (r2, m2) = if geometry {
            (f64::INFINITY, f64::INFINITY)
        } else {
            let r2: f64 = if rng.gen_bool(0.5) {
                r1
            } else {
                rng.gen_range(1.5e-3..6e-3)
            };
            (r2, density * 4.0 / 3.0 * std::f64::consts::PI * r2.powi(3))
        };
        let r_star = tilth_contact::equivalent_radius(r1, r2);
        let m_star = tilth_contact::equivalent_mass(m1, m2);
        let range = lc.law.range(r_star);
        let delta = match class {
            DeltaClass::Positive => r_star * log_uniform(rng, 1e-5, 0.1),
            DeltaClass::Tiny => r_star * log_uniform(rng, 1e-13, 1e-9),
            DeltaClass::Zero => {
                if rng.gen_bool(0.5) {
                    0.0
                } else {
                    -0.0
                }
            }
            DeltaClass::Attractive => {
                if range > 0.0 {
                    -range * rng.gen_range(0.0..1.0f64).max(1e-6)
                } else {
                    -r_star * log_uniform(rng, 1e-8, 1e-3)
                }
            }
            DeltaClass::CutoffEdge => -range,
            // the next f64 below −δc (larger magnitude)
            DeltaClass::PastEdge => {
                if range > 0.0 {
                    f64::from_bits((-range).to_bits() + 1)
                } else {
                    -f64::MIN_POSITIVE
                }
            }
            DeltaClass::Far => -(range + r_star * log_uniform(rng, 1e-6, 0.5)),
        };
        // the normal: random, or along an axis (then ξ can lie exactly in the plane or along n)
        let axis = rng.gen_bool(0.15);
        let normal = if axis {
            [DVec3::X, DVec3::Y, DVec3::Z, -DVec3::Z][rng.gen_range(0..4)]
        } else {
            random_unit(rng)
        };
        let vn = rng.gen_range(-3.0..3.0);
        let vt_dir = {
            let t = random_unit(rng);
            let t = t - t.dot(normal) * normal;
            t.normalize_or_zero()
        };
        let vt = if rng.gen_bool(0.1) {
            0.0
        } else {
            log_uniform(rng, 1e-6, 2.0)
        };
        let rel_vel = vn * normal + vt * vt_dir;
        let omega = |rng: &mut ChaCha8Rng| {
            if rng.gen_bool(0.1) {
                DVec3::ZERO
            } else {
                random_unit(rng) * log_uniform(rng, 1e-5, 300.0)
            }
        };
        let omega_i = omega(rng);
        let omega_j = omega(rng);
        let dt = log_uniform(rng, 3e-7, 3e-5);
        let c = ContactGeometry {
            delta,
            normal,
            r_star,
            m_star,
            rel_vel,
            arm_i: r1 - 0.5 * delta.max(0.0),
            arm_j: if geometry {
                0.0
            } else {
                r2 - 0.5 * delta.max(0.0)
            },
            omega_i,
            omega_j,
            inertia_i: 0.4 * m1 * r1 * r1,
            inertia_j: if geometry {
                f64::INFINITY
            } else {
                0.4 * m2 * r2 * r2
            },
            dt,
        };
        // (the iterated root exists only from −δc up)
        let t = if delta >= -range {
            terms(&lc.law, &c)
        } else {
            Terms {
                f_rep: 0.0,
                normal: 0.0,
                energy: 0.0,
            }
        };
        // ξ around the slip length μs Fₙ,rep / Sₜ, so that both sides of Coulomb are drawn
        let st = 8.0 * lc.law.g_star() * (r_star * delta.max(0.0)).sqrt();
        let xi_slip = if st > 0.0 && t.f_rep > 0.0 {
            lc.law.interaction().static_friction.max(0.05) * t.f_rep / st
        } else {
            1e-6 * r_star
        };
        let len = xi_slip * log_uniform(rng, 0.03, 5.0);
        let shear = match rng.gen_range(0..20) {
            0 => DVec3::ZERO,
            1 if axis => normal * len,
            2..=4 if axis => {
                // exactly in the tangent plane of an axis normal
                let mut v = random_unit(rng) * len;
                let a = normal.abs();
                if a.x == 1.0 {
                    v.x = 0.0;
                } else if a.y == 1.0 {
                    v.y = 0.0;
                } else {
                    v.z = 0.0;
                }
                v
            }
            _ => random_unit(rng) * len,
        };
        let h = ContactHistory {
            shear: shear.to_array(),
            bonded: rng.gen_bool(0.5),
        };
        let mut h_cpu = h;
        let interacts = lc.law.compute(&c, &mut h_cpu).is_some();
        let slip = if interacts && delta > 0.0 {
            let ratio = coulomb_ratio(&lc.law, &c, &h, t.f_rep);
            if (ratio - 1.0).abs() <= 1e-9 {
                continue; // rounding decides here: redraw
            }
            Some(ratio > 1.0)
        } else {
            None
        };
        let mu_r = match lc.law.interaction().rolling {
            RollingModel::None => 0.0,
            RollingModel::Cdt => lc.law.interaction().rolling_friction,
        };
        let clamped = interacts
            && mu_r > 0.0
            && omega_i.length() > 0.0
            && c.inertia_i * omega_i.length() / dt < mu_r * t.f_rep * c.arm_i;
        return Case {
            law,
            class,
            geometry,
            c,
            h,
            slip,
            clamped,
            terms: t,
        };
    }
}

/// Worst relative error and count per branch label.
#[derive(Default)]
struct Stats {
    per_branch: BTreeMap<String, (usize, f64)>,
}

impl Stats {
    fn add(&mut self, label: String, err: f64) {
        let e = self.per_branch.entry(label).or_insert((0, 0.0));
        e.0 += 1;
        e.1 = e.1.max(err);
    }
}

fn rel(gpu: DVec3, cpu: DVec3, scale: f64) -> f64 {
    let d = (gpu - cpu).length();
    if d == 0.0 {
        0.0
    } else if scale > 0.0 {
        d / scale
    } else {
        f64::INFINITY
    }
}

/// The worst relative error over the outputs of one contact, and the output it is on.
fn compare(
    case: &Case,
    cpu: &ContactForces,
    gpu: &ContactForces,
    h_cpu: &ContactHistory,
    h_gpu: &ContactHistory,
) -> (f64, &'static str) {
    let tn = case.terms.normal;
    let errs = [
        (rel(gpu.force, cpu.force, cpu.force.length() + tn), "force"),
        (
            rel(gpu.torque_i, cpu.torque_i, cpu.torque_i.length()),
            "torque_i",
        ),
        (
            rel(gpu.torque_j, cpu.torque_j, cpu.torque_j.length()),
            "torque_j",
        ),
        (
            rel(gpu.rolling_i, cpu.rolling_i, cpu.rolling_i.length()),
            "rolling_i",
        ),
        (
            rel(gpu.rolling_j, cpu.rolling_j, cpu.rolling_j.length()),
            "rolling_j",
        ),
        (
            rel(
                DVec3::X * gpu.normal_force,
                DVec3::X * cpu.normal_force,
                tn.max(cpu.normal_force.abs()),
            ),
            "normal_force",
        ),
        (
            rel(
                DVec3::X * gpu.elastic_energy,
                DVec3::X * cpu.elastic_energy,
                case.terms.energy + cpu.elastic_energy.abs(),
            ),
            "elastic_energy",
        ),
        (
            rel(
                DVec3::from_array(h_gpu.shear),
                DVec3::from_array(h_cpu.shear),
                DVec3::from_array(h_cpu.shear).length(),
            ),
            "shear history",
        ),
    ];
    errs.into_iter()
        .fold((0.0, "none"), |a, b| if b.0 > a.0 { b } else { a })
}

#[test]
fn print_adapters() {
    for line in tilth_dem_gpu::device::list_adapters() {
        eprintln!("adapter: {line}");
    }
    let Some(ctx) = context_or_skip("print_adapters") else {
        return;
    };
    eprintln!("chosen: {}", ctx.adapter());
    assert!(ctx
        .adapter()
        .features
        .contains(tilth_dem_gpu::REQUIRED_FEATURES));
}

#[test]
fn the_device_contact_laws_agree_with_pair_law() {
    let Some(ctx) = context_or_skip("the_device_contact_laws_agree_with_pair_law") else {
        return;
    };
    eprintln!("adapter: {}", ctx.adapter());
    let cases_laws = laws();
    let pairs = PairTable::new(&cases_laws.iter().map(|l| l.law).collect::<Vec<_>>());
    let kernel = ContactKernel::new(&ctx).expect("the contact kernel compiles");

    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let classes = [
        (DeltaClass::Positive, 50),
        (DeltaClass::Tiny, 4),
        (DeltaClass::Zero, 6),
        (DeltaClass::Attractive, 20),
        (DeltaClass::CutoffEdge, 8),
        (DeltaClass::PastEdge, 6),
        (DeltaClass::Far, 6),
    ];
    let total_weight: u32 = classes.iter().map(|c| c.1).sum();
    let mut cases = Vec::with_capacity(RANDOM_CONTACTS);
    while cases.len() < RANDOM_CONTACTS {
        let law = rng.gen_range(0..cases_laws.len());
        let mut w = rng.gen_range(0..total_weight);
        let class = classes
            .iter()
            .find(|c| {
                if w < c.1 {
                    true
                } else {
                    w -= c.1;
                    false
                }
            })
            .unwrap()
            .0;
        cases.push(draw(&mut rng, &cases_laws, law, class));
    }
    let mut batch = ContactBatch::with_capacity(cases.len());
    for c in &cases {
        batch.push(c.law as u32, &c.c, &c.h);
    }
    let t0 = std::time::Instant::now();
    let out = kernel
        .evaluate(&ctx, &pairs, &batch)
        .expect("the kernel runs");
    eprintln!(
        "{} contacts on the device in {:.3} s (upload, run, read back)",
        cases.len(),
        t0.elapsed().as_secs_f64()
    );
    assert_eq!(out.len(), cases.len());

    let mut stats = Stats::default();
    let mut flips = Vec::new();
    let mut worst = (0.0f64, 0usize, "none");
    for (k, case) in cases.iter().enumerate() {
        let law = &cases_laws[case.law].law;
        let mut h_cpu = case.h;
        let cpu = law.compute(&case.c, &mut h_cpu);
        let (gpu, h_gpu) = out.get(k);
        let st = out.status(k);
        let gpu_slip = st & ST_SLIP != 0;
        if cpu.is_some() != (st & ST_INTERACTS != 0)
            || h_cpu.bonded != (st & ST_BONDED != 0)
            || case.slip.unwrap_or(false) != gpu_slip
        {
            flips.push(k);
            continue;
        }
        let (err, what) = match (&cpu, &gpu) {
            (Some(a), Some(b)) => compare(case, a, b, &h_cpu, &h_gpu),
            (None, None) => {
                // both reset the history
                assert_eq!(
                    h_gpu,
                    ContactHistory::default(),
                    "contact {k}: history not reset"
                );
                assert_eq!(h_cpu, ContactHistory::default());
                (0.0, "none")
            }
            _ => unreachable!(),
        };
        if err > worst.0 {
            worst = (err, k, what);
        }
        let name = cases_laws[case.law].name;
        let kind = name.split(' ').next().unwrap();
        let outcome = if cpu.is_some() { "interacts" } else { "none" };
        stats.add(format!("{kind} {:?} {outcome}", case.class), err);
        if let Some(s) = case.slip {
            stats.add(
                if s {
                    "Coulomb slip".into()
                } else {
                    "Coulomb stick".into()
                },
                err,
            );
        }
        if case.c.delta < 0.0 && h_cpu.bonded && cpu.is_some() {
            stats.add(format!("{kind} bonded δ<0"), err);
        }
        if name.contains("hysteretic") && case.c.delta < 0.0 && !case.h.bonded {
            stats.add("jkr-hysteretic unbonded δ<0".into(), err);
        }
        if let Some(coh) = law.interaction().cohesion {
            if case.c.delta > 0.0 {
                let area = match coh.area {
                    CohesionArea::V1 => "v1",
                    CohesionArea::V2 => "v2",
                };
                let on = if case.geometry {
                    "geometry"
                } else {
                    "particle"
                };
                stats.add(format!("cohesion {area} {on}"), err);
            }
        }
        if case.clamped {
            stats.add("CDT clamped".into(), err);
        }
        if cpu.is_some() && case.c.delta > 0.0 && case.h.shear != [0.0; 3] {
            let n = case.c.normal;
            let xi = DVec3::from_array(case.h.shear);
            if xi.dot(n) == 0.0 {
                stats.add("ξ ⟂ n exactly".into(), err);
            } else if (xi - xi.dot(n) * n).length_squared() == 0.0 {
                stats.add("ξ ∥ n".into(), err);
            }
        }
    }
    for (label, (count, err)) in &stats.per_branch {
        eprintln!("{label:<45} {count:>7} contacts, max rel. error {err:.2e}");
    }
    eprintln!(
        "worst: {:.3e} on {} of contact {}",
        worst.0, worst.2, worst.1
    );
    assert!(
        flips.is_empty(),
        "{} branch flips, first contacts {:?}",
        flips.len(),
        &flips[..flips.len().min(10)]
    );
    assert!(
        worst.0 <= TOL,
        "relative error {:.3e} > {TOL:e} on {} of contact {}: {:?}",
        worst.0,
        worst.2,
        worst.1,
        cases[worst.1].c
    );
    // every branch the issue names was exercised
    for (label, min) in [
        ("Coulomb slip", 1000),
        ("Coulomb stick", 1000),
        ("jkr-edem CutoffEdge interacts", 200),
        ("jkr-edem PastEdge none", 200),
        ("jkr-edem Zero interacts", 200),
        ("hertz Zero interacts", 200),
        ("hertz Attractive none", 200),
        ("jkr-hysteretic bonded δ<0", 200),
        ("jkr-hysteretic unbonded δ<0", 200),
        ("jkr-hysteretic CutoffEdge interacts", 50),
        ("cohesion v1 geometry", 200),
        ("cohesion v1 particle", 200),
        ("cohesion v2 geometry", 200),
        ("CDT clamped", 50),
        ("ξ ⟂ n exactly", 50),
        ("ξ ∥ n", 20),
    ] {
        let n = stats.per_branch.get(label).map_or(0, |e| e.0);
        assert!(n >= min, "branch {label:?}: {n} contacts < {min}");
    }
}

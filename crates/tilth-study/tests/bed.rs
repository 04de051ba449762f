//! The soil bed: a small bin filled, settled and trimmed reaches a random packing, hits the
//! target bulk density when the settle friction is calibrated, refuses a target out of reach of
//! settling, is reproducible for a seed, and survives a save/load round trip bit for bit.

use tilth_study::bed::{self, Bed, BedError, SettleFriction, DENSITY_TOLERANCE};
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

/// The drop scenario turned into a small bed: `lx` × `ly` bin 60 mm high, 40 mm of 4 mm soil
/// particles (1850 kg/m³) at the target bulk density `rho_b` (kg/m³).
fn bed_scenario(seed: u64, lx: f64, ly: f64, rho_b: f64) -> Scenario {
    bed_scenario_in(seed, lx, ly, rho_b, "")
}

/// As [`bed_scenario`], with extra `[bin]` lines (e.g. periodic axes).
fn bed_scenario_in(seed: u64, lx: f64, ly: f64, rho_b: f64, bin_extra: &str) -> Scenario {
    let text = shipped("drop")
        .unwrap()
        // the template's 2 % of the Rayleigh step is for impact checks; a bed runs at 20 %
        .replace("step_fraction = 0.02", "step_fraction = 0.2")
        .replace(
            "material = \"steel\"\n\n[[particles]]",
            &format!("material = \"steel\"\n{bin_extra}\n[[particles]]"),
        )
        .replace(
            "size = [0.05, 0.05, 0.05]",
            &format!("size = [{lx}, {ly}, 0.06]"),
        )
        .replace("seed = 1", &format!("seed = {seed}"))
        .replace(
            "[[particles]]\nposition = [0.025, 0.025, 0.03]\nradius = 0.004\nmaterial = \"soil\"\n",
            &format!(
                "[bed]\nmaterial = \"soil\"\nradius = 0.004\nbulk_density = {rho_b:?}\n\
                 height = 0.04\nsettle_time = 0.3\n"
            ),
        );
    Scenario::from_toml_str(&text, "small-bed").unwrap()
}

/// 100 × 100 mm bin: small enough that the calibration trials are made in the bin itself.
fn small_bed_scenario(seed: u64) -> Scenario {
    bed_scenario(seed, 0.1, 0.1, 1150.0)
}

/// Relative error of the calibrated (interior, cutting-ring) bulk density.
fn relative_error(b: &Bed) -> f64 {
    b.report.calibrated_bulk_density() / b.report.target_bulk_density - 1.0
}

#[test]
fn settled_bed_is_a_random_packing_trimmed_to_height() {
    let s = small_bed_scenario(7);
    let bed = bed::make(&s, SettleFriction::Fixed(0.0)).unwrap();
    let r = &bed.report;
    eprintln!("{r:?}");
    // A poured pack of frictionless spheres in a small walled box: between random loose packing
    // (0.55) and a little above random close packing (0.64: the soft particles, G = 1 MPa,
    // overlap under the overburden); walls lower it a little.
    assert!(
        r.solid_fraction > 0.55 && r.solid_fraction < 0.66,
        "{}",
        r.solid_fraction
    );
    assert!((r.bulk_density - r.solid_fraction * 1850.0).abs() < 1e-9 * r.bulk_density);
    // a mechanically stable pack: every particle has on average ≥ 4 contacts (isostatic
    // frictionless packs have 6; the free surface and the walls lower the mean)
    assert!(r.coordination_number > 4.0, "{}", r.coordination_number);
    assert!(bed.positions.iter().all(|p| p[2] <= 0.04));
    assert!(bed
        .positions
        .iter()
        .zip(&bed.radii)
        .all(|(p, rad)| p[2] >= rad * 0.9));
    assert_eq!(bed.positions.len(), r.particles);
    assert_eq!(r.settle_friction, 0.0);
    assert!(!r.calibrated);
}

/// 100 × 100 mm bin periodic in x and y (no side walls to loosen the pack), target `rho_b`.
fn periodic_bed_scenario(seed: u64, rho_b: f64) -> Scenario {
    bed_scenario_in(seed, 0.1, 0.1, rho_b, "periodic = [\"x\", \"y\"]\n")
}

/// Calibrated beds at two targets 4.4 % apart both land within the tolerance (no single settle
/// friction could do both), the looser one with the larger friction, and the frictionless bed
/// misses the looser target.
#[test]
fn calibrated_bed_hits_two_targets() {
    let mut mus = Vec::new();
    for rho_b in [1150.0, 1100.0] {
        let s = periodic_bed_scenario(5, rho_b);
        assert!(
            bed::trial_column(&s).is_none(),
            "the bin itself is the trial"
        );
        let b = bed::make(&s, SettleFriction::Auto).unwrap();
        let r = &b.report;
        eprintln!("{rho_b}: {r:?}");
        assert!(
            relative_error(&b).abs() <= DENSITY_TOLERANCE,
            "target {rho_b}: achieved {} kg/m³",
            r.calibrated_bulk_density()
        );
        assert!(r.calibrated && r.warnings.is_empty());
        assert!(r
            .trials
            .iter()
            .any(|t| t.settle_friction == r.settle_friction));
        assert!(
            r.trials.len() >= 2,
            "a calibration tries more than one friction"
        );
        mus.push(r.settle_friction);
    }
    assert!(mus[1] > mus[0], "looser target, more friction: {mus:?}");
    let frictionless = bed::make(&periodic_bed_scenario(5, 1100.0), 0.0).unwrap();
    assert!(
        relative_error(&frictionless) > DENSITY_TOLERANCE,
        "frictionless settling is denser than 1100 kg/m³: {}",
        frictionless.report.bulk_density
    );
    assert_eq!(frictionless.report.warnings.len(), 1);
    assert!(frictionless.report.warnings[0].contains("bed.bulk_density"));
}

/// A bin long enough that the friction is calibrated on a trial column and applied to the
/// bin: along the 400 mm x the interior is measured clear of the end walls, so the column is
/// periodic there over 12 diameters; the 80 mm width is under 30 R_max, so the interior measure
/// takes it whole, walls included, and the column keeps it and its walls.
#[test]
fn trial_column_calibration_carries_over_to_the_bin() {
    let s = bed_scenario(2, 0.4, 0.08, 1120.0);
    let t = bed::trial_column(&s).expect("a trial column");
    assert!((t.bin.size[0] - 0.096).abs() < 1e-12, "{:?}", t.bin.size);
    assert_eq!(t.bin.size[1], 0.08);
    assert_eq!(t.bin.periodic, vec!["x".to_string()]);
    // a wide bin: periodic both ways, 96 mm square
    let wide = bed::trial_column(&bed_scenario(2, 0.4, 0.2, 1120.0)).expect("a trial column");
    assert!((wide.bin.size[0] - 0.096).abs() < 1e-12 && (wide.bin.size[1] - 0.096).abs() < 1e-12);
    assert_eq!(wide.bin.periodic, vec!["x".to_string(), "y".to_string()]);
    let b = bed::make(&s, SettleFriction::Auto).unwrap();
    let r = &b.report;
    eprintln!("{r:?}");
    assert!(
        relative_error(&b).abs() <= DENSITY_TOLERANCE,
        "achieved {}",
        r.calibrated_bulk_density()
    );
    assert_eq!(r.trial_bin, Some(t.bin.size));
    assert!(r.trials.iter().any(|t| t.kind == "trial"));
    assert_eq!(r.trials.last().unwrap().kind, "bin");
    assert_eq!(b.bin, [0.4, 0.08, 0.06]);
}

/// φ = 1400/1850 = 0.76 is above random close packing. Settling cannot reach it, so the lid
/// presses the frictionless pack; the contact laws are elastic and this soil has no cohesion,
/// so the pack springs back when the lid lifts (no denser than the unpressed pack, though the
/// lid pressed far harder than the bed's own weight). The error names `bed.bulk_density`,
/// the densest bed and what the lid did; validation refuses the target too (above the densest
/// sphere packing, π/√18).
#[test]
fn unreachable_target_is_an_error_naming_the_field_and_range() {
    let mut s = small_bed_scenario(1);
    s.bed.as_mut().unwrap().bulk_density = 1400.0;
    match bed::make(&s, SettleFriction::Auto) {
        Err(
            e @ BedError::TooDense {
                densest,
                pressed,
                peak_pressure_pa,
                lid_height_m,
                ..
            },
        ) => {
            let msg = e.to_string();
            eprintln!("{msg}");
            assert!(msg.contains("bed.bulk_density"), "{msg}");
            assert!(msg.contains("lid") && msg.contains("springs back"), "{msg}");
            assert!(densest < 1400.0 / (1.0 + DENSITY_TOLERANCE), "{densest}");
            // the densest bed is a random packing of spheres
            assert!(
                densest > 0.55 * 1850.0 && densest < 0.67 * 1850.0,
                "{densest}"
            );
            assert!((lid_height_m - 0.044).abs() < 1e-12, "{lid_height_m}");
            // the lid pressed with many times the bed's own weight per area, ρ_b g h ≈ 450 Pa
            let overburden = densest * 9.81 * 0.04;
            assert!(
                peak_pressure_pa > 10.0 * overburden,
                "{peak_pressure_pa} Pa"
            );
            // and yet left it no denser than the unpressed pack
            assert!(
                pressed < (1.0 + DENSITY_TOLERANCE) * densest,
                "pressed {pressed}, unpressed {densest}"
            );
        }
        other => panic!("expected TooDense, got {other:?}"),
    }
    let text = shipped("drop").unwrap().replace(
        "[[particles]]\nposition = [0.025, 0.025, 0.03]\nradius = 0.004\nmaterial = \"soil\"\n",
        "[bed]\nmaterial = \"soil\"\nradius = 0.004\nbulk_density = 1400.0\nheight = 0.04\n",
    );
    let e = Scenario::from_toml_str(&text, "dense")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bed.bulk_density") && e.contains("0.7405"),
        "{e}"
    );
}

/// The small periodic bed of a cohesive soil: the drop scenario's soil with the paper's JKR
/// surface energy γ = 61.55 J/m².
fn cohesive_bed_scenario(rho_b: f64, consolidate: bool) -> Scenario {
    let mut s = periodic_bed_scenario(3, rho_b);
    let key = s.interaction_between("soil", "soil").unwrap().0.clone();
    let law = s.interactions.get_mut(&key).unwrap();
    law.normal = tilth_study::scenario::NormalKind::Jkr;
    law.surface_energy = Some(61.55);
    s.bed.as_mut().unwrap().consolidate = consolidate;
    s
}

/// Mean height of the particle centres (m).
fn mean_height(positions: &[[f64; 3]]) -> f64 {
    positions.iter().map(|p| p[2]).sum::<f64>() / positions.len() as f64
}

/// A cohesive soil sinks when its JKR cohesion switches on: every contact is pulled in to the
/// equilibrium overlap δ₀ = a₀²/(3R*), a₀³ = 9πγR*²/E* (≈ 0.12 R here). A bed consolidated under
/// the soil's own law before trimming is denser than the packing law left it, and the run's
/// relaxation, under that same law, then hardly moves it; an unconsolidated bed sinks in the
/// run's relaxation instead, so the soil the run tills would be denser than the bed's report
/// says.
#[test]
fn consolidated_bed_is_the_state_the_run_starts_from() {
    let plain = bed::make(&cohesive_bed_scenario(1150.0, false), 0.0).unwrap();
    let s = cohesive_bed_scenario(1150.0, true);
    let consolidated = bed::make(&s, 0.0).unwrap();
    assert!(consolidated.report.consolidated && !plain.report.consolidated);
    let (p, c) = (
        plain.report.solid_fraction,
        consolidated.report.solid_fraction,
    );
    eprintln!("packing φ {p:.4}, consolidated φ {c:.4}");
    assert!(c > 1.03 * p, "consolidation must densify: {p} → {c}");
    let mut run = s.clone();
    run.time.relax_time = 0.05;
    run.time.relax_jitter = 0.0;
    let sink = |b: &Bed| {
        let r = tilth_study::relax::relax(&run, b, &mut Quiet).unwrap();
        mean_height(&b.positions) - mean_height(&r.positions)
    };
    let (sink_plain, sink_consolidated) = (sink(&plain), sink(&consolidated));
    eprintln!("run relaxation sinks the plain bed {sink_plain:.2e} m, the consolidated one {sink_consolidated:.2e} m");
    let r = 0.004;
    // measured: 0.20 R and 0.036 R (what is left is the trimmed surface settling, bonded to
    // the particles above the trim height until they were removed)
    assert!(sink_plain > 0.1 * r, "{sink_plain}");
    assert!(
        sink_consolidated.abs() < 0.05 * r && sink_consolidated.abs() < 0.25 * sink_plain,
        "{sink_consolidated}"
    );
}

/// A cohesive bed consolidated in a walled bin stays against the walls. Packed at its own radii,
/// the JKR soil would pull every contact in by its rest overlap δ₀ ≈ 0.12 R when consolidated,
/// and the whole block would shrink by ≈ δ₀/(2R) ≈ 6 % each way, away from the walls: ≈ 4.5 mm
/// at each wall of this 150 mm bin (16.6 mm measured at the end walls of the 580 mm default
/// bin, whose interior was then 14.5 % denser than its bin average). Packed at R − δ₀/2, the
/// contacts already hold δ₀: the bed keeps to within a quarter radius of every wall, and, in
/// the slab clear of the floor and the top, the whole footprint is within 5 % as dense as the
/// interior clear of the walls (a 6 % shrinkage would make it ≈ 12 % looser).
#[test]
fn cohesive_bed_in_a_walled_bin_stays_against_the_walls() {
    let mut s = bed_scenario(4, 0.15, 0.15, 1150.0);
    let key = s.interaction_between("soil", "soil").unwrap().0.clone();
    let law = s.interactions.get_mut(&key).unwrap();
    law.normal = tilth_study::scenario::NormalKind::Jkr;
    law.surface_energy = Some(61.55);
    let b = bed::make(&s, 0.5).unwrap();
    let r = &b.report;
    let (inside, gap) = (r.interior_bulk_density.unwrap(), r.wall_gap_m.unwrap());
    eprintln!(
        "interior {inside:.1} kg/m³, bin average {:.1} kg/m³, wall gap {:.2} mm",
        r.bulk_density,
        1e3 * gap
    );
    assert!(r.consolidated);
    assert!(
        gap < 0.25 * 0.004,
        "the bed pulled {gap} m away from a wall"
    );
    // solid volume per volume (by centre) of the slab 8–32 mm high, over [lo, hi]² (m)
    let slab = |lo: f64, hi: f64| {
        let solid: f64 = b
            .positions
            .iter()
            .zip(&b.radii)
            .filter(|(p, _)| {
                (0.008..0.032).contains(&p[2])
                    && (lo..hi).contains(&p[0])
                    && (lo..hi).contains(&p[1])
            })
            .map(|(_, r)| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        solid / ((hi - lo).powi(2) * 0.024)
    };
    let (whole, clear) = (slab(0.0, 0.15), slab(0.032, 0.118));
    eprintln!("slab φ: whole footprint {whole:.4}, clear of the walls {clear:.4}");
    assert!(
        (whole / clear - 1.0).abs() < 0.05,
        "whole {whole}, clear {clear}"
    );
}

/// The calibration reaches the paper's 1150 kg/m³ for the cohesive soil, measured after
/// consolidation: the frictionless consolidated pack is far denser (φ ≈ 0.7), so the calibrated
/// packing is looser than random loose packing of a frictional settling alone would give.
#[test]
fn cohesive_bed_is_calibrated_after_consolidation() {
    let b = bed::make(&cohesive_bed_scenario(1150.0, true), SettleFriction::Auto).unwrap();
    let r = &b.report;
    eprintln!("{r:?}");
    assert!(
        relative_error(&b).abs() <= DENSITY_TOLERANCE,
        "{}",
        r.bulk_density
    );
    assert!(r.consolidated && r.calibrated && r.warnings.is_empty());
    let densest = &r.trials[0];
    assert_eq!(densest.settle_friction, 0.0);
    assert!(
        densest.bulk_density > 1.05 * 1150.0,
        "{}",
        densest.bulk_density
    );
}

#[test]
fn same_seed_same_bed_and_exact_round_trip() {
    let s = bed_scenario(3, 0.1, 0.1, 1100.0);
    let a = bed::make(&s, SettleFriction::Auto).unwrap();
    let b = bed::make(&s, SettleFriction::Auto).unwrap();
    assert_eq!(a.report, b.report);
    assert_eq!(a.positions, b.positions);
    assert_eq!(a, b);
    let dir = std::env::temp_dir().join(format!("tilth-bed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bed.json");
    a.save(&path).unwrap();
    let c = Bed::load(&path).unwrap();
    assert!(a == c, "round trip changed the bed");
    std::fs::remove_dir_all(&dir).unwrap();
    let other = bed::make(&small_bed_scenario(4), 0.0).unwrap();
    assert_ne!(a.positions, other.positions);
}

/// A bed saved before the settle friction and the calibration were recorded still loads, as
/// settled frictionless and not calibrated.
#[test]
fn bed_saved_without_calibration_fields_loads() {
    let old = r#"{"version":1,"material":"soil","bin":[0.1,0.1,0.06],"periodic":[false,false,false],
        "positions":[[0.05,0.05,0.004]],"radii":[0.004],
        "report":{"particles":1,"height_m":0.04,"target_bulk_density":1150.0,
        "bulk_density":1.2,"solid_fraction":0.0007,"coordination_number":0.0,
        "settle_time_s":0.3,"settle_steps":10,"seed":1}}"#;
    let dir = std::env::temp_dir().join(format!("tilth-oldbed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("old.json");
    std::fs::write(&path, old).unwrap();
    let b = Bed::load(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(b.positions, vec![[0.05, 0.05, 0.004]]);
    assert_eq!(b.report.settle_friction, 0.0);
    assert!(!b.report.calibrated && b.report.trials.is_empty() && b.report.warnings.is_empty());
    assert_eq!(b.report.trial_bin, None);
}

struct Quiet;
impl tilth_study::run::Observer for Quiet {
    fn message(&mut self, _: &str) {}
    fn progress(&mut self, _: &tilth_study::run::Progress) {}
}

/// Runs that load one saved bed are replicates only if the relaxation differs between seeds:
/// the stir (`time.relax_jitter`) is drawn from the seed, so the same seed gives the same
/// relaxed bed bit for bit, another seed another one, and no stir gives the same bed for any
/// seed. The stir only perturbs: every particle stays within a fraction of its radius of the
/// unstirred relaxation, and none is lost.
#[test]
fn relaxation_of_one_saved_bed_is_stirred_by_the_seed() {
    let s = small_bed_scenario(7);
    let bed = bed::make(&s, SettleFriction::Fixed(0.0)).unwrap();
    let relax = |seed: u64, jitter: f64| {
        let mut t = s.clone();
        t.seed = seed;
        t.time.relax_time = 0.01;
        t.time.relax_jitter = jitter;
        tilth_study::relax::relax(&t, &bed, &mut Quiet)
            .unwrap()
            .positions
    };
    let a = relax(1, 0.01);
    assert_eq!(a, relax(1, 0.01), "same seed, same relaxed bed");
    let c = relax(2, 0.01);
    assert_ne!(a, c, "another seed must give another replicate");
    let still = relax(1, 0.0);
    assert_eq!(
        still,
        relax(2, 0.0),
        "without the stir the seed plays no part"
    );
    let r = bed.radii[0];
    let worst = a
        .iter()
        .zip(&still)
        .map(|(p, q)| {
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        })
        .fold(0.0, f64::max);
    assert_eq!(a.len(), bed.positions.len());
    // 0.01 m/s for 0.01 s moves a free particle 0.1 mm = 0.025 R; in the packing less.
    assert!(worst < 0.1 * r, "the stir moved a particle {worst:.2e} m");
}

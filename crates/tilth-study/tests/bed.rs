//! The soil bed: a small bin filled, settled and trimmed reaches a random packing, is
//! reproducible for a seed, and survives a save/load round trip bit for bit.

use tilth_study::bed::{self, Bed};
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

/// The drop scenario turned into a small bed: 100 × 100 mm bin, 40 mm of 4 mm soil particles.
fn small_bed_scenario(seed: u64) -> Scenario {
    let text = shipped("drop")
        .unwrap()
        .replace("size = [0.05, 0.05, 0.05]", "size = [0.1, 0.1, 0.06]")
        .replace("seed = 1", &format!("seed = {seed}"))
        .replace(
            "[[particles]]\nposition = [0.025, 0.025, 0.03]\nradius = 0.004\nmaterial = \"soil\"\n",
            "[bed]\nmaterial = \"soil\"\nradius = 0.004\nbulk_density = 1150.0\nheight = 0.04\nsettle_time = 0.3\n",
        );
    Scenario::from_toml_str(&text, "small-bed").unwrap()
}

#[test]
fn settled_bed_is_a_random_packing_trimmed_to_height() {
    let s = small_bed_scenario(7);
    let bed = bed::make(&s, bed::DEFAULT_SETTLE_FRICTION).unwrap();
    let r = &bed.report;
    eprintln!("{r:?}");
    // A poured pack of frictionless spheres in a small walled box: between random loose packing
    // (0.55) and random close packing (0.64); walls lower it a little.
    assert!(
        r.solid_fraction > 0.50 && r.solid_fraction < 0.645,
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
}

#[test]
fn same_seed_same_bed_and_exact_round_trip() {
    let s = small_bed_scenario(3);
    let a = bed::make(&s, 0.0).unwrap();
    let b = bed::make(&s, 0.0).unwrap();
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

//! The shipped paper campaign must load, and every factor path must name a number of the
//! shipped full-scale scenario `scenarios/paper.toml` at the paper's calibrated values / middle
//! levels (SPEC §2: C = 0.09, E = 0.81, G = 61.55, the others at mid level).

use std::path::Path;
use tilth_campaign::{patch, Campaign, CampaignConfig};

#[test]
fn the_paper_campaign_matches_the_paper_scenario() {
    let file = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/campaigns/paper.toml"));
    let cfg = CampaignConfig::load(file).unwrap();
    assert_eq!(cfg.factors.len(), 8);
    assert_eq!(cfg.target.fixed_value(), Some(3.23205));
    let dir = std::env::temp_dir().join(format!("tilth-campaign-shipped-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // Creating the directory checks every path against the base scenario.
    let c = Campaign::create(file, &dir).unwrap();
    let base: toml::Value =
        toml::from_str(&std::fs::read_to_string(dir.join("base_scenario.toml")).unwrap()).unwrap();
    assert_paper_values(&base, &c.cfg.factors);
    let plan = tilth_campaign::plan::plan_text(&c.cfg, file).unwrap();
    // The paper's 12 + 17 + 5 runs, and before them the noise stage's 5 centre points; with a
    // CV of 5 % the screening runs twice to detect 10 % of the centre mean (an independent
    // check of that count is in tilth-doe's tests/power.rs), and each candidate is verified twice:
    // 5 + 24 + 17 + 10 = 56.
    assert!(
        plan.contains("3 factors: 17 runs") && plan.contains("Total runs: 56"),
        "{plan}"
    );
    assert!(
        plan.contains("Stage 0, noise: 5 runs at the centre point"),
        "{plan}"
    );
}

/// The reduced-scale campaign: the paper's eight factors and ranges on the shipped
/// `calibration` scenario at the paper's calibrated values, its bed shared by every run.
#[test]
fn the_reduced_campaign_is_the_paper_campaign_on_the_calibration_scenario() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let paper = CampaignConfig::load(&root.join("campaigns/paper.toml")).unwrap();
    let file = root.join("campaigns/reduced.toml");
    let cfg = CampaignConfig::load(&file).unwrap();
    assert_eq!(cfg.factors, paper.factors);
    assert_eq!(cfg.screening, paper.screening);
    assert_eq!(cfg.response_surface, paper.response_surface);
    assert_eq!(cfg.candidates, paper.candidates);
    let dir = std::env::temp_dir().join(format!("tilth-campaign-reduced-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let c = Campaign::create(&file, &dir).unwrap();
    let base: toml::Value =
        toml::from_str(&std::fs::read_to_string(dir.join("base_scenario.toml")).unwrap()).unwrap();
    assert_eq!(base["name"].as_str(), Some("calibration"));
    assert_paper_values(&base, &c.cfg.factors);
    let bed = c.shared_bed().unwrap().expect("no factor touches the bed");
    assert!(bed.ends_with("bed/bed.json"));
    // A twin experiment at the paper's calibrated values, with a noise stage before the
    // screening and replicated verification.
    let twin = cfg.target.twin_values(&cfg.factors).expect("a twin target");
    for (f, v) in cfg.factors.iter().zip(&twin) {
        let expect = match f.name.as_str() {
            "C" => 0.09,
            "E" => 0.81,
            "G" => 61.55,
            _ => 0.5 * (f.low + f.high),
        };
        assert!((v - expect).abs() < 1e-12, "{}: {v}", f.name);
    }
    assert_eq!(cfg.noise.replicates, 5);
    assert_eq!(cfg.noise.detectable_effect, Some(0.10));
    assert!(cfg.verification.replicates >= 2);
    let plan = tilth_campaign::plan::plan_text(&c.cfg, &file).unwrap();
    eprintln!("{plan}");
    assert!(
        plan.contains("Stage 0, noise: 5 runs") && plan.contains("Target: 5 runs"),
        "{plan}"
    );
    // the contact mass is calibrated, and the report says how it follows the weighed soil
    assert_eq!(cfg.response, "contact_mass_kg");
    assert_eq!(
        cfg.tracking.as_ref().map(|t| t.reference.as_str()),
        Some("adhered_mass_kg")
    );
    assert!(
        plan.contains("Tracking: the report correlates `contact_mass_kg` with `adhered_mass_kg`"),
        "{plan}"
    );
}

/// Every factor of the base scenario at the paper's calibrated value (C, E, G) or at its middle
/// level (the others), SPEC §2.
fn assert_paper_values(base: &toml::Value, factors: &[tilth_campaign::config::FactorSpec]) {
    for f in factors {
        let v = patch::get_number(base, &f.path).unwrap();
        let expect = match f.name.as_str() {
            "C" => 0.09,
            "E" => 0.81,
            "G" => 61.55,
            _ => 0.5 * (f.low + f.high),
        };
        assert!(
            (v - expect).abs() < 1e-9 * expect.abs().max(1.0),
            "{} = {v}, expected {expect}",
            f.path
        );
    }
}

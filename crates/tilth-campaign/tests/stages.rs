//! Stage logic on in-process stand-ins of the simulator: refinement when the tolerance is not
//! met, an unreachable target, a central composite surface, and a screening that finds fewer
//! factors than the response-surface design needs.

use rand::{Rng, SeedableRng};
use std::path::Path;
use tilth_campaign::fake_sim::{self, EQ6};
use tilth_campaign::{AdvanceOptions, Campaign, CampaignResult, InProcessExecutor, Outcome};

mod common;
use common::{factor_tables, tmp, PAPER_FACTORS};

fn campaign(name: &str, head: &str) -> Campaign {
    let d = tmp(name);
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/base.toml"),
        d.join("base.toml"),
    )
    .unwrap();
    let mut s = format!("base_scenario = \"base.toml\"\n{head}\n");
    s += &factor_tables(&PAPER_FACTORS);
    std::fs::write(d.join("campaign.toml"), s).unwrap();
    Campaign::create(&d.join("campaign.toml"), &d.join("c")).unwrap()
}

fn finish(c: &Campaign, run: fn(&Path) -> Result<(), String>) -> CampaignResult {
    let mut ex = InProcessExecutor { run };
    match c
        .advance(Some(&mut ex), &AdvanceOptions::default())
        .unwrap()
    {
        Outcome::Finished(r) => *r,
        o => panic!("{o:?}"),
    }
}

#[test]
fn refinement_rounds_shrink_the_box_and_an_unmet_tolerance_is_said_plainly() {
    // σ = 0.01 kg noise is 0.3 % of the target: a tolerance of 0.001 % is out of reach.
    let c = campaign(
        "refine",
        "target = 3.23205\ncandidates = 2\ntolerance = 0.00001\nrefinement_rounds = 2",
    );
    let r = finish(&c, fake_sim::simulate);
    assert_eq!(r.rounds.len(), 3);
    assert!(!r.within_tolerance);
    assert!(
        r.conclusion.starts_with("NOT within the tolerance") && r.conclusion.contains("Next step"),
        "{}",
        r.conclusion
    );
    for w in r.rounds.windows(2) {
        let (prev, next) = (&w[0], &w[1]);
        assert_eq!(next.stage, format!("refine{}-rsm", next.round));
        // The next box is centred on the best candidate so far (unless clipped at the range
        // edge), half as wide, and inside the campaign's ranges.
        let best = r.rounds[..next.round]
            .iter()
            .flat_map(|x| &x.candidates)
            .min_by(|a, b| a.relative_error.total_cmp(&b.relative_error))
            .unwrap();
        for (j, (p, n)) in prev.ranges.iter().zip(&next.ranges).enumerate() {
            assert!(((n.high - n.low) - 0.5 * (p.high - p.low)).abs() < 1e-12);
            let (_, _, lo, hi) = PAPER_FACTORS.iter().find(|f| f.0 == n.name).unwrap();
            assert!(n.low >= lo - 1e-12 && n.high <= hi + 1e-12);
            let centre = 0.5 * (n.low + n.high);
            let clipped = (n.low - lo).abs() < 1e-12 || (n.high - hi).abs() < 1e-12;
            assert!(
                clipped || (centre - best.actual[j]).abs() < 1e-9,
                "{} centre {centre} vs best {}",
                n.name,
                best.actual[j]
            );
        }
    }
    let ch = r.chosen.as_ref().unwrap();
    let all_best = r
        .rounds
        .iter()
        .flat_map(|x| &x.candidates)
        .map(|c| c.relative_error)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(ch.relative_error, all_best);
    // The refined surfaces still find the truth: the response stays within 4σ of the target.
    assert!(ch.relative_error < 4.0 * 0.01 / 3.23205);
    assert!(c.dir.join("rsm-refine2.json").exists());
    assert!(c
        .run_dir("refine2-verify-002")
        .join("summary.json")
        .exists());
}

#[test]
fn an_unreachable_target_is_reported_with_the_reachable_range() {
    let c = campaign("unreachable", "target = 10.0");
    let r = finish(&c, fake_sim::simulate);
    assert!(!r.within_tolerance);
    let (lo, hi) = r.rounds[0].reachable.unwrap();
    // Eq. (6) over the cube: the maximum is at a corner, about 4.9 kg.
    assert!(hi > 4.5 && hi < 5.3 && lo < 3.0, "[{lo}, {hi}]");
    assert!(
        r.conclusion.contains("outside the range")
            && r.conclusion.contains("nearest")
            && r.conclusion.contains("widen"),
        "{}",
        r.conclusion
    );
    let report = std::fs::read_to_string(c.dir.join("report.md")).unwrap();
    assert!(report.contains("outside the range") && report.contains("out of reach"));
    // The reachable point nearest the target — the model's maximum — is verified, once, and
    // chosen with its honest error.
    let cands = &r.rounds[0].candidates;
    assert_eq!(cands.len(), 1);
    assert!(
        (cands[0].predicted - hi).abs() < 1e-9 * hi,
        "{}",
        cands[0].predicted
    );
    assert!(c.run_dir("verify-001").join("summary.json").exists());
    assert!(!c.run_dir("verify-002").exists());
    let ch = r.chosen.expect("the nearest set is chosen");
    assert_eq!(ch.run, "verify-001");
    assert!((ch.relative_error - (ch.verified - 10.0).abs() / 10.0).abs() < 1e-12);
    assert!(ch.relative_error > 0.4, "{}", ch.relative_error);
}

#[test]
fn a_face_centred_composite_surface_recovers_equation_6() {
    let c = campaign(
        "ccd",
        "target = 3.23205\ncandidates = 2\n[response_surface]\ndesign = \"central-composite\"\nccd_type = \"face\"\ncenter_points = 4",
    );
    let r = finish(&c, fake_sim::simulate);
    let rsm = &r.rounds[0];
    assert_eq!(rsm.runs.len(), 8 + 6 + 4);
    assert!(
        rsm.design.contains("face") || rsm.design.contains("ccd"),
        "{}",
        rsm.design
    );
    for (i, n) in ["C", "E", "G", "C:E", "C:G", "E:G", "C^2", "E^2", "G^2"]
        .iter()
        .enumerate()
    {
        let b = rsm.terms.iter().find(|t| t.name == *n).unwrap().coefficient;
        assert!((b - EQ6[i + 1]).abs() < 0.02, "{n}: {b} vs {}", EQ6[i + 1]);
    }
    assert!(r.within_tolerance);
}

/// A response of G alone (slope 0.5 kg per coded unit) plus N(0, 0.01²) noise seeded by the run.
fn only_g(dir: &Path) -> Result<(), String> {
    let doc: toml::Value =
        toml::from_str(&std::fs::read_to_string(dir.join("scenario.toml")).unwrap()).unwrap();
    let g = doc["interactions"]["soil-soil"]["surface_energy"]
        .as_float()
        .unwrap();
    let seed = doc["seed"].as_integer().unwrap() as u64;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let noise: f64 = (0..12).map(|_| rng.gen::<f64>()).sum::<f64>() - 6.0; // ≈ N(0, 1)
    let y = 3.0 + 0.5 * (g - 75.0) / 25.0 + 0.01 * noise;
    std::fs::write(
        dir.join("summary.json"),
        format!("{{\"responses\": {{\"adhered_mass_kg\": {y}}}}}"),
    )
    .map_err(|e| e.to_string())
}

#[test]
fn too_few_significant_factors_are_filled_up_by_p_value() {
    let c = campaign("fill", "target = 3.1\ncandidates = 1\ntolerance = 0.05");
    let r = finish(&c, only_g);
    let s = &r.screening;
    eprintln!(
        "significant {:?}, carried {:?}, note {:?}",
        s.significant, s.surface_factors, s.note
    );
    assert!(s.significant.contains(&"G".to_string()), "{:?}", s.terms);
    assert_eq!(s.surface_factors.len(), 3);
    assert!(s.surface_factors.contains(&"G".to_string()));
    if s.significant.len() < 3 {
        let note = s.note.as_ref().unwrap();
        assert!(note.contains("needs at least 3"), "{note}");
        // The added ones are those with the smallest p among the rest.
        let mut rest: Vec<_> = s
            .terms
            .iter()
            .filter(|t| !s.significant.contains(&t.name))
            .collect();
        rest.sort_by(|a, b| a.p_value.unwrap().total_cmp(&b.p_value.unwrap()));
        for t in &rest[..3 - s.significant.len()] {
            assert!(
                s.surface_factors.contains(&t.name),
                "{} has p {:?}",
                t.name,
                t.p_value
            );
        }
    }
    // The surface sees G's slope: coefficient 0.5 kg per coded unit.
    let g = r.rounds[0]
        .terms
        .iter()
        .find(|t| t.name == "G")
        .unwrap()
        .coefficient;
    assert!((g - 0.5).abs() < 0.02, "{g}");
    assert!(r.within_tolerance);
}

fn constant(dir: &Path) -> Result<(), String> {
    std::fs::write(
        dir.join("summary.json"),
        r#"{"responses": {"adhered_mass_kg": 3.0}}"#,
    )
    .map_err(|e| e.to_string())
}

#[test]
fn a_constant_response_stops_the_campaign_with_a_clear_error() {
    let c = campaign("constant", "target = 3.1");
    let mut ex = InProcessExecutor { run: constant };
    let e = c
        .advance(Some(&mut ex), &AdvanceOptions::default())
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        e.is_input()
            && msg.contains("screening analysis")
            && msg.contains("adhered_mass_kg")
            && msg.contains("constant"),
        "{msg}"
    );
    let st = c.state().unwrap();
    assert_eq!(
        (st.status.as_str(), st.stage.as_str()),
        ("error", "screening")
    );
    // Status still lists the finished runs.
    let stages = c.status().unwrap();
    assert_eq!(stages.len(), 1);
    assert!(stages[0]
        .1
        .iter()
        .all(|s| matches!(s, tilth_campaign::RunState::Done(y) if *y == 3.0)));
}

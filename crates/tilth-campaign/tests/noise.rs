//! The noise stage, replicated screening, a twin target, replicated verification and the
//! at-rest flags, end to end against the test double (paper Eq. (6) in the coded C, E, G plus
//! seeded Gaussian noise, here σ = 0.15 kg, CV ≈ 4.6 % at the centre). Every number the
//! campaign reports is recomputed here from the runs' responses.

use statrs::distribution::{ContinuousCDF, StudentsT};
use std::path::Path;
use tilth_campaign::fake_sim;
use tilth_campaign::{
    AdvanceOptions, Campaign, CampaignConfig, CampaignResult, InProcessExecutor, Outcome,
};

mod common;
use common::{factor_tables, invocations, tmp, PAPER_FACTORS};

fn setup(dir: &Path, head: &str, noise_sd: f64) -> Campaign {
    let base =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/base.toml"))
            .unwrap()
            .replace("noise_sd = 0.01", &format!("noise_sd = {noise_sd}"));
    std::fs::write(dir.join("base.toml"), base).unwrap();
    let text = format!(
        "name = \"noise\"\nbase_scenario = \"base.toml\"\n{head}\n{}",
        factor_tables(&PAPER_FACTORS)
    );
    std::fs::write(dir.join("campaign.toml"), text).unwrap();
    Campaign::create(&dir.join("campaign.toml"), &dir.join("c")).unwrap()
}

fn finish(c: &Campaign) -> CampaignResult {
    let mut ex = InProcessExecutor {
        run: fake_sim::simulate,
    };
    match c
        .advance(Some(&mut ex), &AdvanceOptions::default())
        .unwrap()
    {
        Outcome::Finished(r) => *r,
        o => panic!("not finished: {o:?}"),
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn sd(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// The t interval of the mean of `v`, computed here.
fn t_interval(v: &[f64], conf: f64) -> (f64, f64) {
    let n = v.len() as f64;
    let t = StudentsT::new(0.0, 1.0, n - 1.0)
        .unwrap()
        .inverse_cdf(0.5 + 0.5 * conf);
    let h = t * sd(v) / n.sqrt();
    (mean(v) - h, mean(v) + h)
}

const HEAD: &str = "target = { twin = { C = 0.09, E = 0.81, G = 61.55 }, replicates = 5 }\n\
candidates = 4\ntolerance = 0.05\n\
[noise]\nreplicates = 5\npower = 0.8\ndetectable_effect = 0.08\nmax_replicates = 4\n\
[verification]\nreplicates = 3\nconfidence = 0.95\n";

#[test]
fn a_noisy_twin_campaign_measures_its_noise_sizes_its_screening_and_verifies_with_intervals() {
    let d = tmp("noise-e2e");
    let c = setup(&d, HEAD, 0.15);
    // Two runs are read while soil still moves: the test double says so in their summaries.
    std::fs::write(
        c.dir.join("fake-restless.txt"),
        "screening-002\nverify-001\n",
    )
    .unwrap();
    // The plan names the stages before the screening.
    let plan = tilth_campaign::plan::plan_text(&c.cfg, &d.join("campaign.toml")).unwrap();
    assert!(
        plan.contains("Stage 0, noise: 5 runs at the centre point"),
        "{plan}"
    );
    assert!(
        plan.contains("Target: 5 runs at the known parameters"),
        "{plan}"
    );
    assert!(
        plan.contains("every run 1 to 4 times as the noise stage chooses"),
        "{plan}"
    );
    let r = finish(&c);

    // Noise stage: 5 centre-point runs; σ̂ and the mean are those of their responses.
    let n = r.noise.as_ref().expect("noise stage");
    let y: Vec<f64> = n.runs.iter().map(|x| x.response).collect();
    assert_eq!(y.len(), 5);
    assert!(n.runs.iter().all(|x| x.coded.iter().all(|c| *c == 0.0)));
    assert!((n.mean - mean(&y)).abs() < 1e-12 && (n.std_dev - sd(&y)).abs() < 1e-12);
    assert!((n.cv_percent - 100.0 * sd(&y) / mean(&y)).abs() < 1e-9);
    // The replicates: the smallest r whose power for 8 % of the centre mean reaches 80 %
    // (the power itself is checked against a Monte Carlo in tilth-doe's tests/power.rs).
    eprintln!("noise: {}", n.statement);
    let r_chosen = n.replicates;
    let line = |k: usize| n.table.iter().find(|l| l.replicates == k).unwrap();
    assert!(line(r_chosen).power.unwrap() >= 0.8);
    assert!((1..r_chosen).all(|k| line(k).power.unwrap() < 0.8));
    assert!(r_chosen > 1, "σ = 0.15 kg must need replicates: {n:#?}");
    assert_eq!(n.resolved, Some(true));
    assert!((n.stated_effect_abs.unwrap() - 0.08 * mean(&y)).abs() < 1e-12);
    eprintln!("noise: {}", n.statement);

    // Screening: 12 × r runs in blocks; the replicates are pure error, the dummies lack of fit.
    let s = &r.screening;
    assert_eq!(s.replicates, r_chosen);
    assert_eq!(s.runs.len(), 12 * r_chosen);
    assert_eq!(s.runs[0].coded, s.runs[12].coded);
    let row = |name: &str| s.anova.iter().find(|l| l.source == name).unwrap();
    assert_eq!(row("Pure error").df, 12 * (r_chosen - 1));
    assert_eq!(row("Lack of fit").df, 3);
    for f in ["C", "E", "G"] {
        assert!(
            s.significant.contains(&f.to_string()),
            "{:?}",
            s.significant
        );
    }

    // Twin target: the mean of 5 runs at the known parameters, with its t interval.
    let t = r.target_detail.as_ref().unwrap();
    assert_eq!(t.kind, "twin");
    let ty: Vec<f64> = t.runs.iter().map(|x| x.response).collect();
    assert_eq!(ty.len(), 5);
    assert!((r.target - mean(&ty)).abs() < 1e-12);
    let (lo, hi) = t_interval(&ty, 0.95);
    let iv = t.interval.as_ref().unwrap();
    assert!((iv.low - lo).abs() < 1e-9 && (iv.high - hi).abs() < 1e-9);
    let c_val = t.parameters.iter().find(|p| p.name == "C").unwrap().value;
    assert_eq!(c_val, 0.09);
    assert!(t.runs.iter().all(|x| (x.values[2] - 0.09).abs() < 1e-12));

    // Verification: 3 runs per candidate, their mean, its t interval, target inside or not.
    let round = &r.rounds[0];
    assert_eq!(round.candidates.len(), 4);
    for cand in &round.candidates {
        assert_eq!(cand.values.len(), 3);
        assert!((cand.verified - mean(&cand.values)).abs() < 1e-12);
        let (lo, hi) = t_interval(&cand.values, 0.95);
        let iv = cand.interval.as_ref().unwrap();
        assert!((iv.low - lo).abs() < 1e-9 && (iv.high - hi).abs() < 1e-9);
        assert_eq!(
            cand.target_in_interval,
            Some(lo <= r.target && r.target <= hi)
        );
        assert!(
            (cand.relative_error - (mean(&cand.values) - r.target).abs() / r.target).abs() < 1e-12
        );
        let p = cand.prediction.as_ref().unwrap();
        assert_eq!(p.replicates, 3);
        assert!(p.pi_low < cand.predicted && cand.predicted < p.pi_high);
    }
    // Candidates spread over the solution set.
    let sp = round.candidate_spacing.unwrap();
    assert!(sp > 0.3, "candidates {sp} apart");
    // The twin's known parameters relative to the solution set.
    let tw = round.twin.as_ref().expect("twin location");
    assert!(tw.inside_box && tw.held_elsewhere.is_empty());
    // In coded units of the round: C, E, G at their known values, any other varied factor at
    // its middle level (the twin does not name it). (With σ = 0.15 kg and the interactions of
    // Eq. (6) partly aliased with every main effect of the PB-12 design, the screening may
    // carry more than C, E and G; the location does not depend on which.)
    let known: Vec<f64> = round
        .ranges
        .iter()
        .map(|f| match f.name.as_str() {
            "C" => (0.09 - 0.21) / 0.2,
            "E" => (0.81 - 0.6) / 0.5,
            "G" => (61.55 - 75.0) / 25.0,
            _ => 0.0,
        })
        .collect();
    for (a, b) in tw.coded.iter().zip(&known) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    assert_eq!(tw.in_solution_set, tw.relative_deviation.abs() <= 0.05);
    let nearest = round
        .candidates
        .iter()
        .map(|c| {
            c.coded
                .iter()
                .zip(&known)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!((tw.nearest_candidate_distance.unwrap() - nearest).abs() < 1e-12);
    eprintln!("twin: {tw:?}");

    // The chosen set carries its interval; the flagged runs are named.
    let ch = r.chosen.as_ref().unwrap();
    assert_eq!(ch.values.len(), 3);
    assert!(ch.interval.is_some() && ch.target_in_interval.is_some());
    assert_eq!(r.not_at_rest, ["screening-002", "verify-001"]);
    assert_eq!(s.runs[1].rest.as_ref().map(|x| x.at_rest), Some(false));
    assert_eq!(s.runs[0].rest.as_ref().map(|x| x.at_rest), Some(true));

    // Every run once: 5 noise + 5 target + 12r screening + the surface's + 4 × 3 verification.
    let total = 5 + 5 + 12 * r_chosen + round.runs.len() + 12;
    assert_eq!(invocations(&c).len(), total);
    let md = std::fs::read_to_string(c.dir.join("report.md")).unwrap();
    let html = std::fs::read_to_string(c.dir.join("report.html")).unwrap();
    let sigma = tilth_campaign::report::num(n.std_dev);
    let reps = format!("{r_chosen} replicates of every run");
    for needle in [
        "Noise: replicates at the centre point",
        sigma.as_str(),
        reps.as_str(),
        "Pure error",
        "Twin experiment",
        "Target in CI",
        "95 % CI of the verified mean",
        "Model 95 % PI",
        "At rest",
        "WARNING: 2 run(s) were read while the soil was not at rest",
        "farthest point first",
        "confidence interval",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle}:\n{md}");
        assert!(html.contains(needle), "report.html lacks {needle}");
    }
    assert!(c.dir.join("noise.json").exists());
    // The result file reads back; a second call runs nothing.
    let back: CampaignResult =
        serde_json::from_str(&std::fs::read_to_string(c.dir.join("result.json")).unwrap()).unwrap();
    assert_eq!(back, r);
    let again = finish(&c);
    assert_eq!(again, r);
    assert_eq!(invocations(&c).len(), total);
}

#[test]
fn an_effect_the_design_cannot_resolve_is_said_plainly() {
    let d = tmp("noise-unresolved");
    // σ = 0.3 kg, an effect of 2 % of the centre mean, at most 2 replicates: out of reach.
    let head = "target = 3.23205\ncandidates = 1\n[noise]\nreplicates = 4\ndetectable_effect = 0.02\nmax_replicates = 2\n";
    let c = setup(&d, head, 0.3);
    let plan = tilth_campaign::plan::plan_text(&c.cfg, &d.join("campaign.toml")).unwrap();
    assert!(
        plan.contains("the design cannot resolve the stated effect"),
        "{plan}"
    );
    let r = finish(&c);
    let n = r.noise.as_ref().unwrap();
    assert_eq!((n.resolved, n.replicates), (Some(false), 2));
    assert!(n.power_at_choice.unwrap() < 0.8);
    assert!(n.statement.contains("CANNOT resolve"), "{}", n.statement);
    let md = std::fs::read_to_string(c.dir.join("report.md")).unwrap();
    assert!(md.contains("CANNOT resolve the stated effect"), "{md}");
    // The single verification run's interval comes from the noise stage's σ (3 df).
    let cand = &r.rounds[0].candidates[0];
    let iv = cand.interval.as_ref().unwrap();
    assert_eq!(iv.df, 3);
    let t = StudentsT::new(0.0, 1.0, 3.0).unwrap().inverse_cdf(0.975);
    assert!((iv.high - iv.low - 2.0 * t * n.std_dev).abs() < 1e-9);
    // Same campaign, same seeds, another directory: the same result to the last bit.
    let d2 = tmp("noise-unresolved-again");
    let again = finish(&setup(&d2, head, 0.3));
    assert_eq!(again, r);
}

#[test]
fn new_campaign_fields_are_checked() {
    let factors = factor_tables(&PAPER_FACTORS);
    let cases: &[(&str, &[&str])] = &[
        ("target = { twin = { Z = 1.0 } }", &["target.twin.Z", "a factor of the campaign"]),
        ("target = { twin = { C = 0.9 } }", &["target.twin.C", "[0.01, 0.41]"]),
        ("target = { twin = { C = 0.1 }, replicates = 0 }", &["target.replicates", "1 to 50"]),
        ("target = { mean = 3.2, sd = 0.1, n = 1 }", &["target.n"]),
        ("target = { mean = 3.2, sd = -0.1, n = 4 }", &["target.sd"]),
        ("target = [3.2]", &["target", "2 or more"]),
        ("target = 3.2\n[noise]\nreplicates = 1", &["noise.replicates", "2 to 50"]),
        ("target = 3.2\n[noise]\nreplicates = 5\npower = 0.01", &["noise.power", "(screening.alpha = 0.05, 1)"]),
        ("target = 3.2\n[noise]\ndetectable_effect = 0.1", &["noise.detectable_effect", "noise.replicates"]),
        ("target = 3.2\n[noise]\nreplicates = 3\ndetectable_effect = -1", &["noise.detectable_effect", "(0, 10]"]),
        (
            "target = 3.2\n[screening]\nreplicates = 2\n[noise]\nreplicates = 3\ndetectable_effect = 0.1",
            &["screening.replicates", "noise stage chooses"],
        ),
        ("target = 3.2\n[noise]\nreplicates = 3\nmax_replicates = 0", &["noise.max_replicates", "1 to 20"]),
        ("target = 3.2\n[verification]\nreplicates = 0", &["verification.replicates", "1 to 20"]),
        ("target = 3.2\n[verification]\nconfidence = 1.0", &["verification.confidence"]),
        ("target = 3.2\n[verification]\nrepeats = 2", &["unknown field", "repeats"]),
        ("target = 3.2\n[response_surface]\nreplicates = 11", &["response_surface.replicates", "1 to 10"]),
    ];
    for (head, needles) in cases {
        let text = format!("base_scenario = \"b.toml\"\n{head}\n{factors}");
        let e = CampaignConfig::from_toml_str(&text, Path::new("c.toml")).unwrap_err();
        assert!(e.is_input(), "{head}: {e}");
        let msg = e.to_string();
        for n in *needles {
            assert!(msg.contains(n), "`{head}`: message `{msg}` lacks `{n}`");
        }
    }
    // Good ones load.
    for head in [
        "target = { mean = 3.2, sd = 0.1, n = 5 }",
        "target = [3.1, 3.3, 3.2]",
        "target = { twin = { C = 0.09 } }\n[noise]\nreplicates = 5\ndetectable_effect = 0.1",
    ] {
        let text = format!("base_scenario = \"b.toml\"\n{head}\n{factors}");
        CampaignConfig::from_toml_str(&text, Path::new("c.toml"))
            .unwrap_or_else(|e| panic!("{head}: {e}"));
    }
}

//! End-to-end campaigns against the test double `tilth-fake-sim` (paper Eq. (6) in the coded
//! C, E, G of Table 2, plus seeded Gaussian noise of σ = 0.01 kg; the other 5 factors have no
//! effect). The truth is known, so the pipeline is checked against it: the screening must find
//! exactly C, E and G, the response surface must recover Eq. (6)'s coefficients, and the
//! verified solution must hit the target.

use std::path::{Path, PathBuf};
use tilth_campaign::fake_sim::{self, EQ6};
use tilth_campaign::{
    AdvanceOptions, Campaign, CampaignResult, InProcessExecutor, LocalExecutor, Outcome, RunState,
    SlurmExecutor,
};

mod common;
use common::{factor_tables, invocations, local, tmp, PAPER_FACTORS};

const FAKE: &str = env!("CARGO_BIN_EXE_tilth-fake-sim");

/// The paper's eight factors (Table 2), target 3.23205 kg (§3.1.4).
fn campaign_toml(extra: &str) -> String {
    let mut s = format!(
        "name = \"paper-fake\"\nbase_scenario = \"base.toml\"\nresponse = \"adhered_mass_kg\"\ntarget = 3.23205\n\
         candidates = 3\ntolerance = 0.02\n{extra}\n"
    );
    s += &factor_tables(&PAPER_FACTORS);
    s
}

fn local_executor() -> String {
    format!("[executor]\nkind = \"local\"\nparallel = 2\ncommand = [\"{FAKE}\", \"{{dir}}\"]\n")
}

/// A campaign directory `dir/c` made from a campaign file written into `dir`.
fn setup(dir: &Path, extra: &str) -> Campaign {
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/base.toml"),
        dir.join("base.toml"),
    )
    .unwrap();
    std::fs::write(dir.join("campaign.toml"), campaign_toml(extra)).unwrap();
    Campaign::create(&dir.join("campaign.toml"), &dir.join("c")).unwrap()
}

fn finished(o: Outcome) -> CampaignResult {
    match o {
        Outcome::Finished(r) => *r,
        other => panic!("campaign did not finish: {other:?}"),
    }
}

fn read_result(c: &Campaign) -> CampaignResult {
    serde_json::from_str(&std::fs::read_to_string(c.dir.join("result.json")).unwrap()).unwrap()
}

#[test]
fn end_to_end_campaign_recovers_the_known_truth() {
    let d = tmp("e2e");
    let c = setup(&d, &local_executor());
    let mut ex = local(&c);
    let r = finished(
        c.advance(Some(&mut ex), &AdvanceOptions::default())
            .unwrap(),
    );

    // Screening: exactly the three factors with real effects.
    let mut sig = r.screening.significant.clone();
    sig.sort();
    assert_eq!(
        sig,
        ["C", "E", "G"],
        "screening terms: {:#?}",
        r.screening.terms
    );
    assert_eq!(r.screening.surface_factors, ["C", "E", "G"]);
    // PB main effects of the truth: 2·b for C, E, G (squares are constant at ±1 and do not
    // bias them; the interactions are partially aliased, |bias| ≤ 2·Σ|bᵢⱼ|/3 = 0.105).
    let eff = |n: &str| {
        r.screening
            .terms
            .iter()
            .find(|t| t.name == n)
            .unwrap()
            .effect
    };
    for (n, b) in [("C", EQ6[1]), ("E", EQ6[2]), ("G", EQ6[3])] {
        assert!(
            (eff(n) - 2.0 * b).abs() < 0.11,
            "effect {n} = {} vs 2b = {}",
            eff(n),
            2.0 * b
        );
    }

    // Response surface: 17 BBD runs, the quadratic recovers Eq. (6) term by term.
    let rsm = &r.rounds[0];
    assert_eq!(rsm.runs.len(), 17);
    assert_eq!(
        rsm.held.iter().map(|h| h.name.as_str()).collect::<Vec<_>>(),
        ["A", "B", "D", "F", "H"]
    );
    let names = ["C", "E", "G", "C:E", "C:G", "E:G", "C^2", "E^2", "G^2"];
    assert!(
        (rsm.intercept - EQ6[0]).abs() < 0.02,
        "intercept {}",
        rsm.intercept
    );
    let mut worst: f64 = 0.0;
    for (i, n) in names.iter().enumerate() {
        let t = rsm
            .terms
            .iter()
            .find(|t| t.name == *n)
            .unwrap_or_else(|| panic!("term {n}"));
        let err = (t.coefficient - EQ6[i + 1]).abs();
        worst = worst.max(err);
        // σ = 0.01 kg: the coefficient standard errors are 0.0035 (linear) to 0.005 (2FI, squares).
        assert!(err < 0.02, "term {n}: {} vs {}", t.coefficient, EQ6[i + 1]);
    }
    eprintln!(
        "largest coefficient error {worst:.4} kg; R² = {:.5}",
        rsm.stats.r_squared
    );
    assert!(rsm.stats.r_squared > 0.999);

    // Candidates hit the target in the model, and the chosen one in verification.
    assert_eq!(rsm.candidates.len(), 3);
    for cand in &rsm.candidates {
        assert!((cand.predicted - 3.23205).abs() < 1e-6);
        // The truth at the candidate (noise-free) is within a few σ of the target.
        let x = [cand.coded[0], cand.coded[1], cand.coded[2]];
        assert!(
            (fake_sim::truth(x) - 3.23205).abs() < 0.05,
            "truth at {x:?} = {}",
            fake_sim::truth(x)
        );
    }
    let ch = r.chosen.as_ref().unwrap();
    assert!(
        r.within_tolerance && ch.relative_error < 0.02,
        "relative error {}",
        ch.relative_error
    );
    let best = rsm
        .candidates
        .iter()
        .map(|c| c.relative_error)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(ch.relative_error, best);
    eprintln!(
        "chosen {:?}: verified {} kg, relative error {:.3} %",
        ch.parameters,
        ch.verified,
        100.0 * ch.relative_error
    );
    // Held factors are reported at their middle level.
    let a = ch.parameters.iter().find(|p| p.name == "A").unwrap();
    assert!((a.value - 0.45).abs() < 1e-12);

    // Every run ran exactly once: 12 + 17 + 3.
    assert_eq!(invocations(&c).len(), 32);
    // result.json holds the same numbers; the report files exist and show them.
    assert_eq!(read_result(&c), r);
    let md = std::fs::read_to_string(c.dir.join("report.md")).unwrap();
    let html = std::fs::read_to_string(c.dir.join("report.html")).unwrap();
    let err_text = format!("{:.2} %", 100.0 * ch.relative_error);
    for needle in [
        "Screening (plackett-burman-12",
        "Pareto",
        "ANOVA",
        "Lack of fit",
        "Chosen parameters",
        err_text.as_str(),
        &ch.run,
    ] {
        assert!(md.contains(needle), "report.md lacks {needle}");
        assert!(html.contains(needle), "report.html lacks {needle}");
    }
    assert!(md.contains(&rsm.equation_actual) && !rsm.equation_actual.is_empty());
    // 1 Pareto + 1 predicted-vs-actual + 3 contours + 1 time series, all embedded.
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 6);
    assert!(c.dir.join("screening.json").exists() && c.dir.join("rsm.json").exists());
    let state = c.state().unwrap();
    assert_eq!(state.status, "finished");

    // A second call finds everything done and runs nothing.
    let again = finished(
        c.advance(Some(&mut ex), &AdvanceOptions::default())
            .unwrap(),
    );
    assert_eq!(again, r);
    assert_eq!(invocations(&c).len(), 32);
}

#[test]
fn a_killed_campaign_resumes_without_rerunning_and_gives_the_same_result() {
    let d1 = tmp("whole");
    let whole = setup(&d1, "");
    let mut ex = InProcessExecutor {
        run: fake_sim::simulate,
    };
    let r_whole = finished(
        whole
            .advance(Some(&mut ex), &AdvanceOptions::default())
            .unwrap(),
    );

    let d2 = tmp("killed");
    let c = setup(&d2, "");
    let mut calls = 0;
    let mut outcome;
    // Stop after 5 runs, then 11 (inside the response surface), then 9, … as if killed.
    for k in [5, 11, 9, 4, 100] {
        outcome = c
            .advance(
                Some(&mut ex),
                &AdvanceOptions {
                    max_runs: Some(k),
                    ..Default::default()
                },
            )
            .unwrap();
        calls += 1;
        if let Outcome::Finished(r) = outcome {
            assert_eq!(*r, r_whole);
            break;
        }
        assert!(matches!(outcome, Outcome::Waiting { .. }), "{outcome:?}");
        assert_eq!(c.state().unwrap().status, "waiting");
    }
    assert_eq!(calls, 5);
    let inv = invocations(&c);
    let mut uniq = inv.clone();
    uniq.sort();
    uniq.dedup();
    assert_eq!(inv.len(), uniq.len(), "a run was executed twice: {inv:?}");
    assert_eq!(inv.len(), 12 + 17 + 3);
    // Byte-identical outputs.
    for f in ["result.json", "report.md", "screening.json", "rsm.json"] {
        assert_eq!(
            std::fs::read(whole.dir.join(f)).unwrap(),
            std::fs::read(c.dir.join(f)).unwrap(),
            "{f} differs"
        );
    }
    // A killed run (scenario written, no summary, no exit status) is pending and will run.
    std::fs::remove_file(c.run_dir("rsm-004").join("summary.json")).unwrap();
    std::fs::remove_file(c.run_dir("rsm-004").join("status.json")).unwrap();
    assert_eq!(
        tilth_campaign::rundir::run_state(&c.run_dir("rsm-004"), "adhered_mass_kg"),
        RunState::Pending
    );
    let r = finished(
        c.advance(Some(&mut ex), &AdvanceOptions::default())
            .unwrap(),
    );
    assert_eq!(r, r_whole);
    assert_eq!(invocations(&c).len(), 33);
}

#[test]
fn a_failed_run_is_reported_with_its_log_and_retried_alone() {
    let d = tmp("failed");
    let c = setup(&d, &local_executor());
    std::fs::write(c.dir.join("fake-fail.txt"), "screening-004\n").unwrap();
    let mut ex = local(&c);
    let o = c
        .advance(Some(&mut ex), &AdvanceOptions::default())
        .unwrap();
    let Outcome::Failed { stage, failed } = o else {
        panic!("expected a failure: {o:?}")
    };
    assert_eq!(stage, "screening");
    assert_eq!(failed.len(), 1);
    assert_eq!(failed[0].name, "screening-004");
    assert!(
        failed[0].reason.contains("status 1"),
        "{}",
        failed[0].reason
    );
    assert_eq!(failed[0].log, c.run_dir("screening-004").join("log.txt"));
    let log = std::fs::read_to_string(&failed[0].log).unwrap();
    assert!(log.contains("fake failure of screening-004"), "{log}");
    let state = c.state().unwrap();
    assert_eq!(state.status, "failed");
    assert!(
        state.message.contains("screening-004") && state.message.contains("log.txt"),
        "{}",
        state.message
    );
    // The other 11 ran; a second advance does not retry the failure by itself.
    assert_eq!(invocations(&c).len(), 12);
    assert!(matches!(
        c.advance(Some(&mut ex), &AdvanceOptions::default())
            .unwrap(),
        Outcome::Failed { .. }
    ));
    assert_eq!(invocations(&c).len(), 12);
    // Fixed: `run-one` retries that run alone.
    std::fs::remove_file(c.dir.join("fake-fail.txt")).unwrap();
    let st = c.run_one("screening", 4, &mut ex, false).unwrap();
    assert!(matches!(st, RunState::Done(_)), "{st:?}");
    assert_eq!(
        invocations(&c),
        [&invocations(&c)[..12], &["screening-004".to_string()]].concat()
    );
    // A finished run is not run again by run-one (without force).
    c.run_one("screening", 4, &mut ex, false).unwrap();
    assert_eq!(invocations(&c).len(), 13);
    let r = finished(
        c.advance(Some(&mut ex), &AdvanceOptions::default())
            .unwrap(),
    );
    assert!(r.within_tolerance);
    assert_eq!(invocations(&c).len(), 13 + 17 + 3);
    // Unknown stage or index: the message lists what exists.
    let e = c.run_one("rsn", 1, &mut ex, false).unwrap_err().to_string();
    assert!(
        e.contains("stage") && e.contains("screening, rsm, verify"),
        "{e}"
    );
    let e = c
        .run_one("rsm", 18, &mut ex, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("1 to 17"), "{e}");
}

#[test]
fn slurm_job_arrays_cover_the_pending_runs_and_gather_moves_on() {
    let d = tmp("slurm");
    let extra = format!(
        "[executor]\nkind = \"slurm\"\npartition = \"compute\"\ntime_limit = \"04:00:00\"\nthreads_per_run = 8\n\
         max_concurrent = 6\nextra_lines = [\"#SBATCH --mem=16G\"]\ncommand = [\"{FAKE}\", \"{{dir}}\"]\n"
    );
    let c = setup(&d, &extra);
    let dir = std::fs::canonicalize(&c.dir).unwrap();
    let mut slurm = SlurmExecutor {
        spec: c.cfg.executor.clone(),
        name: c.cfg.name.clone(),
        campaign_dir: dir.clone(),
        exe: PathBuf::from("/opt/tilth/bin/tilth"),
        submit: false,
    };
    let o = c
        .advance(Some(&mut slurm), &AdvanceOptions::default())
        .unwrap();
    let Outcome::Waiting {
        stage,
        pending,
        message,
    } = o
    else {
        panic!("{o:?}")
    };
    assert_eq!(stage, "screening");
    assert_eq!(pending.len(), 12);
    assert!(
        message.contains("sbatch") && message.contains("gather"),
        "{message}"
    );
    let script = std::fs::read_to_string(c.dir.join("runs/screening.sbatch")).unwrap();
    let d = dir.to_string_lossy();
    for line in [
        "#!/bin/bash",
        "#SBATCH --job-name=tilth-paper-fake-screening",
        "#SBATCH --array=1-12%6",
        "#SBATCH --cpus-per-task=8",
        "#SBATCH --partition=compute",
        "#SBATCH --time=04:00:00",
        "#SBATCH --mem=16G",
        &format!("#SBATCH --output={d}/runs/slurm-screening-%A_%a.out"),
        &format!("exec /opt/tilth/bin/tilth calibrate run-one {d} --stage screening --index \"$SLURM_ARRAY_TASK_ID\""),
    ] {
        assert!(script.lines().any(|l| l == line), "script lacks `{line}`:\n{script}");
    }
    // The array tasks: each runs one simulation with the campaign's command.
    let mut task = LocalExecutor::from_spec(&c.cfg.executor, PathBuf::from("/opt/tilth/bin/tilth"));
    assert_eq!(task.threads, 8);
    for i in 1..=12 {
        c.run_one("screening", i, &mut task, false).unwrap();
    }
    // Gather: analyse the screening, prepare the response surface, write its array.
    let o = c
        .advance(Some(&mut slurm), &AdvanceOptions::default())
        .unwrap();
    assert!(
        matches!(&o, Outcome::Waiting { stage, pending, .. } if stage == "rsm" && pending.len() == 17),
        "{o:?}"
    );
    assert!(std::fs::read_to_string(c.dir.join("runs/rsm.sbatch"))
        .unwrap()
        .contains("#SBATCH --array=1-17%6\n"));
    // Some tasks finished: the next script covers only the others.
    for i in [1, 2, 3, 4, 5, 9] {
        c.run_one("rsm", i, &mut task, false).unwrap();
    }
    c.advance(Some(&mut slurm), &AdvanceOptions::default())
        .unwrap();
    let script = std::fs::read_to_string(c.dir.join("runs/rsm.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=6-8,10-17%6\n"), "{script}");
    // Without an executor (status), nothing is written or run.
    let o = c.advance(None, &AdvanceOptions::default()).unwrap();
    assert!(
        matches!(o, Outcome::Waiting { ref pending, .. } if pending.len() == 11),
        "{o:?}"
    );
}

#[test]
fn bad_paths_and_changed_campaigns_are_refused() {
    let d = tmp("bad");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/base.toml"),
        d.join("base.toml"),
    )
    .unwrap();
    let write = |text: String| {
        std::fs::write(d.join("campaign.toml"), text).unwrap();
        Campaign::create(&d.join("campaign.toml"), &d.join("c"))
    };
    let typo = campaign_toml("").replace("soil-soil.rolling_friction", "soil-soil.roling_friction");
    let e = write(typo).unwrap_err();
    assert!(e.is_input());
    let e = e.to_string();
    assert!(
        e.contains("factors[2].path")
            && e.contains("roling_friction")
            && e.contains("rolling_friction"),
        "{e}"
    );
    let e = write(campaign_toml("[seeds]\nseed_path = \"fake.noise_sd\""))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("seeds.seed_path") && e.contains("integer"),
        "{e}"
    );
    let e = write(campaign_toml("").replace("base.toml", "missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("base_scenario") && e.contains("missing.toml"),
        "{e}"
    );
    // A directory belongs to one campaign.
    write(campaign_toml("")).unwrap();
    let e = write(campaign_toml("").replace("target = 3.23205", "target = 3.3")).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("different campaign file"),
        "{e}"
    );
    assert!(!d.join("nothing").exists());
    let e = Campaign::open(&d.join("nothing")).unwrap_err().to_string();
    assert!(e.contains("campaign.toml"), "{e}");
}

#[test]
fn the_local_executor_accepts_a_relative_campaign_directory() {
    let d = tmp("relative");
    let c = setup(&d, &local_executor());
    // The same directory as a path relative to the test's working directory.
    let cwd = std::env::current_dir().unwrap();
    let up = "../".repeat(cwd.components().count() - 1);
    let rel = PathBuf::from(format!(
        "{up}{}",
        c.dir.to_string_lossy().trim_start_matches('/')
    ));
    assert!(rel.is_relative() && rel.exists(), "{}", rel.display());
    let c = Campaign::open(&rel).unwrap();
    let mut ex = local(&c);
    let st = c.run_one("screening", 1, &mut ex, false).unwrap();
    assert!(matches!(st, RunState::Done(_)), "{st:?}");
}

/// `[tracking]`: a campaign that calibrates the fake's `contact_mass_kg` (= adhered / 4, so it
/// follows `adhered_mass_kg` exactly) reports the correlation over the 12 screening design
/// points as r = 1 with its interval, in result.json and in the report.
#[test]
fn a_tracking_reference_is_correlated_over_the_screening_points() {
    let d = tmp("tracking");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/base.toml"),
        d.join("base.toml"),
    )
    .unwrap();
    let text = campaign_toml(&format!(
        "{}\n[tracking]\nreference = \"adhered_mass_kg\"\n",
        local_executor()
    ))
    .replace(
        "response = \"adhered_mass_kg\"",
        "response = \"contact_mass_kg\"",
    )
    .replace("target = 3.23205", "target = 0.8080125");
    std::fs::write(d.join("campaign.toml"), text).unwrap();
    let c = Campaign::create(&d.join("campaign.toml"), &d.join("c")).unwrap();
    let mut ex = local(&c);
    let r = finished(
        c.advance(Some(&mut ex), &AdvanceOptions::default())
            .unwrap(),
    );
    let t = r.tracking.as_ref().expect("a tracking analysis");
    assert_eq!(t.reference, "adhered_mass_kg");
    assert_eq!(t.points.len(), 12);
    assert_eq!(t.runs, r.screening.runs.len());
    for p in &t.points {
        assert!((p.response - 0.25 * p.reference).abs() < 1e-12 * p.reference);
    }
    assert!(t.pearson > 1.0 - 1e-12 && t.spearman > 1.0 - 1e-12, "{t:?}");
    assert!(t.pearson_low > 0.99, "{t:?}");
    assert_eq!(read_result(&c).tracking.as_ref(), Some(t));
    let md = std::fs::read_to_string(c.dir.join("report.md")).unwrap();
    assert!(
        md.contains("Does `contact_mass_kg` track `adhered_mass_kg`?") && md.contains("follows"),
        "{md}"
    );
    // and a reference equal to the response is refused, naming the field
    let bad = campaign_toml("[tracking]\nreference = \"adhered_mass_kg\"\n");
    std::fs::write(d.join("bad.toml"), bad).unwrap();
    let e = match Campaign::create(&d.join("bad.toml"), &d.join("bad")) {
        Ok(_) => panic!("a tracking reference equal to the response must be refused"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("tracking.reference"), "{e}");
}

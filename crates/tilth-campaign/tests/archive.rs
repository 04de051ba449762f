//! `tilth calibrate archive` (crate::archive), against the test double `tilth-fake-sim`: a
//! campaign stopped part-way is archived without its checkpoints, its shared bed and its
//! unfinished runs; the original is lost; the archive put back at the campaign's path resumes:
//! the bed is made again, no done run runs again, the run that was not done runs, and the
//! result is byte for byte an uninterrupted campaign's.

use std::path::Path;
use tilth_campaign::archive::{archive, RUN_FILES};
use tilth_campaign::{AdvanceOptions, Campaign, Outcome};

mod common;
use common::{invocations, local, shared_bed_setup, tmp};

fn setup(d: &Path) -> Campaign {
    shared_bed_setup(d, "auto", "").unwrap()
}

/// Every file under `dir`, relative, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in std::fs::read_dir(&p).unwrap() {
            let q = e.unwrap().path();
            if q.is_dir() {
                stack.push(q);
            } else {
                out.push(q.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    out.sort();
    out
}

#[test]
fn an_archived_campaign_put_back_resumes_without_rerunning_and_gives_the_same_result() {
    // the reference: one uninterrupted campaign
    let d0 = tmp("archive-whole");
    let whole = setup(&d0);
    let o = whole
        .advance(Some(&mut local(&whole)), &AdvanceOptions::default())
        .unwrap();
    assert!(matches!(o, Outcome::Finished(_)), "{o:?}");

    // the same campaign stopped after the bed and 7 runs; one of them then loses its summary,
    // as a run killed before it finished
    let d = tmp("archive-part");
    let c = setup(&d);
    let opts = AdvanceOptions {
        max_runs: Some(7),
        ..Default::default()
    };
    let o = c.advance(Some(&mut local(&c)), &opts).unwrap();
    assert!(matches!(o, Outcome::Waiting { .. }), "{o:?}");
    assert!(c.dir.join("bed/bed.json").is_file());
    let mut run_names: Vec<String> = std::fs::read_dir(c.dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    run_names.sort();
    // the campaign writes a stage's run directories before it runs them: those not run yet
    // are pending too
    let unfinished = run_names[2].clone();
    std::fs::remove_file(c.run_dir(&unfinished).join("summary.json")).unwrap();
    let (done, pending): (Vec<String>, Vec<String>) = run_names
        .iter()
        .cloned()
        .partition(|n| c.run_dir(n).join("summary.json").is_file());
    assert_eq!(
        done.len(),
        6,
        "7 runs made, one lost its summary: {run_names:?}"
    );
    assert!(pending.contains(&unfinished));
    std::fs::write(c.run_dir(&unfinished).join("checkpoint.json"), "{}").unwrap();
    let before = invocations(&c);

    // archived into a directory that exists and holds something: refused, nothing written
    let out = d.join("kept");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("x"), "x").unwrap();
    let e = archive(&c, &out).unwrap_err().to_string();
    assert!(
        e.contains("--out") && e.contains("does not exist yet"),
        "{e}"
    );
    std::fs::remove_dir_all(&out).unwrap();

    let s = archive(&c, &out).unwrap();
    assert_eq!(s.runs_left_out, pending, "{s:?}");
    assert_eq!(s.runs_kept, done.len());
    let kept = files(&out);
    assert_eq!(s.files, kept.len());
    for f in &kept {
        assert!(
            !f.ends_with("checkpoint.json") && !f.ends_with("bed.json") && !f.ends_with(".lock"),
            "{f} should not be archived"
        );
    }
    for f in ["campaign.toml", "base_scenario.toml", "bed/log.txt"] {
        assert!(kept.iter().any(|k| k == f), "{f} missing from {kept:?}");
    }
    for n in &done {
        for f in ["input.toml", "scenario.toml", "summary.json"] {
            assert!(RUN_FILES.contains(&f));
            let p = format!("runs/{n}/{f}");
            assert!(kept.contains(&p), "{p} missing");
        }
    }
    for n in &pending {
        assert!(
            !kept.iter().any(|k| k.contains(n.as_str())),
            "{n}: {kept:?}"
        );
    }
    assert!(!d.join(".kept.partial").exists());

    // the campaign directory is lost; the archive is put back at its path and resumed
    std::fs::rename(&c.dir, d.join("lost")).unwrap();
    std::fs::rename(&out, &c.dir).unwrap();
    let back = Campaign::open(&c.dir).unwrap();
    let o = back
        .advance(Some(&mut local(&back)), &AdvanceOptions::default())
        .unwrap();
    assert!(matches!(o, Outcome::Finished(_)), "{o:?}");
    let after = invocations(&back);
    assert_eq!(
        after[..before.len()],
        before[..],
        "the log came with the archive"
    );
    let new = &after[before.len()..];
    assert_eq!(
        new.iter().filter(|l| *l == "bed").count(),
        1,
        "the bed is made again, once: {new:?}"
    );
    for n in &done {
        assert!(
            !new.iter().any(|l| l.contains(n.as_str())),
            "done run {n} ran again: {new:?}"
        );
    }
    assert!(
        new.iter().any(|l| l.contains(unfinished.as_str())),
        "the unfinished run runs again: {new:?}"
    );
    for f in ["result.json", "report.md", "screening.json", "rsm.json"] {
        assert_eq!(
            std::fs::read(whole.dir.join(f)).unwrap(),
            std::fs::read(back.dir.join(f)).unwrap(),
            "{f} differs from the uninterrupted campaign's"
        );
    }
}

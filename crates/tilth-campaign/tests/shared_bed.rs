//! The shared soil bed (SPEC §7: "built once and reused by all runs where valid"), against the
//! test double `tilth-fake-sim`, which stands in for `tilth bed make` as well as `tilth run`: the
//! bed is made once, before the first run, every run's scenario loads it by its absolute path,
//! a resumed campaign does not make it again, a failed bed stops the campaign before any run
//! and is made on the next call, and a factor that changes the bed turns sharing off (`auto`) or
//! is refused (`on`).

use tilth_campaign::{AdvanceOptions, Campaign, Outcome};

mod common;
use common::{invocations, local, shared_bed_setup as setup, tmp};

fn run_scenarios(c: &Campaign) -> Vec<(String, toml::Value)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(c.dir.join("runs")).unwrap() {
        let p = e.unwrap().path().join("scenario.toml");
        if let Ok(t) = std::fs::read_to_string(&p) {
            out.push((p.display().to_string(), toml::from_str(&t).unwrap()));
        }
    }
    assert!(!out.is_empty());
    out
}

fn bed_file(doc: &toml::Value) -> Option<String> {
    doc.get("bed")?.get("file")?.as_str().map(String::from)
}

#[test]
fn the_bed_is_made_once_and_every_run_loads_it() {
    let d = tmp("shared-bed-once");
    let c = setup(&d, "auto", "").unwrap();
    let file = c.shared_bed().unwrap().expect("auto shares a bed here");
    assert!(
        file.is_absolute() && file.ends_with("c/bed/bed.json"),
        "{}",
        file.display()
    );
    assert!(!file.exists(), "made by the first advance, not by create");

    // The bed fails: the campaign stops before any run, and says so.
    std::fs::write(c.dir.join("fake-fail.txt"), "bed\n").unwrap();
    let o = c
        .advance(Some(&mut local(&c)), &AdvanceOptions::default())
        .unwrap();
    match &o {
        Outcome::Failed { stage, failed } => {
            assert_eq!(stage, "bed");
            assert!(
                failed[0].reason.contains("shared soil bed"),
                "{}",
                failed[0].reason
            );
        }
        other => panic!("expected the bed to fail: {other:?}"),
    }
    assert_eq!(invocations(&c), ["bed"], "no run started without the bed");
    assert!(!file.exists());

    // Next call: the bed is made, then the runs (3 of them, as if killed).
    std::fs::remove_file(c.dir.join("fake-fail.txt")).unwrap();
    let opts = AdvanceOptions {
        max_runs: Some(3),
        ..Default::default()
    };
    let o = c.advance(Some(&mut local(&c)), &opts).unwrap();
    assert!(matches!(o, Outcome::Waiting { .. }), "{o:?}");
    assert!(file.is_file());
    let log = invocations(&c);
    assert_eq!(log[..2], ["bed", "bed"]);
    assert_eq!(log.len(), 5, "{log:?}");

    // Resumed to the end: the bed is not made again, and every run's scenario loads it.
    let o = c
        .advance(Some(&mut local(&c)), &AdvanceOptions::default())
        .unwrap();
    assert!(matches!(o, Outcome::Finished(_)), "{o:?}");
    let log = invocations(&c);
    assert_eq!(log.iter().filter(|l| *l == "bed").count(), 2, "{log:?}");
    let runs = std::fs::read_dir(c.dir.join("runs")).unwrap().count();
    assert!(runs > 12, "screening and the stages after it: {runs} runs");
    assert_eq!(log.len(), 2 + runs, "each run once: {log:?}");
    let want = file.to_string_lossy().into_owned();
    for (path, doc) in run_scenarios(&c) {
        assert_eq!(bed_file(&doc).as_deref(), Some(want.as_str()), "{path}");
    }
}

#[test]
fn a_factor_that_changes_the_bed_turns_sharing_off_or_is_refused() {
    let height = "\n[[factors]]\nname = \"Z\"\npath = \"bed.height\"\nlow = 0.15\nhigh = 0.25\n";
    // auto: every run makes its own bed.
    let d = tmp("shared-bed-factor-auto");
    let c = setup(&d, "auto", height).unwrap();
    assert_eq!(c.shared_bed().unwrap(), None);
    let opts = AdvanceOptions {
        max_runs: Some(2),
        ..Default::default()
    };
    c.advance(Some(&mut local(&c)), &opts).unwrap();
    assert!(!invocations(&c).iter().any(|l| l == "bed"));
    for (path, doc) in run_scenarios(&c) {
        assert_eq!(bed_file(&doc), None, "{path}");
    }
    // on: an input error that names the field and the factor; nothing is made.
    let d = tmp("shared-bed-factor-on");
    let e = setup(&d, "on", height).unwrap_err();
    assert!(
        e.contains("shared_bed.mode") && e.contains("Z (bed.height)"),
        "{e}"
    );
    // off: no sharing, whatever the factors.
    let d = tmp("shared-bed-off");
    let c = setup(&d, "off", "").unwrap();
    assert_eq!(c.shared_bed().unwrap(), None);
    // A bad mode names the field and the choices.
    let d = tmp("shared-bed-bad-mode");
    let e = setup(&d, "sometimes", "").unwrap_err();
    assert!(
        e.contains("shared_bed.mode") && e.contains("auto, on or off"),
        "{e}"
    );
}

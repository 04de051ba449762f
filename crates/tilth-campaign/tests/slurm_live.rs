//! A campaign through a real Slurm (ignored by default: it needs `sbatch`/`squeue` and a running
//! slurmctld + slurmd + munged; run with `cargo test -p tilth-campaign --test slurm_live --
//! --ignored`). Each stage is submitted as a job array whose tasks call
//! `tilth-fake-sim calibrate run-one DIR --stage S --index $SLURM_ARRAY_TASK_ID` (the stand-in
//! for `tilth calibrate run-one`); after each array the campaign is gathered and the next one
//! submitted, until the campaign finishes. The result must equal that of a local campaign.

use std::path::PathBuf;
use tilth_campaign::{
    fake_sim, AdvanceOptions, Campaign, InProcessExecutor, Outcome, SlurmExecutor,
};

mod common;
use common::{factor_tables, PAPER_FACTORS};

const FAKE: &str = env!("CARGO_BIN_EXE_tilth-fake-sim");

fn make(dir: &std::path::Path, executor: &str) -> Campaign {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/base.toml"),
        dir.join("base.toml"),
    )
    .unwrap();
    let mut s = format!("name = \"live\"\nbase_scenario = \"base.toml\"\ntarget = 3.23205\ncandidates = 3\n{executor}\n");
    let factors: Vec<_> = PAPER_FACTORS
        .into_iter()
        .filter(|f| ["C", "E", "G", "H"].contains(&f.0))
        .collect();
    s += &factor_tables(&factors);
    std::fs::write(dir.join("campaign.toml"), s).unwrap();
    Campaign::create(&dir.join("campaign.toml"), &dir.join("c")).unwrap()
}

fn queue_empty() -> bool {
    let out = std::process::Command::new("squeue")
        .args([
            "-h",
            "-n",
            "tilth-live-screening,tilth-live-rsm,tilth-live-verify",
        ])
        .output()
        .unwrap();
    out.stdout.iter().all(u8::is_ascii_whitespace)
}

#[test]
#[ignore = "needs a running Slurm (sbatch, squeue, slurmctld, slurmd, munged)"]
fn a_campaign_through_slurm_job_arrays() {
    let base =
        std::env::temp_dir().join(format!("tilth-campaign-slurm-live-{}", std::process::id()));
    let exec = format!(
        "[executor]\nkind = \"slurm\"\nmax_concurrent = 2\ncommand = [\"{FAKE}\", \"{{dir}}\"]\n"
    );
    let c = make(&base.join("slurm"), &exec);
    let mut slurm = SlurmExecutor {
        spec: c.cfg.executor.clone(),
        name: c.cfg.name.clone(),
        campaign_dir: std::fs::canonicalize(&c.dir).unwrap(),
        exe: PathBuf::from(FAKE),
        submit: true,
    };
    let mut arrays = 0;
    let result = loop {
        match c
            .advance(Some(&mut slurm), &AdvanceOptions::default())
            .unwrap()
        {
            Outcome::Finished(r) => break *r,
            Outcome::Waiting { message, .. } => {
                assert!(message.contains("job array"), "{message}");
                if message.contains("submitted") {
                    arrays += 1;
                }
                // Wait for the queue to drain (bounded: 600 polls of 0.5 s).
                let mut polls = 0;
                while !queue_empty() {
                    polls += 1;
                    assert!(polls < 600, "the Slurm queue did not drain");
                    std::thread::sleep(std::time::Duration::from_millis(500));
                }
            }
            o => panic!("{o:?}"),
        }
    };
    assert_eq!(arrays, 3, "one array per stage: screening, rsm, verify");
    let local = make(&base.join("local"), "");
    let mut ex = InProcessExecutor {
        run: fake_sim::simulate,
    };
    let Outcome::Finished(r) = local
        .advance(Some(&mut ex), &AdvanceOptions::default())
        .unwrap()
    else {
        panic!()
    };
    assert_eq!(result, *r);
    for stage in ["screening", "rsm", "verify"] {
        assert!(c.dir.join(format!("runs/{stage}.jobid")).exists());
    }
}

//! What the campaign tests share: a fresh scratch directory and the paper's eight factors.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::PathBuf;

/// An empty directory `tilth-campaign-NAME-PID` under the system temp directory.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tilth-campaign-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper's eight factors (Table 2): name, dotted scenario path, low, high.
pub const PAPER_FACTORS: [(&str, &str, f64, f64); 8] = [
    ("A", "interactions.soil-soil.restitution", 0.1, 0.8),
    ("B", "interactions.soil-soil.static_friction", 0.01, 1.0),
    ("C", "interactions.soil-soil.rolling_friction", 0.01, 0.41),
    ("D", "interactions.soil-steel.restitution", 0.05, 0.7),
    ("E", "interactions.soil-steel.static_friction", 0.1, 1.1),
    ("F", "interactions.soil-steel.rolling_friction", 0.05, 0.45),
    ("G", "interactions.soil-soil.surface_energy", 50.0, 100.0),
    (
        "H",
        "interactions.soil-steel.cohesion_energy_density",
        4e5,
        6e5,
    ),
];

/// `[[factors]]` tables of a campaign file for `factors`.
pub fn factor_tables(factors: &[(&str, &str, f64, f64)]) -> String {
    let mut s = String::new();
    for (n, p, lo, hi) in factors {
        s += &format!(
            "\n[[factors]]\nname = \"{n}\"\npath = \"{p}\"\nlow = {lo:?}\nhigh = {hi:?}\n"
        );
    }
    s
}

/// The campaign's local executor; the simulator is the command of the campaign file (the test
/// double), so `{exe}` names nothing that runs.
pub fn local(c: &tilth_campaign::Campaign) -> tilth_campaign::LocalExecutor {
    tilth_campaign::LocalExecutor::from_spec(&c.cfg.executor, PathBuf::from("/nonexistent/tilth"))
}

/// The lines of the test double's `invocations.log` in the campaign directory, in order.
pub fn invocations(c: &tilth_campaign::Campaign) -> Vec<String> {
    std::fs::read_to_string(c.dir.join("invocations.log"))
        .unwrap_or_default()
        .lines()
        .map(String::from)
        .collect()
}

/// A campaign on the test double `tilth-fake-sim` with a shared soil bed (`[shared_bed] mode`,
/// the double standing in for `tilth bed make`) in `d/c`, from a campaign file and a base
/// scenario with a `[bed]` written into `d`; `extra_factor` is appended to the campaign file.
pub fn shared_bed_setup(
    d: &std::path::Path,
    mode: &str,
    extra_factor: &str,
) -> Result<tilth_campaign::Campaign, String> {
    const FAKE: &str = env!("CARGO_BIN_EXE_tilth-fake-sim");
    let base =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/base.toml"))
            .unwrap();
    std::fs::write(
        d.join("base.toml"),
        format!("{base}\n[bed]\nmaterial = \"soil\"\nheight = 0.2\n"),
    )
    .unwrap();
    let mut s = format!(
        "name = \"shared\"\nbase_scenario = \"base.toml\"\ntarget = 3.23205\ncandidates = 2\n\
         [executor]\nkind = \"local\"\nparallel = 2\ncommand = [\"{FAKE}\", \"{{dir}}\"]\n\
         [shared_bed]\nmode = \"{mode}\"\n\
         command = [\"{FAKE}\", \"bed\", \"make\", \"{{scenario}}\", \"--out\", \"{{file}}\"]\n"
    );
    s += &factor_tables(&PAPER_FACTORS);
    s += extra_factor;
    std::fs::write(d.join("campaign.toml"), s).unwrap();
    tilth_campaign::Campaign::create(&d.join("campaign.toml"), &d.join("c"))
        .map_err(|e| e.to_string())
}

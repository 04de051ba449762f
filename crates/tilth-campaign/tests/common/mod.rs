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

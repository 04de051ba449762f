//! Scenarios shipped with tilth (`scenarios/*.toml`), embedded in the binary so that
//! `tilth scenario show NAME` and `tilth run` work from any directory.

/// (name, TOML text) of every shipped scenario.
pub const SHIPPED: &[(&str, &str)] = &[
    ("default", include_str!("../../../scenarios/default.toml")),
    ("tiny", include_str!("../../../scenarios/tiny.toml")),
    ("paper", include_str!("../../../scenarios/paper.toml")),
    ("drop", include_str!("../../../scenarios/drop.toml")),
    (
        "calibration",
        include_str!("../../../scenarios/calibration.toml"),
    ),
];

/// The TOML text of a shipped scenario.
pub fn shipped(name: &str) -> Option<&'static str> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

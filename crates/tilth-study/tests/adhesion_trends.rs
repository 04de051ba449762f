//! The physics trends of issue 4 on the shipped `tiny` scenario (a two-layer soil block on a
//! steel plate, turned over and shaken; see scenarios/tiny.toml):
//! - no cohesion (γ = 0, k = 0): nothing stays on the plate — the block falls at the flip;
//! - more JKR surface energy γ: more soil stays. The particles held to the steel by linear
//!   cohesion hold the layer below through JKR bonds, whose breaking work grows as γ^{4/3}
//!   (pull-off force ∝ γR*, range δc ∝ γ^{1/3}), so the shake that strips the lower layer at
//!   γ = 30 J/m² leaves it at γ = 100 J/m².
//!
//! Each run is deterministic (same input, same output), so the comparison is exact, not
//! statistical.

use std::path::PathBuf;

use tilth_study::patch::set_number;
use tilth_study::run::{run, Observer, Progress, RunOptions};
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

struct Quiet;
impl Observer for Quiet {
    fn message(&mut self, _: &str) {}
    fn progress(&mut self, _: &Progress) {}
}

/// Adhered mass (kg), adhered particle count and particle count at the end of the tiny
/// scenario with surface energy γ (J/m²) and cohesion energy density k (J/m³) set.
fn adhered(gamma: f64, k: f64) -> (f64, u64, f64) {
    let mut doc: toml::Value = toml::from_str(shipped("tiny").unwrap()).unwrap();
    set_number(&mut doc, "interactions.soil-soil.surface_energy", gamma).unwrap();
    set_number(
        &mut doc,
        "interactions.soil-steel.cohesion_energy_density",
        k,
    )
    .unwrap();
    let s = Scenario::from_toml_str(&toml::to_string(&doc).unwrap(), "tiny").unwrap();
    let out = std::env::temp_dir().join(format!(
        "tilth-adhesion-trends-{}-{gamma}-{k}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&out);
    let summary = run(
        &s,
        &RunOptions {
            out_dir: PathBuf::from(&out),
            ..Default::default()
        },
        &mut Quiet,
    )
    .unwrap();
    assert!(summary.finished);
    let _ = std::fs::remove_dir_all(&out);
    (
        summary.responses.adhered_mass_kg,
        summary.responses.adhered_count,
        summary.particles as f64,
    )
}

#[test]
fn more_surface_energy_keeps_more_soil_and_no_cohesion_keeps_none() {
    let (m_none, n_none, total) = adhered(0.0, 0.0);
    let (m_30, n_30, _) = adhered(30.0, 5e5);
    let (m_100, n_100, _) = adhered(100.0, 5e5);
    // one particle of R = 4 mm, ρ = 1850 kg/m³
    let one = 1850.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.004f64.powi(3);
    assert!(
        n_none <= 1 && m_none <= 1.01 * one,
        "no cohesion: {n_none} particles ({m_none} kg) stayed on the plate"
    );
    assert!(
        m_30 < m_100,
        "γ = 30: {m_30} kg ({n_30}), γ = 100: {m_100} kg ({n_100}) — more γ must keep more"
    );
    // cohesion keeps real soil: at least the layer against the steel (49 of 98)
    assert!(
        n_30 >= 40,
        "γ = 30 with linear cohesion kept only {n_30} particles"
    );
    assert!(n_100 as f64 <= total);
}

//! The check of a campaign before any run (`tilth calibrate plan` and `run`): the campaign
//! library's [`tilth_campaign::check`] with tilth's own scenario check (as `tilth scenario
//! check` does it) and the response keys of tilth's `summary.json`.

use std::path::Path;

use tilth_campaign::check::{check, read_base, Simulator};
use tilth_campaign::{campaign::BASE_FILE, CampaignConfig, CampaignError};
use tilth_study::output::Summary;
use tilth_study::Scenario;

/// Maps under `responses` whose keys are names (parts, regions, zones): `adhered_by_zone.S1`.
const NAMED: [&str; 5] = [
    "adhered_by_part",
    "adhered_by_region",
    "adhered_by_zone",
    "region_area_m2",
    "adhered_per_m2_by_region",
];

fn check_scenario(text: &str, origin: &str) -> Result<Vec<String>, String> {
    let s = Scenario::from_toml_str(text, origin).map_err(|e| e.to_string())?;
    let r = tilth_study::preflight::check(&s);
    match r.error_text(origin) {
        Some(t) => Err(t),
        None => Ok(r.warnings),
    }
}

fn response(key: &str) -> Result<(), String> {
    let v = serde_json::to_value(Summary::new()).map_err(|e| e.to_string())?;
    let bare = key.strip_prefix("responses.").unwrap_or(key);
    if NAMED.iter().any(|m| bare.starts_with(&format!("{m}."))) {
        return Ok(());
    }
    if tilth_campaign::rundir::lookup(&v, key).is_some_and(serde_json::Value::is_number) {
        return Ok(());
    }
    let mut keys: Vec<String> = v["responses"]
        .as_object()
        .map(|o| {
            o.iter()
                .filter(|(_, x)| x.is_number())
                .map(|(k, _)| k.clone())
                .collect()
        })
        .unwrap_or_default();
    keys.extend(NAMED.iter().map(|m| format!("{m}.NAME")));
    Err(format!(
        "a number in tilth's summary.json: one of {}, or a top-level number such as \
         wall_time_s",
        keys.join(", ")
    ))
}

/// Check the campaign named by `campaign` (a campaign file, or a campaign directory) before
/// any run; prints the warnings. An input error (exit code 2) for the first problem.
pub fn preflight(campaign: &Path) -> anyhow::Result<()> {
    let map = |e: CampaignError| crate::error::input(e.to_string());
    let (cfg, text, path) = if campaign.is_dir() {
        let file = campaign.join(tilth_campaign::campaign::CAMPAIGN_FILE);
        if !file.is_file() {
            return Ok(()); // Campaign::open says what is missing
        }
        let cfg = CampaignConfig::load(&file).map_err(map)?;
        let base = campaign.join(BASE_FILE);
        let text = std::fs::read_to_string(&base)
            .map_err(|e| crate::error::input(format!("{}: {e}", base.display())))?;
        (cfg, text, base)
    } else {
        let cfg = CampaignConfig::load(campaign).map_err(map)?;
        let (text, path) = read_base(&cfg, campaign).map_err(map)?;
        (cfg, text, path)
    };
    let sim = Simulator {
        check_scenario: &check_scenario,
        response: &response,
        responses_non_negative: true,
    };
    for w in check(&cfg, &text, &path, Some(&sim)).map_err(map)? {
        eprintln!("warning: {w}");
    }
    Ok(())
}

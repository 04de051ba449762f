//! Whether a run's response was read at rest (SPEC §10): the simulator's `summary.json` has a
//! `response` object — `rule` (`end`, `final_mean`, `at_rest`), `read_at_s`, `at_rest`,
//! `rest_since_s`, `loose_speed_m_s`, `adhered_mass_drift_kg`, … (tilth-study's
//! `ResponseRecord`). Older summaries lack it (or carry an empty `rule`): nothing is known then.
//! A run read while its soil was still moving is flagged in the report and its run table.

use crate::result::RestRecord;
use serde_json::Value;
use std::path::Path;

/// The `response` object of a summary's text, when it has one.
pub fn from_summary(text: &str) -> Option<RestRecord> {
    let v: Value = serde_json::from_str(text).ok()?;
    let r = v.get("response")?.as_object()?;
    let rule = r.get("rule")?.as_str()?.to_string();
    if rule.is_empty() {
        return None;
    }
    let f = |k: &str| r.get(k).and_then(Value::as_f64);
    Some(RestRecord {
        rule,
        read_at_s: f("read_at_s"),
        at_rest: r.get("at_rest")?.as_bool()?,
        rest_since_s: f("rest_since_s"),
        loose_speed_m_s: f("loose_speed_m_s"),
        adhered_mass_drift_kg: f("adhered_mass_drift_kg"),
    })
}

/// The `response` object of the summary in run directory `dir`, when there is one.
pub fn read(dir: &Path) -> Option<RestRecord> {
    from_summary(&std::fs::read_to_string(dir.join(crate::rundir::SUMMARY)).ok()?)
}

/// "yes" / "NO" / "" (not recorded) for a run table.
pub fn flag(r: Option<&RestRecord>) -> &'static str {
    match r {
        Some(r) if r.at_rest => "yes",
        Some(_) => "NO",
        None => "",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_response_object_is_read_where_present() {
        let s = r#"{"finished": true, "responses": {"adhered_mass_kg": 0.3},
            "response": {"rule": "at_rest", "read_at_s": 0.8, "window_s": 0.1, "readings": 1,
            "at_rest": false, "rest_since_s": null, "rest_speed_m_s": 0.02, "rest_time_s": 0.1,
            "loose_speed_m_s": 0.31, "adhered_mass_drift_kg": -0.05}}"#;
        let r = from_summary(s).unwrap();
        assert_eq!(r.rule, "at_rest");
        assert!(!r.at_rest);
        assert_eq!(r.read_at_s, Some(0.8));
        assert_eq!(r.rest_since_s, None);
        assert_eq!(r.adhered_mass_drift_kg, Some(-0.05));
        assert_eq!(flag(Some(&r)), "NO");
        // An older summary: nothing known.
        assert_eq!(from_summary(r#"{"finished": true, "responses": {}}"#), None);
        assert_eq!(
            from_summary(r#"{"response": {"rule": "", "at_rest": false}}"#),
            None
        );
        assert_eq!(flag(None), "");
    }
}

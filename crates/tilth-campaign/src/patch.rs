//! Dotted-path edits of a scenario document (the same path syntax as `tilth_study::patch`, kept
//! here so that this crate does not depend on the simulator): keys joined by `.`, array
//! elements as `key[i]`, e.g. `interactions.soil-soil.rolling_friction`, `tools[0].position[2]`.
//! The key must already exist in the base scenario, so a typo is an error, not a new field.

use crate::error::{CampaignError, Result};
use toml::Value;

/// The value at `path`, or an error naming the missing part and the keys that do exist there.
pub fn get_mut<'a>(doc: &'a mut Value, path: &str) -> Result<&'a mut Value> {
    let mut node = doc;
    for part in path.split('.') {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|s| s.parse::<usize>().ok())
                    .ok_or_else(|| {
                        CampaignError::invalid(
                            "path",
                            path,
                            format!("`{part}`: an index is written key[i], i ≥ 0"),
                        )
                    })?;
                (k, Some(i))
            }
            None => (part, None),
        };
        let table = match node {
            Value::Table(t) => t,
            other => {
                return Err(CampaignError::invalid(
                    "path",
                    path,
                    format!(
                        "`{key}` is looked up in a {}, not a table",
                        other.type_str()
                    ),
                ))
            }
        };
        let known = table.keys().cloned().collect::<Vec<_>>().join(", ");
        node = table.get_mut(key).ok_or_else(|| {
            CampaignError::invalid(
                "path",
                path,
                format!("the scenario has no key `{key}` there (known: {known})"),
            )
        })?;
        if let Some(i) = index {
            let arr = match node {
                Value::Array(a) => a,
                other => {
                    return Err(CampaignError::invalid(
                        "path",
                        path,
                        format!("`{key}` is a {}, not an array", other.type_str()),
                    ))
                }
            };
            let len = arr.len();
            node = arr.get_mut(i).ok_or_else(|| {
                CampaignError::invalid(
                    "path",
                    path,
                    format!("index {i} of `{key}` is out of range (length {len})"),
                )
            })?;
        }
    }
    Ok(node)
}

/// Set the number at `path` to `value` (a float; an integer there becomes a float).
pub fn set_number(doc: &mut Value, path: &str, value: f64) -> Result<()> {
    let node = get_mut(doc, path)?;
    match node {
        Value::Float(_) | Value::Integer(_) => {
            *node = Value::Float(value);
            Ok(())
        }
        other => Err(CampaignError::invalid(
            "path",
            path,
            format!(
                "the scenario holds a {} there, not a number",
                other.type_str()
            ),
        )),
    }
}

/// Set the integer at `path` (a seed) to `value`.
pub fn set_integer(doc: &mut Value, path: &str, value: i64) -> Result<()> {
    let node = get_mut(doc, path)?;
    match node {
        Value::Integer(_) => {
            *node = Value::Integer(value);
            Ok(())
        }
        other => Err(CampaignError::invalid(
            "path",
            path,
            format!(
                "the scenario holds a {} there, not an integer",
                other.type_str()
            ),
        )),
    }
}

/// The number at `path` (integers read as floats).
pub fn get_number(doc: &Value, path: &str) -> Result<f64> {
    let mut copy = doc.clone();
    match get_mut(&mut copy, path)? {
        Value::Float(f) => Ok(*f),
        Value::Integer(i) => Ok(*i as f64),
        other => Err(CampaignError::invalid(
            "path",
            path,
            format!(
                "the scenario holds a {} there, not a number",
                other.type_str()
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> Value {
        toml::from_str(
            "seed = 1\n[interactions.soil-soil]\nrolling_friction = 0.21\nn = 3\nlaw = \"jkr\"\n[[tools]]\nposition = [0.3, 0.25, 0.45]\n",
        )
        .unwrap()
    }

    #[test]
    fn sets_existing_numbers_in_tables_and_arrays() {
        let mut d = doc();
        set_number(&mut d, "interactions.soil-soil.rolling_friction", 0.09).unwrap();
        set_number(&mut d, "interactions.soil-soil.n", 4.5).unwrap();
        set_number(&mut d, "tools[0].position[2]", 0.5).unwrap();
        set_integer(&mut d, "seed", 17).unwrap();
        assert_eq!(
            get_number(&d, "interactions.soil-soil.rolling_friction").unwrap(),
            0.09
        );
        assert_eq!(get_number(&d, "interactions.soil-soil.n").unwrap(), 4.5);
        assert_eq!(d["tools"][0]["position"][2].as_float(), Some(0.5));
        assert_eq!(d["seed"].as_integer(), Some(17));
        // The edited document prints and reads back to the same values.
        let back: Value = toml::from_str(&toml::to_string(&d).unwrap()).unwrap();
        assert_eq!(back, d);
    }

    #[test]
    fn typos_and_non_numbers_are_refused_with_the_known_keys() {
        let mut d = doc();
        let e = set_number(&mut d, "interactions.soil-soil.roling_friction", 0.1)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("roling_friction")
                && e.contains("known: ")
                && e.contains("rolling_friction"),
            "{e}"
        );
        let e = set_number(&mut d, "interactions.soil-soil.law", 0.1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("string"), "{e}");
        let e = set_number(&mut d, "tools[3].position[0]", 0.1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("index 3") && e.contains("length 1"), "{e}");
        let e = set_integer(&mut d, "interactions.soil-soil.rolling_friction", 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not an integer"), "{e}");
        assert!(set_number(&mut d, "tools[x].position", 0.0).is_err());
    }
}

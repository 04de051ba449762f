//! Dotted-path edits of a scenario document, for designed experiments: a factor such as
//! `interactions.soil-soil.rolling_friction` is set to a value before the scenario is parsed, so
//! the patched file goes through exactly the same validation as a hand-written one.

use toml::Value;

/// Why a path could not be set.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PatchError {
    #[error("path {path:?}: no key {key:?} (known here: {known})")]
    Missing {
        path: String,
        key: String,
        known: String,
    },
    #[error("path {path:?}: {key:?} is a {found}, not a table or a number")]
    NotPatchable {
        path: String,
        key: String,
        found: &'static str,
    },
    #[error("path {path:?}: index {index} out of range (length {len})")]
    Index {
        path: String,
        index: usize,
        len: usize,
    },
}

/// Set the number at `path` (keys separated by '.', array elements as `key[i]`) to `value`.
/// The key must already exist (a typo must not silently add a field); integers become floats.
pub fn set_number(doc: &mut Value, path: &str, value: f64) -> Result<(), PatchError> {
    let mut node = doc;
    let parts: Vec<&str> = path.split('.').collect();
    for (depth, part) in parts.iter().enumerate() {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => (k, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (*part, None),
        };
        let table = match node {
            Value::Table(t) => t,
            other => {
                return Err(PatchError::NotPatchable {
                    path: path.into(),
                    key: parts[..depth].join("."),
                    found: other.type_str(),
                })
            }
        };
        let known = table.keys().cloned().collect::<Vec<_>>().join(", ");
        node = table.get_mut(key).ok_or_else(|| PatchError::Missing {
            path: path.into(),
            key: key.into(),
            known,
        })?;
        if let Some(i) = index {
            let arr = match node {
                Value::Array(a) => a,
                other => {
                    return Err(PatchError::NotPatchable {
                        path: path.into(),
                        key: key.into(),
                        found: other.type_str(),
                    })
                }
            };
            let len = arr.len();
            node = arr.get_mut(i).ok_or(PatchError::Index {
                path: path.into(),
                index: i,
                len,
            })?;
        }
    }
    match node {
        Value::Float(_) | Value::Integer(_) => {
            *node = Value::Float(value);
            Ok(())
        }
        other => Err(PatchError::NotPatchable {
            path: path.into(),
            key: parts.last().copied().unwrap_or("").into(),
            found: other.type_str(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> Value {
        toml::from_str(
            "[interactions.soil-soil]\nrolling_friction = 0.21\nn = 3\n[[tools]]\nposition = [0.3, 0.25, 0.45]\n",
        )
        .unwrap()
    }

    #[test]
    fn sets_existing_numbers_and_arrays() {
        let mut d = doc();
        set_number(&mut d, "interactions.soil-soil.rolling_friction", 0.09).unwrap();
        set_number(&mut d, "interactions.soil-soil.n", 4.0).unwrap();
        set_number(&mut d, "tools[0].position[2]", 0.5).unwrap();
        assert_eq!(
            d["interactions"]["soil-soil"]["rolling_friction"].as_float(),
            Some(0.09)
        );
        assert_eq!(d["interactions"]["soil-soil"]["n"].as_float(), Some(4.0));
        assert_eq!(d["tools"][0]["position"][2].as_float(), Some(0.5));
    }

    #[test]
    fn refuses_typos_and_non_numbers() {
        let mut d = doc();
        let e = set_number(&mut d, "interactions.soil-soil.roling_friction", 0.1).unwrap_err();
        assert!(matches!(e, PatchError::Missing { ref key, .. } if key == "roling_friction"));
        assert!(e.to_string().contains("rolling_friction"), "{e}");
        let e = set_number(&mut d, "interactions.soil-soil", 0.1).unwrap_err();
        assert!(matches!(e, PatchError::NotPatchable { .. }));
        let e = set_number(&mut d, "tools[3].position[0]", 0.1).unwrap_err();
        assert_eq!(
            e,
            PatchError::Index {
                path: "tools[3].position[0]".into(),
                index: 3,
                len: 1
            }
        );
    }
}

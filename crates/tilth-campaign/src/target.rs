//! The campaign's target and its uncertainty (SPEC §10): the `target` of the campaign file is
//! one of
//!
//! ```toml
//! target = 3.23205                                   # a measured value, no uncertainty given
//! target = { mean = 3.23205, sd = 0.08, n = 5 }      # a measured mean, the SD of the n tests
//! target = [3.18, 3.27, 3.21, 3.30, 3.20]            # the replicate measurements themselves
//! target = { values = [3.18, 3.27, 3.21] }           # the same, as a table
//! target = { twin = { C = 0.09, E = 0.81, G = 61.55 }, replicates = 5 }
//! ```
//!
//! The last is a twin experiment: the target is the mean of `replicates` runs of the base
//! scenario at the known parameters (factors not named at their middle level), run by the
//! campaign as its stage `target` before the screening. A campaign that works recovers the
//! known parameters. The mean of replicates (measured or simulated) comes with its t interval
//! ([`tilth_doe::replicate`]).

use crate::config::FactorSpec;
use crate::error::{CampaignError, Result};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The target as written in the campaign file.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetSpec {
    /// A measured value.
    Value(f64),
    /// A measured mean with the standard deviation of its `n` measurements.
    Measured {
        /// Mean.
        mean: f64,
        /// Standard deviation of the individual measurements.
        sd: f64,
        /// Number of measurements.
        n: usize,
    },
    /// Replicate measurements; the target is their mean.
    Replicates(Vec<f64>),
    /// A twin experiment: the mean of `replicates` runs at the known parameters.
    Twin {
        /// Known parameters by factor name (others at their middle level), file order kept
        /// by name order.
        parameters: Vec<(String, f64)>,
        /// Runs at the known parameters.
        replicates: usize,
    },
}

const SHAPES: &str = "a number, a list of replicate measurements, { mean = M, sd = S, n = N }, \
                      { values = [...] } or { twin = { FACTOR = VALUE, ... }, replicates = R }";

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("string {s:?}"),
        other => format!("{} `{other}`", other.type_str()),
    }
}

fn numbers(v: &toml::Value, what: &str) -> std::result::Result<Vec<f64>, String> {
    let a = v.as_array().ok_or_else(|| {
        format!(
            "invalid type: {} for {what}, expected a list of numbers",
            describe(v)
        )
    })?;
    a.iter()
        .map(|x| {
            number(x)
                .ok_or_else(|| format!("invalid type: {} in {what}, expected numbers", describe(x)))
        })
        .collect()
}

impl TryFrom<toml::Value> for TargetSpec {
    type Error = String;
    fn try_from(v: toml::Value) -> std::result::Result<Self, String> {
        if let Some(x) = number(&v) {
            return Ok(TargetSpec::Value(x));
        }
        if v.is_array() {
            return Ok(TargetSpec::Replicates(numbers(&v, "target")?));
        }
        let Some(t) = v.as_table() else {
            return Err(format!("invalid type: {}, expected {SHAPES}", describe(&v)));
        };
        let keys: Vec<&str> = t.keys().map(String::as_str).collect();
        let allowed: &[&str] = if t.contains_key("twin") {
            &["twin", "replicates"]
        } else if t.contains_key("values") {
            &["values"]
        } else {
            &["mean", "sd", "n"]
        };
        if let Some(k) = keys.iter().find(|k| !allowed.contains(k)) {
            return Err(format!(
                "unknown field `{k}` in target, expected {}",
                allowed.join(", ")
            ));
        }
        if let Some(tw) = t.get("twin") {
            let tw = tw.as_table().ok_or_else(|| {
                format!(
                    "invalid type: {} for target.twin, expected a table of known parameters {{ FACTOR = VALUE, ... }}",
                    describe(tw)
                )
            })?;
            let parameters = tw
                .iter()
                .map(|(k, x)| {
                    number(x).map(|x| (k.clone(), x)).ok_or_else(|| {
                        format!(
                            "invalid type: {} for target.twin.{k}, expected a number",
                            describe(x)
                        )
                    })
                })
                .collect::<std::result::Result<Vec<_>, _>>()?;
            let replicates = match t.get("replicates") {
                None => 5,
                Some(r) => r
                    .as_integer()
                    .filter(|r| *r >= 0)
                    .map(|r| r as usize)
                    .ok_or_else(|| {
                        format!(
                            "invalid type: {} for target.replicates, expected a whole number",
                            describe(r)
                        )
                    })?,
            };
            return Ok(TargetSpec::Twin {
                parameters,
                replicates,
            });
        }
        if let Some(vals) = t.get("values") {
            return Ok(TargetSpec::Replicates(numbers(vals, "target.values")?));
        }
        let get = |k: &str| -> std::result::Result<f64, String> {
            let x = t
                .get(k)
                .ok_or_else(|| format!("missing field `{k}` in target {{ mean, sd, n }}"))?;
            number(x).ok_or_else(|| {
                format!(
                    "invalid type: {} for target.{k}, expected a number",
                    describe(x)
                )
            })
        };
        let (mean, sd, n) = (get("mean")?, get("sd")?, get("n")?);
        if n < 0.0 || n.fract() != 0.0 {
            return Err(format!(
                "target.n = {n} must be a whole number of measurements"
            ));
        }
        Ok(TargetSpec::Measured {
            mean,
            sd,
            n: n as usize,
        })
    }
}

impl From<&TargetSpec> for toml::Value {
    fn from(t: &TargetSpec) -> toml::Value {
        let arr =
            |v: &[f64]| toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect());
        match t {
            TargetSpec::Value(x) => toml::Value::Float(*x),
            TargetSpec::Replicates(v) => arr(v),
            TargetSpec::Measured { mean, sd, n } => {
                let mut m = toml::Table::new();
                m.insert("mean".into(), toml::Value::Float(*mean));
                m.insert("sd".into(), toml::Value::Float(*sd));
                m.insert("n".into(), toml::Value::Integer(*n as i64));
                toml::Value::Table(m)
            }
            TargetSpec::Twin {
                parameters,
                replicates,
            } => {
                let mut tw = toml::Table::new();
                for (k, v) in parameters {
                    tw.insert(k.clone(), toml::Value::Float(*v));
                }
                let mut m = toml::Table::new();
                m.insert("twin".into(), toml::Value::Table(tw));
                m.insert(
                    "replicates".into(),
                    toml::Value::Integer(*replicates as i64),
                );
                toml::Value::Table(m)
            }
        }
    }
}

impl Serialize for TargetSpec {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        toml::Value::from(self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for TargetSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        TargetSpec::try_from(v).map_err(serde::de::Error::custom)
    }
}

impl From<f64> for TargetSpec {
    fn from(x: f64) -> Self {
        TargetSpec::Value(x)
    }
}

impl TargetSpec {
    /// The target value when the campaign file gives it (every shape but a twin).
    pub fn fixed_value(&self) -> Option<f64> {
        match self {
            TargetSpec::Value(x) => Some(*x),
            TargetSpec::Measured { mean, .. } => Some(*mean),
            TargetSpec::Replicates(v) => Some(tilth_doe::replicate::mean(v)),
            TargetSpec::Twin { .. } => None,
        }
    }

    /// Words for the plan: `3.23205`, `mean 3.2 (sd 0.1, n = 5)`, `twin experiment …`.
    pub fn describe(&self) -> String {
        match self {
            TargetSpec::Value(x) => format!("{x}"),
            TargetSpec::Measured { mean, sd, n } => {
                format!("{mean} (mean of {n} measurements, sd {sd})")
            }
            TargetSpec::Replicates(v) => format!(
                "{} (mean of {} measurements)",
                crate::report::num(tilth_doe::replicate::mean(v)),
                v.len()
            ),
            TargetSpec::Twin {
                parameters,
                replicates,
            } => format!(
                "twin experiment: the mean of {replicates} runs at {}",
                parameters
                    .iter()
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }

    /// Check the target against the campaign's factors; errors name the field and the range.
    pub fn validate(&self, factors: &[FactorSpec]) -> Result<()> {
        let bad = |f: &str, v: String, allowed: &str| CampaignError::invalid(f, v, allowed);
        let nonzero = |field: &str, x: f64| {
            if !x.is_finite() || x == 0.0 {
                Err(bad(
                    field,
                    format!("{x}"),
                    "a finite non-zero number (the relative error divides by it)",
                ))
            } else {
                Ok(())
            }
        };
        match self {
            TargetSpec::Value(x) => nonzero("target", *x),
            TargetSpec::Measured { mean, sd, n } => {
                nonzero("target.mean", *mean)?;
                if !(sd.is_finite() && *sd >= 0.0) {
                    return Err(bad(
                        "target.sd",
                        format!("{sd}"),
                        "a finite standard deviation ≥ 0",
                    ));
                }
                if !(2..=100_000).contains(n) {
                    return Err(bad(
                        "target.n",
                        n.to_string(),
                        "2 or more measurements (the standard deviation needs two)",
                    ));
                }
                Ok(())
            }
            TargetSpec::Replicates(v) => {
                if !(2..=100_000).contains(&v.len()) {
                    return Err(bad(
                        "target",
                        format!("{} values", v.len()),
                        "a list of 2 or more replicate measurements (one value: write target = VALUE)",
                    ));
                }
                if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                    return Err(bad("target", format!("{x}"), "finite measurements"));
                }
                nonzero("target (mean of the values)", tilth_doe::replicate::mean(v))
            }
            TargetSpec::Twin {
                parameters,
                replicates,
            } => {
                if !(1..=50).contains(replicates) {
                    return Err(bad(
                        "target.replicates",
                        replicates.to_string(),
                        "1 to 50 runs at the known parameters (2 or more give the target an interval)",
                    ));
                }
                if parameters.is_empty() {
                    return Err(bad(
                        "target.twin",
                        "{}".into(),
                        "at least one known parameter, FACTOR = VALUE",
                    ));
                }
                for (k, v) in parameters {
                    let field = format!("target.twin.{k}");
                    let Some(f) = factors.iter().find(|f| &f.name == k) else {
                        return Err(bad(
                            &field,
                            format!("{v}"),
                            &format!(
                                "a factor of the campaign: {}",
                                factors
                                    .iter()
                                    .map(|f| f.name.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        ));
                    };
                    if !(v.is_finite() && *v >= f.low && *v <= f.high) {
                        return Err(bad(
                            &field,
                            format!("{v}"),
                            &format!("a value in the factor's range [{}, {}]", f.low, f.high),
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// The known value of every campaign factor of a twin target (the named ones, the others
    /// at their middle level), file order; None for other targets.
    pub fn twin_values(&self, factors: &[FactorSpec]) -> Option<Vec<f64>> {
        let TargetSpec::Twin { parameters, .. } = self else {
            return None;
        };
        Some(
            factors
                .iter()
                .map(|f| {
                    parameters
                        .iter()
                        .find(|(k, _)| k == &f.name)
                        .map_or(0.5 * (f.low + f.high), |p| p.1)
                })
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> std::result::Result<TargetSpec, String> {
        #[derive(Deserialize)]
        struct W {
            target: TargetSpec,
        }
        toml::from_str::<W>(s)
            .map(|w| w.target)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn every_shape_parses_and_round_trips() {
        assert_eq!(parse("target = 3.2").unwrap(), TargetSpec::Value(3.2));
        assert_eq!(parse("target = 3").unwrap(), TargetSpec::Value(3.0));
        assert_eq!(
            parse("target = [1.0, 2, 3.0]").unwrap(),
            TargetSpec::Replicates(vec![1.0, 2.0, 3.0])
        );
        assert_eq!(
            parse("target = { values = [1.0, 2.0] }").unwrap(),
            TargetSpec::Replicates(vec![1.0, 2.0])
        );
        assert_eq!(
            parse("target = { mean = 3.2, sd = 0.1, n = 5 }").unwrap(),
            TargetSpec::Measured {
                mean: 3.2,
                sd: 0.1,
                n: 5
            }
        );
        let twin = parse("target = { twin = { C = 0.09, G = 61.55 }, replicates = 4 }").unwrap();
        assert_eq!(
            twin,
            TargetSpec::Twin {
                parameters: vec![("C".into(), 0.09), ("G".into(), 61.55)],
                replicates: 4
            }
        );
        for t in [
            twin,
            TargetSpec::Value(1.5),
            TargetSpec::Replicates(vec![1.0, 2.0]),
        ] {
            let text = format!("target = {}", toml::Value::from(&t));
            assert_eq!(parse(&text).unwrap(), t, "{text}");
        }
        for (text, needle) in [
            ("target = \"x\"", "invalid type"),
            ("target = { mean = 3.2, sd = 0.1 }", "missing field `n`"),
            (
                "target = { mean = 3.2, sd = 0.1, n = 5, m = 1 }",
                "unknown field `m`",
            ),
            ("target = { twin = { C = \"a\" } }", "target.twin.C"),
            ("target = [1.0, \"a\"]", "invalid type"),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}

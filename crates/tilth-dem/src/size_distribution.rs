//! Particle radii by seed (SPEC §2): fixed, uniform, or normal clipped to a range.

use crate::error::{positive, DemError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// A distribution of radii (m).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SizeDistribution {
    /// Every particle has radius `radius`.
    Fixed { radius: f64 },
    /// Radius uniform in `[min, max]`.
    Uniform { min: f64, max: f64 },
    /// Normal with `mean` and standard deviation `std`, redrawn until inside `[min, max]`
    /// (a truncated normal, not a clamped one, so no mass piles up at the bounds).
    Normal {
        mean: f64,
        std: f64,
        min: f64,
        max: f64,
    },
}

impl SizeDistribution {
    /// Checks the parameters; errors name the field, the value and the allowed range.
    pub fn validate(&self) -> Result<(), DemError> {
        match *self {
            SizeDistribution::Fixed { radius } => positive("size.radius", radius),
            SizeDistribution::Uniform { min, max } => {
                positive("size.min", min)?;
                if !(max.is_finite() && max >= min) {
                    return Err(DemError::out_of_range(
                        "size.max",
                        max,
                        format!("[{min}, ∞)"),
                    ));
                }
                Ok(())
            }
            SizeDistribution::Normal {
                mean,
                std,
                min,
                max,
            } => {
                positive("size.min", min)?;
                if !(max.is_finite() && max >= min) {
                    return Err(DemError::out_of_range(
                        "size.max",
                        max,
                        format!("[{min}, ∞)"),
                    ));
                }
                if !(mean.is_finite() && mean >= min && mean <= max) {
                    return Err(DemError::out_of_range(
                        "size.mean",
                        mean,
                        format!("[{min}, {max}]"),
                    ));
                }
                if !(std.is_finite() && std >= 0.0) {
                    return Err(DemError::out_of_range("size.std", std, "[0, ∞)"));
                }
                Ok(())
            }
        }
    }

    /// Largest radius the distribution can produce (m).
    pub fn max_radius(&self) -> f64 {
        match *self {
            SizeDistribution::Fixed { radius } => radius,
            SizeDistribution::Uniform { max, .. } | SizeDistribution::Normal { max, .. } => max,
        }
    }

    /// `n` radii (m) drawn with a ChaCha8 generator seeded by `seed` (same seed → same radii).
    pub fn sample(&self, n: usize, seed: u64) -> Result<Vec<f64>, DemError> {
        self.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        Ok(match *self {
            SizeDistribution::Fixed { radius } => vec![radius; n],
            SizeDistribution::Uniform { min, max } => (0..n)
                .map(|_| {
                    if max > min {
                        rng.gen_range(min..=max)
                    } else {
                        min
                    }
                })
                .collect(),
            SizeDistribution::Normal {
                mean,
                std,
                min,
                max,
            } => {
                if std == 0.0 || max == min {
                    return Ok(vec![mean; n]);
                }
                let normal =
                    Normal::new(mean, std).map_err(|e| DemError::Invalid(e.to_string()))?;
                (0..n)
                    .map(|_| loop {
                        let r = normal.sample(&mut rng);
                        if (min..=max).contains(&r) {
                            break r;
                        }
                    })
                    .collect()
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_moments_and_bounds() {
        let d = SizeDistribution::Uniform {
            min: 1e-3,
            max: 3e-3,
        };
        let r = d.sample(20_000, 7).unwrap();
        assert!(r.iter().all(|&x| (1e-3..=3e-3).contains(&x)));
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        // mean of U(1,3) mm is 2 mm; standard error 0.577/√20000 mm ≈ 0.004 mm.
        assert!((mean - 2e-3).abs() < 2e-5, "mean {mean}");
        assert_eq!(r, d.sample(20_000, 7).unwrap());
    }

    #[test]
    fn truncated_normal_mean_and_clip() {
        let d = SizeDistribution::Normal {
            mean: 4e-3,
            std: 0.5e-3,
            min: 3.5e-3,
            max: 5e-3,
        };
        let r = d.sample(40_000, 3).unwrap();
        assert!(r.iter().all(|&x| (3.5e-3..=5e-3).contains(&x)));
        // Truncated normal on [μ−σ, μ+2σ]: mean = μ + σ (φ(−1) − φ(2)) / (Φ(2) − Φ(−1))
        // = μ + σ (0.241971 − 0.053991) / (0.977250 − 0.158655) = μ + 0.229636 σ.
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        let expect = 4e-3 + 0.229636 * 0.5e-3;
        assert!(
            (mean - expect).abs() < 5e-6,
            "mean {mean} expected {expect}"
        );
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let e = SizeDistribution::Uniform {
            min: 2e-3,
            max: 1e-3,
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("size.max"), "{e}");
        let e = SizeDistribution::Fixed { radius: -1.0 }
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("size.radius = -1"), "{e}");
    }
}

//! Power of the effect t tests of a two-level design, and the replicates it needs to detect a
//! given effect (Montgomery, *Design and Analysis of Experiments*, §6.5 and §13.4 — the
//! operating characteristic of the t test; Lenth, 1989, *Applied Statistics* 38, 185–189,
//! algorithm AS 243 for the noncentral t).
//!
//! A two-level design of N runs with orthogonal ±1 columns (a Plackett-Burman design, a full or
//! fractional factorial), each run replicated r times and fitted by a model of p parameters:
//! - the coefficient of a column is b̂ = Σ xᵢyᵢ/(N r), var(b̂) = σ²/(N r); the effect
//!   (ȳ₊ − ȳ₋ = 2b, [`crate::effects`]) has the standard error SE = 2σ/√(N r);
//! - the residual has ν = N r − p degrees of freedom (for a Plackett-Burman screening: the
//!   dummy columns, N − p, plus the pure error of the replicates, N(r − 1));
//! - the test of an effect δ is t = δ̂/SÊ ~ noncentral t(ν, λ) with λ = δ/SE = δ√(N r)/(2σ); at
//!   level α (two-sided, critical value c = t(1 − α/2, ν)) its power is
//!   1 − F(c; ν, λ) + F(−c; ν, λ).
//!
//! The noncentral t distribution function (AS 243's series), for t ≥ 0 and x = t²/(t² + ν):
//!
//! ```text
//!   F(t; ν, λ) = Φ(−λ) + ½ Σⱼ₌₀^∞ [ Pⱼ·I_x(j + ½, ν/2) + Qⱼ·I_x(j + 1, ν/2) ]
//!   Pⱼ = e^{−λ²/2} (λ²/2)ʲ / j!,   Qⱼ = e^{−λ²/2} (λ²/2)ʲ λ / (√2 Γ(j + 3/2))
//! ```
//!
//! with I the regularised incomplete beta function; for t < 0, F(t; ν, λ) = 1 − F(−t; ν, −λ).
//! The terms are computed in logarithms (no underflow for large λ) and summed until the Poisson
//! weights Pⱼ left are below 1e−16. With λ = 0 the series is the central t: ½ + ½ I_x(½, ν/2).

use crate::error::{DoeError, Result};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};
use statrs::function::beta::beta_reg;
use statrs::function::gamma::ln_gamma;

/// Distribution function P(T ≤ t) of the noncentral t with `df` degrees of freedom and
/// noncentrality `ncp` (see the module docs). `df` > 0.
pub fn noncentral_t_cdf(t: f64, df: f64, ncp: f64) -> f64 {
    if t.is_nan() || ncp.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    if t < 0.0 {
        return 1.0 - noncentral_t_cdf(-t, df, -ncp);
    }
    let phi = Normal::new(0.0, 1.0).expect("standard normal");
    if t.is_infinite() {
        return 1.0;
    }
    let x = t * t / (t * t + df);
    let mut sum = 0.0;
    if ncp == 0.0 {
        sum = beta_reg(0.5, 0.5 * df, x);
    } else if x > 0.0 {
        let m = 0.5 * ncp * ncp;
        let ln_m = m.ln();
        let ln_abs = ncp.abs().ln() - 0.5 * std::f64::consts::LN_2;
        let sign = ncp.signum();
        // Past the Poisson mean plus 12 standard deviations the weights left are < 1e−16.
        let last = (m + 12.0 * m.sqrt() + 40.0).ceil() as usize;
        for j in 0..=last {
            let jf = j as f64;
            let base = -m + jf * ln_m;
            let p = (base - ln_gamma(jf + 1.0)).exp();
            let q = sign * (base + ln_abs - ln_gamma(jf + 1.5)).exp();
            if p == 0.0 && q == 0.0 && jf > m {
                break;
            }
            sum += p * beta_reg(jf + 0.5, 0.5 * df, x) + q * beta_reg(jf + 1.0, 0.5 * df, x);
        }
    }
    (phi.cdf(-ncp) + 0.5 * sum).clamp(0.0, 1.0)
}

/// Two-sided critical value t(1 − α/2, df).
pub fn t_quantile_two_sided(alpha: f64, df: usize) -> Result<f64> {
    if df == 0 {
        return Err(DoeError::invalid("df", 0, "at least 1 degree of freedom"));
    }
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(DoeError::invalid("alpha", alpha, "a number in (0, 1)"));
    }
    Ok(StudentsT::new(0.0, 1.0, df as f64)
        .map_err(|e| DoeError::invalid("df", df, e.to_string()))?
        .inverse_cdf(1.0 - alpha / 2.0))
}

/// Power of the two-sided t test at level `alpha` with `df` degrees of freedom when the true
/// noncentrality is `ncp`: 1 − F(c; ν, λ) + F(−c; ν, λ), c = t(1 − α/2, ν).
pub fn t_test_power(ncp: f64, df: usize, alpha: f64) -> Result<f64> {
    let c = t_quantile_two_sided(alpha, df)?;
    if ncp.is_infinite() {
        return Ok(1.0);
    }
    let nu = df as f64;
    Ok((1.0 - noncentral_t_cdf(c, nu, ncp) + noncentral_t_cdf(-c, nu, ncp)).clamp(0.0, 1.0))
}

/// The power of one effect test of a replicated two-level design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffectPower {
    /// Runs of the design N.
    pub runs: usize,
    /// Replicates of every run r.
    pub replicates: usize,
    /// Parameters of the fitted model p (intercept included).
    pub params: usize,
    /// Residual degrees of freedom ν = N r − p.
    pub df: usize,
    /// Significance level α (two-sided).
    pub alpha: f64,
    /// Run-to-run standard deviation σ, response units.
    pub sigma: f64,
    /// The effect δ = ȳ₊ − ȳ₋, response units.
    pub effect: f64,
    /// Standard error of an effect 2σ/√(N r).
    pub std_error: f64,
    /// λ = δ/SE.
    pub noncentrality: f64,
    /// t(1 − α/2, ν).
    pub critical_t: f64,
    /// P(|t| > c) under λ.
    pub power: f64,
}

fn check_design(runs: usize, replicates: usize, params: usize) -> Result<usize> {
    if runs < 2 {
        return Err(DoeError::invalid("runs", runs, "at least 2"));
    }
    if replicates == 0 {
        return Err(DoeError::invalid("replicates", 0, "at least 1"));
    }
    let n = runs * replicates;
    if params == 0 || params >= n {
        return Err(DoeError::invalid(
            "params",
            params,
            format!(
                "1 to {} (fewer than the {n} runs, to leave residual degrees of freedom)",
                n - 1
            ),
        ));
    }
    Ok(n - params)
}

fn check_sigma(sigma: f64) -> Result<()> {
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(DoeError::invalid("sigma", sigma, "a finite number ≥ 0"));
    }
    Ok(())
}

/// Standard error of an effect (ȳ₊ − ȳ₋) of a two-level orthogonal design of `runs` runs
/// replicated `replicates` times: 2σ/√(N r).
pub fn effect_std_error(sigma: f64, runs: usize, replicates: usize) -> f64 {
    2.0 * sigma / ((runs * replicates) as f64).sqrt()
}

/// The power to detect an effect of size `effect` (response units) with a two-level design of
/// `runs` runs × `replicates`, fitted by a model of `params` parameters, at level `alpha`,
/// when the run-to-run standard deviation is `sigma` (see the module docs).
pub fn effect_power(
    effect: f64,
    sigma: f64,
    runs: usize,
    replicates: usize,
    params: usize,
    alpha: f64,
) -> Result<EffectPower> {
    let df = check_design(runs, replicates, params)?;
    check_sigma(sigma)?;
    if !effect.is_finite() {
        return Err(DoeError::invalid("effect", effect, "a finite number"));
    }
    let se = effect_std_error(sigma, runs, replicates);
    let ncp = if se > 0.0 {
        effect.abs() / se
    } else if effect == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    Ok(EffectPower {
        runs,
        replicates,
        params,
        df,
        alpha,
        sigma,
        effect: effect.abs(),
        std_error: se,
        noncentrality: ncp,
        critical_t: t_quantile_two_sided(alpha, df)?,
        power: t_test_power(ncp, df, alpha)?,
    })
}

/// The smallest noncentrality λ at which the two-sided t test (ν = `df`, level `alpha`) has
/// power `power` (bisection to 1e−10; power must lie in (α, 1)).
pub fn noncentrality_for_power(df: usize, alpha: f64, power: f64) -> Result<f64> {
    if !(power > alpha && power < 1.0) {
        return Err(DoeError::invalid(
            "power",
            power,
            format!("a probability in (α = {alpha}, 1)"),
        ));
    }
    let f = |l: f64| t_test_power(l, df, alpha);
    let mut hi = 1.0;
    while f(hi)? < power {
        hi *= 2.0;
        if hi > 1e6 {
            return Err(DoeError::invalid("power", power, "reachable (λ > 1e6)"));
        }
    }
    let mut lo = 0.0;
    while hi - lo > 1e-10 * hi.max(1.0) {
        let mid = 0.5 * (lo + hi);
        if f(mid)? >= power {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi)
}

/// The smallest effect (response units) that a two-level design of `runs` × `replicates`
/// fitted by `params` parameters detects with probability `power` at level `alpha` when the
/// standard deviation is `sigma`: λ(power)·2σ/√(N r).
pub fn detectable_effect(
    sigma: f64,
    runs: usize,
    replicates: usize,
    params: usize,
    alpha: f64,
    power: f64,
) -> Result<f64> {
    let df = check_design(runs, replicates, params)?;
    check_sigma(sigma)?;
    Ok(noncentrality_for_power(df, alpha, power)? * effect_std_error(sigma, runs, replicates))
}

/// One line of the replicate table: r replicates of every run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplicateLine {
    /// Replicates of every design run.
    pub replicates: usize,
    /// Runs in all, N r.
    pub runs: usize,
    /// Residual degrees of freedom N r − p.
    pub df: usize,
    /// Power to detect the stated effect.
    pub power: f64,
    /// The smallest effect detected with the requested power, response units.
    pub detectable_effect: f64,
}

/// How many replicates a two-level design needs to detect an effect ([`replicates_for_effect`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplicateChoice {
    /// The effect to detect, response units.
    pub effect: f64,
    /// The requested power.
    pub power: f64,
    /// The chosen number of replicates: the smallest r ≤ the cap with power ≥ the requested
    /// one, else the cap.
    pub replicates: usize,
    /// Whether the chosen r reaches the requested power.
    pub resolved: bool,
    /// Power at the chosen r.
    pub power_at_choice: f64,
    /// r = 1 … cap.
    pub table: Vec<ReplicateLine>,
}

/// The smallest number of replicates r ∈ 1..=`max_replicates` of every run of a two-level
/// design of `runs` runs, fitted by `params` parameters, at which the two-sided effect t test
/// at level `alpha` detects an effect `effect` with probability ≥ `power` when the standard
/// deviation is `sigma`; `resolved` is false (and r the cap) when none does. The table holds
/// every r up to the cap.
pub fn replicates_for_effect(
    effect: f64,
    sigma: f64,
    runs: usize,
    params: usize,
    alpha: f64,
    power: f64,
    max_replicates: usize,
) -> Result<ReplicateChoice> {
    if max_replicates == 0 {
        return Err(DoeError::invalid("max_replicates", 0, "at least 1"));
    }
    if !(power > alpha && power < 1.0) {
        return Err(DoeError::invalid(
            "power",
            power,
            format!("a probability in (α = {alpha}, 1)"),
        ));
    }
    let mut table = Vec::with_capacity(max_replicates);
    // r = 1 may leave no residual: such a line is skipped (power 0), never chosen.
    for r in 1..=max_replicates {
        if runs * r <= params {
            continue;
        }
        let p = effect_power(effect, sigma, runs, r, params, alpha)?;
        table.push(ReplicateLine {
            replicates: r,
            runs: runs * r,
            df: p.df,
            power: p.power,
            detectable_effect: detectable_effect(sigma, runs, r, params, alpha, power)?,
        });
    }
    if table.is_empty() {
        return Err(DoeError::invalid(
            "max_replicates",
            max_replicates,
            format!("enough for more than {params} runs"),
        ));
    }
    let chosen = table
        .iter()
        .find(|l| l.power >= power)
        .unwrap_or_else(|| table.last().expect("non-empty"));
    Ok(ReplicateChoice {
        effect: effect.abs(),
        power,
        replicates: chosen.replicates,
        resolved: chosen.power >= power,
        power_at_choice: chosen.power,
        table: table.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_noncentrality_is_the_central_t() {
        let t = StudentsT::new(0.0, 1.0, 7.0).unwrap();
        for x in [-3.0, -1.0, -0.2, 0.0, 0.5, 2.0, 4.0] {
            assert!(
                (noncentral_t_cdf(x, 7.0, 0.0) - t.cdf(x)).abs() < 1e-13,
                "{x}"
            );
        }
        // At λ = 0 the power of the test is its level.
        assert!((t_test_power(0.0, 5, 0.05).unwrap() - 0.05).abs() < 1e-12);
    }

    #[test]
    fn many_degrees_of_freedom_approach_the_normal() {
        // ν → ∞: T' → Z + λ, F(t) → Φ(t − λ).
        let phi = Normal::new(0.0, 1.0).unwrap();
        for (t, l) in [(1.0, 2.0), (3.0, 1.5), (-0.5, 0.7), (2.0, -1.0)] {
            let f = noncentral_t_cdf(t, 1e7, l);
            assert!((f - phi.cdf(t - l)).abs() < 1e-5, "{t} {l}: {f}");
        }
    }

    #[test]
    fn detectable_effect_inverts_the_power() {
        let d = detectable_effect(0.1, 12, 2, 9, 0.05, 0.8).unwrap();
        let p = effect_power(d, 0.1, 12, 2, 9, 0.05).unwrap();
        assert!((p.power - 0.8).abs() < 1e-8, "{}", p.power);
        assert_eq!(p.df, 15);
        // σ = 0: every effect is detected.
        assert_eq!(effect_power(0.01, 0.0, 12, 1, 9, 0.05).unwrap().power, 1.0);
        assert_eq!(detectable_effect(0.0, 12, 1, 9, 0.05, 0.8).unwrap(), 0.0);
        assert!(effect_power(1.0, 1.0, 12, 1, 12, 0.05).is_err());
        assert!(noncentrality_for_power(3, 0.05, 0.01).is_err());
    }
}

//! The power computation of `tilth_doe::power` against two independent computations: a direct
//! numerical integration of the noncentral t distribution function over the χ distribution of
//! the error (not the library's series), and a Monte Carlo of the very test the screening makes
//! (a replicated Plackett-Burman design, effects and residual computed here by hand from the
//! orthogonal columns, t against t(1 − α/2, ν)) with a fixed seed.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};
use statrs::function::gamma::ln_gamma;
use tilth_doe::design::plackett_burman;
use tilth_doe::power::{effect_power, noncentral_t_cdf, replicates_for_effect};
use tilth_doe::Factor;

/// P(T' ≤ t) for T' = (Z + λ)/√(V/ν), V ~ χ²(ν): with V = s², ∫₀^∞ Φ(t·s/√ν − λ)·2s·f_χ²(s²) ds,
/// composite Simpson on [0, √(ν + 60√ν + 200)] with 40,000 intervals.
fn integrated_cdf(t: f64, nu: f64, ncp: f64) -> f64 {
    let phi = Normal::new(0.0, 1.0).unwrap();
    let ln_norm = -(0.5 * nu) * std::f64::consts::LN_2 - ln_gamma(0.5 * nu);
    let dens = |s: f64| {
        if s <= 0.0 {
            return 0.0;
        }
        let u = s * s;
        // f_χ²(u) = u^{ν/2−1} e^{−u/2} / (2^{ν/2} Γ(ν/2)); ds-density 2s f(s²).
        2.0 * s * (ln_norm + (0.5 * nu - 1.0) * u.ln() - 0.5 * u).exp()
    };
    let f = |s: f64| phi.cdf(t * s / nu.sqrt() - ncp) * dens(s);
    let hi = (nu + 60.0 * nu.sqrt() + 200.0).sqrt();
    let n = 40_000;
    let h = hi / n as f64;
    let mut sum = f(0.0) + f(hi);
    for i in 1..n {
        sum += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

#[test]
fn the_noncentral_t_series_agrees_with_direct_integration() {
    let mut worst: f64 = 0.0;
    for &nu in &[3.0, 7.0, 15.0, 27.0, 60.0] {
        for &ncp in &[0.0, 0.8, 2.5, -1.5, 5.0, 9.0] {
            for &t in &[-2.0, 0.0, 1.0, 2.2, 3.182, 6.0] {
                let a = noncentral_t_cdf(t, nu, ncp);
                let b = integrated_cdf(t, nu, ncp);
                worst = worst.max((a - b).abs());
                assert!(
                    (a - b).abs() < 1e-8,
                    "ν = {nu}, λ = {ncp}, t = {t}: {a} vs {b}"
                );
            }
        }
    }
    eprintln!("largest difference series − integral: {worst:.2e}");
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>();
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Monte Carlo power of the screening's t test of factor 1: the 8-factor PB-12 design, each
/// run `r` times, y = 10 + (δ/2)·x₁ + σz, the linear model of the 8 real factors.
fn monte_carlo_power(delta: f64, sigma: f64, r: usize, alpha: f64, draws: usize) -> f64 {
    let f: Vec<Factor> = (0..8)
        .map(|j| Factor::new(format!("F{j}"), -1.0, 1.0).unwrap())
        .collect();
    let d = plackett_burman(&f, 12).unwrap();
    let n = 12 * r;
    let x: Vec<Vec<f64>> = (0..n).map(|i| d.row(i % 12)[..8].to_vec()).collect();
    let nu = n - 9;
    let crit = StudentsT::new(0.0, 1.0, nu as f64)
        .unwrap()
        .inverse_cdf(1.0 - alpha / 2.0);
    let mut rng = ChaCha8Rng::seed_from_u64(20240614);
    let mut hits = 0usize;
    let mut y = vec![0.0; n];
    for _ in 0..draws {
        for i in 0..n {
            y[i] = 10.0 + 0.5 * delta * x[i][0] + sigma * normal(&mut rng);
        }
        let mean = y.iter().sum::<f64>() / n as f64;
        let sst: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
        // Orthogonal ±1 columns: b_j = Σ x_ij y_i / n, SS_j = n b_j².
        let b: Vec<f64> = (0..8)
            .map(|j| (0..n).map(|i| x[i][j] * y[i]).sum::<f64>() / n as f64)
            .collect();
        let sse = sst - b.iter().map(|bj| n as f64 * bj * bj).sum::<f64>();
        let se_b = (sse / nu as f64 / n as f64).sqrt();
        if (b[0] / se_b).abs() > crit {
            hits += 1;
        }
    }
    hits as f64 / draws as f64
}

#[test]
fn replicate_counts_match_a_monte_carlo_of_the_screening_test() {
    // σ = 1, δ = 1.6 (effect = ȳ₊ − ȳ₋), α = 0.05, 80 % power, PB-12 with 8 factors (p = 9).
    let (sigma, delta, alpha) = (1.0, 1.6, 0.05);
    let choice = replicates_for_effect(delta, sigma, 12, 9, alpha, 0.8, 4).unwrap();
    let draws = 40_000;
    let se = (0.25f64 / draws as f64).sqrt();
    for line in &choice.table {
        let mc = monte_carlo_power(delta, sigma, line.replicates, alpha, draws);
        eprintln!(
            "r = {}: ν = {}, power {:.4} (library) vs {mc:.4} (Monte Carlo, ±{se:.4})",
            line.replicates, line.df, line.power
        );
        assert!(
            (mc - line.power).abs() < 4.0 * se,
            "r = {}: {mc} vs {}",
            line.replicates,
            line.power
        );
    }
    // The choice: the first r whose Monte Carlo power reaches 80 %.
    let mc1 = monte_carlo_power(delta, sigma, 1, alpha, draws);
    let mc2 = monte_carlo_power(delta, sigma, 2, alpha, draws);
    assert!(mc1 < 0.8 && mc2 > 0.8, "{mc1} {mc2}");
    assert_eq!(choice.replicates, 2);
    assert!(choice.resolved);
    // An effect half as large needs more than the cap of 2: not resolved, said so.
    let small = replicates_for_effect(0.5, sigma, 12, 9, alpha, 0.8, 2).unwrap();
    assert!(!small.resolved && small.replicates == 2 && small.power_at_choice < 0.8);
    // The detectable effect at the chosen r is detected with 80 % power in the Monte Carlo too.
    let d2 = choice.table[1].detectable_effect;
    let mc = monte_carlo_power(d2, sigma, 2, alpha, draws);
    assert!((mc - 0.8).abs() < 4.0 * se, "detectable {d2}: power {mc}");
    // And the library's own power there is 80 %.
    let p = effect_power(d2, sigma, 12, 2, 9, alpha).unwrap();
    assert!((p.power - 0.8).abs() < 1e-8);
}

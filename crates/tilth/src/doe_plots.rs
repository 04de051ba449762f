//! Pictures of a DOE analysis (`tilth doe analyze --plots DIR`): the Pareto chart of the terms'
//! t-values with the t and Bonferroni limits, predicted vs actual, and response-surface contours
//! for every pair of factors of a 2FI or quadratic model (the others held at their centre), in
//! actual units when the factor ranges are known (the paper's Fig. 5).

use std::path::{Path, PathBuf};

use statrs::distribution::{ContinuousCDF, StudentsT};
use tilth_doe::{Analysis, FittedModel, ModelKind};
use tilth_plot::{
    pareto_of_effects, predicted_vs_actual, response_surface_contour, ContourPlot, ParetoChart,
    PredictedVsActual, Threshold,
};

/// Write the pictures into `dir` (created) as `EXT` files (png or svg); returns the files.
pub fn write(
    dir: &Path,
    ext: &str,
    m: &FittedModel,
    a: &Analysis,
    alpha: f64,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut out = Vec::new();
    // Pareto of |t| with the two-sided t limit and the Bonferroni limit (Design-Expert's chart)
    let terms: Vec<String> = a.terms.iter().map(|t| t.name.clone()).collect();
    let t_values: Vec<f64> = a.terms.iter().map(|t| t.t_value.unwrap_or(0.0)).collect();
    let mut chart = ParetoChart::new(
        format!("Pareto chart of {} (t-values)", a.response),
        terms,
        t_values,
    );
    let df = a.residual.df as f64;
    if df > 0.0 {
        let t = StudentsT::new(0.0, 1.0, df)?;
        let k = a.terms.len().max(1) as f64;
        chart.thresholds.push(Threshold {
            label: format!("t limit (α = {alpha})"),
            value: t.inverse_cdf(1.0 - alpha / 2.0),
        });
        chart.thresholds.push(Threshold {
            label: "Bonferroni limit".into(),
            value: t.inverse_cdf(1.0 - alpha / (2.0 * k)),
        });
    }
    let f = dir.join(format!("pareto.{ext}"));
    pareto_of_effects(&f, &chart)?;
    out.push(f);

    let f = dir.join(format!("predicted_vs_actual.{ext}"));
    let mut p =
        PredictedVsActual::new(a.response.clone(), "", m.observed.clone(), m.fitted.clone());
    p.title = format!(
        "{}: predicted vs actual (R² = {:.4})",
        a.response, a.r_squared
    );
    predicted_vs_actual(&f, &p)?;
    out.push(f);

    if m.spec.kind == ModelKind::Linear {
        return Ok(out);
    }
    let k = m.spec.factors.len();
    let ranges = m.ranges.clone();
    let actual = |j: usize, c: f64| ranges.as_ref().map_or(c, |r| r[j].to_actual(c));
    let coded = |j: usize, v: f64| ranges.as_ref().map_or(v, |r| r[j].to_coded(v));
    let unit = if ranges.is_some() { "" } else { " (coded)" };
    for i in 0..k {
        for j in i + 1..k {
            let f_ij = |x: f64, y: f64| {
                let mut c = vec![0.0; k];
                c[i] = coded(i, x);
                c[j] = coded(j, y);
                m.predict_coded(&c)
            };
            let names = &m.spec.factors;
            let mut plot = ContourPlot::new(
                format!(
                    "{} over {} and {} (others at centre)",
                    a.response, names[i], names[j]
                ),
                format!("{}{unit}", names[i]),
                format!("{}{unit}", names[j]),
                a.response.clone(),
                (actual(i, -1.0), actual(i, 1.0)),
                (actual(j, -1.0), actual(j, 1.0)),
                &f_ij,
            );
            let pts = &m.points;
            plot.design_points = (0..m.observed.len())
                .map(|r| (actual(i, pts[r * k + i]), actual(j, pts[r * k + j])))
                .collect();
            let f = dir.join(format!("contour_{}_{}.{ext}", names[i], names[j]));
            response_surface_contour(&f, &plot)?;
            out.push(f);
        }
    }
    Ok(out)
}

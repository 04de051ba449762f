//! Pictures of a DOE analysis (`tilth doe analyze --plots DIR`), as Design-Expert shows them:
//! - effects: the Pareto chart of the terms' t-values with the t and Bonferroni limits, and the
//!   half-normal plot of the effects with Lenth's error line;
//! - diagnostics: normal plot of the externally studentized residuals, residuals vs predicted,
//!   residuals vs run, Cook's distance, leverage and DFFITS vs run (limit lines; runs beyond
//!   them red and labelled), predicted vs actual, the Box-Cox plot;
//! - response surfaces (2FI and quadratic models): a contour plot and a 3-D surface for every
//!   pair of factors, the others held at their centre, in actual units when the factor ranges
//!   are known (the paper's Fig. 5).
//!
//! and of an optimisation (`tilth doe optimize --plots DIR`): contours of Derringer
//! desirability over every factor pair, the other factors held at the best solution.

use std::path::{Path, PathBuf};

use statrs::distribution::{ContinuousCDF, StudentsT};
use tilth_doe::optimize::desirability;
use tilth_doe::{Analysis, FittedModel, ModelKind, Optimization};
use tilth_plot::{
    box_cox_chart, diagnostic_chart, pareto_of_effects, predicted_vs_actual, probability_plot,
    response_surface_3d, response_surface_contour, BoxCoxChart, ContourPlot, DiagnosticChart,
    Levels, LimitLine, ParetoChart, PredictedVsActual, ProbabilityPlot, ReferenceLine, Response2d,
    SurfacePlot, Threshold, FLAG_COLOR, NEGATIVE_COLOR, POSITIVE_COLOR,
};

/// Axis names of the pictures.
#[derive(Debug, Clone)]
pub struct PlotLabels {
    /// Long axis label per model factor: `C — soil-soil coefficient of rolling friction`.
    pub factor_long: Vec<String>,
    /// Short axis label per model factor: `G (J/m²)`.
    pub factor_short: Vec<String>,
    /// The response with its unit: `Q (kg)`.
    pub response: String,
    /// The response's unit alone (may be empty).
    pub response_unit: String,
}

impl PlotLabels {
    /// Labels from the ranges file's units and descriptions (`labels`, any order), the model's
    /// factor names, and the response name and unit.
    pub fn new(
        factors: &[String],
        labels: &[tilth_doe::factor::FactorLabel],
        response: &str,
        unit: Option<&str>,
    ) -> Self {
        let find = |n: &String| labels.iter().find(|l| &l.name == n);
        let factor_long = factors
            .iter()
            .map(|n| find(n).map_or(n.clone(), |l| l.axis_label()))
            .collect();
        let factor_short = factors
            .iter()
            .map(|n| match find(n).and_then(|l| l.unit.as_deref()) {
                Some(u) => format!("{n} ({})", tilth_doe::factor::pretty_unit(u)),
                None => n.clone(),
            })
            .collect();
        let response_unit = unit.map(tilth_doe::factor::pretty_unit).unwrap_or_default();
        PlotLabels {
            factor_long,
            factor_short,
            response: if response_unit.is_empty() {
                response.to_string()
            } else {
                format!("{response} ({response_unit})")
            },
            response_unit,
        }
    }
}

/// Write the pictures of analysis `a` of fit `m` into `dir` (created) as `ext` files (png or
/// svg); returns the files.
pub fn write(
    dir: &Path,
    ext: &str,
    m: &FittedModel,
    a: &Analysis,
    alpha: f64,
    labels: &PlotLabels,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut out = Vec::new();
    let file = |name: &str| dir.join(format!("{name}.{ext}"));
    if !a.terms.is_empty() {
        effects(&file, a, alpha, &mut out)?;
    }
    let f = file("predicted_vs_actual");
    let unit = labels.response_unit.clone();
    let mut p = PredictedVsActual::new(
        a.response.clone(),
        unit,
        m.observed.clone(),
        m.fitted.clone(),
    );
    p.title = format!(
        "{}: predicted vs actual (R² = {:.4})",
        a.response, a.r_squared
    );
    predicted_vs_actual(&f, &p)?;
    out.push(f);
    residuals(&file, a, labels, &mut out)?;
    if m.spec.kind != ModelKind::Linear && m.spec.n_factors() >= 2 {
        surfaces(&file, m, a, labels, &mut out)?;
    }
    Ok(out)
}

/// The Pareto chart and the half-normal plot of effects.
fn effects(
    file: &dyn Fn(&str) -> PathBuf,
    a: &Analysis,
    alpha: f64,
    out: &mut Vec<PathBuf>,
) -> anyhow::Result<()> {
    // Pareto of |t| with the two-sided t limit and the Bonferroni limit (Design-Expert's chart)
    let terms: Vec<String> = a.terms.iter().map(|t| t.name.clone()).collect();
    let t_values: Vec<f64> = a.terms.iter().map(|t| t.t_value.unwrap_or(0.0)).collect();
    let mut chart = ParetoChart::new(
        format!("Pareto chart of {} (t-values)", a.response),
        terms.clone(),
        t_values.clone(),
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
    let f = file("pareto");
    pareto_of_effects(&f, &chart)?;
    out.push(f);

    // Half-normal plot: effects when every term has the same standard error (an orthogonal
    // two-level design, Design-Expert's plot), else the t-values, which are comparable.
    let se0 = a.terms[0].std_error;
    let orthogonal = a
        .terms
        .iter()
        .all(|t| (t.std_error - se0).abs() <= 1e-9 * se0.abs().max(1e-300));
    let (values, what) = if orthogonal {
        (
            a.terms.iter().map(|t| t.effect).collect::<Vec<_>>(),
            "|Effect|",
        )
    } else {
        (t_values, "|t-value|")
    };
    if values.len() >= 2 {
        let mut h = ProbabilityPlot::half_normal(
            format!(
                "Half-normal plot of {} ({})",
                a.response,
                what.trim_matches('|')
            ),
            what,
            values.clone(),
        );
        h.labels = terms;
        h.colors = values
            .iter()
            .map(|v| {
                if *v >= 0.0 {
                    POSITIVE_COLOR
                } else {
                    NEGATIVE_COLOR
                }
            })
            .collect();
        h.color_legend = vec![
            (POSITIVE_COLOR, "positive".into()),
            (NEGATIVE_COLOR, "negative".into()),
        ];
        if let Some(pse) = tilth_doe::effects::lenth_pse(&values) {
            h.reference = ReferenceLine::ThroughOrigin { slope: pse };
            h.reference_label = format!(
                "error line (Lenth PSE = {})",
                tilth_doe::report::fmt_sig(pse, 3)
            );
        }
        let f = file("half_normal");
        probability_plot(&f, &h)?;
        out.push(f);
    }
    Ok(())
}

/// The residual and influence diagnostics and the Box-Cox plot.
fn residuals(
    file: &dyn Fn(&str) -> PathBuf,
    a: &Analysis,
    labels: &PlotLabels,
    out: &mut Vec<PathBuf>,
) -> anyhow::Result<()> {
    let d = &a.diagnostics;
    let lim = &d.limits;
    let name = &a.response;
    let t_runs: Vec<_> = d
        .runs
        .iter()
        .filter_map(|r| r.externally_studentized_residual.map(|t| (r, t)))
        .collect();
    let t_limits = |l: Option<f64>| -> Vec<LimitLine> {
        l.map(|v| {
            let label = format!("outlier limits ±{v:.2} (Bonferroni t, α = 0.05)");
            vec![
                LimitLine {
                    label: label.clone(),
                    value: v,
                },
                LimitLine { label, value: -v },
            ]
        })
        .unwrap_or_default()
    };
    if t_runs.len() >= 2 {
        let tv: Vec<f64> = t_runs.iter().map(|(_, t)| *t).collect();
        let flagged = |t: f64| lim.externally_studentized.is_some_and(|l| t.abs() > l);
        let mut np = ProbabilityPlot::normal(
            format!("Normal plot of residuals ({name})"),
            "Externally studentized residuals",
            tv.clone(),
        );
        np.labels = t_runs
            .iter()
            .map(|(r, t)| {
                if flagged(*t) {
                    format!("run {}", r.run_order)
                } else {
                    String::new()
                }
            })
            .collect();
        // Blue, as the other charts' runs; red beyond the outlier limits.
        np.colors = tv
            .iter()
            .map(|&t| {
                if flagged(t) {
                    FLAG_COLOR
                } else {
                    NEGATIVE_COLOR
                }
            })
            .collect();
        let f = file("normal_residuals");
        probability_plot(&f, &np)?;
        out.push(f);

        let run_labels: Vec<String> = t_runs
            .iter()
            .map(|(r, _)| r.run_order.to_string())
            .collect();
        let mut c = DiagnosticChart::new(
            format!("Residuals vs predicted ({name})"),
            format!("Predicted {}", labels.response),
            "Externally studentized residuals",
            t_runs.iter().map(|(r, _)| r.predicted).collect(),
            tv.clone(),
        );
        c.limits = t_limits(lim.externally_studentized);
        c.labels = run_labels.clone();
        c.zero_line = true;
        let f = file("residuals_vs_predicted");
        diagnostic_chart(&f, &c)?;
        out.push(f);

        let mut c = DiagnosticChart::new(
            format!("Residuals vs run ({name})"),
            "Run number",
            "Externally studentized residuals",
            t_runs.iter().map(|(r, _)| r.run_order as f64).collect(),
            tv,
        );
        c.limits = t_limits(lim.externally_studentized);
        c.labels = run_labels;
        c.zero_line = true;
        c.connect = true;
        c.integer_x = true;
        let f = file("residuals_vs_run");
        diagnostic_chart(&f, &c)?;
        out.push(f);
    }

    let by_run = |title: String,
                  y_label: &str,
                  pick: &dyn Fn(&tilth_doe::RunDiagnostic) -> Option<f64>,
                  limits: Vec<LimitLine>,
                  two_sided: bool|
     -> Option<DiagnosticChart> {
        let rows: Vec<(f64, f64)> = d
            .runs
            .iter()
            .filter_map(|r| pick(r).map(|v| (r.run_order as f64, v)))
            .collect();
        if rows.is_empty() {
            return None;
        }
        let mut c = DiagnosticChart::new(
            title,
            "Run number",
            y_label,
            rows.iter().map(|q| q.0).collect(),
            rows.iter().map(|q| q.1).collect(),
        );
        c.labels = rows.iter().map(|q| format!("{}", q.0 as usize)).collect();
        c.limits = limits;
        c.two_sided = two_sided;
        c.connect = true;
        c.integer_x = true;
        c.zero_line = two_sided;
        Some(c)
    };
    let cook_limit: Vec<LimitLine> = lim
        .cooks_distance
        .map(|v| {
            vec![LimitLine {
                label: format!("limit {v:.3} (median of F(p, n − p))"),
                value: v,
            }]
        })
        .unwrap_or_default();
    let charts = [
        (
            "cooks_distance",
            by_run(
                format!("Cook's distance vs run ({name})"),
                "Cook's distance",
                &|r| r.cooks_distance,
                cook_limit,
                false,
            ),
        ),
        (
            "leverage",
            by_run(
                format!("Leverage vs run ({name})"),
                "Leverage",
                &|r| Some(r.leverage),
                vec![LimitLine {
                    label: format!("2 × average leverage = {:.3}", lim.leverage),
                    value: lim.leverage,
                }],
                false,
            ),
        ),
        (
            "dffits",
            by_run(
                format!("DFFITS vs run ({name})"),
                "DFFITS",
                &|r| r.dffits,
                {
                    let label = format!("limits ±2√(p/n) = ±{:.3}", lim.dffits);
                    vec![
                        LimitLine {
                            label: label.clone(),
                            value: lim.dffits,
                        },
                        LimitLine {
                            label,
                            value: -lim.dffits,
                        },
                    ]
                },
                true,
            ),
        ),
    ];
    for (stem, chart) in charts {
        if let Some(c) = chart {
            let f = file(stem);
            diagnostic_chart(&f, &c)?;
            out.push(f);
        }
    }

    if let Some(b) = &a.box_cox {
        let c = BoxCoxChart {
            title: format!(
                "Box-Cox plot for {name} — recommended transform: {} (λ = {})",
                b.recommended_transform,
                tilth_doe::report::fmt_sig(b.recommended_lambda, 3)
            ),
            lambda: b.curve.iter().map(|q| q.lambda).collect(),
            ln_residual_ss: b.curve.iter().map(|q| q.ln_residual_ss).collect(),
            best: b.lambda_best,
            current: b.current_lambda,
            ci: (b.ci_low, b.ci_high),
            ln_ss_limit: b.ln_residual_ss_limit,
            confidence_percent: (1.0 - b.alpha) * 100.0,
            size: tilth_plot::DEFAULT_SIZE,
        };
        let f = file("box_cox");
        box_cox_chart(&f, &c)?;
        out.push(f);
    }
    Ok(())
}

/// A factor's coded ↔ plotted (actual when ranges are known) conversion.
struct Axes<'a> {
    m: &'a FittedModel,
}

impl Axes<'_> {
    fn actual(&self, j: usize, c: f64) -> f64 {
        self.m.ranges.as_ref().map_or(c, |r| r[j].to_actual(c))
    }
    fn coded(&self, j: usize, v: f64) -> f64 {
        self.m.ranges.as_ref().map_or(v, |r| r[j].to_coded(v))
    }
    fn suffix(&self) -> &'static str {
        if self.m.ranges.is_some() {
            ""
        } else {
            " (coded)"
        }
    }
}

/// Contour and 3-D surface for each factor pair.
fn surfaces(
    file: &dyn Fn(&str) -> PathBuf,
    m: &FittedModel,
    a: &Analysis,
    labels: &PlotLabels,
    out: &mut Vec<PathBuf>,
) -> anyhow::Result<()> {
    let k = m.spec.factors.len();
    let ax = Axes { m };
    let names = &m.spec.factors;
    let pts = &m.points;
    for i in 0..k {
        for j in i + 1..k {
            let f_ij = |x: f64, y: f64| {
                let mut c = vec![0.0; k];
                c[i] = ax.coded(i, x);
                c[j] = ax.coded(j, y);
                m.predict_coded(&c)
            };
            let xr = (ax.actual(i, -1.0), ax.actual(i, 1.0));
            let yr = (ax.actual(j, -1.0), ax.actual(j, 1.0));
            let title = format!(
                "{} over {} and {} (others at centre)",
                a.response, names[i], names[j]
            );
            let mut plot = ContourPlot::new(
                title,
                format!("{}{}", labels.factor_long[i], ax.suffix()),
                format!("{}{}", labels.factor_long[j], ax.suffix()),
                labels.response.clone(),
                xr,
                yr,
                &f_ij,
            );
            plot.design_points = (0..m.observed.len())
                .map(|r| (ax.actual(i, pts[r * k + i]), ax.actual(j, pts[r * k + j])))
                .collect();
            let f = file(&format!("contour_{}_{}", names[i], names[j]));
            response_surface_contour(&f, &plot)?;
            out.push(f);

            // The same response as a surface, with the short factor names on its axes and
            // their full names in a key.
            let mut s = SurfacePlot::new(Response2d {
                x_label: format!("{}{}", labels.factor_short[i], ax.suffix()),
                y_label: format!("{}{}", labels.factor_short[j], ax.suffix()),
                ..plot.response.clone()
            });
            s.key = [i, j]
                .iter()
                .filter(|&&q| labels.factor_long[q] != labels.factor_short[q])
                .map(|&q| format!("{}{}", labels.factor_long[q], ax.suffix()))
                .collect();
            // The runs that lie on this slice (the other factors at their centre).
            s.points = (0..m.observed.len())
                .filter(|&r| (0..k).all(|q| q == i || q == j || pts[r * k + q].abs() < 1e-9))
                .map(|r| {
                    (
                        ax.actual(i, pts[r * k + i]),
                        ax.actual(j, pts[r * k + j]),
                        m.observed[r],
                    )
                })
                .collect();
            let f = file(&format!("surface_{}_{}", names[i], names[j]));
            response_surface_3d(&f, &s)?;
            out.push(f);
        }
    }
    Ok(())
}

/// Contours of desirability over every factor pair of an optimisation, the other factors held
/// at the best solution, which is marked. Returns the files.
pub fn write_desirability(
    dir: &Path,
    ext: &str,
    m: &FittedModel,
    o: &Optimization,
    labels: &PlotLabels,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut out = Vec::new();
    let Some(best) = o.solutions.first() else {
        return Ok(out);
    };
    let k = m.spec.factors.len();
    let ax = Axes { m };
    let names = &m.spec.factors;
    let goal_text = match o.goal {
        // as the user gave it (f64's shortest round-trip form: 3.23, not 3.23000)
        tilth_doe::Goal::Target { value } => format!("target {value}"),
        tilth_doe::Goal::Minimize => "minimise".into(),
        tilth_doe::Goal::Maximize => "maximise".into(),
        tilth_doe::Goal::Range { low, high } => format!("in [{low}, {high}]"),
    };
    for i in 0..k {
        for j in i + 1..k {
            let d_ij = |x: f64, y: f64| {
                let mut c = best.coded.clone();
                c[i] = ax.coded(i, x);
                c[j] = ax.coded(j, y);
                desirability(
                    o.goal,
                    m.predict_coded(&c),
                    o.reachable_min,
                    o.reachable_max,
                )
            };
            let held: Vec<String> = (0..k)
                .filter(|&q| q != i && q != j)
                .map(|q| {
                    format!(
                        "{} = {}",
                        names[q],
                        tilth_doe::report::fmt_sig(ax.actual(q, best.coded[q]), 4)
                    )
                })
                .collect();
            let title = if held.is_empty() {
                format!("Desirability ({goal_text})")
            } else {
                format!("Desirability ({goal_text}), {}", held.join(", "))
            };
            let mut plot = ContourPlot::new(
                title,
                format!("{}{}", labels.factor_long[i], ax.suffix()),
                format!("{}{}", labels.factor_long[j], ax.suffix()),
                "Desirability (-)",
                (ax.actual(i, -1.0), ax.actual(i, 1.0)),
                (ax.actual(j, -1.0), ax.actual(j, 1.0)),
                &d_ij,
            );
            plot.levels = Levels::Values(vec![0.2, 0.4, 0.6, 0.8, 0.9, 0.95]);
            plot.markers = vec![(
                ax.actual(i, best.coded[i]),
                ax.actual(j, best.coded[j]),
                format!("solution 1: d = {:.3}", best.desirability),
            )];
            let f = dir.join(format!("desirability_{}_{}.{ext}", names[i], names[j]));
            response_surface_contour(&f, &plot)?;
            out.push(f);
        }
    }
    Ok(out)
}

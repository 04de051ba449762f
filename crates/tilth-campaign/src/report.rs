//! The campaign report: `report.md` and `report.html` (self-contained: the PNG charts are
//! embedded as base64 data URIs) with the factor table, the Plackett-Burman table with effects
//! and p-values, the Pareto chart, the response-surface ANOVA and equations in coded and
//! actual units, contours, predicted vs actual, the candidates with their verified responses,
//! the time series of the chosen run (when its directory has `timeseries.csv`), and at the end
//! the chosen parameters and the relative error. Both files are rendered from one list of
//! blocks, so they say the same thing.

use crate::campaign::Campaign;
use crate::error::{CampaignError, Result};
use crate::result::*;
use base64::Engine;
use std::path::{Path, PathBuf};
use tilth_plot::{
    pareto_of_effects, predicted_vs_actual, response_surface_contour, time_series, ContourPlot,
    ParetoChart, PredictedVsActual, Series, Threshold, TimeSeriesChart,
};

/// A number with 4 significant digits (scientific for very small or large magnitudes).
pub fn num(x: f64) -> String {
    tilth_doe::report::fmt_sig(x, 4)
}

/// A coded level: `+1`, `-1`, `0`, or 4 decimals (axial points, refinement boxes).
fn coded(v: f64) -> String {
    if v == v.round() {
        if v == 0.0 {
            "0".into()
        } else {
            format!("{v:+}")
        }
    } else {
        format!("{v:+.4}")
    }
}

/// The target as written when the campaign file gives it (every digit), else (a mean of
/// runs) with 4 significant digits.
pub fn target_value_text(kind: Option<&str>, t: f64) -> String {
    match kind {
        None | Some("value") | Some("measured") => format!("{t}"),
        _ => num(t),
    }
}

fn opt(x: Option<f64>) -> String {
    x.map(num).unwrap_or_default()
}

fn pval(p: Option<f64>) -> String {
    tilth_doe::report::fmt_p(p)
}

/// A piece of the report.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// Heading of level 1–3.
    Heading(usize, String),
    /// A paragraph.
    Para(String),
    /// A table: header and rows.
    Table(Vec<String>, Vec<Vec<String>>),
    /// A picture: caption and file (relative to the campaign directory).
    Image(String, PathBuf),
    /// Preformatted text.
    Code(String),
}

/// Markdown of the blocks.
pub fn to_markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    for b in blocks {
        match b {
            Block::Heading(l, t) => s += &format!("{} {t}\n\n", "#".repeat(*l)),
            Block::Para(t) => s += &format!("{t}\n\n"),
            Block::Table(h, rows) => {
                s += &format!("| {} |\n", h.join(" | "));
                s += &format!("|{}\n", "---|".repeat(h.len()));
                for r in rows {
                    s += &format!("| {} |\n", r.join(" | "));
                }
                s += "\n";
            }
            Block::Image(c, p) => s += &format!("![{c}]({})\n\n", p.to_string_lossy()),
            Block::Code(t) => s += &format!("```\n{t}\n```\n\n"),
        }
    }
    s
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Self-contained HTML of the blocks; pictures are read from under `root` and embedded.
pub fn to_html(title: &str, blocks: &[Block], root: &Path) -> Result<String> {
    let mut s = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>\n\
         body {{ font-family: sans-serif; max-width: 62em; margin: 2em auto; padding: 0 1em; }}\n\
         table {{ border-collapse: collapse; margin: 1em 0; }}\n\
         th, td {{ border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: right; }}\n\
         th {{ background: #eee; }}\nimg {{ max-width: 100%; }}\npre {{ background: #f6f6f6; padding: 0.6em; white-space: pre-wrap; }}\n\
         </style>\n</head>\n<body>\n",
        esc(title)
    );
    for b in blocks {
        match b {
            Block::Heading(l, t) => s += &format!("<h{l}>{}</h{l}>\n", esc(t)),
            Block::Para(t) => s += &format!("<p>{}</p>\n", esc(t)),
            Block::Table(h, rows) => {
                s += "<table>\n<tr>";
                for c in h {
                    s += &format!("<th>{}</th>", esc(c));
                }
                s += "</tr>\n";
                for r in rows {
                    s += "<tr>";
                    for c in r {
                        s += &format!("<td>{}</td>", esc(c));
                    }
                    s += "</tr>\n";
                }
                s += "</table>\n";
            }
            Block::Image(c, p) => {
                let path = root.join(p);
                let bytes = std::fs::read(&path).map_err(CampaignError::io(&path))?;
                let b64 = base64::engine::general_purpose::STANDARD.encode(bytes);
                s += &format!(
                    "<figure><img alt=\"{0}\" src=\"data:image/png;base64,{b64}\"><figcaption>{0}</figcaption></figure>\n",
                    esc(c)
                );
            }
            Block::Code(t) => s += &format!("<pre>{}</pre>\n", esc(t)),
        }
    }
    s += "</body>\n</html>\n";
    Ok(s)
}

/// Value of a polynomial given by term names (`A`, `A:B`, `A^2`) and coefficients at the coded
/// point `x` of the factors `names`.
pub fn eval_terms(intercept: f64, terms: &[TermResult], names: &[String], x: &[f64]) -> f64 {
    let val = |n: &str| names.iter().position(|m| m == n).map_or(0.0, |i| x[i]);
    intercept
        + terms
            .iter()
            .map(|t| {
                let m: f64 = t
                    .name
                    .split(':')
                    .map(|p| match p.strip_suffix("^2") {
                        Some(b) => val(b).powi(2),
                        None => val(p),
                    })
                    .product();
                t.coefficient * m
            })
            .sum::<f64>()
}

/// Whether a response's name ends in its unit (`adhered_mass_kg` in kg).
fn names_its_unit(name: &str, unit: &str) -> bool {
    !unit.is_empty() && name.ends_with(&format!("_{unit}"))
}

/// A response with its unit for an axis or a column: `Q (kg)`, but `adhered_mass_kg` as it is.
fn response_label(name: &str, unit: &str) -> String {
    if unit.is_empty() || names_its_unit(name, unit) {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

fn plot_err(path: &Path) -> impl FnOnce(tilth_plot::PlotError) -> CampaignError + '_ {
    move |source| CampaignError::Plot {
        path: path.to_path_buf(),
        source,
    }
}

fn anova_table(rows: &[AnovaLine]) -> Block {
    Block::Table(
        [
            "Source",
            "Sum of squares",
            "df",
            "Mean square",
            "F value",
            "p-value",
            "",
        ]
        .map(String::from)
        .to_vec(),
        rows.iter()
            .map(|r| {
                vec![
                    r.source.clone(),
                    num(r.sum_of_squares),
                    r.df.to_string(),
                    opt(r.mean_square),
                    opt(r.f_value),
                    pval(r.p_value),
                    tilth_doe::report::stars(r.p_value).to_string(),
                ]
            })
            .collect(),
    )
}

fn stats_para(s: &FitStats) -> Block {
    Block::Para(format!(
        "R² = {:.4}, adjusted R² = {:.4}, predicted R² = {}, CV = {:.2} %, adequate precision = {:.3}, \
         std. dev. = {}, mean = {}, model p = {}{}.",
        s.r_squared,
        s.adj_r_squared,
        s.pred_r_squared.map_or("n/a".into(), |v| format!("{v:.4}")),
        s.cv_percent,
        s.adequate_precision,
        num(s.std_dev),
        num(s.mean),
        pval(s.model_p_value),
        s.lack_of_fit_p_value.map_or(String::new(), |p| format!(", lack of fit p = {}", pval(Some(p))))
    ))
}

/// A run table: the run, its coded levels, the response, and — when any run's summary says how
/// its response was read — whether it was at rest.
fn run_table(coded_names: &[String], resp: &str, runs: &[RunResult]) -> Block {
    let rest = runs.iter().any(|r| r.rest.is_some());
    let mut h = vec!["Run".to_string()];
    h.extend(coded_names.iter().cloned());
    h.push(resp.to_string());
    if rest {
        h.push("At rest".into());
    }
    Block::Table(
        h,
        runs.iter()
            .map(|run| {
                let mut row = vec![run.name.clone()];
                row.extend(run.coded.iter().map(|v| coded(*v)));
                row.push(num(run.response));
                if rest {
                    row.push(crate::rest::flag(run.rest.as_ref()).into());
                }
                row
            })
            .collect(),
    )
}

fn interval_text(iv: &tilth_doe::MeanInterval) -> String {
    format!("[{}, {}]", num(iv.low), num(iv.high))
}

/// The target section: its kind, value, uncertainty and (twin) the runs at the known parameters.
fn target_blocks(r: &CampaignResult, b: &mut Vec<Block>) {
    let Some(t) = &r.target_detail else {
        return;
    };
    let unit = &r.unit;
    if t.kind == "value" {
        return;
    }
    b.push(Block::Heading(2, "Target".into()));
    let ci = t
        .interval
        .as_ref()
        .map(|iv| {
            format!(
                "; {:.0} % interval of the mean {} {unit}",
                100.0 * iv.confidence,
                interval_text(iv)
            )
        })
        .unwrap_or_default();
    let sd = t
        .std_dev
        .map(|s| format!(", standard deviation {} {unit}", num(s)))
        .unwrap_or_default();
    let n = t.n.map(|n| format!(" of {n} values")).unwrap_or_default();
    let what = match t.kind.as_str() {
        "twin" => format!(
            "A twin experiment: the target is the mean of {} runs of the base scenario at the known parameters {} (the others at their middle level)",
            t.runs.len(),
            t.parameters
                .iter()
                .filter(|p| r.factors.iter().any(|f| f.name == p.name && (p.value - 0.5 * (f.low + f.high)).abs() > 1e-12 * (f.high - f.low)))
                .map(|p| format!("{} = {}", p.name, num(p.value)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        "measured" => "A measured mean with the standard deviation of its measurements".into(),
        _ => "The mean of replicate measurements".into(),
    };
    b.push(Block::Para(format!(
        "{what}: mean{n} {} {unit}{sd}{ci}.",
        num(t.mean)
    )));
    if !t.runs.is_empty() {
        let names: Vec<String> = r.factors.iter().map(|f| f.name.clone()).collect();
        b.push(run_table(
            &names,
            &format!("{} ({unit})", r.response),
            &t.runs,
        ));
    } else if !t.values.is_empty() && t.kind == "replicates" {
        b.push(Block::Para(format!(
            "Measurements: {} {unit}.",
            t.values
                .iter()
                .map(|v| num(*v))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
}

/// The noise stage's section.
fn noise_blocks(r: &CampaignResult, b: &mut Vec<Block>) {
    let Some(n) = &r.noise else {
        return;
    };
    let unit = &r.unit;
    b.push(Block::Heading(
        2,
        "Noise: replicates at the centre point".into(),
    ));
    b.push(Block::Para(n.statement.clone()));
    let names: Vec<String> = r.factors.iter().map(|f| f.name.clone()).collect();
    b.push(run_table(
        &names,
        &format!("{} ({unit})", r.response),
        &n.runs,
    ));
    let stated = n.stated_effect_abs.is_some();
    let mut h: Vec<String> = ["Replicates per screening run", "Runs", "Residual df"]
        .map(String::from)
        .to_vec();
    h.push(format!(
        "Detectable effect at {:.0} % power ({unit})",
        100.0 * n.power
    ));
    h.push("% of centre mean".into());
    if stated {
        h.push(format!(
            "Power for {} {unit}",
            num(n.stated_effect_abs.unwrap_or(0.0))
        ));
    }
    h.push("Chosen".into());
    b.push(Block::Table(
        h,
        n.table
            .iter()
            .map(|l| {
                let mut row = vec![
                    l.replicates.to_string(),
                    l.runs.to_string(),
                    l.df.to_string(),
                    num(l.detectable_effect),
                    format!("{:.1}", l.detectable_percent),
                ];
                if stated {
                    row.push(
                        l.power
                            .map_or(String::new(), |p| format!("{:.1} %", 100.0 * p)),
                    );
                }
                row.push(if l.replicates == n.replicates {
                    "yes".into()
                } else {
                    String::new()
                });
                row
            })
            .collect(),
    ));
}

/// The `[tracking]` analysis: the correlation of the response with its reference over the
/// screening design points, and the points.
fn tracking_blocks(r: &CampaignResult, b: &mut Vec<Block>) {
    let Some(t) = &r.tracking else {
        return;
    };
    b.push(Block::Heading(
        3,
        format!("Does `{}` track `{}`?", r.response, t.reference),
    ));
    b.push(Block::Para(t.statement.clone()));
    b.push(Block::Table(
        vec![
            "Design point (runs)".into(),
            format!("{} (mean)", r.response),
            format!("{} (mean)", t.reference),
        ],
        t.points
            .iter()
            .map(|p| vec![p.runs.join(", "), num(p.response), num(p.reference)])
            .collect(),
    ));
}

/// The blocks of the report; draws the charts into `report/` under the campaign directory.
pub fn build(c: &Campaign, r: &CampaignResult) -> Result<Vec<Block>> {
    let dir = c.dir.join("report");
    std::fs::create_dir_all(&dir).map_err(CampaignError::io(&dir))?;
    let unit = &r.unit;
    let resp = response_label(&r.response, unit);
    let tv = target_value_text(r.target_detail.as_ref().map(|t| t.kind.as_str()), r.target);
    let mut b = vec![Block::Heading(
        1,
        format!("Calibration campaign `{}`", r.campaign),
    )];
    b.push(Block::Para(format!(
        "Response `{}` ({unit}); {} target {} {unit}; accepted relative error {:.2} %. {}",
        r.response,
        match r.target_detail.as_ref().map(|t| t.kind.as_str()) {
            Some("twin") => "twin-experiment",
            _ => "measured",
        },
        tv,
        100.0 * r.tolerance,
        r.conclusion
    )));
    if !r.not_at_rest.is_empty() {
        b.push(Block::Para(format!(
            "WARNING: {} run(s) were read while the soil was not at rest (their summary says at_rest = false): {}. \
             Their responses may still have been changing; see the run tables (column \"At rest\").",
            r.not_at_rest.len(),
            r.not_at_rest.join(", ")
        )));
    }
    b.push(Block::Heading(2, "Factors".into()));
    b.push(Block::Table(
        [
            "Factor",
            "Scenario path",
            "Low (−1)",
            "Middle (0)",
            "High (+1)",
            "Unit",
            "Description",
        ]
        .map(String::from)
        .to_vec(),
        r.factors
            .iter()
            .map(|f| {
                vec![
                    f.name.clone(),
                    f.path.clone(),
                    num(f.low),
                    num(0.5 * (f.low + f.high)),
                    num(f.high),
                    f.unit.clone(),
                    f.description.clone(),
                ]
            })
            .collect(),
    ));
    target_blocks(r, &mut b);
    noise_blocks(r, &mut b);
    // Screening.
    let s = &r.screening;
    b.push(Block::Heading(
        2,
        if s.replicates > 1 {
            format!(
                "Screening ({}, {} replicates of every run, α = {})",
                s.design, s.replicates, s.alpha
            )
        } else {
            format!("Screening ({}, α = {})", s.design, s.alpha)
        },
    ));
    if s.replicates > 1 {
        b.push(Block::Para(format!(
            "Every design run was made {} times (in blocks, each run with its own seed); the replicates' scatter is \
             the pure error of the ANOVA and the dummy columns its lack of fit.",
            s.replicates
        )));
    }
    let names: Vec<String> = r.factors.iter().map(|f| f.name.clone()).collect();
    b.push(run_table(&names, &resp, &s.runs));
    tracking_blocks(r, &mut b);
    b.push(Block::Table(
        [
            "Factor",
            "Effect",
            "Sum of squares",
            "Contribution %",
            "t value",
            "p-value",
            "Significant",
        ]
        .map(String::from)
        .to_vec(),
        s.terms
            .iter()
            .map(|t| {
                vec![
                    t.name.clone(),
                    num(t.effect),
                    num(t.sum_of_squares),
                    format!("{:.2}", t.contribution_percent),
                    opt(t.t_value),
                    pval(t.p_value),
                    if t.significant {
                        "yes".into()
                    } else {
                        "".into()
                    },
                ]
            })
            .collect(),
    ));
    b.push(stats_para(&s.stats));
    let pareto = PathBuf::from("report/pareto.png");
    let mut chart = ParetoChart::new(
        "Pareto chart of the screening effects",
        s.terms.iter().map(|t| t.name.clone()).collect(),
        s.terms.iter().map(|t| t.t_value.unwrap_or(0.0)).collect(),
    );
    if let Some(t) = s.t_limit {
        chart.thresholds.push(Threshold {
            label: format!("t-value limit (α = {})", s.alpha),
            value: t,
        });
    }
    pareto_of_effects(c.dir.join(&pareto), &chart).map_err(plot_err(&pareto))?;
    b.push(Block::Image(
        "Pareto chart of the screening effects (|t|), with the t-value limit".into(),
        pareto,
    ));
    b.push(Block::Para(format!(
        "Significant at α = {}: {}. Carried into the response surface: {}.{}",
        s.alpha,
        if s.significant.is_empty() {
            "none".into()
        } else {
            s.significant.join(", ")
        },
        s.surface_factors.join(", "),
        s.note
            .as_ref()
            .map(|n| format!(" {n}."))
            .unwrap_or_default()
    )));
    // Response-surface rounds.
    for round in &r.rounds {
        let title = if round.round == 0 {
            format!("Response surface ({})", round.design)
        } else {
            format!("Refinement round {} ({})", round.round, round.design)
        };
        b.push(Block::Heading(2, title));
        b.push(Block::Para(format!(
            "Varied: {}. Held at their middle level: {}.",
            round
                .ranges
                .iter()
                .map(|f| format!("{} ∈ [{}, {}]", f.name, num(f.low), num(f.high)))
                .collect::<Vec<_>>()
                .join(", "),
            if round.held.is_empty() {
                "none".into()
            } else {
                round
                    .held
                    .iter()
                    .map(|f| format!("{} = {}", f.name, num(f.value)))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        )));
        let names: Vec<String> = round.ranges.iter().map(|f| f.name.clone()).collect();
        b.push(run_table(&names, &resp, &round.runs));
        b.push(Block::Heading(3, "ANOVA of the quadratic model".into()));
        b.push(anova_table(&round.anova));
        b.push(stats_para(&round.stats));
        b.push(Block::Heading(3, "Equations".into()));
        b.push(Block::Code(format!(
            "coded units:  {}\nactual units: {}",
            round.equation_coded, round.equation_actual
        )));
        let tag = if round.round == 0 {
            String::new()
        } else {
            format!("-refine{}", round.round)
        };
        let pva = PathBuf::from(format!("report/predicted_vs_actual{tag}.png"));
        let fitted: Vec<f64> = round
            .runs
            .iter()
            .map(|run| eval_terms(round.intercept, &round.terms, &names, &run.coded))
            .collect();
        let mut chart = PredictedVsActual::new(
            r.response.clone(),
            if names_its_unit(&r.response, unit) {
                String::new()
            } else {
                unit.clone()
            },
            round.runs.iter().map(|x| x.response).collect(),
            fitted,
        );
        chart.labels = (1..=round.runs.len()).map(|i| i.to_string()).collect();
        predicted_vs_actual(c.dir.join(&pva), &chart).map_err(plot_err(&pva))?;
        b.push(Block::Image(
            "Predicted vs actual (design runs)".into(),
            pva,
        ));
        let k = names.len();
        for i in 0..k {
            for j in i + 1..k {
                let (fi, fj) = (&round.ranges[i], &round.ranges[j]);
                let f = |x: f64, y: f64| {
                    let mut p = vec![0.0; k];
                    p[i] = (x - 0.5 * (fi.low + fi.high)) / (0.5 * (fi.high - fi.low));
                    p[j] = (y - 0.5 * (fj.low + fj.high)) / (0.5 * (fj.high - fj.low));
                    eval_terms(round.intercept, &round.terms, &names, &p)
                };
                let path =
                    PathBuf::from(format!("report/contour{tag}-{}-{}.png", fi.name, fj.name));
                // `C — soil-soil rolling friction (-)`, as `tilth doe analyze --plots` labels
                let label = |n: &str| {
                    let f = r.factors.iter().find(|x| x.name == n);
                    tilth_doe::factor::FactorLabel {
                        name: n.to_string(),
                        unit: f.map(|x| x.unit.clone()),
                        description: f.map(|x| x.description.clone()),
                    }
                    .axis_label()
                };
                let mut plot = ContourPlot::new(
                    format!(
                        "{} over {} and {} (others at the centre)",
                        r.response, fi.name, fj.name
                    ),
                    label(&fi.name),
                    label(&fj.name),
                    resp.clone(),
                    (fi.low, fi.high),
                    (fj.low, fj.high),
                    &f,
                );
                plot.resolution = 61;
                plot.design_points = round
                    .runs
                    .iter()
                    .map(|run| {
                        (
                            fi.low + 0.5 * (run.coded[i] + 1.0) * (fi.high - fi.low),
                            fj.low + 0.5 * (run.coded[j] + 1.0) * (fj.high - fj.low),
                        )
                    })
                    .collect();
                response_surface_contour(c.dir.join(&path), &plot).map_err(plot_err(&path))?;
                b.push(Block::Image(
                    format!(
                        "Contours of {} over {} and {}",
                        r.response, fi.name, fj.name
                    ),
                    path,
                ));
            }
        }
        b.push(Block::Heading(
            3,
            "Candidate solutions and verification".into(),
        ));
        if let Some((lo, hi)) = round.reachable {
            let what = if r.target < lo || r.target > hi {
                format!(
                    "the target {} {unit} is out of reach, so the point nearest it (the model's {}) was verified",
                    tv,
                    if r.target > hi { "maximum" } else { "minimum" }
                )
            } else {
                format!("solutions of ŷ = {} {unit}", tv)
            };
            b.push(Block::Para(format!(
                "The model reaches [{}, {}] {unit} over this box; {what}:",
                num(lo),
                num(hi),
            )));
        }
        if round.candidates.len() > 1 {
            b.push(Block::Para(format!(
                "The optimiser found {} distinct points of the solution set; the {} candidates were picked from them \
                 farthest point first (coded units), the closest two {} apart.",
                round.solutions_found,
                round.candidates.len(),
                round.candidate_spacing.map_or("n/a".into(), num)
            )));
        }
        let with_iv = round
            .candidates
            .iter()
            .any(|c| c.interval.is_some() || c.values.len() > 1 || c.prediction.is_some());
        let conf = round
            .candidates
            .iter()
            .find_map(|c| c.interval.as_ref().map(|i| i.confidence))
            .or_else(|| {
                round
                    .candidates
                    .iter()
                    .find_map(|c| c.prediction.as_ref().map(|p| 1.0 - p.alpha))
            })
            .unwrap_or(0.95);
        let mut h = vec!["Run".to_string()];
        h.extend(names.iter().cloned());
        h.extend([
            format!("Predicted ({unit})"),
            format!("Verified ({unit})"),
            "Relative error %".into(),
        ]);
        if with_iv {
            h.extend([
                "Runs".into(),
                format!("{:.0} % CI of the verified mean", 100.0 * conf),
                "Target in CI".into(),
                format!("Model {:.0} % PI", 100.0 * conf),
            ]);
        }
        b.push(Block::Table(
            h,
            round
                .candidates
                .iter()
                .map(|cand| {
                    let mut row = vec![cand.run.clone()];
                    row.extend(cand.actual.iter().map(|v| num(*v)));
                    row.extend([
                        num(cand.predicted),
                        num(cand.verified),
                        format!("{:.2}", 100.0 * cand.relative_error),
                    ]);
                    if with_iv {
                        row.extend([
                            cand.values.len().max(1).to_string(),
                            cand.interval.as_ref().map_or(String::new(), interval_text),
                            match cand.target_in_interval {
                                Some(true) => "yes".into(),
                                Some(false) => "NO".into(),
                                None => String::new(),
                            },
                            cand.prediction.as_ref().map_or(String::new(), |p| {
                                format!("[{}, {}]", num(p.pi_low), num(p.pi_high))
                            }),
                        ]);
                    }
                    row
                })
                .collect(),
        ));
        if let Some(src) = round
            .candidates
            .iter()
            .find_map(|c| c.interval_source.clone())
        {
            b.push(Block::Para(format!(
                "The interval of a verified mean uses {src}; the model's prediction interval (PI) is that of the mean \
                 of as many future runs at the candidate."
            )));
        }
        if let Some(tw) = &round.twin {
            b.push(Block::Para(twin_text(
                tw,
                &names,
                unit,
                r.target,
                r.tolerance,
            )));
        }
    }
    // The chosen set.
    b.push(Block::Heading(2, "Chosen parameters".into()));
    match &r.chosen {
        Some(ch) => {
            if let Some(p) = time_series_chart(c, &ch.run, &r.response)? {
                b.push(Block::Image(
                    format!("Time series of the chosen run {}", ch.run),
                    p,
                ));
            }
            b.push(Block::Table(
                ["Factor", "Scenario path", "Value", "Unit"]
                    .map(String::from)
                    .to_vec(),
                ch.parameters
                    .iter()
                    .map(|p| vec![p.name.clone(), p.path.clone(), num(p.value), p.unit.clone()])
                    .collect(),
            ));
            b.push(Block::Para(format!(
                "Verification run {}: {} = {} {unit} (predicted {} {unit}) against the target {} {unit}: \
                 relative error {:.2} % ({} the tolerance of {:.2} %).{}",
                if ch.values.len() > 1 {
                    format!("{} and its {} replicates (mean)", ch.run, ch.values.len() - 1)
                } else {
                    ch.run.clone()
                },
                r.response,
                num(ch.verified),
                num(ch.predicted),
                tv,
                100.0 * ch.relative_error,
                if r.within_tolerance { "within" } else { "NOT within" },
                100.0 * r.tolerance,
                chosen_interval_text(ch, unit)
            )));
        }
        None => b.push(Block::Para(r.conclusion.clone())),
    }
    Ok(b)
}

/// The verified mean's interval, the target's place in it and the model's prediction interval.
fn chosen_interval_text(ch: &Chosen, unit: &str) -> String {
    let mut s = String::new();
    if let (Some(iv), Some(inside)) = (&ch.interval, ch.target_in_interval) {
        s += &format!(
            " Verified mean {} {unit}, {:.0} % confidence interval {} {unit}: the target lies {} it.",
            num(ch.verified),
            100.0 * iv.confidence,
            interval_text(iv),
            if inside { "inside" } else { "OUTSIDE" }
        );
    }
    if let Some(p) = &ch.prediction {
        s += &format!(
            " The model's {:.0} % prediction interval for the mean of {} run{} there: [{}, {}] {unit}.",
            100.0 * (1.0 - p.alpha),
            p.replicates,
            if p.replicates == 1 { "" } else { "s" },
            num(p.pi_low),
            num(p.pi_high)
        );
    }
    s
}

/// Where the twin's known parameters lie relative to the round's solution set, in words.
fn twin_text(tw: &TwinLocation, names: &[String], unit: &str, target: f64, tol: f64) -> String {
    let at = names
        .iter()
        .zip(&tw.coded)
        .map(|(n, c)| format!("{n} = {c:+.3}"))
        .collect::<Vec<_>>()
        .join(", ");
    let mut s = format!(
        "Twin experiment: the known parameters lie at {at} (coded){}; the model predicts {} {unit} there, {:+.2} % \
         from the target {} {unit}",
        if tw.inside_box { "" } else { ", OUTSIDE this box" },
        num(tw.predicted),
        100.0 * tw.relative_deviation,
        num(target)
    );
    if !tw.held_elsewhere.is_empty() {
        s += &format!(
            "; but {} {} held at the middle level while the known value differs, so this model cannot contain them",
            tw.held_elsewhere.join(", "),
            if tw.held_elsewhere.len() == 1 { "is" } else { "are" }
        );
    }
    s += &format!(
        ". They are {} the solution set (|ŷ − T| ≤ {:.1} % of T inside the box)",
        if tw.in_solution_set { "IN" } else { "NOT in" },
        100.0 * tol
    );
    if let Some(d) = tw.level_set_distance {
        s += &format!(", {} (coded) from the level set ŷ = T", num(d));
    }
    if let (Some(c), Some(d)) = (&tw.nearest_candidate, tw.nearest_candidate_distance) {
        s += &format!("; the nearest candidate is {c}, {} away", num(d));
    }
    s + "."
}

/// A chart of the chosen run's `timeseries.csv` (first column time in s; the response column,
/// or else every other numeric column), when the file exists.
fn time_series_chart(c: &Campaign, run: &str, response: &str) -> Result<Option<PathBuf>> {
    let csv_path = c.run_dir(run).join("timeseries.csv");
    let Ok(text) = std::fs::read_to_string(&csv_path) else {
        return Ok(None);
    };
    let Ok(table) = tilth_doe::DataTable::from_csv_str_raw(&text) else {
        return Ok(None);
    };
    let header = table.header().to_vec();
    let Some(tcol) = header.first() else {
        return Ok(None);
    };
    let Ok(time) = table.numeric_column(tcol) else {
        return Ok(None);
    };
    let cols: Vec<&String> = if header.iter().any(|h| h == response) {
        header.iter().filter(|h| *h == response).collect()
    } else {
        header.iter().skip(1).collect()
    };
    let series: Vec<Series> = cols
        .into_iter()
        .filter_map(|h| {
            table
                .numeric_column(h)
                .ok()
                .map(|v| Series::new(h.clone(), v))
        })
        .collect();
    if series.is_empty() {
        return Ok(None);
    }
    let path = PathBuf::from("report/timeseries.png");
    let chart = TimeSeriesChart::new(format!("Run {run}"), response.to_string(), time, series);
    time_series(c.dir.join(&path), &chart).map_err(plot_err(&path))?;
    Ok(Some(path))
}

/// Write `report.md` and `report.html` (atomically) for a finished campaign.
pub fn write_report(c: &Campaign, r: &CampaignResult) -> Result<()> {
    let blocks = build(c, r)?;
    let md = to_markdown(&blocks);
    let html = to_html(
        &format!("Calibration campaign {}", r.campaign),
        &blocks,
        &c.dir,
    )?;
    for (name, text) in [("report.md", md), ("report.html", html)] {
        let p = c.dir.join(name);
        tilth_doe::write_atomic(&p, text.as_bytes()).map_err(CampaignError::io(&p))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_response_named_with_its_unit_is_not_given_it_twice() {
        assert_eq!(
            super::response_label("adhered_mass_kg", "kg"),
            "adhered_mass_kg"
        );
        assert_eq!(super::response_label("Q", "kg"), "Q (kg)");
        assert_eq!(super::response_label("Q", ""), "Q");
        // a unit that only ends the name's last word is no suffix of it
        assert_eq!(super::response_label("mass_g", "kg"), "mass_g (kg)");
    }

    use super::*;

    #[test]
    fn polynomial_terms_evaluate_like_the_paper_equation() {
        // Paper Eq. (6) at X = (0.5, −1, 0.2).
        let coef = [
            ("X1", -0.3),
            ("X2", -0.18),
            ("X3", 0.53),
            ("X1:X2", -0.078),
            ("X1:X3", -0.065),
            ("X2:X3", 0.015),
            ("X1^2", 0.22),
            ("X2^2", 0.48),
            ("X3^2", -0.072),
        ];
        let terms: Vec<TermResult> = coef
            .iter()
            .map(|(n, c)| TermResult {
                name: n.to_string(),
                effect: 0.0,
                coefficient: *c,
                sum_of_squares: 0.0,
                contribution_percent: 0.0,
                t_value: None,
                p_value: None,
                significant: false,
            })
            .collect();
        let names: Vec<String> = ["X1", "X2", "X3"].map(String::from).to_vec();
        let (x1, x2, x3) = (0.5, -1.0, 0.2);
        let truth = 3.26 - 0.3 * x1 - 0.18 * x2 + 0.53 * x3 - 0.078 * x1 * x2 - 0.065 * x1 * x3
            + 0.015 * x2 * x3
            + 0.22 * x1 * x1
            + 0.48 * x2 * x2
            - 0.072 * x3 * x3;
        assert!((eval_terms(3.26, &terms, &names, &[x1, x2, x3]) - truth).abs() < 1e-14);
    }

    #[test]
    fn markdown_and_html_say_the_same() {
        let blocks = vec![
            Block::Heading(2, "T <1>".into()),
            Block::Table(
                vec!["a".into(), "b".into()],
                vec![vec!["1".into(), "2".into()]],
            ),
        ];
        let md = to_markdown(&blocks);
        assert!(
            md.contains("## T <1>") && md.contains("| a | b |\n|---|---|\n| 1 | 2 |"),
            "{md}"
        );
        let html = to_html("x", &blocks, Path::new(".")).unwrap();
        assert!(
            html.contains("<h2>T &lt;1&gt;</h2>") && html.contains("<td>1</td><td>2</td>"),
            "{html}"
        );
    }
}

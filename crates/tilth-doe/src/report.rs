//! Plain-text reports in the style of Design-Expert's ANOVA and R `rsm`'s summary: coefficient
//! table with standard errors, ANOVA table with significance stars, fit statistics, the
//! equations in coded and actual units, and the canonical analysis of a quadratic.

use crate::analysis::Analysis;
use crate::anova::AnovaRow;
use crate::optimize::{Goal, Optimization};
use std::fmt::Write;

/// `x` with `sig` significant digits, switching to scientific notation for very small / large.
pub fn fmt_sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        return format!("{:.*e}", sig.saturating_sub(1), x);
    }
    let dec = (sig as i32 - 1 - mag).max(0) as usize;
    format!("{x:.dec$}")
}

/// A p-value as Design-Expert prints it: four decimals, `< 0.0001` below that.
pub fn fmt_p(p: Option<f64>) -> String {
    match p {
        None => "".into(),
        Some(p) if p < 1e-4 => "< 0.0001".into(),
        Some(p) => format!("{p:.4}"),
    }
}

/// R's significance codes: `***` < 0.001, `**` < 0.01, `*` < 0.05, `.` < 0.1.
pub fn stars(p: Option<f64>) -> &'static str {
    match p {
        Some(p) if p < 0.001 => "***",
        Some(p) if p < 0.01 => "**",
        Some(p) if p < 0.05 => "*",
        Some(p) if p < 0.1 => ".",
        _ => "",
    }
}

fn opt(v: Option<f64>, sig: usize) -> String {
    v.map(|v| fmt_sig(v, sig)).unwrap_or_default()
}

fn anova_line(out: &mut String, name: &str, r: &AnovaRow, contrib: Option<f64>) {
    let _ = writeln!(
        out,
        "{:<14}{:>12}{:>5}{:>12}{:>10}{:>10} {:<3}{:>10}",
        name,
        fmt_sig(r.sum_of_squares, 4),
        r.df,
        opt(r.mean_square, 4),
        opt(r.f_value, 4),
        fmt_p(r.p_value),
        stars(r.p_value),
        contrib.map(|c| format!("{c:.2}")).unwrap_or_default()
    );
}

fn equation(out: &mut String, response: &str, names: &[String], coefs: &[f64]) {
    let _ = write!(out, "  {response} = {}", fmt_sig(coefs[0], 5));
    for (n, c) in names.iter().zip(&coefs[1..]) {
        let sign = if *c < 0.0 { '−' } else { '+' };
        let _ = write!(
            out,
            " {sign} {}·{}",
            fmt_sig(c.abs(), 5),
            n.replace(':', "·")
        );
    }
    out.push('\n');
}

/// Design-Expert's report of a backward elimination: the terms removed in order with their
/// p-values, and the terms kept for hierarchy.
fn reduction_text(s: &mut String, r: &crate::reduce::Reduction) {
    let _ = writeln!(
        s,
        "Backward elimination (alpha out = {}), hierarchy kept",
        r.alpha_out
    );
    let _ = writeln!(s, "  full model: {}", r.initial_terms.join(", "));
    if r.steps.is_empty() {
        let _ = writeln!(
            s,
            "  no term removed: every removable term has p ≤ {}",
            r.alpha_out
        );
    }
    for st in &r.steps {
        let _ = writeln!(
            s,
            "  step {:>2}: removed {:<10} F = {:<10} p = {}",
            st.step,
            st.removed,
            fmt_sig(st.f_value, 4),
            fmt_p(Some(st.p_value))
        );
    }
    for k in &r.kept_for_hierarchy {
        let _ = writeln!(
            s,
            "  kept for hierarchy: {} (p = {}), contained in {}",
            k.term,
            fmt_p(k.p_value),
            k.required_by.join(", ")
        );
    }
    let _ = writeln!(s, "  reduced model: {}\n", r.final_terms.join(", "));
}

/// The diagnostics report (Design-Expert's table of case statistics).
pub fn diagnostics_text(d: &crate::diagnostics::Diagnostics) -> String {
    let mut s = String::new();
    let o = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "n/a".into());
    let _ = writeln!(
        s,
        "{:>4}{:>5}{:>11}{:>11}{:>11}{:>9}{:>10}{:>10}{:>9}{:>9}",
        "Std",
        "Run",
        "Actual",
        "Predicted",
        "Residual",
        "Leverage",
        "Int stud",
        "Ext stud",
        "Cook's D",
        "DFFITS"
    );
    for r in &d.runs {
        let _ = writeln!(
            s,
            "{:>4}{:>5}{:>11}{:>11}{:>11}{:>9}{:>10}{:>10}{:>9}{:>9}{}",
            r.std_order,
            r.run_order,
            fmt_sig(r.actual, 5),
            fmt_sig(r.predicted, 5),
            fmt_sig(r.residual, 4),
            format!("{:.3}", r.leverage),
            o(r.internally_studentized_residual),
            o(r.externally_studentized_residual),
            o(r.cooks_distance),
            o(r.dffits),
            if r.flagged { "  ←" } else { "" }
        );
    }
    let l = &d.limits;
    let _ = writeln!(
        s,
        "Limits: ext. studentized ±{}, Cook's D {}, leverage {:.3} (2p/n), DFFITS ±{:.3}, \
         DFBETAS ±{:.3} (2/√n)",
        o(l.externally_studentized),
        o(l.cooks_distance),
        l.leverage,
        l.dffits,
        l.dfbetas
    );
    // DFBETAS: per run, the coefficients it moves past the limit (the full table is in JSON).
    let mut past = Vec::new();
    for r in &d.runs {
        let Some(b) = &r.dfbetas else { continue };
        let over: Vec<String> = b
            .iter()
            .zip(&d.coefficients)
            .filter(|(v, _)| v.abs() > l.dfbetas)
            .map(|(v, c)| format!("{c} {v:+.2}"))
            .collect();
        if !over.is_empty() {
            past.push(format!("run {}: {}", r.run_order, over.join(", ")));
        }
    }
    if !past.is_empty() {
        let _ = writeln!(s, "DFBETAS beyond ±{:.3}: {}", l.dfbetas, past.join("; "));
    }
    let flagged = d.flagged_runs();
    if !flagged.is_empty() {
        let list: Vec<String> = flagged.iter().map(|r| r.to_string()).collect();
        let _ = writeln!(s, "Runs beyond a limit (←): {}", list.join(", "));
    }
    s
}

/// Text report of an analysis.
pub fn analysis_text(a: &Analysis) -> String {
    let mut s = String::new();
    if let Some(r) = &a.reduction {
        reduction_text(&mut s, r);
    }
    let _ = writeln!(
        s,
        "Response {} — {}{} model in {} ({} runs, {} parameters, coded units)\n",
        a.response,
        if a.reduction.is_some() {
            "reduced "
        } else {
            ""
        },
        a.model_kind,
        a.factors.join(", "),
        a.n_runs,
        a.n_params
    );
    let _ = writeln!(s, "Coefficients (coded units)");
    let _ = writeln!(
        s,
        "{:<14}{:>12}{:>12}{:>10}{:>10} {:<3}{:>8}{:>10}",
        "Term", "Coefficient", "Std error", "t value", "Pr(>|t|)", "", "VIF", "Effect"
    );
    let _ = writeln!(
        s,
        "{:<14}{:>12}{:>12}",
        "Intercept",
        fmt_sig(a.intercept, 5),
        fmt_sig(a.intercept_std_error, 4)
    );
    for t in &a.terms {
        let _ = writeln!(
            s,
            "{:<14}{:>12}{:>12}{:>10}{:>10} {:<3}{:>8}{:>10}",
            t.name,
            fmt_sig(t.coefficient, 5),
            fmt_sig(t.std_error, 4),
            opt(t.t_value, 4),
            fmt_p(t.p_value),
            stars(t.p_value),
            format!("{:.2}", t.vif),
            fmt_sig(t.effect, 4)
        );
    }
    let _ = writeln!(
        s,
        "Signif. codes: 0 '***' 0.001 '**' 0.01 '*' 0.05 '.' 0.1 ' ' 1\n"
    );
    let _ = writeln!(s, "ANOVA (partial sums of squares)");
    let _ = writeln!(
        s,
        "{:<14}{:>12}{:>5}{:>12}{:>10}{:>10} {:<3}{:>10}",
        "Source", "Sum of Sq", "df", "Mean Sq", "F value", "p-value", "", "Contrib %"
    );
    anova_line(&mut s, "Model", &a.model, None);
    for t in &a.terms {
        let r = AnovaRow {
            sum_of_squares: t.sum_of_squares,
            df: t.df,
            mean_square: Some(t.mean_square),
            f_value: t.f_value,
            p_value: t.p_value,
        };
        anova_line(
            &mut s,
            &format!("  {}", t.name),
            &r,
            Some(t.contribution_percent),
        );
    }
    anova_line(&mut s, "Residual", &a.residual, None);
    if let Some(l) = &a.lack_of_fit {
        anova_line(&mut s, "  Lack of fit", l, None);
    }
    if let Some(p) = &a.pure_error {
        anova_line(&mut s, "  Pure error", p, None);
    }
    anova_line(&mut s, "Cor total", &a.total, None);
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Std dev  {:<12} R²              {:.4}",
        fmt_sig(a.std_dev, 4),
        a.r_squared
    );
    let _ = writeln!(
        s,
        "Mean     {:<12} Adjusted R²     {:.4}",
        fmt_sig(a.mean, 5),
        a.adj_r_squared
    );
    let _ = writeln!(
        s,
        "C.V. %   {:<12} Predicted R²    {}",
        format!("{:.2}", a.cv_percent),
        a.pred_r_squared
            .map(|v| format!("{v:.4}"))
            .unwrap_or("n/a".into())
    );
    let _ = writeln!(
        s,
        "PRESS    {:<12} Adeq precision  {:.3}\n",
        a.press.map(|v| fmt_sig(v, 4)).unwrap_or("n/a".into()),
        a.adequate_precision
    );
    if a.significant.is_empty() {
        let _ = writeln!(s, "No term significant at α = {}", a.alpha);
    } else {
        let list: Vec<String> = a
            .significant
            .iter()
            .map(|t| {
                let p = fmt_p(Some(t.p_value));
                if p.starts_with('<') {
                    format!("{} (p {p})", t.name)
                } else {
                    format!("{} (p = {p})", t.name)
                }
            })
            .collect();
        let _ = writeln!(
            s,
            "Significant at α = {} (ranked by p): {}",
            a.alpha,
            list.join(", ")
        );
    }
    let names: Vec<String> = a.terms.iter().map(|t| t.name.clone()).collect();
    let mut coefs = vec![a.intercept];
    coefs.extend(a.terms.iter().map(|t| t.coefficient));
    let _ = writeln!(s, "\nFinal equation in terms of coded factors:");
    equation(&mut s, &a.response, &names, &coefs);
    if let Some(act) = &a.actual_coefficients {
        let _ = writeln!(s, "Final equation in terms of actual factors:");
        let c: Vec<f64> = act.iter().map(|n| n.coefficient).collect();
        equation(&mut s, &a.response, &names, &c);
        if let Some(r) = &a.ranges {
            let list: Vec<String> = r
                .iter()
                .map(|f| format!("{} ∈ [{}, {}]", f.name, f.low, f.high))
                .collect();
            let _ = writeln!(
                s,
                "  (coded = (actual − mid)/half-range; {})",
                list.join(", ")
            );
        }
    }
    if let Some(c) = &a.canonical {
        let _ = writeln!(s, "\nCanonical analysis (coded units)");
        let pt: Vec<String> = c
            .stationary_point_coded
            .iter()
            .map(|v| fmt_sig(*v, 4))
            .collect();
        let _ = writeln!(
            s,
            "  stationary point: ({}){}",
            pt.join(", "),
            if c.inside_region {
                ""
            } else {
                "  — outside the design region"
            }
        );
        if let Some(act) = &c.stationary_point_actual {
            let pt: Vec<String> = act.iter().map(|v| fmt_sig(*v, 5)).collect();
            let _ = writeln!(s, "  in actual units:  ({})", pt.join(", "));
        }
        let ev: Vec<String> = c.eigenvalues.iter().map(|v| fmt_sig(*v, 4)).collect();
        let _ = writeln!(
            s,
            "  predicted response there: {}; eigenvalues: {} → {}",
            fmt_sig(c.stationary_response, 5),
            ev.join(", "),
            c.nature
        );
    }
    let _ = writeln!(s, "\nDiagnostics");
    s.push_str(&diagnostics_text(&a.diagnostics));
    match &a.box_cox {
        Some(b) => {
            let ci =
                |v: Option<f64>, open: &str| v.map(|v| format!("{v:.3}")).unwrap_or(open.into());
            let _ = writeln!(
                s,
                "Box-Cox: best λ = {:.3}, {:.0} % interval [{}, {}]; current λ = 1; recommended transform: {} (λ = {})",
                b.lambda_best,
                (1.0 - b.alpha) * 100.0,
                ci(b.ci_low, "< -3"),
                ci(b.ci_high, "> 3"),
                b.recommended_transform,
                b.recommended_lambda
            );
        }
        None => {
            let _ = writeln!(s, "Box-Cox: not available (needs every response > 0)");
        }
    }
    s
}

/// Text report of an optimisation.
pub fn optimization_text(o: &Optimization) -> String {
    let mut s = String::new();
    let goal = match o.goal {
        Goal::Target { value } => format!("target {value}"),
        Goal::Minimize => "minimise".into(),
        Goal::Maximize => "maximise".into(),
        Goal::Range { low, high } => format!("in range [{low}, {high}]"),
    };
    let _ = writeln!(
        s,
        "Goal: {goal}; reachable range over the region: [{}, {}]",
        fmt_sig(o.reachable_min, 6),
        fmt_sig(o.reachable_max, 6)
    );
    let has_actual = o.solutions.iter().any(|x| x.actual.is_some());
    let mut head = format!("{:<4}", "#");
    for f in &o.factors {
        let _ = write!(head, "{:>10}", format!("{f} (c)"));
    }
    if has_actual {
        for f in &o.factors {
            let _ = write!(head, "{:>12}", f);
        }
    }
    let _ = write!(head, "{:>14}{:>14}", "predicted", "desirability");
    let iv = o.solutions.iter().find_map(|x| x.interval.as_ref());
    if let Some(iv) = iv {
        let pct = (1.0 - iv.alpha) * 100.0;
        let _ = write!(
            head,
            "{:>24}{:>24}",
            format!("{pct:.0} % CI of mean"),
            if iv.replicates == 1 {
                format!("{pct:.0} % PI (1 run)")
            } else {
                format!("{pct:.0} % PI (mean of {})", iv.replicates)
            }
        );
    }
    let _ = writeln!(s, "{head}");
    for (i, sol) in o.solutions.iter().enumerate() {
        let _ = write!(s, "{:<4}", i + 1);
        for c in &sol.coded {
            let _ = write!(s, "{:>10}", format!("{c:.4}"));
        }
        if let Some(a) = &sol.actual {
            for v in a {
                let _ = write!(s, "{:>12}", fmt_sig(*v, 5));
            }
        }
        let _ = write!(
            s,
            "{:>14}{:>14}",
            format!("{:.6}", sol.predicted),
            format!("{:.4}", sol.desirability)
        );
        if let Some(iv) = &sol.interval {
            let _ = write!(
                s,
                "{:>24}{:>24}",
                format!("[{}, {}]", fmt_sig(iv.ci_low, 5), fmt_sig(iv.ci_high, 5)),
                format!("[{}, {}]", fmt_sig(iv.pi_low, 5), fmt_sig(iv.pi_high, 5))
            );
        }
        s.push('\n');
    }
    if o.solutions.is_empty() {
        let _ = writeln!(s, "(no solution found; try more --starts)");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formats() {
        assert_eq!(fmt_sig(0.0950123, 2), "0.095");
        assert_eq!(fmt_sig(2.5312, 3), "2.53");
        assert_eq!(fmt_sig(8.71e-5, 3), "8.71e-5");
        assert_eq!(fmt_p(Some(0.00004)), "< 0.0001");
        assert_eq!(fmt_p(Some(0.0109)), "0.0109");
        assert_eq!(stars(Some(0.0109)), "*");
        assert_eq!(stars(Some(0.0004)), "***");
    }
}

//! `tilth doe` — designed experiments (the Design-Expert half of the paper, SPEC §7):
//! `design` writes Plackett-Burman / Box-Behnken / central-composite / factorial designs as CSV,
//! `analyze` fits a linear / 2FI / quadratic model to a response column and prints the ANOVA,
//! `optimize` solves the fitted model for a target (or a Derringer goal) inside the design region
//! and gives each solution's confidence and prediction intervals (confirmation runs).
//! `--reduce backward --alpha-out A` first reduces the model by backward elimination.
//! All the work is done by `tilth_doe`; this file parses flags, maps the library's errors to exit
//! code 2 and writes outputs atomically.

use anyhow::Context;
use std::path::{Path, PathBuf};
use tilth_doe::analysis::{Analysis, FitRequest, Units};
use tilth_doe::design::{self, CcdType};
use tilth_doe::{DataTable, DoeError, Factor, Goal, ModelKind, OptimizeOptions};

#[derive(clap::Args)]
pub struct DoeArgs {
    #[command(subcommand)]
    command: DoeCommand,
}

#[derive(clap::Subcommand)]
enum DoeCommand {
    /// Make a design (CSV with run, std_order, point, coded columns and <factor>_actual columns).
    Design(Box<DesignArgs>),
    /// Fit a model to a response and print effects, coefficients, ANOVA and fit statistics.
    Analyze(Box<AnalyzeArgs>),
    /// Solve a fitted model for a target (or minimise / maximise / in-range) inside the region.
    Optimize(Box<OptimizeArgs>),
}

#[derive(clap::Args)]
struct DesignArgs {
    /// Design kind: pb (Plackett-Burman), bbd (Box-Behnken), ccd (central composite),
    /// factorial (two-level full, or fractional with --generators).
    kind: String,
    /// A factor as NAME:LOW:HIGH (actual values of coded −1 and +1); repeat for each factor.
    #[arg(long = "factor", value_name = "NAME:LOW:HIGH")]
    factors: Vec<String>,
    /// CSV file of factors with the header name,low,high (extra columns ignored).
    #[arg(long, value_name = "FILE")]
    factors_file: Option<PathBuf>,
    /// Runs of a Plackett-Burman design: 12, 20 or 24. Unused columns become dummies.
    #[arg(long, default_value_t = 12)]
    runs: usize,
    /// Centre points (bbd default 5 for 3 factors, 6 otherwise; ccd default 6; factorial 0).
    #[arg(long)]
    center: Option<usize>,
    /// Central composite type: circumscribed (α = n_f^¼, rotatable), inscribed, face.
    #[arg(long, default_value = "circumscribed")]
    ccd_type: String,
    /// Generators of a fractional factorial (factorial or ccd cube), e.g. "D=ABC,E=-AC";
    /// with multi-letter names join the word with '*': "dose=temp*time".
    #[arg(long)]
    generators: Option<String>,
    /// Randomise the run order with this seed (deterministic); standard order without it.
    #[arg(long)]
    seed: Option<u64>,
    /// Output format: csv or json.
    #[arg(long, default_value = "csv")]
    format: String,
    /// Write to this file (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

#[derive(clap::Args)]
struct FitArgs {
    /// CSV data file with a header row.
    data: PathBuf,
    /// Response column.
    #[arg(long)]
    response: String,
    /// Factor columns, comma separated (coded levels unless --units actual).
    #[arg(long, value_delimiter = ',', required = true)]
    factors: Vec<String>,
    /// Model: linear, 2fi or quadratic.
    #[arg(long, default_value = "linear")]
    model: String,
    /// Factor ranges NAME:LOW:HIGH (repeat or comma separate) for the equation in actual units.
    #[arg(long, value_delimiter = ',', value_name = "NAME:LOW:HIGH")]
    ranges: Vec<String>,
    /// CSV file of ranges with the header name,low,high (e.g. examples/paper_ranges.csv).
    #[arg(long, value_name = "FILE")]
    ranges_file: Option<PathBuf>,
    /// Units of the factor columns: coded (−1…+1) or actual (needs ranges).
    #[arg(long, default_value = "coded")]
    units: String,
    /// Unit of the response for the plots' labels, e.g. kg.
    #[arg(long, value_name = "UNIT")]
    response_unit: Option<String>,
}

#[derive(clap::Args)]
struct AnalyzeArgs {
    #[command(flatten)]
    fit: FitArgs,
    /// Significance level for the screening list, in (0, 1).
    #[arg(long, default_value_t = 0.05)]
    alpha: f64,
    /// Output format: text or json.
    #[arg(long, default_value = "text")]
    format: String,
    /// Write to this file (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the pictures into DIR: Pareto chart and half-normal plot of effects, residual
    /// diagnostics (normal plot, residuals vs predicted and vs run, Cook's distance, leverage,
    /// DFFITS), predicted vs actual, Box-Cox, and a contour and 3-D surface per factor pair.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Picture format of --plots: png or svg.
    #[arg(long, default_value = "png")]
    plot_format: String,
    /// Reduce the model: `backward` elimination by p-value, keeping hierarchy.
    #[arg(long, value_name = "METHOD")]
    reduce: Option<String>,
    /// Threshold of --reduce backward: a term with p > ALPHA_OUT is removed.
    #[arg(long, default_value_t = tilth_doe::reduce::DEFAULT_ALPHA_OUT)]
    alpha_out: f64,
}

#[derive(clap::Args)]
struct OptimizeArgs {
    #[command(flatten)]
    fit: FitArgs,
    /// Target response value (same as --goal target:V).
    #[arg(long, conflicts_with = "goal")]
    target: Option<f64>,
    /// Goal: min, max, target:V or range:LO:HI.
    #[arg(long)]
    goal: Option<String>,
    /// Number of distinct solutions to return.
    #[arg(long, default_value_t = 5)]
    solutions: usize,
    /// Number of seeded random starts.
    #[arg(long, default_value_t = 200)]
    starts: usize,
    /// Seed of the start points.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Confirmation runs per solution: the prediction interval is that of their mean.
    #[arg(long, default_value_t = 1)]
    confirmation_runs: usize,
    /// Significance level of the solutions' intervals (0.05: 95 % intervals), in (0, 1).
    #[arg(long, default_value_t = 0.05)]
    interval_alpha: f64,
    /// Reduce the model before optimising: `backward` (see `analyze --reduce`).
    #[arg(long, value_name = "METHOD")]
    reduce: Option<String>,
    /// Threshold of --reduce backward.
    #[arg(long, default_value_t = tilth_doe::reduce::DEFAULT_ALPHA_OUT)]
    alpha_out: f64,
    /// Also draw desirability contours per factor pair (others at the best solution) into DIR.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Picture format of --plots: png or svg.
    #[arg(long, default_value = "png")]
    plot_format: String,
    /// Output format: text or json.
    #[arg(long, default_value = "text")]
    format: String,
    /// Write to this file (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

pub fn run(args: DoeArgs) -> anyhow::Result<()> {
    match args.command {
        DoeCommand::Design(a) => run_design(*a),
        DoeCommand::Analyze(a) => run_analyze(*a),
        DoeCommand::Optimize(a) => run_optimize(*a),
    }
}

/// Every library error is caused by the input: exit code 2.
fn bad(e: DoeError) -> anyhow::Error {
    crate::error::input(e.to_string())
}

fn check_format(flag: &str, value: &str, allowed: &[&str]) -> anyhow::Result<()> {
    if allowed.contains(&value) {
        Ok(())
    } else {
        Err(crate::error::input(format!(
            "--{flag} = `{value}` is invalid: one of {}",
            allowed.join(", ")
        )))
    }
}

fn read_factor_file(path: &Path, flag: &str) -> anyhow::Result<Vec<Factor>> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        crate::error::input(format!("--{flag} {}: cannot be read: {e}", path.display()))
    })?;
    tilth_doe::factor::parse_ranges_csv(&text)
        .map_err(|e| crate::error::input(format!("--{flag} {}: {e}", path.display())))
}

fn collect_factors(
    specs: &[String],
    file: Option<&Path>,
    flag: &str,
    file_flag: &str,
) -> anyhow::Result<Vec<Factor>> {
    let mut out = match file {
        Some(p) => read_factor_file(p, file_flag)?,
        None => Vec::new(),
    };
    for s in specs {
        let f = Factor::parse(s).map_err(|e| crate::error::input(format!("--{flag}: {e}")))?;
        if out.iter().any(|g| g.name == f.name) {
            return Err(crate::error::input(format!(
                "--{flag}: factor `{}` is given twice",
                f.name
            )));
        }
        out.push(f);
    }
    Ok(out)
}

/// Print to stdout or write atomically to `out`.
fn emit(text: &str, out: Option<&Path>) -> anyhow::Result<()> {
    match out {
        Some(p) => tilth_doe::write_atomic(p, text.as_bytes())
            .with_context(|| format!("writing {}", p.display())),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

fn run_design(a: DesignArgs) -> anyhow::Result<()> {
    check_format("format", &a.format, &["csv", "json"])?;
    let factors = collect_factors(
        &a.factors,
        a.factors_file.as_deref(),
        "factor",
        "factors-file",
    )?;
    if factors.is_empty() {
        return Err(crate::error::input(
            "no factors: give --factor NAME:LOW:HIGH (repeated) or --factors-file FILE",
        ));
    }
    let names: Vec<String> = factors.iter().map(|f| f.name.clone()).collect();
    let generators = match &a.generators {
        Some(g) => design::parse_generators(g, &names).map_err(bad)?,
        None => Vec::new(),
    };
    if a.generators.is_some()
        && !matches!(a.kind.as_str(), "factorial" | "ccd" | "central-composite")
    {
        return Err(crate::error::input(
            "--generators applies only to factorial and ccd designs",
        ));
    }
    let d = match a.kind.as_str() {
        "pb" | "plackett-burman" => design::plackett_burman(&factors, a.runs),
        "bbd" | "box-behnken" => {
            let c = a.center.unwrap_or(if factors.len() == 3 { 5 } else { 6 });
            design::box_behnken(&factors, c)
        }
        "ccd" | "central-composite" => {
            let kind: CcdType = a.ccd_type.parse().map_err(bad)?;
            design::central_composite(&factors, kind, a.center.unwrap_or(6), &generators)
        }
        "factorial" => design::fractional_factorial(&factors, &generators)
            .map(|d| d.with_center_points(a.center.unwrap_or(0))),
        other => {
            return Err(crate::error::input(format!(
                "design kind `{other}` is invalid: one of pb, bbd, ccd, factorial"
            )))
        }
    }
    .map_err(bad)?;
    let d = match a.seed {
        Some(s) => d.randomized(s),
        None => d,
    };
    let text = if a.format == "json" {
        serde_json::to_string_pretty(&d)? + "\n"
    } else {
        d.to_csv()
    };
    emit(&text, a.out.as_deref())?;
    if let Some(p) = &a.out {
        eprintln!(
            "wrote {} design: {} runs × {} columns to {}",
            d.kind,
            d.n_runs(),
            d.n_columns(),
            p.display()
        );
    }
    Ok(())
}

/// A fit with what the pictures need: the run order from the data and the factors' labels.
struct Loaded {
    m: tilth_doe::FittedModel,
    run_order: Option<Vec<usize>>,
    labels: Vec<tilth_doe::factor::FactorLabel>,
}

/// The axis labels of the plots of model `m` (fitted to data with factor labels `labels`,
/// perhaps reduced since).
fn plot_labels(
    labels: &[tilth_doe::factor::FactorLabel],
    m: &tilth_doe::FittedModel,
    f: &FitArgs,
) -> crate::doe_plots::PlotLabels {
    crate::doe_plots::PlotLabels::new(
        &m.spec.factors,
        labels,
        &f.response,
        f.response_unit.as_deref(),
    )
}

/// The run order of the data: its `run` (or `run order`, `run_order`) column, any case, when
/// every cell is a positive integer.
fn run_order(table: &DataTable) -> Option<Vec<usize>> {
    let col = table.header().iter().find(|h| {
        let h = h.to_ascii_lowercase();
        h == "run" || h == "run order" || h == "run_order"
    })?;
    table
        .raw_column(col)
        .ok()?
        .iter()
        .map(|s| s.parse::<usize>().ok().filter(|&v| v > 0))
        .collect()
}

fn load_fit(f: &FitArgs) -> anyhow::Result<Loaded> {
    let kind: ModelKind = f.model.parse().map_err(bad)?;
    let units = match f.units.as_str() {
        "coded" => Units::Coded,
        "actual" => Units::Actual,
        other => {
            return Err(crate::error::input(format!(
                "--units = `{other}` is invalid: one of coded, actual"
            )))
        }
    };
    let ranges = collect_factors(&f.ranges, f.ranges_file.as_deref(), "ranges", "ranges-file")?;
    let labels = match &f.ranges_file {
        Some(p) => std::fs::read_to_string(p)
            .ok()
            .and_then(|t| tilth_doe::factor::parse_factor_labels_csv(&t).ok())
            .unwrap_or_default(),
        None => Vec::new(),
    };
    let table = DataTable::from_path(&f.data)
        .map_err(|e| crate::error::input(format!("{}: {e}", f.data.display())))?;
    crate::doe_check::check(&table, &f.response, &f.factors, units, &ranges)?;
    let req = FitRequest {
        response: f.response.clone(),
        factors: f.factors.clone(),
        kind,
        units,
        ranges,
    };
    let m = tilth_doe::fit_table(&table, &req)
        .map_err(|e| crate::error::input(format!("{}: {e}", f.data.display())))?;
    Ok(Loaded {
        m,
        run_order: run_order(&table),
        labels,
    })
}

/// Apply `--reduce METHOD --alpha-out A` to a fit.
fn reduce(
    m: tilth_doe::FittedModel,
    method: Option<&str>,
    alpha_out: f64,
) -> anyhow::Result<(tilth_doe::FittedModel, Option<tilth_doe::Reduction>)> {
    match method {
        None => Ok((m, None)),
        Some("backward") => {
            if !(alpha_out > 0.0 && alpha_out < 1.0) {
                return Err(crate::error::input(format!(
                    "--alpha-out = {alpha_out} is invalid: a number in (0, 1)"
                )));
            }
            let (r, rec) = tilth_doe::backward_eliminate(&m, alpha_out).map_err(bad)?;
            Ok((r, Some(rec)))
        }
        Some(other) => Err(crate::error::input(format!(
            "--reduce = `{other}` is invalid: one of backward"
        ))),
    }
}

fn run_analyze(a: AnalyzeArgs) -> anyhow::Result<()> {
    check_format("format", &a.format, &["text", "json"])?;
    if a.plots.is_some() {
        check_format("plot-format", &a.plot_format, &["png", "svg"])?;
    }
    let loaded = load_fit(&a.fit)?;
    let (m, reduction) = reduce(loaded.m, a.reduce.as_deref(), a.alpha_out)?;
    let mut analysis = Analysis::new(&m, &a.fit.response, a.alpha).map_err(bad)?;
    analysis.reduction = reduction;
    if let Some(order) = &loaded.run_order {
        analysis.set_run_order(order).map_err(bad)?;
    }
    if let Some(dir) = &a.plots {
        let labels = plot_labels(&loaded.labels, &m, &a.fit);
        for f in crate::doe_plots::write(dir, &a.plot_format, &m, &analysis, a.alpha, &labels)? {
            eprintln!("wrote {}", f.display());
        }
    }
    let text = if a.format == "json" {
        serde_json::to_string_pretty(&analysis)? + "\n"
    } else {
        tilth_doe::report::analysis_text(&analysis)
    };
    emit(&text, a.out.as_deref())
}

fn run_optimize(a: OptimizeArgs) -> anyhow::Result<()> {
    check_format("format", &a.format, &["text", "json"])?;
    let goal = match (&a.target, &a.goal) {
        (Some(t), None) if t.is_finite() => Goal::Target { value: *t },
        (Some(t), None) => {
            return Err(crate::error::input(format!(
                "--target = {t} is invalid: a finite number"
            )))
        }
        (None, Some(g)) => g.parse().map_err(bad)?,
        _ => {
            return Err(crate::error::input(
                "give --target VALUE or --goal min|max|target:V|range:LO:HI",
            ))
        }
    };
    if !(1..=1000).contains(&a.solutions) {
        return Err(crate::error::input(format!(
            "--solutions = {} is outside the allowed range [1, 1000]",
            a.solutions
        )));
    }
    if !(1..=100_000).contains(&a.starts) {
        return Err(crate::error::input(format!(
            "--starts = {} is outside the allowed range [1, 100000]",
            a.starts
        )));
    }
    if a.confirmation_runs == 0 {
        return Err(crate::error::input(
            "--confirmation-runs = 0 is invalid: at least 1",
        ));
    }
    if !(a.interval_alpha > 0.0 && a.interval_alpha < 1.0) {
        return Err(crate::error::input(format!(
            "--interval-alpha = {} is invalid: a number in (0, 1)",
            a.interval_alpha
        )));
    }
    if a.plots.is_some() {
        check_format("plot-format", &a.plot_format, &["png", "svg"])?;
    }
    let loaded = load_fit(&a.fit)?;
    let (m, _) = reduce(loaded.m, a.reduce.as_deref(), a.alpha_out)?;
    let mut opts = OptimizeOptions::new(m.spec.n_factors());
    opts.solutions = a.solutions;
    opts.starts = a.starts;
    opts.seed = a.seed;
    opts.confirmation_runs = a.confirmation_runs;
    opts.interval_alpha = a.interval_alpha;
    let result = tilth_doe::optimize(&m, goal, &opts).map_err(bad)?;
    if let Some(dir) = &a.plots {
        let labels = plot_labels(&loaded.labels, &m, &a.fit);
        for f in crate::doe_plots::write_desirability(dir, &a.plot_format, &m, &result, &labels)? {
            eprintln!("wrote {}", f.display());
        }
    }
    let text = if a.format == "json" {
        serde_json::to_string_pretty(&result)? + "\n"
    } else {
        tilth_doe::report::optimization_text(&result)
    };
    emit(&text, a.out.as_deref())
}

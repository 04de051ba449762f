//! Errors of the DOE library. Every variant names the offending field / column / value and,
//! where one exists, the allowed range, so that a command line can print it as is.

/// Everything that can go wrong in `tilth-doe`. All of these are caused by the input
/// (a data file, a factor specification, a design request, a goal).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DoeError {
    /// The CSV file itself is malformed (ragged rows, bad quoting, no header…).
    #[error("malformed CSV{}: {message}", line.map(|l| format!(" at line {l}")).unwrap_or_default())]
    Csv {
        /// 1-based line number in the file, when known.
        line: Option<u64>,
        /// What the CSV reader reported.
        message: String,
    },
    /// A column asked for is not in the header.
    #[error("column `{column}` not found; the header has: {}", available.join(", "))]
    MissingColumn {
        /// The column that was asked for.
        column: String,
        /// The columns the header does have.
        available: Vec<String>,
    },
    /// A cell could not be read as a finite number.
    #[error("column `{column}`, line {line}: {} is not a finite number", if value.is_empty() { "an empty cell".to_string() } else { format!("`{value}`") })]
    NonNumeric {
        /// Column name.
        column: String,
        /// 1-based line number in the file (the header is line 1).
        line: u64,
        /// The cell text.
        value: String,
    },
    /// The design has fewer runs than the model has parameters (or exactly as many, which leaves
    /// no degrees of freedom for the error).
    #[error("the {model} model has {params} parameters (intercept included) but the data have only {runs} runs; at least {} runs are needed so that the residual has ≥ 1 degree of freedom", params + 1)]
    TooFewRuns {
        /// Model kind in words.
        model: String,
        /// Number of runs (rows).
        runs: usize,
        /// Number of model parameters including the intercept.
        params: usize,
    },
    /// The model matrix is singular: a term is a linear combination of the terms before it.
    #[error("the model matrix is singular: term `{term}` is aliased with (a linear combination of) the terms before it; use a smaller model or a design that separates it")]
    Singular {
        /// The first term found to be linearly dependent on the earlier ones.
        term: String,
    },
    /// A target (or range) that the fitted model cannot reach inside the design region.
    #[error("target {target} is outside the reachable range [{min:.6}, {max:.6}] of the fitted model over the design region")]
    Unreachable {
        /// The requested target (for a range goal, its nearer end).
        target: f64,
        /// Smallest predicted response over the region.
        min: f64,
        /// Largest predicted response over the region.
        max: f64,
    },
    /// A parameter outside its allowed range (a factor range, a number of runs, a generator…).
    #[error("{field} = `{value}` is invalid: {allowed}")]
    Invalid {
        /// Name of the field, flag or column.
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

impl DoeError {
    /// Shorthand for [`DoeError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        DoeError::Invalid {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, DoeError>;

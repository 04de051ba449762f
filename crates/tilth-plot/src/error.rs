//! The one error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong while drawing a chart.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A field of the chart's input is out of its allowed range.
    #[error("invalid chart input: `{field}` = {value}; allowed: {allowed}")]
    InvalidInput {
        /// The field (or column / element) at fault, e.g. `values[3]`.
        field: String,
        /// The value found, as text.
        value: String,
        /// What would have been accepted.
        allowed: String,
    },
    /// The output path does not end in `.png` or `.svg`.
    #[error("unsupported output format for `{path}`: the file name must end in .png or .svg")]
    UnsupportedFormat {
        /// The path given.
        path: PathBuf,
    },
    /// Reading or writing a file failed.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The drawing backend or the PNG encoder failed.
    #[error("rendering failed: {0}")]
    Render(String),
}

impl PlotError {
    /// Shorthand for [`PlotError::InvalidInput`].
    pub(crate) fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        PlotError::InvalidInput {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for PlotError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        PlotError::Render(e.to_string())
    }
}

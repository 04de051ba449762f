//! The one error type of the output writers: every variant names the file, the array or the
//! field at fault, with the value found and what is allowed.

use std::path::{Path, PathBuf};

/// Why an output could not be written or read back.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An I/O failure on `path` (nothing was left at `path` by an atomic writer).
    #[error("{}: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Arrays of one frame that must have one entry per particle (or per triangle) disagree.
    #[error("{what}: array `{array}` has {found} entries, expected {expected} (one per entry of `{reference}`)")]
    Length {
        what: &'static str,
        array: String,
        reference: &'static str,
        expected: usize,
        found: usize,
    },
    /// A value outside its allowed range or set.
    #[error("{what}: {field} = {value} is not allowed; allowed: {allowed}")]
    Invalid {
        what: &'static str,
        field: String,
        value: String,
        allowed: String,
    },
    /// A file written earlier (a `.pvd`, a time series, a summary) could not be read back.
    #[error("{}:{line}: {message}", .path.display())]
    Parse {
        path: PathBuf,
        /// 1-based line number, 0 where not known.
        line: usize,
        message: String,
    },
}

impl OutputError {
    /// A closure turning an `io::Error` into [`OutputError::Io`] on `path`.
    pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
        move |source| OutputError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    pub(crate) fn invalid(
        what: &'static str,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> OutputError {
        OutputError::Invalid {
            what,
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Checks that `array` has `expected` entries.
pub(crate) fn check_len(
    what: &'static str,
    reference: &'static str,
    expected: usize,
    array: &str,
    found: usize,
) -> Result<(), OutputError> {
    if found == expected {
        Ok(())
    } else {
        Err(OutputError::Length {
            what,
            array: array.to_string(),
            reference,
            expected,
            found,
        })
    }
}

/// A name used in a file name or as a CSV column / VTK array name: non-empty ASCII letters,
/// digits, `_`, `-` and `.` only (no separators, quotes or path characters).
pub(crate) fn check_name(what: &'static str, field: &str, name: &str) -> Result<(), OutputError> {
    let ok = !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-' || b == b'.');
    if ok && name != "." && name != ".." {
        Ok(())
    } else {
        Err(OutputError::invalid(
            what,
            field,
            format!("{name:?}"),
            "a non-empty name of ASCII letters, digits, '_', '-', '.'",
        ))
    }
}

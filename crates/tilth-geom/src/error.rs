//! Errors of the geometry crate. Every message names the file, mesh or field, the value and
//! what is allowed.

use std::path::PathBuf;

/// Everything that can go wrong in `tilth-geom`.
#[derive(Debug, thiserror::Error)]
pub enum GeomError {
    /// A file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An STL file could not be parsed or holds no usable triangle.
    #[error("{}: {message}", path.display())]
    Stl {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A parameter is outside its allowed range.
    #[error("invalid {field} = {value}: allowed {allowed}")]
    InvalidParameter {
        /// The parameter's name (a dotted path where it sits in a struct).
        field: String,
        /// The offending value, as written.
        value: String,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A mesh is malformed (bad index, non-finite vertex, zero-area triangle).
    #[error("mesh `{mesh}`: {message}")]
    InvalidMesh {
        /// The mesh's name.
        mesh: String,
        /// What is wrong with it.
        message: String,
    },
}

impl GeomError {
    /// Shorthand for [`GeomError::InvalidParameter`].
    pub fn param(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        GeomError::InvalidParameter {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), GeomError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(GeomError::param(field, value, "a finite value > 0"))
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(field: &str, value: f64) -> Result<(), GeomError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(GeomError::param(field, value, "a finite number"))
    }
}

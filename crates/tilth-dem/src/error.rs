//! Errors of building a world from bad input. Each message names the field, the value and
//! the allowed range (SPEC §8). Run-time blow-ups are a [`crate::Diagnosis`] instead.

use tilth_contact::ContactError;

/// A configuration or input error.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// A numeric field outside its allowed range.
    #[error("{field} = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        /// The field, e.g. `config.skin`.
        field: String,
        /// The offending value.
        value: f64,
        /// The allowed range, e.g. `(0, ∞)`.
        allowed: String,
    },
    /// A contact-law parameter outside its range (from `tilth-contact`).
    #[error("contact law: {0}")]
    Contact(#[from] ContactError),
    /// Anything else that makes the input unusable; the message says what and how to fix it.
    #[error("{0}")]
    Invalid(String),
}

impl DemError {
    /// Shorthand for [`DemError::OutOfRange`].
    pub fn out_of_range(field: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        DemError::OutOfRange {
            field: field.into(),
            value,
            allowed: allowed.into(),
        }
    }
}

/// `Ok(())` when `value` is finite and `> 0`, else an [`DemError::OutOfRange`] naming `field`.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), DemError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(DemError::out_of_range(field, value, "(0, ∞)"))
    }
}

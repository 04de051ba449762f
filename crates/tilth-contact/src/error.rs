//! Validation errors of the contact crate.

/// An input outside its physical range. The message names the field, the value and the range.
#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    /// Names the field, the value and the allowed range.
    #[error("{field} = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
}

/// `Ok(())` when `ok` holds, else [`ContactError::OutOfRange`] for `field` = `value`.
pub(crate) fn check(
    ok: bool,
    field: &'static str,
    value: f64,
    allowed: &'static str,
) -> Result<(), ContactError> {
    if ok {
        Ok(())
    } else {
        Err(ContactError::OutOfRange {
            field,
            value,
            allowed,
        })
    }
}

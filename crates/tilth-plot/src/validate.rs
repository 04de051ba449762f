//! Input checks shared by the charts; each error names the field, the value and the
//! allowed range.

use crate::PlotError;

/// Smallest and largest accepted image side (px).
pub(crate) const MIN_SIDE_PX: u32 = 200;
/// Largest accepted image side (px).
pub(crate) const MAX_SIDE_PX: u32 = 10_000;

/// The picture size (px) must lie in [`MIN_SIDE_PX`, `MAX_SIDE_PX`] on both sides.
pub(crate) fn size(size: (u32, u32)) -> Result<(), PlotError> {
    for (name, v) in [
        ("size.0 (width, px)", size.0),
        ("size.1 (height, px)", size.1),
    ] {
        if !(MIN_SIDE_PX..=MAX_SIDE_PX).contains(&v) {
            return Err(PlotError::invalid(
                name,
                v,
                format!("{MIN_SIDE_PX}..={MAX_SIDE_PX}"),
            ));
        }
    }
    Ok(())
}

/// Every element of `values` must be finite.
pub(crate) fn finite(field: &str, values: &[f64]) -> Result<(), PlotError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(PlotError::invalid(
            format!("{field}[{i}]"),
            values[i],
            "a finite number",
        )),
        None => Ok(()),
    }
}

/// `len` must equal `expected` (the length of `other`).
pub(crate) fn same_len(
    field: &str,
    len: usize,
    other: &str,
    expected: usize,
) -> Result<(), PlotError> {
    if len != expected {
        return Err(PlotError::invalid(
            format!("{field} (length)"),
            len,
            format!("the length of `{other}`, {expected}"),
        ));
    }
    Ok(())
}

/// `len` must be at least `min`.
pub(crate) fn min_len(field: &str, len: usize, min: usize) -> Result<(), PlotError> {
    if len < min {
        return Err(PlotError::invalid(
            format!("{field} (length)"),
            len,
            format!("at least {min}"),
        ));
    }
    Ok(())
}

/// A range (lo, hi) must be finite with lo < hi.
pub(crate) fn range(field: &str, r: (f64, f64)) -> Result<(), PlotError> {
    if !(r.0.is_finite() && r.1.is_finite() && r.0 < r.1) {
        return Err(PlotError::invalid(
            field,
            format!("({}, {})", r.0, r.1),
            "finite (low, high) with low < high",
        ));
    }
    Ok(())
}

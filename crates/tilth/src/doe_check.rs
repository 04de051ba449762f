//! Checks of a DOE data table before a fit (`tilth doe analyze | fit | optimize`): a response
//! column that is also listed as a factor (the fit would explain the response by itself:
//! R² = 1), and factor levels outside the region of any design of that many factors (coded
//! values beyond the largest axial distance α = (2^k)^¼ of a rotatable central composite
//! design, or actual values that code beyond it) — usually actual values read as coded ones.

use tilth_doe::analysis::Units;
use tilth_doe::{DataTable, Factor};

use crate::error::input;

/// Refuse what a fit of `factors` on `response` in `table` must not do (see the module doc).
pub fn check(
    table: &DataTable,
    response: &str,
    factors: &[String],
    units: Units,
    ranges: &[Factor],
) -> anyhow::Result<()> {
    if let Some(f) = factors.iter().find(|f| f.as_str() == response) {
        return Err(input(format!(
            "--factors: `{f}` is also the --response: a response cannot be one of its own \
             factors (the fit would reproduce it exactly, R² = 1)"
        )));
    }
    // the table may hold a design of more factors than are fitted: its columns bound k
    let k = factors
        .len()
        .max(table.header().len().saturating_sub(1))
        .max(1);
    let alpha = (2f64.powi(k as i32)).powf(0.25);
    for f in factors {
        let Ok(v) = table.numeric_column(f) else {
            continue; // the fit names the column
        };
        let coded: Vec<f64> = match units {
            Units::Coded => v,
            Units::Actual => match ranges.iter().find(|r| &r.name == f) {
                Some(r) if r.high > r.low => v
                    .iter()
                    .map(|x| (x - 0.5 * (r.low + r.high)) / (0.5 * (r.high - r.low)))
                    .collect(),
                _ => continue,
            },
        };
        if let Some((row, c)) = coded
            .iter()
            .enumerate()
            .find(|(_, c)| c.is_nan() || c.abs() > alpha * (1.0 + 1e-9))
        {
            let hint = match units {
                Units::Coded => {
                    "; are these actual values? give --units actual with --ranges NAME:LOW:HIGH"
                }
                Units::Actual => "; check the range given for it (--ranges)",
            };
            return Err(input(format!(
                "column `{f}` row {} (data row {}): coded level {c} lies outside [−{alpha:.4}, \
                 {alpha:.4}], the region of any design of {k} factors (α of a rotatable \
                 central composite design on every column but the response){hint}",
                row + 2,
                row + 1
            )));
        }
    }
    Ok(())
}

//! Predicted vs actual: the model's predictions against the observed responses, with the
//! line y = x on which a perfect model's points would lie (Design-Expert's diagnostic
//! plot; actual on x, predicted on y, both axes over the same range).

use crate::output::{write_figure, Figure};
use crate::style::{self, palette, DEFAULT_SIZE, LABEL_PX, TICK_PX};
use crate::{font, validate, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// The data of a predicted-vs-actual chart.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedVsActual {
    /// Title above the chart.
    pub title: String,
    /// The response's name, e.g. `"adhered mass"`; the axes read "Actual {quantity} ({unit})"
    /// and "Predicted {quantity} ({unit})".
    pub quantity: String,
    /// The response's unit, e.g. `"kg"` (empty: no unit shown).
    pub unit: String,
    /// Observed responses (finite).
    pub actual: Vec<f64>,
    /// Model predictions, one per observation (finite).
    pub predicted: Vec<f64>,
    /// Optional point labels (e.g. run numbers), empty or one per point.
    pub labels: Vec<String>,
    /// Picture size (px).
    pub size: (u32, u32),
}

impl PredictedVsActual {
    /// A chart of `predicted` against `actual` for `quantity` in `unit`, default size.
    pub fn new(
        quantity: impl Into<String>,
        unit: impl Into<String>,
        actual: Vec<f64>,
        predicted: Vec<f64>,
    ) -> Self {
        PredictedVsActual {
            title: "Predicted vs. actual".into(),
            quantity: quantity.into(),
            unit: unit.into(),
            actual,
            predicted,
            labels: Vec::new(),
            size: DEFAULT_SIZE,
        }
    }

    fn validate(&self) -> Result<(), PlotError> {
        validate::size(self.size)?;
        validate::min_len("actual", self.actual.len(), 1)?;
        validate::same_len(
            "predicted",
            self.predicted.len(),
            "actual",
            self.actual.len(),
        )?;
        validate::finite("actual", &self.actual)?;
        validate::finite("predicted", &self.predicted)?;
        if !self.labels.is_empty() {
            validate::same_len("labels", self.labels.len(), "actual", self.actual.len())?;
        }
        Ok(())
    }

    /// The common axis range: all values, padded by 5 % of their span (by half the
    /// magnitude, at least 0.5, when every value is equal).
    pub fn axis_range(&self) -> (f64, f64) {
        let (lo, hi) = style::extent(self.actual.iter().chain(&self.predicted));
        let span = hi - lo;
        let pad = if span > 0.0 {
            0.05 * span
        } else {
            0.5 * lo.abs().max(1.0)
        };
        (lo - pad, hi + pad)
    }

    fn axis_name(&self, which: &str) -> String {
        if self.unit.is_empty() {
            format!("{which} {}", self.quantity)
        } else {
            format!("{which} {} ({})", self.quantity, self.unit)
        }
    }
}

/// Writes the predicted-vs-actual chart to `path` (`.png` or `.svg`, atomically).
pub fn predicted_vs_actual(
    path: impl AsRef<Path>,
    chart: &PredictedVsActual,
) -> Result<(), PlotError> {
    chart.validate()?;
    write_figure(path.as_ref(), chart.size, chart)
}

impl Figure for PredictedVsActual {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = style::title_band(root, &self.title)?;
        let (lo, hi) = self.axis_range();
        let mut chart = style::xy_chart(&area, (lo, hi), (lo, hi))?;
        chart
            .configure_mesh()
            .x_desc(self.axis_name("Actual"))
            .y_desc(self.axis_name("Predicted"))
            .axis_desc_style(font::text(LABEL_PX))
            .label_style(font::text(TICK_PX))
            .x_label_formatter(&|v| style::format_value(*v, 4))
            .y_label_formatter(&|v| style::format_value(*v, 4))
            .max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .draw()?;
        chart
            .draw_series(LineSeries::new([(lo, lo), (hi, hi)], BLACK.stroke_width(2)))?
            .label("y = x")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.stroke_width(2)));
        let c = palette(0);
        chart
            .draw_series(
                self.actual
                    .iter()
                    .zip(&self.predicted)
                    .map(|(&a, &p)| Circle::new((a, p), 6, c.filled())),
            )?
            .label("runs")
            .legend(move |(x, y)| Circle::new((x + 8, y), 6, c.filled()));
        chart.draw_series(
            self.actual
                .iter()
                .zip(&self.predicted)
                .map(|(&a, &p)| Circle::new((a, p), 6, BLACK.stroke_width(1))),
        )?;
        if !self.labels.is_empty() {
            let s = font::text(TICK_PX * 0.85).pos(Pos::new(HPos::Left, VPos::Bottom));
            for ((&a, &p), l) in self.actual.iter().zip(&self.predicted).zip(&self.labels) {
                let (x, y) = chart.backend_coord(&(a, p));
                root.draw_text(l, &s, (x + 6, y - 4))?;
            }
        }
        style::legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_covers_all_points_with_padding() {
        let c = PredictedVsActual::new("m", "kg", vec![1.0, 3.0], vec![0.5, 2.0]);
        let (lo, hi) = c.axis_range();
        assert!((lo - (0.5 - 0.125)).abs() < 1e-12 && (hi - 3.125).abs() < 1e-12);
        let flat = PredictedVsActual::new("m", "kg", vec![2.0], vec![2.0]);
        let (lo, hi) = flat.axis_range();
        assert!(lo < 2.0 && hi > 2.0);
    }

    #[test]
    fn mismatched_lengths_are_rejected() {
        let c = PredictedVsActual::new("m", "kg", vec![1.0, 3.0], vec![0.5]);
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("predicted") && e.contains('2'), "{e}");
        let mut c = PredictedVsActual::new("m", "kg", vec![1.0], vec![f64::INFINITY]);
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("predicted[0]"));
        c.predicted = vec![1.0];
        c.labels = vec!["1".into(), "2".into()];
        assert!(c.validate().unwrap_err().to_string().contains("labels"));
    }
}

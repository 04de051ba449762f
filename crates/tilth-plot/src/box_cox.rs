//! The Box-Cox plot (Design-Expert's diagnostic for power transforms; Box & Cox 1964;
//! Montgomery, *Design and Analysis of Experiments*, §15.1.1): ln of the residual sum of
//! squares of the normalised transform against λ, with the confidence-interval height ln SS*,
//! the interval's ends, the best λ and the current one (λ = 1, no transform).

use crate::output::{write_figure, Figure};
use crate::style::{self, palette, LegendMark, LABEL_PX, TICK_PX};
use crate::{font, validate, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The data of a Box-Cox plot.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxCoxChart {
    /// Title above the chart, e.g. `"Box-Cox plot for Q — recommended transform: none"`.
    pub title: String,
    /// λ values of the curve (increasing, finite).
    pub lambda: Vec<f64>,
    /// ln SS_E(λ) at each λ (finite).
    pub ln_residual_ss: Vec<f64>,
    /// The best λ.
    pub best: f64,
    /// The current λ (1: the response as analysed).
    pub current: f64,
    /// Confidence interval ends (`None`: beyond the curve).
    pub ci: (Option<f64>, Option<f64>),
    /// ln SS*, the height that defines the interval.
    pub ln_ss_limit: f64,
    /// Confidence level in percent (for the legend), e.g. 95.
    pub confidence_percent: f64,
    /// Picture size (px).
    pub size: (u32, u32),
}

impl BoxCoxChart {
    fn validate(&self) -> Result<(), PlotError> {
        validate::size(self.size)?;
        validate::min_len("lambda", self.lambda.len(), 2)?;
        validate::same_len(
            "ln_residual_ss",
            self.ln_residual_ss.len(),
            "lambda",
            self.lambda.len(),
        )?;
        validate::finite("lambda", &self.lambda)?;
        validate::finite("ln_residual_ss", &self.ln_residual_ss)?;
        validate::finite(
            "best, current, ln_ss_limit",
            &[self.best, self.current, self.ln_ss_limit],
        )?;
        Ok(())
    }
}

/// Writes the Box-Cox plot to `path` (`.png` or `.svg`, atomically).
pub fn box_cox_chart(path: impl AsRef<Path>, chart: &BoxCoxChart) -> Result<(), PlotError> {
    chart.validate()?;
    write_figure(path.as_ref(), chart.size, chart)
}

impl Figure for BoxCoxChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = style::title_band(root, &self.title)?;
        let red = RGBColor(0xd6, 0x27, 0x28);
        let green = palette(2);
        let grey = RGBColor(90, 90, 90);
        let fmt = |v: Option<f64>, open: &str| v.map(|v| format!("{v:.2}")).unwrap_or(open.into());
        let entries = vec![
            (
                LegendMark::Line(palette(0), false),
                "ln(residual SS)".to_string(),
            ),
            (
                LegendMark::Line(red, true),
                format!(
                    "{:.0} % interval [{}, {}]",
                    self.confidence_percent,
                    fmt(self.ci.0, "< min"),
                    fmt(self.ci.1, "> max")
                ),
            ),
            (
                LegendMark::Line(green, false),
                format!("best λ = {:.2}", self.best),
            ),
            (
                LegendMark::Line(grey, true),
                format!("current λ = {}", self.current),
            ),
        ];
        let area = style::legend_strip(&area, &entries)?;
        let (l0, l1) = (self.lambda[0], *self.lambda.last().unwrap());
        let (lo, hi) = style::extent(
            self.ln_residual_ss
                .iter()
                .chain(std::iter::once(&self.ln_ss_limit)),
        );
        let pad = 0.06 * (hi - lo).max(1e-9);
        let (y0, y1) = (lo - pad, hi + pad);
        let mut chart = style::xy_chart(&area, (l0, l1), (y0, y1))?;
        chart
            .configure_mesh()
            .x_desc("Lambda (λ)")
            .y_desc("ln(residual SS)")
            .axis_desc_style(font::text(LABEL_PX))
            .label_style(font::text(TICK_PX))
            .x_label_formatter(&|v| style::format_value(style::snap_zero(*v, l1 - l0), 3))
            .y_label_formatter(&|v| style::format_value(*v, 4))
            .max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(220, 220, 220))
            .draw()?;
        chart.draw_series(DashedLineSeries::new(
            [(l0, self.ln_ss_limit), (l1, self.ln_ss_limit)],
            10,
            6,
            red.stroke_width(2),
        ))?;
        for v in [self.ci.0, self.ci.1].into_iter().flatten() {
            chart.draw_series(DashedLineSeries::new(
                [(v, y0), (v, y1)],
                10,
                6,
                red.stroke_width(2),
            ))?;
        }
        chart.draw_series(DashedLineSeries::new(
            [(self.current, y0), (self.current, y1)],
            6,
            6,
            grey.stroke_width(2),
        ))?;
        chart.draw_series(std::iter::once(PathElement::new(
            [(self.best, y0), (self.best, y1)],
            green.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(PathElement::new(
            self.lambda
                .iter()
                .copied()
                .zip(self.ln_residual_ss.iter().copied())
                .collect::<Vec<_>>(),
            palette(0).stroke_width(3),
        )))?;
        Ok(())
    }
}

//! Residual and influence charts as Design-Expert draws them: a statistic per run against run
//! order, against the predicted value, or against another variable, with horizontal limit
//! lines; runs beyond a limit are drawn in red and labelled (residuals vs predicted, residuals
//! vs run, Cook's distance vs run, leverage vs run, DFFITS vs run).

use crate::output::{write_figure, Figure};
use crate::style::{self, palette, LegendMark, DEFAULT_SIZE, LABEL_PX, TICK_PX};
use crate::{font, validate, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A horizontal limit line.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitLine {
    /// Legend text; lines with the same text share one legend entry (e.g. ±t limits).
    pub label: String,
    /// Height on the y axis.
    pub value: f64,
}

/// Colour of points beyond a limit and of the limit lines (red).
pub const FLAG_COLOR: [u8; 3] = [0xd6, 0x27, 0x28];

/// The data of a diagnostic chart.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagnosticChart {
    /// Title above the chart.
    pub title: String,
    /// x axis name (e.g. `"Run number"`, `"Predicted Q (kg)"`).
    pub x_label: String,
    /// y axis name.
    pub y_label: String,
    /// x of each point (finite).
    pub x: Vec<f64>,
    /// y of each point (finite).
    pub y: Vec<f64>,
    /// Point labels, empty or one per point (`""`: none); drawn for flagged points only
    /// unless [`DiagnosticChart::label_all`].
    pub labels: Vec<String>,
    /// Draw every label, not only those of flagged points.
    pub label_all: bool,
    /// Limit lines (finite).
    pub limits: Vec<LimitLine>,
    /// A point is flagged (red) when it lies above the smallest positive limit or below the
    /// largest negative one; when false, only points above a limit count (one-sided
    /// statistics such as Cook's distance or leverage).
    pub two_sided: bool,
    /// Join the points in x order (run-order plots).
    pub connect: bool,
    /// Draw the line y = 0.
    pub zero_line: bool,
    /// x axis ticks at integers only (run numbers).
    pub integer_x: bool,
    /// Picture size (px).
    pub size: (u32, u32),
}

impl DiagnosticChart {
    /// A chart of `y` against `x` without limits, default size.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        x: Vec<f64>,
        y: Vec<f64>,
    ) -> Self {
        DiagnosticChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x,
            y,
            labels: Vec::new(),
            label_all: false,
            limits: Vec::new(),
            two_sided: true,
            connect: false,
            zero_line: false,
            integer_x: false,
            size: DEFAULT_SIZE,
        }
    }

    fn validate(&self) -> Result<(), PlotError> {
        validate::size(self.size)?;
        validate::min_len("x", self.x.len(), 1)?;
        validate::same_len("y", self.y.len(), "x", self.x.len())?;
        validate::finite("x", &self.x)?;
        validate::finite("y", &self.y)?;
        if !self.labels.is_empty() {
            validate::same_len("labels", self.labels.len(), "x", self.x.len())?;
        }
        let lv: Vec<f64> = self.limits.iter().map(|l| l.value).collect();
        validate::finite("limits", &lv)?;
        Ok(())
    }

    /// Whether point `k` lies beyond a limit (see [`DiagnosticChart::two_sided`]).
    pub fn is_flagged(&self, k: usize) -> bool {
        let y = self.y[k];
        let upper = self
            .limits
            .iter()
            .map(|l| l.value)
            .filter(|v| *v > 0.0 || !self.two_sided)
            .fold(f64::INFINITY, f64::min);
        let lower = self
            .limits
            .iter()
            .map(|l| l.value)
            .filter(|v| *v < 0.0 && self.two_sided)
            .fold(f64::NEG_INFINITY, f64::max);
        y > upper || y < lower
    }

    /// The y range drawn: every point, every limit and 0, padded by 8 %.
    pub fn y_range(&self) -> (f64, f64) {
        let zero = [0.0];
        let limits = self.limits.iter().map(|l| &l.value);
        let (lo, hi) = style::extent(self.y.iter().chain(limits).chain(&zero));
        let pad = 0.08 * (hi - lo).max(1e-12);
        (lo - if lo < 0.0 { pad } else { 0.0 }, hi + pad)
    }
}

/// Writes the chart to `path` (`.png` or `.svg`, atomically).
pub fn diagnostic_chart(path: impl AsRef<Path>, chart: &DiagnosticChart) -> Result<(), PlotError> {
    chart.validate()?;
    write_figure(path.as_ref(), chart.size, chart)
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

impl Figure for DiagnosticChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = style::title_band(root, &self.title)?;
        let flagged: Vec<bool> = (0..self.x.len()).map(|k| self.is_flagged(k)).collect();
        let mut entries = vec![(LegendMark::Dot(palette(0)), "runs".to_string())];
        if flagged.iter().any(|&f| f) {
            entries.push((
                LegendMark::Dot(rgb(FLAG_COLOR)),
                "beyond a limit".to_string(),
            ));
        }
        let mut seen: Vec<&str> = Vec::new();
        for l in &self.limits {
            if !seen.contains(&l.label.as_str()) {
                seen.push(&l.label);
                entries.push((LegendMark::Line(rgb(FLAG_COLOR), true), l.label.clone()));
            }
        }
        let area = style::legend_strip(&area, &entries)?;
        let (xmin, xmax) = style::extent(&self.x);
        let xpad = if self.integer_x {
            0.7
        } else {
            0.06 * (xmax - xmin).max(1e-12 * xmax.abs().max(1.0))
        };
        let (x0, x1) = (xmin - xpad, xmax + xpad);
        let (y0, y1) = self.y_range();
        let mut chart = style::xy_chart(&area, (x0, x1), (y0, y1))?;
        let n_int = (xmax - xmin).round() as usize + 1;
        let x_fmt = |v: &f64| {
            if self.integer_x {
                if (v - v.round()).abs() < 1e-9 {
                    format!("{}", v.round() as i64)
                } else {
                    String::new()
                }
            } else {
                style::format_value(style::snap_zero(*v, x1 - x0), 4)
            }
        };
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .axis_desc_style(font::text(LABEL_PX))
            .label_style(font::text(TICK_PX))
            .x_labels(if self.integer_x {
                n_int.min(25) + 2
            } else {
                10
            })
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&|v| style::format_value(style::snap_zero(*v, y1 - y0), 4))
            .max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(220, 220, 220))
            .draw()?;
        if self.zero_line {
            chart.draw_series(std::iter::once(PathElement::new(
                [(x0, 0.0), (x1, 0.0)],
                RGBColor(90, 90, 90).stroke_width(1),
            )))?;
        }
        for l in &self.limits {
            chart.draw_series(DashedLineSeries::new(
                [(x0, l.value), (x1, l.value)],
                10,
                6,
                rgb(FLAG_COLOR).stroke_width(2),
            ))?;
        }
        if self.connect {
            let mut order: Vec<usize> = (0..self.x.len()).collect();
            order.sort_by(|&a, &b| self.x[a].total_cmp(&self.x[b]));
            chart.draw_series(std::iter::once(PathElement::new(
                order
                    .iter()
                    .map(|&k| (self.x[k], self.y[k]))
                    .collect::<Vec<_>>(),
                palette(0).mix(0.6).stroke_width(1),
            )))?;
        }
        let color = |k: usize| {
            if flagged[k] {
                rgb(FLAG_COLOR)
            } else {
                palette(0)
            }
        };
        chart.draw_series(
            (0..self.x.len()).map(|k| Circle::new((self.x[k], self.y[k]), 6, color(k).filled())),
        )?;
        chart.draw_series(
            (0..self.x.len())
                .map(|k| Circle::new((self.x[k], self.y[k]), 6, BLACK.stroke_width(1))),
        )?;
        if !self.labels.is_empty() {
            let s = font::text(TICK_PX * 0.9).pos(Pos::new(HPos::Left, VPos::Bottom));
            for (k, (label, &flag)) in self.labels.iter().zip(&flagged).enumerate() {
                if (flag || self.label_all) && !label.is_empty() {
                    let (x, y) = chart.backend_coord(&(self.x[k], self.y[k]));
                    root.draw_text(label, &s, (x + 7, y - 5))?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart(y: Vec<f64>, limits: &[f64], two_sided: bool) -> DiagnosticChart {
        let x = (1..=y.len()).map(|k| k as f64).collect();
        let mut c = DiagnosticChart::new("t", "Run", "y", x, y);
        c.limits = limits
            .iter()
            .map(|&v| LimitLine {
                label: "limit".into(),
                value: v,
            })
            .collect();
        c.two_sided = two_sided;
        c
    }

    #[test]
    fn flags_follow_the_limits() {
        let c = chart(vec![0.5, 3.6, -3.7, 2.0], &[3.5, -3.5], true);
        let f: Vec<bool> = (0..4).map(|k| c.is_flagged(k)).collect();
        assert_eq!(f, [false, true, true, false]);
        // One-sided (Cook's distance): only above the limit.
        let c = chart(vec![0.1, 1.2, 0.9], &[1.0], false);
        let f: Vec<bool> = (0..3).map(|k| c.is_flagged(k)).collect();
        assert_eq!(f, [false, true, false]);
        // No limits: nothing flagged.
        let c = chart(vec![10.0, -10.0], &[], true);
        assert!(!c.is_flagged(0) && !c.is_flagged(1));
    }

    #[test]
    fn the_range_shows_every_limit_and_zero() {
        let c = chart(vec![0.2, 0.3], &[4.0], false);
        let (lo, hi) = c.y_range();
        assert!(lo <= 0.0 && hi > 4.0);
        let c = chart(vec![-1.0, 1.0], &[3.0, -3.0], true);
        let (lo, hi) = c.y_range();
        assert!(lo < -3.0 && hi > 3.0);
    }
}

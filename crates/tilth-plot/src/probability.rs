//! Normal and half-normal probability plots (Design-Expert's "Normal plot of residuals" and
//! "Half-normal plot" of effects; Montgomery, *Design and Analysis of Experiments*, §3.4.1 and
//! §6.5; Daniel 1959).
//!
//! The i-th smallest of n values is plotted at the cumulative probability pᵢ = (i − ½)/n
//! (Hazen's plotting position) on a probability axis: the normal quantile z = Φ⁻¹(pᵢ), or
//! for a half-normal plot of |values| z = Φ⁻¹(½ + ½pᵢ). The axis is labelled in percent.
//! Φ⁻¹ is Acklam's rational approximation (relative error < 1.2 × 10⁻⁹).

use crate::output::{write_figure, Figure};
use crate::style::{self, palette, LegendMark, DEFAULT_SIZE, LABEL_PX, TICK_PX};
use crate::{font, validate, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// Φ⁻¹(p), the standard normal quantile, for p ∈ (0, 1) (P. J. Acklam, 2003: rational
/// approximations on the central region |p − ½| ≤ 0.475 and on the tails).
#[allow(clippy::excessive_precision)] // Acklam's published coefficients, as printed
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383577518672690e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let p_low = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < p_low {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - p_low {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Which probability axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProbabilityScale {
    /// Normal: signed values against Φ⁻¹(pᵢ).
    Normal,
    /// Half-normal: |values| against Φ⁻¹(½ + ½pᵢ).
    HalfNormal,
}

/// The straight line drawn for reference: value = a + b·z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReferenceLine {
    /// None.
    None,
    /// Through the first and third quartiles of the values (R's `qqline`).
    Quartiles,
    /// Through the origin with value = `slope`·z (half-normal plots: the slope is an estimate
    /// of the effects' standard error, e.g. Lenth's pseudo standard error).
    ThroughOrigin {
        /// Value per unit of z.
        slope: f64,
    },
}

/// The data of a probability plot.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbabilityPlot {
    /// Title above the chart.
    pub title: String,
    /// Name of the value axis, e.g. `"Externally studentized residuals"`.
    pub value_label: String,
    /// The values (finite).
    pub values: Vec<f64>,
    /// Point labels, empty or one per value (`""`: none), e.g. term names or run numbers.
    pub labels: Vec<String>,
    /// Point colours (RGB), empty (all blue) or one per value.
    pub colors: Vec<[u8; 3]>,
    /// Legend entries for the colours used: (colour, text); may be empty.
    pub color_legend: Vec<([u8; 3], String)>,
    /// Normal or half-normal.
    pub scale: ProbabilityScale,
    /// The reference line.
    pub reference: ReferenceLine,
    /// Text for the reference line in the legend.
    pub reference_label: String,
    /// Picture size (px).
    pub size: (u32, u32),
}

/// A plotted point: value (|value| on a half-normal plot), z, and the input index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbabilityPoint {
    /// Position on the value axis.
    pub value: f64,
    /// Position on the probability axis (a normal quantile).
    pub z: f64,
    /// Index into the input.
    pub index: usize,
}

impl ProbabilityPlot {
    /// A normal probability plot of `values` with a quartile line, default size.
    pub fn normal(
        title: impl Into<String>,
        value_label: impl Into<String>,
        values: Vec<f64>,
    ) -> Self {
        ProbabilityPlot {
            title: title.into(),
            value_label: value_label.into(),
            values,
            labels: Vec::new(),
            colors: Vec::new(),
            color_legend: Vec::new(),
            scale: ProbabilityScale::Normal,
            reference: ReferenceLine::Quartiles,
            reference_label: "normal line (quartiles)".into(),
            size: DEFAULT_SIZE,
        }
    }

    /// A half-normal plot of |`values`| without a reference line, default size.
    pub fn half_normal(
        title: impl Into<String>,
        value_label: impl Into<String>,
        values: Vec<f64>,
    ) -> Self {
        ProbabilityPlot {
            scale: ProbabilityScale::HalfNormal,
            reference: ReferenceLine::None,
            reference_label: String::new(),
            ..ProbabilityPlot::normal(title, value_label, values)
        }
    }

    fn validate(&self) -> Result<(), PlotError> {
        validate::size(self.size)?;
        validate::min_len("values", self.values.len(), 2)?;
        validate::finite("values", &self.values)?;
        if !self.labels.is_empty() {
            validate::same_len("labels", self.labels.len(), "values", self.values.len())?;
        }
        if !self.colors.is_empty() {
            validate::same_len("colors", self.colors.len(), "values", self.values.len())?;
        }
        if let ReferenceLine::ThroughOrigin { slope } = self.reference {
            validate::finite("reference slope", &[slope])?;
        }
        Ok(())
    }

    /// The plotted points in rank order (smallest value first).
    pub fn points(&self) -> Vec<ProbabilityPoint> {
        let n = self.values.len();
        let v = |k: usize| match self.scale {
            ProbabilityScale::Normal => self.values[k],
            ProbabilityScale::HalfNormal => self.values[k].abs(),
        };
        let mut idx: Vec<usize> = (0..n).collect();
        idx.sort_by(|&a, &b| v(a).total_cmp(&v(b)));
        idx.into_iter()
            .enumerate()
            .map(|(i, k)| {
                let p = (i as f64 + 0.5) / n as f64;
                let z = match self.scale {
                    ProbabilityScale::Normal => normal_quantile(p),
                    ProbabilityScale::HalfNormal => normal_quantile(0.5 + 0.5 * p),
                };
                ProbabilityPoint {
                    value: v(k),
                    z,
                    index: k,
                }
            })
            .collect()
    }

    /// (a, b) of the reference line value = a + b·z, if any.
    pub fn reference_coefficients(&self) -> Option<(f64, f64)> {
        match self.reference {
            ReferenceLine::None => None,
            ReferenceLine::ThroughOrigin { slope } => Some((0.0, slope)),
            ReferenceLine::Quartiles => {
                let mut v: Vec<f64> = self.points().iter().map(|q| q.value).collect();
                v.sort_by(f64::total_cmp);
                // Sample quartiles by linear interpolation (R type 7).
                let q = |p: f64| {
                    let h = (v.len() - 1) as f64 * p;
                    let (i, f) = (h.floor() as usize, h - h.floor());
                    v[i] + f * (v[(i + 1).min(v.len() - 1)] - v[i])
                };
                let (p1, p3) = (0.25, 0.75);
                let z = |p: f64| match self.scale {
                    ProbabilityScale::Normal => normal_quantile(p),
                    ProbabilityScale::HalfNormal => normal_quantile(0.5 + 0.5 * p),
                };
                let b = (q(p3) - q(p1)) / (z(p3) - z(p1));
                Some((q(p1) - b * z(p1), b))
            }
        }
    }
}

/// Writes the probability plot to `path` (`.png` or `.svg`, atomically).
pub fn probability_plot(path: impl AsRef<Path>, plot: &ProbabilityPlot) -> Result<(), PlotError> {
    plot.validate()?;
    write_figure(path.as_ref(), plot.size, plot)
}

/// Probability ticks (percent) of each scale.
fn ticks(scale: ProbabilityScale) -> &'static [f64] {
    match scale {
        ProbabilityScale::Normal => &[
            1.0, 5.0, 10.0, 20.0, 30.0, 50.0, 70.0, 80.0, 90.0, 95.0, 99.0,
        ],
        ProbabilityScale::HalfNormal => {
            &[0.0, 10.0, 20.0, 30.0, 50.0, 70.0, 80.0, 90.0, 95.0, 99.0]
        }
    }
}

fn tick_z(scale: ProbabilityScale, pct: f64) -> f64 {
    match scale {
        ProbabilityScale::Normal => normal_quantile(pct / 100.0),
        ProbabilityScale::HalfNormal => normal_quantile(0.5 + 0.5 * pct / 100.0),
    }
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

impl Figure for ProbabilityPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = style::title_band(root, &self.title)?;
        let pts = self.points();
        let line = self.reference_coefficients();
        let mut entries: Vec<(LegendMark, String)> = self
            .color_legend
            .iter()
            .map(|(c, t)| (LegendMark::Dot(rgb(*c)), t.clone()))
            .collect();
        if line.is_some() && !self.reference_label.is_empty() {
            entries.push((
                LegendMark::Line(RGBColor(0xd6, 0x27, 0x28), false),
                self.reference_label.clone(),
            ));
        }
        let area = style::legend_strip(&area, &entries)?;
        let (vmin, vmax) = style::extent(pts.iter().map(|q| &q.value));
        let span = (vmax - vmin).max(1e-12 * vmax.abs().max(1.0));
        let (x0, x1) = match self.scale {
            ProbabilityScale::Normal => (vmin - 0.08 * span, vmax + 0.12 * span),
            ProbabilityScale::HalfNormal => (0.0, vmax + 0.15 * span),
        };
        let zs: Vec<f64> = pts.iter().map(|q| q.z).collect();
        // The axis always spans the outer ticks (1 … 99 %, half-normal 0 … 99 %).
        let zlo = zs[0].min(tick_z(self.scale, ticks(self.scale)[0]));
        let zhi = zs[zs.len() - 1].max(tick_z(self.scale, 99.0));
        let (y0, y1) = (zlo - 0.15, zhi + 0.15);
        let scale = self.scale;
        let mut chart = style::xy_chart(&area, (x0, x1), (y0, y1))?;
        let y_desc = match scale {
            ProbabilityScale::Normal => "Normal % probability",
            ProbabilityScale::HalfNormal => "Half-normal % probability",
        };
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_desc(self.value_label.as_str())
            .y_desc(y_desc)
            .axis_desc_style(font::text(LABEL_PX))
            .label_style(font::text(TICK_PX))
            .x_label_formatter(&|v| style::format_value(style::snap_zero(*v, x1 - x0), 4))
            .max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(220, 220, 220))
            .draw()?;
        // The probability ticks: a grid line, a tick and the percentage at each key z.
        let grid = RGBColor(225, 225, 225);
        let tick_style = font::text(TICK_PX).pos(Pos::new(HPos::Right, VPos::Center));
        for (&pct, &z) in ticks(scale).iter().zip(
            ticks(scale)
                .iter()
                .map(|&p| tick_z(scale, p))
                .collect::<Vec<_>>()
                .iter(),
        ) {
            if z < y0 || z > y1 {
                continue;
            }
            chart.draw_series(std::iter::once(PathElement::new([(x0, z), (x1, z)], grid)))?;
            let (px, py) = chart.backend_coord(&(x0, z));
            root.draw(&PathElement::new(
                [(px - 5, py), (px, py)],
                BLACK.stroke_width(1),
            ))?;
            root.draw_text(&style::format_value(pct, 3), &tick_style, (px - 8, py))?;
        }
        if let Some((a, b)) = line {
            // value = a + b z over the z range of the chart, clipped to the x range.
            let (mut za, mut zb) = (y0, y1);
            if b.abs() > 0.0 {
                let (zc, zd) = ((x0 - a) / b, (x1 - a) / b);
                za = za.max(zc.min(zd));
                zb = zb.min(zc.max(zd));
            }
            if zb > za {
                chart.draw_series(std::iter::once(PathElement::new(
                    [(a + b * za, za), (a + b * zb, zb)],
                    RGBColor(0xd6, 0x27, 0x28).stroke_width(2),
                )))?;
            }
        }
        let color = |k: usize| self.colors.get(k).map(|c| rgb(*c)).unwrap_or(palette(0));
        chart.draw_series(
            pts.iter()
                .map(|q| Circle::new((q.value, q.z), 6, color(q.index).filled())),
        )?;
        chart.draw_series(
            pts.iter()
                .map(|q| Circle::new((q.value, q.z), 6, BLACK.stroke_width(1))),
        )?;
        if !self.labels.is_empty() {
            let s = font::text(TICK_PX * 0.9).pos(Pos::new(HPos::Left, VPos::Center));
            let (xr, _) = chart.plotting_area().get_pixel_range();
            for q in pts {
                let l = &self.labels[q.index];
                if l.is_empty() {
                    continue;
                }
                let (x, y) = chart.backend_coord(&(q.value, q.z));
                let (tw, _) = root.estimate_text_size(l, &s)?;
                // Right of the point, or left of it near the right edge.
                if x + 10 + tw as i32 <= xr.end {
                    root.draw_text(l, &s, (x + 10, y))?;
                } else {
                    root.draw_text(l, &s, (x - 10 - tw as i32, y))?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantiles_match_tables() {
        // Φ⁻¹ at standard table points (Abramowitz & Stegun, Table 26.5).
        for (p, z) in [
            (0.5, 0.0),
            (0.975, 1.959963985),
            (0.95, 1.644853627),
            (0.8413447461, 1.0),
            (0.001, -3.090232306),
            (0.99, 2.326347874),
        ] {
            assert!(
                (normal_quantile(p) - z).abs() < 1e-8,
                "{p}: {}",
                normal_quantile(p)
            );
            assert!((normal_quantile(1.0 - p) + z).abs() < 1e-8);
        }
    }

    #[test]
    fn plotting_positions_are_hazen_and_half_normal_uses_magnitudes() {
        let p = ProbabilityPlot::normal("t", "v", vec![3.0, -1.0, 2.0, 0.5]);
        let pts = p.points();
        let order: Vec<usize> = pts.iter().map(|q| q.index).collect();
        assert_eq!(order, [1, 3, 2, 0]);
        assert!((pts[0].z - normal_quantile(0.125)).abs() < 1e-15);
        assert!((pts[3].z - normal_quantile(0.875)).abs() < 1e-15);
        let h = ProbabilityPlot::half_normal("t", "v", vec![-3.0, 1.0, 2.0]);
        let pts = h.points();
        assert_eq!(
            pts.iter().map(|q| q.value).collect::<Vec<_>>(),
            [1.0, 2.0, 3.0]
        );
        // p = 1/6 → z = Φ⁻¹(½ + 1/12).
        assert!((pts[0].z - normal_quantile(0.5 + 1.0 / 12.0)).abs() < 1e-15);
        assert!(pts.iter().all(|q| q.z > 0.0));
    }

    #[test]
    fn quartile_line_passes_through_the_quartiles() {
        let v: Vec<f64> = (0..9).map(|i| i as f64).collect(); // quartiles 2 and 6
        let p = ProbabilityPlot::normal("t", "v", v);
        let (a, b) = p.reference_coefficients().unwrap();
        assert!((a + b * normal_quantile(0.25) - 2.0).abs() < 1e-12);
        assert!((a + b * normal_quantile(0.75) - 6.0).abs() < 1e-12);
    }
}

//! Time series: one or more named lines over time (s), e.g. particle numbers per zone
//! (the paper's Fig. 10), adhered mass, tool force or torque.

use crate::output::{write_figure, Figure};
use crate::style::{self, palette, DEFAULT_SIZE, LABEL_PX, TICK_PX};
use crate::{font, validate, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The most lines whose legend is drawn inside the plotting area, in its freest corner; a
/// chart of more has its legend in rows above the plotting area.
pub const LEGEND_INSIDE_MAX: usize = 4;

/// One named line: `values[k]` at `time[k]` of the chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text, e.g. `"S1"` or `"adhered mass"`.
    pub name: String,
    /// Values, one per time (finite), in the unit of the chart's `y_label`.
    pub values: Vec<f64>,
}

impl Series {
    /// A series named `name`.
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Self {
        Series {
            name: name.into(),
            values,
        }
    }
}

/// The data of a time-series chart.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeriesChart {
    /// Title above the chart.
    pub title: String,
    /// The y axis's name with its unit, e.g. `"Adhered mass (kg)"`.
    pub y_label: String,
    /// Times (s), finite and non-decreasing; shared by all series.
    pub time: Vec<f64>,
    /// The lines (at least one), each with one value per time.
    pub series: Vec<Series>,
    /// Picture size (px).
    pub size: (u32, u32),
}

impl TimeSeriesChart {
    /// A chart of `series` over `time` (s), default size.
    pub fn new(
        title: impl Into<String>,
        y_label: impl Into<String>,
        time: Vec<f64>,
        series: Vec<Series>,
    ) -> Self {
        TimeSeriesChart {
            title: title.into(),
            y_label: y_label.into(),
            time,
            series,
            size: DEFAULT_SIZE,
        }
    }

    fn validate(&self) -> Result<(), PlotError> {
        validate::size(self.size)?;
        validate::min_len("time", self.time.len(), 1)?;
        validate::finite("time", &self.time)?;
        if let Some(k) = self.time.windows(2).position(|w| w[1] < w[0]) {
            return Err(PlotError::invalid(
                format!("time[{}]", k + 1),
                self.time[k + 1],
                format!("≥ time[{k}] = {} (times must not decrease)", self.time[k]),
            ));
        }
        validate::min_len("series", self.series.len(), 1)?;
        for (k, s) in self.series.iter().enumerate() {
            let field = format!("series[{k}].values");
            validate::same_len(&field, s.values.len(), "time", self.time.len())?;
            validate::finite(&field, &s.values)?;
        }
        Ok(())
    }

    /// (t_min, t_max) and (y_min, y_max) of the axes: the data's extent, y padded by 5 %
    /// and starting at 0 when no value is negative (counts, masses).
    pub fn axis_ranges(&self) -> ((f64, f64), (f64, f64)) {
        let (t0, t1) = (self.time[0], self.time[self.time.len() - 1]);
        let t = if t1 > t0 {
            (t0, t1)
        } else {
            (t0 - 0.5, t0 + 0.5)
        };
        let (lo, hi) = style::extent(self.series.iter().flat_map(|s| &s.values));
        let lo = if lo >= 0.0 { 0.0 } else { lo };
        let span = hi - lo;
        let pad = if span > 0.0 {
            0.05 * span
        } else {
            0.5 * hi.abs().max(1.0)
        };
        let y_lo = if lo == 0.0 && span > 0.0 {
            0.0
        } else {
            lo - pad
        };
        (t, (y_lo, hi + pad))
    }
}

/// Writes the time-series chart to `path` (`.png` or `.svg`, atomically).
pub fn time_series(path: impl AsRef<Path>, chart: &TimeSeriesChart) -> Result<(), PlotError> {
    chart.validate()?;
    write_figure(path.as_ref(), chart.size, chart)
}

impl Figure for TimeSeriesChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = style::title_band(root, &self.title)?;
        // Many lines (the nine zones of the paper's Fig. 10) leave no free corner: their
        // legend goes in rows above the plotting area, where it hides none of them.
        let area = if self.series.len() > LEGEND_INSIDE_MAX {
            let entries: Vec<_> = self
                .series
                .iter()
                .enumerate()
                .map(|(k, s)| (style::LegendMark::Line(palette(k), false), s.name.clone()))
                .collect();
            style::legend_strip(&area, &entries)?
        } else {
            area
        };
        let (t, y) = self.axis_ranges();
        let mut chart = style::xy_chart(&area, t, y)?;
        chart
            .configure_mesh()
            .x_desc("Time (s)")
            .y_desc(self.y_label.as_str())
            .axis_desc_style(font::text(LABEL_PX))
            .label_style(font::text(TICK_PX))
            // A tick at zero up to round-off (−2.2e−16 on a range from −2.2 to 2.2) reads 0.
            .x_label_formatter(&|v| style::format_value(style::snap_zero(*v, t.1 - t.0), 4))
            .y_label_formatter(&|v| style::format_value(style::snap_zero(*v, y.1 - y.0), 4))
            .max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .draw()?;
        for (k, s) in self.series.iter().enumerate() {
            let c = palette(k);
            chart
                .draw_series(LineSeries::new(
                    self.time.iter().copied().zip(s.values.iter().copied()),
                    c.stroke_width(2),
                ))?
                .label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(3)));
        }
        if self.series.len() > LEGEND_INSIDE_MAX {
            return Ok(());
        }
        let points = self
            .series
            .iter()
            .flat_map(|s| self.time.iter().copied().zip(s.values.iter().copied()));
        let corner = style::best_legend_corner(points, t, y, self.series.len());
        style::legend(&mut chart, corner)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_start_at_zero_for_non_negative_data() {
        let c = TimeSeriesChart::new(
            "t",
            "n",
            vec![0.0, 1.0, 2.0],
            vec![Series::new("a", vec![5.0, 10.0, 7.0])],
        );
        let (t, y) = c.axis_ranges();
        assert_eq!(t, (0.0, 2.0));
        assert_eq!(y.0, 0.0);
        assert!((y.1 - 10.5).abs() < 1e-12);
        let c = TimeSeriesChart::new(
            "t",
            "F (N)",
            vec![0.0, 1.0],
            vec![Series::new("a", vec![-2.0, 2.0])],
        );
        let (_, y) = c.axis_ranges();
        assert!((y.0 + 2.2).abs() < 1e-12 && (y.1 - 2.2).abs() < 1e-12);
    }

    #[test]
    fn a_tick_at_zero_reads_0() {
        // A tick computed as a sum of steps lands near zero, not on it, in floating point.
        let v: f64 = 0.1 + 0.2 - 0.3;
        assert!(v != 0.0 && v.abs() < 1e-15, "{v}");
        assert_ne!(style::format_value(v, 4), "0");
        assert_eq!(style::format_value(style::snap_zero(v, 4.4), 4), "0");
        assert_eq!(style::format_value(style::snap_zero(0.2, 4.4), 4), "0.2");
        // A force from −0.1 to 0.1 N: plotters puts a tick at −1.39e−17 on the axis of
        // −0.11 … 0.11 N.
        let c = TimeSeriesChart::new(
            "t",
            "force (N)",
            vec![0.0, 1.0],
            vec![Series::new("a", vec![-0.1, 0.1])],
        );
        let d = std::env::temp_dir().join(format!("tilth-ts-zero-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let f = d.join("ts.svg");
        time_series(&f, &c).unwrap();
        let svg = std::fs::read_to_string(&f).unwrap();
        let labels: Vec<&str> = svg
            .split("</text>")
            .filter_map(|t| t.rsplit('>').next().map(str::trim))
            .collect();
        assert!(labels.contains(&"0"), "no tick labelled 0: {labels:?}");
        assert!(!labels.iter().any(|l| l.contains("e-1")), "{labels:?}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn bad_time_and_lengths_are_named() {
        let mut c = TimeSeriesChart::new(
            "t",
            "n",
            vec![0.0, 2.0, 1.0],
            vec![Series::new("a", vec![1.0; 3])],
        );
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("time[2]") && e.contains("decrease"), "{e}");
        c.time = vec![0.0, 1.0, 2.0];
        c.series.push(Series::new("b", vec![1.0; 2]));
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("series[1].values"));
        c.series.clear();
        assert!(c.validate().unwrap_err().to_string().contains("series"));
    }
}

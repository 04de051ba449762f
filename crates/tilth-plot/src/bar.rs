//! Bar chart of labelled categories, optionally grouped (several values per category side
//! by side), e.g. adhered particles per soil zone S1..S9 (the paper's Fig. 9).

use crate::output::{write_figure, Figure};
use crate::style::{self, palette, DEFAULT_SIZE, LABEL_PX, TICK_PX};
use crate::{font, validate, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// One group of bars: one value per category, drawn in one colour.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// Legend text (the legend is shown when there are two groups or more).
    pub name: String,
    /// Values, one per category (finite), in the unit of the chart's `y_label`.
    pub values: Vec<f64>,
}

/// The data of a bar chart.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    /// Title above the chart.
    pub title: String,
    /// The category axis's name, e.g. `"Soil zone"`.
    pub x_label: String,
    /// The value axis's name with its unit, e.g. `"Adhered particles (-)"`.
    pub y_label: String,
    /// Category names, left to right.
    pub categories: Vec<String>,
    /// One group for a plain bar chart, several for grouped bars.
    pub groups: Vec<BarGroup>,
    /// Write each bar's value above it.
    pub value_labels: bool,
    /// Picture size (px).
    pub size: (u32, u32),
}

impl BarChart {
    /// A plain (one-group) bar chart with value labels, default size.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        categories: Vec<String>,
        values: Vec<f64>,
    ) -> Self {
        BarChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            categories,
            groups: vec![BarGroup {
                name: String::new(),
                values,
            }],
            value_labels: true,
            size: DEFAULT_SIZE,
        }
    }

    fn validate(&self) -> Result<(), PlotError> {
        validate::size(self.size)?;
        validate::min_len("categories", self.categories.len(), 1)?;
        validate::min_len("groups", self.groups.len(), 1)?;
        for (k, g) in self.groups.iter().enumerate() {
            let field = format!("groups[{k}].values");
            validate::same_len(&field, g.values.len(), "categories", self.categories.len())?;
            validate::finite(&field, &g.values)?;
        }
        Ok(())
    }

    /// The value axis range: always includes 0, padded by 10 % for the value labels.
    pub fn value_range(&self) -> (f64, f64) {
        let (lo, hi) = self
            .groups
            .iter()
            .flat_map(|g| &g.values)
            .fold((0.0f64, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let span = if hi > lo { hi - lo } else { 1.0 };
        let lo = if lo < 0.0 { lo - 0.1 * span } else { 0.0 };
        (lo, hi + 0.1 * span)
    }

    /// Centre x of the bar of `group` in `category` (categories at 0, 1, 2, …; the groups
    /// share 80 % of each unit slot).
    pub fn bar_centre(&self, category: usize, group: usize) -> f64 {
        let g = self.groups.len() as f64;
        let w = 0.8 / g;
        category as f64 - 0.4 + w * (group as f64 + 0.5)
    }
}

/// Writes the bar chart to `path` (`.png` or `.svg`, atomically).
pub fn bar_chart(path: impl AsRef<Path>, chart: &BarChart) -> Result<(), PlotError> {
    chart.validate()?;
    write_figure(path.as_ref(), chart.size, chart)
}

impl Figure for BarChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = style::title_band(root, &self.title)?;
        let n = self.categories.len();
        let (lo, hi) = self.value_range();
        let name_w = style::max_text_width(root, &self.categories)?;
        let (w, _) = area.dim_in_pixel();
        let y_area = 90;
        let slot = w.saturating_sub(y_area + 30) as f64 / n as f64;
        let rotate = name_w as f64 > 0.9 * slot;
        let desc_px = (LABEL_PX * 1.8) as u32;
        let x_area = desc_px
            + 14
            + if rotate {
                name_w
            } else {
                (TICK_PX * 1.3) as u32
            };
        let mut chart = ChartBuilder::on(&area)
            .margin(14)
            .margin_right(30)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .axis_desc_style(font::text(LABEL_PX))
            .label_style(font::text(TICK_PX))
            .y_label_formatter(&|v| style::format_value(*v, 4))
            .max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .draw()?;
        let bar_w = 0.8 / self.groups.len() as f64;
        let half = 0.45 * bar_w;
        for (g, group) in self.groups.iter().enumerate() {
            let c = palette(g);
            let s = chart.draw_series(group.values.iter().enumerate().map(|(k, &v)| {
                let x = self.bar_centre(k, g);
                Rectangle::new([(x - half, 0.0), (x + half, v)], c.filled())
            }))?;
            if self.groups.len() > 1 {
                s.label(group.name.as_str()).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 16, y + 6)], c.filled())
                });
            }
        }
        if self.value_labels {
            let size = if self.groups.len() * n > 24 {
                TICK_PX * 0.75
            } else {
                TICK_PX
            };
            for (g, group) in self.groups.iter().enumerate() {
                for (k, &v) in group.values.iter().enumerate() {
                    let (x, y) = chart.backend_coord(&(self.bar_centre(k, g), v));
                    let (vpos, dy) = if v >= 0.0 {
                        (VPos::Bottom, -3)
                    } else {
                        (VPos::Top, 3)
                    };
                    let s = font::text(size).pos(Pos::new(HPos::Center, vpos));
                    root.draw_text(&style::format_value(v, 4), &s, (x, y + dy))?;
                }
            }
        }
        let at: Vec<(i32, i32)> = (0..n)
            .map(|k| chart.backend_coord(&(k as f64, lo)))
            .collect();
        if self.groups.len() > 1 {
            style::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        style::x_category_labels(root, &at, &self.categories, rotate)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zones() -> Vec<String> {
        (1..=9).map(|k| format!("S{k}")).collect()
    }

    #[test]
    fn grouped_bars_stay_inside_their_slot_and_do_not_overlap() {
        let mut c = BarChart::new("t", "zone", "n", zones(), vec![1.0; 9]);
        c.groups.push(BarGroup {
            name: "b".into(),
            values: vec![2.0; 9],
        });
        c.groups.push(BarGroup {
            name: "c".into(),
            values: vec![3.0; 9],
        });
        let w = 0.8 / 3.0;
        for k in 0..9 {
            for g in 0..3 {
                let x = c.bar_centre(k, g);
                assert!(
                    x - 0.45 * w >= k as f64 - 0.4 - 1e-12
                        && x + 0.45 * w <= k as f64 + 0.4 + 1e-12
                );
            }
            assert!(
                (c.bar_centre(k, 1) - k as f64).abs() < 1e-12,
                "middle group centred"
            );
        }
    }

    #[test]
    fn value_range_includes_zero() {
        let c = BarChart::new(
            "t",
            "zone",
            "n",
            vec!["a".into(), "b".into()],
            vec![3.0, 5.0],
        );
        assert_eq!(c.value_range(), (0.0, 5.5));
        let c = BarChart::new(
            "t",
            "zone",
            "n",
            vec!["a".into(), "b".into()],
            vec![-2.0, 2.0],
        );
        let (lo, hi) = c.value_range();
        assert!((lo + 2.4).abs() < 1e-12 && (hi - 2.4).abs() < 1e-12);
    }

    #[test]
    fn bad_group_length_is_named() {
        let mut c = BarChart::new("t", "zone", "n", zones(), vec![1.0; 8]);
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("groups[0].values") && e.contains('9'), "{e}");
        c.groups[0].values = vec![1.0; 9];
        c.groups[0].values[4] = f64::NAN;
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("groups[0].values[4]"));
    }
}

//! Shared look: sizes, fonts, palette, the title band, categorical axis labels and the
//! colour bar.

use crate::colormap::ColorMap;
use crate::font;
use crate::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Default picture size (px): 1000 × 700.
pub const DEFAULT_SIZE: (u32, u32) = (1000, 700);

/// Title font size (px).
pub(crate) const TITLE_PX: f64 = 26.0;
/// Axis description font size (px).
pub(crate) const LABEL_PX: f64 = 20.0;
/// Tick label and legend font size (px).
pub(crate) const TICK_PX: f64 = 16.0;
/// Height of the band reserved for the title (px).
pub(crate) const TITLE_BAND_PX: u32 = 46;

/// Ten distinguishable line / bar colours (matplotlib's *tab10*).
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// Colour number `k` of the palette (cycling).
pub(crate) fn palette(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// The smallest and largest of `values`; (∞, −∞) when there are none.
pub(crate) fn extent<'v>(values: impl IntoIterator<Item = &'v f64>) -> (f64, f64) {
    values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        })
}

/// The x–y chart of the 2-D plots over `x` × `y` in `area`: the common margins, room for an
/// axis description and tick labels below and left.
pub(crate) fn xy_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<XyChart<'a, DB>, PlotError> {
    Ok(ChartBuilder::on(area)
        .margin(14)
        .margin_right(30)
        .x_label_area_size((LABEL_PX * 1.8 + TICK_PX * 1.6) as u32)
        .y_label_area_size(90)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?)
}

/// The chart [`xy_chart`] makes.
pub(crate) type XyChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Draws `title` centred in a band at the top of `root` and returns the area below it.
pub(crate) fn title_band<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, PlotError> {
    let (w, h) = root.dim_in_pixel();
    let style = font::bold(TITLE_PX).pos(Pos::new(HPos::Center, VPos::Center));
    root.draw_text(title, &style, (w as i32 / 2, TITLE_BAND_PX as i32 / 2 + 2))?;
    Ok(root
        .clone()
        .shrink((0, TITLE_BAND_PX), (w, h.saturating_sub(TITLE_BAND_PX))))
}

/// Width (px) of the widest of `names` in the tick font.
pub(crate) fn max_text_width<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    names: &[String],
) -> Result<u32, PlotError> {
    let style = font::text(TICK_PX);
    let mut w = 0;
    for n in names {
        w = w.max(root.estimate_text_size(n, &style)?.0);
    }
    Ok(w)
}

/// Writes category names under an x axis: `at[k]` is the backend pixel of the axis point
/// below category k. Rotated names read bottom to top and end just below the axis.
pub(crate) fn x_category_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: &[(i32, i32)],
    names: &[String],
    rotate: bool,
) -> Result<(), PlotError> {
    for (p, name) in at.iter().zip(names) {
        if rotate {
            let style = font::text(TICK_PX)
                .transform(FontTransform::Rotate270)
                .pos(Pos::new(HPos::Right, VPos::Center));
            root.draw_text(name, &style, (p.0, p.1 + 8))?;
        } else {
            let style = font::text(TICK_PX).pos(Pos::new(HPos::Center, VPos::Top));
            root.draw_text(name, &style, (p.0, p.1 + 8))?;
        }
    }
    Ok(())
}

/// Writes category names left of a y axis: `at[k]` is the backend pixel of the axis point
/// beside category k.
pub(crate) fn y_category_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: &[(i32, i32)],
    names: &[String],
) -> Result<(), PlotError> {
    let style = font::text(TICK_PX).pos(Pos::new(HPos::Right, VPos::Center));
    for (p, name) in at.iter().zip(names) {
        root.draw_text(name, &style, (p.0 - 8, p.1))?;
    }
    Ok(())
}

/// Formats a tick or level value with up to `sig` significant digits, no trailing zeros,
/// scientific notation for very large or small magnitudes.
/// A tick value that is zero up to round-off of a range `span` (e.g. −5.55e−17 on an axis
/// from −0.5 to 0.25) is shown as 0.
pub(crate) fn snap_zero(v: f64, span: f64) -> f64 {
    if v.abs() <= 1e-9 * span.abs() {
        0.0
    } else {
        v
    }
}

pub(crate) fn format_value(v: f64, sig: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { v.to_string() };
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{:.*e}", sig.saturating_sub(1), v);
    }
    let decimals = (sig as i32 - 1 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// How a colour bar is filled.
pub(crate) enum BarFill<'a> {
    /// A smooth gradient over the range.
    Continuous,
    /// Bands between these increasing boundaries, each in the colour of its centre.
    Bands(&'a [f64]),
}

/// Draws a vertical colour bar for `cmap` over `range` in `area`: the bar spans the
/// area's full height (give it the plot's vertical pixel extent so the two line up), with
/// tick labels right of it (at the band boundaries for [`BarFill::Bands`]) and the rotated
/// `label` at the area's right edge.
pub(crate) fn colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    range: (f64, f64),
    label: &str,
    cmap: ColorMap,
    fill: BarFill<'_>,
) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let bar_w = 24u32;
    let (lo, hi) = range;
    let mut chart = ChartBuilder::on(area)
        .margin_left(12)
        .set_label_area_size(
            LabelAreaPosition::Right,
            w.saturating_sub(bar_w + 12).max(40),
        )
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    // Banded bars are ticked at the band boundaries (the contour levels), thinned to at most
    // 14 labels; a continuous bar gets about 8 round ticks.
    let level_ticks: Option<Vec<f64>> = match &fill {
        BarFill::Bands(edges) if edges.len() > 2 => {
            let inner = &edges[1..edges.len() - 1];
            let every = inner.len().div_ceil(14).max(1);
            Some(inner.iter().copied().step_by(every).collect())
        }
        _ => None,
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(if level_ticks.is_some() { 0 } else { 8 })
        .y_label_style(font::text(TICK_PX))
        .y_label_formatter(&|v| format_value(*v, 4))
        .draw()?;
    if let Some(ticks) = &level_ticks {
        let style = font::text(TICK_PX).pos(Pos::new(HPos::Left, VPos::Center));
        // backend_coord is absolute; the area draws relative to its own corner.
        let (bx, by) = area.get_base_pixel();
        for &t in ticks {
            let (x, y) = chart.backend_coord(&(1.0, t));
            let (x, y) = (x - bx, y - by);
            area.draw(&PathElement::new(
                [(x, y), (x + 6, y)],
                BLACK.stroke_width(1),
            ))?;
            area.draw_text(&format_value(t, 4), &style, (x + 9, y))?;
        }
    }
    let rect = |a: f64, b: f64, c: [u8; 3]| {
        Rectangle::new([(0.0, a), (1.0, b)], RGBColor(c[0], c[1], c[2]).filled())
    };
    match fill {
        BarFill::Continuous => {
            let n = 128;
            chart.draw_series((0..n).map(|k| {
                let a = lo + (hi - lo) * k as f64 / n as f64;
                let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
                rect(a, b, cmap.rgb((k as f64 + 0.5) / n as f64))
            }))?;
        }
        BarFill::Bands(edges) => {
            chart.draw_series(edges.windows(2).map(|e| {
                let c = cmap.rgb_in(0.5 * (e[0] + e[1]), lo, hi);
                rect(e[0].max(lo), e[1].min(hi), c)
            }))?;
        }
    }
    chart.draw_series(std::iter::once(Rectangle::new(
        [(0.0, lo), (1.0, hi)],
        BLACK.stroke_width(1),
    )))?;
    // The quantity's name, rotated to read bottom to top, at the right edge of the area.
    let style = font::text(LABEL_PX)
        .transform(FontTransform::Rotate270)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw_text(label, &style, (w as i32 - 14, h as i32 / 2))?;
    Ok(())
}

/// The sample drawn before a legend entry of a [`legend_strip`].
#[derive(Debug, Clone, Copy)]
pub(crate) enum LegendMark {
    /// A filled square (bars).
    Bar(RGBColor),
    /// A line; dashed when the flag is set (limit lines).
    Line(RGBColor, bool),
    /// A filled dot (points).
    Dot(RGBColor),
}

/// Height (px) of one row of a [`legend_strip`].
pub(crate) const LEGEND_ROW_PX: u32 = 24;

/// Rows of a legend strip: entries of widths `widths` (px) laid left to right, a new row when
/// the next would pass `avail`; returns the indices of each row.
pub(crate) fn legend_rows(widths: &[u32], avail: u32) -> Vec<Vec<usize>> {
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut used = 0;
    for (k, &w) in widths.iter().enumerate() {
        if rows.is_empty() || (used + w > avail && !rows.last().unwrap().is_empty()) {
            rows.push(Vec::new());
            used = 0;
        }
        rows.last_mut().unwrap().push(k);
        used += w;
    }
    rows
}

/// Draws a legend as centred rows at the top of `area`, outside any plotting area (so it
/// covers no data and no limit line), and returns the area below it.
pub(crate) fn legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(LegendMark, String)],
) -> Result<DrawingArea<DB, Shift>, PlotError> {
    if entries.is_empty() {
        return Ok(area.clone());
    }
    let (w, h) = area.dim_in_pixel();
    let style = font::text(TICK_PX);
    let mark_w = 26u32;
    let gap = 26u32;
    let mut widths = Vec::with_capacity(entries.len());
    for (_, text) in entries {
        widths.push(mark_w + area.estimate_text_size(text, &style)?.0 + gap);
    }
    let rows = legend_rows(&widths, w.saturating_sub(40));
    let left_style = style.pos(Pos::new(HPos::Left, VPos::Center));
    for (r, row) in rows.iter().enumerate() {
        let total: u32 = row
            .iter()
            .map(|&k| widths[k])
            .sum::<u32>()
            .saturating_sub(gap);
        let mut x = (w.saturating_sub(total) / 2) as i32;
        let y = (r as u32 * LEGEND_ROW_PX + LEGEND_ROW_PX / 2 + 2) as i32;
        for &k in row {
            let (mark, text) = &entries[k];
            match *mark {
                LegendMark::Bar(c) => {
                    area.draw(&Rectangle::new([(x, y - 7), (x + 18, y + 7)], c.filled()))?
                }
                LegendMark::Line(c, dashed) => {
                    if dashed {
                        for s in [0, 8, 16] {
                            area.draw(&PathElement::new(
                                [(x + s, y), (x + s + 5, y)],
                                c.stroke_width(2),
                            ))?;
                        }
                    } else {
                        area.draw(&PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)))?;
                    }
                }
                LegendMark::Dot(c) => {
                    area.draw(&Circle::new((x + 9, y), 5, c.filled()))?;
                    area.draw(&Circle::new((x + 9, y), 5, BLACK.stroke_width(1)))?;
                }
            }
            area.draw_text(text, &left_style, (x + mark_w as i32, y))?;
            x += widths[k] as i32;
        }
    }
    let used = rows.len() as u32 * LEGEND_ROW_PX + 6;
    Ok(area.clone().shrink((0, used), (w, h.saturating_sub(used))))
}

/// The legend box at `position` inside the plotting area.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(font::text(TICK_PX))
        .draw()?;
    Ok(())
}

/// The corner of the plotting area where a legend of `entries` lines hides the fewest of
/// `points` (data coordinates; ranges `x`, `y`): each corner's box is taken as 35 % of the
/// width and 7 % of the height per entry (+ 4 %). Ties prefer upper right, upper left,
/// lower right, lower left.
pub(crate) fn best_legend_corner(
    points: impl Iterator<Item = (f64, f64)> + Clone,
    x: (f64, f64),
    y: (f64, f64),
    entries: usize,
) -> SeriesLabelPosition {
    let bw = 0.35;
    let bh = (0.04 + 0.07 * entries as f64).min(0.9);
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, right, upper) in corners {
        let hidden = points
            .clone()
            .filter(|&(px, py)| {
                let u = (px - x.0) / (x.1 - x.0);
                let v = (py - y.0) / (y.1 - y.0);
                let in_x = if right { u >= 1.0 - bw } else { u <= bw };
                let in_y = if upper { v >= 1.0 - bh } else { v <= bh };
                in_x && in_y
            })
            .count();
        if hidden < best.0 {
            best = (hidden, pos);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legend_goes_where_the_data_is_not() {
        // A falling line from upper left to lower right: the free corners are upper right
        // and lower left; upper right wins the tie.
        let fall = (0..=100).map(|k| (k as f64, 100.0 - k as f64));
        let pos = best_legend_corner(fall, (0.0, 100.0), (0.0, 100.0), 2);
        assert!(matches!(pos, SeriesLabelPosition::UpperRight));
        // Data along the top: the legend goes to a lower corner.
        let top = (0..=100).map(|k| (k as f64, 95.0));
        let pos = best_legend_corner(top, (0.0, 100.0), (0.0, 100.0), 3);
        assert!(matches!(pos, SeriesLabelPosition::LowerRight));
    }

    #[test]
    fn legend_rows_wrap_when_full() {
        assert_eq!(legend_rows(&[100, 100, 100], 1000), vec![vec![0, 1, 2]]);
        assert_eq!(
            legend_rows(&[400, 400, 400], 900),
            vec![vec![0, 1], vec![2]]
        );
        // An entry wider than the strip still gets a row of its own.
        assert_eq!(legend_rows(&[1200, 10], 900), vec![vec![0], vec![1]]);
    }

    #[test]
    fn values_format_compactly() {
        assert_eq!(format_value(0.0, 4), "0");
        assert_eq!(format_value(2.5, 4), "2.5");
        assert_eq!(format_value(3.29164, 4), "3.292");
        assert_eq!(format_value(-0.48, 3), "-0.48");
        assert_eq!(format_value(2605.0, 4), "2605");
        assert_eq!(format_value(1.0e-5, 3), "1.00e-5");
        assert_eq!(format_value(f64::NAN, 3), "NaN");
    }
}

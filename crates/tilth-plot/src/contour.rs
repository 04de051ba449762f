//! Response-surface contour plot: a function f(x, y) over a rectangle, shown as filled
//! bands between contour levels (a colour map) with labelled isolines and, optionally, the
//! design points on top (the paper's Fig. 5 as contours, as Design-Expert draws them).
//!
//! f is sampled on a regular grid; the fill colours each pixel by the bilinear
//! interpolation of the grid, and the isolines come from marching squares on the same grid
//! ([`crate::isoline`]), so the band edges and the lines agree.

use crate::colormap::ColorMap;
use crate::isoline::{isolines, Grid};
use crate::output::{write_figure, Figure};
use crate::style::{self, BarFill, DEFAULT_SIZE, LABEL_PX, TICK_PX};
use crate::{font, validate, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// Which contour levels to draw.
#[derive(Debug, Clone, PartialEq)]
pub enum Levels {
    /// About this many "nice" levels (steps of 1, 2, 2.5 or 5 × 10ᵏ) inside the range of f.
    Count(usize),
    /// These levels (finite; sorted and de-duplicated before use).
    Values(Vec<f64>),
}

/// A response z = f(x, y) over a rectangle with the names of its axes: what a contour plot
/// ([`ContourPlot`]) and a 3-D surface plot ([`crate::SurfacePlot`]) show.
#[derive(Clone)]
pub struct Response2d<'a> {
    /// Title above the chart.
    pub title: String,
    /// x axis name with unit, e.g. `"Rolling friction p-p (-)"`.
    pub x_label: String,
    /// y axis name with unit.
    pub y_label: String,
    /// The response's name with unit (colour bar, vertical axis), e.g. `"Adhered mass (kg)"`.
    pub z_label: String,
    /// x range (lo, hi), lo < hi, in the unit of `x_label`.
    pub x_range: (f64, f64),
    /// y range (lo, hi), lo < hi, in the unit of `y_label`.
    pub y_range: (f64, f64),
    /// The surface z = f(x, y); must be finite over the whole rectangle.
    pub f: &'a dyn Fn(f64, f64) -> f64,
}

impl Response2d<'_> {
    /// Checks both ranges.
    pub(crate) fn validate(&self) -> Result<(), PlotError> {
        validate::range("x_range", self.x_range)?;
        validate::range("y_range", self.y_range)
    }

    /// The error for a value `v` of f at (x, y) that is not finite.
    pub(crate) fn not_finite(x: f64, y: f64, v: f64) -> PlotError {
        PlotError::invalid(
            format!("f({x}, {y})"),
            v,
            "a finite value everywhere in x_range × y_range",
        )
    }

    /// Whether (x, y) lies in the rectangle (edges included).
    pub(crate) fn contains(&self, x: f64, y: f64) -> bool {
        let (a, b) = (self.x_range, self.y_range);
        x >= a.0 && x <= a.1 && y >= b.0 && y <= b.1
    }
}

/// The data of a contour plot.
pub struct ContourPlot<'a> {
    /// The response, its rectangle and the names.
    pub response: Response2d<'a>,
    /// Contour levels.
    pub levels: Levels,
    /// Grid nodes per axis used to sample f (3..=1001).
    pub resolution: usize,
    /// Points (x, y) to mark, e.g. the design's runs (may be empty); points outside the
    /// rectangle are not drawn.
    pub design_points: Vec<(f64, f64)>,
    /// Labelled markers (x, y, label) drawn as stars on top, e.g. an optimum.
    pub markers: Vec<(f64, f64, String)>,
    /// Colour map of the bands.
    pub colormap: ColorMap,
    /// Picture size (px).
    pub size: (u32, u32),
}

impl<'a> ContourPlot<'a> {
    /// A contour plot of `f` over the rectangle with about 10 levels, a 101 × 101 grid,
    /// the perceptually uniform viridis map and the default size.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        z_label: impl Into<String>,
        x_range: (f64, f64),
        y_range: (f64, f64),
        f: &'a dyn Fn(f64, f64) -> f64,
    ) -> Self {
        ContourPlot {
            response: Response2d {
                title: title.into(),
                x_label: x_label.into(),
                y_label: y_label.into(),
                z_label: z_label.into(),
                x_range,
                y_range,
                f,
            },
            levels: Levels::Count(10),
            resolution: 101,
            design_points: Vec::new(),
            markers: Vec::new(),
            colormap: ColorMap::Viridis,
            size: DEFAULT_SIZE,
        }
    }

    fn validate(&self) -> Result<(), PlotError> {
        validate::size(self.size)?;
        self.response.validate()?;
        if !(3..=1001).contains(&self.resolution) {
            return Err(PlotError::invalid(
                "resolution",
                self.resolution,
                "3..=1001 grid nodes per axis",
            ));
        }
        match &self.levels {
            Levels::Count(n) if !(1..=100).contains(n) => {
                return Err(PlotError::invalid(
                    "levels",
                    format!("Count({n})"),
                    "Count(1..=100)",
                ))
            }
            Levels::Values(v) => {
                validate::min_len("levels", v.len(), 1)?;
                validate::finite("levels", v)?;
            }
            _ => {}
        }
        for (k, p) in self.design_points.iter().enumerate() {
            if !(p.0.is_finite() && p.1.is_finite()) {
                return Err(PlotError::invalid(
                    format!("design_points[{k}]"),
                    format!("({}, {})", p.0, p.1),
                    "finite (x, y)",
                ));
            }
        }
        Ok(())
    }

    /// Samples f on the grid; an error names the first point where f is not finite.
    pub fn sample(&self) -> Result<Grid, PlotError> {
        let n = self.resolution;
        let r = &self.response;
        let g = Grid::sample(r.x_range, r.y_range, n, n, r.f);
        if let Some(k) = g.values.iter().position(|v| !v.is_finite()) {
            return Err(Response2d::not_finite(
                g.x_at(k % n),
                g.y_at(k / n),
                g.values[k],
            ));
        }
        Ok(g)
    }

    /// The levels to draw for a surface spanning (z_min, z_max): strictly inside it.
    pub fn resolve_levels(&self, z: (f64, f64)) -> Vec<f64> {
        let mut v = match &self.levels {
            Levels::Count(n) => nice_levels(z.0, z.1, *n),
            Levels::Values(v) => v.clone(),
        };
        v.sort_by(f64::total_cmp);
        v.dedup();
        v.retain(|&l| l > z.0 && l < z.1);
        v
    }
}

/// A "nice" step for dividing `span` into about `n` parts: 1, 2, 2.5 or 5 × 10ᵏ, the
/// smallest such step ≥ span / n (Heckbert, *Nice numbers for graph labels*, Graphics
/// Gems 1990, with 2.5 added).
pub fn nice_step(span: f64, n: usize) -> f64 {
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|&s| s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * mag)
}

/// Multiples of [`nice_step`]`(hi − lo, n)` strictly between `lo` and `hi`.
pub fn nice_levels(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi <= lo || !(hi - lo).is_finite() {
        return Vec::new();
    }
    let step = nice_step(hi - lo, n);
    let mut k = (lo / step).floor() as i64;
    let mut out = Vec::new();
    loop {
        let l = k as f64 * step;
        if l >= hi {
            break;
        }
        if l > lo {
            // Snap tiny rounding noise (e.g. 0.30000000000000004) to the step's digits.
            let digits = (-step.log10().floor()).max(0.0) as i32 + 2;
            let p = 10f64.powi(digits);
            out.push((l * p).round() / p);
        }
        k += 1;
    }
    out
}

/// Writes the contour plot to `path` (`.png` or `.svg`, atomically).
pub fn response_surface_contour(
    path: impl AsRef<Path>,
    plot: &ContourPlot<'_>,
) -> Result<(), PlotError> {
    plot.validate()?;
    let grid = plot.sample()?;
    write_figure(path.as_ref(), plot.size, &Prepared { plot, grid })
}

/// A contour plot with its sampled grid.
struct Prepared<'p, 'a> {
    plot: &'p ContourPlot<'a>,
    grid: Grid,
}

/// Width (px) of the colour-bar strip right of the plot.
const COLORBAR_W: u32 = 150;

impl Figure for Prepared<'_, '_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let p = self.plot;
        let r = &p.response;
        let g = &self.grid;
        let area = style::title_band(root, &r.title)?;
        let (w, _) = area.dim_in_pixel();
        let (main, _) = area.split_horizontally(w.saturating_sub(COLORBAR_W));
        let (x0, x1) = r.x_range;
        let (y0, y1) = r.y_range;
        let mut chart = ChartBuilder::on(&main)
            .margin(14)
            .margin_right(20)
            .x_label_area_size((LABEL_PX * 1.8 + TICK_PX * 1.6) as u32)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)?;

        // Filled bands, rasterised at the plot's pixel size.
        let z = g.min_max();
        let levels = p.resolve_levels(z);
        let mut edges = Vec::with_capacity(levels.len() + 2);
        edges.push(z.0);
        edges.extend_from_slice(&levels);
        edges.push(z.1);
        let band_rgb: Vec<[u8; 3]> = edges
            .windows(2)
            .map(|e| p.colormap.rgb_in(0.5 * (e[0] + e[1]), z.0, z.1))
            .collect();
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let rgb = fill_bands(g, &levels, &band_rgb, pw as usize, ph as usize);
        if let Some(img) = BitMapElement::with_owned_buffer((x0, y1), (pw, ph), rgb) {
            chart.draw_series(std::iter::once(img))?;
        }
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(r.x_label.as_str())
            .y_desc(r.y_label.as_str())
            .axis_desc_style(font::text(LABEL_PX))
            .label_style(font::text(TICK_PX))
            .x_label_formatter(&|v| style::format_value(*v, 4))
            .y_label_formatter(&|v| style::format_value(*v, 4))
            .draw()?;

        // Isolines, each labelled once at its middle (by length) when long enough.
        let line_style = RGBColor(30, 30, 30).stroke_width(1);
        let label_style = font::text(TICK_PX * 0.85).pos(Pos::new(HPos::Center, VPos::Center));
        for &level in &levels {
            for line in isolines(g, level) {
                let px: Vec<(i32, i32)> =
                    line.points.iter().map(|q| chart.backend_coord(q)).collect();
                chart.draw_series(std::iter::once(PathElement::new(
                    line.points.clone(),
                    line_style,
                )))?;
                let lens: Vec<f64> = px
                    .windows(2)
                    .map(|w| (((w[1].0 - w[0].0).pow(2) + (w[1].1 - w[0].1).pow(2)) as f64).sqrt())
                    .collect();
                let total: f64 = lens.iter().sum();
                if total < 90.0 {
                    continue;
                }
                let (mut acc, mut at) = (0.0, px[0]);
                for (k, l) in lens.iter().enumerate() {
                    if acc + l >= 0.5 * total {
                        at = px[k + 1];
                        break;
                    }
                    acc += l;
                }
                let text = style::format_value(level, 4);
                let (tw, th) = root.estimate_text_size(&text, &label_style)?;
                let (hw, hh) = (tw as i32 / 2 + 3, th as i32 / 2 + 2);
                root.draw(&Rectangle::new(
                    [(at.0 - hw, at.1 - hh), (at.0 + hw, at.1 + hh)],
                    WHITE.mix(0.85).filled(),
                ))?;
                root.draw_text(&text, &label_style, at)?;
            }
        }
        let inside = |q: &&(f64, f64)| r.contains(q.0, q.1);
        let shown: Vec<(f64, f64)> = p.design_points.iter().filter(inside).copied().collect();
        if !shown.is_empty() {
            chart
                .draw_series(shown.iter().map(|&q| Circle::new(q, 5, BLACK.filled())))?
                .label("design points")
                .legend(|(x, y)| Circle::new((x + 8, y), 5, BLACK.filled()));
            chart.draw_series(
                shown
                    .iter()
                    .map(|&q| Circle::new(q, 6, WHITE.stroke_width(1))),
            )?;
            style::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }

        for (x, y, label) in &p.markers {
            if !(*x >= x0 && *x <= x1 && *y >= y0 && *y <= y1) {
                continue;
            }
            let (px, py) = chart.backend_coord(&(*x, *y));
            // A five-pointed star, white-edged so it reads on every band.
            let star: Vec<(i32, i32)> = (0..10)
                .map(|k| {
                    let r = if k % 2 == 0 { 11.0 } else { 4.5 };
                    let a = std::f64::consts::PI * (k as f64 / 5.0 - 0.5);
                    (px + (r * a.cos()) as i32, py + (r * a.sin()) as i32)
                })
                .collect();
            root.draw(&Polygon::new(
                star.clone(),
                RGBColor(0xd6, 0x27, 0x28).filled(),
            ))?;
            let mut ring = star;
            ring.push(ring[0]);
            root.draw(&PathElement::new(ring, WHITE.stroke_width(1)))?;
            if !label.is_empty() {
                let s = font::text(TICK_PX).pos(Pos::new(HPos::Left, VPos::Center));
                let (tw, th) = root.estimate_text_size(label, &s)?;
                let (xr, _) = chart.plotting_area().get_pixel_range();
                let lx = if px + 14 + tw as i32 <= xr.end {
                    px + 14
                } else {
                    px - 14 - tw as i32
                };
                root.draw(&Rectangle::new(
                    [
                        (lx - 3, py - th as i32 / 2 - 2),
                        (lx + tw as i32 + 3, py + th as i32 / 2 + 2),
                    ],
                    WHITE.mix(0.85).filled(),
                ))?;
                root.draw_text(label, &s, (lx, py))?;
            }
        }

        // Colour bar aligned with the plot's vertical extent.
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let (rw, _) = root.dim_in_pixel();
        let left = xr.end as u32 + 20;
        let bar_area = root.clone().shrink(
            (left, yr.start as u32),
            (rw.saturating_sub(left), (yr.end - yr.start) as u32),
        );
        style::colorbar(&bar_area, z, &r.z_label, p.colormap, BarFill::Bands(&edges))?;
        Ok(())
    }
}

/// The filled-contour raster (RGB, `pw` × `ph` px, row 0 at the top = the grid's y.1):
/// pixel (i, j) takes the colour `band_rgb[b]` of the band b = number of `levels` (sorted)
/// ≤ the bilinear value of the grid at the pixel's centre.
pub(crate) fn fill_bands(
    g: &Grid,
    levels: &[f64],
    band_rgb: &[[u8; 3]],
    pw: usize,
    ph: usize,
) -> Vec<u8> {
    let (x0, x1) = g.x;
    let (y0, y1) = g.y;
    let mut rgb = vec![0u8; pw * ph * 3];
    for j in 0..ph {
        let y = y1 - (j as f64 + 0.5) / ph as f64 * (y1 - y0);
        for i in 0..pw {
            let x = x0 + (i as f64 + 0.5) / pw as f64 * (x1 - x0);
            let v = g.interpolate(x, y);
            let band = levels.partition_point(|&l| l <= v);
            let k = 3 * (j * pw + i);
            rgb[k..k + 3].copy_from_slice(&band_rgb[band]);
        }
    }
    rgb
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_levels_are_nice_inside_and_evenly_spaced() {
        for &(lo, hi, n) in &[
            (0.0, 1.0, 10),
            (1.89, 4.80, 8),
            (-3.7, 12.2, 6),
            (2.9e-5, 3.1e-5, 5),
            (100.0, 2605.0, 10),
        ] {
            let v = nice_levels(lo, hi, n);
            assert!(!v.is_empty());
            assert!(v.iter().all(|&l| l > lo && l < hi), "{v:?}");
            let step = nice_step(hi - lo, n);
            // The step is m × 10^k with m ∈ {1, 2, 2.5, 5} and at least span / n ...
            let m = step / 10f64.powf(step.log10().floor());
            assert!(
                [1.0, 2.0, 2.5, 5.0, 10.0]
                    .iter()
                    .any(|c| (m - c).abs() < 1e-9),
                "step {step}"
            );
            assert!(step >= (hi - lo) / n as f64 * (1.0 - 1e-9));
            // ... and at most 2 × span / n (gaps between nice mantissas are ≤ 2×), so the
            // count lies within [n/2 − 1, n].
            assert!(
                v.len() as f64 >= n as f64 / 2.0 - 1.0 && v.len() <= n,
                "{lo} {hi} {n}: {v:?}"
            );
            for w in v.windows(2) {
                assert!(((w[1] - w[0]) - step).abs() < 1e-9 * step.max(1.0), "{v:?}");
            }
        }
        assert_eq!(nice_levels(0.0, 1.0, 10)[2], 0.3);
        assert!(nice_levels(1.0, 1.0, 5).is_empty());
    }

    #[test]
    fn non_finite_surface_is_reported_with_its_coordinates() {
        let f = |x: f64, _y: f64| 1.0 / x; // infinite at x = 0
        let c = ContourPlot::new("t", "x", "y", "z", (-1.0, 1.0), (0.0, 1.0), &f);
        let e = c.sample().unwrap_err().to_string();
        assert!(e.contains("f(0") && e.contains("inf"), "{e}");
        let mut c = ContourPlot::new("t", "x", "y", "z", (1.0, 1.0), (0.0, 1.0), &f);
        assert!(c.validate().unwrap_err().to_string().contains("x_range"));
        c.response.x_range = (1.0, 2.0);
        c.resolution = 2;
        assert!(c.validate().unwrap_err().to_string().contains("resolution"));
    }

    #[test]
    fn bands_follow_the_function() {
        // f = x on [0, 1] × [0, 2], levels at quarters: pixel column i lies in band
        // ⌊4 (i + ½) / pw⌋, whatever the row; f = y puts the bands in rows, top = highest.
        let colours = [[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]];
        let levels = [0.25, 0.5, 0.75];
        let (pw, ph) = (40, 30);
        let g = Grid::sample((0.0, 1.0), (0.0, 2.0), 11, 11, &|x, _| x);
        let rgb = fill_bands(&g, &levels, &colours, pw, ph);
        for j in 0..ph {
            for i in 0..pw {
                let expect = (4.0 * (i as f64 + 0.5) / pw as f64).floor() as u8;
                assert_eq!(rgb[3 * (j * pw + i)], expect, "pixel ({i}, {j})");
            }
        }
        let g = Grid::sample((0.0, 1.0), (0.0, 1.0), 11, 11, &|_, y| y);
        let rgb = fill_bands(&g, &levels, &colours, pw, ph);
        for j in 0..ph {
            let y = 1.0 - (j as f64 + 0.5) / ph as f64;
            assert_eq!(rgb[3 * j * pw], (4.0 * y).floor() as u8, "row {j}");
        }
    }

    #[test]
    fn explicit_levels_are_sorted_and_clipped_to_the_surface() {
        let f = |x: f64, y: f64| x + y;
        let mut c = ContourPlot::new("t", "x", "y", "z", (0.0, 1.0), (0.0, 1.0), &f);
        c.levels = Levels::Values(vec![1.5, -1.0, 0.5, 1.0, 0.5, 3.0]);
        assert_eq!(c.resolve_levels((0.0, 2.0)), vec![0.5, 1.0, 1.5]);
    }
}

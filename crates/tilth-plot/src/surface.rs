//! 3-D response surface (the paper's Fig. 5, Design-Expert's "3D surface"): z = f(x, y) over a
//! rectangle as a mesh of quadrilaterals coloured by height, in plotters' 3-D chart (x to the
//! right, the response up, y into the picture), with the observed runs as dots — red above
//! the surface, pink below, each joined to it by a thin line — and a colour bar.
//!
//! Faces are drawn back to front by their projected depth (painter's algorithm).

use crate::colormap::ColorMap;
use crate::contour::Response2d;
use crate::output::{write_figure, Figure};
use crate::style::{self, BarFill, DEFAULT_SIZE, LABEL_PX, TICK_PX};
use crate::{font, validate, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A sampled surface: node x's, node y's, values `z[j·n + i]` at (x[i], y[j]).
pub type SurfaceGrid = (Vec<f64>, Vec<f64>, Vec<f64>);

/// The data of a 3-D surface plot.
pub struct SurfacePlot<'a> {
    /// The response, its rectangle and the names (y goes into the picture, the response up).
    pub response: Response2d<'a>,
    /// Grid nodes per axis (3..=201).
    pub resolution: usize,
    /// Colour map of the faces.
    pub colormap: ColorMap,
    /// Observed runs (x, y, response) to mark; those outside the rectangle are left out.
    pub points: Vec<(f64, f64, f64)>,
    /// Rotation about the vertical axis (radians).
    pub yaw: f64,
    /// Tilt towards the viewer (radians).
    pub pitch: f64,
    /// Picture size (px).
    pub size: (u32, u32),
    /// Lines of a key drawn at the top left under the title, e.g. the factors' full names
    /// when the axes carry their short ones (`"C — soil-soil coefficient of rolling friction"`).
    pub key: Vec<String>,
}

impl<'a> SurfacePlot<'a> {
    /// A surface of `response` on a 31 × 31 grid, viridis, yaw 0.7, pitch 0.45, default size
    /// (the response of a [`crate::ContourPlot`] can be shown as a surface as it is).
    pub fn new(response: Response2d<'a>) -> Self {
        SurfacePlot {
            response,
            resolution: 31,
            colormap: ColorMap::Viridis,
            points: Vec::new(),
            yaw: 0.7,
            pitch: 0.45,
            size: DEFAULT_SIZE,
            key: Vec::new(),
        }
    }

    fn validate(&self) -> Result<(), PlotError> {
        validate::size(self.size)?;
        self.response.validate()?;
        if !(3..=201).contains(&self.resolution) {
            return Err(PlotError::invalid(
                "resolution",
                self.resolution,
                "3..=201 grid nodes per axis",
            ));
        }
        validate::finite("yaw, pitch", &[self.yaw, self.pitch])?;
        for (k, p) in self.points.iter().enumerate() {
            if !(p.0.is_finite() && p.1.is_finite() && p.2.is_finite()) {
                return Err(PlotError::invalid(
                    format!("points[{k}]"),
                    format!("({}, {}, {})", p.0, p.1, p.2),
                    "finite (x, y, response)",
                ));
            }
        }
        Ok(())
    }

    /// The grid: node coordinates per axis and values `z[j·n + i]` at (xs[i], ys[j]); an
    /// error names the first node where f is not finite.
    pub fn sample(&self) -> Result<SurfaceGrid, PlotError> {
        let n = self.resolution;
        let lin = |r: (f64, f64)| -> Vec<f64> {
            (0..n)
                .map(|i| r.0 + (r.1 - r.0) * i as f64 / (n - 1) as f64)
                .collect()
        };
        let r = &self.response;
        let (xs, ys) = (lin(r.x_range), lin(r.y_range));
        let mut z = Vec::with_capacity(n * n);
        for &y in &ys {
            for &x in &xs {
                let v = (r.f)(x, y);
                if !v.is_finite() {
                    return Err(Response2d::not_finite(x, y, v));
                }
                z.push(v);
            }
        }
        Ok((xs, ys, z))
    }
}

/// Writes the surface plot to `path` (`.png` or `.svg`, atomically).
pub fn response_surface_3d(
    path: impl AsRef<Path>,
    plot: &SurfacePlot<'_>,
) -> Result<(), PlotError> {
    plot.validate()?;
    let grid = plot.sample()?;
    write_figure(path.as_ref(), plot.size, &Prepared { plot, grid })
}

struct Prepared<'p, 'a> {
    plot: &'p SurfacePlot<'a>,
    grid: SurfaceGrid,
}

/// Width (px) of the colour-bar strip.
const COLORBAR_W: u32 = 150;

impl Figure for Prepared<'_, '_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let p = self.plot;
        let r = &p.response;
        let (xs, ys, z) = &self.grid;
        let n = xs.len();
        let area = style::title_band(root, &r.title)?;
        let (w, h) = area.dim_in_pixel();
        let (main, bar) = area.split_horizontally(w.saturating_sub(COLORBAR_W));
        let key_style = font::text(TICK_PX).pos(Pos::new(HPos::Left, VPos::Top));
        for (k, line) in p.key.iter().enumerate() {
            main.draw_text(line, &key_style, (16, 4 + k as i32 * (TICK_PX as i32 + 6)))?;
        }
        let inside = |q: &&(f64, f64, f64)| r.contains(q.0, q.1);
        let shown: Vec<(f64, f64, f64)> = p.points.iter().filter(inside).copied().collect();
        let (zs_lo, zs_hi) = style::extent(z);
        let (lo, hi) = shown
            .iter()
            .map(|q| q.2)
            .fold((zs_lo, zs_hi), |(a, b), v| (a.min(v), b.max(v)));
        let span = (hi - lo).max(1e-12 * hi.abs().max(1.0));
        let (z0, z1) = (lo - 0.04 * span, hi + 0.04 * span);
        let (x0, x1) = r.x_range;
        let (y0, y1) = r.y_range;
        let mut chart = ChartBuilder::on(&main)
            .margin(30)
            .margin_left(60)
            .build_cartesian_3d(x0..x1, z0..z1, y0..y1)?;
        let (yaw, pitch) = (p.yaw, p.pitch);
        chart.with_projection(|mut pb| {
            pb.yaw = yaw;
            pb.pitch = pitch;
            pb.scale = 0.8;
            pb.into_matrix()
        });
        // The x and y axes meet at the front corner (x1, y1) for a positive yaw: leave out the
        // x labels within 12 % of x1 so that none prints over the y axis's first label.
        let fx = |v: &f64| {
            if *v > x1 - 0.12 * (x1 - x0) && yaw > 0.0 {
                String::new()
            } else {
                style::format_value(style::snap_zero(*v, x1 - x0), 3)
            }
        };
        let fy = |v: &f64| style::format_value(style::snap_zero(*v, z1 - z0), 3);
        let fz = |v: &f64| style::format_value(style::snap_zero(*v, y1 - y0), 3);
        chart
            .configure_axes()
            .label_style(font::text(TICK_PX * 0.85))
            .x_formatter(&fx)
            .y_formatter(&fy)
            .z_formatter(&fz)
            .x_labels(5)
            .y_labels(6)
            .z_labels(5)
            .max_light_lines(1)
            .light_grid_style(RGBColor(235, 235, 235))
            .bold_grid_style(RGBColor(200, 200, 200))
            .axis_panel_style(RGBColor(248, 248, 248))
            .draw()?;

        // Faces, back to front.
        let coord = chart.as_coord_spec();
        let mut faces: Vec<(i32, usize, usize)> = Vec::with_capacity((n - 1) * (n - 1));
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let xm = 0.5 * (xs[i] + xs[i + 1]);
                let ym = 0.5 * (ys[j] + ys[j + 1]);
                let zm = 0.25
                    * (z[j * n + i]
                        + z[j * n + i + 1]
                        + z[(j + 1) * n + i]
                        + z[(j + 1) * n + i + 1]);
                faces.push((coord.projected_depth(&xm, &zm, &ym), i, j));
            }
        }
        faces.sort_by_key(|f| std::cmp::Reverse(f.0));
        let edge = RGBColor(40, 40, 40).mix(0.25);
        for &(_, i, j) in &faces {
            let c = [
                (xs[i], z[j * n + i], ys[j]),
                (xs[i + 1], z[j * n + i + 1], ys[j]),
                (xs[i + 1], z[(j + 1) * n + i + 1], ys[j + 1]),
                (xs[i], z[(j + 1) * n + i], ys[j + 1]),
            ];
            let zm = 0.25 * (c[0].1 + c[1].1 + c[2].1 + c[3].1);
            let rgb = p.colormap.rgb_in(zm, zs_lo, zs_hi);
            chart.draw_series(std::iter::once(Polygon::new(
                c.to_vec(),
                RGBColor(rgb[0], rgb[1], rgb[2]).filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![c[0], c[1], c[2], c[3], c[0]],
                edge.stroke_width(1),
            )))?;
        }
        // Observed runs: a line from the surface to the point, then the dot.
        let above = RGBColor(0xd6, 0x27, 0x28);
        let below = RGBColor(0xff, 0x9d, 0xa6);
        for &(x, y, v) in &shown {
            let s = (r.f)(x, y);
            let col = if v >= s { above } else { below };
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, s, y), (x, v, y)],
                BLACK.stroke_width(1),
            )))?;
            chart.draw_series(std::iter::once(Circle::new((x, v, y), 5, col.filled())))?;
            chart.draw_series(std::iter::once(Circle::new(
                (x, v, y),
                5,
                BLACK.stroke_width(1),
            )))?;
        }

        // Axis names, placed beyond the middle of the front edges, pushed away from the centre.
        let centre = chart
            .as_coord_spec()
            .translate(&(0.5 * (x0 + x1), z0, 0.5 * (y0 + y1)));
        let lab = font::text(LABEL_PX * 0.9);
        let place = |a: (f64, f64, f64), b: (f64, f64, f64)| {
            let pa = chart.as_coord_spec().translate(&a);
            let pb = chart.as_coord_spec().translate(&b);
            let (mx, my) = ((pa.0 + pb.0) / 2, (pa.1 + pb.1) / 2);
            let (dx, dy) = ((mx - centre.0) as f64, (my - centre.1) as f64);
            let d = (dx * dx + dy * dy).sqrt().max(1.0);
            (mx + (52.0 * dx / d) as i32, my + (52.0 * dy / d) as i32)
        };
        // The front x edge and front y edge at the bottom: the ones nearest the viewer.
        let depth = |q: (f64, f64, f64)| chart.as_coord_spec().projected_depth(&q.0, &q.1, &q.2);
        let yf = if depth((x0, z0, y0)) <= depth((x0, z0, y1)) {
            y0
        } else {
            y1
        };
        let xf = if depth((x0, z0, y0)) <= depth((x1, z0, y0)) {
            x0
        } else {
            x1
        };
        let xl = place((x0, z0, yf), (x1, z0, yf));
        let yl = place((xf, z0, y0), (xf, z0, y1));
        main.draw_text(
            &r.x_label,
            &lab.pos(Pos::new(HPos::Center, VPos::Center)),
            xl,
        )?;
        // The response's name beside the vertical axis, on the leftmost vertical edge.
        let left = [(x0, y0), (x0, y1), (x1, y0), (x1, y1)]
            .into_iter()
            .map(|(a, b)| {
                let lo = chart.as_coord_spec().translate(&(a, z0, b));
                let hi = chart.as_coord_spec().translate(&(a, z1, b));
                (lo.0, (lo.1 + hi.1) / 2)
            })
            .min_by_key(|q| q.0)
            .expect("four corners");
        let rot = lab
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Center));
        main.draw_text(&r.z_label, &rot, (left.0 - 52, left.1))?;
        main.draw_text(
            &r.y_label,
            &lab.pos(Pos::new(HPos::Center, VPos::Center)),
            yl,
        )?;

        // Colour bar spanning the height of the picture's middle.
        let (bw, _) = bar.dim_in_pixel();
        let top = (h as f64 * 0.12) as u32;
        let bar_area = bar.clone().shrink(
            (10, top),
            (bw.saturating_sub(10), h.saturating_sub(2 * top)),
        );
        style::colorbar(
            &bar_area,
            (zs_lo, zs_hi),
            &r.z_label,
            p.colormap,
            BarFill::Continuous,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ContourPlot;

    /// The surface plot of f over `y_range` × `x_range`, labels "x", "y", "z".
    fn surface<'a>(f: &'a dyn Fn(f64, f64) -> f64, y_range: (f64, f64)) -> SurfacePlot<'a> {
        SurfacePlot::new(ContourPlot::new("t", "x", "y", "z", (0.0, 1.0), y_range, f).response)
    }

    #[test]
    fn grid_samples_the_rectangle_and_reports_bad_values() {
        let f = |x: f64, y: f64| x + 10.0 * y;
        let p = surface(&f, (0.0, 2.0));
        let (xs, ys, z) = p.sample().unwrap();
        assert_eq!(xs.len(), 31);
        assert_eq!((ys[0], ys[30]), (0.0, 2.0));
        assert_eq!(z[30 * 31 + 30], 21.0);
        let g = |x: f64, _y: f64| 1.0 / x;
        let p = surface(&g, (0.0, 1.0));
        assert!(p.sample().unwrap_err().to_string().contains("f(0"));
        let mut p = surface(&f, (0.0, 1.0));
        p.resolution = 2;
        assert!(p.validate().is_err());
    }
}

//! Side view of the particles: centres projected on the x–z plane (the paper's Fig. 8),
//! each drawn as a disc of its radius, coloured by a scalar (height z by default) on an
//! EDEM-like rainbow with a colour bar, or by category ([`Categories`]: a categorical
//! palette and a legend naming each category), with the tool's projected triangles as
//! polygons (grey, or coloured by part with a legend), and axes in metres.
//!
//! Speed: the discs go straight into an RGB buffer ([`Canvas`]) in painter's order
//! (sorted by the out-of-plane coordinate y, far first, so near particles cover far ones);
//! plotters only draws the frame, ticks, labels and colour bar around it. The buffer is
//! blitted as one bitmap (embedded as a PNG image in SVG output).

use crate::colormap::ColorMap;
use crate::output::{write_figure, Figure};
use crate::raster::Canvas;
use crate::style::{self, BarFill, LABEL_PX, TICK_PX, TITLE_BAND_PX};
use crate::{font, validate, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Where the viewer stands along y, looking at the x–z plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViewFrom {
    /// At y = −∞ looking towards +y: with x to the right and z up this is the right-handed
    /// view; particles of smaller y are nearer and cover those of larger y.
    #[default]
    NegativeY,
    /// At y = +∞ looking towards −y (x still drawn to the right): larger y is nearer.
    PositiveY,
}

/// Whether the tool is drawn over or under the particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ToolLayer {
    /// Tool on top: its outline is always visible.
    #[default]
    Front,
    /// Tool underneath: particles stuck to it are visible over it.
    Behind,
}

/// The part of the x–z plane to show (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldBox {
    /// x range (lo, hi) (m).
    pub x: (f64, f64),
    /// z range (lo, hi) (m).
    pub z: (f64, f64),
}

/// A categorical colouring: one category per item (particle or tool triangle), and a
/// legend entry (name, colour) per category, listed right of the picture.
#[derive(Debug, Clone)]
pub struct Categories<'a> {
    /// Legend heading (e.g. "Tool parts").
    pub title: String,
    /// Category of each item, `< entries.len()`.
    pub index: &'a [usize],
    /// Name and RGB colour of each category, in legend order.
    pub entries: Vec<(String, [u8; 3])>,
}

impl Categories<'_> {
    fn color(&self, item: usize) -> [u8; 3] {
        self.entries[self.index[item]].1
    }

    fn validate(&self, what: &str, n: usize) -> Result<(), PlotError> {
        validate::same_len(&format!("{what}.index"), self.index.len(), "items", n)?;
        if let Some(i) = self.index.iter().position(|&k| k >= self.entries.len()) {
            return Err(PlotError::invalid(
                format!("{what}.index[{i}]"),
                self.index[i],
                format!("a category < {} (the legend's entries)", self.entries.len()),
            ));
        }
        Ok(())
    }
}

/// The data of a particle side view. Per-particle slices all have the same length.
#[derive(Debug, Clone)]
pub struct SideView<'a> {
    /// Title above the picture.
    pub title: String,
    /// Particle centres, x (m).
    pub x: &'a [f64],
    /// Particle centres, y (m): the out-of-plane coordinate, used only for the draw order.
    pub y: &'a [f64],
    /// Particle centres, z (m).
    pub z: &'a [f64],
    /// Particle radii (m), > 0.
    pub radius: &'a [f64],
    /// Scalar to colour by, one per particle (finite); `None`: the height z.
    pub color_values: Option<&'a [f64]>,
    /// Colour bar label with unit.
    pub color_label: String,
    /// Colour scale (lo, hi); `None`: the values' min and max.
    pub color_range: Option<(f64, f64)>,
    /// Colour map (default: EDEM rainbow, purple = low → red = high).
    pub colormap: ColorMap,
    /// Colour particles by category instead of by the scalar (no colour bar; a legend).
    pub particle_categories: Option<Categories<'a>>,
    /// Tool outline as triangles already projected to (x, z) (m).
    pub tool_triangles: &'a [[(f64, f64); 3]],
    /// Tool over or under the particles.
    pub tool_layer: ToolLayer,
    /// Tool fill colour (RGB), when `tool_categories` is `None`.
    pub tool_color: [u8; 3],
    /// Colour each tool triangle by its part (one index per triangle), with a legend.
    pub tool_categories: Option<Categories<'a>>,
    /// The region of the x–z plane shown (m).
    pub world: WorldBox,
    /// Edge of one pixel (m), the same along x and z. The plot area is
    /// ⌈width / pixel_size⌉ × ⌈height / pixel_size⌉ px (50..=8000 each).
    pub pixel_size: f64,
    /// Viewer position, which decides which particles are in front.
    pub view_from: ViewFrom,
    /// Shade discs like lit spheres (darker rims) so neighbours stay distinct.
    pub shade: bool,
    /// Background colour of the plot area (RGB).
    pub background: [u8; 3],
    /// Horizontal and vertical axis labels with units (default `x (m)`, `z (m)`).
    pub axis_labels: (String, String),
}

/// Free margin left of the axis area (px).
const LEFT_MARGIN_PX: u32 = 16;
/// Left axis area (px).
const LEFT_PX: u32 = 100;
/// Bottom axis area (px).
const BOTTOM_PX: u32 = 70;
/// Gap above the plot, under the title (px).
const TOP_GAP_PX: u32 = 6;
/// Strip right of the plot: gap + colour bar with ticks and label (px).
const RIGHT_PX: u32 = 160;
/// Strip right of the plot when there is no colour bar (px).
const RIGHT_BARE_PX: u32 = 24;
/// Height of one legend row (px), and the legend swatch (px).
const LEGEND_ROW_PX: u32 = 26;
const SWATCH_PX: (i32, i32) = (22, 16);

impl<'a> SideView<'a> {
    /// A side view of particles at (x, y, z) with `radius`, coloured by height, showing
    /// `world`, about 1000 px wide, no tool.
    pub fn new(
        x: &'a [f64],
        y: &'a [f64],
        z: &'a [f64],
        radius: &'a [f64],
        world: WorldBox,
    ) -> Self {
        let w = world.x.1 - world.x.0;
        SideView {
            title: "Particles, side view".into(),
            x,
            y,
            z,
            radius,
            color_values: None,
            color_label: "Height z (m)".into(),
            color_range: None,
            colormap: ColorMap::Rainbow,
            particle_categories: None,
            tool_triangles: &[],
            tool_layer: ToolLayer::Front,
            tool_color: [140, 140, 140],
            tool_categories: None,
            world,
            pixel_size: if w.is_finite() && w > 0.0 {
                w / 1000.0
            } else {
                1.0
            },
            view_from: ViewFrom::NegativeY,
            shade: true,
            background: [255, 255, 255],
            axis_labels: ("x (m)".to_string(), "z (m)".to_string()),
        }
    }

    fn validate(&self) -> Result<(), PlotError> {
        validate::range("world.x (m)", self.world.x)?;
        validate::range("world.z (m)", self.world.z)?;
        if !(self.pixel_size.is_finite() && self.pixel_size > 0.0) {
            return Err(PlotError::invalid(
                "pixel_size (m)",
                self.pixel_size,
                "a finite length > 0",
            ));
        }
        let (pw, ph) = self.plot_pixels();
        for (name, v) in [
            ("plot width (px) = world.x span / pixel_size", pw),
            ("plot height (px) = world.z span / pixel_size", ph),
        ] {
            if !(50..=8000).contains(&v) {
                return Err(PlotError::invalid(
                    name,
                    v,
                    "50..=8000: choose pixel_size accordingly",
                ));
            }
        }
        let n = self.x.len();
        validate::same_len("y", self.y.len(), "x", n)?;
        validate::same_len("z", self.z.len(), "x", n)?;
        validate::same_len("radius", self.radius.len(), "x", n)?;
        validate::finite("x", self.x)?;
        validate::finite("y", self.y)?;
        validate::finite("z", self.z)?;
        if let Some(i) = self
            .radius
            .iter()
            .position(|&r| !(r.is_finite() && r > 0.0))
        {
            return Err(PlotError::invalid(
                format!("radius[{i}] (m)"),
                self.radius[i],
                "a finite length > 0",
            ));
        }
        if let Some(c) = self.color_values {
            validate::same_len("color_values", c.len(), "x", n)?;
            validate::finite("color_values", c)?;
        }
        if let Some(r) = self.color_range {
            validate::range("color_range", r)?;
        }
        if let Some(c) = &self.particle_categories {
            c.validate("particle_categories", n)?;
        }
        if let Some(c) = &self.tool_categories {
            c.validate("tool_categories", self.tool_triangles.len())?;
        }
        for (k, t) in self.tool_triangles.iter().enumerate() {
            if t.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
                return Err(PlotError::invalid(
                    format!("tool_triangles[{k}]"),
                    format!("{t:?}"),
                    "finite (x, z) corners (m)",
                ));
            }
        }
        Ok(())
    }

    /// Plot area (px): ⌈span / pixel_size⌉ along x and z.
    pub fn plot_pixels(&self) -> (u32, u32) {
        let f = |r: (f64, f64)| {
            ((r.1 - r.0) / self.pixel_size - 1e-9)
                .ceil()
                .clamp(1.0, 1e6) as u32
        };
        (f(self.world.x), f(self.world.z))
    }

    /// Size (px) of the whole picture: the plot area plus title, axes, colour bar (when
    /// coloured by a scalar) and legend (when anything is coloured by category), at least as
    /// tall as the legend.
    pub fn picture_size(&self) -> (u32, u32) {
        let (pw, ph) = self.plot_pixels();
        let (lw, lh) = self.legend_size();
        (
            LEFT_MARGIN_PX + LEFT_PX + pw + self.bar_px() + lw,
            TITLE_BAND_PX + TOP_GAP_PX + ph.max(lh) + BOTTOM_PX,
        )
    }

    /// Width of the strip right of the plot that holds the colour bar (px).
    fn bar_px(&self) -> u32 {
        if self.particle_categories.is_some() {
            RIGHT_BARE_PX
        } else {
            RIGHT_PX
        }
    }

    /// The legends to list: particle categories, then tool parts.
    fn legends(&self) -> impl Iterator<Item = &Categories<'a>> {
        self.particle_categories
            .iter()
            .chain(self.tool_categories.iter())
    }

    /// Size of the legend column (px): the widest name or heading, and one row per entry
    /// and heading (plus a gap between legends); (0, 0) without categories.
    fn legend_size(&self) -> (u32, u32) {
        crate::font::register_fonts();
        let width = |text: &str, bold: bool| {
            let style = if bold {
                font::bold(TICK_PX)
            } else {
                font::text(TICK_PX)
            };
            // An unmeasurable string (never for the embedded font) counts 10 px a letter.
            style
                .font
                .box_size(text)
                .map_or(10 * text.chars().count() as u32, |s| s.0)
        };
        let (mut w, mut rows, mut n) = (0u32, 0u32, 0u32);
        for c in self.legends() {
            w = w.max(width(&c.title, true));
            for (name, _) in &c.entries {
                w = w.max(SWATCH_PX.0 as u32 + 10 + width(name, false));
            }
            rows += 1 + c.entries.len() as u32;
            n += 1;
        }
        if n == 0 {
            return (0, 0);
        }
        (w + 30, rows * LEGEND_ROW_PX + (n - 1) * LEGEND_ROW_PX / 2)
    }

    /// The pixel coordinates (continuous; pixel (i, j) spans [i, i+1) × [j, j+1), j down)
    /// of the point (x, z) (m) in the plot area: the world box's top-left corner
    /// (world.x.0, world.z.0 + height in px × pixel_size) is (0, 0).
    pub fn to_pixel(&self, x: f64, z: f64) -> (f64, f64) {
        self.pixel_map().map(x, z)
    }

    fn pixel_map(&self) -> PixelMap {
        let (_, ph) = self.plot_pixels();
        PixelMap {
            x0: self.world.x.0,
            z_top: self.world.z.0 + ph as f64 * self.pixel_size,
            inv_s: 1.0 / self.pixel_size,
        }
    }

    /// The colour scale (lo, hi): `color_range`, else the values' extent.
    pub fn color_scale(&self) -> (f64, f64) {
        if let Some(r) = self.color_range {
            return r;
        }
        let v = self.color_values.unwrap_or(self.z);
        let (lo, hi) = style::extent(v);
        if lo >= hi {
            let c = if lo.is_finite() { lo } else { 0.0 };
            let d = 0.5 * c.abs().max(1e-3);
            return (c - d, c + d);
        }
        (lo, hi)
    }

    /// Renders the plot area (particles and tool, no frame) at [`Self::plot_pixels`].
    /// Validates the input first.
    pub fn render(&self) -> Result<Canvas, PlotError> {
        self.validate()?;
        let (pw, ph) = self.plot_pixels();
        Ok(self.render_into(pw as usize, ph as usize))
    }

    fn render_into(&self, pw: usize, ph: usize) -> Canvas {
        let mut canvas = Canvas::new(pw, ph, self.background);
        if self.tool_layer == ToolLayer::Behind {
            self.draw_tool(&mut canvas);
        }
        // Painter's order: farthest first. Sorting (depth, index) pairs keeps the sort's
        // memory access sequential.
        let sign = match self.view_from {
            ViewFrom::NegativeY => -1.0, // larger y is farther: draw descending y
            ViewFrom::PositiveY => 1.0,
        };
        let mut order: Vec<(f64, u32)> = self
            .y
            .iter()
            .enumerate()
            .map(|(i, &y)| (sign * y, i as u32))
            .collect();
        // Ties broken by index, so the picture does not depend on the sort algorithm.
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let values = self.color_values.unwrap_or(self.z);
        let (lo, hi) = self.color_scale();
        let map = self.pixel_map();
        for &(_, i) in &order {
            let i = i as usize;
            let (px, py) = map.map(self.x[i], self.z[i]);
            let color = match &self.particle_categories {
                Some(c) => c.color(i),
                None => self.colormap.rgb_in(values[i], lo, hi),
            };
            canvas.fill_disc(px, py, self.radius[i] * map.inv_s, color, self.shade);
        }
        if self.tool_layer == ToolLayer::Front {
            self.draw_tool(&mut canvas);
        }
        canvas
    }

    fn draw_tool(&self, canvas: &mut Canvas) {
        let map = self.pixel_map();
        for (k, t) in self.tool_triangles.iter().enumerate() {
            let [a, b, c] = t.map(|p| map.map(p.0, p.1));
            let color = self
                .tool_categories
                .as_ref()
                .map_or(self.tool_color, |c| c.color(k));
            canvas.fill_triangle(a, b, c, color);
        }
    }
}

/// Projects 3-D triangles (corners (x, y, z), m) onto the x–z plane for
/// [`SideView::tool_triangles`] (orthographic projection along y: y is dropped).
pub fn project_to_xz(triangles: &[[[f64; 3]; 3]]) -> Vec<[(f64, f64); 3]> {
    triangles.iter().map(|t| t.map(|p| (p[0], p[2]))).collect()
}

/// World (m) → plot-area pixel coordinates (see [`SideView::to_pixel`]).
#[derive(Debug, Clone, Copy)]
struct PixelMap {
    /// World x at the left edge (m).
    x0: f64,
    /// World z at the top edge (m).
    z_top: f64,
    /// Pixels per metre (1/m).
    inv_s: f64,
}

impl PixelMap {
    #[inline]
    fn map(&self, x: f64, z: f64) -> (f64, f64) {
        ((x - self.x0) * self.inv_s, (self.z_top - z) * self.inv_s)
    }
}

/// Writes the side view to `path` (`.png` or `.svg`, atomically). The picture's size
/// follows from `pixel_size` ([`SideView::picture_size`]).
pub fn particle_side_view(path: impl AsRef<Path>, view: &SideView<'_>) -> Result<(), PlotError> {
    view.validate()?;
    let size = view.picture_size();
    validate::size(size)?;
    write_figure(path.as_ref(), size, view)
}

impl Figure for SideView<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        style::title_band(root, &self.title)?;
        let (pw, ph) = self.plot_pixels();
        let top = TITLE_BAND_PX + TOP_GAP_PX;
        let area = root
            .clone()
            .shrink((LEFT_MARGIN_PX, top), (LEFT_PX + pw, ph + BOTTOM_PX));
        let x_show = (self.world.x.0, self.world.x.0 + pw as f64 * self.pixel_size);
        let z_show = (self.world.z.0, self.world.z.0 + ph as f64 * self.pixel_size);
        let (x_span, z_span) = (x_show.1 - x_show.0, z_show.1 - z_show.0);
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(BOTTOM_PX)
            .y_label_area_size(LEFT_PX)
            .build_cartesian_2d(x_show.0..x_show.1, z_show.0..z_show.1)?;
        let (aw, ah) = chart.plotting_area().dim_in_pixel();
        debug_assert_eq!(
            (aw, ah),
            (pw, ph),
            "plot area must match the particle raster"
        );
        let canvas = self.render_into(aw as usize, ah as usize);
        if let Some(img) =
            BitMapElement::with_owned_buffer((x_show.0, z_show.1), (aw, ah), canvas.data)
        {
            chart.draw_series(std::iter::once(img))?;
        }
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.axis_labels.0.as_str())
            .y_desc(self.axis_labels.1.as_str())
            .axis_desc_style(font::text(LABEL_PX))
            .label_style(font::text(TICK_PX))
            .x_labels(10)
            .y_labels(8)
            .x_label_formatter(&|v| style::format_value(style::snap_zero(*v, x_span), 3))
            .y_label_formatter(&|v| style::format_value(style::snap_zero(*v, z_span), 3))
            .draw()?;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x_show.0, z_show.0), (x_show.1, z_show.1)],
            BLACK.stroke_width(1),
        )))?;
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        if self.particle_categories.is_none() {
            let left = xr.end as u32 + 16;
            let bar = root.clone().shrink(
                (left, yr.start as u32),
                (RIGHT_PX - 16, (yr.end - yr.start) as u32),
            );
            style::colorbar(
                &bar,
                self.color_scale(),
                &self.color_label,
                self.colormap,
                BarFill::Continuous,
            )?;
        }
        self.draw_legend(root, xr.end + self.bar_px() as i32 + 8, yr.start)
    }
}

impl SideView<'_> {
    /// The legend column with its top-left corner at (x, y) (px): per legend a bold heading,
    /// then a swatch and the name of each entry.
    fn draw_legend<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        x: i32,
        mut y: i32,
    ) -> Result<(), PlotError> {
        use plotters::style::text_anchor::{HPos, Pos, VPos};
        let row = LEGEND_ROW_PX as i32;
        let left = |s: TextStyle<'static>| s.pos(Pos::new(HPos::Left, VPos::Center));
        for c in self.legends() {
            root.draw_text(&c.title, &left(font::bold(TICK_PX)), (x, y + row / 2))?;
            y += row;
            for (name, rgb) in &c.entries {
                let (sw, sh) = SWATCH_PX;
                let top = y + (row - sh) / 2;
                let corners = [(x, top), (x + sw, top + sh)];
                root.draw(&Rectangle::new(
                    corners,
                    RGBColor(rgb[0], rgb[1], rgb[2]).filled(),
                ))?;
                root.draw(&Rectangle::new(corners, BLACK.stroke_width(1)))?;
                root.draw_text(name, &left(font::text(TICK_PX)), (x + sw + 10, y + row / 2))?;
                y += row;
            }
            y += row / 2;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world() -> WorldBox {
        WorldBox {
            x: (0.0, 0.2),
            z: (0.0, 0.1),
        }
    }

    #[test]
    fn single_particle_lights_exactly_its_disc() {
        let (x, y, z, r) = ([0.0731], [0.0], [0.0412], [0.0083]);
        let mut v = SideView::new(&x, &y, &z, &r, world());
        v.pixel_size = 0.001; // 200 × 100 px
        v.shade = false;
        let c = v.render().unwrap();
        assert_eq!((c.width, c.height), (200, 100));
        let (cx, cy) = v.to_pixel(x[0], z[0]);
        assert!((cx - 73.1).abs() < 1e-9 && (cy - (100.0 - 41.2)).abs() < 1e-9);
        let rp = r[0] / v.pixel_size; // 8.3 px
        let bg = v.background;
        let mut lit = 0;
        for j in 0..c.height {
            for i in 0..c.width {
                let d2 = (i as f64 + 0.5 - cx).powi(2) + (j as f64 + 0.5 - cy).powi(2);
                let on = c.pixel(i, j) != bg;
                assert_eq!(
                    on,
                    d2 <= rp * rp,
                    "pixel ({i}, {j}) at distance {} px of {rp}",
                    d2.sqrt()
                );
                lit += on as usize;
                if on {
                    // Bounding box of the disc in pixel indices.
                    assert!((i as f64) >= cx - rp - 0.5 && (i as f64) <= cx + rp - 0.5);
                    assert!((j as f64) >= cy - rp - 0.5 && (j as f64) <= cy + rp - 0.5);
                }
            }
        }
        let area = std::f64::consts::PI * rp * rp;
        assert!(
            (lit as f64 - area).abs() < 2.0 * std::f64::consts::PI * rp,
            "{lit} px vs π r² = {area}"
        );
    }

    #[test]
    fn nearer_particle_wins_the_overlap() {
        // Two overlapping particles at the same (x, z) but different colour values and y.
        let (x, z, r) = ([0.1, 0.1], [0.05, 0.05], [0.01, 0.01]);
        let y = [0.3, 0.1]; // particle 1 has smaller y
        let vals = [0.0, 1.0]; // particle 0 purple, particle 1 red
        for (from, winner) in [(ViewFrom::NegativeY, 1), (ViewFrom::PositiveY, 0)] {
            // Both input orders, so the result does not come from the order of the slices.
            for flip in [false, true] {
                let (mut yy, mut vv) = (y, vals);
                if flip {
                    yy.reverse();
                    vv.reverse();
                }
                let w = if flip { 1 - winner } else { winner };
                let mut v = SideView::new(&x, &yy, &z, &r, world());
                v.pixel_size = 0.001;
                v.color_values = Some(&vv);
                v.color_range = Some((0.0, 1.0));
                v.view_from = from;
                let c = v.render().unwrap();
                let (cx, cy) = v.to_pixel(0.1, 0.05);
                let centre = c.pixel(cx as usize, cy as usize);
                let expect = v.colormap.rgb(vv[w]);
                // Centre pixel (distance ≤ 0.71 px of 10 px): shading ≥ 0.99 of full colour.
                for k in 0..3 {
                    assert!(
                        (centre[k] as i32 - expect[k] as i32).abs() <= 3,
                        "{from:?} flip {flip}: {centre:?} vs {expect:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn tool_layer_decides_what_covers_what() {
        let (x, y, z, r) = ([0.1], [0.0], [0.05], [0.01]);
        let tri = [[(0.05, 0.02), (0.15, 0.02), (0.1, 0.09)]];
        let mut v = SideView::new(&x, &y, &z, &r, world());
        v.pixel_size = 0.001;
        v.tool_triangles = &tri;
        let (cx, cy) = v.to_pixel(0.1, 0.05);
        let (i, j) = (cx as usize, cy as usize);
        v.tool_layer = ToolLayer::Front;
        assert_eq!(v.render().unwrap().pixel(i, j), v.tool_color);
        v.tool_layer = ToolLayer::Behind;
        assert_ne!(v.render().unwrap().pixel(i, j), v.tool_color);
        // A tool pixel away from the particle is grey either way.
        let (ti, tj) = v.to_pixel(0.1, 0.08);
        assert_eq!(
            v.render().unwrap().pixel(ti as usize, tj as usize),
            v.tool_color
        );
    }

    #[test]
    fn projection_drops_y() {
        let t = [[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]];
        assert_eq!(
            project_to_xz(&t),
            vec![[(1.0, 3.0), (4.0, 6.0), (7.0, 9.0)]]
        );
    }

    #[test]
    fn colour_follows_height_by_default() {
        let (x, y, z, r) = ([0.05, 0.15], [0.0, 0.0], [0.02, 0.08], [0.005, 0.005]);
        let mut v = SideView::new(&x, &y, &z, &r, world());
        v.pixel_size = 0.001;
        let c = v.render().unwrap();
        let at = |k: usize| {
            let (px, py) = v.to_pixel(x[k], z[k]);
            c.pixel(px as usize, py as usize)
        };
        // Lowest particle purple (t = 0), highest red (t = 1).
        let (lo, hi) = (at(0), at(1));
        assert!(
            lo[2] > 200 && lo[1] < 20 && hi[0] > 240 && hi[1] < 20 && hi[2] < 20,
            "{lo:?} {hi:?}"
        );
    }

    #[test]
    fn categories_colour_particles_and_tool_parts_and_are_listed() {
        let (x, y, z, r) = ([0.05, 0.15], [0.0, 0.0], [0.05, 0.05], [0.01, 0.01]);
        let tri = [
            [(0.0, 0.0), (0.04, 0.0), (0.0, 0.04)],
            [(0.2, 0.1), (0.16, 0.1), (0.2, 0.06)],
        ];
        let (pk, tk) = ([1, 0], [2, 0]);
        let a = [10, 200, 30];
        let b = [250, 5, 90];
        let c = [0, 0, 255];
        let mut v = SideView::new(&x, &y, &z, &r, world());
        v.pixel_size = 0.001;
        v.shade = false;
        let plain = v.picture_size();
        v.particle_categories = Some(Categories {
            title: "Kinds".into(),
            index: &pk,
            entries: vec![("first".into(), a), ("second".into(), b)],
        });
        v.tool_triangles = &tri;
        v.tool_categories = Some(Categories {
            title: "Tool parts".into(),
            index: &tk,
            entries: vec![
                ("shaft".into(), a),
                ("blades".into(), b),
                ("shield".into(), c),
            ],
        });
        let canvas = v.render().unwrap();
        let at = |(px, py): (f64, f64)| canvas.pixel(px as usize, py as usize);
        assert_eq!(at(v.to_pixel(0.05, 0.05)), b, "particle 0 is category 1");
        assert_eq!(at(v.to_pixel(0.15, 0.05)), a, "particle 1 is category 0");
        assert_eq!(at(v.to_pixel(0.005, 0.005)), c, "triangle 0 is part 2");
        assert_eq!(at(v.to_pixel(0.195, 0.095)), a, "triangle 1 is part 0");
        // No colour bar, but a legend column: the picture is as tall as the legend's
        // 2 headings + 5 entries (+ half a row between) and wider than the plain one's plot.
        let (w, h) = v.picture_size();
        assert!(h >= TITLE_BAND_PX + TOP_GAP_PX + 7 * LEGEND_ROW_PX + LEGEND_ROW_PX / 2);
        assert!(
            h > plain.1 && w > plain.0 - RIGHT_PX,
            "{w}×{h} vs {plain:?}"
        );
        // The legend's swatches are drawn right of the plot: one 21 × 15 px block of each
        // entry colour (inside its black border) per entry there, a and b twice.
        let dir = std::env::temp_dir().join(format!("tilth-side-legend-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("legend.png");
        particle_side_view(&f, &v).unwrap();
        let img = image::open(&f).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (w, h));
        let right_of_plot = LEFT_MARGIN_PX + LEFT_PX + v.plot_pixels().0 + 1;
        let count = |rgb: [u8; 3]| {
            img.enumerate_pixels()
                .filter(|(i, _, p)| *i >= right_of_plot && p.0 == rgb)
                .count()
        };
        let swatch = ((SWATCH_PX.0 - 1) * (SWATCH_PX.1 - 1)) as usize;
        assert_eq!(count(a), 2 * swatch);
        assert_eq!(count(b), 2 * swatch);
        assert_eq!(count(c), swatch);
        std::fs::remove_dir_all(&dir).unwrap();
        // An index past the legend is named.
        let bad = [0, 5];
        v.particle_categories.as_mut().unwrap().index = &bad;
        let e = v.render().unwrap_err().to_string();
        assert!(e.contains("particle_categories.index[1]"), "{e}");
    }

    #[test]
    fn bad_input_is_named() {
        let (x, y, z, r) = ([0.1, 0.1], [0.0], [0.05, 0.05], [0.01, 0.0]);
        let v = SideView::new(&x, &y, &z, &r, world());
        assert!(v.render().unwrap_err().to_string().contains("`y (length)`"));
        let y = [0.0, 0.0];
        let v = SideView::new(&x, &y, &z, &r, world());
        let e = v.render().unwrap_err().to_string();
        assert!(e.contains("radius[1] (m)") && e.contains("> 0"), "{e}");
        let r = [0.01, 0.01];
        let mut v = SideView::new(&x, &y, &z, &r, world());
        v.pixel_size = 1e-6;
        assert!(v.render().unwrap_err().to_string().contains("plot width"));
    }
}

//! # tilth-plot
//!
//! PNG and SVG charts for tilth, called with plain data (numbers and names; no other tilth
//! crate is a dependency). The format follows the file extension (`.png` or `.svg`); every
//! file is written atomically (temporary file in the same directory, then rename). Text
//! uses the embedded DejaVu Sans font (registered with plotters' `ab_glyph` renderer), so no
//! system font library is needed at run time.
//!
//! | chart | function | paper |
//! |---|---|---|
//! | Pareto of effects | [`pareto_of_effects`] | screening, Table 4 |
//! | predicted vs actual | [`predicted_vs_actual`] | BBD model check |
//! | response surface contours | [`response_surface_contour`] | Fig. 5 |
//! | 3-D response surface | [`response_surface_3d`] | Fig. 5 |
//! | normal / half-normal probability plot | [`probability_plot`] | residuals, effects |
//! | residuals, Cook's distance, leverage vs run | [`diagnostic_chart`] | model check |
//! | Box-Cox plot | [`box_cox_chart`] | model check |
//! | time series | [`time_series`] | Fig. 10 |
//! | bar chart | [`bar_chart`] | Fig. 9 |
//! | particle side view | [`particle_side_view`] | Fig. 8 |
//! | animated GIF of pictures | [`animated_gif_from_pngs`], [`GifAnimation`] | — |
//!
//! All lengths in the particle picture are metres; every other axis carries the unit the
//! caller writes into its label.
//!
//! ```
//! use tilth_plot::{bar_chart, BarChart};
//! let zones: Vec<String> = (1..=9).map(|k| format!("S{k}")).collect();
//! let counts = vec![781.0, 1405.0, 419.0, 296.0, 424.0, 51.0, 30.0, 16.0, 3.0];
//! let chart = BarChart::new("Adhered particles per zone", "Soil zone", "Particles (-)", zones, counts);
//! let path = std::env::temp_dir().join(format!("tilth-plot-doc-{}.png", std::process::id()));
//! bar_chart(&path, &chart)?;
//! # std::fs::remove_file(&path).unwrap();
//! # Ok::<(), tilth_plot::PlotError>(())
//! ```

mod error;
mod font;
mod output;
mod raster;
mod style;
mod validate;

mod animation;
mod bar;
mod box_cox;
pub mod colormap;
mod contour;
mod diagnostic;
pub mod isoline;
mod pareto;
mod parity;
mod probability;
mod side_view;
mod surface;
mod time_series;

pub use animation::{animated_gif_from_pngs, GifAnimation};
pub use bar::{bar_chart, BarChart, BarGroup};
pub use box_cox::{box_cox_chart, BoxCoxChart};
pub use colormap::{category_color, tint, ColorMap, CATEGORY_PALETTE};
pub use contour::{
    nice_levels, nice_step, response_surface_contour, ContourPlot, Levels, Response2d,
};
pub use diagnostic::{diagnostic_chart, DiagnosticChart, LimitLine, FLAG_COLOR};
pub use error::PlotError;
pub use font::{register_fonts, FONT_FAMILY};
pub use output::Format;
pub use pareto::{
    pareto_of_effects, Orientation, ParetoChart, Threshold, NEGATIVE_COLOR, POSITIVE_COLOR,
};
pub use parity::{predicted_vs_actual, PredictedVsActual};
pub use probability::{
    normal_quantile, probability_plot, ProbabilityPlot, ProbabilityPoint, ProbabilityScale,
    ReferenceLine,
};
pub use raster::Canvas;
pub use side_view::{
    particle_side_view, project_to_xz, Categories, SideView, ToolLayer, ViewFrom, WorldBox,
};
pub use style::DEFAULT_SIZE;
pub use surface::{response_surface_3d, SurfacePlot};
pub use time_series::{time_series, Series, TimeSeriesChart, LEGEND_INSIDE_MAX};

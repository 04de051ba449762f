//! Pictures a person can look at, with no external viewer (SPEC §5): the side view of the
//! particles coloured by height with the tool (the paper's Fig. 8), the time series of adhered
//! mass, zone occupancy and tool loads (Fig. 10), and the adhered particles per zone of origin
//! (Fig. 9).

use std::path::{Path, PathBuf};

use tilth_dem::World;
use tilth_plot::{
    animated_gif_from_pngs, bar_chart, category_color, particle_side_view, time_series, BarChart,
    Categories, Series, SideView, TimeSeriesChart, ToolLayer, WorldBox,
};

use crate::output::Table;

/// Side view of the particles (coloured by height) and the tool (its parts in categorical
/// colours, named in a legend) at the world's current time. `view`: the x and z ranges
/// shown (m).
/// `height_scale`: the height (m) coloured purple and red, the same for every picture of a run
/// (particles outside it take the end colours).
pub fn side_view(
    path: &Path,
    world: &World,
    view: ((f64, f64), (f64, f64)),
    height_scale: (f64, f64),
) -> Result<(), tilth_plot::PlotError> {
    side_view_sized(path, world, view, height_scale, None)
}

/// Plot width (px) of a frame of the run's animation.
pub const ANIMATION_PLOT_PX: u32 = 480;
/// Time (s) each frame of the animation is shown; the last is held [`ANIMATION_HOLD_S`].
pub const ANIMATION_FRAME_S: f64 = 0.2;
/// Time (s) the last frame of the animation is shown before it starts again.
pub const ANIMATION_HOLD_S: f64 = 2.0;

/// The file of frame `k` (the save number) of the run's animation in `pictures`.
pub fn animation_frame_path(pictures: &Path, k: u64) -> PathBuf {
    pictures.join("animation").join(format!("side_{k:06}.png"))
}

/// Draws frame `k` of the animation: the side view, [`ANIMATION_PLOT_PX`] wide.
pub fn animation_frame(
    pictures: &Path,
    k: u64,
    world: &World,
    view: ((f64, f64), (f64, f64)),
    height_scale: (f64, f64),
) -> Result<(), tilth_plot::PlotError> {
    let f = animation_frame_path(pictures, k);
    if let Some(d) = f.parent() {
        std::fs::create_dir_all(d).map_err(|source| tilth_plot::PlotError::Io {
            path: d.to_path_buf(),
            source,
        })?;
    }
    side_view_sized(&f, world, view, height_scale, Some(ANIMATION_PLOT_PX))
}

/// Writes `pictures/side_view.gif` from the frames 0..`n` of the animation (those of this run:
/// frames left by an earlier run in the same directory past `n` are not used); returns its
/// path, frame count and size (bytes), or `None` when there is no frame.
pub fn write_animation(
    pictures: &Path,
    n: u64,
) -> Result<Option<(PathBuf, usize, u64)>, tilth_plot::PlotError> {
    let frames: Vec<PathBuf> = (0..n)
        .map(|k| animation_frame_path(pictures, k))
        .filter(|f| f.is_file())
        .collect();
    if frames.is_empty() {
        return Ok(None);
    }
    let gif = pictures.join("side_view.gif");
    let bytes = animated_gif_from_pngs(&gif, &frames, ANIMATION_FRAME_S, ANIMATION_HOLD_S)?;
    Ok(Some((gif, frames.len(), bytes)))
}

/// [`side_view`] with a plot area `plot_width_px` wide (default about 1000 px): the frames of
/// the run's animation are drawn smaller.
pub fn side_view_sized(
    path: &Path,
    world: &World,
    (x_range, z_range): ((f64, f64), (f64, f64)),
    height_scale: (f64, f64),
    plot_width_px: Option<u32>,
) -> Result<(), tilth_plot::PlotError> {
    let p = world.particles();
    let x: Vec<f64> = p.pos.iter().map(|v| v.x).collect();
    let y: Vec<f64> = p.pos.iter().map(|v| v.y).collect();
    let z: Vec<f64> = p.pos.iter().map(|v| v.z).collect();
    let t = world.time();
    let (tris, part_of, parts) = tool_outline(world);
    let mut v = SideView::new(
        &x,
        &y,
        &z,
        &p.radius,
        WorldBox {
            x: x_range,
            z: z_range,
        },
    );
    v.title = format!("Particles coloured by height, t = {t:.3} s");
    v.color_label = "height z (m)".into();
    v.color_range = Some(height_scale);
    v.tool_triangles = &tris;
    v.tool_layer = ToolLayer::Behind;
    if !parts.is_empty() {
        v.tool_categories = Some(Categories {
            title: "Tool parts".into(),
            index: &part_of,
            entries: parts,
        });
    }
    if let Some(w) = plot_width_px {
        v.pixel_size = (x_range.1 - x_range.0) / w as f64;
    }
    particle_side_view(path, &v)
}

/// The tool's triangles at the world's time projected to (x, z), the part of each (parts of
/// the same name on several bodies count as one), and the parts' names and colours.
#[allow(clippy::type_complexity)]
fn tool_outline(world: &World) -> (Vec<[(f64, f64); 3]>, Vec<usize>, Vec<(String, [u8; 3])>) {
    let t = world.time();
    let (mut tris, mut part_of) = (Vec::new(), Vec::new());
    let mut parts: Vec<(String, [u8; 3])> = Vec::new();
    for b in world.bodies() {
        let pose = b.pose_at(t);
        for part in &b.parts {
            let k = match parts.iter().position(|(n, _)| *n == part.name) {
                Some(k) => k,
                None => {
                    parts.push((part.name.clone(), category_color(parts.len())));
                    parts.len() - 1
                }
            };
            let m = &part.mesh;
            for i in 0..m.triangle_count() {
                tris.push(m.triangle_corners(i).map(|v| {
                    let w = pose.transform_point(v);
                    (w.x, w.z)
                }));
                part_of.push(k);
            }
        }
    }
    (tris, part_of, parts)
}

/// Time-series plots from the run's `timeseries.csv` table: adhered mass, zone occupancy, tool
/// force and torque. Returns the files written.
pub fn series_plots(dir: &Path, table: &Table) -> Result<Vec<PathBuf>, tilth_plot::PlotError> {
    let col = |name: &str| table.columns.iter().position(|c| c == name);
    let values = |k: usize| table.rows.iter().map(|r| r[k]).collect::<Vec<f64>>();
    let Some(tk) = col("time_s") else {
        return Ok(Vec::new());
    };
    let time = values(tk);
    if time.len() < 2 {
        return Ok(Vec::new());
    }
    let mut written = Vec::new();
    let mut chart = |file: &str,
                     title: &str,
                     y: &str,
                     names: Vec<(String, String)>|
     -> Result<(), tilth_plot::PlotError> {
        let series: Vec<Series> = names
            .into_iter()
            .filter_map(|(c, label)| col(&c).map(|k| Series::new(label, values(k))))
            .collect();
        if series.is_empty() {
            return Ok(());
        }
        let f = dir.join(file);
        time_series(&f, &TimeSeriesChart::new(title, y, time.clone(), series))?;
        written.push(f);
        Ok(())
    };
    chart(
        "adhered_mass.png",
        "Soil adhered to the tool",
        "Mass (kg)",
        vec![
            ("adhered_mass_kg".into(), "adhered".into()),
            ("contact_mass_kg".into(), "in contact".into()),
            ("shell_mass_kg".into(), "shell".into()),
        ],
    )?;
    let occupancy: Vec<(String, String)> = table
        .columns
        .iter()
        .filter_map(|c| {
            c.strip_prefix("occupancy_")
                .map(|z| (c.clone(), z.to_string()))
        })
        .collect();
    chart(
        "zone_occupancy.png",
        "Particles in each zone",
        "Particles (-)",
        occupancy,
    )?;
    chart(
        "tool_force.png",
        "Force of the soil on the tool",
        "Force (N)",
        ["x", "y", "z"]
            .iter()
            .map(|a| (format!("force_{a}_N"), format!("F{a}")))
            .collect(),
    )?;
    chart(
        "tool_torque.png",
        "Torque of the soil about the rotor axis",
        "Torque (N·m)",
        vec![("torque_axis_Nm".into(), "torque".into())],
    )?;
    chart(
        "tool_power.png",
        "Power the tool delivers to the soil",
        "Power (W)",
        vec![("power_W".into(), "power".into())],
    )?;
    Ok(written)
}

/// Bar chart of adhered particles per zone of origin (the paper's Fig. 9).
pub fn zone_bars(path: &Path, zones: &[(String, u64)]) -> Result<(), tilth_plot::PlotError> {
    let chart = BarChart::new(
        "Adhered particles by zone of origin",
        "Zone of origin",
        "Particles (-)",
        zones.iter().map(|(z, _)| z.clone()).collect(),
        zones.iter().map(|(_, c)| *c as f64).collect(),
    );
    bar_chart(path, &chart)
}

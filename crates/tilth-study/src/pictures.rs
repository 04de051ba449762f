//! Pictures a person can look at, with no external viewer (SPEC §5): the side view of the
//! particles coloured by height with the tool (the paper's Fig. 8), the time series of adhered
//! mass, zone occupancy and tool loads (Fig. 10), and the adhered particles per zone of origin
//! (Fig. 9).

use std::path::Path;

use tilth_dem::World;
use tilth_plot::{
    bar_chart, particle_side_view, time_series, BarChart, Series, SideView, TimeSeriesChart,
    ToolLayer, WorldBox,
};

use crate::output::Table;

/// Side view of the particles (coloured by height) and the tool at the world's current time.
/// `x_range`, `z_range`: the region shown (m).
pub fn side_view(
    path: &Path,
    world: &World,
    x_range: (f64, f64),
    z_range: (f64, f64),
) -> Result<(), tilth_plot::PlotError> {
    let p = world.particles();
    let x: Vec<f64> = p.pos.iter().map(|v| v.x).collect();
    let y: Vec<f64> = p.pos.iter().map(|v| v.y).collect();
    let z: Vec<f64> = p.pos.iter().map(|v| v.z).collect();
    let t = world.time();
    let mut tris = Vec::new();
    for b in world.bodies() {
        let pose = b.pose_at(t);
        for part in &b.parts {
            let m = &part.mesh;
            for k in 0..m.triangle_count() {
                let c = m.triangle_corners(k).map(|v| {
                    let w = pose.transform_point(v);
                    (w.x, w.z)
                });
                tris.push(c);
            }
        }
    }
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
    v.tool_triangles = &tris;
    v.tool_layer = ToolLayer::Behind;
    particle_side_view(path, &v)
}

/// Time-series plots from the run's `timeseries.csv` table: adhered mass, zone occupancy, tool
/// force and torque. Returns the files written.
pub fn series_plots(
    dir: &Path,
    table: &Table,
) -> Result<Vec<std::path::PathBuf>, tilth_plot::PlotError> {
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
        "mass (kg)",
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
        "particles",
        occupancy,
    )?;
    chart(
        "tool_force.png",
        "Force of the soil on the tool",
        "force (N)",
        ["x", "y", "z"]
            .iter()
            .map(|a| (format!("force_{a}_N"), format!("F{a}")))
            .collect(),
    )?;
    chart(
        "tool_torque_power.png",
        "Torque about the rotor axis and power",
        "torque (N m) / power (W)",
        vec![
            ("torque_axis_Nm".into(), "torque (N m)".into()),
            ("power_W".into(), "power (W)".into()),
        ],
    )?;
    Ok(written)
}

/// Bar chart of adhered particles per zone of origin (the paper's Fig. 9).
pub fn zone_bars(path: &Path, zones: &[(String, u64)]) -> Result<(), tilth_plot::PlotError> {
    let chart = BarChart::new(
        "Adhered particles by zone of origin",
        "zone",
        "particles",
        zones.iter().map(|(z, _)| z.clone()).collect(),
        zones.iter().map(|(_, c)| *c as f64).collect(),
    );
    bar_chart(path, &chart)
}

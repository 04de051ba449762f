//! `tilth geometry export`: writes the built-in rotary tiller (SPEC §4) as binary STL, at the
//! pose the SPEC §6 motion gives it at a chosen time, and prints its parts.

use std::path::{Path, PathBuf};

use anyhow::Context;
use tilth_geom::{
    paper_motion, write_stl, Mesh, RotaryTiller, RotaryTillerParams, TillerBody, PART_NAMES,
};

use crate::error::input;

/// Tool geometry: generate and export the rotary tiller.
#[derive(clap::Args)]
pub struct GeometryArgs {
    #[command(subcommand)]
    command: GeometryCommand,
}

#[derive(clap::Subcommand)]
enum GeometryCommand {
    /// Write the rotary tiller as binary STL (tool frame: x travel, z up, y the rotor axis,
    /// rotor centre at the origin at t = 0; metres).
    Export(ExportArgs),
}

#[derive(clap::Args)]
struct ExportArgs {
    /// STL file to write (with --split: the stem of one file per part, `<stem>_<part>.stl`).
    #[arg(long, value_name = "FILE", default_value = "tiller.stl")]
    out: PathBuf,
    /// Time (s) of the SPEC §6 motion at which to pose the tool (rotor turns at 150 rpm
    /// for 0–2.2 s; the whole tool moves down, forward, up).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    time: f64,
    /// Export only this part: shaft, holders, blades, shield or dragging_plate.
    #[arg(long)]
    part: Option<String>,
    /// Write one STL per part instead of one for the whole tool.
    #[arg(long)]
    split: bool,
    /// JSON file overriding fields of the tiller's parameters (SI units: m, rad).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Also draw a picture of the tool to this file (`.png` or `.svg`): parts in distinct
    /// colours with a legend, sidelong blade regions in a lighter tint. The first of --view
    /// goes to this very file; each further view to `<stem>_<view>.<ext>` beside it.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Views to draw with --png, comma-separated: `side` (x–z, seen from −y) and/or `front`
    /// (y–z, seen from +x).
    #[arg(long, value_delimiter = ',', default_value = "side")]
    view: Vec<View>,
    /// Largest triangle edge (m); overrides the parameters' max_edge (default 0.008).
    #[arg(long, allow_hyphen_values = true)]
    max_edge: Option<f64>,
}

/// A view of the tool picture.
#[derive(clap::ValueEnum, Clone, Copy, PartialEq, Eq, Debug)]
enum View {
    /// x right, z up, seen from −y.
    Side,
    /// y right, z up, seen from +x.
    Front,
}

pub fn run(args: GeometryArgs) -> anyhow::Result<()> {
    match args.command {
        GeometryCommand::Export(a) => export(a),
    }
}

fn export(a: ExportArgs) -> anyhow::Result<()> {
    if !(a.time.is_finite() && a.time >= 0.0) {
        return Err(input(format!(
            "--time = {}: allowed a finite time ≥ 0 s",
            a.time
        )));
    }
    if let Some(p) = &a.part {
        if !PART_NAMES.contains(&p.as_str()) {
            return Err(input(format!(
                "--part = {p}: allowed one of {}",
                PART_NAMES.join(", ")
            )));
        }
    }
    let mut params = match &a.params {
        Some(f) => {
            let text =
                std::fs::read_to_string(f).map_err(|e| input(format!("{}: {e}", f.display())))?;
            serde_json::from_str::<RotaryTillerParams>(&text)
                .map_err(|e| input(format!("{}: {e}", f.display())))?
        }
        None => RotaryTillerParams::default(),
    };
    if let Some(h) = a.max_edge {
        params.max_edge = h;
    }
    crate::geometry_guard::check(&params, &a.out)?;
    let tiller = RotaryTiller::build(&params).map_err(|e| input(e.to_string()))?;
    let (rotor, frame) = paper_motion();
    let posed = tiller.posed(&rotor, &frame, a.time);
    let chosen: Vec<(usize, &Mesh)> = posed
        .iter()
        .enumerate()
        .filter(|(i, _)| a.part.as_deref().is_none_or(|p| tiller.parts[*i].name == p))
        .collect();

    let c = rotor
        .pose_at(a.time)
        .transform_point(tilth_geom::DVec3::ZERO);
    println!(
        "rotary tiller at t = {} s (SPEC §6 motion); rotor centre at ({:.4}, {:.4}, {:.4}) m",
        a.time, c.x, c.y, c.z
    );
    println!(
        "{:<16} {:<6} {:>10} {:>12} {:>10}",
        "part", "body", "triangles", "area_m2", "closed"
    );
    for &(i, m) in &chosen {
        let body = if tiller.parts[i].body == TillerBody::Rotor {
            "rotor"
        } else {
            "frame"
        };
        println!(
            "{:<16} {:<6} {:>10} {:>12.6} {:>10}",
            m.name(),
            body,
            m.triangle_count(),
            m.area(),
            m.is_watertight()
        );
    }
    let total: usize = chosen.iter().map(|(_, m)| m.triangle_count()).sum();
    println!("total triangles: {total}");
    println!(
        "tip radius: {:.3} mm (largest blade-vertex distance from the rotor axis; bend radius solved to {:.3} mm)",
        tiller.tip_radius() * 1e3,
        tiller.spiral_end_radius * 1e3
    );
    let bb = chosen
        .iter()
        .map(|(_, m)| m.bounding_box())
        .fold(tilth_geom::Aabb::EMPTY, |a, b| a.union(b));
    println!(
        "bounding box: x [{:.4}, {:.4}] y [{:.4}, {:.4}] z [{:.4}, {:.4}] m",
        bb.min.x, bb.max.x, bb.min.y, bb.max.y, bb.min.z, bb.max.z
    );
    if let Some(png) = &a.png {
        for f in draw(png, &a.view, &chosen)? {
            println!("wrote {}", f.display());
        }
    }
    if a.split {
        for &(_, m) in &chosen {
            let f = part_path(&a.out, m.name());
            write_stl(&f, &[m]).with_context(|| format!("writing {}", f.display()))?;
            println!("wrote {} ({} triangles)", f.display(), m.triangle_count());
        }
    } else {
        let meshes: Vec<&Mesh> = chosen.iter().map(|(_, m)| *m).collect();
        write_stl(&a.out, &meshes).with_context(|| format!("writing {}", a.out.display()))?;
        println!("wrote {} ({total} triangles)", a.out.display());
    }
    Ok(())
}

/// `dir/stem.stl` → `dir/stem_<part>.stl`.
fn part_path(out: &Path, part: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "tiller".into());
    out.with_file_name(format!("{stem}_{part}.stl"))
}

/// The file of the `k`-th view: `png` itself for the first, `<stem>_<view>.<ext>` after.
fn view_path(png: &Path, k: usize, view: View) -> PathBuf {
    if k == 0 {
        return png.to_path_buf();
    }
    let stem = png
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "tiller".into());
    let ext = png
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "png".into());
    let name = match view {
        View::Side => "side",
        View::Front => "front",
    };
    png.with_file_name(format!("{stem}_{name}.{ext}"))
}

/// Pictures of the posed tool: every triangle drawn as a disc at its centroid (radius: its
/// largest corner distance), coloured by part on a categorical palette (sidelong blade
/// regions in a lighter tint of their part) with a legend naming each, and depth-sorted, so
/// the picture shows the solid shape from the side and from the front.
fn draw(png: &Path, views: &[View], chosen: &[(usize, &Mesh)]) -> anyhow::Result<Vec<PathBuf>> {
    use tilth_plot::{category_color, particle_side_view, tint, Categories, SideView, WorldBox};
    let (mut x, mut y, mut z, mut r, mut cat) = (vec![], vec![], vec![], vec![], vec![]);
    let mut entries: Vec<(String, [u8; 3])> = Vec::new();
    for (k, (_, m)) in chosen.iter().enumerate() {
        let color = category_color(k);
        let own = entries.len();
        entries.push((m.name().to_string(), color));
        let sidelong = m.region_index("sidelong");
        let mut tinted = None;
        for t in 0..m.triangle_count() {
            let [a, b, d] = m.triangle_corners(t);
            let g = (a + b + d) / 3.0;
            x.push(g.x);
            y.push(g.y);
            z.push(g.z);
            r.push((a - g).length().max((b - g).length()).max((d - g).length()));
            let c = if sidelong.is_some_and(|s| m.regions()[t] == s) {
                *tinted.get_or_insert_with(|| {
                    entries.push((format!("{} (sidelong)", m.name()), tint(color, 0.55)));
                    entries.len() - 1
                })
            } else {
                own
            };
            cat.push(c);
        }
    }
    if x.is_empty() {
        return Ok(Vec::new());
    }
    let span = |v: &[f64]| {
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let pad = 0.05 * (hi - lo).max(1e-3);
        (lo - pad, hi + pad)
    };
    let mut written = Vec::new();
    let neg_x: Vec<f64> = x.iter().map(|v| -v).collect();
    let mut done = Vec::new();
    for &view in views {
        if done.contains(&view) {
            continue;
        }
        let (h, depth, title, h_label) = match view {
            View::Side => (&x, &y, "Rotary tiller, side view (x–z)", "x (m)"),
            View::Front => (&y, &neg_x, "Rotary tiller, front view (y–z)", "y (m)"),
        };
        let mut v = SideView::new(
            h,
            depth,
            &z,
            &r,
            WorldBox {
                x: span(h),
                z: span(&z),
            },
        );
        v.title = title.to_string();
        v.axis_labels = (h_label.to_string(), "z (m)".to_string());
        v.particle_categories = Some(Categories {
            title: "Parts".into(),
            index: &cat,
            entries: entries.clone(),
        });
        let f = view_path(png, done.len(), view);
        particle_side_view(&f, &v).with_context(|| format!("writing {}", f.display()))?;
        written.push(f);
        done.push(view);
    }
    Ok(written)
}

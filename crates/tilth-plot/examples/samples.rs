//! Writes one sample of every chart (PNG and SVG) into the directory given as the first
//! argument (default `/tmp/plot-samples`), and prints the side-view render time.
//!
//! `cargo run --release -p tilth-plot --example samples -- /tmp/plot-samples`

use std::path::PathBuf;
use tilth_plot::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "/tmp/plot-samples".into()),
    );
    std::fs::create_dir_all(&dir)?;

    // The paper's Plackett-Burman screening (Table 4 effects, kg).
    let terms: Vec<String> = [
        "A: p-p restitution",
        "B: p-p static friction",
        "C: p-p rolling friction",
        "D: p-g restitution",
        "E: p-g static friction",
        "F: p-g rolling friction",
        "G: JKR surface energy",
        "H: p-g energy density",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let effects = vec![-0.48, 0.42, -0.92, 0.18, -0.65, -0.33, 0.65, -0.35];
    let mut p = ParetoChart::new(
        "Pareto chart of effects (Plackett-Burman screening)",
        terms.clone(),
        effects.clone(),
    );
    p.value_label = "|Effect| (kg)".into();
    p.thresholds = vec![
        Threshold {
            label: "Effect limit (p = 0.05)".into(),
            value: 0.62,
        },
        Threshold {
            label: "Bonferroni limit".into(),
            value: 0.98,
        },
    ];
    pareto_of_effects(dir.join("pareto_vertical.png"), &p)?;
    pareto_of_effects(dir.join("pareto_vertical.svg"), &p)?;
    p.orientation = Orientation::Horizontal;
    pareto_of_effects(dir.join("pareto_horizontal.png"), &p)?;
    let short: Vec<String> = "ABCDEFGH".chars().map(String::from).collect();
    let mut q = ParetoChart::new(
        "Pareto chart of t-values",
        short,
        effects.iter().map(|e| e * 4.1).collect(),
    );
    q.thresholds = vec![
        Threshold {
            label: "t-value limit".into(),
            value: 3.18,
        },
        Threshold {
            label: "Bonferroni limit".into(),
            value: 5.84,
        },
    ];
    pareto_of_effects(dir.join("pareto_short.png"), &q)?;

    // Predicted vs actual: PB runs (Table 3) against a made-up model's predictions.
    let actual = vec![
        3.08929, 3.16071, 2.57697, 4.26519, 1.89305, 4.80082, 3.28965, 3.44142, 3.81288, 3.45382,
        2.30370, 3.82330,
    ];
    let predicted: Vec<f64> = actual
        .iter()
        .enumerate()
        .map(|(k, a)| a + 0.12 * (((k * 7) % 5) as f64 - 2.0))
        .collect();
    let mut pva = PredictedVsActual::new("adhered mass", "kg", actual, predicted);
    pva.labels = (1..=12).map(|k| k.to_string()).collect();
    pva.size = (850, 800);
    predicted_vs_actual(dir.join("predicted_vs_actual.png"), &pva)?;
    predicted_vs_actual(dir.join("predicted_vs_actual.svg"), &pva)?;

    // Response surface (a quadratic like the paper's Eq. 6, coded units).
    let f = |x1: f64, x2: f64| {
        3.25 - 0.12 * x1 - 0.35 * x2 + 0.08 * x1 * x2 + 0.05 * x1 * x1 + 0.42 * x2 * x2
    };
    let mut c = ContourPlot::new(
        "Adhered mass, X3 = 75 J/m² (centre)",
        "X1: p-p rolling friction (coded)",
        "X2: p-g static friction (coded)",
        "Adhered mass (kg)",
        (-1.0, 1.0),
        (-1.0, 1.0),
        &f,
    );
    c.design_points = vec![
        (-1.0, -1.0),
        (1.0, -1.0),
        (-1.0, 1.0),
        (1.0, 1.0),
        (0.0, 0.0),
        (-1.0, 0.0),
        (1.0, 0.0),
        (0.0, -1.0),
        (0.0, 1.0),
    ];
    response_surface_contour(dir.join("contour.png"), &c)?;
    response_surface_contour(dir.join("contour.svg"), &c)?;
    c.colormap = ColorMap::Viridis;
    c.levels = Levels::Values(vec![3.0, 3.2, 3.4, 3.6, 3.8, 4.0]);
    response_surface_contour(dir.join("contour_viridis.png"), &c)?;

    // Time series like the paper's Fig. 10.
    let t: Vec<f64> = (0..=70).map(|k| k as f64 * 0.05).collect();
    let ramp = |s: f64, a: f64, b: f64| {
        if s < a {
            0.0
        } else if s > b {
            1.0
        } else {
            (s - a) / (b - a)
        }
    };
    let series = vec![
        Series::new(
            "upper (S1-S3)",
            t.iter()
                .map(|&s| 9720.0 - 4200.0 * ramp(s, 0.1, 1.3))
                .collect(),
        ),
        Series::new(
            "middle (S4-S6)",
            t.iter()
                .map(|&s| 9720.0 - 1900.0 * ramp(s, 0.15, 1.3))
                .collect(),
        ),
        Series::new(
            "lower (S7-S9)",
            t.iter()
                .map(|&s| 9720.0 - 300.0 * ramp(s, 0.2, 1.3))
                .collect(),
        ),
    ];
    let ts = TimeSeriesChart::new(
        "Particles per zone during rotary tillage",
        "Particles in zone (-)",
        t.clone(),
        series,
    );
    time_series(dir.join("time_series.png"), &ts)?;
    time_series(dir.join("time_series.svg"), &ts)?;
    let nine: Vec<Series> = (0..9)
        .map(|k| {
            let drop = [1500.0, 2100.0, 600.0, 500.0, 800.0, 150.0, 40.0, 60.0, 10.0][k];
            Series::new(
                format!("S{}", k + 1),
                t.iter()
                    .map(|&s| 3240.0 - drop * ramp(s, 0.1 + 0.03 * k as f64, 1.3))
                    .collect(),
            )
        })
        .collect();
    let ts9 = TimeSeriesChart::new(
        "Particles per zone S1-S9",
        "Particles in zone (-)",
        t.clone(),
        nine,
    );
    time_series(dir.join("time_series_nine.png"), &ts9)?;
    let mass = TimeSeriesChart::new(
        "Adhered soil mass",
        "Mass (kg)",
        t.clone(),
        vec![Series::new(
            "adhered mass",
            t.iter()
                .map(|&s| 3.3 * ramp(s, 0.1, 1.0) - 0.2 * ramp(s, 1.3, 2.0))
                .collect(),
        )],
    );
    time_series(dir.join("time_series_mass.png"), &mass)?;

    // Bar chart like the paper's Fig. 9.
    let zones: Vec<String> = (1..=9).map(|k| format!("S{k}")).collect();
    let b = BarChart::new(
        "Adhered particles per zone of origin",
        "Soil zone",
        "Adhered particles (-)",
        zones.clone(),
        vec![781.0, 1405.0, 419.0, 296.0, 424.0, 51.0, 30.0, 16.0, 3.0],
    );
    bar_chart(dir.join("bars.png"), &b)?;
    bar_chart(dir.join("bars.svg"), &b)?;
    let mut g = b.clone();
    g.title = "Adhered particles per zone: two runs".into();
    g.groups[0].name = "run 1".into();
    g.groups.push(BarGroup {
        name: "run 2".into(),
        values: vec![700.0, 1300.0, 450.0, 310.0, 380.0, 60.0, 25.0, 20.0, 5.0],
    });
    bar_chart(dir.join("bars_grouped.png"), &g)?;
    let long: Vec<String> = [
        "upper front",
        "upper middle",
        "upper rear",
        "middle front",
        "middle middle",
        "middle rear",
        "lower front",
        "lower middle",
        "lower rear",
    ]
    .iter()
    .zip(&zones)
    .map(|(n, z)| format!("{z}: {n}"))
    .collect();
    let mut lb = b.clone();
    lb.categories = long;
    lb.title = "Long category names are turned".into();
    bar_chart(dir.join("bars_long_names.png"), &lb)?;

    // Side view of a 300,000-particle bed (R = 4 mm, 1.2 m × 0.5 m × 0.2 m bin, like the
    // paper's) with a furrow dug by a "blade", and some particles thrown up.
    let (mut x, mut y, mut z, mut r) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    while x.len() < 300_000 {
        let (px, py, pz) = (1.2 * rnd(), 0.5 * rnd(), 0.2 * rnd());
        // Furrow between x = 0.3 and 0.8 m, 0.15 m deep at y < 0.25 m.
        if px > 0.3 && px < 0.8 && py < 0.25 && pz > 0.05 {
            // thrown soil above the tool
            if rnd() < 0.08 {
                x.push(px);
                y.push(py);
                z.push(0.2 + 0.3 * rnd());
                r.push(0.004);
            }
            continue;
        }
        x.push(px);
        y.push(py);
        z.push(pz);
        r.push(0.004);
    }
    // A "rotary tiller": a disc of triangles around (0.8, 0.3) m plus two blades.
    let mut tri = Vec::new();
    let (cx, cz, rr) = (0.8, 0.3, 0.03);
    for k in 0..24 {
        let a0 = k as f64 / 24.0 * std::f64::consts::TAU;
        let a1 = (k + 1) as f64 / 24.0 * std::f64::consts::TAU;
        tri.push([
            (cx, cz),
            (cx + rr * a0.cos(), cz + rr * a0.sin()),
            (cx + rr * a1.cos(), cz + rr * a1.sin()),
        ]);
    }
    for a in [0.3f64, 3.6] {
        let (dx, dz) = (a.cos(), a.sin());
        let (nx, nz) = (-dz * 0.012, dx * 0.012);
        let (e0, e1) = (
            (cx + 0.02 * dx, cz + 0.02 * dz),
            (cx + 0.24 * dx, cz + 0.24 * dz),
        );
        tri.push([
            (e0.0 - nx, e0.1 - nz),
            (e1.0 - nx, e1.1 - nz),
            (e1.0 + nx, e1.1 + nz),
        ]);
        tri.push([
            (e0.0 - nx, e0.1 - nz),
            (e1.0 + nx, e1.1 + nz),
            (e0.0 + nx, e0.1 + nz),
        ]);
    }
    let mut v = SideView::new(
        &x,
        &y,
        &z,
        &r,
        WorldBox {
            x: (0.0, 1.2),
            z: (0.0, 0.6),
        },
    );
    v.title = "Rotary tillage, t = 0.7 s (300,000 particles)".into();
    v.tool_triangles = &tri;
    let t0 = std::time::Instant::now();
    particle_side_view(dir.join("side_view.png"), &v)?;
    let png_s = t0.elapsed().as_secs_f64();
    // Raster only (sort + discs + tool), best of 5.
    let mut raster_s = f64::INFINITY;
    let mut canvas = v.render()?;
    for _ in 0..5 {
        let t0 = std::time::Instant::now();
        canvas = v.render()?;
        raster_s = raster_s.min(t0.elapsed().as_secs_f64());
    }
    let t0 = std::time::Instant::now();
    particle_side_view(dir.join("side_view.svg"), &v)?;
    let svg_s = t0.elapsed().as_secs_f64();
    println!(
        "side view, {} particles, plot {}x{} px: raster only {:.3} s, whole PNG {:.3} s, whole SVG {:.3} s",
        x.len(),
        canvas.width,
        canvas.height,
        raster_s,
        png_s,
        svg_s
    );
    v.tool_layer = ToolLayer::Behind;
    v.pixel_size = 0.0005;
    v.title = "Same, tool behind, 0.5 mm pixels".into();
    particle_side_view(dir.join("side_view_fine.png"), &v)?;
    println!("wrote samples to {}", dir.display());
    Ok(())
}

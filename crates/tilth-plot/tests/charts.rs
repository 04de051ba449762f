//! Every chart writes a PNG that decodes at the requested size and holds both background
//! and ink, and an SVG that carries the title and axis labels as text.

use std::collections::HashSet;
use std::path::PathBuf;
use tilth_plot::*;

fn out_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tilth-plot-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Decodes the PNG and checks size, background, ink and colour variety.
fn check_png(path: &PathBuf, size: (u32, u32), min_colours: usize) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), size, "{}", path.display());
    let n = (size.0 * size.1) as f64;
    let white = img.pixels().filter(|p| p.0 == [255, 255, 255]).count() as f64;
    let dark = img
        .pixels()
        .filter(|p| p.0.iter().map(|&c| c as u32).sum::<u32>() < 200)
        .count();
    let colours: HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    // Background present, but not everything: ink between 1 % and 97 % of the picture.
    assert!(
        white / n > 0.03,
        "{}: only {:.1} % white",
        path.display(),
        100.0 * white / n
    );
    assert!(
        white / n < 0.99,
        "{}: {:.1} % white: blank?",
        path.display(),
        100.0 * white / n
    );
    // Text and axes are near-black.
    assert!(
        dark > 500,
        "{}: {dark} dark pixels: no text?",
        path.display()
    );
    assert!(
        colours.len() >= min_colours,
        "{}: {} colours",
        path.display(),
        colours.len()
    );
}

fn check_svg(path: &PathBuf, texts: &[&str]) {
    let s = std::fs::read_to_string(path).unwrap();
    assert!(s.starts_with("<svg"), "{}", path.display());
    assert!(s.trim_end().ends_with("</svg>"));
    for t in texts {
        assert!(s.contains(t), "{}: missing text {t:?}", path.display());
    }
    assert!(s.contains(FONT_FAMILY));
    assert_eq!(
        s.matches("<text").count(),
        s.matches("</text>").count(),
        "unbalanced text tags"
    );
}

fn names(prefix: &str, n: usize) -> Vec<String> {
    (1..=n).map(|k| format!("{prefix}{k}")).collect()
}

#[test]
fn pareto_png_and_svg() {
    let d = out_dir("pareto");
    let terms: Vec<String> = "ABCDEFGH".chars().map(String::from).collect();
    let mut c = ParetoChart::new(
        "Pareto of effects",
        terms,
        vec![-1.9, 1.7, -3.8, 0.7, -2.7, -1.4, 2.7, -1.4],
    );
    c.thresholds = vec![
        Threshold {
            label: "t-value limit".into(),
            value: 3.18,
        },
        Threshold {
            label: "Bonferroni limit".into(),
            value: 5.84,
        },
    ];
    for o in [Orientation::Vertical, Orientation::Horizontal] {
        c.orientation = o;
        let p = d.join(format!("p{o:?}.png"));
        pareto_of_effects(&p, &c).unwrap();
        check_png(&p, DEFAULT_SIZE, 20);
        let s = d.join(format!("p{o:?}.svg"));
        pareto_of_effects(&s, &c).unwrap();
        check_svg(
            &s,
            &[
                "Pareto of effects",
                "|t-value|",
                "Term (ranked by magnitude)",
                "Bonferroni limit",
            ],
        );
    }
    // Both sign colours are present in the raster.
    let img = image::open(d.join("pVertical.png")).unwrap().to_rgb8();
    for c in [POSITIVE_COLOR, NEGATIVE_COLOR] {
        assert!(img.pixels().filter(|p| p.0 == c).count() > 1000);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn predicted_vs_actual_png_and_svg() {
    let d = out_dir("pva");
    let actual = vec![
        3.09, 3.16, 2.58, 4.27, 1.89, 4.80, 3.29, 3.44, 3.81, 3.45, 2.30, 3.82,
    ];
    let predicted: Vec<f64> = actual
        .iter()
        .enumerate()
        .map(|(k, a)| a + 0.05 * ((k % 5) as f64 - 2.0))
        .collect();
    let mut c = PredictedVsActual::new("adhered mass", "kg", actual, predicted);
    c.size = (800, 800);
    c.labels = names("", 12);
    let p = d.join("pva.png");
    predicted_vs_actual(&p, &c).unwrap();
    check_png(&p, (800, 800), 20);
    let s = d.join("pva.svg");
    predicted_vs_actual(&s, &c).unwrap();
    check_svg(
        &s,
        &[
            "Predicted vs. actual",
            "Actual adhered mass (kg)",
            "Predicted adhered mass (kg)",
            "y = x",
        ],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn contour_png_and_svg() {
    let d = out_dir("contour");
    // A Box-Behnken-like quadratic with a minimum inside the square.
    let f = |x: f64, y: f64| 3.2 - 0.3 * x + 0.5 * y + 0.4 * x * x + 0.2 * y * y - 0.1 * x * y;
    let mut c = ContourPlot::new(
        "Adhered mass",
        "A: rolling friction (coded)",
        "B: static friction (coded)",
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
    ];
    let p = d.join("c.png");
    response_surface_contour(&p, &c).unwrap();
    check_png(&p, DEFAULT_SIZE, 10);
    let s = d.join("c.svg");
    response_surface_contour(&s, &c).unwrap();
    check_svg(
        &s,
        &[
            "Adhered mass",
            "A: rolling friction (coded)",
            "B: static friction (coded)",
            "Adhered mass (kg)",
            "href=\"data:image/png;base64,",
        ],
    );
    // The fill uses the (default, viridis) colour map: every band between the levels shows
    // its exact colour, the map's colour at the band's middle value.
    assert_eq!(c.colormap, ColorMap::Viridis);
    let img = image::open(&p).unwrap().to_rgb8();
    let colours: HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    let z = c.sample().unwrap().min_max();
    let levels = c.resolve_levels(z);
    assert!(levels.len() >= 5);
    let mut edges = vec![z.0];
    edges.extend(&levels);
    edges.push(z.1);
    let bands: Vec<[u8; 3]> = edges
        .windows(2)
        .map(|e| ColorMap::Viridis.rgb_in(0.5 * (e[0] + e[1]), z.0, z.1))
        .collect();
    let shown = bands.iter().filter(|b| colours.contains(*b)).count();
    assert_eq!(
        shown,
        bands.len(),
        "bands missing: {shown} of {}",
        bands.len()
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn time_series_png_and_svg() {
    let d = out_dir("ts");
    let t: Vec<f64> = (0..=70).map(|k| k as f64 * 0.05).collect();
    let series = vec![
        Series::new(
            "upper S1-S3",
            t.iter().map(|&s| 9000.0 - 2000.0 * (s / 3.5)).collect(),
        ),
        Series::new(
            "middle S4-S6",
            t.iter().map(|&s| 9000.0 - 600.0 * (s / 3.5)).collect(),
        ),
        Series::new(
            "lower S7-S9",
            t.iter().map(|&s| 9000.0 - 50.0 * (s / 3.5)).collect(),
        ),
    ];
    let c = TimeSeriesChart::new("Particles per zone", "Particles in zone (-)", t, series);
    let p = d.join("t.png");
    time_series(&p, &c).unwrap();
    check_png(&p, DEFAULT_SIZE, 10);
    let s = d.join("t.svg");
    time_series(&s, &c).unwrap();
    check_svg(
        &s,
        &[
            "Particles per zone",
            "Time (s)",
            "Particles in zone (-)",
            "upper S1-S3",
            "lower S7-S9",
        ],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bar_chart_png_and_svg() {
    let d = out_dir("bar");
    let mut c = BarChart::new(
        "Adhered particles per zone",
        "Soil zone",
        "Adhered particles (-)",
        names("S", 9),
        vec![700.0, 1400.0, 505.0, 350.0, 400.0, 21.0, 57.0, 45.0, 3.0],
    );
    let p = d.join("b.png");
    bar_chart(&p, &c).unwrap();
    check_png(&p, DEFAULT_SIZE, 10);
    let s = d.join("b.svg");
    bar_chart(&s, &c).unwrap();
    check_svg(
        &s,
        &[
            "Adhered particles per zone",
            "Soil zone",
            "Adhered particles (-)",
            "S9",
            "1400",
        ],
    );
    c.groups.push(BarGroup {
        name: "simulation B".into(),
        values: vec![600.0; 9],
    });
    c.groups[0].name = "simulation A".into();
    let p = d.join("g.png");
    bar_chart(&p, &c).unwrap();
    check_png(&p, DEFAULT_SIZE, 10);
    let s = d.join("g.svg");
    bar_chart(&s, &c).unwrap();
    check_svg(&s, &["simulation A", "simulation B"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn side_view_png_and_svg() {
    let d = out_dir("side");
    // A small bed: 40 × 4 × 12 particles of R = 4 mm on a square lattice in a 0.4 × 0.2 m box.
    let (mut x, mut y, mut z) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..40 {
        for j in 0..4 {
            for k in 0..12 {
                x.push(0.005 + 0.008 * i as f64 + 0.002 * j as f64);
                y.push(0.008 * j as f64);
                z.push(0.004 + 0.008 * k as f64);
            }
        }
    }
    let r = vec![0.004; x.len()];
    let tri = [[(0.20, 0.06), (0.26, 0.06), (0.23, 0.18)]];
    let mut v = SideView::new(
        &x,
        &y,
        &z,
        &r,
        WorldBox {
            x: (0.0, 0.4),
            z: (0.0, 0.2),
        },
    );
    v.pixel_size = 0.0005; // 800 × 400 px plot
    v.tool_triangles = &tri;
    v.title = "Soil bed side view".into();
    let size = v.picture_size();
    assert_eq!(size, (16 + 100 + 800 + 160, 46 + 6 + 400 + 70));
    let p = d.join("s.png");
    particle_side_view(&p, &v).unwrap();
    check_png(&p, size, 50);
    // The tool's grey is in the picture, and the plot area is blitted where expected: the
    // pixel at the tool's centroid (0.23, 0.10) m is tool grey.
    let img = image::open(&p).unwrap().to_rgb8();
    let (px, py) = v.to_pixel(0.23, 0.10);
    let (bx, by) = (116 + px as u32, 52 + py as u32);
    let grey = img.get_pixel(bx, by).0;
    assert!(
        grey.iter().all(|&c| (c as i32 - 140).abs() <= 2),
        "{grey:?} at ({bx}, {by})"
    );
    let s = d.join("s.svg");
    particle_side_view(&s, &v).unwrap();
    check_svg(
        &s,
        &[
            "Soil bed side view",
            "x (m)",
            "z (m)",
            "Height z (m)",
            "href=\"data:image/png;base64,",
        ],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn unsupported_extension_is_rejected_and_nothing_written() {
    let d = out_dir("ext");
    let c = BarChart::new("t", "x", "y", names("S", 2), vec![1.0, 2.0]);
    let e = bar_chart(d.join("b.jpg"), &c).unwrap_err();
    assert!(matches!(e, PlotError::UnsupportedFormat { .. }));
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Bars of colour `c` in a PNG, found as runs of ≥ 30 adjacent columns holding that
/// colour; returns (first column, height in px of the tallest column) per bar, left to right.
fn vertical_bars(img: &image::RgbImage, c: [u8; 3]) -> Vec<(u32, u32)> {
    let (w, h) = img.dimensions();
    let col = |x: u32| (0..h).filter(|&y| img.get_pixel(x, y).0 == c).count() as u32;
    let mut bars = Vec::new();
    let mut x = 0;
    while x < w {
        if col(x) == 0 {
            x += 1;
            continue;
        }
        let start = x;
        let mut tallest = 0;
        while x < w && col(x) > 0 {
            tallest = tallest.max(col(x));
            x += 1;
        }
        if x - start >= 30 {
            bars.push((start, tallest));
        }
    }
    bars
}

#[test]
fn pareto_bar_heights_are_proportional_to_magnitudes() {
    let d = out_dir("pareto-heights");
    let terms: Vec<String> = "ABCDEF".chars().map(String::from).collect();
    let values = vec![2.0, -5.0, 1.0, 4.0, -3.0, 0.5];
    let c = ParetoChart::new("Heights", terms, values.clone());
    let p = d.join("h.png");
    pareto_of_effects(&p, &c).unwrap();
    let img = image::open(&p).unwrap().to_rgb8();
    let mut bars: Vec<(u32, u32, f64)> = Vec::new();
    for (col, sign) in [(POSITIVE_COLOR, 1.0), (NEGATIVE_COLOR, -1.0)] {
        for (x, hgt) in vertical_bars(&img, col) {
            bars.push((x, hgt, sign));
        }
    }
    bars.sort_by_key(|b| b.0);
    assert_eq!(bars.len(), 6, "{bars:?}");
    // Ranked left to right: |−5|, 4, |−3|, 2, 1, 0.5, with the sign's colour.
    let expect = [-5.0, 4.0, -3.0, 2.0, 1.0, 0.5];
    let px_per_unit = bars[0].1 as f64 / 5.0;
    for (k, &(_, hgt, sign)) in bars.iter().enumerate() {
        assert_eq!(sign, f64::signum(expect[k]), "bar {k} colour");
        let want = expect[k].abs() * px_per_unit;
        // One pixel of rounding at each end of the bar.
        assert!(
            (hgt as f64 - want).abs() <= 2.0,
            "bar {k}: {hgt} px, expected {want:.1}"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bar_heights_are_proportional_to_values() {
    let d = out_dir("bar-heights");
    let values = vec![781.0, 1405.0, 419.0, 296.0, 424.0, 51.0];
    let mut c = BarChart::new("Heights", "zone", "n", names("S", 6), values.clone());
    c.value_labels = false;
    let p = d.join("h.png");
    bar_chart(&p, &c).unwrap();
    let img = image::open(&p).unwrap().to_rgb8();
    let blue = [0x1f, 0x77, 0xb4];
    let bars = vertical_bars(&img, blue);
    assert_eq!(bars.len(), 6, "{bars:?}");
    let px_per_unit = bars[1].1 as f64 / 1405.0;
    for (k, &(_, hgt)) in bars.iter().enumerate() {
        let want = values[k] * px_per_unit;
        assert!(
            (hgt as f64 - want).abs() <= 2.0,
            "bar {k}: {hgt} px, expected {want:.1}"
        );
    }
    // Equal spacing of the categories: bar starts form an arithmetic sequence (±1 px).
    let step = (bars[5].0 - bars[0].0) as f64 / 5.0;
    for (k, b) in bars.iter().enumerate() {
        assert!((b.0 as f64 - bars[0].0 as f64 - k as f64 * step).abs() <= 1.0);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Red of the second limit line (the Bonferroni limit) and of flagged points.
const RED: [u8; 3] = [0xd6, 0x27, 0x28];

#[test]
fn pareto_legend_covers_no_limit_line() {
    // A limit near the top of the chart, where an in-chart legend (upper right) used to sit:
    // the dashed line must run across the whole width, right end included.
    let d = out_dir("pareto-legend");
    let terms: Vec<String> = "ABCDEF".chars().map(String::from).collect();
    let mut c = ParetoChart::new("Legend", terms, vec![10.0, -6.0, 3.0, 2.0, -1.0, 0.5]);
    c.thresholds = vec![
        Threshold {
            label: "t limit".into(),
            value: 2.4,
        },
        Threshold {
            label: "Bonferroni limit".into(),
            value: 10.5,
        },
    ];
    let p = d.join("l.png");
    pareto_of_effects(&p, &c).unwrap();
    let img = image::open(&p).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    let red_in =
        |y: u32, x0: u32, x1: u32| (x0..x1).filter(|&x| img.get_pixel(x, y).0 == RED).count();
    let row = (0..h).max_by_key(|&y| red_in(y, 0, w)).unwrap();
    // Dashes of 10 px on, 6 off over ≈ 880 px of chart: ≈ 550 red pixels in the row …
    assert!(red_in(row, 0, w) > 450, "row {row}: {}", red_in(row, 0, w));
    // … and as many per unit of width in the right third as overall (nothing covers it).
    let right = red_in(row, 2 * w / 3, w - 30);
    assert!(right > 150, "right third of the limit line: {right} red px");
    // The legend names both lines, in the strip above the chart (SVG text).
    let s = d.join("l.svg");
    pareto_of_effects(&s, &c).unwrap();
    check_svg(
        &s,
        &[
            "t limit = 2.4",
            "Bonferroni limit = 10.5",
            "Positive effect",
        ],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn probability_plots_png_and_svg() {
    let d = out_dir("prob");
    let r = vec![
        0.3, -1.2, 0.8, 2.9, -0.4, 0.1, -0.9, 1.4, -0.2, 0.6, -1.6, 0.05,
    ];
    let mut n = ProbabilityPlot::normal(
        "Normal plot of residuals",
        "Externally studentized residuals",
        r.clone(),
    );
    n.labels = r
        .iter()
        .enumerate()
        .map(|(k, v)| {
            if *v > 2.5 {
                format!("run {}", k + 1)
            } else {
                String::new()
            }
        })
        .collect();
    let p = d.join("n.png");
    probability_plot(&p, &n).unwrap();
    check_png(&p, DEFAULT_SIZE, 10);
    let s = d.join("n.svg");
    probability_plot(&s, &n).unwrap();
    check_svg(
        &s,
        &[
            "Normal plot of residuals",
            "Normal % probability",
            "run 4",
            "\n50\n",
            "\n99\n",
        ],
    );
    let mut h = ProbabilityPlot::half_normal(
        "Half-normal plot",
        "|Effect|",
        vec![-0.92, 0.42, -0.65, 0.18, 0.64, -0.35, -0.48, -0.33],
    );
    h.labels = "CBEDGHAF".chars().map(String::from).collect();
    h.reference = ReferenceLine::ThroughOrigin { slope: 0.3 };
    h.reference_label = "error line".into();
    let p = d.join("h.png");
    probability_plot(&p, &h).unwrap();
    check_png(&p, DEFAULT_SIZE, 10);
    let s = d.join("h.svg");
    probability_plot(&s, &h).unwrap();
    check_svg(
        &s,
        &[
            "Half-normal % probability",
            "|Effect|",
            "error line",
            "\nC\n",
        ],
    );
    // Too few values or a label per value missing is an error naming the field.
    let bad = ProbabilityPlot::normal("t", "v", vec![1.0]);
    assert!(probability_plot(d.join("x.png"), &bad)
        .unwrap_err()
        .to_string()
        .contains("values"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn diagnostic_chart_flags_runs_beyond_the_limits() {
    let d = out_dir("diag");
    let y = vec![0.4, -0.8, 1.1, 4.2, -0.3, 0.9, -1.4, 0.2];
    let x: Vec<f64> = (1..=8).map(f64::from).collect();
    let mut c = DiagnosticChart::new(
        "Residuals vs run",
        "Run number",
        "Externally studentized residuals",
        x,
        y,
    );
    c.limits = vec![
        LimitLine {
            label: "±3.5".into(),
            value: 3.5,
        },
        LimitLine {
            label: "±3.5".into(),
            value: -3.5,
        },
    ];
    c.labels = (1..=8).map(|k| k.to_string()).collect();
    c.connect = true;
    c.integer_x = true;
    c.zero_line = true;
    let p = d.join("d.png");
    diagnostic_chart(&p, &c).unwrap();
    check_png(&p, DEFAULT_SIZE, 10);
    let img = image::open(&p).unwrap().to_rgb8();
    // The flagged run's dot (radius 6, red fill) adds to the red of the limit lines.
    let red = img.pixels().filter(|q| q.0 == RED).count();
    c.y[3] = 2.0;
    let p2 = d.join("d2.png");
    diagnostic_chart(&p2, &c).unwrap();
    let img2 = image::open(&p2).unwrap().to_rgb8();
    let red2 = img2.pixels().filter(|q| q.0 == RED).count();
    assert!(red > red2 + 60, "flagged dot: {red} vs {red2} red px");
    let s = d.join("d.svg");
    diagnostic_chart(&s, &c).unwrap();
    check_svg(&s, &["Residuals vs run", "Run number", "±3.5"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn box_cox_and_surface_png_and_svg() {
    let d = out_dir("bc3d");
    let lambda: Vec<f64> = (0..=120).map(|k| -3.0 + 0.05 * k as f64).collect();
    let ln_ss: Vec<f64> = lambda
        .iter()
        .map(|l| -1.0 + 0.3 * (l - 0.4) * (l - 0.4))
        .collect();
    let b = BoxCoxChart {
        title: "Box-Cox plot — recommended transform: none".into(),
        lambda,
        ln_residual_ss: ln_ss,
        best: 0.4,
        current: 1.0,
        ci: (Some(-1.1), Some(1.9)),
        ln_ss_limit: -1.0 + 0.3 * 1.5 * 1.5,
        confidence_percent: 95.0,
        size: DEFAULT_SIZE,
    };
    let p = d.join("b.png");
    box_cox_chart(&p, &b).unwrap();
    check_png(&p, DEFAULT_SIZE, 10);
    let s = d.join("b.svg");
    box_cox_chart(&s, &b).unwrap();
    check_svg(
        &s,
        &[
            "Lambda",
            "ln(residual SS)",
            "best λ = 0.40",
            "95 % interval [-1.10, 1.90]",
        ],
    );

    let f = |x: f64, y: f64| 3.2 - 0.3 * x + 0.5 * y + 0.4 * x * x + 0.2 * y * y - 0.1 * x * y;
    let g = |x: f64, y: f64| f(x, (y - 75.0) / 25.0);
    let mut sp = SurfacePlot::new(Response2d {
        title: "Surface".into(),
        x_label: "C (-)".into(),
        y_label: "G (J/m²)".into(),
        z_label: "Q (kg)".into(),
        x_range: (-1.0, 1.0),
        y_range: (50.0, 100.0),
        f: &g,
    });
    sp.points = vec![(-1.0, 75.0, 4.3), (1.0, 75.0, 3.1), (0.0, 75.0, 3.2)];
    sp.key = vec!["C — soil-soil coefficient of rolling friction".into()];
    let p = d.join("s.png");
    response_surface_3d(&p, &sp).unwrap();
    // Shaded faces in many viridis colours.
    check_png(&p, DEFAULT_SIZE, 60);
    let img = image::open(&p).unwrap().to_rgb8();
    // The colour bar's lowest of its 128 steps is viridis at t = 0.5/128.
    let lo = ColorMap::Viridis.rgb(0.5 / 128.0);
    assert!(
        img.pixels().filter(|q| q.0 == lo).count() > 50,
        "the colour bar's low end"
    );
    let s = d.join("s.svg");
    response_surface_3d(&s, &sp).unwrap();
    check_svg(
        &s,
        &[
            "Surface",
            "C (-)",
            "G (J/m²)",
            "Q (kg)",
            "C — soil-soil coefficient of rolling friction",
        ],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// The nine zones of the paper's Fig. 10 fill every corner of the plot: their legend is drawn
/// in rows above the plotting area (every name's text lies above every point of every line),
/// where it hides no line.
#[test]
fn a_time_series_of_many_lines_has_its_legend_above_the_plot() {
    let d = out_dir("ts9");
    let t: Vec<f64> = (0..=40).map(|k| k as f64 * 0.025).collect();
    let series: Vec<Series> = (0..9)
        .map(|z| {
            Series::new(
                format!("S{}", z + 1),
                t.iter()
                    .map(|&s| 1500.0 + 150.0 * z as f64 + 400.0 * (6.0 * s + z as f64).sin())
                    .collect(),
            )
        })
        .collect();
    assert!(series.len() > LEGEND_INSIDE_MAX);
    let c = TimeSeriesChart::new("Particles in each zone", "Particles (-)", t, series);
    let s = d.join("t.svg");
    time_series(&s, &c).unwrap();
    let svg = std::fs::read_to_string(&s).unwrap();
    let attr = |tag: &str, name: &str| -> Option<f64> {
        let i = tag.find(&format!(" {name}=\""))? + name.len() + 3;
        tag[i..].split('"').next()?.parse().ok()
    };
    // (text, y px) of every text element
    let texts: Vec<(String, f64)> = svg
        .split("<text")
        .skip(1)
        .filter_map(|t| {
            let (tag, rest) = t.split_once('>')?;
            Some((
                rest.split("</text>").next()?.trim().to_string(),
                attr(tag, "y")?,
            ))
        })
        .collect();
    // the lowest point (largest y, px) any name is drawn at
    let names_bottom = (1..=9)
        .map(|z| {
            texts
                .iter()
                .find(|(t, _)| *t == format!("S{z}"))
                .unwrap_or_else(|| panic!("S{z} not in the legend"))
                .1
        })
        .fold(f64::NEG_INFINITY, f64::max);
    // the highest point (smallest y) of the lines: polylines of all 41 points
    let lines_top = svg
        .split("<polyline")
        .skip(1)
        .filter_map(|p| {
            let i = p.find("points=\"")? + 8;
            let pts: Vec<f64> = p[i..]
                .split('"')
                .next()?
                .split_whitespace()
                .filter_map(|xy| xy.split(',').nth(1)?.parse().ok())
                .collect();
            (pts.len() == 41).then(|| pts.into_iter().fold(f64::INFINITY, f64::min))
        })
        .collect::<Vec<_>>();
    assert_eq!(lines_top.len(), 9, "nine lines drawn");
    let top = lines_top.into_iter().fold(f64::INFINITY, f64::min);
    assert!(
        names_bottom < top,
        "legend reaches y = {names_bottom} px, the lines start at y = {top} px"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

//! `tilth geometry export --png`: the picture goes to the file given, further views get the
//! documented `_<view>` suffix, and every part is in the legend in its categorical colour.

use std::process::Command;

use tilth_geom::PART_NAMES;
use tilth_plot::{category_color, tint};

#[test]
fn png_goes_to_the_file_given_with_a_legend_colour_per_part() {
    let d = std::env::temp_dir().join(format!("tilth-geometry-png-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let png = d.join("tiller.png");
    let run = |views: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_tilth"))
            .args(["geometry", "export", "--max-edge", "0.02", "--out"])
            .arg(d.join("tiller.stl"))
            .arg("--png")
            .arg(&png)
            .args(["--view", views])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let text = run("side");
    assert!(text.contains(&format!("wrote {}", png.display())), "{text}");
    let mut names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["tiller.png", "tiller.stl"]);
    let side = image::open(&png).unwrap().to_rgb8();
    // Each part's colour fills at least its legend swatch (21 × 15 px inside the border);
    // the sidelong regions of the blades have a lighter tint of the blades' colour.
    let count = |img: &image::RgbImage, rgb: [u8; 3]| img.pixels().filter(|p| p.0 == rgb).count();
    let blades = PART_NAMES.iter().position(|&p| p == "blades").unwrap();
    let mut colours: Vec<[u8; 3]> = (0..PART_NAMES.len()).map(category_color).collect();
    colours.push(tint(category_color(blades), 0.55));
    for (k, &c) in colours.iter().enumerate() {
        assert!(count(&side, c) >= 21 * 15, "entry {k}: colour {c:?}");
    }
    // Two views: the first to the file given, the front view beside it with its suffix.
    run("side,front");
    let front = image::open(d.join("tiller_front.png")).unwrap().to_rgb8();
    assert_eq!(
        image::open(&png).unwrap().to_rgb8().dimensions(),
        side.dimensions()
    );
    for &c in &colours {
        assert!(count(&front, c) >= 21 * 15);
    }
    std::fs::remove_dir_all(d).unwrap();
}

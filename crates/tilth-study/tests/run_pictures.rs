//! The pictures of a run: the animated side view has one frame per save, of the size of the
//! side views it is made from; `[output] animation = false` leaves it out.

use std::path::{Path, PathBuf};

use tilth_study::run::{run, Observer, Progress, RunOptions};
use tilth_study::Scenario;

struct Quiet;
impl Observer for Quiet {
    fn message(&mut self, _: &str) {}
    fn progress(&mut self, _: &Progress) {}
}

/// The shipped `tiny` scenario (98 particles, 0.4 s, a save every 0.05 s) with the lines `output`
/// added to its `[output]` table, run into a fresh directory; returns it and the saves made.
fn tiny_run(name: &str, output: &str) -> (PathBuf, usize) {
    let text = tilth_study::shipped::shipped("tiny").unwrap().replace(
        "[output]\nvtk = false",
        &format!("[output]\nvtk = false\n{output}"),
    );
    let s = Scenario::from_toml_str(&text, "tiny").unwrap();
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    let opts = RunOptions {
        out_dir: d.clone(),
        ..Default::default()
    };
    assert!(run(&s, &opts, &mut Quiet).unwrap().finished);
    let rows = std::fs::read_to_string(d.join("timeseries.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    (d, rows)
}

#[test]
fn the_animation_has_a_frame_per_save_and_can_be_switched_off() {
    let (d, saves) = tiny_run("pictures-animated", "pictures = [0.2]");
    // saves every 0.05 s from 0 and one at the end (0.4 s): 9 or 10, as the step rounds
    assert!((9..=10).contains(&saves), "{saves} saves");
    let pics = d.join("pictures");
    // The frames it is made from: one PNG per save, all of one size.
    let mut size = None;
    for k in 0..saves {
        let f = pics.join("animation").join(format!("side_{k:06}.png"));
        let dims = image::image_dimensions(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert_eq!(*size.get_or_insert(dims), dims, "frame {k}");
    }
    let (w, h) = size.unwrap();
    // The still at 0.2 s is drawn larger (≈ 1000 px of plot) than the frames (480 px).
    let (sw, _) = image::image_dimensions(pics.join("side_t0.200s.png")).unwrap();
    assert!(sw > w + 400, "still {sw} px wide, frames {w} px");
    let gif = std::fs::read(pics.join("side_view.gif")).unwrap();
    let mut dec = gif::DecodeOptions::new().read_info(&gif[..]).unwrap();
    assert_eq!((dec.width() as u32, dec.height() as u32), (w, h));
    let mut delays = Vec::new();
    while let Some(f) = dec.read_next_frame().unwrap() {
        delays.push(f.delay);
    }
    assert_eq!(delays.len(), saves);
    // 0.2 s a frame, the last held 2 s.
    assert!(delays[..saves - 1].iter().all(|&d| d == 20), "{delays:?}");
    assert_eq!(delays[saves - 1], 200);
    assert!(gif.len() < 2_000_000, "{} bytes", gif.len());

    let (d, _) = tiny_run("pictures-still", "animation = false");
    let pics = d.join("pictures");
    assert!(!pics.join("side_view.gif").exists());
    assert!(!pics.join("animation").exists());
    // The time-series plots are still drawn.
    assert!(pics.join("adhered_mass.png").is_file());
}

/// A tool lifted above the usual view (five bin heights) stays in the pictures: `tiny` with its
/// plate raised 0.16 m at the end (to ≈ 0.26 m, over the 0.25 m view) draws a taller side view,
/// and the soil on it is coloured by its height, not clipped to the top colour.
#[test]
fn a_tool_lifted_above_the_usual_view_stays_in_the_pictures() {
    let still = "pictures = [0.4]\nanimation = false";
    let (d, _) = tiny_run("pictures-level", still);
    let (_, level) = image::image_dimensions(d.join("pictures/side_t0.400s.png")).unwrap();
    let text = tilth_study::shipped::shipped("tiny")
        .unwrap()
        .replacen(
            "[[particles]]",
            "[[tools.motion]]\nstart = 0.32\nend = 0.4\nvelocity = [0.0, 0.0, 2.0]\n\n[[particles]]",
            1,
        )
        .replace(
            "[output]\nvtk = false",
            &format!("[output]\nvtk = false\n{still}"),
        );
    let s = Scenario::from_toml_str(&text, "tiny").unwrap();
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pictures-lifted");
    let _ = std::fs::remove_dir_all(&d);
    let opts = RunOptions {
        out_dir: d.clone(),
        ..Default::default()
    };
    assert!(run(&s, &opts, &mut Quiet).unwrap().finished);
    let (_, lifted) = image::image_dimensions(d.join("pictures/side_t0.400s.png")).unwrap();
    // ≈ 32 mm more of world drawn at ≈ 0.3 mm a pixel
    assert!(
        lifted > level + 50,
        "lifted {lifted} px tall, level {level} px"
    );
    // the colours span the view's height: the soil held on the lifted plate, far above the
    // soil's starting top, is drawn in the colour of its height, not in the end colour red that
    // a scale ending at the soil's starting top gives it (tens of particles ≈ 25 px across).
    // Red is left only in the colour bar's top few pixels.
    let img = image::open(d.join("pictures/side_t0.400s.png"))
        .unwrap()
        .to_rgb8();
    let red = img.pixels().filter(|p| p.0 == [255, 0, 0]).count();
    assert!(red < 1500, "{red} px drawn in the end colour red");
}

//! `tilth doe analyze --plots`: the pictures of an analysis exist, decode, and carry ink; the
//! BBD analysis gives one contour and one 3-D surface per factor pair, the PB screening none
//! (a linear model); both get the effect and residual-diagnostic pictures.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn analyze(args: &[&str], dir: &Path) {
    let _ = std::fs::remove_dir_all(dir);
    let out = Command::new(env!("CARGO_BIN_EXE_tilth"))
        .current_dir(root())
        .args(["doe", "analyze"])
        .args(args)
        .arg("--plots")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Decodes a picture of the default size (1000 × 700 px) and returns the share of non-white
/// pixels and the number of distinct colours.
fn ink(path: &Path) -> (f64, usize) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), (1000, 700), "{}", path.display());
    let dark = img
        .pixels()
        .filter(|p| p.0.iter().any(|&c| c < 200))
        .count();
    let colours: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    (
        dark as f64 / (img.width() * img.height()) as f64,
        colours.len(),
    )
}

#[test]
fn analysis_pictures_are_written() {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let bbd = tmp.join("plots-bbd");
    analyze(
        &[
            "examples/paper_bbd.csv",
            "--response",
            "Q",
            "--factors",
            "C,E,G",
            "--model",
            "quadratic",
            "--ranges-file",
            "examples/paper_ranges.csv",
        ],
        &bbd,
    );
    let mut names: Vec<String> = std::fs::read_dir(&bbd)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want: Vec<String> = [
        "box_cox",
        "cooks_distance",
        "dffits",
        "half_normal",
        "leverage",
        "normal_residuals",
        "pareto",
        "predicted_vs_actual",
        "residuals_vs_predicted",
        "residuals_vs_run",
        "contour_C_E",
        "contour_C_G",
        "contour_E_G",
        "surface_C_E",
        "surface_C_G",
        "surface_E_G",
    ]
    .iter()
    .map(|s| format!("{s}.png"))
    .collect();
    want.sort();
    assert_eq!(names, want);
    for n in &names {
        let (share, colours) = ink(&bbd.join(n));
        // filled contours are mostly colour; charts are mostly white with ink
        assert!(share > 0.01 && share < 0.99, "{n}: {share}");
        // Contours and surfaces are filled with the colour map; charts have a few colours.
        let min = if n.starts_with("contour") || n.starts_with("surface") {
            40
        } else {
            4
        };
        assert!(colours >= min, "{n}: {colours} colours");
    }
    let pb = tmp.join("plots-pb");
    analyze(
        &[
            "examples/paper_pb12.csv",
            "--response",
            "Q",
            "--factors",
            "A,B,C,D,E,F,G,H",
        ],
        &pb,
    );
    // A linear model: effects, diagnostics and Box-Cox, no surfaces.
    assert_eq!(std::fs::read_dir(&pb).unwrap().count(), 10);
}

//! `tilth geometry export`: runs the binary, reads the STL back, checks the triangle count
//! and the blade tip radius (245 mm, SPEC §4), also at a later pose of the SPEC §6 motion.

use std::path::PathBuf;
use std::process::Command;

use tilth_geom::{read_stl, DVec3, RotaryTiller, RotaryTillerParams, PART_NAMES};

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tilth-geometry-cli-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn tilth(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn export_whole_tool_and_blades_at_two_times() {
    let d = tmp("export");
    let reference = RotaryTiller::build(&RotaryTillerParams::default()).unwrap();
    let all: usize = reference
        .parts
        .iter()
        .map(|p| p.mesh.triangle_count())
        .sum();

    let f = d.join("tiller.stl");
    let out = tilth(&["geometry", "export", "--out", f.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for p in PART_NAMES {
        assert!(text.contains(p), "{text}");
    }
    assert!(text.contains("tip radius: 245.000 mm"), "{text}");
    let m = read_stl(&f, 1e-7).unwrap();
    assert_eq!(m.triangle_count(), all);

    // blades only, at t = 0.7 s: the rotor centre is at (0.3, 0, −0.155) m; every blade vertex
    // lies within 245 mm of the moved axis and the farthest at 245 mm (f32 storage: ±1e-6 m)
    for (t, centre) in [(0.0, DVec3::ZERO), (0.7, DVec3::new(0.3, 0.0, -0.155))] {
        let f = d.join(format!("blades-{t}.stl"));
        let out = tilth(&[
            "geometry",
            "export",
            "--part",
            "blades",
            "--time",
            &t.to_string(),
            "--out",
            f.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let m = read_stl(&f, 1e-7).unwrap();
        assert_eq!(
            m.triangle_count(),
            reference.part("blades").unwrap().mesh.triangle_count()
        );
        let tip = m
            .vertices()
            .iter()
            .map(|v| ((v.x - centre.x).powi(2) + (v.z - centre.z).powi(2)).sqrt())
            .fold(0.0, f64::max);
        assert!((tip - 0.245).abs() < 1e-6, "t = {t}: tip radius {tip}");
        assert!(
            m.is_watertight(),
            "14 closed blades stay closed through STL"
        );
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn split_writes_one_file_per_part_and_bad_input_exits_2() {
    let d = tmp("split");
    let f = d.join("tool.stl");
    let out = tilth(&[
        "geometry",
        "export",
        "--split",
        "--max-edge",
        "0.02",
        "--out",
        f.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for p in PART_NAMES {
        let m = read_stl(d.join(format!("tool_{p}.stl")), 1e-7).unwrap();
        assert!(m.is_watertight(), "{p}");
        assert!(m.max_edge_length() <= 0.02 + 1e-6, "{p}");
    }
    for args in [
        vec!["geometry", "export", "--part", "wheel"],
        vec!["geometry", "export", "--time", "-1"],
        vec!["geometry", "export", "--max-edge", "-0.01"],
    ] {
        let out = tilth(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("allowed"), "{err}");
    }
    std::fs::remove_dir_all(d).unwrap();
}

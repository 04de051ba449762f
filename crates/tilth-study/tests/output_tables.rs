//! Atomic writes, the time-series CSV (bit-exact round trip, kill and resume), the summary JSON
//! and the slab export.

use std::io::Write;
use std::path::{Path, PathBuf};

use tilth_study::output::{
    flatten_parameters, particle_steps_per_s, read_time_series, standard_columns, write_atomic,
    write_atomic_bytes, write_slab, OutputError, ParticleFrame, Responses, SlabBox, Summary,
    TimeSeries, SLAB_HEADER, TILTH_VERSION,
};

fn fresh_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("output_tables")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

// ---------------------------------------------------------------- atomic

#[test]
fn failing_writer_leaves_no_file_and_no_temp_file() {
    let dir = fresh_dir("atomic_fail");
    let path = dir.join("out.csv");
    let e = write_atomic(&path, |w| {
        w.write_all(&[b'x'; 100_000])?; // more than the buffer: bytes reach the temp file
        Err(std::io::Error::other("disk on fire"))
    })
    .unwrap_err();
    match &e {
        OutputError::Io { path: p, .. } => assert_eq!(p, &path),
        other => panic!("{other}"),
    }
    assert!(
        e.to_string().contains("out.csv") && e.to_string().contains("disk on fire"),
        "{e}"
    );
    assert!(entries(&dir).is_empty(), "left behind: {:?}", entries(&dir));
}

#[test]
fn failing_writer_keeps_the_old_file_and_panics_leave_nothing() {
    let dir = fresh_dir("atomic_keep");
    let path = dir.join("summary.json");
    write_atomic_bytes(&path, b"old complete content\n").unwrap();
    assert!(write_atomic(&path, |w| {
        w.write_all(b"new half")?;
        Err(std::io::Error::other("killed"))
    })
    .is_err());
    assert_eq!(std::fs::read(&path).unwrap(), b"old complete content\n");
    let r = std::panic::catch_unwind(|| {
        let _ = write_atomic(&path, |w| {
            w.write_all(b"new")?;
            panic!("writer panicked");
        });
    });
    assert!(r.is_err());
    assert_eq!(entries(&dir), ["summary.json"], "no temporary file lingers");
    assert_eq!(std::fs::read(&path).unwrap(), b"old complete content\n");
    write_atomic_bytes(&path, b"new").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"new");
    assert_eq!(entries(&dir), ["summary.json"]);
    let missing = dir.join("no/such/dir/f.txt");
    let e = write_atomic_bytes(&missing, b"x").unwrap_err();
    assert!(e.to_string().contains("no/such/dir/f.txt"), "{e}");
}

// ---------------------------------------------------------------- time series

#[test]
fn standard_columns_follow_spec_section_5() {
    let c = standard_columns(&["blades", "shield"], &["sidelong"], &["S1", "S2"]);
    let want = [
        "time_s",
        "adhered_mass_kg",
        "contact_mass_kg",
        "shell_mass_kg",
        "adhered_blades",
        "adhered_shield",
        "adhered_sidelong",
        "adhered_S1",
        "adhered_S2",
        "occupancy_S1",
        "occupancy_S2",
        "force_x_N",
        "force_y_N",
        "force_z_N",
        "torque_axis_Nm",
        "power_W",
        "kinetic_energy_J",
        "contacts",
        "max_overlap_ratio",
        "asleep_particles",
        "loose_soil_rms_speed_m_s",
        "wall_bridged_mass_kg",
        "weighed_mass_kg",
    ];
    assert_eq!(c, want);
}

fn cols(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// Row k of a synthetic series: time k × 0.05 s (accumulated as a run would), awkward values.
fn row(k: usize) -> Vec<f64> {
    let t = (0..k).fold(0.0, |t, _| t + 0.05);
    vec![
        t,
        0.1 + 0.2 * k as f64,
        1.0 / (k as f64 + 3.0),
        1e-310 * k as f64,
        -0.0,
        2605.0 + k as f64,
    ]
}

#[test]
fn time_series_round_trips_every_bit() {
    let dir = fresh_dir("ts_round_trip");
    let path = dir.join("series.csv");
    let columns = cols(&["time_s", "a_kg", "b_N", "c_J", "d", "count"]);
    let mut ts = TimeSeries::create(&path, &columns).unwrap();
    let mut rows: Vec<Vec<f64>> = (0..6).map(row).collect();
    rows.push(vec![
        10.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN_POSITIVE,
    ]);
    for r in &rows {
        ts.append(r).unwrap();
    }
    assert_eq!(ts.rows(), 7);
    let back = read_time_series(&path).unwrap();
    assert_eq!(back.columns, columns);
    assert_eq!(back.rows.len(), rows.len());
    for (a, b) in back.rows.iter().zip(&rows) {
        for (x, y) in a.iter().zip(b) {
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{x} vs {y}"
            );
        }
    }
    // Counts print as integers.
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.lines().nth(1).unwrap().ends_with(",2605"), "{text}");
    assert_eq!(entries(&dir), ["series.csv"]);
}

#[test]
fn time_series_refuses_bad_columns_and_rows() {
    let dir = fresh_dir("ts_bad");
    let path = dir.join("s.csv");
    let e = TimeSeries::create(&path, &cols(&["t", "x"])).unwrap_err();
    assert!(
        e.to_string().contains("columns[0]") && e.to_string().contains("time_s"),
        "{e}"
    );
    let e = TimeSeries::create(&path, &cols(&["time_s", "x", "x"])).unwrap_err();
    assert!(e.to_string().contains("columns[2]"), "{e}");
    let e = TimeSeries::create(&path, &cols(&["time_s", "a,b"])).unwrap_err();
    assert!(e.to_string().contains("\"a,b\""), "{e}");
    assert!(entries(&dir).is_empty());

    let mut ts = TimeSeries::create(&path, &cols(&["time_s", "x"])).unwrap();
    let e = ts.append(&[0.0, 1.0, 2.0]).unwrap_err();
    assert!(
        matches!(
            e,
            OutputError::Length {
                expected: 2,
                found: 3,
                ..
            }
        ),
        "{e}"
    );
    ts.append(&[0.5, 1.0]).unwrap();
    let e = ts.append(&[0.5, 2.0]).unwrap_err();
    assert!(
        e.to_string().contains("time_s") && e.to_string().contains("0.5"),
        "{e}"
    );
    assert!(ts.append(&[f64::NAN, 2.0]).is_err());
    assert_eq!(read_time_series(&path).unwrap().rows, vec![vec![0.5, 1.0]]);
}

#[test]
fn killed_and_resumed_series_is_byte_identical_to_an_uninterrupted_one() {
    let dir = fresh_dir("ts_resume");
    let columns = cols(&["time_s", "a_kg", "b_N", "c_J", "d", "count"]);

    let full = dir.join("full.csv");
    let mut ts = TimeSeries::create(&full, &columns).unwrap();
    for k in 0..8 {
        ts.append(&row(k)).unwrap();
    }
    drop(ts);

    // Run B: 6 rows, then killed in the middle of row 6 (an unterminated line).
    let cut = dir.join("cut.csv");
    let mut ts = TimeSeries::create(&cut, &columns).unwrap();
    for k in 0..6 {
        ts.append(&row(k)).unwrap();
    }
    drop(ts);
    std::fs::OpenOptions::new()
        .append(true)
        .open(&cut)
        .unwrap()
        .write_all(b"0.30000000000000004,1.3,0.1")
        .unwrap();
    // A reader sees the 6 complete rows.
    assert_eq!(read_time_series(&cut).unwrap().rows.len(), 6);

    // Resume from the checkpoint at t = 0.15 s (row 3): rows 4, 5 and the torn line go.
    let t_checkpoint = row(3)[0];
    let mut ts = TimeSeries::resume(&cut, &columns, t_checkpoint).unwrap();
    assert_eq!(ts.rows(), 4);
    assert_eq!(
        read_time_series(&cut).unwrap().rows,
        (0..4).map(row).collect::<Vec<_>>()
    );
    assert!(
        ts.append(&row(3)).is_err(),
        "row at the checkpoint time is already there"
    );
    for k in 4..8 {
        ts.append(&row(k)).unwrap();
    }
    assert_eq!(std::fs::read(&cut).unwrap(), std::fs::read(&full).unwrap());

    // Resuming with other columns names the mismatch.
    let e = TimeSeries::resume(&cut, &cols(&["time_s", "a_kg"]), 0.1).unwrap_err();
    assert!(
        e.to_string().contains("header") && e.to_string().contains("a_kg,b_N"),
        "{e}"
    );
    // A corrupt complete line is reported with its line number.
    std::fs::write(&cut, "time_s,x\n0,1\n0.05,oops\n").unwrap();
    let e = read_time_series(&cut).unwrap_err();
    assert!(matches!(e, OutputError::Parse { line: 3, .. }), "{e}");
}

// ---------------------------------------------------------------- summary

fn summary() -> Summary {
    let mut s = Summary::new();
    s.seed = 42;
    s.dt_s = 2.9e-5;
    s.dt_fraction_of_rayleigh = 0.05;
    s.rayleigh_dt_s = 5.8e-4;
    s.steps = 120_690;
    s.simulated_time_s = 3.5;
    s.particles = 280_000;
    s.wall_time_s = 3600.0;
    s.particle_steps_per_s = particle_steps_per_s(s.particles, s.steps, s.wall_time_s);
    s.finished = true;
    s.responses = Responses {
        adhered_mass_kg: 3.29164,
        contact_mass_kg: 1.25,
        shell_mass_kg: 3.5,
        weighed_mass_kg: 3.3,
        wall_bridged_mass_kg: 0.25,
        adhered_count: 3425,
        adhered_by_part: [("blades".to_string(), 3000), ("holders".to_string(), 425)].into(),
        adhered_by_region: [
            ("sidelong".to_string(), 2000),
            ("lengthwise".to_string(), 1000),
        ]
        .into(),
        region_area_m2: [
            ("sidelong".to_string(), 0.02),
            ("lengthwise".to_string(), 0.04),
        ]
        .into(),
        adhered_per_m2_by_region: [
            ("sidelong".to_string(), 1.0e5),
            ("lengthwise".to_string(), 2.5e4),
        ]
        .into(),
        adhered_by_zone: [
            ("upper".to_string(), 2605),
            ("middle".to_string(), 771),
            ("lower".to_string(), 49),
        ]
        .into(),
    };
    s.parameters = [(
        "interactions.soil-soil.rolling_friction".to_string(),
        serde_json::json!(0.09),
    )]
    .into();
    s
}

#[test]
fn summary_json_has_stable_keys_and_round_trips() {
    let dir = fresh_dir("summary");
    let path = dir.join("summary.json");
    let s = summary();
    assert_eq!(s.tilth_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(TILTH_VERSION, env!("CARGO_PKG_VERSION"));
    // 280,000 particles × 120,690 steps / 3600 s.
    assert_eq!(s.particle_steps_per_s, 280_000.0 * 120_690.0 / 3600.0);
    assert_eq!(particle_steps_per_s(10, 10, 0.0), 0.0);
    s.write(&path).unwrap();
    assert_eq!(Summary::read(&path).unwrap(), s);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.contains("\n  \"seed\": 42,\n"),
        "pretty-printed: {text}"
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "dt_fraction_of_rayleigh",
            "dt_s",
            "finished",
            "parameters",
            "particle_steps_per_s",
            "particles",
            "profile",
            "provenance",
            "rayleigh_dt_s",
            "response",
            "responses",
            "seed",
            "simulated_time_s",
            "steps",
            "stopped_by",
            "tilth_version",
            "wall_time_s",
        ]
    );
    assert_eq!(v["responses"]["adhered_mass_kg"], 3.29164);
    assert_eq!(v["responses"]["adhered_by_zone"]["upper"], 2605);
    assert_eq!(v["stopped_by"], serde_json::Value::Null);

    let mut bad = s.clone();
    bad.responses.shell_mass_kg = f64::NAN;
    let e = bad.write(&dir.join("bad.json")).unwrap_err();
    assert!(e.to_string().contains("responses.shell_mass_kg"), "{e}");
    let mut bad = s.clone();
    bad.responses
        .adhered_per_m2_by_region
        .insert("sidelong".into(), f64::INFINITY);
    let e = bad.write(&dir.join("bad.json")).unwrap_err();
    assert!(
        e.to_string()
            .contains("responses.adhered_per_m2_by_region.sidelong"),
        "{e}"
    );
    assert_eq!(entries(&dir), ["summary.json"]);
    std::fs::write(dir.join("typo.json"), text.replace("\"seed\"", "\"sead\"")).unwrap();
    assert!(Summary::read(&dir.join("typo.json"))
        .unwrap_err()
        .to_string()
        .contains("sead"));
}

#[test]
fn flattened_parameters_use_the_patch_path_syntax() {
    let text = "seed = 3\n[interactions.soil-soil]\nrolling_friction = 0.21\nkind = \"jkr\"\n\
                [[tools]]\nposition = [0.3, 0.25, 0.45]\nempty = []\n";
    let doc: toml::Value = toml::from_str(text).unwrap();
    let flat = flatten_parameters(&doc).unwrap();
    let keys: Vec<&str> = flat.keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        [
            "interactions.soil-soil.kind",
            "interactions.soil-soil.rolling_friction",
            "seed",
            "tools[0].empty",
            "tools[0].position[0]",
            "tools[0].position[1]",
            "tools[0].position[2]",
        ]
    );
    assert_eq!(flat["tools[0].position[2]"], 0.45);
    assert_eq!(flat["interactions.soil-soil.kind"], "jkr");
    // Every numeric path addresses the same number through patch::set_number.
    for (path, value) in flat.iter().filter(|(_, v)| v.is_number()) {
        let mut d = doc.clone();
        let x = value.as_f64().unwrap() + 1.0;
        tilth_study::patch::set_number(&mut d, path, x).unwrap();
        assert_eq!(flatten_parameters(&d).unwrap()[path], x, "{path}");
    }
    // The shipped paper scenario: the calibrated soil-soil rolling friction C = 0.09.
    let sc = tilth_study::Scenario::from_toml_str(
        tilth_study::shipped::shipped("paper").unwrap(),
        "paper",
    )
    .unwrap();
    let flat = flatten_parameters(&sc).unwrap();
    assert_eq!(flat["interactions.soil-soil.rolling_friction"], 0.09);
    assert_eq!(flat["seed"], 1);
}

// ---------------------------------------------------------------- slab

#[test]
fn slab_exports_exactly_the_centres_inside_the_half_open_box() {
    let dir = fresh_dir("slab");
    // A 10 × 10 × 10 lattice of spacing 0.01 m (coordinates i / 100, exact decimal strings).
    let (mut ids, mut pos, mut vel) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..1000u64 {
        ids.push(i);
        let c = [
            (i % 10) as f64 / 100.0,
            ((i / 10) % 10) as f64 / 100.0,
            (i / 100) as f64 / 100.0,
        ];
        pos.push(c);
        vel.push([c[0] * 3.0, -c[1], 0.1 + 0.2]);
    }
    let radii = vec![0.004; 1000];
    let zone: Vec<u16> = (0..1000).map(|i| (i % 9) as u16).collect();
    let adhered: Vec<bool> = (0..1000).map(|i| i % 4 == 0).collect();
    let frame = ParticleFrame {
        ids: &ids,
        positions: &pos,
        velocities: &vel,
        radii: &radii,
        zone: &zone,
        adhered: &adhered,
        ..Default::default()
    };
    // x ∈ [0.02, 0.05): lattice 2, 3, 4; y ∈ [0, 0.1): all 10; z ∈ [0.03, 0.035): lattice 3.
    let slab = SlabBox {
        min: [0.02, 0.0, 0.03],
        max: [0.05, 0.1, 0.035],
    };
    let path = dir.join("slab.csv");
    assert_eq!(write_slab(&path, &slab, &frame).unwrap(), 30);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(SLAB_HEADER));
    assert_eq!(SLAB_HEADER, "id,x_m,y_m,z_m,radius_m,vx,vy,vz,zone,adhered");
    let mut got = Vec::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 10);
        let id: usize = f[0].parse().unwrap();
        got.push(id as u64);
        for k in 0..3 {
            assert_eq!(
                f[1 + k].parse::<f64>().unwrap().to_bits(),
                pos[id][k].to_bits()
            );
            assert_eq!(
                f[5 + k].parse::<f64>().unwrap().to_bits(),
                vel[id][k].to_bits()
            );
        }
        assert_eq!(f[4], "0.004");
        assert_eq!(f[8].parse::<u16>().unwrap(), zone[id]);
        assert_eq!(f[9], if adhered[id] { "1" } else { "0" });
    }
    let want: Vec<u64> = (0..10)
        .flat_map(|j| (2..5).map(move |i| 300 + 10 * j + i))
        .collect();
    assert_eq!(got, want);

    let e = write_slab(
        &path,
        &SlabBox {
            min: [0.0, 0.2, 0.0],
            max: [1.0, 0.1, 1.0],
        },
        &frame,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("y range") && e.to_string().contains("[0.2, 0.1]"),
        "{e}"
    );
}

//! Scenario files: the shipped ones load, and every kind of bad input is refused with a message
//! that names the field, the value and the allowed range (SPEC §8).

use tilth_study::shipped::{shipped, SHIPPED};
use tilth_study::{Scenario, ScenarioError};

fn invalid_fields(text: &str) -> Vec<(String, String)> {
    match Scenario::from_toml_str(text, "test") {
        Err(ScenarioError::Invalid { errors, .. }) => {
            errors.into_iter().map(|e| (e.field, e.allowed)).collect()
        }
        Err(e) => panic!("expected range errors, got {e}"),
        Ok(_) => panic!("expected range errors, got a valid scenario"),
    }
}

/// The drop scenario with one line replaced.
fn drop_with(old: &str, new: &str) -> String {
    let text = shipped("drop").unwrap();
    assert!(text.contains(old), "template lacks {old:?}");
    text.replacen(old, new, 1)
}

#[test]
fn every_shipped_scenario_is_valid() {
    for (name, text) in SHIPPED {
        let s = Scenario::from_toml_str(text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(&s.name, name);
    }
}

#[test]
fn paper_scenario_is_spec_section_6() {
    let s = Scenario::from_toml_str(shipped("paper").unwrap(), "paper").unwrap();
    assert_eq!(s.bin.size, [1.2, 0.5, 0.2]);
    let bed = s.bed.as_ref().unwrap();
    assert_eq!(
        (bed.height, bed.bulk_density, bed.radius.min_radius()),
        (0.2, 1150.0, 0.004)
    );
    assert_eq!(s.time.step_fraction, 0.05);
    assert_eq!((s.time.duration, s.time.save_interval), (3.5, 0.05));
    let tool = &s.tools[0];
    // rotor centre 250 mm above the soil surface at x = 300 mm, mid-width
    assert_eq!(tool.position, [0.3, 0.25, 0.2 + 0.25]);
    // net vertical travel during tillage: down 0.775 m/s × 0.2 s = 155 mm, so a 245 mm blade tip
    // starting 5 mm above the surface reaches the paper's 150 mm depth
    let down: f64 = tool
        .motion
        .iter()
        .filter(|m| m.end <= 0.2 + 1e-12)
        .map(|m| -m.velocity[2] * (m.end - m.start))
        .sum();
    assert!((down - 0.155).abs() < 1e-12, "{down}");
    let forward: f64 = tool
        .motion
        .iter()
        .map(|m| m.velocity[0] * (m.end - m.start))
        .sum();
    assert!((forward - 0.6).abs() < 1e-12, "{forward}");
    let spin = tool
        .motion
        .iter()
        .find(|m| m.angular_velocity != 0.0)
        .unwrap();
    // 150 rpm
    assert!((spin.angular_velocity - 150.0 * 2.0 * std::f64::consts::PI / 60.0).abs() < 1e-3);
    assert_eq!((spin.start, spin.end), (0.0, 2.2));
    // the paper's calibrated optimum
    let ss = &s.interactions["soil-soil"];
    assert_eq!(
        (ss.rolling_friction, ss.surface_energy),
        (0.09, Some(61.55))
    );
    assert_eq!(s.interactions["soil-steel"].static_friction, 0.81);
}

#[test]
fn unknown_keys_and_wrong_types_are_parse_errors_naming_the_key() {
    let text = drop_with("seed = 1", "seed = 1\nsede = 2");
    match Scenario::from_toml_str(&text, "f.toml") {
        Err(ScenarioError::Parse { message, origin }) => {
            assert_eq!(origin, "f.toml");
            assert!(message.contains("sede"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let text = drop_with("radius = 0.004", "radius = \"big\"");
    assert!(matches!(
        Scenario::from_toml_str(&text, "f"),
        Err(ScenarioError::Parse { .. })
    ));
    let text = drop_with(
        "restitution = 0.45",
        "restitution = 0.45\nrestitutoin = 0.4",
    );
    match Scenario::from_toml_str(&text, "f") {
        Err(ScenarioError::Parse { message, .. }) => assert!(message.contains("restitutoin")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn out_of_range_values_name_field_and_range() {
    let cases = [
        (
            "restitution = 0.45",
            "restitution = 0.0",
            "interactions.soil-soil.restitution",
            "(0, 1]",
        ),
        (
            "restitution = 0.45",
            "restitution = 1.5",
            "interactions.soil-soil.restitution",
            "(0, 1]",
        ),
        (
            "static_friction = 0.505",
            "static_friction = -0.1",
            "interactions.soil-soil.static_friction",
            ">= 0",
        ),
        (
            "radius = 0.004",
            "radius = -0.004",
            "particles[0].radius",
            "> 0",
        ),
        (
            "density = 1850.0",
            "density = 0.0",
            "materials.soil.density",
            "> 0",
        ),
        (
            "shear_modulus = 1.0e6",
            "shear_modulus = -1.0",
            "materials.soil.shear_modulus",
            "> 0",
        ),
        (
            "poisson = 0.38",
            "poisson = 0.5",
            "materials.soil.poisson",
            "(-1, 0.5)",
        ),
        (
            "step_fraction = 0.02",
            "step_fraction = 1.2",
            "time.step_fraction",
            "(0, 1]",
        ),
        (
            "step_fraction = 0.02",
            "step_fraction = 0.0",
            "time.step_fraction",
            "(0, 1]",
        ),
        (
            "position = [0.025, 0.025, 0.03]",
            "position = [0.025, 0.9, 0.03]",
            "particles[0].position",
            "inside the domain",
        ),
        (
            "material = \"soil\"",
            "material = \"clay\"",
            "particles[0].material",
            "one of the materials",
        ),
    ];
    for (old, new, field, allowed) in cases {
        let errs = invalid_fields(&drop_with(old, new));
        assert!(
            errs.iter().any(|(f, a)| f == field && a.contains(allowed)),
            "{new}: expected {field} / {allowed}, got {errs:?}"
        );
    }
}

#[test]
fn missing_interaction_and_overlapping_zones_are_refused() {
    let text = drop_with(
        "[interactions.steel-steel]\nrestitution = 0.5\nstatic_friction = 0.3\nrolling_friction = 0.01\n",
        "",
    );
    let errs = invalid_fields(&text);
    assert!(errs.iter().any(|(f, _)| f == "interactions"), "{errs:?}");

    let text = drop_with(
        "layout = \"none\"",
        "layout = \"none\"\n[[zones.box]]\nname = \"a\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.02, 0.05, 0.05]\n[[zones.box]]\nname = \"b\"\nmin = [0.01, 0.0, 0.0]\nmax = [0.05, 0.05, 0.05]",
    );
    let errs = invalid_fields(&text);
    assert!(
        errs.iter()
            .any(|(f, a)| f == "zones.box[1]" && a.contains("not overlapping")),
        "{errs:?}"
    );
}

#[test]
fn all_problems_are_reported_at_once() {
    let text = drop_with("restitution = 0.45", "restitution = 2.0")
        .replace("step_fraction = 0.02", "step_fraction = 3.0");
    let errs = invalid_fields(&text);
    assert!(errs.len() >= 2, "{errs:?}");
    let msg = Scenario::from_toml_str(&text, "x.toml")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("time.step_fraction = 3") && msg.contains("restitution = 2"),
        "{msg}"
    );
}

#[test]
fn unknown_tool_keys_are_refused() {
    let text = shipped("paper").unwrap().replace(
        "kind = \"rotary_tiller\"",
        "kind = \"rotary_tiller\"\nspeed = 3",
    );
    match Scenario::from_toml_str(&text, "f") {
        Err(ScenarioError::Parse { message, .. }) => {
            assert!(message.contains("speed"), "{message}")
        }
        other => panic!("{other:?}"),
    }
}

/// Particles from a CSV file (`particles_file`) are the same particles as the inline
/// `[[particles]]` entries they transcribe: the two scenarios build worlds that step to
/// bit-identical states. Columns come in any order, optional ones default to 0, and a bad row
/// is refused naming the file, the line and the column or field.
#[test]
fn particles_from_csv_equal_the_inline_list_and_bad_rows_name_their_line() {
    let dir = std::env::temp_dir().join(format!("tilth-particles-csv-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let inline = drop_with(
        "[[particles]]\nposition = [0.025, 0.025, 0.03]\nradius = 0.004\nmaterial = \"soil\"\n",
        "[[particles]]\nposition = [0.02, 0.025, 0.03]\nvelocity = [0.1, 0.0, -0.2]\nradius = 0.004\nmaterial = \"soil\"\n\
         [[particles]]\nposition = [0.03, 0.025, 0.012]\nangular_velocity = [0.0, 5.0, 0.0]\nradius = 0.0035\nmaterial = \"soil\"\n",
    );
    let csv = dir.join("particles.csv");
    std::fs::write(
        &csv,
        "material, radius, x, y, z, vx, vz, wy\nsoil, 0.004, 0.02, 0.025, 0.03, 0.1, -0.2, 0\n\
         soil, 0.0035, 0.03, 0.025, 0.012, 0, 0, 5.0\n",
    )
    .unwrap();
    // `particles_file` is a top-level key: first in the file, before any table.
    let from_file = format!(
        "particles_file = {:?}\n{}",
        csv.display().to_string(),
        drop_with(
            "[[particles]]\nposition = [0.025, 0.025, 0.03]\nradius = 0.004\nmaterial = \"soil\"\n",
            "",
        )
    );
    let a = Scenario::from_toml_str(&inline, "inline").unwrap();
    let b = Scenario::from_toml_str(&from_file, "csv").unwrap();
    assert_eq!(b.file_particles, a.particles);
    let run = |s: &Scenario| {
        let mut w = tilth_study::build::world(s).unwrap();
        w.run(1e-5, 2000).unwrap();
        let p = w.particles();
        (p.pos.clone(), p.vel.clone(), p.omega.clone())
    };
    assert_eq!(run(&a), run(&b), "the same particles, the same motion");

    let bad = |rows: &str| {
        std::fs::write(&csv, rows).unwrap();
        match Scenario::from_toml_str(&from_file, "csv") {
            Err(ScenarioError::Invalid { errors, .. }) => errors
                .into_iter()
                .map(|e| format!("{} = {}: {}", e.field, e.value, e.allowed))
                .collect::<Vec<_>>()
                .join("; "),
            other => panic!("expected an error, got {other:?}"),
        }
    };
    let e = bad("x,y,z,radius\n0.02,0.025,0.03,0.004\n");
    assert!(
        e.contains("particles_file") && e.contains("`material`"),
        "{e}"
    );
    let e = bad("x,y,z,radius,material\n0.02,0.025,0.03,0.004,soil\n0.02,0.025,zero,0.004,soil\n");
    assert!(e.contains("line 3 column z: `zero`"), "{e}");
    let e = bad("x,y,z,radius,material,colour\n0.02,0.025,0.03,0.004,soil,red\n");
    assert!(e.contains("column `colour`"), "{e}");
    let e = bad("x,y,z,radius,material\n0.02,0.025,0.03,0.004,soil\n0.02,0.025,0.03,-0.004,clay\n");
    assert!(
        e.contains("line 3).radius") && e.contains("line 3).material"),
        "{e}"
    );
    std::fs::remove_file(&csv).unwrap();
    let e = bad_missing(&from_file);
    assert!(
        e.contains("particles_file") && e.contains("readable CSV"),
        "{e}"
    );
}

fn bad_missing(text: &str) -> String {
    match Scenario::from_toml_str(text, "csv") {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a missing file must be refused"),
    }
}

/// `[performance] sleep`: a balance outside (0, 1] is refused naming the field; `after_motion`
/// starts the sleep rule when the last tool motion ends (the default scenario's rotor stops at
/// 0.5 s), and a sleep table at its defaults adds nothing to the run's recorded scenario.
#[test]
fn sleep_after_the_motion_starts_when_the_tools_stop() {
    let text = shipped("default").unwrap();
    let bad = format!("{text}\n[performance.sleep]\nbalance = 0.0\n");
    assert!(invalid_fields(&bad).contains(&(
        "performance.sleep.balance".to_string(),
        "(0, 1]".to_string()
    )));
    let late = format!("{text}\n[performance.sleep]\nafter_motion = true\n");
    let s = Scenario::from_toml_str(&late, "default").unwrap();
    let w = tilth_study::build::world(&s).unwrap();
    let sl = w.config().sleep.unwrap();
    assert_eq!(sl.start_s, 0.5);
    assert_eq!(sl.balance, tilth_dem::default_balance());
    let plain = format!("{text}\n[performance.sleep]\n");
    let s = Scenario::from_toml_str(&plain, "default").unwrap();
    assert_eq!(
        tilth_study::build::world(&s)
            .unwrap()
            .config()
            .sleep
            .unwrap()
            .start_s,
        0.0
    );
    let canonical = toml::to_string(&s).unwrap();
    assert!(!canonical.contains("after_motion") && !canonical.contains("balance"));
}

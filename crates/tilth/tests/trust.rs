//! Issue 16: run directories that cannot mix, a resume that cannot lie, checks that see
//! everything before a run starts. Each bad input gets exit code 2, a message naming the field,
//! file, line or triangle, and leaves nothing behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const TILTH: &str = env!("CARGO_BIN_EXE_tilth");

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("trust-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn tilth(cwd: &Path, args: &[&str]) -> Output {
    Command::new(TILTH)
        .args(args)
        .current_dir(cwd)
        .env_remove("TILTH_SPEED")
        .output()
        .unwrap()
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit code 2 and a message holding every needle.
fn refused(o: &Output, needles: &[&str]) -> String {
    let e = err(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    for n in needles {
        assert!(e.contains(n), "`{n}` missing from: {e}");
    }
    e
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "stderr: {}", err(o));
    format!("{}{}", String::from_utf8_lossy(&o.stdout), err(o))
}

fn shipped(name: &str) -> String {
    let o = Command::new(TILTH)
        .args(["scenario", "show", name])
        .output()
        .unwrap();
    assert!(o.status.success());
    String::from_utf8(o.stdout).unwrap()
}

/// The shipped `drop` scenario, short (0.05 s), with checkpoints.
fn drop_scenario() -> String {
    shipped("drop")
        .replace("duration = 0.2", "duration = 0.05")
        .replace(
            "save_interval = 0.01",
            "save_interval = 0.01\ncheckpoint_interval = 0.02",
        )
}

fn files(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .map(|r| {
            r.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn scenario_check_takes_a_shipped_name() {
    let d = tmp("check-name");
    let out = ok(&tilth(&d, &["scenario", "check", "tiny"]));
    assert!(out.contains("valid scenario \"tiny\""), "{out}");
    assert!(out.contains("estimate:"), "{out}");
}

/// A directory named like a shipped scenario (e.g. a run directory `out/paper`'s parent holding
/// `paper/`) does not hide it: found running `tilth bench --case paper-cut` from `/work/runs`.
#[test]
fn a_directory_named_like_a_shipped_scenario_does_not_hide_it() {
    let d = tmp("name-shadow");
    std::fs::create_dir_all(d.join("tiny")).unwrap();
    let out = ok(&tilth(&d, &["scenario", "check", "tiny"]));
    assert!(out.contains("valid scenario \"tiny\""), "{out}");
    // a file of that name still wins
    std::fs::write(
        d.join("mine.toml"),
        shipped("tiny").replace("name = \"tiny\"", "name = \"mine\""),
    )
    .unwrap();
    let out = ok(&tilth(&d, &["scenario", "check", "mine.toml"]));
    assert!(out.contains("valid scenario \"mine\""), "{out}");
}

/// R = 10 µm in a 1 m bin: ≈ 3·10¹³ particles. Refused by `scenario check`, `run` and `bed
/// make` from arithmetic alone, before any directory or file is made.
#[test]
fn a_bed_that_cannot_fit_in_memory_is_refused_before_anything_is_made() {
    let d = tmp("huge-bed");
    let s = shipped("default")
        .replace("size = [0.58, 0.14, 0.2]", "size = [1.0, 1.0, 0.2]")
        .replacen("radius = 0.004", "radius = 1e-5", 1);
    std::fs::write(d.join("s.toml"), s).unwrap();
    let needles = ["bed.radius", "memory", "particles", "1 × 1 × 0.2 m"];
    refused(&tilth(&d, &["scenario", "check", "s.toml"]), &needles);
    refused(&tilth(&d, &["run", "s.toml", "--out", "r"]), &needles);
    refused(
        &tilth(&d, &["bed", "make", "s.toml", "--out", "bed.json"]),
        &needles,
    );
    assert_eq!(files(&d), ["s.toml"]);
}

/// G = 1e300 Pa: Δt ≈ 1e-151 s, a step count beyond u64.
#[test]
fn a_step_count_beyond_any_machine_is_refused() {
    let d = tmp("steps");
    let s = drop_scenario().replacen("shear_modulus = 1.0e6", "shear_modulus = 1e300", 1);
    std::fs::write(d.join("s.toml"), s).unwrap();
    refused(
        &tilth(&d, &["run", "s.toml", "--out", "r"]),
        &["materials.soil.shear_modulus", "1e300", "steps"],
    );
    assert_eq!(files(&d), ["s.toml"]);
}

/// A run estimated above a day needs --yes.
#[test]
fn a_run_estimated_above_a_day_needs_yes() {
    let d = tmp("long");
    // one particle for 8.7e11 steps: ≈ 6.7 days at the assumed speed
    let s = drop_scenario().replace("duration = 0.05", "duration = 1.0e8");
    std::fs::write(d.join("s.toml"), s).unwrap();
    let o = tilth(&d, &["run", "s.toml", "--out", "r"]);
    refused(&o, &["estimated", "--yes", "above the limit of 24.0 h"]);
    assert_eq!(files(&d), ["s.toml"]);
    // scenario check says it without refusing
    let out = ok(&tilth(&d, &["scenario", "check", "s.toml"]));
    assert!(out.contains("--yes"), "{out}");
}

#[test]
fn geometry_export_with_a_fine_max_edge_is_refused_with_the_numbers() {
    let d = tmp("export");
    refused(
        &tilth(
            &d,
            &["geometry", "export", "--max-edge", "1e-5", "--out", "t.stl"],
        ),
        &["--max-edge", "triangles", "memory"],
    );
    assert!(files(&d).is_empty());
}

/// A binary STL of `tris` (corners in m); `announce` triangles in the header.
fn stl(tris: &[[[f32; 3]; 3]], announce: u32) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend(announce.to_le_bytes());
    for t in tris {
        b.extend([0u8; 12]);
        for v in t {
            for c in v {
                b.extend(c.to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    b
}

const SQUARE: [[[f32; 3]; 3]; 2] = [
    [[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.01, 0.01, 0.0]],
    [[0.0, 0.0, 0.0], [0.01, 0.01, 0.0], [0.0, 0.01, 0.0]],
];

/// `drop` with an STL tool `tool.stl` (a relative path: from the scenario file's folder).
fn stl_scenario(d: &Path, bytes: &[u8]) {
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(d.join("sub/tool.stl"), bytes).unwrap();
    let s = drop_scenario().replace(
        "[zones]",
        "[[tools]]\nname = \"blade\"\nmaterial = \"steel\"\nposition = [0.02, 0.02, 0.01]\n\
         kind = \"stl\"\nfile = \"tool.stl\"\n\n[zones]",
    );
    std::fs::write(d.join("sub/s.toml"), s).unwrap();
}

#[test]
fn stl_tools_are_read_before_the_run() {
    let d = tmp("stl");
    // sound, but open and with a degenerate triangle (index 2): warnings naming them
    let mut tris = SQUARE.to_vec();
    tris.push([[0.0, 0.0, 0.0], [0.005, 0.0, 0.0], [0.01, 0.0, 0.0]]);
    stl_scenario(&d, &stl(&tris, 3));
    let out = ok(&tilth(&d, &["scenario", "check", "sub/s.toml"]));
    assert!(
        out.contains("tools[0].file") && out.contains("degenerate") && out.contains("triangle 2"),
        "{out}"
    );
    assert!(out.contains("open mesh"), "{out}");
    // truncated, non-finite, empty, missing: errors naming the field and the file
    let mut nan = SQUARE.to_vec();
    nan[1][2][1] = f32::NAN;
    for (bytes, why) in [
        (stl(&SQUARE, 5), "truncated"),
        (stl(&nan, 2), "triangle 1"),
        (stl(&[], 0), "no triangle"),
        (
            b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n".to_vec(),
            "truncated",
        ),
    ] {
        stl_scenario(&d, &bytes);
        refused(
            &tilth(&d, &["run", "sub/s.toml", "--out", "r"]),
            &["tools[0].file", "tool.stl", why],
        );
        assert!(!d.join("r").exists(), "{why}: a run directory was written");
    }
    std::fs::remove_file(d.join("sub/tool.stl")).unwrap();
    refused(
        &tilth(&d, &["scenario", "check", "sub/s.toml"]),
        &["tools[0].file", "cannot be read"],
    );
}

#[test]
fn a_tool_outside_the_domain_for_its_whole_schedule_is_refused() {
    let d = tmp("tool-outside");
    let s = drop_scenario().replace(
        "[zones]",
        "[[tools]]\nname = \"lost\"\nmaterial = \"steel\"\nposition = [5.0, 5.0, 5.0]\n\
         kind = \"box\"\nsize = [0.01, 0.01, 0.01]\n\n[zones]",
    );
    std::fs::write(d.join("s.toml"), s).unwrap();
    refused(
        &tilth(&d, &["scenario", "check", "s.toml"]),
        &["tools[0].position", "stays outside"],
    );
}

#[test]
fn overlapping_particles_and_particles_through_the_floor_are_refused() {
    let d = tmp("overlap");
    let p = "[[particles]]\nposition = [0.025, 0.025, 0.03]\nradius = 0.004\nmaterial = \"soil\"\n";
    let s = drop_scenario().replace(p, &format!("{p}\n{}", p.replace("0.03]", "0.031]")));
    std::fs::write(d.join("s.toml"), s).unwrap();
    refused(
        &tilth(&d, &["run", "s.toml", "--out", "r"]),
        &["particles[0]", "overlaps particles[1]"],
    );
    assert_eq!(files(&d), ["s.toml"]);
    let s = drop_scenario().replace("0.025, 0.025, 0.03]", "0.025, 0.025, 0.002]");
    std::fs::write(d.join("s.toml"), s).unwrap();
    refused(
        &tilth(&d, &["scenario", "check", "s.toml"]),
        &["particles[0].position", "crosses the floor"],
    );
}

/// A particle CSV named relatively is read from the scenario file's folder; a duplicated
/// column is refused, naming the file and the column.
#[test]
fn particle_files_are_read_from_the_scenario_folder_and_a_duplicated_column_is_refused() {
    let d = tmp("csv");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let p = "[[particles]]\nposition = [0.025, 0.025, 0.03]\nradius = 0.004\nmaterial = \"soil\"\n";
    let s = drop_scenario().replace(p, "").replace(
        "name = \"drop\"",
        "name = \"drop\"\nparticles_file = \"p.csv\"",
    );
    std::fs::write(d.join("sub/s.toml"), s).unwrap();
    std::fs::write(
        d.join("sub/p.csv"),
        "x,y,z,radius,material\n0.025,0.025,0.03,0.004,soil\n",
    )
    .unwrap();
    ok(&tilth(&d, &["scenario", "check", "sub/s.toml"]));
    std::fs::write(
        d.join("sub/p.csv"),
        "x,y,z,radius,material,x\n0.025,0.025,0.03,0.004,soil,0.01\n",
    )
    .unwrap();
    refused(
        &tilth(&d, &["scenario", "check", "sub/s.toml"]),
        &[
            "particles_file",
            "p.csv",
            "column 6 `x`",
            "each column once",
        ],
    );
}

fn summary(d: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn one_run_per_directory_with_its_provenance() {
    let d = tmp("one-run");
    std::fs::write(d.join("s.toml"), drop_scenario()).unwrap();
    ok(&tilth(&d, &["run", "s.toml", "--out", "r"]));
    let r = d.join("r");
    let v = summary(&r);
    let p = &v["provenance"];
    let cmd: Vec<&str> = p["command_line"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    assert_eq!(cmd[1..], ["run", "s.toml", "--out", "r"], "{p}");
    assert_eq!(p["scenario_sha256"].as_str().unwrap().len(), 64, "{p}");
    assert!(p["host_threads"].as_u64().unwrap() >= 1, "{p}");
    assert!(p["started"].as_str().unwrap().ends_with('Z'), "{p}");
    assert!(p.get("git_commit").is_some(), "{p}");
    // one count for the explicit particles, not their fields one by one
    let params = v["parameters"].as_object().unwrap();
    assert_eq!(params["particles"], 1);
    assert!(
        !params.keys().any(|k| k.starts_with("particles[")),
        "{params:?}"
    );
    assert!(!r.join("run.lock").exists());

    // a second run into the same directory: refused, the first left as it was
    let before = std::fs::read(r.join("summary.json")).unwrap();
    refused(
        &tilth(&d, &["run", "s.toml", "--out", "r"]),
        &["not empty", "summary.json", "--overwrite", "--resume"],
    );
    assert_eq!(std::fs::read(r.join("summary.json")).unwrap(), before);

    // --overwrite removes the old run's files (stale frames and pictures too), not others'
    std::fs::write(r.join("frames/particles_999999.vtp"), "old").unwrap();
    std::fs::write(r.join("pictures/old.png"), "old").unwrap();
    std::fs::write(r.join("notes.txt"), "mine").unwrap();
    let out = ok(&tilth(&d, &["run", "s.toml", "--out", "r", "--overwrite"]));
    assert!(out.contains("notes.txt"), "{out}");
    assert!(!r.join("frames/particles_999999.vtp").exists());
    assert!(!r.join("pictures/old.png").exists());
    assert!(r.join("notes.txt").exists());
    assert!(r.join("summary.json").exists());
}

#[test]
fn a_resume_with_a_changed_scenario_is_refused_and_stale_temporaries_are_cleaned() {
    let d = tmp("resume");
    std::fs::write(d.join("s.toml"), drop_scenario()).unwrap();
    ok(&tilth(
        &d,
        &["run", "s.toml", "--out", "r", "--max-steps", "150"],
    ));
    let r = d.join("r");
    assert!(r.join("checkpoint.json").exists());
    let changed = drop_scenario().replacen("restitution = 0.45", "restitution = 0.2", 1);
    std::fs::write(d.join("changed.toml"), changed).unwrap();
    let series = std::fs::read(r.join("timeseries.csv")).unwrap();
    refused(
        &tilth(&d, &["run", "changed.toml", "--out", "r", "--resume"]),
        &[
            "interactions.soil-soil.restitution",
            "0.45",
            "0.2",
            "scenario.toml",
        ],
    );
    assert_eq!(std::fs::read(r.join("timeseries.csv")).unwrap(), series);

    // a partial of a write killed mid-way, by a process that is gone
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let partial = r.join(format!(".checkpoint.json.tmp-{dead}-0"));
    std::fs::write(&partial, vec![b'{'; 1000]).unwrap();
    let out = ok(&tilth(&d, &["run", "s.toml", "--out", "r", "--resume"]));
    assert!(out.contains("stale temporar"), "{out}");
    assert!(!partial.exists());
    assert_eq!(summary(&r)["finished"], true);
}

#[test]
fn a_run_directory_in_use_is_refused_and_a_stale_lock_taken_over() {
    let d = tmp("lock");
    std::fs::write(d.join("s.toml"), drop_scenario()).unwrap();
    let r = d.join("r");
    std::fs::create_dir_all(&r).unwrap();
    // another live process (not an ancestor) holds the directory
    let mut other = Command::new("sleep").arg("30").spawn().unwrap();
    let holder = |pid: u32| {
        serde_json::json!({
            "pid": pid, "host": tilth_lock::host_name(), "started": "2026-01-01T00:00:00Z",
            "started_unix_s": 0, "command": "tilth run"
        })
        .to_string()
    };
    std::fs::write(r.join("run.lock"), holder(other.id())).unwrap();
    refused(
        &tilth(&d, &["run", "s.toml", "--out", "r"]),
        &["in use", "run.lock", "tilth run"],
    );
    assert_eq!(files(&r), ["run.lock"]);
    other.kill().unwrap();
    other.wait().unwrap();
    // its holder is gone: taken over with a warning
    let out = ok(&tilth(&d, &["run", "s.toml", "--out", "r"]));
    assert!(out.contains("stale lock"), "{out}");
    assert!(!r.join("run.lock").exists());
}

#[test]
fn an_output_directory_that_cannot_be_made_is_one_clear_input_error() {
    let d = tmp("unwritable");
    std::fs::write(d.join("s.toml"), drop_scenario()).unwrap();
    std::fs::write(d.join("afile"), "").unwrap();
    let e = refused(
        &tilth(&d, &["run", "s.toml", "--out", "afile/r"]),
        &["cannot create the run directory", "--out"],
    );
    assert_eq!(e.matches("error:").count(), 1, "{e}");
    refused(
        &tilth(&d, &["bed", "make", "default", "--out", "afile/bed.json"]),
        &["cannot write", "afile"],
    );
}

/// A campaign on the `drop` scenario; `edit` changes its text.
fn campaign(d: &Path, edit: impl Fn(String) -> String) {
    std::fs::write(d.join("base.toml"), drop_scenario()).unwrap();
    let text = "name = \"c\"\nbase_scenario = \"base.toml\"\ntarget = 0.001\n\
                [[factors]]\nname = \"A\"\npath = \"interactions.soil-soil.restitution\"\n\
                low = 0.1\nhigh = 0.8\n\
                [[factors]]\nname = \"B\"\npath = \"interactions.soil-soil.static_friction\"\n\
                low = 0.01\nhigh = 1.0\n";
    std::fs::write(d.join("c.toml"), edit(text.to_string())).unwrap();
}

#[test]
fn calibrate_plan_checks_the_base_and_every_run_before_printing_a_plan() {
    let d = tmp("plan");
    campaign(&d, |t| t);
    ok(&tilth(&d, &["calibrate", "plan", "c.toml"]));
    let cases: [(&str, &str, &[&str]); 5] = [
        (
            "high = 0.8",
            "high = 1.8",
            &["interactions.soil-soil.restitution", "1.8", "screening-"],
        ),
        (
            "restitution\"",
            "restitutoin\"",
            &["factors[0].path", "restitutoin"],
        ),
        (
            "\"base.toml\"",
            "\"nowhere.toml\"",
            &["base_scenario", "nowhere.toml"],
        ),
        (
            "target = 0.001",
            "target = -3.2",
            &["target", "-3.2", "> 0"],
        ),
        (
            "target = 0.001",
            "target = 0.001\nresponse = \"adhered_mass\"",
            &["response", "adhered_mass", "adhered_mass_kg"],
        ),
    ];
    for (from, to, needles) in cases {
        campaign(&d, |t| t.replacen(from, to, 1));
        refused(&tilth(&d, &["calibrate", "plan", "c.toml"]), needles);
        // `calibrate run` refuses before it makes the campaign directory
        refused(&tilth(&d, &["calibrate", "run", "c.toml"]), needles);
        assert!(
            !d.join("c-campaign").exists(),
            "{to}: a campaign directory was made"
        );
    }
}

#[test]
fn doe_tables_whose_response_is_a_factor_or_whose_levels_are_outside_the_design_are_refused() {
    let d = tmp("doe");
    std::fs::write(
        d.join("t.csv"),
        "A,B,y\n-1,-1,1.0\n1,-1,2.1\n-1,1,2.9\n1,1,4.2\n0,0,2.4\n",
    )
    .unwrap();
    ok(&tilth(
        &d,
        &[
            "doe",
            "analyze",
            "t.csv",
            "--response",
            "y",
            "--factors",
            "A,B",
        ],
    ));
    refused(
        &tilth(
            &d,
            &[
                "doe",
                "analyze",
                "t.csv",
                "--response",
                "y",
                "--factors",
                "A,y",
            ],
        ),
        &["`y`", "--response"],
    );
    std::fs::write(
        d.join("t.csv"),
        "A,B,y\n-1,-1,1.0\n61.55,-1,2.1\n-1,1,2.9\n1,1,4.2\n0,0,2.4\n",
    )
    .unwrap();
    refused(
        &tilth(
            &d,
            &[
                "doe",
                "analyze",
                "t.csv",
                "--response",
                "y",
                "--factors",
                "A,B",
            ],
        ),
        &["column `A`", "61.55", "--units actual"],
    );
}

/// The default tiller runs 5 mm from the walls of its 0.14 m bin, and its dragging plate starts
/// through the back wall: the check warns that soil bridging to a wall is not counted as
/// adhered, and says nothing of the side walls once the bin is periodic across the rotor axis.
#[test]
fn a_tool_a_few_millimetres_from_a_wall_is_warned_of_and_a_periodic_axis_has_no_wall() {
    let d = tmp("wall-gap");
    let walled = shipped("default");
    assert!(walled.contains("size = [0.58, 0.14, 0.2]"));
    std::fs::write(d.join("walled.toml"), &walled).unwrap();
    let out = ok(&tilth(&d, &["scenario", "check", "walled.toml"]));
    for wall in ["bin wall y = 0 m", "bin wall y = 0.14 m"] {
        assert!(
            out.contains(&format!("within 5.0 mm of the {wall}")),
            "{out}"
        );
    }
    assert!(out.contains("wall_bridged_mass_kg"), "{out}");
    // the dragging plate starts 0.48 m behind the rotor axis at x = 0.25 m: through the back wall
    assert!(out.contains("mm through the bin wall x = 0 m"), "{out}");
    let periodic = walled.replace(
        "size = [0.58, 0.14, 0.2]",
        "size = [0.58, 0.14, 0.2]\nperiodic = [\"y\"]",
    );
    std::fs::write(d.join("periodic.toml"), periodic).unwrap();
    let out = ok(&tilth(&d, &["scenario", "check", "periodic.toml"]));
    assert!(!out.contains("bin wall y ="), "{out}");
    assert!(!out.contains("beyond the periodic period"), "{out}");
    // a period narrower than the 0.13 m shaft: the shaft's ends lie outside it, untouched
    let narrow = walled
        .replace(
            "size = [0.58, 0.14, 0.2]",
            "size = [0.58, 0.10, 0.2]\nperiodic = [\"y\"]",
        )
        .replace(
            "position = [0.25, 0.07, 0.45]",
            "position = [0.25, 0.05, 0.45]",
        );
    std::fs::write(d.join("narrow.toml"), narrow).unwrap();
    let out = ok(&tilth(&d, &["scenario", "check", "narrow.toml"]));
    assert!(
        out.contains("beyond the periodic period y = 0 … 0.1 m"),
        "{out}"
    );
    // the shipped calibration slice: periodic, and long enough for the dragging plate
    let out = ok(&tilth(&d, &["scenario", "check", "calibration"]));
    assert!(!out.contains("bin wall"), "{out}");
    assert!(!out.contains("beyond the periodic period"), "{out}");
}

/// `tilth … | head`: a reader that closes the pipe early ends `tilth` quietly (SIGPIPE), not
/// with a panic and a backtrace on stderr.
#[cfg(unix)]
#[test]
fn a_closed_output_pipe_ends_tilth_quietly() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let mut child = Command::new(TILTH)
        // a design of 5,017 runs: 170 kB of CSV, more than a pipe holds
        .args([
            "doe", "design", "bbd", "--factor", "A:0:1", "--factor", "B:0:1", "--factor", "C:0:1",
            "--center", "5000",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    // the reader is gone: the next writes find the pipe closed
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!first.is_empty());
    assert!(!err.contains("panicked"), "{err}");
    use std::os::unix::process::ExitStatusExt;
    assert!(
        out.status.success() || out.status.signal() == Some(libc_sigpipe()),
        "{:?}: {err}",
        out.status
    );
}

/// SIGPIPE's number on Linux and the BSDs.
#[cfg(unix)]
fn libc_sigpipe() -> i32 {
    13
}

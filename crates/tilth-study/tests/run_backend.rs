//! `tilth run`'s tillage on the GPU backend (`[performance] backend = "gpu"`, issue 15): the
//! shipped `tiny` scenario (98 soil particles on a steel plate that turns over from t = 0 here,
//! ParaView frames on, so the plate records its per-triangle forces) run through
//! [`tilth_study::run::run`] for 300 steps on both backends. The run loop steps the GPU in
//! chunks to the next reading and sums the plate's load on the device; the time series, the
//! frames (particles and the plate with its per-triangle forces), the final checkpoint (the
//! world and the loop state, with the load summed since the last reading) and the summary are
//! the CPU's byte for byte — all but one scratch buffer of the checkpoint's world, see
//! [`CPU_SCRATCH`] — and a GPU run checkpointed and resumed (`--resume`) is the uninterrupted
//! GPU run's byte for byte. A particle shot into the floor stops both backends with the same
//! diagnosis, the same outputs up to the stop, and a `stopped_checkpoint.json` with the same
//! particles, time and loop state (what differs there, and why, is said at that test).
//!
//! On a machine without a Vulkan adapter the tests say why and skip, except under `CI=true`,
//! where they fail.

use std::path::{Path, PathBuf};

use tilth_study::backend::Backend;
use tilth_study::run::{run, Observer, Progress, RunError, RunOptions};
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

/// Keeps the run log (the line that names the tillage's backend).
#[derive(Default)]
struct Log(Vec<String>);
impl Observer for Log {
    fn message(&mut self, text: &str) {
        self.0.push(text.to_string());
    }
    fn progress(&mut self, _: &Progress) {}
}

/// Steps of the comparisons.
const STEPS: u64 = 300;

/// `tiny` on `backend`: frames on (per-triangle forces), a reading every ≈ 34 steps and a save
/// every ≈ 103, the plate turning over from the first step.
fn scenario(backend: Backend) -> Scenario {
    let mut s = Scenario::from_toml_str(shipped("tiny").unwrap(), "tiny").unwrap();
    s.output.vtk = true;
    s.output.pictures.clear();
    s.output.animation = false;
    s.time.save_interval = 0.003;
    s.sensors.interval = Some(0.001);
    s.tools[0].motion[0].start = 0.0;
    s.performance.backend = backend;
    s
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_into(s: &Scenario, d: &Path, resume: bool, max_steps: u64) -> (Log, RunError) {
    let mut log = Log::default();
    let opts = RunOptions {
        out_dir: d.to_path_buf(),
        resume,
        max_steps: Some(max_steps),
        ..Default::default()
    };
    match run(s, &opts, &mut log) {
        Ok(summary) => {
            assert!(!summary.finished);
            (log, RunError::Invalid("not stopped".into()))
        }
        Err(e) => (log, e),
    }
}

/// The CPU neighbour list's scratch that a checkpoint's world carries: the list of the build
/// before the last (`neighbours.rs` `NeighbourList::old_*`), swapped in at the start of the
/// next build and read only by it, to carry the histories over from the list it replaces. The
/// GPU backend builds its lists on the device, so its mirror keeps the previous list of the last
/// build made on the host; no result depends on it (a GPU checkpoint resumes bit for bit, the
/// resume test here).
const CPU_SCRATCH: [&str; 3] = ["old_offsets", "old_js", "old_history"];

/// A JSON file without what differs between the backends' runs by design: the wall clock (and
/// where it went), when and how each invocation started, and the scenario record (it names the
/// backend); without the [`CPU_SCRATCH`] of a checkpoint's world either.
fn json_without_wall_clock(p: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap();
    if let Some(nb) = v
        .pointer_mut("/world/neighbours")
        .and_then(|n| n.as_object_mut())
    {
        for k in CPU_SCRATCH {
            assert!(nb.remove(k).is_some(), "the checkpoint's world has {k}");
        }
    }
    if let Some(o) = v.as_object_mut() {
        for k in [
            "wall_time_s",
            "particle_steps_per_s",
            "profile",
            "provenance",
            "parameters",
            "scenario",
        ] {
            o.remove(k);
        }
        if let Some(st) = o.get_mut("state").and_then(|s| s.as_object_mut()) {
            st.remove("wall_before_s");
            st.remove("profile_before");
            st.remove("started_unix_s");
        }
    }
    v
}

/// The run's outputs to compare but the files named in `but`: the time series and every frame
/// file byte for byte, the checkpoints and the summary as JSON without the wall clock.
fn outputs_but(d: &Path, but: &[&str]) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    for sub in [d.to_path_buf(), d.join("frames")] {
        for e in std::fs::read_dir(&sub).unwrap() {
            let p = e.unwrap().path();
            let name = p.strip_prefix(d).unwrap().display().to_string();
            if !p.is_file()
                || ["scenario.toml", "run.lock"].contains(&name.as_str())
                || but.contains(&name.as_str())
            {
                continue;
            }
            let bytes = if name.ends_with(".json") {
                serde_json::to_vec(&json_without_wall_clock(&p)).unwrap()
            } else {
                std::fs::read(&p).unwrap()
            };
            files.push((name, bytes));
        }
    }
    files.sort();
    files
}

fn assert_same_outputs(a: &Path, b: &Path, what: &str) {
    assert_same_outputs_but(a, b, &[], what);
}

fn assert_same_outputs_but(a: &Path, b: &Path, but: &[&str], what: &str) {
    let (fa, fb) = (outputs_but(a, but), outputs_but(b, but));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "{what}: the files");
    for ((n, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(x == y, "{what}: {n} differs");
    }
}

/// Whether a frame of the plate carries per-triangle forces (a `force` cell array).
fn has_plate_forces(d: &Path) -> bool {
    std::fs::read_dir(d.join("frames")).unwrap().any(|e| {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap_or_default();
        !p.display().to_string().contains("particles") && text.contains("Name=\"force\"")
    })
}

#[test]
fn a_tillage_run_on_the_gpu_backend_writes_the_cpu_runs_outputs_bit_for_bit() {
    if tilth_dem_gpu::context_or_skip(
        "a_tillage_run_on_the_gpu_backend_writes_the_cpu_runs_outputs",
    )
    .is_none()
    {
        return;
    }
    let (c, g) = (dir("backend-cpu"), dir("backend-gpu"));
    let (log_c, _) = run_into(&scenario(Backend::Cpu), &c, false, STEPS);
    let (log_g, _) = run_into(&scenario(Backend::Gpu), &g, false, STEPS);
    assert!(
        log_c.0.iter().any(|m| m == "tillage: on the CPU backend"),
        "{:?}",
        log_c.0
    );
    assert!(
        log_g
            .0
            .iter()
            .any(|m| m.starts_with("tillage: on the GPU backend, adapter")),
        "{:?}",
        log_g.0
    );
    // the run did something worth comparing: readings, frames with the plate's forces, a
    // load summed since the last reading in the checkpoint, soil on the turning plate
    let csv = std::fs::read_to_string(c.join("timeseries.csv")).unwrap();
    assert!(csv.lines().count() >= 9, "{csv}");
    assert!(has_plate_forces(&c), "the frames carry the plate's forces");
    let cp = json_without_wall_clock(&c.join("checkpoint.json"));
    assert_eq!(cp["world"]["steps"], STEPS);
    assert!(cp["state"]["load_steps"].as_u64().unwrap() > 0);
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(last[1] > 0.0, "soil adhered to the plate: {csv}");
    assert_same_outputs(&c, &g, "GPU against CPU");
}

#[test]
fn a_gpu_tillage_run_checkpointed_and_resumed_equals_the_uninterrupted_one() {
    if tilth_dem_gpu::context_or_skip("a_gpu_tillage_run_checkpointed_and_resumed").is_none() {
        return;
    }
    let s = scenario(Backend::Gpu);
    let (a, b) = (dir("backend-gpu-whole"), dir("backend-gpu-resumed"));
    run_into(&s, &a, false, STEPS);
    // stopped at an odd step, between readings (a load half summed) and saves
    run_into(&s, &b, false, 157);
    let cp = json_without_wall_clock(&b.join("checkpoint.json"));
    assert!(cp["state"]["load_steps"].as_u64().unwrap() > 0);
    run_into(&s, &b, true, STEPS - 157);
    assert_same_outputs(&a, &b, "resumed against uninterrupted");
}

/// A stop: the same diagnosis, and the outputs up to it the same bits. The stopped checkpoint
/// holds the same particles (positions, velocities, ω), time, steps and loop state; the forces
/// and the contact histories of the evaluation that was diagnosed are not the CPU's: the device
/// made that evaluation (advancing the histories) and, seeing the overlap, stopped before the
/// particles summed their forces; the host mirror then evaluates the drifted state once more
/// for its diagnosis (the CPU's, which depends on the geometry only), from the histories the
/// device had already advanced. Resuming uses `checkpoint.json`, the last good one, which is
/// the CPU's.
#[test]
fn a_blow_up_on_the_gpu_backend_stops_with_the_cpus_diagnosis_and_state() {
    if tilth_dem_gpu::context_or_skip("a_blow_up_on_the_gpu_backend_stops_with_the_cpus_diagnosis")
        .is_none()
    {
        return;
    }
    // a particle shot at the floor at 100 m/s: ≈ 3 mm a step, it overlaps the floor by more
    // than the limit at its first contact
    let shot = |backend| {
        let mut s = scenario(backend);
        let mut p = s.particles[0].clone();
        p.position = [0.05, 0.05, 0.02];
        p.velocity = [0.0, 0.0, -100.0];
        s.particles.push(p);
        s
    };
    let (c, g) = (dir("backend-stop-cpu"), dir("backend-stop-gpu"));
    let (_, ec) = run_into(&shot(Backend::Cpu), &c, false, STEPS);
    let (_, eg) = run_into(&shot(Backend::Gpu), &g, false, STEPS);
    let (RunError::Stopped(dc), RunError::Stopped(dg)) = (&ec, &eg) else {
        panic!("both stop with a diagnosis: cpu {ec}, gpu {eg}");
    };
    assert_eq!(dc.to_string(), dg.to_string());
    assert_same_outputs_but(
        &c,
        &g,
        &["stopped_checkpoint.json"],
        "stopped GPU against CPU",
    );
    let (sc, sg) = (
        json_without_wall_clock(&c.join("stopped_checkpoint.json")),
        json_without_wall_clock(&g.join("stopped_checkpoint.json")),
    );
    for at in [
        "/state",
        "/world/time",
        "/world/steps",
        "/world/particles/pos",
        "/world/particles/vel",
        "/world/particles/omega",
        "/world/particles/id",
    ] {
        assert!(sc.pointer(at).is_some(), "{at}");
        assert_eq!(
            sc.pointer(at),
            sg.pointer(at),
            "stopped_checkpoint.json {at}"
        );
    }
    assert!(
        sc["world"]["steps"].as_u64().unwrap() > 0,
        "the stop came after a step on the device"
    );
}

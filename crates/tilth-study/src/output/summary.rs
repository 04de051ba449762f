//! The run summary (SPEC §5): responses, parameters and run facts as pretty-printed JSON with
//! stable keys (the serde field names below), written atomically. A campaign reads it back with
//! [`Summary::read`].

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::atomic::write_atomic;
use super::OutputError;

/// The responses of a run at its end (SPEC §5 "Adhered soil").
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Responses {
    /// Mass of the adhered clusters, kg (the calibration response).
    pub adhered_mass_kg: f64,
    /// Mass of the particles in direct contact with the tool, kg.
    pub contact_mass_kg: f64,
    /// Mass of the particles whose surface lies within the shell distance of the tool, kg.
    pub shell_mass_kg: f64,
    /// What a balance holding the tools reads, kg: the soil's force on the tools along gravity
    /// over g, averaged over the final window (`response.window_s`). At rest and out of the
    /// bed, the mass the tools carry, including the share of clods that also lean on a wall or
    /// the bed.
    #[serde(default)]
    pub weighed_mass_kg: f64,
    /// Mass of the clusters on the tool that also touch a bin wall (not the floor), kg: soil
    /// stuck to the tool that `adhered_mass_kg` leaves out (SPEC §5: adhered clusters touch no
    /// static geometry). Large where a tool runs close to a wall; 0 in a periodic slice.
    #[serde(default)]
    pub wall_bridged_mass_kg: f64,
    /// Number of adhered particles.
    pub adhered_count: u64,
    /// Adhered particles by nearest tool part (`shaft`, `holders`, `blades`, …).
    pub adhered_by_part: BTreeMap<String, u64>,
    /// Adhered particles by blade region (`lengthwise`, `sidelong`).
    pub adhered_by_region: BTreeMap<String, u64>,
    /// Steel surface area of each blade region over all blades (m², both faces of the plate).
    #[serde(default)]
    pub region_area_m2: BTreeMap<String, f64>,
    /// Adhered particles per unit area of each blade region (1/m²): `adhered_by_region` over
    /// `region_area_m2`, the paper's comparison of the lengthwise and sidelong sections.
    #[serde(default)]
    pub adhered_per_m2_by_region: BTreeMap<String, f64>,
    /// Adhered particles by zone of origin (`S1` … `S9`).
    pub adhered_by_zone: BTreeMap<String, u64>,
}

/// How the responses were read (ISSUE 14; the scenario's `[sensors.response]`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResponseRecord {
    /// `end`, `final_mean` or `at_rest`.
    pub rule: String,
    /// Time of the reading the responses come from, s (for `final_mean`: the window's end).
    pub read_at_s: f64,
    /// The final window, s (of `final_mean`, and of the drift below).
    pub window_s: f64,
    /// Readings the responses average over (1 unless `final_mean`).
    pub readings: u64,
    /// Whether the tools had stopped and the adhered and airborne soil had moved slower than
    /// `rest_speed_m_s` for `rest_time_s` when the response was read.
    pub at_rest: bool,
    /// Since when (s) that soil has been at rest (after the tools stopped), if it is.
    pub rest_since_s: Option<f64>,
    pub rest_speed_m_s: f64,
    pub rest_time_s: f64,
    /// RMS speed of the adhered and airborne soil at the reading, m/s.
    pub loose_speed_m_s: f64,
    /// Change of the adhered (cluster) mass over the final window, kg: last reading minus the
    /// first one in the window. A response still falling off the tool shows here.
    pub adhered_mass_drift_kg: f64,
}

/// One run's summary.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// `CARGO_PKG_VERSION` of the tilth that ran (see [`TILTH_VERSION`]).
    pub tilth_version: String,
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// The time step as a fraction of the Rayleigh step (SPEC §3).
    pub dt_fraction_of_rayleigh: f64,
    /// Rayleigh time step of the smallest particle, s.
    pub rayleigh_dt_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached, s.
    pub simulated_time_s: f64,
    /// Number of particles.
    pub particles: u64,
    /// Wall-clock time of the stepping, s.
    pub wall_time_s: f64,
    /// particles × steps / wall time, 1/s (see [`particle_steps_per_s`]).
    pub particle_steps_per_s: f64,
    /// Whether the run reached its end time.
    pub finished: bool,
    /// Why the run stopped early (the diagnosis), if it did.
    pub stopped_by: Option<String>,
    pub responses: Responses,
    /// How and when `responses` was read, and whether the soil was at rest then.
    #[serde(default)]
    pub response: ResponseRecord,
    /// The run's parameters, flattened to dotted paths (see [`flatten_parameters`]).
    pub parameters: BTreeMap<String, Value>,
    /// Where the wall time of the stepping went, per stage (of this process: a resumed run
    /// profiles only what it ran).
    #[serde(default)]
    pub profile: RunProfile,
    /// Where the run came from: version, commit, command line, start time, host, the hash of
    /// the scenario and of each input file (`tilth_study::rundir::Provenance`).
    #[serde(default)]
    pub provenance: crate::rundir::Provenance,
}

/// Wall seconds per stage of a run: the engine's stages and the study's own.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunProfile {
    /// The engine's stages (integrate, neighbour build, body candidates, pair forces, body
    /// forces, walls, diagnostics), s.
    pub engine: tilth_dem::StageProfile,
    /// Reading the sensors (adhered clusters, zones, loads) at save times, s.
    pub sensors_s: f64,
    /// Writing time-series rows, frames, pictures, slabs and checkpoints, s.
    pub output_s: f64,
}

impl RunProfile {
    /// Adds `other` (an earlier invocation of a resumed run).
    pub fn add(&mut self, other: &RunProfile) {
        self.engine.add(&other.engine);
        self.sensors_s += other.sensors_s;
        self.output_s += other.output_s;
    }

    /// A table of the stages with their seconds and share of `wall_s`, one line each.
    pub fn table(&self, wall_s: f64) -> String {
        let mut rows: Vec<(&str, f64)> = self.engine.stages().to_vec();
        rows.push(("sensors", self.sensors_s));
        rows.push(("output", self.output_s));
        let other = wall_s - rows.iter().map(|r| r.1).sum::<f64>();
        rows.push(("other", other.max(0.0)));
        let mut t = format!("{:<18} {:>10} {:>7}\n", "stage", "wall_s", "share");
        for (name, sec) in rows {
            let share = if wall_s > 0.0 {
                100.0 * sec / wall_s
            } else {
                0.0
            };
            t.push_str(&format!("{name:<18} {sec:>10.2} {share:>6.1}%\n"));
        }
        let e = &self.engine;
        t.push_str(&format!(
            "{} steps, {} neighbour rebuilds (every {:.1} steps), {} tool-candidate rebuilds\n",
            e.steps,
            e.neighbour_builds,
            e.steps as f64 / e.neighbour_builds.max(1) as f64,
            e.body_candidate_builds
        ));
        t
    }
}

/// The version of this tilth build.
pub const TILTH_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Throughput: particles × steps / wall time, 1/s; 0 when no wall time was measured.
pub fn particle_steps_per_s(particles: u64, steps: u64, wall_time_s: f64) -> f64 {
    if wall_time_s > 0.0 {
        particles as f64 * steps as f64 / wall_time_s
    } else {
        0.0
    }
}

impl Summary {
    /// An empty summary of this tilth version (fill in the rest).
    pub fn new() -> Summary {
        Summary {
            tilth_version: TILTH_VERSION.to_string(),
            ..Summary::default()
        }
    }

    /// Writes the summary as pretty-printed JSON, atomically. Every number must be finite
    /// (JSON has no NaN or infinity); the error names the first field that is not.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        self.check_finite()?;
        write_atomic(path, |w| {
            serde_json::to_writer_pretty(&mut *w, self)?;
            std::io::Write::write_all(w, b"\n")
        })
    }

    /// Reads a summary written by [`Summary::write`].
    pub fn read(path: &Path) -> Result<Summary, OutputError> {
        let text = std::fs::read_to_string(path).map_err(OutputError::io(path))?;
        serde_json::from_str(&text).map_err(|e| OutputError::Parse {
            path: path.to_path_buf(),
            line: e.line(),
            message: e.to_string(),
        })
    }

    fn check_finite(&self) -> Result<(), OutputError> {
        let r = &self.responses;
        let fields = [
            ("dt_s", self.dt_s),
            ("dt_fraction_of_rayleigh", self.dt_fraction_of_rayleigh),
            ("rayleigh_dt_s", self.rayleigh_dt_s),
            ("simulated_time_s", self.simulated_time_s),
            ("wall_time_s", self.wall_time_s),
            ("particle_steps_per_s", self.particle_steps_per_s),
            ("responses.adhered_mass_kg", r.adhered_mass_kg),
            ("responses.contact_mass_kg", r.contact_mass_kg),
            ("responses.shell_mass_kg", r.shell_mass_kg),
            ("responses.weighed_mass_kg", r.weighed_mass_kg),
            ("responses.wall_bridged_mass_kg", r.wall_bridged_mass_kg),
        ];
        for (field, v) in fields {
            if !v.is_finite() {
                return Err(OutputError::invalid("summary", field, v, "a finite number"));
            }
        }
        for (map, values) in [
            ("responses.region_area_m2", &r.region_area_m2),
            (
                "responses.adhered_per_m2_by_region",
                &r.adhered_per_m2_by_region,
            ),
        ] {
            for (k, &v) in values {
                if !v.is_finite() {
                    let field = format!("{map}.{k}");
                    return Err(OutputError::invalid(
                        "summary",
                        &field,
                        v,
                        "a finite number",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Flattens any serializable value (a `Scenario`, a `toml::Value` document) into leaf paths →
/// values, in the path syntax of `patch::set_number`: keys joined by `.`, array elements as
/// `key[i]` — e.g. `interactions.soil-soil.rolling_friction`, `tools[0].position[2]`. Empty
/// tables and arrays are kept as leaves; `None` fields appear as `null`.
pub fn flatten_parameters<T: Serialize + ?Sized>(
    value: &T,
) -> Result<BTreeMap<String, Value>, OutputError> {
    let v = serde_json::to_value(value).map_err(|e| {
        OutputError::invalid("summary", "parameters", e, "a value with string keys")
    })?;
    let mut out = BTreeMap::new();
    flatten_into(String::new(), v, &mut out);
    Ok(out)
}

fn flatten_into(path: String, v: Value, out: &mut BTreeMap<String, Value>) {
    match v {
        Value::Object(map) if !map.is_empty() => {
            for (k, v) in map {
                let p = if path.is_empty() {
                    k
                } else {
                    format!("{path}.{k}")
                };
                flatten_into(p, v, out);
            }
        }
        Value::Array(items) if !items.is_empty() => {
            for (i, v) in items.into_iter().enumerate() {
                flatten_into(format!("{path}[{i}]"), v, out);
            }
        }
        leaf => {
            out.insert(path, leaf);
        }
    }
}

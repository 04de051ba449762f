//! The scenario file: what a user writes to describe one tillage simulation (SPEC §1, §5, §6, §8).
//!
//! A scenario is TOML. Parsing rejects unknown keys and wrong types (serde `deny_unknown_fields`);
//! [`Scenario::validate`] then checks every value against its allowed range and collects *all*
//! problems, each naming the dotted field, the value and the allowed range, so that a user fixes a
//! file in one pass. Units are SI throughout (m, kg, s, Pa, J/m², J/m³, rad/s).

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

/// One problem with one field.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldError {
    /// Dotted path of the field, e.g. `interactions.soil-soil.restitution`.
    pub field: String,
    /// The offending value as written.
    pub value: String,
    /// What is allowed, e.g. `(0, 1]`.
    pub allowed: String,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {}: allowed {}",
            self.field, self.value, self.allowed
        )
    }
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML is malformed, has an unknown key or a value of the wrong type.
    #[error("{origin}: {message}")]
    Parse { origin: String, message: String },
    /// Values out of their allowed ranges (all of them, in file order of discovery).
    #[error("{origin}: {} invalid field(s):\n  {}", .errors.len(), .errors.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n  "))]
    Invalid {
        origin: String,
        errors: Vec<FieldError>,
    },
}

/// A complete scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used in output file names.
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Seed of every random stream of the run (bed insertion, size distribution).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Worker threads; results are identical for the same thread count.
    #[serde(default = "default_threads")]
    pub threads: usize,
    pub time: TimeSpec,
    /// Gravity vector, m/s².
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// Materials by name.
    pub materials: BTreeMap<String, MaterialSpec>,
    /// Interactions by material pair, keyed `"a-b"` (order free; each unordered pair once).
    pub interactions: BTreeMap<String, InteractionSpec>,
    pub bin: BinSpec,
    /// The soil bed (made by insertion and settling, or loaded from a saved bed).
    #[serde(default)]
    pub bed: Option<BedSpec>,
    /// Explicitly placed particles (drop, collision, incline tests), in addition to or instead of a bed.
    #[serde(default)]
    pub particles: Vec<ParticleSpec>,
    /// A CSV file of more particles, read when the scenario is loaded (a relative path is taken
    /// from the scenario file's folder, as are `bed.file` and STL tools' `file`). A header row names the columns, in any order:
    /// `x,y,z,radius,material` (m, m, m, m, material name) are required, `vx,vy,vz` (m/s) and
    /// `wx,wy,wz` (rad/s) optional (0 when absent). Each row is checked as a `[[particles]]`
    /// entry; errors name the file's line.
    #[serde(default)]
    pub particles_file: Option<String>,
    /// The particles read from `particles_file` (not written back: the file is the record).
    #[serde(skip)]
    pub file_particles: Vec<ParticleSpec>,
    /// Tools (moving geometry).
    #[serde(default)]
    pub tools: Vec<ToolSpec>,
    #[serde(default)]
    pub zones: ZonesSpec,
    #[serde(default)]
    pub sensors: SensorsSpec,
    #[serde(default)]
    pub output: OutputSpec,
    #[serde(default)]
    pub safety: SafetySpec,
    #[serde(default)]
    pub performance: PerformanceSpec,
}

fn default_seed() -> u64 {
    1
}
fn default_threads() -> usize {
    1
}
fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// Time stepping and output cadence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Time step as a fraction of the Rayleigh step of the smallest particle, (0, 1] (paper: 0.05).
    pub step_fraction: f64,
    /// Simulated duration, s.
    pub duration: f64,
    /// Interval between saved time-series rows and frames, s (paper: 0.05).
    pub save_interval: f64,
    /// Interval between checkpoints, s (default: only at the end).
    #[serde(default)]
    pub checkpoint_interval: Option<f64>,
    /// Time the bed relaxes under the run's own contact law, alone and at a step of at most
    /// 5 % of the Rayleigh step, before t = 0 (s); 0 = none. Default 0.03 s (see
    /// `tilth_study::relax`).
    #[serde(default = "default_relax_time")]
    pub relax_time: f64,
    /// Speed (m/s) of the random velocities, seeded by `seed`, that the bed's particles start
    /// the relaxation with; 0 = none. Runs that load one saved bed (`bed.file`, a campaign's
    /// shared bed) with different seeds are then real replicates: the relaxation settles each
    /// into its own state of the same bed. Default 0.01 m/s, well below the tool's speeds
    /// (≈ 0.6–3.9 m/s); ignored when `relax_time` is 0.
    #[serde(default = "default_relax_jitter")]
    pub relax_jitter: f64,
}

fn default_relax_time() -> f64 {
    0.03
}

fn default_relax_jitter() -> f64 {
    0.01
}

/// A bulk material (SPEC §2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Solid density ρ, kg/m³.
    pub density: f64,
    /// Poisson's ratio ν.
    pub poisson: f64,
    /// Shear modulus G, Pa.
    pub shear_modulus: f64,
}

/// Normal elastic sub-model of an interaction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NormalKind {
    #[default]
    Hertz,
    Jkr,
}

/// JKR variant (SPEC §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JkrVariantSpec {
    #[default]
    Edem,
    Hysteretic,
}

/// Contact-area definition of linear cohesion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CohesionAreaSpec {
    #[default]
    V1,
    V2,
}

/// Rolling-resistance sub-model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RollingSpec {
    None,
    #[default]
    Cdt,
}

/// The interaction of one material pair (SPEC §2 Table 2, §3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionSpec {
    /// Coefficient of restitution e, (0, 1].
    pub restitution: f64,
    /// Coefficient of static friction μs, ≥ 0.
    pub static_friction: f64,
    /// Coefficient of rolling friction μr, ≥ 0.
    pub rolling_friction: f64,
    #[serde(default)]
    pub normal: NormalKind,
    /// JKR surface energy γ, J/m² (with `normal = "jkr"`).
    #[serde(default)]
    pub surface_energy: Option<f64>,
    #[serde(default)]
    pub jkr_variant: JkrVariantSpec,
    /// Linear cohesion energy density k, J/m³ (absent: no linear cohesion).
    #[serde(default)]
    pub cohesion_energy_density: Option<f64>,
    #[serde(default)]
    pub cohesion_area: CohesionAreaSpec,
    #[serde(default)]
    pub rolling: RollingSpec,
}

/// The soil bin and the simulation domain around it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BinSpec {
    /// Inner size of the bin (x length, y width, z wall height), m.
    pub size: [f64; 3],
    /// Material of the floor and walls.
    pub material: String,
    /// Height of the simulation domain above the floor, m (room for the tool and thrown soil);
    /// particles above it stop the run with a diagnosis. Default: 4 × the bin height.
    #[serde(default)]
    pub domain_height: Option<f64>,
    /// Axes (`"x"`, `"y"`) that are periodic instead of walled: a slice of the bin one or two rotor
    /// units wide, periodic across the rotor axis, is the natural reduced model (SPEC §4).
    #[serde(default)]
    pub periodic: Vec<String>,
}

/// Particle radius: fixed or a seeded distribution.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RadiusSpec {
    /// One radius, m.
    Fixed(f64),
    /// A distribution, m.
    Distribution(RadiusDistribution),
}

/// A radius distribution, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "lowercase", deny_unknown_fields)]
pub enum RadiusDistribution {
    Uniform {
        min: f64,
        max: f64,
    },
    Normal {
        mean: f64,
        std_dev: f64,
        min: f64,
        max: f64,
    },
}

impl RadiusSpec {
    /// Smallest radius that can occur, m (sets the Rayleigh step).
    pub fn min_radius(&self) -> f64 {
        match *self {
            RadiusSpec::Fixed(r) => r,
            RadiusSpec::Distribution(RadiusDistribution::Uniform { min, .. }) => min,
            RadiusSpec::Distribution(RadiusDistribution::Normal { min, .. }) => min,
        }
    }

    /// Largest radius that can occur, m.
    pub fn max_radius(&self) -> f64 {
        match *self {
            RadiusSpec::Fixed(r) => r,
            RadiusSpec::Distribution(RadiusDistribution::Uniform { max, .. }) => max,
            RadiusSpec::Distribution(RadiusDistribution::Normal { max, .. }) => max,
        }
    }
}

/// The soil bed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BedSpec {
    pub material: String,
    pub radius: RadiusSpec,
    /// Target bulk density, kg/m³ (paper: 1150): of the bed's interior, as a cutting ring
    /// samples it (`tilth_study::bed::BedReport::interior_bulk_density`).
    pub bulk_density: f64,
    /// Bed height after trimming, m (paper: 0.2).
    pub height: f64,
    /// A saved bed to start from instead of making one (`tilth bed make`).
    #[serde(default)]
    pub file: Option<String>,
    /// Settling time under gravity after insertion, s.
    #[serde(default = "default_settle_time")]
    pub settle_time: f64,
    /// Consolidate the settled pack under the scenario's own contact laws before trimming, so
    /// that the bed's bulk density is that of the soil the run tills (a JKR soil sinks several
    /// per cent when its cohesion switches on); needed for the compaction lid. A consolidated
    /// bed is packed at radii shrunk by half the soil law's overlap at rest, so that it does
    /// not pull away from the walls. Default true.
    #[serde(default = "default_true")]
    pub consolidate: bool,
}

fn default_true() -> bool {
    true
}

fn default_settle_time() -> f64 {
    0.3
}

/// One explicitly placed particle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Centre, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    #[serde(default)]
    pub angular_velocity: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    pub material: String,
}

/// What a tool is made of.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ToolShape {
    /// The built-in parametric rotary tillage part (SPEC §4); `params` overrides its defaults.
    RotaryTiller {
        #[serde(default)]
        params: toml::Table,
    },
    /// A triangle mesh from an STL file (ASCII or binary), scaled by `scale` (e.g. 0.001 for mm).
    Stl {
        file: String,
        #[serde(default = "one")]
        scale: f64,
    },
    /// A flat rectangular plate centred on the tool origin, normal along +z before rotation, m.
    Plate { length: f64, width: f64 },
    /// A closed box centred on the tool origin, m.
    Box { size: [f64; 3] },
}

fn one() -> f64 {
    1.0
}

/// A moving tool. (Unknown keys are refused by the flattened [`ToolShape`] variant: serde's
/// `deny_unknown_fields` cannot sit on a struct with a flattened field.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ToolSpec {
    pub name: String,
    pub material: String,
    /// World position of the tool frame's origin at t = 0 (for the rotary tiller: the rotor centre), m.
    pub position: [f64; 3],
    #[serde(flatten)]
    pub shape: ToolShape,
    /// Motion schedule; segments superpose (SPEC §4).
    #[serde(default)]
    pub motion: Vec<MotionSegmentSpec>,
}

/// One segment of a motion schedule, active for start ≤ t < end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSegmentSpec {
    /// s
    pub start: f64,
    /// s
    pub end: f64,
    /// Linear velocity, m/s.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Angular speed about `axis`, rad/s (right-hand rule).
    #[serde(default)]
    pub angular_velocity: f64,
    /// Rotation axis direction (normalised on use).
    #[serde(default = "default_axis")]
    pub axis: [f64; 3],
    /// A point of the rotation axis in the tool frame, m (travels with the translation).
    #[serde(default)]
    pub axis_point: [f64; 3],
    /// Parts that follow a rotation (rotary tiller default: `["shaft", "holders", "blades"]`;
    /// translations move every part).
    #[serde(default)]
    pub parts: Option<Vec<String>>,
}

fn default_axis() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// Zones of origin and occupancy (SPEC §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZonesSpec {
    /// `"paper"`: left half of the bin (y ≥ mid-width), 3 layers × 3 slices along x, S1..S9;
    /// `"none"`: no grid (boxes only).
    #[serde(default = "default_layout")]
    pub layout: String,
    /// Extra zones as boxes (must not overlap each other or the grid).
    #[serde(default, rename = "box")]
    pub boxes: Vec<ZoneBoxSpec>,
}

impl Default for ZonesSpec {
    fn default() -> Self {
        ZonesSpec {
            layout: default_layout(),
            boxes: Vec::new(),
        }
    }
}

fn default_layout() -> String {
    "paper".to_string()
}

/// An axis-aligned zone box, m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZoneBoxSpec {
    pub name: String,
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// Sensor settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSpec {
    /// Shell distance d for `shell_mass`: particles whose surface is within d of the tool, m.
    #[serde(default = "default_shell")]
    pub shell_distance: f64,
    /// Interval between sensor readings (time-series rows: adhered masses, zones, loads), s, in
    /// (0, duration]; independent of the frames (`time.save_interval`), which always come with
    /// a reading, at the multiple of this interval nearest to the save interval. Default: the
    /// save interval.
    #[serde(default)]
    pub interval: Option<f64>,
    /// How the run's response (`summary.json` `responses`) is read from the readings.
    #[serde(default)]
    pub response: ResponseSpec,
}

impl Default for SensorsSpec {
    fn default() -> Self {
        SensorsSpec {
            shell_distance: default_shell(),
            interval: None,
            response: ResponseSpec::default(),
        }
    }
}

/// When the adhered-soil response is read (ISSUE 14): what a balance would weigh on the tool
/// once it is lifted and stopped and the soil on it no longer moves.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResponseSpec {
    /// `end` (the last reading), `final_mean` (the mean of the readings in the last `window`),
    /// or `at_rest`: the run stops, and the response is read, once the tools have stopped and
    /// the soil on and around them (adhered and airborne clusters) has moved slower than
    /// `rest_speed` for `rest_time`; if that does not happen by `time.duration`, the last
    /// reading is taken and the summary says it was not at rest. Default `end`.
    #[serde(default)]
    pub rule: ResponseRule,
    /// Final window (s) of `final_mean`, and over which the drift of the adhered mass is
    /// reported for every rule, > 0. Default 0.05 s.
    #[serde(default = "default_response_window")]
    pub window: f64,
    /// RMS speed (m/s) of the adhered and airborne soil below which it counts as at rest, > 0.
    /// Default 0.01 m/s.
    #[serde(default = "default_rest_speed")]
    pub rest_speed: f64,
    /// Time (s) the soil must stay at rest before `at_rest` reads the response, ≥ 0.
    /// Default 0.05 s.
    #[serde(default = "default_rest_time")]
    pub rest_time: f64,
}

impl Default for ResponseSpec {
    fn default() -> Self {
        ResponseSpec {
            rule: ResponseRule::End,
            window: default_response_window(),
            rest_speed: default_rest_speed(),
            rest_time: default_rest_time(),
        }
    }
}

/// See [`ResponseSpec::rule`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseRule {
    #[default]
    End,
    FinalMean,
    AtRest,
}

fn default_response_window() -> f64 {
    0.05
}
fn default_rest_speed() -> f64 {
    0.01
}
fn default_rest_time() -> f64 {
    0.05
}

fn default_shell() -> f64 {
    0.002
}

/// Output settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write VTK XML frames and a `.pvd` collection at every save time.
    #[serde(default = "yes")]
    pub vtk: bool,
    /// Times (s) of side-view PNG pictures (paper Fig. 7/8: 0.2, 0.7, 1.2, 1.4, 2.25, 3.5).
    #[serde(default)]
    pub pictures: Vec<f64>,
    /// A slab of particle coordinates exported to CSV at the picture times (the paper's Geometry
    /// Bin, 500 × 60 × 800 mm), m.
    #[serde(default)]
    pub slab: Option<ZoneBoxSpec>,
    /// Write `pictures/side_view.gif`, an animated side view of the soil and the tool with a
    /// frame at every save time (frames kept as `pictures/animation/side_NNNNNN.png`).
    #[serde(default = "yes")]
    pub animation: bool,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            vtk: true,
            pictures: Vec::new(),
            slab: None,
            animation: true,
        }
    }
}

fn yes() -> bool {
    true
}

/// Blow-up guards (SPEC §8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    /// Largest allowed particle–particle and particle–wall overlap as a fraction of the smaller
    /// radius, in (0, 2).
    #[serde(default = "default_overlap")]
    pub max_overlap_fraction: f64,
    /// Largest allowed particle–tool overlap as a fraction of the particle radius, in (0, 1].
    #[serde(default = "default_geometry_overlap")]
    pub max_geometry_overlap_fraction: f64,
}

impl Default for SafetySpec {
    fn default() -> Self {
        SafetySpec {
            max_overlap_fraction: default_overlap(),
            max_geometry_overlap_fraction: default_geometry_overlap(),
        }
    }
}

/// Settings that change only how fast a run goes, not what it computes (beyond round-off).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerformanceSpec {
    /// Verlet skin of the particle neighbour list (m), in (0, 2 R_max]. The list is rebuilt when
    /// any particle has moved half of it. Default: 0.1 × the largest particle diameter.
    #[serde(default)]
    pub skin: Option<f64>,
    /// Skin of the particle–tool candidate list (m), in (0, 0.1]. Candidates are rebuilt when
    /// the tool or a particle may have moved one into reach. Default: 2.5 × the particle skin.
    #[serde(default)]
    pub body_skin: Option<f64>,
    /// Let quiescent particles sleep (`tilth_dem::Sleep`): an approximation, off when absent.
    /// `sleep = {}` takes the defaults.
    #[serde(default)]
    pub sleep: Option<SleepSpec>,
    /// Engine backend: "cpu" (default) or "gpu" (`tilth_dem_gpu::GpuWorld`, issue 15). The GPU
    /// backend runs the bed's settling, the relaxation before tillage and the tillage run with
    /// its tools; what it cannot run (sleeping particles, the lid that presses a bed) stays on
    /// the CPU, and the run log says why.
    #[serde(default, skip_serializing_if = "Backend::is_cpu")]
    pub backend: Backend,
}

/// Which engine runs the steps (`[performance] backend`; `--backend` on the command line).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// The CPU engine, `tilth_dem::World`.
    #[default]
    Cpu,
    /// The GPU engine, `tilth_dem_gpu::GpuWorld` (adapter by `WGPU_BACKEND`, Vulkan by default).
    Gpu,
}

impl Backend {
    /// The default backend (a scenario file that says nothing means it).
    pub fn is_cpu(&self) -> bool {
        *self == Backend::Cpu
    }

    /// The name as a scenario spells it.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
        }
    }

    /// `cpu` or `gpu`; anything else is an error naming the allowed values.
    pub fn parse(s: &str) -> Result<Backend, String> {
        match s {
            "cpu" => Ok(Backend::Cpu),
            "gpu" => Ok(Backend::Gpu),
            other => Err(format!(
                "backend = {other:?} is not allowed; use cpu or gpu"
            )),
        }
    }
}

/// Sleeping particles: slower than `speed` for `steps` steps, their contacts carrying their
/// weight (to `balance`), and not near a moving tool; a sleeper wakes when a fast neighbour or a
/// moving tool comes near or its contact force changes by `force_change` × its weight. A CPU
/// speed-up: on the GPU backend every particle is stepped (the exact engine).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SleepSpec {
    /// Speed below which a particle is quiet (m/s), in (0, 0.1]. Default 0.002: above the creep
    /// of a loaded bed under the CDT rolling clamp (≈ 3e-4 m/s at 5 % of the Rayleigh step),
    /// far below the tool's speeds (0.6–3.9 m/s).
    #[serde(default = "default_sleep_speed")]
    pub speed: f64,
    /// Quiet steps before a particle sleeps, in [1, 10⁶]. Default 200 (≈ 6 ms at 5 % Δt_R).
    #[serde(default = "default_sleep_steps")]
    pub steps: u32,
    /// Change of a sleeper's contact force, in units of its weight m|g|, that wakes it, in
    /// (0, 1000]. Default 0.5: a bond loaded by half a particle's weight (≈ 2.5 mN for the
    /// paper's 4 mm soil, 0.3 % of a JKR bond's pull-off force) wakes its anchor.
    #[serde(default = "tilth_dem::default_force_change")]
    pub force_change: f64,
    /// Net force, in units of the particle's weight, below which a slow particle counts as
    /// quiet, in (0, 1]. Default 0.05: a particle is not frozen in mid-oscillation.
    #[serde(
        default = "tilth_dem::default_balance",
        skip_serializing_if = "is_default_balance"
    )]
    pub balance: f64,
    /// Sleep only once every tool has stopped (the end of the last `tools.motion`): until then
    /// the run is the exact engine's, bit for bit. Default false (sleep from t = 0).
    #[serde(default, skip_serializing_if = "is_false")]
    pub after_motion: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// Left out of the canonical scenario at its default, so that runs recorded before the field
/// existed resume.
fn is_default_balance(b: &f64) -> bool {
    *b == tilth_dem::default_balance()
}

fn default_sleep_speed() -> f64 {
    0.002
}
fn default_sleep_steps() -> u32 {
    200
}

/// 1.5: the paper's soil is soft (G = 1 MPa) and strongly cohesive. JKR contacts rest at
/// 0.1–0.3 R, and a tool cutting the bonded bed loads force chains to overlaps of 0.5–1 R at
/// any time step (measured at 2.5, 5 and 10 % of the Rayleigh step): that is the physics of
/// these parameters, which EDEM runs without a guard. The bound stops what is no longer a
/// contact at all — centres closing to within half a radius — and `max_overlap_ratio` in the
/// time series shows the level reached. Overlaps above 0.5 R are reported as a warning.
fn default_overlap() -> f64 {
    1.5
}

/// 1.0: at an overlap of one radius the particle's centre reaches the tool surface; past it a
/// thin part (a blade) pushes the particle through instead of back.
fn default_geometry_overlap() -> f64 {
    1.0
}

impl Scenario {
    /// Parse and validate. `origin` names the source in messages (a path or `built-in NAME`).
    /// Relative file paths are taken from the working directory.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        Self::from_toml_str_in(text, origin, None)
    }

    /// Read, parse and validate a scenario file; its relative file paths (`particles_file`,
    /// `bed.file`, STL tools' `file`) are taken from its folder.
    pub fn from_file(path: &std::path::Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Parse {
            origin: path.display().to_string(),
            message: format!("cannot be read: {e}"),
        })?;
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => std::path::Path::new("."),
        };
        Self::from_toml_str_in(&text, &path.display().to_string(), Some(folder))
    }

    /// [`Scenario::from_toml_str`] with relative file paths taken from the folder `base` (they
    /// are made absolute in the scenario).
    pub fn from_toml_str_in(
        text: &str,
        origin: &str,
        base: Option<&std::path::Path>,
    ) -> Result<Scenario, ScenarioError> {
        let mut scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        if let Some(base) = base {
            crate::rundir::resolve_relative_paths(&mut scenario, base);
        }
        if let Some(file) = &scenario.particles_file {
            scenario.file_particles =
                read_particles_csv(std::path::Path::new(file)).map_err(|(value, allowed)| {
                    ScenarioError::Invalid {
                        origin: origin.to_string(),
                        errors: vec![FieldError {
                            field: "particles_file".into(),
                            value,
                            allowed,
                        }],
                    }
                })?;
        }
        let errors = scenario.validate();
        if errors.is_empty() {
            Ok(scenario)
        } else {
            Err(ScenarioError::Invalid {
                origin: origin.to_string(),
                errors,
            })
        }
    }

    /// Every range problem in the scenario (empty when valid).
    pub fn validate(&self) -> Vec<FieldError> {
        crate::validate::scenario(self)
    }

    /// The interaction key (`"a-b"` or `"b-a"`) and spec of materials `a` and `b`, if any.
    pub fn interaction_between(&self, a: &str, b: &str) -> Option<(&String, &InteractionSpec)> {
        self.interactions.iter().find(|(k, _)| {
            Scenario::interaction_pair(k).is_some_and(|(x, y)| (x, y) == (a, b) || (x, y) == (b, a))
        })
    }

    /// Names of the two materials of an interaction key `"a-b"`, if well formed.
    pub fn interaction_pair(key: &str) -> Option<(&str, &str)> {
        let (a, b) = key.split_once('-')?;
        (!a.is_empty() && !b.is_empty()).then_some((a, b))
    }
}

/// Particles from a CSV file (see [`Scenario::particles_file`]); an error is (value, allowed)
/// for the field `particles_file`, naming the file, line and column.
pub fn read_particles_csv(path: &std::path::Path) -> Result<Vec<ParticleSpec>, (String, String)> {
    let name = path.display().to_string();
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| (name.clone(), format!("a readable CSV file ({e})")))?;
    let header: Vec<String> = rd
        .headers()
        .map_err(|e| (name.clone(), format!("a CSV header row ({e})")))?
        .iter()
        .map(str::to_string)
        .collect();
    const KNOWN: [&str; 11] = [
        "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "radius", "material",
    ];
    if let Some((i, dup)) = header
        .iter()
        .enumerate()
        .find(|(i, h)| header[..*i].contains(h))
    {
        return Err((
            format!("{name}: header column {} `{dup}`", i + 1),
            "each column once (it is also column ".to_string()
                + &(header.iter().position(|h| h == dup).unwrap_or(0) + 1).to_string()
                + ")",
        ));
    }
    if let Some(bad) = header.iter().find(|h| !KNOWN.contains(&h.as_str())) {
        return Err((
            format!("{name}: column `{bad}`"),
            format!("columns among {}", KNOWN.join(",")),
        ));
    }
    let col = |k: &str| header.iter().position(|h| h == k);
    for k in ["x", "y", "z", "radius", "material"] {
        if col(k).is_none() {
            return Err((
                format!("{name}: header {}", header.join(",")),
                format!("a column `{k}` (required: x,y,z,radius,material)"),
            ));
        }
    }
    let mut out = Vec::new();
    for (i, rec) in rd.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| (format!("{name} line {line}"), format!("a CSV row ({e})")))?;
        let num = |k: &str| -> Result<f64, (String, String)> {
            match col(k) {
                None => Ok(0.0),
                Some(c) => {
                    let t = rec.get(c).unwrap_or("");
                    t.parse::<f64>().map_err(|_| {
                        (
                            format!("{name} line {line} column {k}: `{t}`"),
                            "a number (SI units: m, m/s, rad/s)".into(),
                        )
                    })
                }
            }
        };
        out.push(ParticleSpec {
            position: [num("x")?, num("y")?, num("z")?],
            velocity: [num("vx")?, num("vy")?, num("vz")?],
            angular_velocity: [num("wx")?, num("wy")?, num("wz")?],
            radius: num("radius")?,
            material: rec
                .get(col("material").expect("checked"))
                .unwrap_or("")
                .to_string(),
        });
    }
    Ok(out)
}

//! The soil bed (SPEC §5): fill the bin to a target bulk density by random non-overlapping
//! insertion, settle under gravity, consolidate under the soil's own contact law, press with a
//! compaction lid if needed, trim to the bed height, report what was achieved, and save the bed
//! so that many runs start from one bed with their own contact parameters.
//!
//! Making a bed at a looseness s ([`settle`] for s = μ ≤ 1):
//! 1. particles are inserted on a loose jittered lattice (spacing 2.2 R_max, no overlaps by
//!    construction) filling the bin from the floor up, with a mass of
//!    1.08 · max(φ_target, 0.645 · g) · ρ_s · L_x · L_y · h (g below), so that the settled pack
//!    overfills the bed height even at the densest settling;
//! 2. the pack settles under gravity with a *packing* law ([`Packing`]) — Hertz, e = 0.3,
//!    sliding friction μ = min(s, 1), rolling friction μr = 0.15 · max(s − 1, 0), no cohesion —
//!    between bed particles (frictionless against the bin's floor and walls), for at
//!    least half of `settle_time` and then until its kinetic energy per particle falls below
//!    that of a fall through 1 % of a radius (at rest), for at most [`SETTLE_TIME_CAP`] ×
//!    `settle_time` (a warning if it is not at rest by then). When the bed is consolidated,
//!    each particle packs at a radius smaller than its own by half the overlap at rest of the
//!    soil's own law, R − δ₀/2 ([`PackingRadius`]; δ₀ ≈ 0.12 R for the default soil), so that
//!    at its own radius every contact of the pack already holds that overlap; g = (R/r_pack)³
//!    of the largest particle;
//! 3. unless `bed.consolidate = false`, the pack is *consolidated*: integrated at its own radii
//!    under the scenario's own contact laws (JKR cohesion and all) until at rest again
//!    ([`consolidation`]). This is the state a run starts from. Packed at its own radii, a
//!    cohesive soil pulls every contact in to its rest overlap, the pack sinks by several per
//!    cent (≈ 8 % denser than reported on a 100 × 100 mm column) and, in a walled bin, pulls
//!    away from the walls: ≈ 5 % each way, gaps of 16.6 and 3.6 mm in the default bin, an
//!    interior of 1317 kg/m³ for a bin average of 1150.1. Packed at r_pack it stays against the
//!    walls (gap 0.0 mm measured in a 200 × 120 mm bin);
//! 4. particles whose centre lies above the bed height are removed (the paper levelled the bin
//!    with a roller), and the bed is measured: the interior (cutting-ring) bulk density
//!    ([`BedReport::interior_bulk_density`], clear of the walls, floor and top), the bin average
//!    ρ_b = m / (L_x L_y h) (kg/m³) and solid fraction φ = V_s / (L_x L_y h), the coordination
//!    number and the widest gap between the bed and a side wall.
//!
//! Hitting the target bulk density ([`make`] with [`SettleFriction::Auto`]): what is calibrated
//! is the interior bulk density, the soil the tools cut (as a cutting ring in the soil bin
//! measures it); the bin average also counts the looser layer against the walls. Its solid
//! fraction falls monotonically with the looseness of the settling (frictionless spheres pack
//! densely, φ ≈ 0.64; μ ≳ 0.5 gives random loose packing, φ ≈ 0.58–0.60; rolling friction
//! loosens further, φ ≈ 0.53 at μ = 1, μr = 0.1 — at the packing radii) and consolidation
//! keeps that order. So s is calibrated on a *trial column* ([`trial_column`]: the bed's height,
//! periodic 12 particle diameters square where the bin's interior is clear of its walls) by
//! bracketing and false position (Illinois) on φ(s) − φ_target, all trials with the same seed;
//! the full bed is then made with that s. If the full bed misses the target by more than
//! [`DENSITY_TOLERANCE`], a corrective step shifts the trial target by the measured full-bed −
//! trial offset, re-reads s from the trial curve and re-makes the bed; a second one, if
//! needed, interpolates between the two full beds when they bracket the target (the closest
//! bed is kept). Frictional consolidated packs scatter: two 5,000-particle trial columns of the
//! default soil at μ = 1 that differ only in their width by 0.07 mm (so in the insertion) gave
//! φ = 0.605 and 0.630; the corrective steps are what make the full bed hit the target then.
//! For a bin whose footprint is small (trial column ≥ 1/4 of it), the trials are made in the
//! bin itself and the best one is the bed. A target looser than s = [`MAX_LOOSENESS`] gives is
//! an error naming `bed.bulk_density` and the achievable range. A target denser than
//! frictionless settling gives is pressed with the compaction lid, its height calibrated the
//! same way ([`lid`]); one out of the lid's reach is an error too.
//!
//! A bed is saved as JSON with the positions and radii at full precision (round-trip exact), so
//! a run that loads it starts from bit-identical positions.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tilth_dem::world::Other;
use tilth_dem::{DVec3, DemError, Diagnosis, Particles, SizeDistribution, World};

pub mod consolidation;
pub mod lid;
pub mod progress;

pub use lid::Compaction;

use crate::build;
use crate::scenario::{
    BedSpec, InteractionSpec, NormalKind, RadiusDistribution, RadiusSpec, RollingSpec, Scenario,
};

/// A settled bed: particle centres (m), radii (m), and how it was made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bed {
    /// Format version of the saved file.
    pub version: u32,
    /// Material name of the bed particles.
    pub material: String,
    /// Inner bin size the bed was made for (m).
    pub bin: [f64; 3],
    /// Periodic axes of the bin when it was made.
    pub periodic: [bool; 3],
    /// Particle centres (m).
    pub positions: Vec<[f64; 3]>,
    /// Particle radii (m).
    pub radii: Vec<f64>,
    pub report: BedReport,
}

/// What a bed achieved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedReport {
    pub particles: usize,
    /// Trim height (m).
    pub height_m: f64,
    /// Target bulk density (kg/m³).
    pub target_bulk_density: f64,
    /// Achieved bin-average bulk density: particle mass / (L_x L_y h) (kg/m³); it counts the
    /// looser layer against the walls, see `interior_bulk_density`.
    pub bulk_density: f64,
    /// Achieved solid fraction: particle volume / (L_x L_y h).
    pub solid_fraction: f64,
    /// Mean number of particle–particle contacts per particle after settling.
    pub coordination_number: f64,
    /// Simulated settling time (s) and steps, consolidation (and pressing) included.
    pub settle_time_s: f64,
    pub settle_steps: u64,
    /// Seed of the insertion.
    pub seed: u64,
    /// Sliding friction of the packing law the bed was settled with (dimensionless). Beds saved
    /// before it was recorded load with 0 (they were settled frictionless).
    #[serde(default)]
    pub settle_friction: f64,
    /// Rolling friction of the packing law (dimensionless; 0 for older beds).
    #[serde(default)]
    pub settle_rolling_friction: f64,
    /// Whether the settled pack was consolidated under the scenario's own contact laws before
    /// trimming (module doc, step 3). Older beds load with `false`.
    #[serde(default)]
    pub consolidated: bool,
    /// Whether `settle_friction` was calibrated to the target ([`SettleFriction::Auto`]) or
    /// given. Older beds load with `false`.
    #[serde(default)]
    pub calibrated: bool,
    /// The settlings tried while calibrating, in order (trial columns and full beds).
    #[serde(default)]
    pub trials: Vec<BedTrial>,
    /// Inner size of the trial column (m), when one was used.
    #[serde(default)]
    pub trial_bin: Option<[f64; 3]>,
    /// Why the bed may not be what was asked for (e.g. the achieved bulk density is outside the
    /// tolerance of the target).
    #[serde(default)]
    pub warnings: Vec<String>,
    /// How the bed was pressed, when settling alone was too loose for the target (older beds
    /// load with `None`).
    #[serde(default)]
    pub compaction: Option<Compaction>,
    /// Bulk density of the bed's interior, as a cutting ring would sample it (kg/m³): particle
    /// volume in the box inset [`INTERIOR_INSET_RADII`] R_max from every side wall (where the
    /// bin is at least [`INTERIOR_MIN_RADII`] R_max across; periodic axes whole) and 2 R_max
    /// from the floor and the trim height, sphere volumes cut exactly at the horizontal faces
    /// and counted by centre across the vertical ones, × ρ_s. The calibrated density
    /// ([`BedReport::calibrated_bulk_density`]). `None` for older beds.
    #[serde(default)]
    pub interior_bulk_density: Option<f64>,
    /// Widest gap between a side wall and the bed (m): for each walled side, the distance from
    /// the wall to the nearest particle surface in the bed's middle third of height.
    #[serde(default)]
    pub wall_gap_m: Option<f64>,
}

/// The interior region of [`BedReport::interior_bulk_density`] keeps this many R_max from the
/// side walls.
pub const INTERIOR_INSET_RADII: f64 = 8.0;

/// A wall gap wider than this (m) is warned about: the bed has pulled away from the walls.
const WALL_GAP_WARNING: f64 = 0.004;

/// A walled axis is inset only where the bin is at least this many R_max across.
pub const INTERIOR_MIN_RADII: f64 = 30.0;

impl BedReport {
    /// The bulk density the calibration hits and a run's soil has (kg/m³): the interior
    /// (cutting-ring) one, [`BedReport::interior_bulk_density`], where measured; the bin
    /// average for older beds.
    pub fn calibrated_bulk_density(&self) -> f64 {
        self.interior_bulk_density.unwrap_or(self.bulk_density)
    }

    /// The solid fraction of [`BedReport::calibrated_bulk_density`].
    pub fn calibrated_solid_fraction(&self) -> f64 {
        if self.bulk_density > 0.0 {
            self.solid_fraction * self.calibrated_bulk_density() / self.bulk_density
        } else {
            self.solid_fraction
        }
    }

    /// What density the bed achieved, for logs: e.g. "interior (cutting-ring) bulk density
    /// 1150.3 kg/m³ (target 1150.0, +0.03 %), solid fraction 0.6218, bin average 1139.0 kg/m³,
    /// wall gap up to 0.0 mm".
    pub fn density_text(&self) -> String {
        let e = 100.0 * relative_error(self);
        match self.interior_bulk_density {
            Some(d) => format!(
                "interior (cutting-ring) bulk density {d:.1} kg/m³ (target {:.1}, {e:+.2} %), \
                 solid fraction {:.4}, bin average {:.1} kg/m³, wall gap up to {:.1} mm",
                self.target_bulk_density,
                self.calibrated_solid_fraction(),
                self.bulk_density,
                1e3 * self.wall_gap_m.unwrap_or(0.0)
            ),
            None => format!(
                "bulk density {:.1} kg/m³ (target {:.1}, {e:+.2} %), solid fraction {:.4}",
                self.bulk_density, self.target_bulk_density, self.solid_fraction
            ),
        }
    }

    /// How the bed was packed, for logs: e.g. "settle friction 1.0000, rolling friction 0.0311,
    /// consolidated (calibrated)".
    pub fn packing_text(&self) -> String {
        let mut t = packing_text(self.settle_friction, self.settle_rolling_friction);
        if self.consolidated {
            t.push_str(", consolidated");
        }
        if let Some(c) = &self.compaction {
            t.push_str(&format!(
                ", pressed by the lid to {:.4} m (peak {:.0} Pa)",
                c.lid_height_m, c.peak_pressure_pa
            ));
        }
        if self.calibrated {
            t.push_str(" (calibrated)");
        }
        t
    }
}

impl BedTrial {
    /// How the trial was packed, for logs.
    pub fn packing_text(&self) -> String {
        let mut t = packing_text(self.settle_friction, self.settle_rolling_friction);
        if let Some(h) = self.lid_height_m {
            t.push_str(&format!(", lid to {h:.4} m"));
        }
        t
    }
}

fn packing_text(friction: f64, rolling: f64) -> String {
    if rolling > 0.0 {
        format!("settle friction {friction:.4}, rolling friction {rolling:.4}")
    } else {
        format!("settle friction {friction:.4}")
    }
}

/// One settling tried while calibrating the settle friction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedTrial {
    /// `"trial"` (trial column), `"bin"` (the bin itself, as trial or as the bed).
    pub kind: String,
    /// Sliding friction of the packing law (dimensionless).
    pub settle_friction: f64,
    /// Rolling friction of the packing law (dimensionless).
    #[serde(default)]
    pub settle_rolling_friction: f64,
    /// Particles after trimming.
    pub particles: usize,
    /// Achieved solid fraction.
    pub solid_fraction: f64,
    /// Achieved bulk density, bin average (kg/m³).
    pub bulk_density: f64,
    /// Achieved interior (cutting-ring) bulk density (kg/m³), the calibrated one
    /// ([`BedReport::interior_bulk_density`]); `None` in older records.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interior_bulk_density: Option<f64>,
    /// Lowest position of the compaction lid (m), for a pressed trial.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lid_height_m: Option<f64>,
}

/// Why a bed could not be made or loaded.
#[derive(Debug, thiserror::Error)]
pub enum BedError {
    #[error("bed: {0}")]
    Engine(#[from] DemError),
    #[error("bed settling stopped: {0}")]
    Diagnosis(#[from] Diagnosis),
    /// The engine backend failed (e.g. no GPU adapter for `backend = "gpu"`).
    #[error("bed: {0}")]
    Backend(String),
    #[error("bed: {0}")]
    Invalid(String),
    /// The target bulk density cannot be reached in this bin.
    #[error(
        "bed.bulk_density = {target:.1} kg/m³ cannot be reached in this bin: {how} gives \
         {lo:.1} to {hi:.1} kg/m³ (measured on {on}){hint}"
    )]
    Unreachable {
        /// Target bulk density (kg/m³).
        target: f64,
        /// Loosest and densest bulk density measured (kg/m³).
        lo: f64,
        hi: f64,
        /// What spans the range, e.g. "settling (sliding friction 0 to 1, then rolling friction
        /// 0 to 0.3)".
        how: String,
        /// What the range was measured on ("a trial column …" or "the bin").
        on: String,
        hint: String,
    },
    /// The target is denser than the densest bed: frictionless settling and consolidation,
    /// and the compaction lid did not press it denser.
    #[error(
        "bed.bulk_density = {target:.1} kg/m³ cannot be reached in this bin: the densest bed, \
         settled frictionless and consolidated, has {densest:.1} kg/m³, and pressed with the \
         compaction lid down to {lid_height_m:.4} m (bed.height + R_max, peak pressure \
         {peak_pressure_pa:.0} Pa) it has {pressed:.1} kg/m³ once the lid has lifted (measured \
         on {on}){hint}; allowed: bed.bulk_density <= {densest:.1} kg/m³"
    )]
    TooDense {
        /// Target bulk density (kg/m³).
        target: f64,
        /// Frictionless settled and consolidated bulk density (kg/m³).
        densest: f64,
        /// Bulk density after the lowest lid (kg/m³).
        pressed: f64,
        /// The lowest lid (m).
        lid_height_m: f64,
        /// Its peak mean pressure (Pa).
        peak_pressure_pa: f64,
        on: String,
        hint: String,
    },
    #[error("bed file {path}: {message}")]
    File { path: String, message: String },
}

impl From<tilth_dem::EngineError> for BedError {
    fn from(e: tilth_dem::EngineError) -> Self {
        match e {
            tilth_dem::EngineError::Diagnosis(d) => BedError::Diagnosis(d),
            other => BedError::Backend(other.to_string()),
        }
    }
}

fn size_distribution(r: &RadiusSpec) -> SizeDistribution {
    match *r {
        RadiusSpec::Fixed(radius) => SizeDistribution::Fixed { radius },
        RadiusSpec::Distribution(RadiusDistribution::Uniform { min, max }) => {
            SizeDistribution::Uniform { min, max }
        }
        RadiusSpec::Distribution(RadiusDistribution::Normal {
            mean,
            std_dev,
            min,
            max,
        }) => SizeDistribution::Normal {
            mean,
            std: std_dev,
            min,
            max,
        },
    }
}

/// How the friction of the packing law is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SettleFriction {
    /// Calibrated so that the bed reaches `bed.bulk_density` within [`DENSITY_TOLERANCE`].
    Auto,
    /// This friction (dimensionless, ≥ 0); the achieved density is only reported.
    Fixed(f64),
}

impl From<f64> for SettleFriction {
    fn from(mu: f64) -> Self {
        SettleFriction::Fixed(mu)
    }
}

/// Allowed relative deviation of the achieved bulk density from the target (1.5 %).
pub const DENSITY_TOLERANCE: f64 = 0.015;

/// Largest settle friction tried (dimensionless): above it a frictional random pack hardly
/// loosens further (random loose packing); looser packs come from rolling friction.
pub const MAX_SETTLE_FRICTION: f64 = 1.0;

/// Rolling friction of the packing law per unit of looseness above 1 (dimensionless).
pub const ROLLING_PER_LOOSENESS: f64 = 0.15;

/// Largest looseness tried: sliding friction 1 and rolling friction 0.15 (φ ≈ 0.5 settled).
pub const MAX_LOOSENESS: f64 = 2.0;

/// Relative deviation at which a trial is accepted (a third of the tolerance, leaving room for
/// the difference between trial column and bin).
const TRIAL_TOLERANCE: f64 = DENSITY_TOLERANCE / 3.0;

/// Settling runs until at rest, for at most this many times `bed.settle_time`.
pub const SETTLE_TIME_CAP: f64 = 3.0;

/// Most settlings while calibrating (trials, not counting the full bed and its correction).
const MAX_TRIALS: usize = 9;

/// Loosenesses tried after the frictionless settling, in turn, until the pack is looser than
/// the target: the solid fraction falls with small friction (φ ≈ 0.64 at μ = 0, ≈ 0.60 at
/// μ ≈ 0.1–0.2), flattens towards random loose packing for μ ≳ 0.5, and falls again with
/// rolling friction.
const BRACKET_LOOSENESS: [f64; 4] = [0.25, 1.0, 1.5, MAX_LOOSENESS];

/// Densest solid fraction the insertion provides for (the fill overfills the bed height by 8 %
/// at this φ).
const FILL_SOLID_FRACTION: f64 = 0.645;

/// Make the bed of `scenario.bed` (its `file` is ignored here), with the settle friction
/// calibrated to the target bulk density ([`SettleFriction::Auto`]) or given
/// (`SettleFriction::Fixed(μ)`, or just `μ`).
pub fn make(scenario: &Scenario, friction: impl Into<SettleFriction>) -> Result<Bed, BedError> {
    let spec = bed_spec(scenario)?;
    match friction.into() {
        SettleFriction::Fixed(mu) => {
            if !(mu.is_finite() && mu >= 0.0) {
                return Err(BedError::Invalid(format!(
                    "settle friction = {mu}: allowed >= 0"
                )));
            }
            let mut bed = settle(scenario, mu)?;
            bed.report.trials = vec![trial_of("bin", &bed)];
            check_tolerance(&mut bed.report);
            Ok(bed)
        }
        SettleFriction::Auto => calibrated(scenario, spec),
    }
}

fn trial_of(kind: &str, bed: &Bed) -> BedTrial {
    BedTrial {
        kind: kind.into(),
        settle_friction: bed.report.settle_friction,
        settle_rolling_friction: bed.report.settle_rolling_friction,
        particles: bed.report.particles,
        solid_fraction: bed.report.solid_fraction,
        bulk_density: bed.report.bulk_density,
        interior_bulk_density: bed.report.interior_bulk_density,
        lid_height_m: None,
    }
}

/// Relative error of the calibrated (interior) bulk density against the target.
fn relative_error(r: &BedReport) -> f64 {
    (r.calibrated_bulk_density() - r.target_bulk_density) / r.target_bulk_density
}

fn check_tolerance(r: &mut BedReport) {
    let e = relative_error(r);
    if e.abs() > DENSITY_TOLERANCE {
        r.warnings.push(format!(
            "achieved {} bulk density {:.1} kg/m³ is {:+.2} % off bed.bulk_density = {:.1} kg/m³ \
             (tolerance ±{:.1} %)",
            if r.interior_bulk_density.is_some() {
                "interior (cutting-ring)"
            } else {
                "bin-average"
            },
            r.calibrated_bulk_density(),
            100.0 * e,
            r.target_bulk_density,
            100.0 * DENSITY_TOLERANCE
        ));
    }
    if let Some(gap) = r.wall_gap_m.filter(|g| *g > WALL_GAP_WARNING) {
        r.warnings.push(format!(
            "the bed has pulled up to {:.1} mm away from the bin walls (bin-average bulk \
             density {:.1} kg/m³)",
            1e3 * gap,
            r.bulk_density
        ));
    }
}

/// The trial column for calibrating the looseness of `s`'s bed (SPEC §5): the bed's height,
/// and along each horizontal axis either 12 R_max-diameters and periodic — where the bin's
/// interior density is measured clear of the walls ([`BedReport::interior_bulk_density`]: the
/// axis is periodic, or walled and at least [`INTERIOR_MIN_RADII`] R_max across) — or, on a
/// narrower walled axis, whose whole width (walls included) the interior measure takes, the
/// bin's own width and walls. `None` when the column would cover a quarter of the bin's
/// footprint or more: then the bin itself is the trial.
pub fn trial_column(s: &Scenario) -> Option<Scenario> {
    let spec = s.bed.as_ref()?;
    let r_max = size_distribution(&spec.radius).max_radius();
    let mut t = s.clone();
    t.bin.periodic.clear();
    for (a, axis) in ["x", "y"].into_iter().enumerate() {
        let walled = !s.bin.periodic.iter().any(|p| p == axis);
        if !walled || s.bin.size[a] >= INTERIOR_MIN_RADII * r_max {
            t.bin.size[a] = 24.0 * r_max;
            t.bin.periodic.push(axis.to_string());
        }
    }
    if t.bin.size[0] * t.bin.size[1] >= 0.25 * s.bin.size[0] * s.bin.size[1] {
        return None;
    }
    t.particles.clear();
    t.tools.clear();
    Some(t)
}

/// Piecewise-linear interpolation of y(x) through points sorted by x (extrapolating linearly
/// beyond the ends).
fn interpolate(points: &[(f64, f64)], x: f64) -> f64 {
    match points.len() {
        0 => f64::NAN,
        1 => points[0].1,
        n => {
            let k = points.windows(2).position(|w| x <= w[1].0).unwrap_or(n - 2);
            let ((x0, y0), (x1, y1)) = (points[k], points[k + 1]);
            if x1 == x0 {
                y0
            } else {
                y0 + (y1 - y0) * (x - x0) / (x1 - x0)
            }
        }
    }
}

/// Where the trial curve φ(x) (points (x, φ), φ decreasing in x) meets `phi`: the root inside
/// the bracketing pair of neighbouring points, clamped to [lo, hi]; outside the sampled range the
/// nearer end.
fn root_of_decreasing(points: &[(f64, f64)], phi: f64, lo: f64, hi: f64) -> f64 {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p.dedup_by(|a, b| a.0 == b.0);
    if p.len() < 2 {
        return p.first().map_or(lo, |q| q.0);
    }
    for w in p.windows(2) {
        let ((m0, f0), (m1, f1)) = (w[0], w[1]);
        if (f0 - phi) * (f1 - phi) <= 0.0 && f0 != f1 {
            return (m0 + (phi - f0) * (m1 - m0) / (f1 - f0)).clamp(lo, hi);
        }
    }
    let first = p[0];
    let last = p[p.len() - 1];
    if (first.1 - phi).abs() < (last.1 - phi).abs() {
        first.0
    } else {
        last.0
    }
}

/// What the trial column or bin of a calibration is, for messages.
pub(crate) fn trial_description(trial: &Option<Scenario>) -> String {
    match trial {
        Some(t) => format!(
            "a trial column {:.3} × {:.3} × {:.3} m",
            t.bin.size[0], t.bin.size[1], t.bin.size[2]
        ),
        None => "the bin".to_string(),
    }
}

fn calibrated(scenario: &Scenario, spec: &BedSpec) -> Result<Bed, BedError> {
    let rho_s = solid_density(scenario, spec)?;
    let target = spec.bulk_density / rho_s;
    let trial = trial_column(scenario);
    let kind = if trial.is_some() { "trial" } else { "bin" };
    let on = trial_description(&trial);
    let trial_s = trial.as_ref().unwrap_or(scenario);
    let mut trials: Vec<BedTrial> = Vec::new();
    let mut points: Vec<(f64, f64)> = Vec::new();
    // beds settled in the bin itself, with their looseness (reused as the bed when the bin is
    // the trial)
    let mut bin_beds: Vec<(f64, Bed)> = Vec::new();
    let mut run_trial = |s: f64,
                         trials: &mut Vec<BedTrial>,
                         points: &mut Vec<(f64, f64)>|
     -> Result<f64, BedError> {
        let bed = settle_with(trial_s, Packing::at(s))?;
        trials.push(trial_of(kind, &bed));
        let phi = bed.report.calibrated_solid_fraction();
        points.push((s, phi));
        if trial.is_none() {
            bin_beds.push((s, bed));
        }
        Ok(phi)
    };
    let err = |phi: f64| (phi - target) / target;

    // bracket: φ(s_dense) ≥ φ_target ≥ φ(s_loose)
    let phi0 = run_trial(0.0, &mut trials, &mut points)?;
    // denser than frictionless settling gives: the compaction lid
    if err(phi0) < -DENSITY_TOLERANCE {
        if !spec.consolidate {
            let phi_max = run_trial(MAX_LOOSENESS, &mut trials, &mut points)?;
            return Err(unreachable(
                spec,
                rho_s,
                phi_max,
                phi0,
                on,
                "; a denser bed needs the compaction lid, which presses the pack under the \
                 soil's own contact law: set bed.consolidate = true"
                    .into(),
            ));
        }
        return lid::calibrated(scenario, spec, trial.as_ref(), trials, phi0);
    }
    let mut best = 0.0;
    if err(phi0) > TRIAL_TOLERANCE {
        let (mut dense, mut loose);
        dense = (0.0, phi0);
        let mut next = BRACKET_LOOSENESS.iter();
        loop {
            let s = *next.next().expect("the last bracket is the loosest");
            let phi = run_trial(s, &mut trials, &mut points)?;
            if phi > target {
                dense = (s, phi);
                if err(phi) <= TRIAL_TOLERANCE {
                    loose = (s, phi);
                    break;
                }
                if s >= MAX_LOOSENESS {
                    if err(phi) <= DENSITY_TOLERANCE {
                        loose = (s, phi);
                        break;
                    }
                    return Err(unreachable(spec, rho_s, phi, phi0, on, String::new()));
                }
            } else {
                loose = (s, phi);
                break;
            }
        }
        let budget = MAX_TRIALS.saturating_sub(points.len());
        (dense, loose) = illinois(dense, loose, target, budget, |s| {
            run_trial(s, &mut trials, &mut points)
        })?;
        best = if err(dense.1).abs() <= err(loose.1).abs() {
            dense.0
        } else {
            loose.0
        };
        if err(dense.1).abs().min(err(loose.1).abs()) > TRIAL_TOLERANCE {
            best = root_of_decreasing(&points, target, 0.0, MAX_LOOSENESS);
        }
    }

    // the bed: made at `best` unless the bin itself was the trial there, then (when the bin
    // is the trial) the closest of all settlings in it
    let mut beds: Vec<Bed> = Vec::new();
    if !bin_beds.iter().any(|(s, _)| *s == best) {
        let b = settle_with(scenario, Packing::at(best))?;
        trials.push(trial_of("bin", &b));
        beds.push(b);
    }
    beds.extend(bin_beds.into_iter().map(|(_, b)| b));
    let mut bed = closest(beds);
    if trial.is_some() {
        bed = correct_in_bin(&points, target, (0.0, MAX_LOOSENESS), (best, bed), 2, |s| {
            let b = settle_with(scenario, Packing::at(s))?;
            trials.push(trial_of("bin", &b));
            Ok(b)
        })?;
    }
    bed.report.calibrated = true;
    bed.report.trials = trials;
    bed.report.trial_bin = trial.map(|t| t.bin.size);
    check_tolerance(&mut bed.report);
    Ok(bed)
}

/// The bed of `beds` closest to its target.
fn closest(beds: impl IntoIterator<Item = Bed>) -> Bed {
    beds.into_iter()
        .reduce(|best, b| {
            if relative_error(&b.report).abs() < relative_error(&best.report).abs() {
                b
            } else {
                best
            }
        })
        .expect("at least one bed")
}

/// Corrective full beds (module doc): the first full bed `first` = (x, bed), made at the x the
/// trial curve `points` gave; while it misses the target by more than [`DENSITY_TOLERANCE`],
/// for at most `steps` more beds made by `make(x)` with x in `range`: the trial target shifted
/// by the latest full bed − trial offset, or, once two full beds bracket the target, the root
/// between them. Returns the closest full bed.
fn correct_in_bin(
    points: &[TrialPoint],
    target: f64,
    range: (f64, f64),
    first: (f64, Bed),
    steps: usize,
    mut make: impl FnMut(f64) -> Result<Bed, BedError>,
) -> Result<Bed, BedError> {
    let (x0, mut bed) = first;
    let mut bin_points = vec![(x0, bed.report.calibrated_solid_fraction())];
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    for _ in 0..steps {
        if relative_error(&bed.report).abs() <= DENSITY_TOLERANCE {
            break;
        }
        let brackets =
            bin_points.iter().any(|p| p.1 > target) && bin_points.iter().any(|p| p.1 < target);
        let x = if bin_points.len() > 1 && brackets {
            root_of_decreasing(&bin_points, target, range.0, range.1)
        } else {
            let (last, phi) = *bin_points.last().expect("one");
            let offset = phi - interpolate(&sorted, last);
            root_of_decreasing(points, target - offset, range.0, range.1)
        };
        if bin_points.iter().any(|p| p.0 == x) {
            break;
        }
        let b = make(x)?;
        bin_points.push((x, b.report.calibrated_solid_fraction()));
        bed = closest([bed, b]);
    }
    Ok(bed)
}

/// A point (x, φ) of a trial curve: the calibrated variable and the solid fraction it gave.
pub(crate) type TrialPoint = (f64, f64);

/// False position with the Illinois modification on φ(x) − `target`, φ falling with x, from
/// the bracket `dense` (x, φ ≥ target) – `loose` (x, φ ≤ target), for at most `budget`
/// evaluations of `eval` and until an end is within [`TRIAL_TOLERANCE`] of the target; returns
/// the final bracket.
pub(crate) fn illinois(
    mut dense: TrialPoint,
    mut loose: TrialPoint,
    target: f64,
    budget: usize,
    mut eval: impl FnMut(f64) -> Result<f64, BedError>,
) -> Result<(TrialPoint, TrialPoint), BedError> {
    let err = |phi: f64| (phi - target) / target;
    let (mut fd, mut fl) = (dense.1 - target, loose.1 - target);
    let mut side = 0i8;
    for _ in 0..budget {
        if err(dense.1).abs() <= TRIAL_TOLERANCE || err(loose.1).abs() <= TRIAL_TOLERANCE {
            break;
        }
        let x = (dense.0 - fd * (loose.0 - dense.0) / (fl - fd)).clamp(dense.0, loose.0);
        let phi = eval(x)?;
        let f = phi - target;
        if f > 0.0 {
            dense = (x, phi);
            fd = f;
            if side == 1 {
                fl *= 0.5;
            }
            side = 1;
        } else {
            loose = (x, phi);
            fl = f;
            if side == -1 {
                fd *= 0.5;
            }
            side = -1;
        }
    }
    Ok((dense, loose))
}

/// The error for a target out of reach: `phi_loose` and `phi_dense` are the extreme solid
/// fractions measured.
fn unreachable(
    spec: &BedSpec,
    rho_s: f64,
    phi_loose: f64,
    phi_dense: f64,
    on: String,
    hint: String,
) -> BedError {
    BedError::Unreachable {
        target: spec.bulk_density,
        lo: phi_loose * rho_s,
        hi: phi_dense * rho_s,
        how: format!(
            "settling (sliding friction 0 to {MAX_SETTLE_FRICTION}, then rolling friction up to \
             {:.1})",
            ROLLING_PER_LOOSENESS * (MAX_LOOSENESS - MAX_SETTLE_FRICTION)
        ),
        on,
        hint,
    }
}

/// Fill, settle (packing law with sliding friction `settle_friction`, no rolling friction),
/// consolidate and trim the bed of `scenario.bed` in `scenario.bin` (steps 1–4 of the module
/// doc). The report's calibration fields are left empty.
pub fn settle(scenario: &Scenario, settle_friction: f64) -> Result<Bed, BedError> {
    settle_with(
        scenario,
        Packing {
            friction: settle_friction,
            rolling: 0.0,
        },
    )
}

/// [`settle`] with any packing.
fn settle_with(scenario: &Scenario, packing: Packing) -> Result<Bed, BedError> {
    let spec = bed_spec(scenario)?;
    let rho_s = solid_density(scenario, spec)?;
    let packing_radius = PackingRadius::of(scenario)?;
    // the densest settled pack: frictionless, at the radii the consolidation restores
    let densest = FILL_SOLID_FRACTION * packing_radius.volume_gain();
    let fill_mass = FILL_SURPLUS
        * (spec.bulk_density / rho_s).max(densest)
        * rho_s
        * scenario.bin.size[0]
        * scenario.bin.size[1]
        * spec.height;
    let (pack, mut warnings) = settled_pack(scenario, packing, &packing_radius, fill_mass)?;
    if spec.consolidate {
        let (t, n) = (pack.world.time(), pack.world.steps());
        let (positions, _) = in_id_order(pack.world.particles());
        progress::say(|| "consolidating under the scenario's contact law …".into());
        let c = consolidation::consolidate(scenario, &positions, &pack.radii, None)?;
        warnings.extend(c.warnings);
        let mut bed = trim(c.world, scenario, packing, warnings)?;
        bed.report.consolidated = true;
        bed.report.settle_time_s += t;
        bed.report.settle_steps += n;
        return Ok(bed);
    }
    trim(pack.world, scenario, packing, warnings)
}

/// A settled, untrimmed pack: the packing world, whose particles have their packing radii
/// ([`PackingRadius`]), and the bed radii (m) in id order.
pub(super) struct SettledPack {
    pub world: World,
    pub radii: Vec<f64>,
}

/// Steps 1–2 of the module doc: the bin filled with `fill_mass` (kg, at the bed radii), each
/// particle at its `packing_radius`, and settled to rest under `packing`, untrimmed, with the
/// settling's warnings.
fn settled_pack(
    scenario: &Scenario,
    packing: Packing,
    packing_radius: &PackingRadius,
    fill_mass: f64,
) -> Result<(SettledPack, Vec<String>), BedError> {
    let mut world = packing_world(scenario, packing)?;
    let radii = fill(&mut world, scenario, fill_mass, packing_radius)?;
    progress::say(|| {
        format!(
            "settling {} particles in {} × {} m (sliding friction {}, rolling friction {}) …",
            radii.len(),
            scenario.bin.size[0],
            scenario.bin.size[1],
            packing.friction,
            packing.rolling
        )
    });
    let dt = world.time_step(PACKING_STEP_FRACTION)?.dt;
    let (world, warning) = settle_to_rest(world, scenario, dt, 0.5)?;
    Ok((SettledPack { world, radii }, warning.into_iter().collect()))
}

/// The radius a bed particle packs at (step 2 of the module doc), smaller than its own by
/// half the overlap at rest of a pair of it under the scenario's own bed–bed law
/// ([`tilth_contact::PairLaw::rest_overlap`], R* = R/2): r_pack = R − δ₀/2. A pack settled at
/// these radii has, at its own radii, every contact at the overlap where the cohesive law
/// holds it at rest, so consolidation does not pull the whole contact network in by δ₀ per
/// contact. Settled at R, a JKR pack shrinks by δ₀/(2R) ≈ 6 % each way (the default soil),
/// away from the bin walls, and its interior ends up ≈ 15 % denser than the bin average.
/// r_pack = R when the bed is not consolidated (the run then relaxes it, [`crate::relax`]) or
/// the law has no attraction.
pub(super) struct PackingRadius {
    law: Option<tilth_contact::PairLaw>,
    r_max: f64,
}

impl PackingRadius {
    pub fn of(scenario: &Scenario) -> Result<PackingRadius, BedError> {
        let spec = bed_spec(scenario)?;
        let r_max = size_distribution(&spec.radius).max_radius();
        if !spec.consolidate {
            return Ok(PackingRadius { law: None, r_max });
        }
        let table = build::material_table(scenario)?;
        let m = build::material_index(scenario, &spec.material);
        Ok(PackingRadius {
            law: Some(*table.law(m, m)),
            r_max,
        })
    }

    /// Packing radius (m) of a particle of radius `r` (m).
    pub fn of_radius(&self, r: f64) -> f64 {
        self.law
            .as_ref()
            .map_or(r, |law| r - 0.5 * law.rest_overlap(0.5 * r, false))
    }

    /// (R / r_pack)³ of the largest particle: how much denser, at the bed radii, a pack is
    /// than at its packing radii (≥ 1).
    pub fn volume_gain(&self) -> f64 {
        (self.r_max / self.of_radius(self.r_max)).powi(3)
    }
}

/// The bed's spec, or an error when the scenario has none.
fn bed_spec(scenario: &Scenario) -> Result<&BedSpec, BedError> {
    scenario
        .bed
        .as_ref()
        .ok_or_else(|| BedError::Invalid("the scenario has no [bed]".into()))
}

/// Solid density ρ_s of the bed material (kg/m³).
fn solid_density(scenario: &Scenario, spec: &BedSpec) -> Result<f64, BedError> {
    Ok(scenario
        .materials
        .get(&spec.material)
        .ok_or_else(|| BedError::Invalid(format!("no material {:?}", spec.material)))?
        .density)
}

/// Time step of the packing law, as a fraction of the Rayleigh step. The packing law has no
/// cohesion, but at 20 % Δt_R a pack settling with sliding friction 1 never came to rest
/// (particles next to the floor kept moving at ≈ 0.5 m/s for 0.9 s, mean kinetic energy 18×
/// the at-rest bound), while at 10 % the same pack is at rest after 0.33 s.
const PACKING_STEP_FRACTION: f64 = 0.1;

/// The insertion overfills the bed height by this factor of the mass the (densest) target
/// needs, so that the settled pack stands above the trim height.
const FILL_SURPLUS: f64 = 1.08;

/// The packing law's frictions: sliding μ and rolling μr (dimensionless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Packing {
    pub friction: f64,
    pub rolling: f64,
}

impl Packing {
    /// The packing at looseness `s` ∈ [0, [`MAX_LOOSENESS`]]: sliding friction μ = min(s, 1),
    /// then rolling friction μr = [`ROLLING_PER_LOOSENESS`] · (s − 1) (module doc).
    pub fn at(s: f64) -> Packing {
        Packing {
            friction: s.min(MAX_SETTLE_FRICTION),
            rolling: ROLLING_PER_LOOSENESS * (s - MAX_SETTLE_FRICTION).max(0.0),
        }
    }

    /// Frictionless: the densest settling.
    pub const DENSE: Packing = Packing {
        friction: 0.0,
        rolling: 0.0,
    };

    /// Hertz, e = 0.3, sliding friction μ, rolling friction μr (CDT model when μr > 0), no
    /// cohesion.
    pub fn law(self) -> InteractionSpec {
        InteractionSpec {
            restitution: 0.3,
            static_friction: self.friction,
            rolling_friction: self.rolling,
            normal: NormalKind::Hertz,
            surface_energy: None,
            jkr_variant: Default::default(),
            cohesion_energy_density: None,
            cohesion_area: Default::default(),
            rolling: if self.rolling > 0.0 {
                RollingSpec::Cdt
            } else {
                RollingSpec::None
            },
        }
    }
}

/// A world of the scenario's bin whose bed-material interaction with itself is the packing law
/// ([`Packing::law`]) and with the bin material (floor and walls) the frictionless packing law,
/// with no explicit particles and no tools. Frictionless walls keep wall friction from arching
/// the pack: with μ = 1 against the walls too, the 140 mm wide default bin settled 3.8 % looser
/// than its trial column, and the trial column would not stand for the bin.
pub(crate) fn packing_world(scenario: &Scenario, packing: Packing) -> Result<World, BedError> {
    let spec = bed_spec(scenario)?;
    let law = packing.law();
    let mut packing = scenario.clone();
    packing.particles.clear();
    packing.file_particles.clear();
    packing.tools.clear();
    let self_key = packing
        .interaction_between(&spec.material, &spec.material)
        .map(|(k, _)| k.clone())
        .ok_or_else(|| BedError::Invalid(format!("no interaction {0}-{0}", spec.material)))?;
    let bin_mat = scenario.bin.material.clone();
    let wall_keys: Vec<String> = packing
        .interactions
        .keys()
        .filter(|k| {
            Scenario::interaction_pair(k).is_some_and(|(a, b)| {
                (*a == spec.material && *b == bin_mat) || (*a == bin_mat && *b == spec.material)
            })
        })
        .cloned()
        .collect();
    for key in wall_keys {
        packing.interactions.insert(key, Packing::DENSE.law());
    }
    packing.interactions.insert(self_key, law);
    packing.performance.sleep = None;
    Ok(build::world(&packing)?)
}

/// Step 1 of the module doc: insert `fill_mass` (kg, at the bed radii) of bed particles on a
/// loose jittered lattice from the floor up (radii and jitter seeded by `scenario.seed`), each
/// at its packing radius; returns the bed radii (m) in insertion (id) order.
fn fill(
    world: &mut World,
    scenario: &Scenario,
    fill_mass: f64,
    packing_radius: &PackingRadius,
) -> Result<Vec<f64>, BedError> {
    let spec = bed_spec(scenario)?;
    let seed = scenario.seed;
    let mat = build::material_index(scenario, &spec.material);
    let [lx, ly, _] = scenario.bin.size;
    let m_density = solid_density(scenario, spec)?;
    let dist = size_distribution(&spec.radius);
    let r_max = dist.max_radius();
    let spacing = 2.2 * r_max;
    let nx = (lx / spacing).floor() as usize;
    let ny = (ly / spacing).floor() as usize;
    if nx == 0 || ny == 0 {
        return Err(BedError::Invalid(format!(
            "bin {lx} × {ly} m is narrower than one particle spacing {spacing} m"
        )));
    }
    // radii drawn up front (seeded), then placed layer by layer until the fill mass
    let n_guess = ((fill_mass / largest_mass(scenario)?).ceil() as usize).max(1) * 2;
    let radii = dist.sample(n_guess, seed)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_BED0);
    let jitter = 0.5 * (spacing - 2.0 * r_max) * 0.9;
    let top = world.config().domain.hi.z;
    let (mut mass, mut k) = (0.0, 0usize);
    'fill: for layer in 0.. {
        let z = r_max * 1.05 + layer as f64 * spacing;
        if z + r_max >= top {
            let solid = fill_mass / (m_density * lx * ly);
            return Err(BedError::Invalid(format!(
                "the domain (height {top} m) is too low to insert the bed loosely: raise \
                 bin.domain_height to at least {:.3} m",
                2.0 * solid / 0.39
            )));
        }
        for j in 0..ny {
            for i in 0..nx {
                if mass >= fill_mass || k >= radii.len() {
                    break 'fill;
                }
                let r = radii[k];
                let c = DVec3::new(
                    (i as f64 + 0.5) * lx / nx as f64 + rng.gen_range(-jitter..=jitter),
                    (j as f64 + 0.5) * ly / ny as f64 + rng.gen_range(-jitter..=jitter),
                    z + rng.gen_range(-jitter..=jitter),
                );
                world.add_particle(c, packing_radius.of_radius(r), mat)?;
                mass += m_density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
                k += 1;
            }
        }
    }
    Ok(radii[..k].to_vec())
}

/// Mass of the largest bed particle (kg).
fn largest_mass(scenario: &Scenario) -> Result<f64, BedError> {
    let spec = bed_spec(scenario)?;
    let r_max = size_distribution(&spec.radius).max_radius();
    Ok(solid_density(scenario, spec)? * 4.0 / 3.0 * std::f64::consts::PI * r_max.powi(3))
}

/// Step 2 of the module doc: run `world` for at least `min_fraction` × `bed.settle_time` and
/// then until at rest — mean kinetic energy per particle below that of a fall through 1 % of a
/// radius — for at most [`SETTLE_TIME_CAP`] × `bed.settle_time` from now, on the scenario's
/// backend (`[performance] backend`). Returns the world and a warning when the pack was not at
/// rest by then.
fn settle_to_rest(
    world: World,
    scenario: &Scenario,
    dt: f64,
    min_fraction: f64,
) -> Result<(World, Option<String>), BedError> {
    let spec = bed_spec(scenario)?;
    // At least a part of `settle_time`, then until at rest, for at most SETTLE_TIME_CAP ×
    // `settle_time`: the density of a pack stopped while it still consolidates depends on when
    // it stopped, which would make trial columns and bins incomparable.
    let start = world.steps();
    let max_steps = (SETTLE_TIME_CAP * spec.settle_time / dt).ceil() as u64;
    let min_steps = (min_fraction * spec.settle_time / dt) as u64;
    let n = world.particles().len().max(1) as f64;
    let g = scenario.gravity.iter().map(|v| v * v).sum::<f64>().sqrt();
    let r_max = size_distribution(&spec.radius).max_radius();
    let rest = 0.01 * r_max * g * largest_mass(scenario)?;
    let mut engine = crate::backend::engine(world, scenario.performance.backend, "settling")?;
    let mut done = 0u64;
    while done < max_steps {
        engine.run(dt, 200.min(max_steps - done))?;
        let world = engine.world()?;
        done = world.steps() - start;
        if done >= min_steps && world.energy().kinetic() / n < rest {
            return Ok((engine.into_world()?, None));
        }
    }
    let world = engine.into_world()?;
    let warning = format!(
        "the bed was not at rest after {:.3} s ({SETTLE_TIME_CAP} × bed.settle_time): mean \
         kinetic energy {:.3e} J per particle, at rest below {rest:.3e} J",
        world.time(),
        world.energy().kinetic() / n
    );
    Ok((world, Some(warning)))
}

/// Step 3 of the module doc: remove the particles whose centre lies above the bed height and
/// report the bed (calibration fields empty).
fn trim(
    mut world: World,
    scenario: &Scenario,
    packing: Packing,
    warnings: Vec<String>,
) -> Result<Bed, BedError> {
    let spec = scenario.bed.as_ref().expect("checked by the caller");
    let [lx, ly, _] = scenario.bin.size;
    let h = spec.height;
    world.remove_particles(|i, p| p.pos[i].z > h);
    world.build_neighbours()?;
    let p = world.particles();
    let volume: f64 = p
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let pmass: f64 = p.mass.iter().sum();
    let count = p.len();
    let pp_contacts = world
        .contacts()
        .iter()
        .filter(|c| matches!(c.other, Other::Particle { .. }) && c.normal_force != 0.0)
        .count();
    let bin_volume = lx * ly * h;
    let (interior_bulk_density, wall_gap_m) = interior(
        p,
        scenario,
        solid_density(scenario, spec)?,
        world.config().domain.periodic,
    );
    let report = BedReport {
        particles: count,
        height_m: h,
        target_bulk_density: spec.bulk_density,
        bulk_density: pmass / bin_volume,
        solid_fraction: volume / bin_volume,
        coordination_number: 2.0 * pp_contacts as f64 / count.max(1) as f64,
        settle_time_s: world.time(),
        settle_steps: world.steps(),
        seed: scenario.seed,
        settle_friction: packing.friction,
        settle_rolling_friction: packing.rolling,
        consolidated: false,
        calibrated: false,
        trials: Vec::new(),
        trial_bin: None,
        compaction: None,
        interior_bulk_density: Some(interior_bulk_density),
        wall_gap_m: Some(wall_gap_m),
        warnings,
    };
    let (positions, radii) = in_id_order(p);
    Ok(Bed {
        version: 1,
        material: spec.material.clone(),
        bin: scenario.bin.size,
        periodic: world.config().domain.periodic,
        positions,
        radii,
        report,
    })
}

/// Interior (cutting-ring) bulk density (kg/m³) and widest wall gap (m) of a trimmed bed
/// ([`BedReport::interior_bulk_density`], [`BedReport::wall_gap_m`]).
fn interior(p: &Particles, scenario: &Scenario, rho_s: f64, periodic: [bool; 3]) -> (f64, f64) {
    let spec = scenario.bed.as_ref().expect("checked by the caller");
    let r_max = size_distribution(&spec.radius).max_radius();
    let h = spec.height;
    let size = scenario.bin.size;
    let mut lo = [0.0; 2];
    let mut hi = [size[0], size[1]];
    for a in 0..2 {
        if !periodic[a] && size[a] >= INTERIOR_MIN_RADII * r_max {
            lo[a] = INTERIOR_INSET_RADII * r_max;
            hi[a] = size[a] - INTERIOR_INSET_RADII * r_max;
        }
    }
    let (z0, z1) = (2.0 * r_max, h - 2.0 * r_max);
    // volume of the sphere (centre height z, radius r) below the plane at height c
    let below = |z: f64, r: f64, c: f64| {
        let d = (c - z).clamp(-r, r) + r; // height of the cap below c, 0 ..= 2r
        std::f64::consts::PI * d * d * (3.0 * r - d) / 3.0
    };
    let mut solid = 0.0;
    let mut gap = [f64::INFINITY; 4];
    for i in 0..p.len() {
        let (x, r) = (p.pos[i], p.radius[i]);
        if x.x >= lo[0] && x.x < hi[0] && x.y >= lo[1] && x.y < hi[1] {
            solid += below(x.z, r, z1) - below(x.z, r, z0);
        }
        if x.z >= h / 3.0 && x.z < 2.0 * h / 3.0 {
            gap[0] = gap[0].min(x.x - r);
            gap[1] = gap[1].min(size[0] - x.x - r);
            gap[2] = gap[2].min(x.y - r);
            gap[3] = gap[3].min(size[1] - x.y - r);
        }
    }
    let volume = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (z1 - z0).max(f64::MIN_POSITIVE);
    let widest = (0..4)
        .filter(|&k| !periodic[k / 2] && gap[k].is_finite())
        .map(|k| gap[k].max(0.0))
        .fold(0.0, f64::max);
    (rho_s * solid / volume, widest)
}

/// Centres (m) and radii (m) of the particles in stable-id order — deterministic whatever
/// spatial sorting the engine did.
pub(crate) fn in_id_order(p: &Particles) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&i| p.id[i]);
    (
        order.iter().map(|&i| p.pos[i].to_array()).collect(),
        order.iter().map(|&i| p.radius[i]).collect(),
    )
}

impl Bed {
    /// Add the bed's particles to `world` with material `material` (index).
    pub fn add_to(&self, world: &mut World, material: usize) -> Result<(), DemError> {
        for (p, &r) in self.positions.iter().zip(&self.radii) {
            world.add_particle(DVec3::from_array(*p), r, material)?;
        }
        Ok(())
    }

    /// Check that the bed fits the scenario it is loaded into.
    pub fn check_fits(&self, s: &Scenario) -> Result<(), BedError> {
        let spec = s
            .bed
            .as_ref()
            .ok_or_else(|| BedError::Invalid("no [bed]".into()))?;
        if self.material != spec.material {
            return Err(BedError::Invalid(format!(
                "the saved bed is of material {:?}, the scenario's bed.material is {:?}",
                self.material, spec.material
            )));
        }
        if self.bin != s.bin.size {
            return Err(BedError::Invalid(format!(
                "the saved bed was made for bin.size = {:?} m, the scenario has {:?}",
                self.bin, s.bin.size
            )));
        }
        Ok(())
    }

    /// Save as JSON (atomically).
    pub fn save(&self, path: &std::path::Path) -> Result<(), BedError> {
        let text = serde_json::to_vec(self).map_err(|e| BedError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        crate::output::atomic::write_atomic_bytes(path, &text).map_err(|e| BedError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Load a saved bed.
    pub fn load(path: &std::path::Path) -> Result<Bed, BedError> {
        let err = |message: String| BedError::File {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read(path).map_err(|e| err(e.to_string()))?;
        let bed: Bed = serde_json::from_slice(&text).map_err(|e| err(e.to_string()))?;
        if bed.version != 1 {
            return Err(err(format!("unsupported bed version {}", bed.version)));
        }
        if bed.positions.len() != bed.radii.len() {
            return Err(err("positions and radii differ in length".into()));
        }
        Ok(bed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A simple cubic lattice of touching spheres (spacing 2R) has φ = π/6 exactly over whole
    /// periods: the interior box of a 200 × 200 mm bin, 40 mm bed (R = 4 mm) spans 17 columns
    /// each way and 3 periods in height, so the interior density is π/6 · ρ_s to round-off; the
    /// lattice shifted 5 mm off the x = 0 wall leaves a 5 mm wall gap.
    #[test]
    fn interior_density_of_a_simple_cubic_lattice_is_pi_over_six() {
        let text = crate::shipped::shipped("drop")
            .unwrap()
            .replace("size = [0.05, 0.05, 0.05]", "size = [0.2, 0.2, 0.06]")
            .replace(
                "[[particles]]\nposition = [0.025, 0.025, 0.03]\nradius = 0.004\nmaterial = \"soil\"\n",
                "[bed]\nmaterial = \"soil\"\nradius = 0.004\nbulk_density = 1150.0\nheight = 0.04\n",
            );
        let s = Scenario::from_toml_str(&text, "lattice").unwrap();
        let r = 0.004;
        let gap = 0.005;
        let mut world = build::world(&s).unwrap();
        let mat = build::material_index(&s, "soil");
        for i in 0..24 {
            for j in 0..25 {
                for k in 0..5 {
                    let c = DVec3::new(
                        gap + r + 2.0 * r * i as f64,
                        r + 2.0 * r * j as f64,
                        r + 2.0 * r * k as f64,
                    );
                    world.add_particle(c, r, mat).unwrap();
                }
            }
        }
        let (inside, widest) = interior(world.particles(), &s, 1850.0, [false; 3]);
        let phi = std::f64::consts::PI / 6.0;
        assert!(
            (inside / 1850.0 - phi).abs() < 1e-12,
            "{} vs {phi}",
            inside / 1850.0
        );
        // 24 columns from x = 5 mm reach 197 mm: 3 mm short of the far wall, 5 mm off the near
        assert!((widest - gap).abs() < 1e-12, "{widest}");
    }
}

//! The compaction lid (SPEC §5: "a compaction lid if needed"): a bed denser than settling and
//! consolidation give, pressed as the paper's soil bin was compacted with a roller.
//!
//! 1. *Dense pack* ([`dense_pack`]): the bin is filled with `FILL_SURPLUS` × the target's mass
//!    and settled frictionless to rest (the densest settling), not trimmed.
//! 2. *Press* ([`press`]): the pack is consolidated under the soil's own contact law while the
//!    lid presses it down to the lid height h_lid, holds and lifts
//!    ([`super::consolidation`]); it then comes to rest and is trimmed to the bed height. What
//!    keeps the densification after the lid lifts is the soil's cohesion: its contacts stay at
//!    (or near) the JKR equilibrium overlap they were pressed into, and the rearranged fabric
//!    stays interlocked. A cohesionless pack springs back to jamming (φ ≈ 0.64 for equal
//!    spheres) and cannot hold a denser state, which the error for an unreachable target says.
//!
//! Calibration ([`calibrated`]), on the same trial column (or the bin) as the looseness: the
//! achieved solid fraction rises as the lid goes lower. The lowest lid, h + R_max (a lower lid
//! would shape the trimmed surface), is tried first: a target denser than it gives is out of
//! reach. Otherwise the next lid scales the last by the achieved/target ratio (φ ∝ 1/h_lid for
//! a fixed mass) until the target is bracketed, up to the pack's top; then false position
//! (Illinois) on φ(h_lid) − φ_target, every trial pressing the same dense pack. The full bed is
//! then pressed with that lid, with one corrective step as for the looseness (which has two).
//!
//! What the lid can do depends on the contact law. With the elastic laws tilth has (Hertz and
//! JKR), pressing a pack that is already at its densest and releasing it is close to
//! reversible: measured on a 100 × 100 × 100 mm periodic column of the default soil
//! (γ = 61.55 J/m², filled for 1340 kg/m³), the frictionless consolidated pack has φ = 0.712
//! and pressing it 22–26 mm at peak pressures of 23–42 kPa leaves φ = 0.709 after the lid lifts;
//! the cohesionless soil of the tests, pressed at 76 kPa, comes back 2.6 % looser. The densest bed is then
//! the frictionless consolidated one, and a target above it is refused with that range. (Those
//! figures are for packs settled at the particles' own radii; packed at R − δ₀/2 (module
//! [`super`], step 2), a cohesive soil's frictionless consolidated pack is denser still — φ ≈
//! 0.79 inside for the default soil — so for it the lid is reached only by targets that the
//! validation already refuses.)

use serde::{Deserialize, Serialize};

use super::consolidation::{consolidate, top_surface, Lid};
use super::{
    bed_spec, check_tolerance, closest, correct_in_bin, illinois, settled_pack, size_distribution,
    solid_density, trial_description, trim, Bed, BedError, BedSpec, BedTrial, Packing,
    PackingRadius, DENSITY_TOLERANCE, FILL_SURPLUS, MAX_TRIALS, TRIAL_TOLERANCE,
};
use crate::scenario::{NormalKind, Scenario};

/// How a bed was compacted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Compaction {
    /// Lowest position of the lid's underside (m above the floor).
    pub lid_height_m: f64,
    /// Travel of the lid from half a radius above the settled pack to `lid_height_m` (m).
    pub stroke_m: f64,
    /// Largest mean pressure of the pack on the lid, force / footprint (Pa).
    pub peak_pressure_pa: f64,
}

/// A filled and frictionless-settled, untrimmed pack: centres (m) and radii (m) in id order,
/// with the settling's simulated time (s), steps and warnings.
#[derive(Clone, Debug)]
pub(super) struct Pack {
    positions: Vec<[f64; 3]>,
    radii: Vec<f64>,
    time_s: f64,
    steps: u64,
    warnings: Vec<String>,
}

impl Pack {
    /// Highest particle surface (m).
    fn top(&self) -> f64 {
        top_surface(&self.positions, &self.radii)
    }
}

/// Step 1 of the module doc: `FILL_SURPLUS` × the target mass, settled frictionless.
pub(super) fn dense_pack(scenario: &Scenario) -> Result<Pack, BedError> {
    let spec = bed_spec(scenario)?;
    let [lx, ly, _] = scenario.bin.size;
    let fill_mass = FILL_SURPLUS * spec.bulk_density * lx * ly * spec.height;
    let packing_radius = PackingRadius::of(scenario)?;
    let (pack, warnings) = settled_pack(scenario, Packing::DENSE, &packing_radius, fill_mass)?;
    let (positions, _) = super::in_id_order(pack.world.particles());
    Ok(Pack {
        positions,
        radii: pack.radii,
        time_s: pack.world.time(),
        steps: pack.world.steps(),
        warnings,
    })
}

/// Step 2 of the module doc: press `pack` with the lid down to `lid_height` (m) while it
/// consolidates, let it come to rest and trim it.
pub(super) fn press(scenario: &Scenario, pack: &Pack, lid_height: f64) -> Result<Bed, BedError> {
    let c = consolidate(
        scenario,
        &pack.positions,
        &pack.radii,
        Some(Lid { height: lid_height }),
    )?;
    let mut warnings = pack.warnings.clone();
    warnings.extend(c.warnings);
    let mut bed = trim(c.world, scenario, Packing::DENSE, warnings)?;
    bed.report.settle_time_s += pack.time_s;
    bed.report.settle_steps += pack.steps;
    bed.report.consolidated = true;
    bed.report.compaction = Some(Compaction {
        lid_height_m: lid_height,
        stroke_m: c.stroke_m,
        peak_pressure_pa: c.peak_pressure_pa,
    });
    Ok(bed)
}

/// A compaction trial for the calibration record.
fn trial_of(kind: &str, bed: &Bed) -> BedTrial {
    let mut t = super::trial_of(kind, bed);
    t.lid_height_m = bed.report.compaction.as_ref().map(|c| c.lid_height_m);
    t
}

/// The bed at the target bulk density by the lid (module doc), after the settlings in
/// `trials` (the first of them frictionless, at solid fraction `phi_settled`) were too loose.
pub(super) fn calibrated(
    scenario: &Scenario,
    spec: &BedSpec,
    trial: Option<&Scenario>,
    mut trials: Vec<BedTrial>,
    phi_settled: f64,
) -> Result<Bed, BedError> {
    let rho_s = solid_density(scenario, spec)?;
    let target = spec.bulk_density / rho_s;
    let kind = if trial.is_some() { "trial" } else { "bin" };
    let trial_s = trial.unwrap_or(scenario);
    let h = spec.height;
    let lowest = h + size_distribution(&spec.radius).max_radius();
    let pack = dense_pack(trial_s)?;
    let highest = pack.top().max(lowest);
    let mut points: Vec<(f64, f64)> = Vec::new();
    let mut bin_beds: Vec<Bed> = Vec::new();
    let mut run_trial = |h_lid: f64, trials: &mut Vec<BedTrial>, points: &mut Vec<(f64, f64)>| {
        let bed = press(trial_s, &pack, h_lid)?;
        trials.push(trial_of(kind, &bed));
        let phi = bed.report.calibrated_solid_fraction();
        points.push((h_lid, phi));
        bin_beds.push(bed);
        Ok::<f64, BedError>(phi)
    };

    let best = match search_lid(lowest, highest, target, |h| {
        run_trial(h, &mut trials, &mut points)
    })? {
        Some(h) => h,
        None => {
            return Err(out_of_reach(
                trial_s,
                spec,
                phi_settled,
                &bin_beds[0],
                trial,
            ))
        }
    };

    // the bed
    let mut bed = match trial {
        // pressed in the bin itself: the closest of the trials
        None => closest(bin_beds),
        Some(_) => {
            let bin_pack = dense_pack(scenario)?;
            let top = bin_pack.top().max(lowest);
            let first = press(scenario, &bin_pack, best.min(top))?;
            trials.push(trial_of("bin", &first));
            correct_in_bin(&points, target, (lowest, top), (best, first), 1, |h| {
                let b = press(scenario, &bin_pack, h)?;
                trials.push(trial_of("bin", &b));
                Ok(b)
            })?
        }
    };
    bed.report.calibrated = true;
    bed.report.trials = trials;
    bed.report.trial_bin = trial.map(|t| t.bin.size);
    check_tolerance(&mut bed.report);
    Ok(bed)
}

/// The lid height (m) in [`lowest`, `highest`] at which `phi_at` (the solid fraction a pressed
/// trial achieves, falling with the lid height) meets `target` (module doc): the lowest lid
/// first — `None` when even it falls short of the target by more than [`DENSITY_TOLERANCE`] —
/// then steps up by φ ∝ 1/h_lid until the target is bracketed, then false position with the
/// Illinois modification, at most [`MAX_TRIALS`] evaluations in all; the nearest point when
/// the trials end without one within `TRIAL_TOLERANCE`.
fn search_lid(
    lowest: f64,
    highest: f64,
    target: f64,
    mut phi_at: impl FnMut(f64) -> Result<f64, BedError>,
) -> Result<Option<f64>, BedError> {
    let err = |phi: f64| (phi - target) / target;
    let mut evaluations = 0usize;
    let mut eval = |h: f64, evaluations: &mut usize| {
        *evaluations += 1;
        phi_at(h)
    };
    let mut h_lid = lowest;
    let mut phi = eval(h_lid, &mut evaluations)?;
    if err(phi) < -DENSITY_TOLERANCE {
        return Ok(None);
    }
    // bracket: φ(h_high) ≤ φ_target ≤ φ(h_low), stepping up by φ ∝ 1/h_lid
    let (low, high);
    loop {
        let next = (h_lid * phi / target).clamp(lowest, highest);
        if err(phi).abs() <= TRIAL_TOLERANCE || next == h_lid || evaluations >= MAX_TRIALS {
            // on target, or at the top of the lid's travel
            return Ok(Some(h_lid));
        }
        let phi_next = eval(next, &mut evaluations)?;
        if phi_next <= target {
            low = (h_lid, phi);
            high = (next, phi_next);
            break;
        }
        h_lid = next;
        phi = phi_next;
    }
    let budget = MAX_TRIALS.saturating_sub(evaluations);
    let (low, high) = illinois(low, high, target, budget, |h| eval(h, &mut evaluations))?;
    Ok(Some(if err(low.1).abs() <= err(high.1).abs() {
        low.0
    } else {
        high.0
    }))
}

/// A target denser than the lowest lid gives (`s` the scenario the trials were made in,
/// `pressed` its bed).
fn out_of_reach(
    s: &Scenario,
    spec: &BedSpec,
    phi_settled: f64,
    pressed: &Bed,
    trial: Option<&Scenario>,
) -> BedError {
    let rho_s = s.materials[&spec.material].density;
    let cohesive = s
        .interaction_between(&spec.material, &spec.material)
        .is_some_and(|(_, i)| {
            (i.normal == NormalKind::Jkr && i.surface_energy.is_some_and(|g| g > 0.0))
                || i.cohesion_energy_density.is_some_and(|k| k > 0.0)
        });
    let c = pressed.report.compaction.as_ref();
    BedError::TooDense {
        target: spec.bulk_density,
        densest: phi_settled.max(pressed.report.calibrated_solid_fraction()) * rho_s,
        pressed: pressed.report.calibrated_bulk_density(),
        lid_height_m: c.map_or(f64::NAN, |c| c.lid_height_m),
        peak_pressure_pa: c.map_or(f64::NAN, |c| c.peak_pressure_pa),
        on: trial_description(&trial.cloned()),
        hint: if cohesive {
            "; the contact laws are elastic, so a pressed pack springs back when the lid lifts"
                .into()
        } else {
            format!(
                "; the {0}-{0} interaction has no cohesion and the contact laws are elastic, so \
                 a pressed pack springs back to jamming when the lid lifts",
                spec.material
            )
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lid that presses a fixed mass uniformly: φ(h) = m / h (m = 0.0756 m, so φ = 0.70 at
    /// h = 0.108 m and 0.727 at the lowest lid 0.104 m).
    fn uniform(h: f64) -> Result<f64, BedError> {
        Ok(0.0756 / h)
    }

    #[test]
    fn lid_search_finds_the_height_that_presses_to_the_target() {
        let mut calls = 0;
        let h = search_lid(0.104, 0.12, 0.70, |h| {
            calls += 1;
            uniform(h)
        })
        .unwrap()
        .unwrap();
        assert!(
            (uniform(h).unwrap() / 0.70 - 1.0).abs() <= TRIAL_TOLERANCE,
            "{h}"
        );
        // φ ∝ 1/h is the search's own model: the second trial lands on the target
        assert_eq!(calls, 2);
    }

    #[test]
    fn lid_search_brackets_and_converges_on_a_nonlinear_response() {
        // springback: a pressed pack keeps only part of the strain, φ = 0.69 + 0.5 (0.11 − h)⁺
        let phi = |h: f64| Ok(0.69 + 0.5 * (0.11 - h).max(0.0));
        let mut calls = 0;
        let h = search_lid(0.104, 0.12, 0.6915, |h| {
            calls += 1;
            phi(h)
        })
        .unwrap()
        .unwrap();
        let got: f64 = phi(h).unwrap();
        assert!((got / 0.6915 - 1.0).abs() <= TRIAL_TOLERANCE, "{h} → {got}");
        assert!(calls <= MAX_TRIALS);
    }

    #[test]
    fn lid_search_gives_up_when_the_lowest_lid_falls_short() {
        let mut calls = 0;
        let out = search_lid(0.104, 0.12, 0.80, |h| {
            calls += 1;
            uniform(h)
        })
        .unwrap();
        assert_eq!(out, None);
        assert_eq!(calls, 1, "only the lowest lid is tried");
    }
}

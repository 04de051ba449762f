//! Consolidation (step 3 of the bed, module [`super`]): the settled pack integrated under the
//! scenario's own contact laws until at rest, optionally pressed by the compaction lid.
//!
//! The packing law has no cohesion. Switched to the soil's own law, a JKR soil pulls every
//! contact in to its equilibrium overlap δ₀ = a₀²/(3R*), a₀³ = 9πγR*²/E* (≈ 0.12 R at
//! γ = 61.55 J/m², G = 1 MPa), and the pack sinks; consolidating before trimming makes the
//! trimmed bed's bulk density that of the soil the run tills. The world holds the bin and its
//! walls with the scenario's laws (the soil–steel cohesion included), no tools and no explicit
//! particles; it steps at min(`time.step_fraction`, [`RELAX_STEP_FRACTION`]) of the Rayleigh step
//! — the synchronous JKR snap-in needs it, see [`crate::relax`] — halving it after a stop up to
//! [`RELAX_RETRIES`] times, and runs for at least a third of `bed.settle_time`, then until at
//! rest (the settling's criterion).
//!
//! With a lid ([`Lid`]): a rigid box of its own material (the bin material's elastic
//! properties, a frictionless cohesionless Hertz law against everything, so that nothing sticks
//! to it when it lifts) covering the footprint, lowered at constant speed from half a radius
//! above the pack to the lid height in `bed.settle_time`, held there for half of it and lifted
//! back in `bed.settle_time`, before the pack comes to rest. The lid's mean pressure on the pack
//! (force / footprint, Pa) is recorded at every tenth step and its peak reported.

use tilth_dem::bodies::{Body, BodyPart};
use tilth_dem::{DVec3, Diagnosis, World};
use tilth_geom::shapes::cuboid;
use tilth_geom::{MotionSchedule, MotionSegment};

use super::{bed_spec, settle_to_rest, size_distribution, BedError, Packing};
use crate::build;
use crate::relax::{RELAX_RETRIES, RELAX_STEP_FRACTION};
use crate::scenario::Scenario;

/// Name of the compaction lid's material in the consolidation world (not a scenario name).
pub const LID_MATERIAL: &str = "compaction_lid";

/// The compaction lid's stroke: its underside goes down to `height` (m above the floor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lid {
    pub height: f64,
}

/// A consolidated pack, at rest, untrimmed.
pub struct Consolidated {
    pub world: World,
    /// Largest mean lid pressure (Pa); 0 without a lid.
    pub peak_pressure_pa: f64,
    /// Travel of the lid (m); 0 without a lid.
    pub stroke_m: f64,
    pub warnings: Vec<String>,
}

/// Consolidate the pack of centres `positions` (m) and radii `radii` (m), pressed by `lid`
/// when given.
pub fn consolidate(
    scenario: &Scenario,
    positions: &[[f64; 3]],
    radii: &[f64],
    lid: Option<Lid>,
) -> Result<Consolidated, BedError> {
    let mut fraction = scenario.time.step_fraction.min(RELAX_STEP_FRACTION);
    let mut warnings = Vec::new();
    let mut attempt = 0;
    loop {
        match attempt_at(scenario, positions, radii, lid, fraction) {
            Ok(mut c) => {
                warnings.append(&mut c.warnings);
                c.warnings = warnings;
                return Ok(c);
            }
            Err(BedError::Diagnosis(d)) if attempt < RELAX_RETRIES => {
                warnings.push(format!(
                    "the bed's consolidation stopped at {fraction:.4} × the Rayleigh step ({d}); \
                     it was consolidated again at half the step"
                ));
                fraction *= 0.5;
                attempt += 1;
            }
            Err(e) => return Err(e),
        }
    }
}

/// The scenario's world for consolidation: its bin and laws, no tools and no particles, plus
/// the lid's material with a frictionless packing law against every material.
fn consolidation_scenario(scenario: &Scenario) -> Scenario {
    let mut c = scenario.clone();
    c.particles.clear();
    c.file_particles.clear();
    c.tools.clear();
    let steel = c.materials[&c.bin.material];
    c.materials.insert(LID_MATERIAL.into(), steel);
    let names: Vec<String> = c.materials.keys().cloned().collect();
    for m in names {
        c.interactions
            .insert(format!("{LID_MATERIAL}-{m}"), Packing::DENSE.law());
    }
    c
}

fn attempt_at(
    scenario: &Scenario,
    positions: &[[f64; 3]],
    radii: &[f64],
    lid: Option<Lid>,
    fraction: f64,
) -> Result<Consolidated, BedError> {
    let spec = bed_spec(scenario)?;
    let mut c = consolidation_scenario(scenario);
    // "until at rest" is measured on the exact engine, without sleeping particles
    c.performance.sleep = None;
    let mut world = build::world(&c)?;
    let mat = build::material_index(&c, &spec.material);
    for (p, &r) in positions.iter().zip(radii) {
        world.add_particle(DVec3::from_array(*p), r, mat)?;
    }
    let dt = world.time_step(fraction)?.dt;
    let (mut peak, mut stroke) = (0.0f64, 0.0);
    if let Some(lid) = lid {
        stroke = add_lid(&mut world, &c, positions, radii, lid)?;
        let end = (2.5 * spec.settle_time / dt).ceil() as u64;
        while world.steps() < end {
            world.run(dt, 10.min(end - world.steps()))?;
            let fz = world.bodies().first().map_or(0.0, |b| b.force().z);
            peak = peak.max(fz);
        }
        peak /= scenario.bin.size[0] * scenario.bin.size[1];
    }
    let (world, warning) = settle_to_rest(world, scenario, dt, 1.0 / 3.0)?;
    let warnings = warning.into_iter().collect();
    let (after, _) = super::in_id_order(world.particles());
    if after.len() != positions.len() {
        return Err(BedError::Diagnosis(Diagnosis {
            time: world.time(),
            step: world.steps(),
            particle_id: None,
            cause: format!(
                "consolidating the bed lost {} of {} particles",
                positions.len() - after.len(),
                positions.len()
            ),
            advice: "reduce time.step_fraction".into(),
        }));
    }
    Ok(Consolidated {
        world,
        peak_pressure_pa: peak,
        stroke_m: stroke,
        warnings,
    })
}

/// Highest particle surface, max(z + r), of centres (m) and radii (m); 0 for none.
pub(super) fn top_surface(positions: &[[f64; 3]], radii: &[f64]) -> f64 {
    positions
        .iter()
        .zip(radii)
        .map(|(p, r)| p[2] + r)
        .fold(0.0, f64::max)
}

/// Add the lid body (module doc) to `world` (of the consolidation scenario `c`); returns its
/// stroke (m).
fn add_lid(
    world: &mut World,
    c: &Scenario,
    positions: &[[f64; 3]],
    radii: &[f64],
    lid: Lid,
) -> Result<f64, BedError> {
    let spec = bed_spec(c)?;
    let [lx, ly, _] = c.bin.size;
    let r_max = size_distribution(&spec.radius).max_radius();
    let start = top_surface(positions, radii) + 0.5 * r_max;
    let stroke = (start - lid.height).max(0.0);
    let t = spec.settle_time;
    let v = stroke / t;
    let schedule = MotionSchedule::new(vec![
        MotionSegment::translation(0.0, t, DVec3::new(0.0, 0.0, -v)),
        MotionSegment::translation(1.5 * t, 2.5 * t, DVec3::new(0.0, 0.0, v)),
    ])
    .map_err(|e| BedError::Invalid(format!("compaction lid: {e}")))?;
    // a box 4 R_max thick overhanging the footprint by 2 R_max on every side (over periodic
    // boundaries too, where it is then endless for the particles)
    let thick = 4.0 * r_max;
    let overhang = 2.0 * r_max;
    let mesh = cuboid(
        "lid",
        DVec3::new(0.5 * lx, 0.5 * ly, 0.5 * thick),
        DVec3::new(0.5 * lx + overhang, 0.5 * ly + overhang, 0.5 * thick),
        (0.25 * lx.min(ly)).max(2.0 * r_max),
    )
    .map_err(|e| BedError::Invalid(format!("compaction lid: {e}")))?;
    let lid_mat = build::material_index(c, LID_MATERIAL) as u16;
    world.add_body(Body::new(
        "lid",
        vec![BodyPart::new("lid", mesh, lid_mat)],
        schedule,
        DVec3::new(0.0, 0.0, start),
    ))?;
    Ok(stroke)
}

//! From a validated [`Scenario`] to an engine [`World`]: materials and per-pair laws, the
//! simulation domain, the bin's floor and walls, explicitly placed particles (SPEC §2–3, §5).

use std::collections::BTreeMap;

use tilth_contact::{
    CohesionArea, Interaction, JkrVariant, LinearCohesion, Material, NormalModel, RollingModel,
};
use tilth_dem::{DVec3, DemError, Domain, MaterialTable, Wall, World, WorldConfig};

use crate::scenario::{
    CohesionAreaSpec, InteractionSpec, JkrVariantSpec, MaterialSpec, NormalKind, RollingSpec,
    Scenario,
};

/// The engine's material for a scenario material.
pub fn material(m: &MaterialSpec) -> Material {
    Material {
        density: m.density,
        poisson: m.poisson,
        shear_modulus: m.shear_modulus,
    }
}

/// Material names in table order (index = position), as the engine numbers them.
pub fn material_names(s: &Scenario) -> Vec<String> {
    s.materials.keys().cloned().collect()
}

/// The engine's interaction for a scenario interaction.
pub fn interaction(spec: &InteractionSpec) -> Interaction {
    Interaction {
        restitution: spec.restitution,
        static_friction: spec.static_friction,
        rolling_friction: spec.rolling_friction,
        normal: match spec.normal {
            NormalKind::Hertz => NormalModel::Hertz,
            NormalKind::Jkr => NormalModel::Jkr {
                surface_energy: spec.surface_energy.unwrap_or(0.0),
                variant: match spec.jkr_variant {
                    JkrVariantSpec::Edem => JkrVariant::Edem,
                    JkrVariantSpec::Hysteretic => JkrVariant::Hysteretic,
                },
            },
        },
        cohesion: spec.cohesion_energy_density.map(|k| LinearCohesion {
            energy_density: k,
            area: match spec.cohesion_area {
                CohesionAreaSpec::V1 => CohesionArea::V1,
                CohesionAreaSpec::V2 => CohesionArea::V2,
            },
        }),
        rolling: match spec.rolling {
            RollingSpec::None => RollingModel::None,
            RollingSpec::Cdt => RollingModel::Cdt,
        },
    }
}

/// The material table of a scenario (validated scenarios always have every pair).
pub fn material_table(s: &Scenario) -> Result<MaterialTable, DemError> {
    let names = material_names(s);
    let index: BTreeMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let materials: Vec<Material> = names.iter().map(|n| material(&s.materials[n])).collect();
    let mut pairs = Vec::new();
    for (key, spec) in &s.interactions {
        let (a, b) = Scenario::interaction_pair(key)
            .ok_or_else(|| DemError::Invalid(format!("interactions.{key}: not a pair key")))?;
        pairs.push(((index[a], index[b]), interaction(spec)));
    }
    MaterialTable::new(&materials, &pairs)
}

/// Index of a material name.
pub fn material_index(s: &Scenario, name: &str) -> usize {
    s.materials
        .keys()
        .position(|k| k == name)
        .expect("validated material name")
}

/// The simulation domain: the bin's footprint × [0, domain height], periodic where asked.
pub fn domain(s: &Scenario) -> Result<Domain, DemError> {
    let b = &s.bin;
    let top = b.domain_height.unwrap_or(4.0 * b.size[2]);
    let periodic = [
        b.periodic.iter().any(|a| a == "x"),
        b.periodic.iter().any(|a| a == "y"),
        false,
    ];
    // Walled sides get a margin: soft cohesive soil pressed against a wall by a tool can
    // overlap it by more than a radius (the wall is a half-space and still pushes it back),
    // and such a particle has not left the bin.
    let pad = |a: usize| {
        if a < 2 && periodic[a] {
            0.0
        } else {
            WALL_MARGIN
        }
    };
    let lo = DVec3::new(-pad(0), -pad(1), -pad(2));
    let hi = DVec3::new(b.size[0] + pad(0), b.size[1] + pad(1), top);
    Domain::new(lo, hi, periodic)
}

/// Distance the domain extends beyond each bin wall (m).
pub const WALL_MARGIN: f64 = 0.01;

/// The bin's static walls: the floor, and side walls on the non-periodic horizontal axes, on
/// the bin's faces (the domain extends [`WALL_MARGIN`] beyond them).
pub fn bin_walls(s: &Scenario, domain: &Domain) -> Result<Vec<Wall>, DemError> {
    let steel = material_index(s, &s.bin.material) as u16;
    let hi = DVec3::new(s.bin.size[0], s.bin.size[1], domain.hi.z);
    let walls = Wall::bin(DVec3::ZERO, hi, steel, false)?;
    Ok(walls
        .into_iter()
        .filter(|w| {
            let periodic_side = (domain.periodic[0] && w.name.starts_with("wall_x"))
                || (domain.periodic[1] && w.name.starts_with("wall_y"));
            !periodic_side
        })
        .collect())
}

/// A world holding the scenario's materials, domain, bin walls and explicit particles (the bed
/// and the tools are added by their own modules).
pub fn world(s: &Scenario) -> Result<World, DemError> {
    let domain = domain(s)?;
    let mut config = WorldConfig::new(domain);
    config.gravity = DVec3::from_array(s.gravity);
    config.threads = s.threads;
    config.max_overlap_fraction = s.safety.max_overlap_fraction;
    config.max_geometry_overlap_fraction = s.safety.max_geometry_overlap_fraction;
    config.skin = s.performance.skin;
    config.body_skin = s.performance.body_skin;
    // sleep is the CPU engine's speed-up: the GPU backend steps every particle (the exact
    // engine), so its runs do not fall back to the CPU for it
    let cpu = s.performance.backend == crate::scenario::Backend::Cpu;
    config.sleep = s
        .performance
        .sleep
        .filter(|_| cpu)
        .map(|sl| tilth_dem::Sleep {
            speed: sl.speed,
            steps: sl.steps,
            force_change: sl.force_change,
            balance: sl.balance,
            start_s: if sl.after_motion {
                crate::tools::motion_end_s(s)
            } else {
                0.0
            },
        });
    let mut world = World::new(config, material_table(s)?)?;
    for w in bin_walls(s, &domain)? {
        world.add_wall(w)?;
    }
    for p in s.particles.iter().chain(&s.file_particles) {
        let id = world.add_particle(
            DVec3::from_array(p.position),
            p.radius,
            material_index(s, &p.material),
        )?;
        let slot = world.particles().index_of(id).expect("just added");
        let parts = world.particles_mut();
        parts.vel[slot] = DVec3::from_array(p.velocity);
        parts.omega[slot] = DVec3::from_array(p.angular_velocity);
    }
    Ok(world)
}

//! Range checks of a parsed [`Scenario`] (SPEC §8): every problem is collected, each naming the
//! dotted field, the value and the allowed range.

// `!(a > b)` is deliberate throughout: a NaN must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::collections::BTreeSet;

use crate::scenario::{
    FieldError, NormalKind, RadiusDistribution, RadiusSpec, Scenario, ToolShape, ZoneBoxSpec,
};

/// Collects field errors with a dotted-path prefix.
struct Checker {
    errors: Vec<FieldError>,
}

impl Checker {
    fn push(&mut self, field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) {
        self.errors.push(FieldError {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        });
    }

    /// value > 0 and finite
    fn positive(&mut self, field: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.push(field, v, "> 0 (finite)");
        }
    }

    /// value ≥ 0 and finite
    fn non_negative(&mut self, field: &str, v: f64) {
        if !(v.is_finite() && v >= 0.0) {
            self.push(field, v, ">= 0 (finite)");
        }
    }

    /// lo < value ≤ hi
    fn half_open(&mut self, field: &str, v: f64, lo: f64, hi: f64) {
        if !(v > lo && v <= hi) {
            self.push(field, v, format!("({lo}, {hi}]"));
        }
    }

    /// lo < value < hi
    fn open(&mut self, field: &str, v: f64, lo: f64, hi: f64) {
        if !(v > lo && v < hi) {
            self.push(field, v, format!("({lo}, {hi})"));
        }
    }

    fn finite3(&mut self, field: &str, v: [f64; 3]) {
        if v.iter().any(|c| !c.is_finite()) {
            self.push(field, format!("{v:?}"), "finite numbers");
        }
    }

    fn material(&mut self, field: &str, name: &str, s: &Scenario) {
        if !s.materials.contains_key(name) {
            let known: Vec<&str> = s.materials.keys().map(String::as_str).collect();
            self.push(
                field,
                format!("{name:?}"),
                format!("one of the materials {known:?}"),
            );
        }
    }
}

/// All problems of a scenario.
pub fn scenario(s: &Scenario) -> Vec<FieldError> {
    let mut c = Checker { errors: Vec::new() };

    if s.name.trim().is_empty()
        || !s
            .name
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
    {
        c.push(
            "name",
            format!("{:?}", s.name),
            "non-empty, letters, digits, '-', '_', '.'",
        );
    }
    if s.threads == 0 || s.threads > 1024 {
        c.push("threads", s.threads, "1..=1024");
    }

    // time
    let t = &s.time;
    c.half_open("time.step_fraction", t.step_fraction, 0.0, 1.0);
    c.positive("time.duration", t.duration);
    c.non_negative("time.relax_time", t.relax_time);
    if !(t.relax_jitter >= 0.0 && t.relax_jitter <= 0.1) {
        c.push(
            "time.relax_jitter",
            t.relax_jitter,
            "0..=0.1 m/s (a stir well below the tool's speeds)",
        );
    }
    c.positive("time.save_interval", t.save_interval);
    if t.save_interval.is_finite() && t.duration.is_finite() && t.save_interval > t.duration {
        c.push(
            "time.save_interval",
            t.save_interval,
            format!("<= time.duration = {}", t.duration),
        );
    }
    if let Some(ci) = t.checkpoint_interval {
        c.positive("time.checkpoint_interval", ci);
    }
    c.finite3("gravity", s.gravity);

    // materials
    if s.materials.is_empty() {
        c.push("materials", "{}", "at least one material");
    }
    for (name, m) in &s.materials {
        let f = |k: &str| format!("materials.{name}.{k}");
        if name.contains('-') || name.is_empty() {
            c.push(
                format!("materials.{name}"),
                format!("{name:?}"),
                "a name without '-'",
            );
        }
        c.positive(&f("density"), m.density);
        c.open(&f("poisson"), m.poisson, -1.0, 0.5);
        c.positive(&f("shear_modulus"), m.shear_modulus);
    }

    // interactions: every unordered pair of materials exactly once
    let mut seen = BTreeSet::new();
    for (key, ia) in &s.interactions {
        let f = |k: &str| format!("interactions.{key}.{k}");
        match Scenario::interaction_pair(key) {
            None => c.push(
                format!("interactions.{key}"),
                format!("{key:?}"),
                "a key \"a-b\" naming two materials",
            ),
            Some((a, b)) => {
                c.material(&format!("interactions.{key}"), a, s);
                c.material(&format!("interactions.{key}"), b, s);
                let pair = if a <= b { (a, b) } else { (b, a) };
                if !seen.insert(pair) {
                    c.push(
                        format!("interactions.{key}"),
                        format!("{key:?}"),
                        "each material pair once",
                    );
                }
            }
        }
        c.half_open(&f("restitution"), ia.restitution, 0.0, 1.0);
        c.non_negative(&f("static_friction"), ia.static_friction);
        c.non_negative(&f("rolling_friction"), ia.rolling_friction);
        match (ia.normal, ia.surface_energy) {
            (NormalKind::Jkr, None) => c.push(
                f("surface_energy"),
                "missing",
                "a value >= 0 J/m² with normal = \"jkr\"",
            ),
            (NormalKind::Jkr, Some(g)) => c.non_negative(&f("surface_energy"), g),
            (NormalKind::Hertz, Some(g)) => c.push(
                f("surface_energy"),
                g,
                "only with normal = \"jkr\" (this interaction is \"hertz\")",
            ),
            (NormalKind::Hertz, None) => {}
        }
        if let Some(k) = ia.cohesion_energy_density {
            c.non_negative(&f("cohesion_energy_density"), k);
        }
    }
    let names: Vec<&String> = s.materials.keys().collect();
    for (i, a) in names.iter().enumerate() {
        for b in &names[i..] {
            let pair = if a <= b {
                (a.as_str(), b.as_str())
            } else {
                (b.as_str(), a.as_str())
            };
            if !seen.contains(&pair) {
                c.push(
                    "interactions",
                    format!("no entry for {a}-{b}"),
                    "an interaction for every pair of materials",
                );
            }
        }
    }

    // bin
    let bin = &s.bin;
    for (k, v) in ["x", "y", "z"].iter().zip(bin.size) {
        c.positive(&format!("bin.size.{k}"), v);
    }
    c.material("bin.material", &bin.material, s);
    let domain_height = bin.domain_height.unwrap_or(4.0 * bin.size[2]);
    if let Some(h) = bin.domain_height {
        if !(h.is_finite() && h >= bin.size[2]) {
            c.push(
                "bin.domain_height",
                h,
                format!(">= bin.size.z = {}", bin.size[2]),
            );
        }
    }
    for (i, axis) in bin.periodic.iter().enumerate() {
        if axis != "x" && axis != "y" {
            c.push(
                format!("bin.periodic[{i}]"),
                format!("{axis:?}"),
                "\"x\" or \"y\"",
            );
        }
    }

    // bed
    if let Some(bed) = &s.bed {
        c.material("bed.material", &bed.material, s);
        match bed.radius {
            RadiusSpec::Fixed(r) => c.positive("bed.radius", r),
            RadiusSpec::Distribution(RadiusDistribution::Uniform { min, max }) => {
                c.positive("bed.radius.min", min);
                if !(max >= min) {
                    c.push("bed.radius.max", max, format!(">= bed.radius.min = {min}"));
                }
            }
            RadiusSpec::Distribution(RadiusDistribution::Normal {
                mean,
                std_dev,
                min,
                max,
            }) => {
                c.positive("bed.radius.mean", mean);
                c.non_negative("bed.radius.std_dev", std_dev);
                c.positive("bed.radius.min", min);
                if !(min <= mean && mean <= max) {
                    c.push(
                        "bed.radius.mean",
                        mean,
                        format!("[min = {min}, max = {max}]"),
                    );
                }
            }
        }
        c.positive("bed.bulk_density", bed.bulk_density);
        if let Some(m) = s.materials.get(&bed.material) {
            // no packing of equal spheres exceeds Kepler's π/√18 ≈ 0.7405 solid fraction
            // (settling reaches ~0.64, random close packing; the compaction lid goes beyond)
            let phi = bed.bulk_density / m.density;
            let kepler = std::f64::consts::PI / 18f64.sqrt();
            if phi.is_finite() && phi > kepler {
                c.push(
                    "bed.bulk_density",
                    bed.bulk_density,
                    format!(
                        "<= 0.7405 × materials.{}.density = {:.0} kg/m³ (the densest sphere \
                         packing)",
                        bed.material,
                        kepler * m.density
                    ),
                );
            }
        }
        c.positive("bed.height", bed.height);
        if bed.height.is_finite() && bed.height > bin.size[2] {
            c.push(
                "bed.height",
                bed.height,
                format!("<= bin.size.z = {}", bin.size[2]),
            );
        }
        c.non_negative("bed.settle_time", bed.settle_time);
    }

    // explicit particles, inline and from the CSV file (its data rows start at line 2)
    let file = s.particles_file.as_deref().unwrap_or("");
    let listed = s
        .particles
        .iter()
        .enumerate()
        .map(|(i, p)| (format!("particles[{i}]"), p))
        .chain(
            s.file_particles
                .iter()
                .enumerate()
                .map(|(i, p)| (format!("particles_file ({file} line {})", i + 2), p)),
        );
    for (name, p) in listed {
        let f = |k: &str| format!("{name}.{k}");
        c.positive(&f("radius"), p.radius);
        c.material(&f("material"), &p.material, s);
        c.finite3(&f("velocity"), p.velocity);
        c.finite3(&f("angular_velocity"), p.angular_velocity);
        let inside = (0..2).all(|k| p.position[k] >= 0.0 && p.position[k] <= bin.size[k])
            && p.position[2] >= 0.0
            && p.position[2] <= domain_height;
        if !inside {
            c.push(
                f("position"),
                format!("{:?}", p.position),
                format!(
                    "inside the domain [0, {}] × [0, {}] × [0, {}] m",
                    bin.size[0], bin.size[1], domain_height
                ),
            );
        }
    }
    if s.bed.is_none() && s.particles.is_empty() && s.file_particles.is_empty() {
        c.push(
            "bed",
            "missing",
            "a [bed], at least one [[particles]] entry or a particles_file",
        );
    }

    // tools
    let mut tool_names = BTreeSet::new();
    for (i, tool) in s.tools.iter().enumerate() {
        let f = |k: &str| format!("tools[{i}].{k}");
        if !tool_names.insert(tool.name.as_str()) {
            c.push(f("name"), format!("{:?}", tool.name), "unique among tools");
        }
        c.material(&f("material"), &tool.material, s);
        c.finite3(&f("position"), tool.position);
        match &tool.shape {
            ToolShape::RotaryTiller { .. } => {}
            ToolShape::Stl { file, scale } => {
                if file.is_empty() {
                    c.push(f("file"), "\"\"", "a path to an STL file");
                }
                c.positive(&f("scale"), *scale);
            }
            ToolShape::Plate { length, width } => {
                c.positive(&f("length"), *length);
                c.positive(&f("width"), *width);
            }
            ToolShape::Box { size } => {
                for (k, v) in ["x", "y", "z"].iter().zip(size) {
                    c.positive(&f(&format!("size.{k}")), *v);
                }
            }
        }
        for (j, seg) in tool.motion.iter().enumerate() {
            let g = |k: &str| format!("tools[{i}].motion[{j}].{k}");
            c.non_negative(&g("start"), seg.start);
            if !(seg.end > seg.start) {
                c.push(g("end"), seg.end, format!("> start = {}", seg.start));
            }
            c.finite3(&g("velocity"), seg.velocity);
            c.finite3(&g("axis_point"), seg.axis_point);
            if !seg.angular_velocity.is_finite() {
                c.push(
                    g("angular_velocity"),
                    seg.angular_velocity,
                    "a finite number (rad/s)",
                );
            }
            let norm = seg.axis.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                c.push(g("axis"), format!("{:?}", seg.axis), "a non-zero direction");
            }
        }
    }

    // zones
    if s.zones.layout != "paper" && s.zones.layout != "none" {
        c.push(
            "zones.layout",
            format!("{:?}", s.zones.layout),
            "\"paper\" or \"none\"",
        );
    }
    let mut boxes: Vec<(String, &ZoneBoxSpec)> = Vec::new();
    for (i, b) in s.zones.boxes.iter().enumerate() {
        let f = |k: &str| format!("zones.box[{i}].{k}");
        c.finite3(&f("min"), b.min);
        c.finite3(&f("max"), b.max);
        if (0..3).any(|k| b.max[k] <= b.min[k]) {
            c.push(
                f("max"),
                format!("{:?}", b.max),
                format!("> min = {:?} on every axis", b.min),
            );
        }
        boxes.push((format!("zones.box[{i}]"), b));
    }
    for i in 0..boxes.len() {
        for j in 0..i {
            let (a, b) = (boxes[i].1, boxes[j].1);
            if (0..3).all(|k| a.min[k] < b.max[k] && b.min[k] < a.max[k]) {
                c.push(
                    boxes[i].0.clone(),
                    format!("{:?}", a.name),
                    format!("a box not overlapping {} ({:?})", boxes[j].0, b.name),
                );
            }
        }
    }

    c.non_negative("sensors.shell_distance", s.sensors.shell_distance);
    if let Some(iv) = s.sensors.interval {
        c.positive("sensors.interval", iv);
        if iv.is_finite() && s.time.duration.is_finite() && iv > s.time.duration {
            c.push(
                "sensors.interval",
                iv,
                format!("<= time.duration = {}", s.time.duration),
            );
        }
    }
    let r = &s.sensors.response;
    c.positive("sensors.response.window", r.window);
    c.positive("sensors.response.rest_speed", r.rest_speed);
    c.non_negative("sensors.response.rest_time", r.rest_time);
    for (i, &tp) in s.output.pictures.iter().enumerate() {
        if !(tp >= 0.0 && tp <= s.time.duration) {
            c.push(
                format!("output.pictures[{i}]"),
                tp,
                format!("[0, time.duration = {}] s", s.time.duration),
            );
        }
    }
    if let Some(b) = &s.output.slab {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            if !(b.min[k].is_finite() && b.max[k].is_finite() && b.min[k] < b.max[k]) {
                c.push(
                    format!("output.slab.max[{k}]"),
                    b.max[k],
                    format!(
                        "a finite value above output.slab.min[{k}] = {} m ({axis})",
                        b.min[k]
                    ),
                );
            }
        }
        if s.output.pictures.is_empty() {
            c.push(
                "output.pictures",
                "[]",
                "at least one time: the slab is exported at the picture times",
            );
        }
    }
    c.open(
        "safety.max_overlap_fraction",
        s.safety.max_overlap_fraction,
        0.0,
        2.0,
    );
    c.half_open(
        "safety.max_geometry_overlap_fraction",
        s.safety.max_geometry_overlap_fraction,
        0.0,
        1.0,
    );
    if let Some(skin) = s.performance.skin {
        let r_max = max_radius(s);
        c.half_open("performance.skin", skin, 0.0, 2.0 * r_max);
    }
    if let Some(skin) = s.performance.body_skin {
        c.half_open("performance.body_skin", skin, 0.0, 0.1);
    }
    if let Some(sl) = s.performance.sleep {
        c.half_open("performance.sleep.speed", sl.speed, 0.0, 0.1);
        c.half_open(
            "performance.sleep.force_change",
            sl.force_change,
            0.0,
            1000.0,
        );
        c.half_open("performance.sleep.balance", sl.balance, 0.0, 1.0);
        if !(1..=1_000_000).contains(&sl.steps) {
            c.push("performance.sleep.steps", sl.steps, "[1, 1000000]");
        }
    }

    c.errors
}

/// The largest particle radius the scenario can make (m): the bed's and the explicit ones'.
fn max_radius(s: &Scenario) -> f64 {
    let bed = s.bed.as_ref().map_or(0.0, |b| b.radius.max_radius());
    s.particles
        .iter()
        .chain(&s.file_particles)
        .map(|p| p.radius)
        .fold(bed, f64::max)
}

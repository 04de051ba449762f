//! The check of everything a run will need, before anything is written or allocated (issue 16):
//! used by `tilth scenario check`, at the start of `tilth run` and `tilth bed make`, and by
//! `tilth calibrate plan` for every run's scenario.
//!
//! Beyond the field ranges of [`Scenario::validate`]:
//! - STL tools: a missing, unreadable, truncated or empty file, or a non-finite vertex, is an
//!   error; degenerate (zero-area) triangles and an open mesh (edges of one triangle only) are
//!   warnings naming the file and the triangle (0-based, in file order);
//! - explicit particles: two that overlap by more than [`OVERLAP_TOLERANCE`] of the smaller
//!   radius, or one whose sphere crosses the bin's floor or a wall;
//! - a tool that stays outside the simulation domain for its whole schedule;
//! - sizes and costs ([`Estimate`]): the particles a bed will make, the memory the run needs,
//!   the time step and the number of steps, and the run time at the measured speed. What
//!   cannot fit in this machine's memory, or needs more than [`MAX_STEPS`] steps, is an error;
//!   a run estimated above [`RUN_TIME_LIMIT_S`] needs `--yes`. The numbers are arithmetic on
//!   the scenario: nothing is allocated to find them.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::Path;

use tilth_dem::DVec3;

use crate::run::{Observer, RunError, RunOptions};
use crate::rundir::{DirMode, Provenance, ScenarioRecord};
use crate::scenario::{FieldError, RadiusDistribution, RadiusSpec, Scenario, ToolShape};

/// Overlap of two explicit particles, as a fraction of the smaller radius, above which they are
/// refused (or above `safety.max_overlap_fraction`, if smaller): far beyond any contact at rest
/// (a JKR contact of the paper's soil rests at 0.1–0.3 R; shipped blocks are packed at a few
/// per cent), such a pair is thrown apart at step 0 or stops the run there.
pub const OVERLAP_TOLERANCE: f64 = 0.5;

/// Runs estimated longer than this (s; one day) start only with `--yes`.
pub const RUN_TIME_LIMIT_S: f64 = 86_400.0;

/// The most steps a run may take (well inside u64 and exactly countable in f64).
pub const MAX_STEPS: f64 = 1e15;

/// Memory one particle needs in the engine, bytes: its state (≈ 260 B), its neighbour list
/// with contact histories, cells and sort buffers; rounded up.
pub const BYTES_PER_PARTICLE: f64 = 1024.0;

/// Memory one tool triangle needs, bytes: vertices, indices, neighbours, normals, regions,
/// its share of the BVH; rounded up.
pub const BYTES_PER_TRIANGLE: f64 = 256.0;

/// Particle-steps per second of one thread, as measured on the development machine (README:
/// the paper-scale run at 3.1 M particle-steps/s on 2 cores); `TILTH_SPEED` (particle-steps
/// per second of the whole run) replaces it with the speed measured on this machine (e.g.
/// `particle_steps_per_s` of a summary, or `tilth bench`).
pub const MEASURED_SPEED_PER_THREAD: f64 = 1.5e6;

/// The insertion fills this much more than the bed needs (the bed maker's `FILL_SURPLUS`).
const FILL_SURPLUS: f64 = 1.08;
/// The densest solid fraction the insertion provides for (the bed maker's).
const FILL_SOLID_FRACTION: f64 = 0.645;

/// What the check found.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub errors: Vec<FieldError>,
    pub warnings: Vec<String>,
    pub estimate: Option<Estimate>,
}

impl Report {
    /// The errors as one message (`None` when there are none), in the form of
    /// [`crate::ScenarioError::Invalid`].
    pub fn error_text(&self, origin: &str) -> Option<String> {
        (!self.errors.is_empty()).then(|| {
            crate::ScenarioError::Invalid {
                origin: origin.to_string(),
                errors: self.errors.clone(),
            }
            .to_string()
        })
    }

    /// The refusal of a run above [`RUN_TIME_LIMIT_S`], when it is one.
    pub fn time_limit_text(&self) -> Option<String> {
        let e = self.estimate.as_ref()?;
        (e.run_time_s > RUN_TIME_LIMIT_S).then(|| {
            format!(
                "the run is estimated at {} ({:.3e} particles × {:.3e} steps at {:.3e} \
                 particle-steps/s), above the limit of {}: pass --yes to start it anyway, or \
                 shorten time.duration, coarsen the particles or raise time.step_fraction",
                duration_text(e.run_time_s),
                e.particles(),
                e.steps + e.relax_steps,
                e.speed,
                duration_text(RUN_TIME_LIMIT_S)
            )
        })
    }
}

/// Sizes and costs of a run, from arithmetic on the scenario.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Estimate {
    /// Particles the bed maker will insert, or with `bed.file` the settled bed the spec
    /// describes (the bin's volume at the bulk density); 0 without a bed.
    pub bed_particles: f64,
    /// The bed is read from `bed.file`.
    pub bed_saved: bool,
    /// Explicit particles (inline and from the CSV file).
    pub explicit_particles: usize,
    /// Triangles of the tools (estimated for the rotary tiller).
    pub tool_triangles: f64,
    /// Memory the run needs, bytes.
    pub memory_bytes: f64,
    /// This machine's memory, bytes (`/proc/meminfo`), when known.
    pub memory_total: Option<f64>,
    pub memory_available: Option<f64>,
    /// Rayleigh step of the smallest particle (s) and the run's step.
    pub rayleigh_dt_s: f64,
    pub dt_s: f64,
    /// Steps of the run (f64: never saturates) and of the relaxation before it.
    pub steps: f64,
    pub relax_steps: f64,
    /// Particle-steps per second assumed, and where it comes from.
    pub speed: f64,
    pub speed_source: String,
    /// Estimated wall time of the run's stepping (s), bed making not included.
    pub run_time_s: f64,
}

impl Estimate {
    /// Particles of the run.
    pub fn particles(&self) -> f64 {
        self.bed_particles + self.explicit_particles as f64
    }

    /// One paragraph for the user.
    pub fn text(&self) -> String {
        let mut t = format!("estimate: {:.0} particles", self.particles());
        if self.bed_particles > 0.0 {
            let bed = if self.bed_saved {
                "a saved bed of"
            } else {
                "the bed maker inserts"
            };
            let _ = write!(
                t,
                " ({bed} ≈ {:.0}, {} explicit)",
                self.bed_particles, self.explicit_particles
            );
        }
        let _ = write!(t, ", ≈ {} of memory", bytes_text(self.memory_bytes));
        if let Some(m) = self.memory_total {
            let _ = write!(t, " (this machine has {})", bytes_text(m));
        }
        let _ = write!(
            t,
            "; Δt = {:.4e} s (Rayleigh step {:.4e} s), {:.4e} steps",
            self.dt_s, self.rayleigh_dt_s, self.steps
        );
        if self.relax_steps > 0.0 {
            let _ = write!(t, " + {:.3e} relaxing the bed", self.relax_steps);
        }
        let _ = write!(
            t,
            "; ≈ {} of stepping at {:.3e} particle-steps/s ({})",
            duration_text(self.run_time_s),
            self.speed,
            self.speed_source
        );
        t
    }
}

/// `1.2 GB`.
pub fn bytes_text(b: f64) -> String {
    if !b.is_finite() {
        return format!("{b} bytes");
    }
    for (unit, size) in [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)] {
        if b >= size {
            return format!("{:.1} {unit}", b / size);
        }
    }
    format!("{b:.0} bytes")
}

/// `3.2 h`.
pub fn duration_text(s: f64) -> String {
    if !s.is_finite() {
        format!("{s} s")
    } else if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s < 3.2e9 {
        format!("{:.1} days", s / 86_400.0)
    } else {
        format!("{:.2e} years", s / 3.156e7)
    }
}

/// (MemTotal, MemAvailable) of this machine, bytes.
pub fn memory() -> (Option<f64>, Option<f64>) {
    let Ok(text) = std::fs::read_to_string("/proc/meminfo") else {
        return (None, None);
    };
    let field = |k: &str| {
        text.lines()
            .find(|l| l.starts_with(k))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse::<f64>().ok())
            .map(|kb| kb * 1024.0)
    };
    (field("MemTotal:"), field("MemAvailable:"))
}

/// Collects errors and warnings.
struct Found {
    errors: Vec<FieldError>,
    warnings: Vec<String>,
}

impl Found {
    fn error(
        &mut self,
        field: impl Into<String>,
        value: impl ToString,
        allowed: impl Into<String>,
    ) {
        self.errors.push(FieldError {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        });
    }
}

/// Everything [`Scenario::validate`] does not see (module doc). `s` must be valid.
pub fn check(s: &Scenario) -> Report {
    let mut f = Found {
        errors: Vec::new(),
        warnings: Vec::new(),
    };
    let stl_ok = check_stl_tools(s, &mut f);
    check_particles(s, &mut f);
    let (tool_triangles, tiller_ok) = tool_triangles(s, &mut f);
    let estimate = estimate(s, tool_triangles, &mut f);
    if stl_ok && tiller_ok {
        check_tools_in_domain(s, &mut f);
        check_tools_near_walls(s, &mut f);
    }
    Report {
        errors: f.errors,
        warnings: f.warnings,
        estimate: Some(estimate),
    }
}

/// What [`inspect_stl`] found in a readable STL file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StlInfo {
    pub triangles: usize,
    /// Zero-area triangles (0-based, file order).
    pub degenerate: Vec<usize>,
    /// Edges of one triangle only, and the first triangle with one.
    pub boundary_edges: usize,
    pub first_open_triangle: Option<usize>,
    /// Edges shared by more than two triangles.
    pub non_manifold_edges: usize,
}

/// Read an STL file (ASCII or binary) as the engine will, without building a mesh: an error
/// (words) when it is missing, unreadable, truncated, holds no triangle or a non-finite vertex.
pub fn inspect_stl(path: &Path) -> Result<StlInfo, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot be read: {e}"))?;
    let tris = stl_triangles(&bytes)?;
    if tris.is_empty() {
        return Err("holds no triangle".into());
    }
    for (i, t) in tris.iter().enumerate() {
        if t.iter().flatten().any(|c| !c.is_finite()) {
            return Err(format!(
                "triangle {i} (0-based) has a non-finite vertex {t:?}"
            ));
        }
    }
    // weld as the reader does (1e-7 m), then look at areas and edges
    let mut ids: HashMap<[i64; 3], u32> = HashMap::new();
    let mut key_of = |v: [f32; 3]| -> u32 {
        let k = v.map(|c| (c as f64 / tilth_geom::DEFAULT_WELD_TOLERANCE).round() as i64);
        let n = ids.len() as u32;
        *ids.entry(k).or_insert(n)
    };
    let mut info = StlInfo {
        triangles: tris.len(),
        ..Default::default()
    };
    let mut edges: HashMap<(u32, u32), (u32, usize)> = HashMap::new();
    for (i, t) in tris.iter().enumerate() {
        let idx = t.map(&mut key_of);
        let c = t.map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64));
        let cross = (c[1] - c[0]).cross(c[2] - c[0]).length();
        let scale = (c[1] - c[0])
            .length_squared()
            .max((c[2] - c[0]).length_squared());
        if idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2] || cross <= 1e-14 * scale {
            info.degenerate.push(i);
            continue;
        }
        for k in 0..3 {
            let (a, b) = (idx[k], idx[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, i));
            e.0 += 1;
        }
    }
    for &(n, first) in edges.values() {
        if n == 1 {
            info.boundary_edges += 1;
            info.first_open_triangle =
                Some(info.first_open_triangle.map_or(first, |t| t.min(first)));
        } else if n > 2 {
            info.non_manifold_edges += 1;
        }
    }
    Ok(info)
}

/// The triangles of an STL file's bytes (f32 corners), or why they cannot be read.
fn stl_triangles(bytes: &[u8]) -> Result<Vec<[[f32; 3]; 3]>, String> {
    let binary_count = (bytes.len() >= 84)
        .then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize);
    let consistent_binary = binary_count.is_some_and(|n| bytes.len() == 84 + 50 * n);
    let looks_ascii = bytes.starts_with(b"solid") && !consistent_binary;
    if looks_ascii {
        return ascii_triangles(bytes);
    }
    let Some(n) = binary_count else {
        return Err(format!(
            "truncated: {} bytes, shorter than the 84-byte header of a binary STL file",
            bytes.len()
        ));
    };
    let complete = (bytes.len() - 84) / 50;
    if complete < n {
        return Err(format!(
            "truncated: its header announces {n} triangles, the file holds {complete} complete \
             ones ({} bytes, {} expected)",
            bytes.len(),
            84 + 50 * n
        ));
    }
    if bytes.len() != 84 + 50 * n {
        return Err(format!(
            "{} bytes after the {n} triangles its header announces: not a binary STL file",
            bytes.len() - 84 - 50 * n
        ));
    }
    Ok((0..n)
        .map(|i| {
            let at = 84 + 50 * i + 12;
            let f = |k: usize| {
                let o = at + 4 * k;
                f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]])
            };
            [[f(0), f(1), f(2)], [f(3), f(4), f(5)], [f(6), f(7), f(8)]]
        })
        .collect())
}

fn ascii_triangles(bytes: &[u8]) -> Result<Vec<[[f32; 3]; 3]>, String> {
    let text = String::from_utf8_lossy(bytes);
    let mut toks = text.split_whitespace();
    let mut verts: Vec<[f32; 3]> = Vec::new();
    let mut facets = 0usize;
    let mut ended = false;
    while let Some(t) = toks.next() {
        match t {
            "vertex" => {
                let mut v = [0f32; 3];
                for c in &mut v {
                    let w = toks.next().ok_or_else(|| {
                        format!("truncated: the file ends inside facet {facets} (0-based)")
                    })?;
                    *c = w
                        .parse()
                        .map_err(|_| format!("facet {facets} (0-based): `{w}` is not a number"))?;
                }
                verts.push(v);
            }
            "endfacet" => {
                if verts.len() != 3 * (facets + 1) {
                    return Err(format!(
                        "facet {facets} (0-based) has {} vertices, not 3",
                        verts.len() - 3 * facets
                    ));
                }
                facets += 1;
            }
            "endsolid" => {
                ended = true;
                break;
            }
            _ => {}
        }
    }
    if verts.len() != 3 * facets {
        return Err(format!(
            "truncated: the file ends inside facet {facets} (0-based)"
        ));
    }
    if !ended {
        return Err(format!(
            "truncated: no `endsolid` after its {facets} facets"
        ));
    }
    Ok(verts.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// STL tools; false when one cannot be read.
fn check_stl_tools(s: &Scenario, f: &mut Found) -> bool {
    let mut ok = true;
    for (i, t) in s.tools.iter().enumerate() {
        let ToolShape::Stl { file, .. } = &t.shape else {
            continue;
        };
        let field = format!("tools[{i}].file");
        match inspect_stl(Path::new(file)) {
            Err(why) => {
                ok = false;
                f.error(
                    field,
                    file,
                    format!("a readable STL file with triangles: {why}"),
                );
            }
            Ok(info) => {
                if !info.degenerate.is_empty() {
                    let shown: Vec<String> = info
                        .degenerate
                        .iter()
                        .take(8)
                        .map(|k| k.to_string())
                        .collect();
                    f.warnings.push(format!(
                        "{field} = {file}: {} degenerate (zero-area) triangle(s) of {}, dropped \
                         when read: triangle {}{} (0-based, file order)",
                        info.degenerate.len(),
                        info.triangles,
                        shown.join(", "),
                        if info.degenerate.len() > 8 {
                            ", …"
                        } else {
                            ""
                        }
                    ));
                }
                if let Some(t0) = info.first_open_triangle {
                    f.warnings.push(format!(
                        "{field} = {file}: open mesh: {} edge(s) belong to one triangle only, \
                         the first at triangle {t0} (0-based); particles can reach the inside \
                         of an open surface",
                        info.boundary_edges
                    ));
                }
                if info.non_manifold_edges > 0 {
                    f.warnings.push(format!(
                        "{field} = {file}: {} edge(s) are shared by more than two triangles",
                        info.non_manifold_edges
                    ));
                }
            }
        }
    }
    ok
}

/// Explicit particles: overlaps, and spheres crossing the bin's floor or walls.
fn check_particles(s: &Scenario, f: &mut Found) {
    let file = s.particles_file.as_deref().unwrap_or("");
    let name = |k: usize| {
        if k < s.particles.len() {
            format!("particles[{k}]")
        } else {
            format!("particles_file ({file} line {})", k - s.particles.len() + 2)
        }
    };
    let all: Vec<_> = s.particles.iter().chain(&s.file_particles).collect();
    if all.is_empty() {
        return;
    }
    let periodic = |a: &str| s.bin.periodic.iter().any(|p| p == a);
    let mut outside = 0usize;
    for (k, p) in all.iter().enumerate() {
        let r = p.radius;
        let eps = 1e-9 * r;
        let mut why = None;
        for (a, axis) in ["x", "y"].iter().enumerate() {
            if periodic(axis) {
                continue;
            }
            if p.position[a] - r < -eps {
                why = Some(format!("crosses the wall {axis} = 0"));
            } else if p.position[a] + r > s.bin.size[a] + eps {
                why = Some(format!("crosses the wall {axis} = {} m", s.bin.size[a]));
            }
        }
        if p.position[2] - r < -eps {
            why = Some("crosses the floor z = 0".into());
        }
        if let Some(w) = why {
            outside += 1;
            if outside <= 10 {
                f.error(
                    format!("{}.position", name(k)),
                    format!("{:?} (radius {r} m)", p.position),
                    format!("a sphere inside the bin: this one {w}"),
                );
            }
        }
    }
    if outside > 10 {
        f.error(
            "particles",
            format!("{} more", outside - 10),
            "spheres inside the bin",
        );
    }
    // overlaps: a grid of cells of the largest diameter
    let r_max = all.iter().map(|p| p.radius).fold(0.0, f64::max);
    if r_max.is_nan() || r_max <= 0.0 {
        return;
    }
    let cell = 2.0 * r_max;
    let key = |x: [f64; 3]| x.map(|c| (c / cell).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (k, p) in all.iter().enumerate() {
        grid.entry(key(p.position)).or_default().push(k);
    }
    let tolerance = OVERLAP_TOLERANCE.min(s.safety.max_overlap_fraction);
    let mut found = 0usize;
    for (k, p) in all.iter().enumerate() {
        let c = key(p.position);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                        continue;
                    };
                    for &j in list.iter().filter(|&&j| j > k) {
                        let q = all[j];
                        let d = (DVec3::from_array(p.position) - DVec3::from_array(q.position))
                            .length();
                        let overlap = p.radius + q.radius - d;
                        if overlap > tolerance * p.radius.min(q.radius) {
                            found += 1;
                            if found <= 10 {
                                f.error(
                                    name(k),
                                    format!("{:?} (radius {} m)", p.position, p.radius),
                                    format!(
                                        "no overlap with another particle: it overlaps {} at \
                                         {:?} by {:.3e} m (centres {:.4e} m apart, radii {} + {} m)",
                                        name(j),
                                        q.position,
                                        overlap,
                                        d,
                                        p.radius,
                                        q.radius
                                    ),
                                );
                            }
                        }
                    }
                }
            }
        }
    }
    if found > 10 {
        f.error(
            "particles",
            format!("{} more overlapping pairs", found - 10),
            "particles that do not overlap",
        );
    }
}

/// Triangles of the tools, estimated for the rotary tiller before it is built (a fine
/// `params.max_edge` would fill the memory); false when a tiller is too large to build.
fn tool_triangles(s: &Scenario, f: &mut Found) -> (f64, bool) {
    let (total_mem, _) = memory();
    let mut n = 0.0;
    let mut ok = true;
    for (i, t) in s.tools.iter().enumerate() {
        match &t.shape {
            ToolShape::RotaryTiller { params } => {
                let p: Result<tilth_geom::RotaryTillerParams, _> =
                    toml::Value::Table(params.clone()).try_into();
                let Ok(p) = p else {
                    continue; // the tool builder names the bad parameter
                };
                if p.max_edge >= TILLER_COUNTED_EDGE {
                    // the default tiller (8 mm) has ≈ 5·10⁴ triangles; 4 mm four times that
                    n += 2.0e5;
                    continue;
                }
                match tiller_triangles(&p) {
                    Ok(tri) => {
                        n += tri;
                        if let Some(why) = too_big(tri * BYTES_PER_TRIANGLE, total_mem) {
                            ok = false;
                            f.error(
                                format!("tools[{i}].params.max_edge"),
                                p.max_edge,
                                format!(
                                    "an edge the tiller can be meshed with in memory: ≈ {tri:.3e} \
                                     triangles need {why}"
                                ),
                            );
                        }
                    }
                    Err(e) => {
                        ok = false;
                        f.error(format!("tools[{i}].params"), "(table)", e);
                    }
                }
            }
            ToolShape::Stl { file, .. } => {
                // 50 bytes a triangle in a binary file; an ASCII one is larger per triangle
                n += std::fs::metadata(file).map_or(0.0, |m| m.len() as f64 / 50.0);
            }
            _ => n += 2000.0,
        }
    }
    (n, ok)
}

/// Max edge (m) under which the tiller's triangle count is estimated instead of counted.
const TILLER_COUNTED_EDGE: f64 = 0.004;

/// Triangles of the rotary tiller with parameters `p`: counted by building it when its
/// `max_edge` is at least [`TILLER_COUNTED_EDGE`], else estimated from a build at that edge
/// (a surface mesh's triangle count grows as 1/max_edge²).
pub fn tiller_triangles(p: &tilth_geom::RotaryTillerParams) -> Result<f64, String> {
    if !(p.max_edge.is_finite() && p.max_edge > 0.0) {
        return Err(format!(
            "max_edge = {}: allowed 0 < max_edge ≤ 0.1 m",
            p.max_edge
        ));
    }
    let mut coarse = p.clone();
    coarse.max_edge = p.max_edge.max(TILLER_COUNTED_EDGE);
    let t = tilth_geom::RotaryTiller::build(&coarse).map_err(|e| e.to_string())?;
    let n: usize = t.parts.iter().map(|q| q.mesh.triangle_count()).sum();
    Ok(n as f64 * (coarse.max_edge / p.max_edge).powi(2))
}

/// `Some(words)` when `bytes` cannot fit in a machine of `total` bytes.
pub fn too_big(bytes: f64, total: Option<f64>) -> Option<String> {
    let limit = total.unwrap_or(1e12);
    (bytes.is_nan() || bytes > limit).then(|| {
        format!(
            "≈ {} of memory, more than {} {}",
            bytes_text(bytes),
            bytes_text(limit),
            if total.is_some() {
                "this machine has"
            } else {
                "(1 TB; this machine's memory is not known)"
            }
        )
    })
}

/// E[r³] of a radius spec (m³).
fn mean_cube(r: &RadiusSpec) -> f64 {
    match *r {
        RadiusSpec::Fixed(r) => r.powi(3),
        RadiusSpec::Distribution(RadiusDistribution::Uniform { min, max }) => {
            if max > min {
                (max.powi(4) - min.powi(4)) / (4.0 * (max - min))
            } else {
                min.powi(3)
            }
        }
        RadiusSpec::Distribution(RadiusDistribution::Normal {
            mean,
            std_dev,
            min,
            max,
        }) => (mean.powi(3) + 3.0 * mean * std_dev * std_dev).clamp(min.powi(3), max.powi(3)),
    }
}

/// The sizes and costs (module doc), with errors for what cannot run.
fn estimate<'a>(s: &'a Scenario, tool_triangles: f64, f: &mut Found) -> Estimate {
    let (total, available) = memory();
    let mut e = Estimate {
        explicit_particles: s.particles.len() + s.file_particles.len(),
        tool_triangles,
        memory_total: total,
        memory_available: available,
        ..Default::default()
    };
    // the bed the bed maker inserts; a saved bed (read only when the run loads it) is counted
    // as the settled bed its spec describes: the bin's volume at the bulk density
    let mut draw_bytes = 0.0;
    if let Some(b) = s.bed.as_ref() {
        if let Some(m) = s.materials.get(&b.material) {
            let volume = s.bin.size[0] * s.bin.size[1] * b.height;
            let v1 = 4.0 / 3.0 * std::f64::consts::PI * mean_cube(&b.radius);
            if b.file.is_some() {
                e.bed_saved = true;
                e.bed_particles = (b.bulk_density / m.density * volume / v1).ceil();
            } else {
                let phi = FILL_SURPLUS * (b.bulk_density / m.density).max(FILL_SOLID_FRACTION);
                e.bed_particles = (phi * volume / v1).ceil();
                // radii are drawn up front: twice the count at the largest radius
                let v_max = 4.0 / 3.0 * std::f64::consts::PI * b.radius.max_radius().powi(3);
                draw_bytes = 2.0 * phi * volume / v_max * 8.0;
            }
        }
    }
    e.memory_bytes =
        e.particles() * BYTES_PER_PARTICLE + draw_bytes + tool_triangles * BYTES_PER_TRIANGLE;
    if let Some(why) = too_big(e.memory_bytes, total) {
        let (field, value) = match &s.bed {
            Some(b) if e.bed_particles > 0.0 => (
                "bed.radius",
                format!(
                    "{} m (a bed of ≈ {:.3e} particles in {} × {} × {} m)",
                    b.radius.min_radius(),
                    e.bed_particles,
                    s.bin.size[0],
                    s.bin.size[1],
                    b.height
                ),
            ),
            _ => ("particles", format!("{} particles", e.explicit_particles)),
        };
        f.error(
            field,
            value,
            format!(
                "a run that fits in memory: it needs {why}; use larger particles or a smaller bin"
            ),
        );
    } else if let Some(a) = available.filter(|&a| e.memory_bytes > a) {
        f.warnings.push(format!(
            "the run needs ≈ {} of memory, more than the {} available now",
            bytes_text(e.memory_bytes),
            bytes_text(a)
        ));
    }
    // the time step of the smallest particle, of its own material
    let mut smallest: Option<(f64, &str, f64)> = None;
    let mut consider = |radius: f64, material: &'a str| {
        if let Some(m) = s.materials.get(material) {
            let dt = tilth_contact::rayleigh_time_step(&crate::build::material(m), radius);
            if smallest.is_none_or(|(d, ..)| dt < d) {
                smallest = Some((dt, material, radius));
            }
        }
    };
    if let Some(b) = &s.bed {
        consider(b.radius.min_radius(), &b.material);
    }
    for p in s.particles.iter().chain(&s.file_particles) {
        consider(p.radius, &p.material);
    }
    let Some((rayleigh, material, radius)) = smallest else {
        return e;
    };
    e.rayleigh_dt_s = rayleigh;
    e.dt_s = s.time.step_fraction * rayleigh;
    e.steps = (s.time.duration / e.dt_s).ceil();
    if s.time.relax_time > 0.0 && s.bed.is_some() {
        e.relax_steps = (s.time.relax_time / (0.05 * rayleigh).min(e.dt_s)).ceil();
    }
    let all_steps = e.steps + e.relax_steps;
    if all_steps.is_nan() || all_steps > MAX_STEPS {
        let m = &s.materials[material];
        f.error(
            format!("materials.{material}.shear_modulus"),
            format!("{:e} Pa", m.shear_modulus),
            format!(
                "a run of at most {MAX_STEPS:.0e} steps: with it Δt = {:.3e} s ({} × the \
                 Rayleigh step {:.3e} s of a particle of radius {radius} m, density {:e} \
                 kg/m³), and time.duration = {} s takes {all_steps:.3e} steps; check the \
                 modulus, the radii and time.step_fraction",
                e.dt_s, s.time.step_fraction, rayleigh, m.density, s.time.duration
            ),
        );
    }
    let (speed, source) = match std::env::var("TILTH_SPEED")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v > 0.0)
    {
        Some(v) => (v, "TILTH_SPEED".to_string()),
        None => {
            let threads = s.threads.min(crate::rundir::host().1).max(1);
            (
                MEASURED_SPEED_PER_THREAD * threads as f64,
                format!(
                    "{threads} thread(s) × {MEASURED_SPEED_PER_THREAD:.1e}, the speed measured \
                     on the development machine; set TILTH_SPEED to this machine's"
                ),
            )
        }
    };
    e.speed = speed;
    e.speed_source = source;
    e.run_time_s = e.particles() * all_steps / speed;
    e
}

/// The bodies built for the scenario's tool `name`: one named `name`, or several named
/// `name.<body>` (the rotary tiller's rotor and frame).
fn bodies_of<'a>(
    tools: &'a crate::tools::Tools,
    name: &'a str,
) -> impl Iterator<Item = &'a tilth_dem::bodies::Body> {
    tools.bodies.iter().filter(move |b| {
        b.name == name
            || b.name
                .strip_prefix(name)
                .is_some_and(|r| r.starts_with('.'))
    })
}

/// Tools that stay outside the domain for the whole run.
fn check_tools_in_domain(s: &Scenario, f: &mut Found) {
    let Ok(tools) = crate::tools::build(s) else {
        return; // the run's own build names the problem
    };
    let Ok(domain) = crate::build::domain(s) else {
        return;
    };
    let end = s.time.duration;
    let mut times: Vec<f64> = (0..=256).map(|k| end * k as f64 / 256.0).collect();
    for (i, tool) in s.tools.iter().enumerate() {
        for seg in &tool.motion {
            times.extend([seg.start, seg.end].into_iter().filter(|t| *t <= end));
        }
        let bodies: Vec<_> = bodies_of(&tools, &tool.name).collect();
        if bodies.is_empty() {
            continue;
        }
        let mut first_box = None;
        let inside = times.iter().any(|&t| {
            bodies.iter().any(|b| {
                let bb = b
                    .parts
                    .iter()
                    .map(|p| p.mesh.bounding_box())
                    .fold(tilth_geom::Aabb::EMPTY, |a, c| a.union(c));
                let pose = b.pose_at(t);
                let (mut lo, mut hi) =
                    (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
                for k in 0..8 {
                    let c = DVec3::new(
                        if k & 1 == 0 { bb.min.x } else { bb.max.x },
                        if k & 2 == 0 { bb.min.y } else { bb.max.y },
                        if k & 4 == 0 { bb.min.z } else { bb.max.z },
                    );
                    let w = pose.transform_point(c);
                    lo = lo.min(w);
                    hi = hi.max(w);
                }
                if t == 0.0 && first_box.is_none() {
                    first_box = Some((lo, hi));
                }
                lo.cmplt(domain.hi).all() && hi.cmpgt(domain.lo).all()
            })
        });
        if !inside {
            let at0 = first_box.map_or(String::new(), |(lo, hi)| {
                format!(
                    " (at t = 0 it spans [{:.3}, {:.3}] × [{:.3}, {:.3}] × [{:.3}, {:.3}] m)",
                    lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
                )
            });
            f.error(
                format!("tools[{i}].position"),
                format!("{:?}", tool.position),
                format!(
                    "a tool that enters the domain [{:.3}, {:.3}] × [{:.3}, {:.3}] × [{:.3}, \
                     {:.3}] m during 0..{end} s: this one stays outside for its whole \
                     schedule{at0}",
                    domain.lo.x, domain.hi.x, domain.lo.y, domain.hi.y, domain.lo.z, domain.hi.z
                ),
            );
        }
    }
}

/// Narrowest gap (m) between a tool and a bin wall, in particle diameters, below which the
/// check warns: soil bridging a gap this narrow joins the tool's clods to the wall.
const WALL_GAP_DIAMETERS: f64 = 2.0;

/// Tools that pass within [`WALL_GAP_DIAMETERS`] particle diameters of a bin wall while in the
/// domain. Soil stuck to the tool there also touches the wall, and the adhered-mass rule (SPEC
/// §5: clusters that touch no static geometry) then drops the whole clod — on the shipped
/// one-unit slice (a 0.14 m bin, the shaft 5 mm from each wall) this decided most runs'
/// response until the slice was made periodic. A warning, not an error: a real bin has walls.
fn check_tools_near_walls(s: &Scenario, f: &mut Found) {
    let (Ok(tools), Some(bed)) = (crate::tools::build(s), s.bed.as_ref()) else {
        return;
    };
    let Ok(domain) = crate::build::domain(s) else {
        return;
    };
    let limit = WALL_GAP_DIAMETERS * 2.0 * bed.radius.max_radius();
    let end = s.time.duration;
    let times: Vec<f64> = (0..=128).map(|k| end * k as f64 / 128.0).collect();
    for (i, tool) in s.tools.iter().enumerate() {
        // the smallest gap to each wall x = 0, x = L, y = 0, y = W (m) and when it occurs
        let mut gap = [(f64::INFINITY, 0.0); 4];
        // the tool's extent along x and y over the run, below the domain's top (m)
        let mut span = [(f64::INFINITY, f64::NEG_INFINITY); 2];
        for b in bodies_of(&tools, &tool.name) {
            for &t in &times {
                let (lo, hi) = crate::tools::extent_at(b, t);
                if lo.z < domain.hi.z {
                    for (a, sp) in span.iter_mut().enumerate() {
                        *sp = (sp.0.min(lo[a]), sp.1.max(hi[a]));
                    }
                }
                // only while the tool is over the bin, below the domain's top
                let over_bin = hi.x > 0.0
                    && lo.x < s.bin.size[0]
                    && hi.y > 0.0
                    && lo.y < s.bin.size[1]
                    && lo.z < domain.hi.z;
                if !over_bin {
                    continue;
                }
                for (k, g) in [lo.x, s.bin.size[0] - hi.x, lo.y, s.bin.size[1] - hi.y]
                    .into_iter()
                    .enumerate()
                {
                    if g < gap[k].0 {
                        gap[k] = (g, t);
                    }
                }
            }
        }
        // Tools are not imaged across a periodic boundary: what lies outside the period
        // touches no soil (the engine wraps particles, not bodies, across periodic axes).
        for (axis, (lo, hi)) in span.into_iter().enumerate() {
            let len = s.bin.size[axis];
            if domain.periodic[axis] && (lo < -1e-9 || hi > len + 1e-9) {
                let name = ["x", "y"][axis];
                f.warnings.push(format!(
                    "tools[{i}] ({}) spans {name} = {lo:.4} … {hi:.4} m, beyond the periodic \
                     period {name} = 0 … {len} m: a tool is not repeated across a periodic \
                     boundary, so its parts outside the period touch no soil; make the bin at \
                     least {:.4} m long along {name} and place the tool inside it",
                    tool.name,
                    hi - lo
                ));
            }
        }
        for (k, (g, t)) in gap.into_iter().enumerate() {
            let axis = k / 2;
            if domain.periodic[axis] || g >= limit {
                continue;
            }
            let name = ["x", "y"][axis];
            let at = if k % 2 == 0 { 0.0 } else { s.bin.size[axis] };
            let remedy = if axis == 1 {
                "a bin periodic across the rotor axis (bin.periodic = [\"y\"]) has no wall there"
            } else {
                "a longer bin keeps the tool clear of it"
            };
            let how = if g < 0.0 {
                format!("reaches {:.1} mm through", -1e3 * g)
            } else {
                format!("comes within {:.1} mm of", 1e3 * g)
            };
            f.warnings.push(format!(
                "tools[{i}] ({}) {how} the bin wall {name} = {at} m (at t = {t:.3} s; under \
                 {WALL_GAP_DIAMETERS} particle diameters): soil on the tool that also touches \
                 the wall is not counted as adhered (summary: wall_bridged_mass_kg); {remedy}",
                tool.name
            ));
        }
    }
}

/// The check at the start of [`crate::run::run`]: errors refuse the run (nothing written); the
/// estimate and the warnings go to `obs`; a fresh run above [`RUN_TIME_LIMIT_S`] needs
/// `opts.yes`. Returns the scenario's record (hashes of it and its inputs).
pub fn before_run(
    s: &Scenario,
    opts: &RunOptions,
    obs: &mut dyn Observer,
) -> Result<ScenarioRecord, RunError> {
    let report = check(s);
    for w in &report.warnings {
        obs.message(&format!("warning: {w}"));
    }
    if let Some(text) = report.error_text(&format!("scenario {}", s.name)) {
        return Err(RunError::Invalid(text));
    }
    if let Some(e) = &report.estimate {
        obs.message(&e.text());
    }
    if !opts.resume && !opts.yes {
        if let Some(t) = report.time_limit_text() {
            return Err(RunError::Invalid(t));
        }
    }
    ScenarioRecord::of(s).map_err(RunError::Invalid)
}

/// The directory mode of the options (`--resume` and `--overwrite` exclude each other).
pub fn dir_mode(opts: &RunOptions) -> Result<DirMode, RunError> {
    match (opts.resume, opts.overwrite) {
        (true, true) => Err(RunError::Invalid(
            "--resume continues the run in the directory and --overwrite replaces it: give one"
                .into(),
        )),
        (true, false) => Ok(DirMode::Resume),
        (false, true) => Ok(DirMode::Overwrite),
        (false, false) => Ok(DirMode::Fresh),
    }
}

/// A resume continues the run its checkpoint was made with: refused when the scenario (or an
/// input file) differs, naming the first difference.
pub fn check_resume(
    old: Option<&ScenarioRecord>,
    now: &ScenarioRecord,
    checkpoint: &Path,
    obs: &mut dyn Observer,
) -> Result<(), RunError> {
    let Some(old) = old else {
        obs.message(&format!(
            "warning: {} holds no record of its scenario (written by an older tilth): the \
             scenario cannot be checked against it",
            checkpoint.display()
        ));
        return Ok(());
    };
    match old.difference(now) {
        None => Ok(()),
        Some(d) => {
            let dir = checkpoint.parent().unwrap_or(Path::new("."));
            Err(RunError::Invalid(format!(
                "--resume: the scenario differs from the one {} was made with: {d}. A resume \
                 continues the run it was made with: resume with that scenario ({} is the \
                 scenario as run), or run the changed scenario as a new run (another --out, or \
                 --overwrite to replace this one). To start the changed scenario from this \
                 run's soil, make its bed once (`tilth bed make`) and set bed.file: a saved bed \
                 is loaded under the loading scenario's own parameters",
                checkpoint.display(),
                dir.join("scenario.toml").display()
            )))
        }
    }
}

/// The parameters recorded in `summary.json`: the scenario's fields flattened to dotted paths,
/// without the explicit particles one by one (`particles` is their count; the scenario and
/// the particle file are the record of each).
pub fn summary_parameters(
    s: &Scenario,
) -> Result<BTreeMap<String, serde_json::Value>, crate::output::OutputError> {
    let mut copy = s.clone();
    copy.particles.clear();
    let mut p = crate::output::flatten_parameters(&copy)?;
    p.insert(
        "particles".into(),
        serde_json::json!(s.particles.len() + s.file_particles.len()),
    );
    Ok(p)
}

/// The provenance of a run for its summary.
pub fn provenance(
    s: &Scenario,
    opts: &RunOptions,
    record: &ScenarioRecord,
    started_unix_s: u64,
    invocation_unix_s: u64,
) -> Provenance {
    let (host, host_threads) = crate::rundir::host();
    let started = if started_unix_s > 0 {
        started_unix_s
    } else {
        invocation_unix_s
    };
    Provenance {
        git_commit: opts.git_commit.clone(),
        command_line: if opts.command_line.is_empty() {
            std::env::args().collect()
        } else {
            opts.command_line.clone()
        },
        started: crate::rundir::utc_text(started),
        this_invocation_started: crate::rundir::utc_text(invocation_unix_s),
        host,
        host_threads,
        threads: s.threads,
        scenario_sha256: record.sha256.clone(),
        inputs: record.inputs.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's bed drawn (≈ 1.03 × the settled count: the bed maker's surplus) and the same
    /// bed read from a file (the bin's volume at the bulk density): within 3 % of the 284,195
    /// particles the paper's saved bed holds, and never 0, which made the cost estimate of a run
    /// from a saved bed read "≈ 0 s".
    #[test]
    fn a_saved_bed_is_counted_at_its_bulk_density() {
        let text = crate::shipped::shipped("paper").unwrap();
        let mut s = Scenario::from_toml_str(text, "paper").unwrap();
        let drawn = check(&s).estimate.unwrap();
        s.bed.as_mut().unwrap().file = Some("bed.json".into());
        let saved = check(&s).estimate.unwrap();
        assert!(saved.bed_saved && !drawn.bed_saved);
        // 1150 / 1850 × 1.2 × 0.5 × 0.2 m³ / (4/3 π (4 mm)³)
        let settled =
            1150.0 / 1850.0 * 0.12 / (4.0 / 3.0 * std::f64::consts::PI * 0.004f64.powi(3));
        assert!(
            (saved.bed_particles - settled).abs() <= 1.0,
            "{}",
            saved.bed_particles
        );
        assert!((saved.bed_particles / 284_195.0 - 1.0).abs() < 0.03);
        assert!(drawn.bed_particles > saved.bed_particles);
        assert!(saved.run_time_s > 0.0 && saved.memory_bytes < drawn.memory_bytes);
        assert!(
            saved.text().contains("a saved bed of ≈"),
            "{}",
            saved.text()
        );
    }
}

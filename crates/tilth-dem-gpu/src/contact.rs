//! The contact-law kernel: a batch of contacts in, forces, torques and new histories out, the
//! laws of [`tilth_contact::PairLaw::compute_cached`] evaluated on the device in f64, one thread
//! per contact (`shaders/contact.wgsl`).
//!
//! What the host precomputes (the device computes only +, −, ×, ÷ and √; f64 `exp`, `pow`,
//! `cbrt` are not reliable, or not there, on Vulkan drivers):
//! - per material pair ([`PairTable`]): E*, G* (Pa), the damping factor −2√(5/6)β with
//!   β = ln e / √(ln²e + π²), √(4G*/E*), μs, μr, k·A/(R*δ) for both contact kinds (J/m³), and the
//!   JKR constants (a₀ ∝ (πγ/E*)^{1/3}, δc/R*^{1/3}, W(a_c)/R*^{4/3}, …), those of
//!   `tilth_contact::Jkr::coefficients`;
//! - per contact ([`ContactBatch::push`]): R*^{1/3} with `f64::cbrt`, the value the CPU law's
//!   `RadiusCache` uses, so that the JKR cut-off δ ≥ −δc is decided identically;
//! - once: the universal JKR curve of `tilth_contact::normal::jkr_curve` (257 nodes of S and
//!   dS/du), the CPU's own table (`JkrCurve::nodes`).

use glam::DVec3;
use tilth_contact::normal::jkr_curve::{JkrCurve, X_FOLD};
use tilth_contact::{
    ContactForces, ContactGeometry, ContactHistory, JkrVariant, NormalModel, PairLaw, RollingModel,
};
use wgpu::util::DeviceExt;

use crate::device::GpuContext;
use crate::error::GpuError;

/// f64 slots per material pair in [`PairTable`].
pub const PAIR_F: usize = 16;
/// u32 slots per material pair.
pub const PAIR_U: usize = 2;
/// f64 slots per contact in [`ContactBatch`].
pub const IN_F: usize = 24;
/// u32 slots per contact.
pub const IN_U: usize = 2;
/// f64 slots per contact in [`ContactResults`].
pub const OUT_F: usize = 20;

const KIND_HERTZ: u32 = 0;
const KIND_JKR_EDEM: u32 = 1;
const KIND_JKR_HYSTERETIC: u32 = 2;
const FLAG_BONDED: u32 = 1;
const FLAG_GEOMETRY: u32 = 2;
/// Status bit: the pair interacts (the CPU law returned `Some`).
pub const ST_INTERACTS: u32 = 1;
/// Status bit: the new history is bonded.
pub const ST_BONDED: u32 = 2;
/// Status bit: the tangential force sits on the Coulomb limit (slip).
pub const ST_SLIP: u32 = 4;

/// The batch kernel's module: the shared law (`shaders/law.wgsl`) and its entry point.
const CONTACT_WGSL: &str = concat!(
    include_str!("shaders/law.wgsl"),
    include_str!("shaders/contact.wgsl")
);

/// Threads per workgroup (`@workgroup_size` in the shader).
const WORKGROUP: u32 = 64;
/// The most workgroups along one dispatch axis (WebGPU's default limit).
const MAX_GROUPS_X: u32 = 65_535;

/// The number of intervals of the universal JKR curve's table
/// (`tilth_contact::normal::jkr_curve`), as the shader has it (`CURVE_N`).
const CURVE_N: usize = 256;

/// The per-material-pair constants, in the shader's layout (see the module notes).
#[derive(Clone, Debug, Default)]
pub struct PairTable {
    f: Vec<f64>,
    u: Vec<u32>,
}

impl PairTable {
    /// One entry per law; a contact names its law by index into `laws`.
    pub fn new(laws: &[PairLaw]) -> Self {
        let mut t = PairTable {
            f: Vec::with_capacity(laws.len() * PAIR_F),
            u: Vec::with_capacity(laws.len() * PAIR_U),
        };
        for law in laws {
            t.push(law);
        }
        t
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.u.len() / PAIR_U
    }

    /// True when there are no pairs.
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }

    fn push(&mut self, law: &PairLaw) {
        let i = law.interaction();
        let e_star = law.e_star();
        let g_star = law.g_star();
        let (k, factor_geometry, factor_particle) = match i.cohesion {
            Some(c) => (c.energy_density, c.area.factor(true), c.area.factor(false)),
            None => (0.0, 0.0, 0.0),
        };
        let mu_r = match i.rolling {
            RollingModel::None => 0.0,
            RollingModel::Cdt => i.rolling_friction,
        };
        let mut f = [0.0; PAIR_F];
        f[0] = e_star;
        f[1] = g_star;
        f[2] = tilth_contact::damping::damping_factor(i.restitution);
        f[3] = (4.0 * g_star / e_star).sqrt();
        f[4] = i.static_friction;
        f[5] = mu_r;
        f[6] = k * factor_geometry;
        f[7] = k * factor_particle;
        let (kind, has_curve) = match i.normal {
            NormalModel::Hertz => (KIND_HERTZ, false),
            NormalModel::Jkr {
                surface_energy: g,
                variant,
            } => {
                // the constants tilth_contact::Jkr::new precomputed, bit for bit
                let c = law
                    .jkr()
                    .expect("a JKR law has JKR constants")
                    .coefficients();
                f[8] = c.inv_a0_coeff2;
                f[9] = c.sqrt_a0_coeff;
                f[10] = g;
                f[11] = c.sqrt_4pi_gamma_over_e;
                f[12] = c.adhesion_coeff;
                f[13] = c.dc_coeff;
                f[14] = c.p_cbrt_coeff;
                f[15] = c.work_c_coeff;
                let kind = match variant {
                    JkrVariant::Edem => KIND_JKR_EDEM,
                    JkrVariant::Hysteretic => KIND_JKR_HYSTERETIC,
                };
                (kind, g > 0.0)
            }
        };
        self.f.extend_from_slice(&f);
        self.u.extend_from_slice(&[kind, has_curve as u32]);
    }

    /// The f64 slots, [`PAIR_F`] per pair.
    pub(crate) fn f(&self) -> &[f64] {
        &self.f
    }

    /// The u32 slots, [`PAIR_U`] per pair.
    pub(crate) fn u(&self) -> &[u32] {
        &self.u
    }

    /// δc / R*^{1/3} (m^{2/3}) of pair `pair` as the device sees it (0 for Hertz).
    pub fn cutoff_coefficient(&self, pair: usize) -> f64 {
        self.f[pair * PAIR_F + 13]
    }
}

/// The universal JKR curve as the shader reads it: [X_f, 2^{1/3}, S₀, S′₀, S₁, S′₁, …], the
/// nodes of the CPU's process-wide table (`tilth_contact::normal::jkr_curve::JkrCurve`).
pub fn jkr_curve_table() -> Vec<f64> {
    let nodes = JkrCurve::get().nodes();
    assert_eq!(nodes.len(), CURVE_N + 1, "the shader's CURVE_N");
    let mut t = Vec::with_capacity(2 + 2 * nodes.len());
    t.push(X_FOLD);
    t.push(2f64.cbrt());
    t.extend(nodes.iter().flatten());
    t
}

/// A batch of contacts in the shader's layout.
#[derive(Clone, Debug, Default)]
pub struct ContactBatch {
    f: Vec<f64>,
    u: Vec<u32>,
}

impl ContactBatch {
    /// An empty batch with room for `n` contacts.
    pub fn with_capacity(n: usize) -> Self {
        ContactBatch {
            f: Vec::with_capacity(n * IN_F),
            u: Vec::with_capacity(n * IN_U),
        }
    }

    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.u.len() / IN_U
    }

    /// True when the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }

    /// Removes every contact, keeping the storage.
    pub fn clear(&mut self) {
        self.f.clear();
        self.u.clear();
    }

    /// Appends one contact of material pair `pair` (an index into the [`PairTable`]), with the
    /// same meaning of every field as for [`PairLaw::compute`] (geometry: `inertia_j = ∞`).
    pub fn push(&mut self, pair: u32, c: &ContactGeometry, history: &ContactHistory) {
        let geometry = c.is_geometry();
        let v = |v: DVec3| v.to_array();
        let n = v(c.normal);
        let w = v(c.rel_vel);
        let oi = v(c.omega_i);
        let oj = v(c.omega_j);
        self.f.extend_from_slice(&[
            c.delta,
            n[0],
            n[1],
            n[2],
            c.r_star,
            c.m_star,
            w[0],
            w[1],
            w[2],
            c.arm_i,
            c.arm_j,
            oi[0],
            oi[1],
            oi[2],
            oj[0],
            oj[1],
            oj[2],
            c.inertia_i,
            // the device marks geometry by a flag; it never reads an infinite inertia
            if geometry { 0.0 } else { c.inertia_j },
            c.dt,
            c.r_star.cbrt(),
            history.shear[0],
            history.shear[1],
            history.shear[2],
        ]);
        let flags = (history.bonded as u32) * FLAG_BONDED + (geometry as u32) * FLAG_GEOMETRY;
        self.u.extend_from_slice(&[pair, flags]);
    }
}

/// The device's answer for a batch: per contact the outputs of [`PairLaw::compute`].
#[derive(Clone, Debug, Default)]
pub struct ContactResults {
    f: Vec<f64>,
    u: Vec<u32>,
}

impl ContactResults {
    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.u.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }

    /// The status bits of contact `i` ([`ST_INTERACTS`], [`ST_BONDED`], [`ST_SLIP`]).
    pub fn status(&self, i: usize) -> u32 {
        self.u[i]
    }

    /// Contact `i` as the CPU law reports it: the forces (`None` when the pair does not
    /// interact) and the new history.
    pub fn get(&self, i: usize) -> (Option<ContactForces>, ContactHistory) {
        let s = &self.f[i * OUT_F..(i + 1) * OUT_F];
        let v = |k: usize| DVec3::new(s[k], s[k + 1], s[k + 2]);
        let st = self.u[i];
        let history = ContactHistory {
            shear: [s[17], s[18], s[19]],
            bonded: st & ST_BONDED != 0,
        };
        if st & ST_INTERACTS == 0 {
            return (None, history);
        }
        (
            Some(ContactForces {
                force: v(0),
                torque_i: v(3),
                torque_j: v(6),
                rolling_i: v(9),
                rolling_j: v(12),
                normal_force: s[15],
                elastic_energy: s[16],
            }),
            history,
        )
    }
}

/// The compiled contact kernel and the JKR curve on the device.
pub struct ContactKernel {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    curve: wgpu::Buffer,
}

/// A bind-group entry for a whole buffer.
pub(crate) fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

/// Maps `slice` (of a `MAP_READ` buffer whose copy has been submitted) for reading, waits for
/// the device, and returns the mapped bytes; a failure is a [`GpuError::Kernel`] named `kernel`.
/// The caller unmaps the buffer after dropping the view.
pub(crate) fn map_read(
    ctx: &GpuContext,
    slice: wgpu::BufferSlice<'_>,
    kernel: &'static str,
) -> Result<wgpu::BufferView, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    let err = |reason: String| GpuError::Kernel { kernel, reason };
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| err(e.to_string()))?;
    rx.recv()
        .map_err(|e| err(e.to_string()))?
        .map_err(|e| err(e.to_string()))?;
    slice.get_mapped_range().map_err(|e| err(e.to_string()))
}

/// Reads a storage buffer back to the host (blocking).
pub(crate) fn read_back<T: bytemuck::Pod>(
    ctx: &GpuContext,
    src: &wgpu::Buffer,
    len: usize,
) -> Result<Vec<T>, GpuError> {
    let size = (len * std::mem::size_of::<T>()) as u64;
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("tilth readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
    ctx.queue.submit([enc.finish()]);
    let view = map_read(ctx, staging.slice(..), "read back")?;
    let out = bytemuck::pod_collect_to_vec::<u8, T>(&view);
    drop(view);
    staging.unmap();
    Ok(out)
}

impl ContactKernel {
    /// Compiles the kernel; a shader the driver or naga rejects is an error with its message.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = ctx
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("contact.wgsl"),
                source: wgpu::ShaderSource::Wgsl(CONTACT_WGSL.into()),
            });
        let pipeline = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("contact_forces"),
                layout: None,
                module: &module,
                entry_point: Some("contact_forces"),
                compilation_options: Default::default(),
                cache: None,
            });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Kernel {
                kernel: "contact_forces",
                reason: e.to_string(),
            });
        }
        let layout = pipeline.get_bind_group_layout(0);
        let curve = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("jkr curve"),
                contents: bytemuck::cast_slice(&jkr_curve_table()),
                usage: wgpu::BufferUsages::STORAGE,
            });
        Ok(ContactKernel {
            pipeline,
            layout,
            curve,
        })
    }

    /// Evaluates every contact of `batch` with the laws of `pairs` (blocking: uploads, runs,
    /// reads back). Each contact's `pair` must index `pairs`.
    ///
    /// A batch call: it creates the device buffers of this batch each time (conformance tests,
    /// tools). An engine keeps its buffers on the device between steps instead. Batches beyond
    /// 65 535 × 64 contacts are dispatched as a 2-D grid of workgroups.
    pub fn evaluate(
        &self,
        ctx: &GpuContext,
        pairs: &PairTable,
        batch: &ContactBatch,
    ) -> Result<ContactResults, GpuError> {
        let n = batch.len();
        if n == 0 {
            return Ok(ContactResults::default());
        }
        if let Some(bad) = batch.u.chunks(IN_U).find(|c| c[0] as usize >= pairs.len()) {
            return Err(GpuError::Input(format!(
                "a contact names material pair {} but the table has {} pairs",
                bad[0],
                pairs.len()
            )));
        }
        let dev = &ctx.device;
        let storage = |label: &str, bytes: &[u8], extra: wgpu::BufferUsages| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::STORAGE | extra,
            })
        };
        let none = wgpu::BufferUsages::empty();
        let pair_f = storage("pair f64", bytemuck::cast_slice(&pairs.f), none);
        let pair_u = storage("pair u32", bytemuck::cast_slice(&pairs.u), none);
        let in_f = storage("contacts f64", bytemuck::cast_slice(&batch.f), none);
        let in_u = storage("contacts u32", bytemuck::cast_slice(&batch.u), none);
        let out_f = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("results f64"),
            size: (n * OUT_F * 8) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let out_u = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("results u32"),
            size: (n * 4).max(16) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let params = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::cast_slice(&[n as u32, 0, 0, 0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("contact_forces"),
            layout: &self.layout,
            entries: &[
                entry(0, &pair_f),
                entry(1, &pair_u),
                entry(2, &self.curve),
                entry(3, &in_f),
                entry(4, &in_u),
                entry(5, &out_f),
                entry(6, &out_u),
                entry(7, &params),
            ],
        });
        let groups = (n as u32).div_ceil(WORKGROUP);
        let (gx, gy) = if groups <= MAX_GROUPS_X {
            (groups, 1)
        } else {
            (MAX_GROUPS_X, groups.div_ceil(MAX_GROUPS_X))
        };
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("contact_forces"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        ctx.queue.submit([enc.finish()]);
        let f = read_back::<f64>(ctx, &out_f, n * OUT_F)?;
        let mut u = read_back::<u32>(ctx, &out_u, n.max(4))?;
        u.truncate(n);
        Ok(ContactResults { f, u })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tilth_contact::{Interaction, Material};

    #[test]
    fn the_host_constants_are_those_of_the_cpu_law() {
        let law = PairLaw::new(
            &Material::SOIL,
            &Material::SOIL,
            &Interaction {
                restitution: 0.45,
                static_friction: 0.5,
                rolling_friction: 0.2,
                normal: NormalModel::Jkr {
                    surface_energy: 61.55,
                    variant: JkrVariant::Edem,
                },
                cohesion: None,
                rolling: RollingModel::Cdt,
            },
        )
        .unwrap();
        let t = PairTable::new(&[law]);
        let jkr = law.jkr().unwrap();
        // δc = dc_coeff · R*^{1/3}: at R* = 1 m the two constants must be bit-equal
        assert_eq!(t.cutoff_coefficient(0), jkr.critical_separation(1.0));
        assert_eq!(t.f[15], jkr.work(jkr.critical_contact_radius(1.0), 1.0));
    }

    #[test]
    fn the_curve_table_reproduces_the_cpu_curve() {
        // the table's Hermite interpolation + Newton step, on the host, equals JkrCurve::root
        let t = jkr_curve_table();
        let c = JkrCurve::get();
        for i in 0..2000 {
            let x = X_FOLD + (i as f64 / 2000.0).powi(2) * 250.0;
            let u = (x - t[0]).max(0.0).sqrt();
            let tt = u * 16.0;
            let k = tt as usize;
            let f = tt - k as f64;
            let (a0, a1, b0, b1) = (t[2 + 2 * k], t[3 + 2 * k], t[4 + 2 * k], t[5 + 2 * k]);
            let g = 1.0 - f;
            let s = (1.0 + 2.0 * f) * g * g * a0
                + f * f * (3.0 - 2.0 * f) * b0
                + JkrCurve::SPACING * (f * g * g * a1 + f * f * (f - 1.0) * b1);
            let s3 = s * s * s;
            let slope = 4.0 * s3 - 2.0;
            let s = if slope > 0.0 {
                s - (s3 * s - 2.0 * s - x) / slope
            } else {
                s
            };
            assert_eq!(s, c.root(x), "X = {x}");
        }
    }
}

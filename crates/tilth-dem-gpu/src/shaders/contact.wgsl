// The contact laws of tilth_contact::PairLaw::compute_cached, in f64, one thread per contact
// (SPEC §3; crates/tilth-contact/src/law.rs and its sub-modules). Every expression keeps the
// CPU's order of operations so that the two agree to rounding. Only +, −, ×, ÷ and sqrt are
// used: f64 exp/pow/sin are unreliable on Vulkan drivers, so everything else (β, the JKR
// constants, R*^{1/3}) comes precomputed from the host.
//
// Buffer layouts: see crates/tilth-dem-gpu/src/contact.rs (the constants there and the
// offsets here must match; the conformance test checks every output slot).

// ---- layout (mirrors contact.rs) ----
const PAIR_F: u32 = 16u;       // f64 slots per material pair
const PAIR_U: u32 = 2u;        // u32 slots per material pair
const IN_F: u32 = 24u;         // f64 slots per contact (input)
const IN_U: u32 = 2u;          // u32 slots per contact (input)
const OUT_F: u32 = 20u;        // f64 slots per contact (output)

// normal model kinds (pair_u[0])
const HERTZ: u32 = 0u;
const JKR_EDEM: u32 = 1u;
const JKR_HYSTERETIC: u32 = 2u;

// contact flags (in_u[1])
const FLAG_BONDED: u32 = 1u;
const FLAG_GEOMETRY: u32 = 2u;

// status bits (out_u)
const ST_INTERACTS: u32 = 1u;
const ST_BONDED: u32 = 2u;
const ST_SLIP: u32 = 4u;

// the universal JKR curve (jkr_curve.rs): nodes at u = k h, k = 0 … N
const CURVE_N: f64 = 256.0lf;
const CURVE_INV_H: f64 = 16.0lf;
const CURVE_H: f64 = 0.0625lf;

struct Params {
    count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<storage, read> pair_f: array<f64>;
@group(0) @binding(1) var<storage, read> pair_u: array<u32>;
// curve[0] = X_f, curve[1] = 2^{1/3}, then (S, dS/du) per node
@group(0) @binding(2) var<storage, read> curve: array<f64>;
@group(0) @binding(3) var<storage, read> in_f: array<f64>;
@group(0) @binding(4) var<storage, read> in_u: array<u32>;
@group(0) @binding(5) var<storage, read_write> out_f: array<f64>;
@group(0) @binding(6) var<storage, read_write> out_u: array<u32>;
@group(0) @binding(7) var<uniform> params: Params;

fn dot3(a: vec3<f64>, b: vec3<f64>) -> f64 {
    // glam's order: (x·x' + y·y') + z·z'
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

fn cross3(a: vec3<f64>, b: vec3<f64>) -> vec3<f64> {
    // glam's DVec3::cross
    return vec3<f64>(
        a.y * b.z - b.y * a.z,
        a.z * b.x - b.z * a.x,
        a.x * b.y - b.x * a.y,
    );
}

fn load3(base: u32) -> vec3<f64> {
    return vec3<f64>(in_f[base], in_f[base + 1u], in_f[base + 2u]);
}

// Newton's method for x⁴ − p x − q = 0 from x0 = p^{1/3} + |q|^{1/4}, monotone from above
// (jkr.rs `newton_from`; stops when a step no longer shrinks, or at relative step 1e-8 after a
// thousandfold shrink; 200-step guard).
fn newton_from(p: f64, q: f64, x0: f64) -> f64 {
    var x = x0;
    var prev = 0.0lf;
    var have_prev = false;
    for (var it = 0u; it < 200u; it = it + 1u) {
        let x3 = x * x * x;
        let f = x3 * x - p * x - q;
        let df = 4.0lf * x3 - p;
        let step = f / df;
        if !(step > 0.0lf && (!have_prev || step < prev)) {
            return x;
        }
        x = x - step;
        if step <= 1e-8lf * x && (!have_prev || step * 1e3lf <= prev) {
            return x;
        }
        prev = step;
        have_prev = true;
    }
    return x;
}

// The largest root S of S⁴ − 2S = X from the universal curve: cubic Hermite in
// u = √(X − X_f) and one Newton step (jkr_curve.rs `JkrCurve::root`).
fn curve_root(x: f64) -> f64 {
    let u = sqrt(max(x - curve[0], 0.0lf));
    let t = u * CURVE_INV_H;
    if !(t < CURVE_N) {
        // far out: the iterated solver, largest_quartic_root(2, X)
        return newton_from(2.0lf, x, curve[1] + sqrt(sqrt(abs(x))));
    }
    let k = u32(t);
    let f = t - f64(k);
    let a0 = curve[2u + 2u * k];
    let a1 = curve[3u + 2u * k];
    let b0 = curve[4u + 2u * k];
    let b1 = curve[5u + 2u * k];
    let g = 1.0lf - f;
    let h00 = (1.0lf + 2.0lf * f) * g * g;
    let h10 = f * g * g;
    let h01 = f * f * (3.0lf - 2.0lf * f);
    let h11 = f * f * (f - 1.0lf);
    let s = h00 * a0 + h01 * b0 + CURVE_H * (h10 * a1 + h11 * b1);
    let s3 = s * s * s;
    let slope = 4.0lf * s3 - 2.0lf;
    if slope > 0.0lf {
        return s - (s3 * s - 2.0lf * s - x) / slope;
    }
    return s;
}

// ξ into the tangent plane of n, rescaled to its old length (tangential.rs `rotate_into_plane`).
fn rotate_into_plane(xi: vec3<f64>, n: vec3<f64>) -> vec3<f64> {
    let xn = dot3(xi, n);
    if xn == 0.0lf {
        return xi;
    }
    let len2 = dot3(xi, xi);
    let p = xi - xn * n;
    let p2 = dot3(p, p);
    if p2 > 0.0lf {
        return p * sqrt(len2 / p2);
    }
    return vec3<f64>(0.0lf, 0.0lf, 0.0lf);
}

// CDT rolling torque −m ω̂, m clamped to Iω/dt (rolling.rs `cdt_torque`); geometry has I = ∞.
fn cdt_torque(magnitude: f64, omega: vec3<f64>, inertia: f64, dt: f64, infinite: bool) -> vec3<f64> {
    let w = sqrt(dot3(omega, omega));
    if !(w > 0.0lf) || !(magnitude > 0.0lf) {
        return vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    }
    var m = magnitude;
    if !infinite {
        m = min(magnitude, inertia * w / dt);
    }
    return omega * (-m / w);
}

fn write_none(i: u32) {
    let o = i * OUT_F;
    for (var s = 0u; s < OUT_F; s = s + 1u) {
        out_f[o + s] = 0.0lf;
    }
    out_u[i] = 0u;
}

@compute @workgroup_size(64)
fn contact_forces(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
) {
    let i = gid.y * (nwg.x * 64u) + gid.x;
    if i >= params.count {
        return;
    }
    let b = i * IN_F;
    let pair = in_u[i * IN_U];
    let flags = in_u[i * IN_U + 1u];
    let pf = pair * PAIR_F;
    let kind = pair_u[pair * PAIR_U];
    let has_curve = pair_u[pair * PAIR_U + 1u] != 0u;

    let d = in_f[b];
    let n = load3(b + 1u);
    let r = in_f[b + 4u];
    let m_star = in_f[b + 5u];
    let rel_vel = load3(b + 6u);
    let arm_i = in_f[b + 9u];
    let arm_j = in_f[b + 10u];
    let omega_i = load3(b + 11u);
    let omega_j = load3(b + 14u);
    let inertia_i = in_f[b + 17u];
    let inertia_j = in_f[b + 18u];
    let dt = in_f[b + 19u];
    let r_cbrt = in_f[b + 20u];
    let shear_in = load3(b + 21u);
    var bonded = (flags & FLAG_BONDED) != 0u;
    let geometry = (flags & FLAG_GEOMETRY) != 0u;

    let e_star = pair_f[pf];
    let g_star = pair_f[pf + 1u];
    let damping = pair_f[pf + 2u];
    let st_over_sn_sqrt = pair_f[pf + 3u];
    let mu_s = pair_f[pf + 4u];
    let mu_r = pair_f[pf + 5u];
    let coh_geometry = pair_f[pf + 6u];
    let coh_particle = pair_f[pf + 7u];

    // √(R* δ⁺): Sₙ = 2E*√(R*δ⁺), Sₜ = 8G*√(R*δ⁺) (SPEC §3)
    let sq = sqrt(r * max(d, 0.0lf));
    var f_el: f64;
    var f_rep: f64;
    var u_el: f64;
    if kind == HERTZ {
        if !(d >= 0.0lf) {
            write_none(i);
            return;
        }
        // Fₙ = (4/3)E*√(R*δ)·δ; U = (8/15)E*√R*δ^{5/2} = (2/5)Fₙδ
        let f = (4.0lf / 3.0lf) * e_star * sq * d;
        f_el = f;
        f_rep = f;
        u_el = 0.4lf * f * d;
    } else {
        let inv_a0_coeff2 = pair_f[pf + 8u];
        let sqrt_a0_coeff = pair_f[pf + 9u];
        let surface_energy = pair_f[pf + 10u];
        let sqrt_4pi_gamma_over_e = pair_f[pf + 11u];
        let adhesion_coeff = pair_f[pf + 12u];
        let dc_coeff = pair_f[pf + 13u];
        let p_cbrt_coeff = pair_f[pf + 14u];
        let work_c_coeff = pair_f[pf + 15u];
        let inv_r_cbrt = 1.0lf / r_cbrt;
        if d >= 0.0lf {
            bonded = true;
        } else if !(d >= -(dc_coeff * r_cbrt)) || (kind == JKR_HYSTERETIC && !bonded) {
            // beyond the cut-off −δc, or a hysteretic pair that never touched
            write_none(i);
            return;
        }
        // √a, the largest root of the JKR quartic (SPEC §3 JKR)
        var x: f64;
        if has_curve {
            x = curve_root(d * inv_a0_coeff2 * inv_r_cbrt) * sqrt_a0_coeff * r_cbrt;
        } else {
            let p = r * sqrt_4pi_gamma_over_e;
            let q = d * r;
            x = newton_from(p, q, p_cbrt_coeff * r_cbrt + sqrt(sqrt(abs(q))));
        }
        let a = x * x;
        let inv_r = 1.0lf / r;
        // F_rep = 4E*a³/(3R*), adhesion 4√(πγE*)a^{3/2} (paper Eq. 2)
        f_rep = (4.0lf / 3.0lf) * e_star * a * a * a * inv_r;
        f_el = f_rep - adhesion_coeff * a * x;
        // U(a) = W(a) − W(a_c) (jkr.rs `energy_from_sqrt`)
        let a2 = a * a;
        u_el = (8.0lf / 15.0lf) * e_star * a2 * a2 * a * inv_r * inv_r
            - (2.0lf / 3.0lf) * adhesion_coeff * a2 * a * x * inv_r
            + 2.0lf * 3.141592653589793lf * surface_energy * a2
            - work_c_coeff * r * r_cbrt;
    }
    // linear cohesion F = k·A while δ > 0, A = factor·R*·δ (SPEC §3)
    var f_coh = 0.0lf;
    if d > 0.0lf {
        var kf = coh_particle;
        if geometry {
            kf = coh_geometry;
        }
        f_coh = kf * r * d;
    }
    let vn = dot3(rel_vel, n);
    let vt = rel_vel - vn * n;
    let sn = 2.0lf * e_star * sq;
    // Fₙᵈ = −2√(5/6)β√(Sₙm*)·vₙ (SPEC §3)
    let c_n = damping * sqrt(sn * m_star);
    let f_damp = -c_n * vn;
    let f_n = f_el - f_coh + f_damp;

    var f_t = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    var u_t = 0.0lf;
    var xi = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    var slip = false;
    if d > 0.0lf {
        let st = 8.0lf * g_star * sq;
        // Fₜᵈ = −2√(5/6)β√(Sₜm*)·vₜ, √(Sₜm*) = √(Sₜ/Sₙ)·√(Sₙm*)
        let ct = c_n * st_over_sn_sqrt;
        xi = rotate_into_plane(shear_in, n) + vt * dt;
        // Mindlin spring-dashpot with the Coulomb limit μs·F_rep (tangential.rs `coulomb_spring`)
        let limit = mu_s * f_rep;
        let trial = (-st) * xi - ct * vt;
        let t2 = dot3(trial, trial);
        if t2 > limit * limit {
            slip = true;
            f_t = trial * (limit / sqrt(t2));
            if st > 0.0lf {
                xi = (-f_t) / st;
            } else {
                xi = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
            }
        } else {
            f_t = trial;
        }
        u_t = 0.5lf * st * dot3(xi, xi);
    }
    // τᵢ = (−armᵢ n) × Fₜ, τⱼ = (armⱼ n) × (−Fₜ)
    let n_x_ft = cross3(n, f_t);
    var rolling_i = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    var rolling_j = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    if mu_r > 0.0lf {
        // CDT: τ = −μr F_rep Rᵢ ω̂ᵢ (SPEC §3)
        let m = mu_r * f_rep;
        rolling_i = cdt_torque(m * arm_i, omega_i, inertia_i, dt, false);
        rolling_j = cdt_torque(m * arm_j, omega_j, inertia_j, dt, geometry);
    }
    let u_coh = -0.5lf * f_coh * max(d, 0.0lf);

    let force = f_n * n + f_t;
    let torque_i = (-arm_i) * n_x_ft;
    let torque_j = (-arm_j) * n_x_ft;
    let o = i * OUT_F;
    out_f[o] = force.x;
    out_f[o + 1u] = force.y;
    out_f[o + 2u] = force.z;
    out_f[o + 3u] = torque_i.x;
    out_f[o + 4u] = torque_i.y;
    out_f[o + 5u] = torque_i.z;
    out_f[o + 6u] = torque_j.x;
    out_f[o + 7u] = torque_j.y;
    out_f[o + 8u] = torque_j.z;
    out_f[o + 9u] = rolling_i.x;
    out_f[o + 10u] = rolling_i.y;
    out_f[o + 11u] = rolling_i.z;
    out_f[o + 12u] = rolling_j.x;
    out_f[o + 13u] = rolling_j.y;
    out_f[o + 14u] = rolling_j.z;
    out_f[o + 15u] = f_n;
    out_f[o + 16u] = u_el + u_coh + u_t;
    out_f[o + 17u] = xi.x;
    out_f[o + 18u] = xi.y;
    out_f[o + 19u] = xi.z;
    var status = ST_INTERACTS;
    if bonded {
        status = status | ST_BONDED;
    }
    if slip {
        status = status | ST_SLIP;
    }
    out_u[i] = status;
}

// The contact laws of tilth_contact::PairLaw::compute_cached, in f64, as one function
// (`pair_law`) that the batch kernel (contact.wgsl) and the stepping kernels (step.wgsl) share;
// the host concatenates this file in front of either (SPEC §3; crates/tilth-contact/src/law.rs
// and its sub-modules). Every expression keeps the CPU's order of operations so that the two
// agree to rounding. Only +, −, ×, ÷ and sqrt are used: f64 exp/pow/sin are unreliable on
// Vulkan drivers, so everything else (β, the JKR constants, R*^{1/3}) comes from the host.
//
// The including module declares the bindings `pair_f`, `pair_u` (the material-pair table,
// layout in contact.rs `PairTable`) and `curve` (the universal JKR curve).

const PAIR_F: u32 = 16u;       // f64 slots per material pair
const PAIR_U: u32 = 2u;        // u32 slots per material pair

// normal model kinds (pair_u[0])
const HERTZ: u32 = 0u;
const JKR_EDEM: u32 = 1u;
const JKR_HYSTERETIC: u32 = 2u;

// the universal JKR curve (jkr_curve.rs): nodes at u = k h, k = 0 … N
const CURVE_N: f64 = 256.0lf;
const CURVE_INV_H: f64 = 16.0lf;
const CURVE_H: f64 = 0.0625lf;

// One contact as tilth_contact::ContactGeometry has it, with R*^{1/3} and the history.
struct LawIn {
    delta: f64,
    normal: vec3<f64>,
    r_star: f64,
    m_star: f64,
    rel_vel: vec3<f64>,
    arm_i: f64,
    arm_j: f64,
    omega_i: vec3<f64>,
    omega_j: vec3<f64>,
    inertia_i: f64,
    // ignored when `geometry` (Iⱼ = ∞)
    inertia_j: f64,
    dt: f64,
    r_cbrt: f64,
    shear: vec3<f64>,
    bonded: bool,
    geometry: bool,
}

// tilth_contact::ContactForces and the new history; `interacts` false is the CPU's `None`
// (and then the history is the default: ξ = 0, unbonded).
struct LawOut {
    interacts: bool,
    force: vec3<f64>,
    torque_i: vec3<f64>,
    torque_j: vec3<f64>,
    rolling_i: vec3<f64>,
    rolling_j: vec3<f64>,
    normal_force: f64,
    energy: f64,
    shear: vec3<f64>,
    bonded: bool,
    slip: bool,
    // n × Fₜ (τᵢ = (−armᵢ) n × Fₜ, τⱼ = (−armⱼ) n × Fₜ) and the CDT coefficients kᵢ, kⱼ
    // (rollingᵢ = ωᵢ kᵢ, rollingⱼ = ωⱼ kⱼ): what the step kernels store per pair
    n_x_ft: vec3<f64>,
    roll_k_i: f64,
    roll_k_j: f64,
}

fn law_none() -> LawOut {
    let z = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    return LawOut(false, z, z, z, z, z, 0.0lf, 0.0lf, z, false, false, z, 0.0lf, 0.0lf);
}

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

// CDT rolling torque −m ω̂ = k ω with k = −m/|ω|, m clamped to Iω/dt (rolling.rs
// `cdt_torque`); geometry has I = ∞. Returns k (0 where there is no torque), so that a
// kernel may store one number and rebuild the torque as ω k, bit for bit.
fn cdt_coefficient(magnitude: f64, omega: vec3<f64>, inertia: f64, dt: f64, infinite: bool) -> f64 {
    let w = sqrt(dot3(omega, omega));
    if !(w > 0.0lf) || !(magnitude > 0.0lf) {
        return 0.0lf;
    }
    var m = magnitude;
    if !infinite {
        m = min(magnitude, inertia * w / dt);
    }
    return -m / w;
}

// PairLaw::compute_cached for one contact of material pair `pair` (an index into pair_f/pair_u).
fn pair_law(pair: u32, c: LawIn) -> LawOut {
    let pf = pair * PAIR_F;
    let kind = pair_u[pair * PAIR_U];
    let has_curve = pair_u[pair * PAIR_U + 1u] != 0u;
    let d = c.delta;
    let n = c.normal;
    let r = c.r_star;
    let m_star = c.m_star;
    let rel_vel = c.rel_vel;
    let arm_i = c.arm_i;
    let arm_j = c.arm_j;
    let omega_i = c.omega_i;
    let omega_j = c.omega_j;
    let inertia_i = c.inertia_i;
    let inertia_j = c.inertia_j;
    let dt = c.dt;
    let r_cbrt = c.r_cbrt;
    let shear_in = c.shear;
    var bonded = c.bonded;
    let geometry = c.geometry;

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
            return law_none();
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
            return law_none();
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
    var k_i = 0.0lf;
    var k_j = 0.0lf;
    if mu_r > 0.0lf {
        // CDT: τ = −μr F_rep Rᵢ ω̂ᵢ (SPEC §3)
        let m = mu_r * f_rep;
        k_i = cdt_coefficient(m * arm_i, omega_i, inertia_i, dt, false);
        k_j = cdt_coefficient(m * arm_j, omega_j, inertia_j, dt, geometry);
        if k_i != 0.0lf {
            rolling_i = omega_i * k_i;
        }
        if k_j != 0.0lf {
            rolling_j = omega_j * k_j;
        }
    }
    let u_coh = -0.5lf * f_coh * max(d, 0.0lf);

    let force = f_n * n + f_t;
    let torque_i = (-arm_i) * n_x_ft;
    let torque_j = (-arm_j) * n_x_ft;
    return LawOut(true, force, torque_i, torque_j, rolling_i, rolling_j, f_n, u_el + u_coh + u_t, xi, bonded, slip, n_x_ft, k_i, k_j);
}

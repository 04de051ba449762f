// The velocity-Verlet step of tilth_dem::World on the device (issue 15, milestone 1: spheres,
// walls, periodic axes, every contact law; the neighbour lists are built by lists.wgsl, or by
// the host at the builds that sort the particles: the same lists either way). The host
// concatenates law.wgsl in front of this file. Each kernel mirrors its CPU counterpart
// expression by expression (crates/tilth-dem/src/integrate.rs, forces.rs), so that the two
// differ only by the order in which a particle's contact forces are summed.
//
// Per step: pair_forces (a thread per listed pair) → wall_forces (a thread per wall candidate)
// → gather_kick (a thread per particle: sums its pairs in a fixed order, its walls, the rolling
// clamp, the second half kick) → kick_drift of the next step (the first half kick, the velocity
// prediction, the drift, and the rebuild test). No float atomics: every sum is a gather in an
// order fixed by the lists, so a run is bit-identical run to run on one device.
//
// Buffer layouts (mirrored in world.rs):
//   state[n × ST]:   pos 0, vel 3, ω 6, v_pred 9, F 12, τ 15, x_build 18, elastic 21
//   konst[n × KN]:   R 0, m 1, 1/m 2, I 3, 1/I 4, R^{1/3} 5, material 6
//   pairs_u[np × 4]: i, j, image | law << 8, bonded
//   pairs_x[np × PX]: F 0, n × Fₜ 3, armᵢ 6, armⱼ 7, kᵢ 8, kⱼ 9, elastic 10 (τᵢ = (−armᵢ) n × Fₜ,
//                    τⱼ = (−armⱼ) n × Fₜ, rollᵢ = ωᵢ kᵢ, rollⱼ = ωⱼ kⱼ: the law's own values, rebuilt)
//   pairs_h[np × 4]: ξ 0, R*^{1/3} 3
//   wcon_u[nw × 4]:  particle, wall, bonded, interacts
//   wcon_x[nw × WX]: F 0, τ 3, roll 6, elastic 9, contact point 10, ξ 13
//   index_u:         row offsets (n + 1) | j-role offsets (n + 1) | wall offsets (n + 1) | j-role pairs
//   globals:         g 0, dt 3, ½dt 4, (½ skin)² 5, overlap limit 6, shifts 8 (27 × 3),
//                    reach 89 (nm²), walls at params.walls_base (16 per wall:
//                    point 0, normal 3, u 6, v 9, ½u 12, ½v 13, has extent 14, material 15)

// Threads per workgroup, set by the host when it makes the pipelines (GpuWorld::with_workgroup);
// the results do not depend on it (no thread reads another's partial sums).
override WORKGROUP: u32 = 64u;

// The record layouts and flag bits shared with the host (ST, KN, WX, WALL_F, G_SHIFTS, CU, CHU,
// CHF, CX, FLAG_OVERLAP, FLAG_BODY_OVERFLOW) are put in front of this source by the host
// (`world.rs` `layout_wgsl`), from its own constants.

const PX: u32 = 11u;
const G_GRAVITY: u32 = 0u;
const G_DT: u32 = 3u;
const G_HALF_DT: u32 = 4u;
const G_HALF_SKIN2: u32 = 5u;
const G_OVERLAP: u32 = 6u;
const G_REACH: u32 = 89u;

// flags[0] bits
const FLAG_REBUILD: u32 = 1u;
// a particle within reach of more triangles of one part than bodies.wgsl holds

struct StepParams {
    n: u32,
    npairs: u32,
    nwc: u32,
    nm: u32,
    walls_base: u32,
    jrole_base: u32,
    wall_off_base: u32,
    incid_base: u32,
}

@group(0) @binding(0) var<storage, read> pair_f: array<f64>;
@group(0) @binding(1) var<storage, read> pair_u: array<u32>;
@group(0) @binding(2) var<storage, read> curve: array<f64>;
@group(0) @binding(3) var<storage, read> globals: array<f64>;
@group(0) @binding(4) var<storage, read_write> state: array<f64>;
@group(0) @binding(5) var<storage, read> konst: array<f64>;
@group(0) @binding(6) var<storage, read_write> pairs_u: array<u32>;
@group(0) @binding(7) var<storage, read_write> pairs_x: array<f64>;
@group(0) @binding(8) var<storage, read> index_u: array<u32>;
@group(0) @binding(9) var<storage, read_write> wcon_u: array<u32>;
@group(0) @binding(10) var<storage, read_write> wcon_x: array<f64>;
@group(0) @binding(11) var<storage, read_write> flags: array<atomic<u32>>;
@group(0) @binding(12) var<uniform> params: StepParams;
@group(0) @binding(13) var<storage, read_write> pairs_h: array<f64>;
// the tool candidates of each particle (offsets n + 1 | candidate indices, in list order) and
// what each contributed (bodies.wgsl `body_forces`)
@group(0) @binding(14) var<storage, read> body_idx: array<u32>;
@group(0) @binding(15) var<storage, read> cand_x: array<f64>;

fn thread_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.y * (nwg.x * WORKGROUP) + gid.x;
}

fn st3(base: u32) -> vec3<f64> {
    return vec3<f64>(state[base], state[base + 1u], state[base + 2u]);
}

fn set_st3(base: u32, v: vec3<f64>) {
    state[base] = v.x;
    state[base + 1u] = v.y;
    state[base + 2u] = v.z;
}

fn gl3(base: u32) -> vec3<f64> {
    return vec3<f64>(globals[base], globals[base + 1u], globals[base + 2u]);
}

fn px3(base: u32) -> vec3<f64> {
    return vec3<f64>(pairs_x[base], pairs_x[base + 1u], pairs_x[base + 2u]);
}

fn set_px3(base: u32, v: vec3<f64>) {
    pairs_x[base] = v.x;
    pairs_x[base + 1u] = v.y;
    pairs_x[base + 2u] = v.z;
}

fn ph3(base: u32) -> vec3<f64> {
    return vec3<f64>(pairs_h[base], pairs_h[base + 1u], pairs_h[base + 2u]);
}

fn set_ph3(base: u32, v: vec3<f64>) {
    pairs_h[base] = v.x;
    pairs_h[base + 1u] = v.y;
    pairs_h[base + 2u] = v.z;
}

fn wx3(base: u32) -> vec3<f64> {
    return vec3<f64>(wcon_x[base], wcon_x[base + 1u], wcon_x[base + 2u]);
}

fn set_wx3(base: u32, v: vec3<f64>) {
    wcon_x[base] = v.x;
    wcon_x[base + 1u] = v.y;
    wcon_x[base + 2u] = v.z;
}

fn overlap_seen() -> bool {
    return (atomicLoad(&flags[0]) & (FLAG_OVERLAP | FLAG_BODY_OVERFLOW)) != 0u;
}

// The first half kick with the velocity prediction (integrate.rs `kick_predict_one`), the
// drift x += dt v and the rebuild test |x − x_build|² > (½ skin)² (`drift`; NaN rebuilds, and
// the host's rebuild then diagnoses it).
@compute @workgroup_size(WORKGROUP)
fn kick_drift(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    if i >= params.n || overlap_seen() {
        return;
    }
    let s = i * ST;
    let k = i * KN;
    let h = globals[G_HALF_DT];
    let a = st3(s + 12u) * konst[k + 2u] + gl3(G_GRAVITY);
    let v = st3(s + 3u) + h * a;
    let w = st3(s + 6u) + (h * konst[k + 4u]) * st3(s + 15u);
    set_st3(s + 3u, v);
    set_st3(s + 6u, w);
    set_st3(s + 9u, v + h * a);
    let x = st3(s) + globals[G_DT] * v;
    set_st3(s, x);
    let d = x - st3(s + 18u);
    if !(dot3(d, d) <= globals[G_HALF_SKIN2]) {
        atomicOr(&flags[0], FLAG_REBUILD);
    }
}

fn clear_pair(o: u32) {
    for (var s = 0u; s < PX; s = s + 1u) {
        pairs_x[o + s] = 0.0lf;
    }
}

// One listed pair i < j (forces.rs `Kernel::pair_cached`): the pair's force on i, what both
// torques and both rolling torques are made of, and the energy go to pairs_x; the history
// (pairs_h, pairs_u's bonded flag) is updated in place.
@compute @workgroup_size(WORKGROUP)
fn pair_forces(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = thread_index(gid, nwg);
    if k >= params.npairs {
        return;
    }
    let u = k * 4u;
    let i = pairs_u[u];
    let j = pairs_u[u + 1u];
    let code = pairs_u[u + 2u] & 255u;
    let law = pairs_u[u + 2u] >> 8u;
    let o = k * PX;
    let oh = k * 4u;
    let si = i * ST;
    let sj = j * ST;
    let ki = i * KN;
    let kj = j * KN;
    let d = st3(si) - (st3(sj) + gl3(G_SHIFTS + 3u * code));
    let ri = konst[ki];
    let rj = konst[kj];
    let rsum = ri + rj;
    let reach = rsum + globals[G_REACH + law];
    let dist2 = dot3(d, d);
    if dist2 >= reach * reach {
        // out of range: no force, and the history is the default
        clear_pair(o);
        set_ph3(oh, vec3<f64>(0.0lf, 0.0lf, 0.0lf));
        pairs_u[u + 3u] = 0u;
        return;
    }
    if dist2 > rsum * rsum && pairs_u[u + 3u] == 0u && pair_u[law * PAIR_U] == JKR_HYSTERETIC {
        // hysteretic JKR, apart and not bonded: no force, the history as it is
        clear_pair(o);
        return;
    }
    let dist = sqrt(dist2);
    let n = d * (1.0lf / dist);
    let delta = rsum - dist;
    let rmin = min(ri, rj);
    if delta > globals[G_OVERLAP] * rmin {
        atomicOr(&flags[0], FLAG_OVERLAP);
    }
    let arm_i = ri - 0.5lf * delta;
    let arm_j = rj - 0.5lf * delta;
    let wi = st3(si + 6u);
    let wj = st3(sj + 6u);
    let mi = konst[ki + 1u];
    let mj = konst[kj + 1u];
    let c = LawIn(
        delta,
        n,
        ri * rj / rsum,
        mi * mj / (mi + mj),
        st3(si + 9u) - st3(sj + 9u) - cross3(arm_i * wi + arm_j * wj, n),
        arm_i,
        arm_j,
        wi,
        wj,
        konst[ki + 3u],
        konst[kj + 3u],
        globals[G_DT],
        pairs_h[oh + 3u],
        ph3(oh),
        pairs_u[u + 3u] != 0u,
        false,
    );
    let r = pair_law(law, c);
    if !r.interacts {
        clear_pair(o);
        set_ph3(oh, vec3<f64>(0.0lf, 0.0lf, 0.0lf));
        pairs_u[u + 3u] = 0u;
        return;
    }
    set_px3(o, r.force);
    set_px3(o + 3u, r.n_x_ft);
    pairs_x[o + 6u] = arm_i;
    pairs_x[o + 7u] = arm_j;
    pairs_x[o + 8u] = r.roll_k_i;
    pairs_x[o + 9u] = r.roll_k_j;
    pairs_x[o + 10u] = r.energy;
    set_ph3(oh, r.shear);
    pairs_u[u + 3u] = select(0u, 1u, r.bonded);
}

// One particle–wall candidate (forces.rs `Kernel::wall`; `Plane::signed_distance`).
@compute @workgroup_size(WORKGROUP)
fn wall_forces(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = thread_index(gid, nwg);
    if c >= params.nwc {
        return;
    }
    let u = c * 4u;
    let i = wcon_u[u];
    let w = wcon_u[u + 1u];
    let o = c * WX;
    let wb = params.walls_base + w * WALL_F;
    let si = i * ST;
    let ki = i * KN;
    let x = st3(si);
    let rel = x - gl3(wb);
    let normal = gl3(wb + 3u);
    var touches = true;
    if globals[wb + 14u] != 0.0lf {
        if abs(dot3(rel, gl3(wb + 6u))) > globals[wb + 12u] || abs(dot3(rel, gl3(wb + 9u))) > globals[wb + 13u] {
            touches = false;
        }
    }
    var r = law_none();
    if touches {
        let gap = dot3(rel, normal);
        let rad = konst[ki];
        let delta = rad - gap;
        if delta > globals[G_OVERLAP] * rad {
            atomicOr(&flags[0], FLAG_OVERLAP);
        }
        let arm = rad - delta;
        let wi = st3(si + 6u);
        let law = u32(konst[ki + 6u]) * params.nm + u32(globals[wb + 15u]);
        let lc = LawIn(
            delta,
            normal,
            rad,
            konst[ki + 1u],
            st3(si + 9u) - cross3(arm * wi, normal),
            arm,
            0.0lf,
            wi,
            vec3<f64>(0.0lf, 0.0lf, 0.0lf),
            konst[ki + 3u],
            0.0lf,
            globals[G_DT],
            konst[ki + 5u],
            wx3(o + 13u),
            wcon_u[u + 2u] != 0u,
            true,
        );
        r = pair_law(law, lc);
        if r.interacts {
            set_wx3(o + 10u, x - arm * normal);
        }
    }
    set_wx3(o, r.force);
    set_wx3(o + 3u, r.torque_i);
    set_wx3(o + 6u, r.rolling_i);
    wcon_x[o + 9u] = r.energy;
    set_wx3(o + 13u, r.shear);
    wcon_u[u + 2u] = select(0u, 1u, r.bonded);
    wcon_u[u + 3u] = select(0u, 1u, r.interacts);
}

// A particle's forces in a fixed order: its pairs as j (ascending pair index), then its own
// row (i), then its walls in list order, then its tool candidates in list order; the rolling clamp |τ_roll| ≤ I|ω|/dt
// (forces.rs `clamp_rolling`); the second half kick (integrate.rs `kick_one`).
@compute @workgroup_size(WORKGROUP)
fn gather_kick(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    if i >= params.n || overlap_seen() {
        return;
    }
    let z = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    let s = i * ST;
    // this particle's ω, as the law saw it: its rolling torques are ω k
    let w = st3(s + 6u);
    var f = z;
    var t = z;
    var rl = z;
    for (var e = index_u[params.jrole_base + i]; e < index_u[params.jrole_base + i + 1u]; e = e + 1u) {
        let o = index_u[params.incid_base + e] * PX;
        f = f - px3(o);
        t = t + (-pairs_x[o + 7u]) * px3(o + 3u);
        let kj = pairs_x[o + 9u];
        if kj != 0.0lf {
            rl = rl + w * kj;
        }
    }
    var fi = z;
    var ti = z;
    var ri = z;
    var ei = 0.0lf;
    for (var k = index_u[i]; k < index_u[i + 1u]; k = k + 1u) {
        let o = k * PX;
        fi = fi + px3(o);
        ti = ti + (-pairs_x[o + 6u]) * px3(o + 3u);
        let ki = pairs_x[o + 8u];
        if ki != 0.0lf {
            ri = ri + w * ki;
        }
        ei = ei + pairs_x[o + 10u];
    }
    f = f + fi;
    t = t + ti;
    rl = rl + ri;
    for (var c = index_u[params.wall_off_base + i]; c < index_u[params.wall_off_base + i + 1u]; c = c + 1u) {
        if wcon_u[c * 4u + 3u] != 0u {
            let o = c * WX;
            f = f + wx3(o);
            t = t + wx3(o + 3u);
            rl = rl + wx3(o + 6u);
            ei = ei + wcon_x[o + 9u];
        }
    }
    // its tool candidates in list order (body, part), each the sum over its patches
    // (bodies.rs `body_forces`)
    let cands = params.n + 1u;
    for (var e = body_idx[i]; e < body_idx[i + 1u]; e = e + 1u) {
        let o = body_idx[cands + e] * CX;
        if cand_x[o + 19u] != 0.0lf {
            f = f + vec3<f64>(cand_x[o], cand_x[o + 1u], cand_x[o + 2u]);
            t = t + vec3<f64>(cand_x[o + 3u], cand_x[o + 4u], cand_x[o + 5u]);
            rl = rl + vec3<f64>(cand_x[o + 6u], cand_x[o + 7u], cand_x[o + 8u]);
            ei = ei + cand_x[o + 9u];
        }
    }
    let k = i * KN;
    let dt = globals[G_DT];
    let r2 = dot3(rl, rl);
    if r2 > 0.0lf {
        let limit = konst[k + 3u] * sqrt(dot3(w, w)) / dt;
        if r2 > limit * limit {
            t = t + rl * (limit / sqrt(r2));
        } else {
            t = t + rl;
        }
    }
    set_st3(s + 12u, f);
    set_st3(s + 15u, t);
    state[s + 21u] = ei;
    let h = globals[G_HALF_DT];
    set_st3(s + 3u, st3(s + 3u) + h * (f * konst[k + 2u] + gl3(G_GRAVITY)));
    set_st3(s + 6u, w + (h * konst[k + 4u]) * t);
}

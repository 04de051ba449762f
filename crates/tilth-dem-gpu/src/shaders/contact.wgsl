// The batch kernel: one thread per contact of a ContactBatch, the law of law.wgsl (which the
// host concatenates in front of this file) evaluated and its result written out.
//
// Buffer layouts: see crates/tilth-dem-gpu/src/contact.rs (the constants there and the
// offsets here must match; the conformance test checks every output slot).

const IN_F: u32 = 24u;         // f64 slots per contact (input)
const IN_U: u32 = 2u;          // u32 slots per contact (input)
const OUT_F: u32 = 20u;        // f64 slots per contact (output)

// contact flags (in_u[1])
const FLAG_BONDED: u32 = 1u;
const FLAG_GEOMETRY: u32 = 2u;

// status bits (out_u)
const ST_INTERACTS: u32 = 1u;
const ST_BONDED: u32 = 2u;
const ST_SLIP: u32 = 4u;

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

fn load3(base: u32) -> vec3<f64> {
    return vec3<f64>(in_f[base], in_f[base + 1u], in_f[base + 2u]);
}

fn store3(base: u32, v: vec3<f64>) {
    out_f[base] = v.x;
    out_f[base + 1u] = v.y;
    out_f[base + 2u] = v.z;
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
    let flags = in_u[i * IN_U + 1u];
    let c = LawIn(
        in_f[b],            // δ
        load3(b + 1u),      // n
        in_f[b + 4u],       // R*
        in_f[b + 5u],       // m*
        load3(b + 6u),      // v_rel
        in_f[b + 9u],       // armᵢ
        in_f[b + 10u],      // armⱼ
        load3(b + 11u),     // ωᵢ
        load3(b + 14u),     // ωⱼ
        in_f[b + 17u],      // Iᵢ
        in_f[b + 18u],      // Iⱼ
        in_f[b + 19u],      // dt
        in_f[b + 20u],      // R*^{1/3}
        load3(b + 21u),     // ξ
        (flags & FLAG_BONDED) != 0u,
        (flags & FLAG_GEOMETRY) != 0u,
    );
    let r = pair_law(in_u[i * IN_U], c);
    let o = i * OUT_F;
    if !r.interacts {
        for (var s = 0u; s < OUT_F; s = s + 1u) {
            out_f[o + s] = 0.0lf;
        }
        out_u[i] = 0u;
        return;
    }
    store3(o, r.force);
    store3(o + 3u, r.torque_i);
    store3(o + 6u, r.torque_j);
    store3(o + 9u, r.rolling_i);
    store3(o + 12u, r.rolling_j);
    out_f[o + 15u] = r.normal_force;
    out_f[o + 16u] = r.energy;
    store3(o + 17u, r.shear);
    var status = ST_INTERACTS;
    if r.bonded {
        status = status | ST_BONDED;
    }
    if r.slip {
        status = status | ST_SLIP;
    }
    out_u[i] = status;
}

// Moving mesh tools on the device (issue 15, milestone 3): the particle–body contacts of
// tilth_dem::bodies (`candidate_forces`, `body_forces`, `integrate_work`) and the sphere–mesh
// contact of tilth_geom (`Mesh::sphere_contacts_among`: `triangle_contact`, Ericson's closest
// point, `reduce_contacts`), expression by expression, so that the device's contacts are the
// CPU's bit for bit. The host concatenates law.wgsl in front of this file.
//
// The candidate lists — (particle, body, part) with the part's triangles within the body skin,
// in body, slot, part order — are built by the host (world/bodies.rs) at an upload, else by the
// device (tool_lists.wgsl), at the host's frequency, with their per-patch histories; the bodies' poses and velocity fields of each step
// are computed by the host from the motion schedules and uploaded as `frames`.
//
// Per step: body_forces (a thread per candidate: its contacts, reduced to one per touched smooth
// patch, each through the particle–geometry law with the tool's surface velocity; the history
// carried per patch) → [gather_kick in step.wgsl adds each particle's candidates, in list order,
// after its walls] → load_block_sums (a thread per (block of LOAD_CHUNK slots, part): the part's
// touching candidates of the block summed in list order) → part_load_sums (a thread per part: the
// block sums in block order, the CPU's blocked sum of bodies.rs `body_forces` bit for bit; the
// work ∫ power dt) → load_totals (one thread: the running sum of the tools' total force over
// the steps, the study's mean load between readings). No float atomics.
//
// Per-triangle tool forces (`record_triangle_forces`): body_forces keeps, for a part of a body
// that records them, the first MAX_PATCHES contacts of each candidate as (part-local triangle,
// force on the tool), as bodies.rs `CandidateOut::per_contact` does; the host sums them per
// triangle in candidate order when it reads the mirror (world/bodies.rs), not every step.
//
// Buffer layouts (mirrored in world/bodies.rs):
//   mesh_f[ntri × TF]:  corners 0 (3 × 3), normal 9
//   mesh_u:             triangles (ntri × TU: vertex 0..3, neighbour 3..6 (global index or
//                       NO_NEIGHBOUR), patch 6 (part-local), part 7) | vertex → triangles offsets
//                       at vt_off_base (nvert + 1) | their triangles at vt_list_base | parts at
//                       part_base (PU each: body, material, flags (1: rolling in the loads,
//                       2: per-triangle forces recorded), first triangle)
//   frames:             overlap limit 0, dt 1; bodies from 8 (FR each: rotation x y z w 0,
//                       translation 4, reference point 7, linear 10, Ω 13, travel 16, placement 19)
//   cand_u:             rows (ncand × CU: slot, part, first near, end near) | near triangles
//                       (global indices) at near_base
//   cand_hu[ncand × CHU]: patches 0, patch ids 1..5, bonded 5..9
//   cand_h[ncand × CHF]:  ξ of each patch at 3 s
//   cand_x[ncand × CX]:   F 0, τ 3, τ_roll 6, elastic 9, load F 10, load τ 13, power 16,
//                       normal force 17, overlap 18, touching 19, deepest triangle 20 (part-local),
//                       per-contact count 21 (recorded parts only, else 0), per contact k < 4
//                       at 24 + 4k: part-local triangle, force on the tool (3); after the
//                       candidates, at ncand × CX, the part-load block sums (LP each, block k
//                       of part q at k nparts + q: force 0, torque 3, power 6)
//   loads[nparts × LD]:  F 0, τ 3, power 6, work 7; then at max(nparts, 1) × LD the tools'
//                       total force summed over the steps (3) and that sum before the last step (3)

override WORKGROUP: u32 = 64u;

// The record layouts and flag bits shared with the host (ST, KN, WX, WALL_F, G_SHIFTS, CU, CHU,
// CHF, CX, LP, LOAD_CHUNK, FLAG_OVERLAP, FLAG_BODY_OVERFLOW) are put in front of this source by
// the host (`world.rs` `layout_wgsl`), from its own constants (LOAD_CHUNK is
// tilth_dem::bodies::LOAD_CHUNK, the CPU's).

const TF: u32 = 12u;
const TU: u32 = 8u;
const PU: u32 = 4u;
const FR: u32 = 24u;
const F_BODIES: u32 = 8u;
// first per-contact slot of a candidate's outputs
const CX_CONTACTS: u32 = 24u;
const LD: u32 = 8u;
const MAX_PATCHES: u32 = 4u;
// the most triangles within reach of one particle on one part (beyond: FLAG_BODY_OVERFLOW)
const MAX_NEAR: u32 = 32u;
const NO_NEIGHBOUR: u32 = 0xffffffffu;


// features (tilth_geom::Feature): face 0, edge k 1 + k, vertex k 4 + k
const FACE: u32 = 0u;
const EDGE: u32 = 1u;
const VERTEX: u32 = 4u;

struct BodyParams {
    ncand: u32,
    nm: u32,
    near_base: u32,
    vt_off_base: u32,
    vt_list_base: u32,
    part_base: u32,
    nparts: u32,
    ntri: u32,
    // particle slots (for the blocks of the part-load sums)
    n: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<storage, read> pair_f: array<f64>;
@group(0) @binding(1) var<storage, read> pair_u: array<u32>;
@group(0) @binding(2) var<storage, read> curve: array<f64>;
@group(0) @binding(3) var<storage, read> globals: array<f64>;
@group(0) @binding(4) var<storage, read> state: array<f64>;
@group(0) @binding(5) var<storage, read> konst: array<f64>;
@group(0) @binding(6) var<storage, read> mesh_f: array<f64>;
@group(0) @binding(7) var<storage, read> mesh_u: array<u32>;
@group(0) @binding(8) var<storage, read> frames: array<f64>;
@group(0) @binding(9) var<storage, read> cand_u: array<u32>;
@group(0) @binding(10) var<storage, read_write> cand_hu: array<u32>;
@group(0) @binding(11) var<storage, read_write> cand_h: array<f64>;
@group(0) @binding(12) var<storage, read_write> cand_x: array<f64>;
@group(0) @binding(13) var<storage, read_write> flags: array<atomic<u32>>;
@group(0) @binding(14) var<storage, read_write> loads: array<f64>;
@group(0) @binding(15) var<uniform> bp: BodyParams;

fn thread_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.y * (nwg.x * WORKGROUP) + gid.x;
}

fn st3(base: u32) -> vec3<f64> {
    return vec3<f64>(state[base], state[base + 1u], state[base + 2u]);
}

fn fr3(base: u32) -> vec3<f64> {
    return vec3<f64>(frames[base], frames[base + 1u], frames[base + 2u]);
}

fn mf3(base: u32) -> vec3<f64> {
    return vec3<f64>(mesh_f[base], mesh_f[base + 1u], mesh_f[base + 2u]);
}

fn ch3(base: u32) -> vec3<f64> {
    return vec3<f64>(cand_h[base], cand_h[base + 1u], cand_h[base + 2u]);
}

fn set_ch3(base: u32, v: vec3<f64>) {
    cand_h[base] = v.x;
    cand_h[base + 1u] = v.y;
    cand_h[base + 2u] = v.z;
}

fn cx3(base: u32) -> vec3<f64> {
    return vec3<f64>(cand_x[base], cand_x[base + 1u], cand_x[base + 2u]);
}

fn set_cx3(base: u32, v: vec3<f64>) {
    cand_x[base] = v.x;
    cand_x[base + 1u] = v.y;
    cand_x[base + 2u] = v.z;
}

fn ld3(base: u32) -> vec3<f64> {
    return vec3<f64>(loads[base], loads[base + 1u], loads[base + 2u]);
}

fn set_ld3(base: u32, v: vec3<f64>) {
    loads[base] = v.x;
    loads[base + 1u] = v.y;
    loads[base + 2u] = v.z;
}

fn len2(v: vec3<f64>) -> f64 {
    return dot3(v, v);
}

// One sphere–triangle contact (tilth_geom::MeshContact), body frame.
struct MeshContact {
    point: vec3<f64>,
    normal: vec3<f64>,
    distance: f64,
    triangle: u32,
    feature: u32,
    surface: u32,
}

fn rank(feature: u32) -> u32 {
    if feature == FACE {
        return 0u;
    }
    if feature < VERTEX {
        return 1u;
    }
    return 2u;
}

// (distance, rank, triangle) of a before b (contact.rs `better`).
fn better(a: MeshContact, b: MeshContact) -> bool {
    if a.distance != b.distance {
        return a.distance < b.distance;
    }
    let ra = rank(a.feature);
    let rb = rank(b.feature);
    if ra != rb {
        return ra < rb;
    }
    return a.triangle < b.triangle;
}

struct Closest {
    q: vec3<f64>,
    feature: u32,
}

// Ericson §5.1.5 (closest.rs `closest_point_on_triangle`).
fn closest_point_on_triangle(p: vec3<f64>, a: vec3<f64>, b: vec3<f64>, c: vec3<f64>) -> Closest {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot3(ab, ap);
    let d2 = dot3(ac, ap);
    if d1 <= 0.0lf && d2 <= 0.0lf {
        return Closest(a, VERTEX);
    }
    let bp = p - b;
    let d3 = dot3(ab, bp);
    let d4 = dot3(ac, bp);
    if d3 >= 0.0lf && d4 <= d3 {
        return Closest(b, VERTEX + 1u);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0lf && d1 >= 0.0lf && d3 <= 0.0lf {
        let v = d1 / (d1 - d3);
        return Closest(a + ab * v, EDGE);
    }
    let cp = p - c;
    let d5 = dot3(ab, cp);
    let d6 = dot3(ac, cp);
    if d6 >= 0.0lf && d5 <= d6 {
        return Closest(c, VERTEX + 2u);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0lf && d2 >= 0.0lf && d6 <= 0.0lf {
        let w = d2 / (d2 - d6);
        return Closest(a + ac * w, EDGE + 2u);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0lf && (d4 - d3) >= 0.0lf && (d5 - d6) >= 0.0lf {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return Closest(b + (c - b) * w, EDGE + 1u);
    }
    let denom = 1.0lf / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    return Closest(a + ab * v + ac * w, FACE);
}

fn corner(t: u32, k: u32) -> vec3<f64> {
    return mf3(t * TF + 3u * k);
}

// The contacts of one candidate, before and after the reduction.
var<private> mc: array<MeshContact, MAX_NEAR>;
var<private> keep: array<bool, MAX_NEAR>;
var<private> red: array<MeshContact, MAX_NEAR>;

// contact.rs `triangle_contact`: the closest point of global triangle t to p (body frame) if
// within reach, appended to `mc` at `at`; returns whether it was.
fn triangle_contact(p: vec3<f64>, t: u32, reach2: f64, at: u32) -> bool {
    let c0 = corner(t, 0u);
    let c1 = corner(t, 1u);
    let c2 = corner(t, 2u);
    let cl = closest_point_on_triangle(p, c0, c1, c2);
    var q = cl.q;
    var feature = cl.feature;
    let n = mf3(t * TF + 9u);
    let surface = mesh_u[t * TU + 6u];
    if feature == FACE {
        // exact plane projection
        let h = dot3(p - c0, n);
        if h * h > reach2 {
            return false;
        }
        q = p - n * h;
        var normal = n;
        if h < 0.0lf {
            normal = -n;
        }
        mc[at] = MeshContact(q, normal, abs(h), t, feature, surface);
        return true;
    }
    if feature < VERTEX {
        let k = feature - EDGE;
        let a = corner(t, k);
        let b = corner(t, (k + 1u) % 3u);
        let snap2 = 1e-20lf * len2(b - a);
        if len2(q - a) <= snap2 {
            q = a;
            feature = VERTEX + k;
        } else if len2(q - b) <= snap2 {
            q = b;
            feature = VERTEX + (k + 1u) % 3u;
        }
    }
    let d2 = len2(p - q);
    if d2 > reach2 {
        return false;
    }
    let distance = sqrt(d2);
    var normal = n;
    if distance > 0.0lf {
        normal = (p - q) / distance;
    }
    mc[at] = MeshContact(q, normal, distance, t, feature, surface);
    return true;
}

// `closer(o)` of contact.rs `is_local_minimum`: a contact on triangle o that is a face contact
// or closer than `d` by more than tol_d.
fn closer(o: u32, d: f64, tol_d: f64, count: u32) -> bool {
    for (var k = 0u; k < count; k = k + 1u) {
        if mc[k].triangle == o && (mc[k].feature == FACE || mc[k].distance < d - tol_d) {
            return true;
        }
    }
    return false;
}

// Rule 1 of contact.rs for the edge or vertex contact mc[i].
fn is_local_minimum(i: u32, tol_d: f64, count: u32) -> bool {
    let c = mc[i];
    let t = c.triangle;
    if c.feature == FACE {
        return true;
    }
    if c.feature < VERTEX {
        let o = mesh_u[t * TU + 3u + (c.feature - EDGE)];
        return o == NO_NEIGHBOUR || !closer(o, c.distance, tol_d, count);
    }
    let v = mesh_u[t * TU + (c.feature - VERTEX)];
    for (var e = mesh_u[bp.vt_off_base + v]; e < mesh_u[bp.vt_off_base + v + 1u]; e = e + 1u) {
        let o = mesh_u[bp.vt_list_base + e];
        if o != t && closer(o, c.distance, tol_d, count) {
            return false;
        }
    }
    return true;
}

// contact.rs `reduce_contacts` over mc[0..count]: the result in red[0..returned].
fn reduce_contacts(radius: f64, reach: f64, count: u32) -> u32 {
    let tol_q = 1e-6lf * max(radius, 2.2250738585072014e-308lf);
    let tol_d = tol_q * tol_q / (4.0lf * reach);
    if count <= 1u {
        if count == 1u {
            red[0] = mc[0];
        }
        return count;
    }
    // all on one patch: the best
    let p0 = mc[0].surface;
    var same = true;
    for (var i = 1u; i < count; i = i + 1u) {
        if mc[i].surface != p0 {
            same = false;
        }
    }
    if same {
        var best = 0u;
        for (var i = 1u; i < count; i = i + 1u) {
            if better(mc[i], mc[best]) {
                best = i;
            }
        }
        red[0] = mc[best];
        return 1u;
    }
    // 1. local minima only
    var left = 0u;
    for (var i = 0u; i < count; i = i + 1u) {
        keep[i] = mc[i].feature == FACE || is_local_minimum(i, tol_d, count);
        if keep[i] {
            left = left + 1u;
        }
    }
    if left <= 1u {
        for (var i = 0u; i < count; i = i + 1u) {
            if keep[i] {
                red[0] = mc[i];
            }
        }
        return left;
    }
    // 2. one contact per patch, in ascending patch order: the best of each
    var n = 0u;
    var have_last = false;
    var last = 0u;
    loop {
        var found = false;
        var next = 0u;
        for (var i = 0u; i < count; i = i + 1u) {
            if keep[i] && (!have_last || mc[i].surface > last) && (!found || mc[i].surface < next) {
                next = mc[i].surface;
                found = true;
            }
        }
        if !found {
            break;
        }
        var best = 0u;
        var have_best = false;
        for (var i = 0u; i < count; i = i + 1u) {
            if keep[i] && mc[i].surface == next && (!have_best || better(mc[i], mc[best])) {
                best = i;
                have_best = true;
            }
        }
        red[n] = mc[best];
        n = n + 1u;
        last = next;
        have_last = true;
    }
    // 3. merge contacts of different patches at the same point on the same side
    var kept = 0u;
    for (var i = 0u; i < n; i = i + 1u) {
        let c = red[i];
        var dup = false;
        var j = 0u;
        for (var k = 0u; k < kept; k = k + 1u) {
            if len2(red[k].point - c.point) <= tol_q * tol_q && dot3(red[k].normal, c.normal) > 0.0lf {
                j = k;
                dup = true;
                break;
            }
        }
        if dup {
            let k = red[j];
            let rc = rank(c.feature);
            let rk = rank(k.feature);
            if rc < rk || (rc == rk && c.triangle < k.triangle) {
                red[j] = c;
            }
        } else {
            red[kept] = c;
            kept = kept + 1u;
        }
    }
    return kept;
}

fn clear_out(o: u32) {
    for (var s = 0u; s < CX; s = s + 1u) {
        cand_x[o + s] = 0.0lf;
    }
}

// One candidate (bodies.rs `candidate_forces`): the contacts of the particle with its part at
// the body's pose of this step, each through the particle–geometry law with the tool's
// velocity v + Ω × r at the contact point; the sums for the particle and for the part's loads go
// to cand_x, the per-patch histories are carried in cand_hu / cand_h.
@compute @workgroup_size(WORKGROUP)
fn body_forces(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = thread_index(gid, nwg);
    if c >= bp.ncand {
        return;
    }
    let slot = cand_u[c * CU];
    let part = cand_u[c * CU + 1u];
    let near0 = cand_u[c * CU + 2u];
    let near1 = cand_u[c * CU + 3u];
    let pt = bp.part_base + part * PU;
    let body = mesh_u[pt];
    let material = mesh_u[pt + 1u];
    let rolling_in_loads = (mesh_u[pt + 2u] & 1u) != 0u;
    let record = (mesh_u[pt + 2u] & 2u) != 0u;
    let tri0 = mesh_u[pt + 3u];
    let fb = F_BODIES + body * FR;
    let rot = vec4<f64>(frames[fb], frames[fb + 1u], frames[fb + 2u], frames[fb + 3u]);
    let inv = vec4<f64>(-rot.x, -rot.y, -rot.z, rot.w);
    let translation = fr3(fb + 4u);
    let reference = fr3(fb + 7u);
    let linear = fr3(fb + 10u);
    let omega_b = fr3(fb + 13u);
    let travel = fr3(fb + 16u);
    let placement = fr3(fb + 19u);
    let one = frames[2];
    let si = slot * ST;
    let ki = slot * KN;
    let r = konst[ki];
    let x_body = quat_rotate(inv, st3(si) - translation, one);
    // sphere_contacts_among(x_body, r, 0, near)
    var count = 0u;
    let reach = r + 0.0lf;
    if reach > 0.0lf {
        let reach2 = reach * reach;
        for (var e = near0; e < near1; e = e + 1u) {
            if count == MAX_NEAR {
                atomicOr(&flags[0], FLAG_BODY_OVERFLOW);
                break;
            }
            if triangle_contact(x_body, cand_u[bp.near_base + e], reach2, count) {
                count = count + 1u;
            }
        }
    }
    let nc = reduce_contacts(r, reach, count);
    let law = u32(konst[ki + 6u]) * bp.nm + material;
    let wi = st3(si + 6u);
    let vi = st3(si + 9u);
    let mass = konst[ki + 1u];
    let inertia = konst[ki + 3u];
    let dt = frames[1];
    let limit = frames[0];
    let z = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    let u = c * CHU;
    let h0 = c * CHF;
    let patches = cand_hu[u];
    var old_patch: array<u32, MAX_PATCHES>;
    var old_shear: array<vec3<f64>, MAX_PATCHES>;
    var old_bonded: array<bool, MAX_PATCHES>;
    for (var s = 0u; s < MAX_PATCHES; s = s + 1u) {
        old_patch[s] = cand_hu[u + 1u + s];
        old_shear[s] = ch3(h0 + 3u * s);
        old_bonded[s] = cand_hu[u + 5u + s] != 0u;
    }
    var new_patch: array<u32, MAX_PATCHES>;
    var new_shear: array<vec3<f64>, MAX_PATCHES>;
    var new_bonded: array<bool, MAX_PATCHES>;
    for (var s = 0u; s < MAX_PATCHES; s = s + 1u) {
        new_patch[s] = 0u;
        new_shear[s] = z;
        new_bonded[s] = false;
    }
    var kept = 0u;
    var force = z;
    var torque = z;
    var rolling = z;
    var elastic = 0.0lf;
    var load_force = z;
    var load_torque = z;
    var power = 0.0lf;
    var normal_force = 0.0lf;
    var touching = false;
    var deepest = 0.0lf;
    var have_deepest = false;
    var triangle = 0u;
    var overlap = 0.0lf;
    let o = c * CX;
    var contacts = 0u;
    for (var k = 0u; k < nc; k = k + 1u) {
        let m = red[k];
        let delta = r - m.distance;
        let n = quat_rotate(rot, m.normal, one);
        let xc = quat_rotate(rot, m.point, one) + translation;
        let arm = m.distance;
        // VelocityField::at(xc − placement)
        let v_tool = linear + cross3(omega_b, (xc - placement) - travel);
        var shear = z;
        var bonded = false;
        for (var s = 0u; s < patches; s = s + 1u) {
            if old_patch[s] == m.surface {
                shear = old_shear[s];
                bonded = old_bonded[s];
                break;
            }
        }
        let lc = LawIn(
            delta,
            n,
            r,
            mass,
            vi - cross3(arm * wi, n) - v_tool,
            arm,
            0.0lf,
            wi,
            omega_b,
            inertia,
            0.0lf,
            dt,
            konst[ki + 5u],
            shear,
            bonded,
            true,
        );
        let f = pair_law(law, lc);
        if !f.interacts {
            continue;
        }
        if kept < MAX_PATCHES {
            new_patch[kept] = m.surface;
            new_shear[kept] = f.shear;
            new_bonded[kept] = f.bonded;
            kept = kept + 1u;
        }
        if delta > limit * r {
            atomicOr(&flags[0], FLAG_OVERLAP);
        }
        force = force + f.force;
        torque = torque + f.torque_i;
        rolling = rolling + f.rolling_i;
        elastic = elastic + f.energy;
        load_force = load_force - f.force;
        if record && contacts < MAX_PATCHES {
            let pc = o + CX_CONTACTS + 4u * contacts;
            cand_x[pc] = f64(m.triangle - tri0);
            set_cx3(pc + 1u, -f.force);
            contacts = contacts + 1u;
        }
        load_torque = load_torque + cross_exact(xc - reference, -f.force, one);
        if rolling_in_loads {
            load_torque = load_torque - f.rolling_i;
        }
        power = power + dot3(f.force, v_tool);
        normal_force = normal_force + f.normal_force;
        touching = true;
        if !have_deepest || delta > deepest {
            have_deepest = true;
            deepest = delta;
            triangle = m.triangle - tri0;
            overlap = delta;
        }
    }
    cand_hu[u] = kept;
    for (var s = 0u; s < MAX_PATCHES; s = s + 1u) {
        cand_hu[u + 1u + s] = new_patch[s];
        cand_hu[u + 5u + s] = select(0u, 1u, new_bonded[s]);
        set_ch3(h0 + 3u * s, new_shear[s]);
    }
    set_cx3(o, force);
    set_cx3(o + 3u, torque);
    set_cx3(o + 6u, rolling);
    cand_x[o + 9u] = elastic;
    set_cx3(o + 10u, load_force);
    set_cx3(o + 13u, load_torque);
    cand_x[o + 16u] = power;
    cand_x[o + 17u] = normal_force;
    cand_x[o + 18u] = overlap;
    cand_x[o + 19u] = select(0.0lf, 1.0lf, touching);
    cand_x[o + 20u] = f64(triangle);
    cand_x[o + 21u] = f64(contacts);
}

fn part_body(q: u32) -> u32 {
    return mesh_u[bp.part_base + q * PU];
}

// Blocks of LOAD_CHUNK particle slots of the part-load sums.
fn load_blocks() -> u32 {
    return (bp.n + LOAD_CHUNK - 1u) / LOAD_CHUNK;
}

// Whether candidate c is listed before (body b, slot): the rows are in body, slot, part order.
fn cand_before(c: u32, b: u32, slot: u32) -> bool {
    let cb = part_body(cand_u[c * CU + 1u]);
    return cb < b || (cb == b && cand_u[c * CU] < slot);
}

fn skip_loads() -> bool {
    return (atomicLoad(&flags[0]) & (FLAG_OVERLAP | FLAG_BODY_OVERFLOW)) != 0u;
}

// The parts' loads, step 1 of 3 (bodies.rs `body_forces`, its blocked sum): thread t = k nparts
// + q sums the loads of part q's touching candidates with slots in block k
// ([k LOAD_CHUNK, (k + 1) LOAD_CHUNK)), in list order from zero, into the block sums after the
// candidates' outputs (cand_x at ncand × CX, LP each). The block's candidates are found by a
// binary search of the rows. Skipped when the step saw an overlap beyond the limit (no step was
// made).
@compute @workgroup_size(WORKGROUP)
fn load_block_sums(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let t = thread_index(gid, nwg);
    if t >= load_blocks() * bp.nparts || skip_loads() {
        return;
    }
    let k = t / bp.nparts;
    let q = t % bp.nparts;
    let b = part_body(q);
    let lo = k * LOAD_CHUNK;
    let hi = lo + LOAD_CHUNK;
    var first = 0u;
    var end = bp.ncand;
    while first < end {
        let m = first + (end - first) / 2u;
        if cand_before(m, b, lo) {
            first = m + 1u;
        } else {
            end = m;
        }
    }
    let z = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    var force = z;
    var torque = z;
    var power = 0.0lf;
    for (var c = first; c < bp.ncand; c = c + 1u) {
        let gp = cand_u[c * CU + 1u];
        if part_body(gp) != b || cand_u[c * CU] >= hi {
            break;
        }
        let o = c * CX;
        if gp != q || cand_x[o + 19u] == 0.0lf {
            continue;
        }
        force = force + cx3(o + 10u);
        torque = torque + cx3(o + 13u);
        power = power + cand_x[o + 16u];
    }
    let w = bp.ncand * CX + t * LP;
    set_cx3(w, force);
    set_cx3(w + 3u, torque);
    cand_x[w + 6u] = power;
}

// The parts' loads, step 2 of 3: thread q sums part q's block sums in block order from zero
// (its load: force, torque, power) and integrates the work (`integrate_work`: work += power dt).
@compute @workgroup_size(WORKGROUP)
fn part_load_sums(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let q = thread_index(gid, nwg);
    if q >= bp.nparts || skip_loads() {
        return;
    }
    let z = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    var force = z;
    var torque = z;
    var power = 0.0lf;
    let blocks = load_blocks();
    for (var k = 0u; k < blocks; k = k + 1u) {
        let w = bp.ncand * CX + (k * bp.nparts + q) * LP;
        force = force + cx3(w);
        torque = torque + cx3(w + 3u);
        power = power + cand_x[w + 6u];
    }
    let l = q * LD;
    set_ld3(l, force);
    set_ld3(l + 3u, torque);
    loads[l + 6u] = power;
    let dt = frames[1];
    loads[l + 7u] = loads[l + 7u] + loads[l + 6u] * dt;
}

// The parts' loads, step 3 of 3 (one thread): the tools' total force of the step added to the
// running sum (tilth_dem::engine `LoadSum::add_step`: each body's parts summed from zero, the
// bodies summed from zero in order, the total added to the sum; the sum before it is kept, for a
// step the host then diagnoses).
@compute @workgroup_size(1)
fn load_totals() {
    if skip_loads() {
        return;
    }
    let z = vec3<f64>(0.0lf, 0.0lf, 0.0lf);
    var total = z;
    var body_force = z;
    for (var q = 0u; q < bp.nparts; q = q + 1u) {
        if q > 0u && part_body(q) != part_body(q - 1u) {
            total = total + body_force;
            body_force = z;
        }
        body_force = body_force + ld3(q * LD);
    }
    if bp.nparts > 0u {
        total = total + body_force;
    }
    let sb = max(bp.nparts, 1u) * LD;
    let sum = ld3(sb);
    set_ld3(sb + 3u, sum);
    set_ld3(sb, sum + total);
}

// The tools' candidate lists built on the device (issue 15): the lists of
// tilth_dem::bodies::BodyContacts::build_body (and of world/bodies.rs `BodyLists::build`, its
// host copy), candidate for candidate, in the same order, with the same near-triangle lists and
// the per-patch histories carried over by (particle, body, part).
//
// For each body b and particle slot i, in the host's order (body, slot, part): the particle's
// reach R_i + skin (m); a part q is passed over when the particle lies outside the part's world
// box grown by the reach (the box of the body-frame box's corners moved to the build's pose,
// computed on the host per build); else the particle is moved into the body frame,
// x_b = q⁻¹ (x − T) (glam's `Pose::inverse_transform_point`, each product guarded by `one`
// against a fused multiply-add), and passed over when outside the body-frame box grown by the
// reach; else its near triangles are those whose box touches the ball (x_b, reach)
// (`Aabb::touches_sphere`: the squared distance to the box ≤ reach²), in the order of the
// part's BVH items (`Mesh::triangles_near` visits the leaves depth first, left first: that
// order). The device's tree is a balanced tree over the items in that order (node boxes are the
// unions of their items' boxes, so a pruned node holds no touching item: the same triangles);
// the part is a candidate when it has one.
//
// Kernels (world/bodies.rs `GpuWorld::device_candidates` drives them):
//   tl_count (thread per (b, i)): candidates C[b n + i] and near triangles T[b n + i] →
//   tl_totals (thread per i): P[i] = Σ_b C[b n + i] → tl_scan_blocks, tl_scan_sums, tl_scan_add
//   (the multi-workgroup exclusive scans of scan.wgsl, the three sections C, T, P at once as
//   the workgroups' y: totals after the sections); the host reads the totals (candidates, near
//   triangles) and grows the lists' buffers →
//   tl_fill (thread per (b, i)): the rows (slot, global part, first near, end near), the near
//   triangles (global indices) and the histories (from the old list's candidate of the same
//   slot and part when it touched a patch, else zero) → tl_index (thread per i): each
//   particle's candidates, offsets then candidate indices in list order (body_idx).
// Integer counts and scans only: nothing depends on thread scheduling or the workgroup size.
//
// Layouts (world/bodies.rs `ToolTree`):
//   tree_u: bodies (nb × 2: first global part, parts) | parts at part_tab (nparts × 4: first
//           node, first triangle (global), body, 0) | nodes at node_tab (× 2: leaf: first item
//           (index into items), count > 0; internal: right child (global node), 0; the left
//           child follows its parent) | items at item_tab (part-local triangle indices)
//   tree_f: part boxes (nparts × 6: body-frame min, max) | node boxes at nodef (× 6) | item
//           boxes at itemf (× 6, items' order)
//   build_f: skin 0, one 1 | bodies at 4 (8 each: rotation x y z w, translation 4) | part world
//            boxes at 4 + 8 nb (6 each: min, max)
//   old_u:  the previous body_idx (n + 1 + old ncand) | its rows at old_rows (CU each)
//   work:   C at 0 (nb n + 1), T at nb n + 1 (nb n + 1), P at 2 (nb n + 1) (n + 1); the scans'
//           block totals at scan_sums (scan_blocks per section, C, T, P)

override WORKGROUP: u32 = 64u;

// The record layouts and flag bits shared with the host (ST, KN, WX, WALL_F, G_SHIFTS, CU, CHU,
// CHF, CX, FLAG_OVERLAP, FLAG_BODY_OVERFLOW) are put in front of this source by the host
// (`world.rs` `layout_wgsl`), from its own constants.

const HU_USED: u32 = 9u;
// SCAN_WG, SCAN_BLOCK (the host's lists.rs SCAN_BLOCK), `sh` and the scan's steps: scan.wgsl, which the host puts after this file.
const STACK: u32 = 64u;

struct TreeParams {
    n: u32,
    nb: u32,
    part_tab: u32,
    node_tab: u32,
    item_tab: u32,
    nodef: u32,
    itemf: u32,
    old_rows: u32,
    near_base: u32,
    scan_sums: u32,
    scan_blocks: u32,
    pad0: u32,
}

@group(0) @binding(0) var<storage, read> state: array<f64>;
@group(0) @binding(1) var<storage, read> konst: array<f64>;
@group(0) @binding(2) var<storage, read> tree_u: array<u32>;
@group(0) @binding(3) var<storage, read> tree_f: array<f64>;
@group(0) @binding(4) var<storage, read> build_f: array<f64>;
@group(0) @binding(5) var<storage, read> old_u: array<u32>;
@group(0) @binding(6) var<storage, read> old_hu: array<u32>;
@group(0) @binding(7) var<storage, read> old_h: array<f64>;
@group(0) @binding(8) var<storage, read_write> cand_u: array<u32>;
@group(0) @binding(9) var<storage, read_write> cand_hu: array<u32>;
@group(0) @binding(10) var<storage, read_write> cand_h: array<f64>;
@group(0) @binding(11) var<storage, read_write> body_idx: array<u32>;
@group(0) @binding(12) var<storage, read_write> work: array<u32>;
@group(0) @binding(13) var<uniform> tp: TreeParams;

fn thread_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.y * (nwg.x * WORKGROUP) + gid.x;
}

fn v3(a: f64, b: f64, c: f64) -> vec3<f64> {
    return vec3<f64>(a, b, c);
}

fn bf3(k: u32) -> vec3<f64> {
    return v3(build_f[k], build_f[k + 1u], build_f[k + 2u]);
}

fn tf3(k: u32) -> vec3<f64> {
    return v3(tree_f[k], tree_f[k + 1u], tree_f[k + 2u]);
}

// dot_exact, cross_exact, quat_rotate: pose.wgsl.

// Whether x lies outside the box [lo − r, hi + r] along an axis (`cmplt(..).any() ||
// cmpgt(..).any()`).
fn outside(x: vec3<f64>, lo: vec3<f64>, hi: vec3<f64>, r: f64) -> bool {
    let r3 = v3(r, r, r);
    return any(x < lo - r3) || any(x > hi + r3);
}

// `Aabb::touches_sphere`: d = max(min − p, 0, p − max), |d|² ≤ r² (m²).
fn touches(f: u32, p: vec3<f64>, r: f64, one: f64) -> bool {
    let z = v3(0.0lf, 0.0lf, 0.0lf);
    let d = max(max(tf3(f) - p, z), p - tf3(f + 3u));
    return dot_exact(d, d, one) <= r * r;
}

// The near triangles of global part `gp` for the body-frame ball (xb, reach), in item order:
// their count; with `fill`, their global indices are written to cand_u from `at`.
fn query(gp: u32, xb: vec3<f64>, reach: f64, one: f64, fill: bool, at: u32) -> u32 {
    let pt = tp.part_tab + gp * 4u;
    let tri0 = tree_u[pt + 1u];
    var stack: array<u32, 64>;
    stack[0] = tree_u[pt];
    var top = 1u;
    var hits = 0u;
    loop {
        if top == 0u {
            break;
        }
        top = top - 1u;
        let nd = stack[top];
        if !touches(tp.nodef + nd * 6u, xb, reach, one) {
            continue;
        }
        let a = tree_u[tp.node_tab + nd * 2u];
        let count = tree_u[tp.node_tab + nd * 2u + 1u];
        if count > 0u {
            for (var k = a; k < a + count; k = k + 1u) {
                if touches(tp.itemf + k * 6u, xb, reach, one) {
                    if fill {
                        cand_u[at + hits] = tri0 + tree_u[tp.item_tab + k];
                    }
                    hits = hits + 1u;
                }
            }
        } else if top + 2u <= STACK {
            stack[top] = a;
            stack[top + 1u] = nd + 1u;
            top = top + 2u;
        }
    }
    return hits;
}

struct Particle {
    x: vec3<f64>,
    reach: f64,
    rot_inv: vec4<f64>,
    translation: vec3<f64>,
}

fn particle(b: u32, i: u32) -> Particle {
    var p: Particle;
    p.x = v3(state[i * ST], state[i * ST + 1u], state[i * ST + 2u]);
    p.reach = konst[i * KN] + build_f[0];
    let fb = 4u + b * 8u;
    p.rot_inv = vec4<f64>(-build_f[fb], -build_f[fb + 1u], -build_f[fb + 2u], build_f[fb + 3u]);
    p.translation = bf3(fb + 4u);
    return p;
}

fn world_box_out(gp: u32, p: Particle) -> bool {
    let wb = 4u + tp.nb * 8u + gp * 6u;
    return outside(p.x, bf3(wb), bf3(wb + 3u), p.reach);
}

// Candidates C and near triangles T of particle i with body b (module notes).
@compute @workgroup_size(WORKGROUP)
fn tl_count(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = thread_index(gid, nwg);
    if k >= tp.nb * tp.n {
        return;
    }
    let b = k / tp.n;
    let i = k % tp.n;
    let p = particle(b, i);
    let one = build_f[1];
    var have_xb = false;
    var xb = v3(0.0lf, 0.0lf, 0.0lf);
    var c = 0u;
    var t = 0u;
    let gp0 = tree_u[b * 2u];
    for (var gp = gp0; gp < gp0 + tree_u[b * 2u + 1u]; gp = gp + 1u) {
        if world_box_out(gp, p) {
            continue;
        }
        if !have_xb {
            xb = quat_rotate(p.rot_inv, p.x - p.translation, one);
            have_xb = true;
        }
        if outside(xb, tf3(gp * 6u), tf3(gp * 6u + 3u), p.reach) {
            continue;
        }
        let h = query(gp, xb, p.reach, one, false, 0u);
        if h > 0u {
            c = c + 1u;
            t = t + h;
        }
    }
    work[k] = c;
    work[tp.nb * tp.n + 1u + k] = t;
}

// P[i] = Σ_b C[b n + i]: particle i's candidates over all bodies.
@compute @workgroup_size(WORKGROUP)
fn tl_totals(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    if i >= tp.n {
        return;
    }
    var s = 0u;
    for (var b = 0u; b < tp.nb; b = b + 1u) {
        s = s + work[b * tp.n + i];
    }
    work[2u * (tp.nb * tp.n + 1u) + i] = s;
}

fn wld(k: u32) -> u32 {
    return work[k];
}

fn wst(k: u32, v: u32) {
    work[k] = v;
}

// Section s of the scans (C 0, T 1, P 2): (first entry, entries, first block total).
fn section(s: u32) -> vec3<u32> {
    let m = tp.nb * tp.n;
    let sums = tp.scan_sums + s * tp.scan_blocks;
    if s == 0u {
        return vec3<u32>(0u, m, sums);
    }
    if s == 1u {
        return vec3<u32>(m + 1u, m, sums);
    }
    return vec3<u32>(2u * (m + 1u), tp.n, sums);
}

// The scans of the three sections C, T, P (scan.wgsl, steps 1 to 3; the section is the
// workgroup's y, its block the x): exclusive scans, each total after its section.
@compute @workgroup_size(256)
fn tl_scan_blocks(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let s = section(wid.y);
    scan_block(lid.x, wid.x, s.x, s.y, s.z);
}

@compute @workgroup_size(256)
fn tl_scan_sums(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let s = section(wid.y);
    scan_block_sums(lid.x, s.x, s.y, s.z);
}

@compute @workgroup_size(256)
fn tl_scan_add(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let s = section(wid.y);
    scan_block_add(lid.x, wid.x, s.x, s.y, s.z);
}

// The rows, near triangles and carried histories of particle i with body b at the scanned
// offsets (module notes).
@compute @workgroup_size(WORKGROUP)
fn tl_fill(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = thread_index(gid, nwg);
    if k >= tp.nb * tp.n {
        return;
    }
    var c = work[k];
    if work[k + 1u] == c {
        return;
    }
    var t = work[tp.nb * tp.n + 1u + k];
    let b = k / tp.n;
    let i = k % tp.n;
    let p = particle(b, i);
    let one = build_f[1];
    let xb = quat_rotate(p.rot_inv, p.x - p.translation, one);
    let gp0 = tree_u[b * 2u];
    for (var gp = gp0; gp < gp0 + tree_u[b * 2u + 1u]; gp = gp + 1u) {
        if world_box_out(gp, p) || outside(xb, tf3(gp * 6u), tf3(gp * 6u + 3u), p.reach) {
            continue;
        }
        let h = query(gp, xb, p.reach, one, true, tp.near_base + t);
        if h == 0u {
            continue;
        }
        cand_u[c * CU] = i;
        cand_u[c * CU + 1u] = gp;
        cand_u[c * CU + 2u] = t;
        cand_u[c * CU + 3u] = t + h;
        // the old candidate of (i, gp): its histories when it touched a patch
        var old = 0xffffffffu;
        for (var e = old_u[i]; e < old_u[i + 1u]; e = e + 1u) {
            let oc = old_u[tp.n + 1u + e];
            if old_u[tp.old_rows + oc * CU + 1u] == gp {
                old = oc;
                break;
            }
        }
        let carry = old != 0xffffffffu && old_hu[old * CHU] > 0u;
        for (var s = 0u; s < CHU; s = s + 1u) {
            var v = 0u;
            if carry && s < HU_USED {
                v = old_hu[old * CHU + s];
            }
            cand_hu[c * CHU + s] = v;
        }
        for (var s = 0u; s < CHF; s = s + 1u) {
            var v = 0.0lf;
            if carry {
                v = old_h[old * CHF + s];
            }
            cand_h[c * CHF + s] = v;
        }
        c = c + 1u;
        t = t + h;
    }
}

// body_idx: offsets (n + 1, the scanned P) | each particle's candidate indices in list order
// (body by body; within a body its candidates are consecutive).
@compute @workgroup_size(WORKGROUP)
fn tl_index(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    let pb = 2u * (tp.nb * tp.n + 1u);
    if i > tp.n {
        return;
    }
    let start = work[pb + i];
    body_idx[i] = start;
    if i == tp.n {
        return;
    }
    var at = tp.n + 1u + start;
    for (var b = 0u; b < tp.nb; b = b + 1u) {
        let k = b * tp.n + i;
        for (var c = work[k]; c < work[k + 1u]; c = c + 1u) {
            body_idx[at] = c;
            at = at + 1u;
        }
    }
}

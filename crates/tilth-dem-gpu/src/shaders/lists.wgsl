// The neighbour build of tilth_dem::World on the device (issue 15, milestone 2): the particle–
// particle Verlet list with its contact histories carried over, and the particle–wall candidate
// list with theirs, for a build that needs no spatial sort (the sort stays on the host, at its
// lower frequency). Each kernel mirrors the CPU's build (crates/tilth-dem/src/neighbours.rs,
// cells.rs, domain.rs) expression by expression, so that the lists are the CPU's, pair for
// pair, in the same order, with the same histories.
//
// A build (lists.rs drives it):
//   A: build_check (finite, inside the domain, within a period of it) → build_wrap (the
//      periodic wrap) → bounds_partial → bounds_final (the occupied box); the host reads the
//      flags and the box and lays the CPU's cell grid over it (World::device_grid).
//   B: bin_count (cell of each particle, counts by integer atomics) → scan (cell starts) →
//      bin_fill (members by atomic cursors) → cell_sort (each cell's members in increasing
//      slot, the CPU's stable counting sort, into `cells`) → row_count (per particle: its pairs j > i, the new
//      ones among them, its wall candidates; per j its pairs as j) → four scans; the host reads
//      the totals and grows the lists' buffers.
//   C: row_fill (per particle, its row in the CPU's order: the 27-cell stencil dz, dy, dx,
//      each −1, 0, +1, and within a cell increasing slot; each pair's history from the old row
//      of i, each wall candidate's from the old candidates of i) → jrole_fill → jrole_sort (each
//      particle's pairs as j in increasing pair index). The host reads the new pairs (not in the
//      old list) and computes their R*^{1/3} with f64::cbrt, as the CPU's RadiusCache does.
//   D: scatter_rstar puts those values in place; carried pairs keep theirs.
// Integer atomics only count and place; every order is then fixed by a sort, so the lists do
// not depend on thread scheduling or the workgroup size.
//
// Buffer layouts: state, konst, globals, index_u, pairs_u, pairs_h, wcon_u, wcon_x as in
// step.wgsl; the sections of `work` (u32), `old_u`, `old_f` and `build_f` are named by
// BuildParams (see lists.rs). build_f: grid origin 0, cells per metre 3, box (min 6, max 9),
// per-workgroup box partials at 16 (6 each), new pairs' R*^{1/3} at vals_base.

override WORKGROUP: u32 = 64u;

// The record layouts and flag bits shared with the host (ST, KN, WX, WALL_F, G_SHIFTS, CU, CHU,
// CHF, CX, FLAG_OVERLAP, FLAG_BODY_OVERFLOW) are put in front of this source by the host
// (`world.rs` `layout_wgsl`), from its own constants.

// SCAN_WG, SCAN_BLOCK, `sh` and the scan's steps: scan.wgsl, which the host puts after this file.
const FLAG_BAD: u32 = 4u;
const FLAG_FAR: u32 = 8u;
const NONE: u32 = 4294967295u;
const F64_MAX: f64 = 1.7976931348623157e308lf;

struct BuildParams {
    n: u32,
    nm: u32,
    nwalls: u32,
    walls_base: u32,
    ncell: u32,
    gnx: u32,
    gny: u32,
    gnz: u32,
    periodic: u32,
    list_gap_base: u32,
    wall_gap_base: u32,
    dom_base: u32,
    w_cell: u32,
    w_cursor: u32,
    w_items: u32,
    w_cellof: u32,
    w_row: u32,
    w_new: u32,
    w_wall: u32,
    w_jrole: u32,
    w_jcur: u32,
    w_sums: u32,
    o_row: u32,
    o_wall: u32,
    o_pairs_u: u32,
    o_wcon_u: u32,
    of_pairs_h: u32,
    of_wcon_x: u32,
    jrole_base: u32,
    wall_off_base: u32,
    incid_base: u32,
    npairs: u32,
    nnew: u32,
    scan_base: u32,
    scan_len: u32,
    vals_base: u32,
    nparts: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<storage, read> globals: array<f64>;
@group(0) @binding(1) var<storage, read_write> state: array<f64>;
@group(0) @binding(2) var<storage, read> konst: array<f64>;
@group(0) @binding(3) var<storage, read_write> index_u: array<u32>;
@group(0) @binding(4) var<storage, read_write> pairs_u: array<u32>;
@group(0) @binding(5) var<storage, read_write> pairs_h: array<f64>;
@group(0) @binding(6) var<storage, read_write> wcon_u: array<u32>;
@group(0) @binding(7) var<storage, read_write> wcon_x: array<f64>;
@group(0) @binding(8) var<storage, read_write> flags: array<atomic<u32>>;
@group(0) @binding(9) var<storage, read_write> work: array<atomic<u32>>;
@group(0) @binding(10) var<storage, read> old_u: array<u32>;
@group(0) @binding(11) var<storage, read> old_f: array<f64>;
@group(0) @binding(12) var<storage, read_write> build_f: array<f64>;
@group(0) @binding(13) var<storage, read_write> newl: array<u32>;
@group(0) @binding(14) var<uniform> bp: BuildParams;
// The binned cells as the searches read them, in plain (not atomic) memory: cell starts
// (ncell + 1), then the members of each cell in increasing slot.
@group(0) @binding(15) var<storage, read_write> cells: array<u32>;

var<workgroup> red: array<f64, 1536>;

fn thread_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.y * (nwg.x * WORKGROUP) + gid.x;
}

fn wld(k: u32) -> u32 {
    return atomicLoad(&work[k]);
}

fn wst(k: u32, v: u32) {
    atomicStore(&work[k], v);
}

fn pos(i: u32) -> vec3<f64> {
    let s = i * ST;
    return vec3<f64>(state[s], state[s + 1u], state[s + 2u]);
}

fn gl3(base: u32) -> vec3<f64> {
    return vec3<f64>(globals[base], globals[base + 1u], globals[base + 2u]);
}

fn dot3(a: vec3<f64>, b: vec3<f64>) -> f64 {
    // glam's order: (x·x' + y·y') + z·z'
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

fn is_periodic(a: u32) -> bool {
    return ((bp.periodic >> a) & 1u) != 0u;
}

fn finite(x: f64) -> bool {
    return abs(x) <= F64_MAX;
}

// Every particle finite and inside the domain along its bounded axes (`Domain::contains`), else
// FLAG_BAD (the host's build then gives the CPU's diagnosis); along a periodic axis within one
// period of the box, else FLAG_FAR (the host wraps it, `rem_euclid` of any size).
@compute @workgroup_size(WORKGROUP)
fn build_check(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    if i >= bp.n {
        return;
    }
    for (var a = 0u; a < 3u; a = a + 1u) {
        let x = state[i * ST + a];
        let lo = globals[bp.dom_base + a];
        if !finite(x) {
            atomicOr(&flags[0], FLAG_BAD);
        } else if is_periodic(a) {
            let u = x - lo;
            let len = globals[bp.dom_base + 6u + a];
            if !(u > -len && u < 2.0lf * len) {
                atomicOr(&flags[0], FLAG_FAR);
            }
        } else if !(x >= lo && x <= globals[bp.dom_base + 3u + a]) {
            atomicOr(&flags[0], FLAG_BAD);
        }
    }
}

// `Domain::wrap` along the periodic axes: u = (x − lo).rem_euclid(L) (for −L < x − lo < 2L,
// where `build_check` left it, the remainder is x − lo, x − lo − L exactly, or x − lo + L
// rounded, as `rem_euclid` computes it), 0 if it rounded up to L, then x = lo + u.
@compute @workgroup_size(WORKGROUP)
fn build_wrap(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    if i >= bp.n || (atomicLoad(&flags[0]) & (FLAG_BAD | FLAG_FAR)) != 0u {
        return;
    }
    for (var a = 0u; a < 3u; a = a + 1u) {
        if is_periodic(a) {
            let lo = globals[bp.dom_base + a];
            let len = globals[bp.dom_base + 6u + a];
            let u = state[i * ST + a] - lo;
            var r = u;
            if u >= len {
                r = u - len;
            } else if u < 0.0lf {
                r = u + len;
            }
            if r >= len {
                r = 0.0lf;
            }
            state[i * ST + a] = lo + r;
        }
    }
}

fn red_combine(l: u32, o: u32) {
    for (var a = 0u; a < 3u; a = a + 1u) {
        red[l * 6u + a] = min(red[l * 6u + a], red[o * 6u + a]);
        red[l * 6u + 3u + a] = max(red[l * 6u + 3u + a], red[o * 6u + 3u + a]);
    }
}

fn red_tree(l: u32) {
    workgroupBarrier();
    for (var s = SCAN_WG / 2u; s > 0u; s = s / 2u) {
        if l < s {
            red_combine(l, l + s);
        }
        workgroupBarrier();
    }
}

// The lowest and highest coordinate of the positions of each block of SCAN_BLOCK particles
// (min and max are exact: the box does not depend on the order of the reduction).
@compute @workgroup_size(256)
fn bounds_partial(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let l = lid.x;
    var mn = vec3<f64>(F64_MAX, F64_MAX, F64_MAX);
    var mx = -mn;
    for (var e = 0u; e < SCAN_BLOCK / SCAN_WG; e = e + 1u) {
        let i = wid.x * SCAN_BLOCK + e * SCAN_WG + l;
        if i < bp.n {
            let x = pos(i);
            mn = min(mn, x);
            mx = max(mx, x);
        }
    }
    red[l * 6u] = mn.x;
    red[l * 6u + 1u] = mn.y;
    red[l * 6u + 2u] = mn.z;
    red[l * 6u + 3u] = mx.x;
    red[l * 6u + 4u] = mx.y;
    red[l * 6u + 5u] = mx.z;
    red_tree(l);
    if l == 0u {
        for (var a = 0u; a < 6u; a = a + 1u) {
            build_f[16u + wid.x * 6u + a] = red[a];
        }
    }
}

// The box of all particles from the blocks' (one workgroup): build_f[6..12).
@compute @workgroup_size(256)
fn bounds_final(@builtin(local_invocation_id) lid: vec3<u32>) {
    let l = lid.x;
    for (var a = 0u; a < 3u; a = a + 1u) {
        red[l * 6u + a] = F64_MAX;
        red[l * 6u + 3u + a] = -F64_MAX;
    }
    for (var b = l; b < bp.nparts; b = b + SCAN_WG) {
        for (var a = 0u; a < 3u; a = a + 1u) {
            red[l * 6u + a] = min(red[l * 6u + a], build_f[16u + b * 6u + a]);
            red[l * 6u + 3u + a] = max(red[l * 6u + 3u + a], build_f[16u + b * 6u + 3u + a]);
        }
    }
    red_tree(l);
    if l == 0u {
        for (var a = 0u; a < 6u; a = a + 1u) {
            build_f[6u + a] = red[a];
        }
    }
}

// The cell of each particle (`CellGrid::coords`, `index`: u = (x − origin) · cells per metre,
// truncated, clamped into the grid) and the count of each cell.
@compute @workgroup_size(WORKGROUP)
fn bin_count(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    if i >= bp.n {
        return;
    }
    let x = pos(i);
    let g = vec3<u32>(bp.gnx, bp.gny, bp.gnz);
    var c = vec3<u32>(0u, 0u, 0u);
    for (var a = 0u; a < 3u; a = a + 1u) {
        let u = (x[a] - build_f[a]) * build_f[3u + a];
        if u >= f64(g[a]) {
            c[a] = g[a] - 1u;
        } else if u >= 0.0lf {
            c[a] = u32(u);
        }
    }
    let cell = (c.z * g.y + c.y) * g.x + c.x;
    wst(bp.w_cellof + i, cell);
    atomicAdd(&work[bp.w_cell + cell], 1u);
}

// Scan, step 1 of 3 (scan.wgsl): the exclusive scan of work[scan_base ..][..scan_len] within
// each block of SCAN_BLOCK entries, each block's total to work[w_sums + block].
@compute @workgroup_size(256)
fn scan_blocks(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    scan_block(lid.x, wid.x, bp.scan_base, bp.scan_len, bp.w_sums);
}

// Scan, step 2 of 3 (one workgroup): the exclusive scan of the blocks' totals in place; the
// grand total to work[scan_base + scan_len].
@compute @workgroup_size(256)
fn scan_sums(@builtin(local_invocation_id) lid: vec3<u32>) {
    scan_block_sums(lid.x, bp.scan_base, bp.scan_len, bp.w_sums);
}

// Scan, step 3 of 3: each block's entries plus the total of the blocks before it.
@compute @workgroup_size(256)
fn scan_add(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    scan_block_add(lid.x, wid.x, bp.scan_base, bp.scan_len, bp.w_sums);
}

// Each particle into its cell's members (a place by an atomic cursor; `cell_sort` then orders them).
@compute @workgroup_size(WORKGROUP)
fn bin_fill(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    if i >= bp.n {
        return;
    }
    let c = wld(bp.w_cellof + i);
    let at = wld(bp.w_cell + c) + atomicAdd(&work[bp.w_cursor + c], 1u);
    wst(bp.w_items + at, i);
}

// A cell's start and members into `cells`, the members in increasing slot (insertion sort: a
// cell holds a few particles), as the CPU's stable counting sort lists them.
@compute @workgroup_size(WORKGROUP)
fn cell_sort(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = thread_index(gid, nwg);
    if c >= bp.ncell {
        return;
    }
    let start = wld(bp.w_cell + c);
    let end = wld(bp.w_cell + c + 1u);
    cells[c] = start;
    if c + 1u == bp.ncell {
        cells[bp.ncell] = end;
    }
    let s = bp.ncell + 1u + start;
    let e = bp.ncell + 1u + end;
    for (var k = s; k < e; k = k + 1u) {
        let v = wld(bp.w_items + k - s + start);
        var m = k;
        while m > s && cells[m - 1u] > v {
            cells[m] = cells[m - 1u];
            m = m - 1u;
        }
        cells[m] = v;
    }
}

// The neighbour of cell coordinate c at offset d along an axis of n cells and the periodic
// image shift of what is found there (neighbours.rs `neighbour_cell`); x < 0: none.
fn neighbour_cell(c: u32, d: i32, n: u32, periodic: bool) -> vec2<i32> {
    let k = i32(c) + d;
    if k >= 0 && k < i32(n) {
        return vec2<i32>(k, 0);
    }
    if !periodic || n < 3u {
        return vec2<i32>(-1, 0);
    }
    if k < 0 {
        return vec2<i32>(i32(n) - 1, -1);
    }
    return vec2<i32>(0, 1);
}

// The pair (i, j) in the old list (the row of i: the slots did not change), or NONE.
fn old_pair(i: u32, j: u32) -> u32 {
    for (var k = old_u[bp.o_row + i]; k < old_u[bp.o_row + i + 1u]; k = k + 1u) {
        if old_u[bp.o_pairs_u + 4u * k + 1u] == j {
            return k;
        }
    }
    return NONE;
}

// The candidate (i, wall w) in the old list (the candidates of i), or NONE.
fn old_wall(i: u32, w: u32) -> u32 {
    for (var c = old_u[bp.o_wall + i]; c < old_u[bp.o_wall + i + 1u]; c = c + 1u) {
        if old_u[bp.o_wcon_u + 4u * c + 1u] == w {
            return c;
        }
    }
    return NONE;
}

// Row i of the list and the wall candidates of i (neighbours.rs `Search::rows`,
// `WallSearch::rows`): fill = false counts them (and each pair for its j), fill = true writes
// them at the scanned offsets with their carried histories.
fn search(i: u32, fill: bool) {
    let xi = pos(i);
    let ri = konst[i * KN];
    let mi = u32(konst[i * KN + 6u]);
    let nm = bp.nm;
    let c = wld(bp.w_cellof + i);
    let cx = c % bp.gnx;
    let cy = (c / bp.gnx) % bp.gny;
    let cz = c / (bp.gnx * bp.gny);
    var k = 0u;
    var kn = 0u;
    if fill {
        k = wld(bp.w_row + i);
        kn = wld(bp.w_new + i);
    }
    var count = 0u;
    var fresh = 0u;
    for (var dz = -1; dz <= 1; dz = dz + 1) {
        let z = neighbour_cell(cz, dz, bp.gnz, is_periodic(2u));
        if z.x < 0 {
            continue;
        }
        for (var dy = -1; dy <= 1; dy = dy + 1) {
            let y = neighbour_cell(cy, dy, bp.gny, is_periodic(1u));
            if y.x < 0 {
                continue;
            }
            for (var dx = -1; dx <= 1; dx = dx + 1) {
                let x = neighbour_cell(cx, dx, bp.gnx, is_periodic(0u));
                if x.x < 0 {
                    continue;
                }
                let cell = (u32(z.x) * bp.gny + u32(y.x)) * bp.gnx + u32(x.x);
                let code = u32((x.y + 1) * 9 + (y.y + 1) * 3 + (z.y + 1));
                let shift = gl3(G_SHIFTS + 3u * code);
                let items = bp.ncell + 1u;
                let s1 = items + cells[cell + 1u];
                for (var s = items + cells[cell]; s < s1; s = s + 1u) {
                    let j = cells[s];
                    if j <= i {
                        continue;
                    }
                    let mj = u32(konst[j * KN + 6u]);
                    let reach = ri + konst[j * KN] + globals[bp.list_gap_base + mi * nm + mj];
                    let d = (pos(j) + shift) - xi;
                    if !(dot3(d, d) < reach * reach) {
                        continue;
                    }
                    let o = old_pair(i, j);
                    if !fill {
                        count = count + 1u;
                        if o == NONE {
                            fresh = fresh + 1u;
                        }
                        atomicAdd(&work[bp.w_jrole + j], 1u);
                        continue;
                    }
                    pairs_u[4u * k] = i;
                    pairs_u[4u * k + 1u] = j;
                    pairs_u[4u * k + 2u] = code | ((mi * nm + mj) << 8u);
                    if o == NONE {
                        pairs_u[4u * k + 3u] = 0u;
                        for (var q = 0u; q < 4u; q = q + 1u) {
                            pairs_h[4u * k + q] = 0.0lf;
                        }
                        newl[3u * kn] = k;
                        newl[3u * kn + 1u] = i;
                        newl[3u * kn + 2u] = j;
                        kn = kn + 1u;
                    } else {
                        pairs_u[4u * k + 3u] = old_u[bp.o_pairs_u + 4u * o + 3u];
                        for (var q = 0u; q < 4u; q = q + 1u) {
                            pairs_h[4u * k + q] = old_f[bp.of_pairs_h + 4u * o + q];
                        }
                    }
                    k = k + 1u;
                }
            }
        }
    }
    // the wall candidates: gap from the centre minus R below the pair's wall gap
    var wc = 0u;
    if fill {
        wc = wld(bp.w_wall + i);
    }
    var walls = 0u;
    for (var w = 0u; w < bp.nwalls; w = w + 1u) {
        let wb = bp.walls_base + w * WALL_F;
        let rel = xi - gl3(wb);
        if globals[wb + 14u] != 0.0lf {
            if abs(dot3(rel, gl3(wb + 6u))) > globals[wb + 12u] || abs(dot3(rel, gl3(wb + 9u))) > globals[wb + 13u] {
                continue;
            }
        }
        let gap = dot3(rel, gl3(wb + 3u));
        if !(gap - ri < globals[bp.wall_gap_base + mi * nm + u32(globals[wb + 15u])]) {
            continue;
        }
        if !fill {
            walls = walls + 1u;
            continue;
        }
        let o = old_wall(i, w);
        wcon_u[4u * wc] = i;
        wcon_u[4u * wc + 1u] = w;
        wcon_u[4u * wc + 3u] = 0u;
        if o == NONE {
            wcon_u[4u * wc + 2u] = 0u;
            for (var q = 0u; q < 3u; q = q + 1u) {
                wcon_x[WX * wc + 13u + q] = 0.0lf;
            }
        } else {
            wcon_u[4u * wc + 2u] = old_u[bp.o_wcon_u + 4u * o + 2u];
            for (var q = 0u; q < 3u; q = q + 1u) {
                wcon_x[WX * wc + 13u + q] = old_f[bp.of_wcon_x + WX * o + 13u + q];
            }
        }
        wc = wc + 1u;
    }
    if !fill {
        wst(bp.w_row + i, count);
        wst(bp.w_new + i, fresh);
        wst(bp.w_wall + i, walls);
    }
}

// Per particle: the sizes of its row, of the new pairs in it and of its wall candidates, and
// its pairs counted for their j.
@compute @workgroup_size(WORKGROUP)
fn row_count(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    if i >= bp.n {
        return;
    }
    search(i, false);
}

// Per particle: its row and wall candidates written (histories carried over), the offsets
// the step reads (rows, pairs as j, walls) and its position at the build.
@compute @workgroup_size(WORKGROUP)
fn row_fill(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = thread_index(gid, nwg);
    if i >= bp.n {
        return;
    }
    search(i, true);
    index_u[i] = wld(bp.w_row + i);
    index_u[bp.jrole_base + i] = wld(bp.w_jrole + i);
    index_u[bp.wall_off_base + i] = wld(bp.w_wall + i);
    if i + 1u == bp.n {
        index_u[bp.n] = wld(bp.w_row + bp.n);
        index_u[bp.jrole_base + bp.n] = wld(bp.w_jrole + bp.n);
        index_u[bp.wall_off_base + bp.n] = wld(bp.w_wall + bp.n);
    }
    let s = i * ST;
    state[s + 18u] = state[s];
    state[s + 19u] = state[s + 1u];
    state[s + 20u] = state[s + 2u];
}

// Each pair into the list of its j's pairs (a place by an atomic cursor; `jrole_sort` orders them).
@compute @workgroup_size(WORKGROUP)
fn jrole_fill(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = thread_index(gid, nwg);
    if k >= bp.npairs {
        return;
    }
    let j = pairs_u[4u * k + 1u];
    let at = index_u[bp.jrole_base + j] + atomicAdd(&work[bp.w_jcur + j], 1u);
    index_u[bp.incid_base + at] = k;
}

// A particle's pairs as j in increasing pair index (insertion sort), the order of the host's
// upload and so of the step's sum (`gather_kick`).
@compute @workgroup_size(WORKGROUP)
fn jrole_sort(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let j = thread_index(gid, nwg);
    if j >= bp.n {
        return;
    }
    let s = bp.incid_base + index_u[bp.jrole_base + j];
    let e = bp.incid_base + index_u[bp.jrole_base + j + 1u];
    for (var k = s + 1u; k < e; k = k + 1u) {
        let v = index_u[k];
        var m = k;
        while m > s && index_u[m - 1u] > v {
            index_u[m] = index_u[m - 1u];
            m = m - 1u;
        }
        index_u[m] = v;
    }
}

// The new pairs' R*^{1/3}, computed on the host, into place.
@compute @workgroup_size(WORKGROUP)
fn scatter_rstar(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let t = thread_index(gid, nwg);
    if t >= bp.nnew {
        return;
    }
    pairs_h[4u * newl[3u * t] + 3u] = build_f[bp.vals_base + t];
}

// The multi-workgroup exclusive scan of u32 counts shared by the neighbour build (lists.wgsl)
// and the tool candidate build (tool_lists.wgsl); the host concatenates this file with each.
// The including source defines `wld(k) -> u32` and `wst(k, v)`, its loads and stores of the
// scanned array (plain or atomic), and the entry points, which pass each section's place:
// `base` (first entry), `len` (entries; the total goes to base + len) and `sums` (a scratch of
// one u32 per block of SCAN_BLOCK entries).
//
// Step 1 (a workgroup per block): the exclusive scan within the block, its total to sums;
// step 2 (one workgroup): the exclusive scan of the blocks' totals in place, the grand total
// after the section; step 3 (a workgroup per block): each block's entries plus the total of the
// blocks before it. Integer sums: the result does not depend on the grouping.

const SCAN_WG: u32 = 256u;
const SCAN_BLOCK: u32 = 1024u;

var<workgroup> sh: array<u32, 256>;

// Exclusive scan within a workgroup of 256 (Hillis–Steele in shared memory).
fn wg_scan(l: u32, v: u32) -> u32 {
    sh[l] = v;
    workgroupBarrier();
    for (var off = 1u; off < SCAN_WG; off = off * 2u) {
        var t = 0u;
        if l >= off {
            t = sh[l - off];
        }
        workgroupBarrier();
        sh[l] = sh[l] + t;
        workgroupBarrier();
    }
    return sh[l] - v;
}

// Step 1 for thread l of the workgroup of block `block`.
fn scan_block(l: u32, block: u32, base: u32, len: u32, sums: u32) {
    let first = block * SCAN_BLOCK + l * 4u;
    var v = array<u32, 4>(0u, 0u, 0u, 0u);
    var s = 0u;
    for (var e = 0u; e < 4u; e = e + 1u) {
        if first + e < len {
            v[e] = wld(base + first + e);
        }
        s = s + v[e];
    }
    let ex = wg_scan(l, s);
    var run = ex;
    for (var e = 0u; e < 4u; e = e + 1u) {
        if first + e < len {
            wst(base + first + e, run);
        }
        run = run + v[e];
    }
    if l == SCAN_WG - 1u {
        wst(sums + block, ex + s);
    }
}

// Step 2 for thread l of the one workgroup.
fn scan_block_sums(l: u32, base: u32, len: u32, sums: u32) {
    let nb = (len + SCAN_BLOCK - 1u) / SCAN_BLOCK;
    let per = (nb + SCAN_WG - 1u) / SCAN_WG;
    let b0 = min(l * per, nb);
    let b1 = min(b0 + per, nb);
    var s = 0u;
    for (var b = b0; b < b1; b = b + 1u) {
        s = s + wld(sums + b);
    }
    let ex = wg_scan(l, s);
    var run = ex;
    for (var b = b0; b < b1; b = b + 1u) {
        let t = wld(sums + b);
        wst(sums + b, run);
        run = run + t;
    }
    if l == SCAN_WG - 1u {
        wst(base + len, ex + s);
    }
}

// Step 3 for thread l of the workgroup of block `block`.
fn scan_block_add(l: u32, block: u32, base: u32, len: u32, sums: u32) {
    let add = wld(sums + block);
    if add == 0u {
        return;
    }
    let first = block * SCAN_BLOCK + l * 4u;
    for (var e = 0u; e < 4u; e = e + 1u) {
        if first + e < len {
            wst(base + first + e, wld(base + first + e) + add);
        }
    }
}

//! Verlet neighbour list in CSR form with per-contact history (SPEC §3 "neighbour search").
//!
//! For each particle slot i the list holds the slots j > i whose surfaces are closer than the
//! pair's interaction range plus the skin: `js[offsets[i]..offsets[i+1]]`, with the periodic
//! image of j in `image` and the contact's [`ContactHistory`] alongside in `history`. Within a
//! row, j appear in the order of the 27-cell stencil (dz, then dy, then dx, each −1, 0, +1),
//! and within a cell in increasing slot.
//!
//! At a rebuild the previous list is kept and each new pair looks its history up in it through
//! `prev_index` (new slot → slot in the previous list), by a short linear scan of the previous
//! row: no hashing and, once the buffers reached their high-water mark, no allocation. The
//! stored shear displacement ξ is the displacement of i relative to j, so it changes sign when
//! sorting swaps which of the two particles comes first.
//!
//! The search reads the particles packed in cell order (centre, radius, slot, material), so the
//! members of the cells of a stencil row are one contiguous run; the stencil of a cell is
//! computed once for the consecutive particles in it (after a spatial sort, most of them).
//!
//! With `parallel`, the rows are split into chunks of consecutive slots; each chunk fills its
//! own persistent buffers (row starts, js, image), then the chunks are copied into place in
//! slot order and each pair's history is looked up there, so the list is bit-for-bit the
//! serial one for any thread count. The particle–wall list is built the same way.
//!
//! The build also chooses the row blocks of the force pass's two-colour reduction
//! (`block_rows`, see `forces`): blocks of S consecutive rows such that almost every row's
//! partners j lie within S slots of it, which the spatial sort (cells in x-fastest order)
//! makes a little more than one layer of cells.

use crate::cells::CellGrid;
use crate::domain::Domain;
use crate::particles::Particles;
use glam::DVec3;
use rayon::prelude::*;
use std::ops::Range;
use tilth_contact::ContactHistory;

/// Slot meaning "this particle was not in the previous list".
pub(crate) const NO_SLOT: u32 = u32::MAX;

/// Image code of "no periodic shift": (0+1)·9 + (0+1)·3 + (0+1).
pub const IMAGE_NONE: u8 = 13;

/// Fewest rows per chunk of a parallel build; below 2 chunks' worth the build runs serially.
const MIN_CHUNK_ROWS: usize = 256;

/// Fewest rows of a reduction block of the force pass.
pub(crate) const MIN_BLOCK_ROWS: usize = 256;

/// Chunks per worker thread (more than one, for load balance when rows differ in cost).
const CHUNKS_PER_THREAD: usize = 4;

/// The 27 periodic image shifts (m): code = (sx+1)·9 + (sy+1)·3 + (sz+1), shift = (sx Lx, sy Ly, sz Lz).
pub fn image_shifts(domain: &Domain) -> [DVec3; 27] {
    let len = domain.lengths();
    let mut s = [DVec3::ZERO; 27];
    for sx in -1i32..=1 {
        for sy in -1i32..=1 {
            for sz in -1i32..=1 {
                let code = ((sx + 1) * 9 + (sy + 1) * 3 + (sz + 1)) as usize;
                s[code] = DVec3::new(sx as f64 * len.x, sy as f64 * len.y, sz as f64 * len.z);
            }
        }
    }
    s
}

/// Number of chunks for a parallel pass over `n` rows (1 = run serially).
fn chunk_count(n: usize, parallel: bool) -> usize {
    if !parallel {
        return 1;
    }
    (n / MIN_CHUNK_ROWS).clamp(1, CHUNKS_PER_THREAD * rayon::current_num_threads())
}

/// Buffers of a build reused from rebuild to rebuild (per-chunk output, the packed spheres).
/// Scratch only: a clone starts empty and checkpoints do not hold them.
#[derive(Default)]
pub(crate) struct Scratch<T>(Vec<T>);

impl<T> Clone for Scratch<T> {
    fn clone(&self) -> Self {
        Scratch(Vec::new())
    }
}

impl<T> std::fmt::Debug for Scratch<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Scratch({})", self.0.len())
    }
}

impl<T: Default + Send> Scratch<T> {
    /// The first `k` entries, created on first use.
    fn take(&mut self, k: usize) -> &mut [T] {
        if self.0.len() < k {
            self.0.resize_with(k, T::default);
        }
        &mut self.0[..k]
    }
}

/// A particle as the search reads it, packed in cell order (`CellGrid::items`) so that the
/// members of a run of cells lie next to each other in memory.
#[derive(Clone, Copy, Default)]
struct Sphere {
    /// Centre (m).
    x: DVec3,
    /// Radius (m).
    r: f64,
    /// Slot.
    j: u32,
    /// Material index.
    m: u32,
}

/// Rows `rows` of the list found by one chunk; `offsets` are relative to its first pair. The
/// histories are looked up later, straight into the whole list (they are most of its bytes).
#[derive(Default)]
struct RowChunk {
    rows: Range<usize>,
    offsets: Vec<u32>,
    js: Vec<u32>,
    image: Vec<u8>,
    /// Index of the chunk's first pair in the whole list.
    base: usize,
}

/// The particle–particle Verlet list (CSR) with contact histories.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct NeighbourList {
    pub(crate) offsets: Vec<u32>,
    pub(crate) js: Vec<u32>,
    pub(crate) image: Vec<u8>,
    pub(crate) history: Vec<ContactHistory>,
    /// Rows per block of the force pass's deterministic reduction (0 = not chosen yet; see
    /// [`NeighbourList::choose_blocks`]).
    #[serde(default)]
    pub(crate) block_rows: u32,
    old_offsets: Vec<u32>,
    old_js: Vec<u32>,
    old_history: Vec<ContactHistory>,
    #[serde(skip)]
    chunks: Scratch<RowChunk>,
    #[serde(skip)]
    spheres: Scratch<Sphere>,
}

/// The previous list, read while building the new one.
struct OldList<'a> {
    offsets: &'a [u32],
    js: &'a [u32],
    history: &'a [ContactHistory],
}

impl OldList<'_> {
    /// History of the pair (i, j) in the previous list, or the default for a new contact.
    #[inline]
    fn carried_history(&self, prev_index: &[u32], i: usize, j: usize) -> ContactHistory {
        let (oi, oj) = (prev_index[i], prev_index[j]);
        if oi == NO_SLOT || oj == NO_SLOT || self.offsets.is_empty() {
            return ContactHistory::default();
        }
        let (a, b, flip) = if oi < oj {
            (oi, oj, false)
        } else {
            (oj, oi, true)
        };
        let row = self.offsets[a as usize] as usize..self.offsets[a as usize + 1] as usize;
        for k in row {
            if self.js[k] == b {
                let mut h = self.history[k];
                if flip {
                    h.shear = [-h.shear[0], -h.shear[1], -h.shear[2]];
                }
                return h;
            }
        }
        ContactHistory::default()
    }
}

/// A run of consecutive entries of `CellGrid::items` (cells adjacent along x) seen with one
/// periodic image code.
#[derive(Clone, Copy, Default)]
struct Run {
    start: u32,
    end: u32,
    code: u8,
}

/// The 27-cell stencil of one cell as at most 18 runs, in stencil order.
struct Stencil {
    cell: u32,
    runs: [Run; 18],
    len: usize,
}

impl Stencil {
    fn new() -> Self {
        Stencil {
            cell: u32::MAX,
            runs: [Run::default(); 18],
            len: 0,
        }
    }

    /// Sets the stencil of cell `c`. Cells adjacent along x are adjacent in `items` (cells are
    /// numbered x fastest), so the three x-neighbours of a row are one run unless the row
    /// wraps around a periodic x axis, where the wrapped cell is a run of its own.
    fn set(&mut self, c: u32, cells: &CellGrid, periodic: [bool; 3]) {
        self.cell = c;
        self.len = 0;
        let n = cells.n;
        let c = c as usize;
        let cx = c % n[0];
        let cy = (c / n[0]) % n[1];
        let cz = c / (n[0] * n[1]);
        let wrap_x = periodic[0] && n[0] >= 3;
        for dz in -1i32..=1 {
            let Some((z, sz)) = neighbour_cell(cz, dz, n[2], periodic[2]) else {
                continue;
            };
            for dy in -1i32..=1 {
                let Some((y, sy)) = neighbour_cell(cy, dy, n[1], periodic[1]) else {
                    continue;
                };
                let row = (z * n[1] + y) * n[0];
                let code = |sx: i32| ((sx + 1) * 9 + (sy + 1) * 3 + (sz + 1)) as u8;
                if wrap_x && cx == 0 {
                    self.push(cells, row + n[0] - 1..row + n[0], code(-1));
                    self.push(cells, row..row + 2, code(0));
                } else if wrap_x && cx == n[0] - 1 {
                    self.push(cells, row + n[0] - 2..row + n[0], code(0));
                    self.push(cells, row..row + 1, code(1));
                } else {
                    let lo = cx.saturating_sub(1);
                    let hi = (cx + 1).min(n[0] - 1);
                    self.push(cells, row + lo..row + hi + 1, code(0));
                }
            }
        }
    }

    /// Appends the members of the cells `cs` (non-empty only).
    #[inline]
    fn push(&mut self, cells: &CellGrid, cs: Range<usize>, code: u8) {
        let (start, end) = (cells.start[cs.start], cells.start[cs.end]);
        if start < end {
            self.runs[self.len] = Run { start, end, code };
            self.len += 1;
        }
    }
}

/// Everything a chunk of rows reads.
struct Search<'a> {
    p: &'a Particles,
    /// The particles in cell order.
    spheres: &'a [Sphere],
    prev_index: &'a [u32],
    cells: &'a CellGrid,
    periodic: [bool; 3],
    shifts: [DVec3; 27],
    extra: &'a [f64],
    nm: usize,
    old: OldList<'a>,
}

impl Search<'_> {
    /// Appends rows `rows` to the CSR arrays: `offsets` gets each row's start (`js.len()` at
    /// it); with `history`, also each pair's carried history.
    fn rows(
        &self,
        rows: Range<usize>,
        offsets: &mut Vec<u32>,
        js: &mut Vec<u32>,
        image: &mut Vec<u8>,
        mut history: Option<&mut Vec<ContactHistory>>,
    ) {
        let (pos, radius, material) = (&self.p.pos[..], &self.p.radius[..], &self.p.material[..]);
        let mut st = Stencil::new();
        for i in rows {
            offsets.push(js.len() as u32);
            let c = self.cells.cell_of[i];
            if c != st.cell {
                st.set(c, self.cells, self.periodic);
            }
            let xi = pos[i];
            let ri = radius[i];
            let extra = &self.extra[material[i] as usize * self.nm..][..self.nm];
            for run in &st.runs[..st.len] {
                let shift = self.shifts[run.code as usize];
                for s in &self.spheres[run.start as usize..run.end as usize] {
                    let j = s.j as usize;
                    if j <= i {
                        continue;
                    }
                    let reach = ri + s.r + extra[s.m as usize];
                    let d = s.x + shift - xi;
                    if d.length_squared() < reach * reach {
                        js.push(j as u32);
                        image.push(run.code);
                        if let Some(h) = history.as_deref_mut() {
                            h.push(self.old.carried_history(self.prev_index, i, j));
                        }
                    }
                }
            }
        }
    }
}

impl NeighbourList {
    /// Number of listed pairs (candidates, not all in contact).
    pub fn pair_count(&self) -> usize {
        self.js.len()
    }

    /// Listed pairs as (slot i, slot j, image code), i < j.
    pub fn pairs(&self) -> impl Iterator<Item = (usize, usize, u8)> + '_ {
        (0..self.offsets.len().saturating_sub(1)).flat_map(move |i| {
            (self.offsets[i] as usize..self.offsets[i + 1] as usize)
                .map(move |k| (i, self.js[k] as usize, self.image[k]))
        })
    }

    /// Serial [`NeighbourList::build_with`].
    #[cfg(test)]
    pub(crate) fn build(
        &mut self,
        p: &Particles,
        prev_index: &[u32],
        cells: &CellGrid,
        domain: &Domain,
        extra: &[f64],
        nm: usize,
    ) {
        self.build_with(p, prev_index, cells, domain, extra, nm, false);
    }

    /// Rebuilds the list from binned particles (`cells` binned from `p.pos`). `extra[ma·nm + mb]`
    /// is the pair's interaction range beyond touching plus the skin (m): a pair is listed when
    /// its surface gap is below it. With `parallel`, rows are built in chunks on the current
    /// rayon pool; the result is the same bit for bit.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn build_with(
        &mut self,
        p: &Particles,
        prev_index: &[u32],
        cells: &CellGrid,
        domain: &Domain,
        extra: &[f64],
        nm: usize,
        parallel: bool,
    ) {
        std::mem::swap(&mut self.offsets, &mut self.old_offsets);
        std::mem::swap(&mut self.js, &mut self.old_js);
        std::mem::swap(&mut self.history, &mut self.old_history);
        let n = p.len();
        let spheres = self.spheres.take(n);
        let pack = |(s, &j): (&mut Sphere, &u32)| {
            let k = j as usize;
            *s = Sphere {
                x: p.pos[k],
                r: p.radius[k],
                j,
                m: p.material[k] as u32,
            };
        };
        if parallel && n >= 4096 {
            spheres
                .par_iter_mut()
                .zip(cells.items.par_iter())
                .with_min_len(2048)
                .for_each(pack);
        } else {
            spheres.iter_mut().zip(&cells.items).for_each(pack);
        }
        let search = Search {
            p,
            spheres: &self.spheres.0[..n],
            prev_index,
            cells,
            periodic: domain.periodic,
            shifts: image_shifts(domain),
            extra,
            nm,
            old: OldList {
                offsets: &self.old_offsets,
                js: &self.old_js,
                history: &self.old_history,
            },
        };
        let k = chunk_count(n, parallel);
        if k == 1 {
            self.offsets.clear();
            self.js.clear();
            self.image.clear();
            self.history.clear();
            search.rows(
                0..n,
                &mut self.offsets,
                &mut self.js,
                &mut self.image,
                Some(&mut self.history),
            );
            self.offsets.push(self.js.len() as u32);
        } else {
            let chunks = self.chunks.take(k);
            let per = n.div_ceil(k);
            chunks.par_iter_mut().enumerate().for_each(|(c, ch)| {
                ch.rows = (c * per).min(n)..((c + 1) * per).min(n);
                ch.offsets.clear();
                ch.js.clear();
                ch.image.clear();
                search.rows(
                    ch.rows.clone(),
                    &mut ch.offsets,
                    &mut ch.js,
                    &mut ch.image,
                    None,
                );
            });
            let mut total = 0;
            for ch in chunks.iter_mut() {
                ch.base = total;
                total += ch.js.len();
            }
            // Only a grown tail is written here; everything below is overwritten by the copy.
            self.offsets.resize(n + 1, 0);
            self.js.resize(total, 0);
            self.image.resize(total, 0);
            self.history.resize(total, ContactHistory::default());
            self.offsets[n] = total as u32;
            scatter(
                &search,
                chunks,
                &mut self.offsets[..n],
                &mut self.js,
                &mut self.image,
                &mut self.history,
            );
        }
        self.choose_blocks();
    }

    /// Chooses the rows per reduction block of the force pass (`block_rows`, see
    /// `forces::pairs`): the smallest of n/64, n/32, … n/2 (at least [`MIN_BLOCK_ROWS`]) for
    /// which fewer than 1 in 200 rows list a partner j ≥ i + S (such pairs are "far": their
    /// share for j is kept aside and added after the pass). A function of the list alone, so
    /// it does not depend on the thread count.
    pub(crate) fn choose_blocks(&mut self) {
        let n = self.offsets.len().saturating_sub(1);
        // Largest j − i of each row, bucketed by the power-of-two fraction of n it exceeds.
        let mut over = [0usize; 7];
        for i in 0..n {
            let (s, e) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
            if s == e {
                continue;
            }
            // rows list j in stencil order: the largest j may be anywhere in the row
            let g = self.js[s..e].iter().copied().max().unwrap_or(0) as usize - i;
            for (k, o) in over.iter_mut().enumerate() {
                if g >= (n >> (6 - k)).max(MIN_BLOCK_ROWS) {
                    *o += 1;
                }
            }
        }
        let mut rows = n.max(1);
        for (k, &o) in over.iter().enumerate() {
            if o * 200 < n.max(1) {
                rows = (n >> (6 - k)).max(MIN_BLOCK_ROWS).min(n.max(1));
                break;
            }
        }
        self.block_rows = rows as u32;
    }
}

/// Copies the chunks (consecutive rows, consecutive pairs) into the slices of the whole list
/// they cover and looks their histories up, halving recursively with `rayon::join` (no
/// allocation). `offsets` are the row starts of the chunks' rows, the other slices their pairs.
fn scatter(
    search: &Search,
    chunks: &[RowChunk],
    offsets: &mut [u32],
    js: &mut [u32],
    image: &mut [u8],
    history: &mut [ContactHistory],
) {
    if let [ch] = chunks {
        let base = ch.base as u32;
        for (o, &l) in offsets.iter_mut().zip(&ch.offsets) {
            *o = base + l;
        }
        js.copy_from_slice(&ch.js);
        image.copy_from_slice(&ch.image);
        for (r, i) in ch.rows.clone().enumerate() {
            let s = ch.offsets[r] as usize;
            let e = ch.offsets.get(r + 1).map_or(ch.js.len(), |&o| o as usize);
            for (h, &j) in history[s..e].iter_mut().zip(&ch.js[s..e]) {
                *h = search.old.carried_history(search.prev_index, i, j as usize);
            }
        }
        return;
    }
    let (left, right) = chunks.split_at(chunks.len() / 2);
    let rows = right[0].rows.start - left[0].rows.start;
    let pairs = right[0].base - left[0].base;
    let (o0, o1) = offsets.split_at_mut(rows);
    let (j0, j1) = js.split_at_mut(pairs);
    let (i0, i1) = image.split_at_mut(pairs);
    let (h0, h1) = history.split_at_mut(pairs);
    rayon::join(
        || scatter(search, left, o0, j0, i0, h0),
        || scatter(search, right, o1, j1, i1, h1),
    );
}

/// The neighbour of cell coordinate `c` at offset `d` along an axis with `n` cells, and the
/// periodic image shift (−1, 0, +1) of the particles found there; `None` outside a bounded axis.
#[inline]
fn neighbour_cell(c: usize, d: i32, n: usize, periodic: bool) -> Option<(usize, i32)> {
    let k = c as i32 + d;
    if k >= 0 && (k as usize) < n {
        Some((k as usize, 0))
    } else if !periodic || n < 3 {
        None
    } else if k < 0 {
        Some((n - 1, -1))
    } else {
        Some((0, 1))
    }
}

/// Wall contacts of one chunk of particles.
#[derive(Default)]
struct WallChunk {
    particle: Vec<u32>,
    wall: Vec<u16>,
    history: Vec<ContactHistory>,
}

/// Particle–wall contact candidates with their histories, sorted by (particle slot, wall).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct WallContacts {
    pub particle: Vec<u32>,
    pub wall: Vec<u16>,
    pub history: Vec<ContactHistory>,
    old_key: Vec<u64>,
    old_history: Vec<ContactHistory>,
    #[serde(skip)]
    chunks: Scratch<WallChunk>,
}

/// What a chunk of the wall-contact build reads.
struct WallSearch<'a> {
    p: &'a Particles,
    prev_index: &'a [u32],
    walls: &'a [crate::walls::Wall],
    extra: &'a [f64],
    nm: usize,
    old_key: &'a [u64],
    old_history: &'a [ContactHistory],
}

impl WallSearch<'_> {
    /// Appends the candidates of particles `rows`, in (particle, wall) order.
    fn rows(
        &self,
        rows: Range<usize>,
        particle: &mut Vec<u32>,
        wall_of: &mut Vec<u16>,
        history: &mut Vec<ContactHistory>,
    ) {
        let p = self.p;
        for i in rows {
            let x = p.pos[i];
            let oi = self.prev_index[i];
            let mi = p.material[i] as usize * self.nm;
            for (w, wall) in self.walls.iter().enumerate() {
                if let Some((d, _)) = wall.probe(x) {
                    if d - p.radius[i] < self.extra[mi + wall.material as usize] {
                        particle.push(i as u32);
                        wall_of.push(w as u16);
                        let h = if oi == NO_SLOT {
                            ContactHistory::default()
                        } else {
                            let key = ((oi as u64) << 16) | w as u64;
                            match self.old_key.binary_search(&key) {
                                Ok(k) => self.old_history[k],
                                Err(_) => ContactHistory::default(),
                            }
                        };
                        history.push(h);
                    }
                }
            }
        }
    }
}

impl WallContacts {
    /// Serial [`WallContacts::build_with`].
    #[cfg(test)]
    pub fn build(
        &mut self,
        p: &Particles,
        prev_index: &[u32],
        walls: &[crate::walls::Wall],
        extra: &[f64],
        nm: usize,
    ) {
        self.build_with(p, prev_index, walls, extra, nm, false);
    }

    /// Rebuilds the candidate list: particle i and wall w are listed when the surface gap
    /// (distance from the centre minus Rᵢ) is below `extra[material_i · nm + wall material]`
    /// (m). With `parallel`, in chunks of particles on the current rayon pool (same result).
    pub fn build_with(
        &mut self,
        p: &Particles,
        prev_index: &[u32],
        walls: &[crate::walls::Wall],
        extra: &[f64],
        nm: usize,
        parallel: bool,
    ) {
        // Keep the old contacts keyed by (old slot, wall); they are sorted by construction.
        self.old_key.clear();
        self.old_history.clear();
        for k in 0..self.particle.len() {
            if self.history[k] != ContactHistory::default() {
                self.old_key
                    .push(((self.particle[k] as u64) << 16) | self.wall[k] as u64);
                self.old_history.push(self.history[k]);
            }
        }
        self.particle.clear();
        self.wall.clear();
        self.history.clear();
        let n = p.len().min(prev_index.len());
        let search = WallSearch {
            p,
            prev_index,
            walls,
            extra,
            nm,
            old_key: &self.old_key,
            old_history: &self.old_history,
        };
        let k = if walls.is_empty() {
            1
        } else {
            chunk_count(n, parallel)
        };
        if k == 1 {
            search.rows(0..n, &mut self.particle, &mut self.wall, &mut self.history);
            return;
        }
        let chunks = self.chunks.take(k);
        let per = n.div_ceil(k);
        chunks.par_iter_mut().enumerate().for_each(|(c, ch)| {
            ch.particle.clear();
            ch.wall.clear();
            ch.history.clear();
            search.rows(
                (c * per).min(n)..((c + 1) * per).min(n),
                &mut ch.particle,
                &mut ch.wall,
                &mut ch.history,
            );
        });
        // Wall contacts are few (particles next to a wall): a serial copy is cheap.
        for ch in chunks.iter() {
            self.particle.extend_from_slice(&ch.particle);
            self.wall.extend_from_slice(&ch.wall);
            self.history.extend_from_slice(&ch.history);
        }
    }

    pub fn len(&self) -> usize {
        self.particle.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walls::{Plane, Wall};
    use rand::seq::SliceRandom;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A jittered polydisperse pack of 4,096 spheres (two materials) periodic in x and y, the
    /// cell grid binned for it and the list gaps (m).
    fn pack(seed: u64) -> (Particles, Domain, CellGrid, Vec<f64>) {
        let r = 0.002;
        let a = 2.0 * r;
        let m = 16;
        let domain = Domain::new(
            DVec3::ZERO,
            DVec3::new(m as f64 * a, m as f64 * a, (m + 2) as f64 * a),
            [true, true, false],
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut p = Particles::default();
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    let c = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * a;
                    let jit = DVec3::new(
                        rng.gen_range(-0.1..0.1),
                        rng.gen_range(-0.1..0.1),
                        rng.gen_range(-0.1..0.1),
                    ) * r;
                    let radius = r * rng.gen_range(0.8..1.0);
                    let id = p.len() as u32;
                    p.push(domain.wrap(c + jit), radius, 2000.0, (id % 2) as u16, id);
                }
            }
        }
        let extra = vec![0.3 * r, 0.2 * r, 0.2 * r, 0.1 * r];
        let mut cells = CellGrid::default();
        cells
            .configure(&domain, 2.0 * r + 0.3 * r, p.len())
            .unwrap();
        cells.bin(&p.pos);
        (p, domain, cells, extra)
    }

    fn assert_same(a: &NeighbourList, b: &NeighbourList) {
        assert_eq!(a.offsets, b.offsets);
        assert_eq!(a.js, b.js);
        assert_eq!(a.image, b.image);
        assert_eq!(a.history, b.history);
        assert_eq!(a.block_rows, b.block_rows);
    }

    /// The plain 27-cell loop (one cell at a time, `coords` of each position): the order the
    /// list must keep (stencil order, then slot order within a cell).
    fn reference(
        p: &Particles,
        cells: &CellGrid,
        domain: &Domain,
        extra: &[f64],
        nm: usize,
    ) -> (Vec<u32>, Vec<u32>, Vec<u8>) {
        let (mut offsets, mut js, mut image) = (Vec::new(), Vec::new(), Vec::new());
        let shifts = image_shifts(domain);
        let nc = cells.n;
        for i in 0..p.len() {
            offsets.push(js.len() as u32);
            let ci = cells.coords(p.pos[i]);
            for dz in -1i32..=1 {
                let Some((cz, sz)) = neighbour_cell(ci[2], dz, nc[2], domain.periodic[2]) else {
                    continue;
                };
                for dy in -1i32..=1 {
                    let Some((cy, sy)) = neighbour_cell(ci[1], dy, nc[1], domain.periodic[1])
                    else {
                        continue;
                    };
                    for dx in -1i32..=1 {
                        let Some((cx, sx)) = neighbour_cell(ci[0], dx, nc[0], domain.periodic[0])
                        else {
                            continue;
                        };
                        let code = ((sx + 1) * 9 + (sy + 1) * 3 + (sz + 1)) as u8;
                        let c = cells.index([cx, cy, cz]);
                        for &j in &cells.items[cells.start[c] as usize..cells.start[c + 1] as usize]
                        {
                            let j = j as usize;
                            if j <= i {
                                continue;
                            }
                            let reach = p.radius[i]
                                + p.radius[j]
                                + extra[p.material[i] as usize * nm + p.material[j] as usize];
                            let d = p.pos[j] + shifts[code as usize] - p.pos[i];
                            if d.length_squared() < reach * reach {
                                js.push(j as u32);
                                image.push(code);
                            }
                        }
                    }
                }
            }
        }
        offsets.push(js.len() as u32);
        (offsets, js, image)
    }

    #[test]
    fn runs_of_cells_keep_the_order_of_the_plain_stencil_loop() {
        // Periodic along x (runs split at the seam), bounded along y, periodic along z, and
        // a grid of exactly 3 cells along a periodic axis.
        for (seed, periodic) in [(1, [true, false, true]), (2, [false, true, false])] {
            let (p, d0, _, extra) = pack(seed);
            let domain = Domain::new(d0.lo, d0.hi, periodic).unwrap();
            let mut cells = CellGrid::default();
            cells.configure(&domain, 0.0046, p.len()).unwrap();
            cells.bin(&p.pos);
            let mut list = NeighbourList::default();
            list.build(&p, &vec![NO_SLOT; p.len()], &cells, &domain, &extra, 2);
            let (offsets, js, image) = reference(&p, &cells, &domain, &extra, 2);
            assert!(js.len() > p.len() && image.iter().any(|&c| c != IMAGE_NONE));
            assert_eq!(list.offsets, offsets);
            assert_eq!(list.js, js);
            assert_eq!(list.image, image);
            let mut wide = CellGrid::default();
            let len = domain.lengths();
            wide.configure(&domain, len.x.min(len.y) / 3.0, p.len())
                .unwrap();
            wide.bin(&p.pos);
            assert!(wide.n[0] == 3 || wide.n[1] == 3, "{:?}", wide.n);
            list.build(&p, &vec![NO_SLOT; p.len()], &wide, &domain, &extra, 2);
            // Other cells, other order within rows, but the same pairs.
            let sorted = |l: &NeighbourList| {
                let mut v: Vec<_> = l.pairs().collect();
                v.sort_unstable();
                v
            };
            let fine = NeighbourList {
                offsets: offsets.clone(),
                js: js.clone(),
                image: image.clone(),
                ..NeighbourList::default()
            };
            assert_eq!(sorted(&list), sorted(&fine));
            let (o3, j3, i3) = reference(&p, &wide, &domain, &extra, 2);
            assert_eq!((&list.offsets, &list.js, &list.image), (&o3, &j3, &i3));
        }
    }

    #[test]
    fn parallel_build_is_the_serial_build_bit_for_bit() {
        let (p, domain, cells, extra) = pack(5);
        let n = p.len();
        let mut list = NeighbourList::default();
        list.build(&p, &vec![NO_SLOT; n], &cells, &domain, &extra, 2);
        let first = list.pair_count();
        assert!(first > n, "a dense pack: {first} pairs");
        assert!(
            list.image.iter().any(|&c| c != IMAGE_NONE),
            "no pair across a seam"
        );
        // Distinct histories, so that carrying (and flipping ξ) shows in the comparison.
        for (k, h) in list.history.iter_mut().enumerate() {
            h.shear = [k as f64, -2.0 * k as f64, 0.5];
            h.bonded = k % 3 == 0;
        }
        // Shuffle the slots (as a spatial sort would) and move everyone a little.
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.shuffle(&mut ChaCha8Rng::seed_from_u64(9));
        let mut q = Particles::default();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for &o in &order {
            let o = o as usize;
            let dx = 0.0002 * DVec3::new(rng.gen(), rng.gen(), rng.gen());
            let x = domain.wrap(p.pos[o] + dx);
            q.push(x, p.radius[o], 2000.0, p.material[o], p.id[o]);
        }
        let mut cells_q = cells.clone();
        cells_q.bin(&q.pos);
        let mut serial = list.clone();
        serial.build(&q, &order, &cells_q, &domain, &extra, 2);
        let carried = serial
            .history
            .iter()
            .filter(|h| **h != ContactHistory::default())
            .count();
        let flipped = serial.history.iter().filter(|h| h.shear[2] == -0.5).count();
        assert!(
            carried > serial.pair_count() / 2 && flipped > 100,
            "{carried} {flipped}"
        );
        for threads in [2, 3, 7] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut par = list.clone();
            let mut cells_p = cells.clone();
            pool.install(|| {
                cells_p.bin_with(&q.pos, true);
                par.build_with(&q, &order, &cells_p, &domain, &extra, 2, true);
            });
            assert_eq!(cells_p.items, cells_q.items);
            assert_eq!(cells_p.start, cells_q.start);
            assert_same(&serial, &par);
            // A second build reuses the chunk buffers and must still agree.
            let mut serial2 = serial.clone();
            serial2.build(&q, &order, &cells_q, &domain, &extra, 2);
            pool.install(|| par.build_with(&q, &order, &cells_p, &domain, &extra, 2, true));
            assert_same(&serial2, &par);
        }
    }

    #[test]
    fn parallel_wall_contacts_are_the_serial_ones() {
        let (p, _, _, _) = pack(6);
        let n = p.len();
        let walls = [
            Wall::plane("floor", Plane::new(DVec3::ZERO, DVec3::Z).unwrap(), 1),
            Wall::plane(
                "slope",
                Plane::new(DVec3::new(0.0, 0.0, 0.01), DVec3::new(1.0, 0.0, -1.0)).unwrap(),
                0,
            ),
        ];
        let extra = vec![0.001, 0.0005, 0.0005, 0.0002];
        let mut serial = WallContacts::default();
        serial.build(&p, &vec![NO_SLOT; n], &walls, &extra, 2);
        assert!(serial.len() > 300, "{} wall contacts", serial.len());
        for (k, h) in serial.history.iter_mut().enumerate() {
            h.shear = [k as f64, 1.0, 0.0];
        }
        // Reversed slots: every carried history is found through prev_index.
        let prev: Vec<u32> = (0..n as u32).rev().collect();
        let mut q = Particles::default();
        for &o in &prev {
            let o = o as usize;
            q.push(p.pos[o], p.radius[o], 2000.0, p.material[o], p.id[o]);
        }
        let mut par = serial.clone();
        serial.build(&q, &prev, &walls, &extra, 2);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        pool.install(|| par.build_with(&q, &prev, &walls, &extra, 2, true));
        assert_eq!(serial.particle, par.particle);
        assert_eq!(serial.wall, par.wall);
        assert_eq!(serial.history, par.history);
        assert!(
            par.history.iter().all(|h| h.shear[1] == 1.0),
            "histories carried"
        );
    }
}

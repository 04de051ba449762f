//! Verlet neighbour list in CSR form with per-contact history (SPEC §3 "neighbour search").
//!
//! For each particle slot i the list holds the slots j > i whose surfaces are closer than the
//! pair's interaction range plus the skin: `js[offsets[i]..offsets[i+1]]`, with the periodic
//! image of j in `image` and the contact's [`ContactHistory`] alongside in `history`.
//!
//! At a rebuild the previous list is kept and each new pair looks its history up in it through
//! `prev_index` (new slot → slot in the previous list), by a short linear scan of the previous
//! row: no hashing and, once the buffers reached their high-water mark, no allocation. The
//! stored shear displacement ξ is the displacement of i relative to j, so it changes sign when
//! sorting swaps which of the two particles comes first.
//!
//! A transpose (for each particle k, the pairs in which it is j, in increasing i) lets the
//! parallel reduction add forces in exactly the order of the serial loop, so results do not
//! depend on the thread count.

use crate::cells::CellGrid;
use crate::domain::Domain;
use crate::particles::Particles;
use glam::DVec3;
use tilth_contact::ContactHistory;

/// Slot meaning "this particle was not in the previous list".
pub(crate) const NO_SLOT: u32 = u32::MAX;

/// Image code of "no periodic shift": (0+1)·9 + (0+1)·3 + (0+1).
pub const IMAGE_NONE: u8 = 13;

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

/// The particle–particle Verlet list (CSR) with contact histories.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct NeighbourList {
    pub(crate) offsets: Vec<u32>,
    pub(crate) js: Vec<u32>,
    pub(crate) image: Vec<u8>,
    pub(crate) history: Vec<ContactHistory>,
    /// Transpose: pairs in which particle k is j are `t_pairs[t_offsets[k]..t_offsets[k+1]]`.
    pub(crate) t_offsets: Vec<u32>,
    pub(crate) t_pairs: Vec<u32>,
    old_offsets: Vec<u32>,
    old_js: Vec<u32>,
    old_history: Vec<ContactHistory>,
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

    /// Rebuilds the list from binned particles. `extra[ma·nm + mb]` is the pair's interaction
    /// range beyond touching plus the skin (m): a pair is listed when its surface gap is below it.
    pub(crate) fn build(
        &mut self,
        p: &Particles,
        prev_index: &[u32],
        cells: &CellGrid,
        domain: &Domain,
        extra: &[f64],
        nm: usize,
    ) {
        std::mem::swap(&mut self.offsets, &mut self.old_offsets);
        std::mem::swap(&mut self.js, &mut self.old_js);
        std::mem::swap(&mut self.history, &mut self.old_history);
        let n = p.len();
        self.offsets.clear();
        self.js.clear();
        self.image.clear();
        self.history.clear();
        let shifts = image_shifts(domain);
        let nc = cells.n;
        for i in 0..n {
            self.offsets.push(self.js.len() as u32);
            let xi = p.pos[i];
            let ri = p.radius[i];
            let mi = p.material[i] as usize * nm;
            let ci = cells.coords(xi);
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
                        let shift = shifts[code as usize];
                        let c = cells.index([cx, cy, cz]);
                        let members =
                            &cells.items[cells.start[c] as usize..cells.start[c + 1] as usize];
                        for &j in members {
                            let j = j as usize;
                            if j <= i {
                                continue;
                            }
                            let reach = ri + p.radius[j] + extra[mi + p.material[j] as usize];
                            let d = p.pos[j] + shift - xi;
                            if d.length_squared() < reach * reach {
                                self.js.push(j as u32);
                                self.image.push(code);
                                self.history.push(self.carried_history(prev_index, i, j));
                            }
                        }
                    }
                }
            }
        }
        self.offsets.push(self.js.len() as u32);
        self.build_transpose(n);
    }

    /// History of the pair (i, j) in the previous list, or the default for a new contact.
    #[inline]
    fn carried_history(&self, prev_index: &[u32], i: usize, j: usize) -> ContactHistory {
        let (oi, oj) = (prev_index[i], prev_index[j]);
        if oi == NO_SLOT || oj == NO_SLOT || self.old_offsets.is_empty() {
            return ContactHistory::default();
        }
        let (a, b, flip) = if oi < oj {
            (oi, oj, false)
        } else {
            (oj, oi, true)
        };
        let row = self.old_offsets[a as usize] as usize..self.old_offsets[a as usize + 1] as usize;
        for k in row {
            if self.old_js[k] == b {
                let mut h = self.old_history[k];
                if flip {
                    h.shear = [-h.shear[0], -h.shear[1], -h.shear[2]];
                }
                return h;
            }
        }
        ContactHistory::default()
    }

    fn build_transpose(&mut self, n: usize) {
        self.t_offsets.clear();
        self.t_offsets.resize(n + 1, 0);
        for &j in &self.js {
            self.t_offsets[j as usize + 1] += 1;
        }
        for k in 0..n {
            self.t_offsets[k + 1] += self.t_offsets[k];
        }
        self.t_pairs.clear();
        self.t_pairs.resize(self.js.len(), 0);
        // Pairs are visited in increasing index, i.e. increasing i: each column stays sorted by i.
        for (k, &j) in self.js.iter().enumerate() {
            let s = &mut self.t_offsets[j as usize];
            self.t_pairs[*s as usize] = k as u32;
            *s += 1;
        }
        for k in (1..=n).rev() {
            self.t_offsets[k] = self.t_offsets[k - 1];
        }
        self.t_offsets[0] = 0;
    }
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

/// Particle–wall contact candidates with their histories, sorted by (particle slot, wall).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct WallContacts {
    pub particle: Vec<u32>,
    pub wall: Vec<u16>,
    pub history: Vec<ContactHistory>,
    old_key: Vec<u64>,
    old_history: Vec<ContactHistory>,
}

impl WallContacts {
    /// Rebuilds the candidate list: particle i and wall w are listed when the surface gap
    /// (distance from the centre minus Rᵢ) is below `extra[material_i · nm + wall material]`.
    pub fn build(
        &mut self,
        p: &Particles,
        prev_index: &[u32],
        walls: &[crate::walls::Wall],
        extra: &[f64],
        nm: usize,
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
        for (i, &oi) in prev_index.iter().enumerate().take(p.len()) {
            let x = p.pos[i];
            let mi = p.material[i] as usize * nm;
            for (w, wall) in walls.iter().enumerate() {
                if let Some((d, _)) = wall.probe(x) {
                    if d - p.radius[i] < extra[mi + wall.material as usize] {
                        self.particle.push(i as u32);
                        self.wall.push(w as u16);
                        let h = if oi == NO_SLOT {
                            ContactHistory::default()
                        } else {
                            let key = ((oi as u64) << 16) | w as u64;
                            match self.old_key.binary_search(&key) {
                                Ok(k) => self.old_history[k],
                                Err(_) => ContactHistory::default(),
                            }
                        };
                        self.history.push(h);
                    }
                }
            }
        }
    }

    pub fn len(&self) -> usize {
        self.particle.len()
    }
}

//! Linked cells (counting sort of particles into a regular grid over the domain), the first
//! stage of the neighbour search (SPEC §3 "neighbour search").

use crate::domain::Domain;
use crate::error::DemError;
use glam::DVec3;
use rayon::prelude::*;

/// Widest slab of [`CellGrid::tiled_order`], in cells (2 to 16 measured alike on the paper's
/// bed; 32 slower).
pub(crate) const SORT_SLAB_CELLS: usize = 8;
/// Fewest slabs of [`CellGrid::tiled_order`] before its slabs are narrowed: the force pass's
/// reduction blocks (each at least a slab) must be many enough to run in parallel.
pub(crate) const SORT_MIN_SLABS: usize = 16;

/// A regular grid over the domain with cells at least `min_size` wide.
#[derive(Clone, Debug, Default)]
pub(crate) struct CellGrid {
    pub n: [usize; 3],
    lo: DVec3,
    inv_size: DVec3,
    /// The grid over the whole domain ([`CellGrid::configure`]): its cells, origin and extent.
    /// [`CellGrid::fit`] then lays the grid over the occupied part of it only.
    full_n: [usize; 3],
    full_lo: DVec3,
    /// CSR: particles of cell c are `items[start[c]..start[c+1]]`, in increasing index order.
    pub start: Vec<u32>,
    pub items: Vec<u32>,
    /// Cell of each particle.
    pub cell_of: Vec<u32>,
}

impl CellGrid {
    /// Sets the grid for `domain` with cells no narrower than `min_size` (m). Along a periodic
    /// axis there must be at least 3 cells, so that the 27-cell stencil visits each pair once.
    /// For sparse systems the cells are widened so that there are at most about 8 cells per
    /// particle (zeroing and scanning empty cells would otherwise dominate a rebuild).
    pub fn configure(
        &mut self,
        domain: &Domain,
        min_size: f64,
        particles: usize,
    ) -> Result<(), DemError> {
        let len = domain.lengths();
        for a in 0..3 {
            if domain.periodic[a] && len[a] < 3.0 * min_size {
                return Err(DemError::out_of_range(
                    format!("domain length along periodic axis {}", ["x", "y", "z"][a]),
                    len[a],
                    format!(
                        "[{}, ∞) m (3 × the neighbour cut-off, 2 R_max + JKR range + skin)",
                        3.0 * min_size
                    ),
                ));
            }
        }
        let cap = (8 * particles).max(64) as f64;
        let mut size = min_size;
        let n = loop {
            let mut n = [1usize; 3];
            for a in 0..3 {
                let k = (len[a] / size).floor().clamp(1.0, 4096.0) as usize;
                n[a] = if domain.periodic[a] { k.max(3) } else { k };
            }
            if (n[0] * n[1] * n[2]) as f64 <= cap
                || n.iter()
                    .zip(domain.periodic)
                    .all(|(&k, p)| k <= if p { 3 } else { 1 })
            {
                break n;
            }
            size *= 1.25;
        };
        let total = n[0] * n[1] * n[2];
        self.n = n;
        self.full_n = n;
        self.lo = domain.lo;
        self.full_lo = domain.lo;
        self.inv_size = DVec3::new(
            n[0] as f64 / len.x,
            n[1] as f64 / len.y,
            n[2] as f64 / len.z,
        );
        self.start.clear();
        self.start.resize(total + 1, 0);
        Ok(())
    }

    /// Lays the grid over the occupied part of the domain: along each non-periodic axis, the
    /// cells of the whole-domain grid that hold a particle of `pos`, from the lowest to the
    /// highest (the same cell size and alignment; periodic axes keep every cell). A soil bin
    /// under a 2.5 m-tall domain then bins the bed and what flies above it, not the empty
    /// air: fewer cells to clear and sum at every rebuild. Any `pos` is inside the fitted grid.
    pub fn fit(&mut self, pos: &[DVec3], periodic: [bool; 3], parallel: bool) {
        let (lo, hi) = if parallel && pos.len() >= 16_384 {
            pos.par_iter()
                .with_min_len(4096)
                .fold(
                    || (DVec3::INFINITY, DVec3::NEG_INFINITY),
                    |(a, b), &x| (a.min(x), b.max(x)),
                )
                .reduce(
                    || (DVec3::INFINITY, DVec3::NEG_INFINITY),
                    |(a, b), (c, d)| (a.min(c), b.max(d)),
                )
        } else {
            pos.iter()
                .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                })
        };
        let size = DVec3::ONE / self.inv_size;
        let mut n = self.full_n;
        let mut origin = self.full_lo;
        for a in 0..3 {
            if periodic[a] || !(lo[a].is_finite() && hi[a].is_finite()) {
                continue;
            }
            // whole-domain cell coordinates of the extremes, clamped as `coords` clamps
            let cell = |x: f64| {
                let u = (x - self.full_lo[a]) / size[a];
                if u >= 0.0 {
                    (u as usize).min(self.full_n[a] - 1)
                } else {
                    0
                }
            };
            let (c0, c1) = (cell(lo[a]), cell(hi[a]));
            origin[a] = self.full_lo[a] + c0 as f64 * size[a];
            n[a] = c1 - c0 + 1;
        }
        self.n = n;
        self.lo = origin;
        let total = n[0] * n[1] * n[2];
        if self.start.len() != total + 1 {
            self.start.clear();
            self.start.resize(total + 1, 0);
        }
    }

    /// Cell coordinate of `x` along each axis, clamped into the grid.
    #[inline]
    pub fn coords(&self, x: DVec3) -> [usize; 3] {
        let u = (x - self.lo) * self.inv_size;
        let mut c = [0usize; 3];
        for a in 0..3 {
            // For u ≥ 0 (−0 included) truncation is the floor; below 0 (and NaN) the cell is 0.
            c[a] = if u[a] >= 0.0 {
                (u[a] as usize).min(self.n[a] - 1)
            } else {
                0
            };
        }
        c
    }

    #[inline]
    pub fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }

    /// The particles of a binned grid in tiled cell order, for the spatial sort: the cells are
    /// cut into slabs W cells wide along the axis with the most cells; slab by slab, the cells
    /// run with that axis fastest, then the axis with the fewest cells, then the third (each
    /// cell's particles in index order). In the plain cell order ([`CellGrid::items`]) a
    /// cell's neighbours one layer up the slowest axis lie a whole layer of cells further on:
    /// at paper scale (≈ 10⁵ cells a layer) the pair pass then reads each partner from
    /// megabytes away, beyond the core's cache. Within a slab they lie at most about
    /// W × (the two other axes' cells) further, a few hundred kilobytes of particle data.
    ///
    /// The pair pass's reduction blocks must hold a slab (a slab's last column lists partners
    /// a slab further on), so W is [`SORT_SLAB_CELLS`] only while that leaves at least
    /// [`SORT_MIN_SLABS`] slabs, and narrower down to 1 (the plain order with the longest axis
    /// slowest) on small grids, whose layers fit in the cache anyway.
    /// Only the particles' slots change; a function of the positions alone.
    pub fn tiled_order(&self, out: &mut Vec<u32>) {
        out.clear();
        let n = self.n;
        // axes by cell count: a (most: the slab axis, fastest), c (fewest), b (the other)
        let mut axes = [0usize, 1, 2];
        axes.sort_by_key(|&k| std::cmp::Reverse(n[k]));
        let (a, b, c) = (axes[0], axes[1], axes[2]);
        let w = (n[a] / SORT_MIN_SLABS).clamp(1, SORT_SLAB_CELLS);
        let mut at = [0usize; 3];
        for s0 in (0..n[a]).step_by(w) {
            let s1 = (s0 + w).min(n[a]);
            for ib in 0..n[b] {
                at[b] = ib;
                for ic in 0..n[c] {
                    at[c] = ic;
                    for ia in s0..s1 {
                        at[a] = ia;
                        let cell = self.index(at);
                        let (lo, hi) = (self.start[cell] as usize, self.start[cell + 1] as usize);
                        out.extend_from_slice(&self.items[lo..hi]);
                    }
                }
            }
        }
    }

    /// Serial [`CellGrid::bin_with`].
    #[cfg(test)]
    pub fn bin(&mut self, pos: &[DVec3]) {
        self.bin_with(pos, false);
    }

    /// Bins all positions (counting sort; stable, so each cell lists particles in index order).
    /// With `parallel`, the cells of the particles are found on the current rayon pool; the
    /// sort itself is serial (same result).
    pub fn bin_with(&mut self, pos: &[DVec3], parallel: bool) {
        let ncell = self.start.len() - 1;
        if parallel && pos.len() >= 4096 {
            let mut cell_of = std::mem::take(&mut self.cell_of);
            cell_of.resize(pos.len(), 0);
            let grid = &*self;
            cell_of
                .par_iter_mut()
                .zip(pos.par_iter())
                .with_min_len(2048)
                .for_each(|(c, &x)| *c = grid.index(grid.coords(x)) as u32);
            self.cell_of = cell_of;
        } else {
            self.cell_of.clear();
            for &x in pos {
                let c = self.index(self.coords(x));
                self.cell_of.push(c as u32);
            }
        }
        self.start.iter_mut().for_each(|s| *s = 0);
        for &c in &self.cell_of {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(pos.len(), 0);
        // Fill using `start` as cursors, then shift back.
        for (i, &c) in self.cell_of.iter().enumerate() {
            let s = &mut self.start[c as usize];
            self.items[*s as usize] = i as u32;
            *s += 1;
        }
        for c in (1..=ncell).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One particle at the centre of every cell of an n[0] × 6 × 10 grid, added in a scrambled
    /// order: the tiled order lists each exactly once, and a particle's face neighbours in the
    /// same slab lie W × 6 ranks from it (z: the larger of the two cross axes is the slowest),
    /// where the plain cell order puts them n[0] × 6 on. 160 cells: W = 8 (20 slabs); 40 cells:
    /// narrowed to W = 2, keeping 20 slabs.
    #[test]
    fn tiled_order_is_a_permutation_that_keeps_slab_neighbours_close() {
        for (nx, w) in [(160usize, 8usize), (40, 2)] {
            tiled_case([nx, 6, 10], w);
        }
    }

    fn tiled_case(n: [usize; 3], w: usize) {
        let hi = DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
        let domain = Domain::new(DVec3::ZERO, hi, [false; 3]).unwrap();
        let mut cells = CellGrid::default();
        cells
            .configure(&domain, 1.0, 8 * n[0] * n[1] * n[2])
            .unwrap();
        assert_eq!(cells.n, n);
        let total = n[0] * n[1] * n[2];
        // scrambled slots: slot k holds cell (k · 7919) mod total (7919 is a prime, not a factor)
        let cell_of_slot: Vec<usize> = (0..total).map(|k| (k * 7919) % total).collect();
        let pos: Vec<DVec3> = cell_of_slot
            .iter()
            .map(|&c| {
                let (x, y, z) = (c % n[0], (c / n[0]) % n[1], c / (n[0] * n[1]));
                DVec3::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5)
            })
            .collect();
        cells.bin(&pos);
        let mut order = Vec::new();
        cells.tiled_order(&mut order);
        let mut seen = vec![false; total];
        for &k in &order {
            assert!(!seen[k as usize], "slot {k} listed twice");
            seen[k as usize] = true;
        }
        assert!(seen.iter().all(|&s| s), "every slot listed");
        // rank in the new order of the particle in cell (x, y, z)
        let mut rank = vec![0usize; total];
        for (r, &k) in order.iter().enumerate() {
            rank[cell_of_slot[k as usize]] = r;
        }
        let id = |x: usize, y: usize, z: usize| (z * n[1] + y) * n[0] + x;
        let bound = w * n[1] * n[2];
        let mut worst = 0usize;
        for z in 0..n[2] {
            for y in 0..n[1] {
                for x in 0..n[0] {
                    let r = rank[id(x, y, z)];
                    let mut near = vec![];
                    if (x + 1) % w != 0 && x + 1 < n[0] {
                        near.push(id(x + 1, y, z));
                    }
                    if y + 1 < n[1] {
                        near.push(id(x, y + 1, z));
                    }
                    if z + 1 < n[2] {
                        near.push(id(x, y, z + 1));
                    }
                    for c in near {
                        worst = worst.max(rank[c].abs_diff(r));
                    }
                }
            }
        }
        assert!(
            worst < bound,
            "face neighbours {worst} ranks apart (bound {bound})"
        );
        assert_eq!(worst, w * n[1]);
    }
}

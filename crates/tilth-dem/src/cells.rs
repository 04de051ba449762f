//! Linked cells (counting sort of particles into a regular grid over the domain), the first
//! stage of the neighbour search (SPEC §3 "neighbour search").

use crate::domain::Domain;
use crate::error::DemError;
use glam::DVec3;
use rayon::prelude::*;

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

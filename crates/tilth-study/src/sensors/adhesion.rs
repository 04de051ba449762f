//! Adhered soil (SPEC §5), the response of the calibration.
//!
//! `adhered_mass` is the mass of the particles in connected clusters — edges are particle–particle
//! contacts carrying a non-zero force — that touch the tool and touch no static geometry (the bin).
//! A cluster resting on the floor is part of the bed, however it touches the tool; a clod stuck
//! to a blade and the particles stuck to that clod are adhered. `contact_mass` is the mass of
//! the particles in direct contact with the tool.
//!
//! `wall_bridged_mass` is the mass of the clusters that touch the tool and a bin wall but not
//! the floor: soil stuck to the tool that the rule above does not count because it also leans
//! on a wall. Where a tool runs a few millimetres from a wall (a bin slice as wide as the tool)
//! one particle bridging the gap drops a whole clod from `adhered_mass`, so this mass says how
//! much of the response the walls decide; a periodic axis has no walls to bridge.

/// Per-particle contact flags (bit set).
pub const TOUCHES_TOOL: u8 = 1;
/// The particle touches the floor of the bin.
pub const TOUCHES_FLOOR: u8 = 2;
/// The particle touches static geometry other than the floor (the bin's walls).
pub const TOUCHES_WALL: u8 = 4;
/// The particle touches static geometry (floor or walls).
pub const TOUCHES_STATIC: u8 = TOUCHES_FLOOR | TOUCHES_WALL;

/// Reusable buffers of the cluster search (no allocation after the first call of a size).
#[derive(Default, Debug)]
pub struct ClusterFinder {
    parent: Vec<u32>,
    rank: Vec<u8>,
    root_flags: Vec<u8>,
}

impl ClusterFinder {
    fn find(&mut self, mut i: u32) -> u32 {
        // path halving
        while self.parent[i as usize] != i {
            let p = self.parent[i as usize];
            self.parent[i as usize] = self.parent[p as usize];
            i = p;
        }
        i
    }

    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        let (hi, lo) = if self.rank[ra as usize] >= self.rank[rb as usize] {
            (ra, rb)
        } else {
            (rb, ra)
        };
        self.parent[lo as usize] = hi;
        if self.rank[hi as usize] == self.rank[lo as usize] {
            self.rank[hi as usize] += 1;
        }
    }

    /// Marks in `adhered[i]` the particles of clusters that touch the tool and no static geometry.
    /// `flags[i]` holds [`TOUCHES_TOOL`] / [`TOUCHES_STATIC`]; `edges` are particle–particle
    /// contacts with non-zero force.
    pub fn adhered(
        &mut self,
        flags: &[u8],
        edges: impl Iterator<Item = (u32, u32)>,
        adhered: &mut Vec<bool>,
    ) {
        let n = flags.len();
        self.parent.clear();
        self.parent.extend(0..n as u32);
        self.rank.clear();
        self.rank.resize(n, 0);
        for (a, b) in edges {
            self.union(a, b);
        }
        self.root_flags.clear();
        self.root_flags.resize(n, 0);
        for (i, &f) in flags.iter().enumerate() {
            let r = self.find(i as u32) as usize;
            self.root_flags[r] |= f;
        }
        self.mark(TOUCHES_TOOL, adhered);
    }

    /// Marks in `out[i]` the particles whose cluster's tool and static flags are exactly `want`.
    fn mark(&mut self, want: u8, out: &mut Vec<bool>) {
        let n = self.parent.len();
        out.clear();
        out.extend((0..n).map(|i| {
            let r = self.find(i as u32) as usize;
            self.root_flags[r] & (TOUCHES_TOOL | TOUCHES_STATIC) == want
        }));
    }

    /// After [`ClusterFinder::adhered`]: marks in `bridged[i]` the particles of clusters that
    /// touch the tool and a wall ([`TOUCHES_WALL`]) but not the floor — soil on the tool that
    /// `adhered` leaves out because it also touches a wall.
    pub fn wall_bridged(&mut self, bridged: &mut Vec<bool>) {
        self.mark(TOUCHES_TOOL | TOUCHES_WALL, bridged);
    }

    /// After [`ClusterFinder::adhered`]: marks in `airborne[i]` the particles of clusters that
    /// touch neither the tool nor static geometry (soil in flight, clods falling off the tool).
    pub fn airborne(&mut self, airborne: &mut Vec<bool>) {
        self.mark(0, airborne);
    }
}

/// Sum of `mass[i]` over marked particles, kg.
pub fn marked_mass(mass: &[f64], marked: &[bool]) -> f64 {
    // a fold from +0.0: an empty f64 `sum()` is −0.0
    mass.iter()
        .zip(marked)
        .filter(|(_, &m)| m)
        .fold(0.0, |acc, (m, _)| acc + m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clusters_touching_tool_and_not_bin_are_adhered() {
        // 0-1-2 chain touching the tool at 0; 3-4 touching tool at 3 but resting on the floor at 4;
        // 5 alone on the tool; 6 free in the air; 7-8 on the floor.
        let flags = [
            TOUCHES_TOOL,
            0,
            0,
            TOUCHES_TOOL,
            TOUCHES_STATIC,
            TOUCHES_TOOL,
            0,
            TOUCHES_STATIC,
            0,
        ];
        let edges = [(0, 1), (1, 2), (3, 4), (7, 8)];
        let mut f = ClusterFinder::default();
        let mut adh = Vec::new();
        f.adhered(&flags, edges.iter().copied(), &mut adh);
        assert_eq!(
            adh,
            vec![true, true, true, false, false, true, false, false, false]
        );
        let mass = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
        assert_eq!(marked_mass(&mass, &adh), 12.0);
        let contact: Vec<bool> = flags.iter().map(|f| f & TOUCHES_TOOL != 0).collect();
        assert_eq!(marked_mass(&mass, &contact), 11.0);
        // airborne: only 6, free in the air (7-8 rests on the floor, 3-4 on the floor and tool)
        let mut air = Vec::new();
        f.airborne(&mut air);
        assert_eq!(
            air,
            vec![false, false, false, false, false, false, true, false, false]
        );
    }

    #[test]
    fn a_clod_leaning_on_a_wall_is_bridged_and_one_on_the_floor_is_bed() {
        // 0-1-2 on the tool at 0, leaning on a wall at 2; 3-4 on the tool at 3, a wall at 4 and
        // the floor at 4 (bed); 5-6 on the tool, free; 7 on a wall only.
        let flags = [
            TOUCHES_TOOL,
            0,
            TOUCHES_WALL,
            TOUCHES_TOOL,
            TOUCHES_WALL | TOUCHES_FLOOR,
            TOUCHES_TOOL,
            0,
            TOUCHES_WALL,
        ];
        let edges = [(0, 1), (1, 2), (3, 4), (5, 6)];
        let mut f = ClusterFinder::default();
        let (mut adh, mut br) = (Vec::new(), Vec::new());
        f.adhered(&flags, edges.iter().copied(), &mut adh);
        f.wall_bridged(&mut br);
        assert_eq!(adh, [false, false, false, false, false, true, true, false]);
        assert_eq!(br, [true, true, true, false, false, false, false, false]);
        // a clod is either adhered, bridged or neither
        assert!(adh.iter().zip(&br).all(|(a, b)| !(a & b)));
    }

    #[test]
    fn long_chains_and_edge_order_do_not_matter() {
        let n = 10_000u32;
        let mut flags = vec![0u8; n as usize];
        flags[0] = TOUCHES_TOOL;
        let fwd: Vec<(u32, u32)> = (0..n - 1).map(|i| (i, i + 1)).collect();
        let mut rev = fwd.clone();
        rev.reverse();
        let (mut f, mut a, mut b) = (ClusterFinder::default(), Vec::new(), Vec::new());
        f.adhered(&flags, fwd.into_iter(), &mut a);
        f.adhered(&flags, rev.iter().copied(), &mut b);
        assert!(a.iter().all(|&x| x));
        assert_eq!(a, b);
        // one static contact anywhere in the chain releases the whole chain
        flags[(n - 1) as usize] = TOUCHES_STATIC;
        f.adhered(&flags, rev.into_iter(), &mut b);
        assert!(b.iter().all(|&x| !x));
    }
}

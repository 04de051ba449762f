//! Zones (SPEC §5): boxes that tag particles by position at the start of tillage (the zone of
//! origin) and whose occupancy is reported over time.
//!
//! The paper's grid (Processes 2021, 9, 845, Fig. 4a): the left half of the bin (y ≥ mid-width)
//! split into three layers — upper S1–S3, middle S4–S6, lower S7–S9, each a third of the bed
//! height — times three equal slices along the direction of travel x, numbered in the order the
//! tool meets them (S1, S4, S7 at the start of travel; S3, S6, S9 at its end).

/// An axis-aligned box, m.
#[derive(Clone, Debug, PartialEq)]
pub struct ZoneBox {
    pub name: String,
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl ZoneBox {
    /// Half-open containment min ≤ p < max on every axis, so that adjacent zones never share a
    /// particle.
    #[inline]
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] < self.max[k])
    }
}

/// The zone set of a run. Tag 0 means "no zone"; zone k has tag k + 1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Zones {
    pub boxes: Vec<ZoneBox>,
}

/// Layer of a paper zone S1..S9 (by number), used to sum adhered counts by layer of origin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    Upper,
    Middle,
    Lower,
}

impl Zones {
    /// The paper's S1..S9 grid for a bin of inner size `bin` (m) holding a bed of `bed_height` (m).
    /// The top layer is open upward to the top of the bed plus `headroom` (m) so that particles
    /// resting slightly above the nominal bed surface are still counted.
    pub fn paper_grid(bin: [f64; 3], bed_height: f64, headroom: f64) -> Zones {
        let layer = bed_height / 3.0;
        let slice = bin[0] / 3.0;
        let mut boxes = Vec::with_capacity(9);
        for l in 0..3 {
            // l = 0 upper, 1 middle, 2 lower
            let z_max = bed_height - layer * l as f64;
            let z_min = z_max - layer;
            let z_max = if l == 0 { z_max + headroom } else { z_max };
            for s in 0..3 {
                boxes.push(ZoneBox {
                    name: format!("S{}", 3 * l + s + 1),
                    min: [slice * s as f64, 0.5 * bin[1], z_min],
                    max: [slice * (s + 1) as f64, bin[1], z_max],
                });
            }
        }
        Zones { boxes }
    }

    /// Tag of the zone containing `p` (k + 1 for box k), or 0. Boxes do not overlap (validated),
    /// so the first match is the only one.
    pub fn tag_of(&self, p: [f64; 3]) -> u16 {
        self.boxes
            .iter()
            .position(|b| b.contains(p))
            .map_or(0, |k| (k + 1) as u16)
    }

    /// Occupancy: number of particles currently inside each zone, in zone order.
    pub fn occupancy(&self, positions: impl Iterator<Item = [f64; 3]>, counts: &mut Vec<u64>) {
        counts.clear();
        counts.resize(self.boxes.len(), 0);
        for p in positions {
            let t = self.tag_of(p);
            if t > 0 {
                counts[t as usize - 1] += 1;
            }
        }
    }

    /// Layer of a paper zone name S1..S9.
    pub fn paper_layer(name: &str) -> Option<Layer> {
        let n: u32 = name.strip_prefix('S')?.parse().ok()?;
        match n {
            1..=3 => Some(Layer::Upper),
            4..=6 => Some(Layer::Middle),
            7..=9 => Some(Layer::Lower),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_grid_tiles_the_left_half_of_the_bed_exactly() {
        let bin = [1.2, 0.5, 0.2];
        let z = Zones::paper_grid(bin, 0.2, 0.0);
        assert_eq!(z.boxes.len(), 9);
        let vol: f64 = z
            .boxes
            .iter()
            .map(|b| (0..3).map(|k| b.max[k] - b.min[k]).product::<f64>())
            .sum();
        assert!((vol - 1.2 * 0.25 * 0.2).abs() < 1e-12);
        // a grid of probe points: each point of the left half lies in exactly one box
        for i in 0..24 {
            for j in 0..10 {
                for k in 0..12 {
                    let p = [
                        (i as f64 + 0.5) * 0.05,
                        0.25 + (j as f64 + 0.5) * 0.025,
                        (k as f64 + 0.5) * 0.2 / 12.0,
                    ];
                    let n = z.boxes.iter().filter(|b| b.contains(p)).count();
                    assert_eq!(n, 1, "{p:?}");
                }
            }
        }
        // right half is in no zone
        assert_eq!(z.tag_of([0.6, 0.1, 0.1]), 0);
        // S1 is upper layer at the start of travel; S9 lower layer at its end
        assert_eq!(z.boxes[z.tag_of([0.1, 0.4, 0.19]) as usize - 1].name, "S1");
        assert_eq!(z.boxes[z.tag_of([1.1, 0.4, 0.01]) as usize - 1].name, "S9");
        assert_eq!(z.boxes[z.tag_of([0.6, 0.4, 0.1]) as usize - 1].name, "S5");
        assert_eq!(Zones::paper_layer("S5"), Some(Layer::Middle));
        assert_eq!(Zones::paper_layer("S10"), None);
    }

    #[test]
    fn occupancy_counts_each_particle_once() {
        let z = Zones::paper_grid([1.2, 0.5, 0.2], 0.2, 0.01);
        let pts = vec![
            [0.1, 0.4, 0.205],
            [0.1, 0.4, 0.19],
            [0.1, 0.1, 0.1],
            [0.5, 0.3, 0.1],
        ];
        let mut c = Vec::new();
        z.occupancy(pts.into_iter(), &mut c);
        assert_eq!(c.iter().sum::<u64>(), 3);
        assert_eq!(c[0], 2); // S1 incl. headroom
        assert_eq!(c[4], 1); // S5
    }
}

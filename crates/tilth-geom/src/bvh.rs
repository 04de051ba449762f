//! Bounding-volume hierarchy over axis-aligned boxes (one per triangle), in flat arrays.
//!
//! Built once in the body frame of a rigid geometry (a rigid tool is never re-binned); queried
//! with a sphere. Nodes are stored depth first: an internal node's left child follows it, its
//! right child index is stored. Leaves hold at most [`LEAF_SIZE`] items. The split is the
//! median of the box centroids along the longest axis of their bounds.

use glam::DVec3;

/// Largest number of items in a leaf.
pub const LEAF_SIZE: usize = 4;

/// An axis-aligned box (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: DVec3,
    /// Largest corner.
    pub max: DVec3,
}

impl Aabb {
    /// The empty box (union identity).
    pub const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    /// Box of a set of points.
    pub fn from_points(points: impl IntoIterator<Item = DVec3>) -> Aabb {
        points.into_iter().fold(Aabb::EMPTY, |b, p| b.grown(p))
    }

    /// This box grown to contain `p`.
    pub fn grown(self, p: DVec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// Smallest box containing both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// Edge lengths (m).
    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }

    /// Centre (m).
    pub fn center(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }

    /// Squared distance from `p` to the box (0 inside), m².
    #[inline]
    pub fn distance_squared(&self, p: DVec3) -> f64 {
        let d = (self.min - p).max(DVec3::ZERO).max(p - self.max);
        d.length_squared()
    }

    /// Whether the ball (`center`, `radius`) touches the box.
    #[inline]
    pub fn touches_sphere(&self, center: DVec3, radius: f64) -> bool {
        self.distance_squared(center) <= radius * radius
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: first item in `items`; internal: index of the right child.
    index: u32,
    /// Leaf: number of items (> 0); internal: 0.
    count: u32,
}

/// The hierarchy. Items are `u32` indices into the slice of boxes it was built from.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    items: Vec<u32>,
    item_bounds: Vec<Aabb>,
}

impl Bvh {
    /// Builds the tree over `boxes` (item `i` is `boxes[i]`).
    pub fn build(boxes: &[Aabb]) -> Bvh {
        let mut items: Vec<u32> = (0..boxes.len() as u32).collect();
        let centroids: Vec<DVec3> = boxes.iter().map(Aabb::center).collect();
        let mut nodes = Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 1);
        if !boxes.is_empty() {
            build_node(&mut nodes, &mut items, 0, boxes, &centroids);
        }
        let item_bounds = items.iter().map(|&i| boxes[i as usize]).collect();
        Bvh {
            nodes,
            items,
            item_bounds,
        }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Calls `f(item)` for every item whose box touches the ball (`center`, `radius`), m.
    /// Does not allocate.
    #[inline]
    pub fn query_sphere(&self, center: DVec3, radius: f64, mut f: impl FnMut(u32)) {
        if self.nodes.is_empty() {
            return;
        }
        // Median splits give depth ≤ log2(n) + 2, far below 64 for any u32-indexed mesh.
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let ni = stack[top] as usize;
            let node = &self.nodes[ni];
            if !node.bounds.touches_sphere(center, radius) {
                continue;
            }
            if node.count > 0 {
                let s = node.index as usize;
                for k in s..s + node.count as usize {
                    if self.item_bounds[k].touches_sphere(center, radius) {
                        f(self.items[k]);
                    }
                }
            } else {
                stack[top] = node.index;
                stack[top + 1] = ni as u32 + 1;
                top += 2;
            }
        }
    }
}

fn build_node(
    nodes: &mut Vec<Node>,
    items: &mut [u32],
    first: usize,
    boxes: &[Aabb],
    centroids: &[DVec3],
) {
    let bounds = items
        .iter()
        .fold(Aabb::EMPTY, |b, &i| b.union(boxes[i as usize]));
    let me = nodes.len();
    nodes.push(Node {
        bounds,
        index: first as u32,
        count: items.len() as u32,
    });
    if items.len() <= LEAF_SIZE {
        return;
    }
    let cb = Aabb::from_points(items.iter().map(|&i| centroids[i as usize]));
    let ext = cb.size();
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    if ext[axis] <= 0.0 {
        return; // all centroids coincide: keep one (large) leaf
    }
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
    });
    nodes[me].count = 0;
    let (left, right) = items.split_at_mut(mid);
    build_node(nodes, left, first, boxes, centroids);
    nodes[me].index = nodes.len() as u32;
    build_node(nodes, right, first + mid, boxes, centroids);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn sphere_query_equals_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let boxes: Vec<Aabb> = (0..3000)
            .map(|_| {
                let c = DVec3::new(
                    rng.gen_range(0.0..1.0),
                    rng.gen_range(0.0..0.5),
                    rng.gen_range(0.0..0.2),
                );
                let h = DVec3::new(
                    rng.gen_range(0.0..0.01),
                    rng.gen_range(0.0..0.01),
                    rng.gen_range(0.0..0.01),
                );
                Aabb {
                    min: c - h,
                    max: c + h,
                }
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let mut got = Vec::new();
        let mut total = 0;
        for _ in 0..2000 {
            let c = DVec3::new(
                rng.gen_range(-0.1..1.1),
                rng.gen_range(-0.1..0.6),
                rng.gen_range(-0.1..0.3),
            );
            let r = rng.gen_range(0.0..0.05);
            got.clear();
            bvh.query_sphere(c, r, |i| got.push(i));
            got.sort_unstable();
            let want: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&i| boxes[i as usize].touches_sphere(c, r))
                .collect();
            assert_eq!(got, want);
            total += want.len();
        }
        assert!(total > 2000, "queries should find something: {total}");
    }

    #[test]
    fn identical_centroids_and_empty_input() {
        let b = Aabb {
            min: DVec3::ZERO,
            max: DVec3::ONE,
        };
        let bvh = Bvh::build(&vec![b; 100]);
        let mut n = 0;
        bvh.query_sphere(DVec3::splat(0.5), 0.1, |_| n += 1);
        assert_eq!(n, 100);
        let empty = Bvh::build(&[]);
        empty.query_sphere(DVec3::ZERO, 1.0, |_| panic!("no items"));
    }
}

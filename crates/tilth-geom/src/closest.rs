//! Closest point of a point to a triangle, with the feature (face, edge, vertex) it lies on.
//!
//! Ericson, *Real-Time Collision Detection* (2005), §5.1.5 "Closest point on triangle to
//! point": the Voronoi regions of the three vertices and three edges are tested in turn with
//! dot products only, and the face region is what remains.

use glam::DVec3;

/// Where on a triangle a closest point lies. Edge `k` joins vertex `k` and vertex `(k + 1) % 3`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Feature {
    /// The interior of the triangle.
    Face,
    /// The interior of edge `k` (from vertex `k` to vertex `(k + 1) % 3`).
    Edge(u8),
    /// Vertex `k`.
    Vertex(u8),
}

impl Feature {
    /// 0 for a face, 1 for an edge, 2 for a vertex: lower is preferred when two contacts merge.
    pub fn rank(self) -> u8 {
        match self {
            Feature::Face => 0,
            Feature::Edge(_) => 1,
            Feature::Vertex(_) => 2,
        }
    }
}

/// Closest point of `p` on triangle `(a, b, c)` and the feature it lies on (Ericson §5.1.5).
///
/// Units are those of the inputs (m in tilth). The triangle must not be degenerate.
#[inline]
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, Feature::Face)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Closest point on segment [a, b] (independent textbook formula).
    fn seg(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
        let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        a + (b - a) * t
    }

    /// Brute force by enumeration: plane projection if inside (barycentric test), else the
    /// nearest of the three segment projections.
    fn brute(p: DVec3, t: [DVec3; 3]) -> f64 {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        let q = p - n * (p - t[0]).dot(n);
        let inside = (0..3).all(|k| {
            let (u, v) = (t[k], t[(k + 1) % 3]);
            (v - u).cross(q - u).dot(n) >= 0.0
        });
        if inside {
            return (p - q).length();
        }
        (0..3)
            .map(|k| (p - seg(p, t[k], t[(k + 1) % 3])).length())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn random_points_match_enumeration_and_feature_is_consistent() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut r = || {
            DVec3::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            )
        };
        let mut counts = [0usize; 3];
        for _ in 0..20000 {
            let t = [r(), r(), r()];
            if (t[1] - t[0]).cross(t[2] - t[0]).length() < 1e-3 {
                continue;
            }
            let p = r() * 2.0;
            let (q, f) = closest_point_on_triangle(p, t[0], t[1], t[2]);
            let d = (p - q).length();
            assert!(
                (d - brute(p, t)).abs() < 1e-12,
                "distance {d} vs {}",
                brute(p, t)
            );
            counts[f.rank() as usize] += 1;
            match f {
                Feature::Vertex(k) => assert_eq!(q, t[k as usize]),
                Feature::Edge(k) => {
                    let (u, v) = (t[k as usize], t[(k as usize + 1) % 3]);
                    // on the segment, and p - q perpendicular to it
                    assert!((u - q).cross(v - q).length() < 1e-12);
                    assert!((p - q).dot(v - u).abs() < 1e-12);
                }
                Feature::Face => {
                    let n = (t[1] - t[0]).cross(t[2] - t[0]);
                    assert!((p - q).cross(n).length() < 1e-12 * n.length().max(1.0));
                }
            }
        }
        // every region type was exercised
        assert!(counts.iter().all(|&c| c > 500), "{counts:?}");
    }
}

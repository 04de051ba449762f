//! The simulation box: bounds (m) and which axes are periodic.
//!
//! Along a periodic axis a particle leaving through one face re-enters through the other, and
//! two particles interact through the minimum image of their separation. Along a bounded axis
//! a particle outside `[lo, hi]` is an error (diagnosed by the world).

use crate::error::DemError;
use glam::DVec3;

/// An axis-aligned box with optional periodicity per axis.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Domain {
    /// Lower corner (m).
    pub lo: DVec3,
    /// Upper corner (m), `hi > lo` on every axis.
    pub hi: DVec3,
    /// `periodic[a]`: axis a (x, y, z) is periodic.
    pub periodic: [bool; 3],
}

impl Domain {
    /// A box from `lo` to `hi` (m); errors name the axis when `hi ≤ lo` or a bound is not finite.
    pub fn new(lo: DVec3, hi: DVec3, periodic: [bool; 3]) -> Result<Self, DemError> {
        for a in 0..3 {
            let name = ["x", "y", "z"][a];
            if !lo[a].is_finite() {
                return Err(DemError::out_of_range(
                    format!("domain.lo.{name}"),
                    lo[a],
                    "finite",
                ));
            }
            if !(hi[a].is_finite() && hi[a] > lo[a]) {
                return Err(DemError::out_of_range(
                    format!("domain.hi.{name}"),
                    hi[a],
                    format!("({}, ∞) (greater than domain.lo.{name})", lo[a]),
                ));
            }
        }
        Ok(Domain { lo, hi, periodic })
    }

    /// Edge lengths (m).
    pub fn lengths(&self) -> DVec3 {
        self.hi - self.lo
    }

    /// True when any axis is periodic.
    pub fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// Wraps `x` into `[lo, hi)` along the periodic axes; bounded axes are left alone.
    pub fn wrap(&self, mut x: DVec3) -> DVec3 {
        let len = self.lengths();
        for a in 0..3 {
            if self.periodic[a] {
                let mut u = (x[a] - self.lo[a]).rem_euclid(len[a]);
                // rem_euclid may round up to exactly len for tiny negative arguments.
                if u >= len[a] {
                    u = 0.0;
                }
                x[a] = self.lo[a] + u;
            }
        }
        x
    }

    /// Minimum image of a separation vector `d` (m) along the periodic axes.
    pub fn minimum_image(&self, mut d: DVec3) -> DVec3 {
        let len = self.lengths();
        for a in 0..3 {
            if self.periodic[a] {
                d[a] -= len[a] * (d[a] / len[a]).round();
            }
        }
        d
    }

    /// True when `x` lies inside the box along every bounded axis (periodic axes always pass).
    /// NaN coordinates are outside.
    pub fn contains(&self, x: DVec3) -> bool {
        (0..3).all(|a| self.periodic[a] || (x[a] >= self.lo[a] && x[a] <= self.hi[a]))
    }
}

//! Per-stage wall-clock timers of the step (ISSUE 13: "profile before you change").
//!
//! The engine times its own stages; a study adds the stages it runs around the engine
//! (sensors, output). Timing costs two `Instant::now()` reads per stage and step (≈ 50 ns),
//! far below a stage's cost at any useful size, so it is always on. Times are wall seconds.

use std::time::Instant;

/// Accumulated wall seconds per stage of [`crate::World::step`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageProfile {
    /// Kicks and drift (velocity Verlet streams), and the rolling clamp (s).
    pub integrate_s: f64,
    /// Neighbour rebuilds: wrap, sort, binning, particle and wall lists (s).
    pub neighbour_build_s: f64,
    /// Particle–tool candidate rebuilds (s).
    pub body_candidates_s: f64,
    /// Particle–particle forces, including the deterministic reduction (s).
    pub pair_forces_s: f64,
    /// Particle–tool forces and part loads (s).
    pub body_forces_s: f64,
    /// Particle–wall forces (s).
    pub walls_s: f64,
    /// Energy checks and other per-step bookkeeping (s).
    pub diagnostics_s: f64,
    /// Steps timed.
    pub steps: u64,
    /// Particle neighbour rebuilds in those steps.
    pub neighbour_builds: u64,
    /// Tool candidate rebuilds in those steps.
    pub body_candidate_builds: u64,
}

impl StageProfile {
    /// Sum of the stage times (s).
    pub fn total_s(&self) -> f64 {
        self.integrate_s
            + self.neighbour_build_s
            + self.body_candidates_s
            + self.pair_forces_s
            + self.body_forces_s
            + self.walls_s
            + self.diagnostics_s
    }

    /// Adds `other`'s seconds and counts (e.g. an earlier invocation of a resumed run).
    pub fn add(&mut self, other: &StageProfile) {
        self.integrate_s += other.integrate_s;
        self.neighbour_build_s += other.neighbour_build_s;
        self.body_candidates_s += other.body_candidates_s;
        self.pair_forces_s += other.pair_forces_s;
        self.body_forces_s += other.body_forces_s;
        self.walls_s += other.walls_s;
        self.diagnostics_s += other.diagnostics_s;
        self.steps += other.steps;
        self.neighbour_builds += other.neighbour_builds;
        self.body_candidate_builds += other.body_candidate_builds;
    }

    /// (name, seconds) of each stage, in step order.
    pub fn stages(&self) -> [(&'static str, f64); 7] {
        [
            ("integrate", self.integrate_s),
            ("neighbour build", self.neighbour_build_s),
            ("body candidates", self.body_candidates_s),
            ("pair forces", self.pair_forces_s),
            ("body forces", self.body_forces_s),
            ("walls", self.walls_s),
            ("diagnostics", self.diagnostics_s),
        ]
    }
}

/// A running stopwatch: `lap()` returns the seconds since the last lap (or the start).
pub(crate) struct Lap(Instant);

impl Lap {
    #[inline]
    pub fn start() -> Lap {
        Lap(Instant::now())
    }

    #[inline]
    pub fn lap(&mut self) -> f64 {
        let now = Instant::now();
        let s = now.duration_since(self.0).as_secs_f64();
        self.0 = now;
        s
    }
}

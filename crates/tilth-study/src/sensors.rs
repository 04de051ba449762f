//! Sensors (SPEC §5): what a run measures at each save time.

pub mod adhesion;

//! tilth-geom

//! tilth-dem

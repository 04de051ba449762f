//! tilth-plot

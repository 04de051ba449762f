//! Run outputs (SPEC §5): ParaView frames, time series, summaries, slabs — written atomically.

//! Batch experiments (being written).

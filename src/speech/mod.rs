//! speech advice (to be written).

pub mod cli;

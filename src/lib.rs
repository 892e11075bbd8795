//! apprentice: a learning robot cleans a table, taught by speech, gesture and keystroke advice.
//!
//! The modules follow the paper's Fig. 4: speech → confidence, gesture → confidence, fusion,
//! the learner, and the frontends that drive one session engine.

pub mod advice;
pub mod advisor;
pub mod bundled;
pub mod engine;
pub mod error;
pub mod evidence;
pub mod experiment;
pub mod fusion;
pub mod gesture;
pub mod io;
pub mod lab;
pub mod learn;
pub mod plot;
pub mod speech;
pub mod stats;
pub mod tui;
pub mod world;

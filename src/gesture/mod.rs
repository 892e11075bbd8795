//! Gesture advice (paper §IV-B, SPEC §4): skeleton recordings → per-frame features → two
//! hierarchical GWR networks → a label every 3 frames → the sliding window's label λV and
//! confidence γV, and an [`Advice`](crate::advice::Advice) when a gesture is recognised.
//!
//! - [`skeleton`]: frames and the native CSV format; [`import`]: MediaPipe and MSRC-12 files;
//! - [`features`]: the paper's motion descriptors; [`gwr`]: the GWR network;
//! - [`hierarchy`]: the two layers (eq. 1); [`window`]: the sliding window and streaming;
//! - [`model`]: saving, loading, classifying files; [`synth`]: the gesture synthesiser;
//! - [`eval`]: the confusion matrix (Fig. 7b).

pub mod augment;
pub mod emission;
pub mod eval;
pub mod features;
pub mod gwr;
pub mod hierarchy;
pub mod import;
pub mod live;
pub mod model;
pub mod performer;
mod search;
pub mod skeleton;
pub mod synth;
pub mod window;

use std::path::PathBuf;

pub use model::{GestureModel, GestureResult, StreamClassifier, TrainOptions};
pub use skeleton::{Frame, Recording};
pub use window::{StreamState, WindowOutput};

use crate::error::InputError;

/// What can go wrong in the gesture channel.
#[derive(Debug, thiserror::Error)]
pub enum GestureError {
    /// A malformed or unreadable input file.
    // The input error is the source (not `transparent`), so the exit-code walk finds it.
    #[error("{0}")]
    Input(#[from] InputError),
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("no training data: expected labelled gesture recordings of at least 9 frames")]
    NoTrainingData,
    /// A model that loading would refuse is not written.
    #[error("{}: not saved: the model could not be loaded back ({reason})", path.display())]
    Unloadable { path: PathBuf, reason: String },
}

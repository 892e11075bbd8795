//! The laboratory: what we use to measure and tune the product, apart from the path a
//! trainer's utterance takes. The speech channel's evaluation over labelled recordings, its
//! ROC curves, a 1-best recogniser's stored transcripts, and the sweeps that chose the
//! speech parameters (docs/speech.md).

pub mod pair;
pub mod roc;
pub mod speech_eval;
pub mod sweeps;
pub mod transcripts;

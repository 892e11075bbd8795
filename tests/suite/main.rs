//! The integration tests: one binary, so that cargo links it once and its tests run side by
//! side (the virtual microphone's and the terminal's, which mostly wait, beside the ones that
//! compute). Each module is one part of the product as a user meets it; run one part with
//! `cargo test --test suite MODULE::`. The soak test (tests/soak.rs) is a binary of its own: it
//! measures its process's memory.

mod cli;
mod docs;
mod experiment;
mod fusion;
mod fuzz;
mod gesture;
mod gesture_stream;
mod journal;
mod library_quiet;
mod reliability;
mod speech_cli;
mod speech_golden;
mod speech_mic;
mod speech_transcripts;
mod sweeps;
mod tui;
mod whisper_local;
mod whisper_server;

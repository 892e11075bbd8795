//! `apprentice train`: the trainer screen.

use std::path::PathBuf;

use super::engine::JournalArgs;
use super::params::{ChannelArgs, ParamArgs};
use apprentice::engine::journal::Existing;
use apprentice::gesture::live::StreamAddr;
use apprentice::tui::ScreenOptions;

/// Teach the robot interactively in the terminal.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// Seed of the session
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Session journal (default: sessions/train-<seed>.journal.jsonl, or
    /// train-<seed>-2.journal.jsonl, … if taken: a new file)
    #[arg(long)]
    pub journal: Option<PathBuf>,
    #[command(flatten)]
    pub journal_options: JournalArgs,
    /// Start from this saved Q-table (o loads it again, s saves to it)
    #[arg(long)]
    pub qtable: Option<PathBuf>,
    #[command(flatten)]
    pub channels: ChannelArgs,
    /// Gesture files replayed with f, in turn (default: the bundled continuous session and test repetitions)
    #[arg(long)]
    pub gestures: Vec<PathBuf>,
    /// Listen for a live skeleton stream: a FIFO path or tcp://127.0.0.1:PORT (JSONL frames, native or MediaPipe)
    #[arg(long, value_name = "ADDR")]
    pub gesture_stream: Option<StreamAddr>,
    /// Recordings said with w, in turn (default: those of the bundled manifest)
    #[arg(long)]
    pub wavs: Vec<PathBuf>,
    #[command(flatten)]
    pub params: ParamArgs,
}

pub fn train(args: TrainArgs) -> anyhow::Result<()> {
    let journal = apprentice::tui::train(ScreenOptions {
        seed: args.seed,
        params: args.params.params()?,
        journal: args.journal,
        journal_options: args.journal_options.options(Existing::Refuse),
        qtable: args.qtable,
        channels: args.channels.options()?,
        gestures: args.gestures,
        gesture_stream: args.gesture_stream,
        wavs: args.wavs,
    })?;
    outln!("journal: {}", journal.display());
    Ok(())
}

//! `apprentice train`: the trainer screen.

use std::path::PathBuf;

use super::params::{ChannelArgs, ParamArgs};
use apprentice::tui::ScreenOptions;

/// Teach the robot interactively in the terminal.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// Seed of the session
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Session journal (default: sessions/session-<seed>-<n>.jsonl, a new file)
    #[arg(long)]
    pub journal: Option<PathBuf>,
    /// Replace an existing journal (without it, an existing file is refused)
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub channels: ChannelArgs,
    /// Gesture files replayed with f, in turn (default: the bundled continuous session and test repetitions)
    #[arg(long)]
    pub gestures: Vec<PathBuf>,
    /// Recordings said with w, in turn (default: those of the bundled manifest)
    #[arg(long)]
    pub wavs: Vec<PathBuf>,
    #[command(flatten)]
    pub params: ParamArgs,
}

pub fn train(args: TrainArgs) -> anyhow::Result<()> {
    apprentice::tui::train(ScreenOptions {
        seed: args.seed,
        params: args.params.params()?,
        journal: args.journal,
        force: args.force,
        channels: args.channels.options(),
        gestures: args.gestures,
        wavs: args.wavs,
    })
}

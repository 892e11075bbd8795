//! Command-line entry points of the speech channel.

/// Recognise WAV files: N-best, matched sentence, label and confidence.
#[derive(Debug, clap::Args)]
pub struct RecognizeArgs {
    /// WAV files (any format hound reads).
    #[arg(required = true)]
    pub files: Vec<std::path::PathBuf>,
}

pub fn recognize(_args: RecognizeArgs) -> anyhow::Result<()> {
    anyhow::bail!("speech recognition is not built yet")
}

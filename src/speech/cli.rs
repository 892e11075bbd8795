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

/// Capture one utterance from the default input device.
#[derive(Debug, clap::Args)]
pub struct ListenArgs {}

pub fn listen(_args: ListenArgs) -> anyhow::Result<()> {
    anyhow::bail!("microphone capture is not built yet")
}

/// Evaluate the speech channel over the recordings.
#[derive(Debug, clap::Args)]
pub struct SpeechEvalArgs {}

pub fn speech_eval(_args: SpeechEvalArgs) -> anyhow::Result<()> {
    anyhow::bail!("speech evaluation is not built yet")
}

//! Command-line entry points of the gesture channel.

/// Gesture files: synthesise, train, classify.
#[derive(Debug, clap::Args)]
pub struct GestureArgs {}

pub fn gesture(_args: GestureArgs) -> anyhow::Result<()> {
    anyhow::bail!("gesture recognition is not built yet")
}

/// Evaluate the gesture channel over the test recordings.
#[derive(Debug, clap::Args)]
pub struct GestureEvalArgs {}

pub fn gesture_eval(_args: GestureEvalArgs) -> anyhow::Result<()> {
    anyhow::bail!("gesture evaluation is not built yet")
}

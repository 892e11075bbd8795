//! Command-line entry points of multimodal fusion.

/// Fuse a speech and a gesture result, or train and evaluate the fusion neuron.
#[derive(Debug, clap::Args)]
pub struct FuseArgs {}

pub fn fuse(_args: FuseArgs) -> anyhow::Result<()> {
    anyhow::bail!("fusion is not built yet")
}

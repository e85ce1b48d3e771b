//! `cosim torques`: placeholder, filled in below.

/// Arguments of `cosim torques`.
#[derive(Debug, clap::Args)]
pub struct TorquesArgs {}

/// Runs `cosim torques`.
pub fn run(_args: TorquesArgs) -> anyhow::Result<()> {
    anyhow::bail!("not yet")
}

//! `cosim config`: print the default config (or the effective one) as TOML.

use super::study_args::StudyArgs;
use clap::Args;

/// `cosim config` arguments: the same flags as `cosim run`; prints the config they give.
#[derive(Debug, Clone, Args)]
pub struct ConfigArgs {
    #[command(flatten)]
    study: StudyArgs,
}

/// Prints the effective config as TOML.
pub fn run(args: ConfigArgs) -> anyhow::Result<()> {
    print!("{}", args.study.to_config()?.to_toml());
    Ok(())
}

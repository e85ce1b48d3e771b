//! `cosim config`: print the default config (or the effective one) as TOML.

use super::study_args::StudyArgs;
use clap::Args;

/// `cosim config` arguments: the same flags as `cosim run`; prints the config they give.
#[derive(Debug, Clone, Args)]
pub struct ConfigArgs {
    /// The study: preset, config file, flags.
    #[command(flatten)]
    pub study: StudyArgs,
}

/// Prints the effective config as TOML (and on stderr, for a model file's study without
/// `study.gravity`, the gravity it takes, which the TOML leaves out).
pub fn run(args: ConfigArgs) -> anyhow::Result<()> {
    let config = args.study.to_config()?;
    if let Some(note) = config.study.gravity_note() {
        eprintln!("note: {note}");
    }
    print!("{}", config.to_toml());
    Ok(())
}

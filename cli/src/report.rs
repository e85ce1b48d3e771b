//! `cosim report DIR`: rebuild a run's figures and `report.md` from the files in DIR.

use clap::Args;
use std::path::PathBuf;

/// `cosim report` arguments.
#[derive(Debug, Clone, Args)]
pub struct ReportArgs {
    /// The output directory of a `cosim run` (holding its result.json and trace files).
    #[arg(value_name = "DIR")]
    dir: PathBuf,
}

/// Rebuilds the report and says where it is.
pub fn run(args: ReportArgs) -> anyhow::Result<()> {
    let path = cosim_report::rebuild(&args.dir)?;
    println!("wrote {}", path.display());
    Ok(())
}

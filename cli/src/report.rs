//! `cosim report DIR`: rebuild a run's figures and `report.md` from the files in DIR.

use clap::Args;
use std::path::PathBuf;

/// `cosim report` arguments.
#[derive(Debug, Clone, Args)]
pub struct ReportArgs {
    /// The output directory of a `cosim run` (holding its result.json and trace files).
    #[arg(value_name = "DIR")]
    dir: PathBuf,
    /// Which front point is B: `middle` (the point nearest to the midpoint of A and C,
    /// the paper's reading) or `knee` (the swarm's knee, result.json's `best`).
    #[arg(long, value_name = "middle|knee", default_value = "middle", value_parser = point_b)]
    point_b: cosim_report::points::PointB,
}

fn point_b(text: &str) -> Result<cosim_report::points::PointB, String> {
    match text {
        "middle" => Ok(cosim_report::points::PointB::Middle),
        "knee" => Ok(cosim_report::points::PointB::Knee),
        other => Err(format!(
            "`{other}` is not a choice of B: give middle or knee"
        )),
    }
}

/// Rebuilds the report and says where it is.
pub fn run(args: ReportArgs) -> anyhow::Result<()> {
    let path = cosim_report::rebuild_with(&args.dir, args.point_b)?;
    println!("wrote {}", path.display());
    Ok(())
}

//! `cosim fk`, `cosim ik` and `cosim trajectory`: kinematics on the command line.

use cosim_plant::model::ArmModel;
use std::path::Path;

/// The model named by `--model` (TOML, or URDF if the name ends in `.urdf`), or the
/// built-in paper-6dof arm.
pub fn load_model(path: Option<&Path>) -> anyhow::Result<ArmModel> {
    match path {
        None => Ok(ArmModel::paper_6dof()),
        Some(p) => anyhow::bail!("model files are not supported yet: {}", p.display()),
    }
}

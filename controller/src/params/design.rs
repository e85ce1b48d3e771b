//! A fuzzy PID's every parameter, decoded: the FIS, scale factors and base gains.

use super::ParamsError;
use crate::fuzzy::SevenTermFis;
use crate::fuzzy_pid::{FuzzyPid, ScaleFactors};
use crate::pid::PidGains;
use serde::{Deserialize, Serialize};

/// Every parameter of a fuzzy PID for `dof` joints, decoded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FuzzyPidDesign {
    /// The FIS: placement, consequents, weights.
    pub fis: SevenTermFis,
    /// Scale factors per joint.
    pub scales: Vec<ScaleFactors>,
    /// Base gains per joint.
    pub base: Vec<PidGains>,
}

impl FuzzyPidDesign {
    /// The paper's FIS (Table 2), unit scale factors and the given base gains per joint.
    pub fn with_base_gains(base: Vec<PidGains>) -> Self {
        FuzzyPidDesign {
            fis: SevenTermFis::default(),
            scales: vec![ScaleFactors::default(); base.len()],
            base,
        }
    }

    /// Builds the controller.
    pub fn build(&self) -> Result<FuzzyPid, ParamsError> {
        let fis = self.fis.build()?;
        Ok(FuzzyPid::new(&fis, self.scales.clone(), self.base.clone())?)
    }
}

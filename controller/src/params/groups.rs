//! Which parameter groups of the fuzzy PID the optimiser moves.

use serde::{Deserialize, Serialize};

/// Which parameter groups the optimiser moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ParamGroups {
    /// The five scale factors `ke, kec, kup, kui, kud`. Default true.
    pub scales: bool,
    /// The 49 rule weights. Default true.
    pub weights: bool,
    /// Membership-function placement (Table 6). Default true.
    pub placement: bool,
    /// The 147 rule consequents (Tables 7-9). Default true.
    pub consequents: bool,
    /// Base gains `Kp0, Ki0, Kd0` per joint. Default true.
    pub base_gains: bool,
}

impl ParamGroups {
    /// Every group free.
    pub const ALL: ParamGroups = ParamGroups {
        scales: true,
        weights: true,
        placement: true,
        consequents: true,
        base_gains: true,
    };
    /// What §2.4.2 names: scale factors and rule weights.
    pub const PAPER_MINIMAL: ParamGroups = ParamGroups {
        scales: true,
        weights: true,
        placement: false,
        consequents: false,
        base_gains: false,
    };
}

impl Default for ParamGroups {
    fn default() -> Self {
        ParamGroups::ALL
    }
}

//! A parameter vector with its layout: the JSON file `cosim fuzzy export` reads.

use super::{FuzzyPidLayout, ParamGroups, ParamsError};
use serde::{Deserialize, Serialize};

/// A parameter vector with its layout: the JSON file `cosim fuzzy export` reads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamsFile {
    /// The layout; when absent, readers assume [`FuzzyPidLayout::new`] with every group
    /// free and `dof` from the vector's length (`221 + 3 dof`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<FuzzyPidLayout>,
    /// The parameter vector.
    pub params: Vec<f64>,
}

impl ParamsFile {
    /// The layout, or the default one inferred from the vector's length.
    pub fn layout(&self) -> Result<FuzzyPidLayout, ParamsError> {
        if let Some(l) = &self.layout {
            return Ok(l.clone());
        }
        let n = self.params.len();
        if n > 221 && (n - 221).is_multiple_of(3) {
            Ok(FuzzyPidLayout::new((n - 221) / 3, ParamGroups::ALL))
        } else {
            Err(ParamsError::BadLayout(format!(
                "no `layout` given and {n} parameters is not 221 + 3 dof (the all-groups layout); \
                 give a `layout` object, or export from the run's result.json, which carries it"
            )))
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_params_file_without_layout_infers_the_default() {
        let l = FuzzyPidLayout::new(6, ParamGroups::ALL);
        let f = ParamsFile {
            layout: None,
            params: l.encode(&l.fixed).expect("encodes"),
        };
        assert_eq!(f.layout().expect("inferred"), l);
        assert!(ParamsFile {
            layout: None,
            params: vec![0.0; 10]
        }
        .layout()
        .is_err());
    }
}

//! Mamdani fuzzy inference, general enough to be a library, and the paper's FIS.
//!
//! # Tour
//! - [`MembershipFn`]: Gaussian, triangular and trapezoidal membership functions.
//! - [`Fis`]: a validated description (variables with a universe, [`Term`]s, weighted
//!   [`Rule`]s). AND = min, implication = min scaled by the rule weight, aggregation =
//!   max, centroid defuzzification; inputs are clipped to their universe.
//! - [`CompiledFis`]: the FIS flattened for fast, allocation-free inference, with the
//!   centroid computed **exactly** (closed-form area and moment of the piecewise-linear
//!   aggregate; output terms must be triangles or trapezoids, Gaussian outputs are
//!   rejected). If no rule fires an output is its universe's midpoint.
//! - [`SevenTermFis`] / [`default_fis`]: the paper's §2.3.2 FIS (Table 2) and the family
//!   the optimiser tunes (Table 6 placement, Tables 7-9 consequents, rule weights).
//! - [`FisFile`]: the TOML file format ([`load_fis`], [`save_fis`]).
//!
//! ```
//! use cosim_controller::fuzzy::default_fis;
//! let engine = default_fis().compile();
//! let [dkp, dki, dkd] = engine.infer_array::<2, 3>([0.0, 0.0]);
//! assert!(dkp.is_finite() && dki.is_finite() && dkd.is_finite());
//! ```

mod centroid;
mod default_fis;
mod file;
mod fis;
mod grid;
mod inference;
mod membership;
#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::needless_range_loop)]
mod tests;

pub use default_fis::{
    default_fis, Placement, RuleTable, SevenTermFis, INPUT_NAMES, OUTPUT_NAMES, TABLE_2, TERM_NAMES,
};
pub use file::{
    load_fis, parse_fis, save_fis, to_toml, FisFile, FisFileError, RuleSpec, Shape, TermSpec,
    VarSpec, FORMAT_VERSION,
};
pub use fis::{Fis, FisError, Rule, Term, Variable, MAX_INPUTS, MAX_OUTPUTS, MAX_TERMS};
pub use inference::CompiledFis;
pub use membership::{MembershipError, MembershipFn};

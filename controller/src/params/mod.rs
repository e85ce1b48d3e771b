//! The fuzzy PID's parameter vector for the optimiser: layout, bounds, decode, encode.
//!
//! The submodules, one concern each: `groups` (which groups are free), `bounds`
//! (their search bounds), `design` (a decoded fuzzy PID), `layout` (the vector's
//! layout, length and entry names), `vertices` (the two encodings of the vertices),
//! `codec` (decode and encode), `file` (a vector
//! with its layout, as written to JSON) and `error`.
//!
//! # Layout, version 1 ([`LAYOUT_VERSION`])
//! The vector is the concatenation of the *free* groups, in this order (a group that is
//! not free takes its values from the layout's [`FuzzyPidDesign`] `fixed`):
//!
//! | group | count | entries | bounds (defaults, [`ParamBounds`]) |
//! |---|---|---|---|
//! | [`scales`](ParamGroups::scales) | 5 (or 5 x dof if `per_joint_scales`, joint-major) | `ke, kec, kup, kui, kud` | `ke, kec` [0, 100], `kup` [0, 200], `kui` [0, 100], `kud` [0, 20] |
//! | [`weights`](ParamGroups::weights) | 49 | rule weight, rows e NB..PB, columns ec NB..PB | [0, 1] |
//! | [`placement`](ParamGroups::placement) | 20 | per variable e, ec, dKp, dKi, dKd: `D, u1, u2, u3` | `D` [0.5, 10], `u` [0, 1] (free vertices [0, 1.25]) |
//! | [`consequents`](ParamGroups::consequents) | 147 | per rule (e-major, then ec), per output dKp, dKi, dKd | [0, 7) |
//! | [`base_gains`](ParamGroups::base_gains) | 3 x dof | per joint `Kp0, Ki0, Kd0` | `Kp0` [0, 1000], `Ki0` [0, 500], `Kd0` [0, 100] |
//!
//! Decoding (every vector inside the bounds is a valid controller; values outside are
//! clamped into them, NaN is an error):
//! - **placement** (Table 6): `D` is the domain, universe `[-D, D]`; NS, NM, NB mirror
//!   PS, PM, PB, Z is at 0; the vertices of PS, PM, PB follow the layout's
//!   [`Vertices`]:
//!   - *sorted* (the default): the three `u` are sorted, `s1 <= s2 <= s3`, and
//!     `X_k = D (k g + (1 - 3 g) s_k)`, `g` = [`MIN_GAP`], so `0 < X1 < X2 < X3 <= D`
//!     with gaps of at least `g D`;
//!   - *free*: `X_k = u_k D`, unsorted and up to `1.25 D`, kept at least
//!     [`FREE_MIN_GAP`](vertices::FREE_MIN_GAP) `D` above 0 and apart: every
//!     placement of the paper's Table 6 is one of these;
//! - **consequents** (Tables 7-9): `floor(x)` clamped to 0..=6 is the term NB..PB, so a
//!   continuous swarm moves a consequent by moving across integer boundaries; encoding
//!   writes `term + 0.5`;
//! - everything else is used as is.
//!
//! With all groups free and shared scale factors the length is `221 + 3 dof`.

mod bounds;
mod codec;
mod design;
mod error;
mod file;
mod groups;
mod layout;
mod text;
pub mod vertices;

pub use bounds::ParamBounds;
pub use design::FuzzyPidDesign;
pub use error::ParamsError;
pub use file::ParamsFile;
pub use groups::ParamGroups;
pub use layout::FuzzyPidLayout;
pub use text::design_report;
pub use vertices::Vertices;

/// The version of the layout described in this module.
pub const LAYOUT_VERSION: u32 = 1;

/// Minimum gap between decoded vertex positions, as a fraction of the domain.
pub const MIN_GAP: f64 = 0.02;

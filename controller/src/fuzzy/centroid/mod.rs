//! The exact centroid of an aggregate of clipped piecewise-linear output terms.
//!
//! After min-implication each triangular or trapezoidal output term `k` becomes
//! `min(alpha_k, mu_k(x))`, and max-aggregation gives `H(x) = max_k min(alpha_k, mu_k(x))`.
//! At compile time the output universe is cut at every corner point of every term into
//! *elementary intervals*; on each, every term is one straight line `v0 + s t`
//! (`t = (x - x0) / w` in `[0, 1]`). At run time `H` on an interval is the upper envelope
//! of clipped lines, itself piecewise linear, so its area `∫H dx` and first moment
//! `∫x H dx` have closed forms:
//!
//! - **Pair** intervals (the usual case: one term falling from 1 to 0, its neighbour
//!   rising from 0 to 1, as in a fuzzy partition of triangles) use a branch-free closed
//!   form: `H = min(a, 1 - t) + min(b, t) - min(a, b, 1/2, t, 1 - t)`, three clipped
//!   shapes with polynomial area and moment (see `pair`).
//! - **Cut pair** intervals (a free placement's edge: a pair cut by the universe's edge,
//!   so the two lines still sum to 1 but span only part of `[0, 1]`) use the same three
//!   shapes integrated over the covered part `[t0, t1]` of the full pair's parameter
//!   (see `cut_pair`).
//! - **General** intervals collect every point where `H` can bend (each line meeting its
//!   clip level, each pair of lines crossing, each line meeting another's clip level),
//!   sort them, and integrate `H` exactly between consecutive ones (it is linear there).
//!
//! No sampling is involved: the result is exact up to floating-point rounding.
//!
//! Here: the plan's types. Building it is in `plan`, the closed forms in `shapes` and
//! `general`, chains in `chain`, and the run-time integration in `evaluate` (one
//! inference) and `lanes` (several at once, each bit-identical to one).

mod chain;
mod evaluate;
mod general;
mod lanes;
mod plan;
mod shapes;
#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::needless_range_loop)]
mod tests;

use super::fis::MAX_TERMS;
use chain::Chain;

/// One term's straight line on an elementary interval: `v0 + s t`, `t` in `[0, 1]`.
#[derive(Clone, Copy, Debug)]
struct Piece {
    term: u16,
    v0: f64,
    s: f64,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    /// Term `down` falls 1 -> 0 and term `up` rises 0 -> 1 across the interval.
    Pair { down: u16, up: u16 },
    /// One term alone, `H = min(alpha[slot], v0 + s t)` (the partial end intervals of a
    /// tuned partition, between its outermost vertex and the universe's edge). `slot` is
    /// the term, or its chain position when the plan is a chain.
    Single { slot: u16, v0: f64, s: f64 },
    /// Term `down` falls and term `up` rises, summing to 1, over the part `[t0, t1]` of a
    /// full pair's parameter (`down = 1 - t`, `up = t`).
    CutPair {
        down: u16,
        up: u16,
        t0: f64,
        t1: f64,
    },
    /// Pieces `start..end` of the plan's piece list.
    General { start: u32, end: u32 },
}

#[derive(Clone, Copy, Debug)]
struct Interval {
    x0: f64,
    w: f64,
    kind: Kind,
}

/// The compiled integration plan of one output variable.
#[derive(Clone, Debug)]
pub(crate) struct OutputPlan {
    /// Universe midpoint: the output when nothing fires.
    pub(crate) mid: f64,
    lo: f64,
    hi: f64,
    /// Pair intervals as parallel arrays for a tight two-lane loop, padded to an even
    /// length with `w = 0` entries (which add exactly 0): left end, width, falling and
    /// rising term.
    pair_x0: Vec<f64>,
    pair_w: Vec<f64>,
    pair_down: Vec<u8>,
    pair_up: Vec<u8>,
    /// The intervals not in the pair arrays: singles, cut pairs and general ones.
    intervals: Vec<Interval>,
    pieces: Vec<Piece>,
    /// Set if the output is a *chain* (see [`Chain`]); then `pair_*` are unused, and
    /// `intervals` holds only singles.
    chain: Option<Chain>,
    /// Position `p` of the clip levels given to [`centroid_ordered`](Self::centroid_ordered)
    /// is term `order[p]`: the chain order for a chain, else the term order.
    order: Vec<u8>,
}

/// Length of the clip-level array of [`OutputPlan::centroid_ordered`] (room for a chain's
/// `n + 1` levels with `n` padded to even).
pub(crate) const ALPHA_LEN: usize = MAX_TERMS + 2;

/// Clip levels of `W` independent inferences on one output, position-major:
/// `alpha[p][l]` is position `p`'s level in inference (lane) `l`.
pub(crate) type AlphaLanes<const W: usize> = [[f64; W]; ALPHA_LEN];

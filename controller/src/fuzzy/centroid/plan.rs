//! Building an output's plan: the universe cut at every corner of every term into
//! elementary intervals, each classified (pair, single, cut pair or general), the pairs
//! laid out for the two-lane loop, and a chain recognised where the pairs form one.

use super::chain::Chain;
use super::{Interval, Kind, OutputPlan, Piece};
use crate::fuzzy::fis::Variable;

impl OutputPlan {
    /// Builds the plan of a validated output variable (all terms piecewise linear).
    pub(crate) fn new(var: &Variable) -> Self {
        let (lo, hi) = (var.min, var.max);
        let shapes = term_shapes(var);
        let cuts = corner_cuts(lo, hi, &shapes);
        let (mut intervals, pieces) = elementary_intervals(&cuts, &shapes);
        let (pair_x0, pair_w, pair_down, pair_up) = pair_arrays(&intervals);
        // Single intervals add on their own, so a chain is judged on the pairs alone.
        let pairs: Vec<Interval> = intervals
            .iter()
            .filter(|iv| matches!(iv.kind, Kind::Pair { .. }))
            .copied()
            .collect();
        let chain_order = chain_order(&intervals, &pairs, var.terms.len());
        let chain = chain_order
            .as_ref()
            .map(|_| Chain::new(&pairs, var.terms.len()));
        intervals.retain(|iv| !matches!(iv.kind, Kind::Pair { .. }));
        if let Some(order) = &chain_order {
            address_singles_by_position(&mut intervals, order);
        }
        let order = chain_order.unwrap_or_else(|| (0..var.terms.len() as u8).collect());
        OutputPlan {
            chain,
            order,
            mid: var.midpoint(),
            lo,
            hi,
            pair_x0,
            pair_w,
            pair_down,
            pair_up,
            intervals,
            pieces,
        }
    }
}

/// Each term's corners `[a, b, c, d]` (a term without corners spans the whole universe).
fn term_shapes(var: &Variable) -> Vec<[f64; 4]> {
    let (lo, hi) = (var.min, var.max);
    var.terms
        .iter()
        .map(|t| t.mf.vertices().unwrap_or([lo, lo, hi, hi]))
        .collect()
}

/// The cuts of the universe `[lo, hi]` into elementary intervals: its ends and every
/// corner of every term strictly inside it, sorted, without repeats.
fn corner_cuts(lo: f64, hi: f64, shapes: &[[f64; 4]]) -> Vec<f64> {
    let mut cuts = vec![lo, hi];
    for v in shapes {
        cuts.extend(v.iter().copied().filter(|&x| x > lo && x < hi));
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts
}

/// The elementary intervals between consecutive `cuts` on which some term is nonzero,
/// each classified ([`classify`]), and the pieces of the general ones (the other
/// intervals keep none).
fn elementary_intervals(cuts: &[f64], shapes: &[[f64; 4]]) -> (Vec<Interval>, Vec<Piece>) {
    let mut intervals = Vec::new();
    let mut pieces = Vec::new();
    for win in cuts.windows(2) {
        let (x0, x1) = (win[0], win[1]);
        let w = x1 - x0;
        if w <= 0.0 {
            continue;
        }
        let start = pieces.len();
        push_pieces(shapes, x0, x1, &mut pieces);
        let Some(kind) = classify(&pieces[start..], start) else {
            continue;
        };
        if !matches!(kind, Kind::General { .. }) {
            pieces.truncate(start);
        }
        intervals.push(Interval { x0, w, kind });
    }
    (intervals, pieces)
}

/// Pushes the straight line of every term that is nonzero somewhere on `[x0, x1]`.
fn push_pieces(shapes: &[[f64; 4]], x0: f64, x1: f64, pieces: &mut Vec<Piece>) {
    for (k, v) in shapes.iter().enumerate() {
        let v0 = right_limit(*v, x0);
        let v1 = left_limit(*v, x1);
        if v0 > 0.0 || v1 > 0.0 {
            pieces.push(Piece {
                term: k as u16,
                v0,
                s: v1 - v0,
            });
        }
    }
}

/// The kind of an interval whose lines are `mine`, the pieces from `start` on: `None`
/// if no term is nonzero on it, a single line, a pair, a cut pair, or else general.
fn classify(mine: &[Piece], start: usize) -> Option<Kind> {
    let cut = match mine {
        [p, q] => cut_pair_of(p, q),
        _ => None,
    };
    let kind = match mine {
        [] => return None,
        [p] => Kind::Single {
            slot: p.term,
            v0: p.v0,
            s: p.s,
        },
        [p, q] if p.v0 == 1.0 && p.s == -1.0 && q.v0 == 0.0 && q.s == 1.0 => Kind::Pair {
            down: p.term,
            up: q.term,
        },
        [p, q] if q.v0 == 1.0 && q.s == -1.0 && p.v0 == 0.0 && p.s == 1.0 => Kind::Pair {
            down: q.term,
            up: p.term,
        },
        _ => match cut {
            Some((down, up, t0, t1)) => Kind::CutPair { down, up, t0, t1 },
            None => Kind::General {
                start: start as u32,
                end: (start + mine.len()) as u32,
            },
        },
    };
    Some(kind)
}

/// The pair intervals as the plan's parallel arrays (left end, width, falling and rising
/// term), padded to an even length with a `w = 0` entry.
fn pair_arrays(intervals: &[Interval]) -> (Vec<f64>, Vec<f64>, Vec<u8>, Vec<u8>) {
    let (mut pair_x0, mut pair_w, mut pair_down, mut pair_up) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for iv in intervals {
        if let Kind::Pair { down, up } = iv.kind {
            pair_x0.push(iv.x0);
            pair_w.push(iv.w);
            pair_down.push(down as u8);
            pair_up.push(up as u8);
        }
    }
    if pair_w.len() % 2 == 1 {
        pair_x0.push(0.0);
        pair_w.push(0.0);
        pair_down.push(0);
        pair_up.push(0);
    }
    (pair_x0, pair_w, pair_down, pair_up)
}

/// Readdresses the single intervals of a chain plan by chain position instead of term: a
/// chain's clip levels come in chain order `order`.
fn address_singles_by_position(intervals: &mut [Interval], order: &[u8]) {
    for iv in intervals {
        if let Kind::Single { slot, .. } = &mut iv.kind {
            if let Some(p) = order.iter().position(|&t| t as u16 == *slot) {
                *slot = p as u16;
            }
        }
    }
}

/// Value of the piecewise-linear shape `[a, b, c, d]` just right of `x`.
fn right_limit(v: [f64; 4], x: f64) -> f64 {
    let [a, b, c, d] = v;
    if x < a {
        0.0
    } else if x < b {
        (x - a) / (b - a)
    } else if x < c {
        1.0
    } else if x < d {
        (d - x) / (d - c)
    } else {
        0.0
    }
}

/// Value of the piecewise-linear shape `[a, b, c, d]` just left of `x`.
fn left_limit(v: [f64; 4], x: f64) -> f64 {
    let [a, b, c, d] = v;
    if x <= a {
        0.0
    } else if x <= b {
        (x - a) / (b - a)
    } else if x <= c {
        1.0
    } else if x <= d {
        (d - x) / (d - c)
    } else {
        0.0
    }
}

/// The chain order of the terms if the intervals (all of the output's, in order) form a
/// chain (see [`Chain`]).
///
/// `pairs` are the pair intervals of `intervals`; every other interval must be a single.
fn chain_order(intervals: &[Interval], pairs: &[Interval], n_terms: usize) -> Option<Vec<u8>> {
    if intervals
        .iter()
        .any(|iv| matches!(iv.kind, Kind::General { .. } | Kind::CutPair { .. }))
    {
        return None;
    }
    let mut order: Vec<u8> = Vec::new();
    for iv in pairs {
        let Kind::Pair { down, up } = iv.kind else {
            return None;
        };
        match order.last() {
            None => order.push(down as u8),
            Some(&last) if last as u16 == down => {}
            Some(_) => return None,
        }
        order.push(up as u8);
    }
    let mut seen = vec![false; n_terms];
    for &t in &order {
        if std::mem::replace(&mut seen[t as usize], true) {
            return None;
        }
    }
    (order.len() == n_terms).then_some(order)
}

/// The cut pair two lines form, if they do: one falling, one rising, summing to 1 (to
/// rounding), covering `[t0, t1]` of a full pair's parameter with `t1 - t0 >= 1/64` (a
/// narrower cover would lose digits in `cut_pair`'s differences; it stays general).
pub(super) fn cut_pair_of(p: &Piece, q: &Piece) -> Option<(u16, u16, f64, f64)> {
    const TOL: f64 = 1e-12;
    let (down, up) = if p.s < 0.0 && q.s > 0.0 {
        (p, q)
    } else if q.s < 0.0 && p.s > 0.0 {
        (q, p)
    } else {
        return None;
    };
    let (t0, t1) = (up.v0, up.v0 + up.s);
    let sums_to_one = (down.v0 + up.v0 - 1.0).abs() <= TOL && (down.s + up.s).abs() <= TOL;
    (sums_to_one && t0 >= -TOL && t1 <= 1.0 + TOL && t1 - t0 >= 1.0 / 64.0)
        .then(|| (down.term, up.term, t0.max(0.0), t1.min(1.0)))
}

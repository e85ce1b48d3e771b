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
//!   rising from 0 to 1, as in a fuzzy partition of triangles) use a branch-light closed
//!   form: `H = min(a, 1 - t)` left of the crossing `t*` and `min(b, t)` right of it, with
//!   `t* = a` if `a <= min(b, 1/2)`, `1 - b` if `b <= min(a, 1/2)`, else `1/2`.
//! - **General** intervals collect every point where `H` can bend (each line meeting its
//!   clip level, each pair of lines crossing, each line meeting another's clip level),
//!   sort them, and integrate `H` exactly between consecutive ones (it is linear there).
//!
//! No sampling is involved: the result is exact up to floating-point rounding.

use super::fis::{Variable, MAX_TERMS};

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
    /// Pair intervals, flattened for a tight loop: (x0, w, down term, up term).
    pairs: Vec<(f64, f64, u16, u16)>,
    /// General intervals.
    intervals: Vec<Interval>,
    pieces: Vec<Piece>,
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

impl OutputPlan {
    /// Builds the plan of a validated output variable (all terms piecewise linear).
    pub(crate) fn new(var: &Variable) -> Self {
        let (lo, hi) = (var.min, var.max);
        let shapes: Vec<[f64; 4]> = var
            .terms
            .iter()
            .map(|t| t.mf.vertices().unwrap_or([lo, lo, hi, hi]))
            .collect();
        let mut cuts = vec![lo, hi];
        for v in &shapes {
            cuts.extend(v.iter().copied().filter(|&x| x > lo && x < hi));
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let mut intervals = Vec::new();
        let mut pieces = Vec::new();
        for win in cuts.windows(2) {
            let (x0, x1) = (win[0], win[1]);
            let w = x1 - x0;
            if w <= 0.0 {
                continue;
            }
            let start = pieces.len();
            for (k, v) in shapes.iter().enumerate() {
                let v0 = right_limit(*v, x0);
                let v1 = left_limit(*v, x1);
                if v0 > 0.0 || v1 > 0.0 {
                    pieces.push(Piece { term: k as u16, v0, s: v1 - v0 });
                }
            }
            let mine = &pieces[start..];
            let kind = match mine {
                [] => continue,
                [p, q] if p.v0 == 1.0 && p.s == -1.0 && q.v0 == 0.0 && q.s == 1.0 => {
                    Kind::Pair { down: p.term, up: q.term }
                }
                [p, q] if q.v0 == 1.0 && q.s == -1.0 && p.v0 == 0.0 && p.s == 1.0 => {
                    Kind::Pair { down: q.term, up: p.term }
                }
                _ => Kind::General { start: start as u32, end: pieces.len() as u32 },
            };
            if matches!(kind, Kind::Pair { .. }) {
                pieces.truncate(start);
            }
            intervals.push(Interval { x0, w, kind });
        }
        let pairs = intervals
            .iter()
            .filter_map(|iv| match iv.kind {
                Kind::Pair { down, up } => Some((iv.x0, iv.w, down, up)),
                Kind::General { .. } => None,
            })
            .collect();
        intervals.retain(|iv| matches!(iv.kind, Kind::General { .. }));
        OutputPlan { mid: var.midpoint(), lo, hi, pairs, intervals, pieces }
    }

    /// The centroid of the aggregate for clip levels `alpha` (one per term, >= 0), or the
    /// universe midpoint if the aggregate has zero area.
    #[inline]
    pub(crate) fn centroid(&self, alpha: &[f64]) -> f64 {
        let (area, moment) = self.area_moment(alpha);
        if area > 0.0 {
            (moment / area).clamp(self.lo, self.hi)
        } else {
            self.mid
        }
    }

    /// `(∫H dx, ∫x H dx)` over the universe for clip levels `alpha`.
    #[inline]
    pub(crate) fn area_moment(&self, alpha: &[f64]) -> (f64, f64) {
        let mut area = 0.0;
        let mut moment = 0.0;
        for &(x0, w, down, up) in &self.pairs {
            let (at, mt) = pair(alpha[down as usize], alpha[up as usize]);
            area += w * at;
            moment += w * (x0 * at + w * mt);
        }
        for iv in &self.intervals {
            let (at, mt) = match iv.kind {
                Kind::Pair { down, up } => pair(alpha[down as usize], alpha[up as usize]),
                Kind::General { start, end } => {
                    general(&self.pieces[start as usize..end as usize], alpha)
                }
            };
            // x = x0 + w t: ∫H dx = w At, ∫x H dx = w (x0 At + w Mt).
            area += iv.w * at;
            moment += iv.w * (iv.x0 * at + iv.w * mt);
        }
        (area, moment)
    }
}

/// `(∫H dt, ∫t H dt)` on `[0, 1]` for `H = max(min(a, 1 - t), min(b, t))`.
#[inline(always)]
fn pair(a: f64, b: f64) -> (f64, f64) {
    const THIRD: f64 = 1.0 / 3.0;
    // ts = a if a <= min(b, 1/2); 1 - b if b <= min(a, 1/2); else 1/2 — written as
    // selects so it compiles without branches.
    let ts = if a <= b { a.min(0.5) } else { 1.0 - b.min(0.5) };
    // Left of ts: plateau a on [0, p], then the falling line 1 - t on [p, ts].
    let p = ts.min(1.0 - a);
    let (ts2, p2) = (ts * ts, p * p);
    let a1 = a * p + (ts - p) - 0.5 * (ts2 - p2);
    let m1 = 0.5 * a * p2 + 0.5 * (ts2 - p2) - (ts2 * ts - p2 * p) * THIRD;
    // Right of ts: the rising line t on [ts, q], then plateau b on [q, 1].
    let q = ts.max(b);
    let q2 = q * q;
    let a2 = 0.5 * (q2 - ts2) + b * (1.0 - q);
    let m2 = (q2 * q - ts2 * ts) * THIRD + 0.5 * b * (1.0 - q2);
    (a1 + a2, m1 + m2)
}

/// Most candidate bend points of one general interval.
const MAX_CANDIDATES: usize = 2 + MAX_TERMS + 3 * MAX_TERMS * (MAX_TERMS - 1) / 2;

/// `(∫H dt, ∫t H dt)` on `[0, 1]` for `H = max_k min(alpha_k, v0_k + s_k t)`.
fn general(pieces: &[Piece], alpha: &[f64]) -> (f64, f64) {
    // Active clipped lines: (clip level, v0, slope).
    let mut act = [(0.0f64, 0.0f64, 0.0f64); MAX_TERMS];
    let mut m = 0;
    for p in pieces {
        let a = alpha[p.term as usize];
        if a > 0.0 {
            act[m] = (a, p.v0, p.s);
            m += 1;
        }
    }
    let act = &act[..m];
    if m == 0 {
        return (0.0, 0.0);
    }
    let mut cand = [0.0f64; MAX_CANDIDATES];
    cand[0] = 0.0;
    cand[1] = 1.0;
    let mut n = 2;
    let mut push = |t: f64| {
        if t > 0.0 && t < 1.0 {
            cand[n] = t;
            n += 1;
        }
    };
    for (i, &(ai, vi, si)) in act.iter().enumerate() {
        if si != 0.0 {
            push((ai - vi) / si);
        }
        for &(aj, vj, sj) in &act[i + 1..] {
            if si != sj {
                push((vj - vi) / (si - sj));
            }
            if si != 0.0 {
                push((aj - vi) / si);
            }
            if sj != 0.0 {
                push((ai - vj) / sj);
            }
        }
    }
    let cand = &mut cand[..n];
    cand.sort_unstable_by(f64::total_cmp);
    // Between consecutive candidates one clipped line is on top, either on its plateau or
    // on its slope: find which at the midpoint and integrate that exactly. (Evaluating H
    // at the candidates instead would lose a bend that rounds onto an end, as happens
    // with clip levels near 1e-20.)
    let mut area = 0.0;
    let mut moment = 0.0;
    let mut t0 = cand[0];
    for &t1 in &cand[1..] {
        if t1 > t0 {
            let mid = 0.5 * (t0 + t1);
            let mut best = (-1.0f64, 0.0f64, 0.0f64); // (value at mid, v0, slope)
            for &(a, v, s) in act {
                let l = v + s * mid;
                let top = if l < a { (l, v, s) } else { (a, a, 0.0) };
                if top.0 > best.0 {
                    best = top;
                }
            }
            let (_, v, s) = best;
            let (d1, d2, d3) = (t1 - t0, t1 * t1 - t0 * t0, t1 * t1 * t1 - t0 * t0 * t0);
            area += v * d1 + 0.5 * s * d2;
            moment += 0.5 * v * d2 + s * d3 / 3.0;
            t0 = t1;
        }
    }
    (area, moment)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::needless_range_loop)]
mod tests {
    use super::*;

    /// The pair closed form against the general envelope on a grid of clip levels.
    #[test]
    fn pair_closed_form_matches_general_envelope() {
        let pieces = [Piece { term: 0, v0: 1.0, s: -1.0 }, Piece { term: 1, v0: 0.0, s: 1.0 }];
        let levels = [0.0, 0.1, 0.25, 0.5, 0.6, 0.75, 1.0, 0.3333];
        for &a in &levels {
            for &b in &levels {
                let (pa, pm) = pair(a, b);
                let (ga, gm) = general(&pieces, &[a, b]);
                assert!((pa - ga).abs() < 1e-14, "area a={a} b={b}: {pa} vs {ga}");
                assert!((pm - gm).abs() < 1e-14, "moment a={a} b={b}: {pm} vs {gm}");
            }
        }
    }
}

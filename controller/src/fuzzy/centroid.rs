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
    /// Pair intervals as parallel arrays for a tight two-lane loop, padded to an even
    /// length with `w = 0` entries (which add exactly 0): left end, width, falling and
    /// rising term.
    pair_x0: Vec<f64>,
    pair_w: Vec<f64>,
    pair_down: Vec<u8>,
    pair_up: Vec<u8>,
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
                    pieces.push(Piece {
                        term: k as u16,
                        v0,
                        s: v1 - v0,
                    });
                }
            }
            let mine = &pieces[start..];
            let kind = match mine {
                [] => continue,
                [p, q] if p.v0 == 1.0 && p.s == -1.0 && q.v0 == 0.0 && q.s == 1.0 => Kind::Pair {
                    down: p.term,
                    up: q.term,
                },
                [p, q] if q.v0 == 1.0 && q.s == -1.0 && p.v0 == 0.0 && p.s == 1.0 => Kind::Pair {
                    down: q.term,
                    up: p.term,
                },
                _ => Kind::General {
                    start: start as u32,
                    end: pieces.len() as u32,
                },
            };
            if matches!(kind, Kind::Pair { .. }) {
                pieces.truncate(start);
            }
            intervals.push(Interval { x0, w, kind });
        }
        let (mut pair_x0, mut pair_w, mut pair_down, mut pair_up) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for iv in &intervals {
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
        intervals.retain(|iv| matches!(iv.kind, Kind::General { .. }));
        OutputPlan {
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

    /// The centroid of the aggregate for clip levels `alpha` (one per term, in `[0, 1]`;
    /// entries past the variable's terms are ignored), or the universe midpoint if the
    /// aggregate has zero area.
    #[inline]
    pub(crate) fn centroid(&self, alpha: &[f64; MAX_TERMS]) -> f64 {
        let (area, moment) = self.area_moment(alpha);
        if area > 0.0 {
            (moment / area).clamp(self.lo, self.hi)
        } else {
            self.mid
        }
    }

    /// `(∫H dx, ∫x H dx)` over the universe for clip levels `alpha`.
    #[inline]
    pub(crate) fn area_moment(&self, alpha: &[f64; MAX_TERMS]) -> (f64, f64) {
        const MASK: usize = MAX_TERMS - 1;
        const _: () = assert!(MAX_TERMS.is_power_of_two() && MAX_TERMS <= 256);
        // Two independent lanes (SSE2 width); term indices are < MAX_TERMS, so the masks
        // only remove bounds checks.
        let (mut area2, mut moment2) = ([0.0f64; 2], [0.0f64; 2]);
        let chunks = self
            .pair_x0
            .chunks_exact(2)
            .zip(self.pair_w.chunks_exact(2))
            .zip(self.pair_down.chunks_exact(2).zip(self.pair_up.chunks_exact(2)));
        for ((x0, w), (down, up)) in chunks {
            for l in 0..2 {
                let (at, mt) = pair(
                    alpha[down[l] as usize & MASK],
                    alpha[up[l] as usize & MASK],
                );
                area2[l] += w[l] * at;
                moment2[l] += w[l] * (x0[l] * at + w[l] * mt);
            }
        }
        let mut area = area2[0] + area2[1];
        let mut moment = moment2[0] + moment2[1];
        for iv in &self.intervals {
            let (at, mt) = match iv.kind {
                Kind::Pair { down, up } => pair(alpha[down as usize], alpha[up as usize]),
                Kind::General { start, end } => {
                    general(&self.pieces[start as usize..end as usize], &alpha[..])
                }
            };
            // x = x0 + w t: ∫H dx = w At, ∫x H dx = w (x0 At + w Mt).
            area += iv.w * at;
            moment += iv.w * (iv.x0 * at + iv.w * mt);
        }
        (area, moment)
    }
}

/// `(∫H dt, ∫t H dt)` on `[0, 1]` for `H = max(min(a, 1 - t), min(b, t))`, `a, b` in
/// `[0, 1]`.
///
/// With `f = min(a, 1 - t)`, `g = min(b, t)`: `max(f, g) = f + g - min(f, g)` and
/// `min(f, g) = min(c, t, 1 - t)` with `c = min(a, b)`, a tent clipped at
/// `c' = min(c, 1/2)`. Each of the three has a polynomial area and moment:
/// `∫f = a - a²/2`, `∫t f = a/2 - a²/2 + a³/6`; `∫g = b - b²/2`, `∫t g = b/2 - b³/6`;
/// `∫tent = c' - c'²`, `∫t tent = (c' - c'²)/2`. Branch-free (two `min`s). Since
/// `min(f, g) <= f, g` the subtraction loses at most one bit.
#[inline(always)]
fn pair(a: f64, b: f64) -> (f64, f64) {
    const SIXTH: f64 = 1.0 / 6.0;
    let c = a.min(b).min(0.5);
    let tent = c - c * c;
    let area = (a - 0.5 * a * a) + (b - 0.5 * b * b) - tent;
    let moment = a * (0.5 - a * (0.5 - a * SIXTH)) + b * (0.5 - b * b * SIXTH) - 0.5 * tent;
    (area, moment)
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
        let pieces = [
            Piece {
                term: 0,
                v0: 1.0,
                s: -1.0,
            },
            Piece {
                term: 1,
                v0: 0.0,
                s: 1.0,
            },
        ];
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

//! The exact area and moment of a general elementary interval: the upper envelope of any
//! number of clipped lines, integrated between its bend points.

use super::Piece;
use crate::fuzzy::fis::MAX_TERMS;

/// Room for the candidate bend points of a general interval of up to six active lines
/// (`2 + m + 3 m (m - 1) / 2`); more lines take a heap buffer.
const STACK_CANDIDATES: usize = 56;

/// `(∫H dt, ∫t H dt)` on `[0, 1]` for `H = max_k min(alpha_k, v0_k + s_k t)`.
pub(super) fn general(pieces: &[Piece], alpha: &[f64]) -> (f64, f64) {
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
    let need = 2 + m + 3 * m * (m - 1) / 2;
    let mut stack = [0.0f64; STACK_CANDIDATES];
    let mut heap = Vec::new();
    let cand: &mut [f64] = if need <= STACK_CANDIDATES {
        &mut stack
    } else {
        heap.resize(need, 0.0);
        &mut heap
    };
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

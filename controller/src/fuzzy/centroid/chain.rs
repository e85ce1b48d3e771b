//! Chains: outputs whose elementary intervals are all pairs in one chain of terms (a
//! fuzzy partition of triangles), whose area and moment are one short vector loop over
//! chain positions, for one inference and for several at once.

use super::{AlphaLanes, Interval, ALPHA_LEN};
use crate::fuzzy::fis::MAX_TERMS;

/// An output whose elementary intervals are all pairs, interval `k` between the terms at
/// chain positions `k` (falling) and `k + 1` (rising), every term at one position: a
/// fuzzy partition of triangles such as the default FIS's outputs. The clip levels are
/// then laid out in chain order, and area and moment become one short vector loop over
/// positions (the same closed form as `pair`, regrouped per term).
#[derive(Clone, Debug)]
pub(super) struct Chain {
    /// Number of terms (chain positions), <= [`MAX_TERMS`].
    terms: usize,
    /// Lane `p` adds term `p`'s share and interval `p`'s tent (see [`Chain::area_moment`]);
    /// lanes past the terms (intervals past the last) have all-zero coefficients.
    /// Area: `a (ta1 + a ta2) - iw T`; moment: `a (tm1 + a (tm2 + a tm3)) - im T`.
    ta1: [f64; MAX_TERMS],
    ta2: [f64; MAX_TERMS],
    tm1: [f64; MAX_TERMS],
    tm2: [f64; MAX_TERMS],
    tm3: [f64; MAX_TERMS],
    iw: [f64; MAX_TERMS],
    im: [f64; MAX_TERMS],
}

impl Chain {
    /// The coefficients for a chain of `n` terms over `intervals` (`n - 1` of them, in
    /// order, interval `k` between chain positions `k` and `k + 1`).
    pub(super) fn new(intervals: &[Interval], n: usize) -> Chain {
        let z = [0.0; MAX_TERMS];
        let mut ch = Chain {
            terms: n.min(MAX_TERMS),
            ta1: z,
            ta2: z,
            tm1: z,
            tm2: z,
            tm3: z,
            iw: z,
            im: z,
        };
        // Interval k, x = x0 + w t: area w (F(a_k) + F(a_k+1) - T_k), moment
        // w x0 (F(a_k) + F(a_k+1) - T_k) + w^2 (Ma(a_k) + Mb(a_k+1) - T_k / 2), with (see
        // `pair`) F(a) = a - a^2/2, Ma(a) = a/2 - a^2/2 + a^3/6, Mb(b) = b/2 - b^3/6.
        // Collected per term: the interval it falls in (`dn`) and the one it rises in
        // (`up`).
        let wxw = |k: Option<usize>| match k.and_then(|k| intervals.get(k)) {
            Some(iv) => (iv.w, iv.w * iv.x0, iv.w * iv.w),
            None => (0.0, 0.0, 0.0),
        };
        for p in 0..n {
            let (w_dn, wx0_dn, w2_dn) = wxw(Some(p));
            let (w_up, wx0_up, w2_up) = wxw(p.checked_sub(1));
            let (cw, cx) = (w_dn + w_up, wx0_dn + wx0_up);
            ch.ta1[p] = cw;
            ch.ta2[p] = -0.5 * cw;
            ch.tm1[p] = cx + 0.5 * (w2_dn + w2_up);
            ch.tm2[p] = -0.5 * (cx + w2_dn);
            ch.tm3[p] = (w2_dn - w2_up) / 6.0;
            if p + 1 < n {
                ch.iw[p] = w_dn;
                ch.im[p] = wx0_dn + 0.5 * w2_dn;
            }
        }
        ch
    }

    /// `(∫H dx, ∫x H dx)` for clip levels in chain order (zero past the terms).
    ///
    /// Interval `k`'s `H = f + g - min(f, g)` (see `pair`): the `f`, `g` parts are
    /// polynomials in the term's own level, summed per term; the tent
    /// `T_k = c - c^2`, `c = min(a_k, a_k+1, 1/2)`, per interval. Four lanes of plain
    /// arithmetic and `min`s: it vectorises.
    #[inline(always)]
    pub(super) fn area_moment(&self, alpha: &[f64; ALPHA_LEN]) -> (f64, f64) {
        let (mut area4, mut moment4) = ([0.0f64; 4], [0.0f64; 4]);
        // Whole 4-lane chunks covering the terms (and so the intervals).
        for c in 0..self.terms.div_ceil(4).min(MAX_TERMS / 4) {
            for l in 0..4 {
                let k = 4 * c + l;
                let (a, b) = (alpha[k], alpha[k + 1]);
                let m = if a < b { a } else { b };
                let m = if m < 0.5 { m } else { 0.5 };
                let tent = m - m * m;
                area4[l] += a * (self.ta1[k] + a * self.ta2[k]) - self.iw[k] * tent;
                moment4[l] +=
                    a * (self.tm1[k] + a * (self.tm2[k] + a * self.tm3[k])) - self.im[k] * tent;
            }
        }
        (
            (area4[0] + area4[1]) + (area4[2] + area4[3]),
            (moment4[0] + moment4[1]) + (moment4[2] + moment4[3]),
        )
    }
}

impl Chain {
    /// [`area_moment`](Self::area_moment) of every lane.
    #[inline(always)]
    pub(super) fn area_moment_lanes<const W: usize>(
        &self,
        alpha: &AlphaLanes<W>,
    ) -> ([f64; W], [f64; W]) {
        // Position `k` adds to accumulator `k % 4`, in the order of `area_moment`; the
        // padding positions past the terms, which add exactly +0 there, are skipped
        // (the accumulators are never -0, so the sums are the same bits).
        let (mut area4, mut moment4) = ([[0.0f64; W]; 4], [[0.0f64; W]; 4]);
        for k in 0..self.terms.min(MAX_TERMS) {
            let l = k & 3;
            let (ta1, ta2, iw) = (self.ta1[k], self.ta2[k], self.iw[k]);
            let (tm1, tm2, tm3, im) = (self.tm1[k], self.tm2[k], self.tm3[k], self.im[k]);
            for j in 0..W {
                let (a, b) = (alpha[k][j], alpha[k + 1][j]);
                let m = if a < b { a } else { b };
                let m = if m < 0.5 { m } else { 0.5 };
                let tent = m - m * m;
                area4[l][j] += a * (ta1 + a * ta2) - iw * tent;
                moment4[l][j] += a * (tm1 + a * (tm2 + a * tm3)) - im * tent;
            }
        }
        (
            std::array::from_fn(|j| (area4[0][j] + area4[1][j]) + (area4[2][j] + area4[3][j])),
            std::array::from_fn(|j| {
                (moment4[0][j] + moment4[1][j]) + (moment4[2][j] + moment4[3][j])
            }),
        )
    }
}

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
    /// General intervals.
    intervals: Vec<Interval>,
    pieces: Vec<Piece>,
    /// Set if the output is a *chain* (see [`Chain`]); then `pair_*` and `intervals`
    /// are unused.
    chain: Option<Chain>,
    /// Position `p` of the clip levels given to [`centroid_ordered`](Self::centroid_ordered)
    /// is term `order[p]`: the chain order for a chain, else the term order.
    order: Vec<u8>,
}

/// Length of the clip-level array of [`OutputPlan::centroid_ordered`] (room for a chain's
/// `n + 1` levels with `n` padded to even).
pub(crate) const ALPHA_LEN: usize = MAX_TERMS + 2;

/// An output whose elementary intervals are all pairs, interval `k` between the terms at
/// chain positions `k` (falling) and `k + 1` (rising), every term at one position: a
/// fuzzy partition of triangles such as the default FIS's outputs. The clip levels are
/// then laid out in chain order, and area and moment become one short vector loop over
/// positions (the same closed form as `pair`, regrouped per term).
#[derive(Clone, Debug)]
struct Chain {
    /// Number of 4-lane chunks covering the terms (and so the intervals), <= 4.
    chunks: usize,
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
    fn new(intervals: &[Interval], n: usize) -> Chain {
        let z = [0.0; MAX_TERMS];
        let mut ch = Chain {
            chunks: n.div_ceil(4),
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
    fn area_moment(&self, alpha: &[f64; ALPHA_LEN]) -> (f64, f64) {
        let (mut area4, mut moment4) = ([0.0f64; 4], [0.0f64; 4]);
        for c in 0..self.chunks.min(MAX_TERMS / 4) {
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
            let cut = match mine {
                [p, q] => cut_pair_of(p, q),
                _ => None,
            };
            let kind = match mine {
                [] => continue,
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
                        end: pieces.len() as u32,
                    },
                },
            };
            if !matches!(kind, Kind::General { .. }) {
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
            // A chain's clip levels come in chain order: address singles by position.
            for iv in &mut intervals {
                if let Kind::Single { slot, .. } = &mut iv.kind {
                    if let Some(p) = order.iter().position(|&t| t as u16 == *slot) {
                        *slot = p as u16;
                    }
                }
            }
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

    /// Position `p` of [`centroid_ordered`](Self::centroid_ordered)'s clip levels is term
    /// `order()[p]`.
    pub(crate) fn order(&self) -> &[u8] {
        &self.order
    }

    /// The centroid for clip levels `alpha` indexed by term (one per term, in `[0, 1]`).
    #[inline]
    pub(crate) fn centroid(&self, alpha: &[f64]) -> f64 {
        let mut ordered = [0.0f64; ALPHA_LEN];
        for (o, &t) in ordered.iter_mut().zip(&self.order) {
            *o = alpha[t as usize];
        }
        self.centroid_ordered(&ordered)
    }

    /// The centroid of the aggregate for clip levels `alpha` (in `[0, 1]`; position `p`
    /// is term `order()[p]`, entries past the variable's terms must be 0), or the
    /// universe midpoint if the aggregate has zero area.
    #[inline]
    pub(crate) fn centroid_ordered(&self, alpha: &[f64; ALPHA_LEN]) -> f64 {
        let (area, moment) = match &self.chain {
            Some(ch) => {
                let (a, m) = ch.area_moment(alpha);
                let (sa, sm) = self.rest_area_moment(alpha);
                (a + sa, m + sm)
            }
            None => self.area_moment(alpha),
        };
        self.finish(area, moment)
    }

    /// The centroid from the aggregate's area and moment: kept within the universe, and
    /// its middle when nothing fired.
    #[inline]
    fn finish(&self, area: f64, moment: f64) -> f64 {
        if area > 0.0 {
            let c = moment / area;
            if c < self.lo {
                self.lo
            } else if c > self.hi {
                self.hi
            } else {
                c
            }
        } else {
            self.mid
        }
    }

    /// `(∫H dx, ∫x H dx)` over the universe for clip levels `alpha`.
    #[inline]
    pub(crate) fn area_moment(&self, alpha: &[f64; ALPHA_LEN]) -> (f64, f64) {
        const MASK: usize = MAX_TERMS - 1;
        const _: () = assert!(MAX_TERMS.is_power_of_two() && MAX_TERMS <= 256);
        // Two independent lanes (SSE2 width); term indices are < MAX_TERMS, so the masks
        // only remove bounds checks.
        let (mut area2, mut moment2) = ([0.0f64; 2], [0.0f64; 2]);
        let chunks = self
            .pair_x0
            .chunks_exact(2)
            .zip(self.pair_w.chunks_exact(2))
            .zip(
                self.pair_down
                    .chunks_exact(2)
                    .zip(self.pair_up.chunks_exact(2)),
            );
        for ((x0, w), (down, up)) in chunks {
            for l in 0..2 {
                let (at, mt) = pair(alpha[down[l] as usize & MASK], alpha[up[l] as usize & MASK]);
                area2[l] += w[l] * at;
                moment2[l] += w[l] * (x0[l] * at + w[l] * mt);
            }
        }
        let (ra, rm) = self.rest_area_moment(alpha);
        ((area2[0] + area2[1]) + ra, (moment2[0] + moment2[1]) + rm)
    }

    /// `(∫H dx, ∫x H dx)` over the intervals that are not in the pair arrays or the chain
    /// (singles and general ones).
    #[inline]
    fn rest_area_moment(&self, alpha: &[f64; ALPHA_LEN]) -> (f64, f64) {
        let (mut area, mut moment) = (0.0, 0.0);
        for iv in &self.intervals {
            let (at, mt) = match iv.kind {
                Kind::Pair { down, up } => pair(alpha[down as usize], alpha[up as usize]),
                Kind::Single { slot, v0, s } => single(alpha[slot as usize], v0, s),
                // Never in a chain plan (see `chain_order`): terms index `alpha` directly.
                Kind::CutPair { down, up, t0, t1 } => {
                    cut_pair(alpha[down as usize], alpha[up as usize], t0, t1)
                }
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

/// Clip levels of `W` independent inferences on one output, position-major:
/// `alpha[p][l]` is position `p`'s level in inference (lane) `l`.
pub(crate) type AlphaLanes<const W: usize> = [[f64; W]; ALPHA_LEN];

/// The centroid of `W` inferences at once (the joints of one arm share one FIS).
///
/// Each lane goes through exactly the operations of the one-inference functions above,
/// in the same order: the scalar closed forms are called element-wise, the sums
/// accumulate in the same groups. So every lane is bit-identical to
/// [`OutputPlan::centroid_ordered`] on its own levels; only the loops are turned inside
/// out (stage-major, lane-minor), which lets them run on vectors of lanes.
impl OutputPlan {
    /// [`centroid_ordered`](Self::centroid_ordered) of every lane of `alpha`.
    #[inline(always)]
    pub(crate) fn centroid_ordered_lanes<const W: usize>(&self, alpha: &AlphaLanes<W>) -> [f64; W] {
        let (area, moment) = match &self.chain {
            Some(ch) => {
                let (a, m) = ch.area_moment_lanes(alpha);
                let (sa, sm) = self.rest_area_moment_lanes(alpha);
                (
                    std::array::from_fn(|l| a[l] + sa[l]),
                    std::array::from_fn(|l| m[l] + sm[l]),
                )
            }
            None => self.area_moment_lanes(alpha),
        };
        std::array::from_fn(|l| self.finish(area[l], moment[l]))
    }

    /// [`area_moment`](Self::area_moment) of every lane.
    #[inline(always)]
    fn area_moment_lanes<const W: usize>(&self, alpha: &AlphaLanes<W>) -> ([f64; W], [f64; W]) {
        const MASK: usize = MAX_TERMS - 1;
        let (mut area2, mut moment2) = ([[0.0f64; W]; 2], [[0.0f64; W]; 2]);
        let chunks = self
            .pair_x0
            .chunks_exact(2)
            .zip(self.pair_w.chunks_exact(2))
            .zip(
                self.pair_down
                    .chunks_exact(2)
                    .zip(self.pair_up.chunks_exact(2)),
            );
        for ((x0, w), (down, up)) in chunks {
            for l in 0..2 {
                let (a, b) = (
                    &alpha[down[l] as usize & MASK],
                    &alpha[up[l] as usize & MASK],
                );
                for j in 0..W {
                    let (at, mt) = pair(a[j], b[j]);
                    area2[l][j] += w[l] * at;
                    moment2[l][j] += w[l] * (x0[l] * at + w[l] * mt);
                }
            }
        }
        let (ra, rm) = self.rest_area_moment_lanes(alpha);
        (
            std::array::from_fn(|j| (area2[0][j] + area2[1][j]) + ra[j]),
            std::array::from_fn(|j| (moment2[0][j] + moment2[1][j]) + rm[j]),
        )
    }

    /// [`rest_area_moment`](Self::rest_area_moment) of every lane.
    #[inline(always)]
    fn rest_area_moment_lanes<const W: usize>(
        &self,
        alpha: &AlphaLanes<W>,
    ) -> ([f64; W], [f64; W]) {
        let (mut area, mut moment) = ([0.0f64; W], [0.0f64; W]);
        for iv in &self.intervals {
            let mut at = [0.0f64; W];
            let mut mt = [0.0f64; W];
            match iv.kind {
                Kind::Pair { down, up } => {
                    let (a, b) = (&alpha[down as usize], &alpha[up as usize]);
                    for j in 0..W {
                        (at[j], mt[j]) = pair(a[j], b[j]);
                    }
                }
                Kind::Single { slot, v0, s } => {
                    let a = &alpha[slot as usize];
                    for j in 0..W {
                        (at[j], mt[j]) = single(a[j], v0, s);
                    }
                }
                Kind::CutPair { down, up, t0, t1 } => {
                    let (a, b) = (&alpha[down as usize], &alpha[up as usize]);
                    for j in 0..W {
                        (at[j], mt[j]) = cut_pair(a[j], b[j], t0, t1);
                    }
                }
                Kind::General { start, end } => {
                    let pieces = &self.pieces[start as usize..end as usize];
                    for j in 0..W {
                        let column: [f64; ALPHA_LEN] = std::array::from_fn(|p| alpha[p][j]);
                        (at[j], mt[j]) = general(pieces, &column[..]);
                    }
                }
            }
            for j in 0..W {
                area[j] += iv.w * at[j];
                moment[j] += iv.w * (iv.x0 * at[j] + iv.w * mt[j]);
            }
        }
        (area, moment)
    }
}

impl Chain {
    /// [`area_moment`](Self::area_moment) of every lane.
    #[inline(always)]
    fn area_moment_lanes<const W: usize>(&self, alpha: &AlphaLanes<W>) -> ([f64; W], [f64; W]) {
        let (mut area4, mut moment4) = ([[0.0f64; W]; 4], [[0.0f64; W]; 4]);
        for c in 0..self.chunks.min(MAX_TERMS / 4) {
            for l in 0..4 {
                let k = 4 * c + l;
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
        }
        (
            std::array::from_fn(|j| (area4[0][j] + area4[1][j]) + (area4[2][j] + area4[3][j])),
            std::array::from_fn(|j| {
                (moment4[0][j] + moment4[1][j]) + (moment4[2][j] + moment4[3][j])
            }),
        )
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
    // Plain compares (no NaN handling: the levels are never NaN) compile to `minsd`.
    let c = if a < b { a } else { b };
    let c = if c < 0.5 { c } else { 0.5 };
    let tent = c - c * c;
    let area = (a - 0.5 * a * a) + (b - 0.5 * b * b) - tent;
    let moment = a * (0.5 - a * (0.5 - a * SIXTH)) + b * (0.5 - b * b * SIXTH) - 0.5 * tent;
    (area, moment)
}

/// The cut pair two lines form, if they do: one falling, one rising, summing to 1 (to
/// rounding), covering `[t0, t1]` of a full pair's parameter with `t1 - t0 >= 1/64` (a
/// narrower cover would lose digits in `cut_pair`'s differences; it stays general).
fn cut_pair_of(p: &Piece, q: &Piece) -> Option<(u16, u16, f64, f64)> {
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

/// `(∫_0^τ P dt, ∫_0^τ t P dt)` for `τ` in `[0, 1]`, where `P` is [`pair`]'s sum of three
/// shapes, `min(a, 1 - t) + min(b, t) - min(c', t, 1 - t)` with `c' = min(a, b, 1/2)`.
/// Each shape is linear between its bends, so each prefix is a polynomial on each side.
#[inline(always)]
fn pair_prefix(a: f64, b: f64, tau: f64) -> (f64, f64) {
    // min(a, 1 - t): a up to k = 1 - a, then 1 - t.
    let k = 1.0 - a;
    let (fa, fm) = if tau <= k {
        (a * tau, 0.5 * a * tau * tau)
    } else {
        (
            a * k + (tau - k) - 0.5 * (tau * tau - k * k),
            0.5 * a * k * k + 0.5 * (tau * tau - k * k) - (tau * tau * tau - k * k * k) / 3.0,
        )
    };
    // min(b, t): t up to b, then b.
    let (ga, gm) = if tau <= b {
        (0.5 * tau * tau, tau * tau * tau / 3.0)
    } else {
        (
            0.5 * b * b + b * (tau - b),
            b * b * b / 3.0 + 0.5 * b * (tau * tau - b * b),
        )
    };
    // The tent min(c', t, 1 - t): t up to c', c' up to 1 - c', then 1 - t.
    let c = a.min(b).min(0.5);
    let e = 1.0 - c;
    let (ta, tm) = if tau <= c {
        (0.5 * tau * tau, tau * tau * tau / 3.0)
    } else if tau <= e {
        (
            0.5 * c * c + c * (tau - c),
            c * c * c / 3.0 + 0.5 * c * (tau * tau - c * c),
        )
    } else {
        (
            0.5 * c * c + c * (e - c) + (tau - e) - 0.5 * (tau * tau - e * e),
            c * c * c / 3.0 + 0.5 * c * (e * e - c * c) + 0.5 * (tau * tau - e * e)
                - (tau * tau * tau - e * e * e) / 3.0,
        )
    };
    (fa + ga - ta, fm + gm - tm)
}

/// `(∫H du, ∫u H du)` on `[0, 1]` for a cut pair: `H` is [`pair`]'s envelope at
/// `t = t0 + (t1 - t0) u`.
#[inline(always)]
fn cut_pair(a: f64, b: f64, t0: f64, t1: f64) -> (f64, f64) {
    let (p1, q1) = pair_prefix(a, b, t1);
    // A pair cut by the universe's upper edge starts at t0 = 0, where the prefix is
    // exactly (+0, +0) (each of its terms is a product with tau = 0): skip computing it.
    let (p0, q0) = if t0 == 0.0 {
        (0.0, 0.0)
    } else {
        pair_prefix(a, b, t0)
    };
    let d = t1 - t0;
    let area = (p1 - p0) / d;
    let moment = ((q1 - q0) - t0 * (p1 - p0)) / (d * d);
    (area, moment)
}

/// `(∫H dt, ∫t H dt)` on `[0, 1]` for one clipped line, `H = min(a, v0 + s t)`, with
/// `a` and the line's values in `[0, 1]`.
///
/// For a rising line the line is below `a` up to `t* = clamp((a - v0) / s, 0, 1)` and `a`
/// after it: `∫H = v0 t* + s t*²/2 + a (1 - t*)`, `∫t H = v0 t*²/2 + s t*³/3 + a (1 - t*²)/2`.
/// A falling line is the rising one mirrored (`t -> 1 - t`): the same area, and moment
/// `area - (mirrored moment)`.
#[inline(always)]
fn single(a: f64, v0: f64, s: f64) -> (f64, f64) {
    if s == 0.0 {
        let h = if a < v0 { a } else { v0 };
        return (h, 0.5 * h);
    }
    let (u0, slope) = if s > 0.0 { (v0, s) } else { (v0 + s, -s) };
    let t = ((a - u0) / slope).clamp(0.0, 1.0);
    let area = u0 * t + 0.5 * slope * t * t + a * (1.0 - t);
    let m = t * t * (0.5 * u0 + slope * t / 3.0) + 0.5 * a * (1.0 - t * t);
    if s > 0.0 {
        (area, m)
    } else {
        (area, area - m)
    }
}

/// Room for the candidate bend points of a general interval of up to six active lines
/// (`2 + m + 3 m (m - 1) / 2`); more lines take a heap buffer.
const STACK_CANDIDATES: usize = 56;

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

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::needless_range_loop)]
mod tests {
    use super::*;

    /// A chain's regrouped vector form against the per-interval pair form.
    #[test]
    fn chain_form_matches_pair_intervals() {
        let fis = crate::fuzzy::default_fis();
        for var in fis.outputs() {
            let plan = OutputPlan::new(var);
            let ch = plan.chain.as_ref().expect("default outputs are chains");
            let levels = [0.0, 1e-20, 0.1, 0.25, 0.5, 0.6, 0.75, 1.0, 0.3333];
            for s in 0..200usize {
                let alpha: Vec<f64> = (0..var.terms.len())
                    .map(|t| levels[(s * 7 + t * t * 3 + s / 5) % levels.len()])
                    .collect();
                let mut by_term = [0.0; ALPHA_LEN];
                by_term[..alpha.len()].copy_from_slice(&alpha);
                let mut ordered = [0.0; ALPHA_LEN];
                for (p, &t) in plan.order().iter().enumerate() {
                    ordered[p] = alpha[t as usize];
                }
                let (ca, cm) = ch.area_moment(&ordered);
                let (pa, pm) = plan.area_moment(&by_term);
                assert!((ca - pa).abs() < 1e-13, "area {alpha:?}: {ca} vs {pa}");
                assert!((cm - pm).abs() < 1e-13, "moment {alpha:?}: {cm} vs {pm}");
            }
        }
    }

    /// The single-line closed form against the general envelope, rising, falling, flat.
    #[test]
    fn single_closed_form_matches_general_envelope() {
        let lines = [
            (0.0, 1.0),
            (1.0, -1.0),
            (0.3, 0.7),
            (1.0, -0.45),
            (0.2, 0.1),
            (0.6, 0.0),
            (0.55, -0.55),
        ];
        let levels = [0.0, 1e-20, 0.1, 0.25, 0.3, 0.5, 0.6, 0.75, 1.0, 0.3333];
        for &(v0, s) in &lines {
            let pieces = [Piece { term: 0, v0, s }];
            for &a in &levels {
                let (sa, sm) = single(a, v0, s);
                let (ga, gm) = general(&pieces, &[a]);
                assert!(
                    (sa - ga).abs() < 1e-15,
                    "area a={a} v0={v0} s={s}: {sa} vs {ga}"
                );
                assert!(
                    (sm - gm).abs() < 1e-15,
                    "moment a={a} v0={v0} s={s}: {sm} vs {gm}"
                );
            }
        }
    }

    /// A tuned placement (outer vertex inside the universe) leaves one term alone at each
    /// end: still a chain, with two single intervals.
    #[test]
    fn tuned_placement_is_a_chain_with_single_ends() {
        use crate::fuzzy::{Placement, SevenTermFis};
        let mut design = SevenTermFis::default();
        design.outputs[0] = Placement {
            domain: 5.0,
            x: [0.7, 1.9, 3.6],
        };
        let fis = design.build().expect("valid");
        let plan = OutputPlan::new(&fis.outputs()[0]);
        assert!(plan.chain.is_some());
        assert_eq!(plan.intervals.len(), 2);
        assert!(plan
            .intervals
            .iter()
            .all(|iv| matches!(iv.kind, Kind::Single { .. })));
    }

    /// The cut pair closed form against the general envelope: a pair cut to `[t0, t1]`.
    #[test]
    fn cut_pair_closed_form_matches_general_envelope() {
        let levels = [0.0, 0.1, 0.25, 0.5, 0.6, 0.75, 1.0, 0.3333, 0.99];
        let covers = [
            (0.0, 0.3),
            (0.2, 1.0),
            (0.4, 0.7),
            (0.0, 1.0),
            (0.45, 0.55),
            (0.9, 1.0),
            (0.0, 0.02),
        ];
        for &(t0, t1) in &covers {
            let pieces = [
                Piece {
                    term: 0,
                    v0: 1.0 - t0,
                    s: -(t1 - t0),
                },
                Piece {
                    term: 1,
                    v0: t0,
                    s: t1 - t0,
                },
            ];
            if t0 == 0.0 {
                // `cut_pair` takes the prefix at 0 as exactly (+0, +0) without computing it.
                for &a in &levels {
                    for &b in &levels {
                        let (p, q) = pair_prefix(a, b, 0.0);
                        assert_eq!((p.to_bits(), q.to_bits()), (0, 0), "a={a} b={b}");
                    }
                }
            }
            let found = cut_pair_of(&pieces[0], &pieces[1]);
            assert_eq!(found.is_some(), t1 - t0 >= 1.0 / 64.0, "{t0}..{t1}");
            for &a in &levels {
                for &b in &levels {
                    let (ca, cm) = cut_pair(a, b, t0, t1);
                    let (ga, gm) = general(&pieces, &[a, b]);
                    assert!(
                        (ca - ga).abs() < 1e-12,
                        "area a={a} b={b} [{t0}, {t1}]: {ca} vs {ga}"
                    );
                    assert!(
                        (cm - gm).abs() < 1e-12,
                        "moment a={a} b={b} [{t0}, {t1}]: {cm} vs {gm}"
                    );
                }
            }
        }
        // Lines that do not sum to 1 are no cut pair.
        let apart = [
            Piece {
                term: 0,
                v0: 0.9,
                s: -0.5,
            },
            Piece {
                term: 1,
                v0: 0.2,
                s: 0.5,
            },
        ];
        assert!(cut_pair_of(&apart[0], &apart[1]).is_none());
    }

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

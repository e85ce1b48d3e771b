//! The centroid of one inference: the area and moment of the aggregate summed over the
//! plan's chain, pair arrays and other intervals, then their ratio kept in the universe.

use super::general::general;
use super::shapes::{cut_pair, pair, single};
use super::{Kind, OutputPlan, ALPHA_LEN};
use crate::fuzzy::fis::MAX_TERMS;

impl OutputPlan {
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
    pub(super) fn finish(&self, area: f64, moment: f64) -> f64 {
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

//! The centroid of several inferences at once, each lane bit-identical to one
//! inference ([`OutputPlan::centroid_ordered`]).

use super::general::general;
use super::shapes::{cut_pair_lanes, pair, single_lanes};
use super::{AlphaLanes, Kind, OutputPlan, ALPHA_LEN};
use crate::fuzzy::fis::MAX_TERMS;

/// The centroid of `W` inferences at once (the joints of one arm share one FIS).
///
/// Each lane goes through exactly the operations of the one-inference functions (in
/// `evaluate`, and [`Chain::area_moment`](super::chain::Chain::area_moment) for chains),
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
                    (at, mt) = single_lanes(&alpha[slot as usize], v0, s);
                }
                Kind::CutPair { down, up, t0, t1 } => {
                    let (a, b) = (&alpha[down as usize], &alpha[up as usize]);
                    (at, mt) = cut_pair_lanes(a, b, t0, t1);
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

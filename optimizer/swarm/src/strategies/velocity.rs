//! The velocity update of PSO with a per-variable speed limit (Table 5 "maximum speed",
//! read as a fraction of each variable's range, docs/paper.md, reading 10):
//!
//! `v_d <- w v_d + c1 r1 (p_d - x_d) + c2 r2 (g_d - x_d)`, `|v_d| <= vmax_d`,
//! `x_d <- x_d + v_d`, with `r1, r2 ~ U[0, 1)` drawn per coordinate.
//!
//! **Speed limit (reading).** Table 5 gives one number, 0.08, as a fraction of the range.
//! We read it as the *floor* of the limit and let the limit grow with the spread of the
//! leaders the swarm follows:
//!
//! `vmax_d = max(clamp * (hi_d - lo_d), leader_spread * (max_a g_{a,d} - min_a g_{a,d}))`
//!
//! over the archive members `a` (the leaders). Why: with two objectives a particle's
//! social target `g` is drawn afresh from the archive every iteration (crowding
//! tournament), so it jumps by up to the archive's extent; a particle limited to 0.08 of
//! the range cannot follow it, and the swarm degenerates into a slow random walk (on
//! ZDT1-3 at 25 000 evaluations 0.73-0.78 of hypervolume where NSGA-II reaches 0.87).
//! SMPSO (Nebro et al. 2009) limits speeds to half the range for the same reason; our
//! default `leader_spread = 0.5` is half the *leaders'* range, which shrinks as the
//! archive converges in a variable (ZDT's distance variables) and stays wide where the
//! front spreads (ZDT's `x_1`). With one objective the archive is the single global best,
//! its extent is 0, and the limit is Table 5's 0.08 exactly (the single-objective
//! results are untouched); `leader_spread = 0` restores Table 5 for two objectives too.
//!
//! Bounds: a coordinate that leaves its interval is put on the bound it crossed and that
//! velocity component is zeroed ("absorbing walls").

use rand::Rng;

use crate::archive::Archive;
use crate::problem::Bound;

/// Velocity update, clamp and bound handling.
#[derive(Clone, Debug, PartialEq)]
pub struct VelocityRule {
    /// Speed-limit floor as a fraction of each variable's range (Table 5: 0.08).
    pub clamp: f64,
    /// Factor on the archive's extent per variable (0 = Table 5's fixed limit).
    pub leader_spread: f64,
}

impl VelocityRule {
    /// The speed limit `vmax_d` of each variable for this iteration, from the archive.
    pub fn limits(&self, archive: &Archive, bounds: &[Bound]) -> Vec<f64> {
        let mut lo: Vec<f64> = vec![f64::INFINITY; bounds.len()];
        let mut hi: Vec<f64> = vec![f64::NEG_INFINITY; bounds.len()];
        if self.leader_spread > 0.0 {
            for m in archive.members() {
                for (d, x) in m.params.iter().enumerate().take(bounds.len()) {
                    lo[d] = lo[d].min(*x);
                    hi[d] = hi[d].max(*x);
                }
            }
        }
        bounds
            .iter()
            .enumerate()
            .map(|(d, b)| {
                let floor = self.clamp * b.width();
                let extent = hi[d] - lo[d];
                if extent.is_finite() && extent > 0.0 {
                    floor.max(self.leader_spread * extent)
                } else {
                    floor
                }
            })
            .collect()
    }

    /// Moves one particle (position `x`, velocity `v`) towards its personal best `p` and
    /// its leader `g` with inertia `w` and learning factors `c1`, `c2`, each velocity
    /// component limited to `vmax` (from [`VelocityRule::limits`]).
    #[allow(clippy::too_many_arguments)]
    pub fn step<R: Rng>(
        &self,
        rng: &mut R,
        x: &mut [f64],
        v: &mut [f64],
        p: &[f64],
        g: &[f64],
        w: f64,
        (c1, c2): (f64, f64),
        vmax: &[f64],
        bounds: &[Bound],
    ) {
        for d in 0..x.len() {
            let r1: f64 = rng.random();
            let r2: f64 = rng.random();
            let vd = w * v[d] + c1 * r1 * (p[d] - x[d]) + c2 * r2 * (g[d] - x[d]);
            let vd = vd.clamp(-vmax[d], vmax[d]);
            let xd = x[d] + vd;
            if xd < bounds[d].lo {
                x[d] = bounds[d].lo;
                v[d] = 0.0;
            } else if xd > bounds[d].hi {
                x[d] = bounds[d].hi;
                v[d] = 0.0;
            } else {
                x[d] = xd;
                v[d] = vd;
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::state::Solution;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn speed_is_clamped_and_walls_absorb() {
        let rule = VelocityRule {
            clamp: 0.08,
            leader_spread: 0.0,
        };
        let b = [Bound::new(0.0, 10.0), Bound::new(0.0, 10.0)];
        let vmax = rule.limits(&Archive::new(1), &b);
        assert_eq!(vmax, vec![0.8, 0.8]);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut x = [5.0, 0.1];
        let mut v = [0.0, -5.0];
        rule.step(
            &mut rng,
            &mut x,
            &mut v,
            &[10.0, 0.1],
            &[10.0, 0.1],
            0.6,
            (2.0, 2.0),
            &vmax,
            &b,
        );
        assert!(v[0] > 0.0 && v[0] <= 0.8 + 1e-12);
        assert_eq!(x[1], 0.0, "crossed the lower wall");
        assert_eq!(v[1], 0.0);
    }

    #[test]
    fn limit_follows_the_leaders_extent_above_the_table_5_floor() {
        let rule = VelocityRule {
            clamp: 0.08,
            leader_spread: 0.5,
        };
        let b = [Bound::new(0.0, 10.0), Bound::new(0.0, 10.0)];
        let mut a = Archive::new(10);
        for (x, f) in [([1.0, 5.0], [0.0, 1.0]), ([9.0, 5.5], [1.0, 0.0])] {
            a.insert(Solution::new(x.to_vec(), f.to_vec()));
        }
        let vmax = rule.limits(&a, &b);
        assert_eq!(vmax, vec![4.0, 0.8]);
        // One leader (one objective): Table 5's limit.
        let mut single = Archive::new(1);
        single.insert(Solution::new(vec![1.0, 9.0], vec![3.0]));
        assert_eq!(rule.limits(&single, &b), vec![0.8, 0.8]);
    }
}

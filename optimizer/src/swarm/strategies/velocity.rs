//! The velocity update of PSO with a per-variable speed limit (Table 5 "maximum speed",
//! read as a fraction of each variable's range, NOTES item 10):
//!
//! `v_d <- w v_d + c1 r1 (p_d - x_d) + c2 r2 (g_d - x_d)`, `|v_d| <= clamp * (hi_d - lo_d)`,
//! `x_d <- x_d + v_d`, with `r1, r2 ~ U[0, 1)` drawn per coordinate.
//!
//! Bounds: a coordinate that leaves its interval is put on the bound it crossed and that
//! velocity component is zeroed ("absorbing walls").

use rand::Rng;

use crate::problem::Bound;

/// Velocity update, clamp and bound handling.
#[derive(Clone, Debug, PartialEq)]
pub struct VelocityRule {
    /// Speed limit as a fraction of each variable's range.
    pub clamp: f64,
}

impl VelocityRule {
    /// Moves one particle (position `x`, velocity `v`) towards its personal best `p` and
    /// its leader `g` with inertia `w` and learning factors `c1`, `c2`.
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
        bounds: &[Bound],
    ) {
        for d in 0..x.len() {
            let r1: f64 = rng.random();
            let r2: f64 = rng.random();
            let vmax = self.clamp * bounds[d].width();
            let vd = w * v[d] + c1 * r1 * (p[d] - x[d]) + c2 * r2 * (g[d] - x[d]);
            let vd = vd.clamp(-vmax, vmax);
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
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn speed_is_clamped_and_walls_absorb() {
        let rule = VelocityRule { clamp: 0.08 };
        let b = [Bound::new(0.0, 10.0), Bound::new(0.0, 10.0)];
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
            &b,
        );
        assert!(v[0] > 0.0 && v[0] <= 0.8 + 1e-12);
        assert_eq!(x[1], 0.0, "crossed the lower wall");
        assert_eq!(v[1], 0.0);
    }
}

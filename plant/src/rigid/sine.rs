//! The sines and cosines of the RK4 stages: one `sin_cos` per joint for a step's start
//! (computed at the end of the lane's previous step and kept, see `RigidArm::sin_cos`, or
//! by [`lanes_sin_cos`] for a later substep), and the stages' small angle steps by a
//! series on every lane (branch-free, so that it vectorises; the rare wider steps redone
//! by `sin_cos`), added by the angle-sum formulas.

use super::kernel::Real;

/// The largest `|δ|` whose `sin δ`, `cos δ` are taken from [`small_series`].
const SMALL_ANGLE: f64 = 0.25;

/// `(sin δ, cos δ)` for the small angle steps of an RK4 stage: the Taylor series to the
/// `δ¹¹` and `δ¹²` terms, below 1e-17 relative error for `|δ| <=` [`SMALL_ANGLE`].
#[inline(always)]
fn small_series(d: f64) -> (f64, f64) {
    let d2 = d * d;
    let s = d
        * (1.0
            - d2 / 6.0
                * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0 * (1.0 - d2 / 110.0)))));
    let c = 1.0
        - d2 / 2.0
            * (1.0
                - d2 / 12.0
                    * (1.0
                        - d2 / 30.0 * (1.0 - d2 / 56.0 * (1.0 - d2 / 90.0 * (1.0 - d2 / 132.0)))));
    (s, c)
}

/// `[sin δ, cos δ]` of every lane of `d`: [`small_series`] on every lane (branch-free, so
/// that it vectorises), then the rare lanes beyond [`SMALL_ANGLE`] redone by `sin_cos`.
#[inline(always)]
pub(super) fn lanes_small_sin_cos<T: Real>(d: T) -> [T; 2] {
    let (mut s, mut c) = (d, d);
    let mut wide = false;
    for l in 0..T::LANES {
        let x = d.lane(l);
        let (sl, cl) = small_series(x);
        s.set_lane(l, sl);
        c.set_lane(l, cl);
        wide |= x.abs() > SMALL_ANGLE;
    }
    if wide {
        for l in 0..T::LANES {
            let x = d.lane(l);
            if x.abs() > SMALL_ANGLE {
                let (sl, cl) = x.sin_cos();
                s.set_lane(l, sl);
                c.set_lane(l, cl);
            }
        }
    }
    [s, c]
}

/// `sin_cos` of every lane of `x`.
#[inline(always)]
pub(super) fn lanes_sin_cos<T: Real>(x: T) -> [T; 2] {
    let (mut s, mut c) = (x, x);
    for l in 0..T::LANES {
        let (sl, cl) = x.lane(l).sin_cos();
        s.set_lane(l, sl);
        c.set_lane(l, cl);
    }
    [s, c]
}

/// `[sin, cos]` of the stage angle `a + δ` from the start's `[sin a, cos a]` by the angle
/// sums.
#[inline(always)]
pub(super) fn shift<T: Real>(sc0: [T; 2], delta: T) -> [T; 2] {
    let [sd, cd] = lanes_small_sin_cos(delta);
    let [s0, c0] = sc0;
    [s0 * cd + c0 * sd, c0 * cd - s0 * sd]
}

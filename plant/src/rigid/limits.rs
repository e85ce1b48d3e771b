//! Joint limits as perfectly inelastic one-sided stops (see the parent module's docs): a
//! joint past its range is put back on the limit, and its outward motion is stopped by
//! impulses through the mass matrix, shared by a small projected Gauss-Seidel solve when
//! several joints are at their limits at once. Per lane, in `f64`.

use super::kernel::{Kernel, Work};
use cosim_model::kinematics::MAX_JOINTS;

/// Projected Gauss-Seidel sweeps over the joints at their limits (exact for one joint).
const LIMIT_SWEEPS: usize = 16;

/// Puts every joint past its range back on its limit and stops its outward motion by
/// impulses through the mass matrix (see the parent module's docs); false if the mass matrix could
/// not be factored.
pub(super) fn enforce_limits(
    kernel: &Kernel,
    w: &mut Work,
    ranges: &[[f64; 2]],
    q: &mut [f64],
    qd: &mut [f64],
) -> bool {
    let n = q.len();
    // Joints at a limit and moving outwards: index and side (+1 at the top, -1 at the bottom).
    let mut active = [(0usize, 0.0f64); MAX_JOINTS];
    let mut count = 0;
    for i in 0..n {
        let [lo, hi] = ranges[i];
        let side = if q[i] > hi {
            q[i] = hi;
            1.0
        } else if q[i] < lo {
            q[i] = lo;
            -1.0
        } else {
            continue;
        };
        if side * qd[i] > 0.0 {
            active[count] = (i, side);
            count += 1;
        }
    }
    if count == 0 {
        return true;
    }
    if !kernel.factor_at(q, w) {
        return false;
    }
    // Columns of M⁻¹ for the active joints, and their coupling W_ab = (M⁻¹)_{ia, ib}.
    let mut cols = [[0.0; MAX_JOINTS]; MAX_JOINTS];
    for (a, &(i, _)) in active[..count].iter().enumerate() {
        cols[a][i] = 1.0;
        kernel.solve::<0>(w, &mut cols[a][..n]);
    }
    let mut lambda = [0.0; MAX_JOINTS];
    for _ in 0..LIMIT_SWEEPS {
        for a in 0..count {
            let (i, side) = active[a];
            let mut v = qd[i];
            for b in 0..count {
                v += cols[b][i] * lambda[b];
            }
            // Impulses only push inwards: side·λ <= 0, driving side·q̇ to 0 from above.
            let new = lambda[a] - v / cols[a][i];
            lambda[a] = if side > 0.0 {
                new.min(0.0)
            } else {
                new.max(0.0)
            };
        }
    }
    for a in 0..count {
        for (j, v) in qd.iter_mut().enumerate() {
            *v += cols[a][j] * lambda[a];
        }
    }
    true
}

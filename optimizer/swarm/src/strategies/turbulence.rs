//! Turbulence (Table 5 "mutation probability", docs/paper.md, reading 10): with probability
//! `probability` per particle and iteration, the particle's new position is perturbed by
//! polynomial mutation (Deb & Goyal, distribution index `eta`), each coordinate with
//! probability `1/D` (at least one coordinate always mutates), staying inside the bounds.
//! The velocity is left as the velocity rule set it.

use rand::Rng;

use crate::problem::Bound;

/// Turbulence operator.
#[derive(Clone, Debug, PartialEq)]
pub struct Turbulence {
    /// Per-particle probability of turbulence in an iteration.
    pub probability: f64,
    /// Distribution index of the polynomial mutation.
    pub eta: f64,
}

impl Turbulence {
    /// Maybe perturbs `x`; returns whether it did.
    pub fn apply<R: Rng>(&self, rng: &mut R, x: &mut [f64], bounds: &[Bound]) -> bool {
        if self.probability <= 0.0 || rng.random::<f64>() >= self.probability {
            return false;
        }
        let n = x.len();
        let forced = rng.random_range(0..n);
        for d in 0..n {
            let hit = rng.random::<f64>() < 1.0 / n as f64;
            if hit || d == forced {
                x[d] = polynomial(rng, x[d], bounds[d], self.eta);
            }
        }
        true
    }
}

/// Polynomial mutation of one coordinate (Deb's bounded version).
pub fn polynomial<R: Rng>(rng: &mut R, x: f64, b: Bound, eta: f64) -> f64 {
    let w = b.width();
    let d1 = (x - b.lo) / w;
    let d2 = (b.hi - x) / w;
    let r: f64 = rng.random();
    let p = 1.0 / (eta + 1.0);
    let dq = if r < 0.5 {
        let v = 2.0 * r + (1.0 - 2.0 * r) * (1.0 - d1).powf(eta + 1.0);
        v.powf(p) - 1.0
    } else {
        let v = 2.0 * (1.0 - r) + 2.0 * (r - 0.5) * (1.0 - d2).powf(eta + 1.0);
        1.0 - v.powf(p)
    };
    b.clamp(x + dq * w)
}

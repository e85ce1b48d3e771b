//! The Paden-Kahan subproblems the closed-form IK is built from: rotations about a unit
//! axis `k` through the origin, `R(k, θ) p = p∥ + cos θ p⊥ + sin θ (k × p)`.

use nalgebra::Vector3;

/// Below this a length (of a unit-scale vector) counts as zero: the subproblem is
/// degenerate (its angle is free).
pub(crate) const DEGENERATE: f64 = 1e-9;

/// What a subproblem gives: no angle, one or two, or every angle (degenerate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Angles {
    None,
    One(f64),
    Two(f64, f64),
    Free,
}

impl Angles {
    /// The angles, a free angle taking `free`.
    pub(crate) fn with_free(self, free: f64) -> impl Iterator<Item = f64> {
        let v: [Option<f64>; 2] = match self {
            Angles::None => [None, None],
            Angles::One(a) => [Some(a), None],
            Angles::Two(a, b) => [Some(a), Some(b)],
            Angles::Free => [Some(free), None],
        };
        v.into_iter().flatten()
    }
}

/// `p` with its component along the unit vector `k` removed.
#[inline]
fn perp(k: &Vector3<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    p - k * k.dot(p)
}

/// Subproblem 1: the `θ` that turns `p` onto `q` about `k` (least squares in the plane
/// normal to `k`); `Free` if `p` lies on the axis.
pub(crate) fn sp1(k: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> Angles {
    let pp = perp(k, p);
    let qp = perp(k, q);
    if pp.norm() < DEGENERATE || qp.norm() < DEGENERATE {
        return Angles::Free;
    }
    Angles::One(k.dot(&pp.cross(&qp)).atan2(pp.dot(&qp)))
}

/// Subproblem 4: every `θ` with `hᵀ R(k, θ) p = d`. `A cos θ + B sin θ = C`; a `C` just
/// beyond `±√(A² + B²)` (by rounding, `rel_tol` of it) is taken as the tangent case.
pub(crate) fn sp4(h: &Vector3<f64>, k: &Vector3<f64>, p: &Vector3<f64>, d: f64) -> Angles {
    let a = h.dot(&perp(k, p));
    let b = h.dot(&k.cross(p));
    let c = d - h.dot(k) * k.dot(p);
    let r = a.hypot(b);
    let scale = h.norm() * p.norm();
    if r < DEGENERATE * scale.max(1.0) {
        return if c.abs() < DEGENERATE * scale.max(1.0) {
            Angles::Free
        } else {
            Angles::None
        };
    }
    let phi = b.atan2(a);
    let ratio = c / r;
    if ratio.abs() > 1.0 + 1e-10 {
        return Angles::None;
    }
    let delta = ratio.clamp(-1.0, 1.0).acos();
    if delta < 1e-12 {
        Angles::One(phi)
    } else {
        Angles::Two(phi + delta, phi - delta)
    }
}

/// Subproblem 3: every `θ` with `|R(k, θ) p - q| = d`, as a subproblem 4 on the parts of
/// `p` and `q` normal to `k`.
pub(crate) fn sp3(k: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>, d: f64) -> Angles {
    let pp = perp(k, p);
    let qp = perp(k, q);
    let along = k.dot(&(p - q));
    let c = 0.5 * (pp.norm_squared() + qp.norm_squared() + along * along - d * d);
    sp4(&qp, k, &pp, c)
}

/// `R(k, θ)` applied to `p`.
#[inline]
pub(crate) fn rotate(k: &Vector3<f64>, theta: f64, p: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = theta.sin_cos();
    let par = k * k.dot(p);
    par + (p - par) * c + k.cross(p) * s
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
        Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize()
    }

    #[test]
    fn each_subproblem_recovers_the_angle_it_was_built_from() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let wrap = |a: f64| (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU);
        for _ in 0..1000 {
            let k = unit(&mut rng);
            let p = unit(&mut rng) * rng.random_range(0.1..2.0);
            let theta: f64 = rng.random_range(-3.0..3.0);
            let q = rotate(&k, theta, &p);
            let hit = |a: Angles| {
                a.with_free(f64::NAN).any(|t| {
                    (wrap(t) - wrap(theta)).abs() < 1e-9
                        || (wrap(t) - wrap(theta)).abs() > std::f64::consts::TAU - 1e-9
                })
            };
            assert!(hit(sp1(&k, &p, &q)));
            let h = unit(&mut rng);
            assert!(hit(sp4(&h, &k, &p, h.dot(&q))));
            let o = unit(&mut rng);
            assert!(hit(sp3(&k, &p, &o, (q - o).norm())));
            // Every angle a subproblem returns solves it.
            for t in sp4(&h, &k, &p, h.dot(&q)).with_free(0.0) {
                assert!((h.dot(&rotate(&k, t, &p)) - h.dot(&q)).abs() < 1e-9);
            }
            for t in sp3(&k, &p, &o, (q - o).norm()).with_free(0.0) {
                assert!(((rotate(&k, t, &p) - o).norm() - (q - o).norm()).abs() < 1e-9);
            }
        }
        // Out of reach, and on the axis.
        let k = Vector3::z();
        assert_eq!(sp4(&Vector3::x(), &k, &Vector3::x(), 2.0), Angles::None);
        assert_eq!(sp1(&k, &k, &k), Angles::Free);
    }
}

//! Membership functions: Gaussian, triangular and trapezoidal.
//!
//! A [`MembershipFn`] maps a point of its variable's universe to a degree in `[0, 1]`.
//! Triangles and trapezoids are piecewise linear; their corner points
//! ([`MembershipFn::vertices`]) are what the exact centroid of
//! [`CompiledFis`](super::CompiledFis) splits the output universe at.

use serde::{Deserialize, Serialize};

/// A membership function.
///
/// Degenerate shapes are allowed and mean "shoulders": a triangle with `a == b` is 1 at
/// `a` and falls to 0 at `c`; a trapezoid with `a == b` (or `c == d`) has a vertical left
/// (right) edge.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum MembershipFn {
    /// `exp(-(x - mean)^2 / (2 sigma^2))`, `sigma > 0`.
    Gaussian {
        /// Centre.
        mean: f64,
        /// Standard deviation, `> 0`.
        sigma: f64,
    },
    /// Triangle with feet `a`, `c` and peak `b`, `a <= b <= c`, `a < c`.
    Triangular {
        /// Left foot.
        a: f64,
        /// Peak.
        b: f64,
        /// Right foot.
        c: f64,
    },
    /// Trapezoid with feet `a`, `d` and shoulders `b`, `c`, `a <= b <= c <= d`, `a < d`.
    Trapezoidal {
        /// Left foot.
        a: f64,
        /// Left shoulder.
        b: f64,
        /// Right shoulder.
        c: f64,
        /// Right foot.
        d: f64,
    },
}

/// Why a membership function is invalid.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum MembershipError {
    /// A parameter is NaN or infinite.
    #[error("parameters must be finite")]
    NotFinite,
    /// A Gaussian's sigma is not positive.
    #[error("gaussian sigma must be > 0, got {0}")]
    NonPositiveSigma(f64),
    /// Corner points are out of order or the shape has zero width.
    #[error("corner points must be non-decreasing with a positive total width")]
    Unordered,
}

impl MembershipFn {
    /// A triangle with peak `centre` and feet `centre - half_width`, `centre + half_width`.
    pub fn triangle_around(centre: f64, half_width: f64) -> Self {
        MembershipFn::Triangular {
            a: centre - half_width,
            b: centre,
            c: centre + half_width,
        }
    }

    /// Checks that the parameters describe a valid shape.
    pub fn validate(&self) -> Result<(), MembershipError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match *self {
            MembershipFn::Gaussian { mean, sigma } => {
                if !finite(&[mean, sigma]) {
                    return Err(MembershipError::NotFinite);
                }
                if sigma <= 0.0 {
                    return Err(MembershipError::NonPositiveSigma(sigma));
                }
            }
            MembershipFn::Triangular { a, b, c } => {
                if !finite(&[a, b, c]) {
                    return Err(MembershipError::NotFinite);
                }
                if !(a <= b && b <= c && a < c) {
                    return Err(MembershipError::Unordered);
                }
            }
            MembershipFn::Trapezoidal { a, b, c, d } => {
                if !finite(&[a, b, c, d]) {
                    return Err(MembershipError::NotFinite);
                }
                if !(a <= b && b <= c && c <= d && a < d) {
                    return Err(MembershipError::Unordered);
                }
            }
        }
        Ok(())
    }

    /// The degree of membership of `x`, in `[0, 1]`.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        match *self {
            MembershipFn::Gaussian { mean, sigma } => {
                let z = (x - mean) / sigma;
                (-0.5 * z * z).exp()
            }
            MembershipFn::Triangular { a, b, c } => trapezoid(x, a, b, b, c),
            MembershipFn::Trapezoidal { a, b, c, d } => trapezoid(x, a, b, c, d),
        }
    }

    /// The corner points of a piecewise-linear shape (`None` for a Gaussian).
    pub fn vertices(&self) -> Option<[f64; 4]> {
        match *self {
            MembershipFn::Gaussian { .. } => None,
            MembershipFn::Triangular { a, b, c } => Some([a, b, b, c]),
            MembershipFn::Trapezoidal { a, b, c, d } => Some([a, b, c, d]),
        }
    }

    /// Whether the shape is piecewise linear (triangle or trapezoid).
    pub fn is_piecewise_linear(&self) -> bool {
        !matches!(self, MembershipFn::Gaussian { .. })
    }

    /// The point of maximum membership (a Gaussian's mean, a triangle's peak, the middle
    /// of a trapezoid's plateau).
    pub fn peak(&self) -> f64 {
        match *self {
            MembershipFn::Gaussian { mean, .. } => mean,
            MembershipFn::Triangular { b, .. } => b,
            MembershipFn::Trapezoidal { b, c, .. } => 0.5 * (b + c),
        }
    }
}

/// Trapezoid `a <= b <= c <= d`; vertical edges where `a == b` or `c == d`.
#[inline]
fn trapezoid(x: f64, a: f64, b: f64, c: f64, d: f64) -> f64 {
    if x < a || x > d {
        0.0
    } else if x < b {
        (x - a) / (b - a)
    } else if x <= c {
        1.0
    } else {
        (d - x) / (d - c)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::needless_range_loop)]
mod tests {
    use super::*;

    #[test]
    fn shapes_take_their_defining_values() {
        let t = MembershipFn::Triangular {
            a: -1.0,
            b: 0.0,
            c: 2.0,
        };
        assert_eq!(t.eval(0.0), 1.0);
        assert_eq!(t.eval(-1.0), 0.0);
        assert_eq!(t.eval(1.0), 0.5);
        assert_eq!(t.eval(3.0), 0.0);
        let shoulder = MembershipFn::Triangular {
            a: 0.0,
            b: 0.0,
            c: 1.0,
        };
        assert_eq!(shoulder.eval(0.0), 1.0);
        assert_eq!(shoulder.eval(-1e-9), 0.0);
        let z = MembershipFn::Trapezoidal {
            a: 0.0,
            b: 1.0,
            c: 2.0,
            d: 4.0,
        };
        assert_eq!(z.eval(1.5), 1.0);
        assert_eq!(z.eval(3.0), 0.5);
        let g = MembershipFn::Gaussian {
            mean: 1.0,
            sigma: 0.5,
        };
        assert_eq!(g.eval(1.0), 1.0);
        assert!((g.eval(1.5) - (-0.5f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn invalid_shapes_are_rejected() {
        let bad = MembershipFn::Triangular {
            a: 1.0,
            b: 0.0,
            c: 2.0,
        };
        assert_eq!(bad.validate(), Err(MembershipError::Unordered));
        let flat = MembershipFn::Triangular {
            a: 1.0,
            b: 1.0,
            c: 1.0,
        };
        assert_eq!(flat.validate(), Err(MembershipError::Unordered));
        let g = MembershipFn::Gaussian {
            mean: 0.0,
            sigma: 0.0,
        };
        assert_eq!(g.validate(), Err(MembershipError::NonPositiveSigma(0.0)));
        let nan = MembershipFn::Gaussian {
            mean: f64::NAN,
            sigma: 1.0,
        };
        assert_eq!(nan.validate(), Err(MembershipError::NotFinite));
    }
}

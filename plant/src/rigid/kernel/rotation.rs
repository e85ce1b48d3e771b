//! The joint rotations `R(θ) = F · Rz(θ)` of the kernel's frames: the fixed part `F`
//! ([`Fixed`], with the twists of 0 and ±90° applied without multiplications) and `Rz(θ)`
//! from `[sin θ, cos θ]`, applied to vectors and to symmetric matrices.

use super::real::{k, Real};
use nalgebra::{Matrix3, Vector3};

/// The fixed part `F` of a joint's rotation `R(θ) = F · Rz(θ)` (a D-H row's `Rx(α)`, or a
/// rigid transform's rotation). The twists of most arms (every `α` of the paper's arm)
/// are 0 or ±90°, which are applied without multiplications.
#[derive(Clone, Copy, Debug)]
pub(super) enum Fixed<T: Real> {
    /// `F = 1`.
    Identity,
    /// `F = Rx(+90°)`: `F v = (x, −z, y)`.
    RxPlus90,
    /// `F = Rx(−90°)`: `F v = (x, z, −y)`.
    RxMinus90,
    /// Any rotation.
    General(Matrix3<T>),
}

impl<T: Real> Fixed<T> {
    /// `m` as one of the special cases if every entry is within 1e-15 of it (a cosine of
    /// ±90° is 6e-17 in f64), else as it is.
    pub(super) fn new(m: &Matrix3<f64>) -> Self {
        let near = |f: Matrix3<f64>| (m - f).amax() < 1e-15;
        if near(Matrix3::identity()) {
            Fixed::Identity
        } else if near(Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)) {
            Fixed::RxPlus90
        } else if near(Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0)) {
            Fixed::RxMinus90
        } else {
            Fixed::General(m.map(k))
        }
    }

    /// `F v`.
    #[inline(always)]
    pub(super) fn mul(&self, v: &Vector3<T>) -> Vector3<T> {
        match self {
            Fixed::Identity => *v,
            Fixed::RxPlus90 => Vector3::new(v.x, -v.z, v.y),
            Fixed::RxMinus90 => Vector3::new(v.x, v.z, -v.y),
            Fixed::General(m) => m * v,
        }
    }

    /// `Fᵀ v`.
    #[inline(always)]
    pub(super) fn tmul(&self, v: &Vector3<T>) -> Vector3<T> {
        match self {
            Fixed::Identity => *v,
            Fixed::RxPlus90 => Vector3::new(v.x, v.z, -v.y),
            Fixed::RxMinus90 => Vector3::new(v.x, -v.z, v.y),
            Fixed::General(m) => m.tr_mul(v),
        }
    }

    /// `F A Fᵀ` for a symmetric `A`. `A` by value, so that the identity hands it on
    /// instead of copying it.
    #[inline(always)]
    pub(super) fn sandwich(&self, a: Matrix3<T>) -> Matrix3<T> {
        // Rx(±90°) swaps rows and columns 1 and 2, negating the row F negates.
        let (a00, a01, a02) = (a[(0, 0)], a[(0, 1)], a[(0, 2)]);
        let (a11, a12, a22) = (a[(1, 1)], a[(1, 2)], a[(2, 2)]);
        match self {
            Fixed::Identity => a,
            // F v = (x, −z, y): F A Fᵀ = [[a00, −a02, a01], [−a02, a22, −a12], [a01, −a12, a11]].
            Fixed::RxPlus90 => Matrix3::new(a00, -a02, a01, -a02, a22, -a12, a01, -a12, a11),
            // F v = (x, z, −y): F A Fᵀ = [[a00, a02, −a01], [a02, a22, −a12], [−a01, −a12, a11]].
            Fixed::RxMinus90 => Matrix3::new(a00, a02, -a01, a02, a22, -a12, -a01, -a12, a11),
            Fixed::General(m) => m * a * m.transpose(),
        }
    }
}

impl Fixed<f64> {
    /// The same rotation as a kernel number type's (each entry in every lane): what
    /// [`Fixed::new`] gives that type.
    pub(super) fn splat<U: Real>(&self) -> Fixed<U> {
        match self {
            Fixed::Identity => Fixed::Identity,
            Fixed::RxPlus90 => Fixed::RxPlus90,
            Fixed::RxMinus90 => Fixed::RxMinus90,
            Fixed::General(m) => Fixed::General(m.map(k)),
        }
    }
}

/// `Rz(θ) v` from `[sin θ, cos θ]`.
#[inline(always)]
pub(super) fn rz<T: Real>(sc: [T; 2], v: &Vector3<T>) -> Vector3<T> {
    let [s, c] = sc;
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// `Rz(θ)ᵀ v`.
#[inline(always)]
pub(super) fn rzt<T: Real>(sc: [T; 2], v: &Vector3<T>) -> Vector3<T> {
    let [s, c] = sc;
    Vector3::new(c * v.x + s * v.y, c * v.y - s * v.x, v.z)
}

/// `Rz(θ) A Rz(θ)ᵀ` for a symmetric `A`.
#[inline(always)]
pub(super) fn rz_sandwich<T: Real>(sc: [T; 2], a: &Matrix3<T>) -> Matrix3<T> {
    let [s, c] = sc;
    let (cc, ss, cs) = (c * c, s * s, c * s);
    let (a00, a01, a11) = (a[(0, 0)], a[(0, 1)], a[(1, 1)]);
    let (a02, a12) = (a[(0, 2)], a[(1, 2)]);
    let two_cs_a01 = k::<T>(2.0) * cs * a01;
    let b00 = cc * a00 - two_cs_a01 + ss * a11;
    let b11 = ss * a00 + two_cs_a01 + cc * a11;
    let b01 = cs * (a00 - a11) + (cc - ss) * a01;
    let b02 = c * a02 - s * a12;
    let b12 = s * a02 + c * a12;
    Matrix3::new(b00, b01, b02, b01, b11, b12, b02, b12, a[(2, 2)])
}

//! The kernel's number type: [`Real`], implemented by `f64` (one lane) and by [`Lanes`]
//! (several lanes at once, each operation the same IEEE operation on each lane, in the
//! same order). Every operation is `#[inline(always)]`, so that it compiles for AVX inside
//! the AVX build of the RK4 step.

use std::ops::{Add, AddAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// The number type of the kernel: one lane (`f64`) or several ([`Lanes`]).
pub(crate) trait Real:
    nalgebra::Scalar
    + Copy
    + num_traits::Zero
    + num_traits::One
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// Lanes.
    const LANES: usize;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lane-wise square root.
    fn sqrt(self) -> Self;
    /// Lane-wise `1 / x`.
    fn recip(self) -> Self;
    /// Every lane finite and positive.
    fn all_positive(self) -> bool;
    /// Lane `l`.
    fn lane(self, l: usize) -> f64;
    /// Sets lane `l`.
    fn set_lane(&mut self, l: usize, v: f64);
}

impl Real for f64 {
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        1.0 / self
    }
    #[inline(always)]
    fn all_positive(self) -> bool {
        self > 0.0 && self.is_finite()
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = v;
    }
}

/// `L` lanes of `f64`, operated on lane by lane (`L / 2` SSE2 registers, or `L / 4` AVX
/// registers in code compiled for AVX).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(16))]
pub(crate) struct Lanes<const L: usize>(pub(crate) [f64; L]);

macro_rules! lanes_op {
    ($tr:ident, $f:ident, $op:tt, $tra:ident, $fa:ident) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut out = self;
                for l in 0..L {
                    out.0[l] = self.0[l] $op o.0[l];
                }
                out
            }
        }
        impl<const L: usize> $tra for Lanes<L> {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}
lanes_op!(Add, add, +, AddAssign, add_assign);
lanes_op!(Sub, sub, -, SubAssign, sub_assign);
lanes_op!(Mul, mul, *, MulAssign, mul_assign);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Lanes(self.0.map(|v| -v))
    }
}

impl<const L: usize> num_traits::Zero for Lanes<L> {
    #[inline(always)]
    fn zero() -> Self {
        Lanes([0.0; L])
    }
    fn is_zero(&self) -> bool {
        self.0.iter().all(|&v| v == 0.0)
    }
}

impl<const L: usize> num_traits::One for Lanes<L> {
    #[inline(always)]
    fn one() -> Self {
        Lanes([1.0; L])
    }
}

impl<const L: usize> Real for Lanes<L> {
    const LANES: usize = L;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes([v; L])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn recip(self) -> Self {
        Lanes(self.0.map(|v| 1.0 / v))
    }
    #[inline(always)]
    fn all_positive(self) -> bool {
        self.0.iter().all(|v| v.all_positive())
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
    #[inline(always)]
    fn set_lane(&mut self, l: usize, v: f64) {
        self.0[l] = v;
    }
}

/// A constant of the model as a kernel number.
#[inline(always)]
pub(super) fn k<T: Real>(v: f64) -> T {
    T::splat(v)
}

//! Forward dynamics of one serial arm: `qdd = M(q)⁻¹ (τ − h(q, q̇))`, with the bias `h`
//! from the recursive Newton-Euler pass of [`cosim_model::dynamics`] (at `q̈ = 0`, gravity and
//! damping included), the mass matrix `M` from the composite-rigid-body algorithm in the
//! same frames, and a Cholesky factorisation. No allocation: every buffer is a fixed array
//! of [`MAX_JOINTS`] in a [`Work`] the caller owns.
//!
//! The kernel is generic over its number type ([`Real`]): `f64` for one lane, [`Lanes`]
//! for several at once (two per SSE2 register, four per AVX register). Every operation of
//! [`Lanes`] is the same IEEE operation on each lane, in the same order as the `f64` code,
//! so a lane gets the same bits either way (a test holds this). The passes are
//! `#[inline(always)]`: the AVX build of the RK4 step (`super::rk4_avx`) compiles them
//! for AVX only if they are inlined into it.

use cosim_model::dynamics::Place;
use cosim_model::kinematics::MAX_JOINTS;
use cosim_model::model::ArmModel;
use nalgebra::{Matrix3, Vector3};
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
fn k<T: Real>(v: f64) -> T {
    T::splat(v)
}

/// The fixed part `F` of a joint's rotation `R(θ) = F · Rz(θ)` (a D-H row's `Rx(α)`, or a
/// rigid transform's rotation). The twists of most arms (every `α` of the paper's arm)
/// are 0 or ±90°, which are applied without multiplications.
#[derive(Clone, Copy, Debug)]
enum Fixed<T: Real> {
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
    fn new(m: &Matrix3<f64>) -> Self {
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
    fn mul(&self, v: &Vector3<T>) -> Vector3<T> {
        match self {
            Fixed::Identity => *v,
            Fixed::RxPlus90 => Vector3::new(v.x, -v.z, v.y),
            Fixed::RxMinus90 => Vector3::new(v.x, v.z, -v.y),
            Fixed::General(m) => m * v,
        }
    }

    /// `Fᵀ v`.
    #[inline(always)]
    fn tmul(&self, v: &Vector3<T>) -> Vector3<T> {
        match self {
            Fixed::Identity => *v,
            Fixed::RxPlus90 => Vector3::new(v.x, v.z, -v.y),
            Fixed::RxMinus90 => Vector3::new(v.x, -v.z, v.y),
            Fixed::General(m) => m.tr_mul(v),
        }
    }

    /// `F A Fᵀ` for a symmetric `A`.
    #[inline(always)]
    fn sandwich(&self, a: &Matrix3<T>) -> Matrix3<T> {
        // Rx(±90°) swaps rows and columns 1 and 2, negating the row F negates.
        let (a00, a01, a02) = (a[(0, 0)], a[(0, 1)], a[(0, 2)]);
        let (a11, a12, a22) = (a[(1, 1)], a[(1, 2)], a[(2, 2)]);
        match self {
            Fixed::Identity => *a,
            // F v = (x, −z, y): F A Fᵀ = [[a00, −a02, a01], [−a02, a22, −a12], [a01, −a12, a11]].
            Fixed::RxPlus90 => Matrix3::new(a00, -a02, a01, -a02, a22, -a12, a01, -a12, a11),
            // F v = (x, z, −y): F A Fᵀ = [[a00, a02, −a01], [a02, a22, −a12], [−a01, −a12, a11]].
            Fixed::RxMinus90 => Matrix3::new(a00, a02, -a01, a02, a22, -a12, -a01, -a12, a11),
            Fixed::General(m) => m * a * m.transpose(),
        }
    }
}

/// `Rz(θ) v` from `[sin θ, cos θ]`.
#[inline(always)]
fn rz<T: Real>(sc: [T; 2], v: &Vector3<T>) -> Vector3<T> {
    let [s, c] = sc;
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// `Rz(θ)ᵀ v`.
#[inline(always)]
fn rzt<T: Real>(sc: [T; 2], v: &Vector3<T>) -> Vector3<T> {
    let [s, c] = sc;
    Vector3::new(c * v.x + s * v.y, c * v.y - s * v.x, v.z)
}

/// `Rz(θ) A Rz(θ)ᵀ` for a symmetric `A`.
#[inline(always)]
fn rz_sandwich<T: Real>(sc: [T; 2], a: &Matrix3<T>) -> Matrix3<T> {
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

/// `|p|² 1 − p pᵀ`: the inertia of a unit point mass at `p` about the origin.
fn point_inertia(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_diagonal_element(p.norm_squared()) - p * p.transpose()
}

/// One link as the kernel reads it (frame `i`, Craig's modified D-H frames).
#[derive(Clone, Debug)]
struct Link<T: Real> {
    /// `R(θ) = fixed · Rz(θ)`, with `θ = q + offset`.
    fixed: Fixed<T>,
    offset: f64,
    /// The link frame's origin in the parent's frame.
    pos: Vector3<T>,
    mass: T,
    /// Centre of mass in the link frame (m).
    com: Vector3<T>,
    /// Inertia about the centre of mass (kg m²).
    inertia_com: Matrix3<T>,
    /// The constant part of composite body `i` in frame `i` (see `composite_mass`): this
    /// link's first moment `m c` plus `m_c p` of the links beyond (kg m), and its inertia
    /// about the origin plus `m_c S(p)` of the links beyond (kg m²); `m_c` is the mass of
    /// links `i+1..n` and `p` the origin of frame `i+1` in frame `i`.
    first_const: Vector3<T>,
    inertia_const: Matrix3<T>,
    armature: T,
    damping: T,
}

/// The forward dynamics of one arm (immutable; see the module docs).
#[derive(Clone, Debug)]
pub(crate) struct Kernel<T: Real = f64> {
    links: Vec<Link<T>>,
    /// Gravitational acceleration in the base frame (m/s²).
    gravity: Vector3<T>,
}

/// Scratch of one evaluation: the joints' angles, the links' forces, the composite
/// bodies, the mass matrix and its factor (row-major `n × n` in the first `n²` entries).
#[derive(Clone, Debug)]
pub(crate) struct Work<T: Real = f64> {
    /// `[sin, cos]` of every joint's `q + offset`.
    sc: [[T; 2]; MAX_JOINTS],
    force: [Vector3<T>; MAX_JOINTS],
    moment: [Vector3<T>; MAX_JOINTS],
    comp_first: [Vector3<T>; MAX_JOINTS],
    comp_inertia: [Matrix3<T>; MAX_JOINTS],
    /// The mass matrix's lower triangle, then its Cholesky factor (in place).
    mass: [T; MAX_JOINTS * MAX_JOINTS],
    /// `1 / L_ii` of the factor (so that a solve multiplies instead of dividing).
    inv_diag: [T; MAX_JOINTS],
}

impl<T: Real> Default for Work<T> {
    fn default() -> Self {
        let z = T::splat(0.0);
        Self {
            sc: [[z; 2]; MAX_JOINTS],
            force: [Vector3::zeros(); MAX_JOINTS],
            moment: [Vector3::zeros(); MAX_JOINTS],
            comp_first: [Vector3::zeros(); MAX_JOINTS],
            comp_inertia: [Matrix3::zeros(); MAX_JOINTS],
            mass: [z; MAX_JOINTS * MAX_JOINTS],
            inv_diag: [z; MAX_JOINTS],
        }
    }
}

impl<T: Real> Kernel<T> {
    /// The kernel of `model` (its inertials must be valid: the caller validated them).
    pub(crate) fn new(model: &ArmModel, gravity: [f64; 3]) -> Self {
        let n = model.dof();
        let places: Vec<Place> = model
            .joints
            .iter()
            .map(|j| Place::new(&j.placement))
            .collect();
        // R(θ) = F Rz(θ): F is R at θ = 0, and p does not depend on θ.
        let frames: Vec<(Matrix3<f64>, Vector3<f64>)> =
            places.iter().map(|p| p.at_sin_cos(0.0, 1.0)).collect();
        let links = (0..n)
            .map(|i| {
                let j = &model.joints[i];
                let [ixx, iyy, izz, ixy, ixz, iyz] = j.link.inertia;
                let inertia_com = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
                let com = Vector3::from(j.link.com);
                let mass = j.link.mass;
                let beyond: f64 = model.joints[i + 1..].iter().map(|j| j.link.mass).sum();
                let next_pos = frames.get(i + 1).map_or(Vector3::zeros(), |f| f.1);
                let first_const = mass * com + beyond * next_pos;
                let inertia_const =
                    inertia_com + mass * point_inertia(&com) + beyond * point_inertia(&next_pos);
                Link {
                    fixed: Fixed::new(&frames[i].0),
                    offset: places[i].offset(),
                    pos: frames[i].1.map(k),
                    mass: k(mass),
                    com: com.map(k),
                    inertia_com: inertia_com.map(k),
                    first_const: first_const.map(k),
                    inertia_const: inertia_const.map(k),
                    armature: k(j.armature),
                    damping: k(j.damping),
                }
            })
            .collect();
        Self {
            links,
            gravity: Vector3::from(gravity).map(k),
        }
    }

    /// Number of joints.
    pub(crate) fn dof(&self) -> usize {
        self.links.len()
    }

    /// The number of joints for code compiled for `N` joints (`N = 0`: any number, read at
    /// run time). Callers pick `N` equal to [`Kernel::dof`] or 0.
    #[inline(always)]
    fn n<const N: usize>(&self) -> usize {
        if N == 0 {
            self.dof()
        } else {
            debug_assert_eq!(N, self.dof());
            N
        }
    }

    /// The constant each joint adds to its angle before its rotation: the kernel reads
    /// joint angles as `sin` and `cos` of `q_i + offsets_i`.
    pub(crate) fn offsets(&self) -> impl Iterator<Item = f64> + '_ {
        self.links.iter().map(|l| l.offset)
    }

    /// Composite inertias from the tip down, then `M` column by column (CRBA), from the
    /// angles already in `w`.
    #[inline(always)]
    fn composite_mass<const N: usize>(&self, w: &mut Work<T>) {
        let n = self.n::<N>();
        let links = &self.links[..n];
        // Composite body i (links i..n) in frame i: first moment h and inertia I about the
        // origin. Moving composite i+1 (mass m, h, I) into frame i by (R, p):
        // h' = R h + m p, I' = R I Rᵀ + m S(p) + 2 (p·Rh) 1 − p (Rh)ᵀ − (Rh) pᵀ; the
        // `m p` and `m S(p)` terms are constants of the model (in `first_const`,
        // `inertia_const`).
        let last = n - 1;
        w.comp_first[last] = links[last].first_const;
        w.comp_inertia[last] = links[last].inertia_const;
        for i in (0..last).rev() {
            let (child, sc) = (&links[i + 1], w.sc[i + 1]);
            let p = child.pos;
            let rh = child.fixed.mul(&rz(sc, &w.comp_first[i + 1]));
            let rot_inertia = child
                .fixed
                .sandwich(&rz_sandwich(sc, &w.comp_inertia[i + 1]));
            let cross = p * rh.transpose();
            let two_p_rh = k::<T>(2.0) * p.dot(&rh);
            let mut inertia = links[i].inertia_const + rot_inertia - cross - cross.transpose();
            inertia[(0, 0)] += two_p_rh;
            inertia[(1, 1)] += two_p_rh;
            inertia[(2, 2)] += two_p_rh;
            w.comp_first[i] = links[i].first_const + rh;
            w.comp_inertia[i] = inertia;
        }
        // Column j: the force and moment that a unit q̈_j needs on composite body j
        // (f = z × h, n = I z), carried down the chain; M_ij = n_i · z_i.
        for j in 0..n {
            let h = w.comp_first[j];
            let mut f = Vector3::new(-h.y, h.x, T::splat(0.0));
            let mut m = w.comp_inertia[j].column(2).into_owned();
            w.mass[j * n + j] = m.z + links[j].armature;
            for i in (1..=j).rev() {
                let link = &links[i];
                f = link.fixed.mul(&rz(w.sc[i], &f));
                m = link.fixed.mul(&rz(w.sc[i], &m)) + link.pos.cross(&f);
                w.mass[j * n + (i - 1)] = m.z;
            }
        }
    }

    /// Cholesky factor of the mass matrix in `w` (lower triangle, in place); false if it is
    /// not positive definite in every lane (a non-finite state).
    #[inline(always)]
    fn factor<const N: usize>(&self, w: &mut Work<T>) -> bool {
        let n = self.n::<N>();
        let a = &mut w.mass;
        for j in 0..n {
            let mut d = a[j * n + j];
            for kk in 0..j {
                d -= a[j * n + kk] * a[j * n + kk];
            }
            if !d.all_positive() {
                return false;
            }
            let d = d.sqrt();
            a[j * n + j] = d;
            let inv = d.recip();
            w.inv_diag[j] = inv;
            for i in j + 1..n {
                let mut s = a[i * n + j];
                for kk in 0..j {
                    s -= a[i * n + kk] * a[j * n + kk];
                }
                a[i * n + j] = s * inv;
            }
        }
        true
    }

    /// Solves `M x = b` in place with the factor in `w`.
    #[inline(always)]
    pub(crate) fn solve<const N: usize>(&self, w: &Work<T>, x: &mut [T]) {
        let n = self.n::<N>();
        let x = &mut x[..n];
        let (a, inv) = (&w.mass, &w.inv_diag);
        for i in 0..n {
            let mut s = x[i];
            for kk in 0..i {
                s -= a[i * n + kk] * x[kk];
            }
            x[i] = s * inv[i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for kk in i + 1..n {
                s -= a[kk * n + i] * x[kk];
            }
            x[i] = s * inv[i];
        }
    }

    /// Joint accelerations `qdd` at the joint angles whose `[sin, cos]` of `q_i + offset_i`
    /// (see [`Kernel::offsets`]) are `sc`, the rates `qd`, under joint torques `tau`; false
    /// (and `qdd` unspecified) if the mass matrix could not be factored in every lane.
    #[inline(always)]
    pub(crate) fn accelerations<const N: usize>(
        &self,
        sc: &[[T; 2]],
        qd: &[T],
        tau: &[T],
        qdd: &mut [T],
        w: &mut Work<T>,
    ) -> bool {
        let n = self.n::<N>();
        let links = &self.links[..n];
        let (sc, qd, tau, qdd) = (&sc[..n], &qd[..n], &tau[..n], &mut qdd[..n]);
        // Outward: Craig Eq. 6.45-6.50 at q̈ = 0, the base accelerating at −g.
        let mut om: Vector3<T> = Vector3::zeros();
        let mut omd: Vector3<T> = Vector3::zeros();
        let mut vd = -self.gravity;
        for (i, link) in links.iter().enumerate() {
            // Rᵀ x = Rz(θ)ᵀ Fᵀ x.
            let (sci, p) = (sc[i], &link.pos);
            let rt = |x: &Vector3<T>| rzt(sci, &link.fixed.tmul(x));
            let om_in = rt(&om);
            let om_new = Vector3::new(om_in.x, om_in.y, om_in.z + qd[i]);
            // om_in × (z q̇) = q̇ (om_in.y, −om_in.x, 0).
            let omd_new = rt(&omd) + Vector3::new(om_in.y, -om_in.x, T::splat(0.0)) * qd[i];
            let vd_new = rt(&(omd.cross(p) + om.cross(&om.cross(p)) + vd));
            let vcd = omd_new.cross(&link.com) + om_new.cross(&om_new.cross(&link.com)) + vd_new;
            w.force[i] = vcd * link.mass;
            w.moment[i] = link.inertia_com * omd_new + om_new.cross(&(link.inertia_com * om_new));
            w.sc[i] = sci;
            om = om_new;
            omd = omd_new;
            vd = vd_new;
        }
        // Inward: Craig Eq. 6.51-6.53; qdd holds τ − h.
        let mut f_next: Vector3<T> = Vector3::zeros();
        let mut n_next: Vector3<T> = Vector3::zeros();
        for i in (0..n).rev() {
            let link = &links[i];
            let (f_out, n_out) = if i + 1 < n {
                let (child, sc) = (&links[i + 1], sc[i + 1]);
                let rf = child.fixed.mul(&rz(sc, &f_next));
                let rn = child.fixed.mul(&rz(sc, &n_next));
                (rf, rn + child.pos.cross(&rf))
            } else {
                (Vector3::zeros(), Vector3::zeros())
            };
            let f = f_out + w.force[i];
            let nn = w.moment[i] + n_out + link.com.cross(&w.force[i]);
            qdd[i] = tau[i] - (nn.z + link.damping * qd[i]);
            f_next = f;
            n_next = nn;
        }
        self.composite_mass::<N>(w);
        if !self.factor::<N>(w) {
            return false;
        }
        self.solve::<N>(w, qdd);
        true
    }
}

impl Kernel<f64> {
    /// Fills the angles and the mass matrix `M(q)` (armature included) into `w`.
    fn frames_and_mass(&self, q: &[f64], w: &mut Work) {
        for (i, link) in self.links.iter().enumerate() {
            let (s, c) = (q[i] + link.offset).sin_cos();
            w.sc[i] = [s, c];
        }
        self.composite_mass::<0>(w);
    }

    /// Factors `M(q)` into `w` for [`Kernel::solve`]; false if it is not positive definite.
    pub(crate) fn factor_at(&self, q: &[f64], w: &mut Work) -> bool {
        self.frames_and_mass(q, w);
        self.factor::<0>(w)
    }

    /// The mass matrix `M(q)` (armature included), row-major, both triangles.
    #[cfg(test)]
    pub(crate) fn mass_matrix(&self, q: &[f64]) -> Vec<f64> {
        let n = self.dof();
        let mut w = Work::default();
        self.frames_and_mass(q, &mut w);
        let mut m = w.mass[..n * n].to_vec();
        for i in 0..n {
            for j in i + 1..n {
                m[i * n + j] = m[j * n + i];
            }
        }
        m
    }

    /// Total energy at `(q, qd)`: kinetic `½ q̇ᵀ M q̇` (armature included) plus the
    /// potential of every link's mass in the gravity field.
    #[cfg(test)]
    pub(crate) fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let n = self.dof();
        let m = self.mass_matrix(q);
        let mut kinetic = 0.0;
        for i in 0..n {
            for j in 0..n {
                kinetic += 0.5 * qd[i] * m[i * n + j] * qd[j];
            }
        }
        let (mut rot, mut pos) = (Matrix3::identity(), Vector3::zeros());
        let mut potential = 0.0;
        for (i, link) in self.links.iter().enumerate() {
            let (s, c) = (q[i] + link.offset).sin_cos();
            let rzm = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
            let r = Matrix3::from_columns(&[
                link.fixed.mul(&rzm.column(0).into_owned()),
                link.fixed.mul(&rzm.column(1).into_owned()),
                link.fixed.mul(&rzm.column(2).into_owned()),
            ]);
            pos += rot * link.pos;
            rot *= r;
            potential -= link.mass * self.gravity.dot(&(pos + rot * link.com));
        }
        kinetic + potential
    }
}

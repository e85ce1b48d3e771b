//! Forward dynamics of one serial arm: `qdd = M(q)⁻¹ (τ − h(q, q̇))`, with the bias `h`
//! from the recursive Newton-Euler pass of [`crate::dynamics`] (at `q̈ = 0`, gravity and
//! damping included), the mass matrix `M` from the composite-rigid-body algorithm in the
//! same frames, and a Cholesky factorisation. No allocation: every buffer is a fixed array
//! of [`MAX_JOINTS`] in a [`Work`] the caller owns.

use crate::dynamics::Place;
use crate::kinematics::MAX_JOINTS;
use crate::model::ArmModel;
use nalgebra::{Matrix3, Vector3};

/// The fixed part `F` of a joint's rotation `R(θ) = F · Rz(θ)` (a D-H row's `Rx(α)`, or a
/// rigid transform's rotation). The twists of most arms (every `α` of the paper's arm)
/// are 0 or ±90°, which are applied without multiplications.
#[derive(Clone, Copy, Debug)]
enum Fixed {
    /// `F = 1`.
    Identity,
    /// `F = Rx(+90°)`: `F v = (x, −z, y)`.
    RxPlus90,
    /// `F = Rx(−90°)`: `F v = (x, z, −y)`.
    RxMinus90,
    /// Any rotation.
    General(Matrix3<f64>),
}

impl Fixed {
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
            Fixed::General(*m)
        }
    }

    /// `F v`.
    #[inline(always)]
    fn mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Fixed::Identity => *v,
            Fixed::RxPlus90 => Vector3::new(v.x, -v.z, v.y),
            Fixed::RxMinus90 => Vector3::new(v.x, v.z, -v.y),
            Fixed::General(m) => m * v,
        }
    }

    /// `Fᵀ v`.
    #[inline(always)]
    fn tmul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Fixed::Identity => *v,
            Fixed::RxPlus90 => Vector3::new(v.x, v.z, -v.y),
            Fixed::RxMinus90 => Vector3::new(v.x, -v.z, v.y),
            Fixed::General(m) => m.tr_mul(v),
        }
    }

    /// `F A Fᵀ` for a symmetric `A`.
    #[inline(always)]
    fn sandwich(&self, a: &Matrix3<f64>) -> Matrix3<f64> {
        // Rx(±90°) swaps rows and columns 1 and 2, negating the row F negates.
        let (a00, a01, a02) = (a[(0, 0)], a[(0, 1)], a[(0, 2)]);
        let (a11, a12, a22) = (a[(1, 1)], a[(1, 2)], a[(2, 2)]);
        match self {
            Fixed::Identity => *a,
            // F v = (x, −z, y): (F A Fᵀ) = [[a00, −a02, a01], [−a02, a22, −a12], [a01, −a12, a11]].
            Fixed::RxPlus90 => Matrix3::new(a00, -a02, a01, -a02, a22, -a12, a01, -a12, a11),
            // F v = (x, z, −y): (F A Fᵀ) = [[a00, a02, −a01], [a02, a22, −a12], [−a01, −a12, a11]].
            Fixed::RxMinus90 => Matrix3::new(a00, a02, -a01, a02, a22, -a12, -a01, -a12, a11),
            Fixed::General(m) => m * a * m.transpose(),
        }
    }

    /// `F A` (for tests).
    #[cfg(test)]
    fn mul_matrix(&self, a: &Matrix3<f64>) -> Matrix3<f64> {
        Matrix3::from_columns(&[
            self.mul(&a.column(0).into_owned()),
            self.mul(&a.column(1).into_owned()),
            self.mul(&a.column(2).into_owned()),
        ])
    }
}

/// `Rz(θ) v` from `[sin θ, cos θ]`.
#[inline(always)]
fn rz(sc: [f64; 2], v: &Vector3<f64>) -> Vector3<f64> {
    let [s, c] = sc;
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// `Rz(θ)ᵀ v`.
#[inline(always)]
fn rzt(sc: [f64; 2], v: &Vector3<f64>) -> Vector3<f64> {
    let [s, c] = sc;
    Vector3::new(c * v.x + s * v.y, c * v.y - s * v.x, v.z)
}

/// `Rz(θ) A Rz(θ)ᵀ` for a symmetric `A`.
#[inline(always)]
fn rz_sandwich(sc: [f64; 2], a: &Matrix3<f64>) -> Matrix3<f64> {
    let [s, c] = sc;
    let (cc, ss, cs) = (c * c, s * s, c * s);
    let (a00, a01, a11) = (a[(0, 0)], a[(0, 1)], a[(1, 1)]);
    let (a02, a12) = (a[(0, 2)], a[(1, 2)]);
    let two_cs_a01 = 2.0 * cs * a01;
    let b00 = cc * a00 - two_cs_a01 + ss * a11;
    let b11 = ss * a00 + two_cs_a01 + cc * a11;
    let b01 = cs * (a00 - a11) + (cc - ss) * a01;
    let b02 = c * a02 - s * a12;
    let b12 = s * a02 + c * a12;
    Matrix3::new(b00, b01, b02, b01, b11, b12, b02, b12, a[(2, 2)])
}

/// One link as the kernel reads it (frame `i`, Craig's modified D-H frames).
#[derive(Clone, Debug)]
struct Link {
    /// `R(θ) = fixed · Rz(θ)`, with `θ = q + offset`.
    fixed: Fixed,
    offset: f64,
    /// The link frame's origin in the parent's frame.
    pos: Vector3<f64>,
    mass: f64,
    /// Centre of mass in the link frame (m).
    com: Vector3<f64>,
    /// First moment `mass · com` (kg m).
    first: Vector3<f64>,
    /// Inertia about the centre of mass (kg m²).
    inertia_com: Matrix3<f64>,
    /// Inertia about the link frame's origin (kg m²).
    inertia_origin: Matrix3<f64>,
    armature: f64,
    damping: f64,
}

/// The forward dynamics of one arm (immutable; see the module docs).
#[derive(Clone, Debug)]
pub(crate) struct Kernel {
    links: Vec<Link>,
    /// Gravitational acceleration in the base frame (m/s²).
    gravity: Vector3<f64>,
}

/// Scratch of one evaluation: rotations and origins of every frame, the mass matrix and
/// its factor, row-major `n × n` in the first `n²` entries.
#[derive(Clone, Debug)]
pub(crate) struct Work {
    /// `[sin, cos]` of every joint's `q + offset`.
    sc: [[f64; 2]; MAX_JOINTS],
    force: [Vector3<f64>; MAX_JOINTS],
    moment: [Vector3<f64>; MAX_JOINTS],
    comp_first: [Vector3<f64>; MAX_JOINTS],
    comp_inertia: [Matrix3<f64>; MAX_JOINTS],
    /// The mass matrix's lower triangle, then its Cholesky factor (in place).
    pub(crate) mass: [f64; MAX_JOINTS * MAX_JOINTS],
    /// `1 / L_ii` of the factor (so that a solve multiplies instead of dividing).
    inv_diag: [f64; MAX_JOINTS],
}

impl Default for Work {
    fn default() -> Self {
        Self {
            sc: [[0.0; 2]; MAX_JOINTS],
            force: [Vector3::zeros(); MAX_JOINTS],
            moment: [Vector3::zeros(); MAX_JOINTS],
            comp_first: [Vector3::zeros(); MAX_JOINTS],
            comp_inertia: [Matrix3::zeros(); MAX_JOINTS],
            mass: [0.0; MAX_JOINTS * MAX_JOINTS],
            inv_diag: [0.0; MAX_JOINTS],
        }
    }
}

/// `|p|² 1 − p pᵀ`: the inertia of a unit point mass at `p` about the origin.
#[inline]
fn point_inertia(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_diagonal_element(p.norm_squared()) - p * p.transpose()
}

impl Kernel {
    /// The kernel of `model` (its inertials must be valid: the caller validated them).
    pub(crate) fn new(model: &ArmModel, gravity: [f64; 3]) -> Self {
        let links = model
            .joints
            .iter()
            .map(|j| {
                let [ixx, iyy, izz, ixy, ixz, iyz] = j.link.inertia;
                let inertia_com = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
                let com = Vector3::from(j.link.com);
                let place = Place::new(&j.placement);
                // R(θ) = F Rz(θ): F is R at θ = 0, and p does not depend on θ.
                let (fixed, pos) = place.at_sin_cos(0.0, 1.0);
                Link {
                    fixed: Fixed::new(&fixed),
                    offset: place.offset(),
                    pos,
                    mass: j.link.mass,
                    com,
                    first: j.link.mass * com,
                    inertia_com,
                    inertia_origin: inertia_com + j.link.mass * point_inertia(&com),
                    armature: j.armature,
                    damping: j.damping,
                }
            })
            .collect();
        Self {
            links,
            gravity: Vector3::from(gravity),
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

    /// Fills the frames and the mass matrix `M(q)` (armature included) into `w`.
    fn frames_and_mass(&self, q: &[f64], w: &mut Work) {
        for (i, link) in self.links.iter().enumerate() {
            let (s, c) = (q[i] + link.offset).sin_cos();
            w.sc[i] = [s, c];
        }
        self.composite_mass::<0>(w);
    }

    /// Composite inertias from the tip down, then `M` column by column (CRBA), from the
    /// frames already in `w`.
    #[inline]
    fn composite_mass<const N: usize>(&self, w: &mut Work) {
        let n = self.n::<N>();
        let links = &self.links[..n];
        // Composite body i (links i..n) in frame i: mass, first moment, inertia about the
        // origin. Moving a body (m, h, I) from frame i+1 into frame i by (R, p):
        // h' = R h + m p, I' = R I Rᵀ + m S(p) + 2 (p·Rh) 1 − p (Rh)ᵀ − (Rh) pᵀ.
        let last = n - 1;
        let mut comp_mass = links[last].mass;
        w.comp_first[last] = links[last].first;
        w.comp_inertia[last] = links[last].inertia_origin;
        for i in (0..last).rev() {
            let (child, sc) = (&links[i + 1], w.sc[i + 1]);
            let p = child.pos;
            let rh = child.fixed.mul(&rz(sc, &w.comp_first[i + 1]));
            let rot_inertia = child
                .fixed
                .sandwich(&rz_sandwich(sc, &w.comp_inertia[i + 1]));
            let cross = p * rh.transpose();
            let shift = comp_mass * point_inertia(&p)
                + Matrix3::from_diagonal_element(2.0 * p.dot(&rh))
                - cross
                - cross.transpose();
            w.comp_first[i] = links[i].first + rh + comp_mass * p;
            w.comp_inertia[i] = links[i].inertia_origin + rot_inertia + shift;
            comp_mass += links[i].mass;
        }
        // Column j: the force and moment that a unit q̈_j needs on composite body j
        // (f = z × h, n = I z), carried down the chain; M_ij = n_i · z_i.
        for j in 0..n {
            let h = w.comp_first[j];
            let mut f = Vector3::new(-h.y, h.x, 0.0);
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
    /// not positive definite (a non-finite state).
    #[inline]
    fn factor<const N: usize>(&self, w: &mut Work) -> bool {
        let n = self.n::<N>();
        let a = &mut w.mass;
        for j in 0..n {
            let mut d = a[j * n + j];
            for k in 0..j {
                d -= a[j * n + k] * a[j * n + k];
            }
            if !(d > 0.0 && d.is_finite()) {
                return false;
            }
            let d = d.sqrt();
            a[j * n + j] = d;
            let inv = 1.0 / d;
            w.inv_diag[j] = inv;
            for i in j + 1..n {
                let mut s = a[i * n + j];
                for k in 0..j {
                    s -= a[i * n + k] * a[j * n + k];
                }
                a[i * n + j] = s * inv;
            }
        }
        true
    }

    /// Solves `M x = b` in place with the factor in `w`.
    #[inline]
    pub(crate) fn solve<const N: usize>(&self, w: &Work, x: &mut [f64]) {
        let n = self.n::<N>();
        let x = &mut x[..n];
        let (a, inv) = (&w.mass, &w.inv_diag);
        for i in 0..n {
            let mut s = x[i];
            for k in 0..i {
                s -= a[i * n + k] * x[k];
            }
            x[i] = s * inv[i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s -= a[k * n + i] * x[k];
            }
            x[i] = s * inv[i];
        }
    }

    /// The constant each joint adds to its angle before its rotation: the kernel reads
    /// joint angles as `sin` and `cos` of `q_i + offsets_i`.
    pub(crate) fn offsets(&self) -> impl Iterator<Item = f64> + '_ {
        self.links.iter().map(|l| l.offset)
    }

    /// Joint accelerations `qdd` at the joint angles whose `[sin, cos]` of `q_i + offset_i`
    /// (see [`Kernel::offsets`]) are `sc`, the rates `qd`, under joint torques `tau`; false
    /// (and `qdd` unspecified) if the mass matrix could not be factored.
    #[inline]
    pub(crate) fn accelerations<const N: usize>(
        &self,
        sc: &[[f64; 2]],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
        w: &mut Work,
    ) -> bool {
        let n = self.n::<N>();
        let links = &self.links[..n];
        let (sc, qd, tau, qdd) = (&sc[..n], &qd[..n], &tau[..n], &mut qdd[..n]);
        // Outward: Craig Eq. 6.45-6.50 at q̈ = 0, the base accelerating at −g.
        let mut om = Vector3::zeros();
        let mut omd = Vector3::zeros();
        let mut vd = -self.gravity;
        for (i, link) in links.iter().enumerate() {
            // Rᵀ x = Rz(θ)ᵀ Fᵀ x.
            let (sci, p) = (sc[i], &link.pos);
            let rt = |x: &Vector3<f64>| rzt(sci, &link.fixed.tmul(x));
            let om_in = rt(&om);
            let om_new = Vector3::new(om_in.x, om_in.y, om_in.z + qd[i]);
            // om_in × (z q̇) = q̇ (om_in.y, −om_in.x, 0).
            let omd_new = rt(&omd) + qd[i] * Vector3::new(om_in.y, -om_in.x, 0.0);
            let vd_new = rt(&(omd.cross(p) + om.cross(&om.cross(p)) + vd));
            let vcd = omd_new.cross(&link.com) + om_new.cross(&om_new.cross(&link.com)) + vd_new;
            w.force[i] = link.mass * vcd;
            w.moment[i] = link.inertia_com * omd_new + om_new.cross(&(link.inertia_com * om_new));
            w.sc[i] = sci;
            om = om_new;
            omd = omd_new;
            vd = vd_new;
        }
        // Inward: Craig Eq. 6.51-6.53; qdd holds τ − h.
        let mut f_next = Vector3::zeros();
        let mut n_next = Vector3::zeros();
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
            let r = link
                .fixed
                .mul_matrix(&Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0));
            let p = link.pos;
            pos += rot * p;
            rot *= r;
            potential -= link.mass * self.gravity.dot(&(pos + rot * link.com));
        }
        kinetic + potential
    }
}

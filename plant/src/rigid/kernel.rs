//! Forward dynamics of one serial arm: `qdd = M(q)⁻¹ (τ − h(q, q̇))`, with the bias `h`
//! from the recursive Newton-Euler pass of [`crate::dynamics`] (at `q̈ = 0`, gravity and
//! damping included), the mass matrix `M` from the composite-rigid-body algorithm in the
//! same frames, and a Cholesky factorisation. No allocation: every buffer is a fixed array
//! of [`MAX_JOINTS`] in a [`Work`] the caller owns.

use crate::dynamics::Place;
use crate::kinematics::MAX_JOINTS;
use crate::model::ArmModel;
use nalgebra::{Matrix3, Vector3};

/// One link as the kernel reads it (frame `i`, Craig's modified D-H frames).
#[derive(Clone, Debug)]
struct Link {
    place: Place,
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
    rot: [Matrix3<f64>; MAX_JOINTS],
    pos: [Vector3<f64>; MAX_JOINTS],
    force: [Vector3<f64>; MAX_JOINTS],
    moment: [Vector3<f64>; MAX_JOINTS],
    comp_first: [Vector3<f64>; MAX_JOINTS],
    comp_inertia: [Matrix3<f64>; MAX_JOINTS],
    /// Mass matrix, then (lower triangle) its Cholesky factor.
    pub(crate) mass: [f64; MAX_JOINTS * MAX_JOINTS],
}

impl Default for Work {
    fn default() -> Self {
        Self {
            rot: [Matrix3::zeros(); MAX_JOINTS],
            pos: [Vector3::zeros(); MAX_JOINTS],
            force: [Vector3::zeros(); MAX_JOINTS],
            moment: [Vector3::zeros(); MAX_JOINTS],
            comp_first: [Vector3::zeros(); MAX_JOINTS],
            comp_inertia: [Matrix3::zeros(); MAX_JOINTS],
            mass: [0.0; MAX_JOINTS * MAX_JOINTS],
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
                Link {
                    place: Place::new(&j.placement),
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

    /// Fills the frames and the mass matrix `M(q)` (armature included) into `w`.
    fn frames_and_mass(&self, q: &[f64], w: &mut Work) {
        for (i, link) in self.links.iter().enumerate() {
            let (r, p) = link.place.at(q[i]);
            w.rot[i] = r;
            w.pos[i] = p;
        }
        self.composite_mass(w);
    }

    /// Composite inertias from the tip down, then `M` column by column (CRBA), from the
    /// frames already in `w`.
    #[inline]
    fn composite_mass(&self, w: &mut Work) {
        let n = self.dof();
        // Composite body i (links i..n) in frame i: mass, first moment, inertia about the
        // origin. Moving a body (m, h, I) from frame i+1 into frame i by (R, p):
        // h' = R h + m p, I' = R I Rᵀ + m S(p) + 2 (p·Rh) 1 − p (Rh)ᵀ − (Rh) pᵀ.
        let last = n - 1;
        let mut comp_mass = self.links[last].mass;
        w.comp_first[last] = self.links[last].first;
        w.comp_inertia[last] = self.links[last].inertia_origin;
        for i in (0..last).rev() {
            let (r, p) = (w.rot[i + 1], w.pos[i + 1]);
            let rh = r * w.comp_first[i + 1];
            let rot_inertia = r * w.comp_inertia[i + 1] * r.transpose();
            let cross = p * rh.transpose();
            let shift = comp_mass * point_inertia(&p)
                + Matrix3::from_diagonal_element(2.0 * p.dot(&rh))
                - cross
                - cross.transpose();
            w.comp_first[i] = self.links[i].first + rh + comp_mass * p;
            w.comp_inertia[i] = self.links[i].inertia_origin + rot_inertia + shift;
            comp_mass += self.links[i].mass;
        }
        // Column j: the force and moment that a unit q̈_j needs on composite body j
        // (f = z × h, n = I z), carried down the chain; M_ij = n_i · z_i.
        for j in 0..n {
            let h = w.comp_first[j];
            let mut f = Vector3::new(-h.y, h.x, 0.0);
            let mut m = w.comp_inertia[j].column(2).into_owned();
            w.mass[j * n + j] = m.z + self.links[j].armature;
            for i in (1..=j).rev() {
                let (r, p) = (&w.rot[i], &w.pos[i]);
                f = r * f;
                m = r * m + p.cross(&f);
                w.mass[(i - 1) * n + j] = m.z;
                w.mass[j * n + (i - 1)] = m.z;
            }
        }
    }

    /// Cholesky factor of the mass matrix in `w` (lower triangle, in place); false if it is
    /// not positive definite (a non-finite state).
    #[inline]
    fn factor(&self, w: &mut Work) -> bool {
        let n = self.dof();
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
    pub(crate) fn solve(&self, w: &Work, x: &mut [f64]) {
        let n = self.dof();
        let a = &w.mass;
        for i in 0..n {
            let mut s = x[i];
            for k in 0..i {
                s -= a[i * n + k] * x[k];
            }
            x[i] = s / a[i * n + i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s -= a[k * n + i] * x[k];
            }
            x[i] = s / a[i * n + i];
        }
    }

    /// Joint accelerations `qdd` at `(q, qd)` under joint torques `tau`; false (and `qdd`
    /// unspecified) if the mass matrix could not be factored.
    #[inline]
    pub(crate) fn accelerations(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
        w: &mut Work,
    ) -> bool {
        let n = self.dof();
        let z = Vector3::z();
        // Outward: Craig Eq. 6.45-6.50 at q̈ = 0, the base accelerating at −g.
        let mut om = Vector3::zeros();
        let mut omd = Vector3::zeros();
        let mut vd = -self.gravity;
        for (i, link) in self.links.iter().enumerate() {
            let (r, p) = link.place.at(q[i]);
            let rt = r.transpose();
            let om_in = rt * om;
            let om_new = om_in + z * qd[i];
            let omd_new = rt * omd + om_in.cross(&(z * qd[i]));
            let vd_new = rt * (omd.cross(&p) + om.cross(&om.cross(&p)) + vd);
            let vcd = omd_new.cross(&link.com) + om_new.cross(&om_new.cross(&link.com)) + vd_new;
            w.force[i] = link.mass * vcd;
            w.moment[i] = link.inertia_com * omd_new + om_new.cross(&(link.inertia_com * om_new));
            w.rot[i] = r;
            w.pos[i] = p;
            om = om_new;
            omd = omd_new;
            vd = vd_new;
        }
        // Inward: Craig Eq. 6.51-6.53; qdd holds τ − h.
        let mut f_next = Vector3::zeros();
        let mut n_next = Vector3::zeros();
        for i in (0..n).rev() {
            let link = &self.links[i];
            let (f_out, n_out) = if i + 1 < n {
                let rf = w.rot[i + 1] * f_next;
                (rf, w.rot[i + 1] * n_next + w.pos[i + 1].cross(&rf))
            } else {
                (Vector3::zeros(), Vector3::zeros())
            };
            let f = f_out + w.force[i];
            let nn = w.moment[i] + n_out + link.com.cross(&w.force[i]);
            qdd[i] = tau[i] - (nn.z + link.damping * qd[i]);
            f_next = f;
            n_next = nn;
        }
        self.composite_mass(w);
        if !self.factor(w) {
            return false;
        }
        self.solve(w, qdd);
        true
    }

    /// Factors `M(q)` into `w` for [`Kernel::solve`]; false if it is not positive definite.
    pub(crate) fn factor_at(&self, q: &[f64], w: &mut Work) -> bool {
        self.frames_and_mass(q, w);
        self.factor(w)
    }

    /// The mass matrix `M(q)` (armature included), row-major.
    #[cfg(test)]
    pub(crate) fn mass_matrix(&self, q: &[f64]) -> Vec<f64> {
        let n = self.dof();
        let mut w = Work::default();
        self.frames_and_mass(q, &mut w);
        w.mass[..n * n].to_vec()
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
            let (r, p) = link.place.at(q[i]);
            pos += rot * p;
            rot *= r;
            potential -= link.mass * self.gravity.dot(&(pos + rot * link.com));
        }
        kinetic + potential
    }
}

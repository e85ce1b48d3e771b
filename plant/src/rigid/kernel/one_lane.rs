//! The kernel at one lane's joint angles, in `f64`: the mass matrix factored for the
//! joint-limit impulses and, for the tests, the mass matrix itself and the total energy.

use super::{Kernel, Work};
#[cfg(test)]
use nalgebra::{Matrix3, Vector3};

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

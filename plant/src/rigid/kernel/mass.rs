//! The mass matrix of the kernel's forward dynamics: composite rigid bodies from the tip
//! down and `M` column by column (CRBA, in the frames of the Newton-Euler pass), its
//! Cholesky factor, and solves with it. `#[inline(always)]`, like every pass.

use super::real::{k, Real};
use super::rotation::{rz, rz_sandwich};
use super::{Kernel, Work};
use nalgebra::Vector3;

impl<T: Real> Kernel<T> {
    /// Composite inertias from the tip down, then `M` column by column (CRBA), from the
    /// angles already in `w`.
    #[inline(always)]
    pub(super) fn composite_mass<const N: usize>(&self, w: &mut Work<T>) {
        let n = self.n::<N>();
        let links = &self.links[..n];
        // Composite body i (links i..n) in frame i: first moment h and inertia I about the
        // origin. Moving composite i+1 (mass m, h, I) into frame i by (R, p):
        // h' = R h + m p, I' = R I Rᵀ + m S(p) + 2 (p·Rh) 1 − p (Rh)ᵀ − (Rh) pᵀ; the
        // `m p` and `m S(p)` terms are constants of the model (in `first_const`,
        // `inertia_const`).
        // The tip's composite is its own link's constants, read from there rather than
        // copied into `w` (a 288-byte `memcpy` call per pass with four lanes).
        let last = n - 1;
        w.comp_first[last] = links[last].first_const;
        for i in (0..last).rev() {
            let (child, sc) = (&links[i + 1], w.sc[i + 1]);
            let p = child.pos;
            let rh = child.fixed.mul(&rz(sc, &w.comp_first[i + 1]));
            let child_inertia = if i + 1 == last {
                &child.inertia_const
            } else {
                &w.comp_inertia[i + 1]
            };
            let rot_inertia = child.fixed.sandwich(rz_sandwich(sc, child_inertia));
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
            let inertia = if j == last {
                &links[last].inertia_const
            } else {
                &w.comp_inertia[j]
            };
            let mut m = inertia.column(2).into_owned();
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
    pub(super) fn factor<const N: usize>(&self, w: &mut Work<T>) -> bool {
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
}

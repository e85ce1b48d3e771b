//! The kernel's forward dynamics: the bias `h` by the recursive Newton-Euler pass at
//! `q̈ = 0` (outward, then inward), then `q̈ = M⁻¹ (τ − h)` with the mass matrix of
//! [`super::mass`]. `#[inline(always)]`, like every pass.

use super::real::Real;
use super::rotation::{rz, rzt};
use super::{Kernel, Work};
use nalgebra::Vector3;

impl<T: Real> Kernel<T> {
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

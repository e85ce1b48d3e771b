//! [`Plant`] for [`RigidArm`]: lanes set, given their variants, reset, stepped and read.
//! A step flags the lanes given bad torques, then advances the others one at a time or in
//! groups (as the [`Grouping`] says), each over its substeps of RK4 and joint limits, each
//! lane with its own arm's kernel and torque limits while variants are set.

use super::dispatch::{Grouped, Grouping};
use super::kernel::{Kernel, Lanes, Real};
use super::limits::enforce_limits;
use super::{LaneArms, RigidArm};
use crate::plant::Plant;
use crate::variant::same_arms;
use cosim_bus::{check_lane_count, LaneVariant, PlantStatus};
use cosim_model::kinematics::MAX_JOINTS;

impl Plant for RigidArm {
    fn dof(&self) -> usize {
        self.model.dof()
    }

    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// A new lane count makes every lane nominal again (the variants no longer fit); the
    /// same count keeps the lanes' variants.
    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus> {
        if check_lane_count(lanes).is_err() {
            return Err(PlantStatus::BadLanes);
        }
        if lanes != self.poisoned.len() && self.lane_arms.take().is_some() {
            self.grouping.set_lane_kernels(&[]);
        }
        let dof = self.dof();
        self.q.clear();
        self.q.resize(lanes * dof, 0.0);
        self.qd.clear();
        self.qd.resize(lanes * dof, 0.0);
        self.poisoned.clear();
        self.poisoned.resize(lanes, false);
        self.sin_cos.clear();
        for _ in 0..lanes {
            self.sin_cos.extend_from_slice(&self.rest_sin_cos);
        }
        Ok(())
    }

    /// The kernels (one lane's and the groups') take the new gravity when it differs from
    /// theirs, bit for bit (so `-0.0` for `0.0` too); the lanes' states are kept.
    fn set_gravity(&mut self, gravity: [f64; 3]) -> Result<(), PlantStatus> {
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(PlantStatus::BadSpec);
        }
        if gravity.map(f64::to_bits) == self.options.gravity.map(f64::to_bits) {
            return Ok(());
        }
        self.options.gravity = gravity;
        self.kernel.set_gravity(gravity);
        if let Some(arms) = &mut self.lane_arms {
            for kernel in &mut arms.kernels {
                kernel.set_gravity(gravity);
            }
        }
        self.grouping.set_gravity(gravity);
        Ok(())
    }

    fn takes_variants(&self) -> bool {
        true
    }

    /// Lane `l`'s kernels (its own and its part of its group's) and torque limits become
    /// those of the model with `variants[l]` applied (see the module docs), under the
    /// plant's gravity; `None`: every lane the model again. The same variants as the last
    /// call's (bit for bit, in their arm's part) rebuild nothing; the lanes' states are
    /// kept. Refused with [`PlantStatus::BadSpec`], nothing changed, if there is not one
    /// variant per lane, a variant is out of range ([`LaneVariant::check`]) or its arm is
    /// not a valid model.
    fn set_variants(&mut self, variants: Option<&[LaneVariant]>) -> Result<(), PlantStatus> {
        let Some(variants) = variants else {
            if self.lane_arms.take().is_some() {
                self.grouping.set_lane_kernels(&[]);
            }
            return Ok(());
        };
        let dof = self.dof();
        if variants.len() != self.poisoned.len() {
            return Err(PlantStatus::BadSpec);
        }
        if let Some(arms) = &self.lane_arms {
            if same_arms(&arms.wire, variants, dof) {
                return Ok(());
            }
        }
        let arms = crate::variant::lane_arms(&self.model, variants)?;
        let kernels: Vec<Kernel> = arms
            .iter()
            .map(|arm| Kernel::new(arm, self.options.gravity))
            .collect();
        let torque_limits = arms
            .iter()
            .flat_map(|arm| arm.joints.iter().map(|j| j.torque_limit))
            .collect();
        self.grouping.set_lane_kernels(&kernels);
        self.lane_arms = Some(LaneArms {
            wire: variants.to_vec(),
            kernels,
            torque_limits,
        });
        Ok(())
    }

    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        let dof = self.dof();
        if lane >= self.poisoned.len() || q0.len() < dof || qd0.len() < dof {
            return;
        }
        let r = lane * dof..(lane + 1) * dof;
        self.q[r.clone()].copy_from_slice(&q0[..dof]);
        self.qd[r].copy_from_slice(&qd0[..dof]);
        self.poisoned[lane] = false;
        self.refresh_sin_cos(lane);
    }

    fn step(&mut self, tau: &[f64], dt: f64) {
        let dof = self.dof();
        let lanes = self.poisoned.len();
        // Flag the lanes given a missing or non-finite torque.
        for (l, poisoned) in self.poisoned.iter_mut().enumerate() {
            match tau.get(l * dof..(l + 1) * dof) {
                Some(t) if t.iter().all(|v| v.is_finite()) => {}
                _ => *poisoned = true,
            }
        }
        let mut grouping = std::mem::replace(&mut self.grouping, Grouping::Single);
        match &mut grouping {
            Grouping::Single => {
                for l in 0..lanes {
                    if !self.poisoned[l] {
                        self.step_lane(l, tau, dt);
                    }
                }
            }
            Grouping::Pairs(g) => self.step_groups(g, tau, dt),
            Grouping::Quads(g) => self.step_groups(g, tau, dt),
        }
        self.grouping = grouping;
    }

    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        let dof = self.dof();
        for (l, &poisoned) in self.poisoned.iter().enumerate() {
            let r = l * dof..(l + 1) * dof;
            let (q, qd) = (&mut q[r.clone()], &mut qd[r.clone()]);
            if poisoned {
                q.fill(f64::NAN);
                qd.fill(f64::NAN);
            } else {
                q.copy_from_slice(&self.q[r.clone()]);
                qd.copy_from_slice(&self.qd[r]);
            }
        }
    }

    /// The kept `[sin, cos]` of each lane's `q + offset` (NaN for a poisoned lane, as its
    /// state reads); false, and nothing written, if `sin_cos` is too short for them.
    fn joint_sin_cos(&self, sin_cos: &mut [f64]) -> bool {
        let dof = self.dof();
        let Some(sin_cos) = sin_cos.get_mut(..2 * self.poisoned.len() * dof) else {
            return false;
        };
        for (l, &poisoned) in self.poisoned.iter().enumerate() {
            let out = &mut sin_cos[2 * l * dof..2 * (l + 1) * dof];
            if poisoned {
                out.fill(f64::NAN);
            } else {
                for (o, sc) in out.chunks_exact_mut(2).zip(&self.sin_cos[l * dof..]) {
                    o.copy_from_slice(sc);
                }
            }
        }
        true
    }
}

impl RigidArm {
    /// Recomputes lane `l`'s kept `[sin, cos]` of `q + offset` from its state: the same
    /// `sin_cos` the start of its next RK4 step used to compute.
    fn refresh_sin_cos(&mut self, l: usize) {
        let dof = self.dof();
        let (q, sc) = (
            &self.q[l * dof..(l + 1) * dof],
            &mut self.sin_cos[l * dof..(l + 1) * dof],
        );
        for ((sc, &q), &o) in sc.iter_mut().zip(q).zip(&self.offsets) {
            let (s, c) = (q + o).sin_cos();
            *sc = [s, c];
        }
    }

    /// Lane `l`'s one-lane kernel: its own while variants are set, else the model's.
    fn lane_kernel<'a>(
        lane_arms: &'a Option<LaneArms>,
        nominal: &'a Kernel,
        l: usize,
    ) -> &'a Kernel {
        // A free function of the fields, so that callers keep `self.work` mutable.
        match lane_arms {
            Some(arms) => &arms.kernels[l],
            None => nominal,
        }
    }

    /// The held torques of lane `l`, clamped to its joints' limits, into `out`.
    fn clamped_torques(&self, l: usize, tau: &[f64], out: &mut [f64]) {
        let dof = self.dof();
        let limits = match &self.lane_arms {
            Some(arms) => &arms.torque_limits[l * dof..(l + 1) * dof],
            None => &self.torque_limits[..],
        };
        for ((o, &v), &limit) in out.iter_mut().zip(&tau[l * dof..(l + 1) * dof]).zip(limits) {
            *o = v.clamp(-limit, limit);
        }
    }

    /// Advances lane `l` (not flagged, torques finite) over `dt` on its own.
    fn step_lane(&mut self, l: usize, tau: &[f64], dt: f64) {
        let dof = self.dof();
        let substeps = self.options.substeps.max(1);
        let h = dt / f64::from(substeps);
        let mut clamped = [0.0; MAX_JOINTS];
        self.clamped_torques(l, tau, &mut clamped[..dof]);
        let r = l * dof..(l + 1) * dof;
        let (q, qd) = (&mut self.q[r.clone()], &mut self.qd[r]);
        let kernel = Self::lane_kernel(&self.lane_arms, &self.kernel, l);
        for (i, &[s, c]) in self.sin_cos[l * dof..(l + 1) * dof].iter().enumerate() {
            self.stages.set_start_sin_cos(i, [s, c]);
        }
        let mut ok = true;
        for sub in 0..substeps {
            ok &= (self.rk4)(
                kernel,
                &mut self.work,
                &mut self.stages,
                &self.offsets,
                q,
                qd,
                &clamped[..dof],
                h,
                sub == 0,
            );
            if self.options.joint_limits {
                ok &= enforce_limits(kernel, &mut self.work, &self.ranges, q, qd);
            }
        }
        if ok && q.iter().chain(qd.iter()).all(|v| v.is_finite()) {
            self.refresh_sin_cos(l);
        } else {
            self.poisoned[l] = true;
        }
    }

    /// Advances every lane not flagged, `G` at a time: lanes `first..first + G` share the
    /// parts of each number, a short last group is padded with copies of its first lane
    /// (computed, never written), and a lone last lane steps alone. A group whose
    /// dynamics fail in any lane is redone lane by lane (the same bits for the lanes that
    /// did not fail).
    fn step_groups<const G: usize>(&mut self, grouped: &mut Grouped<G>, tau: &[f64], dt: f64) {
        let lanes = self.poisoned.len();
        for first in (0..lanes).step_by(G) {
            let end = (first + G).min(lanes);
            if (first..end).all(|l| self.poisoned[l]) {
                continue;
            }
            if end - first == 1 {
                self.step_lane(first, tau, dt);
                continue;
            }
            let mut group = [first; G];
            for (g, l) in group.iter_mut().zip(first..end) {
                *g = l;
            }
            if !self.step_group(grouped, group, end - first, tau, dt) {
                for l in first..end {
                    if !self.poisoned[l] {
                        self.step_lane(l, tau, dt);
                    }
                }
            }
        }
    }

    /// Advances the lanes of `group` together over `dt`, each with its own arm; only the
    /// first `real` are written (the rest are padding), and a flagged lane is computed
    /// from rest on zero torques but not written. False, and nothing written, if the
    /// dynamics failed in any lane.
    fn step_group<const G: usize>(
        &mut self,
        grouped: &mut Grouped<G>,
        group: [usize; G],
        real: usize,
        tau: &[f64],
        dt: f64,
    ) -> bool {
        let dof = self.dof();
        let substeps = self.options.substeps.max(1);
        let h = dt / f64::from(substeps);
        let zero = Lanes::<G>::splat(0.0);
        let (mut q, mut qd, mut t) = ([zero; MAX_JOINTS], [zero; MAX_JOINTS], [zero; MAX_JOINTS]);
        let mut clamped = [0.0; MAX_JOINTS];
        let mut sc0 = [[zero; 2]; MAX_JOINTS];
        for (side, &l) in group.iter().enumerate() {
            // A flagged lane's state may be non-finite: it runs from rest instead.
            if self.poisoned[l] {
                for (sc, &[s, c]) in sc0.iter_mut().zip(&self.rest_sin_cos) {
                    (sc[0].0[side], sc[1].0[side]) = (s, c);
                }
                continue;
            }
            self.clamped_torques(l, tau, &mut clamped[..dof]);
            for i in 0..dof {
                q[i].0[side] = self.q[l * dof + i];
                qd[i].0[side] = self.qd[l * dof + i];
                t[i].0[side] = clamped[i];
                let [s, c] = self.sin_cos[l * dof + i];
                (sc0[i][0].0[side], sc0[i][1].0[side]) = (s, c);
            }
        }
        for (i, &sc) in sc0[..dof].iter().enumerate() {
            grouped.stages.set_start_sin_cos(i, sc);
        }
        // The group's kernel: lanes group[0]..group[0] + G are group group[0] / G.
        let kernel = match self.lane_arms {
            Some(_) => &grouped.lanes[group[0] / G],
            None => &grouped.kernel,
        };
        let mut ok = true;
        for sub in 0..substeps {
            ok &= (grouped.rk4)(
                kernel,
                &mut grouped.work,
                &mut grouped.stages,
                &self.offsets,
                &mut q[..dof],
                &mut qd[..dof],
                &t[..dof],
                h,
                sub == 0,
            );
            if self.options.joint_limits && ok {
                for (side, &l) in group[..real].iter().enumerate() {
                    let (mut ql, mut vl) = ([0.0; MAX_JOINTS], [0.0; MAX_JOINTS]);
                    for i in 0..dof {
                        ql[i] = q[i].0[side];
                        vl[i] = qd[i].0[side];
                    }
                    let (before_q, before_v) = (ql, vl);
                    ok &= enforce_limits(
                        Self::lane_kernel(&self.lane_arms, &self.kernel, l),
                        &mut self.work,
                        &self.ranges,
                        &mut ql[..dof],
                        &mut vl[..dof],
                    );
                    if ql != before_q || vl != before_v {
                        for i in 0..dof {
                            q[i].0[side] = ql[i];
                            qd[i].0[side] = vl[i];
                        }
                    }
                }
            }
            if !ok {
                return false;
            }
        }
        for (side, &l) in group[..real].iter().enumerate() {
            if self.poisoned[l] {
                continue;
            }
            let mut finite = true;
            for i in 0..dof {
                let (a, b) = (q[i].0[side], qd[i].0[side]);
                finite &= a.is_finite() && b.is_finite();
                self.q[l * dof + i] = a;
                self.qd[l * dof + i] = b;
            }
            if finite {
                self.refresh_sin_cos(l);
            } else {
                self.poisoned[l] = true;
            }
        }
        true
    }
}

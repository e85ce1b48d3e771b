//! The fuzzy PID of §2.3.2: a Mamdani FIS schedules each joint's PID gains online.
//!
//! Per joint `j` and control step:
//! 1. the error `e` and its rate `ec` are scaled into the FIS universe,
//!    `E = ke * e`, `EC = kec * ec` (clipped to the universe by the FIS);
//! 2. the FIS gives `(dKp, dKi, dKd)`;
//! 3. the gains are `Kp = Kp0 + kup dKp`, `Ki = Ki0 + kui dKi`, `Kd = Kd0 + kud dKd`,
//!    each clamped to be `>= 0`;
//! 4. the PID law of Eq. 13 with anti-windup and torque saturation ([`pid_step`]).
//!
//! One FIS serves all joints (the paper tunes one rule base); scale factors and base
//! gains are per joint (a layout may tie the scale factors together, see
//! [`FuzzyPidLayout`](crate::params::FuzzyPidLayout)).

use crate::fuzzy::{CompiledFis, Fis};
use crate::pid::{pid_step, PidGains, PidState};
use serde::{Deserialize, Serialize};

/// The five scale factors of the paper (§2.4.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScaleFactors {
    /// Error to FIS input: `E = ke * e`.
    pub ke: f64,
    /// Error rate to FIS input: `EC = kec * ec`.
    pub kec: f64,
    /// `Kp = Kp0 + kup * dKp`.
    pub kup: f64,
    /// `Ki = Ki0 + kui * dKi`.
    pub kui: f64,
    /// `Kd = Kd0 + kud * dKd`.
    pub kud: f64,
}

impl ScaleFactors {
    /// All five as an array in the order `ke, kec, kup, kui, kud`.
    pub fn to_array(self) -> [f64; 5] {
        [self.ke, self.kec, self.kup, self.kui, self.kud]
    }

    /// From an array in the order `ke, kec, kup, kui, kud`.
    pub fn from_array(a: [f64; 5]) -> Self {
        ScaleFactors {
            ke: a[0],
            kec: a[1],
            kup: a[2],
            kui: a[3],
            kud: a[4],
        }
    }
}

impl Default for ScaleFactors {
    /// All ones: the FIS works directly on `e`, `ec` and its outputs are added unscaled.
    fn default() -> Self {
        ScaleFactors {
            ke: 1.0,
            kec: 1.0,
            kup: 1.0,
            kui: 1.0,
            kud: 1.0,
        }
    }
}

/// Why a fuzzy PID cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FuzzyPidError {
    /// The FIS does not have inputs (e, ec) and outputs (dKp, dKi, dKd).
    #[error("`FuzzyPid`: the FIS needs 2 inputs (e, ec) and 3 outputs (dKp, dKi, dKd), got {inputs} and {outputs}")]
    FisShape {
        /// Inputs of the given FIS.
        inputs: usize,
        /// Outputs of the given FIS.
        outputs: usize,
    },
    /// Zero joints, or scale factors and base gains for different numbers of joints.
    #[error("`FuzzyPid`: expected {dof} {what}, got {got}")]
    Count {
        /// Joints (from the base gains).
        dof: usize,
        /// `"scale factor sets"`.
        what: &'static str,
        /// Number given.
        got: usize,
    },
    /// A gain or scale factor is negative, NaN or infinite.
    #[error("`FuzzyPid`: joint {joint}: {what} must be finite and >= 0, got {value}")]
    BadValue {
        /// Joint index.
        joint: usize,
        /// Which value.
        what: &'static str,
        /// The value.
        value: f64,
    },
}

/// Joints whose inferences [`FuzzyPid::gains_all`] computes together (one vector of
/// lanes per stage): a 6-DOF arm's joints all at once. The rest of a larger arm goes in
/// groups of 4, then 2, then 1. Six lanes in one pass measured about 9 % faster per
/// 6-DOF step than a pass of 4 and one of 2 (whose per-pass work does not shrink with
/// its lanes: 330 ns for 2 lanes against 410 for 4), and as fast as 8 lanes of which 2
/// are padding.
///
/// The lanes are one particle's joints, not one joint of several particles: a study tunes
/// each particle's rule consequents, so across particles a cell's output term differs
/// from lane to lane and the max-aggregation has no shared cell list to walk. Measured
/// by `cargo run --release -p cosim-controller --example lane_layouts`: even its floor
/// (masked, AVX2 intrinsics) is 2.4-5 times the aggregation of the joints layout, 50-90 ns
/// more per joint-inference of about 155, and the memberships gain nothing (one joint's
/// eight term slots already fill two AVX2 vectors).
pub const JOINT_LANES: usize = 6;

/// Joints [`FuzzyPid::step_all`] schedules per batch (its gains live on the stack).
const MAX_BATCH_JOINTS: usize = 16;

/// A fuzzy PID for `dof` joints. Immutable; the per-joint state is a [`PidState`].
#[derive(Clone, Debug)]
pub struct FuzzyPid {
    engine: CompiledFis,
    scales: Vec<ScaleFactors>,
    base: Vec<PidGains>,
    /// Whether the CPU has AVX2, for [`FuzzyPid::gains_all`] (results do not depend on it).
    avx2: bool,
}

impl FuzzyPid {
    /// Builds a fuzzy PID: one FIS for all joints, per joint scale factors and base gains
    /// (`scales.len() == base.len() == dof >= 1`).
    pub fn new(
        fis: &Fis,
        scales: Vec<ScaleFactors>,
        base: Vec<PidGains>,
    ) -> Result<Self, FuzzyPidError> {
        let (inputs, outputs) = (fis.inputs().len(), fis.outputs().len());
        if inputs != 2 || outputs != 3 {
            return Err(FuzzyPidError::FisShape { inputs, outputs });
        }
        let dof = base.len();
        if dof == 0 {
            return Err(FuzzyPidError::Count {
                dof: 1,
                what: "base gains (one per joint)",
                got: 0,
            });
        }
        if scales.len() != dof {
            return Err(FuzzyPidError::Count {
                dof,
                what: "scale factor sets",
                got: scales.len(),
            });
        }
        for (j, (s, g)) in scales.iter().zip(&base).enumerate() {
            let names = ["ke", "kec", "kup", "kui", "kud", "kp0", "ki0", "kd0"];
            let values = [s.ke, s.kec, s.kup, s.kui, s.kud, g.kp, g.ki, g.kd];
            for (what, value) in names.into_iter().zip(values) {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(FuzzyPidError::BadValue {
                        joint: j,
                        what,
                        value,
                    });
                }
            }
        }
        #[cfg(target_arch = "x86_64")]
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        Ok(FuzzyPid {
            engine: fis.compile(),
            scales,
            base,
            avx2,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.base.len()
    }

    /// The compiled FIS.
    pub fn engine(&self) -> &CompiledFis {
        &self.engine
    }

    /// Joint `joint`'s scale factors.
    pub fn scales(&self, joint: usize) -> ScaleFactors {
        self.scales[joint]
    }

    /// Joint `joint`'s base gains `Kp0, Ki0, Kd0`.
    pub fn base_gains(&self, joint: usize) -> PidGains {
        self.base[joint]
    }

    /// The gains the FIS schedules for joint `joint` at error `e` and error rate `ec`.
    ///
    /// # Panics
    /// If `joint >= dof()`.
    #[inline]
    pub fn gains(&self, joint: usize, e: f64, ec: f64) -> PidGains {
        let s = &self.scales[joint];
        let g0 = &self.base[joint];
        let [dkp, dki, dkd] = self.engine.infer_array::<2, 3>([s.ke * e, s.kec * ec]);
        PidGains {
            kp: (g0.kp + s.kup * dkp).max(0.0),
            ki: (g0.ki + s.kui * dki).max(0.0),
            kd: (g0.kd + s.kud * dkd).max(0.0),
        }
    }

    /// [`gains`](Self::gains) of every joint: `gains[j] = self.gains(j, e[j], ec[j])`,
    /// bit for bit, with the joints' inferences computed together
    /// ([`CompiledFis::infer_lanes`], in groups of [`JOINT_LANES`], then 4, 2 and 1).
    ///
    /// # Panics
    /// If a slice length differs from `dof()`.
    pub fn gains_all(&self, e: &[f64], ec: &[f64], gains: &mut [PidGains]) {
        let n = self.dof();
        assert!(
            e.len() == n && ec.len() == n && gains.len() == n,
            "FuzzyPid::gains_all: every slice must have {n} (dof) entries"
        );
        self.gains_from(0, e, ec, gains);
    }

    /// [`gains`](Self::gains) of joints `first..first + gains.len()`: `gains[k]` for joint
    /// `first + k` from `e[k]`, `ec[k]` (slices of one length).
    ///
    /// On x86-64 CPUs with AVX2 the same code runs compiled for AVX2 (four lanes per
    /// vector instead of two). Only the instruction set differs: the operations and
    /// their order are those of the portable build, IEEE-754 rounds each the same way,
    /// and no fused multiply-add is enabled, so the results are bit-identical.
    fn gains_from(&self, first: usize, e: &[f64], ec: &[f64], gains: &mut [PidGains]) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only if the running CPU has AVX2 (see `new`).
            unsafe { self.gains_from_avx2(first, e, ec, gains) };
            return;
        }
        self.gains_from_portable(first, e, ec, gains);
    }

    /// [`gains_from_portable`](Self::gains_from_portable) compiled with AVX2 enabled.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn gains_from_avx2(&self, first: usize, e: &[f64], ec: &[f64], gains: &mut [PidGains]) {
        self.gains_from_portable(first, e, ec, gains);
    }

    /// The body of [`gains_from`](Self::gains_from), inlined into each instruction-set
    /// build.
    #[inline(always)]
    fn gains_from_portable(&self, first: usize, e: &[f64], ec: &[f64], gains: &mut [PidGains]) {
        let n = gains.len();
        let mut k = 0;
        while n - k >= JOINT_LANES {
            self.gains_lanes::<JOINT_LANES>(first, k, e, ec, gains);
            k += JOINT_LANES;
        }
        if n - k >= 4 {
            self.gains_lanes::<4>(first, k, e, ec, gains);
            k += 4;
        }
        if n - k >= 2 {
            self.gains_lanes::<2>(first, k, e, ec, gains);
            k += 2;
        }
        if k < n {
            gains[k] = self.gains(first + k, e[k], ec[k]);
        }
    }

    /// [`gains`](Self::gains) of joints `first + k..first + k + W` (entries `k..k + W`
    /// of the slices), inferred together.
    #[inline(always)]
    fn gains_lanes<const W: usize>(
        &self,
        first: usize,
        k: usize,
        e: &[f64],
        ec: &[f64],
        gains: &mut [PidGains],
    ) {
        let joints = first + k..first + k + W;
        let (scales, base) = (&self.scales[joints.clone()], &self.base[joints]);
        let (e, ec, gains) = (&e[k..k + W], &ec[k..k + W], &mut gains[k..k + W]);
        let x = [
            std::array::from_fn(|l| scales[l].ke * e[l]),
            std::array::from_fn(|l| scales[l].kec * ec[l]),
        ];
        let [dkp, dki, dkd] = self.engine.infer_lanes::<W, 2, 3>(x);
        for (l, g) in gains.iter_mut().enumerate() {
            let (s, g0) = (&scales[l], &base[l]);
            *g = PidGains {
                kp: (g0.kp + s.kup * dkp[l]).max(0.0),
                ki: (g0.ki + s.kui * dki[l]).max(0.0),
                kd: (g0.kd + s.kud * dkd[l]).max(0.0),
            };
        }
    }

    /// One control step of joint `joint`: schedules the gains from `(e, ec)`, then applies
    /// the PID law of Eq. 13 ([`pid_step`]) with period `dt` and torque limit `u_max`.
    /// Returns the saturated torque and advances `state`.
    ///
    /// # Panics
    /// If `joint >= dof()`.
    #[inline]
    pub fn step(
        &self,
        joint: usize,
        e: f64,
        ec: f64,
        dt: f64,
        u_max: f64,
        state: &mut PidState,
    ) -> f64 {
        let g = self.gains(joint, e, ec);
        pid_step(&g, state, e, ec, dt, u_max)
    }

    /// One control step of all joints: `torque[j] = step(j, e[j], ec[j], dt, u_max[j], &mut state[j])`.
    ///
    /// # Panics
    /// If any slice length differs from `dof()`.
    pub fn step_all(
        &self,
        e: &[f64],
        ec: &[f64],
        dt: f64,
        u_max: &[f64],
        state: &mut [PidState],
        torque: &mut [f64],
    ) {
        let n = self.dof();
        assert!(
            e.len() == n
                && ec.len() == n
                && u_max.len() == n
                && state.len() == n
                && torque.len() == n,
            "FuzzyPid::step_all: every slice must have {n} (dof) entries"
        );
        let mut gains = [PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 0.0,
        }; MAX_BATCH_JOINTS];
        for start in (0..n).step_by(MAX_BATCH_JOINTS) {
            let joints = start..n.min(start + MAX_BATCH_JOINTS);
            let gains = &mut gains[..joints.len()];
            self.gains_from(joints.start, &e[joints.clone()], &ec[joints.clone()], gains);
            for (k, g) in gains.iter().enumerate() {
                let j = joints.start + k;
                torque[j] = pid_step(g, &mut state[j], e[j], ec[j], dt, u_max[j]);
            }
        }
    }

    /// A fresh state (zero integrals) for every joint.
    pub fn new_state(&self) -> Vec<PidState> {
        vec![PidState::default(); self.dof()]
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::fuzzy::default_fis;

    #[test]
    fn gains_are_base_plus_scaled_fis_output_and_never_negative() {
        let fis = default_fis();
        let s = ScaleFactors {
            ke: 10.0,
            kec: 2.0,
            kup: 5.0,
            kui: 1.0,
            kud: 0.5,
        };
        let base = vec![
            PidGains {
                kp: 100.0,
                ki: 10.0,
                kd: 1.0,
            },
            PidGains {
                kp: 0.0,
                ki: 0.0,
                kd: 0.0,
            },
        ];
        let pid = FuzzyPid::new(&fis, vec![s; 2], base).expect("valid");
        let [dkp, dki, dkd] = fis.compile().infer_array::<2, 3>([10.0 * 0.05, 2.0 * -0.3]);
        let g = pid.gains(0, 0.05, -0.3);
        assert_eq!(g.kp, 100.0 + 5.0 * dkp);
        assert_eq!(g.ki, 10.0 + dki);
        assert_eq!(g.kd, 1.0 + 0.5 * dkd);
        let g = pid.gains(1, 0.3, 0.3); // large e, ec: dKp < 0 clamps Kp at 0
        assert_eq!(g.kp, 0.0);
        let mut st = pid.new_state();
        let mut u = [0.0; 2];
        pid.step_all(
            &[0.05, 0.3],
            &[-0.3, 0.3],
            1e-3,
            &[50.0, 50.0],
            &mut st,
            &mut u,
        );
        let mut s0 = PidState::default();
        let want = crate::pid::pid_step(&pid.gains(0, 0.05, -0.3), &mut s0, 0.05, -0.3, 1e-3, 50.0);
        assert_eq!(u[0], want);
        assert_eq!(st[0], s0);
    }

    /// All joints at once (groups of lanes) are bit-identical to one joint at a time,
    /// for every joint count up to 16 (groups of 6, 4, 2 and a single).
    #[test]
    fn all_joints_at_once_match_one_joint_at_a_time() {
        let mut design = crate::fuzzy::SevenTermFis::default();
        design.outputs[1] = crate::params::Vertices::Free.decode(2.0, [1.2, 0.3, 0.7]);
        design.inputs[0] = crate::params::Vertices::Free.decode(1.5, [0.2, 0.9, 0.5]);
        design.weights[3][2] = 0.3;
        let fis = design.build().expect("valid");
        for dof in 1..=16usize {
            let scales: Vec<ScaleFactors> = (0..dof)
                .map(|j| ScaleFactors {
                    ke: 1.0 + j as f64,
                    kec: 0.5 + 0.25 * j as f64,
                    kup: 3.0,
                    kui: 0.5 * j as f64,
                    kud: 0.1,
                })
                .collect();
            let base = vec![
                PidGains {
                    kp: 20.0,
                    ki: 1.0,
                    kd: 0.5
                };
                dof
            ];
            let mut pid = FuzzyPid::new(&fis, scales, base).expect("valid");
            // The portable build and, where the CPU has it, the AVX2 one.
            pid.avx2 = dof % 2 == 0 && pid.avx2;
            for step in 0..20 {
                let e: Vec<f64> = (0..dof)
                    .map(|j| ((step * 7 + j * 3) as f64 * 0.37).sin() * 2.5)
                    .collect();
                let ec: Vec<f64> = (0..dof)
                    .map(|j| ((step * 5 + j * 11) as f64 * 0.21).cos() * 4.0)
                    .collect();
                let mut gains = vec![
                    PidGains {
                        kp: 0.0,
                        ki: 0.0,
                        kd: 0.0
                    };
                    dof
                ];
                pid.gains_all(&e, &ec, &mut gains);
                let (mut st_all, mut st_one) = (pid.new_state(), pid.new_state());
                let mut u_all = vec![0.0; dof];
                let u_max = vec![30.0; dof];
                pid.step_all(&e, &ec, 1e-3, &u_max, &mut st_all, &mut u_all);
                for j in 0..dof {
                    let want = pid.gains(j, e[j], ec[j]);
                    assert_eq!(gains[j], want, "dof {dof} joint {j}");
                    let u = pid.step(j, e[j], ec[j], 1e-3, 30.0, &mut st_one[j]);
                    assert_eq!(u_all[j].to_bits(), u.to_bits(), "dof {dof} joint {j}");
                }
                assert_eq!(st_all, st_one);
            }
        }
    }

    #[test]
    fn bad_configurations_are_rejected() {
        let fis = default_fis();
        let g = PidGains {
            kp: 1.0,
            ki: 0.0,
            kd: 0.0,
        };
        let err = FuzzyPid::new(&fis, vec![ScaleFactors::default(); 5], vec![g; 6]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "`FuzzyPid`: expected 6 scale factor sets, got 5"
        );
        let bad = PidGains { kp: -1.0, ..g };
        assert!(FuzzyPid::new(&fis, vec![ScaleFactors::default()], vec![bad]).is_err());
    }
}

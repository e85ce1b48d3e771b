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

/// A fuzzy PID for `dof` joints. Immutable; the per-joint state is a [`PidState`].
#[derive(Clone, Debug)]
pub struct FuzzyPid {
    engine: CompiledFis,
    scales: Vec<ScaleFactors>,
    base: Vec<PidGains>,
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
        Ok(FuzzyPid {
            engine: fis.compile(),
            scales,
            base,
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
        for j in 0..n {
            torque[j] = self.step(j, e[j], ec[j], dt, u_max[j], &mut state[j]);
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

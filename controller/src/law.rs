//! One lane's control law decoded from a study's parameters ([`LaneLaw`]): what the
//! controller process runs per lane, and what the controller FMU (`cosim export fmu
//! --controller`) runs, by the same code, so their torques agree bit for bit.

use crate::fuzzy_pid::FuzzyPid;
use crate::kind::{layout_from_flags, ControllerKind};
use crate::pid::{pid_step, PidGains, PidState};

/// The PID gains of every joint from `3 * dof` values (`kp, ki, kd` per joint), each
/// finite and not negative; `None` otherwise.
pub fn decode_pid_gains(values: &[f64]) -> Option<Vec<PidGains>> {
    if !values.len().is_multiple_of(3) {
        return None;
    }
    values
        .chunks_exact(3)
        .map(|v| {
            let g = PidGains {
                kp: v[0],
                ki: v[1],
                kd: v[2],
            };
            let ok = [g.kp, g.ki, g.kd]
                .iter()
                .all(|x| x.is_finite() && *x >= 0.0);
            ok.then_some(g)
        })
        .collect()
}

/// One lane's law: a PID per joint, or one fuzzy PID of all joints.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum LaneLaw {
    /// PID gains per joint.
    Pid(Vec<PidGains>),
    /// The fuzzy PID.
    Fuzzy(FuzzyPid),
}

impl LaneLaw {
    /// The law of `kind` for `dof` joints from one particle's `params`, the fuzzy
    /// layout given by its wire flags (`cosim_controller::kind::layout_flags`), decoded as
    /// the controller process decodes them; why not, in words.
    pub fn decode(
        kind: ControllerKind,
        dof: usize,
        layout_flags: u32,
        params: &[f64],
    ) -> Result<Self, String> {
        match kind {
            ControllerKind::Pid => {
                if params.len() != 3 * dof {
                    return Err(format!(
                        "a PID of {dof} joints takes {} parameters, got {}",
                        3 * dof,
                        params.len()
                    ));
                }
                decode_pid_gains(params)
                    .map(LaneLaw::Pid)
                    .ok_or_else(|| "a PID gain is negative or not finite".to_string())
            }
            ControllerKind::FuzzyPid => {
                let layout = layout_from_flags(dof, layout_flags);
                layout
                    .validate()
                    .map_err(|e| format!("the fuzzy PID's layout: {e}"))?;
                if layout.len() != params.len() || params.is_empty() {
                    return Err(format!(
                        "the fuzzy PID's layout takes {} parameters, got {}",
                        layout.len(),
                        params.len()
                    ));
                }
                layout
                    .decode(params)
                    .map(LaneLaw::Fuzzy)
                    .map_err(|e| format!("the fuzzy PID's parameters: {e}"))
            }
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        match self {
            LaneLaw::Pid(g) => g.len(),
            LaneLaw::Fuzzy(f) => f.dof(),
        }
    }

    /// One control step of every joint: the torques for errors `e = q_ref - q` and rates
    /// `ec = qd_ref - qd`, saturated at `u_max`, the integrals in `states` advanced.
    ///
    /// # Panics
    /// If a slice's length is not the law's DOF.
    pub fn step(
        &self,
        e: &[f64],
        ec: &[f64],
        dt: f64,
        u_max: &[f64],
        states: &mut [PidState],
        tau: &mut [f64],
    ) {
        match self {
            LaneLaw::Pid(gains) => {
                for j in 0..gains.len() {
                    tau[j] = pid_step(&gains[j], &mut states[j], e[j], ec[j], dt, u_max[j]);
                }
            }
            LaneLaw::Fuzzy(f) => f.step_all(e, ec, dt, u_max, states, tau),
        }
    }
}

//! The lock-step exchange of one worker: the two halves a worker is made of
//! ([`PlantNode`], [`ControllerNode`]) and the coordinator's view of a worker
//! ([`Exchange`]), implemented over iceoryx2 ([`crate::shm`]) and in-process
//! ([`crate::inproc`]).
//!
//! The step protocol, the same for both transports (zero-order hold):
//!
//! ```text
//! plant:      begin(spec) ; write_state -> y_0
//! for k in 0..steps:
//!   controller: step(k, y_k) -> u_k
//!   plant:      advance(u_k) ; write_state -> y_k+1
//! controller: finish(y_steps) ; write_result -> result
//! ```
//!
//! Both transports call the very same node code on the same numbers, which is what makes
//! their objectives bit-identical.

use crate::error::ExchangeError;
use crate::wire::{EpisodeResult, EpisodeSpec, ParamsHeader, PlantStatus, WorkerStatus};

/// The plant half of a worker.
pub trait PlantNode {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// A short name for logs and the hello message.
    fn name(&self) -> String;
    /// Starts an episode: resets `spec.lanes` lanes to `spec.q0`, `spec.qd0`.
    fn begin(&mut self, spec: &EpisodeSpec) -> Result<(), PlantStatus>;
    /// Writes the state of every lane, lane-major (`lanes * dof` each).
    fn write_state(&self, q: &mut [f64], qd: &mut [f64]);
    /// Writes `sin` then `cos` of every lane's joint angles plus their D-H offsets, as
    /// [`StateBatch::sin_cos`](crate::StateBatch::sin_cos) lays them out (`2 * lanes *
    /// dof`), bit for bit what `f64::sin_cos` gives for the state just written, and
    /// returns true; or returns false (the default) when the plant does not have them at
    /// hand, and the controller computes what it needs itself. Either way the episode's
    /// results are the same, bit for bit.
    fn write_joint_sin_cos(&self, sin_cos: &mut [f64]) -> bool {
        let _ = sin_cos;
        false
    }
    /// Holds `tau` (lane-major) over one control period and advances every lane.
    fn advance(&mut self, tau: &[f64]) -> Result<(), PlantStatus>;
    /// Whether [`PlantNode::begin`] applies each lane's plant variant
    /// ([`EpisodeSpec::variant`]). The default, false, has every episode with variants
    /// refused with [`PlantStatus::VariantsUnsupported`] before `begin`: a plant never
    /// runs the nominal arm for a variant it ignored.
    fn takes_variants(&self) -> bool {
        false
    }
}

/// The controller half of a worker.
pub trait ControllerNode {
    /// Starts an episode: builds each lane's controller from its parameters.
    fn begin(
        &mut self,
        spec: &EpisodeSpec,
        params: &ParamsHeader,
        values: &[f64],
        reference: &Reference,
    ) -> Result<(), WorkerStatus>;
    /// Observes `y_k` (`q`, `qd`, lane-major) and writes `u_k` into `tau`.
    fn step(&mut self, k: usize, q: &[f64], qd: &[f64], tau: &mut [f64]);
    /// [`ControllerNode::step`] given also the plant's sines and cosines of the joint
    /// angles (see [`PlantNode::write_joint_sin_cos`]), if it sent them. What the
    /// transports call; the default ignores them. A controller that uses them must give
    /// the same bits as without them.
    fn step_with_sin_cos(
        &mut self,
        k: usize,
        q: &[f64],
        qd: &[f64],
        sin_cos: Option<&[f64]>,
        tau: &mut [f64],
    ) {
        let _ = sin_cos;
        self.step(k, q, qd, tau);
    }
    /// Observes the final state `y_steps`.
    fn finish(&mut self, q: &[f64], qd: &[f64]);
    /// Fills the per-lane part of `result` (`n_objectives`, `lane_status`, `objectives`)
    /// for the episode just finished.
    fn write_result(&self, result: &mut EpisodeResult);
    /// Whether [`ControllerNode::begin`] applies the sensor part (noise, delay) of each
    /// lane's variant ([`EpisodeSpec::variant`]). The default, false, has every episode
    /// whose variants have noise or delay refused with
    /// [`WorkerStatus::VariantsUnsupported`] before `begin`.
    fn takes_variants(&self) -> bool {
        false
    }
}

/// Whether `plant` may begin `spec`: it takes variants, or the episode has none.
pub fn plant_takes(spec: &EpisodeSpec, plant: &impl PlantNode) -> Result<(), PlantStatus> {
    if spec.variants != 0 && !plant.takes_variants() {
        return Err(PlantStatus::VariantsUnsupported);
    }
    Ok(())
}

/// Whether `controller` may begin `spec`: it takes variants, or no lane's variant has
/// noise or delay.
pub fn controller_takes(
    spec: &EpisodeSpec,
    controller: &impl ControllerNode,
) -> Result<(), WorkerStatus> {
    let lanes = (spec.lanes as usize).min(crate::MAX_LANES);
    if spec.variants != 0
        && !controller.takes_variants()
        && spec.variant[..lanes].iter().any(|v| !v.ideal_sensing())
    {
        return Err(WorkerStatus::VariantsUnsupported);
    }
    Ok(())
}

/// A reference trajectory sampled at the control period.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Tag episodes refer to.
    pub tag: u64,
    /// Sample period (s).
    pub dt: f64,
    /// Number of steps (`steps + 1` samples).
    pub steps: usize,
    /// Number of joints.
    pub dof: usize,
    /// For each sample k: `q_ref[k][0..dof]` then `qd_ref[k][0..dof]`.
    pub data: Vec<f64>,
    /// The arm's kinematic chain as the controller reads it (`cosim_model`'s
    /// `Chain::to_wire`), or empty: no tool measures. At most [`crate::MAX_KINEMATICS`].
    pub kinematics: Vec<f64>,
}

impl Reference {
    /// Checks that `data` has `(steps + 1) * dof * 2` finite values.
    pub fn validate(&self) -> Result<(), ExchangeError> {
        if self.dof == 0 || self.dof > crate::MAX_DOF {
            return Err(ExchangeError::Invalid(format!(
                "reference has {} joints; 1 to {} are allowed",
                self.dof,
                crate::MAX_DOF
            )));
        }
        let want = self
            .steps
            .checked_add(1)
            .and_then(|n| n.checked_mul(self.dof * 2))
            .unwrap_or(usize::MAX);
        if self.data.len() != want {
            return Err(ExchangeError::BadLen {
                what: "reference samples".into(),
                expected: want,
                got: self.data.len(),
            });
        }
        if self.kinematics.len() > crate::MAX_KINEMATICS {
            return Err(ExchangeError::Invalid(format!(
                "reference carries {} kinematics values; at most {} are allowed",
                self.kinematics.len(),
                crate::MAX_KINEMATICS
            )));
        }
        if !self
            .data
            .iter()
            .chain(&self.kinematics)
            .all(|v| v.is_finite())
            || !self.dt.is_finite()
            || self.dt <= 0.0
        {
            return Err(ExchangeError::Invalid(
                "reference holds a non-finite value or dt <= 0".into(),
            ));
        }
        Ok(())
    }

    /// `q_ref` at sample k.
    #[inline]
    pub fn q(&self, k: usize) -> &[f64] {
        let base = k * self.dof * 2;
        &self.data[base..base + self.dof]
    }

    /// `qd_ref` at sample k.
    #[inline]
    pub fn qd(&self, k: usize) -> &[f64] {
        let base = k * self.dof * 2 + self.dof;
        &self.data[base..base + self.dof]
    }
}

/// Per-lane controller parameters of one episode.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// Header; `episode`, `lanes` and `n_params` must match the episode and `values`.
    pub header: ParamsHeader,
    /// `lanes * n_params` values, lane-major.
    pub values: Vec<f64>,
}

/// The coordinator's view of one worker: run episodes on it.
pub trait Exchange {
    /// Hands the run's reference trajectory to the worker (before its first episode).
    fn set_reference(&mut self, reference: &Reference) -> Result<(), ExchangeError>;
    /// Runs one episode and returns its result.
    fn run_episode(
        &mut self,
        spec: &EpisodeSpec,
        params: &Params,
    ) -> Result<Box<EpisodeResult>, ExchangeError>;
}

/// Checks the fields of an episode spec that size or index anything (lanes, joints) or
/// drive the loop (steps, dt), and its gravity (finite), on whichever side receives it:
/// what is wrong, in words.
pub fn check_spec(spec: &EpisodeSpec) -> Result<(), String> {
    if spec.command != crate::Command::Run as u32 {
        return Err(format!("episode has unknown command {}", spec.command));
    }
    let lanes = spec.lanes as usize;
    crate::check_lane_count(lanes).map_err(|e| e.to_string())?;
    if spec.dof == 0 || spec.dof as usize > crate::MAX_DOF {
        return Err(format!(
            "episode has {} joints; 1 to {} are allowed",
            spec.dof,
            crate::MAX_DOF
        ));
    }
    if !(spec.dt > 0.0 && spec.dt.is_finite()) || spec.steps == 0 {
        return Err(format!(
            "episode needs a finite dt > 0 and at least one step (dt {}, {} steps)",
            spec.dt, spec.steps
        ));
    }
    if !spec.gravity.iter().all(|g| g.is_finite()) {
        return Err(format!(
            "episode has a non-finite gravity {:?} (m/s²)",
            spec.gravity
        ));
    }
    match spec.variants {
        0 => {}
        1 => {
            for v in &spec.variant[..lanes] {
                v.check(spec.dof as usize)?;
            }
        }
        other => return Err(format!("episode has an unknown variants flag {other}")),
    }
    Ok(())
}

/// Checks an episode request before it is sent anywhere.
pub fn validate_request(spec: &EpisodeSpec, params: &Params) -> Result<(), ExchangeError> {
    check_spec(spec).map_err(ExchangeError::Invalid)?;
    let lanes = spec.lanes as usize;
    let h = &params.header;
    if h.episode != spec.episode || h.lanes != spec.lanes {
        return Err(ExchangeError::Invalid(
            "parameters are for another episode or lane count".into(),
        ));
    }
    let want = lanes * h.n_params as usize;
    if params.values.len() != want {
        return Err(ExchangeError::BadLen {
            what: "parameter values".into(),
            expected: want,
            got: params.values.len(),
        });
    }
    Ok(())
}

/// Checks an episode's result, as received, against the episode that was asked for,
/// before anything indexes with its counts: same episode and lane count, a known status,
/// and for a run episode 1 to [`crate::MAX_OBJECTIVES`] objectives, a known status and
/// finite objectives on every lane. `peer` names the sender in the error.
pub fn validate_result(
    spec: &EpisodeSpec,
    result: &EpisodeResult,
    peer: &str,
) -> Result<(), ExchangeError> {
    let bad = |what: String| ExchangeError::Malformed {
        peer: peer.to_owned(),
        what: format!("result of episode {}: {what}", spec.episode),
    };
    if result.episode != spec.episode {
        return Err(bad(format!("it names episode {}", result.episode)));
    }
    if result.lanes != spec.lanes {
        return Err(bad(format!(
            "{} lanes where {} were asked for",
            result.lanes, spec.lanes
        )));
    }
    let Some(status) = WorkerStatus::from_wire(result.status) else {
        return Err(bad(format!("unknown status {}", result.status)));
    };
    if status != WorkerStatus::Ok {
        return Ok(());
    }
    let n = result.n_objectives as usize;
    if n == 0 || n > crate::MAX_OBJECTIVES {
        return Err(bad(format!(
            "{n} objectives per lane; 1 to {} are allowed",
            crate::MAX_OBJECTIVES
        )));
    }
    let lanes = spec.lanes as usize;
    for l in 0..lanes {
        if crate::LaneStatus::from_wire(result.lane_status[l]).is_none() {
            return Err(bad(format!(
                "lane {l} has unknown status {}",
                result.lane_status[l]
            )));
        }
        if let Some(v) = result.objectives[l * n..(l + 1) * n]
            .iter()
            .find(|v| !v.is_finite())
        {
            return Err(bad(format!("lane {l} has a non-finite objective ({v})")));
        }
    }
    Ok(())
}

/// A zero-filled wire value on the heap (wire types are large: up to 66 KB). It is
/// allocated zeroed, never built on the stack.
pub fn zeroed_box<T: bytemuck::Zeroable>() -> Box<T> {
    bytemuck::zeroed_box()
}

/// A result for an episode that failed as a whole.
pub fn failed_result(
    spec: &EpisodeSpec,
    status: WorkerStatus,
    step: u32,
    detail: u32,
) -> Box<EpisodeResult> {
    let mut r = zeroed_box::<EpisodeResult>();
    r.episode = spec.episode;
    r.lanes = spec.lanes;
    r.status = status as u32;
    r.fail_step = step;
    r.detail = detail;
    r
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::{LaneStatus, MAX_DOF, MAX_LANES};

    fn spec(lanes: u32, dof: u32) -> Box<EpisodeSpec> {
        let mut s = zeroed_box::<EpisodeSpec>();
        s.episode = 7;
        s.command = crate::Command::Run as u32;
        s.lanes = lanes;
        s.dof = dof;
        s.dt = 1e-3;
        s.steps = 10;
        s
    }

    fn ok_result(spec: &EpisodeSpec) -> Box<EpisodeResult> {
        let mut r = failed_result(spec, WorkerStatus::Ok, 0, 0);
        r.n_objectives = 2;
        r
    }

    #[test]
    fn specs_out_of_range_are_refused_in_words() {
        assert!(check_spec(&spec(16, 6)).is_ok());
        for (lanes, dof) in [
            (0, 6),
            (MAX_LANES as u32 + 1, 6),
            (16, 0),
            (16, MAX_DOF as u32 + 1),
        ] {
            let why = check_spec(&spec(lanes, dof)).unwrap_err();
            assert!(why.contains("lanes") || why.contains("joints"), "{why}");
        }
        let mut s = spec(1, 1);
        s.dt = f64::NAN;
        assert!(check_spec(&s).is_err());
        s.dt = 1e-3;
        s.steps = 0;
        assert!(check_spec(&s).is_err());
        s.steps = 1;
        s.command = 99;
        assert!(check_spec(&s).is_err());
        s.command = crate::Command::Run as u32;
        s.gravity = [0.0, -9.81, 1.5];
        assert!(check_spec(&s).is_ok());
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            s.gravity = [0.0, 0.0, bad];
            let why = check_spec(&s).unwrap_err();
            assert!(why.contains("gravity"), "{why}");
        }
    }

    #[test]
    fn results_that_disagree_with_their_episode_are_refused() {
        let s = spec(16, 1);
        assert!(validate_result(&s, &ok_result(&s), "c").is_ok());
        for lanes in [15, 17, 300, u32::MAX] {
            let mut r = ok_result(&s);
            r.lanes = lanes;
            let e = validate_result(&s, &r, "c").unwrap_err();
            assert!(matches!(e, ExchangeError::Malformed { .. }), "{e}");
            assert!(
                e.to_string().contains("lanes where 16 were asked for"),
                "{e}"
            );
        }
        let mut r = ok_result(&s);
        r.episode = 8;
        assert!(validate_result(&s, &r, "c").is_err());
        let mut r = ok_result(&s);
        r.n_objectives = 99;
        assert!(validate_result(&s, &r, "c").is_err());
        let mut r = ok_result(&s);
        r.lane_status[15] = 42;
        assert!(validate_result(&s, &r, "c").is_err());
        r.lane_status[15] = LaneStatus::Diverged as u32;
        r.objectives[2 * 15 + 1] = f64::INFINITY;
        assert!(validate_result(&s, &r, "c").is_err());
        // Lanes past the episode's are not looked at.
        let mut r = ok_result(&s);
        r.lane_status[16] = 42;
        r.objectives[2 * 16] = f64::NAN;
        assert!(validate_result(&s, &r, "c").is_ok());
        // A failed episode carries no objectives to check.
        let mut r = failed_result(&s, WorkerStatus::PlantTimeout, 3, 0);
        r.n_objectives = 99;
        assert!(validate_result(&s, &r, "c").is_ok());
        r.status = 99;
        assert!(validate_result(&s, &r, "c").is_err());
    }

    #[test]
    fn a_reference_whose_sizes_overflow_is_refused_not_a_panic() {
        let r = Reference {
            tag: 1,
            dt: 1e-3,
            steps: usize::MAX,
            dof: 1,
            data: vec![0.0; 4],
            kinematics: Vec::new(),
        };
        assert!(r.validate().is_err());
        let ok = Reference {
            steps: 1,
            ..r.clone()
        };
        assert!(ok.validate().is_ok());
        let long = Reference {
            kinematics: vec![0.0; crate::MAX_KINEMATICS + 1],
            ..ok.clone()
        };
        assert!(long.validate().is_err());
        let nan = Reference {
            kinematics: vec![f64::NAN],
            ..ok
        };
        assert!(nan.validate().is_err());
        let r = Reference {
            dof: 17,
            steps: 1,
            ..r
        };
        assert!(r.validate().is_err());
    }
}

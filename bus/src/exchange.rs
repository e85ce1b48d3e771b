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
    /// Holds `tau` (lane-major) over one control period and advances every lane.
    fn advance(&mut self, tau: &[f64]) -> Result<(), PlantStatus>;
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
    /// Observes the final state `y_steps`.
    fn finish(&mut self, q: &[f64], qd: &[f64]);
    /// Fills the per-lane part of `result` (`n_objectives`, `lane_status`, `objectives`)
    /// for the episode just finished.
    fn write_result(&self, result: &mut EpisodeResult);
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
}

impl Reference {
    /// Checks that `data` has `(steps + 1) * dof * 2` finite values.
    pub fn validate(&self) -> Result<(), ExchangeError> {
        let want = (self.steps + 1) * self.dof * 2;
        if self.data.len() != want {
            return Err(ExchangeError::BadLen {
                what: "reference samples".into(),
                expected: want,
                got: self.data.len(),
            });
        }
        if !self.data.iter().all(|v| v.is_finite()) || !self.dt.is_finite() || self.dt <= 0.0 {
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

/// Checks an episode request before it is sent anywhere.
pub fn validate_request(spec: &EpisodeSpec, params: &Params) -> Result<(), ExchangeError> {
    let lanes = spec.lanes as usize;
    crate::check_lane_count(lanes).map_err(|e| ExchangeError::Invalid(e.to_string()))?;
    if spec.dof == 0 || spec.dof as usize > crate::MAX_DOF {
        return Err(ExchangeError::Invalid(format!(
            "episode has {} joints; 1 to {} are allowed",
            spec.dof,
            crate::MAX_DOF
        )));
    }
    if !(spec.dt > 0.0 && spec.dt.is_finite()) || spec.steps == 0 {
        return Err(ExchangeError::Invalid(
            "episode needs dt > 0 and at least one step".into(),
        ));
    }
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

//! A study as a [`Problem`]: each point is a controller's parameters, each evaluation a
//! full closed-loop episode lane on the ensemble.

use super::checkpoint::Journal;
use super::config::{ControllerChoice, RunConfig};
use super::ensemble::{Ensemble, EnsembleSetup, Job};
use super::error::CoordinatorError;
use super::reference::build_reference;
use cosim_bus::{
    zeroed_box, Command, EpisodeResult, EpisodeSpec, LaneStatus, LaneVariant, Params, ParamsHeader,
    Reference, WorkerStatus,
};
use cosim_controller::objectives::{ObjectiveValues, COUNT, PENALTY};
use cosim_controller::ControllerKind;
use cosim_model::model::ArmModel;
use cosim_swarm::problem::{Batch, Bound, EvalStatus, Evaluation, Problem, ProblemError};
use serde::{Deserialize, Serialize};

/// Tag of the study's reference trajectory.
const REFERENCE_TAG: u64 = 1;

/// The values every evaluation reports, one per `cosim_controller::objectives::Objective`
/// (in `result.json` an object keyed by the objectives' names).
pub type Objectives = ObjectiveValues;

/// One evaluation, as written to `result.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationRecord {
    /// Iteration (0 = the initial population).
    pub iteration: usize,
    /// Index of the particle in its iteration's batch.
    pub particle: usize,
    /// The controller parameters.
    pub params: Vec<f64>,
    /// What the episode measured.
    pub objectives: Objectives,
    /// How far it is from meeting the study's constraints: the sum of the normalised
    /// excesses (0: feasible, and always 0 without constraints; files of earlier releases
    /// have none).
    #[serde(default)]
    pub violation: f64,
    /// How it ended.
    pub status: EvalStatus,
    /// For a failed evaluation (status `failed`): why its episode kept failing its worker.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// What one point's evaluation gave (see [`ArmStudy::evaluate_points_why`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PointOutcome {
    /// Every measure of its episode.
    pub objectives: Objectives,
    /// How it ended.
    pub status: EvalStatus,
    /// For a failed point: why.
    pub reason: Option<String>,
    /// Its constraint violation (0: feasible).
    pub violation: f64,
}

/// The closed-loop problem of a run; owns nothing but its description and the records.
pub struct ArmStudy<'e> {
    config: RunConfig,
    arm: ArmModel,
    reference: Reference,
    bounds: Vec<Bound>,
    ensemble: &'e mut Ensemble,
    /// The plant variants every point is scored on, in the wire's form (empty: the
    /// nominal plant only; see [`cosim_model::variant`]).
    variants: Vec<LaneVariant>,
    next_episode: u64,
    /// Every evaluation so far, in order.
    pub records: Vec<EvaluationRecord>,
    /// Where each batch's records are written as it completes (a run with a checkpoint).
    journal: Option<Journal>,
}

/// The arm a study simulates.
pub fn study_arm(config: &RunConfig) -> Result<ArmModel, CoordinatorError> {
    config
        .study
        .arm_model()
        .map_err(|e| CoordinatorError::Other(format!("study.model: {e}")))
}

/// The fuzzy-PID layout of a study.
pub fn fuzzy_layout(config: &RunConfig, dof: usize) -> cosim_controller::FuzzyPidLayout {
    let f = &config.study.fuzzy;
    cosim_controller::kind::layout_from_flags(
        dof,
        cosim_controller::kind::layout_flags(f.groups, f.shared_scales, f.vertices),
    )
}

/// The decision space of a study: PID gains per joint, or the fuzzy-PID layout, within
/// `study.bounds` (given or derived from `arm`, the study's arm as [`study_arm`] read it
/// once; see [`super::bounds`]).
pub fn study_bounds(config: &RunConfig, arm: &ArmModel) -> Vec<Bound> {
    let dof = arm.dof();
    // `validate` refuses bounds that do not fit the arm; derived ones always do.
    let b = config
        .study
        .bounds
        .effective(arm, config.study.dt)
        .unwrap_or_else(|_| super::bounds::derived_bounds(arm, config.study.dt));
    let joint = |j: usize| b.gains[j.min(b.gains.len().saturating_sub(1))];
    match config.study.controller {
        ControllerChoice::Pid => (0..dof)
            .flat_map(|j| joint(j).map(|[lo, hi]| Bound::new(lo, hi)))
            .collect(),
        ControllerChoice::FuzzyPid => {
            let layout = fuzzy_layout(config, dof).with_bounds(cosim_controller::ParamBounds {
                scales: b.scales,
                domain: b.domain,
                base_gains: joint(0),
            });
            let (lo, hi) = layout.bounds();
            let mut bounds: Vec<Bound> = lo
                .into_iter()
                .zip(hi)
                .map(|(l, h)| Bound::new(l, h))
                .collect();
            // The base gains are the layout's last group (`cosim_controller::params`):
            // per joint `Kp0, Ki0, Kd0`, each joint its own ranges.
            if layout.groups.base_gains {
                let first = bounds.len() - 3 * dof;
                for (j, chunk) in bounds[first..].chunks_exact_mut(3).enumerate() {
                    for (slot, [lo, hi]) in chunk.iter_mut().zip(joint(j)) {
                        *slot = Bound::new(lo, hi);
                    }
                }
            }
            bounds
        }
    }
}

/// The wire header fields `(controller, layout)` of a study.
pub fn controller_code(config: &RunConfig) -> (u32, u32) {
    match config.study.controller {
        ControllerChoice::Pid => (ControllerKind::Pid as u32, 0),
        ControllerChoice::FuzzyPid => {
            let f = &config.study.fuzzy;
            (
                ControllerKind::FuzzyPid as u32,
                cosim_controller::kind::layout_flags(f.groups, f.shared_scales, f.vertices),
            )
        }
    }
}

/// What starting the ensemble of a study needs.
pub fn ensemble_setup(
    config: &RunConfig,
    arm: &ArmModel,
) -> Result<(EnsembleSetup, Reference), CoordinatorError> {
    let reference =
        build_reference(&config.study, arm, REFERENCE_TAG).map_err(CoordinatorError::Other)?;
    let n_params = study_bounds(config, arm).len();
    let setup = EnsembleSetup {
        config: config.ensemble.clone(),
        arm: arm.clone(),
        // A model file's arm goes by content, so a file changed mid-run cannot split the
        // plants; a built-in one by name.
        plant_arm: match &config.study.model {
            None => vec!["--arm".into(), config.study.arm.name().into()],
            Some(_) => vec![
                "--model-json".into(),
                serde_json::to_string(arm).map_err(|e| CoordinatorError::Other(e.to_string()))?,
            ],
        },
        plant: config.study.plant_source(),
        reference: reference.clone(),
        max_param_values: config.ensemble.lanes * n_params,
    };
    Ok((setup, reference))
}

/// The spec of episode `episode` of a study: `lanes` lanes of `arm` under `config`'s
/// control period and length, each lane starting on the reference's first sample. The one
/// place an episode of a study is described (the study and the ensemble benchmark use it).
pub fn episode_spec(
    config: &RunConfig,
    arm: &ArmModel,
    reference: &Reference,
    episode: u64,
    lanes: usize,
) -> Box<cosim_bus::EpisodeSpec> {
    let dof = arm.dof();
    let mut spec = zeroed_box::<cosim_bus::EpisodeSpec>();
    spec.episode = episode;
    spec.reference = reference.tag;
    spec.dt = config.study.dt;
    spec.gravity = config.study.gravity();
    spec.command = Command::Run as u32;
    spec.lanes = lanes as u32;
    spec.dof = dof as u32;
    spec.steps = config.study.steps() as u32;
    for (limit, joint) in spec.torque_limit.iter_mut().zip(&arm.joints) {
        *limit = joint.torque_limit;
    }
    for l in 0..lanes {
        spec.q0[l * dof..(l + 1) * dof].copy_from_slice(reference.q(0));
        spec.qd0[l * dof..(l + 1) * dof].copy_from_slice(reference.qd(0));
    }
    spec
}

/// Gives the lanes of `spec` their plant variants, one per lane (`variants.len()` equal to
/// its lanes); none (empty) leaves every lane the nominal plant.
pub fn set_lane_variants(spec: &mut EpisodeSpec, variants: &[LaneVariant]) {
    if variants.is_empty() {
        return;
    }
    spec.variants = 1;
    for (slot, v) in spec.variant.iter_mut().zip(variants) {
        *slot = *v;
    }
}

impl<'e> ArmStudy<'e> {
    /// A study of `config` tracking `reference`, evaluated on `ensemble`.
    pub fn new(
        config: &RunConfig,
        arm: ArmModel,
        reference: Reference,
        ensemble: &'e mut Ensemble,
    ) -> Self {
        let bounds = study_bounds(config, &arm);
        Self {
            variants: config.study.lane_variants(&arm),
            config: config.clone(),
            arm,
            reference,
            bounds,
            ensemble,
            next_episode: 1,
            records: Vec::new(),
            journal: None,
        }
    }

    /// Writes the records of every batch to `journal` as the batch completes, before the
    /// swarm's state that counts them (see [`super::checkpoint`]).
    pub(crate) fn with_journal(mut self, journal: Journal) -> Self {
        self.journal = Some(journal);
        self
    }

    /// Evaluates `points` (every objective's value each), `lanes` per episode.
    pub fn evaluate_points(
        &mut self,
        points: &[Vec<f64>],
    ) -> Result<Vec<(Objectives, EvalStatus)>, CoordinatorError> {
        Ok(self
            .evaluate_points_why(points)?
            .into_iter()
            .map(|p| (p.objectives, p.status))
            .collect())
    }

    /// [`Self::evaluate_points`], with each point's constraint violation and the reason
    /// of each point that failed (status [`EvalStatus::Failed`]: its episode kept failing
    /// its worker; objectives hold [`PENALTY`]). With plant variants, each point's
    /// outcome is aggregated over them (see [`ArmStudy::evaluate_on_variants`]).
    pub fn evaluate_points_why(
        &mut self,
        points: &[Vec<f64>],
    ) -> Result<Vec<PointOutcome>, CoordinatorError> {
        let lanes = self.evaluate_lanes(points)?;
        Ok(match self.variants.len() {
            0 => lanes,
            k => lanes
                .chunks(k)
                .map(|l| super::robust::aggregate(&self.config, l))
                .collect(),
        })
    }

    /// Each point's outcome on each of the study's plant variants, in the variants'
    /// order (one, the nominal plant's, without variants): what
    /// [`ArmStudy::evaluate_points_why`] aggregates.
    pub fn evaluate_on_variants(
        &mut self,
        points: &[Vec<f64>],
    ) -> Result<Vec<Vec<PointOutcome>>, CoordinatorError> {
        let k = self.variants.len().max(1);
        Ok(self
            .evaluate_lanes(points)?
            .chunks(k)
            .map(<[PointOutcome]>::to_vec)
            .collect())
    }

    /// Every lane's outcome: each point on each variant, point-major.
    fn evaluate_lanes(
        &mut self,
        points: &[Vec<f64>],
    ) -> Result<Vec<PointOutcome>, CoordinatorError> {
        // At most `lanes` per episode, in rounds of one episode per worker, the points
        // spread evenly over the episodes: 200 points on 2 workers x 64 lanes are four
        // episodes of 50 (two rounds, every worker busy in both), not 64, 64, 64 and 8
        // (one worker idle most of the second round). The workers are those serving now,
        // local and remote. The results do not depend on how a batch is split.
        //
        // With plant variants, every point is K lanes, one per variant (point-major: lane
        // g is point g / K on variant g % K), spread like points.
        let k = self.variants.len().max(1);
        let total = points.len() * k;
        let lanes = balanced_lanes(total, self.ensemble.capacity(), self.config.ensemble.lanes);
        let n_params = self.bounds.len();
        let mut jobs = Vec::new();
        for first in (0..total).step_by(lanes) {
            let n = lanes.min(total - first);
            let mut spec = episode_spec(
                &self.config,
                &self.arm,
                &self.reference,
                self.next_episode,
                n,
            );
            if !self.variants.is_empty() {
                let of_lanes: Vec<LaneVariant> =
                    (first..first + n).map(|g| self.variants[g % k]).collect();
                set_lane_variants(&mut spec, &of_lanes);
            }
            self.next_episode += 1;
            let (controller, layout) = controller_code(&self.config);
            let header = ParamsHeader {
                episode: spec.episode,
                lanes: n as u32,
                n_params: n_params as u32,
                controller,
                layout,
            };
            let values = (first..first + n)
                .flat_map(|g| points[g / k].iter().copied())
                .collect();
            jobs.push(Job {
                spec,
                params: Params { header, values },
            });
        }
        let lanes_of: Vec<usize> = jobs.iter().map(|j| j.spec.lanes as usize).collect();
        let outcomes = self.ensemble.run(jobs)?;
        let mut out = Vec::with_capacity(points.len());
        for (outcome, &lanes) in outcomes.iter().zip(&lanes_of) {
            let r = &outcome.result;
            // The ensemble checked the result against its spec; the lane count is the
            // one sent, never the one received.
            if r.lanes as usize != lanes || outcome.failures.len() != lanes {
                return Err(CoordinatorError::Other(format!(
                    "episode {} came back with {} lanes, {lanes} were sent",
                    r.episode, r.lanes
                )));
            }
            let all_failed = outcome.failures.iter().all(Option::is_some);
            if !all_failed {
                check_episode(r, &self.arm)?;
            }
            for (l, failure) in outcome.failures.iter().enumerate() {
                if let Some(reason) = failure {
                    let objectives = ObjectiveValues([PENALTY; COUNT]);
                    let joints = vec![PENALTY; self.arm.dof()];
                    out.push(PointOutcome {
                        violation: self
                            .config
                            .study
                            .constraints
                            .violation(&objectives, &joints),
                        objectives,
                        status: EvalStatus::Failed,
                        reason: Some(reason.clone()),
                    });
                    continue;
                }
                let objectives = ObjectiveValues::from_result(r, l).ok_or_else(|| {
                    CoordinatorError::Other(format!(
                        "episode {} has no objectives for lane {l}",
                        r.episode
                    ))
                })?;
                let joints = ObjectiveValues::joint_maxima(r, l)
                    .filter(|j| j.len() == self.arm.dof())
                    .ok_or_else(|| {
                        CoordinatorError::Other(format!(
                            "episode {} carries {} values per lane, not the {} measures and {} \
                             joint errors of this arm: is the controller of another release?",
                            r.episode,
                            r.n_objectives,
                            COUNT,
                            self.arm.dof()
                        ))
                    })?;
                let status = match LaneStatus::from_wire(r.lane_status[l]) {
                    Some(LaneStatus::Ok) => EvalStatus::Ok,
                    _ => EvalStatus::Diverged,
                };
                out.push(PointOutcome {
                    violation: self.config.study.constraints.violation(&objectives, joints),
                    objectives,
                    status,
                    reason: None,
                });
            }
        }
        if let Some(reason) = out
            .iter()
            .all(|p| p.status == EvalStatus::Failed)
            .then(|| out.first().and_then(|p| p.reason.clone()))
            .flatten()
        {
            return Err(CoordinatorError::Other(format!(
                "every one of the {} particles of the batch failed, so the worker is broken, not the particles: {reason}",
                out.len()
            )));
        }
        Ok(out)
    }
}

/// Lanes per episode for a batch of `points` on `workers` workers of at most `max_lanes`
/// lanes each: the fewest rounds of one episode per worker that hold the batch, the
/// points spread evenly over their episodes (so every worker has the same load in every
/// round, give or take one lane).
pub(crate) fn balanced_lanes(points: usize, workers: usize, max_lanes: usize) -> usize {
    let (workers, max_lanes) = (workers.max(1), max_lanes.max(1));
    let rounds = points.div_ceil(workers * max_lanes).max(1);
    points.div_ceil(rounds * workers).clamp(1, max_lanes)
}

/// What a failed episode's result says, in words: what happened and what to do.
pub(super) fn status_words(r: &EpisodeResult) -> String {
    let (step, episode) = (r.fail_step, r.episode);
    match WorkerStatus::from_wire(r.status) {
        Some(WorkerStatus::PlantTimeout) => format!(
            "the plant sent no state for {} ms at step {step} of episode {episode} (it is alive but silent); is it a cosim plant? raise --step-timeout if its steps are that slow",
            r.detail
        ),
        Some(WorkerStatus::PlantDead) => format!(
            "the plant process died at step {step} of episode {episode}"
        ),
        Some(WorkerStatus::PlantAbsent) => format!(
            "the plant sent no state for {} ms at step {step} of episode {episode}, and no iceoryx2 node of the plant's name exists: its process died, or it runs under another node name (a plant's node must be named cosim-plant-w<worker>)",
            r.detail
        ),
        Some(WorkerStatus::DofMismatch) => format!(
            "the plant has {} joints, not the study arm's; start a plant for the study's arm",
            r.detail
        ),
        Some(WorkerStatus::BadState) => format!(
            "the plant sent a malformed state at step {step} of episode {episode} (wrong episode, step, sizes or time)"
        ),
        Some(WorkerStatus::PlantRefused) => {
            let why = match cosim_bus::PlantStatus::from_wire(r.detail) {
                Some(cosim_bus::PlantStatus::BadLanes) => "it cannot hold that many lanes".into(),
                Some(cosim_bus::PlantStatus::BadTorque) => "a torque sample was malformed".into(),
                Some(cosim_bus::PlantStatus::BadSpec) => "the episode was malformed".into(),
                Some(cosim_bus::PlantStatus::Internal) => "it failed internally".into(),
                Some(cosim_bus::PlantStatus::VariantsUnsupported) => "it cannot apply the study's plant variants (study.robust: payload, link masses, damping, armature, torque limits): give it a plant that takes variants (the built-in rigid and rapier plants do), or start a new run with study.robust.variants = 0".into(),
                Some(cosim_bus::PlantStatus::GravityUnsupported) => "it cannot apply the study's gravity (study.gravity, --gravity): give it a plant that models gravity (a resumed run may change --plant-cmd), or, if the arm should have none, start a new run with study.gravity = [0, 0, 0] (a resumed run keeps its study)".into(),
                _ => format!("plant status {}", r.detail),
            };
            format!("the plant refused episode {episode} at step {step}: {why}")
        }
        Some(WorkerStatus::BadParams) => {
            "the controller could not build a controller from the parameters".into()
        }
        Some(WorkerStatus::NoReference) => {
            "the controller has no matching reference trajectory".into()
        }
        Some(WorkerStatus::BadSpec) => format!(
            "the controller refused episode {episode} as malformed; are the coordinator and the controller the same cosim version?"
        ),
        Some(WorkerStatus::VariantsUnsupported) => format!(
            "the controller refused episode {episode}: it cannot apply the sensor noise and delay of the study's plant variants (study.robust.noise_q, noise_qd, delay); use cosim's own controller, or leave those out"
        ),
        Some(WorkerStatus::Ok) => format!(
            "the result carries {} objectives, expected {COUNT}",
            r.n_objectives
        ),
        None => format!("unknown episode status {}", r.status),
    }
}

/// Turns a failed episode into an error that says what happened and what to do.
fn check_episode(r: &EpisodeResult, arm: &ArmModel) -> Result<(), CoordinatorError> {
    let status = WorkerStatus::from_wire(r.status);
    let per_lane = COUNT + arm.dof();
    if status == Some(WorkerStatus::Ok) && r.n_objectives as usize == per_lane {
        return Ok(());
    }
    let message = match status {
        Some(WorkerStatus::Ok) => format!(
            "episode {} carries {} values per lane, not the {COUNT} measures and {} joint \
             errors this build's controller sends: is the controller of another release?",
            r.episode,
            r.n_objectives,
            arm.dof()
        ),
        Some(WorkerStatus::DofMismatch) => format!(
            "the plant has {} joints but the arm `{}` has {}; start a plant for this arm",
            r.detail,
            arm.name,
            arm.dof()
        ),
        _ => status_words(r),
    };
    Err(CoordinatorError::Other(message))
}

impl Problem for ArmStudy<'_> {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }

    fn n_objectives(&self) -> usize {
        self.config.study.objectives().len()
    }

    fn evaluate(&mut self, batch: &Batch<'_>) -> Result<Vec<Evaluation>, ProblemError> {
        let results = match self.evaluate_points_why(batch.points) {
            Ok(r) => r,
            Err(CoordinatorError::Interrupted) => return Err(ProblemError::Interrupted),
            Err(e) => return Err(ProblemError::Failed(Box::new(e))),
        };
        super::checkpoint::fault_point("evaluated");
        let first = self.records.len();
        let mut out = Vec::with_capacity(results.len());
        for (particle, (outcome, params)) in results.into_iter().zip(batch.points).enumerate() {
            let PointOutcome {
                objectives,
                status,
                reason,
                violation,
            } = outcome;
            self.records.push(EvaluationRecord {
                iteration: batch.iteration,
                particle,
                params: params.clone(),
                objectives,
                violation,
                status,
                reason,
            });
            let values = self
                .config
                .study
                .objectives()
                .iter()
                .map(|&o| objectives[o])
                .collect();
            out.push(Evaluation {
                objectives: values,
                status,
                violation,
            });
        }
        if let Some(journal) = &self.journal {
            journal
                .write_batch(first, &self.records[first..])
                .map_err(|e| ProblemError::Failed(Box::new(e)))?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::balanced_lanes;

    #[test]
    fn batches_are_spread_evenly_over_rounds_of_workers() {
        assert_eq!(balanced_lanes(200, 2, 64), 50); // 4 episodes, not 64+64+64+8
        assert_eq!(balanced_lanes(256, 2, 64), 64);
        assert_eq!(balanced_lanes(129, 2, 64), 33); // 33+33+33+30
        assert_eq!(balanced_lanes(10, 2, 64), 5);
        assert_eq!(balanced_lanes(1, 4, 64), 1);
        assert_eq!(balanced_lanes(0, 2, 64), 1);
        assert_eq!(balanced_lanes(300, 1, 1), 1);
        for points in 1..400 {
            for workers in 1..4 {
                let lanes = balanced_lanes(points, workers, 64);
                let episodes = points.div_ceil(lanes);
                assert!(lanes <= 64);
                // Never more rounds than the fewest possible.
                assert_eq!(
                    episodes.div_ceil(workers),
                    points.div_ceil(workers * 64),
                    "{points} points on {workers} workers"
                );
            }
        }
    }
}

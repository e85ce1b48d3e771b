//! Replays one controller of a study with full traces: the study's own episode (the same
//! spec, reference, plant engine and controller code, in-process), with the controller
//! wrapped in a `Recorder` that notes what passes through it each step. Nothing on the
//! hot path changes: the recorder calls the real controller and only copies its inputs and
//! outputs.
//!
//! The in-process transport gives objectives bit-identical to the shared-memory one, so the
//! replayed objectives must equal the study's recorded ones exactly; [`replay_point`]
//! fails if they do not.

use super::traces::Trace;
use anyhow::{bail, Context};
use cosim_bus::inproc::InprocWorker;
use cosim_bus::{
    ControllerNode, EpisodeResult, EpisodeSpec, Exchange, LaneStatus, LaneVariant, Params,
    ParamsHeader, Reference, WorkerStatus,
};
use cosim_controller::objectives::{Objective, ObjectiveValues};
use cosim_controller::TrackingController;
use cosim_model::kinematics::{Chain, Frame};
use cosim_optimizer::coordinator::{
    build_reference, controller_code, episode_spec, set_lane_variants, study_arm, Best,
    PointOutcome, RunConfig,
};
use cosim_plant::PlantAdapter;
use cosim_swarm::problem::EvalStatus;

/// Tag of the replay's reference (any tag: the replay's worker holds only this one).
const REPLAY_TAG: u64 = 1;

/// What the recorder notes per step, lane 0 (a replay runs one lane).
#[derive(Debug, Default)]
struct Tape {
    q_ref: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    e: Vec<f64>,
    tau: Vec<f64>,
}

/// A controller node that runs `inner` and records `y_k`, `u_k` and the reference it
/// tracked at every step.
struct Recorder<'t, C> {
    inner: C,
    tape: &'t mut Tape,
    reference: Option<Reference>,
    dof: usize,
}

impl<C: ControllerNode> ControllerNode for Recorder<'_, C> {
    fn begin(
        &mut self,
        spec: &EpisodeSpec,
        params: &ParamsHeader,
        values: &[f64],
        reference: &Reference,
    ) -> Result<(), WorkerStatus> {
        self.inner.begin(spec, params, values, reference)?;
        self.dof = spec.dof as usize;
        self.reference = Some(reference.clone());
        *self.tape = Tape::default();
        Ok(())
    }

    fn step(&mut self, k: usize, q: &[f64], qd: &[f64], tau: &mut [f64]) {
        self.step_with_sin_cos(k, q, qd, None, tau);
    }

    fn step_with_sin_cos(
        &mut self,
        k: usize,
        q: &[f64],
        qd: &[f64],
        sin_cos: Option<&[f64]>,
        tau: &mut [f64],
    ) {
        self.inner.step_with_sin_cos(k, q, qd, sin_cos, tau);
        let (dof, t) = (self.dof, &mut *self.tape);
        let Some(r) = self.reference.as_ref() else {
            return;
        };
        let q_ref = r.q(k);
        t.q_ref.extend_from_slice(q_ref);
        t.q.extend_from_slice(&q[..dof]);
        t.qd.extend_from_slice(&qd[..dof]);
        t.e.extend(q_ref.iter().zip(&q[..dof]).map(|(r, q)| r - q));
        t.tau.extend_from_slice(&tau[..dof]);
    }

    fn finish(&mut self, q: &[f64], qd: &[f64]) {
        self.inner.finish(q, qd);
    }

    fn write_result(&self, result: &mut EpisodeResult) {
        self.inner.write_result(result);
    }

    fn takes_variants(&self) -> bool {
        self.inner.takes_variants()
    }
}

/// Runs `params` through the study `config`'s episode in-process and returns the trace
/// and the objectives the controller reported: the nominal plant's episode, whether or not
/// the study has plant variants.
pub fn replay(config: &RunConfig, params: &[f64]) -> anyhow::Result<(Trace, ObjectiveValues)> {
    let (trace, outcome) = replay_on(config, params, None)?;
    Ok((trace, outcome.objectives))
}

/// [`replay`] on the plant variant `variant` (`None`: the nominal plant), with the
/// episode's outcome as the study scores it (its violation of the study's constraints,
/// and whether it diverged).
pub fn replay_on(
    config: &RunConfig,
    params: &[f64],
    variant: Option<LaneVariant>,
) -> anyhow::Result<(Trace, PointOutcome)> {
    let arm = study_arm(config)?;
    let dof = arm.dof();
    let reference = build_reference(&config.study, &arm, REPLAY_TAG)
        .map_err(|e| anyhow::anyhow!("the study's reference: {e}"))?;
    let chain = Chain::new(&arm).context("the study's arm")?;
    let plant = config
        .study
        .plant_source()
        .build(arm.clone())
        .map_err(anyhow::Error::msg)
        .context("building the plant")?;
    let mut spec = episode_spec(config, &arm, &reference, 1, 1);
    if let Some(v) = variant {
        set_lane_variants(&mut spec, &[v]);
    }
    let (controller, layout) = controller_code(config);
    let header = ParamsHeader {
        episode: spec.episode,
        lanes: 1,
        n_params: params.len() as u32,
        controller,
        layout,
    };
    let mut tape = Tape::default();
    let result = {
        let recorder = Recorder {
            inner: TrackingController::new(),
            tape: &mut tape,
            reference: None,
            dof,
        };
        let mut worker = InprocWorker::new(PlantAdapter::new(plant), recorder);
        worker.set_reference(&reference)?;
        worker.run_episode(
            &spec,
            &Params {
                header,
                values: params.to_vec(),
            },
        )?
    };
    if WorkerStatus::from_wire(result.status) != Some(WorkerStatus::Ok) {
        bail!(
            "the replay failed (episode status {}): the parameters do not make a controller of this study",
            result.status
        );
    }
    let objectives = ObjectiveValues::from_result(&result, 0).context("no lane in the replay")?;
    let joints = ObjectiveValues::joint_maxima(&result, 0).context("no lane in the replay")?;
    let diverged = LaneStatus::from_wire(result.lane_status[0]) != Some(LaneStatus::Ok);
    let outcome = PointOutcome {
        objectives,
        status: if diverged {
            EvalStatus::Diverged
        } else {
            EvalStatus::Ok
        },
        reason: None,
        violation: config.study.constraints.violation(&objectives, joints),
    };
    let mut trace = Trace::new(dof);
    let steps = tape.q.len() / dof;
    let mm = |f: &Frame| [f.pos.x * 1000.0, f.pos.y * 1000.0, f.pos.z * 1000.0];
    for k in 0..steps {
        let s = k * dof..(k + 1) * dof;
        trace.t.push(k as f64 * config.study.dt);
        let at_ref = chain.fk_frame(&tape.q_ref[s.clone()]);
        let at = chain.fk_frame(&tape.q[s]);
        trace.ee_ref.push(mm(&at_ref));
        trace.ee.push(mm(&at));
        trace.dev.push((at.pos - at_ref.pos).norm() * 1000.0);
    }
    trace.q_ref = tape.q_ref;
    trace.q = tape.q;
    trace.qd = tape.qd;
    trace.e = tape.e;
    trace.tau = tape.tau;
    if diverged && variant.is_none() {
        tracing::warn!("the replayed controller diverged");
    }
    Ok((trace, outcome))
}

/// Replays `params` on each of `variants` and gives each episode's trace and outcome, in
/// order.
pub fn replay_variants(
    config: &RunConfig,
    params: &[f64],
    variants: &[LaneVariant],
) -> anyhow::Result<Vec<(Trace, PointOutcome)>> {
    variants
        .iter()
        .map(|v| {
            replay_on(config, params, Some(*v))
                .with_context(|| format!("replaying on plant variant {}", v.index))
        })
        .collect()
}

/// Replays `point` of the run `config` and checks that its objectives equal the recorded
/// ones bit for bit.
///
/// With plant variants, the recorded objectives are the aggregate over them: the point is
/// replayed on every variant of the study and their aggregate is compared; the trace is the
/// nominal plant's.
pub fn replay_point(config: &RunConfig, label: &str, point: &Best) -> anyhow::Result<Trace> {
    let (trace, mut objectives) =
        replay(config, &point.params).with_context(|| format!("replaying point {label}"))?;
    if config.study.robust.is_on() {
        let arm = study_arm(config)?;
        let on = replay_variants(config, &point.params, &config.study.lane_variants(&arm))
            .with_context(|| format!("replaying point {label}"))?;
        let outcomes: Vec<PointOutcome> = on.into_iter().map(|(_, o)| o).collect();
        objectives = cosim_optimizer::coordinator::robust::aggregate(config, &outcomes).objectives;
    }
    // A point of an earlier release lacks the later measures (NaN): those are not compared.
    let differ: Vec<String> = Objective::ALL
        .iter()
        .filter(|&&o| point.objectives.has(o))
        .filter(|&&o| objectives[o].to_bits() != point.objectives[o].to_bits())
        .map(|&o| {
            format!(
                "{} {} (study) vs {} (replay)",
                o.name(),
                point.objectives[o],
                objectives[o]
            )
        })
        .collect();
    if !differ.is_empty() {
        bail!(
            "point {label}: the replay does not reproduce the study's objectives: {}. The replay runs {} in-process, as the config says; was result.json written by another version of cosim, or edited? (A result.json from before the engines has no `plant_engine` in its study; it ran rapier, and `\"plant_engine\": \"rapier\"` must be added to its study.)",
            differ.join("; "),
            config.study.plant_label()
        );
    }
    Ok(trace)
}

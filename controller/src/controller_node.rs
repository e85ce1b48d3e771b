//! The controller half of a worker: one control law per joint per lane, tracking the
//! reference, accumulating the objectives.

use crate::fuzzy_pid::FuzzyPid;
use crate::kind::{layout_from_flags, ControllerKind};
use crate::objectives::{tool_deviation, Accumulator, COUNT};
use crate::pid::{pid_step, PidGains, PidState};
use crate::sensor::Sensor;
use cosim_bus::{
    ControllerNode, EpisodeResult, EpisodeSpec, LaneStatus, ParamsHeader, Reference, WorkerStatus,
    MAX_DOF,
};
use cosim_model::kinematics::Chain;
use cosim_model::nalgebra::Vector3;

/// The arm's kinematics from the reference, and the tool point of the reference path at
/// every sample: what the tool measures compare the plant's tool point with.
#[derive(Debug)]
struct ToolPath {
    chain: Chain,
    points: Vec<Vector3<f64>>,
}

impl ToolPath {
    /// The tool path of `reference`, or `None` if it carries no kinematics; an error if
    /// its kinematics are malformed or name another number of joints.
    fn of(reference: &Reference) -> Result<Option<Self>, WorkerStatus> {
        if reference.kinematics.is_empty() {
            return Ok(None);
        }
        let chain =
            Chain::from_wire(&reference.kinematics).map_err(|_| WorkerStatus::NoReference)?;
        if chain.dof() != reference.dof {
            return Err(WorkerStatus::NoReference);
        }
        let points = (0..=reference.steps)
            .map(|k| chain.fk_frame(reference.q(k)).pos)
            .collect();
        Ok(Some(Self { chain, points }))
    }
}

/// The control law of every lane of an episode.
#[derive(Debug, Default)]
enum Law {
    /// No episode yet.
    #[default]
    None,
    /// PID gains per lane and joint (lane-major).
    Pid(Vec<PidGains>),
    /// One fuzzy PID (all its joints) per lane.
    Fuzzy(Vec<FuzzyPid>),
}

/// Tracks the reference with a PID (or fuzzy PID) per joint per lane; see the crate docs.
#[derive(Debug, Default)]
pub struct TrackingController {
    dof: usize,
    lanes: usize,
    dt: f64,
    torque_limit: Vec<f64>,
    law: Law,
    states: Vec<PidState>,
    acc: Vec<Accumulator>,
    reference: Option<Reference>,
    tool: Option<ToolPath>,
    steps: usize,
    /// Each lane's imperfect sensors (noise, delay) of its plant variant; `None`: the law
    /// reads the true state.
    sensors: Vec<Option<Sensor>>,
}

impl TrackingController {
    /// A controller waiting for its first episode.
    pub fn new() -> Self {
        Self::default()
    }

    fn decode_pid(&mut self, values: &[f64], n_params: usize) -> Result<(), WorkerStatus> {
        if n_params != 3 * self.dof {
            return Err(WorkerStatus::BadParams);
        }
        let gains = crate::law::decode_pid_gains(values).ok_or(WorkerStatus::BadParams)?;
        self.law = Law::Pid(gains);
        Ok(())
    }

    fn decode_fuzzy(
        &mut self,
        values: &[f64],
        n_params: usize,
        flags: u32,
    ) -> Result<(), WorkerStatus> {
        let layout = layout_from_flags(self.dof, flags);
        if layout.validate().is_err() || layout.len() != n_params || n_params == 0 {
            return Err(WorkerStatus::BadParams);
        }
        let mut lanes = Vec::with_capacity(self.lanes);
        for v in values.chunks_exact(n_params) {
            lanes.push(layout.decode(v).map_err(|_| WorkerStatus::BadParams)?);
        }
        self.law = Law::Fuzzy(lanes);
        Ok(())
    }
}

impl ControllerNode for TrackingController {
    fn begin(
        &mut self,
        spec: &EpisodeSpec,
        params: &ParamsHeader,
        values: &[f64],
        reference: &Reference,
    ) -> Result<(), WorkerStatus> {
        // Nothing below indexes with the spec's counts before they are checked.
        cosim_bus::check_spec(spec).map_err(|_| WorkerStatus::BadSpec)?;
        self.dof = spec.dof as usize;
        self.lanes = spec.lanes as usize;
        self.dt = spec.dt;
        if reference.dof != self.dof
            || reference.steps < spec.steps as usize
            || reference.dt != spec.dt
        {
            return Err(WorkerStatus::NoReference);
        }
        if self.reference.as_ref().map(|r| r.tag) != Some(reference.tag) {
            self.tool = ToolPath::of(reference)?;
            self.reference = Some(reference.clone());
        }
        self.steps = spec.steps as usize;
        self.torque_limit = spec.torque_limit[..self.dof].to_vec();
        if self.torque_limit.iter().any(|u| u.is_nan() || *u <= 0.0) {
            return Err(WorkerStatus::BadParams);
        }
        match ControllerKind::from_wire(params.controller) {
            Some(ControllerKind::Pid) => self.decode_pid(values, params.n_params as usize)?,
            Some(ControllerKind::FuzzyPid) => {
                self.decode_fuzzy(values, params.n_params as usize, params.layout)?
            }
            None => return Err(WorkerStatus::BadParams),
        }
        let n = self.lanes * self.dof;
        self.states.clear();
        self.states.resize(n, PidState::default());
        self.acc.clear();
        self.acc.resize(self.lanes, Accumulator::default());
        self.sensors.clear();
        if spec.variants != 0 {
            self.sensors.extend(
                spec.variant[..self.lanes]
                    .iter()
                    .map(|v| Sensor::of(v, self.dof)),
            );
        }
        Ok(())
    }

    fn takes_variants(&self) -> bool {
        true
    }

    fn step(&mut self, k: usize, q: &[f64], qd: &[f64], tau: &mut [f64]) {
        self.step_with_sin_cos(k, q, qd, None, tau);
    }

    /// The plant's sines and cosines, where it sent them, stand in for the tool-path
    /// check's own `sin_cos` (the same bits): a lane group's are used if every one is
    /// finite and within `[-1, 1]`, else the check computes its own from `q`.
    fn step_with_sin_cos(
        &mut self,
        k: usize,
        q: &[f64],
        qd: &[f64],
        sin_cos: Option<&[f64]>,
        tau: &mut [f64],
    ) {
        let Some(r) = self.reference.as_ref() else {
            tau.fill(0.0);
            return;
        };
        let (q_ref, qd_ref) = (r.q(k), r.qd(k));
        let t = k as f64 * self.dt;
        let dof = self.dof;
        // The lanes whose tool point this step measures, taken four at a time after the
        // loop (`Chain::tool_points`, bit-identical to one at a time).
        let mut tool_lanes = [0u16; cosim_bus::MAX_LANES];
        let mut n_tool = 0;
        for l in 0..self.lanes {
            let acc = &mut self.acc[l];
            let lane = l * dof..(l + 1) * dof;
            if !acc.diverged
                && !(q[lane.clone()]
                    .iter()
                    .chain(&qd[lane.clone()])
                    .all(|v| v.is_finite()))
            {
                acc.diverged = true;
            }
            if acc.diverged {
                tau[lane].fill(0.0);
                continue;
            }
            // What the law measures: the true state, or the lane's sensors' reading of it.
            let (mut qm, mut qdm) = ([0.0f64; MAX_DOF], [0.0f64; MAX_DOF]);
            let (q_seen, qd_seen) = match self.sensors.get_mut(l).and_then(Option::as_mut) {
                Some(sensor) => {
                    sensor.measure(k, &q[lane.clone()], &qd[lane.clone()], &mut qm, &mut qdm);
                    (&qm[..dof], &qdm[..dof])
                }
                None => (&q[lane.clone()], &qd[lane.clone()]),
            };
            if let Law::Fuzzy(lanes) = &self.law {
                // All joints of the lane at once: their inferences share the lane's FIS
                // and run as vectors of joints (bit-identical to one joint at a time).
                let mut e = [0.0f64; MAX_DOF];
                let mut ec = [0.0f64; MAX_DOF];
                for j in 0..dof {
                    e[j] = q_ref[j] - q_seen[j];
                    ec[j] = qd_ref[j] - qd_seen[j];
                }
                lanes[l].step_all(
                    &e[..dof],
                    &ec[..dof],
                    self.dt,
                    &self.torque_limit,
                    &mut self.states[lane.clone()],
                    &mut tau[lane.clone()],
                );
                for j in 0..dof {
                    // The measures are of the true error, whatever the law saw.
                    let e = q_ref[j] - q[l * dof + j];
                    let u = tau[l * dof + j];
                    acc.add(t, self.dt, e, u);
                    acc.add_joint(j, e, u, self.torque_limit[j]);
                }
            } else {
                for j in 0..dof {
                    let i = l * dof + j;
                    let e = q_ref[j] - q_seen[j];
                    let ec = qd_ref[j] - qd_seen[j];
                    let u_max = self.torque_limit[j];
                    let u = match &self.law {
                        Law::Pid(gains) => {
                            pid_step(&gains[i], &mut self.states[i], e, ec, self.dt, u_max)
                        }
                        Law::Fuzzy(_) | Law::None => 0.0,
                    };
                    tau[i] = u;
                    let e = q_ref[j] - q[i];
                    acc.add(t, self.dt, e, u);
                    acc.add_joint(j, e, u, u_max);
                }
            }
            if self.tool.is_some() {
                tool_lanes[n_tool] = l as u16;
                n_tool += 1;
            }
            acc.end_step(self.dt);
        }
        if let Some(tool) = &self.tool {
            let reference = &tool.points[k];
            let lane_q = |l: u16| &q[l as usize * dof..(l as usize + 1) * dof];
            // The plant's sines of lane `l`, if it sent them and they are sines.
            let sin_cos = sin_cos.filter(|sc| sc.len() >= 2 * self.lanes * dof);
            let lane_sc = |l: u16| {
                let sc = sin_cos?.get(2 * l as usize * dof..2 * (l as usize + 1) * dof)?;
                sc.iter().all(|v| (-1.0..=1.0).contains(v)).then_some(sc)
            };
            let mut groups = tool_lanes[..n_tool].chunks_exact(4);
            for g in &mut groups {
                let given = match (lane_sc(g[0]), lane_sc(g[1]), lane_sc(g[2]), lane_sc(g[3])) {
                    (Some(a), Some(b), Some(c), Some(d)) => {
                        tool.chain.tool_points_from_sin_cos([a, b, c, d])
                    }
                    _ => None,
                };
                let points = given.unwrap_or_else(|| {
                    tool.chain
                        .tool_points([lane_q(g[0]), lane_q(g[1]), lane_q(g[2]), lane_q(g[3])])
                });
                for (&l, p) in g.iter().zip(&points) {
                    // `tool_deviation` of the same point.
                    self.acc[l as usize].add_tool((p - reference).norm());
                }
            }
            for &l in groups.remainder() {
                let given = lane_sc(l).and_then(|sc| tool.chain.tool_points_from_sin_cos([sc]));
                let deviation = match given {
                    Some([p]) => (p - reference).norm(),
                    None => tool_deviation(&tool.chain, lane_q(l), reference),
                };
                self.acc[l as usize].add_tool(deviation);
            }
        }
    }

    fn finish(&mut self, q: &[f64], qd: &[f64]) {
        let dof = self.dof;
        let q_ref = self.reference.as_ref().map(|r| r.q(self.steps));
        for (l, acc) in self.acc.iter_mut().enumerate() {
            let lane = l * dof..(l + 1) * dof;
            if !(q[lane.clone()]
                .iter()
                .chain(&qd[lane.clone()])
                .all(|v| v.is_finite()))
            {
                acc.diverged = true;
            }
            if acc.diverged {
                continue;
            }
            if let Some(q_ref) = q_ref {
                for j in 0..dof {
                    acc.add_final_error(j, q_ref[j] - q[l * dof + j]);
                }
            }
            if let Some(tool) = &self.tool {
                acc.add_tool(tool_deviation(
                    &tool.chain,
                    &q[lane],
                    &tool.points[self.steps],
                ));
            }
        }
    }

    fn write_result(&self, result: &mut EpisodeResult) {
        let stride = COUNT + self.dof;
        result.n_objectives = stride as u32;
        for (l, acc) in self.acc.iter().enumerate() {
            result.lane_status[l] = if acc.diverged {
                LaneStatus::Diverged
            } else {
                LaneStatus::Ok
            } as u32;
            let joints = acc.wire_joint_maxima(self.dof);
            acc.values()
                .write_to(result, l, &joints[..self.dof], stride);
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::objectives::{Objective, PENALTY};
    use cosim_bus::{zeroed_box, Command, ControllerNode};

    /// A PID episode of the single joint, 10 steps of 1 ms, the reference held at 1 rad
    /// and carrying `kinematics`: its spec, parameter header and reference.
    fn episode(lanes: usize, kinematics: Vec<f64>) -> (Box<EpisodeSpec>, ParamsHeader, Reference) {
        let mut spec = zeroed_box::<EpisodeSpec>();
        spec.episode = 1;
        spec.reference = 3;
        spec.dt = 1e-3;
        spec.command = Command::Run as u32;
        spec.lanes = lanes as u32;
        spec.dof = 1;
        spec.steps = 10;
        spec.torque_limit[0] = 5.0;
        let reference = Reference {
            tag: 3,
            dt: 1e-3,
            steps: 10,
            dof: 1,
            data: [1.0, 0.0].repeat(11),
            kinematics,
        };
        let header = ParamsHeader {
            episode: 1,
            lanes: lanes as u32,
            n_params: 3,
            controller: ControllerKind::Pid as u32,
            layout: 0,
        };
        (spec, header, reference)
    }

    fn setup(lanes: usize) -> (TrackingController, Box<EpisodeResult>) {
        let (spec, header, reference) = episode(lanes, Vec::new());
        let values: Vec<f64> = [10.0, 0.0, 1.0].repeat(lanes);
        let mut c = TrackingController::new();
        c.begin(&spec, &header, &values, &reference).unwrap();
        (c, zeroed_box::<EpisodeResult>())
    }

    #[test]
    fn the_tool_measures_are_the_chord_between_the_tool_points() {
        // The single joint (tool 0.3 m out along the link) held at 1 rad by the
        // reference; lane 0 sits on it, lane 1 0.1 rad short: its tool is the chord
        // 2 r sin(0.05) away at every sample, the final one included. Lanes 2-5 repeat
        // them (the first four lanes are measured together, the fifth alone).
        let arm = cosim_model::model::ArmModel::single_joint();
        let chain = Chain::new(&arm).unwrap();
        let (mut spec, header, reference) = episode(6, chain.to_wire());
        let mut c = TrackingController::new();
        c.begin(&spec, &header, &[0.0; 18], &reference).unwrap();
        let mut tau = [0.0; 6];
        let q = [1.0, 0.9, 1.0, 0.9, 1.0, 0.9];
        for k in 0..10 {
            c.step(k, &q, &[0.0; 6], &mut tau);
        }
        c.finish(&q, &[0.0; 6]);
        let mut result = zeroed_box::<EpisodeResult>();
        c.write_result(&mut result);
        let lane = |l| crate::objectives::ObjectiveValues::from_result(&result, l).unwrap();
        assert_eq!(lane(0)[Objective::MaxToolDeviation], 0.0);
        let chord = 2.0 * 300.0 * 0.05f64.sin();
        for o in [Objective::MaxToolDeviation, Objective::RmsToolDeviation] {
            assert!((lane(1)[o] - chord).abs() < 1e-9, "{o}: {}", lane(1)[o]);
            for l in 2..6 {
                assert_eq!(lane(l)[o].to_bits(), lane(l % 2)[o].to_bits(), "lane {l}");
            }
        }
        assert!((lane(1)[Objective::MaxJointError] - 0.1).abs() < 1e-12);
        // A chain of two joints for a reference of one is refused.
        let two = Chain::new(&cosim_model::model::ArmModel::paper_6dof()).unwrap();
        let bad = Reference {
            tag: 4,
            kinematics: two.to_wire(),
            ..reference
        };
        spec.reference = 4;
        assert_eq!(
            c.begin(&spec, &header, &[0.0; 6], &bad),
            Err(WorkerStatus::NoReference)
        );
    }

    #[test]
    fn the_plants_sines_give_the_tool_measures_of_its_own() {
        // Six lanes of the single joint (four measured together, two alone) moving
        // through different angles. Given the plant's `sin_cos(q + offset)`, the check
        // takes them instead of its own: the same bits. Given sines that are not sines
        // (out of range, NaN, too few), it computes its own: the same bits again. Given
        // valid sines of other angles, it uses them (the measures change): the path is
        // taken, not skipped.
        let arm = cosim_model::model::ArmModel::single_joint();
        let chain = Chain::new(&arm).unwrap();
        let (spec, header, reference) = episode(6, chain.to_wire());
        let run = |sines: &dyn Fn(&[f64]) -> Option<Vec<f64>>| {
            let mut c = TrackingController::new();
            c.begin(&spec, &header, &[0.0; 18], &reference).unwrap();
            let mut tau = [0.0; 6];
            let mut q = [0.0; 6];
            for k in 0..10 {
                for (l, q) in q.iter_mut().enumerate() {
                    *q = 1.0 - 0.03 * (k * l) as f64;
                }
                let sc = sines(&q);
                c.step_with_sin_cos(k, &q, &[0.0; 6], sc.as_deref(), &mut tau);
            }
            c.finish(&q, &[0.0; 6]);
            let mut result = zeroed_box::<EpisodeResult>();
            c.write_result(&mut result);
            let n = 6 * result.n_objectives as usize;
            let bits: Vec<u64> = result.objectives[..n].iter().map(|v| v.to_bits()).collect();
            (bits, result.lane_status[..6].to_vec())
        };
        let of = |q: &[f64], shift: f64| -> Vec<f64> {
            q.iter()
                .flat_map(|&q| {
                    let (s, c) = (q + shift).sin_cos();
                    [s, c]
                })
                .collect()
        };
        let own = run(&|_| None);
        assert_eq!(run(&|q| Some(of(q, 0.0))), own, "the plant's sines");
        let broken = |q: &[f64]| {
            let mut sc = of(q, 0.0);
            sc[2] = 1.5; // lane 1, of the group of four
            sc[9] = f64::NAN; // lane 4, measured alone
            Some(sc)
        };
        assert_eq!(run(&broken), own, "sines that are not sines");
        assert_eq!(run(&|q| Some(of(q, 0.0)[..10].to_vec())), own, "too few");
        assert_ne!(run(&|q| Some(of(q, 0.1))), own, "sines of other angles");
    }

    #[test]
    fn a_non_finite_lane_is_flagged_and_penalised_alone() {
        let (mut c, mut result) = setup(2);
        let mut tau = [0.0; 2];
        for k in 0..10 {
            let q = if k >= 4 { [f64::NAN, 0.0] } else { [0.0, 0.0] };
            c.step(k, &q, &[0.0, 0.0], &mut tau);
            if k >= 4 {
                assert_eq!(tau[0], 0.0, "a diverged lane gets no torque");
            }
            assert_eq!(tau[1], 5.0, "saturated at the torque limit: kp e = 10 > 5");
        }
        c.finish(&[f64::NAN, 0.0], &[0.0, 0.0]);
        c.write_result(&mut result);
        assert_eq!(result.lane_status[0], LaneStatus::Diverged as u32);
        assert_eq!(result.lane_status[1], LaneStatus::Ok as u32);
        // One joint: each lane carries its measures and one joint maximum.
        assert_eq!(result.n_objectives as usize, COUNT + 1);
        let lane = |l| crate::objectives::ObjectiveValues::from_result(&result, l).unwrap();
        assert_eq!(lane(0).0, [PENALTY; COUNT]);
        assert_eq!(
            crate::objectives::ObjectiveValues::joint_maxima(&result, 0),
            Some(&[PENALTY][..])
        );
        // Lane 1: |e| = 1 for 10 steps: ITAE = sum_k k dt * 1 * dt, effort = 10 * 5 * dt.
        let itae: f64 = (0..10).map(|k| k as f64 * 1e-3 * 1e-3).sum();
        assert!((lane(1)[Objective::Itae] - itae).abs() < 1e-15);
        assert!((lane(1)[Objective::Effort] - 0.05).abs() < 1e-12);
        assert_eq!(lane(1)[Objective::PeakTorqueFraction], 1.0, "saturated");
        assert_eq!(lane(1)[Objective::MaxJointError], 1.0);
        assert_eq!(
            crate::objectives::ObjectiveValues::joint_maxima(&result, 1),
            Some(&[1.0][..])
        );
    }

    #[test]
    fn bad_parameters_are_refused() {
        let mut spec = zeroed_box::<EpisodeSpec>();
        spec.command = Command::Run as u32;
        spec.lanes = 1;
        spec.dof = 1;
        spec.dt = 1e-3;
        spec.steps = 1;
        spec.torque_limit[0] = 1.0;
        let reference = Reference {
            tag: 0,
            dt: 1e-3,
            steps: 1,
            dof: 1,
            data: vec![0.0; 4],
            kinematics: Vec::new(),
        };
        let mut c = TrackingController::new();
        let h = ParamsHeader {
            episode: 0,
            lanes: 1,
            n_params: 3,
            controller: ControllerKind::Pid as u32,
            layout: 0,
        };
        assert_eq!(
            c.begin(&spec, &h, &[1.0, -1.0, 0.0], &reference),
            Err(WorkerStatus::BadParams)
        );
        assert_eq!(
            c.begin(&spec, &h, &[1.0, f64::NAN, 0.0], &reference),
            Err(WorkerStatus::BadParams)
        );
        let wrong = ParamsHeader { n_params: 2, ..h };
        assert_eq!(
            c.begin(&spec, &wrong, &[1.0, 1.0], &reference),
            Err(WorkerStatus::BadParams)
        );
        // Counts past the wire's arrays are refused, not indexed with.
        for (lanes, dof) in [(1, 17), (1, u32::MAX), (257, 1), (0, 1)] {
            let mut big = spec.clone();
            big.lanes = lanes;
            big.dof = dof;
            assert_eq!(
                c.begin(&big, &h, &[1.0, 1.0, 1.0], &reference),
                Err(WorkerStatus::BadSpec)
            );
        }
        let unknown = ParamsHeader {
            controller: 99,
            ..h
        };
        assert_eq!(
            c.begin(&spec, &unknown, &[1.0, 1.0, 1.0], &reference),
            Err(WorkerStatus::BadParams)
        );
    }
}

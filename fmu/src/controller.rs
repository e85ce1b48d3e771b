//! A tuned controller as an FMU (`cosim export fmu --controller DIR/result.json`): the PID
//! or fuzzy PID of one point of a run, reference and measured joint angles and rates in,
//! joint torques out. The same binary as the arm's FMU serves it: it reads
//! `resources/controller.json` ([`ControllerResource`]) instead of `arm.json`.
//!
//! | variable | value reference | causality, variability | unit |
//! | --- | --- | --- | --- |
//! | `time` | 0 | independent | s |
//! | `q_ref[i]` | 1000 + i | input, continuous, start 0 | rad |
//! | `qd_ref[i]` | 2000 + i | input, continuous, start 0 | rad/s |
//! | `q[i]` | 3000 + i | input, continuous, start 0 | rad |
//! | `qd[i]` | 4000 + i | input, continuous, start 0 | rad/s |
//! | `tau[i]` | 5000 + i | output, discrete, calculated | N.m |
//!
//! **Timing.** The controller is sampled at the period it was tuned at (`dt`, the
//! communication step, which may not change). `tau` is the law applied to the inputs as
//! set at the current communication point (direct feedthrough): set `q_ref`, `qd_ref`,
//! `q`, `qd` at `t_k`, read `tau` (the torque to hold over `[t_k, t_k + dt)`), then
//! `fmi3DoStep(t_k, dt)` commits the step (the PID integrals advance with the errors at
//! `t_k`). That is cosim's loop exactly: on the same inputs the torques equal cosim's
//! controller's bit for bit (the same code, [`cosim_controller::law::LaneLaw`]).

use crate::instance::{FmuError, Mode};
use cosim_controller::law::LaneLaw;
use cosim_controller::pid::PidState;
use cosim_controller::ControllerKind;
use std::fmt::Write as _;

/// The model identifier of a controller FMU: its binary is
/// `binaries/<platform>/cosim_controller.so`.
pub const CONTROLLER_IDENTIFIER: &str = "cosim_controller";
/// The controller's file among the FMU's resources (`resources/controller.json`).
pub const CONTROLLER_RESOURCE: &str = "controller.json";

/// `q_ref[i]` is `VR_Q_REF + i`.
pub const VR_Q_REF: u32 = 1000;
/// `qd_ref[i]` is `VR_QD_REF + i`.
pub const VR_QD_REF: u32 = 2000;
/// `q[i]` is `VR_Q_IN + i`.
pub const VR_Q_IN: u32 = 3000;
/// `qd[i]` is `VR_QD_IN + i`.
pub const VR_QD_IN: u32 = 4000;
/// `tau[i]` is `VR_TAU_OUT + i`.
pub const VR_TAU_OUT: u32 = 5000;

/// What `resources/controller.json` holds: the law and what it was tuned for.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerResource {
    /// What it is, in words (the run, the point, the arm).
    pub description: String,
    /// `pid` or `fuzzy-pid`.
    pub controller: String,
    /// The fuzzy PID's layout as the wire's flags (`cosim_controller::kind::layout_flags`);
    /// 0 for a PID.
    pub layout_flags: u32,
    /// The point's parameters, exactly (JSON numbers read back to the same bits).
    pub params: Vec<f64>,
    /// The control period it was tuned at (s): the communication step.
    pub dt: f64,
    /// Each joint's torque limit (N·m): the law saturates there.
    pub torque_limit: Vec<f64>,
    /// The joints' names, for the description.
    pub joints: Vec<String>,
}

impl ControllerResource {
    /// The file's text.
    pub fn to_json(&self) -> String {
        // Only numbers, strings and arrays: serialisation cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    fn kind(&self) -> Result<ControllerKind, FmuError> {
        match self.controller.as_str() {
            "pid" => Ok(ControllerKind::Pid),
            "fuzzy-pid" => Ok(ControllerKind::FuzzyPid),
            other => Err(FmuError(format!(
                "controller `{other}` in {CONTROLLER_RESOURCE}: pid or fuzzy-pid; export the FMU again with `cosim export fmu --controller`"
            ))),
        }
    }

    /// The law, checked: the joints, limits and period make sense and the parameters
    /// decode.
    pub fn law(&self) -> Result<LaneLaw, FmuError> {
        let dof = self.torque_limit.len();
        if dof == 0 || dof > cosim_model::MAX_JOINTS || self.joints.len() != dof {
            return Err(FmuError(format!(
                "{CONTROLLER_RESOURCE} has {dof} torque limits and {} joints: give 1 to {} of each, as many of both",
                self.joints.len(),
                cosim_model::MAX_JOINTS
            )));
        }
        if !self.torque_limit.iter().all(|u| u.is_finite() && *u > 0.0) {
            return Err(FmuError(format!(
                "{CONTROLLER_RESOURCE}: every torque limit must be finite and > 0"
            )));
        }
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return Err(FmuError(format!(
                "{CONTROLLER_RESOURCE}: the control period {} must be finite and > 0",
                self.dt
            )));
        }
        LaneLaw::decode(self.kind()?, dof, self.layout_flags, &self.params)
            .map_err(|e| FmuError(format!("{CONTROLLER_RESOURCE}: {e}")))
    }
}

/// A variable of a controller FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CVar {
    /// `time`.
    Time,
    /// `q_ref[i + 1]`.
    QRef(usize),
    /// `qd_ref[i + 1]`.
    QdRef(usize),
    /// `q[i + 1]`.
    Q(usize),
    /// `qd[i + 1]`.
    Qd(usize),
    /// `tau[i + 1]`.
    Tau(usize),
}

impl CVar {
    /// The variable of value reference `vr` of a controller of `dof` joints, if any.
    pub fn of(vr: u32, dof: usize) -> Option<CVar> {
        if vr == 0 {
            return Some(CVar::Time);
        }
        let (base, index) = ((vr / 1000) * 1000, (vr % 1000) as usize);
        if index >= dof {
            return None;
        }
        match base {
            VR_Q_REF => Some(CVar::QRef(index)),
            VR_QD_REF => Some(CVar::QdRef(index)),
            VR_Q_IN => Some(CVar::Q(index)),
            VR_QD_IN => Some(CVar::Qd(index)),
            VR_TAU_OUT => Some(CVar::Tau(index)),
            _ => None,
        }
    }

    /// The value reference.
    pub fn vr(self) -> u32 {
        let at = |base: u32, i: usize| base + i as u32;
        match self {
            CVar::Time => 0,
            CVar::QRef(i) => at(VR_Q_REF, i),
            CVar::QdRef(i) => at(VR_QD_REF, i),
            CVar::Q(i) => at(VR_Q_IN, i),
            CVar::Qd(i) => at(VR_QD_IN, i),
            CVar::Tau(i) => at(VR_TAU_OUT, i),
        }
    }

    /// The name in the model description.
    pub fn name(self) -> String {
        match self {
            CVar::Time => "time".into(),
            CVar::QRef(i) => format!("q_ref[{}]", i + 1),
            CVar::QdRef(i) => format!("qd_ref[{}]", i + 1),
            CVar::Q(i) => format!("q[{}]", i + 1),
            CVar::Qd(i) => format!("qd[{}]", i + 1),
            CVar::Tau(i) => format!("tau[{}]", i + 1),
        }
    }

    /// Every variable of a controller of `dof` joints, in the description's order.
    pub fn all(dof: usize) -> Vec<CVar> {
        let mut all = vec![CVar::Time];
        for make in [CVar::QRef, CVar::QdRef, CVar::Q, CVar::Qd, CVar::Tau] {
            all.extend((0..dof).map(make));
        }
        all
    }
}

/// The `modelDescription.xml` of the controller FMU of `resource`, whose
/// `resources/controller.json` hashes to `token`; its default experiment runs `stop_time`
/// seconds at the tuned period.
pub fn controller_description(
    resource: &ControllerResource,
    token: &str,
    stop_time: f64,
) -> String {
    let dof = resource.torque_limit.len();
    let esc = crate::layout::escape;
    let num = crate::layout::num;
    let name = esc(&resource.description);
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="cosim {} controller" instantiationToken="{token}" description="{name}: reference and measured joint angles and rates in, joint torques out, sampled every {} s" generationTool="cosim {}" variableNamingConvention="structured">"#,
        esc(&resource.controller),
        num(resource.dt),
        crate::layout::VERSION
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{CONTROLLER_IDENTIFIER}" canHandleVariableCommunicationStepSize="false" fixedInternalStepSize="{}" canGetAndSetFMUState="true" canSerializeFMUState="false" canBeInstantiatedOnlyOncePerProcess="false" hasEventMode="false" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false"/>"#,
        num(resource.dt)
    );
    x.push_str(&crate::layout::units_and_log(
        &["s", "rad", "rad/s", "N.m"],
        "Errors: a call the FMU refuses (a wrong value reference, a non-finite input, a step other than the tuned period, a call in the wrong state), with what to do.",
    ));
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        num(stop_time),
        num(resource.dt)
    );
    x.push_str("  <ModelVariables>\n");
    let joint = |i: usize| format!("joint {} ({})", i + 1, esc(&resource.joints[i]));
    for var in CVar::all(dof) {
        let (vr, n) = (var.vr(), var.name());
        let input = |unit: &str, what: &str, i: usize| {
            format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="input" variability="continuous" unit="{unit}" start="0.0" description="{what} of {}"/>"#,
                joint(i)
            )
        };
        let line = match var {
            CVar::Time => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="independent" variability="continuous" unit="s" description="simulation time"/>"#
            ),
            CVar::QRef(i) => input("rad", "reference angle", i),
            CVar::QdRef(i) => input("rad/s", "reference rate", i),
            CVar::Q(i) => input("rad", "measured angle", i),
            CVar::Qd(i) => input("rad/s", "measured rate", i),
            CVar::Tau(i) => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="output" variability="discrete" initial="calculated" unit="N.m" description="torque of {} to hold until the next sample, saturated at +-{} N.m"/>"#,
                joint(i),
                num(resource.torque_limit[i])
            ),
        };
        let _ = writeln!(x, "    {line}");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    // Each torque depends on its own joint's four inputs for a PID, on every joint's for a
    // fuzzy PID whose groups share: declared as every input (a superset is allowed).
    let inputs: Vec<String> = (0..dof)
        .flat_map(|i| [CVar::QRef(i), CVar::QdRef(i), CVar::Q(i), CVar::Qd(i)])
        .map(|v| v.vr().to_string())
        .collect();
    let inputs = inputs.join(" ");
    for i in 0..dof {
        let _ = writeln!(
            x,
            r#"    <Output valueReference="{}" dependencies="{inputs}"/>"#,
            CVar::Tau(i).vr()
        );
    }
    for i in 0..dof {
        let _ = writeln!(
            x,
            r#"    <InitialUnknown valueReference="{}" dependencies="{inputs}"/>"#,
            CVar::Tau(i).vr()
        );
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// One instance of a controller FMU: the law, its inputs and its PID states.
#[derive(Clone, Debug)]
pub struct Controller {
    law: LaneLaw,
    dt: f64,
    torque_limit: Vec<f64>,
    /// `q_ref`, `qd_ref`, `q`, `qd` as set.
    inputs: [Vec<f64>; 4],
    states: Vec<PidState>,
    time: f64,
    mode: Mode,
}

fn err<T>(message: impl Into<String>) -> Result<T, FmuError> {
    Err(FmuError(message.into()))
}

impl Controller {
    /// An instance of the controller `resource` describes; fails if it does not decode.
    pub fn new(resource: &ControllerResource) -> Result<Self, FmuError> {
        let law = resource.law()?;
        let dof = law.dof();
        Ok(Self {
            law,
            dt: resource.dt,
            torque_limit: resource.torque_limit.clone(),
            inputs: std::array::from_fn(|_| vec![0.0; dof]),
            states: vec![PidState::default(); dof],
            time: 0.0,
            mode: Mode::Instantiated,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.torque_limit.len()
    }

    /// The state machine's state.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The time of the last communication point.
    pub fn time(&self) -> f64 {
        self.time
    }

    fn var(&self, vr: u32) -> Result<CVar, FmuError> {
        CVar::of(vr, self.dof()).ok_or_else(|| {
            FmuError(format!(
                "value reference {vr} is no variable of this controller FMU ({} joints; see modelDescription.xml)",
                self.dof()
            ))
        })
    }

    /// The torques the law gives on the current inputs into `tau`, advancing `states`
    /// (the committed ones in `fmi3DoStep`, a copy for a read of `tau`).
    fn torques(&self, states: &mut [PidState], tau: &mut [f64]) {
        let dof = self.dof();
        let mut e = [0.0; cosim_model::MAX_JOINTS];
        let mut ec = [0.0; cosim_model::MAX_JOINTS];
        let [q_ref, qd_ref, q, qd] = &self.inputs;
        for j in 0..dof {
            e[j] = q_ref[j] - q[j];
            ec[j] = qd_ref[j] - qd[j];
        }
        self.law.step(
            &e[..dof],
            &ec[..dof],
            self.dt,
            &self.torque_limit,
            states,
            tau,
        );
    }

    /// `fmi3GetFloat64`: the values of `vrs` into `values` (equally long).
    pub fn get_f64(&self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        if vrs.len() != values.len() {
            return err(format!(
                "fmi3GetFloat64: {} value references but room for {} values",
                vrs.len(),
                values.len()
            ));
        }
        if self.mode == Mode::Failed {
            return err(
                "fmi3GetFloat64 after a failed step: reset the instance (fmi3Reset) or free it",
            );
        }
        let mut tau = [0.0; cosim_model::MAX_JOINTS];
        let mut computed = false;
        for (&vr, v) in vrs.iter().zip(values.iter_mut()) {
            *v = match self.var(vr)? {
                CVar::Time => self.time,
                CVar::QRef(i) => self.inputs[0][i],
                CVar::QdRef(i) => self.inputs[1][i],
                CVar::Q(i) => self.inputs[2][i],
                CVar::Qd(i) => self.inputs[3][i],
                CVar::Tau(i) => {
                    if !computed {
                        // On a copy: the states advance only in fmi3DoStep.
                        let mut preview = self.states.clone();
                        self.torques(&mut preview, &mut tau[..self.dof()]);
                        computed = true;
                    }
                    tau[i]
                }
            };
        }
        Ok(())
    }

    /// `fmi3SetFloat64`: the inputs of `vrs` (finite; in any mode but after a failure or
    /// termination).
    pub fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        if vrs.len() != values.len() {
            return err(format!(
                "fmi3SetFloat64: {} value references but {} values",
                vrs.len(),
                values.len()
            ));
        }
        if matches!(self.mode, Mode::Failed | Mode::Terminated) {
            return err(format!(
                "fmi3SetFloat64 in state {:?}: reset the instance (fmi3Reset) first",
                self.mode
            ));
        }
        // Check every value before changing any.
        let mut targets = Vec::with_capacity(vrs.len());
        for (&vr, &v) in vrs.iter().zip(values) {
            let var = self.var(vr)?;
            let slot = match var {
                CVar::QRef(i) => (0, i),
                CVar::QdRef(i) => (1, i),
                CVar::Q(i) => (2, i),
                CVar::Qd(i) => (3, i),
                CVar::Time | CVar::Tau(_) => {
                    return err(format!(
                        "fmi3SetFloat64: `{}` is not an input: set q_ref, qd_ref, q and qd",
                        var.name()
                    ))
                }
            };
            if !v.is_finite() {
                return err(format!(
                    "fmi3SetFloat64: `{}` = {v}: give a finite value",
                    var.name()
                ));
            }
            targets.push((slot, v));
        }
        for ((k, i), v) in targets {
            self.inputs[k][i] = v;
        }
        Ok(())
    }

    /// `fmi3GetUInt32` / `fmi3SetUInt32`: the controller has no such variable.
    pub fn no_u32(&self, vrs: &[u32]) -> Result<(), FmuError> {
        match vrs.first() {
            None => Ok(()),
            Some(vr) => err(format!(
                "value reference {vr} is no UInt32 variable: this controller FMU has only Float64 variables"
            )),
        }
    }

    /// `fmi3EnterInitializationMode` at `start_time`.
    pub fn enter_initialization(&mut self, start_time: f64) -> Result<(), FmuError> {
        self.mode.enter_initialization(&mut self.time, start_time)
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.mode.check_exit_initialization()?;
        self.mode = Mode::Step;
        Ok(())
    }

    /// `fmi3DoStep` from `t` over `h`, which must be the tuned period: commits the sample
    /// taken on the inputs at `t`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        if self.mode != Mode::Step {
            return err(format!(
                "fmi3DoStep in state {:?}: it is allowed only after fmi3ExitInitializationMode",
                self.mode
            ));
        }
        // An importer's steps are differences of its communication points: an ulp or so
        // off the period now and then.
        if !(h - self.dt).abs().le(&(1e-9 * self.dt)) {
            return err(format!(
                "fmi3DoStep: communication step {h}: this controller was tuned at {} s and steps only at that period",
                self.dt
            ));
        }
        let tolerance = 1e-9 * self.time.abs().max(1.0);
        if !(t - self.time).abs().le(&tolerance) {
            return err(format!(
                "fmi3DoStep: the communication point {t} is not the FMU's time {}: step on from where the last step ended",
                self.time
            ));
        }
        let mut tau = [0.0; cosim_model::MAX_JOINTS];
        let mut states = std::mem::take(&mut self.states);
        self.torques(&mut states, &mut tau[..self.dof()]);
        self.states = states;
        self.time = t + h;
        Ok(())
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        self.mode.terminate()
    }

    /// `fmi3Reset`: as just instantiated.
    pub fn reset(&mut self) {
        for v in &mut self.inputs {
            v.fill(0.0);
        }
        self.states.fill(PidState::default());
        self.time = 0.0;
        self.mode = Mode::Instantiated;
    }
}

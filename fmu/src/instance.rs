//! One FMU instance in safe Rust: its parameters, inputs and state machine around one lane
//! of [`RigidArm`]. [`crate::api`] is the C face of it; every refusal here is an
//! [`FmuError`] that the API logs and returns as `fmi3Error`.

use crate::layout::{Var, MAX_SUBSTEPS};
use cosim_model::model::ArmModel;
use cosim_plant::{Plant, RigidArm, RigidOptions};

/// Why a call was refused: what is wrong and what to do, as logged.
#[derive(Clone, Debug, PartialEq)]
pub struct FmuError(pub String);

impl std::fmt::Display for FmuError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

fn err<T>(message: impl Into<String>) -> Result<T, FmuError> {
    Err(FmuError(message.into()))
}

/// The FMI 3.0 co-simulation states the instance can be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// After instantiation or reset: parameters and inputs may be set.
    Instantiated,
    /// Between `fmi3EnterInitializationMode` and `fmi3ExitInitializationMode`.
    Initialization,
    /// Stepping.
    Step,
    /// After `fmi3Terminate`.
    Terminated,
    /// A step failed: only reset, terminate and free are accepted.
    Failed,
}

impl Mode {
    /// `fmi3EnterInitializationMode` at `start_time`: allowed after instantiation or reset;
    /// the mode becomes initialisation and `time` the start time.
    pub(crate) fn enter_initialization(
        &mut self,
        time: &mut f64,
        start_time: f64,
    ) -> Result<(), FmuError> {
        if *self != Mode::Instantiated {
            return err(format!(
                "fmi3EnterInitializationMode in state {self:?}: it is allowed only after instantiation or fmi3Reset"
            ));
        }
        if !start_time.is_finite() {
            return err(format!("start time {start_time}: give a finite time"));
        }
        *time = start_time;
        *self = Mode::Initialization;
        Ok(())
    }

    /// Whether `fmi3ExitInitializationMode` is allowed (in initialisation mode).
    pub(crate) fn check_exit_initialization(self) -> Result<(), FmuError> {
        if self != Mode::Initialization {
            return err(format!(
                "fmi3ExitInitializationMode in state {self:?}: call fmi3EnterInitializationMode first"
            ));
        }
        Ok(())
    }

    /// `fmi3Terminate`: allowed in step mode (or after a failed step).
    pub(crate) fn terminate(&mut self) -> Result<(), FmuError> {
        if !matches!(self, Mode::Step | Mode::Failed) {
            return err(format!(
                "fmi3Terminate in state {self:?}: it is allowed in step mode (or after a failed step)"
            ));
        }
        *self = Mode::Terminated;
        Ok(())
    }
}

/// The values the importer may set (parameters, inputs).
#[derive(Clone, Debug, PartialEq)]
struct Settable {
    tau: Vec<f64>,
    damping: Vec<f64>,
    q0: Vec<f64>,
    qd0: Vec<f64>,
    gravity: [f64; 3],
    substeps: u32,
}

/// One instance: the arm, what was set, and the plant once initialised.
#[derive(Clone, Debug)]
pub struct Arm {
    model: ArmModel,
    start: Settable,
    set: Settable,
    /// Built at `fmi3ExitInitializationMode` from the parameters.
    plant: Option<RigidArm>,
    q: Vec<f64>,
    qd: Vec<f64>,
    time: f64,
    mode: Mode,
}

impl Arm {
    /// An instance of `model` with the start values of the model description (`gravity`
    /// the FMU's default gravity); fails if the model cannot be simulated.
    pub fn new(model: ArmModel, gravity: [f64; 3]) -> Result<Self, FmuError> {
        let options = RigidOptions {
            gravity,
            ..RigidOptions::default()
        };
        // Build one once, so that a bad model is refused at instantiation.
        RigidArm::new(model.clone(), options).map_err(|e| {
            FmuError(format!(
                "the FMU's arm cannot be simulated: {e}; export the FMU again from a valid model"
            ))
        })?;
        let dof = model.dof();
        let start = Settable {
            tau: vec![0.0; dof],
            damping: model.joints.iter().map(|j| j.damping).collect(),
            q0: vec![0.0; dof],
            qd0: vec![0.0; dof],
            gravity,
            substeps: 1,
        };
        Ok(Self {
            model,
            set: start.clone(),
            start,
            plant: None,
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            time: 0.0,
            mode: Mode::Instantiated,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// The state machine's state.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The time of the last communication point.
    pub fn time(&self) -> f64 {
        self.time
    }

    fn var(&self, vr: u32) -> Result<Var, FmuError> {
        Var::of(vr, self.dof()).ok_or_else(|| {
            FmuError(format!(
                "value reference {vr} is no variable of this FMU (the arm `{}` has {} joints; see modelDescription.xml)",
                self.model.name,
                self.dof()
            ))
        })
    }

    fn not_failed(&self, what: &str) -> Result<(), FmuError> {
        if self.mode == Mode::Failed {
            return err(format!(
                "{what} after a failed step: reset the instance (fmi3Reset) or free it"
            ));
        }
        Ok(())
    }

    /// `fmi3GetFloat64`: the values of `vrs` into `values` (equally long).
    pub fn get_f64(&self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.not_failed("fmi3GetFloat64")?;
        if vrs.len() != values.len() {
            return err(format!(
                "fmi3GetFloat64: {} value references but room for {} values: every variable of this FMU is a scalar",
                vrs.len(),
                values.len()
            ));
        }
        let stepping = self.plant.is_some();
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = match self.var(vr)? {
                Var::Time => self.time,
                Var::Tau(i) => self.set.tau[i],
                // Before the plant exists the outputs are the initial state.
                Var::Q(i) if stepping => self.q[i],
                Var::Q(i) => self.set.q0[i],
                Var::Qd(i) if stepping => self.qd[i],
                Var::Qd(i) => self.set.qd0[i],
                Var::Damping(i) => self.set.damping[i],
                Var::Q0(i) => self.set.q0[i],
                Var::Qd0(i) => self.set.qd0[i],
                Var::Gravity(k) => self.set.gravity[k],
                Var::Substeps => {
                    return err(
                        "fmi3GetFloat64: `substeps` is a UInt32: read it with fmi3GetUInt32",
                    )
                }
            };
        }
        Ok(())
    }

    /// `fmi3SetFloat64`: all of `values` or, if any is refused, none (every value is
    /// checked before any is written).
    pub fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        self.not_failed("fmi3SetFloat64")?;
        if vrs.len() != values.len() {
            return err(format!(
                "fmi3SetFloat64: {} value references but {} values: every variable of this FMU is a scalar",
                vrs.len(),
                values.len()
            ));
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            self.check_f64(vr, v)?;
        }
        let mut gravity = self.set.gravity;
        for (&vr, &v) in vrs.iter().zip(values) {
            match self.var(vr)? {
                Var::Tau(i) => self.set.tau[i] = v,
                Var::Gravity(k) => gravity[k] = v,
                Var::Damping(i) => self.set.damping[i] = v,
                Var::Q0(i) => self.set.q0[i] = v,
                Var::Qd0(i) => self.set.qd0[i] = v,
                // Refused by check_f64.
                Var::Time | Var::Q(_) | Var::Qd(_) | Var::Substeps => {}
            }
        }
        if gravity != self.set.gravity {
            if let Some(plant) = &mut self.plant {
                plant.set_gravity(gravity).map_err(|s| {
                    FmuError(format!("the plant refused gravity {gravity:?}: {s:?}"))
                })?;
            }
            self.set.gravity = gravity;
        }
        Ok(())
    }

    /// Whether `fmi3SetFloat64` may set `vr` to `v` now.
    fn check_f64(&self, vr: u32, v: f64) -> Result<(), FmuError> {
        let var = self.var(vr)?;
        let fixed = match var {
            Var::Time | Var::Q(_) | Var::Qd(_) => {
                return err(format!(
                    "{} (value reference {vr}) cannot be set: it is {}",
                    var.name(),
                    if var == Var::Time {
                        "the independent variable"
                    } else {
                        "an output"
                    }
                ))
            }
            Var::Substeps => return err("`substeps` is a UInt32: set it with fmi3SetUInt32"),
            Var::Tau(_) | Var::Gravity(_) => false,
            Var::Damping(_) | Var::Q0(_) | Var::Qd0(_) => true,
        };
        if !v.is_finite() {
            return err(format!("{} = {v}: give a finite number", var.name()));
        }
        if matches!(var, Var::Damping(_)) && v < 0.0 {
            return err(format!("{} = {v}: damping must be >= 0", var.name()));
        }
        if fixed && !matches!(self.mode, Mode::Instantiated | Mode::Initialization) {
            return err(format!(
                "{} is a fixed parameter: set it before fmi3ExitInitializationMode (or reset the instance)",
                var.name()
            ));
        }
        if self.mode == Mode::Terminated {
            return err(format!(
                "{} cannot be set after fmi3Terminate: reset the instance",
                var.name()
            ));
        }
        Ok(())
    }

    /// `fmi3GetUInt32`.
    pub fn get_u32(&self, vrs: &[u32], values: &mut [u32]) -> Result<(), FmuError> {
        self.not_failed("fmi3GetUInt32")?;
        if vrs.len() != values.len() {
            return err(format!(
                "fmi3GetUInt32: {} value references but room for {} values",
                vrs.len(),
                values.len()
            ));
        }
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            match self.var(vr)? {
                Var::Substeps => *out = self.set.substeps,
                v => {
                    return err(format!(
                        "{} (value reference {vr}) is a Float64: read it with fmi3GetFloat64",
                        v.name()
                    ))
                }
            }
        }
        Ok(())
    }

    /// `fmi3SetUInt32`.
    pub fn set_u32(&mut self, vrs: &[u32], values: &[u32]) -> Result<(), FmuError> {
        self.not_failed("fmi3SetUInt32")?;
        if vrs.len() != values.len() {
            return err(format!(
                "fmi3SetUInt32: {} value references but {} values",
                vrs.len(),
                values.len()
            ));
        }
        let mut substeps = self.set.substeps;
        for (&vr, &v) in vrs.iter().zip(values) {
            match self.var(vr)? {
                Var::Substeps => {
                    if !matches!(self.mode, Mode::Instantiated | Mode::Initialization) {
                        return err("substeps is a fixed parameter: set it before fmi3ExitInitializationMode (or reset the instance)");
                    }
                    if !(1..=MAX_SUBSTEPS).contains(&v) {
                        return err(format!(
                            "substeps = {v}: give 1 to {MAX_SUBSTEPS} RK4 steps per communication step"
                        ));
                    }
                    substeps = v;
                }
                other => {
                    return err(format!(
                        "{} (value reference {vr}) is a Float64: set it with fmi3SetFloat64",
                        other.name()
                    ))
                }
            }
        }
        self.set.substeps = substeps;
        Ok(())
    }

    /// `fmi3EnterInitializationMode` at `start_time`.
    pub fn enter_initialization(&mut self, start_time: f64) -> Result<(), FmuError> {
        self.mode.enter_initialization(&mut self.time, start_time)
    }

    /// `fmi3ExitInitializationMode`: builds the plant from the parameters and puts it at
    /// `q0`, `qd0`.
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.mode.check_exit_initialization()?;
        let mut model = self.model.clone();
        for (joint, &d) in model.joints.iter_mut().zip(&self.set.damping) {
            joint.damping = d;
        }
        let options = RigidOptions {
            substeps: self.set.substeps,
            joint_limits: true,
            gravity: self.set.gravity,
        };
        let mut plant = RigidArm::new(model, options)
            .map_err(|e| FmuError(format!("the parameters give no valid plant: {e}")))?;
        plant.reset_lane(0, &self.set.q0, &self.set.qd0);
        plant.read_state(&mut self.q, &mut self.qd);
        self.plant = Some(plant);
        self.mode = Mode::Step;
        Ok(())
    }

    /// `fmi3DoStep` from `t` over `h`: the torques held, RK4 in `substeps` steps.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        if self.mode != Mode::Step {
            return err(format!(
                "fmi3DoStep in state {:?}: it is allowed only after fmi3ExitInitializationMode",
                self.mode
            ));
        }
        if !(h > 0.0 && h.is_finite()) {
            return err(format!(
                "fmi3DoStep: communication step {h}: give a finite step > 0"
            ));
        }
        let tolerance = 1e-9 * self.time.abs().max(1.0);
        if !(t - self.time).abs().le(&tolerance) {
            return err(format!(
                "fmi3DoStep: the communication point {t} is not the FMU's time {}: step on from where the last step ended",
                self.time
            ));
        }
        let Some(plant) = &mut self.plant else {
            return err("fmi3DoStep before the plant was built: call fmi3ExitInitializationMode");
        };
        plant.step(&self.set.tau, h);
        plant.read_state(&mut self.q, &mut self.qd);
        if !self.q.iter().chain(&self.qd).all(|v| v.is_finite()) {
            self.mode = Mode::Failed;
            return err(format!(
                "fmi3DoStep at t = {t} over {h} s: the arm's state became non-finite under the torques {:?}; reset the instance",
                self.set.tau
            ));
        }
        self.time = t + h;
        Ok(())
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        self.mode.terminate()
    }

    /// `fmi3Reset`: back to the start values, as just instantiated.
    pub fn reset(&mut self) {
        self.set = self.start.clone();
        self.plant = None;
        self.q.fill(0.0);
        self.qd.fill(0.0);
        self.time = 0.0;
        self.mode = Mode::Instantiated;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::layout::{VR_DAMPING, VR_GRAVITY, VR_Q, VR_Q0, VR_SUBSTEPS, VR_TAU};

    fn stepping(model: ArmModel) -> Arm {
        let mut arm = Arm::new(model, [0.0; 3]).unwrap();
        arm.enter_initialization(0.0).unwrap();
        arm.exit_initialization().unwrap();
        arm
    }

    #[test]
    fn one_step_is_the_rigid_plants_step() {
        let model = ArmModel::paper_6dof();
        let mut arm = stepping(model.clone());
        let tau = [3.0, -2.0, 1.5, 0.5, -0.25, 0.1];
        let vrs: Vec<u32> = (0..6).map(|i| VR_TAU + i).collect();
        arm.set_f64(&vrs, &tau).unwrap();
        let mut plant = RigidArm::new(model, RigidOptions::default()).unwrap();
        let (mut q, mut qd) = ([0.0; 6], [0.0; 6]);
        for n in 0..50 {
            arm.do_step(f64::from(n) * 1e-3, 1e-3).unwrap();
            plant.step(&tau, 1e-3);
        }
        plant.read_state(&mut q, &mut qd);
        let mut got = [0.0; 6];
        let out: Vec<u32> = (0..6).map(|i| VR_Q + i).collect();
        arm.get_f64(&out, &mut got).unwrap();
        assert_eq!(got.map(f64::to_bits), q.map(f64::to_bits));
        assert!(q[0] > 0.0);
    }

    #[test]
    fn refusals_say_what_is_wrong() {
        let mut arm = Arm::new(ArmModel::single_joint(), [0.0; 3]).unwrap();
        let e = arm.set_f64(&[VR_Q], &[1.0]).unwrap_err().0;
        assert!(e.contains("q[1]") && e.contains("output"), "{e}");
        let e = arm.set_f64(&[VR_TAU], &[f64::NAN]).unwrap_err().0;
        assert!(e.contains("tau[1]") && e.contains("finite"), "{e}");
        let e = arm.set_f64(&[VR_TAU + 1], &[1.0]).unwrap_err().0;
        assert!(e.contains("1001") && e.contains("1 joints"), "{e}");
        let e = arm.set_f64(&[VR_DAMPING], &[-1.0]).unwrap_err().0;
        assert!(e.contains(">= 0"), "{e}");
        let e = arm.set_u32(&[VR_SUBSTEPS], &[0]).unwrap_err().0;
        assert!(e.contains("substeps = 0"), "{e}");
        let e = arm.do_step(0.0, 1e-3).unwrap_err().0;
        assert!(e.contains("fmi3ExitInitializationMode"), "{e}");
        // A refused call changes nothing: the good value before the bad one is not kept.
        assert!(arm.set_f64(&[VR_TAU, VR_Q], &[5.0, 1.0]).is_err());
        let mut tau = [9.0];
        arm.get_f64(&[VR_TAU], &mut tau).unwrap();
        assert_eq!(tau, [0.0]);
        // Fixed parameters are fixed once stepping; tunable gravity is not.
        arm.enter_initialization(0.0).unwrap();
        arm.exit_initialization().unwrap();
        let e = arm.set_f64(&[VR_Q0], &[1.0]).unwrap_err().0;
        assert!(e.contains("fixed parameter"), "{e}");
        arm.set_f64(&[VR_GRAVITY + 1], &[-9.81]).unwrap();
        let e = arm.do_step(0.5, 1e-3).unwrap_err().0;
        assert!(e.contains("not the FMU's time"), "{e}");
        let e = arm.do_step(0.0, 0.0).unwrap_err().0;
        assert!(e.contains("step 0"), "{e}");
        arm.do_step(0.0, 1e-3).unwrap();
    }

    #[test]
    fn parameters_take_effect_and_reset_restores_the_start() {
        let model = ArmModel::single_joint();
        let mut arm = Arm::new(model.clone(), [0.0; 3]).unwrap();
        arm.set_f64(&[VR_Q0, VR_DAMPING], &[0.5, 2.0]).unwrap();
        arm.set_u32(&[VR_SUBSTEPS], &[4]).unwrap();
        arm.enter_initialization(1.0).unwrap();
        let mut q = [0.0];
        arm.get_f64(&[VR_Q], &mut q).unwrap();
        assert_eq!(
            q,
            [0.5],
            "in initialization the output is the initial state"
        );
        arm.exit_initialization().unwrap();
        arm.set_f64(&[VR_TAU], &[1.0]).unwrap();
        arm.do_step(1.0, 1e-2).unwrap();
        let mut reference = model.clone();
        reference.joints[0].damping = 2.0;
        let options = RigidOptions {
            substeps: 4,
            ..RigidOptions::default()
        };
        let mut plant = RigidArm::new(reference, options).unwrap();
        plant.reset_lane(0, &[0.5], &[0.0]);
        plant.step(&[1.0], 1e-2);
        let (mut want, mut wd) = ([0.0], [0.0]);
        plant.read_state(&mut want, &mut wd);
        arm.get_f64(&[VR_Q], &mut q).unwrap();
        assert_eq!(q[0].to_bits(), want[0].to_bits());
        assert_eq!(arm.time(), 1.0 + 1e-2);
        arm.reset();
        assert_eq!(arm.mode(), Mode::Instantiated);
        let mut d = [0.0];
        arm.get_f64(&[VR_DAMPING], &mut d).unwrap();
        assert_eq!(d, [model.joints[0].damping]);
    }

    #[test]
    fn a_state_gone_non_finite_fails_the_instance_until_reset() {
        let mut arm = stepping(ArmModel::single_joint());
        // A torque is refused before it reaches the plant; a huge step is not.
        arm.set_f64(&[VR_TAU], &[20.0]).unwrap();
        let r = arm.do_step(0.0, 1e300);
        assert!(r.unwrap_err().0.contains("non-finite"));
        assert_eq!(arm.mode(), Mode::Failed);
        let mut q = [0.0];
        assert!(arm.get_f64(&[VR_Q], &mut q).is_err());
        arm.reset();
        arm.enter_initialization(0.0).unwrap();
        arm.exit_initialization().unwrap();
        arm.do_step(0.0, 1e-3).unwrap();
    }
}

//! What an instance of the FMU simulates: the arm ([`Arm`], `resources/arm.json`) or a
//! tuned controller ([`Controller`], `resources/controller.json`). One binary serves
//! both; [`crate::api`] calls the same methods on either.

use crate::controller::{Controller, ControllerResource, CONTROLLER_RESOURCE};
use crate::instance::{Arm, FmuError, Mode};
use crate::layout::{instantiation_token, Resource, ARM_RESOURCE};
use std::path::Path;

/// An instance's model.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum Model {
    /// The arm's plant.
    Arm(Arm),
    /// A tuned controller.
    Controller(Controller),
}

macro_rules! each {
    ($self:ident, $m:ident => $e:expr) => {
        match $self {
            Model::Arm($m) => $e,
            Model::Controller($m) => $e,
        }
    };
}

impl Model {
    /// The model of the FMU whose resources are at `resource_path`: its controller if it
    /// has `controller.json`, else its arm; checked against the instantiation `token`.
    pub fn load(resource_path: Option<&str>, token: Option<&str>) -> Result<Self, String> {
        let dir = resource_path.ok_or(
            "no resource path (null or not UTF-8): this FMU reads its model from resources/; pass the path of the extracted FMU's resources/ directory",
        )?;
        let controller = Path::new(dir).join(CONTROLLER_RESOURCE);
        let (file, what) = if controller.is_file() {
            (controller, "controller")
        } else {
            (Path::new(dir).join(ARM_RESOURCE), "arm")
        };
        let json = cosim_model::files::read_text(
            &file,
            cosim_model::files::MAX_TEXT_BYTES,
            "an FMU's resource",
            "export the FMU again with `cosim export fmu`",
        )
        .map_err(|e| {
            format!(
                "cannot read the {what} from {}: {e}; the FMU's resources/{ARM_RESOURCE} (or {CONTROLLER_RESOURCE}) is missing (export the FMU again with `cosim export fmu`)",
                file.display()
            )
        })?;
        let expected = instantiation_token(&json);
        match token {
            Some(t) if t == expected => {}
            given => {
                return Err(format!(
                    "instantiation token {given:?} does not match this binary and {} (expected {expected:?}): the FMU's binary, resources and modelDescription.xml are not from one `cosim export fmu`",
                    file.display()
                ))
            }
        }
        let bad = |e: serde_json::Error| {
            format!(
                "{} is not the {what} of a cosim FMU: {e}; export the FMU again with `cosim export fmu`",
                file.display()
            )
        };
        if what == "controller" {
            let resource: ControllerResource = serde_json::from_str(&json).map_err(bad)?;
            Controller::new(&resource)
                .map(Model::Controller)
                .map_err(|e| e.0)
        } else {
            let resource: Resource = serde_json::from_str(&json).map_err(bad)?;
            Arm::new(resource.arm, resource.gravity)
                .map(Model::Arm)
                .map_err(|e| e.0)
        }
    }

    /// Whether `other` is a model of the same kind and size (an FMU state of one can be
    /// set into the other).
    pub fn same_kind(&self, other: &Model) -> bool {
        match (self, other) {
            (Model::Arm(a), Model::Arm(b)) => a.dof() == b.dof(),
            (Model::Controller(a), Model::Controller(b)) => a.dof() == b.dof(),
            _ => false,
        }
    }

    /// The state machine's state.
    pub fn mode(&self) -> Mode {
        each!(self, m => m.mode())
    }

    /// The time of the last communication point.
    pub fn time(&self) -> f64 {
        each!(self, m => m.time())
    }

    /// `fmi3GetFloat64`.
    pub fn get_f64(&self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        each!(self, m => m.get_f64(vrs, values))
    }

    /// `fmi3SetFloat64`.
    pub fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        each!(self, m => m.set_f64(vrs, values))
    }

    /// `fmi3GetUInt32`.
    pub fn get_u32(&self, vrs: &[u32], values: &mut [u32]) -> Result<(), FmuError> {
        match self {
            Model::Arm(a) => a.get_u32(vrs, values),
            Model::Controller(c) => c.no_u32(vrs),
        }
    }

    /// `fmi3SetUInt32`.
    pub fn set_u32(&mut self, vrs: &[u32], values: &[u32]) -> Result<(), FmuError> {
        match self {
            Model::Arm(a) => a.set_u32(vrs, values),
            Model::Controller(c) => c.no_u32(vrs),
        }
    }

    /// `fmi3EnterInitializationMode`.
    pub fn enter_initialization(&mut self, start_time: f64) -> Result<(), FmuError> {
        each!(self, m => m.enter_initialization(start_time))
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        each!(self, m => m.exit_initialization())
    }

    /// `fmi3DoStep`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        each!(self, m => m.do_step(t, h))
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        each!(self, m => m.terminate())
    }

    /// `fmi3Reset`.
    pub fn reset(&mut self) {
        each!(self, m => m.reset())
    }
}

//! Choosing the plant's physics engine: [`PlantEngine`] names one (`rigid`, the default,
//! or `rapier`, the reference), [`EnginePlant`] builds and runs either behind the one
//! [`Plant`] trait, without dynamic dispatch.
//!
//! ```
//! use cosim_model::model::ArmModel;
//! use cosim_plant::{EnginePlant, EngineOptions, Plant, PlantEngine};
//! let engine: PlantEngine = "rigid".parse().unwrap();
//! let plant = EnginePlant::new(engine, ArmModel::paper_6dof(), EngineOptions::default()).unwrap();
//! assert_eq!(plant.dof(), 6);
//! ```

use crate::plant::Plant;
use crate::{RapierArm, RapierOptions, RigidArm, RigidOptions};
use cosim_bus::PlantStatus;
use cosim_model::model::{ArmModel, ModelError};

cosim_model::named_enum! {
    /// A plant's physics engine. Its names (`rapier`, `rigid`) come from this one list
    /// ([`cosim_model::named_enum!`]): flags, config files, result files and the plant
    /// process's command line ([`PlantSpec::args`]) spell it alike.
    #[derive(Default)]
    pub enum PlantEngine: "plant engine" {
        /// rapier3d's multibody joints (the rapier plant): semi-implicit Euler, first order.
        /// The reference the rigid-body plant is checked against (converged, at many
        /// substeps).
        Rapier = "rapier",
        /// The reduced-coordinate rigid-body plant: RK4, fourth order. The default: at one
        /// step per control period its objectives are within 0.5 % of the converged
        /// solution, where rapier needs 8 substeps.
        #[default]
        Rigid = "rigid",
    }
}

/// A name that is not an engine.
pub type UnknownEngine = cosim_model::names::UnknownName;

/// What both engines take: steps per control period and whether joint ranges are limits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use]
pub struct EngineOptions {
    /// Physics steps (rapier) or RK4 steps (rigid) per control period. Default 1.
    pub substeps: u32,
    /// Enforce the model's joint ranges as limits. Default true.
    pub joint_limits: bool,
}

impl Default for EngineOptions {
    fn default() -> Self {
        Self {
            substeps: 1,
            joint_limits: true,
        }
    }
}

/// Everything that builds a plant but its arm: the engine and its options. A study's plant
/// is `StudyConfig::plant_spec().build(arm)` wherever it runs: in-process, in the report's
/// replay, and in a plant process, which gets the spec as its command line
/// ([`PlantSpec::args`], parsed back by `cosim plant`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[must_use]
pub struct PlantSpec {
    /// The engine.
    pub engine: PlantEngine,
    /// Its options.
    pub options: EngineOptions,
}

impl PlantSpec {
    /// The plant of `model` this spec describes (see [`EnginePlant::new`]).
    pub fn build(&self, model: ArmModel) -> Result<EnginePlant, ModelError> {
        EnginePlant::new(self.engine, model, self.options)
    }

    /// The flags of a plant process (`cosim plant`) that give this spec:
    /// `--plant-engine NAME --substeps N`, and `--no-joint-limits` when they are off.
    pub fn args(&self) -> Vec<String> {
        let mut args = vec![
            "--plant-engine".to_string(),
            self.engine.name().to_string(),
            "--substeps".to_string(),
            self.options.substeps.to_string(),
        ];
        if !self.options.joint_limits {
            args.push("--no-joint-limits".into());
        }
        args
    }
}

/// A plant of either engine.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)]
pub enum EnginePlant {
    /// rapier3d's multibody.
    Rapier(RapierArm),
    /// The reduced-coordinate rigid-body plant.
    Rigid(RigidArm),
}

impl EnginePlant {
    /// A plant of `model` simulated by `engine`; fails if the model (or, for the rigid
    /// plant, `options.substeps == 0`) is invalid.
    pub fn new(
        engine: PlantEngine,
        model: ArmModel,
        options: EngineOptions,
    ) -> Result<Self, ModelError> {
        Ok(match engine {
            PlantEngine::Rapier => EnginePlant::Rapier(RapierArm::new(
                model,
                RapierOptions {
                    substeps: options.substeps,
                    joint_limits: options.joint_limits,
                    ..RapierOptions::default()
                },
            )?),
            PlantEngine::Rigid => EnginePlant::Rigid(RigidArm::new(
                model,
                RigidOptions {
                    substeps: options.substeps,
                    joint_limits: options.joint_limits,
                    ..RigidOptions::default()
                },
            )?),
        })
    }

    /// The engine.
    pub fn engine(&self) -> PlantEngine {
        match self {
            EnginePlant::Rapier(_) => PlantEngine::Rapier,
            EnginePlant::Rigid(_) => PlantEngine::Rigid,
        }
    }
}

macro_rules! both {
    ($self:ident, $p:ident => $e:expr) => {
        match $self {
            EnginePlant::Rapier($p) => $e,
            EnginePlant::Rigid($p) => $e,
        }
    };
}

impl Plant for EnginePlant {
    fn dof(&self) -> usize {
        both!(self, p => p.dof())
    }
    /// The arm's name and the engine, as the plant's hello carries it: "paper-6dof (rigid)".
    fn name(&self) -> String {
        format!("{} ({})", both!(self, p => p.name()), self.engine())
    }
    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus> {
        both!(self, p => p.set_lanes(lanes))
    }
    fn set_gravity(&mut self, gravity: [f64; 3]) -> Result<(), PlantStatus> {
        both!(self, p => p.set_gravity(gravity))
    }
    fn takes_variants(&self) -> bool {
        both!(self, p => p.takes_variants())
    }
    fn set_variants(
        &mut self,
        variants: Option<&[cosim_bus::LaneVariant]>,
    ) -> Result<(), PlantStatus> {
        both!(self, p => p.set_variants(variants))
    }
    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        both!(self, p => p.reset_lane(lane, q0, qd0))
    }
    fn step(&mut self, tau: &[f64], dt: f64) {
        both!(self, p => p.step(tau, dt))
    }
    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        both!(self, p => p.read_state(q, qd))
    }
    fn joint_sin_cos(&self, sin_cos: &mut [f64]) -> bool {
        both!(self, p => p.joint_sin_cos(sin_cos))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn engines_parse_print_and_build() {
        for e in PlantEngine::ALL {
            assert_eq!(e.name().parse::<PlantEngine>().unwrap(), e);
            let p = EnginePlant::new(e, ArmModel::single_joint(), EngineOptions::default());
            let p = p.unwrap();
            assert_eq!(p.engine(), e);
            // The hello says which engine runs.
            assert_eq!(p.name(), format!("single-joint ({e})"));
        }
        assert_eq!(PlantEngine::default(), PlantEngine::Rigid);
        let err = "mujoco".parse::<PlantEngine>().unwrap_err().to_string();
        assert_eq!(
            err,
            "unknown plant engine `mujoco`, expected `rapier` or `rigid`"
        );
        let zero = EngineOptions {
            substeps: 0,
            ..EngineOptions::default()
        };
        let err = EnginePlant::new(PlantEngine::Rigid, ArmModel::single_joint(), zero);
        assert!(err.unwrap_err().to_string().contains("substeps"));
    }

    #[test]
    fn rigid_engine_plant_steps_as_the_rigid_arm() {
        let model = ArmModel::paper_6dof();
        let mut a =
            EnginePlant::new(PlantEngine::Rigid, model.clone(), EngineOptions::default()).unwrap();
        let mut b = RigidArm::new(model, RigidOptions::default()).unwrap();
        let q0 = [0.1, -0.2, 0.3, 0.0, 0.4, 0.1];
        a.reset_lane(0, &q0, &[0.0; 6]);
        b.reset_lane(0, &q0, &[0.0; 6]);
        for k in 0..50 {
            let tau = [k as f64 * 0.3, -1.0, 2.0, 0.5, -0.2, 0.1];
            a.step(&tau, 1e-3);
            b.step(&tau, 1e-3);
        }
        let (mut qa, mut va, mut qb, mut vb) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
        a.read_state(&mut qa, &mut va);
        b.read_state(&mut qb, &mut vb);
        assert_eq!(qa, qb);
        assert_eq!(va, vb);
        assert_ne!(qa, q0);
    }
}

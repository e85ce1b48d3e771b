//! A study's plant, wherever it comes from (the cargo feature `import`): a built-in engine
//! ([`cosim_plant::PlantSpec`]) or an FMU ([`FmuSource`]). [`PlantSource::build`] makes it
//! ([`AnyPlant`], one [`Plant`] without dynamic dispatch) in an in-process worker, the
//! report's replay and a plant process, which gets the source as its command line
//! ([`PlantSource::args`]).

use crate::import::{FmuMap, FmuPlant};
use cosim_bus::PlantStatus;
use cosim_model::model::ArmModel;
use cosim_plant::{EnginePlant, Plant, PlantSpec};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// An FMU as the plant: `[study.fmu]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuSource {
    /// The FMU file (FMI 3.0, co-simulation, a binary for x86_64 Linux).
    pub file: PathBuf,
    /// Which of its variables are the torques, angles, rates and initial state
    /// (`[study.fmu.map]`); default: the names of cosim's own FMU.
    #[serde(default)]
    pub map: FmuMap,
}

/// Where a study's plant comes from.
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum PlantSource {
    /// A built-in engine and its options.
    Engine(PlantSpec),
    /// An FMU, stepped `substeps` times per control period.
    Fmu {
        /// The FMU and its mapping.
        source: FmuSource,
        /// `fmi3DoStep` calls per control period.
        substeps: u32,
    },
}

impl PlantSource {
    /// The plant of `arm`: the engine's, or the FMU's, which must have the arm's DOF.
    pub fn build(&self, arm: ArmModel) -> Result<AnyPlant, String> {
        match self {
            PlantSource::Engine(spec) => spec
                .build(arm)
                .map(AnyPlant::Engine)
                .map_err(|e| e.to_string()),
            PlantSource::Fmu { source, substeps } => {
                FmuPlant::open(&source.file, arm.dof(), &source.map, *substeps)
                    .map(AnyPlant::Fmu)
                    .map_err(|e| e.to_string())
            }
        }
    }

    /// Steps per control period (the engine's, or `fmi3DoStep` calls).
    pub fn substeps(&self) -> u32 {
        match self {
            PlantSource::Engine(spec) => spec.options.substeps,
            PlantSource::Fmu { substeps, .. } => *substeps,
        }
    }

    /// The flags of a plant process (`cosim plant`) that give this source: the engine's
    /// ([`PlantSpec::args`]), or `--plant-fmu FILE --fmu-map JSON --substeps N`.
    pub fn args(&self) -> Vec<String> {
        match self {
            PlantSource::Engine(spec) => spec.args(),
            PlantSource::Fmu { source, substeps } => vec![
                "--plant-fmu".into(),
                source.file.display().to_string(),
                "--fmu-map".into(),
                // A table of strings and lists of strings always serializes.
                serde_json::to_string(&source.map).unwrap_or_default(),
                "--substeps".into(),
                substeps.to_string(),
            ],
        }
    }
}

/// A plant of a built-in engine or an FMU.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)]
pub enum AnyPlant {
    /// A built-in engine's.
    Engine(EnginePlant),
    /// An FMU's.
    Fmu(FmuPlant),
}

macro_rules! each {
    ($self:ident, $p:ident => $e:expr) => {
        match $self {
            AnyPlant::Engine($p) => $e,
            AnyPlant::Fmu($p) => $e,
        }
    };
}

impl Plant for AnyPlant {
    fn dof(&self) -> usize {
        each!(self, p => p.dof())
    }
    fn name(&self) -> String {
        each!(self, p => p.name())
    }
    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus> {
        each!(self, p => p.set_lanes(lanes))
    }
    fn set_gravity(&mut self, gravity: [f64; 3]) -> Result<(), PlantStatus> {
        each!(self, p => p.set_gravity(gravity))
    }
    fn takes_variants(&self) -> bool {
        each!(self, p => p.takes_variants())
    }
    fn set_variants(
        &mut self,
        variants: Option<&[cosim_bus::LaneVariant]>,
    ) -> Result<(), PlantStatus> {
        each!(self, p => p.set_variants(variants))
    }
    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        each!(self, p => p.reset_lane(lane, q0, qd0))
    }
    fn step(&mut self, tau: &[f64], dt: f64) {
        each!(self, p => p.step(tau, dt))
    }
    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        each!(self, p => p.read_state(q, qd))
    }
    fn joint_sin_cos(&self, sin_cos: &mut [f64]) -> bool {
        each!(self, p => p.joint_sin_cos(sin_cos))
    }
}

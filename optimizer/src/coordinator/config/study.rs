//! [`StudyConfig`]: the simulated closed loop (arm, controller, objectives, episode,
//! plant, reference, bounds, fuzzy groups), and the choices it names.

use super::constraints::Constraints;
use super::objectives::ObjectiveList;
use crate::coordinator::bounds::BoundsConfig;
use cosim_controller::objectives::Objective;
use cosim_model::model::BuiltinArm;
use serde::{Deserialize, Serialize};

cosim_model::named_enum! {
    /// Which controller the swarm tunes (also `--controller`: each variant's first line is
    /// its help).
    pub enum ControllerChoice: "controller" {
        /// PID per joint.
        ///
        /// The decision vector is `[kp, ki, kd]` per joint.
        Pid = "pid",
        /// Fuzzy PID per joint.
        ///
        /// The fuzzy PID of §2.3.2; the decision vector is the fuzzy-PID layout of the groups
        /// in `study.fuzzy` (see `cosim_controller::params`).
        FuzzyPid = "fuzzy-pid",
    }
}

/// What of the fuzzy PID the swarm moves (the rest keeps the paper's values: Table 2,
/// unit scale factors, base gains 100 / 10 / 10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FuzzyStudyConfig {
    /// Free groups. Default: scale factors, rule weights and base gains.
    pub groups: cosim_controller::ParamGroups,
    /// One set of scale factors for all joints. Default true.
    pub shared_scales: bool,
    /// How the membership-function vertices are encoded when `placement` is free:
    /// `sorted` (a partition in term order, the default) or `free` (unsorted, up to
    /// 1.25 D, as the paper's Table 6; see `cosim_controller::params`).
    pub vertices: cosim_controller::Vertices,
}

impl Default for FuzzyStudyConfig {
    fn default() -> Self {
        let groups = cosim_controller::ParamGroups {
            placement: false,
            consequents: false,
            ..cosim_controller::ParamGroups::ALL
        };
        Self {
            groups,
            shared_scales: true,
            vertices: cosim_controller::Vertices::Sorted,
        }
    }
}

cosim_model::named_enum! {
    /// Shape of the reference trajectory (also `--reference`: each variant's first line is
    /// its help).
    pub enum ReferenceKind: "reference" {
        /// Minimum-jerk move per joint.
        ///
        /// Per joint, a minimum-jerk move from rest at 0 by `amplitude` (default: derived
        /// from the joint's range) over `move_time`, then hold.
        Quintic = "quintic",
        /// The tool on the built-in Cartesian circle (6-joint arms).
        ///
        /// The circle is run at `speed_mm_s`, through IK (see `cosim_model::trajectory`).
        Cartesian = "cartesian",
        /// The joint-space ramp to cruise speed (§3.1).
        ///
        /// The joint-space ramp-to-cruise of §3.1, at `speed_mm_s`.
        Ramp = "ramp",
    }
}

/// The reference the joints track.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceConfig {
    /// Shape. Default quintic.
    pub kind: ReferenceKind,
    /// Tool speed of the Cartesian and ramp references (mm/s). Default 180 (§3.1).
    pub speed_mm_s: f64,
    /// Move per joint (rad); one value applies to every joint. Default empty: derived per
    /// joint from the arm, 1 rad within 0.9 of the joint's range from the start
    /// ([`quintic_amplitudes`](crate::coordinator::quintic_amplitudes)).
    pub amplitude: Vec<f64>,
    /// Duration of the move (s). Default 1.0.
    pub move_time: f64,
    /// The Cartesian circle's home pose (deg, one per joint): its tool point is the
    /// circle's centre. Default: the paper's on the paper arm, else derived from the model
    /// (`cosim_model::trajectory::CircleSpec::for_chain`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home_deg: Option<Vec<f64>>,
    /// The Cartesian circle's radius (mm). Default 100 (a fifth of the reach on a small arm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_mm: Option<f64>,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self {
            kind: ReferenceKind::Quintic,
            speed_mm_s: 180.0,
            amplitude: Vec::new(),
            move_time: 1.0,
            home_deg: None,
            radius_mm: None,
        }
    }
}

/// `study.gravity` as read: exactly three numbers (serde's own arrays would drop a fourth
/// silently); a single number is refused with the vector it likely meant.
fn three_numbers<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Raw {
        List(Vec<f64>),
        Number(f64),
        Other(serde::de::IgnoredAny),
    }
    let what = "three numbers (m/s², the base frame's x, y, z)";
    match Option::<Raw>::deserialize(d)? {
        None => Ok(None),
        Some(Raw::List(v)) => <[f64; 3]>::try_from(v.as_slice()).map(Some).map_err(|_| {
            serde::de::Error::custom(format!("study.gravity: needs {what}, got {}", v.len()))
        }),
        Some(Raw::Number(g)) => Err(serde::de::Error::custom(format!(
            "study.gravity: needs {what}, got the single number {}: for gravity along the base's z write gravity = [0, 0, {}]",
            cosim_model::show(g),
            cosim_model::show(g)
        ))),
        Some(Raw::Other(_)) => Err(serde::de::Error::custom(format!(
            "study.gravity: needs {what}, such as [0, 0, -9.81]"
        ))),
    }
}

/// The simulated closed loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudyConfig {
    /// Built-in arm. Default "single-joint". Unused when `model` is given.
    pub arm: BuiltinArm,
    /// The user's own arm: a model file (TOML, or URDF if it ends in `.urdf`), read once by
    /// the coordinator and sent to every plant process by content. Replaces `arm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<std::path::PathBuf>,
    /// A URDF model's tip link (its tool frame); needed when it has several leaf links.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<String>,
    /// A URDF model's base link; default: its root.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// Controller tuned. Default pid.
    pub controller: ControllerChoice,
    /// Objectives minimised, in the order the swarm sees them: names of the objective
    /// table (`cosim_controller::objectives::Objective`), e.g. `["itae", "effort"]`; read
    /// [`StudyConfig::objectives`]. Default `["itae"]`.
    pub objectives: ObjectiveList,
    /// What a controller must meet to count (`[study.constraints]`, see [`Constraints`]).
    /// Default: none.
    #[serde(skip_serializing_if = "Constraints::is_empty")]
    pub constraints: Constraints,
    /// Control period (s). Default 0.001.
    pub dt: f64,
    /// Episode length (s). Default 2.0.
    pub duration: f64,
    /// Physics steps per control period (rapier), or RK4 steps (rigid). Default 1.
    pub substeps: u32,
    /// The plant's physics engine: `rigid` (reduced-coordinate rigid-body dynamics, RK4;
    /// the default) or `rapier` (rapier3d's multibody, semi-implicit Euler; the reference
    /// the rigid plant is checked against). Default rigid.
    pub plant_engine: cosim_plant::PlantEngine,
    /// An FMU as the plant instead of a built-in engine (`[study.fmu]`: `file`, and the
    /// mapping table `[study.fmu.map]`; `--plant-fmu FILE`): FMI 3.0 co-simulation, one
    /// instance per lane, `substeps` calls of `fmi3DoStep` per control period. The arm's
    /// kinematics (the tool path, the report) still come from `arm` or `model`, whose DOF
    /// the FMU must have. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fmu: Option<cosim_fmu::plant::FmuSource>,
    /// Gravitational acceleration in the arm's base frame (m/s², three finite numbers;
    /// `[0, 0, -9.81]` is Earth's with the base's z up); read [`StudyConfig::gravity`].
    /// Absent (the default): none for a built-in arm, Earth's for a model file
    /// (`cosim_model::dynamics::effective_gravity`). The built-in arms and the paper's
    /// presets keep none because that is the paper's reading: its dynamics run (§3.1) has
    /// no gravity, and its arm's drives are sized without it; a study of one's own arm
    /// from a model file is of an arm that must hold itself up.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "three_numbers"
    )]
    pub gravity: Option<[f64; 3]>,
    /// The reference trajectory.
    pub reference: ReferenceConfig,
    /// Search bounds (`[study.bounds]`): PID gains, fuzzy base gains, scale factors and
    /// domains. Default: derived from the arm (see `bounds`' module docs); `cosim config`
    /// prints the effective values.
    pub bounds: BoundsConfig,
    /// The fuzzy PID's free groups (controller = fuzzy-pid).
    pub fuzzy: FuzzyStudyConfig,
    /// Robust tuning (`[study.robust]`): each particle scored on `variants` perturbed
    /// plants (payload, masses, friction, drives, sensor noise, delay), its objectives
    /// aggregated over them (see [`cosim_model::variant::Robust`]). Default: off, the
    /// nominal plant only.
    #[serde(skip_serializing_if = "robust_is_off")]
    pub robust: cosim_model::variant::Robust,
}

/// Whether `[study.robust]` is the default (off): result files of nominal studies do not
/// carry it.
fn robust_is_off(r: &cosim_model::variant::Robust) -> bool {
    *r == cosim_model::variant::Robust::default()
}

impl Default for StudyConfig {
    fn default() -> Self {
        Self {
            arm: BuiltinArm::SingleJoint,
            model: None,
            tip: None,
            base: None,
            controller: ControllerChoice::Pid,
            objectives: ObjectiveList::itae(),
            constraints: Constraints::default(),
            dt: 0.001,
            duration: 2.0,
            substeps: 1,
            plant_engine: cosim_plant::PlantEngine::Rigid,
            fmu: None,
            gravity: None,
            reference: ReferenceConfig::default(),
            bounds: BoundsConfig::default(),
            fuzzy: FuzzyStudyConfig::default(),
            robust: cosim_model::variant::Robust::default(),
        }
    }
}

impl StudyConfig {
    /// The arm the study simulates: the model file's (checked for everything a simulation
    /// needs), or the built-in arm's. The error says what is wrong, in words.
    pub fn arm_model(&self) -> Result<cosim_model::model::ArmModel, String> {
        let Some(path) = &self.model else {
            return Ok(self.arm.model());
        };
        let urdf = cosim_model::urdf::UrdfImport {
            tip_link: self.tip.clone(),
            base_link: self.base.clone(),
            ..cosim_model::urdf::UrdfImport::default()
        };
        let model = cosim_model::model_file::load_model_with(path, &urdf)
            .map_err(|e| cosim_bus::logging::error_line(&e))?;
        model.validate().map_err(|e| {
            format!(
                "{}: {e}; a study simulates the arm, so it needs every joint's limits and every link's inertial",
                path.display()
            )
        })?;
        Ok(model)
    }

    /// The arm's name for reports: the built-in name, or the model's with its file.
    pub fn arm_label(&self) -> String {
        match &self.model {
            None => self.arm.name().to_string(),
            Some(p) => match self.arm_model() {
                Ok(m) => format!("{} (from {})", m.name, p.display()),
                Err(_) => p.display().to_string(),
            },
        }
    }

    /// The built-in engine's plant (with its arm): the engine, `substeps` per control
    /// period, joint limits on. What [`StudyConfig::plant_source`] builds when the study
    /// has no FMU.
    pub fn plant_spec(&self) -> cosim_plant::PlantSpec {
        cosim_plant::PlantSpec {
            engine: self.plant_engine,
            options: cosim_plant::EngineOptions {
                substeps: self.substeps,
                joint_limits: true,
            },
        }
    }

    /// What builds the study's plant (with its arm): the FMU if the study names one, else
    /// the built-in engine ([`StudyConfig::plant_spec`]). The one definition of a study's
    /// plant: in-process workers, plant processes (its
    /// [`cosim_fmu::plant::PlantSource::args`]), the report's replay and the benchmarks
    /// all build it from this.
    pub fn plant_source(&self) -> cosim_fmu::plant::PlantSource {
        match &self.fmu {
            Some(source) => cosim_fmu::plant::PlantSource::Fmu {
                source: source.clone(),
                substeps: self.substeps,
            },
            None => cosim_fmu::plant::PlantSource::Engine(self.plant_spec()),
        }
    }

    /// The study's plant in words, for reports and messages: `the FMU FILE` or `the
    /// built-in rigid plant`.
    pub fn plant_label(&self) -> String {
        match &self.fmu {
            Some(fmu) => format!("the FMU {}", fmu.file.display()),
            None => format!("the built-in {} plant", self.plant_engine),
        }
    }

    /// The plant variants every particle is scored on (`study.robust`, drawn from its
    /// seed): none when robust tuning is off. The one place a study's variants are drawn:
    /// the coordinator, a remote host and the report's replay draw the same ones.
    pub fn variants(
        &self,
        arm: &cosim_model::model::ArmModel,
    ) -> Vec<cosim_model::variant::Variant> {
        self.robust.draw(self.robust.seed, arm.dof())
    }

    /// [`StudyConfig::variants`] in the wire's form, each with its index: what every lane
    /// of a variant carries in its episode.
    pub fn lane_variants(&self, arm: &cosim_model::model::ArmModel) -> Vec<cosim_bus::LaneVariant> {
        self.variants(arm)
            .iter()
            .enumerate()
            .map(|(i, v)| cosim_plant::variant::to_wire(v, i as u32))
            .collect()
    }

    /// The gravity the study's plants simulate (base frame, m/s²): `gravity` if given,
    /// else the default of the study's arm (none for a built-in arm, Earth's for a model
    /// file). The one place a study's gravity is decided: every episode's spec carries it
    /// to the plant, in-process, in a plant process, on a remote host and in the report's
    /// replay alike.
    pub fn gravity(&self) -> [f64; 3] {
        cosim_model::dynamics::effective_gravity(self.gravity, self.model.is_some())
    }

    /// What a run says at its start when the study's arm takes the model file's default
    /// gravity (none is given): `None` otherwise.
    pub fn gravity_note(&self) -> Option<String> {
        (self.gravity.is_none() && self.model.is_some())
            .then(|| cosim_model::dynamics::default_gravity_note("study.gravity"))
    }

    /// The objectives the study minimises, in the order the swarm sees them: what every
    /// consumer (fronts, points A/B/C, figures, compare, progress and summaries) asks.
    pub fn objectives(&self) -> &[Objective] {
        self.objectives.as_slice()
    }

    /// Number of control steps of one episode.
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }
}

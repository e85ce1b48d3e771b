//! Per-lane measures, accumulated every control step (docs/paper.md, reading 11), and
//! the one definition of them: [`Objective`]. Any of them can be a study's objective or
//! carry one of its constraints.
//!
//! With `e_kj = q_ref,j(t_k) - q_j(t_k)` and `u_kj` the torque held over `[t_k, t_k+1)`,
//! for k = 0..N-1 (left Riemann sums, the torque's own interval), every lane reports the
//! values of [`Objective::ALL`], in that order: on the wire (`COUNT` values per lane in
//! `EpisodeResult::objectives`, then the lane's [`Accumulator::joint_maxima`]) and in result
//! files (an object keyed by [`Objective::name`]). Adding a measure means adding one entry
//! to the table below (and its computation in [`Accumulator::values`], which the compiler
//! asks for).
//!
//! The tool measures compare the tool point of the plant's `q` with that of `q_ref` by
//! forward kinematics ([`tool_deviation`]) at every sample k = 0..N, the final state
//! included; so do the largest joint errors. A lane without kinematics reports 0 for them.
//!
//! A lane whose state turns non-finite is *diverged*: from then on it gets zero torque,
//! and every measure becomes [`PENALTY`].

use cosim_bus::EpisodeResult;
use cosim_model::kinematics::{Chain, MAX_JOINTS};
use cosim_model::nalgebra::Vector3;
use serde::de::{Error as _, MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Defines [`Objective`] from one table: per objective its doc, variant, the name it has
/// in result files and config files, and how reports show it: a short label, its unit (in
/// figures' ASCII) and what the point least in it is called. The variants' order is the
/// order on the wire and in the files.
macro_rules! objective_table {
    ($(
        $(#[doc = $doc:literal])+
        $variant:ident = $name:literal {
            label: $label:literal,
            unit: $unit:literal,
            least: $least:literal $(,)?
        },
    )+) => {
        /// One value every lane of an episode reports (see the [module docs](self)).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Objective {
            $( $(#[doc = $doc])+ $variant, )+
        }

        /// Number of objectives, [`Objective::ALL`]'s length.
        pub const COUNT: usize = [$(Objective::$variant),+].len();

        impl Objective {
            /// Every objective, in wire and file order.
            pub const ALL: [Objective; COUNT] = [$(Objective::$variant),+];

            /// Every objective's name in result files, in wire and file order.
            pub const NAMES: [&'static str; COUNT] = [$($name),+];

            /// What it measures, with its unit.
            pub const fn doc(self) -> &'static str {
                match self {
                    $(Objective::$variant => concat!($($doc),+),)+
                }
            }

            /// Its short label in reports and figures (`ITAE`, `effort`).
            pub const fn label(self) -> &'static str {
                match self {
                    $(Objective::$variant => $label,)+
                }
            }

            /// Its unit, as figures print it (`rad s^2`).
            pub const fn unit(self) -> &'static str {
                match self {
                    $(Objective::$variant => $unit,)+
                }
            }

            /// What the point least in it is called in a report (point A is least in a
            /// study's first objective, C in its last): `best tracking`, `least effort`.
            pub const fn least(self) -> &'static str {
                match self {
                    $(Objective::$variant => $least,)+
                }
            }
        }
    };
}

objective_table! {
    /// ITAE of the joint error summed over joints, `sum_k t_k * sum_j |e_kj| * dt` (rad·s²).
    Itae = "itae" { label: "ITAE", unit: "rad s^2", least: "best tracking" },
    /// Effort, the integral of |torque| summed over joints, `sum_k sum_j |u_kj| * dt` (N·m·s).
    Effort = "effort" { label: "effort", unit: "N m s", least: "least effort" },
    /// Joint-angle deviation norm, `sqrt(sum_k sum_j e_kj^2)` (rad).
    ErrorNorm = "error_norm" { label: "error norm", unit: "rad", least: "least error norm" },
    /// Controller output norm, `sqrt(sum_k sum_j u_kj^2)` (N·m).
    TorqueNorm = "torque_norm" { label: "torque norm", unit: "N m", least: "least torque norm" },
    /// Largest distance of the tool point from the reference path's, `max_k |p(q_k) -
    /// p(q_ref,k)|`, k = 0..N (mm).
    MaxToolDeviation = "max_tool_deviation_mm" {
        label: "max tool deviation", unit: "mm", least: "least tool deviation",
    },
    /// RMS of that distance over k = 0..N (mm).
    RmsToolDeviation = "rms_tool_deviation_mm" {
        label: "RMS tool deviation", unit: "mm", least: "least RMS tool deviation",
    },
    /// Largest joint error, `max_k max_j |e_kj|`, k = 0..N (rad).
    MaxJointError = "max_joint_error_rad" {
        label: "max joint error", unit: "rad", least: "least joint error",
    },
    /// Largest torque as a fraction of its joint's limit, `max_k max_j |u_kj| / u_max,j`
    /// (1: the controller saturates).
    PeakTorqueFraction = "peak_torque_fraction" {
        label: "peak torque", unit: "of the limit", least: "least peak torque",
    },
    /// Torque chatter: the torque's total variation per second in torque limits, averaged
    /// over joints, `sum_j sum_k |u_kj - u_k-1,j| / u_max,j / (n T)` (1/s). A smooth move
    /// scores well under 1; a torque that swings between its limits at f Hz scores 4 f.
    TorqueChatter = "torque_chatter" {
        label: "torque chatter", unit: "1/s", least: "least chatter",
    },
}

/// The measures files of the release before them lack (read as NaN: not measured).
const ADDED_IN_FORMAT_3: [Objective; 5] = [
    Objective::MaxToolDeviation,
    Objective::RmsToolDeviation,
    Objective::MaxJointError,
    Objective::PeakTorqueFraction,
    Objective::TorqueChatter,
];

// Every lane's values and its per-joint maxima must fit its slot of the wire's
// `EpisodeResult::objectives`, and the arm's kinematics the reference's room.
const _: () = assert!(COUNT + cosim_bus::MAX_DOF <= cosim_bus::MAX_OBJECTIVES);
const _: () = assert!(cosim_model::kinematics::MAX_WIRE_LEN == cosim_bus::MAX_KINEMATICS);

impl Objective {
    /// Its position in [`Objective::ALL`] (and in a lane's values).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Its name in result files (`result.json`).
    pub const fn name(self) -> &'static str {
        Self::NAMES[self.index()]
    }

    /// The objective named `name` in result files.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.name() == name)
    }

    /// The objective named `name`, or an error that lists the names.
    pub fn parse(name: &str) -> Result<Self, UnknownObjective> {
        Self::from_name(name).ok_or_else(|| UnknownObjective(name.to_string()))
    }
}

/// A name that is not in the objective table.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown objective `{0}`; the objectives are {names}", names = Objective::NAMES.join(", "))]
pub struct UnknownObjective(pub String);

impl std::fmt::Display for Objective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Objective {
    type Err = UnknownObjective;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

/// By name (`"itae"`), as in result files.
impl Serialize for Objective {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Objective {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        Self::parse(&name).map_err(D::Error::custom)
    }
}

/// Objective value of a diverged lane: large, finite, and the same for every objective.
pub const PENALTY: f64 = 1.0e12;

/// The values of one lane, one per [`Objective`]; in result files an object keyed by the
/// objectives' names (`{"itae": .., "effort": .., ..}`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObjectiveValues(pub [f64; COUNT]);

impl ObjectiveValues {
    /// The value of `objective`.
    pub fn get(&self, objective: Objective) -> f64 {
        self.0[objective.index()]
    }

    /// Lane `lane`'s values in an episode result (each lane's `n_objectives` values
    /// start with them), or `None` if the lane is beyond the result's room or the result
    /// carries fewer values per lane.
    pub fn from_result(result: &EpisodeResult, lane: usize) -> Option<Self> {
        let n = result.n_objectives as usize;
        if n < COUNT || lane >= cosim_bus::MAX_LANES {
            return None;
        }
        let start = lane.checked_mul(n)?;
        let v = result.objectives.get(start..start + COUNT)?;
        Some(Self(v.try_into().ok()?))
    }

    /// Lane `lane`'s largest error per joint (rad), the `n_objectives - COUNT` values after
    /// its measures; `None` as for [`Self::from_result`].
    pub fn joint_maxima(result: &EpisodeResult, lane: usize) -> Option<&[f64]> {
        let n = result.n_objectives as usize;
        if n < COUNT || lane >= cosim_bus::MAX_LANES {
            return None;
        }
        let start = lane.checked_mul(n)?;
        result.objectives.get(start + COUNT..start + n)
    }

    /// Writes the values and the lane's per-joint maxima as lane `lane`'s, with `stride`
    /// values per lane (`COUNT + joint_maxima.len()`, which the compile-time checks make
    /// fit for every lane and arm).
    pub fn write_to(
        &self,
        result: &mut EpisodeResult,
        lane: usize,
        joint_maxima: &[f64],
        stride: usize,
    ) {
        let start = lane * stride;
        result.objectives[start..start + COUNT].copy_from_slice(&self.0);
        result.objectives[start + COUNT..start + COUNT + joint_maxima.len()]
            .copy_from_slice(joint_maxima);
    }

    /// Whether the value of `objective` was measured (files of an earlier release lack
    /// the later measures: NaN).
    pub fn has(&self, objective: Objective) -> bool {
        !self.get(objective).is_nan()
    }
}

impl std::ops::Index<Objective> for ObjectiveValues {
    type Output = f64;

    fn index(&self, objective: Objective) -> &f64 {
        &self.0[objective.index()]
    }
}

impl Serialize for ObjectiveValues {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(COUNT))?;
        for o in Objective::ALL {
            // NaN (not measured, from an earlier file) as `null`.
            map.serialize_entry(o.name(), &self.has(o).then_some(self[o]))?;
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for ObjectiveValues {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ValuesVisitor;

        impl<'de> Visitor<'de> for ValuesVisitor {
            type Value = ObjectiveValues;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(
                    f,
                    "an object with the numbers {}",
                    Objective::NAMES.join(", ")
                )
            }

            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut values = [None; COUNT];
                while let Some(key) = map.next_key::<String>()? {
                    let Some(o) = Objective::from_name(&key) else {
                        return Err(A::Error::unknown_field(&key, &Objective::NAMES));
                    };
                    if values[o.index()].is_some() {
                        return Err(A::Error::custom(format!("objective `{key}` given twice")));
                    }
                    values[o.index()] = Some(map.next_value::<Option<f64>>()?.unwrap_or(f64::NAN));
                }
                let mut out = [0.0; COUNT];
                for o in Objective::ALL {
                    out[o.index()] = match values[o.index()] {
                        Some(v) => v,
                        None if ADDED_IN_FORMAT_3.contains(&o) => f64::NAN,
                        None => {
                            return Err(A::Error::custom(format!(
                                "missing objective `{}`",
                                o.name()
                            )))
                        }
                    };
                }
                Ok(ObjectiveValues(out))
            }
        }

        deserializer.deserialize_map(ValuesVisitor)
    }
}

/// The distance (m) of the tool point at joint angles `q` from `reference`, the tool point
/// of the reference path at the same sample: the one computation the controller and the
/// report's replay share.
#[inline]
pub fn tool_deviation(chain: &Chain, q: &[f64], reference: &Vector3<f64>) -> f64 {
    (chain.fk_frame(q).pos - reference).norm()
}

/// Running sums of one lane. Plain data; reset overwrites it.
///
/// Per control step k = 0..N-1 a lane adds, per joint, [`Accumulator::add`] (the sums) and
/// [`Accumulator::add_joint`] (maxima and chatter), then closes the step with
/// [`Accumulator::end_step`]; the final state adds [`Accumulator::add_final_error`]; every
/// sample k = 0..N its [`Accumulator::add_tool`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Accumulator {
    itae: f64,
    effort: f64,
    e2: f64,
    u2: f64,
    tool_max: f64,
    tool_sq: f64,
    tool_samples: u32,
    joint_max: [f64; MAX_JOINTS],
    joints: usize,
    torque_peak: f64,
    variation: f64,
    last_u: [f64; MAX_JOINTS],
    steps: u32,
    time: f64,
    /// The lane's state turned non-finite.
    pub diverged: bool,
}

impl Accumulator {
    /// Adds one step's joint error `e` and torque `u` (for one joint) at time `t`.
    #[inline]
    pub fn add(&mut self, t: f64, dt: f64, e: f64, u: f64) {
        self.itae += t * e.abs() * dt;
        self.effort += u.abs() * dt;
        self.e2 += e * e;
        self.u2 += u * u;
    }

    /// Adds joint `j`'s error `e` and torque `u` of this step to the maxima and the
    /// chatter; `u_max` is the joint's torque limit (> 0).
    #[inline]
    pub fn add_joint(&mut self, j: usize, e: f64, u: f64, u_max: f64) {
        self.joint_max[j] = self.joint_max[j].max(e.abs());
        self.joints = self.joints.max(j + 1);
        let fraction = u / u_max;
        self.torque_peak = self.torque_peak.max(fraction.abs());
        if self.steps > 0 {
            self.variation += (fraction - self.last_u[j]).abs();
        }
        self.last_u[j] = fraction;
    }

    /// Closes one control step of length `dt`.
    #[inline]
    pub fn end_step(&mut self, dt: f64) {
        self.steps += 1;
        self.time += dt;
    }

    /// Adds joint `j`'s error at the final state to its maximum.
    #[inline]
    pub fn add_final_error(&mut self, j: usize, e: f64) {
        self.joint_max[j] = self.joint_max[j].max(e.abs());
        self.joints = self.joints.max(j + 1);
    }

    /// Adds one sample's tool deviation `d` (m).
    #[inline]
    pub fn add_tool(&mut self, d: f64) {
        self.tool_max = self.tool_max.max(d);
        self.tool_sq += d * d;
        self.tool_samples += 1;
    }

    /// The largest error of each joint so far (rad), one per joint added.
    pub fn joint_maxima(&self) -> &[f64] {
        &self.joint_max[..self.joints]
    }

    /// The lane's values (or the penalty for every one, if it diverged).
    pub fn values(&self) -> ObjectiveValues {
        if self.diverged {
            return ObjectiveValues([PENALTY; COUNT]);
        }
        let rms = if self.tool_samples > 0 {
            (self.tool_sq / f64::from(self.tool_samples)).sqrt()
        } else {
            0.0
        };
        let chatter = if self.time > 0.0 && self.joints > 0 {
            self.variation / (self.joints as f64 * self.time)
        } else {
            0.0
        };
        ObjectiveValues(Objective::ALL.map(|o| match o {
            Objective::Itae => self.itae,
            Objective::Effort => self.effort,
            Objective::ErrorNorm => self.e2.sqrt(),
            Objective::TorqueNorm => self.u2.sqrt(),
            Objective::MaxToolDeviation => self.tool_max * 1000.0,
            Objective::RmsToolDeviation => rms * 1000.0,
            Objective::MaxJointError => self.joint_maxima().iter().copied().fold(0.0, f64::max),
            Objective::PeakTorqueFraction => self.torque_peak,
            Objective::TorqueChatter => chatter,
        }))
    }

    /// The per-joint maxima to send with [`Self::values`]: the penalty for a diverged
    /// lane.
    pub fn wire_joint_maxima(&self, dof: usize) -> [f64; MAX_JOINTS] {
        let mut out = [0.0; MAX_JOINTS];
        for (j, v) in out[..dof].iter_mut().enumerate() {
            *v = if self.diverged {
                PENALTY
            } else {
                self.joint_max[j]
            };
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_table_numbers_and_names_every_objective() {
        for (i, o) in Objective::ALL.into_iter().enumerate() {
            assert_eq!(o.index(), i);
            assert_eq!(Objective::from_name(o.name()), Some(o));
            assert!(!o.doc().is_empty());
            assert!(!o.label().is_empty() && !o.unit().is_empty() && !o.least().is_empty());
            assert_eq!(o.to_string().parse::<Objective>().unwrap(), o);
            let json = serde_json::to_string(&o).unwrap();
            assert_eq!(json, format!("\"{}\"", o.name()));
            assert_eq!(serde_json::from_str::<Objective>(&json).unwrap(), o);
        }
        assert_eq!(Objective::from_name("bogus"), None);
        assert_eq!(
            "bogus".parse::<Objective>().unwrap_err().to_string(),
            "unknown objective `bogus`; the objectives are itae, effort, error_norm, torque_norm, \
             max_tool_deviation_mm, rms_tool_deviation_mm, max_joint_error_rad, \
             peak_torque_fraction, torque_chatter"
        );
    }

    #[test]
    fn values_round_trip_through_json_keyed_by_name() {
        let v = ObjectiveValues(Objective::ALL.map(|o| o.index() as f64 + 0.5));
        let text = serde_json::to_string(&v).unwrap();
        assert!(text.starts_with(r#"{"itae":0.5,"effort":1.5,"#), "{text}");
        assert_eq!(serde_json::from_str::<ObjectiveValues>(&text).unwrap(), v);
        let missing = serde_json::from_str::<ObjectiveValues>(r#"{"itae":1.0}"#).unwrap_err();
        assert!(
            missing.to_string().contains("missing objective `effort`"),
            "{missing}"
        );
        let unknown = serde_json::from_str::<ObjectiveValues>(r#"{"itea":1.0}"#).unwrap_err();
        assert!(unknown.to_string().contains("itea"), "{unknown}");
    }

    #[test]
    fn values_fit_the_last_lane_of_an_episode_result() {
        let mut r = cosim_bus::zeroed_box::<EpisodeResult>();
        let last = cosim_bus::MAX_LANES - 1;
        let v = ObjectiveValues(Objective::ALL.map(|o| o.index() as f64 + 1.0));
        let joints = [0.5; cosim_bus::MAX_DOF];
        let stride = COUNT + cosim_bus::MAX_DOF;
        r.n_objectives = stride as u32;
        v.write_to(&mut r, last, &joints, stride);
        assert_eq!(ObjectiveValues::from_result(&r, last), Some(v));
        assert_eq!(ObjectiveValues::joint_maxima(&r, last), Some(&joints[..]));
        assert_eq!(ObjectiveValues::from_result(&r, cosim_bus::MAX_LANES), None);
        r.n_objectives = COUNT as u32 - 1;
        assert_eq!(ObjectiveValues::from_result(&r, 0), None);
    }

    #[test]
    fn a_file_of_the_release_before_the_tool_measures_reads_them_as_not_measured() {
        let old = r#"{"itae":1.0,"effort":2.0,"error_norm":3.0,"torque_norm":4.0}"#;
        let v: ObjectiveValues = serde_json::from_str(old).unwrap();
        assert_eq!(v[Objective::Effort], 2.0);
        assert!(!v.has(Objective::MaxToolDeviation) && v.has(Objective::Itae));
        let text = serde_json::to_string(&v).unwrap();
        assert!(text.contains(r#""max_tool_deviation_mm":null"#), "{text}");
        let again: ObjectiveValues = serde_json::from_str(&text).unwrap();
        assert!(again[Objective::TorqueChatter].is_nan());
    }

    #[test]
    fn the_measures_of_a_lane() {
        let mut a = Accumulator::default();
        // Two joints, limits 2 and 4; three steps; torques 1, -1, 1 on joint 0.
        for (k, u) in [1.0, -1.0, 1.0].into_iter().enumerate() {
            a.add(k as f64 * 0.1, 0.1, 0.0, u);
            a.add_joint(0, 0.01 * k as f64, u, 2.0);
            a.add_joint(1, -0.03, 2.0, 4.0);
            a.add_tool(0.002 * k as f64);
            a.end_step(0.1);
        }
        a.add_final_error(0, -0.05);
        a.add_tool(0.001);
        let v = a.values();
        assert_eq!(a.joint_maxima(), &[0.05, 0.03]);
        assert_eq!(v[Objective::MaxJointError], 0.05);
        assert_eq!(v[Objective::PeakTorqueFraction], 0.5);
        // Joint 0 swings by 1 (in limits) twice, joint 1 not at all, over 2 joints x 0.3 s.
        assert!((v[Objective::TorqueChatter] - 2.0 / 0.6).abs() < 1e-12);
        assert!((v[Objective::MaxToolDeviation] - 4.0).abs() < 1e-12);
        let rms = ((0.0 + 4e-6 + 16e-6 + 1e-6) / 4.0f64).sqrt() * 1000.0;
        assert!((v[Objective::RmsToolDeviation] - rms).abs() < 1e-12);
    }
}

//! Per-lane objectives, accumulated every control step (docs/paper.md, reading 11), and
//! the one definition of them: [`Objective`].
//!
//! With `e_kj = q_ref,j(t_k) - q_j(t_k)` and `u_kj` the torque held over `[t_k, t_k+1)`,
//! for k = 0..N-1 (left Riemann sums, the torque's own interval), every lane reports the
//! values of [`Objective::ALL`], in that order: on the wire (`COUNT` values per lane in
//! `EpisodeResult::objectives`) and in result files (an object keyed by
//! [`Objective::name`]). Adding an objective means adding one entry to the table below (and
//! its computation in [`Accumulator::values`], which the compiler asks for).
//!
//! A lane whose state turns non-finite is *diverged*: from then on it gets zero torque,
//! and every objective becomes [`PENALTY`].

use cosim_bus::EpisodeResult;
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
}

// Every lane's values must fit its slot of the wire's `EpisodeResult::objectives`.
const _: () = assert!(COUNT <= cosim_bus::MAX_OBJECTIVES);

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

    /// Lane `lane`'s values in an episode result, or `None` if the lane is beyond the
    /// result's room (`cosim_bus::MAX_LANES`).
    pub fn from_result(result: &EpisodeResult, lane: usize) -> Option<Self> {
        let v = result.objectives.get(lane * COUNT..(lane + 1) * COUNT)?;
        Some(Self(v.try_into().ok()?))
    }

    /// Writes the values as lane `lane`'s (`lane < cosim_bus::MAX_LANES`, which the
    /// compile-time check on [`COUNT`] makes fit).
    pub fn write_to(&self, result: &mut EpisodeResult, lane: usize) {
        result.objectives[lane * COUNT..(lane + 1) * COUNT].copy_from_slice(&self.0);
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
            map.serialize_entry(o.name(), &self[o])?;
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
                    values[o.index()] = Some(map.next_value::<f64>()?);
                }
                let mut out = [0.0; COUNT];
                for o in Objective::ALL {
                    out[o.index()] = values[o.index()].ok_or_else(|| {
                        A::Error::custom(format!("missing objective `{}`", o.name()))
                    })?;
                }
                Ok(ObjectiveValues(out))
            }
        }

        deserializer.deserialize_map(ValuesVisitor)
    }
}

/// Running sums of one lane. Plain data; reset overwrites it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Accumulator {
    itae: f64,
    effort: f64,
    e2: f64,
    u2: f64,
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

    /// The lane's values (or the penalty for every one, if it diverged).
    pub fn values(&self) -> ObjectiveValues {
        if self.diverged {
            return ObjectiveValues([PENALTY; COUNT]);
        }
        ObjectiveValues(Objective::ALL.map(|o| match o {
            Objective::Itae => self.itae,
            Objective::Effort => self.effort,
            Objective::ErrorNorm => self.e2.sqrt(),
            Objective::TorqueNorm => self.u2.sqrt(),
        }))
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
            "unknown objective `bogus`; the objectives are itae, effort, error_norm, torque_norm"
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
        v.write_to(&mut r, last);
        assert_eq!(ObjectiveValues::from_result(&r, last), Some(v));
        assert_eq!(ObjectiveValues::from_result(&r, cosim_bus::MAX_LANES), None);
    }
}

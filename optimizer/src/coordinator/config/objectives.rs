//! [`ObjectiveList`]: what a study minimises, a list of names from the objective table
//! (`cosim_controller::objectives::Objective`), in the order the swarm sees them.
//!
//! In config files `study.objectives = ["itae", "effort"]`; on the command line
//! `--objectives itae,effort`. The spellings of earlier releases still read:
//! `objectives = "itae"` and `objectives = "itae-effort"` (ITAE and effort).

use cosim_controller::objectives::Objective;
use cosim_swarm::problem::MAX_OBJECTIVES;
use serde::de::{Error as _, SeqAccess, Visitor};
use serde::ser::SerializeSeq;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The spellings of earlier releases (`study.objectives = "itae-effort"`), and what they
/// name.
const OLD_SPELLINGS: [(&str, &[Objective]); 2] = [
    ("itae", &[Objective::Itae]),
    ("itae-effort", &[Objective::Itae, Objective::Effort]),
];

/// The objectives a study minimises, in the order the swarm sees them: one to
/// [`MAX_OBJECTIVES`] distinct names of the objective table (every evaluation still
/// measures and records all of them). Point A of a report is the front's least in the
/// first, point C its least in the last.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjectiveList(Vec<Objective>);

impl ObjectiveList {
    /// The list `objectives`, checked: not empty, no objective twice, at most
    /// [`MAX_OBJECTIVES`] (what the swarm minimises together).
    pub fn new(objectives: Vec<Objective>) -> Result<Self, String> {
        if objectives.is_empty() {
            return Err(format!(
                "names no objective: give one or {MAX_OBJECTIVES} of {}",
                Objective::NAMES.join(", ")
            ));
        }
        for (i, o) in objectives.iter().enumerate() {
            if objectives[..i].contains(o) {
                return Err(format!("names `{o}` twice: give each objective once"));
            }
        }
        if objectives.len() > MAX_OBJECTIVES {
            return Err(format!(
                "names {} objectives; the swarm minimises at most {MAX_OBJECTIVES} together",
                objectives.len()
            ));
        }
        Ok(Self(objectives))
    }

    /// ITAE alone (the default).
    pub fn itae() -> Self {
        Self(vec![Objective::Itae])
    }

    /// `text` as the command line gives it: names separated by commas (`itae,torque_norm`),
    /// or an earlier release's spelling (`itae-effort`).
    pub fn parse(text: &str) -> Result<Self, String> {
        if let Some((_, list)) = OLD_SPELLINGS.iter().find(|(old, _)| *old == text) {
            return Ok(Self(list.to_vec()));
        }
        let names = text
            .split(',')
            .map(str::trim)
            .map(|name| Objective::parse(name).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(names)
    }

    /// The objectives, in the order the swarm sees them.
    pub fn as_slice(&self) -> &[Objective] {
        &self.0
    }

    /// The names, joined by `separator` (`itae, effort`).
    pub fn joined(&self, separator: &str) -> String {
        self.0
            .iter()
            .map(|o| o.name())
            .collect::<Vec<_>>()
            .join(separator)
    }
}

impl Default for ObjectiveList {
    fn default() -> Self {
        Self::itae()
    }
}

impl std::ops::Deref for ObjectiveList {
    type Target = [Objective];
    fn deref(&self) -> &[Objective] {
        &self.0
    }
}

/// A list of names.
impl Serialize for ObjectiveList {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut seq = serializer.serialize_seq(Some(self.0.len()))?;
        for o in &self.0 {
            seq.serialize_element(o.name())?;
        }
        seq.end()
    }
}

/// A list of names, or one string: an earlier release's spelling or names separated by
/// commas.
impl<'de> Deserialize<'de> for ObjectiveList {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ListVisitor;

        impl<'de> Visitor<'de> for ListVisitor {
            type Value = ObjectiveList;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(
                    f,
                    "a list of objective names (of {})",
                    Objective::NAMES.join(", ")
                )
            }

            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                ObjectiveList::parse(v).map_err(E::custom)
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut list = Vec::new();
                while let Some(name) = seq.next_element::<String>()? {
                    list.push(Objective::parse(&name).map_err(A::Error::custom)?);
                }
                ObjectiveList::new(list).map_err(A::Error::custom)
            }
        }

        deserializer.deserialize_any(ListVisitor)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize, Serialize)]
    struct In {
        objectives: ObjectiveList,
    }

    fn toml(text: &str) -> Result<ObjectiveList, String> {
        toml::from_str::<In>(text)
            .map(|i| i.objectives)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn lists_old_spellings_and_command_lines_read() {
        use Objective::*;
        let list = toml("objectives = [\"itae\", \"torque_norm\"]").unwrap();
        assert_eq!(list.as_slice(), [Itae, TorqueNorm]);
        assert_eq!(
            toml("objectives = \"itae-effort\"").unwrap().as_slice(),
            [Itae, Effort]
        );
        assert_eq!(toml("objectives = \"itae\"").unwrap().as_slice(), [Itae]);
        assert_eq!(
            ObjectiveList::parse("effort,itae").unwrap().as_slice(),
            [Effort, Itae]
        );
        let json = serde_json::to_string(&In { objectives: list }).unwrap();
        assert_eq!(json, r#"{"objectives":["itae","torque_norm"]}"#);
        let back: In = serde_json::from_str(r#"{"objectives":"itae-effort"}"#).unwrap();
        assert_eq!(back.objectives.joined(","), "itae,effort");
    }

    #[test]
    fn unknown_empty_repeated_and_too_many_are_refused() {
        let e = toml("objectives = [\"itea\"]").unwrap_err();
        assert!(
            e.contains("unknown objective `itea`; the objectives are itae, effort, error_norm, torque_norm"),
            "{e}"
        );
        assert!(ObjectiveList::parse("itae,bogus")
            .unwrap_err()
            .contains("`bogus`"));
        assert!(toml("objectives = []")
            .unwrap_err()
            .contains("names no objective"));
        let e = ObjectiveList::parse("itae,itae").unwrap_err();
        assert!(e.contains("names `itae` twice"), "{e}");
        let e = ObjectiveList::parse("itae,effort,torque_norm").unwrap_err();
        assert!(e.contains("at most 2"), "{e}");
    }
}

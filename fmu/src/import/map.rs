//! Which of an FMU's variables are the arm's torques, angles, rates and initial state: the
//! study's mapping table ([`FmuMap`], `[study.fmu.map]`), checked against the model
//! description ([`map`]) before anything is loaded.
//!
//! Each entry names one variable per joint, either as a pattern with `{i}` for the joint's
//! number (1 to the arm's DOF, as FMI tools number array elements) or as a list:
//!
//! ```toml
//! [study.fmu.map]
//! tau = "arm.joint{i}.tau"                      # inputs, N·m
//! q = ["arm.q1", "arm.q2", "arm.q3"]            # outputs, rad
//! ```
//!
//! The defaults are the names of cosim's own FMU (`cosim export fmu`): `tau[{i}]`,
//! `q[{i}]`, `qd[{i}]`, `q0[{i}]`, `qd0[{i}]`, and `gravity[{i}]` (x, y, z) if the FMU has
//! them.

use super::description::Description;
use super::{fail, ImportError};
use serde::{Deserialize, Serialize};

/// One variable per joint: a pattern with `{i}` (the joint's number, from 1) or the names
/// in joint order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Names {
    /// A name with `{i}` in it, such as `tau[{i}]`.
    Pattern(String),
    /// One name per joint, in joint order.
    List(Vec<String>),
}

impl Names {
    fn pattern(p: &str) -> Self {
        Names::Pattern(p.to_string())
    }

    /// The `count` names this entry gives, or why it gives none (`key` names the entry).
    pub fn resolve(&self, key: &str, count: usize) -> Result<Vec<String>, ImportError> {
        match self {
            Names::Pattern(p) if p.contains("{i}") => {
                Ok((1..=count).map(|i| p.replace("{i}", &i.to_string())).collect())
            }
            Names::Pattern(p) => fail(format!(
                "study.fmu.map.{key} = {p:?}: a pattern needs {{i}} where the joint's number goes (as in \"{p}[{{i}}]\"), or give a list of {count} names"
            )),
            Names::List(names) if names.len() == count => Ok(names.clone()),
            Names::List(names) => fail(format!(
                "study.fmu.map.{key} lists {} names: it needs {count}, one per {}",
                names.len(),
                if key == "gravity" { "axis (x, y, z)" } else { "joint" }
            )),
        }
    }
}

/// The mapping table (`[study.fmu.map]`); see the module docs. Every entry defaults to
/// cosim's own FMU's names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FmuMap {
    /// Joint torques (N·m): Float64 inputs, continuous.
    pub tau: Names,
    /// Joint angles (rad): Float64 outputs.
    pub q: Names,
    /// Joint rates (rad/s): Float64 outputs.
    pub qd: Names,
    /// Initial joint angles, set before each episode's initialisation: Float64 parameters.
    pub q0: Names,
    /// Initial joint rates: Float64 parameters.
    pub qd0: Names,
    /// Gravity in the arm's base frame, x, y, z (m/s²): Float64 parameters. Unset: the
    /// FMU's `gravity[1..3]` if it has them, else the FMU models none and a study with
    /// gravity is refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Names>,
}

impl Default for FmuMap {
    fn default() -> Self {
        Self {
            tau: Names::pattern("tau[{i}]"),
            q: Names::pattern("q[{i}]"),
            qd: Names::pattern("qd[{i}]"),
            q0: Names::pattern("q0[{i}]"),
            qd0: Names::pattern("qd0[{i}]"),
            gravity: None,
        }
    }
}

/// The value references the plant uses, by joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    /// Torques: inputs.
    pub tau: Vec<u32>,
    /// Angles: outputs.
    pub q: Vec<u32>,
    /// Rates: outputs.
    pub qd: Vec<u32>,
    /// Initial angles: parameters.
    pub q0: Vec<u32>,
    /// Initial rates: parameters.
    pub qd0: Vec<u32>,
    /// Gravity x, y, z: parameters, if the FMU has them.
    pub gravity: Option<[u32; 3]>,
}

/// Checks the description for a plant of `dof` joints mapped by `table`, and maps it: FMI
/// 2.0 or 3.0, co-simulation, every mapped variable present, a Float64 of the right causality
/// (torques continuous inputs), no variable mapped twice, and, for a pattern of torques, no
/// input past the arm's last joint. Errors name the variable and what it must be.
pub fn map(d: &Description, dof: usize, table: &FmuMap) -> Result<Mapping, ImportError> {
    if d.fmi_version != "3.0" && d.fmi_version != "2.0" {
        return fail(format!(
            "the FMU `{}` is FMI {}: only FMI 2.0 and 3.0 co-simulation FMUs can be plants",
            d.model_name, d.fmi_version
        ));
    }
    if d.cs_model_identifier.is_none() {
        return fail(format!(
            "the FMU `{}` offers no co-simulation (no CoSimulation element): only co-simulation FMUs can be plants so far",
            d.model_name
        ));
    }
    let mut seen: Vec<(String, &str)> = Vec::new();
    let mut one = |name: &str, key: &'static str, what: &str| -> Result<u32, ImportError> {
        if let Some((_, other)) = seen.iter().find(|(n, _)| n == name) {
            return fail(format!(
                "study.fmu.map: `{name}` is mapped twice, as {other} and as {key}: each quantity needs variables of its own"
            ));
        }
        seen.push((name.to_string(), key));
        let v = d.variables.get(name).ok_or_else(|| {
            ImportError(format!(
                "the FMU `{}` has no variable `{name}` ({what}, study.fmu.map.{key}); the arm has {dof} joints",
                d.model_name
            ))
        })?;
        let causality: &[&str] = match key {
            "tau" => &["input"],
            "q" | "qd" => &["output"],
            _ => &["parameter"],
        };
        if v.kind != "Float64" {
            return fail(format!(
                "`{name}` of the FMU `{}` is a {}: it must be a Float64 (FMI 2.0: a Real) ({what})",
                d.model_name, v.kind
            ));
        }
        if !causality.contains(&v.causality.as_str()) {
            return fail(format!(
                "`{name}` of the FMU `{}` has causality `{}`: it must be {} ({what})",
                d.model_name,
                v.causality,
                causality.join(" or ")
            ));
        }
        if key == "tau" && v.variability != "continuous" {
            return fail(format!(
                "`{name}` of the FMU `{}` has variability `{}`: a torque input must be continuous",
                d.model_name, v.variability
            ));
        }
        Ok(v.vr)
    };
    let mut joints =
        |names: &Names, key: &'static str, what: &str| -> Result<Vec<u32>, ImportError> {
            names
                .resolve(key, dof)?
                .iter()
                .map(|n| one(n, key, what))
                .collect()
        };
    if let Names::Pattern(p) = &table.tau {
        let extra = p.replace("{i}", &(dof + 1).to_string());
        if p.contains("{i}")
            && d.variables
                .get(&extra)
                .is_some_and(|v| v.causality == "input")
        {
            return fail(format!(
                "the FMU `{}` has an input `{extra}`: it has more joints than the arm's {dof}",
                d.model_name
            ));
        }
    }
    let tau = joints(&table.tau, "tau", "a joint torque")?;
    let q = joints(&table.q, "q", "a joint angle")?;
    let qd = joints(&table.qd, "qd", "a joint rate")?;
    let q0 = joints(&table.q0, "q0", "an initial joint angle")?;
    let qd0 = joints(&table.qd0, "qd0", "an initial joint rate")?;
    let gravity_names = match &table.gravity {
        Some(names) => Some(names.resolve("gravity", 3)?),
        None => d
            .variables
            .contains_key("gravity[1]")
            .then(|| (1..=3).map(|k| format!("gravity[{k}]")).collect()),
    };
    let gravity = match gravity_names {
        Some(names) => {
            let mut g = [0; 3];
            for (k, n) in names.iter().enumerate() {
                g[k] = one(n, "gravity", "gravity")?;
            }
            Some(g)
        }
        None => None,
    };
    Ok(Mapping {
        tau,
        q,
        qd,
        q0,
        qd0,
        gravity,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn entries_are_patterns_or_lists_of_one_name_per_joint() {
        let t: FmuMap =
            toml::from_str("tau = \"j{i}.tau\"\nq = [\"a\", \"b\"]\ngravity = \"g{i}\"").unwrap();
        assert_eq!(t.tau.resolve("tau", 2).unwrap(), ["j1.tau", "j2.tau"]);
        assert_eq!(t.q.resolve("q", 2).unwrap(), ["a", "b"]);
        assert_eq!(t.qd, FmuMap::default().qd);
        assert_eq!(
            t.gravity.unwrap().resolve("gravity", 3).unwrap(),
            ["g1", "g2", "g3"]
        );
        let e = t.q.resolve("q", 3).unwrap_err().0;
        assert!(
            e.contains("study.fmu.map.q lists 2 names: it needs 3"),
            "{e}"
        );
        let e = Names::pattern("torque").resolve("tau", 3).unwrap_err().0;
        assert!(e.contains("a pattern needs {i}"), "{e}");
        let e = toml::from_str::<FmuMap>("torque = \"t{i}\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `torque`"), "{e}");
    }
}

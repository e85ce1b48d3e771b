//! The presets (`--preset NAME`): config files committed under `optimizer/presets/`,
//! embedded in the binary, and the layering of a run's config.
//!
//! A run's config is built in layers, each overriding the one before, key by key:
//! 1. the built-in defaults ([`RunConfig::default`]);
//! 2. the preset (default [`DEFAULT_PRESET`]);
//! 3. the `--config FILE`, *layered on* the preset: a key the file does not set keeps the
//!    preset's value (a file printed by `cosim config` sets every key, so it replaces it);
//! 4. the command-line flags.
//!
//! Tables merge; any other value (a number, a string, a list) replaces the one below.

use super::config::{RunConfig, RunConfigError};

/// The preset `cosim run` runs when none is given.
pub const DEFAULT_PRESET: &str = "quick";

/// Every preset: name, one-line description, TOML text.
pub(crate) const PRESETS: [(&str, &str, &str); 3] = [
    (
        "quick",
        "the paper's study, small: 6-DOF arm, fuzzy PID, ITAE + effort, DP-DZIA-PSO, population 40, 30 iterations",
        include_str!("../../presets/quick.toml"),
    ),
    (
        "paper",
        "the paper's study at Table 5's scale: population 200, 100 iterations, 10 s episodes",
        include_str!("../../presets/paper.toml"),
    ),
    (
        "single-joint",
        "the small single-joint study: PID, ITAE, PSO, 24 particles x 12 iterations",
        include_str!("../../presets/single-joint.toml"),
    ),
];

/// The TOML text of preset `name`, or an error listing the presets.
pub(crate) fn preset_text(name: &str) -> Result<&'static str, RunConfigError> {
    PRESETS
        .iter()
        .find(|p| p.0 == name)
        .map(|p| p.2)
        .ok_or_else(|| RunConfigError {
            field: "--preset".into(),
            reason: format!(
                "there is no preset `{name}`; the presets are: {}",
                PRESETS
                    .iter()
                    .map(|p| format!("{} ({})", p.0, p.1))
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
        })
}

/// `over` (TOML text, named `what` in errors) merged into `base`; unknown keys and
/// ill-typed values are named against this layer.
fn layer(base: &mut toml::Table, text: &str, what: &str) -> Result<(), RunConfigError> {
    let over: toml::Table = toml::from_str(text).map_err(|e| RunConfigError {
        field: what.into(),
        reason: e.to_string(),
    })?;
    let mut merged = base.clone();
    merge(&mut merged, over);
    toml::Value::Table(merged.clone())
        .try_into::<RunConfig>()
        .map_err(|e| RunConfigError {
            field: what.into(),
            reason: e.to_string(),
        })?;
    *base = merged;
    Ok(())
}

/// Merges `over` into `base`: tables key by key, anything else replaced.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

/// The config of `preset` (default [`DEFAULT_PRESET`]) with the TOML `file` (name,
/// text) layered on it; not yet validated (flags come next).
pub fn layered_config(
    preset: Option<&str>,
    file: Option<(&str, &str)>,
) -> Result<RunConfig, RunConfigError> {
    let name = preset.unwrap_or(DEFAULT_PRESET);
    // Layer 1 as a table too: a table a layer names is merged key by key into the
    // defaults, so a key it leaves out keeps the value below it, never the serde default of
    // the table's own type (`[swarm]` alone would otherwise bring the swarm library's
    // algorithm, population and iterations back).
    let mut table = match toml::Value::try_from(RunConfig::default()) {
        Ok(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    };
    layer(&mut table, preset_text(name)?, &format!("(preset {name})"))?;
    if let Some((path, text)) = file {
        layer(&mut table, text, &format!("({path})"))?;
    }
    toml::Value::Table(table)
        .try_into::<RunConfig>()
        .map_err(|e| RunConfigError {
            field: "(config)".into(),
            reason: e.to_string(),
        })
}

impl RunConfig {
    /// The config of the preset `name` (`quick`, `paper` or `single-joint`),
    /// validated: what `cosim run --preset NAME` runs before any flag.
    pub fn preset(name: &str) -> Result<RunConfig, RunConfigError> {
        let config = layered_config(Some(name), None)?;
        config.validate()?;
        Ok(config)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::coordinator::ControllerChoice;
    use cosim_controller::objectives::Objective;
    use cosim_model::model::BuiltinArm;
    use cosim_swarm::Algorithm;

    #[test]
    fn every_preset_is_a_valid_config() {
        for (name, _, _) in PRESETS {
            let c = layered_config(Some(name), None).unwrap();
            c.validate()
                .unwrap_or_else(|e| panic!("preset {name}: {e}"));
        }
    }

    #[test]
    fn presets_say_what_the_issue_asks() {
        let quick = layered_config(None, None).unwrap();
        assert_eq!(quick.study.arm, BuiltinArm::Paper6Dof);
        assert_eq!(quick.study.controller, ControllerChoice::FuzzyPid);
        assert_eq!(
            quick.study.objectives(),
            [Objective::Itae, Objective::Effort]
        );
        assert_eq!(quick.swarm.algorithm, Algorithm::DpDziaPso);
        let paper = layered_config(Some("paper"), None).unwrap();
        assert_eq!(paper.swarm.population, 200);
        assert_eq!(paper.swarm.iterations, Some(100));
        assert_eq!(paper.study.steps(), 10_000);
        assert_eq!(paper.study.dt, 0.001);
        // What the paper tunes (§2.4.2, Tables 6-9), with Table 6's unsorted vertices.
        let g = paper.study.fuzzy.groups;
        assert!(g.scales && g.weights && g.placement && g.consequents && !g.base_gains);
        assert_eq!(paper.study.fuzzy.vertices, cosim_controller::Vertices::Free);
        let single = layered_config(Some("single-joint"), None).unwrap();
        let today = RunConfig::default();
        assert_eq!((single.study, single.swarm), (today.study, today.swarm));
    }

    #[test]
    fn a_config_file_layers_on_the_preset_and_unknown_names_list_the_presets() {
        let c =
            layered_config(Some("paper"), Some(("f.toml", "[swarm]\niterations = 3\n"))).unwrap();
        assert_eq!(c.swarm.iterations, Some(3));
        assert_eq!(c.swarm.population, 200);
        assert_eq!(c.study.duration, 10.0);
        let err = layered_config(Some("fast"), None).unwrap_err();
        assert!(
            err.reason.contains("quick") && err.reason.contains("single-joint"),
            "{err}"
        );
        let err = layered_config(None, Some(("f.toml", "[study]\nbogus = 1\n"))).unwrap_err();
        assert!(
            err.field.contains("f.toml") && err.reason.contains("bogus"),
            "{err}"
        );
    }

    /// Every leaf key of `table`, as (dotted path, value).
    fn leaves(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
        for (k, v) in table {
            let path = format!("{prefix}{k}");
            match v {
                toml::Value::Table(t) => leaves(t, &format!("{path}."), out),
                v => out.push((path, v.clone())),
            }
        }
    }

    /// A file holding `path = value` alone, in its table.
    fn file_with(path: &str, value: &toml::Value) -> String {
        let mut parts: Vec<&str> = path.split('.').collect();
        let key = parts.pop().unwrap();
        let mut leaf = toml::Table::new();
        leaf.insert(key.into(), value.clone());
        let mut t = leaf;
        while let Some(p) = parts.pop() {
            let mut outer = toml::Table::new();
            outer.insert(p.into(), toml::Value::Table(t));
            t = outer;
        }
        toml::to_string(&t).unwrap()
    }

    #[test]
    fn a_key_left_out_of_a_table_keeps_the_presets_value_in_every_table() {
        for (name, _, _) in PRESETS {
            let preset = layered_config(Some(name), None).unwrap();
            let printed = toml::Table::try_from(&preset).unwrap();
            let mut keys = Vec::new();
            leaves(&printed, "", &mut keys);
            assert!(keys.len() > 50, "{name}: {} keys", keys.len());
            for (path, value) in keys {
                // The file sets one key of one table to the value the preset has: the
                // result must be the preset, whatever table the key is in.
                let text = file_with(&path, &value);
                let c = layered_config(Some(name), Some(("f.toml", &text)))
                    .unwrap_or_else(|e| panic!("{name}, {path}: {e}"));
                assert_eq!(c, preset, "preset {name}, a file setting only {path}");
            }
        }
        // The case that was reported: `[swarm]` with `iterations = 0` alone.
        for (name, _, _) in PRESETS {
            let preset = layered_config(Some(name), None).unwrap();
            let c =
                layered_config(Some(name), Some(("f.toml", "[swarm]\niterations = 0\n"))).unwrap();
            assert_eq!(c.swarm.iterations, Some(0));
            assert_eq!(c.swarm.algorithm, preset.swarm.algorithm, "{name}");
            assert_eq!(c.swarm.population, preset.swarm.population, "{name}");
        }
    }
}

//! Every named choice round-trips through every spelling: `name()`, `Display`, `FromStr`,
//! serde (JSON and TOML), clap's `ValueEnum` and the command lines that take it. The
//! values come from each enum's own list (`ALL`), never by hand, so a new variant (a
//! two-word engine, say) is checked the moment it is declared.

#![allow(clippy::unwrap_used)]

use clap::{Parser, ValueEnum};
use cosim_cli::{Cli, Command};
use cosim_model::model::BuiltinArm;
use cosim_optimizer::coordinator::{ControllerChoice, ReferenceKind, RunConfig, Transport};
use cosim_plant::{EngineOptions, PlantEngine, PlantSpec};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fmt::{Debug, Display};
use std::str::FromStr;

#[derive(serde::Deserialize)]
struct InToml<T> {
    v: T,
}

fn every_spelling_agrees<T>(values: &[T], names: &[&str])
where
    T: Copy + PartialEq + Debug + Display + FromStr + Serialize + DeserializeOwned + ValueEnum,
    <T as FromStr>::Err: Debug,
{
    assert_eq!(values.len(), names.len());
    assert_eq!(T::value_variants().len(), values.len(), "clap's list");
    for (&v, &name) in values.iter().zip(names) {
        assert!(
            name.chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'),
            "`{name}` is not kebab-case"
        );
        assert_eq!(v.to_string(), name);
        assert_eq!(name.parse::<T>().unwrap(), v);
        let json = serde_json::to_string(&v).unwrap();
        assert_eq!(json, format!("\"{name}\""));
        assert_eq!(serde_json::from_str::<T>(&json).unwrap(), v);
        let toml: InToml<T> = toml::from_str(&format!("v = \"{name}\"")).unwrap();
        assert_eq!(toml.v, v);
        assert_eq!(v.to_possible_value().unwrap().get_name(), name);
        assert_eq!(<T as ValueEnum>::from_str(name, false).unwrap(), v);
    }
    let bogus = "no-such-name";
    assert!(bogus.parse::<T>().is_err());
    assert!(serde_json::from_str::<T>(&format!("\"{bogus}\"")).is_err());
}

fn parse(line: &[&str]) -> Command {
    Cli::try_parse_from(std::iter::once("cosim").chain(line.iter().copied()))
        .unwrap_or_else(|e| panic!("{line:?}: {e}"))
        .command
}

#[test]
fn every_engine_round_trips_through_every_spelling_and_the_plant_command_line() {
    every_spelling_agrees(&PlantEngine::ALL, &PlantEngine::NAMES);
    for engine in PlantEngine::ALL {
        let name = engine.name();
        // The plant process's flag, as a person types it.
        let Command::Plant(args) = parse(&["plant", "--plant-engine", name]) else {
            panic!("not a plant command");
        };
        assert_eq!(args.plant_engine, engine);
        // The command line the coordinator starts a plant process with.
        for joint_limits in [true, false] {
            let spec = PlantSpec {
                engine,
                options: EngineOptions {
                    substeps: 3,
                    joint_limits,
                },
            };
            let mut line = vec!["plant".to_string()];
            line.extend(spec.args());
            let line: Vec<&str> = line.iter().map(String::as_str).collect();
            let Command::Plant(args) = parse(&line) else {
                panic!("not a plant command");
            };
            assert_eq!(args.spec(), spec, "{line:?}");
        }
        // A study's flag and config key.
        let Command::Run(_) = parse(&["run", "--plant-engine", name]) else {
            panic!("not a run command");
        };
        let config = RunConfig::from_toml(&format!("[study]\nplant_engine = \"{name}\"\n"));
        assert_eq!(config.unwrap().study.plant_engine, engine);
        assert_eq!(
            RunConfig::default().study.plant_spec().engine,
            PlantEngine::default()
        );
    }
}

#[test]
fn every_arm_and_config_choice_round_trips_through_every_spelling() {
    every_spelling_agrees(&BuiltinArm::ALL, &BuiltinArm::NAMES);
    every_spelling_agrees(&Transport::ALL, &Transport::NAMES);
    every_spelling_agrees(&ControllerChoice::ALL, &ControllerChoice::NAMES);
    every_spelling_agrees(&ReferenceKind::ALL, &ReferenceKind::NAMES);
    for arm in BuiltinArm::ALL {
        let Command::Plant(args) = parse(&["plant", "--arm", arm.name()]) else {
            panic!("not a plant command");
        };
        assert_eq!(args.arm, arm);
        assert_eq!(arm.model().name, arm.name());
    }
    for t in Transport::ALL {
        parse(&["run", "--transport", t.name()]);
    }
    for c in ControllerChoice::ALL {
        parse(&["run", "--controller", c.name()]);
    }
    for r in ReferenceKind::ALL {
        parse(&["run", "--reference", r.name()]);
    }
}

#[test]
fn an_unknown_name_is_refused_with_the_list_of_names() {
    let err = "mujoco".parse::<PlantEngine>().unwrap_err().to_string();
    assert_eq!(
        err,
        "unknown plant engine `mujoco`, expected `rapier` or `rigid`"
    );
    let err = RunConfig::from_toml("[study]\nplant_engine = \"mujoco\"\n").unwrap_err();
    assert!(
        err.to_string()
            .contains("unknown plant engine `mujoco`, expected `rapier` or `rigid`"),
        "{err}"
    );
    let err = RunConfig::from_toml("[study]\nreference = { kind = \"circle\" }\n").unwrap_err();
    assert!(
        err.to_string()
            .contains("expected one of `quintic`, `cartesian`, `ramp`"),
        "{err}"
    );
}

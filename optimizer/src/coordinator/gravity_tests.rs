//! Tests of `study.gravity`: its defaults (none for the presets and built-in arms, Earth's for a
//! model file), its checks, and that every episode's spec carries it.

use crate::coordinator::preset::PRESETS;
use crate::coordinator::{build_reference, episode_spec, RunConfig};
use cosim_model::dynamics::EARTH_GRAVITY;
use cosim_model::model::ArmModel;

#[test]
fn the_presets_and_built_in_arms_have_no_gravity_and_do_not_print_the_key() {
    for (name, _, _) in PRESETS {
        let c = RunConfig::preset(name).unwrap();
        assert_eq!(c.study.gravity, None, "{name}");
        assert_eq!(c.study.gravity(), [0.0; 3], "{name}");
        assert_eq!(c.study.gravity_note(), None, "{name}");
        // Absent, so that the config (and result.json) of a study without gravity reads
        // as before.
        assert!(!c.to_toml().contains("gravity"), "{name}");
    }
    assert_eq!(RunConfig::default().study.gravity(), [0.0; 3]);
}

#[test]
fn a_model_file_study_defaults_to_earths_gravity_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("arm.toml");
    cosim_model::model_file::save_toml(&ArmModel::single_joint(), &path).unwrap();
    let text = format!("[study]\nmodel = {:?}\n", path.display().to_string());
    let c = RunConfig::from_toml(&text).unwrap();
    assert_eq!(c.study.gravity(), EARTH_GRAVITY);
    assert_eq!(
        c.study.gravity_note().unwrap(),
        "gravity -9.81 m/s² along the base's z (the default for a model file; set study.gravity to change it)"
    );
    // Given, it wins, none included, and nothing is said.
    let c = RunConfig::from_toml(&format!("{text}gravity = [0, 0, 0]\n")).unwrap();
    assert_eq!(c.study.gravity(), [0.0; 3]);
    assert_eq!(c.study.gravity_note(), None);
}

#[test]
fn a_given_gravity_round_trips_and_bad_ones_name_the_key() {
    // Integers read as numbers.
    let c = RunConfig::from_toml("[study]\ngravity = [0, -9.81, 1]\n").unwrap();
    assert_eq!(c.study.gravity, Some([0.0, -9.81, 1.0]));
    assert_eq!(c.study.gravity(), [0.0, -9.81, 1.0]);
    assert_eq!(RunConfig::from_toml(&c.to_toml()).unwrap(), c);
    let json = serde_json::to_string(&c).unwrap();
    assert_eq!(serde_json::from_str::<RunConfig>(&json).unwrap(), c);

    for bad in ["[nan, 0, 0]", "[0, inf, 0]", "[0, 0, -inf]"] {
        let err = RunConfig::from_toml(&format!("[study]\ngravity = {bad}\n")).unwrap_err();
        assert_eq!(err.field, "study.gravity", "{bad}: {err}");
        assert!(err.reason.contains("three finite numbers"), "{bad}: {err}");
    }
    for bad in ["[1, 2]", "[1, 2, 3, 4]", "-9.81", "\"down\""] {
        let err = RunConfig::from_toml(&format!("[study]\ngravity = {bad}\n")).unwrap_err();
        assert!(err.to_string().contains("gravity"), "{bad}: {err}");
    }
}

#[test]
fn every_episode_spec_carries_the_studys_gravity() {
    let mut c = RunConfig::preset("single-joint").unwrap();
    let arm = c.study.arm_model().unwrap();
    let reference = build_reference(&c.study, &arm, 1).unwrap();
    assert_eq!(episode_spec(&c, &arm, &reference, 1, 3).gravity, [0.0; 3]);
    c.study.gravity = Some([0.0, -9.81, 0.0]);
    let spec = episode_spec(&c, &arm, &reference, 2, 3);
    assert_eq!(spec.gravity, [0.0, -9.81, 0.0]);
    assert!(cosim_bus::check_spec(&spec).is_ok());
}

#[test]
fn the_gravity_travels_to_remote_hosts_in_the_study() {
    use crate::coordinator::remote::wire::{
        decode_request, encode, program_version, Request, StudySetup, HOST_PROTOCOL,
    };
    let mut c = RunConfig::preset("single-joint").unwrap();
    let arm = c.study.arm_model().unwrap();
    let plain = StudySetup {
        study: c.study.clone(),
        arm: arm.clone(),
    };
    c.study.gravity = Some([0.0, -9.81, 0.0]);
    let setup = StudySetup {
        study: c.study.clone(),
        arm: arm.clone(),
    };
    // Another gravity is another study to a host.
    assert_ne!(setup.digest(), plain.digest());
    let request = Request::Study {
        protocol: HOST_PROTOCOL,
        version: program_version(),
        digest: setup.digest(),
        setup: Box::new(setup),
    };
    let Request::Study { setup, .. } = decode_request(&encode(&request)).unwrap() else {
        panic!("not a study request");
    };
    // The agent builds its episodes from the study it was sent.
    let host = RunConfig {
        study: setup.study,
        ..RunConfig::default()
    };
    let reference = build_reference(&host.study, &setup.arm, 1).unwrap();
    let spec = episode_spec(&host, &setup.arm, &reference, 1, 2);
    assert_eq!(spec.gravity, [0.0, -9.81, 0.0]);
}

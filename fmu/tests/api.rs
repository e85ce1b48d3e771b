//! The FMU's binary through its C API, loaded as an importer loads it (libloading, the
//! functions looked up by name): the trajectory equals cosim's rigid plant's bit for bit,
//! FMU states and reset restore exactly, and bad calls are refused with a logged reason.
//!
//! The binary is the crate's cdylib, which cargo builds beside this test
//! (`target/<profile>/deps/libcosim_fmu.so`); the FMU's other files (`resources/arm.json`)
//! are written here, as `cosim export fmu` writes them (its own test is
//! `cli/tests/export_fmu.rs`).
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

#[path = "loader/mod.rs"]
mod loader;

use cosim_fmu::fmi3::Fmi3Status;
use cosim_fmu::layout::{instantiation_token, Resource, ARM_RESOURCE, VR_Q, VR_Q0, VR_QD, VR_TAU};
use cosim_model::model::ArmModel;
use cosim_plant::{Plant, RigidArm, RigidOptions};
use loader::{Fmu, Instance, FMI3_FUNCTIONS};
use std::path::PathBuf;

/// The cdylib cargo built with this test.
fn binary() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let path = exe.parent().unwrap().join("libcosim_fmu.so");
    assert!(
        path.is_file(),
        "{} is missing: cargo builds it with the crate's tests (`cargo test -p cosim-fmu`)",
        path.display()
    );
    path
}

/// An FMU's resources directory for `arm` with `gravity`, and its instantiation token.
fn resources(arm: ArmModel, gravity: [f64; 3]) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let json = Resource { arm, gravity }.to_json();
    std::fs::write(dir.path().join(ARM_RESOURCE), &json).unwrap();
    (dir, instantiation_token(&json))
}

fn vrs(base: u32, dof: usize) -> Vec<u32> {
    (0..dof as u32).map(|i| base + i).collect()
}

/// The torques of step `n`: different per joint, changing every step, within a fifth of
/// each limit (and past it on joint 1 now and then, to be clamped alike).
fn torques(model: &ArmModel, n: usize) -> Vec<f64> {
    model
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let scale = if j == 0 { 1.2 } else { 0.2 };
            scale * joint.torque_limit * (0.013 * (n as f64) * (j as f64 + 1.0)).sin()
        })
        .collect()
}

/// Steps `instance` (initialised) and a rigid plant of `model` alike for `steps` steps of
/// `dt` from `q0`, checking q and qd bit for bit after each.
fn same_trajectory(
    instance: &Instance,
    model: &ArmModel,
    gravity: [f64; 3],
    q0: &[f64],
    steps: usize,
) {
    let dof = model.dof();
    let options = RigidOptions {
        gravity,
        ..RigidOptions::default()
    };
    let mut plant = RigidArm::new(model.clone(), options).unwrap();
    plant.reset_lane(0, q0, &vec![0.0; dof]);
    let (mut q, mut qd) = (vec![0.0; dof], vec![0.0; dof]);
    let dt = 1e-3;
    let out: Vec<u32> = vrs(VR_Q, dof).into_iter().chain(vrs(VR_QD, dof)).collect();
    for n in 0..steps {
        let tau = torques(model, n);
        assert_eq!(instance.set(&vrs(VR_TAU, dof), &tau), Fmi3Status::Ok);
        assert_eq!(
            instance.step(n as f64 * dt, dt),
            Fmi3Status::Ok,
            "{:?}",
            instance.messages()
        );
        plant.step(&tau, dt);
        plant.read_state(&mut q, &mut qd);
        let got = instance.get(&out).unwrap();
        let want: Vec<f64> = q.iter().chain(&qd).copied().collect();
        assert_eq!(
            got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            want.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "step {n}: FMU {got:?}, rigid plant {want:?}"
        );
    }
    assert!(q.iter().any(|v| v.abs() > 1e-3), "the arm moved: {q:?}");
}

#[test]
fn the_fmu_follows_the_rigid_plant_bit_for_bit() {
    let fmu = Fmu::load(&binary());
    assert_eq!(fmu.version(), "3.0");
    for (model, gravity) in [
        (ArmModel::paper_6dof(), [0.0, 0.0, -9.81]),
        (ArmModel::paper_6dof(), [0.0; 3]),
        (ArmModel::single_joint(), [0.0, -9.81, 0.0]),
    ] {
        let (dir, token) = resources(model.clone(), gravity);
        let instance = Instance::new(&fmu, &token, dir.path()).unwrap();
        let dof = model.dof();
        let q0: Vec<f64> = (0..dof).map(|j| 0.1 * (j as f64 + 1.0)).collect();
        assert_eq!(instance.set(&vrs(VR_Q0, dof), &q0), Fmi3Status::Ok);
        assert_eq!(instance.initialise(0.0), Fmi3Status::Ok);
        assert_eq!(instance.get(&vrs(VR_Q, dof)).unwrap(), q0);
        same_trajectory(&instance, &model, gravity, &q0, 2000);
    }
}

#[test]
fn fmu_states_and_reset_restore_exactly() {
    let fmu = Fmu::load(&binary());
    let model = ArmModel::paper_6dof();
    let (dir, token) = resources(model.clone(), [0.0, 0.0, -9.81]);
    let instance = Instance::new(&fmu, &token, dir.path()).unwrap();
    assert_eq!(instance.initialise(0.0), Fmi3Status::Ok);
    let (dt, dof) = (1e-3, 6);
    let out: Vec<u32> = vrs(VR_Q, dof).into_iter().chain(vrs(VR_QD, dof)).collect();
    let run = |from: usize, to: usize| -> Vec<f64> {
        for n in from..to {
            assert_eq!(
                instance.set(&vrs(VR_TAU, dof), &torques(&model, n)),
                Fmi3Status::Ok
            );
            assert_eq!(instance.step(n as f64 * dt, dt), Fmi3Status::Ok);
        }
        instance.get(&out).unwrap()
    };
    let first = run(0, 300);
    let mut state = std::ptr::null_mut();
    assert_eq!(instance.get_state(&mut state), Fmi3Status::Ok);
    assert!(!state.is_null());
    let ahead = run(300, 600);
    assert_eq!(instance.set_state(state), Fmi3Status::Ok);
    assert_eq!(
        instance.get(&out).unwrap(),
        first,
        "the state's angles and rates"
    );
    assert_eq!(run(300, 600), ahead, "the same steps from the state again");
    // Getting into an existing state overwrites it.
    assert_eq!(instance.get_state(&mut state), Fmi3Status::Ok);
    assert_eq!(instance.set_state(state), Fmi3Status::Ok);
    assert_eq!(instance.get(&out).unwrap(), ahead);
    assert_eq!(instance.free_state(&mut state), Fmi3Status::Ok);
    assert!(state.is_null());
    assert_eq!(
        instance.free_state(&mut state),
        Fmi3Status::Ok,
        "freeing null is fine"
    );
    // Reset: the start values again, and the same trajectory from them.
    assert_eq!(instance.reset(), Fmi3Status::Ok);
    assert_eq!(instance.initialise(0.0), Fmi3Status::Ok);
    assert_eq!(run(0, 300), first);
    assert_eq!(instance.messages(), Vec::<String>::new());
}

#[test]
fn bad_calls_are_refused_with_a_logged_reason() {
    let fmu = Fmu::load(&binary());
    assert!(FMI3_FUNCTIONS.len() > 70);
    for name in FMI3_FUNCTIONS {
        assert!(fmu.has(name), "{name} is not exported");
    }
    let model = ArmModel::single_joint();
    let (dir, token) = resources(model, [0.0; 3]);

    // Instantiation: a wrong token, no resources.
    let log = Instance::new(&fmu, "cosim-fmu-0.0.0-0", dir.path())
        .err()
        .unwrap();
    assert!(log[0].contains("instantiation token"), "{log:?}");
    let empty = tempfile::tempdir().unwrap();
    let log = Instance::new(&fmu, &token, empty.path()).err().unwrap();
    assert!(log[0].contains("resources/arm.json"), "{log:?}");
    std::fs::write(empty.path().join(ARM_RESOURCE), "{}").unwrap();
    let log = Instance::new(&fmu, &instantiation_token("{}"), empty.path())
        .err()
        .unwrap();
    assert!(log[0].contains("is not the arm of a cosim FMU"), "{log:?}");

    let instance = Instance::new(&fmu, &token, dir.path()).unwrap();
    // A null instance, null arrays.
    // SAFETY: FMI 3.0 calls with null pointers, which the FMU must refuse.
    unsafe {
        assert_eq!((fmu.exit_init)(std::ptr::null_mut()), Fmi3Status::Error);
        let mut v = [0.0];
        assert_eq!(
            (fmu.get_f64)(std::ptr::null_mut(), [VR_Q].as_ptr(), 1, v.as_mut_ptr(), 1),
            Fmi3Status::Error
        );
        assert_eq!(
            (fmu.get_f64)(instance.ptr, std::ptr::null(), 1, v.as_mut_ptr(), 1),
            Fmi3Status::Error
        );
        assert_eq!(
            (fmu.set_f64)(instance.ptr, [VR_TAU].as_ptr(), 1, std::ptr::null(), 1),
            Fmi3Status::Error
        );
        (fmu.free)(std::ptr::null_mut());
    }
    let log = instance.messages();
    assert!(
        log[0].contains("valueReferences is a null pointer"),
        "{log:?}"
    );
    assert!(log[1].contains("values is a null pointer"), "{log:?}");

    // Each refusal logs what is wrong, and the instance goes on.
    let expect = |status: Fmi3Status, words: &str| {
        assert_eq!(status, Fmi3Status::Error);
        let log = instance.messages();
        let last = log.last().unwrap();
        assert!(last.contains(words), "expected {words:?} in {last:?}");
        assert!(
            last.starts_with("test: "),
            "the instance's name first: {last:?}"
        );
    };
    expect(
        instance.set(&[VR_Q], &[1.0]),
        "q[1] (value reference 2000) cannot be set: it is an output",
    );
    expect(
        instance.set(&[VR_TAU], &[f64::INFINITY]),
        "tau[1] = inf: give a finite number",
    );
    expect(
        instance.set(&[VR_TAU + 1], &[0.0]),
        "value reference 1001 is no variable",
    );
    expect(instance.set(&[VR_TAU, VR_Q0], &[1.0]), "1 values");
    expect(
        instance.step(0.0, 1e-3),
        "allowed only after fmi3ExitInitializationMode",
    );
    expect(
        instance.set_u32(&[cosim_fmu::layout::VR_SUBSTEPS], &[0]),
        "substeps = 0",
    );
    assert_eq!(instance.initialise(0.0), Fmi3Status::Ok);
    expect(instance.step(1.0, 1e-3), "is not the FMU's time");
    expect(instance.step(0.0, -1e-3), "give a finite step > 0");
    expect(instance.set(&[VR_Q0], &[0.5]), "fixed parameter");
    assert_eq!(instance.step(0.0, 1e-3), Fmi3Status::Ok);
    let mut state = std::ptr::null_mut();
    assert_eq!(instance.get_state(&mut state), Fmi3Status::Ok);
    // SAFETY: a null state, refused.
    expect(
        unsafe { (fmu.set_state)(instance.ptr, std::ptr::null_mut()) },
        "null pointer",
    );
    assert_eq!(instance.free_state(&mut state), Fmi3Status::Ok);
}

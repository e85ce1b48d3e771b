//! The cost of the FMU's C API per step: `fmi3SetFloat64` (torques), `fmi3DoStep`,
//! `fmi3GetFloat64` (angles and rates) on the paper's arm, against cosim's rigid plant
//! stepped directly (`Plant::step` and `read_state`) on the same torques, one lane and 64.
//!
//! `cargo run --release -p cosim-fmu --example bench_dostep [-- PATH/libcosim_fmu.so]`;
//! without a path, the cdylib beside the example (`target/<profile>/deps/`). Each round
//! times a block of each; the medians over rounds are printed.
#![allow(clippy::unwrap_used)] // a benchmark that cannot unwrap has failed, with its message

#[path = "../tests/loader/mod.rs"]
mod loader;

use cosim_fmu::fmi3::Fmi3Status;
use cosim_fmu::layout::{instantiation_token, Resource, ARM_RESOURCE, VR_Q, VR_QD, VR_TAU};
use cosim_model::model::ArmModel;
use cosim_plant::{Plant, RigidArm, RigidOptions};
use loader::{Fmu, Instance};
use std::path::PathBuf;
use std::time::Instant;

const STEPS: usize = 2000;
const ROUNDS: usize = 15;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn torques(model: &ArmModel, lanes: usize, n: usize) -> Vec<f64> {
    let dof = model.dof();
    (0..lanes * dof)
        .map(|k| {
            let (l, j) = (k / dof, k % dof);
            let phase = 0.01 * n as f64 * (j + 1) as f64 + 0.3 * l as f64;
            0.1 * model.joints[j].torque_limit * phase.sin()
        })
        .collect()
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            let exe = std::env::current_exe().unwrap();
            exe.parent()
                .unwrap()
                .parent()
                .unwrap()
                .join("deps")
                .join("libcosim_fmu.so")
        });
    let fmu = Fmu::load(&path);
    let model = ArmModel::paper_6dof();
    let gravity = [0.0, 0.0, -9.81];
    let dir = tempfile::tempdir().unwrap();
    let json = Resource {
        arm: model.clone(),
        gravity,
    }
    .to_json();
    std::fs::write(dir.path().join(ARM_RESOURCE), &json).unwrap();
    let token = instantiation_token(&json);
    let dof = model.dof();
    let vrs = |base: u32| (0..dof as u32).map(|i| base + i).collect::<Vec<_>>();
    let (tau_vr, out_vr) = (
        vrs(VR_TAU),
        vrs(VR_Q).into_iter().chain(vrs(VR_QD)).collect::<Vec<_>>(),
    );
    let dt = 1e-3;
    println!(
        "paper-6dof, {STEPS} steps per block, median of {ROUNDS} rounds ({})",
        path.display()
    );
    println!(
        "{:>6} {:>14} {:>14} {:>8}",
        "lanes", "fmu us/lane", "rigid us/lane", "ratio"
    );
    for lanes in [1usize, 64] {
        let instances: Vec<Instance> = (0..lanes)
            .map(|_| {
                let i = Instance::new(&fmu, &token, dir.path()).unwrap();
                assert_eq!(i.initialise(0.0), Fmi3Status::Ok);
                i
            })
            .collect();
        let options = RigidOptions {
            gravity,
            ..RigidOptions::default()
        };
        let mut plant = RigidArm::new(model.clone(), options).unwrap();
        plant.set_lanes(lanes).unwrap();
        let (mut q, mut qd) = (vec![0.0; lanes * dof], vec![0.0; lanes * dof]);
        let pattern: Vec<Vec<f64>> = (0..STEPS).map(|n| torques(&model, lanes, n)).collect();
        let (mut fmu_us, mut rigid_us, mut ratios) = (vec![], vec![], vec![]);
        let mut t = 0.0;
        let mut out = vec![0.0; 2 * dof];
        for _ in 0..ROUNDS {
            let start = Instant::now();
            for tau in &pattern {
                for (l, instance) in instances.iter().enumerate() {
                    instance.set(&tau_vr, &tau[l * dof..(l + 1) * dof]);
                    assert_eq!(instance.step(t, dt), Fmi3Status::Ok);
                    out.copy_from_slice(&instance.get(&out_vr).unwrap());
                }
                t += dt;
            }
            let a = start.elapsed().as_secs_f64() * 1e6 / (STEPS * lanes) as f64;
            let start = Instant::now();
            for tau in &pattern {
                plant.step(tau, dt);
                plant.read_state(&mut q, &mut qd);
            }
            let b = start.elapsed().as_secs_f64() * 1e6 / (STEPS * lanes) as f64;
            fmu_us.push(a);
            rigid_us.push(b);
            ratios.push(a / b);
        }
        std::hint::black_box((&q, &qd, &out));
        println!(
            "{lanes:>6} {:>14.3} {:>14.3} {:>8.2}",
            median(fmu_us),
            median(rigid_us),
            median(ratios)
        );
    }
}

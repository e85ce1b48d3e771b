//! Tests of the rigid-body plant: its dynamics against the project's RNEA, energy, limits,
//! lanes, bad input, and agreement with the rapier plant.

#![allow(clippy::unwrap_used)]

use super::*;
use crate::plant::Plant;
use crate::{RapierArm, RapierOptions};
use cosim_model::dynamics::{InverseDynamics, RneaOptions};
use cosim_model::model::{JointPlacement, LinkInertia};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The paper's arm with its first joints placed by rigid transforms instead of D-H rows
/// (the `Origin` branch), the link inertias skewed (products of inertia, an off-axis
/// centre of mass) and an unequal damping.
fn skewed_arm() -> ArmModel {
    let mut m = ArmModel::paper_6dof();
    m.name = "skewed".into();
    m.joints[0].placement = JointPlacement::Origin {
        xyz: [0.05, -0.02, 0.1],
        rpy: [0.1, -0.2, 0.3],
    };
    m.joints[2].placement = JointPlacement::Origin {
        xyz: [0.3, 0.01, 0.02],
        rpy: [0.4, 0.0, -0.1],
    };
    for (i, j) in m.joints.iter_mut().enumerate() {
        let LinkInertia { mass, com, inertia } = j.link;
        let k = i as f64 + 1.0;
        j.link = LinkInertia {
            mass,
            com: [com[0] + 0.01 * k, com[1] - 0.005 * k, com[2] + 0.003],
            inertia: [
                inertia[0],
                inertia[1],
                inertia[2],
                0.05 * inertia[0].min(inertia[1]),
                -0.03 * inertia[0].min(inertia[2]),
                0.02 * inertia[1].min(inertia[2]),
            ],
        };
        j.damping *= 0.5 + 0.2 * k;
    }
    m
}

fn random_state(rng: &mut ChaCha8Rng, m: &ArmModel) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = m
        .joints
        .iter()
        .map(|j| rng.random_range(j.range[0]..j.range[1]))
        .collect();
    let qd = m
        .joints
        .iter()
        .map(|_| rng.random_range(-3.0..3.0))
        .collect();
    let tau = m
        .joints
        .iter()
        .map(|j| rng.random_range(-j.torque_limit..j.torque_limit))
        .collect();
    (q, qd, tau)
}

#[test]
fn rigid_forward_dynamics_inverts_the_projects_rnea() {
    let gravity = [0.3, -1.2, -9.81];
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for model in [
        ArmModel::paper_6dof(),
        skewed_arm(),
        ArmModel::single_joint(),
    ] {
        let n = model.dof();
        let id = InverseDynamics::new(
            &model,
            RneaOptions {
                gravity,
                ..RneaOptions::default()
            },
        )
        .unwrap();
        let mut arm = RigidArm::new(
            model.clone(),
            RigidOptions {
                gravity,
                ..RigidOptions::default()
            },
        )
        .unwrap();
        let kernel = Kernel::new(&model, gravity);
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let (q, qd, tau) = random_state(&mut rng, &model);
            let qdd = arm.accelerations(&q, &qd, &tau).unwrap();
            let mut back = vec![0.0; n];
            id.torques(&q, &qd, &qdd, &mut back).unwrap();
            for (a, b) in back.iter().zip(&tau) {
                worst = worst.max((a - b).abs() / (1.0 + b.abs()));
            }
            // CRBA against the RNEA's unit-acceleration columns.
            let crba = kernel.mass_matrix(&q);
            let cols = id.mass_matrix(&q).unwrap();
            for (a, b) in crba.iter().zip(&cols) {
                assert!((a - b).abs() < 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
            }
        }
        assert!(
            worst < 1e-10,
            "{}: tau = M qdd + h off by {worst:e}",
            model.name
        );
    }
}

/// Total energy over `seconds` of free motion (no damping, no torque, gravity, no
/// limits) from a fast start: the largest relative drift.
fn energy_drift(substeps: u32, seconds: f64) -> f64 {
    let mut model = skewed_arm();
    for j in &mut model.joints {
        j.damping = 0.0;
    }
    let gravity = [0.0, 0.0, -9.81];
    let mut arm = RigidArm::new(
        model.clone(),
        RigidOptions {
            substeps,
            joint_limits: false,
            gravity,
        },
    )
    .unwrap();
    let kernel = Kernel::new(&model, gravity);
    let q0 = [0.2, -0.5, 0.8, 0.1, -0.4, 0.3];
    let qd0 = [1.5, -1.0, 2.0, -2.5, 3.0, 1.0];
    arm.reset_lane(0, &q0, &qd0);
    let e0 = kernel.energy(&q0, &qd0);
    let (mut q, mut qd) = ([0.0; 6], [0.0; 6]);
    let mut worst = 0.0f64;
    let dt = 1e-3;
    for _ in 0..(seconds / dt).round() as usize {
        arm.step(&[0.0; 6], dt);
        arm.read_state(&mut q, &mut qd);
        worst = worst.max((kernel.energy(&q, &qd) - e0).abs() / e0.abs());
    }
    worst
}

#[test]
fn rigid_energy_is_conserved_to_rk4_accuracy() {
    let one = energy_drift(1, 10.0);
    let two = energy_drift(2, 10.0);
    eprintln!("energy drift over 10 s: {one:e} at 1 substep, {two:e} at 2");
    assert!(one < 1e-9, "drift {one:e} over 10 s at 1 ms");
    // Fourth order: halving the step divides the error by about 16 (at least 8 here).
    assert!(two < one / 8.0, "drift {one:e} at 1 substep, {two:e} at 2");
}

#[test]
fn rigid_joint_limits_hold() {
    let model = ArmModel::paper_6dof();
    let n = model.dof();
    let mut arm = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
    arm.set_lanes(2).unwrap();
    // Lane 0 pushes every joint up at full torque, lane 1 down, from the middle.
    let mid: Vec<f64> = model
        .joints
        .iter()
        .map(|j| 0.5 * (j.range[0] + j.range[1]))
        .collect();
    arm.reset_lane(0, &mid, &vec![0.0; n]);
    arm.reset_lane(1, &mid, &vec![0.0; n]);
    let mut tau = vec![0.0; 2 * n];
    for (i, j) in model.joints.iter().enumerate() {
        tau[i] = 2.0 * j.torque_limit;
        tau[n + i] = -2.0 * j.torque_limit;
    }
    let (mut q, mut qd) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
    for _ in 0..3000 {
        arm.step(&tau, 1e-3);
        arm.read_state(&mut q, &mut qd);
        for l in 0..2 {
            for (i, j) in model.joints.iter().enumerate() {
                let v = q[l * n + i];
                assert!(j.range[0] <= v && v <= j.range[1], "joint {i} at {v}");
            }
        }
    }
    // And they got there, and stay there at rest.
    for (i, j) in model.joints.iter().enumerate() {
        assert_eq!(q[i], j.range[1], "joint {i} did not reach its top");
        assert_eq!(q[n + i], j.range[0], "joint {i} did not reach its bottom");
        assert!(qd[i].abs() < 1e-9 && qd[n + i].abs() < 1e-9, "{qd:?}");
    }
    // Without limits the same torques leave the range.
    let mut free = RigidArm::new(
        model.clone(),
        RigidOptions {
            joint_limits: false,
            ..RigidOptions::default()
        },
    )
    .unwrap();
    free.reset_lane(0, &mid, &vec![0.0; n]);
    for _ in 0..3000 {
        free.step(&tau[..n], 1e-3);
    }
    free.read_state(&mut q[..n], &mut qd[..n]);
    assert!(q[0] > model.joints[0].range[1]);
}

/// Steps `lanes` lanes of the paper's arm for `steps` periods from the same start, lane
/// `l` under the torque pattern of `seed_of(l)`; returns the final states, lane-major.
fn run_lanes(lanes: usize, steps: usize, seed_of: impl Fn(usize) -> u64) -> Vec<f64> {
    let model = ArmModel::paper_6dof();
    let n = model.dof();
    let mut arm = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
    arm.set_lanes(lanes).unwrap();
    for l in 0..lanes {
        arm.reset_lane(l, &[0.1, -0.3, 0.4, 0.0, 0.5, -0.2], &[0.0; 6]);
    }
    let mut rngs: Vec<ChaCha8Rng> = (0..lanes)
        .map(|l| ChaCha8Rng::seed_from_u64(seed_of(l)))
        .collect();
    let mut tau = vec![0.0; lanes * n];
    for _ in 0..steps {
        for (l, rng) in rngs.iter_mut().enumerate() {
            for (i, j) in model.joints.iter().enumerate() {
                tau[l * n + i] = rng.random_range(-0.5..0.5) * j.torque_limit;
            }
        }
        arm.step(&tau, 1e-3);
    }
    let (mut q, mut qd) = (vec![0.0; lanes * n], vec![0.0; lanes * n]);
    arm.read_state(&mut q, &mut qd);
    q.extend(qd);
    q
}

fn lane(state: &[f64], lanes: usize, l: usize) -> Vec<u64> {
    let n = 6;
    let (q, qd) = state.split_at(lanes * n);
    q[l * n..(l + 1) * n]
        .iter()
        .chain(&qd[l * n..(l + 1) * n])
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn rigid_lanes_are_independent_and_identical_across_lane_counts() {
    let alone = run_lanes(1, 500, |_| 7);
    let many = run_lanes(5, 500, |l| if l == 3 { 7 } else { 100 + l as u64 });
    let same = run_lanes(5, 500, |l| if l == 2 { 99 } else { 7 });
    // Lane 3 of five, with the torques of the single lane: the same bits.
    assert_eq!(lane(&alone, 1, 0), lane(&many, 5, 3));
    // Every lane with the same input gives the same bits; changing lane 2's torques
    // leaves every other lane's bits alone and changes lane 2's.
    for l in [0, 1, 3, 4] {
        assert_eq!(lane(&same, 5, l), lane(&alone, 1, 0), "lane {l}");
    }
    assert_ne!(lane(&same, 5, 2), lane(&alone, 1, 0));
}

#[test]
fn rigid_non_finite_torque_flags_the_lane_until_reset() {
    let model = ArmModel::paper_6dof();
    let mut arm = RigidArm::new(model, RigidOptions::default()).unwrap();
    arm.set_lanes(3).unwrap();
    let mut tau = vec![1.0; 18];
    tau[6 + 4] = f64::NAN;
    tau[12] = f64::INFINITY;
    arm.step(&tau, 1e-3);
    let (mut q, mut qd) = (vec![0.0; 18], vec![0.0; 18]);
    arm.read_state(&mut q, &mut qd);
    assert!(q[..6].iter().chain(&qd[..6]).all(|v| v.is_finite()));
    assert!(q[6..].iter().chain(&qd[6..]).all(|v| v.is_nan()));
    // Finite torques do not clear the flag; a reset does.
    arm.step(&[0.0; 18], 1e-3);
    arm.read_state(&mut q, &mut qd);
    assert!(q[6].is_nan());
    arm.reset_lane(1, &[0.2; 6], &[0.0; 6]);
    arm.read_state(&mut q, &mut qd);
    assert_eq!(&q[6..12], &[0.2; 6]);
    assert!(q[12].is_nan());
}

/// Joint trajectory (positions after every period) of lane 0 of `plant` from `q0` at rest
/// under `control(k, q, qd) -> tau`, for `steps` periods of `dt`.
fn trajectory(
    plant: &mut dyn Plant,
    q0: &[f64],
    steps: usize,
    dt: f64,
    mut control: impl FnMut(usize, &[f64], &[f64], &mut [f64]),
) -> Vec<f64> {
    let n = plant.dof();
    plant.set_lanes(1).unwrap();
    plant.reset_lane(0, q0, &vec![0.0; n]);
    let (mut q, mut qd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut out = Vec::with_capacity(steps * n);
    for k in 0..steps {
        plant.read_state(&mut q, &mut qd);
        control(k, &q, &qd, &mut tau);
        plant.step(&tau, dt);
        plant.read_state(&mut q, &mut qd);
        out.extend_from_slice(&q);
    }
    out
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The torque sequence of the agreement tests: smooth, a fifth of each limit, within
/// the ranges over 0.3 s from the start below.
fn open_loop(model: &ArmModel) -> impl FnMut(usize, &[f64], &[f64], &mut [f64]) + '_ {
    move |k, _q, _qd, tau| {
        let t = k as f64 * 1e-3;
        for (i, j) in model.joints.iter().enumerate() {
            tau[i] = 0.2 * j.torque_limit * (7.0 * t + 0.9 * i as f64).sin();
        }
    }
}

/// A PD plus integral controller on a slow joint-space reference.
fn pid(model: &ArmModel) -> impl FnMut(usize, &[f64], &[f64], &mut [f64]) + '_ {
    let mut integral = vec![0.0; model.dof()];
    move |k, q, qd, tau| {
        let t = k as f64 * 1e-3;
        for (i, j) in model.joints.iter().enumerate() {
            let r = 0.3 * (2.0 * t).sin() * if i % 2 == 0 { 1.0 } else { -1.0 };
            let e = r - q[i];
            integral[i] += e * 1e-3;
            let scale = j.torque_limit;
            tau[i] = scale * (2.0 * e + 0.1 * integral[i] - 0.05 * qd[i]);
        }
    }
}

#[test]
fn rigid_agrees_with_rapier_as_rapier_converges() {
    let model = ArmModel::paper_6dof();
    let q0 = [0.1, -0.3, 0.4, 0.0, 0.5, -0.2];
    let steps = 300;
    for (what, make) in [("open loop", 0usize), ("pid", 1usize)] {
        let run = |plant: &mut dyn Plant| {
            if make == 0 {
                trajectory(plant, &q0, steps, 1e-3, open_loop(&model))
            } else {
                trajectory(plant, &q0, steps, 1e-3, pid(&model))
            }
        };
        let rigid_at = |substeps| {
            let mut p = RigidArm::new(
                model.clone(),
                RigidOptions {
                    substeps,
                    ..RigidOptions::default()
                },
            )
            .unwrap();
            run(&mut p)
        };
        let rigid = rigid_at(1);
        // The rigid plant is converged at one substep.
        let self_err = max_diff(&rigid, &rigid_at(8));
        assert!(
            self_err < 1e-9,
            "{what}: rigid 1 vs 8 substeps {self_err:e}"
        );
        let rapier_at = |substeps| {
            let mut r = RapierArm::new(
                model.clone(),
                RapierOptions {
                    substeps,
                    ..RapierOptions::default()
                },
            )
            .unwrap();
            run(&mut r)
        };
        let runs: Vec<Vec<f64>> = [1u32, 8, 64, 128, 512].map(rapier_at).into();
        let errs: Vec<f64> = runs.iter().map(|r| max_diff(r, &rigid)).collect();
        // rapier is first order: Richardson's 2 r(2N) - r(N) cancels its leading error,
        // which shows where it converges to.
        let extrapolated: Vec<f64> = runs[3]
            .iter()
            .zip(&runs[2])
            .map(|(fine, coarse)| 2.0 * fine - coarse)
            .collect();
        let limit_err = max_diff(&extrapolated, &rigid);
        eprintln!(
            "{what}: rapier vs rigid at 1, 8, 64, 128, 512 substeps: {errs:?} rad; extrapolated from 64 and 128: {limit_err:e} rad"
        );
        // rapier's first-order error shrinks towards the rigid plant's solution, and its
        // extrapolated limit is the rigid plant's.
        assert!(
            errs[1] < errs[0] / 4.0 && errs[2] < errs[1] / 4.0 && errs[4] < errs[3] / 3.0,
            "{what}: {errs:?}"
        );
        assert!(
            limit_err < 1e-8,
            "{what}: extrapolated rapier off by {limit_err:e}"
        );
        assert!(errs[2] < 1e-4, "{what}: {errs:?}");
    }
}

#[test]
fn rigid_small_angle_sin_cos_matches_the_library() {
    let mut worst = 0.0f64;
    for k in -2000..=2000 {
        let d = k as f64 * 1.3e-4; // up to ±0.26, past the series' range
        let [s, c] = super::sine::lanes_small_sin_cos(d);
        let (es, ec) = d.sin_cos();
        worst = worst.max((s - es).abs()).max((c - ec).abs());
    }
    assert!(worst < 4e-16, "{worst:e}");
}

#[test]
fn rigid_lane_groups_and_builds_give_the_bits_of_one_general_lane() {
    // Every way of stepping: lanes one at a time, in pairs or in fours (portable, and
    // compiled for AVX where the CPU has it), each built for six joints or for any
    // number; five lanes (a full group of four and a lone lane, or two pairs and one),
    // different inputs, joint limits hit. All must give the same bits.
    let model = skewed_arm();
    let lanes = 5;
    let run = |group: usize, avx: bool, six: bool| {
        let mut arm = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
        arm.set_grouping(group, avx, six);
        if !six {
            arm.rk4 = super::runge_kutta::rk4::<f64, 0>;
        }
        arm.set_lanes(lanes).unwrap();
        for l in 0..lanes {
            arm.reset_lane(
                l,
                &[0.1, -0.3, 0.4, 0.0, 0.5 + 0.1 * l as f64, -0.2],
                &[0.5; 6],
            );
        }
        let mut tau = vec![0.0; lanes * 6];
        for k in 0..400 {
            let t = k as f64 * 1e-3;
            for l in 0..lanes {
                let a = 1.0 + l as f64;
                tau[l * 6..(l + 1) * 6].copy_from_slice(&[
                    30.0 * a * t.sin(),
                    -20.0,
                    10.0 * a,
                    5.0 * t,
                    -3.0,
                    2.0,
                ]);
            }
            arm.step(&tau, 1e-3);
        }
        let (mut q, mut qd) = (vec![0.0; lanes * 6], vec![0.0; lanes * 6]);
        arm.read_state(&mut q, &mut qd);
        assert!(q.iter().all(|v| v.is_finite()));
        q.iter().chain(&qd).map(|v| v.to_bits()).collect::<Vec<_>>()
    };
    let reference = run(1, false, false);
    for group in [1, 2, 4] {
        for avx in [false, true] {
            for six in [false, true] {
                assert_eq!(
                    run(group, avx, six),
                    reference,
                    "groups of {group}, avx {avx}, built for six joints {six}"
                );
            }
        }
    }
}

/// Lanes one at a time, in pairs and in fours (with AVX if the CPU has it), interleaved in
/// one process, in release:
/// `cargo test --release -p cosim-plant --lib rigid_bench_groups -- --ignored --nocapture`.
#[test]
#[ignore]
fn rigid_bench_groups_against_single_lanes() {
    let model = ArmModel::paper_6dof();
    let lanes = 64;
    let mut tau = vec![0.0; lanes * 6];
    for (k, t) in tau.iter_mut().enumerate() {
        *t = 5.0 * ((k as f64) * 0.37).sin();
    }
    let time = |group: usize, avx: bool| {
        let mut arm = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
        arm.set_grouping(group, avx, true);
        arm.set_lanes(lanes).unwrap();
        for l in 0..lanes {
            arm.reset_lane(l, &[0.1, -0.3, 0.4, 0.0, 0.5, -0.2], &[0.2; 6]);
        }
        let steps = 400;
        let t = std::time::Instant::now();
        for _ in 0..steps {
            arm.step(&tau, 1e-3);
        }
        t.elapsed().as_secs_f64() * 1e6 / (steps * lanes) as f64
    };
    let ways = [(1, false), (2, false), (4, false), (4, true)];
    let mut times = vec![Vec::new(); ways.len()];
    for _ in 0..15 {
        for (w, &(group, avx)) in ways.iter().enumerate() {
            times[w].push(time(group, avx));
        }
    }
    for (&(group, avx), t) in ways.iter().zip(&mut times) {
        t.sort_by(f64::total_cmp);
        eprintln!(
            "us per 6-DOF lane-step at {lanes} lanes, groups of {group}, avx {avx}: median {:.3}, min {:.3}",
            t[7], t[0]
        );
    }
}

#[test]
fn rigid_stops_inelastically_at_a_joint_limit_where_rapier_rebounds() {
    // Joints 1 and 2 of the paper's arm driven into their top limits, the others held
    // by a PD. The rigid plant stops there (an inelastic stop); the rapier plant, with
    // the project's settings (no stabilisation pass), rebounds: its limit impulse keeps
    // the velocity that the position correction gave (see the module docs).
    let model = ArmModel::paper_6dof();
    let mut q0 = [0.0; 6];
    q0[1] = model.joints[1].range[1] - 0.05;
    q0[2] = model.joints[2].range[1] - 0.08;
    let steps = 250;
    let control = |_k: usize, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        for (i, j) in model.joints.iter().enumerate() {
            tau[i] = if i == 1 || i == 2 {
                0.5 * j.torque_limit
            } else {
                j.torque_limit * (0.5 * (q0[i] - q[i]) - 0.02 * qd[i])
            };
        }
    };
    let rigid_at = |substeps| {
        let mut p = RigidArm::new(
            model.clone(),
            RigidOptions {
                substeps,
                ..RigidOptions::default()
            },
        )
        .unwrap();
        trajectory(&mut p, &q0, steps, 1e-3, control)
    };
    let rapier_at = |substeps| {
        let mut p = RapierArm::new(
            model.clone(),
            RapierOptions {
                substeps,
                ..RapierOptions::default()
            },
        )
        .unwrap();
        trajectory(&mut p, &q0, steps, 1e-3, control)
    };
    let (rigid, rigid_fine) = (rigid_at(1), rigid_at(64));
    let top = [model.joints[1].range[1], model.joints[2].range[1]];
    // Joint 1 reaches its limit near step 83: before it, the engines agree as in free
    // motion; from then on the rigid plant's joints stay on their limits.
    let before = 80 * 6;
    let rapier_fine = rapier_at(128);
    let free_err = max_diff(&rapier_fine[..before], &rigid_fine[..before]);
    assert!(free_err < 1e-5, "before the stop: {free_err:e}");
    let first_hit = (0..steps).find(|&k| rigid[k * 6 + 1] == top[0]).unwrap();
    for traj in [&rigid, &rigid_fine] {
        for k in first_hit + 2..steps {
            assert_eq!(traj[k * 6 + 1], top[0], "step {k}");
        }
        assert_eq!(traj[(steps - 1) * 6 + 2], top[1]);
    }
    let rigid_err = max_diff(&rigid, &rigid_fine);
    // rapier's rebound: the deepest return of joint 1 below its limit after the hit.
    let rebound = |traj: &[f64]| {
        (first_hit + 10..steps)
            .map(|k| top[0] - traj[k * 6 + 1])
            .fold(0.0, f64::max)
    };
    let rebounds: Vec<f64> = [1u32, 8, 128].map(|s| rebound(&rapier_at(s))).into();
    eprintln!(
        "limit stop from step {first_hit}: rigid at 1 vs 64 substeps {rigid_err:e} rad; before the stop rapier(128) vs rigid {free_err:e} rad; rapier's rebound of joint 1 at 1, 8, 128 substeps: {rebounds:?} rad (rigid: {} rad)",
        rebound(&rigid)
    );
    assert!(rigid_err < 1e-3, "{rigid_err:e}");
    assert_eq!(rebound(&rigid), 0.0);
}

#[test]
fn rigid_lane_whose_state_blows_up_is_flagged_alone() {
    // Lane 1 of a pair starts at an absurd rate: its dynamics overflow, the pair is redone
    // lane by lane, lane 1 reads NaN and lane 0 moves exactly as it does alone.
    let model = ArmModel::paper_6dof();
    let q0 = [0.1, -0.3, 0.4, 0.0, 0.5, -0.2];
    let tau = [1.0, -2.0, 0.5, 0.1, 0.0, -0.1];
    let mut alone = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
    alone.reset_lane(0, &q0, &[0.0; 6]);
    let mut pair = RigidArm::new(model, RigidOptions::default()).unwrap();
    pair.set_lanes(2).unwrap();
    pair.reset_lane(0, &q0, &[0.0; 6]);
    pair.reset_lane(1, &q0, &[1e200; 6]);
    let both: Vec<f64> = tau.iter().chain(&tau).copied().collect();
    for _ in 0..20 {
        alone.step(&tau, 1e-3);
        pair.step(&both, 1e-3);
    }
    let (mut qa, mut va) = (vec![0.0; 6], vec![0.0; 6]);
    let (mut qp, mut vp) = (vec![0.0; 12], vec![0.0; 12]);
    alone.read_state(&mut qa, &mut va);
    pair.read_state(&mut qp, &mut vp);
    assert!(qp[6..].iter().chain(&vp[6..]).all(|v| v.is_nan()));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&qp[..6]), bits(&qa));
    assert_eq!(bits(&vp[..6]), bits(&va));
}

#[test]
fn rigid_accelerations_match_rapiers_at_random_states() {
    accelerations_match_rapiers(21, [0.0; 3]);
}

#[test]
fn rigid_accelerations_match_rapiers_with_gravity_at_random_states() {
    // Earth's gravity, tilted off the base's z so that it pulls on every joint of both
    // arms, given the way a served plant gets it: set on plants built without one.
    accelerations_match_rapiers(22, [0.3, -1.2, -9.81]);
}

/// The rigid plant's accelerations against rapier's at 50 random states of the paper arm
/// and of [`skewed_arm`], both plants under `gravity` (set after they were built).
fn accelerations_match_rapiers(seed: u64, gravity: [f64; 3]) {
    // rapier has no forward-dynamics call, but its step is semi-implicit Euler:
    // `(M + hD + A) qd' = (M + A) qd + h (tau - c - g)`, so `(qd' - qd) / h` tends to its
    // acceleration `(M + A)^-1 (tau - c - g - D qd)` as h -> 0, with an O(h) error. Two
    // step sizes show that error shrinking and bound it; what is left is the two codes'
    // difference in the dynamics themselves.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for model in [ArmModel::paper_6dof(), skewed_arm()] {
        let n = model.dof();
        let mut rigid = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
        let mut rapier = RapierArm::new(model.clone(), RapierOptions::default()).unwrap();
        rigid.set_gravity(gravity).unwrap();
        rapier.set_gravity(gravity).unwrap();
        rapier.set_lanes(1).unwrap();
        let rapier_qdd = |rapier: &mut RapierArm, q: &[f64], qd: &[f64], tau: &[f64], h| {
            rapier.reset_lane(0, q, qd);
            rapier.step(tau, h);
            let (mut q1, mut qd1) = (vec![0.0; n], vec![0.0; n]);
            rapier.read_state(&mut q1, &mut qd1);
            qd1.iter()
                .zip(qd)
                .map(|(a, b)| (a - b) / h)
                .collect::<Vec<f64>>()
        };
        let mut weightless = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
        let (mut worst_coarse, mut worst_fine, mut worst_limit) = (0.0f64, 0.0f64, 0.0f64);
        // How much the gravity changes the accelerations: far more than the tolerance.
        let mut effect = 0.0f64;
        for _ in 0..50 {
            let (mut q, qd, tau) = random_state(&mut rng, &model);
            // Away from the limits, whose constraints would act in rapier's step.
            for (q, j) in q.iter_mut().zip(&model.joints) {
                let mid = 0.5 * (j.range[0] + j.range[1]);
                *q = mid + 0.8 * (*q - mid);
            }
            let exact = rigid.accelerations(&q, &qd, &tau).unwrap();
            for (e, w) in exact
                .iter()
                .zip(weightless.accelerations(&q, &qd, &tau).unwrap())
            {
                effect = effect.max((e - w).abs() / (1.0 + e.abs()));
            }
            let coarse = rapier_qdd(&mut rapier, &q, &qd, &tau, 1e-4);
            let fine = rapier_qdd(&mut rapier, &q, &qd, &tau, 1e-6);
            let twice = rapier_qdd(&mut rapier, &q, &qd, &tau, 2e-6);
            for (((e, c), f), t) in exact.iter().zip(&coarse).zip(&fine).zip(&twice) {
                let scale = 1.0 + e.abs();
                worst_coarse = worst_coarse.max((c - e).abs() / scale);
                worst_fine = worst_fine.max((f - e).abs() / scale);
                // Richardson: 2 a(h) - a(2h) cancels the O(h) term.
                worst_limit = worst_limit.max((2.0 * f - t - e).abs() / scale);
            }
        }
        eprintln!(
            "{} under gravity {gravity:?}: rapier's (qd' - qd) / h against the rigid plant's qdd, largest relative difference: {worst_coarse:e} at h = 1e-4, {worst_fine:e} at h = 1e-6, {worst_limit:e} extrapolated to h = 0",
            model.name
        );
        assert!(
            worst_fine < worst_coarse / 10.0,
            "{}: the difference does not shrink with h ({worst_coarse:e} -> {worst_fine:e}): the dynamics differ",
            model.name
        );
        assert!(worst_fine < 1e-4, "{}: {worst_fine:e}", model.name);
        assert!(worst_limit < 1e-7, "{}: {worst_limit:e}", model.name);
        if gravity != [0.0; 3] {
            assert!(
                effect > 1e-2,
                "{}: the gravity changes the accelerations by only {effect:e}",
                model.name
            );
        }
    }
}

#[test]
fn gravity_set_on_a_plant_gives_the_bits_of_a_plant_built_with_it() {
    // A served plant is built without gravity and takes each episode's: the same bits as
    // one built with that gravity, in every lane grouping, and the same bits again as a
    // plant without gravity once the gravity is set back to zero.
    let model = ArmModel::paper_6dof();
    let gravity = [0.3, -1.2, -9.81];
    let run = |arm: &mut RigidArm| {
        let lanes = 7;
        arm.set_lanes(lanes).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for l in 0..lanes {
            let (q, qd, _) = random_state(&mut rng, &model);
            arm.reset_lane(l, &q, &qd);
        }
        for k in 0..40 {
            let tau: Vec<f64> = (0..lanes * 6).map(|i| ((i + k) % 5) as f64 - 2.0).collect();
            arm.step(&tau, 1e-3);
        }
        let (mut q, mut qd) = (vec![0.0; lanes * 6], vec![0.0; lanes * 6]);
        arm.read_state(&mut q, &mut qd);
        q.iter()
            .chain(&qd)
            .map(|v| v.to_bits())
            .collect::<Vec<u64>>()
    };
    let built = |gravity| {
        RigidArm::new(
            model.clone(),
            RigidOptions {
                gravity,
                ..RigidOptions::default()
            },
        )
        .unwrap()
    };
    let with = run(&mut built(gravity));
    let without = run(&mut built([0.0; 3]));
    assert_ne!(with, without);
    for group in [1, 2, 4] {
        let mut arm = built([0.0; 3]);
        arm.set_grouping(group, true, true);
        arm.set_gravity(gravity).unwrap();
        assert_eq!(arm.options().gravity, gravity);
        assert_eq!(run(&mut arm), with, "groups of {group}, gravity set");
        arm.set_gravity([0.0; 3]).unwrap();
        assert_eq!(
            run(&mut arm),
            without,
            "groups of {group}, gravity set back"
        );
    }
    let mut arm = built([0.0; 3]);
    assert_eq!(
        arm.set_gravity([0.0, f64::NAN, 0.0]),
        Err(cosim_bus::PlantStatus::BadSpec)
    );
    assert_eq!(arm.options().gravity, [0.0; 3]);
}

#[test]
fn rapier_gravity_set_on_a_plant_gives_the_bits_of_a_plant_built_with_it() {
    let model = ArmModel::paper_6dof();
    let gravity = [0.3, -1.2, -9.81];
    let run = |arm: &mut RapierArm| {
        arm.set_lanes(2).unwrap();
        let q0 = [0.1, -0.4, 0.3, 0.0, 0.5, 0.1];
        arm.reset_lane(0, &q0, &[0.0; 6]);
        arm.reset_lane(1, &[0.0; 6], &[0.2; 6]);
        for _ in 0..40 {
            arm.step(&[0.5; 12], 1e-3);
        }
        let (mut q, mut qd) = (vec![0.0; 12], vec![0.0; 12]);
        arm.read_state(&mut q, &mut qd);
        q.iter()
            .chain(&qd)
            .map(|v| v.to_bits())
            .collect::<Vec<u64>>()
    };
    let built = |gravity| {
        RapierArm::new(
            model.clone(),
            RapierOptions {
                gravity,
                ..RapierOptions::default()
            },
        )
        .unwrap()
    };
    let with = run(&mut built(gravity));
    let without = run(&mut built([0.0; 3]));
    assert_ne!(with, without);
    let mut arm = built([0.0; 3]);
    arm.set_gravity(gravity).unwrap();
    assert_eq!(run(&mut arm), with);
    arm.set_gravity([0.0; 3]).unwrap();
    assert_eq!(run(&mut arm), without);
    assert!(RapierArm::new(
        model.clone(),
        RapierOptions {
            gravity: [f64::INFINITY, 0.0, 0.0],
            ..RapierOptions::default()
        }
    )
    .is_err());
}

mod variants;

/// The paper's arm with a theta offset on every D-H row (`-0.0` on one), so that the kept
/// sines are of `q + offset`, not of `q`.
fn offset_arm() -> ArmModel {
    let mut model = ArmModel::paper_6dof();
    for (i, j) in model.joints.iter_mut().enumerate() {
        if let JointPlacement::Dh(r) = &mut j.placement {
            r.theta_offset = if i == 2 { -0.0 } else { 0.3 * i as f64 - 0.7 };
        }
    }
    model
}

#[test]
fn rigid_kept_sin_cos_are_those_of_the_state_read() {
    // The plant keeps each lane's `sin_cos(q + offset)` from the end of one step for the
    // start of the next and for `joint_sin_cos`. Against two independent references:
    // the values `f64::sin_cos` gives for the state read, and a plant whose lanes are
    // reset to their own state before every step (a reset recomputes them), which moves
    // bit for bit the same if the kept values are never stale. Every grouping, one and
    // three substeps, D-H offsets and origin placements, joint limits hit, and a lane
    // poisoned mid-run (NaN from then on).
    let lanes = 5;
    for model in [offset_arm(), skewed_arm()] {
        let dof = model.dof();
        let chain = cosim_model::kinematics::Chain::new(&model).unwrap();
        for substeps in [1, 3] {
            for group in [1, 2, 4] {
                let options = RigidOptions {
                    substeps,
                    ..RigidOptions::default()
                };
                let new = || {
                    let mut arm = RigidArm::new(model.clone(), options).unwrap();
                    arm.set_grouping(group, true, true);
                    arm.set_lanes(lanes).unwrap();
                    for l in 0..lanes {
                        let q0: Vec<f64> =
                            (0..dof).map(|i| 0.2 * l as f64 - 0.1 * i as f64).collect();
                        arm.reset_lane(l, &q0, &vec![0.8; dof]);
                    }
                    arm
                };
                let (mut kept, mut reset) = (new(), new());
                let n = lanes * dof;
                let (mut q, mut qd, mut sc) = (vec![0.0; n], vec![0.0; n], vec![0.0; 2 * n]);
                let mut tau = vec![0.0; n];
                for k in 0..300 {
                    let t = k as f64 * 1e-3;
                    for (i, u) in tau.iter_mut().enumerate() {
                        *u = 40.0 * (t * (1.0 + i as f64)).sin() - 5.0;
                    }
                    if k == 120 {
                        tau[3 * dof] = f64::NAN; // lane 3 is poisoned from here on
                    }
                    kept.step(&tau, 1e-3);
                    reset.read_state(&mut q, &mut qd);
                    for l in (0..lanes).filter(|&l| !(k > 120 && l == 3)) {
                        let r = l * dof..(l + 1) * dof;
                        reset.reset_lane(l, &q[r.clone()], &qd[r]);
                    }
                    reset.step(&tau, 1e-3);
                    let (mut q2, mut qd2) = (vec![0.0; n], vec![0.0; n]);
                    kept.read_state(&mut q2, &mut qd2);
                    reset.read_state(&mut q, &mut qd);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    let what = format!(
                        "{} step {k}, groups of {group}, {substeps} substeps",
                        model.name
                    );
                    assert_eq!(bits(&q2), bits(&q), "{what}");
                    assert_eq!(bits(&qd2), bits(&qd), "{what}");
                    assert!(kept.joint_sin_cos(&mut sc));
                    for l in 0..lanes {
                        let lane_sc = &sc[2 * l * dof..2 * (l + 1) * dof];
                        if k >= 120 && l == 3 {
                            assert!(lane_sc.iter().all(|v| v.is_nan()), "{what}");
                            continue;
                        }
                        let lane_q = &q[l * dof..(l + 1) * dof];
                        for i in 0..dof {
                            let (s, c) = (lane_q[i] + kept.offsets[i]).sin_cos();
                            assert_eq!(lane_sc[2 * i].to_bits(), s.to_bits(), "{what}");
                            assert_eq!(lane_sc[2 * i + 1].to_bits(), c.to_bits(), "{what}");
                        }
                        // The controller's tool-path check from them: the tool point at q.
                        if let Some([p]) = chain.tool_points_from_sin_cos([lane_sc]) {
                            let [want] = chain.tool_points([lane_q]);
                            assert_eq!(p.map(f64::to_bits), want.map(f64::to_bits), "{what}");
                        }
                    }
                }
                assert!(q.iter().all(|v| v.is_finite() || v.is_nan()));
            }
        }
    }
}

//! Tests of plant variants in both engines: a lane given a variant gets the bits of a
//! plant built from its variant's arm (in every lane grouping and instruction set for the
//! rigid plant), `None` is the nominal plant again, bad variants are refused, the engines
//! agree on the paper's arm with a payload, and (ignored) the cost of variants.

use super::*;
use crate::variant::{from_wire, to_wire};
use cosim_bus::{LaneVariant, PlantStatus};
use cosim_model::variant::{Robust, Spread, Variant};

/// Earth's gravity, tilted off the base's z so that it pulls on every joint.
const GRAVITY: [f64; 3] = [0.3, -1.2, -9.81];

/// `k` variants of an arm of `dof` joints, every arm quantity drawn, in the wire's form.
fn variants(k: usize, seed: u64, dof: usize) -> Vec<LaneVariant> {
    Robust {
        variants: k,
        payload_mass: Some(Spread::Range([0.0, 2.0])),
        payload_com: Some(Spread::Range([-0.03, 0.03])),
        link_mass_scale: Some(Spread::Range([0.8, 1.2])),
        damping_scale: Some(Spread::Range([0.5, 1.5])),
        armature_scale: Some(Spread::Range([0.5, 2.0])),
        torque_limit_scale: Some(Spread::Range([0.5, 1.0])),
        ..Robust::default()
    }
    .draw(seed, dof)
    .iter()
    .enumerate()
    .map(|(i, v)| to_wire(v, i as u32))
    .collect()
}

/// Lane `l`'s torque at step `k`: a smooth swing of up to 1.2 of the model's limits (past
/// most variants' limits, so that clamping acts), biased upwards so that joints reach
/// their limits.
fn torque(model: &ArmModel, l: usize, k: usize, tau: &mut [f64]) {
    let t = k as f64 * 1e-3;
    for (i, j) in model.joints.iter().enumerate() {
        let phase = 0.7 * l as f64 + 1.3 * i as f64;
        tau[i] = j.torque_limit * (0.7 * (6.0 * t + phase).sin() + 0.5);
    }
}

/// Lane `l`'s start: joints 2, 3 and 5 near their top limits, moving.
fn start(l: usize) -> ([f64; 6], [f64; 6]) {
    let s = 0.05 * l as f64;
    (
        [0.1 + s, 0.6, 1.2 - s, 0.0, 1.3, -0.2 + s],
        [0.5, -0.2, 0.3 + s, 0.0, 1.0, -0.5],
    )
}

/// Steps every lane of `plant` (lanes set, variants set) from [`start`] under [`torque`]
/// for `steps` periods; returns every lane's final `q` and `qd` as bits, lane by lane, and
/// how many lane-steps ended with a joint on a limit.
fn run(
    plant: &mut dyn Plant,
    model: &ArmModel,
    lanes: usize,
    steps: usize,
) -> (Vec<Vec<u64>>, usize) {
    let n = model.dof();
    for l in 0..lanes {
        let (q0, qd0) = start(l);
        plant.reset_lane(l, &q0, &qd0);
    }
    let mut tau = vec![0.0; lanes * n];
    let (mut q, mut qd) = (vec![0.0; lanes * n], vec![0.0; lanes * n]);
    let mut at_limit = 0;
    for k in 0..steps {
        for l in 0..lanes {
            torque(model, l, k, &mut tau[l * n..(l + 1) * n]);
        }
        plant.step(&tau, 1e-3);
        plant.read_state(&mut q, &mut qd);
        for l in 0..lanes {
            // On a limit (the rigid plant), or within 1 mrad of it or past it (rapier's
            // stops are soft).
            let on = model.joints.iter().enumerate().any(|(i, j)| {
                let v = q[l * n + i];
                v <= j.range[0] + 1e-3 || v >= j.range[1] - 1e-3
            });
            at_limit += usize::from(on);
        }
    }
    let bits = (0..lanes)
        .map(|l| {
            q[l * n..(l + 1) * n]
                .iter()
                .chain(&qd[l * n..(l + 1) * n])
                .map(|v| v.to_bits())
                .collect()
        })
        .collect();
    (bits, at_limit)
}

/// Lane `l` alone: a one-lane plant of `arm` with no variants, under [`GRAVITY`], stepped
/// as lane `l` of [`run`].
fn alone_rigid(arm: ArmModel, model: &ArmModel, l: usize, steps: usize) -> Vec<u64> {
    let mut plant = RigidArm::new(
        arm,
        RigidOptions {
            gravity: GRAVITY,
            ..RigidOptions::default()
        },
    )
    .unwrap();
    one_lane_as(&mut plant, model, l, steps)
}

/// Steps lane 0 of the one-lane `plant` with the start and torques of lane `l` of [`run`].
fn one_lane_as(plant: &mut dyn Plant, model: &ArmModel, l: usize, steps: usize) -> Vec<u64> {
    let n = model.dof();
    plant.set_lanes(1).unwrap();
    let (q0, qd0) = start(l);
    plant.reset_lane(0, &q0, &qd0);
    let mut tau = vec![0.0; n];
    for k in 0..steps {
        torque(model, l, k, &mut tau);
        plant.step(&tau, 1e-3);
    }
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    plant.read_state(&mut q, &mut qd);
    q.iter().chain(&qd).map(|v| v.to_bits()).collect()
}

#[test]
fn rigid_variant_lanes_give_the_bits_of_a_plant_of_their_arm_in_every_grouping() {
    // Seven lanes, each its own variant: a full group of four and a short one (padded),
    // or three pairs and a lone lane, or one at a time; portable and AVX builds, for six
    // joints or any; gravity and the grouping set before or after the variants.
    let model = skewed_arm();
    let (lanes, steps) = (7, 300);
    let wire = variants(lanes, 3, 6);
    let arms: Vec<ArmModel> = wire.iter().map(|v| from_wire(v, 6).apply(&model)).collect();
    let alone: Vec<Vec<u64>> = (0..lanes)
        .map(|l| alone_rigid(arms[l].clone(), &model, l, steps))
        .collect();
    // The variants matter: lane 0 alone on the nominal arm moves otherwise.
    assert_ne!(alone_rigid(model.clone(), &model, 0, steps), alone[0]);
    for group in [1, 2, 4] {
        for avx in [false, true] {
            for six in [false, true] {
                for late in [false, true] {
                    let what = format!("groups of {group}, avx {avx}, six {six}, set late {late}");
                    let mut arm = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
                    if !six {
                        arm.rk4 = super::super::runge_kutta::rk4::<f64, 0>;
                    }
                    if !late {
                        arm.set_grouping(group, avx, six);
                        arm.set_gravity(GRAVITY).unwrap();
                    }
                    arm.set_lanes(lanes).unwrap();
                    arm.set_variants(Some(&wire)).unwrap();
                    if late {
                        arm.set_gravity(GRAVITY).unwrap();
                        arm.set_grouping(group, avx, six);
                    }
                    let (bits, at_limit) = run(&mut arm, &model, lanes, steps);
                    eprintln!(
                        "{what}: lane-steps at a limit: {at_limit} of {}",
                        lanes * steps
                    );
                    assert!(
                        at_limit > 100,
                        "{what}: the limits acted only {at_limit} times"
                    );
                    for l in 0..lanes {
                        assert_eq!(bits[l], alone[l], "{what}: lane {l}");
                    }
                }
            }
        }
    }
    // A lane's accelerations are its arm's.
    let mut arm = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
    arm.set_gravity(GRAVITY).unwrap();
    arm.set_lanes(lanes).unwrap();
    arm.set_variants(Some(&wire)).unwrap();
    let (q, qd) = start(2);
    let tau = [5.0, -3.0, 2.0, 0.5, -0.5, 0.2];
    let mut own = RigidArm::new(
        arms[2].clone(),
        RigidOptions {
            gravity: GRAVITY,
            ..RigidOptions::default()
        },
    )
    .unwrap();
    let bits = |v: Vec<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(arm.lane_accelerations(2, &q, &qd, &tau).unwrap()),
        bits(own.accelerations(&q, &qd, &tau).unwrap())
    );
    assert_ne!(
        bits(arm.lane_accelerations(2, &q, &qd, &tau).unwrap()),
        bits(arm.accelerations(&q, &qd, &tau).unwrap())
    );
    assert!(arm.lane_accelerations(lanes, &q, &qd, &tau).is_none());
}

#[test]
fn rigid_variants_none_is_the_nominal_plant_again() {
    let model = ArmModel::paper_6dof();
    let (lanes, steps) = (6, 200);
    let wire = variants(lanes, 11, 6);
    let nominal = |group| {
        let mut arm = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
        arm.set_grouping(group, true, true);
        arm.set_gravity(GRAVITY).unwrap();
        arm.set_lanes(lanes).unwrap();
        run(&mut arm, &model, lanes, steps).0
    };
    for group in [1, 2, 4] {
        let fresh = nominal(group);
        let mut arm = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
        arm.set_grouping(group, true, true);
        arm.set_gravity(GRAVITY).unwrap();
        arm.set_lanes(lanes).unwrap();
        arm.set_variants(Some(&wire)).unwrap();
        let with = run(&mut arm, &model, lanes, steps).0;
        assert_ne!(with, fresh);
        arm.set_variants(None).unwrap();
        assert_eq!(
            run(&mut arm, &model, lanes, steps).0,
            fresh,
            "groups of {group}"
        );
        // The same variants again, set twice (the second changes nothing), then a new
        // lane count: nominal.
        arm.set_variants(Some(&wire)).unwrap();
        arm.set_variants(Some(&wire)).unwrap();
        assert_eq!(
            run(&mut arm, &model, lanes, steps).0,
            with,
            "groups of {group}"
        );
        arm.set_lanes(lanes + 1).unwrap();
        arm.set_lanes(lanes).unwrap();
        assert_eq!(
            run(&mut arm, &model, lanes, steps).0,
            fresh,
            "groups of {group}"
        );
        // All-nominal variants are the nominal plant.
        arm.set_variants(Some(&vec![LaneVariant::nominal(); lanes]))
            .unwrap();
        assert_eq!(
            run(&mut arm, &model, lanes, steps).0,
            fresh,
            "groups of {group}"
        );
    }
}

#[test]
fn both_engines_refuse_variants_that_do_not_fit_and_keep_theirs() {
    let model = ArmModel::paper_6dof();
    let wire = variants(3, 5, 6);
    let mut bad = wire.clone();
    bad[1].mass_scale[2] = 0.0;
    let mut rigid = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
    let mut rapier = RapierArm::new(model.clone(), RapierOptions::default()).unwrap();
    for plant in [&mut rigid as &mut dyn Plant, &mut rapier] {
        assert!(plant.takes_variants());
        plant.set_lanes(3).unwrap();
        assert_eq!(
            plant.set_variants(Some(&wire[..2])),
            Err(PlantStatus::BadSpec)
        );
        assert_eq!(plant.set_variants(Some(&bad)), Err(PlantStatus::BadSpec));
        plant.set_variants(Some(&wire)).unwrap();
        assert_eq!(
            plant.set_variants(Some(&wire[..2])),
            Err(PlantStatus::BadSpec)
        );
        assert_eq!(plant.set_variants(Some(&bad)), Err(PlantStatus::BadSpec));
    }
    // Still the variants set last.
    let steps = 50;
    let mut fresh = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
    fresh.set_lanes(3).unwrap();
    fresh.set_variants(Some(&wire)).unwrap();
    assert_eq!(
        run(&mut rigid, &model, 3, steps).0,
        run(&mut fresh, &model, 3, steps).0
    );
    let mut fresh = RapierArm::new(model.clone(), RapierOptions::default()).unwrap();
    fresh.set_lanes(3).unwrap();
    fresh.set_variants(Some(&wire)).unwrap();
    assert_eq!(
        run(&mut rapier, &model, 3, steps).0,
        run(&mut fresh, &model, 3, steps).0
    );
}

#[test]
fn rapier_variant_lanes_give_the_bits_of_a_plant_of_their_arm() {
    let model = ArmModel::paper_6dof();
    let (lanes, steps) = (5, 300);
    let wire = variants(lanes, 3, 6);
    let options = RapierOptions {
        gravity: GRAVITY,
        ..RapierOptions::default()
    };
    let mut arm = RapierArm::new(model.clone(), options).unwrap();
    arm.set_lanes(lanes).unwrap();
    arm.set_variants(Some(&wire)).unwrap();
    let (bits, at_limit) = run(&mut arm, &model, lanes, steps);
    eprintln!(
        "rapier: lane-steps at a limit: {at_limit} of {}",
        lanes * steps
    );
    assert!(at_limit > 100, "the limits acted only {at_limit} times");
    for (l, v) in wire.iter().enumerate() {
        let mut own = RapierArm::new(from_wire(v, 6).apply(&model), options).unwrap();
        assert_eq!(bits[l], one_lane_as(&mut own, &model, l, steps), "lane {l}");
    }
    // None: the nominal plant again, bit for bit.
    let mut fresh = RapierArm::new(model.clone(), options).unwrap();
    fresh.set_lanes(lanes).unwrap();
    let nominal = run(&mut fresh, &model, lanes, steps).0;
    assert_ne!(nominal, bits);
    arm.set_variants(None).unwrap();
    assert_eq!(run(&mut arm, &model, lanes, steps).0, nominal);
    arm.set_variants(Some(&wire)).unwrap();
    assert_eq!(run(&mut arm, &model, lanes, steps).0, bits);
}

#[test]
fn rigid_and_rapier_agree_on_the_paper_arm_with_a_payload() {
    // Lane 0 nominal, lane 1 with 2 kg at the tool, under Earth's gravity, held by the PID
    // of the agreement tests away from the limits: the rigid plant at one substep against
    // rapier as it converges (as `rigid_agrees_with_rapier_as_rapier_converges` does
    // without variants or gravity).
    let model = ArmModel::paper_6dof();
    let gravity = [0.0, 0.0, -9.81];
    let mut payload = Variant::nominal(6);
    payload.payload_mass = 2.0;
    let wire = [LaneVariant::nominal(), to_wire(&payload, 1)];
    let q0 = [0.1, -0.3, 0.4, 0.0, 0.5, -0.2];
    let steps = 300;
    let run = |plant: &mut dyn Plant| -> Vec<Vec<f64>> {
        plant.set_gravity(gravity).unwrap();
        plant.set_lanes(2).unwrap();
        plant.set_variants(Some(&wire)).unwrap();
        let mut controls = [pid(&model), pid(&model)];
        for l in 0..2 {
            plant.reset_lane(l, &q0, &[0.0; 6]);
        }
        let (mut q, mut qd, mut tau) = ([0.0; 12], [0.0; 12], [0.0; 12]);
        let mut out = vec![Vec::new(), Vec::new()];
        for k in 0..steps {
            plant.read_state(&mut q, &mut qd);
            for (l, c) in controls.iter_mut().enumerate() {
                let r = l * 6..(l + 1) * 6;
                c(k, &q[r.clone()], &qd[r.clone()], &mut tau[r]);
            }
            plant.step(&tau, 1e-3);
            plant.read_state(&mut q, &mut qd);
            for (l, o) in out.iter_mut().enumerate() {
                o.extend_from_slice(&q[l * 6..(l + 1) * 6]);
            }
        }
        out
    };
    let rigid = run(&mut RigidArm::new(model.clone(), RigidOptions::default()).unwrap());
    // Away from the limits, and the payload matters.
    for traj in &rigid {
        for (k, q) in traj.chunks(6).enumerate() {
            for (v, j) in q.iter().zip(&model.joints) {
                assert!(j.range[0] < *v && *v < j.range[1], "step {k}: {q:?}");
            }
        }
    }
    let effect = max_diff(&rigid[0], &rigid[1]);
    assert!(
        effect > 1e-2,
        "the payload moves the arm by only {effect:e} rad"
    );
    let rapier_at = |substeps| {
        let options = RapierOptions {
            substeps,
            ..RapierOptions::default()
        };
        run(&mut RapierArm::new(model.clone(), options).unwrap())
    };
    let (coarse, fine) = (rapier_at(64), rapier_at(128));
    for l in 0..2 {
        let errs = [
            max_diff(&coarse[l], &rigid[l]),
            max_diff(&fine[l], &rigid[l]),
        ];
        let extrapolated: Vec<f64> = fine[l]
            .iter()
            .zip(&coarse[l])
            .map(|(f, c)| 2.0 * f - c)
            .collect();
        let limit_err = max_diff(&extrapolated, &rigid[l]);
        eprintln!(
            "lane {l} (payload {} kg), gravity: rapier vs rigid at 64, 128 substeps: {errs:?} rad; extrapolated: {limit_err:e} rad",
            from_wire(&wire[l], 6).payload_mass
        );
        assert!(errs[1] < errs[0] / 1.5, "lane {l}: {errs:?}");
        assert!(errs[0] < 1e-4, "lane {l}: {errs:?}");
        assert!(
            limit_err < 1e-7,
            "lane {l}: extrapolated rapier off by {limit_err:e}"
        );
    }
}

/// Every lane of 64 with its own variant against 64 nominal lanes, in one process, in
/// each grouping (AVX where the CPU has it), interleaved, under gravity, with the joint
/// limits on (the variants' trajectories differ, and so does how often the limit pass
/// factors a mass matrix) and off (the same work in every lane-step: the kernels' cost
/// alone), in release:
/// `cargo test --release -p cosim-plant --lib rigid_bench_variants -- --ignored --nocapture`.
#[test]
#[ignore]
fn rigid_bench_variants_against_nominal() {
    let model = ArmModel::paper_6dof();
    let lanes = 64;
    let wire = variants(lanes, 1, 6);
    let mut tau = vec![0.0; lanes * 6];
    for (k, t) in tau.iter_mut().enumerate() {
        *t = 5.0 * ((k as f64) * 0.37).sin();
    }
    let time = |group: usize, variants: bool, joint_limits: bool| {
        let options = RigidOptions {
            joint_limits,
            ..RigidOptions::default()
        };
        let mut arm = RigidArm::new(model.clone(), options).unwrap();
        arm.set_grouping(group, true, true);
        arm.set_gravity([0.0, 0.0, -9.81]).unwrap();
        arm.set_lanes(lanes).unwrap();
        arm.set_variants(variants.then_some(&wire[..])).unwrap();
        for l in 0..lanes {
            arm.reset_lane(l, &[0.1, -0.3, 0.4, 0.0, 0.5, -0.2], &[0.2; 6]);
        }
        let steps = 400;
        let t = std::time::Instant::now();
        for _ in 0..steps {
            arm.step(&tau, 1e-3);
        }
        let us = t.elapsed().as_secs_f64() * 1e6 / (steps * lanes) as f64;
        let (mut q, mut qd) = (vec![0.0; lanes * 6], vec![0.0; lanes * 6]);
        arm.read_state(&mut q, &mut qd);
        assert!(q.iter().all(|v| v.is_finite()));
        us
    };
    let mut ways = Vec::new();
    for limits in [true, false] {
        for group in [1, 2, 4] {
            for variants in [false, true] {
                ways.push((group, variants, limits));
            }
        }
    }
    let mut times = vec![Vec::new(); ways.len()];
    for _ in 0..15 {
        for (w, &(group, variants, limits)) in ways.iter().enumerate() {
            times[w].push(time(group, variants, limits));
        }
    }
    for t in &mut times {
        t.sort_by(f64::total_cmp);
    }
    for (w, &(group, variants, limits)) in ways.iter().enumerate() {
        // Each way with variants follows its nominal one.
        let nominal = &times[w & !1];
        eprintln!(
            "us per 6-DOF lane-step at {lanes} lanes, groups of {group}, limits {limits}, variants {variants}: median {:.3}, min {:.3} ({:.3} of nominal's median)",
            times[w][7],
            times[w][0],
            times[w][7] / nominal[7]
        );
    }
}

//! The rapier arm plant: physics against closed forms, lane independence, exact reset.
#![allow(clippy::unwrap_used)]

use cosim_model::model::ArmModel;
use cosim_plant::{Plant, RapierArm, RapierOptions};

fn run(
    arm: &mut RapierArm,
    lanes: usize,
    tau_of: impl Fn(usize, usize) -> f64,
    steps: usize,
) -> (Vec<f64>, Vec<f64>) {
    let dof = arm.dof();
    let mut q = vec![0.0; lanes * dof];
    let mut qd = vec![0.0; lanes * dof];
    let mut tau = vec![0.0; lanes * dof];
    for k in 0..steps {
        for (i, t) in tau.iter_mut().enumerate() {
            *t = tau_of(k, i);
        }
        arm.step(&tau, 1e-3);
    }
    arm.read_state(&mut q, &mut qd);
    (q, qd)
}

#[test]
fn single_joint_accelerates_at_tau_over_inertia() {
    let mut model = ArmModel::single_joint();
    model.joints[0].damping = 0.0;
    let j = model.joints[0].clone();
    let inertia = j.link.izz_about_origin() + j.armature;
    let mut arm = RapierArm::new(
        model,
        RapierOptions {
            joint_limits: false,
            ..Default::default()
        },
    )
    .unwrap();
    arm.set_lanes(1).unwrap();
    arm.reset_lane(0, &[0.0], &[0.0]);
    let tau = 0.5;
    let (_, qd) = run(&mut arm, 1, |_, _| tau, 1);
    let qdd = qd[0] / 1e-3;
    let expect = tau / inertia;
    assert!(
        ((qdd - expect) / expect).abs() < 1e-6,
        "qdd {qdd} vs tau/I {expect}"
    );
}

#[test]
fn damping_brakes_a_spinning_joint() {
    let model = ArmModel::single_joint();
    let j = model.joints[0].clone();
    let inertia = j.link.izz_about_origin() + j.armature;
    let mut arm = RapierArm::new(
        model,
        RapierOptions {
            joint_limits: false,
            ..Default::default()
        },
    )
    .unwrap();
    arm.set_lanes(1).unwrap();
    arm.reset_lane(0, &[0.0], &[1.0]);
    let (_, qd) = run(&mut arm, 1, |_, _| 0.0, 1000);
    // Implicit damping: qd_k = (1 + c dt / I)^-k; within 1e-3 of exp(-c t / I).
    let expect = (-j.damping * 1.0 / inertia).exp();
    assert!((qd[0] - expect).abs() < 1e-3, "{} vs {}", qd[0], expect);
    assert!(qd[0] < 1.0 && qd[0] > 0.0);
}

#[test]
fn lanes_are_bit_identical_whatever_their_number_and_position() {
    let tau = |k: usize, lane: usize| (k as f64 * 0.01 + lane as f64).sin() * 2.0;
    let model = ArmModel::single_joint();
    let mut alone = RapierArm::new(model.clone(), RapierOptions::default()).unwrap();
    alone.set_lanes(1).unwrap();
    alone.reset_lane(0, &[0.3], &[0.0]);
    let (qa, qda) = run(&mut alone, 1, |k, _| tau(k, 3), 500);

    let mut many = RapierArm::new(model, RapierOptions::default()).unwrap();
    many.set_lanes(7).unwrap();
    for l in 0..7 {
        many.reset_lane(l, &[if l == 3 { 0.3 } else { -0.1 * l as f64 }], &[0.0]);
    }
    let (qm, qdm) = run(&mut many, 7, tau, 500);
    assert_eq!(qa[0].to_bits(), qm[3].to_bits());
    assert_eq!(qda[0].to_bits(), qdm[3].to_bits());
}

#[test]
fn reset_is_exact() {
    let model = ArmModel::single_joint();
    let mut arm = RapierArm::new(model, RapierOptions::default()).unwrap();
    arm.set_lanes(2).unwrap();
    arm.reset_lane(0, &[0.2], &[0.1]);
    arm.reset_lane(1, &[0.2], &[0.1]);
    let first = run(&mut arm, 2, |k, _| (k as f64).cos(), 300);
    arm.set_lanes(2).unwrap();
    arm.reset_lane(0, &[0.2], &[0.1]);
    arm.reset_lane(1, &[0.2], &[0.1]);
    let second = run(&mut arm, 2, |k, _| (k as f64).cos(), 300);
    assert_eq!(first, second);
    assert_eq!(first.0[0].to_bits(), first.0[1].to_bits());
}

#[test]
fn a_non_finite_torque_poisons_only_its_lane() {
    let mut arm = RapierArm::new(ArmModel::single_joint(), RapierOptions::default()).unwrap();
    arm.set_lanes(2).unwrap();
    arm.reset_lane(0, &[0.0], &[0.0]);
    arm.reset_lane(1, &[0.0], &[0.0]);
    let (q, _) = run(
        &mut arm,
        2,
        |k, l| if l == 0 && k == 5 { f64::NAN } else { 1.0 },
        10,
    );
    assert!(q[0].is_nan());
    assert!(q[1].is_finite() && q[1] > 0.0);
}

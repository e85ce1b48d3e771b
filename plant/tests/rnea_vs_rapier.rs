//! Issue 3: the rapier plant and the RNEA inverse dynamics describe the same arm.
//!
//! - RNEA torques along a smooth reference, applied open-loop to the rapier plant of the
//!   paper arm, reproduce the reference (tolerances below, stated in ROBOTICS.md).
//! - Joint-1 acceleration of the 6-DOF arm under a known torque, the other joints held,
//!   is `tau / M_11` (RNEA mass matrix, armature included) to 1e-6 relative.

#![allow(clippy::unwrap_used)]

use cosim_model::dynamics::{InverseDynamics, RneaOptions};
use cosim_model::kinematics::Chain;
use cosim_model::model::ArmModel;
use cosim_model::torque_sizing::{feedforward, JointStats, PdGains};
use cosim_model::trajectory::{cartesian_circle, ramp, CircleSpec, RampSpec, Trajectory};
use cosim_plant::drive::drive;
use cosim_plant::{Plant, RapierArm, RapierOptions};

/// Open-loop tolerance on joint angles over the whole 10 s reference (rad).
const OPEN_LOOP_Q_TOL: f64 = 1e-3;
/// Open-loop tolerance on joint velocities (rad/s).
const OPEN_LOOP_QD_TOL: f64 = 3e-3;

fn open_loop(traj: &Trajectory) -> (Vec<f64>, f64) {
    let model = ArmModel::paper_6dof();
    let id = InverseDynamics::new(&model, RneaOptions::default()).unwrap();
    let ff = feedforward(&id, traj).unwrap();
    let mut arm = RapierArm::new(model, RapierOptions::default()).unwrap();
    let rec = drive(&mut arm, traj, &ff, None).unwrap();
    let n = traj.dof;
    let mut qd_err = 0.0f64;
    for k in 0..=traj.steps() {
        for j in 0..n {
            qd_err = qd_err.max((rec.qd[k * n + j] - traj.qd_at(k)[j]).abs());
        }
    }
    // The plant needed exactly the feed-forward (no feedback, nothing clamped).
    assert_eq!(rec.tau, ff);
    (rec.max_deviation, qd_err)
}

fn check(name: &str, traj: &Trajectory) {
    let (dev, qd_err) = open_loop(traj);
    let worst = dev.iter().copied().fold(0.0, f64::max);
    eprintln!("{name}: open-loop max |q - q_ref| per joint {:?} (worst {worst:.2e} rad), max |qd - qd_ref| {qd_err:.2e} rad/s", dev.iter().map(|v| format!("{v:.2e}")).collect::<Vec<_>>());
    assert!(
        worst < OPEN_LOOP_Q_TOL,
        "{name}: open-loop deviation {worst:e} rad"
    );
    assert!(
        qd_err < OPEN_LOOP_QD_TOL,
        "{name}: open-loop velocity error {qd_err:e} rad/s"
    );
}

#[test]
fn rnea_torques_open_loop_reproduce_the_cartesian_circle() {
    let chain = Chain::new(&ArmModel::paper_6dof()).unwrap();
    let traj = cartesian_circle(&chain, &CircleSpec::paper_default(), 1e-3).unwrap();
    check("cartesian circle", &traj);
}

#[test]
fn rnea_torques_open_loop_reproduce_the_joint_ramp() {
    let chain = Chain::new(&ArmModel::paper_6dof()).unwrap();
    let traj = ramp(&RampSpec::paper_default(&chain, 0.18, 10.0), 1e-3).unwrap();
    check("joint ramp", &traj);
}

#[test]
fn a_light_pd_keeps_the_plant_on_the_reference() {
    let model = ArmModel::paper_6dof();
    let chain = Chain::new(&model).unwrap();
    let traj = cartesian_circle(&chain, &CircleSpec::paper_default(), 1e-3).unwrap();
    let id = InverseDynamics::new(&model, RneaOptions::default()).unwrap();
    let ff = feedforward(&id, &traj).unwrap();
    let gains = PdGains::light(&id, traj.q_at(0), 10.0).unwrap();
    let mut arm = RapierArm::new(model, RapierOptions::default()).unwrap();
    let open = drive(&mut arm, &traj, &ff, None).unwrap();
    let closed = drive(&mut arm, &traj, &ff, Some(&gains)).unwrap();
    let worst = |d: &[f64]| d.iter().copied().fold(0.0, f64::max);
    assert!(worst(&closed.max_deviation) < worst(&open.max_deviation));
    // The feedback part stays small against the feed-forward.
    let n = traj.dof;
    let s_ff = JointStats::of_run(&ff, &closed.qd, n);
    let s_pd = JointStats::of_run(&closed.tau, &closed.qd, n);
    for j in 0..n {
        let rel = (s_pd[j].peak_torque - s_ff[j].peak_torque).abs() / s_ff[j].peak_torque;
        assert!(
            rel < 0.05,
            "joint {}: peak {} vs {}",
            j + 1,
            s_pd[j].peak_torque,
            s_ff[j].peak_torque
        );
    }
}

/// Joint 1 alone accelerated from rest at `q`, the others held: the torques RNEA gives for
/// `qdd = (a, 0, ..., 0)` hold them (`tau_j = M_j1 a`), and joint 1 must then accelerate at
/// `tau_1 / M_11`.
fn joint1_accel(q: &[f64]) {
    let mut model = ArmModel::paper_6dof();
    for j in &mut model.joints {
        // Rapier integrates damping implicitly; from rest it still scales the first step.
        j.damping = 0.0;
    }
    let id = InverseDynamics::new(&model, RneaOptions::default()).unwrap();
    let m = id.mass_matrix(q).unwrap();
    let i11 = m[0];
    let a = 1.5;
    let mut qdd = [0.0; 6];
    qdd[0] = a;
    let mut tau = [0.0; 6];
    id.torques(q, &[0.0; 6], &qdd, &mut tau).unwrap();
    assert!((tau[0] - i11 * a).abs() <= 1e-12 * tau[0].abs());
    let mut arm = RapierArm::new(
        model,
        RapierOptions {
            joint_limits: false,
            ..Default::default()
        },
    )
    .unwrap();
    arm.set_lanes(1).unwrap();
    arm.reset_lane(0, q, &[0.0; 6]);
    let dt = 1e-3;
    arm.step(&tau, dt);
    let (mut q1, mut qd1) = ([0.0; 6], [0.0; 6]);
    arm.read_state(&mut q1, &mut qd1);
    let qdd1 = qd1[0] / dt;
    let expect = tau[0] / i11;
    let rel = ((qdd1 - expect) / expect).abs();
    eprintln!("q {q:?}: I_11 = {i11:.6} kg m^2, qdd1 {qdd1:.12} vs tau/I {expect:.12}: rel {rel:.1e}; other joints' qdd {:.1e}", qd1[1..].iter().fold(0.0f64, |m, v| m.max(v.abs())) / dt);
    assert!(
        rel < 1e-6,
        "qdd1 {qdd1} vs tau1 / M11 {expect} (rel {rel:e})"
    );
    for (j, v) in qd1.iter().enumerate().skip(1) {
        assert!(
            (v / dt).abs() < 1e-6 * a,
            "joint {} not held: qdd {}",
            j + 1,
            v / dt
        );
    }
}

#[test]
fn six_dof_joint1_acceleration_is_tau_over_m11() {
    joint1_accel(&[0.0; 6]);
    let d = std::f64::consts::PI / 180.0;
    joint1_accel(&[0.3, -45.0 * d, 30.0 * d, 0.4, -60.0 * d, 0.7]);
    joint1_accel(
        &ArmModel::paper_6dof()
            .joints
            .iter()
            .map(|j| 0.5 * (j.range[0] + j.range[1]))
            .collect::<Vec<_>>(),
    );
}

/// The paper's arm with every D-H row written as the rigid transform it is
/// (`JointPlacement::Origin`, what a URDF no D-H row fits becomes).
fn paper_as_origins() -> ArmModel {
    let mut m = ArmModel::paper_6dof();
    for j in &mut m.joints {
        let f = j.placement.frame();
        j.placement = cosim_model::model::JointPlacement::Origin {
            xyz: [f.pos.x, f.pos.y, f.pos.z],
            rpy: f.rpy(),
        };
    }
    m
}

#[test]
fn origin_placements_give_the_same_fk_rnea_and_rapier_motion_as_dh_rows() {
    let (dh, org) = (ArmModel::paper_6dof(), paper_as_origins());
    let (cd, co) = (Chain::new(&dh).unwrap(), Chain::new(&org).unwrap());
    let (id, io) = (
        InverseDynamics::new(&dh, RneaOptions::default()).unwrap(),
        InverseDynamics::new(
            &org,
            RneaOptions {
                gravity: [0.0, 0.0, -9.81],
                ..RneaOptions::default()
            },
        )
        .unwrap(),
    );
    let id_g = InverseDynamics::new(
        &dh,
        RneaOptions {
            gravity: [0.0, 0.0, -9.81],
            ..RneaOptions::default()
        },
    )
    .unwrap();
    let io0 = InverseDynamics::new(&org, RneaOptions::default()).unwrap();
    let d = std::f64::consts::PI / 180.0;
    for q in [
        [0.0; 6],
        [0.3, -45.0 * d, 30.0 * d, 0.4, -60.0 * d, 0.7],
        [-1.0, 0.4, -0.9, 2.0, 1.1, -2.5],
    ] {
        let (fd, fo) = (cd.fk_frame(&q), co.fk_frame(&q));
        assert!((fd.pos - fo.pos).norm() < 1e-12 && (fd.rot - fo.rot).amax() < 1e-12);
        let (qd, qdd) = (
            [0.5, -0.3, 0.2, 1.0, -0.7, 0.4],
            [1.0, 0.5, -2.0, 3.0, 0.1, -1.0],
        );
        for (a, b) in [(&id, &io0), (&id_g, &io)] {
            let (mut ta, mut tb) = ([0.0; 6], [0.0; 6]);
            a.torques(&q, &qd, &qdd, &mut ta).unwrap();
            b.torques(&q, &qd, &qdd, &mut tb).unwrap();
            for j in 0..6 {
                assert!(
                    (ta[j] - tb[j]).abs() <= 1e-12 * (1.0 + ta[j].abs()),
                    "joint {j}: {} vs {}",
                    ta[j],
                    tb[j]
                );
            }
        }
    }
    // The rapier plant: the same open-loop drive, the same motion.
    let traj = cartesian_circle(&cd, &CircleSpec::paper_default(), 1e-3).unwrap();
    let ff = feedforward(&id, &traj).unwrap();
    let mut a = RapierArm::new(dh, RapierOptions::default()).unwrap();
    let mut b = RapierArm::new(org, RapierOptions::default()).unwrap();
    let (ra, rb) = (
        drive(&mut a, &traj, &ff, None).unwrap(),
        drive(&mut b, &traj, &ff, None).unwrap(),
    );
    let worst = ra
        .qd
        .iter()
        .zip(&rb.qd)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "joint speeds differ by up to {worst:e} rad/s");
}

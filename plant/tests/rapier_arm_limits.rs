//! Joint limits stay on with the tuned integration parameters (one solver iteration, no
//! stabilisation pass, CCD off; the one PGS iteration is what solves the limits: with
//! `num_internal_pgs_iterations = 0` this test fails): a joint pushed into its stop stays there.

#![allow(clippy::unwrap_used)]

use cosim_model::model::ArmModel;
use cosim_plant::{Plant, RapierArm, RapierOptions};

#[test]
fn a_joint_driven_into_its_limit_stops_there() {
    let model = ArmModel::paper_6dof();
    // Joint 3: range -80..80 deg; start near the upper stop, push up for 2 s.
    let upper = model.joints[2].range[1];
    let limit = model.joints[2].torque_limit;
    let mut arm = RapierArm::new(model.clone(), RapierOptions::default()).unwrap();
    arm.set_lanes(1).unwrap();
    let mut q0 = [0.0; 6];
    q0[2] = upper - 0.1;
    arm.reset_lane(0, &q0, &[0.0; 6]);
    let mut tau = [0.0; 6];
    tau[2] = 0.5 * limit;
    let (mut q, mut qd) = ([0.0; 6], [0.0; 6]);
    let mut highest = f64::NEG_INFINITY;
    for _ in 0..2000 {
        arm.step(&tau, 1e-3);
        arm.read_state(&mut q, &mut qd);
        highest = highest.max(q[2]);
    }
    assert!(
        highest < upper + 0.02,
        "joint 3 reached {highest} rad, limit {upper}"
    );
    assert!(
        (q[2] - upper).abs() < 0.02,
        "joint 3 rests at {} rad, limit {upper}",
        q[2]
    );

    // Without limits the same push goes far past the stop.
    let mut free = RapierArm::new(
        model,
        RapierOptions {
            joint_limits: false,
            ..Default::default()
        },
    )
    .unwrap();
    free.set_lanes(1).unwrap();
    free.reset_lane(0, &q0, &[0.0; 6]);
    for _ in 0..2000 {
        free.step(&tau, 1e-3);
    }
    free.read_state(&mut q, &mut qd);
    assert!(
        q[2] > upper + 0.5,
        "without limits joint 3 is at {} rad",
        q[2]
    );
}

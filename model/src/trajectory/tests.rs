//! Tests of the references: the circle's speed, limits and torque margins, the ramp's
//! profile and its CSV.

use super::*;
use crate::dynamics::{InverseDynamics, RneaOptions};
use crate::model::ArmModel;

/// Peak |τ| per joint along `traj` (accelerations by central differences of qd).
fn peak_torques(model: &ArmModel, traj: &Trajectory) -> Vec<f64> {
    let id = InverseDynamics::new(model, RneaOptions::default()).unwrap();
    let n = traj.dof;
    let mut peak = vec![0.0f64; n];
    let mut tau = vec![0.0; n];
    for k in 1..traj.steps() {
        let qdd: Vec<f64> = (0..n)
            .map(|i| (traj.qd_at(k + 1)[i] - traj.qd_at(k - 1)[i]) / (2.0 * traj.dt))
            .collect();
        id.torques(traj.q_at(k), traj.qd_at(k), &qdd, &mut tau)
            .unwrap();
        for i in 0..n {
            peak[i] = peak[i].max(tau[i].abs());
        }
    }
    peak
}

#[test]
fn circle_tracks_180_mm_per_s_within_limits_and_torque_margins() {
    let model = ArmModel::paper_6dof();
    let chain = Chain::new(&model).unwrap();
    let traj = cartesian_circle(&chain, &CircleSpec::paper_default(), 0.01).unwrap();
    assert_eq!(traj.steps(), 1000);
    for k in 0..=traj.steps() {
        assert!(chain.within_limits(traj.q_at(k)));
    }
    // Tool speed from J qd at cruise.
    let k = 600;
    let v = chain.jacobian(traj.q_at(k)) * nalgebra::DVector::from_column_slice(traj.qd_at(k));
    assert!(
        (v.rows(0, 3).norm() - 0.18).abs() < 1e-6 && v.rows(3, 3).norm() < 1e-6,
        "{v}"
    );
    // qd agrees with finite differences of q.
    let fd: Vec<f64> = (0..6)
        .map(|i| (traj.q_at(k + 1)[i] - traj.q_at(k - 1)[i]) / 0.02)
        .collect();
    assert!(
        fd.iter()
            .zip(traj.qd_at(k))
            .all(|(a, b)| (a - b).abs() < 1e-3),
        "{fd:?} vs {:?}",
        traj.qd_at(k)
    );
    let peak = peak_torques(&model, &traj);
    for (i, j) in model.joints.iter().enumerate() {
        assert!(
            peak[i] * 2.0 <= j.torque_limit,
            "joint {i}: peak {} vs limit {}",
            peak[i],
            j.torque_limit
        );
        let top = (0..=traj.steps())
            .map(|k| traj.qd_at(k)[i].abs())
            .fold(0.0, f64::max);
        assert!(top < j.speed_limit, "joint {i} speed {top}");
    }
}

#[test]
fn ramp_accelerates_then_holds_within_limits() {
    let model = ArmModel::paper_6dof();
    let chain = Chain::new(&model).unwrap();
    let spec = RampSpec::paper_default(&chain, 0.18, 10.0);
    let traj = ramp(&spec, 0.001).unwrap();
    assert_eq!(traj.steps(), 10_000);
    assert!(traj.qd_at(0).iter().all(|v| *v == 0.0));
    assert_eq!(traj.qd_at(5000), spec.cruise.as_slice());
    for k in [0, traj.steps()] {
        assert!(chain.within_limits(traj.q_at(k)));
    }
    let peak = peak_torques(&model, &traj);
    for (i, j) in model.joints.iter().enumerate() {
        assert!(
            peak[i] * 2.0 <= j.torque_limit,
            "joint {i}: peak {} vs limit {}",
            peak[i],
            j.torque_limit
        );
    }
    let mut buf = Vec::new();
    traj.write_csv(&mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.starts_with("t,q1,q2,q3,q4,q5,q6,qd1,"));
    assert_eq!(text.lines().count(), 10_002);
}

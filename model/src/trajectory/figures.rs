//! The figures ROBOTICS.md quotes of the references (an ignored test that prints them).

use super::*;
use crate::model::ArmModel;

#[test]
#[ignore = "prints the figures ROBOTICS.md quotes"]
fn print_figures() {
    let model = ArmModel::paper_6dof();
    let chain = Chain::new(&model).unwrap();
    let spec = CircleSpec::paper_default();
    let home = chain.fk_frame(&spec.home);
    println!("home tool pos {:?}\nrot {}", home.pos, home.rot);
    for j in &model.joints {
        println!(
            "{}: m {:.4} com {:?} I {:?} Izz_o {:.6e} arm {}",
            j.name,
            j.link.mass,
            j.link.com,
            j.link.inertia,
            j.link.izz_about_origin(),
            j.armature
        );
    }
    let id = crate::dynamics::InverseDynamics::new(&model, crate::dynamics::RneaOptions::default())
        .unwrap();
    for (name, traj) in [
        ("circle", cartesian_circle(&chain, &spec, 0.001).unwrap()),
        (
            "ramp",
            ramp(&RampSpec::paper_default(&chain, 0.18, 10.0), 0.001).unwrap(),
        ),
    ] {
        let n = 6;
        let mut peak = vec![0.0f64; n];
        let mut vmax = vec![0.0f64; n];
        let mut mmin = vec![f64::INFINITY; n];
        let mut tau = vec![0.0; n];
        for k in 1..traj.steps() {
            let qdd: Vec<f64> = (0..n)
                .map(|i| (traj.qd_at(k + 1)[i] - traj.qd_at(k - 1)[i]) / (2.0 * traj.dt))
                .collect();
            id.torques(traj.q_at(k), traj.qd_at(k), &qdd, &mut tau)
                .unwrap();
            let m = id.mass_matrix(traj.q_at(k)).unwrap();
            for i in 0..n {
                peak[i] = peak[i].max(tau[i].abs());
                vmax[i] = vmax[i].max(traj.qd_at(k)[i].abs());
                mmin[i] = mmin[i].min(m[i * n + i]);
            }
        }
        println!("{name}: peak tau {peak:.3?}\n  peak qd {vmax:.3?}\n  min M_ii {mmin:.4?}");
        if name == "ramp" {
            println!(
                "  cruise {:?}",
                RampSpec::paper_default(&chain, 0.18, 10.0).cruise
            );
        }
    }
}

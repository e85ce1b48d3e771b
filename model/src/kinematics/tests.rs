//! FK against hand-computed poses, Jacobian against finite differences, IK round trips.

use super::*;
use crate::model::ArmModel;
use nalgebra::{Matrix3, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::FRAC_PI_2;

fn paper() -> Chain {
    Chain::new(&ArmModel::paper_6dof()).unwrap()
}

fn close(a: &Frame, rot: Matrix3<f64>, pos: Vector3<f64>) {
    assert!((a.pos - pos).norm() < 1e-12, "pos {:?} vs {:?}", a.pos, pos);
    assert!((a.rot - rot).amax() < 1e-12, "rot {} vs {}", a.rot, rot);
}

#[test]
fn fk_at_zero_matches_the_hand_computed_pose() {
    // Eq. 2 at q = 0 with Table 1's numbers: x2 = x1, z2 = y1; the forearm points along
    // -z0 (z4 = -z0); z5 = +y0; z6 = -z0; the tool 85 mm further along z6.
    let f = paper().fk_frame(&[0.0; 6]);
    let rot = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    close(&f, rot, Vector3::new(0.46, 0.0, -0.435));
}

#[test]
fn fk_at_hand_computed_poses() {
    let c = paper();
    // Joint 1 by +90°: the whole pose turns about z0.
    let f = c.fk_frame(&[FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let rot = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
    close(&f, rot, Vector3::new(0.0, 0.46, -0.435));
    // Joint 2 by -90° (about z2 = y0): the upper arm points up (x2 = +z0), the elbow at
    // 0.36 m height, a3 = 100 mm points up, the forearm along +x0, the tool along +x0.
    let f = c.fk_frame(&[0.0, -FRAC_PI_2, 0.0, 0.0, 0.0, 0.0]);
    let rot = Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0);
    close(&f, rot, Vector3::new(0.06 + 0.35 + 0.085, 0.0, 0.4));
    // Joint 5 by +90° (about z5 = +y0 at the wrist centre (0.46, 0, -0.35)): the tool
    // turns from -z0 towards -x0... Rot_y(90°) maps -z to -x.
    let f = c.fk_frame(&[0.0, 0.0, 0.0, 0.0, FRAC_PI_2, 0.0]);
    assert!(
        (f.pos - Vector3::new(0.46 - 0.085, 0.0, -0.35)).norm() < 1e-12,
        "{:?}",
        f.pos
    );
}

#[test]
fn jacobian_matches_finite_differences_of_fk() {
    let c = paper();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..20 {
        let q: Vec<f64> = (0..6)
            .map(|i| rng.random_range(c.lower()[i]..c.upper()[i]))
            .collect();
        let j = c.jacobian(&q);
        let f0 = c.fk_frame(&q);
        let h = 1e-6;
        for i in 0..6 {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let (fp, fm) = (c.fk_frame(&qp), c.fk_frame(&qm));
            let v = (fp.pos - fm.pos) / (2.0 * h);
            let w = (rotation_log(&(fp.rot * f0.rot.transpose()))
                - rotation_log(&(fm.rot * f0.rot.transpose())))
                / (2.0 * h);
            let fd = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
            assert!(
                (j.column(i) - fd).amax() < 1e-7,
                "col {i}: {} vs {}",
                j.column(i),
                fd
            );
        }
    }
}

#[test]
fn rotation_log_is_accurate_near_zero_and_pi() {
    for angle in [
        0.0,
        1e-9,
        1e-3,
        1.0,
        3.0,
        std::f64::consts::PI - 1e-9,
        std::f64::consts::PI,
    ] {
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        let w = rotation_log(r.matrix());
        assert!(
            (w - axis * angle).norm() < 1e-8 || (angle > 3.0 && (w + axis * angle).norm() < 1e-8),
            "{angle}: {w}"
        );
    }
}

#[test]
fn ik_round_trips_random_poses_within_limits() {
    let c = paper();
    let ik = IkSolver::new(c.clone(), IkOptions::default());
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let seed = c.mid_range();
    for _ in 0..200 {
        let q: Vec<f64> = (0..6)
            .map(|i| rng.random_range(c.lower()[i]..c.upper()[i]))
            .collect();
        let target = c.fk(&q);
        let sol = ik.solve(&target, &seed).unwrap();
        assert!(c.within_limits(&sol.q), "{:?}", sol.q);
        let err = pose_error(&c.fk_frame(&sol.q), &Frame::from_isometry(&target));
        assert!(err.fixed_rows::<3>(0).norm() <= 1e-6 && err.fixed_rows::<3>(3).norm() <= 1e-6);
        assert!((sol.pos_err - err.fixed_rows::<3>(0).norm()).abs() < 1e-12);
    }
}

#[test]
fn each_search_alone_and_both_threads_solve() {
    let c = paper();
    let q = [0.5, -1.0, 0.3, -0.4, 0.8, 2.0];
    let target = c.fk(&q);
    for mode in [
        IkMode::Newton,
        IkMode::Optimizer,
        IkMode::Concurrent,
        IkMode::Interleaved,
    ] {
        let opts = IkOptions {
            mode,
            ..Default::default()
        };
        let sol = IkSolver::new(c.clone(), opts)
            .solve(&target, &c.mid_range())
            .unwrap();
        assert!(sol.pos_err <= 1e-6 && sol.rot_err <= 1e-6, "{mode:?}");
    }
}

#[test]
fn ik_is_deterministic_for_a_seed() {
    let c = paper();
    let target = c.fk(&[2.5, -2.5, 1.2, 2.0, -1.4, -4.0]);
    let opts = IkOptions {
        max_steps: 20_000,
        seed: 3,
        ..Default::default()
    };
    let a = IkSolver::new(c.clone(), opts)
        .solve(&target, &c.mid_range())
        .unwrap();
    let b = IkSolver::new(c.clone(), opts)
        .solve(&target, &c.mid_range())
        .unwrap();
    assert_eq!(a, b);
}

#[test]
fn ik_unreachable_is_a_typed_error() {
    let c = paper();
    let ik = IkSolver::new(c.clone(), IkOptions::default());
    let target = nalgebra::Isometry3::translation(2.0, 0.0, 0.0);
    assert!(matches!(
        ik.solve(&target, &c.mid_range()),
        Err(IkError::Unreachable { .. })
    ));
    // Within the reach bound but not reachable (beyond the stretched arm): the closed
    // form says so; the numeric solver runs out of budget and carries the closest point,
    // within the limits.
    let target = nalgebra::Isometry3::translation(0.0, 0.0, 0.88);
    assert!(matches!(
        ik.solve(&target, &c.mid_range()),
        Err(IkError::NoSolution)
    ));
    let opts = IkOptions {
        max_steps: 2_000,
        closed_form: false,
        ..Default::default()
    };
    match IkSolver::new(c.clone(), opts).solve(&target, &c.mid_range()) {
        Err(IkError::Timeout {
            best_q, pos_err, ..
        }) => {
            assert!(c.within_limits(&best_q) && pos_err > 1e-3);
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    assert!(matches!(
        ik.solve(&target, &[0.0; 5]),
        Err(IkError::BadInput { .. })
    ));
}

#[test]
fn ik_respects_limits_when_the_unlimited_answer_is_outside() {
    // Joint 5 at its -90° limit: reachable only with q5 on the boundary side.
    let c = paper();
    let q = [0.2, -0.9, 0.6, 0.1, -FRAC_PI_2 + 1e-3, 0.5];
    let target = c.fk(&q);
    let sol = IkSolver::new(c.clone(), IkOptions::default())
        .solve(&target, &[0.0; 6])
        .unwrap();
    assert!(c.within_limits(&sol.q));
}

#[test]
#[ignore = "diagnostic: prints the poses the benchmark finds hard"]
fn diagnose_hard_poses() {
    let c = paper();
    let ik = IkSolver::new(c.clone(), IkOptions::default());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let seed = c.mid_range();
    let all = std::time::Instant::now();
    let mut fails = 0;
    for k in 0..10_000 {
        let q: Vec<f64> = c
            .lower()
            .iter()
            .zip(c.upper())
            .map(|(l, u)| rng.random_range(*l..=*u))
            .collect();
        let t = std::time::Instant::now();
        let r = ik.solve(&c.fk(&q), &seed);
        let us = t.elapsed().as_micros();
        if us > 1000 || r.is_err() {
            let deg: Vec<String> = q.iter().map(|v| format!("{:.1}", v.to_degrees())).collect();
            fails += usize::from(r.is_err());
            println!(
                "{k}: {us} us q_deg=[{}] {:?}",
                deg.join(", "),
                r.as_ref()
                    .map(|s| (s.iterations, s.restarts))
                    .map_err(|e| e.to_string())
            );
        }
    }
    println!(
        "mean {:.1} us, {fails} failures",
        all.elapsed().as_secs_f64() * 1e6 / 1e4
    );
}

/// The pose error of `q` against the target rows as given, from FK alone (none of the
/// solver's bookkeeping).
fn true_errors(c: &Chain, q: &[f64], rows: &[[f64; 4]; 4]) -> (f64, f64) {
    let f = c.fk_frame(q);
    let rot = Matrix3::from_fn(|r, k| rows[r][k]);
    let pos = Vector3::new(rows[0][3], rows[1][3], rows[2][3]);
    let dr = rotation_log(&(rot * f.rot.transpose()));
    ((pos - f.pos).norm(), dr.norm())
}

#[test]
fn ik_answers_the_target_it_was_given_at_the_home_pose_and_near_half_turns() {
    let c = paper();
    let ik = IkSolver::new(c.clone(), IkOptions::default());
    // The home pose (q = 0, tool rotation diag(1, -1, -1)) and random poses.
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let mut poses = vec![vec![0.0; 6]];
    poses.extend((0..300).map(|_| {
        (0..6)
            .map(|i| rng.random_range(c.lower()[i]..c.upper()[i]))
            .collect::<Vec<f64>>()
    }));
    for q in &poses {
        let rows = c.fk_frame(q).to_rows(1.0);
        let target = Frame::from_rows(&rows, 1.0).unwrap();
        // An exact rotation is used as given.
        assert_eq!(target.to_rows(1.0), rows, "{q:?}");
        let sol = ik.solve_frame(&target, &c.mid_range()).unwrap();
        let (p, r) = true_errors(&c, &sol.q, &rows);
        assert!(
            p <= 1e-6 && r <= 1e-6,
            "{q:?}: true errors {p:e} m, {r:e} rad"
        );
        assert!((sol.pos_err - p).abs() < 1e-12 && (sol.rot_err - r).abs() < 1e-12);
    }
    // Rotations within 1e-3 rad of a half turn, printed to 9 digits (not orthonormal to
    // rounding any more): the target is their nearest rotation, within 1e-8 of the rows.
    for _ in 0..200 {
        let axis = nalgebra::Unit::new_normalize(Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ));
        let angle = std::f64::consts::PI - rng.random_range(0.0..1e-3);
        let rot = nalgebra::Rotation3::from_axis_angle(&axis, angle).into_inner();
        let mut rows = [
            [0.0, 0.0, 0.0, 0.0],
            [0.0; 4],
            [0.0; 4],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for r in 0..3 {
            for k in 0..3 {
                rows[r][k] = (rot[(r, k)] * 1e9).round() * 1e-9;
            }
        }
        let f = Frame::from_rows(&rows, 1.0).unwrap();
        assert!((f.rot.transpose() * f.rot - Matrix3::identity()).amax() < 1e-14);
        assert!((f.rot - rot).amax() < 1e-8, "{}", (f.rot - rot).amax());
    }
}

#[test]
fn ik_answers_do_not_depend_on_the_clock() {
    // The default budget is steps, not time: the same poses give the same answers,
    // whatever else the machine does meanwhile (two threads solve the same list).
    let c = paper();
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let targets: Vec<_> = (0..100)
        .map(|_| {
            let q: Vec<f64> = (0..6)
                .map(|i| rng.random_range(c.lower()[i]..c.upper()[i]))
                .collect();
            c.fk(&q)
        })
        .collect();
    let solve_all = || {
        let ik = IkSolver::new(c.clone(), IkOptions::default());
        targets
            .iter()
            .map(|t| ik.solve(t, &c.mid_range()).map(|s| s.q))
            .collect::<Vec<_>>()
    };
    let quiet = solve_all();
    let busy = std::thread::scope(|s| {
        let hogs: Vec<_> = (0..3)
            .map(|_| s.spawn(|| (0..3).map(|_| solve_all().len()).sum::<usize>()))
            .collect();
        let answers = solve_all();
        for h in hogs {
            let _ = h.join();
        }
        answers
    });
    assert_eq!(quiet, busy);
    assert!(quiet.iter().all(|r| r.is_ok()));
}

/// The distance between two angles up to whole turns.
fn wrapped(a: f64, b: f64) -> f64 {
    let x = (a - b).rem_euclid(std::f64::consts::TAU);
    x.min(std::f64::consts::TAU - x)
}

fn random_q(c: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..c.dof())
        .map(|i| rng.random_range(c.lower()[i]..c.upper()[i]))
        .collect()
}

#[test]
fn the_paper_arm_has_a_closed_form_and_a_five_joint_chain_has_none() {
    assert!(ClosedForm::new(&paper()).is_some());
    let mut m = ArmModel::paper_6dof();
    m.joints.truncate(5);
    let five = Chain::new(&m).unwrap();
    assert!(ClosedForm::new(&five).is_none());
    assert!(why_no_closed_form(&five).unwrap().contains("5 joints"));
    let ik = IkSolver::new(five.clone(), IkOptions::default());
    assert!(!ik.uses_closed_form());
    assert!(matches!(
        ik.solve_all(&five.fk_frame(&[0.0; 5]), &five.mid_range()),
        Err(IkError::NoClosedForm { .. })
    ));
}

#[test]
fn every_closed_form_branch_reaches_the_target_and_the_given_pose_is_among_them() {
    let c = paper();
    let ik = IkSolver::new(c.clone(), IkOptions::default());
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let mut poses: Vec<Vec<f64>> = (0..500).map(|_| random_q(&c, &mut rng)).collect();
    // Singular poses: the home pose, the wrist straight (q5 = 0), and q5 = 0 elsewhere.
    poses.push(vec![0.0; 6]);
    poses.push(vec![0.4, -0.9, 0.6, 0.3, 0.0, -1.2]);
    for q in &poses {
        let rows = c.fk_frame(q).to_rows(1.0);
        let target = Frame::from_rows(&rows, 1.0).unwrap();
        let all = ik.solve_all(&target, &c.mid_range()).unwrap();
        assert!(
            !all.is_empty() && all.len() <= 8,
            "{q:?}: {} branches",
            all.len()
        );
        for s in &all {
            let (p, r) = true_errors(&c, &s.q, &rows);
            assert!(
                p <= 1e-6 && r <= 1e-6,
                "{q:?} -> {:?}: {p:e} m, {r:e} rad",
                s.q
            );
            assert!(c.within_limits(&s.q));
        }
        // Nearest the seed first.
        let d = |s: &IkSolution| -> f64 {
            s.q.iter()
                .zip(c.mid_range())
                .map(|(a, b)| (a - b).powi(2))
                .sum()
        };
        assert!(all.windows(2).all(|w| d(&w[0]) <= d(&w[1])));
        // The pose the target came from is one of the branches (up to whole turns),
        // unless it is singular (a free angle makes any split of it a solution).
        if q[4].abs() > 1e-3 {
            assert!(
                all.iter()
                    .any(|s| s.q.iter().zip(q).all(|(a, b)| wrapped(*a, *b) < 1e-6)),
                "{q:?} not among {:?}",
                all.iter().map(|s| &s.q).collect::<Vec<_>>()
            );
        }
        // The default answer is the nearest branch, found by the closed form.
        let one = ik.solve_frame(&target, &c.mid_range()).unwrap();
        assert_eq!(one.q, all[0].q);
    }
}

#[test]
fn every_numeric_solution_is_a_closed_form_branch() {
    let c = paper();
    let numeric = IkSolver::new(
        c.clone(),
        IkOptions {
            closed_form: false,
            ..IkOptions::default()
        },
    );
    let closed = IkSolver::new(c.clone(), IkOptions::default());
    let mut rng = ChaCha8Rng::seed_from_u64(43);
    for _ in 0..200 {
        let q = random_q(&c, &mut rng);
        let target = c.fk_frame(&q);
        let seed = random_q(&c, &mut rng);
        let n = numeric.solve_frame(&target, &seed).unwrap();
        let all = closed.solve_all(&target, &seed).unwrap();
        // Numeric answers meet the tolerance only, so they agree with a branch to about
        // the tolerance over the arm's sensitivity, up to whole turns of a joint.
        let gap = |x: &[f64], y: &[f64]| {
            x.iter()
                .zip(y)
                .map(|(a, b)| wrapped(*a, *b))
                .fold(0.0, f64::max)
        };
        let (k, near) = all
            .iter()
            .enumerate()
            .map(|(k, s)| (k, gap(&s.q, &n.q)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        // Near a singularity (two branches within 1e-2 of each other) the tolerance
        // allows a larger spread in the joints: then the numeric answer must still be
        // nearer its branch than the branches are to each other.
        let apart = all
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .map(|(_, s)| gap(&s.q, &all[k].q))
            .fold(f64::INFINITY, f64::min);
        assert!(
            near < 1e-4 || (apart < 1e-2 && near < apart),
            "numeric {:?} not among {:?}",
            n.q,
            all.iter().map(|s| &s.q).collect::<Vec<_>>()
        );
    }
}

#[test]
fn the_closed_form_reports_an_out_of_reach_pose_as_no_branch() {
    let c = paper();
    let ik = IkSolver::new(c.clone(), IkOptions::default());
    // Inside the reach bound but beyond the stretched arm.
    let target = Frame::from_isometry(&nalgebra::Isometry3::translation(0.0, 0.0, 0.88));
    assert!(ik.solve_all(&target, &c.mid_range()).unwrap().is_empty());
}

#[test]
fn the_closed_form_handles_the_wrist_centre_on_joint_1s_axis() {
    // With the wrist centre on axis 1, q1 is free (it takes the seed's value); every
    // branch returned must still reach the target.
    let c = paper();
    let ik = IkSolver::new(c.clone(), IkOptions::default());
    let mut frames = [Frame::identity(); 6];
    let g0 = c.fk_all(&[0.0; 6], &mut frames);
    let w_tool = g0.inverse().rot * (frames[5].pos - g0.pos);
    let mut rng = ChaCha8Rng::seed_from_u64(47);
    let mut answered = 0;
    for z in [-0.4, -0.3, -0.2, 0.1, 0.2, 0.3] {
        for _ in 0..20 {
            let axis = nalgebra::Unit::new_normalize(Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ));
            let rot = nalgebra::Rotation3::from_axis_angle(&axis, rng.random_range(0.0..3.0));
            let rot = rot.into_inner();
            let target = Frame {
                rot,
                pos: Vector3::new(0.0, 0.0, z) - rot * w_tool,
            };
            let seed = random_q(&c, &mut rng);
            let all = ik.solve_all(&target, &seed).unwrap();
            answered += usize::from(!all.is_empty());
            let rows = target.to_rows(1.0);
            for s in &all {
                let (p, r) = true_errors(&c, &s.q, &rows);
                assert!(
                    p <= 1e-6 && r <= 1e-6,
                    "z {z}: {:?}: {p:e} m, {r:e} rad",
                    s.q
                );
                // q1 is free: it is the seed's (wrapped into its range).
                assert!((s.q[0] - seed[0]).abs() < 1e-9, "{} vs {}", s.q[0], seed[0]);
            }
        }
    }
    assert!(
        answered > 10,
        "only {answered} of 120 targets on axis 1 were answered"
    );
}

#[test]
fn the_chain_survives_its_wire_form_bit_for_bit() {
    let urdf = include_str!("../../../plant/tests/data/industrial_6r.urdf");
    let mut models: Vec<crate::model::ArmModel> = crate::model::BuiltinArm::all()
        .iter()
        .map(|a| a.model())
        .collect();
    let tip = crate::urdf::UrdfImport {
        tip_link: Some("tool0".into()),
        ..Default::default()
    };
    models.push(crate::urdf::from_urdf_str(urdf, &tip).unwrap());
    for model in models {
        let chain = Chain::new(&model).unwrap();
        let wire = chain.to_wire();
        assert_eq!(wire.len(), super::wire_len(chain.dof()));
        let back = Chain::from_wire(&wire).unwrap();
        for k in 0..20 {
            let q: Vec<f64> = (0..chain.dof())
                .map(|j| 0.37 * (k as f64) - 0.21 * j as f64)
                .collect();
            assert_eq!(back.fk_frame(&q), chain.fk_frame(&q));
        }
    }
    let good = Chain::new(&crate::model::ArmModel::paper_6dof())
        .unwrap()
        .to_wire();
    for (bad, why) in [
        (vec![], "empty"),
        (vec![0.0], "0 joints"),
        (vec![17.0], "17 joints"),
        (vec![2.5], "2.5 joints"),
        (good[..good.len() - 1].to_vec(), "not 91"),
        (
            {
                let mut v = good.clone();
                v[1] = 7.0;
                v
            },
            "kind 7",
        ),
        (
            {
                let mut v = good.clone();
                v[3] = f64::NAN;
                v
            },
            "non-finite",
        ),
    ] {
        let e = Chain::from_wire(&bad).unwrap_err();
        assert!(e.contains(why), "{why}: {e}");
    }
}

/// The tool point of several lanes at once is `fk_frame`'s, bit for bit, on the paper's
/// arm and the single joint, at random angles (small and large).
#[test]
fn tool_points_of_lanes_are_fk_frame_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let arms = [ArmModel::paper_6dof(), ArmModel::single_joint()];
    for arm in &arms {
        let chain = Chain::new(arm).unwrap();
        let n = chain.dof();
        for _ in 0..500 {
            let qs: [Vec<f64>; 4] = std::array::from_fn(|l| {
                (0..n)
                    .map(|_| rng.random_range(-4.0..4.0) * (1.0 + 10.0 * l as f64))
                    .collect()
            });
            let got = chain.tool_points([&qs[0][..], &qs[1], &qs[2], &qs[3]]);
            for (l, q) in qs.iter().enumerate() {
                let want = chain.fk_frame(q).pos;
                for r in 0..3 {
                    assert_eq!(got[l][r].to_bits(), want[r].to_bits(), "lane {l} q={q:?}");
                }
            }
        }
    }
}

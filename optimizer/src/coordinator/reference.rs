//! The reference trajectory of a study, sampled at the control period.

use super::config::{ReferenceConfig, ReferenceKind, StudyConfig};
use cosim_bus::Reference;
use cosim_model::kinematics::Chain;
use cosim_model::model::ArmModel;
use cosim_model::trajectory::{builtin, cartesian_circle, BuiltinPath, CircleSpec, Trajectory};

/// Minimum-jerk position and velocity of a move by `a` over `tm`, at time `t`.
fn quintic(a: f64, tm: f64, t: f64) -> (f64, f64) {
    if t >= tm {
        return (a, 0.0);
    }
    let s = t / tm;
    let pos = a * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5));
    let vel = a / tm * (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4));
    (pos, vel)
}

/// Where a quintic move starts, every joint (rad): the plant starts at the reference's
/// first sample.
pub(crate) const QUINTIC_START: f64 = 0.0;

/// A joint's quintic move (rad) when `study.reference.amplitude` gives none, before it is
/// fitted into the joint's range.
pub(crate) const DEFAULT_AMPLITUDE: f64 = 1.0;

/// The share of a joint's range, on either side of [`QUINTIC_START`], that a derived move
/// may cover.
pub(crate) const DERIVED_SHARE: f64 = 0.9;

/// The quintic move of each joint of `arm` (rad): `reference.amplitude`'s, one value for
/// every joint or one per joint, or, when it is empty (the default), derived per joint:
/// 1 rad clamped into 0.9 of the joint's range on either side of the start (0, where the
/// plant starts). A joint of range ±π keeps 1 rad exactly; joint 2 of the paper's arm
/// (-160..45 deg) moves by 0.9 x 45 deg.
pub fn quintic_amplitudes(reference: &ReferenceConfig, arm: &ArmModel) -> Vec<f64> {
    let given = &reference.amplitude;
    arm.joints
        .iter()
        .enumerate()
        .map(|(j, joint)| match given.get(j).or(given.last()) {
            Some(&a) => a,
            None => {
                let [lo, hi] = joint.range;
                DEFAULT_AMPLITUDE
                    .min(DERIVED_SHARE * (hi - QUINTIC_START))
                    .max(DERIVED_SHARE * (lo - QUINTIC_START))
            }
        })
        .collect()
}

/// The study's reference for `arm`, tagged `tag`, with the arm's kinematics for the
/// controller's tool measures.
pub fn build_reference(study: &StudyConfig, arm: &ArmModel, tag: u64) -> Result<Reference, String> {
    let mut reference = reference_samples(study, arm, tag)?;
    reference.kinematics = Chain::new(arm).map_err(|e| e.to_string())?.to_wire();
    Ok(reference)
}

/// The study's reference samples for `arm` (no kinematics yet).
fn reference_samples(study: &StudyConfig, arm: &ArmModel, tag: u64) -> Result<Reference, String> {
    let dof = arm.dof();
    let from_trajectory = |t: Trajectory| -> Result<Reference, String> {
        let steps = study.steps();
        if t.steps() < steps {
            return Err(format!(
                "the trajectory has {} steps, the episode {steps}",
                t.steps()
            ));
        }
        let mut data = Vec::with_capacity((steps + 1) * dof * 2);
        for k in 0..=steps {
            data.extend_from_slice(t.q_at(k));
            data.extend_from_slice(t.qd_at(k));
        }
        Ok(Reference {
            tag,
            dt: study.dt,
            steps,
            dof,
            data,
            kinematics: Vec::new(),
        })
    };
    let speed = study.reference.speed_mm_s / 1000.0;
    let path = match study.reference.kind {
        ReferenceKind::Quintic => return Ok(quintic_reference(study, arm, tag)),
        ReferenceKind::Cartesian => BuiltinPath::Cartesian,
        ReferenceKind::Ramp => BuiltinPath::Ramp,
    };
    let chain = Chain::new(arm).map_err(|e| e.to_string())?;
    let r = &study.reference;
    if path == BuiltinPath::Cartesian && (r.home_deg.is_some() || r.radius_mm.is_some()) {
        let derived = CircleSpec::for_chain(&chain);
        let home = match (&r.home_deg, &derived) {
            (Some(h), _) => h.iter().map(|d| d.to_radians()).collect(),
            (None, Some(d)) => d.home.clone(),
            (None, None) => {
                return Err("study.reference: no home pose of this arm has a reachable circle; give study.reference.home_deg".into())
            }
        };
        let spec = CircleSpec {
            home,
            radius: r.radius_mm.map_or_else(
                || derived.as_ref().map_or(0.1, |d| d.radius),
                |mm| mm / 1000.0,
            ),
            speed,
            duration: study.duration,
            ..CircleSpec::paper_default()
        };
        let t = cartesian_circle(&chain, &spec, study.dt)
            .map_err(|e| format!("study.reference: {e}"))?;
        return from_trajectory(t);
    }
    let t = builtin(&chain, path, speed, study.duration, study.dt)
        .map_err(|e| format!("study.reference: {e}"))?;
    from_trajectory(t)
}

/// The quintic reference of `study` on `arm`: per joint a move from [`QUINTIC_START`] by
/// its [`quintic_amplitudes`] over `move_time`, then hold.
fn quintic_reference(study: &StudyConfig, arm: &ArmModel, tag: u64) -> Reference {
    let steps = study.steps();
    let dof = arm.dof();
    let amplitudes = quintic_amplitudes(&study.reference, arm);
    let mut data = Vec::with_capacity((steps + 1) * dof * 2);
    for k in 0..=steps {
        let t = k as f64 * study.dt;
        let samples: Vec<(f64, f64)> = amplitudes
            .iter()
            .map(|&a| quintic(a, study.reference.move_time, t))
            .collect();
        data.extend(samples.iter().map(|s| s.0));
        data.extend(samples.iter().map(|s| s.1));
    }
    Reference {
        tag,
        dt: study.dt,
        steps,
        dof,
        data,
        kinematics: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_starts_and_ends_at_rest() {
        assert_eq!(quintic(2.0, 1.0, 0.0), (0.0, 0.0));
        assert_eq!(quintic(2.0, 1.0, 1.5), (2.0, 0.0));
        let (p, v) = quintic(2.0, 1.0, 0.5);
        assert!((p - 1.0).abs() < 1e-12 && (v - 3.75).abs() < 1e-12);
    }

    /// Every built-in arm (from the enum) passes the config's checks and gets its reference
    /// with the default quintic move: each joint's move within 0.9 of its range, 1 rad
    /// wherever that fits; an explicit 1 rad that leaves a range is refused by name.
    #[test]
    fn every_builtin_arm_takes_the_default_reference() {
        use crate::coordinator::RunConfig;
        use cosim_model::model::BuiltinArm;
        for &arm in BuiltinArm::all() {
            let mut config = RunConfig::default();
            config.study.arm = arm;
            assert_eq!(config.study.reference.kind, ReferenceKind::Quintic);
            assert!(config.study.reference.amplitude.is_empty());
            config
                .validate()
                .unwrap_or_else(|e| panic!("{arm:?}: the defaults are refused: {e}"));
            let model = arm.model();
            let reference = build_reference(&config.study, &model, 1)
                .unwrap_or_else(|e| panic!("{arm:?}: {e}"));
            reference.validate().unwrap();
            let amplitudes = quintic_amplitudes(&config.study.reference, &model);
            let end = reference.q(reference.steps);
            for (j, joint) in model.joints.iter().enumerate() {
                let [lo, hi] = joint.range;
                let a = amplitudes[j];
                assert_eq!(end[j].to_bits(), a.to_bits(), "{arm:?} joint {j}");
                assert!(
                    a >= DERIVED_SHARE * lo && a <= DERIVED_SHARE * hi,
                    "{arm:?} joint {j}: {a} rad outside 0.9 of [{lo}, {hi}]"
                );
                if DEFAULT_AMPLITUDE <= DERIVED_SHARE * hi {
                    assert_eq!(
                        a.to_bits(),
                        DEFAULT_AMPLITUDE.to_bits(),
                        "{arm:?} joint {j}"
                    );
                }
            }
            // The single-joint preset on this arm as well (it gives no amplitude).
            let mut preset = RunConfig::preset("single-joint").unwrap();
            preset.study.arm = arm;
            preset
                .validate()
                .unwrap_or_else(|e| panic!("{arm:?}: the single-joint preset is refused: {e}"));
            // An explicit 1 rad for every joint: refused where it leaves a joint's range.
            config.study.reference.amplitude = vec![1.0];
            let leaves = model.joints.iter().position(|j| j.range[1] < 1.0);
            match (config.validate(), leaves) {
                (Ok(()), None) => {}
                (Err(e), Some(j)) => {
                    assert_eq!(e.field, format!("study.reference.amplitude[{j}]"));
                    let joint = &model.joints[j];
                    for part in [
                        "a move by 1 rad from 0".to_string(),
                        format!("joint `{}`", joint.name),
                        format!(
                            "[{:.1}, {:.1}] deg",
                            joint.range[0].to_degrees(),
                            joint.range[1].to_degrees()
                        ),
                    ] {
                        assert!(e.reason.contains(&part), "{arm:?}: {e} lacks {part}");
                    }
                }
                (r, leaves) => panic!("{arm:?}: explicit 1 rad gives {r:?}, joint {leaves:?}"),
            }
        }
    }

    /// The single-joint arm's derived move is the old default, 1 rad, bit for bit: its
    /// reference is that of an explicit `amplitude = [1.0]`.
    #[test]
    fn the_single_joint_default_is_the_old_explicit_one_bit_for_bit() {
        let arm = ArmModel::single_joint();
        let derived = StudyConfig::default();
        let mut explicit = StudyConfig::default();
        explicit.reference.amplitude = vec![1.0];
        let a = build_reference(&derived, &arm, 3).unwrap();
        let b = build_reference(&explicit, &arm, 3).unwrap();
        assert_eq!(a.data.len(), b.data.len());
        assert!(a
            .data
            .iter()
            .zip(&b.data)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }

    #[test]
    fn reference_has_every_sample() {
        let r = build_reference(&StudyConfig::default(), &ArmModel::single_joint(), 9).unwrap();
        r.validate().unwrap();
        assert_eq!(r.steps, 2000);
        assert!((r.q(2000)[0] - 1.0).abs() < 1e-12);
    }
}

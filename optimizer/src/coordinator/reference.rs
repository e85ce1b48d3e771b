//! The reference trajectory of a study, sampled at the control period.

use super::config::{ReferenceKind, StudyConfig};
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
        ReferenceKind::Quintic => return Ok(quintic_reference(study, dof, tag)),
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

fn quintic_reference(study: &StudyConfig, dof: usize, tag: u64) -> Reference {
    let steps = study.steps();
    let amp = |j: usize| {
        study
            .reference
            .amplitude
            .get(j)
            .or(study.reference.amplitude.last())
            .copied()
            .unwrap_or(0.0)
    };
    let mut data = Vec::with_capacity((steps + 1) * dof * 2);
    for k in 0..=steps {
        let t = k as f64 * study.dt;
        let samples: Vec<(f64, f64)> = (0..dof)
            .map(|j| quintic(amp(j), study.reference.move_time, t))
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

    #[test]
    fn reference_has_every_sample() {
        let r = build_reference(&StudyConfig::default(), &ArmModel::single_joint(), 9).unwrap();
        r.validate().unwrap();
        assert_eq!(r.steps, 2000);
        assert!((r.q(2000)[0] - 1.0).abs() < 1e-12);
    }
}

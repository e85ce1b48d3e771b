//! Inverse dynamics by the recursive Newton-Euler algorithm (Craig, "Introduction to
//! Robotics", §6.5, modified D-H frames) on an [`ArmModel`]'s inertial data: the joint
//! torques that produce accelerations `qdd` at `(q, qd)`.
//!
//! `τ_i = n_i · z_i + armature_i · qdd_i + damping_i · qd_i` — the last two terms are options
//! ([`RneaOptions`]), as is gravity (none by default: §3.1 ignores it). Which gravity a
//! simulation of an arm takes when none is given is [`effective_gravity`]'s to say.
//!
//! ```
//! use cosim_model::dynamics::{InverseDynamics, RneaOptions};
//! use cosim_model::model::ArmModel;
//! let id = InverseDynamics::new(&ArmModel::paper_6dof(), RneaOptions::default()).unwrap();
//! let mut tau = [0.0; 6];
//! id.torques(&[0.0; 6], &[0.0; 6], &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], &mut tau).unwrap();
//! assert!(tau[0] > 0.0);
//! ```

use crate::kinematics::MAX_JOINTS;
use crate::model::{ArmModel, JointPlacement, ModelError};
use nalgebra::{Matrix3, Vector3};

/// Earth's gravitational acceleration with the base's z axis up (m/s²).
pub const EARTH_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// The gravity a simulation of an arm takes, in its base frame (m/s²): `given` if one is
/// given; else none for a built-in arm and [`EARTH_GRAVITY`] for an arm read from a model
/// file (`from_model_file`). The one place that decides: a study's plants
/// (`study.gravity`) and `cosim torques` (`--gravity`) both ask it.
///
/// Why the defaults differ: the built-in arms are the paper's, and its dynamics run
/// (§3.1; docs/paper.md) has no gravity, so that its studies are reproduced as it ran
/// them (its arm's drives are sized for that: see ROBOTICS.md). A model file describes an
/// arm of one's own, mounted with its base's z axis up as URDF and most robot files have
/// it, whose drives must hold it up.
pub fn effective_gravity(given: Option<[f64; 3]>, from_model_file: bool) -> [f64; 3] {
    match given {
        Some(g) => g,
        None if from_model_file => EARTH_GRAVITY,
        None => [0.0; 3],
    }
}

/// What a command says when an arm from a model file takes the default gravity
/// ([`EARTH_GRAVITY`]); `setting` names how to change it (`study.gravity`, `--gravity`).
pub fn default_gravity_note(setting: &str) -> String {
    format!(
        "gravity {} m/s² along the base's z (the default for a model file; set {setting} to change it)",
        EARTH_GRAVITY[2]
    )
}

/// What the torques include.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RneaOptions {
    /// Gravitational acceleration in the base frame (m/s²). Default `[0, 0, 0]` (§3.1);
    /// Earth with z up is `[0, 0, -9.81]`.
    pub gravity: [f64; 3],
    /// Add `armature · qdd` (the drive's reflected inertia). Default `true`.
    pub armature: bool,
    /// Add `damping · qd` (viscous joint damping). Default `true`.
    pub damping: bool,
}

impl Default for RneaOptions {
    fn default() -> Self {
        Self {
            gravity: [0.0; 3],
            armature: true,
            damping: true,
        }
    }
}

/// Why a call failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// An input has the wrong length.
    #[error("`InverseDynamics`: expected {expected} values in {what}, got {got}")]
    BadLen {
        /// Which argument.
        what: &'static str,
        /// Joints of the model.
        expected: usize,
        /// Length given.
        got: usize,
    },
}

/// Where a body's frame sits in its parent's: a D-H row (the arithmetic of the paper's
/// arms, kept as it was) or any rigid transform `origin` followed by the joint's turn.
///
/// Public for the plants that integrate the same arithmetic (the rigid-body engine).
#[derive(Clone, Debug, PartialEq)]
pub enum Place {
    /// A modified D-H row with its twist's cosine and sine taken once.
    Dh {
        /// cos(alpha).
        ca: f64,
        /// sin(alpha).
        sa: f64,
        /// Link length a (m).
        a: f64,
        /// Link offset d (m).
        d: f64,
        /// Joint angle offset (rad).
        offset: f64,
    },
    /// A rigid transform, then the joint's turn about its z axis.
    Origin {
        /// Rotation of the joint frame in the parent's.
        rot: Matrix3<f64>,
        /// Position of the joint frame in the parent's (m).
        pos: Vector3<f64>,
    },
}

impl Place {
    /// The placement of `placement`, with the D-H row's trigonometry done once.
    pub fn new(placement: &JointPlacement) -> Self {
        match *placement {
            JointPlacement::Dh(r) => Place::Dh {
                ca: r.alpha.cos(),
                sa: r.alpha.sin(),
                a: r.a,
                d: r.d,
                offset: r.theta_offset,
            },
            JointPlacement::Origin { .. } => {
                let f = placement.frame();
                Place::Origin {
                    rot: f.rot,
                    pos: f.pos,
                }
            }
        }
    }

    /// The constant added to the joint angle before its rotation (the D-H row's
    /// `theta_offset`; 0 for a rigid transform).
    #[inline]
    pub fn offset(&self) -> f64 {
        match *self {
            Place::Dh { offset, .. } => offset,
            Place::Origin { .. } => 0.0,
        }
    }

    /// `(R, p)`: rotation from the body's frame to its parent's at angle `q`, and the
    /// body's origin in the parent's frame.
    #[inline]
    pub fn at(&self, q: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let (s, c) = (q + self.offset()).sin_cos();
        self.at_sin_cos(s, c)
    }

    /// [`Place::at`] from the sine and cosine of `q + offset`.
    #[inline]
    pub fn at_sin_cos(&self, s: f64, c: f64) -> (Matrix3<f64>, Vector3<f64>) {
        match *self {
            Place::Dh { ca, sa, a, d, .. } => {
                let r = Matrix3::new(c, -s, 0.0, s * ca, c * ca, -sa, s * sa, c * sa, ca);
                (r, Vector3::new(a, -sa * d, ca * d))
            }
            Place::Origin { rot, pos } => {
                let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
                (rot * rz, pos)
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
struct Body {
    place: Place,
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
    armature: f64,
    damping: f64,
}

/// Inverse dynamics of one arm: immutable, `torques` by `&self`, no allocation per call.
#[derive(Clone, Debug, PartialEq)]
pub struct InverseDynamics {
    bodies: Vec<Body>,
    options: RneaOptions,
}

impl InverseDynamics {
    /// Reads `model` (its kinematics and inertials validated first; limits are not used).
    pub fn new(model: &ArmModel, options: RneaOptions) -> Result<Self, ModelError> {
        model.validate_inertials()?;
        let bodies = model
            .joints
            .iter()
            .map(|j| {
                let [ixx, iyy, izz, ixy, ixz, iyz] = j.link.inertia;
                let place = Place::new(&j.placement);
                Body {
                    place,
                    mass: j.link.mass,
                    com: Vector3::from(j.link.com),
                    inertia: Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz),
                    armature: j.armature,
                    damping: j.damping,
                }
            })
            .collect();
        Ok(Self { bodies, options })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.bodies.len()
    }

    /// The options.
    pub fn options(&self) -> &RneaOptions {
        &self.options
    }

    /// Joint torques (N·m) into `tau` for joint angles `q` (rad), velocities `qd` (rad/s)
    /// and accelerations `qdd` (rad/s²).
    pub fn torques(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        for (what, got) in [
            ("q", q.len()),
            ("qd", qd.len()),
            ("qdd", qdd.len()),
            ("tau", tau.len()),
        ] {
            if got != n {
                return Err(DynamicsError::BadLen {
                    what,
                    expected: n,
                    got,
                });
            }
        }
        // R[i]: rotation from frame i to frame i-1; p[i]: origin of i in frame i-1.
        let mut rot = [Matrix3::zeros(); MAX_JOINTS];
        let mut pos = [Vector3::zeros(); MAX_JOINTS];
        let mut force = [Vector3::zeros(); MAX_JOINTS];
        let mut moment = [Vector3::zeros(); MAX_JOINTS];
        let z = Vector3::z();
        // Base: at rest, accelerating upwards at -g to include gravity.
        let mut w = Vector3::zeros();
        let mut wd = Vector3::zeros();
        let mut vd = -Vector3::from(self.options.gravity);
        for (i, b) in self.bodies.iter().enumerate() {
            let (r, p) = b.place.at(q[i]);
            let rt = r.transpose();
            // Craig Eq. 6.45-6.48 (revolute joint).
            let w_new = rt * w + z * qd[i];
            let wd_new = rt * wd + (rt * w).cross(&(z * qd[i])) + z * qdd[i];
            let vd_new = rt * (wd.cross(&p) + w.cross(&w.cross(&p)) + vd);
            let vcd = wd_new.cross(&b.com) + w_new.cross(&w_new.cross(&b.com)) + vd_new;
            force[i] = b.mass * vcd;
            moment[i] = b.inertia * wd_new + w_new.cross(&(b.inertia * w_new));
            rot[i] = r;
            pos[i] = p;
            w = w_new;
            wd = wd_new;
            vd = vd_new;
        }
        // Inward: Craig Eq. 6.51-6.53.
        let mut f_next = Vector3::zeros();
        let mut n_next = Vector3::zeros();
        for i in (0..n).rev() {
            let b = &self.bodies[i];
            let (f_out, n_out) = if i + 1 < n {
                (
                    rot[i + 1] * f_next,
                    rot[i + 1] * n_next + pos[i + 1].cross(&(rot[i + 1] * f_next)),
                )
            } else {
                (Vector3::zeros(), Vector3::zeros())
            };
            let f = f_out + force[i];
            let nn = moment[i] + n_out + b.com.cross(&force[i]);
            let mut t = nn.z;
            if self.options.armature {
                t += b.armature * qdd[i];
            }
            if self.options.damping {
                t += b.damping * qd[i];
            }
            tau[i] = t;
            f_next = f;
            n_next = nn;
        }
        Ok(())
    }

    /// The gravity term `g(q)` into `tau`: the torques that hold the arm still at `q`
    /// against [`RneaOptions::gravity`] ([`InverseDynamics::torques`] at zero velocity and
    /// acceleration).
    pub fn gravity_torques(&self, q: &[f64], tau: &mut [f64]) -> Result<(), DynamicsError> {
        let zeros = [0.0; MAX_JOINTS];
        let n = self.dof().min(MAX_JOINTS);
        self.torques(q, &zeros[..n], &zeros[..n], tau)
    }

    /// The joint-space mass matrix `M(q)` (row-major n × n) column by column from
    /// [`InverseDynamics::torques`] with unit accelerations, no velocity, no gravity, no
    /// damping (armature included if the options say so).
    pub fn mass_matrix(&self, q: &[f64]) -> Result<Vec<f64>, DynamicsError> {
        let n = self.dof();
        let plain = InverseDynamics {
            bodies: self.bodies.clone(),
            options: RneaOptions {
                gravity: [0.0; 3],
                damping: false,
                ..self.options
            },
        };
        let mut m = vec![0.0; n * n];
        let zeros = vec![0.0; n];
        let mut qdd = vec![0.0; n];
        let mut tau = vec![0.0; n];
        for j in 0..n {
            qdd.iter_mut().for_each(|v| *v = 0.0);
            qdd[j] = 1.0;
            plain.torques(q, &zeros, &qdd, &mut tau)?;
            for i in 0..n {
                m[i * n + j] = tau[i];
            }
        }
        Ok(m)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::model::{DhRow, Joint, JointPlacement, LinkInertia};

    fn planar_joint(a: f64, link: LinkInertia) -> Joint {
        Joint {
            name: "j".into(),
            placement: JointPlacement::Dh(DhRow {
                alpha: 0.0,
                a,
                d: 0.0,
                theta_offset: 0.0,
            }),
            range: [-3.0, 3.0],
            damping: 0.0,
            armature: 0.0,
            torque_limit: 100.0,
            speed_limit: 10.0,
            link,
            geometry: None,
        }
    }

    #[test]
    fn a_horizontal_link_needs_m_g_r_to_hold_it() {
        // The single-joint rod lies along x from its joint and turns about z; with gravity
        // along -y it is a horizontal lever at q = 0 (m g r, r its centre of mass's
        // distance from the axis), hangs at q = -pi/2, and gravity along its axis does
        // nothing.
        let arm = ArmModel::single_joint();
        let link = arm.joints[0].link;
        let (m, r, g) = (link.mass, link.com[0], 9.81);
        assert!((r - 0.15).abs() < 1e-15);
        let held = |gravity: [f64; 3], q: f64| {
            let id = InverseDynamics::new(
                &arm,
                RneaOptions {
                    gravity,
                    ..RneaOptions::default()
                },
            )
            .unwrap();
            let mut tau = [0.0];
            id.gravity_torques(&[q], &mut tau).unwrap();
            tau[0]
        };
        let horizontal = held([0.0, -g, 0.0], 0.0);
        assert!(
            (horizontal - m * g * r).abs() < 1e-12,
            "{horizontal} vs m g r = {}",
            m * g * r
        );
        assert!(held([0.0, -g, 0.0], -std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((held([0.0, -g, 0.0], 1.0) - m * g * r * 1f64.cos()).abs() < 1e-12);
        assert_eq!(held(EARTH_GRAVITY, 0.7), 0.0);
        assert_eq!(held([0.0; 3], 0.7), 0.0);
        // The gravity term is the torques at zero velocity and acceleration.
        let id = InverseDynamics::new(
            &ArmModel::paper_6dof(),
            RneaOptions {
                gravity: EARTH_GRAVITY,
                ..RneaOptions::default()
            },
        )
        .unwrap();
        let q = [0.3, -0.8, 0.4, 0.2, -0.7, 1.0];
        let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
        id.gravity_torques(&q, &mut a).unwrap();
        id.torques(&q, &[0.0; 6], &[0.0; 6], &mut b).unwrap();
        assert_eq!(a, b);
        assert!(a[1].abs() > 1.0, "{a:?}");
        assert!(id.gravity_torques(&q[..5], &mut a).is_err());
    }

    #[test]
    fn gravity_defaults_to_none_for_built_in_arms_and_earths_for_model_files() {
        let tilted = [0.5, 0.0, -9.8];
        assert_eq!(effective_gravity(None, false), [0.0; 3]);
        assert_eq!(effective_gravity(None, true), EARTH_GRAVITY);
        assert_eq!(effective_gravity(Some(tilted), false), tilted);
        assert_eq!(effective_gravity(Some([0.0; 3]), true), [0.0; 3]);
        assert_eq!(
            default_gravity_note("study.gravity"),
            "gravity -9.81 m/s² along the base's z (the default for a model file; set study.gravity to change it)"
        );
    }

    #[test]
    fn single_link_is_inertia_times_acceleration_plus_damping() {
        let m = ArmModel::single_joint();
        let j = &m.joints[0];
        let id = InverseDynamics::new(&m, RneaOptions::default()).unwrap();
        let mut tau = [0.0];
        for (q, qd, qdd) in [(0.3, 0.7, 2.0), (-1.0, -2.0, 0.5), (2.0, 0.0, -3.0)] {
            id.torques(&[q], &[qd], &[qdd], &mut tau).unwrap();
            let expect = (j.link.izz_about_origin() + j.armature) * qdd + j.damping * qd;
            assert!((tau[0] - expect).abs() < 1e-12, "{} vs {expect}", tau[0]);
        }
        // Options off: the rigid body alone.
        let bare = InverseDynamics::new(
            &m,
            RneaOptions {
                armature: false,
                damping: false,
                ..Default::default()
            },
        )
        .unwrap();
        bare.torques(&[0.1], &[5.0], &[2.0], &mut tau).unwrap();
        assert!((tau[0] - j.link.izz_about_origin() * 2.0).abs() < 1e-12);
    }

    #[test]
    fn two_link_planar_matches_the_closed_form() {
        // Point-ish masses: rods of small radius would do, but the closed form below takes
        // general com and izz (Craig Ex. 6.6 generalised): links along x, axes along z.
        let (l1, m1, m2) = (0.5, 2.0, 1.5);
        let (c1, c2) = (0.2, 0.3); // com along x of each link frame
        let (i1, i2) = (0.03, 0.02); // izz about com
        let link = |m: f64, c: f64, i: f64| LinkInertia {
            mass: m,
            com: [c, 0.0, 0.0],
            inertia: [0.01, i, i, 0.0, 0.0, 0.0],
        };
        let model = ArmModel {
            name: "planar".into(),
            joints: vec![
                planar_joint(0.0, link(m1, c1, i1)),
                planar_joint(l1, link(m2, c2, i2)),
            ],
            tool: [0.4, 0.0, 0.0],
            tool_rpy: [0.0; 3],
        };
        let g = 9.81;
        let id = InverseDynamics::new(
            &model,
            RneaOptions {
                gravity: [0.0, -g, 0.0],
                ..Default::default()
            },
        )
        .unwrap();
        let (q, qd, qdd) = ([0.4, -0.9], [1.3, -0.6], [0.7, 2.1]);
        let mut tau = [0.0; 2];
        id.torques(&q, &qd, &qdd, &mut tau).unwrap();
        let cq2 = q[1].cos();
        let sq2 = q[1].sin();
        let m11 = i1 + m1 * c1 * c1 + i2 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * cq2);
        let m12 = i2 + m2 * (c2 * c2 + l1 * c2 * cq2);
        let m22 = i2 + m2 * c2 * c2;
        let h = m2 * l1 * c2 * sq2;
        // Gravity along -y: potential V = g (m1 c1 sin q1 + m2 (l1 sin q1 + c2 sin(q1+q2))).
        let g1 = g * (m1 * c1 * q[0].cos() + m2 * (l1 * q[0].cos() + c2 * (q[0] + q[1]).cos()));
        let g2 = g * m2 * c2 * (q[0] + q[1]).cos();
        let t1 = m11 * qdd[0] + m12 * qdd[1] - h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]) + g1;
        let t2 = m12 * qdd[0] + m22 * qdd[1] + h * qd[0] * qd[0] + g2;
        assert!(
            (tau[0] - t1).abs() < 1e-12 && (tau[1] - t2).abs() < 1e-12,
            "{tau:?} vs [{t1}, {t2}]"
        );
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_and_includes_armature() {
        let m = ArmModel::paper_6dof();
        let id = InverseDynamics::new(&m, RneaOptions::default()).unwrap();
        let q = [0.3, -0.8, 0.4, 0.2, -0.7, 1.0];
        let mm = id.mass_matrix(&q).unwrap();
        let mat = nalgebra::DMatrix::from_row_slice(6, 6, &mm);
        assert!((&mat - mat.transpose()).amax() < 1e-12);
        assert!(mat.clone().cholesky().is_some());
        let bare = InverseDynamics::new(
            &m,
            RneaOptions {
                armature: false,
                ..Default::default()
            },
        )
        .unwrap();
        let mb = bare.mass_matrix(&q).unwrap();
        for i in 0..6 {
            assert!((mm[i * 6 + i] - mb[i * 6 + i] - m.joints[i].armature).abs() < 1e-12);
        }
        assert!(matches!(
            id.torques(&q, &q, &[0.0; 5], &mut [0.0; 6]),
            Err(DynamicsError::BadLen { what: "qdd", .. })
        ));
    }
}

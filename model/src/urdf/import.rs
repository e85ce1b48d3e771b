//! URDF import: a serial revolute chain of a URDF as an [`ArmModel`], its joints' frames as
//! modified D-H rows where they fit, as rigid transforms otherwise (the method is in the
//! [`crate::urdf`] module doc).

use crate::kinematics::Frame;
use crate::model::{ArmModel, DhRow, Joint, JointPlacement, LinkInertia, ModelError};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;

/// Options of [`from_urdf_str`].
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfImport {
    /// Armature (kg·m²) of joints without an `armature` attribute. Default 0.
    pub default_armature: f64,
    /// The chain's last link; default: the only leaf link.
    pub tip_link: Option<String>,
    /// The chain's first link, whose frame is the model's base frame; default: the root.
    pub base_link: Option<String>,
}

impl Default for UrdfImport {
    fn default() -> Self {
        Self {
            default_armature: 0.0,
            tip_link: None,
            base_link: None,
        }
    }
}

/// Why a URDF could not become an [`ArmModel`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UrdfError {
    /// The XML is not valid URDF.
    #[error("not valid URDF: {0}")]
    Parse(String),
    /// The links do not form one chain from a root to a tip.
    #[error("no serial chain: {0}")]
    NoChain(String),
    /// A joint type other than revolute, continuous or fixed.
    #[error("joint `{joint}` is {kind}: only revolute, continuous and fixed joints are supported")]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A joint lacks a limit or an attribute is out of range.
    #[error("joint `{joint}`: {what}")]
    BadJoint {
        /// Joint name.
        joint: String,
        /// What is wrong.
        what: String,
    },
    /// The converted model failed validation.
    #[error(transparent)]
    Invalid(#[from] ModelError),
}

fn frame_of(pose: &urdf_rs::Pose) -> Frame {
    Frame::from_xyz_rpy(pose.xyz.0, pose.rpy.0)
}

/// Inertial of a URDF link expressed in `frame` (a frame given in the same coordinates as
/// `link_pose`, the link frame's pose). `None` for a massless link.
fn inertial_in(link: &urdf_rs::Link, link_pose: &Frame, frame: &Frame) -> Option<LinkInertia> {
    let inl = &link.inertial;
    if inl.mass.value.is_nan() || inl.mass.value <= 0.0 {
        return None;
    }
    let i = &inl.inertia;
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let g = frame
        .inverse()
        .compose(&link_pose.compose(&frame_of(&inl.origin)));
    let t = g.rot * tensor * g.rot.transpose();
    Some(LinkInertia {
        mass: inl.mass.value,
        com: [g.pos.x, g.pos.y, g.pos.z],
        inertia: [
            t[(0, 0)],
            t[(1, 1)],
            t[(2, 2)],
            t[(0, 1)],
            t[(0, 2)],
            t[(1, 2)],
        ],
    })
}

/// Common normal between lines `(p1, z1)` and `(p2, z2)`: the foot on line 1, and the unit
/// direction towards line 2 (`None` if the lines coincide or are parallel at zero distance).
/// For intersecting axes the direction is `±(z1 × z2)`, the sign that best matches `hint`.
fn common_normal(
    p1: &Vector3<f64>,
    z1: &Vector3<f64>,
    p2: &Vector3<f64>,
    z2: &Vector3<f64>,
    hint: &Vector3<f64>,
) -> (Option<Vector3<f64>>, Option<Vector3<f64>>) {
    let n = z1.cross(z2);
    let w = p2 - p1;
    if n.norm() < 1e-9 {
        // Parallel: no unique foot; direction is the perpendicular part of w.
        let perp = w - z1 * w.dot(z1);
        return (None, (perp.norm() > 1e-12).then(|| perp.normalize()));
    }
    // Closest points p1 + s z1 and p2 + t z2.
    let (b, d, e) = (z1.dot(z2), z1.dot(&w), z2.dot(&w));
    let denom = 1.0 - b * b;
    let s = (d - b * e) / denom;
    let t = (b * d - e) / denom;
    let f1 = p1 + z1 * s;
    let f2 = p2 + z2 * t;
    let gap = f2 - f1;
    let dir = if gap.norm() > 1e-12 {
        gap.normalize()
    } else if n.dot(hint) < 0.0 {
        -n.normalize()
    } else {
        n.normalize()
    };
    (Some(f1), Some(dir))
}

/// A rotation that turns z onto the unit vector `u` (a joint frame whose z is the axis).
fn z_onto(u: &Vector3<f64>) -> Frame {
    let rot = nalgebra::Rotation3::rotation_between(&Vector3::z(), u)
        .unwrap_or_else(|| {
            nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        })
        .into_inner();
    Frame {
        rot,
        pos: Vector3::zeros(),
    }
}

/// Extracts `(α, a, θ, d)` with `T = Rot_x(α) Trans_x(a) Rot_z(θ) Trans_z(d)`, or the residual.
fn dh_of(t: &Frame) -> Result<(f64, f64, f64, f64), String> {
    let r = &t.rot;
    let alpha = (-r[(1, 2)]).atan2(r[(2, 2)]);
    let theta = (-r[(0, 1)]).atan2(r[(0, 0)]);
    let (sa, ca) = alpha.sin_cos();
    let a = t.pos.x;
    let d = -sa * t.pos.y + ca * t.pos.z;
    let rebuilt = Frame::from_xyz_rpy([0.0; 3], [alpha, 0.0, 0.0])
        .compose(&Frame {
            rot: Matrix3::identity(),
            pos: Vector3::new(a, 0.0, 0.0),
        })
        .compose(&Frame::from_xyz_rpy([0.0; 3], [0.0, 0.0, theta]))
        .compose(&Frame {
            rot: Matrix3::identity(),
            pos: Vector3::new(0.0, 0.0, d),
        });
    let res = (rebuilt.rot - t.rot)
        .amax()
        .max((rebuilt.pos - t.pos).amax());
    if res > 1e-9 {
        return Err(format!("the joint axis is not met at right angles by the previous frame's x axis (residual {res:.3e})"));
    }
    Ok((alpha, a, theta, d))
}

/// Converts a URDF serial revolute chain into an [`ArmModel`] (see the module doc).
pub fn from_urdf_str(text: &str, options: &UrdfImport) -> Result<ArmModel, UrdfError> {
    super::armature::check_xml(text)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Parse(e.to_string()))?;
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let tip = choose_tip(&robot, &links, options)?;
    if let Some(b) = &options.base_link {
        if !links.contains_key(b.as_str()) {
            return Err(UrdfError::NoChain(format!(
                "base link `{b}` does not exist"
            )));
        }
    }
    let path = chain_path(&robot, &tip, options.base_link.as_deref())?;
    let armature = super::armature::armatures(text)?;
    let Walk {
        axes,
        body_links,
        tip_pose,
    } = walk_at_zero(&path, &links, &tip)?;
    let frames = dh_frames(&axes, &tip_pose);
    let (placements, frames) = joint_placements(&axes, frames);
    let joints = axes
        .iter()
        .enumerate()
        .map(|(k, ax)| {
            joint_of(
                ax,
                placements[k],
                &body_links[k],
                &frames[k],
                &armature,
                options,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let n = axes.len();
    let tool = frames[n - 1].inverse().compose(&tip_pose);
    let model = ArmModel {
        name: if robot.name.is_empty() {
            "urdf".into()
        } else {
            robot.name.clone()
        },
        joints,
        tool: [tool.pos.x, tool.pos.y, tool.pos.z],
        tool_rpy: tool.rpy(),
    };
    model.validate_kinematics()?;
    Ok(model)
}

/// The chain's tip link: the one given in `options` (it must exist), else the only leaf
/// link of the tree.
fn choose_tip(
    robot: &urdf_rs::Robot,
    links: &HashMap<&str, &urdf_rs::Link>,
    options: &UrdfImport,
) -> Result<String, UrdfError> {
    let has_child: std::collections::HashSet<&str> = robot
        .joints
        .iter()
        .map(|j| j.parent.link.as_str())
        .collect();
    match &options.tip_link {
        Some(t) => {
            if !links.contains_key(t.as_str()) {
                return Err(UrdfError::NoChain(format!("tip link `{t}` does not exist")));
            }
            Ok(t.clone())
        }
        None => {
            let leaves: Vec<&str> = robot
                .links
                .iter()
                .map(|l| l.name.as_str())
                .filter(|n| !has_child.contains(n))
                .collect();
            match leaves.as_slice() {
                [one] => Ok(one.to_string()),
                [] => Err(UrdfError::NoChain(
                    "no leaf link: every link is the parent of a joint, so the joints form a loop (a URDF is a tree); or give the tip with --tip LINK".into(),
                )),
                many => Err(UrdfError::NoChain(format!(
                    "several leaf links ({}): choose the tip link with --tip LINK (ROS-Industrial arms: --tip tool0)",
                    many.join(", ")
                ))),
            }
        }
    }
}

/// The joints on the way from `base` (default: the root) to `tip`, in that order; an
/// error if they loop or `base` is not on the way.
fn chain_path<'a>(
    robot: &'a urdf_rs::Robot,
    tip: &str,
    base: Option<&str>,
) -> Result<Vec<&'a urdf_rs::Joint>, UrdfError> {
    let parent_joint: HashMap<&str, &urdf_rs::Joint> = robot
        .joints
        .iter()
        .map(|j| (j.child.link.as_str(), j))
        .collect();
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut at = tip;
    while let Some(j) = parent_joint.get(at) {
        if Some(at) == base {
            break;
        }
        if path.len() > robot.joints.len() {
            return Err(UrdfError::NoChain("the joints form a loop".into()));
        }
        path.push(j);
        at = j.parent.link.as_str();
    }
    if let Some(b) = base {
        if at != b {
            return Err(UrdfError::NoChain(format!(
                "base link `{b}` is not on the way from the root `{at}` to the tip `{tip}`"
            )));
        }
    }
    path.reverse();
    Ok(path)
}

/// A revolute joint of the chain at `q = 0`.
struct Axis<'a> {
    /// The URDF joint.
    joint: &'a urdf_rs::Joint,
    /// Its frame in the base frame.
    frame: Frame,
    /// Its unit axis in the base frame.
    z: Vector3<f64>,
    /// Its unit axis in its own frame.
    local: Vector3<f64>,
}

/// The chain walked at `q = 0` ([`walk_at_zero`]).
struct Walk<'a> {
    /// The revolute joints, base to tip.
    axes: Vec<Axis<'a>>,
    /// Per revolute joint, the links its body is made of (the joint's child and those
    /// fixed to it), each with its pose in the base frame.
    body_links: Vec<Vec<(&'a urdf_rs::Link, Frame)>>,
    /// The tip link's pose in the base frame.
    tip_pose: Frame,
}

/// Walks `path` at `q = 0`: link poses, joint axes, and which body each link belongs to;
/// an error for a joint that is not revolute, continuous or fixed, a zero axis, or no
/// revolute joint at all.
fn walk_at_zero<'a>(
    path: &[&'a urdf_rs::Joint],
    links: &HashMap<&str, &'a urdf_rs::Link>,
    tip: &str,
) -> Result<Walk<'a>, UrdfError> {
    let mut axes: Vec<Axis> = Vec::new();
    let mut body_links: Vec<Vec<(&urdf_rs::Link, Frame)>> = Vec::new();
    let mut pose = Frame::identity();
    for j in path {
        pose = pose.compose(&frame_of(&j.origin));
        let child = links.get(j.child.link.as_str()).copied();
        match j.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                let axis = Vector3::from(j.axis.xyz.0);
                if axis.norm().is_nan() || axis.norm() <= 1e-12 {
                    return Err(UrdfError::BadJoint {
                        joint: j.name.clone(),
                        what: "axis is zero".into(),
                    });
                }
                axes.push(Axis {
                    joint: j,
                    frame: pose,
                    z: pose.rot * axis.normalize(),
                    local: axis.normalize(),
                });
                body_links.push(Vec::new());
            }
            urdf_rs::JointType::Fixed => {}
            ref other => {
                return Err(UrdfError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        }
        if let (Some(body), Some(l)) = (body_links.last_mut(), child) {
            body.push((l, pose));
        }
    }
    if axes.is_empty() {
        return Err(UrdfError::NoChain(format!(
            "no revolute joint between the root and `{tip}`"
        )));
    }
    Ok(Walk {
        axes,
        body_links,
        tip_pose: pose,
    })
}

/// The modified D-H frame of every joint: z on its axis, x along the common normal to the
/// next axis (the last joint's x as near the tool's as can be), the origin where that
/// normal leaves the axis.
fn dh_frames(axes: &[Axis], tip_pose: &Frame) -> Vec<Frame> {
    let n = axes.len();
    let mut frames: Vec<Frame> = Vec::with_capacity(n);
    let mut prev = Frame::identity();
    for k in 0..n {
        let z = axes[k].z;
        let p = axes[k].frame.pos;
        // Where the previous x axis meets this axis (or comes closest).
        let prev_x = prev.rot.column(0).into_owned();
        let link_x = axes[k].frame.rot.column(0).into_owned();
        let hit = match common_normal(&p, &z, &prev.pos, &prev_x, &link_x) {
            (Some(f), _) => f,
            (None, _) => p + z * z.dot(&(prev.pos - p)),
        };
        let (origin, x) = if k + 1 < n {
            let (foot, dir) =
                common_normal(&p, &z, &axes[k + 1].frame.pos, &axes[k + 1].z, &link_x);
            let origin = foot.unwrap_or(hit);
            let x = dir.unwrap_or_else(|| {
                let xp = prev_x - z * prev_x.dot(&z);
                if xp.norm() > 1e-9 {
                    xp.normalize()
                } else {
                    z.cross(&Vector3::x())
                        .try_normalize(1e-9)
                        .unwrap_or_else(|| z.cross(&Vector3::y()).normalize())
                }
            });
            (origin, x)
        } else {
            let tool_x = tip_pose.rot.column(0).into_owned();
            let cand = [tool_x, prev_x, Vector3::x(), Vector3::y()];
            let x = cand
                .iter()
                .map(|c| c - z * c.dot(&z))
                .find(|c| c.norm() > 1e-6)
                .map_or_else(Vector3::x, |c| c.normalize());
            (hit, x)
        };
        let y = z.cross(&x);
        let f = Frame {
            rot: Matrix3::from_columns(&[x, y, z]),
            pos: origin,
        };
        frames.push(f);
        prev = f;
    }
    frames
}

/// Every joint's placement and the joint frames it is relative to: D-H rows on the D-H
/// `frames` where every joint has one; otherwise every joint placed by the rigid
/// transform between its URDF frame (turned so its axis is z) and the previous one's,
/// and those frames returned instead.
fn joint_placements(axes: &[Axis], frames: Vec<Frame>) -> (Vec<JointPlacement>, Vec<Frame>) {
    let n = axes.len();
    let rows: Result<Vec<DhRow>, String> = (0..n)
        .map(|k| {
            let prev = if k == 0 {
                Frame::identity()
            } else {
                frames[k - 1]
            };
            dh_of(&prev.inverse().compose(&frames[k])).map(|(alpha, a, theta, d)| DhRow {
                alpha,
                a,
                d,
                // URDF q = 0 is at frame angle `theta`.
                theta_offset: theta,
            })
        })
        .collect();
    match rows {
        Ok(rows) => (rows.into_iter().map(JointPlacement::Dh).collect(), frames),
        Err(_) => {
            let frames: Vec<Frame> = axes
                .iter()
                .map(|ax| ax.frame.compose(&z_onto(&ax.local)))
                .collect();
            let placements = (0..n)
                .map(|k| {
                    let prev = if k == 0 {
                        Frame::identity()
                    } else {
                        frames[k - 1]
                    };
                    let t = prev.inverse().compose(&frames[k]);
                    JointPlacement::Origin {
                        xyz: [t.pos.x, t.pos.y, t.pos.z],
                        rpy: t.rpy(),
                    }
                })
                .collect();
            (placements, frames)
        }
    }
}

/// The model's joint for the revolute joint `ax`, placed by `placement` with joint frame
/// `frame`: its range (a continuous joint's is ±π), damping, armature (from `armature`,
/// else the default), limits, and the inertia of its body's links combined in `frame`.
fn joint_of(
    ax: &Axis,
    placement: JointPlacement,
    body: &[(&urdf_rs::Link, Frame)],
    frame: &Frame,
    armature: &HashMap<String, f64>,
    options: &UrdfImport,
) -> Result<Joint, UrdfError> {
    let j = ax.joint;
    let bad = |what: &str| UrdfError::BadJoint {
        joint: j.name.clone(),
        what: what.into(),
    };
    let range = if j.joint_type == urdf_rs::JointType::Continuous {
        [-std::f64::consts::PI, std::f64::consts::PI]
    } else {
        [j.limit.lower, j.limit.upper]
    };
    // A missing or zero effort, velocity or inertial is "unknown" (0): kinematics
    // needs none of them, and a simulation says which joint lacks what
    // (`ArmModel::validate`).
    let known = |v: f64| if v.is_finite() && v > 0.0 { v } else { 0.0 };
    if !(range[0].is_finite() && range[1].is_finite()) {
        return Err(bad(
            "needs a <limit lower upper> (a revolute joint's range)",
        ));
    }
    let parts: Vec<LinkInertia> = body
        .iter()
        .filter_map(|(l, pose)| inertial_in(l, pose, frame))
        .collect();
    let link = LinkInertia::combine(&parts).unwrap_or(LinkInertia::NONE);
    Ok(Joint {
        name: j.name.clone(),
        placement,
        range,
        damping: j.dynamics.as_ref().map_or(0.0, |d| d.damping),
        armature: armature
            .get(&j.name)
            .copied()
            .unwrap_or(options.default_armature),
        torque_limit: known(j.limit.effort),
        speed_limit: known(j.limit.velocity),
        link,
        geometry: None,
    })
}

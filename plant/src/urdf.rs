//! URDF import and export of serial revolute chains (read with the `urdf-rs` crate).
//!
//! # Import
//!
//! The chain runs from the root link (the one no joint has as child) to the tip link
//! ([`UrdfImport::tip_link`], or the only leaf). Revolute and continuous joints become the
//! model's joints; fixed joints are folded in (their child links' inertials merge into the
//! moving body; those after the last revolute joint form the tool frame); any other joint
//! type is an error.
//!
//! D-H extraction: with every joint at 0, each joint axis is a line in the root frame. The
//! modified D-H frame `i` gets `z_i` along axis `i` (the URDF axis direction, so `q` keeps its
//! sign), `x_i` along the common normal from axis `i` to axis `i+1` (for parallel axes, the
//! one through the previous normal's foot, so `d_i = 0`; for the last joint, `x_n` is the
//! tool's x projected, so the tool has the least rotation), and its origin at the normal's
//! foot. `T_{i-1,i}` is then checked to be of the form `Rot_x(α) Trans_x(a) Rot_z(θ) Trans_z(d)`
//! to 1e-9; the zero position sets `theta_offset`. A chain is not D-H expressible only when
//! the root frame does not fit joint 1 (x_0 must meet axis 1 at right angles): then
//! [`UrdfError::NotDhExpressible`] is returned (put a fixed joint's transform into the root
//! link, e.g. re-root at a link whose frame lies on axis 1). Inertials are re-expressed in
//! the D-H frames exactly.
//!
//! Limits: `<limit lower upper effort velocity>` give range, torque and speed limits
//! (continuous joints get ±π); `<dynamics damping>` the damping. URDF has no armature:
//! cosim reads and writes an extra `armature` attribute on `<dynamics>` (ignored by other
//! tools), else [`UrdfImport::default_armature`].

use crate::kinematics::Frame;
use crate::model::{ArmModel, DhRow, Joint, LinkInertia, ModelError};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;
use std::fmt::Write as _;

/// Options of [`from_urdf_str`].
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfImport {
    /// Armature (kg·m²) of joints without an `armature` attribute. Default 0.
    pub default_armature: f64,
    /// The chain's last link; default: the only leaf link.
    pub tip_link: Option<String>,
}

impl Default for UrdfImport {
    fn default() -> Self {
        Self {
            default_armature: 0.0,
            tip_link: None,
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
    /// A joint's frame cannot be written as a modified D-H row.
    #[error("joint `{joint}` is not D-H expressible: {what}")]
    NotDhExpressible {
        /// Joint name.
        joint: String,
        /// Why.
        what: String,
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
    if !(inl.mass.value > 0.0) {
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

/// `armature="…"` attributes of `<dynamics>` inside each `<joint name="…">`.
fn scan_armature(text: &str) -> HashMap<String, f64> {
    let mut out = HashMap::new();
    let attr = |tag: &str, key: &str| -> Option<String> {
        let pat = format!("{key}=");
        let at = tag.find(&pat)? + pat.len();
        let quote = tag[at..].chars().next()?;
        let rest = &tag[at + 1..];
        Some(rest[..rest.find(quote)?].to_string())
    };
    let mut rest = text;
    while let Some(start) = rest.find("<joint") {
        rest = &rest[start + 6..];
        let Some(tag_end) = rest.find('>') else { break };
        let open = &rest[..tag_end];
        let body_end = if open.ends_with('/') {
            0
        } else {
            rest.find("</joint>").unwrap_or(rest.len())
        };
        let body = &rest[..body_end];
        if let (Some(name), Some(d)) = (attr(open, "name"), body.find("<dynamics")) {
            let dyn_tag = &body[d..body[d..].find('>').map_or(body.len(), |e| d + e)];
            if let Some(v) = attr(dyn_tag, "armature").and_then(|v| v.trim().parse::<f64>().ok()) {
                out.insert(name, v);
            }
        }
    }
    out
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
    let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Parse(e.to_string()))?;
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let parent_joint: HashMap<&str, &urdf_rs::Joint> = robot
        .joints
        .iter()
        .map(|j| (j.child.link.as_str(), j))
        .collect();
    let has_child: std::collections::HashSet<&str> = robot
        .joints
        .iter()
        .map(|j| j.parent.link.as_str())
        .collect();
    let tip = match &options.tip_link {
        Some(t) => {
            if !links.contains_key(t.as_str()) {
                return Err(UrdfError::NoChain(format!("tip link `{t}` does not exist")));
            }
            t.clone()
        }
        None => {
            let leaves: Vec<&str> = robot
                .links
                .iter()
                .map(|l| l.name.as_str())
                .filter(|n| !has_child.contains(n))
                .collect();
            match leaves.as_slice() {
                [one] => one.to_string(),
                [] => return Err(UrdfError::NoChain("no leaf link".into())),
                many => {
                    return Err(UrdfError::NoChain(format!(
                        "several leaf links ({}); name the tip",
                        many.join(", ")
                    )))
                }
            }
        }
    };
    // Path root → tip.
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut at = tip.as_str();
    while let Some(j) = parent_joint.get(at) {
        if path.len() > robot.joints.len() {
            return Err(UrdfError::NoChain("the joints form a loop".into()));
        }
        path.push(j);
        at = j.parent.link.as_str();
    }
    path.reverse();
    let armature = scan_armature(text);

    // Walk at q = 0: link poses, joint axes, and which body each link belongs to.
    struct Axis<'a> {
        joint: &'a urdf_rs::Joint,
        frame: Frame,
        z: Vector3<f64>,
    }
    let mut axes: Vec<Axis> = Vec::new();
    let mut body_links: Vec<Vec<(&urdf_rs::Link, Frame)>> = Vec::new();
    let mut pose = Frame::identity();
    for j in &path {
        pose = pose.compose(&frame_of(&j.origin));
        let child = links.get(j.child.link.as_str()).copied();
        match j.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                let axis = Vector3::from(j.axis.xyz.0);
                if !(axis.norm() > 1e-12) {
                    return Err(UrdfError::BadJoint {
                        joint: j.name.clone(),
                        what: "axis is zero".into(),
                    });
                }
                axes.push(Axis {
                    joint: j,
                    frame: pose,
                    z: pose.rot * axis.normalize(),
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
    let tip_pose = pose;
    let n = axes.len();

    // D-H frames.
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

    let mut joints = Vec::with_capacity(n);
    let mut prev = Frame::identity();
    for (k, ax) in axes.iter().enumerate() {
        let j = ax.joint;
        let t = prev.inverse().compose(&frames[k]);
        let (alpha, a, theta, d) = dh_of(&t).map_err(|what| UrdfError::NotDhExpressible {
            joint: j.name.clone(),
            what,
        })?;
        // URDF q = 0 is at frame angle `theta`.
        let bad = |what: &str| UrdfError::BadJoint {
            joint: j.name.clone(),
            what: what.into(),
        };
        let range = if j.joint_type == urdf_rs::JointType::Continuous {
            [-std::f64::consts::PI, std::f64::consts::PI]
        } else {
            [j.limit.lower, j.limit.upper]
        };
        if !(j.limit.effort > 0.0) {
            return Err(bad("needs <limit effort> > 0 (the torque limit)"));
        }
        if !(j.limit.velocity > 0.0) {
            return Err(bad("needs <limit velocity> > 0 (the speed limit)"));
        }
        let parts: Vec<LinkInertia> = body_links[k]
            .iter()
            .filter_map(|(l, pose)| inertial_in(l, pose, &frames[k]))
            .collect();
        let link = LinkInertia::combine(&parts)
            .ok_or_else(|| bad("its child link has no mass: add an <inertial>"))?;
        joints.push(Joint {
            name: j.name.clone(),
            dh: DhRow {
                alpha,
                a,
                d,
                theta_offset: theta,
            },
            range,
            damping: j.dynamics.as_ref().map_or(0.0, |d| d.damping),
            armature: armature
                .get(&j.name)
                .copied()
                .unwrap_or(options.default_armature),
            torque_limit: j.limit.effort,
            speed_limit: j.limit.velocity,
            link,
            geometry: None,
        });
        prev = frames[k];
    }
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
    model.validate()?;
    Ok(model)
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The URDF text of `model`: link `i`'s frame is D-H frame `i`, every joint axis is its
/// z, the tool is a fixed joint to a link `tool0`; armature goes in `<dynamics armature>`.
pub fn to_urdf_string(model: &ArmModel) -> String {
    let mut s = String::new();
    let v3 = |v: [f64; 3]| format!("{} {} {}", v[0], v[1], v[2]);
    let _ = writeln!(s, "<?xml version=\"1.0\"?>\n<!-- cosim arm model {}: modified D-H frames as link frames; SI units -->", xml_escape(&model.name));
    let _ = writeln!(
        s,
        "<robot name=\"{}\">\n  <link name=\"base_link\"/>",
        xml_escape(&model.name)
    );
    let mut parent = "base_link".to_string();
    for (i, j) in model.joints.iter().enumerate() {
        let child = format!("link{}", i + 1);
        let (sa, ca) = j.dh.alpha.sin_cos();
        let origin = Frame::from_xyz_rpy([0.0; 3], [j.dh.alpha, 0.0, 0.0]).compose(
            &Frame::from_xyz_rpy([0.0; 3], [0.0, 0.0, j.dh.theta_offset]),
        );
        let xyz = [j.dh.a, -sa * j.dh.d, ca * j.dh.d];
        let [ixx, iyy, izz, ixy, ixz, iyz] = j.link.inertia;
        let _ = write!(
            s,
            "  <joint name=\"{name}\" type=\"revolute\">\n    <origin xyz=\"{xyz}\" rpy=\"{rpy}\"/>\n    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"{lo}\" upper=\"{hi}\" effort=\"{eff}\" velocity=\"{vel}\"/>\n    <dynamics damping=\"{damp}\" friction=\"0\" armature=\"{arm}\"/>\n  </joint>\n  <link name=\"{child}\">\n    <inertial>\n      <origin xyz=\"{com}\" rpy=\"0 0 0\"/>\n      <mass value=\"{mass}\"/>\n      <inertia ixx=\"{ixx}\" ixy=\"{ixy}\" ixz=\"{ixz}\" iyy=\"{iyy}\" iyz=\"{iyz}\" izz=\"{izz}\"/>\n    </inertial>\n  </link>\n",
            name = xml_escape(&j.name),
            xyz = v3(xyz),
            rpy = v3(origin.rpy()),
            lo = j.range[0],
            hi = j.range[1],
            eff = j.torque_limit,
            vel = j.speed_limit,
            damp = j.damping,
            arm = j.armature,
            com = v3(j.link.com),
            mass = j.link.mass,
        );
        parent = child;
    }
    let _ = write!(
        s,
        "  <joint name=\"tool\" type=\"fixed\">\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n    <parent link=\"{parent}\"/>\n    <child link=\"tool0\"/>\n  </joint>\n  <link name=\"tool0\"/>\n</robot>\n",
        v3(model.tool),
        v3(model.tool_rpy)
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{InverseDynamics, RneaOptions};
    use crate::kinematics::Chain;
    use rand::{Rng, SeedableRng};

    fn same_kinematics_and_inertia(a: &ArmModel, b: &ArmModel) {
        let (ca, cb) = (Chain::new(a).unwrap(), Chain::new(b).unwrap());
        let (ia, ib) = (
            InverseDynamics::new(a, RneaOptions::default()).unwrap(),
            InverseDynamics::new(b, RneaOptions::default()).unwrap(),
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..20 {
            let q: Vec<f64> = (0..a.dof()).map(|_| rng.random_range(-3.0..3.0)).collect();
            let (fa, fb) = (ca.fk_frame(&q), cb.fk_frame(&q));
            assert!(
                (fa.pos - fb.pos).amax() < 1e-9 && (fa.rot - fb.rot).amax() < 1e-9,
                "fk differs at {q:?}"
            );
            let (ma, mb) = (ia.mass_matrix(&q).unwrap(), ib.mass_matrix(&q).unwrap());
            assert!(
                ma.iter().zip(&mb).all(|(x, y)| (x - y).abs() < 1e-9),
                "mass matrix differs at {q:?}"
            );
            let qd: Vec<f64> = (0..a.dof()).map(|_| rng.random_range(-2.0..2.0)).collect();
            let (mut ta, mut tb) = (vec![0.0; a.dof()], vec![0.0; a.dof()]);
            ia.torques(&q, &qd, &q, &mut ta).unwrap();
            ib.torques(&q, &qd, &q, &mut tb).unwrap();
            assert!(
                ta.iter().zip(&tb).all(|(x, y)| (x - y).abs() < 1e-9),
                "torques differ"
            );
        }
        for (ja, jb) in a.joints.iter().zip(&b.joints) {
            assert!((ja.link.mass - jb.link.mass).abs() < 1e-9);
            assert!(
                (ja.range[0] - jb.range[0]).abs() < 1e-12
                    && (ja.range[1] - jb.range[1]).abs() < 1e-12
            );
            assert_eq!(
                (ja.damping, ja.armature, ja.torque_limit, ja.speed_limit),
                (jb.damping, jb.armature, jb.torque_limit, jb.speed_limit)
            );
        }
    }

    #[test]
    fn built_in_model_round_trips_through_urdf() {
        for m in [ArmModel::paper_6dof(), ArmModel::single_joint()] {
            let text = to_urdf_string(&m);
            let back = from_urdf_str(&text, &UrdfImport::default()).unwrap();
            same_kinematics_and_inertia(&m, &back);
            // The D-H rows come back as they were.
            for (ja, jb) in m.joints.iter().zip(&back.joints) {
                let (x, y) = (ja.dh, jb.dh);
                assert!(
                    (x.alpha - y.alpha).abs() < 1e-9
                        && (x.a - y.a).abs() < 1e-9
                        && (x.d - y.d).abs() < 1e-9,
                    "{x:?} vs {y:?}"
                );
            }
        }
    }

    #[test]
    fn a_ros_style_urdf_with_offsets_and_fixed_links_imports() {
        // z-up base, joint 1 at 0.1 m height, a shoulder offset along y, a fixed flange.
        let urdf = r#"<robot name="two">
          <link name="base"/>
          <link name="l1"><inertial><origin xyz="0 0 0.05"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
          <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
          <link name="flange"><inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
          <joint name="j1" type="revolute"><origin xyz="0 0 0.1"/><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/><dynamics damping="0.3"/></joint>
          <joint name="j2" type="revolute"><origin xyz="0 0.05 0.2" rpy="1.5707963267948966 0 0"/><parent link="l1"/><child link="l2"/><axis xyz="0 0 -1"/><limit lower="-2" upper="2" effort="5" velocity="2"/></joint>
          <joint name="fl" type="fixed"><origin xyz="0.4 0 0" rpy="0 0.3 0"/><parent link="l2"/><child link="flange"/></joint>
        </robot>"#;
        let m = from_urdf_str(
            urdf,
            &UrdfImport {
                default_armature: 0.01,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(m.dof(), 2);
        assert_eq!(m.joints[0].damping, 0.3);
        assert_eq!(m.joints[1].armature, 0.01);
        assert!(
            (m.joints[1].link.mass - 2.5).abs() < 1e-12,
            "flange merged into link 2"
        );
        // FK agrees with composing the URDF transforms directly.
        let c = Chain::new(&m).unwrap();
        for q in [[0.0, 0.0], [0.7, -1.1], [-2.0, 1.5]] {
            let f = Frame::from_xyz_rpy([0.0, 0.0, 0.1], [0.0; 3])
                .compose(&Frame::from_xyz_rpy([0.0; 3], [0.0, 0.0, q[0]]))
                .compose(&Frame::from_xyz_rpy(
                    [0.0, 0.05, 0.2],
                    [std::f64::consts::FRAC_PI_2, 0.0, 0.0],
                ))
                .compose(&Frame::from_xyz_rpy([0.0; 3], [0.0, 0.0, -q[1]]))
                .compose(&Frame::from_xyz_rpy([0.4, 0.0, 0.0], [0.0, 0.3, 0.0]));
            let g = c.fk_frame(&q);
            assert!(
                (f.pos - g.pos).amax() < 1e-12 && (f.rot - g.rot).amax() < 1e-12,
                "{q:?}: {} vs {}",
                f.pos,
                g.pos
            );
        }
        // Re-export and import: same again.
        let back = from_urdf_str(&to_urdf_string(&m), &UrdfImport::default()).unwrap();
        same_kinematics_and_inertia(&m, &back);
    }

    #[test]
    fn bad_urdfs_are_typed_errors() {
        let prismatic = r#"<robot name="p"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
          <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"#;
        assert!(matches!(
            from_urdf_str(prismatic, &UrdfImport::default()),
            Err(UrdfError::UnsupportedJoint { .. })
        ));
        // Joint 1's axis along base x but offset in y: base x never meets it.
        let skew = prismatic.replace("prismatic", "revolute").replace(
            "<axis xyz=\"1 0 0\"/>",
            "<axis xyz=\"1 0 0\"/><origin xyz=\"0 0.2 0.3\"/>",
        );
        let err = from_urdf_str(&skew, &UrdfImport::default()).unwrap_err();
        assert!(matches!(err, UrdfError::NotDhExpressible { .. }), "{err}");
        let no_effort = prismatic
            .replace("prismatic", "revolute")
            .replace("effort=\"1\"", "effort=\"0\"")
            .replace("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"0 0 1\"/>");
        let err = from_urdf_str(&no_effort, &UrdfImport::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains("slide") && err.contains("effort"), "{err}");
        assert!(matches!(
            from_urdf_str("<robot", &UrdfImport::default()),
            Err(UrdfError::Parse(_))
        ));
    }
}

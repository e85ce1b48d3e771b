//! Serial-arm robot models: modified (Craig) D-H rows, joint ranges and limits, and per-link
//! inertial data. A model is an immutable description; plants, kinematics and dynamics
//! read it by `&self`.
//!
//! Units are SI throughout (m, rad, kg, kg·m², N·m, N·m·s/rad); files and CLIs that speak
//! millimetres convert at the edge.
//!
//! Frames (Craig, "Introduction to Robotics", modified D-H): frame `i` is attached to link
//! `i`, its z axis is the axis of joint `i`, and
//! `T_{i-1,i} = Rot_x(alpha_{i-1}) · Trans_x(a_{i-1}) · Rot_z(theta_i + offset_i) · Trans_z(d_i)`.
//! Frame 0 is the fixed base. The tool frame is `T_{n,tool} = tool` (a fixed transform).

use serde::{Deserialize, Serialize};

/// One modified (Craig) D-H row: the transform from frame `i-1` to frame `i`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DhRow {
    /// `alpha_{i-1}`: twist about x_{i-1} (rad).
    pub alpha: f64,
    /// `a_{i-1}`: distance along x_{i-1} (m).
    pub a: f64,
    /// `d_i`: offset along z_i (m).
    pub d: f64,
    /// Constant added to the joint angle: `theta_i = q_i + theta_offset` (rad).
    pub theta_offset: f64,
}

/// Inertial data of one link, in the link's own frame (frame `i`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkInertia {
    /// Mass (kg), > 0.
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, link-frame axes (kg·m²):
    /// `[ixx, iyy, izz, ixy, ixz, iyz]`.
    pub inertia: [f64; 6],
}

impl LinkInertia {
    /// A solid cylinder (rod) of `radius` and `length` whose axis runs along the link
    /// frame's +x from the origin, of uniform `density` (kg/m³).
    pub fn rod_along_x(radius: f64, length: f64, density: f64) -> Self {
        let mass = density * std::f64::consts::PI * radius * radius * length;
        let axial = 0.5 * mass * radius * radius;
        let transverse = mass * (3.0 * radius * radius + length * length) / 12.0;
        Self {
            mass,
            com: [0.5 * length, 0.0, 0.0],
            inertia: [axial, transverse, transverse, 0.0, 0.0, 0.0],
        }
    }

    /// Moment of inertia about the link frame's z axis (the joint axis) through its origin.
    pub fn izz_about_origin(&self) -> f64 {
        let [x, y, _] = self.com;
        self.inertia[2] + self.mass * (x * x + y * y)
    }
}

/// One solid, uniform-density shape in a link frame (coordinates in m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Shape {
    /// A solid circular cylinder (rod) whose axis runs from `from` to `to`.
    Rod {
        /// One end of the axis.
        from: [f64; 3],
        /// The other end of the axis.
        to: [f64; 3],
        /// Radius (m), > 0.
        radius: f64,
    },
    /// A solid sphere.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius (m), > 0.
        radius: f64,
    },
    /// A solid box with edges along the link frame's axes.
    Cuboid {
        /// Centre.
        center: [f64; 3],
        /// Half the edge lengths along x, y, z (m), each > 0.
        half_extents: [f64; 3],
    },
}

impl Shape {
    /// Volume (m³).
    pub fn volume(&self) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Shape::Rod { from, to, radius } => PI * radius * radius * dist(from, to),
            Shape::Sphere { radius, .. } => 4.0 / 3.0 * PI * radius.powi(3),
            Shape::Cuboid {
                half_extents: [x, y, z],
                ..
            } => 8.0 * x * y * z,
        }
    }

    /// Mass (kg), centre of mass and inertia about the centre of mass (link-frame axes,
    /// `[ixx, iyy, izz, ixy, ixz, iyz]`) of this shape at `density` (kg/m³).
    pub fn inertia(&self, density: f64) -> LinkInertia {
        let mass = density * self.volume();
        match *self {
            Shape::Rod { from, to, radius } => {
                let len = dist(from, to);
                let u = if len > 0.0 {
                    [
                        (to[0] - from[0]) / len,
                        (to[1] - from[1]) / len,
                        (to[2] - from[2]) / len,
                    ]
                } else {
                    [0.0, 0.0, 1.0]
                };
                let axial = 0.5 * mass * radius * radius;
                let transverse = mass * (3.0 * radius * radius + len * len) / 12.0;
                // I = transverse (1 - u uᵀ) + axial u uᵀ.
                let t = |a: usize, b: usize| {
                    let delta = if a == b { 1.0 } else { 0.0 };
                    transverse * (delta - u[a] * u[b]) + axial * u[a] * u[b]
                };
                LinkInertia {
                    mass,
                    com: [
                        0.5 * (from[0] + to[0]),
                        0.5 * (from[1] + to[1]),
                        0.5 * (from[2] + to[2]),
                    ],
                    inertia: [t(0, 0), t(1, 1), t(2, 2), t(0, 1), t(0, 2), t(1, 2)],
                }
            }
            Shape::Sphere { center, radius } => {
                let i = 0.4 * mass * radius * radius;
                LinkInertia {
                    mass,
                    com: center,
                    inertia: [i, i, i, 0.0, 0.0, 0.0],
                }
            }
            Shape::Cuboid {
                center,
                half_extents: [x, y, z],
            } => {
                // Edge lengths 2x, 2y, 2z: I_xx = m ((2y)² + (2z)²) / 12.
                let k = mass / 3.0;
                LinkInertia {
                    mass,
                    com: center,
                    inertia: [
                        k * (y * y + z * z),
                        k * (x * x + z * z),
                        k * (x * x + y * y),
                        0.0,
                        0.0,
                        0.0,
                    ],
                }
            }
        }
    }

    fn is_valid(&self) -> bool {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            Shape::Rod { from, to, radius } => {
                finite(from)
                    && finite(to)
                    && *radius > 0.0
                    && radius.is_finite()
                    && dist(*from, *to) > 0.0
            }
            Shape::Sphere { center, radius } => {
                finite(center) && *radius > 0.0 && radius.is_finite()
            }
            Shape::Cuboid {
                center,
                half_extents,
            } => finite(center) && finite(half_extents) && half_extents.iter().all(|h| *h > 0.0),
        }
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
}

/// What a link is made of: simple solid shapes of one density, in the link frame.
///
/// Shapes are summed as if disjoint: where two overlap, the overlap counts twice (keep
/// them apart, or accept the small excess).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkGeometry {
    /// Density (kg/m³), > 0; titanium is [`TITANIUM_DENSITY`].
    pub density: f64,
    /// The shapes, at least one.
    pub shapes: Vec<Shape>,
}

impl LinkGeometry {
    /// Exact mass, centre of mass and inertia about it of the union of the shapes
    /// (parallel-axis theorem). `None` if there are no shapes.
    pub fn inertia(&self) -> Option<LinkInertia> {
        let parts: Vec<LinkInertia> = self
            .shapes
            .iter()
            .map(|s| s.inertia(self.density))
            .collect();
        LinkInertia::combine(&parts)
    }

    /// Checks density and shapes; returns what is wrong.
    pub fn check(&self) -> Result<(), String> {
        if !(self.density > 0.0 && self.density.is_finite()) {
            return Err(format!("geometry density {} must be > 0", self.density));
        }
        if self.shapes.is_empty() {
            return Err("geometry has no shapes".into());
        }
        if let Some(k) = self.shapes.iter().position(|s| !s.is_valid()) {
            return Err(format!(
                "geometry shape {k} has a non-positive size or a non-finite number"
            ));
        }
        Ok(())
    }
}

impl LinkInertia {
    /// The rigid union of several bodies given in one frame: total mass, combined centre of
    /// mass and inertia about it (parallel-axis theorem). `None` if `parts` is empty or
    /// weighs nothing.
    pub fn combine(parts: &[LinkInertia]) -> Option<LinkInertia> {
        let mass: f64 = parts.iter().map(|p| p.mass).sum();
        if parts.is_empty() || !(mass > 0.0) {
            return None;
        }
        let mut com = [0.0; 3];
        for p in parts {
            for k in 0..3 {
                com[k] += p.mass * p.com[k] / mass;
            }
        }
        let mut inertia = [0.0; 6];
        for p in parts {
            let d = [p.com[0] - com[0], p.com[1] - com[1], p.com[2] - com[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            // I_about_com += I_c + m (|d|² 1 - d dᵀ).
            let shift = [
                p.mass * (d2 - d[0] * d[0]),
                p.mass * (d2 - d[1] * d[1]),
                p.mass * (d2 - d[2] * d[2]),
                -p.mass * d[0] * d[1],
                -p.mass * d[0] * d[2],
                -p.mass * d[1] * d[2],
            ];
            for k in 0..6 {
                inertia[k] += p.inertia[k] + shift[k];
            }
        }
        Some(LinkInertia { mass, com, inertia })
    }
}

/// One revolute joint and the link it moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Name, for reports and files.
    pub name: String,
    /// Where the joint sits relative to the previous frame.
    pub dh: DhRow,
    /// Allowed range of `q_i` (rad), `range[0] < range[1]`.
    pub range: [f64; 2],
    /// Viscous joint damping (N·m·s/rad), >= 0.
    pub damping: f64,
    /// Armature: reflected motor inertia added on the joint axis (kg·m²), >= 0.
    pub armature: f64,
    /// Largest torque the drive delivers (N·m), > 0.
    pub torque_limit: f64,
    /// Largest joint speed (rad/s), > 0.
    pub speed_limit: f64,
    /// The link this joint moves.
    pub link: LinkInertia,
    /// Simple solid shapes the link is made of, in the link frame, if known. When present,
    /// [`LinkGeometry::inertia`] gives `link` exactly (the built-in models are made this way);
    /// plants may use the shapes as colliders or visuals. Default: `None`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometry: Option<LinkGeometry>,
}

/// A serial chain of revolute joints from a fixed base to a tool.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmModel {
    /// Name, for reports and files.
    pub name: String,
    /// Joints from the base outwards.
    pub joints: Vec<Joint>,
    /// Tool frame in the last link's frame: translation (m) along the last frame's axes.
    pub tool: [f64; 3],
    /// Tool frame orientation in the last link's frame, as URDF roll-pitch-yaw (rad):
    /// `R = Rz(yaw) · Ry(pitch) · Rx(roll)`, applied after the translation `tool`.
    /// Default `[0, 0, 0]` (tool axes parallel to the last link frame's).
    #[serde(default)]
    pub tool_rpy: [f64; 3],
}

/// Why a model is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A field is out of its allowed range.
    #[error("`ArmModel` {model}: joint {joint} ({name}): {what}")]
    BadJoint {
        /// Model name.
        model: String,
        /// Joint index (0-based).
        joint: usize,
        /// Joint name.
        name: String,
        /// What is wrong and what is allowed.
        what: String,
    },
    /// The model has no joints, or more than the wire protocol carries.
    #[error("`ArmModel` {model}: {what}")]
    BadShape {
        /// Model name.
        model: String,
        /// What is wrong.
        what: String,
    },
}

/// Density of titanium used by the built-in models (kg/m³), §3.1.
pub const TITANIUM_DENSITY: f64 = 4500.0;

impl ArmModel {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Checks every field; returns the first problem found.
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.joints.is_empty() || self.joints.len() > cosim_bus::MAX_DOF {
            return Err(ModelError::BadShape {
                model: self.name.clone(),
                what: format!(
                    "has {} joints; 1 to {} are supported",
                    self.joints.len(),
                    cosim_bus::MAX_DOF
                ),
            });
        }
        for (i, j) in self.joints.iter().enumerate() {
            let bad = |what: String| ModelError::BadJoint {
                model: self.name.clone(),
                joint: i,
                name: j.name.clone(),
                what,
            };
            let finite = [
                j.dh.alpha,
                j.dh.a,
                j.dh.d,
                j.dh.theta_offset,
                j.range[0],
                j.range[1],
            ]
            .iter()
            .chain(j.link.com.iter())
            .chain(j.link.inertia.iter())
            .all(|v| v.is_finite());
            if !finite {
                return Err(bad("has a non-finite number".into()));
            }
            if !(j.range[0] < j.range[1]) {
                return Err(bad(format!(
                    "range [{}, {}] must have min < max",
                    j.range[0], j.range[1]
                )));
            }
            if !(j.damping >= 0.0) || !(j.armature >= 0.0) {
                return Err(bad("damping and armature must be >= 0".into()));
            }
            if !(j.torque_limit > 0.0) || !(j.speed_limit > 0.0) {
                return Err(bad("torque_limit and speed_limit must be > 0".into()));
            }
            if let Some(g) = &j.geometry {
                g.check().map_err(bad)?;
            }
            let [ixx, iyy, izz, ..] = j.link.inertia;
            if !(j.link.mass > 0.0) || !(ixx > 0.0 && iyy > 0.0 && izz > 0.0) {
                return Err(bad("link mass and principal inertias must be > 0".into()));
            }
        }
        if !self
            .tool
            .iter()
            .chain(self.tool_rpy.iter())
            .all(|v| v.is_finite())
        {
            return Err(ModelError::BadShape {
                model: self.name.clone(),
                what: "tool has a non-finite number".into(),
            });
        }
        Ok(())
    }

    /// The single-joint arm of the paper's title: one titanium rod (radius 20 mm, length
    /// 300 mm, 4500 kg/m³, 1.70 kg) on a revolute joint about the vertical axis, no gravity,
    /// damping 0.05 N·m·s/rad, armature 0.01 kg·m², torque limit 20 N·m, range ±π.
    pub fn single_joint() -> Self {
        Self {
            name: "single-joint".into(),
            joints: vec![Joint {
                name: "joint1".into(),
                dh: DhRow {
                    alpha: 0.0,
                    a: 0.0,
                    d: 0.0,
                    theta_offset: 0.0,
                },
                range: [-std::f64::consts::PI, std::f64::consts::PI],
                damping: 0.05,
                armature: 0.01,
                torque_limit: 20.0,
                speed_limit: 6.0,
                link: LinkInertia::rod_along_x(0.02, 0.3, TITANIUM_DENSITY),
                geometry: None,
            }],
            tool: [0.3, 0.0, 0.0],
            tool_rpy: [0.0; 3],
        }
    }
}

/// The armature (reflected motor inertia, kg·m²) of [`ArmModel::paper_6dof`], joints 1-6.
pub const PAPER_6DOF_ARMATURE: [f64; 6] = [0.3, 0.3, 0.2, 0.05, 0.05, 0.05];
/// The viscous joint damping (N·m·s/rad) of [`ArmModel::paper_6dof`], joints 1-6.
pub const PAPER_6DOF_DAMPING: [f64; 6] = [2.0, 2.0, 1.0, 0.2, 0.2, 0.2];
/// The torque limits (N·m) of [`ArmModel::paper_6dof`], joints 1-6.
pub const PAPER_6DOF_TORQUE_LIMIT: [f64; 6] = [20.0, 20.0, 10.0, 2.0, 2.0, 2.0];
/// The speed limits (rad/s) of [`ArmModel::paper_6dof`], joints 1-6.
pub const PAPER_6DOF_SPEED_LIMIT: [f64; 6] = [3.0, 3.0, 3.0, 6.0, 6.0, 6.0];

impl ArmModel {
    /// The paper's 6-DOF arm (§2.1, Table 1), as read in docs/paper.md, readings 1-2: modified D-H
    /// `alpha_{i-1} = 0, -90, 0, -90, +90, -90` deg, `a_{i-1} = 0, 60, 300, 100, 0, 0` mm,
    /// `d_i = 0, 0, 0, 350, 0, 0` mm, no theta offsets, tool 85 mm along z6, joint ranges
    /// from Table 1 (±180, -160..45, ±80, ±180, ±90, ±270 deg).
    ///
    /// Links are titanium (4500 kg/m³, §3.1) made of simple shapes (link frames, mm):
    /// 1 a shoulder block 120 × 80 × 60 centred at (30, 0, -30); 2 a rod r 30 from the
    /// shoulder to the elbow (0 → 300 along x2); 3 a rod r 25 along the elbow offset
    /// (0 → 100 along x3) and the first half of the forearm, a rod r 25 from (100, 25, 0) to
    /// (100, 175, 0); 4 the second half of the forearm, a rod r 20 from z4 = -175 to -30;
    /// 5 the wrist, a sphere r 30 at the wrist centre; 6 the flange and tool, a rod r 15 from
    /// z6 = 30 to 85. Masses, centres and inertias are computed from the shapes exactly.
    ///
    /// Drives: armature [`PAPER_6DOF_ARMATURE`], damping [`PAPER_6DOF_DAMPING`], torque
    /// limits [`PAPER_6DOF_TORQUE_LIMIT`], speed limits [`PAPER_6DOF_SPEED_LIMIT`]; see
    /// ROBOTICS.md for why.
    pub fn paper_6dof() -> Self {
        use std::f64::consts::FRAC_PI_2;
        let deg = std::f64::consts::PI / 180.0;
        let rod = |from: [f64; 3], to: [f64; 3], radius: f64| Shape::Rod { from, to, radius };
        let rows = [
            (0.0, 0.0, 0.0, [-180.0, 180.0]),
            (-FRAC_PI_2, 0.060, 0.0, [-160.0, 45.0]),
            (0.0, 0.300, 0.0, [-80.0, 80.0]),
            (-FRAC_PI_2, 0.100, 0.350, [-180.0, 180.0]),
            (FRAC_PI_2, 0.0, 0.0, [-90.0, 90.0]),
            (-FRAC_PI_2, 0.0, 0.0, [-270.0, 270.0]),
        ];
        let shapes: [Vec<Shape>; 6] = [
            vec![Shape::Cuboid {
                center: [0.03, 0.0, -0.03],
                half_extents: [0.06, 0.04, 0.03],
            }],
            vec![rod([0.0; 3], [0.3, 0.0, 0.0], 0.03)],
            vec![
                rod([0.0; 3], [0.1, 0.0, 0.0], 0.025),
                rod([0.1, 0.025, 0.0], [0.1, 0.175, 0.0], 0.025),
            ],
            vec![rod([0.0, 0.0, -0.175], [0.0, 0.0, -0.03], 0.02)],
            vec![Shape::Sphere {
                center: [0.0; 3],
                radius: 0.03,
            }],
            vec![rod([0.0, 0.0, 0.03], [0.0, 0.0, 0.085], 0.015)],
        ];
        let joints = rows
            .iter()
            .zip(shapes)
            .enumerate()
            .map(|(i, (&(alpha, a, d, range), shapes))| {
                let geometry = LinkGeometry {
                    density: TITANIUM_DENSITY,
                    shapes,
                };
                Joint {
                    name: format!("joint{}", i + 1),
                    dh: DhRow {
                        alpha,
                        a,
                        d,
                        theta_offset: 0.0,
                    },
                    range: [range[0] * deg, range[1] * deg],
                    damping: PAPER_6DOF_DAMPING[i],
                    armature: PAPER_6DOF_ARMATURE[i],
                    torque_limit: PAPER_6DOF_TORQUE_LIMIT[i],
                    speed_limit: PAPER_6DOF_SPEED_LIMIT[i],
                    link: geometry.inertia().expect("built-in geometry has shapes"),
                    geometry: Some(geometry),
                }
            })
            .collect();
        Self {
            name: "paper-6dof".into(),
            joints,
            tool: [0.0, 0.0, 0.085],
            tool_rpy: [0.0; 3],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_joint_is_valid_and_weighs_what_titanium_weighs() {
        let m = ArmModel::single_joint();
        m.validate().unwrap();
        let link = m.joints[0].link;
        assert!((link.mass - 4500.0 * std::f64::consts::PI * 0.02 * 0.02 * 0.3).abs() < 1e-12);
        // Rod about its end: m (L²/3 + r²/4).
        let expect = link.mass * (0.09 / 3.0 + 0.0004 / 4.0);
        assert!((link.izz_about_origin() - expect).abs() < 1e-12);
    }

    #[test]
    fn validate_names_the_bad_field() {
        let mut m = ArmModel::single_joint();
        m.joints[0].range = [1.0, -1.0];
        let err = m.validate().unwrap_err().to_string();
        assert!(err.contains("joint 0") && err.contains("range"), "{err}");
    }
}

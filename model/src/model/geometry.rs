//! Link mass properties: the inertial data of a link ([`LinkInertia`]), the solid shapes a
//! link can be made of ([`Shape`]) and their union ([`LinkGeometry`]), with exact masses,
//! centres and inertia tensors (parallel-axis theorem).

use serde::{Deserialize, Serialize};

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
    /// No mass: a link whose inertial is unknown (kinematics works, dynamics refuses it).
    pub const NONE: LinkInertia = LinkInertia {
        mass: 0.0,
        com: [0.0; 3],
        inertia: [0.0; 6],
    };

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
///
/// Its serde form, `kind = "rod" | "sphere" | "cuboid"` and the fields, unknown fields
/// rejected, is also what model files write (in mm, through [`Shape::scaled`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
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
    /// The same shape with every length (ends, centre, radius, half extents) multiplied by
    /// `k`: a change of length unit, e.g. `k = 1e-3` from mm to m.
    pub fn scaled(&self, k: f64) -> Shape {
        let scale3 = |v: [f64; 3]| [v[0] * k, v[1] * k, v[2] * k];
        match *self {
            Shape::Rod { from, to, radius } => Shape::Rod {
                from: scale3(from),
                to: scale3(to),
                radius: radius * k,
            },
            Shape::Sphere { center, radius } => Shape::Sphere {
                center: scale3(center),
                radius: radius * k,
            },
            Shape::Cuboid {
                center,
                half_extents,
            } => Shape::Cuboid {
                center: scale3(center),
                half_extents: scale3(half_extents),
            },
        }
    }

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
    /// Density (kg/m³), > 0; titanium is [`TITANIUM_DENSITY`](super::TITANIUM_DENSITY).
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
        if parts.is_empty() || mass.is_nan() || mass <= 0.0 {
            return None;
        }
        let mut com = [0.0; 3];
        for p in parts {
            for (c, pc) in com.iter_mut().zip(p.com) {
                *c += p.mass * pc / mass;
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

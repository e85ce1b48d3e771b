//! [`Chain`]: an [`ArmModel`]'s kinematics, precomputed for fast forward kinematics
//! (the paper's Eq. 1-3) and the geometric Jacobian, with no allocation per call.

use super::frame::Frame;
use crate::model::{ArmModel, JointPlacement, ModelError};
use nalgebra::{Isometry3, Matrix6xX, Vector3, Vector6};

/// Largest number of joints a chain holds ([`crate::MAX_JOINTS`]).
pub const MAX_JOINTS: usize = crate::MAX_JOINTS;

/// One link transform's constants: `T_{i-1,i} = Rot_x(α) Trans_x(a) Rot_z(q + offset) Trans_z(d)`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct DhLink {
    ca: f64,
    sa: f64,
    a: f64,
    d: f64,
    offset: f64,
}

/// One joint's placement, as the FK step uses it: a D-H row (the paper's arms, with the
/// arithmetic they always had) or any rigid transform followed by the turn about z.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Link {
    Dh(DhLink),
    Origin(Frame),
}

/// The kinematic description of a serial arm: joint placements, tool transform and joint ranges,
/// read once from an [`ArmModel`]. Immutable; every method takes `&self`.
///
/// ```
/// use cosim_model::kinematics::Chain;
/// use cosim_model::model::ArmModel;
/// let chain = Chain::new(&ArmModel::paper_6dof()).unwrap();
/// let tool = chain.fk(&[0.0; 6]);
/// // q = 0: the tool is 60 + 300 + 100 mm out along x and 350 + 85 mm down.
/// assert!((tool.translation.vector - nalgebra::Vector3::new(0.46, 0.0, -0.435)).norm() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    links: Vec<Link>,
    tool: Frame,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Chain {
    /// Reads the kinematics of `model` (its kinematics validated first: limits and
    /// inertials may be missing).
    pub fn new(model: &ArmModel) -> Result<Self, ModelError> {
        model.validate_kinematics()?;
        let links = model
            .joints
            .iter()
            .map(|j| match j.placement {
                JointPlacement::Dh(r) => Link::Dh(DhLink {
                    ca: r.alpha.cos(),
                    sa: r.alpha.sin(),
                    a: r.a,
                    d: r.d,
                    offset: r.theta_offset,
                }),
                JointPlacement::Origin { .. } => Link::Origin(j.placement.frame()),
            })
            .collect();
        Ok(Self {
            links,
            tool: Frame::from_xyz_rpy(model.tool, model.tool_rpy),
            lower: model.joints.iter().map(|j| j.range[0]).collect(),
            upper: model.joints.iter().map(|j| j.range[1]).collect(),
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// Lower joint limits (rad).
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper joint limits (rad).
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// The middle of each joint's range.
    pub fn mid_range(&self) -> Vec<f64> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(l, u)| 0.5 * (l + u))
            .collect()
    }

    /// Whether every `q_i` lies within its range (inclusive).
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof()
            && q.iter()
                .zip(self.lower.iter().zip(&self.upper))
                .all(|(q, (l, u))| *l <= *q && *q <= *u)
    }

    /// The tool transform in the last link frame.
    pub fn tool(&self) -> Frame {
        self.tool
    }

    /// Upper bound of the distance from frame 1's origin the tool point can reach:
    /// the sum of every `|a|`, `|d|` (or origin offset) after joint 1 and the tool offset.
    pub fn reach(&self) -> f64 {
        self.links
            .iter()
            .skip(1)
            .map(|l| match l {
                Link::Dh(l) => l.a.abs() + l.d.abs(),
                Link::Origin(f) => f.pos.norm(),
            })
            .sum::<f64>()
            + self.tool.pos.norm()
    }

    /// Frame 1's origin (on joint 1's axis) in the base frame; it does not move with `q`.
    pub fn shoulder(&self) -> Vector3<f64> {
        match self.links.first() {
            Some(Link::Dh(l)) => Vector3::new(l.a, -l.sa * l.d, l.ca * l.d),
            Some(Link::Origin(f)) => f.pos,
            None => Vector3::zeros(),
        }
    }

    /// Composes one joint's transform at angle `q` onto `f`.
    #[inline(always)]
    fn step(f: &Frame, l: &Link, q: f64) -> Frame {
        match l {
            Link::Dh(l) => Self::dh_step(f, l, q),
            Link::Origin(o) => {
                let g = f.compose(o);
                let (s, c) = q.sin_cos();
                let x = g.rot.column(0).into_owned();
                let y = g.rot.column(1).into_owned();
                Frame {
                    rot: nalgebra::Matrix3::from_columns(&[
                        x * c + y * s,
                        y * c - x * s,
                        g.rot.column(2).into_owned(),
                    ]),
                    pos: g.pos,
                }
            }
        }
    }

    /// Composes one D-H link transform onto `f` (the paper's Eq. 1, unrolled).
    #[inline(always)]
    fn dh_step(f: &Frame, l: &DhLink, q: f64) -> Frame {
        let (s, c) = (q + l.offset).sin_cos();
        let x = f.rot.column(0).into_owned();
        let y = f.rot.column(1).into_owned();
        let z = f.rot.column(2).into_owned();
        let w = y * l.ca + z * l.sa;
        let z2 = z * l.ca - y * l.sa;
        let x2 = x * c + w * s;
        let y2 = w * c - x * s;
        Frame {
            rot: nalgebra::Matrix3::from_columns(&[x2, y2, z2]),
            pos: f.pos + x * l.a + z2 * l.d,
        }
    }

    /// Tool frame in the base frame at joint angles `q` (rad), Eq. 3: `0_T_T = 0_1T ... n_T T`.
    /// Missing trailing angles count as 0, extra ones are ignored.
    #[inline]
    pub fn fk_frame(&self, q: &[f64]) -> Frame {
        let mut f = Frame::identity();
        for (i, l) in self.links.iter().enumerate() {
            f = Self::step(&f, l, q.get(i).copied().unwrap_or(0.0));
        }
        f.compose(&self.tool)
    }

    /// The tool point (the position of [`fk_frame`](Self::fk_frame)) at `L` lanes of
    /// joint angles at once, `q[l]` lane `l`'s: bit-identical to `fk_frame(q[l]).pos`.
    ///
    /// Each lane goes through the operations of [`fk_frame`](Self::fk_frame) in the same
    /// order (the same `sin_cos`, each vector component's products and sums as nalgebra
    /// forms them), laid out lane-minor so that the arithmetic runs on vectors of lanes;
    /// only the tool's rotation, which the point does not need, is not formed. A chain
    /// with an origin-frame joint takes [`fk_frame`](Self::fk_frame) per lane.
    pub fn tool_points<const L: usize>(&self, q: [&[f64]; L]) -> [Vector3<f64>; L] {
        if self.has_origin_links() {
            return q.map(|q| self.fk_frame(q).pos);
        }
        self.dh_tool_points(|i, k, offset| (q[k].get(i).copied().unwrap_or(0.0) + offset).sin_cos())
    }

    /// [`tool_points`](Self::tool_points) from each lane's `sin` and `cos` of every
    /// joint's `q + offset` instead of its angles (pairs, `2 * dof` per lane, as a plant
    /// sends them in `cosim_bus::StateBatch::sin_cos`): bit-identical to `tool_points` at
    /// the angles they are `f64::sin_cos` of, without the trigonometry. `None` for a chain
    /// with an origin-frame joint (its frames need the angles) or a lane given fewer than
    /// `2 * dof` values.
    pub fn tool_points_from_sin_cos<const L: usize>(
        &self,
        sin_cos: [&[f64]; L],
    ) -> Option<[Vector3<f64>; L]> {
        if self.has_origin_links() || sin_cos.iter().any(|sc| sc.len() < 2 * self.links.len()) {
            return None;
        }
        Some(self.dh_tool_points(|i, k, _| (sin_cos[k][2 * i], sin_cos[k][2 * i + 1])))
    }

    /// Whether a joint is placed by an origin frame rather than a D-H row.
    fn has_origin_links(&self) -> bool {
        self.links.iter().any(|l| matches!(l, Link::Origin(_)))
    }

    /// The tool points of `L` lanes of an all-D-H chain, lane-minor, `trig(i, k, offset)`
    /// giving `(sin, cos)` of lane `k`'s joint `i` at `q + offset`.
    #[inline(always)]
    fn dh_tool_points<const L: usize>(
        &self,
        trig: impl Fn(usize, usize, f64) -> (f64, f64),
    ) -> [Vector3<f64>; L] {
        // rot[c][r][l]: column c, row r of lane l's rotation; pos[r][l].
        let mut rot = [[[0.0f64; L]; 3]; 3];
        for (c, col) in rot.iter_mut().enumerate() {
            col[c] = [1.0; L];
        }
        let mut pos = [[0.0f64; L]; 3];
        for (i, l) in self.links.iter().enumerate() {
            let Link::Dh(l) = l else {
                continue; // never: origin-frame chains returned above
            };
            let (mut s, mut c) = ([0.0f64; L], [0.0f64; L]);
            for k in 0..L {
                (s[k], c[k]) = trig(i, k, l.offset);
            }
            let [x, y, z] = rot;
            let mut next = [[[0.0f64; L]; 3]; 3];
            for r in 0..3 {
                for k in 0..L {
                    // `dh_step`, component `r` of lane `k`.
                    let w = y[r][k] * l.ca + z[r][k] * l.sa;
                    let z2 = z[r][k] * l.ca - y[r][k] * l.sa;
                    next[0][r][k] = x[r][k] * c[k] + w * s[k];
                    next[1][r][k] = w * c[k] - x[r][k] * s[k];
                    next[2][r][k] = z2;
                    pos[r][k] = pos[r][k] + x[r][k] * l.a + z2 * l.d;
                }
            }
            rot = next;
        }
        // `f.compose(&tool).pos`: `f.pos + f.rot * tool.pos`, the product summed column
        // by column as nalgebra's matrix-vector product does.
        let t = self.tool.pos;
        std::array::from_fn(|k| {
            let p: [f64; 3] = std::array::from_fn(|r| {
                let m = (rot[0][r][k] * t.x + rot[1][r][k] * t.y) + rot[2][r][k] * t.z;
                pos[r][k] + m
            });
            Vector3::new(p[0], p[1], p[2])
        })
    }

    /// Tool frame in the base frame at `q`, as an isometry.
    pub fn fk(&self, q: &[f64]) -> Isometry3<f64> {
        self.fk_frame(q).to_isometry()
    }

    /// Every link frame `0_T_i` (i = 1..n) into `out[..n]`, and the tool frame as the return
    /// value. `out` must hold at least [`Chain::dof`] frames.
    pub fn fk_all(&self, q: &[f64], out: &mut [Frame]) -> Frame {
        let mut f = Frame::identity();
        for (i, l) in self.links.iter().enumerate() {
            f = Self::step(&f, l, q.get(i).copied().unwrap_or(0.0));
            out[i] = f;
        }
        f.compose(&self.tool)
    }

    /// Geometric Jacobian at `q` (base frame, tool point) into `cols[..n]`, column `i` being
    /// `[z_i × (p_tool - o_i); z_i]`; returns the tool frame. No allocation.
    /// `cols` must hold at least [`Chain::dof`] columns.
    #[inline]
    pub fn jacobian_into(&self, q: &[f64], cols: &mut [Vector6<f64>]) -> Frame {
        let mut frames = [Frame::identity(); MAX_JOINTS];
        let n = self.dof();
        let tool = self.fk_all(q, &mut frames[..n]);
        for (col, f) in cols.iter_mut().zip(&frames[..n]) {
            let z = f.rot.column(2).into_owned();
            let v = z.cross(&(tool.pos - f.pos));
            *col = Vector6::new(v.x, v.y, v.z, z.x, z.y, z.z);
        }
        tool
    }

    /// Geometric Jacobian at `q` as a 6 × n matrix (rows: linear velocity of the tool point,
    /// then angular velocity, both in the base frame).
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        let mut cols = [Vector6::zeros(); MAX_JOINTS];
        let n = self.dof();
        self.jacobian_into(q, &mut cols[..n]);
        Matrix6xX::from_columns(&cols[..n])
    }

    /// The chain as plain numbers, for a process that computes forward kinematics without
    /// the model (the controller's tool-path check): `[n, link 1 .. link n, tool]`, each
    /// link [`WIRE_LINK`] values (a kind, 0 = D-H row `cos α, sin α, a, d, offset` then
    /// zeros, 1 = origin frame: rotation column-major then translation), the tool a frame
    /// (12 values). The joint ranges are not carried.
    pub fn to_wire(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(1 + WIRE_LINK * self.dof() + 12);
        out.push(self.dof() as f64);
        for l in &self.links {
            let mut v = [0.0; WIRE_LINK];
            match l {
                Link::Dh(d) => v[..6].copy_from_slice(&[0.0, d.ca, d.sa, d.a, d.d, d.offset]),
                Link::Origin(f) => {
                    v[0] = 1.0;
                    write_frame(f, &mut v[1..]);
                }
            }
            out.extend_from_slice(&v);
        }
        let mut tool = [0.0; 12];
        write_frame(&self.tool, &mut tool);
        out.extend_from_slice(&tool);
        out
    }

    /// The chain [`Chain::to_wire`] wrote, checked before anything is indexed: a count
    /// of 1 to [`MAX_JOINTS`] joints, the length it implies, known link kinds, finite
    /// values. Its joint ranges are unbounded.
    pub fn from_wire(values: &[f64]) -> Result<Self, String> {
        let Some(&n) = values.first() else {
            return Err("the kinematics are empty".into());
        };
        if !(n >= 1.0 && n <= MAX_JOINTS as f64 && n.fract() == 0.0) {
            return Err(format!(
                "the kinematics name {n} joints; 1 to {MAX_JOINTS} are allowed"
            ));
        }
        let n = n as usize;
        let want = wire_len(n);
        if values.len() != want {
            return Err(format!(
                "the kinematics of {n} joints hold {} values, not {want}",
                values.len()
            ));
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(format!("the kinematics hold a non-finite value ({v})"));
        }
        let mut links = Vec::with_capacity(n);
        for (i, v) in values[1..1 + WIRE_LINK * n]
            .chunks_exact(WIRE_LINK)
            .enumerate()
        {
            links.push(match v[0] {
                0.0 => Link::Dh(DhLink {
                    ca: v[1],
                    sa: v[2],
                    a: v[3],
                    d: v[4],
                    offset: v[5],
                }),
                1.0 => Link::Origin(read_frame(&v[1..])),
                k => return Err(format!("joint {} of the kinematics has kind {k}", i + 1)),
            });
        }
        Ok(Self {
            links,
            tool: read_frame(&values[1 + WIRE_LINK * n..]),
            lower: vec![f64::NEG_INFINITY; n],
            upper: vec![f64::INFINITY; n],
        })
    }
}

/// Values per link in [`Chain::to_wire`]: a kind and a frame's 12 numbers.
pub const WIRE_LINK: usize = 13;

/// Length of [`Chain::to_wire`] for `n` joints.
pub const fn wire_len(n: usize) -> usize {
    1 + WIRE_LINK * n + 12
}

/// The longest [`Chain::to_wire`]: that of [`MAX_JOINTS`] joints.
pub const MAX_WIRE_LEN: usize = wire_len(MAX_JOINTS);

fn write_frame(f: &Frame, out: &mut [f64]) {
    out[..9].copy_from_slice(f.rot.as_slice());
    out[9..12].copy_from_slice(f.pos.as_slice());
}

fn read_frame(v: &[f64]) -> Frame {
    Frame {
        rot: nalgebra::Matrix3::from_column_slice(&v[..9]),
        pos: Vector3::new(v[9], v[10], v[11]),
    }
}

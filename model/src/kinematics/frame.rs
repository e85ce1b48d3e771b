//! [`Frame`]: a rigid transform held as a rotation matrix and a translation, the form
//! forward kinematics composes fastest; and the pose error (twist) between two frames.

use nalgebra::{
    Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6,
};

/// `|RᵀR - 1|` (largest entry) below which a matrix is a rotation to rounding and is used
/// as given.
pub const ROTATION_EXACT: f64 = 1e-12;

/// A rigid transform `x ↦ rot · x + pos` (rotation matrix, translation in m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Rotation matrix (orthonormal, det +1).
    pub rot: Matrix3<f64>,
    /// Translation (m).
    pub pos: Vector3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Self::identity()
    }
}

impl Frame {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }
    }

    /// A translation `pos` followed by the URDF roll-pitch-yaw rotation
    /// `Rz(yaw) · Ry(pitch) · Rx(roll)`.
    pub fn from_xyz_rpy(pos: [f64; 3], rpy: [f64; 3]) -> Self {
        let rot = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
        Self {
            rot,
            pos: Vector3::from(pos),
        }
    }

    /// URDF roll-pitch-yaw of `rot` (inverse of [`Frame::from_xyz_rpy`]).
    pub fn rpy(&self) -> [f64; 3] {
        let (r, p, y) = Rotation3::from_matrix_unchecked(self.rot).euler_angles();
        [r, p, y]
    }

    /// `self · other`.
    #[inline]
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            rot: self.rot * other.rot,
            pos: self.pos + self.rot * other.pos,
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Frame {
        let rt = self.rot.transpose();
        Frame {
            rot: rt,
            pos: -(rt * self.pos),
        }
    }

    /// As an nalgebra isometry.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rot));
        Isometry3::from_parts(Translation3::from(self.pos), q)
    }

    /// From an nalgebra isometry.
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self {
            rot: iso.rotation.to_rotation_matrix().into_inner(),
            pos: iso.translation.vector,
        }
    }

    /// As a homogeneous 4×4 matrix.
    pub fn to_matrix4(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.pos);
        m
    }

    /// From the rows of a homogeneous 4×4 matrix, translation scaled by `scale` (e.g. 1e-3
    /// for millimetres); see [`Frame::from_matrix4`].
    pub fn from_rows(rows: &[[f64; 4]; 4], scale: f64) -> Option<Self> {
        let mut m = Matrix4::from_fn(|r, c| rows[r][c]);
        for r in 0..3 {
            m[(r, 3)] *= scale;
        }
        Self::from_matrix4(&m)
    }

    /// The rows of the homogeneous 4×4 matrix, translation scaled by `scale`.
    pub fn to_rows(&self, scale: f64) -> [[f64; 4]; 4] {
        let m = self.to_matrix4();
        std::array::from_fn(|r| {
            std::array::from_fn(|c| {
                if c == 3 && r < 3 {
                    m[(r, c)] * scale
                } else {
                    m[(r, c)]
                }
            })
        })
    }

    /// From a homogeneous 4×4 matrix whose top-left 3×3 block is a rotation; `None` if the
    /// block is not orthonormal with det +1 to `1e-6`, or the last row is not `0 0 0 1`.
    /// A block orthonormal to [`ROTATION_EXACT`] is used as given; one within `1e-6` is
    /// replaced by its nearest rotation (the polar factor of its SVD).
    pub fn from_matrix4(m: &Matrix4<f64>) -> Option<Self> {
        let rot: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        let pos: Vector3<f64> = m.fixed_view::<3, 1>(0, 3).into_owned();
        let orth = (rot.transpose() * rot - Matrix3::identity()).amax();
        let last_ok = m[(3, 0)] == 0.0 && m[(3, 1)] == 0.0 && m[(3, 2)] == 0.0 && m[(3, 3)] == 1.0;
        if !m.iter().all(|v| v.is_finite())
            || orth > 1e-6
            || (rot.determinant() - 1.0).abs() > 1e-6
            || !last_ok
        {
            return None;
        }
        if orth <= ROTATION_EXACT {
            // A rotation to rounding: used as given, so the IK solves exactly this target.
            return Some(Self { rot, pos });
        }
        // A rotation to 1e-6 but not to rounding (printed digits): its nearest rotation,
        // the polar factor `U Vᵀ` of its SVD (exact, unlike an iteration from the
        // identity, which can stop short near 180 degrees).
        let svd = rot.svd(true, true);
        let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
            return None;
        };
        let rot = u * v_t;
        if rot.determinant() <= 0.0 {
            return None;
        }
        Some(Self { rot, pos })
    }
}

/// The rotation vector (axis · angle, rad) of the rotation matrix `r`: the inverse of the
/// exponential map, accurate near 0 and near π.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
    let c = 0.5 * (r.trace() - 1.0);
    let s = v.norm();
    let theta = s.atan2(c);
    if c > -0.99 {
        // θ/sin θ → 1 as θ → 0.
        if s < 1e-300 {
            return Vector3::zeros();
        }
        return v * (theta / s);
    }
    // Near π: R ≈ 2 k kᵀ - 1, so the axis is the largest column of (R + 1)/2.
    let b = 0.5 * (r + Matrix3::identity());
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let mut axis: Vector3<f64> = b.column(k).into_owned() / b[(k, k)].max(1e-300).sqrt();
    axis /= axis.norm().max(1e-300);
    if axis.dot(&v) < 0.0 {
        axis = -axis;
    }
    axis * theta
}

/// The pose error from `current` to `target`, in the base frame: `[p_t - p; log(R_t Rᵀ)]`,
/// the `D = [d; δ]` of the paper's Eq. 4 and 11 (expressed in the base rather than the
/// tool frame, so it pairs with a base-frame Jacobian).
#[inline]
pub fn pose_error(current: &Frame, target: &Frame) -> Vector6<f64> {
    let dp = target.pos - current.pos;
    let dr = rotation_log(&(target.rot * current.rot.transpose()));
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

//! Closed-form IK for six-joint chains with a spherical wrist (the last three axes meet
//! in one point) and parallel second and third axes: the paper's arm, the ABB IRB140,
//! the KUKA KR16 and KR210, the Puma 560. Detected from the joint axes, not from a name.
//!
//! In product-of-exponentials form (every axis `h_i` through a point `p_i` at `q = 0`,
//! `g0` the tool at `q = 0`), `g(q) = E1(q1) ... E6(q6) g0`. The wrist centre `w` is
//! fixed by `E4..E6`, so the target's wrist centre `w_t = g_t g0⁻¹ w` depends on
//! `q1..q3` alone:
//! - `q1` (subproblem 4): rotations about axes 2 and 3 (parallel) keep the wrist centre's
//!   component along `h2`, so `h2 · E1⁻¹ w_t` is known;
//! - `q3` (subproblem 3): rotation about axis 2 keeps the distance to axis 2's point;
//! - `q2` (subproblem 1): the remaining rotation about axis 2;
//! - `q5` (subproblem 4), then `q4` and `q6` (subproblem 1) from the wrist's rotation
//!   `R4 R5 R6 = (R1 R2 R3)ᵀ R_t R0ᵀ`.
//!
//! Up to 8 branches (two `q1`, two `q3`, two `q5`). A singular case leaves one angle free
//! (the wrist centre on axis 1: `q1`; axes 4 and 6 in line, `q5 = 0`: `q4`); the free
//! angle takes the seed's value, and the other angles follow from it.

use super::subproblems::{rotate, sp1, sp3, sp4, Angles};
use crate::kinematics::chain::Chain;
use crate::kinematics::frame::Frame;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// How far (m, and rad for parallel axes) the geometry may be from the ideal for the
/// closed form to be used; the answers are then checked by FK and polished if they miss.
const GEOMETRY_TOL: f64 = 1e-6;
/// Below this the geometry is ideal to rounding ([`ClosedForm::is_exact`]).
const EXACT_TOL: f64 = 1e-12;

/// The closed-form solver of one chain (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedForm {
    h: [Vector3<f64>; 6],
    p: [Vector3<f64>; 6],
    g0: Frame,
    wrist: Vector3<f64>,
    exact: bool,
}

/// Why a chain has no closed form here, in words.
pub fn why_not(chain: &Chain) -> Option<String> {
    ClosedForm::check(chain).err()
}

impl ClosedForm {
    /// The solver, if the chain has six joints, a spherical wrist and parallel axes 2
    /// and 3 (within 1e-6 m or rad).
    pub fn new(chain: &Chain) -> Option<Self> {
        Self::check(chain).ok()
    }

    fn check(chain: &Chain) -> Result<Self, String> {
        if chain.dof() != 6 {
            return Err(format!("it has {} joints, not 6", chain.dof()));
        }
        let mut frames = [Frame::identity(); 6];
        let g0 = chain.fk_all(&[0.0; 6], &mut frames);
        let h = frames.map(|f| f.rot.column(2).into_owned());
        let p = frames.map(|f| f.pos);
        if h[1].cross(&h[2]).norm() > GEOMETRY_TOL {
            return Err("axes 2 and 3 are not parallel".into());
        }
        if h[0].cross(&h[1]).norm() < GEOMETRY_TOL {
            return Err("axes 1 and 2 are parallel".into());
        }
        if (p[2] - p[1]).cross(&h[1]).norm() < GEOMETRY_TOL {
            return Err("axes 2 and 3 coincide".into());
        }
        let Some(wrist) = meet(&p[3], &h[3], &p[4], &h[4]) else {
            return Err("axes 4 and 5 are parallel".into());
        };
        for i in 3..6 {
            if distance_to_line(&wrist, &p[i], &h[i]) > GEOMETRY_TOL {
                return Err(
                    "the last three axes do not meet in one point (no spherical wrist)".into(),
                );
            }
        }
        if h[3].cross(&h[4]).norm() < GEOMETRY_TOL || h[4].cross(&h[5]).norm() < GEOMETRY_TOL {
            return Err("two neighbouring wrist axes are parallel".into());
        }
        let residual = (3..6)
            .map(|i| distance_to_line(&wrist, &p[i], &h[i]))
            .fold(h[1].cross(&h[2]).norm(), f64::max);
        Ok(Self {
            h,
            p,
            g0,
            wrist,
            exact: residual < EXACT_TOL,
        })
    }

    /// Whether the geometry is ideal to rounding, so that the branches are every
    /// solution there is (no branch: the pose is out of reach or of the limits). Otherwise
    /// the branches are close guesses, checked and polished.
    pub fn is_exact(&self) -> bool {
        self.exact
    }

    /// Every branch for `target` (angles in `(-π, π]`, not yet within any limits), the
    /// free angle of a singular case taken from `seed`.
    pub fn branches(&self, target: &Frame, seed: &[f64]) -> Vec<[f64; 6]> {
        let (h, p) = (&self.h, &self.p);
        let free = |i: usize| seed.get(i).copied().unwrap_or(0.0);
        // g_t g0⁻¹: the motion the six rotations must make.
        let motion = target.compose(&self.g0.inverse());
        let wt = motion.rot * self.wrist + motion.pos;
        let mut out = Vec::with_capacity(8);
        // q1 = -θ: h2 · R(h1, θ)(w_t - p1) = h2 · (w - p1).
        let thetas = sp4(&h[1], &h[0], &(wt - p[0]), h[1].dot(&(self.wrist - p[0])));
        for q1 in thetas.with_free(-free(0)).map(|t| -t) {
            let wp = p[0] + rotate(&h[0], -q1, &(wt - p[0]));
            // q3: |R(h3, q3)(w - p3) - (p2 - p3)| = |w' - p2|.
            let q3s = sp3(
                &h[2],
                &(self.wrist - p[2]),
                &(p[1] - p[2]),
                (wp - p[1]).norm(),
            );
            for q3 in q3s.with_free(free(2)) {
                let w3 = p[2] + rotate(&h[2], q3, &(self.wrist - p[2]));
                let q2 = match sp1(&h[1], &(w3 - p[1]), &(wp - p[1])) {
                    Angles::One(a) => a,
                    _ => free(1),
                };
                let r123 = rot(&h[0], q1) * rot(&h[1], q2) * rot(&h[2], q3);
                let rw = r123.transpose() * motion.rot;
                self.wrist_branches(&rw, q1, q2, q3, seed, &mut out);
            }
        }
        out
    }

    /// The wrist angles for `R4 R5 R6 = rw`, appended to `out` after `q1..q3`.
    fn wrist_branches(
        &self,
        rw: &Matrix3<f64>,
        q1: f64,
        q2: f64,
        q3: f64,
        seed: &[f64],
        out: &mut Vec<[f64; 6]>,
    ) {
        let h = &self.h;
        let free = |i: usize| seed.get(i).copied().unwrap_or(0.0);
        let rh6 = rw * h[5];
        for q5 in sp4(&h[3], &h[4], &h[5], h[3].dot(&rh6)).with_free(free(4)) {
            let q4 = match sp1(&h[3], &rotate(&h[4], q5, &h[5]), &rh6) {
                Angles::One(a) => a,
                _ => free(3),
            };
            let m = (rot(&h[3], q4) * rot(&h[4], q5)).transpose() * rw;
            let v = any_perpendicular(&h[5]);
            let q6 = match sp1(&h[5], &v, &(m * v)) {
                Angles::One(a) => a,
                _ => free(5),
            };
            out.push([q1, q2, q3, q4, q5, q6]);
        }
    }
}

/// The rotation matrix of `θ` about the unit axis `k`.
fn rot(k: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_unchecked(*k), theta).into_inner()
}

/// A unit vector normal to the unit vector `k`.
fn any_perpendicular(k: &Vector3<f64>) -> Vector3<f64> {
    let a = if k.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    k.cross(&a).normalize()
}

/// The point halfway between the closest points of two lines (`None` if parallel).
fn meet(
    p1: &Vector3<f64>,
    h1: &Vector3<f64>,
    p2: &Vector3<f64>,
    h2: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let n = h1.cross(h2);
    let nn = n.norm_squared();
    if nn < GEOMETRY_TOL * GEOMETRY_TOL {
        return None;
    }
    let d = p2 - p1;
    let t1 = d.cross(h2).dot(&n) / nn;
    let t2 = d.cross(h1).dot(&n) / nn;
    Some(0.5 * ((p1 + h1 * t1) + (p2 + h2 * t2)))
}

/// Distance of `x` from the line through `p` along the unit `h`.
fn distance_to_line(x: &Vector3<f64>, p: &Vector3<f64>, h: &Vector3<f64>) -> f64 {
    (x - p).cross(h).norm()
}

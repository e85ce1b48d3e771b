//! Forward dynamics of one serial arm: `qdd = M(q)⁻¹ (τ − h(q, q̇))`, with the bias `h`
//! from the recursive Newton-Euler pass of [`cosim_model::dynamics`] (at `q̈ = 0`, gravity and
//! damping included), the mass matrix `M` from the composite-rigid-body algorithm in the
//! same frames, and a Cholesky factorisation. No allocation: every buffer is a fixed array
//! of [`MAX_JOINTS`] in a [`Work`] the caller owns.
//!
//! The kernel is generic over its number type ([`Real`]): `f64` for one lane, [`Lanes`]
//! for several at once (two per SSE2 register, four per AVX register). Every operation of
//! [`Lanes`] is the same IEEE operation on each lane, in the same order as the `f64` code,
//! so a lane gets the same bits either way (a test holds this). The passes are
//! `#[inline(always)]`: the AVX build of the RK4 step (`super::dispatch::rk4_avx`)
//! compiles them for AVX only if they are inlined into it.
//!
//! Here: the model as the kernel reads it ([`Kernel`]) and its scratch ([`Work`]). The
//! number type is in `real`, the joint rotations in `rotation`, the passes in `forward`
//! (Newton-Euler, then the solve) and `mass` (composite bodies, Cholesky), and the
//! one-lane entry points at a joint angle in `one_lane`.

mod forward;
mod mass;
mod one_lane;
mod real;
mod rotation;

pub(crate) use real::{Lanes, Real};

use cosim_model::dynamics::Place;
use cosim_model::kinematics::MAX_JOINTS;
use cosim_model::model::ArmModel;
use nalgebra::{Matrix3, Vector3};
use real::k;
use rotation::Fixed;

/// `|p|² 1 − p pᵀ`: the inertia of a unit point mass at `p` about the origin.
fn point_inertia(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_diagonal_element(p.norm_squared()) - p * p.transpose()
}

/// One link as the kernel reads it (frame `i`, Craig's modified D-H frames).
#[derive(Clone, Debug)]
struct Link<T: Real> {
    /// `R(θ) = fixed · Rz(θ)`, with `θ = q + offset`.
    fixed: Fixed<T>,
    offset: f64,
    /// The link frame's origin in the parent's frame.
    pos: Vector3<T>,
    mass: T,
    /// Centre of mass in the link frame (m).
    com: Vector3<T>,
    /// Inertia about the centre of mass (kg m²).
    inertia_com: Matrix3<T>,
    /// The constant part of composite body `i` in frame `i` (see `composite_mass`): this
    /// link's first moment `m c` plus `m_c p` of the links beyond (kg m), and its inertia
    /// about the origin plus `m_c S(p)` of the links beyond (kg m²); `m_c` is the mass of
    /// links `i+1..n` and `p` the origin of frame `i+1` in frame `i`.
    first_const: Vector3<T>,
    inertia_const: Matrix3<T>,
    armature: T,
    damping: T,
}

/// The forward dynamics of one arm (immutable; see the module docs).
#[derive(Clone, Debug)]
pub(crate) struct Kernel<T: Real = f64> {
    links: Vec<Link<T>>,
    /// Gravitational acceleration in the base frame (m/s²).
    gravity: Vector3<T>,
}

/// Scratch of one evaluation: the joints' angles, the links' forces, the composite
/// bodies, the mass matrix and its factor (row-major `n × n` in the first `n²` entries).
#[derive(Clone, Debug)]
pub(crate) struct Work<T: Real = f64> {
    /// `[sin, cos]` of every joint's `q + offset`.
    sc: [[T; 2]; MAX_JOINTS],
    force: [Vector3<T>; MAX_JOINTS],
    moment: [Vector3<T>; MAX_JOINTS],
    comp_first: [Vector3<T>; MAX_JOINTS],
    comp_inertia: [Matrix3<T>; MAX_JOINTS],
    /// The mass matrix's lower triangle, then its Cholesky factor (in place).
    mass: [T; MAX_JOINTS * MAX_JOINTS],
    /// `1 / L_ii` of the factor (so that a solve multiplies instead of dividing).
    inv_diag: [T; MAX_JOINTS],
}

impl<T: Real> Default for Work<T> {
    fn default() -> Self {
        let z = T::splat(0.0);
        Self {
            sc: [[z; 2]; MAX_JOINTS],
            force: [Vector3::zeros(); MAX_JOINTS],
            moment: [Vector3::zeros(); MAX_JOINTS],
            comp_first: [Vector3::zeros(); MAX_JOINTS],
            comp_inertia: [Matrix3::zeros(); MAX_JOINTS],
            mass: [z; MAX_JOINTS * MAX_JOINTS],
            inv_diag: [z; MAX_JOINTS],
        }
    }
}

impl<const G: usize> Kernel<Lanes<G>> {
    /// The kernel of `G` arms of the same kinematics (joint placements and offsets), lane
    /// `p` `parts[p]`'s: each link's mass, centre of mass, inertias, armature and damping
    /// gathered part by part, the shared placements and the gravity from `parts[0]`. Lane
    /// `p` computes what `parts[p]` does alone, bit for bit: a part holds the same `f64`
    /// that [`Kernel::new`] of that arm would splat.
    pub(crate) fn from_parts(parts: [&Kernel<f64>; G]) -> Self {
        let first = parts[0];
        let links = first
            .links
            .iter()
            .enumerate()
            .map(|(i, shared)| {
                let of: [&Link<f64>; G] = std::array::from_fn(|p| &parts[p].links[i]);
                let each = |f: &dyn Fn(&Link<f64>) -> f64| Lanes(of.map(f));
                Link {
                    fixed: shared.fixed.splat(),
                    offset: shared.offset,
                    pos: shared.pos.map(k),
                    mass: each(&|l| l.mass),
                    com: Vector3::from_fn(|r, _| each(&|l| l.com[r])),
                    inertia_com: Matrix3::from_fn(|r, c| each(&|l| l.inertia_com[(r, c)])),
                    first_const: Vector3::from_fn(|r, _| each(&|l| l.first_const[r])),
                    inertia_const: Matrix3::from_fn(|r, c| each(&|l| l.inertia_const[(r, c)])),
                    armature: each(&|l| l.armature),
                    damping: each(&|l| l.damping),
                }
            })
            .collect();
        Self {
            links,
            gravity: first.gravity.map(k),
        }
    }
}

impl<T: Real> Kernel<T> {
    /// The kernel of `model` (its inertials must be valid: the caller validated them).
    pub(crate) fn new(model: &ArmModel, gravity: [f64; 3]) -> Self {
        let n = model.dof();
        let places: Vec<Place> = model
            .joints
            .iter()
            .map(|j| Place::new(&j.placement))
            .collect();
        // R(θ) = F Rz(θ): F is R at θ = 0, and p does not depend on θ.
        let frames: Vec<(Matrix3<f64>, Vector3<f64>)> =
            places.iter().map(|p| p.at_sin_cos(0.0, 1.0)).collect();
        let links = (0..n)
            .map(|i| {
                let j = &model.joints[i];
                let [ixx, iyy, izz, ixy, ixz, iyz] = j.link.inertia;
                let inertia_com = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
                let com = Vector3::from(j.link.com);
                let mass = j.link.mass;
                let beyond: f64 = model.joints[i + 1..].iter().map(|j| j.link.mass).sum();
                let next_pos = frames.get(i + 1).map_or(Vector3::zeros(), |f| f.1);
                let first_const = mass * com + beyond * next_pos;
                let inertia_const =
                    inertia_com + mass * point_inertia(&com) + beyond * point_inertia(&next_pos);
                Link {
                    fixed: Fixed::new(&frames[i].0),
                    offset: places[i].offset(),
                    pos: frames[i].1.map(k),
                    mass: k(mass),
                    com: com.map(k),
                    inertia_com: inertia_com.map(k),
                    first_const: first_const.map(k),
                    inertia_const: inertia_const.map(k),
                    armature: k(j.armature),
                    damping: k(j.damping),
                }
            })
            .collect();
        Self {
            links,
            gravity: Vector3::from(gravity).map(k),
        }
    }

    /// Sets the gravitational acceleration in the base frame (m/s²): the same kernel as
    /// [`Kernel::new`] with it would be.
    pub(crate) fn set_gravity(&mut self, gravity: [f64; 3]) {
        self.gravity = Vector3::from(gravity).map(k);
    }

    /// Number of joints.
    pub(crate) fn dof(&self) -> usize {
        self.links.len()
    }

    /// The number of joints for code compiled for `N` joints (`N = 0`: any number, read at
    /// run time). Callers pick `N` equal to [`Kernel::dof`] or 0.
    #[inline(always)]
    fn n<const N: usize>(&self) -> usize {
        if N == 0 {
            self.dof()
        } else {
            debug_assert_eq!(N, self.dof());
            N
        }
    }

    /// The constant each joint adds to its angle before its rotation: the kernel reads
    /// joint angles as `sin` and `cos` of `q_i + offsets_i`.
    pub(crate) fn offsets(&self) -> impl Iterator<Item = f64> + '_ {
        self.links.iter().map(|l| l.offset)
    }
}

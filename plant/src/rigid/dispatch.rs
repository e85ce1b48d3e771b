//! How a [`RigidArm`](super::RigidArm) steps its lanes and which compiled [`rk4`] steps
//! them: one lane at a time or in groups of two (SSE2) or four (AVX, detected at run
//! time), and [`rk4`] monomorphised for the model's joint count and, where the CPU has
//! it, compiled for AVX. Every choice gives a lane the same bits.

use super::kernel::{Kernel, Lanes, Real, Work};
use super::runge_kutta::{rk4, Stages};
use cosim_model::model::ArmModel;

/// Lanes stepped together without AVX: two, one SSE2 register per number.
const PAIR: usize = 2;
/// Lanes stepped together with AVX: four, one AVX register per number.
const QUAD: usize = 4;

/// How a [`RigidArm`](super::RigidArm) steps its lanes: one at a time, or in groups that
/// share each number (see the parent module's docs on lanes). Every way gives a lane the
/// same bits.
#[derive(Clone, Debug)]
pub(super) enum Grouping {
    /// One lane at a time.
    Single,
    /// Two lanes at a time (SSE2), the default without AVX.
    Pairs(Box<Grouped<PAIR>>),
    /// Four lanes at a time, the default with AVX (then compiled for it).
    Quads(Box<Grouped<QUAD>>),
}

/// The kernel, buffers and RK4 step of groups of `G` lanes.
#[derive(Clone, Debug)]
pub(super) struct Grouped<const G: usize> {
    /// The model's kernel, every group's while the lanes are nominal.
    pub(super) kernel: Kernel<Lanes<G>>,
    /// While lanes have their own arms (plant variants): group `g`'s kernel (lanes
    /// `g·G..(g+1)·G`, a short last group padded with its first lane's arm), one per group;
    /// empty while every lane is nominal.
    pub(super) lanes: Vec<Kernel<Lanes<G>>>,
    pub(super) work: Work<Lanes<G>>,
    pub(super) stages: Stages<Lanes<G>>,
    pub(super) rk4: Rk4Fn<Lanes<G>>,
}

impl<const G: usize> Grouped<G> {
    /// Groups of `model`'s lanes, stepped by [`rk4`] compiled for AVX if `avx` (and the
    /// CPU has it) and for the model's number of joints if `unrolled` (else for any).
    #[inline]
    pub(super) fn new(model: &ArmModel, gravity: [f64; 3], avx: bool, unrolled: bool) -> Box<Self> {
        let dof = if unrolled { model.dof() } else { 0 };
        Box::new(Self {
            kernel: Kernel::new(model, gravity),
            lanes: Vec::new(),
            work: Work::default(),
            stages: Stages::default(),
            rk4: rk4_for(dof, avx),
        })
    }

    /// Groups of lanes with their own arms, lane `l`'s kernel `lanes[l]` (see
    /// [`Grouped::lanes`]); none (every lane nominal) if `lanes` is empty.
    fn set_lane_kernels(&mut self, lanes: &[Kernel]) {
        self.lanes = lanes
            .chunks(G)
            .map(|group| {
                Kernel::from_parts(std::array::from_fn(|p| group.get(p).unwrap_or(&group[0])))
            })
            .collect();
    }

    /// Sets the gravity of every kernel (see [`Kernel::set_gravity`]).
    fn set_gravity(&mut self, gravity: [f64; 3]) {
        self.kernel.set_gravity(gravity);
        for kernel in &mut self.lanes {
            kernel.set_gravity(gravity);
        }
    }
}

impl Grouping {
    /// The groups' kernels from the lanes' own (lane `l`'s `lanes[l]`), or the model's
    /// alone again if `lanes` is empty. Nothing to do one lane at a time.
    pub(super) fn set_lane_kernels(&mut self, lanes: &[Kernel]) {
        match self {
            Grouping::Single => {}
            Grouping::Pairs(g) => g.set_lane_kernels(lanes),
            Grouping::Quads(g) => g.set_lane_kernels(lanes),
        }
    }

    /// Sets the gravity of every group kernel.
    pub(super) fn set_gravity(&mut self, gravity: [f64; 3]) {
        match self {
            Grouping::Single => {}
            Grouping::Pairs(g) => g.set_gravity(gravity),
            Grouping::Quads(g) => g.set_gravity(gravity),
        }
    }
}

/// Whether this CPU runs AVX code (checked at run time; never on other architectures).
pub(super) fn cpu_has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`rk4`] compiled with AVX enabled (four `f64` per register): the same operations in
/// the same order (no fused multiply-add), so the same bits.
///
/// # Safety
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[allow(clippy::too_many_arguments)]
unsafe fn rk4_avx_unchecked<T: Real, const N: usize>(
    kernel: &Kernel<T>,
    w: &mut Work<T>,
    st: &mut Stages<T>,
    offsets: &[f64],
    q: &mut [T],
    qd: &mut [T],
    tau: &[T],
    h: f64,
    start_given: bool,
) -> bool {
    rk4::<T, N>(kernel, w, st, offsets, q, qd, tau, h, start_given)
}

/// [`rk4_avx_unchecked`] behind the signature of [`rk4`]. Only [`rk4_for`] hands it out,
/// and only when [`cpu_has_avx`].
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
fn rk4_avx<T: Real, const N: usize>(
    kernel: &Kernel<T>,
    w: &mut Work<T>,
    st: &mut Stages<T>,
    offsets: &[f64],
    q: &mut [T],
    qd: &mut [T],
    tau: &[T],
    h: f64,
    start_given: bool,
) -> bool {
    // SAFETY: `rk4_for` returns this function only if `cpu_has_avx()`.
    unsafe { rk4_avx_unchecked::<T, N>(kernel, w, st, offsets, q, qd, tau, h, start_given) }
}

/// The signature of [`rk4`].
pub(super) type Rk4Fn<T> = fn(
    &Kernel<T>,
    &mut Work<T>,
    &mut Stages<T>,
    &[f64],
    &mut [T],
    &mut [T],
    &[T],
    f64,
    bool,
) -> bool;

/// [`rk4`] for `dof` joints: compiled for that number up to 8 (loops unrolled, no bounds
/// checks), for any number beyond and for `dof = 0`; with AVX if `avx` and the CPU has it.
/// `#[inline]`, as it was inlined when its callers shared its module: a caller's constant
/// `avx = false` then leaves out the AVX builds it cannot pick.
#[inline]
pub(super) fn rk4_for<T: Real>(dof: usize, avx: bool) -> Rk4Fn<T> {
    fn pick<T: Real, const N: usize>(avx: bool) -> Rk4Fn<T> {
        #[cfg(target_arch = "x86_64")]
        if avx && cpu_has_avx() {
            return rk4_avx::<T, N>;
        }
        let _ = avx;
        rk4::<T, N>
    }
    match dof {
        1 => pick::<T, 1>(avx),
        2 => pick::<T, 2>(avx),
        3 => pick::<T, 3>(avx),
        4 => pick::<T, 4>(avx),
        5 => pick::<T, 5>(avx),
        6 => pick::<T, 6>(avx),
        7 => pick::<T, 7>(avx),
        8 => pick::<T, 8>(avx),
        _ => pick::<T, 0>(avx),
    }
}

#[cfg(test)]
impl super::RigidArm {
    /// Steps lanes `group` (1, 2 or 4) at a time, compiled for AVX if `avx` (and the CPU
    /// has it), for the model's number of joints if `unrolled`.
    pub(crate) fn set_grouping(&mut self, group: usize, avx: bool, unrolled: bool) {
        let g = self.options.gravity;
        self.grouping = match group {
            1 => Grouping::Single,
            2 => Grouping::Pairs(Grouped::new(&self.model, g, avx, unrolled)),
            4 => Grouping::Quads(Grouped::new(&self.model, g, avx, unrolled)),
            _ => panic!("no groups of {group}"),
        };
        if let Some(arms) = &self.lane_arms {
            self.grouping.set_lane_kernels(&arms.kernels);
        }
    }
}

//! One classical fourth-order Runge-Kutta step of one lane or a group of lanes, generic
//! over the kernel's number type and the joint count, and the buffers it keeps between
//! steps. [`rk4`] is `#[inline(always)]`, as are the sines and kernel passes it calls, so
//! that its AVX build ([`super::dispatch`]) compiles all of them for AVX.

use super::kernel::{Kernel, Real, Work};
use super::sine::{lanes_sin_cos, shift};
use cosim_model::kinematics::MAX_JOINTS;

/// The buffers of one RK4 step, kept between steps (no zeroing per step).
#[derive(Clone, Debug)]
pub(super) struct Stages<T: Real> {
    /// `[sin, cos]` of `q_i + offset_i` at the step's start, and at the current stage.
    sc0: [[T; 2]; MAX_JOINTS],
    sc: [[T; 2]; MAX_JOINTS],
    acc: [[T; MAX_JOINTS]; 4],
    vel: [[T; MAX_JOINTS]; 3],
}

impl<T: Real> Default for Stages<T> {
    fn default() -> Self {
        let z = T::splat(0.0);
        Self {
            sc0: [[z; 2]; MAX_JOINTS],
            sc: [[z; 2]; MAX_JOINTS],
            acc: [[z; MAX_JOINTS]; 4],
            vel: [[z; MAX_JOINTS]; 3],
        }
    }
}

impl<T: Real> Stages<T> {
    /// Sets `[sin, cos]` of joint `i`'s `q + offset` at the next step's start, for an
    /// [`rk4`] told that it is given: what it would compute, bit for bit.
    #[inline(always)]
    pub(super) fn set_start_sin_cos(&mut self, i: usize, sin_cos: [T; 2]) {
        self.sc0[i] = sin_cos;
    }
}

/// One RK4 step of `h` seconds of one lane (or a group of lanes) under the held torques
/// `tau`; false if the dynamics failed in a lane (the state is then unspecified). One
/// `sin_cos` per joint: the stages' angles differ from the start's by small steps, added
/// by the angle-sum formulas. With `start_given` the start's `sin_cos` are taken from
/// `st` as [`Stages::set_start_sin_cos`] set them (the plant keeps them from the end of
/// the lane's last step), else computed.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn rk4<T: Real, const N: usize>(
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
    let n = if N == 0 { q.len() } else { N };
    let (q, qd, tau, offsets) = (&mut q[..n], &mut qd[..n], &tau[..n], &offsets[..n]);
    let (half, full, two) = (T::splat(0.5 * h), T::splat(h), T::splat(2.0));
    if !start_given {
        for i in 0..n {
            st.sc0[i] = lanes_sin_cos(q[i] + T::splat(offsets[i]));
        }
    }
    let [a1, a2, a3, a4] = &mut st.acc;
    let [v2, v3, v4] = &mut st.vel;
    let mut ok = kernel.accelerations::<N>(&st.sc0[..n], qd, tau, &mut a1[..n], w);
    for i in 0..n {
        v2[i] = qd[i] + half * a1[i];
        st.sc[i] = shift(st.sc0[i], half * qd[i]);
    }
    ok &= kernel.accelerations::<N>(&st.sc[..n], &v2[..n], tau, &mut a2[..n], w);
    for i in 0..n {
        v3[i] = qd[i] + half * a2[i];
        st.sc[i] = shift(st.sc0[i], half * v2[i]);
    }
    ok &= kernel.accelerations::<N>(&st.sc[..n], &v3[..n], tau, &mut a3[..n], w);
    for i in 0..n {
        v4[i] = qd[i] + full * a3[i];
        st.sc[i] = shift(st.sc0[i], full * v3[i]);
    }
    ok &= kernel.accelerations::<N>(&st.sc[..n], &v4[..n], tau, &mut a4[..n], w);
    let sixth = T::splat(h / 6.0);
    for i in 0..n {
        q[i] += sixth * (qd[i] + two * (v2[i] + v3[i]) + v4[i]);
        qd[i] += sixth * (a1[i] + two * (a2[i] + a3[i]) + a4[i]);
    }
    ok
}

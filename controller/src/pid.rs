//! The PID law of Eq. 13 with integral anti-windup and torque saturation.
//!
//! Eq. 13 writes `u = kp (e + 1/Ti ∫e dt + Td de/dt)`; with `ki = kp / Ti` and
//! `kd = kp Td` this is the parallel form `u = kp e + ki ∫e dt + kd de/dt` used here.
//! (The paper's line under Eq. 14 writes `k_D = k_p / T_D`; that is a typo for `kp Td`.)
//!
//! Readings we take, as a control engineer would build it:
//! - the derivative acts on the *measured* error rate `ec = qd_ref - qd` (the plant
//!   reports joint velocities), so a step in the reference gives no derivative kick and
//!   no finite differencing noise;
//! - the output is saturated at `±u_max` (the joint's torque limit);
//! - anti-windup by conditional integration (clamping): the integral is not advanced in
//!   a step whose unsaturated output is beyond the limit *and* whose error would push it
//!   further out; the integral is also bounded so that `|ki ∫e| <= u_max`.

use serde::{Deserialize, Serialize};

/// Gains of one PID loop, parallel form.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    /// Proportional gain `kp` (N·m/rad).
    pub kp: f64,
    /// Integral gain `ki = kp / Ti` (N·m/(rad·s)).
    pub ki: f64,
    /// Derivative gain `kd = kp Td` (N·m·s/rad).
    pub kd: f64,
}

/// State of one PID loop: the error integral. Plain data; reset overwrites it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PidState {
    /// `∫ e dt` so far (rad·s).
    pub integral: f64,
}

/// One PID step: returns the saturated output for error `e`, error rate `ec`, gains `g`,
/// control period `dt` and limit `u_max`, and advances the integral in `state`.
///
/// The integral uses the error of this step (forward Euler): the output at step k
/// depends on `e_0 .. e_k`.
#[inline]
pub fn pid_step(g: &PidGains, state: &mut PidState, e: f64, ec: f64, dt: f64, u_max: f64) -> f64 {
    let candidate = state.integral + e * dt;
    let u_unsat = g.kp * e + g.ki * candidate + g.kd * ec;
    let pushing_out = (u_unsat > u_max && e > 0.0) || (u_unsat < -u_max && e < 0.0);
    if !pushing_out {
        state.integral = candidate;
    }
    if g.ki > 0.0 {
        let bound = u_max / g.ki;
        state.integral = state.integral.clamp(-bound, bound);
    }
    let u = g.kp * e + g.ki * state.integral + g.kd * ec;
    u.clamp(-u_max, u_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_only_is_kp_times_error() {
        let g = PidGains {
            kp: 10.0,
            ki: 0.0,
            kd: 0.0,
        };
        let mut s = PidState::default();
        assert_eq!(pid_step(&g, &mut s, 0.5, 0.0, 1e-3, 100.0), 5.0);
    }

    #[test]
    fn output_is_saturated_and_integral_does_not_wind_up() {
        let g = PidGains {
            kp: 1000.0,
            ki: 100.0,
            kd: 0.0,
        };
        let mut s = PidState::default();
        for _ in 0..10_000 {
            assert_eq!(pid_step(&g, &mut s, 1.0, 0.0, 1e-3, 50.0), 50.0);
        }
        // Conditional integration froze the integral: it never grew while saturated.
        assert_eq!(s.integral, 0.0);
    }

    #[test]
    fn integral_accumulates_when_unsaturated() {
        let g = PidGains {
            kp: 0.0,
            ki: 2.0,
            kd: 0.0,
        };
        let mut s = PidState::default();
        let mut u = 0.0;
        for _ in 0..1000 {
            u = pid_step(&g, &mut s, 1.0, 0.0, 1e-3, 1e9);
        }
        assert!((s.integral - 1.0).abs() < 1e-12);
        assert!((u - 2.0).abs() < 1e-12);
    }

    #[test]
    fn derivative_acts_on_error_rate() {
        let g = PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 3.0,
        };
        let mut s = PidState::default();
        assert_eq!(pid_step(&g, &mut s, 0.0, -2.0, 1e-3, 100.0), -6.0);
    }
}

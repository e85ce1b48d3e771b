//! What the control law measures on a lane whose plant variant has imperfect sensors
//! (`cosim_bus::LaneVariant`'s noise and delay): the joint state `delay` control periods
//! old, plus white Gaussian noise. The measures of an episode (tracking error, tool
//! deviation) are always taken on the true state; only the law sees the measured one.
//!
//! The noise of a lane is a function of its variant's seed, the sample and the joint
//! alone (a counter-based generator: SplitMix64 and the Box-Muller transform), so a
//! variant gets the same noise on any lane, worker or host, whatever ran before.

use cosim_bus::{LaneVariant, MAX_DELAY, MAX_DOF};

/// Samples of history a lane keeps: the current one and [`MAX_DELAY`] before it.
const HISTORY: usize = MAX_DELAY as usize + 1;

/// One lane's sensors: noise, delay, and the true states of the last samples.
#[derive(Clone, Debug)]
pub(crate) struct Sensor {
    noise_q: f64,
    noise_qd: f64,
    seed: u64,
    delay: usize,
    /// True `q` then `qd` of sample `k` at `(k % HISTORY) * 2 * dof`.
    history: Vec<f64>,
}

/// SplitMix64's output function of `z`.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Two independent standard normal numbers for counter `n` of stream `seed`.
fn normals(seed: u64, n: u64) -> (f64, f64) {
    let a = mix(seed ^ mix(n));
    let b = mix(a);
    // u1 in (0, 1], u2 in [0, 1).
    let u1 = ((a >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64);
    let u2 = (b >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (r * c, r * s)
}

impl Sensor {
    /// The sensors of `variant`, or `None` if they are ideal (the law then reads the true
    /// state, with no copy).
    pub(crate) fn of(variant: &LaneVariant, dof: usize) -> Option<Self> {
        if variant.ideal_sensing() {
            return None;
        }
        Some(Self {
            noise_q: variant.noise_q,
            noise_qd: variant.noise_qd,
            seed: variant.noise_seed,
            delay: (variant.delay as usize).min(MAX_DELAY as usize),
            history: vec![0.0; HISTORY * 2 * dof],
        })
    }

    /// Records the true state of sample `k` (`q`, `qd`, `dof` each) and writes what the law
    /// measures at `k` into `qm`, `qdm`: sample `k - delay` (sample 0 before that) plus
    /// noise drawn for that sample.
    pub(crate) fn measure(
        &mut self,
        k: usize,
        q: &[f64],
        qd: &[f64],
        qm: &mut [f64; MAX_DOF],
        qdm: &mut [f64; MAX_DOF],
    ) {
        let dof = q.len();
        let slot = |k: usize| (k % HISTORY) * 2 * dof;
        let at = slot(k);
        self.history[at..at + dof].copy_from_slice(q);
        self.history[at + dof..at + 2 * dof].copy_from_slice(qd);
        let sample = k.saturating_sub(self.delay);
        let from = slot(sample);
        let stored = &self.history[from..from + 2 * dof];
        for j in 0..dof {
            let (nq, nqd) = if self.noise_q == 0.0 && self.noise_qd == 0.0 {
                (0.0, 0.0)
            } else {
                normals(self.seed, (sample * MAX_DOF + j) as u64)
            };
            qm[j] = stored[j] + self.noise_q * nq;
            qdm[j] = stored[dof + j] + self.noise_qd * nqd;
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn variant(noise: f64, delay: u32, seed: u64) -> LaneVariant {
        LaneVariant {
            noise_q: noise,
            noise_qd: 2.0 * noise,
            noise_seed: seed,
            delay,
            ..LaneVariant::nominal()
        }
    }

    #[test]
    fn ideal_sensors_need_no_sensor() {
        assert!(Sensor::of(&LaneVariant::nominal(), 2).is_none());
    }

    #[test]
    fn a_delayed_lane_measures_the_state_delay_samples_old() {
        let mut s = Sensor::of(&variant(0.0, 3, 1), 1).unwrap();
        let (mut qm, mut qdm) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        for k in 0..40 {
            s.measure(k, &[k as f64], &[-(k as f64)], &mut qm, &mut qdm);
            let seen = k.saturating_sub(3) as f64;
            assert_eq!((qm[0], qdm[0]), (seen, -seen));
        }
    }

    #[test]
    fn the_noise_is_gaussian_and_a_function_of_seed_sample_and_joint_only() {
        let mut s = Sensor::of(&variant(0.5, 0, 9), 2).unwrap();
        let (mut qm, mut qdm) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        let n = 100_000;
        let (mut sum, mut sq) = (0.0, 0.0);
        let mut first = Vec::new();
        for k in 0..n {
            s.measure(k, &[0.0, 1.0], &[0.0, 0.0], &mut qm, &mut qdm);
            sum += qm[0];
            sq += qm[0] * qm[0];
            if k < 5 {
                first.push((qm[0], qm[1], qdm[0]));
            }
        }
        let mean = sum / n as f64;
        let sd = (sq / n as f64 - mean * mean).sqrt();
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((sd - 0.5).abs() < 0.01, "sd {sd}");
        // Another sensor of the same variant, fed from another history, draws the same noise.
        let mut t = Sensor::of(&variant(0.5, 0, 9), 2).unwrap();
        for (k, f) in first.iter().enumerate() {
            t.measure(k, &[0.0, 1.0], &[0.0, 0.0], &mut qm, &mut qdm);
            assert_eq!((qm[0], qm[1], qdm[0]), *f);
        }
        let mut other = Sensor::of(&variant(0.5, 0, 10), 2).unwrap();
        other.measure(0, &[0.0, 1.0], &[0.0, 0.0], &mut qm, &mut qdm);
        assert_ne!(qm[0], first[0].0);
    }
}

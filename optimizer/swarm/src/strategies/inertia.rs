//! Inertia schedules: constant (PSO, DZIA-PSO; 0.6 from Table 5) or adaptive, Eq. 25.

/// How the inertia weight is chosen per particle.
#[derive(Clone, Debug, PartialEq)]
pub enum InertiaSchedule {
    /// The same `w` for everyone, every iteration.
    Constant(f64),
    /// Eq. 25: `w = w_min + (w_max - w_min)(f - f_min)/(f_ave - f_min)` if `f <= f_ave`,
    /// else `w_max`.
    ///
    /// Reading: `f` is the scalar fitness of the particle's *current* position, `f_min`
    /// and `f_ave` the minimum and mean of the current fitness over the swarm (fresh
    /// particles, not yet evaluated, excluded). When `f_ave == f_min` (all equal) the
    /// fraction is 0/0 and `w = w_min`.
    Adaptive {
        /// `w_min`.
        w_min: f64,
        /// `w_max`.
        w_max: f64,
    },
}

impl InertiaSchedule {
    /// The inertia for a particle of fitness `f` in a swarm with minimum `f_min` and mean
    /// `f_ave` (lower is better).
    pub fn weight(&self, f: f64, f_min: f64, f_ave: f64) -> f64 {
        match *self {
            InertiaSchedule::Constant(w) => w,
            InertiaSchedule::Adaptive { w_min, w_max } => {
                if f > f_ave {
                    w_max
                } else if f_ave - f_min > 0.0 {
                    (w_min + (w_max - w_min) * (f - f_min) / (f_ave - f_min)).clamp(w_min, w_max)
                } else {
                    w_min
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn eq_25_values() {
        let s = InertiaSchedule::Adaptive {
            w_min: 0.4,
            w_max: 0.9,
        };
        // f_min = 1, f_ave = 3.
        assert_eq!(s.weight(1.0, 1.0, 3.0), 0.4);
        assert!((s.weight(2.0, 1.0, 3.0) - 0.65).abs() < 1e-15);
        assert!((s.weight(3.0, 1.0, 3.0) - 0.9).abs() < 1e-15);
        assert_eq!(s.weight(5.0, 1.0, 3.0), 0.9);
        assert_eq!(s.weight(2.0, 2.0, 2.0), 0.4, "guarded 0/0");
        assert_eq!(InertiaSchedule::Constant(0.6).weight(9.0, 0.0, 1.0), 0.6);
    }
}

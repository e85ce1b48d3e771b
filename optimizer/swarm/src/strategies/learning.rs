//! Learning factors: constant `c1`, `c2` (PSO, DZIA-PSO) or adaptive, Eq. 26.

/// Smallest denominator magnitude in Eq. 26 (docs/paper.md, reading 9: guard the divisions).
pub const EQ26_EPS: f64 = 1e-12;

/// How `c1`, `c2` are chosen per particle.
#[derive(Clone, Debug, PartialEq)]
pub enum LearningFactors {
    /// Fixed values.
    Constant {
        /// Cognitive factor.
        c1: f64,
        /// Social factor.
        c2: f64,
    },
    /// Eq. 26: `c1 = k1 |(f(x) - f(p_i)) / f(p_i)|`, `c2 = k2 |(f(x) - f(p_g)) / f(p_g)|`.
    ///
    /// Readings: `f(x)` is the scalar fitness of the particle's current position, `f(p_i)`
    /// of its personal best, `f(p_g)` of its leader (the global best with one objective).
    /// Each denominator is at least [`EQ26_EPS`] in magnitude, and each relative
    /// difference is capped at 1, so `c1` lies in `[0, k1]` and `c2` in `[0, k2]` (the
    /// paper's `k` range [0, 3.5] then bounds the factors; uncapped, a near-zero best
    /// fitness would make them unbounded). Finally each factor is raised to at least
    /// `c_min`: as printed, a particle whose fitness equals its leader's gets no social
    /// pull at all, and with the archive-normalised two-objective fitness (differences of
    /// a few percent) every particle would drift on inertia alone.
    Adaptive {
        /// `k1` of Eq. 26.
        k1: f64,
        /// `k2` of Eq. 26.
        k2: f64,
        /// Floor of both factors (0 = Eq. 26 as printed).
        c_min: f64,
    },
}

impl LearningFactors {
    /// `(c1, c2)` for a particle of fitness `f_x`, personal best `f_p`, leader `f_g`.
    pub fn factors(&self, f_x: f64, f_p: f64, f_g: f64) -> (f64, f64) {
        match *self {
            LearningFactors::Constant { c1, c2 } => (c1, c2),
            LearningFactors::Adaptive { k1, k2, c_min } => (
                (k1 * rel(f_x, f_p)).max(c_min),
                (k2 * rel(f_x, f_g)).max(c_min),
            ),
        }
    }
}

fn rel(f: f64, reference: f64) -> f64 {
    let den = if reference.abs() < EQ26_EPS {
        EQ26_EPS
    } else {
        reference.abs()
    };
    ((f - reference).abs() / den).min(1.0)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn eq_26_values() {
        let l = LearningFactors::Adaptive {
            k1: 2.0,
            k2: 3.0,
            c_min: 0.0,
        };
        // f(x) = 3, f(p_i) = 2, f(p_g) = 4: c1 = 2 * 1/2, c2 = 3 * 1/4.
        assert_eq!(l.factors(3.0, 2.0, 4.0), (1.0, 0.75));
        // At its own best and the global best: no pull.
        assert_eq!(l.factors(2.0, 2.0, 2.0), (0.0, 0.0));
        // Relative difference capped at 1; zero denominators guarded.
        assert_eq!(l.factors(10.0, 1.0, 0.0), (2.0, 3.0));
        let floored = LearningFactors::Adaptive {
            k1: 2.0,
            k2: 3.0,
            c_min: 0.5,
        };
        assert_eq!(floored.factors(2.0, 2.0, 2.0), (0.5, 0.5));
        assert_eq!(floored.factors(3.0, 2.0, 4.0), (1.0, 0.75));
        assert_eq!(
            LearningFactors::Constant { c1: 1.5, c2: 1.7 }.factors(1.0, 0.0, 0.0),
            (1.5, 1.7)
        );
    }
}

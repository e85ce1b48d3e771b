//! Standard test problems implementing [`Problem`]: Sphere, Rastrigin, Rosenbrock, Ackley
//! (one objective, any dimension, standard bounds) and ZDT1, ZDT2, ZDT3 (two objectives,
//! 30 variables by default), with their known optima and analytic Pareto fronts.
//! [`by_name`] builds one from a command-line name.

mod single;
mod zdt;

pub use single::{Ackley, Rastrigin, Rosenbrock, Sphere};
pub use zdt::{Zdt, ZdtKind};

use crate::problem::Problem;

/// A [`Problem`] with a name and known optimum, for benchmarks.
pub trait TestProblem: Problem + Send {
    /// Lower-case name (`rastrigin`, `zdt1`).
    fn name(&self) -> &'static str;

    /// The optimal objective value (one objective), if known.
    fn optimum(&self) -> Option<f64> {
        None
    }

    /// `n` points of the true Pareto front (two objectives), sorted by the first
    /// objective, if known.
    fn pareto_front(&self, n: usize) -> Option<Vec<[f64; 2]>> {
        let _ = n;
        None
    }
}

/// Names [`by_name`] accepts.
pub const NAMES: [&str; 7] = [
    "sphere",
    "rastrigin",
    "rosenbrock",
    "ackley",
    "zdt1",
    "zdt2",
    "zdt3",
];

/// Unknown problem name or unusable dimension.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProblemLookupError {
    /// No problem has that name.
    #[error("unknown problem `{0}`; expected one of sphere, rastrigin, rosenbrock, ackley, zdt1, zdt2, zdt3")]
    Unknown(String),
    /// The dimension is too small for the problem.
    #[error("problem `{name}` needs at least {min} variables, got {got}")]
    Dimension {
        /// The problem.
        name: &'static str,
        /// Its minimum dimension.
        min: usize,
        /// The dimension asked for.
        got: usize,
    },
}

/// The problem called `name` in dimension `dim` (default: 30).
pub fn by_name(name: &str, dim: Option<usize>) -> Result<Box<dyn TestProblem>, ProblemLookupError> {
    let d = dim.unwrap_or(30);
    let need = |name: &'static str, min: usize| {
        if d < min {
            Err(ProblemLookupError::Dimension { name, min, got: d })
        } else {
            Ok(())
        }
    };
    Ok(match name.to_ascii_lowercase().as_str() {
        "sphere" => {
            need("sphere", 1)?;
            Box::new(Sphere::new(d))
        }
        "rastrigin" => {
            need("rastrigin", 1)?;
            Box::new(Rastrigin::new(d))
        }
        "rosenbrock" => {
            need("rosenbrock", 2)?;
            Box::new(Rosenbrock::new(d))
        }
        "ackley" => {
            need("ackley", 1)?;
            Box::new(Ackley::new(d))
        }
        "zdt1" => {
            need("zdt1", 2)?;
            Box::new(Zdt::new(ZdtKind::Zdt1, d))
        }
        "zdt2" => {
            need("zdt2", 2)?;
            Box::new(Zdt::new(ZdtKind::Zdt2, d))
        }
        "zdt3" => {
            need("zdt3", 2)?;
            Box::new(Zdt::new(ZdtKind::Zdt3, d))
        }
        other => return Err(ProblemLookupError::Unknown(other.to_string())),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup() {
        for n in NAMES {
            let p = by_name(n, None).unwrap();
            assert_eq!(p.name(), n);
            assert_eq!(p.bounds().len(), 30);
        }
        assert!(matches!(
            by_name("nope", None),
            Err(ProblemLookupError::Unknown(_))
        ));
        assert!(matches!(
            by_name("zdt1", Some(1)),
            Err(ProblemLookupError::Dimension { .. })
        ));
    }
}

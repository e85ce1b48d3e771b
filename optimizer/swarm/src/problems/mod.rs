//! Standard test problems implementing [`Problem`]: Sphere, Rastrigin, Rosenbrock, Ackley
//! (one objective, any dimension, standard bounds) and ZDT1, ZDT2, ZDT3 (two objectives,
//! 30 variables by default), with their known optima and analytic Pareto fronts.
//! [`by_name`] builds one from a command-line name.

mod single;
mod zdt;

pub use single::{Ackley, Rastrigin, Rosenbrock, Sphere};
pub use zdt::{Zdt, ZdtKind};

use crate::problem::{Batch, Evaluation, Problem};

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

/// Scores every point of `batch` with the closed-form `objectives` of a test problem
/// (which never fails): the `evaluate` of every problem here.
fn score_each(batch: &Batch<'_>, objectives: impl Fn(&[f64]) -> Vec<f64>) -> Vec<Evaluation> {
    batch
        .points
        .iter()
        .map(|x| Evaluation::ok(objectives(x)))
        .collect()
}

/// One entry of the catalogue [`by_name`] reads: name, smallest dimension, constructor.
struct Entry {
    name: &'static str,
    min_dim: usize,
    build: fn(usize) -> Box<dyn TestProblem>,
}

/// Every test problem, in the order [`NAMES`] lists them.
const CATALOGUE: [Entry; 7] = [
    Entry {
        name: "sphere",
        min_dim: 1,
        build: |d| Box::new(Sphere::new(d)),
    },
    Entry {
        name: "rastrigin",
        min_dim: 1,
        build: |d| Box::new(Rastrigin::new(d)),
    },
    Entry {
        name: "rosenbrock",
        min_dim: 2,
        build: |d| Box::new(Rosenbrock::new(d)),
    },
    Entry {
        name: "ackley",
        min_dim: 1,
        build: |d| Box::new(Ackley::new(d)),
    },
    Entry {
        name: "zdt1",
        min_dim: 2,
        build: |d| Box::new(Zdt::new(ZdtKind::Zdt1, d)),
    },
    Entry {
        name: "zdt2",
        min_dim: 2,
        build: |d| Box::new(Zdt::new(ZdtKind::Zdt2, d)),
    },
    Entry {
        name: "zdt3",
        min_dim: 2,
        build: |d| Box::new(Zdt::new(ZdtKind::Zdt3, d)),
    },
];

/// Names [`by_name`] accepts, in catalogue order.
pub const NAMES: [&str; CATALOGUE.len()] = {
    let mut names = [""; CATALOGUE.len()];
    let mut i = 0;
    while i < CATALOGUE.len() {
        names[i] = CATALOGUE[i].name;
        i += 1;
    }
    names
};

/// Unknown problem name or unusable dimension.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProblemLookupError {
    /// No problem has that name.
    #[error("unknown problem `{0}`; expected one of {names}", names = NAMES.join(", "))]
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

/// The problem called `name` (any case) in dimension `dim` (default: 30).
pub fn by_name(name: &str, dim: Option<usize>) -> Result<Box<dyn TestProblem>, ProblemLookupError> {
    let d = dim.unwrap_or(30);
    let lower = name.to_ascii_lowercase();
    let entry = CATALOGUE
        .iter()
        .find(|e| e.name == lower)
        .ok_or(ProblemLookupError::Unknown(lower))?;
    if d < entry.min_dim {
        return Err(ProblemLookupError::Dimension {
            name: entry.name,
            min: entry.min_dim,
            got: d,
        });
    }
    Ok((entry.build)(d))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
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
        assert_eq!(
            by_name("Nope", None).err().unwrap().to_string(),
            "unknown problem `nope`; expected one of sphere, rastrigin, rosenbrock, ackley, zdt1, zdt2, zdt3"
        );
        assert_eq!(by_name("ZDT2", Some(3)).unwrap().name(), "zdt2");
        assert!(matches!(
            by_name("zdt1", Some(1)),
            Err(ProblemLookupError::Dimension { .. })
        ));
    }
}

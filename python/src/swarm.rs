//! `cosim.swarm.minimize`'s native half: a [`cosim_swarm`] run on a Python function that
//! scores a whole batch at once.

use crate::{f64_bytes, CosimError};
use cosim_swarm::problem::{Batch, Bound as Interval, Evaluation, Problem, ProblemError};
use cosim_swarm::{Algorithm, Executor, SwarmConfig};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// The problem: `call(points, n, d)` is the Python adapter, which hands `f` an `(n, d)`
/// array and gives back its `(n, m)` result as bytes.
struct PyProblem<'py> {
    call: Bound<'py, PyAny>,
    bounds: Vec<Interval>,
    objectives: usize,
    /// The exception `f` raised (or the wrong result it gave), raised again once the
    /// swarm has stopped.
    error: Option<PyErr>,
}

impl Problem for PyProblem<'_> {
    fn bounds(&self) -> &[Interval] {
        &self.bounds
    }

    fn n_objectives(&self) -> usize {
        self.objectives
    }

    fn evaluate(&mut self, batch: &Batch<'_>) -> Result<Vec<Evaluation>, ProblemError> {
        call_batch(&self.call, batch.points, self.bounds.len(), self.objectives).map_err(|e| {
            self.error = Some(e);
            ProblemError::Failed("the Python function failed".into())
        })
    }
}

/// Scores `points` (each `d` long) with the Python adapter `call` and checks its
/// `(n, m)` answer: every value finite.
fn call_batch(
    call: &Bound<'_, PyAny>,
    points: &[Vec<f64>],
    d: usize,
    m: usize,
) -> PyResult<Vec<Evaluation>> {
    let n = points.len();
    // One copy of each point's values into the bytes Python reads.
    let bytes = PyBytes::new_with(call.py(), n * d * 8, |buf| {
        for (chunk, p) in buf.chunks_exact_mut(d * 8).zip(points) {
            chunk.copy_from_slice(bytemuck::cast_slice(p));
        }
        Ok(())
    })?;
    let answer = call
        .call1((bytes, n, d))?
        .cast_into::<PyBytes>()
        .map_err(PyErr::from)?;
    let raw = answer.as_bytes();
    if raw.len() != n * m * 8 {
        return Err(PyValueError::new_err(format!(
            "f returned {} values for a batch of {n} points; it must return an array of shape ({n}, {m}): one row per point, one column per objective",
            raw.len() / 8
        )));
    }
    let mut values = vec![0.0f64; n * m];
    bytemuck::cast_slice_mut::<f64, u8>(&mut values).copy_from_slice(raw);
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "f returned {} for point {} (objective {}); objectives must be finite: give points you cannot score a large finite penalty",
            values[i],
            i / m,
            i % m
        )));
    }
    Ok(values
        .chunks_exact(m)
        .map(|row| Evaluation::ok(row.to_vec()))
        .collect())
}

/// The benchmark of the per-batch overhead: `reps` calls of the adapter `call` on a batch
/// of `n` points of `d` values, each answer read and checked as a run does. Returns the
/// wall time of all of them (seconds); the bench subtracts `f`'s own time, which it
/// measures inside `f`.
#[pyfunction]
pub fn time_batches(
    call: Bound<'_, PyAny>,
    n: usize,
    d: usize,
    m: usize,
    reps: usize,
) -> PyResult<f64> {
    let points: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..d).map(|j| ((i * d + j) % 97) as f64 / 97.0).collect())
        .collect();
    let started = std::time::Instant::now();
    for _ in 0..reps {
        std::hint::black_box(call_batch(&call, &points, d, m)?);
    }
    Ok(started.elapsed().as_secs_f64())
}

/// Runs `algorithm` from `seed` on `call` (see [`PyProblem`]) within `bounds`
/// (`[(lo, hi), ...]`) for `evals` evaluations (or `iterations`), `options` (JSON of
/// further `SwarmConfig` fields) on top of the library's defaults. Returns a dict: the
/// front's points and objectives (native float64 bytes, row-major), the best, the history
/// (JSON of the per-iteration records), the counts and why it ended.
#[pyfunction]
#[pyo3(signature = (call, bounds, objectives, algorithm, seed, evals=None, iterations=None, population=None, options=None))]
#[allow(clippy::too_many_arguments)]
pub fn minimize<'py>(
    py: Python<'py>,
    call: Bound<'py, PyAny>,
    bounds: Vec<(f64, f64)>,
    objectives: usize,
    algorithm: &str,
    seed: u64,
    evals: Option<usize>,
    iterations: Option<usize>,
    population: Option<usize>,
    options: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let algorithm: Algorithm = algorithm
        .parse()
        .map_err(|e: String| PyValueError::new_err(e))?;
    if bounds.is_empty() {
        return Err(PyValueError::new_err(
            "bounds is empty: give one (lo, hi) pair per decision variable",
        ));
    }
    for (i, (lo, hi)) in bounds.iter().enumerate() {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(PyValueError::new_err(format!(
                "bounds[{i}] is ({lo}, {hi}): each bound must be finite with lo < hi"
            )));
        }
    }
    if objectives == 0 || objectives > cosim_swarm::problem::MAX_OBJECTIVES {
        return Err(PyValueError::new_err(format!(
            "objectives={objectives}: the swarms minimise 1 or {} objectives",
            cosim_swarm::problem::MAX_OBJECTIVES
        )));
    }
    let mut config = match options {
        None => SwarmConfig::default(),
        Some(text) => {
            let mut base = serde_json::to_value(SwarmConfig::default())
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            let over: serde_json::Value = serde_json::from_str(text)
                .map_err(|e| PyValueError::new_err(format!("options: {e}")))?;
            merge(&mut base, over);
            serde_json::from_value(base).map_err(|e| {
                PyValueError::new_err(format!(
                    "options: {e} (the swarm's settings, as in the [swarm] table of a config)"
                ))
            })?
        }
    };
    config.algorithm = algorithm;
    if let Some(p) = population {
        config.population = p;
        let d = &mut config.dynamic;
        if p < d.min_population || p > d.max_population {
            d.min_population = (p / 2).max(1);
            d.max_population = p.saturating_mul(2);
        }
    }
    match (evals, iterations) {
        (None, None) => {
            return Err(PyValueError::new_err(
                "give a budget: evals=N (evaluations, counted exactly) or iterations=N",
            ))
        }
        (e, i) => {
            config.max_evals = e;
            config.iterations = i;
        }
    }
    config
        .validate()
        .map_err(|e| PyValueError::new_err(format!("the swarm's settings: {e}")))?;
    let mut problem = PyProblem {
        call,
        bounds: bounds
            .iter()
            .map(|&(lo, hi)| Interval::new(lo, hi))
            .collect(),
        objectives,
        error: None,
    };
    let outcome = Executor::new(config, seed).run(&mut problem);
    if let Some(e) = problem.error.take() {
        return Err(e);
    }
    let outcome = outcome.map_err(|e| CosimError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    let mut front = outcome.front.clone();
    front.sort_by(|a, b| a.objectives[0].total_cmp(&b.objectives[0]));
    d.set_item(
        "front_x",
        f64_bytes(py, front.iter().flat_map(|s| s.params.iter().copied())),
    )?;
    d.set_item(
        "front_f",
        f64_bytes(py, front.iter().flat_map(|s| s.objectives.iter().copied())),
    )?;
    d.set_item("front_len", front.len())?;
    if let Some(b) = &outcome.best {
        d.set_item("best_x", b.params.clone())?;
        d.set_item("best_f", b.objectives.clone())?;
    }
    d.set_item(
        "history",
        serde_json::to_string(&outcome.history)
            .map_err(|e| PyValueError::new_err(e.to_string()))?,
    )?;
    d.set_item("evaluations", outcome.evaluations)?;
    d.set_item("iterations", outcome.iterations)?;
    d.set_item("termination", format!("{:?}", outcome.termination))?;
    d.set_item("algorithm", outcome.algorithm.to_string())?;
    Ok(d)
}

/// `over` merged into `base` key by key (objects recursively).
fn merge(base: &mut serde_json::Value, over: serde_json::Value) {
    match (base, over) {
        (serde_json::Value::Object(b), serde_json::Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// The exact hypervolume of the two-objective `points` against `reference`; with `ideal`
/// and `nadir`, of the points normalised by them (`(f - ideal) / (nadir - ideal)`), as
/// `cosim optimize` reports it.
#[pyfunction]
#[pyo3(signature = (points, reference, ideal=None, nadir=None))]
pub fn hypervolume(
    points: Vec<(f64, f64)>,
    reference: (f64, f64),
    ideal: Option<(f64, f64)>,
    nadir: Option<(f64, f64)>,
) -> PyResult<f64> {
    let points: Vec<[f64; 2]> = points.into_iter().map(|(a, b)| [a, b]).collect();
    let reference = [reference.0, reference.1];
    Ok(match (ideal, nadir) {
        (None, None) => cosim_swarm::metrics::hypervolume_2d(&points, reference),
        (Some(i), Some(n)) => {
            if !(n.0 > i.0 && n.1 > i.1) {
                return Err(PyValueError::new_err(format!(
                    "nadir {n:?} must exceed ideal {i:?} in both objectives"
                )));
            }
            cosim_swarm::metrics::normalized_hypervolume_2d(
                &points,
                [i.0, i.1],
                [n.0, n.1],
                reference,
            )
        }
        _ => {
            return Err(PyValueError::new_err(
                "give both ideal and nadir to normalise, or neither",
            ))
        }
    })
}

/// The baseline of `examples/python/bench_swarm.py`: the same swarm on the Rust test
/// problem `name` (`zdt1`, ...), no Python in the loop. Returns the wall time of the run
/// (seconds), its batches, and its front's objectives (native float64 bytes, sorted by
/// the first).
#[pyfunction]
#[pyo3(signature = (name, algorithm, seed, evals, population=None, dim=None))]
pub fn run_test_problem<'py>(
    py: Python<'py>,
    name: &str,
    algorithm: &str,
    seed: u64,
    evals: usize,
    population: Option<usize>,
    dim: Option<usize>,
) -> PyResult<(f64, usize, Bound<'py, PyBytes>)> {
    let algorithm: Algorithm = algorithm
        .parse()
        .map_err(|e: String| PyValueError::new_err(e))?;
    let mut problem = cosim_swarm::problems::by_name(name, dim)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let mut config = SwarmConfig {
        algorithm,
        max_evals: Some(evals),
        iterations: None,
        ..SwarmConfig::default()
    };
    if let Some(p) = population {
        config.population = p;
    }
    config
        .validate()
        .map_err(|e| PyValueError::new_err(format!("the swarm's settings: {e}")))?;
    let started = std::time::Instant::now();
    let outcome = Executor::new(config, seed)
        .run(problem.as_mut())
        .map_err(|e| CosimError::new_err(e.to_string()))?;
    let seconds = started.elapsed().as_secs_f64();
    let mut front = outcome.front;
    front.sort_by(|a, b| a.objectives[0].total_cmp(&b.objectives[0]));
    Ok((
        seconds,
        outcome.history.len(),
        f64_bytes(py, front.iter().flat_map(|s| s.objectives.iter().copied())),
    ))
}

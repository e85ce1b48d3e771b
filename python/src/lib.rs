//! `cosim._native`: the native half of the `cosim` Python package (the Python half is
//! `python/cosim/`). It holds no study logic of its own:
//!
//! - `command` runs a `cosim` subcommand (`run`, `eval`, `compare`, `config`, `report`)
//!   in this process through `cosim_cli`, so a study from Python takes the same layering,
//!   validation, messages, worker processes and files as the command line. The work runs
//!   on a thread of its own with the GIL released; the calling thread waits in short
//!   slices and checks Python's signals, so Ctrl-C stops the run as the command line's
//!   handler does (checkpoint kept) and then raises `KeyboardInterrupt`.
//! - `worker` is the entry of the worker processes a study from Python starts
//!   (`python -m cosim._worker plant ...`, see `set_worker_program`).
//! - `minimize` runs a `cosim_swarm` swarm on a Python function of a batch.
//! - `serve_plant` serves a plant written in Python over the plant contract
//!   (`cosim_bus::shm::serve_plant`), calling back into Python once per control period.

use clap::Parser;
use cosim_bus::{EpisodeSpec, PlantNode, PlantStatus};
use cosim_cli::Command;
use cosim_optimizer::coordinator::interrupt;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::ffi::OsString;
use std::sync::mpsc;
use std::time::Duration;

mod swarm;

pyo3::create_exception!(
    cosim,
    CosimError,
    pyo3::exceptions::PyException,
    "A cosim command failed: bad input (the message names what is wrong and what to do), or a run that could not finish."
);

/// An error and its causes as one line, as every cosim binary prints it.
fn error_text(e: &anyhow::Error) -> String {
    cosim_bus::logging::error_line(e.as_ref())
        .trim_end()
        .to_string()
}

/// `argv` (without the program name) as a cosim command line.
fn parse(argv: Vec<String>) -> PyResult<Command> {
    cosim_cli::Cli::try_parse_from(std::iter::once("cosim".to_string()).chain(argv))
        .map(|cli| cli.command)
        .map_err(|e| CosimError::new_err(e.render().to_string().trim_end().to_string()))
}

/// How long the waiting thread sleeps between two checks of Python's signals.
const SIGNAL_SLICE: Duration = Duration::from_millis(50);

/// Runs `work` on a thread of its own with the GIL released, checking Python's signals
/// every [`SIGNAL_SLICE`]. A signal whose handler raises (Ctrl-C: `KeyboardInterrupt`)
/// asks the coordinator to stop ([`interrupt::request`]), waits for it to stop cleanly
/// (worker processes stopped, shared memory removed, checkpoint kept), and raises; a
/// `KeyboardInterrupt` carries what cosim said (how to resume).
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> anyhow::Result<T> + Send + 'static,
) -> PyResult<T> {
    interrupt::set_embedded();
    interrupt::clear();
    let (tx, rx) = mpsc::channel();
    let thread = std::thread::Builder::new()
        .name("cosim".into())
        .spawn(move || {
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
            let _ = tx.send(outcome);
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start cosim's thread: {e}")))?;
    let mut rx = rx;
    let finish = |outcome: std::thread::Result<anyhow::Result<T>>| match outcome {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(CosimError::new_err(error_text(&e))),
        Err(panic) => Err(PyRuntimeError::new_err(format!(
            "cosim failed unexpectedly (a bug: please report it): {}",
            panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("panic")
        ))),
    };
    loop {
        let (got, back) = py.detach(move || (rx.recv_timeout(SIGNAL_SLICE), rx));
        rx = back;
        match got {
            Ok(outcome) => {
                let _ = thread.join();
                return finish(outcome);
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                let _ = thread.join();
                return Err(PyRuntimeError::new_err(
                    "cosim's thread ended without a result",
                ));
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
        }
        if let Err(signal) = py.check_signals() {
            interrupt::request();
            let outcome = py.detach(move || rx.recv());
            let _ = thread.join();
            interrupt::clear();
            if signal.is_instance_of::<PyKeyboardInterrupt>(py) {
                let said = match outcome {
                    Ok(Ok(Err(e))) => error_text(&e),
                    _ => "interrupted".to_string(),
                };
                return Err(PyKeyboardInterrupt::new_err(said));
            }
            return Err(signal);
        }
    }
}

/// Runs the cosim subcommand `argv` (`["run", "--out", "out", ...]`) in this process,
/// with `config_text` (a name for messages and a TOML text) layered where `--config`'s
/// file would be. Returns what the command gives back as JSON text: `eval` its result,
/// `config` `{"toml": ..., "config": ..., "note": ...}`; `None` for the others, whose
/// output is their files.
#[pyfunction]
#[pyo3(signature = (argv, config_text=None))]
fn command(
    py: Python<'_>,
    argv: Vec<String>,
    config_text: Option<(String, String)>,
) -> PyResult<Option<String>> {
    cosim_bus::logging::init();
    match parse(argv)? {
        Command::Run(mut args) => {
            args.study.config_text = config_text;
            interruptible(py, move || cosim_cli::run::run(args))?;
            Ok(None)
        }
        Command::Eval(mut args) => {
            args.study.config_text = config_text;
            let v = interruptible(py, move || cosim_cli::eval::evaluate(args))?;
            Ok(Some(v.to_string()))
        }
        Command::Compare(mut args) => {
            args.study.config_text = config_text;
            interruptible(py, move || cosim_cli::compare::run(args))?;
            Ok(None)
        }
        Command::Config(mut args) => {
            args.study.config_text = config_text;
            let c = args
                .study
                .to_config()
                .map_err(|e| CosimError::new_err(error_text(&e)))?;
            let v = serde_json::json!({
                "toml": c.to_toml(),
                "config": c,
                "note": c.study.gravity_note(),
            });
            Ok(Some(v.to_string()))
        }
        Command::Report(args) => {
            interruptible(py, move || cosim_cli::report::run(args))?;
            Ok(None)
        }
        _ => Err(PyValueError::new_err(
            "cosim._native.command runs run, eval, compare, config and report; run the others with the cosim command line",
        )),
    }
}

/// The TOML text of the config file `file` or the TOML text `base` (or nothing) with the
/// JSON object `overrides` layered on it key by key: how `cosim.config(file=...,
/// **overrides)` and `Config.replace` hand both layers over as one config text. A config
/// file is read as `--config` reads it.
#[pyfunction]
#[pyo3(signature = (overrides, file=None, base=None))]
fn layer_overrides(
    overrides: &str,
    file: Option<std::path::PathBuf>,
    base: Option<&str>,
) -> PyResult<String> {
    let mut table = match (&file, base) {
        (Some(_), Some(_)) => {
            return Err(PyValueError::new_err(
                "give a config file or a base text, not both",
            ))
        }
        (None, Some(text)) => toml::from_str::<toml::Table>(text)
            .map_err(|e| CosimError::new_err(format!("the config text: {e}")))?,
        (Some(path), None) => {
            let text = cosim_cli::study_args::read_config_file(path)
                .map_err(|e| CosimError::new_err(error_text(&e)))?;
            toml::from_str::<toml::Table>(&text)
                .map_err(|e| CosimError::new_err(format!("config file {}: {e}", path.display())))?
        }
        (None, None) => toml::Table::new(),
    };
    let json: serde_json::Value = serde_json::from_str(overrides)
        .map_err(|e| PyValueError::new_err(format!("the overrides are not JSON: {e}")))?;
    let serde_json::Value::Object(map) = json else {
        return Err(PyValueError::new_err(
            "the overrides must be a mapping of config keys",
        ));
    };
    for (key, value) in map {
        let value = to_toml(&key, value)?;
        // `swarm.population = 10` as well as `swarm = {population = 10}`.
        let path: Vec<&str> = key.split('.').collect();
        set_path(&mut table, &path, value, &key)?;
    }
    toml::to_string(&table).map_err(|e| CosimError::new_err(format!("the overrides: {e}")))
}

/// `value` as TOML; `None` (JSON null), which TOML cannot hold, is refused by its key.
fn to_toml(key: &str, value: serde_json::Value) -> PyResult<toml::Value> {
    if contains_null(&value) {
        return Err(CosimError::new_err(format!(
            "config key `{key}`: None is not a config value; leave the key out to keep the preset's"
        )));
    }
    toml::Value::try_from(value)
        .map_err(|e| CosimError::new_err(format!("config key `{key}`: {e}")))
}

fn contains_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => true,
        serde_json::Value::Array(a) => a.iter().any(contains_null),
        serde_json::Value::Object(o) => o.values().any(contains_null),
        _ => false,
    }
}

/// Sets `path` in `table` to `value`, merging tables key by key (a layer's table keeps the
/// keys it does not name).
fn set_path(table: &mut toml::Table, path: &[&str], value: toml::Value, key: &str) -> PyResult<()> {
    let Some((first, rest)) = path.split_first() else {
        return Ok(());
    };
    if first.is_empty() {
        return Err(CosimError::new_err(format!(
            "config key `{key}` has an empty part: write keys as `swarm.population`"
        )));
    }
    if rest.is_empty() {
        match (table.get_mut(*first), value) {
            (Some(toml::Value::Table(below)), toml::Value::Table(above)) => {
                for (k, v) in above {
                    set_path(below, &[k.as_str()], v, key)?;
                }
            }
            (_, value) => {
                table.insert((*first).to_string(), value);
            }
        }
        return Ok(());
    }
    let entry = table
        .entry((*first).to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    match entry {
        toml::Value::Table(inner) => set_path(inner, rest, value, key),
        _ => Err(CosimError::new_err(format!(
            "config key `{key}`: `{first}` is a value, not a table"
        ))),
    }
}

/// Makes the worker processes of every study this process runs start as `program`
/// followed by `plant ...` or `controller` (the package gives `[sys.executable, "-m",
/// "cosim._worker"]`: this process is the Python interpreter, not the `cosim`
/// executable).
#[pyfunction]
fn set_worker_program(program: Vec<String>) -> PyResult<()> {
    cosim_optimizer::coordinator::process::set_worker_program(
        program.into_iter().map(OsString::from).collect(),
    )
    .map_err(PyValueError::new_err)
}

/// A worker process: `argv` is `plant ...` or `controller ...` as the coordinator gives
/// it. Returns the exit status (0, or 2 after printing the error as `cosim` does).
#[pyfunction]
fn worker(py: Python<'_>, argv: Vec<String>) -> i32 {
    cosim_bus::logging::init();
    let result = match parse(argv) {
        Ok(Command::Plant(args)) => py.detach(move || cosim_cli::worker::run_plant(args)),
        Ok(Command::Controller(args)) => py.detach(move || cosim_cli::worker::run_controller(args)),
        Ok(_) => Err(anyhow::anyhow!(
            "cosim._worker runs `plant ...` or `controller ...`, the worker processes of a study"
        )),
        Err(e) => {
            eprintln!("{e}");
            return 2;
        }
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", error_text(&e));
            2
        }
    }
}

/// A plant written in Python, as the plant half of a worker: the driver object of
/// `cosim.plant.serve` holds the state in numpy arrays (lanes x dof, float64, C order)
/// and this node moves the wire's samples in and out of them.
struct PyPlantNode<'py> {
    driver: Bound<'py, PyAny>,
    dof: usize,
    name: String,
    lanes: usize,
    dt: f64,
    /// Addresses of the driver's `q`, `qd` and `tau` arrays (each `lanes * dof` f64),
    /// valid while the driver holds them: it allocates them in `begin` and keeps them
    /// until the next `begin`.
    q: *mut f64,
    qd: *mut f64,
    tau: *mut f64,
    /// Lanes given a non-finite torque: NaN until the next episode, as in the built-in
    /// plants.
    bad: Vec<bool>,
}

impl PyPlantNode<'_> {
    fn len(&self) -> usize {
        self.lanes * self.dof
    }

    /// Prints a Python exception of the user's plant with its traceback (the coordinator
    /// shows the plant's stderr when the episode fails).
    fn report(&self, what: &str, e: PyErr) {
        eprintln!("cosim.plant: the plant's {what} raised an exception:");
        e.print(self.driver.py());
    }
}

impl PlantNode for PyPlantNode<'_> {
    fn dof(&self) -> usize {
        self.dof
    }

    fn name(&self) -> String {
        self.name.clone()
    }

    fn begin(&mut self, spec: &EpisodeSpec) -> Result<(), PlantStatus> {
        let (lanes, dof) = (spec.lanes as usize, self.dof);
        if spec.dof as usize != dof {
            return Err(PlantStatus::DofMismatch);
        }
        if cosim_bus::check_lane_count(lanes).is_err() {
            return Err(PlantStatus::BadLanes);
        }
        if cosim_bus::check_spec(spec).is_err() {
            return Err(PlantStatus::BadSpec);
        }
        let n = lanes * dof;
        let finite = spec.q0[..n]
            .iter()
            .chain(&spec.qd0[..n])
            .all(|v| v.is_finite());
        if !(finite && spec.dt > 0.0 && spec.dt.is_finite()) {
            return Err(PlantStatus::BadSpec);
        }
        let g = spec.gravity;
        let began = self
            .driver
            .call_method1("_begin", (lanes, (g[0], g[1], g[2])))
            .and_then(|r| r.extract::<Option<(usize, usize, usize)>>());
        let (q, qd, tau) = match began {
            Ok(Some(addresses)) => addresses,
            Ok(None) => return Err(PlantStatus::GravityUnsupported),
            Err(e) => {
                self.report("set-up", e);
                return Err(PlantStatus::Internal);
            }
        };
        if q == 0 || qd == 0 || tau == 0 {
            return Err(PlantStatus::Internal);
        }
        (self.q, self.qd, self.tau) = (q as *mut f64, qd as *mut f64, tau as *mut f64);
        self.lanes = lanes;
        self.dt = spec.dt;
        self.bad = vec![false; lanes];
        // SAFETY: the driver just allocated q and qd as C-ordered float64 arrays of
        // lanes x dof and holds them (see the field's comment).
        unsafe {
            std::slice::from_raw_parts_mut(self.q, n).copy_from_slice(&spec.q0[..n]);
            std::slice::from_raw_parts_mut(self.qd, n).copy_from_slice(&spec.qd0[..n]);
        }
        if let Err(e) = self.driver.call_method0("_reset") {
            self.report("reset", e);
            return Err(PlantStatus::Internal);
        }
        Ok(())
    }

    fn write_state(&self, q: &mut [f64], qd: &mut [f64]) {
        let n = self.len();
        // SAFETY: as in `begin`; the driver's arrays live until the next `begin`.
        unsafe {
            q[..n].copy_from_slice(std::slice::from_raw_parts(self.q, n));
            qd[..n].copy_from_slice(std::slice::from_raw_parts(self.qd, n));
        }
    }

    fn advance(&mut self, tau: &[f64]) -> Result<(), PlantStatus> {
        let (n, dof) = (self.len(), self.dof);
        // SAFETY: as in `begin`.
        let held = unsafe { std::slice::from_raw_parts_mut(self.tau, n) };
        for (l, (dst, src)) in held.chunks_mut(dof).zip(tau[..n].chunks(dof)).enumerate() {
            if src.iter().all(|t| t.is_finite()) {
                dst.copy_from_slice(src);
            } else {
                self.bad[l] = true;
                dst.fill(0.0);
            }
        }
        if let Err(e) = self.driver.call_method1("_step", (self.dt,)) {
            self.report("step", e);
            return Err(PlantStatus::Internal);
        }
        if self.bad.iter().any(|b| *b) {
            // SAFETY: as in `begin`.
            let (q, qd) = unsafe {
                (
                    std::slice::from_raw_parts_mut(self.q, n),
                    std::slice::from_raw_parts_mut(self.qd, n),
                )
            };
            for (l, _) in self.bad.iter().enumerate().filter(|(_, b)| **b) {
                q[l * dof..(l + 1) * dof].fill(f64::NAN);
                qd[l * dof..(l + 1) * dof].fill(f64::NAN);
            }
        }
        Ok(())
    }
}

/// Serves `driver` (a `cosim.plant._Driver`) as the plant of the worker the environment
/// names (`COSIM_RUN`, `COSIM_WORKER`, as `cosim run --plant-cmd` sets them), until the
/// coordinator shuts it down, a termination signal arrives or the coordinator goes away.
#[pyfunction]
#[pyo3(signature = (driver, dof, name, run=None, worker=None))]
fn serve_plant(
    driver: Bound<'_, PyAny>,
    dof: usize,
    name: String,
    run: Option<String>,
    worker: Option<u32>,
) -> PyResult<()> {
    cosim_bus::logging::init();
    if dof == 0 || dof > cosim_bus::MAX_DOF {
        return Err(PyValueError::new_err(format!(
            "dof={dof}: a cosim plant has 1 to {} joints",
            cosim_bus::MAX_DOF
        )));
    }
    let opts = cosim_bus::shm::ServeOptions::from_env_or(run.as_deref(), worker)
        .map_err(|e| CosimError::new_err(e.to_string()))?;
    let mut node = PyPlantNode {
        driver,
        dof,
        name,
        lanes: 0,
        dt: 0.0,
        q: std::ptr::null_mut(),
        qd: std::ptr::null_mut(),
        tau: std::ptr::null_mut(),
        bad: Vec::new(),
    };
    cosim_bus::shm::serve_plant(&mut node, &opts)
        .map_err(|e| CosimError::new_err(format!("serving the plant: {e}")))
}

/// The swarm library's names and limits, for the Python side's checks and docs.
#[pyfunction]
fn limits(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("max_lanes", cosim_bus::MAX_LANES)?;
    d.set_item("max_dof", cosim_bus::MAX_DOF)?;
    d.set_item("max_objectives", cosim_swarm::problem::MAX_OBJECTIVES)?;
    Ok(d)
}

/// `bytes` of `values` in native byte order (what `numpy.frombuffer` reads as float64).
pub(crate) fn f64_bytes<'py>(
    py: Python<'py>,
    values: impl Iterator<Item = f64>,
) -> Bound<'py, PyBytes> {
    let mut buf = Vec::new();
    for v in values {
        buf.extend_from_slice(&v.to_ne_bytes());
    }
    PyBytes::new(py, &buf)
}

/// The module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CosimError", m.py().get_type::<CosimError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(command, m)?)?;
    m.add_function(wrap_pyfunction!(layer_overrides, m)?)?;
    m.add_function(wrap_pyfunction!(set_worker_program, m)?)?;
    m.add_function(wrap_pyfunction!(worker, m)?)?;
    m.add_function(wrap_pyfunction!(serve_plant, m)?)?;
    m.add_function(wrap_pyfunction!(limits, m)?)?;
    m.add_function(wrap_pyfunction!(swarm::minimize, m)?)?;
    m.add_function(wrap_pyfunction!(swarm::hypervolume, m)?)?;
    m.add_function(wrap_pyfunction!(swarm::run_test_problem, m)?)?;
    m.add_function(wrap_pyfunction!(swarm::time_batches, m)?)?;
    Ok(())
}

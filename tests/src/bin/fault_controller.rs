//! A deliberately faulty controller for the end-to-end tests: cosim's own tracking
//! controller, except that the first process to finish an episode (the one that finds no
//! `--marker FILE`) creates FILE and sends a result that disagrees with its episode; its
//! successors behave. Started through the coordinator's test hook
//! (`COSIM_TEST_CONTROLLER_CMD`).
//!
//! - `--mode extra-lanes --lanes K`: the result claims K lanes more than the episode has
//!   (1: one lane too many, the silent shift of later particles; 300: past any array).
//! - `--mode nan-objective`: lane 0's first objective is NaN.

use cosim_bus::shm::ServeOptions;
use cosim_bus::{
    ControllerNode, EpisodeResult, EpisodeSpec, ParamsHeader, Reference, WorkerStatus,
};
use cosim_controller::TrackingController;
use std::path::PathBuf;
use std::process::ExitCode;

struct Faulty {
    inner: TrackingController,
    mode: String,
    extra_lanes: u32,
    marker: PathBuf,
}

impl ControllerNode for Faulty {
    fn begin(
        &mut self,
        spec: &EpisodeSpec,
        params: &ParamsHeader,
        values: &[f64],
        reference: &Reference,
    ) -> Result<(), WorkerStatus> {
        self.inner.begin(spec, params, values, reference)
    }
    fn step(&mut self, k: usize, q: &[f64], qd: &[f64], tau: &mut [f64]) {
        self.inner.step(k, q, qd, tau)
    }
    fn step_with_sin_cos(
        &mut self,
        k: usize,
        q: &[f64],
        qd: &[f64],
        sin_cos: Option<&[f64]>,
        tau: &mut [f64],
    ) {
        self.inner.step_with_sin_cos(k, q, qd, sin_cos, tau)
    }
    fn finish(&mut self, q: &[f64], qd: &[f64]) {
        self.inner.finish(q, qd)
    }
    fn write_result(&self, result: &mut EpisodeResult) {
        self.inner.write_result(result);
        let first = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&self.marker)
            .is_ok();
        if !first {
            return;
        }
        match self.mode.as_str() {
            "extra-lanes" => result.lanes += self.extra_lanes,
            _ => result.objectives[0] = f64::NAN,
        }
    }
}

fn arg(name: &str) -> Option<String> {
    std::env::args().skip_while(|a| a != name).nth(1)
}

fn main() -> ExitCode {
    let mode = arg("--mode").unwrap_or_default();
    if !matches!(mode.as_str(), "extra-lanes" | "nan-objective") {
        eprintln!("fault_controller: unknown --mode {mode:?}; use extra-lanes or nan-objective");
        return ExitCode::from(2);
    }
    let Some(marker) = arg("--marker") else {
        eprintln!("fault_controller: needs --marker FILE");
        return ExitCode::from(2);
    };
    let extra_lanes = arg("--lanes").and_then(|v| v.parse().ok()).unwrap_or(1);
    let opts = match ServeOptions::from_env() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("fault_controller: {e}");
            return ExitCode::from(2);
        }
    };
    let mut controller = Faulty {
        inner: TrackingController::new(),
        mode,
        extra_lanes,
        marker: marker.into(),
    };
    match cosim_bus::shm::serve_controller(&mut controller, &opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fault_controller: error: {e}");
            ExitCode::from(2)
        }
    }
}

//! The `Plant` trait: what a physics model of an arm must do to be driven lane by lane,
//! and its adapter to the exchange's [`PlantNode`].

use cosim_bus::{check_lane_count, EpisodeSpec, PlantNode, PlantStatus};

/// A simulated arm holding several independent lanes (one particle's episode each).
///
/// State is lane-major: lane `l`, joint `j` at `l * dof + j`. A lane's trajectory must
/// depend only on its own initial state and torques, never on the other lanes.
pub trait Plant {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// A short name for logs and the hello message.
    fn name(&self) -> String;
    /// Makes room for exactly `lanes` lanes (1..=[`cosim_bus::MAX_LANES`]).
    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus>;
    /// Puts lane `lane` at joint positions `q0` and velocities `qd0` (each `dof` long),
    /// exactly: the lane's history is forgotten.
    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]);
    /// Holds `tau` (lane-major, N·m) over `dt` seconds and advances every lane.
    fn step(&mut self, tau: &[f64], dt: f64);
    /// Writes joint positions and velocities of every lane, lane-major.
    fn read_state(&self, q: &mut [f64], qd: &mut [f64]);
}

/// Runs any [`Plant`] as the plant half of a worker.
#[derive(Debug)]
pub struct PlantAdapter<P> {
    plant: P,
    dt: f64,
}

impl<P: Plant> PlantAdapter<P> {
    /// Wraps `plant`.
    pub fn new(plant: P) -> Self {
        Self { plant, dt: 0.0 }
    }

    /// The wrapped plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }
}

impl<P: Plant> PlantNode for PlantAdapter<P> {
    fn dof(&self) -> usize {
        self.plant.dof()
    }

    fn name(&self) -> String {
        self.plant.name()
    }

    fn begin(&mut self, spec: &EpisodeSpec) -> Result<(), PlantStatus> {
        let (lanes, dof) = (spec.lanes as usize, self.plant.dof());
        if spec.dof as usize != dof {
            return Err(PlantStatus::DofMismatch);
        }
        if check_lane_count(lanes).is_err() {
            return Err(PlantStatus::BadLanes);
        }
        // Nothing below indexes the wire's arrays with counts past their size.
        if dof > cosim_bus::MAX_DOF || cosim_bus::check_spec(spec).is_err() {
            return Err(PlantStatus::BadSpec);
        }
        let finite = spec.q0[..lanes * dof]
            .iter()
            .chain(&spec.qd0[..lanes * dof])
            .all(|v| v.is_finite());
        if !(finite && spec.dt > 0.0 && spec.dt.is_finite()) {
            return Err(PlantStatus::Internal);
        }
        self.plant.set_lanes(lanes)?;
        for l in 0..lanes {
            let r = l * dof..(l + 1) * dof;
            self.plant.reset_lane(l, &spec.q0[r.clone()], &spec.qd0[r]);
        }
        self.dt = spec.dt;
        Ok(())
    }

    fn write_state(&self, q: &mut [f64], qd: &mut [f64]) {
        self.plant.read_state(q, qd);
    }

    fn advance(&mut self, tau: &[f64]) -> Result<(), PlantStatus> {
        self.plant.step(tau, self.dt);
        Ok(())
    }
}

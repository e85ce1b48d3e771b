//! `serve`: run any [`Plant`] as a worker's plant process (over iceoryx2).

use crate::plant::{Plant, PlantAdapter};
use cosim_bus::shm::{self, ServeOptions};
use cosim_bus::ExchangeError;

/// Serves `plant` for the worker named by `opts` until the coordinator shuts it down, a
/// termination signal arrives, or the parent process goes away.
///
/// ```no_run
/// # use cosim_model::model::ArmModel;
/// # use cosim_plant::{serve, RapierArm, RapierOptions};
/// let plant = RapierArm::new(ArmModel::single_joint(), RapierOptions::default()).unwrap();
/// let opts = cosim_bus::shm::ServeOptions::from_env().unwrap();
/// serve(plant, &opts).unwrap();
/// ```
pub fn serve<P: Plant>(plant: P, opts: &ServeOptions) -> Result<(), ExchangeError> {
    let mut node = PlantAdapter::new(plant);
    shm::serve_plant(&mut node, opts)
}

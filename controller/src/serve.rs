//! `serve`: run the tracking controller as a worker's controller process.

use crate::controller_node::TrackingController;
use cosim_bus::shm::{self, ServeOptions};
use cosim_bus::ExchangeError;

/// Serves a [`TrackingController`] for the worker named by `opts` until shut down.
pub fn serve(opts: &ServeOptions) -> Result<(), ExchangeError> {
    shm::serve_controller(&mut TrackingController::new(), opts)
}

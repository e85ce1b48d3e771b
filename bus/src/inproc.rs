//! The in-process transport: plant and controller of a worker called in turn on one
//! thread, through the same [`PlantNode`] / [`ControllerNode`] code the shared-memory
//! processes run. It is the baseline the ensemble is measured against and the fallback
//! where shared memory is unavailable.

use crate::error::ExchangeError;
use crate::exchange::{
    failed_result, validate_request, ControllerNode, Exchange, Params, PlantNode, Reference,
};
use crate::wire::{EpisodeResult, EpisodeSpec, WorkerStatus};

/// One worker whose plant and controller live in this thread.
pub struct InprocWorker<P, C> {
    plant: P,
    controller: C,
    reference: Option<Reference>,
    q: Vec<f64>,
    qd: Vec<f64>,
    sin_cos: Vec<f64>,
    tau: Vec<f64>,
}

impl<P: PlantNode, C: ControllerNode> InprocWorker<P, C> {
    /// A worker made of `plant` and `controller`.
    pub fn new(plant: P, controller: C) -> Self {
        Self {
            plant,
            controller,
            reference: None,
            q: Vec::new(),
            qd: Vec::new(),
            sin_cos: Vec::new(),
            tau: Vec::new(),
        }
    }

    /// The plant, e.g. to time it.
    pub fn plant(&self) -> &P {
        &self.plant
    }
}

impl<P: PlantNode, C: ControllerNode> Exchange for InprocWorker<P, C> {
    fn set_reference(&mut self, reference: &Reference) -> Result<(), ExchangeError> {
        reference.validate()?;
        self.reference = Some(reference.clone());
        Ok(())
    }

    fn run_episode(
        &mut self,
        spec: &EpisodeSpec,
        params: &Params,
    ) -> Result<Box<EpisodeResult>, ExchangeError> {
        validate_request(spec, params)?;
        let dof = self.plant.dof();
        if dof != spec.dof as usize {
            return Ok(failed_result(
                spec,
                WorkerStatus::DofMismatch,
                0,
                dof as u32,
            ));
        }
        let Some(reference) = self.reference.as_ref().filter(|r| r.tag == spec.reference) else {
            return Ok(failed_result(spec, WorkerStatus::NoReference, 0, 0));
        };
        if let Err(status) =
            crate::plant_takes(spec, &self.plant).and_then(|()| self.plant.begin(spec))
        {
            return Ok(failed_result(
                spec,
                WorkerStatus::PlantRefused,
                0,
                status as u32,
            ));
        }
        if let Err(status) = crate::controller_takes(spec, &self.controller).and_then(|()| {
            self.controller
                .begin(spec, &params.header, &params.values, reference)
        }) {
            return Ok(failed_result(spec, status, 0, 0));
        }
        let n = spec.lanes as usize * dof;
        self.q.resize(n, 0.0);
        self.qd.resize(n, 0.0);
        self.sin_cos.resize(2 * n, 0.0);
        self.tau.resize(n, 0.0);
        for k in 0..spec.steps as usize {
            self.plant.write_state(&mut self.q, &mut self.qd);
            let sin_cos = self
                .plant
                .write_joint_sin_cos(&mut self.sin_cos)
                .then_some(&self.sin_cos[..]);
            self.controller
                .step_with_sin_cos(k, &self.q, &self.qd, sin_cos, &mut self.tau);
            if let Err(status) = self.plant.advance(&self.tau) {
                return Ok(failed_result(
                    spec,
                    WorkerStatus::PlantRefused,
                    k as u32,
                    status as u32,
                ));
            }
        }
        self.plant.write_state(&mut self.q, &mut self.qd);
        self.controller.finish(&self.q, &self.qd);
        let mut result = failed_result(spec, WorkerStatus::Ok, 0, 0);
        self.controller.write_result(&mut result);
        crate::validate_result(spec, &result, "in-process controller")?;
        Ok(result)
    }
}

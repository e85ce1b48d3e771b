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
    /// Sets the gravitational acceleration in the arm's base frame (m/s², finite) that
    /// every lane feels from now on: the episode's [`EpisodeSpec::gravity`], set before
    /// each episode's lanes are reset.
    ///
    /// The default accepts only no gravity (`[0, 0, 0]`) and refuses any other with
    /// [`PlantStatus::GravityUnsupported`], so that a plant that models none refuses a
    /// study with gravity instead of simulating it without. A plant that models gravity
    /// overrides it (the built-in engines do).
    fn set_gravity(&mut self, gravity: [f64; 3]) -> Result<(), PlantStatus> {
        if gravity == [0.0; 3] {
            Ok(())
        } else {
            Err(PlantStatus::GravityUnsupported)
        }
    }
    /// Whether [`Plant::set_variants`] applies lanes' plant variants. Default false.
    fn takes_variants(&self) -> bool {
        false
    }
    /// Gives every lane its own plant variant from now on (`Some`, one per lane, after
    /// [`Plant::set_lanes`]: lane `l` simulates the plant's arm with `variants[l]` applied,
    /// [`cosim_model::variant::Variant::apply`]), or the nominal arm again (`None`). Set
    /// before each episode's lanes are reset; only the arm's part of a variant is the
    /// plant's (noise and delay are the controller's).
    ///
    /// The default accepts only `None` and refuses variants with
    /// [`PlantStatus::VariantsUnsupported`]; the built-in engines override it.
    fn set_variants(
        &mut self,
        variants: Option<&[cosim_bus::LaneVariant]>,
    ) -> Result<(), PlantStatus> {
        match variants {
            None => Ok(()),
            Some(_) => Err(PlantStatus::VariantsUnsupported),
        }
    }
    /// Puts lane `lane` at joint positions `q0` and velocities `qd0` (each `dof` long),
    /// exactly: the lane's history is forgotten.
    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]);
    /// Holds `tau` (lane-major, N·m) over `dt` seconds and advances every lane.
    fn step(&mut self, tau: &[f64], dt: f64);
    /// Writes joint positions and velocities of every lane, lane-major.
    fn read_state(&self, q: &mut [f64], qd: &mut [f64]);
    /// Writes `sin` then `cos` of every lane's `q_j + theta_offset_j` (lane-major pairs,
    /// `2 * lanes * dof`, bit for bit `f64::sin_cos` of the state [`Plant::read_state`]
    /// writes) and returns true, if the plant has them at hand; the default returns false
    /// (see [`PlantNode::write_joint_sin_cos`]).
    fn joint_sin_cos(&self, sin_cos: &mut [f64]) -> bool {
        let _ = sin_cos;
        false
    }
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
        self.plant.set_gravity(spec.gravity)?;
        self.plant.set_lanes(lanes)?;
        self.plant
            .set_variants((spec.variants != 0).then(|| &spec.variant[..lanes]))?;
        for l in 0..lanes {
            let r = l * dof..(l + 1) * dof;
            self.plant.reset_lane(l, &spec.q0[r.clone()], &spec.qd0[r]);
        }
        self.dt = spec.dt;
        Ok(())
    }

    fn takes_variants(&self) -> bool {
        self.plant.takes_variants()
    }

    fn write_state(&self, q: &mut [f64], qd: &mut [f64]) {
        self.plant.read_state(q, qd);
    }

    fn write_joint_sin_cos(&self, sin_cos: &mut [f64]) -> bool {
        self.plant.joint_sin_cos(sin_cos)
    }

    fn advance(&mut self, tau: &[f64]) -> Result<(), PlantStatus> {
        self.plant.step(tau, self.dt);
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::{EngineOptions, EnginePlant, PlantEngine};
    use cosim_bus::{zeroed_box, Command};
    use cosim_model::model::ArmModel;

    /// A plant that models no gravity: it keeps the trait's default `set_gravity`.
    struct Weightless;

    impl Plant for Weightless {
        fn dof(&self) -> usize {
            1
        }
        fn name(&self) -> String {
            "weightless".into()
        }
        fn set_lanes(&mut self, _lanes: usize) -> Result<(), PlantStatus> {
            Ok(())
        }
        fn reset_lane(&mut self, _lane: usize, _q0: &[f64], _qd0: &[f64]) {}
        fn step(&mut self, _tau: &[f64], _dt: f64) {}
        fn read_state(&self, _q: &mut [f64], _qd: &mut [f64]) {}
    }

    fn spec(gravity: [f64; 3]) -> Box<EpisodeSpec> {
        let mut s = zeroed_box::<EpisodeSpec>();
        s.episode = 1;
        s.command = Command::Run as u32;
        s.lanes = 2;
        s.dof = 1;
        s.steps = 10;
        s.dt = 1e-3;
        s.gravity = gravity;
        s
    }

    #[test]
    fn a_plant_without_gravity_refuses_an_episode_with_one() {
        let mut node = PlantAdapter::new(Weightless);
        assert_eq!(node.begin(&spec([0.0; 3])), Ok(()));
        assert_eq!(node.begin(&spec([-0.0, 0.0, -0.0])), Ok(()));
        assert_eq!(
            node.begin(&spec([0.0, 0.0, -9.81])),
            Err(PlantStatus::GravityUnsupported)
        );
        assert_eq!(
            node.begin(&spec([0.0, f64::NAN, 0.0])),
            Err(PlantStatus::BadSpec)
        );
    }

    #[test]
    fn each_episode_sets_the_built_in_plants_gravity() {
        // The single-joint rod (along x, turning about z) under gravity along -y is a
        // pendulum: it falls from rest at q = 0 towards -y. Gravity along z is along its
        // axis and does nothing to it.
        for engine in PlantEngine::ALL {
            let plant =
                EnginePlant::new(engine, ArmModel::single_joint(), EngineOptions::default());
            let mut node = PlantAdapter::new(plant.unwrap());
            let mut fall = |gravity| {
                node.begin(&spec(gravity)).unwrap();
                for _ in 0..10 {
                    node.advance(&[0.0, 0.0]).unwrap();
                }
                let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
                node.write_state(&mut q, &mut qd);
                assert_eq!(q[0].to_bits(), q[1].to_bits());
                q[0]
            };
            assert_eq!(fall([0.0; 3]), 0.0, "{engine}");
            assert!(fall([0.0, -9.81, 0.0]) < -1e-5, "{engine}");
            let along_axis = fall([0.0, 0.0, -9.81]);
            assert!(
                along_axis.abs() < 1e-12,
                "{engine}: gravity along the axis: {along_axis}"
            );
            assert_eq!(fall([0.0; 3]), 0.0, "{engine}: the next episode's gravity");
        }
    }
}

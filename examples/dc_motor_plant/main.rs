//! A substitute plant: N decoupled axes, each a DC servo motor with a current loop, a
//! gearbox and a rigid link, integrated analytically-accurately with RK4. It implements
//! [`cosim_plant::Plant`] and is served with [`cosim_plant::serve`]: that is all a new
//! Rust plant needs. Start it in a study with
//!
//! ```text
//! cosim run --preset single-joint --plant-cmd "target/release/examples/dc_motor_plant"
//! ```
//!
//! Model per axis (SI units), driven by a commanded joint torque `u`:
//!
//! ```text
//! current loop (first order):  di/dt = (u / (N Kt) - i) / tau_e ,  |u| <= N Kt i_max
//! joint:                       (J_link + N² J_rotor) qdd = N Kt i - b qd - c tanh(qd / v_c)
//! ```
//!
//! The tanh term is a smoothed Coulomb friction. The defaults give an axis close to the
//! built-in single-joint arm (same link inertia about the joint), so a study tuned on one
//! runs on the other.

use clap::Parser;
use cosim_bus::PlantStatus;
use cosim_plant::Plant;
use std::process::ExitCode;

/// Parameters of one axis.
#[derive(Clone, Copy, Debug)]
struct Axis {
    /// Link inertia about the joint (kg m²).
    j_link: f64,
    /// Rotor inertia (kg m²).
    j_rotor: f64,
    /// Gear ratio N.
    ratio: f64,
    /// Torque constant Kt (N m / A).
    kt: f64,
    /// Current-loop time constant (s).
    tau_e: f64,
    /// Largest current (A).
    i_max: f64,
    /// Viscous friction at the joint (N m s / rad).
    b: f64,
    /// Coulomb friction at the joint (N m).
    coulomb: f64,
    /// Velocity scale of the smoothed Coulomb term (rad/s).
    v_c: f64,
}

impl Default for Axis {
    fn default() -> Self {
        Self {
            // 1.70 kg titanium rod of 0.3 m about its end, as the built-in single joint.
            j_link: 0.0510,
            j_rotor: 1.0e-5,
            ratio: 31.6,
            kt: 0.05,
            tau_e: 2.0e-4,
            i_max: 12.66,
            b: 0.05,
            coulomb: 0.02,
            v_c: 0.01,
        }
    }
}

impl Axis {
    fn inertia(&self) -> f64 {
        self.j_link + self.ratio * self.ratio * self.j_rotor
    }

    /// Derivative of (q, qd, i) under commanded torque `u`.
    fn deriv(&self, s: [f64; 3], u: f64) -> [f64; 3] {
        let [_, qd, i] = s;
        let i_cmd = (u / (self.ratio * self.kt)).clamp(-self.i_max, self.i_max);
        let di = (i_cmd - i) / self.tau_e;
        let tau = self.ratio * self.kt * i - self.b * qd - self.coulomb * (qd / self.v_c).tanh();
        [qd, tau / self.inertia(), di]
    }
}

/// The plant: `lanes` x `axes` independent axes.
struct DcMotorPlant {
    axis: Axis,
    axes: usize,
    substeps: usize,
    /// Per lane and axis: q, qd, current.
    state: Vec<[f64; 3]>,
}

// `set_gravity` keeps the trait's default: these axes model no gravity, so an episode
// with one is refused (status 6) instead of run without it.
impl Plant for DcMotorPlant {
    fn dof(&self) -> usize {
        self.axes
    }

    fn name(&self) -> String {
        format!("dc-motor-{}axis", self.axes)
    }

    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus> {
        self.state = vec![[0.0; 3]; lanes * self.axes];
        Ok(())
    }

    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        for j in 0..self.axes {
            self.state[lane * self.axes + j] = [q0[j], qd0[j], 0.0];
        }
    }

    fn step(&mut self, tau: &[f64], dt: f64) {
        let h = dt / self.substeps as f64;
        for (s, &u) in self.state.iter_mut().zip(tau) {
            let u = if u.is_finite() { u } else { f64::NAN };
            for _ in 0..self.substeps {
                let add = |a: [f64; 3], k: [f64; 3], f: f64| {
                    [a[0] + f * k[0], a[1] + f * k[1], a[2] + f * k[2]]
                };
                let k1 = self.axis.deriv(*s, u);
                let k2 = self.axis.deriv(add(*s, k1, h / 2.0), u);
                let k3 = self.axis.deriv(add(*s, k2, h / 2.0), u);
                let k4 = self.axis.deriv(add(*s, k3, h), u);
                for c in 0..3 {
                    s[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
                }
            }
        }
    }

    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        for (i, s) in self.state.iter().enumerate() {
            q[i] = s[0];
            qd[i] = s[1];
        }
    }
}

/// A substitute cosim plant: decoupled DC servo axes (see the source for the model).
#[derive(Debug, Parser)]
#[command(name = "dc_motor_plant", version)]
struct Cli {
    /// Number of axes (the plant's DOF).
    #[arg(long, default_value_t = 1)]
    axes: usize,
    /// RK4 steps per control period (the current loop is fast: keep h well below tau_e).
    #[arg(long, default_value_t = 10)]
    substeps: usize,
    /// Run id (default: $COSIM_RUN).
    #[arg(long)]
    run: Option<String>,
    /// Worker id (default: $COSIM_WORKER).
    #[arg(long)]
    worker: Option<u32>,
}

fn main() -> ExitCode {
    cosim_bus::logging::main("dc_motor_plant", || {
        let cli = Cli::parse();
        if cli.axes == 0 || cli.axes > cosim_bus::MAX_DOF || cli.substeps == 0 {
            return Err(format!(
                "--axes must be 1 to {} and --substeps at least 1",
                cosim_bus::MAX_DOF
            )
            .into());
        }
        let plant = DcMotorPlant {
            axis: Axis::default(),
            axes: cli.axes,
            substeps: cli.substeps,
            state: Vec::new(),
        };
        cosim_bus::shm::ServeOptions::from_env_or(cli.run.as_deref(), cli.worker)
            .and_then(|opts| cosim_plant::serve(plant, &opts))
            .map_err(Box::<dyn std::error::Error + Send + Sync>::from)
    })
}

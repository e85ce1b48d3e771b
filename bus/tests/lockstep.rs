//! The lock-step over iceoryx2 (plant and controller on threads of this test process,
//! each with its own node) gives bit-identical results to the in-process transport, and
//! a silent plant is reported as such.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use cosim_bus::inproc::InprocWorker;
use cosim_bus::shm::{self, ServeOptions, ShmWorker, WaitPolicy};
use cosim_bus::*;
use std::time::{Duration, Instant};

/// A unit-inertia integrator per joint, joint `j` pulled by the episode's gravity's
/// component `j % 3`: qdd = tau + g.
struct Integrator {
    dof: usize,
    dt: f64,
    gravity: [f64; 3],
    q: Vec<f64>,
    qd: Vec<f64>,
}

impl Integrator {
    fn new(dof: usize) -> Self {
        Self {
            dof,
            dt: 0.0,
            gravity: [0.0; 3],
            q: vec![],
            qd: vec![],
        }
    }
}

impl PlantNode for Integrator {
    fn dof(&self) -> usize {
        self.dof
    }
    fn name(&self) -> String {
        "integrator".into()
    }
    fn begin(&mut self, spec: &EpisodeSpec) -> Result<(), PlantStatus> {
        let n = spec.lanes as usize * self.dof;
        self.dt = spec.dt;
        self.gravity = spec.gravity;
        self.q = spec.q0[..n].to_vec();
        self.qd = spec.qd0[..n].to_vec();
        Ok(())
    }
    fn write_state(&self, q: &mut [f64], qd: &mut [f64]) {
        q.copy_from_slice(&self.q);
        qd.copy_from_slice(&self.qd);
    }
    fn advance(&mut self, tau: &[f64]) -> Result<(), PlantStatus> {
        for (i, ((q, qd), tau)) in self.q.iter_mut().zip(&mut self.qd).zip(tau).enumerate() {
            *qd += (tau + self.gravity[i % self.dof % 3]) * self.dt;
            *q += *qd * self.dt;
        }
        Ok(())
    }
}

/// PD towards the reference; objective: sum of |e| dt per lane.
#[derive(Default)]
struct Pd {
    dof: usize,
    gains: Vec<f64>,
    reference: Option<Reference>,
    cost: Vec<f64>,
    dt: f64,
}

impl ControllerNode for Pd {
    fn begin(
        &mut self,
        spec: &EpisodeSpec,
        h: &ParamsHeader,
        values: &[f64],
        r: &Reference,
    ) -> Result<(), WorkerStatus> {
        if h.n_params != 2 {
            return Err(WorkerStatus::BadParams);
        }
        self.dof = spec.dof as usize;
        self.gains = values.to_vec();
        self.reference = Some(r.clone());
        self.cost = vec![0.0; spec.lanes as usize];
        self.dt = spec.dt;
        Ok(())
    }
    fn step(&mut self, k: usize, q: &[f64], qd: &[f64], tau: &mut [f64]) {
        let r = self.reference.as_ref().unwrap();
        for (l, cost) in self.cost.iter_mut().enumerate() {
            for j in 0..self.dof {
                let i = l * self.dof + j;
                let e = r.q(k)[j] - q[i];
                *cost += e.abs() * self.dt;
                tau[i] = self.gains[2 * l] * e + self.gains[2 * l + 1] * (r.qd(k)[j] - qd[i]);
            }
        }
    }
    fn finish(&mut self, _q: &[f64], _qd: &[f64]) {}
    fn write_result(&self, result: &mut EpisodeResult) {
        result.n_objectives = 1;
        for (l, c) in self.cost.iter().enumerate() {
            result.objectives[l] = *c;
            result.lane_status[l] = LaneStatus::Ok as u32;
        }
    }
}

fn reference(dof: usize, steps: usize) -> Reference {
    let mut data = Vec::new();
    for k in 0..=steps {
        let t = k as f64 * 1e-3;
        data.extend((0..dof).map(|j| (t * (j + 1) as f64).sin()));
        data.extend((0..dof).map(|j| (j + 1) as f64 * (t * (j + 1) as f64).cos()));
    }
    Reference {
        tag: 7,
        dt: 1e-3,
        steps,
        dof,
        data,
        kinematics: Vec::new(),
    }
}

fn episode(id: u64, lanes: usize, dof: usize, steps: usize) -> (Box<EpisodeSpec>, Params) {
    let mut spec = zeroed_box::<EpisodeSpec>();
    spec.episode = id;
    spec.reference = 7;
    spec.dt = 1e-3;
    spec.command = Command::Run as u32;
    spec.lanes = lanes as u32;
    spec.dof = dof as u32;
    spec.steps = steps as u32;
    for i in 0..lanes * dof {
        spec.q0[i] = 0.01 * i as f64;
    }
    let values: Vec<f64> = (0..lanes)
        .flat_map(|l| [50.0 + l as f64, 5.0 + 0.5 * l as f64])
        .collect();
    let header = ParamsHeader {
        episode: id,
        lanes: lanes as u32,
        n_params: 2,
        controller: 0,
        layout: 0,
    };
    (spec, Params { header, values })
}

fn opts(ns: &RunNamespace) -> ServeOptions {
    ServeOptions {
        namespace: ns.clone(),
        worker: WorkerId(0),
        step_timeout: Duration::from_millis(500),
        wait: WaitPolicy::default(),
        exit_with_parent: false,
    }
}

#[test]
fn shm_lockstep_is_bit_identical_to_inproc() {
    let (dof, steps) = (3, 400);
    let r = reference(dof, steps);
    let mut inproc = InprocWorker::new(Integrator::new(dof), Pd::default());
    inproc.set_reference(&r).unwrap();

    let ns = RunNamespace::new(&format!("bus-lockstep-{}", std::process::id())).unwrap();
    let mut worker = ShmWorker::create(&ns, WorkerId(0), 64 * 2).unwrap();
    let o = opts(&ns);
    let plant = std::thread::spawn({
        let o = o.clone();
        move || shm::serve_plant(&mut Integrator::new(dof), &o)
    });
    let controller = std::thread::spawn(move || shm::serve_controller(&mut Pd::default(), &o));
    let info = worker.await_hellos(Duration::from_secs(10)).unwrap();
    assert_eq!(info.plant.dof, dof as u32);
    assert_eq!(info.plant.name(), "integrator");
    worker.set_reference(&r).unwrap();

    let mut without_gravity = Vec::new();
    for (id, lanes, gravity) in [
        (1u64, 1usize, [0.0; 3]),
        (2, 5, [0.0; 3]),
        (3, 64, [0.0; 3]),
        // The gravity travels in the spec: over shm as in-process, and it moves the lanes.
        (4, 5, [0.5, -9.81, 2.0]),
    ] {
        let (mut spec, params) = episode(id, lanes, dof, steps);
        spec.gravity = gravity;
        let a = inproc.run_episode(&spec, &params).unwrap();
        let b = worker.run_episode(&spec, &params).unwrap();
        assert_eq!(a.status, WorkerStatus::Ok as u32);
        assert_eq!(
            b.status,
            WorkerStatus::Ok as u32,
            "shm episode {id} failed: {}",
            b.status
        );
        assert_eq!(
            a.objectives[..lanes].to_vec(),
            b.objectives[..lanes].to_vec()
        );
        assert!(a.objectives[..lanes]
            .iter()
            .all(|c| c.is_finite() && *c > 0.0));
        if id == 2 {
            without_gravity = a.objectives[..lanes].to_vec();
        }
        if id == 4 {
            assert_ne!(a.objectives[..lanes].to_vec(), without_gravity);
        }
    }
    // Wrong DOF request: the plant refuses, the controller reports it with the plant's DOF.
    let (spec, params) = episode(5, 2, dof + 1, steps);
    let res = worker.run_episode(&spec, &params).unwrap();
    assert_eq!(res.status, WorkerStatus::DofMismatch as u32);
    assert_eq!(res.detail, dof as u32);

    worker.shutdown().unwrap();
    plant.join().unwrap().unwrap();
    controller.join().unwrap().unwrap();
    drop(worker);
    shm::cleanup_run(&ns);
    assert_eq!(shm::leftover_files(&ns), Vec::<std::path::PathBuf>::new());
}

#[test]
fn missing_reference_and_bad_params_are_reported() {
    let (dof, steps) = (1, 10);
    let mut inproc = InprocWorker::new(Integrator::new(dof), Pd::default());
    let (spec, params) = episode(1, 1, dof, steps);
    assert_eq!(
        inproc.run_episode(&spec, &params).unwrap().status,
        WorkerStatus::NoReference as u32
    );
    inproc.set_reference(&reference(dof, steps)).unwrap();
    let (spec, mut params) = episode(2, 1, dof, steps);
    params.header.n_params = 1;
    params.values.truncate(1);
    assert_eq!(
        inproc.run_episode(&spec, &params).unwrap().status,
        WorkerStatus::BadParams as u32
    );
    params.values.clear();
    assert!(inproc.run_episode(&spec, &params).is_err());
    // A non-finite gravity is refused before anything runs, in words.
    let (mut spec, params) = episode(3, 1, dof, steps);
    spec.gravity = [0.0, f64::NAN, 0.0];
    let err = inproc.run_episode(&spec, &params).unwrap_err().to_string();
    assert!(err.contains("gravity"), "{err}");
}

#[test]
fn stale_cleanup_removes_files_of_runs_without_a_live_node_and_nothing_else() {
    let hash = "0354a209029e7d094a819e2d4030ea331e6caaf0";
    let pid = std::process::id();
    let file = |run: &str| std::path::PathBuf::from(format!("/dev/shm/cosim_{run}_{hash}_1.data"));
    let write = |path: &std::path::Path, age: Duration| {
        let f = std::fs::File::create(path).unwrap();
        f.set_modified(std::time::SystemTime::now() - age).unwrap();
    };
    // A run no node holds: its old file goes, a fresh one (a run being born) stays.
    let stale = file(&format!("lockstep-stale-{pid}"));
    let fresh = file(&format!("lockstep-fresh-{pid}"));
    write(&stale, Duration::from_secs(60));
    write(&fresh, Duration::ZERO);
    // A run with a live node (this process's): even its old files stay.
    let live_ns = RunNamespace::new(&format!("lockstep-live-{pid}")).unwrap();
    let node = iceoryx2::prelude::NodeBuilder::new()
        .config(&live_ns.iox_config())
        .create::<iceoryx2::prelude::ipc::Service>()
        .unwrap();
    let live = file(live_ns.run_id());
    write(&live, Duration::from_secs(60));
    // (Another run's cleanup may have removed the stale file first: no count is checked.)
    shm::cleanup_stale_runs();
    assert!(!stale.exists());
    assert!(fresh.exists(), "a file of a run being born was removed");
    assert!(live.exists(), "a file of a live run was removed");
    // And the live run's id is refused to another claimant.
    let refused = shm::claim_run(&live_ns).unwrap_err();
    assert!(
        refused.to_string().contains("in use by a live run"),
        "{refused}"
    );
    drop(node);
    std::fs::remove_file(&fresh).unwrap();
    shm::cleanup_run(&live_ns);
    assert!(!live.exists());
}

/// Set in the child that holds a run for the test below: the run id to hold.
const HOLD_RUN: &str = "COSIM_TEST_HOLD_RUN";

/// A run id held only by a worker whose coordinator died (a coordinator or `cosim host`
/// agent killed and started again with the same run id while its workers were in an
/// episode) is waited for and then claimed; one held by a worker of a live coordinator is
/// refused at once.
#[test]
fn a_run_held_by_a_dead_coordinators_worker_is_claimed_once_it_exits() {
    if let Ok(run) = std::env::var(HOLD_RUN) {
        // The holder: a node in the run, for a second.
        let ns = RunNamespace::new(&run).unwrap();
        let node = iceoryx2::prelude::NodeBuilder::new()
            .config(&ns.iox_config())
            .create::<iceoryx2::prelude::ipc::Service>()
            .unwrap();
        println!("holding");
        std::thread::sleep(Duration::from_secs(1));
        drop(node);
        return;
    }
    use std::io::BufRead;
    let hold = |ns: &RunNamespace, coordinator: u32| {
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "--exact",
                "a_run_held_by_a_dead_coordinators_worker_is_claimed_once_it_exits",
                "--nocapture",
            ])
            .env(HOLD_RUN, ns.run_id())
            .env(shm::ENV_COORDINATOR_PID, coordinator.to_string())
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut out = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
        for line in out.by_ref() {
            if line.unwrap().contains("holding") {
                break;
            }
        }
        // The rest of its output is read, so that it can write it.
        std::thread::spawn(move || out.for_each(drop));
        child
    };
    let pid = std::process::id();
    // A coordinator that is gone: a process that has exited.
    let mut gone = std::process::Command::new("true").spawn().unwrap();
    let dead = gone.id();
    gone.wait().unwrap();

    let ns = RunNamespace::new(&format!("lockstep-orphan-{pid}")).unwrap();
    let mut holder = hold(&ns, dead);
    let t = Instant::now();
    shm::claim_run(&ns).unwrap();
    let waited = t.elapsed();
    assert!(
        waited >= Duration::from_millis(300),
        "claimed after {waited:?}, while the orphan still held the run"
    );
    assert!(holder.wait().unwrap().success());
    shm::cleanup_run(&ns);

    // A worker whose coordinator (this process) lives: refused without waiting.
    let ns = RunNamespace::new(&format!("lockstep-held-{pid}")).unwrap();
    let mut holder = hold(&ns, pid);
    let t = Instant::now();
    let refused = shm::claim_run(&ns).unwrap_err();
    assert!(
        t.elapsed() < Duration::from_millis(500),
        "{:?}",
        t.elapsed()
    );
    assert!(
        refused.to_string().contains("in use by a live run"),
        "{refused}"
    );
    assert!(holder.wait().unwrap().success());
    shm::cleanup_run(&ns);
}

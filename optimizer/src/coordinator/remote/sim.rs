//! Many `cosim host` agents, simulated: `cosim bench hosts --simulate`.
//!
//! A [`Simulator`] is one Zenoh session that declares, per simulated host, the liveliness
//! token and the queryable a real agent declares, and answers Hello (its slots), Study
//! (loaded) and Batch requests in the real protocol, after a seeded simulated episode time
//! and latency, without running a plant: a batch's objectives are [`sim_objectives`] of
//! its lanes' parameters, a cheap deterministic formula, so that a run's results can be
//! compared bit for bit with the same formula evaluated on one machine. Some hosts are
//! slower ([`SimSpec::slow`]), and some die mid-run ([`SimSpec::deaths`]): on receiving
//! their k-th timed batch they delete their token and queryable and never answer the
//! episodes they hold, as a stopped agent does.
//!
//! Replies wait in one timer thread's heap, so a hundred hosts of sixteen slots cost the
//! simulator two threads. [`drive`] is the coordinator's side: the real
//! `HostPool` over an ensemble with no local worker, a warm-up batch (which loads
//! the study on every host), then the timed batch, with the coordinator's CPU time.
//!
//! Warm-up episodes are told apart by their ids ([`WARMUP_EPISODES`] and up): they are
//! answered after the latency only and do not count towards a death.

use super::super::ensemble::{Ensemble, Job, JobOutcome};
use super::super::error::CoordinatorError;
use super::super::run::connect_hosts;
use super::super::study::{controller_code, ensemble_setup, episode_spec, study_bounds};
use super::super::RunConfig;
use super::report::{HostEventKind, HostsReport, HostsView};
use super::session::{self, host_queryable, host_token, SessionSpec};
use super::wire::{
    decode_request, encode, program_version, refused, DoneReply, Reply, Request, HOST_PROTOCOL,
};
use cosim_bus::{LaneStatus, Params, ParamsHeader, WorkerStatus};
use cosim_model::model::ArmModel;
use serde::{Deserialize, Serialize};
use std::collections::{BinaryHeap, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};
use zenoh::Wait;

/// Episode ids from here on are warm-up episodes.
pub const WARMUP_EPISODES: u64 = 1 << 40;

/// Objectives per lane of a simulated episode.
pub const SIM_OBJECTIVES: usize = 4;

/// What is simulated.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SimSpec {
    /// Simulated hosts.
    pub hosts: usize,
    /// Episodes each runs at once (its workers).
    pub slots: u32,
    /// Simulated seconds of one episode on a host of speed 1, in milliseconds.
    pub episode_ms: f64,
    /// Milliseconds added to every reply (the network and the agent's own work).
    pub latency_ms: f64,
    /// Relative spread of episode times and latencies (0.1: +-10 %, uniform).
    pub jitter: f64,
    /// Seed of speeds, deaths, jitter.
    pub seed: u64,
    /// Hosts that die mid-run.
    pub deaths: usize,
    /// Fraction of the hosts that are slow (2, 3 or 4 times the episode time).
    pub slow: f64,
    /// Host names are `PREFIX-NNN`.
    pub prefix: String,
}

/// One simulated host, as [`SimSpec::plan`] decides it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimHost {
    /// Its name.
    pub name: String,
    /// Its episode time over a speed-1 host's (1, 2, 3 or 4).
    pub speed: f64,
    /// Dies on receiving its k-th timed batch (during its second round of slots).
    pub dies_at_batch: Option<u64>,
}

/// SplitMix64: a seeded stream of `u64`s, and the hash of the simulator's draws.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform draw in [0, 1) of `(seed, a, b)`.
fn unit(seed: u64, a: u64, b: u64) -> f64 {
    (mix(mix(mix(seed) ^ a) ^ b) >> 11) as f64 / (1u64 << 53) as f64
}

impl SimSpec {
    /// The hosts: which are slow (and how slow) and which die, drawn from the seed. A
    /// dying host is one of speed 1 (a slow one might never reach its second round).
    pub fn plan(&self) -> Vec<SimHost> {
        let n = self.hosts;
        // Hosts in a seeded order: the first `slow` of it are slow, the next `deaths` die.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| mix(self.seed ^ mix(i as u64)));
        let n_slow = ((self.slow * n as f64).round() as usize).min(n);
        let mut hosts: Vec<SimHost> = (0..n)
            .map(|i| SimHost {
                name: format!("{}-{i:03}", self.prefix),
                speed: 1.0,
                dies_at_batch: None,
            })
            .collect();
        for (k, &i) in order.iter().take(n_slow).enumerate() {
            hosts[i].speed = (2 + k % 3) as f64;
        }
        let slots = u64::from(self.slots);
        for &i in order.iter().skip(n_slow).take(self.deaths) {
            let k = (unit(self.seed, 7, i as u64) * slots as f64) as u64;
            hosts[i].dies_at_batch = Some(slots + 1 + k.min(slots - 1));
        }
        hosts
    }

    /// Simulated seconds of episode `episode` on host `h` (of speed `speed`).
    fn episode_seconds(&self, h: usize, speed: f64, episode: u64) -> f64 {
        let u = 2.0 * unit(self.seed, h as u64, episode) - 1.0;
        self.episode_ms * 1e-3 * speed * (1.0 + self.jitter * u)
    }

    /// Seconds of a reply's latency (the `n`-th reply of host `h`).
    fn latency_seconds(&self, h: usize, n: u64) -> f64 {
        let u = 2.0 * unit(self.seed ^ 0x5eed, h as u64, n) - 1.0;
        (self.latency_ms * 1e-3 * (1.0 + self.jitter * u)).max(0.0)
    }
}

/// A simulated episode's objectives for one lane's parameters `p`: a cheap formula of
/// them (sums in order, so the same on every machine and in every process).
pub fn sim_objectives(p: &[f64]) -> [f64; SIM_OBJECTIVES] {
    let mut o = [0.0, 0.0, 0.0, f64::MIN];
    for (i, &v) in p.iter().enumerate() {
        o[0] += v * v;
        o[1] += (i as f64 + 1.0) * v;
        o[2] += (v - 0.5).abs();
        o[3] = o[3].max(v);
    }
    if p.is_empty() {
        o[3] = 0.0;
    }
    o
}

/// A simulated job's parameter values: `lanes * n_params` seeded draws in [0, 1).
pub fn sim_values(seed: u64, episode: u64, n: usize) -> Vec<f64> {
    (0..n).map(|i| unit(seed, episode, i as u64)).collect()
}

/// A reply due at `due`.
struct Pending {
    due: Instant,
    seq: u64,
    host: usize,
    query: zenoh::query::Query,
    reply: Vec<u8>,
    /// The timed episode it completes (counted when sent).
    episode: Option<u64>,
}

impl PartialEq for Pending {
    fn eq(&self, o: &Self) -> bool {
        (self.due, self.seq) == (o.due, o.seq)
    }
}
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Pending {
    // Earliest first in a max-heap.
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        (o.due, o.seq).cmp(&(self.due, self.seq))
    }
}

/// Per simulated host, what it did.
#[derive(Default)]
struct HostState {
    loaded: Option<String>,
    dead: bool,
    /// Timed batches received.
    batches: u64,
    /// Timed episodes answered.
    answered: u64,
    /// Replies of any kind (numbers its latencies).
    replies: u64,
}

struct SimState {
    heap: BinaryHeap<Pending>,
    seq: u64,
    hosts: Vec<HostState>,
    /// Hosts to kill (their token and queryable to undeclare), in order.
    dying: Vec<usize>,
    /// When each dead host died.
    deaths: Vec<(String, SystemTime)>,
    /// Done replies sent per timed episode.
    done: HashMap<u64, u32>,
    /// The queries of dead hosts: held, never answered, until the simulator stops.
    held: Vec<zenoh::query::Query>,
}

struct SimShared {
    spec: SimSpec,
    plan: Vec<SimHost>,
    state: Mutex<SimState>,
    wake: Condvar,
    stop: AtomicBool,
}

/// What the simulated hosts did, when the simulator stopped.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SimSummary {
    /// The hosts as planned.
    pub plan: Vec<SimHost>,
    /// Hosts that died, and when (Unix nanoseconds).
    pub deaths: Vec<(String, u128)>,
    /// Timed episodes answered, per host (in plan order).
    pub answered: Vec<u64>,
    /// Distinct timed episodes answered.
    pub distinct_episodes: u64,
    /// Done replies sent for timed episodes (more than the distinct ones: duplicates).
    pub done_replies: u64,
    /// CPU seconds the simulator's process spent (when it ran alone in it).
    pub cpu_seconds: f64,
}

/// The simulated hosts, serving until [`Simulator::stop`].
pub struct Simulator {
    shared: Arc<SimShared>,
    session: zenoh::Session,
    entities: Arc<Mutex<Vec<Option<HostEntities>>>>,
    timer: Option<JoinHandle<()>>,
}

/// A host's token and queryable.
struct HostEntities {
    token: zenoh::liveliness::LivelinessToken,
    queryable: zenoh::query::Queryable<()>,
}

impl Simulator {
    /// Opens one session listening on `listen` (loopback) and declares every host.
    pub fn start(spec: &SimSpec, listen: &str) -> Result<Self, String> {
        let session = session::open(&SessionSpec {
            file: None,
            listen: &[listen.to_string()],
            connect: &[],
        })?;
        let plan = spec.plan();
        let shared = Arc::new(SimShared {
            spec: spec.clone(),
            state: Mutex::new(SimState {
                heap: BinaryHeap::new(),
                seq: 0,
                hosts: (0..plan.len()).map(|_| HostState::default()).collect(),
                dying: Vec::new(),
                deaths: Vec::new(),
                done: HashMap::new(),
                held: Vec::new(),
            }),
            plan,
            wake: Condvar::new(),
            stop: AtomicBool::new(false),
        });
        let mut entities = Vec::new();
        for (h, host) in shared.plan.iter().enumerate() {
            let s = Arc::clone(&shared);
            let queryable = session
                .declare_queryable(host_queryable(&host.name))
                .callback(move |q| s.on_query(h, q))
                .wait()
                .map_err(|e| format!("cannot declare a simulated host's queryable: {e}"))?;
            let token = session
                .liveliness()
                .declare_token(host_token(&host.name))
                .wait()
                .map_err(|e| format!("cannot declare a simulated host's token: {e}"))?;
            entities.push(Some(HostEntities { token, queryable }));
        }
        let entities = Arc::new(Mutex::new(entities));
        let (s, e) = (Arc::clone(&shared), Arc::clone(&entities));
        let timer = std::thread::Builder::new()
            .name("sim-timer".into())
            .spawn(move || s.timer(&e))
            .map_err(|e| format!("cannot start a thread: {e}"))?;
        Ok(Self {
            shared,
            session,
            entities,
            timer: Some(timer),
        })
    }

    /// Stops answering, closes the session and says what the hosts did.
    pub fn stop(mut self) -> SimSummary {
        self.shared.stop.store(true, Ordering::SeqCst);
        self.shared.wake.notify_all();
        if let Some(t) = self.timer.take() {
            let _ = t.join();
        }
        if let Ok(mut e) = self.entities.lock() {
            for h in e.iter_mut().filter_map(Option::take) {
                let _ = h.token.undeclare().wait();
                let _ = h.queryable.undeclare().wait();
            }
        }
        let mut summary = SimSummary {
            plan: self.shared.plan.clone(),
            ..SimSummary::default()
        };
        if let Ok(mut st) = self.shared.state.lock() {
            st.heap.clear();
            st.held.clear();
            summary.deaths = st
                .deaths
                .iter()
                .map(|(h, t)| (h.clone(), unix_nanos(*t)))
                .collect();
            summary.answered = st.hosts.iter().map(|h| h.answered).collect();
            summary.distinct_episodes = st.done.len() as u64;
            summary.done_replies = st.done.values().map(|&c| u64::from(c)).sum();
        }
        let _ = self.session.close().wait();
        summary
    }
}

/// Nanoseconds since the Unix epoch.
pub fn unix_nanos(t: SystemTime) -> u128 {
    t.duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos())
}

impl SimShared {
    /// A query to host `h` (in Zenoh's callback: decides the reply and queues it).
    fn on_query(&self, h: usize, query: zenoh::query::Query) {
        let bytes = query
            .payload()
            .map(|p| p.to_bytes().into_owned())
            .unwrap_or_default();
        let request = decode_request(&bytes);
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        if st.hosts[h].dead {
            st.held.push(query);
            return;
        }
        let (reply, work, episode) = match request {
            Err(e) => (
                refused(format!("it could not read the request: {e}")),
                0.0,
                None,
            ),
            Ok(Request::Hello { .. }) => (
                Reply::Hello {
                    protocol: HOST_PROTOCOL,
                    version: program_version(),
                    name: self.plan[h].name.clone(),
                    workers: self.spec.slots,
                    lanes: cosim_bus::MAX_LANES as u32,
                },
                0.0,
                None,
            ),
            Ok(Request::Study { digest, setup, .. }) => {
                if setup.digest() == digest {
                    st.hosts[h].loaded = Some(digest.clone());
                    (Reply::Loaded { digest }, 0.0, None)
                } else {
                    (refused("the study's digest does not match"), 0.0, None)
                }
            }
            Ok(Request::Batch(b)) => {
                if st.hosts[h].loaded.as_deref() != Some(b.digest.as_str()) {
                    (Reply::UnknownStudy { digest: b.digest }, 0.0, None)
                } else {
                    let timed = b.episode < WARMUP_EPISODES;
                    if timed {
                        st.hosts[h].batches += 1;
                        if Some(st.hosts[h].batches) == self.plan[h].dies_at_batch {
                            // Dies holding this episode and every other it was sent.
                            st.hosts[h].dead = true;
                            st.dying.push(h);
                            st.deaths
                                .push((self.plan[h].name.clone(), SystemTime::now()));
                            st.held.push(query);
                            self.wake.notify_all();
                            return;
                        }
                    }
                    let work = if timed {
                        self.spec.episode_seconds(h, self.plan[h].speed, b.episode)
                    } else {
                        0.0
                    };
                    let lanes = b.lanes as usize;
                    let n = b.n_params as usize;
                    let mut objectives = Vec::with_capacity(lanes * SIM_OBJECTIVES);
                    if b.values.len() == lanes * n {
                        for l in 0..lanes {
                            objectives.extend(sim_objectives(&b.values[l * n..(l + 1) * n]));
                        }
                    }
                    let done = DoneReply {
                        run: b.run,
                        episode: b.episode,
                        lanes: b.lanes,
                        status: WorkerStatus::Ok as u32,
                        fail_step: 0,
                        detail: 0,
                        n_objectives: SIM_OBJECTIVES as u32,
                        lane_status: vec![LaneStatus::Ok as u32; lanes],
                        objectives,
                        failures: vec![None; lanes],
                        seconds: work,
                    };
                    (Reply::Done(done), work, timed.then_some(b.episode))
                }
            }
        };
        let n = st.hosts[h].replies;
        st.hosts[h].replies += 1;
        let delay = work + self.spec.latency_seconds(h, n);
        let seq = st.seq;
        st.seq += 1;
        st.heap.push(Pending {
            due: Instant::now() + Duration::from_secs_f64(delay),
            seq,
            host: h,
            query,
            reply: encode(&reply),
            episode,
        });
        self.wake.notify_all();
    }

    /// Sends the replies as they fall due, and kills the hosts that die.
    fn timer(&self, entities: &Mutex<Vec<Option<HostEntities>>>) {
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        while !self.stop.load(Ordering::SeqCst) {
            if let Some(h) = st.dying.pop() {
                drop(st);
                let gone = entities.lock().ok().and_then(|mut e| e[h].take());
                if let Some(e) = gone {
                    let _ = e.token.undeclare().wait();
                    let _ = e.queryable.undeclare().wait();
                }
                st = match self.state.lock() {
                    Ok(s) => s,
                    Err(_) => return,
                };
                continue;
            }
            let now = Instant::now();
            match st.heap.peek().map(|p| p.due) {
                Some(due) if due <= now => {
                    let Some(p) = st.heap.pop() else { continue };
                    if st.hosts[p.host].dead {
                        st.held.push(p.query);
                        continue;
                    }
                    if let Some(e) = p.episode {
                        st.hosts[p.host].answered += 1;
                        *st.done.entry(e).or_insert(0) += 1;
                    }
                    drop(st);
                    let _ = p.query.reply(p.query.key_expr().clone(), p.reply).wait();
                    drop(p.query);
                    st = match self.state.lock() {
                        Ok(s) => s,
                        Err(_) => return,
                    };
                }
                Some(due) => {
                    st = match self.wake.wait_timeout(st, due - now) {
                        Ok((s, _)) => s,
                        Err(_) => return,
                    };
                }
                None => {
                    st = match self.wake.wait_timeout(st, Duration::from_millis(100)) {
                        Ok((s, _)) => s,
                        Err(_) => return,
                    };
                }
            }
        }
    }
}

/// CPU seconds (user + system) of this process so far.
pub fn process_cpu_seconds() -> f64 {
    // SAFETY: getrusage(2) fills the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: as above; RUSAGE_SELF is always valid.
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}

/// Run time so far of every thread of this process (`/proc/self/task/*/schedstat`, in
/// nanoseconds), by thread id, with the thread's name.
pub fn thread_times() -> HashMap<u32, (String, u64)> {
    let mut out = HashMap::new();
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return out;
    };
    for entry in dir.flatten() {
        let Some(tid) = entry.file_name().to_str().and_then(|s| s.parse().ok()) else {
            continue;
        };
        let path = entry.path();
        let ns = std::fs::read_to_string(path.join("schedstat"))
            .ok()
            .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()));
        let name = std::fs::read_to_string(path.join("comm")).unwrap_or_default();
        if let Some(ns) = ns {
            out.insert(tid, (name.trim().to_string(), ns));
        }
    }
    out
}

/// CPU seconds between two [`thread_times`], grouped by thread kind (the name with
/// digits and host names taken out), largest first.
pub fn cpu_by_thread_kind(
    before: &HashMap<u32, (String, u64)>,
    after: &HashMap<u32, (String, u64)>,
) -> Vec<(String, usize, f64)> {
    let mut kinds: HashMap<String, (usize, f64)> = HashMap::new();
    for (tid, (name, ns)) in after {
        let was = before.get(tid).map_or(0, |b| b.1);
        let kind = if name.starts_with("host-") {
            "host slots (host-NAME-K)".to_string()
        } else {
            name.trim_end_matches(|c: char| c.is_ascii_digit() || c == '-')
                .to_string()
        };
        let e = kinds.entry(kind).or_default();
        e.0 += 1;
        e.1 += ns.saturating_sub(was) as f64 * 1e-9;
    }
    let mut v: Vec<_> = kinds.into_iter().map(|(k, (n, s))| (k, n, s)).collect();
    v.sort_by(|a, b| b.2.total_cmp(&a.2));
    v
}

/// What [`drive`] measured.
#[derive(Clone, Debug)]
pub struct Drive {
    /// Seconds from the first hello to every slot serving.
    pub connect_seconds: f64,
    /// Coordinator CPU seconds of connecting and of the warm-up batch.
    pub setup_cpu_seconds: f64,
    /// Seconds of the timed batch (its makespan).
    pub seconds: f64,
    /// When the timed batch started.
    pub started: SystemTime,
    /// Coordinator CPU seconds of the timed batch.
    pub cpu_seconds: f64,
    /// Its CPU by thread kind: (kind, threads, seconds).
    pub cpu_by_kind: Vec<(String, usize, f64)>,
    /// Episodes of the timed batch, and episodes whose outcome is not the expected one
    /// (wrong episode, statuses or objectives: bit for bit).
    pub episodes: usize,
    /// Outcomes that differ from [`sim_objectives`] evaluated here.
    pub differing: usize,
    /// Outcomes that name another episode than their job's, or come twice.
    pub misplaced: usize,
    /// The hosts' record of the timed batch alone.
    pub hosts: HostsReport,
    /// Per host that left during the timed batch: when it left, its first and its last
    /// episode re-queued (as the coordinator saw them).
    pub left: Vec<(String, SystemTime, Option<SystemTime>, Option<SystemTime>)>,
}

/// The jobs of episodes `first..first + n`, `lanes` lanes each, with [`sim_values`].
fn jobs(
    config: &RunConfig,
    arm: &ArmModel,
    reference: &cosim_bus::Reference,
    first: u64,
    n: usize,
    lanes: usize,
    seed: u64,
) -> Vec<Job> {
    let n_params = study_bounds(config, arm).len();
    let (controller, layout) = controller_code(config);
    (0..n as u64)
        .map(|k| {
            let episode = first + k;
            Job {
                spec: episode_spec(config, arm, reference, episode, lanes),
                params: Params {
                    header: ParamsHeader {
                        episode,
                        lanes: lanes as u32,
                        n_params: n_params as u32,
                        controller,
                        layout,
                    },
                    values: sim_values(seed, episode, lanes * n_params),
                },
            }
        })
        .collect()
}

/// Whether `o` is what [`sim_objectives`] gives for `values` here, bit for bit.
fn expected(o: &JobOutcome, episode: u64, values: &[f64], lanes: usize) -> bool {
    let r = &o.result;
    let n_params = values.len() / lanes.max(1);
    r.episode == episode
        && r.lanes as usize == lanes
        && r.n_objectives as usize == SIM_OBJECTIVES
        && o.failures.iter().all(Option::is_none)
        && (0..lanes).all(|l| {
            let want = sim_objectives(&values[l * n_params..(l + 1) * n_params]);
            r.lane_status[l] == LaneStatus::Ok as u32
                && want
                    .iter()
                    .zip(&r.objectives[l * SIM_OBJECTIVES..(l + 1) * SIM_OBJECTIVES])
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        })
}

/// The coordinator's side: an ensemble with no local worker connected to `endpoint`,
/// waiting for `slots` episode slots; a warm-up batch of one episode per slot; then
/// `episodes` episodes of `lanes` lanes of the study `config`, timed, checked against
/// [`sim_objectives`] evaluated here.
pub fn drive(
    config: &RunConfig,
    arm: &ArmModel,
    endpoint: &str,
    slots: usize,
    episodes: usize,
    lanes: usize,
    seed: u64,
) -> Result<Drive, CoordinatorError> {
    let mut c = config.clone();
    c.ensemble.workers = 0;
    c.ensemble.connect = vec![endpoint.to_string()];
    let cpu0 = process_cpu_seconds();
    let (setup, reference) = ensemble_setup(&c, arm)?;
    let mut ensemble = Ensemble::start(&setup)?;
    let view = HostsView::with_events();
    let t0 = Instant::now();
    connect_hosts(&mut ensemble, &c, arm, &setup, view.clone())?;
    while ensemble.capacity() < slots {
        if t0.elapsed() > Duration::from_secs(120) {
            return Err(CoordinatorError::Other(format!(
                "only {} of {slots} simulated slots came up within 120 s",
                ensemble.capacity()
            )));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let connect_seconds = t0.elapsed().as_secs_f64();
    let warm = jobs(&c, arm, &reference, WARMUP_EPISODES, slots, lanes, seed);
    ensemble.run(warm)?;
    let before = view.snapshot();
    let work = jobs(&c, arm, &reference, 1, episodes, lanes, seed);
    let values: Vec<Vec<f64>> = work.iter().map(|j| j.params.values.clone()).collect();
    let threads0 = thread_times();
    let cpu1 = process_cpu_seconds();
    let started = SystemTime::now();
    let t1 = Instant::now();
    let outcomes = ensemble.run(work);
    let seconds = t1.elapsed().as_secs_f64();
    let cpu2 = process_cpu_seconds();
    let threads1 = thread_times();
    let after = view.snapshot();
    let events = view.events();
    ensemble.close();
    let outcomes = outcomes?;
    let mut seen = std::collections::HashSet::new();
    let (mut differing, mut misplaced) = (0, 0);
    for (k, o) in outcomes.iter().enumerate() {
        let episode = k as u64 + 1;
        if !seen.insert(o.result.episode) || o.result.episode != episode {
            misplaced += 1;
        } else if !expected(o, episode, &values[k], lanes) {
            differing += 1;
        }
    }
    misplaced += episodes.saturating_sub(outcomes.len());
    let mut left = Vec::new();
    for e in events.iter().filter(|e| e.at >= started) {
        if e.kind == HostEventKind::Left {
            let requeued = events.iter().filter(|r| {
                r.kind == HostEventKind::Requeued && r.host == e.host && r.at >= started
            });
            let first = requeued.clone().map(|r| r.at).min();
            let last = requeued.map(|r| r.at).max();
            left.push((e.host.clone(), e.at, first, last));
        }
    }
    Ok(Drive {
        connect_seconds,
        setup_cpu_seconds: cpu1 - cpu0,
        seconds,
        started,
        cpu_seconds: cpu2 - cpu1,
        cpu_by_kind: cpu_by_thread_kind(&threads0, &threads1),
        episodes,
        differing,
        misplaced,
        hosts: since(&before, &after),
        left,
    })
}

/// The hosts' record between two snapshots.
fn since(before: &HostsReport, after: &HostsReport) -> HostsReport {
    let mut r = after.clone();
    r.local_episodes -= before.local_episodes;
    r.local_particles -= before.local_particles;
    r.requeued -= before.requeued;
    for h in &mut r.hosts {
        if let Some(b) = before.hosts.iter().find(|b| b.name == h.name) {
            h.episodes -= b.episodes;
            h.particles -= b.particles;
            h.requeued -= b.requeued;
            h.left -= b.left;
            h.round_trip_seconds -= b.round_trip_seconds;
            h.host_seconds -= b.host_seconds;
        }
    }
    r
}

/// The shortest makespan the hosts could have given `episodes` episodes (a fluid bound:
/// every slot busy until the end or its host's death, no latency), with each host's
/// death `deaths` seconds after the start (`None`: it lived).
pub fn ideal_seconds(spec: &SimSpec, deaths: &[Option<f64>], episodes: usize) -> f64 {
    let plan = spec.plan();
    let per = |h: usize| f64::from(spec.slots) / (spec.episode_ms * 1e-3 * plan[h].speed);
    let done_by = |t: f64| -> f64 {
        (0..plan.len())
            .map(|h| per(h) * deaths.get(h).copied().flatten().map_or(t, |d| d.min(t)))
            .sum()
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    while done_by(hi) < episodes as f64 && hi < 1e9 {
        hi *= 2.0;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if done_by(mid) < episodes as f64 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_is_seeded_and_has_the_slow_and_dying_hosts_asked_for() {
        let spec = SimSpec {
            hosts: 100,
            slots: 16,
            episode_ms: 10_000.0,
            latency_ms: 2.0,
            jitter: 0.1,
            seed: 3,
            deaths: 5,
            slow: 0.2,
            prefix: "sim".into(),
        };
        let plan = spec.plan();
        assert_eq!(plan, spec.plan());
        assert_eq!(plan.iter().filter(|h| h.speed > 1.0).count(), 20);
        let dying: Vec<_> = plan.iter().filter_map(|h| h.dies_at_batch).collect();
        assert_eq!(dying.len(), 5);
        assert!(dying.iter().all(|&k| (17..=32).contains(&k)));
        assert!(plan
            .iter()
            .all(|h| h.dies_at_batch.is_none() || h.speed == 1.0));
        // 1600 slots of 10 s episodes, 3 rounds, no deaths: 30 s at best (speed 1 only).
        let mut s = spec.clone();
        s.slow = 0.0;
        let t = ideal_seconds(&s, &[], 4800);
        assert!((t - 30.0).abs() < 1e-6, "{t}");
    }

    /// 20 hosts of 4 slots, 2 of which die mid-run and 4 slow: every episode done once,
    /// each result the one evaluated here.
    #[test]
    fn simulated_hosts_serve_every_episode_exactly_once_with_identical_results() {
        let spec = SimSpec {
            hosts: 20,
            slots: 4,
            episode_ms: 40.0,
            latency_ms: 1.0,
            jitter: 0.2,
            seed: 11,
            deaths: 2,
            slow: 0.2,
            prefix: format!("simtest{}", std::process::id()),
        };
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .unwrap()
            .port();
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let sim = Simulator::start(&spec, &endpoint).unwrap();
        let config = RunConfig::preset("single-joint").unwrap();
        let arm = super::super::super::study::study_arm(&config).unwrap();
        let episodes = 3 * 80;
        let d = drive(&config, &arm, &endpoint, 80, episodes, 2, spec.seed);
        let summary = sim.stop();
        let d = d.unwrap();
        assert_eq!((d.differing, d.misplaced), (0, 0));
        assert_eq!(d.episodes, episodes);
        assert_eq!(summary.deaths.len(), 2, "{summary:?}");
        assert_eq!(d.left.len(), 2, "{:?}", d.left);
        // Each dying host held the episode that killed it and up to 3 more (a slot
        // between episodes holds none); each came back and ran elsewhere.
        assert!((2..=8).contains(&d.hosts.requeued), "{:?}", d.hosts);
        let served: u64 = d.hosts.hosts.iter().map(|h| h.episodes).sum();
        assert_eq!(served, episodes as u64);
        assert_eq!(summary.distinct_episodes, episodes as u64);
        assert_eq!(summary.done_replies, episodes as u64, "a duplicate");
    }
}

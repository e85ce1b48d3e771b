//! The `cosim host` agent: a long-running process on each machine that runs episodes for
//! coordinators elsewhere on its own local ensemble.
//!
//! It declares a liveliness token `cosim/host/NAME` and a queryable
//! `cosim/host/NAME/run`. A batch request names its study by digest; an agent that does
//! not hold that study answers "unknown study", and the coordinator sends it once. The
//! agent then starts its workers for it (its own plant command, workers, lanes and
//! timeouts: nothing it is sent is ever run as a command) and runs each batch on them,
//! split into episodes of at most its `--lanes`, as a local run would.

use super::super::config::{EnsembleConfig, RunConfig};
use super::super::ensemble::{Ensemble, Job, JobOutcome};
use super::super::interrupt::interrupted;
use super::super::study::{
    balanced_lanes, controller_code, ensemble_setup, episode_spec, set_lane_variants, study_bounds,
};
use super::super::test_hooks;
use super::session::{self, host_queryable, host_token, SessionSpec};
use super::wire::{
    decode_request, done_reply, encode, program_version, refused, BatchRequest, Reply, Request,
    StudySetup, WireError, HOST_PROTOCOL,
};
use cosim_bus::{zeroed_box, EpisodeResult, Params, ParamsHeader, Reference, WorkerStatus};
use cosim_model::model::ArmModel;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;
use zenoh::Wait;

/// How an agent is set up (its command line).
#[derive(Clone, Debug)]
pub struct AgentConfig {
    /// Its name: the last chunk of its key expressions.
    pub name: String,
    /// Endpoints it listens on.
    pub listen: Vec<String>,
    /// A Zenoh config file (TLS certificates, authentication).
    pub zenoh_config: Option<PathBuf>,
    /// Its workers: count, lanes, plant command, timeouts, run id.
    pub ensemble: EnsembleConfig,
}

/// A study the agent holds, with the workers started for it.
struct Loaded {
    digest: String,
    config: RunConfig,
    arm: ArmModel,
    reference: Reference,
    n_params: usize,
    code: (u32, u32),
    /// The study's plant variants (the coordinator draws the same from the same study).
    variants: Vec<cosim_bus::LaneVariant>,
    ensemble: Ensemble,
}

struct Agent {
    config: AgentConfig,
    current: Mutex<Option<Arc<Loaded>>>,
    /// Held while a study loads, so that it loads once.
    loading: Mutex<()>,
    /// Studies loaded so far (names their runs: the first `RUN_ID`, then `RUN_ID-2`...).
    generation: AtomicU32,
    /// Episode ids for the local episodes.
    next_episode: AtomicU64,
    in_flight: AtomicUsize,
    /// The test fault still to apply ([`test_hooks::HOST_FAULT`]), once.
    fault: Mutex<Option<String>>,
    /// Requests refused so far (each logged with its reason).
    refused: AtomicU64,
    /// Batches answered lately and batches running, by their request's bytes.
    recent: Mutex<Recent>,
    /// Told when a running batch of [`Self::recent`] ends.
    ended: Condvar,
    /// Batch requests answered again from [`Self::recent`] (replays, retries).
    replays: AtomicU64,
    /// The agent's session, to name the peers connected when a request is refused
    /// (`None` in unit tests).
    session: Option<zenoh::Session>,
}

/// Batch replies the agent keeps at most ([`Recent`]).
const KEPT_REPLIES: usize = 64;
/// Bytes of requests and replies the agent keeps at most ([`Recent`]).
const KEPT_BYTES: usize = 64 << 20;

/// The batches an agent answered lately and those it is running, each by its request's
/// bytes. A request sent again, byte for byte (a replay, or a coordinator's retry of a
/// batch whose reply it did not get), gets the first one's reply: it is not run twice,
/// and while the first runs, the second waits for its reply. Bounded by
/// [`KEPT_REPLIES`] and [`KEPT_BYTES`], oldest answered first out.
#[derive(Default)]
struct Recent {
    entries: VecDeque<Kept>,
    bytes: usize,
}

/// A batch request and its reply (`None` while it runs).
struct Kept {
    request: Arc<[u8]>,
    reply: Option<Arc<[u8]>>,
}

/// What [`Recent`] holds for a request.
enum Held {
    /// Its reply, from an earlier answer.
    Reply(Arc<[u8]>),
    /// Nothing: the caller now runs it (it is marked running).
    Claimed,
}

impl Recent {
    fn find(&self, request: &[u8]) -> Option<usize> {
        self.entries.iter().position(|k| *k.request == *request)
    }

    /// Marks `request` running.
    fn claim(&mut self, request: &[u8]) {
        self.bytes += request.len();
        self.entries.push_back(Kept {
            request: request.into(),
            reply: None,
        });
    }

    /// Ends the run of `request`: keeps its reply, or forgets it (`None`: it was refused,
    /// or no reply was sent).
    fn end(&mut self, request: &[u8], reply: Option<&[u8]>) {
        let Some(i) = self.find(request) else {
            return;
        };
        match reply {
            Some(r) => {
                self.bytes += r.len();
                self.entries[i].reply = Some(r.into());
            }
            None => {
                if let Some(k) = self.entries.remove(i) {
                    self.bytes -= k.request.len();
                }
            }
        }
        // The oldest answered go first; running batches stay (bounded by the query cap).
        while self.entries.len() > KEPT_REPLIES || self.bytes > KEPT_BYTES {
            let Some(i) = self.entries.iter().position(|k| k.reply.is_some()) else {
                break;
            };
            if let Some(k) = self.entries.remove(i) {
                self.bytes -= k.request.len() + k.reply.map_or(0, |r| r.len());
            }
        }
    }
}

/// Runs the agent until SIGINT or SIGTERM; `ready` is told once it serves.
pub fn serve(config: AgentConfig, ready: impl FnOnce(&str)) -> Result<(), String> {
    session::check_host_name(&config.name)?;
    // What crashed runs left on this machine (an agent killed with its workers, say);
    // iceoryx2's dead-node detection decides, so a live run is never touched.
    let stale = cosim_bus::shm::cleanup_stale_runs_except(None);
    if stale > 0 {
        tracing::info!(removed = stale, "removed the shared memory of crashed runs");
    }
    let session = session::open(&SessionSpec {
        file: config.zenoh_config.as_deref(),
        listen: &config.listen,
        connect: &[],
    })?;
    let queryable = session
        .declare_queryable(host_queryable(&config.name))
        .wait()
        .map_err(|e| format!("cannot declare the host's queryable: {e}"))?;
    let token = session
        .liveliness()
        .declare_token(host_token(&config.name))
        .wait()
        .map_err(|e| format!("cannot declare the host's liveliness token: {e}"))?;
    ready(&format!(
        "cosim host {}: serving on {}, {} workers x {} lanes (cosim {}, host protocol {HOST_PROTOCOL})",
        config.name,
        config.listen.join(", "),
        config.ensemble.workers,
        config.ensemble.lanes,
        program_version()
    ));
    let agent = Arc::new(Agent {
        config,
        current: Mutex::new(None),
        loading: Mutex::new(()),
        generation: AtomicU32::new(0),
        next_episode: AtomicU64::new(1),
        in_flight: AtomicUsize::new(0),
        fault: Mutex::new(test_hooks::host_fault().map(str::to_owned)),
        refused: AtomicU64::new(0),
        recent: Mutex::new(Recent::default()),
        ended: Condvar::new(),
        replays: AtomicU64::new(0),
        session: Some(session.clone()),
    });
    // Queries beyond this many at once are answered "busy".
    let cap = agent.config.ensemble.workers * 2 + 2;
    let mut handlers: Vec<std::thread::JoinHandle<()>> = Vec::new();
    while !interrupted() {
        let query = match queryable.recv_timeout(Duration::from_millis(200)) {
            Ok(Some(q)) => q,
            Ok(None) => continue,
            Err(_) => break,
        };
        handlers.retain(|h| !h.is_finished());
        if agent.in_flight.load(Ordering::SeqCst) >= cap {
            let _ = query
                .reply(query.key_expr().clone(), encode(&Reply::Busy))
                .wait();
            continue;
        }
        agent.in_flight.fetch_add(1, Ordering::SeqCst);
        let agent = Arc::clone(&agent);
        let spawned = std::thread::Builder::new()
            .name("host-query".into())
            .spawn(move || {
                let bytes = query
                    .payload()
                    .map(|p| p.to_bytes().into_owned())
                    .unwrap_or_default();
                // An agent stopping (SIGINT, SIGTERM) answers nothing: the coordinator
                // sees its token go and gives the episode to another host.
                if let Some(reply) = agent.answer(&bytes).filter(|_| !interrupted()) {
                    let _ = query.reply(query.key_expr().clone(), reply).wait();
                }
                agent.in_flight.fetch_sub(1, Ordering::SeqCst);
            });
        match spawned {
            Ok(h) => handlers.push(h),
            Err(e) => return Err(format!("cannot start a thread for a query: {e}")),
        }
    }
    let _ = token.undeclare().wait();
    let _ = queryable.undeclare().wait();
    for h in handlers {
        let _ = h.join();
    }
    // The last holder of the study closes its ensemble (stops its processes, removes its
    // shared memory).
    if let Ok(mut current) = agent.current.lock() {
        current.take();
    }
    let _ = session.close().wait();
    Ok(())
}

impl Agent {
    /// The reply to a request, as bytes (spoiled once by a test fault); `None` for no
    /// reply. A batch request sent again gets its first answer ([`Recent`]).
    fn answer(&self, bytes: &[u8]) -> Option<Vec<u8>> {
        let request = match self.decode(bytes) {
            Ok(r) => r,
            Err(message) => return self.send(bytes, refused(message), None),
        };
        let Request::Batch(batch) = &request else {
            return self.send(bytes, self.reply(request), None);
        };
        let (run, episode) = (batch.run.clone(), batch.episode);
        match self.held(bytes)? {
            Held::Reply(reply) => {
                let n = self.replays.fetch_add(1, Ordering::SeqCst) + 1;
                eprintln!(
                    "cosim host {}: episode {episode} of run {run:?} asked again, byte for byte: answered with its first reply, not run twice ({n} so far)",
                    self.config.name
                );
                Some(reply.to_vec())
            }
            Held::Claimed => {
                let mut kept = None;
                let sent = self.send(bytes, self.reply(request), Some(&mut kept));
                if let Ok(mut recent) = self.recent.lock() {
                    recent.end(bytes, kept.as_deref());
                }
                self.ended.notify_all();
                sent
            }
        }
    }

    /// The reply kept for `request`, waiting for it while the same request runs; or the
    /// claim to run it. `None` once the agent is stopping.
    fn held(&self, request: &[u8]) -> Option<Held> {
        let mut recent = self.recent.lock().ok()?;
        loop {
            match recent
                .find(request)
                .map(|i| recent.entries[i].reply.clone())
            {
                Some(Some(reply)) => return Some(Held::Reply(reply)),
                Some(None) => {
                    if interrupted() {
                        return None;
                    }
                    recent = self
                        .ended
                        .wait_timeout(recent, Duration::from_millis(200))
                        .ok()?
                        .0;
                }
                None => {
                    recent.claim(request);
                    return Some(Held::Claimed);
                }
            }
        }
    }

    /// `reply` to the request `bytes` as bytes, refusals counted and logged, spoiled once
    /// by a test fault; `kept` gets an episode's clean reply.
    fn send(
        &self,
        bytes: &[u8],
        mut reply: Reply,
        kept: Option<&mut Option<Vec<u8>>>,
    ) -> Option<Vec<u8>> {
        if let Reply::Refused { message, .. } = &reply {
            // Counted and logged: a client that keeps sending bad requests shows here.
            let n = self.refused.fetch_add(1, Ordering::SeqCst) + 1;
            eprintln!(
                "cosim host {}: refused request {n} ({} bytes, from one of the peers connected: {}): {message}",
                self.config.name,
                bytes.len(),
                self.peers()
            );
        }
        if let (Reply::Done(_), Some(kept)) = (&reply, kept) {
            *kept = Some(encode(&reply));
        }
        let fault = match &reply {
            Reply::Done(_) => self.fault.lock().ok().and_then(|mut f| f.take()),
            _ => None,
        };
        let name = &self.config.name;
        Some(match (fault.as_deref(), &mut reply) {
            (Some("stall"), Reply::Done(done)) => {
                eprintln!(
                    "cosim host {name}: test fault: holding the reply to episode {}",
                    done.episode
                );
                while !interrupted() {
                    std::thread::sleep(Duration::from_millis(100));
                }
                return None;
            }
            (Some("truncate"), _) => {
                let bytes = encode(&reply);
                bytes[..bytes.len() / 2].to_vec()
            }
            (Some("oversize"), _) => {
                let mut bytes = encode(&reply);
                bytes.resize(super::wire::MAX_REPLY_BYTES + 1, b' ');
                bytes
            }
            (Some("other-run"), Reply::Done(done)) => {
                done.run = "another-run".into();
                encode(&reply)
            }
            _ => encode(&reply),
        })
    }

    /// The Zenoh ids of the peers connected now, in words. (Zenoh tells a queryable who
    /// sent a query only through its unstable API, and then as the sender claims; the
    /// peers connected are known to the session, each over its own, authenticated when
    /// the agent requires it, connection.)
    fn peers(&self) -> String {
        let Some(session) = &self.session else {
            return "none".into();
        };
        let peers: Vec<String> = session
            .info()
            .peers_zid()
            .wait()
            .map(|z| z.to_string())
            .collect();
        if peers.is_empty() {
            "none".into()
        } else {
            peers.join(", ")
        }
    }

    /// The request in `bytes`, or the refusal's words for why it is none.
    fn decode(&self, bytes: &[u8]) -> Result<Request, String> {
        match decode_request(bytes) {
            Ok(r) => Ok(r),
            Err(WireError::Version { protocol, version }) => Err(format!(
                "it runs cosim {} (host protocol {HOST_PROTOCOL}), the coordinator cosim {version} (host protocol {protocol}): run the same cosim version on every machine",
                program_version()
            )),
            Err(e) => Err(format!("it could not read the request: {e}")),
        }
    }

    fn reply(&self, request: Request) -> Reply {
        let name = &self.config.name;
        match request {
            Request::Hello { .. } => Reply::Hello {
                protocol: HOST_PROTOCOL,
                version: program_version(),
                name: name.clone(),
                workers: self.config.ensemble.workers as u32,
                lanes: self.config.ensemble.lanes as u32,
            },
            Request::Study { digest, setup, .. } => match self.load(&digest, *setup) {
                Ok(()) => Reply::Loaded { digest },
                Err(message) => refused(format!("it cannot serve the study: {message}")),
            },
            Request::Batch(batch) => {
                let loaded = self
                    .current
                    .lock()
                    .ok()
                    .and_then(|c| c.clone())
                    .filter(|l| l.digest == batch.digest);
                let Some(loaded) = loaded else {
                    return Reply::UnknownStudy {
                        digest: batch.digest,
                    };
                };
                match self.run_batch(&loaded, &batch) {
                    Ok(reply) => reply,
                    Err(message) => refused(message),
                }
            }
        }
    }

    /// Loads the study `setup` (checked against `digest`): starts workers for it,
    /// replacing the study held before.
    fn load(&self, digest: &str, setup: StudySetup) -> Result<(), String> {
        if setup.digest() != digest {
            return Err(format!(
                "its digest is {}, but the coordinator named it {digest}",
                setup.digest()
            ));
        }
        let _loading = self
            .loading
            .lock()
            .map_err(|_| "a load failed".to_string())?;
        if let Ok(current) = self.current.lock() {
            if current.as_ref().is_some_and(|l| l.digest == digest) {
                return Ok(());
            }
        }
        let StudySetup { study, arm } = setup;
        // A path from the network is never opened: an FMU is a file of machine code (a
        // coordinator refuses to send one; anything else that does is refused here).
        if let Some(fmu) = &study.fmu {
            return Err(format!(
                "it names an FMU plant ({}): an agent never opens a file a coordinator names; run FMU studies on the FMU's machine without hosts, or give the agent its own plant with --plant-cmd",
                fmu.file.display()
            ));
        }
        arm.validate().map_err(|e| format!("its arm: {e}"))?;
        study.validate_for(&arm).map_err(|e| e.to_string())?;
        let mut ensemble = self.config.ensemble.clone();
        ensemble.connect.clear();
        ensemble.hosts_file = None;
        let generation = self.generation.fetch_add(1, Ordering::SeqCst) + 1;
        if let Some(id) = &self.config.ensemble.run_id {
            if generation > 1 {
                ensemble.run_id = Some(format!("{id}-{generation}"));
            }
        }
        let config = RunConfig {
            study,
            ensemble,
            ..RunConfig::default()
        };
        // The study held before goes first: its workers stop once its last batch ends.
        if let Ok(mut current) = self.current.lock() {
            current.take();
        }
        let (es, reference) = ensemble_setup(&config, &arm).map_err(|e| e.to_string())?;
        let started = Ensemble::start(&es).map_err(|e| e.to_string())?;
        let n_params = study_bounds(&config, &arm).len();
        let code = controller_code(&config);
        let loaded = Loaded {
            variants: config.study.lane_variants(&arm),
            digest: digest.to_string(),
            config,
            arm,
            reference,
            n_params,
            code,
            ensemble: started,
        };
        eprintln!(
            "cosim host {}: loaded study {digest} (arm {}, {} parameters, {} steps)",
            self.config.name,
            loaded.arm.name,
            loaded.n_params,
            loaded.config.study.steps()
        );
        if let Ok(mut current) = self.current.lock() {
            *current = Some(Arc::new(loaded));
        }
        Ok(())
    }

    /// Checks a batch against the study and runs it, split into this host's episodes.
    fn run_batch(&self, l: &Loaded, b: &BatchRequest) -> Result<Reply, String> {
        let lanes = b.lanes as usize;
        cosim_bus::check_lane_count(lanes).map_err(|e| format!("the batch: {e}"))?;
        if b.n_params as usize != l.n_params || (b.controller, b.layout) != l.code {
            return Err(format!(
                "the batch has {} parameters of controller {}/{}, the study {} of {}/{}",
                b.n_params, b.controller, b.layout, l.n_params, l.code.0, l.code.1
            ));
        }
        if b.values.len() != lanes * l.n_params || !b.values.iter().all(|v| v.is_finite()) {
            return Err(format!(
                "the batch carries {} values, not {lanes} x {} finite ones",
                b.values.len(),
                l.n_params
            ));
        }
        // Each lane's variant: its index in the study's table, or none without variants.
        if b.variants.len() != if l.variants.is_empty() { 0 } else { lanes }
            || b.variants.iter().any(|&i| i as usize >= l.variants.len())
        {
            return Err(format!(
                "the batch names {} plant variants for {lanes} lanes, of a study with {}: \
                 one index below that per lane, or none without variants",
                b.variants.len(),
                l.variants.len()
            ));
        }
        let started = std::time::Instant::now();
        let e = &self.config.ensemble;
        let per = balanced_lanes(lanes, e.workers, e.lanes);
        let mut jobs = Vec::new();
        for (c, chunk) in b.values.chunks(per * l.n_params).enumerate() {
            let n = chunk.len() / l.n_params;
            let episode = self.next_episode.fetch_add(1, Ordering::SeqCst);
            let mut spec = episode_spec(&l.config, &l.arm, &l.reference, episode, n);
            if let Some(indices) = b.variants.get(c * per..c * per + n) {
                let of_lanes: Vec<_> = indices.iter().map(|&i| l.variants[i as usize]).collect();
                set_lane_variants(&mut spec, &of_lanes);
            }
            jobs.push(Job {
                spec,
                params: Params {
                    header: ParamsHeader {
                        episode,
                        lanes: n as u32,
                        n_params: l.n_params as u32,
                        controller: l.code.0,
                        layout: l.code.1,
                    },
                    values: chunk.to_vec(),
                },
            });
        }
        let outcomes = l.ensemble.run(jobs).map_err(|e| e.to_string())?;
        let merged = merge(b.episode, &outcomes)?;
        Ok(Reply::Done(done_reply(
            b,
            &merged,
            started.elapsed().as_secs_f64(),
        )))
    }
}

/// The outcomes of a batch's episodes as one episode's: lanes in order, the first
/// failed episode's status.
fn merge(episode: u64, outcomes: &[JobOutcome]) -> Result<JobOutcome, String> {
    let mut r: Box<EpisodeResult> = zeroed_box();
    r.episode = episode;
    r.status = WorkerStatus::Ok as u32;
    let n = outcomes
        .iter()
        .map(|o| o.result.n_objectives)
        .find(|&n| n > 0)
        .unwrap_or(0);
    r.n_objectives = n;
    let n = n as usize;
    let mut failures = Vec::new();
    let mut at = 0usize;
    for o in outcomes {
        let x = &o.result;
        let lanes = x.lanes as usize;
        if at + lanes > cosim_bus::MAX_LANES || o.failures.len() != lanes {
            return Err("its episodes came back with more lanes than were sent".into());
        }
        if x.status != WorkerStatus::Ok as u32 && r.status == WorkerStatus::Ok as u32 {
            r.status = x.status;
            r.fail_step = x.fail_step;
            r.detail = x.detail;
        }
        r.lane_status[at..at + lanes].copy_from_slice(&x.lane_status[..lanes]);
        if x.n_objectives as usize == n {
            r.objectives[at * n..(at + lanes) * n].copy_from_slice(&x.objectives[..lanes * n]);
        } else if x.n_objectives != 0 {
            return Err(format!(
                "its episodes gave {} and {n} objectives",
                x.n_objectives
            ));
        }
        failures.extend(o.failures.iter().cloned());
        at += lanes;
    }
    r.lanes = at as u32;
    Ok(JobOutcome {
        result: r,
        failures,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::wire::decode_reply;
    use super::*;
    use cosim_bus::LaneStatus;

    fn outcome(lanes: u32, n: u32, value: f64, failed: bool) -> JobOutcome {
        let mut r: Box<EpisodeResult> = zeroed_box();
        r.lanes = lanes;
        r.n_objectives = n;
        r.status = WorkerStatus::Ok as u32;
        for l in 0..lanes as usize {
            r.lane_status[l] = LaneStatus::Ok as u32;
            for i in 0..n as usize {
                r.objectives[l * n as usize + i] = value + l as f64;
            }
        }
        JobOutcome {
            result: r,
            failures: vec![failed.then(|| "gave up".to_string()); lanes as usize],
        }
    }

    #[test]
    fn a_split_batch_comes_back_as_one_episode_in_lane_order() {
        let m = merge(9, &[outcome(2, 4, 10.0, false), outcome(3, 4, 20.0, false)]).unwrap();
        assert_eq!(
            (m.result.episode, m.result.lanes, m.result.n_objectives),
            (9, 5, 4)
        );
        assert_eq!(m.result.objectives[0], 10.0);
        assert_eq!(m.result.objectives[4], 11.0);
        assert_eq!(m.result.objectives[8], 20.0);
        assert_eq!(m.result.objectives[16], 22.0);
        assert_eq!(m.failures.len(), 5);
    }

    #[test]
    fn a_part_given_up_on_keeps_its_reasons_and_the_rest_its_objectives() {
        let m = merge(1, &[outcome(2, 0, 0.0, true), outcome(1, 4, 5.0, false)]).unwrap();
        assert_eq!(m.result.n_objectives, 4);
        assert_eq!(m.failures[0].as_deref(), Some("gave up"));
        assert_eq!(m.failures[2], None);
        assert_eq!(m.result.objectives[8], 5.0);
        assert!(merge(1, &[outcome(1, 4, 0.0, false), outcome(1, 2, 0.0, false)]).is_err());
    }

    /// An agent that serves nothing yet (no session: `reply` is called directly).
    fn idle_agent() -> Agent {
        Agent {
            config: AgentConfig {
                name: "lab-pc".into(),
                listen: Vec::new(),
                zenoh_config: None,
                ensemble: EnsembleConfig::default(),
            },
            current: Mutex::new(None),
            loading: Mutex::new(()),
            generation: AtomicU32::new(0),
            next_episode: AtomicU64::new(1),
            in_flight: AtomicUsize::new(0),
            fault: Mutex::new(None),
            refused: AtomicU64::new(0),
            recent: Mutex::new(Recent::default()),
            ended: Condvar::new(),
            replays: AtomicU64::new(0),
            session: None,
        }
    }

    fn study_request(setup: StudySetup, digest: Option<String>) -> Vec<u8> {
        encode(&Request::Study {
            protocol: super::super::wire::HOST_PROTOCOL,
            version: program_version(),
            digest: digest.unwrap_or_else(|| setup.digest()),
            setup: Box::new(setup),
        })
    }

    #[test]
    fn a_study_beyond_the_limits_is_refused_before_any_worker_starts() {
        let agent = idle_agent();
        let config = RunConfig::preset("single-joint").unwrap();
        let arm = ArmModel::single_joint();
        let mut huge = config.study.clone();
        huge.duration = 1e6; // 10^9 steps of 1 ms
        let mut many_joints = ArmModel::paper_6dof();
        while many_joints.joints.len() <= cosim_model::MAX_JOINTS {
            let j = many_joints.joints[0].clone();
            many_joints.joints.push(j);
        }
        let mut with_fmu = config.study.clone();
        with_fmu.fmu = Some(cosim_fmu::plant::FmuSource {
            file: "/etc/passwd".into(),
            map: Default::default(),
        });
        let cases = [
            (
                study_request(
                    StudySetup {
                        study: with_fmu,
                        arm: arm.clone(),
                    },
                    None,
                ),
                "never opens a file",
            ),
            (
                study_request(
                    StudySetup {
                        study: huge,
                        arm: arm.clone(),
                    },
                    None,
                ),
                "10^7 steps",
            ),
            (
                study_request(
                    StudySetup {
                        study: config.study.clone(),
                        arm: many_joints,
                    },
                    None,
                ),
                "its arm",
            ),
            (
                study_request(
                    StudySetup {
                        study: config.study.clone(),
                        arm,
                    },
                    Some("0000000000000000".into()),
                ),
                "digest",
            ),
        ];
        for (bytes, says) in cases {
            match agent.decode(&bytes).map(|r| agent.reply(r)) {
                Ok(Reply::Refused { message, .. }) => assert!(message.contains(says), "{message}"),
                other => panic!("not refused ({says}): {other:?}"),
            }
        }
        // Nothing was loaded, so no worker was started.
        assert!(agent.current.lock().unwrap().is_none());
    }

    /// A batch of `lanes` particles at the middle of the study's bounds, shifted by
    /// `shift` of each range.
    fn batch_bytes(config: &RunConfig, arm: &ArmModel, episode: u64, shift: f64) -> Vec<u8> {
        let bounds = study_bounds(config, arm);
        let (controller, layout) = controller_code(config);
        let lanes = 2;
        let values = (0..lanes)
            .flat_map(|l| {
                bounds
                    .iter()
                    .map(move |b| b.lo + (b.hi - b.lo) * (0.5 + shift * (l as f64 + 1.0) / 4.0))
            })
            .collect();
        encode(&Request::Batch(BatchRequest {
            protocol: HOST_PROTOCOL,
            version: program_version(),
            digest: StudySetup {
                study: config.study.clone(),
                arm: arm.clone(),
            }
            .digest(),
            run: "r".into(),
            episode,
            lanes: lanes as u32,
            n_params: bounds.len() as u32,
            controller,
            layout,
            values,
            variants: Vec::new(),
        }))
    }

    #[test]
    fn a_replayed_batch_gets_its_first_reply_without_running_twice_and_order_does_not_matter() {
        let mut agent = idle_agent();
        agent.config.ensemble.transport = super::super::super::config::Transport::Inproc;
        agent.config.ensemble.workers = 1;
        let mut config = RunConfig::preset("single-joint").unwrap();
        config.study.duration = 0.05;
        let arm = ArmModel::single_joint();
        let setup = StudySetup {
            study: config.study.clone(),
            arm: arm.clone(),
        };
        let loaded = agent.answer(&study_request(setup, None)).unwrap();
        assert!(matches!(decode_reply(&loaded), Ok(Reply::Loaded { .. })));
        let done = |bytes: &[u8]| match decode_reply(bytes) {
            Ok(Reply::Done(d)) => d,
            other => panic!("not done: {other:?}"),
        };
        // Out of order: episode 7, then 3; then 7 again, byte for byte.
        let (seven, three) = (
            batch_bytes(&config, &arm, 7, 0.3),
            batch_bytes(&config, &arm, 3, -0.2),
        );
        let first = agent.answer(&seven).unwrap();
        let other = agent.answer(&three).unwrap();
        let ran = agent.next_episode.load(Ordering::SeqCst);
        let again = agent.answer(&seven).unwrap();
        assert_eq!(again, first, "a replay gets the first reply's bytes");
        assert_eq!(
            agent.next_episode.load(Ordering::SeqCst),
            ran,
            "not run twice"
        );
        assert_eq!(agent.replays.load(Ordering::SeqCst), 1);
        assert_eq!((done(&first).episode, done(&other).episode), (7, 3));
        // The same particles in another order, on a fresh agent: the same objectives.
        let mut fresh = idle_agent();
        fresh.config.ensemble = agent.config.ensemble.clone();
        let setup = StudySetup {
            study: config.study.clone(),
            arm: arm.clone(),
        };
        fresh.answer(&study_request(setup, None)).unwrap();
        let other_fresh = fresh.answer(&three).unwrap();
        let first_fresh = fresh.answer(&seven).unwrap();
        assert_eq!(done(&other_fresh).objectives, done(&other).objectives);
        assert_eq!(done(&first_fresh).objectives, done(&first).objectives);
        // Sent twice at once: the second waits for the first's reply.
        let twice = batch_bytes(&config, &arm, 9, 0.1);
        let before = agent.next_episode.load(Ordering::SeqCst);
        let replies: Vec<Vec<u8>> = std::thread::scope(|s| {
            let a = s.spawn(|| agent.answer(&twice).unwrap());
            let b = s.spawn(|| agent.answer(&twice).unwrap());
            vec![a.join().unwrap(), b.join().unwrap()]
        });
        assert_eq!(replies[0], replies[1]);
        assert_eq!(agent.next_episode.load(Ordering::SeqCst), before + 1);
        assert_eq!(agent.replays.load(Ordering::SeqCst), 2);
        // The same episode id with other particles is another request: it runs.
        let changed = batch_bytes(&config, &arm, 9, 0.4);
        let r = agent.answer(&changed).unwrap();
        assert_ne!(done(&r).objectives, done(&replies[0]).objectives);
        assert_eq!(agent.next_episode.load(Ordering::SeqCst), before + 2);
    }

    #[test]
    fn the_kept_replies_stay_within_their_bounds() {
        let mut recent = Recent::default();
        for i in 0..(KEPT_REPLIES + 10) {
            let request = vec![i as u8; 100 + i];
            recent.claim(&request);
            recent.end(&request, Some(&[1u8; 10]));
        }
        assert_eq!(recent.entries.len(), KEPT_REPLIES);
        assert_eq!(
            recent.bytes,
            recent
                .entries
                .iter()
                .map(|k| k.request.len() + k.reply.as_ref().map_or(0, |r| r.len()))
                .sum::<usize>()
        );
        // The oldest went first.
        assert_eq!(recent.entries[0].request[0], 10);
        // A refused batch is forgotten; one running is never evicted.
        recent.claim(b"running");
        recent.claim(b"refused");
        recent.end(b"refused", None);
        assert!(recent.find(b"refused").is_none());
        let big = vec![0u8; KEPT_BYTES];
        recent.claim(&big);
        recent.end(&big, Some(b"x"));
        assert!(recent.bytes <= KEPT_BYTES, "{}", recent.bytes);
        assert!(recent.find(b"running").is_some());
    }
}

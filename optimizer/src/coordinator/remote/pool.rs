//! The coordinator's side of the remote hosts: a [`HostPool`] watches the hosts'
//! liveliness tokens (with history, so hosts already up are seen at once) and, per host,
//! runs one "slot" thread for each episode the host runs at once. A slot takes jobs from
//! the ensemble's queue like a local worker, sends each to its host and hands back the
//! checked outcome; a job whose host left (its token was deleted), fell silent past the
//! batch timeout, was busy or sent a malformed reply goes back into the queue for any
//! worker or host to take.

use super::super::ensemble::{next_job, Job, JobOutcome, JobQueue, Queued, Served};
use super::super::error::CoordinatorError;
use super::super::test_hooks;
use super::report::HostsView;
use super::session::{self, host_of_token, host_queryable, SessionSpec, HOST_TOKENS};
use super::wire::{
    batch_request, check_done, decode_reply, encode, program_version, Reply, Request, StudySetup,
    WireError, HOST_PROTOCOL,
};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use zenoh::sample::SampleKind;
use zenoh::Wait;

/// What wakes a slot waiting for its host's reply. A slot sleeps until one comes, rather
/// than polling (1 600 slots polling every 100 ms were 16 000 wake-ups a second, most
/// of the coordinator's CPU: `cosim bench hosts --simulate`).
enum Wake {
    /// The reply.
    Reply(zenoh::query::Reply),
    /// The query is over (Zenoh dropped its callback): no reply is coming.
    Final,
    /// The host may have left, or the pool may be closing: look.
    Look,
}

/// Sends [`Wake::Final`] when Zenoh drops the query's callback.
struct OnFinal(Sender<Wake>);

impl Drop for OnFinal {
    fn drop(&mut self) {
        let _ = self.0.send(Wake::Final);
    }
}

/// Slots waiting for a reply, by wait id: the host asked and how to wake the slot.
type Waiters = Mutex<HashMap<u64, (String, Sender<Wake>)>>;

/// Takes a wait out of [`Waiters`] when it ends.
struct Waiting<'a>(&'a Waiters, u64);

impl Drop for Waiting<'_> {
    fn drop(&mut self) {
        if let Ok(mut w) = self.0.lock() {
            w.remove(&self.1);
        }
    }
}

/// The study a pool serves, and its limits.
#[derive(Clone, Debug)]
pub(crate) struct RemoteStudy {
    /// What an agent needs to run the study's episodes.
    pub setup: StudySetup,
    /// This run's name in batch requests (replies must echo it).
    pub run: String,
    /// Longest wait for one episode's reply.
    pub(crate) batch_timeout: Duration,
    /// Longest wait for a host while nothing serves, for a hello and for a study to load.
    pub host_timeout: Duration,
}

/// A host seen by its liveliness token.
struct Host {
    name: String,
    alive: AtomicBool,
    slots: usize,
}

struct Shared {
    study: RemoteStudy,
    digest: String,
    session: zenoh::Session,
    queue: JobQueue,
    closing: AtomicBool,
    /// Slots of hosts alive now.
    serving: AtomicUsize,
    hosts: Mutex<Vec<Arc<Host>>>,
    threads: Mutex<Vec<JoinHandle<()>>>,
    view: HostsView,
    /// Slots waiting for a reply: woken when their host leaves or the pool closes.
    waiters: Waiters,
    next_wait: AtomicU64,
}

/// Remote hosts serving an ensemble's queue; see the module docs.
pub(crate) struct HostPool {
    shared: Arc<Shared>,
    manager: Option<JoinHandle<()>>,
}

/// Why a slot could not get an outcome.
enum SlotError {
    /// Another try (on any host) may succeed: the job goes back into the queue.
    Retry(String),
    /// Another try would not change it: the run fails.
    Refused(String),
}

impl HostPool {
    /// Connects as `spec` says and serves `queue` with every host that shows up, `view`
    /// counting what they do.
    pub(crate) fn start(
        spec: &SessionSpec<'_>,
        study: RemoteStudy,
        queue: JobQueue,
        view: HostsView,
    ) -> Result<Self, CoordinatorError> {
        let session = session::open(spec).map_err(CoordinatorError::Other)?;
        let subscriber = session
            .liveliness()
            .declare_subscriber(HOST_TOKENS)
            .history(true)
            .wait()
            .map_err(|e| {
                CoordinatorError::Other(format!("cannot watch the hosts' liveliness: {e}"))
            })?;
        let shared = Arc::new(Shared {
            digest: study.setup.digest(),
            study,
            session,
            queue,
            closing: AtomicBool::new(false),
            serving: AtomicUsize::new(0),
            hosts: Mutex::new(Vec::new()),
            threads: Mutex::new(Vec::new()),
            view,
            waiters: Mutex::new(HashMap::new()),
            next_wait: AtomicU64::new(0),
        });
        let s = Arc::clone(&shared);
        let manager = std::thread::Builder::new()
            .name("hosts".into())
            .spawn(move || {
                while !s.closing.load(Ordering::SeqCst) {
                    match subscriber.recv_timeout(Duration::from_millis(100)) {
                        Ok(Some(sample)) => {
                            let Some(name) = host_of_token(sample.key_expr().as_str()) else {
                                continue;
                            };
                            match sample.kind() {
                                SampleKind::Put => s.host_up(name),
                                SampleKind::Delete => s.host_down(name),
                            }
                        }
                        Ok(None) => {}
                        Err(_) => break,
                    }
                }
                let _ = subscriber.undeclare().wait();
            })
            .map_err(|e| CoordinatorError::Other(format!("cannot start a thread: {e}")))?;
        Ok(Self {
            shared,
            manager: Some(manager),
        })
    }

    /// Waits until `n` hosts have said hello, or `timeout` passes (the run then starts
    /// with the hosts there are; more may join).
    pub(crate) fn await_hosts(&self, n: usize, timeout: Duration) {
        let started = Instant::now();
        while started.elapsed() < timeout && self.shared.hosts.lock().map_or(0, |h| h.len()) < n {
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Episode slots of the hosts alive now.
    pub fn serving(&self) -> usize {
        self.shared.serving.load(Ordering::SeqCst)
    }

    /// What the hosts did so far.
    pub fn view(&self) -> HostsView {
        self.shared.view.clone()
    }

    /// How long a run waits for a host while nothing serves it.
    pub fn timeout(&self) -> Duration {
        self.shared.study.host_timeout
    }

    /// The hosts seen so far, in words.
    pub(crate) fn describe_hosts(&self) -> String {
        let Ok(hosts) = self.shared.hosts.lock() else {
            return String::new();
        };
        if hosts.is_empty() {
            return "no host was seen".into();
        }
        let names: Vec<String> = hosts
            .iter()
            .map(|h| {
                let state = if h.alive.load(Ordering::SeqCst) {
                    "up"
                } else {
                    "gone"
                };
                format!("{} ({state})", h.name)
            })
            .collect();
        format!("hosts seen: {}", names.join(", "))
    }

    /// Stops every slot and closes the session. The ensemble's queue must be closed
    /// first (slots wait on it).
    pub fn close(&mut self) {
        self.shared.closing.store(true, Ordering::SeqCst);
        self.shared.wake(None);
        if let Some(m) = self.manager.take() {
            let _ = m.join();
        }
        let threads: Vec<_> = self
            .shared
            .threads
            .lock()
            .map(|mut t| t.drain(..).collect())
            .unwrap_or_default();
        for t in threads {
            let _ = t.join();
        }
        let _ = self.shared.session.close().wait();
    }
}

impl Drop for HostPool {
    fn drop(&mut self) {
        self.close();
    }
}

impl Shared {
    fn host_up(self: &Arc<Self>, name: &str) {
        let known = self
            .hosts
            .lock()
            .ok()
            .and_then(|h| h.iter().find(|h| h.name == name).cloned());
        if let Some(host) = known {
            if !host.alive.swap(true, Ordering::SeqCst) {
                self.serving.fetch_add(host.slots, Ordering::SeqCst);
                eprintln!("cosim run: host {name} is back");
            }
            return;
        }
        let slots = match self.hello(name) {
            Ok(workers) => workers,
            // An agent of another version: one slot, whose first batch brings its
            // refusal (naming both versions) to the run.
            Err(SlotError::Refused(_)) => 1,
            Err(SlotError::Retry(why)) => {
                eprintln!("warning: host {name} did not say hello ({why}); it is not used");
                return;
            }
        };
        let host = Arc::new(Host {
            name: name.to_string(),
            alive: AtomicBool::new(true),
            slots,
        });
        if let Ok(mut hosts) = self.hosts.lock() {
            hosts.push(Arc::clone(&host));
        }
        self.view.host_joined(name, slots);
        self.serving.fetch_add(slots, Ordering::SeqCst);
        for slot in 0..slots {
            let (s, h) = (Arc::clone(self), Arc::clone(&host));
            let spawned = std::thread::Builder::new()
                .name(format!("host-{name}-{slot}"))
                .spawn(move || s.slot(&h));
            match spawned {
                Ok(t) => {
                    if let Ok(mut threads) = self.threads.lock() {
                        threads.push(t);
                    }
                }
                Err(e) => eprintln!("warning: host {name}: cannot start a thread: {e}"),
            }
        }
    }

    fn host_down(&self, name: &str) {
        let Ok(hosts) = self.hosts.lock() else {
            return;
        };
        if let Some(host) = hosts.iter().find(|h| h.name == name) {
            if host.alive.swap(false, Ordering::SeqCst) {
                self.serving.fetch_sub(host.slots, Ordering::SeqCst);
                self.view.host_left(name);
                self.wake(Some(name));
                eprintln!("warning: host {name} left (its liveliness token is gone); its episodes go back into the queue");
            }
        }
    }

    /// Wakes the slots waiting for a reply of host `name` (of every host: `None`).
    fn wake(&self, name: Option<&str>) {
        if let Ok(w) = self.waiters.lock() {
            for (host, tx) in w.values() {
                if name.is_none_or(|n| n == host) {
                    let _ = tx.send(Wake::Look);
                }
            }
        }
    }

    /// Asks host `name` how many episodes it runs at once.
    fn hello(&self, name: &str) -> Result<usize, SlotError> {
        let hello = Request::Hello {
            protocol: HOST_PROTOCOL,
            version: program_version(),
        };
        let host = Host {
            name: name.to_string(),
            alive: AtomicBool::new(true),
            slots: 0,
        };
        match self.ask(&host, encode(&hello), self.study.host_timeout)? {
            Reply::Hello { workers, .. }
                if (1..=cosim_bus::MAX_WORKERS as u32).contains(&workers) =>
            {
                Ok(workers as usize)
            }
            Reply::Hello { workers, .. } => Err(SlotError::Retry(format!(
                "it says it has {workers} workers"
            ))),
            Reply::Refused { message, .. } => Err(SlotError::Refused(message)),
            _ => Err(SlotError::Retry("it answered something else".into())),
        }
    }

    /// One episode slot of `host`: takes jobs while the host is alive.
    fn slot(&self, host: &Host) {
        loop {
            if self.closing.load(Ordering::SeqCst) {
                return;
            }
            if !host.alive.load(Ordering::SeqCst) {
                // Until its token is back (liveliness is how a host is known to live).
                std::thread::sleep(Duration::from_millis(50));
                continue;
            }
            let Some(Queued { index, job, reply }) = next_job(&self.queue) else {
                return;
            };
            if !host.alive.load(Ordering::SeqCst) {
                let _ = reply.send(Served::Requeue {
                    index,
                    job,
                    host: host.name.clone(),
                    why: "it left before the episode was sent".into(),
                });
                continue;
            }
            let sent = Instant::now();
            let served = match self.run_on(host, &job) {
                Ok((outcome, host_seconds)) => Served::Remote {
                    index,
                    host: host.name.clone(),
                    outcome,
                    round_trip: sent.elapsed().as_secs_f64(),
                    host_seconds,
                },
                Err(SlotError::Retry(why)) => {
                    let s = Served::Requeue {
                        index,
                        job,
                        host: host.name.clone(),
                        why,
                    };
                    let _ = reply.send(s);
                    // A host that failed this one gets a moment before it takes another.
                    std::thread::sleep(Duration::from_millis(200));
                    continue;
                }
                Err(SlotError::Refused(message)) => Served::Refused {
                    host: host.name.clone(),
                    message,
                },
            };
            let _ = reply.send(served);
        }
    }

    /// Runs `job` on `host`: the batch, and the study first if the host lacks it.
    /// Returns the outcome and the seconds the host spent on it.
    fn run_on(&self, host: &Host, job: &Job) -> Result<(JobOutcome, f64), SlotError> {
        let request = encode(&batch_request(job, &self.digest, &self.study.run));
        let mut loaded = false;
        loop {
            match self.ask(host, request.clone(), self.study.batch_timeout)? {
                Reply::Done(done) => {
                    if test_hooks::host_replay() {
                        let again = self.ask(host, request.clone(), self.study.batch_timeout)?;
                        if again != Reply::Done(done.clone()) {
                            return Err(SlotError::Refused(format!(
                                "test hook {}: episode {} sent again got another reply",
                                test_hooks::HOST_REPLAY,
                                job.spec.episode
                            )));
                        }
                    }
                    return check_done(&done, job, &self.study.run, &host.name)
                        .map(|o| (o, done.seconds))
                        .map_err(|e| SlotError::Retry(e.to_string()));
                }
                Reply::UnknownStudy { .. } if !loaded => {
                    self.load(host)?;
                    loaded = true;
                }
                Reply::UnknownStudy { .. } => {
                    return Err(SlotError::Retry(
                        "it lost the study it had just loaded".into(),
                    ))
                }
                Reply::Refused { message, .. } => return Err(SlotError::Refused(message)),
                Reply::Busy => return Err(SlotError::Retry("it is busy".into())),
                _ => {
                    return Err(SlotError::Retry(
                        "it answered a batch with something else".into(),
                    ))
                }
            }
        }
    }

    /// Sends `host` the study.
    fn load(&self, host: &Host) -> Result<(), SlotError> {
        let study = Request::Study {
            protocol: HOST_PROTOCOL,
            version: program_version(),
            digest: self.digest.clone(),
            setup: Box::new(self.study.setup.clone()),
        };
        // Starting the host's workers takes its startup time: the host timeout on top of
        // the batch's.
        match self.ask(host, encode(&study), self.study.host_timeout)? {
            Reply::Loaded { digest } if digest == self.digest => Ok(()),
            Reply::Refused { message, .. } => Err(SlotError::Refused(message)),
            _ => Err(SlotError::Retry(
                "it answered the study with something else".into(),
            )),
        }
    }

    /// One query to `host` and its one reply, read and checked for size and version;
    /// given up when the host's token goes, or after `timeout`.
    fn ask(&self, host: &Host, payload: Vec<u8>, timeout: Duration) -> Result<Reply, SlotError> {
        let retry = SlotError::Retry;
        let (tx, replies) = channel::<Wake>();
        let id = self.next_wait.fetch_add(1, Ordering::Relaxed);
        if let Ok(mut w) = self.waiters.lock() {
            w.insert(id, (host.name.clone(), tx.clone()));
        }
        let _waiting = Waiting(&self.waiters, id);
        let on_final = OnFinal(tx);
        self.session
            .get(host_queryable(&host.name))
            .payload(payload)
            .timeout(timeout)
            .callback(move |reply| {
                let _ = on_final.0.send(Wake::Reply(reply));
            })
            .wait()
            .map_err(|e| retry(format!("the query could not be sent: {e}")))?;
        let started = Instant::now();
        loop {
            if !host.alive.load(Ordering::SeqCst) {
                return Err(retry("it left (its liveliness token is gone)".into()));
            }
            if self.closing.load(Ordering::SeqCst) {
                return Err(retry("the run is closing".into()));
            }
            let left = (timeout + Duration::from_secs(1)).saturating_sub(started.elapsed());
            match replies.recv_timeout(left) {
                Ok(Wake::Look) => {}
                Ok(Wake::Reply(reply)) => {
                    let sample = reply
                        .result()
                        .map_err(|_| retry("it answered with an error".into()))?;
                    let bytes = sample.payload().to_bytes();
                    return match decode_reply(&bytes) {
                        Ok(r) => Ok(r),
                        Err(e @ WireError::Version { .. }) => Err(SlotError::Refused(format!(
                            "{e} (the host's hello or reply)"
                        ))),
                        Err(e) => Err(retry(format!("it sent {e}"))),
                    };
                }
                Err(RecvTimeoutError::Timeout) => {
                    return Err(retry(format!("no reply within {} s", timeout.as_secs())));
                }
                Ok(Wake::Final) | Err(RecvTimeoutError::Disconnected) => {
                    return Err(retry(if started.elapsed() >= timeout {
                        format!("no reply within {} s", timeout.as_secs())
                    } else {
                        "no reply (no queryable answered: the host is gone)".into()
                    }))
                }
            }
        }
    }
}

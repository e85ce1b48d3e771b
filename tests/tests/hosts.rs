//! Issue 14: one run over several `cosim host` agents (separate processes, Zenoh over
//! loopback) gives the result of a run on one machine, whichever host ran what; a host
//! killed mid-run loses nothing and leaves nothing; a host that cannot serve the study
//! says so, named; a malformed reply is refused and its episode re-run.
//!
//! Each test has its own loopback ports, host names and run ids. No assertion is about
//! time: the faults are made by the agents' test hook (`COSIM_TEST_HOST_FAULT`), so that
//! which host holds which episode when is decided, not raced.
#![cfg(feature = "hosts")]

use cosim_tests::{
    assert_no_leftovers, assert_no_processes, bin, cosim, deterministic_part, run_id,
    run_with_deadline, Finished,
};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const SMALL: &[&str] = &[
    "--config",
    concat!(env!("CARGO_MANIFEST_DIR"), "/data/constrained.toml"),
    "--preset",
    "single-joint",
    "--population",
    "12",
    "--iterations",
    "3",
];

/// A loopback port that was free a moment ago.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// A `cosim host` agent process; stopped with SIGTERM (and waited for) when dropped.
struct Agent {
    child: Option<Child>,
    name: String,
    id: String,
    endpoint: String,
    log: PathBuf,
}

/// Asserts that the coordinator's run `done` succeeded; if not, the message holds `what`,
/// its stderr and every agent's log.
fn assert_served(done: &Finished, what: &str, agents: &[&Agent]) {
    let logs: String = agents
        .iter()
        .map(|a| format!("\nagent {}:\n{}", a.name, a.log()))
        .collect();
    assert!(
        done.output.status.success(),
        "run `{what}` failed: {}{logs}",
        done.stderr()
    );
}

impl Agent {
    /// Starts agent `name` (run id `<test id>-<name>`) on a fresh loopback port, one
    /// worker of 4 lanes, with `extra` arguments and `env`.
    fn start(dir: &Path, test: &str, name: &str, extra: &[&str], env: &[(&str, &str)]) -> Self {
        let endpoint = format!("tcp/127.0.0.1:{}", free_port());
        Self::start_at(dir, test, name, &endpoint, extra, env)
    }

    fn start_at(
        dir: &Path,
        test: &str,
        name: &str,
        endpoint: &str,
        extra: &[&str],
        env: &[(&str, &str)],
    ) -> Self {
        let id = format!("{}-{name}", run_id(test));
        let host_name = format!("{}-{name}", run_id(test));
        let log = dir.join(format!("{name}.log"));
        // A fresh log: an agent started again under the same name must not be taken
        // for ready by its predecessor's lines.
        let stderr = std::fs::File::create(&log).expect("agent log");
        let mut cmd = Command::new(bin("cosim"));
        cmd.current_dir(dir)
            .args(["host", "--listen", endpoint, "--name", &host_name])
            .args(["--workers", "1", "--lanes", "4", "--run-id", &id])
            .args(extra)
            .env("IOX2_LOG_LEVEL", "Error")
            .envs(env.iter().copied())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(stderr);
        let child = cmd.spawn().expect("start cosim host");
        Self {
            child: Some(child),
            name: host_name,
            id,
            endpoint: endpoint.to_string(),
            log,
        }
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Waits (up to `deadline`) until the agent's log holds `needle`.
    fn await_log(&self, needle: &str, deadline: Duration) {
        let start = Instant::now();
        while !self.log().contains(needle) {
            assert!(
                start.elapsed() < deadline,
                "agent {} never logged `{needle}`; its log:\n{}",
                self.name,
                self.log()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn pid(&self) -> i32 {
        self.child.as_ref().map_or(0, |c| c.id() as i32)
    }

    /// SIGKILL, and reap it.
    fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// SIGTERM, and wait for a clean exit (SIGKILL after 30 s).
    fn stop(&mut self) {
        let Some(mut c) = self.child.take() else {
            return;
        };
        // SAFETY: kill(2) on the child we started.
        unsafe {
            libc::kill(c.id() as libc::pid_t, libc::SIGTERM);
        }
        let start = Instant::now();
        loop {
            if let Ok(Some(status)) = c.try_wait() {
                assert!(
                    status.success(),
                    "agent {} exited with {status}; its log:\n{}",
                    self.name,
                    self.log()
                );
                return;
            }
            if start.elapsed() > Duration::from_secs(30) {
                let _ = c.kill();
                let _ = c.wait();
                panic!("agent {} did not stop on SIGTERM", self.name);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Agent {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// The reference: the same study run on this machine alone (in-process).
fn local_reference(dir: &Path) -> (serde_json::Value, serde_json::Value, serde_json::Value) {
    let out = dir.join("local");
    let mut args = vec![
        "run",
        "--quiet",
        "--transport",
        "inproc",
        "--workers",
        "1",
        "--out",
    ];
    let out_s = out.to_string_lossy().to_string();
    args.push(&out_s);
    args.extend_from_slice(SMALL);
    let done = run_with_deadline(cosim(dir, &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let reference = deterministic_part(&out);
    assert_eq!(reference.0.as_array().map(|a| a.len()), Some(48));
    // The constraint splits the evaluations, so the hosts carry violations of both kinds.
    let violations: Vec<f64> = reference
        .0
        .as_array()
        .unwrap_or(&Vec::new())
        .iter()
        .filter_map(|e| e["violation"].as_f64())
        .collect();
    assert!(
        violations.iter().any(|&v| v > 0.0) && violations.contains(&0.0),
        "the constraint of data/constrained.toml must split the evaluations: {violations:?}"
    );
    reference
}

/// `cosim run` over the hosts at `endpoints` (no local worker), output in `dir/NAME`,
/// with `extra` flags.
fn remote_run(dir: &Path, name: &str, endpoints: &[&str], extra: &[&str]) -> Command {
    run_with_workers(dir, name, 0, endpoints, extra)
}

/// [`remote_run`] with `workers` local workers too.
fn run_with_workers(
    dir: &Path,
    name: &str,
    workers: usize,
    endpoints: &[&str],
    extra: &[&str],
) -> Command {
    let out = dir.join(name).to_string_lossy().to_string();
    let mut args: Vec<String> = ["run", "--host-timeout", "120000", "--out"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.push(out);
    args.push("--workers".into());
    args.push(workers.to_string());
    for e in endpoints {
        args.push("--connect".into());
        args.push(e.to_string());
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    args.extend(SMALL.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    cosim(dir, &refs)
}

/// `result.json`'s `run.hosts`.
fn hosts_report(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("result.json")).expect("result.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    v["run"]["hosts"].clone()
}

fn host_record<'a>(report: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    report["hosts"]
        .as_array()
        .and_then(|a| a.iter().find(|h| h["name"] == name))
        .unwrap_or_else(|| panic!("no record of host {name} in {report}"))
}

#[test]
fn a_run_over_two_hosts_gives_the_local_result_and_a_replayed_request_its_first_reply() {
    let dir = tempfile::tempdir().expect("tempdir");
    let reference = local_reference(dir.path());
    let mut a = Agent::start(dir.path(), "two-hosts", "a", &[], &[]);
    let mut b = Agent::start(dir.path(), "two-hosts", "b", &[], &[]);
    // The coordinator sends every batch twice, byte for byte (a replay), and fails
    // unless both replies are the same bytes' reading.
    let mut cmd = remote_run(dir.path(), "remote", &[&a.endpoint, &b.endpoint], &[]);
    cmd.env("COSIM_TEST_HOST_REPLAY", "1");
    let done = run_with_deadline(cmd, Duration::from_secs(240));
    assert_served(&done, "remote", &[&a, &b]);
    assert_eq!(deterministic_part(&dir.path().join("remote")), reference);
    let report = hosts_report(&dir.path().join("remote"));
    let episodes: u64 = report["hosts"]
        .as_array()
        .expect("hosts")
        .iter()
        .map(|h| h["particles"].as_u64().unwrap_or(0))
        .sum();
    assert_eq!(episodes, 48, "{report}");
    assert_eq!(report["local_particles"], 0, "{report}");
    assert!(
        done.stdout().contains("episodes: local 0 episodes"),
        "{}",
        done.stdout()
    );
    // Each replay was answered from the agent's kept replies, not run again.
    let batches: u64 = report["hosts"]
        .as_array()
        .expect("hosts")
        .iter()
        .map(|h| h["episodes"].as_u64().unwrap_or(0))
        .sum();
    let replays: usize = [&a, &b]
        .iter()
        .map(|x| x.log().matches("asked again, byte for byte").count())
        .sum();
    assert_eq!(
        replays as u64,
        batches,
        "{report}\n{}\n{}",
        a.log(),
        b.log()
    );
    a.stop();
    b.stop();
    for agent in [&a, &b] {
        assert_no_processes(&agent.id);
        assert_no_leftovers(&agent.id);
    }
}

#[test]
fn local_workers_and_a_host_serve_one_run_together() {
    let dir = tempfile::tempdir().expect("tempdir");
    let reference = local_reference(dir.path());
    let mut a = Agent::start(dir.path(), "mixed", "a", &[], &[]);
    let id = run_id("mixed-coordinator");
    let cmd = run_with_workers(
        dir.path(),
        "mixed",
        1,
        &[&a.endpoint],
        &["--run-id", &id, "--lanes", "3"],
    );
    let done = run_with_deadline(cmd, Duration::from_secs(240));
    assert_served(&done, "mixed", &[&a]);
    assert_eq!(deterministic_part(&dir.path().join("mixed")), reference);
    a.stop();
    assert_no_processes(&id);
    assert_no_leftovers(&id);
    assert_no_processes(&a.id);
    assert_no_leftovers(&a.id);
}

/// Agent `a` takes the first episode and never answers; agent `b` joins while `a`
/// holds it; `a` is killed with SIGKILL. The run's episodes, held one included, are run
/// on `b`, the result is the local one, and neither side leaves a process or a file.
#[test]
fn a_host_killed_mid_run_loses_nothing_and_a_host_that_joins_takes_over() {
    let dir = tempfile::tempdir().expect("tempdir");
    let reference = local_reference(dir.path());
    let mut a = Agent::start(
        dir.path(),
        "killed",
        "a",
        &[],
        &[("COSIM_TEST_HOST_FAULT", "stall")],
    );
    let b_endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let coordinator_id = run_id("killed-coordinator");
    let cmd = remote_run(
        dir.path(),
        "killed",
        &[&a.endpoint, &b_endpoint],
        &["--run-id", &coordinator_id],
    );
    let run = std::thread::spawn(move || run_with_deadline(cmd, Duration::from_secs(300)));
    a.await_log("test fault: holding the reply", Duration::from_secs(120));
    let mut b = Agent::start_at(dir.path(), "killed", "b", &b_endpoint, &[], &[]);
    let a_pid = a.pid();
    assert!(a_pid > 0);
    a.kill();
    let done = run.join().expect("run thread");
    assert_served(&done, "killed", &[&a, &b]);
    assert_eq!(deterministic_part(&dir.path().join("killed")), reference);
    let report = hosts_report(&dir.path().join("killed"));
    assert!(
        host_record(&report, &b.name)["particles"].as_u64() > Some(0),
        "{report}"
    );
    assert!(
        host_record(&report, &a.name)["left"].as_u64() >= Some(1),
        "{report}"
    );
    assert!(report["requeued"].as_u64() >= Some(1), "{report}");
    assert!(
        done.stderr().contains("goes back into the queue"),
        "{}",
        done.stderr()
    );
    b.stop();
    assert_no_processes(&b.id);
    assert_no_leftovers(&b.id);
    // The killed agent's plant and controller follow it out; its shared memory is
    // removed by the next agent started on the machine (as a crashed run's is by the
    // next run).
    assert_no_processes(&a.id);
    // The stale-run cleanup leaves alone a file younger than 2 s (a run being born has
    // its node counter before its first node); the killed agent's last process may have
    // touched it just now, so the next agent starts once that grace has passed.
    std::thread::sleep(Duration::from_secs(3));
    let mut again = Agent::start(dir.path(), "killed", "a", &[], &[]);
    again.await_log("serving on", Duration::from_secs(60));
    again.stop();
    assert_no_leftovers(&a.id);
    assert_no_processes(&coordinator_id);
    assert_no_leftovers(&coordinator_id);
}

#[test]
fn malformed_replies_are_refused_and_their_episodes_run_again() {
    let dir = tempfile::tempdir().expect("tempdir");
    let reference = local_reference(dir.path());
    for fault in ["truncate", "oversize", "other-run"] {
        let mut a = Agent::start(
            dir.path(),
            &format!("fault-{fault}"),
            "a",
            &[],
            &[("COSIM_TEST_HOST_FAULT", fault)],
        );
        let done = run_with_deadline(
            remote_run(dir.path(), fault, &[&a.endpoint], &[]),
            Duration::from_secs(240),
        );
        assert_served(&done, fault, &[&a]);
        assert_eq!(
            deterministic_part(&dir.path().join(fault)),
            reference,
            "{fault}"
        );
        let stderr = done.stderr();
        let said = match fault {
            "truncate" => "a malformed reply",
            "oversize" => "more than the",
            _ => "does not answer its request",
        };
        assert!(stderr.contains(said), "{fault}: {stderr}");
        assert!(
            stderr.contains("goes back into the queue"),
            "{fault}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{fault}: {stderr}");
        let report = hosts_report(&dir.path().join(fault));
        assert_eq!(report["requeued"], 1, "{fault}: {report}");
        a.stop();
        assert_no_processes(&a.id);
        assert_no_leftovers(&a.id);
    }
}

#[test]
fn a_host_of_another_version_is_refused_by_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut a = Agent::start(
        dir.path(),
        "version",
        "a",
        &[],
        &[("COSIM_TEST_HOST_VERSION", "0.0.0-other")],
    );
    let done = run_with_deadline(
        remote_run(dir.path(), "version", &[&a.endpoint], &[]),
        Duration::from_secs(240),
    );
    assert_eq!(done.output.status.code(), Some(2), "{}", done.stderr());
    let stderr = done.stderr();
    assert!(stderr.contains(&format!("host {}", a.name)), "{stderr}");
    assert!(stderr.contains("0.0.0-other"), "{stderr}");
    assert!(stderr.contains(env!("CARGO_PKG_VERSION")), "{stderr}");
    assert!(stderr.contains("same cosim version"), "{stderr}");
    a.stop();
    assert_no_processes(&a.id);
    assert_no_leftovers(&a.id);
}

#[test]
fn a_host_whose_plant_has_another_dof_is_refused_by_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plant = format!("{} plant --arm paper-6dof", bin("cosim").display());
    let mut a = Agent::start(dir.path(), "dof", "a", &["--plant-cmd", &plant], &[]);
    let done = run_with_deadline(
        remote_run(dir.path(), "dof", &[&a.endpoint], &[]),
        Duration::from_secs(240),
    );
    assert_eq!(done.output.status.code(), Some(2), "{}", done.stderr());
    let stderr = done.stderr();
    assert!(stderr.contains(&format!("host {}", a.name)), "{stderr}");
    assert!(stderr.contains("cannot serve the study"), "{stderr}");
    assert!(stderr.contains("6 joints"), "{stderr}");
    a.stop();
    assert_no_processes(&a.id);
    assert_no_leftovers(&a.id);
}

/// A CA, and a certificate and key it signs for 127.0.0.1, made with the openssl CLI.
fn make_certs(dir: &Path) -> [PathBuf; 5] {
    let openssl = |args: &[&str]| {
        let out = Command::new("openssl")
            .current_dir(dir)
            .args(args)
            .output()
            .expect("the openssl command (install openssl to run the TLS test)");
        assert!(
            out.status.success(),
            "openssl {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    openssl(&[
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-days",
        "2",
        "-subj",
        "/CN=cosim test CA",
        "-keyout",
        "ca.key",
        "-out",
        "ca.pem",
    ]);
    for who in ["host", "coordinator"] {
        openssl(&[
            "req",
            "-newkey",
            "rsa:2048",
            "-nodes",
            "-subj",
            &format!("/CN={who}"),
            "-keyout",
            &format!("{who}.key"),
            "-out",
            &format!("{who}.csr"),
        ]);
        std::fs::write(
            dir.join(format!("{who}.ext")),
            "subjectAltName=IP:127.0.0.1,DNS:localhost\n",
        )
        .expect("ext file");
        openssl(&[
            "x509",
            "-req",
            "-in",
            &format!("{who}.csr"),
            "-CA",
            "ca.pem",
            "-CAkey",
            "ca.key",
            "-CAcreateserial",
            "-days",
            "2",
            "-extfile",
            &format!("{who}.ext"),
            "-out",
            &format!("{who}.pem"),
        ]);
    }
    [
        dir.join("ca.pem"),
        dir.join("host.pem"),
        dir.join("host.key"),
        dir.join("coordinator.pem"),
        dir.join("coordinator.key"),
    ]
}

#[test]
fn a_run_over_mutual_tls_gives_the_local_result() {
    let dir = tempfile::tempdir().expect("tempdir");
    let reference = local_reference(dir.path());
    let [ca, host_cert, host_key, coord_cert, coord_key] = make_certs(dir.path());
    let host_config = dir.path().join("host.json5");
    std::fs::write(
        &host_config,
        format!(
            "{{ transport: {{ link: {{ tls: {{ root_ca_certificate: {:?}, listen_certificate: {:?}, listen_private_key: {:?}, enable_mtls: true }} }} }} }}\n",
            ca, host_cert, host_key
        ),
    )
    .expect("host config");
    let port = free_port();
    let endpoint = format!("tls/127.0.0.1:{port}");
    let coord_config = dir.path().join("hosts.json5");
    std::fs::write(
        &coord_config,
        format!(
            "{{ connect: {{ endpoints: [\"{endpoint}\"] }}, transport: {{ link: {{ tls: {{ root_ca_certificate: {:?}, connect_certificate: {:?}, connect_private_key: {:?}, enable_mtls: true }} }} }} }}\n",
            ca, coord_cert, coord_key
        ),
    )
    .expect("coordinator config");
    let host_config_s = host_config.to_string_lossy().to_string();
    let mut a = Agent::start_at(
        dir.path(),
        "tls",
        "a",
        &endpoint,
        &["--zenoh-config", &host_config_s],
        &[],
    );
    let coord_config_s = coord_config.to_string_lossy().to_string();
    let done = run_with_deadline(
        remote_run(dir.path(), "tls", &[], &["--hosts", &coord_config_s]),
        Duration::from_secs(240),
    );
    assert_served(&done, "tls", &[&a]);
    assert_eq!(deterministic_part(&dir.path().join("tls")), reference);
    let report = hosts_report(&dir.path().join("tls"));
    assert_eq!(host_record(&report, &a.name)["particles"], 48, "{report}");
    a.stop();
    assert_no_processes(&a.id);
    assert_no_leftovers(&a.id);
}

/// A client that is not a coordinator: a Zenoh session of its own to the agent, sending
/// whatever bytes it likes to the agent's queryable; each reply as JSON.
struct Hostile {
    session: zenoh::Session,
    key: String,
}

impl Hostile {
    fn connect(agent: &Agent) -> Self {
        use zenoh::Wait;
        let mut config = zenoh::Config::default();
        config
            .insert_json5("connect/endpoints", &format!("[\"{}\"]", agent.endpoint))
            .expect("the agent's endpoint");
        config
            .insert_json5("listen/endpoints", "[]")
            .expect("no listening");
        config
            .insert_json5("scouting/multicast/enabled", "false")
            .expect("no multicast scouting");
        let session = zenoh::open(config)
            .wait()
            .expect("a Zenoh session to the agent");
        Self {
            session,
            key: format!("cosim/host/{}/run", agent.name),
        }
    }

    /// Sends `payload`; the agent's reply, parsed (`None`: no reply within 60 s).
    fn ask(&self, payload: Vec<u8>) -> Option<serde_json::Value> {
        use zenoh::Wait;
        let replies = self
            .session
            .get(&self.key)
            .payload(payload)
            .timeout(Duration::from_secs(60))
            .wait()
            .ok()?;
        let reply = replies.recv_timeout(Duration::from_secs(61)).ok()??;
        let bytes = reply.result().ok()?.payload().to_bytes().into_owned();
        Some(serde_json::from_slice(&bytes).expect("the agent's reply is JSON"))
    }
}

#[test]
fn a_hostile_client_gets_refusals_in_words_and_the_agent_keeps_serving() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mut agent = Agent::start(dir.path(), "hostile", "h", &[], &[]);
    agent.await_log("serving on", Duration::from_secs(120));
    let client = Hostile::connect(&agent);
    let version = env!("CARGO_PKG_VERSION");
    // The agent's own hello, asked properly: it answers with its name.
    let hello = format!(r#"{{"kind":"hello","protocol":1,"version":"{version}"}}"#);
    let deadline = Instant::now() + Duration::from_secs(60);
    let answer = loop {
        if let Some(a) = client.ask(hello.clone().into_bytes()) {
            break a;
        }
        assert!(
            Instant::now() < deadline,
            "the agent never answered a hello"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    assert_eq!(answer["kind"], "hello", "{answer}");

    let batch = |digest: &str| {
        format!(
            r#"{{"kind":"batch","protocol":1,"version":"{version}","digest":"{digest}","run":"r","episode":1,"lanes":4,"n_params":3,"controller":1,"layout":0,"values":[1,2,3,1,2,3,1,2,3,1,2,3]}}"#
        )
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", hello.as_bytes()[..hello.len() / 2].to_vec(), "refused"),
        ("random bytes", (0..200u32).map(|i| (i * 37 % 251) as u8).collect(), "refused"),
        ("an unknown kind", br#"{"kind":"shell","cmd":"rm -rf /"}"#.to_vec(), "refused"),
        (
            "another version",
            br#"{"kind":"hello","protocol":1,"version":"0.0.1-evil"}"#.to_vec(),
            "refused",
        ),
        (
            "another protocol",
            format!(r#"{{"kind":"hello","protocol":99,"version":"{version}"}}"#).into_bytes(),
            "refused",
        ),
        ("an unknown field", hello.replace('}', r#","extra":1}"#).into_bytes(), "refused"),
        ("deep nesting", format!("{}{}", "[".repeat(100_000), "]".repeat(100_000)).into_bytes(), "refused"),
        ("oversized", vec![b' '; (64 << 20) + 1], "refused"),
        // Out of order: a batch before any study, and a batch of a study never loaded.
        ("a batch before its study", batch("0123456789abcdef").into_bytes(), "unknown-study"),
        (
            "a study that is not one",
            format!(r#"{{"kind":"study","protocol":1,"version":"{version}","digest":"x","setup":{{"study":{{}},"arm":{{}}}}}}"#)
                .into_bytes(),
            "refused",
        ),
    ];
    for (what, payload, kind) in cases {
        let reply = client
            .ask(payload)
            .unwrap_or_else(|| panic!("{what}: no reply; the agent's log:\n{}", agent.log()));
        assert_eq!(reply["kind"], kind, "{what}: {reply}");
        if kind == "refused" {
            let message = reply["message"].as_str().unwrap_or_default();
            assert!(
                message.len() > 10,
                "{what}: a refusal without a reason: {reply}"
            );
        }
    }
    // Still alive, and it still answers properly.
    let again = client
        .ask(hello.into_bytes())
        .expect("a reply to the last hello");
    assert_eq!(again["kind"], "hello", "{again}");
    // Every refusal counted and logged with its reason, and the peers connected (the
    // client among them, by its Zenoh id).
    agent.await_log("refused request 9 (", Duration::from_secs(10));
    let zid = {
        use zenoh::Wait;
        client.session.info().zid().wait().to_string()
    };
    assert!(
        agent
            .log()
            .contains(&format!("from one of the peers connected: {zid}")),
        "{zid}: {}",
        agent.log()
    );
    assert!(
        agent.log().contains("refused request 1 ("),
        "{}",
        agent.log()
    );
    agent.stop();
}

#[test]
fn a_robust_run_over_a_host_and_a_local_worker_gives_the_local_result() {
    // Each lane's variant crosses to the host as its index in the study's table, which
    // the agent draws from the study as the coordinator does: the same bits.
    let dir = tempfile::tempdir().expect("tempdir");
    let study: &[&str] = &[
        "--config",
        concat!(env!("CARGO_MANIFEST_DIR"), "/data/robust.toml"),
        "--preset",
        "single-joint",
        "--duration",
        "0.3",
        "--population",
        "8",
        "--iterations",
        "2",
    ];
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name).to_string_lossy().to_string();
        let mut args = vec!["run", "--quiet", "--host-timeout", "120000", "--out", &out];
        args.extend_from_slice(extra);
        args.extend_from_slice(study);
        run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(240))
    };
    let local = run("local", &["--transport", "inproc", "--workers", "1"]);
    assert!(local.output.status.success(), "{}", local.stderr());
    let mut a = Agent::start(dir.path(), "robust-host", "a", &[], &[]);
    let done = run("remote", &["--workers", "1", "--connect", &a.endpoint]);
    assert_served(&done, "remote", &[&a]);
    assert_eq!(
        deterministic_part(&dir.path().join("remote")),
        deterministic_part(&dir.path().join("local"))
    );
    let report = hosts_report(&dir.path().join("remote"));
    assert!(
        host_record(&report, &a.name)["particles"]
            .as_u64()
            .is_some_and(|p| p > 0),
        "the host ran nothing: {report}"
    );
    a.stop();
    assert_no_processes(&a.id);
    assert_no_leftovers(&a.id);
}

#[test]
fn twenty_simulated_hosts_two_of_which_die_serve_every_episode_exactly_once() {
    // `cosim bench hosts --simulate`: the real coordinator, one simulator process of 20
    // agents x 4 slots over Zenoh on loopback; 2 die holding 4 episodes each. Asserted:
    // counts and bits, never a time.
    let dir = tempfile::tempdir().expect("tempdir");
    let args = [
        "bench",
        "hosts",
        "--simulate",
        "--json",
        "--hosts",
        "20",
        "--slots",
        "4",
        "--episode-ms",
        "60",
        "--deaths",
        "2",
        "--slow",
        "0.2",
        "--seed",
        "5",
    ];
    let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let r: serde_json::Value =
        serde_json::from_slice(&done.output.stdout).expect("one JSON object");
    assert_eq!(r["episodes"], 240, "{r}");
    assert_eq!(r["exactly_once"], true, "{r}");
    assert_eq!(r["identical"], true, "{r}");
    assert_eq!(
        (r["lost"].as_u64(), r["duplicated"].as_u64()),
        (Some(0), Some(0))
    );
    let deaths = r["deaths"].as_array().expect("deaths");
    assert_eq!(deaths.len(), 2, "{r}");
    assert!(deaths.iter().all(|d| d["noticed_ms"].is_number()), "{r}");
    // Each dead host held the episode that killed it and up to 3 more.
    assert!(
        r["requeued"].as_u64().is_some_and(|n| (2..=8).contains(&n)),
        "{r}"
    );
}

/// The TCP ports process `pid` listens on, with their addresses (`/proc/PID/fd` sockets
/// matched with the LISTEN rows of `/proc/net/tcp` and `tcp6`).
fn listening(pid: u32) -> Vec<String> {
    let inodes: Vec<String> = std::fs::read_dir(format!("/proc/{pid}/fd"))
        .map(|d| {
            d.filter_map(|e| std::fs::read_link(e.ok()?.path()).ok())
                .filter_map(|l| {
                    let l = l.to_string_lossy().into_owned();
                    l.strip_prefix("socket:[")?
                        .strip_suffix(']')
                        .map(str::to_owned)
                })
                .collect()
        })
        .unwrap_or_default();
    let mut out = Vec::new();
    for table in ["/proc/net/tcp", "/proc/net/tcp6"] {
        let text = std::fs::read_to_string(table).unwrap_or_default();
        for row in text.lines().skip(1) {
            let f: Vec<&str> = row.split_whitespace().collect();
            // local address, state 0A (LISTEN), inode
            if f.len() > 9 && f[3] == "0A" && inodes.iter().any(|i| i == f[9]) {
                out.push(f[1].to_string());
            }
        }
    }
    out
}

#[test]
fn an_agent_listens_only_where_it_is_told_and_refuses_to_start_unauthenticated_on_demand() {
    // Zenoh's default would add a listener on every interface at a random port; the agent
    // listens on its --listen endpoints alone (127.0.0.1 is 0100007F in /proc/net/tcp).
    let dir = tempfile::tempdir().expect("tempdir");
    let mut a = Agent::start(dir.path(), "listen-only", "a", &[], &[]);
    a.await_log("serving on", Duration::from_secs(60));
    let port = a
        .endpoint
        .rsplit(':')
        .next()
        .unwrap()
        .parse::<u16>()
        .unwrap();
    let sockets = listening(a.pid() as u32);
    assert_eq!(sockets, vec![format!("0100007F:{port:04X}")], "{sockets:?}");
    a.stop();
    // --require-auth without mutual TLS or user and password: refused before listening.
    let done = run_with_deadline(
        cosim(
            dir.path(),
            &["host", "--require-auth", "--name", "unauthenticated"],
        ),
        Duration::from_secs(30),
    );
    assert!(!done.output.status.success());
    assert!(
        done.stderr().contains(
            "--require-auth: its Zenoh config enables neither mutual TLS nor user and password"
        ),
        "{}",
        done.stderr()
    );
}

#[test]
fn the_slurm_script_starts_an_agent_per_node_and_a_coordinator_that_gives_the_local_result() {
    // examples/slurm/cosim.sbatch under stand-ins for Slurm's commands (one node,
    // `localhost`, at 127.0.0.1): its agent, started by `srun` with --require-auth over
    // mutual TLS, and its coordinator, connected by the config it writes, run the study.
    let dir = tempfile::tempdir().expect("tempdir");
    let reference = local_reference(dir.path());
    make_certs(dir.path());
    for ext in ["pem", "key"] {
        std::fs::copy(
            dir.path().join(format!("host.{ext}")),
            dir.path().join(format!("localhost.{ext}")),
        )
        .expect("node certificate");
    }
    let stubs = dir.path().join("stubs");
    std::fs::create_dir_all(&stubs).expect("stubs");
    for (name, body) in [
        ("scontrol", "echo localhost"),
        ("hostname", "echo localhost"),
        ("getent", "echo \"127.0.0.1 $2\""),
        // srun: drop its options, run the task here, once.
        (
            "srun",
            "while [ \"${1#--}\" != \"$1\" ]; do shift; done\nexec \"$@\"",
        ),
    ] {
        let path = stubs.join(name);
        std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).expect("stub");
        std::process::Command::new("chmod")
            .args(["+x", path.to_str().unwrap()])
            .status()
            .expect("chmod");
    }
    let port = free_port().to_string();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/slurm/cosim.sbatch"
    );
    let path = format!(
        "{}:{}",
        stubs.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut cmd = Command::new("bash");
    cmd.current_dir(dir.path())
        .arg(script)
        .arg("--quiet")
        .args(SMALL)
        .env("PATH", path)
        .env("SLURM_JOB_NODELIST", "localhost")
        .env("SLURM_JOB_ID", "1")
        .env("COSIM", bin("cosim"))
        .env("COSIM_PORT", &port)
        .env("COSIM_OUT", dir.path().join("slurm"))
        .env("IOX2_LOG_LEVEL", "Error");
    let done = run_with_deadline(cmd, Duration::from_secs(240));
    assert!(
        done.output.status.success(),
        "{}\n{}",
        done.stdout(),
        done.stderr()
    );
    assert_eq!(deterministic_part(&dir.path().join("slurm")), reference);
    // The agent went with the job.
    let endpoint = format!("tls/127.0.0.1:{port}");
    let start = Instant::now();
    while !cosim_tests::processes_mentioning(&endpoint).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the agent outlived the job"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn a_short_soak_with_kills_of_every_process_loses_nothing_and_leaves_nothing() {
    // `cosim soak`: the same study again and again through a local worker and an agent
    // while plants, controllers, the agent and the coordinator are killed; each run's
    // result must be the fault-free run's. Asserted: counts, never a time.
    let dir = tempfile::tempdir().expect("tempdir");
    let runs = dir.path().join("soak");
    let runs_s = runs.to_string_lossy().to_string();
    let args = [
        "soak",
        "--duration",
        "25s",
        "--kill-every",
        "0.7",
        "--seed",
        "2",
        "--dir",
        &runs_s,
        "--json",
    ];
    let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(240));
    let r: serde_json::Value = serde_json::from_slice(&done.output.stdout)
        .unwrap_or_else(|_| panic!("one JSON object; stderr:\n{}", done.stderr()));
    assert!(done.output.status.success(), "{r}\n{}", done.stderr());
    let n = |k: &str| r[k].as_u64().unwrap_or(u64::MAX);
    assert!(n("runs") > 0, "{r}");
    assert_eq!(n("identical"), n("runs"), "{r}");
    assert_eq!((n("differing"), n("failed")), (0, 0), "{r}");
    assert_eq!((n("leftover_shm"), n("leftover_processes")), (0, 0), "{r}");
    let kills = &r["kills"];
    let total: u64 = ["local_workers", "agent_workers", "agents", "coordinators"]
        .iter()
        .map(|k| kills[k].as_u64().unwrap_or(0))
        .sum();
    assert!(total >= 10, "too few kills for the test to test much: {r}");
}

/// The words after `after` in `message`, up to the next `until`.
fn between<'a>(message: &'a str, after: &str, until: char) -> &'a str {
    message
        .split_once(after)
        .map_or("", |(_, rest)| rest.split(until).next().unwrap_or(""))
}

#[test]
fn a_hostile_client_with_real_studies_gets_huge_ones_refused_and_replays_answered_not_rerun() {
    // The client learns what it needs from the agent's refusals (the digest, the
    // parameter count and codes), as an attacker could: none of it is a secret.
    let dir = tempfile::tempdir().expect("a temporary directory");
    let cfg = dir.path().join("cfg");
    let cfg_s = cfg.to_string_lossy().to_string();
    let args = [
        "run",
        "--quiet",
        "--transport",
        "inproc",
        "--workers",
        "1",
        "--preset",
        "single-joint",
        "--duration",
        "0.05",
        "--population",
        "4",
        "--iterations",
        "1",
        "--out",
        &cfg_s,
    ];
    let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cfg.join("result.json")).expect("result"))
            .expect("json");
    let study = result["config"]["study"].clone();
    assert!(study.is_object(), "{result}");
    let arm = serde_json::to_value(cosim_model::model::ArmModel::single_joint()).expect("arm");

    let mut agent = Agent::start(dir.path(), "hostile-studies", "h", &[], &[]);
    agent.await_log("serving on", Duration::from_secs(120));
    let client = Hostile::connect(&agent);
    let version = env!("CARGO_PKG_VERSION");
    let ask = |v: serde_json::Value| -> serde_json::Value {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            if let Some(a) = client.ask(v.to_string().into_bytes()) {
                return a;
            }
            assert!(Instant::now() < deadline, "no reply; log:\n{}", agent.log());
            std::thread::sleep(Duration::from_millis(200));
        }
    };
    // A study sent with a wrong digest is refused, and the refusal names the right one.
    let load = |study: &serde_json::Value| -> serde_json::Value {
        let msg = |digest: &str| {
            serde_json::json!({"kind": "study", "protocol": 1, "version": version,
                "digest": digest, "setup": {"study": study, "arm": arm}})
        };
        let first = ask(msg("0"));
        let message = first["message"].as_str().unwrap_or_default().to_string();
        let digest = between(&message, "its digest is ", ',');
        assert_eq!(digest.len(), 16, "{first}");
        ask(msg(digest))
    };
    // 10^9 steps: refused before a worker starts.
    let mut huge = study.clone();
    huge["duration"] = serde_json::json!(1e6);
    let refused = load(&huge);
    assert_eq!(refused["kind"], "refused", "{refused}");
    assert!(
        refused["message"]
            .as_str()
            .unwrap_or_default()
            .contains("10^7 steps"),
        "{refused}"
    );
    assert_no_processes(&agent.id);
    // The real study loads.
    let loaded = load(&study);
    assert_eq!(loaded["kind"], "loaded", "{loaded}");
    let digest = loaded["digest"].as_str().expect("digest").to_string();
    let batch = |episode: u64, lanes: u64, n: u64, codes: (u64, u64), value: f64| {
        serde_json::json!({"kind": "batch", "protocol": 1, "version": version,
            "digest": digest, "run": "hostile", "episode": episode, "lanes": lanes,
            "n_params": n, "controller": codes.0, "layout": codes.1,
            "values": vec![value; (lanes * n) as usize]})
    };
    // Its parameter count and codes, from the refusal of a wrong guess.
    let guess = ask(batch(1, 1, 1, (9, 9), 1.0));
    let message = guess["message"].as_str().unwrap_or_default().to_string();
    let tail = between(&message, "the study ", '\0');
    let (n, codes) = tail.split_once(" of ").expect("n of a/b");
    let n: u64 = n.parse().expect("a count");
    let (a, b) = codes.trim().split_once('/').expect("codes");
    let codes = (a.parse().expect("code"), b.trim().parse().expect("code"));
    // Oversized claims are refused before anything is allocated or run.
    for (what, v) in [
        ("10^6 lanes", batch(2, 1_000_000, n, codes, 1.0)),
        ("fewer values than claimed", {
            let mut v = batch(2, 2, n, codes, 1.0);
            v["values"] = serde_json::json!([1.0]);
            v
        }),
    ] {
        let r = ask(v);
        assert_eq!(r["kind"], "refused", "{what}: {r}");
    }
    // Out of order (7, then 3), then 7 replayed byte for byte: the same reply, not rerun.
    let seven = batch(7, 2, n, codes, 2.0);
    let three = batch(3, 2, n, codes, 3.0);
    let r7 = ask(seven.clone());
    let r3 = ask(three);
    assert_eq!(
        (r7["kind"].as_str(), r3["kind"].as_str()),
        (Some("done"), Some("done")),
        "{r7}\n{r3}"
    );
    assert_eq!(
        (r7["episode"].as_u64(), r3["episode"].as_u64()),
        (Some(7), Some(3))
    );
    let again = ask(seven);
    assert_eq!(again, r7, "a replay must get the first reply");
    agent.await_log("asked again, byte for byte", Duration::from_secs(10));
    agent.stop();
    assert_no_processes(&agent.id);
    assert_no_leftovers(&agent.id);
}

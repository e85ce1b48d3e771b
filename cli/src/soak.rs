//! `cosim soak`: the same small study run again and again for a given time, through a
//! coordinator with a local worker and a `cosim host` agent, while seeded kills land on
//! everything that can die: the coordinator's plants and controllers, the agent's, the
//! agent itself (started again on its port) and the coordinator (resumed from its
//! checkpoint with `cosim run --resume`). Every finished run's result is compared with a
//! fault-free in-process run's, and between runs the agent's memory and descriptors, this
//! process's, the shared-memory files and the processes left are sampled, listed
//! directly from `/proc` and `/dev/shm`, to show whether they stay flat.

use anyhow::Context;
use clap::Args;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// `cosim soak` arguments.
#[derive(Debug, Clone, Args)]
pub struct SoakArgs {
    /// How long to soak: seconds, or with a unit (`90s`, `30m`, `2h`).
    #[arg(long, default_value = "30m", value_parser = parse_span)]
    pub duration: Duration,
    /// Mean gap between two kills, in seconds (each gap is drawn from 0.5 to 1.5 times it).
    #[arg(long, default_value_t = 2.0, value_parser = crate::args::positive)]
    pub kill_every: f64,
    /// Seed of the kill moments and their victims (the study's seed is fixed).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Keep the runs in this directory (default: a temporary one, removed at the end).
    #[arg(long, value_name = "DIR")]
    pub dir: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `30m`, `90s`, `2h` or plain seconds, more than zero and at most a week.
fn parse_span(s: &str) -> Result<Duration, String> {
    let t = s.trim();
    let (number, unit) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&t[..i], c),
        _ => (t, 's'),
    };
    let scale = match unit {
        's' => 1.0,
        'm' => 60.0,
        'h' => 3600.0,
        _ => return Err(format!("{s:?}: give seconds, or a number with s, m or h")),
    };
    let v: f64 = number
        .parse()
        .map_err(|_| format!("{s:?}: give seconds, or a number with s, m or h"))?;
    let secs = v * scale;
    if !(secs.is_finite() && secs > 0.0 && secs <= 7.0 * 86_400.0) {
        return Err(format!(
            "{s:?}: a soak lasts more than 0 s and at most a week"
        ));
    }
    Ok(Duration::from_secs_f64(secs))
}

/// What can be killed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Victim {
    /// A plant or controller process of the coordinator's local worker.
    LocalWorker,
    /// A plant or controller process of the agent's worker.
    AgentWorker,
    /// The `cosim host` agent (started again at once, on its port).
    Agent,
    /// The coordinator (`cosim run`), resumed from its checkpoint.
    Coordinator,
}

/// Kills by victim.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Kills {
    /// Plants and controllers of the coordinator's local worker.
    pub local_workers: u64,
    /// Plants and controllers of the agent.
    pub agent_workers: u64,
    /// The agent itself.
    pub agents: u64,
    /// The coordinator.
    pub coordinators: u64,
}

/// One sample, taken between two runs.
#[derive(Debug, Clone, Serialize)]
pub struct Sample {
    /// Seconds since the soak began.
    pub at_s: f64,
    /// Runs finished so far.
    pub runs: u64,
    /// The agent's process id.
    pub agent_pid: u32,
    /// The agent's resident memory (kB).
    pub agent_rss_kb: u64,
    /// The agent's open file descriptors.
    pub agent_fds: u64,
    /// This process's resident memory (kB).
    pub soak_rss_kb: u64,
    /// This process's open file descriptors.
    pub soak_fds: u64,
    /// Files of this soak's runs in /dev/shm and iceoryx2's directory.
    pub shm_files: u64,
    /// Processes of this soak's runs alive, the agent's own workers included.
    pub processes: u64,
}

/// What `cosim soak` found.
#[derive(Debug, Clone, Serialize)]
pub struct SoakReport {
    /// Seconds soaked.
    pub seconds: f64,
    /// Runs that finished.
    pub runs: u64,
    /// Finished runs whose result is the fault-free run's, bit for bit.
    pub identical: u64,
    /// Finished runs whose result differs.
    pub differing: u64,
    /// Runs that failed without a kill of their coordinator to explain it.
    pub failed: u64,
    /// Coordinators resumed after a kill.
    pub resumes: u64,
    /// Kills made.
    pub kills: Kills,
    /// Between-run samples.
    pub samples: Vec<Sample>,
    /// Files of the soak's runs left once everything stopped.
    pub leftover_shm: u64,
    /// Processes of the soak's runs left once everything stopped.
    pub leftover_processes: u64,
    /// The last failures' messages (at most 5).
    pub errors: Vec<String>,
    /// Where the runs and their logs are (removed at the end of a clean soak, unless
    /// `--dir` named it).
    pub dir: PathBuf,
}

/// The study every run runs: the quick preset (6-DOF arm, fuzzy PID), short.
const STUDY: &[&str] = &[
    "--preset",
    "quick",
    "--duration",
    "0.2",
    "--population",
    "8",
    "--iterations",
    "4",
    "--seed",
    "3",
];

/// The program itself, to start `cosim run` and `cosim host`.
fn cosim(exe: &Path) -> Command {
    let mut c = Command::new(exe);
    c.env("IOX2_LOG_LEVEL", "Error")
        .stdin(Stdio::null())
        .stdout(Stdio::null());
    c
}

/// A free loopback port.
fn free_port() -> anyhow::Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("binding a loopback port")?;
    Ok(l.local_addr()?.port())
}

/// The agent, as a child.
struct AgentProc {
    child: Child,
    endpoint: String,
    run_id: String,
    log: PathBuf,
}

impl AgentProc {
    fn start(exe: &Path, endpoint: &str, run_id: &str, log: &Path) -> anyhow::Result<Self> {
        let err = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
            .with_context(|| format!("opening {}", log.display()))?;
        let child = cosim(exe)
            .args([
                "host",
                "--listen",
                endpoint,
                "--name",
                "soak",
                "--workers",
                "1",
                "--lanes",
                "4",
                "--run-id",
                run_id,
            ])
            .stderr(err)
            .spawn()
            .context("starting cosim host")?;
        Ok(Self {
            child,
            endpoint: endpoint.to_string(),
            run_id: run_id.to_string(),
            log: log.to_path_buf(),
        })
    }

    /// SIGKILL, reaped.
    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Processes whose `COSIM_RUN` starts with `prefix`: (pid, run id, role: the first
/// argument, `plant`, `controller` or `host`...). This process is left out.
fn processes(prefix: &str) -> Vec<(u32, String, String)> {
    let me = std::process::id();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    let key = format!("{}=", cosim_bus::ENV_RUN);
    entries
        .flatten()
        .filter_map(|e| e.file_name().to_string_lossy().parse::<u32>().ok())
        .filter(|&pid| pid != me)
        .filter_map(|pid| {
            let env = std::fs::read(format!("/proc/{pid}/environ")).ok()?;
            let run = env
                .split(|&b| b == 0)
                .filter_map(|v| std::str::from_utf8(v).ok())
                .find_map(|v| v.strip_prefix(&key))?
                .to_string();
            if !run.starts_with(prefix) {
                return None;
            }
            let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
            let role = cmd
                .split(|&b| b == 0)
                .nth(1)
                .map(|r| String::from_utf8_lossy(r).into_owned())
                .unwrap_or_default();
            Some((pid, run, role))
        })
        .collect()
}

/// A field of `/proc/PID/status` in kB (`VmRSS`), 0 if gone.
fn rss_kb(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmRSS:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        })
        .unwrap_or(0)
}

/// Open descriptors of `pid`, 0 if gone.
fn fds(pid: u32) -> u64 {
    std::fs::read_dir(format!("/proc/{pid}/fd")).map_or(0, |d| d.count() as u64)
}

/// Files whose name carries one of `prefixes` under `dir`, recursively.
pub(crate) fn files_with(dir: &Path, prefixes: &[String]) -> u64 {
    let mut paths = Vec::new();
    paths_with(dir, prefixes, &mut paths);
    paths.len() as u64
}

/// The files under `dir` whose names contain one of `prefixes`, into `out`.
fn paths_with(dir: &Path, prefixes: &[String], out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            paths_with(&path, prefixes, out);
        } else {
            let name = e.file_name().to_string_lossy().into_owned();
            if prefixes.iter().any(|p| name.contains(p.as_str())) {
                out.push(path);
            }
        }
    }
}

/// The files of the runs whose ids start with `prefix` (every run of the soak) in
/// /dev/shm and iceoryx2's directory.
fn shm_files(prefix: &str) -> u64 {
    shm_file_names(prefix).len() as u64
}

/// The paths of [`shm_files`]'s files.
fn shm_file_names(prefix: &str) -> Vec<PathBuf> {
    let needle = [format!("cosim_{prefix}-")];
    let mut out = Vec::new();
    paths_with(Path::new("/dev/shm"), &needle, &mut out);
    if let Ok(ns) = cosim_bus::RunNamespace::new(&format!("{prefix}-a")) {
        paths_with(&ns.root_dir(), &needle, &mut out);
    }
    out
}

/// The deterministic part of a run's `result.json`: evaluations, best and front.
fn result_of(dir: &Path) -> anyhow::Result<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("result.json"))
        .with_context(|| format!("reading {}/result.json", dir.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text)?;
    Ok(serde_json::json!([v["evaluations"], v["best"], v["front"]]))
}

/// The last lines of a file, for an error message.
fn tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(4)..].join(" | ")
}

/// Runs the soak and returns its report.
pub fn soak(args: &SoakArgs) -> anyhow::Result<SoakReport> {
    if !cfg!(feature = "hosts") {
        anyhow::bail!(cosim_optimizer::coordinator::remote::HOSTS_FEATURE_MISSING);
    }
    let exe = std::env::current_exe().context("finding the cosim executable")?;
    let tag = cosim_bus::RunNamespace::generate().run_id().to_string();
    let dir = match &args.dir {
        Some(d) => d.clone(),
        None => std::env::temp_dir().join(format!("cosim-soak-{tag}")),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let prefix = format!("soak{}", &tag[..tag.len().min(8)]);
    // The fault-free reference.
    let reference_dir = dir.join("reference");
    let status = cosim(&exe)
        .args(["run", "--quiet", "--transport", "inproc", "--workers", "1"])
        .arg("--out")
        .arg(&reference_dir)
        .args(STUDY)
        .stderr(Stdio::null())
        .status()
        .context("running the fault-free reference")?;
    if !status.success() {
        anyhow::bail!("the fault-free in-process reference run failed");
    }
    let reference = result_of(&reference_dir)?;

    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let agent_id = format!("{prefix}-a");
    let agent_log = dir.join("agent.log");
    let mut agent = AgentProc::start(&exe, &endpoint, &agent_id, &agent_log)?;
    let mut report = SoakReport {
        seconds: 0.0,
        runs: 0,
        identical: 0,
        differing: 0,
        failed: 0,
        resumes: 0,
        kills: Kills::default(),
        samples: Vec::new(),
        leftover_shm: 0,
        leftover_processes: 0,
        errors: Vec::new(),
        dir: dir.clone(),
    };
    let gap = |rng: &mut ChaCha8Rng| {
        Duration::from_secs_f64(args.kill_every * rng.random_range(0.5..1.5))
    };
    let mut next_kill = Instant::now() + gap(&mut rng);
    let mut round = 0u64;
    while started.elapsed() < args.duration
        && !cosim_optimizer::coordinator::interrupt::interrupted()
    {
        round += 1;
        let out = dir.join(format!("run-{round}"));
        let _ = std::fs::remove_dir_all(&out);
        let mut attempt = 0u32;
        let mut resume = false;
        let finished = loop {
            attempt += 1;
            let id = format!("{prefix}-c{round}-{attempt}");
            let log = dir.join(format!("run-{round}-{attempt}.log"));
            let err = std::fs::File::create(&log)?;
            let mut cmd = cosim(&exe);
            cmd.arg("run").arg("--quiet");
            if resume {
                cmd.arg("--resume").arg(&out);
            } else {
                cmd.arg("--out").arg(&out).args(STUDY);
            }
            cmd.args([
                "--workers",
                "1",
                "--lanes",
                "4",
                "--connect",
                &agent.endpoint,
                "--host-timeout",
                "60000",
                "--run-id",
                &id,
            ]);
            let mut child = cmd.stderr(err).spawn().context("starting cosim run")?;
            let killed = loop {
                if let Some(status) = child.try_wait()? {
                    break Err(status);
                }
                if cosim_optimizer::coordinator::interrupt::interrupted() {
                    let _ = child.kill();
                    let _ = child.wait();
                    break Ok(false);
                }
                if Instant::now() >= next_kill {
                    next_kill = Instant::now() + gap(&mut rng);
                    let victim = match rng.random_range(0..20) {
                        0..=6 => Victim::LocalWorker,
                        7..=13 => Victim::AgentWorker,
                        14..=16 => Victim::Agent,
                        _ => Victim::Coordinator,
                    };
                    match victim {
                        Victim::Coordinator => {
                            let _ = child.kill();
                            let _ = child.wait();
                            report.kills.coordinators += 1;
                            break Ok(true);
                        }
                        Victim::Agent => {
                            agent.kill();
                            report.kills.agents += 1;
                            agent =
                                AgentProc::start(&exe, &agent.endpoint, &agent.run_id, &agent.log)?;
                        }
                        Victim::LocalWorker | Victim::AgentWorker => {
                            let agent_run = format!("{agent_id}-");
                            let pick: Vec<u32> = processes(&prefix)
                                .into_iter()
                                .filter(|(_, run, role)| {
                                    let of = if victim == Victim::LocalWorker {
                                        *run == id
                                    } else {
                                        *run == agent_id || run.starts_with(&agent_run)
                                    };
                                    of && (role == "plant" || role == "controller")
                                })
                                .map(|(pid, ..)| pid)
                                .collect();
                            if !pick.is_empty() {
                                let pid = pick[rng.random_range(0..pick.len())];
                                // SAFETY: kill(2) on a worker process of this soak's runs.
                                if unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) } == 0 {
                                    if victim == Victim::LocalWorker {
                                        report.kills.local_workers += 1;
                                    } else {
                                        report.kills.agent_workers += 1;
                                    }
                                }
                            }
                        }
                    }
                }
                std::thread::sleep(Duration::from_millis(20));
            };
            match killed {
                Ok(true) => {
                    // Resumed from its checkpoint, or begun again if it had none yet; a
                    // run killed once its result was written is finished.
                    if out.join("checkpoint").join("run.json").is_file() {
                        resume = true;
                        report.resumes += 1;
                    } else if out.join("result.json").is_file() {
                        break Some(true);
                    } else {
                        resume = false;
                        let _ = std::fs::remove_dir_all(&out);
                    }
                }
                Ok(false) => break None,
                Err(status) if status.success() => break Some(true),
                Err(_) => {
                    report.failed += 1;
                    if report.errors.len() < 5 {
                        report.errors.push(format!("run {round}: {}", tail(&log)));
                    }
                    break Some(false);
                }
            }
        };
        if finished == Some(true) {
            report.runs += 1;
            let same = matches!(result_of(&out), Ok(r) if r == reference);
            if same {
                report.identical += 1;
            } else {
                report.differing += 1;
            }
            // A clean run's files go (a long soak would pile them up), unless kept.
            if args.dir.is_none() && same {
                let _ = std::fs::remove_dir_all(&out);
                for a in 1..=attempt {
                    let _ = std::fs::remove_file(dir.join(format!("run-{round}-{a}.log")));
                }
            }
        }
        let me = std::process::id();
        let agent_pid = agent.child.id();
        report.samples.push(Sample {
            at_s: started.elapsed().as_secs_f64(),
            runs: report.runs,
            agent_pid,
            agent_rss_kb: rss_kb(agent_pid),
            agent_fds: fds(agent_pid),
            soak_rss_kb: rss_kb(me),
            soak_fds: fds(me),
            shm_files: shm_files(&prefix),
            processes: processes(&prefix).len() as u64,
        });
    }
    // Stop the agent as a user would (SIGTERM), then look at what is left.
    // SAFETY: kill(2) on the agent this soak started.
    unsafe {
        libc::kill(agent.child.id() as libc::pid_t, libc::SIGTERM);
    }
    let deadline = Instant::now() + Duration::from_secs(30);
    while agent.child.try_wait()?.is_none() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    agent.kill();
    // Killed coordinators' files are removed by the next run's start; the last run's
    // workers exit once their coordinator is gone: give them a moment, then let a
    // cleanup pass remove what dead runs left, as the next run on this machine would.
    let deadline = Instant::now() + Duration::from_secs(10);
    while !processes(&prefix).is_empty() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    // A file a killed process left half-made is taken for an orphan only once it is a
    // couple of seconds old (the cleanup spares younger ones, which may be a run being
    // born): retry the cleanup for a little longer than that.
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        cosim_bus::shm::cleanup_stale_runs();
        if shm_files(&prefix) == 0 || Instant::now() >= deadline {
            break;
        }
        std::thread::sleep(Duration::from_millis(250));
    }
    report.leftover_processes = processes(&prefix).len() as u64;
    report.leftover_shm = shm_files(&prefix);
    if report.leftover_shm > 0 {
        let names: Vec<String> = shm_file_names(&prefix)
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        report
            .errors
            .push(format!("left in shared memory: {}", names.join(", ")));
    }
    report.seconds = started.elapsed().as_secs_f64();
    if args.dir.is_none() && report.differing == 0 && report.failed == 0 {
        let _ = std::fs::remove_dir_all(&dir);
    }
    Ok(report)
}

/// A sampled quantity: its first value, its value a quarter of the way in (after the
/// warm-up: the first study loaded, the kept replies filled), its last and its largest.
fn flat(samples: &[Sample], f: impl Fn(&Sample) -> u64) -> [u64; 4] {
    let values: Vec<u64> = samples.iter().map(f).collect();
    [
        values.first().copied().unwrap_or(0),
        values.get(values.len() / 4).copied().unwrap_or(0),
        values.last().copied().unwrap_or(0),
        values.iter().copied().max().unwrap_or(0),
    ]
}

/// The samples of the agent process that served the most runs.
fn longest_agent(samples: &[Sample]) -> Vec<Sample> {
    let mut best: Vec<Sample> = Vec::new();
    let mut i = 0;
    while i < samples.len() {
        let pid = samples[i].agent_pid;
        let run: Vec<Sample> = samples[i..]
            .iter()
            .take_while(|s| s.agent_pid == pid)
            .cloned()
            .collect();
        i += run.len();
        if run.len() > best.len() {
            best = run;
        }
    }
    best
}

/// `cosim soak`.
pub fn run(args: SoakArgs) -> anyhow::Result<()> {
    cosim_optimizer::coordinator::interrupt::install_handler();
    let r = soak(&args)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        let k = &r.kills;
        println!(
            "cosim soak: {:.0} s, {} runs finished ({} identical to the fault-free run, {} differing, {} failed), {} resumed",
            r.seconds, r.runs, r.identical, r.differing, r.failed, r.resumes
        );
        println!(
            "  kills: {} local plants/controllers, {} agent plants/controllers, {} agents, {} coordinators",
            k.local_workers, k.agent_workers, k.agents, k.coordinators
        );
        let agent = longest_agent(&r.samples);
        let line = |what: &str, [first, warm, last, max]: [u64; 4], unit: &str| {
            println!(
                "  {what:<34} first {first}{unit}, after a quarter {warm}{unit}, last {last}{unit}, max {max}{unit}"
            );
        };
        println!(
            "  the longest-lived agent served {} runs:",
            agent.last().map_or(0, |s| s.runs) - agent.first().map_or(0, |s| s.runs) + 1
        );
        line(
            "  its resident memory",
            flat(&agent, |s| s.agent_rss_kb),
            " kB",
        );
        line("  its file descriptors", flat(&agent, |s| s.agent_fds), "");
        line(
            "this process's resident memory",
            flat(&r.samples, |s| s.soak_rss_kb),
            " kB",
        );
        line(
            "this process's file descriptors",
            flat(&r.samples, |s| s.soak_fds),
            "",
        );
        line(
            "shared-memory files between runs",
            flat(&r.samples, |s| s.shm_files),
            "",
        );
        line(
            "processes between runs",
            flat(&r.samples, |s| s.processes),
            "",
        );
        println!(
            "  left at the end: {} shared-memory files, {} processes",
            r.leftover_shm, r.leftover_processes
        );
        for e in &r.errors {
            println!("  error: {e}");
        }
        if r.dir.exists() {
            println!("  runs and logs: {}", r.dir.display());
        }
    }
    if r.differing > 0 || r.failed > 0 || r.leftover_shm > 0 || r.leftover_processes > 0 {
        anyhow::bail!("the soak changed or lost a run, or left something behind (see above)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_span_is_seconds_or_a_number_with_a_unit() {
        assert_eq!(parse_span("90"), Ok(Duration::from_secs(90)));
        assert_eq!(parse_span("90s"), Ok(Duration::from_secs(90)));
        assert_eq!(parse_span("30m"), Ok(Duration::from_secs(1800)));
        assert_eq!(parse_span("2h"), Ok(Duration::from_secs(7200)));
        for bad in ["", "m", "-1m", "0", "1d", "nan", "9999h"] {
            assert!(parse_span(bad).is_err(), "{bad}");
        }
    }
}

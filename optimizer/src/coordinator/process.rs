//! Worker processes: start a plant and a controller for a worker, watch them, stop them.

use cosim_bus::shm::ENV_COORDINATOR_PID;
use cosim_bus::{RunNamespace, WorkerId, ENV_RUN, ENV_WORKER};
use std::ffi::OsString;
use std::io::Read;
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The program (and its leading arguments) that [`Launch::SelfExe`] runs instead of this
/// executable: set by a host that embeds the coordinator (the Python package, whose
/// executable is the Python interpreter).
static WORKER_PROGRAM: OnceLock<Vec<OsString>> = OnceLock::new();

/// Makes every worker process this process starts (`plant ...`, `controller`) run as
/// `program[0] program[1..] plant ...` instead of `<this executable> plant ...`: what a
/// program that embeds the coordinator but is not the `cosim` executable calls once, before
/// its first run (the Python package gives `python -m cosim._worker`). The program must
/// take the `cosim plant` and `cosim controller` command lines. The first call wins; an
/// empty `program` is refused.
pub fn set_worker_program(program: Vec<OsString>) -> Result<(), String> {
    if program.is_empty() {
        return Err("the worker program is empty: give the program and its arguments".into());
    }
    let wanted = program.clone();
    let set = WORKER_PROGRAM.get_or_init(|| program);
    if *set == wanted {
        Ok(())
    } else {
        Err(format!(
            "the worker program is already set to {set:?}; it can be set once per process"
        ))
    }
}

/// Environment variable holding `study.substeps` for a `--plant-cmd` plant (the built-in
/// plant gets `--substeps`): physics steps per control period, which the episode spec does
/// not carry.
pub(crate) const ENV_SUBSTEPS: &str = "COSIM_SUBSTEPS";

/// How to start one kind of worker process.
#[derive(Clone, Debug)]
pub(crate) enum Launch {
    /// This executable with these arguments (`cosim plant ...`, `cosim controller`).
    SelfExe(Vec<String>),
    /// A user command line, run by `sh -c "CMD"` in a process group of its own: shell
    /// syntax works (`cd dir && python plant.py`, `VAR=x python plant.py`), the shell's
    /// exit status is the command's, and stopping the process signals the whole group, so
    /// a command the shell did not `exec` is stopped too.
    Shell(String),
}

impl Launch {
    fn command(&self) -> std::io::Result<Command> {
        match self {
            Launch::SelfExe(args) => {
                let mut c = match WORKER_PROGRAM.get() {
                    Some(program) => {
                        let mut c = Command::new(&program[0]);
                        c.args(&program[1..]);
                        c
                    }
                    None => Command::new(std::env::current_exe()?),
                };
                c.args(args);
                Ok(c)
            }
            Launch::Shell(line) => {
                let mut c = Command::new("sh");
                c.arg("-c").arg(line);
                // Its own process group, so that `stop` reaches the command even when the
                // shell forks it instead of exec'ing it.
                c.process_group(0);
                Ok(c)
            }
        }
    }

    /// How the command is shown in messages.
    pub fn describe(&self) -> String {
        match self {
            Launch::SelfExe(args) => match WORKER_PROGRAM.get() {
                Some(program) => {
                    let program: Vec<String> = program
                        .iter()
                        .map(|p| p.to_string_lossy().into_owned())
                        .collect();
                    format!("{} {}", program.join(" "), args.join(" "))
                }
                None => format!("cosim {}", args.join(" ")),
            },
            Launch::Shell(line) => line.clone(),
        }
    }
}

/// A started process with the tail of its stderr.
pub(crate) struct Proc {
    /// "plant" or "controller".
    pub role: &'static str,
    /// What was started.
    pub what: String,
    child: Child,
    /// The child leads a process group of its own (a [`Launch::Shell`] command): signals go
    /// to the whole group.
    group: bool,
    stderr: Arc<Mutex<String>>,
    reader: Option<std::thread::JoinHandle<()>>,
}

impl Proc {
    /// Starts `launch` as `role` of `worker`, optionally pinned to `core`, with `env` added
    /// to the environment cosim sets for every worker process.
    pub fn start(
        launch: &Launch,
        role: &'static str,
        ns: &RunNamespace,
        worker: WorkerId,
        step_timeout: Duration,
        core: Option<usize>,
        env: &[(&str, String)],
    ) -> Result<Self, String> {
        let mut cmd = launch
            .command()
            .map_err(|e| format!("cannot find the cosim executable: {e}"))?;
        cmd.env(ENV_RUN, ns.run_id())
            .env(ENV_WORKER, worker.0.to_string())
            .env(
                "COSIM_STEP_TIMEOUT_MS",
                step_timeout.as_millis().to_string(),
            )
            .env(
                "IOX2_LOG_LEVEL",
                std::env::var("IOX2_LOG_LEVEL").unwrap_or_else(|_| "Error".into()),
            )
            .env(ENV_COORDINATOR_PID, std::process::id().to_string())
            .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        if let Some(core) = core {
            pin_child(&mut cmd, core);
        }
        let mut child = cmd
            .spawn()
            .map_err(|e| format!("cannot start {role} `{}`: {e}", launch.describe()))?;
        if let Some(core) = core {
            // `spawn` returns after the exec, so the pin made before it is in place now,
            // or it failed: say so, the process runs wherever the kernel puts it.
            // (A process that already exited cannot be asked: nothing is said.)
            if process_cores(child.id()).is_some_and(|c| c != [core]) {
                eprintln!(
                    "warning: could not pin the {role} of {worker} to core {core} (cores allowed to cosim: {:?}); it runs unpinned, which may slow it down",
                    affinity_cores()
                );
            }
        }
        let stderr = Arc::new(Mutex::new(String::new()));
        let reader = child.stderr.take().map(|mut pipe| {
            let sink = Arc::clone(&stderr);
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while let Ok(n) = pipe.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    if let Ok(mut s) = sink.lock() {
                        s.push_str(&String::from_utf8_lossy(&buf[..n]));
                        if s.len() > 16_384 {
                            let cut = s.len() - 8_192;
                            let cut = (cut..s.len())
                                .find(|&i| s.is_char_boundary(i))
                                .unwrap_or(cut);
                            s.drain(..cut);
                        }
                    }
                }
            })
        });
        Ok(Self {
            role,
            what: launch.describe(),
            group: matches!(launch, Launch::Shell(_)),
            child,
            stderr,
            reader,
        })
    }

    /// The operating-system process id of the child (for a [`Launch::Shell`] command, the
    /// shell, which leads the command's process group).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The process's stderr so far (its last 8-16 KiB), trimmed.
    pub(crate) fn stderr_tail(&self) -> String {
        self.stderr
            .lock()
            .map(|s| s.trim().to_owned())
            .unwrap_or_default()
    }

    /// `Some(description)` if the process has exited.
    pub fn exited(&mut self) -> Option<String> {
        match self.child.try_wait() {
            Ok(Some(status)) => {
                // Let the reader drain what the process wrote before it exited.
                if let Some(r) = self.reader.take() {
                    let _ = r.join();
                }
                let tail = self.stderr_tail();
                let mut msg = format!("{} `{}` exited ({status})", self.role, self.what);
                if !tail.is_empty() {
                    msg.push_str(&format!("; it said:\n{tail}"));
                }
                Some(msg)
            }
            Ok(None) => None,
            Err(e) => Some(format!(
                "{} `{}`: cannot query its status: {e}",
                self.role, self.what
            )),
        }
    }

    /// Whether the process has ended by a signal (killed from outside: SIGKILL, the
    /// out-of-memory killer), rather than exited with a status of its own. A shell
    /// command's shell reports its command killed by signal N as status 128 + N.
    pub fn killed_by_signal(&mut self) -> bool {
        use std::os::unix::process::ExitStatusExt;
        let group = self.group;
        matches!(self.child.try_wait(), Ok(Some(status))
            if status.signal().is_some()
                || (group && status.code().is_some_and(|c| (129..=128 + 64).contains(&c))))
    }

    /// Waits up to `grace` for the process to exit, then sends SIGTERM, waits again, then
    /// SIGKILL; reaps it.
    pub fn stop(&mut self, grace: Duration) {
        if wait_exit(&mut self.child, grace) {
            return;
        }
        self.signal(libc::SIGTERM);
        if wait_exit(&mut self.child, Duration::from_secs(2)) {
            // The shell is gone; give what it started the same grace, then kill the rest.
            if self.group {
                let deadline = Instant::now() + Duration::from_secs(2);
                while self.group_alive() && Instant::now() < deadline {
                    std::thread::sleep(Duration::from_millis(5));
                }
                self.signal(libc::SIGKILL);
            }
            return;
        }
        self.signal(libc::SIGKILL);
        let _ = self.child.wait();
    }

    /// Sends `sig` to the child, or to its whole process group.
    fn signal(&self, sig: libc::c_int) {
        let pid = self.child.id() as libc::pid_t;
        // SAFETY: plain kill(2) on our own child's pid, or on the process group it leads
        // (its pgid is its pid: `process_group(0)`).
        unsafe {
            libc::kill(if self.group { -pid } else { pid }, sig);
        }
    }

    /// Whether any process of the child's group is still alive (always false without one).
    fn group_alive(&self) -> bool {
        // SAFETY: kill(2) with signal 0 only checks for existence.
        self.group && unsafe { libc::kill(-(self.child.id() as libc::pid_t), 0) } == 0
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) || self.group_alive() {
            self.signal(libc::SIGKILL);
        }
        let _ = self.child.wait();
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
    }
}

fn wait_exit(child: &mut Child, grace: Duration) -> bool {
    let deadline = Instant::now() + grace;
    loop {
        match child.try_wait() {
            Ok(Some(_)) | Err(_) => return true,
            Ok(None) if Instant::now() >= deadline => return false,
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
        }
    }
}

/// Makes the child `cmd` starts run on `core` alone (set between fork and exec; a core
/// outside the mask it may use leaves it unpinned, as the kernel refuses the call).
pub fn pin_child(cmd: &mut Command, core: usize) {
    // SAFETY: only async-signal-safe calls (sched_setaffinity) between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(core, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
            Ok(())
        });
    }
}

/// The cores this process may run on: the CPUs of its affinity mask
/// (`sched_getaffinity`), in increasing order; the host's core count only if the mask
/// cannot be read. A process started under `taskset -c 1` sees `[1]`.
pub fn affinity_cores() -> Vec<usize> {
    let cores = process_cores(0).unwrap_or_default();
    if cores.is_empty() {
        let n = std::thread::available_parallelism().map_or(1, |n| n.get());
        (0..n).collect()
    } else {
        cores
    }
}

/// The CPUs of process `pid`'s affinity mask (0: this process), or `None` if it cannot
/// be read.
fn process_cores(pid: u32) -> Option<Vec<usize>> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; sched_getaffinity writes at most
    // its size, and CPU_ISSET reads within it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(
            pid as libc::pid_t,
            std::mem::size_of::<libc::cpu_set_t>(),
            &mut set,
        ) != 0
        {
            return None;
        }
        Some(
            (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| libc::CPU_ISSET(c, &set))
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_affinity_mask_has_a_core_and_no_more_than_the_host() {
        let cores = super::affinity_cores();
        assert!(!cores.is_empty());
        assert!(cores.windows(2).all(|w| w[0] < w[1]));
    }
}

//! `cosim host`: the agent that runs episodes for coordinators on other machines (see
//! `coordinator::remote`).

use clap::Args;
#[cfg(feature = "hosts")]
use cosim_optimizer::coordinator::remote::agent::{self, AgentConfig};
use cosim_optimizer::coordinator::MAX_TIMEOUT_MS;
#[cfg(feature = "hosts")]
use cosim_optimizer::coordinator::{interrupt, EnsembleConfig};
use std::path::PathBuf;

/// `cosim host` arguments.
#[derive(Debug, Clone, Args)]
#[cfg_attr(not(feature = "hosts"), allow(dead_code))]
pub struct HostArgs {
    /// Zenoh endpoint to listen on; repeat for several. Loopback unless told otherwise:
    /// across machines give this machine's address, with TLS (`tls/ADDR:PORT` and a
    /// --zenoh-config with certificates).
    #[arg(long, value_name = "ENDPOINT", default_value = "tcp/127.0.0.1:7447")]
    listen: Vec<String>,
    /// This host's name, unique among the hosts of a run (default: the machine's
    /// hostname).
    #[arg(long)]
    name: Option<String>,
    /// A Zenoh config file (JSON5): TLS certificates, user and password, more endpoints.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// Workers (plant + controller pairs) on this machine (default: its cores).
    #[arg(long, short = 'w', value_name = "W", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_bus::MAX_WORKERS as u64))]
    workers: Option<usize>,
    /// Most lanes per episode on this machine's workers (1-256, default 64); a larger
    /// batch is split.
    #[arg(long, short = 'b', value_name = "B", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_bus::MAX_LANES as u64))]
    lanes: Option<usize>,
    /// This machine's plant command instead of the built-in plant (runs under `sh -c`,
    /// with COSIM_RUN and COSIM_WORKER set). Only ever taken from here: a coordinator
    /// cannot send one.
    #[arg(long, value_name = "CMD")]
    plant_cmd: Option<String>,
    /// Longest silence of a plant or controller within an episode, in milliseconds.
    #[arg(long, value_name = "MS", value_parser = clap::builder::RangedU64ValueParser::<u64>::new().range(1..=MAX_TIMEOUT_MS))]
    step_timeout: Option<u64>,
    /// Longest wait for worker processes to start, in milliseconds.
    #[arg(long, value_name = "MS", value_parser = clap::builder::RangedU64ValueParser::<u64>::new().range(1..=MAX_TIMEOUT_MS))]
    startup_timeout: Option<u64>,
    /// Run id naming this agent's shared-memory services and files (default: generated).
    #[arg(long, value_name = "ID")]
    run_id: Option<String>,
    /// Refuse to start unless peers must authenticate: mutual TLS on every endpoint, or
    /// user and password, in the --zenoh-config. Without it, an agent listening beyond
    /// loopback with neither prints a warning.
    #[arg(long)]
    require_auth: bool,
}

/// In a build without the `hosts` feature: says how to rebuild.
#[cfg(not(feature = "hosts"))]
pub fn run(_args: HostArgs) -> anyhow::Result<()> {
    anyhow::bail!(cosim_optimizer::coordinator::remote::HOSTS_FEATURE_MISSING)
}

/// Runs the agent until Ctrl-C or SIGTERM.
#[cfg(feature = "hosts")]
pub fn run(args: HostArgs) -> anyhow::Result<()> {
    let mut ensemble = EnsembleConfig::default();
    if let Some(w) = args.workers {
        ensemble.workers = w;
    }
    if let Some(b) = args.lanes {
        ensemble.lanes = b;
    }
    if let Some(cmd) = args.plant_cmd {
        if cmd.trim().is_empty() {
            anyhow::bail!("--plant-cmd is empty");
        }
        ensemble.plant_cmd = Some(cmd);
    }
    if let Some(ms) = args.step_timeout {
        ensemble.step_timeout_ms = ms;
    }
    if let Some(ms) = args.startup_timeout {
        ensemble.startup_timeout_ms = ms;
    }
    if let Some(id) = args.run_id {
        cosim_bus::RunNamespace::new(&id).map_err(|e| anyhow::anyhow!("--run-id: {e}"))?;
        ensemble.run_id = Some(id);
    }
    if let Some(path) = &args.zenoh_config {
        if !path.is_file() {
            anyhow::bail!(
                "--zenoh-config {}: no such file (a Zenoh config file, JSON5)",
                path.display()
            );
        }
    }
    let name = match args.name {
        Some(n) => n,
        None => hostname(),
    };
    cosim_optimizer::coordinator::remote::session::check_host_name(&name)
        .map_err(|e| anyhow::anyhow!("--name: {e}"))?;
    {
        use cosim_optimizer::coordinator::remote::session::{auth_of, check_agent_auth};
        let (auth, mut listen) =
            auth_of(args.zenoh_config.as_deref()).map_err(anyhow::Error::msg)?;
        listen.extend(args.listen.iter().cloned());
        if let Some(warning) =
            check_agent_auth(auth, &listen, args.require_auth).map_err(anyhow::Error::msg)?
        {
            eprintln!("cosim host {name}: {warning}");
        }
    }
    interrupt::install_handler();
    let config = AgentConfig {
        name,
        listen: args.listen,
        zenoh_config: args.zenoh_config,
        ensemble,
    };
    agent::serve(config, |line| eprintln!("{line}")).map_err(anyhow::Error::msg)
}

/// The machine's hostname, as a host name ("host" if it has none that fits).
#[cfg(feature = "hosts")]
fn hostname() -> String {
    let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .unwrap_or_default();
    let name: String = raw
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '-'
            }
        })
        .take(64)
        .collect();
    if name.is_empty() {
        "host".into()
    } else {
        name
    }
}

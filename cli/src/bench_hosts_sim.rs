//! `cosim bench hosts --simulate`: one coordinator serving `--hosts` simulated agents of
//! `--slots` slots each (default 100 x 16), with no real episode.
//!
//! The agents are one child process (`--serve-simulated`, one Zenoh session that
//! declares every host's token and queryable: `coordinator::remote::sim`), so that this
//! process's CPU time (getrusage) is the coordinator's alone. The coordinator is the real
//! one: the host pool's slot threads over an ensemble with no local worker. Printed: its
//! CPU per batch and as a share of one core, where that CPU goes (by thread kind), how
//! soon a dead host was noticed and its episodes re-queued, the makespan against the
//! ideal, the episodes per host against its speed, and whether every episode was done
//! exactly once with the results of the same formula evaluated here.

use super::bench_hosts::BenchHostsArgs;
use clap::Args;

/// The simulation's settings.
#[derive(Debug, Clone, Args)]
pub struct SimArgs {
    /// Simulated agents.
    #[arg(long, default_value_t = 100, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub hosts: usize,
    /// Episode slots (workers) of each.
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub slots: u32,
    /// Simulated episode time on a host of speed 1, in ms (10 000: the quick preset's
    /// 10 s episode, in real time).
    #[arg(long, value_name = "MS", default_value_t = 10_000.0, value_parser = crate::args::positive)]
    pub episode_ms: f64,
    /// Latency added to every reply, in ms.
    #[arg(long, value_name = "MS", default_value_t = 2.0)]
    pub latency_ms: f64,
    /// Relative spread of episode times and latencies (uniform, +-).
    #[arg(long, default_value_t = 0.1)]
    pub jitter: f64,
    /// Seed of speeds, deaths and jitter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Agents that die mid-run (delete their token, never answer what they hold).
    #[arg(long, default_value_t = 2)]
    pub deaths: usize,
    /// Fraction of the agents that are slow (2, 3 or 4 times the episode time).
    #[arg(long, default_value_t = 0.1)]
    pub slow: f64,
    /// Timed episodes, in rounds of every slot (hosts x slots x rounds episodes).
    #[arg(long, default_value_t = 3, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub rounds: usize,
    /// Internal: serve the simulated agents on this loopback endpoint until stdin closes.
    #[arg(long, hide = true, value_name = "ENDPOINT")]
    pub serve_simulated: Option<String>,
}

/// In a build without the `hosts` feature: says how to rebuild.
#[cfg(not(feature = "hosts"))]
pub fn run(_args: &BenchHostsArgs) -> anyhow::Result<()> {
    anyhow::bail!(cosim_optimizer::coordinator::remote::HOSTS_FEATURE_MISSING)
}

#[cfg(feature = "hosts")]
pub use imp::run;

#[cfg(feature = "hosts")]
mod imp {
    use super::{BenchHostsArgs, SimArgs};
    use anyhow::Context;
    use cosim_optimizer::coordinator::remote::sim::{
        drive, ideal_seconds, unix_nanos, Drive, SimSpec, SimSummary, Simulator,
    };
    use cosim_optimizer::coordinator::study_arm;
    use serde::Serialize;
    use std::io::{BufRead, BufReader, Read, Write};
    use std::process::{Command, Stdio};
    use std::time::SystemTime;

    fn spec(a: &SimArgs, prefix: String) -> SimSpec {
        SimSpec {
            hosts: a.hosts,
            slots: a.slots,
            episode_ms: a.episode_ms,
            latency_ms: a.latency_ms,
            jitter: a.jitter,
            seed: a.seed,
            deaths: a.deaths,
            slow: a.slow,
            prefix,
        }
    }

    /// The child: serves until its stdin closes, then prints its summary as JSON.
    fn serve(a: &SimArgs, endpoint: &str) -> anyhow::Result<()> {
        let prefix = std::env::var("COSIM_SIM_PREFIX").unwrap_or_else(|_| "sim".into());
        let sim = Simulator::start(&spec(a, prefix), endpoint).map_err(anyhow::Error::msg)?;
        println!("ready");
        std::io::stdout().flush()?;
        let mut sink = Vec::new();
        let _ = std::io::stdin().read_to_end(&mut sink);
        let mut summary = sim.stop();
        summary.cpu_seconds = cosim_optimizer::coordinator::remote::sim::process_cpu_seconds();
        println!("{}", serde_json::to_string(&summary)?);
        Ok(())
    }

    /// Per dead host: seconds from its death to the coordinator seeing its token go, and
    /// to its first and last episode re-queued.
    #[derive(Debug, Serialize)]
    struct Death {
        host: String,
        after_start_s: f64,
        noticed_ms: Option<f64>,
        first_requeue_ms: Option<f64>,
        last_requeue_ms: Option<f64>,
    }

    /// Hosts of one speed: how many, and their mean episodes.
    #[derive(Debug, Serialize)]
    struct SpeedClass {
        speed: f64,
        hosts: usize,
        mean_episodes: f64,
        /// Their mean over the speed-1 hosts' (work stealing: about 1 / speed).
        ratio_to_speed_1: f64,
    }

    #[derive(Debug, Serialize)]
    struct Report {
        hosts: usize,
        slots: u32,
        workers: usize,
        episode_ms: f64,
        lanes: usize,
        n_params: usize,
        episodes: usize,
        cores: usize,
        connect_seconds: f64,
        setup_cpu_seconds: f64,
        makespan_seconds: f64,
        ideal_seconds: f64,
        ideal_without_deaths_seconds: f64,
        makespan_over_ideal: f64,
        coordinator_cpu_seconds: f64,
        coordinator_cpu_ms_per_batch: f64,
        coordinator_cpu_percent_of_core: f64,
        simulator_cpu_seconds: f64,
        cpu_by_thread_kind: Vec<(String, usize, f64)>,
        deaths: Vec<Death>,
        requeued: u64,
        speeds: Vec<SpeedClass>,
        lost: usize,
        duplicated: u64,
        differing: usize,
        exactly_once: bool,
        identical: bool,
    }

    /// A child that is stopped (stdin closed, then killed after a while) on drop.
    struct Child(Option<std::process::Child>);

    impl Drop for Child {
        fn drop(&mut self) {
            if let Some(mut c) = self.0.take() {
                drop(c.stdin.take());
                let t = std::time::Instant::now();
                while t.elapsed() < std::time::Duration::from_secs(10) {
                    if let Ok(Some(_)) = c.try_wait() {
                        return;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
                let _ = c.kill();
                let _ = c.wait();
            }
        }
    }

    /// Runs the simulation (or, with `--serve-simulated`, serves it).
    pub fn run(args: &BenchHostsArgs) -> anyhow::Result<()> {
        let a = &args.sim;
        if let Some(endpoint) = &a.serve_simulated {
            return serve(a, endpoint);
        }
        if a.deaths > a.hosts {
            anyhow::bail!("--deaths {} is more than --hosts {}", a.deaths, a.hosts);
        }
        let config = super::super::bench_hosts::bench_config(args)?;
        let arm = study_arm(&config)?;
        let n_params = cosim_optimizer::coordinator::study_bounds(&config, &arm).len();
        let prefix = format!("sim{}", std::process::id());
        let spec = spec(a, prefix.clone());
        let endpoint = format!("tcp/127.0.0.1:{}", super::super::bench_hosts::free_port()?);
        let workers = a.hosts * a.slots as usize;
        let episodes = workers * a.rounds;
        if !args.json {
            eprintln!(
                "simulating {} hosts x {} slots ({workers} workers) of {} ms episodes ({} slow, {} dying), {episodes} episodes of {} lanes x {n_params} parameters ...",
                a.hosts,
                a.slots,
                a.episode_ms,
                spec.plan().iter().filter(|h| h.speed > 1.0).count(),
                a.deaths,
                args.lanes
            );
        }
        let mut cmd = Command::new(std::env::current_exe()?);
        cmd.args(["bench", "hosts", "--serve-simulated", &endpoint])
            .args(["--hosts", &a.hosts.to_string()])
            .args(["--slots", &a.slots.to_string()])
            .args(["--episode-ms", &a.episode_ms.to_string()])
            .args(["--latency-ms", &a.latency_ms.to_string()])
            .args(["--jitter", &a.jitter.to_string()])
            .args(["--seed", &a.seed.to_string()])
            .args(["--deaths", &a.deaths.to_string()])
            .args(["--slow", &a.slow.to_string()])
            .env("COSIM_SIM_PREFIX", &prefix)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        let mut child = Child(Some(cmd.spawn().context("starting the simulated hosts")?));
        let mut out = BufReader::new(
            child
                .0
                .as_mut()
                .and_then(|c| c.stdout.take())
                .context("the simulator's stdout")?,
        );
        let mut line = String::new();
        out.read_line(&mut line)?;
        if line.trim() != "ready" {
            anyhow::bail!("the simulated hosts did not start");
        }
        let d = drive(
            &config, &arm, &endpoint, workers, episodes, args.lanes, a.seed,
        );
        if let Some(c) = child.0.as_mut() {
            drop(c.stdin.take());
        }
        let mut rest = String::new();
        out.read_to_string(&mut rest)?;
        drop(child);
        let d = d?;
        let summary: SimSummary =
            serde_json::from_str(rest.trim()).context("the simulated hosts' summary")?;
        let report = report(args, &spec, n_params, &d, &summary);
        if args.json {
            println!("{}", serde_json::to_string(&report)?);
        } else {
            print(&report);
        }
        if !(report.exactly_once && report.identical) {
            anyhow::bail!("episodes were lost, duplicated or changed (see above)");
        }
        Ok(())
    }

    fn seconds_between(from: u128, to: SystemTime) -> f64 {
        (unix_nanos(to) as f64 - from as f64) * 1e-9
    }

    fn report(
        args: &BenchHostsArgs,
        spec: &SimSpec,
        n_params: usize,
        d: &Drive,
        s: &SimSummary,
    ) -> Report {
        let a = &args.sim;
        let start = unix_nanos(d.started);
        let death_of = |name: &str| s.deaths.iter().find(|(h, _)| h == name).map(|x| x.1);
        let dies: Vec<Option<f64>> = s
            .plan
            .iter()
            .map(|h| death_of(&h.name).map(|t| (t as f64 - start as f64) * 1e-9))
            .collect();
        let ideal = ideal_seconds(spec, &dies, d.episodes);
        let ideal0 = ideal_seconds(spec, &[], d.episodes);
        let deaths = s
            .deaths
            .iter()
            .map(|(host, t)| {
                let left = d.left.iter().find(|l| &l.0 == host);
                let ms = |x: Option<SystemTime>| x.map(|x| seconds_between(*t, x) * 1e3);
                Death {
                    host: host.clone(),
                    after_start_s: (*t as f64 - start as f64) * 1e-9,
                    noticed_ms: ms(left.map(|l| l.1)),
                    first_requeue_ms: ms(left.and_then(|l| l.2)),
                    last_requeue_ms: ms(left.and_then(|l| l.3)),
                }
            })
            .collect();
        let mut speeds: Vec<SpeedClass> = Vec::new();
        for speed in [1.0, 2.0, 3.0, 4.0] {
            let eps: Vec<u64> = s
                .plan
                .iter()
                .filter(|h| h.speed == speed && death_of(&h.name).is_none())
                .map(|h| {
                    d.hosts
                        .hosts
                        .iter()
                        .find(|r| r.name == h.name)
                        .map_or(0, |r| r.episodes)
                })
                .collect();
            if eps.is_empty() {
                continue;
            }
            let mean = eps.iter().sum::<u64>() as f64 / eps.len() as f64;
            let base = speeds.first().map_or(mean, |c| c.mean_episodes);
            speeds.push(SpeedClass {
                speed,
                hosts: eps.len(),
                mean_episodes: mean,
                ratio_to_speed_1: mean / base,
            });
        }
        let workers = a.hosts * a.slots as usize;
        let per_batch = d.cpu_seconds / d.episodes.max(1) as f64;
        let duplicated = s.done_replies.saturating_sub(s.distinct_episodes);
        let lost = d.misplaced + d.episodes.saturating_sub(s.distinct_episodes as usize);
        Report {
            hosts: a.hosts,
            slots: a.slots,
            workers,
            episode_ms: a.episode_ms,
            lanes: args.lanes,
            n_params,
            episodes: d.episodes,
            cores: cosim_optimizer::coordinator::process::affinity_cores().len(),
            connect_seconds: d.connect_seconds,
            setup_cpu_seconds: d.setup_cpu_seconds,
            makespan_seconds: d.seconds,
            ideal_seconds: ideal,
            ideal_without_deaths_seconds: ideal0,
            makespan_over_ideal: d.seconds / ideal,
            coordinator_cpu_seconds: d.cpu_seconds,
            coordinator_cpu_ms_per_batch: per_batch * 1e3,
            coordinator_cpu_percent_of_core: d.cpu_seconds / d.seconds * 100.0,
            simulator_cpu_seconds: s.cpu_seconds,
            cpu_by_thread_kind: d.cpu_by_kind.iter().take(8).cloned().collect(),
            deaths,
            requeued: d.hosts.requeued,
            speeds,
            lost,
            duplicated,
            differing: d.differing,
            exactly_once: lost == 0 && duplicated == 0,
            identical: d.differing == 0 && d.misplaced == 0,
        }
    }

    fn print(r: &Report) {
        println!(
            "simulated hosts: {} hosts x {} slots = {} workers, {} ms episodes, {} episodes of {} lanes x {} parameters, {} cores",
            r.hosts, r.slots, r.workers, r.episode_ms, r.episodes, r.lanes, r.n_params, r.cores
        );
        println!(
            "  connect: every slot up in {:.2} s; setup and warm-up batch {:.2} s of coordinator CPU",
            r.connect_seconds, r.setup_cpu_seconds
        );
        println!(
            "  makespan {:.2} s, ideal {:.2} s (without the deaths {:.2} s): {:.3} x ideal",
            r.makespan_seconds,
            r.ideal_seconds,
            r.ideal_without_deaths_seconds,
            r.makespan_over_ideal
        );
        println!(
            "  coordinator CPU {:.2} s: {:.3} ms per batch, {:.2} % of one core over the makespan (target < 5 % at 10 s episodes); the simulator used {:.2} s",
            r.coordinator_cpu_seconds,
            r.coordinator_cpu_ms_per_batch,
            r.coordinator_cpu_percent_of_core,
            r.simulator_cpu_seconds
        );
        let kinds: Vec<String> = r
            .cpu_by_thread_kind
            .iter()
            .map(|(k, n, s)| format!("{k} x{n} {s:.2} s"))
            .collect();
        println!("  where it went: {}", kinds.join(", "));
        let ms = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.0} ms"));
        for d in &r.deaths {
            println!(
                "  {} died {:.2} s in: noticed after {}, its episodes re-queued after {} to {}",
                d.host,
                d.after_start_s,
                ms(d.noticed_ms),
                ms(d.first_requeue_ms),
                ms(d.last_requeue_ms)
            );
        }
        let classes: Vec<String> = r
            .speeds
            .iter()
            .map(|c| {
                format!(
                    "speed 1/{} x{}: {:.1} episodes ({:.2} of speed 1's, 1/speed = {:.2})",
                    c.speed,
                    c.hosts,
                    c.mean_episodes,
                    c.ratio_to_speed_1,
                    1.0 / c.speed
                )
            })
            .collect();
        println!("  per host (those that lived): {}", classes.join("; "));
        println!(
            "  {} re-queued; lost {}, duplicated {}, differing {}: every episode exactly once {}, results identical {}",
            r.requeued, r.lost, r.duplicated, r.differing, r.exactly_once, r.identical
        );
    }
}

//! `cosim compare`: PSO, DZIA-PSO and DP-DZIA-PSO on the same study, the same seeds and
//! the same budget in evaluations, judged by the hypervolume of their fronts.
//!
//! Every run is a `cosim run` of its own, kept as `DIR/ALGORITHM-seedS/result.json`; a
//! run whose file is there with the same config is read, not run again, so a killed
//! comparison resumes where it stopped with identical results. The hypervolume of each
//! final front, in the study's two objectives (`StudyConfig::objectives`: ITAE and effort
//! for the paper's study), is taken after one normalisation for the whole comparison: the
//! ideal and nadir points of the union of all final fronts, reference point [`REFERENCE`].
//! The same normalisation gives the hypervolume against evaluations.

mod output;
pub mod stats;

pub use output::{markdown, write_figures, FRONTS, HYPERVOLUME};

use anyhow::Context;
use cosim_controller::objectives::Objective;
use cosim_optimizer::coordinator::{run_study, write_result, RunConfig, RunResult};
use cosim_swarm::metrics::{hypervolume_2d, insert_nondominated};
use cosim_swarm::problem::EvalStatus;
use cosim_swarm::{Algorithm, Mechanisms};
use serde::{Deserialize, Serialize};
use stats::{mann_whitney, median, RankTest};
use std::path::{Path, PathBuf};

/// The reference point of the normalised hypervolume, in the two objectives of
/// [`Comparison::objectives`].
pub const REFERENCE: [f64; 2] = [1.1, 1.1];

/// One run of the comparison.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunSummary {
    /// The algorithm.
    pub algorithm: Algorithm,
    /// The seed.
    pub seed: u64,
    /// Evaluations spent.
    pub evaluations: usize,
    /// Normalised hypervolume of the final front.
    pub hypervolume: f64,
    /// Points on the final front.
    pub front_points: usize,
    /// How often each mechanism acted.
    pub mechanisms: Mechanisms,
    /// Wall time of the run (s); 0 when it was read from an earlier comparison.
    pub seconds: f64,
}

/// One algorithm over the seeds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AlgorithmSummary {
    /// The algorithm.
    pub algorithm: Algorithm,
    /// Hypervolume per seed, in seed order.
    pub hypervolumes: Vec<f64>,
    /// Their median, least and greatest.
    pub median: f64,
    /// Least hypervolume.
    pub min: f64,
    /// Greatest hypervolume.
    pub max: f64,
    /// Median dead-zone re-initialisations per run.
    pub dead_zone_resets: f64,
    /// Median population changes per run.
    pub population_changes: f64,
    /// Median archive-guided mutations per run.
    pub archive_mutations: f64,
}

/// A rank test of two algorithms' hypervolumes.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PairTest {
    /// The first algorithm.
    pub a: Algorithm,
    /// The second.
    pub b: Algorithm,
    /// Mann-Whitney U of `a` against `b`, two-sided.
    pub test: RankTest,
}

/// `DIR/compare.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Comparison {
    /// The study every run shares (its algorithm and seed are those of the first run).
    pub base: RunConfig,
    /// Evaluations per run.
    pub evals: usize,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// The study's two objectives, in its order: the axes of every front, of `ideal`,
    /// `nadir` and [`REFERENCE`].
    pub objectives: [Objective; 2],
    /// Ideal and nadir of the union of all final fronts (in `objectives`): the
    /// normalisation.
    pub ideal: [f64; 2],
    /// See `ideal`.
    pub nadir: [f64; 2],
    /// Every run.
    pub runs: Vec<RunSummary>,
    /// Per algorithm.
    pub algorithms: Vec<AlgorithmSummary>,
    /// Every pair.
    pub tests: Vec<PairTest>,
    /// Strategies outside the paper that were on, for all three alike.
    pub non_paper: Vec<String>,
    /// The verdict on the paper's claim, one line.
    pub verdict: String,
}

/// The config of one run: `base` with the algorithm, the seed and a budget of exactly
/// `evals` evaluations (no iteration limit).
pub fn run_config(base: &RunConfig, algorithm: Algorithm, seed: u64, evals: usize) -> RunConfig {
    let mut c = base.clone();
    c.swarm.algorithm = algorithm;
    c.seed = seed;
    c.swarm.max_evals = Some(evals);
    c.swarm.iterations = None;
    c
}

/// Where run `(algorithm, seed)` keeps its result.
pub fn run_dir(dir: &Path, algorithm: Algorithm, seed: u64) -> PathBuf {
    dir.join(format!("{}-seed{seed}", algorithm.name()))
}

/// Runs (or reads back) one run; `fresh` says which.
fn one_run(config: &RunConfig, dir: &Path) -> anyhow::Result<(RunResult, bool)> {
    let path = dir.join("result.json");
    if let Ok(text) = std::fs::read_to_string(&path) {
        // A file of a newer format is not ours to overwrite.
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) {
            cosim_optimizer::coordinator::format::RESULT
                .of_json(&v)
                .map_err(anyhow::Error::msg)
                .with_context(|| path.display().to_string())?;
        }
        if let Ok(r) = RunResult::from_json(&text) {
            if serde_json::to_value(&r.config)? == serde_json::to_value(config)? {
                return Ok((r, false));
            }
        }
    }
    let r = run_study(config, |_| {})?;
    write_result(&r, dir)?;
    Ok((r, true))
}

/// The two objectives a comparison of runs of `config` judges fronts in: the study's, or
/// an error if it minimises another number of objectives.
pub fn objectives(config: &RunConfig) -> anyhow::Result<[Objective; 2]> {
    match config.study.objectives() {
        &[x, y] => Ok([x, y]),
        other => anyhow::bail!(
            "cosim compare judges fronts by their hypervolume: it needs two objectives, the study minimises {} (--objectives itae,effort)",
            other.len()
        ),
    }
}

/// `o`'s values of `objectives`.
fn pair(o: &cosim_controller::objectives::ObjectiveValues, [x, y]: [Objective; 2]) -> [f64; 2] {
    [o[x], o[y]]
}

fn front_points(r: &RunResult, objectives: [Objective; 2]) -> Vec<[f64; 2]> {
    r.front
        .iter()
        .map(|b| pair(&b.objectives, objectives))
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect()
}

fn normalised(p: [f64; 2], ideal: [f64; 2], nadir: [f64; 2]) -> [f64; 2] {
    let f = |k: usize| {
        let s = nadir[k] - ideal[k];
        if s > 0.0 {
            (p[k] - ideal[k]) / s
        } else {
            p[k] - ideal[k]
        }
    };
    [f(0), f(1)]
}

/// Hypervolume of the non-dominated evaluations so far (in `objectives`), at every `step`
/// evaluations and at the end, under the comparison's normalisation.
pub fn hypervolume_curve(
    r: &RunResult,
    objectives: [Objective; 2],
    ideal: [f64; 2],
    nadir: [f64; 2],
    step: usize,
) -> Vec<(f64, f64)> {
    let mut kept: Vec<[f64; 2]> = Vec::new();
    let mut out = Vec::new();
    let n = r.evaluations.len();
    for (i, e) in r.evaluations.iter().enumerate() {
        if e.status == EvalStatus::Ok {
            let p = normalised(pair(&e.objectives, objectives), ideal, nadir);
            if p[0].is_finite() && p[1].is_finite() {
                insert_nondominated(&mut kept, p);
            }
        }
        if (i + 1) % step.max(1) == 0 || i + 1 == n {
            out.push(((i + 1) as f64, hypervolume_2d(&kept, REFERENCE)));
        }
    }
    out
}

/// The strategies outside the paper that `config`'s readings turn on (all three swarms
/// alike unless said).
pub fn non_paper_strategies(config: &RunConfig) -> Vec<String> {
    let s = config.swarm.effective();
    let mut v = Vec::new();
    if s.archive_mutation.probability > 0.0 {
        v.push(format!(
            "archive-guided mutation for {} % of the moves",
            s.archive_mutation.probability * 100.0
        ));
    }
    if s.velocity_clamp_multi != s.velocity_clamp {
        v.push(format!(
            "a speed floor of {} of the range (Table 5: {})",
            s.velocity_clamp_multi, s.velocity_clamp
        ));
    }
    if s.velocity_leader_spread > 0.0 {
        v.push(format!(
            "a speed limit of at least {} x the leaders' spread",
            s.velocity_leader_spread
        ));
    }
    if s.pbest_swap > 0.0 {
        v.push(format!(
            "a non-dominated newcomer replaces the personal best with probability {}",
            s.pbest_swap
        ));
    }
    if s.dead_zone.improve_tol > 0.0
        || s.dead_zone.patience_fraction > 0.0
        || s.dead_zone.radius_spread > 0.0
    {
        v.push("dead-zone tests scaled to the run and the swarm (DZIA-PSO, DP-DZIA-PSO)".into());
    }
    if s.dynamic.c_min_multi > 0.0 || s.dynamic.k_multi > 0.0 {
        v.push(format!(
            "Eq. 26 with k = {} and a floor of {} (DP-DZIA-PSO)",
            s.dynamic.k_multi, s.dynamic.c_min_multi
        ));
    }
    v
}

/// Runs the comparison of `base` over `algorithms` x `seeds` at `evals` evaluations each,
/// keeping every run in `dir`; `progress` hears of each run as it ends.
pub fn compare(
    base: &RunConfig,
    algorithms: &[Algorithm],
    seeds: &[u64],
    evals: usize,
    dir: &Path,
    progress: impl FnMut(&str),
) -> anyhow::Result<(Comparison, Vec<RunResult>)> {
    let pair = objectives(base)?;
    let (results, seconds) = all_runs(base, algorithms, seeds, evals, dir, progress)?;
    let (ideal, nadir) = ideal_nadir(&results, pair);
    let runs = run_summaries(&results, &seconds, pair, ideal, nadir);
    let algorithms_summary: Vec<AlgorithmSummary> = algorithms
        .iter()
        .map(|&a| algorithm_summary(&runs, a))
        .collect();
    let tests = pair_tests(&algorithms_summary);
    let verdict = verdict(&algorithms_summary, &tests);
    Ok((
        Comparison {
            base: base.clone(),
            evals,
            seeds: seeds.to_vec(),
            objectives: pair,
            ideal,
            nadir,
            runs,
            algorithms: algorithms_summary,
            tests,
            non_paper: non_paper_strategies(base),
            verdict,
        },
        results,
    ))
}

/// Runs (or reads back) every run, algorithm by algorithm and seed by seed: their results
/// and wall times (0 for a run read back).
fn all_runs(
    base: &RunConfig,
    algorithms: &[Algorithm],
    seeds: &[u64],
    evals: usize,
    dir: &Path,
    mut progress: impl FnMut(&str),
) -> anyhow::Result<(Vec<RunResult>, Vec<f64>)> {
    let mut results = Vec::new();
    let mut seconds = Vec::new();
    for &a in algorithms {
        for &s in seeds {
            let cfg = run_config(base, a, s, evals);
            cfg.validate()
                .with_context(|| format!("{} seed {s}", a.name()))?;
            let d = run_dir(dir, a, s);
            let (r, fresh) = one_run(&cfg, &d).with_context(|| format!("{} seed {s}", a.name()))?;
            progress(&format!(
                "{} seed {s}: {} evaluations, {}",
                a.name(),
                r.evaluations.len(),
                if fresh {
                    format!("{:.1} s", r.run.seconds)
                } else {
                    "read from an earlier run".into()
                }
            ));
            seconds.push(if fresh { r.run.seconds } else { 0.0 });
            results.push(r);
        }
    }
    Ok((results, seconds))
}

/// The ideal and nadir points of the union of all final fronts (in `pair`): the
/// comparison's normalisation.
fn ideal_nadir(results: &[RunResult], pair: [Objective; 2]) -> ([f64; 2], [f64; 2]) {
    let all: Vec<[f64; 2]> = results.iter().flat_map(|r| front_points(r, pair)).collect();
    let (mut ideal, mut nadir) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &all {
        for k in 0..2 {
            ideal[k] = ideal[k].min(p[k]);
            nadir[k] = nadir[k].max(p[k]);
        }
    }
    (ideal, nadir)
}

/// One summary per run, its front's hypervolume under the comparison's normalisation.
fn run_summaries(
    results: &[RunResult],
    seconds: &[f64],
    pair: [Objective; 2],
    ideal: [f64; 2],
    nadir: [f64; 2],
) -> Vec<RunSummary> {
    results
        .iter()
        .zip(seconds)
        .map(|(r, &sec)| {
            let pts: Vec<[f64; 2]> = front_points(r, pair)
                .into_iter()
                .map(|p| normalised(p, ideal, nadir))
                .collect();
            RunSummary {
                algorithm: r.config.swarm.algorithm,
                seed: r.config.seed,
                evaluations: r.evaluations.len(),
                hypervolume: hypervolume_2d(&pts, REFERENCE),
                front_points: r.front.len(),
                mechanisms: r.mechanisms.clone(),
                seconds: sec,
            }
        })
        .collect()
}

/// Algorithm `a`'s runs among `runs`, summarised over the seeds.
fn algorithm_summary(runs: &[RunSummary], a: Algorithm) -> AlgorithmSummary {
    let rs: Vec<&RunSummary> = runs.iter().filter(|r| r.algorithm == a).collect();
    let hv: Vec<f64> = rs.iter().map(|r| r.hypervolume).collect();
    let med = |f: &dyn Fn(&RunSummary) -> f64| median(&rs.iter().map(|r| f(r)).collect::<Vec<_>>());
    AlgorithmSummary {
        algorithm: a,
        median: median(&hv),
        min: hv.iter().copied().fold(f64::INFINITY, f64::min),
        max: hv.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        hypervolumes: hv,
        dead_zone_resets: med(&|r| r.mechanisms.dead_zone_resets as f64),
        population_changes: med(&|r| r.mechanisms.population_changes as f64),
        archive_mutations: med(&|r| r.mechanisms.archive_mutations as f64),
    }
}

/// The rank test of every pair of algorithms, in their order.
fn pair_tests(algorithms: &[AlgorithmSummary]) -> Vec<PairTest> {
    let mut tests = Vec::new();
    for (i, x) in algorithms.iter().enumerate() {
        for y in &algorithms[i + 1..] {
            tests.push(PairTest {
                a: x.algorithm,
                b: y.algorithm,
                test: mann_whitney(&x.hypervolumes, &y.hypervolumes),
            });
        }
    }
    tests
}

/// One line on the paper's claim, DP-DZIA-PSO >= DZIA-PSO > PSO in hypervolume: what the
/// medians say, and whether each step is significant (two-sided Mann-Whitney, p < 0.05).
pub fn verdict(algs: &[AlgorithmSummary], tests: &[PairTest]) -> String {
    let get = |a: Algorithm| algs.iter().find(|s| s.algorithm == a);
    let p = |a: Algorithm, b: Algorithm| {
        tests
            .iter()
            .find(|t| (t.a == a && t.b == b) || (t.a == b && t.b == a))
            .map(|t| t.test.p)
    };
    let (Some(pso), Some(dz), Some(dp)) = (
        get(Algorithm::Pso),
        get(Algorithm::DziaPso),
        get(Algorithm::DpDziaPso),
    ) else {
        return "the claim needs all three algorithms".into();
    };
    let step = |hi: &AlgorithmSummary, lo: &AlgorithmSummary, strict: bool| {
        let ok = if strict {
            hi.median > lo.median
        } else {
            hi.median >= lo.median
        };
        let pv = p(hi.algorithm, lo.algorithm).unwrap_or(f64::NAN);
        (ok, pv)
    };
    let (a_ok, a_p) = step(dp, dz, false);
    let (b_ok, b_p) = step(dz, pso, true);
    let holds = a_ok && b_ok;
    let sig = a_p < 0.05 && b_p < 0.05;
    format!(
        "The paper's claim (DP-DZIA-PSO >= DZIA-PSO > PSO in hypervolume) {} on the medians ({:.4} / {:.4} / {:.4}); DP-DZIA-PSO vs DZIA-PSO p = {:.3}, DZIA-PSO vs PSO p = {:.3}: {}.",
        if holds { "holds" } else { "does not hold" },
        dp.median,
        dz.median,
        pso.median,
        a_p,
        b_p,
        if sig {
            "both differences are significant at 0.05"
        } else {
            "not every difference is significant at 0.05, so these seeds do not settle it"
        }
    )
}

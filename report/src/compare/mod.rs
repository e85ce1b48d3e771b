//! `cosim compare`: PSO, DZIA-PSO and DP-DZIA-PSO on the same study, the same seeds and
//! the same budget in evaluations, judged by the hypervolume of their feasible fronts.
//!
//! Every run is a `cosim run` of its own, kept as `DIR/ALGORITHM-seedS/result.json` with its
//! `front.csv`; a run whose file is there with the same config is read, not run again, so
//! a killed comparison resumes where it stopped with identical results. The hypervolume of each
//! run is that of its final front's feasible points (a run without one scores 0 and is
//! flagged), in the study's two objectives (`StudyConfig::objectives`: ITAE and effort
//! for the paper's study), normalised by an ideal and a nadir point fixed by the study
//! alone ([`scale`]), reference point [`REFERENCE`]: adding a run or a seed changes no
//! other run's value. The same normalisation gives the hypervolume against evaluations
//! (over the feasible evaluations so far).
//!
//! Plain PSO always runs canonically ([`canonical`]): Table 5 and nothing else, whatever
//! `--readings` says; the readings choose how DZIA-PSO and DP-DZIA-PSO run.

mod output;
pub mod scale;
pub mod stats;

pub use output::{markdown, write_figures, FRONTS, HYPERVOLUME, MEDIAN_FRONTS};

use anyhow::Context;
use cosim_controller::objectives::Objective;
use cosim_optimizer::coordinator::{run_study, write_result, RunConfig, RunResult};
use cosim_swarm::metrics::{hypervolume_2d, insert_nondominated};
use cosim_swarm::problem::EvalStatus;
use cosim_swarm::{Algorithm, Mechanisms};
use scale::Normalisation;
use serde::{Deserialize, Serialize};
use stats::{a12, iqr, mann_whitney, median, quantile, Magnitude, RankTest};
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
    /// Normalised hypervolume of the final front's feasible points (0 without one).
    pub hypervolume: f64,
    /// Points on the final front.
    pub front_points: usize,
    /// Whether the run found a feasible controller (`RunResult::feasible`).
    pub feasible: bool,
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
    /// First quartile (type 7, [`stats::quantile`]).
    pub q1: f64,
    /// Third quartile.
    pub q3: f64,
    /// `q3 - q1`.
    pub iqr: f64,
    /// Runs that found no feasible controller (they score 0).
    pub infeasible_runs: usize,
    /// The median run and its points A, B, C.
    pub median_run: Option<MedianRun>,
    /// Median dead-zone re-initialisations per run.
    pub dead_zone_resets: f64,
    /// Median population changes per run.
    pub population_changes: f64,
    /// Median archive-guided mutations per run.
    pub archive_mutations: f64,
}

/// One chosen point of a median run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PointRow {
    /// `A`, `B` or `C`.
    pub role: String,
    /// What the role stands for (`best tracking`, `middle`, `least effort`).
    pub meaning: String,
    /// Its values of the comparison's two objectives.
    pub objectives: [f64; 2],
    /// Its largest tool deviation (mm).
    pub max_tool_deviation_mm: f64,
    /// Whether it meets the study's constraints.
    pub feasible: bool,
}

/// The run of an algorithm whose hypervolume is the median of its runs (for an even
/// count the lower middle; equal hypervolumes in seed order).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MedianRun {
    /// Its seed.
    pub seed: u64,
    /// Its hypervolume.
    pub hypervolume: f64,
    /// Points A, B, C of its front (`cosim_report::points::select`).
    pub points: Vec<PointRow>,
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
    /// Vargha-Delaney A12 of `a` over `b`: the probability that a run of `a` has the
    /// greater hypervolume than one of `b`, ties half.
    pub a12: f64,
    /// Its conventional reading.
    pub magnitude: Magnitude,
    /// The verdict on the pair, in words.
    pub reading: String,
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
    /// The ideal point of the normalisation (in `objectives`), fixed by the study alone
    /// (see [`scale`] and `normalisation`).
    pub ideal: [f64; 2],
    /// The nadir point.
    pub nadir: [f64; 2],
    /// How `ideal` and `nadir` were fixed, with the baseline controller's evaluation.
    pub normalisation: Normalisation,
    /// How PSO ran ([`canonical`]), in words.
    pub pso: String,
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

/// The config plain PSO runs in a comparison: `config` under the paper's readings, so
/// Table 5 alone (inertia 0.6, c1 = c2 = 1.5, speed limit 0.08 of each range, turbulence
/// 0.07) and none of the project's extra strategies (no archive-guided mutation, no speed
/// floor or leader-spread limit, no personal-best swap), whatever `--readings` chose for
/// the other two. Other algorithms are returned as they are.
pub fn canonical(mut config: RunConfig) -> RunConfig {
    config.swarm = config.swarm.canonical();
    config
}

/// The config of one run: `base` with the algorithm, the seed and a budget of exactly
/// `evals` evaluations (no iteration limit); PSO [`canonical`].
pub fn run_config(base: &RunConfig, algorithm: Algorithm, seed: u64, evals: usize) -> RunConfig {
    let mut c = base.clone();
    c.swarm.algorithm = algorithm;
    c.seed = seed;
    c.swarm.max_evals = Some(evals);
    c.swarm.iterations = None;
    canonical(c)
}

/// Where run `(algorithm, seed)` keeps its result.
pub fn run_dir(dir: &Path, algorithm: Algorithm, seed: u64) -> PathBuf {
    dir.join(format!("{}-seed{seed}", algorithm.name()))
}

/// Runs (or reads back) one run; `fresh` says which.
fn one_run(config: &RunConfig, dir: &Path) -> anyhow::Result<(RunResult, bool)> {
    let path = dir.join("result.json");
    if let Ok(text) = cosim_model::files::read_text(
        &path,
        cosim_model::files::MAX_RESULT_BYTES,
        "a result.json",
        "give the comparison its own output directory",
    ) {
        // A file of a newer format is not ours to overwrite.
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) {
            cosim_optimizer::coordinator::format::RESULT
                .of_json(&v)
                .map_err(anyhow::Error::msg)
                .with_context(|| path.display().to_string())?;
        }
        if let Ok(r) = RunResult::from_json(&text) {
            if serde_json::to_value(&r.config)? == serde_json::to_value(config)? {
                write_front_csv(&r, dir)?;
                return Ok((r, false));
            }
        }
    }
    let r = run_study(config, |_| {})?;
    write_result(&r, dir)?;
    write_front_csv(&r, dir)?;
    Ok((r, true))
}

/// Writes the run's `front.csv` beside its `result.json` (the table `cosim run` writes):
/// small enough to keep with a comparison, and enough to recompute its hypervolumes.
fn write_front_csv(r: &RunResult, dir: &Path) -> anyhow::Result<()> {
    let dof = cosim_optimizer::coordinator::study_arm(&r.config)?.dof();
    crate::files::write_front(r, &crate::points::select(r), dof, &dir.join("front.csv"))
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

/// The feasible points of `r`'s final front, in `objectives`.
pub fn feasible_front(r: &RunResult, objectives: [Objective; 2]) -> Vec<[f64; 2]> {
    r.front
        .iter()
        .filter(|b| b.is_feasible())
        .map(|b| pair(&b.objectives, objectives))
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect()
}

/// `p` mapped by `ideal` (to 0) and `nadir` (to 1), per objective.
pub(crate) fn normalised(p: [f64; 2], ideal: [f64; 2], nadir: [f64; 2]) -> [f64; 2] {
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

/// Hypervolume of the non-dominated feasible evaluations so far (in `objectives`), at
/// every `step` evaluations and at the end, under the comparison's normalisation.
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
        if e.status == EvalStatus::Ok && e.violation <= 0.0 {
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
    let norm = scale::normalisation(base, pair);
    let (ideal, nadir) = (norm.ideal, norm.nadir);
    let runs = run_summaries(&results, &seconds, pair, ideal, nadir);
    let algorithms_summary: Vec<AlgorithmSummary> = algorithms
        .iter()
        .map(|&a| algorithm_summary(&runs, &results, pair, a))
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
            normalisation: norm,
            pso: pso_description(base),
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
            let pts: Vec<[f64; 2]> = feasible_front(r, pair)
                .into_iter()
                .map(|p| normalised(p, ideal, nadir))
                .collect();
            RunSummary {
                algorithm: r.config.swarm.algorithm,
                seed: r.config.seed,
                evaluations: r.evaluations.len(),
                hypervolume: hypervolume_2d(&pts, REFERENCE),
                front_points: r.front.len(),
                feasible: r.feasible,
                mechanisms: r.mechanisms.clone(),
                seconds: sec,
            }
        })
        .collect()
}

/// How PSO runs in a comparison of `base` ([`canonical`]), in words.
pub fn pso_description(base: &RunConfig) -> String {
    let s = canonical(run_config(base, Algorithm::Pso, 0, 1))
        .swarm
        .effective();
    format!(
        "canonical (Table 5 alone, whatever the readings): inertia {}, c1 {}, c2 {}, speed limit {} of each range, turbulence {}; no archive-guided mutation, no speed floor, no personal-best swap",
        s.inertia, s.c1, s.c2, s.velocity_clamp, s.mutation_probability
    )
}

/// The median run of `runs` (for an even count the lower middle): sorted by hypervolume,
/// equal ones by seed.
pub fn median_index(runs: &[&RunSummary]) -> Option<usize> {
    let mut idx: Vec<usize> = (0..runs.len()).collect();
    idx.sort_by(|&i, &j| {
        runs[i]
            .hypervolume
            .total_cmp(&runs[j].hypervolume)
            .then(runs[i].seed.cmp(&runs[j].seed))
    });
    idx.get(runs.len().checked_sub(1)? / 2).copied()
}

/// Points A, B, C of `r` in `pair`.
fn point_rows(r: &RunResult, pair_: [Objective; 2]) -> Vec<PointRow> {
    crate::points::select(r)
        .into_iter()
        .map(|c| PointRow {
            role: c.role.letter().into(),
            meaning: c.meaning.into(),
            objectives: pair(&c.point.objectives, pair_),
            max_tool_deviation_mm: c.point.objectives[Objective::MaxToolDeviation],
            feasible: c.point.is_feasible(),
        })
        .collect()
}

/// Algorithm `a`'s runs among `runs` (with their `results`, in the same order),
/// summarised over the seeds.
fn algorithm_summary(
    runs: &[RunSummary],
    results: &[RunResult],
    pair_: [Objective; 2],
    a: Algorithm,
) -> AlgorithmSummary {
    let (rs, res): (Vec<&RunSummary>, Vec<&RunResult>) = runs
        .iter()
        .zip(results)
        .filter(|(r, _)| r.algorithm == a)
        .unzip();
    let hv: Vec<f64> = rs.iter().map(|r| r.hypervolume).collect();
    let med = |f: &dyn Fn(&RunSummary) -> f64| median(&rs.iter().map(|r| f(r)).collect::<Vec<_>>());
    let median_run = median_index(&rs).map(|i| MedianRun {
        seed: rs[i].seed,
        hypervolume: rs[i].hypervolume,
        points: point_rows(res[i], pair_),
    });
    AlgorithmSummary {
        algorithm: a,
        median: median(&hv),
        min: hv.iter().copied().fold(f64::INFINITY, f64::min),
        max: hv.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        q1: quantile(&hv, 0.25),
        q3: quantile(&hv, 0.75),
        iqr: iqr(&hv),
        infeasible_runs: rs.iter().filter(|r| !r.feasible).count(),
        median_run,
        hypervolumes: hv,
        dead_zone_resets: med(&|r| r.mechanisms.dead_zone_resets as f64),
        population_changes: med(&|r| r.mechanisms.population_changes as f64),
        archive_mutations: med(&|r| r.mechanisms.archive_mutations as f64),
    }
}

/// The significance level of the verdicts (two-sided).
pub const ALPHA: f64 = 0.05;

/// The verdict on `a` against `b` in words, from A12 and the two-sided p.
pub fn pair_reading(a: Algorithm, b: Algorithm, a12: f64, p: f64) -> String {
    let m = Magnitude::of(a12);
    if !a12.is_finite() {
        return format!("{} vs {}: no runs to compare", a.name(), b.name());
    }
    let (hi, lo, share) = if a12 >= 0.5 {
        (a, b, a12)
    } else {
        (b, a, 1.0 - a12)
    };
    if m == Magnitude::Negligible {
        return format!(
            "{} and {} are alike (A12 = {a12:.2}, negligible; p = {p:.3})",
            a.name(),
            b.name()
        );
    }
    format!(
        "{} beats {} in {:.0} % of the pairs of runs (A12 of {} over {} = {a12:.2}, {} effect), {}",
        hi.name(),
        lo.name(),
        share * 100.0,
        a.name(),
        b.name(),
        m.name(),
        if p < ALPHA {
            format!("significant (p = {p:.3} < {ALPHA})")
        } else {
            format!("not significant (p = {p:.3})")
        }
    )
}

/// The rank test of every pair of algorithms, in their order.
fn pair_tests(algorithms: &[AlgorithmSummary]) -> Vec<PairTest> {
    let mut tests = Vec::new();
    for (i, x) in algorithms.iter().enumerate() {
        for y in &algorithms[i + 1..] {
            let test = mann_whitney(&x.hypervolumes, &y.hypervolumes);
            let e = a12(&x.hypervolumes, &y.hypervolumes);
            tests.push(PairTest {
                a: x.algorithm,
                b: y.algorithm,
                test,
                a12: e,
                magnitude: Magnitude::of(e),
                reading: pair_reading(x.algorithm, y.algorithm, e, test.p),
            });
        }
    }
    tests
}

/// How one step of the paper's claim (`hi` above `lo`) fares: `Some(true)` supported
/// (A12 of `hi` over `lo` above one half, not negligible, p < [`ALPHA`]), `Some(false)`
/// contradicted (the same the other way), `None` unsettled.
fn step(tests: &[PairTest], hi: Algorithm, lo: Algorithm) -> (Option<bool>, f64, f64) {
    let Some(t) = tests
        .iter()
        .find(|t| (t.a == hi && t.b == lo) || (t.a == lo && t.b == hi))
    else {
        return (None, f64::NAN, f64::NAN);
    };
    let e = if t.a == hi { t.a12 } else { 1.0 - t.a12 };
    let settled = t.test.p < ALPHA && Magnitude::of(e) != Magnitude::Negligible;
    (settled.then_some(e > 0.5), e, t.test.p)
}

/// One paragraph on the paper's claim, DP-DZIA-PSO > DZIA-PSO > PSO in hypervolume: each
/// step by A12 and the two-sided Mann-Whitney p, and the claim as a whole (supported if
/// both steps are, contradicted if either is contradicted, else unsettled).
pub fn verdict(algs: &[AlgorithmSummary], tests: &[PairTest]) -> String {
    let get = |a: Algorithm| algs.iter().find(|s| s.algorithm == a);
    let (Some(pso), Some(dz), Some(dp)) = (
        get(Algorithm::Pso),
        get(Algorithm::DziaPso),
        get(Algorithm::DpDziaPso),
    ) else {
        return "the claim needs all three algorithms".into();
    };
    let (s1, e1, p1) = step(tests, Algorithm::DpDziaPso, Algorithm::DziaPso);
    let (s2, e2, p2) = step(tests, Algorithm::DziaPso, Algorithm::Pso);
    let word = |s: Option<bool>| match s {
        Some(true) => "supported",
        Some(false) => "contradicted",
        None => "not settled",
    };
    let whole = match (s1, s2) {
        (Some(true), Some(true)) => "is supported",
        (Some(false), _) | (_, Some(false)) => "is contradicted",
        _ => "is not settled by these seeds",
    };
    format!(
        "The paper's claim (DP-DZIA-PSO > DZIA-PSO > PSO in hypervolume) {whole}: medians {:.4} / {:.4} / {:.4}; DP-DZIA-PSO over DZIA-PSO A12 = {e1:.2} ({}), p = {p1:.3}: {}; DZIA-PSO over PSO A12 = {e2:.2} ({}), p = {p2:.3}: {}.",
        dp.median,
        dz.median,
        pso.median,
        Magnitude::of(e1).name(),
        word(s1),
        Magnitude::of(e2).name(),
        word(s2),
    )
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use cosim_swarm::Readings;

    fn summary(seed: u64, hypervolume: f64) -> RunSummary {
        RunSummary {
            algorithm: Algorithm::Pso,
            seed,
            evaluations: 1,
            hypervolume,
            front_points: 1,
            feasible: true,
            mechanisms: Mechanisms::default(),
            seconds: 0.0,
        }
    }

    #[test]
    fn the_median_run_is_the_lower_middle() {
        let runs = [
            summary(1, 0.4),
            summary(2, 0.1),
            summary(3, 0.3),
            summary(4, 0.2),
        ];
        let refs: Vec<&RunSummary> = runs.iter().collect();
        // Sorted 0.1 (2), 0.2 (4), 0.3 (3), 0.4 (1): the lower middle is seed 4.
        assert_eq!(refs[median_index(&refs).unwrap()].seed, 4);
        let odd: Vec<&RunSummary> = runs[..3].iter().collect();
        assert_eq!(odd[median_index(&odd).unwrap()].seed, 3);
        // Equal hypervolumes: seed order.
        let tie = [summary(7, 0.5), summary(5, 0.5)];
        let refs: Vec<&RunSummary> = tie.iter().collect();
        assert_eq!(refs[median_index(&refs).unwrap()].seed, 5);
        assert_eq!(median_index(&[]), None);
    }

    #[test]
    fn pso_runs_canonically_whatever_the_readings() {
        let base = RunConfig::preset("quick").unwrap();
        assert_eq!(base.swarm.readings, Readings::Tuned);
        let pso = run_config(&base, Algorithm::Pso, 1, 100).swarm.effective();
        assert_eq!(pso.archive_mutation.probability, 0.0);
        assert_eq!(pso.pbest_swap, 0.0);
        assert_eq!(pso.velocity_clamp_multi, pso.velocity_clamp);
        assert_eq!(pso.velocity_leader_spread, 0.0);
        assert_eq!((pso.inertia, pso.c1, pso.c2), (0.6, 1.5, 1.5));
        assert_eq!(pso.velocity_clamp, 0.08);
        // The other two keep the readings asked for.
        for a in [Algorithm::DziaPso, Algorithm::DpDziaPso] {
            assert_eq!(run_config(&base, a, 1, 100).swarm.readings, Readings::Tuned);
        }
        assert!(pso_description(&base).starts_with("canonical"));
    }

    fn algs(hv: [&[f64]; 3]) -> (Vec<AlgorithmSummary>, Vec<PairTest>) {
        let mut runs = Vec::new();
        for (a, h) in Algorithm::ALL.iter().zip(hv) {
            for (i, &v) in h.iter().enumerate() {
                runs.push(RunSummary {
                    algorithm: *a,
                    ..summary(i as u64 + 1, v)
                });
            }
        }
        let results: Vec<RunResult> = Vec::new();
        let s: Vec<AlgorithmSummary> = Algorithm::ALL
            .iter()
            .map(|&a| {
                let rs: Vec<&RunSummary> = runs.iter().filter(|r| r.algorithm == a).collect();
                let hv: Vec<f64> = rs.iter().map(|r| r.hypervolume).collect();
                AlgorithmSummary {
                    algorithm: a,
                    median: median(&hv),
                    min: 0.0,
                    max: 0.0,
                    q1: 0.0,
                    q3: 0.0,
                    iqr: 0.0,
                    infeasible_runs: 0,
                    median_run: None,
                    hypervolumes: hv,
                    dead_zone_resets: 0.0,
                    population_changes: 0.0,
                    archive_mutations: 0.0,
                }
            })
            .collect();
        let _ = results;
        let t = pair_tests(&s);
        (s, t)
    }

    #[test]
    fn verdicts_in_words() {
        let pso: &[f64] = &[0.1, 0.2, 0.3, 0.4, 0.5];
        let dz: &[f64] = &[0.6, 0.7, 0.8, 0.9, 1.0];
        let dp: &[f64] = &[1.1, 1.11, 1.12, 1.13, 1.14];
        let (s, t) = algs([pso, dz, dp]);
        // Separated 5 vs 5: A12 1, p = 2/252.
        let v = verdict(&s, &t);
        assert!(v.contains("is supported"), "{v}");
        let dz_pso = t
            .iter()
            .find(|t| t.a == Algorithm::Pso && t.b == Algorithm::DziaPso)
            .unwrap();
        assert_eq!(dz_pso.a12, 0.0);
        assert_eq!(dz_pso.magnitude, Magnitude::Large);
        assert!(
            dz_pso
                .reading
                .starts_with("dzia-pso beats pso in 100 % of the pairs"),
            "{}",
            dz_pso.reading
        );
        assert!(
            dz_pso.reading.contains("significant (p = 0.008"),
            "{}",
            dz_pso.reading
        );
        // Equal samples: alike, unsettled.
        let (s, t) = algs([pso, pso, pso]);
        let v = verdict(&s, &t);
        assert!(v.contains("not settled"), "{v}");
        assert!(t[0].reading.contains("alike"), "{}", t[0].reading);
        // PSO clearly best: contradicted.
        let (s, t) = algs([dp, dz, pso]);
        assert!(verdict(&s, &t).contains("is contradicted"));
    }
}

//! `cosim eval`: evaluate given controller parameters once and print the objectives.
//!
//! With `--params-file DIR/result.json` it evaluates that run's best controller under
//! that run's study (the `config` inside the file, flags on top): the objectives it
//! prints are the `best.objectives` of the file.

use super::study_args::StudyArgs;
use anyhow::Context;
use clap::Args;
use cosim_optimizer::coordinator::{
    ensemble_setup, interrupt, study_arm, study_bounds, ArmStudy, Ensemble, RunConfig,
};
use std::path::PathBuf;

/// `cosim eval` arguments.
#[derive(Debug, Clone, Args)]
pub struct EvalArgs {
    /// The study: preset, config file, flags.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Parameters, comma-separated (PID: kp,ki,kd per joint; fuzzy PID: its layout, see
    /// `cosim fuzzy export`).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        conflicts_with = "params_file"
    )]
    pub params: Option<Vec<f64>>,
    /// JSON file with `{"params": [...]}`, or a result.json: its `best` is evaluated
    /// under its own study (its `config`; flags override it, `--preset` and `--config`
    /// do not apply).
    #[arg(long, value_name = "FILE")]
    pub params_file: Option<PathBuf>,
    /// Evaluate on plant variants drawn from this seed instead of the study's
    /// (`study.robust.seed`): a held-out set the controller was not tuned on. Prints each
    /// measure's min, median and max over them and the share of feasible variants.
    #[arg(long, value_name = "S")]
    pub variants_seed: Option<u64>,
    /// Number of variants to evaluate on (default: the study's `study.robust.variants`, or
    /// 100 with --variants-seed when the study has none).
    #[arg(long, value_name = "N", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_model::variant::MAX_VARIANTS as u64))]
    pub variants: Option<usize>,
    /// Take the perturbations (`[study.robust]`) from this config file or result.json
    /// instead of the study's: how a controller tuned on the nominal plant is scored on
    /// the variants of a robust study.
    #[arg(long, value_name = "FILE")]
    pub variants_of: Option<PathBuf>,
    /// Evaluate on the nominal plant alone, even if the study scores on variants: what a
    /// robustly tuned controller costs on the arm it was designed for.
    #[arg(long, conflicts_with_all = ["variants_seed", "variants", "variants_of"])]
    pub nominal: bool,
    /// On variants: also draw the tool deviation on every variant into this PNG (the
    /// episodes replayed in-process).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
}

/// The `[study.robust]` of a config file (TOML) or a result.json.
fn robust_of(path: &std::path::Path) -> anyhow::Result<cosim_model::variant::Robust> {
    let text = read_params_text(path).with_context(|| format!("reading {}", path.display()))?;
    let study = if path.extension().is_some_and(|e| e == "json") {
        let v: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{} is not JSON", path.display()))?;
        v.get("config").and_then(|c| c.get("study")).cloned()
    } else {
        let v: toml::Value =
            toml::from_str(&text).with_context(|| format!("{} is not TOML", path.display()))?;
        v.get("study")
            .map(serde_json::to_value)
            .transpose()
            .with_context(|| path.display().to_string())?
    };
    let robust = study
        .and_then(|s| s.get("robust").cloned())
        .with_context(|| format!("{} has no [study.robust] table", path.display()))?;
    let robust: cosim_model::variant::Robust = serde_json::from_value(robust)
        .with_context(|| format!("{}: its [study.robust]", path.display()))?;
    robust.validate().map_err(anyhow::Error::msg)?;
    Ok(robust)
}

/// The text of a parameter file (`{"params": [...]}`, or a run's result.json), read
/// bounded: `eval --params-file` and `fuzzy export --params` take the same files.
pub fn read_params_text(path: &std::path::Path) -> std::io::Result<String> {
    cosim_model::files::read_text(
        path,
        cosim_model::files::MAX_RESULT_BYTES,
        "a parameter file",
        "give a JSON file with {\"params\": [...]} or a run's result.json",
    )
}

/// The parameters in the file, and the run config if it is a result.json.
fn params_from_file(path: &std::path::Path) -> anyhow::Result<(Vec<f64>, Option<RunConfig>)> {
    let text = read_params_text(path).with_context(|| format!("reading {}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", path.display()))?;
    if v.get("config").is_some() {
        // A result.json: one of a newer format is refused, saying which this build reads.
        cosim_optimizer::coordinator::format::RESULT
            .of_json(&v)
            .map_err(anyhow::Error::msg)
            .with_context(|| path.display().to_string())?;
    }
    let params = v
        .get("params")
        .or_else(|| v.get("best").and_then(|b| b.get("params")));
    let Some(serde_json::Value::Array(items)) = params else {
        anyhow::bail!(
            "{}: expected {{\"params\": [numbers]}} or a result.json with best.params",
            path.display()
        );
    };
    let params = items
        .iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .with_context(|| format!("{}: params[{i}] is not a number", path.display()))
        })
        .collect::<anyhow::Result<Vec<f64>>>()?;
    let config = match v.get("config") {
        Some(c) => Some(
            serde_json::from_value::<RunConfig>(c.clone()).with_context(|| {
                format!(
                    "{}: its `config` is not a run config of this cosim version",
                    path.display()
                )
            })?,
        ),
        None => None,
    };
    Ok((params, config))
}

/// Evaluates the parameters and prints one JSON object.
pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let out = evaluate(args)?;
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// Evaluates the parameters: the JSON object `cosim eval` prints (every measure of the
/// episode, the minimised objectives, the violation, feasibility and status).
pub fn evaluate(args: EvalArgs) -> anyhow::Result<serde_json::Value> {
    let (params, config) = match (&args.params, &args.params_file) {
        (Some(p), _) => (p.clone(), args.study.to_config()?),
        (None, Some(path)) => match params_from_file(path)? {
            (p, Some(run)) => {
                anyhow::ensure!(
                    args.study.preset.is_none() && args.study.config.is_none(),
                    "{} is a result.json: it is evaluated under its own study; drop --preset and --config (flags still apply)",
                    path.display()
                );
                (p, args.study.apply(run)?)
            }
            (p, None) => (p, args.study.to_config()?),
        },
        (None, None) => anyhow::bail!("give --params p1,p2,... or --params-file FILE"),
    };
    let mut config = config;
    config.ensemble.workers = 1;
    if args.nominal {
        config.study.robust = cosim_model::variant::Robust::default();
    }
    if let Some(path) = &args.variants_of {
        let study = &config.study.robust;
        config.study.robust = cosim_model::variant::Robust {
            variants: study.variants,
            seed: study.seed,
            aggregate: study.aggregate,
            ..robust_of(path)?
        };
    }
    let on_variants =
        args.variants_seed.is_some() || args.variants.is_some() || args.variants_of.is_some();
    if on_variants {
        let seed = args.variants_seed.unwrap_or(config.study.robust.seed);
        config = cosim_optimizer::coordinator::robust::held_out(
            &config,
            seed,
            args.variants.unwrap_or(0),
        );
        config.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    if let Some(note) = config.study.gravity_note() {
        eprintln!("note: {note}");
    }
    let arm = study_arm(&config)?;
    let bounds = study_bounds(&config, &arm);
    let layout = match config.study.controller {
        cosim_optimizer::coordinator::ControllerChoice::Pid => {
            format!("{} joints x kp,ki,kd", arm.dof())
        }
        cosim_optimizer::coordinator::ControllerChoice::FuzzyPid => {
            "the fuzzy-PID layout of study.fuzzy".to_string()
        }
    };
    anyhow::ensure!(
        params.len() == bounds.len(),
        "expected {} parameters for arm `{}` ({layout}), got {}",
        bounds.len(),
        arm.name,
        params.len()
    );
    for (i, (p, b)) in params.iter().zip(&bounds).enumerate() {
        anyhow::ensure!(
            p.is_finite() && *p >= 0.0,
            "parameter {i} is {p}: gains must be finite and >= 0"
        );
        if *p < b.lo || *p > b.hi {
            eprintln!(
                "note: parameter {i} = {} lies outside the search bounds [{}, {}]",
                cosim_model::show(*p),
                cosim_model::show(b.lo),
                cosim_model::show(b.hi)
            );
        }
    }
    interrupt::install_handler();
    let (setup, reference) = ensemble_setup(&config, &arm)?;
    let mut ensemble = Ensemble::start(&setup)?;
    if config.ensemble.has_hosts() {
        cosim_optimizer::coordinator::connect_hosts(
            &mut ensemble,
            &config,
            &arm,
            &setup,
            cosim_optimizer::coordinator::remote::HostsView::default(),
        )?;
    }
    let mut study = ArmStudy::new(&config, arm, reference, &mut ensemble);
    let per_variant = study
        .evaluate_on_variants(std::slice::from_ref(&params))?
        .into_iter()
        .next()
        .context("no result")?;
    drop(study);
    ensemble.close();
    let outcome = if config.study.robust.is_on() {
        cosim_optimizer::coordinator::robust::aggregate(&config, &per_variant)
    } else {
        per_variant.first().cloned().context("no result")?
    };
    // Every measure of the episode, which of them the study minimises (in the swarm's
    // order), and how far it is from the study's constraints (0: it meets them).
    let out = serde_json::json!({
        "params": params,
        "objectives": outcome.objectives,
        "minimised": config.study.objectives(),
        "violation": outcome.violation,
        "feasible": outcome.violation <= 0.0,
        "status": outcome.status,
    });
    let mut out = out;
    if config.study.robust.is_on() {
        let r = &config.study.robust;
        out["aggregate"] = serde_json::json!(r.aggregate.to_string());
        out["variants"] = serde_json::to_value(
            cosim_optimizer::coordinator::robust::VariantSummary::of(r.seed, &per_variant),
        )?;
        if let Some(path) = &args.plot {
            let arm = study_arm(&config)?;
            let (_, devs) = cosim_report::robust::on_variants(
                &config,
                &params,
                &config.study.lane_variants(&arm),
            )?;
            let title = format!("Tool deviation, variants of seed {}", r.seed);
            cosim_report::robust::variants_figure(
                path,
                &title,
                &devs,
                config.study.constraints.max_tool_deviation_mm,
            )?;
        }
        out["per_variant"] = per_variant
            .iter()
            .map(|p| {
                serde_json::json!({
                    "objectives": p.objectives,
                    "violation": p.violation,
                    "status": p.status,
                })
            })
            .collect();
    }
    Ok(out)
}

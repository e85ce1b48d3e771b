//! `cosim fuzzy`: evaluate a FIS, draw its control surfaces, export an optimised one.

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use cosim_controller::fuzzy::{default_fis, load_fis, save_fis, Fis};
use cosim_controller::params::ParamsFile;
use cosim_figures::{draw_heat_map, save_png, HeatMap, Style};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// The `cosim fuzzy` subcommands.
#[derive(Debug, Subcommand)]
pub enum FuzzyCommand {
    /// Evaluate a FIS on JSON lines read from stdin: `{"e": x, "ec": y}` in,
    /// `{"e": x, "ec": y, "dkp": a, "dki": b, "dkd": c}` out (keys are the FIS's variable
    /// names, outputs in lower case).
    Eval {
        /// FIS file (TOML); default: the built-in FIS of the paper (Table 2).
        #[arg(long)]
        fis: Option<PathBuf>,
    },
    /// Draw the control surfaces (one heat map PNG per output over the two inputs) and
    /// write the grid as `surface.csv`.
    Surface {
        /// FIS file (TOML) with two inputs; default: the built-in FIS.
        #[arg(long)]
        fis: Option<PathBuf>,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Grid points per input (2 to 1001).
        #[arg(long, default_value_t = 121, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..=1001))]
        points: usize,
    },
    /// Turn a tuned fuzzy PID into a FIS file and print its scale factors, base gains,
    /// placement (Table 6) and rule table (Tables 7-9 layout). Reads a run's `result.json`
    /// (its best, or with `--front N` point N of its front, decoded with the run's fuzzy
    /// layout), or a parameter file `{"params": [...], "layout": {...}}`.
    Export {
        /// A run's `result.json`, or a parameter file (JSON).
        #[arg(long)]
        params: PathBuf,
        /// With a `result.json`: export point N (from 0) of the run's front instead of its
        /// best.
        #[arg(long, value_name = "N")]
        front: Option<usize>,
        /// Where to write the FIS (TOML); default: beside the input, `.fis.toml` (with a
        /// front point, `.front<N>.fis.toml`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Runs a `cosim fuzzy` subcommand.
pub fn run(cmd: FuzzyCommand) -> Result<()> {
    match cmd {
        FuzzyCommand::Eval { fis } => {
            let fis = fis_from(fis.as_deref())?;
            let stdin = std::io::stdin();
            let stdout = std::io::stdout();
            eval_lines(&fis, stdin.lock(), &mut stdout.lock())
        }
        FuzzyCommand::Surface { fis, out, points } => {
            let fis = fis_from(fis.as_deref())?;
            surface(&fis, &out, points)
        }
        FuzzyCommand::Export { params, front, out } => export(&params, front, out.as_deref()),
    }
}

fn fis_from(path: Option<&Path>) -> Result<Fis> {
    match path {
        Some(p) => Ok(load_fis(p)?),
        None => Ok(default_fis()),
    }
}

/// Evaluates JSON lines; blank lines are skipped.
pub fn eval_lines(fis: &Fis, input: impl BufRead, out: &mut impl Write) -> Result<()> {
    let engine = fis.compile();
    let n_in = fis.inputs().len();
    let mut x = vec![0.0; n_in];
    let mut y = vec![0.0; fis.outputs().len()];
    let names: Vec<&str> = fis.inputs().iter().map(|v| v.name.as_str()).collect();
    let out_names: Vec<String> = fis
        .outputs()
        .iter()
        .map(|v| v.name.to_lowercase())
        .collect();
    for (k, line) in input.lines().enumerate() {
        let n = k + 1;
        let line = line.with_context(|| format!("stdin line {n}: could not read"))?;
        if line.trim().is_empty() {
            continue;
        }
        let obj: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&line)
            .with_context(|| {
                format!("stdin line {n}: expected a JSON object like {{\"e\": 0.1, \"ec\": -0.2}}")
            })?;
        for (i, name) in names.iter().enumerate() {
            x[i] = match obj.get(*name) {
                Some(v) => v.as_f64().with_context(|| {
                    format!("stdin line {n}: `{name}` must be a number, got {v}")
                })?,
                None => bail!("stdin line {n}: missing `{name}` (the FIS inputs are {names:?})"),
            };
        }
        engine.infer(&x, &mut y);
        let mut s = String::from("{");
        for (i, name) in names.iter().enumerate() {
            s += &format!(
                "{}: {}, ",
                serde_json::Value::from(*name),
                serde_json::Value::from(x[i])
            );
        }
        for (o, name) in out_names.iter().enumerate() {
            let sep = if o + 1 == out_names.len() { "}" } else { ", " };
            s += &format!(
                "{}: {}{sep}",
                serde_json::Value::from(name.as_str()),
                serde_json::Value::from(y[o])
            );
        }
        writeln!(out, "{s}")?;
    }
    Ok(())
}

fn surface(fis: &Fis, dir: &Path, points: usize) -> Result<()> {
    if fis.inputs().len() != 2 {
        bail!(
            "a control surface needs a FIS with 2 inputs, this one has {}",
            fis.inputs().len()
        );
    }
    if points < 2 {
        bail!("--points must be >= 2");
    }
    std::fs::create_dir_all(dir).with_context(|| format!("could not create {}", dir.display()))?;
    let engine = fis.compile();
    let (u, v) = (&fis.inputs()[0], &fis.inputs()[1]);
    let axis = |lo: f64, hi: f64| -> Vec<f64> {
        (0..points)
            .map(|k| lo + (hi - lo) * k as f64 / (points - 1) as f64)
            .collect()
    };
    let (xs, ys) = (axis(u.min, u.max), axis(v.min, v.max));
    let n_out = fis.outputs().len();
    let mut grid = vec![vec![0.0; points * points]; n_out];
    let mut y = vec![0.0; n_out];
    let csv_path = dir.join("surface.csv");
    let mut w = csv::Writer::from_path(&csv_path)
        .with_context(|| format!("could not write {}", csv_path.display()))?;
    let mut header = vec![u.name.clone(), v.name.clone()];
    header.extend(fis.outputs().iter().map(|o| o.name.to_lowercase()));
    w.write_record(&header)?;
    for (j, &ey) in ys.iter().enumerate() {
        for (i, &ex) in xs.iter().enumerate() {
            engine.infer(&[ex, ey], &mut y);
            let mut rec = vec![ex.to_string(), ey.to_string()];
            for o in 0..n_out {
                grid[o][j * points + i] = y[o];
                rec.push(y[o].to_string());
            }
            w.write_record(&rec)?;
        }
    }
    w.flush()?;
    let style = Style::default().with_size(760, 620);
    for (o, var) in fis.outputs().iter().enumerate() {
        let path = dir.join(format!("{}.png", var.name));
        let map = HeatMap {
            caption: format!("{}({}, {})", var.name, u.name, v.name),
            x_desc: u.name.clone(),
            y_desc: v.name.clone(),
            z_desc: var.name.clone(),
            xs: xs.clone(),
            ys: ys.clone(),
            z: std::mem::take(&mut grid[o]),
            range: (var.min, var.max),
        };
        save_png(&path, style.size, |area| draw_heat_map(area, &map, &style))
            .with_context(|| format!("could not draw {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    println!("wrote {}", csv_path.display());
    Ok(())
}

fn export(params: &Path, front: Option<usize>, out: Option<&Path>) -> Result<()> {
    let text = crate::eval::read_params_text(params)
        .with_context(|| format!("could not read {}", params.display()))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not valid JSON", params.display()))?;
    let file = if is_run_result(&value) {
        cosim_optimizer::coordinator::format::RESULT
            .of_json(&value)
            .map_err(anyhow::Error::msg)
            .with_context(|| params.display().to_string())?;
        params_of_run(&value, front).with_context(|| params.display().to_string())?
    } else {
        if front.is_some() {
            bail!(
                "{}: --front needs a run's result.json (with `config` and `front`), not a parameter file",
                params.display()
            );
        }
        serde_json::from_value::<ParamsFile>(value).with_context(|| {
            format!(
                "{}: expected a run's result.json or {{\"params\": [...], \"layout\": {{...}}}}",
                params.display()
            )
        })?
    };
    let layout = file
        .layout()
        .with_context(|| params.display().to_string())?;
    let design = layout
        .decode_design(&file.params)
        .with_context(|| params.display().to_string())?;
    let fis = design.fis.build().context("the decoded FIS is invalid")?;
    let out = match (out, front) {
        (Some(p), _) => p.to_path_buf(),
        (None, Some(n)) => params.with_extension(format!("front{n}.fis.toml")),
        (None, None) => params.with_extension("fis.toml"),
    };
    save_fis(&fis, &out)?;
    // write! rather than print!: a closed pipe (`| head`) is an error, not a panic.
    let mut stdout = std::io::stdout().lock();
    write!(
        stdout,
        "{}",
        cosim_controller::params::design_report(&design)
    )?;
    writeln!(stdout, "wrote {}", out.display())?;
    Ok(())
}

/// Whether `v` is a run's `result.json` (it has the run's `config` and its `best`).
fn is_run_result(v: &serde_json::Value) -> bool {
    v.get("config").is_some_and(|c| c.is_object()) && v.get("best").is_some()
}

/// The parameter vector and layout of a run's `result.json`: its best (or point `front` of
/// its front) with the fuzzy layout of the run's study, `config.study.fuzzy`.
///
/// Only the fields needed are read (`config.study.controller`, `config.study.fuzzy.groups`,
/// `config.study.fuzzy.shared_scales`, `config.study.fuzzy.vertices`, `best.params` / `front[N].params`), so this crate
/// need not know the optimiser's config types. The number of joints is the smallest whose
/// layout has as many entries as the vector: when no free group is per joint (shared scale
/// factors, fixed base gains) every joint count fits, and they all decode to the same FIS.
pub fn params_of_run(result: &serde_json::Value, front: Option<usize>) -> Result<ParamsFile> {
    let study = &result["config"]["study"];
    match study["controller"].as_str() {
        Some("fuzzy-pid") => {}
        Some(other) => bail!(
            "this run tuned a `{other}` controller; fuzzy export needs a run with --controller fuzzy-pid"
        ),
        None => bail!("config.study.controller is missing: is this a result.json of `cosim run`?"),
    }
    let fuzzy = &study["fuzzy"];
    let groups: cosim_controller::ParamGroups = serde_json::from_value(fuzzy["groups"].clone())
        .context("config.study.fuzzy.groups is missing or malformed")?;
    let shared_scales = fuzzy["shared_scales"]
        .as_bool()
        .context("config.study.fuzzy.shared_scales is missing or not true/false")?;
    // Absent in results written before free vertices existed: those are sorted.
    let vertices: cosim_controller::Vertices = match fuzzy.get("vertices") {
        None => cosim_controller::Vertices::Sorted,
        Some(v) => serde_json::from_value(v.clone())
            .context("config.study.fuzzy.vertices must be \"sorted\" or \"free\"")?,
    };
    let (point, what) = match front {
        None => (&result["best"], "best".to_owned()),
        Some(n) => {
            let points = result["front"]
                .as_array()
                .context("this result.json has no `front`")?;
            let Some(p) = points.get(n) else {
                bail!(
                    "--front {n}: the run's front has {} point(s), numbered 0 to {}",
                    points.len(),
                    points.len().saturating_sub(1)
                );
            };
            (p, format!("front[{n}]"))
        }
    };
    let params: Vec<f64> = serde_json::from_value(point["params"].clone())
        .with_context(|| format!("{what}.params is missing or not a list of numbers"))?;
    let flags = cosim_controller::kind::layout_flags(groups, shared_scales, vertices);
    let layout = (1..=cosim_bus::MAX_DOF)
        .map(|dof| cosim_controller::kind::layout_from_flags(dof, flags))
        .find(|l| l.len() == params.len())
        .with_context(|| {
            format!(
                "{what}.params has {} values, which no fuzzy-PID layout of this run's groups has (1 to {} joints)",
                params.len(),
                cosim_bus::MAX_DOF
            )
        })?;
    Ok(ParamsFile {
        layout: Some(layout),
        params,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn eval_writes_one_line_per_input_and_names_bad_lines() {
        let fis = default_fis();
        let mut out = Vec::new();
        eval_lines(
            &fis,
            "{\"e\": 0.5, \"ec\": -1}\n\n{\"e\": 9, \"ec\": 0}\n".as_bytes(),
            &mut out,
        )
        .expect("evaluates");
        let text = String::from_utf8(out).expect("utf8");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        let v: serde_json::Value = serde_json::from_str(lines[0]).expect("json");
        let [dkp, dki, dkd] = fis.compile().infer_array::<2, 3>([0.5, -1.0]);
        assert_eq!(v["dkp"].as_f64(), Some(dkp));
        assert_eq!(v["dki"].as_f64(), Some(dki));
        assert_eq!(v["dkd"].as_f64(), Some(dkd));
        assert!(lines[0].starts_with("{\"e\": 0.5, \"ec\": -1.0, \"dkp\""));
        let err = eval_lines(
            &fis,
            "{\"e\": 1, \"ec\": 0}\n{\"e\": 1}\n".as_bytes(),
            &mut Vec::new(),
        )
        .unwrap_err();
        assert!(
            format!("{err:#}").contains("line 2: missing `ec`"),
            "{err:#}"
        );
        let err = eval_lines(&fis, "not json\n".as_bytes(), &mut Vec::new()).unwrap_err();
        assert!(format!("{err:#}").contains("line 1"), "{err:#}");
    }
}

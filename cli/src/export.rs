//! `cosim export fmu`: cosim's rigid-body plant of an arm as an FMI 3.0 co-simulation FMU.
//!
//! The FMU is a zip of
//! - `modelDescription.xml`, generated from the arm by [`cosim_fmu::layout`] (one input
//!   per joint torque, the joint angles and rates as outputs, the damping, initial state,
//!   gravity and substeps as parameters);
//! - `resources/arm.json`: the arm, exactly, and the gravity the description starts with;
//! - `binaries/x86_64-linux/cosim_arm.so`: the `cosim-fmu` crate's cdylib, the same for
//!   every arm, found beside the running `cosim` (cargo builds both into one target
//!   directory) or given by `--binary`.
//!
//! The instantiation token is a hash of `arm.json`: the binary refuses an FMU whose
//! description and resources are not from one export.
//!
//! With `--controller DIR/result.json [--point A|B|C|best]` it writes the tuned controller
//! of that point instead ([`cosim_fmu::controller`]): `resources/controller.json` and
//! `binaries/x86_64-linux/cosim_controller.so` (the same binary).

use crate::plant::kinematics::DEFAULT_ARM;
use anyhow::{bail, Context};
use cosim_fmu::layout::{
    instantiation_token, model_description, DescriptionOptions, Resource, ARM_RESOURCE,
    MODEL_IDENTIFIER, PLATFORM,
};
use cosim_model::model::{ArmModel, BuiltinArm};
use std::io::Write;
use std::path::{Path, PathBuf};

/// `cosim export`: what to export.
#[derive(Debug, clap::Subcommand)]
pub enum ExportCommand {
    /// The arm's rigid-body plant as an FMI 3.0 co-simulation FMU: joint torques in, joint
    /// angles and rates out.
    Fmu(ExportFmuArgs),
}

/// Which point of a run `--controller` exports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PointChoice {
    /// The report's point A: least first objective on the front (best tracking).
    #[value(name = "A", alias = "a")]
    A,
    /// The report's point B: the front's middle.
    #[value(name = "B", alias = "b")]
    B,
    /// The report's point C: least second objective on the front.
    #[value(name = "C", alias = "c")]
    C,
    /// The run's reported best (the knee of a two-objective front).
    #[value(name = "best")]
    Best,
}

/// Arguments of `cosim export fmu`.
#[derive(Debug, clap::Args)]
pub struct ExportFmuArgs {
    /// A tuned controller instead of the arm: a run's result.json (or its directory). The
    /// FMU takes reference and measured joint angles and rates and gives the torques.
    #[arg(long, value_name = "RESULT", conflicts_with_all = ["arm", "model", "gravity", "step_size"])]
    pub controller: Option<PathBuf>,
    /// With --controller: which point of the run.
    #[arg(long, value_enum, default_value = "A", requires = "controller")]
    pub point: PointChoice,
    /// Built-in arm (default paper-6dof).
    #[arg(
        long,
        hide_possible_values = true,
        help = format!("Built-in arm: {} (default {DEFAULT_ARM})", BuiltinArm::joined(" or "))
    )]
    pub arm: Option<BuiltinArm>,
    /// Your own arm instead: a model file (TOML, or URDF if it ends in .urdf).
    #[arg(long, value_name = "FILE", conflicts_with = "arm")]
    pub model: Option<PathBuf>,
    /// The URDF link the chain ends at (needed when it has several leaves).
    #[arg(long, value_name = "LINK", requires = "model")]
    pub tip: Option<String>,
    /// The URDF link the chain starts at; default: the root.
    #[arg(long, value_name = "LINK", requires = "model")]
    pub base: Option<String>,
    /// The FMU's start value of gravity in the arm's base frame, m/s² (a tunable
    /// parameter). Default: none for a built-in arm, Earth's (0,0,-9.81) for --model, as
    /// in a study.
    #[arg(long, value_name = "X,Y,Z", value_parser = crate::args::vector3, allow_hyphen_values = true)]
    pub gravity: Option<[f64; 3]>,
    /// The default experiment's communication step (s): the control period.
    #[arg(long, default_value_t = 1e-3, value_parser = crate::args::positive)]
    pub step_size: f64,
    /// The default experiment's stop time (s); default 1 (a controller's: its study's
    /// episode length).
    #[arg(long, value_parser = crate::args::positive)]
    pub stop_time: Option<f64>,
    /// The FMI version of the FMU: 3 (the default) or 2 (for tools that read only FMI
    /// 2.0; the same binary serves both). A controller is exported as FMI 3.0 only.
    #[arg(long, default_value_t = 3, value_parser = clap::builder::RangedU64ValueParser::<u8>::new().range(2..=3))]
    pub fmi_version: u8,
    /// The FMU's binary (the cdylib of the cosim-fmu crate); default: libcosim_fmu.so
    /// beside this executable.
    #[arg(long, value_name = "FILE")]
    pub binary: Option<PathBuf>,
    /// The FMU to write (FILE.fmu); an existing file is replaced.
    #[arg(long, value_name = "FILE.fmu")]
    pub out: PathBuf,
}

/// The cdylib's file name as cargo writes it on Linux.
const CDYLIB: &str = "libcosim_fmu.so";

/// Runs `cosim export`.
pub fn run(command: ExportCommand) -> anyhow::Result<()> {
    match command {
        ExportCommand::Fmu(args) => export_fmu(&args),
    }
}

/// The arm of the flags: `--model` (with `--tip`, `--base`), `--arm`, or the default.
fn arm_of(args: &ExportFmuArgs) -> anyhow::Result<ArmModel> {
    match &args.model {
        Some(path) => {
            let urdf = cosim_model::urdf::UrdfImport {
                tip_link: args.tip.clone(),
                base_link: args.base.clone(),
                ..cosim_model::urdf::UrdfImport::default()
            };
            Ok(cosim_model::model_file::load_model_with(path, &urdf)?)
        }
        None => Ok(args.arm.unwrap_or(DEFAULT_ARM).model()),
    }
}

/// The FMU's binary: `--binary`, or the cdylib beside the running executable (cargo puts
/// both in `target/<profile>/`; a test's executable is one level down, in `deps/`, beside
/// the cdylib of a dependency).
pub fn find_binary(given: Option<&Path>) -> anyhow::Result<PathBuf> {
    if let Some(path) = given {
        if !path.is_file() {
            bail!("--binary {}: no such file", path.display());
        }
        return Ok(path.to_path_buf());
    }
    let exe = std::env::current_exe().context("finding the running executable")?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let mut tried = Vec::new();
    for candidate in [dir.join(CDYLIB), dir.join("deps").join(CDYLIB)] {
        if candidate.is_file() {
            return Ok(candidate);
        }
        tried.push(candidate.display().to_string());
    }
    let release = dir.file_name().is_some_and(|n| n == "release");
    bail!(
        "the FMU's binary {CDYLIB} is not built (looked for {}): build it with `cargo build{} -p cosim-fmu` (the same profile as this cosim), or give it with --binary FILE",
        tried.join(" and "),
        if release { " --release" } else { "" }
    )
}

/// Runs `cosim export fmu`.
pub fn export_fmu(args: &ExportFmuArgs) -> anyhow::Result<()> {
    if let Some(path) = &args.controller {
        if args.fmi_version != 3 {
            bail!("--fmi-version {}: a controller is exported as FMI 3.0 only so far; leave out --fmi-version", args.fmi_version);
        }
        return export_controller(args, path);
    }
    let arm = arm_of(args)?;
    arm.validate()
        .context("the arm cannot be simulated, so it cannot be an FMU")?;
    let gravity = cosim_model::dynamics::effective_gravity(args.gravity, args.model.is_some());
    if args.gravity.is_none() && args.model.is_some() {
        eprintln!(
            "note: {}",
            cosim_model::dynamics::default_gravity_note("--gravity")
        );
    }
    let binary = find_binary(args.binary.as_deref())?;
    let so = std::fs::read(&binary).with_context(|| format!("reading {}", binary.display()))?;
    let resource = Resource { arm, gravity };
    let json = resource.to_json();
    let token = instantiation_token(&json);
    let options = DescriptionOptions {
        step_size: args.step_size,
        stop_time: args.stop_time.unwrap_or(1.0),
    };
    let xml = if args.fmi_version == 2 {
        cosim_fmu::layout::model_description_2(&resource, &token, &options)
    } else {
        model_description(&resource, &token, &options)
    };
    // FMI 2.0 names the platform directory `linux64`, FMI 3.0 `x86_64-linux`.
    let platform = if args.fmi_version == 2 {
        cosim_fmu::layout::PLATFORM_2
    } else {
        PLATFORM
    };
    write_fmu(
        &args.out,
        &xml,
        (ARM_RESOURCE, &json),
        (platform, MODEL_IDENTIFIER),
        &so,
    )?;
    println!(
        "wrote {}: FMI {}.0 co-simulation FMU of {} ({} joints; binary {})",
        args.out.display(),
        args.fmi_version,
        resource.arm.name,
        resource.arm.dof(),
        binary.display()
    );
    Ok(())
}

/// `cosim export fmu --controller RESULT`: the controller of the chosen point of the run.
fn export_controller(args: &ExportFmuArgs, path: &Path) -> anyhow::Result<()> {
    use cosim_fmu::controller::{
        controller_description, ControllerResource, CONTROLLER_IDENTIFIER, CONTROLLER_RESOURCE,
    };
    let file = if path.is_dir() {
        path.join("result.json")
    } else {
        path.to_path_buf()
    };
    let text = cosim_model::files::read_text(
        &file,
        cosim_model::files::MAX_RESULT_BYTES,
        "a result.json",
        "give a run's result.json or its directory",
    )
    .with_context(|| {
        format!(
            "--controller {}: cannot read it (give a run's result.json or its directory)",
            file.display()
        )
    })?;
    let result = cosim_optimizer::coordinator::RunResult::from_json(&text)
        .with_context(|| format!("--controller {}", file.display()))?;
    let config = &result.config;
    let arm = cosim_optimizer::coordinator::study_arm(config)
        .with_context(|| format!("--controller {}: the study's arm", file.display()))?;
    let (point, label) = match args.point {
        PointChoice::Best => (result.best.clone(), "best".to_string()),
        choice => {
            let index = match choice {
                PointChoice::A => 0,
                PointChoice::B => 1,
                _ => 2,
            };
            let chosen = cosim_report::points::select(&result)[index].clone();
            (
                chosen.point,
                format!("{} ({})", chosen.role.letter(), chosen.meaning),
            )
        }
    };
    let (_, layout_flags) = cosim_optimizer::coordinator::controller_code(config);
    let resource = ControllerResource {
        description: format!(
            "the {} of point {label} of the cosim run {}, tuned for the arm {} at dt = {} s",
            config.study.controller,
            file.display(),
            arm.name,
            config.study.dt
        ),
        controller: config.study.controller.to_string(),
        layout_flags,
        params: point.params.clone(),
        dt: config.study.dt,
        torque_limit: arm.joints.iter().map(|j| j.torque_limit).collect(),
        joints: arm.joints.iter().map(|j| j.name.clone()).collect(),
    };
    resource.law().map_err(|e| {
        anyhow::anyhow!(
            "--controller {}: point {label} does not decode as a controller: {e}",
            file.display()
        )
    })?;
    let binary = find_binary(args.binary.as_deref())?;
    let so = std::fs::read(&binary).with_context(|| format!("reading {}", binary.display()))?;
    let json = resource.to_json();
    let token = instantiation_token(&json);
    let stop_time = args.stop_time.unwrap_or(config.study.duration);
    let xml = controller_description(&resource, &token, stop_time);
    write_fmu(
        &args.out,
        &xml,
        (CONTROLLER_RESOURCE, &json),
        (PLATFORM, CONTROLLER_IDENTIFIER),
        &so,
    )?;
    println!(
        "wrote {}: FMI 3.0 co-simulation FMU of the {} of point {label} ({} joints, sampled every {} s; binary {})",
        args.out.display(),
        config.study.controller,
        arm.dof(),
        config.study.dt,
        binary.display()
    );
    Ok(())
}

/// Writes the zip (the description, the resource file `(name, text)` and the binary as
/// `binaries/<platform>/<identifier>.so`) to a temporary file beside `out`, then renames
/// it into place, so that a failed export leaves no partial FMU.
fn write_fmu(
    out: &Path,
    xml: &str,
    resource: (&str, &str),
    (platform, identifier): (&str, &str),
    so: &[u8],
) -> anyhow::Result<()> {
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        bail!(
            "--out {}: the directory {} does not exist",
            out.display(),
            dir.display()
        );
    }
    let file_name = out
        .file_name()
        .with_context(|| format!("--out {}: give a file name", out.display()))?;
    let tmp = dir.join(format!(".{}.partial", file_name.to_string_lossy()));
    let result = (|| -> anyhow::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut zip = zip::ZipWriter::new(file);
        let deflated = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        zip.start_file("modelDescription.xml", deflated)?;
        zip.write_all(xml.as_bytes())?;
        zip.add_directory("resources/", deflated)?;
        zip.start_file(format!("resources/{}", resource.0), deflated)?;
        zip.write_all(resource.1.as_bytes())?;
        zip.add_directory("binaries/", deflated)?;
        zip.add_directory(format!("binaries/{platform}/"), deflated)?;
        let executable = deflated.unix_permissions(0o755);
        zip.start_file(format!("binaries/{platform}/{identifier}.so"), executable)?;
        zip.write_all(so)?;
        zip.finish()?.sync_all()?;
        std::fs::rename(&tmp, out)?;
        Ok(())
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e.context(format!("writing {}", out.display())));
    }
    Ok(())
}

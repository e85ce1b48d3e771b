//! What an exported FMU of an arm declares: its variables and their value references, the
//! arm's resource file and the instantiation token that ties the binary to it, and the
//! `modelDescription.xml` text. The binary ([`crate::api`]) and `cosim export fmu` both
//! read this one module, so the description and what the binary does cannot drift apart.
//!
//! Value references are `BASE + i` for joint `i` (0-based; the names are 1-based,
//! `tau[1]` for joint 0, as FMI's structured names and Modelica count):
//!
//! | variable | value reference | causality, variability | unit |
//! | --- | --- | --- | --- |
//! | `time` | 0 | independent | s |
//! | `tau[i]` | 1000 + i | input, continuous, start 0 | N.m |
//! | `q[i]` | 2000 + i | output, continuous, calculated | rad |
//! | `qd[i]` | 3000 + i | output, continuous, calculated | rad/s |
//! | `damping[i]` | 4000 + i | parameter, fixed, start the model's | N.m.s/rad |
//! | `q0[i]` | 5000 + i | parameter, fixed, start 0 | rad |
//! | `qd0[i]` | 6000 + i | parameter, fixed, start 0 | rad/s |
//! | `gravity[1..3]` | 7000..=7002 | parameter, tunable | m/s2 |
//! | `substeps` (UInt32) | 8000 | parameter, fixed, start 1 | |

use cosim_model::model::ArmModel;
use std::fmt::Write as _;

/// The model identifier: the binary is `binaries/<platform>/cosim_arm.so`.
pub const MODEL_IDENTIFIER: &str = "cosim_arm";
/// The arm's file among the FMU's resources (`resources/arm.json`).
pub const ARM_RESOURCE: &str = "arm.json";
/// The binary's platform directory in an FMI 3.0 FMU (`binaries/x86_64-linux/`).
pub const PLATFORM: &str = "x86_64-linux";
/// The binary's platform directory in an FMI 2.0 FMU (`binaries/linux64/`).
pub const PLATFORM_2: &str = "linux64";
/// The version of this crate: part of the instantiation token, so that a binary of another
/// cosim version refuses the FMU's resources rather than reading them differently.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// `time`'s value reference.
pub const VR_TIME: u32 = 0;
/// `tau[i]` is `VR_TAU + i`.
pub const VR_TAU: u32 = 1000;
/// `q[i]` is `VR_Q + i`.
pub const VR_Q: u32 = 2000;
/// `qd[i]` is `VR_QD + i`.
pub const VR_QD: u32 = 3000;
/// `damping[i]` is `VR_DAMPING + i`.
pub const VR_DAMPING: u32 = 4000;
/// `q0[i]` is `VR_Q0 + i`.
pub const VR_Q0: u32 = 5000;
/// `qd0[i]` is `VR_QD0 + i`.
pub const VR_QD0: u32 = 6000;
/// `gravity[k]` (k = 1, 2, 3: x, y, z) is `VR_GRAVITY + k - 1`.
pub const VR_GRAVITY: u32 = 7000;
/// `substeps` (UInt32).
pub const VR_SUBSTEPS: u32 = 8000;

/// Most RK4 substeps per communication step `substeps` takes.
pub const MAX_SUBSTEPS: u32 = 1_000_000;

/// A variable of the FMU of an arm with some number of joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Var {
    /// `time`.
    Time,
    /// `tau[i + 1]`.
    Tau(usize),
    /// `q[i + 1]`.
    Q(usize),
    /// `qd[i + 1]`.
    Qd(usize),
    /// `damping[i + 1]`.
    Damping(usize),
    /// `q0[i + 1]`.
    Q0(usize),
    /// `qd0[i + 1]`.
    Qd0(usize),
    /// `gravity[k + 1]`.
    Gravity(usize),
    /// `substeps`.
    Substeps,
}

impl Var {
    /// The variable of value reference `vr` in the FMU of an arm of `dof` joints, if any.
    pub fn of(vr: u32, dof: usize) -> Option<Var> {
        if vr == VR_TIME {
            return Some(Var::Time);
        }
        if vr == VR_SUBSTEPS {
            return Some(Var::Substeps);
        }
        let (base, index) = ((vr / 1000) * 1000, (vr % 1000) as usize);
        let joint = |make: fn(usize) -> Var| (index < dof).then(|| make(index));
        match base {
            VR_TAU => joint(Var::Tau),
            VR_Q => joint(Var::Q),
            VR_QD => joint(Var::Qd),
            VR_DAMPING => joint(Var::Damping),
            VR_Q0 => joint(Var::Q0),
            VR_QD0 => joint(Var::Qd0),
            VR_GRAVITY => (index < 3).then_some(Var::Gravity(index)),
            _ => None,
        }
    }

    /// The value reference.
    pub fn vr(self) -> u32 {
        // Joint and axis indices are below 1000 (at most MAX_JOINTS joints).
        let at = |base: u32, i: usize| base + i as u32;
        match self {
            Var::Time => VR_TIME,
            Var::Tau(i) => at(VR_TAU, i),
            Var::Q(i) => at(VR_Q, i),
            Var::Qd(i) => at(VR_QD, i),
            Var::Damping(i) => at(VR_DAMPING, i),
            Var::Q0(i) => at(VR_Q0, i),
            Var::Qd0(i) => at(VR_QD0, i),
            Var::Gravity(k) => at(VR_GRAVITY, k),
            Var::Substeps => VR_SUBSTEPS,
        }
    }

    /// The variable's name in the model description (`tau[1]`, `gravity[3]`, `time`).
    pub fn name(self) -> String {
        match self {
            Var::Time => "time".into(),
            Var::Tau(i) => format!("tau[{}]", i + 1),
            Var::Q(i) => format!("q[{}]", i + 1),
            Var::Qd(i) => format!("qd[{}]", i + 1),
            Var::Damping(i) => format!("damping[{}]", i + 1),
            Var::Q0(i) => format!("q0[{}]", i + 1),
            Var::Qd0(i) => format!("qd0[{}]", i + 1),
            Var::Gravity(k) => format!("gravity[{}]", k + 1),
            Var::Substeps => "substeps".into(),
        }
    }

    /// Every variable of the FMU of an arm of `dof` joints, in the description's order.
    pub fn all(dof: usize) -> Vec<Var> {
        let mut all = vec![Var::Time];
        for make in [Var::Tau, Var::Q, Var::Qd, Var::Damping, Var::Q0, Var::Qd0] {
            all.extend((0..dof).map(make));
        }
        all.extend((0..3).map(Var::Gravity));
        all.push(Var::Substeps);
        all
    }
}

/// What `resources/arm.json` holds: what the binary needs beyond the model description's
/// variables, which it lays out itself ([`Var`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resource {
    /// The arm, in SI units, exactly (JSON numbers read back to the same bits).
    pub arm: ArmModel,
    /// `gravity`'s start values (m/s², the base frame), as the description declares them.
    pub gravity: [f64; 3],
}

impl Resource {
    /// The file's text.
    pub fn to_json(&self) -> String {
        // Only numbers, strings, arrays and options: serialisation cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

/// The instantiation token of an FMU whose `resources/arm.json` is `arm_json` (see
/// [`Resource::to_json`]): this
/// crate's version and a 64-bit FNV-1a hash of the file's bytes. The binary recomputes it
/// from the file it reads and refuses an instantiation whose token differs.
pub fn instantiation_token(arm_json: &str) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in arm_json.as_bytes() {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("cosim-fmu-{VERSION}-{hash:016x}")
}

/// What the model description says beyond the resource.
#[derive(Clone, Debug, PartialEq)]
pub struct DescriptionOptions {
    /// The default experiment's communication step (s): the study's control period.
    pub step_size: f64,
    /// The default experiment's stop time (s).
    pub stop_time: f64,
}

impl Default for DescriptionOptions {
    fn default() -> Self {
        Self {
            step_size: 1e-3,
            stop_time: 1.0,
        }
    }
}

/// XML-escapes `text` for an attribute value.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A number as the description writes it: Rust's shortest form that reads back to the
/// same bits (`xs:double` accepts it).
pub(crate) fn num(v: f64) -> String {
    format!("{v:?}")
}

/// What the arm's FMU logs as `logStatusError`.
const ARM_ERRORS: &str = "Errors: a call the FMU refuses (a wrong value reference, a non-finite torque, a call in the wrong state) or a step it cannot take, with what to do.";

/// The `UnitDefinitions` of `units` (each known to this function: s, rad, rad/s, N.m,
/// N.m.s/rad, m/s2) and the `LogCategories` of the one category `logStatusError`, described
/// by `errors`: what every description of the binary's FMUs (FMI 3.0 and 2.0 alike)
/// declares.
pub(crate) fn units_and_log(units: &[&str], errors: &str) -> String {
    let mut x = String::from("  <UnitDefinitions>\n");
    for &unit in units {
        let base = match unit {
            "s" => r#"s="1""#,
            "rad" => r#"rad="1""#,
            "rad/s" => r#"s="-1" rad="1""#,
            "N.m" => r#"kg="1" m="2" s="-2""#,
            "N.m.s/rad" => r#"kg="1" m="2" s="-1" rad="-1""#,
            "m/s2" => r#"m="1" s="-2""#,
            _ => continue,
        };
        let _ = writeln!(x, r#"    <Unit name="{unit}"><BaseUnit {base}/></Unit>"#);
    }
    x.push_str("  </UnitDefinitions>\n  <LogCategories>\n");
    let _ = writeln!(
        x,
        r#"    <Category name="logStatusError" description="{}"/>"#,
        escape(errors)
    );
    x.push_str("  </LogCategories>\n");
    x
}

/// The `modelDescription.xml` of the FMU of `resource`, whose `resources/arm.json` hashes
/// to `token` (see [`instantiation_token`]).
pub fn model_description(resource: &Resource, token: &str, options: &DescriptionOptions) -> String {
    let model = &resource.arm;
    let dof = model.dof();
    let mut x = String::new();
    let name = escape(&model.name);
    let joints: Vec<String> = model.joints.iter().map(|j| escape(&j.name)).collect();
    // `write!` to a String cannot fail.
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{name}" instantiationToken="{token}" description="cosim's rigid-body plant of the arm {name} ({dof} revolute joints): joint torques in, joint angles and rates out (RK4, viscous damping, armature, torque limits and joint limits of the model)" generationTool="cosim {VERSION}" variableNamingConvention="structured">"#
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="false" canBeInstantiatedOnlyOncePerProcess="false" hasEventMode="false" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false"/>"#
    );
    x.push_str(&units_and_log(
        &["s", "rad", "rad/s", "N.m", "N.m.s/rad", "m/s2"],
        ARM_ERRORS,
    ));
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        num(options.stop_time),
        num(options.step_size)
    );
    x.push_str("  <ModelVariables>\n");
    let axes = ["x", "y", "z"];
    for var in Var::all(dof) {
        let (vr, n) = (var.vr(), var.name());
        let line = match var {
            Var::Time => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="independent" variability="continuous" unit="s" description="simulation time"/>"#
            ),
            Var::Tau(i) => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="input" variability="continuous" unit="N.m" start="0.0" description="torque of joint {} ({}), held over a communication step, clamped to +-{} N.m"/>"#,
                i + 1,
                joints[i],
                num(model.joints[i].torque_limit)
            ),
            Var::Q(i) => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="output" variability="continuous" initial="calculated" unit="rad" description="angle of joint {} ({})"/>"#,
                i + 1,
                joints[i]
            ),
            Var::Qd(i) => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="output" variability="continuous" initial="calculated" unit="rad/s" description="rate of joint {} ({})"/>"#,
                i + 1,
                joints[i]
            ),
            Var::Damping(i) => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="parameter" variability="fixed" unit="N.m.s/rad" min="0.0" start="{}" description="viscous damping of joint {} ({})"/>"#,
                num(model.joints[i].damping),
                i + 1,
                joints[i]
            ),
            Var::Q0(i) => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="parameter" variability="fixed" unit="rad" start="0.0" description="initial angle of joint {} ({})"/>"#,
                i + 1,
                joints[i]
            ),
            Var::Qd0(i) => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="parameter" variability="fixed" unit="rad/s" start="0.0" description="initial rate of joint {} ({})"/>"#,
                i + 1,
                joints[i]
            ),
            Var::Gravity(k) => format!(
                r#"<Float64 name="{n}" valueReference="{vr}" causality="parameter" variability="tunable" unit="m/s2" start="{}" description="gravitational acceleration along the base's {} axis"/>"#,
                num(resource.gravity[k]),
                axes[k]
            ),
            Var::Substeps => format!(
                r#"<UInt32 name="{n}" valueReference="{vr}" causality="parameter" variability="fixed" min="1" max="{MAX_SUBSTEPS}" start="1" description="RK4 steps per communication step"/>"#
            ),
        };
        let _ = writeln!(x, "    {line}");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let outputs: Vec<Var> = (0..dof).map(Var::Q).chain((0..dof).map(Var::Qd)).collect();
    for v in &outputs {
        let _ = writeln!(x, r#"    <Output valueReference="{}"/>"#, v.vr());
    }
    for v in &outputs {
        let _ = writeln!(x, r#"    <InitialUnknown valueReference="{}"/>"#, v.vr());
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// The FMI 2.0 `modelDescription.xml` of the FMU of `resource` (the same variables and
/// value references as [`model_description`]'s, `substeps` an Integer; no `time`
/// variable, which FMI 2.0 does not need), whose `resources/arm.json` hashes to `token`
/// (the `guid`). The same binary serves it through its FMI 2.0 functions
/// ([`crate::api2`]).
pub fn model_description_2(
    resource: &Resource,
    token: &str,
    options: &DescriptionOptions,
) -> String {
    let model = &resource.arm;
    let dof = model.dof();
    let name = escape(&model.name);
    let joints: Vec<String> = model.joints.iter().map(|j| escape(&j.name)).collect();
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{name}" guid="{token}" description="cosim's rigid-body plant of the arm {name} ({dof} revolute joints): joint torques in, joint angles and rates out (RK4, viscous damping, armature, torque limits and joint limits of the model)" generationTool="cosim {VERSION}" variableNamingConvention="structured" numberOfEventIndicators="0">"#
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#
    );
    x.push_str(&units_and_log(
        &["rad", "rad/s", "N.m", "N.m.s/rad", "m/s2"],
        ARM_ERRORS,
    ));
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        num(options.stop_time),
        num(options.step_size)
    );
    x.push_str("  <ModelVariables>\n");
    let axes = ["x", "y", "z"];
    let vars: Vec<Var> = Var::all(dof)
        .into_iter()
        .filter(|v| *v != Var::Time)
        .collect();
    let mut outputs = Vec::new();
    for (index, var) in vars.iter().enumerate() {
        let (vr, n) = (var.vr(), var.name());
        let sv = |attrs: String, description: String, element: String| {
            format!(
                r#"<ScalarVariable name="{n}" valueReference="{vr}" {attrs} description="{description}">{element}</ScalarVariable>"#
            )
        };
        let line = match *var {
            Var::Time => continue,
            Var::Tau(i) => sv(
                r#"causality="input" variability="continuous""#.into(),
                format!(
                    "torque of joint {} ({}), held over a communication step, clamped to +-{} N.m",
                    i + 1,
                    joints[i],
                    num(model.joints[i].torque_limit)
                ),
                r#"<Real unit="N.m" start="0.0"/>"#.into(),
            ),
            Var::Q(i) | Var::Qd(i) => {
                outputs.push(index + 1);
                let (what, unit) = if matches!(var, Var::Q(_)) {
                    ("angle", "rad")
                } else {
                    ("rate", "rad/s")
                };
                sv(
                    r#"causality="output" variability="continuous" initial="calculated""#.into(),
                    format!("{what} of joint {} ({})", i + 1, joints[i]),
                    format!(r#"<Real unit="{unit}"/>"#),
                )
            }
            Var::Damping(i) => sv(
                r#"causality="parameter" variability="fixed" initial="exact""#.into(),
                format!("viscous damping of joint {} ({})", i + 1, joints[i]),
                format!(
                    r#"<Real unit="N.m.s/rad" min="0.0" start="{}"/>"#,
                    num(model.joints[i].damping)
                ),
            ),
            Var::Q0(i) | Var::Qd0(i) => {
                let (what, unit) = if matches!(var, Var::Q0(_)) {
                    ("angle", "rad")
                } else {
                    ("rate", "rad/s")
                };
                sv(
                    r#"causality="parameter" variability="fixed" initial="exact""#.into(),
                    format!("initial {what} of joint {} ({})", i + 1, joints[i]),
                    format!(r#"<Real unit="{unit}" start="0.0"/>"#),
                )
            }
            Var::Gravity(k) => sv(
                r#"causality="parameter" variability="tunable" initial="exact""#.into(),
                format!(
                    "gravitational acceleration along the base's {} axis",
                    axes[k]
                ),
                format!(
                    r#"<Real unit="m/s2" start="{}"/>"#,
                    num(resource.gravity[k])
                ),
            ),
            Var::Substeps => sv(
                r#"causality="parameter" variability="fixed" initial="exact""#.into(),
                "RK4 steps per communication step".into(),
                format!(r#"<Integer min="1" max="{MAX_SUBSTEPS}" start="1"/>"#),
            ),
        };
        let _ = writeln!(x, "    {line}");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn every_variable_has_its_own_value_reference_and_reads_back() {
        for dof in [1, 6, cosim_model::MAX_JOINTS] {
            let all = Var::all(dof);
            assert_eq!(all.len(), 1 + 6 * dof + 3 + 1);
            let mut vrs: Vec<u32> = all.iter().map(|v| v.vr()).collect();
            for (v, &vr) in all.iter().zip(&vrs) {
                assert_eq!(Var::of(vr, dof), Some(*v), "{}", v.name());
            }
            vrs.sort_unstable();
            vrs.dedup();
            assert_eq!(vrs.len(), all.len());
        }
        // One past each range, and between them, is no variable.
        for vr in [VR_TAU + 6, VR_Q + 6, VR_GRAVITY + 3, 1, 999, 9000, u32::MAX] {
            assert_eq!(Var::of(vr, 6), None, "{vr}");
        }
    }

    fn resource(arm: ArmModel) -> Resource {
        Resource {
            arm,
            gravity: [0.0, 0.0, -9.81],
        }
    }

    #[test]
    fn the_token_changes_with_the_arm() {
        let a = resource(ArmModel::paper_6dof()).to_json();
        let b = resource(ArmModel::single_joint()).to_json();
        assert_eq!(instantiation_token(&a), instantiation_token(&a));
        assert_ne!(instantiation_token(&a), instantiation_token(&b));
        assert!(instantiation_token(&a).starts_with("cosim-fmu-"));
    }

    #[test]
    fn the_arm_file_reads_back_exactly() {
        for model in [ArmModel::paper_6dof(), ArmModel::single_joint()] {
            let back: Resource = serde_json::from_str(&resource(model.clone()).to_json()).unwrap();
            assert_eq!(back, resource(model));
        }
    }

    #[test]
    fn the_description_declares_each_joint_once() {
        let xml = model_description(
            &resource(ArmModel::paper_6dof()),
            "tok",
            &DescriptionOptions::default(),
        );
        for i in 1..=6 {
            for name in ["tau", "q", "qd", "damping", "q0", "qd0"] {
                let needle = format!(r#"name="{name}[{i}]""#);
                assert_eq!(xml.matches(&needle).count(), 1, "{needle}");
            }
        }
        assert!(!xml.contains(r#"name="tau[7]""#));
        assert_eq!(xml.matches("<Output ").count(), 12);
        assert_eq!(xml.matches("<InitialUnknown ").count(), 12);
        assert!(xml.contains(r#"instantiationToken="tok""#));
        assert!(xml.contains(r#"modelIdentifier="cosim_arm""#));
        assert!(xml.contains(r#"name="gravity[3]" valueReference="7002" causality="parameter" variability="tunable" unit="m/s2" start="-9.81""#));
    }
}

//! Arm model files: TOML written and edited by hand, in millimetres and degrees, converted
//! to the SI [`ArmModel`] at the edge; and [`load_model`], which also reads URDF.
//!
//! # Format
//!
//! ```toml
//! # Units: lengths mm, angles deg, joint speed deg/s, mass kg, inertia kg*m^2,
//! # density kg/m^3, torque N*m, damping N*m*s/rad (per radian: SI).
//! name = "paper-6dof"
//! tool = [0.0, 0.0, 85.0]      # tool point in the last link frame (mm)
//! tool_rpy = [0.0, 0.0, 0.0]   # optional tool orientation, URDF roll-pitch-yaw (deg)
//!
//! [[joint]]
//! name = "joint1"
//! alpha = 0.0            # alpha_{i-1} (deg), modified (Craig) D-H
//! a = 0.0                # a_{i-1} (mm)
//! d = 0.0                # d_i (mm)
//! theta_offset = 0.0     # optional (deg): theta_i = q_i + theta_offset
//! range = [-180.0, 180.0]  # deg
//! damping = 2.0          # N*m*s/rad
//! armature = 0.3         # kg*m^2, reflected motor inertia on the joint axis
//! torque_limit = 60.0    # N*m
//! speed_limit = 171.9    # deg/s
//! # Instead of alpha, a, d, theta_offset, any rigid transform from the previous joint's
//! # frame, as a URDF joint origin whose axis is z (what a URDF no D-H row fits becomes):
//! # origin_xyz = [0.0, 0.0, 352.0]  # mm
//! # origin_rpy = [0.0, 0.0, 0.0]    # deg, URDF roll-pitch-yaw
//!
//! # Either the link's shapes (mass, centre and inertia are computed from them) ...
//! [joint.geometry]
//! density = 4500.0
//! [[joint.geometry.shape]]
//! kind = "cuboid"              # or "rod" (from, to, radius) or "sphere" (center, radius)
//! center = [30.0, 0.0, -30.0]  # mm
//! half_extents = [60.0, 40.0, 30.0]
//!
//! # ... or its inertial data directly (if both are given, `link` is used as written):
//! # [joint.link]
//! # mass = 2.6                   # kg
//! # com = [30.0, 0.0, -30.0]     # mm, link frame
//! # inertia = [0.0036, 0.0031, 0.0021, 0.0, 0.0, 0.0]  # kg*m^2 about the com: ixx iyy izz ixy ixz iyz
//! ```
//!
//! Unknown keys are rejected; every error names the file and the field.

use crate::model::{
    ArmModel, DhRow, Joint, JointPlacement, LinkGeometry, LinkInertia, ModelError, Shape,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

const MM: f64 = 1e-3;
const DEG: f64 = std::f64::consts::PI / 180.0;
/// The longest length a model file may give (mm): a kilometre.
const MAX_LENGTH_MM: f64 = 1e6;

/// Why a model file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ModelFileError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The TOML is malformed or a field is missing, unknown or of the wrong type (the
    /// message names the field and the line).
    #[error("{path}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A field has a value out of its range.
    #[error("{path}: {source}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the joint and field.
        source: ModelError,
    },
    /// A field of a joint is missing or contradicts another.
    #[error("{path}: joint {joint} ({name}): {what}")]
    Field {
        /// The file.
        path: PathBuf,
        /// Joint index (0-based).
        joint: usize,
        /// Joint name.
        name: String,
        /// What is wrong.
        what: String,
    },
    /// The URDF could not be converted.
    #[error("{path}: {source}")]
    Urdf {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: crate::urdf::UrdfError,
    },
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileModel {
    name: String,
    #[serde(default)]
    tool: [f64; 3],
    #[serde(default, skip_serializing_if = "is_zero3")]
    tool_rpy: [f64; 3],
    joint: Vec<FileJoint>,
}

fn is_zero3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| *x == 0.0)
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileJoint {
    name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    alpha: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    a: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    d: Option<f64>,
    #[serde(default, skip_serializing_if = "is_zero")]
    theta_offset: f64,
    /// In mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    origin_xyz: Option<[f64; 3]>,
    /// In deg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    origin_rpy: Option<[f64; 3]>,
    range: [f64; 2],
    damping: f64,
    armature: f64,
    torque_limit: f64,
    speed_limit: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    link: Option<FileLink>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    geometry: Option<FileGeometry>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLink {
    mass: f64,
    com: [f64; 3],
    inertia: [f64; 6],
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileGeometry {
    density: f64,
    /// In mm.
    shape: Vec<Shape>,
}

fn scale3(v: [f64; 3], k: f64) -> [f64; 3] {
    [v[0] * k, v[1] * k, v[2] * k]
}

/// Parses a TOML model (see the module doc for the format); `path` only labels errors.
pub fn from_toml_str(text: &str, path: &Path) -> Result<ArmModel, ModelFileError> {
    let file: FileModel = toml::from_str(text).map_err(|e| ModelFileError::Toml {
        path: path.into(),
        message: e.to_string(),
    })?;
    let joints = file
        .joint
        .iter()
        .enumerate()
        .map(|(i, j)| joint_of(path, i, j))
        .collect::<Result<Vec<_>, _>>()?;
    check_tool(path, &file.tool)?;
    let model = ArmModel {
        name: file.name,
        joints,
        tool: scale3(file.tool, MM),
        tool_rpy: scale3(file.tool_rpy, DEG),
    };
    // What kinematics needs; the plant and dynamics check the rest where they use it.
    model
        .validate_kinematics()
        .map_err(|source| ModelFileError::Invalid {
            path: path.into(),
            source,
        })?;
    Ok(model)
}

/// The error `what` of joint `i` (`j`) of the file at `path`.
fn field_error(path: &Path, i: usize, j: &FileJoint, what: &str) -> ModelFileError {
    ModelFileError::Field {
        path: path.into(),
        joint: i,
        name: j.name.clone(),
        what: what.into(),
    }
}

/// Joint `i` (`j`) of the file at `path` in SI units (m, rad): its geometry, link and
/// placement, its numbers checked in the file's own units.
fn joint_of(path: &Path, i: usize, j: &FileJoint) -> Result<Joint, ModelFileError> {
    let geometry = geometry_of(path, i, j)?;
    let link = link_of(path, i, j, geometry.as_ref())?;
    let placement = placement_of(path, i, j)?;
    check_joint_numbers(path, i, j)?;
    Ok(Joint {
        name: j.name.clone(),
        placement,
        range: [j.range[0] * DEG, j.range[1] * DEG],
        damping: j.damping,
        armature: j.armature,
        torque_limit: j.torque_limit,
        speed_limit: j.speed_limit * DEG,
        link,
        geometry,
    })
}

/// The joint's `geometry` in metres, if it has one, checked.
fn geometry_of(
    path: &Path,
    i: usize,
    j: &FileJoint,
) -> Result<Option<LinkGeometry>, ModelFileError> {
    let geometry = j.geometry.as_ref().map(|g| LinkGeometry {
        density: g.density,
        shapes: g.shape.iter().map(|s| s.scaled(MM)).collect(),
    });
    if let Some(g) = &geometry {
        g.check()
            .map_err(|w| field_error(path, i, j, &format!("`geometry`: {w}")))?;
    }
    Ok(geometry)
}

/// The joint's link inertial: its `link` in SI units if given, else computed from its
/// `geometry`; one of them is needed.
fn link_of(
    path: &Path,
    i: usize,
    j: &FileJoint,
    geometry: Option<&LinkGeometry>,
) -> Result<LinkInertia, ModelFileError> {
    let field = |what: &str| field_error(path, i, j, what);
    match (&j.link, geometry) {
        (Some(l), _) => Ok(LinkInertia {
            mass: l.mass,
            com: scale3(l.com, MM),
            inertia: l.inertia,
        }),
        (None, Some(g)) => g.inertia().ok_or_else(|| field("`geometry` has no shapes")),
        (None, None) => Err(field(
            "needs `link` (mass, com, inertia) or `geometry` (density, shapes)",
        )),
    }
}

/// The joint's placement in SI units: a whole D-H row or a whole origin, not both or parts
/// of one.
fn placement_of(path: &Path, i: usize, j: &FileJoint) -> Result<JointPlacement, ModelFileError> {
    match (j.alpha, j.a, j.d, j.origin_xyz) {
        (Some(alpha), Some(a), Some(d), None) if j.origin_rpy.is_none() => {
            Ok(JointPlacement::Dh(DhRow {
                alpha: alpha * DEG,
                a: a * MM,
                d: d * MM,
                theta_offset: j.theta_offset * DEG,
            }))
        }
        (None, None, None, Some(xyz)) if j.theta_offset == 0.0 => Ok(JointPlacement::Origin {
            xyz: scale3(xyz, MM),
            rpy: scale3(j.origin_rpy.unwrap_or([0.0; 3]), DEG),
        }),
        _ => Err(field_error(
            path,
            i,
            j,
            "needs either a D-H row (`alpha`, `a`, `d`, optional `theta_offset`) or an origin (`origin_xyz`, optional `origin_rpy`), not both or parts of one",
        )),
    }
}

/// Checks the joint's range, torque limit, lengths and speed limit, in the file's own
/// units (deg, mm, deg/s), not after conversion.
fn check_joint_numbers(path: &Path, i: usize, j: &FileJoint) -> Result<(), ModelFileError> {
    let field = |what: &str| field_error(path, i, j, what);
    let [lo, hi] = j.range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(field(&format!(
            "`range` [{lo}, {hi}] (deg) must be [min, max] with min < max, both finite{}",
            if lo > hi { ": swap the two" } else { "" }
        )));
    }
    if !(j.torque_limit.is_finite() && j.torque_limit >= 0.0) {
        return Err(field(&format!(
            "`torque_limit` {} (N*m) must be a number >= 0 (0: unknown)",
            j.torque_limit
        )));
    }
    let lengths = [j.a, j.d]
        .into_iter()
        .flatten()
        .chain(j.origin_xyz.into_iter().flatten())
        .chain(j.link.as_ref().map_or([0.0; 3], |l| l.com));
    for v in lengths {
        if !(v.is_finite() && v.abs() <= MAX_LENGTH_MM) {
            return Err(field(&format!(
                "a length of {} mm (in `a`, `d`, `origin_xyz` or `link.com`) is not a finite number within {} mm (a kilometre)",
                crate::show(v),
                crate::show(MAX_LENGTH_MM)
            )));
        }
    }
    if !(j.speed_limit.is_finite() && j.speed_limit >= 0.0) {
        return Err(field(&format!(
            "`speed_limit` {} (deg/s) must be a number >= 0 (0: unknown)",
            j.speed_limit
        )));
    }
    Ok(())
}

/// Refuses a `tool` offset (mm) that is not finite or beyond [`MAX_LENGTH_MM`].
fn check_tool(path: &Path, tool: &[f64; 3]) -> Result<(), ModelFileError> {
    if !tool
        .iter()
        .all(|v| v.is_finite() && v.abs() <= MAX_LENGTH_MM)
    {
        return Err(ModelFileError::Toml {
            path: path.into(),
            message: format!(
                "`tool` {tool:?} (mm) must hold finite numbers within {MAX_LENGTH_MM} mm"
            ),
        });
    }
    Ok(())
}

/// Whether `link` is what `geometry` computes (so the file need only carry the shapes).
fn link_matches_geometry(link: &LinkInertia, g: &LinkGeometry) -> bool {
    let Some(c) = g.inertia() else { return false };
    let scale = link.mass.abs().max(1e-300);
    (c.mass - link.mass).abs() <= 1e-12 * scale
        && c.com
            .iter()
            .zip(&link.com)
            .all(|(a, b)| (a - b).abs() <= 1e-12)
        && c.inertia
            .iter()
            .zip(&link.inertia)
            .all(|(a, b)| (a - b).abs() <= 1e-12 * (1.0 + b.abs()))
}

/// The TOML text of `model` (mm, deg; the link's inertial data is written only when its
/// shapes do not give it).
pub fn to_toml_string(model: &ArmModel) -> String {
    let file = FileModel {
        name: model.name.clone(),
        tool: scale3(model.tool, 1.0 / MM),
        tool_rpy: scale3(model.tool_rpy, 1.0 / DEG),
        joint: model
            .joints
            .iter()
            .map(|j| {
                let geometry = j.geometry.as_ref().map(|g| FileGeometry {
                    density: g.density,
                    shape: g.shapes.iter().map(|s| s.scaled(1.0 / MM)).collect(),
                });
                let need_link = j
                    .geometry
                    .as_ref()
                    .is_none_or(|g| !link_matches_geometry(&j.link, g));
                let (dh, origin) = match j.placement {
                    JointPlacement::Dh(r) => (Some(r), None),
                    JointPlacement::Origin { xyz, rpy } => (None, Some((xyz, rpy))),
                };
                FileJoint {
                    name: j.name.clone(),
                    alpha: dh.map(|r| r.alpha / DEG),
                    a: dh.map(|r| r.a / MM),
                    d: dh.map(|r| r.d / MM),
                    theta_offset: dh.map_or(0.0, |r| r.theta_offset / DEG),
                    origin_xyz: origin.map(|(xyz, _)| scale3(xyz, 1.0 / MM)),
                    origin_rpy: origin.map(|(_, rpy)| scale3(rpy, 1.0 / DEG)),
                    range: [j.range[0] / DEG, j.range[1] / DEG],
                    damping: j.damping,
                    armature: j.armature,
                    torque_limit: j.torque_limit,
                    speed_limit: j.speed_limit / DEG,
                    link: need_link.then(|| FileLink {
                        mass: j.link.mass,
                        com: scale3(j.link.com, 1.0 / MM),
                        inertia: j.link.inertia,
                    }),
                    geometry,
                }
            })
            .collect(),
    };
    let header = "# cosim arm model (modified Craig D-H). Units: lengths mm, angles deg, joint speed deg/s,\n\
                  # mass kg, inertia kg*m^2 (about the com, link axes: ixx iyy izz ixy ixz iyz),\n\
                  # density kg/m^3, torque N*m, damping N*m*s/rad.\n";
    // FileModel holds only numbers, strings and arrays: serialisation cannot fail.
    let body = toml::to_string_pretty(&file).unwrap_or_default();
    format!("{header}{body}")
}

/// Most bytes a model file may have (16 MiB: a URDF of a robot is kilobytes; its meshes
/// are other files), checked before it is read.
pub const MAX_MODEL_FILE_BYTES: u64 = crate::files::MAX_TEXT_BYTES;

/// The text of the model file `path`: a regular file of at most
/// [`MAX_MODEL_FILE_BYTES`], checked before anything is read (`/dev/zero` or a huge file
/// is refused, not read without end).
pub fn read_model_text(path: &Path) -> Result<String, ModelFileError> {
    crate::files::read_text(
        path,
        MAX_MODEL_FILE_BYTES,
        "a model file",
        "give a model file (TOML, or URDF ending in .urdf)",
    )
    .map_err(|source| ModelFileError::Io {
        path: path.into(),
        source,
    })
}

/// Reads a TOML model file.
pub fn load_toml(path: &Path) -> Result<ArmModel, ModelFileError> {
    from_toml_str(&read_model_text(path)?, path)
}

/// Writes `model` as TOML.
pub fn save_toml(model: &ArmModel, path: &Path) -> Result<(), ModelFileError> {
    std::fs::write(path, to_toml_string(model)).map_err(|source| ModelFileError::Io {
        path: path.into(),
        source,
    })
}

/// Reads a model file: URDF if the name ends in `.urdf` (see [`crate::urdf`]), TOML
/// otherwise.
pub fn load_model(path: &Path) -> Result<ArmModel, ModelFileError> {
    load_model_with(path, &crate::urdf::UrdfImport::default())
}

/// As [`load_model`], a URDF read with `urdf` (its tip and base links); a TOML file
/// ignores it.
pub fn load_model_with(
    path: &Path,
    urdf: &crate::urdf::UrdfImport,
) -> Result<ArmModel, ModelFileError> {
    let is_urdf = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
    if is_urdf {
        let text = read_model_text(path)?;
        crate::urdf::from_urdf_str(&text, urdf).map_err(|source| ModelFileError::Urdf {
            path: path.into(),
            source,
        })
    } else {
        load_toml(path)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("test.toml")
    }

    fn assert_same(a: &ArmModel, b: &ArmModel) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.dof(), b.dof());
        let close = |x: f64, y: f64| assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()), "{x} vs {y}");
        for (ja, jb) in a.joints.iter().zip(&b.joints) {
            for (x, y) in [
                (ja.placement.numbers()[0], jb.placement.numbers()[0]),
                (ja.placement.numbers()[1], jb.placement.numbers()[1]),
                (ja.placement.numbers()[2], jb.placement.numbers()[2]),
                (ja.placement.numbers()[3], jb.placement.numbers()[3]),
                (ja.placement.numbers()[4], jb.placement.numbers()[4]),
                (ja.placement.numbers()[5], jb.placement.numbers()[5]),
                (ja.range[0], jb.range[0]),
                (ja.range[1], jb.range[1]),
                (ja.damping, jb.damping),
                (ja.armature, jb.armature),
                (ja.torque_limit, jb.torque_limit),
                (ja.speed_limit, jb.speed_limit),
                (ja.link.mass, jb.link.mass),
            ] {
                close(x, y);
            }
            ja.link
                .com
                .iter()
                .zip(&jb.link.com)
                .for_each(|(x, y)| close(*x, *y));
            ja.link
                .inertia
                .iter()
                .zip(&jb.link.inertia)
                .for_each(|(x, y)| close(*x, *y));
        }
        a.tool.iter().zip(&b.tool).for_each(|(x, y)| close(*x, *y));
    }

    #[test]
    fn toml_round_trips_the_built_in_models() {
        for m in [ArmModel::paper_6dof(), ArmModel::single_joint()] {
            let text = to_toml_string(&m);
            let back = from_toml_str(&text, p()).unwrap();
            assert_same(&back, &m);
            assert_eq!(
                back.joints[0].geometry.is_some(),
                m.joints[0].geometry.is_some()
            );
        }
        let text = to_toml_string(&ArmModel::paper_6dof());
        assert!(
            text.contains("a = 300.0") && text.contains("alpha = -90.0"),
            "{text}"
        );
    }

    #[test]
    fn origin_placements_round_trip_and_mixing_forms_is_an_error() {
        let mut m = ArmModel::paper_6dof();
        for j in &mut m.joints {
            let f = j.placement.frame();
            j.placement = JointPlacement::Origin {
                xyz: [f.pos.x, f.pos.y, f.pos.z],
                rpy: f.rpy(),
            };
        }
        let text = to_toml_string(&m);
        assert!(
            text.contains("origin_xyz") && !text.contains("alpha"),
            "{text}"
        );
        let back = from_toml_str(&text, p()).unwrap();
        assert_same(&m, &back);
        let mixed = text.replacen("origin_xyz", "alpha = 90.0\norigin_xyz", 1);
        let err = from_toml_str(&mixed, p()).unwrap_err().to_string();
        assert!(
            err.contains("either a D-H row") && err.contains("joint 0"),
            "{err}"
        );
    }

    #[test]
    fn malformed_files_name_the_field() {
        let good = to_toml_string(&ArmModel::single_joint());
        let cases = [
            (good.replace("armature = ", "armatur = "), "armatur"),
            (good.replace("damping = 0.05\n", ""), "damping"),
            (good.replace("range = [", "range = [\"x\", "), "range"),
            (
                good.replace("torque_limit = 20.0", "torque_limit = -1.0"),
                "torque_limit",
            ),
            (good.replace("[joint.link]", "[joint.lnk]"), "lnk"),
        ];
        for (text, field) in cases {
            let err = from_toml_str(&text, p()).unwrap_err().to_string();
            assert!(
                err.contains(field) && err.contains("test.toml"),
                "{field}: {err}"
            );
        }
        let no_link = "name = \"x\"\n[[joint]]\nname = \"j\"\nalpha = 0.0\na = 0.0\nd = 0.0\nrange = [-1.0, 1.0]\n\
                       damping = 0.0\narmature = 0.0\ntorque_limit = 1.0\nspeed_limit = 1.0\n";
        let err = from_toml_str(no_link, p()).unwrap_err().to_string();
        assert!(err.contains("geometry") && err.contains("joint 0"), "{err}");
        let six = to_toml_string(&ArmModel::paper_6dof());
        let bad_shape = six.replacen("half_extents = ", "colour = 1\nhalf_extents = ", 1);
        let err = from_toml_str(&bad_shape, p()).unwrap_err().to_string();
        assert!(err.contains("unknown field `colour`"), "{err}");
    }

    #[test]
    fn io_errors_name_the_file() {
        let err = load_model(Path::new("/nonexistent/arm.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("/nonexistent/arm.toml"), "{err}");
    }
}

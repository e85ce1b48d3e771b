//! What the plant reads of an FMU's `modelDescription.xml`: its version, model name,
//! instantiation token, co-simulation capabilities and variables.

use super::{fail, ImportError};
use quick_xml::events::Event;
use quick_xml::Reader;
use std::collections::HashMap;

/// A variable of the model description.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its type element (`Float64`, `UInt32`, ...).
    pub kind: String,
    /// `valueReference`.
    pub vr: u32,
    /// `causality` (default `local`).
    pub causality: String,
    /// `variability` (default `continuous` for Float64, `discrete` otherwise).
    pub variability: String,
}

/// What the plant needs of `modelDescription.xml`.
#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    /// `fmiVersion`.
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `instantiationToken`.
    pub token: String,
    /// The `CoSimulation` element's `modelIdentifier`, if there is one.
    pub cs_model_identifier: Option<String>,
    /// The `CoSimulation` element's `canGetAndSetFMUState`: whether a lane can be reset
    /// by restoring a saved state.
    pub can_get_and_set_state: bool,
    /// The variables by name.
    pub variables: HashMap<String, Variable>,
}

/// Parses `modelDescription.xml`.
pub fn parse_description(xml: &str) -> Result<Description, ImportError> {
    let mut reader = Reader::from_str(xml);
    let mut d = Description {
        fmi_version: String::new(),
        model_name: String::new(),
        token: String::new(),
        cs_model_identifier: None,
        can_get_and_set_state: false,
        variables: HashMap::new(),
    };
    let mut depth_path: Vec<Vec<u8>> = Vec::new();
    // FMI 2.0: the ScalarVariable being read (its type is its child element) and whether
    // it gave a variability.
    let mut scalar: Option<(String, bool)> = None;
    loop {
        let event = reader.read_event().map_err(|e| {
            ImportError(format!(
                "modelDescription.xml is not well-formed XML at byte {}: {e}",
                reader.buffer_position()
            ))
        })?;
        let (element, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                depth_path.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let tag = element.local_name().as_ref().to_vec();
        let mut attrs = HashMap::new();
        for attr in element.attributes() {
            let attr = attr.map_err(|e| {
                ImportError(format!("modelDescription.xml: a malformed attribute: {e}"))
            })?;
            let value = attr
                .decode_and_unescape_value(reader.decoder())
                .map_err(|e| {
                    ImportError(format!("modelDescription.xml: a malformed attribute: {e}"))
                })?;
            attrs.insert(
                String::from_utf8_lossy(attr.key.local_name().as_ref()).into_owned(),
                value.into_owned(),
            );
        }
        let get = |k: &str| attrs.get(k).cloned();
        match (depth_path.len(), tag.as_slice()) {
            (0, b"fmiModelDescription") => {
                d.fmi_version = get("fmiVersion").unwrap_or_default();
                d.model_name = get("modelName").unwrap_or_default();
                // FMI 3.0's instantiationToken is FMI 2.0's guid.
                d.token = get("instantiationToken")
                    .or_else(|| get("guid"))
                    .unwrap_or_default();
            }
            (1, b"CoSimulation") => {
                d.cs_model_identifier = get("modelIdentifier");
                // FMI 3.0 spells it FMUState, FMI 2.0 FMUstate.
                d.can_get_and_set_state = get("canGetAndSetFMUState")
                    .or_else(|| get("canGetAndSetFMUstate"))
                    .is_some_and(|v| v.trim() == "true");
            }
            (3, child) if depth_path[2] == b"ScalarVariable" => {
                // FMI 2.0: the type element of the ScalarVariable just read.
                if let Some((name, given)) = scalar.take() {
                    if let Some(v) = d.variables.get_mut(&name) {
                        v.kind = match child {
                            b"Real" => "Float64".into(),
                            b"Integer" => "Int32".into(),
                            other => String::from_utf8_lossy(other).into_owned(),
                        };
                        if !given && v.kind != "Float64" {
                            v.variability = "discrete".into();
                        }
                    }
                }
            }
            (2, _) if depth_path[1] == b"ModelVariables" => {
                let kind = String::from_utf8_lossy(&tag).into_owned();
                let name = get("name").ok_or_else(|| {
                    ImportError(format!(
                        "modelDescription.xml: a {kind} variable without a name"
                    ))
                })?;
                let vr = get("valueReference")
                    .and_then(|v| v.trim().parse::<u32>().ok())
                    .ok_or_else(|| {
                        ImportError(format!(
                            "modelDescription.xml: variable `{name}` has no valid valueReference"
                        ))
                    })?;
                let variability = get("variability").unwrap_or_else(|| {
                    if kind.starts_with("Float") {
                        "continuous".into()
                    } else {
                        "discrete".into()
                    }
                });
                if tag == b"ScalarVariable" {
                    scalar = Some((name.clone(), get("variability").is_some()));
                }
                let variable = Variable {
                    kind,
                    vr,
                    causality: get("causality").unwrap_or_else(|| "local".into()),
                    variability,
                };
                d.variables.insert(name, variable);
            }
            _ => {}
        }
        if !empty {
            depth_path.push(tag);
        }
    }
    if d.fmi_version.is_empty() {
        return fail("modelDescription.xml has no fmiModelDescription element with an fmiVersion: it is not an FMU's model description");
    }
    Ok(d)
}

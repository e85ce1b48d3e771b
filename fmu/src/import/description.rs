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
                d.token = get("instantiationToken").unwrap_or_default();
            }
            (1, b"CoSimulation") => {
                d.cs_model_identifier = get("modelIdentifier");
                d.can_get_and_set_state =
                    get("canGetAndSetFMUState").is_some_and(|v| v.trim() == "true");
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

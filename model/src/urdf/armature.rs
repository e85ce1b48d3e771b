//! The `armature` attribute cosim adds to URDF's `<dynamics>` (URDF itself has none, and
//! `urdf-rs` does not read it), read with a real XML parser (`quick-xml`): comments,
//! whitespace around `=` and look-alike attribute names are what XML says they are.

use super::UrdfError;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::collections::HashMap;

/// The `armature` attribute of the `<dynamics>` element of every `<robot>`-level
/// `<joint name="…">`, by joint name. Joints without one, or whose value is not a number,
/// are absent (they get [`UrdfImport::default_armature`](super::UrdfImport)).
pub(super) fn armatures(text: &str) -> Result<HashMap<String, f64>, UrdfError> {
    let mut reader = Reader::from_str(text);
    let mut out = HashMap::new();
    // Open elements from the root; the joint being read (its name), if any.
    let mut path: Vec<Vec<u8>> = Vec::new();
    let mut joint: Option<String> = None;
    loop {
        let event = reader
            .read_event()
            .map_err(|e| bad_xml(text, &reader, format!("malformed XML: {e}")))?;
        let (element, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                if path.pop().as_deref() == Some(b"joint".as_slice()) && path.len() == 1 {
                    joint = None;
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let tag = element.local_name().as_ref().to_vec();
        let depth = path.len();
        if depth == 1 && path[0] == b"robot" && tag == b"joint" {
            joint = attribute(text, &reader, element, b"name")?;
        } else if depth == 2 && tag == b"dynamics" {
            if let (Some(name), Some(value)) =
                (&joint, attribute(text, &reader, element, b"armature")?)
            {
                if let Ok(v) = value.trim().parse::<f64>() {
                    out.insert(name.clone(), v);
                }
            }
        }
        if empty {
            if depth == 1 && tag == b"joint" {
                joint = None;
            }
        } else {
            path.push(tag);
        }
    }
    Ok(out)
}

/// The unescaped value of attribute `key` of `element`, if present.
fn attribute(
    text: &str,
    reader: &Reader<&[u8]>,
    element: &BytesStart<'_>,
    key: &[u8],
) -> Result<Option<String>, UrdfError> {
    for attr in element.attributes() {
        let attr = attr.map_err(|e| bad_xml(text, reader, format!("malformed attribute: {e}")))?;
        if attr.key.local_name().as_ref() == key {
            let value = attr
                .decode_and_unescape_value(reader.decoder())
                .map_err(|e| bad_xml(text, reader, format!("malformed attribute: {e}")))?;
            return Ok(Some(value.into_owned()));
        }
    }
    Ok(None)
}

fn bad_xml(text: &str, reader: &Reader<&[u8]>, e: impl std::fmt::Display) -> UrdfError {
    let offset = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
    let before = text.get(..offset.min(text.len())).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    UrdfError::Parse(format!("line {line}, column {column}: {e}"))
}

/// The attributes URDF reads as numbers (one, or three for a vector), by element.
const NUMERIC: [(&[u8], &[&[u8]]); 6] = [
    (b"mass", &[b"value"]),
    (b"limit", &[b"lower", b"upper", b"effort", b"velocity"]),
    (b"dynamics", &[b"damping", b"friction"]),
    (
        b"inertia",
        &[b"ixx", b"ixy", b"ixz", b"iyy", b"iyz", b"izz"],
    ),
    (b"origin", &[b"xyz", b"rpy"]),
    (b"axis", &[b"xyz"]),
];

/// Every numeric attribute of `element` holds finite numbers (the URDF parser would say
/// "invalid float literal" with no place).
fn check_numbers(
    text: &str,
    reader: &Reader<&[u8]>,
    element: &BytesStart<'_>,
) -> Result<(), UrdfError> {
    let tag = element.local_name();
    let Some((_, keys)) = NUMERIC.iter().find(|(t, _)| *t == tag.as_ref()) else {
        return Ok(());
    };
    for key in *keys {
        let Some(value) = attribute(text, reader, element, key)? else {
            continue;
        };
        let numbers: Vec<Option<f64>> = value
            .split_whitespace()
            .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        if numbers.is_empty() || numbers.iter().any(Option::is_none) {
            return Err(bad_xml(
                text,
                reader,
                format!(
                    "<{} {}=\"{value}\">: expected finite numbers",
                    String::from_utf8_lossy(tag.as_ref()),
                    String::from_utf8_lossy(key)
                ),
            ));
        }
    }
    Ok(())
}

/// Checks that `text` is well-formed XML with a `<robot>` root element, naming the line
/// of the first fault (the URDF parser's own messages carry no position).
pub(super) fn check_xml(text: &str) -> Result<(), UrdfError> {
    let mut reader = Reader::from_str(text);
    let mut root: Option<Vec<u8>> = None;
    let mut depth = 0usize;
    loop {
        match reader
            .read_event()
            .map_err(|e| bad_xml(text, &reader, format!("malformed XML: {e}")))?
        {
            Event::Start(e) => {
                root.get_or_insert_with(|| e.local_name().as_ref().to_vec());
                check_numbers(text, &reader, &e)?;
                depth += 1;
            }
            Event::Empty(e) => {
                root.get_or_insert_with(|| e.local_name().as_ref().to_vec());
                check_numbers(text, &reader, &e)?;
            }
            Event::End(_) => depth = depth.saturating_sub(1),
            Event::Eof => break,
            _ => {}
        }
    }
    match root {
        None => Err(UrdfError::Parse(
            "the file holds no XML element: a URDF is one <robot name=\"...\"> element holding <link> and <joint> elements".into(),
        )),
        Some(_) if depth > 0 => Err(bad_xml(
            text,
            &reader,
            "the file ends inside an element (a closing tag is missing)",
        )),
        Some(r) if r != b"robot" => Err(UrdfError::Parse(format!(
            "the root element is <{}>, not <robot>",
            String::from_utf8_lossy(&r)
        ))),
        Some(_) => Ok(()),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn joint(open: &str, dynamics: &str) -> String {
        format!(
            r#"<robot name="r"><link name="a"/><link name="b"/>
            <joint {open} type="revolute"><parent link="a"/><child link="b"/>{dynamics}</joint>
            </robot>"#
        )
    }

    #[test]
    fn reads_the_armature_of_each_joint() {
        let text = joint(
            r#"name="j1""#,
            r#"<dynamics damping="0.1" armature="0.25"/>"#,
        );
        assert_eq!(armatures(&text).unwrap().get("j1"), Some(&0.25));
    }

    #[test]
    fn spaces_around_the_equals_sign_are_allowed() {
        let text = joint(
            r#"name = "j1""#,
            r#"<dynamics damping = "0.1" armature = '0.25' />"#,
        );
        assert_eq!(armatures(&text).unwrap().get("j1"), Some(&0.25));
    }

    #[test]
    fn a_commented_out_armature_is_not_read() {
        let text = joint(
            r#"name="j1""#,
            r#"<!-- <dynamics armature="9"/> --><dynamics damping="0.1"/>"#,
        );
        assert_eq!(armatures(&text).unwrap().get("j1"), None);
        let text = joint(
            r#"name="j1""#,
            r#"<dynamics damping="0.1"/><!-- <dynamics armature="9"/> -->"#,
        );
        assert_eq!(armatures(&text).unwrap().get("j1"), None);
    }

    #[test]
    fn look_alike_attribute_names_are_not_read() {
        let text = joint(
            r#"xname="wrong" name="j1""#,
            r#"<dynamics xarmature="9" armature="0.5"/>"#,
        );
        let got = armatures(&text).unwrap();
        assert_eq!(got.get("j1"), Some(&0.5));
        assert_eq!(got.get("wrong"), None);
    }

    #[test]
    fn only_robot_level_joints_count() {
        let text = r#"<robot name="r">
            <transmission name="t"><joint name="j1"><dynamics armature="9"/></joint></transmission>
            </robot>"#;
        assert!(armatures(text).unwrap().is_empty());
    }
}

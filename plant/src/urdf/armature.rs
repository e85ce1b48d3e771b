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
        let event = reader.read_event().map_err(|e| bad_xml(&reader, e))?;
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
            joint = attribute(&reader, element, b"name")?;
        } else if depth == 2 && tag == b"dynamics" {
            if let (Some(name), Some(value)) = (&joint, attribute(&reader, element, b"armature")?) {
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
    reader: &Reader<&[u8]>,
    element: &BytesStart<'_>,
    key: &[u8],
) -> Result<Option<String>, UrdfError> {
    for attr in element.attributes() {
        let attr = attr.map_err(|e| bad_xml(reader, e))?;
        if attr.key.local_name().as_ref() == key {
            let value = attr
                .decode_and_unescape_value(reader.decoder())
                .map_err(|e| bad_xml(reader, e))?;
            return Ok(Some(value.into_owned()));
        }
    }
    Ok(None)
}

fn bad_xml(reader: &Reader<&[u8]>, e: impl std::fmt::Display) -> UrdfError {
    UrdfError::Parse(format!(
        "XML error near byte {}: {e}",
        reader.buffer_position()
    ))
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

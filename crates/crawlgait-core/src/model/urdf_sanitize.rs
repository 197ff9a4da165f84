//! The tolerant pre-pass of URDF reading: the document reduced to what crawlgait reads, with a
//! note for everything left out that a reader might expect to matter.
//!
//! The URDFs that ROS and the big model collections ship carry much that urdf-rs, a strict serde
//! reader, refuses or that crawlgait never uses: `<visual>` elements with materials whose
//! `<texture/>` has no file name, vendor extensions (`<gazebo>`, `<ros2_control>`, `<sensor>`,
//! xacro leftovers in a namespace), `<transmission>` blocks. This pass walks the XML once (xml-rs)
//! and writes a document of only the elements crawlgait reads, so that urdf-rs parses the rest
//! exactly as before:
//!
//! - `<robot>`: `<link>` and `<joint>`; `<material>`, `<gazebo>` and `<transmission>` are dropped
//!   without a note (documented as ignored), any other element with one note per element name.
//! - `<link>`: `<inertial>` (`<origin>`, `<mass>`, `<inertia>`) and `<collision>` (`<origin>`,
//!   `<geometry>`); `<visual>` is dropped without a note.
//! - `<geometry>`: `<box>`, `<cylinder>`, `<capsule>`, `<sphere>`, `<mesh>`. A `<mesh>` without a
//!   `filename`, or a geometry of an unknown kind, drops its `<collision>` with a note.
//! - `<joint>`: `<origin>`, `<parent>`, `<child>`, `<axis>`, `<limit>`, `<mimic>`; `<dynamics>`,
//!   `<calibration>` and `<safety_controller>` are dropped without a note.
//! - Elements and attributes in a namespace (`xacro:...`) are dropped with a note; text content is
//!   dropped (URDF carries its values in attributes).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use xml::common::Position as _;
use xml::reader::{EventReader, ParserConfig, XmlEvent};

use crate::{Error, Result};

/// The reduced document and what was left out of it.
#[derive(Debug)]
pub(crate) struct Sanitized {
    /// The document urdf-rs parses.
    pub text: String,
    /// One line per kind of thing left out, for the user.
    pub notes: Vec<String>,
}

/// What happens to an element, by its parent's kind.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Keep {
    /// Written out.
    Yes,
    /// Left out, documented: no note.
    Quietly,
    /// Left out with a note.
    Noted,
}

fn keep(parent: &str, name: &str) -> Keep {
    let kept: &[&str] = match parent {
        "" => &["robot"],
        "robot" => &["link", "joint"],
        "link" => &["inertial", "collision"],
        "inertial" => &["origin", "mass", "inertia"],
        "collision" => &["origin", "geometry"],
        "geometry" => &["box", "cylinder", "capsule", "sphere", "mesh"],
        "joint" => &["origin", "parent", "child", "axis", "limit", "mimic"],
        _ => &[],
    };
    if kept.contains(&name) {
        return Keep::Yes;
    }
    let quiet: &[&str] = match parent {
        "robot" => &["material", "gazebo", "transmission"],
        "link" => &["visual"],
        "joint" => &["dynamics", "calibration", "safety_controller"],
        _ => &[],
    };
    if quiet.contains(&name) {
        Keep::Quietly
    } else {
        Keep::Noted
    }
}

/// An element being written, with what it needs at its end.
struct Open {
    name: String,
    /// Byte offset in the output where this element starts (a collision that turns out to be
    /// unusable is cut back to here).
    start: usize,
    /// A collision's problem, found inside it: the collision is dropped at its end.
    drop_reason: Option<String>,
}

/// Reduces `text` to the elements crawlgait reads. `source_name` names the file in errors.
pub(crate) fn sanitize(text: &str, source_name: &str) -> Result<Sanitized> {
    let config = ParserConfig::new()
        .trim_whitespace(true)
        .ignore_comments(true)
        .cdata_to_characters(true);
    let reader = EventReader::new_with_config(text.as_bytes(), config);
    let mut out = String::with_capacity(text.len() / 2);
    let mut stack: Vec<Open> = Vec::new();
    // Depth of the element being skipped (with everything inside it), if any.
    let mut skipping: Option<usize> = None;
    let mut depth = 0usize;
    let mut left_out: BTreeMap<String, usize> = BTreeMap::new();
    let mut notes: Vec<String> = Vec::new();
    let mut current_link = String::new();
    let mut saw_root = false;
    for event in reader {
        let event = event.map_err(|e| Error::UrdfSyntax {
            source_name: source_name.to_string(),
            message: format!(
                "line {}, column {}: {}",
                e.position().row + 1,
                e.position().column + 1,
                e.msg()
            ),
        })?;
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                depth += 1;
                if skipping.is_some() {
                    continue;
                }
                let parent = stack.last().map_or("", |o| o.name.as_str());
                let local = name.local_name.as_str();
                let written = match &name.prefix {
                    Some(prefix) => format!("{prefix}:{local}"),
                    None => local.to_string(),
                };
                if parent.is_empty() {
                    if saw_root || local != "robot" || name.prefix.is_some() {
                        return Err(Error::UrdfSyntax {
                            source_name: source_name.to_string(),
                            message: format!(
                                "the document's root element is <{written}>, not <robot>: this \
                                 is not a URDF file"
                            ),
                        });
                    }
                    saw_root = true;
                }
                let decision = if name.prefix.is_some() {
                    Keep::Noted
                } else {
                    keep(parent, local)
                };
                if decision != Keep::Yes {
                    if decision == Keep::Noted {
                        let key = if parent.is_empty() {
                            format!("<{written}>")
                        } else {
                            format!("<{written}> in <{parent}>")
                        };
                        *left_out.entry(key).or_default() += 1;
                    }
                    skipping = Some(depth);
                    continue;
                }
                if local == "link" {
                    current_link = attributes
                        .iter()
                        .find(|a| a.name.local_name == "name" && a.name.prefix.is_none())
                        .map(|a| a.value.clone())
                        .unwrap_or_default();
                }
                if local == "mesh"
                    && !attributes
                        .iter()
                        .any(|a| a.name.local_name == "filename" && a.name.prefix.is_none())
                {
                    if let Some(collision) = stack.iter_mut().rev().find(|o| o.name == "collision")
                    {
                        collision.drop_reason = Some(format!(
                            "link '{current_link}': a <collision> <mesh> without a filename \
                             attribute is left out"
                        ));
                    }
                }
                let start = out.len();
                out.push('<');
                out.push_str(local);
                for attribute in &attributes {
                    if attribute.name.prefix.is_some() {
                        *left_out
                            .entry(format!("attribute {} of <{local}>", attribute.name))
                            .or_default() += 1;
                        continue;
                    }
                    out.push(' ');
                    out.push_str(&attribute.name.local_name);
                    out.push_str("=\"");
                    out.push_str(&crate::io::escape_markup(&attribute.value));
                    out.push('"');
                }
                out.push('>');
                stack.push(Open {
                    name: local.to_string(),
                    start,
                    drop_reason: None,
                });
            }
            XmlEvent::EndElement { .. } => {
                if let Some(at) = skipping {
                    if at == depth {
                        skipping = None;
                    }
                    depth -= 1;
                    continue;
                }
                depth -= 1;
                let Some(open) = stack.pop() else { continue };
                if let Some(reason) = open.drop_reason {
                    out.truncate(open.start);
                    notes.push(reason);
                    continue;
                }
                let _ = write!(out, "</{}>", open.name);
            }
            _ => {}
        }
    }
    if !saw_root {
        return Err(Error::UrdfSyntax {
            source_name: source_name.to_string(),
            message: "the document has no <robot> element".to_string(),
        });
    }
    for (what, count) in left_out {
        let times = if count == 1 {
            String::new()
        } else {
            format!(" ({count} times)")
        };
        notes.push(format!("{what} is not read{times}"));
    }
    Ok(Sanitized { text: out, notes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_what_is_read_and_notes_the_rest() {
        let text = r#"<?xml version="1.0"?>
<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <material name="m"><texture/></material>
  <xacro:property name="p" value="1"/>
  <link name="a">
    <visual><geometry><mesh filename="a.dae"/></geometry><material name="m"><texture/></material></visual>
    <collision><geometry><box size="1 2 3"/></geometry></collision>
    <collision><geometry><mesh scale="1 1 1"/></geometry></collision>
    <sensor name="s"/>
  </link>
  <link name="b"/>
  <joint name="j" type="revolute">
    <parent link="a"/><child link="b"/><dynamics damping="1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <gazebo reference="a"><mu1>1</mu1></gazebo>
  <ros2_control name="x"/>
</robot>"#;
        let s = sanitize(text, "t.urdf").unwrap();
        assert_eq!(
            s.text,
            "<robot name=\"r\"><link name=\"a\"><collision><geometry><box size=\"1 2 3\">\
             </box></geometry></collision></link><link name=\"b\"></link><joint name=\"j\" \
             type=\"revolute\"><parent link=\"a\"></parent><child link=\"b\"></child><limit \
             lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"></limit></joint></robot>"
        );
        let notes = s.notes.join("\n");
        assert!(
            notes.contains("link 'a'") && notes.contains("without a filename"),
            "{notes}"
        );
        assert!(notes.contains("<xacro:property> in <robot>"), "{notes}");
        assert!(notes.contains("<sensor> in <link>"), "{notes}");
        assert!(notes.contains("<ros2_control> in <robot>"), "{notes}");
        assert!(
            !notes.contains("gazebo") && !notes.contains("visual"),
            "{notes}"
        );
        // What is left parses.
        urdf_rs::read_from_string(&s.text).unwrap();
    }

    #[test]
    fn refuses_what_is_not_a_urdf() {
        let e = sanitize("<sdf><model/></sdf>", "m.sdf")
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.sdf") && e.contains("<sdf>"), "{e}");
        let e = sanitize("<robot><link", "bad.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.urdf") && e.contains("line 1"), "{e}");
        let e = sanitize("<?xml version=\"1.0\"?>", "empty.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.contains("empty.urdf"), "{e}");
    }

    #[test]
    fn escapes_attribute_values() {
        let s = sanitize(r#"<robot name="a&amp;b &quot;c&quot;"/>"#, "t").unwrap();
        assert_eq!(s.text, "<robot name=\"a&amp;b &quot;c&quot;\"></robot>");
    }
}

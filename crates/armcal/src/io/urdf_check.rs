//! What a URDF must be before a chain is taken from it, checked in two passes:
//! - on the text, before the XML parser sees it: the nesting of elements is at most
//!   [`MAX_XML_DEPTH`] (the parser recurses once per level and would overflow the
//!   stack), and every `quat_xyzw` is four finite numbers of norm 1 (urdf-rs turns a
//!   zero or NaN quaternion into the identity rotation without a word);
//! - on the parsed document: at most [`MAX_URDF_ELEMENTS`] links and joints, every name
//!   used once, every link the child of at most one joint, and no cycle, so that the
//!   links form the tree the chain is a path of.
//!
//! Each refusal is a [`UrdfError`] in a [`FileError::Urdf`] naming the line.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::urdf::UrdfError;
use crate::error::FileError;
use crate::limits::{MAX_URDF_ELEMENTS, MAX_XML_DEPTH};

fn at_offset(path: &Path, text: &str, offset: usize, source: UrdfError) -> FileError {
    FileError::Urdf {
        path: path.to_path_buf(),
        line: 1 + text[..offset.min(text.len())].matches('\n').count(),
        source,
    }
}

/// The byte offset just past the first `end` at or after `from` (the text's end when
/// there is none).
fn past(text: &str, from: usize, end: &str) -> usize {
    text[from..].find(end).map_or(text.len(), |e| from + e + end.len())
}

/// The text pass (module docs): nesting depth and quaternions. Linear in the text's
/// length; comments, CDATA, processing instructions and declarations are skipped, and
/// a `>` inside a quoted attribute value does not end a tag.
pub(crate) fn check_text(text: &str, path: &Path) -> Result<(), FileError> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        let Some(lt) = text[i..].find('<').map(|k| i + k) else {
            break;
        };
        let rest = &text[lt..];
        if rest.starts_with("<!--") {
            i = past(text, lt, "-->");
        } else if rest.starts_with("<![CDATA[") {
            i = past(text, lt, "]]>");
        } else if rest.starts_with("<?") {
            i = past(text, lt, "?>");
        } else if rest.starts_with("<!") {
            // A declaration; an internal subset [...] may hold '>'.
            let mut k = lt + 2;
            let mut bracket = 0i32;
            while k < bytes.len() {
                match bytes[k] {
                    b'[' => bracket += 1,
                    b']' => bracket -= 1,
                    b'>' if bracket <= 0 => break,
                    _ => {}
                }
                k += 1;
            }
            i = k + 1;
        } else if rest.starts_with("</") {
            depth = depth.saturating_sub(1);
            i = past(text, lt, ">");
        } else {
            // A start tag: up to the '>' outside quotes.
            let mut k = lt + 1;
            let mut quote = None;
            while k < bytes.len() {
                let c = bytes[k];
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) => {}
                    None if c == b'"' || c == b'\'' => quote = Some(c),
                    None if c == b'>' => break,
                    None => {}
                }
                k += 1;
            }
            let tag = &text[lt..k.min(text.len())];
            if let Some(written) = attribute(tag, "quat_xyzw") {
                check_quaternion(written).map_err(|e| at_offset(path, text, lt, e))?;
            }
            if !tag.ends_with('/') {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(at_offset(path, text, lt, UrdfError::TooDeep { max: MAX_XML_DEPTH }));
                }
            }
            i = k + 1;
        }
    }
    Ok(())
}

/// The value of attribute `name` in a start tag's text (`<origin xyz="…" …`).
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let mut from = 0;
    while let Some(k) = tag[from..].find(name).map(|k| from + k) {
        from = k + name.len();
        let before = tag[..k].chars().next_back();
        if !before.is_some_and(char::is_whitespace) {
            continue;
        }
        let after = tag[from..].trim_start();
        let Some(after) = after.strip_prefix('=') else { continue };
        let after = after.trim_start();
        let q = after.chars().next()?;
        if q != '"' && q != '\'' {
            continue;
        }
        let value = &after[1..];
        return Some(value.find(q).map_or(value, |e| &value[..e]));
    }
    None
}

/// A `quat_xyzw` value must be four finite numbers of norm 1 (to 10⁻³, the rounding of
/// a quaternion written to four decimals).
fn check_quaternion(written: &str) -> Result<(), UrdfError> {
    let values: Vec<f64> = written
        .split_whitespace()
        .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
        .collect();
    let norm = if values.len() == 4 {
        values.iter().map(|v| v * v).sum::<f64>().sqrt()
    } else {
        f64::NAN
    };
    if norm.is_finite() && (norm - 1.0).abs() <= 1e-3 {
        Ok(())
    } else {
        Err(UrdfError::BadQuaternion {
            written: written.chars().take(80).collect(),
            norm,
        })
    }
}

/// The document pass (module docs): counts, names, one parent per link, no cycle.
pub(crate) fn check_tree(robot: &urdf_rs::Robot, text: &str, path: &Path) -> Result<(), FileError> {
    let fail = |name: &str, source| FileError::Urdf {
        path: path.to_path_buf(),
        line: if name.is_empty() { 1 } else { line_of(text, name) },
        source,
    };
    let count = robot.links.len() + robot.joints.len();
    if count > MAX_URDF_ELEMENTS {
        return Err(fail(
            "",
            UrdfError::TooMany {
                what: "links and joints",
                count,
                max: MAX_URDF_ELEMENTS,
            },
        ));
    }
    for (kind, names) in [
        ("link", robot.links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>()),
        ("joint", robot.joints.iter().map(|j| j.name.as_str()).collect()),
    ] {
        let mut seen = std::collections::BTreeSet::new();
        for name in names {
            if !seen.insert(name) {
                // The line of the second one.
                let first = line_of(text, name);
                let second = text
                    .match_indices(&format!("name=\"{name}\""))
                    .nth(1)
                    .map_or(first, |(at, _)| 1 + text[..at].matches('\n').count());
                return Err(FileError::Urdf {
                    path: path.to_path_buf(),
                    line: second,
                    source: UrdfError::DuplicateName {
                        kind,
                        name: name.to_string(),
                    },
                });
            }
        }
    }
    let mut parent: BTreeMap<&str, &urdf_rs::Joint> = BTreeMap::new();
    for j in &robot.joints {
        if let Some(first) = parent.insert(j.child.link.as_str(), j) {
            return Err(fail(
                &j.name,
                UrdfError::TwoParents {
                    link: j.child.link.clone(),
                    first: first.name.clone(),
                    second: j.name.clone(),
                },
            ));
        }
    }
    // Every link has at most one parent: walking up from any link either ends at a root
    // or, within as many steps as there are joints, returns to a link seen on this walk.
    let mut done: std::collections::BTreeSet<&str> = std::collections::BTreeSet::new();
    for l in &robot.links {
        let mut walk = std::collections::BTreeSet::new();
        let mut at = l.name.as_str();
        while let Some(j) = parent.get(at) {
            if done.contains(at) {
                break;
            }
            if !walk.insert(at) {
                return Err(fail(&j.name, UrdfError::Cycle { link: at.to_string() }));
            }
            at = j.parent.link.as_str();
        }
        done.extend(walk);
    }
    Ok(())
}

/// The 1-based line of the first `name="…"` attribute equal to `name` in `text` (1 when
/// it is not found).
pub(crate) fn line_of(text: &str, name: &str) -> usize {
    for quote in ['"', '\''] {
        let needle = format!("name={quote}{name}{quote}");
        if let Some(at) = text.find(&needle) {
            return 1 + text[..at].matches('\n').count();
        }
    }
    1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attributes_are_found_by_name_only() {
        assert_eq!(
            attribute(r#"<origin xyz="1 2 3" quat_xyzw="0 0 0 1"/"#, "quat_xyzw"),
            Some("0 0 0 1")
        );
        assert_eq!(attribute(r#"<origin my_quat_xyzw="x"/"#, "quat_xyzw"), None);
        assert_eq!(
            attribute(r#"<origin quat_xyzw = '0 0 1 0'/"#, "quat_xyzw"),
            Some("0 0 1 0")
        );
    }

    #[test]
    fn only_unit_quaternions_pass() {
        assert!(check_quaternion("0 0 0 1").is_ok());
        assert!(check_quaternion("0.7071 0 0 0.7071").is_ok());
        for bad in ["0 0 0 0", "nan 0 0 1", "0 0 1", "0 0 0 2", "inf 0 0 1"] {
            assert!(check_quaternion(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn depth_counts_open_elements_not_comments_or_quoted_brackets() {
        let p = Path::new("t.urdf");
        let ok = format!(
            "<robot a='>'><!-- <a><a><a> -->{}{}</robot>",
            "<a>".repeat(MAX_XML_DEPTH - 1),
            "</a>".repeat(MAX_XML_DEPTH - 1)
        );
        assert!(check_text(&ok, p).is_ok());
        let deep = format!("<robot>{}", "<a>".repeat(MAX_XML_DEPTH));
        assert!(matches!(
            check_text(&deep, p),
            Err(FileError::Urdf {
                source: UrdfError::TooDeep { .. },
                ..
            })
        ));
        let flat = format!("<robot>{}</robot>", "<a/>".repeat(10 * MAX_XML_DEPTH));
        assert!(check_text(&flat, p).is_ok());
    }
}

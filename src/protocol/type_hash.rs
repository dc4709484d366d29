//! ROS 2 type hashes (REP 2011, `RIHS01_…`): the SHA-256 of a message type's description, as
//! `rosidl_generator_type_description` computes it, which rmw_zenoh puts in every key expression
//! and liveliness token (`crate::ros::zenoh`), so that a ROS 2 node on rmw_zenoh matches the
//! swarm's topics only with the same message definitions.
//!
//! The description is JSON of the type's fields and of every type it uses (sorted by name,
//! each once), each field as its name and `{type_id, capacity, string_capacity,
//! nested_type_name}` (the ids of `type_description_interfaces/FieldType`); default values,
//! constants and comments are left out. It is written with Python's `json.dumps` separators
//! (`", "` and `": "`) and hashed as UTF-8. The definitions come from
//! [`evoswarm_msgs::schema::definition`]: this package's `.msg` files and the standard types
//! the nodes publish.

use sha2::{Digest, Sha256};

/// `type_description_interfaces/FieldType`'s id of a primitive `.msg` type.
fn primitive_id(t: &str) -> Option<u8> {
    Some(match t {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

/// The id of a nested (message) type.
const NESTED: u8 = 1;
/// What an array suffix adds to the element's id: `[N]`, `[<=N]`, `[]`.
const ARRAY: u8 = 48;
const BOUNDED_SEQUENCE: u8 = 96;
const UNBOUNDED_SEQUENCE: u8 = 144;

/// One field's type in the description.
#[derive(Debug, PartialEq)]
struct FieldType {
    id: u8,
    capacity: u64,
    string_capacity: u64,
    /// `pkg/msg/Name` of a nested type, else empty.
    nested: String,
}

/// `pkg/msg/Name` of a type written `pkg/Name` or `pkg/msg/Name`.
fn full_name(t: &str) -> String {
    match t.split('/').collect::<Vec<_>>()[..] {
        [pkg, name] => format!("{pkg}/msg/{name}"),
        _ => t.to_string(),
    }
}

/// The type of a field written `t` (`uint8[7]`, `string<=10`, `geometry_msgs/Pose[]`).
fn field_type(t: &str) -> Result<FieldType, String> {
    let (base, array) = match t.split_once('[') {
        Some((b, rest)) => (b, Some(rest.trim_end_matches(']'))),
        None => (t, None),
    };
    let number = |s: &str| {
        s.parse::<u64>()
            .map_err(|_| format!("{t:?}: {s:?} is not a size"))
    };
    let (base, string_capacity, bounded_string) = match base.split_once("<=") {
        Some((b, n)) => (b, number(n)?, true),
        None => (base, 0, false),
    };
    let (mut id, nested) = match primitive_id(base) {
        Some(_) if bounded_string => (if base == "wstring" { 22 } else { 21 }, String::new()),
        Some(id) => (id, String::new()),
        None if base.contains('/') => (NESTED, full_name(base)),
        None => return Err(format!("{t:?}: unknown type {base:?}")),
    };
    let capacity = match array {
        None => 0,
        Some("") => {
            id += UNBOUNDED_SEQUENCE;
            0
        }
        Some(n) => match n.strip_prefix("<=") {
            Some(n) => {
                id += BOUNDED_SEQUENCE;
                number(n)?
            }
            None => {
                id += ARRAY;
                number(n)?
            }
        },
    };
    Ok(FieldType {
        id,
        capacity,
        string_capacity,
        nested,
    })
}

/// The fields of a definition, as (name, type); constants, comments and defaults left out. A
/// message without fields gets the one rosidl gives it.
fn fields(text: &str) -> Result<Vec<(String, FieldType)>, String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() || line.contains('=') && !line.contains("<=") {
            continue;
        }
        let mut words = line.split_whitespace();
        let (Some(t), Some(name)) = (words.next(), words.next()) else {
            return Err(format!("{line:?}: not a field"));
        };
        out.push((name.to_string(), field_type(t)?));
    }
    if out.is_empty() {
        out.push((
            "structure_needs_at_least_one_member".into(),
            field_type("uint8")?,
        ));
    }
    Ok(out)
}

/// A JSON string as Python's `json.dumps(ensure_ascii=True)` writes it.
fn json_string(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 || (c as u32) > 0x7e => {
                let mut buf = [0u16; 2];
                for u in c.encode_utf16(&mut buf) {
                    out.push_str(&format!("\\u{u:04x}"));
                }
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// One type's description as JSON: `{"type_name": …, "fields": […]}`.
fn description(name: &str, fields: &[(String, FieldType)]) -> String {
    let fields: Vec<String> = fields
        .iter()
        .map(|(n, t)| {
            format!(
                "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": {}, \
                 \"string_capacity\": {}, \"nested_type_name\": {}}}}}",
                json_string(n),
                t.id,
                t.capacity,
                t.string_capacity,
                json_string(&t.nested)
            )
        })
        .collect();
    format!(
        "{{\"type_name\": {}, \"fields\": [{}]}}",
        json_string(name),
        fields.join(", ")
    )
}

/// The hashed text of type `ros` (`pkg/msg/Name` or `pkg/Name`), with `definition` giving each
/// type's `.msg` text.
fn hashed_text(ros: &str, definition: impl Fn(&str) -> Option<String>) -> Result<String, String> {
    let root = full_name(ros);
    let def = |t: &str| definition(t).ok_or_else(|| format!("no definition of {t}"));
    let own = fields(&def(&root)?)?;
    let mut referenced = std::collections::BTreeMap::new();
    let mut todo: Vec<String> = own.iter().map(|(_, t)| t.nested.clone()).collect();
    while let Some(t) = todo.pop() {
        if t.is_empty() || referenced.contains_key(&t) {
            continue;
        }
        let f = fields(&def(&t)?)?;
        todo.extend(f.iter().map(|(_, t)| t.nested.clone()));
        referenced.insert(t, f);
    }
    let referenced: Vec<String> = referenced.iter().map(|(n, f)| description(n, f)).collect();
    Ok(format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        description(&root, &own),
        referenced.join(", ")
    ))
}

/// The type hash of `ros` with the given definitions, `RIHS01_` and 64 hex digits.
fn hash_with(ros: &str, definition: impl Fn(&str) -> Option<String>) -> Result<String, String> {
    let text = hashed_text(ros, definition)?;
    let digest = Sha256::digest(text.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    Ok(format!("RIHS01_{hex}"))
}

/// The type hash of a message the swarm uses (`evoswarm_msgs/msg/Perception`,
/// `rosgraph_msgs/msg/Clock`, …); an error names a type whose definition is not known here.
pub fn type_hash(ros: &str) -> Result<String, String> {
    hash_with(ros, |t| {
        evoswarm_msgs::schema::definition(t).map(str::to_string)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hashes published by ROS 2 Jazzy (`ros2 interface` / rmw_zenoh key expressions).
    #[test]
    fn hashes_match_those_of_ros_2() {
        let string = hash_with("std_msgs/msg/String", |t| {
            (t == "std_msgs/msg/String").then(|| "string data".to_string())
        });
        assert_eq!(
            string.unwrap(),
            "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
        );
        // Nested: Twist uses Vector3 twice, described once.
        assert_eq!(
            type_hash("geometry_msgs/msg/Twist").unwrap(),
            "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
        );
    }

    #[test]
    fn field_types_follow_type_description_interfaces() {
        let t = |s| field_type(s).unwrap();
        assert_eq!((t("uint8[7]").id, t("uint8[7]").capacity), (51, 7));
        assert_eq!(t("uint32[]").id, 151);
        assert_eq!((t("int32[<=3]").id, t("int32[<=3]").capacity), (102, 3));
        assert_eq!(
            (t("string<=10").id, t("string<=10").string_capacity),
            (21, 10)
        );
        let p = t("geometry_msgs/Pose[]");
        assert_eq!((p.id, p.nested.as_str()), (145, "geometry_msgs/msg/Pose"));
        assert!(field_type("float128").is_err());
    }

    #[test]
    fn constants_and_defaults_are_left_out() {
        let f = fields("uint8 MOVE=0\nuint8 command 3 # a default\n").unwrap();
        assert_eq!(f.len(), 1);
        assert_eq!(f[0].0, "command");
    }

    #[test]
    fn every_type_of_the_swarm_has_a_hash() {
        for (n, _) in evoswarm_msgs::schema::OURS {
            let h = type_hash(&format!("evoswarm_msgs/msg/{n}")).unwrap();
            assert_eq!(h.len(), 7 + 64, "{n}");
        }
        for (_, r, _) in evoswarm_msgs::schema::STANDARD {
            type_hash(r).unwrap();
        }
        assert!(type_hash("nav_msgs/msg/Odometry").is_err());
        assert_ne!(
            type_hash("evoswarm_msgs/msg/Perception"),
            type_hash("evoswarm_msgs/msg/Operation")
        );
    }
}

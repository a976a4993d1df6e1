//! The YAML form of a tree, for scenario and tree files. A node is either a string in the
//! notation or a one-key mapping:
//!
//! ```yaml
//! then:
//!   - place: cup
//!   - and:
//!       - place: tea
//!       - "(PLACE sugar)"
//! ```
//!
//! A whole file may also hold `tree: <node>`.

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::model::{Action, Goal, Node, NodeKind};
use crate::{parse, validate, Pos, TreeError};

/// A tree node as YAML holds it, before checking.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum YamlNode {
    Text(String),
    Map(BTreeMap<String, YamlValue>),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum YamlValue {
    List(Vec<YamlNode>),
    Word(String),
}

#[derive(Deserialize)]
#[serde(untagged)]
enum TreeFile {
    Wrapped { tree: YamlNode },
    Bare(YamlNode),
}

/// Parse a YAML document holding a tree (bare, or under `tree:`).
pub fn from_yaml(text: &str) -> Result<Node, TreeError> {
    let file: TreeFile = serde_saphyr::from_str(text).map_err(|e| yaml_error(&e.to_string()))?;
    let node = match file {
        TreeFile::Wrapped { tree } => tree,
        TreeFile::Bare(n) => n,
    };
    let root = to_node(&node, "tree")?;
    validate(&root)?;
    Ok(root)
}

fn yaml_error(msg: &str) -> TreeError {
    // serde-saphyr reports "line N column M"; keep the position when it gives one.
    let num_after = |key: &str| -> Option<usize> {
        let i = msg.find(key)? + key.len();
        msg[i..]
            .trim_start()
            .chars()
            .take_while(char::is_ascii_digit)
            .collect::<String>()
            .parse()
            .ok()
    };
    let pos = Pos {
        line: num_after("line").unwrap_or(1),
        col: num_after("column").unwrap_or(1),
    };
    TreeError::Yaml {
        pos,
        what: msg.to_string(),
    }
}

/// Convert (without the whole-tree checks) a YAML node; `path` names it in errors.
pub fn to_node(y: &YamlNode, path: &str) -> Result<Node, TreeError> {
    let err = |what: String| TreeError::YamlNode {
        path: path.to_string(),
        what,
    };
    match y {
        YamlNode::Text(s) => parse(s).map_err(|e| err(format!("in '{s}': {e}"))),
        YamlNode::Map(m) => {
            if m.len() != 1 {
                let keys: Vec<&str> = m.keys().map(String::as_str).collect();
                return Err(err(format!(
                    "a node is a mapping with exactly one key, found {keys:?}"
                )));
            }
            let Some((key, value)) = m.iter().next() else {
                return Err(err("empty mapping".into()));
            };
            if let Some(goal) = Goal::from_keyword(key) {
                let YamlValue::List(items) = value else {
                    return Err(err(format!("'{key}' takes a list of children")));
                };
                let children = items
                    .iter()
                    .enumerate()
                    .map(|(i, c)| to_node(c, &format!("{path}.{}[{i}]", key.to_ascii_lowercase())))
                    .collect::<Result<Vec<_>, _>>()?;
                if children.is_empty() {
                    return Err(err(format!("'{key}' has no children")));
                }
                Ok(Node::goal(goal, children))
            } else if let Some(action) = Action::from_keyword(key) {
                match value {
                    YamlValue::Word(object)
                        if !object.trim().is_empty() && !object.contains(char::is_whitespace) =>
                    {
                        Ok(Node::behavior(action, object.trim()))
                    }
                    _ => Err(err(format!("'{key}' takes one object name"))),
                }
            } else {
                Err(err(format!(
                    "unknown key '{key}' (constraints: THEN, AND, OR, WHILE, SKILL; behaviors: {})",
                    Action::known()
                )))
            }
        }
    }
}

/// The YAML form of a tree, two-space indented, lower-case keys.
pub fn to_yaml(root: &Node) -> String {
    let mut out = String::new();
    emit(root, 0, &mut out);
    out
}

fn emit(node: &Node, indent: usize, out: &mut String) {
    let pad = " ".repeat(indent);
    match &node.kind {
        NodeKind::Behavior(b) => out.push_str(&format!(
            "{}: {}\n",
            b.action.keyword().to_ascii_lowercase(),
            b.object
        )),
        NodeKind::Goal { goal, children } => {
            out.push_str(&format!("{}:\n", goal.keyword().to_ascii_lowercase()));
            for c in children {
                out.push_str(&format!("{pad}  - "));
                emit(c, indent + 4, out);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_and_string_nodes_mix() {
        let y = "then:\n  - place: Cup\n  - and:\n      - place: tea\n      - \"(PLACE sugar)\"\n";
        let t = from_yaml(y).expect("valid");
        assert_eq!(
            t.to_string(),
            "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))"
        );
        let w = from_yaml("tree: \"((PLACE a)OR(PLACE b))\"\n").expect("valid");
        assert_eq!(w.to_string(), "((PLACE a)OR(PLACE b))");
    }

    #[test]
    fn to_yaml_round_trips() {
        let t = parse("(((HOLD g)WHILE((PLACE a)THEN(PLACE b)))AND(PLACE c))").expect("valid");
        let y = to_yaml(&t);
        assert_eq!(from_yaml(&y).expect("own output parses"), t, "{y}");
    }

    #[test]
    fn errors_name_the_node() {
        let e = from_yaml("then:\n  - place: a\n  - xor:\n      - place: b\n").expect_err("xor");
        assert!(
            matches!(&e, TreeError::YamlNode { path, .. } if path == "tree.then[1]"),
            "{e}"
        );
        let e = from_yaml("then:\n  - place: a\n  - place: a\n").expect_err("dup");
        assert!(matches!(e, TreeError::DuplicateObject { .. }), "{e}");
        let e = from_yaml("then: [\n").expect_err("broken yaml");
        assert!(matches!(e, TreeError::Yaml { .. }), "{e}");
    }
}

//! Skills (seed 7.2.5): named task trees, read from YAML, offered under one SKILL node.
//!
//! ```yaml
//! skills:
//!   - name: tea making
//!     words: [tea]          # optional: what the robot calls it ("Do you want tea?")
//!     description: brew a hot cup of tea with sugar        # optional
//!     examples: ["I am thirsty", "I'd like a cup of tea"]  # optional example requests
//!     tree: "((Place Cup)THEN((Place Tea)AND(Place Sugar)))"
//! ```
//!
//! The name, description, words and examples are what the sentence-embedding score compares
//! a request with ([`Skill::texts`]).
//!
//! `tree` is notation or the YAML tree form of `teamtree_tree::yaml`. Object names ending in
//! digits (`bread1`, `bread2`) are instances of one object class (`bread`): that is the
//! name matched against the objects on the table and scored.

use std::path::Path;

use serde::Deserialize;
use teamtree_tree::yaml::YamlNode;
use teamtree_tree::{Goal, Node, NodeKind};

use crate::error::{Result, SemanticError};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SkillsFile {
    skills: Vec<SkillEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SkillEntry {
    name: String,
    tree: YamlNode,
    #[serde(default)]
    words: Vec<String>,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    examples: Vec<String>,
}

/// One skill: a name, its tree, the words the robot uses for it, and optionally what it is
/// and how people ask for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Skill {
    pub name: String,
    pub tree: Node,
    pub words: Vec<String>,
    pub description: Option<String>,
    pub examples: Vec<String>,
}

impl Skill {
    /// What the robot calls the skill: its first display word, else its name.
    pub fn display(&self) -> &str {
        self.words
            .first()
            .map_or(self.name.as_str(), String::as_str)
    }

    /// What a request is compared with by the embedding score: the name, the description,
    /// the words and the example requests, each once.
    pub fn texts(&self) -> Vec<String> {
        let mut out: Vec<String> = vec![self.name.clone()];
        let rest = self
            .description
            .iter()
            .chain(&self.words)
            .chain(&self.examples);
        for t in rest {
            if !out.contains(t) {
                out.push(t.clone());
            }
        }
        out
    }

    /// The object classes the skill uses, in tree order, each once.
    pub fn objects(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for b in self.tree.behaviors() {
            let class = object_class(&b.object);
            if !out.contains(&class) {
                out.push(class);
            }
        }
        out
    }
}

/// The skills of a file, in file order (the order breaks ties).
#[derive(Debug, Clone, PartialEq)]
pub struct SkillSet {
    pub skills: Vec<Skill>,
}

/// The object class of an object name: trailing digits and `_` removed (`bread1` -> `bread`).
pub fn object_class(name: &str) -> String {
    let lower = name.trim().to_lowercase();
    let stripped = lower
        .trim_end_matches(|c: char| c.is_ascii_digit())
        .trim_end_matches(['_', '-']);
    if stripped.is_empty() {
        lower
    } else {
        stripped.to_string()
    }
}

impl SkillSet {
    /// Parse a skills file; `source_name` names it in errors.
    pub fn from_yaml(text: &str, source_name: &str) -> Result<SkillSet> {
        let err = |what: String| SemanticError::SkillsFile {
            source_name: source_name.to_string(),
            what,
        };
        let file: SkillsFile = serde_saphyr::from_str(text).map_err(|e| err(e.to_string()))?;
        if file.skills.is_empty() {
            return Err(err("no skills listed under `skills:`".to_string()));
        }
        let mut skills: Vec<Skill> = Vec::new();
        for (i, entry) in file.skills.into_iter().enumerate() {
            let name = entry.name.trim().to_string();
            if name.is_empty() {
                return Err(err(format!("skill {} has an empty name", i + 1)));
            }
            if skills.iter().any(|s| s.name == name) {
                return Err(err(format!("skill '{name}' is listed twice")));
            }
            let tree_err = |source| SemanticError::SkillTree {
                source_name: source_name.to_string(),
                skill: name.clone(),
                source,
            };
            let tree = teamtree_tree::yaml::to_node(&entry.tree, &format!("skills[{i}].tree"))
                .map_err(tree_err)?;
            teamtree_tree::validate(&tree).map_err(tree_err)?;
            let trimmed = |v: Vec<String>| -> Vec<String> {
                v.into_iter()
                    .map(|w| w.trim().to_string())
                    .filter(|w| !w.is_empty())
                    .collect()
            };
            let description = entry
                .description
                .map(|d| d.trim().to_string())
                .filter(|d| !d.is_empty());
            skills.push(Skill {
                name,
                tree,
                words: trimmed(entry.words),
                description,
                examples: trimmed(entry.examples),
            });
        }
        Ok(SkillSet { skills })
    }

    /// Read a skills file.
    pub fn load(path: &Path) -> Result<SkillSet> {
        let text = std::fs::read_to_string(path).map_err(|source| SemanticError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        SkillSet::from_yaml(&text, &path.display().to_string())
    }

    /// The SKILL node offering every skill, `(SKILL child1 child2 ...)`, for the runtime.
    pub fn skill_node(&self) -> Node {
        Node::goal(
            Goal::Skill,
            self.skills.iter().map(|s| s.tree.clone()).collect(),
        )
    }

    /// Every object class any skill uses, in file order, each once.
    pub fn objects(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for s in &self.skills {
            for o in s.objects() {
                if !out.contains(&o) {
                    out.push(o);
                }
            }
        }
        out
    }

    pub fn find(&self, name: &str) -> Option<usize> {
        self.skills
            .iter()
            .position(|s| s.name.eq_ignore_ascii_case(name))
    }
}

/// A skill as an entry of a skills file (strings quoted, the tree in notation).
pub fn skill_entry_yaml(skill: &Skill) -> String {
    let q = |t: &str| serde_json::Value::String(t.to_string()).to_string();
    let list = |v: &[String]| v.iter().map(|t| q(t)).collect::<Vec<_>>().join(", ");
    let mut out = format!("  - name: {}\n", q(&skill.name));
    if !skill.words.is_empty() {
        out.push_str(&format!("    words: [{}]\n", list(&skill.words)));
    }
    if let Some(d) = &skill.description {
        out.push_str(&format!("    description: {}\n", q(d)));
    }
    if !skill.examples.is_empty() {
        out.push_str(&format!("    examples: [{}]\n", list(&skill.examples)));
    }
    out.push_str(&format!("    tree: {}\n", q(&skill.tree.to_string())));
    out
}

/// Add `skill` to the skills file at `path` (created when missing), keeping what the file
/// already says, comments included. Refused when the file does not parse or already has a
/// skill of that name; the file is replaced only once the result parses.
pub fn add_skill_to_file(path: &Path, skill: &Skill) -> Result<SkillSet> {
    let source_name = path.display().to_string();
    let existing = match std::fs::read_to_string(path) {
        Ok(t) => Some(t),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(source) => {
            return Err(SemanticError::Read {
                path: path.to_path_buf(),
                source,
            })
        }
    };
    let mut text = match &existing {
        Some(t) => {
            let set = SkillSet::from_yaml(t, &source_name)?;
            if set.find(&skill.name).is_some() {
                return Err(SemanticError::SkillsFile {
                    source_name,
                    what: format!("already has a skill named '{}'", skill.name),
                });
            }
            let mut t = t.clone();
            if !t.ends_with('\n') {
                t.push('\n');
            }
            t
        }
        None => "# Skills for `teamtree ask --skills` and SKILL nodes (see examples/skills.yaml).\nskills:\n".to_string(),
    };
    text.push_str(&skill_entry_yaml(skill));
    let set = SkillSet::from_yaml(&text, &source_name)?;
    let tmp = path.with_extension("yaml.tmp");
    let write = |p: &Path| -> std::io::Result<()> {
        std::fs::write(p, &text)?;
        std::fs::rename(p, path)
    };
    write(&tmp).map_err(|source| SemanticError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(set)
}

/// The part of `node` that can run with the objects for which `present(class)` holds, or
/// `None` when it cannot run at all:
/// - a behavior needs its object;
/// - THEN and WHILE need every child;
/// - AND drops behavior children whose object is missing (they are optional extras, the same
///   parts the refinement dialogue may drop) but needs every goal child;
/// - OR and SKILL keep the alternatives that can run and need at least one.
///
/// A goal left with one child is replaced by that child.
pub fn available_tree(node: &Node, present: &dyn Fn(&str) -> bool) -> Option<Node> {
    match &node.kind {
        NodeKind::Behavior(b) => present(&object_class(&b.object)).then(|| node.clone()),
        NodeKind::Goal { goal, children } => {
            let mut kept = Vec::new();
            for c in children {
                match (available_tree(c, present), goal, c.as_behavior().is_some()) {
                    (Some(k), _, _) => kept.push(k),
                    (None, Goal::Or | Goal::Skill, _) | (None, Goal::And, true) => {}
                    (None, _, _) => return None,
                }
            }
            match kept.len() {
                0 => None,
                1 if children.len() > 1 || *goal != Goal::Skill => kept.pop(),
                _ => Some(Node {
                    kind: NodeKind::Goal {
                        goal: *goal,
                        children: kept,
                    },
                    pos: node.pos,
                }),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = include_str!("../../../examples/skills.yaml");

    #[test]
    fn example_file_has_the_seed_skills() {
        let set = SkillSet::from_yaml(EXAMPLE, "skills.yaml").unwrap();
        assert_eq!(set.skills.len(), 2);
        assert_eq!(
            set.skills[0].tree.to_string(),
            "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))"
        );
        assert_eq!(
            set.skills[1].tree.to_string(),
            "((PLACE bread1)THEN((PLACE meat)OR(PLACE lettuce))THEN(PLACE bread2))"
        );
        assert_eq!(set.skills[1].objects(), vec!["bread", "meat", "lettuce"]);
        assert_eq!(set.skills[0].display(), "tea");
        let node = set.skill_node();
        assert_eq!(node.as_goal(), Some(Goal::Skill));
        assert_eq!(node.children().len(), 2);
        assert_eq!(teamtree_tree::parse(&node.to_string()).unwrap(), node);
    }

    #[test]
    fn object_classes() {
        assert_eq!(object_class("Bread1"), "bread");
        assert_eq!(object_class("bread_2"), "bread");
        assert_eq!(object_class("42"), "42");
        assert_eq!(object_class("teapot"), "teapot");
    }

    #[test]
    fn bad_files_are_named_errors() {
        let e = SkillSet::from_yaml(
            "skills:\n  - name: x\n    tree: \"((PLACE a)THEN\"\n",
            "mine.yaml",
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("mine.yaml: skill 'x'"), "{e}");
        let e = SkillSet::from_yaml(
            "skills:\n  - name: x\n    tree: \"(PLACE a)\"\n    colour: red\n",
            "m.yaml",
        )
        .unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = SkillSet::from_yaml("skills: []\n", "m.yaml").unwrap_err();
        assert!(e.to_string().contains("no skills"), "{e}");
        let twice =
            "skills:\n  - {name: a, tree: \"(PLACE x)\"}\n  - {name: a, tree: \"(PLACE y)\"}\n";
        assert!(SkillSet::from_yaml(twice, "m")
            .unwrap_err()
            .to_string()
            .contains("twice"));
    }

    #[test]
    fn availability_follows_the_constraints() {
        let set = SkillSet::from_yaml(EXAMPLE, "skills.yaml").unwrap();
        let on = |objs: &'static [&'static str]| move |o: &str| objs.contains(&o);
        let tea = &set.skills[0].tree;
        let sandwich = &set.skills[1].tree;
        let all = available_tree(tea, &on(&["cup", "tea", "sugar"])).unwrap();
        assert_eq!(&all, tea);
        // Sugar is an optional AND behavior: tea without sugar still runs.
        assert_eq!(
            available_tree(tea, &on(&["cup", "tea"]))
                .unwrap()
                .to_string(),
            "((PLACE cup)THEN(PLACE tea))"
        );
        // The cup is a THEN step: no cup, no tea.
        assert!(available_tree(tea, &on(&["tea", "sugar"])).is_none());
        // One OR alternative is enough.
        assert_eq!(
            available_tree(sandwich, &on(&["bread", "lettuce"]))
                .unwrap()
                .to_string(),
            "((PLACE bread1)THEN(PLACE lettuce)THEN(PLACE bread2))"
        );
        assert!(available_tree(sandwich, &on(&["meat", "lettuce"])).is_none());
    }
}

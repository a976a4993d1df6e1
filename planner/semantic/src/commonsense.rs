//! The commonsense relation table that stands in for ConceptNet: one atom per line,
//! `concept -> relation -> concept`, `#` starts a comment. Concepts are words or phrases
//! (spaces become `_`, as in WordNet); relations are single words such as `causes`, `desires`,
//! `is_a`, `used_for`.

use crate::error::{Result, SemanticError};

/// The table shipped with the crate (`planner/semantic/data/commonsense.txt`).
pub const DEFAULT_TABLE: &str = include_str!("../data/commonsense.txt");

/// One commonsense atom `(relation, concept, concept)`, as in seed section 7.1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommonsenseAtom {
    pub relation: String,
    pub from: String,
    pub to: String,
    /// 1-based line in the table it came from.
    pub line: usize,
}

/// Normalise a concept: lower case, inner spaces to `_`.
pub fn concept_key(text: &str) -> String {
    text.split_whitespace()
        .collect::<Vec<_>>()
        .join("_")
        .to_lowercase()
}

/// Parse a table; `source_name` names it in errors.
pub fn parse_table(text: &str, source_name: &str) -> Result<Vec<CommonsenseAtom>> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let err = |what: String| SemanticError::Commonsense {
            source_name: source_name.to_string(),
            line: i + 1,
            what,
        };
        let parts: Vec<&str> = line.split("->").map(str::trim).collect();
        if parts.len() != 3 {
            return Err(err(format!("'{line}' has {} part(s)", parts.len())));
        }
        let (from, relation, to) = (
            concept_key(parts[0]),
            concept_key(parts[1]),
            concept_key(parts[2]),
        );
        if from.is_empty() || to.is_empty() {
            return Err(err(format!("'{line}' has an empty concept")));
        }
        if relation.is_empty() || !relation.chars().all(|c| c.is_ascii_lowercase() || c == '_') {
            return Err(err(format!(
                "relation '{}' must be one word of letters and '_'",
                parts[1]
            )));
        }
        out.push(CommonsenseAtom {
            relation,
            from,
            to,
            line: i + 1,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_atoms_and_comments() {
        let atoms = parse_table(
            "# c\nhot -> causes -> thirst\n\nIced Tea -> is_a -> drink # x\n",
            "t",
        )
        .unwrap();
        assert_eq!(atoms.len(), 2);
        assert_eq!(
            (
                atoms[0].from.as_str(),
                atoms[0].relation.as_str(),
                atoms[0].to.as_str()
            ),
            ("hot", "causes", "thirst")
        );
        assert_eq!(atoms[1].from, "iced_tea");
        assert_eq!(atoms[1].line, 4);
    }

    #[test]
    fn bad_lines_name_the_line() {
        let e =
            parse_table("hot -> causes -> thirst\nhot causes thirst\n", "mine.txt").unwrap_err();
        assert!(e.to_string().starts_with("mine.txt:2:"), "{e}");
        let e = parse_table("a -> caus3s! -> b\n", "m").unwrap_err();
        assert!(e.to_string().contains("relation"), "{e}");
    }

    #[test]
    fn default_table_parses() {
        let atoms = parse_table(DEFAULT_TABLE, "default").unwrap();
        assert!(atoms
            .iter()
            .any(|a| a.from == "hot" && a.relation == "causes" && a.to == "thirst"));
    }
}

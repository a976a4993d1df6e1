//! Demonstrations: the orders in which a teacher placed the objects, good (complete, valid
//! executions) and bad (invalid; complete or broken off part way).
//!
//! DEMOS.yaml:
//!
//! ```yaml
//! good:
//!   - [blue_leg, green_leg, yellow_bar, pink_bar, orange_top]
//! bad:
//!   - [pink_bar, purple_top, yellow_bar, blue_leg, green_leg]
//! ```

use serde::Deserialize;

use crate::language::{Alphabet, Expr};
use crate::{DemoKind, LearnError};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DemosFile {
    good: Vec<Vec<String>>,
    #[serde(default)]
    bad: Vec<Vec<String>>,
}

/// Checked demonstrations over numbered objects: ids follow the order in which objects first
/// appear in the good demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct Demos {
    pub alphabet: Alphabet,
    pub good: Vec<Vec<u8>>,
    pub bad: Vec<Vec<u8>>,
}

impl Demos {
    /// Read DEMOS.yaml text; `source_name` names the input in errors.
    pub fn from_yaml(text: &str, source_name: &str) -> Result<Demos, LearnError> {
        let file: DemosFile = serde_saphyr::from_str(text).map_err(|e| LearnError::Yaml {
            source_name: source_name.to_string(),
            what: e.to_string(),
        })?;
        Demos::from_names(&file.good, &file.bad, source_name)
    }

    /// Read a DEMOS.yaml file.
    pub fn load(path: &std::path::Path) -> Result<Demos, LearnError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| LearnError::Io {
            path: name.clone(),
            source,
        })?;
        Demos::from_yaml(&text, &name)
    }

    /// Check and number demonstrations given as object names.
    pub fn from_names<S: AsRef<str>>(
        good: &[Vec<S>],
        bad: &[Vec<S>],
        source_name: &str,
    ) -> Result<Demos, LearnError> {
        let src = || source_name.to_string();
        if good.is_empty() {
            return Err(LearnError::NoGood { source_name: src() });
        }
        let mut alphabet = Alphabet::new();
        let check = |kind: DemoKind,
                     list: &[Vec<S>],
                     alphabet: &mut Alphabet|
         -> Result<Vec<Vec<u8>>, LearnError> {
            let mut out = Vec::with_capacity(list.len());
            for (index, demo) in list.iter().enumerate() {
                if demo.is_empty() {
                    return Err(LearnError::EmptyDemo {
                        source_name: src(),
                        kind,
                        index,
                    });
                }
                let mut ids = Vec::with_capacity(demo.len());
                for (position, name) in demo.iter().enumerate() {
                    let name = name.as_ref().trim();
                    if name.is_empty() {
                        return Err(LearnError::EmptyObject {
                            source_name: src(),
                            kind,
                            index,
                            position,
                        });
                    }
                    let id = match kind {
                        DemoKind::Good => alphabet.intern(name)?,
                        DemoKind::Bad => {
                            alphabet.id(name).ok_or_else(|| LearnError::UnknownObject {
                                source_name: src(),
                                index,
                                object: name.to_ascii_lowercase(),
                            })?
                        }
                    };
                    if let Some(first) = ids.iter().position(|&o| o == id) {
                        return Err(LearnError::RepeatedObject {
                            source_name: src(),
                            kind,
                            index,
                            object: alphabet.name(id).to_string(),
                            first,
                            second: position,
                        });
                    }
                    ids.push(id);
                }
                out.push(ids);
            }
            Ok(out)
        };
        let good = check(DemoKind::Good, good, &mut alphabet)?;
        let bad = check(DemoKind::Bad, bad, &mut alphabet)?;
        Ok(Demos {
            alphabet,
            good,
            bad,
        })
    }

    /// Number of objects.
    pub fn objects(&self) -> usize {
        self.alphabet.len()
    }

    /// How many good demonstrations `tree` accepts as complete sequences, and how many bad
    /// ones it accepts as a prefix of a complete sequence (a complete one included).
    pub fn score(&self, tree: &Expr) -> (usize, usize) {
        let good = self.good.iter().filter(|d| tree.accepts(d)).count();
        let bad = self.bad.iter().filter(|d| tree.accepts_prefix(d)).count();
        (good, bad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        match Demos::from_yaml(text, "demos.yaml") {
            Ok(d) => panic!("accepted {d:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn reads_and_numbers_objects() {
        let d = Demos::from_yaml(
            "good:\n  - [a, B, c]\n  - [b, a, c]\nbad:\n  - [c, a]\n",
            "x",
        );
        let d = match d {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(d.alphabet.names(), ["a", "b", "c"]);
        assert_eq!(d.good, vec![vec![0, 1, 2], vec![1, 0, 2]]);
        assert_eq!(d.bad, vec![vec![2, 0]]);
        let no_bad = Demos::from_yaml("good: [[a]]", "x").map(|d| d.bad.len());
        assert_eq!(no_bad.ok(), Some(0));
    }

    #[test]
    fn bad_files_get_clear_errors() {
        assert_eq!(
            err("good:\n  - [a, b]\nbad:\n  - [b, a]\n  - [a, z]\n"),
            "demos.yaml: bad[1] names 'z', which is in no good demonstration"
        );
        assert_eq!(
            err("good:\n  - [a, b]\n  - [b, a, b]\n"),
            "demos.yaml: good[1] places 'b' twice (positions 0 and 2)"
        );
        assert_eq!(
            err("good:\n  - [a, b]\nbad:\n  - [a, a]\n"),
            "demos.yaml: bad[0] places 'a' twice (positions 0 and 1)"
        );
        assert_eq!(
            err("good: []\n"),
            "demos.yaml: no good demonstrations (the `good` list is empty)"
        );
        assert_eq!(
            err("good:\n  - [a]\n  - []\n"),
            "demos.yaml: good[1] is empty"
        );
        assert_eq!(
            err("good:\n  - [a]\nbad:\n  - []\n"),
            "demos.yaml: bad[0] is empty"
        );
        assert_eq!(
            err("good:\n  - [a, '']\n"),
            "demos.yaml: good[0] has an empty object name at position 1"
        );
        let unknown = err("good:\n  - [a]\nugly:\n  - [a]\n");
        assert!(
            unknown.starts_with("demos.yaml: ") && unknown.contains("ugly"),
            "{unknown}"
        );
        let missing = err("bad:\n  - [a]\n");
        assert!(missing.contains("good"), "{missing}");
        let shape = err("good: [a, b]\n");
        assert!(shape.starts_with("demos.yaml: "), "{shape}");
    }
}

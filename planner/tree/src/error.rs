/// A place in the input: 1-based line and column (columns count characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Pos {
    pub line: usize,
    pub col: usize,
}

impl std::fmt::Display for Pos {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TreeError {
    #[error("{pos}: '(' is never closed")]
    Unclosed { pos: Pos },
    #[error("{pos}: ')' has no matching '('")]
    UnmatchedClose { pos: Pos },
    #[error("{pos}: unknown constraint '{word}' (expected THEN, AND, OR, WHILE or SKILL)")]
    UnknownConstraint { pos: Pos, word: String },
    #[error("{pos}: unknown behavior '{word}' (expected one of {known})")]
    UnknownBehavior {
        pos: Pos,
        word: String,
        known: String,
    },
    #[error("{pos}: empty node '()'")]
    EmptyNode { pos: Pos },
    #[error("{pos}: {what}")]
    Malformed { pos: Pos, what: String },
    #[error("{pos}: mixed operators {first} and {second} in one group; add parentheses to say which binds first")]
    MixedOperators {
        pos: Pos,
        first: String,
        second: String,
    },
    #[error("{pos}: {kind} needs at least {min} children, has {got}")]
    TooFewChildren {
        pos: Pos,
        kind: String,
        min: usize,
        got: usize,
    },
    #[error("{pos}: object '{object}' is used twice (first at {first})")]
    DuplicateObject {
        pos: Pos,
        object: String,
        first: Pos,
    },
    #[error("{pos}: HOLD {object} must be a direct child of WHILE")]
    HoldOutsideWhile { pos: Pos, object: String },
    #[error("{pos}: {what}")]
    Yaml { pos: Pos, what: String },
    #[error("at {path}: {what}")]
    YamlNode { path: String, what: String },
    #[error("{source}:{inner}")]
    InSource {
        source: String,
        #[source]
        inner: Box<TreeError>,
    },
}

impl TreeError {
    /// Line and column, where the error has one (YAML structure errors name a path instead).
    pub fn pos(&self) -> Option<Pos> {
        Some(match self {
            TreeError::Unclosed { pos }
            | TreeError::UnmatchedClose { pos }
            | TreeError::UnknownConstraint { pos, .. }
            | TreeError::UnknownBehavior { pos, .. }
            | TreeError::EmptyNode { pos }
            | TreeError::Malformed { pos, .. }
            | TreeError::MixedOperators { pos, .. }
            | TreeError::TooFewChildren { pos, .. }
            | TreeError::DuplicateObject { pos, .. }
            | TreeError::HoldOutsideWhile { pos, .. }
            | TreeError::Yaml { pos, .. } => *pos,
            TreeError::YamlNode { .. } => return None,
            TreeError::InSource { inner, .. } => return inner.pos(),
        })
    }

    /// Name the file (or "<arg>") the error is in.
    pub fn in_source(self, source: &str) -> TreeError {
        match self {
            TreeError::InSource { .. } => self,
            other => TreeError::InSource {
                source: source.to_string(),
                inner: Box::new(other),
            },
        }
    }
}

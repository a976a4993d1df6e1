use teamtree_tree::TreeError;

/// Which list of DEMOS.yaml a demonstration is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DemoKind {
    Good,
    Bad,
}

impl std::fmt::Display for DemoKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            DemoKind::Good => "good",
            DemoKind::Bad => "bad",
        })
    }
}

/// Everything that can go wrong while reading demonstrations, comparing trees or learning.
/// Demonstration indices are 0-based, as in `good[0]`.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    #[error("{source_name}: {what}")]
    Yaml { source_name: String, what: String },
    #[error("{source_name}: no good demonstrations (the `good` list is empty)")]
    NoGood { source_name: String },
    #[error("{source_name}: {kind}[{index}] is empty")]
    EmptyDemo {
        source_name: String,
        kind: DemoKind,
        index: usize,
    },
    #[error("{source_name}: {kind}[{index}] has an empty object name at position {position}")]
    EmptyObject {
        source_name: String,
        kind: DemoKind,
        index: usize,
        position: usize,
    },
    #[error(
        "{source_name}: {kind}[{index}] places '{object}' twice (positions {first} and {second})"
    )]
    RepeatedObject {
        source_name: String,
        kind: DemoKind,
        index: usize,
        object: String,
        first: usize,
        second: usize,
    },
    #[error("{source_name}: bad[{index}] names '{object}', which is in no good demonstration")]
    UnknownObject {
        source_name: String,
        index: usize,
        object: String,
    },
    #[error("{count} objects; the learner handles at most {max}")]
    TooManyObjects { count: usize, max: usize },
    #[error("the tree uses {goal}, which has no sequence language here (only THEN, AND and OR)")]
    UnsupportedGoal { goal: String },
    #[error("the tree uses object '{object}' twice")]
    TreeRepeatsObject { object: String },
    #[error("invalid learner setting {name} = {value}: {why}")]
    Config {
        name: &'static str,
        value: String,
        why: &'static str,
    },
    #[error("{method} learned nothing: {why}")]
    NothingLearned {
        method: &'static str,
        why: &'static str,
    },
    #[error("gene ({left} {constraint} {right}) names rule {missing}; only {rules} are stored")]
    UnknownRule {
        left: u32,
        constraint: String,
        right: u32,
        missing: u32,
        rules: usize,
    },
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Tree(#[from] TreeError),
}

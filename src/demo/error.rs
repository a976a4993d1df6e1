use thiserror::Error;

/// What can go wrong capturing demonstrations or confirming and executing a learned tree.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DemoError {
    /// The demonstration script is malformed or does not fit the scenario.
    #[error("{source_name}: {}{reason}", if field.is_empty() { String::new() } else { format!("{field}: ") })]
    Script {
        source_name: String,
        /// The offending field, e.g. `demos[2].good[1]` (empty when the YAML itself is bad).
        field: String,
        reason: String,
    },
    /// The scenario does not suit the capture (a field named).
    #[error("{source_name}: {field}: {reason}")]
    Scenario {
        source_name: String,
        field: String,
        reason: String,
    },
    #[error("cannot read {path}: {reason}")]
    Io { path: String, reason: String },
    #[error("cannot write {path}: {reason}")]
    Write { path: String, reason: String },
    /// The scenario: loading it, or running the learned tree in it (`teamtree::run`'s error,
    /// as text: its type is not exported).
    #[error("{reason}")]
    Run { reason: String },
    #[error("the twin: {0}")]
    Twin(#[from] teamtree_sim::TwinError),
    #[error("the MuJoCo twin: {reason}")]
    Mujoco { reason: String },
    /// The camera or the color-blob tracker.
    #[error("perception ({what}): {reason}")]
    Perception { what: String, reason: String },
    /// A demonstration did not finish in the simulated time it was given.
    #[error("demonstration {index} ({kind}) did not finish within {limit_s} s simulated: {what}")]
    Unfinished {
        index: usize,
        kind: String,
        limit_s: f64,
        what: String,
    },
    #[error("learning: {reason}")]
    Learn { reason: String },
    /// The learned tree names an object the scenario does not have.
    #[error("the learned tree does not fit {scenario}: {reason}")]
    TreeDoesNotFit { scenario: String, reason: String },
    #[error("no answer to \"{question}\"")]
    NoAnswer { question: String },
    #[error("no learned tree was confirmed after {tries} tries")]
    NotConfirmed { tries: usize },
}

use thiserror::Error;

/// What can go wrong loading or running a scenario.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("{source_name}: {}{reason}", if field.is_empty() { String::new() } else { format!("{field}: ") })]
    Scenario {
        source_name: String,
        /// The offending field, e.g. `objects[2].target` (empty when the YAML itself is bad).
        field: String,
        reason: String,
    },
    #[error("cannot read {path}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{what} is not available yet: {reason}")]
    NotAvailable { what: String, reason: String },
    #[error("the twin: {0}")]
    Twin(#[from] teamtree_sim::TwinError),
    #[error("device of '{agent}': {reason}")]
    Device { agent: String, reason: String },
    #[error("network: {0}")]
    Network(String),
    /// What an observer of the run (the recording, the live topics) could not take.
    #[error("recording the run")]
    Record(#[source] super::engine::ObserverError),
}

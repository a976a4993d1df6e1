use thiserror::Error;

/// What can go wrong loading or running a scenario.
#[derive(Debug, Error)]
#[non_exhaustive]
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
    /// The scenario's request could not be turned into a tree (its skills, the semantic
    /// memory, the refinement dialogue).
    #[error("{source_name}: request")]
    Request {
        source_name: String,
        #[source]
        source: Box<RequestError>,
    },
    /// What an observer of the run (the recording, the live topics) could not take.
    #[error("recording the run")]
    Record(#[source] super::engine::ObserverError),
}

/// Why a request did not become a tree.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RequestError {
    /// The skills file, the semantic memory or the choice among the skills.
    #[error(transparent)]
    Semantic(#[from] teamtree_semantic::SemanticError),
    /// The sentence embedding (its model, the skills' examples).
    #[error(transparent)]
    Embedding(Box<teamtree_embed::EmbedError>),
    /// A refinement question got no answer.
    #[error("no answer came")]
    Answer(#[source] super::scenario::AnswerFailure),
    /// The refinement dialogue ended without a tree to run (declined, no end).
    #[error("{0}")]
    Dialogue(String),
}

impl From<teamtree_embed::EmbedError> for RequestError {
    fn from(e: teamtree_embed::EmbedError) -> RequestError {
        RequestError::Embedding(Box::new(e))
    }
}

impl RunError {
    /// Whether what the user gave is at fault (the scenario and the files it names, a feature
    /// asked for that is not there), not the machine (the twin, a device, the network, the
    /// recording).
    pub fn is_input(&self) -> bool {
        match self {
            RunError::Scenario { .. }
            | RunError::Io { .. }
            | RunError::NotAvailable { .. }
            | RunError::Request { .. } => true,
            RunError::Twin(_)
            | RunError::Device { .. }
            | RunError::Network(_)
            | RunError::Record(_) => false,
        }
    }
}

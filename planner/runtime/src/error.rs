/// Runtime failures: transports, configuration, agents that disagree about the tree.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RuntimeError {
    #[error("transport '{transport}' failed: {reason}")]
    Transport { transport: String, reason: String },
    #[error("agent '{agent}': {what}")]
    Agent { agent: String, what: String },
    #[error("team configuration: {what}")]
    Config { what: String },
    #[error("agent '{agent}': a device failed: {source}")]
    Device {
        agent: String,
        #[source]
        source: teamtree_hal::HalError,
    },
    #[error("node {node} is not a behavior of this tree")]
    NotABehavior { node: u32 },
}

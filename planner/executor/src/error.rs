/// Errors of the executor crate: world files and the devices behind it.
#[derive(Debug, thiserror::Error)]
pub enum ExecutorError {
    #[error("cannot read world file {path}: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {reason}")]
    WorldFile { path: String, reason: String },
    #[error("{path}: field '{field}': {reason}")]
    Field {
        path: String,
        field: String,
        reason: String,
    },
    #[error("{what}: {source}")]
    Device {
        what: String,
        #[source]
        source: teamtree_hal::HalError,
    },
}

/// Everything that can go wrong in the drivers: message definitions, CDR bytes, DDS.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DriverError {
    /// A `.msg` definition that does not parse.
    #[error("{file}:{line}: {what}")]
    MsgParse {
        file: String,
        line: usize,
        what: String,
    },
    /// A field refers to a message type the registry does not hold.
    #[error("unknown message type '{name}' (used by {used_by})")]
    UnknownType { name: String, used_by: String },
    /// A message type that (directly or through its fields) contains itself.
    #[error("message type '{name}' contains itself")]
    RecursiveType { name: String },
    /// The bytes end before `field` does.
    #[error(
        "CDR truncated at field '{field}': needs {need} bytes at offset {offset}, {have} left"
    )]
    Truncated {
        field: String,
        offset: usize,
        need: usize,
        have: usize,
    },
    /// The bytes are there but do not make a valid value of `field`.
    #[error("bad CDR at field '{field}' (offset {offset}): {what}")]
    Invalid {
        field: String,
        offset: usize,
        what: String,
    },
    /// The 4-byte encapsulation header is not CDR little-endian (00 01 00 00).
    #[error("encapsulation header {found:02x?} is not CDR_LE (00 01 00 00)")]
    Encapsulation { found: Vec<u8> },
    /// A value that does not fit its definition (wrong type, wrong array length, missing field).
    #[error("cannot encode field '{field}': {what}")]
    Encode { field: String, what: String },
    /// A decoded message that does not make a valid runtime value.
    #[error("message field '{field}': {what}")]
    Convert { field: String, what: String },
    /// DDS (RustDDS / ros2-client) refused an operation.
    #[error("DDS {what} failed: {reason}")]
    Dds { what: String, reason: String },
    /// The runtime (or its transport) failed.
    #[error("runtime: {0}")]
    Runtime(#[from] teamtree_runtime::RuntimeError),
    /// Bad configuration (a topic or node name, an address).
    #[error("configuration: {what}")]
    Config { what: String },
}

impl From<DriverError> for teamtree_runtime::RuntimeError {
    fn from(e: DriverError) -> Self {
        teamtree_runtime::RuntimeError::Transport {
            transport: "dds".into(),
            reason: e.to_string(),
        }
    }
}

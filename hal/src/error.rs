use std::time::Duration;

/// Every way a device can fail, with the device, joint or value that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HalError {
    #[error("joint '{joint}' at trajectory point {point}: position {value:.4} outside limits [{min:.4}, {max:.4}]")]
    LimitExceeded {
        joint: String,
        point: usize,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("joint '{joint}' between trajectory points {point} and {next}: velocity {velocity:.4} exceeds limit {limit:.4}", next = point + 1)]
    VelocityExceeded {
        joint: String,
        point: usize,
        velocity: f64,
        limit: f64,
    },
    #[error("trajectory for '{device}' is invalid: {reason}")]
    InvalidTrajectory { device: String, reason: String },
    #[error("'{device}' expects joints {expected:?}, got {got:?}")]
    JointMismatch {
        device: String,
        expected: Vec<String>,
        got: Vec<String>,
    },
    #[error("timed out after {after:?} waiting for {what}")]
    Timeout { what: String, after: Duration },
    #[error("connection to '{endpoint}' failed: {reason}")]
    Connection { endpoint: String, reason: String },
    #[error("{what} was cancelled")]
    Cancelled { what: String },
    #[error("'{device}' is not enabled: {reason}")]
    Disabled { device: String, reason: String },
    #[error("'{device}' reported a fault: {reason}")]
    Device { device: String, reason: String },
    #[error("bad frame from camera '{camera}': {reason}")]
    BadFrame { camera: String, reason: String },
    #[error("unknown {kind} '{name}' (known: {known})")]
    Unknown {
        kind: String,
        name: String,
        known: String,
    },
    #[error("'{device}' does not support {what}")]
    Unsupported { device: String, what: String },
}

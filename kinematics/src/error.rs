use std::path::PathBuf;

use teamtree_hal::HalError;
use teamtree_urdf::UrdfError;

/// Why a pose cannot be reached, in words a dialogue can read out.
#[derive(Debug, Clone, PartialEq)]
pub enum UnreachableReason {
    /// The target is farther from the arm's first joint than the arm can stretch.
    OutOfWorkspace { distance: f64, reach: f64 },
    /// The arm could reach it only by moving `joint` past its limit.
    JointLimit {
        joint: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    /// No configuration was found in time (close to the workspace boundary or a singularity).
    NoSolution {
        position_error: f64,
        rotation_error: f64,
    },
    /// A solution exists but only with a joint flip from the previous waypoint.
    Discontinuity { joint: String, jump: f64 },
}

impl std::fmt::Display for UnreachableReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UnreachableReason::OutOfWorkspace { distance, reach } => {
                write!(f, "it is out of my reach ({distance:.2} m away, I reach {reach:.2} m)")
            }
            UnreachableReason::JointLimit { joint, value, lower, upper } => write!(
                f,
                "I would have to turn joint {joint} to {value:.2} rad, past its limits [{lower:.2}, {upper:.2}]"
            ),
            UnreachableReason::NoSolution { position_error, rotation_error } => write!(
                f,
                "I cannot find a way to get there (closest: {:.1} mm, {:.1} degrees off)",
                position_error * 1e3,
                rotation_error.to_degrees()
            ),
            UnreachableReason::Discontinuity { joint, jump } => {
                write!(f, "I would have to flip joint {joint} by {jump:.2} rad on the way")
            }
        }
    }
}

/// Every way kinematics, timing, pick-and-place, frames or calibration can fail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error("chain '{chain}' has no movable joints")]
    NoJoints { chain: String },
    #[error("chain '{chain}' has {expected} joints, got {got} values")]
    WrongJointCount {
        chain: String,
        expected: usize,
        got: usize,
    },
    #[error("{what} is unreachable: {reason}")]
    Unreachable {
        what: String,
        reason: UnreachableReason,
    },
    #[error("timing failed: {reason}")]
    Timing { reason: String },
    #[error("invalid {what}: {reason}")]
    InvalidConfig { what: String, reason: String },
    #[error(transparent)]
    Limits(#[from] HalError),
    #[error("frame '{frame}' is not in the frame tree")]
    UnknownFrame { frame: String },
    #[error("frame '{frame}' would make a cycle through '{parent}'")]
    FrameCycle { frame: String, parent: String },
    #[error("{what}: need at least {needed} observations, got {got}")]
    TooFewObservations {
        what: String,
        needed: usize,
        got: usize,
    },
    #[error("{what}: the observations are degenerate ({reason})")]
    Degenerate { what: String, reason: String },
    #[error("cannot read or write '{path}': {reason}")]
    Io { path: PathBuf, reason: String },
    #[error("'{path}': {reason}")]
    Yaml { path: PathBuf, reason: String },
}

use teamtree_hal::HalError;
use teamtree_kinematics::KinematicsError;
use teamtree_perception::PerceptionError;

/// Everything a calibration run can fail on; each says what to change.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error(transparent)]
    Hal(#[from] HalError),
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    #[error(transparent)]
    Perception(#[from] PerceptionError),
    #[error("{what}: {got} usable, need {needed}; {hint}")]
    TooFew {
        what: String,
        got: usize,
        needed: usize,
        hint: String,
    },
    #[error("arm '{arm}' cannot reach {what}: {reason}")]
    Unreachable {
        arm: String,
        what: String,
        reason: String,
    },
    #[error("touch point {index} at table [{x:.3}, {y:.3}]: {reason}")]
    NoContact {
        index: usize,
        x: f64,
        y: f64,
        reason: String,
    },
    #[error("the pose set is degenerate: {reason}")]
    Degenerate { reason: String },
}

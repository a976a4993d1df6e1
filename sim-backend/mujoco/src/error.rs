/// Everything that can go wrong building or running the MuJoCo twin.
#[derive(Debug, thiserror::Error)]
pub enum MujocoError {
    #[error("scene field '{field}': {reason}")]
    BadScene { field: String, reason: String },
    #[error("robot model: {reason}")]
    Robot { reason: String },
    #[error("MuJoCo rejected the generated MJCF: {reason}")]
    Load { reason: String },
    #[error("the scene has no {kind} named '{name}'")]
    Unknown { kind: &'static str, name: String },
    #[error(transparent)]
    Hal(#[from] teamtree_hal::HalError),
}

//! What can stop a live calibration, each with its source.

use std::path::PathBuf;

/// Why a live calibration (or its check) could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrateError {
    /// The rig or the request lacks what the calibration needs (a camera, an arm, the board,
    /// the table's frame).
    #[error("{0}")]
    Rig(String),
    /// The scenario of the in-process twin.
    #[error(transparent)]
    Scenario(Box<crate::run::RunError>),
    /// The in-process twin.
    #[error(transparent)]
    Twin(Box<crate::twin::ServeError>),
    /// MuJoCo refused one of the twin's arms or cameras.
    #[error(transparent)]
    Mujoco(#[from] teamtree_mujoco::MujocoError),
    /// The lab's robot, cameras or speech would not come up.
    #[error(transparent)]
    Device(Box<crate::lab::DeviceError>),
    /// A camera frame or an arm's state did not come.
    #[error(transparent)]
    Hal(#[from] teamtree_hal::HalError),
    /// Collecting the observations (the arm's moves, the views).
    #[error(transparent)]
    Collect(#[from] teamtree_calibration::CalibrationError),
    /// The board's detector or intrinsics.
    #[error(transparent)]
    Perception(#[from] teamtree_perception::PerceptionError),
    /// Solving, the arm's kinematics, a frames file.
    #[error(transparent)]
    Kinematics(#[from] teamtree_kinematics::KinematicsError),
    /// The same, with what was being looked for.
    #[error("{what}")]
    Frames {
        what: String,
        #[source]
        source: teamtree_kinematics::KinematicsError,
    },
    /// The observations could not be written as YAML.
    #[error("the observations as YAML")]
    Yaml(#[from] serde_saphyr::ser::Error),
    /// A file the calibration writes.
    #[error("{}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The twin's physics thread would not start.
    #[error("the twin's physics thread")]
    Thread(#[source] std::io::Error),
}

impl From<crate::run::RunError> for CalibrateError {
    fn from(e: crate::run::RunError) -> CalibrateError {
        CalibrateError::Scenario(Box::new(e))
    }
}

impl From<crate::twin::ServeError> for CalibrateError {
    fn from(e: crate::twin::ServeError) -> CalibrateError {
        CalibrateError::Twin(Box::new(e))
    }
}

impl From<crate::lab::DeviceError> for CalibrateError {
    fn from(e: crate::lab::DeviceError) -> CalibrateError {
        CalibrateError::Device(Box::new(e))
    }
}

impl CalibrateError {
    /// A kinematics error about `what`.
    pub fn frames(
        what: impl Into<String>,
    ) -> impl FnOnce(teamtree_kinematics::KinematicsError) -> CalibrateError {
        let what = what.into();
        move |source| CalibrateError::Frames { what, source }
    }

    /// Whether what the user gave is at fault (the rig, the lab file, the scenario), not the
    /// machine.
    pub fn is_input(&self) -> bool {
        match self {
            CalibrateError::Rig(_) | CalibrateError::Frames { .. } => true,
            CalibrateError::Scenario(e) => crate::run::RunError::is_input(e),
            CalibrateError::Twin(e) => e.is_input(),
            _ => false,
        }
    }
}

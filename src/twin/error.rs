//! What can stop `teamtree twin serve` and the twin's people, each with its source.

use std::path::PathBuf;

/// Why the served twin could not be built, or stopped serving.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServeError {
    /// The scenario's twin would not build.
    #[error(transparent)]
    Build(Box<crate::run::RunError>),
    /// MuJoCo refused an arm, a gripper or a camera of the twin.
    #[error(transparent)]
    Mujoco(#[from] teamtree_mujoco::MujocoError),
    /// The calibration board's picture.
    #[error(transparent)]
    Board(#[from] teamtree_perception::PerceptionError),
    /// The twin's frames (its calibration) could not be made or saved.
    #[error(transparent)]
    Frames(#[from] teamtree_kinematics::KinematicsError),
    /// A topic or a node of the twin on DDS.
    #[error("{what}")]
    Dds {
        what: String,
        #[source]
        source: Box<teamtree_drivers::DriverError>,
    },
    /// What the people see of the team (its DDS messages).
    #[error("the people's view of the team")]
    Team(#[source] teamtree_runtime::RuntimeError),
    /// What the people hear and say (the robot's speech topics).
    #[error("the people's ears")]
    Ears(#[source] teamtree_hal::HalError),
    /// A person's hand on the twin.
    #[error("{person}")]
    Hand {
        person: String,
        #[source]
        source: teamtree_sim::TwinError,
    },
    /// The twin's arm lacks a joint the Baxter driver commands.
    #[error("the twin's {side} arm has no joint {joint} (it has {names:?})")]
    Joint {
        side: teamtree_hal::Side,
        joint: String,
        names: Vec<String>,
    },
    /// A file twin serve writes.
    #[error("{}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Options that do not go together.
    #[error("{0}")]
    Options(&'static str),
}

impl From<crate::run::RunError> for ServeError {
    fn from(e: crate::run::RunError) -> ServeError {
        ServeError::Build(Box::new(e))
    }
}

impl ServeError {
    /// The DDS error of `what`.
    pub fn dds(
        what: impl Into<String>,
    ) -> impl FnOnce(teamtree_drivers::DriverError) -> ServeError {
        let what = what.into();
        move |source| ServeError::Dds {
            what,
            source: Box::new(source),
        }
    }

    /// The twin's error about `person`'s hand.
    pub fn hand(person: &str) -> impl FnOnce(teamtree_sim::TwinError) -> ServeError {
        let person = person.to_string();
        move |source| ServeError::Hand { person, source }
    }

    /// The file at `path` could not be written.
    pub fn write(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> ServeError {
        let path = path.to_path_buf();
        move |source| ServeError::Write { path, source }
    }

    /// Whether what the user gave is at fault (the scenario, the options), not the machine.
    pub fn is_input(&self) -> bool {
        match self {
            ServeError::Build(e) => e.is_input(),
            ServeError::Options(_) => true,
            _ => false,
        }
    }
}

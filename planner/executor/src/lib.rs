//! One team member's executor: the behaviors of the task tree become HAL commands — joint
//! trajectories through [`teamtree_hal::SafeArm`] and gripper commands — on whatever arm is
//! plugged in (the twin's, or Baxter's over ROS 2), and the seed's faults (Missed, Dropped,
//! Unreachable, Positioning) are reported from the device signals.
//!
//! - [`ArmExecutor`] (arm.rs): a PLACE becomes joint commands here; it implements
//!   [`teamtree_runtime::Executor`], the plug-in of the one member loop.
//! - [`motion`]: planning and cutting a pick-and-place trajectory.
//! - [`StaticWorld`]: a fixed workcell from a file, implementing [`teamtree_hal::World`].
//! - [`SpokenFaults`]: the fault dialogues through a robot's `Speech`, as a loop supervisor.
//! - [`SpokenCollisions`]: the collision dialogue (Fig. 4.5) through the same `Speech`, as the
//!   runtime's collision hook.
//!
//! Depends on hal, kinematics, tree, runtime and intent only: never on a driver or a twin.

mod arm;
mod error;
pub mod motion;
mod spoken_collisions;
mod spoken_faults;
mod static_world;

pub use arm::{cannot_perform, shoulder_of, ArmExecutor, GRIPPER_WAIT, PLACED_WITHIN};
pub use error::ExecutorError;
pub use motion::GRASP_LIFT;
pub use spoken_collisions::SpokenCollisions;
pub use spoken_faults::{Printer, Said, SpeechAnswers, SpokenFaults, RETRY_AFTER};
pub use static_world::StaticWorld;

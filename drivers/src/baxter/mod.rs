//! The Baxter driver: each limb's arm and gripper behind the HAL traits, over the robot's
//! ROS topics as ros1_bridge exposes them to ROS 2.
pub mod arm;
pub mod gripper;
pub mod msgs;
pub mod robot;
pub mod topics;
pub mod watchdog;

pub use arm::{ArmMotion, BaxterArm};
pub use gripper::{BaxterGripper, DoneWhen, GripperConfig, GripperMotion};
pub use robot::{limb_limits, BaxterConfig, BaxterRobot, RobotSettings, RobotState};
pub use topics::{BaxterDds, Side};
pub use watchdog::WatchdogConfig;

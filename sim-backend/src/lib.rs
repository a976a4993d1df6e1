//! The twin's devices: the same HAL traits as the Baxter driver, on simulated time, so the task
//! runtime runs unchanged on the robot or here.
//!
//! - [`KinematicArm`]: follows a timed joint trajectory exactly (linear between samples) on
//!   the injected clock; cancel and stop freeze it where it is.
//! - [`SimGripper`]: closes in a fixed time and reports `Gripping` if the scene says an object
//!   is between the fingers, `Missed` otherwise.
//!
//! These are kinematic: no dynamics, no contacts. The MuJoCo twin (physics, rendering) will
//! implement the same traits beside them.

mod arm;
mod gripper;

pub use arm::KinematicArm;
pub use gripper::{ObjectProbe, SimGripper};

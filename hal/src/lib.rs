//! Hardware abstraction layer: one small object-safe trait per capability.
//!
//! Everything here is plain data and traits; there is no ROS and no MuJoCo in this crate. The
//! Baxter driver (`drivers/`) and the MuJoCo twin (`sim-backend/`) implement these traits, and
//! the planner only ever sees `dyn Arm`, `dyn Gripper`, `dyn Camera`, `dyn Speech`, `dyn Clock`.
//!
//! Conventions: every trait is `Send + Sync` and takes `&self`, so one device can be shared
//! between the runtime and a monitor; long commands return a [`MotionHandle`] to wait on or
//! cancel; errors are [`HalError`] with structured variants.

mod arm;
mod camera;
mod clock;
mod error;
mod geometry;
mod gripper;
pub mod limits;
mod rng;
mod safety;
mod shared;
mod speech;
mod world;

pub use arm::{
    Arm, JointLimit, JointState, JointTrajectory, MotionHandle, MotionStatus, TrajectoryPoint,
};
pub use camera::{Camera, CameraIntrinsics, ColorEncoding, ColorImage, DepthImage, Frame};
pub use clock::{Clock, SimClock, Time, WallClock};
pub use error::HalError;
pub use geometry::{distance, Point, Pose, Side};
pub use gripper::{Gripper, GripperState, GripperStatus};
pub use rng::Rng;
pub use safety::SafeArm;
pub use speech::{answer_grammar, Speech, Utterance, ANSWER_WORDS};
pub use world::{Observed, World};

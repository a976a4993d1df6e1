//! The MuJoCo twin of the Baxter work cell: the robot (generated as MJCF from its URDF model),
//! a table, caller-described objects, Kinect-like cameras and simulated people's hands, in
//! MuJoCo physics behind the same HAL traits (`Arm`, `Gripper`, `Camera`, `Clock`) as the
//! real robot's ROS 2 driver.
//!
//! - [`scene`]: the scene description; [`mjcf`]: MJCF generated from it and the robot model.
//! - [`MujocoTwin`]: loads the world, steps it (driving a `SimClock`, faster than real time)
//!   and hands out [`MjArm`] (position servos track the trajectory sampled at sim time, the
//!   target led by kv/kp x velocity so the servo's damping does not make it trail; a motion
//!   ends when every joint is within [`ARM_TOLERANCE`] of its end and slower than
//!   [`ARM_SETTLE_SPEED`]) and
//!   [`MjGripper`] (a grasp welds the object when both fingers touch it, else `Missed`);
//!   objects can be dropped on request (fault injection); each person's hand is a mocap body
//!   that moves to a target and can carry an object.
//! - [`MjCamera`]: colour + depth rendered offscreen (EGL; Mesa works without a GPU), or an
//!   oracle that reports true hand and object positions without rendering.
//! - `impl teamtree_sim::Twin for MujocoTwin`: the scenario runner's interface (table-frame
//!   points, named hands, `step`), the same as the kinematic twin's. An object's point is its
//!   [`ObjectSpec::reference`] point (the centre unless the scene says otherwise); a hand
//!   carrying an object lifts it over the table ([`HAND_CARRY_LIFT`]).
//!
//! Linking: MuJoCo 3.17.0 from pip (`sim-backend/mujoco/scripts/setup-mujoco.sh` makes it
//! visible to pkg-config and the loader).

mod arm;
mod camera;
mod error;
mod gripper;
pub mod mjcf;
mod motion;
pub mod scene;
mod sim_twin;
mod twin;
mod world;

pub use arm::MjArm;
pub use camera::{CameraMode, MjCamera, OracleView, RenderTiming, Seen};
pub use error::MujocoError;
pub use gripper::MjGripper;
pub use scene::{
    CameraSpec, HandSpec, ObjectSpec, RenderQuality, SceneSpec, Shape, SheetSpec, TableSpec,
};
pub use sim_twin::HAND_REACH;
pub use twin::{MujocoTwin, Pose};
pub use world::{
    ARM_SETTLE_SPEED, ARM_SETTLE_TIMEOUT, ARM_TOLERANCE, GRIPPER_TIMEOUT, HAND_CARRY_LIFT,
};

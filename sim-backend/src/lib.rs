//! The twin's devices: the same HAL traits as the Baxter driver, on simulated time, so the task
//! runtime runs unchanged on the robot or here.
//!
//! - [`KinematicArm`]: follows a timed joint trajectory exactly (linear between samples) on
//!   the injected clock; cancel and stop freeze it where it is.
//! - [`SimGripper`]: closes in a fixed time and reports `Gripping` if the scene says an object
//!   is between the fingers, `Missed` otherwise.
//!
//! - [`Twin`]: the whole workcell (clock, both arms and grippers, objects in the table frame,
//!   simulated people's hands, `step`), implemented here by [`KinematicTwin`] and with physics
//!   by the MuJoCo twin (crate `teamtree-mujoco`).
//! - [`HandTask`]: a simulated person's hand doing one pick-and-place (reach, take, carry, let
//!   go, return).
//! - [`SpeechRoom`] / [`SimSpeech`]: the robot's `Speech` on the twin; simulated people answer
//!   by policy, as text or as real audio (espeak-ng speaks, pocketsphinx hears).
//!
//! These are kinematic: no dynamics, no contacts. The MuJoCo twin (physics, rendering) will
//! implement the same traits beside them.

mod arm;
mod gripper;
mod human;
mod speech;
mod twin;
mod twin_world;
mod world;

pub use arm::KinematicArm;
pub use gripper::{ObjectProbe, SimGripper};
pub use human::{HandPhase, HandTask};
pub use speech::{Said, SimSpeech, SpeechMode, SpeechRoom};
pub use twin::{HandState, Point, Side, Twin, TwinError};
pub use twin_world::TwinWorld;
pub use world::{KinematicTwin, ObjectSpec, TwinConfig};

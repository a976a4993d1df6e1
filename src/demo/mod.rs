//! Learning a task from demonstrations on the twin, end to end (seed chapter 6.3): capture
//! demonstrations, then confirm and execute the learned tree.
//!
//! - [`Script`]: SCRIPT.yaml, what the simulated teacher does and answers (checked against
//!   the scenario's objects; errors name the field).
//! - [`capture`]: the robot asks, the simulated person demonstrates on a fresh twin each time,
//!   and the robot records the order in which it *saw* the objects move — from the twin's
//!   object positions ([`CaptureCamera::Oracle`]) or with `teamtree_perception`'s
//!   color-blob tracker on frames the MuJoCo twin renders ([`CaptureCamera::Render`]).
//!   [`Capture::to_yaml`] writes DEMOS.yaml in the learner's format.
//! - [`learn_and_confirm`]: learn, show the tree, ask; "no" learns again.
//! - [`execute`]: the scenario with the learned tree, run with the team runtime on the twin.
//! - [`colors`]: color names to MuJoCo paint and HSV ranges; [`watch`]: the move log.

mod capture;
pub mod colors;
mod error;
mod execute;
mod hand;
mod script;
pub mod watch;

pub use capture::{capture, Capture, CaptureBackend, CaptureCamera, CaptureConfig, CapturedDemo};
pub use error::DemoError;
pub use execute::{
    execute, learn_and_confirm, unassembled, with_tree, Confirmed, LearnSettings, CONFIRM_QUESTION,
};
// What the learner side of the pipeline needs, for callers that do not depend on the learner
// crate themselves (the e2e tests).
pub use script::{is_yes, Kind, Script, ScriptedDemo, Teacher, BAD_QUESTION, READY_QUESTION};
pub use teamtree_learn::{load_tree_file, same_language, Demos, GaConfig, Learned, Method};

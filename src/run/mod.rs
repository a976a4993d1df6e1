//! `teamtree run`: a whole scenario on the twin, headless. Baxter's arms are robot agents and
//! simulated people are human agents, each its own `teamtree_runtime::Agent` over the
//! in-process network; PLACE behaviors become IK-planned trajectories on the twin's arms through
//! the safety wrapper; collisions are settled by the seed's dialogue.
//!
//! - [`Scenario`]: the YAML file, checked (fields named in errors).
//! - [`run_scenario`]: the run loop on the kinematic twin ([`run_on_twin`] on any
//!   `teamtree_sim::Twin`); an [`Observer`] sees progress lines and what to record.
//! - [`RunReport`]: what happened (executions, collisions, faults, object errors, timelines).

mod backend;
mod dialogue;
mod engine;
mod error;
pub mod eyes;
mod faults;
pub mod live;
mod log;
pub mod person;
mod report;
pub mod scenario;
mod seat;
mod settle;
pub mod tf;
pub mod timing;
mod voice;
mod yardstick;

// For a caller-built twin (the MuJoCo twin implements the same trait).
pub use backend::{
    arm_executor, kinematic_twin, mujoco_twin, mujoco_twin_dressed, mujoco_twin_with, parse_color,
};
pub use engine::{run_on_twin, run_on_twin_seeing};
pub use engine::{run_scenario, Hold, Observer, ObserverError, Quiet, PICTURE_EVERY};
pub use error::{RequestError, RunError};
pub use report::Line;
pub use report::{ExecOutcome, RunReport, Sighting, Turn};
pub use scenario::{
    AllocationMode, AnswerFailure, Answerer, Backend, CameraMode, Policy, Scenario, SpeechFile,
};
pub use teamtree_executor::PLACED_WITHIN;
pub use yardstick::{yardstick, Yardstick};

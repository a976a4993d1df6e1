//! Human intent and the robot's side of talking with people, as plain libraries.
//!
//! - [`IntentTracker`]: the seed's intent system (4.1.2) — per object SimScore (eq. 4.1, the
//!   cosine between the initial and the current normalized hand-to-object vectors), Chance,
//!   Started and Done from a stream of hand positions.
//! - [`DialogueHook`]: the collision dialogue (4.1.3) as a `teamtree_runtime::CollisionHook`,
//!   for same-object and OR collisions (the OR loser's partial work comes back as an [`Undo`]).
//! - [`FaultHandler`] and the `detect_*` functions: the fault dialogues of seed 3.3 (Missed,
//!   Dropped, Unreachable, Positioning) ending in human_finish, robot_finish, collab_finish or
//!   robot_retry.
//! - [`EventLog`]: every collision, fault and dialogue turn as structured events.
//! - [`PersonWatcher`]: the robots' model of a person as a team member, from a `World`'s view
//!   of their hand and the objects (the tracker above), as a member-loop supervisor.
//! - [`reach`]: simulated reaches to measure how often and how early intent is inferred.
//!
//! Pure Rust: no OpenCV, no ROS. Hand positions come from `teamtree-perception` (or a
//! simulation), replies from any [`AnswerSource`].

mod answer;
mod collision;
mod dialogue;
mod error;
mod events;
mod fault;
pub mod reach;
mod tracker;
mod watcher;

pub use answer::{Answer, AnswerSource, AnswerWords, ScriptedAnswers};
pub use collision::{
    collision_dialogue, CollisionOutcome, CollisionPhrases, DialogueHook, Undo, Winner,
};
pub use dialogue::{Dialogue, RunningDialogue, Turn};
pub use error::IntentError;
pub use events::{Event, EventKind, EventLog, Party};
pub use fault::{
    detect_dropped, detect_missed, detect_positioning, detect_unreachable, fault_dialogue, Fault,
    FaultHandler, FaultKind, FaultLine, FaultPhrases, FaultResolution, MAX_RETRIES,
};
pub use tracker::{IntentConfig, IntentTracker, ObjectStatus};
pub use watcher::{PersonWatcher, WatchPrinter, HAND_GONE};

//! The team runtime (seed chapters 3–4): every agent keeps its own copy of the task tree, spreads
//! activation down and status up in one deterministic update loop, exchanges its state with its
//! peers through a [`Transport`], and takes the next behavior the constraints allow and nobody
//! else is doing — with a claim protocol whose tie-break is deterministic (activation potential,
//! then agent id) and which needs no central server.
//!
//! - [`Agent`]: one agent's tree copy, node states, peers and status; `tick` is the loop body.
//! - [`PeerMessage`]: the whole state an agent publishes (idempotent, loss-tolerant).
//! - [`Transport`], [`InProcNetwork`]: how states travel (ROS 2 lives in `drivers/`).
//! - [`CollisionHook`]: where a human's claim meets a robot's work (the dialogue).
//! - [`Member`], [`run_member`]: one team member's loop with its [`Executor`] plugged in.
//! - [`schedule`]: the best makespan of a tree over a team (the yardstick), and the list
//!   schedule the time-aware allocation ([`AllocationConfig`]) rolls out.
//! - [`simulate`]: the abstract team simulation; [`svg`]: timing diagrams.

mod agent;
mod allocation;
mod error;
mod hooks;
pub mod invariants;
mod member;
mod message;
pub mod schedule;
mod sightings;
mod sim;
mod state;
pub mod svg;
mod transport;

pub use agent::{Agent, AgentConfig, AgentEvent, Decision, Status, PLAN_EVERY};
pub use allocation::{AllocationConfig, Choice, PersonModel};
pub use error::RuntimeError;
pub use hooks::{Collision, CollisionHook, CollisionResolution, RobotYields};
pub use member::{
    describe, run_member, Command, ExecEnd, Executed, Executor, GiveUp, Member, MemberConfig,
    MemberReport, StartRefused, Started, Step, Supervisor, TimedExecutor, Watched,
};
pub use message::{claim_beats, AgentId, AgentKind, BitSet, Claim, Grant, PeerMessage, Seen};
pub use sightings::{Settled, Sightings, SETTLE};
pub use sim::{
    simulate, AgentSummary, AgentTimeline, Cut, DialoguePolicy, Execution, LogLine, Outcome,
    Restart, SimConfig, SimReport,
};
pub use state::{NodeState, Timeline};
/// The workspace's one PRNG (`teamtree_hal::Rng`).
pub use teamtree_hal::Rng;
pub use transport::{InProcNetwork, InProcTransport, LinkConfig, Transport};

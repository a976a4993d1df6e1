//! The `teamtree` binary's library half: what the subcommands share and what the end-to-end
//! tests (crate teamtree-e2e) drive directly.
//!
//! - [`run`]: `teamtree run`, a whole scenario on the twin (robots and simulated people).
//! - [`demo`]: `teamtree demo` and `teamtree learn --execute`, demonstration capture on the
//!   twin and the learned tree confirmed and executed (seed chapter 6.3).
//! - [`calibrate`]: `teamtree calibrate` live: the table, fixed and hand cameras calibrated from
//!   observations collected on the twin or the lab's robot, and checked on live frames.
//! - [`fuzz`]: mutation fuzzing of every parser a stranger can feed (`teamtree bench fuzz`).
//! - [`lab`]: `lab.yaml` and `teamtree lab check`, a real lab's readiness.
//! - [`study`]: `teamtree study`, a user study's robot steps (speech, task runs) on the twin.
//! - [`twin`]: `teamtree twin serve`, the MuJoCo twin behind the real robot's ROS 2 interface.

pub mod calibrate;
pub mod demo;
pub mod fuzz;
pub mod lab;
pub mod run;
pub mod study;
pub mod twin;

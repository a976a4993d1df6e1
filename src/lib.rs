//! The `teamtree` binary's library half: what the subcommands share and what the end-to-end
//! tests (crate teamtree-e2e) drive directly.
//!
//! - [`run`]: `teamtree run`, a whole scenario on the twin (robots and simulated people).

pub mod run;

//! End-to-end scenarios live in `tests/tests/`: they run the team runtime, the kinematics and the
//! simulated devices together on simulated time. The command-line tests are `tests/cli.rs` of the
//! root package.

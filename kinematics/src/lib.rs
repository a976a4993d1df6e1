//! Kinematics for teamtree arms: forward kinematics and inverse kinematics with joint limits
//! (Levenberg-Marquardt with random restarts and a null-space posture preference),
//! jerk-limited time-optimal timing with Ruckig into a `teamtree_hal::JointTrajectory`, and
//! pick-and-place motions; a frame tree loaded from and saved to `frames.yaml` ([`frames`]); and
//! calibration of the table and camera frames from observations ([`calibrate`]).
//!
//! Works on any serial chain a `teamtree_urdf::RobotModel` gives; Baxter is the default.

mod arm;
pub mod bench;
pub mod calibrate;
mod error;
pub mod frames;
pub mod ik;
pub mod path_timing;
pub mod pick;
pub mod timing;

pub use arm::ArmKinematics;
pub use bench::{
    bench_ik, bench_place, bench_timing, IkBenchLine, PlaceBenchLine, TimingBenchLine,
};
pub use calibrate::{
    fit_table, hand_eye, refine_hand_eye, solve_pnp, Calibration, HandEyeNoise, Intrinsics,
};
pub use error::{KinematicsError, UnreachableReason};
pub use frames::{utc_date, CalibrationRecord, FrameTree, PoseEntry};
pub use ik::{IkFailure, IkOptions, IkSolution, PosturePreference};
pub use path_timing::time_along_path;
pub use pick::{
    diagnose, plan_pick_and_place, plan_pick_pour_and_place, Phase, PickPlaceConfig, PickPlacePlan,
    Pour, Waypoint,
};
/// The workspace's one PRNG (`teamtree_hal::Rng`).
pub use teamtree_hal::Rng;
pub use teamtree_urdf::nalgebra;
pub use timing::{
    check_trajectory, concat, path_lower_bound, rest_to_rest_min_time, time_path, TimingConfig,
};

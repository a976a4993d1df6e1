//! The lab: `lab.yaml` ([`config`]) and `teamtree lab check` ([`check`]), the readiness of a
//! real robot's topics, cameras and calibration before a task runs on them.

pub mod check;
pub mod config;

pub use check::{check, Readiness, Row};
pub use config::{LabConfig, LabError};

//! The lab: `lab.yaml` ([`config`]) and `teamtree lab check` ([`check`]), the readiness of a
//! real robot's topics, cameras and calibration before a task runs on them; [`person`], how
//! the lab's camera watches a person for `teamtree agent --human`.

pub mod check;
pub mod config;
pub mod devices;
pub mod person;

pub use check::{check, Readiness, Row};
pub use config::{BoardEntry, CameraEntry, LabConfig, LabError};
pub use devices::DeviceError;

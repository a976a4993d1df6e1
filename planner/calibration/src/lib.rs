//! Calibration that collects its own observations, through the same HAL devices on the MuJoCo
//! twin and on the robot:
//!
//! - [`touch`]: the table frame by touching marks on it with the fingertips
//!   ([`touch::touch_table`]); [`guided`]: by points a person guides the fingertips to and
//!   says "here" ([`guided::guided_table`]);
//! - [`fixed_camera`]: a fixed (Kinect-like) camera from a board of ArUco markers lying at a
//!   known place, in several live frames ([`fixed_camera::observe_fixed_camera`]);
//! - [`hand_eye`]: a camera on the arm from arm poses planned to keep the board in view
//!   ([`hand_eye::plan_views`], [`hand_eye::collect_views`]).
//!
//! Each produces the observation file `teamtree calibrate` solves (`TableObservations`,
//! `CameraObservations`), so a live run can be kept and solved again offline.

mod error;
pub mod fixed_camera;
pub mod guided;
pub mod hand_eye;
pub mod motion;
pub mod touch;

pub use error::CalibrationError;
pub use motion::ArmMover;

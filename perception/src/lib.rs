//! Perception for teamtree on any HAL camera frame ([`teamtree_hal::Frame`]), with OpenCV.
//!
//! - [`HandDetector`]: the seed's hand detection (Fig. 4.2) — skin segmentation in YCrCb, the
//!   largest skin contour, its pixel centroid and, with depth and intrinsics, its 3D position in
//!   the camera frame ([`HandDetection::point_in`] maps it into the table frame with an
//!   isometry from a `teamtree_kinematics::FrameTree`). Its output feeds
//!   `teamtree_intent::IntentTracker`. With a background depth image of the empty scene it
//!   counts only skin in front of it (wooden tables are skin-toned).
//! - [`MarkerDetector`]: ArUco marker poses from the camera intrinsics.
//! - [`BoardDetector`]: a printed grid of markers ([`BoardSpec`]) for calibration: each marker
//!   corner found with its place on the board.
//! - [`ColorBlobTracker`]: colored objects, and whether one has been moved.
//! - [`intrinsics_from_board`]: camera intrinsics from board views (OpenCV `calibrateCamera`);
//!   [`overlay`]: lines, points and text drawn over a frame, as PNG.
//! - [`CameraWorld`]: the HAL `World` (objects and a hand in the table frame) seen through one
//!   calibrated RGB-D camera with the two above.
//! - [`synth`]: synthetic frames with known answers (tests, benchmark); [`bench`]: per-frame
//!   timing.
//!
//! Frames wider than a working width (960 px for markers, 640 px for blobs) are searched on a
//! copy shrunk by an integer factor and measured again at full resolution where something was
//! found (marker corners by `cornerSubPix`, blobs inside their box), which keeps 1080p under
//! 10 ms per frame on one core with full-size accuracy.

pub mod bench;
mod blobs;
mod board;
mod camera_world;
mod error;
mod hand;
pub mod image;
mod intrinsics;
mod markers;
pub mod overlay;
pub mod synth;

pub use blobs::{hsv_of, BlobObservation, BlobSpec, ColorBlobTracker};
pub use board::{BoardDetector, BoardSpec, BoardView};
pub use camera_world::CameraWorld;
pub use error::PerceptionError;
pub use hand::{HandConfig, HandDetection, HandDetector};
pub use intrinsics::{intrinsics_from_board, IntrinsicsFit};
pub use markers::{MarkerDetector, MarkerDictionary, MarkerPose};

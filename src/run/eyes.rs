//! [`HandEye`]: the intent system's view of a person's hand through the twin's Kinect-like
//! camera (`camera: { mode: render }`): every update renders a colour + depth frame offscreen,
//! the OpenCV hand detector (skin colour against the empty table's depth) finds the hand, and
//! its depth puts it in the table frame. No true position is read: a hand the detector does not
//! find is not seen.

use std::sync::Arc;

use teamtree_kinematics::nalgebra::Isometry3;
use teamtree_mujoco::{MjCamera, MujocoTwin};
use teamtree_perception::{HandConfig, HandDetector};
use teamtree_sim::Point;

use super::error::RunError;

/// A camera and a hand detector, with where the camera is.
pub struct HandEye {
    camera: Arc<MjCamera>,
    table_from_camera: Isometry3<f64>,
    detector: HandDetector,
    /// Frames looked at, and of those, frames with a hand found.
    pub frames: u64,
    pub found: u64,
}

fn device(e: impl std::fmt::Display) -> RunError {
    RunError::Device {
        agent: "camera".into(),
        reason: e.to_string(),
    }
}

impl HandEye {
    /// Looks through `camera` of `twin` now, while no hand is in the scene: that frame's depth
    /// is the background the detector compares against.
    pub fn new(twin: &MujocoTwin, camera: &str) -> Result<HandEye, RunError> {
        let cam = twin.camera(camera).map_err(device)?;
        let mut detector = HandDetector::new(HandConfig::default()).map_err(device)?;
        let empty = cam.render_now().map_err(device)?;
        let depth = empty.depth.as_ref().ok_or_else(|| {
            device(format!(
                "camera '{camera}' renders no depth for the hand detector"
            ))
        })?;
        detector.set_background(depth).map_err(device)?;
        Ok(HandEye {
            table_from_camera: cam.table_from_camera(&twin.scene().table),
            camera: cam,
            detector,
            frames: 0,
            found: 0,
        })
    }

    /// The hand in the table frame, if the detector finds one on a frame rendered now.
    pub fn hand(&mut self) -> Result<Option<Point>, RunError> {
        let frame = self.camera.render_now().map_err(device)?;
        self.frames += 1;
        let seen = self
            .detector
            .detect(&frame)
            .map_err(device)?
            .and_then(|h| h.point_in(&self.table_from_camera));
        self.found += u64::from(seen.is_some());
        Ok(seen)
    }
}

//! [`HandEye`]: the intent system's view of a person's hand through the twin's Kinect-like
//! camera (`camera: { mode: render }`): every update renders a colour + depth frame offscreen,
//! the OpenCV hand detector (skin colour against the empty table's depth) finds the hand, and
//! its depth puts it in the table frame. No true position is read: a hand the detector does not
//! find is not seen.

use std::sync::Arc;

use teamtree_hal::Frame;
use teamtree_kinematics::nalgebra::Isometry3;
use teamtree_mujoco::{MjCamera, MujocoTwin};
use teamtree_perception::overlay::{overlay_png, sightings_overlay};
use teamtree_perception::{HandConfig, HandDetection, HandDetector};
use teamtree_sim::Point;

use super::error::RunError;

/// A camera and a hand detector, with where the camera is.
pub struct HandEye {
    camera: Arc<MjCamera>,
    name: String,
    /// The last frame looked at and what the detector found on it, for a picture.
    last: Option<(Frame, Option<HandDetection>)>,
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
            name: camera.to_string(),
            last: None,
            detector,
            frames: 0,
            found: 0,
        })
    }

    /// The hand in the table frame, if the detector finds one on a frame rendered now.
    pub fn hand(&mut self) -> Result<Option<Point>, RunError> {
        let frame = self.camera.render_now().map_err(device)?;
        self.frames += 1;
        let detection = self.detector.detect(&frame).map_err(device)?;
        let seen = detection
            .as_ref()
            .and_then(|h| h.point_in(&self.table_from_camera));
        self.found += u64::from(seen.is_some());
        self.last = Some((frame, detection));
        Ok(seen)
    }

    /// The camera's name and the last frame looked at as a PNG, with the detected hand drawn
    /// on it (its box and centre, and a line saying where it is); `None` before the first
    /// frame or when no new frame came since the last picture.
    pub fn picture(&mut self) -> Result<Option<(String, Vec<u8>)>, RunError> {
        let Some((frame, hand)) = self.last.take() else {
            return Ok(None);
        };
        let title = format!(
            "{} ({}x{})",
            self.name, frame.color.width, frame.color.height
        );
        let png = overlay_png(&frame, &sightings_overlay(&title, hand.as_ref(), &[], &[]))
            .map_err(device)?;
        Ok(Some((self.name.clone(), png)))
    }
}

//! [`CameraWorld`]: the HAL [`World`] seen through one calibrated RGB-D camera. Each look takes
//! the camera's newest frame (never waiting): the hand detector finds a person's hand and the
//! colour-blob tracker the coloured objects, and their depth puts them in the table frame
//! through the camera's calibration (`table_from_camera`, from `teamtree calibrate` or a lab
//! file). A coloured object's height is the one it was given (objects stand on the table; the
//! camera sees their surface, not their centre). Objects without a colour to track (white,
//! grey) keep the position they were given,
//! and believe the executor's placements; an object the camera does not see in a frame (behind
//! the hand) keeps where it was last seen.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use teamtree_hal::{Camera, HalError, Observed, Point, Pose, Time, World};
use teamtree_kinematics::nalgebra::{Isometry3, Point3};

use crate::{
    BlobObservation, BlobSpec, ColorBlobTracker, HandConfig, HandDetector, PerceptionError,
};

/// What the camera showed, kept between looks.
struct Seen {
    hands: HandDetector,
    blobs: ColorBlobTracker,
    /// The detector compares against the first frame's depth (the scene as the camera found it).
    background: bool,
    objects: BTreeMap<String, Observed>,
    hand: Option<Observed>,
    /// Objects the blob tracker follows.
    tracked: Vec<String>,
    frames: u64,
    hands_found: u64,
}

pub struct CameraWorld {
    camera: Arc<dyn Camera>,
    frame: String,
    base_from_world: Pose,
    table_from_camera: Isometry3<f64>,
    hand_name: String,
    seen: Mutex<Seen>,
}

fn hal(camera: &str, e: PerceptionError) -> HalError {
    HalError::Device {
        device: camera.to_string(),
        reason: e.to_string(),
    }
}

impl CameraWorld {
    /// `objects`: every object's starting position (world frame) and, for those with one,
    /// the colour spec the tracker looks for. `hand_name` names the hand it reports.
    pub fn new(
        camera: Arc<dyn Camera>,
        frame: &str,
        base_from_world: Pose,
        table_from_camera: Isometry3<f64>,
        objects: &[(String, Point, Option<BlobSpec>)],
        hand_name: &str,
    ) -> Result<CameraWorld, PerceptionError> {
        let specs: Vec<BlobSpec> = objects.iter().filter_map(|(_, _, s)| s.clone()).collect();
        let tracked = specs.iter().map(|s| s.object.clone()).collect();
        let mut blobs = ColorBlobTracker::new(specs)?;
        // An object moves with the hand by centimetres: any displacement counts.
        blobs.move_threshold_m = 0.0;
        let objects = objects
            .iter()
            .map(|(name, p, _)| {
                (
                    name.clone(),
                    Observed {
                        name: name.clone(),
                        frame: frame.to_string(),
                        position: *p,
                        stamp: Time::ZERO,
                    },
                )
            })
            .collect();
        Ok(CameraWorld {
            camera,
            frame: frame.to_string(),
            base_from_world,
            table_from_camera,
            hand_name: hand_name.to_string(),
            seen: Mutex::new(Seen {
                hands: HandDetector::new(HandConfig::default())?,
                blobs,
                background: false,
                objects,
                hand: None,
                tracked,
                frames: 0,
                hands_found: 0,
            }),
        })
    }

    fn lock(&self) -> Result<std::sync::MutexGuard<'_, Seen>, HalError> {
        self.seen.lock().map_err(|_| HalError::Device {
            device: self.camera.name().to_string(),
            reason: "camera world lock poisoned".into(),
        })
    }

    fn in_world(&self, p: [f64; 3]) -> Point {
        let q = self.table_from_camera * Point3::new(p[0], p[1], p[2]);
        [q.x, q.y, q.z]
    }

    /// Look at the newest frame, if one has come since the last look.
    fn look(&self, seen: &mut Seen) -> Result<(), HalError> {
        let frame = match self.camera.next_frame(Duration::ZERO) {
            Ok(f) => f,
            Err(HalError::Timeout { .. }) => return Ok(()),
            Err(e) => return Err(e),
        };
        let name = self.camera.name().to_string();
        if !seen.background {
            if let Some(d) = &frame.depth {
                seen.hands.set_background(d).map_err(|e| hal(&name, e))?;
                seen.background = true;
            }
        }
        seen.frames += 1;
        let stamp = frame.stamp;
        let hand = seen.hands.detect(&frame).map_err(|e| hal(&name, e))?;
        let blobs = seen.blobs.observe(&frame).map_err(|e| hal(&name, e))?;
        // A skin-toned object (brown, wood) the robot moved is in front of the background
        // too: a "hand" on a tracked object's blob is that object.
        let hand = hand.filter(|h| !blobs.iter().any(|b| on_blob(h.pixel, h.area_px, b)));
        seen.hand = hand.and_then(|h| h.camera_point).map(|p| Observed {
            name: self.hand_name.clone(),
            frame: self.frame.clone(),
            position: self.in_world(p),
            stamp,
        });
        seen.hands_found += u64::from(seen.hand.is_some());
        for o in blobs {
            let (Some(p), Some(known)) = (o.camera_point, seen.objects.get_mut(&o.object)) else {
                continue;
            };
            // The camera sees the object's visible surface, not its centre: the centre's
            // height is where the object stands (objects rest on the table), its x and y the
            // surface centroid's.
            let [x, y, _] = self.in_world(p);
            known.position = [x, y, known.position[2]];
            known.stamp = stamp;
        }
        Ok(())
    }

    /// Frames looked at, and of those, frames with a hand found.
    pub fn sightings(&self) -> (u64, u64) {
        self.lock()
            .map(|s| (s.frames, s.hands_found))
            .unwrap_or((0, 0))
    }
}

/// Whether a skin contour (centroid `px`, `area` pixels) is a tracked object's blob: its
/// centroid within the blob's radius, and not much larger than it.
fn on_blob(px: (f64, f64), area: f64, b: &BlobObservation) -> bool {
    let Some(c) = b.pixel else {
        return false;
    };
    let radius = (b.area_px / std::f64::consts::PI).sqrt().max(4.0);
    let d = ((px.0 - c.0).powi(2) + (px.1 - c.1).powi(2)).sqrt();
    d <= radius && area <= 2.0 * b.area_px
}

impl World for CameraWorld {
    fn frame(&self) -> &str {
        &self.frame
    }

    fn base_from_world(&self) -> Pose {
        self.base_from_world
    }

    fn objects(&self) -> Result<Vec<Observed>, HalError> {
        let mut seen = self.lock()?;
        self.look(&mut seen)?;
        Ok(seen.objects.values().cloned().collect())
    }

    /// The hand in the newest frame; none when the detector found none there.
    fn hands(&self) -> Result<Vec<Observed>, HalError> {
        let mut seen = self.lock()?;
        self.look(&mut seen)?;
        Ok(seen.hand.iter().cloned().collect())
    }

    /// Believed only for an object the camera cannot track (no colour): it sees the others.
    fn placed(&self, object: &str, at: Point, stamp: Time) -> Result<(), HalError> {
        let mut seen = self.lock()?;
        if seen.tracked.iter().any(|t| t == object) {
            return Ok(());
        }
        if let Some(o) = seen.objects.get_mut(object) {
            o.position = at;
            o.stamp = stamp;
        }
        Ok(())
    }
}

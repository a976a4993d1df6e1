//! [`CameraWorld`]: the HAL [`World`] seen through one calibrated RGB-D camera. Each look takes
//! the camera's newest frame (never waiting): the hand detector finds a person's hand and the
//! colour-blob tracker the coloured objects, and their depth puts them in the table frame
//! through the camera's calibration (`table_from_camera`, from `teamtree calibrate` or a lab
//! file). A coloured object stands where the centre of its top is seen ([`top_centre`]), at
//! the height it was given (objects stand on the table; the camera sees their surface, not
//! their centre). An object can carry an ArUco marker on its top instead
//! ([`CameraWorld::with_markers`]): it is where the marker's centre is seen. Objects with neither (white,
//! grey) keep the position they were given,
//! and believe the executor's placements; an object the camera does not see in a frame (behind
//! the hand) keeps where it was last seen.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use teamtree_hal::{Camera, HalError, Observed, Point, Pose, Time, World};
use teamtree_kinematics::nalgebra::{Isometry3, Point3};

use crate::image::depth_at;
use crate::overlay::{overlay_png, sightings_overlay};
use crate::{
    BlobObservation, BlobSpec, ColorBlobTracker, HandConfig, HandDetector, MarkerDetector,
    PerceptionError,
};

/// What the camera showed, kept between looks.
struct Seen {
    hands: HandDetector,
    blobs: ColorBlobTracker,
    /// The detector compares against the first frame's depth (the scene as the camera found it).
    background: bool,
    objects: BTreeMap<String, Observed>,
    hand: Option<Observed>,
    /// Objects the blob tracker or the marker detector follows.
    tracked: Vec<String>,
    /// ArUco markers on objects: the detector (dictionary, printed size) and which object
    /// carries which id.
    markers: Option<(MarkerDetector, BTreeMap<i32, String>)>,
    frames: u64,
    hands_found: u64,
    /// The last look, for a picture: the frame and what was found on it.
    last: Option<Look>,
}

/// One look: the frame, the hand, the blobs and the markers (with their objects) found on it.
struct Look {
    frame: teamtree_hal::Frame,
    hand: Option<crate::HandDetection>,
    blobs: Vec<BlobObservation>,
    markers: Vec<(crate::MarkerPose, Option<String>)>,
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
                markers: None,
                frames: 0,
                hands_found: 0,
                last: None,
            }),
        })
    }

    /// Objects that carry an ArUco marker (centred on their top, printed `detector`'s size):
    /// `ids` gives each object's marker id. Such an object is where its marker's centre is
    /// seen, at the height it was given; a marker is found by its corners, so neither colour nor
    /// the camera's slant moves it.
    pub fn with_markers(
        self,
        detector: MarkerDetector,
        ids: &[(String, i32)],
    ) -> Result<CameraWorld, PerceptionError> {
        {
            let mut seen = self.seen.lock().map_err(|_| PerceptionError::BadConfig {
                field: "markers".into(),
                reason: "camera world lock poisoned".into(),
            })?;
            let mut by_id = BTreeMap::new();
            for (object, id) in ids {
                if !seen.objects.contains_key(object) {
                    return Err(PerceptionError::BadConfig {
                        field: format!("markers.{object}"),
                        reason: "no such object".into(),
                    });
                }
                if let Some(other) = by_id.insert(*id, object.clone()) {
                    return Err(PerceptionError::BadConfig {
                        field: format!("markers.{object}"),
                        reason: format!("marker {id} is {other}'s too"),
                    });
                }
                if !seen.tracked.contains(object) {
                    seen.tracked.push(object.clone());
                }
            }
            seen.markers = Some((detector, by_id));
        }
        Ok(self)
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
        seen.hand = hand
            .as_ref()
            .and_then(|h| h.camera_point)
            .map(|p| Observed {
                name: self.hand_name.clone(),
                frame: self.frame.clone(),
                position: self.in_world(p),
                stamp,
            });
        seen.hands_found += u64::from(seen.hand.is_some());
        for o in &blobs {
            let Some(p) = o.camera_point else {
                continue;
            };
            let surface: Vec<Point> = o.surface.iter().map(|q| self.in_world(*q)).collect();
            let [x, y] = top_centre(&surface).unwrap_or_else(|| {
                let [x, y, _] = self.in_world(p);
                [x, y]
            });
            let Some(known) = seen.objects.get_mut(&o.object) else {
                continue;
            };
            // The centre's height is where the object stands (objects rest on the table).
            known.position = [x, y, known.position[2]];
            known.stamp = stamp;
        }
        let markers = self.look_for_markers(seen, &frame)?;
        seen.last = Some(Look {
            frame,
            hand,
            blobs,
            markers,
        });
        Ok(())
    }

    /// The last frame looked at as a PNG with what was found drawn on it (the hand's box,
    /// the objects' blob centres, the markers' outlines, and a line for each), if a new one
    /// came since the last picture.
    pub fn picture(&self) -> Result<Option<Vec<u8>>, PerceptionError> {
        let Some(look) = self.lock().ok().and_then(|mut s| s.last.take()) else {
            return Ok(None);
        };
        let title = format!(
            "{} ({}x{})",
            self.camera.name(),
            look.frame.color.width,
            look.frame.color.height
        );
        let overlay = sightings_overlay(&title, look.hand.as_ref(), &look.blobs, &look.markers);
        overlay_png(&look.frame, &overlay).map(Some)
    }

    /// The camera's name.
    pub fn camera_name(&self) -> &str {
        self.camera.name()
    }

    /// Objects with a marker: where its centre is seen. Every marker found, with its object.
    fn look_for_markers(
        &self,
        seen: &mut Seen,
        frame: &teamtree_hal::Frame,
    ) -> Result<Vec<(crate::MarkerPose, Option<String>)>, HalError> {
        let Some((detector, ids)) = &seen.markers else {
            return Ok(Vec::new());
        };
        let name = self.camera.name().to_string();
        let found = detector.detect(frame).map_err(|e| hal(&name, e))?;
        let mut moved = Vec::new();
        let mut all = Vec::new();
        for m in found {
            let object = ids.get(&m.id).cloned();
            if let Some(object) = &object {
                let [x, y, _] = self.in_world(marker_centre(&m, frame));
                moved.push((object.clone(), x, y));
            }
            all.push((m, object));
        }
        for (object, x, y) in moved {
            if let Some(known) = seen.objects.get_mut(&object) {
                known.position = [x, y, known.position[2]];
                known.stamp = frame.stamp;
            }
        }
        Ok(all)
    }

    /// Frames looked at, and of those, frames with a hand found.
    pub fn sightings(&self) -> (u64, u64) {
        self.lock()
            .map(|s| (s.frames, s.hands_found))
            .unwrap_or((0, 0))
    }
}

/// Where a marker's centre is in the camera frame: on its centre pixel (where its diagonals
/// cross), at the depth the camera measures there; without a depth reading, the pose's (a
/// solve from four corners a few pixels apart, which places an 8 cm marker 1.2 m away 16 mm
/// off along the line of sight on the twin's 640x480 Kinect).
fn marker_centre(m: &crate::MarkerPose, frame: &teamtree_hal::Frame) -> [f64; 3] {
    let [a, b, c, d] = m.corners;
    let centre = crossing(a, c, b, d);
    centre
        .and_then(|(u, v)| {
            let z = depth_at(frame.depth.as_ref()?, None, u, v, 2)?;
            Some(frame.intrinsics.deproject(u, v, z))
        })
        .unwrap_or_else(|| m.position())
}

/// Where the line a-c crosses the line b-d (pixels); `None` for parallel lines.
fn crossing(a: (f64, f64), c: (f64, f64), b: (f64, f64), d: (f64, f64)) -> Option<(f64, f64)> {
    let (r, s) = ((c.0 - a.0, c.1 - a.1), (d.0 - b.0, d.1 - b.1));
    let den = r.0 * s.1 - r.1 * s.0;
    if den.abs() < 1e-9 {
        return None;
    }
    let t = ((b.0 - a.0) * s.1 - (b.1 - a.1) * s.0) / den;
    Some((a.0 + t * r.0, a.1 + t * r.1))
}

/// Points within this of the highest of a blob's surface are its top, metres.
pub const TOP_BAND: f64 = 0.005;

/// Where an object stands (x, y in the world frame) from the points of its visible surface
/// (world frame): the centre of its top. A camera that looks down at a slant sees the top and
/// the sides facing it, so the centroid of all it sees lies towards the camera (3-4 cm on the
/// tea table's Kinect view); the top is level and whole in view, and its centre is above the
/// object's. The highest point is taken at the 95th percentile (a stray reading at an edge
/// is not the top). `None` without points.
pub fn top_centre(surface: &[Point]) -> Option<[f64; 2]> {
    if surface.is_empty() {
        return None;
    }
    let mut z: Vec<f64> = surface.iter().map(|p| p[2]).collect();
    z.sort_by(f64::total_cmp);
    let top = z[((z.len() - 1) as f64 * 0.95).round() as usize];
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for p in surface.iter().filter(|p| p[2] >= top - TOP_BAND) {
        sx += p[0];
        sy += p[1];
        n += 1.0;
    }
    (n > 0.0).then(|| [sx / n, sy / n])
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

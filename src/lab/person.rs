//! How the lab sees the table through a camera: for watching a person (`teamtree agent
//! --human`) and for a robot that reads the coloured objects off the camera (`teamtree agent
//! --robot baxter --camera NAME`). The camera of the lab file (colour + registered depth), its
//! calibration from the frames file, and the colours of the objects, put together as a
//! `teamtree_perception::CameraWorld` over ROS 2. Everything is checked before anything
//! connects.

use std::sync::Arc;

use teamtree_drivers::RosLink;
use teamtree_executor::StaticWorld;
use teamtree_hal::{Point, World};
use teamtree_kinematics::nalgebra::Isometry3;
use teamtree_kinematics::FrameTree;
use teamtree_perception::{BlobSpec, CameraWorld, MarkerDetector};

use super::config::{CameraEntry, LabConfig, LabError, MarkersEntry};
use super::devices::DeviceError;

fn invalid(path: &str, field: &str, reason: impl Into<String>) -> LabError {
    LabError::Invalid {
        path: path.into(),
        field: field.into(),
        reason: reason.into(),
    }
}

/// Smallest colour blob that counts as an object (pixels at 320x240).
pub const MIN_BLOB_PX: f64 = 40.0;

/// A camera's view of the table, checked.
pub struct CameraView {
    pub camera: CameraEntry,
    pub table_from_camera: Isometry3<f64>,
    /// Every object: where it starts (world frame), and its colour spec when it has a colour.
    pub objects: Vec<(String, Point, Option<BlobSpec>)>,
    /// Where each goes.
    pub targets: Vec<(String, Point)>,
    /// The markers on objects (dictionary and size), and which object carries which id.
    pub markers: Option<(MarkersEntry, Vec<(String, i32)>)>,
}

/// Check the lab file and the world file for watching `person` through `camera` (default:
/// the first camera with depth).
pub fn person_view(
    lab: &LabConfig,
    lab_path: &str,
    world: &StaticWorld,
    person: &str,
    camera: Option<&str>,
) -> Result<CameraView, LabError> {
    if !lab.people.is_empty() && !lab.people.iter().any(|p| p == person) {
        return Err(invalid(
            lab_path,
            "people",
            format!(
                "does not list '{person}' (it lists {})",
                lab.people.join(", ")
            ),
        ));
    }
    camera_view(lab, lab_path, world, camera)
}

/// Check the lab file and the world file for seeing the table through `camera` (default: the
/// first camera with depth): the camera has depth, the frames file places it in the world's
/// frame, every object the lab colours is in the world file.
pub fn camera_view(
    lab: &LabConfig,
    lab_path: &str,
    world: &StaticWorld,
    camera: Option<&str>,
) -> Result<CameraView, LabError> {
    let cam = match camera {
        Some(name) => lab
            .cameras
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| invalid(lab_path, "cameras", format!("no camera '{name}'")))?,
        None => lab
            .cameras
            .iter()
            .find(|c| c.depth.is_some())
            .ok_or_else(|| {
                invalid(
                    lab_path,
                    "cameras",
                    "no camera with depth to see the table with (cameras: depth: TOPIC)",
                )
            })?,
    };
    if cam.depth.is_none() {
        return Err(invalid(
            lab_path,
            "cameras",
            format!(
                "camera '{}' has no depth; the hand and the objects need it",
                cam.name
            ),
        ));
    }
    let frames_path = lab.frames.as_ref().ok_or_else(|| {
        invalid(
            lab_path,
            "frames",
            "no frames file (the camera's calibration from teamtree calibrate)",
        )
    })?;
    let frames_error = |what: String| {
        let path = frames_path.display().to_string();
        move |source| LabError::Frames {
            path,
            what,
            source: Box::new(source),
        }
    };
    let frames = FrameTree::load(frames_path).map_err(frames_error("cannot be used".into()))?;
    let table_from_camera = frames
        .transform(&cam.frame(), world.frame())
        .map_err(frames_error(format!(
            "the camera frame '{}' in the world's frame '{}'",
            cam.frame(),
            world.frame()
        )))?;
    let names = world.names();
    for o in &lab.objects {
        if !names.contains(&o.name) {
            return Err(invalid(
                lab_path,
                "objects",
                format!(
                    "object '{}' is not in the world file (it has {})",
                    o.name,
                    names.join(", ")
                ),
            ));
        }
    }
    let observed = world.objects().map_err(LabError::World)?;
    let objects = observed
        .iter()
        .map(|o| {
            let spec = lab
                .objects
                .iter()
                .find(|e| e.name == o.name)
                .and_then(|e| e.color)
                .and_then(|[r, g, b]| {
                    let c = |v: u8| f64::from(v) / 255.0;
                    BlobSpec::for_color(&o.name, [c(r), c(g), c(b)], MIN_BLOB_PX)
                });
            (o.name.clone(), o.position, spec)
        })
        .collect();
    let ids: Vec<(String, i32)> = lab
        .objects
        .iter()
        .filter_map(|o| Some((o.name.clone(), i32::try_from(o.marker?).ok()?)))
        .collect();
    Ok(CameraView {
        camera: cam.clone(),
        table_from_camera,
        objects,
        targets: world.targets().into_iter().collect(),
        markers: lab.markers.filter(|_| !ids.is_empty()).map(|m| (m, ids)),
    })
}

impl CameraView {
    /// Subscribe to the camera and build the world it shows.
    pub fn open(
        &self,
        link: &RosLink,
        world: &StaticWorld,
        person: &str,
    ) -> Result<Arc<CameraWorld>, DeviceError> {
        let camera = super::devices::camera(&self.camera, link)?;
        let fail = |source| DeviceError::Perception {
            device: format!("camera {}", self.camera.name),
            source,
        };
        let mut seen = CameraWorld::new(
            Arc::new(camera),
            world.frame(),
            world.base_from_world(),
            self.table_from_camera,
            &self.objects,
            person,
        )
        .map_err(fail)?;
        if let Some((m, ids)) = &self.markers {
            let detector = MarkerDetector::new(m.dictionary, m.length).map_err(fail)?;
            seen = seen.with_markers(detector, ids).map_err(fail)?;
        }
        Ok(Arc::new(seen))
    }
}

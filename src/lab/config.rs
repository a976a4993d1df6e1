//! `lab.yaml`: one file that says where a lab's robot is on the network and what the lab has:
//! the robot's DDS domain and interfaces, its arms, the cameras (topics and the frame each is
//! calibrated as), the frames file `teamtree calibrate` wrote, the objects (an ArUco marker id
//! or a colour for each name in the tree), the people and the speech device.
//!
//! ```yaml
//! robot: { kind: baxter, domain: 0, only_network: [192.168.1.20], arms: [left, right] }
//! frames: frames.yaml            # from teamtree calibrate table|camera (relative to this file)
//! table_frame: table
//! cameras:
//!   - { name: kinect, color: /kinect2/qhd/image_color_rect, depth: /kinect2/qhd/image_depth_rect,
//!       info: /kinect2/qhd/camera_info, frame: kinect2_rgb_optical_frame }
//! objects:
//!   - { name: cup, marker: 3 }
//!   - { name: teapot, color: [200, 40, 30] }
//! markers: { dictionary: 4x4_50, length: 0.04 }   # the ArUco markers on objects' tops
//! people: [alice]
//! speech: ros
//! board: { markers: [4, 3], marker_length: 0.08, separation: 0.04, at: [0.2, 0.0], yaw_deg: 90 }
//! ```
//!
//! `board` is the calibration board (`teamtree calibrate board` prints it) and where it lies
//! on the table (its centre in the table frame, its turn about the table's z); a camera with
//! `mount: left_gripper` rides on that link (a hand camera, calibrated hand-eye).

use std::collections::BTreeSet;
use std::net::IpAddr;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use teamtree_hal::Side;
use teamtree_perception::{BoardSpec, MarkerDictionary};

/// The robot entry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotEntry {
    /// Only `baxter` today.
    pub kind: String,
    /// ROS_DOMAIN_ID of the bridge.
    #[serde(default)]
    pub domain: u16,
    /// Interfaces DDS may use; empty: all (as ROS 2 does).
    #[serde(default)]
    pub only_network: Vec<IpAddr>,
    /// The arms teamtree drives.
    #[serde(default = "both_arms")]
    pub arms: Vec<String>,
    /// Joint states older than this stop a motion (the driver's watchdog; default 100 ms, the
    /// real robot publishes at 100 Hz). A simulated robot on shared cores may need more.
    #[serde(default)]
    pub joint_state_timeout_ms: Option<u64>,
}

fn both_arms() -> Vec<String> {
    vec!["left".into(), "right".into()]
}

/// One camera on ROS topics.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraEntry {
    pub name: String,
    /// sensor_msgs/Image topic of the colour stream.
    pub color: String,
    /// Registered depth (16UC1 mm), if the camera has it.
    #[serde(default)]
    pub depth: Option<String>,
    /// sensor_msgs/CameraInfo topic.
    pub info: String,
    /// The frame name of its calibration in the frames file (default `<name>_rgb_optical_frame`).
    #[serde(default)]
    pub frame: Option<String>,
    /// The arm link the camera is fixed to (a hand camera); none: fixed in the room.
    #[serde(default)]
    pub mount: Option<String>,
}

impl CameraEntry {
    pub fn frame(&self) -> String {
        self.frame
            .clone()
            .unwrap_or_else(|| format!("{}_rgb_optical_frame", self.name))
    }
}

/// How an object is recognised.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectEntry {
    pub name: String,
    #[serde(default)]
    pub marker: Option<u32>,
    /// RGB, 0..255.
    #[serde(default)]
    pub color: Option<[u8; 3]>,
}

/// The calibration board as `lab.yaml` writes it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoardFile {
    #[serde(default = "dict4x4")]
    dictionary: MarkerDictionary,
    markers: [u32; 2],
    marker_length: f64,
    separation: f64,
    #[serde(default)]
    first_id: i32,
    at: [f64; 2],
    #[serde(default)]
    yaw_deg: f64,
}

fn dict4x4() -> MarkerDictionary {
    MarkerDictionary::Dict4x4_50
}

/// The calibration board and where it lies on the table.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardEntry {
    pub spec: BoardSpec,
    /// The board's centre in the table frame, metres.
    pub at: [f64; 2],
    /// Its turn about the table's z axis, degrees.
    pub yaw_deg: f64,
}

impl BoardEntry {
    /// The `board:` line of a lab file.
    pub fn to_yaml(&self) -> String {
        let s = &self.spec;
        let dict = serde_json::to_string(&s.dictionary).unwrap_or_default();
        format!(
            "board: {{ dictionary: {dict}, markers: [{}, {}], marker_length: {}, separation: {}, first_id: {}, at: [{}, {}], yaw_deg: {} }}\n",
            s.markers[0], s.markers[1], s.marker_length, s.separation, s.first_id, self.at[0], self.at[1], self.yaw_deg
        )
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpeechEntry {
    Text,
    Ros,
    Audio,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct LabFile {
    robot: RobotEntry,
    #[serde(default)]
    frames: Option<PathBuf>,
    #[serde(default = "table")]
    table_frame: String,
    #[serde(default)]
    cameras: Vec<CameraEntry>,
    #[serde(default)]
    objects: Vec<ObjectEntry>,
    #[serde(default)]
    people: Vec<String>,
    #[serde(default)]
    speech: Option<SpeechEntry>,
    #[serde(default)]
    board: Option<BoardFile>,
    #[serde(default)]
    markers: Option<MarkersEntry>,
}

/// The ArUco markers printed on objects' tops (`objects[].marker` gives each object's id).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkersEntry {
    #[serde(default = "dict4x4")]
    pub dictionary: MarkerDictionary,
    /// Side of a marker's black square, metres.
    pub length: f64,
}

fn table() -> String {
    "table".into()
}

/// A lab, checked: arms are sides, names are unique, every object has one way to be seen.
#[derive(Debug, Clone, PartialEq)]
pub struct LabConfig {
    /// Where it was read from (relative paths in it are relative to its folder).
    pub path: PathBuf,
    pub robot: RobotEntry,
    pub arms: Vec<Side>,
    /// The frames file, resolved.
    pub frames: Option<PathBuf>,
    pub table_frame: String,
    pub cameras: Vec<CameraEntry>,
    pub objects: Vec<ObjectEntry>,
    pub people: Vec<String>,
    pub speech: SpeechEntry,
    pub board: Option<BoardEntry>,
    /// The markers on objects, when an object has one.
    pub markers: Option<MarkersEntry>,
}

/// A lab file that cannot be used, with where and why.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LabError {
    #[error("{path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {reason}")]
    Syntax { path: String, reason: String },
    #[error("{path}: {field}: {reason}")]
    Invalid {
        path: String,
        field: String,
        reason: String,
    },
    /// The frames file the lab names: unreadable, or without a frame the lab needs.
    #[error("{path}: {what}")]
    Frames {
        path: String,
        what: String,
        #[source]
        source: Box<teamtree_kinematics::KinematicsError>,
    },
    /// The world file's objects.
    #[error("the world file's objects")]
    World(#[source] teamtree_hal::HalError),
}

fn unique<'a>(
    path: &str,
    field: &str,
    names: impl Iterator<Item = &'a str>,
) -> Result<(), LabError> {
    let mut seen = BTreeSet::new();
    for n in names {
        if n.trim().is_empty() || !seen.insert(n) {
            return Err(LabError::Invalid {
                path: path.into(),
                field: field.into(),
                reason: format!("'{n}' is empty or named twice"),
            });
        }
    }
    Ok(())
}

impl LabConfig {
    pub fn load(path: &Path) -> Result<LabConfig, LabError> {
        let text = std::fs::read_to_string(path).map_err(|source| LabError::Read {
            path: path.display().to_string(),
            source,
        })?;
        LabConfig::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<LabConfig, LabError> {
        let p = path.display().to_string();
        let f: LabFile = serde_saphyr::from_str(text).map_err(|e| LabError::Syntax {
            path: p.clone(),
            reason: e.to_string(),
        })?;
        let invalid = |field: &str, reason: String| LabError::Invalid {
            path: p.clone(),
            field: field.into(),
            reason,
        };
        if f.robot.kind != "baxter" {
            return Err(invalid(
                "robot.kind",
                format!("'{}': the known robot is baxter", f.robot.kind),
            ));
        }
        if f.robot.domain > 232 {
            return Err(invalid(
                "robot.domain",
                format!("{} is not a DDS domain id (0..=232)", f.robot.domain),
            ));
        }
        let arms = f
            .robot
            .arms
            .iter()
            .map(|a| {
                a.parse::<Side>()
                    .map_err(|e| invalid("robot.arms", e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        unique(&p, "robot.arms", f.robot.arms.iter().map(String::as_str))?;
        unique(&p, "cameras", f.cameras.iter().map(|c| c.name.as_str()))?;
        unique(&p, "objects", f.objects.iter().map(|o| o.name.as_str()))?;
        unique(&p, "people", f.people.iter().map(String::as_str))?;
        for o in &f.objects {
            if o.marker.is_some() == o.color.is_some() {
                return Err(invalid(
                    &format!("objects.{}", o.name),
                    "give exactly one of marker (an ArUco id) or color (RGB)".into(),
                ));
            }
            if let (Some(id), None) = (o.marker, f.markers) {
                return Err(invalid(
                    &format!("objects.{}.marker", o.name),
                    format!("marker {id} needs `markers: {{ length: METRES }}` (the printed side of the objects' markers)"),
                ));
            }
            if let (Some(id), Some(m)) = (o.marker, f.markers) {
                if id >= m.dictionary.size() {
                    return Err(invalid(
                        &format!("objects.{}.marker", o.name),
                        format!(
                            "{id} is not in {:?} (ids 0..{})",
                            m.dictionary,
                            m.dictionary.size()
                        ),
                    ));
                }
            }
        }
        unique(
            &p,
            "objects[].marker",
            f.objects
                .iter()
                .filter_map(|o| o.marker)
                .map(|m| m.to_string())
                .collect::<Vec<_>>()
                .iter()
                .map(String::as_str),
        )?;
        if let Some(m) = f.markers {
            if !(m.length.is_finite() && m.length > 0.0) {
                return Err(invalid(
                    "markers.length",
                    format!("{} m is not a positive length", m.length),
                ));
            }
        }
        let board = match f.board {
            None => None,
            Some(b) => {
                let spec = BoardSpec {
                    dictionary: b.dictionary,
                    markers: b.markers,
                    marker_length: b.marker_length,
                    separation: b.separation,
                    first_id: b.first_id,
                };
                spec.validate()
                    .map_err(|e| invalid("board", e.to_string()))?;
                if !(b.at.iter().all(|v| v.is_finite()) && b.yaw_deg.is_finite()) {
                    return Err(invalid("board.at", "give finite numbers".into()));
                }
                Some(BoardEntry {
                    spec,
                    at: b.at,
                    yaw_deg: b.yaw_deg,
                })
            }
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        Ok(LabConfig {
            path: path.to_path_buf(),
            frames: f
                .frames
                .map(|fr| if fr.is_absolute() { fr } else { dir.join(fr) }),
            robot: f.robot,
            arms,
            table_frame: f.table_frame,
            cameras: f.cameras,
            objects: f.objects,
            people: f.people,
            speech: f.speech.unwrap_or(SpeechEntry::Text),
            board,
            markers: f.markers,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAB: &str = "robot: { kind: baxter, domain: 7, only_network: [127.0.0.1] }\nframes: frames.yaml\ncameras:\n  - { name: kinect, color: /kinect2/qhd/image_color_rect, info: /kinect2/qhd/camera_info }\nobjects:\n  - { name: cup, marker: 3 }\n  - { name: teapot, color: [200, 40, 30] }\nmarkers: { length: 0.04 }\npeople: [alice]\nspeech: ros\n";

    #[test]
    fn a_lab_file_reads_with_defaults_and_resolved_paths() {
        let l = LabConfig::parse(LAB, Path::new("/labs/a/lab.yaml")).expect("valid");
        assert_eq!(l.arms, vec![Side::Left, Side::Right]);
        assert_eq!(l.robot.domain, 7);
        assert_eq!(l.frames, Some(PathBuf::from("/labs/a/frames.yaml")));
        assert_eq!(l.cameras[0].frame(), "kinect_rgb_optical_frame");
        assert_eq!(l.table_frame, "table");
        assert_eq!(l.speech, SpeechEntry::Ros);
        assert_eq!(
            l.markers,
            Some(MarkersEntry {
                dictionary: MarkerDictionary::Dict4x4_50,
                length: 0.04
            })
        );
    }

    #[test]
    fn a_board_reads_and_writes_back() {
        let text = format!(
            "{LAB}board: {{ markers: [4, 3], marker_length: 0.08, separation: 0.04, at: [0.2, 0.0], yaw_deg: 90 }}\n"
        );
        let l = LabConfig::parse(&text, Path::new("lab.yaml")).expect("valid");
        let b = l.board.clone().expect("a board");
        assert_eq!(b.spec.markers, [4, 3]);
        assert_eq!(b.at, [0.2, 0.0]);
        assert_eq!(b.yaw_deg, 90.0);
        let again = LabConfig::parse(&format!("{LAB}{}", b.to_yaml()), Path::new("lab.yaml"))
            .expect("what to_yaml writes reads back");
        assert_eq!(again.board, Some(b));
        let bad = text.replace("first_id", "x").replace("[4, 3]", "[0, 3]");
        let e = LabConfig::parse(&bad, Path::new("lab.yaml")).expect_err("no markers");
        assert!(
            matches!(&e, LabError::Invalid { field, .. } if field == "board"),
            "{e}"
        );
    }

    #[test]
    fn bad_labs_name_the_field() {
        let cases = [
            (LAB.replace("baxter", "sawyer"), "robot.kind"),
            (LAB.replace("domain: 7", "domain: 300"), "robot.domain"),
            (
                LAB.replace("{ name: cup, marker: 3 }", "{ name: cup }"),
                "objects.cup",
            ),
            (LAB.replace("teapot", "cup"), "objects"),
            (
                LAB.replace("markers: { length: 0.04 }\n", ""),
                "objects.cup.marker",
            ),
            (LAB.replace("marker: 3", "marker: 50"), "objects.cup.marker"),
            (LAB.replace("length: 0.04", "length: -1"), "markers.length"),
            (
                LAB.replace("color: [200, 40, 30]", "marker: 3"),
                "objects[].marker",
            ),
            (
                LAB.replace("domain: 7,", "domain: 7, arms: [left, middle],"),
                "robot.arms",
            ),
        ];
        for (text, field) in cases {
            let e = LabConfig::parse(&text, Path::new("lab.yaml")).expect_err(field);
            assert!(
                matches!(&e, LabError::Invalid { field: f, .. } if f == field),
                "{field}: {e}"
            );
        }
        let e = LabConfig::parse(
            "robot: { kind: baxter, colour: red }",
            Path::new("lab.yaml"),
        )
        .expect_err("unknown field");
        assert!(e.to_string().contains("colour"), "{e}");
    }
}

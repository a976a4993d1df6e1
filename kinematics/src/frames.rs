//! A tree of named coordinate frames (base, table, camera, each object) with fixed transforms,
//! loaded from and saved to `frames.yaml`.
//!
//! # The `frames.yaml` format
//!
//! ```yaml
//! root: base                 # the frame everything hangs from (default: base)
//! frames:                    # in any order; a parent may be listed after its children
//!   - name: table
//!     parent: base           # the root or another frame of this list
//!     translation: [0.8, 0.0, -0.2]        # metres, the frame's origin in its parent
//!     quaternion: [0.0, 0.0, 0.0, 1.0]     # x y z w, unit length (within 1e-3)
//!   - name: cup
//!     parent: table
//!     translation: [0.1, 0.2, 0.05]
//!     rpy: [0.0, 0.0, 1.5708]              # radians, URDF convention: Rz(yaw) Ry(pitch) Rx(roll)
//! ```
//!
//! Each frame gives its pose in its parent: `translation` (default zero) and at most one of
//! `quaternion` or `rpy` (default no rotation). A frame `teamtree calibrate` measured also
//! says how ([`CalibrationRecord`]):
//!
//! ```yaml
//!     calibration: {date: 2026-12-18T07:01:12Z, method: board PnP on live frames, views: 1,
//!                   residual: "reprojection rms 0.31 px, max 0.92 px"}
//! ```
//! Unknown fields are errors. A frame whose parent
//! is neither the root nor a listed frame, a frame listed twice, a cycle of parents or a
//! non-unit quaternion is an error that names the frame. Saving always writes `quaternion`.
//!
//! For a camera on the arm the root is the link the camera is mounted on (e.g. `left_gripper`);
//! the runtime hangs that tree under the arm's forward kinematics.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::KinematicsError;

/// How far a quaternion's norm may be from 1 before it is rejected.
const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FramesFile {
    #[serde(default = "default_root")]
    root: String,
    #[serde(default)]
    frames: Vec<FrameEntry>,
}

fn default_root() -> String {
    "base".to_string()
}

/// One frame as written in YAML (also used for poses in observation files).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameEntry {
    name: String,
    parent: String,
    #[serde(default)]
    translation: [f64; 3],
    #[serde(default)]
    quaternion: Option<[f64; 4]>,
    #[serde(default)]
    rpy: Option<[f64; 3]>,
    #[serde(default)]
    calibration: Option<CalibrationRecord>,
}

/// How a frame was calibrated: when (UTC, RFC 3339), by which method, from how many views,
/// and what was left over.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationRecord {
    pub date: String,
    pub method: String,
    pub views: usize,
    pub residual: String,
}

/// `secs` since the Unix epoch as an RFC 3339 UTC date (`2026-12-18T07:01:12Z`).
pub fn utc_date(secs: u64) -> String {
    // Days to the civil date (H. Hinnant's algorithm, proleptic Gregorian).
    let days = (secs / 86_400) as i64 + 719_468;
    let era = days.div_euclid(146_097);
    let doe = days.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let t = secs % 86_400;
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        t / 3600,
        t / 60 % 60,
        t % 60
    )
}

impl FrameEntry {
    fn pose(&self) -> PoseEntry {
        PoseEntry {
            translation: self.translation,
            quaternion: self.quaternion,
            rpy: self.rpy,
        }
    }
}

/// A pose as written in YAML: `translation` plus at most one of `quaternion` (x y z w) or `rpy`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseEntry {
    #[serde(default)]
    pub translation: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion: Option<[f64; 4]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy: Option<[f64; 3]>,
}

impl PoseEntry {
    /// The entry of `pose` (translation and quaternion x y z w).
    pub fn of(pose: &Isometry3<f64>) -> PoseEntry {
        let t = pose.translation.vector;
        let q = pose.rotation.quaternion();
        PoseEntry {
            translation: [t.x, t.y, t.z],
            quaternion: Some([q.i, q.j, q.k, q.w]),
            rpy: None,
        }
    }
}

impl PoseEntry {
    /// The isometry this entry describes; `what` names it in errors.
    pub fn to_isometry(&self, what: &str) -> Result<Isometry3<f64>, KinematicsError> {
        let bad = |reason: String| KinematicsError::InvalidConfig {
            what: what.to_string(),
            reason,
        };
        if self.translation.iter().any(|v| !v.is_finite()) {
            return Err(bad(format!(
                "translation {:?} is not finite",
                self.translation
            )));
        }
        let rotation = match (self.quaternion, self.rpy) {
            (Some(_), Some(_)) => {
                return Err(bad("give either quaternion or rpy, not both".to_string()))
            }
            (Some([x, y, z, w]), None) => {
                let q = Quaternion::new(w, x, y, z);
                let norm = q.norm();
                if !norm.is_finite() || (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                    return Err(bad(format!(
                        "quaternion [{x}, {y}, {z}, {w}] (x y z w) has norm {norm}, not 1"
                    )));
                }
                UnitQuaternion::from_quaternion(q)
            }
            (None, Some([r, p, y])) => {
                if ![r, p, y].iter().all(|v| v.is_finite()) {
                    return Err(bad(format!("rpy [{r}, {p}, {y}] is not finite")));
                }
                UnitQuaternion::from_euler_angles(r, p, y)
            }
            (None, None) => UnitQuaternion::identity(),
        };
        let [x, y, z] = self.translation;
        Ok(Isometry3::from_parts(Translation3::new(x, y, z), rotation))
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Frame {
    parent: String,
    /// Pose of this frame in its parent (maps points in this frame to the parent).
    pose: Isometry3<f64>,
    calibration: Option<CalibrationRecord>,
}

/// Named frames with fixed poses in their parents, all hanging from one root.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTree {
    root: String,
    frames: HashMap<String, Frame>,
    /// Names in insertion order (for stable output).
    order: Vec<String>,
}

impl FrameTree {
    /// An empty tree with only the root frame.
    pub fn new(root: &str) -> FrameTree {
        FrameTree {
            root: root.to_string(),
            frames: HashMap::new(),
            order: Vec::new(),
        }
    }

    /// The root frame's name.
    pub fn root(&self) -> &str {
        &self.root
    }

    /// Whether `frame` is the root or a frame of the tree.
    pub fn contains(&self, frame: &str) -> bool {
        frame == self.root || self.frames.contains_key(frame)
    }

    /// The frames other than the root, in the order they were added.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.order.iter().map(String::as_str)
    }

    /// The parent of `frame` and the pose of `frame` in it (`None` for the root or an unknown
    /// frame).
    pub fn get(&self, frame: &str) -> Option<(&str, Isometry3<f64>)> {
        self.frames.get(frame).map(|f| (f.parent.as_str(), f.pose))
    }

    /// How `frame` was calibrated, when the file or [`FrameTree::set_calibrated`] says.
    pub fn calibration(&self, frame: &str) -> Option<&CalibrationRecord> {
        self.frames.get(frame).and_then(|f| f.calibration.as_ref())
    }

    /// [`FrameTree::set`], recording how the pose was measured.
    pub fn set_calibrated(
        &mut self,
        frame: &str,
        parent: &str,
        pose: Isometry3<f64>,
        record: CalibrationRecord,
    ) -> Result<(), KinematicsError> {
        self.set(frame, parent, pose)?;
        if let Some(f) = self.frames.get_mut(frame) {
            f.calibration = Some(record);
        }
        Ok(())
    }

    /// Add or replace `frame` with pose `pose` (the frame's pose in `parent`: it maps points in
    /// `frame` to `parent`). The parent must be in the tree and must not be `frame` or one of
    /// its descendants; the root cannot be set.
    pub fn set(
        &mut self,
        frame: &str,
        parent: &str,
        pose: Isometry3<f64>,
    ) -> Result<(), KinematicsError> {
        if frame == self.root {
            return Err(KinematicsError::InvalidConfig {
                what: format!("frame '{frame}'"),
                reason: "it is the root of the frame tree and has no parent".to_string(),
            });
        }
        if !self.contains(parent) {
            return Err(KinematicsError::UnknownFrame {
                frame: parent.to_string(),
            });
        }
        // A cycle: walking up from the new parent reaches `frame`.
        let mut at = parent;
        while at != self.root {
            if at == frame {
                return Err(KinematicsError::FrameCycle {
                    frame: frame.to_string(),
                    parent: parent.to_string(),
                });
            }
            match self.frames.get(at) {
                Some(f) => at = &f.parent,
                None => break,
            }
        }
        if !self.frames.contains_key(frame) {
            self.order.push(frame.to_string());
        }
        self.frames.insert(
            frame.to_string(),
            Frame {
                parent: parent.to_string(),
                pose,
                calibration: None,
            },
        );
        Ok(())
    }

    /// Pose of `frame` in the root.
    pub fn pose_in_root(&self, frame: &str) -> Result<Isometry3<f64>, KinematicsError> {
        let mut pose = Isometry3::identity();
        let mut at = frame;
        let mut steps = 0usize;
        while at != self.root {
            let f = self
                .frames
                .get(at)
                .ok_or_else(|| KinematicsError::UnknownFrame {
                    frame: at.to_string(),
                })?;
            pose = f.pose * pose;
            at = &f.parent;
            steps += 1;
            if steps > self.frames.len() {
                return Err(KinematicsError::FrameCycle {
                    frame: frame.to_string(),
                    parent: f.parent.clone(),
                });
            }
        }
        Ok(pose)
    }

    /// The transform that maps coordinates in frame `from` to coordinates in frame `to`:
    /// `p_to = tree.transform(from, to)? * p_from`. Equivalently, the pose of `from` in `to`;
    /// `transform("camera", "base")` is where the camera is in the base frame.
    pub fn transform(&self, from: &str, to: &str) -> Result<Isometry3<f64>, KinematicsError> {
        let root_from = self.pose_in_root(from)?;
        let root_to = self.pose_in_root(to)?;
        Ok(root_to.inverse() * root_from)
    }

    /// Parse `frames.yaml` text (see the module docs); errors name `<frames>` as the file.
    pub fn from_yaml(text: &str) -> Result<FrameTree, KinematicsError> {
        FrameTree::from_yaml_named(text, Path::new("<frames>"))
    }

    /// Parse `frames.yaml` text; `path` names the input in errors.
    pub fn from_yaml_named(text: &str, path: &Path) -> Result<FrameTree, KinematicsError> {
        let file: FramesFile = serde_saphyr::from_str(text).map_err(|e| KinematicsError::Yaml {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let mut poses: HashMap<&str, (&str, Isometry3<f64>)> = HashMap::new();
        for entry in &file.frames {
            let what = format!("frame '{}' in {}", entry.name, path.display());
            if entry.name.trim().is_empty() {
                return Err(KinematicsError::InvalidConfig {
                    what,
                    reason: "the name is empty".to_string(),
                });
            }
            if entry.name == file.root {
                return Err(KinematicsError::InvalidConfig {
                    what,
                    reason: "it is the root and cannot have a parent".to_string(),
                });
            }
            let pose = entry.pose().to_isometry(&what)?;
            if poses.insert(&entry.name, (&entry.parent, pose)).is_some() {
                return Err(KinematicsError::InvalidConfig {
                    what,
                    reason: "the frame is listed twice".to_string(),
                });
            }
        }
        for entry in &file.frames {
            if entry.parent != file.root && !poses.contains_key(entry.parent.as_str()) {
                return Err(KinematicsError::InvalidConfig {
                    what: format!("frame '{}' in {}", entry.name, path.display()),
                    reason: format!(
                        "its parent '{}' is neither the root '{}' nor a listed frame",
                        entry.parent, file.root
                    ),
                });
            }
            // Walk up; more steps than frames means a cycle.
            let mut at = entry.parent.as_str();
            let mut steps = 0usize;
            while at != file.root {
                steps += 1;
                if at == entry.name || steps > poses.len() {
                    return Err(KinematicsError::FrameCycle {
                        frame: entry.name.clone(),
                        parent: entry.parent.clone(),
                    });
                }
                at = poses.get(at).map(|p| p.0).unwrap_or(file.root.as_str());
            }
        }
        let mut tree = FrameTree::new(&file.root);
        for entry in &file.frames {
            tree.order.push(entry.name.clone());
            tree.frames.insert(
                entry.name.clone(),
                Frame {
                    parent: entry.parent.clone(),
                    pose: poses[entry.name.as_str()].1,
                    calibration: entry.calibration.clone(),
                },
            );
        }
        Ok(tree)
    }

    /// Read a `frames.yaml` file.
    pub fn load(path: &Path) -> Result<FrameTree, KinematicsError> {
        let text = std::fs::read_to_string(path).map_err(|e| KinematicsError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        FrameTree::from_yaml_named(&text, path)
    }

    /// The tree as `frames.yaml` text (quaternions x y z w; the rpy of each frame as a comment).
    /// Numbers are written so that reading them back gives the same values.
    pub fn to_yaml(&self) -> String {
        self.to_yaml_with_header(&[])
    }

    /// As [`FrameTree::to_yaml`], with `header` lines written first as `#` comments.
    pub fn to_yaml_with_header(&self, header: &[String]) -> String {
        let mut out = String::new();
        for line in header {
            for l in line.lines() {
                let _ = writeln!(out, "# {l}");
            }
        }
        let _ = writeln!(out, "root: {}", yaml_str(&self.root));
        if self.order.is_empty() {
            let _ = writeln!(out, "frames: []");
            return out;
        }
        let _ = writeln!(out, "frames:");
        for name in &self.order {
            let Some(f) = self.frames.get(name) else {
                continue;
            };
            let t = f.pose.translation.vector;
            let q = f.pose.rotation.quaternion();
            let (r, p, y) = f.pose.rotation.euler_angles();
            let _ = writeln!(out, "  - name: {}", yaml_str(name));
            let _ = writeln!(out, "    parent: {}", yaml_str(&f.parent));
            let _ = writeln!(out, "    translation: [{}, {}, {}]", t.x, t.y, t.z);
            let _ = writeln!(
                out,
                "    quaternion: [{}, {}, {}, {}]  # rpy [{:.6}, {:.6}, {:.6}]",
                q.i, q.j, q.k, q.w, r, p, y
            );
            if let Some(c) = &f.calibration {
                let _ = writeln!(
                    out,
                    "    calibration: {{date: {}, method: {}, views: {}, residual: {}}}",
                    quoted(&c.date),
                    quoted(&c.method),
                    c.views,
                    quoted(&c.residual)
                );
            }
        }
        out
    }

    /// Write the tree to `path` as `frames.yaml`, with `header` comment lines.
    pub fn save(&self, path: &Path, header: &[String]) -> Result<(), KinematicsError> {
        std::fs::write(path, self.to_yaml_with_header(header)).map_err(|e| KinematicsError::Io {
            path: PathBuf::from(path),
            reason: e.to_string(),
        })
    }
}

/// A double-quoted YAML scalar.
fn quoted(s: &str) -> String {
    let mut q = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

/// A YAML scalar for a frame name: plain when safe, double-quoted otherwise.
fn yaml_str(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '/' || c == '.')
        && !s.starts_with(['-', '.'])
        && !matches!(
            s.to_ascii_lowercase().as_str(),
            "true" | "false" | "null" | "yes" | "no" | "on" | "off" | "~"
        )
        && s.parse::<f64>().is_err();
    if plain {
        s.to_string()
    } else {
        quoted(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Vector3};

    const SAMPLE: &str = "\
root: base
frames:
  - name: cup
    parent: table
    translation: [0.1, 0.2, 0.05]
    rpy: [0.0, 0.0, 1.5707963267948966]
  - name: table
    parent: base
    translation: [0.8, 0.0, -0.2]
    quaternion: [0.0, 0.0, 0.0, 1.0]
  - name: camera
    parent: base
    translation: [0.2, 0.0, 1.0]
";

    #[test]
    fn a_calibration_record_survives_a_round_trip_and_dates_are_utc() {
        let mut t = FrameTree::new("base");
        let record = CalibrationRecord {
            date: utc_date(1_797_577_272),
            method: "board PnP \"live\"".into(),
            views: 3,
            residual: "rms 0.31 px".into(),
        };
        assert_eq!(record.date, "2026-12-18T07:01:12Z");
        assert_eq!(utc_date(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_date(951_825_600), "2000-02-29T12:00:00Z");
        t.set_calibrated(
            "table",
            "base",
            Isometry3::translation(0.7, 0.0, -0.2),
            record.clone(),
        )
        .expect("set");
        let back = FrameTree::from_yaml(&t.to_yaml()).expect("reads back");
        assert_eq!(back.calibration("table"), Some(&record));
        assert_eq!(back, t);
        t.set("table", "base", Isometry3::identity()).expect("set");
        assert_eq!(
            t.calibration("table"),
            None,
            "a pose set by hand has no record"
        );
    }

    #[test]
    fn transform_chains_and_inverts() {
        let tree = FrameTree::from_yaml(SAMPLE).expect("sample parses");
        let cup_in_base = tree.transform("cup", "base").expect("known frames");
        let origin = cup_in_base * Point3::origin();
        assert!((origin - Point3::new(0.9, 0.2, -0.15)).norm() < 1e-12);
        // cup x axis is base y after the 90 degree yaw
        let x = cup_in_base * Vector3::x();
        assert!((x - Vector3::y()).norm() < 1e-12);
        let base_in_cup = tree.transform("base", "cup").expect("known frames");
        assert!((base_in_cup * cup_in_base).translation.vector.norm() < 1e-12);
        let cup_in_camera = tree.transform("cup", "camera").expect("known frames");
        let p = cup_in_camera * Point3::origin();
        assert!((p - Point3::new(0.7, 0.2, -1.15)).norm() < 1e-12);
        assert_eq!(
            tree.transform("cup", "nowhere"),
            Err(KinematicsError::UnknownFrame {
                frame: "nowhere".to_string()
            })
        );
    }

    #[test]
    fn round_trips_through_yaml() {
        let tree = FrameTree::from_yaml(SAMPLE).expect("sample parses");
        let text = tree.to_yaml_with_header(&["a comment".to_string()]);
        let back = FrameTree::from_yaml(&text).expect("own output parses");
        for name in ["cup", "table", "camera"] {
            let a = tree.get(name).expect("frame");
            let b = back.get(name).expect("frame");
            assert_eq!(a.0, b.0);
            assert!((a.1.translation.vector - b.1.translation.vector).norm() < 1e-15);
            assert!(a.1.rotation.angle_to(&b.1.rotation) < 1e-12);
        }
        assert_eq!(back.names().collect::<Vec<_>>(), ["cup", "table", "camera"]);
    }

    #[test]
    fn set_rejects_unknown_parent_and_cycles() {
        let mut tree = FrameTree::from_yaml(SAMPLE).expect("sample parses");
        assert_eq!(
            tree.set("bowl", "shelf", Isometry3::identity()),
            Err(KinematicsError::UnknownFrame {
                frame: "shelf".to_string()
            })
        );
        assert_eq!(
            tree.set("table", "cup", Isometry3::identity()),
            Err(KinematicsError::FrameCycle {
                frame: "table".to_string(),
                parent: "cup".to_string()
            })
        );
        assert!(tree.set("base", "table", Isometry3::identity()).is_err());
        tree.set("bowl", "table", Isometry3::translation(0.0, 0.1, 0.0))
            .expect("valid parent");
        let p = tree.transform("bowl", "base").expect("known") * Point3::origin();
        assert!((p - Point3::new(0.8, 0.1, -0.2)).norm() < 1e-12);
    }

    #[test]
    fn bad_files_name_the_frame() {
        let unknown = "frames:\n  - name: cup\n    parent: shelf\n";
        let e = FrameTree::from_yaml(unknown).expect_err("unknown parent");
        assert!(
            e.to_string().contains("'cup'") && e.to_string().contains("shelf"),
            "{e}"
        );

        let cycle = "frames:\n  - {name: a, parent: b}\n  - {name: b, parent: a}\n";
        let e = FrameTree::from_yaml(cycle).expect_err("cycle");
        assert!(matches!(e, KinematicsError::FrameCycle { .. }), "{e}");

        let q = "frames:\n  - {name: cam, parent: base, quaternion: [0, 0, 0, 2]}\n";
        let e = FrameTree::from_yaml(q).expect_err("non-unit quaternion");
        assert!(
            e.to_string().contains("'cam'") && e.to_string().contains("norm"),
            "{e}"
        );

        let extra = "frames:\n  - {name: cam, parent: base, colour: red}\n";
        let e = FrameTree::from_yaml(extra).expect_err("unknown field");
        assert!(matches!(e, KinematicsError::Yaml { .. }), "{e}");

        let both = "frames:\n  - {name: c, parent: base, rpy: [0,0,0], quaternion: [0,0,0,1]}\n";
        assert!(FrameTree::from_yaml(both).is_err());

        let twice = "frames:\n  - {name: c, parent: base}\n  - {name: c, parent: base}\n";
        let e = FrameTree::from_yaml(twice).expect_err("listed twice");
        assert!(e.to_string().contains("twice"), "{e}");
    }
}

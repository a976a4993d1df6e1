//! [`StaticWorld`]: a fixed workcell described by a file. Nothing observes it, so the
//! executor's own placements ([`World::placed`]) update where it believes the objects are.
//!
//! ```yaml
//! # tea_table.world.yaml: the table frame and its objects, metres
//! frame: table
//! table_in_base: [0.65, 0.0, -0.20]   # the frame's origin in the robot base frame
//! objects:
//!   - { name: cup, at: [0.0, 0.30, 0.04], target: [-0.10, 0.15, 0.04] }
//!   - { name: tea, at: [0.1, 0.25, 0.04], target: [0.05, 0.1, 0.04], pour_into: cup }  # POUR
//! hands:                                # optional: where people hold out a hand (HANDOVER)
//!   - { name: human1, at: [0.45, 0.25, 0.10] }
//! ```

use std::collections::BTreeMap;
use std::sync::Mutex;

use serde::Deserialize;
use teamtree_hal::{Clock, HalError, Observed, Point, Pose, Time, World};

use crate::ExecutorError;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorldFile {
    #[serde(default = "default_frame")]
    frame: String,
    table_in_base: Point,
    /// Unit quaternion x, y, z, w of the frame in the base frame (default: axes parallel).
    #[serde(default)]
    rotation: Option<[f64; 4]>,
    objects: Vec<ObjectFile>,
    #[serde(default)]
    hands: Vec<HandFile>,
}

fn default_frame() -> String {
    "table".into()
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    name: String,
    at: Point,
    #[serde(default)]
    target: Option<Point>,
    /// POUR: the object this one pours into.
    #[serde(default)]
    pour_into: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandFile {
    name: String,
    at: Point,
}

/// A workcell whose objects stand where a file says, until the executor moves them.
pub struct StaticWorld {
    frame: String,
    pose: Pose,
    objects: Mutex<BTreeMap<String, (Point, Time)>>,
    hands: Vec<(String, Point)>,
    targets: BTreeMap<String, Point>,
    pours: BTreeMap<String, String>,
}

impl StaticWorld {
    /// Read and check a world file.
    pub fn load(path: &str) -> Result<StaticWorld, ExecutorError> {
        let text = std::fs::read_to_string(path).map_err(|source| ExecutorError::Read {
            path: path.to_string(),
            source,
        })?;
        StaticWorld::parse(&text, path)
    }

    /// Parse world-file text; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<StaticWorld, ExecutorError> {
        let f: WorldFile = serde_saphyr::from_str(text).map_err(|e| ExecutorError::WorldFile {
            path: source.to_string(),
            reason: e.to_string(),
        })?;
        let field = |field: String, reason: String| ExecutorError::Field {
            path: source.to_string(),
            field,
            reason,
        };
        let finite = |name: String, p: &[f64]| {
            if p.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(field(name, format!("{p:?} holds a non-finite value")))
            }
        };
        finite("table_in_base".into(), &f.table_in_base)?;
        let rotation = f.rotation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
        finite("rotation".into(), &rotation)?;
        let norm = rotation.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(field(
                "rotation".into(),
                format!("{rotation:?} is not a unit quaternion (norm {norm:.6})"),
            ));
        }
        let mut objects = BTreeMap::new();
        let mut targets = BTreeMap::new();
        for (i, o) in f.objects.iter().enumerate() {
            let name = o.name.trim().to_lowercase();
            if name.is_empty() {
                return Err(field(format!("objects[{i}].name"), "is empty".into()));
            }
            finite(format!("objects[{i}].at"), &o.at)?;
            if objects.insert(name.clone(), (o.at, Time::ZERO)).is_some() {
                return Err(field(
                    format!("objects[{i}].name"),
                    format!("'{name}' is declared twice"),
                ));
            }
            if let Some(t) = o.target {
                finite(format!("objects[{i}].target"), &t)?;
                targets.insert(name, t);
            }
        }
        let mut pours = BTreeMap::new();
        for (i, o) in f.objects.iter().enumerate() {
            let Some(into) = o.pour_into.as_deref() else {
                continue;
            };
            let (name, into) = (o.name.trim().to_lowercase(), into.trim().to_lowercase());
            if into == name || !objects.contains_key(&into) {
                return Err(field(
                    format!("objects[{i}].pour_into"),
                    format!("'{into}' is not another object of this file"),
                ));
            }
            pours.insert(name, into);
        }
        for (i, h) in f.hands.iter().enumerate() {
            finite(format!("hands[{i}].at"), &h.at)?;
        }
        Ok(StaticWorld {
            frame: f.frame,
            pose: Pose {
                translation: f.table_in_base,
                rotation,
            },
            objects: Mutex::new(objects),
            hands: f.hands.iter().map(|h| (h.name.clone(), h.at)).collect(),
            targets,
            pours,
        })
    }

    /// Where each object goes (the file's targets), world frame.
    pub fn targets(&self) -> BTreeMap<String, Point> {
        self.targets.clone()
    }

    /// What each poured object pours into (POUR).
    pub fn pours(&self) -> BTreeMap<String, String> {
        self.pours.clone()
    }

    /// The names of the objects.
    pub fn names(&self) -> Vec<String> {
        self.lock().keys().cloned().collect()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, (Point, Time)>> {
        self.objects.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Stamp every observation with `clock`'s now (a file has no time of its own).
    pub fn stamped(self, clock: &dyn Clock) -> StaticWorld {
        let now = clock.now();
        for v in self.lock().values_mut() {
            v.1 = now;
        }
        self
    }
}

impl World for StaticWorld {
    fn frame(&self) -> &str {
        &self.frame
    }
    fn base_from_world(&self) -> Pose {
        self.pose
    }
    fn objects(&self) -> Result<Vec<Observed>, HalError> {
        Ok(self
            .lock()
            .iter()
            .map(|(name, (p, stamp))| Observed {
                name: name.clone(),
                frame: self.frame.clone(),
                position: *p,
                stamp: *stamp,
            })
            .collect())
    }
    fn hands(&self) -> Result<Vec<Observed>, HalError> {
        Ok(self
            .hands
            .iter()
            .map(|(name, p)| Observed {
                name: name.clone(),
                frame: self.frame.clone(),
                position: *p,
                stamp: Time::ZERO,
            })
            .collect())
    }
    fn placed(&self, object: &str, at: Point, stamp: Time) -> Result<(), HalError> {
        let mut objects = self.lock();
        if let Some(v) = objects.get_mut(object) {
            *v = (at, stamp);
            return Ok(());
        }
        Err(HalError::Unknown {
            kind: format!("object in the {} world", self.frame),
            name: object.to_string(),
            known: objects.keys().cloned().collect::<Vec<_>>().join(", "),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "frame: table\ntable_in_base: [0.65, 0.0, -0.2]\nobjects:\n  - { name: cup, at: [0.0, 0.3, 0.04], target: [-0.1, 0.15, 0.04] }\n";

    #[test]
    fn a_placement_moves_the_belief() {
        let w = StaticWorld::parse(FILE, "t.yaml").expect("parses");
        assert_eq!(
            w.object("cup").map(|o| o.position).ok(),
            Some([0.0, 0.3, 0.04])
        );
        let at = |w: &StaticWorld| w.at_targets(&w.targets(), 0.02).expect("objects");
        assert!(at(&w).is_empty());
        w.placed("cup", [-0.1, 0.15, 0.041], Time(5))
            .expect("known object");
        assert_eq!(at(&w), vec!["cup".to_string()]);
        assert_eq!(w.object("cup").map(|o| o.stamp).ok(), Some(Time(5)));
    }

    #[test]
    fn bad_files_name_the_field() {
        let dup = format!("{FILE}  - {{ name: cup, at: [0, 0, 0] }}\n");
        let e = StaticWorld::parse(&dup, "t.yaml")
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("t.yaml: field 'objects[1].name': 'cup' is declared twice")
        );
        let unknown = StaticWorld::parse(
            "table_in_base: [0,0,0]\nobjects: []\ncolour: red\n",
            "u.yaml",
        )
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
        assert!(
            unknown.starts_with("u.yaml: ") && unknown.contains("colour"),
            "{unknown}"
        );
        let w = StaticWorld::parse(FILE, "t.yaml").expect("parses");
        let e = w.object("mug").err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("unknown object in the table world 'mug' (known: cup)")
        );
    }

    #[test]
    fn a_poured_object_names_what_it_pours_into() {
        let tea = format!("{FILE}  - {{ name: Tea, at: [0.1, 0.2, 0.04], target: [0.0, 0.1, 0.04], pour_into: Cup }}\n");
        let w = StaticWorld::parse(&tea, "t.yaml").expect("parses");
        assert_eq!(
            w.pours().into_iter().collect::<Vec<_>>(),
            vec![("tea".to_string(), "cup".to_string())]
        );
        for into in ["mug", "tea"] {
            let bad =
                format!("{FILE}  - {{ name: tea, at: [0.1, 0.2, 0.04], pour_into: {into} }}\n");
            let e = StaticWorld::parse(&bad, "t.yaml")
                .err()
                .map(|e| e.to_string());
            assert_eq!(
                e,
                Some(format!(
                    "t.yaml: field 'objects[1].pour_into': '{into}' is not another object of this file"
                ))
            );
        }
    }
}

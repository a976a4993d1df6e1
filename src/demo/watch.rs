//! The robot's eye on the table during a demonstration: which objects have moved, and in what
//! order. Two sources feed the same [`MoveLog`]: the twin's true object positions (oracle), or
//! `teamtree_perception::ColorBlobTracker` on the frames the MuJoCo twin renders.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::Camera;
use teamtree_perception::{BlobSpec, ColorBlobTracker};
use teamtree_sim::{Point, Twin};

use super::error::DemoError;

/// An object counts as moved this far from where it was first seen, metres (the blob
/// tracker's default with depth, too).
pub const MOVED_BEYOND: f64 = 0.03;

/// What one look says about one object.
#[derive(Debug, Clone, PartialEq)]
pub struct Sighting {
    pub object: String,
    /// `Some(true)`: away from where it was first seen; `Some(false)`: still there; `None`:
    /// not seen this time (occluded, e.g. by the hand).
    pub moved: Option<bool>,
    /// How far from where it was first seen (metres; pixels when the camera had no depth).
    pub displacement: f64,
}

/// A change the robot noticed.
#[derive(Debug, Clone, PartialEq)]
pub enum Noticed {
    /// The object left its place (displacement when first seen away).
    Moved { object: String, displacement: f64 },
    /// The object was seen back where it started (a false alarm or a put-back): it no longer
    /// counts as moved.
    Back { object: String },
}

/// When each object was first seen away from its start, and whether it stayed away.
/// An object's moment is that of the last time it was seen leaving; sightings of it in place
/// reset it, and frames where it is not seen change nothing.
#[derive(Debug, Clone, Default)]
pub struct MoveLog {
    since: BTreeMap<String, f64>,
}

impl MoveLog {
    pub fn new() -> MoveLog {
        MoveLog::default()
    }

    /// Take one look's sightings at simulated time `at`; returns what changed.
    pub fn record(&mut self, at: f64, sightings: &[Sighting]) -> Vec<Noticed> {
        let mut out = Vec::new();
        for s in sightings {
            match s.moved {
                Some(true) if !self.since.contains_key(&s.object) => {
                    self.since.insert(s.object.clone(), at);
                    out.push(Noticed::Moved {
                        object: s.object.clone(),
                        displacement: s.displacement,
                    });
                }
                Some(false) if self.since.remove(&s.object).is_some() => {
                    out.push(Noticed::Back {
                        object: s.object.clone(),
                    });
                }
                _ => {}
            }
        }
        out
    }

    /// The objects that moved, in the order they left their places (ties by name).
    pub fn sequence(&self) -> Vec<String> {
        let mut v: Vec<(&String, f64)> = self.since.iter().map(|(o, t)| (o, *t)).collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1).then_with(|| a.0.cmp(b.0)));
        v.into_iter().map(|(o, _)| o.clone()).collect()
    }
}

/// How the robot looks at the table.
pub enum Eye {
    /// The twin's true object positions.
    Oracle { start: BTreeMap<String, Point> },
    /// Color blobs in rendered frames.
    Camera {
        camera: Arc<dyn Camera>,
        tracker: Box<ColorBlobTracker>,
    },
}

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Eye {
    /// The oracle, with the objects' start positions taken now.
    pub fn oracle(twin: &dyn Twin) -> Eye {
        Eye::Oracle {
            start: twin.objects(),
        }
    }

    /// The camera `name` of the twin with one blob spec per object.
    pub fn camera(twin: &dyn Twin, name: &str, specs: Vec<BlobSpec>) -> Result<Eye, DemoError> {
        let camera = twin.camera(name).ok_or_else(|| DemoError::Perception {
            what: format!("camera '{name}'"),
            reason: "the twin has no such camera (the kinematic twin renders none)".into(),
        })?;
        let mut tracker = ColorBlobTracker::new(specs).map_err(|e| DemoError::Perception {
            what: "color-blob tracker".into(),
            reason: e.to_string(),
        })?;
        tracker.move_threshold_m = MOVED_BEYOND;
        Ok(Eye::Camera {
            camera,
            tracker: Box::new(tracker),
        })
    }

    /// Look once: every object's sighting now.
    pub fn look(&mut self, twin: &dyn Twin) -> Result<Vec<Sighting>, DemoError> {
        match self {
            Eye::Oracle { start } => {
                let now = twin.objects();
                Ok(start
                    .iter()
                    .map(|(o, p0)| match now.get(o) {
                        Some(p) => {
                            let d = dist(*p, *p0);
                            Sighting {
                                object: o.clone(),
                                moved: Some(d > MOVED_BEYOND),
                                displacement: d,
                            }
                        }
                        None => Sighting {
                            object: o.clone(),
                            moved: None,
                            displacement: 0.0,
                        },
                    })
                    .collect())
            }
            Eye::Camera { camera, tracker } => {
                let frame = camera.next_frame(Duration::from_secs(1)).map_err(|e| {
                    DemoError::Perception {
                        what: format!("camera '{}'", camera.name()),
                        reason: e.to_string(),
                    }
                })?;
                let seen = tracker.observe(&frame).map_err(|e| DemoError::Perception {
                    what: "color-blob tracker".into(),
                    reason: e.to_string(),
                })?;
                Ok(seen
                    .into_iter()
                    .map(|b| Sighting {
                        moved: b.pixel.map(|_| b.moved),
                        displacement: b.displacement,
                        object: b.object,
                    })
                    .collect())
            }
        }
    }

    /// `oracle` or `camera`, for the log.
    pub fn name(&self) -> &'static str {
        match self {
            Eye::Oracle { .. } => "oracle",
            Eye::Camera { .. } => "camera",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(object: &str, moved: Option<bool>) -> Sighting {
        Sighting {
            object: object.into(),
            moved,
            displacement: 0.05,
        }
    }

    #[test]
    fn the_order_is_when_objects_left_and_stayed_away() {
        let mut log = MoveLog::new();
        assert!(log
            .record(0.0, &[s("a", Some(false)), s("b", Some(false))])
            .is_empty());
        // b seems to move (occluded centroid), then is seen in place again: a false alarm.
        assert_eq!(log.record(1.0, &[s("b", Some(true))]).len(), 1);
        assert_eq!(
            log.record(1.5, &[s("b", Some(false))]),
            vec![Noticed::Back { object: "b".into() }]
        );
        log.record(2.0, &[s("a", Some(true)), s("b", None)]);
        // Not seen (carried under the hand) changes nothing.
        log.record(2.5, &[s("a", None)]);
        log.record(3.0, &[s("b", Some(true))]);
        log.record(3.5, &[s("a", Some(true)), s("b", Some(true))]);
        assert_eq!(log.sequence(), vec!["a", "b"]);
    }

    #[test]
    fn the_oracle_sees_what_the_twin_moved() {
        let twin = teamtree_sim::KinematicTwin::baxter(teamtree_sim::TwinConfig {
            objects: vec![
                teamtree_sim::ObjectSpec {
                    name: "cup".into(),
                    position: [0.0, 0.3, 0.04],
                },
                teamtree_sim::ObjectSpec {
                    name: "tea".into(),
                    position: [0.0, -0.3, 0.04],
                },
            ],
            ..teamtree_sim::TwinConfig::default()
        })
        .expect("twin");
        let mut eye = Eye::oracle(&twin);
        twin.add_hand("h", [0.0, 0.3, 0.04]).expect("hand");
        twin.attach("h", "cup").expect("attach");
        twin.set_hand_target("h", [0.0, 0.1, 0.04], 1.0)
            .expect("target");
        twin.step(Duration::from_secs(1)).expect("step");
        let seen = eye.look(&twin).expect("look");
        assert_eq!(seen[0].object, "cup");
        assert_eq!(seen[0].moved, Some(true));
        assert!((seen[0].displacement - 0.2).abs() < 1e-9, "{seen:?}");
        assert_eq!(seen[1].moved, Some(false));
    }
}

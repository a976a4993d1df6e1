//! [`KinematicTwin`]: the [`Twin`] without physics. Arms follow their trajectories exactly
//! ([`KinematicArm`]), grippers close on whatever object sits between the fingertips
//! ([`SimGripper`]), held objects follow the fingertips and carried objects follow the hand.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use teamtree_hal::{Arm, Camera, Clock, Gripper, SimClock};
use teamtree_kinematics::ArmKinematics;

use crate::twin::{HandState, Point, Side, Twin, TwinError};
use crate::{KinematicArm, ObjectProbe, SimGripper};

/// One object on the table at the start.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSpec {
    pub name: String,
    /// Position in the table frame, metres.
    pub position: Point,
}

/// How the kinematic twin is set up.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinConfig {
    /// The table frame's origin in Baxter's base frame.
    pub table_origin: Point,
    /// Joint positions each arm starts at (left, right).
    pub initial: [Vec<f64>; 2],
    /// Time a gripper takes to open or close fully.
    pub gripper_travel: Duration,
    /// A gripper or hand takes an object whose centre is within this distance, metres.
    pub grasp_radius: f64,
    pub objects: Vec<ObjectSpec>,
}

impl Default for TwinConfig {
    fn default() -> Self {
        TwinConfig {
            table_origin: [0.65, 0.0, -0.20],
            initial: [
                vec![-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5],
                vec![0.08, -1.0, 1.19, 1.94, -0.67, 1.03, 0.5],
            ],
            gripper_travel: Duration::from_millis(300),
            grasp_radius: 0.02,
            objects: Vec::new(),
        }
    }
}

#[derive(Default)]
struct Scene {
    objects: BTreeMap<String, Point>,
    hands: BTreeMap<String, HandState>,
}

struct ArmUnit {
    kin: ArmKinematics,
    arm: KinematicArm,
    gripper: SimGripper,
}

/// A kinematic twin of Baxter at a table, on simulated time.
pub struct KinematicTwin {
    clock: SimClock,
    table: Point,
    grasp_radius: f64,
    units: [ArmUnit; 2],
    scene: Arc<Mutex<Scene>>,
}

fn lock(scene: &Mutex<Scene>) -> MutexGuard<'_, Scene> {
    scene.lock().unwrap_or_else(|p| p.into_inner())
}

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn finite(what: &str, p: Point) -> Result<(), TwinError> {
    if p.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(TwinError::BadValue {
            what: what.to_string(),
            value: format!("{p:?}"),
        })
    }
}

/// The fingertip of `arm` in the table frame (`None` when FK fails).
fn tip(kin: &ArmKinematics, arm: &dyn Arm, table: Point) -> Option<Point> {
    let q = arm.joint_state().ok()?.positions;
    let t = kin.fk(&q).ok()?.translation.vector;
    Some([t.x - table[0], t.y - table[1], t.z - table[2]])
}

impl KinematicTwin {
    /// Baxter's two arms (from the bundled URDF) at a table with `cfg.objects`.
    pub fn baxter(cfg: TwinConfig) -> Result<KinematicTwin, TwinError> {
        let model = teamtree_urdf::baxter();
        let mut kins = Vec::new();
        for side in Side::BOTH {
            let tip_link = format!("{side}_gripper");
            let kin =
                ArmKinematics::from_model(&model, &tip_link).map_err(|e| TwinError::BadValue {
                    what: format!("Baxter arm '{tip_link}'"),
                    value: e.to_string(),
                })?;
            kins.push(kin);
        }
        let right = kins.pop();
        let left = kins.pop();
        match (left, right) {
            (Some(l), Some(r)) => KinematicTwin::new(cfg, [l, r]),
            _ => Err(TwinError::BadValue {
                what: "Baxter model".into(),
                value: "two arms expected".into(),
            }),
        }
    }

    /// A twin with the given arm models (left, right).
    pub fn new(cfg: TwinConfig, kins: [ArmKinematics; 2]) -> Result<KinematicTwin, TwinError> {
        finite("table origin", cfg.table_origin)?;
        if !(cfg.grasp_radius.is_finite() && cfg.grasp_radius > 0.0) {
            return Err(TwinError::BadValue {
                what: "grasp radius".into(),
                value: cfg.grasp_radius.to_string(),
            });
        }
        let mut scene = Scene::default();
        for o in &cfg.objects {
            finite(&format!("object '{}' position", o.name), o.position)?;
            if scene.objects.insert(o.name.clone(), o.position).is_some() {
                return Err(TwinError::DuplicateObject {
                    name: o.name.clone(),
                });
            }
        }
        let scene = Arc::new(Mutex::new(scene));
        let clock = SimClock::new();
        let clock_arc: Arc<dyn Clock> = Arc::new(clock.clone());
        let [lk, rk] = kins;
        let [li, ri] = cfg.initial.clone();
        let make = |side: Side, kin: ArmKinematics, q0: Vec<f64>| -> Result<ArmUnit, TwinError> {
            let arm =
                KinematicArm::new(side.as_str(), kin.limits().to_vec(), &q0, clock_arc.clone())?;
            let (pscene, pkin, parm) = (scene.clone(), kin.clone(), arm.clone());
            let (table, radius) = (cfg.table_origin, cfg.grasp_radius);
            // The fingers close on the nearest free object within the grasp radius; an object a
            // hand carries is not free.
            let probe: ObjectProbe = Arc::new(move || {
                let tip = tip(&pkin, &parm, table)?;
                let s = lock(&pscene);
                s.objects
                    .iter()
                    .filter(|(name, _)| {
                        !s.hands
                            .values()
                            .any(|h| h.carrying.as_deref() == Some(name.as_str()))
                    })
                    .map(|(name, p)| (dist(*p, tip), name))
                    .filter(|(d, _)| *d < radius)
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, name)| name.clone())
            });
            let gripper = SimGripper::new(
                &format!("{side}_gripper"),
                cfg.gripper_travel,
                clock_arc.clone(),
                probe,
            );
            Ok(ArmUnit { kin, arm, gripper })
        };
        let left = make(Side::Left, lk, li)?;
        let right = make(Side::Right, rk, ri)?;
        Ok(KinematicTwin {
            clock,
            table: cfg.table_origin,
            grasp_radius: cfg.grasp_radius,
            units: [left, right],
            scene,
        })
    }

    fn unit(&self, side: Side) -> &ArmUnit {
        match side {
            Side::Left => &self.units[0],
            Side::Right => &self.units[1],
        }
    }

    /// The fingertip of one arm in the table frame.
    pub fn fingertip(&self, side: Side) -> Option<Point> {
        let u = self.unit(side);
        tip(&u.kin, &u.arm, self.table)
    }

    /// What one gripper holds now.
    pub fn held(&self, side: Side) -> Option<String> {
        self.unit(side).gripper.held()
    }
}

impl Twin for KinematicTwin {
    fn clock(&self) -> SimClock {
        self.clock.clone()
    }
    fn table_origin(&self) -> Point {
        self.table
    }
    fn arm(&self, side: Side) -> Arc<dyn Arm> {
        Arc::new(self.unit(side).arm.clone())
    }
    fn gripper(&self, side: Side) -> Arc<dyn Gripper> {
        Arc::new(self.unit(side).gripper.clone())
    }
    fn camera(&self, _name: &str) -> Option<Arc<dyn Camera>> {
        None
    }
    fn objects(&self) -> BTreeMap<String, Point> {
        lock(&self.scene).objects.clone()
    }
    fn add_hand(&self, hand: &str, at: Point) -> Result<(), TwinError> {
        finite(&format!("hand '{hand}' position"), at)?;
        lock(&self.scene).hands.insert(
            hand.to_string(),
            HandState {
                position: at,
                target: at,
                speed: 0.0,
                carrying: None,
            },
        );
        Ok(())
    }
    fn set_hand_target(&self, hand: &str, target: Point, speed: f64) -> Result<(), TwinError> {
        finite(&format!("hand '{hand}' target"), target)?;
        if !(speed.is_finite() && speed > 0.0) {
            return Err(TwinError::BadValue {
                what: format!("hand '{hand}' speed"),
                value: speed.to_string(),
            });
        }
        let mut s = lock(&self.scene);
        let h = s
            .hands
            .get_mut(hand)
            .ok_or_else(|| TwinError::UnknownHand {
                hand: hand.to_string(),
            })?;
        h.target = target;
        h.speed = speed;
        Ok(())
    }
    fn hand(&self, hand: &str) -> Result<HandState, TwinError> {
        lock(&self.scene)
            .hands
            .get(hand)
            .cloned()
            .ok_or_else(|| TwinError::UnknownHand {
                hand: hand.to_string(),
            })
    }
    fn attach(&self, hand: &str, object: &str) -> Result<(), TwinError> {
        let refuse = |reason: String| TwinError::CannotAttach {
            hand: hand.to_string(),
            object: object.to_string(),
            reason,
        };
        for side in Side::BOTH {
            if self.held(side).as_deref() == Some(object) {
                return Err(refuse(format!("the {side} gripper holds it")));
            }
        }
        let mut s = lock(&self.scene);
        let p = *s
            .objects
            .get(object)
            .ok_or_else(|| TwinError::UnknownObject {
                object: object.to_string(),
            })?;
        if let Some((other, _)) = s
            .hands
            .iter()
            .find(|(n, h)| n.as_str() != hand && h.carrying.as_deref() == Some(object))
        {
            return Err(refuse(format!("hand '{other}' carries it")));
        }
        let h = s
            .hands
            .get_mut(hand)
            .ok_or_else(|| TwinError::UnknownHand {
                hand: hand.to_string(),
            })?;
        let d = dist(h.position, p);
        if d > self.grasp_radius {
            return Err(refuse(format!("it is {d:.3} m from the hand")));
        }
        if let Some(c) = &h.carrying {
            if c != object {
                return Err(refuse(format!("the hand already carries '{c}'")));
            }
        }
        h.carrying = Some(object.to_string());
        Ok(())
    }
    fn detach(&self, hand: &str) -> Result<Option<String>, TwinError> {
        let mut s = lock(&self.scene);
        let h = s
            .hands
            .get_mut(hand)
            .ok_or_else(|| TwinError::UnknownHand {
                hand: hand.to_string(),
            })?;
        Ok(h.carrying.take())
    }
    fn step(&self, dt: Duration) -> Result<(), TwinError> {
        self.clock.advance(dt);
        let secs = dt.as_secs_f64();
        // Grippers first (their probe locks the scene).
        let held: Vec<(String, Point)> = Side::BOTH
            .iter()
            .filter_map(|side| Some((self.held(*side)?, self.fingertip(*side)?)))
            .collect();
        let mut s = lock(&self.scene);
        let mut carried = Vec::new();
        for h in s.hands.values_mut() {
            let d = dist(h.position, h.target);
            let reach = h.speed * secs;
            if d <= reach || d == 0.0 {
                h.position = h.target;
            } else {
                for (p, t) in h.position.iter_mut().zip(h.target) {
                    *p += (t - *p) * reach / d;
                }
            }
            if let Some(c) = &h.carrying {
                carried.push((c.clone(), h.position));
            }
        }
        for (name, p) in held.into_iter().chain(carried) {
            s.objects.insert(name, p);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn twin() -> KinematicTwin {
        KinematicTwin::baxter(TwinConfig {
            objects: vec![
                ObjectSpec {
                    name: "cup".into(),
                    position: [0.0, 0.3, 0.04],
                },
                ObjectSpec {
                    name: "apple".into(),
                    position: [-0.05, 0.2, 0.04],
                },
            ],
            ..TwinConfig::default()
        })
        .expect("twin")
    }

    #[test]
    fn a_hand_moves_at_its_speed_and_carries_what_it_takes() {
        let t = twin();
        t.add_hand("human1", [0.0, 0.5, 0.04]).expect("hand");
        t.set_hand_target("human1", [0.0, 0.3, 0.04], 0.1)
            .expect("target");
        t.step(Duration::from_secs(1)).expect("step");
        let p = t.hand("human1").expect("hand").position;
        assert!((p[1] - 0.4).abs() < 1e-9, "{p:?}");
        assert!(matches!(
            t.attach("human1", "cup"),
            Err(TwinError::CannotAttach { .. })
        ));
        t.step(Duration::from_secs(2)).expect("step");
        assert_eq!(t.hand("human1").expect("hand").position, [0.0, 0.3, 0.04]);
        t.attach("human1", "cup").expect("attach");
        t.set_hand_target("human1", [0.1, 0.1, 0.04], 1.0)
            .expect("target");
        t.step(Duration::from_secs(1)).expect("step");
        assert_eq!(t.object("cup").expect("cup"), [0.1, 0.1, 0.04]);
        assert_eq!(t.detach("human1").expect("detach").as_deref(), Some("cup"));
        t.set_hand_target("human1", [0.0, 0.5, 0.04], 1.0)
            .expect("target");
        t.step(Duration::from_secs(1)).expect("step");
        assert_eq!(
            t.object("cup").expect("cup"),
            [0.1, 0.1, 0.04],
            "left where dropped"
        );
        assert_eq!(t.clock().now(), teamtree_hal::Time::from_millis(5000));
    }

    #[test]
    fn bad_input_is_refused_with_names() {
        let t = twin();
        assert_eq!(
            t.hand("nobody"),
            Err(TwinError::UnknownHand {
                hand: "nobody".into()
            })
        );
        t.add_hand("h", [0.0, 0.0, 0.0]).expect("hand");
        assert!(matches!(
            t.set_hand_target("h", [f64::NAN, 0.0, 0.0], 1.0),
            Err(TwinError::BadValue { .. })
        ));
        assert!(matches!(
            t.attach("h", "teapot"),
            Err(TwinError::UnknownObject { .. })
        ));
        let dup = KinematicTwin::baxter(TwinConfig {
            objects: vec![
                ObjectSpec {
                    name: "cup".into(),
                    position: [0.0; 3],
                };
                2
            ],
            ..TwinConfig::default()
        });
        assert!(matches!(dup, Err(TwinError::DuplicateObject { .. })));
    }

    #[test]
    fn the_gripper_closes_only_on_an_object_at_the_fingertips() {
        let t = twin();
        let tip = t.fingertip(Side::Left).expect("fk");
        let g = t.gripper(Side::Left);
        g.grip(30.0).expect("grip");
        t.step(Duration::from_millis(400)).expect("step");
        assert_eq!(
            g.state().expect("state").status,
            teamtree_hal::GripperStatus::Missed
        );
        g.open().expect("open");
        t.step(Duration::from_millis(400)).expect("step");
        // Put an object at the fingertips: it is gripped and then follows them.
        let t2 = KinematicTwin::baxter(TwinConfig {
            objects: vec![ObjectSpec {
                name: "cube".into(),
                position: tip,
            }],
            ..TwinConfig::default()
        })
        .expect("twin");
        t2.gripper(Side::Left).grip(30.0).expect("grip");
        t2.step(Duration::from_millis(400)).expect("step");
        assert_eq!(t2.held(Side::Left).as_deref(), Some("cube"));
        t2.add_hand("h", tip).expect("hand");
        assert!(matches!(
            t2.attach("h", "cube"),
            Err(TwinError::CannotAttach { .. })
        ));
    }
}

//! [`MujocoTwin`]: builds the world from a scene description and hands out its devices.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use mujoco_rs::prelude::MjModel;
use teamtree_hal::{Clock, SimClock, Time};
use teamtree_urdf::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use teamtree_urdf::RobotModel;

use crate::arm::MjArm;
use crate::camera::{CameraMode, MjCamera};
use crate::gripper::MjGripper;
use crate::mjcf::{self, ArmSpec};
use crate::scene::SceneSpec;
use crate::world::{lock, Shared, World};
use crate::MujocoError;

/// A pose in the world frame: position and unit quaternion (w, x, y, z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub position: [f64; 3],
    pub quaternion: [f64; 4],
}

/// The MuJoCo twin: physics world, its devices, and the simulated clock it drives.
pub struct MujocoTwin {
    world: Shared,
    scene: SceneSpec,
    arms: Vec<ArmSpec>,
    mjcf: String,
    clock: SimClock,
    arm_devices: Vec<Arc<MjArm>>,
    gripper_devices: Vec<Arc<MjGripper>>,
    cameras: Vec<Arc<MjCamera>>,
}

impl MujocoTwin {
    /// Baxter (the bundled URDF, both arms) in `scene`, cameras rendering.
    pub fn baxter(scene: SceneSpec) -> Result<MujocoTwin, MujocoError> {
        MujocoTwin::new(
            scene,
            &teamtree_urdf::baxter(),
            &teamtree_urdf::BAXTER_ARMS,
            CameraMode::Rendered,
        )
    }

    /// Any robot model; one arm (with a parallel gripper) per tip link in `tips`.
    pub fn new(
        scene: SceneSpec,
        robot: &RobotModel,
        tips: &[&str],
        camera_mode: CameraMode,
    ) -> Result<MujocoTwin, MujocoError> {
        let arms = mjcf::arms_of(robot, tips)?;
        let xml = mjcf::generate(&scene, robot, &arms)?;
        let mut model = MjModel::from_xml_string(&xml).map_err(|e| MujocoError::Load {
            reason: e.to_string(),
        })?;
        mjcf::fill_sheets(&mut model, &scene)?;
        let clock = SimClock::new();
        let limits = |j: &str| robot.joint(j).and_then(|jj| jj.limit.clone());
        let objects: Vec<String> = scene.objects.iter().map(|o| o.name.clone()).collect();
        let world = World::new(
            model,
            &arms,
            &limits,
            &objects,
            scene.hands.slots,
            &scene.arm_start,
            clock.clone(),
        )?;
        let world: Shared = Arc::new(Mutex::new(world));
        let (arm_devices, gripper_devices) = {
            let w = lock(&world);
            let a = w
                .arms
                .iter()
                .enumerate()
                .map(|(i, a)| {
                    Arc::new(MjArm {
                        world: world.clone(),
                        index: i,
                        name: a.name.clone(),
                        joints: a.joints.clone(),
                        limits: a.limits.clone(),
                        clock: clock.clone(),
                    })
                })
                .collect();
            let g = w
                .grippers
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    Arc::new(MjGripper {
                        world: world.clone(),
                        index: i,
                        name: g.name.clone(),
                        clock: clock.clone(),
                    })
                })
                .collect();
            (a, g)
        };
        let cameras = scene
            .cameras
            .iter()
            .map(|c| {
                let id = lock(&world)
                    .data
                    .model()
                    .name_to_id(mujoco_rs::prelude::MjtObjBase::mjOBJ_CAMERA, &c.name)
                    .ok_or_else(|| MujocoError::Unknown {
                        kind: "camera",
                        name: c.name.clone(),
                    })?;
                Ok(Arc::new(MjCamera::new(
                    world.clone(),
                    clock.clone(),
                    c.clone(),
                    id,
                    camera_mode,
                )))
            })
            .collect::<Result<Vec<_>, MujocoError>>()?;
        Ok(MujocoTwin {
            world,
            scene,
            arms,
            mjcf: xml,
            clock,
            arm_devices,
            gripper_devices,
            cameras,
        })
    }

    /// The generated MJCF (for inspection or loading elsewhere).
    pub fn mjcf(&self) -> &str {
        &self.mjcf
    }

    pub fn scene(&self) -> &SceneSpec {
        &self.scene
    }

    pub fn arm_names(&self) -> Vec<String> {
        self.arms.iter().map(|a| a.name.clone()).collect()
    }

    /// The simulated clock; it moves only when the twin steps.
    pub fn clock(&self) -> SimClock {
        self.clock.clone()
    }

    pub fn now(&self) -> Time {
        self.clock.now()
    }

    /// The physics timestep.
    pub fn timestep(&self) -> Duration {
        Duration::from_secs_f64(lock(&self.world).dt)
    }

    pub fn arm(&self, name: &str) -> Result<Arc<MjArm>, MujocoError> {
        self.arm_devices
            .iter()
            .find(|a| a.name == name)
            .cloned()
            .ok_or_else(|| MujocoError::Unknown {
                kind: "arm",
                name: name.into(),
            })
    }

    /// The gripper of arm `name`.
    pub fn gripper(&self, name: &str) -> Result<Arc<MjGripper>, MujocoError> {
        self.gripper_devices
            .iter()
            .find(|g| g.name == name)
            .cloned()
            .ok_or_else(|| MujocoError::Unknown {
                kind: "gripper",
                name: name.into(),
            })
    }

    /// The index of arm `name`; panics if there is none (see the `Twin` impl).
    pub(crate) fn arm_index(&self, name: &str) -> usize {
        match self.arm_devices.iter().position(|a| a.name == name) {
            Some(i) => i,
            None => panic!(
                "the MuJoCo twin has no arm '{name}' (arms: {:?})",
                self.arm_names()
            ),
        }
    }

    pub(crate) fn arm_device(&self, i: usize) -> Arc<MjArm> {
        self.arm_devices[i].clone()
    }

    pub(crate) fn gripper_device(&self, i: usize) -> Arc<MjGripper> {
        self.gripper_devices[i].clone()
    }

    /// Camera `name` of the scene.
    pub fn camera(&self, name: &str) -> Result<Arc<MjCamera>, MujocoError> {
        self.cameras
            .iter()
            .find(|c| c.spec.name == name)
            .cloned()
            .ok_or_else(|| MujocoError::Unknown {
                kind: "camera",
                name: name.into(),
            })
    }

    /// One physics step (controllers, then MuJoCo), advancing the clock by the timestep.
    pub fn step(&self) {
        lock(&self.world).step();
    }

    /// Step for `d` of simulated time. Time that is not a whole number of timesteps is
    /// carried over to the next call, so many short calls add up exactly (the clock moves in
    /// whole timesteps). Returns the steps taken.
    pub fn advance(&self, d: Duration) -> u64 {
        let mut w = lock(&self.world);
        w.debt += d.as_secs_f64();
        let n = ((w.debt + 1e-9) / w.dt).floor().max(0.0) as u64;
        w.debt = (w.debt - n as f64 * w.dt).max(0.0);
        for _ in 0..n {
            w.step();
        }
        n
    }

    /// Physics steps taken since the start.
    pub fn steps(&self) -> u64 {
        lock(&self.world).steps
    }

    pub fn object_names(&self) -> Vec<String> {
        self.scene.objects.iter().map(|o| o.name.clone()).collect()
    }

    fn object_index(&self, w: &World, name: &str) -> Result<usize, MujocoError> {
        w.objects
            .iter()
            .position(|o| o.name == name)
            .ok_or_else(|| MujocoError::Unknown {
                kind: "object",
                name: name.into(),
            })
    }

    /// Where an object is now (world frame).
    pub fn object_pose(&self, name: &str) -> Result<Pose, MujocoError> {
        let w = lock(&self.world);
        let o = self.object_index(&w, name)?;
        let (p, q) = w.body_pose(w.objects[o].body);
        let c = q.coords;
        Ok(Pose {
            position: p,
            quaternion: [c[3], c[0], c[1], c[2]],
        })
    }

    /// Where an object's reference point ([`crate::ObjectSpec::reference`]) is now, world
    /// frame: the body's pose applied to the offset, so it follows the object as it moves
    /// and turns.
    pub fn object_point(&self, name: &str) -> Result<[f64; 3], MujocoError> {
        let pose = self.object_pose(name)?;
        let offset = self
            .scene
            .objects
            .iter()
            .find(|o| o.name == name)
            .map(|o| o.reference)
            .unwrap_or([0.0; 3]);
        let [w, x, y, z] = pose.quaternion;
        let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        let p = Vector3::from(pose.position) + q * Vector3::from(offset);
        Ok([p.x, p.y, p.z])
    }

    /// Where a body of the robot (a link name) is now, world frame.
    pub fn link_position(&self, link: &str) -> Result<[f64; 3], MujocoError> {
        Ok(self.link_pose(link)?.position)
    }

    /// The pose of a body (a robot link, an object, the hand, the table), world frame.
    pub fn link_pose(&self, link: &str) -> Result<Pose, MujocoError> {
        let w = lock(&self.world);
        let id = w
            .data
            .model()
            .name_to_id(mujoco_rs::prelude::MjtObjBase::mjOBJ_BODY, link)
            .ok_or_else(|| MujocoError::Unknown {
                kind: "link",
                name: link.into(),
            })?;
        let (p, q) = w.body_pose(id);
        let c = q.coords;
        Ok(Pose {
            position: p,
            quaternion: [c[3], c[0], c[1], c[2]],
        })
    }

    /// Put a simulated person's hand named `name` at `at` (world frame), from the scene's
    /// parked hand slots.
    pub fn add_hand(&self, name: &str, at: [f64; 3]) -> Result<(), MujocoError> {
        finite_point("add_hand position", at)?;
        lock(&self.world).add_hand(name, at).map(|_| ())
    }

    /// The names of the hands in the scene.
    pub fn hand_names(&self) -> Vec<String> {
        lock(&self.world)
            .hands
            .iter()
            .filter_map(|h| h.name.clone())
            .collect()
    }

    /// Where hand `name` is now (world frame).
    pub fn hand_position(&self, name: &str) -> Result<[f64; 3], MujocoError> {
        let w = lock(&self.world);
        let k = w.hand_slot(name)?;
        Ok(w.hand_position(k))
    }

    /// Where hand `name` is heading and how fast (m/s).
    pub fn hand_target(&self, name: &str) -> Result<([f64; 3], f64), MujocoError> {
        let w = lock(&self.world);
        let k = w.hand_slot(name)?;
        Ok((w.hands[k].target, w.hands[k].speed))
    }

    /// Send hand `name` to `p` (world frame) at `speed` m/s: in a straight line, or lifting
    /// what it carries over the table on the way ([`crate::HAND_CARRY_LIFT`]).
    pub fn set_hand_target(&self, name: &str, p: [f64; 3], speed: f64) -> Result<(), MujocoError> {
        finite_point("hand target", p)?;
        if !(speed.is_finite() && speed > 0.0) {
            return Err(MujocoError::BadScene {
                field: format!("hand '{name}' speed"),
                reason: format!("{speed} is not a positive speed"),
            });
        }
        let mut w = lock(&self.world);
        let k = w.hand_slot(name)?;
        w.set_hand_target(k, p, speed);
        Ok(())
    }

    /// Hand `name` takes `object` (a weld) if it is within `reach` metres of it.
    pub fn hand_grab(&self, name: &str, object: &str, reach: f64) -> Result<(), MujocoError> {
        let mut w = lock(&self.world);
        let k = w.hand_slot(name)?;
        let o = self.object_index(&w, object)?;
        w.hand_grab(k, o, reach)
    }

    /// Hand `name` lets go of what it carries (which then falls under gravity); returns it.
    pub fn hand_release(&self, name: &str) -> Result<Option<String>, MujocoError> {
        let mut w = lock(&self.world);
        let k = w.hand_slot(name)?;
        Ok(w.hand_release(k).map(|o| w.objects[o].name.clone()))
    }

    /// What hand `name` carries.
    pub fn hand_carrying(&self, name: &str) -> Result<Option<String>, MujocoError> {
        let w = lock(&self.world);
        let k = w.hand_slot(name)?;
        Ok(w.hands[k].carrying.map(|o| w.objects[o].name.clone()))
    }

    /// Fault injection: gripper `name` drops what it holds. Returns the object dropped.
    pub fn drop_object(&self, gripper: &str) -> Result<Option<String>, MujocoError> {
        let mut w = lock(&self.world);
        let g = w
            .grippers
            .iter()
            .position(|g| g.name == gripper)
            .ok_or_else(|| MujocoError::Unknown {
                kind: "gripper",
                name: gripper.into(),
            })?;
        Ok(w.drop_object(g))
    }

    /// The pairs of geoms in contact now, by name (unnamed geoms as `geom<id>`).
    pub fn contacts(&self) -> Vec<(String, String)> {
        let w = lock(&self.world);
        let m = w.data.model();
        let name = |g: i32| {
            usize::try_from(g)
                .ok()
                .and_then(|g| m.id_to_name(mujoco_rs::prelude::MjtObjBase::mjOBJ_GEOM, g))
                .map(str::to_string)
                .unwrap_or_else(|| format!("geom{g}"))
        };
        w.data
            .contact()
            .iter()
            .map(|c| (name(c.geom[0]), name(c.geom[1])))
            .collect()
    }
}

fn finite_point(what: &str, p: [f64; 3]) -> Result<(), MujocoError> {
    if p.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(MujocoError::BadScene {
            field: what.into(),
            reason: format!("non-finite position {p:?}"),
        })
    }
}

//! The physics world shared by every device of the twin: MuJoCo's model and data, and the
//! controllers that run once per physics step (trajectory tracking, gripper closing and weld
//! engagement, the hand's motion), advancing a [`SimClock`] by the timestep.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use mujoco_rs::prelude::*;
use teamtree_hal::{GripperStatus, HalError, JointLimit, JointTrajectory, MotionStatus, SimClock};
use teamtree_urdf::nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::mjcf::{names, ArmSpec, FINGER_TRAVEL};
use crate::MujocoError;

pub(crate) type Data = MjData<Box<MjModel>>;
pub(crate) type Shared = Arc<Mutex<World>>;

pub(crate) fn lock(w: &Shared) -> MutexGuard<'_, World> {
    w.lock().unwrap_or_else(|p| p.into_inner())
}

/// A trajectory finishes when every joint is this close (rad) to its last point...
pub const ARM_TOLERANCE: f64 = 0.01;
/// ...and moves slower than this (rad/s): the arm has come to rest there, not swinging
/// through it...
pub const ARM_SETTLE_SPEED: f64 = 0.05;
/// ...and fails if that has not happened this long (s) after its last point's time.
pub const ARM_SETTLE_TIMEOUT: f64 = 2.0;
/// How high (m) a person's hand lifts what it carries above the higher end of the move.
pub const HAND_CARRY_LIFT: f64 = 0.08;
/// Half the interval (s) over which the trajectory's velocity is estimated for the servo
/// lead (its points come at 100 Hz and are joined linearly).
const VELOCITY_STEP: f64 = 0.005;
/// A gripper command gives up waiting for the fingers to stop after this long (s).
pub const GRIPPER_TIMEOUT: f64 = 1.5;

struct ArmMotion {
    id: u64,
    /// Columns reordered to the arm's joint order.
    times: Vec<f64>,
    points: Vec<Vec<f64>>,
    start_q: Vec<f64>,
    start: f64,
}

pub(crate) struct ArmCtl {
    pub name: String,
    pub joints: Vec<String>,
    pub limits: Vec<JointLimit>,
    qadr: Vec<usize>,
    dadr: Vec<usize>,
    act: Vec<usize>,
    /// Per joint, how far (s) the servo target leads the trajectory along its velocity:
    /// kv / kp of the position actuator. A position servo with damping kv pulls back by
    /// kv x velocity while it moves, so without the lead it trails a moving reference by
    /// that much (1 cm at the gripper for these gains and speeds, enough to sweep an open
    /// finger into the object it descends onto).
    lead: Vec<f64>,
    motion: Option<ArmMotion>,
    hold: Vec<f64>,
}

#[derive(Clone, Copy, PartialEq)]
enum GripCmd {
    Open,
    Close { force: f64 },
}

pub(crate) struct GripCtl {
    pub name: String,
    body: usize,
    pads: [usize; 2],
    qadr: [usize; 2],
    dadr: [usize; 2],
    act: [usize; 2],
    /// Weld id per object index.
    welds: Vec<usize>,
    cmd: GripCmd,
    since: f64,
    motion: Option<u64>,
    pub status: GripperStatus,
    pub held: Option<usize>,
}

pub(crate) struct ObjCtl {
    pub name: String,
    pub body: usize,
    geom: usize,
    /// Weld id per hand slot.
    hand_welds: Vec<usize>,
}

pub(crate) struct HandCtl {
    /// The name `add_hand` gave it; `None` while parked.
    pub name: Option<String>,
    body: usize,
    mocap: usize,
    pub target: [f64; 3],
    /// The corners of the way to `target` still ahead, in order (the last is `target`).
    /// Empty hands go straight; a hand carrying an object lifts it over the table first
    /// (see [`World::set_hand_target`]).
    path: Vec<[f64; 3]>,
    /// Metres per second along the path.
    pub speed: f64,
    pub carrying: Option<usize>,
}

pub(crate) struct World {
    pub data: Data,
    pub dt: f64,
    pub clock: SimClock,
    pub arms: Vec<ArmCtl>,
    pub grippers: Vec<GripCtl>,
    pub objects: Vec<ObjCtl>,
    pub hands: Vec<HandCtl>,
    statuses: HashMap<u64, MotionStatus>,
    next_id: u64,
    pub steps: u64,
    /// Simulated time asked for by `advance` but not yet stepped (less than one timestep).
    pub debt: f64,
}

fn id(m: &MjModel, kind: MjtObjBase, what: &'static str, name: &str) -> Result<usize, MujocoError> {
    m.name_to_id(kind, name)
        .ok_or_else(|| MujocoError::Unknown {
            kind: what,
            name: name.to_string(),
        })
}

impl World {
    pub fn new(
        model: MjModel,
        arms: &[ArmSpec],
        limits: &dyn Fn(&str) -> Option<JointLimit>,
        objects: &[String],
        hand_slots: usize,
        arm_start: &[(String, Vec<f64>)],
        clock: SimClock,
    ) -> Result<World, MujocoError> {
        let m = &model;
        let dt = m.opt().timestep;
        let mut arm_ctls = Vec::new();
        let mut grippers = Vec::new();
        let mut objs = Vec::new();
        for o in objects {
            let body = id(m, MjtObjBase::mjOBJ_BODY, "body", o)?;
            objs.push(ObjCtl {
                name: o.clone(),
                body,
                geom: id(m, MjtObjBase::mjOBJ_GEOM, "geom", &format!("{o}_geom"))?,
                hand_welds: (0..hand_slots)
                    .map(|k| {
                        id(
                            m,
                            MjtObjBase::mjOBJ_EQUALITY,
                            "weld",
                            &names::hand_weld(k, o),
                        )
                    })
                    .collect::<Result<Vec<_>, _>>()?,
            });
        }
        for a in arms {
            let mut qadr = Vec::new();
            let mut dadr = Vec::new();
            let mut act = Vec::new();
            let mut lims = Vec::new();
            for j in &a.joints {
                let jid = id(m, MjtObjBase::mjOBJ_JOINT, "joint", j)?;
                qadr.push(m.jnt_qposadr()[jid] as usize);
                dadr.push(m.jnt_dofadr()[jid] as usize);
                act.push(id(m, MjtObjBase::mjOBJ_ACTUATOR, "actuator", j)?);
                lims.push(limits(j).unwrap_or(JointLimit {
                    name: j.clone(),
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                    velocity: 0.0,
                    effort: 0.0,
                }));
            }
            let lead = act
                .iter()
                .map(|&k| {
                    let kp = -m.actuator_biasprm()[k][1];
                    let kv = -m.actuator_biasprm()[k][2];
                    if kp > 0.0 {
                        kv / kp
                    } else {
                        0.0
                    }
                })
                .collect();
            arm_ctls.push(ArmCtl {
                name: a.name.clone(),
                joints: a.joints.clone(),
                limits: lims,
                lead,
                hold: vec![0.0; qadr.len()],
                qadr,
                dadr,
                act,
                motion: None,
            });
            let finger = |side: char| -> Result<(usize, usize, usize, usize), MujocoError> {
                let jn = names::finger_joint(&a.name, side);
                let jid = id(m, MjtObjBase::mjOBJ_JOINT, "joint", &jn)?;
                Ok((
                    id(
                        m,
                        MjtObjBase::mjOBJ_GEOM,
                        "geom",
                        &format!("{}_pad", names::finger(&a.name, side)),
                    )?,
                    m.jnt_qposadr()[jid] as usize,
                    m.jnt_dofadr()[jid] as usize,
                    id(m, MjtObjBase::mjOBJ_ACTUATOR, "actuator", &jn)?,
                ))
            };
            let (gl, ql, dl, al) = finger('l')?;
            let (gr, qr, dr, ar) = finger('r')?;
            let welds = objects
                .iter()
                .map(|o| {
                    id(
                        m,
                        MjtObjBase::mjOBJ_EQUALITY,
                        "weld",
                        &names::grip_weld(&a.name, o),
                    )
                })
                .collect::<Result<Vec<_>, _>>()?;
            grippers.push(GripCtl {
                name: a.name.clone(),
                body: id(m, MjtObjBase::mjOBJ_BODY, "body", &a.gripper_link)?,
                pads: [gl, gr],
                qadr: [ql, qr],
                dadr: [dl, dr],
                act: [al, ar],
                welds,
                cmd: GripCmd::Open,
                since: 0.0,
                motion: None,
                status: GripperStatus::Open,
                held: None,
            });
        }
        let mut hands = Vec::new();
        for k in 0..hand_slots {
            let body = id(m, MjtObjBase::mjOBJ_BODY, "body", &names::hand(k))?;
            let mocap = usize::try_from(m.body_mocapid()[body]).map_err(|_| MujocoError::Load {
                reason: format!("body '{}' is not a mocap body", names::hand(k)),
            })?;
            hands.push(HandCtl {
                name: None,
                body,
                mocap,
                target: crate::mjcf::hand_parking(k),
                path: Vec::new(),
                speed: 0.5,
                carrying: None,
            });
        }
        let mut data = MjData::new(Box::new(model));
        // Start with the fingers open, servos holding the initial pose.
        for g in &grippers {
            for k in 0..2 {
                data.qpos_mut()[g.qadr[k]] = FINGER_TRAVEL;
                data.ctrl_mut()[g.act[k]] = FINGER_TRAVEL;
            }
        }
        for a in &mut arm_ctls {
            if let Some((_, q)) = arm_start.iter().find(|(n, _)| *n == a.name) {
                if q.len() != a.qadr.len() {
                    return Err(MujocoError::BadScene {
                        field: format!("arm_start.{}", a.name),
                        reason: format!("{} positions for {} joints", q.len(), a.qadr.len()),
                    });
                }
                for (k, &i) in a.qadr.iter().enumerate() {
                    data.qpos_mut()[i] = q[k];
                }
            }
            for (k, &i) in a.qadr.iter().enumerate() {
                a.hold[k] = data.qpos()[i];
                data.ctrl_mut()[a.act[k]] = a.hold[k];
            }
        }
        data.forward();
        Ok(World {
            data,
            dt,
            clock,
            arms: arm_ctls,
            grippers,
            objects: objs,
            hands,
            statuses: HashMap::new(),
            next_id: 1,
            steps: 0,
            debt: 0.0,
        })
    }

    pub fn time(&self) -> f64 {
        self.data.time()
    }

    fn new_motion(&mut self) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        self.statuses.insert(id, MotionStatus::Running);
        id
    }

    fn finish(&mut self, id: u64, status: MotionStatus) {
        if let Some(s) = self.statuses.get_mut(&id) {
            if *s == MotionStatus::Running {
                *s = status;
            }
        }
    }

    pub fn status(&self, id: u64) -> MotionStatus {
        self.statuses
            .get(&id)
            .cloned()
            .unwrap_or(MotionStatus::Failed(HalError::Device {
                device: "mujoco".into(),
                reason: format!("unknown motion {id}"),
            }))
    }

    /// Cancel a motion if it is still running; arms hold where they are.
    pub fn cancel(&mut self, id: u64) {
        if self.status(id) != MotionStatus::Running {
            return;
        }
        for a in 0..self.arms.len() {
            if self.arms[a].motion.as_ref().map(|m| m.id) == Some(id) {
                self.hold_here(a);
            }
        }
        for g in &mut self.grippers {
            if g.motion == Some(id) {
                g.motion = None;
            }
        }
        self.finish(id, MotionStatus::Cancelled);
    }

    pub fn arm_q(&self, a: usize) -> Vec<f64> {
        self.arms[a]
            .qadr
            .iter()
            .map(|&i| self.data.qpos()[i])
            .collect()
    }

    pub fn arm_qd(&self, a: usize) -> Vec<f64> {
        self.arms[a]
            .dadr
            .iter()
            .map(|&i| self.data.qvel()[i])
            .collect()
    }

    pub fn arm_effort(&self, a: usize) -> Vec<f64> {
        self.arms[a]
            .dadr
            .iter()
            .map(|&i| self.data.qfrc_actuator()[i])
            .collect()
    }

    /// Stop arm `a` where it is (cancelling its motion).
    pub fn hold_here(&mut self, a: usize) {
        let q = self.arm_q(a);
        if let Some(m) = self.arms[a].motion.take() {
            self.finish(m.id, MotionStatus::Cancelled);
        }
        self.arms[a].hold = q;
    }

    /// Start a trajectory on arm `a` (already validated and limit-checked by the caller).
    pub fn start_trajectory(&mut self, a: usize, t: &JointTrajectory) -> Result<u64, HalError> {
        let arm = &self.arms[a];
        let mut cols = Vec::with_capacity(arm.joints.len());
        for j in &arm.joints {
            match t.joint_names.iter().position(|n| n == j) {
                Some(c) => cols.push(c),
                None => {
                    return Err(HalError::JointMismatch {
                        device: arm.name.clone(),
                        expected: arm.joints.clone(),
                        got: t.joint_names.clone(),
                    })
                }
            }
        }
        if t.joint_names.len() != cols.len() {
            return Err(HalError::JointMismatch {
                device: arm.name.clone(),
                expected: arm.joints.clone(),
                got: t.joint_names.clone(),
            });
        }
        let points = t
            .points
            .iter()
            .map(|p| cols.iter().map(|&c| p.positions[c]).collect())
            .collect();
        let times = t
            .points
            .iter()
            .map(|p| p.time_from_start.as_secs_f64())
            .collect();
        let start_q = self.arm_q(a);
        if let Some(old) = self.arms[a].motion.take() {
            self.finish(old.id, MotionStatus::Cancelled);
        }
        let id = self.new_motion();
        let start = self.time();
        self.arms[a].motion = Some(ArmMotion {
            id,
            times,
            points,
            start_q,
            start,
        });
        Ok(id)
    }

    pub fn grip(&mut self, g: usize, force: f64) -> u64 {
        self.gripper_command(g, GripCmd::Close { force })
    }

    pub fn open(&mut self, g: usize) -> u64 {
        self.release(g);
        self.gripper_command(g, GripCmd::Open)
    }

    fn gripper_command(&mut self, g: usize, cmd: GripCmd) -> u64 {
        if let Some(old) = self.grippers[g].motion.take() {
            self.finish(old, MotionStatus::Cancelled);
        }
        let id = self.new_motion();
        let now = self.time();
        if let GripCmd::Close { force } = cmd {
            let f = force.clamp(1.0, 100.0);
            let acts = self.grippers[g].act;
            // SAFETY: only the values of the actuator force range change, no size or index.
            let model = unsafe { self.data.model_mut() };
            for k in acts {
                model.actuator_forcerange_mut()[k] = [-f, f];
            }
        }
        let gc = &mut self.grippers[g];
        gc.cmd = cmd;
        gc.since = now;
        gc.motion = Some(id);
        gc.status = GripperStatus::Moving;
        id
    }

    /// Let go of whatever gripper `g` holds (the weld turns off).
    pub fn release(&mut self, g: usize) {
        if let Some(o) = self.grippers[g].held.take() {
            let w = self.grippers[g].welds[o];
            self.data.eq_active_mut()[w] = false;
        }
    }

    /// Fault injection: the object slips out. The weld turns off, the fingers spring open so
    /// the object falls, and the gripper reports `Missed` (it was told to grip and holds
    /// nothing). Returns the object dropped, if any.
    pub fn drop_object(&mut self, g: usize) -> Option<String> {
        let held = self.grippers[g].held?;
        self.release(g);
        let gc = &mut self.grippers[g];
        gc.status = GripperStatus::Missed;
        gc.cmd = GripCmd::Open;
        gc.since = f64::NEG_INFINITY;
        if let Some(m) = gc.motion.take() {
            self.finish(m, MotionStatus::Succeeded);
        }
        Some(self.objects[held].name.clone())
    }

    pub fn gripper_opening(&self, g: usize) -> f64 {
        let gc = &self.grippers[g];
        let q = (self.data.qpos()[gc.qadr[0]] + self.data.qpos()[gc.qadr[1]]) / 2.0;
        (q / FINGER_TRAVEL).clamp(0.0, 1.0)
    }

    pub fn gripper_force(&self, g: usize) -> f64 {
        let gc = &self.grippers[g];
        gc.act
            .iter()
            .map(|&a| self.data.actuator_force()[a].abs())
            .fold(0.0, f64::max)
    }

    /// Objects whose geom touches both finger pads of gripper `g` (or is within 1 mm).
    fn between_fingers(&self, g: usize) -> Option<usize> {
        let gc = &self.grippers[g];
        let mut touch = vec![[false; 2]; self.objects.len()];
        for c in self.data.contact() {
            if c.dist > 0.001 {
                continue;
            }
            for (a, b) in [(c.geom[0], c.geom[1]), (c.geom[1], c.geom[0])] {
                let (Ok(a), Ok(b)) = (usize::try_from(a), usize::try_from(b)) else {
                    continue;
                };
                let Some(side) = gc.pads.iter().position(|&p| p == a) else {
                    continue;
                };
                if let Some(o) = self.objects.iter().position(|o| o.geom == b) {
                    touch[o][side] = true;
                }
            }
        }
        touch.iter().position(|t| t[0] && t[1])
    }

    pub fn body_pose(&self, body: usize) -> ([f64; 3], UnitQuaternion<f64>) {
        let p = self.data.xpos()[body];
        let q = self.data.xquat()[body];
        (
            p,
            UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
        )
    }

    /// Turn weld `w` on, holding body2 where it is now relative to body1.
    fn engage_weld(&mut self, w: usize, body1: usize, body2: usize) {
        let (p1, q1) = self.body_pose(body1);
        let (p2, q2) = self.body_pose(body2);
        let rel_p = q1.inverse() * (Vector3::from(p2) - Vector3::from(p1));
        let rel_q = q1.inverse() * q2;
        let c = rel_q.coords;
        // SAFETY: writes values of one weld's data (anchor, relative pose, torque scale);
        // no size, index or address changes.
        let eq = unsafe { self.data.model_mut().eq_data_mut() };
        let d = &mut eq[w];
        d[0..3].copy_from_slice(&[0.0, 0.0, 0.0]);
        d[3..6].copy_from_slice(&[rel_p.x, rel_p.y, rel_p.z]);
        d[6..10].copy_from_slice(&[c[3], c[0], c[1], c[2]]);
        d[10] = 1.0;
        self.data.eq_active_mut()[w] = true;
    }

    /// The hand slot named `name`.
    pub fn hand_slot(&self, name: &str) -> Result<usize, MujocoError> {
        self.hands
            .iter()
            .position(|h| h.name.as_deref() == Some(name))
            .ok_or_else(|| MujocoError::Unknown {
                kind: "hand",
                name: name.into(),
            })
    }

    /// Name a parked hand slot and put it at `at` (world frame), at rest.
    pub fn add_hand(&mut self, name: &str, at: [f64; 3]) -> Result<usize, MujocoError> {
        if self.hand_slot(name).is_ok() {
            return Err(MujocoError::BadScene {
                field: format!("add_hand({name})"),
                reason: "a hand of that name is already in the scene".into(),
            });
        }
        let slots = self.hands.len();
        let k = self
            .hands
            .iter()
            .position(|h| h.name.is_none())
            .ok_or_else(|| MujocoError::BadScene {
                field: format!("add_hand({name})"),
                reason: format!(
                    "all {slots} hand slots of the scene are taken (SceneSpec.hands.slots)"
                ),
            })?;
        let h = &mut self.hands[k];
        h.name = Some(name.to_string());
        h.target = at;
        h.path.clear();
        let m = h.mocap;
        self.data.mocap_pos_mut()[m] = at;
        self.data.forward();
        Ok(k)
    }

    /// Send hand `k` to `target` (world frame) at `speed`. An empty hand goes straight
    /// there (it touches nothing). A hand carrying an object lifts it [`HAND_CARRY_LIFT`]
    /// above the higher of its two ends, moves across and sets it down, as a person carries
    /// something over the things on a table rather than through them.
    pub fn set_hand_target(&mut self, k: usize, target: [f64; 3], speed: f64) {
        let cur = self.hand_position(k);
        let h = &mut self.hands[k];
        h.target = target;
        h.speed = speed;
        h.path = if h.carrying.is_some() {
            let top = cur[2].max(target[2]) + HAND_CARRY_LIFT;
            vec![[cur[0], cur[1], top], [target[0], target[1], top], target]
        } else {
            vec![target]
        };
    }

    pub fn hand_position(&self, k: usize) -> [f64; 3] {
        self.data.mocap_pos()[self.hands[k].mocap]
    }

    /// Hand `k` takes `object` (a weld to the hand) if it is within `reach` of it and no
    /// gripper or other hand holds it.
    pub fn hand_grab(&mut self, k: usize, object: usize, reach: f64) -> Result<(), MujocoError> {
        let hb = self.hands[k].body;
        let what = || {
            format!(
                "hand_grab({}, {})",
                self.hands[k].name.clone().unwrap_or_default(),
                self.objects[object].name
            )
        };
        if self.grippers.iter().any(|g| g.held == Some(object))
            || self
                .hands
                .iter()
                .enumerate()
                .any(|(j, h)| j != k && h.carrying == Some(object))
        {
            return Err(MujocoError::BadScene {
                field: what(),
                reason: "the object is held by a gripper or another hand".into(),
            });
        }
        let hp = self.hand_position(k);
        let (op, _) = self.body_pose(self.objects[object].body);
        let d = (Vector3::from(hp) - Vector3::from(op)).norm();
        if d > reach {
            return Err(MujocoError::BadScene {
                field: what(),
                reason: format!("the hand is {d:.3} m from the object, more than {reach} m"),
            });
        }
        self.hand_release(k);
        let w = self.objects[object].hand_welds[k];
        self.engage_weld(w, hb, self.objects[object].body);
        self.hands[k].carrying = Some(object);
        Ok(())
    }

    /// Hand `k` lets go; returns the object index it carried.
    pub fn hand_release(&mut self, k: usize) -> Option<usize> {
        let o = self.hands[k].carrying.take()?;
        let w = self.objects[o].hand_welds[k];
        self.data.eq_active_mut()[w] = false;
        Some(o)
    }

    /// One physics step with every controller.
    pub fn step(&mut self) {
        let t = self.time();
        for a in 0..self.arms.len() {
            self.control_arm(a, t);
        }
        for g in 0..self.grippers.len() {
            self.control_gripper(g, t);
        }
        for k in 0..self.hands.len() {
            let h = &mut self.hands[k];
            let mut cur = Vector3::from(self.data.mocap_pos()[h.mocap]);
            // Move `speed x dt` along the path, turning its corners within the step.
            let mut budget = h.speed * self.dt;
            while budget > 0.0 {
                let Some(&corner) = h.path.first() else {
                    break;
                };
                let d = Vector3::from(corner) - cur;
                if d.norm() > budget {
                    cur += d.normalize() * budget;
                    break;
                }
                budget -= d.norm();
                cur = Vector3::from(corner);
                h.path.remove(0);
            }
            let m = h.mocap;
            self.data.mocap_pos_mut()[m] = [cur.x, cur.y, cur.z];
        }
        self.data.step();
        self.steps += 1;
        self.clock.advance(Duration::from_secs_f64(self.dt));
    }

    /// "geom touches object" for every contact of a non-object geom that does not belong to
    /// the table or the floor with an object: what an arm that cannot reach its goal is
    /// pushing on.
    fn object_contacts(&self) -> Vec<String> {
        let m = self.data.model();
        let name = |g: i32| {
            usize::try_from(g)
                .ok()
                .and_then(|g| m.id_to_name(MjtObjBase::mjOBJ_GEOM, g))
                .unwrap_or("?")
                .to_string()
        };
        let mut out = Vec::new();
        for c in self.data.contact() {
            for (a, b) in [(c.geom[0], c.geom[1]), (c.geom[1], c.geom[0])] {
                let is_object = |g: i32| self.objects.iter().any(|o| o.geom as i32 == g);
                if let Some(o) = self.objects.iter().find(|o| o.geom as i32 == b) {
                    let other = name(a);
                    if !is_object(a) && !other.starts_with("table") && other != "floor" {
                        out.push(format!("{other} touches the {}", o.name));
                    }
                }
            }
        }
        out.sort();
        out.dedup();
        out
    }

    fn control_arm(&mut self, a: usize, t: f64) {
        let q = self.arm_q(a);
        // Only for the message of a motion that is about to fail.
        let overdue = self.arms[a].motion.as_ref().is_some_and(|m| {
            t - m.start > m.times.last().copied().unwrap_or(0.0) + ARM_SETTLE_TIMEOUT
        });
        let pushing = if overdue {
            self.object_contacts()
        } else {
            Vec::new()
        };
        let speed = self.arm_qd(a).iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let arm = &mut self.arms[a];
        let mut done: Option<(u64, MotionStatus)> = None;
        let mut velocity = vec![0.0; q.len()];
        let target = match &arm.motion {
            None => arm.hold.clone(),
            Some(m) => {
                let s = t - m.start;
                let last = m.times.last().copied().unwrap_or(0.0);
                let goal = sample(&m.times, &m.points, &m.start_q, s);
                if s < last {
                    let h = VELOCITY_STEP;
                    let ahead = sample(&m.times, &m.points, &m.start_q, s + h);
                    let behind = sample(&m.times, &m.points, &m.start_q, (s - h).max(0.0));
                    let span = s + h - (s - h).max(0.0);
                    for (k, v) in velocity.iter_mut().enumerate() {
                        *v = (ahead[k] - behind[k]) / span;
                    }
                }
                if s >= last {
                    let (worst, err) = goal
                        .iter()
                        .zip(&q)
                        .map(|(g, q)| (g - q).abs())
                        .enumerate()
                        .fold((0, 0.0), |b, (k, e)| if e > b.1 { (k, e) } else { b });
                    if err <= ARM_TOLERANCE && speed <= ARM_SETTLE_SPEED {
                        done = Some((m.id, MotionStatus::Succeeded));
                    } else if s > last + ARM_SETTLE_TIMEOUT {
                        done = Some((
                            m.id,
                            MotionStatus::Failed(HalError::Device {
                                device: arm.name.clone(),
                                reason: format!(
                                    "did not reach the trajectory's end within {ARM_TOLERANCE} rad \
                                     {ARM_SETTLE_TIMEOUT} s after it (joint '{}' off by \
                                     {err:.4} rad, at {:.4} for {:.4}; fastest joint \
                                     {speed:.3} rad/s{})",
                                    arm.joints[worst],
                                    q[worst],
                                    goal[worst],
                                    if pushing.is_empty() {
                                        String::new()
                                    } else {
                                        format!("; {}", pushing.join(", "))
                                    }
                                ),
                            }),
                        ));
                    }
                }
                goal
            }
        };
        if let Some((id, status)) = done {
            arm.motion = None;
            arm.hold = target.clone();
            self.finish(id, status);
        }
        let arm = &self.arms[a];
        let acts = arm.act.clone();
        let command: Vec<f64> = (0..acts.len())
            .map(|k| target[k] + arm.lead[k] * velocity[k])
            .collect();
        let ctrl = self.data.ctrl_mut();
        for (k, &i) in acts.iter().enumerate() {
            ctrl[i] = command[k];
        }
    }

    fn control_gripper(&mut self, g: usize, t: f64) {
        let gc = &self.grippers[g];
        let goal = match gc.cmd {
            GripCmd::Open => FINGER_TRAVEL,
            GripCmd::Close { .. } => 0.0,
        };
        let acts = gc.act;
        for k in acts {
            self.data.ctrl_mut()[k] = goal;
        }
        let gc = &self.grippers[g];
        if gc.status != GripperStatus::Moving {
            return;
        }
        let elapsed = t - gc.since;
        let speed = gc
            .dadr
            .iter()
            .map(|&d| self.data.qvel()[d].abs())
            .fold(0.0, f64::max);
        let stopped = elapsed > 0.05 && speed < 0.002;
        let timeout = elapsed > GRIPPER_TIMEOUT;
        let opening = self.gripper_opening(g);
        let (status, held) = match gc.cmd {
            GripCmd::Open if opening > 0.97 || timeout => (GripperStatus::Open, None),
            GripCmd::Close { .. } if stopped || timeout => match self.between_fingers(g) {
                Some(o) => (GripperStatus::Gripping, Some(o)),
                None => (GripperStatus::Missed, None),
            },
            _ => return,
        };
        if let Some(o) = held {
            let (w, body1, body2) = (gc.welds[o], gc.body, self.objects[o].body);
            self.engage_weld(w, body1, body2);
        }
        let gc = &mut self.grippers[g];
        gc.status = status;
        gc.held = held;
        if let Some(m) = gc.motion.take() {
            self.finish(m, MotionStatus::Succeeded);
        }
    }
}

/// The trajectory's positions at `s` seconds from its start: linear between points, from the
/// arm's start position to the first point, and the last point after the end.
fn sample(times: &[f64], points: &[Vec<f64>], start: &[f64], s: f64) -> Vec<f64> {
    let lerp = |a: &[f64], b: &[f64], f: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + (y - x) * f).collect()
    };
    let Some(first_t) = times.first().copied() else {
        return start.to_vec();
    };
    if s <= first_t {
        return if first_t <= 0.0 {
            points[0].clone()
        } else {
            lerp(start, &points[0], (s / first_t).max(0.0))
        };
    }
    for i in 1..times.len() {
        if s <= times[i] {
            let f = (s - times[i - 1]) / (times[i] - times[i - 1]);
            return lerp(&points[i - 1], &points[i], f);
        }
    }
    points[points.len() - 1].clone()
}

#[cfg(test)]
mod tests {
    use super::sample;

    #[test]
    fn sample_interpolates_from_start_and_between_points() {
        let times = [1.0, 2.0];
        let pts = vec![vec![1.0], vec![3.0]];
        assert_eq!(sample(&times, &pts, &[0.0], 0.5), vec![0.5]);
        assert_eq!(sample(&times, &pts, &[0.0], 1.5), vec![2.0]);
        assert_eq!(sample(&times, &pts, &[0.0], 9.0), vec![3.0]);
    }
}

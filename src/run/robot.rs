//! One Baxter arm executing PLACE behaviors on the twin: plan with
//! `teamtree_kinematics::plan_pick_and_place`, send through `teamtree_hal::SafeArm`, close the
//! gripper at the grasp, open it at the release, and check where the object ended.

use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{
    Arm, Gripper, GripperStatus, HalError, JointLimit, JointState, JointTrajectory, MotionHandle,
    MotionStatus, SafeArm, Time,
};
use teamtree_intent::{
    detect_dropped, detect_missed, detect_positioning, detect_unreachable, Fault,
};
use teamtree_kinematics::nalgebra::{Isometry3, Vector3};
use teamtree_kinematics::{plan_pick_and_place, ArmKinematics, PickPlaceConfig};
use teamtree_sim::{Point, Side, Twin};
use teamtree_tree::NodeId;

/// An object counts as placed within this distance of its target, metres.
pub const PLACED_WITHIN: f64 = 0.02;

/// Grip force, newtons.
const GRIP_FORCE: f64 = 40.0;

/// A shared `dyn Arm` as an `Arm` value, so that `SafeArm` can wrap the twin's arm.
pub struct SharedArm(pub Arc<dyn Arm>);

impl Arm for SharedArm {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn joint_names(&self) -> Vec<String> {
        self.0.joint_names()
    }
    fn limits(&self) -> Vec<JointLimit> {
        self.0.limits()
    }
    fn joint_state(&self) -> Result<JointState, HalError> {
        self.0.joint_state()
    }
    fn send_trajectory(&self, t: JointTrajectory) -> Result<Box<dyn MotionHandle>, HalError> {
        self.0.send_trajectory(t)
    }
    fn stop(&self) -> Result<(), HalError> {
        self.0.stop()
    }
}

/// Where a pick and place stands. The arm stops at the grasp and at the release while the
/// fingers move (a physics twin needs the time), then goes on with the next segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    ToGrasp,
    Closing,
    Carrying,
    Opening,
    Away,
}

struct Job {
    node: NodeId,
    object: String,
    target: Point,
    phase: Phase,
    motion: Box<dyn MotionHandle>,
    /// The segment after the grasp and the one after the release.
    carry: Option<JointTrajectory>,
    away: Option<JointTrajectory>,
}

/// The samples of `t` from `from` to `to`, re-timed to start at zero.
fn segment(t: &JointTrajectory, from: Duration, to: Duration) -> JointTrajectory {
    let points: Vec<_> = t
        .points
        .iter()
        .filter(|p| p.time_from_start > from && p.time_from_start <= to)
        .map(|p| teamtree_hal::TrajectoryPoint {
            time_from_start: p.time_from_start - from,
            ..p.clone()
        })
        .collect();
    JointTrajectory {
        joint_names: t.joint_names.clone(),
        points,
    }
}

/// The fingers close this far above the object's point (the point the scenario's poses
/// give; on the MuJoCo twin that point of the body, see backend.rs), so the pads sit on the
/// object rather than below its middle.
pub const GRASP_LIFT: f64 = 0.01;

/// How high (m) above its grasp an object is carried: clear of the objects standing between
/// its start and its target (the MuJoCo twin models none taller than 7 cm), with the arm's
/// tracking lag and the transport's joint-space dip on the way. At the default 0.10 the
/// MuJoCo twin's left arm dragged the sugar through the cup in tea_making.
const CARRY_HEIGHT: f64 = 0.15;

/// How far past a joint limit a measured start position may be and still be planned from
/// (rad): it is clamped into the limits first. A physics twin's joint limits are soft
/// constraints, so an arm that ended a motion at a limit reads a hair past it, and the
/// planner refuses a start outside the limits; anything further out than this is a real
/// fault and is still refused.
const START_LIMIT_SLACK: f64 = 0.01;

/// Clamp a measured joint position into the limits when it is at most
/// [`START_LIMIT_SLACK`] outside them (see there); further out it is left for the planner
/// to refuse.
fn clamp_start(q: &[f64], limits: &[JointLimit]) -> Vec<f64> {
    q.iter()
        .zip(limits)
        .map(|(&v, l)| {
            if l.contains(v, START_LIMIT_SLACK) {
                v.clamp(l.lower, l.upper)
            } else {
                v
            }
        })
        .collect()
}

/// The smallest distance of any joint of `t` from its limits over the whole motion (rad).
fn limit_margin(t: &JointTrajectory, limits: &[JointLimit]) -> f64 {
    let mut margin = f64::INFINITY;
    for (c, name) in t.joint_names.iter().enumerate() {
        let Some(l) = limits.iter().find(|l| &l.name == name) else {
            continue;
        };
        for p in &t.points {
            let v = p.positions[c];
            margin = margin.min(v - l.lower).min(l.upper - v);
        }
    }
    margin
}

/// The grasp orientations tried, as turns about the gripper's approach axis: a parallel
/// gripper holds an object the same way turned half a turn, and one of the two often keeps
/// the wrist (w2, +-3.059 rad) well inside its range where the other runs it to the stop.
const GRASP_YAWS: [f64; 2] = [0.0, std::f64::consts::PI];

/// How a job ended.
#[derive(Debug, Clone, PartialEq)]
pub enum JobEnd {
    Placed(NodeId),
    /// One of the seed's faults, detected from the device signals (gripper state, where the
    /// object ended); the engine opens its dialogue.
    Fault(NodeId, Fault),
    /// Anything else (the arm failed, the motion was cancelled).
    Failed(NodeId, String),
}

/// Why a job could not start. Nothing moved.
#[derive(Debug, Clone, PartialEq)]
pub enum StartError {
    /// Kinematics found no way to the object or its target (seed fault Unreachable).
    Unreachable(Fault),
    /// Anything else (the safety wrapper refused, a device error).
    Other(String),
}

impl std::fmt::Display for StartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StartError::Unreachable(fault) => {
                write!(f, "cannot reach the {}: {}", fault.object, fault.detail)
            }
            StartError::Other(reason) => f.write_str(reason),
        }
    }
}

pub struct RobotExec {
    pub name: String,
    kin: ArmKinematics,
    arm: SafeArm<SharedArm>,
    gripper: Arc<dyn Gripper>,
    cfg: PickPlaceConfig,
    job: Option<Job>,
    side: Side,
}

fn at(p: Point) -> Isometry3<f64> {
    Isometry3::translation(p[0], p[1], p[2])
}

impl RobotExec {
    pub fn new(name: &str, kin: ArmKinematics, side: Side, twin: &dyn Twin) -> RobotExec {
        RobotExec {
            name: name.to_string(),
            kin,
            arm: SafeArm::new(SharedArm(twin.arm(side))),
            gripper: twin.gripper(side),
            cfg: PickPlaceConfig {
                lift_height: CARRY_HEIGHT,
                ..PickPlaceConfig::default()
            },
            job: None,
            side,
        }
    }

    /// Where this arm's shoulder is across the table (base frame y, metres).
    pub fn shoulder_y(&self) -> f64 {
        RobotExec::shoulder_of(self.side)
    }

    pub fn shoulder_of(side: Side) -> f64 {
        match side {
            Side::Left => 0.25,
            Side::Right => -0.25,
        }
    }

    pub fn busy(&self) -> Option<NodeId> {
        self.job.as_ref().map(|j| j.node)
    }

    pub fn joint_state(&self) -> Result<JointState, HalError> {
        self.arm.joint_state()
    }

    /// Whether this arm, from where it is now, can plan moving an object from `from` to
    /// `target` (for choosing a handover point, and whether another arm can take over).
    pub fn can_plan(&self, twin: &dyn Twin, from: Point, target: Point) -> bool {
        let Ok(q) = self.arm.joint_state().map(|s| s.positions) else {
            return false;
        };
        let origin = twin.table_origin();
        let lifted = |p: Point| at([p[0], p[1], p[2] + GRASP_LIFT]);
        plan_pick_and_place(
            &self.kin,
            &at(origin),
            &lifted(from),
            &lifted(target),
            &q,
            &self.cfg,
        )
        .is_ok()
    }

    /// Plan and start moving `object` to `target`. `seen_offset` is how far off the arm's view
    /// of the object is (zero, or an injected perception error that makes the grasp miss).
    /// `Err` says why the arm cannot (unreachable, refused by the safety wrapper); nothing
    /// moves then.
    pub fn start(
        &mut self,
        node: NodeId,
        object: &str,
        twin: &dyn Twin,
        target: Point,
        seen_offset: Point,
    ) -> Result<JointTrajectory, StartError> {
        let other = |e: &dyn std::fmt::Display| StartError::Other(e.to_string());
        let true_pos = twin.object(object).map_err(|e| other(&e))?;
        let from = [
            true_pos[0] + seen_offset[0],
            true_pos[1] + seen_offset[1],
            true_pos[2] + seen_offset[2],
        ];
        let limits = self.kin.limits();
        let q = clamp_start(
            &self.arm.joint_state().map_err(|e| other(&e))?.positions,
            limits,
        );
        let origin = twin.table_origin();
        let lifted = |p: Point| at([p[0], p[1], p[2] + GRASP_LIFT]);
        // Both grasp orientations; the plan that stays furthest inside the joint limits.
        let mut best: Option<(f64, teamtree_kinematics::PickPlacePlan)> = None;
        let mut first_err = None;
        for yaw in GRASP_YAWS {
            let cfg = PickPlaceConfig {
                grasp_in_object: Isometry3::rotation(Vector3::z() * yaw) * self.cfg.grasp_in_object,
                ..self.cfg.clone()
            };
            match plan_pick_and_place(
                &self.kin,
                &at(origin),
                &lifted(from),
                &lifted(target),
                &q,
                &cfg,
            ) {
                Ok(p) => {
                    let m = limit_margin(&p.trajectory, limits);
                    if best.as_ref().is_none_or(|(bm, _)| m > *bm) {
                        best = Some((m, p));
                    }
                }
                Err(e) => {
                    first_err.get_or_insert(e);
                }
            }
        }
        let plan = match (best, first_err) {
            (Some((_, p)), _) => p,
            (None, Some(e)) => {
                return Err(match detect_unreachable(object, &e) {
                    Some(fault) => StartError::Unreachable(fault),
                    None => StartError::Other(format!("cannot plan the {object}: {e}")),
                })
            }
            (None, None) => {
                return Err(StartError::Other(format!(
                    "cannot plan the {object}: no grasp orientation to try"
                )))
            }
        };
        let t = &plan.trajectory;
        let to_grasp = segment(t, Duration::ZERO, plan.grasp_time);
        let carry = segment(t, plan.grasp_time, plan.release_time);
        let away = segment(t, plan.release_time, t.duration());
        let motion = self.arm.send_trajectory(to_grasp).map_err(|e| {
            StartError::Other(format!(
                "the safety wrapper refused the {object} motion: {e}"
            ))
        })?;
        self.gripper
            .open()
            .map_err(|e| StartError::Other(format!("gripper: {e}")))?;
        self.job = Some(Job {
            node,
            object: object.to_string(),
            target,
            phase: Phase::ToGrasp,
            motion,
            carry: (!carry.points.is_empty()).then_some(carry),
            away: (!away.points.is_empty()).then_some(away),
        });
        Ok(plan.trajectory)
    }

    /// Stop at once (a dialogue gave the behavior to a person, or the process died): the arm
    /// freezes and the gripper opens.
    pub fn abort(&mut self) -> Result<Option<NodeId>, HalError> {
        let Some(job) = self.job.take() else {
            return Ok(None);
        };
        // A finger motion cannot be cancelled; opening the gripper replaces it.
        if !matches!(job.phase, Phase::Closing | Phase::Opening) {
            job.motion.cancel()?;
        }
        self.gripper.open()?;
        Ok(Some(job.node))
    }

    /// The gripper lets go (an injected fault); the job notices at its end.
    pub fn drop_object(&mut self) -> Result<(), HalError> {
        self.gripper.open().map(|_| ())
    }

    /// Progress the job after the twin stepped to `now`.
    pub fn update(&mut self, twin: &dyn Twin, now: Time) -> Result<Option<JobEnd>, HalError> {
        let _ = now;
        let Some(job) = self.job.as_mut() else {
            return Ok(None);
        };
        let mut failed = None;
        let mut fault = None;
        // Carrying: the gripper must still hold the object (seed fault Dropped).
        if job.phase == Phase::Carrying {
            fault = detect_dropped(&job.object, &self.gripper.state()?, [0.0; 3], None, 0.0);
        }
        match job.motion.status() {
            _ if fault.is_some() => {}
            MotionStatus::Failed(e) => failed = Some(format!("the arm failed: {e}")),
            MotionStatus::Cancelled => failed = Some("the motion was cancelled".into()),
            MotionStatus::Running => {}
            MotionStatus::Succeeded => match job.phase {
                Phase::ToGrasp => {
                    job.motion = self.gripper.grip(GRIP_FORCE)?;
                    job.phase = Phase::Closing;
                }
                Phase::Closing => match self.gripper.state()? {
                    s if s.status == GripperStatus::Missed => {
                        fault = detect_missed(&job.object, &s);
                    }
                    s if s.status == GripperStatus::Moving => {}
                    _ => {
                        job.motion = match job.carry.take() {
                            Some(t) => self.arm.send_trajectory(t)?,
                            None => self.gripper.open()?,
                        };
                        job.phase = Phase::Carrying;
                    }
                },
                Phase::Carrying => {
                    job.motion = self.gripper.open()?;
                    job.phase = Phase::Opening;
                }
                Phase::Opening => {
                    if self.gripper.state()?.status != GripperStatus::Moving {
                        job.motion = match job.away.take() {
                            Some(t) => self.arm.send_trajectory(t)?,
                            None => self.gripper.open()?,
                        };
                        job.phase = Phase::Away;
                    }
                }
                Phase::Away => {
                    let node = job.node;
                    let object = job.object.clone();
                    let target = job.target;
                    self.job = None;
                    let placed = twin.object(&object).map_err(|e| HalError::Device {
                        device: self.name.clone(),
                        reason: e.to_string(),
                    })?;
                    return Ok(Some(
                        match detect_positioning(&object, placed, target, PLACED_WITHIN) {
                            None => JobEnd::Placed(node),
                            Some(f) => JobEnd::Fault(node, f),
                        },
                    ));
                }
            },
        }
        if let Some(f) = fault {
            let node = job.node;
            self.abort()?;
            return Ok(Some(JobEnd::Fault(node, f)));
        }
        if let Some(reason) = failed {
            let node = job.node;
            self.abort()?;
            return Ok(Some(JobEnd::Failed(node, reason)));
        }
        Ok(None)
    }
}

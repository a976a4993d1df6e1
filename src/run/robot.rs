//! One Baxter arm executing PLACE behaviors on the twin: plan with
//! `teamtree_kinematics::plan_pick_and_place`, send through `teamtree_hal::SafeArm`, close the
//! gripper at the grasp, open it at the release, and check where the object ended.

use std::sync::Arc;

use teamtree_hal::{
    Arm, Gripper, GripperStatus, HalError, JointLimit, JointState, JointTrajectory, MotionHandle,
    MotionStatus, SafeArm, Time,
};
use teamtree_kinematics::nalgebra::Isometry3;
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

struct Job {
    node: NodeId,
    object: String,
    target: Point,
    grasp: Time,
    release: Time,
    motion: Box<dyn MotionHandle>,
    gripped: bool,
    released: bool,
}

/// How a job ended.
#[derive(Debug, Clone, PartialEq)]
pub enum JobEnd {
    Placed(NodeId),
    Failed(NodeId, String),
}

pub struct RobotExec {
    pub name: String,
    kin: ArmKinematics,
    arm: SafeArm<SharedArm>,
    gripper: Arc<dyn Gripper>,
    cfg: PickPlaceConfig,
    job: Option<Job>,
}

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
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
            cfg: PickPlaceConfig::default(),
            job: None,
        }
    }

    pub fn busy(&self) -> Option<NodeId> {
        self.job.as_ref().map(|j| j.node)
    }

    pub fn joint_state(&self) -> Result<JointState, HalError> {
        self.arm.joint_state()
    }

    /// Plan and start moving `object` to `target`. `Err` says why the arm cannot (unreachable,
    /// refused by the safety wrapper); nothing moves then.
    pub fn start(
        &mut self,
        node: NodeId,
        object: &str,
        twin: &dyn Twin,
        target: Point,
        now: Time,
    ) -> Result<JointTrajectory, String> {
        let from = twin.object(object).map_err(|e| e.to_string())?;
        let q = self.arm.joint_state().map_err(|e| e.to_string())?.positions;
        let origin = twin.table_origin();
        let plan = plan_pick_and_place(
            &self.kin,
            &at(origin),
            &at(from),
            &at(target),
            &q,
            &self.cfg,
        )
        .map_err(|e| format!("cannot reach the {object}: {e}"))?;
        let motion = self
            .arm
            .send_trajectory(plan.trajectory.clone())
            .map_err(|e| format!("the safety wrapper refused the {object} motion: {e}"))?;
        self.gripper.open().map_err(|e| format!("gripper: {e}"))?;
        self.job = Some(Job {
            node,
            object: object.to_string(),
            target,
            grasp: now + plan.grasp_time,
            release: now + plan.release_time,
            motion,
            gripped: false,
            released: false,
        });
        Ok(plan.trajectory)
    }

    /// Stop at once (a dialogue gave the behavior to a person, or the process died): the arm
    /// freezes and the gripper opens.
    pub fn abort(&mut self) -> Result<Option<NodeId>, HalError> {
        let Some(job) = self.job.take() else {
            return Ok(None);
        };
        job.motion.cancel()?;
        self.gripper.open()?;
        Ok(Some(job.node))
    }

    /// The gripper lets go (an injected fault); the job notices at its end.
    pub fn drop_object(&mut self) -> Result<(), HalError> {
        self.gripper.open().map(|_| ())
    }

    /// Progress the job after the twin stepped to `now`.
    pub fn update(&mut self, twin: &dyn Twin, now: Time) -> Result<Option<JobEnd>, HalError> {
        let Some(job) = self.job.as_mut() else {
            return Ok(None);
        };
        if !job.gripped && now >= job.grasp {
            self.gripper.grip(GRIP_FORCE)?;
            job.gripped = true;
        }
        let mut failed = None;
        if job.gripped && !job.released {
            let status = self.gripper.state()?.status;
            if status == GripperStatus::Missed {
                failed = Some(format!("the grasp of the {} missed", job.object));
            } else if now >= job.release {
                self.gripper.open()?;
                job.released = true;
            }
        }
        match job.motion.status() {
            MotionStatus::Failed(e) => failed = Some(format!("the arm failed: {e}")),
            MotionStatus::Cancelled => failed = Some("the motion was cancelled".into()),
            MotionStatus::Running | MotionStatus::Succeeded => {}
        }
        if let Some(reason) = failed {
            let node = job.node;
            self.abort()?;
            return Ok(Some(JobEnd::Failed(node, reason)));
        }
        if job.released && job.motion.status() == MotionStatus::Succeeded {
            let node = job.node;
            let object = job.object.clone();
            let target = job.target;
            self.job = None;
            let placed = twin.object(&object).map_err(|e| HalError::Device {
                device: self.name.clone(),
                reason: e.to_string(),
            })?;
            let d = dist(placed, target);
            return Ok(Some(if d <= PLACED_WITHIN {
                JobEnd::Placed(node)
            } else {
                JobEnd::Failed(node, format!("the {object} ended {d:.3} m from its target"))
            }));
        }
        Ok(None)
    }
}

//! [`ArmExecutor`]: one arm and its gripper performing behaviors through the HAL, on the twin
//! and on the real robot alike. Here a PLACE node becomes joint trajectories (IK + jerk-limited
//! timing, sent through [`SafeArm`]) and gripper commands; faults come from device signals.
//!
//! | behavior | motion |
//! |---|---|
//! | PLACE, PICK_AND_PLACE | grasp, carry, release at the object's target, retreat; checked against the target |
//! | PICK | grasp and lift; done holding the object |
//! | HOLD | grasp, raise a little and hold until the WHILE's siblings are done; then set it down |
//! | HANDOVER | grasp, carry to the nearest hand the world sees, let go there |
//! | POUR | grasp, carry over what it pours into ([`ArmExecutor::with_pours`]), tilt it there and back upright, place it at its target; checked against the target |

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{
    Arm, Gripper, GripperStatus, HalError, JointState, JointTrajectory, MotionHandle, MotionStatus,
    Point, SafeArm, Side, Time, TrajectoryPoint, World,
};
use teamtree_intent::{
    detect_dropped, detect_missed, detect_positioning, detect_unreachable, Fault,
};
use teamtree_kinematics::{ArmKinematics, PickPlaceConfig, PickPlacePlan};
use teamtree_runtime::{ExecEnd, Executor, StartRefused, Started};
use teamtree_tree::{Action, Behavior, NodeId};

use crate::motion::{self, Segments, CARRY_HEIGHT, HOLD_HEIGHT};

/// An object counts as placed within this distance of its target, metres.
pub const PLACED_WITHIN: f64 = 0.02;

/// Grip force, newtons.
const GRIP_FORCE: f64 = 40.0;
/// What one close or open of the gripper is expected to take, for [`ArmExecutor::estimate`]
/// (the twins' grippers travel in 0.3 s; Baxter's electric gripper in about as long).
pub const GRIPPER_WAIT: Duration = Duration::from_millis(300);

/// Where a job stands. The arm stops at the grasp and at the release while the fingers move
/// (a physics twin needs the time, a real gripper too), then goes on with the next segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    ToGrasp,
    Closing,
    Carrying,
    /// HOLD: at the hold pose, gripping, until released.
    Holding,
    Opening,
    Away,
}

struct Job {
    node: NodeId,
    action: Action,
    object: String,
    /// Where the object goes (world frame); for PICK and HOLD where it was.
    target: Point,
    phase: Phase,
    motion: Box<dyn MotionHandle>,
    /// The segment after the grasp (PICK: only the lift) and the one after the release.
    carry: Option<JointTrajectory>,
    away: Option<JointTrajectory>,
    /// Where the fingers let go (world frame), for a world that cannot see it.
    released_at: Option<Point>,
    /// HOLD: the agent released it before the arm got to the hold pose.
    release_asked: bool,
    /// The motion to the grasp, and when it began (to go back along it).
    approach: JointTrajectory,
    since: Time,
    /// The arm motion in hand as it was sent, and when (to go on after a pause).
    segment: Option<(JointTrajectory, Time)>,
    /// Paused (a dialogue waits for the person) since then; with how far into `segment` the
    /// arm was stopped, if it was moving.
    paused: Option<(Time, Option<Duration>)>,
}

/// One arm with its gripper, its kinematics and the world it reads objects from.
pub struct ArmExecutor {
    pub name: String,
    side: Side,
    kin: ArmKinematics,
    arm: SafeArm<Arc<dyn Arm>>,
    gripper: Arc<dyn Gripper>,
    world: Arc<dyn World>,
    targets: BTreeMap<String, Point>,
    /// What each poured object pours into (POUR).
    pours: BTreeMap<String, String>,
    cfg: PickPlaceConfig,
    job: Option<Job>,
    /// An injected perception error for the next grasp (the twin's Miss fault).
    view_error: Option<Point>,
    last_release: Option<(String, Point, Point)>,
    /// The way back after a behavior was given up on its way to the grasp (kept: dropping a
    /// running motion's handle holds the arm).
    retreat: Option<Box<dyn MotionHandle>>,
}

/// An arm motion sent: its handle, and the segment as sent with when (`None`: a finger motion).
type Sent = (Box<dyn MotionHandle>, Option<(JointTrajectory, Time)>);

/// Points of a retreat are at least this far apart in time.
const RETREAT_STEP: Duration = Duration::from_millis(10);
/// The first step of a retreat moves no joint faster than this share of its allowed speed.
const RETREAT_SPEED_SHARE: f64 = 0.5;

fn other(e: &dyn std::fmt::Display) -> StartRefused<Fault> {
    StartRefused::Other(e.to_string())
}

impl ArmExecutor {
    /// `targets`: where each object goes, in the world's frame.
    pub fn new(
        name: &str,
        side: Side,
        kin: ArmKinematics,
        arm: Arc<dyn Arm>,
        gripper: Arc<dyn Gripper>,
        world: Arc<dyn World>,
        targets: BTreeMap<String, Point>,
    ) -> ArmExecutor {
        ArmExecutor {
            name: name.to_string(),
            side,
            kin,
            arm: SafeArm::new(arm),
            gripper,
            world,
            targets,
            pours: BTreeMap::new(),
            cfg: PickPlaceConfig {
                lift_height: CARRY_HEIGHT,
                ..PickPlaceConfig::default()
            },
            job: None,
            view_error: None,
            last_release: None,
            retreat: None,
        }
    }

    /// What each object of a POUR pours into (object -> the object it pours into); the
    /// world says where that is when the pour starts.
    pub fn with_pours(mut self, pours: BTreeMap<String, String>) -> ArmExecutor {
        self.pours = pours;
        self
    }

    pub fn side(&self) -> Side {
        self.side
    }

    /// Time trajectories at this fraction of the URDF joint velocities (0..=1): a robot that
    /// moves at a speed ratio (Baxter's default 0.3) follows only trajectories timed to it.
    pub fn with_velocity_scale(mut self, scale: f64) -> ArmExecutor {
        self.cfg.timing.velocity_scale = scale;
        self
    }

    /// Where this arm's shoulder is across the table (base frame y, metres).
    pub fn shoulder_y(&self) -> f64 {
        shoulder_of(self.side)
    }

    /// How well this arm suits an object at `p` (world frame): the nearer arm is the better.
    pub fn potential_at(&self, p: Point) -> f64 {
        1.0 / (0.1 + (p[1] - self.shoulder_y()).abs())
    }

    pub fn joint_state(&self) -> Result<JointState, HalError> {
        self.arm.joint_state()
    }

    /// The next grasp sees its object off by `offset` (an injected perception error).
    pub fn inject_view_error(&mut self, offset: Point) {
        self.view_error = Some(offset);
    }

    /// Whether this arm, from where it is now, can plan moving an object from `from` to `to`
    /// (for choosing a handover point, and whether another arm can take over).
    pub fn can_plan(&self, from: Point, to: Point) -> bool {
        let Ok(q) = self.arm.joint_state().map(|s| s.positions) else {
            return false;
        };
        let table = motion::isometry(&self.world.base_from_world());
        motion::plan(&self.kin, &table, from, to, None, &q, &self.cfg).is_ok()
    }

    /// How long `behavior` would take from where the arm is now: its planned trajectory plus
    /// one close and one open of the gripper ([`GRIPPER_WAIT`] each; none for a PICK's open).
    /// `None` when this arm cannot do it (no plan, or a behavior kind it cannot perform). For
    /// the time-aware allocation: a robot knows its plan's duration before it starts.
    pub fn estimate(&self, behavior: &Behavior) -> Option<f64> {
        let from = self.world.object(&behavior.object).ok()?.position;
        let to = self.goal(behavior, from).ok()?;
        let plan = self
            .plan_for(behavior.action, &behavior.object, from, to)
            .ok()?;
        let waits = match behavior.action {
            Action::Pick | Action::Hold => 1.0,
            _ => 2.0,
        };
        Some(plan.trajectory.duration().as_secs_f64() + waits * GRIPPER_WAIT.as_secs_f64())
    }

    /// The gripper lets go (an injected fault); the job notices. `false`, and nothing done,
    /// when it holds nothing.
    pub fn drop_object(&mut self) -> Result<bool, HalError> {
        if self.gripper.state()?.status != GripperStatus::Gripping {
            return Ok(false);
        }
        self.gripper.open().map(|_| true)
    }

    /// Where the object of `behavior` goes: its target, where it is (PICK, HOLD), or the
    /// nearest hand the world sees (HANDOVER).
    fn goal(&self, behavior: &Behavior, from: Point) -> Result<Point, StartRefused<Fault>> {
        let object = &behavior.object;
        match behavior.action {
            Action::Place | Action::PickAndPlace | Action::Pour => {
                self.targets.get(object).copied().ok_or_else(|| {
                    StartRefused::Other(format!("I do not know where the {object} goes"))
                })
            }
            Action::Pick | Action::Hold => Ok(from),
            Action::Handover => {
                let hands = self.world.hands().map_err(|e| other(&e))?;
                hands
                    .iter()
                    .map(|h| h.position)
                    .min_by(|a, b| {
                        teamtree_hal::distance(*a, from)
                            .total_cmp(&teamtree_hal::distance(*b, from))
                    })
                    .ok_or_else(|| {
                        StartRefused::Other(format!("I see no hand to give the {object} to"))
                    })
            }
        }
    }

    /// Where a POUR of `object` pours: what it pours into, where the world sees it now.
    fn pour_over(&self, object: &str) -> Result<Point, StartRefused<Fault>> {
        let into = self.pours.get(object).ok_or_else(|| {
            StartRefused::Other(format!("I do not know what to pour the {object} into"))
        })?;
        self.world.object(into).map(|o| o.position).map_err(|e| {
            StartRefused::Other(format!(
                "I cannot see the {into} to pour the {object} into: {e}"
            ))
        })
    }

    /// Where the fingers are now (world frame), from the measured joints by forward
    /// kinematics, less the grasp lift: where an object let go here rests.
    fn fingers_in_world(&self) -> Result<Point, HalError> {
        let js = self.arm.joint_state()?;
        let q: Vec<f64> = self
            .kin
            .joint_names()
            .iter()
            .map(|j| js.position(j))
            .collect::<Option<_>>()
            .ok_or_else(|| HalError::JointMismatch {
                device: self.name.clone(),
                expected: self.kin.joint_names().to_vec(),
                got: js.names.clone(),
            })?;
        let tip = self.kin.fk(&q).map_err(|e| HalError::Device {
            device: self.name.clone(),
            reason: format!("forward kinematics: {e}"),
        })?;
        let p = tip.translation.vector;
        let w = self
            .world
            .base_from_world()
            .inverse()
            .apply([p.x, p.y, p.z]);
        Ok([w[0], w[1], w[2] - motion::GRASP_LIFT])
    }

    /// The last placement: (object, where the fingers let go, its target), world frame.
    pub fn last_release(&self) -> Option<&(String, Point, Point)> {
        self.last_release.as_ref()
    }

    /// Plan the behavior's motion from where the arm is.
    fn plan_for(
        &self,
        action: Action,
        object: &str,
        from: Point,
        to: Point,
    ) -> Result<PickPlacePlan, StartRefused<Fault>> {
        let q = self.arm.joint_state().map_err(|e| other(&e))?.positions;
        let table = motion::isometry(&self.world.base_from_world());
        // A PICK ends at the top of its lift and a HOLD holds there: both stop at it.
        let cfg = match action {
            Action::Hold => PickPlaceConfig {
                lift_height: HOLD_HEIGHT,
                blend: false,
                corner_radius: 0.0,
                ..self.cfg.clone()
            },
            Action::Pick => PickPlaceConfig {
                blend: false,
                corner_radius: 0.0,
                ..self.cfg.clone()
            },
            _ => self.cfg.clone(),
        };
        let pour = match action {
            Action::Pour => Some(self.pour_over(object)?),
            _ => None,
        };
        motion::plan(&self.kin, &table, from, to, pour, &q, &cfg).map_err(|e| {
            match detect_unreachable(object, &e) {
                Some(fault) => StartRefused::Fault(fault),
                None => StartRefused::Other(format!("cannot plan the {object}: {e}")),
            }
        })
    }

    fn begin(
        &mut self,
        node: NodeId,
        b: &Behavior,
        to: Point,
        plan: &PickPlacePlan,
        now: Time,
    ) -> Result<(), StartRefused<Fault>> {
        let Segments {
            to_grasp,
            lift,
            carry,
            away,
            ..
        } = motion::segments(plan);
        let object = &b.object;
        // A retreat still under way gives way to the new motion.
        self.retreat = None;
        let approach = to_grasp.clone();
        let motion = self.arm.send_trajectory(to_grasp).map_err(|e| {
            StartRefused::Other(format!(
                "the safety wrapper refused the {object} motion: {e}"
            ))
        })?;
        self.gripper
            .open()
            .map_err(|e| StartRefused::Other(format!("gripper: {e}")))?;
        let after_grasp = match b.action {
            Action::Pick => lift,
            _ => carry,
        };
        self.job = Some(Job {
            node,
            action: b.action,
            object: object.clone(),
            target: to,
            phase: Phase::ToGrasp,
            motion,
            carry: (!after_grasp.points.is_empty()).then_some(after_grasp),
            away: (!away.points.is_empty()).then_some(away),
            released_at: None,
            release_asked: false,
            segment: Some((approach.clone(), now)),
            approach,
            since: now,
            paused: None,
        });
        Ok(())
    }

    /// The next phase once the current motion succeeded; `Some` when the job ended.
    fn advance(&mut self, now: Time) -> Result<Option<ExecEnd<Fault>>, HalError> {
        let Some(job) = self.job.as_mut() else {
            return Ok(None);
        };
        match job.phase {
            Phase::ToGrasp => {
                job.motion = self.gripper.grip(GRIP_FORCE)?;
                job.phase = Phase::Closing;
            }
            Phase::Closing => match self.gripper.state()? {
                s if s.status == GripperStatus::Missed => {
                    if let Some(f) = detect_missed(&job.object, &s) {
                        return self.fault(f);
                    }
                }
                s if s.status == GripperStatus::Moving => {}
                _ => {
                    let carry = job.carry.take();
                    let (motion, segment) = match carry {
                        Some(t) => self.send_from_here(t, now)?,
                        None => (self.gripper.grip(GRIP_FORCE)?, None),
                    };
                    if let Some(job) = self.job.as_mut() {
                        job.motion = motion;
                        job.segment = segment;
                        job.phase = Phase::Carrying;
                    }
                }
            },
            Phase::Carrying => match job.action {
                Action::Pick => {
                    let node = job.node;
                    self.job = None;
                    return Ok(Some(ExecEnd::Done(node)));
                }
                Action::Hold if !job.release_asked => job.phase = Phase::Holding,
                _ => self.let_go()?,
            },
            Phase::Holding => {}
            Phase::Opening => {
                if self.gripper.state()?.status != GripperStatus::Moving {
                    let away = job.away.take();
                    let (motion, segment) = match away {
                        Some(t) => self.send_from_here(t, now)?,
                        None => (self.gripper.open()?, None),
                    };
                    if let Some(job) = self.job.as_mut() {
                        job.motion = motion;
                        job.segment = segment;
                        job.phase = Phase::Away;
                    }
                }
            }
            Phase::Away => return self.finish(),
        }
        Ok(None)
    }

    fn let_go(&mut self) -> Result<(), HalError> {
        let fingers = self.fingers_in_world()?;
        if let Some(job) = self.job.as_mut() {
            job.released_at = Some(fingers);
            job.motion = self.gripper.open()?;
            job.segment = None;
            job.phase = Phase::Opening;
        }
        Ok(())
    }

    /// Send `t` from where the arm is ([`Self::starting_here`]); the handle and the segment
    /// as sent, to go on from after a pause.
    fn send_from_here(&self, t: JointTrajectory, now: Time) -> Result<Sent, HalError> {
        let t = self.starting_here(t)?;
        let motion = self.arm.send_trajectory(t.clone())?;
        Ok((motion, Some((t, now))))
    }

    /// The arm is away: tell the world where the object was let go, and check it.
    fn finish(&mut self) -> Result<Option<ExecEnd<Fault>>, HalError> {
        let Some(job) = self.job.take() else {
            return Ok(None);
        };
        if job.action == Action::Hold {
            // The agent marked it done at the release.
            return Ok(None);
        }
        let now = self.arm.joint_state().map(|s| s.stamp).unwrap_or_default();
        if let Some(p) = job.released_at {
            self.world.placed(&job.object, p, now)?;
            self.last_release = Some((job.object.clone(), p, job.target));
        }
        if job.action == Action::Handover {
            return Ok(Some(ExecEnd::Done(job.node)));
        }
        let placed = self.world.object(&job.object)?.position;
        Ok(Some(
            match detect_positioning(&job.object, placed, job.target, PLACED_WITHIN) {
                None => ExecEnd::Done(job.node),
                Some(f) => ExecEnd::Fault(job.node, f),
            },
        ))
    }

    fn fault(&mut self, f: Fault) -> Result<Option<ExecEnd<Fault>>, HalError> {
        let node = self.job.as_ref().map(|j| j.node);
        self.abort_now()?;
        Ok(node.map(|n| ExecEnd::Fault(n, f)))
    }

    /// Stop at once: the arm freezes and the gripper opens.
    fn abort_now(&mut self) -> Result<Option<NodeId>, HalError> {
        let Some(job) = self.job.take() else {
            return Ok(None);
        };
        // A finger motion cannot be cancelled; opening the gripper replaces it.
        if !matches!(job.phase, Phase::Closing | Phase::Opening | Phase::Holding) {
            job.motion.cancel()?;
        }
        self.gripper.open()?;
        Ok(Some(job.node))
    }

    /// Time to move between `a` and `b` (positions of `names`) with no joint faster than
    /// [`RETREAT_SPEED_SHARE`] of its allowed speed (URDF limit x the velocity scale).
    fn travel_time(&self, names: &[String], a: &[f64], b: &[f64]) -> Duration {
        let scale = self.cfg.timing.velocity_scale;
        let mut t: f64 = 0.0;
        for (i, name) in names.iter().enumerate() {
            let (Some(l), Some(x), Some(y)) = (
                self.kin.limits().iter().find(|l| &l.name == name),
                a.get(i),
                b.get(i),
            ) else {
                continue;
            };
            let v = l.velocity * scale * RETREAT_SPEED_SHARE;
            if v > 0.0 && v.is_finite() {
                t = t.max((x - y).abs() / v);
            }
        }
        Duration::from_secs_f64(t)
    }

    /// A segment planned earlier (the carry after the grasp, the way away after the release),
    /// made to start from where the arm is: the arm stands a few milliradians off the planned
    /// point after a stop (it lags under load, an object pushes back), and over the first 10 ms
    /// sample that reads as a joint speed past the limit (a loaded ROS 2 run: 0.98 rad/s on
    /// left_e0 against 0.45, and the agent stopped). The whole segment is delayed by the time
    /// that gap needs at [`RETREAT_SPEED_SHARE`] of the allowed speed, less the first sample's.
    fn starting_here(&self, mut t: JointTrajectory) -> Result<JointTrajectory, HalError> {
        let Some(first) = t.points.first() else {
            return Ok(t);
        };
        let state = self.arm.joint_state()?;
        let now: Vec<f64> = t
            .joint_names
            .iter()
            .zip(&first.positions)
            .map(|(n, planned)| state.position(n).unwrap_or(*planned))
            .collect();
        let gap = self.travel_time(&t.joint_names, &now, &first.positions);
        let delay = gap.saturating_sub(first.time_from_start);
        if delay > Duration::ZERO {
            for p in &mut t.points {
                p.time_from_start += delay;
            }
        }
        Ok(t)
    }

    /// Back along the approach it has come (`approach`, begun `elapsed` ago), from where the
    /// arm is now to where the behavior began: a path the arm has just swept, so it meets
    /// nothing new, at the approach's own speed.
    fn retreat_along(
        &mut self,
        approach: &JointTrajectory,
        elapsed: Duration,
    ) -> Result<(), HalError> {
        let state = self.arm.joint_state()?;
        let now: Vec<f64> = approach
            .joint_names
            .iter()
            .map(|n| {
                state.position(n).ok_or_else(|| HalError::Device {
                    device: self.name.clone(),
                    reason: format!("no state for joint {n}"),
                })
            })
            .collect::<Result<_, _>>()?;
        let point = |t: Duration, positions: Vec<f64>| TrajectoryPoint {
            time_from_start: t,
            positions,
            velocities: Vec::new(),
            accelerations: Vec::new(),
        };
        let mut points = vec![point(Duration::ZERO, now.clone())];
        // Where the arm is lags where it was commanded to be (more on a loaded twin): the
        // first step back, to the last commanded point, gets the time that gap needs.
        let mut offset = None;
        for p in approach
            .points
            .iter()
            .rev()
            .filter(|p| p.time_from_start <= elapsed)
        {
            let last = points.last().map_or(Duration::ZERO, |q| q.time_from_start);
            let back = elapsed - p.time_from_start;
            let offset = *offset.get_or_insert_with(|| {
                let gap = self.travel_time(&approach.joint_names, &now, &p.positions);
                gap.saturating_sub(back)
            });
            let t = (back + offset).max(last + RETREAT_STEP);
            points.push(point(t, p.positions.clone()));
        }
        if points.len() < 2 {
            return Ok(());
        }
        let back = JointTrajectory {
            joint_names: approach.joint_names.clone(),
            points,
        };
        self.retreat = Some(self.arm.send_trajectory(back)?);
        Ok(())
    }
}

/// A sentence a person can hear saying why the `side` arm can never perform `behavior` with
/// these targets, or `None` if it can. Checked before anything reaches the robot.
pub fn cannot_perform(
    side: Side,
    targets: &BTreeMap<String, Point>,
    pours: &BTreeMap<String, String>,
    behavior: &Behavior,
) -> Option<String> {
    let object = &behavior.object;
    match behavior.action {
        Action::Pour if !pours.contains_key(object) => Some(format!(
            "I cannot pour the {object} with the {side} arm: nobody told me what it pours into"
        )),
        Action::Pour if !targets.contains_key(object) => Some(format!(
            "I cannot pour the {object} with the {side} arm: nobody told me where it goes after"
        )),
        Action::Place | Action::PickAndPlace if !targets.contains_key(object) => Some(format!(
            "I cannot place the {object} with the {side} arm: nobody told me where it goes"
        )),
        _ => None,
    }
}

/// What is left of `t` after `elapsed`: its later points, timed from now (at least its last
/// point: a motion stopped at its very end still has to get there).
fn rest_of(t: &JointTrajectory, elapsed: Duration) -> JointTrajectory {
    let mut points: Vec<TrajectoryPoint> = t
        .points
        .iter()
        .filter(|p| p.time_from_start > elapsed)
        .map(|p| TrajectoryPoint {
            time_from_start: p.time_from_start - elapsed,
            ..p.clone()
        })
        .collect();
    if points.is_empty() {
        if let Some(last) = t.points.last() {
            points.push(TrajectoryPoint {
                time_from_start: Duration::ZERO,
                velocities: Vec::new(),
                accelerations: Vec::new(),
                ..last.clone()
            });
        }
    }
    JointTrajectory {
        joint_names: t.joint_names.clone(),
        points,
    }
}

/// Where an arm's shoulder is across the table (Baxter, base frame y, metres).
pub fn shoulder_of(side: Side) -> f64 {
    match side {
        Side::Left => 0.25,
        Side::Right => -0.25,
    }
}

impl Executor for ArmExecutor {
    type Fault = Fault;

    fn cannot(&self, behavior: &Behavior) -> Option<String> {
        cannot_perform(self.side, &self.targets, &self.pours, behavior)
    }

    fn start(
        &mut self,
        node: NodeId,
        behavior: &Behavior,
        now: Time,
    ) -> Result<Started, StartRefused<Fault>> {
        self.last_release = None;
        let seen = self.world.object(&behavior.object).map_err(|e| other(&e))?;
        let off = self.view_error.take().unwrap_or([0.0; 3]);
        let p = seen.position;
        let from = [p[0] + off[0], p[1] + off[1], p[2] + off[2]];
        let to = self.goal(behavior, from)?;
        let plan = self.plan_for(behavior.action, &behavior.object, from, to)?;
        self.begin(node, behavior, to, &plan, now)?;
        Ok(Started {
            trajectory: Some(plan.trajectory),
        })
    }

    fn poll(&mut self, now: Time) -> Result<Option<ExecEnd<Fault>>, HalError> {
        let Some(job) = self.job.as_ref() else {
            return Ok(None);
        };
        // Carrying or holding: the gripper must still hold the object (seed fault Dropped).
        if matches!(job.phase, Phase::Carrying | Phase::Holding) {
            let state = self.gripper.state()?;
            if let Some(f) = detect_dropped(&job.object, &state, [0.0; 3], None, 0.0) {
                return self.fault(f);
            }
        }
        if job.paused.is_some() {
            // Held still for a dialogue: nothing goes on (a finger motion under way ends).
            return Ok(None);
        }
        match job.motion.status() {
            MotionStatus::Running => Ok(None),
            MotionStatus::Succeeded => self.advance(now),
            MotionStatus::Failed(e) => self.failed(format!("the arm failed: {e}")),
            MotionStatus::Cancelled => self.failed("the motion was cancelled".into()),
        }
    }

    /// Given up from outside (a person takes it over, a peer did it): stop, open, and if it
    /// was still on its way to the grasp, go back the way it came, out of the person's way,
    /// rather than stay over the object.
    fn abort(&mut self, now: Time) -> Result<Option<NodeId>, HalError> {
        // Paused on the way: back from where it stopped.
        let back = self
            .job
            .as_ref()
            .filter(|j| j.phase == Phase::ToGrasp)
            .map(|j| {
                let until = j.paused.map_or(now, |(at, _)| at);
                (j.approach.clone(), until.saturating_sub(j.since))
            });
        let node = self.abort_now()?;
        if let Some((approach, elapsed)) = back {
            if let Err(e) = self.retreat_along(&approach, elapsed) {
                tracing::warn!("{}: no retreat, the arm holds where it is: {e}", self.name);
            }
        }
        Ok(node)
    }

    fn release(&mut self, node: NodeId, _now: Time) -> Result<(), HalError> {
        match self.job.as_mut() {
            Some(j) if j.node == node && j.phase == Phase::Holding => self.let_go(),
            Some(j) if j.node == node => {
                j.release_asked = true;
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// Stop the arm where it is, keeping the job: the gripper keeps what it holds.
    fn pause(&mut self, now: Time) -> Result<(), HalError> {
        let Some(job) = self.job.as_mut().filter(|j| j.paused.is_none()) else {
            return Ok(());
        };
        let moving = job.segment.is_some() && job.motion.status() == MotionStatus::Running;
        let cut = match (&job.segment, moving) {
            (Some((_, sent)), true) => {
                job.motion.cancel()?;
                Some(now.saturating_sub(*sent))
            }
            _ => None,
        };
        job.paused = Some((now, cut));
        Ok(())
    }

    /// Go on from where the pause stopped the arm: the rest of the motion, from here.
    fn resume(&mut self, now: Time) -> Result<(), HalError> {
        let Some(job) = self.job.as_mut() else {
            return Ok(());
        };
        let Some((at, cut)) = job.paused.take() else {
            return Ok(());
        };
        job.since = job.since + now.saturating_sub(at);
        let (Some(elapsed), Some((sent, _))) = (cut, job.segment.clone()) else {
            return Ok(());
        };
        let rest = rest_of(&sent, elapsed);
        let (motion, segment) = self.send_from_here(rest, now)?;
        if let Some(job) = self.job.as_mut() {
            job.motion = motion;
            job.segment = segment;
        }
        Ok(())
    }

    fn busy(&self) -> Option<NodeId> {
        self.job.as_ref().map(|j| j.node)
    }

    fn detail(&self) -> Option<String> {
        let (object, at, target) = self.last_release.as_ref()?;
        Some(format!(
            "released the {object} at [{:.3}, {:.3}, {:.3}] ({:.1} mm from its target)",
            at[0],
            at[1],
            at[2],
            teamtree_hal::distance(*at, *target) * 1e3
        ))
    }
}

impl ArmExecutor {
    fn failed(&mut self, reason: String) -> Result<Option<ExecEnd<Fault>>, HalError> {
        let node = self.job.as_ref().map(|j| j.node);
        self.abort_now()?;
        Ok(node.map(|n| ExecEnd::Failed(n, reason)))
    }
}

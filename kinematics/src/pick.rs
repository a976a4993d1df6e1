//! Pick and place: from an object pose and a target pose in the table frame, the approach,
//! grasp, lift, transport, place, release and retreat waypoints; IK along straight Cartesian
//! segments with continuity (warm start, no joint flips); one timed, limit-checked trajectory.
//! A pour ([`plan_pick_pour_and_place`]) goes from the lift to the point above what it pours
//! into, tilts the object about its own centre and back, then goes on to its target.

use std::time::Duration;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use teamtree_hal::JointTrajectory;

use crate::ik::{IkOptions, PosturePreference};
use crate::path_timing::time_along_path;
use crate::timing::{check_trajectory, concat, time_path, TimingConfig};
use crate::{ArmKinematics, KinematicsError, UnreachableReason};

/// The steps of a pick and place, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Approach,
    Grasp,
    Lift,
    /// A pour: the object tilted over what it pours into (the end of the tilt).
    Pour,
    Transport,
    Place,
    Release,
    Retreat,
}

impl Phase {
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Approach => "approach",
            Phase::Grasp => "grasp",
            Phase::Lift => "lift",
            Phase::Pour => "pour",
            Phase::Transport => "transport",
            Phase::Place => "place",
            Phase::Release => "release",
            Phase::Retreat => "retreat",
        }
    }
}

/// Distances and solver settings of a pick and place.
#[derive(Debug, Clone, PartialEq)]
pub struct PickPlaceConfig {
    /// How far above the grasp (along the table's z) the approach starts (m).
    pub approach_distance: f64,
    /// How high the object is lifted before transport (m).
    pub lift_height: f64,
    /// How far the gripper backs off upwards after release (m).
    pub retreat_distance: f64,
    /// Pose of the gripper (tip link) in the object frame when grasping. Default: 0, rotated
    /// 180 degrees about x, so the gripper's z (its approach axis) points down onto the object.
    pub grasp_in_object: Isometry3<f64>,
    /// Spacing of IK points along straight Cartesian segments (m).
    pub cartesian_step: f64,
    /// Largest joint change between neighbouring IK points before it counts as a flip (rad).
    pub max_joint_step: f64,
    /// Time each straight leg along the spline through all its IK points, one jerk-limited
    /// profile per leg ([`crate::path_timing`]): the tip keeps to the line. Off: Ruckig through
    /// every `waypoint_stride`-th point, the joints free between them. Blended plans always
    /// use the waypoints.
    pub along_path: bool,
    /// Radius of the two corners of the carry (m): from the grasp to the place is then one
    /// motion, timed along its path (`along_path`), that leaves the grasp straight up and
    /// reaches the place straight down (at least `lift_height - corner_radius` each; nothing
    /// is touched at the corners) and turns through a quadratic Bézier at the top of the lift
    /// and above the target instead of stopping there. 0: stop at both corners. Used only
    /// with `along_path`, without a pour and without `blend`.
    pub corner_radius: f64,
    /// Every n-th IK point is handed to Ruckig as a pass-through waypoint.
    pub waypoint_stride: usize,
    /// The same for the transport at carry height. Its end only (`usize::MAX`) was measured
    /// 0.6-1.5 s sooner on three Baxter moves with the gripper at most 0.3 mm below the carry
    /// height; but the arm's other links and the held object then sweep space nobody checked,
    /// and the ROS 2 tea-table run on the MuJoCo twin failed with it once (the apple ended
    /// 12 cm off, not analysed): the default stays 4.
    pub transport_stride: usize,
    pub ik: IkOptions,
    pub timing: TimingConfig,
    /// Null-space preference for the first solve (Baxter: elbow up); None for none.
    pub posture: Option<PosturePreference>,
    /// Stop only where the gripper acts (at the grasp and at the place): the approach point,
    /// the top of the lift and the point above the target are passed through without
    /// stopping, since nothing is touched there (a PICK, whose motion ends at the top of the
    /// lift, must not blend). Off by default: it gains only 1.7 % over the same waypoints
    /// stopping (8.29 -> 8.15 s, `teamtree bench ik`), stopping along the path
    /// (`along_path`) is sooner still (7.84 s), and with it the ROS 2 tea table on the MuJoCo
    /// twin failed 2 of 4 loaded full-suite runs (the arm, sooner over the apple, backs off
    /// while the person carries it and the apple ends 12 cm off). Rounding the carry's corners
    /// along the path (`corner_radius`, on by default) is what pays: 7.46 s.
    pub blend: bool,
}

impl Default for PickPlaceConfig {
    fn default() -> Self {
        PickPlaceConfig {
            approach_distance: 0.10,
            lift_height: 0.10,
            retreat_distance: 0.10,
            grasp_in_object: Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
            ),
            cartesian_step: 0.01,
            max_joint_step: 0.25,
            along_path: true,
            corner_radius: 0.05,
            waypoint_stride: 4,
            transport_stride: 4,
            ik: IkOptions {
                timeout: Duration::from_millis(50),
                ..IkOptions::default()
            },
            timing: TimingConfig::default(),
            posture: Some(PosturePreference::baxter_elbow_up(None)),
            blend: false,
        }
    }
}

/// One named waypoint of the plan, in the arm's base frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    pub phase: Phase,
    pub pose: Isometry3<f64>,
    pub q: Vec<f64>,
    /// When the trajectory reaches this waypoint.
    pub time: Duration,
}

/// A planned pick and place.
#[derive(Debug, Clone, PartialEq)]
pub struct PickPlacePlan {
    /// Approach, grasp, lift, (pour,) transport, place, release, retreat, in that order.
    pub waypoints: Vec<Waypoint>,
    /// The whole motion from the current state, 100 Hz, checked against the limits. The arm
    /// stands still at the grasp (close the gripper at `grasp_time`) and at the place (open
    /// it at `release_time`).
    pub trajectory: JointTrajectory,
    pub grasp_time: Duration,
    pub release_time: Duration,
}

impl PickPlacePlan {
    pub fn waypoint(&self, phase: Phase) -> Option<&Waypoint> {
        self.waypoints.iter().find(|w| w.phase == phase)
    }
}

/// An upper bound of how far the tip can be from the first joint's origin.
pub fn reach(arm: &ArmKinematics) -> f64 {
    arm.segs
        .iter()
        .skip(1)
        .map(|s| s.origin.translation.vector.norm())
        .sum::<f64>()
        + tip_offset_norm(arm)
}

fn tip_offset_norm(arm: &ArmKinematics) -> f64 {
    let q = vec![0.0; arm.dof()];
    let last = arm
        .joint_frame(&q, arm.dof() - 1)
        .map(|f| f.translation.vector)
        .unwrap_or_default();
    (arm.fk_unchecked(&q).translation.vector - last).norm()
}

/// Why `target` cannot be reached: out of the workspace, only past a joint limit, or no
/// solution found.
pub fn diagnose(
    arm: &ArmKinematics,
    target: &Isometry3<f64>,
    seed: &[f64],
    opts: &IkOptions,
) -> UnreachableReason {
    let q = vec![0.0; arm.dof()];
    let shoulder = arm
        .joint_frame(&q, 0)
        .map(|f| f.translation.vector)
        .unwrap_or_default();
    let distance = (target.translation.vector - shoulder).norm();
    let reach = reach(arm);
    if distance > reach {
        return UnreachableReason::OutOfWorkspace { distance, reach };
    }
    let free = IkOptions {
        respect_limits: false,
        timeout: opts.timeout.max(Duration::from_millis(20)),
        ..opts.clone()
    };
    match arm.ik(target, seed, &free) {
        Ok(sol) => match arm.first_violation(&sol.q, 1e-9) {
            Some((i, value)) => {
                let l = &arm.limits()[i];
                UnreachableReason::JointLimit {
                    joint: l.name.clone(),
                    value,
                    lower: l.lower,
                    upper: l.upper,
                }
            }
            None => UnreachableReason::NoSolution {
                position_error: 0.0,
                rotation_error: 0.0,
            },
        },
        Err(f) => UnreachableReason::NoSolution {
            position_error: f.position_error,
            rotation_error: f.rotation_error,
        },
    }
}

fn solve_pose(
    arm: &ArmKinematics,
    what: &str,
    target: &Isometry3<f64>,
    seed: &[f64],
    cfg: &PickPlaceConfig,
    posture: Option<&PosturePreference>,
) -> Result<Vec<f64>, KinematicsError> {
    let r = match posture {
        Some(p) => arm.ik_with_preference(target, seed, &cfg.ik, p),
        None => arm.ik(target, seed, &cfg.ik),
    };
    r.map(|s| s.q).map_err(|_| KinematicsError::Unreachable {
        what: what.to_string(),
        reason: diagnose(arm, target, seed, &cfg.ik),
    })
}

fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
    let p = a.translation.vector.lerp(&b.translation.vector, t);
    let r = a
        .rotation
        .try_slerp(&b.rotation, t, 1e-9)
        .unwrap_or(b.rotation);
    Isometry3::from_parts(Translation3::from(p), r)
}

/// IK along the straight line (position) and slerp (rotation) from `from` (solved as `q0`) to
/// `to`, warm-starting each point from the last; returns the configurations after `q0`.
fn cartesian_segment(
    arm: &ArmKinematics,
    what: &str,
    from: &Isometry3<f64>,
    to: &Isometry3<f64>,
    q0: &[f64],
    cfg: &PickPlaceConfig,
) -> Result<Vec<Vec<f64>>, KinematicsError> {
    let dist = (to.translation.vector - from.translation.vector).norm();
    let angle = from.rotation.angle_to(&to.rotation);
    let steps = ((dist / cfg.cartesian_step).max(angle / 0.05).ceil() as usize).max(1);
    let poses: Vec<Isometry3<f64>> = (1..=steps)
        .map(|k| interpolate(from, to, k as f64 / steps as f64))
        .collect();
    ik_along(arm, what, &poses, q0, cfg)
}

/// IK at each of `poses` in turn, warm-starting from the last (the first from `q0`); a joint
/// that jumps more than `max_joint_step` between neighbours is a flip, refused.
fn ik_along(
    arm: &ArmKinematics,
    what: &str,
    poses: &[Isometry3<f64>],
    q0: &[f64],
    cfg: &PickPlaceConfig,
) -> Result<Vec<Vec<f64>>, KinematicsError> {
    let local = IkOptions {
        max_restarts: 0,
        ..cfg.ik.clone()
    };
    let mut out = Vec::with_capacity(poses.len());
    let mut q = q0.to_vec();
    for pose in poses {
        let sol = arm
            .ik(pose, &q, &local)
            .or_else(|_| arm.ik(pose, &q, &cfg.ik))
            .map_err(|_| KinematicsError::Unreachable {
                what: what.to_string(),
                reason: diagnose(arm, pose, &q, &cfg.ik),
            })?;
        if let Some((j, jump)) = sol
            .q
            .iter()
            .zip(&q)
            .map(|(a, b)| (a - b).abs())
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|(_, jump)| *jump > cfg.max_joint_step)
        {
            return Err(KinematicsError::Unreachable {
                what: what.to_string(),
                reason: UnreachableReason::Discontinuity {
                    joint: arm.joint_names()[j].clone(),
                    jump,
                },
            });
        }
        q = sol.q;
        out.push(q.clone());
    }
    Ok(out)
}

/// The carry `grasp -> lift -> transport -> place` with its two corners rounded: straight up
/// from the grasp, a quadratic Bézier through the top of the lift (control point: the corner,
/// ends `radius` before and after it), across, another Bézier above the target, straight down
/// to the place; every `step` metres (the first pose after the grasp to the place itself).
/// The radius is cut to what the legs allow (half the way across; the straight parts keep at
/// least `lift - radius`). The gripper keeps the grasp's rotation on the way up and the
/// place's on the way down, and turns from one to the other in proportion to the way across,
/// as the straight legs do. None when the way across is too short to round.
pub fn rounded_carry(
    corners: [&Isometry3<f64>; 4],
    radius: f64,
    step: f64,
) -> Option<Vec<Isometry3<f64>>> {
    let [p0, p1, p2, p3] = corners.map(|c| c.translation.vector);
    let across = p2 - p1;
    let (l1, l2, l3) = ((p1 - p0).norm(), across.norm(), (p3 - p2).norm());
    let r = radius.min(l1 / 2.0).min(l2 / 2.0).min(l3 / 2.0);
    if r < 1e-3 || step <= 0.0 {
        return None;
    }
    let (d1, d2, d3) = ((p1 - p0) / l1, across / l2, (p3 - p2) / l3);
    let (a, b) = (p1 - d1 * r, p1 + d2 * r);
    let (c, d) = (p2 - d2 * r, p2 + d3 * r);
    // Dense points (0.5 mm), then equal spacing by arc length.
    let mut dense = vec![p0];
    let line = |from: Vector3<f64>, to: Vector3<f64>, dense: &mut Vec<Vector3<f64>>| {
        let n = ((to - from).norm() / 5e-4).ceil().max(1.0) as usize;
        dense.extend((1..=n).map(|k| from.lerp(&to, k as f64 / n as f64)));
    };
    let bezier = |from: Vector3<f64>,
                  ctrl: Vector3<f64>,
                  to: Vector3<f64>,
                  dense: &mut Vec<Vector3<f64>>| {
        let n = (2.0 * r / 5e-4).ceil().max(1.0) as usize;
        dense.extend((1..=n).map(|k| {
            let t = k as f64 / n as f64;
            from * (1.0 - t).powi(2) + ctrl * (2.0 * t * (1.0 - t)) + to * t.powi(2)
        }));
    };
    line(p0, a, &mut dense);
    bezier(a, p1, b, &mut dense);
    line(b, c, &mut dense);
    bezier(c, p2, d, &mut dense);
    line(d, p3, &mut dense);
    let mut length = vec![0.0];
    for w in dense.windows(2) {
        length.push(length[length.len() - 1] + (w[1] - w[0]).norm());
    }
    let total = length[length.len() - 1];
    let n = (total / step).ceil().max(1.0) as usize;
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    for i in 1..=n {
        let s = total * i as f64 / n as f64;
        while k + 1 < dense.len() - 1 && length[k + 1] < s {
            k += 1;
        }
        let span = (length[k + 1] - length[k]).max(1e-12);
        let p = dense[k].lerp(&dense[k + 1], ((s - length[k]) / span).clamp(0.0, 1.0));
        let u = ((p - p1).dot(&d2) / l2).clamp(0.0, 1.0);
        let rotation = corners[1]
            .rotation
            .try_slerp(&corners[2].rotation, u, 1e-9)
            .unwrap_or(corners[2].rotation);
        out.push(Isometry3::from_parts(Translation3::from(p), rotation));
    }
    if let Some(last) = out.last_mut() {
        *last = *corners[3];
    }
    Some(out)
}

/// Every `stride`-th configuration plus the last one.
/// When `traj` passes nearest to `q` between `from` and `to`.
fn passing_time(traj: &JointTrajectory, q: &[f64], from: Duration, to: Duration) -> Duration {
    let d = |p: &[f64]| p.iter().zip(q).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
    traj.points
        .iter()
        .filter(|p| p.time_from_start >= from && p.time_from_start <= to)
        .min_by(|a, b| d(&a.positions).total_cmp(&d(&b.positions)))
        .map_or(from, |p| p.time_from_start)
}

fn thin(path: Vec<Vec<f64>>, stride: usize) -> Vec<Vec<f64>> {
    let n = path.len();
    path.into_iter()
        .enumerate()
        .filter(|(i, _)| (i + 1) % stride.max(1) == 0 || i + 1 == n)
        .map(|(_, q)| q)
        .collect()
}

/// Where and how far a pour tilts the object: above `over` (table frame; the carry height
/// above it), about a horizontal axis through the object's centre.
#[derive(Debug, Clone, PartialEq)]
pub struct Pour {
    pub over: Isometry3<f64>,
    /// Tilt, rad (about 1 rad pours from a box or a bottle held upright).
    pub tilt: f64,
}

/// Plans a pick and place for `arm`. `table` is the table frame's pose in the arm's base frame;
/// `object` and `target` are poses in the table frame (`target` is where the object goes);
/// `current` is the arm's joint state. An object that cannot be reached gives
/// [`KinematicsError::Unreachable`] with the phase and the reason.
pub fn plan_pick_and_place(
    arm: &ArmKinematics,
    table: &Isometry3<f64>,
    object: &Isometry3<f64>,
    target: &Isometry3<f64>,
    current: &[f64],
    cfg: &PickPlaceConfig,
) -> Result<PickPlacePlan, KinematicsError> {
    plan_moves(arm, table, object, None, target, current, cfg)
}

/// [`plan_pick_and_place`] with a pour on the way: from the top of the lift to the carry
/// height above `pour.over`, the object tilted by `pour.tilt` about a horizontal axis through
/// its centre (the first of four axes, across and along the table either way, that the arm can
/// follow) and back upright, then on to `target` as a place. The gripper acts only at the grasp
/// and at the place.
pub fn plan_pick_pour_and_place(
    arm: &ArmKinematics,
    table: &Isometry3<f64>,
    object: &Isometry3<f64>,
    pour: &Pour,
    target: &Isometry3<f64>,
    current: &[f64],
    cfg: &PickPlaceConfig,
) -> Result<PickPlacePlan, KinematicsError> {
    plan_moves(arm, table, object, Some(pour), target, current, cfg)
}

/// One Cartesian leg of a plan: the configuration it starts from, the IK points along it.
type Leg = (Vec<f64>, Vec<Vec<f64>>);

fn last_of(leg: &[Vec<f64>], or: &[f64]) -> Vec<f64> {
    leg.last().cloned().unwrap_or_else(|| or.to_vec())
}

/// The legs of a pour from the top of the lift (`lift`, `q_lift`): to the carry height above
/// `pour.over`, the tilt, and back upright.
struct PourLegs {
    legs: Vec<Leg>,
    /// The gripper tilted, and its configuration.
    tilted: (Isometry3<f64>, Vec<f64>),
    /// Upright above what it pours into, where the transport to the target starts.
    above: (Isometry3<f64>, Vec<f64>),
}

fn pour_legs(
    arm: &ArmKinematics,
    table: &Isometry3<f64>,
    pour: &Pour,
    lift: &Isometry3<f64>,
    q_lift: &[f64],
    cfg: &PickPlaceConfig,
) -> Result<PourLegs, KinematicsError> {
    let up = table.rotation * Vector3::z();
    let over = table * pour.over * cfg.grasp_in_object;
    let above = Isometry3::from_parts(
        Translation3::from(over.translation.vector + up * cfg.lift_height),
        lift.rotation,
    );
    let to_above = cartesian_segment(arm, "the place above the pour", lift, &above, q_lift, cfg)?;
    let q_above = last_of(&to_above, q_lift);
    let x = table.rotation * Vector3::x();
    let y = table.rotation * Vector3::y();
    let mut first_err = None;
    for axis in [x, -x, y, -y] {
        let turn = UnitQuaternion::from_scaled_axis(axis * pour.tilt);
        let tilted = Isometry3::from_parts(above.translation, turn * above.rotation);
        let tilt = cartesian_segment(arm, "the pour", &above, &tilted, &q_above, cfg);
        let tilt = match tilt {
            Ok(t) => t,
            Err(e) => {
                first_err.get_or_insert(e);
                continue;
            }
        };
        let q_tilted = last_of(&tilt, &q_above);
        match cartesian_segment(arm, "the pour", &tilted, &above, &q_tilted, cfg) {
            Ok(back) => {
                let q_back = last_of(&back, &q_tilted);
                return Ok(PourLegs {
                    legs: vec![
                        (q_lift.to_vec(), to_above),
                        (q_above.clone(), tilt),
                        (q_tilted.clone(), back),
                    ],
                    tilted: (tilted, q_tilted),
                    above: (above, q_back),
                });
            }
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.unwrap_or_else(|| KinematicsError::Timing {
        reason: "no tilt axis to try".into(),
    }))
}

fn plan_moves(
    arm: &ArmKinematics,
    table: &Isometry3<f64>,
    object: &Isometry3<f64>,
    pour: Option<&Pour>,
    target: &Isometry3<f64>,
    current: &[f64],
    cfg: &PickPlaceConfig,
) -> Result<PickPlacePlan, KinematicsError> {
    arm.check_len(current)?;
    let limits: Vec<&teamtree_hal::JointLimit> = arm.limits().iter().collect();
    teamtree_hal::limits::check_positions(&limits, [current])?;
    let up = table.rotation * Vector3::z();
    let shift = |p: &Isometry3<f64>, d: f64| {
        Isometry3::from_parts(
            Translation3::from(p.translation.vector + up * d),
            p.rotation,
        )
    };
    let grasp = table * object * cfg.grasp_in_object;
    let place = table * target * cfg.grasp_in_object;
    let approach = shift(&grasp, cfg.approach_distance);
    let lift = shift(&grasp, cfg.lift_height);
    let transport = shift(&place, cfg.lift_height);
    let retreat = shift(&place, cfg.retreat_distance);

    // Check the key poses first so that the error names the first unreachable one.
    let posture = cfg.posture.as_ref().map(|p| PosturePreference {
        rest: Some(current.to_vec()),
        ..p.clone()
    });
    let q_approach = solve_pose(
        arm,
        "the approach above the object",
        &approach,
        current,
        cfg,
        posture.as_ref(),
    )?;
    let to_grasp = cartesian_segment(arm, "the object", &approach, &grasp, &q_approach, cfg)?;
    let q_grasp = last_of(&to_grasp, &q_approach);
    let to_lift = cartesian_segment(arm, "the lift", &grasp, &lift, &q_grasp, cfg)?;
    let q_lift = last_of(&to_lift, &q_grasp);
    // A pour: the legs over what it pours into; the transport starts above it.
    let poured = pour
        .map(|p| pour_legs(arm, table, p, &lift, &q_lift, cfg))
        .transpose()?;
    let (from_pose, q_from) = match &poured {
        Some(p) => p.above.clone(),
        None => (lift, q_lift.clone()),
    };
    let to_transport = cartesian_segment(
        arm,
        "the place above the target",
        &from_pose,
        &transport,
        &q_from,
        cfg,
    )?;
    let q_transport = last_of(&to_transport, &q_from);
    let to_place = cartesian_segment(arm, "the target", &transport, &place, &q_transport, cfg)?;
    let q_place = last_of(&to_place, &q_transport);
    let to_retreat = cartesian_segment(arm, "the retreat", &place, &retreat, &q_place, cfg)?;
    let q_retreat = last_of(&to_retreat, &q_place);

    let stride = cfg.waypoint_stride;
    let timed = |path: Vec<Vec<f64>>| time_path(arm, &path, &cfg.timing);
    // The carry from the grasp to the place, leg by leg with each leg's stride.
    let mut carry_legs: Vec<(Leg, usize)> = vec![((q_grasp.clone(), to_lift), stride)];
    let tilted = poured.map(|p| {
        carry_legs.extend(p.legs.into_iter().map(|l| (l, stride)));
        p.tilted
    });
    carry_legs.push(((q_from.clone(), to_transport), cfg.transport_stride));
    carry_legs.push(((q_transport.clone(), to_place), stride));
    let n_carry = carry_legs.len();
    // Leg end times: approach, grasp, every carry leg, retreat.
    let mut ends: Vec<Duration> = Vec::new();
    let traj = if cfg.blend {
        // Three motions: to the grasp, to the place, away; each stops where the gripper acts.
        let mut to_grasp_path = vec![current.to_vec(), q_approach.clone()];
        to_grasp_path.extend(thin(to_grasp, stride));
        let mut traj = timed(to_grasp_path)?;
        let t_grasp = traj.duration();
        let mut carry = vec![q_grasp.clone()];
        let mut marks = Vec::new();
        for ((_, leg), st) in carry_legs {
            marks.push(last_of(&leg, &q_grasp));
            carry.extend(thin(leg, st));
        }
        concat(&mut traj, &timed(carry)?);
        let t_place = traj.duration();
        let mut away = vec![q_place.clone()];
        away.extend(thin(to_retreat, stride));
        concat(&mut traj, &timed(away)?);
        ends.push(passing_time(&traj, &q_approach, Duration::ZERO, t_grasp));
        ends.push(t_grasp);
        let mut from = t_grasp;
        for (i, q) in marks.iter().enumerate() {
            let t = if i + 1 == n_carry {
                t_place
            } else {
                passing_time(&traj, q, from, t_place)
            };
            ends.push(t);
            from = t;
        }
        ends.push(traj.duration());
        traj
    } else {
        // A motion per leg, stopping at every waypoint (the carry's corners rounded: one leg).
        let rounded = match (&tilted, cfg.along_path && cfg.corner_radius > 0.0) {
            (None, true) => rounded_carry(
                [&grasp, &lift, &transport, &place],
                cfg.corner_radius,
                cfg.cartesian_step,
            ),
            _ => None,
        };
        let corners = rounded.is_some();
        if let Some(poses) = rounded {
            let carry = ik_along(arm, "the carry to the target", &poses, &q_grasp, cfg)?;
            carry_legs = vec![((q_grasp.clone(), carry), stride)];
        }
        let mut traj = timed(vec![current.to_vec(), q_approach.clone()])?;
        ends.push(traj.duration());
        let mut legs: Vec<(Leg, usize)> = vec![((q_approach.clone(), to_grasp), stride)];
        legs.extend(carry_legs);
        legs.push(((q_place.clone(), to_retreat), stride));
        for (k, ((from, leg), st)) in legs.into_iter().enumerate() {
            let start = traj.duration();
            let mut path = vec![from];
            let leg_traj = if cfg.along_path {
                path.extend(leg);
                time_along_path(arm, &path, &cfg.timing)?
            } else {
                path.extend(thin(leg, st));
                timed(path)?
            };
            concat(&mut traj, &leg_traj);
            if corners && k == 1 {
                // The corners are passed, not reached: when the arm is nearest each.
                let end = traj.duration();
                let t_lift = passing_time(&traj, &q_lift, start, end);
                ends.extend([t_lift, passing_time(&traj, &q_transport, t_lift, end)]);
            }
            ends.push(traj.duration());
        }
        traj
    };
    check_trajectory(arm, &traj, &cfg.timing)?;

    // ends: approach, grasp, lift, [above the pour, tilted, upright], transport, place, retreat.
    let t = |i: usize| ends[i];
    let (t_approach, t_grasp, t_lift) = (t(0), t(1), t(2));
    let k = ends.len();
    let (t_transport, t_place, t_retreat) = (t(k - 3), t(k - 2), t(k - 1));
    let wp = |phase, pose, q: &Vec<f64>, time| Waypoint {
        phase,
        pose,
        q: q.clone(),
        time,
    };
    let mut waypoints = vec![
        wp(Phase::Approach, approach, &q_approach, t_approach),
        wp(Phase::Grasp, grasp, &q_grasp, t_grasp),
        wp(Phase::Lift, lift, &q_lift, t_lift),
    ];
    if let Some((pose, q)) = &tilted {
        waypoints.push(wp(Phase::Pour, *pose, q, t(4)));
    }
    waypoints.extend([
        wp(Phase::Transport, transport, &q_transport, t_transport),
        wp(Phase::Place, place, &q_place, t_place),
        wp(Phase::Release, place, &q_place, t_place),
        wp(Phase::Retreat, retreat, &q_retreat, t_retreat),
    ]);
    Ok(PickPlacePlan {
        waypoints,
        trajectory: traj,
        grasp_time: t_grasp,
        release_time: t_place,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use teamtree_urdf::baxter;

    fn left() -> ArmKinematics {
        ArmKinematics::from_model(&baxter(), "left_gripper").unwrap()
    }

    /// A table 0.65 m in front of Baxter, 0.2 m below the base frame, x forward.
    fn table() -> Isometry3<f64> {
        Isometry3::translation(0.65, 0.25, -0.20)
    }

    fn on_table(x: f64, y: f64) -> Isometry3<f64> {
        Isometry3::translation(x, y, 0.04)
    }

    fn tuck() -> Vec<f64> {
        vec![-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5]
    }

    #[test]
    fn a_blended_plan_stops_only_where_the_gripper_acts_and_is_sooner() {
        let arm = left();
        // Against the same Ruckig waypoints stopping at every leg (what blending joins up).
        let plan = |blend: bool| {
            plan_pick_and_place(
                &arm,
                &table(),
                &on_table(0.0, 0.0),
                &on_table(0.05, 0.2),
                &tuck(),
                &PickPlaceConfig {
                    blend,
                    along_path: false,
                    ..PickPlaceConfig::default()
                },
            )
            .unwrap()
        };
        let (blended, stopping) = (plan(true), plan(false));
        let t = &blended.trajectory;
        check_trajectory(&arm, t, &PickPlaceConfig::default().timing).unwrap();
        let speed_at = |time: Duration| {
            let p = t
                .points
                .iter()
                .min_by_key(|p| p.time_from_start.abs_diff(time))
                .unwrap();
            p.velocities.iter().map(|v| v.abs()).fold(0.0, f64::max)
        };
        // At rest where the gripper closes and opens; moving through the top of the lift.
        assert!(speed_at(blended.grasp_time) < 1e-9);
        assert!(speed_at(blended.release_time) < 1e-9);
        let lift = blended.waypoint(Phase::Lift).unwrap();
        assert!(speed_at(lift.time) > 0.05, "stops at the top of the lift");
        let times: Vec<Duration> = blended.waypoints.iter().map(|w| w.time).collect();
        assert!(times.windows(2).all(|w| w[0] <= w[1]), "{times:?}");
        assert!(
            t.duration() < stopping.trajectory.duration(),
            "blended {:?} vs stopping {:?}",
            t.duration(),
            stopping.trajectory.duration()
        );
        // The stopping plan still stops at the top of the lift (what a PICK needs).
        let st = &stopping.trajectory;
        let lift = stopping.waypoint(Phase::Lift).unwrap().time;
        let p = st
            .points
            .iter()
            .find(|p| p.time_from_start == lift)
            .unwrap();
        assert!(p.velocities.iter().all(|v| v.abs() < 1e-9));
    }

    /// The largest distance of the tip from the straight line `a`-`b` while `traj` goes
    /// from `from` to `to`.
    fn off_line(
        arm: &ArmKinematics,
        traj: &JointTrajectory,
        (from, to): (Duration, Duration),
        (a, b): (Vector3<f64>, Vector3<f64>),
    ) -> f64 {
        let dir = (b - a).normalize();
        traj.points
            .iter()
            .filter(|p| p.time_from_start >= from && p.time_from_start <= to)
            .map(|p| {
                let x = arm.fk(&p.positions).unwrap().translation.vector - a;
                (x - dir * x.dot(&dir)).norm()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn timing_along_the_path_keeps_the_tip_on_the_line_and_is_sooner() {
        let arm = left();
        let plan = |along_path: bool| {
            plan_pick_and_place(
                &arm,
                &table(),
                &on_table(0.0, 0.0),
                &on_table(0.05, 0.2),
                &tuck(),
                &PickPlaceConfig {
                    along_path,
                    corner_radius: 0.0,
                    ..PickPlaceConfig::default()
                },
            )
            .unwrap()
        };
        let (along, waypoints) = (plan(true), plan(false));
        check_trajectory(&arm, &along.trajectory, &PickPlaceConfig::default().timing).unwrap();
        use Phase::*;
        let mut worst = [0.0f64; 2];
        for (i, p) in [&along, &waypoints].into_iter().enumerate() {
            for (x, y) in [
                (Approach, Grasp),
                (Grasp, Lift),
                (Lift, Transport),
                (Transport, Place),
            ] {
                let (x, y) = (p.waypoint(x).unwrap(), p.waypoint(y).unwrap());
                let line = (x.pose.translation.vector, y.pose.translation.vector);
                worst[i] = worst[i].max(off_line(&arm, &p.trajectory, (x.time, y.time), line));
            }
        }
        let (a, w) = (along.trajectory.duration(), waypoints.trajectory.duration());
        println!(
            "FIGURES along the path {:.2} s, tip at most {:.2} mm off the lines; through waypoints {:.2} s, {:.2} mm",
            a.as_secs_f64(),
            worst[0] * 1e3,
            w.as_secs_f64(),
            worst[1] * 1e3
        );
        assert!(worst[0] < 0.5e-3, "{} mm off the line", worst[0] * 1e3);
        assert!(a < w, "along the path {a:?} vs through waypoints {w:?}");
    }

    /// The carry with rounded corners: one motion from the grasp to the place, straight up
    /// and down where it leaves and reaches the table, within the corner radius of each
    /// corner, within every joint limit, and sooner than stopping at the corners.
    #[test]
    fn rounded_corners_carry_in_one_motion_straight_up_and_down_and_sooner() {
        let arm = left();
        let plan = |corner_radius: f64| {
            plan_pick_and_place(
                &arm,
                &table(),
                &on_table(0.0, 0.0),
                &on_table(0.05, 0.2),
                &tuck(),
                &PickPlaceConfig {
                    corner_radius,
                    ..PickPlaceConfig::default()
                },
            )
            .unwrap()
        };
        let (rounded, stopping) = (plan(0.05), plan(0.0));
        let cfg = PickPlaceConfig::default();
        check_trajectory(&arm, &rounded.trajectory, &cfg.timing).unwrap();
        use Phase::*;
        let w = |p: Phase| rounded.waypoint(p).unwrap();
        let (grasp, lift, transport, place) = (w(Grasp), w(Lift), w(Transport), w(Place));
        // Between the grasp and the place the arm does not stop.
        let still = rounded
            .trajectory
            .points
            .iter()
            .filter(|p| p.time_from_start > grasp.time + Duration::from_millis(100))
            .filter(|p| p.time_from_start + Duration::from_millis(100) < place.time)
            .filter(|p| p.velocities.iter().all(|v| v.abs() < 1e-4))
            .count();
        assert_eq!(still, 0, "no stop between the grasp and the place");
        let tip = |t: Duration| {
            let p = rounded
                .trajectory
                .points
                .iter()
                .min_by_key(|p| p.time_from_start.abs_diff(t))
                .unwrap();
            arm.fk(&p.positions).unwrap().translation.vector
        };
        // Straight up for the first half of the lift, straight down for the last half.
        let up = lift.pose.translation.vector - grasp.pose.translation.vector;
        let down = place.pose.translation.vector - transport.pose.translation.vector;
        let mut worst: f64 = 0.0;
        let mut corner_miss: f64 = 0.0;
        for p in &rounded.trajectory.points {
            if p.time_from_start < grasp.time || p.time_from_start > place.time {
                continue;
            }
            let x = arm.fk(&p.positions).unwrap().translation.vector;
            let rise = (x - grasp.pose.translation.vector).dot(&up.normalize());
            let above = (x - place.pose.translation.vector).dot(&(-down.normalize()));
            let line_off = |from: Vector3<f64>, d: Vector3<f64>| {
                let r = x - from;
                (r - d.normalize() * r.dot(&d.normalize())).norm()
            };
            if rise < 0.5 * up.norm()
                && (x - grasp.pose.translation.vector).norm() < 0.5 * up.norm() + 1e-3
            {
                worst = worst.max(line_off(grasp.pose.translation.vector, up));
            }
            if above < 0.5 * down.norm()
                && (x - place.pose.translation.vector).norm() < 0.5 * down.norm() + 1e-3
            {
                worst = worst.max(line_off(place.pose.translation.vector, down));
            }
        }
        for (corner, t) in [(lift, lift.time), (transport, transport.time)] {
            corner_miss = corner_miss.max((tip(t) - corner.pose.translation.vector).norm());
        }
        let (r, s) = (
            rounded.trajectory.duration(),
            stopping.trajectory.duration(),
        );
        println!(
            "FIGURES rounded corners {:.2} s (stopping at them {:.2} s); straight parts at most {:.2} mm off, corners passed within {:.1} mm",
            r.as_secs_f64(),
            s.as_secs_f64(),
            worst * 1e3,
            corner_miss * 1e3
        );
        assert!(worst < 0.5e-3, "{} mm off the vertical", worst * 1e3);
        assert!(
            corner_miss < 0.05,
            "a corner passed {} mm away",
            corner_miss * 1e3
        );
        assert!(r < s, "rounded {r:?} vs stopping {s:?}");
    }

    #[test]
    fn pick_and_place_reaches_every_waypoint_in_order_within_limits() {
        let arm = left();
        let cfg = PickPlaceConfig::default();
        let plan = plan_pick_and_place(
            &arm,
            &table(),
            &on_table(0.0, 0.0),
            &on_table(0.05, 0.2),
            &tuck(),
            &cfg,
        )
        .unwrap();
        let phases: Vec<Phase> = plan.waypoints.iter().map(|w| w.phase).collect();
        use Phase::*;
        assert_eq!(
            phases,
            vec![Approach, Grasp, Lift, Transport, Place, Release, Retreat]
        );
        for w in &plan.waypoints {
            let fk = arm.fk(&w.q).unwrap();
            assert!(
                (fk.translation.vector - w.pose.translation.vector).norm() < 1e-4,
                "{:?}",
                w.phase
            );
            assert!(fk.rotation.angle_to(&w.pose.rotation) < 1e-4);
            // gripper z points down at every waypoint
            assert!((fk.rotation * Vector3::z()).z < -0.999);
        }
        let grasp = plan.waypoint(Grasp).unwrap();
        assert!((grasp.pose.translation.vector - Vector3::new(0.65, 0.25, -0.16)).norm() < 1e-12);
        assert!(plan.waypoint(Lift).unwrap().pose.translation.z > grasp.pose.translation.z + 0.099);
        assert!(plan.grasp_time < plan.release_time);
        let t = &plan.trajectory;
        check_trajectory(&arm, t, &cfg.timing).unwrap();
        assert_eq!(t.points[0].positions, tuck());
        assert_eq!(
            t.points.last().unwrap().positions,
            plan.waypoint(Retreat).unwrap().q
        );
        // the arm is at the grasp configuration and at rest when the gripper closes
        let at = t
            .points
            .iter()
            .find(|p| p.time_from_start == plan.grasp_time)
            .unwrap();
        assert!(at
            .positions
            .iter()
            .zip(&grasp.q)
            .all(|(a, b)| (a - b).abs() < 1e-9));
        assert!(at.velocities.iter().all(|v| v.abs() < 1e-9));
        // no flips: neighbouring samples differ by at most v_max * 10 ms
        for w in t.points.windows(2) {
            for (a, b) in w[0].positions.iter().zip(&w[1].positions) {
                assert!((a - b).abs() <= 4.0 * 0.0105);
            }
        }
        // the straight descent stays on the vertical line above the object
        let samples: Vec<_> = t
            .points
            .iter()
            .filter(|p| {
                p.time_from_start <= plan.grasp_time && p.time_from_start >= plan.waypoints[0].time
            })
            .collect();
        for p in samples {
            let x = arm.fk(&p.positions).unwrap().translation.vector;
            assert!(
                ((x.x - 0.65).powi(2) + (x.y - 0.25).powi(2)).sqrt() < 0.005,
                "{x:?}"
            );
        }
        // elbow up at the approach: e1 origin above the s0 origin
        let z = |i| {
            arm.joint_frame(&plan.waypoints[0].q, i)
                .unwrap()
                .translation
                .z
        };
        assert!(z(3) > z(0));
    }

    #[test]
    fn a_pour_tilts_the_object_over_what_it_pours_into_and_places_it() {
        let arm = left();
        let cfg = PickPlaceConfig::default();
        let over = on_table(0.0, 0.15);
        let pour = super::Pour { over, tilt: 1.0 };
        let plan = plan_pick_pour_and_place(
            &arm,
            &table(),
            &on_table(0.0, 0.0),
            &pour,
            &on_table(0.05, 0.2),
            &tuck(),
            &cfg,
        )
        .unwrap();
        check_trajectory(&arm, &plan.trajectory, &cfg.timing).unwrap();
        use Phase::*;
        let phases: Vec<Phase> = plan.waypoints.iter().map(|w| w.phase).collect();
        assert_eq!(
            phases,
            vec![Approach, Grasp, Lift, Pour, Transport, Place, Release, Retreat]
        );
        let w = plan.waypoint(Pour).unwrap();
        let fk = arm.fk(&w.q).unwrap();
        // Tilted by the pour's angle, the fingers the carry height above the cup.
        let down = fk.rotation * Vector3::z();
        assert!((down.z + 1.0_f64.cos()).abs() < 1e-3, "{down:?}");
        let above = (table() * over).translation.vector + Vector3::z() * cfg.lift_height;
        assert!((fk.translation.vector - above).norm() < 1e-3);
        // In order, and the pour lies between the grasp and the release.
        let times: Vec<Duration> = plan.waypoints.iter().map(|w| w.time).collect();
        assert!(times.windows(2).all(|t| t[0] <= t[1]), "{times:?}");
        assert!(plan.grasp_time < w.time && w.time < plan.release_time);
        // The same place as without the pour, reached later.
        let place = plan_pick_and_place(
            &arm,
            &table(),
            &on_table(0.0, 0.0),
            &on_table(0.05, 0.2),
            &tuck(),
            &cfg,
        )
        .unwrap();
        let p = |x: &PickPlacePlan| x.waypoint(Place).unwrap().pose.translation.vector;
        assert!((p(&plan) - p(&place)).norm() < 1e-9);
        assert!(plan.release_time > place.release_time);
    }

    #[test]
    fn object_out_of_reach_says_so() {
        let arm = left();
        let err = plan_pick_and_place(
            &arm,
            &table(),
            &on_table(1.5, 0.0),
            &on_table(0.0, 0.0),
            &tuck(),
            &PickPlaceConfig::default(),
        )
        .unwrap_err();
        match &err {
            KinematicsError::Unreachable {
                reason: UnreachableReason::OutOfWorkspace { distance, reach },
                ..
            } => {
                assert!(distance > reach)
            }
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().contains("out of my reach"), "{err}");
    }

    #[test]
    fn pose_only_reachable_past_a_limit_names_the_limit() {
        let arm = left();
        // Stretched out behind the robot: only s0 = 2.5 (limit 1.70) points there.
        let target = arm.fk(&[2.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        let reason = diagnose(
            &arm,
            &target,
            &arm.mid_limits(),
            &IkOptions {
                timeout: Duration::from_millis(200),
                ..IkOptions::default()
            },
        );
        assert!(
            matches!(reason, UnreachableReason::JointLimit { .. }),
            "{reason:?}"
        );
    }

    #[test]
    fn current_state_outside_limits_is_refused() {
        let arm = left();
        let mut q = tuck();
        q[3] = 3.0;
        assert!(matches!(
            plan_pick_and_place(
                &arm,
                &table(),
                &on_table(0.0, 0.0),
                &on_table(0.0, 0.1),
                &q,
                &PickPlaceConfig::default()
            ),
            Err(KinematicsError::Limits(
                teamtree_hal::HalError::LimitExceeded { .. }
            ))
        ));
    }
}

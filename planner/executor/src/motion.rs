//! Planning one arm motion for a behavior: a pick-and-place plan from the kinematics crate,
//! tried with both grasp orientations, cut into the segments the executor runs between gripper
//! actions.

use std::time::Duration;

use teamtree_hal::{JointLimit, JointTrajectory, Point, Pose, TrajectoryPoint};
use teamtree_kinematics::nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use teamtree_kinematics::{
    plan_pick_and_place, plan_pick_pour_and_place, ArmKinematics, KinematicsError,
    Phase as PlanPhase, PickPlaceConfig, PickPlacePlan, Pour,
};

/// The fingers close this far above the object's point (the point the world gives; on the
/// MuJoCo twin that point of the body), so the pads sit on the object rather than below its
/// middle.
pub const GRASP_LIFT: f64 = 0.01;

/// How high (m) above its grasp an object is carried: clear of the objects standing between
/// its start and its target (the MuJoCo twin models none taller than 7 cm), with the arm's
/// tracking lag and the transport's joint-space dip on the way. At 0.10 the MuJoCo twin's left
/// arm dragged the sugar through the cup in tea_making.
pub const CARRY_HEIGHT: f64 = 0.15;

/// How far a POUR tilts the object over what it pours into, rad (57 degrees: a tea box or a
/// bottle held upright empties well short of upside down).
pub const POUR_TILT: f64 = 1.0;

/// How high a held object (HOLD) is raised off the table while it is held, metres.
pub const HOLD_HEIGHT: f64 = 0.02;

/// How far past a joint limit a measured start position may be and still be planned from
/// (rad): it is clamped into the limits first. A physics twin's joint limits are soft
/// constraints, so an arm that ended a motion at a limit reads a hair past it, and the planner
/// refuses a start outside the limits; anything further out is a real fault and is refused.
const START_LIMIT_SLACK: f64 = 0.01;

/// The grasp orientations tried, as turns about the gripper's approach axis: a parallel
/// gripper holds an object the same way turned half a turn, and one of the two often keeps the
/// wrist (w2, +-3.059 rad) well inside its range where the other runs it to the stop.
const GRASP_YAWS: [f64; 2] = [0.0, std::f64::consts::PI];

/// A plan cut where the gripper acts: to the grasp, the carry (grasp to release), and away
/// (release to the end). `lift` ends at the top of the lift (a PICK stops there).
pub struct Segments {
    pub to_grasp: JointTrajectory,
    pub lift: JointTrajectory,
    pub carry: JointTrajectory,
    pub away: JointTrajectory,
}

/// The world frame's pose in the base frame as an isometry.
pub fn isometry(p: &Pose) -> Isometry3<f64> {
    let [x, y, z, w] = p.rotation;
    Isometry3::from_parts(
        Translation3::new(p.translation[0], p.translation[1], p.translation[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

fn at(p: Point) -> Isometry3<f64> {
    Isometry3::translation(p[0], p[1], p[2] + GRASP_LIFT)
}

/// Clamp a measured joint position into the limits when it is at most [`START_LIMIT_SLACK`]
/// outside them; further out it is left for the planner to refuse.
pub fn clamp_start(q: &[f64], limits: &[JointLimit]) -> Vec<f64> {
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

/// Plan moving an object from `from` to `to` (world frame, `table` = the world's pose in the
/// base frame) from joint position `q`, pouring it on the way over `pour` if given: both grasp
/// orientations, the plan that stays furthest inside the joint limits; the first error if
/// neither plans.
pub fn plan(
    kin: &ArmKinematics,
    table: &Isometry3<f64>,
    from: Point,
    to: Point,
    pour: Option<Point>,
    q: &[f64],
    cfg: &PickPlaceConfig,
) -> Result<PickPlacePlan, KinematicsError> {
    let limits = kin.limits();
    let q = clamp_start(q, limits);
    let mut best: Option<(f64, PickPlacePlan)> = None;
    let mut first_err = None;
    for yaw in GRASP_YAWS {
        let cfg = PickPlaceConfig {
            grasp_in_object: Isometry3::rotation(Vector3::z() * yaw) * cfg.grasp_in_object,
            ..cfg.clone()
        };
        let planned = match pour {
            Some(over) => {
                let pour = Pour {
                    over: at(over),
                    tilt: POUR_TILT,
                };
                plan_pick_pour_and_place(kin, table, &at(from), &pour, &at(to), &q, &cfg)
            }
            None => plan_pick_and_place(kin, table, &at(from), &at(to), &q, &cfg),
        };
        match planned {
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
    match (best, first_err) {
        (Some((_, p)), _) => Ok(p),
        (None, Some(e)) => Err(e),
        (None, None) => Err(KinematicsError::Timing {
            reason: "no grasp orientation to try".into(),
        }),
    }
}

/// The samples of `t` after `from` up to `to`, re-timed to start at zero.
fn segment(t: &JointTrajectory, from: Duration, to: Duration) -> JointTrajectory {
    let points: Vec<_> = t
        .points
        .iter()
        .filter(|p| p.time_from_start > from && p.time_from_start <= to)
        .map(|p| TrajectoryPoint {
            time_from_start: p.time_from_start - from,
            ..p.clone()
        })
        .collect();
    JointTrajectory {
        joint_names: t.joint_names.clone(),
        points,
    }
}

/// Cut a plan where the gripper acts.
pub fn segments(plan: &PickPlacePlan) -> Segments {
    let t = &plan.trajectory;
    let lift_end = plan
        .waypoint(PlanPhase::Lift)
        .map_or(plan.grasp_time, |w| w.time);
    Segments {
        to_grasp: segment(t, Duration::ZERO, plan.grasp_time),
        lift: segment(t, plan.grasp_time, lift_end),
        carry: segment(t, plan.grasp_time, plan.release_time),
        away: segment(t, plan.release_time, t.duration()),
    }
}

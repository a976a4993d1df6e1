//! The table frame by touching it: the arm goes above each mark, comes down slowly with the
//! gripper pointing down until its fingertips stop on the table top, and the tip's position
//! then (forward kinematics of the measured joints) is a point of the table. The points become
//! a [`TableObservations`] for the plane fit: touching a flat top finds its height and tilt;
//! the frame's origin and x axis on it are the guess's (where the marks are).
//!
//! Contact is seen, not assumed: the measured tip stops following the commanded descent (it
//! rests more than [`TouchPlan::contact_lag`] above where it was sent). A descent that reaches
//! the bottom of its search without that is an error that says to lower the guess.

use std::time::Duration;

use teamtree_hal::MotionStatus;
use teamtree_kinematics::calibrate::TableObservations;
use teamtree_kinematics::nalgebra::{Isometry3, Point3, Translation3, Vector3};

use crate::motion::{pointing_down, ArmMover};
use crate::CalibrationError;

/// How far Baxter's long fingers reach past `<side>_gripper` along its approach axis (m); the
/// twin's pads end there too.
pub const FINGERTIP_OFFSET: f64 = 0.05;

/// Where and how to touch.
#[derive(Debug, Clone)]
pub struct TouchPlan {
    /// The table as it is believed to be (a guess within a few centimetres: a tape measure, or
    /// the last calibration): the table frame in the base.
    pub guess: Isometry3<f64>,
    /// The marks to touch, x y in the guessed table frame (3 or more, not on one line). They
    /// fix the plane; the frame's origin and x axis stay the guess's, on that plane.
    pub marks: Vec<[f64; 2]>,
    /// How far the fingertips reach past the tip link along its approach axis (m).
    pub tip_offset: f64,
    /// The descent starts this high above the guessed top (m).
    pub above: f64,
    /// And searches down to this far below it (m).
    pub below: f64,
    /// Descent speed of the tip (m/s).
    pub speed: f64,
    /// The tip resting this far above its command is a contact (m).
    pub contact_lag: f64,
    /// Rotation of the gripper about the vertical while touching.
    pub yaw: f64,
}

impl TouchPlan {
    /// Four marks 0.25 m apart in front of the arm with shoulder at `shoulder_y` (Baxter:
    /// +0.26 left, -0.26 right), on the near half of the guessed table (the arm reaches down
    /// there with its gripper pointing down). Tip offset 5 cm (Baxter's long fingers past
    /// `<side>_gripper`).
    pub fn around(guess: Isometry3<f64>, shoulder_y: f64) -> TouchPlan {
        let s = shoulder_y.signum();
        TouchPlan {
            guess,
            marks: vec![
                [-0.15, 0.05 * s],
                [0.05, 0.05 * s],
                [-0.15, 0.30 * s],
                [0.05, 0.30 * s],
            ],
            tip_offset: FINGERTIP_OFFSET,
            above: 0.08,
            below: 0.08,
            speed: 0.02,
            contact_lag: 0.004,
            yaw: 0.0,
        }
    }
}

/// One touch: where the tip stopped, and how far below the guess that was.
#[derive(Debug, Clone, PartialEq)]
pub struct Touch {
    pub mark: [f64; 2],
    /// The fingertip at contact, base frame (m).
    pub point: [f64; 3],
    /// Height of the contact relative to the guessed top (m, + above).
    pub below_guess: f64,
}

/// The touches and the observations for `calibrate_table`.
#[derive(Debug, Clone)]
pub struct TouchResult {
    pub touches: Vec<Touch>,
    pub observations: TableObservations,
}

/// The tip link pose that puts the fingertips at `point` (base) pointing down.
fn tip_pose(point: Vector3<f64>, plan: &TouchPlan) -> Isometry3<f64> {
    let rotation = pointing_down(plan.yaw);
    let fingertip = Isometry3::from_parts(Translation3::from(point), rotation);
    fingertip * Translation3::new(0.0, 0.0, -plan.tip_offset)
}

fn fingertip(tip: &Isometry3<f64>, plan: &TouchPlan) -> Vector3<f64> {
    (tip * Point3::new(0.0, 0.0, plan.tip_offset)).coords
}

/// Touch every mark of `plan` with `mover`'s arm; `frame` names the fitted frame (table).
pub fn touch_table(
    mover: &ArmMover,
    plan: &TouchPlan,
    frame: &str,
    parent: &str,
    mut progress: impl FnMut(usize, &Touch),
) -> Result<TouchResult, CalibrationError> {
    if plan.marks.len() < 3 {
        return Err(CalibrationError::TooFew {
            what: "table marks to touch".into(),
            got: plan.marks.len(),
            needed: 3,
            hint: "give three or more marks, not on one line".into(),
        });
    }
    let mut touches = Vec::with_capacity(plan.marks.len());
    for (i, mark) in plan.marks.iter().enumerate() {
        let t = touch_one(mover, plan, i, *mark)?;
        progress(i, &t);
        touches.push(t);
    }
    let at = |x: f64| {
        let p = plan.guess * Point3::new(x, 0.0, 0.0);
        [p.x, p.y, p.z]
    };
    let observations = TableObservations {
        frame: frame.to_string(),
        parent: parent.to_string(),
        points: touches.iter().map(|t| t.point).collect(),
        origin: Some(at(0.0)),
        x_toward: Some(at(0.2)),
    };
    Ok(TouchResult {
        touches,
        observations,
    })
}

fn touch_one(
    mover: &ArmMover,
    plan: &TouchPlan,
    index: usize,
    mark: [f64; 2],
) -> Result<Touch, CalibrationError> {
    let touch = press(mover, plan, index, mark)?;
    lift(mover, plan, index, mark)?;
    Ok(touch)
}

/// Above `mark`, the gripper pointing down, the guess's `above` over the top.
fn above(plan: &TouchPlan, mark: [f64; 2]) -> (Isometry3<f64>, Vector3<f64>, Vector3<f64>) {
    let on_guess = (plan.guess * Point3::new(mark[0], mark[1], 0.0)).coords;
    let up = plan.guess.rotation * Vector3::z();
    (tip_pose(on_guess + up * plan.above, plan), on_guess, up)
}

/// Back up clear of the table over `mark`.
pub fn lift(
    mover: &ArmMover,
    plan: &TouchPlan,
    index: usize,
    mark: [f64; 2],
) -> Result<(), CalibrationError> {
    let (start, _, _) = above(plan, mark);
    let q_up = mover.solve(&start, &mover.q()?, &format!("touch point {index}"))?;
    mover.move_to(&q_up)
}

/// Come down onto `mark` until the fingertips stop on the table, and stay there pressing
/// lightly: the touch.
pub fn press(
    mover: &ArmMover,
    plan: &TouchPlan,
    index: usize,
    mark: [f64; 2],
) -> Result<Touch, CalibrationError> {
    let (start, on_guess, up) = above(plan, mark);
    let end = tip_pose(on_guess - up * plan.below, plan);
    let what = format!("touch point {index}");
    let q0 = mover.solve(&start, &mover.q()?, &what)?;
    mover.move_to(&q0)?;
    mover.pause(Duration::from_millis(300))?;
    let (handle, line) = mover.start_line(&start, &end, plan.speed, &mover.q()?, &what)?;
    let began = mover.clock.now();
    let no_contact = |reason: String| CalibrationError::NoContact {
        index,
        x: mark[0],
        y: mark[1],
        reason,
    };
    // Watch the descent: the commanded fingertip height at the time, against the measured.
    let contact = loop {
        mover.pause(Duration::from_millis(10))?;
        let elapsed = mover.clock.now().saturating_sub(began);
        let commanded = commanded_at(mover, &line, elapsed, plan)?;
        let tip = fingertip(&mover.tip()?, plan);
        let lag = (tip - commanded).dot(&up);
        if lag > plan.contact_lag {
            handle.cancel()?;
            break true;
        }
        match handle.status() {
            MotionStatus::Running => {}
            MotionStatus::Succeeded => break false,
            MotionStatus::Cancelled => return Err(no_contact("the descent was cancelled".into())),
            MotionStatus::Failed(e) => return Err(e.into()),
        }
    };
    if !contact {
        return Err(no_contact(format!(
            "nothing stopped the fingertips down to {:.0} mm below the guessed table top; lower the guess or search deeper",
            plan.below * 1e3
        )));
    }
    mover.arm.stop()?;
    mover.pause(Duration::from_millis(300))?;
    let point = fingertip(&mover.tip()?, plan);
    Ok(Touch {
        mark,
        point: [point.x, point.y, point.z],
        below_guess: (point - on_guess).dot(&up),
    })
}

/// The fingertip the line trajectory commands `elapsed` after its start.
fn commanded_at(
    mover: &ArmMover,
    line: &teamtree_hal::JointTrajectory,
    elapsed: Duration,
    plan: &TouchPlan,
) -> Result<Vector3<f64>, CalibrationError> {
    let i = line
        .points
        .partition_point(|p| p.time_from_start <= elapsed)
        .saturating_sub(1)
        .min(line.points.len().saturating_sub(1));
    let q = &line.points[i.min(line.points.len() - 1)].positions;
    Ok(fingertip(&mover.kin.fk(q)?, plan))
}

//! A camera on the arm (eye in hand) from a fixed board: plan arm poses that keep the whole
//! board in view and within reach, move through them, pair each pose's forward kinematics with
//! the board's corners seen, and hand the views to `calibrate_camera` (PnP per view, Park-Martin
//! hand-eye, then the joint refinement).
//!
//! The pose set is chosen for a well-conditioned problem: views from several tilts and
//! azimuths around the board's normal and rolled about the optical axis, so the relative
//! rotations between views turn about axes in every direction. [`conditioning`] measures that
//! (the spread of those axes); a set that turns about one axis only is refused.

use std::time::Duration;

use teamtree_hal::{Camera, CameraIntrinsics};
use teamtree_kinematics::calibrate::{CameraObservations, HandEyeView};
use teamtree_kinematics::nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use teamtree_kinematics::PoseEntry;
use teamtree_perception::{BoardDetector, BoardSpec, BoardView};

use crate::fixed_camera::intrinsics_of;
use crate::motion::ArmMover;
use crate::CalibrationError;

/// Where the views are taken from.
#[derive(Debug, Clone)]
pub struct HandEyePlan {
    /// The board frame in the arm's base (a guess within a few centimetres is enough).
    pub board_in_base: Isometry3<f64>,
    /// The camera's optical frame in the arm's tip link as believed (the URDF's mount).
    pub camera_in_tip: Isometry3<f64>,
    /// Distances from the camera to the board's centre tried (m): far enough that the whole
    /// board stays in view when the line of sight tilts.
    pub distances: Vec<f64>,
    /// Angles of the line of sight from the board's normal (degrees).
    pub tilts_deg: Vec<f64>,
    /// Directions around the normal per tilt.
    pub azimuths: usize,
    /// Turn of the camera about its optical axis, alternating per view (degrees).
    pub roll_deg: f64,
    /// Every board corner must project at least this far inside the image (pixels).
    pub margin_px: f64,
    /// Stop planning at this many views.
    pub max_views: usize,
}

impl HandEyePlan {
    pub fn new(board_in_base: Isometry3<f64>, camera_in_tip: Isometry3<f64>) -> HandEyePlan {
        HandEyePlan {
            board_in_base,
            camera_in_tip,
            distances: vec![0.7, 0.8],
            tilts_deg: vec![0.0, 15.0, 28.0],
            azimuths: 6,
            roll_deg: 20.0,
            margin_px: 8.0,
            max_views: 10,
        }
    }
}

/// One planned view: the joints, and where the camera will be.
#[derive(Debug, Clone)]
pub struct PlannedView {
    pub q: Vec<f64>,
    pub camera_in_base: Isometry3<f64>,
}

/// How well a pose set constrains hand-eye: the relative rotations' axes (scaled by their
/// angles) spread over all three directions. `ratio` = smallest / largest singular value of
/// that spread (0 = every turn about one axis: degenerate; 1 = evenly spread).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    pub ratio: f64,
    /// Largest relative rotation between two views (degrees).
    pub max_angle_deg: f64,
}

/// The conditioning of the relative rotations between every pair of `poses` (tip in base).
pub fn conditioning(poses: &[Isometry3<f64>]) -> Conditioning {
    let mut m = Matrix3::zeros();
    let mut max_angle = 0.0f64;
    for i in 0..poses.len() {
        for j in i + 1..poses.len() {
            let r = poses[i].rotation.inverse() * poses[j].rotation;
            let v = r.scaled_axis();
            max_angle = max_angle.max(v.norm());
            m += v * v.transpose();
        }
    }
    let sv = m.symmetric_eigenvalues();
    let (lo, hi) = sv.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
        (lo.min(v), hi.max(v))
    });
    Conditioning {
        ratio: if hi > 0.0 {
            (lo.max(0.0) / hi).sqrt()
        } else {
            0.0
        },
        max_angle_deg: max_angle.to_degrees(),
    }
}

/// The camera pose looking at `target` from `eye`, image "down" toward `down` where possible,
/// then turned `roll` about its optical axis (OpenCV optical frame: z forward, y down).
fn look_at(
    eye: Vector3<f64>,
    target: Vector3<f64>,
    down: Vector3<f64>,
    roll: f64,
) -> Isometry3<f64> {
    let z = (target - eye).normalize();
    let mut y = down - z * down.dot(&z);
    if y.norm() < 1e-6 {
        y = z.cross(&Vector3::x()).cross(&z);
    }
    let y = y.normalize();
    let x = y.cross(&z);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        Translation3::from(eye),
        UnitQuaternion::from_rotation_matrix(&r),
    ) * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll)
}

/// Whether every board corner projects inside the image with `margin` pixels to spare.
fn board_in_view(
    camera_in_base: &Isometry3<f64>,
    board_in_base: &Isometry3<f64>,
    corners: &[[f64; 3]],
    k: &CameraIntrinsics,
    margin: f64,
) -> bool {
    let to_camera = camera_in_base.inverse() * board_in_base;
    corners.iter().all(|c| {
        let p = to_camera * Point3::from(*c);
        k.project([p.x, p.y, p.z]).is_some_and(|(u, v)| {
            u > margin && v > margin && u < k.width as f64 - margin && v < k.height as f64 - margin
        })
    })
}

/// Plan the views: every candidate that is reachable and keeps the board in view, nearest
/// first (joint distance from the one before), at most `plan.max_views`.
pub fn plan_views(
    mover: &ArmMover,
    plan: &HandEyePlan,
    board: &BoardSpec,
    k: &CameraIntrinsics,
) -> Result<(Vec<PlannedView>, Conditioning), CalibrationError> {
    let corners = board.all_corners();
    let b = plan.board_in_base;
    let centre = b.translation.vector;
    // The image's "down" along the board's -y: the board reads upright.
    let down = b.rotation * -Vector3::y();
    let mut candidates = Vec::new();
    let mut k_roll = 0usize;
    for &distance in &plan.distances {
        for &tilt in &plan.tilts_deg {
            let n = if tilt.abs() < 1e-9 {
                1
            } else {
                plan.azimuths.max(1)
            };
            for a in 0..n {
                // Azimuths of the two distances interleave.
                let az = (a as f64 + 0.5 * (distance != plan.distances[0]) as u8 as f64) / n as f64
                    * std::f64::consts::TAU;
                let t = tilt.to_radians();
                let dir =
                    b.rotation * Vector3::new(t.sin() * az.cos(), t.sin() * az.sin(), t.cos());
                let eye = centre + dir * distance;
                for sign in [1.0, -1.0] {
                    let half = if k_roll % 2 == 0 { 1.0 } else { 0.5 };
                    let roll = sign * plan.roll_deg.to_radians() * half;
                    candidates.push(look_at(eye, centre, down, roll));
                }
                k_roll += 1;
            }
        }
    }
    let total = candidates.len();
    let mut q = mover.q()?;
    let mut views: Vec<PlannedView> = Vec::new();
    let mut left: Vec<Isometry3<f64>> = candidates
        .into_iter()
        .filter(|c| board_in_view(c, &b, &corners, k, plan.margin_px))
        .collect();
    let in_view = left.len();
    while views.len() < plan.max_views && !left.is_empty() {
        // Of the candidates left, the reachable one nearest in joint space.
        let mut best: Option<(usize, Vec<f64>, f64)> = None;
        let mut unreachable = Vec::new();
        for (i, c) in left.iter().enumerate() {
            let tip = c * plan.camera_in_tip.inverse();
            match mover.solve(&tip, &q, "a hand-eye view") {
                Ok(sol) => {
                    let d: f64 = sol.iter().zip(&q).map(|(a, b)| (a - b).abs()).sum();
                    if best.as_ref().is_none_or(|(_, _, bd)| d < *bd) {
                        best = Some((i, sol, d));
                    }
                }
                Err(_) => unreachable.push(i),
            }
        }
        let Some((i, sol, _)) = best else { break };
        views.push(PlannedView {
            q: sol.clone(),
            camera_in_base: left[i],
        });
        q = sol;
        let mut drop = unreachable;
        drop.push(i);
        drop.sort_unstable();
        for j in drop.into_iter().rev() {
            left.remove(j);
        }
    }
    let tips: Vec<Isometry3<f64>> = views
        .iter()
        .map(|v| v.camera_in_base * plan.camera_in_tip.inverse())
        .collect();
    let c = conditioning(&tips);
    check_pose_set(views.len(), &c).map_err(|e| match e {
        CalibrationError::TooFew { what, got, needed, .. } => CalibrationError::TooFew {
            what,
            got,
            needed,
            hint: format!(
                "of {total} candidate views {in_view} keep the whole board in view and {} of those are reachable; put the board nearer the arm or the view distances farther",
                views.len()
            ),
        },
        e => e,
    })?;
    Ok((views, c))
}

/// Refuse a pose set hand-eye cannot solve well.
pub fn check_pose_set(n: usize, c: &Conditioning) -> Result<(), CalibrationError> {
    if n < 3 {
        return Err(CalibrationError::TooFew {
            what: "reachable hand-eye views with the whole board in view".into(),
            got: n,
            needed: 3,
            hint: "move the board closer to the arm, or change the view distance".into(),
        });
    }
    if c.ratio < 0.05 || c.max_angle_deg < 5.0 {
        return Err(CalibrationError::Degenerate {
            reason: format!(
                "the views turn about one axis only (spread {:.3}, largest turn {:.1} deg); add tilts or rolls",
                c.ratio, c.max_angle_deg
            ),
        });
    }
    Ok(())
}

/// What the views gave.
#[derive(Debug, Clone)]
pub struct HandEyeViews {
    pub observations: CameraObservations,
    /// Views taken, and kept (the board found in them).
    pub taken: usize,
    pub kept: usize,
    /// The board corners common to every kept view.
    pub corners: usize,
    pub conditioning: Conditioning,
    /// The board views themselves (for intrinsics from the board).
    pub views: Vec<BoardView>,
}

/// Move through `planned`, take a frame at each once the arm has settled, find the board.
#[allow(clippy::too_many_arguments)]
pub fn collect_views(
    mover: &ArmMover,
    camera: &dyn Camera,
    detector: &BoardDetector,
    planned: &[PlannedView],
    frame: &str,
    settle: Duration,
    mut progress: impl FnMut(usize, usize),
) -> Result<HandEyeViews, CalibrationError> {
    let mut seen: Vec<(Isometry3<f64>, BoardView)> = Vec::new();
    let mut k = None;
    for (i, v) in planned.iter().enumerate() {
        mover.move_to(&v.q)?;
        mover.pause(settle)?;
        // A frame taken after the arm stopped: the next one after any already waiting.
        let _ = camera.next_frame(Duration::from_secs(5))?;
        let f = camera.next_frame(Duration::from_secs(5))?;
        k = Some(f.intrinsics);
        let tip = mover.tip()?;
        if let Ok(view) = detector.detect(&f, 4) {
            seen.push((tip, view));
        }
        progress(i + 1, planned.len());
    }
    let Some(k) = k else {
        return Err(CalibrationError::TooFew {
            what: "hand-eye views".into(),
            got: 0,
            needed: 3,
            hint: "plan more views".into(),
        });
    };
    let taken = planned.len();
    let (observations, corners) = common_corners(&seen, frame, mover.kin.tip_link(), &k)?;
    let tips: Vec<Isometry3<f64>> = seen.iter().map(|(t, _)| *t).collect();
    let c = conditioning(&tips);
    check_pose_set(seen.len(), &c)?;
    Ok(HandEyeViews {
        observations,
        taken,
        kept: seen.len(),
        corners,
        conditioning: c,
        views: seen.into_iter().map(|(_, v)| v).collect(),
    })
}

/// The observations over the corners every view saw.
fn common_corners(
    seen: &[(Isometry3<f64>, BoardView)],
    frame: &str,
    parent: &str,
    k: &CameraIntrinsics,
) -> Result<(CameraObservations, usize), CalibrationError> {
    let key = crate::fixed_camera::corner_key;
    let Some((_, first)) = seen.first() else {
        return Err(CalibrationError::TooFew {
            what: "hand-eye views showing the board".into(),
            got: 0,
            needed: 3,
            hint: "check the board is where the lab file says".into(),
        });
    };
    let target: Vec<[f64; 3]> = first
        .points
        .iter()
        .filter(|p| {
            seen.iter()
                .all(|(_, v)| v.points.iter().any(|q| key(q) == key(p)))
        })
        .copied()
        .collect();
    if target.len() < 8 {
        return Err(CalibrationError::TooFew {
            what: "board corners seen in every hand-eye view".into(),
            got: target.len(),
            needed: 8,
            hint: "keep the whole board in view (a larger view distance)".into(),
        });
    }
    let views = seen
        .iter()
        .map(|(tip, v)| HandEyeView {
            arm_pose: PoseEntry::of(tip),
            pixels: target
                .iter()
                .filter_map(|p| {
                    v.points
                        .iter()
                        .position(|q| key(q) == key(p))
                        .map(|i| v.pixels[i])
                })
                .collect(),
        })
        .collect();
    let n = target.len();
    Ok((
        CameraObservations {
            frame: frame.to_string(),
            parent: parent.to_string(),
            intrinsics: intrinsics_of(k),
            markers: None,
            target: Some(target),
            views: Some(views),
            noise: None,
        },
        n,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turned(axis: Vector3<f64>, deg: f64) -> Isometry3<f64> {
        Isometry3::new(Vector3::new(0.6, 0.1, 0.2), axis * deg.to_radians())
    }

    #[test]
    fn turns_about_one_axis_are_refused_and_varied_ones_pass() {
        let one_axis: Vec<_> = [0.0, 10.0, 20.0, 30.0]
            .iter()
            .map(|d| turned(Vector3::z(), *d))
            .collect();
        let c = conditioning(&one_axis);
        assert!(
            c.ratio < 1e-6 && (c.max_angle_deg - 30.0).abs() < 1e-6,
            "{c:?}"
        );
        let e = check_pose_set(one_axis.len(), &c).expect_err("degenerate");
        assert!(e.to_string().contains("one axis only"), "{e}");

        let varied = vec![
            turned(Vector3::z(), 0.0),
            turned(Vector3::x(), 20.0),
            turned(Vector3::y(), 20.0),
            turned(Vector3::new(1.0, 1.0, 1.0).normalize(), 25.0),
        ];
        let c = conditioning(&varied);
        assert!(c.ratio > 0.3, "{c:?}");
        check_pose_set(varied.len(), &c).expect("well conditioned");

        let e = check_pose_set(2, &c).expect_err("too few");
        assert!(
            matches!(
                e,
                CalibrationError::TooFew {
                    got: 2,
                    needed: 3,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn look_at_puts_the_target_on_the_optical_axis_with_the_image_down_as_asked() {
        let eye = Vector3::new(0.8, 0.0, 0.5);
        let target = Vector3::new(0.85, 0.0, -0.2);
        let c = look_at(eye, target, -Vector3::x(), 0.0);
        let t = c.inverse() * Point3::from(target);
        assert!(t.x.abs() < 1e-9 && t.y.abs() < 1e-9 && t.z > 0.0, "{t}");
        // Image down (optical +y) along -x of the world, as far as the view allows.
        let down = c.rotation * Vector3::y();
        assert!(down.dot(&-Vector3::x()) > 0.99, "{down}");
    }
}

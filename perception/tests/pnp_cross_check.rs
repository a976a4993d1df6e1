//! Our PnP (`teamtree_kinematics::calibrate::solve_pnp`, the camera calibration of `teamtree
//! calibrate camera`) against OpenCV's `solvePnP` (iterative, Levenberg-Marquardt) on the same
//! observations: a printed board on the table (100 corners on one plane) and loose markers in
//! 3D, seen by a Kinect-like camera with pixel noise. Both are scored against the true camera
//! pose; ours must be as good as OpenCV's (within 10 % and 0.2 mm / 0.02 degrees), and the two
//! must land on the same minimum (within a micrometre).

use opencv::calib3d;
use opencv::core::{Mat, Point2d, Point3d, Vector};
use opencv::prelude::*;
use teamtree_kinematics::calibrate::{solve_pnp, Intrinsics};
use teamtree_kinematics::nalgebra::{
    Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3,
};
use teamtree_kinematics::Rng;

const K: Intrinsics = Intrinsics {
    fx: 600.0,
    fy: 600.0,
    cx: 320.0,
    cy: 240.0,
};

/// The camera 0.55 m above and in front of the table, looking down at its middle.
fn camera_truth() -> Isometry3<f64> {
    let (eye, at) = (Point3::new(0.45, 0.05, 0.35), Point3::new(0.8, 0.0, -0.2));
    let z = (at - eye).normalize();
    let x = z.cross(&Vector3::z()).normalize();
    let y = z.cross(&x);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        Translation3::from(eye.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// Points (the board's 100 corners on the table plane, or 40 loose markers in 3D) and their
/// pixels with `px` pixels of noise.
fn scene(seed: u64, planar: bool, px: f64) -> (Vec<Point3<f64>>, Vec<Point2<f64>>) {
    let mut rng = Rng::new(seed);
    let world_to_camera = camera_truth().inverse();
    let mut pts = Vec::new();
    if planar {
        for i in 0..25 {
            let c = Point3::new(
                0.6 + 0.1 * (i % 5) as f64,
                -0.2 + 0.1 * (i / 5) as f64,
                -0.2,
            );
            for (dx, dy) in [(-0.03, 0.03), (0.03, 0.03), (0.03, -0.03), (-0.03, -0.03)] {
                pts.push(c + Vector3::new(dx, dy, 0.0));
            }
        }
    } else {
        while pts.len() < 40 {
            let p = Point3::new(
                rng.range_f64(0.55, 1.1),
                rng.range_f64(-0.35, 0.35),
                rng.range_f64(-0.25, 0.05),
            );
            let seen = K
                .project(&(world_to_camera * p))
                .is_some_and(|q| q.x > 0.0 && q.x < 640.0 && q.y > 0.0 && q.y < 480.0);
            if seen {
                pts.push(p);
            }
        }
    }
    let pix = pts
        .iter()
        .map(|p| {
            let q = K.project(&(world_to_camera * p)).expect("in front");
            q + Vector2::new(rng.normal(), rng.normal()) * px
        })
        .collect();
    (pts, pix)
}

/// OpenCV's camera pose (in the points' frame) from the same observations.
fn opencv_pnp(pts: &[Point3<f64>], pix: &[Point2<f64>]) -> Isometry3<f64> {
    let object: Vector<Point3d> = pts.iter().map(|p| Point3d::new(p.x, p.y, p.z)).collect();
    let image: Vector<Point2d> = pix.iter().map(|q| Point2d::new(q.x, q.y)).collect();
    let k = Mat::from_slice_2d(&[[K.fx, 0.0, K.cx], [0.0, K.fy, K.cy], [0.0, 0.0, 1.0]])
        .expect("camera matrix");
    let (mut rvec, mut tvec) = (Mat::default(), Mat::default());
    let ok = calib3d::solve_pnp(
        &object,
        &image,
        &k,
        &Mat::default(),
        &mut rvec,
        &mut tvec,
        false,
        calib3d::SOLVEPNP_ITERATIVE,
    )
    .expect("solvePnP");
    assert!(ok, "OpenCV found no pose");
    let v = |m: &Mat, i: i32| *m.at::<f64>(i).expect("a value");
    let r = Vector3::new(v(&rvec, 0), v(&rvec, 1), v(&rvec, 2));
    let t = Vector3::new(v(&tvec, 0), v(&tvec, 1), v(&tvec, 2));
    // OpenCV maps the points into the camera; the pose of the camera is its inverse.
    Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(r)).inverse()
}

/// Position (m) and rotation (rad) error against the truth.
fn error(got: &Isometry3<f64>) -> (f64, f64) {
    let truth = camera_truth();
    let dp = (got.translation.vector - truth.translation.vector).norm();
    let dr = got.rotation.angle_to(&truth.rotation);
    (dp, dr)
}

/// Mean and worst position error (m), mean and worst rotation error (rad).
type Stats = (f64, f64, f64, f64);

/// Mean and worst (position, rotation) errors over 20 seeds, ours and OpenCV's, and the
/// largest distance between the two solutions (m, rad).
fn compare(planar: bool, px: f64) -> ([Stats; 2], (f64, f64)) {
    let mut ours = Vec::new();
    let mut theirs = Vec::new();
    let mut apart = (0.0f64, 0.0f64);
    for seed in 1..=20 {
        let (pts, pix) = scene(seed, planar, px);
        let fit = solve_pnp(&pts, &pix, &K).expect("our PnP");
        let cv = opencv_pnp(&pts, &pix);
        ours.push(error(&fit.camera_pose));
        theirs.push(error(&cv));
        apart.0 = apart
            .0
            .max((fit.camera_pose.translation.vector - cv.translation.vector).norm());
        apart.1 = apart.1.max(fit.camera_pose.rotation.angle_to(&cv.rotation));
    }
    let stats = |e: &[(f64, f64)]| {
        let n = e.len() as f64;
        (
            e.iter().map(|x| x.0).sum::<f64>() / n,
            e.iter().map(|x| x.0).fold(0.0, f64::max),
            e.iter().map(|x| x.1).sum::<f64>() / n,
            e.iter().map(|x| x.1).fold(0.0, f64::max),
        )
    };
    ([stats(&ours), stats(&theirs)], apart)
}

#[test]
fn our_pnp_is_as_good_as_opencvs_on_the_same_observations() {
    for planar in [true, false] {
        let what = if planar {
            "board on the table (100 corners)"
        } else {
            "40 loose markers in 3D"
        };
        // Without noise both find the camera exactly.
        let ([exact_ours, exact_cv], _) = compare(planar, 0.0);
        assert!(
            exact_ours.1 < 1e-6 && exact_cv.1 < 1e-6,
            "{what}, no noise: {exact_ours:?} vs {exact_cv:?}"
        );
        let ([ours, cv], apart) = compare(planar, 1.0);
        println!(
            "FIGURES pnp {what}, 1 px noise, 20 seeds: ours mean {:.2} mm (worst {:.2}) {:.3} deg (worst {:.3}); OpenCV solvePnP mean {:.2} mm (worst {:.2}) {:.3} deg (worst {:.3}); the two solutions at most {:.1e} m, {:.1e} deg apart",
            ours.0 * 1e3,
            ours.1 * 1e3,
            ours.2.to_degrees(),
            ours.3.to_degrees(),
            cv.0 * 1e3,
            cv.1 * 1e3,
            cv.2.to_degrees(),
            cv.3.to_degrees(),
            apart.0,
            apart.1.to_degrees()
        );
        // Both reach the same least-squares minimum.
        assert!(
            apart.0 < 1e-6 && apart.1 < 1e-4f64.to_radians(),
            "{what}: the solutions differ by {apart:?}"
        );
        assert!(
            ours.0 <= cv.0 * 1.1 + 2e-4 && ours.2 <= cv.2 * 1.1 + 0.02f64.to_radians(),
            "{what}: ours {ours:?} vs OpenCV {cv:?}"
        );
    }
}

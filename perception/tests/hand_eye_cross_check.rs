//! Our hand-eye calibration (a camera on the wrist: `teamtree_kinematics::calibrate::hand_eye`,
//! Park-Martin, and `refine_hand_eye`, the bundle adjustment `teamtree calibrate camera` runs
//! after it) against OpenCV's `calibrateHandEye` (Tsai, Park, Horaud, Andreff, Daniilidis) on
//! the same observations: 20 views of a 9 x 7 board (4 cm) from a wrist camera, with arm noise
//! (1 mm, 0.05 degrees at the mount) and 1 px pixel noise; the board's pose in each view from
//! our PnP, handed to both. Scored against the true camera-in-mount pose. Our closed form must
//! land where OpenCV's Park does (the same method), and the refinement, which also uses the
//! pixels, must be at least as good as the best of OpenCV's five.

use opencv::calib3d;
use opencv::core::{Mat, Vector};
use opencv::prelude::*;
use teamtree_kinematics::calibrate::{
    hand_eye, refine_hand_eye, solve_pnp, HandEyeNoise, Intrinsics,
};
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

fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// The camera in the mount link (what the calibration finds).
fn x_truth() -> Isometry3<f64> {
    pose([0.03, -0.05, 0.08], [0.1, -0.05, 1.6])
}

/// The board in the base.
fn board_truth() -> Isometry3<f64> {
    pose([0.75, 0.05, -0.2], [0.0, 0.0, 0.4])
}

fn board_points() -> Vec<Point3<f64>> {
    (0..63)
        .map(|i| Point3::new(0.04 * (i % 9) as f64, 0.04 * (i / 9) as f64, 0.0))
        .collect()
}

fn noise3(rng: &mut Rng, sigma: f64) -> Vector3<f64> {
    Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sigma
}

/// An OpenCV-convention camera at `eye` looking at `at`, rolled by `roll`.
fn look_at(eye: Point3<f64>, at: Point3<f64>, roll: f64) -> Isometry3<f64> {
    let z = (at - eye).normalize();
    let x = z.cross(&Vector3::z()).normalize();
    let y = z.cross(&x);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        Translation3::from(eye.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    ) * UnitQuaternion::from_euler_angles(0.0, 0.0, roll)
}

/// 20 views: the noisy mount pose in the base and the noisy pixels of the board.
fn views(seed: u64, mm: f64, arm_deg: f64, px: f64) -> Vec<(Isometry3<f64>, Vec<Point2<f64>>)> {
    let mut rng = Rng::new(seed);
    let center = board_truth() * Point3::new(0.16, 0.12, 0.0);
    let board = board_points();
    (0..20)
        .map(|_| {
            let tilt = rng.range_f64(10f64.to_radians(), 45f64.to_radians());
            let az = rng.range_f64(0.0, std::f64::consts::TAU);
            let dir = Vector3::new(tilt.sin() * az.cos(), tilt.sin() * az.sin(), tilt.cos());
            let eye = center + dir * rng.range_f64(0.4, 0.55);
            let at = center + noise3(&mut rng, 0.02);
            let camera = look_at(eye, at, rng.range_f64(-1.5, 1.5));
            let mount = camera * x_truth().inverse();
            let noisy_mount = Translation3::from(noise3(&mut rng, mm * 1e-3))
                * mount
                * UnitQuaternion::from_scaled_axis(noise3(&mut rng, arm_deg.to_radians()));
            let camera_t_board = camera.inverse() * board_truth();
            let pixels = board
                .iter()
                .map(|p| {
                    let q = K.project(&(camera_t_board * p)).expect("in front");
                    q + Vector2::new(rng.normal(), rng.normal()) * px
                })
                .collect();
            (noisy_mount, pixels)
        })
        .collect()
}

fn rotation_mat(r: &UnitQuaternion<f64>) -> Mat {
    let m = r.to_rotation_matrix().into_inner();
    Mat::from_slice_2d(&[
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ])
    .expect("a 3x3 matrix")
}

fn translation_mat(t: &Vector3<f64>) -> Mat {
    Mat::from_slice_2d(&[[t.x], [t.y], [t.z]]).expect("a 3x1 matrix")
}

/// OpenCV's camera-in-mount from the mount poses (gripper to base) and the board poses in the
/// camera (target to camera).
fn opencv_hand_eye(
    mounts: &[Isometry3<f64>],
    seen: &[Isometry3<f64>],
    method: calib3d::HandEyeCalibrationMethod,
) -> Isometry3<f64> {
    let rs = |p: &[Isometry3<f64>]| -> Vector<Mat> {
        p.iter().map(|x| rotation_mat(&x.rotation)).collect()
    };
    let ts = |p: &[Isometry3<f64>]| -> Vector<Mat> {
        p.iter()
            .map(|x| translation_mat(&x.translation.vector))
            .collect()
    };
    let (mut r, mut t) = (Mat::default(), Mat::default());
    calib3d::calibrate_hand_eye(
        &rs(mounts),
        &ts(mounts),
        &rs(seen),
        &ts(seen),
        &mut r,
        &mut t,
        method,
    )
    .expect("calibrateHandEye");
    let at = |m: &Mat, i: i32, j: i32| *m.at_2d::<f64>(i, j).expect("a value");
    let rot = Matrix3::from_fn(|i, j| at(&r, i as i32, j as i32));
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&rot));
    Isometry3::from_parts(
        Translation3::new(at(&t, 0, 0), at(&t, 1, 0), at(&t, 2, 0)),
        rot,
    )
}

fn error(got: &Isometry3<f64>) -> (f64, f64) {
    let truth = x_truth();
    (
        (got.translation.vector - truth.translation.vector).norm(),
        got.rotation.angle_to(&truth.rotation),
    )
}

const OPENCV: [(&str, calib3d::HandEyeCalibrationMethod); 5] = [
    (
        "Tsai",
        calib3d::HandEyeCalibrationMethod::CALIB_HAND_EYE_TSAI,
    ),
    (
        "Park",
        calib3d::HandEyeCalibrationMethod::CALIB_HAND_EYE_PARK,
    ),
    (
        "Horaud",
        calib3d::HandEyeCalibrationMethod::CALIB_HAND_EYE_HORAUD,
    ),
    (
        "Andreff",
        calib3d::HandEyeCalibrationMethod::CALIB_HAND_EYE_ANDREFF,
    ),
    (
        "Daniilidis",
        calib3d::HandEyeCalibrationMethod::CALIB_HAND_EYE_DANIILIDIS,
    ),
];

/// One method's mean position error (m) and mean rotation error (rad).
type Row = (String, f64, f64);

/// Per method (ours closed form, ours refined, then OpenCV's five): mean position error (m)
/// and mean rotation error (rad) over `seeds`; and how far our closed form lies from OpenCV's
/// Park at most (m, rad).
fn compare(seeds: std::ops::RangeInclusive<u64>, noise: (f64, f64, f64)) -> (Vec<Row>, (f64, f64)) {
    let names: Vec<String> = ["ours (Park-Martin)", "ours refined"]
        .iter()
        .map(|s| s.to_string())
        .chain(OPENCV.iter().map(|(n, _)| format!("OpenCV {n}")))
        .collect();
    let mut sums = vec![(0.0, 0.0); names.len()];
    let mut apart = (0.0f64, 0.0f64);
    let n = seeds.clone().count() as f64;
    let board = board_points();
    for seed in seeds {
        let v = views(seed, noise.0, noise.1, noise.2);
        let mounts: Vec<Isometry3<f64>> = v.iter().map(|x| x.0).collect();
        let pixels: Vec<Vec<Point2<f64>>> = v.iter().map(|x| x.1.clone()).collect();
        let seen: Vec<Isometry3<f64>> = pixels
            .iter()
            .map(|px| {
                solve_pnp(&board, px, &K)
                    .expect("pnp")
                    .camera_pose
                    .inverse()
            })
            .collect();
        let linear = hand_eye(&mounts, &seen).expect("hand-eye");
        let refined = refine_hand_eye(
            &linear,
            &mounts,
            &board,
            &pixels,
            &K,
            &HandEyeNoise::default(),
        )
        .expect("refine");
        let mut got = vec![linear.camera_in_mount, refined.fit.camera_in_mount];
        got.extend(
            OPENCV
                .iter()
                .map(|(_, m)| opencv_hand_eye(&mounts, &seen, *m)),
        );
        for (s, g) in sums.iter_mut().zip(&got) {
            let (p, r) = error(g);
            s.0 += p / n;
            s.1 += r / n;
        }
        let park = &got[3];
        apart.0 = apart
            .0
            .max((got[0].translation.vector - park.translation.vector).norm());
        apart.1 = apart.1.max(got[0].rotation.angle_to(&park.rotation));
    }
    (
        names
            .into_iter()
            .zip(sums)
            .map(|(n, (p, r))| (n, p, r))
            .collect(),
        apart,
    )
}

#[test]
fn our_hand_eye_is_as_good_as_opencvs_on_the_same_observations() {
    // Without noise every method finds the camera exactly.
    let (exact, _) = compare(1..=3, (0.0, 0.0, 0.0));
    for (name, p, r) in &exact {
        assert!(
            *p < 1e-5 && *r < 1e-5,
            "{name} without noise: {p} m, {r} rad"
        );
    }
    let (rows, apart) = compare(1..=10, (1.0, 0.05, 1.0));
    let line: Vec<String> = rows
        .iter()
        .map(|(n, p, r)| format!("{n} {:.2} mm {:.3} deg", p * 1e3, r.to_degrees()))
        .collect();
    println!(
        "FIGURES hand-eye, 20 views of a 9x7 board, 1 mm + 0.05 deg arm noise, 1 px, 10 seeds, mean error: {}; ours (Park-Martin) vs OpenCV Park at most {:.1e} m, {:.1e} deg apart",
        line.join("; "),
        apart.0,
        apart.1.to_degrees()
    );
    // The same closed form lands on the same answer.
    assert!(
        apart.0 < 1e-4 && apart.1 < 0.01f64.to_radians(),
        "{apart:?}"
    );
    // The refinement is at least as good as the best of OpenCV's five.
    let refined = &rows[1];
    let best_p = rows[2..].iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    let best_r = rows[2..].iter().map(|x| x.2).fold(f64::INFINITY, f64::min);
    assert!(
        refined.1 <= best_p * 1.1 + 1e-4 && refined.2 <= best_r * 1.1 + 0.01f64.to_radians(),
        "{rows:?}"
    );
}

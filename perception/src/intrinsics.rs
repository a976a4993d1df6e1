//! Camera intrinsics from views of a calibration board (OpenCV `calibrateCamera`), for a camera
//! whose CameraInfo is missing or wrong. Undistorted images are assumed (ROS `image_rect`
//! topics): the distortion is held at zero.

use opencv::calib3d;
use opencv::core::{Mat, Point2f, Point3f, Size, TermCriteria, Vector, CV_64F};
use opencv::prelude::*;
use teamtree_hal::CameraIntrinsics;

use crate::board::BoardView;
use crate::error::Stage;
use crate::PerceptionError;

/// What the board views may change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntrinsicsFit {
    /// Only the focal length (square pixels, principal point at the image centre): what one
    /// oblique view of a flat board can tell.
    FocalOnly,
    /// fx, fy, cx, cy: needs views from several directions.
    Pinhole,
}

/// Intrinsics from `views` of `width` x `height` images, and the RMS reprojection error
/// (pixels). A view with fewer than 4 corners is skipped.
pub fn intrinsics_from_board(
    views: &[BoardView],
    width: u32,
    height: u32,
    fit: IntrinsicsFit,
) -> Result<(CameraIntrinsics, f64), PerceptionError> {
    let mut object: Vector<Vector<Point3f>> = Vector::new();
    let mut image: Vector<Vector<Point2f>> = Vector::new();
    for v in views.iter().filter(|v| v.points.len() >= 4) {
        object.push(
            v.points
                .iter()
                .map(|p| Point3f::new(p[0] as f32, p[1] as f32, p[2] as f32))
                .collect(),
        );
        image.push(
            v.pixels
                .iter()
                .map(|p| Point2f::new(p[0] as f32, p[1] as f32))
                .collect(),
        );
    }
    let needed = match fit {
        IntrinsicsFit::FocalOnly => 1,
        IntrinsicsFit::Pinhole => 3,
    };
    if object.len() < needed {
        return Err(PerceptionError::BadConfig {
            field: "board views".into(),
            reason: format!(
                "{} views with 4+ board corners; {fit:?} intrinsics need {needed}",
                object.len()
            ),
        });
    }
    // Start from a 60-degree horizontal view with the principal point at the centre.
    let f0 = width as f64 / 2.0 / 30f64.to_radians().tan();
    let mut k = Mat::eye(3, 3, CV_64F)
        .at("camera matrix")?
        .to_mat()
        .at("camera matrix")?;
    *k.at_2d_mut::<f64>(0, 0).at("fx")? = f0;
    *k.at_2d_mut::<f64>(1, 1).at("fy")? = f0;
    *k.at_2d_mut::<f64>(0, 2).at("cx")? = (width as f64 - 1.0) / 2.0;
    *k.at_2d_mut::<f64>(1, 2).at("cy")? = (height as f64 - 1.0) / 2.0;
    let mut dist = Mat::zeros(5, 1, CV_64F)
        .at("distortion")?
        .to_mat()
        .at("distortion")?;
    let mut flags = calib3d::CALIB_USE_INTRINSIC_GUESS
        | calib3d::CALIB_ZERO_TANGENT_DIST
        | calib3d::CALIB_FIX_K1
        | calib3d::CALIB_FIX_K2
        | calib3d::CALIB_FIX_K3;
    if fit == IntrinsicsFit::FocalOnly {
        flags |= calib3d::CALIB_FIX_PRINCIPAL_POINT | calib3d::CALIB_FIX_ASPECT_RATIO;
    }
    let mut rvecs: Vector<Mat> = Vector::new();
    let mut tvecs: Vector<Mat> = Vector::new();
    let criteria = TermCriteria::new(
        opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS,
        100,
        1e-10,
    )
    .at("calibration criteria")?;
    let rms = calib3d::calibrate_camera(
        &object,
        &image,
        Size::new(width as i32, height as i32),
        &mut k,
        &mut dist,
        &mut rvecs,
        &mut tvecs,
        flags,
        criteria,
    )
    .at("calibrate camera")?;
    let get = |i: i32, j: i32| -> Result<f64, PerceptionError> {
        k.at_2d::<f64>(i, j).copied().at("read camera matrix")
    };
    Ok((
        CameraIntrinsics {
            width,
            height,
            fx: get(0, 0)?,
            fy: get(1, 1)?,
            cx: get(0, 2)?,
            cy: get(1, 2)?,
        },
        rms,
    ))
}

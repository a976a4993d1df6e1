//! Synthetic frames with known answers, drawn with OpenCV: skin-colored blobs, glare, colored
//! objects and ArUco markers at known poses. Used by the tests and the benchmark.

use opencv::aruco;
use opencv::core::{self, Mat, Point, Point2f, Scalar, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use teamtree_hal::{CameraIntrinsics, ColorEncoding, ColorImage, DepthImage, Frame, Time};
use teamtree_kinematics::nalgebra::{Isometry3, Point3};

use crate::error::Stage;
use crate::image::{bgr_to_color, frame_to_bgr};
use crate::{MarkerDictionary, PerceptionError};

/// A Kinect-like skin tone (BGR) inside the default YCrCb range.
pub const SKIN_BGR: [u8; 3] = [120, 150, 210];
/// Specular glare: near-white.
pub const GLARE_BGR: [u8; 3] = [250, 252, 255];

/// Pinhole intrinsics with a 62° horizontal field of view (fx = 525 at 640 px).
pub fn intrinsics(width: u32, height: u32) -> CameraIntrinsics {
    let f = 525.0 * width as f64 / 640.0;
    CameraIntrinsics {
        width,
        height,
        fx: f,
        fy: f,
        cx: (width as f64 - 1.0) / 2.0,
        cy: (height as f64 - 1.0) / 2.0,
    }
}

/// A uniform bgr8 frame, with a uniform depth image when `depth_mm` is given.
pub fn blank_frame(width: u32, height: u32, bgr: [u8; 3], depth_mm: Option<u16>) -> Frame {
    let n = width as usize * height as usize;
    let mut data = Vec::with_capacity(n * 3);
    for _ in 0..n {
        data.extend_from_slice(&bgr);
    }
    Frame {
        stamp: Time::ZERO,
        frame_id: "synthetic_optical_frame".into(),
        color: ColorImage {
            width,
            height,
            encoding: ColorEncoding::Bgr8,
            data,
        },
        depth: depth_mm.map(|d| DepthImage {
            width,
            height,
            data: vec![d; n],
        }),
        intrinsics: intrinsics(width, height),
    }
}

fn scalar(bgr: [u8; 3]) -> Scalar {
    Scalar::new(bgr[0] as f64, bgr[1] as f64, bgr[2] as f64, 0.0)
}

fn edit(
    frame: &mut Frame,
    f: impl FnOnce(&mut Mat) -> Result<(), PerceptionError>,
) -> Result<(), PerceptionError> {
    let mut m = frame_to_bgr(frame)?;
    f(&mut m)?;
    frame.color = bgr_to_color(&m)?;
    Ok(())
}

/// A filled disk of `bgr` at pixel `center`; with `depth_mm`, the depth image reads that inside
/// the disk.
pub fn draw_disk(
    frame: &mut Frame,
    center: (i32, i32),
    radius: i32,
    bgr: [u8; 3],
    depth_mm: Option<u16>,
) -> Result<(), PerceptionError> {
    edit(frame, |m| {
        imgproc::circle(
            m,
            Point::new(center.0, center.1),
            radius,
            scalar(bgr),
            -1,
            imgproc::LINE_8,
            0,
        )
        .at("draw disk")
    })?;
    if let (Some(d), Some(z)) = (frame.depth.as_mut(), depth_mm) {
        let w = d.width as i32;
        let r2 = (radius * radius) as i64;
        for y in (center.1 - radius).max(0)..=(center.1 + radius).min(d.height as i32 - 1) {
            for x in (center.0 - radius).max(0)..=(center.0 + radius).min(w - 1) {
                let (dx, dy) = ((x - center.0) as i64, (y - center.1) as i64);
                if dx * dx + dy * dy <= r2 {
                    d.data[(y * w + x) as usize] = z;
                }
            }
        }
    }
    Ok(())
}

/// A filled axis-aligned rectangle (x, y, width, height) of `bgr`.
pub fn draw_rect(
    frame: &mut Frame,
    rect: (i32, i32, i32, i32),
    bgr: [u8; 3],
) -> Result<(), PerceptionError> {
    edit(frame, |m| {
        imgproc::rectangle(
            m,
            core::Rect::new(rect.0, rect.1, rect.2, rect.3),
            scalar(bgr),
            -1,
            imgproc::LINE_8,
            0,
        )
        .at("draw rect")
    })
}

/// Marker `id` of `dictionary`, `length` metres on a side, drawn where the camera would see it
/// at `camera_from_marker` (the convention of [`crate::MarkerPose`]).
pub fn draw_marker(
    frame: &mut Frame,
    dictionary: MarkerDictionary,
    id: i32,
    length: f64,
    camera_from_marker: &Isometry3<f64>,
) -> Result<(), PerceptionError> {
    let dict = dictionary.get()?;
    let side = 400;
    let mut marker = Mat::default();
    aruco::draw_marker(&dict, id, side, &mut marker, 1).at("draw marker")?;
    let mut marker_bgr = Mat::default();
    imgproc::cvt_color(&marker, &mut marker_bgr, imgproc::COLOR_GRAY2BGR, 0).at("marker bgr")?;
    let h = length / 2.0;
    let k = frame.intrinsics;
    let mut dst: Vector<Point2f> = Vector::new();
    for (x, y) in [(-h, h), (h, h), (h, -h), (-h, -h)] {
        let p = camera_from_marker * Point3::new(x, y, 0.0);
        let (u, v) = k
            .project([p.x, p.y, p.z])
            .ok_or_else(|| PerceptionError::BadConfig {
                field: "camera_from_marker".into(),
                reason: "marker corner behind the camera".into(),
            })?;
        dst.push(Point2f::new(u as f32, v as f32));
    }
    // Pixel centres are at integer coordinates: the image's outer edges are at -0.5.
    let e = side as f32 - 0.5;
    let src: Vector<Point2f> = Vector::from_iter([
        Point2f::new(-0.5, -0.5),
        Point2f::new(e, -0.5),
        Point2f::new(e, e),
        Point2f::new(-0.5, e),
    ]);
    let hmat = imgproc::get_perspective_transform(&src, &dst, core::DECOMP_LU).at("homography")?;
    edit(frame, |m| {
        let size = Size::new(m.cols(), m.rows());
        imgproc::warp_perspective(
            &marker_bgr,
            m,
            &hmat,
            size,
            imgproc::INTER_LINEAR,
            core::BORDER_TRANSPARENT,
            Scalar::default(),
        )
        .at("warp marker")
    })
}

/// A cluttered frame for the benchmark: a gray table with wooden and colored objects, a hand
/// and a glare spot, with depth.
pub fn bench_frame(width: u32, height: u32) -> Result<Frame, PerceptionError> {
    let mut f = blank_frame(width, height, [90, 95, 100], Some(1200));
    let s = width as i32 / 64;
    draw_rect(&mut f, (4 * s, 30 * s / 2, 10 * s, 6 * s), [40, 90, 150])?;
    draw_rect(&mut f, (40 * s, 6 * s, 8 * s, 8 * s), [200, 60, 30])?;
    draw_disk(&mut f, (50 * s, 28 * s), 3 * s, [30, 30, 200], Some(1100))?;
    draw_disk(&mut f, (20 * s, 12 * s), 5 * s, SKIN_BGR, Some(900))?;
    draw_disk(&mut f, (30 * s, 30 * s), 2 * s, GLARE_BGR, None)?;
    Ok(f)
}

//! ArUco marker poses in the camera frame from the camera intrinsics.

use opencv::aruco;
use opencv::calib3d;
use opencv::core::{Mat, Point2f, Point3f, Ptr, Size, TermCriteria, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};
use teamtree_hal::Frame;
use teamtree_kinematics::nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};

use crate::error::Stage;
use crate::image::{camera_matrix, frame_view, shrink_factor, to_gray};
use crate::PerceptionError;

/// The dictionaries this crate names (OpenCV has more; these cover the usual printed sets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MarkerDictionary {
    #[serde(rename = "4x4_50")]
    Dict4x4_50,
    #[serde(rename = "5x5_100")]
    Dict5x5_100,
    #[serde(rename = "6x6_250")]
    Dict6x6_250,
    #[serde(rename = "apriltag_36h11")]
    AprilTag36h11,
}

impl MarkerDictionary {
    fn opencv(self) -> aruco::PREDEFINED_DICTIONARY_NAME {
        use aruco::PREDEFINED_DICTIONARY_NAME as P;
        match self {
            MarkerDictionary::Dict4x4_50 => P::DICT_4X4_50,
            MarkerDictionary::Dict5x5_100 => P::DICT_5X5_100,
            MarkerDictionary::Dict6x6_250 => P::DICT_6X6_250,
            MarkerDictionary::AprilTag36h11 => P::DICT_APRILTAG_36h11,
        }
    }

    /// How many markers (ids 0..size) the dictionary has.
    pub fn size(self) -> u32 {
        match self {
            MarkerDictionary::Dict4x4_50 => 50,
            MarkerDictionary::Dict5x5_100 => 100,
            MarkerDictionary::Dict6x6_250 => 250,
            MarkerDictionary::AprilTag36h11 => 587,
        }
    }

    /// Bits along a marker's side (without the black border).
    pub(crate) fn bits(self) -> i32 {
        match self {
            MarkerDictionary::Dict4x4_50 => 4,
            MarkerDictionary::Dict5x5_100 => 5,
            MarkerDictionary::Dict6x6_250 | MarkerDictionary::AprilTag36h11 => 6,
        }
    }

    pub(crate) fn get(self) -> Result<Ptr<aruco::Dictionary>, PerceptionError> {
        aruco::get_predefined_dictionary(self.opencv()).at("aruco dictionary")
    }
}

/// One marker seen in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerPose {
    pub id: i32,
    /// Image corners (top-left, top-right, bottom-right, bottom-left of the marker).
    pub corners: [(f64, f64); 4],
    /// The marker's pose in the camera's optical frame: x right, y up on the marker, z out of
    /// it toward the viewer; origin at the marker centre.
    pub camera_from_marker: Isometry3<f64>,
    /// RMS reprojection error of the four corners (pixels).
    pub reprojection_px: f64,
}

impl MarkerPose {
    /// The marker centre in the camera frame (metres).
    pub fn position(&self) -> [f64; 3] {
        let t = self.camera_from_marker.translation.vector;
        [t.x, t.y, t.z]
    }
}

/// Detects markers of one dictionary and one printed size.
///
/// Frames wider than [`MarkerDetector::max_work_width`] are searched on a gray copy shrunk by
/// an integer factor (area averaging); the corners found there are scaled back and refined
/// with `cornerSubPix` on the full-resolution gray image before the pose is solved, so the
/// pose keeps full-size accuracy while the candidate search (adaptive thresholds, contours,
/// bit decoding) runs on a quarter of the pixels at 1080p.
pub struct MarkerDetector {
    dictionary: Ptr<aruco::Dictionary>,
    /// Corner refinement by the detector itself (frames searched at full size).
    params: Ptr<aruco::DetectorParameters>,
    /// No refinement in the detector (shrunk frames: refined at full size here).
    coarse_params: Ptr<aruco::DetectorParameters>,
    bits: i32,
    /// Side of the marker's black square, metres.
    marker_length: f64,
    /// Search frames wider than this on a shrunk copy (0 = always full size). A marker whose
    /// bit cells are only a few pixels wide at the shrunk size may then be missed.
    pub max_work_width: u32,
    /// Refine corners in a window sized to each marker's bit cell (as on shrunk frames) also
    /// at full size, instead of OpenCV's fixed 5-pixel window: small markers close together
    /// (a calibration board 1.3 m from a 320x240 camera: 3-pixel cells, 7-pixel gaps) would
    /// otherwise pull a corner toward its neighbour's.
    pub cell_sized_refinement: bool,
}

impl MarkerDetector {
    pub fn new(
        dictionary: MarkerDictionary,
        marker_length: f64,
    ) -> Result<MarkerDetector, PerceptionError> {
        if !(marker_length.is_finite() && marker_length > 0.0) {
            return Err(PerceptionError::BadConfig {
                field: "marker_length".into(),
                reason: format!("{marker_length} m is not a positive length"),
            });
        }
        let mut params = aruco::DetectorParameters::create().at("aruco parameters")?;
        params.set_corner_refinement_method(aruco::CORNER_REFINE_SUBPIX);
        let mut coarse_params = aruco::DetectorParameters::create().at("aruco parameters")?;
        coarse_params.set_corner_refinement_method(aruco::CORNER_REFINE_NONE);
        Ok(MarkerDetector {
            dictionary: dictionary.get()?,
            params,
            coarse_params,
            bits: dictionary.bits(),
            marker_length,
            max_work_width: 960,
            cell_sized_refinement: false,
        })
    }

    fn object_points(&self) -> Vector<Point3f> {
        let h = (self.marker_length / 2.0) as f32;
        Vector::from_iter([
            Point3f::new(-h, h, 0.0),
            Point3f::new(h, h, 0.0),
            Point3f::new(h, -h, 0.0),
            Point3f::new(-h, -h, 0.0),
        ])
    }

    /// Corners found on `small` (shrunk by about `s`) in full-size pixels, refined on `gray`.
    fn refine(
        &self,
        gray: &Mat,
        small: &Mat,
        s: i32,
        corners: &mut Vector<Vector<Point2f>>,
    ) -> Result<(), PerceptionError> {
        // Shrunk pixel i covers full-size pixels [i*f, (i+1)*f) with f = s when the size is a
        // multiple of s: its centre is at i*f + (f-1)/2.
        let fx = gray.cols() as f32 / small.cols().max(1) as f32;
        let fy = gray.rows() as f32 / small.rows().max(1) as f32;
        let criteria = TermCriteria::new(
            opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS,
            30,
            0.01,
        )
        .at("subpixel criteria")?;
        for i in 0..corners.len() {
            let c = corners.get(i).at("read corners")?;
            let mut full: Vector<Point2f> = c
                .iter()
                .map(|p| Point2f::new(p.x * fx + (fx - 1.0) / 2.0, p.y * fy + (fy - 1.0) / 2.0))
                .collect();
            // Search about the shrink's uncertainty, but stay inside one module (bit cell) of
            // the marker so the window never reaches an inner corner.
            let perimeter: f32 = (0..4)
                .map(|k| {
                    let a = full.get(k).unwrap_or_default();
                    let b = full.get((k + 1) % 4).unwrap_or_default();
                    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt()
                })
                .sum();
            let module = perimeter / 4.0 / (self.bits + 2) as f32;
            let win = if s == 1 {
                // Full size: the corner is good to about a pixel already; most of a bit cell
                // of window averages the edges best (measured on the twin's board views).
                (module * 0.6).clamp(2.0, 5.0) as i32
            } else {
                ((2 * s + 1) as f32).min(module * 0.45).max(2.0) as i32
            };
            imgproc::corner_sub_pix(
                gray,
                &mut full,
                Size::new(win, win),
                Size::new(-1, -1),
                criteria,
            )
            .at("refine corners")?;
            corners.set(i, full).at("store corners")?;
        }
        Ok(())
    }

    /// Every marker in the frame with its pose, in increasing id order.
    pub fn detect(&self, frame: &Frame) -> Result<Vec<MarkerPose>, PerceptionError> {
        let (view, encoding) = frame_view(frame)?;
        let mut gray = Mat::default();
        to_gray(&view, encoding, &mut gray)?;
        let s = shrink_factor(frame.color.width, self.max_work_width);
        let mut corners: Vector<Vector<Point2f>> = Vector::new();
        let mut ids: Vector<i32> = Vector::new();
        let mut rejected: Vector<Vector<Point2f>> = Vector::new();
        // Where to search, with which parameters, and whether the corners are refined here
        // (at the shrink factor) rather than by the detector.
        let small = if s > 1 {
            let mut small = Mat::default();
            imgproc::resize(
                &gray,
                &mut small,
                Size::new(gray.cols() / s, gray.rows() / s),
                0.0,
                0.0,
                imgproc::INTER_AREA,
            )
            .at("shrink for markers")?;
            Some(small)
        } else {
            None
        };
        let refine_here = s > 1 || self.cell_sized_refinement;
        let params = if refine_here {
            &self.coarse_params
        } else {
            &self.params
        };
        let search = small.as_ref().unwrap_or(&gray);
        aruco::detect_markers(
            search,
            &self.dictionary,
            &mut corners,
            &mut ids,
            params,
            &mut rejected,
        )
        .at("detect markers")?;
        if refine_here {
            self.refine(&gray, search, s, &mut corners)?;
        }
        let k = camera_matrix(&frame.intrinsics)?;
        let dist = Mat::default();
        let object = self.object_points();
        let mut out = Vec::with_capacity(ids.len());
        for (id, c) in ids.iter().zip(corners.iter()) {
            let mut rvec = Mat::default();
            let mut tvec = Mat::default();
            let ok = calib3d::solve_pnp(
                &object,
                &c,
                &k,
                &dist,
                &mut rvec,
                &mut tvec,
                false,
                calib3d::SOLVEPNP_IPPE_SQUARE,
            )
            .at("marker pose")?;
            if !ok {
                continue;
            }
            let mut projected: Vector<Point2f> = Vector::new();
            calib3d::project_points_def(&object, &rvec, &tvec, &k, &dist, &mut projected)
                .at("reprojection")?;
            let mut sq = 0.0;
            for (p, q) in projected.iter().zip(c.iter()) {
                sq += ((p.x - q.x) as f64).powi(2) + ((p.y - q.y) as f64).powi(2);
            }
            let mut rot = Mat::default();
            calib3d::rodrigues_def(&rvec, &mut rot).at("rotation")?;
            let r = |i: i32, j: i32| -> Result<f64, PerceptionError> {
                rot.at_2d::<f64>(i, j).copied().at("read rotation")
            };
            let m = Matrix3::new(
                r(0, 0)?,
                r(0, 1)?,
                r(0, 2)?,
                r(1, 0)?,
                r(1, 1)?,
                r(1, 2)?,
                r(2, 0)?,
                r(2, 1)?,
                r(2, 2)?,
            );
            let t = |i: i32| -> Result<f64, PerceptionError> {
                tvec.at::<f64>(i).copied().at("read translation")
            };
            let rotation =
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
            let pts: Vec<(f64, f64)> = c.iter().map(|p| (p.x as f64, p.y as f64)).collect();
            let corner = |i: usize| pts.get(i).copied().unwrap_or((f64::NAN, f64::NAN));
            out.push(MarkerPose {
                id,
                corners: [corner(0), corner(1), corner(2), corner(3)],
                camera_from_marker: Isometry3::from_parts(
                    Translation3::new(t(0)?, t(1)?, t(2)?),
                    rotation,
                ),
                reprojection_px: (sq / 4.0).sqrt(),
            });
        }
        out.sort_by_key(|m| m.id);
        Ok(out)
    }
}

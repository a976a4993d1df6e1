//! Color-blob object tracking: each object has a color range; the tracker finds its largest
//! blob every frame and notices when it has moved from where it was first (or last settled).

use opencv::core::{self, Mat, Point, Scalar, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use serde::Serialize;
use teamtree_hal::Frame;

use crate::error::Stage;
use crate::image::{depth_at, frame_to_bgr};
use crate::PerceptionError;

/// One tracked object's color. Hue is OpenCV's 0–179; `hsv_low[0] > hsv_high[0]` means the
/// hue range wraps through 0 (reds).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BlobSpec {
    pub object: String,
    pub hsv_low: [u8; 3],
    pub hsv_high: [u8; 3],
    /// Smallest blob that counts (pixels).
    pub min_area_px: f64,
}

/// One object in one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BlobObservation {
    pub object: String,
    /// Centroid of its largest blob (pixels); `None` when not seen.
    pub pixel: Option<(f64, f64)>,
    pub area_px: f64,
    /// 3D centroid in the camera's optical frame, with depth.
    pub camera_point: Option<[f64; 3]>,
    /// Distance from the reference position: metres when both have depth, else pixels.
    pub displacement: f64,
    /// Whether `displacement` is in metres (true) or pixels.
    pub metric: bool,
    /// Farther than the threshold from the reference.
    pub moved: bool,
}

#[derive(Debug, Clone)]
struct Reference {
    pixel: (f64, f64),
    point: Option<[f64; 3]>,
}

/// Tracks colored objects and flags moves.
pub struct ColorBlobTracker {
    specs: Vec<BlobSpec>,
    references: Vec<Option<Reference>>,
    /// A move is more than this many pixels (without depth)…
    pub move_threshold_px: f64,
    /// …or metres (with depth at both positions).
    pub move_threshold_m: f64,
    hsv: Mat,
    mask: Mat,
    mask2: Mat,
}

impl ColorBlobTracker {
    pub fn new(specs: Vec<BlobSpec>) -> Result<ColorBlobTracker, PerceptionError> {
        for (i, s) in specs.iter().enumerate() {
            let field = |f: &str| format!("blob[{i}] '{}'.{f}", s.object);
            if s.object.trim().is_empty() {
                return Err(PerceptionError::BadConfig {
                    field: format!("blob[{i}].object"),
                    reason: "empty name".into(),
                });
            }
            if specs[..i].iter().any(|o| o.object == s.object) {
                return Err(PerceptionError::BadConfig {
                    field: field("object"),
                    reason: "listed twice".into(),
                });
            }
            if s.hsv_low[0] > 179 || s.hsv_high[0] > 179 {
                return Err(PerceptionError::BadConfig {
                    field: field("hue"),
                    reason: "OpenCV hue is 0..=179".into(),
                });
            }
            for c in 1..3 {
                if s.hsv_low[c] > s.hsv_high[c] {
                    return Err(PerceptionError::BadConfig {
                        field: field("hsv_low"),
                        reason: format!("channel {c}: low above high"),
                    });
                }
            }
        }
        let n = specs.len();
        Ok(ColorBlobTracker {
            specs,
            references: vec![None; n],
            move_threshold_px: 15.0,
            move_threshold_m: 0.03,
            hsv: Mat::default(),
            mask: Mat::default(),
            mask2: Mat::default(),
        })
    }

    /// Take the object's current position as its new reference (after a move that was
    /// expected, e.g. the robot placed it).
    pub fn settle(&mut self, object: &str) -> Result<(), PerceptionError> {
        let i = self
            .specs
            .iter()
            .position(|s| s.object == object)
            .ok_or_else(|| PerceptionError::UnknownObject {
                object: object.to_string(),
            })?;
        self.references[i] = None;
        Ok(())
    }

    fn threshold(&mut self, lo: [u8; 3], hi: [u8; 3]) -> Result<(), PerceptionError> {
        let s = |v: [u8; 3]| Scalar::new(v[0] as f64, v[1] as f64, v[2] as f64, 0.0);
        if lo[0] <= hi[0] {
            core::in_range(&self.hsv, &s(lo), &s(hi), &mut self.mask).at("blob threshold")?;
        } else {
            core::in_range(&self.hsv, &s(lo), &s([179, hi[1], hi[2]]), &mut self.mask)
                .at("blob threshold")?;
            core::in_range(&self.hsv, &s([0, lo[1], lo[2]]), &s(hi), &mut self.mask2)
                .at("blob threshold")?;
            let a = self.mask.try_clone().at("blob mask")?;
            core::bitwise_or_def(&a, &self.mask2, &mut self.mask).at("blob mask")?;
        }
        Ok(())
    }

    /// Every object's observation in this frame, in the order given to `new`. The first
    /// sighting of an object (or the first after [`ColorBlobTracker::settle`]) becomes its
    /// reference.
    pub fn observe(&mut self, frame: &Frame) -> Result<Vec<BlobObservation>, PerceptionError> {
        let bgr = frame_to_bgr(frame)?;
        imgproc::cvt_color(&bgr, &mut self.hsv, imgproc::COLOR_BGR2HSV, 0).at("to hsv")?;
        let mut out = Vec::with_capacity(self.specs.len());
        for i in 0..self.specs.len() {
            let (lo, hi, min_area) = {
                let s = &self.specs[i];
                (s.hsv_low, s.hsv_high, s.min_area_px)
            };
            self.threshold(lo, hi)?;
            let mut contours: Vector<Vector<Point>> = Vector::new();
            imgproc::find_contours(
                &self.mask,
                &mut contours,
                imgproc::RETR_EXTERNAL,
                imgproc::CHAIN_APPROX_SIMPLE,
                Point::new(0, 0),
            )
            .at("blob contours")?;
            let mut best: Option<(f64, Vector<Point>)> = None;
            for c in contours.iter() {
                let a = imgproc::contour_area(&c, false).at("blob area")?;
                if a >= min_area && best.as_ref().is_none_or(|(b, _)| a > *b) {
                    best = Some((a, c));
                }
            }
            let object = self.specs[i].object.clone();
            let Some((area, contour)) = best.filter(|(a, _)| *a > 0.0) else {
                out.push(BlobObservation {
                    object,
                    pixel: None,
                    area_px: 0.0,
                    camera_point: None,
                    displacement: 0.0,
                    metric: false,
                    moved: false,
                });
                continue;
            };
            let m = imgproc::moments(&contour, false).at("blob moments")?;
            let pixel = (m.m10 / m.m00, m.m01 / m.m00);
            let camera_point = match &frame.depth {
                Some(d) => {
                    let bytes = if self.mask.is_continuous() {
                        Some(self.mask.data_bytes().at("read blob mask")?)
                    } else {
                        None
                    };
                    depth_at(d, bytes, pixel.0, pixel.1, 5)
                        .map(|z| frame.intrinsics.deproject(pixel.0, pixel.1, z))
                }
                None => None,
            };
            let reference = self.references[i].get_or_insert(Reference {
                pixel,
                point: camera_point,
            });
            let (displacement, metric) = match (reference.point, camera_point) {
                (Some(a), Some(b)) => (
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt(),
                    true,
                ),
                _ => (
                    ((reference.pixel.0 - pixel.0).powi(2) + (reference.pixel.1 - pixel.1).powi(2))
                        .sqrt(),
                    false,
                ),
            };
            let limit = if metric {
                self.move_threshold_m
            } else {
                self.move_threshold_px
            };
            out.push(BlobObservation {
                object,
                pixel: Some(pixel),
                area_px: area,
                camera_point,
                displacement,
                metric,
                moved: displacement > limit,
            });
        }
        Ok(out)
    }
}

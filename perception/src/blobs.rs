//! Color-blob object tracking: each object has a color range; the tracker finds its largest
//! blob every frame and notices when it has moved from where it was first (or last settled).
//!
//! Large frames are searched on a copy shrunk by an integer factor (at most
//! [`ColorBlobTracker::max_work_width`] wide); each blob found there is then measured again at
//! full resolution inside its box (plus a margin), so centroids and areas keep full-size
//! accuracy while the whole-image passes (colour conversion, threshold, contours) run on a
//! ninth of the pixels at 1080p.

use opencv::core::{self, Mat, Point, Rect, Scalar, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use serde::Serialize;
use teamtree_hal::Frame;

use crate::error::Stage;
use crate::image::{depth_at, frame_view, shrink_factor, surface_points, to_hsv, MaskWindow};

/// How many surface points a blob observation keeps at most (about).
pub const SURFACE_POINTS: usize = 600;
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

/// OpenCV HSV of an RGB colour (0..1): hue 0..=179, saturation and value 0..=255.
pub fn hsv_of(rgb: [f64; 3]) -> [f64; 3] {
    let [r, g, b] = rgb;
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let hue_deg = if d <= 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / d)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    let hue_deg = hue_deg.rem_euclid(360.0);
    let sat = if max <= 0.0 { 0.0 } else { d / max };
    [hue_deg / 2.0, sat * 255.0, max * 255.0]
}

/// Hue tolerance either side, OpenCV units (2 degrees each).
pub const HUE_TOLERANCE: f64 = 6.0;

/// Below this saturation (0..255) a colour has no hue to track (white, grey, black, and
/// skin, which is about 95).
pub const MIN_SATURATION: f64 = 120.0;

impl BlobSpec {
    /// The spec for an object of colour `rgb` (0..1): hue within a few degrees (wrapping
    /// through 0), saturated (the table top and the hand are not), and not in shadow. `None`
    /// for a colour without a hue to track.
    pub fn for_color(object: &str, rgb: [f64; 3], min_area_px: f64) -> Option<BlobSpec> {
        let [h, s, _] = hsv_of(rgb);
        if s < MIN_SATURATION {
            return None;
        }
        let lo = (h - HUE_TOLERANCE).rem_euclid(180.0).round() as u8;
        let hi = (h + HUE_TOLERANCE).rem_euclid(180.0).round() as u8;
        Some(BlobSpec {
            object: object.to_string(),
            hsv_low: [lo.min(179), (s * 0.6).clamp(150.0, 255.0) as u8, 50],
            hsv_high: [hi.min(179), 255, 255],
            min_area_px,
        })
    }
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
    /// Points of the blob's visible surface in the camera's optical frame, with depth (a grid
    /// sample of at most about [`SURFACE_POINTS`]): where its top and sides are, for a centre.
    pub surface: Vec<[f64; 3]>,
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
    /// Search frames wider than this on a copy shrunk by an integer factor, then measure each
    /// blob at full resolution in its box; 0 = always work at full size. Blobs thinner than
    /// the factor (3 px at 1080p with the default 640) can be missed.
    pub max_work_width: u32,
    small: Mat,
    scratch: Mat,
    hsv: Mat,
    mask: Mat,
    part_a: Mat,
    part_b: Mat,
    roi_hsv: Mat,
    roi_mask: Mat,
}

/// Pixels where `hsv` is inside [lo, hi] (hue wrapping through 0 when lo > hi) into `mask`.
fn threshold(
    hsv: &Mat,
    lo: [u8; 3],
    hi: [u8; 3],
    mask: &mut Mat,
    part_a: &mut Mat,
    part_b: &mut Mat,
) -> Result<(), PerceptionError> {
    let s = |v: [u8; 3]| Scalar::new(v[0] as f64, v[1] as f64, v[2] as f64, 0.0);
    if lo[0] <= hi[0] {
        core::in_range(hsv, &s(lo), &s(hi), mask).at("blob threshold")?;
    } else {
        core::in_range(hsv, &s(lo), &s([179, hi[1], hi[2]]), part_a).at("blob threshold")?;
        core::in_range(hsv, &s([0, lo[1], lo[2]]), &s(hi), part_b).at("blob threshold")?;
        core::bitwise_or_def(part_a, part_b, mask).at("blob mask")?;
    }
    Ok(())
}

/// The largest external contour of `mask` with at least `min_area` pixels (points shifted
/// by `offset`).
fn largest(
    mask: &Mat,
    min_area: f64,
    offset: Point,
) -> Result<Option<(f64, Vector<Point>)>, PerceptionError> {
    let mut contours: Vector<Vector<Point>> = Vector::new();
    imgproc::find_contours(
        mask,
        &mut contours,
        imgproc::RETR_EXTERNAL,
        imgproc::CHAIN_APPROX_SIMPLE,
        offset,
    )
    .at("blob contours")?;
    let mut best: Option<(f64, Vector<Point>)> = None;
    for c in contours.iter() {
        let a = imgproc::contour_area(&c, false).at("blob area")?;
        if a >= min_area && a > 0.0 && best.as_ref().is_none_or(|(b, _)| a > *b) {
            best = Some((a, c));
        }
    }
    Ok(best)
}

fn window(mask: &Mat, x0: i32, y0: i32) -> Result<Option<MaskWindow<'_>>, PerceptionError> {
    if !mask.is_continuous() {
        return Ok(None);
    }
    Ok(Some(MaskWindow {
        data: mask.data_bytes().at("read blob mask")?,
        x0: x0 as i64,
        y0: y0 as i64,
        width: mask.cols() as i64,
        height: mask.rows() as i64,
    }))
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
            max_work_width: 640,
            small: Mat::default(),
            scratch: Mat::default(),
            hsv: Mat::default(),
            mask: Mat::default(),
            part_a: Mat::default(),
            part_b: Mat::default(),
            roi_hsv: Mat::default(),
            roi_mask: Mat::default(),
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

    /// Every object's observation in this frame, in the order given to `new`. The first
    /// sighting of an object (or the first after [`ColorBlobTracker::settle`]) becomes its
    /// reference.
    pub fn observe(&mut self, frame: &Frame) -> Result<Vec<BlobObservation>, PerceptionError> {
        let (view, encoding) = frame_view(frame)?;
        let (w, h) = (view.cols(), view.rows());
        let s = shrink_factor(frame.color.width, self.max_work_width);
        if s > 1 {
            imgproc::resize(
                &view,
                &mut self.small,
                Size::new(w / s, h / s),
                0.0,
                0.0,
                imgproc::INTER_NEAREST,
            )
            .at("shrink for blobs")?;
            to_hsv(&self.small, encoding, &mut self.scratch, &mut self.hsv)?;
        } else {
            to_hsv(&view, encoding, &mut self.scratch, &mut self.hsv)?;
        }
        // Shrunk pixels per full-size pixel, per axis (exactly s unless the size is not a
        // multiple of s).
        let (sx, sy) = (
            w as f64 / self.hsv.cols().max(1) as f64,
            h as f64 / self.hsv.rows().max(1) as f64,
        );
        let mut out = Vec::with_capacity(self.specs.len());
        for i in 0..self.specs.len() {
            let (lo, hi, min_area) = {
                let s = &self.specs[i];
                (s.hsv_low, s.hsv_high, s.min_area_px)
            };
            threshold(
                &self.hsv,
                lo,
                hi,
                &mut self.mask,
                &mut self.part_a,
                &mut self.part_b,
            )?;
            // At the shrunk size (nearest-neighbour samples) a blob's area is about 1/(sx*sy)
            // of its full area, give or take its edge: admit candidates at half the minimum and
            // apply the minimum to the full-size measurement.
            let coarse_min = if s > 1 {
                0.5 * min_area / (sx * sy)
            } else {
                min_area
            };
            let best = largest(&self.mask, coarse_min, Point::new(0, 0))?;
            let measured = match best {
                None => None,
                Some((area, contour)) if s == 1 => {
                    let m = imgproc::moments(&contour, false).at("blob moments")?;
                    let pixel = (m.m10 / m.m00, m.m01 / m.m00);
                    let r = imgproc::bounding_rect(&contour).at("blob box")?;
                    Some((area, pixel, Some(r)))
                }
                Some((_, contour)) => {
                    // The blob's box at full size, with a margin for the shrink's rounding.
                    let r = imgproc::bounding_rect(&contour).at("blob box")?;
                    let margin = 2 * s;
                    let x0 = ((r.x as f64 * sx).floor() as i32 - margin).max(0);
                    let y0 = ((r.y as f64 * sy).floor() as i32 - margin).max(0);
                    let x1 = (((r.x + r.width) as f64 * sx).ceil() as i32 + margin).min(w);
                    let y1 = (((r.y + r.height) as f64 * sy).ceil() as i32 + margin).min(h);
                    let roi = Rect::new(x0, y0, x1 - x0, y1 - y0);
                    let patch = Mat::roi(&view, roi).at("blob box")?;
                    to_hsv(&patch, encoding, &mut self.scratch, &mut self.roi_hsv)?;
                    threshold(
                        &self.roi_hsv,
                        lo,
                        hi,
                        &mut self.roi_mask,
                        &mut self.part_a,
                        &mut self.part_b,
                    )?;
                    match largest(&self.roi_mask, min_area, Point::new(x0, y0))? {
                        None => None,
                        Some((area, contour)) => {
                            let m = imgproc::moments(&contour, false).at("blob moments")?;
                            Some((area, (m.m10 / m.m00, m.m01 / m.m00), Some(roi)))
                        }
                    }
                }
            };
            let object = self.specs[i].object.clone();
            let Some((area, pixel, mask_rect)) = measured else {
                out.push(BlobObservation {
                    object,
                    pixel: None,
                    area_px: 0.0,
                    camera_point: None,
                    surface: Vec::new(),
                    displacement: 0.0,
                    metric: false,
                    moved: false,
                });
                continue;
            };
            let (camera_point, surface) = match &frame.depth {
                Some(d) => {
                    let mask = match mask_rect {
                        Some(_) if s == 1 => window(&self.mask, 0, 0)?,
                        Some(r) => window(&self.roi_mask, r.x, r.y)?,
                        None => None,
                    };
                    let centre = depth_at(d, mask, pixel.0, pixel.1, 5)
                        .map(|z| frame.intrinsics.deproject(pixel.0, pixel.1, z));
                    let surface = match (&mask, mask_rect) {
                        (Some(m), Some(r)) => surface_points(
                            d,
                            m,
                            (r.x.into(), r.y.into(), r.width.into(), r.height.into()),
                            &frame.intrinsics,
                            SURFACE_POINTS,
                        ),
                        _ => Vec::new(),
                    };
                    (centre, surface)
                }
                None => (None, Vec::new()),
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
                surface,
                displacement,
                metric,
                moved: displacement > limit,
            });
        }
        Ok(out)
    }
}

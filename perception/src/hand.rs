//! Hand detection (seed Fig. 4.2): skin segmentation in YCrCb, the largest skin contour, its
//! pixel centroid and, with depth and intrinsics, its 3D position.
//!
//! Wood and other skin-toned surfaces (the twin's table among them) pass the skin threshold
//! too. With a background depth image of the empty scene ([`HandDetector::set_background`]),
//! skin pixels count only where something is in front of that background, as Kinect hand
//! trackers do.

use opencv::core::{self, Mat, Point, Scalar, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use serde::Serialize;
use teamtree_hal::{DepthImage, Frame};
use teamtree_kinematics::nalgebra::{Isometry3, Point3};

use crate::error::Stage;
use crate::image::{depth_at, frame_to_ycrcb, MaskWindow};
use crate::PerceptionError;

/// Skin thresholds and filters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HandConfig {
    /// Inclusive YCrCb bounds of skin (the common Y 0–255, Cr 133–173, Cb 77–127).
    pub ycrcb_low: [u8; 3],
    pub ycrcb_high: [u8; 3],
    /// Smallest contour that counts as a hand, as a fraction of the image area.
    pub min_area_fraction: f64,
    /// Morphological opening kernel (pixels, odd; 0 or 1 = none) against speckle.
    pub open_kernel: i32,
    /// Work on an image shrunk by this integer factor (1 = full size); results are in
    /// full-size pixels.
    pub downscale: u32,
    /// Half-size of the depth window around the centroid (full-size pixels).
    pub depth_window: i64,
    /// With a background depth image set, a pixel is foreground when it is at least this much
    /// nearer than the background (metres), or has a reading where the background has none.
    pub min_foreground_m: f64,
}

impl Default for HandConfig {
    fn default() -> HandConfig {
        HandConfig {
            ycrcb_low: [0, 133, 77],
            ycrcb_high: [255, 173, 127],
            min_area_fraction: 0.002,
            open_kernel: 3,
            downscale: 1,
            depth_window: 7,
            min_foreground_m: 0.02,
        }
    }
}

impl HandConfig {
    pub fn validate(&self) -> Result<(), PerceptionError> {
        let bad = |field: &str, reason: String| {
            Err(PerceptionError::BadConfig {
                field: format!("hand.{field}"),
                reason,
            })
        };
        for i in 0..3 {
            if self.ycrcb_low[i] > self.ycrcb_high[i] {
                return bad(
                    "ycrcb_low",
                    format!(
                        "channel {i}: low {} above high {}",
                        self.ycrcb_low[i], self.ycrcb_high[i]
                    ),
                );
            }
        }
        if !(0.0..1.0).contains(&self.min_area_fraction) {
            return bad(
                "min_area_fraction",
                format!("{} is not in [0, 1)", self.min_area_fraction),
            );
        }
        if self.open_kernel < 0 || (self.open_kernel > 1 && self.open_kernel % 2 == 0) {
            return bad(
                "open_kernel",
                format!("{} must be 0, 1 or odd", self.open_kernel),
            );
        }
        if self.downscale == 0 || self.downscale > 16 {
            return bad("downscale", format!("{} is not in 1..=16", self.downscale));
        }
        if !(self.min_foreground_m.is_finite() && self.min_foreground_m > 0.0) {
            return bad(
                "min_foreground_m",
                format!("{} is not a positive distance", self.min_foreground_m),
            );
        }
        if self.depth_window < 0 {
            return bad("depth_window", format!("{} is negative", self.depth_window));
        }
        Ok(())
    }
}

/// The hand in one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HandDetection {
    /// Centroid of the largest skin contour, in full-size pixels (u right, v down).
    pub pixel: (f64, f64),
    /// Contour area in full-size pixels.
    pub area_px: f64,
    /// Bounding box (x, y, width, height) in full-size pixels.
    pub bbox: (i32, i32, i32, i32),
    /// Skin contours found (the largest is the hand).
    pub candidates: usize,
    /// 3D position in the camera's optical frame (metres), when depth had a reading there.
    pub camera_point: Option<[f64; 3]>,
}

impl HandDetection {
    /// The 3D position in another frame, given `target_from_camera` (e.g. from
    /// `FrameTree::transform(camera_frame, "table")`).
    pub fn point_in(&self, target_from_camera: &Isometry3<f64>) -> Option<[f64; 3]> {
        self.camera_point.map(|p| {
            let q = target_from_camera * Point3::new(p[0], p[1], p[2]);
            [q.x, q.y, q.z]
        })
    }
}

/// Finds the hand as the largest skin region. Holds its scratch buffers, so reuse one detector
/// per camera.
pub struct HandDetector {
    cfg: HandConfig,
    kernel: Mat,
    small: Mat,
    mask: Mat,
    opened: Mat,
    background: Option<DepthImage>,
    foreground: Vec<u8>,
    fg_small: Mat,
    skin: Mat,
}

impl HandDetector {
    pub fn new(cfg: HandConfig) -> Result<HandDetector, PerceptionError> {
        cfg.validate()?;
        let k = cfg.open_kernel.max(1);
        let kernel = imgproc::get_structuring_element(
            imgproc::MORPH_ELLIPSE,
            Size::new(k, k),
            Point::new(-1, -1),
        )
        .at("structuring element")?;
        Ok(HandDetector {
            cfg,
            kernel,
            small: Mat::default(),
            mask: Mat::default(),
            opened: Mat::default(),
            background: None,
            foreground: Vec::new(),
            fg_small: Mat::default(),
            skin: Mat::default(),
        })
    }

    pub fn config(&self) -> &HandConfig {
        &self.cfg
    }

    /// The depth of the empty scene (no hand) from this camera: from now on only skin in front
    /// of it counts. Frames must then carry depth of the same size.
    pub fn set_background(&mut self, depth: &DepthImage) -> Result<(), PerceptionError> {
        if depth.data.len() != depth.width as usize * depth.height as usize {
            return Err(PerceptionError::DepthMismatch {
                frame_id: "background".into(),
                reason: format!(
                    "{} depth values for {}x{}",
                    depth.data.len(),
                    depth.width,
                    depth.height
                ),
            });
        }
        self.background = Some(depth.clone());
        Ok(())
    }

    /// Forget the background: every skin pixel counts again.
    pub fn clear_background(&mut self) {
        self.background = None;
    }

    pub fn has_background(&self) -> bool {
        self.background.is_some()
    }

    /// 255 where the frame's depth is in front of the background, at full size.
    fn foreground(&mut self, frame: &Frame) -> Result<Option<Mat>, PerceptionError> {
        let Some(bg) = &self.background else {
            return Ok(None);
        };
        let mismatch = |reason: String| PerceptionError::DepthMismatch {
            frame_id: frame.frame_id.clone(),
            reason,
        };
        let d = frame.depth.as_ref().ok_or_else(|| {
            mismatch("no depth image, but the hand detector has a background".into())
        })?;
        if (d.width, d.height) != (bg.width, bg.height)
            || (d.width, d.height) != (frame.color.width, frame.color.height)
        {
            return Err(mismatch(format!(
                "depth {}x{}, background {}x{}, color {}x{}",
                d.width, d.height, bg.width, bg.height, frame.color.width, frame.color.height
            )));
        }
        let margin = (self.cfg.min_foreground_m * 1000.0).round() as i32;
        self.foreground.clear();
        self.foreground
            .extend(d.data.iter().zip(bg.data.iter()).map(|(&z, &b)| {
                let front = z > 0 && (b == 0 || b as i32 - z as i32 >= margin);
                if front {
                    255u8
                } else {
                    0
                }
            }));
        let m =
            Mat::new_rows_cols_with_bytes::<u8>(d.height as i32, d.width as i32, &self.foreground)
                .at("wrap foreground")?
                .try_clone()
                .at("copy foreground")?;
        Ok(Some(m))
    }

    /// The skin mask of the last frame (255 = skin), at the working size.
    pub fn last_mask(&self) -> &Mat {
        if self.cfg.open_kernel > 1 {
            &self.opened
        } else {
            &self.mask
        }
    }

    /// The hand in `frame`, or `None` when no skin region is large enough.
    pub fn detect(&mut self, frame: &Frame) -> Result<Option<HandDetection>, PerceptionError> {
        let ycrcb = frame_to_ycrcb(frame)?;
        let s = self.cfg.downscale as i32;
        let work: &Mat = if s > 1 {
            imgproc::resize(
                &ycrcb,
                &mut self.small,
                Size::new(ycrcb.cols() / s, ycrcb.rows() / s),
                0.0,
                0.0,
                imgproc::INTER_NEAREST,
            )
            .at("downscale")?;
            &self.small
        } else {
            &ycrcb
        };
        let lo = self.cfg.ycrcb_low;
        let hi = self.cfg.ycrcb_high;
        core::in_range(
            work,
            &Scalar::new(lo[0] as f64, lo[1] as f64, lo[2] as f64, 0.0),
            &Scalar::new(hi[0] as f64, hi[1] as f64, hi[2] as f64, 0.0),
            &mut self.mask,
        )
        .at("skin threshold")?;
        if let Some(fg) = self.foreground(frame)? {
            let fg = if s > 1 {
                imgproc::resize(
                    &fg,
                    &mut self.fg_small,
                    Size::new(self.mask.cols(), self.mask.rows()),
                    0.0,
                    0.0,
                    imgproc::INTER_NEAREST,
                )
                .at("downscale foreground")?;
                &self.fg_small
            } else {
                &fg
            };
            core::bitwise_and_def(&self.mask, fg, &mut self.skin).at("skin in front")?;
            std::mem::swap(&mut self.mask, &mut self.skin);
        }
        if self.cfg.open_kernel > 1 {
            imgproc::morphology_ex(
                &self.mask,
                &mut self.opened,
                imgproc::MORPH_OPEN,
                &self.kernel,
                Point::new(-1, -1),
                1,
                core::BORDER_CONSTANT,
                imgproc::morphology_default_border_value().at("border value")?,
            )
            .at("opening")?;
        }
        let mask = self.last_mask();
        let mut contours: Vector<Vector<Point>> = Vector::new();
        imgproc::find_contours(
            mask,
            &mut contours,
            imgproc::RETR_EXTERNAL,
            imgproc::CHAIN_APPROX_SIMPLE,
            Point::new(0, 0),
        )
        .at("contours")?;
        let mut best: Option<(f64, Vector<Point>)> = None;
        for c in contours.iter() {
            let a = imgproc::contour_area(&c, false).at("contour area")?;
            if best.as_ref().is_none_or(|(b, _)| a > *b) {
                best = Some((a, c));
            }
        }
        let Some((area, contour)) = best else {
            return Ok(None);
        };
        let scale = s as f64;
        let full_area = area * scale * scale;
        let image_area = frame.color.width as f64 * frame.color.height as f64;
        if full_area < self.cfg.min_area_fraction * image_area || area <= 0.0 {
            return Ok(None);
        }
        let m = imgproc::moments(&contour, false).at("moments")?;
        // Centre of the pixel grid cell: a pixel's centre is at its integer coordinate at full
        // size; at a downscaled size pixel i covers full-size [i*s, (i+1)*s).
        let (cu, cv) = (m.m10 / m.m00, m.m01 / m.m00);
        let pixel = if s > 1 {
            (
                cu * scale + (scale - 1.0) / 2.0,
                cv * scale + (scale - 1.0) / 2.0,
            )
        } else {
            (cu, cv)
        };
        let r = imgproc::bounding_rect(&contour).at("bounding box")?;
        let camera_point = match &frame.depth {
            Some(d) => {
                let mask_bytes = if s == 1 && mask.is_continuous() {
                    Some(MaskWindow {
                        data: mask.data_bytes().at("read mask")?,
                        x0: 0,
                        y0: 0,
                        width: mask.cols() as i64,
                        height: mask.rows() as i64,
                    })
                } else {
                    None
                };
                depth_at(d, mask_bytes, pixel.0, pixel.1, self.cfg.depth_window)
                    .map(|z| frame.intrinsics.deproject(pixel.0, pixel.1, z))
            }
            None => None,
        };
        Ok(Some(HandDetection {
            pixel,
            area_px: full_area,
            bbox: (r.x * s, r.y * s, r.width * s, r.height * s),
            candidates: contours.len(),
            camera_point,
        }))
    }
}

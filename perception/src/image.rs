//! HAL frames to OpenCV matrices, and intrinsics to the camera matrix.

use opencv::boxed_ref::BoxedRef;
use opencv::core::{Mat, MatTraitConst, Vec3b, Vec4b, CV_64F};
use opencv::imgproc;
use opencv::prelude::*;
use teamtree_hal::{CameraIntrinsics, ColorEncoding, Frame};

use crate::error::Stage;
use crate::PerceptionError;

/// The frame's color image as a BGR `Mat` (copied once; `Mono8` has no color and is refused).
pub fn frame_to_bgr(frame: &Frame) -> Result<Mat, PerceptionError> {
    frame.validate(&frame.frame_id)?;
    let c = &frame.color;
    let flat = Mat::from_slice(&c.data).at("wrap color data")?;
    let channels = c.encoding.channels() as i32;
    let shaped = flat
        .reshape(channels, c.height as i32)
        .at("reshape color data")?;
    let mut out = Mat::default();
    let code = match c.encoding {
        ColorEncoding::Bgr8 => return shaped.try_clone().at("copy bgr"),
        ColorEncoding::Rgb8 => imgproc::COLOR_RGB2BGR,
        ColorEncoding::Bgra8 => imgproc::COLOR_BGRA2BGR,
        ColorEncoding::Mono8 => {
            return Err(PerceptionError::UnsupportedEncoding {
                frame_id: frame.frame_id.clone(),
                encoding: c.encoding,
            })
        }
    };
    imgproc::cvt_color(&shaped, &mut out, code, 0).at("convert to bgr")?;
    Ok(out)
}

/// The frame's color image as a `Mat` that borrows its bytes (no copy), with its encoding;
/// `Mono8` has no color and is refused.
pub fn frame_view(frame: &Frame) -> Result<(BoxedRef<'_, Mat>, ColorEncoding), PerceptionError> {
    frame.validate(&frame.frame_id)?;
    let c = &frame.color;
    let (rows, cols) = (c.height as i32, c.width as i32);
    let m = match c.encoding {
        ColorEncoding::Bgr8 | ColorEncoding::Rgb8 => {
            Mat::new_rows_cols_with_bytes::<Vec3b>(rows, cols, &c.data)
        }
        ColorEncoding::Bgra8 => Mat::new_rows_cols_with_bytes::<Vec4b>(rows, cols, &c.data),
        ColorEncoding::Mono8 => {
            return Err(PerceptionError::UnsupportedEncoding {
                frame_id: frame.frame_id.clone(),
                encoding: c.encoding,
            })
        }
    }
    .at("wrap color data")?;
    Ok((m, c.encoding))
}

/// Convert a (sub)image of a frame with `encoding` to HSV (OpenCV's hue 0–179).
pub fn to_hsv(
    src: &impl opencv::core::ToInputArray,
    encoding: ColorEncoding,
    scratch: &mut Mat,
    out: &mut Mat,
) -> Result<(), PerceptionError> {
    match encoding {
        ColorEncoding::Bgr8 => imgproc::cvt_color(src, out, imgproc::COLOR_BGR2HSV, 0),
        ColorEncoding::Rgb8 => imgproc::cvt_color(src, out, imgproc::COLOR_RGB2HSV, 0),
        ColorEncoding::Bgra8 => imgproc::cvt_color(src, scratch, imgproc::COLOR_BGRA2BGR, 0)
            .and_then(|()| imgproc::cvt_color(&*scratch, out, imgproc::COLOR_BGR2HSV, 0)),
        ColorEncoding::Mono8 => {
            return Err(PerceptionError::BadConfig {
                field: "frame encoding".into(),
                reason: "mono8 has no color".into(),
            })
        }
    }
    .at("to hsv")
}

/// Convert a (sub)image of a frame with `encoding` to 8-bit gray.
pub fn to_gray(
    src: &impl opencv::core::ToInputArray,
    encoding: ColorEncoding,
    out: &mut Mat,
) -> Result<(), PerceptionError> {
    let code = match encoding {
        ColorEncoding::Bgr8 => imgproc::COLOR_BGR2GRAY,
        ColorEncoding::Rgb8 => imgproc::COLOR_RGB2GRAY,
        ColorEncoding::Bgra8 => imgproc::COLOR_BGRA2GRAY,
        ColorEncoding::Mono8 => {
            return Err(PerceptionError::BadConfig {
                field: "frame encoding".into(),
                reason: "mono8 has no color".into(),
            })
        }
    };
    imgproc::cvt_color(src, out, code, 0).at("to gray")
}

/// The integer factor that shrinks `width` to at most `max_width` (1 = full size; 0 = never
/// shrink).
pub fn shrink_factor(width: u32, max_width: u32) -> i32 {
    if max_width == 0 || width <= max_width {
        1
    } else {
        width.div_ceil(max_width) as i32
    }
}

/// A mask covering a window of the full image: `data` is `width` bytes a row, its top-left
/// pixel is (`x0`, `y0`) of the image.
#[derive(Debug, Clone, Copy)]
pub struct MaskWindow<'a> {
    pub data: &'a [u8],
    pub x0: i64,
    pub y0: i64,
    pub width: i64,
    pub height: i64,
}

impl MaskWindow<'_> {
    fn set(&self, x: i64, y: i64) -> bool {
        let (lx, ly) = (x - self.x0, y - self.y0);
        if lx < 0 || ly < 0 || lx >= self.width || ly >= self.height {
            return false;
        }
        self.data
            .get((ly * self.width + lx) as usize)
            .is_some_and(|&b| b != 0)
    }
}

/// The frame's color image converted straight to YCrCb (one pass, no intermediate BGR copy).
pub fn frame_to_ycrcb(frame: &Frame) -> Result<Mat, PerceptionError> {
    frame.validate(&frame.frame_id)?;
    let c = &frame.color;
    let code = match c.encoding {
        ColorEncoding::Bgr8 => imgproc::COLOR_BGR2YCrCb,
        ColorEncoding::Rgb8 => imgproc::COLOR_RGB2YCrCb,
        ColorEncoding::Bgra8 => {
            let bgr = frame_to_bgr(frame)?;
            let mut out = Mat::default();
            imgproc::cvt_color(&bgr, &mut out, imgproc::COLOR_BGR2YCrCb, 0).at("to ycrcb")?;
            return Ok(out);
        }
        ColorEncoding::Mono8 => {
            return Err(PerceptionError::UnsupportedEncoding {
                frame_id: frame.frame_id.clone(),
                encoding: c.encoding,
            })
        }
    };
    let flat = Mat::from_slice(&c.data).at("wrap color data")?;
    let shaped = flat.reshape(3, c.height as i32).at("reshape color data")?;
    let mut out = Mat::default();
    imgproc::cvt_color(&shaped, &mut out, code, 0).at("to ycrcb")?;
    Ok(out)
}

/// A BGR `Mat` back into a HAL color image (bgr8).
pub fn bgr_to_color(mat: &Mat) -> Result<teamtree_hal::ColorImage, PerceptionError> {
    let data = if mat.is_continuous() {
        mat.data_bytes().at("read bgr")?.to_vec()
    } else {
        mat.try_clone()
            .at("compact bgr")?
            .data_bytes()
            .at("read bgr")?
            .to_vec()
    };
    Ok(teamtree_hal::ColorImage {
        width: mat.cols() as u32,
        height: mat.rows() as u32,
        encoding: ColorEncoding::Bgr8,
        data,
    })
}

/// The 3×3 pinhole camera matrix K.
pub fn camera_matrix(k: &CameraIntrinsics) -> Result<Mat, PerceptionError> {
    let m = Mat::from_slice_2d(&[[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])
        .at("camera matrix")?;
    debug_assert_eq!(m.typ(), CV_64F);
    Ok(m)
}

/// Median depth in metres of the pixels in a `(2r+1)²` window around (u, v) that are set in
/// `mask` (if given) and have a reading; `None` when there is none.
pub fn depth_at(
    depth: &teamtree_hal::DepthImage,
    mask: Option<MaskWindow<'_>>,
    u: f64,
    v: f64,
    r: i64,
) -> Option<f64> {
    let (w, h) = (depth.width as i64, depth.height as i64);
    let (cu, cv) = (u.round() as i64, v.round() as i64);
    let mut vals: Vec<u16> = Vec::new();
    for y in (cv - r).max(0)..=(cv + r).min(h - 1) {
        for x in (cu - r).max(0)..=(cu + r).min(w - 1) {
            let i = (y * w + x) as usize;
            let d = depth.data.get(i).copied().unwrap_or(0);
            let in_mask = mask.is_none_or(|m| m.set(x, y));
            if d > 0 && in_mask {
                vals.push(d);
            }
        }
    }
    if vals.is_empty() {
        return None;
    }
    vals.sort_unstable();
    Some(vals[vals.len() / 2] as f64 / 1000.0)
}

/// Points of a blob's surface in the camera's optical frame (metres): the pixels of `rect`
/// (x, y, width, height in full-size pixels) set in `mask` that have a depth reading, sampled
/// on a grid so that at most about `max_points` come back.
pub fn surface_points(
    depth: &teamtree_hal::DepthImage,
    mask: &MaskWindow<'_>,
    rect: (i64, i64, i64, i64),
    k: &CameraIntrinsics,
    max_points: usize,
) -> Vec<[f64; 3]> {
    let (x0, y0, w, h) = rect;
    let area = (w.max(0) * h.max(0)) as f64;
    let step = ((area / max_points.max(1) as f64).sqrt().ceil() as i64).max(1);
    let (dw, dh) = (depth.width as i64, depth.height as i64);
    let mut out = Vec::new();
    for y in (y0.max(0)..(y0 + h).min(dh)).step_by(step as usize) {
        for x in (x0.max(0)..(x0 + w).min(dw)).step_by(step as usize) {
            let d = depth.data.get((y * dw + x) as usize).copied().unwrap_or(0);
            if d > 0 && mask.set(x, y) {
                out.push(k.deproject(x as f64, y as f64, f64::from(d) / 1000.0));
            }
        }
    }
    out
}

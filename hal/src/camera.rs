use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::{HalError, Time};

/// Pinhole intrinsics (like sensor_msgs/CameraInfo's K, no distortion after rectification).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraIntrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl CameraIntrinsics {
    /// Back-project pixel (u, v) at depth `z` metres to a point in the camera's optical frame.
    pub fn deproject(&self, u: f64, v: f64, z: f64) -> [f64; 3] {
        [(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z]
    }
    /// Project a point in the optical frame to pixel coordinates; `None` behind the camera.
    pub fn project(&self, p: [f64; 3]) -> Option<(f64, f64)> {
        (p[2] > 0.0).then(|| {
            (
                self.fx * p[0] / p[2] + self.cx,
                self.fy * p[1] / p[2] + self.cy,
            )
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ColorEncoding {
    Bgr8,
    Rgb8,
    Bgra8,
    Mono8,
}

impl ColorEncoding {
    pub fn channels(self) -> usize {
        match self {
            ColorEncoding::Bgr8 | ColorEncoding::Rgb8 => 3,
            ColorEncoding::Bgra8 => 4,
            ColorEncoding::Mono8 => 1,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColorImage {
    pub width: u32,
    pub height: u32,
    pub encoding: ColorEncoding,
    /// Row-major, `width * channels` bytes a row, no padding.
    pub data: Vec<u8>,
}

/// Depth in millimetres (16UC1, as Kinect bridges publish it); 0 means no reading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DepthImage {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u16>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    pub stamp: Time,
    /// The optical frame the image is in, e.g. "kinect2_rgb_optical_frame".
    pub frame_id: String,
    pub color: ColorImage,
    pub depth: Option<DepthImage>,
    pub intrinsics: CameraIntrinsics,
}

impl Frame {
    /// Sizes agree with the encoding and the intrinsics.
    pub fn validate(&self, camera: &str) -> Result<(), HalError> {
        let bad = |reason: String| HalError::BadFrame {
            camera: camera.to_string(),
            reason,
        };
        let c = &self.color;
        let want = c.width as usize * c.height as usize * c.encoding.channels();
        if c.data.len() != want {
            return Err(bad(format!(
                "color {}x{} {:?} needs {want} bytes, has {}",
                c.width,
                c.height,
                c.encoding,
                c.data.len()
            )));
        }
        if (c.width, c.height) != (self.intrinsics.width, self.intrinsics.height) {
            return Err(bad(format!(
                "color is {}x{} but intrinsics are for {}x{}",
                c.width, c.height, self.intrinsics.width, self.intrinsics.height
            )));
        }
        if let Some(d) = &self.depth {
            if d.data.len() != d.width as usize * d.height as usize {
                return Err(bad(format!(
                    "depth {}x{} has {} values",
                    d.width,
                    d.height,
                    d.data.len()
                )));
            }
            if (d.width, d.height) != (c.width, c.height) {
                return Err(bad(format!(
                    "depth {}x{} is not registered to color {}x{}",
                    d.width, d.height, c.width, c.height
                )));
            }
        }
        Ok(())
    }
}

/// A color (and optionally depth) camera.
pub trait Camera: Send + Sync {
    fn name(&self) -> &str;
    fn frame_id(&self) -> String;
    fn intrinsics(&self) -> Result<CameraIntrinsics, HalError>;
    /// The next frame newer than the last one returned, waiting at most `timeout`.
    fn next_frame(&self, timeout: Duration) -> Result<Frame, HalError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_inverts_deproject() {
        let k = CameraIntrinsics {
            width: 640,
            height: 480,
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
        };
        let p = k.deproject(100.0, 400.0, 1.25);
        let (u, v) = k.project(p).expect("in front");
        assert!((u - 100.0).abs() < 1e-9 && (v - 400.0).abs() < 1e-9);
        assert_eq!(k.project([0.0, 0.0, -1.0]), None);
    }

    #[test]
    fn frame_with_wrong_size_is_rejected_with_reason() {
        let k = CameraIntrinsics {
            width: 2,
            height: 2,
            fx: 1.0,
            fy: 1.0,
            cx: 1.0,
            cy: 1.0,
        };
        let f = Frame {
            stamp: Time::ZERO,
            frame_id: "cam".into(),
            color: ColorImage {
                width: 2,
                height: 2,
                encoding: ColorEncoding::Bgr8,
                data: vec![0; 11],
            },
            depth: None,
            intrinsics: k,
        };
        let e = f.validate("kinect").expect_err("11 bytes is not 2x2 bgr8");
        assert!(e.to_string().contains("needs 12 bytes, has 11"), "{e}");
    }
}

//! [`CameraPublisher`]: a HAL camera's frames on ROS topics, as a camera driver publishes them
//! (sensor_msgs/Image rgb8 colour, 16UC1 registered depth in millimetres, CameraInfo), with
//! sensor-data QoS (best effort). The MuJoCo twin on the wire publishes its Kinect with it; the
//! same bytes [`RosCamera`](crate::camera::RosCamera) reads from a real camera.

use ros2_client::{Context, Node, Publisher};
use teamtree_hal::{CameraIntrinsics, ColorEncoding, ColorImage, DepthImage, Frame, Time};

use crate::camera::{sensor_qos, CameraInfoMsg, CameraTopics, ImageMsg, RegionOfInterest};
use crate::node::{open_node, RosLink};
use crate::types::Header;
use crate::DriverError;

fn header(stamp: Time, frame_id: &str) -> Header {
    let ns = stamp.0;
    Header {
        stamp: crate::types::Time::from_nanos(ns),
        frame_id: frame_id.to_string(),
    }
}

/// sensor_msgs/Image of a colour image (rgb8, bgr8 or mono8 as the image is).
pub fn image_from_color(stamp: Time, frame_id: &str, c: &ColorImage) -> ImageMsg {
    let (encoding, channels) = match c.encoding {
        ColorEncoding::Rgb8 => ("rgb8", 3),
        ColorEncoding::Bgr8 => ("bgr8", 3),
        ColorEncoding::Bgra8 => ("bgra8", 4),
        ColorEncoding::Mono8 => ("mono8", 1),
    };
    ImageMsg {
        header: header(stamp, frame_id),
        height: c.height,
        width: c.width,
        encoding: encoding.into(),
        is_bigendian: 0,
        step: c.width * channels,
        data: c.data.clone(),
    }
}

/// sensor_msgs/Image of a depth image: 16UC1, millimetres, little-endian.
pub fn image_from_depth(stamp: Time, frame_id: &str, d: &DepthImage) -> ImageMsg {
    ImageMsg {
        header: header(stamp, frame_id),
        height: d.height,
        width: d.width,
        encoding: "16UC1".into(),
        is_bigendian: 0,
        step: d.width * 2,
        data: d.data.iter().flat_map(|v| v.to_le_bytes()).collect(),
    }
}

/// sensor_msgs/CameraInfo of pinhole intrinsics (no distortion, plumb_bob).
pub fn info_from_intrinsics(stamp: Time, frame_id: &str, k: &CameraIntrinsics) -> CameraInfoMsg {
    CameraInfoMsg {
        header: header(stamp, frame_id),
        height: k.height,
        width: k.width,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        binning_x: 0,
        binning_y: 0,
        roi: RegionOfInterest::default(),
    }
}

/// Publishes frames on one camera's topics. Field order is drop order: node before context.
pub struct CameraPublisher {
    color: Publisher<ImageMsg>,
    depth: Option<Publisher<ImageMsg>>,
    info: Publisher<CameraInfoMsg>,
    _node: Node,
    _context: Context,
}

fn writer<M: serde::Serialize>(
    node: &mut Node,
    topic: &str,
    ty: &str,
) -> Result<Publisher<M>, DriverError> {
    crate::camera::publish_on(node, topic, "sensor_msgs", ty, &sensor_qos(5))
}

impl CameraPublisher {
    pub fn new(topics: &CameraTopics, link: &RosLink) -> Result<CameraPublisher, DriverError> {
        let (context, mut node) = open_node(link)?;
        let color = writer(&mut node, &topics.color, "Image")?;
        let depth = match &topics.depth {
            Some(t) => Some(writer(&mut node, t, "Image")?),
            None => None,
        };
        let info = writer(&mut node, &topics.info, "CameraInfo")?;
        Ok(CameraPublisher {
            color,
            depth,
            info,
            _node: node,
            _context: context,
        })
    }

    /// Publish one frame (colour, depth when both the frame and the topics have it, info).
    /// Best effort: a sample the transport cannot take now is dropped, not waited for.
    pub fn publish(&self, f: &Frame) -> Result<(), DriverError> {
        send(
            self.color
                .publish(image_from_color(f.stamp, &f.frame_id, &f.color)),
        )?;
        if let (Some(p), Some(d)) = (&self.depth, &f.depth) {
            send(p.publish(image_from_depth(f.stamp, &f.frame_id, d)))?;
        }
        send(
            self.info
                .publish(info_from_intrinsics(f.stamp, &f.frame_id, &f.intrinsics)),
        )
    }
}

/// A write that the transport cannot take now is dropped (sensor data), not an error.
fn send<M: std::fmt::Debug>(r: Result<(), ros2_client::WriteError<M>>) -> Result<(), DriverError> {
    match r {
        Ok(()) | Err(ros2_client::WriteError::WouldBlock { .. }) => Ok(()),
        Err(e) => Err(DriverError::Dds {
            what: "publishing a camera frame".into(),
            reason: e.to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{color_from_image, depth_from_image, intrinsics_from_info};

    #[test]
    fn published_frames_read_back_as_the_same_images() {
        let color = ColorImage {
            width: 3,
            height: 2,
            encoding: ColorEncoding::Rgb8,
            data: (0..18).collect(),
        };
        let depth = DepthImage {
            width: 3,
            height: 2,
            data: vec![0, 1, 800, 1000, 65535, 7],
        };
        let k = CameraIntrinsics {
            width: 3,
            height: 2,
            fx: 300.0,
            fy: 301.0,
            cx: 1.0,
            cy: 0.5,
        };
        let t = Time(1_500_000_000);
        let img = image_from_color(t, "cam", &color);
        assert_eq!(img.header.frame_id, "cam");
        assert_eq!(crate::camera::stamp_ns(&img.header), 1_500_000_000);
        assert_eq!(color_from_image("cam", &img).expect("colour"), color);
        assert_eq!(
            depth_from_image("cam", &image_from_depth(t, "cam", &depth)).expect("depth"),
            depth
        );
        assert_eq!(
            intrinsics_from_info("cam", &info_from_intrinsics(t, "cam", &k)).expect("info"),
            k
        );
    }
}

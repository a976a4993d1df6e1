//! Cameras over ROS 2: [`RosCamera`] implements the HAL [`Camera`] from sensor_msgs/Image and
//! CameraInfo topics, with presets for Kinect v2 (kinect2_bridge), Kinect v1 (openni) and
//! Baxter's hand cameras. Encodings bgr8, rgb8, bgra8, mono8 for colour and 16UC1 (mm) for
//! depth; rows may be padded (`step`); a wrong encoding, size or step is
//! [`HalError::BadFrame`], never a panic. Depth is paired with colour by stamp.

use std::collections::VecDeque;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use ros2_client::qos::{Durability, History, Reliability};
use ros2_client::{Context, MessageTypeName, Node, QosProfile, Subscription};
use serde::{Deserialize, Serialize};
use teamtree_hal::{
    Camera, CameraIntrinsics, ColorEncoding, ColorImage, DepthImage, Frame, HalError,
    Time as HalTime,
};

use crate::node::open_node;
pub use crate::node::RosLink;
use crate::types::Header;
use crate::DriverError;

/// sensor_msgs/Image.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ImageMsg {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub encoding: String,
    pub is_bigendian: u8,
    pub step: u32,
    pub data: Vec<u8>,
}

/// sensor_msgs/RegionOfInterest.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RegionOfInterest {
    pub x_offset: u32,
    pub y_offset: u32,
    pub height: u32,
    pub width: u32,
    pub do_rectify: bool,
}

/// sensor_msgs/CameraInfo.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraInfoMsg {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub distortion_model: String,
    pub d: Vec<f64>,
    pub k: [f64; 9],
    pub r: [f64; 9],
    pub p: [f64; 12],
    pub binning_x: u32,
    pub binning_y: u32,
    pub roi: RegionOfInterest,
}

fn bad(camera: &str, reason: String) -> HalError {
    HalError::BadFrame {
        camera: camera.to_string(),
        reason,
    }
}

/// The stamp of a header in nanoseconds (negative seconds count as 0).
pub fn stamp_ns(h: &Header) -> u64 {
    u64::try_from(h.stamp.sec).unwrap_or(0) * 1_000_000_000 + u64::from(h.stamp.nanosec)
}

/// Copy `height` rows of `row_bytes` out of `data` laid out with `step` bytes a row.
fn unpad(camera: &str, img: &ImageMsg, row_bytes: usize) -> Result<Vec<u8>, HalError> {
    let step = img.step as usize;
    let h = img.height as usize;
    if img.width == 0 || img.height == 0 {
        return Err(bad(
            camera,
            format!("empty image {}x{}", img.width, img.height),
        ));
    }
    if step < row_bytes {
        return Err(bad(
            camera,
            format!(
                "step {step} is less than a row of {row_bytes} bytes ({})",
                img.encoding
            ),
        ));
    }
    let need = step
        .checked_mul(h - 1)
        .and_then(|x| x.checked_add(row_bytes));
    if need.is_none_or(|n| img.data.len() < n) || img.data.len() > step.saturating_mul(h) {
        return Err(bad(
            camera,
            format!(
                "{}x{} {} with step {step} needs {} bytes, has {}",
                img.width,
                img.height,
                img.encoding,
                step.saturating_mul(h),
                img.data.len()
            ),
        ));
    }
    if step == row_bytes {
        return Ok(img.data[..row_bytes * h].to_vec());
    }
    let mut out = Vec::with_capacity(row_bytes * h);
    for r in 0..h {
        out.extend_from_slice(&img.data[r * step..r * step + row_bytes]);
    }
    Ok(out)
}

/// A colour image from a sensor_msgs/Image (bgr8, rgb8, bgra8, mono8).
pub fn color_from_image(camera: &str, img: &ImageMsg) -> Result<ColorImage, HalError> {
    let encoding = match img.encoding.as_str() {
        "bgr8" => ColorEncoding::Bgr8,
        "rgb8" => ColorEncoding::Rgb8,
        "bgra8" => ColorEncoding::Bgra8,
        "mono8" => ColorEncoding::Mono8,
        other => {
            return Err(bad(
                camera,
                format!("colour encoding '{other}' is not bgr8, rgb8, bgra8 or mono8"),
            ))
        }
    };
    let row = img.width as usize * encoding.channels();
    Ok(ColorImage {
        width: img.width,
        height: img.height,
        encoding,
        data: unpad(camera, img, row)?,
    })
}

/// A depth image (millimetres) from a 16UC1 sensor_msgs/Image, either byte order.
pub fn depth_from_image(camera: &str, img: &ImageMsg) -> Result<DepthImage, HalError> {
    if img.encoding != "16UC1" && img.encoding != "mono16" {
        return Err(bad(
            camera,
            format!("depth encoding '{}' is not 16UC1", img.encoding),
        ));
    }
    let bytes = unpad(camera, img, img.width as usize * 2)?;
    let data = bytes
        .chunks_exact(2)
        .map(|b| {
            if img.is_bigendian != 0 {
                u16::from_be_bytes([b[0], b[1]])
            } else {
                u16::from_le_bytes([b[0], b[1]])
            }
        })
        .collect();
    Ok(DepthImage {
        width: img.width,
        height: img.height,
        data,
    })
}

/// Pinhole intrinsics from a CameraInfo's `k` matrix.
pub fn intrinsics_from_info(
    camera: &str,
    info: &CameraInfoMsg,
) -> Result<CameraIntrinsics, HalError> {
    let k = info.k;
    if !(k[0] > 0.0 && k[4] > 0.0) || k.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            camera,
            format!("camera_info K {k:?} has no positive focal lengths"),
        ));
    }
    if info.width == 0 || info.height == 0 {
        return Err(bad(
            camera,
            format!("camera_info size {}x{}", info.width, info.height),
        ));
    }
    Ok(CameraIntrinsics {
        width: info.width,
        height: info.height,
        fx: k[0],
        fy: k[4],
        cx: k[2],
        cy: k[5],
    })
}

/// Keeps recent colour and depth images and hands out colour images with the depth image
/// closest in time. Colour and depth come on two topics, so the colour of the next frame can
/// arrive before the depth of this one: the pairer keeps several colours waiting, not one, and
/// a colour waiting for its depth is never displaced by a newer one.
#[derive(Debug, Clone)]
pub struct FramePairer {
    depth: VecDeque<(u64, DepthImage)>,
    color: VecDeque<(u64, String, ColorImage)>,
    /// Largest |colour stamp - depth stamp| accepted, nanoseconds.
    pub tolerance_ns: u64,
    /// Images of each kind kept.
    pub capacity: usize,
}

/// A colour image ready to hand out, with its depth when the camera has depth.
#[derive(Debug, Clone)]
pub struct Paired {
    pub stamp: u64,
    pub frame_id: String,
    pub color: ColorImage,
    pub depth: Option<DepthImage>,
}

impl FramePairer {
    pub fn new(tolerance: Duration, capacity: usize) -> FramePairer {
        FramePairer {
            depth: VecDeque::new(),
            color: VecDeque::new(),
            tolerance_ns: u64::try_from(tolerance.as_nanos()).unwrap_or(u64::MAX),
            capacity: capacity.max(1),
        }
    }

    pub fn push_depth(&mut self, stamp: u64, depth: DepthImage) {
        self.depth.push_back((stamp, depth));
        while self.depth.len() > self.capacity {
            self.depth.pop_front();
        }
    }

    pub fn push_color(&mut self, stamp: u64, frame_id: String, color: ColorImage) {
        self.color.push_back((stamp, frame_id, color));
        while self.color.len() > self.capacity {
            self.color.pop_front();
        }
    }

    /// The depth image nearest to `stamp` within the tolerance (it stays available).
    pub fn pair(&self, stamp: u64) -> Option<&DepthImage> {
        self.depth
            .iter()
            .map(|(s, d)| (s.abs_diff(stamp), d))
            .filter(|(dt, _)| *dt <= self.tolerance_ns)
            .min_by_key(|(dt, _)| *dt)
            .map(|(_, d)| d)
    }

    /// The newest colour image that can go out (`with_depth`: one whose depth has arrived),
    /// with its depth. It and every older colour image are taken; newer ones keep waiting.
    pub fn take_ready(&mut self, with_depth: bool) -> Option<Paired> {
        let i = (0..self.color.len())
            .rev()
            .find(|&i| !with_depth || self.pair(self.color[i].0).is_some())?;
        let (stamp, frame_id, color) = self.color.drain(..=i).next_back()?;
        let depth = if with_depth {
            self.pair(stamp).cloned()
        } else {
            None
        };
        Some(Paired {
            stamp,
            frame_id,
            color,
            depth,
        })
    }
}

/// Kinect v2 image quality (kinect2_bridge's `hd` 1920x1080, `qhd` 960x540, `sd` 512x424).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kinect2Quality {
    Hd,
    Qhd,
    Sd,
}

/// The topics one camera publishes on (ROS names).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CameraTopics {
    pub color: String,
    pub depth: Option<String>,
    pub info: String,
}

impl CameraTopics {
    /// kinect2_bridge: `/kinect2/<q>/image_color[_rect]`, `/kinect2/<q>/image_depth_rect`
    /// (16UC1 mm, registered to colour), `/kinect2/<q>/camera_info`.
    pub fn kinect2(quality: Kinect2Quality, rect: bool) -> CameraTopics {
        let q = match quality {
            Kinect2Quality::Hd => "hd",
            Kinect2Quality::Qhd => "qhd",
            Kinect2Quality::Sd => "sd",
        };
        CameraTopics {
            color: format!(
                "/kinect2/{q}/image_color{}",
                if rect { "_rect" } else { "" }
            ),
            depth: Some(format!("/kinect2/{q}/image_depth_rect")),
            info: format!("/kinect2/{q}/camera_info"),
        }
    }

    /// Kinect v1 (openni): `/camera/rgb/image_color`, `/camera/depth_registered/image_raw`.
    pub fn kinect1() -> CameraTopics {
        CameraTopics {
            color: "/camera/rgb/image_color".into(),
            depth: Some("/camera/depth_registered/image_raw".into()),
            info: "/camera/rgb/camera_info".into(),
        }
    }

    /// Baxter's hand cameras: `/cameras/<name>/image` (e.g. `left_hand_camera`), no depth.
    pub fn baxter_hand(name: &str) -> CameraTopics {
        CameraTopics {
            color: format!("/cameras/{name}/image"),
            depth: None,
            info: format!("/cameras/{name}/camera_info"),
        }
    }
}

/// Sensor-data QoS as image publishers use it: best effort (a best-effort reader hears both
/// reliable and best-effort writers), keep-last `depth`.
pub fn sensor_qos(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast {
            depth: depth.max(1),
        })
}

/// The DDS topic for the ROS topic `topic` of type `pkg/ty`.
fn ros_topic(
    node: &mut Node,
    topic: &str,
    pkg: &str,
    ty: &str,
    qos: &QosProfile,
) -> Result<rustdds::Topic, DriverError> {
    let name = crate::dds::topic_name(topic)?;
    node.create_topic(&name, MessageTypeName::new(pkg, ty), qos)
        .map_err(|e| DriverError::Dds {
            what: format!("creating topic {topic}"),
            reason: e.to_string(),
        })
}

/// A publisher of `pkg/ty` on the ROS topic `topic` with `qos`.
pub(crate) fn publish_on<M: serde::Serialize>(
    node: &mut Node,
    topic: &str,
    pkg: &str,
    ty: &str,
    qos: &QosProfile,
) -> Result<ros2_client::Publisher<M>, DriverError> {
    let t = ros_topic(node, topic, pkg, ty, qos)?;
    node.create_publisher::<M>(&t, Some(qos.clone()))
        .map_err(|e| DriverError::Dds {
            what: format!("publishing on {topic}"),
            reason: e.to_string(),
        })
}

pub(crate) fn subscribe<M: 'static + serde::de::DeserializeOwned>(
    node: &mut Node,
    topic: &str,
    pkg: &str,
    ty: &str,
    qos: &QosProfile,
) -> Result<Subscription<M>, DriverError> {
    let t = ros_topic(node, topic, pkg, ty, qos)?;
    node.create_subscription::<M>(&t, Some(qos.clone()))
        .map_err(|e| DriverError::Dds {
            what: format!("subscribing to {topic}"),
            reason: e.to_string(),
        })
}

struct CamState {
    intrinsics: Option<CameraIntrinsics>,
    pairer: FramePairer,
    last_stamp: Option<u64>,
    rejected: u64,
    received: Received,
}

/// Messages a RosCamera has received and decoded, by topic (a consumer that reads frames
/// slower than they come sees only the newest; these count them all).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Received {
    pub color: u64,
    pub depth: u64,
    pub info: u64,
}

/// A camera on ROS 2 topics (see the module doc).
pub struct RosCamera {
    name: String,
    frame_id: Mutex<String>,
    color: Mutex<Subscription<ImageMsg>>,
    depth: Option<Mutex<Subscription<ImageMsg>>>,
    info: Mutex<Subscription<CameraInfoMsg>>,
    state: Mutex<CamState>,
    _node: Node,
    _context: Context,
}

impl RosCamera {
    /// Subscribe to `topics`; depth within `pair_tolerance` of a colour stamp is paired with it.
    pub fn new(
        name: &str,
        topics: &CameraTopics,
        link: &RosLink,
        pair_tolerance: Duration,
    ) -> Result<RosCamera, DriverError> {
        let (context, mut node) = open_node(link)?;
        let qos = sensor_qos(5);
        let color = subscribe(&mut node, &topics.color, "sensor_msgs", "Image", &qos)?;
        let depth = match &topics.depth {
            Some(t) => Some(Mutex::new(subscribe(
                &mut node,
                t,
                "sensor_msgs",
                "Image",
                &qos,
            )?)),
            None => None,
        };
        let info = subscribe(&mut node, &topics.info, "sensor_msgs", "CameraInfo", &qos)?;
        Ok(RosCamera {
            name: name.to_string(),
            frame_id: Mutex::new(String::new()),
            color: Mutex::new(color),
            depth,
            info: Mutex::new(info),
            state: Mutex::new(CamState {
                intrinsics: None,
                pairer: FramePairer::new(pair_tolerance, 10),
                last_stamp: None,
                rejected: 0,
                received: Received::default(),
            }),
            _node: node,
            _context: context,
        })
    }

    /// Messages that were malformed or had a bad encoding/size (logged and skipped).
    pub fn rejected(&self) -> u64 {
        self.state.lock().map(|s| s.rejected).unwrap_or(0)
    }

    /// Images and infos received and decoded so far (taking in what is waiting).
    pub fn received(&self) -> Result<Received, HalError> {
        let mut st = self.state.lock().map_err(|_| self.conn("state"))?;
        self.receive(&mut st)?;
        Ok(st.received)
    }

    fn conn(&self, what: &str) -> HalError {
        HalError::Connection {
            endpoint: self.name.clone(),
            reason: format!("{what}: lock poisoned"),
        }
    }

    /// Take everything waiting and return a frame if one is complete.
    fn poll(&self) -> Result<Option<Frame>, HalError> {
        let mut st = self.state.lock().map_err(|_| self.conn("state"))?;
        self.receive(&mut st)?;
        self.ready(&mut st)
    }

    /// Take every message waiting on the three topics into the state (no frame goes out).
    fn receive(&self, st: &mut CamState) -> Result<(), HalError> {
        {
            let info = self.info.lock().map_err(|_| self.conn("camera_info"))?;
            while let Ok(Some((m, _))) = info.take() {
                match intrinsics_from_info(&self.name, &m) {
                    Ok(k) => {
                        st.intrinsics = Some(k);
                        st.received.info += 1;
                    }
                    Err(e) => {
                        st.rejected += 1;
                        tracing::warn!("{e}");
                    }
                }
            }
        }
        if let Some(depth) = &self.depth {
            let depth = depth.lock().map_err(|_| self.conn("depth"))?;
            while let Ok(Some((m, _))) = depth.take() {
                match depth_from_image(&self.name, &m) {
                    Ok(d) => {
                        st.pairer.push_depth(stamp_ns(&m.header), d);
                        st.received.depth += 1;
                    }
                    Err(e) => {
                        st.rejected += 1;
                        tracing::warn!("{e}");
                    }
                }
            }
        }
        {
            let color = self.color.lock().map_err(|_| self.conn("color"))?;
            while let Ok(Some((m, _))) = color.take() {
                let stamp = stamp_ns(&m.header);
                if st.last_stamp.is_some_and(|l| stamp <= l) {
                    continue;
                }
                match color_from_image(&self.name, &m) {
                    Ok(c) => {
                        st.pairer.push_color(stamp, m.header.frame_id.clone(), c);
                        st.received.color += 1;
                    }
                    Err(e) => {
                        st.rejected += 1;
                        tracing::warn!("{e}");
                    }
                }
            }
        }
        Ok(())
    }

    /// The newest complete frame, if any (older waiting colour images are dropped).
    fn ready(&self, st: &mut CamState) -> Result<Option<Frame>, HalError> {
        let Some(intrinsics) = st.intrinsics else {
            return Ok(None);
        };
        let Some(Paired {
            stamp,
            frame_id,
            color,
            depth,
        }) = st.pairer.take_ready(self.depth.is_some())
        else {
            return Ok(None);
        };
        st.last_stamp = Some(stamp);
        let frame = Frame {
            stamp: HalTime(stamp),
            frame_id: frame_id.clone(),
            color,
            depth,
            intrinsics,
        };
        if let Err(e) = frame.validate(&self.name) {
            st.rejected += 1;
            return Err(e);
        }
        if let Ok(mut f) = self.frame_id.lock() {
            *f = frame_id;
        }
        Ok(Some(frame))
    }
}

impl Camera for RosCamera {
    fn name(&self) -> &str {
        &self.name
    }

    fn frame_id(&self) -> String {
        self.frame_id.lock().map(|f| f.clone()).unwrap_or_default()
    }

    fn intrinsics(&self) -> Result<CameraIntrinsics, HalError> {
        let mut st = self.state.lock().map_err(|_| self.conn("state"))?;
        // Receive only: a frame completed now stays for next_frame.
        self.receive(&mut st)?;
        st.intrinsics.ok_or_else(|| HalError::Device {
            device: self.name.clone(),
            reason: "no camera_info received yet".into(),
        })
    }

    fn next_frame(&self, timeout: Duration) -> Result<Frame, HalError> {
        let start = Instant::now();
        loop {
            if let Some(f) = self.poll()? {
                return Ok(f);
            }
            if start.elapsed() >= timeout {
                return Err(HalError::Timeout {
                    what: format!("a frame from camera '{}'", self.name),
                    after: timeout,
                });
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

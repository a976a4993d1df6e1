//! Recorder throughput: how fast [`BagWriter`] puts messages into a file (the figure behind
//! `teamtree bag bench`). Payloads are real sensor_msgs/JointState (14 joints, Baxter's two
//! arms) and sensor_msgs/Image messages encoded by the CDR codec, written with the default
//! options (256 KiB chunks, flush every second) and closed (summary written).

use std::path::Path;
use std::time::Instant;

use crate::cdr::{self, Value};
use crate::types::{Header, JointState, RosMessage, Time};
use crate::DriverError;

use super::{BagOptions, BagWriter};

/// One measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct Throughput {
    pub messages: u64,
    pub payload_bytes: u64,
    pub seconds: f64,
    pub messages_per_s: f64,
    /// Payload megabytes (10^6 bytes) per second.
    pub mb_per_s: f64,
    pub file_bytes: u64,
}

fn image_value(width: u32, height: u32, i: u64) -> Value {
    let stamp = Time::from_nanos(i * 33_000_000);
    let data = (0..width as usize * height as usize * 3)
        .map(|k| Value::U8((k as u64 + i) as u8))
        .collect();
    Value::Struct(vec![
        (
            "header".into(),
            Value::Struct(vec![
                (
                    "stamp".into(),
                    Value::Struct(vec![
                        ("sec".into(), Value::I32(stamp.sec)),
                        ("nanosec".into(), Value::U32(stamp.nanosec)),
                    ]),
                ),
                (
                    "frame_id".into(),
                    Value::String("kinect2_rgb_optical_frame".into()),
                ),
            ]),
        ),
        ("height".into(), Value::U32(height)),
        ("width".into(), Value::U32(width)),
        ("encoding".into(), Value::String("bgr8".into())),
        ("is_bigendian".into(), Value::U8(0)),
        ("step".into(), Value::U32(width * 3)),
        ("data".into(), Value::Array(data)),
    ])
}

/// Write `messages` messages to `path`: JointStates, or `width`x`height` bgr8 Images when
/// `image` is `Some((width, height))`. Payloads are encoded once, outside the timed part.
pub fn writer_throughput(
    path: &Path,
    messages: u64,
    image: Option<(u32, u32)>,
) -> Result<Throughput, DriverError> {
    let mut w = BagWriter::create(path, BagOptions::default())?;
    let (topic, ty, payload) = match image {
        Some((wd, ht)) => {
            let p =
                cdr::encode_payload(w.registry(), "sensor_msgs/Image", &image_value(wd, ht, 0))?;
            ("/kinect2/qhd/image_color", "sensor_msgs/Image", p)
        }
        None => {
            let names: Vec<String> = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
                .iter()
                .flat_map(|j| [format!("left_{j}"), format!("right_{j}")])
                .collect();
            let js = JointState {
                header: Header::default(),
                position: vec![0.1; names.len()],
                velocity: vec![0.0; names.len()],
                effort: vec![0.0; names.len()],
                name: names,
            };
            (
                "/robot/joint_states",
                "sensor_msgs/JointState",
                js.to_payload(w.registry())?,
            )
        }
    };
    w.add_topic(topic, ty)?;
    let start = Instant::now();
    for i in 0..messages {
        w.write_raw(topic, i * 10_000_000, i * 10_000_000, &payload)?;
    }
    let stats = w.finish()?;
    let seconds = start.elapsed().as_secs_f64().max(1e-9);
    let file_bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    Ok(Throughput {
        messages: stats.messages,
        payload_bytes: stats.payload_bytes,
        seconds,
        messages_per_s: stats.messages as f64 / seconds,
        mb_per_s: stats.payload_bytes as f64 / 1e6 / seconds,
        file_bytes,
    })
}

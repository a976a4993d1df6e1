//! teamtree's ROS 2 side, without a ROS install.
//!
//! - [`msg`]: parse ROS 2 `.msg` definitions; a registry with the types shipped in
//!   `drivers/msg/` (std_msgs/Header, builtin_interfaces/Time, sensor_msgs/JointState,
//!   baxter_core_msgs/JointCommand, teamtree_msgs/PeerState) and MCAP `ros2msg` schema text.
//! - [`cdr`]: a CDR codec (little-endian, XCDR1 alignment as rmw uses it, optional 4-byte
//!   encapsulation header `00 01 00 00`) driven by those definitions; truncated or garbled
//!   bytes are a [`DriverError`] naming the field, never a panic.
//! - [`types`]: hand-written serde structs for the types the code uses, with conversions to and
//!   from the runtime's [`teamtree_runtime::PeerMessage`].
//! - [`dds`]: [`DdsTransport`], the runtime's `Transport` over DDS (ros2-client on RustDDS):
//!   topic `rt/teamtree/peer_state`, type `teamtree_msgs::msg::dds_::PeerState_`, reliable,
//!   keep-last 10, transient-local.
//! - [`latency`]: peer-state latency between two processes (behind `teamtree bench peer-latency`).
//! - DDS Security for every participant ([`RosLink::security`], [`DdsConfig::security`]): a
//!   directory of SROS2-named files ([`SECURITY_FILES`]); needs the cargo feature `security`.
//!
//! Not here yet: the Baxter arm and gripper driver, cameras, speech topics, MCAP record/replay.
//!
//! Every test or demo that starts DDS keeps its traffic on this machine: the DDS tests re-run
//! themselves inside a loopback-only network namespace (see `tests/dds.rs`).

pub mod bag;
pub mod baxter;
pub mod camera;
pub mod camera_publisher;
pub mod cdr;
pub mod dds;
pub mod emulator;
mod error;
pub mod intent_topics;
pub mod latency;
pub mod local_audio;
pub mod msg;
pub mod netns;
mod node;
pub mod speech;
pub mod types;

pub use bag::{bag_info, read_bag, BagInfo, BagOptions, BagWriter};
pub use camera::{CameraTopics, RosCamera};
pub use camera_publisher::CameraPublisher;
pub use dds::{DdsConfig, DdsStats, DdsTransport};
pub use error::DriverError;
pub use local_audio::{AudioCommands, LocalAudioSpeech};
pub use node::{check_security_dir, RosLink, SECURITY_BUILT_IN, SECURITY_FILES};
pub use speech::{ConsoleSpeech, RosListener, RosSpeech, SpeechTopics};

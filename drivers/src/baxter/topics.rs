//! Baxter's topic names (as ros1_bridge exposes them to ROS 2), their QoS, and opening a DDS
//! node for them. Shared by the driver and the emulator so both ends agree by construction.

use std::net::IpAddr;

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{Context, MessageTypeName, Node, Publisher, QosProfile, Subscription};
use serde::{de::DeserializeOwned, Serialize};

use crate::dds::topic_name;
use crate::node::{open_node, RosLink};
use crate::DriverError;

/// One of Baxter's two limbs (the HAL's side).
pub use teamtree_hal::Side;

pub const JOINT_STATES: &str = "robot/joint_states";
pub const SUPER_ENABLE: &str = "robot/set_super_enable";
pub const ROBOT_STATE: &str = "robot/state";
pub const SUPER_RESET: &str = "robot/set_super_reset";
pub const SUPER_STOP: &str = "robot/set_super_stop";
/// Read by the robot's realtime loop; persists until someone sets it again.
pub const JOINT_STATE_PUBLISH_RATE: &str = "robot/joint_state_publish_rate";

/// The speed ratio of position moves (0..1, the robot's default 0.3); persists between users.
pub fn speed_ratio(side: Side) -> String {
    format!("robot/limb/{}/set_speed_ratio", side.as_str())
}
/// Without a command for this long the limb holds (the robot's default 0.2 s); persists.
pub fn command_timeout(side: Side) -> String {
    format!("robot/limb/{}/joint_command_timeout", side.as_str())
}

pub fn joint_command(side: Side) -> String {
    format!("robot/limb/{}/joint_command", side.as_str())
}
pub fn gripper_command(side: Side) -> String {
    format!("robot/end_effector/{}_gripper/command", side.as_str())
}
pub fn gripper_state(side: Side) -> String {
    format!("robot/end_effector/{}_gripper/state", side.as_str())
}

/// Where the robot (or emulator) is on DDS.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BaxterDds {
    /// DDS domain id (ROS_DOMAIN_ID), 0..=232.
    pub domain_id: u16,
    /// Restrict DDS to the interfaces with these addresses (`127.0.0.1`: this machine only).
    pub only_networks: Vec<IpAddr>,
}

/// The QoS of every Baxter topic: what ros1_bridge's ROS 2 side uses (rclcpp defaults:
/// reliable, volatile, keep-last 10). Publishing never blocks a 100 Hz loop: a full send window
/// fails the write, which the caller counts.
pub fn qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// The QoS of the robot settings (speed ratio, command timeout, joint-state rate): the SDK
/// publishes them latched, which ros1_bridge maps to transient-local, so a robot that starts
/// (or a bridge that connects) after the driver still gets the last value.
pub fn settings_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// A DDS participant with one node; endpoints are made with [`Endpoints::publisher`] and
/// [`Endpoints::subscription`]. Field order is drop order: node before context.
pub struct Endpoints {
    node: Node,
    _context: Context,
}

fn dds_err(what: &str) -> impl Fn(ros2_client::CreateError) -> DriverError + '_ {
    move |e| DriverError::Dds {
        what: what.to_string(),
        reason: e.to_string(),
    }
}

impl Endpoints {
    pub fn open(cfg: &BaxterDds, node: &str) -> Result<Endpoints, DriverError> {
        let (context, node) = open_node(&RosLink {
            domain_id: cfg.domain_id,
            only_networks: cfg.only_networks.clone(),
            node_name: node.to_string(),
            security: None,
        })?;
        Ok(Endpoints {
            node,
            _context: context,
        })
    }

    pub fn publisher<M: Serialize>(
        &mut self,
        topic: &str,
        pkg: &str,
        ty: &str,
    ) -> Result<Publisher<M>, DriverError> {
        self.publisher_with(topic, pkg, ty, qos())
    }

    pub fn publisher_with<M: Serialize>(
        &mut self,
        topic: &str,
        pkg: &str,
        ty: &str,
        q: QosProfile,
    ) -> Result<Publisher<M>, DriverError> {
        let t = self
            .node
            .create_topic(&topic_name(topic)?, MessageTypeName::new(pkg, ty), &q)
            .map_err(dds_err("creating a topic"))?;
        self.node
            .create_publisher::<M>(&t, Some(q))
            .map_err(dds_err("creating a writer"))
    }

    pub fn subscription<M: DeserializeOwned + 'static>(
        &mut self,
        topic: &str,
        pkg: &str,
        ty: &str,
    ) -> Result<Subscription<M>, DriverError> {
        self.subscription_with(topic, pkg, ty, qos())
    }

    pub fn subscription_with<M: DeserializeOwned + 'static>(
        &mut self,
        topic: &str,
        pkg: &str,
        ty: &str,
        q: QosProfile,
    ) -> Result<Subscription<M>, DriverError> {
        let t = self
            .node
            .create_topic(&topic_name(topic)?, MessageTypeName::new(pkg, ty), &q)
            .map_err(dds_err("creating a topic"))?;
        self.node
            .create_subscription::<M>(&t, Some(q))
            .map_err(dds_err("creating a reader"))
    }
}

/// Hears `/robot/joint_states` on its own participant (a view of the robot, not its driver).
pub struct JointStateReader {
    sub: Subscription<crate::types::JointState>,
    /// Samples that did not decode.
    pub rejected: u64,
    _endpoints: Endpoints,
}

impl JointStateReader {
    pub fn open(cfg: &BaxterDds, node: &str) -> Result<JointStateReader, DriverError> {
        let mut ep = Endpoints::open(cfg, node)?;
        let sub = ep.subscription(JOINT_STATES, "sensor_msgs", "JointState")?;
        Ok(JointStateReader {
            sub,
            rejected: 0,
            _endpoints: ep,
        })
    }

    /// What arrived since the last call.
    pub fn drain(&mut self) -> Vec<crate::types::JointState> {
        drain(&self.sub, &mut self.rejected)
    }
}

/// Publish without blocking; `Ok(false)` when the send window was full (the sample is dropped).
pub fn publish<M: Serialize>(p: &Publisher<M>, m: M) -> Result<bool, DriverError> {
    match p.publish(m) {
        Ok(()) => Ok(true),
        Err(ros2_client::WriteError::WouldBlock { .. }) => Ok(false),
        Err(e) => Err(DriverError::Dds {
            what: "publishing".into(),
            reason: e.to_string(),
        }),
    }
}

/// Everything that arrived on `s` (samples that do not deserialize are counted in `rejected`).
pub fn drain<M: DeserializeOwned + 'static>(s: &Subscription<M>, rejected: &mut u64) -> Vec<M> {
    let mut out = Vec::new();
    for _ in 0..10_000 {
        match s.take() {
            Ok(Some((m, _))) => out.push(m),
            Ok(None) => break,
            Err(e) => {
                *rejected += 1;
                tracing::warn!("sample rejected: {e}");
            }
        }
    }
    out
}

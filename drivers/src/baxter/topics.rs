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
        let t = self
            .node
            .create_topic(&topic_name(topic)?, MessageTypeName::new(pkg, ty), &qos())
            .map_err(dds_err("creating a topic"))?;
        self.node
            .create_publisher::<M>(&t, Some(qos()))
            .map_err(dds_err("creating a writer"))
    }

    pub fn subscription<M: DeserializeOwned + 'static>(
        &mut self,
        topic: &str,
        pkg: &str,
        ty: &str,
    ) -> Result<Subscription<M>, DriverError> {
        let t = self
            .node
            .create_topic(&topic_name(topic)?, MessageTypeName::new(pkg, ty), &qos())
            .map_err(dds_err("creating a topic"))?;
        self.node
            .create_subscription::<M>(&t, Some(qos()))
            .map_err(dds_err("creating a reader"))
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

//! The team transport over DDS (ros2-client on RustDDS, no ROS install).
//!
//! Every agent publishes its [`PeerMessage`] as `teamtree_msgs/PeerState` on
//! `rt/teamtree/peer_state` (DDS type `teamtree_msgs::msg::dds_::PeerState_`) and reads the
//! others' from the same topic. QoS, on purpose:
//! - reliable: a state that is sent arrives unless the link is really down (the runtime's
//!   heartbeat re-sends it anyway, so loss costs latency, not correctness);
//! - keep-last 10 (rclcpp's default depth): a reader that falls behind sees the newest states,
//!   which are all it needs because each message is the sender's whole state;
//! - transient-local: a late joiner (a restarted agent) gets the writers' latest states at once
//!   and learns what is done without waiting for a heartbeat.
//! - publishing never blocks the 10 Hz loop: a full send window drops the sample
//!   ([`WhenFull::Fail`]); the next heartbeat carries the same state.

use std::net::IpAddr;
use std::path::PathBuf;

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{Context, MessageTypeName, Name, Node, Publisher, QosProfile, Subscription};
use teamtree_runtime::{PeerMessage, RuntimeError, Transport};

use crate::node::{open_node, RosLink};
use crate::types::PeerState;
use crate::DriverError;

/// How to reach the team.
#[derive(Debug, Clone, PartialEq)]
pub struct DdsConfig {
    /// DDS domain id (ROS_DOMAIN_ID); 0..=232.
    pub domain_id: u16,
    /// ROS topic name, without the `rt/` prefix: `teamtree/peer_state` -> DDS `rt/teamtree/peer_state`.
    pub topic: String,
    /// ROS node name (letters, digits, `_`; other characters become `_`).
    pub node_name: String,
    /// Use only the interfaces with these addresses for multicast and announced locators
    /// (`127.0.0.1` keeps discovery and data on this machine). Empty: every interface.
    pub only_networks: Vec<IpAddr>,
    /// History depth of reader and writer (>= 1).
    pub depth: usize,
    /// DDS Security directory (see [`crate::SECURITY_FILES`]); `None`: plain DDS.
    pub security: Option<PathBuf>,
}

impl Default for DdsConfig {
    fn default() -> Self {
        DdsConfig {
            domain_id: 0,
            topic: DEFAULT_TOPIC.into(),
            node_name: "teamtree".into(),
            only_networks: Vec::new(),
            depth: 10,
            security: None,
        }
    }
}

/// The default team topic (ROS name).
pub const DEFAULT_TOPIC: &str = "teamtree/peer_state";

/// The QoS of the team topic (see the module doc).
pub fn peer_state_qos(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast {
            depth: depth.max(1),
        })
}

/// Split `a/b/c` into the ROS namespace `/a/b` and base name `c`.
pub fn topic_name(topic: &str) -> Result<Name, DriverError> {
    let t = topic.trim().trim_start_matches('/');
    let (ns, base) = match t.rsplit_once('/') {
        Some((ns, base)) => (format!("/{ns}"), base),
        None => ("/".to_string(), t),
    };
    Name::new(&ns, base).map_err(|e| DriverError::Config {
        what: format!("topic '{topic}' is not a ROS name: {e}"),
    })
}

/// A valid ROS node name made from any text: letters, digits and single `_`, starting with a
/// letter (`robot-1` -> `robot_1`, `1st` -> `tt_1st`).
pub fn node_name(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    while out.contains("__") {
        out = out.replace("__", "_");
    }
    if !out.starts_with(|c: char| c.is_ascii_alphabetic()) {
        out.insert_str(0, "tt_");
    }
    out
}

/// Counters of one transport.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DdsStats {
    pub published: u64,
    /// Samples the writer refused (send window full): the next heartbeat re-sends the state.
    pub publish_dropped: u64,
    pub received: u64,
    /// Samples that did not deserialize or convert (logged and skipped).
    pub rejected: u64,
}

/// One agent's DDS participant with a writer and a reader on the team topic.
pub struct DdsTransport {
    // Field order is drop order: endpoints before the node before the context.
    publisher: Publisher<PeerState>,
    subscription: Subscription<PeerState>,
    _node: Node,
    _context: Context,
    self_name: Option<String>,
    stats: DdsStats,
}

impl DdsTransport {
    pub fn new(config: &DdsConfig) -> Result<DdsTransport, DriverError> {
        let dds = |what: &str| {
            let what = what.to_string();
            move |e: ros2_client::CreateError| DriverError::Dds {
                what: what.clone(),
                reason: e.to_string(),
            }
        };
        let topic = topic_name(&config.topic)?;
        let (context, mut node) = open_node(&RosLink {
            domain_id: config.domain_id,
            only_networks: config.only_networks.clone(),
            node_name: node_name(&config.node_name),
            security: config.security.clone(),
        })?;
        let qos = peer_state_qos(config.depth);
        let t = node
            .create_topic(
                &topic,
                MessageTypeName::new("teamtree_msgs", "PeerState"),
                &qos,
            )
            .map_err(dds("creating the topic"))?;
        let publisher = node
            .create_publisher::<PeerState>(&t, Some(qos.clone()))
            .map_err(dds("creating the writer"))?;
        let subscription = node
            .create_subscription::<PeerState>(&t, Some(qos))
            .map_err(dds("creating the reader"))?;
        Ok(DdsTransport {
            publisher,
            subscription,
            _node: node,
            _context: context,
            self_name: None,
            stats: DdsStats::default(),
        })
    }

    pub fn stats(&self) -> DdsStats {
        self.stats
    }

    /// Publish a raw PeerState (tests, tools).
    pub fn publish_state(&mut self, state: PeerState) -> Result<(), DriverError> {
        match self.publisher.publish(state) {
            Ok(()) => {
                self.stats.published += 1;
                Ok(())
            }
            Err(ros2_client::WriteError::WouldBlock { .. }) => {
                self.stats.publish_dropped += 1;
                tracing::debug!("peer state dropped: send window full");
                Ok(())
            }
            Err(e) => Err(DriverError::Dds {
                what: "publishing".into(),
                reason: e.to_string(),
            }),
        }
    }

    /// Everything that arrived, as wire messages, including ones that would not convert.
    pub fn drain_states(&mut self) -> Vec<PeerState> {
        let mut out = Vec::new();
        // Bounded: a reader holds at most `depth` samples per writer; this guards against a
        // reader that keeps failing without consuming.
        for _ in 0..100_000 {
            match self.subscription.take() {
                Ok(Some((m, _info))) => out.push(m),
                Ok(None) => break,
                Err(e) => {
                    self.stats.rejected += 1;
                    tracing::warn!("peer state rejected: {e}");
                }
            }
        }
        out
    }
}

impl Transport for DdsTransport {
    fn publish(&mut self, msg: &PeerMessage) -> Result<(), RuntimeError> {
        self.self_name.get_or_insert_with(|| msg.from.0.clone());
        self.publish_state(PeerState::from(msg)).map_err(Into::into)
    }

    fn drain(&mut self) -> Result<Vec<PeerMessage>, RuntimeError> {
        let mut out = Vec::new();
        for s in self.drain_states() {
            if self.self_name.as_deref() == Some(s.from.as_str()) {
                continue;
            }
            match PeerMessage::try_from(&s) {
                Ok(m) => {
                    self.stats.received += 1;
                    out.push(m);
                }
                Err(e) => {
                    self.stats.rejected += 1;
                    tracing::warn!("peer state from '{}' rejected: {e}", s.from);
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_names_map_to_ros_names() {
        let n = topic_name("teamtree/peer_state").expect("valid");
        assert_eq!(n.to_string(), "/teamtree/peer_state");
        assert!(topic_name("teamtree/peer-state").is_err());
        assert!(topic_name("").is_err());
    }

    #[test]
    fn node_names_are_sanitised() {
        assert_eq!(node_name("robot-1"), "robot_1");
        assert_eq!(node_name("1st"), "tt_1st");
        assert_eq!(node_name("a..b"), "a_b");
    }

    #[test]
    fn qos_is_reliable_transient_local_depth_10() {
        let q = peer_state_qos(10);
        assert_eq!(q.durability, Durability::TransientLocal);
        assert_eq!(q.history, History::KeepLast { depth: 10 });
        assert!(matches!(
            q.reliability,
            ros2_client::qos::Reliability::Reliable { .. }
        ));
    }
}

//! What the intent system and the dialogues tell the ROS graph, so that any ROS 2 tool (or a
//! teammate's process) can follow them: `teamtree_msgs/ObjectStatus` on
//! `/teamtree/object_status` (the seed's per-object SimScore, Chance, Started, Done) and
//! `teamtree_msgs/DialogueTurn` on `/teamtree/dialogue` (every turn of the collision, fault
//! and request dialogues). Both reliable, volatile, keep-last 100: a late joiner does not need
//! old beliefs, and a burst of turns must not be lost.

use std::sync::Mutex;

use ros2_client::qos::{Durability, History};
use ros2_client::{Context, MessageTypeName, Node, Publisher, QosProfile, Subscription};
use serde::{Deserialize, Serialize};

use crate::node::{open_node, RosLink};
use crate::types::{RosMessage, Time};
use crate::DriverError;

/// ROS names of the topics.
pub const OBJECT_STATUS_TOPIC: &str = "/teamtree/object_status";
pub const DIALOGUE_TOPIC: &str = "/teamtree/dialogue";
/// Where `teamtree run --record` keeps every progress line (teamtree_msgs/RunEvent).
pub const EVENTS_TOPIC: &str = "/teamtree/events";

/// teamtree_msgs/RunEvent.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunEvent {
    pub stamp: Time,
    pub agent: String,
    pub kind: String,
    pub text: String,
}

impl RunEvent {
    pub const KIND_PROGRESS: &'static str = "progress";
    pub const KIND_COLLISION: &'static str = "collision";
    pub const KIND_FAULT: &'static str = "fault";
    pub const KIND_DIALOGUE: &'static str = "dialogue";
}

impl RosMessage for RunEvent {
    const TYPE: &'static str = "teamtree_msgs/RunEvent";
}

/// teamtree_msgs/ObjectStatus.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ObjectStatus {
    pub stamp: Time,
    pub observer: String,
    pub person: String,
    pub object: String,
    pub sim_score: f64,
    pub chance: u32,
    pub started: bool,
    pub done: bool,
}

/// teamtree_msgs/DialogueTurn.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DialogueTurn {
    pub stamp: Time,
    pub topic: String,
    pub speaker: String,
    pub text: String,
    pub object: String,
    pub resolution: String,
}

impl DialogueTurn {
    pub const TOPIC_COLLISION: &'static str = "collision";
    pub const TOPIC_FAULT: &'static str = "fault";
    pub const TOPIC_REQUEST: &'static str = "request";
}

impl RosMessage for ObjectStatus {
    const TYPE: &'static str = "teamtree_msgs/ObjectStatus";
}

impl RosMessage for DialogueTurn {
    const TYPE: &'static str = "teamtree_msgs/DialogueTurn";
}

/// Reliable, volatile, keep-last 100.
pub fn intent_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 100 })
}

/// Publishes object status and dialogue turns (see the module doc).
pub struct IntentPublisher {
    status: Mutex<Publisher<ObjectStatus>>,
    dialogue: Mutex<Publisher<DialogueTurn>>,
    _node: Node,
    _context: Context,
}

impl IntentPublisher {
    pub fn new(link: &RosLink) -> Result<IntentPublisher, DriverError> {
        let (context, mut node) = open_node(link)?;
        let qos = intent_qos();
        let status =
            publisher::<ObjectStatus>(&mut node, OBJECT_STATUS_TOPIC, "ObjectStatus", &qos)?;
        let dialogue = publisher::<DialogueTurn>(&mut node, DIALOGUE_TOPIC, "DialogueTurn", &qos)?;
        Ok(IntentPublisher {
            status: Mutex::new(status),
            dialogue: Mutex::new(dialogue),
            _node: node,
            _context: context,
        })
    }

    pub fn object_status(&self, m: ObjectStatus) -> Result<(), DriverError> {
        let p = self
            .status
            .lock()
            .map_err(|_| poisoned(OBJECT_STATUS_TOPIC))?;
        p.publish(m).map_err(|e| DriverError::Dds {
            what: format!("publishing on {OBJECT_STATUS_TOPIC}"),
            reason: format!("{e:?}"),
        })
    }

    pub fn dialogue(&self, m: DialogueTurn) -> Result<(), DriverError> {
        let p = self.dialogue.lock().map_err(|_| poisoned(DIALOGUE_TOPIC))?;
        p.publish(m).map_err(|e| DriverError::Dds {
            what: format!("publishing on {DIALOGUE_TOPIC}"),
            reason: format!("{e:?}"),
        })
    }
}

/// Hears object status and dialogue turns (the live view of a team on a domain).
pub struct IntentSubscriber {
    status: Subscription<ObjectStatus>,
    dialogue: Subscription<DialogueTurn>,
    /// Samples that did not decode (each topic's next sample is independent of them).
    pub rejected: u64,
    _node: Node,
    _context: Context,
}

impl IntentSubscriber {
    pub fn new(link: &RosLink) -> Result<IntentSubscriber, DriverError> {
        let (context, mut node) = open_node(link)?;
        let qos = intent_qos();
        let status =
            subscription::<ObjectStatus>(&mut node, OBJECT_STATUS_TOPIC, "ObjectStatus", &qos)?;
        let dialogue =
            subscription::<DialogueTurn>(&mut node, DIALOGUE_TOPIC, "DialogueTurn", &qos)?;
        Ok(IntentSubscriber {
            status,
            dialogue,
            rejected: 0,
            _node: node,
            _context: context,
        })
    }

    /// What arrived since the last call (a sample that does not decode is counted in
    /// `rejected` and skipped).
    pub fn drain(&mut self) -> (Vec<ObjectStatus>, Vec<DialogueTurn>) {
        use crate::baxter::topics::drain;
        (
            drain(&self.status, &mut self.rejected),
            drain(&self.dialogue, &mut self.rejected),
        )
    }
}

/// The topic `topic` of type teamtree_msgs/`ty`.
fn topic(
    node: &mut Node,
    topic: &str,
    ty: &str,
    qos: &QosProfile,
) -> Result<rustdds::Topic, DriverError> {
    let name = crate::dds::topic_name(topic)?;
    node.create_topic(&name, MessageTypeName::new("teamtree_msgs", ty), qos)
        .map_err(|e| DriverError::Dds {
            what: format!("creating topic {topic}"),
            reason: e.to_string(),
        })
}

fn subscription<M: 'static + for<'de> Deserialize<'de>>(
    node: &mut Node,
    topic: &str,
    ty: &str,
    qos: &QosProfile,
) -> Result<Subscription<M>, DriverError> {
    let t = self::topic(node, topic, ty, qos)?;
    node.create_subscription::<M>(&t, Some(qos.clone()))
        .map_err(|e| DriverError::Dds {
            what: format!("subscribing to {topic}"),
            reason: e.to_string(),
        })
}

fn poisoned(topic: &str) -> DriverError {
    DriverError::Dds {
        what: format!("publishing on {topic}"),
        reason: "lock poisoned".into(),
    }
}

fn publisher<M: Serialize>(
    node: &mut Node,
    topic: &str,
    ty: &str,
    qos: &QosProfile,
) -> Result<Publisher<M>, DriverError> {
    let t = self::topic(node, topic, ty, qos)?;
    node.create_publisher::<M>(&t, Some(qos.clone()))
        .map_err(|e| DriverError::Dds {
            what: format!("publishing on {topic}"),
            reason: e.to_string(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::MsgRegistry;

    fn status() -> ObjectStatus {
        ObjectStatus {
            stamp: Time {
                sec: 3,
                nanosec: 250_000_000,
            },
            observer: "left".into(),
            person: "human".into(),
            object: "cup".into(),
            sim_score: 0.97,
            chance: 6,
            started: true,
            done: false,
        }
    }

    #[test]
    fn both_round_trip_through_the_definitions() {
        let reg = MsgRegistry::builtin().expect("built-in definitions");
        let s = status();
        let bytes = s.to_payload(&reg).expect("encodes");
        assert_eq!(
            ObjectStatus::from_payload(&reg, &bytes).expect("decodes"),
            s
        );
        let d = DialogueTurn {
            stamp: Time { sec: 1, nanosec: 0 },
            topic: DialogueTurn::TOPIC_FAULT.into(),
            speaker: "left".into(),
            text: "I missed the cup. Can we try again?".into(),
            object: "cup".into(),
            resolution: String::new(),
        };
        let bytes = d.to_payload(&reg).expect("encodes");
        assert_eq!(
            DialogueTurn::from_payload(&reg, &bytes).expect("decodes"),
            d
        );
        let e = RunEvent {
            stamp: Time { sec: 4, nanosec: 7 },
            agent: "left".into(),
            kind: RunEvent::KIND_FAULT.into(),
            text: "FAULT: missed the cup".into(),
        };
        let bytes = e.to_payload(&reg).expect("encodes");
        assert_eq!(RunEvent::from_payload(&reg, &bytes).expect("decodes"), e);
    }

    #[test]
    fn object_status_bytes_are_pinned_and_agree_with_serde_cdr() {
        let reg = MsgRegistry::builtin().expect("built-in definitions");
        let ours = status().to_payload(&reg).expect("encodes");
        // Encapsulation CDR_LE, then stamp (3, 250000000), three strings (length with NUL),
        // the float64 aligned to 8, uint32 6, bools 1 and 0.
        let mut want = vec![0, 1, 0, 0];
        want.extend(3i32.to_le_bytes());
        want.extend(250_000_000u32.to_le_bytes());
        for s in ["left", "human", "cup"] {
            while (want.len() - 4) % 4 != 0 {
                want.push(0);
            }
            want.extend((s.len() as u32 + 1).to_le_bytes());
            want.extend(s.as_bytes());
            want.push(0);
        }
        while (want.len() - 4) % 8 != 0 {
            want.push(0);
        }
        want.extend(0.97f64.to_le_bytes());
        want.extend(6u32.to_le_bytes());
        want.extend([1, 0]);
        assert_eq!(ours, want);
        // What ros2-client puts on the wire for the serde struct.
        let wire = rustdds::cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&status())
            .expect("serde CDR");
        assert_eq!(&ours[4..], &wire[..]);
    }

    #[test]
    fn a_truncated_payload_is_an_error_naming_a_field() {
        let reg = MsgRegistry::builtin().expect("built-in definitions");
        let bytes = status().to_payload(&reg).expect("encodes");
        let e = ObjectStatus::from_payload(&reg, &bytes[..bytes.len() - 3]).expect_err("short");
        assert!(
            e.to_string().contains("chance")
                || e.to_string().contains("started")
                || e.to_string().contains("done"),
            "{e}"
        );
    }
}

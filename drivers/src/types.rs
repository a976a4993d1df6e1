//! One struct per ROS message type the code uses. Fields are in `.msg` order, and both the DDS
//! path (ros2-client) and the bag write them with serde's CDR (`cdr-encoding`), so what is on
//! the wire and what is in an MCAP file cannot drift apart. The definition-driven codec
//! ([`crate::cdr`]) stays for bags of types without a struct, and names the field when a
//! payload does not decode.

use byteorder::{BigEndian, LittleEndian};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use teamtree_runtime::{AgentId, AgentKind, Claim, Grant, PeerMessage, Seen};
use teamtree_tree::NodeId;

use crate::cdr;
use crate::msg::MsgRegistry;
use crate::DriverError;

/// A message type with a `.msg` definition in the registry, (de)serialised by serde's CDR.
pub trait RosMessage: Serialize + DeserializeOwned {
    /// `pkg/Type`.
    const TYPE: &'static str;

    /// CDR payload with the encapsulation header (CDR_LE), as in MCAP and on DDS. The type
    /// must be in `reg` (a bag carries its definition as the channel's schema).
    fn to_payload(&self, reg: &MsgRegistry) -> Result<Vec<u8>, DriverError> {
        if reg.get(Self::TYPE).is_none() {
            return Err(DriverError::UnknownType {
                name: Self::TYPE.into(),
                used_by: "a message to write".into(),
            });
        }
        let body = rustdds::cdr_encoding::to_vec::<_, LittleEndian>(self).map_err(|e| {
            DriverError::Encode {
                field: Self::TYPE.into(),
                what: e.to_string(),
            }
        })?;
        let mut out = Vec::with_capacity(body.len() + 4);
        out.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
        out.extend(body);
        Ok(out)
    }

    /// From a payload with its encapsulation header (CDR_LE or CDR_BE). A payload that does
    /// not decode gets the definition-driven decoder's error, which names the field.
    fn from_payload(reg: &MsgRegistry, bytes: &[u8]) -> Result<Self, DriverError> {
        let decoded = match bytes.get(..4) {
            Some([0x00, 0x01, _, _]) => {
                rustdds::cdr_encoding::from_bytes::<Self, LittleEndian>(&bytes[4..])
            }
            Some([0x00, 0x00, _, _]) => {
                rustdds::cdr_encoding::from_bytes::<Self, BigEndian>(&bytes[4..])
            }
            _ => return Err(named_error::<Self>(reg, bytes, "not a CDR payload")),
        };
        match decoded {
            Ok((v, _)) => Ok(v),
            Err(e) => Err(named_error::<Self>(reg, bytes, &e.to_string())),
        }
    }
}

/// Why `bytes` is not a `T`, from the definition-driven decoder (it names the field), or
/// serde's `what` where that decoder finds nothing wrong.
fn named_error<T: RosMessage>(reg: &MsgRegistry, bytes: &[u8], what: &str) -> DriverError {
    match cdr::decode_payload(reg, T::TYPE, bytes) {
        Err(e) => e,
        Ok(_) => DriverError::Convert {
            field: T::TYPE.into(),
            what: what.to_string(),
        },
    }
}

// ---- builtin_interfaces / std_msgs ------------------------------------------------------------

/// builtin_interfaces/Time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds (saturating at i32::MAX seconds).
    pub fn from_nanos(ns: u64) -> Time {
        Time {
            sec: i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

impl RosMessage for Time {
    const TYPE: &'static str = "builtin_interfaces/Time";
}

/// std_msgs/Header.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

impl RosMessage for Header {
    const TYPE: &'static str = "std_msgs/Header";
}

// ---- sensor_msgs / baxter_core_msgs -----------------------------------------------------------

/// sensor_msgs/JointState.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    pub header: Header,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

impl RosMessage for JointState {
    const TYPE: &'static str = "sensor_msgs/JointState";
}

/// baxter_core_msgs/JointCommand (the Baxter SDK's arm command).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointCommand {
    pub mode: i32,
    pub command: Vec<f64>,
    pub names: Vec<String>,
}

impl JointCommand {
    pub const POSITION_MODE: i32 = 1;
    pub const VELOCITY_MODE: i32 = 2;
    pub const TORQUE_MODE: i32 = 3;
    pub const RAW_POSITION_MODE: i32 = 4;
}

impl RosMessage for JointCommand {
    const TYPE: &'static str = "baxter_core_msgs/JointCommand";
}

// ---- geometry_msgs / trajectory_msgs -----------------------------------------------------------

/// builtin_interfaces/Duration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RosDuration {
    pub sec: i32,
    pub nanosec: u32,
}

impl RosDuration {
    /// From nanoseconds (saturating at i32::MAX seconds).
    pub fn from_nanos(ns: u64) -> RosDuration {
        RosDuration {
            sec: i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

impl RosMessage for RosDuration {
    const TYPE: &'static str = "builtin_interfaces/Duration";
}

/// geometry_msgs/Point.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// geometry_msgs/Quaternion (identity by default, as in the .msg).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Quaternion {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// geometry_msgs/Vector3.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// geometry_msgs/Transform.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// geometry_msgs/TransformStamped: `child_frame_id` in `header.frame_id`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// tf2_msgs/TFMessage: what `/tf` and `/tf_static` carry.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}

impl RosMessage for TfMessage {
    const TYPE: &'static str = "tf2_msgs/TFMessage";
}

/// std_msgs/String (e.g. `/robot_description`, the URDF).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}

impl RosMessage for StringMsg {
    const TYPE: &'static str = "std_msgs/String";
}

/// geometry_msgs/Pose.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// geometry_msgs/PoseStamped.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

impl RosMessage for PoseStamped {
    const TYPE: &'static str = "geometry_msgs/PoseStamped";
}

/// trajectory_msgs/JointTrajectoryPoint.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
    pub effort: Vec<f64>,
    pub time_from_start: RosDuration,
}

/// trajectory_msgs/JointTrajectory.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    pub header: Header,
    pub joint_names: Vec<String>,
    pub points: Vec<JointTrajectoryPoint>,
}

impl RosMessage for JointTrajectory {
    const TYPE: &'static str = "trajectory_msgs/JointTrajectory";
}

// ---- teamtree_msgs -----------------------------------------------------------------------------

/// teamtree_msgs/Ack.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Ack {
    pub agent: String,
    pub seq: u64,
    pub incarnation: u64,
}

/// teamtree_msgs/Grant.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GrantMsg {
    pub holder: String,
    pub incarnation: u64,
    pub node: u32,
    pub seq: u64,
}

/// teamtree_msgs/Claim.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ClaimMsg {
    pub node: u32,
    pub potential: f64,
    pub seq: u64,
}

/// teamtree_msgs/SkillChoice.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SkillChoice {
    pub node: u32,
    pub child: u32,
}

/// teamtree_msgs/PlannedDuration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PlannedDuration {
    pub node: u32,
    pub seconds: f64,
}

/// teamtree_msgs/PeerState: [`PeerMessage`] on the wire.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PeerState {
    pub from: String,
    pub kind: u8,
    pub tree_hash: u64,
    pub seq: u64,
    pub stamp: u64,
    pub seen: Vec<Ack>,
    /// At most one.
    pub claim: Vec<ClaimMsg>,
    /// At most one.
    pub working: Vec<u32>,
    pub done: Vec<u64>,
    pub skills: Vec<SkillChoice>,
    pub incarnation: u64,
    pub grants: Vec<GrantMsg>,
    pub plan: Vec<PlannedDuration>,
}

impl PeerState {
    pub const KIND_ROBOT: u8 = 0;
    pub const KIND_HUMAN: u8 = 1;
    pub const KIND_WITNESS: u8 = 2;
}

impl From<&PeerMessage> for PeerState {
    fn from(m: &PeerMessage) -> PeerState {
        PeerState {
            from: m.from.0.clone(),
            kind: match m.kind {
                AgentKind::Robot => PeerState::KIND_ROBOT,
                AgentKind::Human => PeerState::KIND_HUMAN,
                AgentKind::Witness => PeerState::KIND_WITNESS,
            },
            tree_hash: m.tree_hash,
            seq: m.seq,
            stamp: m.stamp,
            seen: m
                .seen
                .iter()
                .map(|s| Ack {
                    agent: s.agent.0.clone(),
                    seq: s.seq,
                    incarnation: s.incarnation,
                })
                .collect(),
            claim: m
                .claim
                .iter()
                .map(|c| ClaimMsg {
                    node: c.node.0,
                    potential: c.potential,
                    seq: c.seq,
                })
                .collect(),
            working: m.working.iter().map(|n| n.0).collect(),
            done: m.done.clone(),
            skills: m
                .skills
                .iter()
                .map(|(n, c)| SkillChoice {
                    node: n.0,
                    child: *c,
                })
                .collect(),
            incarnation: m.incarnation,
            grants: m
                .grants
                .iter()
                .map(|g| GrantMsg {
                    holder: g.holder.0.clone(),
                    incarnation: g.incarnation,
                    node: g.node.0,
                    seq: g.seq,
                })
                .collect(),
            plan: m
                .plan
                .iter()
                .map(|(n, s)| PlannedDuration {
                    node: n.0,
                    seconds: *s,
                })
                .collect(),
        }
    }
}

impl TryFrom<&PeerState> for PeerMessage {
    type Error = DriverError;
    fn try_from(p: &PeerState) -> Result<PeerMessage, DriverError> {
        let bad = |field: &str, what: String| DriverError::Convert {
            field: field.into(),
            what,
        };
        let kind = match p.kind {
            PeerState::KIND_ROBOT => AgentKind::Robot,
            PeerState::KIND_HUMAN => AgentKind::Human,
            PeerState::KIND_WITNESS => AgentKind::Witness,
            k => {
                return Err(bad(
                    "kind",
                    format!("{k} is not KIND_ROBOT (0), KIND_HUMAN (1) or KIND_WITNESS (2)"),
                ))
            }
        };
        if p.from.is_empty() {
            return Err(bad("from", "empty agent name".into()));
        }
        if p.claim.len() > 1 {
            return Err(bad("claim", format!("{} claims, at most 1", p.claim.len())));
        }
        if p.working.len() > 1 {
            return Err(bad(
                "working",
                format!("{} nodes, at most 1", p.working.len()),
            ));
        }
        if let Some(c) = p.claim.first().filter(|c| !c.potential.is_finite()) {
            return Err(bad(
                "claim[0].potential",
                format!("{} is not finite", c.potential),
            ));
        }
        if let Some((i, d)) = p
            .plan
            .iter()
            .enumerate()
            .find(|(_, d)| !(d.seconds.is_finite() && d.seconds >= 0.0))
        {
            return Err(bad(
                &format!("plan[{i}].seconds"),
                format!("{} is not a duration", d.seconds),
            ));
        }
        Ok(PeerMessage {
            from: AgentId(p.from.clone()),
            kind,
            tree_hash: p.tree_hash,
            incarnation: p.incarnation,
            seq: p.seq,
            stamp: p.stamp,
            seen: p
                .seen
                .iter()
                .map(|a| Seen {
                    agent: AgentId(a.agent.clone()),
                    incarnation: a.incarnation,
                    seq: a.seq,
                })
                .collect(),
            claim: p.claim.first().map(|c| Claim {
                node: NodeId(c.node),
                potential: c.potential,
                seq: c.seq,
            }),
            working: p.working.first().map(|n| NodeId(*n)),
            done: p.done.clone(),
            skills: p.skills.iter().map(|s| (NodeId(s.node), s.child)).collect(),
            grants: p
                .grants
                .iter()
                .map(|g| Grant {
                    holder: AgentId(g.holder.clone()),
                    incarnation: g.incarnation,
                    node: NodeId(g.node),
                    seq: g.seq,
                })
                .collect(),
            plan: p.plan.iter().map(|d| (NodeId(d.node), d.seconds)).collect(),
        })
    }
}

impl RosMessage for PeerState {
    const TYPE: &'static str = "teamtree_msgs/PeerState";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::MsgRegistry;

    fn wire<T: Serialize>(v: &T) -> Vec<u8> {
        rustdds::cdr_encoding::to_vec::<_, byteorder::LittleEndian>(v).expect("serde CDR")
    }

    #[test]
    fn joint_trajectory_and_pose_stamped_match_the_wire_format_and_round_trip() {
        let reg = MsgRegistry::builtin().expect("built-in definitions");
        let t = JointTrajectory {
            header: Header {
                stamp: Time::from_nanos(1_500_000_000),
                frame_id: "base".into(),
            },
            joint_names: vec!["left_s0".into(), "left_s1".into()],
            points: vec![
                JointTrajectoryPoint {
                    positions: vec![0.1, -0.2],
                    velocities: vec![0.0, 0.5],
                    accelerations: vec![],
                    effort: vec![],
                    time_from_start: RosDuration::from_nanos(20_000_000),
                },
                JointTrajectoryPoint {
                    positions: vec![0.2, -0.1],
                    velocities: vec![0.0, 0.0],
                    accelerations: vec![1.0, 1.0],
                    effort: vec![],
                    time_from_start: RosDuration::from_nanos(1_020_000_000),
                },
            ],
        };
        let bytes = t.to_payload(&reg).expect("encodes");
        assert_eq!(&bytes[4..], &wire(&t)[..]);
        assert_eq!(
            JointTrajectory::from_payload(&reg, &bytes).expect("decodes"),
            t
        );
        // Truncated inside the last point: the error names the field.
        let e = JointTrajectory::from_payload(&reg, &bytes[..bytes.len() - 6]).expect_err("short");
        assert!(e.to_string().contains("time_from_start"), "{e}");
        let p = PoseStamped {
            header: Header {
                stamp: Time::from_nanos(7),
                frame_id: "table".into(),
            },
            pose: Pose {
                position: Point {
                    x: 0.1,
                    y: 0.2,
                    z: 0.04,
                },
                orientation: Quaternion::default(),
            },
        };
        let bytes = p.to_payload(&reg).expect("encodes");
        assert_eq!(&bytes[4..], &wire(&p)[..]);
        assert_eq!(PoseStamped::from_payload(&reg, &bytes).expect("decodes"), p);
    }
}

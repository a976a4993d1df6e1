//! Hand-written message structs for the types the code uses. Fields are in `.msg` order, so
//! serde's CDR (what ros2-client puts on the wire) gives the same bytes as [`crate::cdr`]; the
//! [`RosMessage`] conversions go through the definition-driven codec, whose errors name fields.

use serde::{Deserialize, Serialize};
use teamtree_runtime::{AgentId, AgentKind, Claim, Grant, PeerMessage, Seen};
use teamtree_tree::NodeId;

use crate::cdr::{self, Value};
use crate::msg::MsgRegistry;
use crate::DriverError;

/// A message type with a `.msg` definition in the registry.
pub trait RosMessage: Sized {
    /// `pkg/Type`.
    const TYPE: &'static str;
    fn to_value(&self) -> Value;
    fn from_value(v: &Value) -> Result<Self, DriverError>;

    /// CDR payload with the encapsulation header (for MCAP and DDS).
    fn to_payload(&self, reg: &MsgRegistry) -> Result<Vec<u8>, DriverError> {
        cdr::encode_payload(reg, Self::TYPE, &self.to_value())
    }
    fn from_payload(reg: &MsgRegistry, bytes: &[u8]) -> Result<Self, DriverError> {
        Self::from_value(&cdr::decode_payload(reg, Self::TYPE, bytes)?)
    }
}

// ---- helpers to read a decoded struct -------------------------------------------------------

pub(crate) fn get<'a>(v: &'a Value, name: &str) -> Result<&'a Value, DriverError> {
    v.field(name).ok_or_else(|| DriverError::Convert {
        field: name.into(),
        what: "missing".into(),
    })
}

pub(crate) fn wrong(name: &str, want: &str, got: &Value) -> DriverError {
    DriverError::Convert {
        field: name.into(),
        what: format!("expected {want}, got {got:?}"),
    }
}

macro_rules! getter {
    ($fn:ident, $variant:ident, $t:ty) => {
        pub(crate) fn $fn(v: &Value, name: &str) -> Result<$t, DriverError> {
            match get(v, name)? {
                Value::$variant(x) => Ok(*x),
                other => Err(wrong(name, stringify!($t), other)),
            }
        }
    };
}
getter!(get_i32, I32, i32);
getter!(get_u32, U32, u32);
getter!(get_u64, U64, u64);
getter!(get_u8, U8, u8);
getter!(get_f64, F64, f64);
getter!(get_bool, Bool, bool);

pub(crate) fn get_string(v: &Value, name: &str) -> Result<String, DriverError> {
    match get(v, name)? {
        Value::String(x) => Ok(x.clone()),
        other => Err(wrong(name, "string", other)),
    }
}

/// Convert each element of the array `name`; errors are prefixed with `name[i]`.
fn each<T>(
    v: &Value,
    name: &str,
    f: impl Fn(&Value) -> Result<T, DriverError>,
) -> Result<Vec<T>, DriverError> {
    get_array(v, name)?
        .iter()
        .enumerate()
        .map(|(i, x)| f(x).map_err(|e| prefix(&format!("{name}[{i}]"), e)))
        .collect()
}

fn get_array<'a>(v: &'a Value, name: &str) -> Result<&'a [Value], DriverError> {
    match get(v, name)? {
        Value::Array(a) => Ok(a),
        other => Err(wrong(name, "an array", other)),
    }
}

fn map_array<T>(
    v: &Value,
    name: &str,
    f: impl Fn(&Value) -> Option<T>,
    want: &str,
) -> Result<Vec<T>, DriverError> {
    get_array(v, name)?
        .iter()
        .enumerate()
        .map(|(i, x)| f(x).ok_or_else(|| wrong(&format!("{name}[{i}]"), want, x)))
        .collect()
}

pub(crate) fn nested<T: RosMessage>(v: &Value, name: &str) -> Result<T, DriverError> {
    T::from_value(get(v, name)?).map_err(|e| prefix(name, e))
}

fn prefix(name: &str, e: DriverError) -> DriverError {
    match e {
        DriverError::Convert { field, what } => DriverError::Convert {
            field: format!("{name}.{field}"),
            what,
        },
        other => other,
    }
}

fn s(fields: Vec<(&str, Value)>) -> Value {
    Value::Struct(
        fields
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .collect(),
    )
}

fn arr<T>(xs: &[T], f: impl Fn(&T) -> Value) -> Value {
    Value::Array(xs.iter().map(f).collect())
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
    fn to_value(&self) -> Value {
        s(vec![
            ("sec", Value::I32(self.sec)),
            ("nanosec", Value::U32(self.nanosec)),
        ])
    }
    fn from_value(v: &Value) -> Result<Self, DriverError> {
        Ok(Time {
            sec: get_i32(v, "sec")?,
            nanosec: get_u32(v, "nanosec")?,
        })
    }
}

/// std_msgs/Header.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

impl RosMessage for Header {
    const TYPE: &'static str = "std_msgs/Header";
    fn to_value(&self) -> Value {
        s(vec![
            ("stamp", self.stamp.to_value()),
            ("frame_id", Value::String(self.frame_id.clone())),
        ])
    }
    fn from_value(v: &Value) -> Result<Self, DriverError> {
        Ok(Header {
            stamp: nested(v, "stamp")?,
            frame_id: get_string(v, "frame_id")?,
        })
    }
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

fn f64s(v: &Value, name: &str) -> Result<Vec<f64>, DriverError> {
    map_array(
        v,
        name,
        |x| {
            if let Value::F64(f) = x {
                Some(*f)
            } else {
                None
            }
        },
        "f64",
    )
}
fn strings(v: &Value, name: &str) -> Result<Vec<String>, DriverError> {
    map_array(
        v,
        name,
        |x| {
            if let Value::String(s) = x {
                Some(s.clone())
            } else {
                None
            }
        },
        "string",
    )
}

impl RosMessage for JointState {
    const TYPE: &'static str = "sensor_msgs/JointState";
    fn to_value(&self) -> Value {
        s(vec![
            ("header", self.header.to_value()),
            ("name", arr(&self.name, |x| Value::String(x.clone()))),
            ("position", arr(&self.position, |x| Value::F64(*x))),
            ("velocity", arr(&self.velocity, |x| Value::F64(*x))),
            ("effort", arr(&self.effort, |x| Value::F64(*x))),
        ])
    }
    fn from_value(v: &Value) -> Result<Self, DriverError> {
        Ok(JointState {
            header: nested(v, "header")?,
            name: strings(v, "name")?,
            position: f64s(v, "position")?,
            velocity: f64s(v, "velocity")?,
            effort: f64s(v, "effort")?,
        })
    }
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
    fn to_value(&self) -> Value {
        s(vec![
            ("mode", Value::I32(self.mode)),
            ("command", arr(&self.command, |x| Value::F64(*x))),
            ("names", arr(&self.names, |x| Value::String(x.clone()))),
        ])
    }
    fn from_value(v: &Value) -> Result<Self, DriverError> {
        Ok(JointCommand {
            mode: get_i32(v, "mode")?,
            command: f64s(v, "command")?,
            names: strings(v, "names")?,
        })
    }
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
    fn to_value(&self) -> Value {
        s(vec![
            ("sec", Value::I32(self.sec)),
            ("nanosec", Value::U32(self.nanosec)),
        ])
    }
    fn from_value(v: &Value) -> Result<Self, DriverError> {
        Ok(RosDuration {
            sec: get_i32(v, "sec")?,
            nanosec: get_u32(v, "nanosec")?,
        })
    }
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

fn xyz(v: &Value, name: &str) -> Result<[f64; 3], DriverError> {
    let p = get(v, name)?;
    let f = |k: &str| get_f64(p, k).map_err(|e| prefix(name, e));
    Ok([f("x")?, f("y")?, f("z")?])
}

impl RosMessage for PoseStamped {
    const TYPE: &'static str = "geometry_msgs/PoseStamped";
    fn to_value(&self) -> Value {
        let p = &self.pose;
        s(vec![
            ("header", self.header.to_value()),
            (
                "pose",
                s(vec![
                    (
                        "position",
                        s(vec![
                            ("x", Value::F64(p.position.x)),
                            ("y", Value::F64(p.position.y)),
                            ("z", Value::F64(p.position.z)),
                        ]),
                    ),
                    (
                        "orientation",
                        s(vec![
                            ("x", Value::F64(p.orientation.x)),
                            ("y", Value::F64(p.orientation.y)),
                            ("z", Value::F64(p.orientation.z)),
                            ("w", Value::F64(p.orientation.w)),
                        ]),
                    ),
                ]),
            ),
        ])
    }
    fn from_value(v: &Value) -> Result<Self, DriverError> {
        let pose = get(v, "pose")?;
        let [x, y, z] = xyz(pose, "position").map_err(|e| prefix("pose", e))?;
        let o = get(pose, "orientation").map_err(|e| prefix("pose", e))?;
        let q = |k: &str| get_f64(o, k).map_err(|e| prefix("pose.orientation", e));
        Ok(PoseStamped {
            header: nested(v, "header")?,
            pose: Pose {
                position: Point { x, y, z },
                orientation: Quaternion {
                    x: q("x")?,
                    y: q("y")?,
                    z: q("z")?,
                    w: q("w")?,
                },
            },
        })
    }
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
    fn to_value(&self) -> Value {
        let f = |x: &f64| Value::F64(*x);
        s(vec![
            ("header", self.header.to_value()),
            (
                "joint_names",
                arr(&self.joint_names, |n| Value::String(n.clone())),
            ),
            (
                "points",
                arr(&self.points, |p| {
                    s(vec![
                        ("positions", arr(&p.positions, f)),
                        ("velocities", arr(&p.velocities, f)),
                        ("accelerations", arr(&p.accelerations, f)),
                        ("effort", arr(&p.effort, f)),
                        ("time_from_start", p.time_from_start.to_value()),
                    ])
                }),
            ),
        ])
    }
    fn from_value(v: &Value) -> Result<Self, DriverError> {
        Ok(JointTrajectory {
            header: nested(v, "header")?,
            joint_names: strings(v, "joint_names")?,
            points: each(v, "points", |p| {
                Ok(JointTrajectoryPoint {
                    positions: f64s(p, "positions")?,
                    velocities: f64s(p, "velocities")?,
                    accelerations: f64s(p, "accelerations")?,
                    effort: f64s(p, "effort")?,
                    time_from_start: nested(p, "time_from_start")?,
                })
            })?,
        })
    }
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
        })
    }
}

impl RosMessage for PeerState {
    const TYPE: &'static str = "teamtree_msgs/PeerState";
    fn to_value(&self) -> Value {
        s(vec![
            ("from", Value::String(self.from.clone())),
            ("kind", Value::U8(self.kind)),
            ("tree_hash", Value::U64(self.tree_hash)),
            ("seq", Value::U64(self.seq)),
            ("stamp", Value::U64(self.stamp)),
            (
                "seen",
                arr(&self.seen, |a| {
                    s(vec![
                        ("agent", Value::String(a.agent.clone())),
                        ("seq", Value::U64(a.seq)),
                        ("incarnation", Value::U64(a.incarnation)),
                    ])
                }),
            ),
            (
                "claim",
                arr(&self.claim, |c| {
                    s(vec![
                        ("node", Value::U32(c.node)),
                        ("potential", Value::F64(c.potential)),
                        ("seq", Value::U64(c.seq)),
                    ])
                }),
            ),
            ("working", arr(&self.working, |n| Value::U32(*n))),
            ("done", arr(&self.done, |w| Value::U64(*w))),
            (
                "skills",
                arr(&self.skills, |k| {
                    s(vec![
                        ("node", Value::U32(k.node)),
                        ("child", Value::U32(k.child)),
                    ])
                }),
            ),
            ("incarnation", Value::U64(self.incarnation)),
            (
                "grants",
                arr(&self.grants, |g| {
                    s(vec![
                        ("holder", Value::String(g.holder.clone())),
                        ("incarnation", Value::U64(g.incarnation)),
                        ("node", Value::U32(g.node)),
                        ("seq", Value::U64(g.seq)),
                    ])
                }),
            ),
        ])
    }
    fn from_value(v: &Value) -> Result<Self, DriverError> {
        let seen = each(v, "seen", |a| {
            Ok(Ack {
                agent: get_string(a, "agent")?,
                seq: get_u64(a, "seq")?,
                incarnation: get_u64(a, "incarnation")?,
            })
        })?;
        let claim = each(v, "claim", |c| {
            Ok(ClaimMsg {
                node: get_u32(c, "node")?,
                potential: get_f64(c, "potential")?,
                seq: get_u64(c, "seq")?,
            })
        })?;
        let skills = each(v, "skills", |k| {
            Ok(SkillChoice {
                node: get_u32(k, "node")?,
                child: get_u32(k, "child")?,
            })
        })?;
        let grants = each(v, "grants", |g| {
            Ok(GrantMsg {
                holder: get_string(g, "holder")?,
                incarnation: get_u64(g, "incarnation")?,
                node: get_u32(g, "node")?,
                seq: get_u64(g, "seq")?,
            })
        })?;
        Ok(PeerState {
            from: get_string(v, "from")?,
            kind: get_u8(v, "kind")?,
            tree_hash: get_u64(v, "tree_hash")?,
            seq: get_u64(v, "seq")?,
            stamp: get_u64(v, "stamp")?,
            seen,
            claim,
            working: map_array(
                v,
                "working",
                |x| {
                    if let Value::U32(n) = x {
                        Some(*n)
                    } else {
                        None
                    }
                },
                "u32",
            )?,
            done: map_array(
                v,
                "done",
                |x| {
                    if let Value::U64(n) = x {
                        Some(*n)
                    } else {
                        None
                    }
                },
                "u64",
            )?,
            skills,
            incarnation: get_u64(v, "incarnation")?,
            grants,
        })
    }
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

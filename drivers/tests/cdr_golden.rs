//! Golden CDR bytes, computed by hand from the CDR rules (see the comments per offset), and a
//! cross-check against the serde CDR serializer ros2-client uses on the wire (cdr-encoding, as
//! re-exported by RustDDS).

use byteorder::LittleEndian;
use proptest::prelude::*;
use teamtree_drivers::cdr::{self, Value, CDR_LE_HEADER};
use teamtree_drivers::msg::MsgRegistry;
use teamtree_drivers::types::{
    Ack, ClaimMsg, GrantMsg, Header, JointCommand, JointState, PeerState, PlannedDuration,
    RosMessage, SkillChoice, Time,
};
use teamtree_drivers::DriverError;

fn reg() -> MsgRegistry {
    MsgRegistry::builtin().expect("builtin definitions")
}

/// The same four messages serialised once by rosbags 0.11.9 (pip, pure Python, its own CDR
/// implementation) from the `.msg` files in drivers/msg/: payloads with the encapsulation header.
/// Script: drivers/tests/interop/rosbags_peer_state.py for PeerState (`rosbags.typesys.get_typestore(Stores.ROS2_JAZZY).serialize_cdr`).
const ROSBAGS: &[(&str, &str)] = &[
    ("Time", "0001000000f15365f4010000"),
    ("JointState", "00010000010000000200000005000000626173650000000002000000020000006100000003000000626300000100000000000000000000000000f83f000000000100000000000000000000c0"),
    ("JointCommand", "000100000100000002000000000000000000e03f000000000000d0bf02000000080000006c6566745f733000080000006c6566745f733100"),
    ("PeerState", "00010000030000007231000008070605040302010300000000000000e80300000000000001000000030000007232000000000000050000000000000002000000000000000100000004000000000000000000e03f0300000000000000000000000100000005000000000000000100000001000000020000000000000002000000000000000100000003000000723100000000000002000000000000000400000000000000030000000000000001000000040000000000000000001e40"),
];

fn rosbags(name: &str) -> Vec<u8> {
    let hex = ROSBAGS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, h)| *h)
        .expect("recorded");
    (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).expect("hex"))
        .collect()
}

fn serde_cdr<T: serde::Serialize>(v: &T) -> Vec<u8> {
    rustdds::cdr_encoding::to_vec::<T, LittleEndian>(v).expect("serde CDR")
}

/// Both encoders give `body`, and it decodes back to `msg`.
fn check_golden<T: RosMessage + serde::Serialize + PartialEq + std::fmt::Debug>(
    name: &str,
    msg: &T,
    body: &[u8],
) {
    let r = reg();
    let mut payload = CDR_LE_HEADER.to_vec();
    payload.extend(body);
    assert_eq!(
        payload,
        rosbags(name),
        "hand-computed bytes = rosbags' bytes"
    );
    assert_eq!(
        msg.to_payload(&r).expect("encode"),
        payload,
        "definition-driven encoder"
    );
    assert_eq!(
        serde_cdr(msg),
        body,
        "serde CDR (the wire format of ros2-client)"
    );
    assert_eq!(&T::from_payload(&r, &payload).expect("decode"), msg);
}

#[test]
fn time_golden() {
    // sec 1700000000 = 0x6553f100, nanosec 500 = 0x1f4
    check_golden(
        "Time",
        &Time {
            sec: 1_700_000_000,
            nanosec: 500,
        },
        &[0x00, 0xf1, 0x53, 0x65, 0xf4, 0x01, 0x00, 0x00],
    );
}

fn joint_state() -> JointState {
    JointState {
        header: Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "base".into(),
        },
        name: vec!["a".into(), "bc".into()],
        position: vec![1.5],
        velocity: vec![],
        effort: vec![-2.0],
    }
}

#[test]
fn joint_state_golden() {
    #[rustfmt::skip]
    let body: Vec<u8> = vec![
        1, 0, 0, 0,                      //  0 header.stamp.sec
        2, 0, 0, 0,                      //  4 header.stamp.nanosec
        5, 0, 0, 0, b'b', b'a', b's', b'e', 0, // 8 frame_id: length 5 counts the NUL
        0, 0, 0,                         // 17 pad to 4
        2, 0, 0, 0,                      // 20 name: 2 elements
        2, 0, 0, 0, b'a', 0,             // 24 "a"
        0, 0,                            // 30 pad
        3, 0, 0, 0, b'b', b'c', 0,       // 32 "bc"
        0,                               // 39 pad
        1, 0, 0, 0,                      // 40 position: 1 element
        0, 0, 0, 0,                      // 44 pad to 8
        0, 0, 0, 0, 0, 0, 0xf8, 0x3f,    // 48 1.5
        0, 0, 0, 0,                      // 56 velocity: empty
        1, 0, 0, 0,                      // 60 effort: 1 element (already 8-aligned after)
        0, 0, 0, 0, 0, 0, 0x00, 0xc0,    // 64 -2.0
    ];
    check_golden("JointState", &joint_state(), &body);
}

#[test]
fn joint_command_golden() {
    let jc = JointCommand {
        mode: JointCommand::POSITION_MODE,
        command: vec![0.5, -0.25],
        names: vec!["left_s0".into(), "left_s1".into()],
    };
    #[rustfmt::skip]
    let body: Vec<u8> = vec![
        1, 0, 0, 0,                                   //  0 mode
        2, 0, 0, 0,                                   //  4 command: 2 elements
        0, 0, 0, 0, 0, 0, 0xe0, 0x3f,                 //  8 0.5
        0, 0, 0, 0, 0, 0, 0xd0, 0xbf,                 // 16 -0.25
        2, 0, 0, 0,                                   // 24 names: 2
        8, 0, 0, 0, b'l', b'e', b'f', b't', b'_', b's', b'0', 0, // 28
        8, 0, 0, 0, b'l', b'e', b'f', b't', b'_', b's', b'1', 0, // 40
    ];
    check_golden("JointCommand", &jc, &body);
}

fn peer_state() -> PeerState {
    PeerState {
        from: "r1".into(),
        kind: PeerState::KIND_ROBOT,
        tree_hash: 0x0102_0304_0506_0708,
        seq: 3,
        stamp: 1000,
        seen: vec![Ack {
            agent: "r2".into(),
            seq: 5,
            incarnation: 2,
        }],
        claim: vec![ClaimMsg {
            node: 4,
            potential: 0.5,
            seq: 3,
        }],
        working: vec![],
        done: vec![0b101],
        skills: vec![SkillChoice { node: 1, child: 2 }],
        incarnation: 2,
        grants: vec![GrantMsg {
            holder: "r1".into(),
            incarnation: 2,
            node: 4,
            seq: 3,
        }],
        plan: vec![PlannedDuration {
            node: 4,
            seconds: 7.5,
        }],
    }
}

#[rustfmt::skip]
const PEER_STATE_BODY: &[u8] = &[
    3, 0, 0, 0, b'r', b'1', 0,          //   0 from
    0,                                  //   7 kind (u8, no padding before it)
    8, 7, 6, 5, 4, 3, 2, 1,             //   8 tree_hash
    3, 0, 0, 0, 0, 0, 0, 0,             //  16 seq
    0xe8, 3, 0, 0, 0, 0, 0, 0,          //  24 stamp 1000
    1, 0, 0, 0,                         //  32 seen: 1
    3, 0, 0, 0, b'r', b'2', 0,          //  36 seen[0].agent
    0, 0, 0, 0, 0,                      //  43 pad to 8
    5, 0, 0, 0, 0, 0, 0, 0,             //  48 seen[0].seq
    2, 0, 0, 0, 0, 0, 0, 0,             //  56 seen[0].incarnation
    1, 0, 0, 0,                         //  64 claim: 1 (bounded <=1, same as a sequence)
    4, 0, 0, 0,                         //  68 claim[0].node
    0, 0, 0, 0, 0, 0, 0xe0, 0x3f,       //  72 claim[0].potential 0.5
    3, 0, 0, 0, 0, 0, 0, 0,             //  80 claim[0].seq
    0, 0, 0, 0,                         //  88 working: empty
    1, 0, 0, 0,                         //  92 done: 1
    5, 0, 0, 0, 0, 0, 0, 0,             //  96 done[0]
    1, 0, 0, 0,                         // 104 skills: 1
    1, 0, 0, 0,                         // 108 skills[0].node
    2, 0, 0, 0,                         // 112 skills[0].child
    0, 0, 0, 0,                         // 116 pad to 8
    2, 0, 0, 0, 0, 0, 0, 0,             // 120 incarnation
    1, 0, 0, 0,                         // 128 grants: 1
    3, 0, 0, 0, b'r', b'1', 0,          // 132 grants[0].holder
    0, 0, 0, 0, 0,                      // 139 pad to 8
    2, 0, 0, 0, 0, 0, 0, 0,             // 144 grants[0].incarnation
    4, 0, 0, 0,                         // 152 grants[0].node
    0, 0, 0, 0,                         // 156 pad to 8
    3, 0, 0, 0, 0, 0, 0, 0,             // 160 grants[0].seq
    1, 0, 0, 0,                         // 168 plan: 1
    4, 0, 0, 0,                         // 172 plan[0].node
    0, 0, 0, 0, 0, 0, 0x1e, 0x40,       // 176 plan[0].seconds 7.5
];

#[test]
fn peer_state_golden() {
    check_golden("PeerState", &peer_state(), PEER_STATE_BODY);
}

#[test]
fn every_truncation_of_peer_state_names_a_field() {
    let r = reg();
    let mut payload = CDR_LE_HEADER.to_vec();
    payload.extend(PEER_STATE_BODY);
    for cut in 0..payload.len() {
        let e =
            PeerState::from_payload(&r, &payload[..cut]).expect_err("truncated payload must fail");
        match e {
            DriverError::Truncated { field, .. } => assert!(!field.is_empty()),
            other => panic!("cut at {cut}: expected Truncated, got {other}"),
        }
    }
    // Cut inside seen[0].seq: the error says so.
    let e = PeerState::from_payload(&r, &payload[..4 + 50]).expect_err("truncated");
    assert_eq!(
        e,
        DriverError::Truncated {
            field: "seen[0].seq".into(),
            offset: 48,
            need: 8,
            have: 2
        }
    );
}

#[test]
fn peer_state_round_trips_through_the_runtime_message() {
    let m = teamtree_runtime::PeerMessage::try_from(&peer_state()).expect("valid state");
    assert_eq!(m.claim.map(|c| c.node.0), Some(4));
    assert_eq!(m.seen_of(&teamtree_runtime::AgentId::new("r2"), 2), 5);
    assert_eq!(
        m.seen_of(&teamtree_runtime::AgentId::new("r2"), 1),
        0,
        "an acknowledgement of another incarnation is none"
    );
    assert!(m.grants_to(
        &teamtree_runtime::AgentId::new("r1"),
        2,
        teamtree_tree::NodeId(4),
        3,
        false
    ));
    assert_eq!(PeerState::from(&m), peer_state());
    let bad = PeerState {
        kind: 7,
        ..peer_state()
    };
    let e = teamtree_runtime::PeerMessage::try_from(&bad).expect_err("kind 7");
    assert!(
        matches!(&e, DriverError::Convert { field, .. } if field == "kind"),
        "{e}"
    );
}

#[test]
fn dynamic_decode_shows_field_names() {
    let r = reg();
    let v = cdr::decode(&r, "teamtree_msgs/PeerState", PEER_STATE_BODY).expect("decode");
    assert_eq!(v.field("from"), Some(&Value::String("r1".into())));
    let claim = v.field("claim").expect("claim");
    let Value::Array(c) = claim else {
        panic!("claim is an array")
    };
    assert_eq!(c[0].field("potential"), Some(&Value::F64(0.5)));
}

fn arb_peer_state() -> impl Strategy<Value = PeerState> {
    (
        "[a-z0-9_]{1,12}",
        0u8..2,
        any::<u64>(),
        any::<u64>(),
        any::<u64>(),
        prop::collection::vec(("[a-z0-9]{0,8}", any::<u64>()), 0..4),
        prop::option::of((any::<u32>(), -1e6f64..1e6, any::<u64>())),
        prop::option::of(any::<u32>()),
        prop::collection::vec(any::<u64>(), 0..4),
        prop::collection::vec((any::<u32>(), any::<u32>()), 0..3),
        any::<u64>(),
        (
            prop::collection::vec(
                ("[a-z0-9]{0,8}", any::<u64>(), any::<u32>(), any::<u64>()),
                0..3,
            ),
            prop::collection::vec((any::<u32>(), 0.0f64..1e4), 0..4),
        ),
    )
        .prop_map(
            |(
                from,
                kind,
                tree_hash,
                seq,
                stamp,
                seen,
                claim,
                working,
                done,
                skills,
                incarnation,
                (grants, plan),
            )| PeerState {
                from,
                kind,
                tree_hash,
                seq,
                stamp,
                seen: seen
                    .into_iter()
                    .map(|(agent, seq)| Ack {
                        agent,
                        seq,
                        incarnation: seq / 3,
                    })
                    .collect(),
                claim: claim
                    .into_iter()
                    .map(|(node, potential, seq)| ClaimMsg {
                        node,
                        potential,
                        seq,
                    })
                    .collect(),
                working: working.into_iter().collect(),
                done,
                skills: skills
                    .into_iter()
                    .map(|(node, child)| SkillChoice { node, child })
                    .collect(),
                incarnation,
                grants: grants
                    .into_iter()
                    .map(|(holder, incarnation, node, seq)| GrantMsg {
                        holder,
                        incarnation,
                        node,
                        seq,
                    })
                    .collect(),
                plan: plan
                    .into_iter()
                    .map(|(node, seconds)| PlannedDuration { node, seconds })
                    .collect(),
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Random bytes never panic the decoder, for every shipped type.
    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        let r = reg();
        let names: Vec<String> = r.names().map(String::from).collect();
        for n in &names {
            let _ = cdr::decode(&r, n, &bytes);
            let _ = cdr::decode_payload(&r, n, &bytes);
        }
        let _ = PeerState::from_payload(&r, &bytes);
        let _ = JointState::from_payload(&r, &bytes);
    }

    /// Flipping bytes of a valid message never panics; it decodes to something or fails cleanly.
    #[test]
    fn mutated_peer_state_never_panics(flips in prop::collection::vec((0usize..108, any::<u8>()), 1..8)) {
        let r = reg();
        let mut body = PEER_STATE_BODY.to_vec();
        for (i, b) in flips {
            body[i] = b;
        }
        let _ = cdr::decode(&r, "teamtree_msgs/PeerState", &body);
    }

    /// Any PeerState: both encoders agree and decoding gives it back.
    #[test]
    fn peer_state_encoders_agree(p in arb_peer_state()) {
        let r = reg();
        let payload = p.to_payload(&r).expect("encode");
        prop_assert_eq!(&payload[4..], &serde_cdr(&p)[..]);
        prop_assert_eq!(PeerState::from_payload(&r, &payload).expect("decode"), p);
    }
}

/// A state as a member of a team of eight robots and two people publishes it mid-task: seven
/// robot peers and two people seen, a grant for each robot's work, its own claim, and the done
/// set of a tree of `behaviors` behaviors.
fn team_state(behaviors: usize) -> PeerState {
    let robots: Vec<String> = (1..=8).map(|i| format!("robot{i}")).collect();
    PeerState {
        from: robots[0].clone(),
        kind: PeerState::KIND_ROBOT,
        tree_hash: u64::MAX,
        seq: u64::MAX / 3,
        stamp: u64::MAX / 5,
        seen: robots[1..]
            .iter()
            .cloned()
            .chain(["human1".to_string(), "human2".to_string()])
            .map(|agent| Ack {
                agent,
                seq: 1 << 40,
                incarnation: 1_766_000_000_000,
            })
            .collect(),
        claim: vec![ClaimMsg {
            node: u32::MAX,
            potential: 0.5,
            seq: 1 << 40,
        }],
        working: vec![],
        done: vec![u64::MAX; behaviors.div_ceil(64)],
        skills: vec![SkillChoice { node: 1, child: 2 }; 4],
        incarnation: 1_766_000_000_000,
        grants: robots
            .iter()
            .map(|holder| GrantMsg {
                holder: holder.clone(),
                incarnation: 1_766_000_000_000,
                node: u32::MAX,
                seq: 1 << 40,
            })
            .collect(),
        // The plan is told once every half lease, not on every heartbeat
        // (teamtree_runtime's `PLAN_EVERY`): not in this budget.
        plan: Vec::new(),
    }
}

/// The whole state goes in one RTPS DATA submessage of one UDP datagram on an Ethernet MTU
/// (1 500 bytes less IP, UDP and RTPS headers: 1 400 bytes of payload kept) for trees of up to
/// several thousand behaviors in a team of eight robots, so `done` needs no delta encoding.
#[test]
fn a_large_teams_state_fits_one_datagram() {
    let r = reg();
    const BUDGET: usize = 1400;
    let size = |n: usize| team_state(n).to_payload(&r).expect("encode").len();
    let mut largest = 0;
    let mut n = 64;
    while size(n) <= BUDGET {
        largest = n;
        n += 64;
    }
    println!(
        "FIGURES: PeerState of 8 robots + 2 people: {} bytes with an empty done set, {} bytes for 1 000 behaviors; the largest tree within {BUDGET} bytes has {largest} behaviors",
        size(0),
        size(1000)
    );
    assert!(
        largest >= 5000,
        "only {largest} behaviors fit in {BUDGET} bytes"
    );
    assert!(size(1000) < BUDGET);
}

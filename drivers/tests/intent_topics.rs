//! Object status and dialogue turns on the ROS graph: an IntentPublisher and a plain
//! ros2-client subscriber (any ROS 2 tool would do the same) inside a loopback-only network
//! namespace (tests/common).

use teamtree_drivers::netns::isolate;

use std::net::{IpAddr, Ipv4Addr};
use std::time::{Duration, Instant};

use ros2_client::{Context, MessageTypeName, Name, NodeName, NodeOptions};
use teamtree_drivers::intent_topics::{
    intent_qos, DialogueTurn, IntentPublisher, ObjectStatus, DIALOGUE_TOPIC, OBJECT_STATUS_TOPIC,
};
use teamtree_drivers::types::Time;
use teamtree_drivers::RosLink;

fn name(ros: &str) -> Name {
    let (ns, base) = ros.rsplit_once('/').expect("absolute name");
    Name::new(ns, base).expect("valid name")
}

#[test]
fn object_status_and_dialogue_turns_reach_a_ros_subscriber() {
    if !isolate("object_status_and_dialogue_turns_reach_a_ros_subscriber") {
        return;
    }
    let publisher = IntentPublisher::new(&RosLink {
        domain_id: 43,
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
        node_name: "intent".into(),
        ..RosLink::default()
    })
    .expect("publisher");
    let participant = ros2_client::dds::rustdds::DomainParticipantBuilder::new(43)
        .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
        .build()
        .expect("participant");
    let ctx = Context::from_domain_participant(participant).expect("context");
    let mut node = ctx
        .new_node(
            NodeName::new("/", "listener").expect("node name"),
            NodeOptions::new().enable_rosout(false),
        )
        .expect("node");
    let qos = intent_qos();
    let st = node
        .create_topic(
            &name(OBJECT_STATUS_TOPIC),
            MessageTypeName::new("teamtree_msgs", "ObjectStatus"),
            &qos,
        )
        .expect("topic");
    let status_sub = node
        .create_subscription::<ObjectStatus>(&st, None)
        .expect("sub");
    let dt = node
        .create_topic(
            &name(DIALOGUE_TOPIC),
            MessageTypeName::new("teamtree_msgs", "DialogueTurn"),
            &qos,
        )
        .expect("topic");
    let dialogue_sub = node
        .create_subscription::<DialogueTurn>(&dt, None)
        .expect("sub");
    let status = ObjectStatus {
        stamp: Time {
            sec: 2,
            nanosec: 500,
        },
        observer: "left".into(),
        person: "human".into(),
        object: "apple".into(),
        sim_score: 0.93,
        chance: 7,
        started: true,
        done: false,
    };
    let turn = DialogueTurn {
        stamp: Time {
            sec: 2,
            nanosec: 600,
        },
        topic: DialogueTurn::TOPIC_COLLISION.into(),
        speaker: "left".into(),
        text: "It appears that you are going to grab the apple. Should I grab the apple?".into(),
        object: "apple".into(),
        resolution: String::new(),
    };
    let deadline = Instant::now() + Duration::from_secs(20);
    let (mut got_status, mut got_turn) = (None, None);
    while got_status.is_none() || got_turn.is_none() {
        // Discovery takes a moment: publish until the subscriber has both.
        publisher
            .object_status(status.clone())
            .expect("publish status");
        publisher.dialogue(turn.clone()).expect("publish turn");
        std::thread::sleep(Duration::from_millis(20));
        if let Ok(Some((m, _))) = status_sub.take() {
            got_status = Some(m);
        }
        if let Ok(Some((m, _))) = dialogue_sub.take() {
            got_turn = Some(m);
        }
        assert!(Instant::now() < deadline, "nothing arrived in 20 s");
    }
    assert_eq!(got_status, Some(status));
    assert_eq!(got_turn, Some(turn));
}

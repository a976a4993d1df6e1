//! Cameras and speech over ROS 2: image conversions (encodings, padding, wrong sizes), depth
//! pairing by stamp, and — inside a loopback-only network namespace, as in tests/dds.rs — a
//! RosCamera reading a published Kinect v2 stream and RosSpeech talking to sound_play and a
//! recogniser topic.

use teamtree_drivers::netns::isolate;

use std::net::{IpAddr, Ipv4Addr};
use std::time::{Duration, Instant};

use ros2_client::{Context, MessageTypeName, Name, NodeName, NodeOptions};
use teamtree_drivers::camera::{
    color_from_image, depth_from_image, intrinsics_from_info, sensor_qos, CameraInfoMsg,
    CameraTopics, FramePairer, ImageMsg, Kinect2Quality, RosCamera, RosLink,
};
use teamtree_drivers::speech::{speech_qos, RosSpeech, SoundRequest, SpeechTopics, StringMsg};
use teamtree_drivers::types::{Header, Time};
use teamtree_hal::{Camera, ColorEncoding, ColorImage, DepthImage, HalError, Speech};

fn image(encoding: &str, w: u32, h: u32, step: u32, data: Vec<u8>, stamp_ns: u64) -> ImageMsg {
    ImageMsg {
        header: Header {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: "kinect2_rgb_optical_frame".into(),
        },
        height: h,
        width: w,
        encoding: encoding.into(),
        is_bigendian: 0,
        step,
        data,
    }
}

#[test]
fn padded_bgr8_rows_are_unpadded() {
    // 2x2 bgr8 with 2 bytes of padding a row.
    let data = vec![1, 2, 3, 4, 5, 6, 0, 0, 7, 8, 9, 10, 11, 12, 0, 0];
    let c = color_from_image("k", &image("bgr8", 2, 2, 8, data, 0)).expect("valid");
    assert_eq!(c.encoding, ColorEncoding::Bgr8);
    assert_eq!(c.data, [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]);
    for (enc, ch, want) in [
        ("rgb8", 3, ColorEncoding::Rgb8),
        ("bgra8", 4, ColorEncoding::Bgra8),
        ("mono8", 1, ColorEncoding::Mono8),
    ] {
        let c = color_from_image("k", &image(enc, 3, 1, 3 * ch, vec![7; 3 * ch as usize], 0))
            .expect(enc);
        assert_eq!(c.encoding, want);
        assert_eq!(c.data.len(), 3 * ch as usize);
    }
}

#[test]
fn wrong_encoding_or_size_is_bad_frame() {
    let e = color_from_image("hand", &image("yuv422", 2, 2, 4, vec![0; 8], 0)).expect_err("enc");
    assert!(
        matches!(&e, HalError::BadFrame { camera, reason } if camera == "hand" && reason.contains("yuv422")),
        "{e}"
    );
    let e = color_from_image("hand", &image("bgr8", 4, 4, 12, vec![0; 47], 0)).expect_err("short");
    assert!(
        matches!(&e, HalError::BadFrame { reason, .. } if reason.contains("has 47")),
        "{e}"
    );
    let e = color_from_image("hand", &image("bgr8", 4, 4, 8, vec![0; 48], 0)).expect_err("step");
    assert!(
        matches!(&e, HalError::BadFrame { reason, .. } if reason.contains("step 8")),
        "{e}"
    );
    let e = depth_from_image("k", &image("32FC1", 1, 1, 4, vec![0; 4], 0)).expect_err("depth");
    assert!(
        matches!(&e, HalError::BadFrame { reason, .. } if reason.contains("32FC1")),
        "{e}"
    );
    let e = color_from_image("k", &image("bgr8", 0, 0, 0, vec![], 0)).expect_err("empty");
    assert!(matches!(e, HalError::BadFrame { .. }));
    let info = CameraInfoMsg::default();
    assert!(matches!(
        intrinsics_from_info("k", &info),
        Err(HalError::BadFrame { .. })
    ));
}

#[test]
fn depth_16uc1_in_both_byte_orders() {
    let le = depth_from_image(
        "k",
        &image("16UC1", 2, 1, 4, vec![0xE8, 0x03, 0x01, 0x00], 0),
    )
    .expect("le");
    assert_eq!(le.data, [1000, 1]);
    let mut img = image("16UC1", 2, 1, 4, vec![0x03, 0xE8, 0x00, 0x01], 0);
    img.is_bigendian = 1;
    assert_eq!(depth_from_image("k", &img).expect("be").data, [1000, 1]);
}

#[test]
fn depth_is_paired_by_nearest_stamp_within_tolerance() {
    let d = |v: u16| DepthImage {
        width: 1,
        height: 1,
        data: vec![v],
    };
    let mut p = FramePairer::new(Duration::from_millis(20), 3);
    p.push_depth(1_000_000_000, d(1));
    p.push_depth(1_033_000_000, d(2));
    p.push_depth(1_066_000_000, d(3));
    assert_eq!(p.pair(1_030_000_000).map(|x| x.data[0]), Some(2));
    assert_eq!(p.pair(1_060_000_000).map(|x| x.data[0]), Some(3));
    assert_eq!(p.pair(1_200_000_000), None);
    p.push_depth(1_100_000_000, d(4));
    // Capacity 3: the oldest is gone.
    assert_eq!(p.pair(1_000_000_000), None);
}

/// Colour and depth come on two topics: the colour of the next frame can arrive before the
/// depth of this one (seen between `teamtree twin serve` and RosCamera, which then handed out
/// 12 of 49 frames). A colour waiting for its depth is not displaced by a newer one.
#[test]
fn a_colour_waiting_for_its_depth_is_not_displaced_by_the_next() {
    let d = |v: u16| DepthImage {
        width: 1,
        height: 1,
        data: vec![v],
    };
    let c = |v: u8| ColorImage {
        width: 1,
        height: 1,
        encoding: ColorEncoding::Rgb8,
        data: vec![v, v, v],
    };
    let mut p = FramePairer::new(Duration::from_millis(5), 10);
    // Arrival order: colour 1, colour 2, depth 1, depth 2, colour 3.
    p.push_color(1_000_000_000, "k".into(), c(1));
    assert!(p.take_ready(true).is_none(), "no depth yet");
    p.push_color(1_100_000_000, "k".into(), c(2));
    p.push_depth(1_000_000_000, d(1));
    let one = p.take_ready(true).expect("frame 1 once its depth is in");
    assert_eq!(
        (one.color.data[0], one.depth.map(|x| x.data[0])),
        (1, Some(1))
    );
    assert!(p.take_ready(true).is_none(), "frame 2 waits for its depth");
    p.push_depth(1_100_000_000, d(2));
    p.push_color(1_200_000_000, "k".into(), c(3));
    let two = p.take_ready(true).expect("frame 2");
    assert_eq!(
        (two.color.data[0], two.depth.map(|x| x.data[0])),
        (2, Some(2))
    );
    // Frame 3 still waits; without depth the newest colour goes out at once.
    assert!(p.take_ready(true).is_none());
    let three = p.take_ready(false).expect("colour only");
    assert_eq!((three.stamp, three.depth.is_none()), (1_200_000_000, true));
    // When both are in, the newest pairable frame goes out and older ones are dropped.
    for i in 4..=6u8 {
        let t = 1_000_000_000 + u64::from(i) * 100_000_000;
        p.push_color(t, "k".into(), c(i));
        p.push_depth(t, d(u16::from(i)));
    }
    assert_eq!(p.take_ready(true).map(|f| f.color.data[0]), Some(6));
    assert!(p.take_ready(true).is_none());
}

#[test]
fn camera_presets_use_the_drivers_topic_names() {
    let k2 = CameraTopics::kinect2(Kinect2Quality::Qhd, true);
    assert_eq!(k2.color, "/kinect2/qhd/image_color_rect");
    assert_eq!(k2.depth.as_deref(), Some("/kinect2/qhd/image_depth_rect"));
    let k1 = CameraTopics::kinect1();
    assert_eq!(
        k1.depth.as_deref(),
        Some("/camera/depth_registered/image_raw")
    );
    let hand = CameraTopics::baxter_hand("left_hand_camera");
    assert_eq!(hand.color, "/cameras/left_hand_camera/image");
    assert_eq!(hand.depth, None);
}

// ---- over DDS ----------------------------------------------------------------------------

fn link(domain: u16, name: &str) -> RosLink {
    RosLink {
        domain_id: domain,
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
        node_name: name.into(),
        security: None,
    }
}

fn peer_node(domain: u16) -> (Context, ros2_client::Node) {
    let p = ros2_client::dds::rustdds::DomainParticipantBuilder::new(domain)
        .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
        .build()
        .expect("participant");
    let ctx = Context::from_domain_participant(p).expect("context");
    let node = ctx
        .new_node(
            NodeName::new("/test", "peer").expect("name"),
            NodeOptions::new().enable_rosout(false),
        )
        .expect("node");
    (ctx, node)
}

fn name(t: &str) -> Name {
    teamtree_drivers::dds::topic_name(t).expect("topic")
}

#[test]
fn ros_camera_pairs_kinect2_color_and_depth() {
    if !isolate("ros_camera_pairs_kinect2_color_and_depth") {
        return;
    }
    let topics = CameraTopics::kinect2(Kinect2Quality::Sd, false);
    let cam = RosCamera::new(
        "kinect2",
        &topics,
        &link(41, "cam"),
        Duration::from_millis(5),
    )
    .expect("camera");
    let (_ctx, mut node) = peer_node(41);
    let qos = sensor_qos(5);
    let mk = |node: &mut ros2_client::Node, t: &str, ty: &str| {
        node.create_topic(&name(t), MessageTypeName::new("sensor_msgs", ty), &qos)
            .expect("topic")
    };
    let ct = mk(&mut node, &topics.color, "Image");
    let dt = mk(&mut node, topics.depth.as_deref().expect("depth"), "Image");
    let it = mk(&mut node, &topics.info, "CameraInfo");
    let color_pub = node.create_publisher::<ImageMsg>(&ct, None).expect("pub");
    let depth_pub = node.create_publisher::<ImageMsg>(&dt, None).expect("pub");
    let info_pub = node
        .create_publisher::<CameraInfoMsg>(&it, None)
        .expect("pub");
    let info = CameraInfoMsg {
        width: 4,
        height: 2,
        k: [365.0, 0.0, 2.0, 0.0, 366.0, 1.0, 0.0, 0.0, 1.0],
        ..CameraInfoMsg::default()
    };
    let stamp = 5_000_000_000u64;
    let color = image("bgr8", 4, 2, 12, (0..24).collect(), stamp);
    let depth = image(
        "16UC1",
        4,
        2,
        8,
        (0..8u16).flat_map(|v| (1000 + v).to_le_bytes()).collect(),
        stamp + 2_000_000,
    );
    let bad = image("bgr8", 4, 2, 12, vec![0; 5], stamp + 1);
    // Publish until the camera has a frame (best-effort topics: repeat until discovered).
    let deadline = Instant::now() + Duration::from_secs(20);
    let frame = loop {
        info_pub.publish(info.clone()).expect("publish info");
        depth_pub.publish(depth.clone()).expect("publish depth");
        color_pub.publish(color.clone()).expect("publish color");
        match cam.next_frame(Duration::from_millis(50)) {
            Ok(f) => break f,
            Err(HalError::Timeout { .. }) if Instant::now() < deadline => continue,
            Err(e) => panic!("no frame: {e}"),
        }
    };
    assert_eq!(frame.stamp.0, stamp);
    assert_eq!(frame.frame_id, "kinect2_rgb_optical_frame");
    assert_eq!(frame.color.data, (0..24).collect::<Vec<u8>>());
    assert_eq!(frame.intrinsics.fx, 365.0);
    assert_eq!(frame.intrinsics.cy, 1.0);
    let d = frame.depth.expect("paired depth");
    assert_eq!(d.data, (1000..1008).collect::<Vec<u16>>());
    assert_eq!(cam.frame_id(), "kinect2_rgb_optical_frame");
    // The same stamp again is not a new frame; a malformed one is rejected, not a crash.
    let before = cam.rejected();
    let deadline = Instant::now() + Duration::from_secs(10);
    while cam.rejected() == before && Instant::now() < deadline {
        color_pub.publish(bad.clone()).expect("publish bad");
        let r = cam.next_frame(Duration::from_millis(50));
        assert!(matches!(r, Err(HalError::Timeout { .. })), "{r:?}");
    }
    assert!(cam.rejected() > before);
}

#[test]
fn ros_speech_says_through_sound_play_and_listens_to_the_recogniser() {
    if !isolate("ros_speech_says_through_sound_play_and_listens_to_the_recogniser") {
        return;
    }
    let speech = RosSpeech::new(&SpeechTopics::default(), &link(42, "speech")).expect("speech");
    let (_ctx, mut node) = peer_node(42);
    let qos = speech_qos();
    let st = node
        .create_topic(
            &name("/robotsound"),
            MessageTypeName::new("sound_play", "SoundRequest"),
            &qos,
        )
        .expect("topic");
    let sound = node
        .create_subscription::<SoundRequest>(&st, None)
        .expect("sub");
    let rt = node
        .create_topic(
            &name("/recognizer/output"),
            MessageTypeName::new("std_msgs", "String"),
            &qos,
        )
        .expect("topic");
    let recogniser = node.create_publisher::<StringMsg>(&rt, None).expect("pub");
    let deadline = Instant::now() + Duration::from_secs(20);
    let got = loop {
        speech.say("Shall I take the cup?").expect("say");
        std::thread::sleep(Duration::from_millis(20));
        if let Ok(Some((m, _))) = sound.take() {
            break m;
        }
        assert!(Instant::now() < deadline, "sound_play never heard anything");
    };
    assert_eq!(got.sound, SoundRequest::SAY);
    assert_eq!(got.command, SoundRequest::PLAY_ONCE);
    assert_eq!(got.arg, "Shall I take the cup?");
    assert_eq!(got.volume, 1.0);
    let deadline = Instant::now() + Duration::from_secs(20);
    let heard = loop {
        recogniser
            .publish(StringMsg {
                data: " yes please ".into(),
            })
            .expect("publish");
        if let Some(u) = speech.listen(Duration::from_millis(50)).expect("listen") {
            break u;
        }
        assert!(Instant::now() < deadline, "nothing heard");
    };
    assert_eq!(heard.text, "yes please");
    assert_eq!(heard.confidence, 1.0);
}

//! Benchmark (not part of the normal run): camera frames of growing size between two RustDDS
//! participants in one process (RTPS fragmentation), colour + registered depth published back to
//! back every 100 ms, best effort, counted as RosCamera pairs them. Measured here: every frame up
//! to 320x240 RGB-D arrives, about half at 640x480. Between processes under load (twin serve and
//! lab check) 320x240 frames arrive at a fraction of the rate (see the issue 13 notes).
//! `cargo test -p teamtree-drivers --test camera_large -- --ignored --nocapture`

use std::net::{IpAddr, Ipv4Addr};
use std::time::{Duration, Instant};

use teamtree_drivers::netns::isolate;
use teamtree_drivers::{CameraPublisher, CameraTopics, RosCamera, RosLink};
use teamtree_hal::{Camera, CameraIntrinsics, ColorEncoding, ColorImage, Frame, Time};

fn link(domain: u16, name: &str) -> RosLink {
    RosLink {
        domain_id: domain,
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
        node_name: name.into(),
        security: None,
    }
}

#[test]
#[ignore = "benchmark: prints frames sent and received by size"]
fn large_frames_arrive() {
    if !isolate("large_frames_arrive") {
        return;
    }
    for (k, (w, h)) in [(64u32, 48u32), (160, 120), (320, 240), (640, 480)]
        .into_iter()
        .enumerate()
    {
        let domain = 90 + k as u16;
        let topics = CameraTopics {
            color: format!("/big{k}/image"),
            depth: Some(format!("/big{k}/depth")),
            info: format!("/big{k}/camera_info"),
        };
        let cam = RosCamera::new(
            "cam",
            &topics,
            &link(domain, "cam"),
            Duration::from_millis(5),
        )
        .expect("cam");
        let publ = CameraPublisher::new(&topics, &link(domain, "pub")).expect("pub");
        std::thread::sleep(Duration::from_secs(1));
        let start = Instant::now();
        let mut sent = 0u64;
        let mut got = 0u64;
        let mut i = 0u64;
        while start.elapsed() < Duration::from_secs(3) {
            i += 1;
            let f = Frame {
                stamp: Time(i * 100_000_000),
                frame_id: "cam".into(),
                color: ColorImage {
                    width: w,
                    height: h,
                    encoding: ColorEncoding::Rgb8,
                    data: vec![(i % 255) as u8; (w * h * 3) as usize],
                },
                depth: Some(teamtree_hal::DepthImage {
                    width: w,
                    height: h,
                    data: vec![1000; (w * h) as usize],
                }),
                intrinsics: CameraIntrinsics {
                    width: w,
                    height: h,
                    fx: 300.0,
                    fy: 300.0,
                    cx: w as f64 / 2.0,
                    cy: h as f64 / 2.0,
                },
            };
            publ.publish(&f).expect("publish");
            sent += 1;
            let t = Instant::now();
            while t.elapsed() < Duration::from_millis(100) {
                if cam.next_frame(Duration::from_millis(10)).is_ok() {
                    got += 1;
                }
            }
        }
        println!(
            "FIGURES: {w}x{h} rgb8 ({} kB): sent {sent}, received {got}",
            w * h * 3 / 1000
        );
    }
}

//! Benchmark (not part of the normal run): camera frames of growing size between two RustDDS
//! participants in one process (RTPS fragmentation), colour + registered depth published back to
//! back every 100 ms, best effort, counted as RosCamera pairs them; and the same across two
//! processes (`TEAMTREE_CAM_ROBOT=1`: with an emulator and an observer at 100 Hz beside the
//! reader; `TEAMTREE_CAM_BUSY=N`: N spinning threads beside the publisher). Measured here: in one
//! process every frame up to 320x240 RGB-D arrives, about half at 640x480; across processes
//! 27/30, with robot traffic 26/30, with 1 and 2 busy threads 23/30 and 20/30. (Between twin serve
//! and lab check far fewer arrived: not DDS but RosCamera, which let the next colour image
//! displace one still waiting for its depth; fixed in `FramePairer::take_ready`.)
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
            let f = frame(i, w, h);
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

fn frame(i: u64, w: u32, h: u32) -> Frame {
    Frame {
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
    }
}

/// The same between two processes: this test binary re-runs itself as the publisher (320x240
/// RGB-D at 5 Hz for 6 s) while this process reads.
#[test]
#[ignore = "benchmark: prints frames sent and received across processes"]
fn large_frames_across_processes() {
    let topics = CameraTopics {
        color: "/xproc/image".into(),
        depth: Some("/xproc/depth".into()),
        info: "/xproc/camera_info".into(),
    };
    if std::env::var_os("TEAMTREE_CAM_PUB").is_some() {
        // TEAMTREE_CAM_BUSY=N: N threads spinning in the publisher's process, as a busy twin.
        let busy: usize = std::env::var("TEAMTREE_CAM_BUSY")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        for _ in 0..busy {
            std::thread::spawn(|| loop {
                std::hint::spin_loop();
            });
        }
        let publ = CameraPublisher::new(&topics, &link(95, "pub")).expect("pub");
        std::thread::sleep(Duration::from_secs(1));
        for i in 1..=30 {
            publ.publish(&frame(i, 320, 240)).expect("publish");
            std::thread::sleep(Duration::from_millis(200));
        }
        return;
    }
    if !isolate("large_frames_across_processes") {
        return;
    }
    let cam =
        RosCamera::new("cam", &topics, &link(95, "cam"), Duration::from_millis(5)).expect("cam");
    // With robot traffic as lab check has it: an emulator at 100 Hz and an observer of it.
    let with_robot = std::env::var_os("TEAMTREE_CAM_ROBOT").is_some();
    let dds = teamtree_drivers::baxter::BaxterDds {
        domain_id: 95,
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
    };
    let _emu = with_robot.then(|| {
        teamtree_drivers::emulator::Emulator::spawn(teamtree_drivers::emulator::EmulatorConfig {
            dds: dds.clone(),
            enabled: true,
            ..Default::default()
        })
        .expect("emulator")
    });
    let _obs = with_robot.then(|| {
        teamtree_drivers::baxter::BaxterRobot::connect(teamtree_drivers::baxter::BaxterConfig {
            dds: dds.clone(),
            settings: None,
            ..Default::default()
        })
        .expect("observer")
    });
    let mut child = std::process::Command::new(std::env::current_exe().expect("exe"))
        .args([
            "large_frames_across_processes",
            "--exact",
            "--include-ignored",
            "--nocapture",
        ])
        .env("TEAMTREE_CAM_PUB", "1")
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("publisher");
    let start = Instant::now();
    let mut got = 0;
    while start.elapsed() < Duration::from_secs(9) {
        if cam.next_frame(Duration::from_millis(20)).is_ok() {
            got += 1;
        }
    }
    let _ = child.wait();
    println!(
        "FIGURES: across processes, 320x240 RGB-D at 5 Hz{}: sent 30, received {got}",
        if with_robot {
            ", with robot traffic"
        } else {
            ""
        }
    );
}

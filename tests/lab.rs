//! `teamtree lab check` against a lab on loopback: the Baxter emulator (a robot just powered
//! on: grippers uncalibrated) and a Kinect-like camera published by Cyclone DDS (a DDS that is
//! not RustDDS; `drivers/tests/interop/cyclone_baxter.py camera`). The readiness table says what
//! is missing, exit 1, until the grippers are calibrated; then every row is ok, exit 0; an
//! e-stop and its release are named; a bad lab file is exit 2 naming the field.

use std::io::{BufRead, BufReader};
use std::net::{IpAddr, Ipv4Addr};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use teamtree_drivers::baxter::{BaxterConfig, BaxterDds, BaxterRobot, Side};
use teamtree_drivers::emulator::{Emulator, EmulatorConfig};
use teamtree_drivers::netns::isolate;
use teamtree_kinematics::nalgebra::{Isometry3, Vector3};
use teamtree_kinematics::FrameTree;

const DOMAIN: u16 = 68;

fn dds() -> BaxterDds {
    BaxterDds {
        domain_id: DOMAIN,
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
    }
}

fn lab_check(lab: &Path) -> (Output, serde_json::Value) {
    let o = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(["lab", "check"])
        .arg(lab)
        .args(["--listen", "1.5", "--json"])
        .output()
        .expect("run teamtree");
    let v = serde_json::from_slice(&o.stdout).unwrap_or(serde_json::Value::Null);
    (o, v)
}

/// `what` -> (ok, detail) of every row.
fn rows(v: &serde_json::Value) -> Vec<(String, bool, String)> {
    v["report"]["rows"]
        .as_array()
        .map(|rows| {
            rows.iter()
                .map(|r| {
                    (
                        r["what"].as_str().unwrap_or_default().to_string(),
                        r["ok"].as_bool().unwrap_or(false),
                        r["detail"].as_str().unwrap_or_default().to_string(),
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

fn row<'a>(rows: &'a [(String, bool, String)], what: &str) -> &'a (String, bool, String) {
    rows.iter()
        .find(|r| r.0 == what)
        .unwrap_or_else(|| panic!("no row '{what}' in {rows:?}"))
}

#[test]
fn lab_check_says_what_is_missing_until_the_lab_is_ready() {
    if !isolate("lab_check_says_what_is_missing_until_the_lab_is_ready") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("teamtree-lab-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut frames = FrameTree::new("base");
    frames
        .set("table", "base", Isometry3::translation(0.65, 0.0, -0.2))
        .expect("table");
    frames
        .set(
            "kinect2_rgb_optical_frame",
            "table",
            Isometry3::new(Vector3::new(1.0, 0.0, 0.8), Vector3::zeros()),
        )
        .expect("camera");
    frames
        .save(&dir.join("frames.yaml"), &[])
        .expect("frames file");
    let lab = dir.join("lab.yaml");
    std::fs::write(
        &lab,
        format!(
            "robot: {{ kind: baxter, domain: {DOMAIN}, only_network: [127.0.0.1] }}\nframes: frames.yaml\ncameras:\n  - {{ name: kinect2, color: /kinect2/qhd/image_color_rect, depth: /kinect2/qhd/image_depth_rect, info: /kinect2/qhd/camera_info }}\nobjects:\n  - {{ name: cup, marker: 3 }}\nmarkers: {{ length: 0.04 }}\n"
        ),
    )
    .expect("lab file");

    let emu = Emulator::spawn(EmulatorConfig {
        dds: dds(),
        enabled: true,
        ..EmulatorConfig::default()
    })
    .expect("emulator");
    let mut cam = Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/drivers/tests/interop/cyclone_baxter.py"
        ))
        .args([
            "camera",
            "--domain",
            &DOMAIN.to_string(),
            "--duration",
            "120",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("python3 with cyclonedds (bash scripts/setup installs it)");
    let mut first = String::new();
    BufReader::new(cam.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("camera ready line");
    assert!(first.contains("\"ready\": true"), "camera: {first}");

    // A robot just powered on: the grippers are not calibrated.
    let (o, v) = lab_check(&lab);
    let r = rows(&v);
    println!("{}", String::from_utf8_lossy(&o.stdout));
    assert_eq!(o.status.code(), Some(1), "not ready: {r:?}");
    for side in ["left", "right"] {
        let g = row(&r, &format!("{side} gripper"));
        assert!(!g.1 && g.2.contains("not calibrated"), "{g:?}");
        assert!(row(&r, &format!("{side} arm joint states")).1);
    }
    for ok in [
        "/robot/state",
        "robot enabled",
        "calibration",
        "table frame",
        "camera kinect2 frame",
        "camera kinect2 images",
        "camera kinect2 info",
        "camera kinect2 depth",
    ] {
        assert!(row(&r, ok).1, "{:?}", row(&r, ok));
    }
    // The emulator did not see a single command from the check: it only observes.
    let st = emu.stats();
    assert_eq!(st.limbs[0].commands + st.limbs[1].commands, 0);
    assert!(st.grippers.iter().all(|g| g.handled.is_empty()));
    assert_eq!(st.limbs[0].speed_ratio, None, "no setting changed");

    // Calibrate both grippers as teamtree agent does at connect: now every row is ok.
    {
        let robot = BaxterRobot::connect(BaxterConfig {
            dds: dds(),
            node_name: "test_prepare".into(),
            settings: None,
            ..BaxterConfig::default()
        })
        .expect("driver");
        robot
            .wait_for_robot(Duration::from_secs(20))
            .expect("robot");
        for side in Side::BOTH {
            robot
                .gripper(side)
                .prepare(Duration::from_secs(10))
                .expect("calibrated");
        }
    }
    let (o, v) = lab_check(&lab);
    assert_eq!(o.status.code(), Some(0), "ready: {:?}", rows(&v));
    assert_eq!(v["ready"], true);

    // The e-stop, then its release: named, not ready.
    emu.control().estop();
    let (o, v) = lab_check(&lab);
    assert_eq!(o.status.code(), Some(1));
    let e = row(&rows(&v), "robot enabled").clone();
    assert!(e.2.contains("e-stop asserted"), "{e:?}");
    emu.control().release_estop();
    let (_, v) = lab_check(&lab);
    let e = row(&rows(&v), "robot enabled").clone();
    assert!(e.2.contains("e-stop released, reset needed"), "{e:?}");

    // The table as a person reads it.
    let text = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(["lab", "check"])
        .arg(&lab)
        .args(["--listen", "0.5"])
        .output()
        .expect("run");
    let t = String::from_utf8_lossy(&text.stdout);
    assert!(
        t.contains("FAIL  robot enabled") && t.contains("not ready:"),
        "{t}"
    );

    // A bad lab file: exit 2, the field named, nothing connected.
    std::fs::write(&lab, "robot: { kind: baxter, domain: 300 }\n").expect("write");
    let (o, _) = lab_check(&lab);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("robot.domain"));
    drop(cam.stdin.take());
    let _ = cam.wait();
}

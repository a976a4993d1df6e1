//! Baxter's ROS 2 topics against a DDS that is not RustDDS: Cyclone DDS (pip `cyclonedds`,
//! installed by scripts/setup), through `tests/interop/cyclone_baxter.py`, which declares the
//! message types itself with rmw's DDS names. Both directions, on loopback only (each test
//! re-runs itself in a loopback-only network namespace):
//!
//! - a Cyclone client of the emulator reads both `/robot/joint_states` publishers,
//!   `/robot/state` and a gripper state, calibrates and closes the gripper by the SDK's
//!   acknowledgement rule, sets the speed ratio (latched), and moves `left_s0` with
//!   JointCommands;
//! - teamtree's driver connects to a minimal robot written on Cyclone: its settings arrive,
//!   the gripper is calibrated, configured and closed, and a trajectory is followed.

use std::io::{BufRead, BufReader};
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;
use std::process::{Child, ChildStdout, Command, Stdio};
use std::time::Duration;

use teamtree_drivers::baxter::{BaxterConfig, BaxterDds, BaxterRobot, Side};
use teamtree_drivers::emulator::{Emulator, EmulatorConfig};
use teamtree_drivers::netns::isolate;
use teamtree_hal::{Arm, Gripper, GripperStatus, JointTrajectory, TrajectoryPoint};

fn dds(domain: u16) -> BaxterDds {
    BaxterDds {
        domain_id: domain,
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
    }
}

fn script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/interop/cyclone_baxter.py")
}

/// Start the script; a clear failure when Python or cyclonedds is missing.
fn python(args: &[&str]) -> Child {
    let probe = Command::new("python3")
        .args(["-c", "import cyclonedds"])
        .output()
        .expect("python3 is needed for the Cyclone DDS interoperability tests");
    assert!(
        probe.status.success(),
        "pip package cyclonedds is missing (bash scripts/setup installs it): {}",
        String::from_utf8_lossy(&probe.stderr)
    );
    Command::new("python3")
        .arg(script())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start the Cyclone DDS script")
}

/// The next JSON line the script prints.
fn next_json(out: &mut BufReader<ChildStdout>) -> serde_json::Value {
    let mut line = String::new();
    loop {
        line.clear();
        let n = out.read_line(&mut line).expect("script output");
        assert!(n > 0, "the Cyclone DDS script ended without a report");
        if let Ok(v) = serde_json::from_str(line.trim()) {
            return v;
        }
        print!("cyclone: {line}");
    }
}

#[test]
fn a_cyclone_dds_client_drives_the_emulator() {
    if !isolate("a_cyclone_dds_client_drives_the_emulator") {
        return;
    }
    let emu = Emulator::spawn(EmulatorConfig {
        dds: dds(66),
        enabled: true,
        ..EmulatorConfig::default()
    })
    .expect("emulator");
    let mut child = python(&["client", "--domain", "66"]);
    let mut out = BufReader::new(child.stdout.take().expect("stdout"));
    let report = next_json(&mut out);
    let status = child.wait().expect("script exit");
    println!("{report}");
    assert!(
        status.success(),
        "the client's checks: {}",
        report["checks"]
    );
    let st = emu.stop().expect("emulator stats");
    let handled: Vec<&str> = st.grippers[0]
        .handled
        .iter()
        .map(|(c, _)| c.as_str())
        .collect();
    assert_eq!(handled, ["calibrate", "go"], "each command handled once");
    assert!(
        st.grippers[0].duplicates > 0,
        "the SDK-style re-sends arrived"
    );
    assert_eq!(
        st.limbs[0].speed_ratio,
        Some(1.0),
        "a latched setting from Cyclone"
    );
    assert!(
        st.limbs[0].applied > 100,
        "{} commands applied",
        st.limbs[0].applied
    );
    assert_eq!(st.limbs[0].out_of_limits, 0);
    assert!((report["left_s0_moved"].as_f64().expect("moved") - 0.3).abs() < 0.02);
}

#[test]
fn the_driver_drives_a_robot_on_cyclone_dds() {
    if !isolate("the_driver_drives_a_robot_on_cyclone_dds") {
        return;
    }
    let mut child = python(&["robot", "--domain", "67", "--duration", "90"]);
    let mut out = BufReader::new(child.stdout.take().expect("stdout"));
    assert_eq!(next_json(&mut out)["ready"], true);
    let robot = BaxterRobot::connect(BaxterConfig {
        dds: dds(67),
        node_name: "teamtree_interop".into(),
        ..BaxterConfig::default()
    })
    .expect("driver");
    robot
        .wait_for_robot(Duration::from_secs(30))
        .expect("the Cyclone robot's /robot/state and joint states");
    robot.enable(Duration::from_secs(10)).expect("enabled");
    let g = robot.gripper(Side::Left);
    g.prepare(Duration::from_secs(10))
        .expect("calibrated and configured");
    g.grip(10.0)
        .expect("grip")
        .wait(Duration::from_secs(10))
        .expect("closed");
    assert_eq!(g.state().expect("state").status, GripperStatus::Gripping);
    let arm = robot.arm(Side::Left);
    let now = arm.joint_state().expect("joint state");
    let target: Vec<f64> = now
        .positions
        .iter()
        .enumerate()
        .map(|(k, q)| if k == 0 { q + 0.2 } else { *q })
        .collect();
    let t = JointTrajectory {
        joint_names: now.names.clone(),
        points: vec![TrajectoryPoint {
            time_from_start: Duration::from_secs(2),
            positions: target,
            velocities: vec![],
            accelerations: vec![],
        }],
    };
    arm.send_trajectory(t)
        .expect("accepted")
        .wait(Duration::from_secs(20))
        .expect("followed and settled");
    drop(robot);
    drop(child.stdin.take());
    let report = next_json(&mut out);
    child.wait().expect("script exit");
    println!("{report}");
    let s = &report["settings"];
    assert_eq!(s["speed_ratio"]["left"], 0.3);
    assert_eq!(s["speed_ratio"]["right"], 0.3);
    assert_eq!(s["command_timeout"]["left"], 0.2);
    assert_eq!(s["joint_state_rate"], 100);
    let handled: Vec<&str> = report["gripper_handled"]["left"]
        .as_array()
        .expect("handled")
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    assert_eq!(handled, ["calibrate", "configure", "configure", "go"]);
    let s0 = report["q"]["left"][0].as_f64().expect("left_s0");
    assert!((s0 - 0.2).abs() < 0.011, "left_s0 at {s0}");
}

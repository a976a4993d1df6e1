//! The Baxter driver against the emulator over DDS, on loopback only.
//!
//! Network rule (as in `tests/dds.rs`): each test re-runs itself inside a fresh network
//! namespace that has only `lo` (`unshare --net`, root needed) unless it already is in one, and
//! every participant is restricted to 127.0.0.1 as well.
//!
//! Waits poll with generous deadlines; assertions are on values, counts and states. The one
//! timing figure (command period median/p99 seen by the emulator) is printed, and only checked
//! to be near 10 ms at the median as the definition of "streams at 100 Hz".

use teamtree_drivers::netns::isolate;

use std::net::{IpAddr, Ipv4Addr};
use std::time::{Duration, Instant};

use teamtree_drivers::baxter::{ArmMotion, BaxterArm, BaxterConfig, BaxterDds, BaxterRobot, Side};
use teamtree_drivers::emulator::{Emulator, EmulatorConfig, PeriodStats};
use teamtree_hal::{
    Arm, Gripper, GripperStatus, HalError, JointTrajectory, MotionHandle, TrajectoryPoint,
};

fn dds(domain: u16) -> BaxterDds {
    BaxterDds {
        domain_id: domain,
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
    }
}

/// An emulator and a connected, enabled robot on `domain`.
fn setup(domain: u16, emu: EmulatorConfig) -> (Emulator, BaxterRobot) {
    let emulator = Emulator::spawn(EmulatorConfig {
        dds: dds(domain),
        ..emu
    })
    .expect("emulator");
    let robot = BaxterRobot::connect(BaxterConfig {
        dds: dds(domain),
        ..BaxterConfig::default()
    })
    .expect("driver");
    robot
        .wait_for_robot(Duration::from_secs(20))
        .expect("robot state and joint states arrive");
    robot.enable(Duration::from_secs(10)).expect("enable");
    (emulator, robot)
}

/// From the arm's current position by `delta` over `secs`, in `n` linear steps.
fn trajectory(arm: &dyn Arm, delta: &[f64], secs: f64, n: usize) -> JointTrajectory {
    let now = arm.joint_state().expect("joint state");
    JointTrajectory {
        joint_names: now.names.clone(),
        points: (1..=n)
            .map(|i| {
                let a = i as f64 / n as f64;
                TrajectoryPoint {
                    time_from_start: Duration::from_secs_f64(secs * a),
                    positions: now
                        .positions
                        .iter()
                        .zip(delta)
                        .map(|(q, d)| q + a * d)
                        .collect(),
                    velocities: vec![],
                    accelerations: vec![],
                }
            })
            .collect(),
    }
}

fn poll(timeout: Duration, f: impl Fn() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    f()
}

const DELTA: [f64; 7] = [0.3, -0.2, 0.2, 0.4, -0.3, 0.3, 0.5];

/// Start the 4 s `DELTA` motion on the left arm and wait until the emulator has applied more
/// than `applied` of its commands: a motion under way.
fn under_way(emu: &Emulator, arm: &BaxterArm, applied: u64) -> ArmMotion {
    let h = arm
        .start(trajectory(arm, &DELTA, 4.0, 40))
        .expect("accepted");
    assert!(
        poll(Duration::from_secs(10), || emu.stats().limbs[0].applied
            > applied),
        "the motion streams"
    );
    h
}

#[test]
fn trajectory_reaches_its_target_streaming_at_100_hz() {
    if !isolate("trajectory_reaches_its_target_streaming_at_100_hz") {
        return;
    }
    let (emu, robot) = setup(51, EmulatorConfig::default());
    let arm = robot.arm(Side::Left);
    let t = trajectory(&arm, &DELTA, 2.0, 20);
    let target = t.points.last().expect("points").positions.clone();
    emu.reset_stats();
    let h = arm.send_trajectory(t).expect("accepted");
    h.wait(Duration::from_secs(20)).expect("motion succeeds");
    let js = arm.joint_state().expect("joint state");
    for ((n, q), want) in js.names.iter().zip(&js.positions).zip(&target) {
        assert!((q - want).abs() <= 0.01, "{n} at {q}, target {want}");
    }
    // Every command the driver published arrived, all of them inside the limits, none on
    // the other limb.
    let sent = robot.state().commands_published[0];
    assert!(
        poll(Duration::from_secs(5), || emu.stats().limbs[0].commands
            == sent),
        "emulator got {} of {sent}",
        emu.stats().limbs[0].commands
    );
    let st = emu.stats();
    let left = &st.limbs[0];
    assert_eq!(left.applied, sent);
    assert_eq!(left.out_of_limits, 0);
    assert_eq!(st.limbs[1].commands, 0);
    // A 2 s trajectory at 100 Hz is about 200 commands (it streams until settled; a late
    // tick is skipped, never made up in a burst, so a loaded machine may send a few fewer).
    assert!(
        (160..=400).contains(&sent),
        "{sent} commands for a 2 s trajectory"
    );
    let p = PeriodStats::of(&left.periods_ns).expect("periods");
    println!(
        "FIGURES: JointCommand stream, emulator side: {} periods, median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        p.count,
        p.median.as_secs_f64() * 1e3,
        p.p99.as_secs_f64() * 1e3,
        p.max.as_secs_f64() * 1e3
    );
    assert!(
        (0.008..=0.012).contains(&p.median.as_secs_f64()),
        "median period {:?} is not 100 Hz",
        p.median
    );
}

#[test]
fn out_of_limit_trajectory_is_refused_before_publishing() {
    if !isolate("out_of_limit_trajectory_is_refused_before_publishing") {
        return;
    }
    let (emu, robot) = setup(52, EmulatorConfig::default());
    for arm in [
        Box::new(robot.arm(Side::Left)) as Box<dyn Arm>,
        Box::new(robot.raw_arm(Side::Left)),
    ] {
        let mut t = trajectory(arm.as_ref(), &[0.0; 7], 1.0, 4);
        // left_e1 is limited to [-0.05, 2.618] rad.
        t.points[2].positions[3] = 3.5;
        match arm.send_trajectory(t) {
            Err(HalError::LimitExceeded {
                joint,
                point,
                value,
                ..
            }) => {
                assert_eq!((joint.as_str(), point, value), ("left_e1", 2, 3.5));
            }
            Err(e) => panic!("wrong error {e}"),
            Ok(_) => panic!("out-of-limit trajectory accepted"),
        }
    }
    // Nothing went out: the driver counted no command, and the emulator received none.
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(robot.state().commands_published, [0, 0]);
    assert_eq!(emu.stats().limbs[0].commands, 0);
}

#[test]
fn gripper_is_calibrated_at_connect_and_grips_as_the_sdk_closes() {
    if !isolate("gripper_is_calibrated_at_connect_and_grips_as_the_sdk_closes") {
        return;
    }
    let (emu, robot) = setup(53, EmulatorConfig::default());
    let g = robot.gripper(Side::Right);
    assert!(
        poll(Duration::from_secs(10), || g.state().is_ok()),
        "gripper state arrives"
    );
    // A robot just powered on: the gripper ignores motions until calibrated, and the driver
    // refuses them rather than sending what would be ignored.
    match g.open() {
        Err(HalError::Device { reason, .. }) => {
            assert!(reason.contains("not calibrated"), "{reason}")
        }
        other => panic!("expected a refusal, got {:?}", other.map(|_| ())),
    }
    g.prepare(Duration::from_secs(10))
        .expect("calibrate and configure");
    assert_eq!(g.state().expect("state").status, GripperStatus::Open);
    let conf = emu.stats().grippers[1]
        .configured
        .clone()
        .expect("configured");
    assert_eq!(conf["dead_zone"], 5.0);
    assert_eq!(conf["moving_force"], 40.0);

    // grip(14 N) of 35 N: configure holding force 40 %, then go to 0; done gripping.
    let h = g.grip(14.0).expect("grip sent");
    h.wait(Duration::from_secs(10)).expect("grip done");
    let s = g.state().expect("state");
    assert_eq!(s.status, GripperStatus::Gripping);
    assert!((s.opening - 0.30).abs() < 1e-6, "opening {}", s.opening);
    assert!((s.force - 14.0).abs() < 1e-3, "force {}", s.force);

    g.open()
        .expect("open sent")
        .wait(Duration::from_secs(10))
        .expect("open done");
    assert_eq!(g.state().expect("state").status, GripperStatus::Open);

    emu.control().gripper_miss(true);
    g.grip(14.0)
        .expect("grip sent")
        .wait(Duration::from_secs(10))
        .expect("a missed grip still completes");
    let s = g.state().expect("state");
    assert_eq!(s.status, GripperStatus::Missed);
    assert_eq!(s.opening, 0.0);

    // The emulator handled every command once, in order, with increasing sequence numbers
    // (the second grip did not reconfigure: same force); nothing on the left gripper.
    let st = emu.stats();
    let names: Vec<&str> = st.grippers[1]
        .handled
        .iter()
        .map(|(c, _)| c.as_str())
        .collect();
    assert_eq!(
        names,
        ["calibrate", "configure", "configure", "go", "go", "go"]
    );
    let seqs: Vec<u32> = st.grippers[1].handled.iter().map(|(_, s)| *s).collect();
    assert_eq!(seqs, [1, 2, 3, 4, 5, 6]);
    assert_eq!(st.grippers[1].refused, vec![]);
    assert!(st.grippers[0].handled.is_empty());
}

#[test]
fn gripper_commands_are_resent_until_acknowledged_and_errors_reset() {
    if !isolate("gripper_commands_are_resent_until_acknowledged_and_errors_reset") {
        return;
    }
    let (emu, robot) = setup(58, EmulatorConfig::default());
    let g = robot.gripper(Side::Left);
    g.prepare(Duration::from_secs(10)).expect("prepared");
    // Three samples are lost on the way: the driver re-sends until the gripper's state names
    // the command, and the gripper handles it once.
    emu.control().drop_gripper_commands(Side::Left, 3);
    g.grip(10.0)
        .expect("grip sent")
        .wait(Duration::from_secs(10))
        .expect("done despite the losses");
    let st = emu.stats();
    assert_eq!(st.grippers[0].lost, 3);
    let handled: Vec<&str> = st.grippers[0]
        .handled
        .iter()
        .map(|(c, _)| c.as_str())
        .collect();
    assert_eq!(handled, ["calibrate", "configure", "configure", "go"]);
    assert!(robot.state().gripper_sends[0] >= 4 + 3, "re-sent");

    // A gripper in error ignores everything but reset: the driver resets it first.
    emu.control().gripper_error(Side::Left);
    assert!(poll(Duration::from_secs(5), || g
        .state()
        .is_ok_and(|s| s.status == GripperStatus::Error)));
    g.open()
        .expect("open sent")
        .wait(Duration::from_secs(10))
        .expect("open done after the reset");
    let st = emu.stats();
    let tail: Vec<&str> = st.grippers[0]
        .handled
        .iter()
        .rev()
        .take(2)
        .map(|(c, _)| c.as_str())
        .collect();
    assert_eq!(tail, ["go", "reset"]);
    assert_eq!(g.state().expect("state").status, GripperStatus::Open);

    // A motion can be stopped: `stop` halts the fingers where they are.
    let h = g.grip(10.0).expect("grip sent");
    h.cancel().expect("stop sent");
    assert!(poll(Duration::from_secs(5), || emu.stats().grippers[0]
        .handled
        .last()
        .is_some_and(|(c, _)| c == "stop")));
}

#[test]
fn estop_disables_the_arm() {
    if !isolate("estop_disables_the_arm") {
        return;
    }
    let (emu, robot) = setup(54, EmulatorConfig::default());
    let arm = robot.arm(Side::Left);
    let h = under_way(&emu, arm.inner(), 20);
    emu.control().estop();
    match h.wait(Duration::from_secs(10)) {
        Err(HalError::Disabled { device, reason }) => {
            assert_eq!(device, "left");
            assert!(reason.contains("e-stop"), "{reason}");
        }
        other => panic!("expected Disabled, got {other:?}"),
    }
    // While stopped, new motions are refused before anything is published, and enabling fails.
    let before = h.streamed();
    assert!(poll(Duration::from_secs(5), || robot
        .state()
        .commands_published[0]
        == before));
    let again = arm.send_trajectory(trajectory(&arm, &[0.0; 7], 1.0, 2));
    assert!(
        matches!(again, Err(HalError::Disabled { .. })),
        "{:?}",
        again.err()
    );
    assert_eq!(robot.state().commands_published[0], before);
    assert!(matches!(
        robot.enable(Duration::from_millis(500)),
        Err(HalError::Disabled { .. })
    ));
    // Released, the robot stays stopped and says a reset is needed; enable resets first (as
    // the SDK's enable does), and the arm moves again.
    emu.control().release_estop();
    assert!(poll(Duration::from_secs(5), || robot
        .state()
        .assembly
        .is_some_and(|a| a.usable()
            == Err(
                "e-stop released, reset needed (stopped by the e-stop button)".into()
            ))));
    robot
        .enable(Duration::from_secs(10))
        .expect("reset, then enabled");
    assert!(emu.stats().reset_requests > 0);
    arm.send_trajectory(trajectory(&arm, &[0.1; 7], 1.0, 10))
        .expect("accepted")
        .wait(Duration::from_secs(20))
        .expect("moves after the reset");
}

#[test]
fn stalled_joint_states_trip_the_watchdog() {
    if !isolate("stalled_joint_states_trip_the_watchdog") {
        return;
    }
    let (emu, robot) = setup(55, EmulatorConfig::default());
    let arm = robot.raw_arm(Side::Left);
    let h = under_way(&emu, &arm, 20);
    emu.control().stall_joint_states(true);
    let fingers = emu.stats().finger_states_published;
    match h.wait(Duration::from_secs(10)) {
        Err(HalError::Timeout { what, .. }) => assert!(what.contains("joint states"), "{what}"),
        other => panic!("expected the watchdog's Timeout, got {other:?}"),
    }
    // The robot's second publisher on /robot/joint_states (fingers only) went on: freshness
    // comes from the messages that name the limb's joints.
    assert!(emu.stats().finger_states_published > fingers);
    // Streaming stopped: everything the motion streamed (its last command a hold) was
    // published and arrived, and nothing follows.
    let streamed = h.streamed();
    assert!(streamed > 20, "{streamed}");
    assert!(poll(Duration::from_secs(5), || {
        robot.state().commands_published[0] == streamed && emu.stats().limbs[0].commands == streamed
    }));
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(h.streamed(), streamed);
    assert_eq!(robot.state().commands_published[0], streamed);
    assert_eq!(emu.stats().limbs[0].commands, streamed);
}

/// Benchmark (not part of the normal run): a 10 s trajectory, command periods as the emulator
/// saw them. `cargo test -p teamtree-drivers --test baxter -- --ignored --nocapture`.
#[test]
#[ignore = "benchmark: prints the JointCommand jitter figure"]
fn bench_command_stream_jitter() {
    if !isolate("bench_command_stream_jitter") {
        return;
    }
    let (emu, robot) = setup(56, EmulatorConfig::default());
    let arm = robot.arm(Side::Right);
    let t = trajectory(&arm, &[0.5, 0.3, -0.4, 0.6, 0.4, -0.3, 0.8], 10.0, 100);
    emu.reset_stats();
    arm.send_trajectory(t)
        .expect("accepted")
        .wait(Duration::from_secs(30))
        .expect("motion succeeds");
    let sent = robot.state().commands_published[1];
    assert!(poll(Duration::from_secs(5), || emu.stats().limbs[1]
        .commands
        == sent));
    let p = PeriodStats::of(&emu.stats().limbs[1].periods_ns).expect("periods");
    println!(
        "FIGURES: 10 s at 100 Hz, emulator side: {sent} commands, {} periods, median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        p.count,
        p.median.as_secs_f64() * 1e3,
        p.p99.as_secs_f64() * 1e3,
        p.max.as_secs_f64() * 1e3
    );
}

#[test]
fn stop_cancels_the_motion_and_holds() {
    if !isolate("stop_cancels_the_motion_and_holds") {
        return;
    }
    let (emu, robot) = setup(57, EmulatorConfig::default());
    let arm = robot.arm(Side::Left);
    let start = arm.joint_state().expect("joint state").positions;
    let h = under_way(&emu, arm.inner(), 50);
    arm.stop().expect("stop");
    assert!(matches!(
        h.wait(Duration::from_secs(5)),
        Err(HalError::Cancelled { .. })
    ));
    let streamed = h.streamed();
    assert!(poll(Duration::from_secs(5), || emu.stats().limbs[0]
        .commands
        == streamed));
    // The arm moved, then holds: half a second later it is where it stopped.
    let stopped = arm.joint_state().expect("joint state").positions;
    std::thread::sleep(Duration::from_millis(500));
    let later = arm.joint_state().expect("joint state").positions;
    assert!(
        start
            .iter()
            .zip(&stopped)
            .any(|(a, b)| (a - b).abs() > 0.05),
        "the arm moved before the stop: {start:?} -> {stopped:?}"
    );
    for (a, b) in stopped.iter().zip(&later) {
        assert!(
            (a - b).abs() <= 0.02,
            "moved after stop: {stopped:?} -> {later:?}"
        );
    }
    assert_eq!(
        emu.stats().limbs[0].commands,
        streamed,
        "nothing streamed after the hold"
    );
}

#[test]
fn settings_left_by_a_previous_user_are_replaced_at_connect() {
    if !isolate("settings_left_by_a_previous_user_are_replaced_at_connect") {
        return;
    }
    // The last user left the robot slow, with a long command timeout and 10 Hz joint states.
    let (emu, robot) = setup(
        59,
        EmulatorConfig {
            speed_ratio: 0.05,
            hold_timeout: Duration::from_secs(2),
            joint_state_rate_hz: 10,
            ..EmulatorConfig::default()
        },
    );
    assert!(
        poll(Duration::from_secs(10), || {
            let st = emu.stats();
            st.limbs
                .iter()
                .all(|l| l.speed_ratio == Some(0.3) && l.command_timeout == Some(0.2))
                && st.joint_state_rate == Some(100)
        }),
        "the driver's settings arrive: {:?}",
        emu.stats()
            .limbs
            .iter()
            .map(|l| (l.speed_ratio, l.command_timeout))
            .collect::<Vec<_>>()
    );
    // The arm reports its velocity limits at that ratio, so a trajectory timed to them is
    // one the robot follows.
    let arm = robot.arm(Side::Right);
    let urdf = teamtree_drivers::baxter::limb_limits(Side::Right).expect("urdf");
    for (l, u) in arm.limits().iter().zip(&urdf) {
        assert!((l.velocity - 0.3 * u.velocity).abs() < 1e-12, "{}", l.name);
    }
    // s0 at 0.3 x 1.5 rad/s: 0.4 rad in 1 s asks 0.4 rad/s.
    arm.send_trajectory(trajectory(
        &arm,
        &[0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        1.0,
        10,
    ))
    .expect("accepted")
    .wait(Duration::from_secs(20))
    .expect("tracked and settled");
}

#[test]
fn an_arm_that_lags_the_commanded_path_aborts_and_holds() {
    if !isolate("an_arm_that_lags_the_commanded_path_aborts_and_holds") {
        return;
    }
    // A driver that sets no speed ratio (an observer's config) on a robot left at 0.05: the
    // arm cannot follow a 1 rad/s path and lags by more than the 0.2 rad path tolerance.
    let emulator = Emulator::spawn(EmulatorConfig {
        dds: dds(60),
        speed_ratio: 0.05,
        enabled: true,
        ..EmulatorConfig::default()
    })
    .expect("emulator");
    let robot = BaxterRobot::connect(BaxterConfig {
        dds: dds(60),
        settings: None,
        ..BaxterConfig::default()
    })
    .expect("driver");
    robot
        .wait_for_robot(Duration::from_secs(20))
        .expect("robot state and joint states arrive");
    let arm = robot.raw_arm(Side::Left);
    let h = arm
        .start(trajectory(
            &arm,
            &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            1.0,
            10,
        ))
        .expect("accepted");
    match h.wait(Duration::from_secs(10)) {
        Err(HalError::Device { reason, .. }) => {
            assert!(reason.contains("lags the commanded path"), "{reason}")
        }
        other => panic!("expected the tracking abort, got {other:?}"),
    }
    let streamed = h.streamed();
    assert!(poll(Duration::from_secs(5), || emulator.stats().limbs[0]
        .commands
        == streamed));
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(
        emulator.stats().limbs[0].commands,
        streamed,
        "nothing after the hold"
    );
    assert!(
        emulator.stats().limbs[0].speed_ratio.is_none(),
        "an observer sets nothing"
    );
}

#[test]
fn dropping_a_running_motion_cancels_it() {
    if !isolate("dropping_a_running_motion_cancels_it") {
        return;
    }
    let (emu, robot) = setup(65, EmulatorConfig::default());
    let arm = robot.raw_arm(Side::Left);
    let h = under_way(&emu, &arm, 20);
    drop(h);
    let sent = || robot.state().commands_published[0];
    assert!(poll(Duration::from_secs(5), || {
        let a = sent();
        std::thread::sleep(Duration::from_millis(100));
        sent() == a
    }));
    let after = sent();
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(sent(), after, "streaming stopped");
}

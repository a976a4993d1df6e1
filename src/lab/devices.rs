//! The lab's devices from `lab.yaml`: the DDS link, a camera entry's RosCamera, the Baxter
//! driver with its arms enabled. One place, for `lab check`, `agent --human` and `calibrate`.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use teamtree_drivers::baxter::{
    BaxterConfig, BaxterDds, BaxterRobot, RobotSettings, WatchdogConfig,
};
use teamtree_drivers::{CameraTopics, ConsoleSpeech, RosCamera, RosLink, RosSpeech, SpeechTopics};
use teamtree_hal::{Arm, Side, Speech};

use super::config::{CameraEntry, LabConfig, SpeechEntry};

/// The lab's DDS link for a node named `node` (made a ROS node name).
pub fn link(lab: &LabConfig, node: &str) -> RosLink {
    RosLink {
        domain_id: lab.robot.domain,
        only_networks: lab.robot.only_network.clone(),
        node_name: teamtree_drivers::dds::node_name(node),
        security: None,
    }
}

/// Subscribe to the camera `c` on `link`.
pub fn camera(c: &CameraEntry, link: &RosLink) -> Result<RosCamera, String> {
    let topics = CameraTopics {
        color: c.color.clone(),
        depth: c.depth.clone(),
        info: c.info.clone(),
    };
    RosCamera::new(&c.name, &topics, link, Duration::from_millis(20))
        .map_err(|e| format!("camera {}: {e}", c.name))
}

/// The lab's arms, by side.
pub type Arms = BTreeMap<Side, Arc<dyn Arm>>;

/// The Baxter driver, connected, the robot enabled; and the lab's arms.
pub fn robot_arms(lab: &LabConfig, node: &str) -> Result<(BaxterRobot, Arms), String> {
    let defaults = BaxterConfig::default();
    let robot = connect_enabled(BaxterConfig {
        dds: BaxterDds {
            domain_id: lab.robot.domain,
            only_networks: lab.robot.only_network.clone(),
        },
        node_name: teamtree_drivers::dds::node_name(node),
        watchdog: WatchdogConfig {
            joint_state_timeout: lab
                .robot
                .joint_state_timeout_ms
                .map(Duration::from_millis)
                .unwrap_or(defaults.watchdog.joint_state_timeout),
            ..defaults.watchdog
        },
        // Own the settings (speed ratio 0.3, 100 Hz joint states) as `teamtree agent` does: the
        // moves are timed to that ratio.
        settings: Some(RobotSettings::default()),
        ..defaults
    })?;
    let hz = joint_state_rate(&robot, Duration::from_secs(1));
    if hz.iter().any(|&h| h < 20.0) {
        tracing::warn!(
            "joint states arrive at {:.0} / {:.0} Hz (left / right); the driver stops a motion when they are 100 ms old",
            hz[0],
            hz[1]
        );
    }
    let arms = lab
        .arms
        .iter()
        .map(|&side| (side, Arc::new(robot.raw_arm(side)) as Arc<dyn Arm>))
        .collect();
    Ok((robot, arms))
}

/// Connect the Baxter driver, wait for the robot and enable it (resetting a released e-stop).
pub fn connect_enabled(cfg: BaxterConfig) -> Result<BaxterRobot, String> {
    let robot = BaxterRobot::connect(cfg).map_err(|e| format!("Baxter driver: {e}"))?;
    robot
        .wait_for_robot(Duration::from_secs(20))
        .map_err(|e| format!("Baxter: {e}"))?;
    robot
        .enable(Duration::from_secs(10))
        .map_err(|e| format!("Baxter: {e}"))?;
    Ok(robot)
}

/// Each limb's joint-state rate over `window` (Hz).
pub fn joint_state_rate(robot: &BaxterRobot, window: Duration) -> [f64; 2] {
    let before = robot.state().limb_states_received;
    std::thread::sleep(window);
    let after = robot.state().limb_states_received;
    [0, 1].map(|i| (after[i] - before[i]) as f64 / window.as_secs_f64())
}

/// The lab's speech: the robot's speech topics (`speech: ros`), or this terminal (`text`:
/// prompts printed, answers typed).
pub fn speech(lab: &LabConfig, node: &str) -> Result<Arc<dyn Speech>, String> {
    match lab.speech {
        SpeechEntry::Ros => Ok(Arc::new(
            RosSpeech::new(&SpeechTopics::default(), &link(lab, node))
                .map_err(|e| format!("ROS speech: {e}"))?,
        )),
        SpeechEntry::Text => Ok(Arc::new(ConsoleSpeech::stdin(Box::new(|text| {
            eprintln!("robot: {text}")
        })))),
        SpeechEntry::Audio => Err(format!(
            "{}: speech: audio is for `teamtree run --speech-audio`; use ros or text here",
            lab.path.display()
        )),
    }
}

//! The lab's devices from `lab.yaml`: the DDS link, a camera entry's RosCamera, the Baxter
//! driver with its arms enabled. One place, for `lab check`, `agent --human` and `calibrate`.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_drivers::baxter::{
    BaxterConfig, BaxterDds, BaxterRobot, RobotSettings, WatchdogConfig,
};
use teamtree_drivers::{
    CameraTopics, ConsoleSpeech, LocalAudioSpeech, RosCamera, RosLink, RosSpeech, SpeechTopics,
};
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
    let limit = lab
        .robot
        .joint_state_timeout_ms
        .map(Duration::from_millis)
        .unwrap_or(defaults.watchdog.joint_state_timeout);
    let robot = connect_enabled(BaxterConfig {
        dds: BaxterDds {
            domain_id: lab.robot.domain,
            only_networks: lab.robot.only_network.clone(),
        },
        node_name: teamtree_drivers::dds::node_name(node),
        watchdog: WatchdogConfig {
            joint_state_timeout: limit,
            ..defaults.watchdog
        },
        // Own the settings (speed ratio 0.3, 100 Hz joint states) as `teamtree agent` does: the
        // moves are timed to that ratio.
        settings: Some(RobotSettings::default()),
        ..defaults
    })?;
    steady_joint_states(&robot, &lab.arms, limit, Duration::from_secs(20))?;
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

/// The longest pause between joint states of `arms` seen while watching for `window`.
fn longest_pause(robot: &BaxterRobot, arms: &[Side], window: Duration) -> Duration {
    let start = Instant::now();
    let mut worst = Duration::ZERO;
    while start.elapsed() < window {
        let st = robot.state();
        for side in arms {
            let i = usize::from(*side == Side::Right);
            let age = st.limb_state_at[i].map_or(start.elapsed(), |t| t.elapsed());
            worst = worst.max(age);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    worst
}

/// Wait (at most `within`) until the joint states of `arms` come steadily: no pause over half
/// the driver's watchdog `limit` for 1.5 s. A robot (or a twin) still starting up pauses longer,
/// and the first motion would stop on it.
pub fn steady_joint_states(
    robot: &BaxterRobot,
    arms: &[Side],
    limit: Duration,
    within: Duration,
) -> Result<(), String> {
    let start = Instant::now();
    loop {
        let pause = longest_pause(robot, arms, Duration::from_millis(1500));
        if pause < limit / 2 {
            return Ok(());
        }
        if start.elapsed() > within {
            return Err(format!(
                "joint states still pause up to {:.0} ms after {:.0} s (the driver stops a motion when they are {:.0} ms old): is the robot's computer overloaded?",
                pause.as_secs_f64() * 1e3,
                within.as_secs_f64(),
                limit.as_secs_f64() * 1e3
            ));
        }
        tracing::info!(
            "joint states pause up to {:.0} ms; waiting for them to come steadily",
            pause.as_secs_f64() * 1e3
        );
    }
}

/// This computer's sound card as a speech device (espeak-ng out, pocketsphinx in); its
/// grammar goes to a temporary folder named for `node`.
pub fn local_audio(node: &str) -> Result<Arc<dyn Speech>, String> {
    let dir = std::env::temp_dir().join(format!("teamtree-{node}-audio"));
    Ok(Arc::new(
        LocalAudioSpeech::open(&dir).map_err(|e| format!("local audio: {e}"))?,
    ))
}

/// The lab's speech: the robot's speech topics (`speech: ros`), this terminal (`text`: prompts
/// printed, answers typed), or this computer's sound card (`audio`).
pub fn speech(lab: &LabConfig, node: &str) -> Result<Arc<dyn Speech>, String> {
    match lab.speech {
        SpeechEntry::Ros => Ok(Arc::new(
            RosSpeech::new(&SpeechTopics::default(), &link(lab, node))
                .map_err(|e| format!("ROS speech: {e}"))?,
        )),
        SpeechEntry::Text => Ok(Arc::new(ConsoleSpeech::stdin(Box::new(|text| {
            eprintln!("robot: {text}")
        })))),
        SpeechEntry::Audio => local_audio(node),
    }
}

//! The lab's devices from `lab.yaml`: the DDS link, a camera entry's RosCamera, the Baxter
//! driver with its arms enabled. One place, for `lab check`, `agent --human` and `calibrate`.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_drivers::baxter::{
    BaxterConfig, BaxterDds, BaxterRobot, RobotSettings, WatchdogConfig,
};
use teamtree_drivers::DriverError;
use teamtree_drivers::{
    CameraTopics, ConsoleSpeech, LocalAudioSpeech, RosCamera, RosLink, RosSpeech, SpeechTopics,
};
use teamtree_hal::{Arm, HalError, Side, Speech};

use super::config::{CameraEntry, LabConfig, SpeechEntry};

/// A lab device that would not open or come up, named, with the driver's error as its source.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DeviceError {
    /// Its topics or its driver would not open on DDS.
    #[error("{device}")]
    Open {
        device: String,
        #[source]
        source: Box<DriverError>,
    },
    /// It opened but did not answer or would not do what it must (the robot not found, not
    /// enabled; the sound card missing).
    #[error("{device}")]
    NotReady {
        device: String,
        #[source]
        source: HalError,
    },
    /// What a camera shows cannot be turned into the world it sees (its detectors).
    #[error("{device}")]
    Perception {
        device: String,
        #[source]
        source: teamtree_perception::PerceptionError,
    },
    /// The robot's joint states pause too long for its motions to run.
    #[error("joint states still pause up to {pause_ms:.0} ms after {within_s:.0} s (the driver stops a motion when they are {limit_ms:.0} ms old): is the robot's computer overloaded?")]
    Unsteady {
        pause_ms: f64,
        within_s: f64,
        limit_ms: f64,
    },
}

pub(super) fn open(device: impl Into<String>) -> impl FnOnce(DriverError) -> DeviceError {
    let device = device.into();
    move |source| DeviceError::Open {
        device,
        source: Box::new(source),
    }
}

pub(super) fn not_ready(device: impl Into<String>) -> impl FnOnce(HalError) -> DeviceError {
    let device = device.into();
    move |source| DeviceError::NotReady { device, source }
}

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
pub fn camera(c: &CameraEntry, link: &RosLink) -> Result<RosCamera, DeviceError> {
    let topics = CameraTopics {
        color: c.color.clone(),
        depth: c.depth.clone(),
        info: c.info.clone(),
    };
    RosCamera::new(&c.name, &topics, link, Duration::from_millis(20))
        .map_err(open(format!("camera {}", c.name)))
}

/// The lab's arms, by side.
pub type Arms = BTreeMap<Side, Arc<dyn Arm>>;

/// The Baxter driver, connected, the robot enabled; and the lab's arms.
pub fn robot_arms(lab: &LabConfig, node: &str) -> Result<(BaxterRobot, Arms), DeviceError> {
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
pub fn connect_enabled(cfg: BaxterConfig) -> Result<BaxterRobot, DeviceError> {
    let robot = BaxterRobot::connect(cfg).map_err(open("Baxter driver"))?;
    robot
        .wait_for_robot(Duration::from_secs(20))
        .map_err(not_ready("Baxter"))?;
    robot
        .enable(Duration::from_secs(10))
        .map_err(not_ready("Baxter"))?;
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
) -> Result<(), DeviceError> {
    let start = Instant::now();
    loop {
        let pause = longest_pause(robot, arms, Duration::from_millis(1500));
        if pause < limit / 2 {
            return Ok(());
        }
        if start.elapsed() > within {
            return Err(DeviceError::Unsteady {
                pause_ms: pause.as_secs_f64() * 1e3,
                within_s: within.as_secs_f64(),
                limit_ms: limit.as_secs_f64() * 1e3,
            });
        }
        tracing::info!(
            "joint states pause up to {:.0} ms; waiting for them to come steadily",
            pause.as_secs_f64() * 1e3
        );
    }
}

/// This computer's sound card as a speech device (espeak-ng out, pocketsphinx in); its
/// grammar goes to a temporary folder named for `node`.
pub fn local_audio(node: &str) -> Result<Arc<dyn Speech>, DeviceError> {
    let dir = std::env::temp_dir().join(format!("teamtree-{node}-audio"));
    Ok(Arc::new(
        LocalAudioSpeech::open(&dir).map_err(not_ready("local audio"))?,
    ))
}

/// The lab's speech: the robot's speech topics (`speech: ros`), this terminal (`text`: prompts
/// printed, answers typed), or this computer's sound card (`audio`).
pub fn speech(lab: &LabConfig, node: &str) -> Result<Arc<dyn Speech>, DeviceError> {
    match lab.speech {
        SpeechEntry::Ros => Ok(Arc::new(
            RosSpeech::new(&SpeechTopics::default(), &link(lab, node))
                .map_err(open("ROS speech"))?,
        )),
        SpeechEntry::Text => Ok(Arc::new(ConsoleSpeech::stdin(Box::new(|text| {
            eprintln!("robot: {text}")
        })))),
        SpeechEntry::Audio => local_audio(node),
    }
}

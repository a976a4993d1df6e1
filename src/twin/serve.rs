//! `teamtree twin serve SCENARIO`: the MuJoCo twin of a scenario on the wall clock, behind the
//! real robot's ROS 2 interface (the emulator's protocol layer over [`MujocoBody`]): joint
//! states (the arm loop's and a finger-only publisher), position-mode joint commands at the
//! speed ratio with the command timeout, grippers that start uncalibrated and acknowledge by
//! sender and sequence, `/robot/state` with the e-stop cycle. `teamtree agent --robot baxter`
//! runs against it unchanged. At the end it reports where every object is against its target.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_drivers::baxter::BaxterDds;
use teamtree_drivers::emulator::{Emulator, EmulatorConfig, EmulatorStats};
use teamtree_drivers::{CameraPublisher, CameraTopics, RosLink};
use teamtree_mujoco::{CameraMode, MjCamera, MujocoTwin};

use super::body::MujocoBody;
use crate::run::{mujoco_twin_with, Scenario};

/// The topics of the twin's Kinect-like camera (kinect2_bridge's layout).
pub fn kinect_topics() -> CameraTopics {
    CameraTopics {
        color: "/kinect2/twin/image_color_rect".into(),
        depth: Some("/kinect2/twin/image_depth_rect".into()),
        info: "/kinect2/twin/camera_info".into(),
    }
}

/// How the twin serves its camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraServe {
    /// Frames per second of wall time (0: no camera).
    pub rate_hz: f64,
}

/// Where one object ended, in the table frame, against its target.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Placement {
    pub name: String,
    pub at: [f64; 3],
    pub target: [f64; 3],
    /// Horizontal distance to the target (m).
    pub error_m: f64,
}

/// What a served run did.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ServeReport {
    pub objects: Vec<Placement>,
    pub sim_s: f64,
    pub wall_s: f64,
    pub joint_commands: [u64; 2],
    pub gripper_commands: [usize; 2],
    pub out_of_limits: [u64; 2],
    /// Camera frames rendered and published.
    pub camera_frames: u64,
}

/// The world file `teamtree agent --world` reads for this scenario: the table in the base
/// frame and every object's pose and target (table frame), exactly as the twin has them.
pub fn world_file(s: &Scenario) -> String {
    let t = s.file.table;
    let mut y = format!(
        "# The workcell of {} for teamtree agent --world, written by teamtree twin serve.\nframe: table\ntable_in_base: [{}, {}, {}]\nobjects:\n",
        s.source, t[0], t[1], t[2]
    );
    for o in &s.file.objects {
        y.push_str(&format!(
            "  - {{ name: {}, at: [{}, {}, {}], target: [{}, {}, {}] }}\n",
            o.name, o.pose[0], o.pose[1], o.pose[2], o.target[0], o.target[1], o.target[2]
        ));
    }
    y
}

/// The twin of `s` with its objects where the scenario puts them.
pub fn build(s: &Scenario, camera: bool) -> Result<Arc<MujocoTwin>, String> {
    let mode = if camera {
        CameraMode::Rendered
    } else {
        CameraMode::Oracle
    };
    mujoco_twin_with(s, mode)
        .map(Arc::new)
        .map_err(|e| e.to_string())
}

/// Render and publish the camera at `rate_hz` until `stop`; the frames published.
fn camera_loop(
    cam: &MjCamera,
    publisher: &CameraPublisher,
    rate_hz: f64,
    stop: &AtomicBool,
) -> u64 {
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let mut frames = 0;
    let mut next = Instant::now();
    while !stop.load(Ordering::SeqCst) {
        match cam.render_now() {
            Ok(f) => match publisher.publish(&f) {
                Ok(()) => frames += 1,
                Err(e) => tracing::warn!("twin camera: {e}"),
            },
            Err(e) => {
                tracing::error!("twin camera stops: {e}");
                return frames;
            }
        }
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            next = now;
        }
    }
    frames
}

fn placements(s: &Scenario, twin: &MujocoTwin) -> Vec<Placement> {
    s.file
        .objects
        .iter()
        .map(|o| {
            let at = twin
                .object_point(&o.name)
                .map(|p| twin.scene().world_to_table(p))
                .unwrap_or([f64::NAN; 3]);
            let error_m = ((at[0] - o.target[0]).powi(2) + (at[1] - o.target[1]).powi(2)).sqrt();
            Placement {
                name: o.name.clone(),
                at,
                target: o.target,
                error_m,
            }
        })
        .collect()
}

/// Serve until `stop` is set or `duration` passes; then the report. `up` is called once the
/// world file is written and the robot's topics are open.
pub fn serve(
    s: &Scenario,
    dds: BaxterDds,
    duration: Option<Duration>,
    stop: &AtomicBool,
    world_out: Option<&Path>,
    camera: CameraServe,
    up: &dyn Fn(),
) -> Result<ServeReport, String> {
    let twin = build(s, camera.rate_hz > 0.0)?;
    if let Some(p) = world_out {
        std::fs::write(p, world_file(s)).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    let body = MujocoBody::new(twin.clone())?;
    let publisher = if camera.rate_hz > 0.0 {
        let cam = twin.camera("kinect").map_err(|e| e.to_string())?;
        let link = RosLink {
            domain_id: dds.domain_id,
            only_networks: dds.only_networks.clone(),
            node_name: "teamtree_twin_kinect".into(),
            security: None,
        };
        let p = CameraPublisher::new(&kinect_topics(), &link).map_err(|e| e.to_string())?;
        Some((cam, p))
    } else {
        None
    };
    let emu = Emulator::spawn_with(
        EmulatorConfig {
            dds,
            node_name: "teamtree_twin".into(),
            ..EmulatorConfig::default()
        },
        Box::new(body),
    )
    .map_err(|e| e.to_string())?;
    up();
    let t0 = Instant::now();
    let sim0 = twin.now();
    let done = AtomicBool::new(false);
    let camera_frames = std::thread::scope(|sc| {
        let cam = publisher
            .as_ref()
            .map(|(c, p)| sc.spawn(|| camera_loop(c, p, camera.rate_hz, &done)));
        while !stop.load(Ordering::SeqCst) && duration.is_none_or(|d| t0.elapsed() < d) {
            std::thread::sleep(Duration::from_millis(20));
        }
        done.store(true, Ordering::SeqCst);
        cam.and_then(|h| h.join().ok()).unwrap_or(0)
    });
    let stats: EmulatorStats = emu.stop().map_err(|e| e.to_string())?;
    Ok(ServeReport {
        objects: placements(s, &twin),
        sim_s: twin.now().saturating_sub(sim0).as_secs_f64(),
        wall_s: t0.elapsed().as_secs_f64(),
        joint_commands: [stats.limbs[0].applied, stats.limbs[1].applied],
        gripper_commands: [
            stats.grippers[0].handled.len(),
            stats.grippers[1].handled.len(),
        ],
        out_of_limits: [stats.limbs[0].out_of_limits, stats.limbs[1].out_of_limits],
        camera_frames,
    })
}

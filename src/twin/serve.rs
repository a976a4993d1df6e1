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
use teamtree_mujoco::{CameraMode, CameraSpec, MjCamera, MujocoTwin, RenderQuality, SheetSpec};

use teamtree_kinematics::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use teamtree_kinematics::FrameTree;

use super::body::MujocoBody;
use super::people::TwinPeople;
use super::ServeError;
use crate::run::{mujoco_twin_dressed, Scenario};

/// The topics of the twin's Kinect-like camera (kinect2_bridge's layout).
pub fn kinect_topics() -> CameraTopics {
    CameraTopics {
        color: "/kinect2/twin/image_color_rect".into(),
        depth: Some("/kinect2/twin/image_depth_rect".into()),
        info: "/kinect2/twin/camera_info".into(),
    }
}

/// Baxter's own cameras, served on the robot's topics (`/cameras/<name>/image`, no depth).
pub const BAXTER_CAMERAS: [&str; 3] = ["head_camera", "left_hand_camera", "right_hand_camera"];

/// How the twin serves its cameras.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraServe {
    /// Kinect frames per second of wall time (0: no camera at all).
    pub rate_hz: f64,
    /// Frames per second of each of Baxter's head and hand cameras (0: not served).
    pub baxter_rate_hz: f64,
    /// Lay the calibration board on the table (where `calibrate::rig::twin_board` says) and
    /// render anti-aliased, for `teamtree calibrate` against the served twin.
    pub calibration_board: bool,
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

/// The twin of `s` with its objects where the scenario puts them; rendered cameras (the
/// Kinect and Baxter's) when `camera`, with the calibration board on the table when `board`.
pub fn build(s: &Scenario, camera: bool, board: bool) -> Result<Arc<MujocoTwin>, ServeError> {
    let baxter: Vec<CameraSpec> = BAXTER_CAMERAS
        .iter()
        .map(|n| CameraSpec::baxter(n))
        .collect();
    let sheets = if board {
        vec![crate::calibrate::rig::board_sheet(
            &crate::calibrate::rig::twin_board(),
        )?]
    } else {
        Vec::new()
    };
    let render = if board {
        crate::calibrate::rig::CALIBRATION_RENDER
    } else {
        RenderQuality::default()
    };
    build_with(s, camera, &baxter, &sheets, render)
}

/// The twin of `s`: `extra` cameras besides the Kinect (all rendered when `camera`, else the
/// oracle and no extra cameras), `sheets` on the table, rendered at `render`.
pub fn build_with(
    s: &Scenario,
    camera: bool,
    extra: &[CameraSpec],
    sheets: &[SheetSpec],
    render: RenderQuality,
) -> Result<Arc<MujocoTwin>, ServeError> {
    let (mode, extra) = if camera {
        (CameraMode::Rendered, extra)
    } else {
        (CameraMode::Oracle, &[][..])
    };
    Ok(Arc::new(mujoco_twin_dressed(
        s, mode, extra, sheets, render,
    )?))
}

/// One served camera: what renders it, where it goes, how often.
struct Served {
    camera: Arc<MjCamera>,
    publisher: CameraPublisher,
    period: Duration,
    next: Instant,
    frames: u64,
}

/// Render and publish every camera at its rate until `stop`; the frames published.
fn camera_loop(cams: &mut [Served], stop: &AtomicBool) -> u64 {
    while !stop.load(Ordering::SeqCst) {
        let now = Instant::now();
        let Some(c) = cams.iter_mut().min_by_key(|c| c.next) else {
            return 0;
        };
        if c.next > now {
            std::thread::sleep((c.next - now).min(Duration::from_millis(20)));
            continue;
        }
        c.next = (c.next + c.period).max(now);
        match c.camera.render_now() {
            Ok(f) => match c.publisher.publish(&f) {
                Ok(()) => c.frames += 1,
                Err(e) => tracing::warn!("twin camera: {e}"),
            },
            Err(e) => {
                tracing::error!("twin camera stops: {e}");
                break;
            }
        }
    }
    cams.iter().map(|c| c.frames).sum()
}

/// The cameras twin serve publishes: the Kinect, and Baxter's own cameras when asked.
fn served_cameras(
    twin: &MujocoTwin,
    dds: &BaxterDds,
    camera: CameraServe,
) -> Result<Vec<Served>, ServeError> {
    if camera.rate_hz <= 0.0 {
        return Ok(Vec::new());
    }
    let mut list = vec![("kinect", kinect_topics(), camera.rate_hz)];
    if camera.baxter_rate_hz > 0.0 {
        list.extend(
            BAXTER_CAMERAS
                .iter()
                .map(|n| (*n, CameraTopics::baxter_hand(n), camera.baxter_rate_hz)),
        );
    }
    list.into_iter()
        .map(|(name, topics, hz)| {
            let link = RosLink {
                domain_id: dds.domain_id,
                only_networks: dds.only_networks.clone(),
                node_name: format!("teamtree_twin_{name}"),
                security: None,
            };
            Ok(Served {
                camera: twin.camera(name)?,
                publisher: CameraPublisher::new(&topics, &link)
                    .map_err(ServeError::dds(format!("the {name} camera's topics")))?,
                period: Duration::from_secs_f64(1.0 / hz),
                next: Instant::now(),
                frames: 0,
            })
        })
        .collect()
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

/// Files twin serve writes before it serves.
#[derive(Debug, Clone, Copy, Default)]
pub struct ServeFiles<'a> {
    /// The world file for `teamtree agent --world`.
    pub world: Option<&'a Path>,
    /// A frames file as `teamtree calibrate` writes it: `table` in `base`, and the Kinect's
    /// optical frame in `table` (the twin's exact calibration), for `lab.yaml`.
    pub frames: Option<&'a Path>,
    /// A lab file naming the frames file (needs `frames`), the Kinect, the objects' colours
    /// and the people.
    pub lab: Option<&'a Path>,
}

/// The lab file of the served twin: `frames` is the path it names for the frames file.
pub fn lab_file(s: &Scenario, dds: &BaxterDds, frames: &Path, camera: CameraServe) -> String {
    let nets: Vec<String> = dds.only_networks.iter().map(|a| a.to_string()).collect();
    let mut y = format!(
        "# The lab of the MuJoCo twin of {}, written by teamtree twin serve.\n# The twin shares its cores with renderers: its joint states may pause past the real\n# robot's 100 ms.\nrobot: {{ kind: baxter, domain: {}, only_network: [{}], joint_state_timeout_ms: 300 }}\nframes: {}\n",
        s.source,
        dds.domain_id,
        nets.join(", "),
        frames.display()
    );
    if camera.rate_hz > 0.0 {
        let t = kinect_topics();
        y.push_str(&format!(
            "cameras:\n  - {{ name: kinect, color: {}, depth: {}, info: {}, frame: kinect_rgb_optical_frame }}\n",
            t.color,
            t.depth.as_deref().unwrap_or_default(),
            t.info
        ));
        if camera.baxter_rate_hz > 0.0 {
            for side in ["left", "right"] {
                let name = format!("{side}_hand_camera");
                let t = CameraTopics::baxter_hand(&name);
                y.push_str(&format!(
                    "  - {{ name: {name}, color: {}, info: {}, mount: {side}_gripper }}\n",
                    t.color, t.info
                ));
            }
        }
    }
    if camera.calibration_board {
        y.push_str(&crate::calibrate::rig::twin_board().to_yaml());
    }
    y.push_str("objects:\n");
    for o in &s.file.objects {
        let rgb = crate::run::parse_color(&o.color)
            .map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8));
        match rgb {
            Some([r, g, b, _]) => y.push_str(&format!(
                "  - {{ name: {}, color: [{r}, {g}, {b}] }}\n",
                o.name
            )),
            None => y.push_str(&format!("  - {{ name: {} }}\n", o.name)),
        }
    }
    let people: Vec<&str> = s
        .file
        .agents
        .humans
        .iter()
        .map(|h| h.name.as_str())
        .collect();
    y.push_str(&format!("people: [{}]\nspeech: ros\n", people.join(", ")));
    y
}

/// The twin's calibration: the table in the base frame, the Kinect (when rendered) in the table.
pub fn frames_of(twin: &MujocoTwin) -> Result<FrameTree, ServeError> {
    let t = twin.scene().table;
    let mut f = FrameTree::new("base");
    let table = Isometry3::from_parts(
        Translation3::new(t.top_center[0], t.top_center[1], t.top_center[2]),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), t.yaw),
    );
    f.set("table", "base", table)?;
    if let Ok(cam) = twin.camera("kinect") {
        use teamtree_hal::Camera;
        f.set(&cam.frame_id(), "table", cam.table_from_camera(&t))?;
    }
    Ok(f)
}

/// Serve until `stop` is set or `duration` passes; then the report. `up` is called once the
/// files are written and the robot's topics are open.
pub fn serve(
    s: &Scenario,
    dds: BaxterDds,
    duration: Option<Duration>,
    stop: &AtomicBool,
    files: ServeFiles<'_>,
    camera: CameraServe,
    up: &dyn Fn(),
) -> Result<ServeReport, ServeError> {
    let twin = build(s, camera.rate_hz > 0.0, camera.calibration_board)?;
    if let Some(p) = files.world {
        std::fs::write(p, world_file(s)).map_err(ServeError::write(p))?;
    }
    if let Some(p) = files.frames {
        frames_of(&twin)?.save(
            p,
            &[format!(
                "The calibration of the MuJoCo twin of {}, written by teamtree twin serve.",
                s.source
            )],
        )?;
    }
    let mut people = TwinPeople::new(s, &dds, s.file.seed)?;
    if let Some(p) = files.lab {
        let frames = files.frames.ok_or(ServeError::Options(
            "a lab file needs the frames file it names (--frames-out)",
        ))?;
        // The lab file names the frames file relative to itself.
        let rel = match (p.parent(), frames.parent()) {
            (Some(a), Some(b)) if a == b => frames
                .file_name()
                .map(Path::new)
                .unwrap_or(frames)
                .to_path_buf(),
            _ => std::path::absolute(frames).map_err(ServeError::write(frames))?,
        };
        std::fs::write(p, lab_file(s, &dds, &rel, camera)).map_err(ServeError::write(p))?;
    }
    let body = MujocoBody::new(twin.clone())?;
    let mut cams = served_cameras(&twin, &dds, camera)?;
    let emu = Emulator::spawn_with(
        EmulatorConfig {
            dds,
            node_name: "teamtree_twin".into(),
            ..EmulatorConfig::default()
        },
        Box::new(body),
    )
    .map_err(ServeError::dds("the robot's topics"))?;
    up();
    let t0 = Instant::now();
    let sim0 = twin.now();
    let done = AtomicBool::new(false);
    let camera_frames = std::thread::scope(|sc| {
        let cam = (!cams.is_empty()).then(|| sc.spawn(|| camera_loop(&mut cams, &done)));
        let mut acted = Ok(());
        while !stop.load(Ordering::SeqCst) && duration.is_none_or(|d| t0.elapsed() < d) {
            std::thread::sleep(Duration::from_millis(20));
            if let Some(p) = people.as_mut() {
                acted = p.step(twin.as_ref());
                if acted.is_err() {
                    break;
                }
            }
        }
        done.store(true, Ordering::SeqCst);
        (cam.and_then(|h| h.join().ok()).unwrap_or(0), acted)
    });
    let (camera_frames, acted) = camera_frames;
    let stats: EmulatorStats = emu.stop().map_err(ServeError::dds("the robot's topics"))?;
    acted?;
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

//! The devices a calibration runs on: the in-process MuJoCo twin of a scenario (with a board
//! lying on its table, physics stepped on its own thread) or a real lab from `lab.yaml` (the
//! Baxter driver and the cameras over ROS 2). Both give HAL arms, cameras and the clock they
//! keep; the procedures in `teamtree_calibration` see no difference.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use teamtree_hal::{Arm, Camera, Clock, Side, WallClock};
use teamtree_kinematics::nalgebra::{Isometry3, Vector3};
use teamtree_kinematics::FrameTree;
use teamtree_mujoco::{CameraSpec, MujocoTwin, RenderQuality, SheetSpec};
use teamtree_perception::BoardSpec;

use super::CalibrateError;
use crate::lab::{BoardEntry, LabConfig};
use crate::run::Scenario;

/// Where the twin's board lies when the lab file does not say: the far half of the table
/// (toward the Kinect), turned so its long side runs across, clear of the scenarios' objects.
pub fn twin_board() -> BoardEntry {
    BoardEntry {
        spec: BoardSpec::default(),
        at: [0.2, 0.0],
        yaw_deg: 90.0,
    }
}

/// How the twin renders for a calibration: anti-aliased (as a lens blurs an edge over its
/// pixels; an aliased edge moves a corner by up to a pixel), no shadows (an arm's shadow on
/// the board hides markers).
pub const CALIBRATION_RENDER: RenderQuality = RenderQuality {
    shadow_size: 0,
    offscreen_samples: 4,
};

/// The in-process twin's physics runs at most this many times the wall clock: free-running, it
/// got so far ahead between two looks of a procedure thread that a touch pressed on for
/// hundreds of simulated milliseconds before it was seen and the fingers slid (10-30 mm).
pub const TWIN_SPEEDUP: f64 = 2.0;

/// The board's pixels a metre in the twin's texture (0.5 mm a pixel).
const BOARD_PX_PER_M: f64 = 2000.0;

/// The sheet that puts `board` on the twin's table.
pub fn board_sheet(board: &BoardEntry) -> Result<SheetSpec, teamtree_perception::PerceptionError> {
    let (width, height, gray) = board.spec.image(BOARD_PX_PER_M)?;
    Ok(SheetSpec {
        name: "calibration_board".into(),
        position: [board.at[0], board.at[1], 0.0],
        yaw: board.yaw_deg.to_radians(),
        size: board.spec.size(),
        width,
        height,
        gray,
    })
}

/// A camera of the rig and how it is calibrated.
pub struct RigCamera {
    pub device: Arc<dyn Camera>,
    /// The frame its calibration is stored as.
    pub frame: String,
    /// The arm link it is fixed to (a hand camera), or none (fixed in the room).
    pub mount: Option<String>,
}

/// What keeps the twin's physics going; stops it when dropped.
struct Stepper {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Drop for Stepper {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The devices, the frames as they stand, and where results go.
pub struct Rig {
    pub clock: Arc<dyn Clock>,
    pub arms: BTreeMap<Side, Arc<dyn Arm>>,
    pub cameras: BTreeMap<String, RigCamera>,
    pub board: BoardEntry,
    /// The current calibration (may hold only the root).
    pub frames: FrameTree,
    pub frames_path: PathBuf,
    pub table_frame: String,
    /// The twin's true frames (the twin only), to report the calibration's error against.
    pub truth: Option<FrameTree>,
    /// The twin itself (the twin only).
    pub twin: Option<Arc<MujocoTwin>>,
    /// The lab file (the lab only): its speech is opened when a calibration talks to people.
    pub lab: Option<LabConfig>,
    _stepper: Option<Stepper>,
    _robot: Option<Box<dyn std::any::Any>>,
}

impl Rig {
    /// The in-process twin of `scenario` with the board on its table, the Kinect and Baxter's
    /// hand cameras rendered (anti-aliased, as a lens blurs), physics stepped on its own thread
    /// at up to [`TWIN_SPEEDUP`] times the wall clock.
    pub fn twin(scenario: &Path, frames_path: &Path) -> Result<Rig, CalibrateError> {
        let s = Scenario::load(scenario)?;
        let board = twin_board();
        let extra: Vec<CameraSpec> = crate::twin::BAXTER_CAMERAS
            .iter()
            .filter(|n| n.contains("hand"))
            .map(|n| CameraSpec::baxter(n))
            .collect();
        let twin = crate::twin::build_with(
            &s,
            true,
            &extra,
            &[board_sheet(&board)?],
            CALIBRATION_RENDER,
        )?;
        let truth = crate::twin::frames_of(&twin)?;
        let mut cameras = BTreeMap::new();
        for c in &twin.scene().cameras {
            let device = twin.camera(&c.name)?;
            cameras.insert(
                c.name.clone(),
                RigCamera {
                    frame: device.frame_id(),
                    mount: c
                        .mount
                        .as_ref()
                        .map(|_| side_of(&c.name).chain().to_string()),
                    device,
                },
            );
        }
        let mut arms: BTreeMap<Side, Arc<dyn Arm>> = BTreeMap::new();
        for side in [Side::Left, Side::Right] {
            arms.insert(side, twin.arm(side.as_str())?);
        }
        let stop = Arc::new(AtomicBool::new(false));
        let (t, st) = (twin.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("twin-physics".into())
            .spawn(move || {
                let (wall0, sim0) = (std::time::Instant::now(), t.now());
                while !st.load(Ordering::Relaxed) {
                    let ahead = t.now().saturating_sub(sim0).as_secs_f64()
                        - wall0.elapsed().as_secs_f64() * TWIN_SPEEDUP;
                    if ahead > 0.0 {
                        std::thread::sleep(Duration::from_secs_f64(ahead.min(0.01)));
                    } else {
                        t.advance(Duration::from_millis(2));
                    }
                }
            })
            .map_err(CalibrateError::Thread)?;
        let frames = if frames_path.exists() {
            FrameTree::load(frames_path)?
        } else {
            FrameTree::new("base")
        };
        Ok(Rig {
            clock: Arc::new(twin.clock()),
            arms,
            cameras,
            board,
            frames,
            frames_path: frames_path.to_path_buf(),
            table_frame: "table".into(),
            truth: Some(truth),
            twin: Some(twin),
            lab: None,
            _stepper: Some(Stepper {
                stop,
                thread: Some(thread),
            }),
            _robot: None,
        })
    }

    /// The lab's robot and cameras.
    pub fn lab(lab: &LabConfig, frames_override: Option<&Path>) -> Result<Rig, CalibrateError> {
        let board = lab.board.clone().ok_or_else(|| {
            CalibrateError::Rig(format!(
                "{} has no `board:` (the calibration board and where it lies on the table)",
                lab.path.display()
            ))
        })?;
        let frames_path = match (frames_override, &lab.frames) {
            (Some(p), _) => p.to_path_buf(),
            (None, Some(p)) => p.clone(),
            (None, None) => {
                return Err(CalibrateError::Rig(format!(
                "{} names no `frames:` file to write the calibration to; add one or give --frames",
                lab.path.display()
            )))
            }
        };
        let frames = if frames_path.exists() {
            FrameTree::load(&frames_path)?
        } else {
            FrameTree::new("base")
        };
        let (robot, arms) = crate::lab::devices::robot_arms(lab, "teamtree_calibrate")?;
        let mut cameras = BTreeMap::new();
        for c in &lab.cameras {
            let link = crate::lab::devices::link(lab, &format!("teamtree_calibrate_{}", c.name));
            let device: Arc<dyn Camera> = Arc::new(crate::lab::devices::camera(c, &link)?);
            cameras.insert(
                c.name.clone(),
                RigCamera {
                    device,
                    frame: c.frame(),
                    mount: c.mount.clone(),
                },
            );
        }
        Ok(Rig {
            clock: Arc::new(WallClock::new()),
            arms,
            cameras,
            board,
            frames,
            frames_path,
            table_frame: lab.table_frame.clone(),
            truth: None,
            twin: None,
            lab: Some(lab.clone()),
            _stepper: None,
            _robot: Some(Box::new(robot)),
        })
    }

    pub fn camera(&self, name: &str) -> Result<&RigCamera, CalibrateError> {
        self.cameras.get(name).ok_or_else(|| {
            CalibrateError::Rig(format!(
                "no camera '{name}' (the rig has: {})",
                self.cameras.keys().cloned().collect::<Vec<_>>().join(", ")
            ))
        })
    }

    pub fn arm(&self, side: Side) -> Result<Arc<dyn Arm>, CalibrateError> {
        self.arms
            .get(&side)
            .cloned()
            .ok_or_else(|| CalibrateError::Rig(format!("the rig has no {side} arm")))
    }

    /// The table frame in the base as the frames file has it, or `guess`.
    pub fn table_in_base(
        &self,
        guess: Option<Isometry3<f64>>,
    ) -> Result<Isometry3<f64>, CalibrateError> {
        if self.frames.contains(&self.table_frame) && self.frames.root() == "base" {
            return self
                .frames
                .transform(&self.table_frame, "base")
                .map_err(CalibrateError::from);
        }
        guess.ok_or_else(|| {
            CalibrateError::Rig(format!(
                "{} has no '{}' frame; calibrate the table first (teamtree calibrate table --touch) or give --table-guess",
                self.frames_path.display(),
                self.table_frame
            ))
        })
    }

    /// The board frame in the table frame.
    pub fn board_in_table(&self) -> Isometry3<f64> {
        Isometry3::new(
            Vector3::new(self.board.at[0], self.board.at[1], 0.0),
            Vector3::z() * self.board.yaw_deg.to_radians(),
        )
    }
}

/// The arm a Baxter camera rides on, by its name (`left_hand_camera` -> left).
fn side_of(camera: &str) -> Side {
    if camera.starts_with("right") {
        Side::Right
    } else {
        Side::Left
    }
}

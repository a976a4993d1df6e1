//! The live calibrations on a [`Rig`]: each collects its observations with
//! `teamtree_calibration`, solves them with the same solver `teamtree calibrate` uses on files,
//! and reports what it found (on the twin, also against the twin's true frames).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use teamtree_calibration::fixed_camera::{observe_fixed_camera, PlacedBoard, Sampling};
use teamtree_calibration::hand_eye::{collect_views, plan_views, HandEyePlan};
use teamtree_calibration::touch::{touch_table, TouchPlan};
use teamtree_calibration::ArmMover;
use teamtree_hal::{Camera, Side};
use teamtree_kinematics::calibrate::{calibrate_camera, calibrate_table, Calibration};
use teamtree_kinematics::nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};
use teamtree_kinematics::{ArmKinematics, FrameTree};
use teamtree_perception::{intrinsics_from_board, BoardDetector, IntrinsicsFit};

use super::rig::Rig;
use super::CalibrateError;

/// Where the intrinsics come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum IntrinsicsSource {
    /// The camera's CameraInfo (the driver's factory calibration).
    CameraInfo,
    /// calibrateCamera on the board views taken (focal length only for a fixed camera).
    Board,
}

/// One live calibration's outcome.
pub struct LiveResult {
    pub calibration: Calibration,
    /// What it measured, for people.
    pub lines: Vec<String>,
    /// Error against the twin's truth: metres, degrees (the twin only).
    pub error: Option<(f64, f64)>,
    pub wall_s: f64,
    /// The observation file the run produced (YAML), to keep or solve again offline.
    pub observations_yaml: String,
}

pub(crate) fn kinematics(side: Side) -> Result<ArmKinematics, CalibrateError> {
    ArmKinematics::from_model(&teamtree_urdf::baxter(), side.chain()).map_err(
        CalibrateError::frames(format!("Baxter URDF, chain {}", side.chain())),
    )
}

fn error_of(got: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
    (
        (got.translation.vector - truth.translation.vector).norm(),
        got.rotation.angle_to(&truth.rotation).to_degrees(),
    )
}

fn yaml<T: serde::Serialize>(v: &T) -> Result<String, CalibrateError> {
    Ok(serde_saphyr::to_string(v)?)
}

/// The table by touching it with `side`'s fingertips at the marks around `guess`.
pub fn touch(rig: &Rig, side: Side, guess: Isometry3<f64>) -> Result<LiveResult, CalibrateError> {
    let started = Instant::now();
    let arm = rig.arm(side)?;
    let kin = kinematics(side)?;
    let mover = ArmMover::new(arm.as_ref(), &kin, rig.clock.as_ref());
    let plan = TouchPlan::around(guess, teamtree_executor::shoulder_of(side));
    let result = touch_table(&mover, &plan, &rig.table_frame, "base", |i, t| {
        eprintln!(
            "touch {}: mark [{:.2}, {:.2}] at [{:.4}, {:.4}, {:.4}] ({:+.1} mm from the guess)",
            i + 1,
            t.mark[0],
            t.mark[1],
            t.point[0],
            t.point[1],
            t.point[2],
            t.below_guess * 1e3
        )
    })?;
    let observations_yaml = yaml(&result.observations)?;
    let calibration = calibrate_table(result.observations)?;
    let error = rig
        .truth
        .as_ref()
        .and_then(|t| t.transform(&rig.table_frame, "base").ok())
        .map(|truth| error_of(&calibration.pose, &truth));
    Ok(LiveResult {
        lines: vec![format!(
            "touched {} marks with the {side} arm",
            result.touches.len()
        )],
        calibration,
        error,
        wall_s: started.elapsed().as_secs_f64(),
        observations_yaml,
    })
}

/// The table from points a person guides `side`'s fingertips to and says "here" (the lab's
/// speech), `points` of them.
pub fn guided(rig: &Rig, side: Side, points: usize) -> Result<LiveResult, CalibrateError> {
    let started = Instant::now();
    let lab = rig.lab.as_ref().ok_or_else(|| {
        CalibrateError::Rig(
            "the twin has no hands to guide its arm: use --touch (the arm finds the table itself)"
                .into(),
        )
    })?;
    let speech = crate::lab::devices::speech(lab, "teamtree_calibrate_speech")?;
    let arm = rig.arm(side)?;
    let kin = kinematics(side)?;
    let mover = ArmMover::new(arm.as_ref(), &kin, rig.clock.as_ref());
    let observations = teamtree_calibration::guided::guided_table(
        &mover,
        speech.as_ref(),
        &teamtree_calibration::guided::GuidedPlan::new(points),
        &rig.table_frame,
        "base",
        |i, p| eprintln!("point {}: [{:.4}, {:.4}, {:.4}]", i + 1, p[0], p[1], p[2]),
    )?;
    let observations_yaml = yaml(&observations)?;
    let calibration = calibrate_table(observations)?;
    Ok(LiveResult {
        lines: vec![format!("{points} points shown on the {side} arm")],
        calibration,
        error: None,
        wall_s: started.elapsed().as_secs_f64(),
        observations_yaml,
    })
}

/// A fixed camera from the board on the table, over `frames` live frames.
pub fn fixed_camera(
    rig: &Rig,
    camera: &str,
    frames: usize,
    intrinsics: IntrinsicsSource,
) -> Result<LiveResult, CalibrateError> {
    let started = Instant::now();
    let cam = rig.camera(camera)?;
    if let Some(m) = &cam.mount {
        return Err(CalibrateError::Rig(format!(
            "camera '{camera}' rides on {m}: calibrate it hand-eye with --arm"
        )));
    }
    let detector = BoardDetector::new(rig.board.spec)?;
    let placed = PlacedBoard {
        pose: rig.board_in_table(),
        parent: rig.table_frame.clone(),
    };
    let sampling = Sampling {
        frames,
        ..Sampling::default()
    };
    let mut views = observe_fixed_camera(
        cam.device.as_ref(),
        &detector,
        &placed,
        &cam.frame,
        &sampling,
        |_| {},
    )?;
    let mut lines = vec![format!(
        "board found in {} of {} frames; markers seen (id: frames) {}; {} corners",
        views.frames_used,
        views.frames_taken,
        views
            .seen
            .iter()
            .map(|(id, n)| format!("{id}:{n}"))
            .collect::<Vec<_>>()
            .join(" "),
        views.observations.markers.as_ref().map_or(0, Vec::len)
    )];
    let k = views.camera_info;
    lines.push(format!(
        "CameraInfo: {}x{} fx {:.2} fy {:.2} cx {:.2} cy {:.2}",
        k.width, k.height, k.fx, k.fy, k.cx, k.cy
    ));
    if intrinsics == IntrinsicsSource::Board {
        let (b, line) = board_intrinsics(&views.views, &k, IntrinsicsFit::FocalOnly)?;
        lines.push(line);
        views.observations.intrinsics = b;
    }
    let observations_yaml = yaml(&views.observations)?;
    let calibration = calibrate_camera(views.observations, &format!("live frames of {camera}"))?;
    if let Some(rms) = calibration.reprojection_px {
        if rms > SUSPECT_RMS_PX && intrinsics == IntrinsicsSource::CameraInfo {
            lines.push(format!(
                "reprojection rms {rms:.2} px is high for a printed board: the CameraInfo may be wrong (try --intrinsics board), or the board not flat or not where lab.yaml says"
            ));
        }
    }
    let error = rig
        .truth
        .as_ref()
        .and_then(|t| t.transform(&cam.frame, &rig.table_frame).ok())
        .map(|truth| error_of(&calibration.pose, &truth));
    Ok(LiveResult {
        calibration,
        lines,
        error,
        wall_s: started.elapsed().as_secs_f64(),
        observations_yaml,
    })
}

/// Intrinsics from the board views in place of CameraInfo `k`, with a report line.
fn board_intrinsics(
    views: &[teamtree_perception::BoardView],
    k: &teamtree_hal::CameraIntrinsics,
    fit: IntrinsicsFit,
) -> Result<(teamtree_kinematics::calibrate::Intrinsics, String), CalibrateError> {
    let (b, rms) = intrinsics_from_board(views, k.width, k.height, fit)?;
    let line = format!(
        "intrinsics from the board ({fit:?}): fx {:.2} fy {:.2} cx {:.2} cy {:.2} (CameraInfo fx {:.2}), rms {rms:.3} px",
        b.fx, b.fy, b.cx, b.cy, k.fx
    );
    Ok((teamtree_calibration::fixed_camera::intrinsics_of(&b), line))
}

/// A board PnP leaving more than this (pixels RMS) suggests wrong intrinsics.
const SUSPECT_RMS_PX: f64 = 1.0;

/// The camera's optical pose in the tip link as the URDF has it (`<side>_hand_camera` and
/// `<side>_gripper` both fixed to `<side>_hand`).
fn urdf_camera_in_tip(camera: &str, side: Side) -> Result<Isometry3<f64>, CalibrateError> {
    let model = teamtree_urdf::baxter();
    let tip = kinematics(side)?;
    let cam = ArmKinematics::from_model(&model, camera).map_err(CalibrateError::frames(
        format!("Baxter URDF has no chain to '{camera}'"),
    ))?;
    let q = tip.mid_limits();
    let a = tip.fk(&q)?;
    let b = cam.fk(&q[..cam.dof().min(q.len())])?;
    Ok(a.inverse() * b)
}

/// A camera on `side`'s arm, hand-eye from planned views of the board.
pub fn hand_camera(
    rig: &Rig,
    camera: &str,
    side: Side,
    intrinsics: IntrinsicsSource,
) -> Result<LiveResult, CalibrateError> {
    let started = Instant::now();
    let cam = rig.camera(camera)?;
    let arm = rig.arm(side)?;
    let kin = kinematics(side)?;
    let mover = ArmMover::new(arm.as_ref(), &kin, rig.clock.as_ref());
    let board_in_base = rig.table_in_base(None)? * rig.board_in_table();
    let nominal = urdf_camera_in_tip(camera, side)?;
    let plan = HandEyePlan::new(board_in_base, nominal);
    // The intrinsics of a frame (a camera on ROS has them once its CameraInfo arrived).
    let k = cam.device.next_frame(Duration::from_secs(10))?.intrinsics;
    let (planned, conditioning) = plan_views(&mover, &plan, &rig.board.spec, &k)?;
    eprintln!(
        "planned {} views (rotation spread {:.2}, largest turn {:.0} deg)",
        planned.len(),
        conditioning.ratio,
        conditioning.max_angle_deg
    );
    let detector = BoardDetector::new(rig.board.spec)?;
    let mut views = collect_views(
        &mover,
        cam.device.as_ref(),
        &detector,
        &planned,
        &cam.frame,
        Duration::from_millis(700),
        |i, n| eprintln!("view {i}/{n}"),
    )?;
    let mut lines = vec![format!(
        "{} of {} views show the board; {} corners common to all; rotation spread {:.2} (1 = even, 0 = one axis), largest turn {:.0} deg",
        views.kept, views.taken, views.corners, views.conditioning.ratio, views.conditioning.max_angle_deg
    )];
    if intrinsics == IntrinsicsSource::Board {
        let (b, line) = board_intrinsics(&views.views, &k, IntrinsicsFit::Pinhole)?;
        lines.push(line);
        views.observations.intrinsics = b;
    }
    let observations_yaml = yaml(&views.observations)?;
    let calibration = calibrate_camera(views.observations, &format!("live views of {camera}"))?;
    let error = match &rig.twin {
        Some(twin) => {
            let c = twin.camera(camera)?;
            let (o, r) = c.optical_pose();
            let world_camera = Isometry3::from_parts(
                Translation3::new(o[0], o[1], o[2]),
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
            );
            let tip = mover.tip()?;
            Some(error_of(&calibration.pose, &(tip.inverse() * world_camera)))
        }
        None => None,
    };
    Ok(LiveResult {
        calibration,
        lines,
        error,
        wall_s: started.elapsed().as_secs_f64(),
        observations_yaml,
    })
}

/// Where a calibration goes: the rig's frames file, or for a camera on the arm a file of its
/// own rooted at the link it rides on (`frames.left_gripper.yaml` beside `frames.yaml`).
pub fn frames_file_for(rig: &Rig, c: &Calibration) -> PathBuf {
    if c.parent == "base" || rig.frames.contains(&c.parent) {
        return rig.frames_path.clone();
    }
    mounted_frames_file(rig, &c.parent)
}

/// The frames file of the cameras riding on `mount`: `frames.<mount>.yaml` beside the rig's.
pub fn mounted_frames_file(rig: &Rig, mount: &str) -> PathBuf {
    let stem = rig
        .frames_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frames".into());
    rig.frames_path
        .with_file_name(format!("{stem}.{mount}.yaml"))
}

/// Write `c` into its frames file (see [`frames_file_for`]), with the report as comments; the
/// rig's frames then hold it too.
pub fn write(rig: &mut Rig, c: &Calibration, source: &str) -> Result<PathBuf, CalibrateError> {
    let path = frames_file_for(rig, c);
    let base = (path == rig.frames_path).then(|| rig.frames.clone());
    let tree = save_calibration(&path, base, c, source)?;
    if path == rig.frames_path {
        rig.frames = tree;
    }
    Ok(path)
}

/// Put `c` into the frames of `base` (or of the file at `path`, or a new tree rooted at its
/// parent) and save them to `path`, dated, with `c`'s report as comments; the tree written.
pub fn save_calibration(
    path: &Path,
    base: Option<FrameTree>,
    c: &Calibration,
    source: &str,
) -> Result<FrameTree, CalibrateError> {
    let mut tree = match base {
        Some(t) => t,
        None if path.exists() => FrameTree::load(path)?,
        None => FrameTree::new(&c.parent),
    };
    if !tree.contains(&c.parent) {
        return Err(CalibrateError::Rig(format!(
            "{} has no frame '{}' to hang '{}' from (its root is '{}'); calibrate '{}' first or write to another file with --frames",
            path.display(),
            c.parent,
            c.frame,
            tree.root(),
            c.parent
        )));
    }
    c.apply(&mut tree, super::unix_now())?;
    let mut header = vec![format!(
        "'{}' calibrated from {source} by teamtree calibrate",
        c.frame
    )];
    header.extend(c.report.iter().cloned());
    tree.save(path, &header)?;
    Ok(tree)
}

/// Keep the observations a live run produced next to its frames file.
pub fn keep_observations(path: &Path, yaml: &str) -> Result<(), CalibrateError> {
    std::fs::write(path, yaml).map_err(|source| CalibrateError::Write {
        path: path.to_path_buf(),
        source,
    })
}

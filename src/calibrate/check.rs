//! `teamtree calibrate check`: the board's corners and the table drawn where the calibration
//! says they are, over a live frame (PNG), with the reprojection error of the corners seen. A
//! calibration the frames no longer agree with (the camera was bumped or moved) is stale. Fixed
//! cameras and hand cameras (through the arm's forward kinematics now).

use std::path::Path;
use std::time::Duration;

use teamtree_calibration::ArmMover;
use teamtree_hal::{Camera, Side};
use teamtree_kinematics::nalgebra::{Isometry3, Point3};
use teamtree_kinematics::FrameTree;
use teamtree_perception::overlay::{overlay_png, Overlay};
use teamtree_perception::BoardDetector;

use super::rig::Rig;
use super::CalibrateError;

/// Reprojection error above which a calibration is called stale (pixels, RMS).
pub const STALE_PX: f64 = 2.0;

/// What the check found.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CheckReport {
    pub camera: String,
    pub corners: usize,
    pub rms_px: f64,
    pub max_px: f64,
    pub stale: bool,
    /// When the camera was calibrated, as its frames file says.
    pub calibrated: Option<String>,
}

const GREEN: [u8; 3] = [40, 220, 40];
const RED: [u8; 3] = [230, 30, 30];
const BLUE: [u8; 3] = [40, 120, 255];

/// Where the calibration puts `camera` in the table frame now (for a hand camera: the table's
/// calibration, the arm's forward kinematics and the camera's in its mount link), and when it was
/// calibrated.
fn camera_in_table(
    rig: &Rig,
    camera: &str,
) -> Result<(Isometry3<f64>, Option<String>), CalibrateError> {
    let cam = rig.camera(camera)?;
    let missing = |path: &Path, parent: &str| {
        CalibrateError::frames(format!(
            "{}: no calibration of '{}' in '{parent}' to check",
            path.display(),
            cam.frame
        ))
    };
    let Some(mount) = &cam.mount else {
        let pose = rig
            .frames
            .transform(&cam.frame, &rig.table_frame)
            .map_err(missing(&rig.frames_path, &rig.table_frame))?;
        return Ok((
            pose,
            rig.frames.calibration(&cam.frame).map(|c| c.date.clone()),
        ));
    };
    let side = Side::BOTH
        .into_iter()
        .find(|s| s.chain() == mount)
        .ok_or_else(|| {
            CalibrateError::Rig(format!(
                "camera '{camera}' rides on '{mount}', which is no arm's tip"
            ))
        })?;
    let path = super::live::mounted_frames_file(rig, mount);
    let tree = FrameTree::load(&path).map_err(missing(&path, mount))?;
    let in_mount = tree
        .transform(&cam.frame, mount)
        .map_err(missing(&path, mount))?;
    let kin = super::live::kinematics(side)?;
    let arm = rig.arm(side)?;
    let tip = ArmMover::new(arm.as_ref(), &kin, rig.clock.as_ref()).tip()?;
    let table = rig.table_in_base(None)?;
    Ok((
        table.inverse() * tip * in_mount,
        tree.calibration(&cam.frame).map(|c| c.date.clone()),
    ))
}

/// Check `camera` against the board on the table; draw to `png`. A hand camera is checked
/// where the arm is now (put it where the camera sees the board). The table's outline is drawn
/// when `table_size` (x, y extent, metres, centred on the table frame) is known, else its axes.
pub fn check(
    rig: &Rig,
    camera: &str,
    png: &Path,
    table_size: Option<[f64; 2]>,
) -> Result<CheckReport, CalibrateError> {
    let cam = rig.camera(camera)?;
    let (table_from_camera, calibrated) = camera_in_table(rig, camera)?;
    let frame = cam.device.next_frame(Duration::from_secs(5))?;
    let k = frame.intrinsics;
    let camera_from_table = table_from_camera.inverse();
    let project = |p_table: Point3<f64>| -> Option<[f64; 2]> {
        let c = camera_from_table * p_table;
        k.project([c.x, c.y, c.z]).map(|(u, v)| [u, v])
    };
    let board = rig.board_in_table();
    let detector = BoardDetector::new(rig.board.spec)?;
    let view = detector.detect(&frame, 1)?;
    let mut overlay = Overlay::default();
    let mut residuals = Vec::new();
    for (p, seen) in view.points.iter().zip(&view.pixels) {
        if let Some(want) = project(board * Point3::from(*p)) {
            residuals.push(((want[0] - seen[0]).powi(2) + (want[1] - seen[1]).powi(2)).sqrt());
            overlay.points.push((want, GREEN));
            overlay.points.push((*seen, RED));
        }
    }
    let [w, h] = rig.board.spec.size();
    overlay
        .lines
        .push((outline(&board, w, h, &project), true, GREEN));
    match table_size {
        Some([tw, th]) => overlay.lines.push((
            outline(&Isometry3::identity(), tw, th, &project),
            true,
            BLUE,
        )),
        None => {
            for (axis, colour) in [
                ([0.1, 0.0, 0.0], RED),
                ([0.0, 0.1, 0.0], GREEN),
                ([0.0, 0.0, 0.1], BLUE),
            ] {
                let ends: Vec<[f64; 2]> = [Point3::origin(), Point3::from(axis)]
                    .into_iter()
                    .filter_map(&project)
                    .collect();
                overlay.lines.push((ends, false, colour));
            }
        }
    }
    let n = residuals.len();
    let rms = (residuals.iter().map(|r| r * r).sum::<f64>() / n.max(1) as f64).sqrt();
    let max = residuals.iter().fold(0.0f64, |m, r| m.max(*r));
    let stale = rms > STALE_PX;
    overlay.text.push(format!(
        "{camera}: {n} corners, rms {rms:.2} px, max {max:.2} px{}",
        if stale { "  STALE" } else { "" }
    ));
    overlay
        .text
        .push("green: calibration says, red: seen".into());
    let bytes = overlay_png(&frame, &overlay)?;
    std::fs::write(png, bytes).map_err(|source| CalibrateError::Write {
        path: png.to_path_buf(),
        source,
    })?;
    Ok(CheckReport {
        camera: camera.to_string(),
        corners: n,
        rms_px: rms,
        max_px: max,
        stale,
        calibrated,
    })
}

/// The corners of a `w` x `h` rectangle centred on `frame`'s origin in its x-y plane, projected.
fn outline(
    frame: &Isometry3<f64>,
    w: f64,
    h: f64,
    project: &dyn Fn(Point3<f64>) -> Option<[f64; 2]>,
) -> Vec<[f64; 2]> {
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .into_iter()
        .filter_map(|(sx, sy)| project(frame * Point3::new(sx * w / 2.0, sy * h / 2.0, 0.0)))
        .collect()
}

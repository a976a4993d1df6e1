//! `teamtree calibrate`: the table and camera frames into a frames.yaml, from observation files
//! or from observations the tools collect themselves on the twin or the lab's robot
//! ([`teamtree::calibrate`]); `calibrate check` reprojects a calibration on a live frame;
//! `calibrate board` prints the board.

use std::path::{Path, PathBuf};

use teamtree_hal::Side;
use teamtree_kinematics::calibrate::{
    calibrate_camera_yaml, calibrate_table_yaml, read_text, Calibration,
};
use teamtree_kinematics::nalgebra::{Isometry3, Vector3};

use teamtree::calibrate::live::{self, IntrinsicsSource, LiveResult};
use teamtree::calibrate::Rig;
use teamtree::lab::LabConfig;

use super::CliError;

const CALIBRATE_AFTER_HELP: &str = "\
LIVE (the tools collect their own observations, through the same devices on the twin and the robot):
  teamtree calibrate table --touch --twin SCENARIO --table-guess 0.65,0,-0.17   # the in-process twin
  teamtree calibrate table --touch --lab lab.yaml                  # the lab's robot (twin serve too)
      the arm goes above 4 marks around the guessed table origin (0.2 m apart), comes down at 2 cm/s
      with the gripper pointing down until the fingertips stop on the top, and fits the plane; the
      first mark is the table origin, the second its x axis (touching finds height and tilt; where
      the origin and x axis are is where the marks are). Give the guess within ~5 cm in height.
  teamtree calibrate camera --camera kinect --lab lab.yaml         # a fixed camera: PnP on the board
  teamtree calibrate camera --camera left_hand_camera --arm left --lab lab.yaml   # hand-eye
      the board is the lab file's `board:` (4x3 ArUco 4x4_50 markers of 8 cm, 4 cm apart: print it
      with `teamtree calibrate board --out board.png`) lying where it says on the table; the hand
      camera's views are planned to keep all of it in view; needs the table calibrated first.
  teamtree calibrate check lab.yaml --camera kinect --out check.png
      draws where the calibration puts the board and the table over a live frame; reports the
      reprojection error and calls the calibration stale above 2 px.
  Results go to the lab's frames file (a camera on the arm: frames.<link>.yaml beside it) with the
  date, method, number of views and residuals; --keep-observations FILE saves what was collected
  in the observation format below, to solve again offline.

OBSERVATIONS (YAML; unknown fields are errors; lengths in metres, angles in radians unless named _deg)

teamtree calibrate table OBS.yaml --frames frames.yaml
  frame: table            # the frame to fit (default: table)
  parent: base            # the frame the points are measured in, origin at the robot base (default: base)
  points:                 # 3 or more points on the table top; the first becomes the origin,
    - [0.80, 0.10, -0.25] # the x axis points from it toward the next point at least 1 cm away
    - [1.37, 0.28, -0.26] # (put it far away, e.g. 0.6 m: the yaw error is about noise / distance)
    - [0.95, 0.40, -0.25]
  z is the plane normal on the robot base's side of the table.

teamtree calibrate camera OBS.yaml --frames frames.yaml
  frame: camera           # default: camera (x right, y down, z along the optical axis)
  parent: base            # fixed camera: the frame of the marker positions (default: base);
                          # camera on the arm: the link it is mounted on (e.g. left_hand)
  intrinsics: {fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0}   # pixels, undistorted images
  # a fixed camera: markers at known positions (4+ on one plane, or 6+ not on one plane)
  markers:
    - {id: m0, position: [0.86, 0.17, 0.04], pixel: [71.8, 57.2]}
  # or a camera on the arm (hand-eye, AX = XB): a target seen from 3+ arm poses that rotate
  # about 2+ different axes; instead of markers:
  target: [[0, 0, 0], [0.04, 0, 0], ...]   # target points in the target's own frame (4+)
  views:
    - arm_pose: {translation: [0.6, 0.1, 0.3], quaternion: [x, y, z, w]}   # or rpy: [r, p, y];
      pixels: [[u, v], ...]                # the mount link in the base, from the arm's FK;
                                           # one pixel per target point, in order
  noise: {pixel: 1.0, arm_translation: 0.001, arm_rotation_deg: 0.05}   # optional refinement weights

OUTPUT: --frames FILE (default frames.yaml) gets the calibrated frame: when FILE exists and holds
the parent, the frame is added or replaced there; when it does not exist, a new tree rooted at
the parent is written. The residuals are printed and written as comments at the top. Format:
  root: base
  frames:
    - name: table
      parent: base
      translation: [x, y, z]
      quaternion: [x, y, z, w]            # or, when written by hand, rpy: [r, p, y]
Examples with ground truth: examples/calibration/.";

/// Calibrate frames and write them to a frames.yaml: the table (a plane through touched or
/// measured points) or a camera (PnP on a board or markers, or hand-eye for a camera on the
/// arm), from an observation file or live on the twin or the lab's robot.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = CALIBRATE_AFTER_HELP)]
pub struct CalibrateArgs {
    #[command(subcommand)]
    pub target: CalibrateTarget,
}

/// Where live observations come from.
#[derive(Debug, Clone, clap::Args)]
pub struct LiveArgs {
    /// The lab's robot and cameras (lab.yaml; `teamtree twin serve --lab-out` writes one).
    #[arg(long, conflicts_with = "twin")]
    pub lab: Option<PathBuf>,
    /// The in-process MuJoCo twin of this scenario, with the board on its table.
    #[arg(long)]
    pub twin: Option<PathBuf>,
    /// Save the observations collected (the observation file format) here.
    #[arg(long)]
    pub keep_observations: Option<PathBuf>,
    /// One JSON document on standard output: frame, parent, translation_m [x, y, z],
    /// rotation_xyzw, rpy_deg, method, views, residual, reprojection_px (`null` for the
    /// table), report (the lines), written (the frames file); live runs add measured (the
    /// lines), error_mm and error_deg against the twin's truth (`null` on a robot), wall_s,
    /// kept (the observations file, if kept).
    #[arg(long)]
    pub json: bool,
}

/// A calibration as JSON (see [`LiveArgs::json`]).
fn calibration_json(c: &Calibration, written: &Path) -> serde_json::Value {
    let t = c.pose.translation.vector;
    let q = c.pose.rotation;
    let (r, p, y) = q.euler_angles();
    serde_json::json!({
        "frame": c.frame,
        "parent": c.parent,
        "translation_m": [t.x, t.y, t.z],
        "rotation_xyzw": [q.i, q.j, q.k, q.w],
        "rpy_deg": [r.to_degrees(), p.to_degrees(), y.to_degrees()],
        "method": c.method,
        "views": c.views,
        "residual": c.residual,
        "reprojection_px": c.reprojection_px,
        "report": c.report,
        "written": written.display().to_string(),
    })
}

/// What to calibrate.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum CalibrateTarget {
    /// The table frame: a plane fit to 3 or more points measured on the table top (a file), or
    /// touched live with the fingertips (--touch).
    #[command(after_help = CALIBRATE_AFTER_HELP)]
    Table {
        /// Observations YAML (see the format below); leave out with --touch.
        observations: Option<PathBuf>,
        /// Touch the table with an arm and fit the points (with --lab or --twin).
        #[arg(long, conflicts_with = "guided")]
        touch: bool,
        /// A person guides the fingertips onto 3+ marks (the first the table origin, the second
        /// on its x axis) and says "here" at each (the lab's speech: ros, or typed with text).
        #[arg(long)]
        guided: bool,
        /// How many points to show with --guided.
        #[arg(long, default_value_t = 4)]
        points: usize,
        /// The arm that touches.
        #[arg(long, default_value = "left")]
        arm: Side,
        /// Where the table origin is believed to be, x,y,z in the base (m), optionally ,yaw
        /// (deg); default: the frames file's table.
        #[arg(long, value_parser = parse_guess)]
        table_guess: Option<Isometry3<f64>>,
        #[command(flatten)]
        live: LiveArgs,
        /// The frames YAML to update or create (default: the lab's frames file; frames.yaml).
        #[arg(long)]
        frames: Option<PathBuf>,
    },
    /// Camera extrinsics: PnP from markers at known positions or the board on the table, or
    /// hand-eye for a camera on the arm.
    #[command(after_help = CALIBRATE_AFTER_HELP)]
    Camera {
        /// Observations YAML (see the format below); leave out with --camera.
        observations: Option<PathBuf>,
        /// Calibrate this camera live from the board (with --lab or --twin).
        #[arg(long)]
        camera: Option<String>,
        /// The arm a hand camera rides on (hand-eye: the arm moves through planned views).
        #[arg(long)]
        arm: Option<Side>,
        /// Intrinsics from the camera's CameraInfo, or from the board views.
        #[arg(long, value_enum, default_value = "camera-info")]
        intrinsics: IntrinsicsSource,
        /// Frames to average for a fixed camera.
        #[arg(long, default_value_t = 10)]
        views: usize,
        #[command(flatten)]
        live: LiveArgs,
        /// The frames YAML to update or create (default: the lab's frames file; frames.yaml).
        #[arg(long)]
        frames: Option<PathBuf>,
    },
    /// Check a fixed camera's calibration on a live frame: the board and table drawn where it
    /// puts them (PNG), the reprojection error, stale or not.
    Check {
        /// The lab file (or --twin).
        lab: Option<PathBuf>,
        #[arg(long)]
        twin: Option<PathBuf>,
        /// The camera to check.
        #[arg(long, default_value = "kinect")]
        camera: String,
        /// The picture.
        #[arg(long, default_value = "calibration_check.png")]
        out: PathBuf,
        /// The frames file (default: the lab's; frames.yaml with --twin).
        #[arg(long)]
        frames: Option<PathBuf>,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write the calibration board as a PNG to print (the lab file's board, or the default).
    Board {
        #[arg(long, default_value = "board.png")]
        out: PathBuf,
        /// The lab file whose `board:` to draw.
        #[arg(long)]
        lab: Option<PathBuf>,
        /// Print resolution, dots per inch.
        #[arg(long, default_value_t = 300.0)]
        dpi: f64,
    },
}

/// `x,y,z[,yaw_deg]` -> the table frame in the base.
fn parse_guess(s: &str) -> Result<Isometry3<f64>, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|e| format!("'{p}': {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] => Ok(Isometry3::translation(x, y, z)),
        [x, y, z, yaw] => Ok(Isometry3::new(
            Vector3::new(x, y, z),
            Vector3::z() * yaw.to_radians(),
        )),
        _ => Err(format!("'{s}': give x,y,z or x,y,z,yaw_deg")),
    }
}

/// The rig of `live`: the lab's or the twin's.
fn rig(live: &LiveArgs, frames: Option<&Path>) -> Result<Rig, CliError> {
    match (&live.lab, &live.twin) {
        (Some(lab), None) => {
            let lab = LabConfig::load(lab)?;
            Ok(Rig::lab(&lab, frames)?)
        }
        (None, Some(s)) => Ok(Rig::twin(s, frames.unwrap_or(Path::new("frames.yaml")))?),
        _ => Err("give --lab LAB.yaml (the robot) or --twin SCENARIO (the in-process twin)".into()),
    }
}

/// Print a live result, write it, keep its observations.
fn finish(rig: &mut Rig, r: &LiveResult, live: &LiveArgs, source: &str) -> Result<(), CliError> {
    if live.json {
        if let Some(p) = &live.keep_observations {
            live::keep_observations(p, &r.observations_yaml).map_err(CliError::runtime)?;
        }
        let path = live::write(rig, &r.calibration, source)?;
        let mut doc = calibration_json(&r.calibration, &path);
        doc["measured"] = serde_json::json!(r.lines);
        doc["error_mm"] = serde_json::json!(r.error.map(|(m, _)| m * 1e3));
        doc["error_deg"] = serde_json::json!(r.error.map(|(_, d)| d));
        doc["wall_s"] = serde_json::json!(r.wall_s);
        doc["kept"] = serde_json::json!(live
            .keep_observations
            .as_ref()
            .map(|p| p.display().to_string()));
        return super::bench::print_json(&doc);
    }
    for line in r.lines.iter().chain(&r.calibration.report) {
        println!("{line}");
    }
    if let Some((m, deg)) = r.error {
        println!(
            "against the twin's truth: {:.2} mm, {:.3} deg",
            m * 1e3,
            deg
        );
    }
    println!("{} views, {:.1} s wall time", r.calibration.views, r.wall_s);
    if let Some(p) = &live.keep_observations {
        live::keep_observations(p, &r.observations_yaml).map_err(CliError::runtime)?;
        println!("kept the observations in {}", p.display());
    }
    let path = live::write(rig, &r.calibration, source)?;
    println!(
        "wrote frame '{}' to {}",
        r.calibration.frame,
        path.display()
    );
    Ok(())
}

/// Runs one calibration. A frames or observations file that cannot be written is the
/// machine's failure (exit 3); everything else refused is what was given (2).
pub fn calibrate(args: &CalibrateArgs) -> Result<(), CliError> {
    match &args.target {
        CalibrateTarget::Table {
            observations: Some(obs),
            touch: false,
            guided: false,
            frames,
            live,
            ..
        } => from_file(obs, frames.as_deref(), true, live.json),
        CalibrateTarget::Table {
            observations: None,
            guided: true,
            arm,
            points,
            live,
            frames,
            ..
        } => {
            let mut rig = rig(live, frames.as_deref())?;
            let r = live::guided(&rig, *arm, *points)?;
            finish(
                &mut rig,
                &r,
                live,
                &format!("points shown on the {arm} arm"),
            )
        }
        CalibrateTarget::Table {
            observations: None,
            touch: true,
            arm,
            table_guess,
            live,
            frames,
            ..
        } => {
            let mut rig = rig(live, frames.as_deref())?;
            let guess = match table_guess {
                Some(g) => *g,
                None => rig.table_in_base(None)?,
            };
            let r = live::touch(&rig, *arm, guess)?;
            finish(
                &mut rig,
                &r,
                live,
                &format!("touching it with the {arm} arm"),
            )
        }
        CalibrateTarget::Table { .. } => Err(
            "give an observations file, or --touch (or --guided) with --lab or --twin (not both)"
                .into(),
        ),
        CalibrateTarget::Camera {
            observations: Some(obs),
            camera: None,
            frames,
            live,
            ..
        } => from_file(obs, frames.as_deref(), false, live.json),
        CalibrateTarget::Camera {
            observations: None,
            camera: Some(camera),
            arm,
            intrinsics,
            views,
            live,
            frames,
        } => {
            let mut rig = rig(live, frames.as_deref())?;
            let mounted = rig.camera(camera)?.mount.is_some();
            let r = match (mounted, arm) {
                (true, Some(side)) => live::hand_camera(&rig, camera, *side, *intrinsics)?,
                (true, None) => {
                    return Err(format!(
                        "camera '{camera}' rides on the arm: give --arm left|right (hand-eye)"
                    )
                    .into())
                }
                (false, _) => live::fixed_camera(&rig, camera, *views, *intrinsics)?,
            };
            finish(&mut rig, &r, live, &format!("live frames of {camera}"))
        }
        CalibrateTarget::Camera { .. } => Err(
            "give an observations file, or --camera NAME with --lab or --twin (not both)".into(),
        ),
        CalibrateTarget::Check {
            lab,
            twin,
            camera,
            out,
            frames,
            json,
        } => {
            let live = LiveArgs {
                lab: lab.clone(),
                twin: twin.clone(),
                keep_observations: None,
                json: *json,
            };
            let rig = rig(&live, frames.as_deref())?;
            let size = rig.twin.as_ref().map(|t| t.scene().table.size);
            let r = teamtree::calibrate::check::check(&rig, camera, out, size)?;
            if *json {
                println!("{}", serde_json::to_string(&r).map_err(CliError::input)?);
            } else {
                println!(
                    "{}: {} board corners, reprojection rms {:.2} px, max {:.2} px; calibrated {}; {}",
                    r.camera,
                    r.corners,
                    r.rms_px,
                    r.max_px,
                    r.calibrated.as_deref().unwrap_or("(no date)"),
                    if r.stale {
                        "STALE: the frames no longer agree with it (the camera moved?); calibrate it again"
                    } else {
                        "up to date"
                    }
                );
                println!("wrote {}", out.display());
            }
            if r.stale {
                return Err(format!("the calibration of {camera} is stale").into());
            }
            Ok(())
        }
        CalibrateTarget::Board { out, lab, dpi } => {
            let board = match lab {
                Some(l) => LabConfig::load(l)
                    .map_err(CliError::input)?
                    .board
                    .ok_or_else(|| format!("{} has no `board:`", l.display()))?,
                None => teamtree::calibrate::rig::twin_board(),
            };
            let px_per_m = dpi / 0.0254;
            let bytes = board.spec.png(px_per_m).map_err(CliError::input)?;
            std::fs::write(out, bytes).map_err(CliError::runtime_in(out.display().to_string()))?;
            // Whole-pixel marker bits: printed at exactly `dpi` the sheet is this much off size.
            let stretch = board.spec.pixels_per_metre(px_per_m) / px_per_m;
            let [w, h] = board.spec.size();
            println!(
                "wrote {}: {:.0} x {:.0} mm printed at {:.1} dpi ({:.2} mm markers at {dpi} dpi); print, measure a marker's black square and put it in lab.yaml as board.marker_length",
                out.display(),
                w * 1e3,
                h * 1e3,
                dpi * stretch,
                board.spec.marker_length * stretch * 1e3
            );
            Ok(())
        }
    }
}

/// The calibration of an observation file, written into `frames` (frames.yaml by default).
fn from_file(
    observations: &Path,
    frames: Option<&Path>,
    table: bool,
    json: bool,
) -> Result<(), CliError> {
    let frames = frames.unwrap_or(Path::new("frames.yaml"));
    let text = read_text(observations).map_err(CliError::input)?;
    let calibration: Calibration = if table {
        calibrate_table_yaml(&text, observations)
    } else {
        calibrate_camera_yaml(&text, observations)
    }
    .map_err(CliError::input)?;
    if !json {
        for line in &calibration.report {
            println!("{line}");
        }
    }
    live::save_calibration(
        frames,
        None,
        &calibration,
        &observations.display().to_string(),
    )?;
    if json {
        return super::bench::print_json(&calibration_json(&calibration, frames));
    }
    println!(
        "wrote frame '{}' to {}",
        calibration.frame,
        frames.display()
    );
    Ok(())
}

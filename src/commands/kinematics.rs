//! CLI glue for the kinematics crate: `teamtree bench ik` (IK in the TRAC-IK protocol, plus the
//! Ruckig timing figures), and `teamtree calibrate` (table and camera frames into a frames.yaml).

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};

/// Benchmark IK in the TRAC-IK protocol: random configurations within the joint limits, FK to a
/// pose, solve from the mid-limit seed with tolerance 1e-5 and a 5 ms timeout. Prints one line
/// per arm: success rate, and mean and median time over all attempts (failures count with the
/// time they took). Then the Ruckig timing cost per 7-DoF trajectory. Build with --release.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchIkArgs {
    /// URDF file to benchmark (every end-effector chain with 3 or more joints); Baxter's two
    /// arms when left out.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Random poses per arm.
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    /// Seed of the random poses (the same seed gives the same poses).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Skip the timing (Ruckig) benchmark.
    #[arg(long)]
    pub no_timing: bool,
}

fn bar(total: u64) -> ProgressBar {
    let pb = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template("{msg:>16} [{bar:40}] {pos}/{len} ({eta})") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

/// Runs the benchmark and prints `ik <chain>: success <S>% mean <M> ms median <D> ms (<N> samples)`
/// per arm on stdout, with a progress bar on stderr.
pub fn bench_ik(args: &BenchIkArgs) -> Result<(), Box<dyn std::error::Error>> {
    let arms = teamtree_kinematics::bench::bench_arms(args.urdf.as_deref())?.len() as u64;
    let pb = bar(arms * args.samples as u64);
    let mut done_before = 0u64;
    let mut last_chain = String::new();
    let mut progress = |chain: &str, done: usize, _total: usize| {
        if chain != last_chain {
            if !last_chain.is_empty() {
                done_before += args.samples as u64;
            }
            last_chain = chain.to_string();
            pb.set_message(format!("ik {chain}"));
        }
        pb.set_position(done_before + done as u64);
    };
    let lines = teamtree_kinematics::bench_ik(
        args.urdf.as_deref(),
        args.samples,
        args.seed,
        &mut progress,
    )?;
    pb.finish_and_clear();
    for line in &lines {
        println!("{line}");
    }
    if !args.no_timing {
        let samples = args.samples.min(2_000);
        let pb = bar(arms * 2 * samples as u64);
        pb.set_message("timing");
        let mut n = 0u64;
        let mut progress = |_: &str, _: usize, _: usize| {
            n += 100.min(samples as u64);
            pb.set_position(n);
        };
        let lines = teamtree_kinematics::bench_timing(
            args.urdf.as_deref(),
            samples,
            args.seed,
            &mut progress,
        )?;
        pb.finish_and_clear();
        for line in &lines {
            println!("{line}");
        }
    }
    Ok(())
}

/// Observation formats, shown by `teamtree calibrate --help`.
const CALIBRATE_AFTER_HELP: &str = "\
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

/// Calibrate frames from observations and write them to a frames.yaml: the table (a plane fit
/// to measured points) or a camera (PnP from markers at known positions, or hand-eye for a
/// camera on the arm).
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = CALIBRATE_AFTER_HELP)]
pub struct CalibrateArgs {
    #[command(subcommand)]
    pub target: CalibrateTarget,
}

/// What to calibrate.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum CalibrateTarget {
    /// Fit the table frame to 3 or more points measured on the table top.
    #[command(after_help = CALIBRATE_AFTER_HELP)]
    Table {
        /// Observations YAML (see the format below).
        observations: PathBuf,
        /// The frames YAML to update or create.
        #[arg(long, default_value = "frames.yaml")]
        frames: PathBuf,
    },
    /// Camera extrinsics: PnP from markers at known positions, or hand-eye on the arm.
    #[command(after_help = CALIBRATE_AFTER_HELP)]
    Camera {
        /// Observations YAML (see the format below).
        observations: PathBuf,
        /// The frames YAML to update or create.
        #[arg(long, default_value = "frames.yaml")]
        frames: PathBuf,
    },
}

/// Runs one calibration: reads the observations, prints the residuals and the calibrated pose,
/// and writes the frame into the frames YAML.
pub fn calibrate(args: &CalibrateArgs) -> Result<(), Box<dyn std::error::Error>> {
    use teamtree_kinematics::calibrate::{calibrate_camera_yaml, calibrate_table_yaml, read_text};
    use teamtree_kinematics::FrameTree;

    let (observations, frames, table) = match &args.target {
        CalibrateTarget::Table {
            observations,
            frames,
        } => (observations, frames, true),
        CalibrateTarget::Camera {
            observations,
            frames,
        } => (observations, frames, false),
    };
    let text = read_text(observations)?;
    let calibration = if table {
        calibrate_table_yaml(&text, observations)?
    } else {
        calibrate_camera_yaml(&text, observations)?
    };
    for line in &calibration.report {
        println!("{line}");
    }
    let mut tree = if frames.exists() {
        FrameTree::load(frames)?
    } else {
        FrameTree::new(&calibration.parent)
    };
    if !tree.contains(&calibration.parent) {
        return Err(format!(
            "{} has no frame '{}' to hang '{}' from (its root is '{}'); write to another file with --frames",
            frames.display(),
            calibration.parent,
            calibration.frame,
            tree.root()
        )
        .into());
    }
    calibration.apply(&mut tree)?;
    let mut header = vec![format!(
        "'{}' calibrated from {} by teamtree calibrate",
        calibration.frame,
        observations.display()
    )];
    header.extend(calibration.report.iter().cloned());
    tree.save(frames, &header)?;
    println!(
        "wrote frame '{}' to {}",
        calibration.frame,
        frames.display()
    );
    Ok(())
}

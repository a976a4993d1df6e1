//! `teamtree twin serve SCENARIO`: the MuJoCo twin on the wire (see [`teamtree::twin`]).

use std::net::IpAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use teamtree::run::Scenario;
use teamtree_drivers::baxter::BaxterDds;

/// The MuJoCo twin as a robot on the network.
#[derive(clap::Args, Debug)]
pub struct TwinArgs {
    #[command(subcommand)]
    pub what: TwinWhat,
}

#[derive(clap::Subcommand, Debug)]
pub enum TwinWhat {
    /// Serve the scenario's MuJoCo twin on the wall clock behind the real Baxter's ROS 2
    /// interface (joint states, position-mode joint commands at the speed ratio, grippers that
    /// need calibrating, /robot/state with the e-stop cycle) and its Kinect-like camera as
    /// sensor_msgs/Image + CameraInfo, so `teamtree agent --robot baxter` and `teamtree lab
    /// check` run against it unchanged. On Ctrl-C (SIGINT/SIGTERM)
    /// or after --duration it prints where every object ended against its target, as JSON.
    #[command(
        after_help = "Example (two arms on the tea table, each command in its own terminal):\n  \
teamtree twin serve examples/tea_table.scenario.yaml --only-network 127.0.0.1 --world-out world.yaml\n  \
teamtree agent --name left --team left,right --robot baxter --arm left --tree examples/tea_table.tree --world world.yaml --only-network 127.0.0.1\n  \
teamtree agent --name right --team left,right --robot baxter --arm right --tree examples/tea_table.tree --world world.yaml --only-network 127.0.0.1\n\n\
Not served yet: the scenario's simulated people and speech; the agents read object positions from the world file."
    )]
    Serve {
        /// The scenario (its objects, table, robots and people).
        scenario: PathBuf,
        /// DDS domain id (ROS_DOMAIN_ID).
        #[arg(long, env = "ROS_DOMAIN_ID", default_value_t = 0)]
        domain: u16,
        /// Use only the interface with this address (repeatable); 127.0.0.1 keeps DDS here.
        #[arg(long = "only-network")]
        only_network: Vec<IpAddr>,
        /// Stop after this many seconds (default: until SIGINT/SIGTERM).
        #[arg(long, value_name = "SECS")]
        duration: Option<f64>,
        /// Write the world file for `teamtree agent --world` (objects where the twin has them).
        #[arg(long, value_name = "FILE")]
        world_out: Option<PathBuf>,
        /// Write the twin's calibration as a frames file (`table` in `base`, the Kinect's optical
        /// frame in `table`), for `frames:` in a lab.yaml.
        #[arg(long, value_name = "FILE")]
        frames_out: Option<PathBuf>,
        /// Write a lab file for the twin (its domain and interfaces, the Kinect with its
        /// calibration, the objects' colours, the people, speech on ROS), and beside it the
        /// world and frames files it names (LAB.world.yaml, LAB.frames.yaml) unless
        /// --world-out / --frames-out say where: all `teamtree agent --lab` needs.
        #[arg(long, value_name = "LAB.yaml")]
        lab_out: Option<PathBuf>,
        /// Render the Kinect-like camera (320x240 colour + registered depth + CameraInfo on
        /// /kinect2/twin/{image_color_rect,image_depth_rect,camera_info}) at this many frames
        /// per second of wall time; 0: no camera.
        #[arg(long, default_value_t = 15.0, value_name = "HZ")]
        camera_rate: f64,
        /// Baxter's head and hand cameras (320x200 colour + CameraInfo on the robot's
        /// /cameras/{head_camera,left_hand_camera,right_hand_camera}/{image,camera_info}) at this
        /// many frames per second each; 0: not served.
        #[arg(long, default_value_t = 2.0, value_name = "HZ")]
        baxter_camera_rate: f64,
        /// Lay the calibration board on the table (the default board, its centre 0.2 m past the
        /// table origin, long side across) and render anti-aliased, for `teamtree calibrate
        /// --lab`; the lab file then names the board and the hand cameras.
        #[arg(long)]
        calibration_board: bool,
    },
}

pub fn run(a: &TwinArgs) -> Result<ExitCode, super::CliError> {
    let TwinWhat::Serve {
        scenario,
        domain,
        only_network,
        duration,
        world_out,
        frames_out,
        lab_out,
        camera_rate,
        baxter_camera_rate,
        calibration_board,
    } = &a.what;
    if !(baxter_camera_rate.is_finite() && (0.0..=60.0).contains(baxter_camera_rate)) {
        return Err(format!(
            "--baxter-camera-rate {baxter_camera_rate}: expected 0..=60 frames per second"
        )
        .into());
    }
    if !(camera_rate.is_finite() && (0.0..=120.0).contains(camera_rate)) {
        return Err(
            format!("--camera-rate {camera_rate}: expected 0..=120 frames per second").into(),
        );
    }
    let duration = match duration {
        None => None,
        Some(s) if s.is_finite() && *s > 0.0 => Some(Duration::from_secs_f64(*s)),
        Some(s) => {
            return Err(format!("--duration {s}: expected a positive number of seconds").into())
        }
    };
    let s = Scenario::load(scenario).map_err(super::CliError::input)?;
    let beside = |ext: &str| {
        lab_out
            .as_ref()
            .map(|l| l.with_extension("").with_extension(ext))
    };
    let world_out = world_out.clone().or_else(|| beside("world.yaml"));
    let frames_out = frames_out.clone().or_else(|| beside("frames.yaml"));
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, stop.clone()).map_err(super::CliError::runtime_in(
            format!("cannot handle signal {sig}"),
        ))?;
    }
    let networks = if only_network.is_empty() {
        String::new()
    } else {
        format!(
            " ({})",
            only_network
                .iter()
                .map(|a| a.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let up = || {
        eprintln!(
            "twin serve: {} on DDS domain {domain}{networks}; Ctrl-C to stop",
            scenario.display()
        )
    };
    let r = teamtree::twin::serve(
        &s,
        BaxterDds {
            domain_id: *domain,
            only_networks: only_network.clone(),
        },
        duration,
        &stop,
        teamtree::twin::ServeFiles {
            world: world_out.as_deref(),
            frames: frames_out.as_deref(),
            lab: lab_out.as_deref(),
        },
        teamtree::twin::CameraServe {
            rate_hz: *camera_rate,
            baxter_rate_hz: *baxter_camera_rate,
            calibration_board: *calibration_board,
        },
        &up,
    )
    // The scenario is checked: what fails now is the physics, the network or the disk.
    .map_err(super::CliError::runtime)?;
    println!(
        "{}",
        serde_json::to_string(&r).map_err(super::CliError::input)?
    );
    Ok(ExitCode::SUCCESS)
}

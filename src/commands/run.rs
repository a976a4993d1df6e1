use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use teamtree_drivers::types::{Header, JointCommand, JointState as RosJointState, Time as RosTime};
use teamtree_drivers::{BagOptions, BagWriter};
use teamtree_hal::{JointState, JointTrajectory, Time};
use teamtree_runtime::{svg, PeerMessage};

use teamtree::run::{run_scenario, Line, Observer, Scenario};

/// Run a whole scenario on the twin, headless: Baxter's arms and simulated people as agents,
/// real IK-planned motions, collisions settled by dialogue.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  teamtree run examples/tea_table.scenario.yaml\n  \
teamtree run examples/tabletop.scenario.yaml --seed 3 --svg timeline.svg\n  \
teamtree run examples/tea_table.scenario.yaml --only left,right   # the robots alone"
)]
pub struct RunArgs {
    /// The scenario file (YAML).
    pub scenario: PathBuf,
    /// Record joint states, commands and node states to an MCAP bag.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Write a timing diagram (one panel per agent, like the seed's Fig. 4.5).
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Seed of network delays and reaction times (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Keep only these agents (comma-separated), e.g. to time the robots or the person alone.
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Print one JSON object (the report) instead of the progress lines and summary.
    #[arg(long)]
    pub json: bool,
    /// Override the scenario's backend: kinematic (no physics, the default) or mujoco (MuJoCo
    /// physics; experimental: its grasps still miss often, see the issue notes).
    #[arg(long, value_parser = ["kinematic", "mujoco"])]
    pub backend: Option<String>,
}

struct Console {
    print: bool,
    bag: Option<BagWriter>,
}

fn stamp(t: Time) -> RosTime {
    RosTime::from_nanos(t.0)
}

impl Observer for Console {
    fn line(&mut self, line: &Line) {
        if self.print {
            println!("{line}");
        }
    }
    fn joint_state(&mut self, robot: &str, s: &JointState) -> Result<(), String> {
        let Some(bag) = self.bag.as_mut() else {
            return Ok(());
        };
        let msg = RosJointState {
            header: Header {
                stamp: stamp(s.stamp),
                frame_id: String::new(),
            },
            name: s.names.clone(),
            position: s.positions.clone(),
            velocity: s.velocities.clone(),
            effort: s.efforts.clone(),
        };
        bag.write(&format!("/teamtree/{robot}/joint_states"), s.stamp.0, &msg)
            .map_err(|e| e.to_string())
    }
    fn command(&mut self, robot: &str, at: Time, t: &JointTrajectory) -> Result<(), String> {
        let Some(bag) = self.bag.as_mut() else {
            return Ok(());
        };
        // The goal of each trajectory sent to the arm.
        let goal = t
            .points
            .last()
            .map(|p| p.positions.clone())
            .unwrap_or_default();
        let msg = JointCommand {
            mode: JointCommand::POSITION_MODE,
            command: goal,
            names: t.joint_names.clone(),
        };
        bag.write(&format!("/teamtree/{robot}/joint_command"), at.0, &msg)
            .map_err(|e| e.to_string())
    }
    fn peer_state(&mut self, at: Time, msg: &PeerMessage) -> Result<(), String> {
        let Some(bag) = self.bag.as_mut() else {
            return Ok(());
        };
        bag.write_peer(at.0, msg).map_err(|e| e.to_string())
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

pub fn run(a: &RunArgs) -> Result<ExitCode, String> {
    let mut scenario = Scenario::load(&a.scenario).map_err(|e| e.to_string())?;
    if !a.only.is_empty() {
        scenario = scenario.with_only(&a.only).map_err(|e| e.to_string())?;
    }
    match a.backend.as_deref() {
        Some("mujoco") => scenario.file.backend = teamtree::run::Backend::Mujoco,
        Some("kinematic") => scenario.file.backend = teamtree::run::Backend::Kinematic,
        _ => {}
    }
    let bag = match &a.record {
        Some(p) => Some(BagWriter::create(p, BagOptions::default()).map_err(|e| e.to_string())?),
        None => None,
    };
    let mut console = Console {
        print: !a.json,
        bag,
    };
    let wall = Instant::now();
    for (who, text) in scenario.conversation.iter().filter(|_| !a.json) {
        println!("{:>8.2}s  {who:<8} says \"{text}\"", 0.0);
    }
    if !scenario.conversation.is_empty() && !a.json {
        println!("{:>8.2}s  robot    runs {}", 0.0, scenario.tree.canonical);
    }
    let report = run_scenario(&scenario, a.seed, &mut console).map_err(|e| e.to_string())?;
    let wall_s = wall.elapsed().as_secs_f64();
    if let Some(bag) = console.bag.take() {
        let stats = bag.finish().map_err(|e| e.to_string())?;
        if !a.json {
            if let Some(p) = &a.record {
                println!("recorded {} messages to {}", stats.messages, p.display());
            }
        }
    }
    if let Some(p) = &a.svg {
        let end = Time::from_secs_f64(report.time_s);
        write_file(
            p,
            &svg::timing_diagram(&scenario.tree, &report.timelines, end),
        )?;
    }
    if a.json {
        let mut v = serde_json::to_value(&report).map_err(|e| e.to_string())?;
        if let Some(o) = v.as_object_mut() {
            o.insert("wall_s".into(), serde_json::json!(wall_s));
        }
        println!("{v}");
    } else {
        print!("{}", report.summary());
        println!(
            "twin speed: {:.1} simulated s per wall s ({:.2} s simulated in {:.3} s, {} ticks)",
            report.time_s / wall_s.max(1e-9),
            report.time_s,
            wall_s,
            report.ticks
        );
    }
    Ok(if report.completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

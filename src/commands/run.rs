use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use teamtree_drivers::intent_topics::{
    DialogueTurn, IntentPublisher, ObjectStatus as RosObjectStatus, RunEvent, DIALOGUE_TOPIC,
    EVENTS_TOPIC, OBJECT_STATUS_TOPIC,
};
use teamtree_drivers::types::{
    Header, JointCommand, JointState as RosJointState, JointTrajectory as RosTrajectory,
    JointTrajectoryPoint, Point, Pose, PoseStamped, Quaternion, RosDuration, Time as RosTime,
};
use teamtree_drivers::{BagOptions, BagWriter, RosLink};
use teamtree_hal::{JointState, JointTrajectory, Time};
use teamtree_intent::ObjectStatus;
use teamtree_runtime::{svg, Agent, PeerMessage, Timeline};
use teamtree_tree::{FlatTree, NodeId};

use super::CliError;
use teamtree::run::live::Live;
use teamtree::run::tf::{self, RunFrames};
use teamtree::run::{
    run_scenario, AnswerFailure, Hold, Line, Observer, ObserverError, Scenario, SpeechFile, Turn,
};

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
    /// Record joint states, commands, node states, object status and dialogue turns to an
    /// MCAP bag (ROS 2 schemas, readable by Foxglove and the mcap tools).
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
    /// Override the scenario's backend: mujoco (MuJoCo physics, the default; objects are
    /// modelled as boxes at most 5 cm across the fingers and 7 cm tall) or kinematic (no
    /// physics, fast: objects follow the gripper exactly).
    #[arg(long, value_parser = ["kinematic", "mujoco"])]
    pub backend: Option<String>,
    /// Override how the intent system sees the person's hand: oracle (the twin's true hand
    /// position), render (the OpenCV hand detector on the MuJoCo twin's rendered colour +
    /// depth frames; one person) or target (no inference: told after the scenario's notice).
    #[arg(long, value_parser = ["oracle", "render", "target"])]
    pub camera: Option<String>,
    /// Override how the robots choose what to claim: time (by expected finish times, the
    /// default of a scenario without `allocation:`) or seed (the seed's activation potential).
    #[arg(long, value_parser = ["time", "seed"])]
    pub allocation: Option<String>,
    /// Also publish the intent system's object status (teamtree_msgs/ObjectStatus on
    /// /teamtree/object_status) and every dialogue turn (teamtree_msgs/DialogueTurn on
    /// /teamtree/dialogue) live on this ROS 2 domain, for rviz/Foxglove/ros2 topic echo.
    #[arg(long, value_name = "DOMAIN")]
    pub ros_domain: Option<u16>,
    /// With --ros-domain: use only the interface with this address (e.g. 127.0.0.1);
    /// repeatable. Default: every interface, as ROS 2 does.
    #[arg(long, value_name = "ADDR", requires = "ros_domain")]
    pub only_network: Vec<std::net::IpAddr>,
    /// Speak the dialogues aloud: espeak-ng writes every line to a WAV in this folder and the
    /// robot hears the simulated person's answers through pocketsphinx (a yes/no grammar),
    /// as it would on the robot. Default: the scenario's `speech` (text).
    #[arg(long, value_name = "DIR")]
    pub speech_audio: Option<PathBuf>,
    /// Serve the live view while the run goes: every agent's tree, the timing diagram, the
    /// transcript and the open question, in a browser. Default address 127.0.0.1 on a free
    /// port; the address and the token (for answers and pause/resume/stop) are printed on
    /// standard error. The run is paced to the wall clock (--pace).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:0")]
    pub serve: Option<std::net::SocketAddr>,
    /// With --serve: allow an address other than loopback (anyone who reaches it sees the
    /// lab; the token travels in clear).
    #[arg(long, requires = "serve")]
    pub serve_remote: bool,
    /// With --serve: simulated seconds per wall second (0: as fast as the twin goes).
    #[arg(long, value_name = "FACTOR", default_value_t = 1.0, requires = "serve")]
    pub pace: f64,
    /// With --serve: who answers the robots' questions: the simulated person (person, the
    /// default) or whoever answers on the page (page: the simulated person keeps quiet; a
    /// question nobody answers ends the seed's way, the robot yields).
    #[arg(long, value_name = "WHO", default_value = "person", value_parser = ["person", "page"], requires = "serve")]
    pub answers: String,
    /// With --serve: seconds the page stays up after the run ends (Stop on the page ends it
    /// sooner).
    #[arg(long, value_name = "SECS", default_value_t = 30.0, requires = "serve")]
    pub linger: f64,
}

struct Console {
    print: bool,
    bag: Option<BagWriter>,
    /// With the bag: the frames that make it show the robot in Foxglove.
    frames: Option<RunFrames>,
    ros: Option<IntentPublisher>,
    /// The robots that watch the people (the `observer` of object status).
    observer: String,
    /// Progress lines that could not be written to the bag.
    record_errors: Vec<String>,
    live: Option<Live>,
}

fn stamp(t: Time) -> RosTime {
    RosTime::from_nanos(t.0)
}

impl Observer for Console {
    fn line(&mut self, line: &Line) {
        if self.print {
            println!("{line}");
        }
        if let Some(live) = self.live.as_mut() {
            live.line(line);
        }
        let Some(bag) = self.bag.as_mut() else {
            return;
        };
        let kind = if line.text.starts_with("FAULT") {
            RunEvent::KIND_FAULT
        } else if line.text.starts_with("COLLISION") {
            RunEvent::KIND_COLLISION
        } else if line.text.starts_with("says") {
            RunEvent::KIND_DIALOGUE
        } else {
            RunEvent::KIND_PROGRESS
        };
        let at = Time::from_secs_f64(line.at);
        let msg = RunEvent {
            stamp: stamp(at),
            agent: line.agent.clone(),
            kind: kind.into(),
            text: line.text.clone(),
        };
        // A line that cannot be recorded is reported at the end.
        if let Err(e) = bag.write(EVENTS_TOPIC, at.0, &msg) {
            self.record_errors.push(e.to_string());
        }
    }
    fn joint_state(&mut self, robot: &str, s: &JointState) -> Result<(), ObserverError> {
        if let Some(live) = self.live.as_mut() {
            live.joint_state(robot, s)?;
        }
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
        bag.write(&format!("/teamtree/{robot}/joint_states"), s.stamp.0, &msg)?;
        // Under Baxter's own topic too, and its links on /tf.
        bag.write(tf::JOINT_STATES_TOPIC, s.stamp.0, &msg)?;
        if let Some(f) = &self.frames {
            let links = f.joints(stamp(s.stamp), &s.names, &s.positions);
            bag.write(tf::TF_TOPIC, s.stamp.0, &links)?;
        }
        Ok(())
    }
    fn command(&mut self, robot: &str, at: Time, t: &JointTrajectory) -> Result<(), ObserverError> {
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
        bag.write(&format!("/teamtree/{robot}/joint_command"), at.0, &msg)?;
        // The whole planned trajectory, for plotting.
        let traj = RosTrajectory {
            header: Header {
                stamp: stamp(at),
                frame_id: String::new(),
            },
            joint_names: t.joint_names.clone(),
            points: t
                .points
                .iter()
                .map(|p| JointTrajectoryPoint {
                    positions: p.positions.clone(),
                    velocities: p.velocities.clone(),
                    accelerations: p.accelerations.clone(),
                    effort: Vec::new(),
                    time_from_start: RosDuration::from_nanos(
                        u64::try_from(p.time_from_start.as_nanos()).unwrap_or(u64::MAX),
                    ),
                })
                .collect(),
        };
        bag.write(&format!("/teamtree/{robot}/joint_trajectory"), at.0, &traj)
            .map_err(ObserverError::from)
    }
    fn object_poses(
        &mut self,
        at: Time,
        poses: &std::collections::BTreeMap<String, [f64; 3]>,
    ) -> Result<(), ObserverError> {
        let Some(bag) = self.bag.as_mut() else {
            return Ok(());
        };
        for (name, p) in poses {
            let msg = PoseStamped {
                header: Header {
                    stamp: stamp(at),
                    frame_id: "table".into(),
                },
                pose: Pose {
                    position: Point {
                        x: p[0],
                        y: p[1],
                        z: p[2],
                    },
                    orientation: Quaternion::default(),
                },
            };
            bag.write(&format!("/teamtree/objects/{name}/pose"), at.0, &msg)?;
        }
        if let Some(f) = &self.frames {
            bag.write(tf::TF_TOPIC, at.0, &f.objects(stamp(at), poses))?;
        }
        Ok(())
    }
    fn agent_ticked(&mut self, t: Time, agent: &Agent, changes: &[(Time, NodeId, Timeline)]) {
        if let Some(live) = self.live.as_mut() {
            live.agent_ticked(t, agent, changes);
        }
    }
    fn hold(&mut self, t: Time) -> Hold {
        self.live.as_mut().map_or(Hold::Go, |l| l.hold(t))
    }
    fn answers(&mut self) -> Vec<String> {
        self.live.as_mut().map(|l| l.answers()).unwrap_or_default()
    }
    fn question(&mut self, robot: &str, text: &str) {
        if let Some(live) = self.live.as_mut() {
            live.question(robot, text);
        }
    }
    fn question_closed(&mut self) {
        if let Some(live) = self.live.as_mut() {
            live.question_closed();
        }
    }
    fn answers_elsewhere(&self) -> bool {
        self.live.as_ref().is_some_and(|l| l.answers_elsewhere())
    }
    fn wait_for_answer(
        &mut self,
        robot: &str,
        question: &str,
        patience: std::time::Duration,
    ) -> Option<String> {
        self.live
            .as_mut()
            .and_then(|l| l.wait_for_answer(robot, question, patience))
    }
    fn wants_pictures(&self) -> bool {
        self.live.as_ref().is_some_and(|l| l.wants_pictures())
    }
    fn picture(&mut self, at: Time, camera: &str, png: &[u8]) {
        if let Some(live) = self.live.as_mut() {
            live.picture(at, camera, png);
        }
    }
    fn peer_state(&mut self, at: Time, msg: &PeerMessage) -> Result<(), ObserverError> {
        if let Some(live) = self.live.as_mut() {
            live.peer_state(at, msg)?;
        }
        let Some(bag) = self.bag.as_mut() else {
            return Ok(());
        };
        bag.write_peer(at.0, msg).map_err(ObserverError::from)
    }
    fn dialogue(&mut self, turn: &Turn) -> Result<(), ObserverError> {
        let at = Time::from_secs_f64(turn.at);
        let msg = DialogueTurn {
            stamp: stamp(at),
            topic: turn.topic.clone(),
            speaker: turn.speaker.clone(),
            text: turn.text.clone(),
            object: turn.object.clone(),
            resolution: turn.resolution.clone().unwrap_or_default(),
        };
        if let Some(bag) = self.bag.as_mut() {
            bag.write(DIALOGUE_TOPIC, at.0, &msg)?;
        }
        if let Some(ros) = &self.ros {
            ros.dialogue(msg)?;
        }
        Ok(())
    }
    fn object_status(
        &mut self,
        at: Time,
        person: &str,
        s: &ObjectStatus,
    ) -> Result<(), ObserverError> {
        if let Some(live) = self.live.as_mut() {
            live.object_status(at, person, s)?;
        }
        let msg = RosObjectStatus {
            stamp: stamp(at),
            observer: self.observer.clone(),
            person: person.to_string(),
            object: s.object.clone(),
            sim_score: s.sim_score,
            chance: s.chance,
            started: s.started,
            done: s.done,
        };
        if let Some(bag) = self.bag.as_mut() {
            bag.write(OBJECT_STATUS_TOPIC, at.0, &msg)?;
        }
        if let Some(ros) = &self.ros {
            ros.object_status(msg)?;
        }
        Ok(())
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(CliError::runtime_in(format!(
        "cannot write {}",
        path.display()
    )))
}

/// The live view's settings, checked before anything starts.
fn check_serve(a: &RunArgs) -> Result<(), CliError> {
    if !(a.pace >= 0.0 && a.pace.is_finite()) {
        return Err(format!("--pace {} must be 0 or more", a.pace).into());
    }
    if !(a.linger >= 0.0 && a.linger <= 86_400.0) {
        return Err(format!("--linger {} must be 0 to 86400 seconds", a.linger).into());
    }
    Ok(())
}

fn start_live(
    a: &RunArgs,
    addr: std::net::SocketAddr,
    tree: FlatTree,
    people: &[String],
) -> Result<Live, CliError> {
    let live = Live::start(
        std::sync::Arc::new(tree),
        addr,
        a.serve_remote,
        a.pace,
        people,
    )
    .map_err(CliError::from)?;
    eprintln!("live view: {}  token: {}", live.url(), live.token());
    Ok(live)
}

/// The scenario, and the live view if it had to start first: with `--serve --answers page`,
/// a request's refinement questions ("Do you want sugar?") are put on the page, which then
/// shows the chosen skill's tree; its answers make the tree that runs.
fn load_scenario(a: &RunArgs) -> Result<(Scenario, Option<Live>), CliError> {
    let (Some(addr), true) = (a.serve, a.answers == "page") else {
        return Ok((Scenario::load(&a.scenario).map_err(CliError::input)?, None));
    };
    check_serve(a)?;
    let mut live: Option<Live> = None;
    let mut answer = |tree: &teamtree_tree::Node,
                      person: &str,
                      question: &str|
     -> Result<String, AnswerFailure> {
        if live.is_none() {
            live = Some(start_live(a, addr, FlatTree::new(tree), &[])?);
        }
        let l = live.as_mut().ok_or("the live view did not start")?;
        Ok(l.ask("robot", person, question)?)
    };
    let scenario = Scenario::load_answering(&a.scenario, &mut answer).map_err(CliError::input)?;
    if let Some(l) = &live {
        l.show_tree(std::sync::Arc::new(scenario.tree.clone()));
    }
    Ok((scenario, live))
}

pub fn run(a: &RunArgs) -> Result<ExitCode, CliError> {
    let (mut scenario, early) = load_scenario(a)?;
    if !a.only.is_empty() {
        scenario = scenario.with_only(&a.only).map_err(CliError::input)?;
    }
    match a.backend.as_deref() {
        Some("mujoco") => scenario.file.backend = teamtree::run::Backend::Mujoco,
        Some("kinematic") => scenario.file.backend = teamtree::run::Backend::Kinematic,
        _ => {}
    }
    match a.allocation.as_deref() {
        Some("time") => scenario.file.allocation = teamtree::run::AllocationMode::Time,
        Some("seed") => scenario.file.allocation = teamtree::run::AllocationMode::Seed,
        _ => {}
    }
    match a.camera.as_deref() {
        Some("oracle") => scenario.file.camera.mode = teamtree::run::CameraMode::Oracle,
        Some("render") => scenario.file.camera.mode = teamtree::run::CameraMode::Render,
        Some("target") => scenario.file.camera.mode = teamtree::run::CameraMode::Target,
        _ => {}
    }
    if let Some(dir) = &a.speech_audio {
        scenario.file.speech = SpeechFile::Audio { dir: dir.clone() };
    }
    let bag = match &a.record {
        Some(p) => {
            let mut bag = BagWriter::create(p, BagOptions::default()).map_err(CliError::runtime)?;
            // The tree goes with the bag: `teamtree view RUN.mcap` needs nothing else.
            let meta = [
                ("tree".to_string(), scenario.tree.canonical.clone()),
                ("scenario".to_string(), scenario.source.clone()),
            ];
            bag.write_metadata(super::view::BAG_METADATA, meta.into_iter().collect())
                .map_err(CliError::runtime)?;
            Some(bag)
        }
        None => None,
    };
    // The robot for Foxglove and rviz: its URDF and what never moves, at the start.
    let frames = match bag.as_ref() {
        Some(_) => {
            let sides: Vec<_> = scenario.sides.iter().map(|(_, s)| *s).collect();
            Some(RunFrames::baxter(&sides, scenario.file.table).map_err(CliError::runtime)?)
        }
        None => None,
    };
    let mut bag = bag;
    if let (Some(b), Some(f)) = (bag.as_mut(), frames.as_ref()) {
        b.write(tf::ROBOT_DESCRIPTION_TOPIC, 0, &f.description())
            .map_err(CliError::runtime)?;
        b.write(tf::TF_STATIC_TOPIC, 0, &f.static_frames(stamp(Time::ZERO)))
            .map_err(CliError::runtime)?;
    }
    let ros = match a.ros_domain {
        Some(domain_id) => Some(
            IntentPublisher::new(&RosLink {
                domain_id,
                only_networks: a.only_network.clone(),
                node_name: "run".into(),
                ..RosLink::default()
            })
            .map_err(CliError::runtime_in(format!("--ros-domain {domain_id}")))?,
        ),
        None => None,
    };
    let people = scenario.file.agents.human_names();
    let live = match (early, a.serve) {
        (Some(mut live), _) => {
            live.set_people(&people);
            Some(live)
        }
        (None, Some(addr)) => {
            check_serve(a)?;
            Some(start_live(a, addr, scenario.tree.clone(), &people)?)
        }
        (None, None) => None,
    };
    let mut console = Console {
        live: live.map(|l| l.answers_from_page(a.answers == "page")),
        print: !a.json,
        bag,
        frames,
        ros,
        observer: scenario
            .sides
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(","),
        record_errors: Vec::new(),
    };
    let wall = Instant::now();
    for (who, text) in scenario.conversation.iter().filter(|_| !a.json) {
        println!("{:>8.2}s  {who:<8} says \"{text}\"", 0.0);
    }
    if !scenario.conversation.is_empty() && !a.json {
        println!("{:>8.2}s  robot    runs {}", 0.0, scenario.tree.canonical);
    }
    let report = run_scenario(&scenario, a.seed, &mut console).map_err(CliError::from)?;
    let wall_s = wall.elapsed().as_secs_f64();
    if let Some(live) = console.live.as_mut() {
        eprintln!(
            "live view: the run is over; the page stays up {:.0} s (Stop on the page ends it)",
            a.linger
        );
        live.finish(
            report.completed,
            report.time_s,
            std::time::Duration::from_secs_f64(a.linger.max(0.0)),
        );
    }
    if let Some(bag) = console.bag.take() {
        let stats = bag.finish().map_err(CliError::runtime)?;
        if !a.json {
            if let Some(p) = &a.record {
                println!("recorded {} messages to {}", stats.messages, p.display());
            }
        }
    }
    if let Some(e) = console.record_errors.first() {
        return Err(CliError::runtime(format!(
            "{} progress line(s) could not be recorded, the first: {e}",
            console.record_errors.len()
        )));
    }
    if let Some(p) = &a.svg {
        let end = Time::from_secs_f64(report.time_s);
        write_file(
            p,
            &svg::timing_diagram(&scenario.tree, &report.timelines, end),
        )?;
    }
    if a.json {
        let mut v = serde_json::to_value(&report).map_err(CliError::input)?;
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

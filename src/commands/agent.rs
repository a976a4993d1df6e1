//! `teamtree agent`: one team member as its own process, exchanging peer state over DDS, on
//! the wall clock, through the one member loop (`teamtree_runtime::run_member`). Its executor
//! is either a timed stand-in (`--robot none`) or one of Baxter's arms over ROS 2
//! (`--robot baxter --arm left|right`), reading the workcell from a `--world` file.

use super::CliError;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::net::IpAddr;
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use teamtree_drivers::baxter::{BaxterConfig, BaxterDds, RobotSettings};
use teamtree_drivers::{ConsoleSpeech, DdsConfig, DdsTransport, RosLink, RosSpeech, SpeechTopics};
use teamtree_executor::{
    cannot_perform, ArmExecutor, SpokenCollisions, SpokenFaults, StaticWorld, PLACED_WITHIN,
};
use teamtree_hal::{Clock, Side, Speech, WallClock, World};
use teamtree_intent::{IntentConfig, PersonWatcher};
use teamtree_runtime::{
    run_member, Agent, AgentConfig, AgentId, GiveUp, Member, MemberConfig, MemberReport, Rng,
    RobotYields, TimedExecutor, Watched,
};
use teamtree_tree::{FlatTree, NodeId};

/// What executes this agent's behaviors.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotKind {
    /// No robot: each behavior takes a duration drawn from --durations.
    None,
    /// One of Baxter's arms over ROS 2 (the robot's topics as ros1_bridge exposes them, or
    /// `teamtree baxter-emulator`).
    Baxter,
}

/// Where the robot's dialogues are held.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpeechKind {
    /// Questions printed as `say "..."` lines; answers typed on standard input.
    Text,
    /// The robot's speech topics: sound_play/SoundRequest on /robotsound, answers from a
    /// recogniser's std_msgs/String on /recognizer/output.
    Ros,
    /// This computer's sound card: espeak-ng speaks each line through the default output and
    /// pocketsphinx listens on the default microphone for yes/no answers.
    Audio,
}

/// Run one team member on wall-clock time; peers are other `teamtree agent` processes (or
/// anything that speaks teamtree_msgs/PeerState on the team topic). Exits 0 once the whole
/// task is done, 1 when --max-time passes first, 2 on bad input (nothing reaches the robot).
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Keep DDS on this machine while trying it: --only-network 127.0.0.1, or run inside a \
loopback-only network namespace.\n\nExamples:\n  \
teamtree agent --name robot1 --team robot1,robot2 --tree '((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))' --only-network 127.0.0.1\n\n  \
# Baxter's two arms as two team members (a real Baxter, or `teamtree baxter-emulator --enabled`):\n  \
teamtree agent --name left --team left,right --robot baxter --arm left --tree examples/tea_table.tree --world examples/tea_table.world.yaml --only-network 127.0.0.1\n  \
teamtree agent --name right --team left,right --robot baxter --arm right --tree examples/tea_table.tree --world examples/tea_table.world.yaml --only-network 127.0.0.1"
)]
pub struct AgentArgs {
    /// This agent's name (unique in the team).
    #[arg(long)]
    pub name: String,
    /// The task tree: a file (notation or YAML) or notation starting with '('.
    #[arg(long)]
    pub tree: String,
    /// DDS domain id (ROS_DOMAIN_ID) of the team and of the robot.
    #[arg(long, env = "ROS_DOMAIN_ID", default_value_t = 0)]
    pub domain: u16,
    /// Use only the interface with this address (repeatable); 127.0.0.1 keeps DDS on this machine.
    #[arg(long = "only-network")]
    pub only_network: Vec<IpAddr>,
    /// The team roster, comma-separated (this agent is added). Without it, anyone with the
    /// same tree is a teammate and the agent listens for 1 s before its first claim.
    #[arg(long, value_delimiter = ',')]
    pub team: Vec<String>,
    /// What executes the behaviors.
    #[arg(long, value_enum, default_value_t = RobotKind::None)]
    pub robot: RobotKind,
    /// This member is a person, not a robot: the lab's camera (--lab, its frames file and
    /// object colours) watches their hand and the objects, the intent system says what they
    /// started and finished, and that goes to the team as this member's state. Needs --world
    /// (where the objects start and go). --name is the person's name.
    #[arg(long, conflicts_with_all = ["arm"])]
    pub human: bool,
    /// The lab camera (of --lab) that sees the table. With --human: the one that watches the
    /// person (default: the first with depth). With --robot baxter: the arm reads the objects
    /// the lab gives a colour from it (the centre of the top it sees, after the settle time
    /// for a done) instead of the world file; the others, from --world and its own
    /// placements. Without it, a robot reads only --world.
    #[arg(long, value_name = "NAME")]
    pub camera: Option<String>,
    /// Which of Baxter's arms (with --robot baxter).
    #[arg(long, value_parser = parse_side)]
    pub arm: Option<Side>,
    /// The workcell (with --robot baxter): where objects stand and where they go, in a frame
    /// placed in the robot base frame. Nothing observes it: the arm's own placements (by
    /// forward kinematics of its measured joints) update it.
    #[arg(long, value_name = "FILE")]
    pub world: Option<String>,
    /// Where dialogues (the seed's fault questions) are held.
    #[arg(long, value_enum, default_value_t = SpeechKind::Text)]
    pub speech: SpeechKind,
    /// Seconds to wait for an answer before asking again.
    #[arg(long, default_value_t = 10.0)]
    pub answer_timeout: f64,
    /// How this robot chooses what to claim: `time` (by expected finish times: its planned
    /// durations and the durations it sees people take; a step a free, faster person would
    /// finish sooner is left to them for a bounded wait) or `seed` (the seed's rule: the
    /// highest activation potential, at once).
    #[arg(long, default_value = "time", value_parser = ["time", "seed"])]
    pub allocation: String,
    /// With --allocation time: how long a step a free, faster person could take is left to
    /// them before this robot takes it (seconds, from when the step and the person are both
    /// free). The default is the rule's 3.5 s plus 1.5 s for the camera's intent system to
    /// notice a reach that has begun (measured: about 0.8 s on the twin's Kinect at 10 Hz).
    #[arg(long, default_value_t = 5.0, value_name = "SECS")]
    pub person_wait: f64,
    /// The lab file (see `teamtree lab check`): the robot's DDS domain and interfaces, its
    /// arms and the speech device come from it instead of --domain, --only-network, --speech.
    #[arg(long, value_name = "LAB.yaml", conflicts_with_all = ["only_network"])]
    pub lab: Option<std::path::PathBuf>,
    /// Baxter's speed ratio (fraction of the URDF joint velocities), set on the robot at
    /// connect (it persists between users) and used to time every trajectory.
    #[arg(long, default_value_t = 0.3)]
    pub speed_ratio: f64,
    /// A motion is done when every joint is within this of its final point (rad).
    #[arg(long, default_value_t = 0.01)]
    pub goal_tolerance: f64,
    /// Seconds after a trajectory's end the joints may take to get within the goal tolerance.
    #[arg(long, default_value_t = 2.0)]
    pub settle_time: f64,
    /// Abort a motion (and hold) when a joint lags the commanded path by more than this (rad).
    #[arg(long, default_value_t = 0.2)]
    pub path_tolerance: f64,
    /// Behavior duration range in seconds, MIN..MAX (with --robot none).
    #[arg(long, default_value = "1..3", value_parser = parse_range)]
    pub durations: (f64, f64),
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The ROS topic of the team (DDS name `rt/<topic>`).
    #[arg(long, default_value = teamtree_drivers::dds::DEFAULT_TOPIC)]
    pub topic: String,
    /// Give up (exit 1) after this many seconds.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Seconds to keep publishing after the task is done, so peers hear the final state.
    #[arg(long, default_value_t = 2.0)]
    pub linger: f64,
    /// DDS Security (authenticated, access-controlled, encrypted participants): a directory
    /// with identity_ca.cert.pem, cert.pem, key.pem (unencrypted), permissions_ca.cert.pem,
    /// governance.p7s and permissions.p7s, as for an SROS2 enclave.
    #[arg(long, value_name = "DIR")]
    pub security: Option<std::path::PathBuf>,
    /// Serve the live view of the team as this agent's process hears it on the wire (every
    /// member's tree and the timing diagram). On a robot, the page's pause, resume and stop
    /// (with the token printed on start) hold this robot's arm where it is: it keeps its grip
    /// and its claim, takes nothing new until resumed, and a stop ends the agent (exit 1).
    /// Default address 127.0.0.1 on a free port, printed on standard error.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:0")]
    pub serve: Option<std::net::SocketAddr>,
    /// With --serve: allow an address other than loopback.
    #[arg(long, requires = "serve")]
    pub serve_remote: bool,
    /// A voter without an arm (run it on the lab PC): it grants the robots' claims and never
    /// claims or works, so a pair of robots keeps a majority when one is cut off. Needs --team.
    #[arg(long, conflicts_with_all = ["human", "arm"], requires = "team")]
    pub witness: bool,
    /// The robot (or witness) of the roster whose vote breaks a tie: with two robots and no
    /// witness, it alone goes on when they are split (the other stops). Give every member the
    /// same one.
    #[arg(long, value_name = "NAME", requires = "team")]
    pub primary: Option<String>,
    /// Seconds after start in which this member grants nothing (not even to itself): a
    /// restarted member has forgotten what it granted, and a holder may rely on that for up
    /// to a lease (4 s). Set 0 only for a member that has certainly not run in the last lease.
    #[arg(long, default_value_t = 4.0)]
    pub grace: f64,
}

fn parse_side(s: &str) -> Result<Side, String> {
    s.parse().map_err(|e: teamtree_hal::HalError| e.to_string())
}

fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("'{s}' is not MIN..MAX"))?;
    let a: f64 = a
        .trim()
        .parse()
        .map_err(|_| format!("'{a}' is not a number"))?;
    let b: f64 = b
        .trim()
        .parse()
        .map_err(|_| format!("'{b}' is not a number"))?;
    if !(a >= 0.0 && b >= a && b.is_finite()) {
        return Err(format!("range {a}..{b} must be non-negative and ordered"));
    }
    Ok((a, b))
}

/// Prints this agent's lines: `<seconds> <name> <what>`, flushed, never stopping the robot
/// when stdout is gone.
#[derive(Clone)]
struct Out {
    name: String,
    clock: WallClock,
    lock: Arc<Mutex<()>>,
}

impl Out {
    fn line(&self, text: &str) {
        let _g = self.lock.lock().unwrap_or_else(|p| p.into_inner());
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "{text}");
        let _ = out.flush();
    }
    fn say(&self, what: &str) {
        let t = self.clock.now().as_secs_f64();
        self.line(&format!("{t:.3} {} {what}", self.name));
    }
}

/// Checked arguments, before anything connects.
struct Plan {
    name: String,
    tree: Arc<FlatTree>,
    team: Option<BTreeSet<AgentId>>,
    cfg: MemberConfig,
}

fn check(args: &AgentArgs) -> Result<Plan, CliError> {
    let name = args.name.trim();
    if name.is_empty() {
        return Err("--name is empty".into());
    }
    if !(args.linger >= 0.0 && args.linger.is_finite()) {
        return Err(format!(
            "--linger {} must be a non-negative number of seconds",
            args.linger
        )
        .into());
    }
    if !(args.answer_timeout > 0.0 && args.answer_timeout.is_finite()) {
        return Err(format!(
            "--answer-timeout {} must be a positive number of seconds",
            args.answer_timeout
        )
        .into());
    }
    if !(args.speed_ratio > 0.0 && args.speed_ratio <= 1.0) {
        return Err(format!("--speed-ratio {} must be in (0, 1]", args.speed_ratio).into());
    }
    for (flag, v) in [
        ("goal-tolerance", args.goal_tolerance),
        ("settle-time", args.settle_time),
        ("path-tolerance", args.path_tolerance),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(format!("--{flag} {v} must be a positive number").into());
        }
    }
    if !(args.grace >= 0.0 && args.grace.is_finite()) {
        return Err(format!(
            "--grace {} must be a non-negative number of seconds",
            args.grace
        )
        .into());
    }
    if let Some(m) = args.max_time {
        if !(m > 0.0 && m.is_finite()) {
            return Err(format!("--max-time {m} must be a positive number of seconds").into());
        }
    }
    let node = super::load_tree(&args.tree)?;
    let tree = Arc::new(FlatTree::new(&node));
    let team: BTreeSet<AgentId> = args
        .team
        .iter()
        .map(|n| n.trim())
        .filter(|n| !n.is_empty())
        .map(AgentId::new)
        .chain([AgentId::new(name)])
        .collect();
    if let Some(p) = args.primary.as_deref() {
        if !team.contains(&AgentId::new(p.trim())) {
            return Err(format!("--primary {p} is not in --team").into());
        }
    }
    Ok(Plan {
        name: name.to_string(),
        tree,
        team: (!args.team.is_empty()).then_some(team),
        cfg: MemberConfig {
            linger: Duration::from_secs_f64(args.linger),
            max_time: args.max_time.map(Duration::from_secs_f64),
            ..MemberConfig::default()
        },
    })
}

/// What this member is.
enum Role {
    /// No robot: timed behaviors.
    Timed,
    /// Baxter's arm; it sees the coloured objects through a lab camera when one is given.
    Baxter(
        Side,
        Box<(StaticWorld, Option<teamtree::lab::person::CameraView>)>,
    ),
    /// A person watched through the lab's camera.
    Human(Box<(StaticWorld, teamtree::lab::person::CameraView)>),
}

/// Baxter's arm of `--arm`, its world file checked against the tree, and the lab camera of
/// `--camera` it sees the coloured objects through, if one is named.
fn baxter_role(args: &AgentArgs, tree: &FlatTree) -> Result<Role, CliError> {
    let side = args.arm.ok_or("--robot baxter needs --arm left|right")?;
    let world = check_world(args, tree, side)?;
    let view = match args.camera.as_deref() {
        None => None,
        Some(camera) => {
            let lab_path = args
                .lab
                .as_ref()
                .ok_or("--camera names a camera of the lab file: give --lab LAB.yaml")?;
            let lab = teamtree::lab::LabConfig::load(lab_path)?;
            Some(teamtree::lab::person::camera_view(
                &lab,
                &lab_path.display().to_string(),
                &world,
                Some(camera),
            )?)
        }
    };
    Ok(Role::Baxter(side, Box::new((world, view))))
}

/// The world file, checked against the tree: every object of the tree is in it, it names no
/// object the tree lacks, and this arm can perform every behavior.
fn check_world(args: &AgentArgs, tree: &FlatTree, side: Side) -> Result<StaticWorld, CliError> {
    let world = load_world(args, tree)?;
    let targets = world.targets();
    for b in &tree.behaviors {
        if let Some(why) = tree
            .node(*b)
            .behavior()
            .and_then(|beh| cannot_perform(side, &targets, &world.pours(), beh))
        {
            return Err(format!("{}: {why}", tree.label(*b)).into());
        }
    }
    Ok(world)
}

/// The world file, checked against the tree: every object of the tree is in it, and it names
/// no object the tree lacks.
fn load_world(args: &AgentArgs, tree: &FlatTree) -> Result<StaticWorld, CliError> {
    let path = args.world.as_deref().ok_or(
        "--robot baxter and --human need --world FILE (where the objects are and where they go)",
    )?;
    let world = StaticWorld::load(path).map_err(CliError::input)?;
    let in_tree: BTreeSet<String> = tree
        .behaviors
        .iter()
        .filter_map(|b| tree.node(*b).behavior().map(|x| x.object.clone()))
        .collect();
    let names: BTreeSet<String> = world.names().into_iter().collect();
    if let Some(extra) = names.difference(&in_tree).next() {
        return Err(format!(
            "{path}: object '{extra}' is not in the tree (its objects: {})",
            in_tree.iter().cloned().collect::<Vec<_>>().join(", ")
        )
        .into());
    }
    if let Some(missing) = in_tree.difference(&names).next() {
        return Err(
            format!("{path}: the tree's object '{missing}' is not in the world file").into(),
        );
    }
    Ok(world)
}

/// The arguments with what the lab file says in place of --domain, --only-network, --speech;
/// an arm the lab does not list, or a speech device the agent cannot use, is refused.
fn with_lab(args: &AgentArgs) -> Result<AgentArgs, CliError> {
    let Some(path) = &args.lab else {
        return Ok(args.clone());
    };
    let lab = teamtree::lab::LabConfig::load(path)?;
    let mut a = args.clone();
    a.domain = lab.robot.domain;
    a.only_network = lab.robot.only_network.clone();
    a.speech = match lab.speech {
        teamtree::lab::config::SpeechEntry::Text => SpeechKind::Text,
        teamtree::lab::config::SpeechEntry::Ros => SpeechKind::Ros,
        teamtree::lab::config::SpeechEntry::Audio => SpeechKind::Audio,
    };
    if let Some(side) = args.arm {
        if !lab.arms.contains(&side) {
            return Err(format!(
                "{}: robot.arms does not list the {side} arm that --arm asks for",
                path.display()
            )
            .into());
        }
    }
    Ok(a)
}

pub fn run(args: &AgentArgs) -> Result<ExitCode, super::CliError> {
    let args = &with_lab(args)?;
    let plan = check(args)?;
    let clock = WallClock::new();
    // The clock's zero on the kernel's real-time clock, taken with the clock, so that the lines
    // of several agents (several processes, several hosts with synchronised clocks) can be put
    // on one time line. (Taken later, DDS start-up, long with security, would shift it.)
    let epoch = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    let out = Out {
        name: plan.name.clone(),
        clock: clock.clone(),
        lock: Arc::new(Mutex::new(())),
    };
    // Everything that can be refused is refused before DDS starts.
    let role = match (args.human, args.robot) {
        (true, RobotKind::Baxter) => {
            return Err("--human is a person: it drives no robot (leave out --robot)".into())
        }
        (true, RobotKind::None) => {
            let world = load_world(args, &plan.tree)?;
            let lab_path = args
                .lab
                .as_ref()
                .ok_or("--human watches through a camera of the lab file: give --lab LAB.yaml")?;
            let lab = teamtree::lab::LabConfig::load(lab_path)?;
            let view = teamtree::lab::person::person_view(
                &lab,
                &lab_path.display().to_string(),
                &world,
                &plan.name,
                args.camera.as_deref(),
            )?;
            Role::Human(Box::new((world, view)))
        }
        (false, RobotKind::None) if args.camera.is_some() => {
            return Err("--camera is for --human or --robot baxter".into())
        }
        (false, RobotKind::None) => Role::Timed,
        (false, RobotKind::Baxter) => baxter_role(args, &plan.tree)?,
    };
    let mut cfg = if args.human {
        AgentConfig::human(&plan.name)
    } else if args.witness {
        AgentConfig::witness(&plan.name)
    } else {
        AgentConfig::robot(&plan.name)
    };
    cfg.team = plan.team.clone();
    cfg.grace = Duration::from_secs_f64(args.grace);
    cfg.primary = args.primary.as_deref().map(AgentId::new);
    // A restart under the same name is a later incarnation: the wall clock at start (ms).
    cfg.incarnation = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis() as u64)
        .unwrap_or(1)
        .max(1);
    let mut agent = Agent::new(cfg, plan.tree.clone());
    let transport = DdsTransport::new(&DdsConfig {
        domain_id: args.domain,
        topic: args.topic.clone(),
        node_name: plan.name.clone(),
        only_networks: args.only_network.clone(),
        security: args.security.clone(),
        ..DdsConfig::default()
    })
    .map_err(CliError::runtime)?;
    let watch = match args.serve {
        Some(addr) => {
            let w = super::view::TeamWatch::start(
                DdsConfig {
                    domain_id: args.domain,
                    topic: args.topic.clone(),
                    node_name: format!("{}_view", plan.name),
                    only_networks: args.only_network.clone(),
                    security: args.security.clone(),
                    ..DdsConfig::default()
                },
                plan.tree.clone(),
                addr,
                args.serve_remote,
                // Pause, resume and stop hold this member's own arm; a person is not held.
                !args.human && !args.witness,
            )
            .map_err(CliError::runtime)?;
            eprintln!("live view: {}  token: {}", w.url(), w.token());
            Some(w)
        }
        None => None,
    };
    up_line(args, &plan, &out, epoch);
    let mut commands = || watch.as_ref().map(|w| w.commands()).unwrap_or_default();
    let report = match role {
        Role::Timed => {
            let mut rng = Rng::new(args.seed).fork(&plan.name);
            let exec = TimedExecutor::new(&mut agent, args.durations, &mut rng)
                .map_err(CliError::input)?;
            let mut m = Member::new(agent, transport, exec);
            let r = run_member(
                &mut m,
                &clock,
                &plan.cfg,
                &mut RobotYields,
                &mut GiveUp,
                &mut Vec::new,
                &mut commands,
                &mut |l| out.line(l),
            );
            summary(
                &out,
                &plan,
                r.map_err(CliError::runtime)?,
                m.transport.stats().rejected,
            )
        }
        Role::Baxter(side, b) => {
            let (world, view) = *b;
            let (report, rejected) = run_baxter(
                args,
                &plan,
                agent,
                transport,
                side,
                (world, view.as_ref()),
                &clock,
                &out,
                &mut commands,
                watch.as_ref(),
            )?;
            summary(&out, &plan, report, rejected)
        }
        Role::Human(b) => {
            let (world, view) = *b;
            let (report, rejected) = run_human(
                args,
                &plan,
                agent,
                transport,
                &world,
                &view,
                &clock,
                &out,
                watch.as_ref(),
            )?;
            summary(&out, &plan, report, rejected)
        }
    };
    Ok(report)
}

fn up_line(args: &AgentArgs, plan: &Plan, out: &Out, epoch: f64) {
    let robot = match (args.human, args.robot, args.arm) {
        (true, _, _) => "none (a person, watched by the lab's camera)".into(),
        (_, RobotKind::Baxter, Some(side)) => format!("baxter {side} arm"),
        _ => "none".into(),
    };
    out.line(&format!(
        "{:.3} {} up: tree {:016x} ({} behaviors), robot {robot}, domain {}, topic rt/{}, security {}, epoch {epoch:.6}",
        out.clock.now().as_secs_f64(),
        plan.name,
        plan.tree.hash,
        plan.tree.behaviors.len(),
        args.domain,
        args.topic.trim_start_matches('/'),
        match &args.security {
            Some(d) => d.display().to_string(),
            None => "off".into(),
        }
    ));
}

fn summary(out: &Out, plan: &Plan, r: MemberReport, rejected: u64) -> ExitCode {
    let mine = r.executed.iter().filter(|e| e.finished).count();
    out.line(&format!(
        "{:.3} {} summary: completed={} done_at={} behaviors_by_me={mine} sent={} received={} rejected={rejected} ticks={}",
        r.end.as_secs_f64(),
        plan.name,
        r.completed,
        r.done_at.map(|t| format!("{:.3}", t.as_secs_f64())).unwrap_or_else(|| "-".into()),
        r.messages_sent,
        r.messages_received,
        r.ticks
    ));
    if r.completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// Connect to Baxter, enable it, and run the member loop with the arm executor.
#[allow(clippy::too_many_arguments)]
fn run_baxter(
    args: &AgentArgs,
    plan: &Plan,
    mut agent: Agent,
    transport: DdsTransport,
    side: Side,
    (world, view): (StaticWorld, Option<&teamtree::lab::person::CameraView>),
    clock: &WallClock,
    out: &Out,
    commands: &mut dyn FnMut() -> Vec<teamtree_runtime::Command>,
    watch: Option<&super::view::TeamWatch>,
) -> Result<(MemberReport, u64), CliError> {
    let dds = BaxterDds {
        domain_id: args.domain,
        only_networks: args.only_network.clone(),
    };
    let robot = teamtree::lab::devices::connect_enabled(BaxterConfig {
        dds: dds.clone(),
        node_name: format!("teamtree_{}", teamtree_drivers::dds::node_name(&plan.name)),
        tolerance: args.goal_tolerance,
        settle_timeout: Duration::from_secs_f64(args.settle_time),
        path_tolerance: args.path_tolerance,
        settings: Some(RobotSettings {
            speed_ratio: args.speed_ratio,
            ..RobotSettings::default()
        }),
        ..BaxterConfig::default()
    })?;
    let gripper = robot.gripper(side);
    gripper
        .prepare(Duration::from_secs(15))
        .map_err(CliError::runtime_in(format!(
            "Baxter {side} gripper (calibrate, configure)"
        )))?;
    out.say(&format!(
        "connected to Baxter: {side} arm enabled, gripper calibrated, speed ratio {}",
        robot.speed_ratio()
    ));
    let speech = open_speech(args, plan, out)?;
    // With --serve the page hears too: its questions and answers are the dialogue's.
    let speech = match watch {
        Some(w) => w.ears(speech, &plan.name, Arc::new(clock.clone())),
        None => speech,
    };
    let kin =
        teamtree_kinematics::ArmKinematics::from_model(&teamtree_urdf::baxter(), side.chain())
            .map_err(CliError::runtime_in(format!(
                "Baxter URDF, chain {}",
                side.chain()
            )))?;
    let world = world.stamped(clock);
    let targets = world.targets();
    let pours = world.pours();
    let world: Arc<dyn World> = match view {
        None => Arc::new(world),
        Some(view) => {
            let seen = robot_eyes(args, plan, &world, view, out)?;
            if let Some(w) = watch {
                w.show_camera(seen.clone());
            }
            seen
        }
    };
    let exec = ArmExecutor::new(
        &plan.name,
        side,
        kin,
        Arc::new(robot.raw_arm(side)),
        Arc::new(gripper),
        world.clone(),
        targets.clone(),
    )
    .with_pours(pours)
    .with_velocity_scale(robot.speed_ratio());
    set_potentials(&mut agent, &exec, world.as_ref());
    if args.allocation == "time" {
        set_durations(&mut agent, &exec, args.person_wait, out)?;
    }
    let o = out.clone();
    let mut faults = SpokenFaults::new(speech.clone())
        .map_err(CliError::runtime)?
        .answer_timeout(Duration::from_secs_f64(args.answer_timeout))
        .printer(Box::new(move |at, what| {
            o.line(&format!("{:.3} {} {what}", at.as_secs_f64(), o.name))
        }));
    let o = out.clone();
    let mut collisions = SpokenCollisions::new(&plan.tree, speech)
        .map_err(CliError::runtime)?
        .answer_timeout(Duration::from_secs_f64(args.answer_timeout))
        .printer(Box::new(move |at, what| {
            o.line(&format!("{:.3} {} {what}", at.as_secs_f64(), o.name))
        }));
    let mut m = Member::new(agent, transport, exec);
    let tree = plan.tree.clone();
    let by_object: BTreeMap<String, NodeId> = tree
        .behaviors
        .iter()
        .filter_map(|b| Some((tree.node(*b).behavior()?.object.clone(), *b)))
        .collect();
    let w = world.clone();
    let mut world_done = move || match w.at_targets(&targets, PLACED_WITHIN) {
        Ok(done) => done
            .iter()
            .filter_map(|o| by_object.get(o).copied())
            .collect(),
        Err(e) => {
            tracing::warn!("the world: {e}");
            Vec::new()
        }
    };
    let report = run_member(
        &mut m,
        clock,
        &plan.cfg,
        &mut collisions,
        &mut faults,
        &mut world_done,
        commands,
        &mut |l| out.line(l),
    )
    .map_err(CliError::runtime)?;
    Ok((report, m.transport.stats().rejected))
}

/// The world a robot reads through the lab camera of `view`: the coloured objects as the camera
/// sees them, the others from the world file and the arm's own placements.
fn robot_eyes(
    args: &AgentArgs,
    plan: &Plan,
    world: &StaticWorld,
    view: &teamtree::lab::person::CameraView,
    out: &Out,
) -> Result<Arc<teamtree_perception::CameraWorld>, CliError> {
    let seen = view.open(&eyes_link(args, plan), world, &plan.name)?;
    out.say(&format!(
        "sees the objects through camera {} ({}): {}",
        view.camera.name,
        view.camera.color,
        tracked_names(view)
    ));
    Ok(seen)
}

/// The ROS node a member's camera view subscribes through.
fn eyes_link(args: &AgentArgs, plan: &Plan) -> RosLink {
    RosLink {
        domain_id: args.domain,
        only_networks: args.only_network.clone(),
        node_name: format!(
            "teamtree_{}_eyes",
            teamtree_drivers::dds::node_name(&plan.name)
        ),
        security: args.security.clone(),
    }
}

/// The objects of `view` the camera tracks (by colour or marker), as a list for a person to
/// read.
fn tracked_names(view: &teamtree::lab::person::CameraView) -> String {
    let mut tracked: Vec<String> = view
        .objects
        .iter()
        .filter(|(_, _, s)| s.is_some())
        .map(|(n, _, _)| n.clone())
        .collect();
    for (object, id) in view.markers.iter().flat_map(|(_, ids)| ids) {
        tracked.push(format!("{object} (marker {id})"));
    }
    if tracked.is_empty() {
        "none (all from the world file)".to_string()
    } else {
        tracked.join(", ")
    }
}

/// Watch the person through the lab's camera and be their member of the team: the intent
/// system's Started and Done on the camera's frames become this member's state.
#[allow(clippy::too_many_arguments)]
fn run_human(
    args: &AgentArgs,
    plan: &Plan,
    agent: Agent,
    transport: DdsTransport,
    world: &StaticWorld,
    view: &teamtree::lab::person::CameraView,
    clock: &WallClock,
    out: &Out,
    watch: Option<&super::view::TeamWatch>,
) -> Result<(MemberReport, u64), CliError> {
    let seen = view.open(&eyes_link(args, plan), world, &plan.name)?;
    if let Some(w) = watch {
        w.show_camera(seen.clone());
    }
    let starts: Vec<(String, [f64; 3])> = view
        .objects
        .iter()
        .map(|(n, p, _)| (n.clone(), *p))
        .collect();
    out.say(&format!(
        "watching through camera {} ({}); objects tracked: {}",
        view.camera.name,
        view.camera.color,
        tracked_names(view)
    ));
    let o = out.clone();
    let mut watcher = PersonWatcher::new(
        seen.clone(),
        plan.tree.clone(),
        &starts,
        &view.targets,
        IntentConfig::default(),
    )
    .map_err(CliError::runtime)?
    .printer(Box::new(move |at, what| {
        o.line(&format!("{:.3} {} {what}", at.as_secs_f64(), o.name))
    }));
    let mut m = Member::new(agent, transport, Watched);
    let report = run_member(
        &mut m,
        clock,
        &plan.cfg,
        &mut RobotYields,
        &mut watcher,
        &mut Vec::new,
        &mut Vec::new,
        &mut |l| out.line(l),
    )
    .map_err(CliError::runtime)?;
    let (frames, hands) = seen.sightings();
    out.say(&format!(
        "camera frames looked at {frames}, hand seen in {hands}"
    ));
    Ok((report, m.transport.stats().rejected))
}

/// Activation potentials: the nearer arm is the better one for an object.
fn set_potentials(agent: &mut Agent, exec: &ArmExecutor, world: &dyn World) {
    let tree = agent.tree().clone();
    for b in &tree.behaviors {
        let p = tree
            .node(*b)
            .behavior()
            .and_then(|beh| world.object(&beh.object).ok())
            .map_or(0.0, |o| exec.potential_at(o.position));
        agent.set_potential(*b, p);
    }
}

/// The time-aware allocation from the arm's planned durations (from where it is now); the
/// seed's rule stays when it can plan none of them (it says so).
fn set_durations(
    agent: &mut Agent,
    exec: &ArmExecutor,
    person_wait: f64,
    out: &Out,
) -> Result<(), CliError> {
    if !(person_wait.is_finite() && (0.0..=600.0).contains(&person_wait)) {
        return Err(format!("--person-wait {person_wait}: expected 0 to 600 seconds").into());
    }
    let tree = agent.tree().clone();
    let estimates = teamtree::run::timing::robot_durations(&tree, exec);
    if estimates.iter().all(|(_, d)| d.is_none()) {
        out.say("plans none of the behaviors from where the arm is: claims by the seed's rule");
        return Ok(());
    }
    let listed: Vec<String> = estimates
        .iter()
        .map(|(b, d)| match d {
            Some(s) => format!("{} {s:.1} s", tree.label(*b)),
            None => format!("{} (cannot plan)", tree.label(*b)),
        })
        .collect();
    out.say(&format!("expects to take: {}", listed.join(", ")));
    agent.use_time(teamtree_runtime::AllocationConfig {
        person_wait: std::time::Duration::from_secs_f64(person_wait),
        ..teamtree_runtime::AllocationConfig::default()
    });
    for (b, d) in estimates {
        agent.set_duration(b, d);
    }
    Ok(())
}

fn open_speech(args: &AgentArgs, plan: &Plan, out: &Out) -> Result<Arc<dyn Speech>, CliError> {
    Ok(match args.speech {
        SpeechKind::Text => {
            let o = out.clone();
            Arc::new(ConsoleSpeech::stdin(Box::new(move |text| {
                o.say(&format!("say \"{text}\""))
            })))
        }
        SpeechKind::Ros => Arc::new(
            RosSpeech::new(
                &SpeechTopics::default(),
                &RosLink {
                    domain_id: args.domain,
                    only_networks: args.only_network.clone(),
                    node_name: format!(
                        "teamtree_{}_speech",
                        teamtree_drivers::dds::node_name(&plan.name)
                    ),
                    security: args.security.clone(),
                },
            )
            .map_err(CliError::runtime_in("ROS speech"))?,
        ),
        SpeechKind::Audio => {
            teamtree::lab::devices::local_audio(&teamtree_drivers::dds::node_name(&plan.name))?
        }
    })
}

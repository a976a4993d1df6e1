//! `teamtree view`: the live view of a recorded run (an MCAP bag, with a time slider) or of a
//! team working on a DDS domain now (its agents' PeerState).

use std::collections::BTreeMap;
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_drivers::bag::{read_bag, PEER_STATE_TOPIC};
use teamtree_drivers::intent_topics::{
    DialogueTurn, IntentSubscriber, ObjectStatus, RunEvent, DIALOGUE_TOPIC, EVENTS_TOPIC,
    OBJECT_STATUS_TOPIC,
};
use teamtree_drivers::types::{PeerState, RosMessage};
use teamtree_drivers::{DdsConfig, DdsTransport, RosLink};
use teamtree_runtime::PeerMessage;
use teamtree_tree::FlatTree;
use teamtree_view::{Feed, ObjectRow, Recorded, ViewServer};

use crate::commands::{load_tree, CliError};

/// A run's events at their run times.
type Timeline = Vec<(f64, Recorded)>;

/// The metadata record a run's bag carries its tree in (`teamtree run --record`).
pub const BAG_METADATA: &str = "teamtree";

/// Serve the live view of a recorded bag (with a time slider) or of a team on a DDS domain.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  teamtree run examples/tea_table.scenario.yaml --record run.mcap\n  teamtree view run.mcap\n  teamtree view --ros-domain 7 --tree examples/tea_table.tree --only-network 127.0.0.1"
)]
pub struct ViewArgs {
    /// An MCAP bag recorded by `teamtree run --record` (which carries its tree) or by
    /// `teamtree bag record` on the team's topics (give --tree).
    #[arg(required_unless_present = "ros_domain")]
    pub bag: Option<PathBuf>,
    /// Watch the team working on this ROS 2 domain now (subscribes to PeerState).
    #[arg(long, value_name = "DOMAIN", conflicts_with = "bag")]
    pub ros_domain: Option<u16>,
    /// The task tree (a file in notation or YAML, or notation): needed for a DDS domain and
    /// for a bag that does not carry it; must be the tree the agents run.
    #[arg(long, value_name = "TREE")]
    pub tree: Option<String>,
    /// The team topic (ROS name) on the DDS domain.
    #[arg(long, default_value = teamtree_drivers::dds::DEFAULT_TOPIC)]
    pub topic: String,
    /// Use only the interface with this address (e.g. 127.0.0.1); repeatable.
    #[arg(long, value_name = "ADDR", requires = "ros_domain")]
    pub only_network: Vec<IpAddr>,
    /// Where to serve the page (default: loopback, a free port; printed on start).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:0")]
    pub serve: SocketAddr,
    /// Allow an address other than loopback.
    #[arg(long)]
    pub serve_remote: bool,
    /// Stop after this many seconds (default: until interrupted).
    #[arg(long, value_name = "SECS")]
    pub for_secs: Option<f64>,
}

pub fn run(a: &ViewArgs) -> Result<ExitCode, CliError> {
    let until = match a.for_secs {
        Some(s) if s.is_finite() && s >= 0.0 => Some(Instant::now() + Duration::from_secs_f64(s)),
        Some(s) => return Err(CliError::input(format!("--for-secs {s} must be 0 or more"))),
        None => None,
    };
    let given = a
        .tree
        .as_deref()
        .map(|t| load_tree(t).map(|n| Arc::new(FlatTree::new(&n))))
        .transpose()
        .map_err(CliError::input)?;
    match (&a.bag, a.ros_domain) {
        (Some(bag), _) => {
            let (tree, events) = replay_of(bag, given).map_err(CliError::input)?;
            let feed = Feed::replay(tree, events);
            let server = start(a, feed.clone())?;
            eprintln!(
                "replaying {} ({:.2} s) at {}",
                bag.display(),
                feed.replay_end().unwrap_or(0.0),
                server.url()
            );
            serve_until(until, || Ok(()))
        }
        (None, Some(domain)) => {
            let tree = given.ok_or(CliError::from(
                "--ros-domain needs --tree: PeerState names nodes by index",
            ))?;
            watch_domain(a, domain, tree, until)
        }
        (None, None) => Err(CliError::from("give a bag or --ros-domain")),
    }
}

fn start(a: &ViewArgs, feed: Arc<Feed>) -> Result<ViewServer, CliError> {
    let server = ViewServer::start(feed, a.serve, a.serve_remote).map_err(CliError::from)?;
    eprintln!("live view: {}  token: {}", server.url(), server.token);
    Ok(server)
}

/// Keep serving (calling `each` ten times a second) until `until` or an interrupt.
fn serve_until(
    until: Option<Instant>,
    mut each: impl FnMut() -> Result<(), CliError>,
) -> Result<ExitCode, CliError> {
    while until.is_none_or(|u| Instant::now() < u) {
        each()?;
        std::thread::sleep(Duration::from_millis(100));
    }
    Ok(ExitCode::SUCCESS)
}

/// The team on `domain`: every PeerState as it comes, at seconds since the view started.
fn watch_domain(
    a: &ViewArgs,
    domain: u16,
    tree: Arc<FlatTree>,
    until: Option<Instant>,
) -> Result<ExitCode, CliError> {
    let mut dds = DdsTransport::new(&DdsConfig {
        domain_id: domain,
        topic: a.topic.clone(),
        node_name: "teamtree_view".into(),
        only_networks: a.only_network.clone(),
        ..DdsConfig::default()
    })
    .map_err(CliError::runtime_in(format!("--ros-domain {domain}")))?;
    let feed = Feed::new(tree);
    feed.watch_only();
    let _server = start(a, feed.clone())?;
    let link = intent_link(&a.only_network, domain, None);
    let mut pump = Pump::new(feed, Some(&link));
    serve_until(until, || {
        pump.drain(&mut dds);
        Ok(())
    })
}

/// An intent system's belief about one object, as the page's table row at `t`.
fn object_row(o: ObjectStatus, t: f64) -> Recorded {
    Recorded::Object(ObjectRow {
        person: o.person,
        object: o.object,
        sim_score: o.sim_score,
        chance: o.chance,
        started: o.started,
        done: o.done,
        t,
    })
}

/// A dialogue turn: a question opens, a resolution closes.
fn turn(d: DialogueTurn) -> Recorded {
    Recorded::Turn {
        speaker: d.speaker,
        text: d.text,
        resolution: (!d.resolution.is_empty()).then_some(d.resolution),
    }
}

/// The robots' `/robot/joint_states` (sensor_msgs/JointState, as Baxter publishes them), the
/// latest position of each joint, handed on at most every [`JOINTS_EVERY`].
struct JointStates {
    reader: teamtree_drivers::baxter::topics::JointStateReader,
    latest: BTreeMap<String, f64>,
    sent: Option<Instant>,
    /// Messages whose names and positions differ in length.
    skipped: u64,
}

const JOINTS_EVERY: Duration = Duration::from_millis(250);

impl JointStates {
    fn open(link: &RosLink) -> Result<JointStates, CliError> {
        let reader = teamtree_drivers::baxter::topics::JointStateReader::open(
            &teamtree_drivers::baxter::BaxterDds {
                domain_id: link.domain_id,
                only_networks: link.only_networks.clone(),
            },
            "teamtree_view_joints",
        )
        .map_err(CliError::runtime)?;
        Ok(JointStates {
            reader,
            latest: BTreeMap::new(),
            sent: None,
            skipped: 0,
        })
    }

    /// Every joint heard since the last hand-on, when one is due. A message whose names and
    /// positions differ in length is skipped (counted).
    fn due(&mut self) -> Option<Vec<(String, f64)>> {
        for m in self.reader.drain() {
            if m.name.len() != m.position.len() {
                self.skipped += 1;
                continue;
            }
            for (n, p) in m.name.into_iter().zip(m.position) {
                if p.is_finite() {
                    self.latest.insert(n, p);
                }
            }
        }
        if self.latest.is_empty() || self.sent.is_some_and(|s| s.elapsed() < JOINTS_EVERY) {
            return None;
        }
        self.sent = Some(Instant::now());
        Some(std::mem::take(&mut self.latest).into_iter().collect())
    }
}

/// Moves what the DDS readers heard into a feed: peer states, and the intent system's object
/// status and dialogue turns when someone publishes them (`teamtree run --ros-domain`).
struct Pump {
    feed: Arc<Feed>,
    intent: Option<IntentSubscriber>,
    joints: Option<JointStates>,
    t0: Instant,
    /// Messages of another tree (said once).
    refused: u64,
}

impl Pump {
    /// `link`: where to hear object status and dialogue turns; without one (or when that
    /// fails, said once) the page shows peer states only.
    fn new(feed: Arc<Feed>, link: Option<&RosLink>) -> Pump {
        let intent = link.and_then(|l| match IntentSubscriber::new(l) {
            Ok(s) => Some(s),
            Err(e) => {
                eprintln!("the live view hears no object status or dialogue: {e}");
                None
            }
        });
        let joints = link.and_then(|l| match JointStates::open(l) {
            Ok(j) => Some(j),
            Err(e) => {
                eprintln!("the live view hears no joint states: {e}");
                None
            }
        });
        Pump {
            feed,
            intent,
            joints,
            t0: Instant::now(),
            refused: 0,
        }
    }

    fn drain(&mut self, dds: &mut DdsTransport) {
        let t = self.t0.elapsed().as_secs_f64();
        let hash = self.feed.tree().hash;
        for s in dds.drain_states() {
            match PeerMessage::try_from(&s) {
                Ok(m) if m.tree_hash == hash => self.feed.peer_state(t, &m),
                Ok(m) => {
                    self.refused += 1;
                    if self.refused == 1 {
                        eprintln!(
                            "{} runs another tree (hash {:016x}, the view's is {hash:016x}): not shown",
                            m.from, m.tree_hash
                        );
                    }
                }
                Err(e) => tracing::warn!("a garbled PeerState: {e}"),
            }
        }
        if let Some(j) = self.joints.as_mut() {
            if let Some(positions) = j.due() {
                self.feed.joints(t, &positions);
            }
        }
        if let Some(intent) = self.intent.as_mut() {
            let (status, turns) = intent.drain();
            for o in status {
                self.feed.apply(t, &object_row(o, t));
            }
            // No run's lines on the wire: each turn goes into the transcript as it is said.
            for d in turns {
                self.feed.line(t, &d.speaker, &d.text);
                self.feed.apply(t, &turn(d));
            }
        }
        self.feed.clock(t);
    }
}

/// A speech device that also asks on the page and hears the page's answers.
struct PageEars {
    inner: Arc<dyn teamtree_hal::Speech>,
    feed: Arc<Feed>,
    answers: Arc<std::sync::Mutex<std::collections::VecDeque<String>>>,
    robot: String,
    clock: Arc<dyn teamtree_hal::Clock>,
}

impl teamtree_hal::Speech for PageEars {
    fn say(&self, text: &str) -> Result<(), teamtree_hal::HalError> {
        if text.trim_end().ends_with('?') {
            self.feed.ask(&self.robot, "the person", text);
        }
        self.inner.say(text)
    }

    fn listen(
        &self,
        timeout: Duration,
    ) -> Result<Option<teamtree_hal::Utterance>, teamtree_hal::HalError> {
        let typed = self
            .answers
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .pop_front();
        if let Some(text) = typed {
            return Ok(Some(teamtree_hal::Utterance {
                stamp: self.clock.now(),
                text,
                confidence: 1.0,
            }));
        }
        let heard = self.inner.listen(timeout)?;
        if heard.is_some() {
            // Answered aloud: the page's question is no longer open.
            self.feed.close_question();
        }
        Ok(heard)
    }
}

fn intent_link(only: &[IpAddr], domain: u16, security: Option<std::path::PathBuf>) -> RosLink {
    RosLink {
        domain_id: domain,
        only_networks: only.to_vec(),
        node_name: "teamtree_view_intent".into(),
        security,
    }
}

/// The team on a DDS domain in the live view, from a thread of its own while the caller works
/// (`teamtree agent --serve`: the page shows what the whole team says on the wire). Dropping it
/// stops it.
pub struct TeamWatch {
    server: ViewServer,
    /// Answers typed on the page, for [`PageEars`].
    answers: Arc<std::sync::Mutex<std::collections::VecDeque<String>>>,
    /// Threads that put cameras' pictures on the page.
    cameras: std::sync::Mutex<Vec<std::thread::JoinHandle<()>>>,
    feed: Arc<Feed>,
    /// When the view started (the page's clock).
    t0: Instant,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl TeamWatch {
    pub fn start(
        dds: DdsConfig,
        tree: Arc<FlatTree>,
        addr: SocketAddr,
        allow_remote: bool,
        controls: bool,
    ) -> Result<TeamWatch, CliError> {
        let feed = Feed::new(tree);
        if !controls {
            feed.watch_only();
        }
        let t0 = Instant::now();
        let server =
            ViewServer::start(feed.clone(), addr, allow_remote).map_err(CliError::runtime)?;
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready) = std::sync::mpsc::channel();
        let stopping = stop.clone();
        let watched = feed.clone();
        let thread = std::thread::Builder::new()
            .name("teamtree-view-dds".into())
            .spawn(move || {
                let mut reader = match DdsTransport::new(&dds) {
                    Ok(r) => {
                        let _ = ready_tx.send(Ok(()));
                        r
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e.to_string()));
                        return;
                    }
                };
                let link = intent_link(&dds.only_networks, dds.domain_id, dds.security.clone());
                let mut pump = Pump::new(watched, Some(&link));
                pump.t0 = t0;
                while !stopping.load(Ordering::SeqCst) {
                    pump.drain(&mut reader);
                    std::thread::sleep(Duration::from_millis(50));
                }
            })
            .map_err(CliError::runtime_in("the live view's DDS reader"))?;
        ready
            .recv()
            .map_err(|_| "the live view's DDS reader ended at start".to_string())?
            .map_err(CliError::runtime_in("the live view's DDS reader"))?;
        Ok(TeamWatch {
            server,
            answers: Default::default(),
            cameras: std::sync::Mutex::new(Vec::new()),
            feed,
            t0,
            stop,
            thread: Some(thread),
        })
    }

    pub fn url(&self) -> String {
        self.server.url()
    }

    pub fn token(&self) -> &str {
        &self.server.token
    }

    /// Show what `camera` sees, with what perception found drawn on it, on the page: a
    /// picture of its last look every [`teamtree::run::PICTURE_EVERY`] (from a thread of its
    /// own that ends with the view).
    pub fn show_camera(&self, camera: Arc<teamtree_perception::CameraWorld>) {
        let (feed, stop, t0) = (self.feed.clone(), self.stop.clone(), self.t0);
        let name = camera.camera_name().to_string();
        let shown = std::thread::Builder::new()
            .name("teamtree-view-camera".into())
            .spawn(move || {
                while !stop.load(Ordering::SeqCst) {
                    std::thread::sleep(teamtree::run::PICTURE_EVERY);
                    match camera.picture() {
                        Ok(Some(png)) => feed.picture(t0.elapsed().as_secs_f64(), &name, png),
                        Ok(None) => {}
                        Err(e) => tracing::warn!("camera {name}'s picture: {e}"),
                    }
                }
            });
        match shown {
            Ok(t) => self
                .cameras
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(t),
            Err(e) => eprintln!("the live view shows no camera: {e}"),
        }
    }

    /// The agent's speech device with the page as a second pair of ears: the robot's questions
    /// are put on the page too, and an answer given there is heard as if spoken (the next
    /// `listen`), the same event for the dialogue as a spoken "yes".
    pub fn ears(
        &self,
        speech: Arc<dyn teamtree_hal::Speech>,
        robot: &str,
        clock: Arc<dyn teamtree_hal::Clock>,
    ) -> Arc<dyn teamtree_hal::Speech> {
        Arc::new(PageEars {
            inner: speech,
            feed: self.feed.clone(),
            answers: self.answers.clone(),
            robot: robot.to_string(),
            clock,
        })
    }

    /// What the page asked of this member since the last call (with the token: the server
    /// checked it), shown on the page as the member's status. An answer goes to the member's
    /// ears ([`TeamWatch::ears`]).
    pub fn commands(&self) -> Vec<teamtree_runtime::Command> {
        use teamtree_runtime::Command;
        use teamtree_view::{Control, RunStatus};
        let t = self.t0.elapsed().as_secs_f64();
        let mut out = Vec::new();
        for c in self.feed.take_controls() {
            let (command, status) = match c {
                Control::Pause => (Command::Pause, RunStatus::Paused),
                Control::Resume => (Command::Resume, RunStatus::Running),
                Control::Stop => (Command::Stop, RunStatus::Stopped),
                Control::Answer { text, .. } => {
                    self.feed.close_question();
                    self.answers
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .push_back(text);
                    continue;
                }
            };
            self.feed.set_status(status, t);
            out.push(command);
        }
        out
    }
}

impl Drop for TeamWatch {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        let cameras = std::mem::take(self.cameras.get_mut().unwrap_or_else(|p| p.into_inner()));
        for t in cameras {
            let _ = t.join();
        }
    }
}

/// The bag's tree (its metadata, or `given`) and its events at run time.
fn replay_of(
    bag: &Path,
    given: Option<Arc<FlatTree>>,
) -> Result<(Arc<FlatTree>, Timeline), CliError> {
    let (scan, messages) = read_bag(bag).map_err(CliError::input)?;
    let recorded = scan
        .metadata
        .get(BAG_METADATA)
        .and_then(|m| m.get("tree"))
        .map(|t| {
            teamtree_tree::load(t, &format!("{} (metadata)", bag.display()))
                .map(|n| Arc::new(FlatTree::new(&n)))
                .map_err(CliError::input)
        })
        .transpose()?;
    let tree = given.or(recorded).ok_or_else(|| {
        format!(
            "{} does not carry its tree (recorded by another tool?): give --tree",
            bag.display()
        )
    })?;
    let reg = teamtree_drivers::bag::full_registry().map_err(CliError::runtime)?;
    let topics: BTreeMap<u16, &str> = scan
        .channels
        .values()
        .map(|c| (c.id, c.topic.as_str()))
        .collect();
    // A run's bag is stamped with the run's clock; one recorded from a live team, with the
    // wall clock: it starts at its first message.
    let first = messages.iter().map(|m| m.log_time).min().unwrap_or(0);
    let origin = if first > 1_000_000_000_000_000 {
        first
    } else {
        0
    };
    let mut events = Vec::new();
    let mut bad: Vec<String> = Vec::new();
    let mut other_tree = 0usize;
    for m in &messages {
        let t = m.log_time.saturating_sub(origin) as f64 * 1e-9;
        let decoded = match topics.get(&m.channel_id).copied() {
            Some(PEER_STATE_TOPIC) => PeerState::from_payload(&reg, &m.data)
                .and_then(|s| PeerMessage::try_from(&s))
                .map(|p| {
                    if p.tree_hash != tree.hash {
                        other_tree += 1;
                        None
                    } else {
                        Some(Recorded::Peer(p))
                    }
                }),
            Some(EVENTS_TOPIC) => RunEvent::from_payload(&reg, &m.data).map(|e| {
                Some(Recorded::Line {
                    agent: e.agent,
                    text: e.text,
                })
            }),
            Some(OBJECT_STATUS_TOPIC) => {
                ObjectStatus::from_payload(&reg, &m.data).map(|o| Some(object_row(o, t)))
            }
            Some(DIALOGUE_TOPIC) => {
                DialogueTurn::from_payload(&reg, &m.data).map(|d| Some(turn(d)))
            }
            _ => Ok(None),
        };
        match decoded {
            Ok(Some(e)) => events.push((t, e)),
            Ok(None) => {}
            Err(e) => bad.push(format!("message {} at {t:.3} s: {e}", m.sequence)),
        }
    }
    if let Some(first) = bad.first() {
        eprintln!(
            "{}: {} message(s) could not be decoded and are not shown; the first: {first}",
            bag.display(),
            bad.len()
        );
    }
    if other_tree > 0 {
        let shown = events
            .iter()
            .filter(|(_, e)| matches!(e, Recorded::Peer(_)))
            .count();
        if shown == 0 {
            return Err(format!(
                "none of the {other_tree} peer states in {} runs the tree given (hash {:016x})",
                bag.display(),
                tree.hash
            )
            .into());
        }
        eprintln!("{other_tree} peer state(s) of another tree are not shown");
    }
    Ok((tree, events))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::VecDeque;
    use std::sync::Mutex;
    use teamtree_hal::{HalError, Speech, Time, Utterance};
    use teamtree_runtime::{AgentId, Collision, CollisionHook, CollisionResolution};

    /// A room where nobody speaks.
    struct Silent;

    impl Speech for Silent {
        fn say(&self, _: &str) -> Result<(), HalError> {
            Ok(())
        }
        fn listen(&self, _: Duration) -> Result<Option<Utterance>, HalError> {
            Ok(None)
        }
    }

    /// `agent --serve`: the robot's collision question goes on the page, and the page's
    /// answer settles the spoken dialogue as a spoken one would.
    #[test]
    fn the_pages_answer_settles_a_spoken_collision_dialogue() {
        let tree = Arc::new(FlatTree::new(
            &teamtree_tree::parse("((PLACE cup)THEN(PLACE apple))").expect("tree"),
        ));
        let feed = Feed::new(tree.clone());
        let answers: Arc<Mutex<VecDeque<String>>> = Arc::default();
        let ears: Arc<dyn Speech> = Arc::new(PageEars {
            inner: Arc::new(Silent),
            feed: feed.clone(),
            answers: answers.clone(),
            robot: "left".into(),
            clock: Arc::new(teamtree_hal::SimClock::new()),
        });
        let mut hook = teamtree_executor::SpokenCollisions::new(&tree, ears)
            .expect("hook")
            .answer_timeout(Duration::from_secs(30));
        let cup = tree.find_object("cup").expect("cup");
        let at = |s: f64| Collision {
            at: Time::from_secs_f64(s),
            robot: AgentId::new("left"),
            robot_node: cup,
            human: AgentId::new("human1"),
            human_node: cup,
            episode: 1,
        };
        assert_eq!(hook.on_collision(&at(0.0)), CollisionResolution::Pending);
        let q = feed.question().expect("the question is on the page");
        assert_eq!(q.robot, "left");
        assert!(q.text.ends_with("Should I grab the cup?"), "{}", q.text);
        assert_eq!(
            hook.on_collision(&at(1.0)),
            CollisionResolution::Pending,
            "nobody answered yet"
        );
        answers
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push_back("No".into());
        assert_eq!(
            hook.on_collision(&at(2.0)),
            CollisionResolution::HumanContinues
        );
    }
}

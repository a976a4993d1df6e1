//! [`Feed`]: what the page shows, built from what any team already publishes (each agent's
//! `PeerMessage`, the lines and dialogue turns of a run), and what the page sends back
//! ([`Control`]s). Every change is kept in the model (a page that connects late gets the whole
//! picture at once) and broadcast as one JSON event to the pages connected.
//!
//! The timing diagram is derived from the messages alone: an agent's bar on a behavior opens
//! when its `working` names it and closes when `working` changes; it ended in *done* when the
//! agent's own message then counts the behavior done, else *stopped*. So the same feed serves a
//! run on the twin, a team on a DDS domain and a replayed bag.

use std::collections::{BTreeMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, RwLock};

use serde::Serialize;
use serde_json::{json, Value};
use teamtree_runtime::{AgentKind, PeerMessage};
use teamtree_tree::{FlatKind, FlatTree, NodeId};
use tokio::sync::broadcast;

/// What the page asks of the team. Controls and answers come only with the right token.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Control {
    Pause,
    Resume,
    /// Stop the run: every arm holds where it is.
    Stop,
    /// The person's answer to the open question `question`, as if spoken.
    Answer {
        question: u64,
        person: String,
        text: String,
    },
}

/// One recorded event of a run, for a replay ([`Feed::replay`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Recorded {
    Peer(PeerMessage),
    Line {
        agent: String,
        text: String,
    },
    /// The intent system's belief about one object for one person.
    Object(ObjectRow),
    /// A dialogue turn: a robot's question opens, a turn with a resolution closes.
    Turn {
        speaker: String,
        text: String,
        resolution: Option<String>,
    },
}

/// Where the run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    #[default]
    Running,
    Paused,
    Stopped,
    Finished,
}

#[derive(Debug, Clone, Serialize)]
struct AgentView {
    name: String,
    kind: &'static str,
    /// The sender's clock at its last message (s).
    t: f64,
    done: Vec<usize>,
    working: Option<usize>,
    claim: Option<usize>,
    /// Behaviors this agent sees as eligible (seed Fig. 4.5 "active"), when it says so (a
    /// run on the twin; not on the wire).
    eligible: Vec<usize>,
}

#[derive(Debug, Clone, Serialize)]
struct Bar {
    agent: String,
    node: usize,
    label: String,
    start: f64,
    end: Option<f64>,
    outcome: Option<&'static str>,
}

#[derive(Debug, Clone, Serialize)]
struct Said {
    t: f64,
    agent: String,
    text: String,
}

/// One row of the object status table: what the intent system believes `person` does with
/// `object` (seed Table 4.1: SimScore, Chance, Started, Done).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ObjectRow {
    pub person: String,
    pub object: String,
    pub sim_score: f64,
    pub chance: u32,
    pub started: bool,
    pub done: bool,
    /// When it last changed (s).
    pub t: f64,
}

/// An open question of a dialogue.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Question {
    pub id: u64,
    pub robot: String,
    pub person: String,
    pub text: String,
}

#[derive(Default)]
struct Model {
    t: f64,
    status: RunStatus,
    agents: BTreeMap<String, AgentView>,
    bars: Vec<Bar>,
    /// Index of each agent's open bar.
    open: BTreeMap<String, usize>,
    lines: Vec<Said>,
    question: Option<Question>,
    next_question: u64,
    objects: BTreeMap<(String, String), ObjectRow>,
    /// Per agent, each node's (activation level, activation potential), when known.
    levels: BTreeMap<String, Vec<[f64; 2]>>,
    /// Per camera, the number of its latest picture.
    pictures: BTreeMap<String, u64>,
    /// The robots' joint positions as last heard (joint name -> rad or m).
    joints: BTreeMap<String, f64>,
}

/// The live view's model and its subscribers; shared by the run loop and the server.
pub struct Feed {
    /// The tree shown, and as the page draws it; replaced by [`Feed::show_tree`].
    shown: RwLock<(Arc<FlatTree>, Value)>,
    model: Mutex<Model>,
    events: broadcast::Sender<Arc<str>>,
    controls: Mutex<VecDeque<Control>>,
    /// A replay's events, by time; `None` for a live team.
    timeline: Option<Vec<(f64, Recorded)>>,
    /// Set while a seek rebuilds the model: the pages get one snapshot, not every event.
    muted: AtomicBool,
    /// Whether anyone acts on controls and answers (false: a view that only watches).
    controlled: AtomicBool,
    /// Per camera, its latest picture (PNG), kept apart from the model: snapshots carry only
    /// its number, the page fetches the image.
    images: Mutex<BTreeMap<String, Arc<[u8]>>>,
}

/// Events a slow page may fall behind by before it is sent a fresh snapshot instead.
const BACKLOG: usize = 4096;

fn kind_name(k: AgentKind) -> &'static str {
    match k {
        AgentKind::Robot => "robot",
        AgentKind::Human => "human",
        AgentKind::Witness => "witness",
    }
}

/// The tree as the page draws it: every node with its label, kind, parent and children.
fn tree_json(tree: &FlatTree) -> Value {
    let nodes: Vec<Value> = tree
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let id = NodeId(i as u32);
            let kind = match &n.kind {
                FlatKind::Behavior(_) => "behavior".to_string(),
                FlatKind::Goal(g) => g.to_string(),
            };
            let label = match &n.kind {
                FlatKind::Behavior(b) => b.to_string(),
                FlatKind::Goal(g) => g.to_string(),
            };
            json!({
                "id": i,
                "label": label,
                "name": tree.label(id),
                "kind": kind,
                "parent": n.parent.map(|p| p.index()),
                "children": n.children.iter().map(|c| c.index()).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({ "nodes": nodes, "canonical": tree.canonical, "behaviors": tree.behaviors.iter().map(|b| b.index()).collect::<Vec<_>>() })
}

impl Feed {
    pub fn new(tree: Arc<FlatTree>) -> Arc<Feed> {
        Arc::new(Feed::with_timeline(tree, None))
    }

    fn with_timeline(tree: Arc<FlatTree>, timeline: Option<Vec<(f64, Recorded)>>) -> Feed {
        let (events, _) = broadcast::channel(BACKLOG);
        Feed {
            shown: RwLock::new((tree.clone(), tree_json(&tree))),
            model: Mutex::new(Model {
                next_question: 1,
                ..Model::default()
            }),
            events,
            controls: Mutex::new(VecDeque::new()),
            timeline: timeline.clone(),
            muted: AtomicBool::new(false),
            controlled: AtomicBool::new(timeline.is_none()),
            images: Mutex::new(BTreeMap::new()),
        }
    }

    /// A recorded run (events at their run times, in any order), shown at its end; the page
    /// moves through it with [`Feed::seek`].
    pub fn replay(tree: Arc<FlatTree>, mut events: Vec<(f64, Recorded)>) -> Arc<Feed> {
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        let end = events.last().map_or(0.0, |e| e.0);
        let feed = Arc::new(Feed::with_timeline(tree, Some(events)));
        feed.seek(end);
        feed
    }

    /// Nobody acts on controls and answers here (a view of a team run elsewhere): the server
    /// refuses them instead of queueing them for nobody.
    pub fn watch_only(&self) {
        self.controlled.store(false, Ordering::SeqCst);
    }

    /// Whether controls and answers are acted on.
    pub fn controlled(&self) -> bool {
        self.controlled.load(Ordering::SeqCst)
    }

    /// The end of a replay's timeline (`None` for a live team).
    pub fn replay_end(&self) -> Option<f64> {
        self.timeline
            .as_ref()
            .map(|t| t.last().map_or(0.0, |e| e.0))
    }

    /// Show a replay as it was at `t`: the model is rebuilt from the events up to then and
    /// every page is sent the new snapshot. A live team cannot seek: false.
    pub fn seek(&self, t: f64) -> bool {
        let Some(timeline) = &self.timeline else {
            return false;
        };
        let end = self.replay_end().unwrap_or(0.0);
        // A slider gives the end back rounded: within a millisecond of it is the end.
        let t = if t.is_finite() && t < end - 1e-3 {
            t.max(0.0)
        } else {
            end
        };
        self.muted.store(true, Ordering::SeqCst);
        *self.model() = Model {
            next_question: 1,
            ..Model::default()
        };
        for (at, e) in timeline.iter().take_while(|(at, _)| *at <= t) {
            self.apply(*at, e);
        }
        {
            let mut m = self.model();
            m.t = t;
            m.status = if t >= end {
                RunStatus::Finished
            } else {
                RunStatus::Paused
            };
        }
        self.muted.store(false, Ordering::SeqCst);
        self.send(self.snapshot());
        true
    }

    /// One recorded event, as it happened live.
    pub fn apply(&self, t: f64, e: &Recorded) {
        match e {
            Recorded::Peer(m) => self.peer_state(t, m),
            Recorded::Line { agent, text } => self.line(t, agent, text),
            Recorded::Object(row) => self.object_status(ObjectRow { t, ..row.clone() }),
            Recorded::Turn {
                resolution: Some(_),
                ..
            } => self.close_question(),
            Recorded::Turn { speaker, text, .. } if text.trim_end().ends_with('?') => {
                self.ask(speaker, "the person", text);
            }
            Recorded::Turn { .. } => {}
        }
    }

    /// The tree shown now.
    pub fn tree(&self) -> Arc<FlatTree> {
        self.shown
            .read()
            .unwrap_or_else(|p| p.into_inner())
            .0
            .clone()
    }

    /// Show another tree (a learned tree offered for confirmation, the next one after a
    /// "no", the tree a skill's refinement made): the agents, bars, levels and objects of the
    /// old one go; the transcript, the status and the question numbers stay. Pages get a
    /// fresh snapshot.
    pub fn show_tree(&self, tree: Arc<FlatTree>) {
        let mut m = self.model();
        *self.shown.write().unwrap_or_else(|p| p.into_inner()) = (tree.clone(), tree_json(&tree));
        let kept = Model {
            t: m.t,
            status: m.status,
            lines: std::mem::take(&mut m.lines),
            next_question: m.next_question,
            pictures: std::mem::take(&mut m.pictures),
            ..Model::default()
        };
        *m = kept;
        let snap = self.snapshot_of(&m);
        self.send(snap);
        drop(m);
    }

    fn model(&self) -> MutexGuard<'_, Model> {
        self.model.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn send(&self, mut event: Value) {
        if self.muted.load(Ordering::SeqCst) {
            return;
        }
        // When it left (ms since the epoch): the page measures how long until it drew it.
        if let Some(o) = event.as_object_mut() {
            let ms = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64() * 1e3);
            o.insert("sent".into(), json!(ms));
        }
        // No page connected is not an error.
        let _ = self.events.send(Arc::from(event.to_string()));
    }

    /// New events from now on.
    pub fn subscribe(&self) -> broadcast::Receiver<Arc<str>> {
        self.events.subscribe()
    }

    /// Everything the page needs to draw the present: the tree, every agent, the bars, the
    /// transcript, the open question and the status.
    pub fn snapshot(&self) -> Value {
        self.snapshot_of(&self.model())
    }

    fn snapshot_of(&self, m: &Model) -> Value {
        json!({
            "type": "snapshot",
            "t": m.t,
            "status": m.status,
            "tree": self.shown.read().unwrap_or_else(|p| p.into_inner()).1,
            "agents": m.agents.values().collect::<Vec<_>>(),
            "bars": m.bars,
            "lines": m.lines,
            "question": m.question,
            "objects": m.objects.values().collect::<Vec<_>>(),
            "replay": self.replay_end().map(|end| json!({ "end": end })),
            "controls": self.controlled(),
            "pictures": m.pictures,
            "joints": m.joints,
        })
    }

    /// The same snapshot and a subscription taken under one lock: nothing falls between.
    pub fn snapshot_and_subscribe(&self) -> (Value, broadcast::Receiver<Arc<str>>) {
        let m = self.model();
        // Every change is sent while the model is held: what the snapshot has is not sent
        // again, what it lacks comes on the stream.
        let rx = self.events.subscribe();
        (self.snapshot_of(&m), rx)
    }

    /// One agent's message at `t` (seconds on the run's clock).
    pub fn peer_state(&self, t: f64, msg: &PeerMessage) {
        let name = msg.from.to_string();
        let tree = self.tree();
        let done: Vec<usize> = tree
            .behaviors
            .iter()
            .enumerate()
            .filter(|(i, _)| {
                msg.done
                    .get(i / 64)
                    .is_some_and(|w| w & (1u64 << (i % 64)) != 0)
            })
            .map(|(_, b)| b.index())
            .collect();
        let valid = |n: NodeId| n.index() < tree.len();
        let view = AgentView {
            name: name.clone(),
            kind: kind_name(msg.kind),
            t,
            working: msg.working.filter(|n| valid(*n)).map(|n| n.index()),
            claim: msg
                .claim
                .as_ref()
                .map(|c| c.node)
                .filter(|n| valid(*n))
                .map(|n| n.index()),
            done,
            eligible: Vec::new(),
        };
        let mut m = self.model();
        let mut view = view;
        if let Some(old) = m.agents.get(&name) {
            view.eligible.clone_from(&old.eligible);
        }
        m.t = m.t.max(t);
        let mut events = Vec::new();
        let was = m.agents.get(&name).and_then(|a| a.working);
        if was != view.working {
            if let Some(i) = m.open.remove(&name) {
                let finished = was.is_some_and(|n| view.done.contains(&n));
                let bar = &mut m.bars[i];
                bar.end = Some(t);
                bar.outcome = Some(if finished { "done" } else { "stopped" });
                events.push(json!({"type": "bar", "index": i, "bar": bar}));
            }
            if let Some(n) = view.working {
                let bar = Bar {
                    agent: name.clone(),
                    node: n,
                    label: tree.label(NodeId(n as u32)),
                    start: t,
                    end: None,
                    outcome: None,
                };
                let i = m.bars.len();
                events.push(json!({"type": "bar", "index": i, "bar": bar}));
                m.bars.push(bar);
                m.open.insert(name.clone(), i);
            }
        }
        let changed = m.agents.get(&name).is_none_or(|a| {
            a.done != view.done || a.working != view.working || a.claim != view.claim
        });
        if changed {
            events.push(json!({"type": "agent", "agent": view}));
        }
        m.agents.insert(name, view);
        for e in events {
            self.send(e);
        }
        drop(m);
    }

    /// Behaviors `agent` sees as eligible now (what its timeline calls active).
    pub fn eligible(&self, agent: &str, eligible: Vec<usize>) {
        let mut m = self.model();
        let Some(a) = m.agents.get_mut(agent) else {
            return;
        };
        if a.eligible == eligible {
            return;
        }
        a.eligible = eligible;
        let view = a.clone();
        self.send(json!({"type": "agent", "agent": view}));
        drop(m);
    }

    /// Each node's activation level and potential as `agent` sees them (shown on hover).
    pub fn set_levels(&self, agent: &str, levels: Vec<[f64; 2]>) {
        self.model().levels.insert(agent.to_string(), levels);
    }

    /// What [`Feed::set_levels`] last said of `agent`.
    pub fn levels(&self, agent: &str) -> Option<Vec<[f64; 2]>> {
        self.model().levels.get(agent).cloned()
    }

    /// A line of the run (a robot's report, a fault, what someone said).
    pub fn line(&self, t: f64, agent: &str, text: &str) {
        let said = Said {
            t,
            agent: agent.to_string(),
            text: text.to_string(),
        };
        let mut m = self.model();
        m.t = m.t.max(t);
        m.lines.push(said.clone());
        self.send(json!({"type": "line", "line": said}));
        drop(m);
    }

    /// The intent system's belief about one object for one person changed.
    pub fn object_status(&self, row: ObjectRow) {
        let mut m = self.model();
        m.t = m.t.max(row.t);
        m.objects
            .insert((row.person.clone(), row.object.clone()), row.clone());
        self.send(json!({"type": "object", "object": row}));
        drop(m);
    }

    /// A robot asks `person` a question: it is open until answered or replaced.
    pub fn ask(&self, robot: &str, person: &str, text: &str) -> u64 {
        let mut m = self.model();
        if let Some(q) = m
            .question
            .as_ref()
            .filter(|q| q.robot == robot && q.person == person && q.text == text)
        {
            return q.id;
        }
        let q = Question {
            id: m.next_question,
            robot: robot.to_string(),
            person: person.to_string(),
            text: text.to_string(),
        };
        m.next_question += 1;
        m.question = Some(q.clone());
        self.send(json!({"type": "question", "question": q}));
        drop(m);
        q.id
    }

    /// The open question, if any.
    pub fn question(&self) -> Option<Question> {
        self.model().question.clone()
    }

    /// The question is settled (answered by voice or on the page, or the dialogue ended).
    pub fn close_question(&self) {
        let mut m = self.model();
        if m.question.take().is_some() {
            self.send(json!({"type": "question", "question": Value::Null}));
            drop(m);
        }
    }

    pub fn status(&self) -> RunStatus {
        self.model().status
    }

    pub fn set_status(&self, status: RunStatus, t: f64) {
        let mut m = self.model();
        m.t = m.t.max(t);
        if m.status == status {
            return;
        }
        m.status = status;
        let t = m.t;
        self.send(json!({"type": "status", "status": status, "t": t}));
        drop(m);
    }

    /// The run's clock moved on (bars under way grow on the page).
    pub fn clock(&self, t: f64) {
        let mut m = self.model();
        if t - m.t < 0.1 {
            return;
        }
        m.t = t;
        self.send(json!({"type": "clock", "t": t}));
        drop(m);
    }

    /// Joint positions heard (joint name -> position); the page shows the latest of each.
    pub fn joints(&self, t: f64, positions: &[(String, f64)]) {
        if positions.is_empty() {
            return;
        }
        let mut m = self.model();
        m.t = m.t.max(t);
        for (name, p) in positions {
            m.joints.insert(name.clone(), *p);
        }
        let changed: BTreeMap<&str, f64> =
            positions.iter().map(|(n, p)| (n.as_str(), *p)).collect();
        self.send(json!({"type": "joints", "joints": changed, "t": t}));
        drop(m);
    }

    /// A camera's latest frame with what perception found drawn on it (PNG).
    pub fn picture(&self, t: f64, camera: &str, png: Vec<u8>) {
        self.images
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(camera.to_string(), Arc::from(png));
        let mut m = self.model();
        m.t = m.t.max(t);
        let seq = {
            let n = m.pictures.entry(camera.to_string()).or_insert(0);
            *n += 1;
            *n
        };
        self.send(json!({"type": "picture", "camera": camera, "seq": seq, "t": t}));
        drop(m);
    }

    /// The latest picture of `camera` (PNG).
    pub fn image(&self, camera: &str) -> Option<Arc<[u8]>> {
        self.images
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(camera)
            .cloned()
    }

    /// Queue what the page sent (the server checked the token).
    pub fn push_control(&self, c: Control) {
        self.controls
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push_back(c);
    }

    /// What the page sent since the last call, oldest first.
    pub fn take_controls(&self) -> Vec<Control> {
        self.controls
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .drain(..)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use teamtree_runtime::AgentId;

    fn tree() -> Arc<FlatTree> {
        Arc::new(FlatTree::new(
            &teamtree_tree::parse("((PLACE cup)THEN(PLACE apple))").expect("tree"),
        ))
    }

    fn msg(tree: &FlatTree, from: &str, working: Option<NodeId>, done: &[usize]) -> PeerMessage {
        let mut bits = vec![0u64; tree.behaviors.len().div_ceil(64)];
        for i in done {
            bits[i / 64] |= 1 << (i % 64);
        }
        PeerMessage {
            from: AgentId::new(from),
            kind: AgentKind::Robot,
            tree_hash: tree.hash,
            incarnation: 1,
            seq: 1,
            stamp: 0,
            seen: Vec::new(),
            claim: None,
            working,
            done: bits,
            skills: Vec::new(),
            grants: Vec::new(),
            plan: Vec::new(),
        }
    }

    /// Bars open on `working`, close done when the agent then counts the behavior done,
    /// stopped otherwise; a page that connects late gets them in the snapshot.
    #[test]
    fn bars_follow_the_messages() {
        let t = tree();
        let feed = Feed::new(t.clone());
        let mut rx = feed.subscribe();
        let (cup, apple) = (t.behaviors[0], t.behaviors[1]);
        feed.peer_state(0.1, &msg(&t, "left", Some(cup), &[]));
        feed.peer_state(2.0, &msg(&t, "left", None, &[0]));
        feed.peer_state(2.1, &msg(&t, "left", Some(apple), &[0]));
        feed.peer_state(3.0, &msg(&t, "left", None, &[0]));
        let snap = feed.snapshot();
        let bars = snap["bars"].as_array().expect("bars");
        assert_eq!(bars.len(), 2, "{snap}");
        assert_eq!(bars[0]["outcome"], "done");
        assert_eq!(bars[0]["label"], "PLACE cup");
        assert_eq!(bars[1]["outcome"], "stopped");
        assert_eq!(snap["agents"][0]["done"], json!([cup.index()]));
        let mut kinds = Vec::new();
        while let Ok(e) = rx.try_recv() {
            let v: Value = serde_json::from_str(&e).expect("json");
            kinds.push(v["type"].as_str().unwrap_or("").to_string());
        }
        assert_eq!(
            kinds,
            ["bar", "agent", "bar", "agent", "bar", "agent", "bar", "agent"]
        );
    }

    /// A message naming a node past the tree (a garbled one) shows nothing there.
    #[test]
    fn nodes_past_the_tree_are_ignored() {
        let t = tree();
        let feed = Feed::new(t.clone());
        feed.peer_state(0.1, &msg(&t, "left", Some(NodeId(99)), &[]));
        let snap = feed.snapshot();
        assert_eq!(snap["agents"][0]["working"], Value::Null);
        assert!(snap["bars"].as_array().expect("bars").is_empty());
    }

    /// A replay shows its end; a seek rebuilds the model at that time and sends the pages
    /// one snapshot, not the events it replays; a live feed cannot seek.
    #[test]
    fn a_replay_seeks_back_and_forth() {
        let t = tree();
        let cup = t.behaviors[0];
        let events = vec![
            (2.0, Recorded::Peer(msg(&t, "left", None, &[0]))),
            (0.1, Recorded::Peer(msg(&t, "left", Some(cup), &[]))),
            (
                1.0,
                Recorded::Line {
                    agent: "left".into(),
                    text: "takes the cup".into(),
                },
            ),
        ];
        let feed = Feed::replay(t.clone(), events);
        assert_eq!(feed.replay_end(), Some(2.0));
        assert_eq!(feed.status(), RunStatus::Finished);
        assert_eq!(feed.snapshot()["agents"][0]["done"], json!([cup.index()]));
        let mut rx = feed.subscribe();
        assert!(feed.seek(0.5));
        let snap = feed.snapshot();
        assert_eq!(snap["agents"][0]["working"], json!(cup.index()));
        assert_eq!(snap["lines"].as_array().map(Vec::len), Some(0));
        assert_eq!(feed.status(), RunStatus::Paused);
        let sent: Vec<String> = std::iter::from_fn(|| rx.try_recv().ok())
            .map(|e| e.to_string())
            .collect();
        assert_eq!(sent.len(), 1, "{sent:?}");
        assert!(sent[0].contains("\"snapshot\""));
        assert!(
            feed.seek(1.9995),
            "within a millisecond of the end is the end"
        );
        assert_eq!(feed.status(), RunStatus::Finished);
        assert!(!Feed::new(t).seek(1.0));
    }

    /// What an agent calls eligible survives its next message (the wire does not carry it);
    /// levels are kept per agent for the page's hover.
    #[test]
    fn eligibility_and_levels_are_kept_per_agent() {
        let t = tree();
        let feed = Feed::new(t.clone());
        feed.eligible("left", vec![t.behaviors[0].index()]);
        assert!(
            feed.snapshot()["agents"]
                .as_array()
                .is_some_and(Vec::is_empty),
            "unknown agent: nothing"
        );
        feed.peer_state(0.1, &msg(&t, "left", None, &[]));
        feed.eligible("left", vec![t.behaviors[0].index()]);
        feed.peer_state(0.2, &msg(&t, "left", Some(t.behaviors[1]), &[]));
        assert_eq!(
            feed.snapshot()["agents"][0]["eligible"],
            json!([t.behaviors[0].index()])
        );
        feed.set_levels("left", vec![[1.0, 0.5]; t.len()]);
        assert_eq!(feed.levels("left").map(|l| l.len()), Some(t.len()));
        assert_eq!(feed.levels("right"), None);
    }

    /// The same question again keeps its id; closing it tells the page.
    #[test]
    fn questions_open_and_close() {
        let feed = Feed::new(tree());
        let a = feed.ask("left", "human1", "Should I grab the cup?");
        assert_eq!(feed.ask("left", "human1", "Should I grab the cup?"), a);
        let b = feed.ask("left", "human1", "Should I grab the apple?");
        assert_ne!(a, b);
        feed.close_question();
        assert_eq!(feed.question(), None);
    }
}

//! One agent's copy of the task tree and its update loop.
//!
//! Each tick: merge what peers said, spread activation down and status/potential up, decide,
//! and say what changed. Nothing here blocks or sleeps; time comes from the caller.
//!
//! The claim protocol (no central server, no sleeping; PROTOCOL.md has the argument):
//! 1. An idle robot picks the eligible behavior with the highest activation potential that
//!    nobody else is on, and publishes a [`Claim`].
//! 2. Every robot is also a voter: it grants at most one of any set of conflicting claims
//!    (the same behavior, or behaviors in two children of one OR) at a time, work first, then
//!    claims best first ([`claim_beats`]: potential, then agent id), and publishes its
//!    [`Grant`]s. A grant lasts while its holder still shows the claim or the work and has
//!    been heard within the lease.
//! 3. The claimer starts once voters holding a majority of the roster's votes grant it (its
//!    own vote counted), each grant backed by an acknowledgement recent enough that the
//!    voter's lease cannot have run out. A claimer that sees a better conflicting claim
//!    withdraws and picks again.
//! 4. A worker that no longer holds such a majority fences itself: it stops the behavior
//!    before any voter's lease on it can expire, so a majority that has expired it can give
//!    the work to someone else. A minority therefore starts nothing and stops within the
//!    lease, while the majority goes on claiming unrelated work without waiting for it.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::Time;
use teamtree_tree::{Action, FlatKind, FlatTree, Goal, NodeId};

use crate::allocation::{Allocation, AllocationConfig, Choice, Mate, Now};
use crate::hooks::{Collision, CollisionHook, CollisionResolution};
use crate::message::{claim_beats, AgentId, AgentKind, BitSet, Claim, Grant, PeerMessage, Seen};
use crate::state::{NodeState, Timeline};

#[derive(Debug, Clone)]
pub struct AgentConfig {
    pub id: AgentId,
    pub kind: AgentKind,
    /// A peer silent for longer than this loses its claims and work.
    pub lease: Duration,
    /// Re-send the whole state at least this often, changed or not.
    pub heartbeat: Duration,
    /// Activation level above which a node counts as active.
    pub threshold: f64,
    /// The team roster; messages from anyone else are refused. Every member is waited for
    /// (its acknowledgement is needed) until it has been silent for a lease. `None`: anyone
    /// with the same tree, and the agent listens for `discovery` before its first claim.
    pub team: Option<BTreeSet<AgentId>>,
    pub discovery: Duration,
    /// Which start of this agent's process this is; it must grow with every restart under
    /// the same name (the CLI takes the wall clock at start).
    pub incarnation: u64,
    /// Grant nothing (not even to itself) for this long after the first tick: a voter that
    /// restarted has forgotten what it granted before, and a holder may rely on that for up to
    /// a lease. `teamtree agent` waits a lease; a first start that is known to be one may not.
    pub grace: Duration,
    /// A worker stops this long before a voter's lease on its grant could run out: the arm's
    /// stopping time, a tick, and the difference of clock rates over a lease.
    pub fence_margin: Duration,
    /// A roster voter whose vote breaks a tie (two robots, no witness): it alone is a majority
    /// of two. `None`: every vote weighs the same.
    pub primary: Option<AgentId>,
    /// A robot that went silent while working (or claiming: it may have started since) may
    /// have finished (on the far side of a cut, its "done" cannot arrive): its behavior is in
    /// doubt for this long after it expires, and
    /// nobody takes it until then unless the robot is heard again or the world shows it
    /// done. Longer protects against doing it twice across longer cuts; shorter recovers the
    /// work of a robot that died sooner.
    pub in_doubt: Duration,
}

impl AgentConfig {
    pub fn robot(id: &str) -> AgentConfig {
        AgentConfig {
            id: AgentId::new(id),
            kind: AgentKind::Robot,
            lease: Duration::from_secs(4),
            heartbeat: Duration::from_millis(250),
            threshold: 0.5,
            team: None,
            discovery: Duration::from_secs(1),
            incarnation: 1,
            grace: Duration::ZERO,
            fence_margin: Duration::from_secs(1),
            primary: None,
            in_doubt: Duration::from_secs(8),
        }
    }
    pub fn human(id: &str) -> AgentConfig {
        AgentConfig {
            kind: AgentKind::Human,
            ..AgentConfig::robot(id)
        }
    }
    /// A voter without an arm: it grants robots' claims and never claims.
    pub fn witness(id: &str) -> AgentConfig {
        AgentConfig {
            kind: AgentKind::Witness,
            ..AgentConfig::robot(id)
        }
    }
}

/// What the agent is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Status {
    Idle,
    Claiming(Claim),
    Working { node: NodeId, since: Time },
}

/// What the caller (the executor) must do after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decision {
    /// Run this behavior; report back with [`Agent::finish`].
    Start(NodeId),
    /// Stop this behavior at once (a dialogue gave it to a human, or a peer's prior claim).
    Abort(NodeId),
    /// A HOLD whose siblings are done: let go. The agent has already marked it done.
    Release(NodeId),
    /// A dialogue about this behavior is waiting for the person's answer: hold still where
    /// you are (the behavior stays in hand).
    Pause(NodeId),
    /// The dialogue ended with the robot going on: carry on from where it paused.
    Resume(NodeId),
}

/// Things worth a log line, in the order they happened.
#[derive(Debug, Clone, PartialEq)]
pub enum AgentEvent {
    Claimed {
        node: NodeId,
        potential: f64,
    },
    Withdrew {
        node: NodeId,
        reason: String,
    },
    Started {
        node: NodeId,
    },
    Finished {
        node: NodeId,
    },
    Failed {
        node: NodeId,
        reason: String,
    },
    Aborted {
        node: NodeId,
        reason: String,
    },
    Collision {
        collision: Collision,
        resolution: CollisionResolution,
    },
    PeerExpired {
        peer: AgentId,
    },
    PeerReturned {
        peer: AgentId,
    },
    /// A peer robot told a plan other than the one this robot knew of it (the first one, or
    /// a new one): (behavior, seconds) for what it can do.
    PeerPlan {
        peer: AgentId,
        plan: Vec<(NodeId, f64)>,
    },
    /// The worker lost the majority's grants: it stopped (`node`) or starts nothing (`None`).
    /// `votes` and `needed` are vote weights (two per vote, three for the primary).
    Fenced {
        node: Option<NodeId>,
        votes: u32,
        needed: u32,
    },
    /// A majority grants again after a fence.
    Unfenced,
    /// Holds still on `node` while `with` is asked who does it.
    Paused {
        node: NodeId,
        with: AgentId,
    },
    /// The dialogue let the robot go on with `node`.
    Resumed {
        node: NodeId,
    },
    Refused {
        from: AgentId,
        reason: String,
    },
}

#[derive(Debug, Clone)]
struct PeerView {
    latest: PeerMessage,
    heard_at: Time,
    live: bool,
}

/// A meeting of this robot with a person: (person, this robot's node, their node).
type EpisodeKey = (AgentId, NodeId, NodeId);

/// A robot tells its plan ([`PeerMessage::plan`]) this many times per lease.
pub const PLAN_EVERY: f64 = 2.0;

/// One agent: a tree copy, node states, a table of peers, and a status.
pub struct Agent {
    cfg: AgentConfig,
    tree: Arc<FlatTree>,
    /// behavior index (into `tree.behaviors`) per node, `u32::MAX` for goals.
    bidx: Vec<u32>,
    is_hold: Vec<bool>,
    state: Vec<NodeState>,
    touched: Vec<bool>,
    blocked: Vec<bool>,
    timeline: Vec<Timeline>,
    done: BitSet,
    potentials: Vec<f64>,
    skills: BTreeMap<NodeId, u32>,
    peers: BTreeMap<AgentId, PeerView>,
    status: Status,
    seq: u64,
    last_sent: Option<Time>,
    dirty: bool,
    acked: BTreeMap<AgentId, (u64, u64)>,
    /// This voter's grants, as last published.
    grants: Vec<Grant>,
    /// The claim (its seq) the current work started on: the grants it holds are for it.
    work_seq: u64,
    /// (seq, when) of this agent's recent messages: an acknowledgement of seq k by a voter
    /// means the voter heard this agent after the time k was sent.
    sent: std::collections::VecDeque<(u64, Time)>,
    /// Without a majority of votes in contact (a minority side, a lone voter).
    fenced: bool,
    /// The executor is still finishing what this agent already counts done (the let-go after
    /// a HOLD): nothing new is claimed until it is free.
    hands_full: bool,
    /// Behaviors a silent robot was on: (who, until when) nobody takes them.
    doubt: BTreeMap<NodeId, (AgentId, Time)>,
    /// Episodes whose outcome was logged.
    collisions_seen: BTreeSet<u64>,
    /// Overlaps with people going on now, or whose dialogue still waits for the answer:
    /// (person, my node, their node) -> (episode, when it was found).
    episodes: BTreeMap<EpisodeKey, (u64, Time)>,
    next_episode: u64,
    /// The behavior in hand that waits, still, for a dialogue's answer.
    paused: Option<NodeId>,
    /// What the world shows done, not yet long enough to count ([`crate::Sightings`]).
    sightings: crate::Sightings,
    /// Nodes this agent handed to a human in a dialogue: not taken back while the human is on them.
    yielded: BTreeSet<NodeId>,
    events: Vec<(Time, AgentEvent)>,
    changes: Vec<(Time, NodeId, Timeline)>,
    outbox: Option<PeerMessage>,
    messages_sent: u64,
    /// When this robot last told its plan (`None`: not since it changed).
    plan_told: Option<Time>,
    started: Option<Time>,
    /// Time-aware allocation, once durations are known (robots; `None`: the seed's rule).
    alloc: Option<Allocation>,
}

impl Agent {
    pub fn new(cfg: AgentConfig, tree: Arc<FlatTree>) -> Agent {
        let n = tree.len();
        let mut bidx = vec![u32::MAX; n];
        let mut is_hold = vec![false; n];
        for (i, b) in tree.behaviors.iter().enumerate() {
            bidx[b.index()] = i as u32;
            is_hold[b.index()] = tree
                .node(*b)
                .behavior()
                .is_some_and(|x| x.action == Action::Hold);
        }
        let nb = tree.behaviors.len();
        Agent {
            cfg,
            bidx,
            is_hold,
            state: vec![NodeState::default(); n],
            touched: vec![false; n],
            blocked: vec![false; n],
            timeline: vec![Timeline::Inactive; n],
            done: BitSet::new(nb),
            potentials: vec![1.0; nb],
            skills: BTreeMap::new(),
            peers: BTreeMap::new(),
            status: Status::Idle,
            seq: 0,
            last_sent: None,
            dirty: true,
            acked: BTreeMap::new(),
            grants: Vec::new(),
            work_seq: 0,
            sent: std::collections::VecDeque::new(),
            fenced: false,
            hands_full: false,
            doubt: BTreeMap::new(),
            collisions_seen: BTreeSet::new(),
            episodes: BTreeMap::new(),
            next_episode: 1,
            paused: None,
            sightings: crate::Sightings::default(),
            yielded: BTreeSet::new(),
            events: Vec::new(),
            changes: Vec::new(),
            outbox: None,
            messages_sent: 0,
            plan_told: None,
            started: None,
            alloc: None,
            tree,
        }
    }

    pub fn id(&self) -> &AgentId {
        &self.cfg.id
    }
    pub fn incarnation(&self) -> u64 {
        self.cfg.incarnation
    }
    pub fn kind(&self) -> AgentKind {
        self.cfg.kind
    }
    pub fn tree(&self) -> &Arc<FlatTree> {
        &self.tree
    }
    pub fn status(&self) -> Status {
        self.status
    }
    pub fn node_state(&self, id: NodeId) -> NodeState {
        self.state[id.index()]
    }
    pub fn timeline_state(&self, id: NodeId) -> Timeline {
        self.timeline[id.index()]
    }
    /// The whole task is done, as far as this agent knows.
    pub fn task_done(&self) -> bool {
        self.state[0].done
    }
    pub fn is_done(&self, node: NodeId) -> bool {
        self.state[node.index()].done
    }
    pub fn messages_sent(&self) -> u64 {
        self.messages_sent
    }
    pub fn live_peers(&self) -> impl Iterator<Item = &AgentId> {
        self.peers.iter().filter(|(_, p)| p.live).map(|(id, _)| id)
    }

    /// How well this agent can do `behavior` (e.g. 1 / expected duration); 0 = cannot.
    pub fn set_potential(&mut self, behavior: NodeId, potential: f64) {
        if let Some(i) = self.behavior_index(behavior) {
            self.potentials[i] = potential.max(0.0);
        }
    }

    /// Choose what to claim by expected finish times (see `allocation.rs`) with `cfg`; the
    /// durations come from [`Agent::set_duration`].
    pub fn use_time(&mut self, cfg: AllocationConfig) {
        match self.alloc.as_mut() {
            Some(a) => a.cfg = cfg,
            None => self.alloc = Some(Allocation::new(cfg)),
        }
    }

    /// This robot's expected duration of `behavior` in seconds (`None`: it cannot do it).
    /// The first call turns the time-aware allocation on with default settings.
    pub fn set_duration(&mut self, behavior: NodeId, secs: Option<f64>) {
        if self.behavior_index(behavior).is_none() {
            return;
        }
        self.alloc
            .get_or_insert_with(|| Allocation::new(AllocationConfig::default()))
            .set_duration(behavior, secs);
        self.plan_told = None;
    }

    /// This robot's plan for its next message: in the first after it changed and then
    /// [`PLAN_EVERY`] times per lease (empty in the others), so that a heartbeat stays one
    /// datagram however large the tree, and a teammate who joins late or lost one hears it
    /// within half a lease.
    fn plan_to_tell(&mut self, now: Time) -> Vec<(NodeId, f64)> {
        let Some(a) = self.alloc.as_ref() else {
            return Vec::new();
        };
        let every = self.cfg.lease.div_f64(PLAN_EVERY);
        if self
            .plan_told
            .is_some_and(|t| now.saturating_sub(t) < every)
        {
            return Vec::new();
        }
        self.plan_told = Some(now);
        a.plan()
    }

    /// This robot told the team it will finish `behavior` itself (a fault dialogue's "I will
    /// try picking it up later", or a person bringing the object within reach): the
    /// time-aware allocation no longer waits for a person to take it.
    pub fn keep_for_self(&mut self, behavior: NodeId) {
        if let Some(a) = self.alloc.as_mut() {
            a.keep(behavior);
        }
    }

    /// What the allocation expects a person to take for one behavior (seconds), if it is on.
    pub fn person_estimate(&self, person: &AgentId) -> Option<f64> {
        self.alloc.as_ref().map(|a| a.person_estimate(person))
    }

    /// Choose the child a SKILL node runs (from the semantic module). Shared with peers.
    pub fn choose_skill(&mut self, skill: NodeId, child: usize) {
        if self.tree.node(skill).goal() == Some(Goal::Skill)
            && child < self.tree.node(skill).children.len()
        {
            self.skills.insert(skill, child as u32);
            self.dirty = true;
        }
    }

    pub fn skill_choice(&self, skill: NodeId) -> Option<usize> {
        self.skills.get(&skill).map(|c| *c as usize)
    }

    /// SKILL nodes that are active and still wait for a choice.
    pub fn pending_skills(&self) -> Vec<NodeId> {
        (0..self.tree.len())
            .map(|i| NodeId(i as u32))
            .filter(|n| {
                self.tree.node(*n).goal() == Some(Goal::Skill)
                    && !self.skills.contains_key(n)
                    && self.state[n.index()].activation_level > self.cfg.threshold
            })
            .collect()
    }

    fn behavior_index(&self, node: NodeId) -> Option<usize> {
        self.bidx
            .get(node.index())
            .and_then(|b| (*b != u32::MAX).then_some(*b as usize))
    }

    /// Take a peer's message (any order, any number of times).
    pub fn receive(&mut self, msg: PeerMessage, now: Time) {
        if msg.from == self.cfg.id {
            return;
        }
        tracing::trace!(
            agent = %self.cfg.id,
            at = ?now,
            "from {} #{} seq {}: claim {:?} working {:?}, acknowledges {:?}",
            msg.from,
            msg.incarnation,
            msg.seq,
            msg.claim.as_ref().map(|c| (c.node.0, c.seq)),
            msg.working.map(|n| n.0),
            msg.seen.iter().map(|s| (s.agent.as_str(), s.seq)).collect::<Vec<_>>()
        );
        if msg.tree_hash != self.tree.hash {
            self.note((
                now,
                AgentEvent::Refused {
                    from: msg.from.clone(),
                    reason: format!(
                        "tree hash {:016x} is not ours ({:016x})",
                        msg.tree_hash, self.tree.hash
                    ),
                },
            ));
            return;
        }
        if let Some(team) = &self.cfg.team {
            if !team.contains(&msg.from) {
                self.note((
                    now,
                    AgentEvent::Refused {
                        from: msg.from.clone(),
                        reason: "not in this team".into(),
                    },
                ));
                return;
            }
        }
        if let Some(reason) = self.garbled(&msg) {
            self.note((
                now,
                AgentEvent::Refused {
                    from: msg.from.clone(),
                    reason,
                },
            ));
            return;
        }
        // Done and skill choices only grow: merge them from any message, even a stale one.
        if self.done.union_words(&msg.done) {
            self.dirty = true;
        }
        for (s, c) in &msg.skills {
            if s.index() < self.tree.len() && self.tree.node(*s).goal() == Some(Goal::Skill) {
                self.merge_skill(*s, *c);
            }
        }
        let from = msg.from.clone();
        match self.peers.get_mut(&msg.from) {
            Some(p) if !msg.newer_than(&p.latest) => {}
            Some(p) => {
                if !p.live {
                    tracing::debug!(agent = %self.cfg.id, at = ?now, "{} is heard again", msg.from);
                    self.events.push((
                        now,
                        AgentEvent::PeerReturned {
                            peer: msg.from.clone(),
                        },
                    ));
                }
                p.heard_at = now;
                p.live = true;
                p.latest = msg;
            }
            None => {
                self.peers.insert(
                    msg.from.clone(),
                    PeerView {
                        latest: msg,
                        heard_at: now,
                        live: true,
                    },
                );
            }
        }
        self.hear_plan(&from, now);
        self.observe_for_allocation(&from, now);
    }

    /// Why a message with our tree hash cannot be a real agent's state, if it cannot: a claim
    /// or work on something that is not one of the tree's behaviors, done bits past the
    /// behaviors, or a seq that jumps further ahead than any agent sends between two messages
    /// that arrive (a million: days of heartbeats), which would silence the real sender.
    fn garbled(&self, msg: &PeerMessage) -> Option<String> {
        let not_behavior = |n: NodeId| self.behavior_index(n).is_none();
        if let Some(c) = msg.claim.filter(|c| not_behavior(c.node)) {
            return Some(format!("claim on node {}, not a behavior", c.node.0));
        }
        if let Some(w) = msg.working.filter(|w| not_behavior(*w)) {
            return Some(format!("working on node {}, not a behavior", w.0));
        }
        if let Some((n, s)) = msg
            .plan
            .iter()
            .find(|(n, s)| not_behavior(*n) || !(s.is_finite() && *s >= 0.0))
        {
            return Some(format!("plan of {s} s for node {}", n.0));
        }
        let nb = self.tree.behaviors.len();
        let extra = msg.done.iter().enumerate().any(|(i, w)| {
            let first = i * 64;
            if first >= nb {
                *w != 0
            } else {
                nb - first < 64 && *w >> (nb - first) != 0
            }
        });
        if extra {
            return Some(format!("done bits past the tree's {nb} behaviors"));
        }
        const JUMP: u64 = 1_000_000;
        if let Some(p) = self.peers.get(&msg.from) {
            let same = p.latest.incarnation == msg.incarnation && p.latest.seq > 0;
            if same && msg.seq > p.latest.seq.saturating_add(JUMP) {
                return Some(format!(
                    "seq {} jumps from {} (more than {JUMP} ahead)",
                    msg.seq, p.latest.seq
                ));
            }
        }
        None
    }

    /// A peer robot's plan, where its latest message tells one: the allocation weighs it
    /// from now on (noted when it is news).
    fn hear_plan(&mut self, from: &AgentId, now: Time) {
        let (Some(a), Some(p)) = (self.alloc.as_mut(), self.peers.get(from)) else {
            return;
        };
        let m = &p.latest;
        if m.kind != AgentKind::Robot || m.plan.is_empty() || !a.heard_plan(from, &m.plan) {
            return;
        }
        let plan = m.plan.clone();
        self.note((
            now,
            AgentEvent::PeerPlan {
                peer: from.clone(),
                plan,
            },
        ));
    }

    /// Tell the allocation what a peer is on now (work, or a robot's claim).
    fn observe_for_allocation(&mut self, from: &AgentId, now: Time) {
        let (Some(a), Some(p)) = (self.alloc.as_mut(), self.peers.get(from)) else {
            return;
        };
        let m = &p.latest;
        let on = m.working.or(m.claim.map(|c| c.node));
        let on = on.filter(|n| n.index() < self.tree.len());
        let (done, bidx) = (&self.done, &self.bidx);
        let is_done = |n: NodeId| {
            bidx.get(n.index())
                .is_some_and(|b| *b != u32::MAX && done.get(*b as usize))
        };
        a.observe(from, m.kind == AgentKind::Human, on, &is_done, now);
    }

    /// The executor finished `node` (successfully).
    pub fn finish(&mut self, node: NodeId, now: Time) {
        if let Status::Working { node: w, .. } = self.status {
            if w == node {
                self.status = Status::Idle;
            }
        }
        if let Some(i) = self.behavior_index(node) {
            self.done.set(i);
        }
        self.note((now, AgentEvent::Finished { node }));
        self.dirty = true;
    }

    /// Whether the executor is still busy with something this agent already counts done (a
    /// HOLD's let-go): while it is, the agent claims nothing new ([`crate::Member::tick`] says
    /// so before every tick).
    pub fn set_hands_full(&mut self, full: bool) {
        self.hands_full = full;
    }

    /// The behavior in hand that holds still for a dialogue's answer, if any.
    pub fn dialogue_pause(&self) -> Option<NodeId> {
        self.paused
    }

    /// What the world shows done on this pass (perception: objects at their targets), whoever
    /// did it. A behavior counts as done once the world has shown it so for
    /// [`crate::SETTLE`] without a break (the rule is in [`crate::Sightings`]); until then
    /// nobody here claims it, and a pass that no longer shows it withdraws it. The behavior
    /// this agent is working on is left to its executor, and one a person in the team is
    /// working on to that person's watcher (who sees the placement whole and finishes it as
    /// theirs); the world confirms it once they stop.
    pub fn observe_world(&mut self, seen: &[NodeId], now: Time) -> crate::Settled {
        // The behavior in hand is its executor's to end (an object set down at its target is
        // not placed until the fingers have let go and the arm is away).
        let mine = match self.status {
            Status::Working { node, .. } => Some(node),
            _ => None,
        };
        let seen: Vec<NodeId> = seen
            .iter()
            .copied()
            .filter(|n| n.index() < self.tree.len() && !self.state[n.index()].done)
            .filter(|n| Some(*n) != mine && !self.person_working_on(*n))
            .collect();
        let known: Vec<NodeId> = self
            .sightings
            .waiting()
            .filter(|n| self.state[n.index()].done)
            .collect();
        for n in known {
            self.sightings.forget(n);
        }
        let settled = self.sightings.update(&seen, now);
        for n in &settled.confirmed {
            self.observe_done(*n);
        }
        settled
    }

    /// Whether a live person of the team says they are working on `node`.
    fn person_working_on(&self, node: NodeId) -> bool {
        self.peers
            .values()
            .any(|p| p.live && p.latest.kind == AgentKind::Human && p.latest.working == Some(node))
    }

    /// `node` is done, whoever did it (the simulation's world, which is never wrong; a camera's
    /// sighting once [`Agent::observe_world`] has confirmed it).
    pub fn observe_done(&mut self, node: NodeId) {
        if let Some(i) = self.behavior_index(node) {
            if self.done.set(i) {
                self.dirty = true;
            }
        }
    }

    /// Behaviors whose constraints allow them now, ignoring who else is on them: what a person
    /// who does not look at the robot might reach for.
    pub fn allowed(&self) -> Vec<NodeId> {
        self.tree
            .behaviors
            .iter()
            .copied()
            .filter(|b| {
                let s = &self.state[b.index()];
                s.activation_level > self.cfg.threshold && !s.done
            })
            .collect()
    }

    /// The executor could not do `node` (a fault): back to idle, the node stays undone.
    pub fn fail(&mut self, node: NodeId, reason: &str, now: Time) {
        if matches!(self.status, Status::Working { node: w, .. } if w == node) {
            self.status = Status::Idle;
            self.note((
                now,
                AgentEvent::Failed {
                    node,
                    reason: reason.to_string(),
                },
            ));
            self.dirty = true;
        }
    }

    /// Start `node` without the claim protocol: how a human's model follows the intent system.
    pub fn start_observed(&mut self, node: NodeId, now: Time) {
        self.status = Status::Working { node, since: now };
        self.note((now, AgentEvent::Started { node }));
        self.dirty = true;
    }

    /// Stop working without finishing (a human who changed their mind).
    pub fn stop_observed(&mut self, now: Time, reason: &str) {
        if let Status::Working { node, .. } = self.status {
            self.note((
                now,
                AgentEvent::Aborted {
                    node,
                    reason: reason.to_string(),
                },
            ));
        }
        self.status = Status::Idle;
        self.dirty = true;
    }

    /// Events since the last call.
    pub fn take_events(&mut self) -> Vec<(Time, AgentEvent)> {
        std::mem::take(&mut self.events)
    }

    /// Timeline changes (every node, goals included) since the last call.
    /// Record an event for the caller and log it (`RUST_LOG=teamtree_runtime=debug` shows the
    /// claims, starts, aborts, fences and expired leases of every agent).
    fn note(&mut self, (at, event): (Time, AgentEvent)) {
        tracing::debug!(agent = %self.cfg.id, at = ?at, "{event:?}");
        self.events.push((at, event));
    }

    pub fn take_changes(&mut self) -> Vec<(Time, NodeId, Timeline)> {
        std::mem::take(&mut self.changes)
    }

    /// The message to publish after the last tick, if one is due.
    pub fn take_outbox(&mut self) -> Option<PeerMessage> {
        self.outbox.take()
    }

    /// Behaviors that are eligible for this agent now (activation above threshold, not done,
    /// nobody else on them), best first.
    pub fn eligible(&self) -> Vec<NodeId> {
        let mut v: Vec<NodeId> = self
            .tree
            .behaviors
            .iter()
            .copied()
            .filter(|b| self.is_candidate(*b))
            .collect();
        v.sort_by(|a, b| self.pot(*b).total_cmp(&self.pot(*a)).then(a.cmp(b)));
        v
    }

    fn pot(&self, b: NodeId) -> f64 {
        self.behavior_index(b)
            .map(|i| self.potentials[i])
            .unwrap_or(0.0)
    }

    fn is_candidate(&self, b: NodeId) -> bool {
        let s = &self.state[b.index()];
        s.activation_level > self.cfg.threshold
            && !s.done
            && !self.blocked[b.index()]
            && self.pot(b) > 0.0
    }

    /// Bring node states and the timeline up to date without deciding or publishing (for a
    /// final snapshot when a run ends).
    pub fn refresh(&mut self, now: Time) {
        self.propagate(now);
        self.record_timeline(now);
    }

    /// One update cycle at time `now`. Returns what the executor must do.
    pub fn tick(&mut self, now: Time, hook: &mut dyn CollisionHook) -> Vec<Decision> {
        if self.started.is_none() {
            self.started = Some(now);
            self.presume_roster(now);
        }
        self.expire_peers(now);
        let mut decisions = Vec::new();
        self.propagate(now);
        if self.cfg.kind == AgentKind::Robot {
            self.check_working(now, hook, &mut decisions);
            self.release_holds(now, &mut decisions);
            self.vote(now);
            self.check_fence(now, &mut decisions);
            if let (Status::Claiming(c), false) = (self.status, self.hands_full) {
                self.try_start(c, now, &mut decisions);
            }
            let listening = self.cfg.team.is_none()
                && self
                    .started
                    .is_some_and(|s| now.saturating_sub(s) < self.cfg.discovery);
            // Without contact to a majority nothing could start: claim nothing (and send no
            // claim at the tick rate) until a majority is heard again.
            if self.status == Status::Idle && !listening && !self.fenced && !self.hands_full {
                self.pick(now);
            }
            if !decisions.is_empty() || matches!(self.status, Status::Claiming(_)) {
                self.propagate(now);
                self.vote(now);
            }
        } else if self.cfg.kind == AgentKind::Witness {
            self.vote(now);
        }
        self.record_timeline(now);
        self.prepare_message(now);
        decisions
    }

    /// Until a roster member is heard from, assume it is a robot that has seen nothing: claims
    /// wait for it, for at most one lease.
    fn presume_roster(&mut self, now: Time) {
        let Some(team) = self.cfg.team.clone() else {
            return;
        };
        for id in team.into_iter().filter(|id| *id != self.cfg.id) {
            self.peers.entry(id.clone()).or_insert_with(|| PeerView {
                latest: PeerMessage {
                    from: id,
                    kind: AgentKind::Robot,
                    tree_hash: self.tree.hash,
                    incarnation: 0,
                    seq: 0,
                    stamp: 0,
                    seen: Vec::new(),
                    claim: None,
                    working: None,
                    done: Vec::new(),
                    skills: Vec::new(),
                    grants: Vec::new(),
                    plan: Vec::new(),
                },
                heard_at: now,
                live: true,
            });
        }
    }

    fn expire_peers(&mut self, now: Time) {
        for (id, p) in self.peers.iter_mut() {
            if p.live && now.saturating_sub(p.heard_at) > self.cfg.lease {
                p.live = false;
                tracing::debug!(agent = %self.cfg.id, at = ?now, "the lease of {id} expired");
                self.events
                    .push((now, AgentEvent::PeerExpired { peer: id.clone() }));
                self.dirty = true;
                // Its work, or its claim: a claim this agent last saw may have got its
                // majority and started just before the silence (a cut right after a start).
                let on = p.latest.working.or(p.latest.claim.map(|c| c.node));
                if let (Some(w), AgentKind::Robot) = (on, p.latest.kind) {
                    if w.index() < self.tree.len() {
                        self.doubt.insert(w, (id.clone(), now + self.cfg.in_doubt));
                    }
                }
            }
        }
        let done = |n: &NodeId| self.state[n.index()].done;
        let peers = &self.peers;
        self.doubt.retain(|n, (who, until)| {
            now < *until && !done(n) && peers.get(who).is_none_or(|p| !p.live)
        });
    }

    /// The work and claims of every live peer and of this agent, for blocking and touching.
    fn others(&self) -> (Vec<(NodeId, AgentKind)>, Vec<Claim>) {
        let mut working = Vec::new();
        let mut claims = Vec::new();
        for p in self.peers.values().filter(|p| p.live) {
            if let Some(w) = p.latest.working {
                if w.index() < self.tree.len() {
                    working.push((w, p.latest.kind));
                }
            }
            if let (Some(c), AgentKind::Robot) = (p.latest.claim, p.latest.kind) {
                if c.node.index() < self.tree.len() {
                    claims.push(c);
                }
            }
        }
        (working, claims)
    }

    /// Bottom-up done/touched/potential, top-down activation level and blocking.
    fn propagate(&mut self, _now: Time) {
        let tree = self.tree.clone();
        let n = tree.len();
        let (working, claims) = self.others();
        let my_work = match self.status {
            Status::Working { node, .. } => Some(node),
            _ => None,
        };
        // Peer activity per node, and behaviors touched by anybody's work.
        let mut peer_work = vec![false; n];
        for (w, _) in &working {
            peer_work[w.index()] = true;
        }
        // Bottom-up (children come after parents in pre-order).
        for i in (0..n).rev() {
            let node = tree.node(NodeId(i as u32));
            let st = &mut self.state[i];
            match &node.kind {
                FlatKind::Behavior(_) => {
                    let done = self.done.get(self.bidx[i] as usize);
                    st.done = done;
                    st.peer_done = done && my_work != Some(NodeId(i as u32));
                    st.peer_active = peer_work[i];
                    st.active = my_work == Some(NodeId(i as u32));
                    self.touched[i] = done || peer_work[i] || st.active;
                    st.activation_potential = self.potentials[self.bidx[i] as usize];
                }
                FlatKind::Goal(g) => {
                    let ch = &node.children;
                    let done = match g {
                        Goal::Then | Goal::And | Goal::While => {
                            ch.iter().all(|c| self.state[c.index()].done)
                        }
                        Goal::Or => ch.iter().any(|c| self.state[c.index()].done),
                        Goal::Skill => self.skills.get(&NodeId(i as u32)).is_some_and(|c| {
                            ch.get(*c as usize)
                                .is_some_and(|c| self.state[c.index()].done)
                        }),
                    };
                    let active = ch.iter().any(|c| self.state[c.index()].active);
                    let peer_active = ch.iter().any(|c| self.state[c.index()].peer_active);
                    let peer_done = done
                        && ch.iter().all(|c| {
                            self.state[c.index()].peer_done || !self.state[c.index()].done
                        });
                    let touched = ch.iter().any(|c| self.touched[c.index()]);
                    let st = &mut self.state[i];
                    st.done = done;
                    st.active = active;
                    st.peer_active = peer_active;
                    st.peer_done = peer_done;
                    self.touched[i] = touched;
                }
            }
        }
        // Top-down activation, and which subtrees others' work or claims block for this agent.
        let mut blocked_at = vec![false; n];
        for (w, _) in &working {
            self.mark_conflicts(*w, &mut blocked_at);
        }
        for c in &claims {
            self.mark_conflicts(c.node, &mut blocked_at);
        }
        for n in self.doubt.keys() {
            self.mark_conflicts(*n, &mut blocked_at);
        }
        for n in self.sightings.waiting() {
            self.mark_conflicts(n, &mut blocked_at);
        }
        for st in self.state.iter_mut() {
            st.activation_level = 0.0;
        }
        self.state[0].activation_level = if self.state[0].done { 0.0 } else { 1.0 };
        self.blocked[0] = blocked_at[0];
        for i in 0..n {
            let level = self.state[i].activation_level;
            let blocked = self.blocked[i];
            let node = tree.node(NodeId(i as u32));
            let FlatKind::Goal(g) = node.kind else {
                continue;
            };
            let ch = &node.children;
            for c in ch {
                self.blocked[c.index()] = blocked || blocked_at[c.index()];
            }
            if level <= 0.0 || self.state[i].done {
                continue;
            }
            let give = |this: &mut Agent, c: NodeId| {
                if !this.state[c.index()].done {
                    this.state[c.index()].activation_level = level;
                }
            };
            match g {
                Goal::Then => {
                    if let Some(c) = ch.iter().find(|c| !self.state[c.index()].done) {
                        give(self, *c);
                    }
                }
                Goal::And => ch.iter().for_each(|c| give(self, *c)),
                Goal::Or => match ch.iter().find(|c| self.touched[c.index()]) {
                    Some(c) => give(self, *c),
                    None => ch.iter().for_each(|c| give(self, *c)),
                },
                Goal::While => {
                    let holds: Vec<NodeId> = ch
                        .iter()
                        .copied()
                        .filter(|c| self.is_hold[c.index()])
                        .collect();
                    let held = holds.iter().all(|h| self.touched[h.index()]);
                    for c in ch {
                        if self.is_hold[c.index()] || held {
                            give(self, *c);
                        }
                    }
                }
                Goal::Skill => {
                    if let Some(c) = self
                        .skills
                        .get(&NodeId(i as u32))
                        .and_then(|c| ch.get(*c as usize))
                    {
                        give(self, *c);
                    }
                }
            }
        }
        // Potentials flow up: a goal is as good as its best active child.
        for i in (0..n).rev() {
            let node = tree.node(NodeId(i as u32));
            if node.goal().is_some() {
                let p = node
                    .children
                    .iter()
                    .filter(|c| self.state[c.index()].activation_level > 0.0)
                    .map(|c| self.state[c.index()].activation_potential)
                    .fold(0.0, f64::max);
                self.state[i].activation_potential = p;
            }
        }
    }

    /// Mark what work on `w` rules out: `w` itself and every other child of each OR above it.
    fn mark_conflicts(&self, w: NodeId, blocked_at: &mut [bool]) {
        blocked_at[w.index()] = true;
        let mut cur = w;
        while let Some(p) = self.tree.node(cur).parent {
            if self.tree.node(p).goal() == Some(Goal::Or) {
                for c in &self.tree.node(p).children {
                    if *c != cur {
                        blocked_at[c.index()] = true;
                    }
                }
            }
            cur = p;
        }
    }

    /// Same behavior, or in different children of one OR.
    pub fn conflicts(&self, a: NodeId, b: NodeId) -> bool {
        if a == b {
            return true;
        }
        let (mut x, mut y) = (a, b);
        let (mut px, mut py) = (a, b);
        while self.tree.node(x).depth > self.tree.node(y).depth {
            px = x;
            x = self.tree.node(x).parent.unwrap_or(x);
        }
        while self.tree.node(y).depth > self.tree.node(x).depth {
            py = y;
            y = self.tree.node(y).parent.unwrap_or(y);
        }
        while x != y {
            px = x;
            py = y;
            match (self.tree.node(x).parent, self.tree.node(y).parent) {
                (Some(a), Some(b)) => {
                    x = a;
                    y = b;
                }
                _ => return false,
            }
        }
        // x is the lowest common ancestor; px, py the children of it on each side. Two
        // children of an OR, or of a SKILL (one is chosen), cannot both be worked.
        matches!(self.tree.node(x).goal(), Some(Goal::Or | Goal::Skill)) && px != py
    }

    /// Collisions with humans, and double work found after a partition heals.
    fn check_working(
        &mut self,
        now: Time,
        hook: &mut dyn CollisionHook,
        decisions: &mut Vec<Decision>,
    ) {
        let Status::Working { node, .. } = self.status else {
            self.episodes.clear();
            self.paused = None;
            return;
        };
        if self.paused.is_some_and(|p| p != node) {
            self.paused = None;
        }
        let mut asking = None;
        // Done by anyone else (a peer's message, a person seen finishing, the world): stop.
        if self.state[node.index()].done {
            self.settle_unanswered(node, now);
            return self.abort(node, now, "someone else has done it", decisions);
        }
        // Another alternative of its OR done (a person who finished theirs while the robot
        // held still for the collision question): no longer needed.
        if self.alternative_done(node) {
            self.settle_unanswered(node, now);
            return self.abort(node, now, "another alternative is done", decisions);
        }
        let others: Vec<(AgentId, NodeId, AgentKind)> = self
            .peers
            .iter()
            .filter(|(_, p)| p.live)
            .filter_map(|(id, p)| p.latest.working.map(|w| (id.clone(), w, p.latest.kind)))
            .filter(|(_, w, _)| w.index() < self.tree.len() && self.conflicts(node, *w))
            .collect();
        // An overlap that is over ends its episode (the next one is a new dialogue), unless
        // its question is still out: a person who says "yes" and moves on is seen gone before
        // the answer is heard, and the answer belongs to that question.
        let seen = &self.collisions_seen;
        self.episodes.retain(|(p, n, w), (e, _)| {
            *n == node && (!seen.contains(e) || others.iter().any(|(q, x, _)| q == p && x == w))
        });
        let asked: Vec<(AgentId, NodeId)> = self
            .episodes
            .keys()
            .filter(|(p, _, w)| !others.iter().any(|(q, x, _)| q == p && x == w))
            .map(|(p, _, w)| (p.clone(), *w))
            .collect();
        let people = asked.into_iter().map(|(p, w)| (p, w, AgentKind::Human));
        for (peer, w, kind) in others.into_iter().chain(people) {
            match kind {
                AgentKind::Human => {
                    let resolution = self.settle_collision(&peer, node, w, now, hook);
                    if resolution == CollisionResolution::Pending {
                        asking = Some(peer.clone());
                    }
                    if resolution == CollisionResolution::HumanContinues {
                        self.yielded.insert(node);
                        self.abort(
                            node,
                            now,
                            &format!("{peer} continues (dialogue)"),
                            decisions,
                        );
                        return;
                    }
                }
                AgentKind::Witness => {}
                AgentKind::Robot => {
                    // Only after a healed partition: the smaller id keeps the work.
                    if peer < self.cfg.id {
                        self.abort(
                            node,
                            now,
                            &format!("{peer} was already working on it"),
                            decisions,
                        );
                        return;
                    }
                }
            }
        }
        self.hold_for_dialogue(node, asking, now, decisions);
    }

    /// One turn of the dialogue about this robot on `node` and `person` on `theirs`: the
    /// episode is numbered when first found, and its collision is logged once it settles, as
    /// found (its time is when the robot found it).
    fn settle_collision(
        &mut self,
        person: &AgentId,
        node: NodeId,
        theirs: NodeId,
        now: Time,
        hook: &mut dyn CollisionHook,
    ) -> CollisionResolution {
        let key = (person.clone(), node, theirs);
        let (episode, found) = match self.episodes.get(&key) {
            Some(e) => *e,
            None => {
                let e = (self.next_episode, now);
                self.next_episode += 1;
                self.episodes.insert(key, e);
                e
            }
        };
        let collision = Collision {
            at: now,
            robot: self.cfg.id.clone(),
            robot_node: node,
            human: person.clone(),
            human_node: theirs,
            episode,
        };
        let resolution = hook.on_collision(&collision);
        if resolution != CollisionResolution::Pending {
            self.log_collision(collision, found, resolution, now);
        }
        resolution
    }

    /// A settled collision into the events, once per episode, at when it was found.
    fn log_collision(
        &mut self,
        collision: Collision,
        found: Time,
        resolution: CollisionResolution,
        now: Time,
    ) {
        if !self.collisions_seen.insert(collision.episode) {
            return;
        }
        let collision = Collision {
            at: found,
            ..collision
        };
        self.note((
            now,
            AgentEvent::Collision {
                collision,
                resolution,
            },
        ));
    }

    /// The questions about `node` still out when a person finished what they were about
    /// (the robot held still meanwhile): each settles as the person continuing, logged as
    /// found.
    fn settle_unanswered(&mut self, node: NodeId, now: Time) {
        let open: Vec<(EpisodeKey, (u64, Time))> = self
            .episodes
            .iter()
            .filter(|((_, n, _), (e, _))| *n == node && !self.collisions_seen.contains(e))
            .map(|(k, v)| (k.clone(), *v))
            .collect();
        for ((person, _, theirs), (episode, found)) in open {
            let collision = Collision {
                at: found,
                robot: self.cfg.id.clone(),
                robot_node: node,
                human: person,
                human_node: theirs,
                episode,
            };
            self.log_collision(collision, found, CollisionResolution::HumanContinues, now);
        }
    }

    /// The seed's collision dialogue asks before anyone goes on: while the person's answer is
    /// pending the robot holds still on `node` (it neither moves on into the person's reach
    /// nor gives the behavior up), and carries on once the dialogue lets it.
    fn hold_for_dialogue(
        &mut self,
        node: NodeId,
        asking: Option<AgentId>,
        now: Time,
        decisions: &mut Vec<Decision>,
    ) {
        match (asking, self.paused) {
            (Some(with), None) => {
                self.paused = Some(node);
                self.note((now, AgentEvent::Paused { node, with }));
                decisions.push(Decision::Pause(node));
            }
            (None, Some(_)) => {
                self.paused = None;
                self.note((now, AgentEvent::Resumed { node }));
                decisions.push(Decision::Resume(node));
            }
            _ => {}
        }
    }

    fn abort(&mut self, node: NodeId, now: Time, reason: &str, decisions: &mut Vec<Decision>) {
        self.paused = None;
        self.status = Status::Idle;
        self.note((
            now,
            AgentEvent::Aborted {
                node,
                reason: reason.to_string(),
            },
        ));
        decisions.push(Decision::Abort(node));
        self.dirty = true;
    }

    /// A HOLD is done when every other child of its WHILE is done.
    fn release_holds(&mut self, now: Time, decisions: &mut Vec<Decision>) {
        let Status::Working { node, .. } = self.status else {
            return;
        };
        if !self.is_hold[node.index()] {
            return;
        }
        let Some(parent) = self.tree.node(node).parent else {
            return;
        };
        let siblings_done = self
            .tree
            .node(parent)
            .children
            .iter()
            .filter(|c| !self.is_hold[c.index()])
            .all(|c| self.state[c.index()].done);
        if siblings_done {
            self.finish(node, now);
            decisions.push(Decision::Release(node));
            // Done now: what this tick claims next must see it (it claimed the HOLD again);
            // and the arm lets go first.
            self.propagate(now);
            self.hands_full = true;
        }
    }

    /// Step 3 of the protocol: start on a majority of grants. Two conflicting claims cannot
    /// both start: each needs grants from voters holding more than half the votes, so one
    /// voter granted both, and a voter grants at most one of a conflicting set at a time; it
    /// lets a grant go only once the holder shows it no longer claims or works on it, or
    /// after a lease without hearing it, by which time the holder has fenced itself
    /// ([`Agent::check_fence`]). PROTOCOL.md gives the whole argument.
    fn try_start(&mut self, claim: Claim, now: Time, decisions: &mut Vec<Decision>) {
        let node = claim.node;
        let st = self.state[node.index()];
        let withdraw = |this: &mut Agent, reason: String| {
            this.status = Status::Idle;
            this.events
                .push((now, AgentEvent::Withdrew { node, reason }));
            this.dirty = true;
        };
        if st.done || st.activation_level <= self.cfg.threshold {
            return withdraw(self, "no longer eligible".into());
        }
        let mut loss: Option<String> = None;
        for (id, p) in self.peers.iter().filter(|(_, p)| p.live) {
            let m = &p.latest;
            if let Some(w) = m.working {
                if w.index() < self.tree.len() && self.conflicts(node, w) {
                    loss = Some(format!("{id} is working on {}", self.tree.label(w)));
                    break;
                }
            }
            if m.kind == AgentKind::Human {
                continue;
            }
            if let Some(c) = m.claim {
                if c.node.index() < self.tree.len()
                    && self.conflicts(node, c.node)
                    && claim_beats((id, &c), (&self.cfg.id, &claim))
                {
                    loss = Some(format!(
                        "{id} has the better claim ({:.3} vs {:.3})",
                        c.potential, claim.potential
                    ));
                    break;
                }
            }
        }
        if loss.is_none() {
            loss = self.granted_elsewhere(node);
        }
        if let Some(reason) = loss {
            return withdraw(self, reason);
        }
        let (votes, needed) = self.votes_for(node, claim.seq, false, now);
        if votes >= needed {
            self.work_seq = claim.seq;
            self.status = Status::Working { node, since: now };
            self.note((now, AgentEvent::Started { node }));
            decisions.push(Decision::Start(node));
            self.dirty = true;
        }
    }

    /// Why `node` cannot get a majority any more: voters holding enough votes have granted a
    /// conflicting claim to someone this agent does not hear (one it hears it weighs itself:
    /// the better claim wins, work wins).
    fn granted_elsewhere(&self, node: NodeId) -> Option<String> {
        let me = &self.cfg.id;
        let mut taken = 0;
        let mut holder = None;
        let unheard = |h: &AgentId| self.peers.get(h).is_none_or(|p| !p.live);
        for (id, p) in self.peers.iter().filter(|(_, p)| p.live) {
            let g = p.latest.grants.iter().find(|g| {
                &g.holder != me
                    && unheard(&g.holder)
                    && g.node.index() < self.tree.len()
                    && self.conflicts(node, g.node)
            });
            if let Some(g) = g {
                taken += self.weight(id);
                holder.get_or_insert_with(|| g.holder.clone());
            }
        }
        let (total, needed) = self.vote_totals();
        (total.saturating_sub(taken) < needed).then(|| {
            format!(
                "the voters granted {} to {}",
                self.tree.label(node),
                holder.map(|h| h.0).unwrap_or_default()
            )
        })
    }

    /// The voters of this team: the roster's members not known to be people (a member not
    /// heard from yet counts, and it grants nothing until heard), or without a roster every
    /// robot ever heard and this agent.
    fn voters(&self) -> Vec<AgentId> {
        let mut v: Vec<AgentId> = match &self.cfg.team {
            Some(team) => team
                .iter()
                .filter(|id| {
                    *id == &self.cfg.id
                        || self
                            .peers
                            .get(*id)
                            .is_none_or(|p| p.latest.kind != AgentKind::Human)
                })
                .cloned()
                .collect(),
            None => self
                .peers
                .iter()
                .filter(|(_, p)| p.latest.kind != AgentKind::Human)
                .map(|(id, _)| id.clone())
                .collect(),
        };
        if self.cfg.kind != AgentKind::Human && !v.contains(&self.cfg.id) {
            v.push(self.cfg.id.clone());
        }
        v
    }

    /// Two per vote, three for the primary: the primary breaks a tie and nothing else.
    fn weight(&self, id: &AgentId) -> u32 {
        if self.cfg.primary.as_ref() == Some(id) {
            3
        } else {
            2
        }
    }

    /// (all votes, the votes a majority needs).
    fn vote_totals(&self) -> (u32, u32) {
        let total: u32 = self.voters().iter().map(|v| self.weight(v)).sum();
        (total, total / 2 + 1)
    }

    /// When this agent sent its message `seq` (kept for two leases).
    fn sent_at(&self, seq: u64) -> Option<Time> {
        self.sent.iter().find(|(s, _)| *s == seq).map(|(_, t)| *t)
    }

    /// Votes that grant this agent `node` now and whose lease on it lasts past the fence
    /// margin, and the votes a majority needs. A voter's lease on a grant lasts until a lease
    /// after it last heard this agent, which is after this agent sent the message it
    /// acknowledges.
    fn votes_for(&self, node: NodeId, seq: u64, working: bool, now: Time) -> (u32, u32) {
        let (_, needed) = self.vote_totals();
        let me = &self.cfg.id;
        let inc = self.cfg.incarnation;
        let mut votes = 0;
        if self
            .grants
            .iter()
            .any(|g| &g.holder == me && g.node == node && (g.seq == seq || working && g.seq == 0))
        {
            votes += self.weight(me);
        }
        let voters = self.voters();
        for (id, p) in self.peers.iter().filter(|(id, _)| voters.contains(id)) {
            if p.latest.grants_to(me, inc, node, seq, working) && self.acked_recently(p, now) {
                votes += self.weight(id);
            }
        }
        (votes, needed)
    }

    /// Step 4: a worker without a majority of fresh grants stops before any voter's lease on
    /// its work can run out; an idle or claiming robot without one only notes it.
    fn check_fence(&mut self, now: Time, decisions: &mut Vec<Decision>) {
        let working = match self.status {
            Status::Working { node, .. } => Some(node),
            _ => None,
        };
        let (votes, needed) = match working {
            Some(node) => self.votes_for(node, self.work_seq, true, now),
            None => {
                let (_, needed) = self.vote_totals();
                (self.contact_votes(now), needed)
            }
        };
        if votes >= needed {
            if self.fenced {
                self.fenced = false;
                self.note((now, AgentEvent::Unfenced));
            }
            return;
        }
        if let Some(node) = working {
            self.note((
                now,
                AgentEvent::Fenced {
                    node: Some(node),
                    votes,
                    needed,
                },
            ));
            self.fenced = true;
            let reason = format!(
                "fenced: {} of the {} votes a majority needs",
                crate::member::votes_text(votes),
                crate::member::votes_text(needed)
            );
            self.abort(node, now, &reason, decisions);
        } else if !self.fenced
            && self
                .started
                .is_some_and(|s| now.saturating_sub(s) > self.cfg.lease)
        {
            self.fenced = true;
            self.note((
                now,
                AgentEvent::Fenced {
                    node: None,
                    votes,
                    needed,
                },
            ));
        }
    }

    /// Votes of the voters this agent is in two-way contact with (its own included): each has
    /// acknowledged a message sent within the lease less the fence margin.
    fn contact_votes(&self, now: Time) -> u32 {
        let me = &self.cfg.id;
        let voters = self.voters();
        let mut votes = if voters.contains(me) {
            self.weight(me)
        } else {
            0
        };
        for (id, p) in self.peers.iter().filter(|(id, _)| voters.contains(id)) {
            if self.acked_recently(p, now) {
                votes += self.weight(id);
            }
        }
        votes
    }

    /// Whether `p`'s newest message acknowledges a message of this incarnation sent less than
    /// the lease less the fence margin ago: until then `p`'s lease on this agent cannot run out.
    fn acked_recently(&self, p: &PeerView, now: Time) -> bool {
        let keep = self.cfg.lease.saturating_sub(self.cfg.fence_margin);
        self.sent_at(p.latest.seen_of(&self.cfg.id, self.cfg.incarnation))
            .is_some_and(|t| now.saturating_sub(t) < keep)
    }

    /// Step 2: what this voter grants now. Grants it holds stay while their holder still
    /// shows the claim or the work and is live; then work it sees, then claims best first,
    /// each if it conflicts with nothing granted. Nothing in the grace after a (re)start.
    fn vote(&mut self, now: Time) {
        let graced = self
            .started
            .is_some_and(|s| now.saturating_sub(s) < self.cfg.grace);
        let mut out: Vec<Grant> = Vec::new();
        if !graced {
            let asks = self.asks();
            let conflicts_granted = |out: &[Grant], g: &Grant, this: &Agent| {
                out.iter()
                    .any(|o| o.holder != g.holder && this.conflicts(o.node, g.node))
            };
            // A held grant stays while its holder asks for it: the same claim, or work on
            // its node.
            let same = |held: &Grant, ask: &Grant, claim: &Option<Claim>| {
                held.holder == ask.holder
                    && held.incarnation == ask.incarnation
                    && held.node == ask.node
                    && (claim.is_none() || held.seq == ask.seq)
            };
            for g in &self.grants {
                if asks.iter().any(|(a, c)| same(g, a, c)) && !conflicts_granted(&out, g, self) {
                    out.push(g.clone());
                }
            }
            let held =
                |out: &[Grant], a: &Grant, c: &Option<Claim>| out.iter().any(|g| same(g, a, c));
            for (g, c) in asks.iter().filter(|(_, c)| c.is_none()) {
                if !held(&out, g, c) && !conflicts_granted(&out, g, self) {
                    out.push(g.clone());
                }
            }
            let mut claims: Vec<&(Grant, Option<Claim>)> =
                asks.iter().filter(|(_, c)| c.is_some()).collect();
            claims.sort_by(|a, b| {
                let (Some(ca), Some(cb)) = (&a.1, &b.1) else {
                    return std::cmp::Ordering::Equal;
                };
                if claim_beats((&a.0.holder, ca), (&b.0.holder, cb)) {
                    std::cmp::Ordering::Less
                } else {
                    std::cmp::Ordering::Greater
                }
            });
            for (g, c) in claims {
                if !held(&out, g, c) && !conflicts_granted(&out, g, self) && !self.ruled_out(g.node)
                {
                    out.push(g.clone());
                }
            }
        }
        if out != self.grants {
            tracing::debug!(
                agent = %self.cfg.id,
                at = ?now,
                "grants {:?}",
                out.iter()
                    .map(|g| format!("{}#{} node {} seq {}", g.holder, g.incarnation, g.node.0, g.seq))
                    .collect::<Vec<_>>()
            );
            self.grants = out;
            self.dirty = true;
        }
    }

    /// What the live robots (this one included) claim or work on: a grant each would need,
    /// with the claim (`None` for work).
    fn asks(&self) -> Vec<(Grant, Option<Claim>)> {
        let n = self.tree.len();
        let mut asks = Vec::new();
        let ask = |holder: &AgentId, inc: u64, node: NodeId, seq: u64| Grant {
            holder: holder.clone(),
            incarnation: inc,
            node,
            seq,
        };
        let (me, inc) = (&self.cfg.id, self.cfg.incarnation);
        match self.status {
            Status::Claiming(c) => asks.push((ask(me, inc, c.node, c.seq), Some(c))),
            Status::Working { node, .. } => asks.push((ask(me, inc, node, 0), None)),
            Status::Idle => {}
        }
        for (id, p) in self.peers.iter().filter(|(_, p)| p.live) {
            let m = &p.latest;
            if m.kind != AgentKind::Robot {
                continue;
            }
            if let Some(w) = m.working.filter(|w| w.index() < n) {
                asks.push((ask(id, m.incarnation, w, 0), None));
            } else if let Some(c) = m.claim.filter(|c| c.node.index() < n) {
                asks.push((ask(id, m.incarnation, c.node, c.seq), Some(c)));
            }
        }
        asks
    }

    /// A behavior this voter will not grant a claim on: done, in doubt (or conflicting with a
    /// behavior in doubt), or an alternative of an OR one of whose other children has work done.
    fn ruled_out(&self, node: NodeId) -> bool {
        self.state[node.index()].done
            || self.doubt.keys().any(|d| self.conflicts(*d, node))
            || self.alternative_done(node)
    }

    /// Whether `node` is under an alternative of an OR (or a SKILL) one of whose other
    /// children has work done: it is no longer needed.
    fn alternative_done(&self, node: NodeId) -> bool {
        let mut cur = node;
        while let Some(p) = self.tree.node(cur).parent {
            if matches!(self.tree.node(p).goal(), Some(Goal::Or | Goal::Skill))
                && self
                    .tree
                    .node(p)
                    .children
                    .iter()
                    .any(|c| *c != cur && self.touched_done(*c))
            {
                return true;
            }
            cur = p;
        }
        false
    }

    /// A peer's choice `c` for SKILL `s`. Every agent ends with the same choice: the one work
    /// has started under (seen by anyone), else the smallest child index; a choice with work
    /// under it is never given up for one without (that would undo work already done).
    fn merge_skill(&mut self, s: NodeId, c: u32) {
        let worked = |k: u32| {
            self.tree
                .node(s)
                .children
                .get(k as usize)
                .is_some_and(|ch| self.touched[ch.index()])
        };
        let adopt = match self.skills.get(&s).copied() {
            None => true,
            Some(mine) if mine == c => false,
            Some(mine) => match (worked(mine), worked(c)) {
                (false, true) => true,
                (true, false) => false,
                _ => c < mine,
            },
        };
        if adopt {
            self.skills.insert(s, c);
            self.dirty = true;
        }
    }

    /// Some behavior under `n` is done.
    fn touched_done(&self, n: NodeId) -> bool {
        let node = self.tree.node(n);
        match node.kind {
            FlatKind::Behavior(_) => self.state[n.index()].done,
            FlatKind::Goal(_) => node.children.iter().any(|c| self.touched_done(*c)),
        }
    }

    fn pick(&mut self, now: Time) {
        let mut best: Option<(f64, NodeId)> = None;
        let mut candidates: Vec<(f64, NodeId)> = Vec::new();
        let live_robots = 1 + self
            .peers
            .values()
            .filter(|p| p.live && p.latest.kind == AgentKind::Robot)
            .count();
        let mut hold_fallback: Option<(f64, NodeId)> = None;
        for &b in &self.tree.behaviors {
            if !self.is_candidate(b)
                || self.yielded.contains(&b) && self.state[b.index()].peer_active
            {
                continue;
            }
            let p = self.pot(b);
            // A HOLD needs someone else to do the rest: take one only when nothing else is
            // eligible and another robot is there.
            if self.is_hold[b.index()] {
                if live_robots >= 2 && hold_fallback.is_none_or(|(bp, _)| p > bp) {
                    hold_fallback = Some((p, b));
                }
                continue;
            }
            if best.is_none_or(|(bp, _)| p > bp) {
                best = Some((p, b));
            }
            candidates.push((p, b));
        }
        let chosen = match self.choose_by_time(&mut candidates, now) {
            Some(Choice::Take(n)) => Some((self.pot(n), n)),
            Some(Choice::Leave) => None,
            None => best.or(hold_fallback),
        };
        if let Some((potential, node)) = chosen {
            let claim = Claim {
                node,
                potential,
                seq: self.seq + 1,
            };
            self.status = Status::Claiming(claim);
            self.note((now, AgentEvent::Claimed { node, potential }));
            self.dirty = true;
        }
    }

    /// The time-aware choice among `candidates` (potential, node), if it is on and the tree
    /// allows the rollouts.
    fn choose_by_time(&mut self, candidates: &mut [(f64, NodeId)], now: Time) -> Option<Choice> {
        let alloc = self.alloc.as_mut()?;
        // A roster member not heard from yet is presumed a robot: wait to hear what it is
        // before weighing who is faster (its acknowledgement is needed to start anyway).
        if self.peers.values().any(|p| p.live && p.latest.seq == 0) {
            return Some(Choice::Leave);
        }
        candidates.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let nodes: Vec<NodeId> = candidates.iter().map(|c| c.1).collect();
        let (tree, state, touched, skills) = (&self.tree, &self.state, &self.touched, &self.skills);
        let done = |n: NodeId| state[n.index()].done;
        let choice = |n: NodeId| match tree.node(n).goal() {
            Some(Goal::Or) => tree
                .node(n)
                .children
                .iter()
                .position(|c| touched[c.index()]),
            Some(Goal::Skill) => skills.get(&n).map(|c| *c as usize),
            _ => None,
        };
        let mates: Vec<Mate> = self
            .peers
            .iter()
            .filter(|(_, p)| p.live && p.latest.kind != AgentKind::Witness)
            .map(|(id, p)| Mate {
                id,
                human: p.latest.kind == AgentKind::Human,
                on: p
                    .latest
                    .working
                    .or(p.latest.claim.map(|c| c.node))
                    .filter(|n| n.index() < tree.len()),
            })
            .collect();
        let view = Now {
            me: &self.cfg.id,
            tree,
            done: &done,
            choice: &choice,
            candidates: &nodes,
            mates,
            done_count: self.done.count(),
        };
        alloc.choose(&view, now)
    }

    fn record_timeline(&mut self, now: Time) {
        let my_work = match self.status {
            Status::Working { node, .. } => Some(node),
            _ => None,
        };
        // Every node, goals included: a goal is working while this agent works below it.
        for i in 0..self.tree.len() {
            let b = NodeId(i as u32);
            let t = if self.state[i].done {
                Timeline::Done
            } else if my_work == Some(b) || (self.bidx[i] == u32::MAX && self.state[i].active) {
                Timeline::Working
            } else if self.state[i].activation_level > self.cfg.threshold && !self.blocked[i] {
                Timeline::Active
            } else {
                Timeline::Inactive
            };
            if self.timeline[i] != t {
                self.timeline[i] = t;
                self.changes.push((now, b, t));
            }
        }
    }

    fn prepare_message(&mut self, now: Time) {
        // Acknowledge every claim we have not acknowledged yet.
        for (id, p) in &self.peers {
            if let Some(c) = p.latest.claim {
                if self.acked.get(id).copied().unwrap_or((0, 0)) < (p.latest.incarnation, c.seq) {
                    self.dirty = true;
                }
            }
        }
        let claiming = matches!(self.status, Status::Claiming(_));
        let heartbeat_due = self
            .last_sent
            .is_none_or(|t| now.saturating_sub(t) >= self.cfg.heartbeat);
        if !(self.dirty || claiming || heartbeat_due) {
            return;
        }
        self.seq += 1;
        let (claim, working) = match self.status {
            Status::Idle => (None, None),
            Status::Claiming(c) => (Some(c), None),
            Status::Working { node, .. } => (None, Some(node)),
        };
        let seen: Vec<Seen> = self
            .peers
            .iter()
            .filter(|(_, p)| p.latest.incarnation > 0 || p.latest.seq > 0)
            .map(|(id, p)| Seen {
                agent: id.clone(),
                incarnation: p.latest.incarnation,
                seq: p.latest.seq,
            })
            .collect();
        for (id, p) in &self.peers {
            if let Some(c) = p.latest.claim {
                self.acked
                    .insert(id.clone(), (p.latest.incarnation, c.seq.max(p.latest.seq)));
            }
        }
        self.sent.push_back((self.seq, now));
        let keep = self.cfg.lease * 2;
        while self.sent.len() > 1
            && self
                .sent
                .front()
                .is_some_and(|(_, t)| now.saturating_sub(*t) > keep)
        {
            self.sent.pop_front();
        }
        self.outbox = Some(PeerMessage {
            from: self.cfg.id.clone(),
            kind: self.cfg.kind,
            tree_hash: self.tree.hash,
            incarnation: self.cfg.incarnation,
            seq: self.seq,
            stamp: now.0,
            seen,
            claim,
            working,
            done: self.done.words().to_vec(),
            skills: self.skills.iter().map(|(s, c)| (*s, *c)).collect(),
            grants: self.grants.clone(),
            plan: self.plan_to_tell(now),
        });
        self.messages_sent += 1;
        self.last_sent = Some(now);
        self.dirty = false;
    }
}

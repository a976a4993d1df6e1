//! One agent's copy of the task tree and its update loop.
//!
//! Each tick: merge what peers said, spread activation down and status/potential up, decide,
//! and say what changed. Nothing here blocks or sleeps; time comes from the caller.
//!
//! The claim protocol (no central server, no sleeping):
//! 1. An idle robot picks the eligible behavior with the highest activation potential that
//!    nobody else is on, and publishes a [`Claim`] carrying the sequence number of that message.
//! 2. It starts once every live robot peer has published a state that has seen the claim
//!    (`seen[me] >= claim.seq`) and that shows no work on a conflicting behavior and no better
//!    claim on one ([`claim_beats`]: potential, then agent id). Conflicting means the same
//!    behavior, or behaviors in two different children of one OR.
//! 3. Otherwise it withdraws and picks again. Because every state message reflects the sender's
//!    status at the time it was sent, two robots can never both see a clear acknowledgement for
//!    conflicting claims (the doc of `Agent::try_start` gives the argument).
//! 4. A peer that has been silent for longer than the lease no longer counts: its claims and
//!    work expire and the others take its unfinished behaviors.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::Time;
use teamtree_tree::{Action, FlatKind, FlatTree, Goal, NodeId};

use crate::allocation::{Allocation, AllocationConfig, Choice, Mate, Now};
use crate::hooks::{Collision, CollisionHook, CollisionResolution};
use crate::message::{claim_beats, AgentId, AgentKind, BitSet, Claim, PeerMessage};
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
        }
    }
    pub fn human(id: &str) -> AgentConfig {
        AgentConfig {
            kind: AgentKind::Human,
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
    acked: BTreeMap<AgentId, u64>,
    collisions_seen: BTreeSet<(AgentId, NodeId, NodeId)>,
    /// Nodes this agent handed to a human in a dialogue: not taken back while the human is on them.
    yielded: BTreeSet<NodeId>,
    events: Vec<(Time, AgentEvent)>,
    changes: Vec<(Time, NodeId, Timeline)>,
    outbox: Option<PeerMessage>,
    messages_sent: u64,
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
            collisions_seen: BTreeSet::new(),
            yielded: BTreeSet::new(),
            events: Vec::new(),
            changes: Vec::new(),
            outbox: None,
            messages_sent: 0,
            started: None,
            alloc: None,
            tree,
        }
    }

    pub fn id(&self) -> &AgentId {
        &self.cfg.id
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

    /// Choose the child a SKILL node runs (from the semantic module). Shared with peers.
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
    }

    /// What the allocation expects a person to take for one behavior (seconds), if it is on.
    pub fn person_estimate(&self, person: &AgentId) -> Option<f64> {
        self.alloc.as_ref().map(|a| a.person_estimate(person))
    }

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
        if msg.tree_hash != self.tree.hash {
            self.events.push((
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
                self.events.push((
                    now,
                    AgentEvent::Refused {
                        from: msg.from.clone(),
                        reason: "not in this team".into(),
                    },
                ));
                return;
            }
        }
        // Done and skill choices only grow: merge them from any message, even a stale one.
        if self.done.union_words(&msg.done) {
            self.dirty = true;
        }
        for (s, c) in &msg.skills {
            if s.index() < self.tree.len() && self.tree.node(*s).goal() == Some(Goal::Skill) {
                let e = self.skills.entry(*s).or_insert(*c);
                if *c < *e {
                    *e = *c;
                }
            }
        }
        let from = msg.from.clone();
        match self.peers.get_mut(&msg.from) {
            Some(p) if msg.seq <= p.latest.seq => {}
            Some(p) => {
                if !p.live {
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
        self.observe_for_allocation(&from, now);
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
        self.events.push((now, AgentEvent::Finished { node }));
        self.dirty = true;
    }

    /// The world shows `node` done (perception: the object is at its target), whoever did it.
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
            self.events.push((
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
        self.events.push((now, AgentEvent::Started { node }));
        self.dirty = true;
    }

    /// Stop working without finishing (a human who changed their mind).
    pub fn stop_observed(&mut self, now: Time, reason: &str) {
        if let Status::Working { node, .. } = self.status {
            self.events.push((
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
            if let Status::Claiming(c) = self.status {
                self.try_start(c, now, &mut decisions);
            }
            let listening = self.cfg.team.is_none()
                && self
                    .started
                    .is_some_and(|s| now.saturating_sub(s) < self.cfg.discovery);
            if self.status == Status::Idle && !listening {
                self.pick(now);
            }
            if !decisions.is_empty() || matches!(self.status, Status::Claiming(_)) {
                self.propagate(now);
            }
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
                    seq: 0,
                    stamp: 0,
                    seen: Vec::new(),
                    claim: None,
                    working: None,
                    done: Vec::new(),
                    skills: Vec::new(),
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
                self.events
                    .push((now, AgentEvent::PeerExpired { peer: id.clone() }));
                self.dirty = true;
            }
        }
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
        // x is the lowest common ancestor; px, py the children of it on each side.
        self.tree.node(x).goal() == Some(Goal::Or) && px != py
    }

    /// Collisions with humans, and double work found after a partition heals.
    fn check_working(
        &mut self,
        now: Time,
        hook: &mut dyn CollisionHook,
        decisions: &mut Vec<Decision>,
    ) {
        let Status::Working { node, .. } = self.status else {
            return;
        };
        let others: Vec<(AgentId, NodeId, AgentKind)> = self
            .peers
            .iter()
            .filter(|(_, p)| p.live)
            .filter_map(|(id, p)| p.latest.working.map(|w| (id.clone(), w, p.latest.kind)))
            .filter(|(_, w, _)| w.index() < self.tree.len() && self.conflicts(node, *w))
            .collect();
        for (peer, w, kind) in others {
            match kind {
                AgentKind::Human => {
                    let collision = Collision {
                        at: now,
                        robot: self.cfg.id.clone(),
                        robot_node: node,
                        human: peer.clone(),
                        human_node: w,
                    };
                    let resolution = hook.on_collision(&collision);
                    let key = (peer.clone(), node, w);
                    if resolution != CollisionResolution::Pending
                        && self.collisions_seen.insert(key)
                    {
                        self.events.push((
                            now,
                            AgentEvent::Collision {
                                collision,
                                resolution,
                            },
                        ));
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
    }

    fn abort(&mut self, node: NodeId, now: Time, reason: &str, decisions: &mut Vec<Decision>) {
        self.status = Status::Idle;
        self.events.push((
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
        }
    }

    /// Step 2 of the protocol. Suppose robots X and Y both started conflicting claims cX, cY,
    /// X on Y's state y1 (which has seen cX) and Y on X's state x1 (which has seen cY). If both
    /// x1 and y1 show the other's claim, both applied the same tie-break, so one of them
    /// withdrew. If x1 predates cX, then cY < x1 < cX < y1, so y1 shows Y claiming or working
    /// (X would not start) unless Y started after sending y1 — but by then Y had received cX,
    /// whose claim Y evaluates before starting. Either way only one starts.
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
        let mut acked = true;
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
            if m.seen_of(&self.cfg.id) < claim.seq {
                acked = false;
            }
        }
        if let Some(reason) = loss {
            return withdraw(self, reason);
        }
        if acked {
            self.status = Status::Working { node, since: now };
            self.events.push((now, AgentEvent::Started { node }));
            decisions.push(Decision::Start(node));
            self.dirty = true;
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
            self.events
                .push((now, AgentEvent::Claimed { node, potential }));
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
            .filter(|(_, p)| p.live)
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
                if self.acked.get(id).copied().unwrap_or(0) < c.seq {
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
        let seen: Vec<(AgentId, u64)> = self
            .peers
            .iter()
            .map(|(id, p)| (id.clone(), p.latest.seq))
            .collect();
        for (id, p) in &self.peers {
            if let Some(c) = p.latest.claim {
                self.acked.insert(id.clone(), c.seq.max(p.latest.seq));
            }
        }
        self.outbox = Some(PeerMessage {
            from: self.cfg.id.clone(),
            kind: self.cfg.kind,
            tree_hash: self.tree.hash,
            seq: self.seq,
            stamp: now.0,
            seen,
            claim,
            working,
            done: self.done.words().to_vec(),
            skills: self.skills.iter().map(|(s, c)| (*s, *c)).collect(),
        });
        self.messages_sent += 1;
        self.last_sent = Some(now);
        self.dirty = false;
    }
}

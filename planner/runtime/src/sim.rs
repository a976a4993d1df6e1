//! The abstract team simulation behind `teamtree simulate` and the property tests: agents run
//! the real runtime over the in-process network; behaviors take random durations; there is no
//! physics. Simulated humans pick behaviors like a person would (sometimes without looking at
//! the robot, which makes collisions) and answer collision dialogues by policy. One thread, one
//! simulated clock, one seed: the same inputs give the same run.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;
use std::time::Duration;

use serde::Serialize;
use teamtree_hal::{Clock, SimClock, Time};
use teamtree_tree::{FlatTree, Goal, NodeId};

use crate::agent::{Agent, AgentConfig, AgentEvent, Decision, Status};
use crate::hooks::{Collision, CollisionHook, CollisionResolution};
use crate::invariants::check_run;
use crate::member::{votes_text, Member, Step, TimedExecutor};
use crate::transport::{InProcNetwork, InProcTransport, LinkConfig};
use crate::{AgentId, AgentKind, Rng, RuntimeError, Timeline};

/// How a simulated person answers "Should I grab the cup?".
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum DialoguePolicy {
    /// "Yes": the robot goes on, the person moves on.
    LetRobot,
    /// "No": the person keeps it.
    KeepIt,
    /// "Yes" with this probability.
    Random(f64),
}

/// A network partition: from `from` to `until`, nothing passes between the robots (and
/// witnesses) of `side` and the others, or with `one_way` only what `side` sends is lost (it
/// still hears the others). People are not cut off: robots see them through their cameras,
/// not over the network.
#[derive(Debug, Clone, PartialEq)]
pub struct Cut {
    pub from: Duration,
    pub until: Duration,
    pub side: BTreeSet<AgentId>,
    pub one_way: bool,
}

/// An agent's process stops at `at` (its work is lost, as with a kill) and starts again under
/// the same name `down` later: a new incarnation that has forgotten everything.
#[derive(Debug, Clone, PartialEq)]
pub struct Restart {
    pub agent: AgentId,
    pub at: Duration,
    pub down: Duration,
}

/// Where one [`Restart`] stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Restarting {
    Pending,
    Down,
    Back,
}

#[derive(Debug, Clone)]
pub struct SimConfig {
    pub seed: u64,
    /// Update period of every agent.
    pub tick: Duration,
    pub link: LinkConfig,
    /// Behavior durations are drawn uniformly from this range (seconds), per agent and behavior.
    pub duration: (f64, f64),
    /// Give up (and report "not completed") after this much simulated time; `None` picks a
    /// bound from the tree size and durations.
    pub max_time: Option<Duration>,
    /// Agents killed (process gone, network cut) at a time.
    pub kills: Vec<(AgentId, Duration)>,
    /// Partitions and one-way cuts of the network.
    pub cuts: Vec<Cut>,
    /// Agents whose process restarts.
    pub restarts: Vec<Restart>,
    /// The robot whose vote breaks a tie (two robots and no witness).
    pub primary: Option<AgentId>,
    /// Agents see done behaviors in the world (objects at their targets) after this latency;
    /// a robot that starts a behavior the world already shows done finds its object at the
    /// target and does nothing ([`Outcome::AlreadyDone`]).
    pub perception: Option<Duration>,
    pub lease: Duration,
    pub heartbeat: Duration,
    /// Probability that a person notices a robot already working on what they reach for.
    pub human_notices: f64,
    /// Seconds a person takes to decide on the next behavior.
    pub human_think: f64,
    pub dialogue: DialoguePolicy,
    /// How long a person takes to answer a collision question (the robot holds still
    /// meanwhile, and the person may move on before answering).
    pub answer_delay: Duration,
    /// SKILL node -> chosen child, as the semantic module would say; others pick child 0.
    pub skills: Vec<(NodeId, usize)>,
    /// Robots choose by expected finish times (the time-aware allocation), knowing their own
    /// durations; `None`: the seed's rule.
    pub time_aware: Option<crate::AllocationConfig>,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 1,
            tick: Duration::from_millis(100),
            link: LinkConfig::default(),
            duration: (2.0, 6.0),
            max_time: None,
            kills: Vec::new(),
            cuts: Vec::new(),
            restarts: Vec::new(),
            primary: None,
            perception: None,
            lease: Duration::from_secs(4),
            heartbeat: Duration::from_millis(250),
            human_notices: 0.7,
            human_think: 1.0,
            dialogue: DialoguePolicy::Random(0.5),
            answer_delay: Duration::ZERO,
            skills: Vec::new(),
            time_aware: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    Done,
    /// Stopped before the end (a dialogue, a lost race after a partition).
    Aborted,
    /// The agent died while on it.
    Killed,
    /// Still running when the simulation stopped.
    Unfinished,
    /// Started, but the world already showed it done: nothing moved.
    AlreadyDone,
}

/// One agent working one behavior from `start` to `end`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Execution {
    pub node: NodeId,
    pub agent: AgentId,
    pub start: Time,
    pub end: Time,
    pub outcome: Outcome,
}

/// One line of the readable timeline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LogLine {
    pub at: Time,
    pub agent: AgentId,
    pub text: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct AgentSummary {
    pub id: AgentId,
    pub kind: AgentKind,
    pub behaviors_done: usize,
    pub busy_s: f64,
    pub messages_sent: u64,
    pub killed_at: Option<f64>,
}

/// One agent's timeline: (time, behavior, state) at every change.
pub type AgentTimeline = (AgentId, Vec<(Time, NodeId, Timeline)>);

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct SimReport {
    pub completed: bool,
    pub end: Time,
    pub executions: Vec<Execution>,
    pub violations: Vec<String>,
    pub log: Vec<LogLine>,
    /// Per agent, its timeline changes (time, behavior, state).
    pub timelines: Vec<AgentTimeline>,
    pub agents: Vec<AgentSummary>,
    pub collisions: Vec<(Collision, CollisionResolution)>,
    /// (published, delivered, lost) on the network.
    pub network: (u64, u64, u64),
    pub ticks: u64,
}

struct SimDialogue {
    policy: DialoguePolicy,
    rng: Rng,
    delay: Duration,
    /// When each person was first asked about each of their nodes.
    asked: BTreeMap<(AgentId, NodeId), Time>,
    /// What each person finished: one asked after finishing says they did it (a slow
    /// answer comes after the placement).
    finished: BTreeSet<(AgentId, NodeId)>,
    answers: BTreeMap<(AgentId, NodeId), CollisionResolution>,
    /// Humans told to move on: (human, node they were on).
    told_to_move_on: Vec<(AgentId, NodeId)>,
}

impl CollisionHook for SimDialogue {
    fn on_collision(&mut self, c: &Collision) -> CollisionResolution {
        let key = (c.human.clone(), c.human_node);
        if let Some(r) = self.answers.get(&key) {
            return *r;
        }
        let asked = *self.asked.entry(key.clone()).or_insert(c.at);
        if c.at.saturating_sub(asked) < self.delay {
            return CollisionResolution::Pending;
        }
        let yes = !self.finished.contains(&key)
            && match self.policy {
                DialoguePolicy::LetRobot => true,
                DialoguePolicy::KeepIt => false,
                DialoguePolicy::Random(p) => self.rng.chance(p),
            };
        let r = if yes {
            CollisionResolution::RobotContinues
        } else {
            CollisionResolution::HumanContinues
        };
        if yes {
            self.told_to_move_on.push(key.clone());
        }
        self.answers.insert(key, r);
        r
    }
}

/// One simulated agent: a runtime member (robots execute through its timed executor; people
/// are simulated here and only observed by their agent), and what the simulation keeps.
struct Seat {
    member: Member<InProcTransport, TimedExecutor>,
    rng: Rng,
    durations: Vec<f64>,
    alive: bool,
    killed_at: Option<Time>,
    current: Option<usize>,
    /// For humans: when they will next decide.
    next_think: Time,
    /// For humans: behaviors they were talked out of (they do not go back to them).
    avoided: BTreeSet<NodeId>,
    seen_world: usize,
}

/// Run a team of agents (id, kind) on `tree` until the task is done or time runs out.
pub fn simulate(
    tree: &Arc<FlatTree>,
    agents: &[(AgentId, AgentKind)],
    cfg: &SimConfig,
) -> Result<SimReport, RuntimeError> {
    if agents.is_empty() {
        return Err(RuntimeError::Config {
            what: "a team needs at least one agent".into(),
        });
    }
    let ids: BTreeSet<&AgentId> = agents.iter().map(|(a, _)| a).collect();
    if ids.len() != agents.len() {
        return Err(RuntimeError::Config {
            what: "agent names must be unique".into(),
        });
    }
    for (k, _) in &cfg.kills {
        if !ids.contains(k) {
            return Err(RuntimeError::Config {
                what: format!("cannot kill '{k}': not in the team"),
            });
        }
    }
    for r in &cfg.restarts {
        if !ids.contains(&r.agent) {
            return Err(RuntimeError::Config {
                what: format!("cannot restart '{}': not in the team", r.agent),
            });
        }
    }
    for c in &cfg.cuts {
        if let Some(a) = c.side.iter().find(|a| !ids.contains(a)) {
            return Err(RuntimeError::Config {
                what: format!("cannot cut '{a}' off: not in the team"),
            });
        }
    }
    if cfg.duration.0 <= 0.0 || cfg.duration.1 < cfg.duration.0 {
        return Err(RuntimeError::Config {
            what: format!(
                "duration range {:?} must be positive and ordered",
                cfg.duration
            ),
        });
    }
    let clock = SimClock::new();
    let clock_arc: Arc<dyn Clock> = Arc::new(clock.clone());
    let network = InProcNetwork::new(cfg.link, cfg.seed, clock_arc);
    let root_rng = Rng::new(cfg.seed);
    let mut dialogue = SimDialogue {
        policy: cfg.dialogue,
        rng: root_rng.fork("dialogue"),
        delay: cfg.answer_delay,
        asked: BTreeMap::new(),
        finished: BTreeSet::new(),
        answers: BTreeMap::new(),
        told_to_move_on: Vec::new(),
    };
    let team: BTreeSet<AgentId> = agents.iter().map(|(a, _)| a.clone()).collect();
    let mut members: Vec<Seat> = agents
        .iter()
        .map(|(id, kind)| {
            let mut rng = root_rng.fork(id.as_str());
            let durations: Vec<f64> = tree
                .behaviors
                .iter()
                .map(|_| rng.range_f64(cfg.duration.0, cfg.duration.1))
                .collect();
            let transport = network.endpoint(id);
            let agent = new_agent(tree, cfg, &team, id, *kind, &durations, 1);
            Seat {
                member: Member::new(agent, transport, timed(tree, &durations)),
                rng,
                durations,
                alive: true,
                killed_at: None,
                current: None,
                next_think: Time::ZERO,
                avoided: BTreeSet::new(),
                seen_world: 0,
            }
        })
        .collect();
    let mut restarted = vec![Restarting::Pending; cfg.restarts.len()];
    let robot_ids: BTreeSet<AgentId> = agents
        .iter()
        .filter(|(_, k)| *k != AgentKind::Human)
        .map(|(a, _)| a.clone())
        .collect();
    let mut cut_links: BTreeSet<(AgentId, AgentId)> = BTreeSet::new();
    let max_time = cfg.max_time.unwrap_or_else(|| {
        let serial: f64 = cfg.duration.1 * tree.behaviors.len() as f64;
        Duration::from_secs_f64(serial * 2.0 + 120.0)
    });
    let bidx: BTreeMap<NodeId, usize> = tree
        .behaviors
        .iter()
        .enumerate()
        .map(|(i, b)| (*b, i))
        .collect();
    let mut executions: Vec<Execution> = Vec::new();
    let mut ends: Vec<Option<Time>> = Vec::new();
    let mut log: Vec<LogLine> = Vec::new();
    let mut timelines: Vec<Vec<(Time, NodeId, Timeline)>> = vec![Vec::new(); members.len()];
    let mut world_done: Vec<(Time, NodeId)> = Vec::new();
    let mut collisions = Vec::new();
    let mut t = Time::ZERO;
    let mut ticks = 0u64;
    let mut completed = false;
    let say = |log: &mut Vec<LogLine>, at: Time, agent: &AgentId, text: String| {
        log.push(LogLine {
            at,
            agent: agent.clone(),
            text,
        })
    };

    while t <= Time::ZERO + max_time {
        clock.set(t);
        ticks += 1;
        apply_cuts(&network, &cfg.cuts, &robot_ids, t, &mut cut_links);
        // Restarts: the process goes (its work is lost), then a new incarnation comes.
        for (ri, r) in cfg.restarts.iter().enumerate() {
            let Some(m) = members.iter_mut().find(|m| *m.member.agent.id() == r.agent) else {
                continue;
            };
            if restarted[ri] == Restarting::Pending && t >= Time::ZERO + r.at && m.alive {
                restarted[ri] = Restarting::Down;
                m.alive = false;
                network.set_down(&r.agent, true);
                if let Some(e) = m.current.take() {
                    executions[e].end = t;
                    executions[e].outcome = Outcome::Killed;
                    ends[e] = None;
                }
                say(&mut log, t, &r.agent, "stops (restart)".into());
            } else if restarted[ri] == Restarting::Down && t >= Time::ZERO + r.at + r.down {
                restarted[ri] = Restarting::Back;
                let incarnation = m.member.agent.incarnation() + 1;
                m.member.executor = timed(tree, &m.durations);
                m.member.agent = new_agent(
                    tree,
                    cfg,
                    &team,
                    &r.agent,
                    m.member.agent.kind(),
                    &m.durations,
                    incarnation,
                );
                m.alive = true;
                m.seen_world = 0;
                m.next_think = t;
                network.set_down(&r.agent, false);
                say(
                    &mut log,
                    t,
                    &r.agent,
                    format!("starts again (incarnation {incarnation})"),
                );
            }
        }
        // Kills.
        for (victim, when) in &cfg.kills {
            if t >= Time::ZERO + *when {
                if let Some(m) = members
                    .iter_mut()
                    .find(|m| m.member.agent.id() == victim && m.alive)
                {
                    m.alive = false;
                    m.killed_at = Some(t);
                    network.set_down(victim, true);
                    if let Some(e) = m.current.take() {
                        executions[e].end = t;
                        executions[e].outcome = Outcome::Killed;
                    }
                    say(&mut log, t, victim, "is killed".into());
                }
            }
        }
        // People see each other reach: none picks what another person is on.
        let mut people_busy: Vec<(AgentId, NodeId)> = members
            .iter()
            .filter(|m| m.alive && m.member.agent.kind() == AgentKind::Human)
            .filter_map(|m| {
                m.current
                    .map(|e| (m.member.agent.id().clone(), executions[e].node))
            })
            .collect();
        for (mi, m) in members.iter_mut().enumerate() {
            if !m.alive {
                continue;
            }
            m.member.receive(t)?;
            // People see the table; robots see it only if the scenario gives them perception.
            let latency = if m.member.agent.kind() == AgentKind::Human {
                Some(Duration::ZERO)
            } else {
                cfg.perception
            };
            if let Some(lat) = latency {
                while m.seen_world < world_done.len() && world_done[m.seen_world].0 + lat <= t {
                    m.member.agent.observe_done(world_done[m.seen_world].1);
                    m.seen_world += 1;
                }
            }
            // A person stops when they see that what they reached for is already done.
            if let (Status::Working { node, .. }, Some(e)) = (m.member.agent.status(), m.current) {
                if m.member.agent.kind() == AgentKind::Human && m.member.agent.is_done(node) {
                    m.member.agent.stop_observed(t, "it is already done");
                    executions[e].end = t;
                    executions[e].outcome = Outcome::Aborted;
                    ends[e] = None;
                    m.current = None;
                }
            }
            let decisions = m.member.tick(t, &mut dialogue);
            let robot = m.member.agent.kind() == AgentKind::Robot;
            let mut to_execute = Vec::new();
            for d in decisions {
                match d {
                    Decision::Start(node)
                        if robot
                            && cfg.perception.is_some_and(|lat| {
                                world_done
                                    .iter()
                                    .any(|(at, n)| *n == node && *at + lat <= t)
                            }) =>
                    {
                        // The arm finds the object already at its target: nothing to do.
                        executions.push(Execution {
                            node,
                            agent: m.member.agent.id().clone(),
                            start: t,
                            end: t,
                            outcome: Outcome::AlreadyDone,
                        });
                        ends.push(None);
                        m.member.agent.finish(node, t);
                    }
                    d if robot => to_execute.push(d),
                    Decision::Abort(_) => {
                        if let Some(e) = m.current.take() {
                            executions[e].end = t;
                            executions[e].outcome = Outcome::Aborted;
                            ends[e] = None;
                        }
                    }
                    // A person's agent never starts or holds anything: the person acts.
                    Decision::Start(_)
                    | Decision::Release(_)
                    | Decision::Pause(_)
                    | Decision::Resume(_) => {}
                }
            }
            for step in m.member.carry_out(to_execute, t)? {
                match step {
                    Step::Started { node, .. } => {
                        executions.push(Execution {
                            node,
                            agent: m.member.agent.id().clone(),
                            start: t,
                            end: t,
                            outcome: Outcome::Unfinished,
                        });
                        ends.push(None);
                        m.current = Some(executions.len() - 1);
                    }
                    Step::Aborted { .. } => {
                        if let Some(e) = m.current.take() {
                            executions[e].end = t;
                            executions[e].outcome = Outcome::Aborted;
                        }
                    }
                    Step::Released { node, .. } => {
                        if let Some(e) = m.current.take() {
                            executions[e].end = t;
                            executions[e].outcome = Outcome::Done;
                            world_done.push((t, node));
                        }
                    }
                    Step::Refused { .. }
                    | Step::Ended { .. }
                    | Step::Paused { .. }
                    | Step::Resumed { .. } => {}
                }
            }
            // A simulated person decides what to do next.
            if m.member.agent.kind() == AgentKind::Human
                && m.member.agent.status() == Status::Idle
                && t >= m.next_think
            {
                let others: Vec<NodeId> = people_busy
                    .iter()
                    .filter(|(h, _)| h != m.member.agent.id())
                    .map(|(_, n)| *n)
                    .collect();
                let clear = |b: &NodeId| {
                    !m.avoided.contains(b)
                        && !others.iter().any(|o| m.member.agent.conflicts(*o, *b))
                };
                let free: Vec<NodeId> = m
                    .member
                    .agent
                    .eligible()
                    .into_iter()
                    .filter(clear)
                    .collect();
                let allowed: Vec<NodeId> =
                    m.member.agent.allowed().into_iter().filter(clear).collect();
                let pick = if !allowed.is_empty() && m.rng.chance(1.0 - cfg.human_notices) {
                    Some(allowed[m.rng.below(allowed.len())])
                } else {
                    (!free.is_empty()).then(|| free[m.rng.below(free.len())])
                };
                if let Some(node) = pick {
                    m.member.agent.start_observed(node, t);
                    let dur = bidx
                        .get(&node)
                        .map(|i| m.durations[*i])
                        .unwrap_or(cfg.duration.0);
                    executions.push(Execution {
                        node,
                        agent: m.member.agent.id().clone(),
                        start: t,
                        end: t,
                        outcome: Outcome::Unfinished,
                    });
                    ends.push(Some(t + Duration::from_secs_f64(dur)));
                    m.current = Some(executions.len() - 1);
                    people_busy.push((m.member.agent.id().clone(), node));
                }
                m.next_think = t + Duration::from_secs_f64(cfg.human_think);
            }
            for (at, ev) in m.member.agent.take_events() {
                let id = m.member.agent.id().clone();
                let text = match ev {
                    AgentEvent::Claimed { node, potential } => {
                        format!("claims   {} (potential {potential:.3})", tree.label(node))
                    }
                    AgentEvent::Withdrew { node, reason } => {
                        format!("withdraws {}: {reason}", tree.label(node))
                    }
                    AgentEvent::Started { node } => format!("starts   {}", tree.label(node)),
                    AgentEvent::Finished { node } => format!("finishes {}", tree.label(node)),
                    AgentEvent::Failed { node, reason } => {
                        format!("fails    {}: {reason}", tree.label(node))
                    }
                    AgentEvent::Aborted { node, reason } => {
                        format!("stops    {}: {reason}", tree.label(node))
                    }
                    AgentEvent::Collision {
                        collision,
                        resolution,
                    } => {
                        let text = format!(
                            "collision with {} ({} / {}): {}",
                            collision.human,
                            tree.label(collision.robot_node),
                            tree.label(collision.human_node),
                            match resolution {
                                CollisionResolution::RobotContinues =>
                                    "the person lets the robot do it",
                                CollisionResolution::HumanContinues =>
                                    "the person keeps it, the robot yields",
                                CollisionResolution::Pending => "pending",
                            }
                        );
                        collisions.push((collision, resolution));
                        text
                    }
                    AgentEvent::PeerExpired { peer } => {
                        format!("lost contact with {peer}: its claims expire")
                    }
                    AgentEvent::PeerReturned { peer } => format!("hears {peer} again"),
                    AgentEvent::PeerPlan { peer, plan } => {
                        format!("hears {peer}'s plan ({} behaviors)", plan.len())
                    }
                    AgentEvent::Refused { from, reason } => {
                        format!("refuses state from {from}: {reason}")
                    }
                    AgentEvent::Fenced {
                        node,
                        votes,
                        needed,
                    } => {
                        let (v, n) = (votes_text(votes), votes_text(needed));
                        match node {
                            Some(x) => format!(
                                "fenced    {}: {v} of the {n} votes a majority needs",
                                tree.label(x)
                            ),
                            None => format!("fenced: {v} of the {n} votes, starts nothing"),
                        }
                    }
                    AgentEvent::Unfenced => "a majority grants again".to_string(),
                    AgentEvent::Paused { node, with } => {
                        format!("holds    {} while {with} is asked", tree.label(node))
                    }
                    AgentEvent::Resumed { node } => format!("resumes  {}", tree.label(node)),
                };
                say(&mut log, at, &id, text);
            }
            timelines[mi].extend(m.member.agent.take_changes());
        }
        // Humans told to move on by a dialogue stop what they were doing, at once: an answer
        // given in this tick comes before what ends in it.
        for (human, node) in std::mem::take(&mut dialogue.told_to_move_on) {
            if let Some(m) = members
                .iter_mut()
                .find(|m| *m.member.agent.id() == human && m.alive)
            {
                m.avoided.insert(node);
                if let (Status::Working { node: w, .. }, Some(e)) =
                    (m.member.agent.status(), m.current)
                {
                    if w == node {
                        m.member.agent.stop_observed(t, "the robot takes it");
                        executions[e].end = t;
                        executions[e].outcome = Outcome::Aborted;
                        m.current = None;
                        ends[e] = None;
                        m.next_think = t + Duration::from_secs_f64(cfg.human_think);
                    }
                }
            }
        }
        // Behaviors that end now: a robot's executor says so, a person's time is up.
        for m in members.iter_mut().filter(|m| m.alive) {
            if m.member.agent.kind() == AgentKind::Robot {
                if let Some(Step::Ended { end, .. }) = m.member.progress(t)? {
                    if let Some(e) = m.current.take() {
                        executions[e].end = t;
                        executions[e].outcome = Outcome::Done;
                        world_done.push((t, end.node()));
                    }
                }
                continue;
            }
            if let Some(e) = m.current {
                if ends[e].is_some_and(|end| end <= t) {
                    let node = executions[e].node;
                    executions[e].end = t;
                    executions[e].outcome = Outcome::Done;
                    m.member.agent.finish(node, t);
                    world_done.push((t, node));
                    m.current = None;
                    dialogue
                        .finished
                        .insert((m.member.agent.id().clone(), node));
                    if m.member.agent.kind() == AgentKind::Human {
                        m.next_think = t + Duration::from_secs_f64(cfg.human_think);
                    }
                }
            }
        }
        for m in members.iter_mut().filter(|m| m.alive) {
            for (at, ev) in m.member.agent.take_events() {
                if let AgentEvent::Finished { node } = ev {
                    say(
                        &mut log,
                        at,
                        m.member.agent.id(),
                        format!("finishes {}", tree.label(node)),
                    );
                }
            }
            m.member.publish()?;
        }
        if members.iter().any(|m| m.alive)
            && members
                .iter()
                .filter(|m| m.alive)
                .all(|m| m.member.agent.task_done())
        {
            completed = true;
            break;
        }
        let coming_back = restarted.contains(&Restarting::Down);
        if members.iter().all(|m| !m.alive) && !coming_back {
            break;
        }
        t = t + cfg.tick;
    }

    for (mi, m) in members.iter_mut().enumerate() {
        if m.alive {
            m.member.agent.refresh(t);
            timelines[mi].extend(m.member.agent.take_changes());
        }
    }
    let skills = chosen_skills(tree, &members);
    let kinds: BTreeMap<AgentId, AgentKind> = agents.iter().cloned().collect();
    // Noticing a person takes a delivery: up to ten heartbeats when messages are being lost.
    let detection = cfg.link.delay_max + cfg.tick * 3 + cfg.heartbeat * 10;
    let violations = check_run(
        tree,
        &executions,
        &collisions,
        &skills,
        &kinds,
        detection,
        completed,
    );
    let agents = members
        .iter()
        .map(|m| {
            let mine = executions
                .iter()
                .filter(|e| e.agent == *m.member.agent.id());
            AgentSummary {
                id: m.member.agent.id().clone(),
                kind: m.member.agent.kind(),
                behaviors_done: mine.clone().filter(|e| e.outcome == Outcome::Done).count(),
                busy_s: mine
                    .map(|e| e.end.saturating_sub(e.start).as_secs_f64())
                    .sum(),
                messages_sent: m.member.agent.messages_sent(),
                killed_at: m.killed_at.map(Time::as_secs_f64),
            }
        })
        .collect();
    Ok(SimReport {
        completed,
        end: t,
        executions,
        violations,
        log,
        timelines: members
            .iter()
            .map(|m| m.member.agent.id().clone())
            .zip(timelines)
            .collect(),
        agents,
        collisions,
        network: network.stats(),
        ticks,
    })
}

/// One simulated agent, as configured, knowing its behavior `durations`.
fn new_agent(
    tree: &Arc<FlatTree>,
    cfg: &SimConfig,
    team: &BTreeSet<AgentId>,
    id: &AgentId,
    kind: AgentKind,
    durations: &[f64],
    incarnation: u64,
) -> Agent {
    let mut c = match kind {
        AgentKind::Robot => AgentConfig::robot(id.as_str()),
        AgentKind::Human => AgentConfig::human(id.as_str()),
        AgentKind::Witness => AgentConfig::witness(id.as_str()),
    };
    c.lease = cfg.lease;
    c.heartbeat = cfg.heartbeat;
    c.team = Some(team.clone());
    c.primary = cfg.primary.clone();
    c.incarnation = incarnation;
    c.in_doubt = cfg.lease * 2;
    // A restarted voter has forgotten its grants: it waits them out.
    if incarnation > 1 {
        c.grace = cfg.lease;
    }
    let mut agent = Agent::new(c, tree.clone());
    for (i, b) in tree.behaviors.iter().enumerate() {
        agent.set_potential(*b, 1.0 / durations[i]);
    }
    if let (Some(a), AgentKind::Robot) = (&cfg.time_aware, kind) {
        agent.use_time(a.clone());
        for (i, b) in tree.behaviors.iter().enumerate() {
            agent.set_duration(*b, Some(durations[i]));
        }
    }
    for (i, n) in tree.nodes.iter().enumerate() {
        if n.goal() == Some(Goal::Skill) {
            let s = NodeId(i as u32);
            let child = cfg
                .skills
                .iter()
                .find(|(k, _)| *k == s)
                .map(|(_, c)| *c)
                .unwrap_or(0);
            agent.choose_skill(s, child);
        }
    }
    agent
}

/// Cut the links between `robots` of every cut under way at `t` and restore the others (`cut`
/// is what is cut).
fn apply_cuts(
    network: &InProcNetwork,
    cuts: &[Cut],
    robots: &BTreeSet<AgentId>,
    t: Time,
    cut: &mut BTreeSet<(AgentId, AgentId)>,
) {
    let mut want = BTreeSet::new();
    for c in cuts
        .iter()
        .filter(|c| t >= Time::ZERO + c.from && t < Time::ZERO + c.until)
    {
        for a in c.side.iter().filter(|a| robots.contains(*a)) {
            for b in robots.iter().filter(|b| !c.side.contains(*b)) {
                want.insert((a.clone(), b.clone()));
                if !c.one_way {
                    want.insert((b.clone(), a.clone()));
                }
            }
        }
    }
    for (a, b) in cut.difference(&want) {
        network.set_link_cut(a, b, false);
    }
    for (a, b) in want.difference(cut) {
        network.set_link_cut(a, b, true);
    }
    *cut = want;
}

/// A robot's executor: each behavior takes its drawn duration (a HOLD, until released).
fn timed(tree: &FlatTree, durations: &[f64]) -> TimedExecutor {
    TimedExecutor::with_durations(
        tree.behaviors
            .iter()
            .zip(durations)
            .map(|(b, d)| (*b, Duration::from_secs_f64(*d)))
            .collect(),
    )
}

fn chosen_skills(tree: &FlatTree, members: &[Seat]) -> BTreeMap<NodeId, usize> {
    let mut out = BTreeMap::new();
    for (i, n) in tree.nodes.iter().enumerate() {
        if n.goal() == Some(Goal::Skill) {
            let id = NodeId(i as u32);
            if let Some(c) = members.iter().find_map(|m| m.member.agent.skill_choice(id)) {
                out.insert(id, c);
            }
        }
    }
    out
}

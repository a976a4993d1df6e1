//! The run loop: every robot arm and every simulated person is its own
//! `teamtree_runtime::Agent` over the in-process network; each tick merges peer states,
//! decides, executes on the twin, and steps the twin.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;
use std::time::Duration;

use teamtree_executor::{ArmExecutor, PLACED_WITHIN};
use teamtree_hal::{Clock, JointState, JointTrajectory, Time};
use teamtree_intent::{
    Fault, FaultKind as SeedFault, FaultResolution, IntentConfig, IntentTracker, ObjectStatus,
};
use teamtree_runtime::{
    Agent, AgentConfig, AgentEvent, AgentId, AllocationConfig, CollisionResolution, Decision,
    InProcNetwork, InProcTransport, LinkConfig, PeerMessage, Rng, Timeline, Transport,
};
use teamtree_runtime::{ExecEnd, Executor, StartRefused};
use teamtree_sim::{Point, SpeechMode, SpeechRoom, Twin, TwinWorld};
use teamtree_tree::{FlatTree, NodeId};

use super::backend::{arm_executor, kinematic_twin, mujoco_twin};
use super::dialogue::DialogueHook;
use super::error::RunError;
use super::faults::settle_fault;
use super::person::{Errand, ErrandKind, Person, PersonEvent};
use super::report::{
    AgentReport, CollisionReport, ExecOutcome, Execution, FaultReport, Line, ObjectReport,
    RunReport, Sighting, Turn,
};
use super::scenario::{AllocationMode, Backend, CameraMode, FaultKind, Scenario, SpeechFile};
use super::timing::{person_prior, robot_durations};
use super::voice::Voice;

/// Watches a run as it goes: progress lines, and what `--record` writes.
pub trait Observer {
    fn line(&mut self, _line: &Line) {}
    fn joint_state(&mut self, _robot: &str, _state: &JointState) -> Result<(), String> {
        Ok(())
    }
    fn command(&mut self, _robot: &str, _at: Time, _t: &JointTrajectory) -> Result<(), String> {
        Ok(())
    }
    fn peer_state(&mut self, _at: Time, _msg: &PeerMessage) -> Result<(), String> {
        Ok(())
    }
    /// A dialogue turn (collision or fault).
    fn dialogue(&mut self, _turn: &Turn) -> Result<(), String> {
        Ok(())
    }
    /// Where every object is (table frame), ten times a simulated second.
    fn object_poses(&mut self, _at: Time, _poses: &BTreeMap<String, Point>) -> Result<(), String> {
        Ok(())
    }
    /// The intent system's belief about one object for the person `person`, when it changes.
    fn object_status(
        &mut self,
        _at: Time,
        _person: &str,
        _status: &ObjectStatus,
    ) -> Result<(), String> {
        Ok(())
    }
    /// An agent ticked at `t`: its node states as it sees them, and the timeline changes of
    /// this tick (inactive, active, working, done per behavior, seed Fig. 4.5).
    fn agent_ticked(&mut self, _t: Time, _agent: &Agent, _changes: &[(Time, NodeId, Timeline)]) {}
    /// Whether the run goes on past `t` (a live view may pause here, pace the run to the wall
    /// clock, or stop it).
    fn hold(&mut self, _t: Time) -> Hold {
        Hold::Go
    }
    /// Answers to the open question from elsewhere than the simulated person (the live
    /// view's page), said in the room as the person being asked.
    fn answers(&mut self) -> Vec<String> {
        Vec::new()
    }
    /// A robot asked a question (`text`) in a dialogue; it is open until `question_closed`.
    fn question(&mut self, _robot: &str, _text: &str) {}
    fn question_closed(&mut self) {}
    /// Whether answers come only through [`Observer::answers`] (the simulated people keep
    /// quiet).
    fn answers_elsewhere(&self) -> bool {
        false
    }
}

/// What [`Observer::hold`] says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    Go,
    /// Stop now: every arm holds where it is, the run ends unfinished.
    Stop,
}

enum Role {
    Robot(Box<ArmExecutor>),
    Person(Box<Person>),
}

struct Member {
    agent: Agent,
    transport: InProcTransport,
    role: Role,
    alive: bool,
    /// Index into the executions of what this member is on.
    current: Option<usize>,
}

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn object_of(tree: &FlatTree, node: NodeId) -> String {
    tree.node(node)
        .behavior()
        .map(|b| b.object.clone())
        .unwrap_or_default()
}

fn secs(t: Time) -> f64 {
    t.as_secs_f64()
}

struct Log<'a> {
    lines: Vec<Line>,
    turns: Vec<Turn>,
    observer: &'a mut dyn Observer,
}

impl Log<'_> {
    /// A dialogue turn: a progress line, the report, and the observer (bag, ROS 2).
    #[allow(clippy::too_many_arguments)]
    fn turn(
        &mut self,
        at: Time,
        topic: &str,
        speaker: &str,
        text: &str,
        heard: Option<&str>,
        object: &str,
        resolution: Option<String>,
    ) -> Result<(), RunError> {
        let heard = heard
            .map(|h| format!(" (heard \"{h}\")"))
            .unwrap_or_default();
        self.say(at, speaker, format!("says \"{text}\"{heard}"));
        let turn = Turn {
            at: secs(at),
            topic: topic.to_string(),
            speaker: speaker.to_string(),
            text: text.to_string(),
            object: object.to_string(),
            resolution,
        };
        self.observer.dialogue(&turn).map_err(RunError::Record)?;
        if turn.resolution.is_some() {
            self.observer.question_closed();
        } else if turn.text.trim_end().ends_with('?') {
            self.observer.question(&turn.speaker, &turn.text);
        }
        self.turns.push(turn);
        Ok(())
    }

    fn say(&mut self, at: Time, agent: &str, text: String) {
        let line = Line {
            at: secs(at),
            agent: agent.to_string(),
            text,
        };
        self.observer.line(&line);
        self.lines.push(line);
    }
}

/// Run a scenario to the end (task done or `max_time`), headless. `seed` overrides the
/// scenario's.
pub fn run_scenario(
    s: &Scenario,
    seed: Option<u64>,
    observer: &mut dyn Observer,
) -> Result<RunReport, RunError> {
    let render = s.file.camera.mode == CameraMode::Render;
    match s.file.backend {
        Backend::Kinematic if render => Err(RunError::Scenario {
            source_name: s.source.clone(),
            field: "camera.mode".into(),
            reason: "render needs the MuJoCo backend (the kinematic twin draws no frames)".into(),
        }),
        Backend::Kinematic => run_on_twin(s, Arc::new(kinematic_twin(s)?), seed, observer),
        Backend::Mujoco if render => {
            if s.file.agents.humans.len() > 1 {
                return Err(RunError::Scenario {
                    source_name: s.source.clone(),
                    field: "camera.mode".into(),
                    reason: "render watches one person's hand (the detector finds one hand)".into(),
                });
            }
            let twin = Arc::new(super::backend::mujoco_twin_with(
                s,
                teamtree_mujoco::CameraMode::Rendered,
                &[],
            )?);
            // The background frame is taken now, before any hand is in the scene.
            let eyes = super::eyes::HandEye::new(&twin, "kinect")?;
            run_on_twin_seeing(s, twin, Some(eyes), seed, observer)
        }
        Backend::Mujoco => run_on_twin(s, Arc::new(mujoco_twin(s)?), seed, observer),
    }
}

/// Run a scenario on a twin built by the caller (e.g. the MuJoCo twin, which implements the
/// same [`Twin`] trait); its objects must be the scenario's, at their start poses.
pub fn run_on_twin(
    s: &Scenario,
    twin_arc: Arc<dyn Twin>,
    seed: Option<u64>,
    observer: &mut dyn Observer,
) -> Result<RunReport, RunError> {
    run_on_twin_seeing(s, twin_arc, None, seed, observer)
}

/// [`run_on_twin`], the person's hand seen through `eyes` (`camera: { mode: render }`).
pub fn run_on_twin_seeing(
    s: &Scenario,
    twin_arc: Arc<dyn Twin>,
    mut eyes: Option<super::eyes::HandEye>,
    seed: Option<u64>,
    observer: &mut dyn Observer,
) -> Result<RunReport, RunError> {
    let twin: &dyn Twin = twin_arc.as_ref();
    let world = Arc::new(TwinWorld::new(twin_arc.clone()));
    let seed = seed.unwrap_or(s.file.seed);
    let speech = match &s.file.speech {
        SpeechFile::Text => SpeechMode::Text,
        SpeechFile::Audio { dir } => SpeechMode::Audio(dir.clone()),
    };
    for o in &s.file.objects {
        twin.object(&o.name)?;
    }
    let clock = twin.clock();
    let clock_arc: Arc<dyn Clock> = Arc::new(clock.clone());
    let net = InProcNetwork::new(LinkConfig::default(), seed, clock_arc);
    let tree = Arc::new(s.tree.clone());
    let mut team: BTreeSet<AgentId> = s
        .sides
        .iter()
        .map(|(n, _)| AgentId::new(n))
        .chain(s.file.agents.humans.iter().map(|h| AgentId::new(&h.name)))
        .collect();
    // The lab PC that runs this loop is a witness (a voter without an arm, PROTOCOL.md): a
    // pair of arms keeps a majority when one of them dies.
    let witness_id = ["lab", "lab-witness", "teamtree-lab"]
        .iter()
        .map(|n| AgentId::new(n))
        .find(|n| !team.contains(n))
        .unwrap_or_else(|| AgentId::new("teamtree-lab-witness"));
    team.insert(witness_id.clone());
    let mut witness = Agent::new(
        AgentConfig {
            team: Some(team.clone()),
            ..AgentConfig::witness(witness_id.as_str())
        },
        tree.clone(),
    );
    let mut witness_link = net.endpoint(&witness_id);
    let targets = s.targets();
    let rng = Rng::new(seed);
    let mut members = Vec::new();
    // Each robot's activation potential per behavior, to restore after a retry pause.
    let mut base_potential: BTreeMap<(usize, NodeId), f64> = BTreeMap::new();
    let starts: BTreeMap<String, Point> = twin.objects();
    for (name, side) in &s.sides {
        let mut agent = Agent::new(
            AgentConfig {
                team: Some(team.clone()),
                ..AgentConfig::robot(name)
            },
            tree.clone(),
        );
        let exec = arm_executor(name, *side, twin, world.clone(), &targets)?;
        if s.file.allocation == AllocationMode::Time {
            agent.use_time(AllocationConfig {
                person_prior: person_prior(s).unwrap_or(AllocationConfig::default().person_prior),
                ..AllocationConfig::default()
            });
            for (b, d) in robot_durations(&tree, &exec) {
                agent.set_duration(b, d);
            }
        }
        // Activation potential: the nearer arm is the better one for an object.
        for b in &tree.behaviors {
            let p = twin
                .object(&object_of(&tree, *b))
                .map(|p| exec.potential_at(p))
                .unwrap_or(0.0);
            agent.set_potential(*b, p);
            base_potential.insert((members.len(), *b), p);
        }
        members.push(Member {
            transport: net.endpoint(agent.id()),
            agent,
            role: Role::Robot(Box::new(exec)),
            alive: true,
            current: None,
        });
    }
    for h in &s.file.agents.humans {
        twin.add_hand(&h.name, h.rest)?;
        world.watch_hand(&h.name);
        let tracker = match s.file.camera.mode {
            CameraMode::Target => None,
            CameraMode::Oracle | CameraMode::Render => {
                let objects: Vec<(String, Point)> = twin.objects().into_iter().collect();
                let mut tr =
                    IntentTracker::new(&objects, IntentConfig::default()).map_err(|e| {
                        RunError::Scenario {
                            source_name: s.source.clone(),
                            field: "objects".into(),
                            reason: format!("the intent system refuses them: {e}"),
                        }
                    })?;
                for (name, g) in &targets {
                    tr.set_target(name, *g).map_err(|e| RunError::Scenario {
                        source_name: s.source.clone(),
                        field: "objects".into(),
                        reason: format!("the intent system refuses the target of '{name}': {e}"),
                    })?;
                }
                Some(tr)
            }
        };
        let agent = Agent::new(
            AgentConfig {
                team: Some(team.clone()),
                ..AgentConfig::human(&h.name)
            },
            tree.clone(),
        );
        members.push(Member {
            transport: net.endpoint(agent.id()),
            agent,
            role: Role::Person(Box::new({
                let p = Person::new(h, rng.fork(&h.name), tracker);
                match eyes.take() {
                    Some(e) => p.seen_through(e),
                    None => p,
                }
            })),
            alive: true,
            current: None,
        });
    }
    let room = SpeechRoom::new(clock.clone(), speech, "robot").map_err(|e| RunError::Device {
        agent: "speech".into(),
        reason: e.to_string(),
    })?;
    let voice = Voice::new(room);
    if observer.answers_elsewhere() {
        voice.answers_from_elsewhere();
    }
    let mut hook = DialogueHook::new(
        tree.clone(),
        s.file.dialogue,
        &s.file.agents.humans,
        voice.clone(),
    )?;
    let mut faults: Vec<_> = s.file.faults.iter().map(|f| (f.clone(), false)).collect();
    let tick = Duration::from_secs_f64(s.file.tick);
    let notice = Duration::from_secs_f64(s.file.camera.notice);
    let max_time = Time::from_secs_f64(s.file.max_time);
    let mut log = Log {
        lines: Vec::new(),
        turns: Vec::new(),
        observer,
    };
    let mut executions: Vec<Execution> = Vec::new();
    let mut collisions = Vec::new();
    let mut fault_reports = Vec::new();
    let mut timelines: Vec<(AgentId, Vec<_>)> = members
        .iter()
        .map(|m| (m.agent.id().clone(), Vec::new()))
        .collect();
    let mut completed = false;
    let mut ticks = 0u64;
    let mut next_poses = Time::ZERO;
    // Injected perception errors waiting for a robot's next grasp.
    let mut pending_miss: BTreeMap<String, Point> = BTreeMap::new();
    // Faults detected this tick, settled once every member has ticked.
    let mut raised: Vec<(usize, NodeId, Fault)> = Vec::new();
    // robot_retry: (when, robot member, behavior) its potential comes back.
    let mut retries: Vec<(Time, usize, NodeId)> = Vec::new();
    let mut t = clock.now();
    let target_of = |o: &str| targets.get(o).copied();

    loop {
        ticks += 1;
        if log.observer.hold(t) == Hold::Stop {
            log.say(
                t,
                "lab",
                "stopped from the live view: every arm holds where it is".into(),
            );
            break;
        }
        for text in log.observer.answers() {
            voice.answer(&text);
        }
        // robot_retry: the pause is over, the robot may take the behavior again.
        retries.retain(|(when, mi, node)| {
            if *when > t {
                return true;
            }
            if let Some(p) = base_potential.get(&(*mi, *node)) {
                members[*mi].agent.set_potential(*node, *p);
            }
            false
        });
        // Injected faults.
        for (f, fired) in faults.iter_mut() {
            if *fired || t < Time::from_secs_f64(f.at) {
                continue;
            }
            *fired = true;
            let Some(m) = members
                .iter_mut()
                .find(|m| m.agent.id().as_str() == f.agent)
            else {
                continue;
            };
            let Role::Robot(r) = &mut m.role else {
                continue;
            };
            let what = match f.kind {
                FaultKind::Kill => {
                    m.alive = false;
                    net.set_down(m.agent.id(), true);
                    r.abort(t).map_err(|e| RunError::Device {
                        agent: f.agent.clone(),
                        reason: e.to_string(),
                    })?;
                    close(&mut executions, &mut m.current, t, ExecOutcome::Killed);
                    "killed (injected): its arm stops and it goes silent".to_string()
                }
                FaultKind::Drop => {
                    r.drop_object().map_err(|e| RunError::Device {
                        agent: f.agent.clone(),
                        reason: e.to_string(),
                    })?;
                    "the gripper lets go (injected)".to_string()
                }
                FaultKind::Miss => {
                    pending_miss.insert(f.agent.clone(), f.offset);
                    let o = f.offset;
                    format!(
                        "its view of the next object it takes is off by {:.0} mm (injected)",
                        (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt() * 1e3
                    )
                }
            };
            log.say(t, &f.agent, format!("FAULT: {what}"));
            fault_reports.push(FaultReport {
                at: secs(t),
                agent: f.agent.clone(),
                what,
                resolution: None,
            });
        }
        // The table as the cameras see it (oracle): objects resting at their targets.
        let busy_objects: BTreeSet<String> = members
            .iter()
            .filter(|m| m.alive)
            .filter_map(|m| match &m.role {
                Role::Robot(r) => r.busy(),
                Role::Person(p) => p.busy(),
            })
            .map(|n| object_of(&tree, n))
            .collect();
        let objects = twin.objects();
        let world_done: Vec<NodeId> = tree
            .behaviors
            .iter()
            .copied()
            .filter(|b| {
                let o = object_of(&tree, *b);
                !busy_objects.contains(&o)
                    && match (objects.get(&o), targets.get(&o)) {
                        (Some(p), Some(g)) => dist(*p, *g) <= PLACED_WITHIN,
                        _ => false,
                    }
            })
            .collect();
        // People told to move on by a dialogue.
        // OR collisions: the loser's alternative is taken back if it was moved already.
        for (who, undo) in std::mem::take(&mut hook.undos) {
            let (Some(start), Ok(now_at)) =
                (starts.get(&undo.object).copied(), twin.object(&undo.object))
            else {
                continue;
            };
            if dist(start, now_at) <= PLACED_WITHIN {
                continue;
            }
            let Some(node) = tree.find_object(&undo.object) else {
                continue;
            };
            let robot = members
                .iter()
                .find(|m| matches!(m.role, Role::Robot(_)))
                .map(|m| m.agent.id().to_string())
                .unwrap_or_default();
            match members
                .iter_mut()
                .find(|m| *m.agent.id() == who)
                .map(|m| &mut m.role)
            {
                Some(Role::Person(p)) => p.ask_errand(Errand {
                    kind: ErrandKind::PutBack,
                    node,
                    robot,
                    object: undo.object.clone(),
                    to: start,
                }),
                _ => log.say(
                    t,
                    who.as_str(),
                    format!(
                        "leaves the {} where it is: a robot does not yet put an OR alternative back",
                        undo.object
                    ),
                ),
            }
        }
        for (human, node) in std::mem::take(&mut hook.told_to_move_on) {
            if let Some(m) = members.iter_mut().find(|m| *m.agent.id() == human) {
                if let Role::Person(p) = &mut m.role {
                    p.avoided.insert(node);
                    if p.busy() == Some(node) {
                        if let Some(PersonEvent::GaveUp(n, why)) =
                            p.give_up(&mut m.agent, twin, t, "the robot takes it")?
                        {
                            log.say(
                                t,
                                &p.name,
                                format!("moves on from the {}: {why}", object_of(&tree, n)),
                            );
                        }
                        close(&mut executions, &mut m.current, t, ExecOutcome::GaveUp);
                    }
                }
            }
        }
        let people_busy: Vec<(AgentId, NodeId)> = members
            .iter()
            .filter_map(|m| match &m.role {
                Role::Person(p) => p.busy().map(|n| (m.agent.id().clone(), n)),
                Role::Robot(_) => None,
            })
            .collect();
        let mut errands_done: Vec<(Errand, Option<AgentId>)> = Vec::new();
        for (mi, m) in members.iter_mut().enumerate() {
            if !m.alive {
                continue;
            }
            let id = m.agent.id().clone();
            for msg in m
                .transport
                .drain()
                .map_err(|e| RunError::Network(e.to_string()))?
            {
                m.agent.receive(msg, t);
            }
            for n in &world_done {
                m.agent.observe_done(*n);
            }
            let decisions = m.agent.tick(t, &mut hook);
            for spoken in hook.take_lines() {
                log.turn(
                    spoken.at,
                    "collision",
                    &spoken.speaker,
                    &spoken.text,
                    spoken.heard.as_deref(),
                    &spoken.object,
                    spoken.resolution,
                )?;
            }
            for e in voice.take_errors() {
                log.say(t, id.as_str(), format!("SPEECH: {e}"));
            }
            match &mut m.role {
                Role::Robot(r) => {
                    for d in decisions {
                        match d {
                            Decision::Start(node) => {
                                let object = object_of(&tree, node);
                                let Some(behavior) = tree.node(node).behavior() else {
                                    continue;
                                };
                                if !targets.contains_key(&object) {
                                    continue;
                                }
                                if let Some(offset) = pending_miss.remove(id.as_str()) {
                                    r.inject_view_error(offset);
                                }
                                match r.start(node, behavior, t) {
                                    Ok(started) => {
                                        let traj = started.trajectory.unwrap_or_default();
                                        log.say(t, id.as_str(), format!("takes the {object}"));
                                        log.observer
                                            .command(id.as_str(), t, &traj)
                                            .map_err(RunError::Record)?;
                                        m.current =
                                            Some(open(&mut executions, id.as_str(), object, t));
                                    }
                                    Err(StartRefused::Fault(fault)) => {
                                        raised.push((mi, node, fault));
                                    }
                                    Err(StartRefused::Other(reason)) => {
                                        // Cannot start: report it, and leave it to the others.
                                        m.agent.set_potential(node, 0.0);
                                        m.agent.fail(node, &reason, t);
                                        log.say(t, id.as_str(), format!("FAULT: {reason}"));
                                        fault_reports.push(FaultReport {
                                            at: secs(t),
                                            agent: id.to_string(),
                                            what: reason,
                                            resolution: None,
                                        });
                                    }
                                }
                            }
                            Decision::Abort(node) => {
                                r.abort(t).map_err(|e| RunError::Device {
                                    agent: id.to_string(),
                                    reason: e.to_string(),
                                })?;
                                log.say(
                                    t,
                                    id.as_str(),
                                    format!("stops and leaves the {}", object_of(&tree, node)),
                                );
                                close(&mut executions, &mut m.current, t, ExecOutcome::Yielded);
                            }
                            Decision::Release(node) => {
                                r.release(node, t).map_err(|e| RunError::Device {
                                    agent: id.to_string(),
                                    reason: e.to_string(),
                                })?;
                            }
                        }
                    }
                }
                Role::Person(p) => {
                    let others: Vec<NodeId> = people_busy
                        .iter()
                        .filter(|(h, _)| *h != id)
                        .map(|(_, n)| *n)
                        .collect();
                    let events =
                        p.update(&mut m.agent, &tree, twin, &target_of, &others, notice, t)?;
                    for status in p.take_statuses() {
                        log.observer
                            .object_status(t, &p.name, &status)
                            .map_err(RunError::Record)?;
                    }
                    for ev in events {
                        match ev {
                            PersonEvent::Reaches(n) => {
                                let object = object_of(&tree, n);
                                log.say(t, id.as_str(), format!("reaches for the {object}"));
                                m.current = Some(open(&mut executions, id.as_str(), object, t));
                            }
                            PersonEvent::Started(n) => log.say(
                                t,
                                id.as_str(),
                                format!(
                                    "is seen going for the {} (intent: Started)",
                                    object_of(&tree, n)
                                ),
                            ),
                            PersonEvent::Done(n) => log.say(
                                t,
                                id.as_str(),
                                format!(
                                    "is seen placing the {} (intent: Done)",
                                    object_of(&tree, n)
                                ),
                            ),
                            PersonEvent::Placed(n) => {
                                log.say(
                                    t,
                                    id.as_str(),
                                    format!("places the {}", object_of(&tree, n)),
                                );
                                close(&mut executions, &mut m.current, t, ExecOutcome::Placed);
                            }
                            PersonEvent::GaveUp(n, why) => {
                                log.say(
                                    t,
                                    id.as_str(),
                                    format!("moves on from the {}: {why}", object_of(&tree, n)),
                                );
                                close(&mut executions, &mut m.current, t, ExecOutcome::GaveUp);
                            }
                            PersonEvent::ErrandBegun(e) => {
                                log.say(t, id.as_str(), errand_text(&e, false));
                                m.current =
                                    Some(open(&mut executions, id.as_str(), e.object.clone(), t));
                            }
                            PersonEvent::ErrandDone(e) => {
                                log.say(t, id.as_str(), errand_text(&e, true));
                                close(&mut executions, &mut m.current, t, ExecOutcome::Helped);
                                errands_done.push((e, None));
                            }
                            PersonEvent::ErrandFailed(e, why) => {
                                log.say(
                                    t,
                                    id.as_str(),
                                    format!("cannot {}: {why}", errand_text(&e, false)),
                                );
                                close(&mut executions, &mut m.current, t, ExecOutcome::Failed);
                                errands_done.push((e, Some(id.clone())));
                            }
                        }
                    }
                }
            }
            for (at, ev) in m.agent.take_events() {
                match ev {
                    AgentEvent::Collision {
                        collision,
                        resolution,
                    } => {
                        let object = object_of(&tree, collision.robot_node);
                        let res = match resolution {
                            CollisionResolution::RobotContinues => "robot-continues",
                            CollisionResolution::HumanContinues => "human-continues",
                            CollisionResolution::Pending => "pending",
                        };
                        log.say(
                            at,
                            id.as_str(),
                            format!("COLLISION with {} on the {object}: {res}", collision.human),
                        );
                        collisions.push(CollisionReport {
                            at: secs(at),
                            robot: collision.robot.to_string(),
                            human: collision.human.to_string(),
                            object,
                            resolution: res.to_string(),
                        });
                    }
                    AgentEvent::Failed { node, reason } => log.say(
                        at,
                        id.as_str(),
                        format!("gives up the {} for now: {reason}", object_of(&tree, node)),
                    ),
                    AgentEvent::PeerExpired { peer } => log.say(
                        at,
                        id.as_str(),
                        format!("lost contact with {peer}: its claims expire"),
                    ),
                    _ => {}
                }
            }
            let changes = m.agent.take_changes();
            log.observer.agent_ticked(t, &m.agent, &changes);
            timelines[mi].1.extend(changes);
            if let Some(msg) = m.agent.take_outbox() {
                log.observer.peer_state(t, &msg).map_err(RunError::Record)?;
                m.transport
                    .publish(&msg)
                    .map_err(|e| RunError::Network(e.to_string()))?;
            }
        }
        tick_witness(
            &mut witness,
            &mut witness_link,
            &world_done,
            t,
            &mut hook,
            &mut log,
        )?;
        // Errands the fault dialogues asked for, done or not.
        for (e, failed_by) in errands_done {
            let Some(ri) = members
                .iter()
                .position(|m| m.agent.id().as_str() == e.robot)
            else {
                continue;
            };
            match (e.kind, failed_by) {
                // The object is within the robot's reach now: it takes it first.
                (ErrandKind::HandOver, None) => members[ri].agent.set_potential(e.node, 1e3),
                // The person could not bring it: they do it themselves if they can.
                (ErrandKind::HandOver, Some(p)) => {
                    if let Some(Role::Person(p)) = members
                        .iter_mut()
                        .find(|m| *m.agent.id() == p)
                        .map(|m| &mut m.role)
                    {
                        p.assigned.insert(e.node);
                    }
                }
                _ => {}
            }
        }
        settle_raised(
            std::mem::take(&mut raised),
            &mut members,
            twin,
            &FaultCx {
                targets: &targets,
                starts: &starts,
            },
            &mut log,
            &mut fault_reports,
            &mut retries,
            &voice,
            t,
        )?;
        // Done when every agent's tree is done and no hand still carries an object.
        if members.iter().filter(|m| m.alive).all(|m| {
            m.agent.task_done()
                && match &m.role {
                    Role::Person(p) => p.busy().is_none() && !p.has_errands(),
                    Role::Robot(r) => r.busy().is_none(),
                }
        }) {
            completed = true;
            break;
        }
        if t >= max_time || members.iter().all(|m| !m.alive) {
            break;
        }
        twin.step(tick)?;
        t = clock.now();
        if t >= next_poses {
            log.observer
                .object_poses(t, &twin.objects())
                .map_err(RunError::Record)?;
            next_poses = t + POSES_EVERY;
        }
        // The robots' devices ran on: grasp, carry, release, check.
        for (mi, m) in members.iter_mut().enumerate().filter(|(_, m)| m.alive) {
            let id = m.agent.id().clone();
            let Role::Robot(r) = &mut m.role else {
                continue;
            };
            let end = r.poll(t).map_err(|e| RunError::Device {
                agent: id.to_string(),
                reason: e.to_string(),
            })?;
            match end {
                Some(ExecEnd::Done(node)) => {
                    m.agent.finish(node, t);
                    log.say(
                        t,
                        id.as_str(),
                        format!("placed the {}", object_of(&tree, node)),
                    );
                    close(&mut executions, &mut m.current, t, ExecOutcome::Placed);
                }
                Some(ExecEnd::Failed(node, reason)) => {
                    m.agent.fail(node, &reason, t);
                    log.say(t, id.as_str(), format!("FAULT: {reason}"));
                    fault_reports.push(FaultReport {
                        at: secs(t),
                        agent: id.to_string(),
                        what: reason,
                        resolution: None,
                    });
                    close(&mut executions, &mut m.current, t, ExecOutcome::Failed);
                }
                Some(ExecEnd::Fault(node, fault)) => {
                    raised.push((mi, node, fault));
                    close(&mut executions, &mut m.current, t, ExecOutcome::Failed);
                }
                None => {}
            }
            let js = r.joint_state().map_err(|e| RunError::Device {
                agent: id.to_string(),
                reason: e.to_string(),
            })?;
            log.observer
                .joint_state(id.as_str(), &js)
                .map_err(RunError::Record)?;
        }
    }
    for (mi, m) in members.iter_mut().enumerate() {
        m.agent.refresh(t);
        timelines[mi].1.extend(m.agent.take_changes());
    }
    let end = secs(t);
    for e in executions.iter_mut() {
        if e.outcome == ExecOutcome::Unfinished {
            e.end = end;
        }
    }
    let agents = members
        .iter()
        .map(|m| {
            let name = m.agent.id().to_string();
            let mine = || executions.iter().filter(|e| e.agent == name);
            let busy: f64 = mine().map(|e| e.end - e.start).sum::<f64>() + 0.0;
            AgentReport {
                kind: match m.role {
                    Role::Robot(_) => "robot".into(),
                    Role::Person(_) => "human".into(),
                },
                done: mine()
                    .filter(|e| e.outcome == ExecOutcome::Placed)
                    .map(|e| e.object.clone())
                    .collect(),
                busy_s: busy,
                idle_s: (end - busy).max(0.0),
                name,
            }
        })
        .collect();
    let objects = twin
        .objects()
        .into_iter()
        .filter_map(|(name, p)| {
            let g = *targets.get(&name)?;
            Some(ObjectReport {
                error_m: dist(p, g),
                moved_m: starts.get(&name).map_or(f64::NAN, |s0| dist(p, *s0)),
                name,
                position: p,
                target: g,
            })
        })
        .collect();
    let sightings = members
        .iter()
        .filter_map(|m| match &m.role {
            Role::Person(p) => p.sightings().map(|(frames, found)| Sighting {
                person: m.agent.id().to_string(),
                frames,
                found,
            }),
            _ => None,
        })
        .collect();
    Ok(RunReport {
        sightings,
        name: s.file.name.clone().unwrap_or_else(|| s.source.clone()),
        seed,
        completed,
        time_s: end,
        ticks,
        lines: log.lines,
        executions,
        agents,
        collisions,
        faults: fault_reports,
        dialogue: log.turns,
        objects,
        timelines,
    })
}

/// Begin an execution record; its index.
/// One pass of the lab's witness: hear the team, see the world, vote, publish.
fn tick_witness(
    witness: &mut Agent,
    link: &mut InProcTransport,
    world_done: &[NodeId],
    t: Time,
    hook: &mut DialogueHook,
    log: &mut Log,
) -> Result<(), RunError> {
    for msg in link.drain().map_err(|e| RunError::Network(e.to_string()))? {
        witness.receive(msg, t);
    }
    for n in world_done {
        witness.observe_done(*n);
    }
    witness.tick(t, hook);
    witness.take_events();
    witness.take_changes();
    if let Some(msg) = witness.take_outbox() {
        log.observer.peer_state(t, &msg).map_err(RunError::Record)?;
        link.publish(&msg)
            .map_err(|e| RunError::Network(e.to_string()))?;
    }
    Ok(())
}

fn open(executions: &mut Vec<Execution>, agent: &str, object: String, t: Time) -> usize {
    executions.push(Execution {
        agent: agent.to_string(),
        object,
        start: secs(t),
        end: secs(t),
        outcome: ExecOutcome::Unfinished,
    });
    executions.len() - 1
}

/// End the execution a member is on, if any.
fn close(executions: &mut [Execution], current: &mut Option<usize>, t: Time, outcome: ExecOutcome) {
    if let Some(i) = current.take() {
        executions[i].end = secs(t);
        executions[i].outcome = outcome;
    }
}

/// How often the observer is given the objects' poses.
const POSES_EVERY: Duration = Duration::from_millis(100);

/// A robot waits this long after robot_retry before it takes the behavior again.
const RETRY_AFTER: Duration = Duration::from_secs(3);

/// What settling a fault needs to know about the task.
struct FaultCx<'a> {
    targets: &'a BTreeMap<String, Point>,
    /// Where each object stood at the start ("its original position").
    starts: &'a BTreeMap<String, Point>,
}

fn errand_text(e: &Errand, done: bool) -> String {
    match (e.kind, done) {
        (ErrandKind::PutBack, false) => format!("puts the {} back where it was", e.object),
        (ErrandKind::PutBack, true) => format!("has put the {} back", e.object),
        (ErrandKind::HandOver, false) => format!("brings the {} to {}", e.object, e.robot),
        (ErrandKind::HandOver, true) => {
            format!("has brought the {} within {}'s reach", e.object, e.robot)
        }
        (ErrandKind::Nudge, false) => format!("helps {} place the {}", e.robot, e.object),
        (ErrandKind::Nudge, true) => format!("has placed the {} on its target", e.object),
    }
}

fn fault_word(k: SeedFault) -> &'static str {
    match k {
        SeedFault::Missed => "missed",
        SeedFault::Dropped => "dropped",
        SeedFault::Unreachable => "unreachable",
        SeedFault::Positioning => "positioning",
    }
}

/// A point on the way from `from` towards the robot's shoulder that `robot` can take the
/// object from and still place it at `target`: where a person hands it over.
fn handover_point(
    robot: &ArmExecutor,
    twin: &dyn Twin,
    side_y: f64,
    from: Point,
    target: Point,
) -> Option<Point> {
    let o = twin.table_origin();
    // The shoulder in the table frame (the table's pose is a translation from the base).
    let shoulder = [-o[0], side_y - o[1]];
    (1..=8).map(|k| f64::from(k) / 9.0).find_map(|f| {
        let p = [
            from[0] + f * (shoulder[0] - from[0]),
            from[1] + f * (shoulder[1] - from[1]),
            from[2],
        ];
        robot.can_plan(p, target).then_some(p)
    })
}

/// Settle the faults detected this tick (seed 3.3): an unreachable object goes to another arm
/// that can reach it; otherwise the robot asks a person, whose policy answers, and the
/// resolution decides who finishes: robot_retry (the robot pauses the behavior and tries it
/// again later; the person puts a moved object back first), human_finish (the person does
/// it), robot_finish (the person brings an out-of-reach object within reach, the robot
/// finishes), collab_finish (the person moves a badly placed object onto its target).
#[allow(clippy::too_many_arguments)]
fn settle_raised(
    raised: Vec<(usize, NodeId, Fault)>,
    members: &mut [Member],
    twin: &dyn Twin,
    cx: &FaultCx,
    log: &mut Log,
    reports: &mut Vec<FaultReport>,
    retries: &mut Vec<(Time, usize, NodeId)>,
    voice: &Voice,
    t: Time,
) -> Result<(), RunError> {
    for (ri, node, fault) in raised {
        let robot = members[ri].agent.id().to_string();
        let what = format!(
            "{} the {}: {}",
            fault_word(fault.kind),
            fault.object,
            fault.detail
        );
        log.say(t, &robot, format!("FAULT: {what}"));
        members[ri].agent.fail(node, &what, t);
        let mut report = FaultReport {
            at: secs(t),
            agent: robot.clone(),
            what,
            resolution: None,
        };
        let (Some(target), Ok(now_at)) = (
            cx.targets.get(&fault.object).copied(),
            twin.object(&fault.object),
        ) else {
            reports.push(report);
            continue;
        };
        if fault.kind == SeedFault::Unreachable {
            members[ri].agent.set_potential(node, 0.0);
            let other = members.iter().enumerate().find_map(|(i, m)| match &m.role {
                Role::Robot(r) if i != ri && m.alive && r.can_plan(now_at, target) => {
                    Some(m.agent.id().to_string())
                }
                _ => None,
            });
            if let Some(other) = other {
                log.say(t, &robot, format!("leaves the {} to {other}", fault.object));
                report.resolution = Some(format!("another arm ({other})"));
                reports.push(report);
                continue;
            }
        }
        let Some(pi) = members
            .iter()
            .position(|m| m.alive && matches!(m.role, Role::Person(_)))
        else {
            // Nobody to ask: try again later (an unreachable object stays out of reach).
            if fault.kind != SeedFault::Unreachable {
                members[ri].agent.set_potential(node, 0.0);
                retries.push((t + RETRY_AFTER, ri, node));
                report.resolution = Some("robot_retry (nobody to ask)".into());
            }
            reports.push(report);
            continue;
        };
        let Role::Person(p) = &members[pi].role else {
            continue;
        };
        let spec = p.spec.clone();
        let settled = settle_fault(&fault, &robot, &spec, voice, t)?;
        let res = settled.resolution;
        let last = settled.turns.len().saturating_sub(1);
        for (i, (who, text, heard)) in settled.turns.iter().enumerate() {
            let end = (i == last).then(|| res.as_str().to_string());
            log.turn(t, "fault", who, text, heard.as_deref(), &fault.object, end)?;
        }
        report.resolution = Some(res.as_str().to_string());
        log.say(t, &robot, format!("fault settled: {}", res.as_str()));
        reports.push(report);
        // The robot leaves the behavior alone until the resolution says otherwise.
        members[ri].agent.set_potential(node, 0.0);
        let side_y = match &members[ri].role {
            Role::Robot(r) => r.shoulder_y(),
            Role::Person(_) => 0.0,
        };
        let handover = match (&members[ri].role, res) {
            (Role::Robot(r), FaultResolution::RobotFinish) => {
                handover_point(r, twin, side_y, now_at, target)
            }
            _ => None,
        };
        let errand = |kind, to| Errand {
            kind,
            node,
            robot: robot.clone(),
            object: fault.object.clone(),
            to,
        };
        let Role::Person(p) = &mut members[pi].role else {
            continue;
        };
        match res {
            FaultResolution::RobotRetry => {
                retries.push((t + RETRY_AFTER, ri, node));
                let start = cx.starts.get(&fault.object).copied();
                let said_yes = settled
                    .turns
                    .iter()
                    .any(|(w, x, _)| *w == spec.name && x == "yes");
                if let Some(s) = start.filter(|s| said_yes && dist(*s, now_at) > PLACED_WITHIN) {
                    p.ask_errand(errand(ErrandKind::PutBack, s));
                }
            }
            FaultResolution::HumanFinish => {
                p.assigned.insert(node);
            }
            FaultResolution::RobotFinish => match handover {
                Some(h) => p.ask_errand(errand(ErrandKind::HandOver, h)),
                None => {
                    log.say(
                        t,
                        &robot,
                        format!(
                            "finds no place within its reach for the {}: the person places it",
                            fault.object
                        ),
                    );
                    p.assigned.insert(node);
                }
            },
            FaultResolution::CollabFinish => p.ask_errand(errand(ErrandKind::Nudge, target)),
        }
    }
    Ok(())
}

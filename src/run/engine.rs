//! The run loop: every robot arm and every simulated person is its own
//! `teamtree_runtime::Agent` over the in-process network, each a runtime [`Member`] whose
//! phases (receive, observe, tick, execute, progress, publish) are the ones `teamtree agent`
//! runs; a pass here adds what only a twin has (stepping physics, simulated people, injected
//! faults) as named phases of [`RunLoop::pass`].

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;
use std::time::Duration;

use teamtree_executor::{ArmExecutor, PLACED_WITHIN};
use teamtree_hal::{Clock, JointState, JointTrajectory, Time};
use teamtree_intent::{Fault, IntentConfig, IntentTracker, ObjectStatus};
use teamtree_runtime::{
    Agent, AgentConfig, AgentEvent, AgentId, AllocationConfig, CollisionResolution, Decision,
    ExecEnd, Executor, InProcNetwork, InProcTransport, LinkConfig, Member, PeerMessage, Rng,
    StartRefused, Step, Timeline, Watched,
};
use teamtree_sim::{Point, SpeechMode, SpeechRoom, Twin, TwinWorld};
use teamtree_tree::{FlatTree, NodeId};

use super::backend::{arm_executor, kinematic_twin, mujoco_twin};
use super::dialogue::DialogueHook;
use super::error::RunError;
use super::log::Log;
use super::person::{Errand, ErrandKind, Person, PersonEvent};
use super::report::{
    AgentReport, CollisionReport, ExecOutcome, Execution, FaultReport, Line, ObjectReport,
    RunReport, Sighting, Turn,
};
use super::scenario::{AllocationMode, Backend, CameraMode, FaultKind, Scenario, SpeechFile};
use super::seat::{member_error, Body, Seat};
use super::settle::{settle_raised, FaultBook, FaultCx};
use super::timing::{person_models, person_prior, person_priors, robot_durations};
use super::voice::Voice;

/// Why an observer could not take what it was given (a recording that cannot be written, a
/// topic that cannot be published): the error as it came, with its sources.
pub type ObserverError = Box<dyn std::error::Error + Send + Sync>;

/// Watches a run as it goes: progress lines, and what `--record` writes.
pub trait Observer {
    fn line(&mut self, _line: &Line) {}
    fn joint_state(&mut self, _robot: &str, _state: &JointState) -> Result<(), ObserverError> {
        Ok(())
    }
    fn command(
        &mut self,
        _robot: &str,
        _at: Time,
        _t: &JointTrajectory,
    ) -> Result<(), ObserverError> {
        Ok(())
    }
    fn peer_state(&mut self, _at: Time, _msg: &PeerMessage) -> Result<(), ObserverError> {
        Ok(())
    }
    /// A dialogue turn (collision or fault).
    fn dialogue(&mut self, _turn: &Turn) -> Result<(), ObserverError> {
        Ok(())
    }
    /// Where every object is (table frame), ten times a simulated second.
    fn object_poses(
        &mut self,
        _at: Time,
        _poses: &BTreeMap<String, Point>,
    ) -> Result<(), ObserverError> {
        Ok(())
    }
    /// The intent system's belief about one object for the person `person`, when it changes.
    fn object_status(
        &mut self,
        _at: Time,
        _person: &str,
        _status: &ObjectStatus,
    ) -> Result<(), ObserverError> {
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
    /// A dialogue that cannot span passes (a fault's) asks `question` of whoever answers
    /// elsewhere ([`Observer::answers_elsewhere`]) and waits at most `patience` of run time
    /// for the answer; the run holds meanwhile. `None`: no answer came.
    fn wait_for_answer(
        &mut self,
        _robot: &str,
        _question: &str,
        _patience: Duration,
    ) -> Option<String> {
        None
    }
    /// Whether [`Observer::picture`] is wanted (drawing a frame costs a PNG encoding).
    fn wants_pictures(&self) -> bool {
        false
    }
    /// A camera's frame with what perception found drawn on it (PNG), at most every
    /// [`PICTURE_EVERY`] of run time.
    fn picture(&mut self, _at: Time, _camera: &str, _png: &[u8]) {}
}

/// An observer that wants nothing (a headless run whose report is all that counts).
pub struct Quiet;

impl Observer for Quiet {}

/// How often (run time) a camera's picture goes to an observer that wants it.
pub const PICTURE_EVERY: Duration = Duration::from_millis(500);

/// What [`Observer::hold`] says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    Go,
    /// Stop now: every arm holds where it is, the run ends unfinished.
    Stop,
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
    eyes: Option<super::eyes::HandEye>,
    seed: Option<u64>,
    observer: &mut dyn Observer,
) -> Result<RunReport, RunError> {
    let seed = seed.unwrap_or(s.file.seed);
    let mut run = RunLoop::new(s, twin_arc.as_ref(), twin_arc.clone(), eyes, seed, observer)?;
    while run.pass()? == Pass::Again {}
    run.report(seed)
}

/// Whether the run goes on after a pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    Again,
    Over,
}

/// Everything one run holds: the twin, the team's seats (each a runtime member with its
/// executor), the lab's witness, the dialogues, and what the report will say.
struct RunLoop<'a> {
    s: &'a Scenario,
    twin: &'a dyn Twin,
    tree: Arc<FlatTree>,
    targets: BTreeMap<String, Point>,
    /// Where each object stood at the start.
    starts: BTreeMap<String, Point>,
    net: InProcNetwork,
    seats: Vec<Seat>,
    /// The lab PC that runs this loop is a witness (a voter without an arm, PROTOCOL.md): a
    /// pair of arms keeps a majority when one of them dies.
    witness: Member<InProcTransport, Watched>,
    hook: DialogueHook,
    voice: Voice,
    log: Log<'a>,
    /// Injected faults of the scenario, and whether each fired.
    injected: Vec<(super::scenario::FaultFile, bool)>,
    /// Each robot's activation potential per behavior, to restore after a retry pause.
    base_potential: BTreeMap<(usize, NodeId), f64>,
    /// Injected perception errors waiting for a robot's next grasp.
    pending_miss: BTreeMap<String, Point>,
    /// Faults detected this tick, settled once every member has ticked.
    raised: Vec<(usize, NodeId, Fault)>,
    faults: FaultBook,
    executions: Vec<Execution>,
    collisions: Vec<CollisionReport>,
    timelines: Vec<teamtree_runtime::AgentTimeline>,
    tick: Duration,
    notice: Duration,
    max_time: Time,
    next_poses: Time,
    next_picture: Time,
    t: Time,
    ticks: u64,
    completed: bool,
}

impl<'a> RunLoop<'a> {
    fn new(
        s: &'a Scenario,
        twin: &'a dyn Twin,
        twin_arc: Arc<dyn Twin>,
        mut eyes: Option<super::eyes::HandEye>,
        seed: u64,
        observer: &'a mut dyn Observer,
    ) -> Result<RunLoop<'a>, RunError> {
        let world = Arc::new(TwinWorld::new(twin_arc));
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
        let witness_id = ["lab", "lab-witness", "teamtree-lab"]
            .iter()
            .map(|n| AgentId::new(n))
            .find(|n| !team.contains(n))
            .unwrap_or_else(|| AgentId::new("teamtree-lab-witness"));
        team.insert(witness_id.clone());
        let witness = Member::new(
            Agent::new(
                AgentConfig {
                    team: Some(team.clone()),
                    ..AgentConfig::witness(witness_id.as_str())
                },
                tree.clone(),
            ),
            net.endpoint(&witness_id),
            Watched,
        );
        let targets = s.targets();
        let starts: BTreeMap<String, Point> = twin.objects();
        let mut seats = Vec::new();
        let mut base_potential = BTreeMap::new();
        let mut execs = Vec::new();
        for (name, side) in &s.sides {
            execs.push((name, arm_executor(name, *side, twin, world.clone(), s)?));
        }
        // What every arm is told of the people (the same for all), once.
        let told = (s.file.allocation == AllocationMode::Time).then(|| told_of_people(s));
        for (name, exec) in execs {
            // What the arm plans for each behavior (it tells the other arms in its messages).
            let plan: Plan = robot_durations(&tree, &exec).into_iter().collect();
            let allocation = told.as_ref().map(|t| (t, &plan));
            let agent = robot_agent(twin, &tree, &team, name, &exec, allocation, |b, p| {
                base_potential.insert((seats.len(), b), p);
            });
            let link = net.endpoint(agent.id());
            seats.push(Seat::new(Member::new(
                agent,
                link,
                Body::Arm(Box::new(exec)),
            )));
        }
        let rng = Rng::new(seed);
        for h in &s.file.agents.humans {
            twin.add_hand(&h.name, h.rest)?;
            world.watch_hand(&h.name);
            let tracker = intent_tracker(s, twin, &targets)?;
            let agent = Agent::new(
                AgentConfig {
                    team: Some(team.clone()),
                    ..AgentConfig::human(&h.name)
                },
                tree.clone(),
            );
            let p = Person::new(h, rng.fork(&h.name), tracker);
            let p = match eyes.take() {
                Some(e) => p.seen_through(e),
                None => p,
            };
            let link = net.endpoint(agent.id());
            seats.push(Seat::new(Member::new(
                agent,
                link,
                Body::Person(Box::new(p)),
            )));
        }
        let speech = match &s.file.speech {
            SpeechFile::Text => SpeechMode::Text,
            SpeechFile::Audio { dir } => SpeechMode::Audio(dir.clone()),
        };
        let room =
            SpeechRoom::new(clock.clone(), speech, "robot").map_err(|e| RunError::Device {
                agent: "speech".into(),
                reason: e.to_string(),
            })?;
        let voice = Voice::new(room);
        if observer.answers_elsewhere() {
            voice.answers_from_elsewhere();
        }
        let hook = DialogueHook::new(
            tree.clone(),
            s.file.dialogue,
            &s.file.agents.humans,
            voice.clone(),
        )?;
        let timelines = seats.iter().map(|m| (m.id().clone(), Vec::new())).collect();
        Ok(RunLoop {
            s,
            twin,
            tree,
            targets,
            starts,
            net,
            seats,
            witness,
            hook,
            voice,
            log: Log {
                lines: Vec::new(),
                turns: Vec::new(),
                observer,
            },
            injected: s.file.faults.iter().map(|f| (f.clone(), false)).collect(),
            base_potential,
            pending_miss: BTreeMap::new(),
            raised: Vec::new(),
            faults: FaultBook::default(),
            executions: Vec::new(),
            collisions: Vec::new(),
            timelines,
            tick: Duration::from_secs_f64(s.file.tick),
            notice: Duration::from_secs_f64(s.file.camera.notice),
            max_time: Time::from_secs_f64(s.file.max_time),
            next_poses: Time::ZERO,
            next_picture: Time::ZERO,
            t: clock.now(),
            ticks: 0,
            completed: false,
        })
    }

    /// One pass of the loop, in its phases: the live view's word, faults, what the table
    /// shows, the people's dialogues, every member's tick, the witness, errands, fault
    /// dialogues, completion, then the twin steps and the devices run on.
    fn pass(&mut self) -> Result<Pass, RunError> {
        self.ticks += 1;
        if self.log.observer.hold(self.t) == Hold::Stop {
            self.log.say(
                self.t,
                "lab",
                "stopped from the live view: every arm holds where it is".into(),
            );
            return Ok(Pass::Over);
        }
        for text in self.log.observer.answers() {
            self.voice.answer(&text);
        }
        self.end_retry_pauses();
        self.inject_faults()?;
        let world_done = self.table_done();
        self.undo_or_losers();
        self.move_people_on()?;
        self.show_pictures()?;
        let errands = self.tick_members(&world_done)?;
        self.tick_witness(&world_done)?;
        self.follow_errands(errands);
        self.settle_faults()?;
        if self.task_over() {
            return Ok(Pass::Over);
        }
        self.step_twin()?;
        self.poll_devices()?;
        Ok(Pass::Again)
    }

    /// robot_retry: the pause is over, and nobody is still putting the object back (a slow
    /// person may take longer than the pause): the robot may take the behavior again.
    fn end_retry_pauses(&mut self) {
        let (t, seats, base) = (self.t, &mut self.seats, &self.base_potential);
        self.faults.retries.retain(|(when, mi, node)| {
            let returning = seats
                .iter()
                .filter_map(Seat::person)
                .any(|p| p.putting_back(*node));
            if *when > t || returning {
                return true;
            }
            if let Some(p) = base.get(&(*mi, *node)) {
                seats[*mi].member.agent.set_potential(*node, *p);
            }
            false
        });
    }

    /// The scenario's injected faults that are due: a robot killed, a grip let go, a view off.
    fn inject_faults(&mut self) -> Result<(), RunError> {
        let t = self.t;
        let mut fired_now = Vec::new();
        for (f, fired) in self.injected.iter_mut() {
            if *fired || t < Time::from_secs_f64(f.at) {
                continue;
            }
            *fired = true;
            let Some(m) = self.seats.iter_mut().find(|m| m.id().as_str() == f.agent) else {
                continue;
            };
            let device = |e: teamtree_hal::HalError| RunError::Device {
                agent: f.agent.clone(),
                reason: e.to_string(),
            };
            let Body::Arm(r) = &mut m.member.executor else {
                continue;
            };
            let what = match f.kind {
                FaultKind::Kill => {
                    m.alive = false;
                    self.net.set_down(m.member.agent.id(), true);
                    r.abort(t).map_err(device)?;
                    close(&mut self.executions, &mut m.current, t, ExecOutcome::Killed);
                    "killed (injected): its arm stops and it goes silent".to_string()
                }
                FaultKind::Drop => {
                    if !r.drop_object().map_err(device)? {
                        // Nothing in the hand yet: it lets go of the next thing it holds.
                        *fired = false;
                        continue;
                    }
                    "the gripper lets go (injected)".to_string()
                }
                FaultKind::Miss => {
                    self.pending_miss.insert(f.agent.clone(), f.offset);
                    let o = f.offset;
                    format!(
                        "its view of the next object it takes is off by {:.0} mm (injected)",
                        (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt() * 1e3
                    )
                }
            };
            fired_now.push((f.agent.clone(), what));
        }
        for (agent, what) in fired_now {
            self.report_fault(&agent, what);
        }
        Ok(())
    }

    /// A fault with no dialogue: a "FAULT:" line and the report's entry.
    fn report_fault(&mut self, agent: &str, what: String) {
        self.log.say(self.t, agent, format!("FAULT: {what}"));
        self.faults.reports.push(FaultReport {
            at: secs(self.t),
            agent: agent.to_string(),
            what,
            resolution: None,
        });
    }

    /// The table as the cameras see it (oracle): behaviors whose object rests at its target
    /// and is in nobody's hands.
    fn table_done(&self) -> Vec<NodeId> {
        let busy_objects: BTreeSet<String> = self
            .seats
            .iter()
            .filter(|m| m.alive)
            .filter_map(|m| m.member.executor.busy())
            .map(|n| object_of(&self.tree, n))
            .collect();
        let objects = self.twin.objects();
        self.tree
            .behaviors
            .iter()
            .copied()
            .filter(|b| {
                let o = object_of(&self.tree, *b);
                !busy_objects.contains(&o)
                    && match (objects.get(&o), self.targets.get(&o)) {
                        (Some(p), Some(g)) => dist(*p, *g) <= PLACED_WITHIN,
                        _ => false,
                    }
            })
            .collect()
    }

    /// OR collisions: the loser's alternative is taken back if it was moved already.
    fn undo_or_losers(&mut self) {
        for (who, undo) in std::mem::take(&mut self.hook.undos) {
            let (Some(start), Ok(now_at)) = (
                self.starts.get(&undo.object).copied(),
                self.twin.object(&undo.object),
            ) else {
                continue;
            };
            if dist(start, now_at) <= PLACED_WITHIN {
                continue;
            }
            let Some(node) = self.tree.find_object(&undo.object) else {
                continue;
            };
            let robot = self
                .seats
                .iter()
                .find(|m| m.arm().is_some())
                .map(|m| m.id().to_string())
                .unwrap_or_default();
            match self
                .seats
                .iter_mut()
                .find(|m| *m.id() == who)
                .and_then(Seat::person_mut)
            {
                Some(p) => p.ask_errand(Errand {
                    kind: ErrandKind::PutBack,
                    node,
                    robot,
                    object: undo.object.clone(),
                    to: start,
                }),
                None => self.log.say(
                    self.t,
                    who.as_str(),
                    format!(
                        "leaves the {} where it is: a robot does not yet put an OR alternative back",
                        undo.object
                    ),
                ),
            }
        }
    }

    /// People told to move on by a dialogue.
    fn move_people_on(&mut self) -> Result<(), RunError> {
        let t = self.t;
        for (human, node) in std::mem::take(&mut self.hook.told_to_move_on) {
            let Some(m) = self.seats.iter_mut().find(|m| *m.id() == human) else {
                continue;
            };
            let Body::Person(p) = &mut m.member.executor else {
                continue;
            };
            p.avoided.insert(node);
            if p.busy() != Some(node) {
                continue;
            }
            if let Some(PersonEvent::GaveUp(n, why)) =
                p.give_up(&mut m.member.agent, self.twin, t, "the robot takes it")?
            {
                self.log.say(
                    t,
                    &p.name,
                    format!("moves on from the {}: {why}", object_of(&self.tree, n)),
                );
            }
            close(&mut self.executions, &mut m.current, t, ExecOutcome::GaveUp);
        }
        Ok(())
    }

    /// Every live member's pass through the runtime's member phases: receive, observe, tick,
    /// execute (an arm) or follow the person's hand, then publish. The errands people ended.
    fn tick_members(&mut self, world_done: &[NodeId]) -> Result<Vec<ErrandEnd>, RunError> {
        let people_busy: Vec<(AgentId, NodeId)> = self
            .seats
            .iter()
            .filter_map(|m| Some((m.id().clone(), m.person()?.busy()?)))
            .collect();
        let mut errands = Vec::new();
        for mi in 0..self.seats.len() {
            if !self.seats[mi].alive {
                continue;
            }
            let t = self.t;
            let seat = &mut self.seats[mi];
            seat.member.receive(t).map_err(member_error)?;
            let settled = seat.member.observe(world_done, t);
            let id = seat.id().to_string();
            for n in settled.withdrawn {
                let object = object_of(&self.tree, n);
                self.log.say(
                    t,
                    &id,
                    format!("saw the {object} at its target, then not: not done"),
                );
            }
            let seat = &mut self.seats[mi];
            let decisions = seat.member.tick(t, &mut self.hook);
            self.speak_dialogue_lines(mi)?;
            if self.seats[mi].arm().is_some() {
                self.execute(mi, decisions)?;
            } else {
                errands.extend(self.follow_person(mi, &people_busy)?);
            }
            self.publish(mi)?;
        }
        Ok(errands)
    }

    /// The collision dialogue's lines of the tick just made, and speech errors.
    fn speak_dialogue_lines(&mut self, mi: usize) -> Result<(), RunError> {
        for spoken in self.hook.take_lines() {
            self.log.turn(
                spoken.at,
                "collision",
                &spoken.speaker,
                &spoken.text,
                spoken.heard.as_deref(),
                &spoken.object,
                spoken.resolution,
            )?;
        }
        let id = self.seats[mi].id().to_string();
        for e in self.voice.take_errors() {
            self.log.say(self.t, &id, format!("SPEECH: {e}"));
        }
        Ok(())
    }

    /// A robot carries out its decisions on its arm (the runtime's one executor).
    fn execute(&mut self, mi: usize, decisions: Vec<Decision>) -> Result<(), RunError> {
        let t = self.t;
        let seat = &mut self.seats[mi];
        let id = seat.id().to_string();
        if decisions.iter().any(|d| matches!(d, Decision::Start(_))) {
            if let (Some(offset), Body::Arm(r)) =
                (self.pending_miss.remove(&id), &mut seat.member.executor)
            {
                r.inject_view_error(offset);
            }
        }
        let steps = seat.member.carry_out(decisions, t).map_err(member_error)?;
        for step in steps {
            match step {
                Step::Started { node, started, .. } => {
                    let object = object_of(&self.tree, node);
                    let traj = started.trajectory.unwrap_or_default();
                    self.log.say(t, &id, format!("takes the {object}"));
                    self.log
                        .observer
                        .command(&id, t, &traj)
                        .map_err(RunError::Record)?;
                    self.seats[mi].current = Some(open(&mut self.executions, &id, object, t));
                }
                Step::Refused {
                    node,
                    refused: StartRefused::Fault(fault),
                    ..
                } => self.raised.push((mi, node, fault)),
                Step::Refused {
                    refused: StartRefused::Other(reason),
                    ..
                } => {
                    // The member gave it up and left it to the others.
                    self.report_fault(&id, reason);
                }
                Step::Aborted { node, .. } => {
                    self.log.say(
                        t,
                        &id,
                        format!("stops and leaves the {}", object_of(&self.tree, node)),
                    );
                    let seat = &mut self.seats[mi];
                    close(
                        &mut self.executions,
                        &mut seat.current,
                        t,
                        ExecOutcome::Yielded,
                    );
                }
                Step::Paused { node, .. } => self.log.say(
                    t,
                    &id,
                    format!(
                        "holds still over the {} until the person answers",
                        object_of(&self.tree, node)
                    ),
                ),
                Step::Resumed { node, .. } => self.log.say(
                    t,
                    &id,
                    format!("goes on with the {}", object_of(&self.tree, node)),
                ),
                Step::Released { .. } | Step::Ended { .. } => {}
            }
        }
        Ok(())
    }

    /// A simulated person acts by their policy; what the robots' model of them says.
    fn follow_person(
        &mut self,
        mi: usize,
        people_busy: &[(AgentId, NodeId)],
    ) -> Result<Vec<ErrandEnd>, RunError> {
        let t = self.t;
        let targets = &self.targets;
        let target_of = |o: &str| targets.get(o).copied();
        let seat = &mut self.seats[mi];
        let id = seat.id().clone();
        let Body::Person(p) = &mut seat.member.executor else {
            return Ok(Vec::new());
        };
        let others: Vec<NodeId> = people_busy
            .iter()
            .filter(|(h, _)| *h != id)
            .map(|(_, n)| *n)
            .collect();
        let events = p.update(
            &mut seat.member.agent,
            &self.tree,
            self.twin,
            &target_of,
            &others,
            self.notice,
            t,
        )?;
        for status in p.take_statuses() {
            self.log
                .observer
                .object_status(t, &p.name, &status)
                .map_err(RunError::Record)?;
        }
        let mut errands = Vec::new();
        for ev in events {
            if let Some(e) = self.person_event(mi, ev) {
                errands.push(e);
            }
        }
        Ok(errands)
    }

    /// Log one event of a person and keep the execution records; an errand that ended.
    fn person_event(&mut self, mi: usize, ev: PersonEvent) -> Option<ErrandEnd> {
        let t = self.t;
        let id = self.seats[mi].id().to_string();
        let object = |n: NodeId| object_of(&self.tree, n);
        let (text, record) = match ev {
            PersonEvent::Reaches(n) => (
                format!("reaches for the {}", object(n)),
                Record::Open(object(n)),
            ),
            PersonEvent::Started(n) => (
                format!("is seen going for the {} (intent: Started)", object(n)),
                Record::Keep,
            ),
            PersonEvent::Done(n) => (
                format!("is seen placing the {} (intent: Done)", object(n)),
                Record::Keep,
            ),
            PersonEvent::Placed(n) => (
                format!("places the {}", object(n)),
                Record::Close(ExecOutcome::Placed),
            ),
            PersonEvent::GaveUp(n, why) => (
                format!("moves on from the {}: {why}", object(n)),
                Record::Close(ExecOutcome::GaveUp),
            ),
            PersonEvent::ErrandBegun(e) => {
                let text = errand_text(&e, false);
                (text, Record::Open(e.object))
            }
            PersonEvent::ErrandDone(e) => {
                self.log.say(t, &id, errand_text(&e, true));
                let seat = &mut self.seats[mi];
                close(
                    &mut self.executions,
                    &mut seat.current,
                    t,
                    ExecOutcome::Helped,
                );
                return Some((e, None));
            }
            PersonEvent::ErrandFailed(e, why) => {
                self.log
                    .say(t, &id, format!("cannot {}: {why}", errand_text(&e, false)));
                let seat = &mut self.seats[mi];
                close(
                    &mut self.executions,
                    &mut seat.current,
                    t,
                    ExecOutcome::Failed,
                );
                return Some((e, Some(AgentId::new(&id))));
            }
        };
        self.log.say(t, &id, text);
        let seat = &mut self.seats[mi];
        match record {
            Record::Open(object) => {
                seat.current = Some(open(&mut self.executions, &id, object, t));
            }
            Record::Close(outcome) => close(&mut self.executions, &mut seat.current, t, outcome),
            Record::Keep => {}
        }
        None
    }

    /// The member's events of this pass into the log and the report, its timeline changes to
    /// the observer, and its state on the network.
    fn publish(&mut self, mi: usize) -> Result<(), RunError> {
        let id = self.seats[mi].id().to_string();
        let events = self.seats[mi].member.agent.take_events();
        for (at, ev) in events {
            self.agent_event(&id, at, ev);
        }
        let t = self.t;
        let seat = &mut self.seats[mi];
        let changes = seat.member.agent.take_changes();
        self.log
            .observer
            .agent_ticked(t, &seat.member.agent, &changes);
        self.timelines[mi].1.extend(changes);
        if let Some(msg) = seat.member.publish().map_err(member_error)? {
            self.log
                .observer
                .peer_state(t, &msg)
                .map_err(RunError::Record)?;
        }
        Ok(())
    }

    fn agent_event(&mut self, id: &str, at: Time, ev: AgentEvent) {
        match ev {
            AgentEvent::Collision {
                collision,
                resolution,
            } => {
                let object = object_of(&self.tree, collision.robot_node);
                let res = match resolution {
                    CollisionResolution::RobotContinues => "robot-continues",
                    CollisionResolution::HumanContinues => "human-continues",
                    CollisionResolution::Pending => "pending",
                };
                self.log.say(
                    at,
                    id,
                    format!("COLLISION with {} on the {object}: {res}", collision.human),
                );
                self.collisions.push(CollisionReport {
                    at: secs(at),
                    robot: collision.robot.to_string(),
                    human: collision.human.to_string(),
                    object,
                    resolution: res.to_string(),
                });
            }
            AgentEvent::Failed { node, reason } => self.log.say(
                at,
                id,
                format!(
                    "gives up the {} for now: {reason}",
                    object_of(&self.tree, node)
                ),
            ),
            AgentEvent::PeerExpired { peer } => self.log.say(
                at,
                id,
                format!("lost contact with {peer}: its claims expire"),
            ),
            _ => {}
        }
    }

    /// One pass of the lab's witness: hear the team, see the world, vote, publish.
    fn tick_witness(&mut self, world_done: &[NodeId]) -> Result<(), RunError> {
        let t = self.t;
        let w = &mut self.witness;
        w.receive(t).map_err(member_error)?;
        w.observe(world_done, t);
        w.agent.tick(t, &mut self.hook);
        w.agent.take_events();
        w.agent.take_changes();
        if let Some(msg) = w.publish().map_err(member_error)? {
            self.log
                .observer
                .peer_state(t, &msg)
                .map_err(RunError::Record)?;
        }
        Ok(())
    }

    /// Errands the fault dialogues asked for, done or not.
    fn follow_errands(&mut self, errands: Vec<ErrandEnd>) {
        for (e, failed_by) in errands {
            let Some(ri) = self.seats.iter().position(|m| m.id().as_str() == e.robot) else {
                continue;
            };
            match (e.kind, failed_by) {
                // The object is within the robot's reach now: it takes it first.
                (ErrandKind::HandOver, None) => {
                    self.seats[ri].member.agent.set_potential(e.node, 1e3)
                }
                // The person could not bring it: they do it themselves if they can.
                (ErrandKind::HandOver, Some(p)) => {
                    if let Some(p) = self
                        .seats
                        .iter_mut()
                        .find(|m| *m.id() == p)
                        .and_then(Seat::person_mut)
                    {
                        p.assigned.insert(e.node);
                    }
                }
                _ => {}
            }
        }
    }

    fn settle_faults(&mut self) -> Result<(), RunError> {
        settle_raised(
            std::mem::take(&mut self.raised),
            &mut self.seats,
            &FaultCx {
                twin: self.twin,
                targets: &self.targets,
                starts: &self.starts,
                voice: &self.voice,
            },
            &mut self.log,
            &mut self.faults,
            self.t,
        )
    }

    /// Done when every agent's tree is done and no hand still carries an object; over too at
    /// `max_time` or when nobody is left.
    fn task_over(&mut self) -> bool {
        let live = || self.seats.iter().filter(|m| m.alive);
        if live().all(|m| m.member.agent.task_done() && m.settled()) {
            self.completed = true;
            return true;
        }
        self.t >= self.max_time || self.seats.iter().all(|m| !m.alive)
    }

    /// What the cameras that watch people saw, with the detected hand drawn, for an observer
    /// that wants it (the live view).
    fn show_pictures(&mut self) -> Result<(), RunError> {
        if self.t < self.next_picture || !self.log.observer.wants_pictures() {
            return Ok(());
        }
        self.next_picture = self.t + PICTURE_EVERY;
        for seat in &mut self.seats {
            let Some(person) = seat.person_mut() else {
                continue;
            };
            if let Some((camera, png)) = person.picture()? {
                self.log.observer.picture(self.t, &camera, &png);
            }
        }
        Ok(())
    }

    fn step_twin(&mut self) -> Result<(), RunError> {
        self.twin.step(self.tick)?;
        self.t = self.twin.clock().now();
        if self.t >= self.next_poses {
            self.log
                .observer
                .object_poses(self.t, &self.twin.objects())
                .map_err(RunError::Record)?;
            self.next_poses = self.t + POSES_EVERY;
        }
        Ok(())
    }

    /// The robots' devices ran on: grasp, carry, release, check (the member's progress).
    fn poll_devices(&mut self) -> Result<(), RunError> {
        let t = self.t;
        for mi in 0..self.seats.len() {
            if !self.seats[mi].alive || self.seats[mi].arm().is_none() {
                continue;
            }
            let id = self.seats[mi].id().to_string();
            let seat = &mut self.seats[mi];
            let step = seat.member.progress(t).map_err(member_error)?;
            let outcome = match step {
                Some(Step::Ended {
                    end: ExecEnd::Done(node),
                    ..
                }) => {
                    let text = format!("placed the {}", object_of(&self.tree, node));
                    self.log.say(t, &id, text);
                    Some(ExecOutcome::Placed)
                }
                Some(Step::Ended {
                    end: ExecEnd::Failed(_, reason),
                    ..
                }) => {
                    self.report_fault(&id, reason);
                    Some(ExecOutcome::Failed)
                }
                Some(Step::Ended {
                    end: ExecEnd::Fault(node, fault),
                    ..
                }) => {
                    self.raised.push((mi, node, fault));
                    Some(ExecOutcome::Failed)
                }
                _ => None,
            };
            let seat = &mut self.seats[mi];
            if let Some(o) = outcome {
                close(&mut self.executions, &mut seat.current, t, o);
            }
            if let Some(r) = seat.arm() {
                let js = r.joint_state().map_err(|e| RunError::Device {
                    agent: id.clone(),
                    reason: e.to_string(),
                })?;
                self.log
                    .observer
                    .joint_state(&id, &js)
                    .map_err(RunError::Record)?;
            }
        }
        Ok(())
    }

    /// What happened: executions, agents' busy and idle time, objects, sightings, timelines.
    fn report(mut self, seed: u64) -> Result<RunReport, RunError> {
        let t = self.t;
        for (mi, m) in self.seats.iter_mut().enumerate() {
            m.member.agent.refresh(t);
            self.timelines[mi].1.extend(m.member.agent.take_changes());
        }
        let end = secs(t);
        for e in self.executions.iter_mut() {
            if e.outcome == ExecOutcome::Unfinished {
                e.end = end;
            }
        }
        let agents = self
            .seats
            .iter()
            .map(|m| agent_report(m, &self.executions, end))
            .collect();
        let objects = self
            .twin
            .objects()
            .into_iter()
            .filter_map(|(name, p)| {
                let g = *self.targets.get(&name)?;
                Some(ObjectReport {
                    error_m: dist(p, g),
                    moved_m: self.starts.get(&name).map_or(f64::NAN, |s0| dist(p, *s0)),
                    name,
                    position: p,
                    target: g,
                })
            })
            .collect();
        let sightings = self
            .seats
            .iter()
            .filter_map(|m| {
                let (frames, found) = m.person()?.sightings()?;
                Some(Sighting {
                    person: m.id().to_string(),
                    frames,
                    found,
                })
            })
            .collect();
        Ok(RunReport {
            sightings,
            name: self
                .s
                .file
                .name
                .clone()
                .unwrap_or_else(|| self.s.source.clone()),
            seed,
            completed: self.completed,
            time_s: end,
            ticks: self.ticks,
            lines: self.log.lines,
            executions: self.executions,
            agents,
            collisions: self.collisions,
            faults: self.faults.reports,
            dialogue: self.log.turns,
            objects,
            timelines: self.timelines,
        })
    }
}

/// An errand a person ended, and who failed it (`None`: done).
type ErrandEnd = (Errand, Option<AgentId>);

/// What a person's event does to their execution records.
enum Record {
    Open(String),
    Close(ExecOutcome),
    Keep,
}

/// What the robots of a time-aware run are told of the people: their prior, each one's
/// model, who asked for the task (each arm's own plan is added per arm).
fn told_of_people(s: &Scenario) -> AllocationConfig {
    AllocationConfig {
        person_prior: person_prior(s).unwrap_or(AllocationConfig::default().person_prior),
        priors: person_priors(s)
            .into_iter()
            .map(|(name, d)| (AgentId::new(&name), d))
            .collect(),
        models: person_models(s)
            .into_iter()
            .map(|(name, m)| (AgentId::new(&name), m))
            .collect(),
        requesters: s.file.request.iter().map(|r| AgentId::new(&r.by)).collect(),
        ..AllocationConfig::default()
    }
}

/// An arm's planned duration per behavior (`None`: it cannot do it).
type Plan = BTreeMap<NodeId, Option<f64>>;

/// A robot's agent: on the team; with `allocation` (what it is told of the people, and its
/// plan) time-aware, its plan as its durations (the other arms hear it in its messages, as
/// on a lab network); and the nearer arm's higher activation potential for each object
/// (`base(behavior, potential)`).
fn robot_agent(
    twin: &dyn Twin,
    tree: &Arc<FlatTree>,
    team: &BTreeSet<AgentId>,
    name: &str,
    exec: &ArmExecutor,
    allocation: Option<(&AllocationConfig, &Plan)>,
    mut base: impl FnMut(NodeId, f64),
) -> Agent {
    let mut agent = Agent::new(
        AgentConfig {
            team: Some(team.clone()),
            ..AgentConfig::robot(name)
        },
        tree.clone(),
    );
    if let Some((told, plan)) = allocation {
        agent.use_time(told.clone());
        for (b, d) in plan {
            agent.set_duration(*b, *d);
        }
    }
    for b in &tree.behaviors {
        let p = twin
            .object(&object_of(tree, *b))
            .map(|p| exec.potential_at(p))
            .unwrap_or(0.0);
        agent.set_potential(*b, p);
        base(*b, p);
    }
    agent
}

/// The intent system watching a person's hand, when the scenario's camera gives one.
fn intent_tracker(
    s: &Scenario,
    twin: &dyn Twin,
    targets: &BTreeMap<String, Point>,
) -> Result<Option<IntentTracker>, RunError> {
    if s.file.camera.mode == CameraMode::Target {
        return Ok(None);
    }
    let refused = |what: String| RunError::Scenario {
        source_name: s.source.clone(),
        field: "objects".into(),
        reason: what,
    };
    let objects: Vec<(String, Point)> = twin.objects().into_iter().collect();
    let mut tr = IntentTracker::new(&objects, IntentConfig::default())
        .map_err(|e| refused(format!("the intent system refuses them: {e}")))?;
    for (name, g) in targets {
        tr.set_target(name, *g).map_err(|e| {
            refused(format!(
                "the intent system refuses the target of '{name}': {e}"
            ))
        })?;
    }
    Ok(Some(tr))
}

fn agent_report(m: &Seat, executions: &[Execution], end: f64) -> AgentReport {
    let name = m.id().to_string();
    let mine = || executions.iter().filter(|e| e.agent == name);
    let busy: f64 = mine().map(|e| e.end - e.start).sum::<f64>() + 0.0;
    AgentReport {
        kind: if m.arm().is_some() { "robot" } else { "human" }.into(),
        done: mine()
            .filter(|e| e.outcome == ExecOutcome::Placed)
            .map(|e| e.object.clone())
            .collect(),
        busy_s: busy,
        idle_s: (end - busy).max(0.0),
        name,
    }
}

/// Begin an execution record; its index.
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

fn dist(a: Point, b: Point) -> f64 {
    teamtree_hal::distance(a, b)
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

//! One team member, real or simulated: the loop receive peer state -> observe -> tick the
//! agent -> execute -> publish, on an injected [`Clock`]. What differs between `simulate`, the
//! twin and the lab is a plug-in of this loop, never a second loop:
//!
//! - the [`Transport`] (in-process network or DDS);
//! - the [`Executor`] ([`TimedExecutor`] waits a duration; the HAL executor of
//!   `teamtree-executor` drives an arm and a gripper);
//! - a [`Supervisor`] that sees each behavior's end (fault dialogues, retries) and what the
//!   world shows done.
//!
//! [`Member`] holds the phases as named functions so a caller that owns a wider loop (the
//! scenario runner steps a physics twin between them) calls the same code; [`run_member`] is
//! the whole loop for a member on its own (`teamtree agent`).

use std::time::Duration;

use teamtree_hal::{Clock, HalError, JointTrajectory, Time};
use teamtree_tree::{Behavior, FlatTree, NodeId};

use crate::agent::{Agent, AgentEvent, Decision, Status};
use crate::hooks::CollisionHook;
use crate::transport::Transport;
use crate::{Rng, RuntimeError};

/// How a behavior ended, as its executor saw it.
#[derive(Debug, Clone, PartialEq)]
pub enum ExecEnd<F> {
    /// Done (placed where it belongs, held until released, waited out).
    Done(NodeId),
    /// One of the seed's faults, detected from the device signals.
    Fault(NodeId, F),
    /// Anything else (the arm failed, the motion was cancelled).
    Failed(NodeId, String),
}

impl<F> ExecEnd<F> {
    pub fn node(&self) -> NodeId {
        match self {
            ExecEnd::Done(n) | ExecEnd::Fault(n, _) | ExecEnd::Failed(n, _) => *n,
        }
    }
}

/// Why a behavior could not start. Nothing moved.
#[derive(Debug, Clone, PartialEq)]
pub enum StartRefused<F> {
    /// A seed fault found before moving (Unreachable).
    Fault(F),
    /// Anything else (the safety wrapper refused, a device error, an unknown object).
    Other(String),
}

/// A behavior started; the motion it planned, if it moves an arm.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Started {
    pub trajectory: Option<JointTrajectory>,
}

/// Turns the behaviors an agent decides to run into work: waiting, or commands to devices.
pub trait Executor {
    /// What the executor reports besides done and failed (the seed's faults on a robot).
    type Fault: Clone + std::fmt::Debug;

    /// A sentence a person can hear saying why this executor can never perform `behavior`
    /// ("I cannot pour the tea with the left arm ..."), or `None` if it can.
    fn cannot(&self, _behavior: &Behavior) -> Option<String> {
        None
    }
    /// Start `behavior` (tree node `node`) now.
    fn start(
        &mut self,
        node: NodeId,
        behavior: &Behavior,
        now: Time,
    ) -> Result<Started, StartRefused<Self::Fault>>;
    /// Progress the behavior in hand; its end once it ended.
    fn poll(&mut self, now: Time) -> Result<Option<ExecEnd<Self::Fault>>, HalError>;
    /// Stop at once; the behavior that was running, if any.
    fn abort(&mut self, now: Time) -> Result<Option<NodeId>, HalError>;
    /// A HOLD whose siblings are done: let go (the agent already marked it done).
    fn release(&mut self, _node: NodeId, _now: Time) -> Result<(), HalError> {
        Ok(())
    }
    /// A dialogue about the behavior in hand waits for the person: hold still where you are,
    /// keeping the behavior (an executor with nothing that moves has nothing to do).
    fn pause(&mut self, _now: Time) -> Result<(), HalError> {
        Ok(())
    }
    /// Carry on with the behavior in hand from where [`Executor::pause`] stopped it.
    fn resume(&mut self, _now: Time) -> Result<(), HalError> {
        Ok(())
    }
    /// The behavior in hand (including the let-go after a HOLD).
    fn busy(&self) -> Option<NodeId>;
    /// A line about the behavior that just ended (where an object was let go), if any.
    fn detail(&self) -> Option<String> {
        None
    }
    /// When the executor next needs a pass sooner than the tick (a timed behavior's end).
    fn wake_at(&self) -> Option<Time> {
        None
    }
}

/// What one pass of a member did, for the caller's log and records.
#[derive(Debug, Clone, PartialEq)]
pub enum Step<F> {
    Started {
        node: NodeId,
        at: Time,
        started: Started,
    },
    /// The executor could not start it; the agent gave it up (see `refused`).
    Refused {
        node: NodeId,
        at: Time,
        refused: StartRefused<F>,
    },
    /// Stopped by the agent (a peer's prior claim, a dialogue gave it to a person).
    Aborted {
        node: NodeId,
        at: Time,
    },
    /// A HOLD let go.
    Released {
        node: NodeId,
        at: Time,
    },
    /// Holding still while a dialogue about it waits for an answer.
    Paused {
        node: NodeId,
        at: Time,
    },
    /// Going on after the dialogue.
    Resumed {
        node: NodeId,
        at: Time,
    },
    Ended {
        end: ExecEnd<F>,
        at: Time,
    },
}

/// What an operator asks of a member from outside the team (the live view's controls).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Hold still where you are (keeping the grip and the behavior in hand) and take nothing
    /// new; keep hearing, voting and publishing, so the team knows where you are.
    Pause,
    /// Go on from where the pause stopped.
    Resume,
    /// Hold still and leave the loop: the task is not completed here.
    Stop,
}

/// An agent with its transport and its executor.
pub struct Member<T: Transport, E: Executor> {
    pub agent: Agent,
    pub transport: T,
    pub executor: E,
    pub received: u64,
    /// An operator paused this member ([`Member::hold`]).
    held: bool,
}

impl<T: Transport, E: Executor> Member<T, E> {
    pub fn new(agent: Agent, transport: T, executor: E) -> Member<T, E> {
        Member {
            agent,
            transport,
            executor,
            received: 0,
            held: false,
        }
    }

    /// An operator's pause: the executor holds still where it is, keeping its grip and the
    /// behavior in hand, and the agent claims nothing new until [`Member::go_on`]. It goes on
    /// hearing, voting and publishing, so what it holds stays its own and nobody waits for it.
    pub fn hold(&mut self, now: Time) -> Result<(), RuntimeError> {
        self.held = true;
        self.executor.pause(now).map_err(|e| self.device(e))
    }

    /// The end of an operator's pause. A dialogue that still waits for its answer keeps the
    /// arm still until it is answered.
    pub fn go_on(&mut self, now: Time) -> Result<(), RuntimeError> {
        if !std::mem::replace(&mut self.held, false) || self.agent.dialogue_pause().is_some() {
            return Ok(());
        }
        self.executor.resume(now).map_err(|e| self.device(e))
    }

    /// Whether an operator holds this member still.
    pub fn held(&self) -> bool {
        self.held
    }

    /// Behaviors of the tree this executor can never perform, with the sentence why.
    pub fn refusals(&self) -> Vec<(NodeId, String)> {
        let tree = self.agent.tree().clone();
        tree.behaviors
            .iter()
            .filter_map(|b| {
                let beh = tree.node(*b).behavior()?;
                self.executor.cannot(beh).map(|why| (*b, why))
            })
            .collect()
    }

    /// Phase 1: merge what the peers published.
    pub fn receive(&mut self, now: Time) -> Result<(), RuntimeError> {
        for m in self.transport.drain()? {
            self.received += 1;
            self.agent.receive(m, now);
        }
        Ok(())
    }

    /// Phase 2: behaviors the world shows done (objects at their targets); they count once
    /// the world has shown them so for [`crate::SETTLE`] ([`Agent::observe_world`]).
    pub fn observe(&mut self, done: &[NodeId], now: Time) -> crate::Settled {
        self.agent.observe_world(done, now)
    }

    /// Phase 3 and 4: tick the agent and carry out its decisions on the executor.
    pub fn decide(
        &mut self,
        now: Time,
        hook: &mut dyn CollisionHook,
    ) -> Result<Vec<Step<E::Fault>>, RuntimeError> {
        let decisions = self.tick(now, hook);
        self.carry_out(decisions, now)
    }

    /// Phase 3 alone: tick the agent, which claims nothing new while the executor still
    /// finishes what the agent already counts done (the let-go after a HOLD; starting now would
    /// cut it short) or while an operator holds it.
    pub fn tick(&mut self, now: Time, hook: &mut dyn CollisionHook) -> Vec<Decision> {
        let working = matches!(self.agent.status(), crate::Status::Working { .. });
        self.agent
            .set_hands_full(self.held || (!working && self.executor.busy().is_some()));
        self.agent.tick(now, hook)
    }

    /// Phase 4 alone: carry out decisions of a tick the caller made (to speak a dialogue's
    /// lines between the tick and the motions it starts).
    pub fn carry_out(
        &mut self,
        decisions: Vec<Decision>,
        now: Time,
    ) -> Result<Vec<Step<E::Fault>>, RuntimeError> {
        let mut steps = Vec::new();
        for d in decisions {
            match d {
                Decision::Start(node) => steps.push(self.start(node, now)?),
                Decision::Abort(node) => {
                    if self.executor.busy() == Some(node) {
                        self.executor.abort(now).map_err(|e| self.device(e))?;
                    }
                    steps.push(Step::Aborted { node, at: now });
                }
                Decision::Release(node) => {
                    self.executor
                        .release(node, now)
                        .map_err(|e| self.device(e))?;
                    steps.push(Step::Released { node, at: now });
                }
                Decision::Pause(node) => {
                    if self.executor.busy() == Some(node) {
                        self.executor.pause(now).map_err(|e| self.device(e))?;
                    }
                    steps.push(Step::Paused { node, at: now });
                }
                Decision::Resume(node) => {
                    // Answered while an operator holds it: it goes on with the operator.
                    if self.executor.busy() == Some(node) && !self.held {
                        self.executor.resume(now).map_err(|e| self.device(e))?;
                    }
                    steps.push(Step::Resumed { node, at: now });
                }
            }
        }
        Ok(steps)
    }

    fn start(&mut self, node: NodeId, now: Time) -> Result<Step<E::Fault>, RuntimeError> {
        let tree = self.agent.tree().clone();
        let Some(behavior) = tree.node(node).behavior() else {
            return Err(RuntimeError::NotABehavior { node: node.0 });
        };
        if let Some(old) = self.executor.busy() {
            self.executor.abort(now).map_err(|e| self.device(e))?;
            tracing::warn!("{} started {node:?} while on {old:?}", self.agent.id());
        }
        Ok(match self.executor.start(node, behavior, now) {
            Ok(started) => Step::Started {
                node,
                at: now,
                started,
            },
            Err(refused) => {
                if let StartRefused::Other(reason) = &refused {
                    // It cannot start: leave it to the others.
                    self.agent.set_potential(node, 0.0);
                    self.agent.fail(node, reason, now);
                }
                Step::Refused {
                    node,
                    at: now,
                    refused,
                }
            }
        })
    }

    /// Phase 5: the executor's progress; a done behavior is finished in the agent, a failed
    /// one given up. A fault is left to the caller (its dialogue decides; it calls `fail`).
    pub fn progress(&mut self, now: Time) -> Result<Option<Step<E::Fault>>, RuntimeError> {
        let Some(end) = self.executor.poll(now).map_err(|e| self.device(e))? else {
            return Ok(None);
        };
        match &end {
            ExecEnd::Done(node) => self.agent.finish(*node, now),
            ExecEnd::Failed(node, reason) => self.agent.fail(*node, reason, now),
            ExecEnd::Fault(..) => {}
        }
        Ok(Some(Step::Ended { end, at: now }))
    }

    /// Phase 6: publish this agent's state when it changed or a heartbeat is due.
    pub fn publish(&mut self) -> Result<Option<crate::PeerMessage>, RuntimeError> {
        let Some(msg) = self.agent.take_outbox() else {
            return Ok(None);
        };
        self.transport.publish(&msg)?;
        Ok(Some(msg))
    }

    fn device(&self, e: HalError) -> RuntimeError {
        RuntimeError::Device {
            agent: self.agent.id().to_string(),
            source: e,
        }
    }
}

/// Waits a duration per behavior (drawn once per behavior from a range); a faster behavior
/// gets a higher activation potential, so the team gives each to whoever is quicker. A HOLD is
/// held until the agent releases it (its siblings are done), as an arm holds.
pub struct TimedExecutor {
    durations: Vec<(NodeId, Duration)>,
    /// The behavior in hand and when it ends (`None`: a HOLD, until released).
    current: Option<(NodeId, Option<Time>)>,
    /// Paused since then: the end moves on by the pause when it resumes.
    paused: Option<Time>,
}

impl TimedExecutor {
    /// Draw every behavior's duration from `range` (seconds) and set the agent's potentials.
    pub fn new(
        agent: &mut Agent,
        range: (f64, f64),
        rng: &mut Rng,
    ) -> Result<TimedExecutor, RuntimeError> {
        if !(range.0 >= 0.0 && range.1 >= range.0 && range.1.is_finite()) {
            return Err(RuntimeError::Config {
                what: format!(
                    "durations {}..{} must be non-negative and ordered",
                    range.0, range.1
                ),
            });
        }
        let tree: std::sync::Arc<FlatTree> = agent.tree().clone();
        let durations: Vec<(NodeId, Duration)> = tree
            .behaviors
            .iter()
            .map(|b| {
                let d = rng.range_f64(range.0, range.1);
                agent.set_potential(*b, 1.0 / d.max(0.05));
                (*b, Duration::from_secs_f64(d))
            })
            .collect();
        Ok(TimedExecutor::with_durations(durations))
    }

    /// Each behavior's duration given (a behavior not listed takes no time).
    pub fn with_durations(durations: Vec<(NodeId, Duration)>) -> TimedExecutor {
        TimedExecutor {
            durations,
            current: None,
            paused: None,
        }
    }

    fn duration(&self, node: NodeId) -> Duration {
        self.durations
            .iter()
            .find(|(n, _)| *n == node)
            .map(|(_, d)| *d)
            .unwrap_or_default()
    }
}

impl Executor for TimedExecutor {
    type Fault = String;

    fn start(
        &mut self,
        node: NodeId,
        behavior: &Behavior,
        now: Time,
    ) -> Result<Started, StartRefused<String>> {
        let until =
            (behavior.action != teamtree_tree::Action::Hold).then(|| now + self.duration(node));
        self.current = Some((node, until));
        self.paused = None;
        Ok(Started::default())
    }
    fn poll(&mut self, now: Time) -> Result<Option<ExecEnd<String>>, HalError> {
        match self.current {
            Some((node, Some(until))) if now >= until && self.paused.is_none() => {
                self.current = None;
                Ok(Some(ExecEnd::Done(node)))
            }
            _ => Ok(None),
        }
    }
    fn abort(&mut self, _now: Time) -> Result<Option<NodeId>, HalError> {
        self.paused = None;
        Ok(self.current.take().map(|(n, _)| n))
    }
    fn pause(&mut self, now: Time) -> Result<(), HalError> {
        if self.current.is_some() && self.paused.is_none() {
            self.paused = Some(now);
        }
        Ok(())
    }
    fn resume(&mut self, now: Time) -> Result<(), HalError> {
        if let (Some(since), Some((_, Some(until)))) = (self.paused.take(), self.current.as_mut()) {
            *until = *until + now.saturating_sub(since);
        }
        Ok(())
    }
    fn release(&mut self, node: NodeId, _now: Time) -> Result<(), HalError> {
        if self.current.is_some_and(|(n, _)| n == node) {
            self.current = None;
        }
        Ok(())
    }
    fn busy(&self) -> Option<NodeId> {
        self.current.map(|(n, _)| n)
    }
    fn wake_at(&self) -> Option<Time> {
        self.current
            .and_then(|(_, until)| until)
            .filter(|_| self.paused.is_none())
    }
}

/// The executor of a person's member (`teamtree agent --human`): a person is not run, they are
/// watched. A Human agent never claims, so nothing reaches `start`; should it, the refusal says
/// why.
#[derive(Debug, Clone, Copy, Default)]
pub struct Watched;

impl Executor for Watched {
    type Fault = String;

    fn start(
        &mut self,
        _node: NodeId,
        behavior: &Behavior,
        _now: Time,
    ) -> Result<Started, StartRefused<String>> {
        Err(StartRefused::Other(format!(
            "a person's member runs nothing: the {} is theirs to do",
            behavior.object
        )))
    }
    fn poll(&mut self, _now: Time) -> Result<Option<ExecEnd<String>>, HalError> {
        Ok(None)
    }
    fn abort(&mut self, _now: Time) -> Result<Option<NodeId>, HalError> {
        Ok(None)
    }
    fn busy(&self) -> Option<NodeId> {
        None
    }
}

/// Sees what a member's loop cannot decide by itself: a behavior's fault (the seed's dialogue
/// through the robot's speech), and anything to do on every pass (a retry pause that ends).
pub trait Supervisor<F> {
    /// A behavior ended with a fault; the supervisor decides (and calls `agent.fail`).
    fn fault(
        &mut self,
        agent: &mut Agent,
        node: NodeId,
        fault: &F,
        now: Time,
    ) -> Result<(), RuntimeError>;
    /// Once every pass, after the executor's progress.
    fn pass(&mut self, _agent: &mut Agent, _now: Time) -> Result<(), RuntimeError> {
        Ok(())
    }
    /// Whether the supervisor still has work (a dialogue waiting for an answer).
    fn busy(&self) -> bool {
        false
    }
}

/// A supervisor that gives a faulted behavior up (the team takes it over).
pub struct GiveUp;

impl<F: std::fmt::Debug> Supervisor<F> for GiveUp {
    fn fault(
        &mut self,
        agent: &mut Agent,
        node: NodeId,
        fault: &F,
        now: Time,
    ) -> Result<(), RuntimeError> {
        agent.fail(node, &format!("{fault:?}"), now);
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct MemberConfig {
    /// Update period (100 ms = 10 Hz).
    pub tick: Duration,
    /// After the whole task is done, keep publishing this long so peers hear the final state.
    pub linger: Duration,
    /// Give up after this long (`None`: never).
    pub max_time: Option<Duration>,
}

impl Default for MemberConfig {
    fn default() -> Self {
        MemberConfig {
            tick: Duration::from_millis(100),
            linger: Duration::from_secs(2),
            max_time: None,
        }
    }
}

/// One behavior this member ran.
#[derive(Debug, Clone, PartialEq)]
pub struct Executed {
    pub node: NodeId,
    pub start: Time,
    pub end: Time,
    /// false: aborted, failed or faulted before the end.
    pub finished: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct MemberReport {
    pub completed: bool,
    /// When this member learnt the whole task was done.
    pub done_at: Option<Time>,
    pub end: Time,
    pub executed: Vec<Executed>,
    pub messages_sent: u64,
    pub messages_received: u64,
    pub ticks: u64,
    /// An operator stopped it ([`Command::Stop`]).
    pub stopped: bool,
}

/// The whole loop of a member on its own (`teamtree agent`): pass after pass on `clock` until
/// the task is done (plus `linger`) or `max_time`. Every event is given to `out` as one line:
/// `<seconds> <agent> <event> <what>` (e.g. `1.200 robot1 started PLACE cup`). `world_done`
/// says, each pass, which behaviors the world shows done; `commands`, what an operator asked
/// since the last pass ([`Command`]).
#[allow(clippy::too_many_arguments)]
pub fn run_member<T: Transport, E: Executor>(
    m: &mut Member<T, E>,
    clock: &dyn Clock,
    cfg: &MemberConfig,
    hook: &mut dyn CollisionHook,
    supervisor: &mut dyn Supervisor<E::Fault>,
    world_done: &mut dyn FnMut() -> Vec<NodeId>,
    commands: &mut dyn FnMut() -> Vec<Command>,
    out: &mut dyn FnMut(&str),
) -> Result<MemberReport, RuntimeError> {
    if cfg.tick.is_zero() {
        return Err(RuntimeError::Config {
            what: "tick must be positive".into(),
        });
    }
    let tree = m.agent.tree().clone();
    let me = m.agent.id().clone();
    let mut executed: Vec<Executed> = Vec::new();
    let mut current: Option<(NodeId, Time)> = None;
    let mut done_at: Option<Time> = None;
    let mut ticks = 0u64;
    let start = clock.now();
    let mut next = start;
    let mut stopped = false;
    loop {
        let now = clock.now();
        m.receive(now)?;
        if obey(m, commands(), now, &mut |what| emit(out, &me, now, what))? {
            stopped = true;
            break;
        }
        m.observe(&world_done(), now);
        if let Some(Step::Ended { end, at }) = m.progress(now)? {
            close(
                &mut executed,
                &mut current,
                at,
                matches!(end, ExecEnd::Done(_)),
            );
            emit(out, &me, at, &describe_end(&tree, &end));
            if let Some(d) = m.executor.detail() {
                emit(out, &me, at, &d);
            }
            if let ExecEnd::Fault(node, f) = &end {
                supervisor.fault(&mut m.agent, *node, f, at)?;
            }
        }
        supervisor.pass(&mut m.agent, now)?;
        for step in m.decide(now, hook)? {
            match step {
                Step::Started { node, at, .. } => current = Some((node, at)),
                Step::Refused { node, at, refused } => {
                    emit(out, &me, at, &describe_refusal(&tree, node, &refused));
                    if let StartRefused::Fault(f) = &refused {
                        supervisor.fault(&mut m.agent, node, f, at)?;
                    }
                }
                Step::Aborted { at, .. } => close(&mut executed, &mut current, at, false),
                Step::Released { node, at } => {
                    close(&mut executed, &mut current, at, true);
                    emit(out, &me, at, &format!("released {}", tree.label(node)));
                }
                // The agent's events say it (Paused, Resumed).
                Step::Ended { .. } | Step::Paused { .. } | Step::Resumed { .. } => {}
            }
        }
        for (t, e) in m.agent.take_events() {
            emit(out, &me, t, &describe(&tree, &e));
        }
        m.publish()?;
        ticks += 1;
        let settled = m.executor.busy().is_none() && !supervisor.busy();
        if m.agent.task_done() && settled && done_at.is_none() {
            done_at = Some(now);
            emit(out, &me, now, "task done");
        }
        if done_at.is_some_and(|d| now.saturating_sub(d) >= cfg.linger) {
            break;
        }
        if cfg
            .max_time
            .is_some_and(|mt| now.saturating_sub(start) >= mt)
        {
            emit(out, &me, now, "giving up: max time reached");
            break;
        }
        next = wait_for_next_pass(clock, next, cfg.tick, m.executor.wake_at())?;
    }
    if let Some((node, since)) = current {
        executed.push(Executed {
            node,
            start: since,
            end: clock.now(),
            finished: false,
        });
    }
    if matches!(m.agent.status(), Status::Working { .. }) {
        tracing::warn!("{me} stopped while working");
    }
    Ok(MemberReport {
        completed: done_at.is_some(),
        done_at,
        end: clock.now(),
        executed,
        messages_sent: m.agent.messages_sent(),
        messages_received: m.received,
        ticks,
        stopped,
    })
}

/// Carries out an operator's commands; whether one said stop.
fn obey<T: Transport, E: Executor>(
    m: &mut Member<T, E>,
    commands: Vec<Command>,
    now: Time,
    out: &mut dyn FnMut(&str),
) -> Result<bool, RuntimeError> {
    for c in commands {
        match c {
            Command::Pause if !m.held() => {
                m.hold(now)?;
                out("paused by the operator: holding still, taking nothing new");
            }
            Command::Resume if m.held() => {
                m.go_on(now)?;
                out("resumed by the operator");
            }
            Command::Stop => {
                m.hold(now)?;
                out("stopped by the operator: holding where it is");
                return Ok(true);
            }
            Command::Pause | Command::Resume => {}
        }
    }
    Ok(false)
}

fn close(executed: &mut Vec<Executed>, current: &mut Option<(NodeId, Time)>, at: Time, ok: bool) {
    if let Some((node, since)) = current.take() {
        executed.push(Executed {
            node,
            start: since,
            end: at,
            finished: ok,
        });
    }
}

/// Sleep to the next tick, or to the executor's wake-up if that is sooner. An early wake gets
/// its own pass and keeps the tick grid; a loop that fell behind by more than a tick starts a
/// new grid instead of bursting. Returns the grid point of the next tick.
fn wait_for_next_pass(
    clock: &dyn Clock,
    next: Time,
    tick: Duration,
    wake_at: Option<Time>,
) -> Result<Time, RuntimeError> {
    let next_tick = next + tick;
    let wake = wake_at.map_or(next_tick, |w| w.min(next_tick));
    clock.sleep_until(wake).map_err(|e| RuntimeError::Config {
        what: format!("clock: {e}"),
    })?;
    if wake < next_tick {
        return Ok(next);
    }
    let now = clock.now();
    Ok(if now > next_tick + tick {
        now
    } else {
        next_tick
    })
}

fn emit(out: &mut dyn FnMut(&str), me: &crate::AgentId, t: Time, what: &str) {
    out(&format!("{:.3} {me} {what}", t.as_secs_f64()));
}

fn describe_end<F: std::fmt::Debug>(tree: &FlatTree, e: &ExecEnd<F>) -> String {
    match e {
        ExecEnd::Done(n) => format!("done {}", tree.label(*n)),
        ExecEnd::Fault(n, f) => format!("fault on {}: {f:?}", tree.label(*n)),
        ExecEnd::Failed(n, why) => format!("failed {} ({why})", tree.label(*n)),
    }
}

fn describe_refusal<F: std::fmt::Debug>(tree: &FlatTree, n: NodeId, r: &StartRefused<F>) -> String {
    match r {
        StartRefused::Fault(f) => format!("cannot start {}: {f:?}", tree.label(n)),
        StartRefused::Other(why) => format!("cannot start {} ({why})", tree.label(n)),
    }
}

/// Vote weights (two per vote, three for the primary) as votes: "2", "1.5".
pub fn votes_text(weight: u32) -> String {
    if weight % 2 == 0 {
        (weight / 2).to_string()
    } else {
        format!("{}.5", weight / 2)
    }
}

/// One line for an agent event.
pub fn describe(tree: &FlatTree, e: &AgentEvent) -> String {
    let l = |n: &NodeId| tree.label(*n);
    match e {
        AgentEvent::Claimed { node, potential } => {
            format!("claimed {} (potential {potential:.3})", l(node))
        }
        AgentEvent::Withdrew { node, reason } => format!("withdrew {} ({reason})", l(node)),
        AgentEvent::Started { node } => format!("started {}", l(node)),
        AgentEvent::Finished { node } => format!("finished {}", l(node)),
        AgentEvent::Failed { node, reason } => format!("failed {} ({reason})", l(node)),
        AgentEvent::Aborted { node, reason } => format!("aborted {} ({reason})", l(node)),
        AgentEvent::Collision {
            collision,
            resolution,
        } => {
            format!(
                "collision with {} on {} ({resolution:?}; found at {:.3})",
                collision.human,
                l(&collision.human_node),
                collision.at.as_secs_f64()
            )
        }
        AgentEvent::PeerExpired { peer } => format!("peer {peer} expired"),
        AgentEvent::PeerReturned { peer } => format!("peer {peer} returned"),
        AgentEvent::PeerPlan { peer, plan } => {
            let steps: Vec<String> = plan
                .iter()
                .map(|(n, s)| format!("{} {s:.1} s", l(n)))
                .collect();
            format!("peer {peer} expects to take: {}", steps.join(", "))
        }
        AgentEvent::Refused { from, reason } => format!("refused {from} ({reason})"),
        AgentEvent::Fenced {
            node,
            votes,
            needed,
        } => {
            let (v, n) = (votes_text(*votes), votes_text(*needed));
            match node {
                Some(x) => format!(
                    "fenced: stopped {} ({v} of the {n} votes a majority needs)",
                    l(x)
                ),
                None => format!("fenced: {v} of the {n} votes a majority needs, starts nothing"),
            }
        }
        AgentEvent::Unfenced => "a majority grants again".to_string(),
        AgentEvent::Paused { node, with } => {
            format!("holds still on {} while {with} is asked", l(node))
        }
        AgentEvent::Resumed { node } => format!("goes on with {}", l(node)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AgentConfig, AgentId, InProcNetwork, LinkConfig, RobotYields};
    use std::collections::BTreeSet;
    use std::sync::Arc;
    use teamtree_tree::FlatTree;

    /// A clock for threads in lock-step: time moves to the earliest wake-up only once every
    /// registered participant is waiting, so no agent ever misses a tick.
    struct StepClock {
        state: std::sync::Mutex<(Time, usize, Vec<Time>)>,
        cv: std::sync::Condvar,
    }

    impl StepClock {
        fn new(participants: usize) -> StepClock {
            StepClock {
                state: std::sync::Mutex::new((Time::ZERO, participants, Vec::new())),
                cv: std::sync::Condvar::new(),
            }
        }
        fn leave(&self) {
            let mut g = self.state.lock().unwrap_or_else(|p| p.into_inner());
            g.1 -= 1;
            Self::maybe_advance(&mut g);
            self.cv.notify_all();
        }
        fn maybe_advance(g: &mut (Time, usize, Vec<Time>)) {
            if g.1 > 0 && g.2.len() >= g.1 {
                if let Some(t) = g.2.iter().min().copied() {
                    g.0 = g.0.max(t);
                }
            }
        }
    }

    impl Clock for StepClock {
        fn now(&self) -> Time {
            self.state.lock().unwrap_or_else(|p| p.into_inner()).0
        }
        fn sleep_until(&self, t: Time) -> Result<(), HalError> {
            let mut g = self.state.lock().unwrap_or_else(|p| p.into_inner());
            if g.0 >= t {
                return Ok(());
            }
            g.2.push(t);
            Self::maybe_advance(&mut g);
            self.cv.notify_all();
            while g.0 < t {
                g = self.cv.wait(g).unwrap_or_else(|p| p.into_inner());
            }
            if let Some(i) = g.2.iter().position(|x| *x == t) {
                g.2.swap_remove(i);
            }
            Ok(())
        }
    }

    /// A timed executor that takes 3 s for every behavior of `tree`.
    fn three_s_each(tree: &FlatTree) -> TimedExecutor {
        TimedExecutor::with_durations(
            tree.behaviors
                .iter()
                .map(|b| (*b, Duration::from_secs(3)))
                .collect(),
        )
    }

    /// The person's answer comes at `answer_at`: until then the dialogue is pending.
    struct AnswersAt {
        answer_at: Time,
        asked: usize,
    }

    impl CollisionHook for AnswersAt {
        fn on_collision(&mut self, c: &crate::Collision) -> crate::CollisionResolution {
            self.asked += 1;
            if c.at < self.answer_at {
                crate::CollisionResolution::Pending
            } else {
                crate::CollisionResolution::RobotContinues
            }
        }
    }

    /// A robot that meets a person on its behavior holds still while the dialogue waits for
    /// the answer, and the behavior's end moves on by the time it held.
    #[test]
    fn a_pending_dialogue_pauses_the_behavior_until_the_answer() {
        let node = teamtree_tree::load("((PLACE cup)THEN(PLACE tea))", "<test>").expect("tree");
        let tree = Arc::new(FlatTree::new(&node));
        let cup = tree.find_object("cup").expect("cup");
        let clock = Arc::new(teamtree_hal::SimClock::new());
        let net = InProcNetwork::new(LinkConfig::default(), 3, clock.clone());
        let team: BTreeSet<AgentId> = [AgentId::new("robot"), AgentId::new("anna")].into();
        let config = |mut cfg: AgentConfig| {
            cfg.team = Some(team.clone());
            cfg
        };
        let robot = Agent::new(config(AgentConfig::robot("robot")), tree.clone());
        let mut robot = Member::new(
            robot,
            net.endpoint(&AgentId::new("robot")),
            three_s_each(&tree),
        );
        let person = Agent::new(config(AgentConfig::human("anna")), tree.clone());
        let mut person = Member::new(person, net.endpoint(&AgentId::new("anna")), Watched);
        let mut hook = AnswersAt {
            answer_at: Time::from_secs_f64(4.0),
            asked: 0,
        };
        let (mut started, mut paused, mut resumed, mut done) = (None, None, None, None);
        let mut t = Time::ZERO;
        while t < Time::from_secs_f64(20.0) && done.is_none() {
            clock.set(t);
            robot.receive(t).expect("receive");
            person.receive(t).expect("receive");
            // The person reaches for the cup a moment after the robot started on it.
            if started.is_some_and(|s: Time| t >= s + Duration::from_millis(500))
                && person.agent.status() == Status::Idle
                && paused.is_none()
            {
                person.agent.start_observed(cup, t);
            }
            for step in robot.decide(t, &mut hook).expect("decide") {
                match step {
                    Step::Started { node, at, .. } if node == cup => started = Some(at),
                    Step::Paused { node, at } if node == cup => paused = Some(at),
                    Step::Resumed { node, at } if node == cup => {
                        resumed = Some(at);
                        person.agent.stop_observed(t, "the robot takes it");
                    }
                    _ => {}
                }
            }
            person.decide(t, &mut RobotYields).expect("person");
            if let Some(Step::Ended { end, at }) = robot.progress(t).expect("progress") {
                if end == ExecEnd::Done(cup) {
                    done = Some(at);
                }
            }
            robot.publish().expect("publish");
            person.publish().expect("publish");
            t = t + Duration::from_millis(100);
        }
        let (started, paused, resumed, done) = (
            started.expect("the robot started on the cup"),
            paused.expect("the robot held still while the person was asked"),
            resumed.expect("the robot went on after the answer"),
            done.expect("the cup was done"),
        );
        assert!(hook.asked > 1, "the dialogue was asked again while pending");
        assert!(
            paused < resumed && resumed >= hook.answer_at,
            "paused {paused}, resumed {resumed}"
        );
        let held = resumed.saturating_sub(paused);
        let took = done.saturating_sub(started);
        assert!(
            took >= Duration::from_secs(3) + held
                && took <= Duration::from_secs(3) + held + Duration::from_millis(200),
            "the cup took {took:?}: 3 s of work and {held:?} held"
        );
    }

    /// One robot alone on `tree` (3 s per behavior) with an operator's `script` of commands
    /// (given at the first pass at or after their time): its report and its lines.
    fn operated(tree: &str, script: Vec<(f64, Command)>) -> (MemberReport, Vec<String>) {
        let node = teamtree_tree::load(tree, "<test>").expect("tree");
        let tree = Arc::new(FlatTree::new(&node));
        let clock = Arc::new(StepClock::new(1));
        let net = InProcNetwork::new(LinkConfig::default(), 5, clock.clone());
        let mut cfg = AgentConfig::robot("robot");
        cfg.team = Some([AgentId::new("robot")].into());
        let agent = Agent::new(cfg, tree.clone());
        let mut member = Member::new(
            agent,
            net.endpoint(&AgentId::new("robot")),
            three_s_each(&tree),
        );
        let rc = MemberConfig {
            max_time: Some(Duration::from_secs(60)),
            ..MemberConfig::default()
        };
        let mut script = std::collections::VecDeque::from(script);
        let mut lines = Vec::new();
        let c = clock.clone();
        let mut commands = move || {
            let now = c.now().as_secs_f64();
            let mut due = Vec::new();
            while script.front().is_some_and(|(t, _)| *t <= now) {
                due.extend(script.pop_front().map(|(_, cmd)| cmd));
            }
            due
        };
        let r = run_member(
            &mut member,
            clock.as_ref(),
            &rc,
            &mut RobotYields,
            &mut GiveUp,
            &mut Vec::new,
            &mut commands,
            &mut |l| lines.push(l.to_string()),
        )
        .expect("run");
        (r, lines)
    }

    fn time_of(lines: &[String], what: &str) -> f64 {
        let line = lines
            .iter()
            .find(|l| l.contains(what))
            .unwrap_or_else(|| panic!("no '{what}' in {lines:?}"));
        line.split(' ')
            .next()
            .and_then(|t| t.parse().ok())
            .expect("time")
    }

    /// An operator's pause holds the behavior in hand (its end moves on by the pause) and
    /// nothing new starts until the resume.
    #[test]
    fn an_operators_pause_holds_the_work_in_hand_and_starts_nothing_new() {
        let (r, lines) = operated(
            "((PLACE cup)THEN(PLACE tea))",
            vec![(1.0, Command::Pause), (6.0, Command::Resume)],
        );
        assert!(r.completed && !r.stopped, "{lines:?}");
        let (paused, resumed) = (time_of(&lines, "paused by"), time_of(&lines, "resumed by"));
        let (started, done) = (
            time_of(&lines, "started PLACE cup"),
            time_of(&lines, "done PLACE cup"),
        );
        let tea = time_of(&lines, "started PLACE tea");
        assert!(started < paused && resumed >= 6.0, "{lines:?}");
        let held = resumed - paused;
        assert!(
            (done - started - 3.0 - held).abs() < 0.2,
            "the cup took {} s: 3 s of work and {held} s held ({lines:?})",
            done - started
        );
        assert!(tea >= resumed, "the tea started while paused: {lines:?}");
    }

    /// A stop leaves the loop at once with the task not completed.
    #[test]
    fn an_operators_stop_ends_the_member_with_the_task_not_done() {
        let (r, lines) = operated("((PLACE cup)THEN(PLACE tea))", vec![(1.0, Command::Stop)]);
        assert!(r.stopped && !r.completed, "{lines:?}");
        assert!(time_of(&lines, "stopped by the operator") >= 1.0);
        assert!(
            !lines.iter().any(|l| l.contains("done PLACE cup")),
            "{lines:?}"
        );
        assert!(r.end < Time::from_secs_f64(2.0), "ran on to {:?}", r.end);
    }

    #[test]
    fn three_agents_over_inproc_finish_each_behavior_once() {
        let node = teamtree_tree::load(
            "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)AND(PLACE milk)))",
            "<test>",
        )
        .expect("tree");
        let tree = Arc::new(FlatTree::new(&node));
        let names = ["r1", "r2", "r3"];
        let clock = Arc::new(StepClock::new(names.len()));
        let net = InProcNetwork::new(LinkConfig::default(), 7, clock.clone());
        let team: BTreeSet<AgentId> = names.iter().map(|n| AgentId::new(n)).collect();
        let mut handles = Vec::new();
        for name in names {
            let transport = net.endpoint(&AgentId::new(name));
            let mut cfg = AgentConfig::robot(name);
            cfg.team = Some(team.clone());
            let mut agent = Agent::new(cfg, tree.clone());
            let clock = clock.clone();
            handles.push(std::thread::spawn(move || {
                let rc = MemberConfig {
                    max_time: Some(Duration::from_secs(120)),
                    ..MemberConfig::default()
                };
                let mut rng = Rng::new(7).fork(name);
                let exec = TimedExecutor::new(&mut agent, (1.0, 3.0), &mut rng).expect("durations");
                let mut member = Member::new(agent, transport, exec);
                let mut lines = Vec::new();
                let r = run_member(
                    &mut member,
                    clock.as_ref(),
                    &rc,
                    &mut RobotYields,
                    &mut GiveUp,
                    &mut Vec::new,
                    &mut Vec::new,
                    &mut |l| lines.push(l.to_string()),
                );
                clock.leave();
                (r, lines)
            }));
        }
        let mut all = Vec::new();
        for h in handles {
            let (r, lines) = h.join().expect("agent thread");
            let r = r.expect("run");
            assert!(r.completed, "not completed: {lines:?}");
            assert!(lines.iter().any(|l| l.ends_with("task done")), "{lines:?}");
            all.extend(
                r.executed
                    .into_iter()
                    .filter(|e| e.finished)
                    .map(|e| e.node),
            );
        }
        all.sort();
        let mut dedup = all.clone();
        dedup.dedup();
        assert_eq!(all, dedup, "a behavior was finished twice");
        assert_eq!(
            all.len(),
            tree.behaviors.len(),
            "every behavior finished once"
        );
    }
}

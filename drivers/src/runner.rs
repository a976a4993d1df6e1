//! One agent as its own process: the runtime's [`Agent`] on a real clock, peer state over any
//! [`Transport`], behaviors "executed" by waiting a random duration (no robot yet).

use std::time::Duration;

use teamtree_hal::{Clock, Time};
use teamtree_runtime::{Agent, AgentEvent, Decision, Rng, RobotYields, Status, Transport};
use teamtree_tree::NodeId;

use crate::DriverError;

#[derive(Debug, Clone, PartialEq)]
pub struct RunnerConfig {
    /// Update period (100 ms = 10 Hz).
    pub tick: Duration,
    /// Behavior durations are drawn uniformly from this range, seconds, per behavior.
    pub durations: (f64, f64),
    pub seed: u64,
    /// After the whole task is done, keep publishing this long so peers hear the final state.
    pub linger: Duration,
    /// Give up after this long (`None`: never).
    pub max_time: Option<Duration>,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        RunnerConfig {
            tick: Duration::from_millis(100),
            durations: (1.0, 3.0),
            seed: 1,
            linger: Duration::from_secs(2),
            max_time: None,
        }
    }
}

/// One behavior this agent ran.
#[derive(Debug, Clone, PartialEq)]
pub struct Executed {
    pub node: NodeId,
    pub start: Time,
    pub end: Time,
    /// false: aborted before the end.
    pub finished: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    pub completed: bool,
    /// When this agent learnt the whole task was done.
    pub done_at: Option<Time>,
    pub end: Time,
    pub executed: Vec<Executed>,
    pub messages_sent: u64,
    pub messages_received: u64,
    pub ticks: u64,
}

/// Run `agent` until the task is done (plus `linger`) or `max_time`. Every event is given to
/// `out` as one line: `<seconds> <agent> <event> <what>` (e.g. `1.200 robot1 started PLACE cup`).
pub fn run_agent(
    agent: &mut Agent,
    transport: &mut dyn Transport,
    clock: &dyn Clock,
    cfg: &RunnerConfig,
    out: &mut dyn FnMut(&str),
) -> Result<RunReport, DriverError> {
    if !(cfg.durations.0 >= 0.0 && cfg.durations.1 >= cfg.durations.0) {
        return Err(DriverError::Config {
            what: format!(
                "durations {}..{} must be non-negative and ordered",
                cfg.durations.0, cfg.durations.1
            ),
        });
    }
    if cfg.tick.is_zero() {
        return Err(DriverError::Config {
            what: "tick must be positive".into(),
        });
    }
    let tree = agent.tree().clone();
    let me = agent.id().clone();
    let mut rng = Rng::new(cfg.seed).fork(me.as_str());
    // Draw every behavior's duration up front; faster means higher potential, so the team
    // gives each behavior to whoever is quicker at it.
    let durations: Vec<f64> = tree
        .behaviors
        .iter()
        .map(|_| rng.range_f64(cfg.durations.0, cfg.durations.1))
        .collect();
    for (b, d) in tree.behaviors.iter().zip(&durations) {
        agent.set_potential(*b, 1.0 / d.max(0.05));
    }
    let duration_of = |node: NodeId| -> Duration {
        let i = tree.behaviors.iter().position(|b| *b == node).unwrap_or(0);
        Duration::from_secs_f64(durations.get(i).copied().unwrap_or(cfg.durations.0))
    };
    let mut hook = RobotYields;
    let mut current: Option<(NodeId, Time, Time)> = None;
    let mut executed = Vec::new();
    let mut done_at: Option<Time> = None;
    let mut received = 0u64;
    let mut ticks = 0u64;
    let start = clock.now();
    let mut next = start;
    loop {
        let now = clock.now();
        for m in transport.drain()? {
            received += 1;
            agent.receive(m, now);
        }
        if let Some((node, since, until)) = current {
            if now >= until {
                agent.finish(node, now);
                executed.push(Executed {
                    node,
                    start: since,
                    end: now,
                    finished: true,
                });
                current = None;
            }
        }
        for d in agent.tick(now, &mut hook) {
            match d {
                Decision::Start(node) => {
                    if let Some((old, since, _)) = current.take() {
                        executed.push(Executed {
                            node: old,
                            start: since,
                            end: now,
                            finished: false,
                        });
                    }
                    current = Some((node, now, now + duration_of(node)));
                }
                Decision::Abort(node) => {
                    if let Some((n, since, _)) = current.filter(|(n, _, _)| *n == node) {
                        executed.push(Executed {
                            node: n,
                            start: since,
                            end: now,
                            finished: false,
                        });
                        current = None;
                    }
                }
                Decision::Release(_) => {}
            }
        }
        for (t, e) in agent.take_events() {
            emit(out, &me, t, &describe(&tree, &e));
        }
        if let Some(m) = agent.take_outbox() {
            transport.publish(&m)?;
        }
        ticks += 1;
        if agent.task_done() && done_at.is_none() {
            done_at = Some(now);
            emit(out, &me, now, "task done");
        }
        if done_at.is_some_and(|d| now.saturating_sub(d) >= cfg.linger) {
            break;
        }
        if cfg.max_time.is_some_and(|m| now.saturating_sub(start) >= m) {
            emit(out, &me, now, "giving up: max time reached");
            break;
        }
        // Wake at the next tick or when the current behavior ends, whichever is first.
        // An early wake for a behavior's end gets its own pass and keeps the tick grid; a loop
        // that fell behind by more than a tick starts a new grid instead of bursting.
        let next_tick = next + cfg.tick;
        let wake = current
            .map(|(_, _, until)| until.min(next_tick))
            .unwrap_or(next_tick);
        clock.sleep_until(wake).map_err(|e| DriverError::Config {
            what: format!("clock: {e}"),
        })?;
        if wake >= next_tick {
            let now = clock.now();
            next = if now > next_tick + cfg.tick {
                now
            } else {
                next_tick
            };
        }
    }
    if let Some((node, since, _)) = current {
        executed.push(Executed {
            node,
            start: since,
            end: clock.now(),
            finished: false,
        });
    }
    if matches!(agent.status(), Status::Working { .. }) {
        tracing::warn!("{me} stopped while working");
    }
    Ok(RunReport {
        completed: done_at.is_some(),
        done_at,
        end: clock.now(),
        executed,
        messages_sent: agent.messages_sent(),
        messages_received: received,
        ticks,
    })
}

fn emit(out: &mut dyn FnMut(&str), me: &teamtree_runtime::AgentId, t: Time, what: &str) {
    out(&format!("{:.3} {me} {what}", t.as_secs_f64()));
}

fn describe(tree: &teamtree_tree::FlatTree, e: &AgentEvent) -> String {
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
                "collision with {} on {} ({resolution:?})",
                collision.human,
                l(&collision.human_node)
            )
        }
        AgentEvent::PeerExpired { peer } => format!("peer {peer} expired"),
        AgentEvent::PeerReturned { peer } => format!("peer {peer} returned"),
        AgentEvent::Refused { from, reason } => format!("refused {from} ({reason})"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;
    use std::sync::Arc;
    use teamtree_runtime::{AgentConfig, AgentId, InProcNetwork, LinkConfig};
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
        fn sleep_until(&self, t: Time) -> Result<(), teamtree_hal::HalError> {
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
            let mut transport = net.endpoint(&AgentId::new(name));
            let mut cfg = AgentConfig::robot(name);
            cfg.team = Some(team.clone());
            let mut agent = Agent::new(cfg, tree.clone());
            let clock = clock.clone();
            handles.push(std::thread::spawn(move || {
                let rc = RunnerConfig {
                    max_time: Some(Duration::from_secs(120)),
                    ..RunnerConfig::default()
                };
                let mut lines = Vec::new();
                let r = run_agent(&mut agent, &mut transport, clock.as_ref(), &rc, &mut |l| {
                    lines.push(l.to_string())
                });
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

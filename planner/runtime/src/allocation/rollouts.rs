//! The rollouts of one decision: the team's start (who is free when, what is under way), and
//! the decisions of the robots deciding now, in turn.
//!
//! Robots that are idle at the same moment decide at the same moment, and each used to roll
//! the others out as list-scheduled teammates who would only take what finishes earliest. Two
//! arms then each took a step at t = 0, each expecting the other to stay idle (clear_table_pair:
//! both plates taken, 11.1 s where one arm's plate alone gives 9.7 s). Now they decide in turn,
//! by id, as a leader and followers (a Stackelberg game): each robot replays the choices of
//! the robots before it (it was told their plans and sees the same people), and weighs each
//! of its own options with each robot after it answering in turn with that robot's best
//! option (which rolls the robots after *it* out as before). Every robot replays the same
//! sequence, so they agree without a message; where what they know differs, the claim
//! protocol still settles any overlap, and a robot replayed as taking a step that it does not
//! take within `LEADER_WAIT` is not replayed until it is seen working (a peer that cannot do
//! what this robot believes it can would otherwise be left the step for ever).

use std::collections::BTreeSet;

use teamtree_hal::Time;
use teamtree_tree::NodeId;

use super::{Allocation, Choice, Now, STUCK_WAITS, TIE_FRACTION, TIE_SECONDS};
use crate::message::AgentId;
use crate::schedule::{greedy_choosing, Problem, WorkerStart};

/// A robot's step in a rollout: `Some(node)` it takes now, `None` it leaves for now.
type Commit = (usize, Option<NodeId>);

/// What one robot decides in a rollout.
enum Decided {
    Take(NodeId),
    Leave,
    /// There is nothing it can plan.
    Nothing,
}

impl Decided {
    fn taken(&self) -> Option<NodeId> {
        match self {
            Decided::Take(n) => Some(*n),
            _ => None,
        }
    }
}

/// One decision's view of the team. Workers: 0 is this robot, then the live teammates in order.
pub(super) struct Rollouts<'a> {
    a: &'a Allocation,
    t: &'a Now<'a>,
    workers: Vec<WorkerStart>,
    under_way: Vec<(NodeId, usize, f64)>,
    /// The steps the rollouts schedule (the horizon, and what is eligible or under way).
    inside: BTreeSet<NodeId>,
}

impl<'a> Rollouts<'a> {
    pub(super) fn new(a: &'a Allocation, t: &'a Now<'a>, now: Time) -> Rollouts<'a> {
        let mut workers = vec![WorkerStart::NOW];
        let mut under_way = Vec::new();
        for (i, m) in t.mates.iter().enumerate() {
            let start = match m.on {
                Some(n) => {
                    let (start, left) = a.busy_start(m.id, m.human, n, now);
                    under_way.push((n, i + 1, left));
                    start
                }
                None if !m.human => WorkerStart {
                    free_at: a.cfg.replan.as_secs_f64(),
                    ..WorkerStart::NOW
                },
                None => a.idle_person_start(m.id, now),
            };
            workers.push(start);
        }
        let mut inside: BTreeSet<NodeId> = t
            .tree
            .behaviors
            .iter()
            .copied()
            .filter(|b| !(t.done)(*b))
            .take(a.cfg.horizon.max(1))
            .collect();
        inside.extend(t.candidates.iter().copied());
        inside.extend(under_way.iter().map(|(n, _, _)| *n));
        Rollouts {
            a,
            t,
            workers,
            under_way,
            inside,
        }
    }

    /// This robot's choice (`None`: the seed's rule), and what it replayed the robots before
    /// it as taking.
    pub(super) fn choose(&self, now: Time) -> (Option<Choice>, Vec<(AgentId, NodeId)>) {
        let mut deciders: Vec<(&AgentId, usize)> = vec![(self.t.me, 0)];
        deciders.extend(
            self.t
                .mates
                .iter()
                .enumerate()
                .filter(|(_, m)| !m.human && m.on.is_none() && !self.a.unheeded.contains(m.id))
                .map(|(i, m)| (m.id, i + 1)),
        );
        deciders.sort();
        let order: Vec<usize> = deciders.iter().map(|(_, w)| *w).collect();
        let mut commits = Vec::new();
        let mut replayed = Vec::new();
        for (k, &w) in order.iter().enumerate() {
            let decided = self.decide(w, &commits, &order[k + 1..]);
            if w == 0 {
                let choice = match decided {
                    Decided::Take(n) => Some(Choice::Take(n)),
                    Decided::Leave => Some(Choice::Leave),
                    Decided::Nothing => self.stuck(now),
                };
                return (choice, replayed);
            }
            if let Some(n) = decided.taken() {
                replayed.push((self.t.mates[w - 1].id.clone(), n));
            }
            commits.push((w, decided.taken()));
        }
        (None, replayed)
    }

    /// Nothing this robot can plan: leave it to the team, and go the seed's way (try, and let
    /// the executor's Unreachable fault ask for help) once it has waited the bounded wait with
    /// nobody in the team able to do it, or four times that (another robot, assumed able, may
    /// not be).
    fn stuck(&self, now: Time) -> Option<Choice> {
        let a = self.a;
        let stuck = if self.makespan(&[(0, None)], 0).is_none() {
            a.cfg.person_wait
        } else {
            a.cfg.person_wait * STUCK_WAITS
        };
        let waited = self.t.candidates.iter().any(|c| {
            a.free_since
                .get(c)
                .is_some_and(|since| now.saturating_sub(*since) >= stuck)
        });
        (!waited).then_some(Choice::Leave)
    }

    /// Robot `w`'s decision after `commits` (the robots before it), with `followers` answering
    /// each of its options in turn. For each of its best few eligible steps, "take it now", and
    /// "leave everything for now"; the earliest expected end wins, a tie going to taking, and
    /// among ties the best potential.
    fn decide(&self, w: usize, commits: &[Commit], followers: &[usize]) -> Decided {
        let value = |o: Option<NodeId>| -> Option<(f64, Option<NodeId>)> {
            let mut c = commits.to_vec();
            c.push((w, o));
            for &f in followers {
                let answer = self.decide(f, &c, &[]).taken();
                c.push((f, answer));
            }
            self.makespan(&c, w)
        };
        let leave = value(None);
        let taken: BTreeSet<NodeId> = commits.iter().filter_map(|(_, n)| *n).collect();
        let can = |n: &NodeId| !taken.contains(n) && self.robot_duration(w, *n).is_some();
        // The best few by potential, and the step the "leave" rollout itself gives this robot
        // first (taking it now is leaving without the wait; without it a robot whose best
        // step lies below the few would leave for ever).
        let mut weighed: Vec<NodeId> = self
            .t
            .candidates
            .iter()
            .filter(|n| can(n))
            .take(self.a.cfg.candidates.max(1))
            .copied()
            .collect();
        if let Some((_, Some(first))) = leave {
            if self.t.candidates.contains(&first) && can(&first) && !weighed.contains(&first) {
                weighed.push(first);
            }
        }
        let options: Vec<(f64, NodeId)> = weighed
            .iter()
            .filter_map(|&c| Some((value(Some(c))?.0, c)))
            .collect();
        let Some(shortest) = options.iter().map(|o| o.0).reduce(f64::min) else {
            return Decided::Nothing;
        };
        if leave.is_some_and(|(l, _)| shortest > l) {
            return Decided::Leave;
        }
        // Among the options the rollouts cannot tell apart, the seed's choice (candidates come
        // best potential first): robots then spread over the work as the seed's rule spreads
        // them, instead of all weighing their way to the same step.
        let tie = (shortest * TIE_FRACTION).max(TIE_SECONDS);
        options
            .iter()
            .find(|(m, _)| *m <= shortest + tie)
            .map_or(Decided::Leave, |(_, c)| Decided::Take(*c))
    }

    /// A robot's seconds for `n`: this robot's plan, or what a peer is assumed to take.
    fn robot_duration(&self, w: usize, n: NodeId) -> Option<f64> {
        if w == 0 {
            self.a.own_duration(n)
        } else {
            self.a.peer_duration(self.t.mates[w - 1].id, n)
        }
    }

    /// The rollout's makespan with `commits` (robots taking a step now, or leaving for now),
    /// and the first step it gives `of`.
    fn makespan(&self, commits: &[Commit], of: usize) -> Option<(f64, Option<NodeId>)> {
        let (a, t) = (self.a, self.t);
        let mut ws = self.workers.clone();
        let mut uw = self.under_way.clone();
        let mut end: f64 = 0.0;
        for &(w, o) in commits {
            ws[w] = match o {
                Some(n) => {
                    let d = self.robot_duration(w, n)?;
                    uw.push((n, w, d));
                    end = end.max(d);
                    WorkerStart {
                        free_at: d,
                        after: Some(n),
                        home_after: None,
                    }
                }
                None => WorkerStart {
                    free_at: a.cfg.replan.as_secs_f64(),
                    ..WorkerStart::NOW
                },
            };
        }
        let humans: Vec<Option<&AgentId>> = std::iter::once(None)
            .chain(t.mates.iter().map(|m| m.human.then_some(m.id)))
            .collect();
        let durations = |w: usize, n: NodeId, after: Option<NodeId>| -> Option<f64> {
            match humans[w] {
                // Not a step this person passed on or this robot kept for itself, nor one
                // for a requester who has not joined in.
                Some(id) => a.leaves_to(id, n).then(|| a.person_step(id, n, after)),
                None => self.robot_duration(w, n),
            }
        };
        // People choose for themselves: the nearest of what they may start.
        let prefer = |w: usize, n: NodeId, after: Option<NodeId>| -> Option<f64> {
            let model = a.cfg.models.get(humans[w]?)?;
            model.reach.get(&(n, after)).copied()
        };
        let done = |n: NodeId| (t.done)(n) || !self.inside.contains(&n);
        let p = Problem {
            tree: t.tree,
            done: &done,
            choice: t.choice,
            workers: ws,
            under_way: uw,
            durations: &durations,
        };
        let s = greedy_choosing(&p, &prefer).ok()?;
        let first = s.slots.iter().find(|x| x.worker == of).map(|x| x.node);
        Some((s.makespan.max(end), first))
    }
}

//! Time-aware allocation: which eligible behavior a robot claims, or whether it leaves them
//! to its teammates for now.
//!
//! The seed's rule (chapter 4) is "the behavior with the highest activation potential that the
//! constraints allow and nobody is on". It knows nothing of time, so a robot that needs 7 s
//! for a step a free person does in 2 s takes it at once and the whole team waits behind it.
//! This rule keeps the seed's activation spreading as the source of what is *eligible*, and
//! only changes which of those a robot *claims*, and when:
//!
//! 1. **What a robot knows.** Its own duration per behavior (its planned trajectory plus the
//!    gripper's waits, [`crate::Agent::set_duration`]); each person's duration, estimated
//!    online from the reaches it has seen (seen Started to seen done, a mean with the prior
//!    weighed as [`AllocationConfig::prior_weight`] behaviors); what everyone is on now and
//!    since when. Other robots take what they tell of their plans in their messages
//!    ([`crate::PeerMessage::plan`], twice a lease) or what the robots were told of each
//!    other's ([`AllocationConfig::peers`]), else what this robot takes.
//!    Where the robots were told more of a person ([`AllocationConfig::models`]: where each
//!    object lies and goes, and the person's pace), a step's duration depends on the step
//!    before it (the hand reaches from near where it last let go: a person going from one
//!    object to the next is quicker than from rest, and one idle a while is back at rest),
//!    and the seen reaches scale that model (seen over modelled, with the model weighed as
//!    `prior_weight` reaches) instead of replacing it.
//! 2. **What it weighs.** For each of its best few eligible behaviors (by potential), "take it
//!    now", and "leave everything for now" (it is free again [`AllocationConfig::replan`]
//!    later). Each option is rolled out: the rest of the tree is list-scheduled over the whole
//!    team (each step the ready behavior and teammate that would finish earliest,
//!    [`crate::schedule::greedy_choosing`]; a person with a model is not given steps but goes
//!    about it their own way: when free, the nearest step they may start, as the seed's
//!    people do, and as a person told nothing would), and the option with the earliest
//!    expected end of the task
//!    wins; a tie goes to taking, so that work is never left for nothing. Work is only ever
//!    left to *people*: robots idle at the same moment decide in turn, by id (a leader and
//!    followers, `allocation/rollouts.rs`): each replays the choices of the robots before
//!    it, and weighs each of its options with the robots after it answering in turn with
//!    their best; a robot that leaves is rolled out as deciding again a moment later (robots
//!    share out work by the claim protocol, as before).
//!    A robot thus leaves a critical-path step to a free, faster person, and takes a step the
//!    person would only reach later (work off that path).
//! 3. **A bounded wait.** A step that stays free for [`AllocationConfig::person_wait`] while
//!    a person is idle (counted from when it became free, or when the person last stopped,
//!    whichever is later) is one that person passed on: it is no longer left to them, so the
//!    robot's next rollout takes it. Steps that become free later get a fresh wait, shorter
//!    ([`AllocationConfig::person_wait_again`]) while the person has not been seen working
//!    since they last passed.
//!    A step this robot cannot plan goes the seed's way after the same wait when nobody in the
//!    team could do it (four waits when another robot is assumed able): it tries, and the
//!    executor's Unreachable fault asks for help as before.
//!    A person who asked for the task ([`AllocationConfig::requesters`]: "I am thirsty", and
//!    the robot makes tea) is served, not counted on: no step is left to them until they are
//!    seen working on one, and from then on they count like anyone else.
//! 4. **Nothing else changes.** The choice becomes an ordinary claim: the claim protocol, the
//!    acknowledgements and the tie-break between robots are the same, and a person is never
//!    blocked or overridden (people are only observed; what they do is theirs). Trees the
//!    schedule model does not cover (WHILE) keep the seed's rule.

use std::collections::{BTreeMap, BTreeSet};
use std::hash::{DefaultHasher, Hash, Hasher};
use std::time::Duration;

use teamtree_hal::Time;
use teamtree_tree::{FlatTree, NodeId};

use crate::message::AgentId;
use crate::schedule::WorkerStart;

mod rollouts;

/// Rollouts within this fraction (or [`TIE_SECONDS`]) of the shortest count as a tie.
const TIE_FRACTION: f64 = 0.01;
const TIE_SECONDS: f64 = 0.1;
/// A step this robot cannot plan, that others are assumed able to do, goes the seed's way
/// after this many bounded waits.
const STUCK_WAITS: u32 = 4;
/// A robot replayed as taking a step now that has not taken it after this long is not
/// replayed any more (see `allocation/rollouts.rs`): claims travel in well under a second.
const LEADER_WAIT: Duration = Duration::from_secs(2);

/// Settings of the time-aware allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct AllocationConfig {
    /// A person's expected duration of one behavior before any is seen, seconds.
    pub person_prior: f64,
    /// The same for named people (what the robots were told of them), in place of
    /// `person_prior`.
    pub priors: BTreeMap<AgentId, f64>,
    /// How many seen behaviors the prior (or a person's model) counts as.
    pub prior_weight: f64,
    /// What the robots were told of each named person's pace per step, in place of the
    /// single prior (see [`PersonModel`]).
    pub models: BTreeMap<AgentId, PersonModel>,
    /// What the robots were told of each other's plans: per robot, its duration of each
    /// behavior (`None`: it cannot do it). A plan a robot tells itself
    /// ([`crate::PeerMessage::plan`], `teamtree agent` on a lab network) replaces it. A robot
    /// neither told of nor heard is assumed to take what this one takes.
    pub peers: BTreeMap<AgentId, BTreeMap<NodeId, Option<f64>>>,
    /// How long a free person who is counted on may stay idle before robots stop counting on
    /// them (from the last change of the team's state).
    pub person_wait: Duration,
    /// The wait for a person who passed on a step and has not been seen working since (a
    /// person who is not there costs every later step less).
    pub person_wait_again: Duration,
    /// A robot that leaves the work for now weighs again at least this often.
    pub replan: Duration,
    /// Most eligible behaviors weighed per decision (the best by potential).
    pub candidates: usize,
    /// People who asked for the task (a spoken request the robots serve): nothing is left to
    /// them until they are seen working.
    pub requesters: BTreeSet<AgentId>,
    /// Rollouts schedule at most this many of the behaviors still to do (the first in tree
    /// order, with the candidates and the work under way): a list schedule costs about the
    /// square of its length, and what lies further on weighs alike on every option.
    pub horizon: usize,
}

impl Default for AllocationConfig {
    fn default() -> Self {
        AllocationConfig {
            person_prior: 3.0,
            priors: BTreeMap::new(),
            prior_weight: 1.0,
            models: BTreeMap::new(),
            peers: BTreeMap::new(),
            person_wait: Duration::from_millis(3500),
            person_wait_again: Duration::from_millis(500),
            replan: Duration::from_millis(500),
            candidates: 6,
            horizon: 48,
            requesters: BTreeSet::new(),
        }
    }
}

/// A person's expected duration of each step after each other one: the hand reaches from
/// where the previous step's object went, after a pause to choose (for the first step, from
/// rest, without one). Built from where the objects lie and go and the person's pace; seen
/// reaches scale it (a person quicker or slower than told).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PersonModel {
    /// (step, the person's previous step; `None`: from rest) -> seconds, the pause included.
    pub durations: BTreeMap<(NodeId, Option<NodeId>), f64>,
    /// The same keys -> how far the hand is from the step's object when the person chooses:
    /// of what they may start, a person takes the nearest.
    pub reach: BTreeMap<(NodeId, Option<NodeId>), f64>,
    /// The pause before each step after the first, seconds (a seen reach, from Started to
    /// done, does not include it).
    pub pause: f64,
    /// When the person starts, seconds from the start of the task.
    pub start: f64,
    /// Seconds after letting go by which the hand is back at rest: a person idle that long
    /// takes their next step from rest (`durations` with no previous step).
    pub home: f64,
}

impl PersonModel {
    /// The modelled seconds of `node` after `after`, and of its motion alone (no pause).
    fn step(&self, node: NodeId, after: Option<NodeId>) -> Option<(f64, f64)> {
        let total = *self.durations.get(&(node, after))?;
        let pause = if after.is_some() { self.pause } else { 0.0 };
        Some((total, (total - pause).max(0.05)))
    }
}

/// A seen step scales a person's model by at most this factor either way.
const MODEL_SCALE: (f64, f64) = (0.25, 4.0);

/// What a robot decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    Take(NodeId),
    /// Leave the eligible work to teammates for now.
    Leave,
}

/// One teammate as the robot sees it.
#[derive(Debug, Clone)]
struct Seen {
    /// The behavior it is on and since when.
    on: Option<(NodeId, Time)>,
    /// Seen durations of its finished behaviors (people only): sum, count.
    sum: f64,
    count: u32,
    /// Seen over modelled motion of the finished behaviors that the person's model covers:
    /// sum of the ratios, count.
    ratio_sum: f64,
    ratio_count: u32,
    /// Its last finished behavior (where its hand last let go).
    last: Option<NodeId>,
    /// When it last stopped working (or was first seen idle).
    idle_since: Time,
    /// Passed on a step since it was last seen working.
    passed_since_work: bool,
    /// Seen working at all.
    worked: bool,
}

/// A live teammate for one decision.
pub(crate) struct Mate<'a> {
    pub id: &'a AgentId,
    pub human: bool,
    /// What it works on (or claims: a claim counts as work from now).
    pub on: Option<NodeId>,
}

/// The inputs of one decision, borrowed from the agent.
pub(crate) struct Now<'a> {
    /// The deciding robot.
    pub me: &'a AgentId,
    pub tree: &'a FlatTree,
    pub done: &'a dyn Fn(NodeId) -> bool,
    pub choice: &'a dyn Fn(NodeId) -> Option<usize>,
    /// Eligible for this robot, best potential first.
    pub candidates: &'a [NodeId],
    pub mates: Vec<Mate<'a>>,
    /// Count of behaviors done in the team.
    pub done_count: usize,
}

pub(crate) struct Allocation {
    pub cfg: AllocationConfig,
    /// This robot's duration per behavior node (`None`: it cannot do it).
    own: BTreeMap<NodeId, Option<f64>>,
    seen: BTreeMap<AgentId, Seen>,
    /// Since when each step eligible for this robot has been free.
    free_since: BTreeMap<NodeId, Time>,
    /// When `free_since` was last brought up to date.
    noted_at: Option<Time>,
    /// (person, step): the person stayed idle through the bounded wait while it was free.
    passed: BTreeSet<(AgentId, NodeId)>,
    /// Steps this robot said it will do itself: no person takes them.
    kept: BTreeSet<NodeId>,
    /// Robots this one replayed as taking a step now: (step, since when it expects it).
    replayed: BTreeMap<AgentId, (NodeId, Time)>,
    /// Robots that did not take what they were replayed as taking within [`LEADER_WAIT`]:
    /// until they are seen working, they are not replayed (they may not be able to do it, or
    /// see the team otherwise); they count as deciding again a moment later, as before.
    unheeded: BTreeSet<AgentId>,
    cached: Option<(u64, Time, Choice)>,
    /// Whether the schedule model covers the tree (no WHILE), once looked at.
    modelled: Option<bool>,
}

impl Allocation {
    pub fn new(cfg: AllocationConfig) -> Allocation {
        Allocation {
            cfg,
            own: BTreeMap::new(),
            seen: BTreeMap::new(),
            free_since: BTreeMap::new(),
            noted_at: None,
            passed: BTreeSet::new(),
            kept: BTreeSet::new(),
            replayed: BTreeMap::new(),
            unheeded: BTreeSet::new(),
            cached: None,
            modelled: None,
        }
    }

    /// This robot said it will do `node` itself (see [`crate::Agent::keep_for_self`]).
    pub fn keep(&mut self, node: NodeId) {
        self.kept.insert(node);
        self.cached = None;
    }

    pub fn set_duration(&mut self, node: NodeId, secs: Option<f64>) {
        self.own
            .insert(node, secs.filter(|s| s.is_finite() && *s >= 0.0));
        self.cached = None;
    }

    /// This robot's durations of the behaviors it can do, to tell its teammates.
    pub fn plan(&self) -> Vec<(NodeId, f64)> {
        self.own
            .iter()
            .filter_map(|(n, d)| d.map(|d| (*n, d)))
            .collect()
    }

    /// A peer robot's plan as it told it ([`crate::PeerMessage::plan`]): it replaces what
    /// this robot was told of that peer, or assumed. Whether that changed anything.
    pub fn heard_plan(&mut self, id: &AgentId, plan: &[(NodeId, f64)]) -> bool {
        let told: BTreeMap<NodeId, Option<f64>> =
            plan.iter().map(|(n, d)| (*n, Some(*d))).collect();
        let known = self.cfg.peers.get(id).map(|p| {
            p.iter()
                .filter_map(|(n, d)| d.map(|d| (*n, Some(d))))
                .collect::<BTreeMap<_, _>>()
        });
        if known.as_ref() == Some(&told) {
            return false;
        }
        self.cfg.peers.insert(id.clone(), told);
        self.cached = None;
        true
    }

    /// A teammate's latest state: starts, stops and (people) seen durations.
    pub fn observe(
        &mut self,
        id: &AgentId,
        human: bool,
        on: Option<NodeId>,
        done: &dyn Fn(NodeId) -> bool,
        now: Time,
    ) {
        let s = self.seen.entry(id.clone()).or_insert(Seen {
            on: None,
            sum: 0.0,
            count: 0,
            ratio_sum: 0.0,
            ratio_count: 0,
            last: None,
            idle_since: now,
            passed_since_work: false,
            worked: false,
        });
        if on.is_some() {
            s.passed_since_work = false;
            s.worked = true;
        }
        if s.on.map(|(n, _)| n) == on {
            return;
        }
        if let (Some((n, since)), true) = (s.on, human) {
            if done(n) {
                let seen = now.saturating_sub(since).as_secs_f64();
                s.sum += seen;
                s.count += 1;
                if let Some((_, motion)) = self.cfg.models.get(id).and_then(|m| m.step(n, s.last)) {
                    s.ratio_sum += seen / motion;
                    s.ratio_count += 1;
                }
                s.last = Some(n);
            }
        }
        if s.on.is_some() && on.is_none() {
            s.idle_since = now;
        }
        s.on = on.map(|n| (n, now));
    }

    /// A person's expected duration of one behavior.
    pub fn person_estimate(&self, id: &AgentId) -> f64 {
        let (sum, count) = self.seen.get(id).map_or((0.0, 0), |s| (s.sum, s.count));
        let prior = self
            .cfg
            .priors
            .get(id)
            .copied()
            .unwrap_or(self.cfg.person_prior);
        let w = self.cfg.prior_weight.max(0.0);
        if count == 0 && w == 0.0 {
            return prior;
        }
        (prior * w + sum) / (w + count as f64)
    }

    /// How much slower (above 1) or quicker than their model a person has been seen to be.
    fn model_scale(&self, id: &AgentId) -> f64 {
        let (sum, count) = self
            .seen
            .get(id)
            .map_or((0.0, 0), |s| (s.ratio_sum, s.ratio_count));
        let w = self.cfg.prior_weight.max(0.0);
        if count == 0 {
            return 1.0;
        }
        ((w + sum) / (w + count as f64)).clamp(MODEL_SCALE.0, MODEL_SCALE.1)
    }

    /// A person's expected seconds for `node` after `after` (their previous step), by their
    /// model where they have one, else the single estimate.
    fn person_step(&self, id: &AgentId, node: NodeId, after: Option<NodeId>) -> f64 {
        self.modelled(id, node, after)
            .map_or_else(|| self.person_estimate(id), |(total, _)| total)
    }

    /// A person's expected seconds from seen Started to done of `node`, which they are on.
    fn person_motion(&self, id: &AgentId, node: NodeId) -> f64 {
        let last = self.seen.get(id).and_then(|s| s.last);
        self.modelled(id, node, last)
            .map_or_else(|| self.person_estimate(id), |(_, motion)| motion)
    }

    /// A person's model of `node` after `after`, scaled by what was seen of them: the
    /// seconds of the step and of its motion alone.
    fn modelled(&self, id: &AgentId, node: NodeId, after: Option<NodeId>) -> Option<(f64, f64)> {
        let k = self.model_scale(id);
        let (total, motion) = self.cfg.models.get(id)?.step(node, after)?;
        Some((total * k, motion * k))
    }

    /// A person who asked for the task and has not been seen working.
    fn served(&self, id: &AgentId) -> bool {
        self.cfg.requesters.contains(id) && !self.seen.get(id).is_some_and(|s| s.worked)
    }

    fn own_duration(&self, n: NodeId) -> Option<f64> {
        self.own.get(&n).copied().flatten()
    }

    /// What a peer robot is assumed to take: its plan where the robots were told it, else this
    /// robot's duration, or its typical one where this robot cannot do the behavior (another
    /// arm may reach what this one does not).
    fn peer_duration(&self, id: &AgentId, n: NodeId) -> Option<f64> {
        if let Some(plan) = self.cfg.peers.get(id) {
            return plan.get(&n).copied().flatten();
        }
        self.own_duration(n).or_else(|| {
            let known: Vec<f64> = self.own.values().flatten().copied().collect();
            (!known.is_empty()).then(|| known.iter().sum::<f64>() / known.len() as f64)
        })
    }

    /// The decision for `now`, or `None` when the rollouts cannot be made (the tree has a
    /// WHILE, or nobody could do some step): the seed's rule applies.
    pub fn choose(&mut self, t: &Now, now: Time) -> Option<Choice> {
        // A HOLD lasts as long as its WHILE's siblings: no list schedule of fixed durations
        // says when it ends, so such a tree keeps the seed's rule (and does not wait for a
        // rollout that cannot be made).
        let modelled = *self.modelled.get_or_insert_with(|| {
            !t.tree
                .nodes
                .iter()
                .any(|n| n.goal() == Some(teamtree_tree::Goal::While))
        });
        if !modelled || self.own.is_empty() || t.candidates.is_empty() {
            return None;
        }
        self.note_passes(t, now);
        self.note_unheeded(t, now);
        let key = self.key(t);
        if let Some((k, at, c)) = self.cached {
            if k == key && now.saturating_sub(at) < self.cfg.replan {
                return Some(c);
            }
        }
        let (choice, replayed) = rollouts::Rollouts::new(self, t, now).choose(now);
        self.note_replayed(replayed, now);
        let choice = choice?;
        self.cached = Some((key, now, choice));
        Some(choice)
    }

    /// A robot replayed as taking a step that is still free and the robot still idle after
    /// [`LEADER_WAIT`] is unheeded; one seen working is heeded again.
    fn note_unheeded(&mut self, t: &Now, now: Time) {
        for m in t.mates.iter().filter(|m| !m.human) {
            if m.on.is_some() {
                self.unheeded.remove(m.id);
                self.replayed.remove(m.id);
            } else if let Some((n, since)) = self.replayed.get(m.id) {
                if t.candidates.contains(n) && now.saturating_sub(*since) >= LEADER_WAIT {
                    self.unheeded.insert(m.id.clone());
                }
            }
        }
    }

    /// What this decision replayed the robots before it as taking.
    fn note_replayed(&mut self, replayed: Vec<(AgentId, NodeId)>, now: Time) {
        self.replayed
            .retain(|id, _| replayed.iter().any(|(r, _)| r == id));
        for (id, n) in replayed {
            match self.replayed.get(&id) {
                Some((m, _)) if *m == n => {}
                _ => {
                    self.replayed.insert(id, (n, now));
                }
            }
        }
    }

    /// The bounded wait: steps free for `person_wait` while an idle person could have come.
    fn note_passes(&mut self, t: &Now, now: Time) {
        // Not asked for a while: this robot was busy (working, or pausing a retried step), so
        // what it saw free before says nothing about how long a step has been free now (a
        // step it took and gave back after a drop is free from now, not from before it took it).
        if self
            .noted_at
            .is_none_or(|at| now.saturating_sub(at) > self.cfg.replan)
        {
            self.free_since.clear();
        }
        self.noted_at = Some(now);
        self.free_since.retain(|n, _| t.candidates.contains(n));
        for n in t.candidates {
            self.free_since.entry(*n).or_insert(now);
        }
        for m in t.mates.iter().filter(|m| m.human && m.on.is_none()) {
            let Some(seen) = self.seen.get_mut(m.id) else {
                continue;
            };
            let wait = if seen.passed_since_work {
                self.cfg.person_wait_again
            } else {
                self.cfg.person_wait
            };
            for (n, since) in &self.free_since {
                if now.saturating_sub((*since).max(seen.idle_since)) >= wait {
                    self.passed.insert((m.id.clone(), *n));
                    seen.passed_since_work = true;
                }
            }
        }
    }

    fn key(&self, t: &Now) -> u64 {
        let mut h = DefaultHasher::new();
        t.done_count.hash(&mut h);
        t.candidates.hash(&mut h);
        self.passed.len().hash(&mut h);
        self.unheeded.len().hash(&mut h);
        for m in &t.mates {
            (m.id, m.on).hash(&mut h);
        }
        h.finish()
    }

    /// A teammate on `n` since it was seen starting it: when it is free (with `n` as its last
    /// step) and the seconds `n` has left.
    fn busy_start(&self, id: &AgentId, human: bool, n: NodeId, now: Time) -> (WorkerStart, f64) {
        let since = self
            .seen
            .get(id)
            .and_then(|s| s.on)
            .filter(|(x, _)| *x == n)
            .map_or(now, |(_, s)| s);
        let total = if human {
            self.person_motion(id, n)
        } else {
            self.peer_duration(id, n).unwrap_or(self.cfg.person_prior)
        };
        let left = (total - now.saturating_sub(since).as_secs_f64()).max(0.1);
        let start = WorkerStart {
            free_at: left,
            after: Some(n),
            home_after: human
                .then(|| self.cfg.models.get(id).map(|p| p.home))
                .flatten(),
        };
        (start, left)
    }

    /// An idle person's hand is near where it last let go, back at rest once they have been
    /// idle a while; one who has not started yet starts when they were said to.
    fn idle_person_start(&self, id: &AgentId, now: Time) -> WorkerStart {
        let seen = self.seen.get(id);
        let model = self.cfg.models.get(id);
        let idle = seen.map_or(0.0, |s| now.saturating_sub(s.idle_since).as_secs_f64());
        let home = model.map(|p| p.home);
        let mut start = WorkerStart {
            after: seen
                .and_then(|s| s.last)
                .filter(|_| home.is_none_or(|h| idle < h)),
            home_after: home.map(|h| (h - idle).max(0.0)),
            ..WorkerStart::NOW
        };
        if !seen.is_some_and(|s| s.worked) {
            start.free_at = (model.map_or(0.0, |p| p.start) - now.as_secs_f64()).max(0.0);
        }
        start
    }

    /// Whether a step may be left to person `id`: not one they passed on or this robot kept
    /// for itself, nor one for a requester who has not joined in.
    fn leaves_to(&self, id: &AgentId, n: NodeId) -> bool {
        !self.passed.contains(&(id.clone(), n)) && !self.kept.contains(&n) && !self.served(id)
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;
    use std::sync::Arc;

    use teamtree_tree::parse;

    use super::*;
    use crate::{Agent, AgentConfig, Decision, RobotYields};

    /// A robot and a person exchanging states directly every 100 ms; `person` acts on the
    /// person's agent at each tick. Returns what the robot started, and when.
    fn run(
        tree: &str,
        robot_secs: &dyn Fn(&str) -> f64,
        cfg: AllocationConfig,
        until: f64,
        person: &mut dyn FnMut(&mut Agent, Time),
    ) -> Vec<(f64, String)> {
        let mut done_at_once = |r: &mut Agent, n: NodeId, t: Time| r.finish(n, t);
        run_with(
            tree,
            robot_secs,
            cfg,
            until,
            person,
            &mut |_, _| {},
            &mut done_at_once,
        )
    }

    /// As [`run`], with `robot` acting on the robot's agent at each tick and `started` on each
    /// step it starts (in `run`, it finishes it at once).
    fn run_with(
        tree: &str,
        robot_secs: &dyn Fn(&str) -> f64,
        cfg: AllocationConfig,
        until: f64,
        person: &mut dyn FnMut(&mut Agent, Time),
        robot_hook: &mut dyn FnMut(&mut Agent, Time),
        started_hook: &mut dyn FnMut(&mut Agent, NodeId, Time),
    ) -> Vec<(f64, String)> {
        let tree = Arc::new(FlatTree::new(&parse(tree).expect("tree")));
        let team: BTreeSet<AgentId> = [AgentId::new("robot"), AgentId::new("human")].into();
        let mut robot = Agent::new(
            AgentConfig {
                team: Some(team.clone()),
                ..AgentConfig::robot("robot")
            },
            tree.clone(),
        );
        robot.use_time(cfg);
        for b in &tree.behaviors {
            let object = tree
                .node(*b)
                .behavior()
                .map(|x| x.object.clone())
                .unwrap_or_default();
            robot.set_duration(*b, Some(robot_secs(&object)));
        }
        let mut human = Agent::new(
            AgentConfig {
                team: Some(team),
                ..AgentConfig::human("human")
            },
            tree.clone(),
        );
        let mut started = Vec::new();
        let mut t = Time::ZERO;
        while t.as_secs_f64() <= until && !robot.task_done() {
            person(&mut human, t);
            robot_hook(&mut robot, t);
            human.tick(t, &mut RobotYields);
            if let Some(m) = human.take_outbox() {
                robot.receive(m, t);
            }
            for d in robot.tick(t, &mut RobotYields) {
                if let Decision::Start(n) = d {
                    started.push((t.as_secs_f64(), tree.label(n)));
                    started_hook(&mut robot, n, t);
                }
            }
            if let Some(m) = robot.take_outbox() {
                human.receive(m, t);
            }
            t = t + Duration::from_millis(100);
        }
        started
    }

    fn cfg(prior: f64) -> AllocationConfig {
        AllocationConfig {
            person_prior: prior,
            ..AllocationConfig::default()
        }
    }

    #[test]
    fn a_robot_leaves_a_step_to_a_faster_free_person_then_takes_it_after_the_wait() {
        // The person (2 s) would be faster than the robot (8 s), but never comes.
        let s = run("(PLACE cup)", &|_| 8.0, cfg(2.0), 10.0, &mut |_, _| {});
        assert_eq!(s.len(), 1, "{s:?}");
        let wait = AllocationConfig::default().person_wait.as_secs_f64();
        assert!(
            s[0].0 >= wait - 0.1,
            "took the cup at {} s, before the wait",
            s[0].0
        );
        assert!(s[0].0 <= wait + 1.0, "took the cup only at {} s", s[0].0);
    }

    #[test]
    fn a_tree_with_a_while_keeps_the_seeds_rule_without_waiting() {
        // No schedule says when a HOLD ends: the robot claims by potential at once (it used to
        // wait the bounded wait for a rollout that could not be made).
        let s = run(
            "((PLACE x)THEN((HOLD a)WHILE(PLACE b)))",
            &|_| 8.0,
            cfg(2.0),
            10.0,
            &mut |_, _| {},
        );
        let wait = AllocationConfig::default().person_wait.as_secs_f64();
        assert!(
            s.first()
                .is_some_and(|(t, n)| *t < wait - 1.0 && n == "PLACE x"),
            "{s:?}"
        );
    }

    #[test]
    fn a_slower_person_does_not_make_the_robot_wait() {
        let s = run("(PLACE cup)", &|_| 8.0, cfg(20.0), 10.0, &mut |_, _| {});
        assert!(s.first().is_some_and(|(t, _)| *t < 1.0), "{s:?}");
    }

    #[test]
    fn a_person_who_takes_the_step_is_never_overridden() {
        let mut person = |h: &mut Agent, t: Time| {
            let cup = NodeId(0);
            if t == Time::from_secs_f64(1.0) {
                h.start_observed(cup, t);
            }
            if t == Time::from_secs_f64(3.0) {
                h.finish(cup, t);
            }
        };
        let s = run("(PLACE cup)", &|_| 8.0, cfg(2.0), 10.0, &mut person);
        assert!(s.is_empty(), "the robot took the person's step: {s:?}");
    }

    #[test]
    fn a_robot_takes_work_off_the_critical_path_and_leaves_the_path_to_the_person() {
        // a THEN b is the person's (2 s each); c is off that path: the robot (5 s) takes it at
        // once, and never a or b while the person is expected.
        let mut person = |h: &mut Agent, t: Time| {
            let (a, b) = (NodeId(2), NodeId(3));
            let at = |s: f64| t == Time::from_secs_f64(s);
            if at(0.5) {
                h.start_observed(a, t);
            }
            if at(2.5) {
                h.finish(a, t);
                h.start_observed(b, t);
            }
            if at(4.5) {
                h.finish(b, t);
            }
        };
        let s = run(
            "(((PLACE a)THEN(PLACE b))AND(PLACE c))",
            &|_| 5.0,
            cfg(2.0),
            10.0,
            &mut person,
        );
        assert_eq!(s.len(), 1, "{s:?}");
        assert_eq!(s[0].1, "PLACE c");
        assert!(s[0].0 < 1.0, "{s:?}");
    }

    #[test]
    fn a_person_who_asked_for_the_task_is_served_until_they_join_in() {
        let asked = || AllocationConfig {
            requesters: [AgentId::new("human")].into(),
            ..cfg(2.0)
        };
        // "I am thirsty": the robot does not wait for the person who asked.
        let s = run(
            "((PLACE cup)THEN(PLACE tea))",
            &|_| 8.0,
            asked(),
            20.0,
            &mut |_, _| {},
        );
        assert_eq!(s.len(), 2, "{s:?}");
        assert!(s[0].0 < 0.5, "waited for the person who asked: {s:?}");
        // The requester joins in (takes a at once): from then on b, free from 2 s while they
        // think, is left to them like to anyone else, and they take it at 2.5 s.
        let mut person = |h: &mut Agent, t: Time| {
            let (a, b) = (NodeId(1), NodeId(2));
            let at = |s: f64| t == Time::from_secs_f64(s);
            if at(0.0) {
                h.start_observed(a, t);
            }
            if at(2.0) {
                h.finish(a, t);
            }
            if at(2.5) {
                h.start_observed(b, t);
            }
            if at(4.5) {
                h.finish(b, t);
            }
        };
        let s = run(
            "((PLACE a)THEN(PLACE b))",
            &|_| 8.0,
            asked(),
            10.0,
            &mut person,
        );
        assert!(s.is_empty(), "the robot took the requester's work: {s:?}");
    }

    #[test]
    fn a_step_nobody_takes_that_the_robot_cannot_plan_goes_the_seeds_way_after_the_wait() {
        let tree = Arc::new(FlatTree::new(&parse("(PLACE far)").expect("tree")));
        let team: BTreeSet<AgentId> = [AgentId::new("robot")].into();
        let mut robot = Agent::new(
            AgentConfig {
                team: Some(team),
                ..AgentConfig::robot("robot")
            },
            tree.clone(),
        );
        robot.use_time(cfg(2.0));
        robot.set_duration(NodeId(0), None);
        let mut first = None;
        let mut t = Time::ZERO;
        while t < Time::from_secs_f64(10.0) && first.is_none() {
            if robot
                .tick(t, &mut RobotYields)
                .contains(&Decision::Start(NodeId(0)))
            {
                first = Some(t.as_secs_f64());
            }
            robot.take_outbox();
            t = t + Duration::from_millis(100);
        }
        let wait = AllocationConfig::default().person_wait.as_secs_f64();
        assert!(
            first.is_some_and(|f| f >= wait - 0.1 && f <= wait + 1.0),
            "{first:?}"
        );
    }

    /// A model of `tree`'s steps in which every step takes `secs`, from rest or after any other.
    fn flat_model(tree: &str, secs: f64) -> PersonModel {
        let tree = FlatTree::new(&parse(tree).expect("tree"));
        let mut m = PersonModel {
            pause: 0.0,
            ..PersonModel::default()
        };
        for n in &tree.behaviors {
            for after in std::iter::once(None).chain(tree.behaviors.iter().map(|a| Some(*a))) {
                m.durations.insert((*n, after), secs);
                m.reach.insert((*n, after), 0.1);
            }
        }
        m
    }

    #[test]
    fn a_robot_told_that_a_person_goes_quickly_from_step_to_step_leaves_the_steps_to_them() {
        // The person does a, b, c at 1 s each; the robot takes 5 s a step. The single prior
        // (4 s a step, as from rest) makes the robot take one; the person's model does not.
        let tree = "((PLACE a)AND(PLACE b)AND(PLACE c))";
        let mut person = |h: &mut Agent, t: Time| {
            let at = |s: f64| t == Time::from_secs_f64(s);
            for (k, n) in [NodeId(1), NodeId(2), NodeId(3)].into_iter().enumerate() {
                let from = 0.2 + k as f64;
                if at(from) {
                    h.start_observed(n, t);
                }
                if at(from + 1.0) {
                    h.finish(n, t);
                }
            }
        };
        let prior_only = run(tree, &|_| 5.0, cfg(4.0), 6.0, &mut person);
        assert!(
            !prior_only.is_empty(),
            "the contrast is lost: {prior_only:?}"
        );
        let told = AllocationConfig {
            models: [(AgentId::new("human"), flat_model(tree, 1.0))].into(),
            ..cfg(4.0)
        };
        let s = run(tree, &|_| 5.0, told, 6.0, &mut person);
        assert!(s.is_empty(), "the robot took the person's steps: {s:?}");
    }

    #[test]
    fn a_step_the_robot_kept_for_itself_is_not_left_to_a_person() {
        // As above, the person would be faster and the robot would wait for them; but the
        // robot said it will do the cup itself (a fault dialogue's "I will try it later").
        let mut keep = |r: &mut Agent, t: Time| {
            if t == Time::ZERO {
                r.keep_for_self(NodeId(0));
            }
        };
        let mut finish = |r: &mut Agent, n: NodeId, t: Time| r.finish(n, t);
        let s = run_with(
            "(PLACE cup)",
            &|_| 8.0,
            cfg(2.0),
            10.0,
            &mut |_, _| {},
            &mut keep,
            &mut finish,
        );
        assert!(s.first().is_some_and(|(t, _)| *t < 1.0), "{s:?}");
    }

    #[test]
    fn a_step_given_back_is_free_from_when_it_comes_back() {
        // The person starts at 10 s, so the robot (8 s) takes the cup at once; it gives it up
        // (a fault) and pauses it until 12 s. By then the idle person would be faster: the
        // robot waits the bounded wait from 12 s, not from when it first saw the cup free.
        let tree = "(PLACE cup)";
        let told = AllocationConfig {
            models: [(
                AgentId::new("human"),
                PersonModel {
                    start: 10.0,
                    ..flat_model(tree, 2.0)
                },
            )]
            .into(),
            ..cfg(2.0)
        };
        let cup = NodeId(0);
        let mut pause = |r: &mut Agent, t: Time| {
            if t == Time::from_secs_f64(12.0) {
                r.set_potential(cup, 1.0);
            }
        };
        let mut give_up = |r: &mut Agent, n: NodeId, t: Time| {
            if t < Time::from_secs_f64(12.0) {
                r.fail(n, "dropped", t);
                r.set_potential(n, 0.0);
            } else {
                r.finish(n, t);
            }
        };
        let s = run_with(
            tree,
            &|_| 8.0,
            told,
            20.0,
            &mut |_, _| {},
            &mut pause,
            &mut give_up,
        );
        assert!(s.first().is_some_and(|(t, _)| *t < 1.0), "{s:?}");
        let wait = AllocationConfig::default().person_wait.as_secs_f64();
        let again = s.get(1).map(|x| x.0);
        assert!(
            again.is_some_and(|t| t >= 12.0 + wait - 0.1),
            "took the cup again at {again:?} s, before the wait: {s:?}"
        );
    }

    const CHAINS: &str = "(((PLACE a)THEN(PLACE c))AND((PLACE b)THEN(PLACE d)))";
    /// The left arm quick at a, the right arm at b (4 s; 6 s for anything else).
    const QUICK_AT_OWN: [[f64; 4]; 2] = [[4.0, 6.0, 6.0, 6.0], [6.0, 4.0, 6.0, 6.0]];

    fn chain_step(object: &str) -> NodeId {
        FlatTree::new(&parse(CHAINS).expect("tree"))
            .find_object(object)
            .expect("object")
    }

    /// Two arms and a person at t = 0 on two chains, a then c and b then d, the person taking
    /// `person` s a step and each arm its plan's (seconds for a, b, c, d). `me` decides;
    /// `left_on`: the left arm's claim, as the right arm sees it once it comes.
    fn two_arms_at_once(
        me: &str,
        left_on: Option<NodeId>,
        plans: [[f64; 4]; 2],
        person: f64,
    ) -> Option<Choice> {
        two_arms_over(me, left_on, plans, person, &[0.0])[0]
    }

    /// As [`two_arms_at_once`], the same robot deciding again at each of `times` (seconds) with
    /// nothing else changed.
    fn two_arms_over(
        me: &str,
        left_on: Option<NodeId>,
        plans: [[f64; 4]; 2],
        person: f64,
        times: &[f64],
    ) -> Vec<Option<Choice>> {
        let tree = FlatTree::new(&parse(CHAINS).expect("tree"));
        let node = |o: &str| tree.find_object(o).expect("object");
        let plan = |secs: [f64; 4]| -> BTreeMap<NodeId, Option<f64>> {
            ["a", "b", "c", "d"]
                .into_iter()
                .zip(secs)
                .map(|(o, d)| (node(o), Some(d)))
                .collect()
        };
        let (left, right) = (AgentId::new("left"), AgentId::new("right"));
        let (mine, other, other_plan) = if me == "left" {
            (plan(plans[0]), &right, plan(plans[1]))
        } else {
            (plan(plans[1]), &left, plan(plans[0]))
        };
        let human = AgentId::new("human");
        let mut a = Allocation::new(AllocationConfig {
            models: [(human.clone(), flat_model(CHAINS, person))].into(),
            peers: [(other.clone(), other_plan)].into(),
            ..AllocationConfig::default()
        });
        for (n, d) in &mine {
            a.set_duration(*n, *d);
        }
        let candidates: Vec<NodeId> = [node("a"), node("b")]
            .into_iter()
            .filter(|n| Some(*n) != left_on)
            .collect();
        let me = AgentId::new(me);
        let now = Now {
            me: &me,
            tree: &tree,
            done: &|_| false,
            choice: &|_| None,
            candidates: &candidates,
            mates: vec![
                Mate {
                    id: other,
                    human: false,
                    on: left_on,
                },
                Mate {
                    id: &human,
                    human: true,
                    on: None,
                },
            ],
            done_count: 0,
        };
        times
            .iter()
            .map(|t| a.choose(&now, Time::from_secs_f64(*t)))
            .collect()
    }

    #[test]
    fn arms_deciding_at_once_decide_in_turn_and_do_not_both_take_a_first_step() {
        // The left arm is quick at a, the right arm at b (4 s; 6 s for anything else), the
        // person takes 2 s a step. Each arm alone is right to take its quick first step (the
        // person does the other chain meanwhile: 6 s against 8 s); both at once leave the
        // person waiting for both (8 s). The left arm decides first and takes a; the right
        // arm replays that and leaves b to the person, as it does once it sees the claim.
        let (plans, a) = (QUICK_AT_OWN, chain_step("a"));
        assert_eq!(
            two_arms_at_once("left", None, plans, 2.0),
            Some(Choice::Take(a))
        );
        assert_eq!(
            two_arms_at_once("right", None, plans, 2.0),
            Some(Choice::Leave)
        );
        assert_eq!(
            two_arms_at_once("right", Some(a), plans, 2.0),
            Some(Choice::Leave)
        );
    }

    #[test]
    fn a_leader_that_does_not_take_its_step_is_not_waited_for() {
        // As above, the right arm replays the left one taking a and leaves b; but the left arm
        // stays idle (it cannot, or sees it otherwise). After LEADER_WAIT the right arm decides
        // as if alone, and takes b.
        let (plans, b) = (QUICK_AT_OWN, chain_step("b"));
        let late = LEADER_WAIT.as_secs_f64() + 0.1;
        assert_eq!(
            two_arms_over("right", None, plans, 2.0, &[0.0, 1.0, late]),
            vec![
                Some(Choice::Leave),
                Some(Choice::Leave),
                Some(Choice::Take(b))
            ]
        );
    }

    proptest::proptest! {
        /// Whatever the plans and the person's pace, the right arm deciding at the same moment
        /// as the left one decides what it decides once it sees the left arm's claim: the
        /// replayed leader is the leader.
        #[test]
        fn a_follower_decides_at_once_what_it_decides_after_the_leaders_claim(
            left in proptest::array::uniform4(1.0f64..10.0),
            right in proptest::array::uniform4(1.0f64..10.0),
            person in 0.5f64..6.0,
        ) {
            let plans = [left, right];
            if let Some(Choice::Take(n)) = two_arms_at_once("left", None, plans, person) {
                proptest::prop_assert_eq!(
                    two_arms_at_once("right", None, plans, person),
                    two_arms_at_once("right", Some(n), plans, person)
                );
            }
        }
    }

    #[test]
    fn seen_reaches_scale_a_persons_model() {
        let tree = "((PLACE a)THEN(PLACE b))";
        let p = AgentId::new("human");
        let mut a = Allocation::new(AllocationConfig {
            models: [(p.clone(), flat_model(tree, 2.0))].into(),
            ..cfg(9.0)
        });
        let (x, y) = (NodeId(1), NodeId(2));
        assert!((a.person_step(&p, y, Some(x)) - 2.0).abs() < 1e-9);
        // Seen taking twice the model: (1 + 2) / (1 + 1) = 1.5 times it from then on.
        a.observe(&p, true, Some(x), &|_| false, Time::from_secs_f64(1.0));
        a.observe(&p, true, None, &|_| true, Time::from_secs_f64(5.0));
        assert!((a.person_step(&p, y, Some(x)) - 3.0).abs() < 1e-9);
        // The single estimate (the prior and the seen 4 s) stays what it was.
        assert!((a.person_estimate(&p) - 6.5).abs() < 1e-9);
    }

    #[test]
    fn seen_reaches_move_the_estimate_from_the_prior() {
        let mut a = Allocation::new(cfg(4.0));
        let p = AgentId::new("human");
        let n = NodeId(1);
        a.observe(&p, true, Some(n), &|_| false, Time::from_secs_f64(1.0));
        a.observe(&p, true, None, &|_| true, Time::from_secs_f64(3.0));
        // (4 * 1 + 2) / 2
        assert!((a.person_estimate(&p) - 3.0).abs() < 1e-9);
        // A reach given up (not done) is no sample.
        a.observe(
            &p,
            true,
            Some(NodeId(2)),
            &|_| false,
            Time::from_secs_f64(4.0),
        );
        a.observe(&p, true, None, &|_| false, Time::from_secs_f64(9.0));
        assert!((a.person_estimate(&p) - 3.0).abs() < 1e-9);
    }
}

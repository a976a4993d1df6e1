//! What each teammate of a scenario is expected to take per behavior: robots by their planned
//! motion (the executor's estimate), people by their policy's reach, carry and think times.
//! The robots' time-aware allocation starts from these, and `teamtree bench scenarios`'
//! yardstick (the best makespan) is computed on them.

use teamtree_executor::ArmExecutor;
use teamtree_runtime::PersonModel;
use teamtree_sim::Point;
use teamtree_tree::{FlatTree, NodeId};

use super::scenario::{Backend, HumanFile, Policy, Scenario};

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// A person's hand speed (m/s) and pause before each choice (s), as their policy moves them
/// (a slow person: half the speed, twice the pauses).
pub fn pace(h: &HumanFile) -> (f64, f64) {
    match h.policy {
        Policy::Slow => (h.speed * 0.5, h.think * 2.0),
        _ => (h.speed, h.think),
    }
}

/// How high the twin's hand lifts what it carries on the way (the MuJoCo hand lifts it over
/// the table; the kinematic one goes straight).
pub fn carry_lift(s: &Scenario) -> f64 {
    match s.file.backend {
        Backend::Mujoco => teamtree_mujoco::HAND_CARRY_LIFT,
        Backend::Kinematic => 0.0,
    }
}

/// Seconds a person takes to move `object` from `at` to `target` with the hand starting at
/// `hand`: the pause before choosing (`paused`), the reach and the carry (the hand goes
/// straight at its speed, up and down `lift` on the way while carrying).
pub fn person_duration(
    h: &HumanFile,
    hand: Point,
    (at, target): (Point, Point),
    paused: bool,
    lift: f64,
) -> f64 {
    let (speed, think) = pace(h);
    let pause = if paused { think } else { 0.0 };
    pause + (dist(hand, at) + dist(at, target) + 2.0 * lift) / speed.max(1e-3)
}

/// A person's duration for `node` after `after` (their hand where `after`'s object went, and a
/// pause to choose; for the first, from rest at `start_after` without one), from the
/// scenario's start and target positions.
pub fn person_duration_of(
    s: &Scenario,
    h: &HumanFile,
    node: NodeId,
    after: Option<NodeId>,
) -> Option<f64> {
    person_step(s, h, node, after).map(|(secs, _)| secs)
}

/// Where a person's hand is when they choose again after letting go at `from`: on its way
/// back to rest, as far as it went during the pause (a person does not wait to be back).
fn hand_after_pause(h: &HumanFile, from: Point) -> Point {
    let (speed, think) = pace(h);
    let left = dist(from, h.rest);
    let k = if left > 1e-9 {
        (speed * think / left).min(1.0)
    } else {
        0.0
    };
    std::array::from_fn(|i| from[i] + (h.rest[i] - from[i]) * k)
}

/// Seconds after letting go by which a person's hand is back at rest: the pause, then the
/// way back from the scenario's targets (their mean) at the person's speed.
pub fn person_home(s: &Scenario, h: &HumanFile) -> f64 {
    let (speed, think) = pace(h);
    let back: Vec<f64> = s
        .file
        .objects
        .iter()
        .map(|o| dist(o.target, h.rest) / speed.max(1e-3))
        .collect();
    think + mean(&back).unwrap_or(0.0)
}

/// A person's seconds for `node` after `after` (see [`person_duration_of`]) and how far their
/// hand is from its object when they choose it (a person takes the nearest thing they may).
pub fn person_step(
    s: &Scenario,
    h: &HumanFile,
    node: NodeId,
    after: Option<NodeId>,
) -> Option<(f64, f64)> {
    let object = |n: NodeId| {
        let name = &s.tree.node(n).behavior()?.object;
        s.file.objects.iter().find(|o| &o.name == name)
    };
    let o = object(node)?;
    let lift = carry_lift(s);
    let (hand, paused) = match after.and_then(object) {
        Some(prev) => (hand_after_pause(h, prev.target), true),
        None => (h.rest, false),
    };
    let secs = person_duration(h, hand, (o.pose, o.target), paused, lift);
    Some((secs, dist(hand, o.pose)))
}

/// What robots expect of a person before seeing any reach: the mean of the people's
/// durations over the scenario's behaviors from rest, with the pause.
pub fn person_prior(s: &Scenario) -> Option<f64> {
    let v: Vec<f64> = s
        .file
        .agents
        .humans
        .iter()
        .flat_map(|h| prior_durations(s, h))
        .collect();
    mean(&v)
}

/// The same for each person of the scenario (what the robots are told of each teammate).
pub fn person_priors(s: &Scenario) -> Vec<(String, f64)> {
    s.file
        .agents
        .humans
        .iter()
        .filter_map(|h| Some((h.name.clone(), mean(&prior_durations(s, h))?)))
        .collect()
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// What the robots are told of each person's pace per step (where each object lies and goes,
/// the person's speed and pause): the same durations the yardstick uses, which their
/// allocation scales by the reaches it sees.
pub fn person_models(s: &Scenario) -> Vec<(String, PersonModel)> {
    let steps = &s.tree.behaviors;
    s.file
        .agents
        .humans
        .iter()
        .map(|h| {
            let durations = steps
                .iter()
                .flat_map(|n| {
                    std::iter::once(None)
                        .chain(steps.iter().filter(move |a| *a != n).map(|a| Some(*a)))
                        .filter_map(move |after| Some(((*n, after), person_step(s, h, *n, after)?)))
                })
                .collect::<Vec<_>>();
            let model = PersonModel {
                durations: durations.iter().map(|(k, (secs, _))| (*k, *secs)).collect(),
                reach: durations.iter().map(|(k, (_, m))| (*k, *m)).collect(),
                pause: pace(h).1,
                start: h.start_after,
                home: person_home(s, h),
            };
            (h.name.clone(), model)
        })
        .collect()
}

/// `h`'s duration of each behavior of the scenario from rest, with the pause.
fn prior_durations(s: &Scenario, h: &HumanFile) -> Vec<f64> {
    s.tree
        .behaviors
        .iter()
        .filter_map(|b| {
            let name = &s.tree.node(*b).behavior()?.object;
            let o = s.file.objects.iter().find(|o| &o.name == name)?;
            Some(person_duration(
                h,
                h.rest,
                (o.pose, o.target),
                true,
                carry_lift(s),
            ))
        })
        .collect()
}

/// The arm's expected duration of every behavior of `tree` from where it is now.
pub fn robot_durations(tree: &FlatTree, exec: &ArmExecutor) -> Vec<(NodeId, Option<f64>)> {
    tree.behaviors
        .iter()
        .map(|b| (*b, tree.node(*b).behavior().and_then(|x| exec.estimate(x))))
        .collect()
}

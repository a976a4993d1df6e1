//! The team invariants, checked on what actually happened (the executions), not on what the
//! agents believed.

use std::collections::BTreeMap;

use teamtree_tree::{FlatTree, Goal, NodeId};

use crate::hooks::{Collision, CollisionResolution};
use crate::sim::{Execution, Outcome};
use crate::{AgentId, AgentKind};

fn behaviors_under(tree: &FlatTree, n: NodeId, out: &mut Vec<NodeId>) {
    let node = tree.node(n);
    if node.behavior().is_some() {
        out.push(n);
    }
    for c in &node.children {
        behaviors_under(tree, *c, out);
    }
}

/// Every violation of: each required behavior done exactly once (and nothing else done); THEN
/// order across agents; an OR completes exactly one child; no two agents on conflicting
/// behaviors at once (a person and a robot only while a dialogue about those two behaviors
/// settles it, or for the `detection` time it takes to notice); the run ends.
pub fn check_run(
    tree: &FlatTree,
    executions: &[Execution],
    collisions: &[(Collision, CollisionResolution)],
    skills: &BTreeMap<NodeId, usize>,
    kinds: &BTreeMap<AgentId, AgentKind>,
    detection: std::time::Duration,
    completed: bool,
) -> Vec<String> {
    let mut v = Vec::new();
    if !completed {
        v.push("the task did not complete".to_string());
    }
    let mut done_by: BTreeMap<NodeId, Vec<&Execution>> = BTreeMap::new();
    let mut started: BTreeMap<NodeId, Vec<&Execution>> = BTreeMap::new();
    // A start that found the work already done in the world moved nothing.
    for e in executions
        .iter()
        .filter(|e| e.outcome != Outcome::AlreadyDone)
    {
        started.entry(e.node).or_default().push(e);
        if e.outcome == Outcome::Done {
            done_by.entry(e.node).or_default().push(e);
        }
    }
    // Which behaviors were required, given the OR branches taken and SKILL choices.
    let mut required = vec![false; tree.len()];
    let mut stack = vec![tree.root()];
    while let Some(n) = stack.pop() {
        required[n.index()] = true;
        let node = tree.node(n);
        match node.goal() {
            None => {}
            Some(Goal::Or) => {
                let with_done: Vec<NodeId> = node
                    .children
                    .iter()
                    .copied()
                    .filter(|c| {
                        let mut bs = Vec::new();
                        behaviors_under(tree, *c, &mut bs);
                        bs.iter().any(|b| done_by.contains_key(b))
                    })
                    .collect();
                if with_done.len() > 1 {
                    v.push(format!(
                        "{} completed work in {} alternatives",
                        tree.label(n),
                        with_done.len()
                    ));
                }
                if let Some(c) = with_done.first() {
                    stack.push(*c);
                } else if completed {
                    v.push(format!("{} was not done", tree.label(n)));
                }
            }
            Some(Goal::Skill) => {
                if let Some(c) = skills.get(&n).and_then(|c| node.children.get(*c)) {
                    stack.push(*c);
                }
            }
            Some(_) => stack.extend(node.children.iter().copied()),
        }
    }
    for &b in &tree.behaviors {
        let n = done_by.get(&b).map(Vec::len).unwrap_or(0);
        if required[b.index()] && completed && n != 1 {
            v.push(format!("{} done {n} times (required once)", tree.label(b)));
        } else if !required[b.index()] && n > 0 {
            v.push(format!(
                "{} done {n} times but was not required",
                tree.label(b)
            ));
        } else if required[b.index()] && n > 1 {
            v.push(format!("{} done {n} times", tree.label(b)));
        }
    }
    // THEN order: nothing in child j starts before everything required in children < j is done.
    for (i, node) in tree.nodes.iter().enumerate() {
        if node.goal() != Some(Goal::Then) {
            continue;
        }
        let mut finished_by = f64::NEG_INFINITY;
        for c in &node.children {
            let mut bs = Vec::new();
            behaviors_under(tree, *c, &mut bs);
            let first_start = bs
                .iter()
                .flat_map(|b| started.get(b).into_iter().flatten())
                .map(|e| e.start.as_secs_f64())
                .fold(f64::INFINITY, f64::min);
            if first_start < finished_by - 1e-9 {
                v.push(format!(
                    "THEN#{i}: work under {} started at {first_start:.2}s before the previous step finished at {finished_by:.2}s",
                    tree.label(*c)
                ));
            }
            let last_done = bs
                .iter()
                .filter(|b| required[b.index()])
                .flat_map(|b| done_by.get(b).into_iter().flatten())
                .map(|e| e.end.as_secs_f64())
                .fold(f64::NEG_INFINITY, f64::max);
            finished_by = finished_by.max(last_done);
        }
    }
    // Mutual exclusion on one behavior, and on two alternatives of one OR.
    let kind = |e: &Execution| kinds.get(&e.agent).copied().unwrap_or(AgentKind::Robot);
    // A dialogue excuses the overlap it was about: this robot and this person, on these two
    // behaviors, found while both were on them (`Collision::at`; it may settle later: a person
    // who answers and moves on is seen gone before the answer is heard).
    let resolved = |a: &Execution, b: &Execution| {
        let (robot, human) = if kind(a) == AgentKind::Human {
            (b, a)
        } else {
            (a, b)
        };
        let (from, to) = (a.start.max(b.start), a.end.min(b.end));
        collisions.iter().any(|(c, _)| {
            c.robot == robot.agent
                && c.human == human.agent
                && c.robot_node == robot.node
                && c.human_node == human.node
                && c.at >= from
                && c.at <= to
        })
    };
    let overlap = |a: &Execution, b: &Execution| a.start < b.end && b.start < a.end;
    // A person can start what a robot is on without looking; the robot cannot prevent that, only
    // notice it (within `detection`) and settle it. Such an overlap is a violation only if it was
    // neither settled by a dialogue nor over within the detection time.
    let resolved = |a: &Execution, b: &Execution| {
        resolved(a, b) || {
            let from = a.start.max(b.start);
            let to = a.end.min(b.end);
            to.saturating_sub(from) <= detection
        }
    };
    for (node, es) in &started {
        for (i, a) in es.iter().enumerate() {
            for b in &es[i + 1..] {
                if a.agent != b.agent && overlap(a, b) {
                    let human_robot = kind(a) != kind(b);
                    if !(human_robot && resolved(a, b)) {
                        v.push(format!(
                            "{} worked by {} ({:.2}-{:.2}s) and {} ({:.2}-{:.2}s) at once",
                            tree.label(*node),
                            a.agent,
                            a.start.as_secs_f64(),
                            a.end.as_secs_f64(),
                            b.agent,
                            b.start.as_secs_f64(),
                            b.end.as_secs_f64()
                        ));
                    }
                }
            }
        }
    }
    for (i, node) in tree.nodes.iter().enumerate() {
        if node.goal() != Some(Goal::Or) {
            continue;
        }
        let per_child: Vec<Vec<&Execution>> = node
            .children
            .iter()
            .map(|c| {
                let mut bs = Vec::new();
                behaviors_under(tree, *c, &mut bs);
                bs.iter()
                    .flat_map(|b| started.get(b).into_iter().flatten().copied())
                    .collect()
            })
            .collect();
        for (x, ex) in per_child.iter().enumerate() {
            for ey in &per_child[x + 1..] {
                for a in ex {
                    for b in ey {
                        if a.agent != b.agent
                            && overlap(a, b)
                            && !(kind(a) != kind(b) && resolved(a, b))
                        {
                            v.push(format!(
                                "OR#{i}: {} and {} worked two alternatives at once",
                                a.agent, b.agent
                            ));
                        }
                    }
                }
            }
        }
    }
    v
}

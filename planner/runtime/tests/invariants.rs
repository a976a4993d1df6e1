//! Property tests: over random trees, team sizes, durations, delays and 0–30 % message loss,
//! every run terminates and keeps every team invariant (the checker lists violations of:
//! each required behavior done exactly once, THEN order across agents, exactly one OR child,
//! no two agents on one behavior at once). Runs with killed robots also finish the task while
//! a majority of them lives; without one, the survivors start nothing. Partitions of up to
//! three leases (two-sided and one-way), restarts under the same name and duplicated messages
//! keep every invariant, the minority side starts nothing once the cut is detectable and stops
//! within the lease, and the run finishes after the heal.
//! `PROPTEST_CASES=2000 cargo test -p teamtree-runtime --release --test invariants` for more.

use std::sync::Arc;
use std::time::Duration;

use proptest::prelude::*;
use std::collections::{BTreeMap, BTreeSet};

use teamtree_runtime::{
    simulate, AgentId, AgentKind, AllocationConfig, Cut, DialoguePolicy, LinkConfig, Outcome,
    PersonModel, Restart, Rng, SimConfig, SimReport,
};
use teamtree_tree::{validate, Action, FlatTree, Goal, Node, NodeKind};

/// Random THEN/AND/OR trees (optionally one WHILE with a HOLD) with unique objects.
fn arb_tree(allow_while: bool) -> impl Strategy<Value = Node> {
    let leaf = Just(Node::place("x"));
    let tree = leaf.prop_recursive(3, 24, 4, |inner| {
        (
            prop_oneof![3 => Just(Goal::Then), 3 => Just(Goal::And), 2 => Just(Goal::Or)],
            prop::collection::vec(inner, 2..4),
        )
            .prop_map(|(g, c)| Node::goal(g, c))
    });
    (tree, any::<bool>()).prop_map(move |(t, add_while)| {
        let t = if allow_while && add_while {
            Node::goal(
                Goal::And,
                vec![
                    Node::goal(Goal::While, vec![Node::behavior(Action::Hold, "x"), t]),
                    Node::place("x"),
                ],
            )
        } else {
            t
        };
        number_objects(t)
    })
}

fn number_objects(mut n: Node) -> Node {
    fn go(n: &mut Node, k: &mut usize) {
        match &mut n.kind {
            NodeKind::Behavior(b) => {
                b.object = format!("o{k}");
                *k += 1;
            }
            NodeKind::Goal { children, .. } => children.iter_mut().for_each(|c| go(c, k)),
        }
    }
    go(&mut n, &mut 0);
    n
}

fn link() -> impl Strategy<Value = LinkConfig> {
    (0u64..50, 0u64..400, 0.0f64..0.3, 0.0f64..0.2).prop_map(|(lo, extra, loss, duplicate)| {
        LinkConfig {
            delay_min: Duration::from_millis(lo),
            delay_max: Duration::from_millis(lo + extra),
            loss,
            duplicate,
        }
    })
}

const LEASE: f64 = 4.0;

/// Up to three cuts of 0..3 leases each, starting in the first 10 s, each cutting a random set of the `n` robots off
/// from the rest, both ways or only what they send. People are not cut off: robots see them
/// through their cameras, not over the network (a robot that cannot see a person at all is a
/// perception fault, which no claim protocol can make up for).
fn cuts(n: usize) -> impl Strategy<Value = Vec<Cut>> {
    let one = (
        0.0f64..10.0,
        0.0f64..3.0 * LEASE,
        prop::collection::vec(any::<bool>(), n),
        any::<bool>(),
    )
        .prop_map(move |(from, len, pick, one_way)| {
            let side: BTreeSet<AgentId> = pick
                .iter()
                .enumerate()
                .filter(|(_, p)| **p)
                .map(|(i, _)| AgentId(format!("robot{}", i + 1)))
                .collect();
            Cut {
                from: Duration::from_secs_f64(from),
                until: Duration::from_secs_f64(from + len),
                side,
                one_way,
            }
        });
    prop::collection::vec(one, 0..=3)
}

/// Up to two restarts of random robots, each down for 0..2 leases.
fn restarts(n: usize) -> impl Strategy<Value = Vec<Restart>> {
    let one = (0..n, 0.0f64..20.0, 0.0f64..2.0 * LEASE).prop_map(|(i, at, down)| Restart {
        agent: AgentId(format!("robot{}", i + 1)),
        at: Duration::from_secs_f64(at),
        down: Duration::from_secs_f64(down),
    });
    prop::collection::vec(one, 0..=2)
}

/// The robots of `side` in a team of `n` robots (votes of two each) hold no majority.
fn minority(side: &BTreeSet<AgentId>, n: usize) -> bool {
    let k = (1..=n)
        .filter(|i| side.contains(&AgentId(format!("robot{i}"))))
        .count();
    2 * k <= n
}

/// What a cut allows: robots on a side without a majority start nothing from one lease into
/// the cut until it heals, and whatever they were doing has stopped by then. (A one-way cut
/// silences `side`; a two-way cut also leaves the rest a minority when `side` holds the
/// majority.) Cuts that overlap another cut or a restart are not judged here: the team they
/// leave is not one side against the other.
fn minority_violations(r: &SimReport, cuts: &[Cut], restarts: &[Restart], n: usize) -> Vec<String> {
    let mut v = Vec::new();
    let lease = Duration::from_secs_f64(LEASE);
    for (ci, c) in cuts.iter().enumerate() {
        let overlaps = |a: Duration, b: Duration| a < c.until && c.from < b;
        let alone = cuts
            .iter()
            .enumerate()
            .all(|(i, o)| i == ci || !overlaps(o.from, o.until + lease))
            && restarts
                .iter()
                .all(|x| !overlaps(x.at, x.at + x.down + lease));
        if !alone || c.until <= c.from + lease {
            continue;
        }
        let rest: BTreeSet<AgentId> = (1..=n)
            .map(|i| AgentId(format!("robot{i}")))
            .filter(|a| !c.side.contains(a))
            .collect();
        let mut silent: Vec<&BTreeSet<AgentId>> = Vec::new();
        if minority(&c.side, n) {
            silent.push(&c.side);
        }
        if !c.one_way && minority(&rest, n) {
            silent.push(&rest);
        }
        let fence_by = r
            .executions
            .iter()
            .filter(|e| e.outcome != Outcome::AlreadyDone);
        for e in fence_by {
            if !silent.iter().any(|s| s.contains(&e.agent)) || !e.agent.0.starts_with("robot") {
                continue;
            }
            let (start, end) = (e.start.0 as f64 * 1e-9, e.end.0 as f64 * 1e-9);
            let (from, until) = (c.from.as_secs_f64(), c.until.as_secs_f64());
            if start >= from + LEASE && start < until {
                v.push(format!(
                    "{} started {:?} at {start:.2}s in a minority cut {from:.2}-{until:.2}s",
                    e.agent, e.node
                ));
            }
            if start < from + LEASE && end > from + LEASE + 1e-9 && end > start {
                v.push(format!(
                    "{} still on {:?} until {end:.2}s, cut at {from:.2}s",
                    e.agent, e.node
                ));
            }
        }
    }
    v
}

/// 400 cases per property (1 200 runs) unless PROPTEST_CASES says otherwise.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(400)
}

fn robots(n: usize) -> Vec<(AgentId, AgentKind)> {
    (1..=n)
        .map(|i| (AgentId(format!("robot{i}")), AgentKind::Robot))
        .collect()
}

/// Random step-by-step models of `humans` people: each step after each other (and from rest)
/// takes a duration drawn from `range`, with a random nearness.
fn person_models(
    tree: &FlatTree,
    humans: usize,
    range: (f64, f64),
    seed: u64,
) -> BTreeMap<AgentId, PersonModel> {
    let mut rng = Rng::new(seed);
    let steps = &tree.behaviors;
    (1..=humans)
        .map(|i| {
            let mut m = PersonModel {
                pause: rng.range_f64(0.0, 1.0),
                start: rng.range_f64(0.0, 2.0),
                home: rng.range_f64(0.5, 5.0),
                ..PersonModel::default()
            };
            for n in steps {
                for after in std::iter::once(None).chain(steps.iter().map(|a| Some(*a))) {
                    m.durations
                        .insert((*n, after), rng.range_f64(range.0, range.1));
                    m.reach.insert((*n, after), rng.range_f64(0.0, 1.0));
                }
            }
            (AgentId(format!("human{i}")), m)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn robot_teams_keep_every_invariant(
        t in arb_tree(true), n in 1usize..=8, link in link(), seed in any::<u64>(), dmin in 0.5f64..4.0, dspread in 0.0f64..6.0,
    ) {
        prop_assume!(validate(&t).is_ok());
        let has_hold = t.behaviors().iter().any(|b| b.action == Action::Hold);
        let n = if has_hold { n.max(2) } else { n };
        let tree = Arc::new(FlatTree::new(&t));
        let cfg = SimConfig { seed, link, duration: (dmin, dmin + dspread), ..SimConfig::default() };
        let r = simulate(&tree, &robots(n), &cfg).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(r.completed, "{} with {n} robots did not finish", tree.canonical);
        prop_assert!(r.violations.is_empty(), "{}: {:?}", tree.canonical, r.violations);
    }

    #[test]
    fn killed_robots_work_is_finished_by_the_others(
        t in arb_tree(false), n in 3usize..=7, kills in 1usize..=3, link in link(), seed in any::<u64>(), at in 0.0f64..20.0,
    ) {
        let tree = Arc::new(FlatTree::new(&t));
        // A majority must live (a killed robot cannot be told from a cut-off one).
        let kills = kills.min((n - 1) / 2);
        let cfg = SimConfig {
            seed,
            link,
            kills: (1..=kills).map(|i| (AgentId(format!("robot{i}")), Duration::from_secs_f64(at + i as f64))).collect(),
            perception: Some(Duration::from_millis(300)),
            ..SimConfig::default()
        };
        let r = simulate(&tree, &robots(n), &cfg).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(r.completed, "{} with {n} robots, {kills} killed, did not finish", tree.canonical);
        prop_assert!(r.violations.is_empty(), "{}: {:?}", tree.canonical, r.violations);
        for e in r.executions.iter().filter(|e| e.outcome == Outcome::Killed) {
            prop_assert!(r.executions.iter().any(|x| x.node == e.node && x.outcome == Outcome::Done && x.agent != e.agent)
                || r.executions.iter().all(|x| x.node != e.node || x.outcome != Outcome::Done),
                "killed work on {} neither redone nor dropped with its OR branch", tree.label(e.node));
        }
    }

    /// Without a majority alive the survivors start nothing once the kills are detectable (a
    /// lease), and stop what they were doing within it.
    #[test]
    fn survivors_without_a_majority_start_nothing(
        t in arb_tree(false), n in 2usize..=6, link in link(), seed in any::<u64>(), at in 0.0f64..10.0,
    ) {
        let tree = Arc::new(FlatTree::new(&t));
        let kills = n.div_ceil(2);
        let cfg = SimConfig {
            seed,
            link,
            kills: (1..=kills).map(|i| (AgentId(format!("robot{i}")), Duration::from_secs_f64(at))).collect(),
            max_time: Some(Duration::from_secs_f64(at + 6.0 * LEASE)),
            ..SimConfig::default()
        };
        let r = simulate(&tree, &robots(n), &cfg).map_err(|e| TestCaseError::fail(e.to_string()))?;
        for e in r.executions.iter().filter(|e| e.outcome != Outcome::AlreadyDone) {
            let (start, end) = (e.start.as_secs_f64(), e.end.as_secs_f64());
            prop_assert!(start < at + LEASE, "{} started at {start:.2}s, a majority was killed at {at:.2}s", e.agent);
            prop_assert!(end <= at + LEASE + 1e-9 || e.outcome == Outcome::Killed || end < at,
                "{} worked until {end:.2}s, a majority was killed at {at:.2}s", e.agent);
        }
    }

    /// Partitions of random length (0..3 leases) with random sides, one-way cuts, restarts
    /// under the same name, duplicated, lost and reordered messages, 2-8 robots and 0-2
    /// people: every invariant holds, the run finishes after the heal, and the minority side
    /// of a cut starts nothing once it is detectable and stops within the lease.
    #[test]
    fn partitions_and_restarts_keep_every_invariant(
        (t, n, people, cuts, restarts) in (arb_tree(false), 2usize..=8, 0usize..=2)
            .prop_flat_map(|(t, n, people)| (Just(t), Just(n), Just(people), cuts(n), restarts(n))),
        link in link(), seed in any::<u64>(), yes in 0.0f64..1.0,
    ) {
        let tree = Arc::new(FlatTree::new(&t));
        let mut agents = robots(n);
        agents.extend((1..=people).map(|i| (AgentId(format!("human{i}")), AgentKind::Human)));
        let cfg = SimConfig {
            seed,
            link,
            cuts: cuts.clone(),
            restarts: restarts.clone(),
            // Long enough that work is under way when a cut comes.
            duration: (3.0, 8.0),
            perception: Some(Duration::from_millis(300)),
            dialogue: DialoguePolicy::Random(yes),
            ..SimConfig::default()
        };
        let r = simulate(&tree, &agents, &cfg).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(r.completed, "{} with {n} robots, {people} people, cuts {cuts:?}, restarts {restarts:?}: not finished", tree.canonical);
        prop_assert!(r.violations.is_empty(), "{}: {:?}", tree.canonical, r.violations);
        let m = minority_violations(&r, &cuts, &restarts, n);
        prop_assert!(m.is_empty(), "{}: {m:?}", tree.canonical);
    }

    /// The time-aware allocation only changes what robots claim and when: random trees, team
    /// sizes, per-agent speeds (durations drawn per agent and behavior over a wide range),
    /// loss and dialogue answers keep every invariant, and every run finishes (a robot left
    /// work for a person who never takes it takes it itself after the bounded wait).
    #[test]
    fn time_aware_teams_keep_every_invariant(
        t in arb_tree(true), robots_n in 1usize..=3, humans in 0usize..=2, link in link(), seed in any::<u64>(),
        // At least 2 s per behavior, as in the test above: a person who does not look and a
        // robot that finishes before the person's state reaches it (delays, loss) both do the
        // step whatever the allocation (seen with 0.6 s robots).
        dmin in 2.0f64..4.0, dspread in 0.0f64..8.0, notices in 0.0f64..1.0, yes in 0.0f64..1.0,
        prior in 0.5f64..6.0, modelled in any::<bool>(),
    ) {
        prop_assume!(validate(&t).is_ok());
        let has_hold = t.behaviors().iter().any(|b| b.action == Action::Hold);
        let robots_n = if has_hold { robots_n.max(2) } else { robots_n };
        let tree = Arc::new(FlatTree::new(&t));
        let mut agents = robots(robots_n);
        agents.extend((1..=humans).map(|i| (AgentId(format!("human{i}")), AgentKind::Human)));
        let cfg = SimConfig {
            seed, link, duration: (dmin, dmin + dspread), human_notices: notices,
            dialogue: DialoguePolicy::Random(yes),
            time_aware: Some(AllocationConfig {
                person_prior: prior,
                // People told of step by step (durations and nearness that need not match
                // what they do): the rollouts let them choose their own steps.
                models: if modelled { person_models(&tree, humans, (dmin, dmin + dspread), seed) } else { Default::default() },
                ..AllocationConfig::default()
            }),
            ..SimConfig::default()
        };
        let r = simulate(&tree, &agents, &cfg).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(r.completed, "{} did not finish", tree.canonical);
        prop_assert!(r.violations.is_empty(), "{}: {:?}", tree.canonical, r.violations);
    }

    #[test]
    fn people_and_robots_keep_every_invariant(
        t in arb_tree(false), robots_n in 1usize..=3, humans in 1usize..=2, link in link(), seed in any::<u64>(),
        notices in 0.0f64..1.0, yes in 0.0f64..1.0, answer_ms in prop_oneof![Just(0u64), 0u64..3000],
    ) {
        let tree = Arc::new(FlatTree::new(&t));
        let mut agents = robots(robots_n);
        agents.extend((1..=humans).map(|i| (AgentId(format!("human{i}")), AgentKind::Human)));
        // A person slow to answer may move on first: the question outlives the overlap.
        let cfg = SimConfig {
            seed, link, human_notices: notices, dialogue: DialoguePolicy::Random(yes),
            answer_delay: Duration::from_millis(answer_ms), ..SimConfig::default()
        };
        let r = simulate(&tree, &agents, &cfg).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(r.completed, "{} did not finish", tree.canonical);
        prop_assert!(r.violations.is_empty(), "{}: {:?}", tree.canonical, r.violations);
    }
}

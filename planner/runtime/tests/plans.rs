//! Robots tell each other their plans (`PeerMessage::plan`): what each expects every behavior
//! it can do to take it. A teammate choosing by expected finish times weighs the plan it heard
//! instead of assuming the peer is as fast as itself, which is how `teamtree agent` processes
//! on a lab network learn what the twin's in-process robots are told.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::Time;
use teamtree_runtime::{
    Agent, AgentConfig, AgentEvent, AgentId, PeerMessage, RobotYields, Status, PLAN_EVERY,
};
use teamtree_tree::{parse, FlatTree, NodeId};

const TREE: &str = "((PLACE cup)THEN(PLACE tea))";

fn robot(tree: &Arc<FlatTree>, name: &str, secs: f64) -> Agent {
    let team: BTreeSet<AgentId> = [AgentId::new("a"), AgentId::new("b")].into();
    let mut r = Agent::new(
        AgentConfig {
            team: Some(team),
            ..AgentConfig::robot(name)
        },
        tree.clone(),
    );
    for b in &tree.behaviors {
        r.set_duration(*b, Some(secs));
    }
    r
}

fn at(ms: u64) -> Time {
    Time::ZERO + Duration::from_millis(ms)
}

/// Ticks both every 50 ms until `end`, delivering every message (`tell`: whether messages
/// keep their plans); the messages each sent, and the plans each heard.
struct Run {
    sent: Vec<(Time, PeerMessage)>,
    heard: Vec<Heard>,
}

/// (who heard it, whose plan, the plan).
type Heard = (AgentId, AgentId, Vec<(NodeId, f64)>);

fn run(a: &mut Agent, b: &mut Agent, from: u64, end: u64, tell: bool) -> Run {
    let mut out = Run {
        sent: Vec::new(),
        heard: Vec::new(),
    };
    let mut ms = from;
    while ms <= end {
        let now = at(ms);
        a.tick(now, &mut RobotYields);
        b.tick(now, &mut RobotYields);
        let (ma, mb) = (a.take_outbox(), b.take_outbox());
        let told = |m: PeerMessage| PeerMessage {
            plan: if tell { m.plan } else { Vec::new() },
            ..m
        };
        if let Some(m) = ma {
            out.sent.push((now, m.clone()));
            b.receive(told(m), now);
        }
        if let Some(m) = mb {
            out.sent.push((now, m.clone()));
            a.receive(told(m), now);
        }
        for r in [&mut *a, &mut *b] {
            let id = r.id().clone();
            for (_, e) in r.take_events() {
                if let AgentEvent::PeerPlan { peer, plan } = e {
                    out.heard.push((id.clone(), peer, plan));
                }
            }
        }
        ms += 50;
    }
    out
}

fn working_on(r: &Agent) -> Option<NodeId> {
    match r.status() {
        Status::Working { node, .. } => Some(node),
        _ => None,
    }
}

#[test]
fn a_slower_robot_that_hears_a_faster_ones_plan_leaves_it_the_first_step() {
    let tree = Arc::new(FlatTree::new(&parse(TREE).expect("tree")));
    let cup = tree.behaviors[0];
    // "a" decides first (idle robots decide in id order) and takes 8 s a step; "b" takes 3 s.
    let (mut a, mut b) = (robot(&tree, "a", 8.0), robot(&tree, "b", 3.0));
    run(&mut a, &mut b, 0, 2000, true);
    assert_eq!(working_on(&b), Some(cup), "the faster robot takes the cup");
    assert_eq!(working_on(&a), None, "the slower one leaves it");
    // Told nothing, "a" takes "b" to be as slow as itself and goes first.
    let (mut a, mut b) = (robot(&tree, "a", 8.0), robot(&tree, "b", 3.0));
    run(&mut a, &mut b, 0, 2000, false);
    assert_eq!(
        working_on(&a),
        Some(cup),
        "without plans the first to decide takes it"
    );
}

#[test]
fn a_plan_is_told_when_it_changes_and_twice_a_lease_not_on_every_heartbeat() {
    let tree = Arc::new(FlatTree::new(&parse(TREE).expect("tree")));
    let (mut a, mut b) = (robot(&tree, "a", 8.0), robot(&tree, "b", 3.0));
    let lease = AgentConfig::robot("a").lease;
    let every = lease.div_f64(PLAN_EVERY);
    let end = 3 * lease.as_millis() as u64;
    let r = run(&mut a, &mut b, 0, end, true);
    let from_a: Vec<&(Time, PeerMessage)> = r
        .sent
        .iter()
        .filter(|(_, m)| m.from.as_str() == "a")
        .collect();
    let with_plan: Vec<Time> = from_a
        .iter()
        .filter(|(_, m)| !m.plan.is_empty())
        .map(|(t, _)| *t)
        .collect();
    assert_eq!(
        with_plan.first().copied(),
        from_a.first().map(|(t, _)| *t),
        "the first tells it"
    );
    assert!(
        with_plan.len() < from_a.len() / 2,
        "{} of {} messages carry the plan",
        with_plan.len(),
        from_a.len()
    );
    for w in with_plan.windows(2) {
        let gap = w[1].saturating_sub(w[0]);
        assert!(gap >= every, "told again after {gap:?}");
        assert!(
            gap <= every + Duration::from_millis(300),
            "silent for {gap:?}"
        );
    }
    let (_, first) = from_a[0];
    let tea = tree.behaviors[1];
    assert_eq!(first.plan, vec![(tree.behaviors[0], 8.0), (tea, 8.0)]);
    // Heard once each way: repeating the same plan is no news.
    let heard_by_b: Vec<_> = r
        .heard
        .iter()
        .filter(|(by, _, _)| by.as_str() == "b")
        .collect();
    assert_eq!(heard_by_b.len(), 1, "{heard_by_b:?}");
    assert_eq!(heard_by_b[0].2, first.plan);
    // A new plan (the arm can no longer do the tea) goes in the next message and is news.
    a.set_duration(tea, None);
    let r = run(&mut a, &mut b, end + 50, end + 1000, true);
    let next = r
        .sent
        .iter()
        .find(|(_, m)| m.from.as_str() == "a")
        .map(|(_, m)| m.plan.clone());
    assert_eq!(next, Some(vec![(tree.behaviors[0], 8.0)]));
    let heard: Vec<_> = r
        .heard
        .iter()
        .filter(|(by, _, _)| by.as_str() == "b")
        .collect();
    assert_eq!(heard.len(), 1, "{heard:?}");
}

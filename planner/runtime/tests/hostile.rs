//! A garbled or hostile peer state with the right tree hash changes nothing: a claim or work
//! on a goal or on a node out of range, done bits past the tree, a plan for a goal or of no
//! duration, a seq from the future, a stranger, another tree. Each is refused with a reason,
//! and the agent decides as before.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::Time;
use teamtree_runtime::{
    Agent, AgentConfig, AgentEvent, AgentId, AgentKind, Claim, PeerMessage, RobotYields, Seen,
};
use teamtree_tree::{parse, FlatTree, NodeId};

const TREE: &str = "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))";

fn agent(tree: &Arc<FlatTree>, name: &str) -> Agent {
    let team: BTreeSet<AgentId> = [AgentId::new("a"), AgentId::new("b")].into();
    Agent::new(
        AgentConfig {
            team: Some(team),
            ..AgentConfig::robot(name)
        },
        tree.clone(),
    )
}

fn state(tree: &FlatTree, seq: u64) -> PeerMessage {
    PeerMessage {
        from: AgentId::new("b"),
        kind: AgentKind::Robot,
        tree_hash: tree.hash,
        incarnation: 1,
        seq,
        stamp: seq,
        seen: vec![Seen {
            agent: AgentId::new("a"),
            incarnation: 1,
            seq: 1,
        }],
        claim: None,
        working: None,
        done: vec![0],
        skills: vec![],
        grants: vec![],
        plan: Vec::new(),
    }
}

/// What `a` decides in three seconds with a real `b` beside it, when `bad` reaches `a` after
/// their first exchange; and what `a` then holds done.
fn run(tree: &Arc<FlatTree>, bad: Option<PeerMessage>) -> (Vec<String>, Vec<(NodeId, bool)>) {
    let (mut a, mut b) = (agent(tree, "a"), agent(tree, "b"));
    let mut log = Vec::new();
    let mut bad = bad;
    for k in 0..30u64 {
        let t = Time::ZERO + Duration::from_millis(100 * k);
        let da = a.tick(t, &mut RobotYields);
        b.tick(t, &mut RobotYields);
        log.extend(da.iter().map(|d| format!("{d:?}")));
        let (ma, mb) = (a.take_outbox(), b.take_outbox());
        if let Some(m) = ma {
            b.receive(m, t);
        }
        if let Some(m) = mb {
            a.receive(m, t);
        }
        if k == 1 {
            if let Some(m) = bad.take() {
                a.receive(m, t);
            }
        }
        for (_, e) in a.take_events() {
            if let AgentEvent::Refused { reason, .. } = e {
                log.push(format!("refused: {reason}"));
            }
        }
        b.take_events();
    }
    let done = tree.behaviors.iter().map(|n| (*n, a.is_done(*n))).collect();
    (log, done)
}

#[test]
fn garbled_states_are_refused_and_change_nothing() {
    let tree = Arc::new(FlatTree::new(&parse(TREE).expect("tree")));
    let (baseline, done0) = run(&tree, None);
    assert!(
        baseline.iter().any(|l| l.starts_with("Start")),
        "the agent starts something: {baseline:?}"
    );
    let goal = NodeId(0);
    let bad: Vec<(&str, PeerMessage)> = vec![
        (
            "work on a goal",
            PeerMessage {
                working: Some(goal),
                ..state(&tree, 100)
            },
        ),
        (
            "a claim out of range",
            PeerMessage {
                claim: Some(Claim {
                    node: NodeId(9_999),
                    potential: 1e9,
                    seq: 100,
                }),
                ..state(&tree, 100)
            },
        ),
        (
            "done bits past the tree",
            PeerMessage {
                done: vec![u64::MAX, u64::MAX],
                ..state(&tree, 100)
            },
        ),
        (
            "a seq from the future",
            PeerMessage {
                seq: u64::MAX,
                working: Some(tree.behaviors[0]),
                ..state(&tree, 100)
            },
        ),
        (
            "another tree",
            PeerMessage {
                tree_hash: tree.hash ^ 1,
                done: vec![u64::MAX],
                ..state(&tree, 100)
            },
        ),
        (
            "a plan for a goal",
            PeerMessage {
                plan: vec![(tree.behaviors[0], 1.0), (goal, 1.0)],
                ..state(&tree, 100)
            },
        ),
        (
            "a plan of no duration",
            PeerMessage {
                plan: vec![(tree.behaviors[0], f64::NAN)],
                ..state(&tree, 100)
            },
        ),
        (
            "a stranger",
            PeerMessage {
                from: AgentId::new("mallory"),
                working: Some(tree.behaviors[0]),
                ..state(&tree, 100)
            },
        ),
    ];
    for (what, m) in bad {
        let (log, done) = run(&tree, Some(m));
        assert!(
            log.iter().any(|l| l.starts_with("refused")),
            "{what} was not refused: {log:?}"
        );
        let decided: Vec<&String> = log.iter().filter(|l| !l.starts_with("refused")).collect();
        let base: Vec<&String> = baseline.iter().collect();
        assert_eq!(decided, base, "{what} changed what the agent decided");
        assert_eq!(done, done0, "{what} changed what is done");
    }
}

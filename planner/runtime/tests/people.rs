//! A robot beside a person of the team (a human member, as `teamtree agent --human` runs one):
//! what the robot's own camera shows of the person's work is left to the person's watcher while
//! they are on it, and a collision question outlives the overlap it was asked about.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::Time;
use teamtree_runtime::{
    Agent, AgentConfig, AgentEvent, AgentId, Collision, CollisionHook, CollisionResolution,
    Decision, Status, SETTLE,
};
use teamtree_tree::{parse, FlatTree, NodeId};

fn tree(s: &str) -> Arc<FlatTree> {
    Arc::new(FlatTree::new(&parse(s).expect("tree")))
}

fn team() -> BTreeSet<AgentId> {
    [AgentId::new("robot"), AgentId::new("human1")].into()
}

fn pair(t: &Arc<FlatTree>) -> (Agent, Agent) {
    let robot = Agent::new(
        AgentConfig {
            team: Some(team()),
            ..AgentConfig::robot("robot")
        },
        t.clone(),
    );
    let person = Agent::new(
        AgentConfig {
            team: Some(team()),
            ..AgentConfig::human("human1")
        },
        t.clone(),
    );
    (robot, person)
}

fn at(ms: u64) -> Time {
    Time::ZERO + Duration::from_millis(ms)
}

fn node(t: &FlatTree, label: &str) -> NodeId {
    *t.behaviors
        .iter()
        .find(|b| t.label(**b) == label)
        .expect("behavior")
}

/// Ticks both agents at `now` and delivers what each sent to the other; the robot's decisions.
fn step(
    robot: &mut Agent,
    person: &mut Agent,
    now: Time,
    hook: &mut dyn CollisionHook,
) -> Vec<Decision> {
    let decisions = robot.tick(now, hook);
    person.tick(now, &mut teamtree_runtime::RobotYields);
    if let Some(m) = robot.take_outbox() {
        person.receive(m, now);
    }
    if let Some(m) = person.take_outbox() {
        robot.receive(m, now);
    }
    decisions
}

/// Answers nothing until `answer_at`, then lets the robot go on; counts the turns asked.
struct AnswersAt {
    answer_at: Time,
    asked: usize,
}

impl CollisionHook for AnswersAt {
    fn on_collision(&mut self, c: &Collision) -> CollisionResolution {
        self.asked += 1;
        if c.at >= self.answer_at {
            CollisionResolution::RobotContinues
        } else {
            CollisionResolution::Pending
        }
    }
}

#[test]
fn the_robots_camera_leaves_a_placement_to_the_person_who_is_on_it() {
    let t = tree("((PLACE cup)THEN(PLACE tea))");
    let (mut robot, mut person) = pair(&t);
    let cup = node(&t, "PLACE cup");
    let mut hook = teamtree_runtime::RobotYields;
    // The person reaches for the cup before the robot has a claim granted.
    person.start_observed(cup, at(0));
    let mut ms = 0;
    let mut until =
        |robot: &mut Agent, person: &mut Agent, ms: &mut u64, end: u64, seen: &[NodeId]| {
            while *ms <= end {
                robot.observe_world(seen, at(*ms));
                step(robot, person, at(*ms), &mut hook);
                *ms += 50;
            }
        };
    until(&mut robot, &mut person, &mut ms, 500, &[]);
    // The robot's camera shows the cup at its target for longer than SETTLE while the
    // person's watcher still has them on it: not the robot's to confirm.
    let long = 500 + 3 * SETTLE.as_millis() as u64;
    until(&mut robot, &mut person, &mut ms, long, &[cup]);
    assert!(!robot.is_done(cup), "confirmed what the person is still on");
    assert!(!matches!(robot.status(), Status::Working { node, .. } if node == cup));
    // Their watcher lets go without a placement (it lost sight of it): the world is the
    // fallback and confirms it after SETTLE.
    person.stop_observed(at(ms), "out of view");
    let end = ms + 3 * SETTLE.as_millis() as u64;
    until(&mut robot, &mut person, &mut ms, end, &[cup]);
    assert!(
        robot.is_done(cup),
        "the world confirms once the person stops"
    );
}

#[test]
fn a_question_asked_outlives_the_overlap_and_its_answer_settles_it() {
    let t = tree("((PLACE cup)THEN(PLACE tea))");
    let (mut robot, mut person) = pair(&t);
    let cup = node(&t, "PLACE cup");
    let mut hook = AnswersAt {
        answer_at: at(4000),
        asked: 0,
    };
    let mut decisions = Vec::new();
    let mut ms = 0;
    while !matches!(robot.status(), Status::Working { node, .. } if node == cup) {
        assert!(ms < 3000, "the robot starts the cup");
        step(&mut robot, &mut person, at(ms), &mut hook);
        ms += 50;
    }
    // The person reaches for the cup the robot is on: the robot asks and holds still.
    person.start_observed(cup, at(ms));
    let found_by = ms + 200;
    while ms <= found_by {
        decisions.extend(step(&mut robot, &mut person, at(ms), &mut hook));
        ms += 50;
    }
    assert!(decisions.contains(&Decision::Pause(cup)), "{decisions:?}");
    // They move on before the answer is heard: the question is still out, the robot still
    // holds, and the dialogue is still asked.
    person.stop_observed(at(ms), "moved on");
    let asked = hook.asked;
    while ms < 3900 {
        decisions.extend(step(&mut robot, &mut person, at(ms), &mut hook));
        ms += 50;
    }
    assert!(!decisions.contains(&Decision::Resume(cup)), "{decisions:?}");
    assert!(
        hook.asked > asked + 10,
        "the question is polled after the person left"
    );
    // The answer comes: the robot goes on, and the collision is logged as found while both
    // were on the cup.
    while ms <= 4200 {
        decisions.extend(step(&mut robot, &mut person, at(ms), &mut hook));
        ms += 50;
    }
    assert!(decisions.contains(&Decision::Resume(cup)), "{decisions:?}");
    let collisions: Vec<(Time, Collision, CollisionResolution)> = robot
        .take_events()
        .into_iter()
        .filter_map(|(when, e)| match e {
            AgentEvent::Collision {
                collision,
                resolution,
            } => Some((when, collision, resolution)),
            _ => None,
        })
        .collect();
    assert_eq!(collisions.len(), 1, "{collisions:?}");
    let (when, c, r) = &collisions[0];
    assert_eq!(*r, CollisionResolution::RobotContinues);
    assert!(*when >= at(4000), "logged when it settled: {when:?}");
    assert!(
        c.at <= at(found_by),
        "found while both were on it: {:?}",
        c.at
    );
    assert!(matches!(robot.status(), Status::Working { node, .. } if node == cup));
}

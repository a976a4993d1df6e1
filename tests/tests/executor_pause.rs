//! A robot asked "Should I grab the cup?" holds still until the person answers (issue 15: a
//! pending dialogue pauses the robot). The arm executor on the kinematic twin, paused on its
//! way to the grasp and again while it carries the cup: the joints do not move while paused,
//! the cup stays in the gripper, and after each resume the PLACE goes on from where it
//! stopped and ends with the cup at its target.

use std::sync::Arc;
use std::time::Duration;

use teamtree::run::{arm_executor, kinematic_twin, Scenario, PLACED_WITHIN};
use teamtree_hal::{distance, Point, Time, World};
use teamtree_runtime::{ExecEnd, Executor};
use teamtree_sim::{Side, Twin, TwinWorld};
use teamtree_tree::{parse, FlatTree};

const DT: Duration = Duration::from_millis(10);

fn joints(twin: &dyn Twin) -> Vec<f64> {
    twin.arm(Side::Left)
        .joint_state()
        .expect("joint state")
        .positions
}

fn largest_change(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_paused_place_holds_the_arm_still_and_goes_on_from_where_it_stopped() {
    let yaml = r#"
tree: "((PLACE cup)THEN(PLACE apple))"
agents:
  robots: [{ name: left, arm: left }]
objects:
  - { name: cup, pose: [0.0, 0.30, 0.04], target: [-0.05, 0.15, 0.04] }
  - { name: apple, pose: [0.05, 0.35, 0.04], target: [0.05, 0.25, 0.04] }
"#;
    let s = Scenario::parse(yaml, "inline").expect("scenario");
    let twin: Arc<dyn Twin> = Arc::new(kinematic_twin(&s).expect("twin"));
    let world: Arc<dyn World> = Arc::new(TwinWorld::new(twin.clone()));
    let mut exec =
        arm_executor("left", Side::Left, twin.as_ref(), world.clone(), &s).expect("executor");
    let tree = FlatTree::new(&parse("((PLACE cup)THEN(PLACE apple))").expect("tree"));
    let cup = tree.find_object("cup").expect("cup");
    let behavior = tree.node(cup).behavior().expect("a behavior").clone();

    let mut t = Time::ZERO;
    let step = |t: &mut Time| {
        twin.step(DT).expect("step");
        *t = *t + DT;
    };
    let started = exec.start(cup, &behavior, t).expect("start");
    let planned = started
        .trajectory
        .and_then(|p| p.points.last().map(|q| q.time_from_start))
        .expect("a planned trajectory");
    // Where the cup is, in the table frame the targets are given in.
    let cup_at = || -> Point { world.object("cup").expect("cup").position };
    let cup_start = cup_at();

    // Pause 1: on the way to the grasp. Pause 2: later, once the cup has left the table.
    let mut pauses = Vec::new();
    let mut lifted = false;
    let end = loop {
        assert!(t < Time::from_secs_f64(120.0), "the PLACE never ended");
        step(&mut t);
        if let Some(end) = exec.poll(t).expect("poll") {
            break end;
        }
        let moved = distance(cup_at(), cup_start);
        let due = match pauses.len() {
            0 => t >= Time::from_secs_f64(1.0),
            1 => {
                lifted |= moved > 0.05;
                lifted
            }
            _ => false,
        };
        if !due {
            continue;
        }
        exec.pause(t).expect("pause");
        let (q0, c0) = (joints(twin.as_ref()), cup_at());
        for _ in 0..300 {
            step(&mut t);
            assert_eq!(exec.poll(t).expect("poll"), None, "it ended while paused");
        }
        let (q1, c1) = (joints(twin.as_ref()), cup_at());
        assert!(
            largest_change(&q0, &q1) < 1e-9,
            "pause {}: the joints moved by {:.4} rad while paused",
            pauses.len() + 1,
            largest_change(&q0, &q1)
        );
        assert!(distance(c0, c1) < 1e-9, "the cup moved while paused");
        exec.resume(t).expect("resume");
        pauses.push((moved, t));
    };
    assert_eq!(pauses.len(), 2, "both pauses happened: {pauses:?}");
    assert!(
        pauses[0].0 < 1e-9,
        "the first pause came before the grasp: {pauses:?}"
    );
    assert_eq!(end, ExecEnd::Done(cup), "{end:?}");
    let target = s.targets()["cup"];
    let error = distance(cup_at(), target);
    assert!(
        error <= PLACED_WITHIN,
        "the cup ended {:.1} mm from its target",
        error * 1e3
    );
    // The two 3 s pauses add to the motion, nothing is skipped.
    assert!(
        t.saturating_sub(Time::ZERO) >= planned + Duration::from_secs(6),
        "done at {t} with {planned:?} planned and 6 s of pauses"
    );
}

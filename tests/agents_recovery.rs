//! A peer killed over DDS: three `teamtree agent` processes share one task in a loopback-only
//! network namespace; the one that starts a behavior of the AND step first is killed with
//! SIGKILL while it works on it. The others must expire it (the lease), take its behavior and
//! finish the task: every behavior done exactly once, THEN order kept, nobody on one behavior
//! at the same time (the runtime's invariants, checked on the agents' printed time lines).
//!
//! Then the killed agent is started again under the same name (a new incarnation): its
//! messages are not dropped as stale, the others' acknowledgements of its old messages do not
//! count for its new claims, and it waits out its grace before granting anything; it rejoins,
//! sees the task done and exits 0, and still nothing is done twice.
//!
//! The recovery time (kill -> behavior taken by another -> task done) is printed as FIGURES;
//! nothing here asserts a duration.

mod agents;

use std::sync::Arc;
use std::time::Duration;

use agents::{parse, Spec, Team};
use teamtree_drivers::netns::isolate;
use teamtree_tree::FlatTree;

const TREE: &str =
    "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)AND(PLACE milk)AND(PLACE spoon))THEN(PLACE tray))";

#[test]
fn a_killed_peer_s_behavior_is_taken_over_and_the_task_completes() {
    if !isolate("a_killed_peer_s_behavior_is_taken_over_and_the_task_completes") {
        return;
    }
    let tree = Arc::new(FlatTree::new(
        &teamtree_tree::load(TREE, "<test>").expect("tree"),
    ));
    let names = ["robot1", "robot2", "robot3"];
    let specs: Vec<Spec> = names
        .iter()
        .enumerate()
        .map(|(i, n)| Spec {
            name: n.to_string(),
            prefix: Vec::new(),
            args: [
                "--tree",
                TREE,
                "--domain",
                "51",
                "--only-network",
                "127.0.0.1",
                "--team",
                &names.join(","),
                "--durations",
                "2..3",
                "--seed",
                &(i + 1).to_string(),
                "--max-time",
                "90",
                "--linger",
                "2",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        })
        .collect();
    let mut team = Team::start(&specs);
    // The first start of a behavior after the first step: kill its agent at once (mid-task;
    // every behavior lasts at least 2 s).
    let first_and = team.wait_for(Duration::from_secs(60), |l| {
        parse(&l.text, names[l.agent])
            .and_then(|(_, rest)| rest.strip_prefix("started "))
            .is_some_and(|b| b != "PLACE cup")
    });
    let Some(first_and) = first_and else {
        team.dump();
        panic!("nobody started the AND step");
    };
    let victim = first_and.agent;
    let behavior = parse(&first_and.text, names[victim])
        .and_then(|(_, r)| r.strip_prefix("started "))
        .expect("a started line")
        .to_string();
    let killed_at = std::time::Instant::now();
    team.kill(victim);
    // Someone else starts the victim's behavior once its lease has run out.
    let taken = team.wait_for(Duration::from_secs(60), |l| {
        l.agent != victim && l.text.ends_with(&format!("started {behavior}"))
    });
    // The same process again, under the same name, while the others still work.
    let again = team.spawn(&specs[victim]);
    let codes = team.finish(Duration::from_secs(90));
    team.dump();
    let Some(taken) = taken else {
        panic!("nobody took over {behavior} from {}", names[victim]);
    };
    assert_eq!(
        codes[again],
        Some(0),
        "the restarted {} did not finish",
        names[victim]
    );
    assert!(
        team.lines_of(again)
            .any(|l| l.ends_with(&format!("{} task done", names[victim]))),
        "the restarted {} never saw the task done",
        names[victim]
    );
    let survivors: Vec<usize> = (0..names.len()).filter(|i| *i != victim).collect();
    for &i in &survivors {
        assert_eq!(codes[i], Some(0), "{} did not finish", names[i]);
        assert!(
            team.lines_of(i)
                .any(|l| l.ends_with(&format!("{} peer {} expired", names[i], names[victim]))),
            "{} never expired the killed {}",
            names[i],
            names[victim]
        );
    }
    let expired_at = team
        .lines
        .iter()
        .find(|l| l.text.ends_with(&format!("peer {} expired", names[victim])))
        .map(|l| l.at)
        .expect("an expiry line");
    let done_at = survivors
        .iter()
        .filter_map(|&i| {
            team.lines
                .iter()
                .find(|l| l.agent == i && l.text.ends_with("task done"))
                .map(|l| l.at)
        })
        .max()
        .expect("a survivor saw the task done");
    let finished = agents::finished_counts(&team);
    assert!(
        finished.values().all(|by| by.len() == 1),
        "a behavior finished twice: {finished:?}"
    );
    assert_eq!(
        finished.get(&behavior).map(Vec::as_slice),
        Some([names[taken.agent].to_string()].as_slice()),
        "{behavior} is finished once, by the agent that took it over"
    );
    let violations = agents::violations(&team, &tree, true);
    assert!(violations.is_empty(), "violations: {violations:#?}");
    println!(
        "FIGURES: killed {} on {behavior}; expired by a peer after {:.2} s; {behavior} taken over by {} after {:.2} s; task done {:.2} s after the kill",
        names[victim],
        expired_at.duration_since(killed_at).as_secs_f64(),
        names[taken.agent],
        taken.at.duration_since(killed_at).as_secs_f64(),
        done_at.duration_since(killed_at).as_secs_f64()
    );
}

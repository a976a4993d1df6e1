//! Teams finishing tasks on the abstract runtime, with the invariants checked on what happened.

use std::sync::Arc;
use std::time::Duration;

use teamtree_runtime::{
    simulate, AgentId, AgentKind, DialoguePolicy, LinkConfig, Outcome, SimConfig, SimReport,
};
use teamtree_tree::{parse, FlatTree};

fn tree(s: &str) -> Arc<FlatTree> {
    Arc::new(FlatTree::new(&parse(s).expect("valid tree")))
}

fn robots(n: usize) -> Vec<(AgentId, AgentKind)> {
    (1..=n)
        .map(|i| (AgentId(format!("robot{i}")), AgentKind::Robot))
        .collect()
}

fn run(t: &Arc<FlatTree>, agents: &[(AgentId, AgentKind)], cfg: &SimConfig) -> SimReport {
    let r = simulate(t, agents, cfg).expect("valid team");
    assert!(
        r.violations.is_empty(),
        "violations: {:#?}\nlog: {:#?}",
        r.violations,
        r.log
    );
    r
}

const TEA: &str = "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)AND(PLACE spoon)))";

#[test]
fn two_robots_share_the_tea_task_in_order() {
    let t = tree(TEA);
    let r = run(&t, &robots(2), &SimConfig::default());
    assert!(r.completed);
    let done: Vec<_> = r
        .executions
        .iter()
        .filter(|e| e.outcome == Outcome::Done)
        .collect();
    assert_eq!(done.len(), 4);
    let cup = done
        .iter()
        .find(|e| t.label(e.node) == "PLACE cup")
        .expect("cup placed");
    assert!(
        done.iter()
            .filter(|e| e.node != cup.node)
            .all(|e| e.start >= cup.end),
        "THEN: cup first"
    );
    assert!(
        r.agents.iter().all(|a| a.behaviors_done >= 1),
        "no fixed allocation, both work: {:?}",
        r.agents
    );
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let t = tree(TEA);
    let cfg = SimConfig {
        link: LinkConfig {
            loss: 0.2,
            ..LinkConfig::default()
        },
        seed: 9,
        ..SimConfig::default()
    };
    let a = run(&t, &robots(3), &cfg);
    let b = run(&t, &robots(3), &cfg);
    assert_eq!(a.executions, b.executions);
    assert_eq!(a.log, b.log);
    let c = run(&t, &robots(3), &SimConfig { seed: 10, ..cfg });
    assert_ne!(a.log, c.log, "another seed, another run");
}

#[test]
fn an_or_completes_exactly_one_alternative_across_the_team() {
    let t = tree("(((PLACE a)THEN(PLACE b))OR((PLACE c)AND(PLACE d))OR(PLACE e))");
    for seed in 0..20 {
        let r = run(
            &t,
            &robots(3),
            &SimConfig {
                seed,
                ..SimConfig::default()
            },
        );
        assert!(r.completed);
        let done: Vec<String> = r
            .executions
            .iter()
            .filter(|e| e.outcome == Outcome::Done)
            .map(|e| t.label(e.node))
            .collect();
        let alternatives = [
            done.contains(&"PLACE a".to_string()),
            done.contains(&"PLACE c".to_string()),
            done.contains(&"PLACE e".to_string()),
        ];
        assert_eq!(
            alternatives.iter().filter(|x| **x).count(),
            1,
            "seed {seed}: {done:?}"
        );
    }
}

#[test]
fn a_hold_lasts_until_its_siblings_are_done() {
    let t = tree("((HOLD frame)WHILE((PLACE leg1)THEN(PLACE leg2)))");
    let r = run(&t, &robots(2), &SimConfig::default());
    assert!(r.completed);
    let hold = r
        .executions
        .iter()
        .find(|e| t.label(e.node) == "HOLD frame" && e.outcome == Outcome::Done)
        .expect("held");
    let legs: Vec<_> = r
        .executions
        .iter()
        .filter(|e| t.label(e.node).starts_with("PLACE leg"))
        .collect();
    assert!(
        legs.iter()
            .all(|l| l.agent != hold.agent && l.start >= hold.start && l.end <= hold.end),
        "{:?} {:?}",
        hold,
        legs
    );
}

#[test]
fn a_killed_robots_unfinished_work_is_done_by_the_others() {
    let t = tree("((PLACE a)AND(PLACE b)AND(PLACE c)AND(PLACE d)AND(PLACE e)AND(PLACE f))");
    let cfg = SimConfig {
        kills: vec![(AgentId::new("robot1"), Duration::from_secs(3))],
        perception: Some(Duration::from_millis(500)),
        duration: (4.0, 6.0),
        ..SimConfig::default()
    };
    let r = run(&t, &robots(3), &cfg);
    assert!(r.completed);
    let killed: Vec<_> = r
        .executions
        .iter()
        .filter(|e| e.outcome == Outcome::Killed)
        .collect();
    assert_eq!(killed.len(), 1, "robot1 was mid-behavior at 3 s");
    let redone = r
        .executions
        .iter()
        .find(|e| e.node == killed[0].node && e.outcome == Outcome::Done)
        .expect("someone finished it");
    assert_ne!(redone.agent, AgentId::new("robot1"));
    assert!(r
        .log
        .iter()
        .any(|l| l.text.contains("lost contact with robot1")));
}

#[test]
fn heavy_loss_and_reordering_break_no_invariant() {
    let t = tree("(((PLACE a)AND(PLACE b))THEN((PLACE c)OR(PLACE d))THEN((PLACE e)AND(PLACE f)AND(PLACE g)))");
    let link = LinkConfig {
        delay_min: Duration::from_millis(5),
        delay_max: Duration::from_millis(400),
        loss: 0.3,
        duplicate: 0.1,
    };
    for seed in 0..10 {
        let r = run(
            &t,
            &robots(4),
            &SimConfig {
                seed,
                link,
                ..SimConfig::default()
            },
        );
        assert!(r.completed, "seed {seed}");
    }
}

#[test]
fn a_person_who_keeps_the_object_makes_the_robot_yield() {
    let t = tree("((PLACE cup)AND(PLACE teapot)AND(PLACE apple)AND(PLACE burger)AND(PLACE plate)AND(PLACE fork))");
    let agents = vec![
        (AgentId::new("robot1"), AgentKind::Robot),
        (AgentId::new("human1"), AgentKind::Human),
    ];
    let mut any = 0;
    for seed in 0..30 {
        let cfg = SimConfig {
            seed,
            human_notices: 0.0,
            dialogue: DialoguePolicy::KeepIt,
            ..SimConfig::default()
        };
        let r = run(&t, &agents, &cfg);
        assert!(r.completed);
        for (c, _) in &r.collisions {
            any += 1;
            let robot_exec = r
                .executions
                .iter()
                .find(|e| e.agent == c.robot && e.node == c.robot_node && e.end >= c.at)
                .expect("robot was on it");
            assert_eq!(robot_exec.outcome, Outcome::Aborted, "the robot yields");
            assert!(
                r.executions.iter().any(|e| e.agent == c.human
                    && e.node == c.human_node
                    && e.outcome == Outcome::Done),
                "the person finishes it"
            );
        }
    }
    assert!(
        any > 0,
        "people who never look at the robot collide with it"
    );
}

#[test]
fn a_person_who_says_yes_moves_on() {
    let t = tree("((PLACE cup)AND(PLACE teapot)AND(PLACE apple)AND(PLACE burger)AND(PLACE plate)AND(PLACE fork))");
    let agents = vec![
        (AgentId::new("robot1"), AgentKind::Robot),
        (AgentId::new("human1"), AgentKind::Human),
    ];
    let mut any = 0;
    for seed in 0..30 {
        let cfg = SimConfig {
            seed,
            human_notices: 0.0,
            dialogue: DialoguePolicy::LetRobot,
            ..SimConfig::default()
        };
        let r = run(&t, &agents, &cfg);
        for (c, _) in &r.collisions {
            any += 1;
            let done = r
                .executions
                .iter()
                .find(|e| e.node == c.robot_node && e.outcome == Outcome::Done)
                .expect("done");
            assert_eq!(done.agent, c.robot, "the robot places it");
        }
    }
    assert!(any > 0);
}

#[test]
fn every_agent_records_every_nodes_timeline_ending_done() {
    let t = tree(TEA);
    let r = run(&t, &robots(2), &SimConfig::default());
    for (agent, changes) in &r.timelines {
        for id in 0..t.len() {
            let node = teamtree_tree::NodeId(id as u32);
            let mine: Vec<_> = changes
                .iter()
                .filter(|(_, n, _)| *n == node)
                .map(|(_, _, s)| *s)
                .collect();
            assert_eq!(
                mine.last(),
                Some(&teamtree_runtime::Timeline::Done),
                "{agent}: {} ends {mine:?}",
                t.label(node)
            );
            assert!(
                mine.windows(2).all(|w| w[0] != w[1]),
                "only changes are recorded"
            );
        }
        // The root goal shows working while this agent works anywhere below it.
        let root: Vec<_> = changes
            .iter()
            .filter(|(_, n, _)| n.0 == 0)
            .map(|(_, _, s)| *s)
            .collect();
        assert!(
            root.contains(&teamtree_runtime::Timeline::Working),
            "{agent}: {root:?}"
        );
    }
}

const WIDE: &str = "((PLACE a)AND(PLACE b)AND(PLACE c)AND(PLACE d)AND(PLACE e)AND(PLACE f)AND(PLACE g)AND(PLACE h)AND(PLACE i)AND(PLACE j)AND(PLACE k)AND(PLACE l)AND(PLACE m)AND(PLACE n)AND(PLACE o)AND(PLACE p)AND(PLACE q)AND(PLACE r)AND(PLACE s)AND(PLACE t))";

fn secs(t: teamtree_hal::Time) -> f64 {
    t.as_secs_f64()
}

/// Cut robot1 and robot2 off from robot3..robot5 at 3 s until 20 s: the majority goes on
/// claiming and finishing work during the cut without waiting for the silent two; the two
/// stop what they were doing within the lease (fenced) and start nothing until the heal.
fn cut_two_of_five(one_way: bool) {
    let t = tree(WIDE);
    let side: std::collections::BTreeSet<AgentId> =
        [AgentId::new("robot1"), AgentId::new("robot2")].into();
    let cfg = SimConfig {
        duration: (4.0, 6.0),
        cuts: vec![teamtree_runtime::Cut {
            from: Duration::from_secs(3),
            until: Duration::from_secs(20),
            side: side.clone(),
            one_way,
        }],
        perception: Some(Duration::from_millis(300)),
        ..SimConfig::default()
    };
    let r = run(&t, &robots(5), &cfg);
    assert!(r.completed);
    let lease = 4.0;
    let during = |e: &&teamtree_runtime::Execution| {
        secs(e.start) >= 3.0 + lease && secs(e.start) < 20.0 && e.outcome == Outcome::Done
    };
    let majority_done = r
        .executions
        .iter()
        .filter(during)
        .filter(|e| !side.contains(&e.agent))
        .count();
    assert!(
        majority_done >= 4,
        "the majority finished {majority_done} behaviors during the cut: {:#?}",
        r.log
    );
    for e in r.executions.iter().filter(|e| side.contains(&e.agent)) {
        assert!(
            !(secs(e.start) >= 3.0 + lease && secs(e.start) < 20.0),
            "{} started {} at {:.2}s inside the cut",
            e.agent,
            t.label(e.node),
            secs(e.start)
        );
        if secs(e.start) < 3.0 + lease && secs(e.end) > 3.0 {
            assert!(
                secs(e.end) <= 3.0 + lease,
                "{} worked on {} until {:.2}s",
                e.agent,
                t.label(e.node),
                secs(e.end)
            );
        }
    }
    assert!(
        r.log
            .iter()
            .any(|l| side.contains(&l.agent) && l.text.contains("fenced")),
        "{:#?}",
        r.log
    );
    print_cut_figures(&r, &side, one_way, majority_done, &cfg);
}

/// The figures for a cut: how soon the minority fences, how soon the majority starts
/// new work, and what the protocol costs in messages (against the same run without the cut).
fn print_cut_figures(
    r: &SimReport,
    side: &std::collections::BTreeSet<AgentId>,
    one_way: bool,
    majority_done: usize,
    cfg: &SimConfig,
) {
    let cut = 3.0;
    let fenced: Vec<String> = side
        .iter()
        .filter_map(|a| {
            r.log
                .iter()
                .find(|l| &l.agent == a && secs(l.at) >= cut && l.text.contains("fenced"))
                .map(|l| format!("{a} {:.2} s", secs(l.at) - cut))
        })
        .collect();
    // From a majority robot's claim to its start, for claims made during the cut.
    let claim_to_start = |r: &SimReport, from: f64, until: f64| -> (f64, f64) {
        let mut claimed: std::collections::BTreeMap<(AgentId, String), f64> = Default::default();
        let mut waits = Vec::new();
        for l in r.log.iter().filter(|l| !side.contains(&l.agent)) {
            if let Some(what) = l.text.strip_prefix("claims   ") {
                let label = what.split(" (").next().unwrap_or_default().to_string();
                claimed.insert((l.agent.clone(), label), secs(l.at));
            } else if let Some(label) = l.text.strip_prefix("starts   ") {
                if let Some(c) = claimed.remove(&(l.agent.clone(), label.to_string())) {
                    if c >= from && c < until {
                        waits.push(secs(l.at) - c);
                    }
                }
            }
        }
        let mean = waits.iter().sum::<f64>() / waits.len().max(1) as f64;
        (mean, waits.iter().copied().fold(0.0, f64::max))
    };
    let (mean, max) = claim_to_start(r, cut, 20.0);
    let rate = |r: &SimReport| r.network.0 as f64 / 5.0 / secs(r.end);
    let calm = simulate(
        &tree(WIDE),
        &robots(5),
        &SimConfig {
            cuts: Vec::new(),
            ..cfg.clone()
        },
    )
    .expect("valid team");
    let (calm_mean, calm_max) = claim_to_start(&calm, cut, 20.0);
    println!(
        "FIGURES: {} cut of 2 of 5 robots at {cut} s: the minority fenced after {}; the majority's claims during the cut started {mean:.2} s (at most {max:.2} s) after they were made ({calm_mean:.2} s, at most {calm_max:.2} s, without the cut), and it finished {majority_done} behaviors during the cut; {:.2} messages per agent per second ({:.2} without the cut; the heartbeat alone is 4)",
        if one_way { "one-way" } else { "two-way" },
        fenced.join(", "),
        rate(r),
        rate(&calm),
    );
}

#[test]
fn the_majority_works_through_a_cut_and_the_minority_fences() {
    cut_two_of_five(false);
}

#[test]
fn a_robot_that_cannot_send_fences_though_it_hears_the_team() {
    cut_two_of_five(true);
}

/// A robot restarts under the same name mid-behavior: its new incarnation's messages are not
/// taken for stale ones, it waits out the grace, rejoins and works again; its lost work is
/// done once by someone.
#[test]
fn a_restarted_robot_rejoins_without_double_work() {
    let t = tree(WIDE);
    let cfg = SimConfig {
        duration: (3.0, 4.0),
        restarts: vec![teamtree_runtime::Restart {
            agent: AgentId::new("robot1"),
            at: Duration::from_secs(2),
            down: Duration::from_secs(1),
        }],
        perception: Some(Duration::from_millis(300)),
        ..SimConfig::default()
    };
    let r = run(&t, &robots(3), &cfg);
    assert!(r.completed);
    let killed: Vec<_> = r
        .executions
        .iter()
        .filter(|e| e.outcome == Outcome::Killed)
        .collect();
    assert_eq!(killed.len(), 1, "robot1 was mid-behavior at 2 s");
    assert!(
        r.executions
            .iter()
            .any(|e| e.agent == AgentId::new("robot1") && secs(e.start) > 3.0 + 4.0),
        "robot1 works again after its grace: {:#?}",
        r.log
    );
    assert!(r.log.iter().any(|l| l.text.contains("incarnation 2")));
}

/// Two robots without a witness: a split leaves neither a majority, so neither moves; with a
/// primary, the primary goes on alone.
#[test]
fn a_split_pair_stops_unless_one_is_primary() {
    let t = tree(WIDE);
    let side: std::collections::BTreeSet<AgentId> = [AgentId::new("robot1")].into();
    let cut = teamtree_runtime::Cut {
        from: Duration::from_secs(3),
        until: Duration::from_secs(40),
        side,
        one_way: false,
    };
    let base = SimConfig {
        duration: (4.0, 5.0),
        cuts: vec![cut],
        perception: Some(Duration::from_millis(300)),
        ..SimConfig::default()
    };
    let started_inside = |r: &SimReport, who: &str| {
        r.executions
            .iter()
            .filter(|e| e.agent == AgentId::new(who))
            .filter(|e| secs(e.start) >= 7.0 && secs(e.start) < 40.0)
            .count()
    };
    let r = run(&t, &robots(2), &base);
    assert_eq!(started_inside(&r, "robot1"), 0);
    assert_eq!(started_inside(&r, "robot2"), 0);
    assert!(r.completed, "after the heal the pair finishes");
    let r = run(
        &t,
        &robots(2),
        &SimConfig {
            primary: Some(AgentId::new("robot2")),
            ..base.clone()
        },
    );
    assert_eq!(started_inside(&r, "robot1"), 0);
    assert!(started_inside(&r, "robot2") >= 3, "{:#?}", r.log);
    // A witness (a voter without an arm) on robot2's side does the same without a primary.
    let mut team = robots(2);
    team.push((AgentId::new("witness"), AgentKind::Witness));
    let r = run(&t, &team, &base);
    assert!(r.completed);
    assert_eq!(started_inside(&r, "robot1"), 0);
    assert!(started_inside(&r, "robot2") >= 3, "{:#?}", r.log);
    assert!(r
        .executions
        .iter()
        .all(|e| e.agent != AgentId::new("witness")));
}

/// A robot cut off the moment it starts (the message that says so is lost): the others last
/// saw only its claim, yet they hold that behavior in doubt, and nobody does it twice though
/// nobody sees the world (seen over DDS before the fix: the cut host finished, another redid).
#[test]
fn a_robot_cut_off_as_it_starts_is_not_redone_behind_its_back() {
    let t = tree("((PLACE a)AND(PLACE b)AND(PLACE c)AND(PLACE d))");
    // Shorter than the fence's 3 s: it finishes behind the cut.
    let base = SimConfig {
        duration: (1.0, 2.0),
        ..SimConfig::default()
    };
    let free = run(&t, &robots(3), &base);
    let start = free
        .executions
        .iter()
        .find(|e| e.agent == AgentId::new("robot1"))
        .map(|e| e.start)
        .expect("robot1 works");
    let side: std::collections::BTreeSet<AgentId> = [AgentId::new("robot1")].into();
    let cut = SimConfig {
        cuts: vec![teamtree_runtime::Cut {
            from: start.saturating_sub(teamtree_hal::Time::ZERO),
            until: start.saturating_sub(teamtree_hal::Time::ZERO) + Duration::from_secs(8),
            side,
            one_way: false,
        }],
        ..base
    };
    let r = run(&t, &robots(3), &cut);
    assert!(r.completed);
    let node = free
        .executions
        .iter()
        .find(|e| e.agent == AgentId::new("robot1"))
        .map(|e| e.node)
        .expect("robot1's first behavior");
    let done: Vec<&AgentId> = r
        .executions
        .iter()
        .filter(|e| e.node == node && e.outcome == Outcome::Done)
        .map(|e| &e.agent)
        .collect();
    assert_eq!(
        done.len(),
        1,
        "{} done by {done:?}: {:#?}",
        t.label(node),
        r.log
    );
}

/// A robot alone on an OR whose one-behavior alternative has the lowest activation potential of
/// the seven: the time-aware rollout's "leave it for now" planned that behavior for it, but only
/// the best six were weighed as "take it now", so it left everything, for ever (found by the
/// property test). It finishes now, by the short alternative.
#[test]
fn a_time_aware_robot_takes_the_step_its_own_rollout_would_give_it() {
    let t = tree("((PLACE o0)OR((PLACE o1)AND(PLACE o2)AND(PLACE o3))OR((PLACE o4)AND(PLACE o5)AND(PLACE o6)))");
    let cfg = SimConfig {
        seed: 407965974629642609,
        link: LinkConfig {
            loss: 0.0,
            duplicate: 0.0,
            delay_min: Duration::ZERO,
            delay_max: Duration::ZERO,
        },
        duration: (2.0, 7.08),
        dialogue: DialoguePolicy::Random(0.0),
        time_aware: Some(teamtree_runtime::AllocationConfig {
            person_prior: 0.5,
            ..teamtree_runtime::AllocationConfig::default()
        }),
        ..SimConfig::default()
    };
    let r = run(&t, &robots(1), &cfg);
    assert!(r.completed, "{:#?}", r.log);
    let done: Vec<String> = r
        .executions
        .iter()
        .filter(|e| e.outcome == Outcome::Done)
        .map(|e| t.label(e.node))
        .collect();
    assert_eq!(done, ["PLACE o0"], "{:#?}", r.log);
}

/// Two robots that chose different children of a SKILL end with one choice: the one work has
/// started under. robot1 chose the second child and is placing b when robot2, which chose the
/// first, joins: robot1 keeps its choice (the smaller index does not undo work under way) and
/// robot2 takes it over; nobody works under the first child.
#[test]
fn skill_choices_converge_on_the_one_work_started_under() {
    use teamtree_runtime::{Agent, AgentConfig, Decision, RobotYields};
    use teamtree_tree::NodeId;
    let t = tree("((PLACE a)SKILL(PLACE b))");
    let (skill, a) = (NodeId(0), t.find_object("a").expect("a"));
    // robot1 is the pair's primary: it goes on alone while robot2 is not up yet.
    let cfg = |id: &str| AgentConfig {
        team: Some([AgentId::new("robot1"), AgentId::new("robot2")].into()),
        primary: Some(AgentId::new("robot1")),
        ..AgentConfig::robot(id)
    };
    let mut robot1 = Agent::new(cfg("robot1"), t.clone());
    let mut robot2 = Agent::new(cfg("robot2"), t.clone());
    robot1.choose_skill(skill, 1);
    robot2.choose_skill(skill, 0);
    let at = |ms: u64| teamtree_hal::Time::from_millis(ms);
    let mut started = Vec::new();
    let joins = 60;
    for k in 0..90u64 {
        let now = at(k * 100);
        started.extend(
            robot1
                .tick(now, &mut RobotYields)
                .into_iter()
                .map(|d| (1, d)),
        );
        // robot2 comes up after robot1 has started.
        if k >= joins {
            started.extend(
                robot2
                    .tick(now, &mut RobotYields)
                    .into_iter()
                    .map(|d| (2, d)),
            );
            if let Some(m) = robot2.take_outbox() {
                robot1.receive(m, now);
            }
        }
        if let Some(m) = robot1.take_outbox() {
            if k >= joins {
                robot2.receive(m, now);
            }
        }
    }
    assert!(
        started.contains(&(1, Decision::Start(t.find_object("b").expect("b")))),
        "{started:?}"
    );
    assert_eq!(robot1.skill_choice(skill), Some(1));
    assert_eq!(
        robot2.skill_choice(skill),
        Some(1),
        "robot2 took the choice with work"
    );
    assert!(
        !started.iter().any(|(_, d)| *d == Decision::Start(a)),
        "work under the other child: {started:?}"
    );
}

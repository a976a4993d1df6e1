//! `teamtree run` scenarios end to end on the kinematic twin: Baxter's arms and simulated
//! people as agents over the in-process network, real IK-planned motions, the seed's dialogue.
//!
use teamtree::run::{
    run_scenario, Backend, ExecOutcome, Policy, RunReport, Scenario, PLACED_WITHIN,
};

mod common;
use common::{example, transcript, Quiet};

/// These tests check the runner's logic on the kinematic twin (fast, exact positions);
/// tests/tests/mujoco_scenarios.rs runs the examples in physics.
fn run(s: &Scenario, seed: Option<u64>) -> RunReport {
    let mut s = s.clone();
    s.file.backend = Backend::Kinematic;
    run_scenario(&s, seed, &mut Quiet).unwrap_or_else(|e| panic!("{e}"))
}

fn assert_all_placed(r: &RunReport) {
    assert!(r.completed, "not done:\n{}", transcript(r));
    for o in &r.objects {
        assert!(
            o.error_m <= PLACED_WITHIN,
            "{} ended {:.3} m from its target\n{}",
            o.name,
            o.error_m,
            transcript(r)
        );
    }
}

#[test]
fn tea_table_has_both_collisions_of_fig_4_5() {
    let r = run(&example("tea_table.scenario.yaml"), None);
    assert_all_placed(&r);
    common::assert_fig_4_5_collisions(&r);
    let who = |object: &str| -> Vec<String> {
        r.agents
            .iter()
            .filter(|a| a.done.iter().any(|d| d == object))
            .map(|a| a.name.clone())
            .collect()
    };
    assert_eq!(who("cup"), vec!["left"], "the robot finished the cup");
    assert_eq!(who("apple"), vec!["human1"], "the person kept the apple");
    let said: Vec<&str> = r
        .lines
        .iter()
        .filter(|l| l.text.starts_with("says"))
        .map(|l| l.text.as_str())
        .collect();
    assert_eq!(
        said,
        vec![
            "says \"It appears that you are going to grab the cup. Should I grab the cup?\"",
            "says \"Yes\"",
            "says \"Alright I will place the cup.\"",
            "says \"It appears that you are going to grab the apple. Should I grab the apple?\"",
            "says \"No\"",
            "says \"Okay, then please place the apple. Thank you.\"",
        ]
    );
}

fn assert_placed_or_untouched(r: &RunReport) {
    common::assert_placed_or_untouched(r, 0.0);
}

#[test]
fn every_example_scenario_completes_with_its_objects_placed() {
    for name in [
        "tea_table.scenario.yaml",
        "tea_making.scenario.yaml",
        "sandwich.scenario.yaml",
        "tabletop.scenario.yaml",
        "thirsty.scenario.yaml",
        "tea_pour.scenario.yaml",
        "clear_table.scenario.yaml",
        "clear_table_pair.scenario.yaml",
        "clear_table_slow.scenario.yaml",
    ] {
        let s = example(name);
        let r = run(&s, None);
        assert_placed_or_untouched(&r);
    }
}

#[test]
fn two_people_quicker_at_every_step_are_left_the_whole_table() {
    // clear_table_pair with both people greedy: each goes from one thing to the next in about
    // 1.5 s, an arm's PLACE takes 7.5 s. Priced from rest (2.2 s a step) the arms took two
    // plates at once and held up two cups; priced step by step they leave it all.
    let mut s = example("clear_table_pair.scenario.yaml");
    for h in &mut s.file.agents.humans {
        h.policy = Policy::Greedy;
    }
    let r = run(&s, None);
    assert_all_placed(&r);
    for (agent, done) in done_by(&r) {
        if agent == "left" || agent == "right" {
            assert!(done.is_empty(), "{agent} took {done:?}\n{}", transcript(&r));
        }
    }
}

#[test]
fn two_arms_free_at_once_do_not_both_hold_up_the_people() {
    // clear_table_pair as written (a greedy and a slow person): each arm alone would do well to
    // take a plate at t = 0, both at once hold up two cups (both took one, 11.1 s). Deciding in
    // turn, the left arm sees that the right arm's plate4 is worth more and leaves its own.
    let r = run(&example("clear_table_pair.scenario.yaml"), None);
    assert_all_placed(&r);
    let arms: Vec<(String, Vec<String>)> = done_by(&r)
        .into_iter()
        .filter(|(a, done)| (a == "left" || a == "right") && !done.is_empty())
        .collect();
    assert_eq!(arms.len(), 1, "{arms:?}\n{}", transcript(&r));
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let s = example("tabletop.scenario.yaml");
    let a = run(&s, Some(5));
    let b = run(&s, Some(5));
    assert_eq!(a.lines, b.lines);
    assert_eq!(a.executions, b.executions);
    assert_eq!(a.collisions, b.collisions);
    assert_eq!(a.objects, b.objects);
    assert_eq!(a.time_s, b.time_s);
}

fn inline(yaml: &str) -> Scenario {
    Scenario::parse(yaml, "inline").unwrap_or_else(|e| panic!("{e}"))
}

fn said(r: &RunReport, agent: &str) -> Vec<String> {
    r.lines
        .iter()
        .filter(|l| l.agent == agent)
        .filter_map(|l| {
            l.text
                .strip_prefix("says \"")
                .and_then(|t| t.strip_suffix('"'))
                .map(str::to_string)
        })
        .collect()
}

fn done_by(r: &RunReport) -> Vec<(String, Vec<String>)> {
    r.agents
        .iter()
        .map(|a| (a.name.clone(), a.done.clone()))
        .collect()
}

#[test]
fn an_unreachable_object_is_handed_over_by_the_person() {
    // The right arm cannot reach this far to the left; no other arm can. It asks the person,
    // who brings the tea within reach; the arm finishes (seed 3.3, robot_finish).
    let s = inline(
        r#"
tree: "(PLACE tea)"
allocation: seed
agents:
  robots: [{ name: right, arm: right }]
  humans: [{ name: human1, start_after: 2.0 }]
objects:
  - { name: tea, pose: [0.05, 0.30, 0.04], target: [-0.10, 0.10, 0.04] }
"#,
    );
    let r = run(&s, None);
    assert_all_placed(&r);
    assert_eq!(r.faults.len(), 1, "{}", transcript(&r));
    assert_eq!(r.faults[0].agent, "right");
    assert!(
        r.faults[0].what.starts_with("unreachable the tea"),
        "{}",
        r.faults[0].what
    );
    assert_eq!(r.faults[0].resolution.as_deref(), Some("robot_finish"));
    assert_eq!(
        said(&r, "right"),
        vec![
            "Can you please bring me the tea? It is out of my reach.",
            "Thank you. I will take the tea from you and finish the task."
        ],
        "{}",
        transcript(&r)
    );
    assert_eq!(said(&r, "human1"), vec!["yes"]);
    assert_eq!(
        done_by(&r),
        vec![
            ("right".to_string(), vec!["tea".to_string()]),
            ("human1".to_string(), vec![])
        ],
        "{}",
        transcript(&r)
    );
    // The person's errand: from the tea's start to a point the right arm reaches.
    let helped: Vec<_> = r
        .executions
        .iter()
        .filter(|e| e.agent == "human1")
        .map(|e| (e.object.as_str(), e.outcome))
        .collect();
    assert_eq!(helped, vec![("tea", ExecOutcome::Helped)]);
}

#[test]
fn an_unreachable_object_goes_to_the_other_arm_before_anyone_is_asked() {
    let s = inline(
        r#"
tree: "(PLACE tea)"
agents:
  robots: [{ name: right, arm: right }, { name: left, arm: left }]
  humans: [{ name: human1, start_after: 30.0 }]
objects:
  - { name: tea, pose: [0.05, 0.30, 0.04], target: [0.0, 0.20, 0.04] }
"#,
    );
    let mut s = s;
    // Make the right arm the first choice, so that it is the one that finds it unreachable.
    s.file.agents.robots.swap(0, 1);
    let r = run(&s, None);
    assert_all_placed(&r);
    assert!(said(&r, "right").is_empty() && said(&r, "left").is_empty());
    let got: Vec<_> = done_by(&r)
        .into_iter()
        .filter(|(_, d)| !d.is_empty())
        .collect();
    assert_eq!(got, vec![("left".to_string(), vec!["tea".to_string()])]);
}

#[test]
fn a_forced_miss_is_talked_over_and_retried_by_the_robot() {
    // The left arm's view of the cup is off by 8 cm: the fingers close on nothing, the gripper
    // says so, the robot asks, the person says yes, and the arm tries again (robot_retry).
    let s = inline(
        r#"
tree: "(PLACE cup)"
agents:
  robots: [{ name: left, arm: left }]
  humans: [{ name: human1, start_after: 60.0 }]
objects:
  - { name: cup, pose: [0.0, 0.10, 0.04], target: [-0.10, 0.05, 0.04] }
faults:
  - { at: 0.0, agent: left, kind: miss }
max_time: 60
"#,
    );
    let r = run(&s, None);
    assert_all_placed(&r);
    let faults: Vec<_> = r
        .faults
        .iter()
        .map(|f| {
            (
                f.what.split(':').next().unwrap_or("").to_string(),
                f.resolution.clone(),
            )
        })
        .collect();
    assert_eq!(
        faults,
        vec![
            (
                "its view of the next object it takes is off by 80 mm (injected)".to_string(),
                None
            ),
            (
                "missed the cup".to_string(),
                Some("robot_retry".to_string())
            ),
        ],
        "{}",
        transcript(&r)
    );
    assert_eq!(
        said(&r, "left"),
        vec![
            "I missed the cup. Can we try again?",
            "Please place the cup in its original position on the table. I will try picking it up later."
        ]
    );
    // The arm took the cup twice: the miss, then the retry that placed it.
    let tries: Vec<_> = r
        .executions
        .iter()
        .filter(|e| e.agent == "left")
        .map(|e| e.outcome)
        .collect();
    assert_eq!(tries, vec![ExecOutcome::Failed, ExecOutcome::Placed]);
    assert_eq!(
        done_by(&r),
        vec![
            ("left".to_string(), vec!["cup".to_string()]),
            ("human1".to_string(), vec![])
        ]
    );
}

#[test]
fn a_stubborn_person_places_a_missed_object_herself() {
    let s = inline(
        r#"
tree: "(PLACE cup)"
agents:
  robots: [{ name: left, arm: left }]
  humans: [{ name: human1, policy: stubborn, start_after: 60.0 }]
objects:
  - { name: cup, pose: [0.0, 0.10, 0.04], target: [-0.10, 0.05, 0.04] }
faults:
  - { at: 0.0, agent: left, kind: miss }
max_time: 90
"#,
    );
    let r = run(&s, None);
    assert_all_placed(&r);
    assert_eq!(said(&r, "human1"), vec!["no", "yes"]);
    assert_eq!(
        r.faults.last().and_then(|f| f.resolution.as_deref()),
        Some("human_finish")
    );
    assert_eq!(
        done_by(&r),
        vec![
            ("left".to_string(), vec![]),
            ("human1".to_string(), vec!["cup".to_string()])
        ],
        "{}",
        transcript(&r)
    );
}

#[test]
fn a_dropped_object_is_put_back_and_retried() {
    // The gripper lets go while carrying (injected); the gripper signal shows it, the person
    // puts the cup back where it was, and the arm tries again.
    let r = dropped_and_retried("6.0");
    let helped: Vec<_> = r
        .executions
        .iter()
        .filter(|e| e.agent == "human1")
        .map(|e| e.outcome)
        .collect();
    assert_eq!(helped, vec![ExecOutcome::Helped], "{}", transcript(&r));
}

#[test]
fn the_arm_retries_only_once_the_person_has_put_the_object_back() {
    // A slow person needs longer than the retry pause to put the dropped cup back: the arm
    // waits for it (it used to reach for the cup still in the person's hand and miss).
    let r = dropped_and_retried_by(
        "6.0",
        "{ name: human1, policy: slow, speed: 0.1, start_after: 60.0 }",
    );
    assert_eq!(r.faults.len(), 2, "{}", transcript(&r));
    let back = r
        .lines
        .iter()
        .find(|l| l.text.contains("has put the cup back"))
        .unwrap_or_else(|| panic!("not put back\n{}", transcript(&r)));
    let dropped_at = r.faults.iter().map(|f| f.at).fold(0.0, f64::max);
    // Longer than the retry pause (3 s): the case this is about.
    assert!(back.at > dropped_at + 3.0, "{}", transcript(&r));
    let retry = r
        .executions
        .iter()
        .filter(|e| e.agent == "left")
        .nth(1)
        .unwrap_or_else(|| panic!("no retry\n{}", transcript(&r)));
    assert!(retry.start >= back.at, "{}", transcript(&r));
}

#[test]
fn a_drop_due_before_the_arm_holds_anything_waits_for_the_grasp() {
    // Due at 0.5 s, while the arm is still on its way: it lets go once the cup is in the
    // gripper (at the grasp, so the cup stays where it was and nobody needs to put it back).
    let r = dropped_and_retried("0.5");
    let injected = r
        .lines
        .iter()
        .find(|l| l.text.contains("lets go (injected)"))
        .unwrap_or_else(|| panic!("no injected drop\n{}", transcript(&r)));
    // The arm needs more than 3 s from its start to the cup.
    let started = r
        .executions
        .iter()
        .find(|e| e.agent == "left")
        .map(|e| e.start)
        .unwrap_or_default();
    assert!(injected.at > started + 3.0, "{}", transcript(&r));
}

fn dropped_and_retried(at: &str) -> RunReport {
    dropped_and_retried_by(at, "{ name: human1, start_after: 60.0 }")
}

/// The left arm drops the cup at `at` (injected) with `person` (a YAML flow mapping) at hand.
fn dropped_and_retried_by(at: &str, person: &str) -> RunReport {
    let s = inline(&format!(
        r#"
tree: "(PLACE cup)"
allocation: seed
agents:
  robots: [{{ name: left, arm: left }}]
  humans: [{person}]
objects:
  - {{ name: cup, pose: [0.0, 0.10, 0.04], target: [-0.15, 0.0, 0.04] }}
faults:
  - {{ at: {at}, agent: left, kind: drop }}
max_time: 90
"#
    ));
    let r = run(&s, None);
    assert_all_placed(&r);
    let dropped = r
        .faults
        .iter()
        .find(|f| f.what.starts_with("dropped the cup"))
        .unwrap_or_else(|| panic!("no dropped fault\n{}", transcript(&r)));
    assert_eq!(dropped.resolution.as_deref(), Some("robot_retry"));
    assert_eq!(
        said(&r, "left").first().map(String::as_str),
        Some("I dropped the cup. Can we try again?")
    );
    r
}

#[test]
fn a_killed_arm_is_replaced_by_the_other() {
    let s = inline(
        r#"
tree: "((PLACE cup)AND(PLACE sugar))"
objects:
  - { name: cup, pose: [0.0, 0.05, 0.04], target: [-0.10, 0.0, 0.04] }
  - { name: sugar, pose: [0.0, -0.25, 0.04], target: [-0.10, -0.15, 0.04] }
faults:
  - { at: 1.0, agent: left, kind: kill }
"#,
    );
    let r = run(&s, None);
    assert_all_placed(&r);
    let right = r
        .agents
        .iter()
        .find(|a| a.name == "right")
        .unwrap_or_else(|| panic!("no right arm"));
    let mut done = right.done.clone();
    done.sort();
    assert_eq!(done, vec!["cup", "sugar"], "{}", transcript(&r));
    assert_eq!(r.faults[0].agent, "left");
}

#[test]
fn bad_scenarios_are_refused_naming_the_field() {
    let base = r#"tree: "(PLACE cup)"
objects:
  - { name: cup, pose: [0.0, 0.25, 0.04], target: [-0.10, 0.10, 0.04] }
"#;
    let err = |yaml: &str| match Scenario::parse(yaml, "bad.yaml") {
        Ok(_) => panic!("accepted:\n{yaml}"),
        Err(e) => e.to_string(),
    };
    let e = err(&format!("{base}colour: red\n"));
    assert!(e.starts_with("bad.yaml: ") && e.contains("colour"), "{e}");
    let e = err(&format!(
        "{base}agents:\n  robots: [{{ name: a, arm: middle }}]\n"
    ));
    assert!(e.contains("agents.robots[0].arm"), "{e}");
    let e = err(&format!(
        "{base}agents:\n  humans: [{{ name: h, policy: follow-script }}]\n"
    ));
    assert!(e.contains("agents.humans[0].script"), "{e}");
    let e = err(&format!(
        "{base}faults: [{{ at: 1, agent: nobody, kind: kill }}]\n"
    ));
    assert!(e.contains("faults[0].agent"), "{e}");
    let e = err(r#"tree: "(PLACE cup)"
objects: []
"#);
    assert!(e.contains("no object 'cup'"), "{e}");
}

#[test]
fn i_am_thirsty_makes_tea_without_sugar() {
    let s = example("thirsty.scenario.yaml");
    // The request chose tea making and the answers ("yes", "no") dropped the sugar.
    assert_eq!(s.tree.canonical, "((PLACE cup)THEN(PLACE tea))");
    let said: Vec<&str> = s.conversation.iter().map(|(_, t)| t.as_str()).collect();
    assert_eq!(
        said,
        [
            "I am thirsty",
            "Do you want tea?",
            "yes",
            "Perfect! Do you want sugar in your tea?",
            "no"
        ]
    );
    let r = run(&s, None);
    assert_placed_or_untouched(&r);
    let moved: Vec<&str> = r
        .objects
        .iter()
        .filter(|o| {
            let start = s
                .file
                .objects
                .iter()
                .find(|x| x.name == o.name)
                .map(|x| x.pose);
            start != Some(o.position)
        })
        .map(|o| o.name.as_str())
        .collect();
    assert_eq!(moved, ["cup", "tea"], "only the cup and the tea are placed");
}

#[test]
fn tea_table_spoken_aloud_settles_the_same_collisions() {
    // espeak-ng speaks every line into a WAV; the robot hears the person through pocketsphinx
    // (scripts/setup installs both). Same outcome as the text dialogue.
    let dir = std::env::temp_dir().join(format!("teamtree-voice-{}", std::process::id()));
    let mut s = example("tea_table.scenario.yaml");
    s.file.speech = teamtree::run::SpeechFile::Audio { dir: dir.clone() };
    let r = run(&s, None);
    assert_all_placed(&r);
    let got: Vec<(&str, &str)> = r
        .collisions
        .iter()
        .map(|c| (c.object.as_str(), c.resolution.as_str()))
        .collect();
    assert_eq!(
        got,
        vec![("cup", "robot-continues"), ("apple", "human-continues")],
        "{}",
        transcript(&r)
    );
    assert_eq!(said(&r, "human1"), vec!["Yes", "No"]);
    let wavs = std::fs::read_dir(&dir)
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| e.file_name().to_string_lossy().ends_with(".wav"))
                .filter(|e| !e.file_name().to_string_lossy().ends_with(".16k.wav"))
                .count()
        })
        .unwrap_or(0);
    // Two collisions, three utterances each.
    assert_eq!(wavs, 6);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_or_collision_lets_only_one_alternative_go_on() {
    // The person reaches for the tea while the robot takes the coffee: two children of one OR.
    // The robot asks; "yes": it places the coffee, the person leaves the tea, and the tea stays
    // where it was (the OR is done with one child).
    let s = inline(
        r#"
tree: "((PLACE tea)OR(PLACE coffee))"
allocation: seed
agents:
  robots: [{ name: left, arm: left }]
  humans: [{ name: human1, policy: follow-script, script: [tea], answers: { tea: yes } }]
objects:
  - { name: tea, pose: [0.10, -0.20, 0.04], target: [-0.05, -0.25, 0.04] }
  - { name: coffee, pose: [0.0, 0.15, 0.04], target: [-0.10, 0.10, 0.04] }
"#,
    );
    let r = run(&s, None);
    assert!(r.completed, "{}", transcript(&r));
    assert_eq!(r.collisions.len(), 1, "{}", transcript(&r));
    assert_eq!(r.collisions[0].resolution, "robot-continues");
    assert_eq!(
        said(&r, "left"),
        vec![
            "It appears that you are going to grab the tea. Should I grab the coffee?",
            "Alright I will place the coffee. Please put the tea back."
        ]
    );
    let placed: Vec<_> = r
        .objects
        .iter()
        .filter(|o| o.error_m <= PLACED_WITHIN)
        .map(|o| o.name.as_str())
        .collect();
    assert_eq!(placed, vec!["coffee"]);
    let tea = r
        .objects
        .iter()
        .find(|o| o.name == "tea")
        .map(|o| o.position);
    assert_eq!(tea, Some([0.10, -0.20, 0.04]), "{}", transcript(&r));
}

#[test]
fn two_people_and_two_arms_settle_each_pair_by_its_own_dialogue() {
    // Anna goes for the cup the left arm is taking and lets it finish; Ben goes for the
    // teapot the right arm is taking and keeps it.
    let s = inline(
        r#"
tree: "((PLACE cup)AND(PLACE teapot))"
allocation: seed
agents:
  robots:
    - { name: left, arm: left }
    - { name: right, arm: right }
  humans:
    - { name: anna, policy: follow-script, script: [cup], answers: { cup: yes }, start_after: 2.0, rest: [0.45, 0.25, 0.10] }
    - { name: ben, policy: follow-script, script: [teapot], answers: { teapot: no }, start_after: 2.0, rest: [0.45, -0.25, 0.10] }
objects:
  - { name: cup, pose: [0.0, 0.30, 0.04], target: [-0.10, 0.15, 0.04] }
  - { name: teapot, pose: [0.05, -0.30, 0.04], target: [-0.10, -0.15, 0.04] }
"#,
    );
    let r = run(&s, None);
    assert_all_placed(&r);
    let pairs: Vec<(&str, &str, &str, &str)> = r
        .collisions
        .iter()
        .map(|c| {
            (
                c.robot.as_str(),
                c.human.as_str(),
                c.object.as_str(),
                c.resolution.as_str(),
            )
        })
        .collect();
    assert_eq!(
        pairs,
        vec![
            ("left", "anna", "cup", "robot-continues"),
            ("right", "ben", "teapot", "human-continues")
        ],
        "{}",
        transcript(&r)
    );
    assert_eq!(said(&r, "anna"), vec!["Yes"]);
    assert_eq!(said(&r, "ben"), vec!["No"]);
    assert_eq!(
        done_by(&r),
        vec![
            ("left".to_string(), vec!["cup".to_string()]),
            ("right".to_string(), vec![]),
            ("anna".to_string(), vec![]),
            ("ben".to_string(), vec!["teapot".to_string()])
        ]
    );
}

/// Keeps every arm command of a run: (robot, trajectory).
#[derive(Default)]
struct Commands(Vec<(String, teamtree_hal::JointTrajectory)>);

impl teamtree::run::Observer for Commands {
    fn command(
        &mut self,
        robot: &str,
        _at: teamtree_hal::Time,
        t: &teamtree_hal::JointTrajectory,
    ) -> Result<(), teamtree::run::ObserverError> {
        self.0.push((robot.to_string(), t.clone()));
        Ok(())
    }
}

#[test]
fn a_pour_tilts_the_tea_over_the_cup_and_sets_it_down_at_its_target() {
    let yaml = r#"
tree: "((PLACE cup)THEN(POUR tea))"
agents:
  robots: [{ name: left, arm: left }]
objects:
  - { name: cup, pose: [0.0, 0.30, 0.04], target: [-0.05, 0.15, 0.04] }
  - { name: tea, pose: [0.05, 0.35, 0.04], target: [0.05, 0.25, 0.04], pour_into: cup }
"#;
    let mut s = inline(yaml);
    s.file.backend = Backend::Kinematic;
    let mut seen = Commands::default();
    let r = run_scenario(&s, None, &mut seen).unwrap_or_else(|e| panic!("{e}"));
    assert_all_placed(&r);
    assert_eq!(
        done_by(&r),
        vec![("left".to_string(), vec!["cup".into(), "tea".into()])]
    );
    // The tea's motion, as commanded: somewhere the gripper is tilted by the pour's angle
    // with the fingers over where the cup now stands.
    let (_, pour) = &seen.0[1];
    let kin =
        teamtree_kinematics::ArmKinematics::from_model(&teamtree_urdf::baxter(), "left_gripper")
            .expect("chain");
    let cup = [s.file.table[0] - 0.05, s.file.table[1] + 0.15];
    let tilted_over_cup = pour.points.iter().any(|p| {
        let tip = kin.fk(&p.positions).expect("fk");
        let down = tip.rotation * teamtree_kinematics::nalgebra::Vector3::z();
        let v = tip.translation.vector;
        let over = ((v.x - cup[0]).powi(2) + (v.y - cup[1]).powi(2)).sqrt() < 0.02;
        over && down.z > -0.6
    });
    assert!(tilted_over_cup, "the tea was never tilted over the cup");
    // A POUR with nothing to pour into is refused by name.
    let e = Scenario::parse(&yaml.replace(", pour_into: cup", ""), "inline")
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("'POUR tea'") && e.contains("pour_into"), "{e}");
}

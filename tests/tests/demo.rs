//! Learning by demonstration on the twin (seed chapter 6.3): capture what a simulated teacher
//! shows (the order the robot *sees* objects move), learn a tree, confirm it, and execute it
//! with the team runtime until the tabletop is assembled.

mod common;
use common::{example_path, transcript, Quiet};

use teamtree::demo::{
    capture, execute, learn_and_confirm, load_tree_file, same_language, unassembled, with_tree,
    Capture, CaptureBackend, CaptureCamera, CaptureConfig, DemoError, Demos, Kind, LearnSettings,
    Method, Script,
};
use teamtree::run::{Line, RunReport, Scenario, PLACED_WITHIN};

fn scenario() -> Scenario {
    Scenario::load(&example_path("tabletop_demo.scenario.yaml")).unwrap_or_else(|e| panic!("{e}"))
}

fn objects(s: &Scenario) -> Vec<String> {
    s.file.objects.iter().map(|o| o.name.clone()).collect()
}

fn script_text(s: &Scenario, text: &str) -> Result<Script, DemoError> {
    Script::parse(text, "script.yaml", &objects(s), "tabletop assembly")
}

fn example_script(s: &Scenario) -> Script {
    Script::load(
        &example_path("tabletop_demo.script.yaml"),
        &objects(s),
        "tabletop assembly",
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn run_capture(s: &Scenario, script: &Script, cfg: &CaptureConfig) -> Capture {
    capture(s, script, cfg, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn said(lines: &[Line]) -> Vec<String> {
    lines
        .iter()
        .filter(|l| l.text.starts_with("says"))
        .map(|l| format!("{}: {}", l.agent, l.text))
        .collect()
}

#[test]
fn capture_on_the_kinematic_twin_records_what_the_robot_saw() {
    let s = scenario();
    let script = example_script(&s);
    let c = run_capture(&s, &script, &CaptureConfig::default());
    assert_eq!(c.eye, "oracle");
    assert_eq!(
        c.sequences(Kind::Good),
        vec![
            names(&[
                "blue_leg",
                "green_leg",
                "yellow_bar",
                "pink_bar",
                "orange_top"
            ]),
            names(&[
                "blue_leg",
                "green_leg",
                "pink_bar",
                "yellow_bar",
                "purple_top"
            ]),
            names(&[
                "green_leg",
                "blue_leg",
                "pink_bar",
                "yellow_bar",
                "orange_top"
            ]),
        ]
    );
    assert_eq!(
        c.sequences(Kind::Bad),
        vec![
            names(&[
                "pink_bar",
                "purple_top",
                "yellow_bar",
                "blue_leg",
                "green_leg"
            ]),
            names(&[
                "yellow_bar",
                "pink_bar",
                "orange_top",
                "blue_leg",
                "green_leg"
            ]),
        ]
    );
    // The third demonstration was declined: skipped, and recorded as such.
    assert_eq!(c.demos.len(), 6);
    assert_eq!(c.demos[2].observed, None);
    assert_eq!(c.demos[2].kind, Kind::Good);
    let ready = "robot: says \"Are you ready to demonstrate how to assemble this tabletop? Please answer \"Yes\" or \"No\".\"";
    let bad = "robot: says \"Will you demonstrate a bad task now, a wrong way to assemble this tabletop? Please answer \"Yes\" or \"No\".\"";
    let yes = "human1: says \"Yes\"";
    let mut expected = Vec::new();
    for _ in 0..2 {
        expected.extend([ready, yes]);
    }
    expected.extend([ready, "human1: says \"No, not now\""]);
    expected.extend([ready, yes]);
    for _ in 0..2 {
        expected.extend([bad, yes, ready, yes]);
    }
    assert_eq!(said(&c.lines), expected);
    // Every recorded move is one the robot saw, in that order, before the demonstration's
    // record line.
    let seen: Vec<&str> = c
        .lines
        .iter()
        .filter_map(|l| l.text.strip_prefix("sees the "))
        .filter_map(|t| t.split(' ').next())
        .collect();
    assert_eq!(seen.len(), 5 * 5, "{seen:?}");
    assert_eq!(
        &seen[..5],
        [
            "blue_leg",
            "green_leg",
            "yellow_bar",
            "pink_bar",
            "orange_top"
        ]
    );
    // DEMOS.yaml in the learner's format, the skip noted.
    let yaml = c.to_yaml("test");
    assert!(
        yaml.contains("# demos[2] (good): skipped, the person said no\n"),
        "{yaml}"
    );
    let demos = Demos::from_yaml(&yaml, "captured").unwrap_or_else(|e| panic!("{e}\n{yaml}"));
    assert_eq!((demos.good.len(), demos.bad.len()), (3, 2));
    assert_eq!(
        demos.alphabet.names(),
        [
            "blue_leg",
            "green_leg",
            "yellow_bar",
            "pink_bar",
            "orange_top",
            "purple_top"
        ]
    );
}

#[test]
fn the_sequence_comes_from_observation_not_from_the_script() {
    // The cup's target is where it already stands: the person "moves" it, but it never leaves
    // its place, so the robot does not see it move and does not record it.
    let s = Scenario::parse(
        r#"
tree: "((PLACE cup)THEN(PLACE tea))"
objects:
  - { name: cup, pose: [0.0, 0.25, 0.04], target: [0.0, 0.25, 0.04] }
  - { name: tea, pose: [0.0, -0.25, 0.04], target: [-0.1, 0.0, 0.04] }
  - { name: sugar, pose: [0.05, 0.0, 0.04], target: [-0.1, 0.1, 0.04] }
"#,
        "inline",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let script = Script::parse(
        "demos:\n  - good: [cup, sugar, tea]\n  - bad: [tea, cup]\n",
        "script.yaml",
        &objects(&s),
        "tea",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let c = run_capture(&s, &script, &CaptureConfig::default());
    assert_eq!(c.sequences(Kind::Good), vec![names(&["sugar", "tea"])]);
    assert_eq!(c.sequences(Kind::Bad), vec![names(&["tea"])]);
    let yaml = c.to_yaml("x");
    assert!(
        yaml.contains("# demos[0] (good): seen [sugar, tea], the script said [cup, sugar, tea]"),
        "{yaml}"
    );
}

#[test]
fn no_to_every_question_records_nothing() {
    let s = scenario();
    let script = script_text(
        &s,
        "demos:\n  - good: [blue_leg]\n    ready: no\n  - bad: [pink_bar]\n    willing: nope\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let c = run_capture(&s, &script, &CaptureConfig::default());
    assert!(
        c.demos.iter().all(|d| d.observed.is_none()),
        "{:?}",
        c.demos
    );
    // The bad one was declined at the first question: the ready question is not asked.
    let asked: Vec<String> = said(&c.lines);
    assert_eq!(asked.len(), 4, "{asked:?}");
    assert!(asked[2].contains("bad task"), "{asked:?}");
    assert!(c.lines.iter().all(|l| !l.text.starts_with("sees")));
    let yaml = c.to_yaml("x");
    assert!(yaml.contains("good: []\nbad: []\n"), "{yaml}");
}

#[test]
fn the_questions_name_the_task_and_can_be_reworded() {
    let s = scenario();
    let c = |text: &str| {
        let script = script_text(&s, text).unwrap_or_else(|e| panic!("{e}"));
        said(&run_capture(&s, &script, &CaptureConfig::default()).lines)
    };
    // No `task`: the scenario's name.
    assert_eq!(
        c("demos:\n  - good: [blue_leg]\n    ready: no\n")[0],
        "robot: says \"Are you ready to demonstrate how to tabletop assembly? Please answer \"Yes\" or \"No\".\""
    );
    assert_eq!(
        c("task: build the table\nask_ready: 'Shall we start showing me how to {task}?'\nask_bad: 'Now a wrong way to {task}?'\ndemos:\n  - bad: [blue_leg]\n    willing: no\n"),
        vec![
            "robot: says \"Now a wrong way to build the table?\"",
            "human1: says \"no\"",
        ]
    );
}

#[test]
fn mangled_scripts_are_refused_naming_the_field() {
    let s = scenario();
    let err = |text: &str| match script_text(&s, text) {
        Ok(x) => panic!("accepted {x:?}"),
        Err(e) => e.to_string(),
    };
    assert_eq!(
        err("demos:\n  - good: [blue_leg]\n  - good: [blue_leg, green_leg, table_leg]\n"),
        "script.yaml: demos[1].good[2]: no object 'table_leg' in the scenario (it has blue_leg, \
         green_leg, yellow_bar, pink_bar, orange_top, purple_top)"
    );
    assert_eq!(
        err("demos:\n  - good: [blue_leg]\n  - bad: []\n"),
        "script.yaml: demos[1].bad: empty: name the objects in the order they are moved"
    );
    assert_eq!(
        err("demos:\n  - good: [blue_leg, pink_bar, blue_leg]\n"),
        "script.yaml: demos[0].good[2]: 'blue_leg' is moved twice"
    );
    assert_eq!(
        err("demos:\n  - good: [blue_leg]\n    bad: [pink_bar]\n"),
        "script.yaml: demos[0]: give either `good` or `bad`, not both"
    );
    assert_eq!(
        err("demos:\n  - ready: yes\n"),
        "script.yaml: demos[0]: needs a `good` or a `bad` list of objects"
    );
    assert_eq!(
        err("demos:\n  - good: [blue_leg]\n    ready: purple\n"),
        "script.yaml: demos[0].ready: 'purple' is neither a yes nor a no"
    );
    assert_eq!(err("demos: []\n"), "script.yaml: demos: no demonstrations");
    assert_eq!(
        err("person: { speed: -1 }\ndemos:\n  - good: [blue_leg]\n"),
        "script.yaml: person.speed: -1 must be a positive number of m/s"
    );
    let unknown = err("demos:\n  - good: [blue_leg]\n    order: [x]\n");
    assert!(
        unknown.starts_with("script.yaml: ") && unknown.contains("order"),
        "{unknown}"
    );
}

#[test]
fn the_camera_needs_a_rendering_twin() {
    let s = scenario();
    let script = example_script(&s);
    let cfg = CaptureConfig {
        camera: CaptureCamera::Render,
        ..CaptureConfig::default()
    };
    let e = capture(&s, &script, &cfg, &mut |_| {}).expect_err("kinematic twin renders nothing");
    assert!(e.to_string().contains("--backend mujoco"), "{e}");
    // Tracking by color needs colors it can tell apart, one per object.
    let cfg = CaptureConfig {
        backend: CaptureBackend::Mujoco,
        ..cfg
    };
    let mut grey = s.clone();
    grey.file.objects[3].color = "grey".into();
    let e = capture(&grey, &script, &cfg, &mut |_| {}).expect_err("grey");
    assert!(
        e.to_string()
            .contains("objects[3].color: the camera tracks colors, and 'grey'"),
        "{e}"
    );
    let mut twice = s.clone();
    twice.file.objects[1].color = "Blue".into();
    let e = capture(&twice, &script, &cfg, &mut |_| {}).expect_err("two blues");
    assert!(
        e.to_string()
            .contains("objects[1].color: 'Blue' is also the color of 'blue_leg'"),
        "{e}"
    );
}

/// The tabletop is assembled: every part at its target but the unchosen top of the OR, which
/// stays where it started; exactly one top is placed.
fn assert_assembled(s: &Scenario, r: &RunReport) {
    let problems = unassembled(s, r);
    assert!(problems.is_empty(), "{problems:?}\n{}", transcript(r));
    let placed: Vec<&str> = r
        .objects
        .iter()
        .filter(|o| o.error_m <= PLACED_WITHIN)
        .map(|o| o.name.as_str())
        .collect();
    let tops = placed.iter().filter(|o| o.ends_with("_top")).count();
    assert_eq!(placed.len(), 5, "{placed:?}\n{}", transcript(r));
    assert_eq!(tops, 1, "{placed:?}\n{}", transcript(r));
}

/// Capture (kinematic twin, oracle) -> DEMOS.yaml -> learn (seed 7) -> "yes" -> execute.
fn pipeline(s: &Scenario) -> RunReport {
    let script = example_script(s);
    let c = run_capture(s, &script, &CaptureConfig::default());
    let demos =
        Demos::from_yaml(&c.to_yaml("captured"), "captured").unwrap_or_else(|e| panic!("{e}"));
    // The captured demonstrations are Fig. 6.2(b)'s.
    let fig = Demos::load(&example_path("fig6_2_demos.yaml")).unwrap_or_else(|e| panic!("{e}"));
    let as_names = |d: &Demos, list: &[Vec<u8>]| -> Vec<Vec<String>> {
        list.iter()
            .map(|q| q.iter().map(|i| d.alphabet.name(*i).to_string()).collect())
            .collect()
    };
    assert_eq!(as_names(&demos, &demos.good), as_names(&fig, &fig.good));
    assert_eq!(as_names(&demos, &demos.bad), as_names(&fig, &fig.bad));

    let settings = LearnSettings {
        seed: 7,
        ..LearnSettings::default()
    };
    let mut questions = Vec::new();
    let mut answers = vec!["yes".to_string()].into_iter();
    let mut shown = Vec::new();
    let confirmed = learn_and_confirm(
        &demos,
        &settings,
        &mut |_, q| {
            questions.push(q.to_string());
            Ok(answers.next())
        },
        &mut |who, text| shown.push(format!("{who}: {text}")),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(confirmed.attempt, 0);
    assert_eq!(confirmed.method, Method::Infer);
    assert_eq!(
        questions,
        vec!["Is this the task you showed me? Please answer \"Yes\" or \"No\"."]
    );
    assert!(
        shown[0].contains(&confirmed.learned.tree.to_string()),
        "the tree is shown before the question: {shown:?}"
    );
    let truth =
        load_tree_file(&example_path("fig6_2_truth.tree")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        same_language(&confirmed.learned.tree, &truth).ok(),
        Some(true),
        "learned {}",
        confirmed.learned.tree
    );

    let learned_scenario = with_tree(s, &confirmed.learned.tree).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        learned_scenario.tree.canonical,
        confirmed.learned.tree.to_string()
    );
    let r = execute(s, &confirmed.learned.tree, None, &mut Quiet).unwrap_or_else(|e| panic!("{e}"));
    r
}

#[test]
fn demonstrate_learn_confirm_execute_assembles_the_tabletop() {
    // The example with the two tops moved within the arms' reach.
    let mut s = scenario();
    for o in s.file.objects.iter_mut() {
        match o.name.as_str() {
            "orange_top" => o.pose = [0.02, 0.14, 0.04],
            "purple_top" => o.pose = [0.02, -0.14, 0.04],
            _ => {}
        }
    }
    let r = pipeline(&s);
    assert_assembled(&s, &r);
    assert!(r.faults.is_empty(), "{}", transcript(&r));
}

/// Seed Fig. 6.3 as shipped: the tops lie out of the arms' reach, so the robot asks the person
/// to bring one; a hand-over the person made moot (they placed the part, or its OR sibling is
/// done) is dropped.
#[test]
fn demonstrate_learn_confirm_execute_with_parts_out_of_reach() {
    // The seed's allocation: a robot goes for a top at once and finds it out of reach (the
    // time-aware rule knows from its plans that it cannot reach the tops and leaves them to
    // the person without asking).
    let mut s = scenario();
    s.file.allocation = teamtree::run::AllocationMode::Seed;
    let r = pipeline(&s);
    assert_assembled(&s, &r);
    // The tops lie out of the arms' reach: a robot that goes for one finds that out.
    assert!(
        r.faults
            .iter()
            .any(|f| f.what.contains("unreachable") && f.what.contains("_top")),
        "{}",
        transcript(&r)
    );
}

#[test]
fn no_learns_again_with_the_seed_ga_and_an_unclear_answer_is_asked_again() {
    let s = scenario();
    let c = run_capture(&s, &example_script(&s), &CaptureConfig::default());
    let demos =
        Demos::from_yaml(&c.to_yaml("captured"), "captured").unwrap_or_else(|e| panic!("{e}"));
    let mut answers = vec!["hmm".to_string(), "no".into(), "yes".into()].into_iter();
    let mut shown = Vec::new();
    let confirmed = learn_and_confirm(
        &demos,
        &LearnSettings::default(),
        &mut |_, _| Ok(answers.next()),
        &mut |who, text| shown.push(format!("{who}: {text}")),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((confirmed.attempt, confirmed.seed), (1, 1));
    assert_eq!(confirmed.method, Method::SeedGa);
    assert!(
        shown
            .iter()
            .any(|l| l.contains("Sorry, I did not understand")),
        "{shown:?}"
    );
    assert!(
        shown.iter().any(|l| l == "robot: Let me think again."),
        "{shown:?}"
    );
    // Running out of answers is an error, not a yes.
    let mut none = std::iter::empty::<String>();
    let e = learn_and_confirm(
        &demos,
        &LearnSettings::default(),
        &mut |_, _| Ok(none.next()),
        &mut |_, _| {},
    )
    .expect_err("no answer");
    assert!(matches!(e, DemoError::NoAnswer { .. }), "{e}");
}

#[test]
fn a_learned_tree_with_an_object_not_on_the_table_does_not_fit() {
    let s = scenario();
    let tree = teamtree_tree::parse("((PLACE blue_leg)THEN(PLACE lamp))")
        .unwrap_or_else(|e| panic!("{e}"));
    let e = with_tree(&s, &tree).expect_err("no lamp on the table");
    assert!(e.to_string().contains("lamp"), "{e}");
}

/// The seed's way: the robot watches through a camera (rendered by the MuJoCo twin) and tracks
/// each part by its color. One short bad demonstration on a small image keeps it quick.
#[test]
fn capture_through_the_rendered_camera_on_the_mujoco_twin() {
    let s = scenario();
    let script = script_text(&s, "demos:\n  - bad: [pink_bar, purple_top, blue_leg]\n")
        .unwrap_or_else(|e| panic!("{e}"));
    let cfg = CaptureConfig {
        backend: CaptureBackend::Mujoco,
        camera: CaptureCamera::Render,
        image: (240, 180),
        frame_period: 0.2,
        ..CaptureConfig::default()
    };
    let c = run_capture(&s, &script, &cfg);
    assert_eq!(c.eye, "camera");
    assert_eq!(
        c.sequences(Kind::Bad),
        vec![names(&["pink_bar", "purple_top", "blue_leg"])],
        "{}",
        c.lines
            .iter()
            .map(|l| l.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    );
}

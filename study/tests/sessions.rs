//! A session through the store: pages checked and stored, robot steps through a conductor,
//! a participant code used twice refused, and a session reopened from its file going on
//! where it stopped with every answer kept.

use std::collections::BTreeMap;

use teamtree_study::protocol::Condition;
use teamtree_study::session::{Conductor, PlannedStep};
use teamtree_study::simulate::SimulatedParticipant;
use teamtree_study::store::{Participant, RunRecord};
use teamtree_study::{Session, Store, Study, StudyError};

const STUDY: &str = r#"
study: trust in a robot that asks
scales: { likert5: { min: 1, max: 5 } }
order: counterbalanced
conditions:
  - { id: asks, label: Blue, speech: "I ask first, {topic} fan", speech_by: topic, scenario: tea.yaml }
  - { id: silent, label: Red, speech: "I do not ask", scenario: tea.yaml }
derive:
  topic: { from: pre.origin, map: { Europe: Pirozhki }, otherwise: Ice Cream }
questionnaires:
  - id: pre
    items:
      - { id: age, text: What is your age?, number: [18, 99] }
      - { id: origin, text: Origin?, choice: [Europe, Other] }
  - id: trial
    items:
      - { id: dependable, text: The Robot is dependable, scale: likert5, subscale: Trust }
      - { id: wary, text: I am wary of the Robot, scale: likert5, subscale: Trust, reverse: true }
steps:
  - consent: You may stop at any time.
  - questionnaire: pre
  - trials:
      - say: Listen to {robot}
      - task: Do the task with {robot}
      - questionnaire: trial
  - choice: { id: chosen, text: Which robot would you work with again? }
analysis:
  paired: [[Trust@asks, Trust@silent], [run.time_s@asks, run.time_s@silent]]
  counts: [chosen]
"#;

#[derive(Default)]
struct Robots {
    said: Vec<(String, String)>,
    runs: usize,
}

impl Conductor for Robots {
    fn say(&mut self, robot: &str, text: &str) -> Result<(), StudyError> {
        self.said.push((robot.into(), text.into()));
        Ok(())
    }
    fn run_task(&mut self, c: &Condition, p: &Participant) -> Result<RunRecord, StudyError> {
        let code = &p.code;
        self.runs += 1;
        Ok(RunRecord {
            code: code.into(),
            condition: c.id.clone(),
            scenario: c.scenario.clone().unwrap_or_default(),
            completed: true,
            time_s: 10.0 + self.runs as f64,
            idle_s: 1.0,
            collisions: 0,
            faults: 0,
            dialogue: String::new(),
            report: "{}".into(),
        })
    }
}

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("teamtree-study-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join("study.db")
}

fn form(pairs: &[(&str, &str)], step: usize) -> BTreeMap<String, String> {
    let mut f: BTreeMap<String, String> = pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    f.insert("step".into(), step.to_string());
    f
}

#[test]
fn a_session_stores_every_page_and_run_and_resumes_where_it_stopped() {
    let study = Study::parse(STUDY, "trust.yaml").expect("study");
    let path = temp("resume");
    let mut store = Store::open_for(&path, STUDY, "trust.yaml").expect("store");
    let mut robots = Robots::default();
    {
        let s = Session::start(&study, &store, "P01", false).expect("enrol");
        assert_eq!(s.participant.conditions, vec!["asks", "silent"]);
        // consent, pre, 2 x (say, task, trial), choice
        assert_eq!(s.steps.len(), 9);
        let consent = s.next(&store).expect("next").expect("a step");
        assert!(
            s.submit(&mut store, &consent, &form(&[], 0)).is_err(),
            "consent is needed"
        );
        s.submit(&mut store, &consent, &form(&[("consent", "yes")], 0))
            .expect("consent");
        let pre = s.next(&store).expect("next").expect("pre");
        let e = s
            .submit(
                &mut store,
                &pre,
                &form(&[("age", "17"), ("origin", "Mars")], 1),
            )
            .expect_err("out of range");
        let e = e.to_string();
        assert!(
            e.contains("pre.age") && e.contains("from 18 to 99") && e.contains("pre.origin"),
            "{e}"
        );
        assert!(store
            .answers(Some("P01"))
            .expect("answers")
            .iter()
            .all(|a| a.questionnaire != "pre"));
        s.submit(
            &mut store,
            &pre,
            &form(&[("age", "24"), ("origin", "Europe")], 1),
        )
        .expect("pre");
        let say = s.next(&store).expect("next").expect("say");
        assert!(matches!(say.step, PlannedStep::Say(_)));
        s.perform(&mut store, &say, &mut robots).expect("say");
        assert_eq!(
            robots.said,
            vec![("Blue".to_string(), "I ask first, Pirozhki fan".to_string())]
        );
        let task = s.next(&store).expect("next").expect("task");
        s.perform(&mut store, &task, &mut robots).expect("task");
    }
    // The process ends here (the store is dropped without finishing) and starts again.
    drop(store);
    let mut store = Store::open_for(&path, STUDY, "trust.yaml").expect("reopen");
    let again = Session::start(&study, &store, "P01", false);
    assert!(
        matches!(again, Err(StudyError::CodeUsed { steps_done: 4, .. })),
        "a code used twice is refused"
    );
    let s = Session::start(&study, &store, "P01", true).expect("resume");
    let next = s
        .next(&store)
        .expect("next")
        .expect("the trial questionnaire");
    assert_eq!(next.index, 4);
    assert_eq!(next.condition.as_deref(), Some("asks"));
    let answers = store.answers(Some("P01")).expect("answers");
    assert_eq!(
        answers.len(),
        3,
        "consent, age and origin kept: {answers:?}"
    );
    assert_eq!(store.runs().expect("runs").len(), 1);
    let mut sim = SimulatedParticipant::new(&study, 7, "P01");
    while let Some(step) = s.next(&store).expect("next") {
        if step.step.is_page() {
            let mut f = sim.answer(&s, &step);
            f.insert("step".into(), step.index.to_string());
            s.submit(&mut store, &step, &f).expect("page");
        } else {
            s.perform(&mut store, &step, &mut robots).expect("robot");
        }
    }
    store.finish("P01").expect("finish");
    assert_eq!(store.runs().expect("runs").len(), 2);
    assert_eq!(store.done_steps("P01").expect("steps").len(), 9);
    let p = store.participant("P01").expect("read").expect("P01");
    assert!(p.finished.is_some());
}

#[test]
fn a_file_of_another_protocol_is_refused() {
    let path = temp("other");
    Store::open_for(&path, STUDY, "trust.yaml").expect("store");
    let changed = STUDY.replace("I do not ask", "I never ask");
    match Store::open_for(&path, &changed, "trust2.yaml") {
        Err(StudyError::OtherProtocol { .. }) => {}
        other => panic!("expected OtherProtocol, got {:?}", other.err()),
    }
}

//! One participant's session: the study's steps laid out for their order of conditions, which
//! of them are done (from the store, so a session resumes where it stopped), the page a step
//! shows, the checking and storing of a page's answers, and the robot's steps through a
//! [`Conductor`] (speech through the HAL, task runs on the twin or a robot).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::protocol::{Condition, ItemKind, Speech, Step, Study, CHOICE};
use crate::store::{now, Answer, Participant, RunRecord, StepRecord, Store};
use crate::StudyError;

/// A step of one participant's session.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Planned {
    /// Its place in the session (what the store records).
    pub index: usize,
    pub step: PlannedStep,
    /// The condition of a step inside `trials`.
    pub condition: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum PlannedStep {
    Consent(String),
    Questionnaire(String),
    Say(String),
    Task(String),
    Choice { id: String, text: String },
}

impl PlannedStep {
    /// What the store calls it.
    pub fn kind(&self) -> &'static str {
        match self {
            PlannedStep::Consent(_) => "consent",
            PlannedStep::Questionnaire(_) => "questionnaire",
            PlannedStep::Say(_) => "say",
            PlannedStep::Task(_) => "task",
            PlannedStep::Choice { .. } => "choice",
        }
    }

    /// Answered on the page (the others the robot does).
    pub fn is_page(&self) -> bool {
        !matches!(self, PlannedStep::Say(_) | PlannedStep::Task(_))
    }
}

/// The steps of a session with conditions in `order` (condition ids).
pub fn plan(study: &Study, order: &[String]) -> Vec<Planned> {
    let mut out = Vec::new();
    for s in &study.steps {
        match s {
            Step::Trials(inner) => {
                for c in order {
                    for s in inner {
                        push(&mut out, s, Some(c.clone()));
                    }
                }
            }
            s => push(&mut out, s, None),
        }
    }
    out
}

fn push(out: &mut Vec<Planned>, s: &Step, condition: Option<String>) {
    let step = match s {
        Step::Consent(t) => PlannedStep::Consent(t.clone()),
        Step::Questionnaire(q) => PlannedStep::Questionnaire(q.clone()),
        Step::Say(t) => PlannedStep::Say(t.clone()),
        Step::Task(t) => PlannedStep::Task(t.clone()),
        Step::Choice(c) => PlannedStep::Choice {
            id: c.id.clone(),
            text: c.text.clone(),
        },
        Step::Trials(_) => return,
    };
    out.push(Planned {
        index: out.len(),
        step,
        condition,
    });
}

/// What the robots do in a session.
pub trait Conductor {
    /// `robot` says `text` (through the HAL `Speech`); returns when it is said.
    fn say(&mut self, robot: &str, text: &str) -> Result<(), StudyError>;
    /// Run the condition's task with this participant (the scenario with the condition's
    /// settings).
    fn run_task(
        &mut self,
        condition: &Condition,
        participant: &Participant,
    ) -> Result<RunRecord, StudyError>;
}

/// A question on a page, ready to show.
#[derive(Debug, Clone, Serialize)]
pub struct Question {
    /// The form field's name.
    pub field: String,
    pub text: String,
    pub kind: QuestionKind,
}

#[derive(Debug, Clone, Serialize)]
pub enum QuestionKind {
    /// Points from..to with their labels (may be empty).
    Rating {
        min: i64,
        max: i64,
        labels: Vec<String>,
    },
    Choice(Vec<String>),
    Number {
        min: f64,
        max: f64,
    },
    Text,
    /// Consent: a single box to tick.
    Agree,
}

/// One participant's session.
pub struct Session<'a> {
    pub study: &'a Study,
    pub participant: Participant,
    pub steps: Vec<Planned>,
}

impl<'a> Session<'a> {
    /// Enrol `code` (a new participant) or, with `resume`, go on with their session.
    pub fn start(
        study: &'a Study,
        store: &Store,
        code: &str,
        resume: bool,
    ) -> Result<Session<'a>, StudyError> {
        if !valid_code(code) {
            return Err(StudyError::BadCode {
                code: code.to_string(),
            });
        }
        let participant = match store.participant(code)? {
            Some(p) if resume => p,
            _ => store.enroll(code, study)?,
        };
        let steps = plan(study, &participant.conditions);
        Ok(Session {
            study,
            participant,
            steps,
        })
    }

    /// The session of a participant already enrolled.
    pub fn of(study: &'a Study, participant: Participant) -> Session<'a> {
        let steps = plan(study, &participant.conditions);
        Session {
            study,
            participant,
            steps,
        }
    }

    /// The first step not done yet.
    pub fn next(&self, store: &Store) -> Result<Option<Planned>, StudyError> {
        let done = store.done_steps(&self.participant.code)?;
        Ok(self
            .steps
            .iter()
            .find(|s| !done.contains(&s.index))
            .cloned())
    }

    /// The derived variables (e.g. `topic`) from what the participant has answered.
    pub fn derived(&self, store: &Store) -> Result<BTreeMap<String, String>, StudyError> {
        let answers = store.answers(Some(&self.participant.code))?;
        let mut out = BTreeMap::new();
        for (name, d) in &self.study.derive {
            let (q, item) = d.from.split_once('.').unwrap_or((&d.from, ""));
            let given = answers
                .iter()
                .find(|a| a.questionnaire == q && a.item == item)
                .map(|a| a.value.clone());
            let v = given
                .and_then(|g| d.map.get(&g).cloned())
                .unwrap_or_else(|| d.otherwise.clone());
            out.insert(name.clone(), v);
        }
        Ok(out)
    }

    /// `text` with `{name}` replaced by derived variables and the condition's label.
    pub fn fill(
        &self,
        text: &str,
        condition: Option<&Condition>,
        vars: &BTreeMap<String, String>,
    ) -> String {
        let mut out = text.to_string();
        for (k, v) in vars {
            out = out.replace(&format!("{{{k}}}"), v);
        }
        if let Some(c) = condition {
            out = out
                .replace("{robot}", &c.label)
                .replace("{condition}", &c.id);
        }
        out
    }

    /// The questions a page step asks.
    pub fn questions(&self, step: &Planned) -> Vec<Question> {
        match &step.step {
            PlannedStep::Consent(_) => vec![Question {
                field: "consent".into(),
                text: "I agree to take part".into(),
                kind: QuestionKind::Agree,
            }],
            PlannedStep::Questionnaire(q) => self
                .study
                .questionnaire(q)
                .map(|q| q.items.iter().map(|it| self.question(it)).collect())
                .unwrap_or_default(),
            PlannedStep::Choice { id, text } => {
                let c = self.study.choices().into_iter().find(|c| &c.id == id);
                vec![Question {
                    field: id.clone(),
                    text: text.clone(),
                    kind: QuestionKind::Choice(
                        c.map(|c| self.study.options(c)).unwrap_or_default(),
                    ),
                }]
            }
            _ => Vec::new(),
        }
    }

    fn question(&self, it: &crate::protocol::Item) -> Question {
        let kind = match &it.kind {
            ItemKind::Rating { scale, .. } => {
                let s = &self.study.scales[scale];
                QuestionKind::Rating {
                    min: s.min,
                    max: s.max,
                    labels: s.labels.clone(),
                }
            }
            ItemKind::Choice { options } => QuestionKind::Choice(options.clone()),
            ItemKind::Number { min, max } => QuestionKind::Number {
                min: *min,
                max: *max,
            },
            ItemKind::Text => QuestionKind::Text,
        };
        Question {
            field: it.id.clone(),
            text: it.text.clone(),
            kind,
        }
    }

    /// Check a page's answers (field -> text) and store them with the step, in one
    /// transaction. Every wrong or missing answer is named; nothing is stored then.
    pub fn submit(
        &self,
        store: &mut Store,
        step: &Planned,
        form: &BTreeMap<String, String>,
    ) -> Result<(), StudyError> {
        let at = now();
        let condition = step.condition.clone().unwrap_or_default();
        let (questionnaire, answers) = match &step.step {
            PlannedStep::Consent(_) => {
                if form.get("consent").is_none_or(|v| v != "yes") {
                    return Err(self.refused(
                        step,
                        vec!["consent: the participant must agree to go on".into()],
                    ));
                }
                (
                    "consent".to_string(),
                    vec![("consent".to_string(), "yes".to_string(), None)],
                )
            }
            PlannedStep::Questionnaire(q) => {
                let items = self
                    .study
                    .questionnaire(q)
                    .map(|q| q.items.as_slice())
                    .unwrap_or_default();
                let mut out = Vec::new();
                let mut wrong = Vec::new();
                for it in items {
                    match form.get(&it.id).map(|a| it.check(self.study, a)) {
                        Some(Ok((v, n))) => out.push((it.id.clone(), v, n)),
                        Some(Err(e)) => wrong.push(format!("{q}.{}: {e}", it.id)),
                        None => wrong.push(format!("{q}.{}: no answer", it.id)),
                    }
                }
                if !wrong.is_empty() {
                    return Err(self.refused(step, wrong));
                }
                (q.clone(), out)
            }
            PlannedStep::Choice { id, .. } => {
                let options = self
                    .study
                    .choices()
                    .into_iter()
                    .find(|c| &c.id == id)
                    .map(|c| self.study.options(c))
                    .unwrap_or_default();
                match form.get(id) {
                    Some(v) if options.contains(v) => {
                        (CHOICE.to_string(), vec![(id.clone(), v.clone(), None)])
                    }
                    v => {
                        return Err(self.refused(
                            step,
                            vec![format!(
                                "{id}: {} is not one of: {}",
                                v.map(|v| format!("\"{v}\""))
                                    .unwrap_or_else(|| "no answer".into()),
                                options.join(", ")
                            )],
                        ))
                    }
                }
            }
            _ => {
                return Err(self.refused(
                    step,
                    vec!["this step is the robot's, not the page's".into()],
                ))
            }
        };
        let answers: Vec<Answer> = answers
            .into_iter()
            .map(|(item, value, number)| Answer {
                code: self.participant.code.clone(),
                questionnaire: questionnaire.clone(),
                condition: condition.clone(),
                item,
                value,
                number,
                at,
            })
            .collect();
        let record = StepRecord {
            step: step.index,
            kind: step.step.kind().into(),
            condition,
            detail: String::new(),
            done: at,
        };
        store.record_page(&self.participant.code, &record, &answers)
    }

    fn refused(&self, step: &Planned, problems: Vec<String>) -> StudyError {
        StudyError::Answers {
            code: self.participant.code.clone(),
            step: step.index,
            problems,
        }
    }

    /// Do a robot step through `conductor` and store what it did.
    pub fn perform(
        &self,
        store: &mut Store,
        step: &Planned,
        conductor: &mut dyn Conductor,
    ) -> Result<(), StudyError> {
        let vars = self.derived(store)?;
        let done = self.act(step, &vars, conductor)?;
        record(store, &self.participant.code, done)
    }

    /// Do a robot step through `conductor` (the store need not be held meanwhile: a task
    /// run takes minutes, and the page keeps being served).
    pub fn act(
        &self,
        step: &Planned,
        vars: &BTreeMap<String, String>,
        conductor: &mut dyn Conductor,
    ) -> Result<Done, StudyError> {
        let Some(c) = step
            .condition
            .as_deref()
            .and_then(|c| self.study.condition(c))
        else {
            return Err(self.refused(step, vec!["a robot step needs a condition".into()]));
        };
        match &step.step {
            PlannedStep::Say(_) => {
                let text = self.fill(&self.speech(c, vars), Some(c), vars);
                conductor.say(&c.label, &text)?;
                Ok(Done::Said(StepRecord {
                    step: step.index,
                    kind: "say".into(),
                    condition: c.id.clone(),
                    detail: text,
                    done: now(),
                }))
            }
            PlannedStep::Task(_) => {
                let run = conductor.run_task(c, &self.participant)?;
                let record = StepRecord {
                    step: step.index,
                    kind: "task".into(),
                    condition: c.id.clone(),
                    detail: format!(
                        "{} in {:.2} s, {} collision(s), {} fault(s)",
                        if run.completed { "done" } else { "not done" },
                        run.time_s,
                        run.collisions,
                        run.faults
                    ),
                    done: now(),
                };
                Ok(Done::Ran(record, run))
            }
            _ => Err(self.refused(
                step,
                vec!["this step is the page's, not the robot's".into()],
            )),
        }
    }

    fn speech(&self, c: &Condition, vars: &BTreeMap<String, String>) -> String {
        match &c.speech {
            Some(Speech::One(t)) => t.clone(),
            Some(Speech::By(m)) => c
                .speech_by
                .as_ref()
                .and_then(|by| vars.get(by))
                .and_then(|v| m.get(v))
                .or_else(|| m.get("default"))
                .cloned()
                .unwrap_or_default(),
            None => String::new(),
        }
    }
}

/// What a robot step did, to be stored.
#[derive(Debug, Clone)]
pub enum Done {
    Said(StepRecord),
    Ran(StepRecord, RunRecord),
}

/// Store what a robot step did (with its step, in one transaction).
pub fn record(store: &mut Store, code: &str, done: Done) -> Result<(), StudyError> {
    match done {
        Done::Said(step) => store.record_step(code, &step),
        Done::Ran(step, run) => store.record_run(&step, &run),
    }
}

/// A participant code: letters, digits, '-' and '_', at most 32 (no names).
pub fn valid_code(code: &str) -> bool {
    !code.is_empty()
        && code.len() <= 32
        && code
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

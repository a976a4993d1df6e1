//! A yes/no dialogue as a state machine: questions whose yes and no branches ask another
//! question or end with something said and an outcome. An unrecognised (or missing) reply gets
//! one re-ask; a second one ends with the script's safe default.

use std::time::Duration;

use teamtree_hal::Time;

use crate::{Answer, AnswerSource, AnswerWords, EventKind, EventLog, IntentError};

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Branch<O> {
    Ask(usize),
    End { say: String, outcome: O },
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Question<O> {
    pub text: String,
    pub yes: Branch<O>,
    pub no: Branch<O>,
}

/// What a dialogue does next.
#[derive(Debug, Clone, PartialEq)]
pub enum Turn<O> {
    /// Say this and wait for a reply.
    Ask(String),
    /// Say this; the dialogue is over with this outcome. `by_default`: no understood answer.
    End {
        say: String,
        outcome: O,
        by_default: bool,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    NotStarted,
    Waiting { question: usize, reasked: bool },
    Finished,
}

/// One run of a yes/no script.
#[derive(Debug, Clone)]
pub struct Dialogue<O> {
    questions: Vec<Question<O>>,
    reask: String,
    default_say: String,
    default_outcome: O,
    state: State,
}

/// Fill `{object}`-style placeholders.
pub(crate) fn fill(template: &str, pairs: &[(&str, &str)]) -> String {
    let mut s = template.to_string();
    for (k, v) in pairs {
        s = s.replace(&format!("{{{k}}}"), v);
    }
    s
}

/// A phrase must contain each placeholder it is given.
pub(crate) fn check_phrase(
    name: &'static str,
    text: &str,
    placeholders: &[&'static str],
) -> Result<(), IntentError> {
    for p in placeholders {
        if !text.contains(p) {
            return Err(IntentError::BadPhrase {
                name,
                placeholder: p,
                text: text.to_string(),
            });
        }
    }
    Ok(())
}

impl<O: Clone> Dialogue<O> {
    /// `reask` may contain `{question}`.
    pub(crate) fn new(
        questions: Vec<Question<O>>,
        reask: &str,
        default_say: String,
        default_outcome: O,
    ) -> Dialogue<O> {
        Dialogue {
            questions,
            reask: reask.to_string(),
            default_say,
            default_outcome,
            state: State::NotStarted,
        }
    }

    pub fn is_finished(&self) -> bool {
        self.state == State::Finished
    }

    /// The first question.
    pub fn start(&mut self) -> Result<Turn<O>, IntentError> {
        if self.state != State::NotStarted {
            return Err(IntentError::DialogueState {
                state: self.state_name(),
                action: "start",
            });
        }
        Ok(self.go(Branch::Ask(0)))
    }

    fn state_name(&self) -> &'static str {
        match self.state {
            State::NotStarted => "not started",
            State::Waiting { .. } => "waiting for a reply",
            State::Finished => "finished",
        }
    }

    fn go(&mut self, b: Branch<O>) -> Turn<O> {
        match b {
            Branch::Ask(q) => {
                self.state = State::Waiting {
                    question: q,
                    reasked: false,
                };
                Turn::Ask(self.questions[q].text.clone())
            }
            Branch::End { say, outcome } => {
                self.state = State::Finished;
                Turn::End {
                    say,
                    outcome,
                    by_default: false,
                }
            }
        }
    }

    /// The reply to the pending question (`None`: the person did not answer in time).
    pub fn hear(&mut self, answer: Option<Answer>) -> Result<Turn<O>, IntentError> {
        let State::Waiting { question, reasked } = self.state else {
            return Err(IntentError::DialogueState {
                state: self.state_name(),
                action: "take a reply",
            });
        };
        let q = &self.questions[question];
        match answer.unwrap_or(Answer::Unrecognised) {
            Answer::Yes => Ok(self.go(q.yes.clone())),
            Answer::No => Ok(self.go(q.no.clone())),
            Answer::Unrecognised if !reasked => {
                let text = fill(&self.reask, &[("question", &q.text)]);
                self.state = State::Waiting {
                    question,
                    reasked: true,
                };
                Ok(Turn::Ask(text))
            }
            Answer::Unrecognised => {
                self.state = State::Finished;
                Ok(Turn::End {
                    say: self.default_say.clone(),
                    outcome: self.default_outcome.clone(),
                    by_default: true,
                })
            }
        }
    }
}

/// A dialogue in progress against an [`AnswerSource`], recording every turn.
#[derive(Debug, Clone)]
pub struct RunningDialogue<O> {
    dialogue: Dialogue<O>,
    question: String,
    asked_at: Time,
}

impl<O: Clone> RunningDialogue<O> {
    /// Start: say the first question (recorded).
    pub fn begin(
        mut dialogue: Dialogue<O>,
        at: Time,
        log: &mut EventLog,
    ) -> Result<RunningDialogue<O>, IntentError> {
        let question = match dialogue.start()? {
            Turn::Ask(q) => q,
            // Scripts always start with a question.
            Turn::End { say, .. } => say,
        };
        log.push(
            at,
            EventKind::Said {
                text: question.clone(),
            },
        );
        Ok(RunningDialogue {
            dialogue,
            question,
            asked_at: at,
        })
    }

    /// Poll for a reply; `Ok(None)` while waiting. A reply that has not come within `timeout`
    /// counts as not understood. Returns the outcome and whether it was the safe default.
    pub fn poll(
        &mut self,
        source: &mut dyn AnswerSource,
        words: &AnswerWords,
        timeout: Duration,
        at: Time,
        log: &mut EventLog,
    ) -> Result<Option<(O, bool)>, IntentError> {
        let answer = match source.poll(&self.question) {
            Some(text) => {
                let a = words.classify(&text);
                log.push(at, EventKind::Heard { text, answer: a });
                Some(a)
            }
            None if at.saturating_sub(self.asked_at) >= timeout => None,
            None => return Ok(None),
        };
        match self.dialogue.hear(answer)? {
            Turn::Ask(q) => {
                log.push(at, EventKind::Said { text: q.clone() });
                self.question = q;
                self.asked_at = at;
                Ok(None)
            }
            Turn::End {
                say,
                outcome,
                by_default,
            } => {
                if by_default {
                    log.push(at, EventKind::DefaultTaken);
                }
                log.push(at, EventKind::Said { text: say });
                Ok(Some((outcome, by_default)))
            }
        }
    }
}

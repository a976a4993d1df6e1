//! [`SpokenFaults`]: the seed's fault dialogues (3.3) held through a robot's [`Speech`]
//! device while the member loop goes on: the robot asks, the person answers aloud (or types),
//! and the resolution decides who finishes the behavior.
//!
//! What each resolution does here, where nothing but the robot's own devices observes the
//! workcell: robot_retry and robot_finish give the behavior back to this robot after a pause
//! (the person has put the object back, or within reach); human_finish and collab_finish take
//! the person's word that they do it, and the behavior counts as done.

use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{Speech, Time};
use teamtree_intent::{
    AnswerSource, AnswerWords, EventKind, Fault, FaultHandler, FaultKind, FaultPhrases,
    FaultResolution,
};
use teamtree_runtime::{Agent, RuntimeError, Supervisor};
use teamtree_tree::NodeId;

/// A robot pauses this long after robot_retry before it takes the behavior again.
pub const RETRY_AFTER: Duration = Duration::from_secs(3);

/// Replies heard on a [`Speech`] device, without waiting. A reply is what is heard after
/// its question: what the device heard before a new question (an answer to another robot
/// sharing the microphone, a word said to nobody) is dropped when the question first polls,
/// which can be before the question is spoken.
pub struct SpeechAnswers {
    speech: Arc<dyn Speech>,
    question: Option<String>,
}

impl SpeechAnswers {
    pub fn new(speech: Arc<dyn Speech>) -> SpeechAnswers {
        SpeechAnswers {
            speech,
            question: None,
        }
    }

    fn heard(&self) -> Option<String> {
        match self.speech.listen(Duration::ZERO) {
            Ok(u) => u.map(|u| u.text),
            Err(e) => {
                tracing::warn!("speech: {e}");
                None
            }
        }
    }
}

impl AnswerSource for SpeechAnswers {
    fn poll(&mut self, question: &str) -> Option<String> {
        if self.question.as_deref() != Some(question) {
            self.question = Some(question.to_string());
            while let Some(stale) = self.heard() {
                tracing::debug!("dropped \"{stale}\", heard before \"{question}\"");
            }
            return None;
        }
        self.heard()
    }
}

/// A line for the member's log: what was said or decided.
pub type Said = (Time, String);

/// Prints a line as it happens: (when, what).
pub type Printer = Box<dyn FnMut(Time, &str) + Send>;

pub struct SpokenFaults {
    speech: Arc<dyn Speech>,
    handler: FaultHandler<SpeechAnswers>,
    /// Events of the handler's log already spoken.
    spoken: usize,
    open: Option<(NodeId, f64)>,
    retries: Vec<(Time, NodeId, f64)>,
    /// What happened, for the caller to print.
    pub lines: Vec<Said>,
    printer: Option<Printer>,
}

impl SpokenFaults {
    pub fn new(speech: Arc<dyn Speech>) -> Result<SpokenFaults, teamtree_intent::IntentError> {
        let handler = FaultHandler::new(
            SpeechAnswers::new(speech.clone()),
            FaultPhrases::default(),
            AnswerWords::default(),
        )?;
        Ok(SpokenFaults {
            speech,
            handler,
            spoken: 0,
            open: None,
            retries: Vec::new(),
            lines: Vec::new(),
            printer: None,
        })
    }

    /// Give a fault dialogue this long for each answer before re-asking.
    pub fn answer_timeout(mut self, d: Duration) -> SpokenFaults {
        self.handler.answer_timeout = d;
        self
    }

    /// Print every line as it happens (it is kept in `lines` too).
    pub fn printer(mut self, p: Printer) -> SpokenFaults {
        self.printer = Some(p);
        self
    }

    fn note(&mut self, at: Time, what: String) {
        if let Some(p) = self.printer.as_mut() {
            p(at, &what);
        }
        self.lines.push((at, what));
    }

    /// Say what the dialogue said since the last call, through the speech device.
    fn speak(&mut self, agent: &Agent) -> Result<(), RuntimeError> {
        let mut said = Vec::new();
        for e in &self.handler.log.events[self.spoken..] {
            match &e.kind {
                EventKind::Said { text } => {
                    self.speech
                        .say(text)
                        .map_err(|source| RuntimeError::Device {
                            agent: agent.id().to_string(),
                            source,
                        })?;
                    said.push((e.at, format!("says \"{text}\"")));
                }
                EventKind::Heard { text, answer } => {
                    said.push((e.at, format!("heard \"{text}\" ({answer:?})")));
                }
                _ => {}
            }
        }
        self.spoken = self.handler.log.events.len();
        for (at, what) in said {
            self.note(at, what);
        }
        Ok(())
    }

    fn settle(&mut self, agent: &mut Agent, res: FaultResolution, now: Time) {
        let Some((node, potential)) = self.open.take() else {
            return;
        };
        self.note(now, format!("fault settled: {}", res.as_str()));
        match res {
            FaultResolution::RobotRetry | FaultResolution::RobotFinish => {
                agent.keep_for_self(node);
                self.retries.push((now + RETRY_AFTER, node, potential));
            }
            FaultResolution::HumanFinish | FaultResolution::CollabFinish => {
                agent.observe_done(node);
            }
        }
    }
}

impl Supervisor<Fault> for SpokenFaults {
    fn fault(
        &mut self,
        agent: &mut Agent,
        node: NodeId,
        fault: &Fault,
        now: Time,
    ) -> Result<(), RuntimeError> {
        let what = format!("{:?} the {}: {}", fault.kind, fault.object, fault.detail);
        agent.fail(node, &what, now);
        let potential = agent.node_state(node).activation_potential;
        agent.set_potential(node, 0.0);
        if fault.kind == FaultKind::Unreachable && agent.live_peers().next().is_some() {
            // Another arm may reach it: no question, the team takes it over.
            self.note(
                now,
                format!(
                    "leaves the {} to the team: out of this arm's reach",
                    fault.object
                ),
            );
            return Ok(());
        }
        if self.handler.busy() {
            // One dialogue at a time: this one waits for a retry.
            self.retries.push((now + RETRY_AFTER, node, potential));
            return Ok(());
        }
        self.handler
            .report(fault.clone(), now)
            .map_err(|e| RuntimeError::Agent {
                agent: agent.id().to_string(),
                what: format!("fault dialogue: {e}"),
            })?;
        self.open = Some((node, potential));
        self.speak(agent)
    }

    fn pass(&mut self, agent: &mut Agent, now: Time) -> Result<(), RuntimeError> {
        self.retries.retain(|(when, node, p)| {
            if *when > now {
                return true;
            }
            agent.set_potential(*node, *p);
            false
        });
        if self.handler.busy() {
            let res = self.handler.poll(now).map_err(|e| RuntimeError::Agent {
                agent: agent.id().to_string(),
                what: format!("fault dialogue: {e}"),
            })?;
            self.speak(agent)?;
            if let Some(res) = res {
                self.settle(agent, res, now);
            }
        }
        Ok(())
    }

    fn busy(&self) -> bool {
        self.handler.busy() || !self.retries.is_empty()
    }
}

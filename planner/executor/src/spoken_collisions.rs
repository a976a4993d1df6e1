//! [`SpokenCollisions`]: the seed's collision dialogue (4.3, Fig. 4.5) held through a robot's
//! [`Speech`] device. When the runtime finds this robot and a person on one behavior (or on two
//! alternatives of one OR), it asks this hook; the hook asks the person aloud ("It appears
//! that you are going to grab the cup. Should I grab the cup?"), listens without blocking the
//! member loop, and answers the runtime once the dialogue ends: "yes" lets the robot go on,
//! "no" or no understandable answer (after one re-ask) makes the robot yield, the seed's safe
//! default.

use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{Speech, Time};
use teamtree_intent::{AnswerWords, CollisionPhrases, DialogueHook, EventKind, IntentError};
use teamtree_runtime::{Collision, CollisionHook, CollisionResolution};
use teamtree_tree::FlatTree;

use crate::spoken_faults::{Printer, Said, SpeechAnswers};

pub struct SpokenCollisions {
    speech: Arc<dyn Speech>,
    hook: DialogueHook<SpeechAnswers>,
    /// Events of the dialogue's log already spoken or printed.
    spoken: usize,
    /// What was said and decided, for the caller.
    pub lines: Vec<Said>,
    printer: Option<Printer>,
}

impl SpokenCollisions {
    pub fn new(tree: &FlatTree, speech: Arc<dyn Speech>) -> Result<SpokenCollisions, IntentError> {
        let hook = DialogueHook::new(
            tree,
            SpeechAnswers::new(speech.clone()),
            CollisionPhrases::default(),
            AnswerWords::default(),
        )?;
        Ok(SpokenCollisions {
            speech,
            hook,
            spoken: 0,
            lines: Vec::new(),
            printer: None,
        })
    }

    /// Give the person this long for each answer before re-asking.
    pub fn answer_timeout(mut self, d: Duration) -> SpokenCollisions {
        self.hook.answer_timeout = d;
        self
    }

    /// Print every line as it happens (it is kept in `lines` too).
    pub fn printer(mut self, p: Printer) -> SpokenCollisions {
        self.printer = Some(p);
        self
    }

    /// The collisions settled so far, with how each ended.
    pub fn settled(&self) -> usize {
        self.hook.outcomes.len()
    }

    fn note(&mut self, at: Time, what: String) {
        if let Some(p) = self.printer.as_mut() {
            p(at, &what);
        }
        self.lines.push((at, what));
    }

    /// Say what the dialogue said since the last call; print what was heard and decided.
    fn speak(&mut self) {
        let mut out = Vec::new();
        for e in &self.hook.log.events[self.spoken..] {
            match &e.kind {
                EventKind::Collision {
                    human,
                    robot_object,
                    human_object,
                    ..
                } => out.push((
                    e.at,
                    format!(
                        "collision with {human}: I am on the {robot_object}, they go for the {human_object}"
                    ),
                )),
                EventKind::Said { text } => {
                    if let Err(err) = self.speech.say(text) {
                        // The dialogue goes on: an unheard question times out into the
                        // safe default (the robot yields).
                        tracing::warn!("speech: {err}");
                    }
                    out.push((e.at, format!("says \"{text}\"")));
                }
                EventKind::Heard { text, answer } => {
                    out.push((e.at, format!("heard \"{text}\" ({answer:?})")))
                }
                EventKind::CollisionSettled { outcome } => out.push((
                    e.at,
                    format!(
                        "collision settled: {}",
                        match outcome.resolution() {
                            CollisionResolution::RobotContinues => "robot-continues",
                            _ => "human-continues",
                        }
                    ),
                )),
                _ => {}
            }
        }
        self.spoken = self.hook.log.events.len();
        for (at, what) in out {
            self.note(at, what);
        }
    }
}

impl CollisionHook for SpokenCollisions {
    fn on_collision(&mut self, c: &Collision) -> CollisionResolution {
        let r = self.hook.on_collision(c);
        self.speak();
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::VecDeque;
    use std::sync::Mutex;
    use teamtree_hal::{HalError, Utterance};
    use teamtree_runtime::AgentId;

    /// A person beside the robot: hears what it says, replies with the next scripted answer
    /// to every question (a line ending in '?').
    #[derive(Default)]
    struct Person {
        said: Mutex<Vec<String>>,
        replies: Mutex<VecDeque<String>>,
        pending: Mutex<VecDeque<String>>,
    }

    impl Speech for Person {
        fn say(&self, text: &str) -> Result<(), HalError> {
            self.said.lock().unwrap().push(text.to_string());
            if text.trim_end().ends_with('?') {
                if let Some(r) = self.replies.lock().unwrap().pop_front() {
                    self.pending.lock().unwrap().push_back(r);
                }
            }
            Ok(())
        }
        fn listen(&self, _: Duration) -> Result<Option<Utterance>, HalError> {
            Ok(self
                .pending
                .lock()
                .unwrap()
                .pop_front()
                .map(|text| Utterance {
                    stamp: Time::ZERO,
                    text,
                    confidence: 1.0,
                }))
        }
    }

    fn collide(replies: &[&str]) -> (CollisionResolution, Vec<String>, Vec<String>) {
        let tree =
            FlatTree::new(&teamtree_tree::parse("((PLACE cup)THEN(PLACE apple))").expect("tree"));
        let person = Arc::new(Person::default());
        person
            .replies
            .lock()
            .unwrap()
            .extend(replies.iter().map(|r| r.to_string()));
        let mut hook = SpokenCollisions::new(&tree, person.clone())
            .expect("hook")
            .answer_timeout(Duration::from_secs(2));
        let cup = tree.find_object("cup").expect("cup");
        let mut r = CollisionResolution::Pending;
        for tick in 0..100u64 {
            let c = Collision {
                at: Time::from_secs_f64(tick as f64 * 0.1),
                robot: AgentId::new("left"),
                robot_node: cup,
                human: AgentId::new("human1"),
                human_node: cup,
                episode: 1,
            };
            r = hook.on_collision(&c);
            if r != CollisionResolution::Pending {
                break;
            }
        }
        let said = person.said.lock().unwrap().clone();
        let lines = hook.lines.iter().map(|(_, l)| l.clone()).collect();
        (r, said, lines)
    }

    #[test]
    fn yes_lets_the_robot_go_on_and_every_line_is_spoken() {
        let (r, said, lines) = collide(&["yes"]);
        assert_eq!(r, CollisionResolution::RobotContinues);
        assert_eq!(
            said,
            [
                "It appears that you are going to grab the cup. Should I grab the cup?",
                "Alright I will place the cup."
            ]
        );
        assert!(
            lines
                .iter()
                .any(|l| l == "collision settled: robot-continues"),
            "{lines:?}"
        );
        assert!(
            lines.iter().any(|l| l.starts_with("collision with human1")),
            "{lines:?}"
        );
    }

    #[test]
    fn no_makes_the_robot_yield() {
        let (r, said, _) = collide(&["No"]);
        assert_eq!(r, CollisionResolution::HumanContinues);
        assert_eq!(
            said.last().map(String::as_str),
            Some("Okay, then please place the cup. Thank you.")
        );
    }

    #[test]
    fn silence_is_asked_again_then_the_robot_yields() {
        let (r, said, lines) = collide(&[]);
        assert_eq!(r, CollisionResolution::HumanContinues);
        assert_eq!(said.len(), 3, "question, re-ask, safe default: {said:?}");
        assert!(said[1].starts_with("Sorry, I did not understand."));
        assert!(lines
            .iter()
            .any(|l| l == "collision settled: human-continues"));
    }
}

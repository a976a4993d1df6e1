//! The run's dialogues go through the robot's `Speech` device on the twin
//! (`teamtree_sim::SimSpeech`: text, or espeak-ng + pocketsphinx audio), as they would through
//! sound_play and a recogniser on the robot. The simulated person hears each question and
//! answers by policy; the robot understands what its `Speech` hears.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use teamtree_hal::Speech;
use teamtree_intent::AnswerSource;
use teamtree_sim::{Said, SimSpeech, SpeechRoom};

/// Who is being asked now and what they mean to answer, question by question.
#[derive(Debug, Clone)]
pub struct Asked {
    /// Which dialogue this is (a new key starts a new dialogue: its first question is said
    /// even if it is worded like the last one).
    pub key: String,
    /// The robot agent that asks.
    pub robot: String,
    pub person: String,
    /// The person's answers to the dialogue's questions, in order; a re-ask ("did not
    /// understand") gets the last answer again.
    pub answers: VecDeque<String>,
    last: Option<String>,
}

impl Asked {
    pub fn new(
        key: &str,
        robot: &str,
        person: &str,
        answers: impl IntoIterator<Item = String>,
    ) -> Asked {
        Asked {
            key: key.to_string(),
            robot: robot.to_string(),
            person: person.to_string(),
            answers: answers.into_iter().collect(),
            last: None,
        }
    }
}

struct Shared {
    asked: Option<Asked>,
    /// Questions said through the device by `poll` (so the hook does not say them twice).
    said_questions: Vec<String>,
    last_question: Option<String>,
    /// Device errors (the dialogue goes on as if nobody answered; the run reports them).
    errors: Vec<String>,
    /// How much of the room's log has been turned into turns.
    drained: usize,
    /// Whether the simulated person answers (false: answers come from elsewhere, the live
    /// view's page, through [`Voice::answer`]).
    scripted: bool,
}

/// The robot's voice in a run: its speech device, the room, and who is being asked.
#[derive(Clone)]
pub struct Voice {
    room: Arc<SpeechRoom>,
    shared: Arc<Mutex<Shared>>,
}

impl Voice {
    pub fn new(room: Arc<SpeechRoom>) -> Voice {
        Voice {
            room,
            shared: Arc::new(Mutex::new(Shared {
                asked: None,
                said_questions: Vec::new(),
                last_question: None,
                errors: Vec::new(),
                drained: 0,
                scripted: true,
            })),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The asking robot's speech device.
    fn speech(&self) -> SimSpeech {
        let robot = self
            .lock()
            .asked
            .as_ref()
            .map(|a| a.robot.clone())
            .unwrap_or_else(|| "robot".into());
        self.room.speech_as(&robot)
    }

    /// The simulated people stop answering: every answer comes through [`Voice::answer`].
    pub fn answers_from_elsewhere(&self) {
        self.lock().scripted = false;
    }

    /// The person being asked says `text` (an answer given on the live view's page): the
    /// robot hears it through its speech device like a spoken one. Nobody asked: ignored.
    pub fn answer(&self, text: &str) {
        let person = self.lock().asked.as_ref().map(|a| a.person.clone());
        if let Some(person) = person {
            if let Err(e) = self.room.person_says(&person, text) {
                self.lock().errors.push(e.to_string());
            }
        }
    }

    /// Set who the next questions are for (the same key again keeps the dialogue's state).
    pub fn ask(&self, mut asked: Asked) {
        let mut g = self.lock();
        if !g.scripted {
            asked.answers.clear();
        }
        if g.asked.as_ref().map(|a| &a.key) != Some(&asked.key) {
            g.last_question = None;
            g.asked = Some(asked);
        }
    }

    /// Say a robot line that is not a question (the dialogue's replies), unless `poll` said it.
    pub fn say_line(&self, text: &str) {
        let mut g = self.lock();
        if let Some(i) = g.said_questions.iter().position(|q| q == text) {
            g.said_questions.remove(i);
            return;
        }
        drop(g);
        if let Err(e) = self.speech().say(text) {
            self.lock().errors.push(e.to_string());
        }
    }

    /// What was said in the room since the last call.
    pub fn take_said(&self) -> Vec<Said> {
        let log = self.room.log();
        let mut g = self.lock();
        let new = log
            .get(g.drained..)
            .map(<[Said]>::to_vec)
            .unwrap_or_default();
        g.drained = log.len();
        new
    }

    /// Device errors since the last call.
    pub fn take_errors(&self) -> Vec<String> {
        std::mem::take(&mut self.lock().errors)
    }

    /// An [`AnswerSource`] for the intent system's dialogues.
    pub fn answers(&self) -> SpokenAnswers {
        SpokenAnswers {
            voice: self.clone(),
        }
    }
}

/// The robot asks through its speech device; the person hears and answers; the robot takes
/// what it heard.
pub struct SpokenAnswers {
    voice: Voice,
}

impl AnswerSource for SpokenAnswers {
    fn poll(&mut self, question: &str) -> Option<String> {
        let v = &self.voice;
        let new_question = v.lock().last_question.as_deref() != Some(question);
        if new_question {
            match v.speech().say(question) {
                Ok(()) => {
                    let mut g = v.lock();
                    g.said_questions.push(question.to_string());
                    g.last_question = Some(question.to_string());
                }
                Err(e) => v.lock().errors.push(e.to_string()),
            }
            // The person heard it and answers.
            let reply = {
                let mut g = v.lock();
                g.asked.as_mut().and_then(|a| {
                    let again = question.contains("did not understand");
                    let r = if again {
                        a.last.clone()
                    } else {
                        a.answers.pop_front()
                    };
                    if r.is_some() {
                        a.last = r.clone();
                    }
                    r.map(|r| (a.person.clone(), r))
                })
            };
            if let Some((person, reply)) = reply {
                if let Err(e) = v.room.person_says(&person, &reply) {
                    v.lock().errors.push(e.to_string());
                }
            }
        }
        match v.speech().listen(Duration::ZERO) {
            Ok(u) => u.map(|u| u.text),
            Err(e) => {
                v.lock().errors.push(e.to_string());
                None
            }
        }
    }
}

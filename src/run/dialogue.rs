//! The collision dialogue (seed §4.3) in a run: the intent system's dialogue
//! (`teamtree_intent::DialogueHook`: the seed's phrases, one re-ask, then the safe default)
//! spoken through the robot's speech device ([`Voice`]); the simulated person's policy answers.

use std::collections::BTreeMap;
use std::sync::Arc;

use teamtree_hal::Time;
use teamtree_intent::{
    AnswerWords, CollisionPhrases, DialogueHook as IntentDialogue, EventKind, Party, Undo,
};
use teamtree_runtime::{AgentId, Collision, CollisionHook, CollisionResolution};
use teamtree_tree::{FlatTree, NodeId};

use super::error::RunError;
use super::person::answer_of;
use super::scenario::{Answer, DialogueMode, HumanFile};
use super::voice::{Asked, SpokenAnswers, Voice};

/// One spoken line.
#[derive(Debug, Clone, PartialEq)]
pub struct Spoken {
    pub at: Time,
    pub speaker: String,
    /// What the speaker meant.
    pub text: String,
    /// What the robot heard, when it differs (audio recognition).
    pub heard: Option<String>,
    /// The object the dialogue is about.
    pub object: String,
    /// On the last turn: how it ended (robot-continues / human-continues).
    pub resolution: Option<String>,
}

/// The collision hook the robots tick with.
pub struct DialogueHook {
    tree: Arc<FlatTree>,
    mode: DialogueMode,
    people: BTreeMap<String, HumanFile>,
    voice: Voice,
    inner: IntentDialogue<SpokenAnswers>,
    /// How much of the intent dialogue's log and outcomes has been taken.
    events_seen: usize,
    outcomes_seen: usize,
    /// Lines said since the last `take_lines`.
    lines: Vec<Spoken>,
    /// People told to move on: (person, behavior they were on).
    pub told_to_move_on: Vec<(AgentId, NodeId)>,
    /// OR collisions: the loser's alternative to undo.
    pub undos: Vec<(AgentId, Undo)>,
}

impl DialogueHook {
    pub fn new(
        tree: Arc<FlatTree>,
        mode: DialogueMode,
        people: &[HumanFile],
        voice: Voice,
    ) -> Result<DialogueHook, RunError> {
        let inner = IntentDialogue::new(
            &tree,
            voice.answers(),
            CollisionPhrases::default(),
            AnswerWords::default(),
        )
        .map_err(|e| RunError::Device {
            agent: "dialogue".into(),
            reason: e.to_string(),
        })?;
        Ok(DialogueHook {
            tree,
            mode,
            people: people.iter().map(|h| (h.name.clone(), h.clone())).collect(),
            voice,
            inner,
            events_seen: 0,
            outcomes_seen: 0,
            lines: Vec::new(),
            told_to_move_on: Vec::new(),
            undos: Vec::new(),
        })
    }

    pub fn take_lines(&mut self) -> Vec<Spoken> {
        std::mem::take(&mut self.lines)
    }

    fn object_of(&self, n: NodeId) -> String {
        self.tree
            .node(n)
            .behavior()
            .map(|b| b.object.clone())
            .unwrap_or_default()
    }
}

impl CollisionHook for DialogueHook {
    fn on_collision(&mut self, c: &Collision) -> CollisionResolution {
        let theirs = self.object_of(c.human_node);
        let answer = match self.mode {
            DialogueMode::LetRobot => Answer::Yes,
            DialogueMode::KeepIt => Answer::No,
            DialogueMode::Human => self
                .people
                .get(c.human.as_str())
                .map(|h| answer_of(h, &theirs))
                // Someone the scenario does not know says nothing: the dialogue times out
                // into the seed's safe default (the robot yields).
                .unwrap_or(Answer::No),
        };
        let word = match answer {
            Answer::Yes => "Yes",
            Answer::No => "No",
        };
        let known = self.people.contains_key(c.human.as_str());
        self.voice.ask(Asked::new(
            &format!(
                "collision {} {} {} {}",
                c.human, c.human_node.0, c.robot_node.0, c.episode
            ),
            c.robot.as_str(),
            c.human.as_str(),
            known.then(|| word.to_string()),
        ));
        let resolution = self.inner.on_collision(c);
        // The robot's closing lines go through the device too.
        let events = &self.inner.log.events;
        for e in events.get(self.events_seen..).unwrap_or_default() {
            if let EventKind::Said { text } = &e.kind {
                self.voice.say_line(text);
            }
        }
        self.events_seen = events.len();
        let settled = self
            .inner
            .outcomes
            .get(self.outcomes_seen..)
            .map(<[_]>::to_vec)
            .unwrap_or_default();
        self.outcomes_seen = self.inner.outcomes.len();
        let said = self.voice.take_said();
        let last = said.len().saturating_sub(1);
        for (i, s) in said.into_iter().enumerate() {
            let end = settled.last().filter(|_| i == last).map(|(_, o)| {
                match o.resolution() {
                    CollisionResolution::RobotContinues => "robot-continues",
                    _ => "human-continues",
                }
                .to_string()
            });
            self.lines.push(Spoken {
                at: c.at,
                heard: s.heard.filter(|h| !h.eq_ignore_ascii_case(&s.text)),
                speaker: s.speaker,
                text: s.text,
                object: theirs.clone(),
                resolution: end,
            });
        }
        for (col, outcome) in settled {
            if outcome.resolution() == CollisionResolution::RobotContinues {
                self.told_to_move_on
                    .push((col.human.clone(), col.human_node));
            }
            if let Some(u) = outcome.undo {
                let who = match u.who {
                    Party::Human => col.human.clone(),
                    Party::Robot => col.robot.clone(),
                };
                self.undos.push((who, u));
            }
        }
        resolution
    }
}

//! The collision dialogue (seed §4.3): the robot asks, the simulated person's policy answers,
//! and the answer settles who goes on.

use std::collections::BTreeMap;
use std::sync::Arc;

use teamtree_hal::Time;
use teamtree_runtime::{AgentId, Collision, CollisionHook, CollisionResolution};
use teamtree_tree::{FlatTree, NodeId};

use super::person::answer_of;
use super::scenario::{Answer, DialogueMode, HumanFile};

/// One spoken line.
#[derive(Debug, Clone, PartialEq)]
pub struct Spoken {
    pub at: Time,
    pub speaker: String,
    pub text: String,
    /// The object the dialogue is about.
    pub object: String,
    /// On the last turn: how it ended (robot-continues / human-continues).
    pub resolution: Option<String>,
}

/// The robot's question: the person reaches for `theirs` while the robot is on `mine` (the
/// same object, or another alternative of one OR).
pub fn question(theirs: &str, mine: &str) -> String {
    format!("It appears that you are going to grab the {theirs}. Should I grab the {mine}?")
}

/// The robot's reply to the person's answer.
pub fn reply(theirs: &str, mine: &str, answer: Answer) -> String {
    match answer {
        Answer::Yes => format!("Alright I will place the {mine}."),
        Answer::No => format!("Okay, then please place the {theirs}. Thank you."),
    }
}

/// The collision hook the robots tick with.
pub struct DialogueHook {
    tree: Arc<FlatTree>,
    mode: DialogueMode,
    people: BTreeMap<String, HumanFile>,
    answers: BTreeMap<(AgentId, NodeId), CollisionResolution>,
    /// Lines said since the last `take_lines`.
    lines: Vec<Spoken>,
    /// People told to move on: (person, behavior they were on).
    pub told_to_move_on: Vec<(AgentId, NodeId)>,
}

impl DialogueHook {
    pub fn new(tree: Arc<FlatTree>, mode: DialogueMode, people: &[HumanFile]) -> DialogueHook {
        DialogueHook {
            tree,
            mode,
            people: people.iter().map(|h| (h.name.clone(), h.clone())).collect(),
            answers: BTreeMap::new(),
            lines: Vec::new(),
            told_to_move_on: Vec::new(),
        }
    }

    pub fn take_lines(&mut self) -> Vec<Spoken> {
        std::mem::take(&mut self.lines)
    }
}

impl CollisionHook for DialogueHook {
    fn on_collision(&mut self, c: &Collision) -> CollisionResolution {
        let key = (c.human.clone(), c.human_node);
        if let Some(r) = self.answers.get(&key) {
            return *r;
        }
        let object_of = |n: NodeId| {
            self.tree
                .node(n)
                .behavior()
                .map(|b| b.object.clone())
                .unwrap_or_default()
        };
        let (mine, theirs) = (object_of(c.robot_node), object_of(c.human_node));
        let answer = match self.mode {
            DialogueMode::LetRobot => Answer::Yes,
            DialogueMode::KeepIt => Answer::No,
            DialogueMode::Human => self
                .people
                .get(c.human.as_str())
                .map(|h| answer_of(h, &theirs))
                // Someone the scenario does not know: the seed's safe default, yield.
                .unwrap_or(Answer::No),
        };
        let say = |speaker: &str, text: String| Spoken {
            at: c.at,
            speaker: speaker.to_string(),
            text,
            object: theirs.clone(),
            resolution: None,
        };
        self.lines
            .push(say(c.robot.as_str(), question(&theirs, &mine)));
        self.lines.push(say(
            c.human.as_str(),
            match answer {
                Answer::Yes => "Yes".into(),
                Answer::No => "No".into(),
            },
        ));
        self.lines.push(Spoken {
            resolution: Some(
                match answer {
                    Answer::Yes => "robot-continues",
                    Answer::No => "human-continues",
                }
                .into(),
            ),
            ..say(c.robot.as_str(), reply(&theirs, &mine, answer))
        });
        let r = match answer {
            Answer::Yes => {
                self.told_to_move_on.push(key.clone());
                CollisionResolution::RobotContinues
            }
            Answer::No => CollisionResolution::HumanContinues,
        };
        self.answers.insert(key, r);
        r
    }
}

//! The seed's collision dialogue (4.1.3), and the runtime's [`CollisionHook`] on top of it.

use std::collections::BTreeMap;
use std::time::Duration;

use serde::Serialize;
use teamtree_runtime::{AgentId, Collision, CollisionHook, CollisionResolution};
use teamtree_tree::{FlatKind, FlatTree, NodeId};

use crate::dialogue::{check_phrase, fill, Branch, Dialogue, Question, RunningDialogue};
use crate::{AnswerSource, AnswerWords, EventKind, EventLog, IntentError, Party};

/// What the robot says. `{object}` is the contested object; in the OR forms `{robot_object}`
/// and `{human_object}` are the two alternatives; `{question}` in `reask` is the question.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CollisionPhrases {
    pub ask: String,
    pub robot_continues: String,
    pub human_continues: String,
    pub default_yield: String,
    pub ask_or: String,
    pub robot_continues_or: String,
    pub human_continues_or: String,
    pub default_yield_or: String,
    pub reask: String,
}

impl Default for CollisionPhrases {
    fn default() -> CollisionPhrases {
        let s = |x: &str| x.to_string();
        CollisionPhrases {
            ask: s("It appears that you are going to grab the {object}. Should I grab the {object}?"),
            robot_continues: s("Alright I will place the {object}."),
            human_continues: s("Okay, then please place the {object}. Thank you."),
            default_yield: s("I did not understand. I will leave the {object} to you: please place the {object}. Thank you."),
            ask_or: s("It appears that you are going to grab the {human_object}. Should I grab the {robot_object}?"),
            robot_continues_or: s("Alright I will place the {robot_object}. Please put the {human_object} back."),
            human_continues_or: s("Okay, then please place the {human_object}. Thank you. I will put the {robot_object} back."),
            default_yield_or: s("I did not understand. I will leave it to you: please place the {human_object}. Thank you. I will put the {robot_object} back."),
            reask: s("Sorry, I did not understand. {question} Please say yes or no."),
        }
    }
}

impl CollisionPhrases {
    /// The person's side of the dialogue: if `line` (something a robot said) asks the
    /// collision question, or asks it again, the object the person was seen going for.
    /// `objects` are the tree's objects.
    pub fn asked_about(&self, line: &str, objects: &[String]) -> Option<String> {
        let asks = |q: &str| line.contains(q);
        for h in objects {
            if asks(&fill(&self.ask, &[("object", h)])) {
                return Some(h.clone());
            }
            let or_form = objects.iter().any(|r| {
                r != h
                    && asks(&fill(
                        &self.ask_or,
                        &[("human_object", h), ("robot_object", r)],
                    ))
            });
            if or_form {
                return Some(h.clone());
            }
        }
        None
    }

    pub fn validate(&self) -> Result<(), IntentError> {
        check_phrase("ask", &self.ask, &["{object}"])?;
        check_phrase("robot_continues", &self.robot_continues, &["{object}"])?;
        check_phrase("human_continues", &self.human_continues, &["{object}"])?;
        check_phrase("default_yield", &self.default_yield, &["{object}"])?;
        let both = ["{robot_object}", "{human_object}"];
        check_phrase("ask_or", &self.ask_or, &both)?;
        check_phrase("robot_continues_or", &self.robot_continues_or, &both)?;
        check_phrase("human_continues_or", &self.human_continues_or, &both)?;
        check_phrase("default_yield_or", &self.default_yield_or, &both)?;
        check_phrase("reask", &self.reask, &["{question}"])
    }
}

/// Who keeps working.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Winner {
    Robot,
    Human,
}

/// Partial work that must be taken back: `who` puts `object` back where it was.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Undo {
    pub who: Party,
    pub object: String,
}

/// How a collision was settled.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct CollisionOutcome {
    pub winner: Winner,
    /// On an OR collision, the loser's alternative is undone; `None` on a same-object collision.
    pub undo: Option<Undo>,
    /// Nobody answered understandably: the robot yielded by default.
    pub by_default: bool,
}

impl CollisionOutcome {
    pub fn resolution(&self) -> CollisionResolution {
        match self.winner {
            Winner::Robot => CollisionResolution::RobotContinues,
            Winner::Human => CollisionResolution::HumanContinues,
        }
    }
}

/// The dialogue for one collision. `robot_object == human_object` is the seed's same-object
/// case; otherwise the two are children of one OR.
pub fn collision_dialogue(
    robot_object: &str,
    human_object: &str,
    phrases: &CollisionPhrases,
) -> Dialogue<CollisionOutcome> {
    let same = robot_object == human_object;
    let vars = [
        ("object", robot_object),
        ("robot_object", robot_object),
        ("human_object", human_object),
    ];
    let f = |t: &str| fill(t, &vars);
    let undo = |who: Party, object: &str| {
        (!same).then(|| Undo {
            who,
            object: object.to_string(),
        })
    };
    let robot_wins = CollisionOutcome {
        winner: Winner::Robot,
        undo: undo(Party::Human, human_object),
        by_default: false,
    };
    let human_wins = CollisionOutcome {
        winner: Winner::Human,
        undo: undo(Party::Robot, robot_object),
        by_default: false,
    };
    let (ask, yes, no, dflt) = if same {
        (
            &phrases.ask,
            &phrases.robot_continues,
            &phrases.human_continues,
            &phrases.default_yield,
        )
    } else {
        (
            &phrases.ask_or,
            &phrases.robot_continues_or,
            &phrases.human_continues_or,
            &phrases.default_yield_or,
        )
    };
    let q = Question {
        text: f(ask),
        yes: Branch::End {
            say: f(yes),
            outcome: robot_wins,
        },
        no: Branch::End {
            say: f(no),
            outcome: human_wins.clone(),
        },
    };
    Dialogue::new(
        vec![q],
        &phrases.reask,
        f(dflt),
        CollisionOutcome {
            by_default: true,
            ..human_wins
        },
    )
}

/// (person, their node, robot, its node, episode): one dialogue per meeting.
type Key = (AgentId, NodeId, AgentId, NodeId, u64);

/// A [`CollisionHook`] that settles each collision by the dialogue, asking `source` for the
/// person's replies. Every turn goes to [`DialogueHook::log`]; settled outcomes (with the undo
/// an OR collision needs) to [`DialogueHook::outcomes`].
pub struct DialogueHook<A: AnswerSource> {
    objects: BTreeMap<NodeId, String>,
    source: A,
    phrases: CollisionPhrases,
    words: AnswerWords,
    /// A reply that has not come within this long counts as not understood.
    pub answer_timeout: Duration,
    running: BTreeMap<Key, RunningDialogue<CollisionOutcome>>,
    settled: BTreeMap<Key, CollisionOutcome>,
    pub log: EventLog,
    pub outcomes: Vec<(Collision, CollisionOutcome)>,
    undos_taken: usize,
}

impl<A: AnswerSource> DialogueHook<A> {
    pub fn new(
        tree: &FlatTree,
        source: A,
        phrases: CollisionPhrases,
        words: AnswerWords,
    ) -> Result<DialogueHook<A>, IntentError> {
        phrases.validate()?;
        let objects = (0..tree.len() as u32)
            .map(NodeId)
            .filter_map(|id| match &tree.node(id).kind {
                FlatKind::Behavior(b) => Some((id, b.object.clone())),
                FlatKind::Goal(_) => None,
            })
            .collect();
        Ok(DialogueHook {
            objects,
            source,
            phrases,
            words,
            answer_timeout: Duration::from_secs(10),
            running: BTreeMap::new(),
            settled: BTreeMap::new(),
            log: EventLog::default(),
            outcomes: Vec::new(),
            undos_taken: 0,
        })
    }

    pub fn source(&self) -> &A {
        &self.source
    }

    fn object(&self, id: NodeId) -> String {
        self.objects
            .get(&id)
            .cloned()
            .unwrap_or_else(|| format!("node {}", id.0))
    }

    /// The undos settled so far that have not been taken with this call.
    pub fn take_undos(&mut self) -> Vec<Undo> {
        let new = self.outcomes[self.undos_taken..]
            .iter()
            .filter_map(|(_, o)| o.undo.clone())
            .collect();
        self.undos_taken = self.outcomes.len();
        new
    }

    fn advance(&mut self, c: &Collision, key: Key) -> Result<CollisionResolution, IntentError> {
        if !self.running.contains_key(&key) {
            let robot_object = self.object(c.robot_node);
            let human_object = self.object(c.human_node);
            self.log.push(
                c.at,
                EventKind::Collision {
                    robot: c.robot.0.clone(),
                    human: c.human.0.clone(),
                    robot_object: robot_object.clone(),
                    human_object: human_object.clone(),
                    or_alternatives: c.robot_node != c.human_node,
                },
            );
            let d = collision_dialogue(&robot_object, &human_object, &self.phrases);
            let r = RunningDialogue::begin(d, c.at, &mut self.log)?;
            self.running.insert(key.clone(), r);
        }
        let Some(r) = self.running.get_mut(&key) else {
            return Ok(CollisionResolution::Pending);
        };
        match r.poll(
            &mut self.source,
            &self.words,
            self.answer_timeout,
            c.at,
            &mut self.log,
        )? {
            None => Ok(CollisionResolution::Pending),
            Some((outcome, _)) => {
                self.running.remove(&key);
                self.log.push(
                    c.at,
                    EventKind::CollisionSettled {
                        outcome: outcome.clone(),
                    },
                );
                self.settled.insert(key, outcome.clone());
                let res = outcome.resolution();
                self.outcomes.push((c.clone(), outcome));
                Ok(res)
            }
        }
    }
}

impl<A: AnswerSource> CollisionHook for DialogueHook<A> {
    fn on_collision(&mut self, c: &Collision) -> CollisionResolution {
        let key = (
            c.human.clone(),
            c.human_node,
            c.robot.clone(),
            c.robot_node,
            c.episode,
        );
        if let Some(o) = self.settled.get(&key) {
            return o.resolution();
        }
        // The dialogue's own state errors cannot happen on this path (it starts each dialogue
        // once and stops polling it when it ends); should one appear, yield, the safe default.
        self.advance(c, key)
            .unwrap_or(CollisionResolution::HumanContinues)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Answer, ScriptedAnswers};
    use teamtree_hal::Time;
    use teamtree_tree::parse;

    fn run(robot: &str, human: &str, replies: &[Option<&str>]) -> (Vec<String>, CollisionOutcome) {
        let mut d = collision_dialogue(robot, human, &CollisionPhrases::default());
        let mut said = Vec::new();
        let w = AnswerWords::default();
        let Turn::Ask(q) = d.start().expect("fresh") else {
            panic!("starts with a question")
        };
        said.push(q);
        for r in replies {
            match d.hear(r.map(|t| w.classify(t))).expect("waiting") {
                Turn::Ask(q) => said.push(q),
                Turn::End { say, outcome, .. } => {
                    said.push(say);
                    return (said, outcome);
                }
            }
        }
        panic!("dialogue did not end: {said:?}")
    }

    use crate::dialogue::Turn;

    #[test]
    fn the_person_tells_which_object_a_question_is_about() {
        let p = CollisionPhrases::default();
        let objects: Vec<String> = ["cup", "teacup", "apple"].map(String::from).to_vec();
        let ask = "It appears that you are going to grab the teacup. Should I grab the teacup?";
        assert_eq!(p.asked_about(ask, &objects).as_deref(), Some("teacup"));
        let reask = format!("Sorry, I did not understand. {ask} Please say yes or no.");
        assert_eq!(p.asked_about(&reask, &objects).as_deref(), Some("teacup"));
        let or = "It appears that you are going to grab the apple. Should I grab the cup?";
        assert_eq!(p.asked_about(or, &objects).as_deref(), Some("apple"));
        assert_eq!(
            p.asked_about("Alright I will place the cup.", &objects),
            None
        );
    }

    #[test]
    fn yes_lets_the_robot_place_it_with_the_seed_words() {
        let (said, o) = run("cup", "cup", &[Some("Yes")]);
        assert_eq!(
            said,
            [
                "It appears that you are going to grab the cup. Should I grab the cup?",
                "Alright I will place the cup."
            ]
        );
        assert_eq!(o.resolution(), CollisionResolution::RobotContinues);
        assert_eq!(o.undo, None);
    }

    #[test]
    fn no_lets_the_human_place_it() {
        let (said, o) = run("apple", "apple", &[Some("no")]);
        assert_eq!(said[1], "Okay, then please place the apple. Thank you.");
        assert_eq!(o.resolution(), CollisionResolution::HumanContinues);
        assert!(!o.by_default);
    }

    #[test]
    fn one_reask_then_the_robot_yields() {
        let (said, o) = run("cup", "cup", &[Some("banana"), Some("maybe")]);
        assert_eq!(said.len(), 3);
        assert!(said[1].starts_with("Sorry, I did not understand. It appears"));
        assert_eq!(o.winner, Winner::Human);
        assert!(o.by_default);
        // An understood reply after the re-ask still counts.
        let (_, o) = run("cup", "cup", &[Some("hm?"), Some("yes please")]);
        assert_eq!(o.winner, Winner::Robot);
        // Silence (no reply in time) is treated as not understood.
        let (_, o) = run("cup", "cup", &[None, None]);
        assert!(o.by_default && o.winner == Winner::Human);
    }

    #[test]
    fn or_collision_undoes_the_losers_alternative() {
        let (said, o) = run("tea", "coffee", &[Some("yes")]);
        assert_eq!(
            said[0],
            "It appears that you are going to grab the coffee. Should I grab the tea?"
        );
        assert_eq!(
            o.undo,
            Some(Undo {
                who: Party::Human,
                object: "coffee".into()
            })
        );
        let (_, o) = run("tea", "coffee", &[Some("no")]);
        assert_eq!(
            o.undo,
            Some(Undo {
                who: Party::Robot,
                object: "tea".into()
            })
        );
    }

    #[test]
    fn hook_asks_waits_and_records_every_turn() {
        let node = parse("((PLACE cup)THEN((PLACE tea)OR(PLACE coffee)))").expect("valid tree");
        let tree = FlatTree::new(&node);
        let cup = tree.find_object("cup").expect("cup");
        let tea = tree.find_object("tea").expect("tea");
        let coffee = tree.find_object("coffee").expect("coffee");
        let src = ScriptedAnswers::new(["what?", "no"]);
        let mut hook = DialogueHook::new(
            &tree,
            src,
            CollisionPhrases::default(),
            AnswerWords::default(),
        )
        .expect("default phrases are valid");
        let c = |t: u64, r: NodeId, h: NodeId| Collision {
            at: Time::from_millis(t),
            robot: AgentId("robot1".into()),
            robot_node: r,
            human: AgentId("human1".into()),
            human_node: h,
            episode: 1,
        };
        // First call: asked, got "what?", re-asked: pending.
        assert_eq!(
            hook.on_collision(&c(0, cup, cup)),
            CollisionResolution::Pending
        );
        assert_eq!(
            hook.on_collision(&c(100, cup, cup)),
            CollisionResolution::HumanContinues
        );
        // Settled: later ticks get the same answer without asking again.
        assert_eq!(
            hook.on_collision(&c(200, cup, cup)),
            CollisionResolution::HumanContinues
        );
        assert_eq!(hook.source().remaining(), 0);
        let heard: Vec<Answer> = hook
            .log
            .events
            .iter()
            .filter_map(|e| match &e.kind {
                EventKind::Heard { answer, .. } => Some(*answer),
                _ => None,
            })
            .collect();
        assert_eq!(heard, [Answer::Unrecognised, Answer::No]);
        assert_eq!(hook.log.said().len(), 3);
        assert!(matches!(
            hook.log.events[0].kind,
            EventKind::Collision {
                or_alternatives: false,
                ..
            }
        ));
        // An OR collision with nobody answering: after the timeout, re-ask; after another, yield.
        hook.answer_timeout = Duration::from_secs(1);
        assert_eq!(
            hook.on_collision(&c(1_000, tea, coffee)),
            CollisionResolution::Pending
        );
        assert_eq!(
            hook.on_collision(&c(1_500, tea, coffee)),
            CollisionResolution::Pending
        );
        assert_eq!(
            hook.on_collision(&c(2_000, tea, coffee)),
            CollisionResolution::Pending
        );
        assert_eq!(
            hook.on_collision(&c(3_000, tea, coffee)),
            CollisionResolution::HumanContinues
        );
        assert_eq!(
            hook.take_undos(),
            [Undo {
                who: Party::Robot,
                object: "tea".into()
            }]
        );
        assert!(hook.take_undos().is_empty());
        assert!(hook
            .log
            .events
            .iter()
            .any(|e| e.kind == EventKind::DefaultTaken));
    }

    #[test]
    fn phrases_missing_a_placeholder_are_rejected() {
        let p = CollisionPhrases {
            ask: "Should I grab it?".into(),
            ..CollisionPhrases::default()
        };
        let e = p.validate().expect_err("no {object}");
        assert!(e.to_string().contains("'ask'"), "{e}");
    }
}

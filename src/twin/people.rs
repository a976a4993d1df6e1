//! The scenario's people on the served twin: each acts by their policy (`teamtree run`'s
//! [`Person`]: what to reach for next, the hand moving objects in MuJoCo physics, in view of the
//! cameras), knows what the robots are doing from the team topic (as a person sees the robot
//! work), and answers the robots' collision questions heard on the sound_play topic on the
//! recogniser's topic, by their scenario answers. Nothing here tells the robots what a person
//! does: they must see it (`teamtree agent --human` on the camera topics).

use std::collections::{BTreeMap, VecDeque};
use std::sync::Arc;
use std::time::Duration;

use teamtree_drivers::baxter::BaxterDds;
use teamtree_drivers::{DdsConfig, DdsTransport, RosLink, RosListener, SpeechTopics};
use teamtree_hal::{Clock, Time};
use teamtree_intent::{CollisionPhrases, FaultLine, FaultPhrases};
use teamtree_runtime::{Agent, AgentConfig, PeerMessage, Rng, Transport};
use teamtree_sim::{Point, Twin};
use teamtree_tree::{FlatTree, NodeId};

use super::ServeError;
use crate::run::person::{answer_of, fault_answers_of, Errand, ErrandKind, Person, PersonEvent};
use crate::run::scenario::{Answer, HumanFile};
use crate::run::Scenario;

/// How long a person takes to notice what a robot did (it finished, it started) and act on
/// it: seeing, understanding and deciding, about a second. (The collision on the apple in
/// Fig. 4.5 needs the robot to have started before the person goes for it.)
pub const REACTION: Duration = Duration::from_millis(1000);

/// An answer decided, said at `at`; a collision answer keeps the hand still until said.
struct Reply {
    at: Time,
    text: String,
    collision: bool,
}

/// One person: their policy and hand, and what they know of the team.
struct TwinPerson {
    spec: HumanFile,
    /// Made when the person begins: once the robots and the person's watcher (the member that
    /// speaks for them, `teamtree agent --human`) are on the team topic, so that the watcher's
    /// camera saw the table before the hand came.
    person: Option<Person>,
    /// Heard the watcher, and a robot, on the team topic.
    watched: bool,
    robots: bool,
    rng: Rng,
    /// The team as this person sees it (never published: the robots watch the person).
    view: Agent,
    /// Answers decided, and when they are said.
    replies: VecDeque<Reply>,
    /// The fault dialogue under way: its object, and how many of its questions were answered.
    fault: Option<(String, usize)>,
}

impl TwinPerson {
    /// The hand comes to the table; the scenario's `start_after` counts from now.
    fn begin(&mut self, twin: &dyn Twin, now: Time) -> Result<(), ServeError> {
        twin.add_hand(&self.spec.name, self.spec.rest)
            .map_err(ServeError::hand(&self.spec.name))?;
        let mut spec = self.spec.clone();
        spec.start_after += now.as_secs_f64();
        self.person = Some(Person::new(&spec, self.rng.clone(), None));
        eprintln!(
            "{:.3} {} comes to the table (watched, and the robots are up)",
            now.as_secs_f64(),
            spec.name
        );
        Ok(())
    }
}

/// Everyone in the scenario, on the twin.
pub struct TwinPeople {
    tree: Arc<FlatTree>,
    people: Vec<TwinPerson>,
    team: DdsTransport,
    /// Team messages a person has not taken in yet, with when they will.
    seen: VecDeque<(Time, PeerMessage)>,
    ears: RosListener,
    phrases: CollisionPhrases,
    fault_phrases: FaultPhrases,
    objects: Vec<String>,
    targets: BTreeMap<String, Point>,
    /// Where each object stood at the start.
    starts: BTreeMap<String, Point>,
    notice: Duration,
}

impl TwinPeople {
    /// The people of `s` with their hands at rest on `twin`; `None` when it has none.
    pub fn new(s: &Scenario, dds: &BaxterDds, seed: u64) -> Result<Option<TwinPeople>, ServeError> {
        let humans = &s.file.agents.humans;
        if humans.is_empty() {
            return Ok(None);
        }
        let tree = Arc::new(s.tree.clone());
        let rng = Rng::new(seed);
        let people = humans
            .iter()
            .map(|h| TwinPerson {
                spec: h.clone(),
                person: None,
                watched: false,
                robots: false,
                rng: rng.fork(&h.name),
                view: Agent::new(AgentConfig::human(&h.name), tree.clone()),
                replies: VecDeque::new(),
                fault: None,
            })
            .collect();
        let team = DdsTransport::new(&DdsConfig {
            domain_id: dds.domain_id,
            node_name: "teamtree_twin_people".into(),
            only_networks: dds.only_networks.clone(),
            ..DdsConfig::default()
        })
        .map_err(ServeError::dds("the people's view of the team"))?;
        let ears = RosListener::new(
            &SpeechTopics::default(),
            &RosLink {
                domain_id: dds.domain_id,
                only_networks: dds.only_networks.clone(),
                node_name: "teamtree_twin_people_ears".into(),
                security: None,
            },
        )
        .map_err(ServeError::dds("the people's ears"))?;
        let objects: Vec<String> = s.file.objects.iter().map(|o| o.name.clone()).collect();
        Ok(Some(TwinPeople {
            tree,
            people,
            team,
            seen: VecDeque::new(),
            ears,
            phrases: CollisionPhrases::default(),
            fault_phrases: FaultPhrases::default(),
            targets: s.targets(),
            starts: s
                .file
                .objects
                .iter()
                .map(|o| (o.name.clone(), o.pose))
                .collect(),
            objects,
            notice: Duration::from_secs_f64(s.file.camera.notice),
        }))
    }

    /// One step at the twin's time: hear the team and the robots, answer, act.
    pub fn step(&mut self, twin: &dyn Twin) -> Result<(), ServeError> {
        let now = twin.clock().now();
        self.watch_team(twin, now)?;
        self.listen(twin, now)?;
        self.answer(twin, now)?;
        self.act(twin, now)
    }

    /// What the robots claim, work on and finish, as everyone at the table sees it.
    /// A person takes in what the robots do a reaction time after it happens
    /// ([`REACTION`]); the messages wait that long.
    fn watch_team(&mut self, twin: &dyn Twin, now: Time) -> Result<(), ServeError> {
        for m in self.team.drain().map_err(ServeError::Team)? {
            self.seen.push_back((now + REACTION, m));
        }
        let mut msgs = Vec::new();
        while self.seen.front().is_some_and(|(at, _)| *at <= now) {
            msgs.extend(self.seen.pop_front().map(|(_, m)| m));
        }
        for p in &mut self.people {
            for m in &msgs {
                p.view.receive(m.clone(), now);
            }
            p.view.refresh(now);
            if p.person.is_none() {
                p.watched |= msgs.iter().any(|m| m.from.as_str() == p.spec.name);
                p.robots |= msgs.iter().any(|m| m.from.as_str() != p.spec.name);
                if p.watched && p.robots {
                    p.begin(twin, now)?;
                }
            }
        }
        Ok(())
    }

    /// A collision question about what a person is on: they stop their hand, decide by their
    /// scenario's answers and, after answering, move on (yes) or go on (no).
    fn listen(&mut self, twin: &dyn Twin, now: Time) -> Result<(), ServeError> {
        for line in self.ears.heard().map_err(ServeError::Ears)? {
            let Some(object) = self.phrases.asked_about(&line, &self.objects) else {
                self.hear_fault(&line, now);
                continue;
            };
            let Some(node) = self.tree.find_object(&object) else {
                continue;
            };
            // The person reaching for it is the one asked.
            let Some(p) = self
                .people
                .iter_mut()
                .find(|p| p.person.as_ref().and_then(Person::busy) == Some(node))
            else {
                continue;
            };
            if let Some(person) = p.person.as_mut() {
                person
                    .pause_hand(twin)
                    .map_err(ServeError::hand(&p.spec.name))?;
            }
            let answer = answer_of(&p.spec, &object);
            let think = Duration::from_secs_f64(p.spec.think.clamp(0.2, 2.0));
            p.replies.push_back(Reply {
                at: now + think,
                text: word(answer).into(),
                collision: true,
            });
            eprintln!(
                "{:.3} {} hears \"{line}\" and will say {answer:?}",
                now.as_secs_f64(),
                p.spec.name
            );
        }
        Ok(())
    }

    /// The seed's fault dialogues (3.3), heard from any robot: the first person at the table
    /// answers its questions by their scenario's `fault_answers`, in turn, and does what the
    /// robot then asks (put it back where it stood, place it, help place it).
    fn hear_fault(&mut self, line: &str, now: Time) {
        let Some(heard) = self.fault_phrases.heard(line, &self.objects) else {
            return;
        };
        let Some(p) = self.people.iter_mut().find(|p| p.person.is_some()) else {
            return;
        };
        let errand = |kind, o: &str, to: Option<&Point>| {
            Some(Errand {
                kind,
                node: self.tree.find_object(o)?,
                robot: String::new(),
                object: o.to_string(),
                to: *to?,
            })
        };
        let asked_to = match heard {
            FaultLine::Ask {
                object,
                opening,
                again,
            } => {
                // Each question of one dialogue takes the next answer; a re-ask the same.
                let n = match &mut p.fault {
                    Some((o, n)) if *o == object && (again || !opening) => {
                        *n = if again { n.saturating_sub(1) } else { *n };
                        n
                    }
                    slot => &mut slot.insert((object.clone(), 0)).1,
                };
                let answers = fault_answers_of(&p.spec, &object);
                let answer = answers
                    .get(*n)
                    .or(answers.last())
                    .copied()
                    .unwrap_or(Answer::Yes);
                *n += 1;
                p.replies.push_back(Reply {
                    at: now + Duration::from_secs_f64(p.spec.think.clamp(0.2, 2.0)),
                    text: word(answer).into(),
                    collision: false,
                });
                eprintln!(
                    "{:.3} {} hears \"{line}\" and will say {answer:?}",
                    now.as_secs_f64(),
                    p.spec.name
                );
                None
            }
            FaultLine::PutBack(o) => errand(ErrandKind::PutBack, &o, self.starts.get(&o)),
            FaultLine::HelpPlace(o) => errand(ErrandKind::Nudge, &o, self.targets.get(&o)),
            FaultLine::PlaceIt(o) => {
                if let (Some(n), Some(person)) = (self.tree.find_object(&o), p.person.as_mut()) {
                    person.assigned.insert(n);
                    eprintln!(
                        "{:.3} {} will place the {o}",
                        now.as_secs_f64(),
                        p.spec.name
                    );
                }
                None
            }
        };
        if let (Some(e), Some(person)) = (asked_to, p.person.as_mut()) {
            eprintln!(
                "{:.3} {} is asked to move the {} to {:?}",
                now.as_secs_f64(),
                p.spec.name,
                e.object,
                e.to
            );
            person.ask_errand(e);
        }
    }

    /// Say the answers that are due; a "yes" gives the object up to the robot.
    fn answer(&mut self, twin: &dyn Twin, now: Time) -> Result<(), ServeError> {
        for p in &mut self.people {
            while p.replies.front().is_some_and(|r| r.at <= now) {
                let Some(Reply {
                    text, collision, ..
                }) = p.replies.pop_front()
                else {
                    break;
                };
                self.ears.answer(&text).map_err(ServeError::Ears)?;
                eprintln!("{:.3} {} says \"{text}\"", now.as_secs_f64(), p.spec.name);
                let Some(person) = p.person.as_mut() else {
                    continue;
                };
                if !collision {
                    continue;
                }
                match person.busy().filter(|_| text == "Yes") {
                    Some(node) => {
                        person.avoided.insert(node);
                        // Already in hand: the person puts it back where it stood.
                        let put_back = person.carrying().then(|| {
                            let object = self
                                .tree
                                .node(node)
                                .behavior()
                                .map(|b| b.object.clone())
                                .unwrap_or_default();
                            Errand {
                                kind: ErrandKind::PutBack,
                                node,
                                robot: String::new(),
                                to: self.starts.get(&object).copied().unwrap_or_default(),
                                object,
                            }
                        });
                        let gave_up = person
                            .give_up(&mut p.view, twin, now, "the robot takes it")
                            .map_err(ServeError::hand(&p.spec.name))?;
                        if let Some(e) = gave_up {
                            log_event(&self.tree, &p.spec.name, now, &e);
                        }
                        if let Some(e) = put_back {
                            eprintln!(
                                "{:.3} {} puts the {} back",
                                now.as_secs_f64(),
                                p.spec.name,
                                e.object
                            );
                            person.ask_errand(e);
                        }
                    }
                    None if !p.replies.iter().any(|r| r.collision) => person
                        .resume_hand(twin)
                        .map_err(ServeError::hand(&p.spec.name))?,
                    None => {}
                }
            }
        }
        Ok(())
    }

    fn act(&mut self, twin: &dyn Twin, now: Time) -> Result<(), ServeError> {
        let targets = &self.targets;
        let target_of = |o: &str| targets.get(o).copied();
        let busy: Vec<(usize, NodeId)> = self
            .people
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.person.as_ref().and_then(Person::busy).map(|n| (i, n)))
            .collect();
        for (i, p) in self.people.iter_mut().enumerate() {
            // Someone waiting to answer stands still.
            let asked = p.replies.iter().any(|r| r.collision);
            let Some(person) = p.person.as_mut().filter(|_| !asked) else {
                continue;
            };
            let others: Vec<NodeId> = busy
                .iter()
                .filter(|(j, _)| *j != i)
                .map(|(_, n)| *n)
                .collect();
            let events = person
                .update(
                    &mut p.view,
                    &self.tree,
                    twin,
                    &target_of,
                    &others,
                    self.notice,
                    now,
                )
                .map_err(ServeError::hand(&p.spec.name))?;
            for e in events {
                log_event(&self.tree, &p.spec.name, now, &e);
            }
        }
        Ok(())
    }
}

fn word(a: Answer) -> &'static str {
    match a {
        Answer::Yes => "Yes",
        Answer::No => "No",
    }
}

fn log_event(tree: &FlatTree, who: &str, now: Time, e: &PersonEvent) {
    let object = |n: &NodeId| {
        tree.node(*n)
            .behavior()
            .map(|b| b.object.clone())
            .unwrap_or_default()
    };
    let what = match e {
        PersonEvent::Reaches(n) => format!("reaches for the {}", object(n)),
        PersonEvent::Placed(n) => format!("places the {}", object(n)),
        PersonEvent::GaveUp(n, why) => format!("moves on from the {}: {why}", object(n)),
        _ => return,
    };
    eprintln!("{:.3} {who} {what}", now.as_secs_f64());
}

//! A simulated person: the decision policy (what to reach for next, what to answer the robot)
//! over the hand motion of `teamtree_sim::HandTask`, and the robots' model of the person — a
//! Human agent whose behavior becomes active when the intent system says Started and done
//! when Done.

use std::collections::{BTreeSet, VecDeque};
use std::time::Duration;

use teamtree_hal::Time;
use teamtree_intent::{IntentTracker, ObjectStatus};
use teamtree_runtime::{Agent, Rng};
use teamtree_sim::{HandPhase, HandTask, Point, Twin, TwinError};
use teamtree_tree::{FlatTree, NodeId};

use super::error::RunError;
use super::eyes::HandEye;
use super::scenario::{Answer, HumanFile, Policy};

/// What happened to a person this tick, for the log.
#[derive(Debug, Clone, PartialEq)]
pub enum PersonEvent {
    Reaches(NodeId),
    /// The intent system (oracle: the hand's true target) says Started.
    Started(NodeId),
    Placed(NodeId),
    /// The intent system says Done (the object is within its tolerance of the target).
    Done(NodeId),
    /// Gave up on a behavior (why).
    GaveUp(NodeId, String),
    /// Began an errand a fault dialogue asked for.
    ErrandBegun(Errand),
    /// Finished an errand: the object is where it was asked to go.
    ErrandDone(Errand),
    /// Could not do the errand (why).
    ErrandFailed(Errand, String),
}

/// What a fault dialogue asked the person to do with an object (seed 3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrandKind {
    /// Missed / Dropped, "Please place the X in its original position": the robot retries.
    PutBack,
    /// Unreachable, "Can you please bring me the X?": put it where the robot can reach it.
    HandOver,
    /// Positioning, "Can you please help me place the X?": move it onto its target.
    Nudge,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Errand {
    pub kind: ErrandKind,
    /// The behavior it helps with, and the robot that asked.
    pub node: NodeId,
    pub robot: String,
    pub object: String,
    /// Where the object must go, table frame.
    pub to: Point,
}

pub struct Person {
    pub name: String,
    pub spec: HumanFile,
    speed: f64,
    think: f64,
    task: Option<(NodeId, HandTask)>,
    /// When the robots' intent model will say Started for the current task (`target` mode).
    started_at: Option<Time>,
    /// The seed's intent system on the person's hand (`oracle` mode: true hand and object
    /// positions from the twin).
    tracker: Option<IntentTracker>,
    /// Where the tracker's hand positions come from (`render` mode: the hand detector on
    /// rendered frames); `None`: the twin's true hand position.
    eyes: Option<HandEye>,
    /// A reach began while the hand was not seen: the tracker starts it at the first sighting.
    reach_unseen: bool,
    /// What the robots' model of the person says they are on (the Human agent's work).
    model: Option<NodeId>,
    next_think: Time,
    /// Behaviors a dialogue talked this person out of.
    pub avoided: BTreeSet<NodeId>,
    /// Behaviors a fault dialogue gave to this person ("Will you place it?" yes): chosen before
    /// anything else once the constraints allow them.
    pub assigned: BTreeSet<NodeId>,
    /// Errands asked for by fault dialogues, in order; the one under way.
    errands: VecDeque<Errand>,
    errand: Option<(Errand, HandTask)>,
    /// The intent system's last reported belief per object, and what changed since.
    last_status: std::collections::BTreeMap<String, ObjectStatus>,
    statuses: Vec<ObjectStatus>,
    rng: Rng,
}

/// What a person with `spec` answers to "Should I grab the `object`?".
pub fn answer_of(spec: &HumanFile, object: &str) -> Answer {
    if let Some(a) = spec.answers.get(object) {
        return *a;
    }
    match spec.policy {
        Policy::Stubborn => Answer::No,
        Policy::Greedy | Policy::FollowScript | Policy::Slow => Answer::Yes,
    }
}

/// What a person with `spec` answers, in order, in a fault dialogue about `object`: the
/// scenario's `fault_answers`, else "yes" (helpful), or "no, yes" for a stubborn person (will
/// not help the robot, would rather do it).
pub fn fault_answers_of(spec: &HumanFile, object: &str) -> Vec<Answer> {
    if let Some(a) = spec.fault_answers.get(object) {
        return a.clone();
    }
    match spec.policy {
        Policy::Stubborn => vec![Answer::No, Answer::Yes],
        Policy::Greedy | Policy::FollowScript | Policy::Slow => vec![Answer::Yes],
    }
}

/// An object's status is reported again when its SimScore moved by more than this (or its
/// Chance, Started or Done changed).
const STATUS_SIM_STEP: f64 = 0.05;

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Person {
    /// The tracker sees the hand through `eyes` (the camera and hand detector) instead of the
    /// twin's true position.
    pub fn seen_through(mut self, eyes: HandEye) -> Person {
        self.eyes = Some(eyes);
        self
    }

    /// The hand as the intent system gets it: through the eyes when there are some (`None`
    /// when the detector finds no hand), else the twin's true position.
    fn hand_for_tracker(&mut self, twin: &dyn Twin) -> Result<Option<Point>, TwinError> {
        match self.eyes.as_mut() {
            Some(e) => e.hand().map_err(|e| TwinError::BadValue {
                what: format!("the camera on {}", self.name),
                value: e.to_string(),
            }),
            None => Ok(Some(twin.hand(&self.name)?.position)),
        }
    }

    /// The camera's last frame with the detected hand drawn on it, when there is a new one
    /// (`None` without a camera).
    pub fn picture(&mut self) -> Result<Option<(String, Vec<u8>)>, RunError> {
        match self.eyes.as_mut() {
            Some(e) => e.picture(),
            None => Ok(None),
        }
    }

    /// Frames the camera looked at for this person, and how many showed the hand.
    pub fn sightings(&self) -> Option<(u64, u64)> {
        self.eyes.as_ref().map(|e| (e.frames, e.found))
    }

    /// A person; `tracker` is the intent system watching their hand (`None`: the robots are told
    /// the hand's true target after the scenario's `notice`).
    pub fn new(spec: &HumanFile, rng: Rng, tracker: Option<IntentTracker>) -> Person {
        let slow = spec.policy == Policy::Slow;
        Person {
            tracker,
            eyes: None,
            reach_unseen: false,
            model: None,
            name: spec.name.clone(),
            speed: if slow { spec.speed * 0.5 } else { spec.speed },
            think: if slow { spec.think * 2.0 } else { spec.think },
            task: None,
            started_at: None,
            next_think: Time::from_secs_f64(spec.start_after),
            avoided: BTreeSet::new(),
            assigned: BTreeSet::new(),
            errands: VecDeque::new(),
            errand: None,
            last_status: std::collections::BTreeMap::new(),
            statuses: Vec::new(),
            spec: spec.clone(),
            rng,
        }
    }

    /// The behavior the person is on (or helps with on an errand), if any.
    pub fn busy(&self) -> Option<NodeId> {
        self.task
            .as_ref()
            .map(|(n, _)| *n)
            .or_else(|| self.errand.as_ref().map(|(e, _)| e.node))
    }

    /// Whether an errand is under way or waiting.
    pub fn has_errands(&self) -> bool {
        self.errand.is_some() || !self.errands.is_empty()
    }

    /// Whether this person is still to put `node`'s object back, or is putting it back.
    pub fn putting_back(&self, node: NodeId) -> bool {
        self.errands
            .iter()
            .chain(self.errand.as_ref().map(|(e, _)| e))
            .any(|e| e.kind == ErrandKind::PutBack && e.node == node)
    }

    /// The intent system's beliefs that changed since the last call (for the bag and ROS 2).
    pub fn take_statuses(&mut self) -> Vec<ObjectStatus> {
        std::mem::take(&mut self.statuses)
    }

    /// A fault dialogue asked for this; done after the current behavior, before choosing again.
    pub fn ask_errand(&mut self, errand: Errand) {
        // "I will try picking it up later": the robot keeps that behavior.
        if errand.kind == ErrandKind::PutBack {
            self.avoided.insert(errand.node);
        }
        self.errands.push_back(errand);
    }

    /// A short pause, drawn around the policy's thinking time.
    fn pause(&mut self) -> Duration {
        Duration::from_secs_f64(self.think * self.rng.range_f64(0.8, 1.2))
    }

    /// Choose the next behavior, or `None` to wait. `others` are behaviors other people are on.
    fn choose(
        &self,
        agent: &Agent,
        tree: &FlatTree,
        twin: &dyn Twin,
        others: &[NodeId],
    ) -> Result<Option<NodeId>, TwinError> {
        let errand_for = |b: &NodeId| {
            self.errands.iter().any(|e| e.node == *b)
                || self.errand.as_ref().is_some_and(|(e, _)| e.node == *b)
        };
        let clear = |b: &NodeId| {
            !self.avoided.contains(b)
                && !errand_for(b)
                && !others.iter().any(|o| agent.conflicts(*o, *b))
        };
        // What a fault dialogue gave to this person comes first.
        if let Some(n) = self
            .assigned
            .iter()
            .copied()
            .find(|n| !agent.is_done(*n) && agent.eligible().contains(n) && clear(n))
        {
            return Ok(Some(n));
        }
        if self.spec.policy == Policy::FollowScript {
            let next = self
                .spec
                .script
                .iter()
                .filter_map(|o| tree.find_object(o))
                .find(|n| !agent.is_done(*n) && !self.avoided.contains(n));
            // The script's next object, whoever is on it, once the constraints allow it;
            // until then, like greedy.
            if let Some(n) = next.filter(|n| agent.allowed().contains(n) && clear(n)) {
                return Ok(Some(n));
            }
        }
        let hand = twin.hand(&self.name)?.position;
        let objects = twin.objects();
        let mut best: Option<(f64, NodeId)> = None;
        for n in agent.eligible().into_iter().filter(clear) {
            let Some(p) = tree.node(n).behavior().and_then(|b| objects.get(&b.object)) else {
                continue;
            };
            let d = dist(*p, hand);
            if best.is_none_or(|(bd, bn)| d < bd || (d == bd && n < bn)) {
                best = Some((d, n));
            }
        }
        Ok(best.map(|(_, n)| n))
    }

    /// Stop the hand to answer a question (`update` must not be called until
    /// [`Person::resume_hand`]).
    pub fn pause_hand(&mut self, twin: &dyn Twin) -> Result<(), TwinError> {
        match self.task.as_mut() {
            Some((_, t)) => t.pause(twin),
            None => Ok(()),
        }
    }

    /// Whether the hand holds the object of the behavior it is on.
    pub fn carrying(&self) -> bool {
        self.task
            .as_ref()
            .is_some_and(|(_, t)| *t.phase() == HandPhase::Carrying)
    }

    /// Go on after [`Person::pause_hand`].
    pub fn resume_hand(&mut self, twin: &dyn Twin) -> Result<(), TwinError> {
        match self.task.as_mut() {
            Some((_, t)) => t.resume(twin),
            None => Ok(()),
        }
    }

    /// Stop the current behavior (told to move on, or it is done already).
    pub fn give_up(
        &mut self,
        agent: &mut Agent,
        twin: &dyn Twin,
        now: Time,
        why: &str,
    ) -> Result<Option<PersonEvent>, TwinError> {
        let Some((node, mut task)) = self.task.take() else {
            return Ok(None);
        };
        task.abandon(twin)?;
        if self.model.take().is_some() {
            agent.stop_observed(now, why);
        }
        self.started_at = None;
        self.next_think = now + self.pause();
        Ok(Some(PersonEvent::GaveUp(node, why.to_string())))
    }

    /// One tick: decide, declare Started after `notice`, follow the hand, declare Done. A
    /// hand that let go at the target without the object (it did not come along) is not a
    /// placement: the person gives it up for now and may take it again.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        agent: &mut Agent,
        tree: &FlatTree,
        twin: &dyn Twin,
        targets: &dyn Fn(&str) -> Option<Point>,
        others: &[NodeId],
        notice: Duration,
        now: Time,
    ) -> Result<Vec<PersonEvent>, TwinError> {
        let mut events = Vec::new();
        if let Some((node, task)) = &self.task {
            // Someone else did it while the person was reaching (not what they carry).
            if agent.is_done(*node) && *task.phase() == HandPhase::Reaching {
                events.extend(self.give_up(agent, twin, now, "it is already done")?);
            }
        }
        events.extend(self.run_errand(agent, twin, now)?);
        if self.task.is_none() && self.errand.is_none() && now >= self.next_think {
            if let Some(node) = self.choose(agent, tree, twin, others)? {
                let object = tree
                    .node(node)
                    .behavior()
                    .map(|b| b.object.clone())
                    .unwrap_or_default();
                if let Some(target) = targets(&object) {
                    let task = HandTask::start(
                        twin,
                        &self.name,
                        &object,
                        target,
                        self.speed,
                        self.spec.rest,
                    )?;
                    self.task = Some((node, task));
                    self.started_at = Some(now + notice);
                    if self.tracker.is_some() {
                        let hand = self.hand_for_tracker(twin)?;
                        match (self.tracker.as_mut(), hand) {
                            (Some(tr), Some(p)) => tr.begin_reach(p),
                            _ => self.reach_unseen = true,
                        }
                    }
                    events.push(PersonEvent::Reaches(node));
                }
            }
        }
        events.extend(self.infer(agent, tree, twin, now)?);
        let Some((node, task)) = self.task.as_mut() else {
            return Ok(events);
        };
        let node = *node;
        let was_placed = task.placed();
        match task.update(twin) {
            Ok(_) => {}
            Err(TwinError::CannotAttach { reason, .. }) => {
                events.extend(self.give_up(
                    agent,
                    twin,
                    now,
                    &format!("cannot take it: {reason}"),
                )?);
                return Ok(events);
            }
            Err(e) => return Err(e),
        }
        if task.placed() && !was_placed {
            if let Some(why) = left_behind(twin, task)? {
                // The hand let go at the target, but the object did not come along (it
                // slipped, or something held it): the person sees that and tries again later.
                events.extend(self.give_up(agent, twin, now, &why)?);
                return Ok(events);
            }
            // Done: the object is at its target.
            if self.model.is_some() && self.model != Some(node) {
                agent.stop_observed(now, "it was the other object");
            }
            if !agent.is_done(node) {
                if self.model != Some(node) {
                    agent.start_observed(node, now);
                    events.push(PersonEvent::Started(node));
                }
                agent.finish(node, now);
            } else if self.model == Some(node) {
                agent.finish(node, now);
            }
            events.push(PersonEvent::Placed(node));
            self.model = None;
            self.started_at = None;
            // A person does not wait to be back at rest before choosing again.
            self.task = None;
            self.next_think = now + self.pause();
        }
        Ok(events)
    }

    /// Start the next errand when the hands are free; follow the one under way.
    fn run_errand(
        &mut self,
        agent: &Agent,
        twin: &dyn Twin,
        now: Time,
    ) -> Result<Vec<PersonEvent>, TwinError> {
        let mut events = Vec::new();
        // An errand for a behavior that got done meanwhile (by anyone), or that the constraints
        // no longer allow (its OR sibling is done), is no longer wanted; putting back an OR
        // loser's object still is.
        let wanted = |e: &Errand| {
            !agent.is_done(e.node)
                && (e.kind == ErrandKind::PutBack || agent.allowed().contains(&e.node))
        };
        self.errands.retain(|e| wanted(e));
        if self.errand.is_none() && self.task.is_none() {
            if let Some(e) = self.errands.pop_front() {
                match HandTask::start(
                    twin,
                    &self.name,
                    &e.object,
                    e.to,
                    self.speed,
                    self.spec.rest,
                ) {
                    Ok(task) => {
                        events.push(PersonEvent::ErrandBegun(e.clone()));
                        self.errand = Some((e, task));
                    }
                    Err(err) => events.push(PersonEvent::ErrandFailed(e, err.to_string())),
                }
            }
        }
        let Some((_, task)) = self.errand.as_mut() else {
            return Ok(events);
        };
        let outcome = task.update(twin).map(|_| ());
        let placed = task.placed();
        match outcome {
            Ok(()) if placed => {
                if let Some((e, _)) = self.errand.take() {
                    events.push(PersonEvent::ErrandDone(e));
                }
                self.next_think = self.next_think.max(now + self.pause());
            }
            Ok(()) => {}
            Err(TwinError::CannotAttach { reason, .. }) => {
                if let Some((e, mut task)) = self.errand.take() {
                    task.abandon(twin)?;
                    events.push(PersonEvent::ErrandFailed(e, reason));
                }
            }
            Err(err) => return Err(err),
        }
        Ok(events)
    }

    /// The robots' model of the person: which behavior the intent system says Started.
    fn infer(
        &mut self,
        agent: &mut Agent,
        tree: &FlatTree,
        twin: &dyn Twin,
        now: Time,
    ) -> Result<Vec<PersonEvent>, TwinError> {
        let reaching = self.task.as_ref().map(|(n, _)| *n);
        let mut events = Vec::new();
        let hand = if reaching.is_some() && self.tracker.is_some() {
            self.hand_for_tracker(twin)?
        } else {
            None
        };
        let inferred = match self.tracker.as_mut() {
            Some(tr) => {
                for (name, p) in twin.objects() {
                    let done = tr.move_object(&name, p).map_err(|e| TwinError::BadValue {
                        what: format!("intent system, object '{name}'"),
                        value: e.to_string(),
                    })?;
                    // Done: the object the model had the person on reached its target.
                    if let Some(m) = self
                        .model
                        .filter(|m| done && tree.find_object(&name) == Some(*m))
                    {
                        agent.finish(m, now);
                        events.push(PersonEvent::Done(m));
                        self.model = None;
                    }
                }
                if reaching.is_some() {
                    if let (Some(p), true) = (hand, self.reach_unseen) {
                        tr.begin_reach(p);
                        self.reach_unseen = false;
                    }
                    for s in hand.map(|p| tr.update(p)).unwrap_or_default() {
                        let changed = self.last_status.get(&s.object).is_none_or(|l| {
                            (l.chance, l.started, l.done) != (s.chance, s.started, s.done)
                                || (l.sim_score - s.sim_score).abs() > STATUS_SIM_STEP
                        });
                        if changed {
                            self.last_status.insert(s.object.clone(), s.clone());
                            self.statuses.push(s);
                        }
                    }
                    tr.started().and_then(|o| tree.find_object(o))
                } else {
                    None
                }
            }
            None => reaching.filter(|_| self.started_at.is_some_and(|s| now >= s)),
        };
        if inferred != self.model {
            if self.model.is_some() {
                agent.stop_observed(now, "the intent system changed its mind");
            }
            if let Some(n) = inferred {
                agent.start_observed(n, now);
                events.push(PersonEvent::Started(n));
            }
            self.model = inferred;
        }
        Ok(events)
    }
}

/// A hand that let go farther than this from its target with the object is not carrying it:
/// the object did not come along (a placement that lands a little off still counts).
pub const CAME_ALONG: f64 = 0.05;

/// Why the object of a hand that just let go at its target is not there, if it is not.
fn left_behind(twin: &dyn Twin, task: &HandTask) -> Result<Option<String>, TwinError> {
    let d = teamtree_hal::distance(twin.object(&task.object)?, task.target);
    Ok((d > CAME_ALONG).then(|| {
        format!(
            "the {} did not come along: it is {:.0} mm from its place",
            task.object,
            d * 1e3
        )
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::scenario::Policy;
    use std::collections::BTreeMap;
    use std::sync::Arc;
    use teamtree_hal::Clock;
    use teamtree_runtime::AgentConfig;
    use teamtree_sim::{KinematicTwin, ObjectSpec, TwinConfig};

    fn spec() -> HumanFile {
        HumanFile {
            name: "human".into(),
            policy: Policy::Greedy,
            speed: 0.5,
            script: vec![],
            answers: BTreeMap::new(),
            fault_answers: BTreeMap::new(),
            start_after: 0.0,
            think: 0.2,
            rest: [0.45, 0.0, 0.1],
        }
    }

    /// Steps the twin and the person until `stop` says so; every event, in order.
    fn run_until(
        person: &mut Person,
        agent: &mut Agent,
        tree: &FlatTree,
        twin: &KinematicTwin,
        mut stop: impl FnMut(&Person, &[PersonEvent], &KinematicTwin) -> bool,
    ) -> Vec<PersonEvent> {
        let target = [-0.1, 0.15, 0.04];
        let targets = move |o: &str| (o == "cup").then_some(target);
        let mut events = Vec::new();
        for _ in 0..2000 {
            let now = twin.clock().now();
            agent.tick(now, &mut teamtree_runtime::RobotYields);
            let e = person
                .update(agent, tree, twin, &targets, &[], Duration::ZERO, now)
                .expect("update");
            events.extend(e);
            if stop(person, &events, twin) {
                return events;
            }
            twin.step(Duration::from_millis(10)).expect("step");
        }
        panic!("never stopped: {events:?}");
    }

    #[test]
    fn an_object_that_did_not_come_along_is_not_a_placement() {
        let twin = KinematicTwin::baxter(TwinConfig {
            objects: vec![ObjectSpec {
                name: "cup".into(),
                position: [0.0, 0.3, 0.04],
            }],
            ..TwinConfig::default()
        })
        .expect("twin");
        twin.add_hand("human", spec().rest).expect("hand");
        let tree = Arc::new(FlatTree::new(
            &teamtree_tree::load("(PLACE cup)", "<test>").expect("tree"),
        ));
        let mut agent = Agent::new(AgentConfig::human("human"), tree.clone());
        let mut person = Person::new(&spec(), Rng::new(1), None);
        // Carrying: the cup slips out of the hand on the way (as it did in MuJoCo once).
        run_until(&mut person, &mut agent, &tree, &twin, |_, _, t| {
            t.hand("human").expect("hand").carrying.is_some()
        });
        twin.detach("human").expect("slips");
        let events = run_until(&mut person, &mut agent, &tree, &twin, |_, e, _| {
            e.iter().any(|e| !matches!(e, PersonEvent::Reaches(_)))
        });
        let cup = tree.find_object("cup").expect("cup");
        match events.last() {
            Some(PersonEvent::GaveUp(n, why)) => {
                assert_eq!(*n, cup);
                assert!(why.contains("did not come along"), "{why}");
            }
            other => panic!("expected the person to see the cup left behind: {other:?}"),
        }
        agent.refresh(twin.clock().now());
        assert!(!agent.is_done(cup), "a cup left behind is not placed");
        // She tries again, and this time it comes along.
        let events = run_until(&mut person, &mut agent, &tree, &twin, |_, e, _| {
            e.iter().any(|e| matches!(e, PersonEvent::Placed(_)))
        });
        assert!(events.contains(&PersonEvent::Reaches(cup)), "{events:?}");
        agent.refresh(twin.clock().now());
        assert!(agent.is_done(cup));
    }
}

//! [`PersonWatcher`]: the robots' model of one person as a team member, from what a
//! [`World`] shows of their hand and the objects (a camera's, through `CameraWorld`). The seed's
//! intent system (4.2) runs on the hand: a reach begins when the hand leaves the place where it
//! rested, the tracker's Started names the object it is going for, Done comes when that object
//! has been seen at its target for `SETTLE` (teamtree-runtime's `Sightings`: a carry across the
//! target is no placement), and the way back to rest is not a reach. A hand that stops anywhere
//! but at the object it went for (or leaves the view) is at rest: the reach is over, unless that
//! object has left its place, then once it is seen at its target (finished) or
//! [`PLACE_GRACE`] later (over). The person's agent then says so to the team like any member: `start_observed`,
//! `stop_observed` (the hand went back, or the tracker changed its mind) and `finish`.
//!
//! It plugs into the member loop as the supervisor of a Human agent (which never claims, so its
//! executor is never asked): `teamtree agent --human`.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{Time, World};
use teamtree_runtime::{Agent, GiveUp, RuntimeError, Sightings, Status, Supervisor};
use teamtree_tree::{FlatTree, NodeId};

use crate::{IntentConfig, IntentError, IntentTracker};

/// A hand unseen this long has gone back to rest: the reach is over.
pub const HAND_GONE: Duration = Duration::from_millis(1200);

/// The hand came back to rest, but the object it went for has left its place: the watcher
/// keeps the person on it this long to see where it landed (at its target: finished; it shows
/// up there a frame or two after the hand, or after an arm out of the camera's way, leaves it).
pub const PLACE_GRACE: Duration = Duration::from_secs(3);

/// An object this far from where it started has been moved.
const MOVED: f64 = 0.03;
/// An object not seen for this long may have been moved (hidden by a hand or an arm).
const UNSEEN: Duration = Duration::from_millis(500);

/// A hand within this of where it rests has not left (metres).
pub const REST_RADIUS: f64 = 0.04;
/// A hand still within this of the object it goes for is grasping it, not resting (metres).
pub const GRASP_RADIUS: f64 = 0.08;
/// A hand that moved less than [`STILL_WITHIN`] for this long is still.
pub const STILL_FOR: Duration = Duration::from_millis(600);
pub const STILL_WITHIN: f64 = 0.015;

/// Where the person's hand is in its cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Still (where, once seen), or out of view.
    Resting(Option<[f64; 3]>),
    /// It left its rest: the intent system follows it.
    Reaching,
    /// Back from a placement: nothing to infer until it is still.
    Returning,
}

/// Whether the hand has kept still for [`STILL_FOR`].
#[derive(Debug, Clone, Default)]
struct Stillness {
    anchor: Option<([f64; 3], Time)>,
}

impl Stillness {
    fn update(&mut self, p: [f64; 3], now: Time) -> bool {
        match self.anchor {
            Some((a, since)) if dist(a, p) <= STILL_WITHIN => {
                now.saturating_sub(since) >= STILL_FOR
            }
            _ => {
                self.anchor = Some((p, now));
                false
            }
        }
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Prints a line as it happens: (when, what).
pub type WatchPrinter = Box<dyn FnMut(Time, &str) + Send>;

pub struct PersonWatcher {
    world: Arc<dyn World>,
    tree: Arc<FlatTree>,
    tracker: IntentTracker,
    /// What the model says the person is on.
    model: Option<NodeId>,
    /// A reach under way: when the hand was last seen (on the member's clock), and the stamp of
    /// the last hand observation used.
    last_seen: Option<Time>,
    last_stamp: Option<Time>,
    phase: Phase,
    still: Stillness,
    /// Where the hand rested before its last reach: a hand that paused on the way (to listen
    /// to a question) and then heads back there is going back, not reaching again.
    home: Option<[f64; 3]>,
    printer: Option<WatchPrinter>,
    /// Behaviors done, as the tracker knows.
    finished: BTreeSet<NodeId>,
    /// Where each object started.
    starts: Vec<(String, [f64; 3])>,
    /// The hand is back but the object moved: since when, and why the reach would be over.
    landing: Option<(Time, String)>,
    /// Placements seen, not yet long enough to count (teamtree-runtime's `Sightings` rule:
    /// seen at the target on every frame for `SETTLE`, else withdrawn).
    placing: Sightings,
    /// Lines said so far, for the caller.
    pub lines: Vec<(Time, String)>,
}

fn device(agent: &Agent, e: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::Agent {
        agent: agent.id().to_string(),
        what: format!("watching the person: {e}"),
    }
}

impl PersonWatcher {
    /// Watch through `world`; `objects` are where the tree's objects start and `targets`
    /// where they go (world frame).
    pub fn new(
        world: Arc<dyn World>,
        tree: Arc<FlatTree>,
        objects: &[(String, [f64; 3])],
        targets: &[(String, [f64; 3])],
        cfg: IntentConfig,
    ) -> Result<PersonWatcher, IntentError> {
        let mut tracker = IntentTracker::new(objects, cfg)?;
        for (name, t) in targets {
            tracker.set_target(name, *t)?;
        }
        Ok(PersonWatcher {
            world,
            tree,
            tracker,
            model: None,
            last_seen: None,
            last_stamp: None,
            phase: Phase::Resting(None),
            still: Stillness::default(),
            home: None,
            printer: None,
            finished: BTreeSet::new(),
            starts: objects.to_vec(),
            landing: None,
            placing: Sightings::default(),
            lines: Vec::new(),
        })
    }

    pub fn printer(mut self, p: WatchPrinter) -> PersonWatcher {
        self.printer = Some(p);
        self
    }

    fn note(&mut self, at: Time, what: String) {
        if let Some(p) = self.printer.as_mut() {
            p(at, &what);
        }
        self.lines.push((at, what));
    }

    fn object_of(&self, n: NodeId) -> String {
        self.tree
            .node(n)
            .behavior()
            .map(|b| b.object.clone())
            .unwrap_or_default()
    }

    /// Objects where the world sees them. One that reaches its target is the person's
    /// placement when the model has them on it, or when no robot is on it (they placed it
    /// unseen): it is Done once it has been seen there for `SETTLE` ([`Self::settle`]); what
    /// the team finished leaves the tracker's competition.
    fn follow_objects(&mut self, agent: &mut Agent, now: Time) -> Result<(), RuntimeError> {
        for b in &self.tree.behaviors {
            let Some(object) = self.tree.node(*b).behavior().map(|x| x.object.clone()) else {
                continue;
            };
            if agent.is_done(*b) && self.finished.insert(*b) {
                self.tracker
                    .set_done(&object)
                    .map_err(|e| device(agent, e))?;
            }
        }
        let objects = self.world.objects().map_err(|e| device(agent, e))?;
        for o in objects.iter().filter(|o| o.stamp > Time::ZERO) {
            tracing::trace!("{} seen at {:.3?} ({:?})", o.name, o.position, o.stamp);
        }
        for o in objects {
            let done = self
                .tracker
                .move_object(&o.name, o.position)
                .map_err(|e| device(agent, e))?;
            let Some(node) = self.tree.find_object(&o.name) else {
                continue;
            };
            let theirs = self.model == Some(node)
                || (!agent.node_state(node).peer_active && !agent.is_done(node));
            if !(done && theirs && self.finished.insert(node)) {
                continue;
            }
            self.placing.sight(node, now);
            // The way back starts now: stillness before it does not count.
            self.phase = Phase::Returning;
            self.still = Stillness::default();
            self.note(now, format!("sees the {} at its target", o.name));
        }
        self.settle(agent, now)
    }

    /// Placements seen: Done once seen at the target for `SETTLE`; one seen off it before
    /// then never was (a carry across the target, a wrong blob): the person is still on it.
    fn settle(&mut self, agent: &mut Agent, now: Time) -> Result<(), RuntimeError> {
        let mut seen = Vec::new();
        for n in self.placing.waiting() {
            let object = self.object_of(n);
            if self
                .tracker
                .at_target(&object)
                .map_err(|e| device(agent, e))?
            {
                seen.push(n);
            }
        }
        let settled = self.placing.update(&seen, now);
        for n in settled.confirmed {
            let object = self.object_of(n);
            if self.model == Some(n) {
                self.model = None;
            }
            if agent.is_done(n) {
                continue;
            }
            // The placement is the person's work, seen whole (from the sighting to now the
            // team did not hear of it: nobody was asked about an object already put down).
            if !matches!(agent.status(), Status::Working { node, .. } if node == n) {
                agent.start_observed(n, now);
            }
            agent.finish(n, now);
            // A reach for something else that began meanwhile goes on.
            if let Some(m) = self.model {
                agent.start_observed(m, now);
            }
            self.note(now, format!("is seen placing the {object} (intent: Done)"));
        }
        for n in settled.withdrawn {
            let object = self.object_of(n);
            self.tracker.reopen(&object).map_err(|e| device(agent, e))?;
            self.finished.remove(&n);
            if self.model == Some(n) {
                self.phase = Phase::Reaching;
            }
            self.note(now, format!("the {object} left its target again: not done"));
        }
        Ok(())
    }

    /// The hand: at rest (still, or out of view), reaching (it left its resting place: the
    /// tracker runs), or returning (after a placement: ignored until it is still again).
    fn follow_hand(&mut self, agent: &mut Agent, now: Time) -> Result<(), RuntimeError> {
        let hand = self
            .world
            .hands()
            .map_err(|e| device(agent, e))?
            .into_iter()
            .next();
        let Some(h) = hand.filter(|h| self.last_stamp != Some(h.stamp)) else {
            if self
                .last_seen
                .is_some_and(|t| now.saturating_sub(t) >= HAND_GONE)
            {
                self.last_seen = None;
                self.come_to_rest(agent, now, None, "hand gone");
            }
            return Ok(());
        };
        self.last_stamp = Some(h.stamp);
        self.last_seen = Some(now);
        let still = self.still.update(h.position, now);
        match self.phase {
            // A rest is where the hand was seen keeping still (not where it came back into
            // view): a hand seen moving first is on its way somewhere.
            Phase::Resting(None) if still => {
                self.phase = Phase::Resting(Some(h.position));
                self.home.get_or_insert(h.position);
            }
            Phase::Resting(None) => {}
            Phase::Resting(Some(rest)) => {
                if dist(h.position, rest) > self.tracker.config().min_travel.max(REST_RADIUS) {
                    if self.heads_home(rest, h.position) {
                        self.phase = Phase::Returning;
                        self.note(now, "the hand goes back to where it rested".into());
                        return Ok(());
                    }
                    if let Some((_, why)) = self.landing.clone() {
                        // A new reach: the last one is over, wherever its object is.
                        self.end_reach(agent, now, &why);
                    }
                    self.tracker.begin_reach(rest);
                    if self.home.is_none_or(|h| dist(h, rest) <= REST_RADIUS) {
                        self.home = Some(rest);
                    }
                    self.phase = Phase::Reaching;
                    self.note(now, "the hand leaves its rest: a reach begins".into());
                }
            }
            Phase::Reaching | Phase::Returning if still => {
                // Still at the object it goes for: grasping; anywhere else: at rest again.
                let at_object = self.model.is_some_and(|m| {
                    self.world_position(&self.object_of(m))
                        .is_some_and(|p| dist(p, h.position) <= GRASP_RADIUS)
                });
                if !at_object {
                    if self.phase == Phase::Returning {
                        self.home = Some(h.position);
                    }
                    self.come_to_rest(agent, now, Some(h.position), "the hand is back at rest");
                }
            }
            Phase::Returning => {}
            Phase::Reaching => {
                let statuses = self
                    .tracker
                    .try_update(h.position)
                    .map_err(|e| device(agent, e))?;
                for st in statuses.iter().filter(|st| st.chance > 0) {
                    tracing::debug!(
                        "hand {:?}: {} sim {:.2} chance {} started {}",
                        h.position,
                        st.object,
                        st.sim_score,
                        st.chance,
                        st.started
                    );
                }
            }
        }
        Ok(())
    }

    /// Whether a hand that rested at `rest`, away from its home, now moves toward home.
    fn heads_home(&self, rest: [f64; 3], at: [f64; 3]) -> bool {
        self.home.is_some_and(|home| {
            dist(rest, home) > REST_RADIUS && dist(at, home) < dist(rest, home) - REST_RADIUS
        })
    }

    /// The reach is over: what the model had the person on, they are not doing; unless that
    /// object has moved, then after [`PLACE_GRACE`] unless it is seen at its target by then.
    fn come_to_rest(&mut self, agent: &mut Agent, now: Time, at: Option<[f64; 3]>, why: &str) {
        self.phase = Phase::Resting(at);
        let Some(m) = self.model else { return };
        if self.placing.sighted(m) {
            // Placed, being confirmed: the person is on it until it counts.
            return;
        }
        // An object a teammate is working on moves in their hands, not the person's.
        let robots = agent.node_state(m).peer_active;
        if self.landing.is_none() && !robots && self.moved(&self.object_of(m), now) {
            self.landing = Some((now, why.to_string()));
            let object = self.object_of(m);
            self.note(
                now,
                format!("{why}, the {object} has moved: watching where it lands"),
            );
            return;
        }
        self.end_reach(agent, now, why);
    }

    fn end_reach(&mut self, agent: &mut Agent, now: Time, why: &str) {
        self.landing = None;
        if self.model.take().is_some() {
            agent.stop_observed(now, why);
            self.note(now, format!("{why}: the reach is over"));
        }
    }

    /// A moved object not seen at its target within the grace: the reach is over.
    fn landed(&mut self, agent: &mut Agent, now: Time) {
        let Some((since, why)) = self.landing.clone() else {
            return;
        };
        if self.model.is_none() {
            self.landing = None;
        } else if now.saturating_sub(since) >= PLACE_GRACE {
            self.end_reach(agent, now, &why);
        }
    }

    /// Whether `object` may have left where it started: seen away from it, or not seen for
    /// [`UNSEEN`] (behind the hand or an arm: where it shows up again decides).
    fn moved(&self, object: &str, now: Time) -> bool {
        let start = self
            .starts
            .iter()
            .find(|(n, _)| n == object)
            .map(|(_, p)| *p);
        match (start, self.world.object(object).ok()) {
            (Some(s), Some(o)) => {
                dist(s, o.position) > MOVED || now.saturating_sub(o.stamp) > UNSEEN
            }
            _ => false,
        }
    }

    fn world_position(&self, object: &str) -> Option<[f64; 3]> {
        self.world.object(object).ok().map(|o| o.position)
    }

    /// What the tracker says the person started, as the person's agent's work.
    fn model_intent(&mut self, agent: &mut Agent, now: Time) {
        if self.phase != Phase::Reaching {
            return;
        }
        let inferred = self
            .tracker
            .started()
            .and_then(|o| self.tree.find_object(o))
            .filter(|n| !agent.is_done(*n));
        let Some(n) = inferred.filter(|n| self.model != Some(*n)) else {
            return;
        };
        if self.model.is_some() {
            agent.stop_observed(now, "the intent system changed its mind");
        }
        agent.start_observed(n, now);
        self.model = Some(n);
        let object = self.object_of(n);
        self.note(
            now,
            format!("is seen going for the {object} (intent: Started)"),
        );
    }
}

impl<F: std::fmt::Debug> Supervisor<F> for PersonWatcher {
    /// A person's agent never executes: nothing faults.
    fn fault(
        &mut self,
        agent: &mut Agent,
        node: NodeId,
        fault: &F,
        now: Time,
    ) -> Result<(), RuntimeError> {
        GiveUp.fault(agent, node, fault, now)
    }

    fn pass(&mut self, agent: &mut Agent, now: Time) -> Result<(), RuntimeError> {
        // Someone else finished what the model had the person on.
        if self.model.is_some_and(|m| agent.is_done(m)) {
            self.model = None;
        }
        self.follow_objects(agent, now)?;
        self.landed(agent, now);
        self.follow_hand(agent, now)?;
        self.model_intent(agent, now);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;
    use teamtree_hal::{HalError, Observed, Pose};
    use teamtree_runtime::AgentConfig;

    /// What a camera would show: a hand and objects, set by the test frame by frame.
    #[derive(Default)]
    struct Scripted {
        hand: Mutex<Option<Observed>>,
        objects: Mutex<Vec<Observed>>,
    }

    fn seen(name: &str, p: [f64; 3], t: Time) -> Observed {
        Observed {
            name: name.into(),
            frame: "table".into(),
            position: p,
            stamp: t,
        }
    }

    impl World for Scripted {
        fn frame(&self) -> &str {
            "table"
        }
        fn base_from_world(&self) -> Pose {
            Pose::default()
        }
        fn objects(&self) -> Result<Vec<Observed>, HalError> {
            Ok(self.objects.lock().unwrap().clone())
        }
        fn hands(&self) -> Result<Vec<Observed>, HalError> {
            Ok(self.hand.lock().unwrap().iter().cloned().collect())
        }
    }

    fn lerp(a: [f64; 3], b: [f64; 3], f: f64) -> [f64; 3] {
        [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * f)
    }

    /// One leg of the hand: from, to, seconds, whether it carries the apple.
    type Leg = ([f64; 3], [f64; 3], f64, bool);

    /// The hand along `legs` at 10 Hz with the apple in it while it carries it, the cup still
    /// (`objects`: where the cup stands and the apple starts); `after` sees the person's agent
    /// after each pass, and whether the apple was being carried.
    fn walk(
        w: &mut PersonWatcher,
        agent: &mut Agent,
        world: &Scripted,
        (cup, apple): ([f64; 3], [f64; 3]),
        legs: &[Leg],
        after: &mut dyn FnMut(&Agent, bool),
    ) {
        let mut t = 0.0;
        let mut apple_at = apple;
        for &(from, to, secs, carrying) in legs {
            let n = (secs / 0.1) as usize;
            for k in 1..=n {
                t += 0.1;
                let now = Time::from_secs_f64(t);
                let hand = lerp(from, to, k as f64 / n as f64);
                if carrying {
                    apple_at = hand;
                }
                *world.hand.lock().unwrap() = Some(seen("human1", hand, now));
                *world.objects.lock().unwrap() =
                    vec![seen("cup", cup, now), seen("apple", apple_at, now)];
                Supervisor::<()>::pass(w, agent, now).expect("pass");
                agent.refresh(now);
                after(agent, carrying);
            }
        }
    }

    /// A person rests, reaches for the apple, carries it to its target and goes back: the
    /// model says Started, then Done, and the way back starts nothing.
    #[test]
    fn a_reach_a_placement_and_the_way_back() {
        let tree = Arc::new(FlatTree::new(
            &teamtree_tree::parse("((PLACE cup)AND(PLACE apple))").expect("tree"),
        ));
        let rest = [0.45, 0.25, 0.10];
        let (apple, goal) = ([0.0, 0.21, 0.04], [0.05, 0.35, 0.04]);
        let cup = [0.2, -0.2, 0.04];
        let world = Arc::new(Scripted::default());
        let mut w = PersonWatcher::new(
            world.clone(),
            tree.clone(),
            &[("cup".into(), cup), ("apple".into(), apple)],
            &[("cup".into(), [-0.1, 0.15, 0.04]), ("apple".into(), goal)],
            IntentConfig::default(),
        )
        .expect("watcher");
        let mut agent = Agent::new(AgentConfig::human("human1"), tree.clone());
        // (from, to, seconds, the hand carries the apple)
        let legs = [
            (rest, rest, 1.0, false),
            (rest, apple, 1.2, false),
            (apple, goal, 1.0, true),
            (goal, rest, 1.2, false),
            (rest, rest, 1.0, false),
        ];
        walk(
            &mut w,
            &mut agent,
            &world,
            (cup, apple),
            &legs,
            &mut |_, _| {},
        );
        let lines: Vec<&str> = w.lines.iter().map(|(_, l)| l.as_str()).collect();
        let apple_node = tree.find_object("apple").expect("apple");
        assert!(agent.is_done(apple_node), "{lines:?}");
        assert!(!agent.is_done(tree.find_object("cup").expect("cup")));
        let expected = [
            "the hand leaves its rest: a reach begins",
            "is seen going for the apple (intent: Started)",
            "sees the apple at its target",
            "is seen placing the apple (intent: Done)",
        ];
        assert_eq!(lines, expected, "and nothing on the way back");
        // Done once it had been seen at its target for the settle time, not at first sight.
        let at = |line: &str| w.lines.iter().find(|(_, l)| l == line).map(|(t, _)| *t);
        let (sighted, placed) = (
            at("sees the apple at its target").expect("sighted"),
            at("is seen placing the apple (intent: Done)").expect("placed"),
        );
        assert!(placed.saturating_sub(sighted) >= teamtree_runtime::SETTLE);
    }

    /// The apple carried across its target and on (a frame or two within the tolerance, then
    /// off it), then brought back and put down: the first sighting is withdrawn and never
    /// reaches the team; only the real placement is Done.
    #[test]
    fn an_object_carried_across_its_target_is_not_done_until_put_down_there() {
        let tree = Arc::new(FlatTree::new(
            &teamtree_tree::parse("((PLACE apple)THEN(PLACE cup))").expect("tree"),
        ));
        let rest = [0.45, 0.25, 0.10];
        let (apple, goal) = ([0.0, 0.21, 0.04], [0.05, 0.35, 0.04]);
        let beyond = [0.05, 0.55, 0.04];
        let cup = [0.2, -0.2, 0.04];
        let world = Arc::new(Scripted::default());
        let mut w = PersonWatcher::new(
            world.clone(),
            tree.clone(),
            &[("cup".into(), cup), ("apple".into(), apple)],
            &[("cup".into(), [-0.1, 0.15, 0.04]), ("apple".into(), goal)],
            IntentConfig::default(),
        )
        .expect("watcher");
        let mut agent = Agent::new(AgentConfig::human("human1"), tree.clone());
        let apple_node = tree.find_object("apple").expect("apple");
        let legs = [
            (rest, rest, 1.0, false),
            (rest, apple, 1.2, false),
            (apple, goal, 1.0, true),
            (goal, beyond, 0.6, true),
            (beyond, goal, 0.6, true),
            (goal, rest, 1.2, false),
            (rest, rest, 1.0, false),
        ];
        let mut done_while_carried = false;
        walk(
            &mut w,
            &mut agent,
            &world,
            (cup, apple),
            &legs,
            &mut |a, carrying| {
                done_while_carried |= carrying && a.is_done(apple_node);
            },
        );
        let lines: Vec<&str> = w.lines.iter().map(|(_, l)| l.as_str()).collect();
        assert!(!done_while_carried, "done while still carried: {lines:?}");
        assert!(
            lines.contains(&"the apple left its target again: not done"),
            "{lines:?}"
        );
        assert!(agent.is_done(apple_node), "{lines:?}");
        let placed = lines
            .iter()
            .filter(|l| **l == "is seen placing the apple (intent: Done)")
            .count();
        assert_eq!(placed, 1, "{lines:?}");
    }

    /// A hand that goes out and comes back without taking anything: the model says Started,
    /// then stops when the hand rests again.
    #[test]
    fn a_hand_that_comes_back_stops_the_model() {
        let tree = Arc::new(FlatTree::new(
            &teamtree_tree::parse("((PLACE cup)AND(PLACE apple))").expect("tree"),
        ));
        let rest = [0.45, 0.25, 0.10];
        let apple = [0.0, 0.21, 0.04];
        let world = Arc::new(Scripted::default());
        let objects = [
            ("cup".to_string(), [0.2, -0.2, 0.04]),
            ("apple".into(), apple),
        ];
        let mut w = PersonWatcher::new(
            world.clone(),
            tree.clone(),
            &objects,
            &[],
            IntentConfig::default(),
        )
        .expect("watcher");
        let mut agent = Agent::new(AgentConfig::human("human1"), tree.clone());
        let half_way = lerp(rest, apple, 0.7);
        let mut t = 0.0;
        for (from, to, secs) in [
            (rest, rest, 1.0),
            (rest, half_way, 0.8),
            (half_way, rest, 0.8),
            (rest, rest, 1.0),
        ] {
            let n = (secs / 0.1) as usize;
            for k in 1..=n {
                t += 0.1;
                let now = Time::from_secs_f64(t);
                let hand = lerp(from, to, k as f64 / n as f64);
                *world.hand.lock().unwrap() = Some(seen("human1", hand, now));
                *world.objects.lock().unwrap() =
                    objects.iter().map(|(n, p)| seen(n, *p, now)).collect();
                Supervisor::<()>::pass(&mut w, &mut agent, now).expect("pass");
                agent.refresh(now);
            }
        }
        let lines: Vec<&str> = w.lines.iter().map(|(_, l)| l.as_str()).collect();
        assert!(
            lines.contains(&"is seen going for the apple (intent: Started)"),
            "{lines:?}"
        );
        assert_eq!(
            lines.last().copied(),
            Some("the hand is back at rest: the reach is over"),
            "{lines:?}"
        );
        assert!(!agent.is_done(tree.find_object("apple").expect("apple")));
    }

    /// The person stops half way to listen (the robot asks about the apple), then goes back
    /// to where they rested: one reach, over when the hand stopped, and the way back is not a
    /// second reach (over ROS 2 a pause of 0.6 s once made it one, for the object an arm was
    /// carrying past the hand).
    #[test]
    fn a_pause_half_way_and_the_way_back_are_one_reach() {
        let tree = Arc::new(FlatTree::new(
            &teamtree_tree::parse("((PLACE cup)AND(PLACE apple))").expect("tree"),
        ));
        let rest = [0.45, 0.25, 0.10];
        let apple = [0.0, 0.21, 0.04];
        let world = Arc::new(Scripted::default());
        let objects = [
            ("cup".to_string(), [0.2, -0.2, 0.04]),
            ("apple".into(), apple),
        ];
        let mut w = PersonWatcher::new(
            world.clone(),
            tree.clone(),
            &objects,
            &[],
            IntentConfig::default(),
        )
        .expect("watcher");
        let mut agent = Agent::new(AgentConfig::human("human1"), tree.clone());
        let half_way = lerp(rest, apple, 0.6);
        let mut t = 0.0;
        for (from, to, secs) in [
            (rest, rest, 1.0),
            (rest, half_way, 0.8),
            (half_way, half_way, 1.0),
            (half_way, rest, 0.8),
            (rest, rest, 1.0),
            (rest, half_way, 0.8),
        ] {
            let n = (secs / 0.1f64).round() as usize;
            for k in 1..=n {
                t += 0.1;
                let now = Time::from_secs_f64(t);
                let hand = lerp(from, to, k as f64 / n as f64);
                *world.hand.lock().unwrap() = Some(seen("human1", hand, now));
                *world.objects.lock().unwrap() =
                    objects.iter().map(|(n, p)| seen(n, *p, now)).collect();
                Supervisor::<()>::pass(&mut w, &mut agent, now).expect("pass");
                agent.refresh(now);
            }
        }
        let lines: Vec<&str> = w.lines.iter().map(|(_, l)| l.as_str()).collect();
        let expected = [
            "the hand leaves its rest: a reach begins",
            "is seen going for the apple (intent: Started)",
            "the hand is back at rest: the reach is over",
            "the hand goes back to where it rested",
            // Home again, a new reach is one.
            "the hand leaves its rest: a reach begins",
            "is seen going for the apple (intent: Started)",
        ];
        assert_eq!(lines, expected);
    }

    /// The apple is carried off and the hand is back before the camera sees the apple at its
    /// target (the hand, or an arm backing off, hid it): the person stays on it while it
    /// lands, and is credited once it shows up there; never showing up ends the reach after
    /// the grace.
    #[test]
    fn a_placement_seen_after_the_hand_is_back_still_counts() {
        let tree = Arc::new(FlatTree::new(
            &teamtree_tree::parse("((PLACE cup)AND(PLACE apple))").expect("tree"),
        ));
        let rest = [0.45, 0.25, 0.10];
        let apple = [0.0, 0.21, 0.04];
        let target = [0.05, 0.35, 0.04];
        for shows_up in [true, false] {
            let world = Arc::new(Scripted::default());
            let objects = [
                ("cup".to_string(), [0.2, -0.2, 0.04]),
                ("apple".into(), apple),
            ];
            let mut w = PersonWatcher::new(
                world.clone(),
                tree.clone(),
                &objects,
                &[("apple".into(), target)],
                IntentConfig::default(),
            )
            .expect("watcher");
            let mut agent = Agent::new(AgentConfig::human("human1"), tree.clone());
            // Where the camera last saw the apple, phase by phase: at its start, carried (last
            // seen half way), then (hidden) at its target only after the hand is back.
            let half_way = lerp(apple, target, 0.5);
            let phases = [
                (rest, rest, 1.0, apple),
                (rest, apple, 1.0, apple),
                (apple, apple, 0.8, apple),
                (apple, half_way, 0.5, half_way),
                (half_way, rest, 0.8, half_way),
                (rest, rest, 1.5, half_way),
                (rest, rest, 2.5, if shows_up { target } else { half_way }),
            ];
            let mut t = 0.0;
            for (from, to, secs, apple_at) in phases {
                let n = (secs / 0.1f64).round() as usize;
                for k in 1..=n {
                    t += 0.1;
                    let now = Time::from_secs_f64(t);
                    let hand = lerp(from, to, k as f64 / n as f64);
                    *world.hand.lock().unwrap() = Some(seen("human1", hand, now));
                    *world.objects.lock().unwrap() =
                        vec![seen("cup", objects[0].1, now), seen("apple", apple_at, now)];
                    Supervisor::<()>::pass(&mut w, &mut agent, now).expect("pass");
                    agent.refresh(now);
                }
            }
            let lines: Vec<&str> = w.lines.iter().map(|(_, l)| l.as_str()).collect();
            assert!(
                lines.contains(
                    &"the hand is back at rest, the apple has moved: watching where it lands"
                ),
                "{lines:?}"
            );
            let done = agent.is_done(tree.find_object("apple").expect("apple"));
            assert_eq!(done, shows_up, "{lines:?}");
            if !shows_up {
                assert_eq!(
                    lines.last().copied(),
                    Some("the hand is back at rest: the reach is over"),
                    "{lines:?}"
                );
            }
        }
    }
}

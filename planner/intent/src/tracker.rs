//! The seed's intent system (4.1.2): SimScore, Chance, Started and Done per object from the
//! motion of the hand.

use serde::Serialize;

use crate::IntentError;

/// Thresholds of the intent system. `Default` gives the values the reach benchmark was run with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IntentConfig {
    /// Two SimScores closer than this count as the same maximum (a tie).
    pub tie_tolerance: f64,
    /// Started needs the leader's Chance to exceed every other object's by at least this many.
    pub started_lead: u32,
    /// Started also needs the leader's SimScore to be at least this.
    pub started_sim: f64,
    /// Hand samples closer than this (metres) to the initial hand position are not counted: the
    /// seed's reach starts when the hand moves, and a still hand makes every SimScore 1.
    pub min_travel: f64,
    /// An object within this distance (metres) of its target is Done.
    pub done_tolerance: f64,
}

impl Default for IntentConfig {
    fn default() -> IntentConfig {
        IntentConfig {
            tie_tolerance: 1e-6,
            started_lead: 5,
            started_sim: 0.9,
            min_travel: 0.02,
            done_tolerance: 0.03,
        }
    }
}

impl IntentConfig {
    pub fn validate(&self) -> Result<(), IntentError> {
        let bad = |field, value: f64, reason| {
            Err(IntentError::BadConfig {
                field,
                value,
                reason,
            })
        };
        if !(self.tie_tolerance.is_finite() && self.tie_tolerance >= 0.0) {
            return bad("tie_tolerance", self.tie_tolerance, "must be >= 0");
        }
        if !(self.started_sim.is_finite() && (-1.0..=1.0).contains(&self.started_sim)) {
            return bad("started_sim", self.started_sim, "must be in [-1, 1]");
        }
        if !(self.min_travel.is_finite() && self.min_travel >= 0.0) {
            return bad("min_travel", self.min_travel, "must be >= 0");
        }
        if !(self.done_tolerance.is_finite() && self.done_tolerance > 0.0) {
            return bad("done_tolerance", self.done_tolerance, "must be > 0");
        }
        Ok(())
    }
}

/// One object's entry of the seed's object status message.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectStatus {
    pub object: String,
    /// Eq. 4.1 for the latest hand sample (0 before the first counted sample).
    pub sim_score: f64,
    pub chance: u32,
    pub started: bool,
    pub done: bool,
}

#[derive(Debug, Clone)]
struct Tracked {
    name: String,
    position: [f64; 3],
    target: Option<[f64; 3]>,
    initial: Option<[f64; 3]>,
    sim: f64,
    chance: u32,
    started: bool,
    done: bool,
}

/// Per-object intent state for one person's hand. Feed it hand positions (any fixed frame, e.g.
/// the table frame) with [`IntentTracker::update`].
#[derive(Debug, Clone)]
pub struct IntentTracker {
    cfg: IntentConfig,
    objects: Vec<Tracked>,
    /// The hand position the current reach started from (h_XYZ of eq. 4.1).
    origin: Option<[f64; 3]>,
    /// Objects that had the highest SimScore on the previous counted sample.
    previous_leaders: Vec<usize>,
    rejected: u64,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    (n > 1e-9).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

fn finite(p: [f64; 3]) -> bool {
    p.iter().all(|x| x.is_finite())
}

/// Cosine similarity of two unit vectors.
fn cosine(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0)
}

impl IntentTracker {
    /// Objects by name and position (the same frame the hand will be given in).
    pub fn new(
        objects: &[(String, [f64; 3])],
        cfg: IntentConfig,
    ) -> Result<IntentTracker, IntentError> {
        cfg.validate()?;
        let mut tracked: Vec<Tracked> = Vec::with_capacity(objects.len());
        for (i, (name, p)) in objects.iter().enumerate() {
            if name.trim().is_empty() {
                return Err(IntentError::EmptyObjectName { index: i });
            }
            if let Some(first) = tracked.iter().position(|t| &t.name == name) {
                return Err(IntentError::DuplicateObject {
                    object: name.clone(),
                    first,
                    second: i,
                });
            }
            if !finite(*p) {
                return Err(IntentError::NonFinite {
                    what: format!("object '{name}'"),
                    value: *p,
                });
            }
            tracked.push(Tracked {
                name: name.clone(),
                position: *p,
                target: None,
                initial: None,
                sim: 0.0,
                chance: 0,
                started: false,
                done: false,
            });
        }
        Ok(IntentTracker {
            cfg,
            objects: tracked,
            origin: None,
            previous_leaders: Vec::new(),
            rejected: 0,
        })
    }

    pub fn config(&self) -> &IntentConfig {
        &self.cfg
    }

    fn index(&self, object: &str) -> Result<usize, IntentError> {
        self.objects
            .iter()
            .position(|t| t.name == object)
            .ok_or_else(|| IntentError::UnknownObject {
                object: object.to_string(),
                known: self
                    .objects
                    .iter()
                    .map(|t| t.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// A new hand sample. Non-finite samples are ignored (counted in
    /// [`IntentTracker::rejected_samples`]); use [`IntentTracker::try_update`] to get an error.
    pub fn update(&mut self, hand: [f64; 3]) -> Vec<ObjectStatus> {
        match self.try_update(hand) {
            Ok(s) => s,
            Err(_) => {
                self.rejected += 1;
                self.statuses()
            }
        }
    }

    /// Like [`IntentTracker::update`] but a non-finite sample is an error.
    pub fn try_update(&mut self, hand: [f64; 3]) -> Result<Vec<ObjectStatus>, IntentError> {
        if !finite(hand) {
            return Err(IntentError::NonFinite {
                what: "hand position".into(),
                value: hand,
            });
        }
        let origin = match self.origin {
            Some(o) => o,
            None => {
                self.begin_reach(hand);
                return Ok(self.statuses());
            }
        };
        if norm(sub(hand, origin)) < self.cfg.min_travel {
            return Ok(self.statuses());
        }
        // Eq. 4.1 for every object still to do.
        let mut best = f64::NEG_INFINITY;
        for t in self.objects.iter_mut().filter(|t| !t.done) {
            t.sim = match (t.initial, unit(sub(t.position, hand))) {
                (Some(v0), Some(v)) => cosine(v0, v),
                // The hand is at the object: the reach ended on it.
                (Some(_), None) => 1.0,
                (None, _) => 0.0,
            };
            best = best.max(t.sim);
        }
        if best == f64::NEG_INFINITY {
            return Ok(self.statuses());
        }
        let leaders: Vec<usize> = (0..self.objects.len())
            .filter(|&i| {
                let t = &self.objects[i];
                !t.done && t.initial.is_some() && best - t.sim <= self.cfg.tie_tolerance
            })
            .collect();
        // Chance: +1 for the maximum; on a tie +1 for every tied object, and +2 for the one that
        // led on the previous sample.
        let tie = leaders.len() > 1;
        for &i in &leaders {
            let twice = tie && self.previous_leaders.len() == 1 && self.previous_leaders[0] == i;
            self.objects[i].chance += if twice { 2 } else { 1 };
        }
        self.previous_leaders = leaders;
        self.infer_started();
        Ok(self.statuses())
    }

    fn infer_started(&mut self) {
        if self.objects.iter().any(|t| t.started && !t.done) {
            return;
        }
        let open: Vec<usize> = (0..self.objects.len())
            .filter(|&i| !self.objects[i].done)
            .collect();
        let Some(&lead) = open.iter().max_by_key(|&&i| self.objects[i].chance) else {
            return;
        };
        let top = self.objects[lead].chance;
        let second = open
            .iter()
            .filter(|&&i| i != lead)
            .map(|&i| self.objects[i].chance)
            .max()
            .unwrap_or(0);
        if top >= second + self.cfg.started_lead && self.objects[lead].sim >= self.cfg.started_sim {
            self.objects[lead].started = true;
        }
    }

    /// Start a new reach from `hand`: initial vectors are taken from here, Chance and Started
    /// are cleared for every object not done.
    pub fn begin_reach(&mut self, hand: [f64; 3]) {
        self.origin = Some(hand);
        self.previous_leaders.clear();
        for t in self.objects.iter_mut().filter(|t| !t.done) {
            t.initial = unit(sub(t.position, hand));
            t.sim = 0.0;
            t.chance = 0;
            t.started = false;
        }
    }

    /// The object is Done: it leaves the competition. When it was the person's (or nothing else
    /// is Started) the next hand sample starts a new reach; while the person is seen going for
    /// another object, it was someone else's, and their reach goes on (a teammate placing a cup
    /// used to restart the reach of a person carrying another one, mid-carry, and the new
    /// reach from there named the wrong object).
    pub fn set_done(&mut self, object: &str) -> Result<(), IntentError> {
        let i = self.index(object)?;
        let elsewhere = self
            .objects
            .iter()
            .enumerate()
            .any(|(j, o)| j != i && o.started && !o.done);
        let t = &mut self.objects[i];
        t.done = true;
        t.started = false;
        if !elsewhere {
            self.origin = None;
        }
        Ok(())
    }

    /// A Done that did not hold (the object was seen off its target again before it counted):
    /// the object is back in the competition.
    pub fn reopen(&mut self, object: &str) -> Result<(), IntentError> {
        let i = self.index(object)?;
        self.objects[i].done = false;
        Ok(())
    }

    /// Whether the object was last seen within the done tolerance of its target.
    pub fn at_target(&self, object: &str) -> Result<bool, IntentError> {
        let t = &self.objects[self.index(object)?];
        Ok(t.target
            .is_some_and(|g| norm(sub(t.position, g)) <= self.cfg.done_tolerance))
    }

    /// Where the object has to end up; [`IntentTracker::move_object`] sets Done once it is there.
    pub fn set_target(&mut self, object: &str, target: [f64; 3]) -> Result<(), IntentError> {
        if !finite(target) {
            return Err(IntentError::NonFinite {
                what: format!("target of '{object}'"),
                value: target,
            });
        }
        let i = self.index(object)?;
        self.objects[i].target = Some(target);
        Ok(())
    }

    /// A new observed position of an object (from perception). Returns true when this made it
    /// Done (it reached its target).
    pub fn move_object(&mut self, object: &str, position: [f64; 3]) -> Result<bool, IntentError> {
        if !finite(position) {
            return Err(IntentError::NonFinite {
                what: format!("position of '{object}'"),
                value: position,
            });
        }
        let i = self.index(object)?;
        self.objects[i].position = position;
        let t = &self.objects[i];
        if !t.done {
            if let Some(target) = t.target {
                if norm(sub(position, target)) <= self.cfg.done_tolerance {
                    self.set_done(object)?;
                    return Ok(true);
                }
            }
            if let (Some(o), Some(_)) = (self.origin, t.initial) {
                self.objects[i].initial = unit(sub(position, o));
            }
        }
        Ok(false)
    }

    /// The object the person is inferred to be going for, if any.
    pub fn started(&self) -> Option<&str> {
        self.objects
            .iter()
            .find(|t| t.started && !t.done)
            .map(|t| t.name.as_str())
    }

    /// The current object with the highest Chance among those not done (first on a tie).
    pub fn leader(&self) -> Option<&str> {
        let mut best: Option<&Tracked> = None;
        for t in self.objects.iter().filter(|t| !t.done && t.chance > 0) {
            if best.is_none_or(|b| t.chance > b.chance) {
                best = Some(t);
            }
        }
        best.map(|t| t.name.as_str())
    }

    pub fn statuses(&self) -> Vec<ObjectStatus> {
        self.objects
            .iter()
            .map(|t| ObjectStatus {
                object: t.name.clone(),
                sim_score: t.sim,
                chance: t.chance,
                started: t.started,
                done: t.done,
            })
            .collect()
    }

    /// Non-finite hand samples [`IntentTracker::update`] ignored.
    pub fn rejected_samples(&self) -> u64 {
        self.rejected
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn objs() -> Vec<(String, [f64; 3])> {
        vec![
            ("cup".into(), [0.5, 0.3, 0.0]),
            ("teapot".into(), [0.5, -0.3, 0.0]),
            ("apple".into(), [0.2, 0.0, 0.0]),
        ]
    }

    fn status<'a>(s: &'a [ObjectStatus], name: &str) -> &'a ObjectStatus {
        s.iter().find(|x| x.object == name).expect("object present")
    }

    #[test]
    fn straight_reach_starts_the_right_object_and_only_it() {
        let mut t = IntentTracker::new(&objs(), IntentConfig::default()).expect("valid");
        let start = [0.0, 0.0, 0.3];
        let goal = [0.5, 0.3, 0.0];
        let mut started_at = None;
        for k in 0..=20 {
            let a = k as f64 / 20.0;
            let h = [
                start[0] + a * (goal[0] - start[0]),
                start[1] + a * (goal[1] - start[1]),
                start[2] + a * (goal[2] - start[2]),
            ];
            let s = t.update(h);
            if started_at.is_none() && status(&s, "cup").started {
                started_at = Some(k);
            }
            assert!(!status(&s, "teapot").started && !status(&s, "apple").started);
        }
        let s = t.statuses();
        // Moving straight at the cup keeps its direction: SimScore 1, +1 Chance per sample.
        assert!((status(&s, "cup").sim_score - 1.0).abs() < 1e-9);
        assert_eq!(status(&s, "cup").chance, 20);
        assert_eq!(status(&s, "teapot").chance, 0);
        // First counted sample is k=1; the default lead of 5 is reached at k=5.
        assert_eq!(started_at, Some(5));
        assert_eq!(t.started(), Some("cup"));
    }

    #[test]
    fn sim_score_is_the_cosine_of_eq_4_1() {
        let objects = vec![("a".to_string(), [1.0, 0.0, 0.0])];
        let cfg = IntentConfig {
            min_travel: 0.0,
            ..IntentConfig::default()
        };
        let mut t = IntentTracker::new(&objects, cfg).expect("valid");
        t.update([0.0, 0.0, 0.0]);
        // Initial vector (1,0,0); from (0,1,0) the vector is (1,-1,0)/sqrt2: cos = 1/sqrt2.
        let s = t.update([0.0, 1.0, 0.0]);
        assert!((s[0].sim_score - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
    }

    #[test]
    fn ties_increment_all_and_the_previous_leader_twice() {
        // Two objects symmetric about the x axis.
        let objects = vec![
            ("l".to_string(), [1.0, 1.0, 0.0]),
            ("r".to_string(), [1.0, -1.0, 0.0]),
        ];
        let cfg = IntentConfig {
            min_travel: 0.0,
            started_lead: 100,
            ..IntentConfig::default()
        };
        let mut t = IntentTracker::new(&objects, cfg).expect("valid");
        t.update([0.0, 0.0, 0.0]);
        // Toward l: l leads alone.
        let s = t.update([0.1, 0.1, 0.0]);
        assert_eq!((s[0].chance, s[1].chance), (1, 0));
        // Back on the axis of symmetry: a tie; l led before, so l gets 2 and r gets 1.
        let s = t.update([0.2, 0.0, 0.0]);
        assert!((s[0].sim_score - s[1].sim_score).abs() < 1e-12);
        assert_eq!((s[0].chance, s[1].chance), (3, 1));
        // Still a tie, but the previous sample was a tie too: no single previous leader.
        let s = t.update([0.3, 0.0, 0.0]);
        assert_eq!((s[0].chance, s[1].chance), (4, 2));
    }

    #[test]
    fn still_hand_counts_nothing_and_done_leaves_the_competition() {
        let mut t = IntentTracker::new(&objs(), IntentConfig::default()).expect("valid");
        t.update([0.0, 0.0, 0.3]);
        let s = t.update([0.005, 0.0, 0.3]);
        assert!(s.iter().all(|x| x.chance == 0));
        t.set_target("cup", [0.0, 0.6, 0.0]).expect("known");
        assert!(!t.move_object("cup", [0.2, 0.5, 0.0]).expect("known"));
        assert!(t.move_object("cup", [0.01, 0.59, 0.0]).expect("known"));
        let s = t.statuses();
        assert!(status(&s, "cup").done);
        // Next reach toward the teapot starts from the new hand position.
        t.update([0.0, 0.0, 0.3]);
        for k in 1..=5 {
            t.update([0.1 * k as f64, -0.06 * k as f64, 0.3 - 0.06 * k as f64]);
        }
        assert_eq!(t.started(), Some("teapot"));
        assert_eq!(status(&t.statuses(), "cup").chance, 0);
    }

    #[test]
    fn an_object_someone_else_finishes_does_not_restart_the_reach() {
        let mut t = IntentTracker::new(&objs(), IntentConfig::default()).expect("valid");
        // Halfway to the teapot in ten steps.
        let towards = |k: usize| [0.05 * k as f64, -0.03 * k as f64, 0.3 - 0.03 * k as f64];
        t.update(towards(0));
        for k in 1..=6 {
            t.update(towards(k));
        }
        assert_eq!(t.started(), Some("teapot"));
        let chance = status(&t.statuses(), "teapot").chance;
        t.set_done("cup").expect("known");
        // The hand carries on: still going for the teapot, its Chance kept and growing.
        let s = t.update(towards(7));
        assert_eq!(t.started(), Some("teapot"));
        assert_eq!(status(&s, "teapot").chance, chance + 1);
        // The teapot's own Done ends the reach: the next sample starts a new one.
        t.set_done("teapot").expect("known");
        let s = t.update(towards(8));
        assert!(s.iter().all(|x| x.chance == 0 || x.done), "{s:?}");
    }

    #[test]
    fn bad_input_is_named() {
        let dup = vec![
            ("cup".to_string(), [0.0; 3]),
            ("cup".to_string(), [1.0, 0.0, 0.0]),
        ];
        let e = IntentTracker::new(&dup, IntentConfig::default()).expect_err("duplicate");
        assert_eq!(
            e,
            IntentError::DuplicateObject {
                object: "cup".into(),
                first: 0,
                second: 1
            }
        );
        let nan = vec![("cup".to_string(), [f64::NAN, 0.0, 0.0])];
        let e = IntentTracker::new(&nan, IntentConfig::default()).expect_err("nan");
        assert!(e.to_string().contains("object 'cup'"), "{e}");
        let mut t = IntentTracker::new(&objs(), IntentConfig::default()).expect("valid");
        let e = t.set_done("mug").expect_err("unknown");
        assert!(e.to_string().contains("'mug'") && e.to_string().contains("teapot"));
        t.update([f64::INFINITY, 0.0, 0.0]);
        assert_eq!(t.rejected_samples(), 1);
        let cfg = IntentConfig {
            started_sim: 2.0,
            ..IntentConfig::default()
        };
        let e = IntentTracker::new(&objs(), cfg).expect_err("bad cfg");
        assert!(matches!(
            e,
            IntentError::BadConfig {
                field: "started_sim",
                ..
            }
        ));
    }
}

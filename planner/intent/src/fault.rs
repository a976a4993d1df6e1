//! The seed's faults (3.3) — Missed, Dropped, Unreachable, Positioning — detected from real
//! signals, and their dialogues ending in human_finish, robot_finish, collab_finish or
//! robot_retry.

use std::time::Duration;

use serde::Serialize;
use teamtree_hal::{GripperState, GripperStatus, Time};
use teamtree_kinematics::KinematicsError;

use crate::dialogue::{check_phrase, fill, Branch, Dialogue, Question, RunningDialogue};
use crate::{AnswerSource, AnswerWords, EventKind, EventLog, IntentError};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FaultKind {
    /// The grasp closed on nothing.
    Missed,
    /// The object fell out of the gripper after it was picked.
    Dropped,
    /// The arm cannot get to the object.
    Unreachable,
    /// The object was placed too far from its target.
    Positioning,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fault {
    pub kind: FaultKind,
    pub object: String,
    /// What the signal showed, for the log.
    pub detail: String,
}

/// The seed's four resolutions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FaultResolution {
    /// The person does the rest of the task.
    HumanFinish,
    /// The robot finishes after brief help.
    RobotFinish,
    /// Person and robot finish it together.
    CollabFinish,
    /// The robot deactivates the node and tries again later.
    RobotRetry,
}

impl FaultResolution {
    /// The seed's name on the dialogue topic.
    pub fn as_str(self) -> &'static str {
        match self {
            FaultResolution::HumanFinish => "human_finish",
            FaultResolution::RobotFinish => "robot_finish",
            FaultResolution::CollabFinish => "collab_finish",
            FaultResolution::RobotRetry => "robot_retry",
        }
    }
}

/// The gripper closed and reports it met nothing.
pub fn detect_missed(object: &str, gripper: &GripperState) -> Option<Fault> {
    (gripper.status == GripperStatus::Missed).then(|| Fault {
        kind: FaultKind::Missed,
        object: object.to_string(),
        detail: format!(
            "gripper closed on nothing (opening {:.2}, force {:.1} N)",
            gripper.opening, gripper.force
        ),
    })
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// While the robot carries `object`: the gripper stopped holding (it no longer reports
/// `Gripping`), or the tracked object is more than `tolerance` metres from the gripper.
pub fn detect_dropped(
    object: &str,
    gripper: &GripperState,
    gripper_position: [f64; 3],
    observed_object: Option<[f64; 3]>,
    tolerance: f64,
) -> Option<Fault> {
    let fault = |detail: String| {
        Some(Fault {
            kind: FaultKind::Dropped,
            object: object.to_string(),
            detail,
        })
    };
    if let Some(p) = observed_object {
        let d = dist(p, gripper_position);
        if d.is_finite() && d > tolerance {
            return fault(format!(
                "object seen {:.0} mm from the gripper (tolerance {:.0} mm)",
                d * 1e3,
                tolerance * 1e3
            ));
        }
    }
    if !matches!(
        gripper.status,
        GripperStatus::Gripping | GripperStatus::Moving
    ) {
        return fault(format!(
            "gripper reports {:?} while carrying",
            gripper.status
        ));
    }
    None
}

/// Kinematics could not find a way to the object.
pub fn detect_unreachable(object: &str, error: &KinematicsError) -> Option<Fault> {
    match error {
        KinematicsError::Unreachable { reason, .. } => Some(Fault {
            kind: FaultKind::Unreachable,
            object: object.to_string(),
            detail: reason.to_string(),
        }),
        _ => None,
    }
}

/// The object came to rest farther than `tolerance` metres from where it had to go.
pub fn detect_positioning(
    object: &str,
    placed: [f64; 3],
    target: [f64; 3],
    tolerance: f64,
) -> Option<Fault> {
    let d = dist(placed, target);
    (d.is_nan() || d > tolerance).then(|| Fault {
        kind: FaultKind::Positioning,
        object: object.to_string(),
        detail: format!(
            "placed {:.0} mm from the target (tolerance {:.0} mm)",
            d * 1e3,
            tolerance * 1e3
        ),
    })
}

/// What the robot says in the fault dialogues; `{object}` is the object, `{question}` in
/// `reask` the question. Defaults follow seed 3.3.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultPhrases {
    pub missed_ask: String,
    pub dropped_ask: String,
    /// Missed/Dropped, yes: put it back, the robot retries later.
    pub put_back: String,
    pub unreachable_ask: String,
    /// Unreachable, yes: the robot takes it from the person and finishes.
    pub hand_over: String,
    /// Missed/Dropped/Unreachable, no: will the person place it?
    pub will_you_place: String,
    pub you_place: String,
    pub retry_later: String,
    pub positioning_ask: String,
    pub positioning_thanks: String,
    pub reask: String,
    /// No understood reply after the re-ask.
    pub default_retry: String,
    /// The robot has retried the object [`FaultHandler::max_retries`] times: the person is asked
    /// to finish it (it must contain `you_place`'s request so a listener knows what is asked).
    pub give_up: String,
}

impl Default for FaultPhrases {
    fn default() -> FaultPhrases {
        let s = |x: &str| x.to_string();
        FaultPhrases {
            missed_ask: s("I missed the {object}. Can we try again?"),
            dropped_ask: s("I dropped the {object}. Can we try again?"),
            put_back: s("Please place the {object} in its original position on the table. I will try picking it up later."),
            unreachable_ask: s("Can you please bring me the {object}? It is out of my reach."),
            hand_over: s("Thank you. I will take the {object} from you and finish the task."),
            will_you_place: s("Will you place the {object}?"),
            you_place: s("Thank you. Please place the {object} in its final position."),
            retry_later: s("Okay, I will try the {object} again later."),
            positioning_ask: s("I need help positioning the {object} precisely. Can you please help me place the {object}?"),
            positioning_thanks: s("Thank you for helping me place the {object}."),
            reask: s("Sorry, I did not understand. {question} Please say yes or no."),
            default_retry: s("I did not understand. I will try the {object} again later."),
            give_up: s("I cannot take the {object}, however often I try. Please place the {object} in its final position."),
        }
    }
}

/// What a line a robot said in a fault dialogue asks of the person who hears it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FaultLine {
    /// A yes/no question about `object`: `opening` the dialogue's first question (missed,
    /// dropped, out of reach, positioning), else "Will you place it?"; `again` when re-asked.
    Ask {
        object: String,
        opening: bool,
        again: bool,
    },
    /// "Please place the X in its original position": the robot tries again later.
    PutBack(String),
    /// "Please place the X in its final position": the person does it.
    PlaceIt(String),
    /// "Thank you for helping me place the X": the person moves it onto its target.
    HelpPlace(String),
}

impl FaultPhrases {
    /// The person's side: what `line` asks of them, for the tree's `objects`.
    pub fn heard(&self, line: &str, objects: &[String]) -> Option<FaultLine> {
        let says = |t: &str, o: &str| line.contains(&fill(t, &[("object", o)]));
        let about = |ts: &[&String]| {
            objects
                .iter()
                .find(|o| ts.iter().any(|t| says(t, o)))
                .cloned()
        };
        let again = self
            .reask
            .split("{question}")
            .next()
            .is_some_and(|head| !head.is_empty() && line.starts_with(head));
        let opening = [
            &self.missed_ask,
            &self.dropped_ask,
            &self.unreachable_ask,
            &self.positioning_ask,
        ];
        if let Some(object) = about(&opening) {
            return Some(FaultLine::Ask {
                object,
                opening: true,
                again,
            });
        }
        if let Some(object) = about(&[&self.will_you_place]) {
            return Some(FaultLine::Ask {
                object,
                opening: false,
                again,
            });
        }
        if let Some(o) = about(&[&self.put_back]) {
            return Some(FaultLine::PutBack(o));
        }
        if let Some(o) = about(&[&self.you_place, &self.give_up]) {
            return Some(FaultLine::PlaceIt(o));
        }
        about(&[&self.positioning_thanks]).map(FaultLine::HelpPlace)
    }

    pub fn validate(&self) -> Result<(), IntentError> {
        let o = ["{object}"];
        for (name, text) in [
            ("missed_ask", &self.missed_ask),
            ("dropped_ask", &self.dropped_ask),
            ("put_back", &self.put_back),
            ("unreachable_ask", &self.unreachable_ask),
            ("hand_over", &self.hand_over),
            ("will_you_place", &self.will_you_place),
            ("you_place", &self.you_place),
            ("retry_later", &self.retry_later),
            ("positioning_ask", &self.positioning_ask),
            ("positioning_thanks", &self.positioning_thanks),
            ("default_retry", &self.default_retry),
            ("give_up", &self.give_up),
        ] {
            check_phrase(name, text, &o)?;
        }
        check_phrase("reask", &self.reask, &["{question}"])
    }
}

/// The dialogue for one fault (seed 3.3):
/// - Missed / Dropped: "try again?" yes -> put it back, robot_retry; no -> "will you place
///   it?" yes -> human_finish, no -> robot_retry.
/// - Unreachable: "bring it to me?" yes -> robot_finish; no -> "will you place it?" yes ->
///   human_finish, no -> robot_retry.
/// - Positioning: "help me place it?" yes -> collab_finish; no -> robot_retry.
///
/// Not understood twice: robot_retry (the robot deactivates the node; nothing is forced on
/// the person).
pub fn fault_dialogue(fault: &Fault, phrases: &FaultPhrases) -> Dialogue<FaultResolution> {
    use FaultResolution::*;
    let f = |t: &str| fill(t, &[("object", &fault.object)]);
    let end = |t: &str, outcome| Branch::End { say: f(t), outcome };
    let will_you = Question {
        text: f(&phrases.will_you_place),
        yes: end(&phrases.you_place, HumanFinish),
        no: end(&phrases.retry_later, RobotRetry),
    };
    let questions = match fault.kind {
        FaultKind::Missed | FaultKind::Dropped => {
            let ask = if fault.kind == FaultKind::Missed {
                &phrases.missed_ask
            } else {
                &phrases.dropped_ask
            };
            vec![
                Question {
                    text: f(ask),
                    yes: end(&phrases.put_back, RobotRetry),
                    no: Branch::Ask(1),
                },
                will_you,
            ]
        }
        FaultKind::Unreachable => vec![
            Question {
                text: f(&phrases.unreachable_ask),
                yes: end(&phrases.hand_over, RobotFinish),
                no: Branch::Ask(1),
            },
            will_you,
        ],
        FaultKind::Positioning => vec![Question {
            text: f(&phrases.positioning_ask),
            yes: end(&phrases.positioning_thanks, CollabFinish),
            no: end(&phrases.retry_later, RobotRetry),
        }],
    };
    Dialogue::new(
        questions,
        &phrases.reask,
        f(&phrases.default_retry),
        RobotRetry,
    )
}

/// A robot retries one object at most this often (robot_retry) before it asks the person to
/// finish it: a real arm must not loop on an object it keeps missing.
pub const MAX_RETRIES: usize = 3;

/// Runs fault dialogues one at a time against an [`AnswerSource`], recording every event.
pub struct FaultHandler<A: AnswerSource> {
    source: A,
    phrases: FaultPhrases,
    words: AnswerWords,
    pub answer_timeout: Duration,
    /// robot_retry at most this often per object; the next fault on it ends in human_finish
    /// without a question ([`FaultPhrases::give_up`]).
    pub max_retries: usize,
    current: Option<(Fault, RunningDialogue<FaultResolution>)>,
    /// A fault settled without a dialogue, for the next poll.
    decided: Option<FaultResolution>,
    pub log: EventLog,
    /// Settled faults, in order.
    pub settled: Vec<(Fault, FaultResolution)>,
}

impl<A: AnswerSource> FaultHandler<A> {
    pub fn new(
        source: A,
        phrases: FaultPhrases,
        words: AnswerWords,
    ) -> Result<FaultHandler<A>, IntentError> {
        phrases.validate()?;
        Ok(FaultHandler {
            source,
            phrases,
            words,
            answer_timeout: Duration::from_secs(10),
            max_retries: MAX_RETRIES,
            current: None,
            decided: None,
            log: EventLog::default(),
            settled: Vec::new(),
        })
    }

    pub fn busy(&self) -> bool {
        self.current.is_some() || self.decided.is_some()
    }

    /// How often faults on `object` were settled robot_retry so far.
    pub fn retries_of(&self, object: &str) -> usize {
        self.settled
            .iter()
            .filter(|(f, r)| f.object == object && *r == FaultResolution::RobotRetry)
            .count()
    }

    /// Record the fault and open its dialogue; after [`FaultHandler::max_retries`] retries of
    /// the object, ask the person to finish it instead (human_finish, no question). A fault
    /// arriving while another is being discussed is an error naming the state (the robot
    /// handles one fault at a time).
    pub fn report(&mut self, fault: Fault, at: Time) -> Result<(), IntentError> {
        if self.busy() {
            return Err(IntentError::DialogueState {
                state: "discussing another fault",
                action: "open a new fault dialogue",
            });
        }
        self.log.push(
            at,
            EventKind::FaultDetected {
                fault: fault.clone(),
            },
        );
        if self.retries_of(&fault.object) >= self.max_retries {
            let text = fill(&self.phrases.give_up, &[("object", &fault.object)]);
            self.log.push(at, EventKind::Said { text });
            self.settle(fault, FaultResolution::HumanFinish, at);
            self.decided = Some(FaultResolution::HumanFinish);
            return Ok(());
        }
        let d = fault_dialogue(&fault, &self.phrases);
        let r = RunningDialogue::begin(d, at, &mut self.log)?;
        self.current = Some((fault, r));
        Ok(())
    }

    /// Advance the open dialogue; the resolution once it ends, `Ok(None)` while waiting or when
    /// no fault is open.
    pub fn poll(&mut self, at: Time) -> Result<Option<FaultResolution>, IntentError> {
        if let Some(res) = self.decided.take() {
            return Ok(Some(res));
        }
        let Some((_, r)) = self.current.as_mut() else {
            return Ok(None);
        };
        let Some((res, _)) = r.poll(
            &mut self.source,
            &self.words,
            self.answer_timeout,
            at,
            &mut self.log,
        )?
        else {
            return Ok(None);
        };
        if let Some((fault, _)) = self.current.take() {
            self.settle(fault, res, at);
        }
        Ok(Some(res))
    }

    fn settle(&mut self, fault: Fault, res: FaultResolution, at: Time) {
        self.log.push(
            at,
            EventKind::FaultSettled {
                object: fault.object.clone(),
                resolution: res,
            },
        );
        self.settled.push((fault, res));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_person_tells_what_a_fault_line_asks_of_them() {
        let p = FaultPhrases::default();
        let objects: Vec<String> = ["cup", "apple"].map(String::from).to_vec();
        let ask = |object: &str, opening, again| FaultLine::Ask {
            object: object.into(),
            opening,
            again,
        };
        assert_eq!(
            p.heard("I missed the apple. Can we try again?", &objects),
            Some(ask("apple", true, false))
        );
        assert_eq!(
            p.heard(
                "Sorry, I did not understand. I dropped the cup. Can we try again? Please say yes or no.",
                &objects
            ),
            Some(ask("cup", true, true))
        );
        assert_eq!(
            p.heard("Will you place the cup?", &objects),
            Some(ask("cup", false, false))
        );
        assert_eq!(
            p.heard(
                "Please place the apple in its original position on the table. I will try picking it up later.",
                &objects
            ),
            Some(FaultLine::PutBack("apple".into()))
        );
        assert_eq!(
            p.heard(
                "Thank you. Please place the cup in its final position.",
                &objects
            ),
            Some(FaultLine::PlaceIt("cup".into()))
        );
        assert_eq!(
            p.heard("Thank you for helping me place the cup.", &objects),
            Some(FaultLine::HelpPlace("cup".into()))
        );
        assert_eq!(p.heard("Alright I will place the cup.", &objects), None);
    }
    use crate::ScriptedAnswers;
    use teamtree_kinematics::UnreachableReason;

    fn gripper(status: GripperStatus) -> GripperState {
        GripperState {
            stamp: Time::ZERO,
            opening: 0.0,
            force: 0.0,
            status,
        }
    }

    fn settle(fault: Fault, replies: &[&str]) -> (FaultResolution, Vec<String>) {
        let mut h = FaultHandler::new(
            ScriptedAnswers::new(replies.iter().copied()),
            FaultPhrases::default(),
            AnswerWords::default(),
        )
        .expect("valid phrases");
        h.report(fault, Time::ZERO).expect("idle");
        for k in 1..=10 {
            if let Some(r) = h.poll(Time::from_millis(k)).expect("open") {
                let said = h.log.said().iter().map(|s| s.to_string()).collect();
                return (r, said);
            }
        }
        panic!("fault dialogue did not end")
    }

    fn fault(kind: FaultKind) -> Fault {
        Fault {
            kind,
            object: "cup".into(),
            detail: String::new(),
        }
    }

    #[test]
    fn detectors_fire_on_their_signals_only() {
        assert_eq!(
            detect_missed("cup", &gripper(GripperStatus::Missed)).map(|f| f.kind),
            Some(FaultKind::Missed)
        );
        assert_eq!(
            detect_missed("cup", &gripper(GripperStatus::Gripping)),
            None
        );
        let g = gripper(GripperStatus::Gripping);
        let at = [0.5, 0.0, 0.2];
        assert_eq!(
            detect_dropped("cup", &g, at, Some([0.5, 0.0, 0.19]), 0.05),
            None
        );
        let d = detect_dropped("cup", &g, at, Some([0.5, 0.0, 0.0]), 0.05).expect("fell");
        assert_eq!(d.kind, FaultKind::Dropped);
        assert!(d.detail.contains("200 mm"), "{}", d.detail);
        assert!(detect_dropped("cup", &gripper(GripperStatus::Closed), at, None, 0.05).is_some());
        let e = KinematicsError::Unreachable {
            what: "pick cup".into(),
            reason: UnreachableReason::OutOfWorkspace {
                distance: 1.6,
                reach: 1.2,
            },
        };
        let u = detect_unreachable("cup", &e).expect("unreachable");
        assert!(u.detail.contains("out of my reach"), "{}", u.detail);
        let other = KinematicsError::Timing { reason: "x".into() };
        assert_eq!(detect_unreachable("cup", &other), None);
        assert_eq!(
            detect_positioning("cup", [0.5, 0.0, 0.0], [0.51, 0.0, 0.0], 0.02),
            None
        );
        let p = detect_positioning("cup", [0.5, 0.0, 0.0], [0.55, 0.0, 0.0], 0.02).expect("off");
        assert!(p.detail.contains("50 mm"), "{}", p.detail);
    }

    #[test]
    fn missed_and_dropped_branches() {
        use FaultResolution::*;
        let (r, said) = settle(fault(FaultKind::Missed), &["yes"]);
        assert_eq!(r, RobotRetry);
        assert_eq!(said[0], "I missed the cup. Can we try again?");
        assert!(said[1].contains("original position"));
        let (r, said) = settle(fault(FaultKind::Dropped), &["no", "yes"]);
        assert_eq!(r, HumanFinish);
        assert_eq!(said[0], "I dropped the cup. Can we try again?");
        assert_eq!(said[1], "Will you place the cup?");
        let (r, _) = settle(fault(FaultKind::Missed), &["no", "no"]);
        assert_eq!(r, RobotRetry);
    }

    #[test]
    fn unreachable_and_positioning_branches() {
        use FaultResolution::*;
        let (r, said) = settle(fault(FaultKind::Unreachable), &["yes"]);
        assert_eq!(r, RobotFinish);
        assert_eq!(
            said[0],
            "Can you please bring me the cup? It is out of my reach."
        );
        assert_eq!(
            settle(fault(FaultKind::Unreachable), &["no", "yes"]).0,
            HumanFinish
        );
        assert_eq!(
            settle(fault(FaultKind::Unreachable), &["no", "no"]).0,
            RobotRetry
        );
        assert_eq!(
            settle(fault(FaultKind::Positioning), &["sure"]).0,
            CollabFinish
        );
        assert_eq!(settle(fault(FaultKind::Positioning), &["no"]).0, RobotRetry);
        // Two unrecognised replies: re-ask once, then the safe default.
        let (r, said) = settle(fault(FaultKind::Unreachable), &["what", "huh"]);
        assert_eq!(r, RobotRetry);
        assert_eq!(said.len(), 3);
        assert_eq!(RobotRetry.as_str(), "robot_retry");
    }

    #[test]
    fn events_record_the_whole_fault() {
        let mut h = FaultHandler::new(
            ScriptedAnswers::new(["no", "yes"]),
            FaultPhrases::default(),
            AnswerWords::default(),
        )
        .expect("valid");
        h.report(fault(FaultKind::Missed), Time::ZERO)
            .expect("idle");
        let e = h
            .report(fault(FaultKind::Dropped), Time::ZERO)
            .expect_err("one at a time");
        assert!(e.to_string().contains("discussing another fault"));
        assert_eq!(h.poll(Time::from_millis(1)).expect("open"), None);
        assert_eq!(
            h.poll(Time::from_millis(2)).expect("open"),
            Some(FaultResolution::HumanFinish)
        );
        assert!(!h.busy());
        let kinds: Vec<&str> = h
            .log
            .events
            .iter()
            .map(|e| match e.kind {
                EventKind::FaultDetected { .. } => "fault",
                EventKind::Said { .. } => "said",
                EventKind::Heard { .. } => "heard",
                EventKind::FaultSettled { .. } => "settled",
                _ => "other",
            })
            .collect();
        assert_eq!(
            kinds,
            ["fault", "said", "heard", "said", "heard", "said", "settled"]
        );
        assert_eq!(h.settled.len(), 1);
    }

    #[test]
    fn after_max_retries_the_person_is_asked_to_finish_without_a_question() {
        // The person says yes to every "try again?": three retries, then no more questions.
        let mut h = FaultHandler::new(
            ScriptedAnswers::new(["yes"; 8]),
            FaultPhrases::default(),
            AnswerWords::default(),
        )
        .expect("valid");
        let mut outcomes = Vec::new();
        for k in 0..5u64 {
            let at = Time::from_secs_f64(k as f64);
            h.report(fault(FaultKind::Missed), at).expect("idle");
            let r = (1..=10)
                .find_map(|i| h.poll(at + Duration::from_millis(i)).expect("open"))
                .expect("ends");
            assert!(!h.busy());
            outcomes.push(r);
        }
        use FaultResolution::*;
        assert_eq!(
            outcomes,
            [RobotRetry, RobotRetry, RobotRetry, HumanFinish, HumanFinish]
        );
        assert_eq!(h.retries_of("cup"), 3);
        assert_eq!(h.retries_of("apple"), 0);
        let give_up = "I cannot take the cup, however often I try. Please place the cup in its final position.";
        let said = h.log.said();
        assert_eq!(said.iter().filter(|s| **s == give_up).count(), 2);
        assert_eq!(
            said.iter()
                .filter(|s| s.contains("Can we try again?"))
                .count(),
            3,
            "{said:?}"
        );
        let objects = vec!["cup".to_string()];
        assert_eq!(
            FaultPhrases::default().heard(give_up, &objects),
            Some(FaultLine::PlaceIt("cup".into()))
        );
    }
}

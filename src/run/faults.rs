//! The seed's fault dialogues (3.3) on the twin: the robot asks, the simulated person's policy
//! answers (`fault_answers`), and the resolution says who finishes the behavior.

use std::time::Duration;

use teamtree_hal::Time;
use teamtree_intent::{
    AnswerSource, AnswerWords, EventKind, Fault, FaultHandler, FaultPhrases, FaultResolution,
};

use super::error::RunError;
use super::person::fault_answers_of;
use super::scenario::{Answer, HumanFile};
use super::voice::{Asked, SpokenAnswers, Voice};

/// How long a fault dialogue waits for an answer before it asks again (simulated time).
const ANSWER_TIMEOUT: Duration = Duration::from_secs(10);

/// Waits for an answer from elsewhere than the room (the live view's page): given the
/// question and how long (simulated) one poll may wait, the answer, if one came.
pub type Elsewhere<'a> = dyn FnMut(&str, Duration) -> Option<String> + 'a;

/// What the robot hears: the room first; when answers come from elsewhere and nobody in the
/// room spoke, what comes from there, said into the room as the person (so the robot hears it
/// through its speech device like a spoken answer).
struct Heard<'a, 'b> {
    spoken: SpokenAnswers,
    voice: Voice,
    elsewhere: Option<&'a mut Elsewhere<'b>>,
}

impl AnswerSource for Heard<'_, '_> {
    fn poll(&mut self, question: &str) -> Option<String> {
        if let Some(a) = self.spoken.poll(question) {
            return Some(a);
        }
        let wait = self.elsewhere.as_mut()?;
        let answer = wait(question, ANSWER_TIMEOUT / 4)?;
        self.voice.answer(&answer);
        self.spoken.poll(question)
    }
}

/// How a fault dialogue went.
#[derive(Debug, Clone, PartialEq)]
pub struct Settled {
    pub resolution: FaultResolution,
    /// (speaker, text, what the robot heard if it differs), in order.
    pub turns: Vec<(String, String, Option<String>)>,
}

/// Run the dialogue about `fault` between `robot` and the person `spec` to its end, through
/// the robot's speech device. The dialogue takes no simulated time; a person who says nothing
/// understandable gets one re-ask, then the seed's default (robot_retry). `history` holds the
/// run's faults settled so far (it gains this one): an object retried
/// [`teamtree_intent::MAX_RETRIES`] times is given to the person without a question.
pub fn settle_fault(
    fault: &Fault,
    robot: &str,
    spec: &HumanFile,
    voice: &Voice,
    at: Time,
    history: &mut Vec<(Fault, FaultResolution)>,
    elsewhere: Option<&mut Elsewhere<'_>>,
) -> Result<Settled, RunError> {
    let replies = fault_answers_of(spec, &fault.object)
        .into_iter()
        .map(|a| match a {
            Answer::Yes => "yes".to_string(),
            Answer::No => "no".to_string(),
        });
    voice.ask(Asked::new(
        &format!("fault {robot} {} {}", fault.object, at.0),
        robot,
        &spec.name,
        replies,
    ));
    let dialogue_error = |e: teamtree_intent::IntentError| RunError::Device {
        agent: robot.to_string(),
        reason: format!("fault dialogue: {e}"),
    };
    let heard = Heard {
        spoken: voice.answers(),
        voice: voice.clone(),
        elsewhere,
    };
    let mut h = FaultHandler::new(heard, FaultPhrases::default(), AnswerWords::default())
        .map_err(dialogue_error)?;
    h.answer_timeout = ANSWER_TIMEOUT;
    h.settled = std::mem::take(history);
    let reported = h.report(fault.clone(), at).map_err(dialogue_error);
    if reported.is_err() {
        *history = std::mem::take(&mut h.settled);
    }
    reported?;
    // Each poll hears at most one reply, and a silent person times out (answer_timeout) into
    // a re-ask, then the default; a dialogue has a handful of turns.
    let step = h.answer_timeout / 4;
    let mut resolution = None;
    for k in 1..=64u32 {
        if let Some(r) = h.poll(at + step * k).map_err(dialogue_error)? {
            resolution = Some(r);
            break;
        }
    }
    *history = std::mem::take(&mut h.settled);
    let resolution = resolution.ok_or_else(|| RunError::Device {
        agent: robot.to_string(),
        reason: format!("the fault dialogue about the {} did not end", fault.object),
    })?;
    // The robot's closing lines go through the device too (poll said the questions).
    for e in &h.log.events {
        if let EventKind::Said { text } = &e.kind {
            voice.say_line(text);
        }
    }
    let turns = voice
        .take_said()
        .into_iter()
        .map(|s| {
            let heard = s.heard.filter(|h| !h.eq_ignore_ascii_case(&s.text));
            (s.speaker, s.text, heard)
        })
        .collect();
    Ok(Settled { resolution, turns })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::scenario::Policy;
    use std::collections::BTreeMap;
    use teamtree_intent::FaultKind;

    fn voice() -> Voice {
        let room = teamtree_sim::SpeechRoom::new(
            teamtree_hal::SimClock::new(),
            teamtree_sim::SpeechMode::Text,
            "robot",
        )
        .expect("room");
        Voice::new(room)
    }

    fn said(s: &Settled) -> Vec<(String, String)> {
        s.turns
            .iter()
            .map(|(w, t, _)| (w.clone(), t.clone()))
            .collect()
    }

    fn person(policy: Policy, answers: &[(&str, Vec<Answer>)]) -> HumanFile {
        HumanFile {
            name: "human".into(),
            policy,
            speed: 0.4,
            script: vec![],
            answers: BTreeMap::new(),
            fault_answers: answers
                .iter()
                .map(|(o, a)| (o.to_string(), a.clone()))
                .collect(),
            start_after: 0.0,
            think: 0.5,
            rest: [0.45, 0.0, 0.1],
        }
    }

    fn fault(kind: FaultKind) -> Fault {
        Fault {
            kind,
            object: "cup".into(),
            detail: "test".into(),
        }
    }

    #[test]
    fn a_helpful_person_lets_the_robot_retry_a_miss() {
        let s = settle_fault(
            &fault(FaultKind::Missed),
            "left",
            &person(Policy::Greedy, &[]),
            &voice(),
            Time::ZERO,
            &mut Vec::new(),
            None,
        )
        .expect("settles");
        assert_eq!(s.resolution, FaultResolution::RobotRetry);
        assert_eq!(
            said(&s),
            vec![
                ("left".into(), "I missed the cup. Can we try again?".into()),
                ("human".into(), "yes".into()),
                ("left".into(), "Please place the cup in its original position on the table. I will try picking it up later.".into()),
            ]
        );
    }

    #[test]
    fn unreachable_asks_for_the_object_and_a_stubborn_person_places_it() {
        let helpful = settle_fault(
            &fault(FaultKind::Unreachable),
            "left",
            &person(Policy::Greedy, &[]),
            &voice(),
            Time::ZERO,
            &mut Vec::new(),
            None,
        )
        .expect("settles");
        assert_eq!(helpful.resolution, FaultResolution::RobotFinish);
        assert_eq!(
            said(&helpful)[0].1,
            "Can you please bring me the cup? It is out of my reach."
        );
        let stubborn = settle_fault(
            &fault(FaultKind::Unreachable),
            "left",
            &person(Policy::Stubborn, &[]),
            &voice(),
            Time::ZERO,
            &mut Vec::new(),
            None,
        )
        .expect("settles");
        assert_eq!(stubborn.resolution, FaultResolution::HumanFinish);
        let scripted = settle_fault(
            &fault(FaultKind::Missed),
            "left",
            &person(Policy::Greedy, &[("cup", vec![Answer::No, Answer::No])]),
            &voice(),
            Time::ZERO,
            &mut Vec::new(),
            None,
        )
        .expect("settles");
        assert_eq!(scripted.resolution, FaultResolution::RobotRetry);
        assert_eq!(
            said(&scripted).last().map(|t| t.1.as_str()),
            Some("Okay, I will try the cup again later.")
        );
    }
}

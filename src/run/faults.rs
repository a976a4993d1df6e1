//! The seed's fault dialogues (3.3) on the twin: the robot asks, the simulated person's policy
//! answers (`fault_answers`), and the resolution says who finishes the behavior.

use teamtree_hal::Time;
use teamtree_intent::{
    AnswerWords, EventKind, Fault, FaultHandler, FaultPhrases, FaultResolution, ScriptedAnswers,
};

use super::error::RunError;
use super::person::fault_answers_of;
use super::scenario::{Answer, HumanFile};

/// How a fault dialogue went.
#[derive(Debug, Clone, PartialEq)]
pub struct Settled {
    pub resolution: FaultResolution,
    /// (speaker, text), in order.
    pub turns: Vec<(String, String)>,
}

/// Run the dialogue about `fault` between `robot` and the person `spec` to its end. Speech
/// takes no simulated time here; every turn is returned for the log and the bag.
pub fn settle_fault(
    fault: &Fault,
    robot: &str,
    spec: &HumanFile,
    at: Time,
) -> Result<Settled, RunError> {
    let replies = fault_answers_of(spec, &fault.object)
        .into_iter()
        .map(|a| match a {
            Answer::Yes => "yes",
            Answer::No => "no",
        });
    let dialogue_error = |e: teamtree_intent::IntentError| RunError::Device {
        agent: robot.to_string(),
        reason: format!("fault dialogue: {e}"),
    };
    let mut h = FaultHandler::new(
        ScriptedAnswers::new(replies),
        FaultPhrases::default(),
        AnswerWords::default(),
    )
    .map_err(dialogue_error)?;
    h.report(fault.clone(), at).map_err(dialogue_error)?;
    // Each poll hears at most one reply; a dialogue has at most a handful of turns. The
    // scripted person never stays silent, so running out means the dialogue is broken.
    let mut resolution = None;
    for k in 1..=32 {
        if let Some(r) = h
            .poll(at + std::time::Duration::from_millis(k))
            .map_err(dialogue_error)?
        {
            resolution = Some(r);
            break;
        }
    }
    let resolution = resolution.ok_or_else(|| RunError::Device {
        agent: robot.to_string(),
        reason: format!("the fault dialogue about the {} did not end", fault.object),
    })?;
    let turns = h
        .log
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Said { text } => Some((robot.to_string(), text.clone())),
            EventKind::Heard { text, .. } => Some((spec.name.clone(), text.clone())),
            _ => None,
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
            Time::ZERO,
        )
        .expect("settles");
        assert_eq!(s.resolution, FaultResolution::RobotRetry);
        assert_eq!(
            s.turns,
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
            Time::ZERO,
        )
        .expect("settles");
        assert_eq!(helpful.resolution, FaultResolution::RobotFinish);
        assert_eq!(
            helpful.turns[0].1,
            "Can you please bring me the cup? It is out of my reach."
        );
        let stubborn = settle_fault(
            &fault(FaultKind::Unreachable),
            "left",
            &person(Policy::Stubborn, &[]),
            Time::ZERO,
        )
        .expect("settles");
        assert_eq!(stubborn.resolution, FaultResolution::HumanFinish);
        let scripted = settle_fault(
            &fault(FaultKind::Missed),
            "left",
            &person(Policy::Greedy, &[("cup", vec![Answer::No, Answer::No])]),
            Time::ZERO,
        )
        .expect("settles");
        assert_eq!(scripted.resolution, FaultResolution::RobotRetry);
        assert_eq!(
            scripted.turns.last().map(|t| t.1.as_str()),
            Some("Okay, I will try the cup again later.")
        );
    }
}

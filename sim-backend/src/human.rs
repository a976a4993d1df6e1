//! A simulated person's hand doing one pick-and-place: reach for the object, take it, carry it
//! to its target, let go, and go back to rest. What to pick next (and what to say in a dialogue)
//! is the person's policy, which lives with the scenario runner.

use crate::twin::{Point, Twin, TwinError};

/// Where a hand is in one pick-and-place.
#[derive(Debug, Clone, PartialEq)]
pub enum HandPhase {
    /// Moving towards the object (following it if it moves).
    Reaching,
    /// Holding the object, moving to its target.
    Carrying,
    /// Let go at the target; going back to rest.
    Returning,
    /// Back at rest after placing the object.
    Done,
    /// Gave up (told to move on, or the object went away): going back to rest.
    Abandoned,
}

/// One pick-and-place by one hand.
#[derive(Debug, Clone, PartialEq)]
pub struct HandTask {
    pub hand: String,
    pub object: String,
    pub target: Point,
    /// Hand speed, m/s.
    pub speed: f64,
    /// Where the hand rests between tasks.
    pub rest: Point,
    phase: HandPhase,
    /// Set once when the object has been let go at its target.
    placed: bool,
}

/// A hand counts as arrived within this distance, metres (the twin snaps a hand onto its
/// target on the step that reaches it).
const ARRIVED: f64 = 1e-9;

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl HandTask {
    /// Start reaching for `object` (the hand heads for where it is now).
    pub fn start(
        twin: &dyn Twin,
        hand: &str,
        object: &str,
        target: Point,
        speed: f64,
        rest: Point,
    ) -> Result<HandTask, TwinError> {
        let at = twin.object(object)?;
        twin.set_hand_target(hand, at, speed)?;
        Ok(HandTask {
            hand: hand.to_string(),
            object: object.to_string(),
            target,
            speed,
            rest,
            phase: HandPhase::Reaching,
            placed: false,
        })
    }

    pub fn phase(&self) -> &HandPhase {
        &self.phase
    }

    /// The object was let go at its target.
    pub fn placed(&self) -> bool {
        self.placed
    }

    /// Where the hand is heading now: the object while reaching, the target while carrying.
    pub fn heading(&self, twin: &dyn Twin) -> Result<Point, TwinError> {
        Ok(twin.hand(&self.hand)?.target)
    }

    /// Drop the task: let go of the object where the hand is and go back to rest.
    pub fn abandon(&mut self, twin: &dyn Twin) -> Result<(), TwinError> {
        if matches!(self.phase, HandPhase::Reaching | HandPhase::Carrying) {
            twin.detach(&self.hand)?;
            twin.set_hand_target(&self.hand, self.rest, self.speed)?;
            self.phase = HandPhase::Abandoned;
        }
        Ok(())
    }

    /// Stop the hand where it is (a person who is spoken to stops to answer).
    pub fn pause(&mut self, twin: &dyn Twin) -> Result<(), TwinError> {
        let h = twin.hand(&self.hand)?;
        twin.set_hand_target(&self.hand, h.position, self.speed)
    }

    /// Go on after [`HandTask::pause`]: towards what the phase is heading for.
    pub fn resume(&mut self, twin: &dyn Twin) -> Result<(), TwinError> {
        let to = match self.phase {
            HandPhase::Reaching => twin.object(&self.object)?,
            HandPhase::Carrying => self.target,
            HandPhase::Returning | HandPhase::Abandoned => self.rest,
            HandPhase::Done => return Ok(()),
        };
        twin.set_hand_target(&self.hand, to, self.speed)
    }

    /// Advance the task after the twin stepped; returns the phase.
    pub fn update(&mut self, twin: &dyn Twin) -> Result<&HandPhase, TwinError> {
        let h = twin.hand(&self.hand)?;
        match self.phase {
            HandPhase::Reaching => {
                let obj = twin.object(&self.object)?;
                if dist(h.position, obj) <= ARRIVED {
                    twin.attach(&self.hand, &self.object)?;
                    twin.set_hand_target(&self.hand, self.target, self.speed)?;
                    self.phase = HandPhase::Carrying;
                } else if dist(h.target, obj) > ARRIVED {
                    // The object moved: follow it.
                    twin.set_hand_target(&self.hand, obj, self.speed)?;
                }
            }
            HandPhase::Carrying => {
                if dist(h.position, self.target) <= ARRIVED {
                    twin.detach(&self.hand)?;
                    twin.set_hand_target(&self.hand, self.rest, self.speed)?;
                    self.placed = true;
                    self.phase = HandPhase::Returning;
                }
            }
            HandPhase::Returning => {
                if dist(h.position, self.rest) <= ARRIVED {
                    self.phase = HandPhase::Done;
                }
            }
            HandPhase::Done | HandPhase::Abandoned => {}
        }
        Ok(&self.phase)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{KinematicTwin, ObjectSpec, TwinConfig};
    use std::time::Duration;

    #[test]
    fn the_hand_places_the_object_at_its_target_and_returns() {
        let twin = KinematicTwin::baxter(TwinConfig {
            objects: vec![ObjectSpec {
                name: "cup".into(),
                position: [0.0, 0.3, 0.04],
            }],
            ..TwinConfig::default()
        })
        .expect("twin");
        let rest = [0.45, 0.0, 0.10];
        twin.add_hand("human1", rest).expect("hand");
        let mut task =
            HandTask::start(&twin, "human1", "cup", [-0.1, 0.15, 0.04], 0.5, rest).expect("start");
        let mut phases = vec![task.phase().clone()];
        for _ in 0..400 {
            twin.step(Duration::from_millis(10)).expect("step");
            let p = task.update(&twin).expect("update").clone();
            if phases.last() != Some(&p) {
                phases.push(p);
            }
        }
        assert_eq!(
            phases,
            vec![
                HandPhase::Reaching,
                HandPhase::Carrying,
                HandPhase::Returning,
                HandPhase::Done
            ]
        );
        assert!(task.placed());
        let cup = twin.object("cup").expect("cup");
        assert!(dist(cup, [-0.1, 0.15, 0.04]) < 1e-9, "{cup:?}");
        assert_eq!(twin.hand("human1").expect("hand").carrying, None);
    }

    #[test]
    fn abandoning_leaves_the_object_and_goes_to_rest() {
        let twin = KinematicTwin::baxter(TwinConfig {
            objects: vec![ObjectSpec {
                name: "cup".into(),
                position: [0.0, 0.3, 0.04],
            }],
            ..TwinConfig::default()
        })
        .expect("twin");
        let rest = [0.45, 0.3, 0.04];
        twin.add_hand("human1", rest).expect("hand");
        let mut task =
            HandTask::start(&twin, "human1", "cup", [-0.1, 0.15, 0.04], 0.5, rest).expect("start");
        twin.step(Duration::from_millis(200)).expect("step");
        task.update(&twin).expect("update");
        task.abandon(&twin).expect("abandon");
        twin.step(Duration::from_secs(2)).expect("step");
        task.update(&twin).expect("update");
        assert_eq!(task.phase(), &HandPhase::Abandoned);
        assert!(!task.placed());
        assert_eq!(twin.object("cup").expect("cup"), [0.0, 0.3, 0.04]);
        assert_eq!(twin.hand("human1").expect("hand").position, rest);
    }
}

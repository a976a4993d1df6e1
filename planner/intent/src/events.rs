//! The record of every dialogue turn, collision and fault, for the runner to log and record.

use serde::Serialize;
use teamtree_hal::Time;

use crate::{Answer, CollisionOutcome, Fault, FaultResolution};

/// Who a dialogue is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Party {
    Robot,
    Human,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum EventKind {
    /// A robot and a person on the same object (`robot_object == human_object`) or on two
    /// children of one OR.
    Collision {
        robot: String,
        human: String,
        robot_object: String,
        human_object: String,
        or_alternatives: bool,
    },
    /// The robot said this.
    Said {
        text: String,
    },
    /// The person replied this, understood as `answer`.
    Heard {
        text: String,
        answer: Answer,
    },
    /// No understood answer after the re-ask: the safe default was taken.
    DefaultTaken,
    CollisionSettled {
        outcome: CollisionOutcome,
    },
    FaultDetected {
        fault: Fault,
    },
    FaultSettled {
        object: String,
        resolution: FaultResolution,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    pub at: Time,
    pub kind: EventKind,
}

/// An append-only list of events.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct EventLog {
    pub events: Vec<Event>,
}

impl EventLog {
    pub fn push(&mut self, at: Time, kind: EventKind) {
        self.events.push(Event { at, kind });
    }

    /// Everything the robot said, in order.
    pub fn said(&self) -> Vec<&str> {
        self.events
            .iter()
            .filter_map(|e| match &e.kind {
                EventKind::Said { text } => Some(text.as_str()),
                _ => None,
            })
            .collect()
    }

    /// Remove and return the events recorded so far.
    pub fn drain(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }
}

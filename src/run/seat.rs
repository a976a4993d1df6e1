//! A member of a run: its agent, its link and what it executes with, through the runtime's
//! one member loop ([`teamtree_runtime::Member`]'s phases).

use teamtree_executor::ArmExecutor;
use teamtree_hal::{HalError, Time};
use teamtree_intent::Fault;
use teamtree_runtime::{
    AgentId, ExecEnd, Executor, InProcTransport, Member, StartRefused, Started, Watched,
};
use teamtree_tree::{Behavior, NodeId};

use super::error::RunError;
use super::person::Person;

/// What a run's member executes with: a robot's arm (the HAL executor), or, for a person,
/// nothing (they are watched; the simulated person moves their own hand).
pub enum Body {
    Arm(Box<ArmExecutor>),
    Person(Box<Person>),
}

impl Executor for Body {
    type Fault = Fault;

    fn cannot(&self, behavior: &Behavior) -> Option<String> {
        match self {
            Body::Arm(a) => a.cannot(behavior),
            Body::Person(_) => None,
        }
    }
    fn start(
        &mut self,
        node: NodeId,
        behavior: &Behavior,
        now: Time,
    ) -> Result<Started, StartRefused<Fault>> {
        match self {
            Body::Arm(a) => a.start(node, behavior, now),
            Body::Person(_) => Watched.start(node, behavior, now).map_err(|r| match r {
                StartRefused::Other(why) | StartRefused::Fault(why) => StartRefused::Other(why),
            }),
        }
    }
    fn poll(&mut self, now: Time) -> Result<Option<ExecEnd<Fault>>, HalError> {
        match self {
            Body::Arm(a) => a.poll(now),
            Body::Person(_) => Ok(None),
        }
    }
    fn abort(&mut self, now: Time) -> Result<Option<NodeId>, HalError> {
        match self {
            Body::Arm(a) => a.abort(now),
            Body::Person(_) => Ok(None),
        }
    }
    fn release(&mut self, node: NodeId, now: Time) -> Result<(), HalError> {
        match self {
            Body::Arm(a) => a.release(node, now),
            Body::Person(_) => Ok(()),
        }
    }
    fn pause(&mut self, now: Time) -> Result<(), HalError> {
        match self {
            Body::Arm(a) => a.pause(now),
            Body::Person(_) => Ok(()),
        }
    }
    fn resume(&mut self, now: Time) -> Result<(), HalError> {
        match self {
            Body::Arm(a) => a.resume(now),
            Body::Person(_) => Ok(()),
        }
    }
    fn busy(&self) -> Option<NodeId> {
        match self {
            Body::Arm(a) => a.busy(),
            Body::Person(p) => p.busy(),
        }
    }
    fn detail(&self) -> Option<String> {
        match self {
            Body::Arm(a) => a.detail(),
            Body::Person(_) => None,
        }
    }
}

/// One member of the run, and what the run keeps about it.
pub struct Seat {
    pub member: Member<InProcTransport, Body>,
    pub alive: bool,
    /// Index into the run's executions of what this member is on.
    pub current: Option<usize>,
}

impl Seat {
    pub fn new(member: Member<InProcTransport, Body>) -> Seat {
        Seat {
            member,
            alive: true,
            current: None,
        }
    }

    pub fn id(&self) -> &AgentId {
        self.member.agent.id()
    }

    pub fn arm(&self) -> Option<&ArmExecutor> {
        match &self.member.executor {
            Body::Arm(a) => Some(a),
            Body::Person(_) => None,
        }
    }

    pub fn person(&self) -> Option<&Person> {
        match &self.member.executor {
            Body::Person(p) => Some(p),
            Body::Arm(_) => None,
        }
    }

    pub fn person_mut(&mut self) -> Option<&mut Person> {
        match &mut self.member.executor {
            Body::Person(p) => Some(p),
            Body::Arm(_) => None,
        }
    }

    /// Whether the member's hands are free: no behavior in hand, no errand waiting.
    pub fn settled(&self) -> bool {
        match &self.member.executor {
            Body::Person(p) => p.busy().is_none() && !p.has_errands(),
            Body::Arm(a) => a.busy().is_none(),
        }
    }
}

/// A runtime error of a member, as the run reports it.
pub fn member_error(e: teamtree_runtime::RuntimeError) -> RunError {
    match e {
        teamtree_runtime::RuntimeError::Device { agent, source } => RunError::Device {
            agent,
            reason: source.to_string(),
        },
        other => RunError::Network(other.to_string()),
    }
}

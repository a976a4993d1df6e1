use teamtree_hal::Time;
use teamtree_tree::NodeId;

use crate::AgentId;

/// A robot and a human on one behavior, or on two alternatives of one OR.
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    pub at: Time,
    pub robot: AgentId,
    /// What the robot is working on.
    pub robot_node: NodeId,
    pub human: AgentId,
    /// What the intent system says the human started (the same node, or another OR child).
    pub human_node: NodeId,
    /// Which meeting of this robot with this person on these nodes (numbered by the robot):
    /// an overlap that ends and begins again (a retry, the person back after moving on) is a
    /// new episode and gets its own dialogue.
    pub episode: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CollisionResolution {
    /// "Yes": the robot goes on; the human's model moves on to something else.
    RobotContinues,
    /// "No": the robot stops, goes back to active and takes the next eligible node.
    HumanContinues,
    /// The dialogue has not finished; ask again next tick. The robot holds still meanwhile.
    Pending,
}

/// Where a human's claim meets a robot's work. The runtime never overrides a human silently: it
/// asks this hook (the dialogue system on the robot, a policy in simulation).
pub trait CollisionHook {
    fn on_collision(&mut self, collision: &Collision) -> CollisionResolution;
}

/// The seed's "safe default": the robot yields to the person.
pub struct RobotYields;

impl CollisionHook for RobotYields {
    fn on_collision(&mut self, _: &Collision) -> CollisionResolution {
        CollisionResolution::HumanContinues
    }
}

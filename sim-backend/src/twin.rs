//! The twin's interface: everything a scenario runner needs from a simulated workcell, behind
//! the HAL traits. [`crate::KinematicTwin`] implements it without physics; the MuJoCo twin
//! (crate `teamtree-mujoco`) implements it with physics and rendering.
//!
//! Frames: object poses and hand positions are in the **table frame** (x forward, y left, z up,
//! metres, origin on the table top), whose axes are parallel to the robot base frame and whose
//! origin sits at [`Twin::table_origin`] in the base frame.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{Arm, Camera, Gripper, HalError, SimClock};

pub use teamtree_hal::{Point, Side};

/// Errors of the twin (the crate's one error type).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TwinError {
    #[error("unknown object '{object}' in the twin")]
    UnknownObject { object: String },
    #[error("unknown hand '{hand}' in the twin")]
    UnknownHand { hand: String },
    #[error("object '{name}' is declared twice")]
    DuplicateObject { name: String },
    #[error("hand '{hand}' cannot take '{object}': {reason}")]
    CannotAttach {
        hand: String,
        object: String,
        reason: String,
    },
    #[error("{what} holds a non-finite or out-of-range value: {value}")]
    BadValue { what: String, value: String },
    #[error("device error: {0}")]
    Hal(#[from] HalError),
}

/// A simulated person's hand as the twin sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct HandState {
    pub position: Point,
    /// Where the hand is heading (equal to `position` when at rest).
    pub target: Point,
    /// Speed towards the target, m/s.
    pub speed: f64,
    /// The object the hand carries, if any.
    pub carrying: Option<String>,
}

/// A simulated workcell: Baxter's two arms and grippers, a table with objects, optional
/// cameras, and simulated people's hands, all on one simulated clock that only [`Twin::step`]
/// moves.
pub trait Twin: Send + Sync {
    /// The clock every device of the twin runs on.
    fn clock(&self) -> SimClock;
    /// The table frame's origin in the robot base frame (axes parallel).
    fn table_origin(&self) -> Point;
    fn arm(&self, side: Side) -> Arc<dyn Arm>;
    fn gripper(&self, side: Side) -> Arc<dyn Gripper>;
    /// A named camera, where the twin renders one (`None` on a kinematic twin).
    fn camera(&self, name: &str) -> Option<Arc<dyn Camera>>;
    /// Every object's position now, by name.
    fn objects(&self) -> BTreeMap<String, Point>;
    fn object(&self, name: &str) -> Result<Point, TwinError> {
        self.objects()
            .remove(name)
            .ok_or_else(|| TwinError::UnknownObject {
                object: name.to_string(),
            })
    }
    /// Add a simulated person's hand at `at`.
    fn add_hand(&self, hand: &str, at: Point) -> Result<(), TwinError>;
    /// Send the hand towards `target` in a straight line at `speed` m/s.
    fn set_hand_target(&self, hand: &str, target: Point, speed: f64) -> Result<(), TwinError>;
    fn hand(&self, hand: &str) -> Result<HandState, TwinError>;
    /// The hand takes `object`, which then moves with it. Refused when the object is more than
    /// a few centimetres away, or held by a gripper or another hand.
    fn attach(&self, hand: &str, object: &str) -> Result<(), TwinError>;
    /// The hand lets go of what it carries, which stays where it is; returns its name.
    fn detach(&self, hand: &str) -> Result<Option<String>, TwinError>;
    /// Advance the simulation (clock, hands, carried objects) by `dt`.
    fn step(&self, dt: Duration) -> Result<(), TwinError>;
}

use serde::{Deserialize, Serialize};

use crate::{HalError, MotionHandle, Time};

/// What a gripper is doing, including the two outcomes of a grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GripperStatus {
    Open,
    Moving,
    /// Closed on an object and holding it.
    Gripping,
    /// Closed all the way without meeting anything: the grasp missed.
    Missed,
    /// Closed and empty after an explicit close with nothing expected (not a fault).
    Closed,
    Error,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GripperState {
    pub stamp: Time,
    /// Finger opening, 0 (closed) to 1 (fully open).
    pub opening: f64,
    /// Measured grip force in newtons, 0 when unknown.
    pub force: f64,
    pub status: GripperStatus,
}

/// A parallel gripper.
pub trait Gripper: Send + Sync {
    fn name(&self) -> &str;
    fn open(&self) -> Result<Box<dyn MotionHandle>, HalError>;
    /// Close with at most `force` newtons; the motion succeeds whether or not something is
    /// held, and [`Gripper::state`] then reports `Gripping` or `Missed`.
    fn grip(&self, force: f64) -> Result<Box<dyn MotionHandle>, HalError>;
    fn state(&self) -> Result<GripperState, HalError>;
}

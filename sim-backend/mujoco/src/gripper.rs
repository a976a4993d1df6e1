//! [`MjGripper`]: two position-servoed fingers. A grip closes them with the given force
//! (the servos' force limit); when they stop, an object whose geom touches both pads is
//! welded to the gripper (`Gripping`), otherwise the grasp `Missed`.

use teamtree_hal::{Clock, Gripper, GripperState, HalError, MotionHandle, SimClock};

use crate::motion::SimMotion;
use crate::world::{lock, Shared};

pub struct MjGripper {
    pub(crate) world: Shared,
    pub(crate) index: usize,
    pub(crate) name: String,
    pub(crate) clock: SimClock,
}

impl MjGripper {
    fn handle(&self, id: u64, what: &str) -> Box<dyn MotionHandle> {
        Box::new(SimMotion {
            world: self.world.clone(),
            clock: self.clock.clone(),
            id,
            what: format!("{what} on gripper '{}'", self.name),
        })
    }

    /// The object held, if any.
    pub fn held(&self) -> Option<String> {
        let w = lock(&self.world);
        w.grippers[self.index]
            .held
            .map(|o| w.objects[o].name.clone())
    }
}

impl Gripper for MjGripper {
    fn name(&self) -> &str {
        &self.name
    }

    fn open(&self) -> Result<Box<dyn MotionHandle>, HalError> {
        let id = lock(&self.world).open(self.index);
        Ok(self.handle(id, "open"))
    }

    fn grip(&self, force: f64) -> Result<Box<dyn MotionHandle>, HalError> {
        if !(force.is_finite() && force > 0.0) {
            return Err(HalError::Device {
                device: self.name.clone(),
                reason: format!("grip force must be positive and finite, got {force}"),
            });
        }
        let id = lock(&self.world).grip(self.index, force);
        Ok(self.handle(id, "grip"))
    }

    fn state(&self) -> Result<GripperState, HalError> {
        let w = lock(&self.world);
        Ok(GripperState {
            stamp: self.clock.now(),
            opening: w.gripper_opening(self.index),
            force: w.gripper_force(self.index),
            status: w.grippers[self.index].status,
        })
    }
}

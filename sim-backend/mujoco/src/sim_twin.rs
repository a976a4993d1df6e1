//! [`teamtree_sim::Twin`] for the MuJoCo twin, so a scenario runner drives the physics twin
//! exactly as it drives the kinematic one. Points cross this interface in the table frame.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{Arm, Camera, Gripper, HalError, SimClock};
use teamtree_sim::{HandState, Point, Side, Twin, TwinError};

use crate::{MujocoError, MujocoTwin};

/// A hand takes an object whose centre is within this distance of the palm, metres.
pub const HAND_REACH: f64 = 0.08;

fn twin_error(e: MujocoError) -> TwinError {
    match e {
        MujocoError::Unknown { kind: "hand", name } => TwinError::UnknownHand { hand: name },
        MujocoError::Unknown {
            kind: "object",
            name,
        } => TwinError::UnknownObject { object: name },
        MujocoError::BadScene { field, reason } => TwinError::BadValue {
            what: field,
            value: reason,
        },
        MujocoError::Hal(h) => TwinError::Hal(h),
        other => TwinError::Hal(HalError::Device {
            device: "mujoco".into(),
            reason: other.to_string(),
        }),
    }
}

impl MujocoTwin {
    fn side_index(&self, side: Side) -> usize {
        self.arm_index(side.as_str())
    }
}

/// # Panics
/// `arm` and `gripper` panic when the twin was built without an arm named for the side
/// ([`MujocoTwin::baxter`] always has "left" and "right").
impl Twin for MujocoTwin {
    fn clock(&self) -> SimClock {
        MujocoTwin::clock(self)
    }

    fn table_origin(&self) -> Point {
        self.scene().table.top_center
    }

    fn arm(&self, side: Side) -> Arc<dyn Arm> {
        self.arm_device(self.side_index(side))
    }

    fn gripper(&self, side: Side) -> Arc<dyn Gripper> {
        self.gripper_device(self.side_index(side))
    }

    fn camera(&self, name: &str) -> Option<Arc<dyn Camera>> {
        MujocoTwin::camera(self, name)
            .ok()
            .map(|c| c as Arc<dyn Camera>)
    }

    /// Objects' reference points ([`crate::ObjectSpec::reference`]; the centre unless the
    /// scene says otherwise) in the table frame.
    fn objects(&self) -> BTreeMap<String, Point> {
        self.object_names()
            .into_iter()
            .filter_map(|n| {
                let p = self.object_point(&n).ok()?;
                Some((n, self.scene().world_to_table(p)))
            })
            .collect()
    }

    fn add_hand(&self, hand: &str, at: Point) -> Result<(), TwinError> {
        MujocoTwin::add_hand(self, hand, self.scene().table_to_world(at)).map_err(twin_error)
    }

    fn set_hand_target(&self, hand: &str, target: Point, speed: f64) -> Result<(), TwinError> {
        MujocoTwin::set_hand_target(self, hand, self.scene().table_to_world(target), speed)
            .map_err(twin_error)
    }

    fn hand(&self, hand: &str) -> Result<HandState, TwinError> {
        let p = self.hand_position(hand).map_err(twin_error)?;
        let (target, speed) = self.hand_target(hand).map_err(twin_error)?;
        Ok(HandState {
            position: self.scene().world_to_table(p),
            target: self.scene().world_to_table(target),
            speed,
            carrying: self.hand_carrying(hand).map_err(twin_error)?,
        })
    }

    /// Refused (`CannotAttach`) beyond [`HAND_REACH`] or when a gripper or hand holds it.
    fn attach(&self, hand: &str, object: &str) -> Result<(), TwinError> {
        self.hand_grab(hand, object, HAND_REACH)
            .map_err(|e| match e {
                MujocoError::BadScene { reason, .. } => TwinError::CannotAttach {
                    hand: hand.into(),
                    object: object.into(),
                    reason,
                },
                other => twin_error(other),
            })
    }

    /// Lets go; in physics the object then falls unless something supports it.
    fn detach(&self, hand: &str) -> Result<Option<String>, TwinError> {
        self.hand_release(hand).map_err(twin_error)
    }

    fn step(&self, dt: Duration) -> Result<(), TwinError> {
        self.advance(dt);
        Ok(())
    }
}

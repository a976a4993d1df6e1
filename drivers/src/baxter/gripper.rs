//! [`BaxterGripper`]: one electric gripper behind [`teamtree_hal::Gripper`]. Commands go out as
//! `baxter_core_msgs/EndEffectorCommand` with JSON args and increasing sequence numbers; a
//! command is done when the gripper's `EndEffectorState.command_sequence` equals its sequence
//! and the gripper is no longer moving. A grip that closes on nothing is reported by the robot
//! as `missed` and by [`Gripper::state`] as [`GripperStatus::Missed`].

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{
    Gripper, GripperState, GripperStatus, HalError, MotionHandle, MotionStatus, Time,
};

use super::msgs::{EndEffectorCommand, EndEffectorState};
use super::robot::{idx, Outgoing, RobotState, Shared};
use super::topics::Side;

/// One Baxter gripper.
pub struct BaxterGripper {
    side: Side,
    name: String,
    shared: Arc<Shared>,
    /// The last sequence number used (0: none yet).
    seq: AtomicU32,
}

/// Map a gripper state to the HAL's status.
pub fn status_of(s: &EndEffectorState) -> GripperStatus {
    let yes = |v: u8| v == EndEffectorState::STATE_TRUE;
    if yes(s.error) {
        GripperStatus::Error
    } else if yes(s.moving) {
        GripperStatus::Moving
    } else if yes(s.missed) {
        GripperStatus::Missed
    } else if yes(s.gripping) {
        GripperStatus::Gripping
    } else if s.position >= 95.0 {
        GripperStatus::Open
    } else {
        GripperStatus::Closed
    }
}

/// A gripper command in flight.
pub struct GripperMotion {
    shared: Arc<Shared>,
    side: Side,
    sequence: u32,
    what: String,
}

impl GripperMotion {
    pub fn sequence(&self) -> u32 {
        self.sequence
    }
}

fn command_status(st: &RobotState, side: Side, sequence: u32) -> MotionStatus {
    match &st.grippers[idx(side)] {
        Some(g) if g.command_sequence == sequence && g.moving != EndEffectorState::STATE_TRUE => {
            if g.error == EndEffectorState::STATE_TRUE {
                MotionStatus::Failed(HalError::Device {
                    device: format!("{}_gripper", side.as_str()),
                    reason: format!("error after '{}' (state {})", g.command, g.state),
                })
            } else {
                MotionStatus::Succeeded
            }
        }
        _ => MotionStatus::Running,
    }
}

impl MotionHandle for GripperMotion {
    fn status(&self) -> MotionStatus {
        command_status(&self.shared.lock(), self.side, self.sequence)
    }
    fn wait(&self, timeout: Duration) -> Result<(), HalError> {
        // Woken by every state update.
        self.shared.wait_for(timeout, |st| {
            command_status(st, self.side, self.sequence).is_finished()
        });
        match self.status() {
            MotionStatus::Succeeded => Ok(()),
            MotionStatus::Failed(e) => Err(e),
            MotionStatus::Cancelled => Err(HalError::Cancelled {
                what: self.what.clone(),
            }),
            MotionStatus::Running => Err(HalError::Timeout {
                what: self.what.clone(),
                after: timeout,
            }),
        }
    }
    fn cancel(&self) -> Result<(), HalError> {
        Err(HalError::Unsupported {
            device: format!("{}_gripper", self.side.as_str()),
            what: "cancelling a gripper command (send another command)".into(),
        })
    }
}

impl BaxterGripper {
    pub(crate) fn new(side: Side, shared: Arc<Shared>) -> BaxterGripper {
        BaxterGripper {
            side,
            name: format!("{}_gripper", side.as_str()),
            shared,
            seq: AtomicU32::new(0),
        }
    }

    /// Send `command` with JSON `args`; the handle completes on the matching sequence number.
    pub fn command(
        &self,
        command: &str,
        args: serde_json::Value,
    ) -> Result<GripperMotion, HalError> {
        let (id, last) = {
            let st = self.shared.lock();
            let g = st.grippers[idx(self.side)]
                .as_ref()
                .ok_or_else(|| HalError::Connection {
                    endpoint: self.name.clone(),
                    reason: format!(
                        "no state on /{} yet (is the gripper attached?)",
                        super::topics::gripper_state(self.side)
                    ),
                })?;
            (g.id, g.command_sequence)
        };
        // Continue after whatever the gripper last handled, so a restarted driver never
        // reuses a sequence number the gripper would report as already done.
        let mut seq = 0;
        let _ = self
            .seq
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |s| {
                seq = s.max(last).wrapping_add(1).max(1);
                Some(seq)
            });
        let msg = EndEffectorCommand {
            id,
            command: command.to_string(),
            args: args.to_string(),
            sender: format!("teamtree_{}", self.side.as_str()),
            sequence: seq,
        };
        self.shared
            .send(Outgoing::Gripper(self.side, msg), &self.name)?;
        Ok(GripperMotion {
            shared: self.shared.clone(),
            side: self.side,
            sequence: seq,
            what: format!("'{command}' on '{}' (sequence {seq})", self.name),
        })
    }
}

impl Gripper for BaxterGripper {
    fn name(&self) -> &str {
        &self.name
    }
    fn open(&self) -> Result<Box<dyn MotionHandle>, HalError> {
        Ok(Box::new(self.command(
            EndEffectorCommand::CMD_GO,
            serde_json::json!({ "position": 100.0 }),
        )?))
    }
    fn grip(&self, force: f64) -> Result<Box<dyn MotionHandle>, HalError> {
        let max = self.shared.cfg.gripper_max_force_n;
        if !(force.is_finite() && force >= 0.0) {
            return Err(HalError::Device {
                device: self.name.clone(),
                reason: format!("grip force {force} N is not a non-negative number"),
            });
        }
        let percent = (force / max * 100.0).clamp(0.0, 100.0);
        Ok(Box::new(self.command(
            EndEffectorCommand::CMD_GRIP,
            serde_json::json!({ "holding_force": percent }),
        )?))
    }
    fn state(&self) -> Result<GripperState, HalError> {
        let st = self.shared.lock();
        let g = st.grippers[idx(self.side)]
            .as_ref()
            .ok_or_else(|| HalError::Connection {
                endpoint: self.name.clone(),
                reason: "no gripper state received".into(),
            })?;
        Ok(GripperState {
            stamp: Time(
                u64::try_from(g.timestamp.sec).unwrap_or(0) * 1_000_000_000
                    + u64::from(g.timestamp.nanosec),
            ),
            opening: f64::from(g.position / 100.0).clamp(0.0, 1.0),
            force: f64::from(g.force) / 100.0 * self.shared.cfg.gripper_max_force_n,
            status: status_of(g),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn states_map_to_hal_statuses() {
        let base = EndEffectorState {
            position: 100.0,
            ..Default::default()
        };
        assert_eq!(status_of(&base), GripperStatus::Open);
        let closed = EndEffectorState {
            position: 0.0,
            ..base.clone()
        };
        assert_eq!(status_of(&closed), GripperStatus::Closed);
        let missed = EndEffectorState {
            missed: 1,
            ..closed.clone()
        };
        assert_eq!(status_of(&missed), GripperStatus::Missed);
        let holding = EndEffectorState {
            gripping: 1,
            position: 30.0,
            ..base.clone()
        };
        assert_eq!(status_of(&holding), GripperStatus::Gripping);
        let moving = EndEffectorState {
            moving: 1,
            ..holding.clone()
        };
        assert_eq!(status_of(&moving), GripperStatus::Moving);
        let error = EndEffectorState { error: 1, ..moving };
        assert_eq!(status_of(&error), GripperStatus::Error);
    }
}

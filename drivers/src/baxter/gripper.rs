//! [`BaxterGripper`]: one electric gripper behind [`teamtree_hal::Gripper`], driven as the
//! Baxter SDK (baxter_interface `gripper.py`) drives it:
//!
//! - commands go out as `baxter_core_msgs/EndEffectorCommand` with JSON args, the sender
//!   `<node>_<command>` and increasing sequence numbers; each is re-sent (every
//!   [`GripperConfig::resend`]) until the gripper's state acknowledges it by the SDK's rule
//!   ([`acknowledges`](super::robot::acknowledges)), and given up after
//!   [`GripperConfig::ack_timeout`];
//! - a command is done only after it is acknowledged *and* its own test holds: `go` when the
//!   fingers are within the dead zone of the target, or (closing) `gripping` or `missed`;
//!   `calibrate` when calibrated and ready; `reset` when no error and ready; `stop` when not
//!   moving; `configure` on acknowledgement;
//! - the gripper ignores motion commands until calibrated: [`BaxterGripper::prepare`]
//!   calibrates at connect (resetting an error first) and sends `configure` (velocity, moving
//!   and holding force, dead zone); a gripper in error is reset before the next motion;
//! - [`Gripper::grip`] closes as the SDK's `close()` does: `configure` with the holding force,
//!   then `go` to position 0. A grip that closes on nothing is reported by the robot as
//!   `missed` and by [`Gripper::state`] as [`GripperStatus::Missed`].

use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{
    Gripper, GripperState, GripperStatus, HalError, MotionHandle, MotionStatus, Time,
};

use super::msgs::{EndEffectorCommand, EndEffectorState};
use super::robot::{idx, QueuedCommand, RobotState, Shared};
use super::topics::Side;
use crate::DriverError;

/// How the driver runs a gripper (percentages are of the gripper's range, as in the SDK).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperConfig {
    /// The force that 100 % stands for (N); `grip(force)` scales by it.
    pub max_force_n: f64,
    /// Position move velocity (%; SDK default 50).
    pub velocity: f64,
    /// A move stops when this force is exceeded: a grasp (%; SDK default 40).
    pub moving_force: f64,
    /// Force kept after a grasp (%; SDK default 30).
    pub holding_force: f64,
    /// A position move within this of its target succeeded (%; SDK default 5).
    pub dead_zone: f64,
    /// Re-send an unacknowledged command this often (the SDK re-publishes at 100 Hz).
    pub resend: Duration,
    /// Give a command up when it is not acknowledged within this.
    pub ack_timeout: Duration,
}

impl Default for GripperConfig {
    fn default() -> Self {
        GripperConfig {
            max_force_n: 35.0,
            velocity: 50.0,
            moving_force: 40.0,
            holding_force: 30.0,
            dead_zone: 5.0,
            resend: Duration::from_millis(50),
            ack_timeout: Duration::from_secs(3),
        }
    }
}

impl GripperConfig {
    pub(crate) fn check(&self) -> Result<(), DriverError> {
        let pct = [
            ("velocity", self.velocity),
            ("moving_force", self.moving_force),
            ("holding_force", self.holding_force),
            ("dead_zone", self.dead_zone),
        ];
        if let Some((name, v)) = pct.iter().find(|(_, v)| !(0.0..=100.0).contains(v)) {
            return Err(DriverError::Config {
                what: format!("gripper {name} {v} is not a percentage (0..=100)"),
            });
        }
        if !(self.max_force_n.is_finite() && self.max_force_n > 0.0) || self.resend.is_zero() {
            return Err(DriverError::Config {
                what: format!(
                    "gripper max force {} N and resend period {:?} must be positive",
                    self.max_force_n, self.resend
                ),
            });
        }
        Ok(())
    }

    fn parameters(&self, holding_force: f64) -> serde_json::Value {
        serde_json::json!({
            "velocity": self.velocity,
            "moving_force": self.moving_force,
            "holding_force": holding_force,
            "dead_zone": self.dead_zone,
        })
    }
}

/// One Baxter gripper (a handle: clones drive the same gripper, sequence numbers and
/// configuration are kept in the robot's shared state).
#[derive(Clone)]
pub struct BaxterGripper {
    side: Side,
    name: String,
    shared: Arc<Shared>,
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

/// When a command counts as done, after its acknowledgement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DoneWhen {
    Acknowledged,
    /// `go`: within `dead_zone` of `position`, or (a close) gripping or missed; not moving.
    Position {
        position: f64,
        dead_zone: f64,
    },
    Calibrated,
    Reset,
    Stopped,
}

impl DoneWhen {
    fn holds(&self, g: &EndEffectorState) -> bool {
        let yes = |v: u8| v == EndEffectorState::STATE_TRUE;
        match *self {
            DoneWhen::Acknowledged => true,
            DoneWhen::Position {
                position,
                dead_zone,
            } => {
                let closing = position <= dead_zone;
                !yes(g.moving)
                    && ((f64::from(g.position) - position).abs() < dead_zone
                        || yes(g.gripping)
                        || (closing && yes(g.missed)))
            }
            DoneWhen::Calibrated => yes(g.calibrated) && yes(g.ready),
            DoneWhen::Reset => !yes(g.error) && yes(g.ready),
            DoneWhen::Stopped => !yes(g.moving),
        }
    }
}

/// A gripper command in flight.
pub struct GripperMotion {
    shared: Arc<Shared>,
    side: Side,
    sequence: u32,
    done: DoneWhen,
    what: String,
    /// Cancelling sends `stop` through this gripper.
    stopper: Option<BaxterGripper>,
}

impl GripperMotion {
    pub fn sequence(&self) -> u32 {
        self.sequence
    }
}

fn command_status(st: &RobotState, side: Side, sequence: u32, done: DoneWhen) -> MotionStatus {
    let i = idx(side);
    let device = format!("{}_gripper", side.as_str());
    if let Some((_, why)) = st.gripper_unacked[i].iter().find(|(s, _)| *s == sequence) {
        return MotionStatus::Failed(HalError::Timeout {
            what: format!("{device}: {why}"),
            after: Duration::ZERO,
        });
    }
    if st.gripper_acked[i] < sequence {
        return MotionStatus::Running;
    }
    match &st.grippers[i] {
        Some(g) if g.error == EndEffectorState::STATE_TRUE => {
            MotionStatus::Failed(HalError::Device {
                device,
                reason: format!("error after '{}' (state {})", g.command, g.state),
            })
        }
        Some(g) if done.holds(g) => MotionStatus::Succeeded,
        _ => MotionStatus::Running,
    }
}

impl MotionHandle for GripperMotion {
    fn status(&self) -> MotionStatus {
        command_status(&self.shared.lock(), self.side, self.sequence, self.done)
    }
    fn wait(&self, timeout: Duration) -> Result<(), HalError> {
        // Woken by every state update and acknowledgement.
        self.shared.wait_for(timeout, |st| {
            command_status(st, self.side, self.sequence, self.done).is_finished()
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
    /// Send `stop`: the fingers halt where they are and hold.
    fn cancel(&self) -> Result<(), HalError> {
        match &self.stopper {
            Some(g) => g.stop().map(|_| ()),
            None => Err(HalError::Unsupported {
                device: format!("{}_gripper", self.side.as_str()),
                what: "cancelling this command".into(),
            }),
        }
    }
}

impl BaxterGripper {
    pub(crate) fn new(side: Side, shared: Arc<Shared>) -> BaxterGripper {
        BaxterGripper {
            side,
            name: format!("{}_gripper", side.as_str()),
            shared,
        }
    }

    fn cfg(&self) -> &GripperConfig {
        &self.shared.cfg.gripper
    }

    /// The latest state, or a connection error naming the topic.
    fn latest(&self) -> Result<EndEffectorState, HalError> {
        self.shared.lock().grippers[idx(self.side)]
            .clone()
            .ok_or_else(|| HalError::Connection {
                endpoint: self.name.clone(),
                reason: format!(
                    "no state on /{} yet (is the gripper attached?)",
                    super::topics::gripper_state(self.side)
                ),
            })
    }

    /// Queue `command` with JSON `args`; the handle completes when the gripper acknowledges it
    /// and `done` holds.
    pub fn command(
        &self,
        command: &str,
        args: serde_json::Value,
        done: DoneWhen,
    ) -> Result<GripperMotion, HalError> {
        let state = self.latest()?;
        let i = idx(self.side);
        let mut st = self.shared.lock();
        if let Some(e) = &st.io_error {
            return Err(HalError::Connection {
                endpoint: self.name.clone(),
                reason: e.clone(),
            });
        }
        // Continue after whatever the gripper last handled, so a restarted driver never
        // reuses a sequence number the gripper would report as already done. The SDK wraps
        // at 0x7FFFFFFF and never uses 0.
        let seq = (st.gripper_seq[i].max(state.command_sequence) % 0x7FFF_FFFF) + 1;
        st.gripper_seq[i] = seq;
        let msg = EndEffectorCommand {
            id: state.id,
            command: command.to_string(),
            args: if args.is_null() {
                String::new()
            } else {
                args.to_string()
            },
            sender: format!("/{}_{command}", self.shared.cfg.node_name),
            sequence: seq,
        };
        st.gripper_queue[i].push_back(QueuedCommand {
            msg,
            first_sent: None,
            last_sent: None,
            sends: 0,
        });
        drop(st);
        Ok(GripperMotion {
            shared: self.shared.clone(),
            side: self.side,
            sequence: seq,
            done,
            what: format!("'{command}' on '{}' (sequence {seq})", self.name),
            stopper: None,
        })
    }

    /// Calibrate (resetting an error first) unless calibrated, then `configure` the default
    /// parameters; blocks until done or `timeout`. Run at connect: the gripper ignores motion
    /// commands until calibrated.
    pub fn prepare(&self, timeout: Duration) -> Result<(), HalError> {
        let deadline = std::time::Instant::now() + timeout;
        let left = || deadline.saturating_duration_since(std::time::Instant::now());
        if !self
            .shared
            .wait_for(timeout, |st| st.grippers[idx(self.side)].is_some())
        {
            return Err(self.latest().err().unwrap_or(HalError::Timeout {
                what: format!("{} state", self.name),
                after: timeout,
            }));
        }
        let s = self.latest()?;
        if s.error == EndEffectorState::STATE_TRUE {
            self.reset()?.wait(left())?;
        }
        if self.latest()?.calibrated != EndEffectorState::STATE_TRUE {
            self.calibrate()?.wait(left())?;
        }
        self.configure(self.cfg().holding_force)?.wait(left())
    }

    pub fn calibrate(&self) -> Result<GripperMotion, HalError> {
        self.command(
            EndEffectorCommand::CMD_CALIBRATE,
            serde_json::Value::Null,
            DoneWhen::Calibrated,
        )
    }

    /// Clear an error (`reset`): done when no error and ready.
    pub fn reset(&self) -> Result<GripperMotion, HalError> {
        self.command(
            EndEffectorCommand::CMD_RESET,
            serde_json::Value::Null,
            DoneWhen::Reset,
        )
    }

    /// Halt the fingers where they are (`stop`): done when not moving.
    pub fn stop(&self) -> Result<GripperMotion, HalError> {
        self.command(
            EndEffectorCommand::CMD_STOP,
            serde_json::Value::Null,
            DoneWhen::Stopped,
        )
    }

    /// `configure` the SDK's parameters with this holding force (%).
    pub fn configure(&self, holding_force: f64) -> Result<GripperMotion, HalError> {
        let m = self.command(
            EndEffectorCommand::CMD_CONFIGURE,
            self.cfg().parameters(holding_force),
            DoneWhen::Acknowledged,
        )?;
        self.shared.lock().gripper_force[idx(self.side)] = Some(holding_force);
        Ok(m)
    }

    /// `go` to `position` (0 closed .. 100 open), as the SDK's `command_position`: refused
    /// until calibrated; a gripper in error is reset first.
    pub fn go(&self, position: f64) -> Result<GripperMotion, HalError> {
        let s = self.latest()?;
        if s.calibrated != EndEffectorState::STATE_TRUE {
            return Err(HalError::Device {
                device: self.name.clone(),
                reason: "not calibrated: it ignores motion commands until calibrated \
                         (BaxterGripper::prepare calibrates it)"
                    .into(),
            });
        }
        if s.error == EndEffectorState::STATE_TRUE {
            self.reset()?;
        }
        let position = position.clamp(0.0, 100.0);
        self.command(
            EndEffectorCommand::CMD_GO,
            serde_json::json!({ "position": position }),
            DoneWhen::Position {
                position,
                dead_zone: self.cfg().dead_zone,
            },
        )
    }

    fn with_stop(&self, mut m: GripperMotion) -> GripperMotion {
        m.stopper = Some(self.clone());
        m
    }
}

impl Gripper for BaxterGripper {
    fn name(&self) -> &str {
        &self.name
    }
    fn open(&self) -> Result<Box<dyn MotionHandle>, HalError> {
        Ok(Box::new(self.with_stop(self.go(100.0)?)))
    }
    /// `configure` the holding force (when it changed), then `go` to 0.
    fn grip(&self, force: f64) -> Result<Box<dyn MotionHandle>, HalError> {
        let max = self.cfg().max_force_n;
        if !(force.is_finite() && force >= 0.0) {
            return Err(HalError::Device {
                device: self.name.clone(),
                reason: format!("grip force {force} N is not a non-negative number"),
            });
        }
        let percent = (force / max * 100.0).clamp(0.0, 100.0);
        let current = self.shared.lock().gripper_force[idx(self.side)];
        if current.is_none_or(|c| (c - percent).abs() > 1e-9) {
            self.configure(percent)?;
        }
        Ok(Box::new(self.with_stop(self.go(0.0)?)))
    }
    fn state(&self) -> Result<GripperState, HalError> {
        let g = self.latest()?;
        Ok(GripperState {
            stamp: Time(
                u64::try_from(g.timestamp.sec).unwrap_or(0) * 1_000_000_000
                    + u64::from(g.timestamp.nanosec),
            ),
            opening: f64::from(g.position / 100.0).clamp(0.0, 1.0),
            force: f64::from(g.force) / 100.0 * self.cfg().max_force_n,
            status: status_of(&g),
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

    #[test]
    fn done_tests_follow_the_sdk() {
        let go = |p| DoneWhen::Position {
            position: p,
            dead_zone: 5.0,
        };
        let at = |p: f32| EndEffectorState {
            position: p,
            ..Default::default()
        };
        assert!(go(100.0).holds(&at(97.0)), "within the dead zone");
        assert!(!go(100.0).holds(&at(90.0)));
        let moving = EndEffectorState {
            moving: 1,
            ..at(98.0)
        };
        assert!(!go(100.0).holds(&moving), "still moving");
        let gripping = EndEffectorState {
            gripping: 1,
            ..at(30.0)
        };
        assert!(go(0.0).holds(&gripping), "a close ends gripping");
        let missed = EndEffectorState {
            missed: 1,
            ..at(40.0)
        };
        assert!(go(0.0).holds(&missed), "a close ends missed");
        assert!(
            !go(100.0).holds(&missed),
            "a stale miss does not end an open"
        );
        let calibrated = EndEffectorState {
            calibrated: 1,
            ready: 1,
            ..Default::default()
        };
        assert!(DoneWhen::Calibrated.holds(&calibrated));
        assert!(!DoneWhen::Calibrated.holds(&EndEffectorState {
            ready: 0,
            ..calibrated.clone()
        }));
        assert!(!DoneWhen::Reset.holds(&EndEffectorState {
            error: 1,
            ..calibrated.clone()
        }));
        assert!(DoneWhen::Reset.holds(&calibrated));
        assert!(DoneWhen::Stopped.holds(&calibrated));
    }
}

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::{HalError, Time};

/// Limits of one joint, as a URDF gives them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointLimit {
    pub name: String,
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Maximum speed (rad/s or m/s).
    pub velocity: f64,
    /// Maximum effort (Nm or N); 0 when unknown.
    pub effort: f64,
}

impl JointLimit {
    pub fn contains(&self, q: f64, tolerance: f64) -> bool {
        q >= self.lower - tolerance && q <= self.upper + tolerance
    }
}

/// Measured state of a set of joints at one instant, like sensor_msgs/JointState.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    pub stamp: Time,
    pub names: Vec<String>,
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub efforts: Vec<f64>,
}

impl JointState {
    pub fn position(&self, joint: &str) -> Option<f64> {
        self.names
            .iter()
            .position(|n| n == joint)
            .and_then(|i| self.positions.get(i).copied())
    }
}

/// One sample of a timed joint trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Time from the start of the trajectory.
    pub time_from_start: Duration,
    pub positions: Vec<f64>,
    /// Empty when not given.
    pub velocities: Vec<f64>,
    /// Empty when not given.
    pub accelerations: Vec<f64>,
}

/// A timed joint trajectory, like trajectory_msgs/JointTrajectory.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    pub joint_names: Vec<String>,
    pub points: Vec<TrajectoryPoint>,
}

impl JointTrajectory {
    pub fn duration(&self) -> Duration {
        self.points
            .last()
            .map(|p| p.time_from_start)
            .unwrap_or_default()
    }

    /// Structural checks every consumer needs: joints named, every point the right width,
    /// times strictly increasing.
    pub fn validate(&self, device: &str) -> Result<(), HalError> {
        let bad = |reason: String| HalError::InvalidTrajectory {
            device: device.to_string(),
            reason,
        };
        if self.joint_names.is_empty() {
            return Err(bad("no joint names".into()));
        }
        if self.points.is_empty() {
            return Err(bad("no points".into()));
        }
        let n = self.joint_names.len();
        let mut last: Option<Duration> = None;
        for (i, p) in self.points.iter().enumerate() {
            if p.positions.len() != n {
                return Err(bad(format!(
                    "point {i} has {} positions for {n} joints",
                    p.positions.len()
                )));
            }
            if !p.velocities.is_empty() && p.velocities.len() != n {
                return Err(bad(format!(
                    "point {i} has {} velocities for {n} joints",
                    p.velocities.len()
                )));
            }
            if p.positions
                .iter()
                .chain(&p.velocities)
                .any(|v| !v.is_finite())
            {
                return Err(bad(format!("point {i} holds a non-finite value")));
            }
            if let Some(prev) = last {
                if p.time_from_start <= prev {
                    return Err(bad(format!(
                        "point {i} time {:?} is not after {:?}",
                        p.time_from_start, prev
                    )));
                }
            }
            last = Some(p.time_from_start);
        }
        Ok(())
    }
}

/// Where a motion (arm trajectory or gripper command) stands.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionStatus {
    Running,
    Succeeded,
    Cancelled,
    Failed(HalError),
}

impl MotionStatus {
    pub fn is_finished(&self) -> bool {
        !matches!(self, MotionStatus::Running)
    }
}

/// A handle on a command in progress. Dropping it does not cancel the motion.
pub trait MotionHandle: Send + Sync {
    fn status(&self) -> MotionStatus;
    /// Block until the motion finishes or `timeout` (of the device's clock) passes.
    /// `Ok(())` on success; `Err(Cancelled | Timeout | ...)` otherwise.
    fn wait(&self, timeout: Duration) -> Result<(), HalError>;
    /// Ask the device to stop this motion; the status becomes `Cancelled`.
    fn cancel(&self) -> Result<(), HalError>;
}

/// One robot arm (a chain of joints).
pub trait Arm: Send + Sync {
    /// A stable name, e.g. "left" or "right".
    fn name(&self) -> &str;
    fn joint_names(&self) -> Vec<String>;
    fn limits(&self) -> Vec<JointLimit>;
    fn joint_state(&self) -> Result<JointState, HalError>;
    /// Start following `trajectory`; returns at once with a handle.
    fn send_trajectory(
        &self,
        trajectory: JointTrajectory,
    ) -> Result<Box<dyn MotionHandle>, HalError>;
    /// Stop all motion and hold position.
    fn stop(&self) -> Result<(), HalError>;
}

//! Moving one arm for a calibration: to a configuration (jerk-limited timing), or along a
//! straight line of the tip at a set speed, through the HAL [`Arm`] only.

use std::time::Duration;

use teamtree_hal::{Arm, Clock, JointTrajectory, MotionHandle, TrajectoryPoint};
use teamtree_kinematics::nalgebra::{Isometry3, Rotation3, UnitQuaternion, Vector3};
use teamtree_kinematics::{time_path, ArmKinematics, IkOptions, TimingConfig};

use crate::CalibrationError;

/// How far past a joint limit a measured position may read and still be planned from (a
/// physics twin's limits are soft): clamped into the limits.
const START_LIMIT_SLACK: f64 = 0.01;
/// Samples a second of a straight-line motion (Baxter's joint command rate).
const LINE_RATE_HZ: f64 = 100.0;

/// The gripper pointing straight down (its approach axis along the base's -z), turned `yaw`
/// about the vertical.
pub fn pointing_down(yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(
            &Vector3::x_axis(),
            std::f64::consts::PI,
        ))
}

/// One arm, its kinematics and the clock its device keeps.
pub struct ArmMover<'a> {
    pub arm: &'a dyn Arm,
    pub kin: &'a ArmKinematics,
    pub clock: &'a dyn Clock,
    /// Timing of the moves between poses (slow: people may stand by).
    pub timing: TimingConfig,
}

impl<'a> ArmMover<'a> {
    pub fn new(arm: &'a dyn Arm, kin: &'a ArmKinematics, clock: &'a dyn Clock) -> ArmMover<'a> {
        ArmMover {
            arm,
            kin,
            clock,
            timing: TimingConfig {
                velocity_scale: 0.3,
                ..TimingConfig::default()
            },
        }
    }

    /// The measured joint positions in the kinematic chain's order.
    pub fn q(&self) -> Result<Vec<f64>, CalibrationError> {
        let js = self.arm.joint_state()?;
        let limits = self.kin.limits();
        self.kin
            .joint_names()
            .iter()
            .zip(limits)
            .map(|(name, l)| {
                let i = js.names.iter().position(|n| n == name).ok_or_else(|| {
                    CalibrationError::Hal(teamtree_hal::HalError::JointMismatch {
                        device: self.arm.name().to_string(),
                        expected: self.kin.joint_names().to_vec(),
                        got: js.names.clone(),
                    })
                })?;
                let v = js.positions.get(i).copied().unwrap_or(f64::NAN);
                Ok(if l.contains(v, START_LIMIT_SLACK) {
                    v.clamp(l.lower, l.upper)
                } else {
                    v
                })
            })
            .collect()
    }

    /// The tip link's pose in the base now, from the measured joints.
    pub fn tip(&self) -> Result<Isometry3<f64>, CalibrationError> {
        Ok(self.kin.fk(&self.q()?)?)
    }

    /// A configuration that puts the tip at `target`, near `seed`.
    pub fn solve(
        &self,
        target: &Isometry3<f64>,
        seed: &[f64],
        what: &str,
    ) -> Result<Vec<f64>, CalibrationError> {
        let opts = IkOptions {
            tolerance: 1e-4,
            timeout: Duration::from_millis(100),
            ..IkOptions::default()
        };
        self.kin
            .ik(target, seed, &opts)
            .map(|s| s.q)
            .map_err(|e| CalibrationError::Unreachable {
                arm: self.arm.name().to_string(),
                what: what.to_string(),
                reason: format!("{e:?}"),
            })
    }

    /// Move to `goal` and wait until the arm is there.
    pub fn move_to(&self, goal: &[f64]) -> Result<(), CalibrationError> {
        let start = self.q()?;
        let t = time_path(self.kin, &[start, goal.to_vec()], &self.timing)?;
        let wait = t.duration() + Duration::from_secs(10);
        self.arm.send_trajectory(t)?.wait(wait)?;
        Ok(())
    }

    /// Start moving the tip along the straight line from `from` to `to` (same rotation as
    /// `from`) at `speed` m/s, from the configuration `seed` (which puts the tip at `from`);
    /// the handle and the trajectory's tip heights over time are returned for watching it.
    pub fn start_line(
        &self,
        from: &Isometry3<f64>,
        to: &Isometry3<f64>,
        speed: f64,
        seed: &[f64],
        what: &str,
    ) -> Result<(Box<dyn MotionHandle>, JointTrajectory), CalibrationError> {
        let d = to.translation.vector - from.translation.vector;
        let duration = d.norm() / speed.max(1e-3);
        let n = ((duration * LINE_RATE_HZ).ceil() as usize).max(1);
        let mut q = seed.to_vec();
        let mut points = Vec::with_capacity(n + 1);
        let mut prev: Option<Vec<f64>> = None;
        for i in 0..=n {
            let s = i as f64 / n as f64;
            let target =
                Isometry3::from_parts((from.translation.vector + d * s).into(), from.rotation);
            q = self.solve(&target, &q, what)?;
            let dt = duration / n as f64;
            let velocities = match &prev {
                Some(p) if i < n => q.iter().zip(p).map(|(a, b)| (a - b) / dt).collect(),
                _ => vec![0.0; q.len()],
            };
            points.push(TrajectoryPoint {
                time_from_start: Duration::from_secs_f64(s * duration),
                positions: q.clone(),
                velocities,
                accelerations: Vec::new(),
            });
            prev = Some(q.clone());
        }
        let t = JointTrajectory {
            joint_names: self.kin.joint_names().to_vec(),
            points,
        };
        let handle = self.arm.send_trajectory(t.clone())?;
        Ok((handle, t))
    }

    /// Wait `d` on the device's clock.
    pub fn pause(&self, d: Duration) -> Result<(), CalibrationError> {
        self.clock.sleep_until(self.clock.now() + d)?;
        Ok(())
    }
}

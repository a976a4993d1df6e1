use crate::{Arm, HalError, JointLimit, JointState, JointTrajectory, MotionHandle};

/// Wraps any [`Arm`] and refuses trajectories that leave the joint limits or exceed the
/// velocity limits between samples. The check runs before anything reaches the device, so a
/// bad trajectory never moves the robot. The twin and the real robot get the same wrapper.
pub struct SafeArm<A> {
    inner: A,
    limits: Vec<JointLimit>,
    /// Allowed relative overshoot of velocity limits (0.05 = 5 %).
    pub velocity_tolerance: f64,
}

impl<A: Arm> SafeArm<A> {
    pub fn new(inner: A) -> SafeArm<A> {
        let limits = inner.limits();
        SafeArm {
            inner,
            limits,
            velocity_tolerance: 0.05,
        }
    }

    pub fn inner(&self) -> &A {
        &self.inner
    }

    /// The check `send_trajectory` runs, exposed for planners that want to test a plan: joint
    /// names, structure, every sample within the position limits, and the speed between
    /// samples (including from the current position to the first sample) within the limits.
    pub fn check(&self, t: &JointTrajectory) -> Result<(), HalError> {
        t.validate(self.inner.name())?;
        let limits: Vec<&JointLimit> = t
            .joint_names
            .iter()
            .map(|j| self.limits.iter().find(|l| &l.name == j))
            .collect::<Option<_>>()
            .ok_or_else(|| HalError::JointMismatch {
                device: self.inner.name().to_string(),
                expected: self.limits.iter().map(|l| l.name.clone()).collect(),
                got: t.joint_names.clone(),
            })?;
        crate::limits::check_positions(&limits, t.points.iter().map(|p| p.positions.as_slice()))?;
        // From where the arm is now to the first sample.
        let now = self.inner.joint_state()?;
        if let Some(first) = t.points.first() {
            let dt = first.time_from_start.as_secs_f64();
            for (q, l) in first.positions.iter().zip(&limits) {
                let Some(cur) = now.position(&l.name) else {
                    continue;
                };
                let jump = (q - cur).abs();
                let v = if dt > 0.0 {
                    jump / dt
                } else if jump > 1e-3 {
                    f64::INFINITY
                } else {
                    0.0
                };
                if l.velocity > 0.0 && v > l.velocity * (1.0 + self.velocity_tolerance) {
                    return Err(HalError::VelocityExceeded {
                        joint: l.name.clone(),
                        point: 0,
                        velocity: v,
                        limit: l.velocity,
                    });
                }
            }
        }
        for (i, w) in t.points.windows(2).enumerate() {
            let dt = (w[1].time_from_start - w[0].time_from_start).as_secs_f64();
            for ((a, b), l) in w[0].positions.iter().zip(&w[1].positions).zip(&limits) {
                let v = (b - a).abs() / dt;
                if l.velocity > 0.0 && v > l.velocity * (1.0 + self.velocity_tolerance) {
                    return Err(HalError::VelocityExceeded {
                        joint: l.name.clone(),
                        point: i,
                        velocity: v,
                        limit: l.velocity,
                    });
                }
            }
        }
        Ok(())
    }
}

impl<A: Arm> Arm for SafeArm<A> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names()
    }
    fn limits(&self) -> Vec<JointLimit> {
        self.limits.clone()
    }
    fn joint_state(&self) -> Result<JointState, HalError> {
        self.inner.joint_state()
    }
    fn send_trajectory(
        &self,
        trajectory: JointTrajectory,
    ) -> Result<Box<dyn MotionHandle>, HalError> {
        self.check(&trajectory)?;
        self.inner.send_trajectory(trajectory)
    }
    fn stop(&self) -> Result<(), HalError> {
        self.inner.stop()
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;
    use std::time::Duration;

    use super::*;
    use crate::{MotionStatus, TrajectoryPoint};

    /// Records what reaches the device so the tests can tell a refused trajectory never did.
    struct RecordingArm {
        sent: Mutex<usize>,
    }
    struct Done;
    impl MotionHandle for Done {
        fn status(&self) -> MotionStatus {
            MotionStatus::Succeeded
        }
        fn wait(&self, _: Duration) -> Result<(), HalError> {
            Ok(())
        }
        fn cancel(&self) -> Result<(), HalError> {
            Ok(())
        }
    }
    impl Arm for RecordingArm {
        fn name(&self) -> &str {
            "test"
        }
        fn joint_names(&self) -> Vec<String> {
            vec!["a".into(), "b".into()]
        }
        fn limits(&self) -> Vec<JointLimit> {
            vec![
                JointLimit {
                    name: "a".into(),
                    lower: -1.0,
                    upper: 1.0,
                    velocity: 2.0,
                    effort: 0.0,
                },
                JointLimit {
                    name: "b".into(),
                    lower: 0.0,
                    upper: 3.0,
                    velocity: 1.0,
                    effort: 0.0,
                },
            ]
        }
        fn joint_state(&self) -> Result<JointState, HalError> {
            Ok(JointState::default())
        }
        fn send_trajectory(&self, _: JointTrajectory) -> Result<Box<dyn MotionHandle>, HalError> {
            *self.sent.lock().unwrap_or_else(|p| p.into_inner()) += 1;
            Ok(Box::new(Done))
        }
        fn stop(&self) -> Result<(), HalError> {
            Ok(())
        }
    }

    fn traj(points: &[(u64, f64, f64)]) -> JointTrajectory {
        JointTrajectory {
            joint_names: vec!["a".into(), "b".into()],
            points: points
                .iter()
                .map(|&(ms, a, b)| TrajectoryPoint {
                    time_from_start: Duration::from_millis(ms),
                    positions: vec![a, b],
                    velocities: vec![],
                    accelerations: vec![],
                })
                .collect(),
        }
    }

    #[test]
    fn within_limits_reaches_the_device() {
        let arm = SafeArm::new(RecordingArm {
            sent: Mutex::new(0),
        });
        assert!(arm
            .send_trajectory(traj(&[(100, 0.0, 1.0), (1100, 0.5, 1.5)]))
            .is_ok());
        assert_eq!(
            *arm.inner().sent.lock().unwrap_or_else(|p| p.into_inner()),
            1
        );
    }

    #[test]
    fn position_outside_limits_is_refused_and_named() {
        let arm = SafeArm::new(RecordingArm {
            sent: Mutex::new(0),
        });
        let e = arm
            .send_trajectory(traj(&[(100, 0.0, 1.0), (5000, 0.0, 3.5)]))
            .err();
        assert_eq!(
            e,
            Some(HalError::LimitExceeded {
                joint: "b".into(),
                point: 1,
                value: 3.5,
                min: 0.0,
                max: 3.0
            })
        );
        assert_eq!(
            *arm.inner().sent.lock().unwrap_or_else(|p| p.into_inner()),
            0
        );
    }

    #[test]
    fn too_fast_is_refused() {
        let arm = SafeArm::new(RecordingArm {
            sent: Mutex::new(0),
        });
        // joint a moves 0.9 rad in 0.1 s = 9 rad/s against a 2 rad/s limit
        let e = arm
            .send_trajectory(traj(&[(100, 0.0, 1.0), (200, 0.9, 1.0)]))
            .err();
        assert!(
            matches!(e, Some(HalError::VelocityExceeded { ref joint, point: 0, .. }) if joint == "a"),
            "{e:?}"
        );
    }

    #[test]
    fn unknown_joint_is_a_mismatch() {
        let arm = SafeArm::new(RecordingArm {
            sent: Mutex::new(0),
        });
        let mut t = traj(&[(100, 0.0, 1.0)]);
        t.joint_names[1] = "zz".into();
        assert!(matches!(
            arm.send_trajectory(t),
            Err(HalError::JointMismatch { .. })
        ));
    }
}

use std::sync::{Arc, Mutex};
use std::time::Duration;

use teamtree_hal::{
    Arm, Clock, HalError, JointLimit, JointState, JointTrajectory, MotionHandle, MotionStatus, Time,
};

struct Motion {
    id: u64,
    from: Vec<f64>,
    traj: JointTrajectory,
    start: Time,
    /// Set when cancelled or stopped: the positions it froze at.
    frozen: Option<Vec<f64>>,
}

struct Inner {
    positions: Vec<f64>,
    motion: Option<Motion>,
    next_id: u64,
}

/// An arm that moves exactly as commanded, on simulated (or any injected) time.
#[derive(Clone)]
pub struct KinematicArm {
    name: String,
    limits: Vec<JointLimit>,
    clock: Arc<dyn Clock>,
    inner: Arc<Mutex<Inner>>,
}

fn sample(m: &Motion, now: Time) -> (Vec<f64>, bool) {
    if let Some(f) = &m.frozen {
        return (f.clone(), true);
    }
    let t = now.saturating_sub(m.start);
    let pts = &m.traj.points;
    let Some(last) = pts.last() else {
        return (m.from.clone(), true);
    };
    if t >= last.time_from_start {
        return (last.positions.clone(), true);
    }
    // Before the first sample: from the starting position towards it.
    let (mut t0, mut q0) = (Duration::ZERO, &m.from);
    for p in pts {
        if t < p.time_from_start {
            let span = (p.time_from_start - t0).as_secs_f64();
            let s = if span > 0.0 {
                (t - t0).as_secs_f64() / span
            } else {
                1.0
            };
            return (
                q0.iter()
                    .zip(&p.positions)
                    .map(|(a, b)| a + (b - a) * s)
                    .collect(),
                false,
            );
        }
        t0 = p.time_from_start;
        q0 = &p.positions;
    }
    (last.positions.clone(), true)
}

impl KinematicArm {
    /// An arm at `initial` positions (clamped into the limits).
    pub fn new(
        name: &str,
        limits: Vec<JointLimit>,
        initial: &[f64],
        clock: Arc<dyn Clock>,
    ) -> Result<KinematicArm, HalError> {
        if initial.len() != limits.len() {
            return Err(HalError::JointMismatch {
                device: name.to_string(),
                expected: limits.iter().map(|l| l.name.clone()).collect(),
                got: vec![format!("{} initial positions", initial.len())],
            });
        }
        let positions = initial
            .iter()
            .zip(&limits)
            .map(|(q, l)| q.clamp(l.lower, l.upper))
            .collect();
        Ok(KinematicArm {
            name: name.to_string(),
            limits,
            clock,
            inner: Arc::new(Mutex::new(Inner {
                positions,
                motion: None,
                next_id: 1,
            })),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Bring the stored positions up to `now`; returns the motion status for `id`.
    fn settle(&self, id: Option<u64>) -> Option<MotionStatus> {
        let now = self.clock.now();
        let mut g = self.lock();
        let Some(m) = &g.motion else {
            return id.map(|_| MotionStatus::Succeeded);
        };
        let (q, finished) = sample(m, now);
        let cancelled = m.frozen.is_some();
        let mid = m.id;
        g.positions = q;
        if finished && !cancelled {
            g.motion = None;
        }
        id.map(|id| {
            if id != mid {
                // Replaced by a newer trajectory, or already finished.
                MotionStatus::Cancelled
            } else if cancelled {
                MotionStatus::Cancelled
            } else if finished {
                MotionStatus::Succeeded
            } else {
                MotionStatus::Running
            }
        })
    }

    fn freeze(&self, id: Option<u64>) {
        let now = self.clock.now();
        let mut g = self.lock();
        if let Some(m) = &mut g.motion {
            if id.is_none_or(|id| id == m.id) && m.frozen.is_none() {
                let (q, _) = sample(m, now);
                m.frozen = Some(q.clone());
                g.positions = q;
            }
        }
    }
}

struct Handle {
    arm: KinematicArm,
    id: u64,
    end: Time,
    what: String,
}

impl MotionHandle for Handle {
    fn status(&self) -> MotionStatus {
        self.arm
            .settle(Some(self.id))
            .unwrap_or(MotionStatus::Succeeded)
    }
    fn wait(&self, timeout: Duration) -> Result<(), HalError> {
        let deadline = self.arm.clock.now() + timeout;
        self.arm.clock.sleep_until(self.end.min(deadline))?;
        match self.status() {
            MotionStatus::Succeeded => Ok(()),
            MotionStatus::Cancelled => Err(HalError::Cancelled {
                what: self.what.clone(),
            }),
            MotionStatus::Failed(e) => Err(e),
            MotionStatus::Running => Err(HalError::Timeout {
                what: self.what.clone(),
                after: timeout,
            }),
        }
    }
    fn cancel(&self) -> Result<(), HalError> {
        self.arm.freeze(Some(self.id));
        Ok(())
    }
}

impl Arm for KinematicArm {
    fn name(&self) -> &str {
        &self.name
    }
    fn joint_names(&self) -> Vec<String> {
        self.limits.iter().map(|l| l.name.clone()).collect()
    }
    fn limits(&self) -> Vec<JointLimit> {
        self.limits.clone()
    }
    fn joint_state(&self) -> Result<JointState, HalError> {
        self.settle(None);
        let g = self.lock();
        let moving = g.motion.as_ref().is_some_and(|m| m.frozen.is_none());
        Ok(JointState {
            stamp: self.clock.now(),
            names: self.joint_names(),
            positions: g.positions.clone(),
            velocities: if moving {
                Vec::new()
            } else {
                vec![0.0; g.positions.len()]
            },
            efforts: Vec::new(),
        })
    }
    fn send_trajectory(
        &self,
        trajectory: JointTrajectory,
    ) -> Result<Box<dyn MotionHandle>, HalError> {
        trajectory.validate(&self.name)?;
        if trajectory.joint_names != self.joint_names() {
            return Err(HalError::JointMismatch {
                device: self.name.clone(),
                expected: self.joint_names(),
                got: trajectory.joint_names,
            });
        }
        self.settle(None);
        let now = self.clock.now();
        let end = now + trajectory.duration();
        let mut g = self.lock();
        let id = g.next_id;
        g.next_id += 1;
        let from = g.positions.clone();
        g.motion = Some(Motion {
            id,
            from,
            traj: trajectory,
            start: now,
            frozen: None,
        });
        drop(g);
        Ok(Box::new(Handle {
            arm: self.clone(),
            id,
            end,
            what: format!("trajectory {id} on arm '{}'", self.name),
        }))
    }
    fn stop(&self) -> Result<(), HalError> {
        self.freeze(None);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use teamtree_hal::{SafeArm, SimClock, TrajectoryPoint};

    fn limits() -> Vec<JointLimit> {
        ["j1", "j2"]
            .iter()
            .map(|n| JointLimit {
                name: n.to_string(),
                lower: -2.0,
                upper: 2.0,
                velocity: 1.0,
                effort: 0.0,
            })
            .collect()
    }

    fn traj(points: &[(u64, [f64; 2])]) -> JointTrajectory {
        JointTrajectory {
            joint_names: vec!["j1".into(), "j2".into()],
            points: points
                .iter()
                .map(|(ms, q)| TrajectoryPoint {
                    time_from_start: Duration::from_millis(*ms),
                    positions: q.to_vec(),
                    velocities: vec![],
                    accelerations: vec![],
                })
                .collect(),
        }
    }

    #[test]
    fn follows_the_trajectory_in_simulated_time() {
        let clock = SimClock::new();
        let arm =
            KinematicArm::new("left", limits(), &[0.0, 0.0], Arc::new(clock.clone())).expect("arm");
        let h = arm
            .send_trajectory(traj(&[(1000, [1.0, -0.5]), (2000, [1.0, 0.5])]))
            .expect("accepted");
        clock.advance(Duration::from_millis(500));
        let q = arm.joint_state().expect("state").positions;
        assert!(
            (q[0] - 0.5).abs() < 1e-9 && (q[1] + 0.25).abs() < 1e-9,
            "{q:?}"
        );
        assert_eq!(h.status(), MotionStatus::Running);
        clock.advance(Duration::from_millis(1500));
        assert_eq!(h.status(), MotionStatus::Succeeded);
        assert_eq!(arm.joint_state().expect("state").positions, vec![1.0, 0.5]);
    }

    #[test]
    fn cancel_freezes_where_it_is() {
        let clock = SimClock::new();
        let arm =
            KinematicArm::new("left", limits(), &[0.0, 0.0], Arc::new(clock.clone())).expect("arm");
        let h = arm
            .send_trajectory(traj(&[(1000, [1.0, 1.0])]))
            .expect("accepted");
        clock.advance(Duration::from_millis(250));
        h.cancel().expect("cancel");
        clock.advance(Duration::from_secs(5));
        assert_eq!(
            arm.joint_state().expect("state").positions,
            vec![0.25, 0.25]
        );
        assert_eq!(
            h.wait(Duration::from_secs(1)),
            Err(HalError::Cancelled {
                what: "trajectory 1 on arm 'left'".into()
            })
        );
    }

    #[test]
    fn wait_returns_when_another_thread_drives_time() {
        let clock = SimClock::new();
        let arm =
            KinematicArm::new("left", limits(), &[0.0, 0.0], Arc::new(clock.clone())).expect("arm");
        let h = arm
            .send_trajectory(traj(&[(300, [0.1, 0.1])]))
            .expect("accepted");
        let driver = std::thread::spawn(move || {
            for _ in 0..10 {
                clock.advance(Duration::from_millis(50));
            }
        });
        assert_eq!(h.wait(Duration::from_secs(10)), Ok(()));
        driver.join().expect("driver thread");
    }

    #[test]
    fn the_safety_wrapper_refuses_before_anything_moves() {
        let clock = SimClock::new();
        let arm = SafeArm::new(
            KinematicArm::new("left", limits(), &[0.0, 0.0], Arc::new(clock.clone())).expect("arm"),
        );
        assert!(matches!(
            arm.send_trajectory(traj(&[(100, [0.05, 3.0])])),
            Err(HalError::LimitExceeded { .. })
        ));
        assert!(matches!(
            arm.send_trajectory(traj(&[(100, [1.0, 0.0])])),
            Err(HalError::VelocityExceeded { .. })
        ));
        clock.advance(Duration::from_secs(1));
        assert_eq!(arm.joint_state().expect("state").positions, vec![0.0, 0.0]);
    }

    #[test]
    fn wrong_joints_are_refused() {
        let clock = SimClock::new();
        let arm = KinematicArm::new("left", limits(), &[0.0, 0.0], Arc::new(clock)).expect("arm");
        let mut t = traj(&[(100, [0.0, 0.0])]);
        t.joint_names.reverse();
        assert!(matches!(
            arm.send_trajectory(t),
            Err(HalError::JointMismatch { .. })
        ));
    }
}

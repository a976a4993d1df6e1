use std::sync::{Arc, Mutex};
use std::time::Duration;

use teamtree_hal::{
    Clock, Gripper, GripperState, GripperStatus, HalError, MotionHandle, MotionStatus, Time,
};

/// Asks the scene what is between the fingers right now (an object name), if anything.
pub type ObjectProbe = Arc<dyn Fn() -> Option<String> + Send + Sync>;

#[derive(Clone, Copy, PartialEq)]
enum Target {
    Open,
    Close { force: f64 },
}

struct Inner {
    target: Target,
    since: Time,
    /// Opening at `since`.
    from: f64,
    held: Option<String>,
}

/// A parallel gripper that takes `travel` to open or close fully.
#[derive(Clone)]
pub struct SimGripper {
    name: String,
    travel: Duration,
    clock: Arc<dyn Clock>,
    probe: ObjectProbe,
    inner: Arc<Mutex<Inner>>,
}

impl SimGripper {
    pub fn new(
        name: &str,
        travel: Duration,
        clock: Arc<dyn Clock>,
        probe: ObjectProbe,
    ) -> SimGripper {
        let now = clock.now();
        SimGripper {
            name: name.to_string(),
            travel,
            clock,
            probe,
            inner: Arc::new(Mutex::new(Inner {
                target: Target::Open,
                since: now,
                from: 1.0,
                held: None,
            })),
        }
    }

    /// What the gripper holds, if it closed on something.
    pub fn held(&self) -> Option<String> {
        self.state_now().1
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn opening(&self, g: &Inner, now: Time) -> (f64, bool) {
        let frac = if self.travel.is_zero() {
            1.0
        } else {
            now.saturating_sub(g.since).as_secs_f64() / self.travel.as_secs_f64()
        };
        match g.target {
            Target::Open => ((g.from + frac).min(1.0), g.from + frac >= 1.0),
            Target::Close { .. } => ((g.from - frac).max(0.0), g.from - frac <= 0.0),
        }
    }

    fn state_now(&self) -> (GripperState, Option<String>) {
        let now = self.clock.now();
        let mut g = self.lock();
        let (opening, arrived) = self.opening(&g, now);
        let status = match (g.target, arrived) {
            (_, false) => GripperStatus::Moving,
            (Target::Open, true) => GripperStatus::Open,
            (Target::Close { .. }, true) => {
                if g.held.is_none() {
                    g.held = (self.probe)();
                }
                if g.held.is_some() {
                    GripperStatus::Gripping
                } else {
                    GripperStatus::Missed
                }
            }
        };
        let force = match (g.target, status) {
            (Target::Close { force }, GripperStatus::Gripping) => force,
            _ => 0.0,
        };
        (
            GripperState {
                stamp: now,
                opening,
                force,
                status,
            },
            g.held.clone(),
        )
    }

    fn command(&self, target: Target) -> Box<dyn MotionHandle> {
        let now = self.clock.now();
        let mut g = self.lock();
        let (opening, _) = self.opening(&g, now);
        if target == Target::Open {
            g.held = None;
        }
        g.target = target;
        g.since = now;
        g.from = opening;
        let end = now + self.travel;
        Box::new(GripHandle {
            gripper: self.clone(),
            end,
        })
    }
}

struct GripHandle {
    gripper: SimGripper,
    end: Time,
}

impl MotionHandle for GripHandle {
    fn status(&self) -> MotionStatus {
        if self.gripper.clock.now() >= self.end {
            MotionStatus::Succeeded
        } else {
            MotionStatus::Running
        }
    }
    fn wait(&self, timeout: Duration) -> Result<(), HalError> {
        let deadline = self.gripper.clock.now() + timeout;
        self.gripper.clock.sleep_until(self.end.min(deadline))?;
        match self.status() {
            MotionStatus::Succeeded => Ok(()),
            _ => Err(HalError::Timeout {
                what: format!("gripper '{}'", self.gripper.name),
                after: timeout,
            }),
        }
    }
    fn cancel(&self) -> Result<(), HalError> {
        Err(HalError::Unsupported {
            device: self.gripper.name.clone(),
            what: "cancelling a gripper command".into(),
        })
    }
}

impl Gripper for SimGripper {
    fn name(&self) -> &str {
        &self.name
    }
    fn open(&self) -> Result<Box<dyn MotionHandle>, HalError> {
        Ok(self.command(Target::Open))
    }
    fn grip(&self, force: f64) -> Result<Box<dyn MotionHandle>, HalError> {
        if !(force.is_finite() && force > 0.0) {
            return Err(HalError::Device {
                device: self.name.clone(),
                reason: format!("grip force {force} N must be positive"),
            });
        }
        Ok(self.command(Target::Close { force }))
    }
    fn state(&self) -> Result<GripperState, HalError> {
        Ok(self.state_now().0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use teamtree_hal::SimClock;

    fn gripper(clock: &SimClock, object: Option<&'static str>) -> SimGripper {
        SimGripper::new(
            "left_gripper",
            Duration::from_millis(500),
            Arc::new(clock.clone()),
            Arc::new(move || object.map(str::to_string)),
        )
    }

    #[test]
    fn closing_on_an_object_grips_it() {
        let clock = SimClock::new();
        let g = gripper(&clock, Some("cup"));
        let h = g.grip(30.0).expect("command");
        clock.advance(Duration::from_millis(250));
        assert_eq!(g.state().expect("state").status, GripperStatus::Moving);
        clock.advance(Duration::from_millis(250));
        assert_eq!(h.status(), MotionStatus::Succeeded);
        let s = g.state().expect("state");
        assert_eq!((s.status, s.force), (GripperStatus::Gripping, 30.0));
        assert_eq!(g.held().as_deref(), Some("cup"));
        g.open().expect("open");
        clock.advance(Duration::from_secs(1));
        assert_eq!(g.state().expect("state").status, GripperStatus::Open);
        assert_eq!(g.held(), None);
    }

    #[test]
    fn closing_on_nothing_is_a_miss() {
        let clock = SimClock::new();
        let g = gripper(&clock, None);
        g.grip(30.0).expect("command");
        clock.advance(Duration::from_secs(1));
        assert_eq!(g.state().expect("state").status, GripperStatus::Missed);
        assert!(g.grip(-1.0).is_err(), "a negative force is refused");
    }
}

//! The handle on an arm or gripper command: its status lives in the shared world.

use std::time::Duration;

use teamtree_hal::{Clock, HalError, MotionHandle, MotionStatus, SimClock};

use crate::world::{lock, Shared};

pub(crate) struct SimMotion {
    pub world: Shared,
    pub clock: SimClock,
    pub id: u64,
    pub what: String,
}

impl MotionHandle for SimMotion {
    fn status(&self) -> MotionStatus {
        lock(&self.world).status(self.id)
    }

    /// Waits on simulated time: whoever steps the twin moves it on. Without a stepper the
    /// clock's wall timeout turns a hang into [`HalError::Timeout`].
    fn wait(&self, timeout: Duration) -> Result<(), HalError> {
        let deadline = self.clock.now() + timeout;
        loop {
            let (status, dt) = {
                let w = lock(&self.world);
                (w.status(self.id), w.dt)
            };
            match status {
                MotionStatus::Succeeded => return Ok(()),
                MotionStatus::Cancelled => {
                    return Err(HalError::Cancelled {
                        what: self.what.clone(),
                    })
                }
                MotionStatus::Failed(e) => return Err(e),
                MotionStatus::Running => {}
            }
            let now = self.clock.now();
            if now >= deadline {
                return Err(HalError::Timeout {
                    what: self.what.clone(),
                    after: timeout,
                });
            }
            let next = (now + Duration::from_secs_f64(dt)).min(deadline);
            self.clock.sleep_until(next)?;
        }
    }

    fn cancel(&self) -> Result<(), HalError> {
        lock(&self.world).cancel(self.id);
        Ok(())
    }
}

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use crate::HalError;

/// A point in time, in nanoseconds since the clock's epoch (the start of a run).
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    serde::Serialize,
    serde::Deserialize,
)]
pub struct Time(pub u64);

impl Time {
    pub const ZERO: Time = Time(0);

    pub fn from_secs_f64(s: f64) -> Time {
        Time((s.max(0.0) * 1e9).round() as u64)
    }
    pub fn from_millis(ms: u64) -> Time {
        Time(ms * 1_000_000)
    }
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }
    pub fn saturating_sub(self, other: Time) -> Duration {
        Duration::from_nanos(self.0.saturating_sub(other.0))
    }
}

impl std::ops::Add<Duration> for Time {
    type Output = Time;
    fn add(self, d: Duration) -> Time {
        Time(self.0.saturating_add(d.as_nanos() as u64))
    }
}

impl std::fmt::Display for Time {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.3}s", self.as_secs_f64())
    }
}

/// The injected time source. The robot uses [`WallClock`]; the twin and tests use [`SimClock`],
/// which only moves when the simulation advances it, so runs are deterministic.
pub trait Clock: Send + Sync {
    fn now(&self) -> Time;
    /// Block until `now() >= t`. On a simulated clock this waits for the simulation to advance.
    fn sleep_until(&self, t: Time) -> Result<(), HalError>;
}

/// Real time since the clock was made.
#[derive(Debug, Clone)]
pub struct WallClock {
    start: Instant,
}

impl WallClock {
    pub fn new() -> WallClock {
        WallClock {
            start: Instant::now(),
        }
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now(&self) -> Time {
        Time(self.start.elapsed().as_nanos() as u64)
    }
    fn sleep_until(&self, t: Time) -> Result<(), HalError> {
        let now = self.now();
        if t > now {
            std::thread::sleep(t.saturating_sub(now));
        }
        Ok(())
    }
}

/// Simulated time: starts at zero and moves only by [`SimClock::advance`] or [`SimClock::set`].
/// Cloning shares the same time. `sleep_until` blocks until another thread advances the clock,
/// and gives up with [`HalError::Timeout`] after `wall_timeout` of real time, so a stalled
/// simulation is an error rather than a hang.
#[derive(Debug, Clone)]
pub struct SimClock {
    inner: Arc<(Mutex<Time>, Condvar)>,
    wall_timeout: Duration,
}

impl SimClock {
    pub fn new() -> SimClock {
        SimClock {
            inner: Arc::new((Mutex::new(Time::ZERO), Condvar::new())),
            wall_timeout: Duration::from_secs(30),
        }
    }
    pub fn with_wall_timeout(mut self, d: Duration) -> SimClock {
        self.wall_timeout = d;
        self
    }
    pub fn advance(&self, d: Duration) -> Time {
        let (lock, cv) = &*self.inner;
        let mut t = lock.lock().unwrap_or_else(|p| p.into_inner());
        *t = *t + d;
        cv.notify_all();
        *t
    }
    /// Move the clock to `t`; time never goes backwards, so an earlier `t` is ignored.
    pub fn set(&self, t: Time) {
        let (lock, cv) = &*self.inner;
        let mut cur = lock.lock().unwrap_or_else(|p| p.into_inner());
        if t > *cur {
            *cur = t;
        }
        cv.notify_all();
    }
}

impl Default for SimClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SimClock {
    fn now(&self) -> Time {
        *self.inner.0.lock().unwrap_or_else(|p| p.into_inner())
    }
    fn sleep_until(&self, target: Time) -> Result<(), HalError> {
        let (lock, cv) = &*self.inner;
        let start = Instant::now();
        let mut t = lock.lock().unwrap_or_else(|p| p.into_inner());
        while *t < target {
            let waited = start.elapsed();
            if waited >= self.wall_timeout {
                return Err(HalError::Timeout {
                    what: format!("simulated time {target}"),
                    after: waited,
                });
            }
            t = cv
                .wait_timeout(t, self.wall_timeout - waited)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_clock_moves_only_when_advanced() {
        let c = SimClock::new();
        assert_eq!(c.now(), Time::ZERO);
        c.advance(Duration::from_millis(250));
        assert_eq!(c.now(), Time::from_millis(250));
        c.set(Time::from_millis(100));
        assert_eq!(c.now(), Time::from_millis(250), "time never goes backwards");
    }

    #[test]
    fn sim_clock_sleep_wakes_when_another_thread_advances() {
        let c = SimClock::new();
        let c2 = c.clone();
        let waiter = std::thread::spawn(move || c2.sleep_until(Time::from_millis(500)));
        for _ in 0..5 {
            c.advance(Duration::from_millis(100));
        }
        assert_eq!(waiter.join().ok(), Some(Ok(())));
    }

    #[test]
    fn sim_clock_sleep_times_out_when_nobody_advances() {
        let c = SimClock::new().with_wall_timeout(Duration::from_millis(20));
        let r = c.sleep_until(Time::from_millis(1));
        assert!(matches!(r, Err(HalError::Timeout { .. })), "{r:?}");
    }
}

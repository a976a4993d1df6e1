//! The arm's watchdog: the checks run before every streamed command. A motion stops (one last
//! hold command, then no more streaming, and the handle fails) as soon as any of them fails.

use std::time::Duration;

use teamtree_hal::HalError;

use super::msgs::AssemblyState;

/// Thresholds of the watchdog.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatchdogConfig {
    /// Joint states older than this stop the motion (Baxter publishes them at 100 Hz).
    pub joint_state_timeout: Duration,
    /// A gap between two streamed commands longer than this (the robot's own hold timeout,
    /// 0.2 s) means the trajectory source stalled: the robot is already holding.
    pub command_gap: Duration,
    /// `/robot/state` older than this counts as lost (the robot publishes it at 100 Hz).
    pub robot_state_timeout: Duration,
}

impl Default for WatchdogConfig {
    fn default() -> Self {
        WatchdogConfig {
            joint_state_timeout: Duration::from_millis(100),
            command_gap: Duration::from_millis(200),
            robot_state_timeout: Duration::from_millis(500),
        }
    }
}

/// What the watchdog looks at, as ages (time since the last arrival or send).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observed<'a> {
    /// Since the last joint state arrived; `None`: never.
    pub joint_state_age: Option<Duration>,
    /// Since the previous streamed command; `None`: this is the first.
    pub command_gap: Option<Duration>,
    /// The last AssemblyState and its age; `None`: never.
    pub robot_state: Option<(&'a AssemblyState, Duration)>,
}

impl WatchdogConfig {
    /// `Ok` when the next command may go out; otherwise the error the motion fails with:
    /// `Disabled` for e-stop, error, not enabled or no robot state; `Timeout` for stale joint
    /// states; `Device` for a stalled command stream.
    pub fn check(&self, device: &str, o: &Observed<'_>) -> Result<(), HalError> {
        match o.robot_state {
            None => {
                return Err(HalError::Disabled {
                    device: device.into(),
                    reason: "no /robot/state received".into(),
                })
            }
            Some((_, age)) if age > self.robot_state_timeout => {
                return Err(HalError::Disabled {
                    device: device.into(),
                    reason: format!("/robot/state silent for {:.3} s", age.as_secs_f64()),
                })
            }
            Some((s, _)) => s.usable().map_err(|reason| HalError::Disabled {
                device: device.into(),
                reason,
            })?,
        }
        match o.joint_state_age {
            None => {
                return Err(HalError::Timeout {
                    what: format!("'{device}' joint states (none received)"),
                    after: self.joint_state_timeout,
                })
            }
            Some(age) if age > self.joint_state_timeout => {
                return Err(HalError::Timeout {
                    what: format!(
                        "'{device}' joint states (the last is {:.3} s old)",
                        age.as_secs_f64()
                    ),
                    after: self.joint_state_timeout,
                })
            }
            Some(_) => {}
        }
        if let Some(gap) = o.command_gap.filter(|g| *g > self.command_gap) {
            return Err(HalError::Device {
                device: device.into(),
                reason: format!(
                    "command stream stalled for {:.3} s (limit {:.3} s): the robot is holding",
                    gap.as_secs_f64(),
                    self.command_gap.as_secs_f64()
                ),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: fn(u64) -> Duration = Duration::from_millis;

    fn enabled() -> AssemblyState {
        AssemblyState {
            ready: true,
            enabled: true,
            ..Default::default()
        }
    }

    #[test]
    fn healthy_robot_passes() {
        let s = enabled();
        let o = Observed {
            joint_state_age: Some(MS(10)),
            command_gap: Some(MS(10)),
            robot_state: Some((&s, MS(10))),
        };
        assert_eq!(WatchdogConfig::default().check("left", &o), Ok(()));
    }

    #[test]
    fn each_fault_gives_its_error() {
        let w = WatchdogConfig::default();
        let ok = enabled();
        let estop = AssemblyState {
            stopped: true,
            enabled: false,
            estop_button: 1,
            estop_source: 1,
            ..ok
        };
        let base = Observed {
            joint_state_age: Some(MS(10)),
            command_gap: Some(MS(10)),
            robot_state: Some((&ok, MS(10))),
        };
        let e = w
            .check(
                "left",
                &Observed {
                    robot_state: Some((&estop, MS(1))),
                    ..base
                },
            )
            .expect_err("e-stop");
        assert!(
            matches!(&e, HalError::Disabled { device, reason } if device == "left" && reason.contains("e-stop")),
            "{e}"
        );
        let e = w
            .check(
                "left",
                &Observed {
                    joint_state_age: Some(MS(150)),
                    ..base
                },
            )
            .expect_err("stale joint states");
        assert!(matches!(e, HalError::Timeout { .. }), "{e}");
        let e = w
            .check(
                "left",
                &Observed {
                    joint_state_age: None,
                    ..base
                },
            )
            .expect_err("no joint states");
        assert!(matches!(e, HalError::Timeout { .. }), "{e}");
        let e = w
            .check(
                "left",
                &Observed {
                    command_gap: Some(MS(250)),
                    ..base
                },
            )
            .expect_err("stalled stream");
        assert!(
            matches!(&e, HalError::Device { reason, .. } if reason.contains("stalled for 0.250 s")),
            "{e}"
        );
        let e = w
            .check(
                "left",
                &Observed {
                    robot_state: None,
                    ..base
                },
            )
            .expect_err("no robot state");
        assert!(matches!(e, HalError::Disabled { .. }), "{e}");
        // Exactly at the limits still passes.
        assert_eq!(
            w.check(
                "left",
                &Observed {
                    joint_state_age: Some(MS(100)),
                    command_gap: Some(MS(200)),
                    robot_state: Some((&ok, MS(500))),
                }
            ),
            Ok(())
        );
    }
}

//! [`BaxterArm`]: one limb behind [`teamtree_hal::Arm`]. A trajectory is streamed as
//! `baxter_core_msgs/JointCommand` (POSITION mode) on `/robot/limb/<side>/joint_command` at the
//! configured rate (100 Hz) by a thread of its own, interpolating linearly between samples from
//! the measured start; after the last sample it keeps commanding the final point until every
//! joint is within tolerance. Before every command the [watchdog](super::watchdog) runs, and
//! the tracking check: a joint that lags the last streamed command by more than
//! `path_tolerance` (the SDK's 0.2 rad) aborts the motion. When either trips, one hold command
//! (the last commanded position) goes out, streaming stops and the handle fails. Dropping the
//! handle of a running motion cancels it (a hold at the measured position). Positions outside
//! the URDF limits are refused before anything is published; the velocity limits the arm
//! reports are the URDF's scaled by the speed ratio the driver set on the robot.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use teamtree_hal::{
    Arm, HalError, JointLimit, JointState, JointTrajectory, MotionHandle, MotionStatus, Time,
};

use super::robot::{idx, Outgoing, RobotState, Shared};
use super::topics::Side;
use super::watchdog::Observed;
use crate::types::JointCommand;

/// One Baxter limb.
pub struct BaxterArm {
    side: Side,
    name: String,
    shared: Arc<Shared>,
    limits: Vec<JointLimit>,
    current: Mutex<Option<Arc<Motion>>>,
    epoch: Instant,
}

/// A running (or finished) trajectory.
struct Motion {
    status: Mutex<MotionStatus>,
    done: Condvar,
    cancel: AtomicBool,
    /// Commands this motion streamed.
    streamed: AtomicU64,
    what: String,
}

impl Motion {
    fn finish(&self, s: MotionStatus) {
        let mut g = self.status.lock().unwrap_or_else(|p| p.into_inner());
        if !g.is_finished() {
            *g = s;
        }
        self.done.notify_all();
    }
    fn status(&self) -> MotionStatus {
        self.status
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }
}

/// The handle [`BaxterArm::send_trajectory`] returns.
pub struct ArmMotion {
    motion: Arc<Motion>,
}

impl ArmMotion {
    /// How many joint commands this motion has published so far.
    pub fn streamed(&self) -> u64 {
        self.motion.streamed.load(Ordering::SeqCst)
    }
}

impl Drop for ArmMotion {
    /// A motion nobody can see any more is not left running: it is cancelled (a hold).
    fn drop(&mut self) {
        if !self.motion.status().is_finished() {
            self.motion.cancel.store(true, Ordering::SeqCst);
        }
    }
}

impl MotionHandle for ArmMotion {
    fn status(&self) -> MotionStatus {
        self.motion.status()
    }
    fn wait(&self, timeout: Duration) -> Result<(), HalError> {
        let deadline = Instant::now() + timeout;
        let mut g = self.motion.status.lock().unwrap_or_else(|p| p.into_inner());
        while !g.is_finished() {
            let now = Instant::now();
            if now >= deadline {
                return Err(HalError::Timeout {
                    what: self.motion.what.clone(),
                    after: timeout,
                });
            }
            g = self
                .motion
                .done
                .wait_timeout(g, deadline - now)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
        match g.clone() {
            MotionStatus::Succeeded => Ok(()),
            MotionStatus::Cancelled => Err(HalError::Cancelled {
                what: self.motion.what.clone(),
            }),
            MotionStatus::Failed(e) => Err(e),
            MotionStatus::Running => Err(HalError::Timeout {
                what: self.motion.what.clone(),
                after: timeout,
            }),
        }
    }
    fn cancel(&self) -> Result<(), HalError> {
        self.motion.cancel.store(true, Ordering::SeqCst);
        Ok(())
    }
}

impl BaxterArm {
    pub(crate) fn new(side: Side, shared: Arc<Shared>, limits: Vec<JointLimit>) -> BaxterArm {
        BaxterArm {
            side,
            name: side.as_str().to_string(),
            shared,
            limits,
            current: Mutex::new(None),
            epoch: Instant::now(),
        }
    }

    pub fn side(&self) -> Side {
        self.side
    }

    /// Send a trajectory and get the concrete handle (with [`ArmMotion::streamed`]).
    pub fn start(&self, trajectory: JointTrajectory) -> Result<ArmMotion, HalError> {
        trajectory.validate(&self.name)?;
        let cols = self.columns(&trajectory)?;
        // Never publish outside the limits: every sample (and so every interpolated command,
        // the limits being a box) is checked before the stream starts.
        let limits: Vec<&JointLimit> = cols.iter().map(|&c| &self.limits[c]).collect();
        teamtree_hal::limits::check_positions(
            &limits,
            trajectory.points.iter().map(|p| p.positions.as_slice()),
        )?;
        let start = {
            let st = self.shared.lock();
            self.observe(&st, None)?;
            trajectory
                .joint_names
                .iter()
                .map(|j| st.joints.get(j).map(|v| v.0))
                .collect::<Option<Vec<f64>>>()
                .ok_or_else(|| HalError::Timeout {
                    what: format!(
                        "'{}' joint states naming {:?}",
                        self.name, trajectory.joint_names
                    ),
                    after: self.shared.cfg.watchdog.joint_state_timeout,
                })?
        };
        // The start must itself be inside the limits (tolerating a little round-off), or
        // interpolating from it could leave them.
        let start: Vec<f64> = start
            .iter()
            .zip(&cols)
            .map(|(q, &c)| q.clamp(self.limits[c].lower, self.limits[c].upper))
            .collect();
        let motion = Arc::new(Motion {
            status: Mutex::new(MotionStatus::Running),
            done: Condvar::new(),
            cancel: AtomicBool::new(false),
            streamed: AtomicU64::new(0),
            what: format!(
                "trajectory on arm '{}' ({} points, {:.3} s)",
                self.name,
                trajectory.points.len(),
                trajectory.duration().as_secs_f64()
            ),
        });
        {
            let mut cur = self.current.lock().unwrap_or_else(|p| p.into_inner());
            if let Some(old) = cur.take() {
                old.cancel.store(true, Ordering::SeqCst);
            }
            *cur = Some(motion.clone());
        }
        let job = Stream {
            side: self.side,
            name: self.name.clone(),
            shared: self.shared.clone(),
            motion: motion.clone(),
            names: trajectory.joint_names.clone(),
            times: std::iter::once(0.0)
                .chain(
                    trajectory
                        .points
                        .iter()
                        .map(|p| p.time_from_start.as_secs_f64()),
                )
                .collect(),
            samples: std::iter::once(start)
                .chain(trajectory.points.iter().map(|p| p.positions.clone()))
                .collect(),
        };
        std::thread::Builder::new()
            .name(format!("baxter-{}-stream", self.name))
            .spawn(move || job.run())
            .map_err(|e| HalError::Device {
                device: self.name.clone(),
                reason: format!("cannot start the command stream: {e}"),
            })?;
        Ok(ArmMotion { motion })
    }

    /// Index into `limits` of every trajectory column; unknown joints are a mismatch.
    fn columns(&self, t: &JointTrajectory) -> Result<Vec<usize>, HalError> {
        t.joint_names
            .iter()
            .map(|j| self.limits.iter().position(|l| &l.name == j))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| HalError::JointMismatch {
                device: self.name.clone(),
                expected: self.joint_names(),
                got: t.joint_names.clone(),
            })
    }

    fn observe(&self, st: &RobotState, gap: Option<Duration>) -> Result<(), HalError> {
        observe(&self.shared, self.side, st, gap)
    }

    /// One position command at the measured joint positions.
    pub(crate) fn hold_at_measured(&self) -> Result<(), HalError> {
        let names = self.joint_names();
        let q: Option<Vec<f64>> = {
            let st = self.shared.lock();
            names
                .iter()
                .map(|j| st.joints.get(j).map(|v| v.0))
                .collect()
        };
        match q {
            Some(q) => self.shared.send(
                Outgoing::Joint(self.side, position_command(&names, q)),
                &self.name,
            ),
            // Without a measurement the robot's own 0.2 s timeout makes it hold.
            None => Ok(()),
        }
    }
}

fn observe(
    shared: &Shared,
    side: Side,
    st: &RobotState,
    gap: Option<Duration>,
) -> Result<(), HalError> {
    let device = side.as_str();
    if let Some(e) = &st.io_error {
        return Err(HalError::Connection {
            endpoint: device.into(),
            reason: e.clone(),
        });
    }
    let now = Instant::now();
    let age = |t: Option<Instant>| t.map(|t| now.saturating_duration_since(t));
    shared.cfg.watchdog.check(
        device,
        &Observed {
            joint_state_age: age(st.limb_state_at[idx(side)]),
            command_gap: gap,
            robot_state: st.assembly.as_ref().zip(age(st.assembly_at)),
        },
    )
}

fn position_command(names: &[String], q: Vec<f64>) -> JointCommand {
    JointCommand {
        mode: JointCommand::POSITION_MODE,
        command: q,
        names: names.to_vec(),
    }
}

/// Linear interpolation of `samples` (at `times`, the first 0) at time `t`.
fn interpolate(times: &[f64], samples: &[Vec<f64>], t: f64) -> Vec<f64> {
    let k = times.partition_point(|&x| x <= t);
    if k == 0 {
        return samples[0].clone();
    }
    if k >= times.len() {
        return samples[samples.len() - 1].clone();
    }
    let (t0, t1) = (times[k - 1], times[k]);
    let a = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    samples[k - 1]
        .iter()
        .zip(&samples[k])
        .map(|(x, y)| x + a * (y - x))
        .collect()
}

/// The streaming thread of one motion.
struct Stream {
    side: Side,
    name: String,
    shared: Arc<Shared>,
    motion: Arc<Motion>,
    names: Vec<String>,
    times: Vec<f64>,
    samples: Vec<Vec<f64>>,
}

impl Stream {
    /// `Err` when a joint lags the last streamed command by more than the path tolerance.
    fn tracking(&self, st: &RobotState, last: Option<&[f64]>) -> Result<(), HalError> {
        let Some(last) = last else { return Ok(()) };
        let tol = self.shared.cfg.path_tolerance;
        let worst = self
            .names
            .iter()
            .zip(last)
            .filter_map(|(j, q)| st.joints.get(j).map(|v| (j, (v.0 - q).abs())))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((j, err)) if err > tol => Err(HalError::Device {
                device: self.name.clone(),
                reason: format!(
                    "joint {j} lags the commanded path by {err:.3} rad (path tolerance \
                     {tol:.3} rad): is the speed ratio lower than the trajectory assumes?"
                ),
            }),
            _ => Ok(()),
        }
    }

    fn run(self) {
        let status = self.stream();
        self.motion.finish(status);
    }

    fn send(&self, q: Vec<f64>) -> Result<(), HalError> {
        self.shared.send(
            Outgoing::Joint(self.side, position_command(&self.names, q)),
            &self.name,
        )?;
        self.motion.streamed.fetch_add(1, Ordering::SeqCst);
        Ok(())
    }

    fn stream(&self) -> MotionStatus {
        let cfg = &self.shared.cfg;
        let period = Duration::from_secs_f64(1.0 / cfg.command_rate_hz);
        let duration = self.times.last().copied().unwrap_or(0.0);
        let target = self.samples.last().cloned().unwrap_or_default();
        let start = Instant::now();
        let mut next = start;
        let mut last_sent: Option<(Instant, Vec<f64>)> = None;
        loop {
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            }
            let now = Instant::now();
            // Absolute schedule; after an overrun, restart from now instead of bursting.
            next += period;
            if next < now {
                next = now + period;
            }
            let gap = last_sent
                .as_ref()
                .map(|(t, _)| now.saturating_duration_since(*t));
            let last_q = last_sent.as_ref().map(|(_, q)| q.clone());
            if self.motion.cancel.load(Ordering::SeqCst) {
                let q = {
                    let st = self.shared.lock();
                    self.names
                        .iter()
                        .map(|j| st.joints.get(j).map(|v| v.0))
                        .collect::<Option<Vec<f64>>>()
                };
                if let Some(q) = q.or(last_q) {
                    let _ = self.send(q);
                }
                return MotionStatus::Cancelled;
            }
            let (check, settled) = {
                let st = self.shared.lock();
                let check = observe(&self.shared, self.side, &st, gap)
                    .and_then(|()| self.tracking(&st, last_q.as_deref()));
                let settled = self.names.iter().zip(&target).all(|(j, q)| {
                    st.joints
                        .get(j)
                        .is_some_and(|v| (v.0 - q).abs() <= cfg.tolerance)
                });
                (check, settled)
            };
            if let Err(e) = check {
                // Hold where the robot was last told to be, then stop streaming.
                if let Some(q) = last_q {
                    let _ = self.send(q);
                }
                tracing::warn!("arm '{}' stopped: {e}", self.name);
                return MotionStatus::Failed(e);
            }
            let t = now.saturating_duration_since(start).as_secs_f64();
            if t >= duration && settled {
                return MotionStatus::Succeeded;
            }
            if t > duration + cfg.settle_timeout.as_secs_f64() {
                let q = last_q.unwrap_or_else(|| target.clone());
                let _ = self.send(q);
                return MotionStatus::Failed(HalError::Timeout {
                    what: format!(
                        "arm '{}' to settle within {} rad of the final point",
                        self.name, cfg.tolerance
                    ),
                    after: cfg.settle_timeout,
                });
            }
            let q = interpolate(&self.times, &self.samples, t);
            if let Err(e) = self.send(q.clone()) {
                return MotionStatus::Failed(e);
            }
            last_sent = Some((now, q));
        }
    }
}

impl Arm for BaxterArm {
    fn name(&self) -> &str {
        &self.name
    }
    fn joint_names(&self) -> Vec<String> {
        self.limits.iter().map(|l| l.name.clone()).collect()
    }
    fn limits(&self) -> Vec<JointLimit> {
        let ratio = self.shared.cfg.settings.map_or(1.0, |s| s.speed_ratio);
        self.limits
            .iter()
            .map(|l| JointLimit {
                velocity: l.velocity * ratio,
                ..l.clone()
            })
            .collect()
    }
    /// The latest measured positions of this limb's seven joints; the stamp is the arrival
    /// time on this machine, since the arm handle was made.
    fn joint_state(&self) -> Result<JointState, HalError> {
        let st = self.shared.lock();
        let names = self.joint_names();
        let mut js = JointState {
            stamp: Time(
                st.joint_state_at
                    .map(|t| t.saturating_duration_since(self.epoch).as_nanos() as u64)
                    .unwrap_or(0),
            ),
            ..Default::default()
        };
        let found: HashMap<&String, &(f64, f64, f64)> = names
            .iter()
            .filter_map(|n| st.joints.get(n).map(|v| (n, v)))
            .collect();
        if found.len() != names.len() {
            return Err(HalError::Timeout {
                what: format!("'{}' joint states naming all of {names:?}", self.name),
                after: self.shared.cfg.watchdog.joint_state_timeout,
            });
        }
        for n in &names {
            let (p, v, e) = found[n];
            js.names.push(n.clone());
            js.positions.push(*p);
            js.velocities.push(*v);
            js.efforts.push(*e);
        }
        Ok(js)
    }
    fn send_trajectory(
        &self,
        trajectory: JointTrajectory,
    ) -> Result<Box<dyn MotionHandle>, HalError> {
        Ok(Box::new(self.start(trajectory)?))
    }
    fn stop(&self) -> Result<(), HalError> {
        let cur = self
            .current
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone();
        match cur {
            Some(m) if !m.status().is_finished() => {
                m.cancel.store(true, Ordering::SeqCst);
                Ok(())
            }
            _ => self.hold_at_measured(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_linear_and_clamped_at_the_ends() {
        let times = [0.0, 1.0, 3.0];
        let samples = vec![vec![0.0, 1.0], vec![1.0, 1.0], vec![2.0, -1.0]];
        assert_eq!(interpolate(&times, &samples, -1.0), vec![0.0, 1.0]);
        assert_eq!(interpolate(&times, &samples, 0.5), vec![0.5, 1.0]);
        assert_eq!(interpolate(&times, &samples, 2.0), vec![1.5, 0.0]);
        assert_eq!(interpolate(&times, &samples, 9.0), vec![2.0, -1.0]);
    }
}

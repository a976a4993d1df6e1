//! A Baxter emulator for tests and demos (behind `teamtree baxter-emulator`): it speaks the
//! robot's topics as ros1_bridge exposes them, so the driver cannot tell it from the robot at the
//! topic level.
//!
//! - subscribes `/robot/limb/<side>/joint_command`, `/robot/set_super_enable`,
//!   `/robot/end_effector/<side>_gripper/command`;
//! - integrates the 14 arm joints at the tick rate (100 Hz) toward the last POSITION command,
//!   at most at the URDF velocity limit and always inside the URDF position limits
//!   (teamtree_urdf::baxter()); with no command for 0.2 s a limb holds where it is, like the
//!   robot;
//! - publishes `/robot/joint_states` every tick and `/robot/state` (AssemblyState) and the two
//!   gripper states every fifth tick;
//! - answers gripper commands after a motion time, echoing the command's sequence number;
//! - injects faults: a grip that misses, an e-stop, joint states that stop (from the config, at
//!   a time, or at once through [`EmulatorControl`]).
//!
//! It counts what it receives, with arrival times, for the tests and the jitter figure.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use teamtree_hal::JointLimit;

use crate::baxter::msgs::{AssemblyState, Bool, EndEffectorCommand, EndEffectorState};
use crate::baxter::robot::{idx, limb_limits};
use crate::baxter::topics::{self, BaxterDds, Endpoints, Side};
use crate::types::{Header, JointCommand, JointState, Time};
use crate::DriverError;

/// The electric gripper's end-effector id (Baxter reports 65538 for it).
pub const GRIPPER_ID: u32 = 65538;

/// How the emulator behaves.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorConfig {
    pub dds: BaxterDds,
    pub node_name: String,
    /// Integration and joint-state rate (Hz).
    pub rate_hz: f64,
    /// Without a command for this long a limb holds position.
    pub hold_timeout: Duration,
    /// How long a gripper command takes.
    pub gripper_motion: Duration,
    /// Where a successful grip stops (percent open: the object's width).
    pub grip_position: f32,
    /// Start enabled (otherwise `/robot/set_super_enable` enables).
    pub enabled: bool,
    /// Every grip misses (closes to 0 with `missed` set).
    pub gripper_miss: bool,
    /// Assert the e-stop this long after start.
    pub estop_after: Option<Duration>,
    /// Stop publishing joint states this long after start.
    pub stall_joint_states_after: Option<Duration>,
}

impl Default for EmulatorConfig {
    fn default() -> Self {
        EmulatorConfig {
            dds: BaxterDds::default(),
            node_name: "baxter_emulator".into(),
            rate_hz: 100.0,
            hold_timeout: Duration::from_millis(200),
            gripper_motion: Duration::from_millis(200),
            grip_position: 30.0,
            enabled: false,
            gripper_miss: false,
            estop_after: None,
            stall_joint_states_after: None,
        }
    }
}

/// Faults to inject while the emulator runs.
#[derive(Debug, Default)]
pub struct EmulatorControl {
    estop: AtomicBool,
    stall_joint_states: AtomicBool,
    gripper_miss: AtomicBool,
    stop: AtomicBool,
}

impl EmulatorControl {
    /// Press the e-stop: the robot disables and ignores commands.
    pub fn estop(&self) {
        self.estop.store(true, Ordering::SeqCst);
    }
    /// Stop (or resume) publishing joint states.
    pub fn stall_joint_states(&self, on: bool) {
        self.stall_joint_states.store(on, Ordering::SeqCst);
    }
    /// Make grips miss (or succeed again).
    pub fn gripper_miss(&self, on: bool) {
        self.gripper_miss.store(on, Ordering::SeqCst);
    }
}

/// What one limb received.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LimbStats {
    /// JointCommand samples received.
    pub commands: u64,
    /// Of those, in POSITION mode with known joint names, applied.
    pub applied: u64,
    /// Commands naming a position outside the URDF limits (clamped, never followed).
    pub out_of_limits: u64,
    /// Commands ignored: not POSITION mode, unknown joints, or the robot disabled.
    pub ignored: u64,
    /// Intervals between consecutive commands as they arrived (ns).
    pub periods_ns: Vec<u64>,
    #[doc(hidden)]
    pub last_arrival: Option<Instant>,
}

/// Counters of one emulator run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EmulatorStats {
    /// Left, right.
    pub limbs: [LimbStats; 2],
    pub enable_requests: u64,
    /// Gripper commands answered, left and right, with the last sequence numbers.
    pub gripper_commands: [Vec<(String, u32)>; 2],
    pub joint_states_published: u64,
    pub publish_dropped: u64,
    pub rejected: u64,
}

/// Median, 99th percentile and maximum of a set of periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodStats {
    pub count: usize,
    pub median: Duration,
    pub p99: Duration,
    pub max: Duration,
}

impl PeriodStats {
    /// `None` for an empty set.
    pub fn of(periods_ns: &[u64]) -> Option<PeriodStats> {
        let mut v = periods_ns.to_vec();
        v.sort_unstable();
        let n = v.len();
        let at = |q: f64| v[((n as f64 - 1.0) * q).round() as usize];
        (n > 0).then(|| PeriodStats {
            count: n,
            median: Duration::from_nanos(at(0.5)),
            p99: Duration::from_nanos(at(0.99)),
            max: Duration::from_nanos(v[n - 1]),
        })
    }
}

/// A running emulator (a thread with its own DDS participant). Dropping it stops it.
pub struct Emulator {
    control: Arc<EmulatorControl>,
    stats: Arc<Mutex<EmulatorStats>>,
    thread: Option<JoinHandle<Result<(), DriverError>>>,
}

impl Emulator {
    /// Open DDS and start ticking.
    pub fn spawn(cfg: EmulatorConfig) -> Result<Emulator, DriverError> {
        if !(cfg.rate_hz.is_finite() && cfg.rate_hz > 0.0) {
            return Err(DriverError::Config {
                what: format!("emulator rate {} Hz is not positive", cfg.rate_hz),
            });
        }
        let limits = [limb_limits(Side::Left)?, limb_limits(Side::Right)?];
        let control = Arc::new(EmulatorControl::default());
        control
            .gripper_miss
            .store(cfg.gripper_miss, Ordering::SeqCst);
        let stats = Arc::new(Mutex::new(EmulatorStats::default()));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let (c, s) = (control.clone(), stats.clone());
        let thread = std::thread::Builder::new()
            .name("baxter-emulator".into())
            .spawn(move || {
                let io = match EmuIo::open(&cfg) {
                    Ok(io) => {
                        let _ = ready_tx.send(Ok(()));
                        io
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e.clone()));
                        return Err(e);
                    }
                };
                World::new(cfg, limits).run(&io, &c, &s)
            })
            .map_err(|e| DriverError::Dds {
                what: "starting the emulator thread".into(),
                reason: e.to_string(),
            })?;
        ready_rx.recv().unwrap_or_else(|_| {
            Err(DriverError::Dds {
                what: "starting the emulator".into(),
                reason: "its thread ended before opening DDS".into(),
            })
        })?;
        Ok(Emulator {
            control,
            stats,
            thread: Some(thread),
        })
    }

    pub fn control(&self) -> &EmulatorControl {
        &self.control
    }

    /// A copy of the counters so far.
    pub fn stats(&self) -> EmulatorStats {
        self.stats.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// Forget the counters (e.g. between test phases).
    pub fn reset_stats(&self) {
        *self.stats.lock().unwrap_or_else(|p| p.into_inner()) = EmulatorStats::default();
    }

    /// Stop and return the final counters, or the DDS error that stopped it.
    pub fn stop(mut self) -> Result<EmulatorStats, DriverError> {
        self.control.stop.store(true, Ordering::SeqCst);
        let r = match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(DriverError::Dds {
                what: "the emulator thread".into(),
                reason: "panicked".into(),
            }),
            None => Ok(()),
        };
        r.map(|()| self.stats())
    }

    /// Run until `stop` is set (for the CLI), then return the counters.
    pub fn run_until(self, stop: &AtomicBool) -> Result<EmulatorStats, DriverError> {
        while !stop.load(Ordering::SeqCst) && self.thread.as_ref().is_some_and(|t| !t.is_finished())
        {
            std::thread::sleep(Duration::from_millis(20));
        }
        self.stop()
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.control.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct EmuIo {
    joint_cmd: [ros2_client::Subscription<JointCommand>; 2],
    grip_cmd: [ros2_client::Subscription<EndEffectorCommand>; 2],
    enable: ros2_client::Subscription<Bool>,
    joint_states: ros2_client::Publisher<JointState>,
    robot_state: ros2_client::Publisher<AssemblyState>,
    grip_state: [ros2_client::Publisher<EndEffectorState>; 2],
    _endpoints: Endpoints,
}

impl EmuIo {
    fn open(cfg: &EmulatorConfig) -> Result<EmuIo, DriverError> {
        let mut ep = Endpoints::open(&cfg.dds, &cfg.node_name)?;
        let bx = "baxter_core_msgs";
        Ok(EmuIo {
            joint_cmd: [
                ep.subscription(&topics::joint_command(Side::Left), bx, "JointCommand")?,
                ep.subscription(&topics::joint_command(Side::Right), bx, "JointCommand")?,
            ],
            grip_cmd: [
                ep.subscription(
                    &topics::gripper_command(Side::Left),
                    bx,
                    "EndEffectorCommand",
                )?,
                ep.subscription(
                    &topics::gripper_command(Side::Right),
                    bx,
                    "EndEffectorCommand",
                )?,
            ],
            enable: ep.subscription(topics::SUPER_ENABLE, "std_msgs", "Bool")?,
            joint_states: ep.publisher(topics::JOINT_STATES, "sensor_msgs", "JointState")?,
            robot_state: ep.publisher(topics::ROBOT_STATE, bx, "AssemblyState")?,
            grip_state: [
                ep.publisher(&topics::gripper_state(Side::Left), bx, "EndEffectorState")?,
                ep.publisher(&topics::gripper_state(Side::Right), bx, "EndEffectorState")?,
            ],
            _endpoints: ep,
        })
    }
}

struct Limb {
    limits: Vec<JointLimit>,
    q: Vec<f64>,
    v: Vec<f64>,
    target: Vec<f64>,
    last_command: Option<Instant>,
}

struct GripperSim {
    state: EndEffectorState,
    /// A command in progress: where it ends and when.
    pending: Option<(Instant, EndEffectorState)>,
}

struct World {
    cfg: EmulatorConfig,
    limbs: [Limb; 2],
    grippers: [GripperSim; 2],
    assembly: AssemblyState,
    start: Instant,
}

impl World {
    fn new(cfg: EmulatorConfig, limits: [Vec<JointLimit>; 2]) -> World {
        let limb = |l: Vec<JointLimit>| {
            let q: Vec<f64> = l.iter().map(|j| 0.0f64.clamp(j.lower, j.upper)).collect();
            Limb {
                v: vec![0.0; q.len()],
                target: q.clone(),
                q,
                limits: l,
                last_command: None,
            }
        };
        let [l, r] = limits;
        let gripper = || GripperSim {
            state: EndEffectorState {
                id: GRIPPER_ID,
                enabled: 1,
                calibrated: 1,
                ready: 1,
                position: 100.0,
                state: "{}".into(),
                ..Default::default()
            },
            pending: None,
        };
        World {
            assembly: AssemblyState {
                ready: cfg.enabled,
                enabled: cfg.enabled,
                ..Default::default()
            },
            cfg,
            limbs: [limb(l), limb(r)],
            grippers: [gripper(), gripper()],
            start: Instant::now(),
        }
    }

    fn run(
        mut self,
        io: &EmuIo,
        control: &EmulatorControl,
        stats: &Mutex<EmulatorStats>,
    ) -> Result<(), DriverError> {
        let period = Duration::from_secs_f64(1.0 / self.cfg.rate_hz);
        let mut next_tick = self.start;
        let mut tick: u64 = 0;
        while !control.stop.load(Ordering::SeqCst) {
            // Poll commands every 0.5 ms so arrival times (the jitter figure) are that fine.
            self.receive(io, control, stats);
            let now = Instant::now();
            if now < next_tick {
                std::thread::sleep((next_tick - now).min(Duration::from_micros(500)));
                continue;
            }
            next_tick += period;
            if next_tick < now {
                next_tick = now + period;
            }
            self.faults(now, control);
            self.integrate(now, period.as_secs_f64());
            self.publish(io, now, tick, control, stats)?;
            tick += 1;
        }
        Ok(())
    }

    fn faults(&mut self, now: Instant, control: &EmulatorControl) {
        let since = now.saturating_duration_since(self.start);
        if self.cfg.estop_after.is_some_and(|t| since >= t) {
            control.estop();
        }
        if self
            .cfg
            .stall_joint_states_after
            .is_some_and(|t| since >= t)
        {
            control.stall_joint_states(true);
        }
        if control.estop.load(Ordering::SeqCst) && !self.assembly.stopped {
            self.assembly = AssemblyState {
                ready: false,
                enabled: false,
                stopped: true,
                error: false,
                estop_button: AssemblyState::ESTOP_BUTTON_PRESSED,
                estop_source: AssemblyState::ESTOP_SOURCE_USER,
            };
            for l in &mut self.limbs {
                l.target = l.q.clone();
            }
        }
    }

    fn receive(&mut self, io: &EmuIo, control: &EmulatorControl, stats: &Mutex<EmulatorStats>) {
        let mut st = stats.lock().unwrap_or_else(|p| p.into_inner());
        let mut rejected = 0;
        for b in topics::drain(&io.enable, &mut rejected) {
            st.enable_requests += 1;
            if !self.assembly.stopped {
                self.assembly.enabled = b.data;
                self.assembly.ready = b.data;
            }
        }
        for side in Side::BOTH {
            let i = idx(side);
            for c in topics::drain(&io.joint_cmd[i], &mut rejected) {
                let now = Instant::now();
                let ls = &mut st.limbs[i];
                ls.commands += 1;
                if let Some(t) = ls.last_arrival {
                    ls.periods_ns
                        .push(now.saturating_duration_since(t).as_nanos() as u64);
                }
                ls.last_arrival = Some(now);
                let limb = &mut self.limbs[i];
                let cols: Option<Vec<usize>> = c
                    .names
                    .iter()
                    .map(|n| limb.limits.iter().position(|l| &l.name == n))
                    .collect();
                let usable = self.assembly.enabled && !self.assembly.stopped;
                match cols {
                    Some(cols)
                        if usable
                            && c.mode == JointCommand::POSITION_MODE
                            && cols.len() == c.command.len() =>
                    {
                        let mut outside = false;
                        for (&k, &q) in cols.iter().zip(&c.command) {
                            let l = &limb.limits[k];
                            outside |= !(q.is_finite() && l.contains(q, 1e-9));
                            limb.target[k] = if q.is_finite() {
                                q.clamp(l.lower, l.upper)
                            } else {
                                limb.q[k]
                            };
                        }
                        ls.out_of_limits += u64::from(outside);
                        ls.applied += 1;
                        limb.last_command = Some(now);
                    }
                    _ => ls.ignored += 1,
                }
            }
            for c in topics::drain(&io.grip_cmd[i], &mut rejected) {
                st.gripper_commands[i].push((c.command.clone(), c.sequence));
                self.gripper_command(side, c, control.gripper_miss.load(Ordering::SeqCst));
            }
        }
        st.rejected += rejected;
    }

    fn gripper_command(&mut self, side: Side, c: EndEffectorCommand, miss: bool) {
        let g = &mut self.grippers[idx(side)];
        let mut end = g.state.clone();
        end.command = c.command.clone();
        end.command_sender = c.sender.clone();
        end.command_sequence = c.sequence;
        end.moving = 0;
        end.error = 0;
        let args: serde_json::Value =
            serde_json::from_str(if c.args.is_empty() { "{}" } else { &c.args })
                .unwrap_or(serde_json::Value::Null);
        let pct = |key: &str| {
            args.get(key)
                .and_then(|v| v.as_f64())
                .map(|x| x.clamp(0.0, 100.0) as f32)
        };
        match c.command.as_str() {
            "grip" => {
                let force = pct("holding_force").unwrap_or(30.0);
                if miss {
                    end.position = 0.0;
                    end.missed = 1;
                    end.gripping = 0;
                    end.force = 0.0;
                } else {
                    end.position = self.cfg.grip_position;
                    end.missed = 0;
                    end.gripping = 1;
                    end.force = force;
                }
            }
            "go" | "release" => {
                end.position = if c.command == "release" {
                    Some(100.0)
                } else {
                    pct("position")
                }
                .unwrap_or(100.0);
                end.missed = 0;
                end.gripping = 0;
                end.force = 0.0;
            }
            "calibrate" => end.calibrated = 1,
            "stop" | "no_op" | "configure" | "set" | "reset" | "clear_calibration"
            | "prepare_to_grip" => {}
            _ => end.error = 1,
        }
        if args.is_null() {
            end.error = 1;
            end.state = format!("{{\"error\":\"args are not JSON: {:?}\"}}", c.args);
        }
        g.state.moving = 1;
        g.state.ready = 0;
        g.pending = Some((Instant::now() + self.cfg.gripper_motion, end));
    }

    fn integrate(&mut self, now: Instant, dt: f64) {
        let usable = self.assembly.enabled && !self.assembly.stopped;
        for l in &mut self.limbs {
            let fresh = l
                .last_command
                .is_some_and(|t| now.saturating_duration_since(t) <= self.cfg.hold_timeout);
            if !(usable && fresh) {
                l.target = l.q.clone();
            }
            for k in 0..l.q.len() {
                let lim = &l.limits[k];
                let step = lim.velocity * dt;
                let dq = (l.target[k] - l.q[k]).clamp(-step, step);
                let q = (l.q[k] + dq).clamp(lim.lower, lim.upper);
                l.v[k] = (q - l.q[k]) / dt;
                l.q[k] = q;
            }
        }
        for g in &mut self.grippers {
            if g.pending.as_ref().is_some_and(|(t, _)| now >= *t) {
                if let Some((_, mut s)) = g.pending.take() {
                    s.ready = 1;
                    g.state = s;
                }
            }
        }
    }

    fn publish(
        &mut self,
        io: &EmuIo,
        now: Instant,
        tick: u64,
        control: &EmulatorControl,
        stats: &Mutex<EmulatorStats>,
    ) -> Result<(), DriverError> {
        let stamp = Time::from_nanos(now.saturating_duration_since(self.start).as_nanos() as u64);
        let mut dropped = 0u64;
        let mut published = 0u64;
        if !control.stall_joint_states.load(Ordering::SeqCst) {
            let mut js = JointState {
                header: Header {
                    stamp,
                    frame_id: String::new(),
                },
                ..Default::default()
            };
            for l in &self.limbs {
                for (k, lim) in l.limits.iter().enumerate() {
                    js.name.push(lim.name.clone());
                    js.position.push(l.q[k]);
                    js.velocity.push(l.v[k]);
                    js.effort.push(0.0);
                }
            }
            if topics::publish(&io.joint_states, js)? {
                published += 1;
            } else {
                dropped += 1;
            }
        }
        if tick % 5 == 0 {
            dropped += u64::from(!topics::publish(&io.robot_state, self.assembly)?);
            for side in Side::BOTH {
                let mut g = self.grippers[idx(side)].state.clone();
                g.timestamp = stamp;
                dropped += u64::from(!topics::publish(&io.grip_state[idx(side)], g)?);
            }
        }
        let mut st = stats.lock().unwrap_or_else(|p| p.into_inner());
        st.joint_states_published += published;
        st.publish_dropped += dropped;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_stats_pick_median_p99_and_max() {
        let ms: Vec<u64> = (1..=100).map(|i| i * 1_000_000).collect();
        let s = PeriodStats::of(&ms).expect("non-empty");
        assert_eq!(s.count, 100);
        assert_eq!(s.median, Duration::from_millis(51));
        assert_eq!(s.p99, Duration::from_millis(99));
        assert_eq!(s.max, Duration::from_millis(100));
        assert_eq!(PeriodStats::of(&[]), None);
    }

    fn world() -> World {
        let limits = [
            limb_limits(Side::Left).expect("urdf"),
            limb_limits(Side::Right).expect("urdf"),
        ];
        World::new(
            EmulatorConfig {
                enabled: true,
                ..EmulatorConfig::default()
            },
            limits,
        )
    }

    #[test]
    fn joints_move_at_most_at_the_velocity_limit_and_stay_in_limits() {
        let mut w = world();
        let now = Instant::now();
        let l = &mut w.limbs[0];
        l.last_command = Some(now);
        let upper: Vec<f64> = l.limits.iter().map(|j| j.upper + 5.0).collect();
        l.target = upper;
        w.integrate(now, 0.01);
        let l = &w.limbs[0];
        for (k, lim) in l.limits.iter().enumerate() {
            let moved = l.q[k] - 0.0f64.clamp(lim.lower, lim.upper);
            assert!(
                moved <= lim.velocity * 0.01 + 1e-12,
                "{}: {moved}",
                lim.name
            );
            assert!(moved > 0.0, "{} moved toward the target", lim.name);
        }
        for _ in 0..2000 {
            w.limbs[0].last_command = Some(now);
            w.integrate(now, 0.01);
        }
        for (k, lim) in w.limbs[0].limits.iter().enumerate() {
            assert_eq!(
                w.limbs[0].q[k], lim.upper,
                "{} stops at its limit",
                lim.name
            );
        }
    }

    #[test]
    fn a_limb_without_commands_holds() {
        let mut w = world();
        let start = Instant::now();
        w.limbs[1].last_command = Some(start);
        w.limbs[1].target = vec![0.5; 7];
        w.integrate(start + Duration::from_millis(250), 0.01);
        assert_eq!(w.limbs[1].target, w.limbs[1].q, "stale command: hold");
    }

    #[test]
    fn grip_answers_with_the_sequence_and_miss_flag() {
        let mut w = world();
        let cmd = |seq| EndEffectorCommand {
            id: GRIPPER_ID,
            command: "grip".into(),
            args: "{\"holding_force\": 40}".into(),
            sender: "t".into(),
            sequence: seq,
        };
        w.gripper_command(Side::Left, cmd(7), false);
        assert_eq!(w.grippers[0].state.moving, 1);
        w.integrate(Instant::now() + Duration::from_secs(1), 0.01);
        let s = &w.grippers[0].state;
        assert_eq!(
            (s.command_sequence, s.gripping, s.missed, s.moving),
            (7, 1, 0, 0)
        );
        assert_eq!(s.force, 40.0);
        w.gripper_command(Side::Left, cmd(8), true);
        w.integrate(Instant::now() + Duration::from_secs(1), 0.01);
        let s = &w.grippers[0].state;
        assert_eq!(
            (s.command_sequence, s.gripping, s.missed, s.position),
            (8, 0, 1, 0.0)
        );
        let mut bad = cmd(9);
        bad.args = "{not json".into();
        w.gripper_command(Side::Left, bad, false);
        w.integrate(Instant::now() + Duration::from_secs(1), 0.01);
        assert_eq!(w.grippers[0].state.error, 1);
    }
}

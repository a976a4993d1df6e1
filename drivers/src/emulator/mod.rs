//! A Baxter emulator for tests and demos (behind `teamtree baxter-emulator`): it speaks the
//! robot's topics as ros1_bridge exposes them, and behaves as the robot does where a driver
//! could tell the difference (modelled on the Baxter SDK, baxter_interface):
//!
//! - subscribes `/robot/limb/<side>/joint_command`, `/robot/set_super_enable`,
//!   `/robot/set_super_reset`, `/robot/set_super_stop`,
//!   `/robot/end_effector/<side>_gripper/command`, and the persistent settings
//!   `/robot/limb/<side>/set_speed_ratio`, `/robot/limb/<side>/joint_command_timeout`,
//!   `/robot/joint_state_publish_rate` (whatever the last user set stays: the config's
//!   initial values stand for it);
//! - integrates the 14 arm joints at the tick rate (100 Hz) toward the last POSITION command,
//!   at most at the speed ratio times the URDF velocity limit and always inside the URDF
//!   position limits (teamtree_urdf::baxter()); with no command for the command timeout a
//!   limb holds where it is;
//! - publishes `/robot/joint_states` from two writers, as the robot's realtime loop (the arm
//!   joints, at the joint-state rate) and its end-effector publisher (the finger joints only,
//!   20 Hz); `/robot/state` (AssemblyState) and the two gripper states at 20 Hz;
//! - grippers start uncalibrated, ignore motion commands until calibrated and while in error,
//!   handle each (sender, sequence) once, acknowledge a command in the next state and then
//!   move the fingers over the motion time; a close stops on the object (`gripping`) or at
//!   the end of travel (`missed`);
//! - the e-stop cycle: pressed -> stopped and disabled; released -> still stopped (button
//!   "released") until `/robot/set_super_reset`; then disabled until enabled;
//! - injects faults: a grip that misses, an e-stop, joint states that stop, a gripper error,
//!   gripper commands that are lost (from the config, at a time, or at once through
//!   [`EmulatorControl`]).
//!
//! It counts what it receives, with arrival times, for the tests and the jitter figure.

mod body;

pub use body::{Body, Fingers, KinematicBody};

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use teamtree_hal::JointLimit;

use crate::baxter::msgs::{
    AssemblyState, Bool, Empty, EndEffectorCommand, EndEffectorState, Float64, UInt16,
};
use crate::baxter::robot::{idx, limb_limits};
use crate::baxter::topics::{self, BaxterDds, Endpoints, Side};
use crate::types::{Header, JointCommand, JointState, Time};
use crate::DriverError;

/// The electric gripper's end-effector id (Baxter reports 65538 for it).
pub const GRIPPER_ID: u32 = 65538;

/// The finger joints the end-effector publisher reports (left, right).
pub const FINGER_JOINTS: [[&str; 2]; 2] = [
    ["l_gripper_l_finger_joint", "l_gripper_r_finger_joint"],
    ["r_gripper_l_finger_joint", "r_gripper_r_finger_joint"],
];

/// How the emulator behaves.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorConfig {
    pub dds: BaxterDds,
    pub node_name: String,
    /// Integration rate (Hz).
    pub rate_hz: f64,
    /// The persistent settings as the last user left them (until a driver sets its own).
    pub speed_ratio: f64,
    /// Without a command for this long a limb holds position.
    pub hold_timeout: Duration,
    /// Arm joint-state rate (Hz).
    pub joint_state_rate_hz: u16,
    /// How long a gripper command takes.
    pub gripper_motion: Duration,
    /// Where a successful grip stops (percent open: the object's width).
    pub grip_position: f32,
    /// Start with the grippers calibrated (a robot just powered on has them uncalibrated).
    pub grippers_calibrated: bool,
    /// Start enabled (otherwise `/robot/set_super_enable` enables).
    pub enabled: bool,
    /// Every grip misses (closes to 0 with `missed` set).
    pub gripper_miss: bool,
    /// Assert the e-stop this long after start.
    pub estop_after: Option<Duration>,
    /// Stop publishing the arm joint states this long after start.
    pub stall_joint_states_after: Option<Duration>,
}

impl Default for EmulatorConfig {
    fn default() -> Self {
        EmulatorConfig {
            dds: BaxterDds::default(),
            node_name: "baxter_emulator".into(),
            rate_hz: 100.0,
            speed_ratio: 0.3,
            hold_timeout: Duration::from_millis(200),
            joint_state_rate_hz: 100,
            gripper_motion: Duration::from_millis(200),
            grip_position: 30.0,
            grippers_calibrated: false,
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
    estop_press: AtomicBool,
    estop_release: AtomicBool,
    stall_joint_states: AtomicBool,
    gripper_miss: AtomicBool,
    gripper_error: [AtomicBool; 2],
    drop_gripper_commands: [AtomicU32; 2],
    stop: AtomicBool,
}

impl EmulatorControl {
    /// Press the e-stop: the robot stops, disables and ignores commands.
    pub fn estop(&self) {
        self.estop_press.store(true, Ordering::SeqCst);
    }
    /// Release the e-stop button: the robot stays stopped until reset.
    pub fn release_estop(&self) {
        self.estop_release.store(true, Ordering::SeqCst);
    }
    /// Stop (or resume) publishing the arm joint states (the finger publisher goes on).
    pub fn stall_joint_states(&self, on: bool) {
        self.stall_joint_states.store(on, Ordering::SeqCst);
    }
    /// Make grips miss (or succeed again).
    pub fn gripper_miss(&self, on: bool) {
        self.gripper_miss.store(on, Ordering::SeqCst);
    }
    /// Put a gripper in error (it then ignores everything but `reset`).
    pub fn gripper_error(&self, side: Side) {
        self.gripper_error[idx(side)].store(true, Ordering::SeqCst);
    }
    /// Lose the next `n` command samples sent to a gripper.
    pub fn drop_gripper_commands(&self, side: Side, n: u32) {
        self.drop_gripper_commands[idx(side)].store(n, Ordering::SeqCst);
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
    /// The last speed ratio and command timeout (s) received.
    pub speed_ratio: Option<f64>,
    pub command_timeout: Option<f64>,
    #[doc(hidden)]
    pub last_arrival: Option<Instant>,
}

/// What one gripper received.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GripperStats {
    /// Commands handled, in order: (command, sequence).
    pub handled: Vec<(String, u32)>,
    /// Re-sent samples of a command already handled (same sender and sequence).
    pub duplicates: u64,
    /// Commands ignored: a motion before calibration, or anything but `reset` in error.
    pub refused: Vec<(String, u32)>,
    /// Samples lost on purpose ([`EmulatorControl::drop_gripper_commands`]).
    pub lost: u64,
    /// The last `configure` arguments.
    pub configured: Option<serde_json::Value>,
}

/// Counters of one emulator run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EmulatorStats {
    /// Left, right.
    pub limbs: [LimbStats; 2],
    pub enable_requests: u64,
    pub reset_requests: u64,
    pub stop_requests: u64,
    pub grippers: [GripperStats; 2],
    /// The last joint-state rate received (Hz).
    pub joint_state_rate: Option<u16>,
    /// Arm joint-state messages (the realtime loop's) and finger-only ones published.
    pub joint_states_published: u64,
    pub finger_states_published: u64,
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
    /// Open DDS and start ticking, with the light [`KinematicBody`].
    pub fn spawn(cfg: EmulatorConfig) -> Result<Emulator, DriverError> {
        let limits = [limb_limits(Side::Left)?, limb_limits(Side::Right)?];
        let body = KinematicBody::new(
            &limits,
            if cfg.grippers_calibrated { 100.0 } else { 0.0 },
            cfg.grip_position,
            cfg.gripper_motion,
        );
        Emulator::spawn_with(cfg, Box::new(body))
    }

    /// Open DDS and start ticking with `body` behind the robot's protocol (the MuJoCo twin
    /// on the wire uses its physics here).
    pub fn spawn_with(cfg: EmulatorConfig, body: Box<dyn Body>) -> Result<Emulator, DriverError> {
        if !(cfg.rate_hz.is_finite() && cfg.rate_hz > 0.0) {
            return Err(DriverError::Config {
                what: format!("emulator rate {} Hz is not positive", cfg.rate_hz),
            });
        }
        if !(cfg.speed_ratio > 0.0 && cfg.speed_ratio <= 1.0) || cfg.joint_state_rate_hz == 0 {
            return Err(DriverError::Config {
                what: format!(
                    "emulator speed ratio {} must be in (0, 1] and joint-state rate {} Hz positive",
                    cfg.speed_ratio, cfg.joint_state_rate_hz
                ),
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
                World::new(cfg, limits, body).run(&io, &c, &s)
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
    reset: ros2_client::Subscription<Empty>,
    stop: ros2_client::Subscription<Empty>,
    speed_ratio: [ros2_client::Subscription<Float64>; 2],
    command_timeout: [ros2_client::Subscription<Float64>; 2],
    joint_state_rate: ros2_client::Subscription<UInt16>,
    /// The realtime loop's writer (arm joints) and the end-effector publisher's (fingers).
    joint_states: ros2_client::Publisher<JointState>,
    finger_states: ros2_client::Publisher<JointState>,
    robot_state: ros2_client::Publisher<AssemblyState>,
    grip_state: [ros2_client::Publisher<EndEffectorState>; 2],
    _endpoints: Endpoints,
}

impl EmuIo {
    fn open(cfg: &EmulatorConfig) -> Result<EmuIo, DriverError> {
        let mut ep = Endpoints::open(&cfg.dds, &cfg.node_name)?;
        let bx = "baxter_core_msgs";
        let sq = topics::settings_qos;
        let (l, r) = (Side::Left, Side::Right);
        Ok(EmuIo {
            joint_cmd: [
                ep.subscription(&topics::joint_command(l), bx, "JointCommand")?,
                ep.subscription(&topics::joint_command(r), bx, "JointCommand")?,
            ],
            grip_cmd: [
                ep.subscription(&topics::gripper_command(l), bx, "EndEffectorCommand")?,
                ep.subscription(&topics::gripper_command(r), bx, "EndEffectorCommand")?,
            ],
            enable: ep.subscription(topics::SUPER_ENABLE, "std_msgs", "Bool")?,
            reset: ep.subscription(topics::SUPER_RESET, "std_msgs", "Empty")?,
            stop: ep.subscription(topics::SUPER_STOP, "std_msgs", "Empty")?,
            speed_ratio: [
                ep.subscription_with(&topics::speed_ratio(l), "std_msgs", "Float64", sq())?,
                ep.subscription_with(&topics::speed_ratio(r), "std_msgs", "Float64", sq())?,
            ],
            command_timeout: [
                ep.subscription_with(&topics::command_timeout(l), "std_msgs", "Float64", sq())?,
                ep.subscription_with(&topics::command_timeout(r), "std_msgs", "Float64", sq())?,
            ],
            joint_state_rate: ep.subscription_with(
                topics::JOINT_STATE_PUBLISH_RATE,
                "std_msgs",
                "UInt16",
                sq(),
            )?,
            joint_states: ep.publisher(topics::JOINT_STATES, "sensor_msgs", "JointState")?,
            finger_states: ep.publisher(topics::JOINT_STATES, "sensor_msgs", "JointState")?,
            robot_state: ep.publisher(topics::ROBOT_STATE, bx, "AssemblyState")?,
            grip_state: [
                ep.publisher(&topics::gripper_state(l), bx, "EndEffectorState")?,
                ep.publisher(&topics::gripper_state(r), bx, "EndEffectorState")?,
            ],
            _endpoints: ep,
        })
    }
}

struct Limb {
    limits: Vec<JointLimit>,
    /// What the limb's controller is told to hold: moves toward `target` at most at the speed
    /// ratio times the URDF velocity.
    cmd: Vec<f64>,
    target: Vec<f64>,
    last_command: Option<Instant>,
    speed_ratio: f64,
    hold_timeout: Duration,
}

struct GripperSim {
    state: EndEffectorState,
    /// A calibration in progress: calibrated when the fingers stop.
    calibrating: bool,
    /// The (sender, sequence) last handled: re-sent samples of it are duplicates.
    last: Option<(String, u32)>,
    holding_force: f32,
}

struct World {
    cfg: EmulatorConfig,
    body: Box<dyn Body>,
    limbs: [Limb; 2],
    grippers: [GripperSim; 2],
    assembly: AssemblyState,
    joint_state_rate_hz: u16,
    start: Instant,
    estop_fired: bool,
}

/// Parse a command's JSON args ("" is `{}`); `None` when they are not JSON.
fn parse_args(args: &str) -> Option<serde_json::Value> {
    if args.trim().is_empty() {
        return Some(serde_json::json!({}));
    }
    serde_json::from_str(args).ok()
}

fn pct(args: &serde_json::Value, key: &str) -> Option<f32> {
    args.get(key)
        .and_then(|v| v.as_f64())
        .map(|x| x.clamp(0.0, 100.0) as f32)
}

impl World {
    fn new(cfg: EmulatorConfig, limits: [Vec<JointLimit>; 2], body: Box<dyn Body>) -> World {
        let limb = |l: Vec<JointLimit>, side: Side| {
            let q = body.joints(side).0;
            Limb {
                cmd: q.clone(),
                target: q,
                limits: l,
                last_command: None,
                speed_ratio: cfg.speed_ratio,
                hold_timeout: cfg.hold_timeout,
            }
        };
        let [l, r] = limits;
        let cal = u8::from(cfg.grippers_calibrated);
        let gripper = |side: Side| GripperSim {
            state: EndEffectorState {
                id: GRIPPER_ID,
                enabled: 1,
                calibrated: cal,
                ready: 1,
                position: body.fingers(side).position,
                state: "{}".into(),
                ..Default::default()
            },
            calibrating: false,
            last: None,
            holding_force: 30.0,
        };
        World {
            assembly: AssemblyState {
                ready: cfg.enabled,
                enabled: cfg.enabled,
                ..Default::default()
            },
            joint_state_rate_hz: cfg.joint_state_rate_hz,
            limbs: [limb(l, Side::Left), limb(r, Side::Right)],
            grippers: [gripper(Side::Left), gripper(Side::Right)],
            start: Instant::now(),
            estop_fired: false,
            body,
            cfg,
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
        if !self.estop_fired && self.cfg.estop_after.is_some_and(|t| since >= t) {
            self.estop_fired = true;
            control.estop();
        }
        if self
            .cfg
            .stall_joint_states_after
            .is_some_and(|t| since >= t)
        {
            control.stall_joint_states(true);
        }
        if control.estop_press.swap(false, Ordering::SeqCst) {
            self.stop_robot(
                AssemblyState::ESTOP_BUTTON_PRESSED,
                AssemblyState::ESTOP_SOURCE_USER,
            );
        }
        if control.estop_release.swap(false, Ordering::SeqCst) && self.assembly.button_pressed() {
            self.assembly.estop_button = AssemblyState::ESTOP_BUTTON_RELEASED;
        }
        for side in Side::BOTH {
            if control.gripper_error[idx(side)].swap(false, Ordering::SeqCst) {
                self.body.fingers_stop(side, now);
                let g = &mut self.grippers[idx(side)];
                g.calibrating = false;
                g.state.error = 1;
                g.state.ready = 0;
                g.state.moving = 0;
                g.state.state = "{\"error\":\"motor fault (injected)\"}".into();
            }
        }
    }

    /// Stopped and disabled; every limb holds where it is.
    fn stop_robot(&mut self, button: u8, source: u8) {
        self.assembly = AssemblyState {
            ready: false,
            enabled: false,
            stopped: true,
            error: false,
            estop_button: button,
            estop_source: source,
        };
        for side in Side::BOTH {
            let q = self.body.joints(side).0;
            let l = &mut self.limbs[idx(side)];
            l.cmd = q.clone();
            l.target = q;
        }
    }

    /// `/robot/set_super_reset`: clears a stop unless the button is still pressed.
    fn reset_robot(&mut self) {
        if self.assembly.button_pressed() {
            return;
        }
        self.assembly = AssemblyState::default();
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
        for _ in topics::drain(&io.reset, &mut rejected) {
            st.reset_requests += 1;
            self.reset_robot();
        }
        for _ in topics::drain(&io.stop, &mut rejected) {
            st.stop_requests += 1;
            self.stop_robot(
                AssemblyState::ESTOP_BUTTON_UNPRESSED,
                AssemblyState::ESTOP_SOURCE_UNKNOWN,
            );
        }
        if let Some(r) = topics::drain(&io.joint_state_rate, &mut rejected).last() {
            st.joint_state_rate = Some(r.data);
            if r.data > 0 {
                self.joint_state_rate_hz = r.data;
            }
        }
        for side in Side::BOTH {
            let i = idx(side);
            self.receive_settings(io, side, &mut st, &mut rejected);
            for c in topics::drain(&io.joint_cmd[i], &mut rejected) {
                self.joint_command(side, c, &mut st);
            }
            for c in topics::drain(&io.grip_cmd[i], &mut rejected) {
                let lose = control.drop_gripper_commands[i]
                    .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| n.checked_sub(1))
                    .is_ok();
                if lose {
                    st.grippers[i].lost += 1;
                    continue;
                }
                let miss = control.gripper_miss.load(Ordering::SeqCst);
                self.gripper_command(side, c, miss, &mut st);
            }
        }
        st.rejected += rejected;
    }

    fn receive_settings(
        &mut self,
        io: &EmuIo,
        side: Side,
        st: &mut EmulatorStats,
        rejected: &mut u64,
    ) {
        let i = idx(side);
        let limb = &mut self.limbs[i];
        if let Some(r) = topics::drain(&io.speed_ratio[i], rejected).last() {
            st.limbs[i].speed_ratio = Some(r.data);
            // The robot clips the ratio to [0, 1].
            if r.data.is_finite() {
                limb.speed_ratio = r.data.clamp(0.0, 1.0);
            }
        }
        if let Some(t) = topics::drain(&io.command_timeout[i], rejected).last() {
            st.limbs[i].command_timeout = Some(t.data);
            if t.data.is_finite() && t.data > 0.0 {
                limb.hold_timeout = Duration::from_secs_f64(t.data);
            }
        }
    }

    fn joint_command(&mut self, side: Side, c: JointCommand, st: &mut EmulatorStats) {
        let i = idx(side);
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
                        limb.cmd[k]
                    };
                }
                ls.out_of_limits += u64::from(outside);
                ls.applied += 1;
                limb.last_command = Some(now);
            }
            _ => ls.ignored += 1,
        }
    }

    fn gripper_command(
        &mut self,
        side: Side,
        c: EndEffectorCommand,
        miss: bool,
        st: &mut EmulatorStats,
    ) {
        let i = idx(side);
        let gs = &mut st.grippers[i];
        let g = &mut self.grippers[i];
        let key = (c.sender.clone(), c.sequence);
        if g.last.as_ref() == Some(&key) {
            gs.duplicates += 1;
            return;
        }
        let motion_cmd = matches!(
            c.command.as_str(),
            "go" | "grip" | "release" | "prepare_to_grip" | "stop"
        );
        let in_error = g.state.error == 1 && c.command != "reset";
        if in_error || (motion_cmd && g.state.calibrated != 1) {
            gs.refused.push((c.command.clone(), c.sequence));
            return;
        }
        g.last = Some(key);
        gs.handled.push((c.command.clone(), c.sequence));
        let Some(args) = parse_args(&c.args) else {
            g.state.error = 1;
            g.state.state = format!("{{\"error\":\"args are not JSON: {:?}\"}}", c.args);
            acknowledge(&mut g.state, &c);
            return;
        };
        if c.command == "configure" {
            gs.configured = Some(args.clone());
        }
        if let Some((position, force)) = handle(g, &c, &args) {
            self.body
                .fingers_go(side, position, force, miss, Instant::now());
        } else if c.command == "stop" {
            self.body.fingers_stop(side, Instant::now());
            let g = &mut self.grippers[i];
            g.state.moving = 0;
            g.state.ready = 1;
        }
    }

    fn integrate(&mut self, now: Instant, dt: f64) {
        let usable = self.assembly.enabled && !self.assembly.stopped;
        for side in Side::BOTH {
            let l = &mut self.limbs[idx(side)];
            let fresh = l
                .last_command
                .is_some_and(|t| now.saturating_duration_since(t) <= l.hold_timeout);
            if !(usable && fresh) {
                // Hold: where the controller already is told to be.
                l.target = l.cmd.clone();
            }
            for k in 0..l.cmd.len() {
                let lim = &l.limits[k];
                let step = lim.velocity * l.speed_ratio * dt;
                let dq = (l.target[k] - l.cmd[k]).clamp(-step, step);
                l.cmd[k] = (l.cmd[k] + dq).clamp(lim.lower, lim.upper);
            }
            self.body.drive(side, &l.cmd);
        }
        self.body.step(now, dt);
        for side in Side::BOTH {
            let f = self.body.fingers(side);
            finger_state(&mut self.grippers[idx(side)], &f);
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
        let header = Header {
            stamp,
            frame_id: String::new(),
        };
        let mut dropped = 0u64;
        let mut published = 0u64;
        let mut fingers = 0u64;
        let every = (self.cfg.rate_hz / f64::from(self.joint_state_rate_hz))
            .round()
            .max(1.0) as u64;
        if !control.stall_joint_states.load(Ordering::SeqCst) && tick % every == 0 {
            let mut js = JointState {
                header: header.clone(),
                ..Default::default()
            };
            for side in Side::BOTH {
                let (q, v) = self.body.joints(side);
                for (k, lim) in self.limbs[idx(side)].limits.iter().enumerate() {
                    js.name.push(lim.name.clone());
                    js.position.push(q.get(k).copied().unwrap_or(0.0));
                    js.velocity.push(v.get(k).copied().unwrap_or(0.0));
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
            if topics::publish(&io.finger_states, self.finger_state(header))? {
                fingers += 1;
            } else {
                dropped += 1;
            }
        }
        let mut st = stats.lock().unwrap_or_else(|p| p.into_inner());
        st.joint_states_published += published;
        st.finger_states_published += fingers;
        st.publish_dropped += dropped;
        Ok(())
    }

    /// The end-effector publisher's message: only the finger joints (m from the centre).
    fn finger_state(&self, header: Header) -> JointState {
        let mut js = JointState {
            header,
            ..Default::default()
        };
        for side in Side::BOTH {
            let half = f64::from(self.grippers[idx(side)].state.position) / 100.0 * 0.020833;
            for (name, q) in FINGER_JOINTS[idx(side)].iter().zip([half, -half]) {
                js.name.push(name.to_string());
                js.position.push(q);
                js.velocity.push(0.0);
                js.effort.push(0.0);
            }
        }
        js
    }
}

/// The next state names the command: the acknowledgement.
fn acknowledge(s: &mut EndEffectorState, c: &EndEffectorCommand) {
    s.command = c.command.clone();
    s.command_sender = c.sender.clone();
    s.command_sequence = c.sequence;
}

/// Handle one (new, accepted) gripper command: acknowledge it and update the protocol state;
/// `Some((position, force))` when the fingers must move there (percent).
fn handle(
    g: &mut GripperSim,
    c: &EndEffectorCommand,
    args: &serde_json::Value,
) -> Option<(f32, f32)> {
    acknowledge(&mut g.state, c);
    let target = match c.command.as_str() {
        "go" => pct(args, "position").unwrap_or(100.0),
        "release" => 100.0,
        "grip" => {
            if let Some(f) = pct(args, "holding_force") {
                g.holding_force = f;
            }
            0.0
        }
        "calibrate" => {
            g.calibrating = true;
            100.0
        }
        "clear_calibration" => {
            g.state.calibrated = 0;
            return None;
        }
        "reset" => {
            g.state.error = 0;
            g.state.ready = 1;
            g.state.state = "{}".into();
            return None;
        }
        "configure" => {
            if let Some(f) = pct(args, "holding_force") {
                g.holding_force = f;
            }
            return None;
        }
        "stop" | "no_op" | "set" | "prepare_to_grip" => return None,
        other => {
            g.state.error = 1;
            g.state.state = format!("{{\"error\":\"unknown command {other:?}\"}}");
            return None;
        }
    };
    // Moving from the next state on: no stale grip outcome is reported meanwhile.
    g.state.moving = 1;
    g.state.ready = 0;
    g.state.gripping = 0;
    g.state.missed = 0;
    Some((target, g.holding_force))
}

/// The gripper state from its fingers: moving, or stopped with the grasp's outcome; a
/// calibration completes when the fingers stop.
fn finger_state(g: &mut GripperSim, f: &Fingers) {
    g.state.position = f.position;
    if f.moving {
        g.state.moving = 1;
        g.state.ready = 0;
        return;
    }
    if g.state.moving == 1 {
        g.state.gripping = u8::from(f.gripping);
        g.state.missed = u8::from(f.missed);
        g.state.force = if f.gripping { g.holding_force } else { 0.0 };
        if g.calibrating {
            g.state.calibrated = 1;
            g.calibrating = false;
        }
    }
    g.state.moving = 0;
    g.state.ready = u8::from(g.state.error != 1);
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
        let cfg = EmulatorConfig {
            enabled: true,
            ..EmulatorConfig::default()
        };
        let body = KinematicBody::new(&limits, 0.0, cfg.grip_position, cfg.gripper_motion);
        World::new(cfg, limits, Box::new(body))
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
        let (q, _) = w.body.joints(Side::Left);
        assert_eq!(q, l.cmd, "the light body is where it is told to be");
        for (k, lim) in l.limits.iter().enumerate() {
            let moved = l.cmd[k] - 0.0f64.clamp(lim.lower, lim.upper);
            assert!(
                moved <= lim.velocity * l.speed_ratio * 0.01 + 1e-12,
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
                w.limbs[0].cmd[k], lim.upper,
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
        assert_eq!(w.limbs[1].target, w.limbs[1].cmd, "stale command: hold");
    }

    fn cmd(command: &str, args: &str, seq: u32) -> EndEffectorCommand {
        EndEffectorCommand {
            id: GRIPPER_ID,
            command: command.into(),
            args: args.into(),
            sender: format!("/t_{command}"),
            sequence: seq,
        }
    }

    fn settle(w: &mut World) {
        w.integrate(Instant::now() + Duration::from_secs(1), 0.01);
    }

    #[test]
    fn an_uncalibrated_gripper_ignores_motions_until_calibrated() {
        let mut w = world();
        let mut st = EmulatorStats::default();
        w.gripper_command(
            Side::Left,
            cmd("go", "{\"position\": 0}", 1),
            false,
            &mut st,
        );
        assert_eq!(st.grippers[0].refused, vec![("go".to_string(), 1)]);
        assert_eq!(w.grippers[0].state.command_sequence, 0, "not acknowledged");
        w.gripper_command(Side::Left, cmd("calibrate", "", 2), false, &mut st);
        assert_eq!(
            w.grippers[0].state.command_sequence, 2,
            "acknowledged at once"
        );
        assert_eq!(w.grippers[0].state.moving, 1);
        settle(&mut w);
        let s = &w.grippers[0].state;
        assert_eq!((s.calibrated, s.ready, s.position), (1, 1, 100.0));
    }

    #[test]
    fn a_close_grips_or_misses_and_resends_are_duplicates() {
        let mut w = world();
        let mut st = EmulatorStats::default();
        w.gripper_command(Side::Left, cmd("calibrate", "", 1), false, &mut st);
        settle(&mut w);
        w.gripper_command(
            Side::Left,
            cmd("configure", "{\"holding_force\": 40}", 2),
            false,
            &mut st,
        );
        let close = cmd("go", "{\"position\": 0}", 3);
        w.gripper_command(Side::Left, close.clone(), false, &mut st);
        w.gripper_command(Side::Left, close, false, &mut st);
        assert_eq!(st.grippers[0].duplicates, 1);
        settle(&mut w);
        let s = &w.grippers[0].state;
        assert_eq!(
            (
                s.command_sequence,
                s.gripping,
                s.missed,
                s.moving,
                s.position
            ),
            (3, 1, 0, 0, 30.0)
        );
        assert_eq!(s.force, 40.0);
        w.gripper_command(
            Side::Left,
            cmd("go", "{\"position\": 100}", 4),
            false,
            &mut st,
        );
        settle(&mut w);
        w.gripper_command(Side::Left, cmd("go", "{\"position\": 0}", 5), true, &mut st);
        settle(&mut w);
        let s = &w.grippers[0].state;
        assert_eq!(
            (s.command_sequence, s.gripping, s.missed, s.position),
            (5, 0, 1, 0.0)
        );
        w.gripper_command(Side::Left, cmd("go", "{not json", 6), false, &mut st);
        assert_eq!(w.grippers[0].state.error, 1);
        w.gripper_command(
            Side::Left,
            cmd("go", "{\"position\": 100}", 7),
            false,
            &mut st,
        );
        assert_eq!(
            st.grippers[0].refused,
            vec![("go".to_string(), 7)],
            "in error"
        );
        w.gripper_command(Side::Left, cmd("reset", "", 8), false, &mut st);
        assert_eq!(w.grippers[0].state.error, 0);
    }

    #[test]
    fn the_estop_cycle_needs_a_reset_after_release() {
        let mut w = world();
        let c = EmulatorControl::default();
        c.estop();
        w.faults(Instant::now(), &c);
        assert!(w.assembly.button_pressed());
        w.reset_robot();
        assert!(w.assembly.stopped, "no reset while the button is pressed");
        c.release_estop();
        w.faults(Instant::now(), &c);
        assert!(w.assembly.stopped);
        assert_eq!(
            w.assembly.estop_button,
            AssemblyState::ESTOP_BUTTON_RELEASED
        );
        w.reset_robot();
        assert!(!w.assembly.stopped && !w.assembly.enabled);
        assert_eq!(
            w.assembly.usable(),
            Err("the robot is not enabled".to_string())
        );
    }
}

//! [`BaxterRobot`]: one DDS node for the whole robot. A single I/O thread owns every DDS
//! endpoint: it publishes what the arms and grippers queue (a channel, so it wakes at once) and
//! folds what arrives (joint states, `/robot/state`, gripper states) into shared state that the
//! arms, grippers and motion handles read.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use teamtree_hal::{HalError, JointLimit, SafeArm};

use super::arm::BaxterArm;
use super::gripper::{BaxterGripper, GripperConfig};
use super::msgs::{
    AssemblyState, Bool, Empty, EndEffectorCommand, EndEffectorState, Float64, UInt16,
};
use super::topics::{self, BaxterDds, Endpoints, Side};
use super::watchdog::WatchdogConfig;
use crate::types::{JointCommand, JointState};
use crate::DriverError;

/// How the driver talks to the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct BaxterConfig {
    pub dds: BaxterDds,
    /// ROS node name (letters, digits, `_`).
    pub node_name: String,
    /// Joint command rate while a trajectory runs (Hz).
    pub command_rate_hz: f64,
    pub watchdog: WatchdogConfig,
    /// A motion succeeds once every joint is this close to the final point (rad).
    pub tolerance: f64,
    /// How long after the trajectory's end the joints may take to get within `tolerance`.
    pub settle_timeout: Duration,
    /// A motion aborts (and holds) when a joint lags the last streamed command by more than
    /// this (rad); the SDK's joint trajectory action server uses 0.2.
    pub path_tolerance: f64,
    /// The robot settings this driver owns while connected; `None` for a read-only observer.
    pub settings: Option<RobotSettings>,
    pub gripper: GripperConfig,
}

/// Robot settings that persist between users of a Baxter (the realtime loop keeps the last
/// value anyone set), so the driver publishes its own at connect and keeps them while it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSettings {
    /// Fraction of the URDF joint velocity that position moves may use (0..=1; the robot's
    /// default 0.3). The arms report their velocity limits scaled by it, so trajectories are
    /// timed to what the robot will actually do.
    pub speed_ratio: f64,
    /// Without a command for this long a limb holds (the robot's default 0.2 s).
    pub command_timeout: Duration,
    /// `/robot/joint_states` rate (the robot's default 100 Hz).
    pub joint_state_rate_hz: u16,
    /// Re-publish the settings this often (they are also latched, transient-local).
    pub republish: Duration,
}

impl Default for RobotSettings {
    fn default() -> Self {
        RobotSettings {
            speed_ratio: 0.3,
            command_timeout: Duration::from_millis(200),
            joint_state_rate_hz: 100,
            republish: Duration::from_secs(1),
        }
    }
}

impl RobotSettings {
    fn check(&self) -> Result<(), DriverError> {
        if !(self.speed_ratio > 0.0 && self.speed_ratio <= 1.0) {
            return Err(DriverError::Config {
                what: format!("speed ratio {} is not in (0, 1]", self.speed_ratio),
            });
        }
        if self.command_timeout.is_zero() || self.joint_state_rate_hz == 0 {
            return Err(DriverError::Config {
                what: format!(
                    "command timeout {:?} and joint-state rate {} Hz must be positive",
                    self.command_timeout, self.joint_state_rate_hz
                ),
            });
        }
        Ok(())
    }
}

impl Default for BaxterConfig {
    fn default() -> Self {
        BaxterConfig {
            dds: BaxterDds::default(),
            node_name: "teamtree_baxter".into(),
            command_rate_hz: 100.0,
            watchdog: WatchdogConfig::default(),
            tolerance: 0.01,
            settle_timeout: Duration::from_secs(2),
            path_tolerance: 0.2,
            settings: Some(RobotSettings::default()),
            gripper: GripperConfig::default(),
        }
    }
}

/// What the I/O thread publishes. Gripper commands do not pass here: they wait in
/// [`RobotState::gripper_queue`] until acknowledged.
pub(crate) enum Outgoing {
    Joint(Side, JointCommand),
    Enable(bool),
    Reset,
    Stop,
}

/// A gripper command waiting for the gripper's acknowledgement.
#[derive(Debug, Clone)]
pub struct QueuedCommand {
    pub msg: EndEffectorCommand,
    pub first_sent: Option<Instant>,
    pub last_sent: Option<Instant>,
    pub sends: u32,
}

/// The SDK's acknowledgement rule (baxter_interface `Gripper.command`): the state names the
/// command's sender and its sequence number, or sequence 0 (firmware that does not echo it).
pub fn acknowledges(state: &EndEffectorState, cmd: &EndEffectorCommand) -> bool {
    state.command_sender == cmd.sender
        && (state.command_sequence == cmd.sequence || state.command_sequence == 0)
}

/// Everything the robot has told the driver, with arrival times.
#[derive(Debug, Clone, Default)]
pub struct RobotState {
    /// Joint name -> (position, velocity, effort) from the latest `/robot/joint_states` that
    /// named it.
    pub joints: HashMap<String, (f64, f64, f64)>,
    pub joint_state_at: Option<Instant>,
    pub joint_states_received: u64,
    /// When a joint state last named all seven joints of each limb (left, right). The robot
    /// has a second publisher on `/robot/joint_states` (grippers only), so freshness of a limb
    /// comes from messages that name it.
    pub limb_state_at: [Option<Instant>; 2],
    /// Joint-state messages that named all of each limb's joints, and those that named none of
    /// the arm joints (the robot's finger-only publisher).
    pub limb_states_received: [u64; 2],
    pub other_joint_states_received: u64,
    /// `/robot/state` and gripper state messages received.
    pub assembly_received: u64,
    pub gripper_states_received: [u64; 2],
    pub assembly: Option<AssemblyState>,
    pub assembly_at: Option<Instant>,
    /// Left, right.
    pub grippers: [Option<EndEffectorState>; 2],
    /// Gripper commands not yet acknowledged, oldest first; the head is (re-)sent.
    pub gripper_queue: [VecDeque<QueuedCommand>; 2],
    /// The last acknowledged sequence number of each gripper (0: none).
    pub gripper_acked: [u32; 2],
    /// The last sequence number this driver used on each gripper (0: none).
    pub gripper_seq: [u32; 2],
    /// The holding force (%) last configured on each gripper.
    pub gripper_force: [Option<f64>; 2],
    /// Commands given up without an acknowledgement: (sequence, why).
    pub gripper_unacked: [Vec<(u32, String)>; 2],
    /// Gripper command samples published (first sends and re-sends).
    pub gripper_sends: [u64; 2],
    /// Settings publications (speed ratio, timeout, rate) so far.
    pub settings_published: u64,
    /// Joint commands published, left and right.
    pub commands_published: [u64; 2],
    /// Samples the writers refused (send window full).
    pub publish_dropped: u64,
    /// Samples that did not deserialize.
    pub rejected: u64,
    /// A DDS failure of the I/O thread (it stops).
    pub io_error: Option<String>,
}

pub(crate) struct Shared {
    pub(crate) state: Mutex<RobotState>,
    pub(crate) changed: Condvar,
    pub(crate) tx: Mutex<Sender<Outgoing>>,
    pub(crate) cfg: BaxterConfig,
    /// Each limb's seven joint names (left, right).
    pub(crate) limb_joints: [Vec<String>; 2],
    stop: AtomicBool,
}

impl Shared {
    pub(crate) fn lock(&self) -> MutexGuard<'_, RobotState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub(crate) fn send(&self, o: Outgoing, device: &str) -> Result<(), HalError> {
        let tx = self.tx.lock().unwrap_or_else(|p| p.into_inner());
        tx.send(o).map_err(|_| HalError::Connection {
            endpoint: device.into(),
            reason: "the DDS I/O thread has stopped".into(),
        })
    }

    /// Wait (wall clock) until `f` holds or `timeout` passes; returns whether it held.
    pub(crate) fn wait_for(&self, timeout: Duration, f: impl Fn(&RobotState) -> bool) -> bool {
        let deadline = Instant::now() + timeout;
        let mut g = self.lock();
        loop {
            if f(&g) {
                return true;
            }
            let now = Instant::now();
            if now >= deadline {
                return false;
            }
            g = self
                .changed
                .wait_timeout(g, deadline - now)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }
}

/// The connection to one Baxter: hands out its arms and grippers.
pub struct BaxterRobot {
    shared: Arc<Shared>,
    io: Option<JoinHandle<()>>,
    limits: [Vec<JointLimit>; 2],
}

pub(crate) fn idx(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// The URDF limits of one limb's seven joints (teamtree_urdf::baxter()).
pub fn limb_limits(side: Side) -> Result<Vec<JointLimit>, DriverError> {
    teamtree_urdf::baxter()
        .arm(side.chain())
        .map(|c| c.limits())
        .map_err(|e| DriverError::Config {
            what: format!("Baxter URDF, chain '{}': {e}", side.chain()),
        })
}

impl BaxterRobot {
    /// Open the DDS node and start the I/O thread. Returns once the endpoints exist (the robot
    /// need not be there yet: see [`BaxterRobot::wait_for_robot`]).
    pub fn connect(cfg: BaxterConfig) -> Result<BaxterRobot, DriverError> {
        if !(cfg.command_rate_hz.is_finite() && cfg.command_rate_hz > 0.0) {
            return Err(DriverError::Config {
                what: format!("command rate {} Hz is not positive", cfg.command_rate_hz),
            });
        }
        if let Some(s) = &cfg.settings {
            s.check()?;
        }
        cfg.gripper.check()?;
        if !(cfg.path_tolerance > 0.0 && cfg.tolerance > 0.0) {
            return Err(DriverError::Config {
                what: format!(
                    "path tolerance {} rad and final tolerance {} rad must be positive",
                    cfg.path_tolerance, cfg.tolerance
                ),
            });
        }
        let limits = [limb_limits(Side::Left)?, limb_limits(Side::Right)?];
        let names = |l: &[JointLimit]| l.iter().map(|j| j.name.clone()).collect::<Vec<_>>();
        let (tx, rx) = mpsc::channel();
        let shared = Arc::new(Shared {
            state: Mutex::new(RobotState::default()),
            changed: Condvar::new(),
            tx: Mutex::new(tx),
            limb_joints: [names(&limits[0]), names(&limits[1])],
            cfg,
            stop: AtomicBool::new(false),
        });
        let (ready_tx, ready_rx) = mpsc::channel();
        let s = shared.clone();
        let io = std::thread::Builder::new()
            .name("baxter-io".into())
            .spawn(move || io_thread(s, rx, ready_tx))
            .map_err(|e| DriverError::Dds {
                what: "starting the I/O thread".into(),
                reason: e.to_string(),
            })?;
        let ready = ready_rx.recv().unwrap_or_else(|_| {
            Err(DriverError::Dds {
                what: "starting the I/O thread".into(),
                reason: "it ended before opening DDS".into(),
            })
        });
        let robot = BaxterRobot {
            shared,
            io: Some(io),
            limits,
        };
        ready.map(|()| robot)
    }

    /// Wait until `/robot/state` and joint states naming both limbs have arrived.
    pub fn wait_for_robot(&self, timeout: Duration) -> Result<(), HalError> {
        if self.shared.wait_for(timeout, |s| {
            s.assembly.is_some() && s.limb_state_at.iter().all(Option::is_some)
        }) {
            Ok(())
        } else {
            Err(HalError::Timeout {
                what: "Baxter's /robot/state and /robot/joint_states naming both limbs".into(),
                after: timeout,
            })
        }
    }

    /// The speed ratio this driver set (1.0 for an observer that sets none).
    pub fn speed_ratio(&self) -> f64 {
        self.shared.cfg.settings.map_or(1.0, |s| s.speed_ratio)
    }

    /// Clear a stopped robot (`/robot/set_super_reset`, re-sent every 0.1 s) as the SDK's
    /// `RobotEnable.reset` does: refused while the e-stop button is pressed; done when the
    /// robot reports not stopped, no error, button and source cleared (it is then disabled).
    pub fn reset(&self, timeout: Duration) -> Result<(), HalError> {
        let is_reset = |a: &AssemblyState| {
            !a.stopped
                && !a.error
                && !a.enabled
                && a.estop_button == AssemblyState::ESTOP_BUTTON_UNPRESSED
                && a.estop_source == AssemblyState::ESTOP_SOURCE_NONE
        };
        let deadline = Instant::now() + timeout;
        loop {
            let a = self.shared.lock().assembly;
            match a {
                Some(a) if a.button_pressed() => {
                    return Err(HalError::Disabled {
                        device: "baxter".into(),
                        reason: a.usable().err().unwrap_or_default(),
                    })
                }
                Some(a) if is_reset(&a) => return Ok(()),
                _ => {}
            }
            if Instant::now() >= deadline {
                return Err(HalError::Timeout {
                    what: "Baxter to report reset (not stopped, no error)".into(),
                    after: timeout,
                });
            }
            self.shared.send(Outgoing::Reset, "baxter")?;
            self.shared.wait_for(Duration::from_millis(100), |s| {
                s.assembly.as_ref().is_some_and(is_reset)
            });
        }
    }

    /// Assert a software stop (`/robot/set_super_stop`): the robot disables and stays stopped
    /// until [`BaxterRobot::reset`].
    pub fn software_stop(&self) -> Result<(), HalError> {
        self.shared.send(Outgoing::Stop, "baxter")
    }

    /// Enable the motors (`/robot/set_super_enable` true, re-sent every 0.1 s) until
    /// `/robot/state` says enabled. A robot stopped by a released e-stop is reset first (as the
    /// SDK's `enable` does); with the button still pressed it stays disabled: `Disabled`.
    pub fn enable(&self, timeout: Duration) -> Result<(), HalError> {
        let deadline = Instant::now() + timeout;
        if self.shared.lock().assembly.is_some_and(|a| a.stopped) {
            self.reset(timeout)?;
        }
        loop {
            self.shared.send(Outgoing::Enable(true), "baxter")?;
            if self.shared.wait_for(Duration::from_millis(100), |s| {
                s.assembly.is_some_and(|a| a.enabled)
            }) {
                return Ok(());
            }
            if Instant::now() >= deadline {
                let a = self.shared.lock().assembly;
                return Err(match a {
                    Some(a) if a.stopped => HalError::Disabled {
                        device: "baxter".into(),
                        reason: a.usable().err().unwrap_or_default(),
                    },
                    _ => HalError::Timeout {
                        what: "Baxter to report enabled".into(),
                        after: timeout,
                    },
                });
            }
        }
    }

    /// Ask the robot to disable its motors.
    pub fn disable(&self) -> Result<(), HalError> {
        self.shared.send(Outgoing::Enable(false), "baxter")
    }

    /// One limb's arm behind [`SafeArm`] (position and speed limits checked before anything
    /// is published; the arm itself re-checks positions).
    pub fn arm(&self, side: Side) -> SafeArm<BaxterArm> {
        SafeArm::new(self.raw_arm(side))
    }

    /// The arm without the speed check (positions are still checked before publishing).
    pub fn raw_arm(&self, side: Side) -> BaxterArm {
        BaxterArm::new(side, self.shared.clone(), self.limits[idx(side)].clone())
    }

    pub fn gripper(&self, side: Side) -> BaxterGripper {
        BaxterGripper::new(side, self.shared.clone())
    }

    /// Hold both limbs where they are measured to be (one position command each).
    pub fn hold(&self) -> Result<(), HalError> {
        for side in Side::BOTH {
            self.raw_arm(side).hold_at_measured()?;
        }
        Ok(())
    }

    /// A copy of what the robot has reported so far.
    pub fn state(&self) -> RobotState {
        self.shared.lock().clone()
    }
}

impl Drop for BaxterRobot {
    /// On shutdown a driver that owns the robot (it publishes settings) holds both limbs
    /// before its I/O thread stops, so nothing keeps moving toward an old command.
    fn drop(&mut self) {
        if self.shared.cfg.settings.is_some() {
            if let Err(e) = self.hold() {
                tracing::warn!("Baxter hold on shutdown: {e}");
            }
            // Let the I/O thread publish the holds.
            std::thread::sleep(Duration::from_millis(20));
        }
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(io) = self.io.take() {
            if io.join().is_err() {
                tracing::error!("the Baxter I/O thread panicked");
            }
        }
    }
}

struct Io {
    joint_cmd: [ros2_client::Publisher<JointCommand>; 2],
    grip_cmd: [ros2_client::Publisher<EndEffectorCommand>; 2],
    enable: ros2_client::Publisher<Bool>,
    reset: ros2_client::Publisher<Empty>,
    stop: ros2_client::Publisher<Empty>,
    speed_ratio: [ros2_client::Publisher<Float64>; 2],
    command_timeout: [ros2_client::Publisher<Float64>; 2],
    joint_state_rate: ros2_client::Publisher<UInt16>,
    joint_states: ros2_client::Subscription<JointState>,
    robot_state: ros2_client::Subscription<AssemblyState>,
    grip_state: [ros2_client::Subscription<EndEffectorState>; 2],
    _endpoints: Endpoints,
}

fn open_io(cfg: &BaxterConfig) -> Result<Io, DriverError> {
    let mut ep = Endpoints::open(&cfg.dds, &cfg.node_name)?;
    let bx = "baxter_core_msgs";
    let sq = topics::settings_qos;
    Ok(Io {
        joint_cmd: [
            ep.publisher(&topics::joint_command(Side::Left), bx, "JointCommand")?,
            ep.publisher(&topics::joint_command(Side::Right), bx, "JointCommand")?,
        ],
        grip_cmd: [
            ep.publisher(
                &topics::gripper_command(Side::Left),
                bx,
                "EndEffectorCommand",
            )?,
            ep.publisher(
                &topics::gripper_command(Side::Right),
                bx,
                "EndEffectorCommand",
            )?,
        ],
        enable: ep.publisher(topics::SUPER_ENABLE, "std_msgs", "Bool")?,
        reset: ep.publisher(topics::SUPER_RESET, "std_msgs", "Empty")?,
        stop: ep.publisher(topics::SUPER_STOP, "std_msgs", "Empty")?,
        speed_ratio: [
            ep.publisher_with(
                &topics::speed_ratio(Side::Left),
                "std_msgs",
                "Float64",
                sq(),
            )?,
            ep.publisher_with(
                &topics::speed_ratio(Side::Right),
                "std_msgs",
                "Float64",
                sq(),
            )?,
        ],
        command_timeout: [
            ep.publisher_with(
                &topics::command_timeout(Side::Left),
                "std_msgs",
                "Float64",
                sq(),
            )?,
            ep.publisher_with(
                &topics::command_timeout(Side::Right),
                "std_msgs",
                "Float64",
                sq(),
            )?,
        ],
        joint_state_rate: ep.publisher_with(
            topics::JOINT_STATE_PUBLISH_RATE,
            "std_msgs",
            "UInt16",
            sq(),
        )?,
        joint_states: ep.subscription(topics::JOINT_STATES, "sensor_msgs", "JointState")?,
        robot_state: ep.subscription(topics::ROBOT_STATE, bx, "AssemblyState")?,
        grip_state: [
            ep.subscription(&topics::gripper_state(Side::Left), bx, "EndEffectorState")?,
            ep.subscription(&topics::gripper_state(Side::Right), bx, "EndEffectorState")?,
        ],
        _endpoints: ep,
    })
}

fn io_thread(shared: Arc<Shared>, rx: Receiver<Outgoing>, ready: Sender<Result<(), DriverError>>) {
    let io = match open_io(&shared.cfg) {
        Ok(io) => {
            // The receiver waits in `connect`; if it is gone there is nobody to serve.
            if ready.send(Ok(())).is_err() {
                return;
            }
            io
        }
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    let mut settings_at: Option<Instant> = None;
    while !shared.stop.load(Ordering::SeqCst) {
        if let Some(s) = shared.cfg.settings {
            if settings_at.is_none_or(|t| t.elapsed() >= s.republish) {
                settings_at = Some(Instant::now());
                if let Err(e) = publish_settings(&shared, &io, &s) {
                    tracing::warn!("Baxter settings: {e}");
                }
            }
        }
        let first = match rx.recv_timeout(Duration::from_millis(1)) {
            Ok(o) => Some(o),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => break,
        };
        let mut out: Vec<Outgoing> = first.into_iter().collect();
        out.extend(rx.try_iter());
        if let Err(e) = step(&shared, &io, out) {
            tracing::error!("Baxter DDS I/O stopped: {e}");
            shared.lock().io_error = Some(e.to_string());
            shared.changed.notify_all();
            break;
        }
    }
}

/// Publish the speed ratio and command timeout of both limbs and the joint-state rate.
fn publish_settings(shared: &Shared, io: &Io, s: &RobotSettings) -> Result<(), DriverError> {
    let mut n = 0;
    for i in 0..2 {
        n += u64::from(topics::publish(
            &io.speed_ratio[i],
            Float64 {
                data: s.speed_ratio,
            },
        )?);
        n += u64::from(topics::publish(
            &io.command_timeout[i],
            Float64 {
                data: s.command_timeout.as_secs_f64(),
            },
        )?);
    }
    n += u64::from(topics::publish(
        &io.joint_state_rate,
        UInt16 {
            data: s.joint_state_rate_hz,
        },
    )?);
    shared.lock().settings_published += n;
    Ok(())
}

fn step(shared: &Shared, io: &Io, out: Vec<Outgoing>) -> Result<(), DriverError> {
    let mut sent = [0u64; 2];
    let mut dropped = 0u64;
    for o in out {
        let ok = match o {
            Outgoing::Joint(side, m) => {
                let ok = topics::publish(&io.joint_cmd[idx(side)], m)?;
                sent[idx(side)] += u64::from(ok);
                ok
            }
            Outgoing::Enable(on) => topics::publish(&io.enable, Bool { data: on })?,
            Outgoing::Reset => topics::publish(&io.reset, Empty::default())?,
            Outgoing::Stop => topics::publish(&io.stop, Empty::default())?,
        };
        dropped += u64::from(!ok);
    }
    let mut rejected = 0;
    let js = topics::drain(&io.joint_states, &mut rejected);
    let rs = topics::drain(&io.robot_state, &mut rejected);
    let gs = [
        topics::drain(&io.grip_state[0], &mut rejected),
        topics::drain(&io.grip_state[1], &mut rejected),
    ];
    let now = Instant::now();
    let changed = !js.is_empty() || !rs.is_empty() || gs.iter().any(|g| !g.is_empty());
    let acked = {
        let mut st = shared.lock();
        st.commands_published[0] += sent[0];
        st.commands_published[1] += sent[1];
        st.publish_dropped += dropped;
        st.rejected += rejected;
        for m in js {
            fold_joint_state(&mut st, &shared.limb_joints, &m, now);
        }
        st.assembly_received += rs.len() as u64;
        if let Some(a) = rs.last() {
            st.assembly = Some(*a);
            st.assembly_at = Some(now);
        }
        for (i, g) in gs.into_iter().enumerate() {
            st.gripper_states_received[i] += g.len() as u64;
            if let Some(g) = g.into_iter().last() {
                st.grippers[i] = Some(g);
            }
        }
        let acked = take_acknowledged(&mut st);
        for side in Side::BOTH {
            send_gripper_head(&mut st, io, side, &shared.cfg.gripper, now)?;
        }
        acked
    };
    if changed || acked {
        shared.changed.notify_all();
    }
    Ok(())
}

/// Fold one `/robot/joint_states` message in; a limb is fresh only from messages naming all
/// of its joints.
fn fold_joint_state(st: &mut RobotState, limbs: &[Vec<String>; 2], m: &JointState, now: Instant) {
    for (i, name) in m.name.iter().enumerate() {
        let Some(p) = m.position.get(i).copied() else {
            continue;
        };
        let v = m.velocity.get(i).copied().unwrap_or(0.0);
        let e = m.effort.get(i).copied().unwrap_or(0.0);
        st.joints.insert(name.clone(), (p, v, e));
    }
    st.joint_states_received += 1;
    st.joint_state_at = Some(now);
    let mut any = false;
    for (k, joints) in limbs.iter().enumerate() {
        let named = joints.iter().all(|j| {
            m.name
                .iter()
                .position(|n| n == j)
                .is_some_and(|i| i < m.position.len())
        });
        if named {
            st.limb_state_at[k] = Some(now);
            st.limb_states_received[k] += 1;
        }
        any |= joints.iter().any(|j| m.name.contains(j));
    }
    if !any {
        st.other_joint_states_received += 1;
    }
}

/// Pop every queue head the gripper's latest state acknowledges; whether any was.
fn take_acknowledged(st: &mut RobotState) -> bool {
    let mut any = false;
    for i in 0..2 {
        while let (Some(head), Some(g)) = (st.gripper_queue[i].front(), st.grippers[i].as_ref()) {
            if head.sends == 0 || !acknowledges(g, &head.msg) {
                break;
            }
            st.gripper_acked[i] = head.msg.sequence;
            st.gripper_queue[i].pop_front();
            any = true;
        }
    }
    any
}

/// (Re-)send the head of one gripper's queue: at once when new, then every `resend` until
/// acknowledged, giving up after `ack_timeout`.
fn send_gripper_head(
    st: &mut RobotState,
    io: &Io,
    side: Side,
    cfg: &GripperConfig,
    now: Instant,
) -> Result<(), DriverError> {
    let i = idx(side);
    loop {
        let Some(head) = st.gripper_queue[i].front_mut() else {
            return Ok(());
        };
        if head
            .first_sent
            .is_some_and(|t| now.saturating_duration_since(t) > cfg.ack_timeout)
        {
            let why = format!(
                "'{}' (sequence {}) not acknowledged after {} sends in {:.1} s",
                head.msg.command,
                head.msg.sequence,
                head.sends,
                cfg.ack_timeout.as_secs_f64()
            );
            let seq = head.msg.sequence;
            st.gripper_queue[i].pop_front();
            st.gripper_unacked[i].push((seq, why));
            continue;
        }
        if head
            .last_sent
            .is_some_and(|t| now.saturating_duration_since(t) < cfg.resend)
        {
            return Ok(());
        }
        let msg = head.msg.clone();
        head.first_sent.get_or_insert(now);
        head.last_sent = Some(now);
        head.sends += 1;
        let ok = topics::publish(&io.grip_cmd[i], msg)?;
        st.gripper_sends[i] += u64::from(ok);
        st.publish_dropped += u64::from(!ok);
        return Ok(());
    }
}

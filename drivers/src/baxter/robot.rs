//! [`BaxterRobot`]: one DDS node for the whole robot. A single I/O thread owns every DDS
//! endpoint: it publishes what the arms and grippers queue (a channel, so it wakes at once) and
//! folds what arrives (joint states, `/robot/state`, gripper states) into shared state that the
//! arms, grippers and motion handles read.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use teamtree_hal::{HalError, JointLimit, SafeArm};

use super::arm::BaxterArm;
use super::gripper::BaxterGripper;
use super::msgs::{AssemblyState, Bool, EndEffectorCommand, EndEffectorState};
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
    /// The gripper force that 100 % stands for (N); `grip(force)` scales by it.
    pub gripper_max_force_n: f64,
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
            gripper_max_force_n: 35.0,
        }
    }
}

/// What the I/O thread publishes.
pub(crate) enum Outgoing {
    Joint(Side, JointCommand),
    Gripper(Side, EndEffectorCommand),
    Enable(bool),
}

/// Everything the robot has told the driver, with arrival times.
#[derive(Debug, Clone, Default)]
pub struct RobotState {
    /// Joint name -> (position, velocity, effort) from the latest `/robot/joint_states` that
    /// named it.
    pub joints: HashMap<String, (f64, f64, f64)>,
    pub joint_state_at: Option<Instant>,
    pub joint_states_received: u64,
    pub assembly: Option<AssemblyState>,
    pub assembly_at: Option<Instant>,
    /// Left, right.
    pub grippers: [Option<EndEffectorState>; 2],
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
        let limits = [limb_limits(Side::Left)?, limb_limits(Side::Right)?];
        let (tx, rx) = mpsc::channel();
        let shared = Arc::new(Shared {
            state: Mutex::new(RobotState::default()),
            changed: Condvar::new(),
            tx: Mutex::new(tx),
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

    /// Wait until joint states and `/robot/state` have arrived.
    pub fn wait_for_robot(&self, timeout: Duration) -> Result<(), HalError> {
        if self.shared.wait_for(timeout, |s| {
            s.assembly.is_some() && s.joint_states_received > 0
        }) {
            Ok(())
        } else {
            Err(HalError::Timeout {
                what: "Baxter's /robot/state and /robot/joint_states".into(),
                after: timeout,
            })
        }
    }

    /// Enable the motors (`/robot/set_super_enable` true, re-sent every 0.1 s) until
    /// `/robot/state` says enabled. An e-stopped robot stays disabled: `Disabled`.
    pub fn enable(&self, timeout: Duration) -> Result<(), HalError> {
        let deadline = Instant::now() + timeout;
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

    /// A copy of what the robot has reported so far.
    pub fn state(&self) -> RobotState {
        self.shared.lock().clone()
    }
}

impl Drop for BaxterRobot {
    fn drop(&mut self) {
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
    joint_states: ros2_client::Subscription<JointState>,
    robot_state: ros2_client::Subscription<AssemblyState>,
    grip_state: [ros2_client::Subscription<EndEffectorState>; 2],
    _endpoints: Endpoints,
}

fn open_io(cfg: &BaxterConfig) -> Result<Io, DriverError> {
    let mut ep = Endpoints::open(&cfg.dds, &cfg.node_name)?;
    let bx = "baxter_core_msgs";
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
    while !shared.stop.load(Ordering::SeqCst) {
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
            Outgoing::Gripper(side, m) => topics::publish(&io.grip_cmd[idx(side)], m)?,
            Outgoing::Enable(on) => topics::publish(&io.enable, Bool { data: on })?,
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
    {
        let mut st = shared.lock();
        st.commands_published[0] += sent[0];
        st.commands_published[1] += sent[1];
        st.publish_dropped += dropped;
        st.rejected += rejected;
        for m in js {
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
        }
        if let Some(a) = rs.last() {
            st.assembly = Some(*a);
            st.assembly_at = Some(now);
        }
        for (i, g) in gs.into_iter().enumerate() {
            if let Some(g) = g.into_iter().last() {
                st.grippers[i] = Some(g);
            }
        }
    }
    if changed {
        shared.changed.notify_all();
    }
    Ok(())
}

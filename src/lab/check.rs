//! `teamtree lab check`: connect to the lab's robot and cameras as an observer (nothing is
//! commanded, no setting is changed), listen for a while, and say, row by row, whether the lab
//! is ready: each topic seen and at what rate, the robot enabled and its e-stop state, the
//! grippers calibrated and without error, the calibration file holding the table and every
//! camera frame.

use std::time::{Duration, Instant};

use teamtree_drivers::baxter::msgs::EndEffectorState;
use teamtree_drivers::baxter::{BaxterConfig, BaxterDds, BaxterRobot, RobotState};
use teamtree_hal::{Camera, Side};
use teamtree_kinematics::FrameTree;

use super::config::{CameraEntry, LabConfig};

/// One line of the readiness table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    pub what: String,
    pub ok: bool,
    pub detail: String,
}

impl Row {
    fn new(what: impl Into<String>, ok: bool, detail: impl Into<String>) -> Row {
        Row {
            what: what.into(),
            ok,
            detail: detail.into(),
        }
    }
}

/// The lowest rate at which the driver's watchdog (joint states at most 0.1 s old) holds.
pub const MIN_JOINT_STATE_HZ: f64 = 10.0;
/// `/robot/state` is 100 Hz on the robot; the driver stops a motion after 0.5 s without it.
pub const MIN_ROBOT_STATE_HZ: f64 = 4.0;

/// Rows for the frames file: present, loads, holds the table and every camera.
pub fn calibration_rows(lab: &LabConfig) -> Vec<Row> {
    let Some(path) = &lab.frames else {
        return vec![Row::new(
            "calibration",
            false,
            "no frames file in the lab file (write one with teamtree calibrate table|camera)",
        )];
    };
    let tree = match FrameTree::load(path) {
        Ok(t) => t,
        Err(e) => return vec![Row::new("calibration", false, e.to_string())],
    };
    let mut rows = vec![Row::new(
        "calibration",
        true,
        format!("{} ({} frames)", path.display(), tree.names().count()),
    )];
    let frame_row = |what: String, frame: &str| {
        let ok = tree.contains(frame);
        Row::new(
            what,
            ok,
            if ok {
                format!("frame '{frame}' present")
            } else {
                format!("frame '{frame}' missing from {}", path.display())
            },
        )
    };
    rows.push(frame_row("table frame".into(), &lab.table_frame));
    for c in &lab.cameras {
        rows.push(frame_row(format!("camera {} frame", c.name), &c.frame()));
    }
    rows
}

fn rate(n: u64, window: Duration) -> f64 {
    n as f64 / window.as_secs_f64().max(1e-9)
}

/// Rows for the robot, from what an observer heard during `window`.
pub fn robot_rows(lab: &LabConfig, st: &RobotState, window: Duration) -> Vec<Row> {
    let mut rows = Vec::new();
    let hz = rate(st.assembly_received, window);
    rows.push(Row::new(
        "/robot/state",
        hz >= MIN_ROBOT_STATE_HZ,
        format!("{hz:.1} Hz"),
    ));
    rows.push(match &st.assembly {
        None => Row::new("robot enabled", false, "no /robot/state heard"),
        Some(a) => match a.usable() {
            Ok(()) => Row::new("robot enabled", true, "enabled, e-stop clear"),
            Err(reason) => Row::new("robot enabled", false, reason),
        },
    });
    for side in &lab.arms {
        let i = usize::from(*side == Side::Right);
        let hz = rate(st.limb_states_received[i], window);
        rows.push(Row::new(
            format!("{side} arm joint states"),
            hz >= MIN_JOINT_STATE_HZ,
            format!(
                "{hz:.1} Hz on /robot/joint_states naming the {side} arm (teamtree agent sets 100 Hz)"
            ),
        ));
        rows.push(gripper_row(
            *side,
            st.grippers[i].as_ref(),
            rate(st.gripper_states_received[i], window),
        ));
    }
    let other = rate(st.other_joint_states_received, window);
    rows.push(Row::new(
        "finger joint states",
        true,
        if other > 0.0 {
            format!("{other:.1} Hz from the end-effector publisher (information)")
        } else {
            "not heard (information: only the arm loop publishes)".into()
        },
    ));
    rows
}

fn gripper_row(side: Side, g: Option<&EndEffectorState>, hz: f64) -> Row {
    let what = format!("{side} gripper");
    let yes = |v: u8| v == EndEffectorState::STATE_TRUE;
    match g {
        None => Row::new(what, false, "no state on its topic (is the gripper attached?)"),
        Some(g) if yes(g.error) => Row::new(
            what,
            false,
            format!("in error ({}): teamtree agent resets it before moving", g.state),
        ),
        Some(g) if !yes(g.calibrated) => Row::new(
            what,
            false,
            format!(
                "not calibrated ({hz:.1} Hz): it ignores motions until calibrated; teamtree agent calibrates it at connect"
            ),
        ),
        Some(g) => Row::new(
            what,
            true,
            format!("calibrated, at {:.0} % open, {hz:.1} Hz", g.position),
        ),
    }
}

/// What one camera delivered while listening.
#[derive(Debug, Default)]
struct CameraSeen {
    /// Messages received on the camera's topics while listening (all of them).
    received: teamtree_drivers::camera::Received,
    /// Frames handed out (the newest complete one each time the check asked).
    frames: u64,
    with_depth: u64,
    intrinsics: bool,
    error: Option<String>,
}

fn camera_rows(c: &CameraEntry, seen: &CameraSeen, window: Duration) -> Vec<Row> {
    let hz = rate(seen.received.color, window);
    let mut rows = vec![Row::new(
        format!("camera {} images", c.name),
        seen.frames > 0,
        match &seen.error {
            Some(e) if seen.frames == 0 => format!("{}: {e}", c.color),
            _ => format!("{hz:.1} Hz on {}", c.color),
        },
    )];
    rows.push(Row::new(
        format!("camera {} info", c.name),
        seen.intrinsics,
        if seen.intrinsics {
            format!("intrinsics from {}", c.info)
        } else {
            format!("no valid CameraInfo on {}", c.info)
        },
    ));
    if let Some(d) = &c.depth {
        rows.push(Row::new(
            format!("camera {} depth", c.name),
            seen.with_depth > 0,
            format!(
                "{} of {} frames paired with depth from {d} ({:.1} Hz)",
                seen.with_depth,
                seen.frames,
                rate(seen.received.depth, window)
            ),
        ));
    }
    rows
}

/// The readiness table of a lab.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Readiness {
    pub lab: String,
    pub listened_s: f64,
    pub rows: Vec<Row>,
}

impl Readiness {
    pub fn ready(&self) -> bool {
        self.rows.iter().all(|r| r.ok)
    }

    pub fn table(&self) -> String {
        let w = self.rows.iter().map(|r| r.what.len()).max().unwrap_or(0);
        let mut s = String::new();
        for r in &self.rows {
            s.push_str(&format!(
                "  {:4}  {:w$}  {}\n",
                if r.ok { "ok" } else { "FAIL" },
                r.what,
                r.detail
            ));
        }
        let failing = self.rows.iter().filter(|r| !r.ok).count();
        s.push_str(&if failing == 0 {
            "ready\n".to_string()
        } else {
            format!("not ready: {failing} of {} checks fail\n", self.rows.len())
        });
        s
    }
}

/// Connect, listen for `window`, and judge.
pub fn check(lab: &LabConfig, window: Duration) -> Result<Readiness, super::DeviceError> {
    let mut rows = calibration_rows(lab);
    let robot = BaxterRobot::connect(BaxterConfig {
        dds: BaxterDds {
            domain_id: lab.robot.domain,
            only_networks: lab.robot.only_network.clone(),
        },
        node_name: "teamtree_lab_check".into(),
        settings: None,
        ..BaxterConfig::default()
    })
    .map_err(super::devices::open("Baxter driver"))?;
    let cameras = lab
        .cameras
        .iter()
        .map(|c| {
            super::devices::camera(
                c,
                &super::devices::link(lab, &format!("teamtree_lab_check_{}", c.name)),
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut seen: Vec<CameraSeen> = cameras.iter().map(|_| CameraSeen::default()).collect();
    let start = Instant::now();
    let before = robot.state();
    while start.elapsed() < window {
        if cameras.is_empty() {
            std::thread::sleep(Duration::from_millis(20));
        }
        for (cam, s) in cameras.iter().zip(seen.iter_mut()) {
            match cam.next_frame(Duration::from_millis(20)) {
                Ok(f) => {
                    s.frames += 1;
                    s.with_depth += u64::from(f.depth.is_some());
                }
                Err(e) => s.error = Some(e.to_string()),
            }
            s.intrinsics |= cam.intrinsics().is_ok();
        }
    }
    for (cam, s) in cameras.iter().zip(seen.iter_mut()) {
        if let Ok(r) = cam.received() {
            s.received = r;
        }
    }
    let listened = start.elapsed();
    let mut st = robot.state();
    // Count only what arrived while listening.
    st.assembly_received -= before.assembly_received;
    for i in 0..2 {
        st.limb_states_received[i] -= before.limb_states_received[i];
        st.gripper_states_received[i] -= before.gripper_states_received[i];
    }
    st.other_joint_states_received -= before.other_joint_states_received;
    rows.extend(robot_rows(lab, &st, listened));
    for (c, s) in lab.cameras.iter().zip(&seen) {
        rows.extend(camera_rows(c, s, listened));
    }
    Ok(Readiness {
        lab: lab.path.display().to_string(),
        listened_s: listened.as_secs_f64(),
        rows,
    })
}

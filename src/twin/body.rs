//! [`MujocoBody`]: the MuJoCo twin's Baxter behind the emulator's [`Body`] trait, so the twin
//! speaks the real robot's ROS 2 protocol (the emulator's protocol layer) with physics: each
//! tick the limb controllers' commanded positions go to the arms' position servos, and the
//! fingers close on whatever is between them (a grasp is a weld; nothing there: missed).

use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_drivers::baxter::{limb_limits, Side};
use teamtree_drivers::emulator::{Body, Fingers};
use teamtree_hal::{Arm, Gripper, GripperStatus, JointTrajectory, MotionHandle, TrajectoryPoint};
use teamtree_mujoco::{MjArm, MjGripper, MujocoTwin};

use super::ServeError;

/// The force 100 % stands for (N), as the driver's default gripper configuration.
pub const MAX_FORCE_N: f64 = 35.0;

/// The twin's two limbs and grippers.
pub struct MujocoBody {
    twin: Arc<MujocoTwin>,
    arms: [Arc<MjArm>; 2],
    grippers: [Arc<MjGripper>; 2],
    /// For each limb, the twin's joint index of each URDF joint in the driver's order.
    order: [Vec<usize>; 2],
    /// The finger motion in progress: the fingers count as moving until it ends.
    finger_motion: [Option<Box<dyn MotionHandle>>; 2],
}

impl MujocoBody {
    pub fn new(twin: Arc<MujocoTwin>) -> Result<MujocoBody, ServeError> {
        let arm = |s: Side| twin.arm(s.as_str());
        let gripper = |s: Side| twin.gripper(s.as_str());
        let arms = [arm(Side::Left)?, arm(Side::Right)?];
        let grippers = [gripper(Side::Left)?, gripper(Side::Right)?];
        let order = |i: usize, s: Side| -> Result<Vec<usize>, ServeError> {
            let names = arms[i].joint_names();
            limb_limits(s)
                .map_err(ServeError::dds("the Baxter joint limits"))?
                .iter()
                .map(|l| {
                    names
                        .iter()
                        .position(|n| *n == l.name)
                        .ok_or_else(|| ServeError::Joint {
                            side: s,
                            joint: l.name.clone(),
                            names: names.iter().map(|n| n.to_string()).collect(),
                        })
                })
                .collect()
        };
        Ok(MujocoBody {
            order: [order(0, Side::Left)?, order(1, Side::Right)?],
            twin,
            arms,
            grippers,
            finger_motion: [None, None],
        })
    }
}

fn i(side: Side) -> usize {
    usize::from(side == Side::Right)
}

impl Body for MujocoBody {
    fn joints(&self, side: Side) -> (Vec<f64>, Vec<f64>) {
        let k = i(side);
        match self.arms[k].joint_state() {
            Ok(js) => (
                self.order[k].iter().map(|&j| js.positions[j]).collect(),
                self.order[k]
                    .iter()
                    .map(|&j| js.velocities.get(j).copied().unwrap_or(0.0))
                    .collect(),
            ),
            // MjArm reads the physics state and cannot fail today; never publish made-up
            // positions silently if it ever does.
            Err(e) => {
                tracing::error!("twin {side} arm state: {e}");
                (vec![f64::NAN; 7], vec![f64::NAN; 7])
            }
        }
    }

    /// The commanded position becomes a one-point trajectory reaching it in one tick: the
    /// servos track it as a limb controller tracks its position command.
    fn drive(&mut self, side: Side, command: &[f64]) {
        let k = i(side);
        let names = self.arms[k].joint_names();
        let mut positions = vec![0.0; names.len()];
        for (c, &j) in self.order[k].iter().enumerate() {
            positions[j] = command[c];
        }
        let t = JointTrajectory {
            joint_names: names,
            points: vec![TrajectoryPoint {
                time_from_start: Duration::from_millis(10),
                positions,
                velocities: vec![],
                accelerations: vec![],
            }],
        };
        if let Err(e) = self.arms[k].send_trajectory(t) {
            tracing::warn!("twin {side} arm refused a command: {e}");
        }
    }

    fn fingers_go(&mut self, side: Side, position: f32, force: f32, _miss: bool, _now: Instant) {
        let k = i(side);
        let open = self.fingers(side).position;
        let r = if position + 1.0 < open {
            let f = (f64::from(force) / 100.0 * MAX_FORCE_N).max(1.0);
            self.grippers[k].grip(f)
        } else {
            self.grippers[k].open()
        };
        match r {
            Ok(m) => self.finger_motion[k] = Some(m),
            Err(e) => tracing::warn!("twin {side} gripper: {e}"),
        }
    }

    /// The twin's fingers cannot be halted mid-way: they finish the motion they are in.
    fn fingers_stop(&mut self, _side: Side, _now: Instant) {}

    fn fingers(&self, side: Side) -> Fingers {
        let k = i(side);
        match self.grippers[k].state() {
            Ok(s) => Fingers {
                position: (s.opening * 100.0) as f32,
                moving: s.status == GripperStatus::Moving
                    || self.finger_motion[k]
                        .as_ref()
                        .is_some_and(|m| !m.status().is_finished()),
                gripping: s.status == GripperStatus::Gripping,
                missed: s.status == GripperStatus::Missed,
            },
            Err(e) => {
                tracing::error!("twin {side} gripper state: {e}");
                Fingers {
                    position: f32::NAN,
                    moving: false,
                    gripping: false,
                    missed: false,
                }
            }
        }
    }

    fn step(&mut self, _now: Instant, dt: f64) {
        self.twin.advance(Duration::from_secs_f64(dt));
        for m in &mut self.finger_motion {
            if m.as_ref().is_some_and(|m| m.status().is_finished()) {
                *m = None;
            }
        }
    }
}

//! The physical part of an emulated Baxter: what its joints and fingers do with the commands its
//! firmware (the emulator's protocol layer: enable, speed ratio, command timeout, gripper
//! calibration and acknowledgement) lets through. [`KinematicBody`] follows every command
//! exactly, in no time (the light emulator); the MuJoCo twin on the wire (`teamtree twin
//! serve`) implements the same trait with physics, so both speak the robot's protocol through
//! one implementation of it.

use std::time::{Duration, Instant};

use teamtree_hal::JointLimit;

use crate::baxter::robot::idx;
use crate::baxter::topics::Side;

/// What a gripper's fingers are doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fingers {
    /// Percent open: 0 closed, 100 open.
    pub position: f32,
    pub moving: bool,
    /// Stopped on an object.
    pub gripping: bool,
    /// Closed to the end of travel without meeting anything.
    pub missed: bool,
}

/// A robot body the emulator's protocol layer drives.
pub trait Body: Send {
    /// Measured positions and velocities of one limb's seven joints (URDF order).
    fn joints(&self, side: Side) -> (Vec<f64>, Vec<f64>);
    /// The position the limb's controller is told to hold now (already rate-limited by the
    /// speed ratio and inside the limits).
    fn drive(&mut self, side: Side, command: &[f64]);
    /// Move the fingers toward `position` (percent open) with at most `force` (percent); a
    /// close stops on an object. `miss`: the light body's injected miss (physics ignores it).
    fn fingers_go(&mut self, side: Side, position: f32, force: f32, miss: bool, now: Instant);
    /// Halt the fingers where they are.
    fn fingers_stop(&mut self, side: Side, now: Instant);
    fn fingers(&self, side: Side) -> Fingers;
    /// Advance by one tick of `dt` seconds ending at `now`.
    fn step(&mut self, now: Instant, dt: f64);
}

/// A finger motion of the light body: linear over the motion time.
struct FingerMotion {
    from: f32,
    to: f32,
    start: Instant,
    gripping: bool,
    missed: bool,
}

/// The light emulator's body: joints are exactly where they were last told to be; fingers
/// move over a fixed time and stop at `grip_position` on an (imagined) object unless a miss is
/// injected.
pub struct KinematicBody {
    q: [Vec<f64>; 2],
    v: [Vec<f64>; 2],
    command: [Vec<f64>; 2],
    fingers: [Fingers; 2],
    motion: [Option<FingerMotion>; 2],
    grip_position: f32,
    motion_time: Duration,
}

impl KinematicBody {
    /// Joints at 0 (clamped into `limits`), fingers at `finger_position`.
    pub fn new(
        limits: &[Vec<JointLimit>; 2],
        finger_position: f32,
        grip_position: f32,
        motion_time: Duration,
    ) -> KinematicBody {
        let start = |l: &Vec<JointLimit>| -> Vec<f64> {
            l.iter().map(|j| 0.0f64.clamp(j.lower, j.upper)).collect()
        };
        let q = [start(&limits[0]), start(&limits[1])];
        let f = Fingers {
            position: finger_position,
            moving: false,
            gripping: false,
            missed: false,
        };
        KinematicBody {
            v: [vec![0.0; q[0].len()], vec![0.0; q[1].len()]],
            command: q.clone(),
            q,
            fingers: [f, f],
            motion: [None, None],
            grip_position,
            motion_time,
        }
    }

    fn move_fingers(&mut self, i: usize, now: Instant) {
        let Some(m) = &self.motion[i] else { return };
        let a = if self.motion_time.is_zero() {
            1.0
        } else {
            (now.saturating_duration_since(m.start).as_secs_f64() / self.motion_time.as_secs_f64())
                .min(1.0)
        };
        let f = &mut self.fingers[i];
        f.position = m.from + (m.to - m.from) * a as f32;
        if a >= 1.0 {
            f.moving = false;
            f.gripping = m.gripping;
            f.missed = m.missed;
            self.motion[i] = None;
        }
    }
}

impl Body for KinematicBody {
    fn joints(&self, side: Side) -> (Vec<f64>, Vec<f64>) {
        (self.q[idx(side)].clone(), self.v[idx(side)].clone())
    }

    fn drive(&mut self, side: Side, command: &[f64]) {
        self.command[idx(side)] = command.to_vec();
    }

    fn fingers_go(&mut self, side: Side, position: f32, _force: f32, miss: bool, now: Instant) {
        let i = idx(side);
        let from = self.fingers[i].position;
        let closing = position < from;
        let (to, gripping, missed) = if closing && position < self.grip_position {
            if miss {
                (position, false, true)
            } else {
                (self.grip_position, true, false)
            }
        } else {
            (position, false, false)
        };
        self.fingers[i] = Fingers {
            position: from,
            moving: true,
            gripping: false,
            missed: false,
        };
        self.motion[i] = Some(FingerMotion {
            from,
            to,
            start: now,
            gripping,
            missed,
        });
    }

    fn fingers_stop(&mut self, side: Side, now: Instant) {
        let i = idx(side);
        self.move_fingers(i, now);
        self.motion[i] = None;
        self.fingers[i].moving = false;
    }

    fn fingers(&self, side: Side) -> Fingers {
        self.fingers[idx(side)]
    }

    fn step(&mut self, now: Instant, dt: f64) {
        for i in 0..2 {
            let next = self.command[i].clone();
            self.v[i] = next
                .iter()
                .zip(&self.q[i])
                .map(|(a, b)| (a - b) / dt.max(1e-9))
                .collect();
            self.q[i] = next;
            self.move_fingers(i, now);
        }
    }
}

//! [`MjArm`]: an arm whose joint trajectories are tracked by MuJoCo position servos (the
//! trajectory is sampled at the simulated time and written to the actuators' controls).

use teamtree_hal::{
    Arm, Clock, HalError, JointLimit, JointState, JointTrajectory, MotionHandle, SimClock,
};

use crate::motion::SimMotion;
use crate::world::{lock, Shared};

pub struct MjArm {
    pub(crate) world: Shared,
    pub(crate) index: usize,
    pub(crate) name: String,
    pub(crate) joints: Vec<String>,
    pub(crate) limits: Vec<JointLimit>,
    pub(crate) clock: SimClock,
}

impl Arm for MjArm {
    fn name(&self) -> &str {
        &self.name
    }

    fn joint_names(&self) -> Vec<String> {
        self.joints.clone()
    }

    fn limits(&self) -> Vec<JointLimit> {
        self.limits.clone()
    }

    fn joint_state(&self) -> Result<JointState, HalError> {
        let w = lock(&self.world);
        Ok(JointState {
            stamp: self.clock.now(),
            names: self.joints.clone(),
            positions: w.arm_q(self.index),
            velocities: w.arm_qd(self.index),
            efforts: w.arm_effort(self.index),
        })
    }

    /// Validates the trajectory and its positions against the joint limits, then tracks it
    /// from the current simulated time; a new trajectory replaces (cancels) the running one.
    fn send_trajectory(
        &self,
        trajectory: JointTrajectory,
    ) -> Result<Box<dyn MotionHandle>, HalError> {
        trajectory.validate(&self.name)?;
        for (c, jn) in trajectory.joint_names.iter().enumerate() {
            let Some(lim) = self.limits.iter().find(|l| &l.name == jn) else {
                continue;
            };
            for (i, p) in trajectory.points.iter().enumerate() {
                if !lim.contains(p.positions[c], 1e-6) {
                    return Err(HalError::LimitExceeded {
                        joint: jn.clone(),
                        point: i,
                        value: p.positions[c],
                        min: lim.lower,
                        max: lim.upper,
                    });
                }
            }
        }
        let id = lock(&self.world).start_trajectory(self.index, &trajectory)?;
        Ok(Box::new(SimMotion {
            world: self.world.clone(),
            clock: self.clock.clone(),
            id,
            what: format!("trajectory on arm '{}'", self.name),
        }))
    }

    fn stop(&self) -> Result<(), HalError> {
        lock(&self.world).hold_here(self.index);
        Ok(())
    }
}

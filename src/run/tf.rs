//! The frames of a recorded run, as ROS tools expect them: `/tf_static` (every fixed joint of
//! Baxter's URDF, the joints no robot of the run moves at 0, and the table in the base),
//! `/tf` (each arm's links from its joint states, each object in the table frame) and
//! `/robot_description` (the URDF). With these a bag from `teamtree run --record` opens in
//! Foxglove's 3D panel (or rviz) as Baxter and the objects moving, with nothing to set up.

use std::collections::{BTreeMap, BTreeSet};

use teamtree_drivers::types::{
    Header, Quaternion, StringMsg, TfMessage, Time as RosTime, Transform, TransformStamped, Vector3,
};
use teamtree_hal::{Point, Side};
use teamtree_kinematics::nalgebra::Isometry3;
use teamtree_urdf::{JointKind, RobotModel};

/// Where the transforms go.
pub const TF_TOPIC: &str = "/tf";
pub const TF_STATIC_TOPIC: &str = "/tf_static";
pub const ROBOT_DESCRIPTION_TOPIC: &str = "/robot_description";
/// Baxter's own joint-state topic (what its robot_state_publisher reads).
pub const JOINT_STATES_TOPIC: &str = "/robot/joint_states";
/// The frame the objects' poses are given in.
pub const TABLE_FRAME: &str = "table";

/// The frames of one run's robot.
pub struct RunFrames {
    model: RobotModel,
    /// Joints the run's arms report (their chains' movable joints).
    driven: BTreeSet<String>,
    /// The table's origin in the robot's base frame.
    table: Point,
}

impl RunFrames {
    /// Baxter with the arms of `sides` moving, the table at `table` in its base.
    pub fn baxter(sides: &[Side], table: Point) -> Result<RunFrames, teamtree_urdf::UrdfError> {
        let model = teamtree_urdf::baxter();
        let mut driven = BTreeSet::new();
        for side in sides {
            let chain = model.arm(side.chain())?;
            driven.extend(chain.segments.iter().map(|s| s.joint.clone()));
        }
        Ok(RunFrames {
            model,
            driven,
            table,
        })
    }

    /// The URDF, for `/robot_description`.
    pub fn description(&self) -> StringMsg {
        StringMsg {
            data: teamtree_urdf::BAXTER_URDF.to_string(),
        }
    }

    /// What never moves in the run: fixed joints, joints nobody reports (at 0), the table.
    pub fn static_frames(&self, stamp: RosTime) -> TfMessage {
        let mut transforms: Vec<TransformStamped> = self
            .model
            .joints()
            .iter()
            .filter(|j| j.kind == JointKind::Fixed || !self.driven.contains(&j.name))
            .map(|j| stamped(stamp, &j.parent, &j.child, &j.transform(0.0)))
            .collect();
        let t = self.table;
        transforms.push(stamped(
            stamp,
            self.model.root_link(),
            TABLE_FRAME,
            &Isometry3::translation(t[0], t[1], t[2]),
        ));
        TfMessage { transforms }
    }

    /// The links moved by one joint state (joints the run drives; others are ignored).
    pub fn joints(&self, stamp: RosTime, names: &[String], positions: &[f64]) -> TfMessage {
        let transforms = names
            .iter()
            .zip(positions)
            .filter(|(n, _)| self.driven.contains(*n))
            .filter_map(|(n, q)| self.model.joint(n).map(|j| (j, *q)))
            .map(|(j, q)| stamped(stamp, &j.parent, &j.child, &j.transform(q)))
            .collect();
        TfMessage { transforms }
    }

    /// Each object's frame in the table frame (upright: the twin's objects do not turn).
    pub fn objects(&self, stamp: RosTime, poses: &BTreeMap<String, Point>) -> TfMessage {
        let transforms = poses
            .iter()
            .map(|(name, p)| {
                stamped(
                    stamp,
                    TABLE_FRAME,
                    name,
                    &Isometry3::translation(p[0], p[1], p[2]),
                )
            })
            .collect();
        TfMessage { transforms }
    }
}

fn stamped(stamp: RosTime, parent: &str, child: &str, pose: &Isometry3<f64>) -> TransformStamped {
    let t = pose.translation.vector;
    let q = pose.rotation.into_inner();
    TransformStamped {
        header: Header {
            stamp,
            frame_id: parent.to_string(),
        },
        child_frame_id: child.to_string(),
        transform: Transform {
            translation: Vector3 {
                x: t.x,
                y: t.y,
                z: t.z,
            },
            rotation: Quaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use teamtree_kinematics::nalgebra::{Translation3, UnitQuaternion};
    use teamtree_kinematics::ArmKinematics;

    fn pose(t: &Transform) -> Isometry3<f64> {
        let r = t.rotation;
        Isometry3::from_parts(
            Translation3::new(t.translation.x, t.translation.y, t.translation.z),
            UnitQuaternion::from_quaternion(teamtree_kinematics::nalgebra::Quaternion::new(
                r.w, r.x, r.y, r.z,
            )),
        )
    }

    /// The pose of `frame` in `root` by walking the transforms up from it.
    fn chain_pose(all: &[TransformStamped], root: &str, frame: &str) -> Option<Isometry3<f64>> {
        let mut at = frame.to_string();
        let mut p = Isometry3::identity();
        while at != root {
            let t = all.iter().find(|t| t.child_frame_id == at)?;
            p = pose(&t.transform) * p;
            at = t.header.frame_id.clone();
        }
        Some(p)
    }

    #[test]
    fn the_frames_put_the_gripper_where_forward_kinematics_does() {
        let frames = RunFrames::baxter(&[Side::Left], [0.65, 0.0, -0.2]).expect("frames");
        let arm = ArmKinematics::from_model(&teamtree_urdf::baxter(), "left_gripper").expect("arm");
        let q = [-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5];
        let stamp = RosTime::from_nanos(1);
        let mut all = frames.static_frames(stamp).transforms;
        let moving = frames.joints(stamp, arm.joint_names(), &q).transforms;
        assert_eq!(moving.len(), 7);
        all.extend(moving);
        // Every frame has one parent: a tree, as tf requires.
        let mut children: Vec<&str> = all.iter().map(|t| t.child_frame_id.as_str()).collect();
        children.sort();
        let n = children.len();
        children.dedup();
        assert_eq!(children.len(), n, "a frame with two parents");
        let got = chain_pose(&all, "base", "left_gripper").expect("a path to the gripper");
        let want = arm.fk(&q).expect("fk");
        assert!((got.translation.vector - want.translation.vector).norm() < 1e-9);
        assert!(got.rotation.angle_to(&want.rotation) < 1e-9);
        // The objects hang off the table, the table off the base.
        all.extend(
            frames
                .objects(stamp, &[("cup".to_string(), [0.1, 0.2, 0.04])].into())
                .transforms,
        );
        let cup = chain_pose(&all, "base", "cup").expect("cup");
        assert!(
            (cup.translation.vector
                - teamtree_kinematics::nalgebra::Vector3::new(0.75, 0.2, -0.16))
            .norm()
                < 1e-12
        );
        assert!(frames.description().data.contains("<robot"));
    }
}

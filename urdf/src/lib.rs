//! Robot descriptions for teamtree: load a URDF (with urdf-rs), validate it with errors that
//! name the joint or link and its line, and extract the serial chains from a base link to each
//! end effector that the kinematics crate works on.
//!
//! Baxter's description is bundled ([`baxter`]), with the two mesh-only collision links
//! replaced by boxes (see `data/baxter/SOURCES.txt`); so is a generic 6-DoF arm ([`six_axis`])
//! used to show that nothing here is Baxter-only.
//!
//! ```
//! let baxter = teamtree_urdf::baxter();
//! let left = baxter.arm("left_gripper").unwrap();
//! assert_eq!(left.dof(), 7);
//! ```

mod error;
mod model;

use std::sync::OnceLock;

pub use error::UrdfError;
pub use model::{Chain, Joint, JointKind, Motion, RobotModel, Segment};
/// The nalgebra version this crate (and `k` 0.32) uses.
pub use nalgebra;
pub use urdf_rs;

/// Baxter's expanded URDF (Rethink Robotics, BSD-3-Clause), collision meshes replaced by boxes.
pub const BAXTER_URDF: &str = include_str!("../data/baxter/baxter.urdf");
/// A generic 6-DoF arm (UR5-sized), written for this project.
pub const SIX_AXIS_URDF: &str = include_str!("../data/sixaxis.urdf");

/// The names of Baxter's two arm chains (tip links), left first.
pub const BAXTER_ARMS: [&str; 2] = ["left_gripper", "right_gripper"];

/// Baxter's robot model, parsed once per process.
pub fn baxter() -> RobotModel {
    static MODEL: OnceLock<RobotModel> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            RobotModel::from_urdf_str(BAXTER_URDF)
                .expect("the bundled baxter.urdf is valid (tested)")
        })
        .clone()
}

/// The bundled 6-DoF arm's robot model.
pub fn six_axis() -> RobotModel {
    static MODEL: OnceLock<RobotModel> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            RobotModel::from_urdf_str(SIX_AXIS_URDF)
                .expect("the bundled sixaxis.urdf is valid (tested)")
        })
        .clone()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    const ARM_JOINTS: [&str; 7] = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"];

    fn two_link(joint_type: &str, limit: &str) -> String {
        format!(
            r#"<robot name="t">
  <link name="a"/>
  <link name="b"/>
  <joint name="j1" type="{joint_type}">
    <parent link="a"/>
    <child link="b"/>
    <axis xyz="0 0 1"/>
    {limit}
  </joint>
</robot>"#
        )
    }

    #[test]
    fn baxter_has_two_seven_dof_arms_with_the_documented_limits() {
        let m = RobotModel::from_urdf_str(BAXTER_URDF).unwrap();
        assert_eq!(m.name(), "baxter");
        assert_eq!(m.root_link(), "base");
        assert_eq!(m.links().len(), 49);
        assert_eq!(m.joints().len(), 48);
        let arms: Vec<String> = m
            .end_effector_chains(3)
            .into_iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(arms, BAXTER_ARMS.map(String::from).to_vec());
        for side in ["left", "right"] {
            let c = m.arm(&format!("{side}_gripper")).unwrap();
            let expected: Vec<String> = ARM_JOINTS.iter().map(|j| format!("{side}_{j}")).collect();
            assert_eq!(c.joint_names(), expected);
            assert_eq!(c.base_link, "base");
            for s in &c.segments {
                assert_eq!(s.axis.into_inner(), Vector3::z());
                assert_eq!(s.motion, Motion::Revolute);
            }
            let s1 = &c.limits()[1];
            assert_eq!(
                (s1.lower, s1.upper, s1.velocity, s1.effort),
                (-2.147, 1.047, 1.5, 100.0)
            );
            let w2 = &c.limits()[6];
            assert_eq!((w2.lower, w2.upper, w2.velocity), (-3.059, 3.059, 4.0));
            // hand (0.11355) + gripper_base (0) + endpoint (0.025) along z
            assert!(
                (c.tip_offset.translation.vector - Vector3::new(0.0, 0.0, 0.13855)).norm() < 1e-12
            );
        }
    }

    #[test]
    fn bundled_baxter_has_no_collision_meshes_left() {
        let m = baxter();
        for l in &m.urdf().links {
            for c in &l.collision {
                assert!(
                    !matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }),
                    "link {} still has a collision mesh",
                    l.name
                );
            }
        }
        let torso = m.urdf().links.iter().find(|l| l.name == "torso").unwrap();
        assert!(matches!(
            torso.collision[0].geometry,
            urdf_rs::Geometry::Box { .. }
        ));
    }

    #[test]
    fn six_axis_arm_is_found_without_naming_it() {
        let m = six_axis();
        assert_eq!(m.root_link(), "world");
        let chains = m.end_effector_chains(3);
        assert_eq!(chains.len(), 1);
        let c = &chains[0];
        assert_eq!(c.name, "tool0");
        assert_eq!(c.dof(), 6);
        assert_eq!(c.joint_names()[0], "shoulder_pan_joint");
        assert_eq!(c.segments[1].axis.into_inner(), Vector3::y());
        assert!((c.segments[0].origin.translation.z - 0.089159).abs() < 1e-12);
        assert_eq!(m.arm("camera_link").unwrap().dof(), 6);
    }

    #[test]
    fn malformed_xml_reports_line_and_column() {
        let e = RobotModel::from_urdf_str("<robot name=\"x\">\n  <link name=\"a\">\n</robot>")
            .unwrap_err();
        match e {
            UrdfError::Xml { line, .. } => assert_eq!(line, 3),
            other => panic!("{other:?}"),
        }
        assert!(
            matches!(RobotModel::from_urdf_str("<sdf/>"), Err(UrdfError::NotARobot { found }) if found == "sdf")
        );
    }

    #[test]
    fn unknown_joint_type_names_the_joint_and_line() {
        let e = RobotModel::from_urdf_str(&two_link("screw", "")).unwrap_err();
        assert_eq!(
            e,
            UrdfError::UnknownJointType {
                joint: "j1".into(),
                line: 4,
                kind: "screw".into()
            }
        );
        assert!(e.to_string().contains("'j1'"));
    }

    #[test]
    fn missing_parent_or_child_link_is_named() {
        let xml = two_link("fixed", "").replace("<child link=\"b\"/>", "<child link=\"nowhere\"/>");
        assert_eq!(
            RobotModel::from_urdf_str(&xml).unwrap_err(),
            UrdfError::MissingLink {
                joint: "j1".into(),
                role: "child",
                link: "nowhere".into()
            }
        );
        let xml = two_link("fixed", "").replace("<parent link=\"a\"/>", "<parent link=\"ghost\"/>");
        assert!(matches!(
            RobotModel::from_urdf_str(&xml).unwrap_err(),
            UrdfError::MissingLink { role: "parent", link, .. } if link == "ghost"
        ));
        let xml = two_link("fixed", "").replace("<parent link=\"a\"/>", "");
        assert!(matches!(
            RobotModel::from_urdf_str(&xml).unwrap_err(),
            UrdfError::MissingElement { joint, .. } if joint == "j1"
        ));
    }

    #[test]
    fn limits_are_checked() {
        let e = RobotModel::from_urdf_str(&two_link(
            "revolute",
            r#"<limit lower="1" upper="-1" velocity="1"/>"#,
        ));
        assert_eq!(
            e.unwrap_err(),
            UrdfError::InvertedLimits {
                joint: "j1".into(),
                lower: 1.0,
                upper: -1.0
            }
        );
        let e = RobotModel::from_urdf_str(&two_link(
            "prismatic",
            r#"<limit lower="0" upper="1" velocity="0"/>"#,
        ));
        assert_eq!(
            e.unwrap_err(),
            UrdfError::BadVelocity {
                joint: "j1".into(),
                velocity: 0.0
            }
        );
        let e = RobotModel::from_urdf_str(&two_link("revolute", ""));
        assert!(matches!(e.unwrap_err(), UrdfError::MissingLimit { joint, .. } if joint == "j1"));
        // continuous joints need no limit and get infinite position limits
        let m = RobotModel::from_urdf_str(&two_link("continuous", "")).unwrap();
        let l = &m.joint_limits()[0];
        assert!(l.lower.is_infinite() && l.upper.is_infinite() && l.velocity == 0.0);
        let e = RobotModel::from_urdf_str(
            &two_link("revolute", r#"<limit lower="0" upper="1" velocity="1"/>"#)
                .replace("0 0 1", "0 0 0"),
        );
        assert_eq!(e.unwrap_err(), UrdfError::ZeroAxis { joint: "j1".into() });
        let e = RobotModel::from_urdf_str(&two_link(
            "revolute",
            r#"<limit lower="zero" upper="1" velocity="1"/>"#,
        ));
        assert!(matches!(e.unwrap_err(), UrdfError::Parse { .. }));
    }

    #[test]
    fn cycles_and_forests_are_rejected() {
        let cyc = r#"<robot name="c">
  <link name="root"/><link name="a"/><link name="b"/>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>
</robot>"#;
        match RobotModel::from_urdf_str(cyc).unwrap_err() {
            UrdfError::Cycle { mut joints } => {
                joints.sort();
                assert_eq!(joints, vec!["ab".to_string(), "ba".to_string()]);
            }
            other => panic!("{other:?}"),
        }
        let two_parents = r#"<robot name="c">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="ac" type="fixed"><parent link="a"/><child link="c"/></joint>
  <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>
</robot>"#;
        assert_eq!(
            RobotModel::from_urdf_str(two_parents).unwrap_err(),
            UrdfError::MultipleParents {
                link: "c".into(),
                first: "ac".into(),
                second: "bc".into()
            }
        );
        let forest = r#"<robot name="f"><link name="a"/><link name="b"/></robot>"#;
        assert!(matches!(
            RobotModel::from_urdf_str(forest).unwrap_err(),
            UrdfError::MultipleRoots { .. }
        ));
        let dup = r#"<robot name="d"><link name="a"/><link name="a"/></robot>"#;
        assert_eq!(
            RobotModel::from_urdf_str(dup).unwrap_err(),
            UrdfError::Duplicate {
                what: "link",
                name: "a".into()
            }
        );
    }

    #[test]
    fn chains_fail_clearly() {
        let m = baxter();
        assert!(matches!(
            m.chain("left_gripper", "base"),
            Err(UrdfError::NotAChain { .. })
        ));
        assert!(matches!(
            m.chain("base", "nope"),
            Err(UrdfError::UnknownLink { .. })
        ));
        match m.arm("middle_gripper") {
            Err(UrdfError::UnknownChain { available, .. }) => {
                assert!(available.contains(&"left_gripper".to_string()))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn file_errors_name_the_file() {
        let dir = std::env::temp_dir().join(format!("teamtree-urdf-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.urdf");
        std::fs::write(&path, two_link("screw", "")).unwrap();
        let e = RobotModel::from_urdf_file(&path).unwrap_err();
        assert!(e.to_string().contains("bad.urdf"));
        assert!(matches!(e.root_cause(), UrdfError::UnknownJointType { .. }));
        let missing = RobotModel::from_urdf_file(&dir.join("missing.urdf")).unwrap_err();
        assert!(matches!(missing, UrdfError::Io { .. }));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

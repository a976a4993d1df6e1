//! The MuJoCo twin behind `teamtree_sim::Twin`: table-frame points, named hands, stepping.

use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{Clock, GripperStatus, Time};
use teamtree_mujoco::{MujocoTwin, ObjectSpec, SceneSpec, Shape};
use teamtree_sim::{Side, Twin, TwinError};

fn twin() -> Arc<dyn Twin> {
    let mut s = SceneSpec::default();
    s.objects.push(ObjectSpec::new(
        "cup",
        Shape::Cylinder {
            radius: 0.03,
            height: 0.1,
        },
        [0.2, 0.4, 0.9, 1.0],
        [0.1, -0.2, 0.0],
    ));
    Arc::new(MujocoTwin::baxter(s).unwrap())
}

#[test]
fn twin_trait_uses_the_table_frame_and_moves_hands_on_sim_time() {
    let t = twin();
    assert_eq!(t.table_origin(), [0.65, 0.0, -0.20]);
    t.step(Duration::from_millis(500)).unwrap();
    assert_eq!(t.clock().now(), Time::from_millis(500));
    // Steps shorter than the 2 ms physics step add up instead of being lost.
    for _ in 0..10 {
        t.step(Duration::from_micros(700)).unwrap();
    }
    assert_eq!(t.clock().now(), Time::from_millis(506));
    // The cup rests on the table: its centre is half its height above the table frame origin.
    let cup = t.object("cup").unwrap();
    assert!(
        (cup[0] - 0.1).abs() < 1e-3 && (cup[1] + 0.2).abs() < 1e-3,
        "{cup:?}"
    );
    assert!((cup[2] - 0.05).abs() < 2e-3, "{cup:?}");
    assert!(matches!(
        t.object("kettle"),
        Err(TwinError::UnknownObject { .. })
    ));

    t.add_hand("bob", [0.4, -0.2, 0.3]).unwrap();
    let h = t.hand("bob").unwrap();
    assert!((h.position[0] - 0.4).abs() < 1e-9 && (h.position[2] - 0.3).abs() < 1e-9);
    assert!(matches!(
        t.attach("bob", "cup"),
        Err(TwinError::CannotAttach { .. })
    ));
    t.set_hand_target("bob", [0.1, -0.2, 0.11], 0.5).unwrap();
    t.step(Duration::from_secs(2)).unwrap();
    let h = t.hand("bob").unwrap();
    assert!((h.position[2] - 0.11).abs() < 1e-9, "{h:?}");
    t.attach("bob", "cup").unwrap();
    t.set_hand_target("bob", [0.1, 0.1, 0.2], 0.5).unwrap();
    t.step(Duration::from_secs(2)).unwrap();
    let cup = t.object("cup").unwrap();
    assert!(
        (cup[1] - 0.1).abs() < 0.01 && (cup[2] - 0.14).abs() < 0.01,
        "{cup:?}"
    );
    assert_eq!(t.hand("bob").unwrap().carrying.as_deref(), Some("cup"));
    assert_eq!(t.detach("bob").unwrap().as_deref(), Some("cup"));
    assert!(matches!(
        t.hand("nobody"),
        Err(TwinError::UnknownHand { .. })
    ));

    // Devices come through the trait.
    assert_eq!(t.arm(Side::Right).name(), "right");
    assert_eq!(t.arm(Side::Left).joint_names()[0], "left_s0");
    assert_eq!(
        t.gripper(Side::Left).state().unwrap().status,
        GripperStatus::Open
    );
    assert!(t.camera("kinect").is_some() && t.camera("nope").is_none());
    // The arms start where the kinematic twin's do.
    let q = t.arm(Side::Left).joint_state().unwrap().positions;
    assert!((q[3] - 1.94).abs() < 0.01, "{q:?}");
}

#[test]
fn an_objects_reference_point_is_reported_and_moves_with_it() {
    let mut s = SceneSpec::default();
    let mut slab = ObjectSpec::new(
        "slab",
        Shape::Box {
            size: [0.04, 0.04, 0.02],
        },
        [0.8, 0.7, 0.35, 1.0],
        [0.0, 0.3, 0.0],
    );
    // The point 3 cm above the slab's centre: 4 cm above the table while it lies there.
    slab.reference = [0.0, 0.0, 0.03];
    s.objects.push(slab);
    let twin = MujocoTwin::baxter(s).unwrap();
    Twin::step(&twin, Duration::from_millis(200)).unwrap();
    let p = Twin::object(&twin, "slab").unwrap();
    assert!((p[2] - 0.04).abs() < 1e-3, "{p:?}");
    assert!((p[1] - 0.3).abs() < 1e-6, "{p:?}");
    // The point is the body's pose applied to the offset: 3 cm above the centre.
    let centre = twin.object_pose("slab").unwrap().position;
    let point = twin.object_point("slab").unwrap();
    assert!(
        (point[2] - centre[2] - 0.03).abs() < 1e-6,
        "{centre:?} {point:?}"
    );
}

#[test]
fn a_carried_object_is_lifted_over_the_table_not_dragged_across_it() {
    let mut s = SceneSpec::default();
    for (name, y) in [("carried", 0.3), ("in_the_way", 0.15)] {
        s.objects.push(ObjectSpec::new(
            name,
            Shape::Box {
                size: [0.04, 0.04, 0.04],
            },
            [0.2, 0.6, 0.2, 1.0],
            [0.0, y, 0.0],
        ));
    }
    let twin = MujocoTwin::baxter(s).unwrap();
    let t: &dyn Twin = &twin;
    let start = t.object("carried").unwrap();
    t.add_hand("h", [start[0], start[1], start[2] + 0.03])
        .unwrap();
    t.attach("h", "carried").unwrap();
    // The hand holds it 3 cm above its centre; it sets it down on the table at y = 0.
    let goal = [0.0, 0.0, start[2] + 0.03];
    t.set_hand_target("h", goal, 0.5).unwrap();
    let other = t.object("in_the_way").unwrap();
    let mut highest_over_other: f64 = 0.0;
    for _ in 0..200 {
        t.step(Duration::from_millis(10)).unwrap();
        let p = t.object("carried").unwrap();
        if (p[1] - other[1]).abs() < 0.04 {
            highest_over_other = highest_over_other.max(p[2]);
        }
    }
    // Over the other box it was lifted by HAND_CARRY_LIFT, so it passed above it (4 cm tall,
    // centre at 2 cm) and did not push it.
    assert!(
        highest_over_other > start[2] + teamtree_mujoco::HAND_CARRY_LIFT - 0.005,
        "{highest_over_other}"
    );
    let after = t.object("in_the_way").unwrap();
    assert!(
        (0..3).all(|k| (after[k] - other[k]).abs() < 1e-3),
        "{other:?} -> {after:?}"
    );
    let carried = t.object("carried").unwrap();
    assert!(
        (0..3).all(|k| (carried[k] - [goal[0], goal[1], start[2]][k]).abs() < 5e-3),
        "ends under the hand at the goal: {carried:?}"
    );
}
